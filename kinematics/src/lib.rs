#![doc = include_str!("../README.md")]

mod builder;
mod chain;
mod dh;
mod error;
mod extra;
mod joint;
mod math;
pub mod robots;
mod urdf;

pub use builder::{ChainBuilder, JointSpec};
pub use chain::{Chain, ChainData, Link};
pub use dh::{DhConvention, DhRow};
pub use error::KinematicsError;
pub use extra::{ExtraFrame, ExtraJoint, JointSource};
pub use joint::{Joint, JointKind, JointLimits};
/// The linear-algebra crate whose types appear in this crate's signatures.
pub use nalgebra;

use nalgebra::{DMatrix, Dim, Matrix, Matrix6, Storage, U6};

/// Yoshikawa's manipulability of a 6-row Jacobian: sqrt(det(J J^T)), or sqrt(det(J^T J)) when
/// it has fewer than six columns. Zero at a singularity.
///
/// ```
/// use reach_kinematics::{manipulability, nalgebra::Matrix6};
/// assert!((manipulability(&Matrix6::<f64>::identity()) - 1.0).abs() < 1e-12);
/// assert_eq!(manipulability(&Matrix6::<f64>::zeros()), 0.0);
/// ```
pub fn manipulability<C: Dim, S: Storage<f64, U6, C>>(jacobian: &Matrix<f64, U6, C, S>) -> f64 {
    let n = jacobian.ncols();
    let det = if n >= 6 {
        Matrix6::from_fn(|r, c| jacobian.row(r).dot(&jacobian.row(c))).determinant()
    } else {
        DMatrix::from_fn(n, n, |r, c| jacobian.column(r).dot(&jacobian.column(c))).determinant()
    };
    det.max(0.0).sqrt()
}
