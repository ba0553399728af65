//! Each kind of bad input gives its own error variant, from every entry point that takes it.

use nalgebra::{Isometry3, Point3};
use reach_collision::panda::{self, PandaGeometryOptions};
use reach_collision::{
    Body, CollisionError, ParryChecker, ParryOptions, Primitive, RobotChecker, RobotGeometry,
    Scene, SegmentChecker, Shape, SphereChecker, SphereOptions, load_map_file, stacking_scene,
};
use reach_kinematics::robots;

fn ball() -> Primitive {
    Primitive::at(Shape::sphere(0.05).unwrap(), [0.0; 3])
}

fn spheres(g: RobotGeometry, scene: Scene) -> Result<RobotChecker<SphereChecker>, CollisionError> {
    RobotChecker::new(robots::panda(), g, scene, SphereOptions::default())
}

fn parry(g: RobotGeometry, scene: Scene) -> Result<RobotChecker<ParryChecker>, CollisionError> {
    RobotChecker::new(robots::panda(), g, scene, ParryOptions::default())
}

#[test]
fn negative_or_zero_sizes() {
    for bad in [
        Shape::sphere(0.0),
        Shape::cuboid([0.1, -0.1, 0.1]),
        Shape::cylinder(f64::NAN, 0.1),
        Shape::capsule(0.1, -1.0),
    ] {
        assert!(matches!(bad, Err(CollisionError::InvalidSize { .. })));
    }
    // A shape built by hand with a bad size is caught where it is used.
    let hand_made = Primitive::at(Shape::Sphere { radius: -1.0 }, [0.0; 3]);
    let mut scene = Scene::new();
    assert!(matches!(
        scene.add("x", hand_made.clone()),
        Err(CollisionError::InvalidSize { .. })
    ));
    let mut g = RobotGeometry::new();
    assert!(matches!(
        g.add_body(Body::new("b", "panda_link3", vec![hand_made])),
        Err(CollisionError::InvalidSize { .. })
    ));
    // Negative padding and overshoot, finger widths outside 0..0.08.
    let g = panda::geometry(&Default::default()).unwrap();
    let bad_pad = SphereOptions {
        padding: -0.01,
        ..Default::default()
    };
    assert!(matches!(
        RobotChecker::<SphereChecker>::new(robots::panda(), g.clone(), Scene::new(), bad_pad),
        Err(CollisionError::InvalidSize { .. })
    ));
    let bad_overshoot = SphereOptions {
        overshoot: 0.0,
        ..Default::default()
    };
    assert!(matches!(
        RobotChecker::<SphereChecker>::new(robots::panda(), g.clone(), Scene::new(), bad_overshoot),
        Err(CollisionError::InvalidSize { .. })
    ));
    let bad_parry = ParryOptions {
        padding: f64::INFINITY,
        ..Default::default()
    };
    assert!(matches!(
        RobotChecker::<ParryChecker>::new(robots::panda(), g, Scene::new(), bad_parry),
        Err(CollisionError::InvalidSize { .. })
    ));
    assert!(matches!(
        SegmentChecker::new(&robots::panda(), vec![], -1.0),
        Err(CollisionError::InvalidSize { .. })
    ));
    for width in [-0.001, 0.0801, f64::NAN] {
        let options = PandaGeometryOptions {
            finger_width: width,
            ..Default::default()
        };
        assert!(
            matches!(
                panda::geometry(&options),
                Err(CollisionError::InvalidSize { .. })
            ),
            "{width}"
        );
    }
}

#[test]
fn nan_poses() {
    let nan = Primitive::at(Shape::sphere(0.1).unwrap(), [0.0, f64::NAN, 0.0]);
    assert!(matches!(
        Scene::new().add("x", nan.clone()),
        Err(CollisionError::NonFinitePose { .. })
    ));
    let mut g = RobotGeometry::new();
    assert!(matches!(
        g.add_body(Body::new("b", "panda_link3", vec![nan])),
        Err(CollisionError::NonFinitePose { .. })
    ));
    let camera = Isometry3::translation(f64::NAN, 0.0, 0.0);
    let options = PandaGeometryOptions {
        ee_from_camera: Some(camera),
        ..Default::default()
    };
    assert!(matches!(
        panda::geometry(&options),
        Err(CollisionError::NonFinitePose { .. })
    ));
    let hull = vec![Point3::new(f64::NAN, 0.0, 0.0); 4];
    assert!(matches!(
        Shape::convex_hull(hull),
        Err(CollisionError::NonFinitePose { .. })
    ));
    assert!(matches!(
        Primitive::capsule_between(Point3::origin(), Point3::new(f64::NAN, 0.0, 0.0), 0.1),
        Err(CollisionError::NonFinitePose { .. }) | Err(CollisionError::InvalidSize { .. })
    ));
}

#[test]
fn empty_geometry() {
    let mut g = RobotGeometry::new();
    assert!(matches!(
        g.add_body(Body::new("b", "panda_link3", vec![])),
        Err(CollisionError::EmptyGeometry { .. })
    ));
    assert!(matches!(
        spheres(RobotGeometry::new(), Scene::new()),
        Err(CollisionError::EmptyGeometry { .. })
    ));
    assert!(matches!(
        parry(RobotGeometry::new(), Scene::new()),
        Err(CollisionError::EmptyGeometry { .. })
    ));
    let flat = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ]
    .map(Point3::from);
    assert!(matches!(
        Shape::convex_hull(flat.to_vec()),
        Err(CollisionError::EmptyGeometry { .. })
    ));
    assert!(matches!(
        Shape::convex_hull(flat[..3].to_vec()),
        Err(CollisionError::EmptyGeometry { .. })
    ));
}

#[test]
fn unknown_link_names() {
    let mut g = panda::geometry(&Default::default()).unwrap();
    assert!(
        matches!(g.allow("panda_link3", "panda_link9"), Err(CollisionError::UnknownLink { name }) if name == "panda_link9")
    );
    assert!(matches!(
        g.set_world_check("elbow", false),
        Err(CollisionError::UnknownLink { .. })
    ));
    assert!(matches!(
        g.attach("held", "panda_hand", vec![ball()], &["thumb"]),
        Err(CollisionError::UnknownLink { .. })
    ));
    assert!(matches!(
        g.detach("held"),
        Err(CollisionError::UnknownLink { .. })
    ));
    // A body on a link the chain does not have fails when a checker is built.
    let mut tail = RobotGeometry::new();
    tail.add_body(Body::new("tail", "panda_tail", vec![ball()]))
        .unwrap();
    assert!(
        matches!(spheres(tail.clone(), Scene::new()), Err(CollisionError::UnknownLink { name }) if name == "panda_tail")
    );
    assert!(matches!(
        parry(tail, Scene::new()),
        Err(CollisionError::UnknownLink { .. })
    ));
    // And through a geometry file.
    let text = r#"{"bodies": [{"name": "a", "link": "panda_link1", "shapes": [{"type": "sphere", "radius": 0.1}]}], "allowed": [["a", "b"]]}"#;
    assert!(
        matches!(RobotGeometry::from_json_str(text), Err(CollisionError::UnknownLink { name }) if name == "b")
    );
    let mut c = spheres(panda::geometry(&Default::default()).unwrap(), Scene::new()).unwrap();
    assert!(matches!(
        c.attach("held", "panda_hand", vec![ball()], &["thumb"]),
        Err(CollisionError::UnknownLink { .. })
    ));
    assert!(matches!(
        c.attach("held", "panda_wrist", vec![ball()], &[]),
        Err(CollisionError::UnknownLink { .. })
    ));
    // The failed attach left the checker as it was.
    assert!(c.geometry().body("held").is_none() && c.is_free(&robots::PANDA_NEUTRAL));
}

#[test]
fn unknown_objects_and_duplicates() {
    let mut c = spheres(
        panda::geometry(&Default::default()).unwrap(),
        stacking_scene(),
    )
    .unwrap();
    assert!(matches!(
        c.set_object_enabled("block_7", false),
        Err(CollisionError::UnknownObject { .. })
    ));
    assert!(matches!(
        c.object_enabled("nothing"),
        Err(CollisionError::UnknownObject { .. })
    ));
    let mut scene = stacking_scene();
    assert!(matches!(
        scene.add("block_0", ball()),
        Err(CollisionError::DuplicateName { .. })
    ));
    let mut g = panda::geometry(&Default::default()).unwrap();
    assert!(matches!(
        g.add_body(Body::new("panda_hand", "panda_hand", vec![ball()])),
        Err(CollisionError::DuplicateName { .. })
    ));
    assert!(matches!(
        g.attach("camera", "panda_hand", vec![ball()], &[]),
        Err(CollisionError::DuplicateName { .. })
    ));
}

#[test]
fn bad_joint_vectors_and_files() {
    let mut c = parry(
        panda::geometry(&Default::default()).unwrap(),
        stacking_scene(),
    )
    .unwrap();
    assert!(matches!(
        c.in_collision(&[0.0; 6]),
        Err(CollisionError::Kinematics(_))
    ));
    assert!(matches!(
        c.distance(&[f64::NAN; 7]),
        Err(CollisionError::Kinematics(_))
    ));
    assert!(!c.is_free(&[0.0; 8]));
    assert!(matches!(
        load_map_file("/no/such/map.txt"),
        Err(CollisionError::Io { .. })
    ));
    assert!(matches!(
        RobotGeometry::from_toml_str("bodies = 1"),
        Err(CollisionError::Description { format: "toml", .. })
    ));
    assert!(matches!(
        RobotGeometry::from_path("robot.urdf"),
        Err(CollisionError::Description { .. })
    ));
}

#[test]
fn hot_queries_never_report_nonsense_as_free() {
    let g = panda::geometry(&Default::default()).unwrap();
    let mut s = spheres(g, stacking_scene()).unwrap();
    let mut nan = robots::PANDA_NEUTRAL;
    nan[2] = f64::NAN;
    assert!(!s.is_free(&nan));
    let mut configs = robots::PANDA_NEUTRAL.repeat(3);
    configs[7 + 2] = f64::NAN;
    assert_eq!(s.first_collision(&configs), Some(1));
    assert_eq!(s.first_collision(&configs[..7]), None);
    assert_eq!(
        s.first_collision(&configs[..10]),
        Some(1),
        "a partial configuration counts as colliding"
    );
    assert_eq!(s.first_collision(&[]), None);
    assert!(!s.edge_is_free(&robots::PANDA_NEUTRAL, &nan, 8));
    assert!(!s.edge_is_free(&robots::PANDA_NEUTRAL, &[0.0; 6], 8));
    assert!(s.edge_is_free(&robots::PANDA_NEUTRAL, &robots::PANDA_NEUTRAL, 0));
}
