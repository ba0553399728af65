//! How many MBM starts and goals each robot model calls in collision: the planning spheres
//! and the exact geometry (parry), for the built-in MBM Panda and the description-file one.
//!
//! ```text
//! cargo run --release --manifest-path benches/Cargo.toml -p reach-bench-planning --example mbm_validity [-- DIR [OVERSHOOT_M]]
//! ```
use reach_bench_planning::read_folder;
use reach_bench_planning::robot::{Description, Robot};
use std::path::Path;

fn main() -> Result<(), String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let f = root.join("collision/tests/fixtures/vamp_panda");
    let queries = std::env::args()
        .nth(1)
        .map_or(root.join("../shared/planning/mbm/queries"), Into::into);
    let files = read_folder(&queries)?;
    let d = Description {
        urdf: f.join("panda.urdf"),
        srdf: Some(f.join("panda.srdf")),
        packages: vec![("meshes".into(), f.join("meshes"))],
        base: "panda_link0".into(),
        tip: "panda_hand".into(),
        overshoot: std::env::args().nth(2).map_or(Ok(0.01), |o| {
            o.parse().map_err(|e| format!("overshoot: {e}"))
        })?,
        spheres: None,
    };
    for robot in [
        Robot::built_in(0.0, d.overshoot)?,
        Robot::from_description(&d, 0.0)?,
    ] {
        println!("{}", robot.label());
        let (mut spheres, mut exact, mut both) = ([0; 2], [0; 2], Vec::new());
        for (path, file) in &files {
            let mut s = robot.sphere_checker(&file.scene)?;
            let mut e = robot.exact_checker(&file.scene)?;
            for q in &file.queries {
                for (k, state) in [&q.start, &q.goal].into_iter().enumerate() {
                    let (sf, ef) = (s.is_free(state), e.is_free(state));
                    spheres[k] += usize::from(!sf);
                    exact[k] += usize::from(!ef);
                    if !ef {
                        both.push(format!(
                            "{} {}",
                            path.file_name().unwrap().to_string_lossy(),
                            ["start", "goal"][k]
                        ));
                    }
                }
            }
        }
        println!("  in collision (start, goal): spheres {spheres:?}, exact {exact:?}");
        println!("  exact collisions: {}", both.join(", "));
    }
    Ok(())
}
