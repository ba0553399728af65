//! Scene files: overriding fields from TOML, and typed errors for bad files.

use reach_stacking::scene::{SceneConfig, SceneError, Team};
use reach_stacking::sim::{SimError, World};
use std::path::PathBuf;

fn temp_file(name: &str, text: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("reach-stacking-{}-{name}", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_file_overrides_only_the_fields_it_names() {
    let path = temp_file(
        "override.toml",
        "robots = [\"blue\", \"red\"]\n\n[turntable]\nrate = -0.2\n\n[blocks]\ndynamic_count = 4\n\n[red]\nbase = [0.0, -1.0, 0.0]\n",
    );
    let scene = SceneConfig::load(&path).unwrap();
    std::fs::remove_file(&path).ok();
    assert_eq!(scene.robots, vec![Team::Blue, Team::Red]);
    assert_eq!(scene.turntable.rate, -0.2);
    assert_eq!(scene.blocks.dynamic_count, 4);
    assert_eq!(scene.red.base, [0.0, -1.0, 0.0]);
    let defaults = SceneConfig::default();
    assert_eq!(scene.red.goal_platform, defaults.red.goal_platform);
    assert_eq!(scene.blue, defaults.blue);
    assert_eq!(scene.blocks.size, 0.0508);
    let world = World::new(&scene, 2).unwrap();
    assert_eq!(world.teams(), vec![Team::Blue, Team::Red]);
    assert_eq!(world.blocks().len(), 12);
}

#[test]
fn the_defaults_round_trip_through_toml() {
    let text = SceneConfig::default().to_toml_string();
    assert!(text.contains("[turntable]") && text.contains("rate = 0.0523"));
    assert_eq!(
        SceneConfig::from_toml_str(&text).unwrap(),
        SceneConfig::default()
    );
}

#[test]
fn bad_files_are_typed_errors() {
    let missing = std::env::temp_dir().join("reach-stacking-no-such-scene.toml");
    assert!(matches!(
        SceneConfig::load(&missing),
        Err(SceneError::Io { .. })
    ));

    let broken = temp_file("broken.toml", "[turntable\nrate = 1");
    let err = SceneConfig::load(&broken).unwrap_err();
    std::fs::remove_file(&broken).ok();
    assert!(
        matches!(&err, SceneError::Parse { path: Some(p), .. } if p == &broken),
        "{err}"
    );
    assert!(
        err.to_string().contains("reach-stacking"),
        "the message names the file: {err}"
    );

    for (text, what) in [
        ("[turntable]\nrat = 1.0", "an unknown field"),
        ("[blocks]\nsize = \"big\"", "a wrong type"),
        ("robots = [\"green\"]", "an unknown team"),
    ] {
        assert!(
            matches!(
                SceneConfig::from_toml_str(text),
                Err(SceneError::Parse { .. })
            ),
            "{what}"
        );
    }
    let invalid = |text: &str| match SceneConfig::from_toml_str(text) {
        Err(SceneError::Invalid { field, .. }) => field,
        other => panic!("{text}: {other:?}"),
    };
    assert_eq!(invalid("[blocks]\nsize = -0.05"), "blocks.size");
    assert_eq!(invalid("[physics]\ndt = 0.5"), "physics.dt");
    assert_eq!(invalid("[noise]\ndropout = 1.5"), "noise.dropout");
    assert_eq!(
        invalid("[blocks]\nstatic_per_team = 5"),
        "blocks.static_per_team"
    );
    assert_eq!(
        invalid(
            "[camera]\nee_from_camera = [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]"
        ),
        "camera.ee_from_camera"
    );

    let mut scene = SceneConfig::default();
    scene.gripper.max_force = f64::NAN;
    assert!(matches!(
        World::new(&scene, 0),
        Err(SimError::Scene(SceneError::Invalid { .. }))
    ));
    scene = SceneConfig::default();
    scene.robots = vec![];
    let world = World::new(&scene, 0).unwrap();
    assert!(matches!(
        world.robot_state(Team::Blue),
        Err(SimError::NoRobot { team: Team::Blue })
    ));
}

#[test]
fn a_listed_placement_spawns_the_blocks_where_listed_and_stays_on_the_platform() {
    use reach_stacking::spawn::{BlockKind, spawn_blocks};
    let text = "[blocks]\nstatic_placement = \"listed\"\nstatic_listed = [[-0.03, 0.02, 10.0], [0.04, -0.05, 0.0]]\n";
    let scene = SceneConfig::from_toml_str(text).unwrap();
    let [cx, cy] = scene.blue.static_platform;
    let blue: Vec<_> = spawn_blocks(&scene, 7)
        .into_iter()
        .filter(|b| b.kind == BlockKind::Static(Team::Blue))
        .collect();
    assert_eq!(blue.len(), 2);
    let p = blue[0].pose.translation.vector;
    assert!((p.x - (cx - 0.03)).abs() < 1e-12 && (p.y - (cy + 0.02)).abs() < 1e-12);
    let (_, _, yaw) = blue[0].pose.rotation.euler_angles();
    assert!((yaw - 10f64.to_radians()).abs() < 1e-12);
    // The same for every seed: nothing drawn.
    assert_eq!(spawn_blocks(&scene, 8)[1].pose, blue[1].pose);
    // A block whose corner could hang over the edge is refused, by name.
    let off = "[blocks]\nstatic_placement = \"listed\"\nstatic_listed = [[0.1, 0.0, 0.0]]\n";
    let err = SceneConfig::from_toml_str(off).unwrap_err();
    assert!(err.to_string().contains("static_listed"), "{err}");
}
