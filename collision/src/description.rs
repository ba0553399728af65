//! The serde form of shapes placed in a frame, shared by scene files and robot geometry
//! files (JSON or TOML).

use crate::cloud::PointCloud;
use crate::error::CollisionError;
use crate::shape::{Primitive, Shape};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// One placed shape as written in a scene or geometry file.
///
/// `type` is `box`, `sphere`, `cylinder`, `capsule`, `convex_hull` or `point_cloud`; `center`
/// places it (default the origin) and `euler_xyz` turns it (roll, pitch, yaw about the fixed
/// x, y and z axes, in that order: `R = Rz(yaw) Ry(pitch) Rx(roll)`), or `quat_xyzw` (a
/// quaternion, normalised on reading). Cylinders and capsules may give their `axis` (the
/// world direction of their z axis) instead. Several of these may be given if they agree
/// (within 1e-6 rad; `axis` only fixes the direction of z): the shared queries carry all
/// three. Sizes: `half_extents` (box), `radius` (sphere, cylinder, capsule, and each ball
/// of a point cloud), `length` (the whole length of a cylinder, the core segment of a
/// capsule), `points` (hull and point cloud, in the shape's frame). A size field the type does not use is an
/// error, so a slip does not go unnoticed; keys this format does not know (notes, a planner's
/// own approximations) are ignored.
///
/// This is the object format of the shared planning queries' `scene.objects`:
///
/// ```
/// use reach_collision::ObjectDescription;
/// let text = r#"{"name": "disc", "type": "cylinder", "center": [0, -0.99, 0.195],
///                "axis": [0, 0, 1], "radius": 0.3048, "length": 0.01, "role": "obstacle"}"#;
/// let desc: ObjectDescription = serde_json::from_str(text).unwrap();
/// let primitive = desc.to_primitive()?;
/// assert_eq!(primitive.pose.translation.vector.z, 0.195);
/// assert!(matches!(primitive.shape, reach_collision::Shape::Cylinder { half_length, .. } if half_length == 0.005));
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectDescription {
    /// The object's name (unique within a scene or body).
    #[serde(default)]
    pub name: String,
    /// The shape type: `box`, `sphere`, `cylinder`, `capsule`, `convex_hull` or
    /// `point_cloud`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Free-form role (`obstacle`, `block`, ...), kept so tools can select objects by it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub role: Option<String>,
    /// Position of the shape's origin.
    #[serde(default)]
    pub center: [f64; 3],
    /// Orientation as fixed-axis roll, pitch, yaw (rad).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub euler_xyz: Option<[f64; 3]>,
    /// Orientation as a quaternion `[x, y, z, w]` (normalised when read).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quat_xyzw: Option<[f64; 4]>,
    /// Direction of a cylinder's or capsule's axis (instead of `euler_xyz`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis: Option<[f64; 3]>,
    /// Half extents of a box.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_extents: Option<[f64; 3]>,
    /// Radius of a sphere, cylinder or capsule.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Whole length of a cylinder, or of a capsule's core segment.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    /// Points of a convex hull or a point cloud, in the shape's frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<Vec<[f64; 3]>>,
}

impl ObjectDescription {
    /// The validated shape and pose this description stands for.
    ///
    /// ```
    /// let desc: reach_collision::ObjectDescription =
    ///     serde_json::from_str(r#"{"type": "sphere", "center": [0, 0, 1], "radius": 0.1}"#).unwrap();
    /// assert_eq!(desc.to_primitive()?.shape.bounding_radius(), 0.1);
    /// let bad: reach_collision::ObjectDescription = serde_json::from_str(r#"{"type": "sphere"}"#).unwrap();
    /// assert!(bad.to_primitive().is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn to_primitive(&self) -> Result<Primitive, CollisionError> {
        if let Some(cloud) = self.to_cloud()? {
            return Ok(cloud.bounding_primitive());
        }
        let label = self.label();
        let shape = self.shape(&label)?;
        let primitive = Primitive::new(shape, self.pose(&label)?);
        primitive.validate(&label)?;
        Ok(primitive)
    }

    /// The description of `primitive` under `name` (orientation as `euler_xyz`).
    ///
    /// ```
    /// use reach_collision::{ObjectDescription, Primitive, Shape};
    /// let p = Primitive::at(Shape::cuboid([0.1, 0.2, 0.3])?, [1.0, 0.0, 0.0]);
    /// let d = ObjectDescription::from_primitive("crate", &p);
    /// assert_eq!((d.kind.as_str(), d.half_extents), ("box", Some([0.1, 0.2, 0.3])));
    /// assert_eq!(d.to_primitive()?, p);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn from_primitive(name: &str, primitive: &Primitive) -> ObjectDescription {
        let (roll, pitch, yaw) = primitive.pose.rotation.euler_angles();
        let mut desc = ObjectDescription {
            name: name.to_owned(),
            kind: String::new(),
            role: None,
            center: primitive.pose.translation.vector.into(),
            euler_xyz: Some([roll, pitch, yaw]),
            quat_xyzw: None,
            axis: None,
            half_extents: None,
            radius: None,
            length: None,
            points: None,
        };
        match &primitive.shape {
            Shape::Sphere { radius } => (desc.kind, desc.radius) = ("sphere".into(), Some(*radius)),
            Shape::Cuboid { half_extents } => {
                (desc.kind, desc.half_extents) = ("box".into(), Some((*half_extents).into()));
            }
            Shape::Cylinder {
                radius,
                half_length,
            } => {
                (desc.kind, desc.radius, desc.length) =
                    ("cylinder".into(), Some(*radius), Some(2.0 * half_length));
            }
            Shape::Capsule {
                radius,
                half_length,
            } => {
                (desc.kind, desc.radius, desc.length) =
                    ("capsule".into(), Some(*radius), Some(2.0 * half_length));
            }
            Shape::ConvexHull { points } => {
                desc.kind = "convex_hull".into();
                desc.points = Some(points.iter().map(|p| p.coords.into()).collect());
            }
            // The file form has no triangles: a mesh is written as its vertices, which a
            // reader rejects (`trimesh` is no shape type) rather than reading a wrong shape.
            Shape::TriMesh { vertices, .. } => {
                desc.kind = "trimesh".into();
                desc.points = Some(vertices.iter().map(|p| p.coords.into()).collect());
            }
        }
        desc
    }

    /// The point cloud this description stands for (its points placed by `center` and the
    /// orientation), or `None` when its type is not `point_cloud`.
    /// [`to_primitive`](ObjectDescription::to_primitive) gives the cloud's bounding box.
    ///
    /// ```
    /// let desc: reach_collision::ObjectDescription = serde_json::from_str(
    ///     r#"{"type": "point_cloud", "center": [1, 0, 0], "radius": 0.01, "points": [[0, 0, 0], [0, 0, 0.1]]}"#).unwrap();
    /// let cloud = desc.to_cloud()?.unwrap();
    /// assert_eq!((cloud.points()[1].x, cloud.points()[1].z), (1.0, 0.1));
    /// let no_radius: reach_collision::ObjectDescription =
    ///     serde_json::from_str(r#"{"type": "point_cloud", "points": [[0, 0, 0]]}"#).unwrap();
    /// assert!(no_radius.to_cloud().is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn to_cloud(&self) -> Result<Option<PointCloud>, CollisionError> {
        if self.kind != "point_cloud" {
            return Ok(None);
        }
        let label = self.label();
        let (Some(points), Some(radius)) = (&self.points, self.radius) else {
            return Err(invalid(format!(
                "{label} (point_cloud) needs `points` and `radius`"
            )));
        };
        for (field, present) in [
            ("half_extents", self.half_extents.is_some()),
            ("length", self.length.is_some()),
        ] {
            if present {
                return Err(invalid(format!(
                    "{label} (point_cloud) does not use `{field}`"
                )));
            }
        }
        let pose = self.pose(&label)?;
        let placed = points.iter().map(|&p| pose * Point3::from(p)).collect();
        PointCloud::new(placed, radius).map(Some)
    }

    fn pose(&self, label: &str) -> Result<Isometry3<f64>, CollisionError> {
        if !self.center.iter().all(|v| v.is_finite()) {
            return Err(CollisionError::NonFinitePose {
                what: format!("the center of {label}"),
            });
        }
        Ok(Isometry3::from_parts(
            Translation3::from(Vector3::from(self.center)),
            self.rotation(label)?,
        ))
    }

    fn label(&self) -> String {
        if self.name.is_empty() {
            format!("a {} shape", self.kind)
        } else {
            format!("`{}`", self.name)
        }
    }

    fn shape(&self, label: &str) -> Result<Shape, CollisionError> {
        let need = |field: &str, present: bool| -> Result<(), CollisionError> {
            if present {
                Ok(())
            } else {
                Err(invalid(format!("{label} ({}) needs `{field}`", self.kind)))
            }
        };
        let unused = |field: &str, present: bool| -> Result<(), CollisionError> {
            if present {
                Err(invalid(format!(
                    "{label} ({}) does not use `{field}`",
                    self.kind
                )))
            } else {
                Ok(())
            }
        };
        let shape = match self.kind.as_str() {
            "box" | "cuboid" => {
                need("half_extents", self.half_extents.is_some())?;
                unused("radius", self.radius.is_some())?;
                unused("length", self.length.is_some())?;
                unused("axis", self.axis.is_some())?;
                Shape::Cuboid {
                    half_extents: self.half_extents.unwrap_or_default().into(),
                }
            }
            "sphere" => {
                need("radius", self.radius.is_some())?;
                unused("half_extents", self.half_extents.is_some())?;
                unused("length", self.length.is_some())?;
                Shape::Sphere {
                    radius: self.radius.unwrap_or_default(),
                }
            }
            "cylinder" | "capsule" => self.round_shape(label)?,
            "convex_hull" => {
                need("points", self.points.is_some())?;
                unused("radius", self.radius.is_some())?;
                let points = self
                    .points
                    .iter()
                    .flatten()
                    .map(|&p| Point3::from(p))
                    .collect();
                Shape::ConvexHull { points }
            }
            other => {
                return Err(CollisionError::UnknownShapeType {
                    object: label.to_owned(),
                    kind: other.to_owned(),
                });
            }
        };
        shape.validate(label)?;
        Ok(shape)
    }

    fn round_shape(&self, label: &str) -> Result<Shape, CollisionError> {
        let (Some(radius), Some(length)) = (self.radius, self.length) else {
            return Err(invalid(format!(
                "{label} ({}) needs `radius` and `length`",
                self.kind
            )));
        };
        if self.half_extents.is_some() {
            return Err(invalid(format!(
                "{label} ({}) does not use `half_extents`",
                self.kind
            )));
        }
        let half_length = 0.5 * length;
        Ok(if self.kind == "cylinder" {
            Shape::Cylinder {
                radius,
                half_length,
            }
        } else {
            Shape::Capsule {
                radius,
                half_length,
            }
        })
    }

    /// The orientation from `euler_xyz`, `quat_xyzw` and `axis`, whichever are given; they
    /// must agree.
    fn rotation(&self, label: &str) -> Result<UnitQuaternion<f64>, CollisionError> {
        let non_finite = |what: &str| CollisionError::NonFinitePose {
            what: format!("the {what} of {label}"),
        };
        let euler = match self.euler_xyz {
            Some([r, p, y]) if [r, p, y].iter().all(|v| v.is_finite()) => {
                Some(UnitQuaternion::from_euler_angles(r, p, y))
            }
            Some(_) => return Err(non_finite("orientation")),
            None => None,
        };
        let quat = match self.quat_xyzw {
            Some([x, y, z, w]) => {
                let q = nalgebra::Quaternion::new(w, x, y, z);
                let norm = q.norm();
                if !norm.is_finite() || norm == 0.0 {
                    return Err(non_finite("quaternion"));
                }
                Some(UnitQuaternion::from_quaternion(q))
            }
            None => None,
        };
        if let (Some(e), Some(q)) = (euler, quat) {
            let gap = e.angle_to(&q);
            if gap > AGREE {
                return Err(invalid(format!(
                    "{label}: `euler_xyz` and `quat_xyzw` differ by {gap:e} rad"
                )));
            }
        }
        let turned = quat.or(euler);
        let Some(axis) = self.axis else {
            return Ok(turned.unwrap_or_else(UnitQuaternion::identity));
        };
        let axis = Vector3::from(axis);
        let norm = axis.norm();
        if !norm.is_finite() || norm == 0.0 {
            return Err(non_finite("axis"));
        }
        let axis = axis / norm;
        if let Some(r) = turned {
            let z = r * Vector3::z();
            let gap = z.angle(&axis);
            if gap > AGREE {
                return Err(invalid(format!(
                    "{label}: `axis` is {gap:e} rad from the z axis of its orientation"
                )));
            }
            return Ok(r);
        }
        Ok(
            UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            }),
        )
    }
}

/// How far (rad) two orientations of one object may differ and still agree: the shared
/// files print them to about 1e-16, and float32 sources to about 1e-7.
const AGREE: f64 = 1e-6;

pub(crate) fn invalid(message: String) -> CollisionError {
    CollisionError::Description {
        format: "shape",
        message,
    }
}

/// Parses `text` as JSON or TOML, tagging parse errors with the format.
pub(crate) fn parse<T: serde::de::DeserializeOwned>(
    text: &str,
    format: Format,
) -> Result<T, CollisionError> {
    match format {
        Format::Json => serde_json::from_str(text).map_err(|e| CollisionError::Description {
            format: "json",
            message: e.to_string(),
        }),
        Format::Toml => toml::from_str(text).map_err(|e| CollisionError::Description {
            format: "toml",
            message: e.to_string(),
        }),
    }
}

/// The two text formats of scene and geometry files.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Format {
    Json,
    Toml,
}

/// Reads a file and picks its format from the extension (`.json` or `.toml`).
pub(crate) fn read(path: &std::path::Path) -> Result<(String, Format), CollisionError> {
    let format = match path.extension().and_then(|e| e.to_str()) {
        Some("json") => Format::Json,
        Some("toml") => Format::Toml,
        _ => {
            return Err(CollisionError::Description {
                format: "file",
                message: format!("{} is neither .json nor .toml", path.display()),
            });
        }
    };
    let text = std::fs::read_to_string(path).map_err(|source| CollisionError::Io {
        path: path.to_owned(),
        source,
    })?;
    Ok((text, format))
}
