//! The seed's circle check and the course's segment/box check against hand-computed cases.

use nalgebra::Point3;
use reach_collision::{
    AxisBox, BlockCircle, Checker, Circle, CollisionError, GripperCircles, SegmentChecker,
    load_map, segment_hits_box,
};
use reach_kinematics::robots;

const EPS: f64 = 1e-9;

fn circle(x: f64, y: f64, radius: f64) -> Circle {
    Circle { x, y, radius }
}

#[test]
fn circles_touching_count_as_a_hit_and_just_clear_do_not() {
    // 3-4-5 triangle: centres 5 apart, radii 2 + 3.
    let a = circle(0.0, 0.0, 2.0);
    assert!(a.touches(&circle(3.0, 4.0, 3.0)));
    assert!(!a.touches(&circle(3.0, 4.0, 3.0 - EPS)));
    assert!(!a.touches(&circle(3.0 + EPS, 4.0, 3.0)));
    // One inside the other, and concentric.
    assert!(a.touches(&circle(0.5, 0.0, 0.1)));
    assert!(a.touches(&circle(0.0, 0.0, 5.0)));
}

#[test]
fn panda_footprint_counts_the_circles_that_hit() {
    let width = 0.06;
    let gripper = GripperCircles::panda(width).unwrap();
    let circles = gripper.circles();
    assert_eq!(circles.len(), 8);
    // Four circles per finger, each finger beyond half the opening.
    let inner = circles
        .iter()
        .map(|c| c.y.abs() - c.radius)
        .fold(f64::INFINITY, f64::min);
    assert!(inner < 0.5 * width && inner > 0.5 * width - 0.01);
    assert_eq!(circles.iter().filter(|c| c.y > 0.0).count(), 4);
    // A block exactly between the fingers, narrower than the opening: no hit.
    let grasped = BlockCircle::from([0.0, 0.0, 0.5 * width - 0.011, 0.0]);
    assert_eq!(gripper.hits(0.0, 0.0, 0.0, &[grasped]), 0);
    // A block circle overlapping the outermost circle of the +y finger by 1 nm, from
    // outside on that circle's line x = +q: only that one circle reaches it; 1 nm further
    // out it is clear (exact touching is the 3-4-5 case above).
    let outer = circles
        .iter()
        .filter(|c| c.y > 0.0 && c.x > 0.0)
        .map(|c| c.y + c.radius)
        .fold(0.0, f64::max);
    let x = circles.iter().find(|c| c.x > 0.0).unwrap().x;
    let touching = BlockCircle::from([x, outer + 0.02 - EPS, 0.02, 0.0]);
    assert_eq!(gripper.hits(0.0, 0.0, 0.0, &[touching]), 1);
    let clear = BlockCircle::from([x, outer + 0.02 + EPS, 0.02, 0.0]);
    assert_eq!(gripper.hits(0.0, 0.0, 0.0, &[clear]), 0);
    // Turned 90 degrees the same block is beside the fingers' width, far from them.
    assert_eq!(
        gripper.hits(0.0, 0.0, std::f64::consts::FRAC_PI_2, &[touching]),
        0
    );
    // A block swallowing the whole gripper hits all eight; each circle counts once.
    let huge = [
        BlockCircle::from([0.0, 0.0, 1.0, 0.0]),
        BlockCircle::from([0.1, 0.0, 1.0, 0.0]),
    ];
    assert_eq!(gripper.hits(0.0, 0.0, 0.3, &huge), 8);
}

#[test]
fn gripper_inputs_are_checked() {
    assert!(matches!(
        GripperCircles::panda(-0.01),
        Err(CollisionError::InvalidSize { .. })
    ));
    assert!(matches!(
        GripperCircles::new(vec![]),
        Err(CollisionError::EmptyGeometry { .. })
    ));
    let bad = vec![circle(0.0, 0.0, 0.0)];
    assert!(matches!(
        GripperCircles::new(bad),
        Err(CollisionError::InvalidSize { .. })
    ));
    let nan = vec![circle(f64::NAN, 0.0, 0.1)];
    assert!(matches!(
        GripperCircles::new(nan),
        Err(CollisionError::NonFinitePose { .. })
    ));
}

fn unit_box() -> AxisBox {
    AxisBox::new([0.0; 3], [1.0; 3]).unwrap()
}

fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
    Point3::new(x, y, z)
}

#[test]
fn segment_touching_a_face_hits_and_just_clear_does_not() {
    let b = unit_box();
    // Ends exactly on the face x = 0.
    assert!(segment_hits_box(&p(-1.0, 0.5, 0.5), &p(0.0, 0.5, 0.5), &b));
    assert!(!segment_hits_box(
        &p(-1.0, 0.5, 0.5),
        &p(-EPS, 0.5, 0.5),
        &b
    ));
    // Grazes the edge x = 1, z = 1 along y.
    assert!(segment_hits_box(&p(1.0, -1.0, 1.0), &p(1.0, 2.0, 1.0), &b));
    assert!(!segment_hits_box(
        &p(1.0 + EPS, -1.0, 1.0),
        &p(1.0 + EPS, 2.0, 1.0),
        &b
    ));
    // A diagonal that passes the corner (1, 1, 1) just outside: x + y = 2 + 2 eps.
    assert!(!segment_hits_box(
        &p(2.0 + 2.0 * EPS, 0.0, 1.0),
        &p(0.0, 2.0 + 2.0 * EPS, 1.0),
        &b
    ));
    assert!(segment_hits_box(&p(2.0, 0.0, 1.0), &p(0.0, 2.0, 1.0), &b));
}

#[test]
fn segment_inside_and_through() {
    let b = unit_box();
    assert!(segment_hits_box(&p(0.2, 0.3, 0.4), &p(0.6, 0.7, 0.8), &b));
    assert!(segment_hits_box(&p(0.5, 0.5, 0.5), &p(0.5, 0.5, 0.5), &b));
    assert!(segment_hits_box(
        &p(-5.0, -5.0, -5.0),
        &p(5.0, 5.0, 5.0),
        &b
    ));
    assert!(!segment_hits_box(&p(2.0, 2.0, 2.0), &p(3.0, 3.0, 3.0), &b));
    // Pointing at the box but stopping short.
    assert!(!segment_hits_box(
        &p(-2.0, 0.5, 0.5),
        &p(-0.5, 0.5, 0.5),
        &b
    ));
}

#[test]
fn parallel_segments_hit_only_inside_the_slab() {
    let b = unit_box();
    // Parallel to x, in the face plane z = 1 (touching), and just above it.
    assert!(segment_hits_box(&p(-1.0, 0.5, 1.0), &p(2.0, 0.5, 1.0), &b));
    assert!(!segment_hits_box(
        &p(-1.0, 0.5, 1.0 + EPS),
        &p(2.0, 0.5, 1.0 + EPS),
        &b
    ));
    // Parallel to z beside the box.
    assert!(!segment_hits_box(&p(1.5, 0.5, -1.0), &p(1.5, 0.5, 2.0), &b));
    // A NaN end point is never "clear".
    assert!(segment_hits_box(
        &p(f64::NAN, 9.0, 9.0),
        &p(9.0, 9.0, 9.0),
        &b
    ));
}

#[test]
fn map_files_parse_and_name_the_bad_line() {
    let text = "# course map\nboundary -1 -1 0 1 1 2\n\nblock 0.1 0.2 0.0  0.3 0.4 0.5  # a pillar\nblock -0.5 -0.5 0 -0.4 -0.4 0.1\n";
    let boxes = load_map(text).unwrap();
    assert_eq!(boxes.len(), 2);
    assert_eq!(
        (boxes[0].min(), boxes[0].max()),
        ([0.1, 0.2, 0.0], [0.3, 0.4, 0.5])
    );
    for (bad, line) in [
        ("block 0 0 0 1 1\n", 1),
        ("# ok\nblock 0 0 0 1 1 x\n", 2),
        ("\n\nwall 0 0 0 1 1 1\n", 3),
        ("block 0 0 0 1 1 1\nblock 1 0 0 0 1 1\n", 2),
        ("block 0 0 0 1 1 1 1\n", 1),
    ] {
        match load_map(bad) {
            Err(CollisionError::MapLine { line: got, .. }) => assert_eq!(got, line, "{bad:?}"),
            other => panic!("{bad:?} gave {other:?}"),
        }
    }
}

#[test]
fn segment_checker_uses_the_seed_joint_centres() {
    let chain = robots::panda();
    let mut data = chain.new_data();
    chain
        .update_frames(&robots::PANDA_SEED_CONFIGURATION, &mut data)
        .unwrap();
    // DESIGN.md: at this configuration joint 4's centre is (0.0825, 0, 0.649) and joint 5's
    // is (0.2075, 0, 0.7315): a thin box across the middle of that segment is hit.
    let mid = [0.145, 0.0, 0.69025];
    let across = AxisBox::new(
        [mid[0] - 0.001, -0.1, mid[2] - 0.001],
        [mid[0] + 0.001, 0.1, mid[2] + 0.001],
    )
    .unwrap();
    let mut checker = SegmentChecker::new(&chain, vec![across], 0.0).unwrap();
    assert!(checker.in_collision(data.frames()));
    // The same box 1 cm above the segment is clear; a 1 cm padding makes it touch again.
    let above = AxisBox::new(
        [mid[0] - 0.001, -0.1, mid[2] + 0.0105],
        [mid[0] + 0.001, 0.1, mid[2] + 0.0125],
    )
    .unwrap();
    assert!(
        !SegmentChecker::new(&chain, vec![above], 0.0)
            .unwrap()
            .in_collision(data.frames())
    );
    assert!(
        SegmentChecker::new(&chain, vec![above], 0.011)
            .unwrap()
            .in_collision(data.frames())
    );
    assert!(checker.distance(data.frames()).is_none());
}
