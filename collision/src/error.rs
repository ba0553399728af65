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
