//! Every conversion between nalgebra (this crate's public types) and parry's glam types.

use crate::shape::Shape;
use nalgebra::{Isometry3, IsometryMatrix3, Point3, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::shape::{ConvexPolyhedron, SharedShape, TriMeshFlags};
use std::f64::consts::FRAC_PI_2;

/// A nalgebra vector as a parry vector.
pub(crate) fn vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// A quaternion isometry as a parry pose.
pub(crate) fn pose(iso: &Isometry3<f64>) -> Pose {
    Pose::from(*iso)
}

/// A rotation-matrix isometry (what the kinematics produces) as a parry pose.
pub(crate) fn pose_from_matrix(iso: &IsometryMatrix3<f64>) -> Pose {
    let rotation = UnitQuaternion::from_rotation_matrix(&iso.rotation);
    pose(&Isometry3::from_parts(iso.translation, rotation))
}

/// The convex hull of `points`, if they span a volume.
pub(crate) fn convex_hull(points: &[Point3<f64>]) -> Option<ConvexPolyhedron> {
    let points: Vec<Vector> = points.iter().map(|p| vector(&p.coords)).collect();
    ConvexPolyhedron::from_convex_hull(&points)
}

/// A parry triangle mesh; oriented (so points inside count as inside) where the mesh is a
/// closed, consistently wound surface, a plain surface otherwise.
pub(crate) fn trimesh(vertices: &[Point3<f64>], triangles: &[[u32; 3]]) -> Option<SharedShape> {
    let points: Vec<Vector> = vertices.iter().map(|p| vector(&p.coords)).collect();
    let oriented = TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES;
    SharedShape::trimesh_with_flags(points.clone(), triangles.to_vec(), oriented)
        .or_else(|_| SharedShape::trimesh(points, triangles.to_vec()))
        .ok()
}

/// The parry shape for `shape`, and the pose of parry's shape frame in ours: parry's
/// cylinders run along y, ours along z.
pub(crate) fn shared_shape(shape: &Shape) -> Option<(SharedShape, Isometry3<f64>)> {
    let identity = Isometry3::identity();
    let converted = match shape {
        Shape::Sphere { radius } => (SharedShape::ball(*radius), identity),
        Shape::Cuboid { half_extents } => (
            SharedShape::cuboid(half_extents.x, half_extents.y, half_extents.z),
            identity,
        ),
        Shape::Cylinder {
            radius,
            half_length,
        } => {
            // Rx(+90 deg) takes parry's y axis onto our z axis.
            let y_to_z = Isometry3::rotation(Vector3::x() * FRAC_PI_2);
            (SharedShape::cylinder(*half_length, *radius), y_to_z)
        }
        Shape::Capsule {
            radius,
            half_length,
        } => (SharedShape::capsule_z(*half_length, *radius), identity),
        Shape::ConvexHull { points } => (SharedShape::new(convex_hull(points)?), identity),
        Shape::TriMesh {
            vertices,
            triangles,
        } => (trimesh(vertices, triangles)?, identity),
    };
    Some(converted)
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry3d_f64::query;

    #[test]
    fn cylinder_axis_is_z_after_conversion() {
        let (cyl, fix) = shared_shape(&Shape::cylinder(0.1, 0.5).unwrap()).unwrap();
        let ball = SharedShape::ball(0.01);
        let at = |x: f64, y: f64, z: f64| pose(&Isometry3::translation(x, y, z));
        let hit = |p: Pose| {
            query::intersection_test(&pose(&fix), &*cyl, &p, &*ball)
                .unwrap()
                .intersecting
        };
        assert!(hit(at(0.0, 0.0, 0.45)));
        assert!(!hit(at(0.0, 0.45, 0.0)));
    }

    #[test]
    fn matrix_and_quaternion_poses_agree() {
        let iso = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 0.5, -0.6));
        let m = IsometryMatrix3::from_parts(iso.translation, iso.rotation.to_rotation_matrix());
        let (a, b) = (pose(&iso), pose_from_matrix(&m));
        let p = Vector::new(0.7, 0.8, 0.9);
        assert!((a.transform_point(p) - b.transform_point(p)).length() < 1e-12);
        let back = a.transform_point(p);
        let expected = iso * Point3::new(0.7, 0.8, 0.9);
        assert!((back - vector(&expected.coords)).length() < 1e-12);
    }
}
