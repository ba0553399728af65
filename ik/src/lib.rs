#![doc = include_str!("../README.md")]

mod batch;
mod cartesian;
mod error;
mod gradient;
mod hybrid;
mod linalg;
mod lm;
mod multi;
mod orientation;
mod panda;
mod restarts;
mod solver;
mod tasks;
mod velocity;

pub use batch::{BatchSeeds, solve_batch};
pub use cartesian::{CartesianOptions, JointPath, cartesian_path};
pub use error::IkError;
pub use gradient::{GradientDescent, GradientDescentOptions};
pub use hybrid::{PandaSolver, PandaSolverOptions, default_solver};
pub use lm::{LevenbergMarquardt, LmOptions};
pub use multi::{PoseFreedom, PoseGoal, PoseGoalOptions, SolveAllOptions};
pub use orientation::{
    Pose, displacement_and_axis, distance_and_angle, pose_error, rotation_angle, rotation_error,
    rotation_vector, skew_axis,
};
pub use panda::{MAX_PANDA_SOLUTIONS, PandaIk, PandaIkOptions, PandaSolutions};
pub use restarts::{RestartOptions, Restarts};
pub use solver::{IkReport, IkSolver, Tolerance, target_from_matrix};
pub use tasks::{JointCentring, ManipulabilityGradient, ReferenceConfiguration, SecondaryTask};
pub use velocity::{VelocityIk, VelocityMethod, VelocityTarget};

/// The linear-algebra crate whose types appear in this crate's signatures (poses, Jacobians).
pub use nalgebra;
/// The kinematics crate whose [`Chain`](reach_kinematics::Chain) every solver owns.
pub use reach_kinematics;
