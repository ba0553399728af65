//! Shared set-up of the kinematics benchmarks: the Panda in reach and in the `k` crate, and
//! the random in-limit configurations both are measured on.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reach_kinematics::robots;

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

/// The Panda from the same URDF as `robots::panda()`, as a `k` serial chain from
/// `panda_joint1` to the tool point; checked against reach's forward kinematics, so a model
/// that `k` reads differently (it silently cuts a chain at an undeclared link) cannot slip
/// into a comparison.
pub fn k_panda() -> k::SerialChain<f64> {
    let path = std::env::temp_dir().join(format!("reach-bench-panda-{}.urdf", std::process::id()));
    std::fs::write(&path, robots::PANDA_URDF).expect("temp dir is writable");
    let chain = k::Chain::<f64>::from_urdf_file(&path).expect("k reads the Panda URDF");
    let _ = std::fs::remove_file(&path);
    let tip = chain.find("panda_hand_tcp_joint").expect("tcp joint");
    let root = chain.find("panda_joint1").expect("first joint");
    let arm = k::SerialChain::from_end_to_root(tip, root);
    assert_eq!(arm.dof(), 7, "k's Panda chain has 7 joints");
    let q = robots::PANDA_NEUTRAL;
    arm.set_joint_positions(&q).expect("in-limit configuration");
    let theirs = arm.end_transform().translation.vector;
    let chain = robots::panda();
    let ours = chain
        .forward_kinematics(&q, &mut chain.new_data())
        .expect("valid");
    let gap = (theirs - k::Vector3::from(ours.translation.vector.data.0[0])).norm();
    assert!(gap < 1e-9, "k's tool point is {gap} m from reach's");
    arm
}
