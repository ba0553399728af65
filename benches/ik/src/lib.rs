//! Shared set-up of the IK benchmarks: the TRAC-IK style target set, the Panda in the `k`
//! crate, the success test and the statistics every solver is reported with.

use nalgebra::Isometry3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reach_ik::distance_and_angle;
use reach_kinematics::{Chain, ChainData, robots};
use std::time::Duration;

/// Position tolerance of a success (m).
pub const TOLERANCE_M: f64 = 1e-5;
/// Angle tolerance of a success (rad).
pub const TOLERANCE_RAD: f64 = 1e-5;
/// Time budget of one solve: a slower solve is a failure.
pub const BUDGET: Duration = Duration::from_millis(5);

/// `n` uniformly random in-limit Panda configurations from a fixed seed.
pub fn random_configurations(n: usize, seed: u64) -> Vec<[f64; 7]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            std::array::from_fn(|i| {
                rng.random_range(robots::PANDA_LOWER[i]..=robots::PANDA_UPPER[i])
            })
        })
        .collect()
}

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

/// The Panda URDF for `k`: the bundled one, which joins `panda_joint8` to a `panda_link8`
/// it never declares. reach accepts that; `k` then silently cuts the chain at the hand (a
/// serial chain with no moving joint), so the missing empty link is added.
fn urdf_for_k() -> String {
    let urdf = robots::PANDA_URDF;
    if urdf.contains("<link name=\"panda_link8\"") {
        return urdf.to_owned();
    }
    urdf.replacen(
        "<joint name=\"panda_joint8\"",
        "<link name=\"panda_link8\"/>\n  <joint name=\"panda_joint8\"",
        1,
    )
}

/// The Panda from the same URDF as `robots::panda()`, as a `k` serial chain from
/// `panda_joint1` to the tool point; checked against reach's forward kinematics.
pub fn k_panda() -> k::SerialChain<f64> {
    let path =
        std::env::temp_dir().join(format!("reach-bench-ik-panda-{}.urdf", std::process::id()));
    std::fs::write(&path, urdf_for_k()).expect("temp dir is writable");
    let chain = k::Chain::<f64>::from_urdf_file(&path).expect("k reads the Panda URDF");
    let _ = std::fs::remove_file(&path);
    let tip = chain.find("panda_hand_tcp_joint").expect("tcp joint");
    let root = chain.find("panda_joint1").expect("first joint");
    let arm = k::SerialChain::from_end_to_root(tip, root);
    assert_eq!(arm.dof(), 7, "k's Panda chain has 7 joints");
    let q = robots::PANDA_NEUTRAL;
    arm.set_joint_positions(&q).expect("in-limit configuration");
    let theirs = arm.end_transform();
    let ours = robots::panda()
        .forward_kinematics(&q, &mut robots::panda().new_data())
        .expect("valid");
    let gap =
        (theirs.translation.vector - k::Vector3::from(ours.translation.vector.data.0[0])).norm();
    assert!(gap < 1e-9, "k's tool point is {gap} m from reach's");
    arm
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
