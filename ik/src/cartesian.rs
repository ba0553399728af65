//! Straight-line Cartesian motion: IK along a line with interpolated orientation.

use crate::IkError;
use crate::orientation::{Pose, rotation_vector};
use crate::solver::{IkSolver, Limits, check_target};
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion};

/// Options of [`cartesian_path`].
///
/// ```
/// let o = reach_ik::CartesianOptions::default();
/// assert_eq!((o.max_step, o.max_angle_step, o.max_joint_jump), (0.005, 0.05, 0.3));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianOptions {
    /// Longest tool translation between consecutive waypoints (m).
    pub max_step: f64,
    /// Largest tool rotation between consecutive waypoints (rad).
    pub max_angle_step: f64,
    /// Largest change of any joint between consecutive waypoints (rad, or m for prismatic
    /// joints); a bigger one means the IK switched branch, and is an error.
    pub max_joint_jump: f64,
}

impl Default for CartesianOptions {
    fn default() -> Self {
        CartesianOptions {
            max_step: 0.005,
            max_angle_step: 0.05,
            max_joint_jump: 0.3,
        }
    }
}

impl CartesianOptions {
    fn check(&self) -> Result<(), IkError> {
        for (name, v) in [
            ("max_step", self.max_step),
            ("max_angle_step", self.max_angle_step),
            ("max_joint_jump", self.max_joint_jump),
        ] {
            if v == 0.0 {
                return Err(IkError::ZeroBudget { what: name });
            }
            if !(v.is_finite() && v > 0.0) {
                return Err(IkError::InvalidOption {
                    name,
                    reason: format!("{v} is not a positive finite number"),
                });
            }
        }
        Ok(())
    }
}

/// Joint configurations along a path: a flat buffer with one row of `dof` values per
/// waypoint, the start first.
///
/// ```
/// let path = reach_ik::JointPath::from_flat(2, vec![0.0, 0.0, 0.5, 1.0]).unwrap();
/// assert_eq!(path.len(), 2);
/// assert_eq!(path.get(1), Some(&[0.5, 1.0][..]));
/// assert_eq!(path.last(), path.get(1));
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointPath {
    dof: usize,
    values: Vec<f64>,
}

impl JointPath {
    /// A path from a flat buffer of `dof`-value rows; `None` if `dof` is zero or does not
    /// divide the buffer's length.
    ///
    /// ```
    /// assert!(reach_ik::JointPath::from_flat(3, vec![0.0; 4]).is_none());
    /// ```
    pub fn from_flat(dof: usize, values: Vec<f64>) -> Option<Self> {
        (dof > 0 && values.len().is_multiple_of(dof)).then_some(JointPath { dof, values })
    }

    /// Values per waypoint.
    ///
    /// ```
    /// assert_eq!(reach_ik::JointPath::from_flat(7, vec![]).unwrap().dof(), 7);
    /// ```
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Number of waypoints.
    ///
    /// ```
    /// assert_eq!(reach_ik::JointPath::from_flat(1, vec![1.0, 2.0, 3.0]).unwrap().len(), 3);
    /// ```
    pub fn len(&self) -> usize {
        self.values.len().checked_div(self.dof).unwrap_or(0)
    }

    /// Whether the path has no waypoint.
    ///
    /// ```
    /// assert!(reach_ik::JointPath::default().is_empty());
    /// ```
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Waypoint `i`.
    ///
    /// ```
    /// let p = reach_ik::JointPath::from_flat(1, vec![4.0]).unwrap();
    /// assert_eq!((p.get(0), p.get(1)), (Some(&[4.0][..]), None));
    /// ```
    pub fn get(&self, i: usize) -> Option<&[f64]> {
        self.values.get(i * self.dof..(i + 1) * self.dof)
    }

    /// The last waypoint.
    ///
    /// ```
    /// assert_eq!(reach_ik::JointPath::default().last(), None);
    /// ```
    pub fn last(&self) -> Option<&[f64]> {
        self.len().checked_sub(1).and_then(|i| self.get(i))
    }

    /// The waypoints in order.
    ///
    /// ```
    /// let p = reach_ik::JointPath::from_flat(2, vec![0.0, 1.0, 2.0, 3.0]).unwrap();
    /// assert_eq!(p.iter().map(|w| w[1]).collect::<Vec<_>>(), vec![1.0, 3.0]);
    /// ```
    pub fn iter(&self) -> impl Iterator<Item = &[f64]> {
        self.values.chunks_exact(self.dof.max(1))
    }

    /// All values, waypoint after waypoint.
    ///
    /// ```
    /// let p = reach_ik::JointPath::from_flat(1, vec![0.5]).unwrap();
    /// assert_eq!(p.as_flat(), &[0.5]);
    /// ```
    pub fn as_flat(&self) -> &[f64] {
        &self.values
    }
}

/// Moves the tool from its pose at `start` to `target` along a straight line, with the
/// orientation interpolated at constant angular rate about one axis, in steps no longer than
/// the options allow. Each waypoint's IK is seeded with the previous one. Returns every
/// waypoint, `start` first and the solution for `target` last.
///
/// A solver that follows its seed continuously suits this best:
/// [`LevenbergMarquardt`](crate::LevenbergMarquardt) converges in two or three iterations
/// per step. A step whose IK fails is [`IkError::PathStep`]; a joint moving more than
/// `max_joint_jump` in one step (a branch switch) is [`IkError::JointJump`].
///
/// ```
/// use nalgebra::{Isometry3, Vector3};
/// use reach_ik::{CartesianOptions, LevenbergMarquardt, cartesian_path};
/// use reach_kinematics::robots;
/// let chain = robots::panda();
/// let start = robots::PANDA_NEUTRAL;
/// let here = chain.forward_kinematics(&start, &mut chain.new_data())?;
/// let target = Isometry3::translation(0.0, 0.1, -0.1) * here; // 14 cm down and sideways
/// let mut lm = LevenbergMarquardt::new(chain.clone());
/// let path = cartesian_path(&mut lm, &start, &target, &CartesianOptions::default())?;
/// assert!(path.len() >= 30);
/// let end = chain.forward_kinematics(path.last().unwrap(), &mut chain.new_data())?;
/// assert!((end.translation.vector - target.translation.vector).norm() < 1e-5);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn cartesian_path(
    solver: &mut dyn IkSolver,
    start: &[f64],
    target: &Isometry3<f64>,
    options: &CartesianOptions,
) -> Result<JointPath, IkError> {
    options.check()?;
    let goal = check_target(target)?;
    let chain = solver.chain().clone();
    Limits::new(&chain, solver.lower_limits(), solver.upper_limits())?.check_seed(&chain, start)?;
    let origin = chain
        .forward_kinematics(start, &mut chain.new_data())
        .map_err(|source| IkError::InvalidSeed { source })?;
    let shift = goal.position() - origin.translation.vector;
    let turn = rotation_vector(
        &(origin.rotation.to_rotation_matrix().transpose() * goal.rotation).into_inner(),
    );
    let steps = step_count(shift.norm(), turn.norm(), options)?;
    let dof = chain.dof();
    let mut values = Vec::with_capacity((steps + 1) * dof);
    values.extend_from_slice(start);
    let mut q = vec![0.0; dof];
    for k in 1..=steps {
        let s = k as f64 / steps as f64;
        let pose = Isometry3::from_parts(
            Translation3::from(origin.translation.vector + shift * s),
            origin.rotation * UnitQuaternion::from_rotation_matrix(&Rotation3::new(turn * s)),
        );
        let pose = if k == steps { *target } else { pose };
        let previous = &values[(k - 1) * dof..k * dof];
        solver
            .solve(&pose, previous, &mut q)
            .map_err(|e| IkError::PathStep {
                step: k,
                source: Box::new(e),
            })?;
        check_jump(previous, &q, k, options.max_joint_jump)?;
        values.extend_from_slice(&q);
    }
    Ok(JointPath { dof, values })
}

/// Waypoints needed so that no step exceeds the options' translation and rotation limits.
fn step_count(distance: f64, angle: f64, options: &CartesianOptions) -> Result<usize, IkError> {
    let steps = (distance / options.max_step)
        .max(angle / options.max_angle_step)
        .ceil()
        .max(1.0);
    // Millions of waypoints would exhaust memory: that is a caller's mistake, not a path.
    if steps > 1e6 {
        return Err(IkError::InvalidOption {
            name: "max_step",
            reason: format!("the path would need {steps:e} steps"),
        });
    }
    Ok(steps as usize)
}

fn check_jump(previous: &[f64], q: &[f64], step: usize, limit: f64) -> Result<(), IkError> {
    let worst = previous
        .iter()
        .zip(q)
        .map(|(a, b)| (a - b).abs())
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(&b.1));
    match worst {
        Some((joint, jump)) if jump > limit => Err(IkError::JointJump {
            step,
            joint,
            jump,
            limit,
        }),
        _ => Ok(()),
    }
}
