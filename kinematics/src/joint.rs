use crate::KinematicsError;
use crate::math::{AxisKind, Frame, OriginRotation, rotate_columns};
use nalgebra::{IsometryMatrix3, Unit, Vector3};

/// How a joint moves.
///
/// ```
/// use reach_kinematics::{robots, JointKind};
/// assert!(robots::panda().joints().iter().all(|j| j.kind() == JointKind::Revolute));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum JointKind {
    /// Rotation about the axis, within position limits (rad).
    Revolute,
    /// Rotation about the axis without position limits.
    Continuous,
    /// Translation along the axis, within position limits (m).
    Prismatic,
}

impl JointKind {
    /// Whether the joint rotates (revolute or continuous).
    ///
    /// ```
    /// use reach_kinematics::JointKind;
    /// assert!(JointKind::Continuous.is_rotational());
    /// assert!(!JointKind::Prismatic.is_rotational());
    /// ```
    pub fn is_rotational(self) -> bool {
        !matches!(self, JointKind::Prismatic)
    }
}

/// Position limits and optional velocity and acceleration limits of one joint, in SI units
/// (rad or m, per second, per second squared).
///
/// ```
/// use reach_kinematics::{robots, JointLimits};
/// let j2 = *robots::panda().joints()[1].limits();
/// assert_eq!(j2, JointLimits::new(-1.7628, 1.7628).with_velocity(2.175).with_acceleration(7.5));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lowest position.
    pub lower: f64,
    /// Highest position.
    pub upper: f64,
    /// Largest speed, if known.
    pub velocity: Option<f64>,
    /// Largest acceleration, if known.
    pub acceleration: Option<f64>,
}

impl JointLimits {
    /// Position limits only.
    ///
    /// ```
    /// use reach_kinematics::JointLimits;
    /// let l = JointLimits::new(-1.0, 2.0);
    /// assert_eq!((l.lower, l.upper, l.velocity), (-1.0, 2.0, None));
    /// ```
    pub fn new(lower: f64, upper: f64) -> Self {
        JointLimits {
            lower,
            upper,
            velocity: None,
            acceleration: None,
        }
    }

    /// No position limits (what a continuous joint has).
    ///
    /// ```
    /// use reach_kinematics::JointLimits;
    /// assert!(JointLimits::unlimited().contains(1.0e9));
    /// ```
    pub fn unlimited() -> Self {
        JointLimits::new(f64::NEG_INFINITY, f64::INFINITY)
    }

    /// The same limits with a velocity limit.
    ///
    /// ```
    /// use reach_kinematics::JointLimits;
    /// assert_eq!(JointLimits::new(-1.0, 1.0).with_velocity(2.0).velocity, Some(2.0));
    /// ```
    pub fn with_velocity(mut self, velocity: f64) -> Self {
        self.velocity = Some(velocity);
        self
    }

    /// The same limits with an acceleration limit.
    ///
    /// ```
    /// use reach_kinematics::JointLimits;
    /// assert_eq!(JointLimits::new(-1.0, 1.0).with_acceleration(9.0).acceleration, Some(9.0));
    /// ```
    pub fn with_acceleration(mut self, acceleration: f64) -> Self {
        self.acceleration = Some(acceleration);
        self
    }

    /// Whether `value` lies within the position limits (bounds included).
    ///
    /// ```
    /// use reach_kinematics::JointLimits;
    /// let l = JointLimits::new(-1.0, 1.0);
    /// assert!(l.contains(1.0) && !l.contains(1.0 + 1e-12));
    /// ```
    pub fn contains(&self, value: f64) -> bool {
        value >= self.lower && value <= self.upper
    }

    pub(crate) fn validate(&self, joint: &str) -> Result<(), KinematicsError> {
        let bad = |reason: String| KinematicsError::InvalidLimits {
            joint: joint.to_owned(),
            reason,
        };
        if self.lower.is_nan() || self.upper.is_nan() {
            return Err(bad(format!(
                "bounds [{}, {}] contain NaN",
                self.lower, self.upper
            )));
        }
        if self.lower > self.upper {
            return Err(bad(format!(
                "lower bound {} is above upper bound {}",
                self.lower, self.upper
            )));
        }
        for (name, value) in [
            ("velocity", self.velocity),
            ("acceleration", self.acceleration),
        ] {
            if let Some(v) = value
                && (v.is_nan() || v < 0.0)
            {
                return Err(bad(format!("{name} limit {v} is negative or NaN")));
            }
        }
        Ok(())
    }
}

/// One moving joint of a [`Chain`](crate::Chain).
///
/// The joint's frame sits at `origin` in the previous joint's frame (or in the chain's base
/// frame for the first joint) and then moves by `q + offset` about or along `axis`, which is
/// expressed in the joint's own frame. Fixed joints never appear here: building a chain folds
/// them into the next joint's origin or into the tool transform.
///
/// ```
/// let chain = reach_kinematics::robots::panda();
/// let j3 = &chain.joints()[2];
/// assert_eq!((j3.name(), j3.origin().translation.y), ("panda_joint3", -0.316));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub(crate) name: String,
    pub(crate) kind: JointKind,
    pub(crate) axis: Unit<Vector3<f64>>,
    pub(crate) axis_kind: AxisKind,
    pub(crate) origin: IsometryMatrix3<f64>,
    pub(crate) origin_rotation: OriginRotation,
    pub(crate) origin_translation: [f64; 3],
    pub(crate) offset: f64,
    pub(crate) limits: JointLimits,
}

impl Joint {
    /// The joint's name (from the URDF, the builder, or `joint{i}` for DH rows).
    ///
    /// ```
    /// assert_eq!(reach_kinematics::robots::panda().joints()[6].name(), "panda_joint7");
    /// ```
    pub fn name(&self) -> &str {
        &self.name
    }

    /// How the joint moves.
    ///
    /// ```
    /// use reach_kinematics::{robots, JointKind};
    /// assert_eq!(robots::panda().joints()[0].kind(), JointKind::Revolute);
    /// ```
    pub fn kind(&self) -> JointKind {
        self.kind
    }

    /// The unit axis in the joint's own frame.
    ///
    /// ```
    /// use reach_kinematics::{robots, nalgebra::Vector3};
    /// assert_eq!(robots::panda().joints()[0].axis().into_inner(), Vector3::z());
    /// ```
    pub fn axis(&self) -> &Unit<Vector3<f64>> {
        &self.axis
    }

    /// Pose of the joint frame at zero motion, in the previous joint's frame.
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda();
    /// assert_eq!(chain.joints()[0].origin().translation.z, 0.333);
    /// ```
    pub fn origin(&self) -> &IsometryMatrix3<f64> {
        &self.origin
    }

    /// Constant added to the joint value before it moves the joint (a DH theta or d offset).
    ///
    /// ```
    /// use reach_kinematics::robots;
    /// // The seed's table turns joint 7 by -pi/4.
    /// assert_eq!(robots::panda_dh().joints()[6].offset(), -std::f64::consts::FRAC_PI_4);
    /// ```
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// The joint's limits.
    ///
    /// ```
    /// let chain = reach_kinematics::robots::panda();
    /// assert_eq!(chain.joints()[3].limits().upper, -0.0698);
    /// ```
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// `frame <- frame * origin * motion(value)`: the joint's frame from its parent's, where
    /// `value = q + offset` and `sin_cos` is its sine and cosine (unused for prismatic joints).
    #[inline]
    pub(crate) fn apply(&self, frame: &mut Frame, value: f64, sin_cos: (f64, f64)) {
        frame.translate_local(&self.origin_translation);
        self.origin_rotation.apply(frame);
        if self.kind.is_rotational() {
            rotate_columns(frame, self.axis_kind, sin_cos);
        } else {
            frame.translate_local(&self.axis.into_inner().map(|a| a * value).into());
        }
    }
}

/// Shortest axis taken for a direction rather than for a zero written with rounding noise.
const MIN_AXIS_NORM: f64 = 1e-9;

/// Checks a joint axis and returns it as a unit vector. Any finite axis longer than 1e-9 is
/// normalised, as KDL and MoveIt do (real files write `0 0.7071 0.7071` or `0 0 10`); a zero
/// or non-finite axis is an error.
pub(crate) fn unit_axis(
    joint: &str,
    axis: Vector3<f64>,
) -> Result<Unit<Vector3<f64>>, KinematicsError> {
    let norm = axis.norm();
    if !norm.is_finite() || norm < MIN_AXIS_NORM {
        return Err(KinematicsError::InvalidAxis {
            joint: joint.to_owned(),
            axis: [axis.x, axis.y, axis.z],
        });
    }
    Ok(Unit::new_normalize(axis))
}
