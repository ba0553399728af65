//! Bodies on frames off the base-to-tip path (Franka's prismatic fingers, extra frames
//! `dof + 1` and `dof + 2`, both riding on the hand's frame `dof`): which pairs count as
//! adjacent, and the SIMD batch's forward kinematics of those frames.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reach_collision::{
    Body, ParryChecker, Primitive, RobotChecker, RobotGeometry, Scene, Shape, SphereChecker,
};
use reach_kinematics::{Chain, robots};

fn franka() -> Chain {
    Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp").unwrap()
}

fn ball(r: f64, at: [f64; 3]) -> Primitive {
    Primitive::at(Shape::sphere(r).unwrap(), at)
}

/// A hand ball and one ball per finger, all overlapping with the fingers closed.
fn hand_and_fingers() -> RobotGeometry {
    let mut g = RobotGeometry::new();
    g.add_body(Body::new(
        "hand",
        "panda_hand",
        vec![ball(0.03, [0.0, 0.0, 0.06])],
    ))
    .unwrap();
    g.add_body(Body::new(
        "left",
        "panda_leftfinger",
        vec![ball(0.012, [0.0, 0.0, 0.02])],
    ))
    .unwrap();
    g.add_body(Body::new(
        "right",
        "panda_rightfinger",
        vec![ball(0.012, [0.0, 0.0, 0.02])],
    ))
    .unwrap();
    g
}

fn frames_of(chain: &Chain) -> [usize; 3] {
    ["panda_hand", "panda_leftfinger", "panda_rightfinger"].map(|l| chain.link(l).unwrap().frame())
}

#[test]
fn the_fingers_are_siblings_on_the_hand_not_neighbours_of_each_other() {
    let chain = franka();
    let dof = chain.dof();
    // The frame indices that fooled an index-difference rule: left - hand = 1 and right -
    // left = 1, right - hand = 2.
    assert_eq!(frames_of(&chain), [dof, dof + 1, dof + 2]);
    let q = robots::PANDA_NEUTRAL;
    // Hand and either finger are adjacent (one joint between them): allowed. The fingers
    // are not: the closed fingers' balls collide.
    let mut parry = RobotChecker::<ParryChecker>::new(
        chain.clone(),
        hand_and_fingers(),
        Scene::new(),
        Default::default(),
    )
    .unwrap();
    let mut spheres = RobotChecker::<SphereChecker>::new(
        chain.clone(),
        hand_and_fingers(),
        Scene::new(),
        Default::default(),
    )
    .unwrap();
    assert!(!parry.is_free(&q) && !spheres.is_free(&q));
    // Allowing the finger pair leaves only hand-finger pairs, which are adjacent.
    let mut g = hand_and_fingers();
    g.allow("left", "right").unwrap();
    let mut parry = RobotChecker::<ParryChecker>::new(
        chain.clone(),
        g.clone(),
        Scene::new(),
        Default::default(),
    )
    .unwrap();
    let mut spheres = RobotChecker::<SphereChecker>::new(
        chain.clone(),
        g.clone(),
        Scene::new(),
        Default::default(),
    )
    .unwrap();
    assert!(parry.is_free(&q) && spheres.is_free(&q));
    // With the adjacency rule off the hand-finger overlaps count again.
    g.set_adjacent_allowed(false);
    let mut parry =
        RobotChecker::<ParryChecker>::new(chain, g, Scene::new(), Default::default()).unwrap();
    assert!(!parry.is_free(&q));
}

/// A scene of small balls scattered around the hand's workspace, and a body on each finger.
fn cluttered() -> (RobotGeometry, Scene) {
    let mut g = RobotGeometry::new();
    for (name, link) in [("left", "panda_leftfinger"), ("right", "panda_rightfinger")] {
        g.add_body(Body::new(name, link, vec![ball(0.02, [0.0, 0.0, 0.03])]))
            .unwrap();
    }
    g.allow("left", "right").unwrap();
    let mut scene = Scene::new();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for i in 0..40 {
        let at = [
            rng.random_range(-0.8..0.8),
            rng.random_range(-0.8..0.8),
            rng.random_range(0.0..1.0),
        ];
        scene.add(&format!("ball{i}"), ball(0.06, at)).unwrap();
    }
    (g, scene)
}

#[test]
fn the_simd_batch_poses_the_fingers_as_the_scalar_check_does() {
    let chain = franka();
    let (g, scene) = cluttered();
    let mut c =
        RobotChecker::<SphereChecker>::new(chain.clone(), g, scene, Default::default()).unwrap();
    c.set_extra_position("panda_finger_joint1", 0.035).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (mut hits, mut disagree) = (0, 0);
    for _ in 0..2000 {
        let q: Vec<f64> = chain
            .lower_limits()
            .iter()
            .zip(chain.upper_limits())
            .map(|(lo, hi)| rng.random_range(*lo..*hi))
            .collect();
        let scalar = !c.is_free(&q);
        let batch = c.first_collision(&q).is_some();
        // The lanes grow radii by 1e-5 m: they may only add collisions, and at random
        // configurations that margin decides essentially none.
        assert!(!scalar || batch, "scalar collides, batch does not at {q:?}");
        hits += usize::from(scalar);
        disagree += usize::from(scalar != batch);
        // An edge of length 0 checks `q` itself through the same lanes.
        assert_eq!(c.edge_is_free(&q, &q, 1), !batch);
    }
    assert!(hits > 50, "the scene should be hit often, {hits}");
    assert_eq!(disagree, 0);
}

#[test]
fn the_batch_follows_the_finger_opening() {
    let chain = franka();
    // A ball where the closed left finger's body sits at the neutral pose.
    let mut data = chain.new_data();
    chain
        .update_frames(&robots::PANDA_NEUTRAL, &mut data)
        .unwrap();
    let frame = chain.link("panda_leftfinger").unwrap().frame();
    let p = data.frames()[frame] * nalgebra::Point3::new(0.0, 0.0, 0.03);
    let mut scene = Scene::new();
    scene.add("pin", ball(0.004, [p.x, p.y, p.z])).unwrap();
    let mut g = RobotGeometry::new();
    g.add_body(Body::new(
        "left",
        "panda_leftfinger",
        vec![ball(0.01, [0.0, 0.0, 0.03])],
    ))
    .unwrap();
    let mut c = RobotChecker::<SphereChecker>::new(chain, g, scene, Default::default()).unwrap();
    let q = robots::PANDA_NEUTRAL;
    assert!(!c.is_free(&q) && c.first_collision(&q).is_some() && !c.edge_is_free(&q, &q, 1));
    c.set_extra_position("panda_finger_joint1", 0.03).unwrap();
    assert!(c.is_free(&q) && c.first_collision(&q).is_none() && c.edge_is_free(&q, &q, 1));
}
