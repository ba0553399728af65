//! The Panda's geometry at known configurations: a table top under the hand, self-collision,
//! and a held block that moves with the hand.

use nalgebra::{DMatrix, DVector, Isometry3, Vector3};
use reach_collision::panda::{self, FINGER_BASE, FINGER_LENGTH};
use reach_collision::{
    Backend, ParryChecker, Primitive, RobotChecker, RobotGeometry, Scene, SegmentChecker, Shape,
    SphereChecker, SphereOptions, stacking_scene,
};
use reach_kinematics::robots::{self, PANDA_NEUTRAL, PANDA_SEED_CONFIGURATION, PANDA_TCP_OFFSET};

fn geometry() -> RobotGeometry {
    panda::geometry(&Default::default()).unwrap()
}

/// The same geometry with every pair of bodies allowed to touch: world checks only.
fn world_only(mut g: RobotGeometry) -> RobotGeometry {
    let names: Vec<String> = g.bodies().iter().map(|b| b.name.clone()).collect();
    for (i, a) in names.iter().enumerate() {
        for b in &names[i + 1..] {
            g.allow(a, b).unwrap();
        }
    }
    g
}

fn checker<B: Backend>(g: RobotGeometry, scene: Scene) -> RobotChecker<B> {
    RobotChecker::new(robots::panda(), g, scene, B::Options::default()).unwrap()
}

/// A 0.5 x 0.6 x 0.04 m table whose top is at `top`, under the hand at the seed pose.
fn table(top: f64) -> Scene {
    let mut scene = Scene::new();
    let slab = Primitive::at(
        Shape::cuboid([0.25, 0.3, 0.02]).unwrap(),
        [0.55, 0.0, top - 0.02],
    );
    scene.add("table", slab).unwrap();
    scene
}

/// At the seed configuration the hand points straight down with the tool point at
/// z = 0.5215; the fingertips reach `FINGER_BASE + FINGER_LENGTH - PANDA_TCP_OFFSET` below it.
fn fingertip_height() -> f64 {
    0.5215 - (FINGER_BASE + FINGER_LENGTH - PANDA_TCP_OFFSET)
}

#[test]
fn parry_measures_the_gap_to_a_table_under_the_fingertips() {
    let q = PANDA_SEED_CONFIGURATION;
    let low = fingertip_height();
    for gap in [0.05, 0.01] {
        let mut c = checker::<ParryChecker>(world_only(geometry()), table(low - gap));
        assert!(c.is_free(&q));
        let d = c.distance(&q).unwrap().unwrap();
        assert!((d - gap).abs() < 1e-9, "gap {gap}: measured {d}");
    }
    assert!(checker::<ParryChecker>(geometry(), table(low - 1e-6)).is_free(&q));
    assert!(!checker::<ParryChecker>(geometry(), table(low + 1e-6)).is_free(&q));
}

#[test]
fn spheres_are_clear_beyond_the_overshoot_and_hit_when_touching() {
    let q = PANDA_SEED_CONFIGURATION;
    let low = fingertip_height();
    let overshoot = SphereOptions::default().overshoot;
    let mut clear = checker::<SphereChecker>(geometry(), table(low - overshoot - 1e-3));
    assert!(clear.is_free(&q));
    let mut exact = checker::<ParryChecker>(world_only(geometry()), table(low - overshoot - 1e-3));
    let (ds, dp) = (
        clear.distance(&q).unwrap().unwrap(),
        exact.distance(&q).unwrap().unwrap(),
    );
    assert!(
        ds <= dp + 1e-12,
        "the sphere distance {ds} is a lower bound of {dp}"
    );
    assert!(!checker::<SphereChecker>(geometry(), table(low + 1e-6)).is_free(&q));
    // Padding grows the spheres: 2 cm of it reaches a table 1.5 cm further down.
    let padded = SphereOptions {
        padding: 0.02,
        ..Default::default()
    };
    let scene = table(low - overshoot - 0.015);
    let mut c =
        RobotChecker::<SphereChecker>::new(robots::panda(), geometry(), scene, padded).unwrap();
    assert!(!c.is_free(&q));
}

#[test]
fn segments_see_the_tool_point_against_a_table() {
    let q = PANDA_SEED_CONFIGURATION;
    // The segment model ends at the tool point itself, 0.5215 m up.
    assert!(checker::<SegmentChecker>(geometry(), table(0.5215 - 1e-6)).is_free(&q));
    assert!(!checker::<SegmentChecker>(geometry(), table(0.5215 + 1e-6)).is_free(&q));
}

const FOLDED: [f64; 7] = [0.0, 0.0, 0.0, -3.0, 0.0, 0.0, 0.0];

#[test]
fn neutral_pose_is_free_and_the_folded_panda_collides_with_itself() {
    for empty in [true, false] {
        let scene = if empty {
            Scene::new()
        } else {
            stacking_scene()
        };
        let mut spheres = checker::<SphereChecker>(geometry(), scene.clone());
        let mut parry = checker::<ParryChecker>(geometry(), scene);
        assert!(spheres.is_free(&PANDA_NEUTRAL) && parry.is_free(&PANDA_NEUTRAL));
        assert!(parry.distance(&PANDA_NEUTRAL).unwrap().unwrap() > 0.01);
        assert!(!spheres.is_free(&FOLDED) && !parry.is_free(&FOLDED));
        assert_eq!(parry.distance(&FOLDED).unwrap(), Some(0.0));
    }
}

#[test]
fn the_allowed_collision_matrix_decides_what_is_checked() {
    // With every pair allowed the folded pose is free (no world in the way)...
    assert!(checker::<ParryChecker>(world_only(geometry()), Scene::new()).is_free(&FOLDED));
    // ...and without the adjacent-link rule neighbouring links touch at their joints.
    let mut strict = geometry();
    strict.set_adjacent_allowed(false);
    assert!(!checker::<ParryChecker>(strict.clone(), Scene::new()).is_free(&PANDA_NEUTRAL));
    assert!(!checker::<SphereChecker>(strict, Scene::new()).is_free(&PANDA_NEUTRAL));
}

/// Moves the tool by `delta` (base frame) keeping its orientation: damped least squares on
/// the geometric Jacobian.
fn move_tool(q: &[f64], delta: Vector3<f64>) -> Vec<f64> {
    let chain = robots::panda();
    let mut data = chain.new_data();
    let start = chain.forward_kinematics(q, &mut data).unwrap();
    let target = Isometry3::from_parts((start.translation.vector + delta).into(), start.rotation);
    let mut q = q.to_vec();
    for _ in 0..50 {
        let pose = chain.forward_kinematics(&q, &mut data).unwrap();
        let dp = target.translation.vector - pose.translation.vector;
        let dr = (target.rotation * pose.rotation.inverse()).scaled_axis();
        let e = DVector::from_iterator(6, dp.iter().chain(dr.iter()).copied());
        let j =
            DMatrix::from_iterator(6, 7, chain.jacobian(&q, &mut data).unwrap().iter().copied());
        let jjt = &j * j.transpose() + DMatrix::identity(6, 6) * 1e-6;
        let dq = j.transpose() * jjt.lu().solve(&e).unwrap();
        q.iter_mut().zip(dq.iter()).for_each(|(v, d)| *v += d);
    }
    let reached = chain.forward_kinematics(&q, &mut data).unwrap();
    assert!((reached.translation.vector - target.translation.vector).norm() < 1e-9);
    q
}

fn data() -> serde_json::Value {
    serde_json::from_str(include_str!("data/stacking_queries.json")).unwrap()
}

fn config(name: &str) -> Vec<f64> {
    data()["configs"][name]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

fn attached_block_moves_with_the_hand<B: Backend>() {
    // The grasp over static block 0: the tool point 2 cm above the block's centre.
    let grasp = config("grasp_0");
    let held = Primitive::at(
        Shape::cuboid([0.0254; 3]).unwrap(),
        [0.0, 0.0, PANDA_TCP_OFFSET],
    );
    let fingers = ["panda_leftfinger", "panda_rightfinger"];
    let mut c = checker::<B>(geometry(), stacking_scene());
    c.set_object_enabled("block_0", false).unwrap();
    // 3 cm lower the fingertips still clear the platform top (z = 0.2)...
    let low = move_tool(&grasp, Vector3::new(0.0, 0.0, -0.03));
    assert!(c.is_free(&grasp) && c.is_free(&low));
    // ...but a block held at the tool point reaches 2.54 cm below it, into the platform.
    c.attach("held", "panda_hand", vec![held], &fingers)
        .unwrap();
    assert!(
        c.is_free(&grasp),
        "the held block clears the platform by 2 cm at the grasp"
    );
    assert!(
        !c.is_free(&low),
        "lowered, the held block enters the static platform"
    );
    // Detached, the lowered pose is free again.
    c.detach("held").unwrap();
    assert!(c.is_free(&low));
}

#[test]
fn attached_block_moves_with_the_hand_parry() {
    attached_block_moves_with_the_hand::<ParryChecker>();
}

#[test]
fn attached_block_moves_with_the_hand_spheres() {
    attached_block_moves_with_the_hand::<SphereChecker>();
}

#[test]
fn held_block_is_found_where_the_tool_point_goes() {
    // A tiny probe obstacle at the tool point touches only the held block, wherever the
    // arm takes it.
    let chain = robots::panda();
    let mut data = chain.new_data();
    for q in [
        PANDA_NEUTRAL.to_vec(),
        config("preplace"),
        config("turntable_approach"),
    ] {
        let tool = chain
            .forward_kinematics(&q, &mut data)
            .unwrap()
            .translation
            .vector;
        let mut probe = Scene::new();
        probe
            .add(
                "probe",
                Primitive::at(Shape::sphere(0.001).unwrap(), tool.into()),
            )
            .unwrap();
        let mut c = checker::<ParryChecker>(geometry(), probe);
        assert!(c.is_free(&q));
        let held = Primitive::at(
            Shape::cuboid([0.0254; 3]).unwrap(),
            [0.0, 0.0, PANDA_TCP_OFFSET],
        );
        c.attach(
            "held",
            "panda_hand",
            vec![held],
            &["panda_leftfinger", "panda_rightfinger"],
        )
        .unwrap();
        assert!(!c.is_free(&q));
    }
}
