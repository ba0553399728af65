//! Ready-made chains: the Franka Emika Panda from its URDF and from the seed report's DH table.
//!
//! Both Panda chains end at the hand's tool point (0.103 m beyond the hand, between the
//! fingertips), carry Franka's position, velocity and acceleration limits, and know the seed's
//! joint-centre points, so [`Chain::joint_centres`] gives the seed's joint positions.
//!
//! ```
//! use reach_kinematics::robots::*;
//! assert_eq!(PANDA_LOWER.len(), 7);
//! assert!(PANDA_LOWER.iter().zip(PANDA_UPPER).all(|(lo, hi)| *lo < hi));
//! assert!(panda().within_limits(&PANDA_NEUTRAL) && panda().within_limits(&PANDA_SEED_CONFIGURATION));
//! assert_eq!(PANDA_VELOCITY[6], 2.61);
//! assert_eq!(PANDA_ACCELERATION[1], 7.5);
//! assert_eq!(2.0 * PANDA_FINGER_TRAVEL, 0.08);
//! assert_eq!(panda_dh().joint_centre_points()[5].z, PANDA_DH_JOINT_CENTRE_OFFSETS[5]);
//! assert!(PANDA_URDF.contains("<robot name=\"panda\">"));
//! assert!((panda().tool().translation.z - (0.107 + PANDA_TCP_OFFSET)).abs() < 1e-12);
//! ```

use crate::{Chain, DhConvention, DhRow, JointLimits};
use nalgebra::Point3;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

/// Franka's URDF of the Panda arm and hand, as ROS tools export it.
pub const PANDA_URDF: &str = include_str!("../robots/panda.urdf");

/// Lower position limits of the Panda's seven joints (rad).
pub const PANDA_LOWER: [f64; 7] = [
    -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
];
/// Upper position limits (rad).
pub const PANDA_UPPER: [f64; 7] = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
/// Velocity limits (rad/s).
pub const PANDA_VELOCITY: [f64; 7] = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];
/// Acceleration limits (rad/s^2).
pub const PANDA_ACCELERATION: [f64; 7] = [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0];
/// Jerk limits (rad/s^3), Franka's published joint-space limits (libfranka checks them on
/// every 1 ms command).
///
/// ```
/// use reach_kinematics::robots::{PANDA_ACCELERATION, PANDA_JERK};
/// // Every joint reaches its acceleration limit in 2 ms at its jerk limit.
/// assert!(PANDA_JERK.iter().zip(PANDA_ACCELERATION).all(|(j, a)| (a / j - 0.002).abs() < 1e-12));
/// ```
pub const PANDA_JERK: [f64; 7] = [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0];
/// Franka's neutral ("ready") configuration.
pub const PANDA_NEUTRAL: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
/// The seed report's reference configuration (its Figure 1 and its IK seed).
pub const PANDA_SEED_CONFIGURATION: [f64; 7] =
    [0.0, 0.0, 0.0, -FRAC_PI_2, 0.0, FRAC_PI_2, FRAC_PI_4];
/// Distance of the hand's tool point beyond the hand (m).
pub const PANDA_TCP_OFFSET: f64 = 0.103;
/// Opening range of each finger (m); the width between them is twice this.
pub const PANDA_FINGER_TRAVEL: f64 = 0.04;

/// The seed's joint-centre offsets along each DH frame's z (its Eq. 4), joints 1 to 7.
pub const PANDA_DH_JOINT_CENTRE_OFFSETS: [f64; 7] = [0.141, 0.0, 0.195, 0.0, 0.125, -0.015, 0.051];
// The same points in the URDF link frames, which sit at the joints rather than at the
// DH frame origins: joint 1's link frame is 0.192 above the base, and so on.
const PANDA_URDF_JOINT_CENTRES: [[f64; 3]; 7] = [
    [0.0, 0.0, -0.192],
    [0.0, 0.0, 0.0],
    [0.0, 0.0, -0.121],
    [0.0, 0.0, 0.0],
    [0.0, 0.0, -0.259],
    [0.0, 0.0, -0.015],
    [0.0, 0.0, 0.051],
];

fn panda_limits(i: usize) -> JointLimits {
    JointLimits::new(PANDA_LOWER[i], PANDA_UPPER[i])
        .with_velocity(PANDA_VELOCITY[i])
        .with_acceleration(PANDA_ACCELERATION[i])
}

/// The Panda from Franka's URDF: `panda_link0` to the hand's tool point `panda_hand_tcp`, with
/// its position, velocity and acceleration limits and the seed's joint centres.
///
/// The fingers are left out ([`Chain::without_extra_frames`]), so forward kinematics computes
/// the arm's eight frames only; for fingers that move with the gripper opening, load
/// [`PANDA_URDF`] with [`Chain::from_urdf_str`].
///
/// ```
/// use reach_kinematics::robots;
/// let chain = robots::panda();
/// let tool = chain.forward_kinematics(&robots::PANDA_SEED_CONFIGURATION, &mut chain.new_data())?;
/// assert!((tool.translation.vector - nalgebra::Vector3::new(0.5545, 0.0, 0.5215)).norm() < 1e-9);
/// assert_eq!(chain.joints()[1].limits().acceleration, Some(7.5));
/// # Ok::<(), reach_kinematics::KinematicsError>(())
/// ```
pub fn panda() -> Chain {
    let chain = Chain::from_urdf_str(PANDA_URDF, "panda_link0", "panda_hand_tcp")
        .expect("the bundled Panda URDF is valid");
    let mut chain = chain.without_extra_frames();
    for (i, joint) in chain.joints.iter_mut().enumerate() {
        joint.limits = panda_limits(i);
    }
    let centres = PANDA_URDF_JOINT_CENTRES.map(Point3::from);
    chain
        .with_joint_centres(&centres)
        .expect("one centre per joint")
}

/// The seed report's Table 1: the Panda as a standard-DH chain, equal to [`panda`] in its
/// tool pose, with the same limits and joint centres.
///
/// ```
/// use reach_kinematics::robots;
/// let (dh, urdf) = (robots::panda_dh(), robots::panda());
/// let q = robots::PANDA_NEUTRAL;
/// let a = dh.forward_kinematics(&q, &mut dh.new_data())?;
/// let b = urdf.forward_kinematics(&q, &mut urdf.new_data())?;
/// assert!((a.to_homogeneous() - b.to_homogeneous()).abs().max() < 1e-12);
/// # Ok::<(), reach_kinematics::KinematicsError>(())
/// ```
pub fn panda_dh() -> Chain {
    let table = [
        (0.0, -FRAC_PI_2, 0.141 + 0.192, 0.0),
        (0.0, FRAC_PI_2, 0.0, 0.0),
        (0.0825, FRAC_PI_2, 0.121 + 0.195, 0.0),
        (-0.0825, -FRAC_PI_2, 0.0, 0.0),
        (0.0, FRAC_PI_2, 0.259 + 0.125, 0.0),
        (0.088, FRAC_PI_2, 0.0, 0.0),
        (0.0, 0.0, 0.051 + 0.159, -FRAC_PI_4),
    ];
    let rows: Vec<DhRow> = table
        .iter()
        .enumerate()
        .map(|(i, &(a, alpha, d, offset))| {
            DhRow::revolute(a, alpha, d, offset).with_limits(panda_limits(i))
        })
        .collect();
    let centres = PANDA_DH_JOINT_CENTRE_OFFSETS.map(|z| Point3::new(0.0, 0.0, z));
    Chain::from_dh(&rows, DhConvention::Standard)
        .and_then(|c| c.with_joint_centres(&centres))
        .map(|mut c| {
            c.name = "panda_dh".into();
            c
        })
        .expect("the seed's DH table is valid")
}
