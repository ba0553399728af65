//! What a sphere checker for a new scene costs: built anew (robot model and obstacles) or
//! copied from the robot's checker and moved to the scene (`RobotChecker::set_scene`, which
//! builds only the obstacles), over the MBM scenes with the built-in MBM Panda.
//!
//! ```text
//! cargo run --release --manifest-path benches/Cargo.toml -p reach-bench-planning --example mbm_scene_setup [-- DIR]
//! ```
use reach_bench_planning::mbm;
use reach_bench_planning::read_folder;
use reach_bench_planning::robot::Robot;
use reach_collision::{RobotChecker, SphereChecker, SphereOptions, panda};
use std::path::Path;
use std::time::Instant;

fn median(mut ms: Vec<f64>) -> f64 {
    ms.sort_by(f64::total_cmp);
    ms[ms.len() / 2]
}

fn main() -> Result<(), String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let queries = std::env::args()
        .nth(1)
        .map_or(root.join("../shared/planning/mbm/queries"), Into::into);
    let files = read_folder(&queries)?;
    if files.is_empty() {
        return Err(format!("no query files in {}", queries.display()));
    }
    let robot = Robot::built_in(0.0, mbm::BUILT_IN_OVERSHOOT)?;
    let geometry = panda::mbm_geometry().map_err(|e| e.to_string())?;
    let options = SphereOptions {
        overshoot: mbm::BUILT_IN_OVERSHOOT,
        ..Default::default()
    };
    let (mut built, mut moved) = (Vec::new(), Vec::new());
    for (_, file) in &files {
        let t0 = Instant::now();
        let checker = RobotChecker::<SphereChecker>::new(
            robot.chain().clone(),
            geometry.clone(),
            file.scene.clone(),
            options.clone(),
        )
        .map_err(|e| e.to_string())?;
        built.push(t0.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box(checker);
        let t0 = Instant::now();
        let checker = robot.sphere_checker(&file.scene)?;
        moved.push(t0.elapsed().as_secs_f64() * 1e3);
        std::hint::black_box(checker);
    }
    println!(
        "{} scenes, {} spheres: median {:.3} ms a new build, {:.3} ms a copy moved to the scene",
        files.len(),
        robot.sphere_count(),
        median(built),
        median(moved)
    );
    Ok(())
}
