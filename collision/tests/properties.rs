//! Invariants over random configurations and obstacles: the sphere model is conservative
//! against parry on the same primitives, its distance is a lower bound, and its SIMD batch
//! and edge queries agree with one-at-a-time checks.

use nalgebra::{Isometry3, Vector3};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reach_collision::{
    ParryChecker, Primitive, RobotChecker, RobotGeometry, Scene, Shape, SphereChecker, panda,
    stacking_scene,
};
use reach_kinematics::robots::{self, PANDA_LOWER, PANDA_UPPER};

fn geometry() -> RobotGeometry {
    panda::geometry(&Default::default()).unwrap()
}

fn world_only(mut g: RobotGeometry) -> RobotGeometry {
    let names: Vec<String> = g.bodies().iter().map(|b| b.name.clone()).collect();
    for (i, a) in names.iter().enumerate() {
        for b in &names[i + 1..] {
            g.allow(a, b).unwrap();
        }
    }
    g
}

fn config() -> impl Strategy<Value = Vec<f64>> {
    (0..7)
        .map(|i| PANDA_LOWER[i]..PANDA_UPPER[i])
        .collect::<Vec<_>>()
}

/// An obstacle of a random kind, size and orientation, placed near frame `frame` of the
/// arm at `q` so that it often touches the robot.
fn obstacle(
    q: &[f64],
    frame: usize,
    offset: [f64; 3],
    size: [f64; 3],
    turn: [f64; 3],
    kind: u8,
) -> Scene {
    let chain = robots::panda();
    let mut data = chain.new_data();
    chain.update_frames(q, &mut data).unwrap();
    let origin = data.frames()[frame].translation.vector + Vector3::from(offset);
    let pose = Isometry3::new(origin, Vector3::from(turn));
    let shape = match kind % 4 {
        0 => Shape::cuboid(size).unwrap(),
        1 => Shape::sphere(size[0]).unwrap(),
        2 => Shape::capsule(size[0], size[1]).unwrap(),
        _ => Shape::cylinder(size[0], size[1]).unwrap(),
    };
    let mut scene = Scene::new();
    scene.add("obstacle", Primitive::new(shape, pose)).unwrap();
    scene
}

fn checkers(
    g: RobotGeometry,
    scene: Scene,
) -> (RobotChecker<SphereChecker>, RobotChecker<ParryChecker>) {
    let s = RobotChecker::new(
        robots::panda(),
        g.clone(),
        scene.clone(),
        Default::default(),
    )
    .unwrap();
    let p = RobotChecker::new(robots::panda(), g, scene, Default::default()).unwrap();
    (s, p)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn spheres_report_every_contact_parry_finds(
        q in config(),
        frame in 1usize..8,
        offset in prop::array::uniform3(-0.15f64..0.15),
        size in prop::array::uniform3(0.005f64..0.15),
        turn in prop::array::uniform3(-3.0f64..3.0),
        kind in 0u8..4,
    ) {
        let (mut spheres, mut parry) = checkers(geometry(), obstacle(&q, frame, offset, size, turn, kind));
        if !parry.is_free(&q) {
            prop_assert!(!spheres.is_free(&q));
        }
        // On world contacts alone the sphere distance is a lower bound of the exact one.
        let (mut spheres, mut parry) = checkers(world_only(geometry()), obstacle(&q, frame, offset, size, turn, kind));
        let (ds, dp) = (spheres.distance(&q).unwrap().unwrap(), parry.distance(&q).unwrap().unwrap());
        prop_assert!(ds <= dp + 1e-9, "spheres {} > parry {}", ds, dp);
    }

    #[test]
    fn batch_and_edge_queries_agree_with_single_checks(
        qs in prop::collection::vec(config(), 1..20),
        states in 1usize..40,
    ) {
        // The batch runs in f32 lanes with radii grown by 1e-5 m: it finds every collision
        // the f64 check finds, and any extra one is within that margin of contact.
        const NEAR: f64 = 1e-4;
        let g = geometry();
        let mut c = RobotChecker::<SphereChecker>::new(robots::panda(), g, stacking_scene(), Default::default()).unwrap();
        let flat: Vec<f64> = qs.iter().flatten().copied().collect();
        let first = qs.iter().position(|q| !c.is_free(q)).unwrap_or(qs.len());
        let batch = c.first_collision(&flat).unwrap_or(qs.len());
        prop_assert!(batch <= first, "batch {} after scalar {}", batch, first);
        if batch < first {
            prop_assert!(c.distance(&qs[batch]).unwrap().unwrap() < NEAR);
        }
        let (from, to) = (&qs[0], &qs[qs.len() - 1]);
        let line: Vec<Vec<f64>> = (1..=states)
            .map(|k| {
                let t = k as f64 / states as f64;
                from.iter().zip(to).map(|(a, b)| a + t * (b - a)).collect()
            })
            .collect();
        let free = line.iter().all(|q| c.is_free(q));
        let edge = c.edge_is_free(from, to, states);
        prop_assert!(free || !edge, "the edge check missed a collision");
        if free && !edge {
            let closest = line.iter().map(|q| c.distance(q).unwrap().unwrap()).fold(f64::INFINITY, f64::min);
            prop_assert!(closest < NEAR);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// A checker moved to a new scene (the sphere model keeps its robot part and builds
    /// only the obstacles) answers as one built on that scene: states, distances, batches
    /// and edges.
    #[test]
    fn a_checker_moved_to_a_scene_answers_as_one_built_on_it(
        q in config(),
        from in config(),
        frame in 1usize..8,
        offset in prop::array::uniform3(-0.15f64..0.15),
        size in prop::array::uniform3(0.005f64..0.15),
        turn in prop::array::uniform3(-3.0f64..3.0),
        kind in 0u8..4,
        states in 1usize..40,
    ) {
        let scene = obstacle(&q, frame, offset, size, turn, kind);
        let (mut built, mut built_exact) = checkers(geometry(), scene.clone());
        let (mut moved, mut moved_exact) = checkers(geometry(), stacking_scene());
        moved.set_object_enabled("tower_0", false).unwrap();
        moved.set_scene(scene.clone()).unwrap();
        moved_exact.set_scene(scene).unwrap();
        prop_assert!(moved.object_enabled("obstacle").unwrap());
        prop_assert!(moved.object_enabled("tower_0").is_err());
        for p in [&q, &from] {
            prop_assert_eq!(moved.is_free(p), built.is_free(p));
            prop_assert_eq!(moved.distance(p).unwrap(), built.distance(p).unwrap());
            prop_assert_eq!(moved_exact.is_free(p), built_exact.is_free(p));
        }
        let flat: Vec<f64> = from.iter().chain(&q).copied().collect();
        prop_assert_eq!(moved.first_collision(&flat), built.first_collision(&flat));
        prop_assert_eq!(
            moved.edge_is_free(&from, &q, states),
            built.edge_is_free(&from, &q, states)
        );
    }
}

/// The random obstacles above are not a vacuous test: with a fixed seed a good share of
/// them touch the robot, and every exact contact is a sphere contact.
#[test]
fn random_obstacles_often_touch_the_robot() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut hits, trials) = (0, 200);
    for _ in 0..trials {
        let q: Vec<f64> = (0..7)
            .map(|i| rng.random_range(PANDA_LOWER[i]..PANDA_UPPER[i]))
            .collect();
        let pick = |rng: &mut ChaCha8Rng, lo: f64, hi: f64| -> [f64; 3] {
            std::array::from_fn(|_| rng.random_range(lo..hi))
        };
        let (offset, size, turn) = (
            pick(&mut rng, -0.15, 0.15),
            pick(&mut rng, 0.005, 0.15),
            pick(&mut rng, -3.0, 3.0),
        );
        let scene = obstacle(
            &q,
            rng.random_range(1..8),
            offset,
            size,
            turn,
            rng.random_range(0..4),
        );
        let (mut spheres, mut parry) = checkers(world_only(geometry()), scene);
        if !parry.is_free(&q) {
            hits += 1;
            assert!(!spheres.is_free(&q));
        }
    }
    assert!(
        hits > trials / 5,
        "only {hits} of {trials} obstacles touch the robot"
    );
}
