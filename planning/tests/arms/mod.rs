//! A Kinova Gen3-like 7-joint arm with four continuous joints (1, 3, 5, 7), built with
//! reach-kinematics' `ChainBuilder` from the joint origins of Kinova's published
//! description (`kortex_description`, gen3 7-dof: origins, axes, limits, speeds), with
//! capsule collision geometry of our own along its links. Shared by the tests and the
//! `seam` example.
#![allow(dead_code, unreachable_pub)]

use reach_collision::nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use reach_collision::{Body, Primitive, RobotGeometry};
use reach_kinematics::{Chain, ChainBuilder, JointLimits, JointSpec};
use std::f64::consts::{FRAC_PI_2, PI};

/// Joint origins in the previous joint's frame: translation (m) and URDF roll-pitch-yaw.
const ORIGINS: [([f64; 3], [f64; 3]); 7] = [
    ([0.0, 0.0, 0.15643], [PI, 0.0, 0.0]),
    ([0.0, 0.005375, -0.12838], [FRAC_PI_2, 0.0, 0.0]),
    ([0.0, -0.21038, -0.006375], [-FRAC_PI_2, 0.0, 0.0]),
    ([0.0, 0.006375, -0.21038], [FRAC_PI_2, 0.0, 0.0]),
    ([0.0, -0.20843, -0.006375], [-FRAC_PI_2, 0.0, 0.0]),
    ([0.0, 0.00017505, -0.10593], [FRAC_PI_2, 0.0, 0.0]),
    ([0.0, -0.10593, -0.00017505], [-FRAC_PI_2, 0.0, 0.0]),
];

/// Position limits of the bounded joints 2, 4, 6 (rad); the others are continuous.
const BOUNDED: [(usize, f64); 3] = [(1, 2.41), (3, 2.66), (5, 2.23)];

/// Speed limits (rad/s): 80 deg/s for the large actuators, 70 deg/s for the small ones.
pub const VELOCITY: [f64; 7] = [1.3963, 1.3963, 1.3963, 1.3963, 1.2218, 1.2218, 1.2218];
/// Acceleration limits (rad/s^2): our choice, the description gives none.
pub const ACCELERATION: [f64; 7] = [5.0; 7];
/// Which joints are continuous.
pub const CONTINUOUS: [bool; 7] = [true, false, true, false, true, false, true];

/// The flange (end-effector frame) beyond joint 7's frame.
fn flange() -> Isometry3<f64> {
    pose([0.0, 0.0, -0.061525], [PI, 0.0, 0.0])
}

/// The tool point: 0.12 m out along the flange's z (a short gripper).
pub const TOOL_LENGTH: f64 = 0.12;

fn pose(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// The arm, `base_link` to the tool point.
pub fn gen3() -> Chain {
    let mut builder = ChainBuilder::new().name("gen3").base_link("base_link");
    for (i, (xyz, rpy)) in ORIGINS.iter().enumerate() {
        let name = format!("joint_{}", i + 1);
        let origin = pose(*xyz, *rpy);
        let spec = match BOUNDED.iter().find(|(j, _)| *j == i) {
            Some(&(_, limit)) => JointSpec::revolute(&name, origin, Vector3::z())
                .with_limits(JointLimits::new(-limit, limit).with_velocity(VELOCITY[i])),
            None => JointSpec::continuous(&name, origin, Vector3::z()),
        };
        builder = builder.joint(spec.with_child_link(&format!("link_{}", i + 1)));
    }
    builder
        .tool(flange() * Translation3::new(0.0, 0.0, TOOL_LENGTH))
        .build()
        .expect("the Gen3 description is consistent")
}

/// Capsules along the links (joint origin to the next joint's origin) and the gripper;
/// links two apart may touch (the capsules of a short link's neighbours overlap at sharp
/// bends, which the real shells do not).
pub fn gen3_geometry() -> RobotGeometry {
    let mut g = RobotGeometry::new();
    let radius = 0.04;
    for i in 0..7 {
        let end = if i + 1 < 7 {
            Vector3::from(ORIGINS[i + 1].0)
        } else {
            (flange() * Translation3::new(0.0, 0.0, TOOL_LENGTH))
                .translation
                .vector
        };
        let capsule = Primitive::capsule_between(Point3::origin(), Point3::from(end), radius)
            .expect("a valid capsule");
        let link = format!("link_{}", i + 1);
        g.add_body(Body::new(&link, &link, vec![capsule]))
            .expect("unique body names");
    }
    for i in 1..=5 {
        g.allow(&format!("link_{i}"), &format!("link_{}", i + 2))
            .expect("known bodies");
    }
    g
}
