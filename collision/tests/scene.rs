//! Scene files, the built-in stacking world, and the shared planning queries.

use reach_collision::{
    CollisionError, ParryChecker, Primitive, RobotChecker, Scene, SceneDescription, Shape,
    SphereChecker, StackingFrame, StackingWorld, panda, stacking_scene,
};
use reach_kinematics::robots;

fn data() -> serde_json::Value {
    serde_json::from_str(include_str!("data/stacking_queries.json")).unwrap()
}

fn vector(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn built_in_scene_is_the_planning_queries_scene() {
    let shared = Scene::from_json_str(&data()["scene"].to_string()).unwrap();
    let built = stacking_scene();
    assert_eq!(shared.objects().len(), built.objects().len());
    for (a, b) in shared.objects().iter().zip(built.objects()) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.role, b.role);
        let d = (a.primitive.pose.translation.vector - b.primitive.pose.translation.vector).norm();
        assert!(d < 1e-12, "{} is {d} m off", a.name);
        assert!(
            a.primitive
                .pose
                .rotation
                .angle_to(&b.primitive.pose.rotation)
                < 1e-12
        );
        match (&a.primitive.shape, &b.primitive.shape) {
            (Shape::Cuboid { half_extents: x }, Shape::Cuboid { half_extents: y }) => {
                assert!((x - y).norm() < 1e-12)
            }
            (x, y) => assert_eq!(x, y),
        }
    }
}

#[test]
fn world_frame_and_red_team_follow_world_md() {
    let world = StackingWorld::default();
    let w = world.scene(StackingFrame::World);
    let at = |s: &Scene, n: &str| s.object(n).unwrap().primitive.pose.translation.vector;
    // Turntable at the origin, top at 0.2; the blue goal platform at (0.562, 0.821).
    assert!(at(&w, "turntable_disc").xy().norm() < 1e-12);
    assert!((at(&w, "platform_goal") - nalgebra::Vector3::new(0.562, 0.821, 0.1)).norm() < 1e-12);
    let both = StackingWorld {
        include_red: true,
        ..world.clone()
    }
    .scene(StackingFrame::RedBase);
    // In the red base frame the red static platform is at (0.562, -0.169).
    assert!(
        (at(&both, "red_platform_static") - nalgebra::Vector3::new(0.562, -0.169, 0.1)).norm()
            < 1e-12
    );
    assert!(both.object("red_block_3").is_some() && both.object("red_tower_0").is_none());
    // No tower, no static blocks: only the furniture.
    let bare = StackingWorld {
        static_blocks: false,
        tower_blocks: 0,
        ..world
    }
    .scene(StackingFrame::BlueBase);
    assert_eq!(bare.objects().len(), 8);
    assert!(
        bare.objects()
            .iter()
            .all(|o| o.role.as_deref() == Some("obstacle"))
    );
}

#[test]
fn scenes_round_trip_through_json_and_toml() {
    let mut scene = stacking_scene();
    let turned = nalgebra::Isometry3::new(
        nalgebra::Vector3::new(0.3, 0.1, 0.5),
        nalgebra::Vector3::new(0.2, -0.4, 0.9),
    );
    scene
        .add(
            "bar",
            Primitive::new(Shape::capsule(0.02, 0.1).unwrap(), turned),
        )
        .unwrap();
    scene
        .add(
            "ball",
            Primitive::at(Shape::sphere(0.05).unwrap(), [0.4, 0.0, 0.6]),
        )
        .unwrap();
    for text in [
        scene.to_json_string().unwrap(),
        scene.to_toml_string().unwrap(),
    ] {
        let back = if text.trim_start().starts_with('{') {
            Scene::from_json_str(&text)
        } else {
            Scene::from_toml_str(&text)
        };
        let back = back.unwrap();
        assert_eq!(back.objects().len(), scene.objects().len());
        for (a, b) in back.objects().iter().zip(scene.objects()) {
            assert_eq!(
                (&a.name, &a.primitive.shape, &a.role),
                (&b.name, &b.primitive.shape, &b.role)
            );
            assert!(
                (a.primitive.pose.to_homogeneous() - b.primitive.pose.to_homogeneous())
                    .abs()
                    .max()
                    < 1e-12
            );
        }
    }
    let path =
        std::env::temp_dir().join(format!("reach-collision-scene-{}.toml", std::process::id()));
    std::fs::write(&path, scene.to_toml_string().unwrap()).unwrap();
    let read = Scene::from_path(&path);
    let _ = std::fs::remove_file(&path);
    assert_eq!(read.unwrap().objects().len(), scene.objects().len());
}

#[test]
fn scene_descriptions_with_mistakes_are_rejected() {
    let object = |body: &str| format!(r#"{{"objects": [{{"name": "o", {body}}}]}}"#);
    let cases = [
        (object(r#""type": "sphere", "radius": -0.1"#), "InvalidSize"),
        (object(r#""type": "box", "half_extents": [0.1, 0.0, 0.1]"#), "InvalidSize"),
        (object(r#""type": "cylinder", "radius": 0.1, "length": 0.2, "axis": [0, 0, 0]"#), "NonFinitePose"),
        (object(r#""type": "capsule", "radius": 0.1, "length": 0.2, "axis": [1, 0, 0], "euler_xyz": [0, 0, 0]"#), "Description"),
        (object(r#""type": "sphere", "radius": 0.1, "half_extents": [1, 1, 1]"#), "Description"),
        (object(r#""type": "torus", "radius": 0.1"#), "UnknownShapeType"),
        (object(r#""type": "box""#), "Description"),
        (object(r#""type": "convex_hull", "points": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]"#), "EmptyGeometry"),
        (r#"{"objects": [{"name": "a", "type": "sphere", "radius": 1}, {"name": "a", "type": "sphere", "radius": 1}]}"#.to_string(), "DuplicateName"),
        (r#"{"objects": [{"type": "sphere", "radius": 1}]}"#.to_string(), "Description"),
        ("{ not json".to_string(), "Description"),
    ];
    for (text, expected) in cases {
        let err = Scene::from_json_str(&text).unwrap_err();
        let got = format!("{err:?}");
        assert!(
            got.starts_with(expected),
            "{text}: expected {expected}, got {got}"
        );
    }
    // JSON has no NaN; TOML does.
    let nan = "[[objects]]\nname = \"b\"\ntype = \"box\"\nhalf_extents = [0.1, 0.1, 0.1]\neuler_xyz = [0.0, nan, 0.0]\n";
    assert!(matches!(
        Scene::from_toml_str(nan),
        Err(CollisionError::NonFinitePose { .. })
    ));
    let nan_centre = nan.replace("euler_xyz = [0.0, nan, 0.0]", "center = [inf, 0.0, 0.0]");
    assert!(matches!(
        Scene::from_toml_str(&nan_centre),
        Err(CollisionError::NonFinitePose { .. })
    ));
    assert!(matches!(
        Scene::from_toml_str("objects = 3"),
        Err(CollisionError::Description { format: "toml", .. })
    ));
    assert!(matches!(
        Scene::from_path("scene.yaml"),
        Err(CollisionError::Description { format: "file", .. })
    ));
    assert!(matches!(
        Scene::from_path("/no/such/scene.json"),
        Err(CollisionError::Io { .. })
    ));
    let empty: SceneDescription = serde_json::from_str("{}").unwrap();
    assert!(
        Scene::from_description(&empty)
            .unwrap()
            .objects()
            .is_empty()
    );
}

/// Every named configuration of the shared queries is free, and the straight line of every
/// query is free exactly when the query is not marked hard, in both exact and sphere models.
#[test]
fn planning_queries_agree_with_their_hard_flags() {
    let d = data();
    let geometry = panda::geometry(&Default::default()).unwrap();
    let mut spheres = RobotChecker::<SphereChecker>::new(
        robots::panda(),
        geometry.clone(),
        stacking_scene(),
        Default::default(),
    )
    .unwrap();
    let mut parry = RobotChecker::<ParryChecker>::new(
        robots::panda(),
        geometry,
        stacking_scene(),
        Default::default(),
    )
    .unwrap();
    for (name, q) in d["configs"].as_object().unwrap() {
        let q = vector(q);
        assert!(spheres.is_free(&q) && parry.is_free(&q), "{name}");
    }
    const STATES: usize = 1000;
    for query in d["queries"].as_array().unwrap() {
        let (from, to) = (vector(&query["start"]), vector(&query["goal"]));
        let ignored: Vec<&str> = query["ignore_objects"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        for name in &ignored {
            spheres.set_object_enabled(name, false).unwrap();
            parry.set_object_enabled(name, false).unwrap();
        }
        let hard = query["hard"].as_bool().unwrap();
        let line_free = (1..=STATES).all(|k| {
            let t = k as f64 / STATES as f64;
            let q: Vec<f64> = from.iter().zip(&to).map(|(a, b)| a + t * (b - a)).collect();
            parry.is_free(&q)
        });
        assert_eq!(line_free, !hard, "parry on {}", query["name"]);
        assert_eq!(
            spheres.edge_is_free(&from, &to, STATES),
            !hard,
            "spheres on {}",
            query["name"]
        );
        for name in &ignored {
            spheres.set_object_enabled(name, true).unwrap();
            parry.set_object_enabled(name, true).unwrap();
        }
    }
}
