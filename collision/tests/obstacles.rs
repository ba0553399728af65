//! Every obstacle shape of the shared query schema in the sphere and parry checkers: each
//! shape's test against parry's exact answer at random poses, the full sphere model never
//! free where parry collides, point clouds against a brute-force scan, the MBM scenes read
//! back, and bad input rejected with an error that names it.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use reach_collision::{
    Body, CollisionError, ParryChecker, PointCloud, Primitive, RobotChecker, RobotGeometry, Scene,
    Shape, SphereChecker, panda,
};
use reach_kinematics::robots::{self, PANDA_LOWER, PANDA_UPPER};

const BALL: f64 = 0.05;

fn config() -> impl Strategy<Value = Vec<f64>> {
    (0..7)
        .map(|i| PANDA_LOWER[i]..PANDA_UPPER[i])
        .collect::<Vec<_>>()
}

/// A robot that is one ball on the hand: its sphere cover is the ball itself, so the
/// sphere checker's obstacle test must give parry's exact answer.
fn ball_robot() -> RobotGeometry {
    let mut g = RobotGeometry::new();
    let ball = Primitive::at(Shape::sphere(BALL).unwrap(), [0.0, 0.0, 0.05]);
    g.add_body(Body::new("ball", "panda_hand", vec![ball]))
        .unwrap();
    g
}

fn hand_centre(q: &[f64]) -> Vector3<f64> {
    let chain = robots::panda();
    let mut data = chain.new_data();
    chain.update_frames(q, &mut data).unwrap();
    let link = chain.link("panda_hand").unwrap();
    let hand = data.frames()[link.frame()] * link.frame_from_link();
    (hand * Point3::new(0.0, 0.0, 0.05)).coords
}

/// A random cloud of `n` points in a 0.3 m cube about `centre`.
fn cloud(centre: Vector3<f64>, seeds: &[f64], radius: f64) -> PointCloud {
    let points = seeds
        .chunks_exact(3)
        .map(|s| Point3::from(centre + 0.15 * Vector3::new(s[0], s[1], s[2])))
        .collect();
    PointCloud::new(points, radius).unwrap()
}

/// An obstacle of a random kind, size and orientation (from `euler_xyz` or `quat_xyzw`
/// through the file format), placed at `offset` from `at`.
fn obstacle(at: Vector3<f64>, offset: [f64; 3], size: [f64; 3], turn: [f64; 3], kind: u8) -> Scene {
    let centre = at + Vector3::from(offset);
    let rotation = UnitQuaternion::from_euler_angles(turn[0], turn[1], turn[2]);
    let orientation = if kind.is_multiple_of(2) {
        format!("\"euler_xyz\": {:?}", turn)
    } else {
        let q = rotation.quaternion();
        format!("\"quat_xyzw\": [{}, {}, {}, {}]", q.i, q.j, q.k, q.w)
    };
    let body = match (kind / 2) % 4 {
        0 => format!("\"type\": \"box\", \"half_extents\": {:?}", size),
        1 => format!("\"type\": \"sphere\", \"radius\": {}", size[0]),
        2 => format!(
            "\"type\": \"capsule\", \"radius\": {}, \"length\": {}",
            size[0],
            2.0 * size[1]
        ),
        _ => {
            // Cylinders carry their axis as well, as the shared files do.
            let axis = rotation * Vector3::z();
            format!(
                "\"type\": \"cylinder\", \"radius\": {}, \"length\": {}, \"axis\": [{}, {}, {}]",
                size[0],
                2.0 * size[1],
                axis.x,
                axis.y,
                axis.z
            )
        }
    };
    let text = format!(
        "{{\"objects\": [{{\"name\": \"o\", \"center\": [{}, {}, {}], {orientation}, {body}}}]}}",
        centre.x, centre.y, centre.z
    );
    Scene::from_json_str(&text).unwrap()
}

fn checkers(
    geometry: RobotGeometry,
    scene: Scene,
) -> (RobotChecker<SphereChecker>, RobotChecker<ParryChecker>) {
    (
        RobotChecker::new(
            robots::panda(),
            geometry.clone(),
            scene.clone(),
            Default::default(),
        )
        .unwrap(),
        RobotChecker::new(robots::panda(), geometry, scene, Default::default()).unwrap(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// A ball against each shape at a random pose: the sphere checker's test is parry's,
    /// away from a hair's breadth of contact.
    #[test]
    fn each_shape_matches_parry(
        q in config(),
        offset in prop::array::uniform3(-0.25..0.25f64),
        size in prop::array::uniform3(0.02..0.2f64),
        turn in prop::array::uniform3(-3.2..3.2f64),
        kind in 0u8..8,
    ) {
        let scene = obstacle(hand_centre(&q), offset, size, turn, kind);
        let (mut spheres, mut parry) = checkers(ball_robot(), scene);
        let d = parry.distance(&q).unwrap().unwrap();
        let hit = !parry.is_free(&q);
        prop_assume!(hit || d > 1e-9);
        prop_assert_eq!(!spheres.is_free(&q), hit, "distance {}", d);
    }

    /// The whole Panda's sphere model against each shape: never free where parry's exact
    /// primitives collide.
    #[test]
    fn sphere_model_is_conservative(
        q in config(),
        offset in prop::array::uniform3(-0.3..0.3f64),
        size in prop::array::uniform3(0.02..0.3f64),
        turn in prop::array::uniform3(-3.2..3.2f64),
        kind in 0u8..8,
    ) {
        let scene = obstacle(hand_centre(&q), offset, size, turn, kind);
        let g = panda::geometry(&Default::default()).unwrap();
        let (mut spheres, mut parry) = checkers(g, scene);
        if !parry.is_free(&q) {
            prop_assert!(!spheres.is_free(&q));
        }
    }

    /// A cloud: the grid query equals a scan of every point, for single balls, for the
    /// one-ball robot in both checkers, and the Panda's model is conservative against it.
    #[test]
    fn cloud_equals_brute_force(
        q in config(),
        seeds in prop::collection::vec(-1.0..1.0f64, 3..600),
        radius in 0.002..0.03f64,
        probes in prop::collection::vec(prop::array::uniform4(-1.0..1.0f64), 16),
    ) {
        let at = hand_centre(&q);
        let cloud = cloud(at, &seeds, radius);
        for p in &probes {
            let c = Point3::from(at + 0.25 * Vector3::new(p[0], p[1], p[2]));
            let r = 0.05 * (p[3] + 1.0);
            let brute = cloud.points().iter().any(|x| (x - c).norm() <= r + radius);
            prop_assert_eq!(cloud.touches_ball(&c, r), brute);
        }
        let nearest = cloud
            .points()
            .iter()
            .map(|x| (x.coords - at).norm() - radius - BALL)
            .fold(f64::INFINITY, f64::min);
        let mut scene = Scene::new();
        scene.add_cloud("scan", cloud.clone()).unwrap();
        let (mut spheres, mut parry) = checkers(ball_robot(), scene.clone());
        if nearest.abs() > 1e-9 {
            prop_assert_eq!(spheres.is_free(&q), nearest > 0.0);
            prop_assert_eq!(parry.is_free(&q), nearest > 0.0);
        }
        let g = panda::geometry(&Default::default()).unwrap();
        let (mut spheres, mut parry) = checkers(g, scene);
        if !parry.is_free(&q) {
            prop_assert!(!spheres.is_free(&q));
        }
    }
}

#[test]
fn cloud_in_simd_lanes_equals_one_at_a_time() {
    // Eight configurations along one edge through a dense cloud: the f32 lanes find the
    // same first collision as the f64 checks (away from the 1e-5 m lane margin).
    let start = robots::PANDA_NEUTRAL;
    let mut end = start;
    end[0] = 1.2;
    let at = hand_centre(&[0.6, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]);
    let seeds: Vec<f64> = (0..900)
        .map(|i| ((i * 37 % 101) as f64 / 50.0) - 1.0)
        .collect();
    let mut scene = Scene::new();
    scene.add_cloud("scan", cloud(at, &seeds, 0.01)).unwrap();
    let (mut spheres, mut parry) = checkers(ball_robot(), scene);
    let configs: Vec<f64> = (0..16)
        .flat_map(|k| {
            let t = k as f64 / 15.0;
            start
                .iter()
                .zip(&end)
                .map(move |(a, b)| a + t * (b - a))
                .collect::<Vec<_>>()
        })
        .collect();
    let one_by_one = configs.chunks(7).position(|q| !spheres.is_free(q));
    let exact = configs.chunks(7).position(|q| !parry.is_free(q));
    assert!(one_by_one.is_some(), "the edge passes through the cloud");
    assert_eq!(one_by_one, exact);
    assert_eq!(spheres.backend_mut().first_collision(&configs), one_by_one);
}

#[test]
fn mbm_scenes_read_with_every_orientation_field() {
    // The shared MBM files give boxes and cylinders `euler_xyz`, `quat_xyzw` and (cylinders)
    // `axis` at once; they must agree and place every object.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/mbm");
    let mut kinds = std::collections::BTreeSet::new();
    for name in ["bookshelf_small_002", "box_001", "cage_001"] {
        let text = std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let scene = Scene::from_json_str(&v["scene"].to_string()).unwrap();
        let objects = v["scene"]["objects"].as_array().unwrap();
        assert_eq!(scene.objects().len(), objects.len());
        for (o, desc) in scene.objects().iter().zip(objects) {
            kinds.insert(desc["type"].as_str().unwrap().to_owned());
            let e: Vec<f64> = serde_json::from_value(desc["euler_xyz"].clone()).unwrap();
            // R = Rz(e2) Ry(e1) Rx(e0), built here from the three elementary rotations.
            let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), e[2])
                * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), e[1])
                * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), e[0]);
            assert!(o.primitive.pose.rotation.angle_to(&r) < 1e-9, "{}", o.name);
            if let Some(axis) = desc.get("axis") {
                let axis: [f64; 3] = serde_json::from_value(axis.clone()).unwrap();
                let axis = Vector3::from(axis);
                assert!((o.primitive.pose.rotation * Vector3::z() - axis).norm() < 1e-9);
            }
        }
        let (mut spheres, mut parry) = checkers(panda::mbm_geometry().unwrap(), scene);
        // Start and goal are valid in MBM (VAMP checks them): so they are for its Panda here.
        for end in ["start", "goal"] {
            let q: Vec<f64> = serde_json::from_value(v["queries"][0][end].clone()).unwrap();
            assert!(parry.is_free(&q), "{name} {end}");
            assert!(spheres.is_free(&q), "{name} {end}");
        }
    }
    assert_eq!(kinds.into_iter().collect::<Vec<_>>(), ["box", "cylinder"]);
}

fn parse_error(object: &str) -> CollisionError {
    Scene::from_json_str(&format!("{{\"objects\": [{object}]}}")).unwrap_err()
}

#[test]
fn bad_obstacles_are_errors_that_name_them() {
    let err = parse_error(r#"{"name": "blob", "type": "torus", "radius": 0.1}"#);
    assert!(
        matches!(&err, CollisionError::UnknownShapeType { object, kind } if object.contains("blob") && kind == "torus"),
        "{err}"
    );
    assert!(err.to_string().contains("torus") && err.to_string().contains("blob"));
    let disagree = parse_error(
        r#"{"name": "b", "type": "box", "half_extents": [0.1, 0.1, 0.1], "euler_xyz": [0, 0, 0.5], "quat_xyzw": [0, 0, 0, 1]}"#,
    );
    assert!(disagree.to_string().contains("`b`"), "{disagree}");
    let tilted = parse_error(
        r#"{"name": "c", "type": "cylinder", "radius": 0.1, "length": 0.2, "euler_xyz": [0.3, 0, 0], "axis": [0, 0, 1]}"#,
    );
    assert!(tilted.to_string().contains("`c`") && tilted.to_string().contains("axis"));
    let zero_quat = parse_error(
        r#"{"name": "q", "type": "box", "half_extents": [0.1, 0.1, 0.1], "quat_xyzw": [0, 0, 0, 0]}"#,
    );
    assert!(matches!(zero_quat, CollisionError::NonFinitePose { .. }));
    let no_radius = parse_error(r#"{"name": "p", "type": "point_cloud", "points": [[0, 0, 0]]}"#);
    assert!(no_radius.to_string().contains("`p`"));
    // JSON has no NaN: a bad point comes from code.
    let nan_point = PointCloud::new(
        vec![Point3::origin(), Point3::new(0.0, f64::NAN, 0.0)],
        0.01,
    );
    assert!(
        matches!(nan_point, Err(CollisionError::NonFinitePose { what }) if what.contains("point 1"))
    );
    let empty =
        parse_error(r#"{"name": "p", "type": "point_cloud", "radius": 0.01, "points": []}"#);
    assert!(matches!(empty, CollisionError::EmptyGeometry { .. }));
}

#[test]
fn cloud_round_trips_and_moves_with_the_scene() {
    let text = r#"{"objects": [{"name": "scan", "type": "point_cloud", "radius": 0.01,
        "center": [0.5, 0, 0], "euler_xyz": [0, 0, 1.5707963267948966],
        "points": [[0.1, 0, 0], [0, 0, 0.2]], "role": "sensed"}]}"#;
    let scene = Scene::from_json_str(text).unwrap();
    let cloud = scene.cloud(0).unwrap();
    // The point (0.1, 0, 0) turned a quarter about z and moved to x = 0.5.
    assert!((cloud.points()[0] - Point3::new(0.5, 0.1, 0.0)).norm() < 1e-12);
    assert_eq!(scene.objects()[0].role.as_deref(), Some("sensed"));
    let back = Scene::from_json_str(&scene.to_json_string().unwrap()).unwrap();
    assert_eq!(back, scene);
    let moved = scene.transformed(&Isometry3::translation(0.0, 0.0, 1.0));
    assert!((moved.cloud(0).unwrap().points()[1].z - 1.2).abs() < 1e-12);
    let (lo, _) = moved.cloud(0).unwrap().aabb();
    assert!((moved.objects()[0].primitive.pose.translation.vector.z - (lo.z + 0.11)).abs() < 1e-12);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Many small balls about the hand (more than a cluster tests directly, so the model
    /// falls back to body-by-body tree queries): the sphere model stays conservative, and
    /// its eight f32 lanes agree with its one-at-a-time answer.
    #[test]
    fn crowded_scenes_stay_conservative(
        q in config(),
        spots in prop::collection::vec(prop::array::uniform3(-0.35..0.35f64), 1..80),
        radius in 0.005..0.03f64,
    ) {
        let at = hand_centre(&q);
        let mut scene = Scene::new();
        for (i, s) in spots.iter().enumerate() {
            let c = [at.x + s[0], at.y + s[1], at.z + s[2]];
            scene.add(&format!("b{i}"), Primitive::at(Shape::sphere(radius).unwrap(), c)).unwrap();
        }
        let g = panda::geometry(&Default::default()).unwrap();
        let (mut spheres, mut parry) = checkers(g, scene);
        let free = spheres.is_free(&q);
        if !parry.is_free(&q) {
            prop_assert!(!free);
        }
        let lanes = spheres.backend_mut().first_collision(&q.repeat(3));
        prop_assert_eq!(lanes.is_none(), free);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// An edge's check in lanes (one group spread along the edge, then neighbouring
    /// states: the rest in order up to 32 states, runs of eight beyond) answers as the same
    /// states listed one after another, in the stacking scene with an obstacle of every
    /// kind near the hand.
    #[test]
    fn edge_check_equals_its_states(
        a in config(),
        b in config(),
        n in prop::sample::select(vec![1usize, 7, 12, 20, 25, 32, 33, 100, 257]),
        offset in prop::array::uniform3(-0.3..0.3f64),
        kind in 0u8..8,
    ) {
        let mut scene = reach_collision::stacking_scene();
        for o in obstacle(hand_centre(&b), offset, [0.1; 3], [0.3, 0.2, 0.1], kind).objects() {
            scene.add(&o.name, o.primitive.clone()).unwrap();
        }
        let (mut spheres, _) = checkers(panda::geometry(&Default::default()).unwrap(), scene);
        let states: Vec<f64> = (1..=n)
            .flat_map(|k| {
                let t = k as f64 / n as f64;
                a.iter().zip(&b).map(move |(x, y)| x + t * (y - x)).collect::<Vec<_>>()
            })
            .collect();
        let s = spheres.backend_mut();
        prop_assert_eq!(s.edge_is_free(&a, &b, n), s.first_collision(&states).is_none());
    }
}
