use std::path::PathBuf;

/// Everything that can go wrong while describing geometry, loading a scene or map, or
/// building a checker.
///
/// Checkers validate their whole input when they are built, so the hot queries
/// (`in_collision`, `is_free`, batch and edge checks) never fail: only the `Result`-returning
/// convenience calls on [`RobotChecker`](crate::RobotChecker) report a bad joint vector.
///
/// ```
/// use reach_collision::{CollisionError, Shape};
/// let err = Shape::sphere(-1.0).unwrap_err();
/// assert!(matches!(err, CollisionError::InvalidSize { .. }));
/// assert!(err.to_string().contains("-1"));
/// ```
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CollisionError {
    /// A size (radius, half extent, length, padding) that is zero, negative or not finite.
    #[error("{what} is {value}: sizes must be positive and finite")]
    InvalidSize {
        /// Which size, and of what.
        what: String,
        /// The value that was given.
        value: f64,
    },
    /// A pose, point or direction with a NaN or infinite entry, or a zero direction.
    #[error("{what} is not finite")]
    NonFinitePose {
        /// Which pose or point.
        what: String,
    },
    /// Geometry with nothing in it: a robot without bodies, a body without shapes, or a
    /// convex hull whose points span no volume.
    #[error("{what} is empty")]
    EmptyGeometry {
        /// What is empty.
        what: String,
    },
    /// A link or body name the robot does not have (in a body's attachment, an
    /// allowed-collision entry, or a detach request).
    #[error("the robot has no link or body named `{name}`")]
    UnknownLink {
        /// The name that was given.
        name: String,
    },
    /// A scene object name the scene does not have.
    #[error("the scene has no object named `{name}`")]
    UnknownObject {
        /// The name that was given.
        name: String,
    },
    /// Two bodies, or two scene objects, with the same name.
    #[error("the name `{name}` is used twice")]
    DuplicateName {
        /// The repeated name.
        name: String,
    },
    /// A line of a course map file that is not `block xmin ymin zmin xmax ymax zmax`, a
    /// `boundary` line, a comment or blank.
    #[error("map line {line}: {message}")]
    MapLine {
        /// The 1-based line number.
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// A scene or geometry description that does not parse or does not make sense.
    #[error("invalid {format} description: {message}")]
    Description {
        /// `json`, `toml` or the kind of file.
        format: &'static str,
        /// The parser's or the validator's message.
        message: String,
    },
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file that was asked for.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A triangle mesh whose triangles are inconsistent with its vertices.
    #[error("{what}: {message}")]
    InvalidMesh {
        /// Which mesh.
        what: String,
        /// What is wrong with it.
        message: String,
    },
    /// A mesh file named by a link's geometry that is missing.
    #[error("link `{link}`: mesh `{uri}` not found (looked for {path})")]
    MissingMesh {
        /// The link whose geometry names it.
        link: String,
        /// The file name as the description gives it (`package://...`, `file://...`, relative).
        uri: String,
        /// The path it resolved to.
        path: PathBuf,
    },
    /// A mesh file that exists but cannot be read or parsed, or has no triangles.
    #[error("link `{link}`: cannot read mesh `{uri}` at {path}: {message}")]
    UnreadableMesh {
        /// The link whose geometry names it.
        link: String,
        /// The file name as the description gives it.
        uri: String,
        /// The path that was read.
        path: PathBuf,
        /// What the mesh reader said.
        message: String,
    },
    /// A `package://NAME/...` URI whose package is in neither the caller's map nor the
    /// `ROS_PACKAGE_PATH` / `AMENT_PREFIX_PATH` search paths.
    #[error(
        "link `{link}`: unknown package `{package}` in `{uri}` (not in the package map, ROS_PACKAGE_PATH or AMENT_PREFIX_PATH)"
    )]
    UnknownPackage {
        /// The link whose geometry names it.
        link: String,
        /// The full URI.
        uri: String,
        /// The package name.
        package: String,
    },
    /// A file name scheme the loader does not read (`http://`, ...).
    #[error("link `{link}`: unsupported mesh URI `{uri}`")]
    UnsupportedUri {
        /// The link whose geometry names it.
        link: String,
        /// The URI.
        uri: String,
    },
    /// A URDF that does not parse, or a robot description inconsistent with it.
    #[error("invalid URDF {source_name}: {message}")]
    Urdf {
        /// The file (or `<string>`).
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// An SRDF that does not parse or lacks a required attribute.
    #[error("invalid SRDF {source_name}: {message}")]
    Srdf {
        /// The file (or `<string>`).
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// An SRDF element naming a link the robot does not have.
    #[error("SRDF `{element}` names link `{link}`, which the robot does not have")]
    SrdfUnknownLink {
        /// The element (`disable_collisions`, `chain`, `end_effector`, ...).
        element: String,
        /// The link name.
        link: String,
    },
    /// A shape a backend cannot check (a mesh in the sphere backend before it can cover
    /// meshes).
    #[error("body `{body}`: the {backend} backend cannot check a {shape}")]
    UnsupportedShape {
        /// The backend.
        backend: &'static str,
        /// The body holding the shape.
        body: String,
        /// The kind of shape.
        shape: &'static str,
    },
    /// A joint vector the chain rejects (wrong length, NaN), or another kinematics failure.
    #[error(transparent)]
    Kinematics(#[from] reach_kinematics::KinematicsError),
    /// A scene or geometry object whose `type` names no shape this crate knows.
    #[error(
        "{object} has unknown shape type `{kind}` (known: box, sphere, cylinder, capsule, convex_hull, point_cloud)"
    )]
    UnknownShapeType {
        /// The object, by name (or by its place when it has none).
        object: String,
        /// The type that was given.
        kind: String,
    },
}

/// Checks that `value` is a positive, finite size.
pub(crate) fn positive(what: impl Fn() -> String, value: f64) -> Result<f64, CollisionError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(CollisionError::InvalidSize {
            what: what(),
            value,
        })
    }
}

/// Checks that `value` is a finite size that may be zero (padding, margins).
pub(crate) fn non_negative(what: impl Fn() -> String, value: f64) -> Result<f64, CollisionError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(CollisionError::InvalidSize {
            what: what(),
            value,
        })
    }
}
