//! A robot that is not built in: a UR5-class arm loaded from its URDF. Prints the joints the
//! URDF gives (names, axes, limits), the frames and the tool pose at a working configuration,
//! the Jacobian and the manipulability, and checks the URDF chain against the UR5's classic
//! DH table.
//!
//! `cargo run --release -p reach-kinematics --example ur5_fk [-- path/to/ur5.urdf]`

use reach_kinematics::nalgebra::{Isometry3, UnitQuaternion, Vector3};
use reach_kinematics::{Chain, DhConvention, DhRow, KinematicsError};
use std::f64::consts::{FRAC_PI_2, PI};

/// Elbow up, the tool pointing down: where a UR5 usually works.
const WORKING: [f64; 6] = [0.0, -FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, 0.0];

fn main() -> Result<(), KinematicsError> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/robots/ur5.urdf").to_owned());
    // `tool0` is the flange frame of ROS-Industrial's convention: z out of the flange.
    let chain = Chain::from_urdf_file(&path, "base_link", "tool0")?;
    let mut data = chain.new_data();
    println!("{} from {path}: {} joints", chain.name(), chain.dof());
    for joint in chain.joints() {
        let (axis, limits) = (joint.axis(), joint.limits());
        println!(
            "  {:<20} axis ({:+.0}, {:+.0}, {:+.0})  [{:+.4}, {:+.4}] rad  {:.2} rad/s",
            joint.name(),
            axis.x,
            axis.y,
            axis.z,
            limits.lower,
            limits.upper,
            limits.velocity.unwrap_or(f64::NAN),
        );
    }

    let q = WORKING;
    chain.update_frames(&q, &mut data)?;
    println!("joint frames at q = {q:.4?} (origin, z axis):");
    for (i, frame) in data.frames().iter().enumerate() {
        let (o, z) = (frame.translation.vector, frame.rotation.matrix().column(2));
        println!(
            "  frame {i}: ({:+.5}, {:+.5}, {:+.5})  z ({:+.3}, {:+.3}, {:+.3})",
            o.x, o.y, o.z, z[0], z[1], z[2]
        );
    }
    let tool = chain.forward_kinematics(&q, &mut data)?;
    let t = tool.translation.vector;
    println!("tool0 position (m): ({:.5}, {:.5}, {:.5})", t.x, t.y, t.z);
    println!(
        "tool0 rotation:{:.4}",
        tool.rotation.to_rotation_matrix().matrix()
    );
    let jacobian = chain.jacobian(&q, &mut data)?;
    println!("geometric Jacobian at tool0 (linear rows, then angular):{jacobian:.4}");
    println!(
        "manipulability: {:.5}",
        chain.manipulability(&q, &mut data)?
    );

    // The classic UR5 DH table describes the same arm in a base frame turned half a turn
    // about z (the URDF's `base` link); the tool points agree.
    let dh = ur5_dh()?;
    let mut dh_data = dh.new_data();
    let mut gap: f64 = 0.0;
    for q in [[0.0; 6], WORKING, [0.3, -1.2, 1.9, -2.4, -1.1, 0.7]] {
        let a = chain.forward_kinematics(&q, &mut data)?.translation.vector;
        let b = dh.forward_kinematics(&q, &mut dh_data)?.translation.vector;
        gap = gap.max((a - b).norm());
    }
    println!("URDF chain vs the DH table, tool point: largest distance {gap:.1e} m");
    assert!(gap < 1e-9, "the URDF and the DH table disagree");
    Ok(())
}

/// The UR5's standard DH parameters (d1, a2, a3, d4, d5, d6).
fn ur5_dh() -> Result<Chain, KinematicsError> {
    let rows = [
        DhRow::revolute(0.0, FRAC_PI_2, 0.089159, 0.0),
        DhRow::revolute(-0.425, 0.0, 0.0, 0.0),
        DhRow::revolute(-0.39225, 0.0, 0.0, 0.0),
        DhRow::revolute(0.0, FRAC_PI_2, 0.10915, 0.0),
        DhRow::revolute(0.0, -FRAC_PI_2, 0.09465, 0.0),
        DhRow::revolute(0.0, 0.0, 0.0823, 0.0),
    ];
    let half_turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI);
    Chain::from_dh(&rows, DhConvention::Standard)?
        .with_base(Isometry3::from_parts(Default::default(), half_turn))
}
