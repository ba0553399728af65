//! Primitive shapes and their placement.

use crate::error::{CollisionError, positive};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// A primitive solid in its own frame. Cylinders and capsules run along their frame's z axis
/// and are centred on its origin. Sizes in metres.
///
/// Build shapes with the checked constructors ([`Shape::sphere`], [`Shape::cuboid`], ...);
/// every consumer validates a shape again, so one built by hand with a bad size is an error
/// where it is used, never a panic.
///
/// ```
/// use reach_collision::Shape;
/// let capsule = Shape::capsule(0.05, 0.1)?;
/// assert!(matches!(capsule, Shape::Capsule { radius, .. } if radius == 0.05));
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Shape {
    /// A ball.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// A box, given by half its extent along each axis.
    Cuboid {
        /// Half extents along x, y and z.
        half_extents: Vector3<f64>,
    },
    /// A solid cylinder along z.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Half its length along z.
        half_length: f64,
    },
    /// A capsule along z: the points within `radius` of the segment from
    /// `(0, 0, -half_length)` to `(0, 0, half_length)`.
    Capsule {
        /// Radius.
        radius: f64,
        /// Half the length of its core segment (the distance between the cap centres is
        /// twice this).
        half_length: f64,
    },
    /// The convex hull of a set of points (at least four, spanning a volume).
    ConvexHull {
        /// The points, in the shape's frame.
        points: Vec<Point3<f64>>,
    },
    /// A triangle mesh (a link's collision mesh): vertices and triangles as indices into
    /// them. The parry backend checks it as a triangle mesh or as its convex hull
    /// ([`ParryOptions::mesh`](crate::ParryOptions::mesh)).
    TriMesh {
        /// The vertices, in the shape's frame.
        vertices: Vec<Point3<f64>>,
        /// The triangles, as indices into `vertices`.
        triangles: Vec<[u32; 3]>,
    },
}

impl Shape {
    /// A ball of `radius`.
    ///
    /// ```
    /// use reach_collision::Shape;
    /// assert_eq!(Shape::sphere(0.5)?.bounding_radius(), 0.5);
    /// assert!(Shape::sphere(0.0).is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn sphere(radius: f64) -> Result<Shape, CollisionError> {
        let shape = Shape::Sphere { radius };
        shape.validate("sphere")?;
        Ok(shape)
    }

    /// A box with the given half extents.
    ///
    /// ```
    /// use reach_collision::Shape;
    /// let b = Shape::cuboid([0.1, 0.2, 0.3])?;
    /// assert!((b.bounding_radius() - 0.14f64.sqrt()).abs() < 1e-12);
    /// assert!(Shape::cuboid([0.1, f64::NAN, 0.3]).is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn cuboid(half_extents: [f64; 3]) -> Result<Shape, CollisionError> {
        let shape = Shape::Cuboid {
            half_extents: half_extents.into(),
        };
        shape.validate("box")?;
        Ok(shape)
    }

    /// A cylinder along z of `radius` and `half_length`.
    ///
    /// ```
    /// use reach_collision::Shape;
    /// assert!((Shape::cylinder(0.3, 0.4)?.bounding_radius() - 0.5).abs() < 1e-12);
    /// assert!(Shape::cylinder(0.3, -0.4).is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn cylinder(radius: f64, half_length: f64) -> Result<Shape, CollisionError> {
        let shape = Shape::Cylinder {
            radius,
            half_length,
        };
        shape.validate("cylinder")?;
        Ok(shape)
    }

    /// A capsule along z of `radius` whose core segment is `2 * half_length` long.
    /// A `half_length` of zero is a sphere.
    ///
    /// ```
    /// use reach_collision::Shape;
    /// assert!((Shape::capsule(0.1, 0.2)?.bounding_radius() - 0.3).abs() < 1e-12);
    /// assert!(Shape::capsule(0.0, 0.2).is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn capsule(radius: f64, half_length: f64) -> Result<Shape, CollisionError> {
        let shape = Shape::Capsule {
            radius,
            half_length,
        };
        shape.validate("capsule")?;
        Ok(shape)
    }

    /// The convex hull of `points` (at least four finite points spanning a volume).
    ///
    /// ```
    /// use reach_collision::Shape;
    /// use nalgebra::Point3;
    /// let tetra = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    /// let hull = Shape::convex_hull(tetra.iter().map(|&p| Point3::from(p)).collect())?;
    /// assert_eq!(hull.bounding_radius(), 1.0);
    /// assert!(Shape::convex_hull(vec![Point3::origin(); 4]).is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn convex_hull(points: Vec<Point3<f64>>) -> Result<Shape, CollisionError> {
        let shape = Shape::ConvexHull { points };
        shape.validate("convex hull")?;
        Ok(shape)
    }

    /// A triangle mesh: at least one triangle, every index below `vertices.len()`, every
    /// vertex finite.
    ///
    /// ```
    /// use reach_collision::Shape;
    /// use nalgebra::Point3;
    /// let v = vec![Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 2.0, 0.0)];
    /// let mesh = Shape::trimesh(v.clone(), vec![[0, 1, 2]])?;
    /// assert_eq!(mesh.bounding_radius(), 2.0);
    /// assert!(Shape::trimesh(v.clone(), vec![[0, 1, 3]]).is_err());
    /// assert!(Shape::trimesh(v, vec![]).is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn trimesh(
        vertices: Vec<Point3<f64>>,
        triangles: Vec<[u32; 3]>,
    ) -> Result<Shape, CollisionError> {
        let shape = Shape::TriMesh {
            vertices,
            triangles,
        };
        shape.validate("mesh")?;
        Ok(shape)
    }

    /// Checks the sizes (positive, finite) and, for hulls, that the points span a volume;
    /// `what` names the shape in the error.
    ///
    /// ```
    /// use reach_collision::Shape;
    /// let bad = Shape::Sphere { radius: f64::INFINITY };
    /// assert!(bad.validate("ball").unwrap_err().to_string().contains("ball"));
    /// ```
    pub fn validate(&self, what: &str) -> Result<(), CollisionError> {
        let named = |field: &'static str| move || format!("{what} {field}");
        match self {
            Shape::Sphere { radius } => positive(named("radius"), *radius).map(drop),
            Shape::Cuboid { half_extents } => half_extents
                .iter()
                .try_for_each(|&h| positive(named("half extent"), h).map(drop)),
            Shape::Cylinder {
                radius,
                half_length,
            } => {
                positive(named("radius"), *radius)?;
                positive(named("half length"), *half_length).map(drop)
            }
            Shape::Capsule {
                radius,
                half_length,
            } => {
                positive(named("radius"), *radius)?;
                crate::error::non_negative(named("half length"), *half_length).map(drop)
            }
            Shape::ConvexHull { points } => validate_hull(what, points),
            Shape::TriMesh {
                vertices,
                triangles,
            } => validate_mesh(what, vertices, triangles),
        }
    }

    /// Radius of the smallest ball about the shape's origin that contains it.
    ///
    /// ```
    /// use reach_collision::Shape;
    /// assert_eq!(Shape::sphere(0.2)?.bounding_radius(), 0.2);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn bounding_radius(&self) -> f64 {
        match self {
            Shape::Sphere { radius } => *radius,
            Shape::Cuboid { half_extents } => half_extents.norm(),
            Shape::Cylinder {
                radius,
                half_length,
            } => radius.hypot(*half_length),
            Shape::Capsule {
                radius,
                half_length,
            } => radius + half_length,
            Shape::ConvexHull { points }
            | Shape::TriMesh {
                vertices: points, ..
            } => points.iter().map(|p| p.coords.norm()).fold(0.0, f64::max),
        }
    }

    /// The shape's axis-aligned bounding box in its own frame, as (min, max) corners.
    ///
    /// ```
    /// use reach_collision::Shape;
    /// let (lo, hi) = Shape::capsule(0.1, 0.2)?.local_aabb();
    /// assert!((hi.z - 0.3).abs() < 1e-12 && lo.z == -hi.z && hi.x == 0.1);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn local_aabb(&self) -> (Point3<f64>, Point3<f64>) {
        let half = match self {
            Shape::Sphere { radius } => Vector3::repeat(*radius),
            Shape::Cuboid { half_extents } => *half_extents,
            Shape::Cylinder {
                radius,
                half_length,
            } => Vector3::new(*radius, *radius, *half_length),
            Shape::Capsule {
                radius,
                half_length,
            } => Vector3::new(*radius, *radius, radius + half_length),
            Shape::ConvexHull { points }
            | Shape::TriMesh {
                vertices: points, ..
            } => return hull_aabb(points),
        };
        (Point3::from(-half), Point3::from(half))
    }
}

fn hull_aabb(points: &[Point3<f64>]) -> (Point3<f64>, Point3<f64>) {
    let mut lo = Point3::from(Vector3::repeat(f64::INFINITY));
    let mut hi = Point3::from(Vector3::repeat(f64::NEG_INFINITY));
    for p in points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (lo, hi)
}

fn validate_hull(what: &str, points: &[Point3<f64>]) -> Result<(), CollisionError> {
    if points
        .iter()
        .any(|p| !p.coords.iter().all(|c| c.is_finite()))
    {
        return Err(CollisionError::NonFinitePose {
            what: format!("a point of {what}"),
        });
    }
    if points.len() < 4 || !spans_volume(points) || crate::convert::convex_hull(points).is_none() {
        return Err(CollisionError::EmptyGeometry {
            what: format!("{what} (its points span no volume)"),
        });
    }
    Ok(())
}

fn validate_mesh(
    what: &str,
    vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
) -> Result<(), CollisionError> {
    if let Some(i) = vertices
        .iter()
        .position(|p| !p.coords.iter().all(|c| c.is_finite()))
    {
        return Err(CollisionError::NonFinitePose {
            what: format!("vertex {i} of {what}"),
        });
    }
    if triangles.is_empty() {
        return Err(CollisionError::EmptyGeometry {
            what: format!("{what} (it has no triangles)"),
        });
    }
    let n = vertices.len();
    if let Some(t) = triangles
        .iter()
        .position(|t| t.iter().any(|&i| i as usize >= n))
    {
        return Err(CollisionError::InvalidMesh {
            what: what.to_owned(),
            message: format!("triangle {t} indexes past its {n} vertices"),
        });
    }
    Ok(())
}

/// Whether the points are not all on one plane (relative to their spread): the farthest
/// point from the first, the farthest from that line, and the farthest from that plane.
fn spans_volume(points: &[Point3<f64>]) -> bool {
    let p0 = points[0];
    let farthest =
        |score: &dyn Fn(&Point3<f64>) -> f64| points.iter().map(score).fold(0.0, f64::max);
    let pick = |score: &dyn Fn(&Point3<f64>) -> f64| {
        points
            .iter()
            .max_by(|a, b| score(a).total_cmp(&score(b)))
            .copied()
    };
    let Some(p1) = pick(&|p| (p - p0).norm()) else {
        return false;
    };
    let axis = p1 - p0;
    let Some(p2) = pick(&|p| (p - p0).cross(&axis).norm()) else {
        return false;
    };
    let normal = axis.cross(&(p2 - p0));
    let size = axis.norm();
    farthest(&|p| (p - p0).dot(&normal).abs()) > 1e-9 * size * size * size
}

/// A shape placed in a parent frame: a link frame for robot geometry, the scene's frame
/// for obstacles.
///
/// ```
/// use reach_collision::{Primitive, Shape};
/// use nalgebra::{Isometry3, Point3, Vector3};
/// let p = Primitive::new(Shape::sphere(0.1)?, Isometry3::translation(0.0, 0.0, 0.5));
/// assert_eq!(p.pose.translation.vector, Vector3::new(0.0, 0.0, 0.5));
/// let c = Primitive::capsule_between(Point3::new(0.0, 0.0, 0.0), Point3::new(0.0, 0.4, 0.0), 0.05)?;
/// assert!((c.pose * Point3::new(0.0, 0.0, 0.2) - Point3::new(0.0, 0.4, 0.0)).norm() < 1e-12);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    /// The solid.
    pub shape: Shape,
    /// Its pose in the parent frame (`parent_from_shape`).
    pub pose: Isometry3<f64>,
}

impl Primitive {
    /// `shape` at `pose` (`parent_from_shape`).
    ///
    /// ```
    /// use reach_collision::{Primitive, Shape};
    /// let p = Primitive::new(Shape::sphere(0.1)?, nalgebra::Isometry3::translation(1.0, 0.0, 0.0));
    /// assert_eq!(p.pose.translation.vector.x, 1.0);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn new(shape: Shape, pose: Isometry3<f64>) -> Primitive {
        Primitive { shape, pose }
    }

    /// `shape` at a pure translation in the parent frame.
    ///
    /// ```
    /// use reach_collision::{Primitive, Shape};
    /// let p = Primitive::at(Shape::sphere(0.1)?, [1.0, 2.0, 3.0]);
    /// assert_eq!(p.pose.translation.vector.y, 2.0);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn at(shape: Shape, translation: [f64; 3]) -> Primitive {
        Primitive::new(
            shape,
            Isometry3::translation(translation[0], translation[1], translation[2]),
        )
    }

    /// The capsule of `radius` around the segment from `a` to `b` (both in the parent
    /// frame); a sphere when the two points coincide.
    ///
    /// ```
    /// use reach_collision::{Primitive, Shape};
    /// use nalgebra::Point3;
    /// let c = Primitive::capsule_between(Point3::new(0.0, 0.0, -0.1), Point3::new(0.0, 0.0, -0.3), 0.05)?;
    /// assert!(matches!(c.shape, Shape::Capsule { half_length, .. } if (half_length - 0.1).abs() < 1e-12));
    /// assert!((c.pose.translation.vector.z + 0.2).abs() < 1e-12);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn capsule_between(
        a: Point3<f64>,
        b: Point3<f64>,
        radius: f64,
    ) -> Result<Primitive, CollisionError> {
        let axis = b - a;
        let half_length = 0.5 * axis.norm();
        let centre = nalgebra::center(&a, &b);
        let rotation =
            UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            });
        let shape = Shape::capsule(radius, half_length)?;
        let primitive = Primitive::new(
            shape,
            Isometry3::from_parts(Translation3::from(centre.coords), rotation),
        );
        primitive.validate("capsule")?;
        Ok(primitive)
    }

    /// Checks the shape and that the pose is finite; `what` names it in the error.
    ///
    /// ```
    /// use reach_collision::{Primitive, Shape};
    /// let p = Primitive::at(Shape::sphere(0.1)?, [f64::NAN, 0.0, 0.0]);
    /// assert!(p.validate("probe").is_err());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn validate(&self, what: &str) -> Result<(), CollisionError> {
        check_pose(what, &self.pose)?;
        self.shape.validate(what)
    }
}

/// Checks that a pose has only finite entries.
pub(crate) fn check_pose(what: &str, pose: &Isometry3<f64>) -> Result<(), CollisionError> {
    let finite = pose.translation.vector.iter().all(|v| v.is_finite())
        && pose.rotation.coords.iter().all(|v| v.is_finite());
    if finite {
        Ok(())
    } else {
        Err(CollisionError::NonFinitePose {
            what: format!("the pose of {what}"),
        })
    }
}
