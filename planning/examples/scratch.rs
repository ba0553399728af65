//! scratch
#[path = "../tests/common/mod.rs"]
mod common;
use common::*;
use reach_planning::*;

fn main() {
    let world = door7();
    let arm = PlanarArm::new();
    for (steps, escapes, walk) in [(20, 200, 50), (20, 500, 100)] {
        let t0 = std::time::Instant::now();
        for seed in 0..5 {
            let apf = PotentialFieldOptions {
                influence: 0.3,
                repulsive_gain: 0.05,
                stall_iterations: steps,
                max_escapes: escapes,
                random_walk_steps: walk,
                ..Default::default()
            };
            let mut p = PotentialField::new(apf, |q: &[f64]| world.clearance(q)).unwrap();
            let mut stop = Termination::iterations(200_000);
            let r = p.solve(
                &world.problem(),
                &mut |q: &[f64]| !world.blocked(q, JOINT_PAD),
                &mut rng(seed),
                &mut stop,
            );
            print!(
                "door {steps} {escapes} {walk} seed {seed}: {:?} it {} | ",
                r.as_ref().map(|p| p.len()),
                stop.iterations_used()
            );
            let apf = PotentialFieldOptions {
                influence: 0.15,
                repulsive_gain: 0.02,
                stall_iterations: steps,
                max_escapes: escapes,
                random_walk_steps: walk,
                ..Default::default()
            };
            let mut p = PotentialField::new(apf, |q: &[f64]| arm.clearance(q) - ARM_PAD).unwrap();
            let mut stop = Termination::iterations(200_000);
            let r = p.solve(
                &arm.problem(),
                &mut |q: &[f64]| arm.valid(q, ARM_PAD),
                &mut rng(seed),
                &mut stop,
            );
            println!(
                "arm: {:?} it {}",
                r.as_ref().map(|p| p.len()),
                stop.iterations_used()
            );
        }
        println!("{:?}", t0.elapsed());
    }
}
