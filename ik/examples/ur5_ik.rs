//! Inverse kinematics for a robot without a closed-form solver here: the UR5-class arm of
//! `kinematics/robots/ur5.urdf`. `default_solver` gives it damped least squares with random
//! restarts; seeding from many configurations finds the arm's distinct solutions (up to
//! eight, shoulder, elbow and wrist each on either side); velocity IK turns a tool twist into
//! joint speeds.
//!
//! `cargo run --release -p reach-ik --example ur5_ik`

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use reach_ik::nalgebra::Vector3;
use reach_ik::{
    IkSolver, LevenbergMarquardt, VelocityIk, VelocityMethod, VelocityTarget, default_solver,
    distance_and_angle,
};
use reach_kinematics::Chain;
use std::error::Error;
use std::f64::consts::{PI, TAU};
use std::sync::Arc;

const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../kinematics/robots/ur5.urdf");

fn main() -> Result<(), Box<dyn Error>> {
    let chain = Arc::new(Chain::from_urdf_file(URDF, "base_link", "tool0")?);
    let mut data = chain.new_data();

    // A reachable target: tool0's pose at a configuration within the limits.
    let reference = [0.4, -1.3, 1.6, -1.9, -1.57, 0.3];
    let target = chain.forward_kinematics(&reference, &mut data)?;
    let p = target.translation.vector;
    println!("target: tool0 at ({:.4}, {:.4}, {:.4}) m", p.x, p.y, p.z);

    // Not a Panda, so `default_solver` is Restarts<LevenbergMarquardt> (tolerance 1e-5).
    let mut solver = default_solver(chain.clone());
    let mut q = vec![0.0; 6];
    let report = solver.solve(&target, &chain.mid_limits(), &mut q)?;
    let reached = chain.forward_kinematics(&q, &mut data)?;
    let (metres, radians) = distance_and_angle(&reached, &target);
    println!(
        "default solver from mid-limits: {} iterations, {} restarts, {metres:.1e} m, {radians:.1e} rad",
        report.iterations, report.restarts
    );
    println!("  q = {q:+.4?}");

    // Every joint turns +-2 pi, so each solution repeats every full turn: wrap into (-pi, pi]
    // and keep the distinct ones.
    let mut lm = LevenbergMarquardt::new(chain.clone());
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut seed = vec![0.0; 6];
    let mut solutions: Vec<Vec<f64>> = Vec::new();
    for _ in 0..400 {
        seed.iter_mut()
            .for_each(|s| *s = rand::RngExt::random_range(&mut rng, -PI..PI));
        if lm.solve(&target, &seed, &mut q).is_err() {
            continue;
        }
        let wrapped: Vec<f64> = q.iter().map(|v| PI - (PI - v).rem_euclid(TAU)).collect();
        let known = solutions
            .iter()
            .any(|s| s.iter().zip(&wrapped).all(|(a, b)| (a - b).abs() < 1e-4));
        if !known {
            solutions.push(wrapped);
        }
    }
    solutions.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!(
        "{} distinct solutions from 400 random seeds (wrapped into (-pi, pi]):",
        solutions.len()
    );
    for s in &solutions {
        let err = distance_and_angle(&chain.forward_kinematics(s, &mut data)?, &target);
        println!("  {s:+.4?}  {:.1e} m", err.0);
    }

    // Velocity IK: move the tool straight down at 0.1 m/s, orientation held.
    let mut velocity = VelocityIk::new(chain.clone());
    let twist = VelocityTarget::new(Vector3::new(0.0, 0.0, -0.1), Vector3::zeros());
    let mut dq = vec![0.0; 6];
    velocity.solve(&reference, &twist, VelocityMethod::PseudoInverse, &mut dq)?;
    let jacobian = chain.jacobian(&reference, &mut data)?;
    let achieved = jacobian * reach_ik::nalgebra::DVector::from_column_slice(&dq);
    println!("joint speeds for 0.1 m/s down: {dq:+.4?} rad/s");
    println!("  tool twist they give: {:+.4?}", achieved.as_slice());
    Ok(())
}
