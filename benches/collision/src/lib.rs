//! Shared set-up of the collision benchmarks: the Panda in the built-in stacking scene behind
//! the sphere and parry backends, random in-limit configurations, and a collision-free edge.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reach_collision::{Backend, RobotChecker, panda, stacking_scene};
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

/// The Panda (fingers open, wrist camera) in the stacking scene of the blue base frame,
/// behind backend `B` with its default options.
pub fn stacking_checker<B: Backend>() -> RobotChecker<B> {
    let geometry = panda::geometry(&Default::default()).expect("the Panda geometry is valid");
    RobotChecker::new(
        robots::panda(),
        geometry,
        stacking_scene(),
        B::Options::default(),
    )
    .expect("the built-in scene is valid")
}

/// A collision-free edge of the shared planning queries: neutral to the pre-grasp pose over
/// static block 0 (`neutral->pregrasp_0`), a long sweep over the platforms.
pub const FREE_EDGE: ([f64; 7], [f64; 7]) = (
    robots::PANDA_NEUTRAL,
    [
        -0.051792714253663164,
        -0.13490138104393842,
        0.25043319504037137,
        -2.159384671676829,
        0.03716096452323523,
        2.0283692003532305,
        0.9654333333333334,
    ],
);

/// `n` configurations evenly spaced after `from` up to `to` (stride 7), as a planner's
/// motion check visits them.
pub fn edge_configurations(from: &[f64; 7], to: &[f64; 7], n: usize) -> Vec<f64> {
    (1..=n)
        .flat_map(|k| {
            let t = k as f64 / n as f64;
            (0..7).map(move |j| from[j] + t * (to[j] - from[j]))
        })
        .collect()
}
