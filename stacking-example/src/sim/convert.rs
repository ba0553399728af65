//! Every conversion between nalgebra (the crate's public types) and rapier's glam types.

use nalgebra::{Isometry3, IsometryMatrix3, Point3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Pose, Vector};

/// A nalgebra vector as a rapier vector.
pub(crate) fn vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// A point as a rapier vector.
pub(crate) fn point(p: &Point3<f64>) -> Vector {
    Vector::new(p.x, p.y, p.z)
}

/// A rapier vector as nalgebra's.
pub(crate) fn vector3(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// A quaternion isometry as a rapier pose.
pub(crate) fn pose(iso: &Isometry3<f64>) -> Pose {
    Pose::from(*iso)
}

/// A rotation-matrix isometry (what the kinematics produces) as a rapier pose.
pub(crate) fn pose_from_matrix(iso: &IsometryMatrix3<f64>) -> Pose {
    pose(&isometry_from_matrix(iso))
}

/// A rotation-matrix isometry as a quaternion one.
pub(crate) fn isometry_from_matrix(iso: &IsometryMatrix3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        iso.translation,
        UnitQuaternion::from_rotation_matrix(&iso.rotation),
    )
}

/// A rapier pose as a nalgebra isometry.
pub(crate) fn isometry(pose: &Pose) -> Isometry3<f64> {
    Isometry3::from(*pose)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_round_trip() {
        let iso = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 0.5, -0.6));
        let back = isometry(&pose(&iso));
        assert!((back.to_homogeneous() - iso.to_homogeneous()).abs().max() < 1e-12);
        let p = pose(&iso).transform_point(vector(&Vector3::new(1.0, 2.0, 3.0)));
        let q = iso * Point3::new(1.0, 2.0, 3.0);
        assert!((vector3(p) - q.coords).norm() < 1e-12);
    }
}
