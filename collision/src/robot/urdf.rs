//! The `<collision>` (and, as a fallback, `<visual>`) elements of a URDF as bodies of
//! primitives and meshes on the chain's links.

use super::LoadOptions;
use super::mesh::{self, MeshData, MeshReadError};
use super::package::{self, PackageMap};
use crate::error::CollisionError;
use crate::geometry::{Body, RobotGeometry};
use crate::shape::{Primitive, Shape};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use reach_kinematics::Chain;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// What the URDF's geometry gave: the bodies on the chain and the links left out.
pub(crate) struct UrdfGeometry {
    pub(crate) geometry: RobotGeometry,
    /// Links with geometry that the chain does not reach (other branches, fingers).
    pub(crate) skipped: Vec<String>,
    /// The links that have geometry (on the chain or not).
    pub(crate) with_geometry: Vec<String>,
}

/// Reads the geometry of every link of `robot` that `chain` has.
pub(crate) fn geometry(
    robot: &urdf_rs::Robot,
    chain: &Chain,
    base: Option<&Path>,
    packages: &PackageMap,
    options: &LoadOptions,
) -> Result<UrdfGeometry, CollisionError> {
    let mut out = UrdfGeometry {
        geometry: RobotGeometry::new(),
        skipped: Vec::new(),
        with_geometry: Vec::new(),
    };
    let mut cache = HashMap::new();
    for link in &robot.links {
        let elements = elements(link, options);
        if elements.is_empty() {
            continue;
        }
        out.with_geometry.push(link.name.clone());
        if chain.link(&link.name).is_none() {
            out.skipped.push(link.name.clone());
            continue;
        }
        let mut primitives = Vec::with_capacity(elements.len());
        for (i, (origin, geometry)) in elements.iter().enumerate() {
            let what = format!("link `{}` geometry {i}", link.name);
            let shape = shape(geometry, &link.name, base, packages, &mut cache, &what)?;
            let primitive = Primitive::new(shape, pose(origin));
            primitive.validate(&what)?;
            primitives.push(primitive);
        }
        out.geometry
            .add_body(Body::new(&link.name, &link.name, primitives))?;
    }
    Ok(out)
}

/// The link's collision elements, or its visual ones when it has none and the options ask.
fn elements<'a>(
    link: &'a urdf_rs::Link,
    options: &LoadOptions,
) -> Vec<(&'a urdf_rs::Pose, &'a urdf_rs::Geometry)> {
    let collision: Vec<_> = link
        .collision
        .iter()
        .map(|c| (&c.origin, &c.geometry))
        .collect();
    if collision.is_empty() && options.visual_fallback {
        return link
            .visual
            .iter()
            .map(|v| (&v.origin, &v.geometry))
            .collect();
    }
    collision
}

fn pose(origin: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = origin.xyz.0;
    let [roll, pitch, yaw] = origin.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

/// The shape of one element; URDF cylinders and capsules run along z like ours, and their
/// `length` is the cylinder's (for a capsule, the part between the caps).
fn shape(
    geometry: &urdf_rs::Geometry,
    link: &str,
    base: Option<&Path>,
    packages: &PackageMap,
    cache: &mut HashMap<PathBuf, MeshData>,
    what: &str,
) -> Result<Shape, CollisionError> {
    let shape = match geometry {
        urdf_rs::Geometry::Box { size } => Shape::Cuboid {
            half_extents: nalgebra::Vector3::from(size.0) * 0.5,
        },
        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
            radius: *radius,
            half_length: 0.5 * length,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
            radius: *radius,
            half_length: 0.5 * length,
        },
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let path = package::resolve(filename, base, packages, link)?;
            let data = match cache.get(&path) {
                Some(data) => data.clone(),
                None => {
                    let data = read_mesh(&path, link, filename)?;
                    cache.insert(path.clone(), data.clone());
                    data
                }
            };
            let scale = scale.as_ref().map_or([1.0; 3], |s| s.0);
            scaled(data, scale)
        }
    };
    shape.validate(what)?;
    Ok(shape)
}

fn read_mesh(path: &Path, link: &str, uri: &str) -> Result<MeshData, CollisionError> {
    mesh::read(path).map_err(|e| match e {
        MeshReadError::Missing => CollisionError::MissingMesh {
            link: link.to_owned(),
            uri: uri.to_owned(),
            path: path.to_owned(),
        },
        MeshReadError::Unreadable(message) => CollisionError::UnreadableMesh {
            link: link.to_owned(),
            uri: uri.to_owned(),
            path: path.to_owned(),
            message,
        },
    })
}

fn scaled(data: MeshData, scale: [f64; 3]) -> Shape {
    let vertices = data
        .vertices
        .iter()
        .map(|p| Point3::new(p.x * scale[0], p.y * scale[1], p.z * scale[2]))
        .collect();
    Shape::TriMesh {
        vertices,
        triangles: data.triangles,
    }
}
