//! Shared set-up of the IK benchmarks: the TRAC-IK style target set, the Panda in the `k`
//! crate, the success test and the statistics every solver is reported with.

use nalgebra::Isometry3;
use reach_ik::distance_and_angle;
use reach_kinematics::{Chain, ChainData};
use std::time::Duration;

/// Position tolerance of a success (m).
pub const TOLERANCE_M: f64 = 1e-5;
/// Angle tolerance of a success (rad).
pub const TOLERANCE_RAD: f64 = 1e-5;
/// Time budget of one solve: a slower solve is a failure.
pub const BUDGET: Duration = Duration::from_millis(5);

pub use reach_bench_kinematics::{k_panda, random_configurations};

/// The tool poses of `configurations` on `chain`.
pub fn poses(chain: &Chain, configurations: &[[f64; 7]]) -> Vec<Isometry3<f64>> {
    let mut data = chain.new_data();
    configurations
        .iter()
        .map(|q| {
            chain
                .forward_kinematics(q, &mut data)
                .expect("in-limit configuration")
        })
        .collect()
}

/// Whether `q` solves `target` by the protocol: within the limits and the tolerances. Returns
/// the position error too.
pub fn check(
    chain: &Chain,
    data: &mut ChainData,
    q: &[f64],
    target: &Isometry3<f64>,
) -> (bool, f64) {
    match chain.forward_kinematics(q, data) {
        Ok(pose) => {
            let (d, a) = distance_and_angle(&pose, target);
            (
                d <= TOLERANCE_M && a <= TOLERANCE_RAD && chain.within_limits(q),
                d,
            )
        }
        Err(_) => (false, f64::INFINITY),
    }
}

/// A pose in `k`'s nalgebra (0.30), through plain arrays.
pub fn to_k(pose: &Isometry3<f64>) -> k::Isometry3<f64> {
    let t = pose.translation.vector;
    let q = pose.rotation.as_ref().coords; // (i, j, k, w)
    k::Isometry3::from_parts(
        k::Translation3::new(t.x, t.y, t.z),
        k::UnitQuaternion::from_quaternion(k::nalgebra::Quaternion::new(q[3], q[0], q[1], q[2])),
    )
}

/// Success rate and timing of one solver over one target set.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Fraction of targets solved within tolerance, limits and budget.
    pub success_rate: f64,
    /// Mean time per solve, failures included (us).
    pub mean_us: f64,
    /// Median time (us).
    pub median_us: f64,
    /// 95th percentile time (us).
    pub p95_us: f64,
    /// Largest position error of the returned configurations over all targets (m).
    pub max_position_error_m: f64,
}

/// Summarises per-solve times (us), successes and position errors.
pub fn summarise(mut times_us: Vec<f64>, successes: usize, max_position_error_m: f64) -> Summary {
    let n = times_us.len().max(1);
    times_us.sort_by(f64::total_cmp);
    let at = |p: f64| {
        times_us
            .get(((n as f64 * p).ceil() as usize).saturating_sub(1))
            .copied()
            .unwrap_or(0.0)
    };
    Summary {
        success_rate: successes as f64 / n as f64,
        mean_us: times_us.iter().sum::<f64>() / n as f64,
        median_us: at(0.5),
        p95_us: at(0.95),
        max_position_error_m,
    }
}
