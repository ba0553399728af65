//! Real URDFs as ROS tools export them (xacro output with meshes, inertials, transmissions,
//! `<gazebo>` and `<ros2_control>` tags): a UR5-class 6-axis arm and a KUKA iiwa-class 7-axis
//! arm, each checked against known poses and against an independent DH model.

use proptest::prelude::*;
use reach_kinematics::nalgebra::{Isometry3, UnitQuaternion, Vector3};
use reach_kinematics::{Chain, DhConvention, DhRow};
use std::f64::consts::{FRAC_PI_2, PI};

const UR5: &str = include_str!("../robots/ur5.urdf");
const IIWA: &str = include_str!("../robots/iiwa14.urdf");

fn ur5() -> Chain {
    Chain::from_urdf_str(UR5, "base_link", "ee_link").unwrap()
}

fn iiwa() -> Chain {
    Chain::from_urdf_str(IIWA, "iiwa_link_0", "iiwa_link_ee").unwrap()
}

/// The UR5's classic DH table (d1, a2, a3, d4, d5, d6), whose base frame is the URDF's
/// `base_link` turned half a turn about z.
fn ur5_dh() -> Chain {
    let rows = [
        DhRow::revolute(0.0, FRAC_PI_2, 0.089159, 0.0),
        DhRow::revolute(-0.425, 0.0, 0.0, 0.0),
        DhRow::revolute(-0.39225, 0.0, 0.0, 0.0),
        DhRow::revolute(0.0, FRAC_PI_2, 0.10915, 0.0),
        DhRow::revolute(0.0, -FRAC_PI_2, 0.09465, 0.0),
        DhRow::revolute(0.0, 0.0, 0.0823, 0.0),
    ];
    Chain::from_dh(&rows, DhConvention::Standard)
        .unwrap()
        .with_base(Isometry3::from_parts(
            Default::default(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), PI),
        ))
        .unwrap()
}

/// The iiwa as a standard-DH chain with every twist +-pi/2 and the 0.36 / 0.42 / 0.40 / 0.126 m
/// offsets between its centres.
fn iiwa_dh() -> Chain {
    let alphas = [
        -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, 0.0,
    ];
    let ds = [0.36, 0.0, 0.42, 0.0, 0.40, 0.0, 0.126];
    let rows: Vec<DhRow> = alphas
        .iter()
        .zip(ds)
        .map(|(&alpha, d)| DhRow::revolute(0.0, alpha, d, 0.0))
        .collect();
    Chain::from_dh(&rows, DhConvention::Standard).unwrap()
}

fn tool_position(chain: &Chain, q: &[f64]) -> Vector3<f64> {
    chain
        .forward_kinematics(q, &mut chain.new_data())
        .unwrap()
        .translation
        .vector
}

#[test]
fn fixtures_load_with_their_joints_and_limits() {
    let ur5 = ur5();
    assert_eq!((ur5.name(), ur5.dof()), ("ur5", 6));
    assert_eq!(ur5.joints()[0].name(), "shoulder_pan_joint");
    assert_eq!(ur5.joints()[5].limits().velocity, Some(3.2));
    assert!((ur5.upper_limits()[2] - 2.0 * PI).abs() < 1e-12);
    let iiwa = iiwa();
    assert_eq!((iiwa.name(), iiwa.dof()), ("iiwa14", 7));
    assert!((iiwa.upper_limits()[6] - 175f64.to_radians()).abs() < 1e-12);
    // Links joined by fixed joints keep their names.
    assert!(ur5.link("ee_link").is_some() && iiwa.link("iiwa_link_ee").is_some());
}

#[test]
fn ur5_zero_pose() {
    // Arm stretched along +x, wrist offsets stacking up along +y.
    let p = tool_position(&ur5(), &[0.0; 6]);
    assert!(
        (p - Vector3::new(0.81725, 0.19145, -0.005491)).norm() < 1e-9,
        "{p}"
    );
}

#[test]
fn iiwa_zero_and_elbow_poses() {
    let chain = iiwa();
    let p = tool_position(&chain, &[0.0; 7]);
    assert!((p - Vector3::new(0.0, 0.0, 1.306)).norm() < 1e-9, "{p}");
    // Folding joint 4 by 90 degrees swings the 0.4 + 0.126 m forearm horizontal.
    let p = tool_position(&chain, &[0.0, 0.0, 0.0, FRAC_PI_2, 0.0, 0.0, 0.0]);
    assert!(
        (p.z - 0.78).abs() < 1e-9
            && (p.norm_squared() - 0.78f64.powi(2) - 0.526f64.powi(2)).abs() < 1e-9,
        "{p}"
    );
}

#[test]
fn an_alternative_tip_shortens_the_chain() {
    let wrist = Chain::from_urdf_str(UR5, "base_link", "wrist_2_link").unwrap();
    assert_eq!(wrist.dof(), 5);
    let tool0 = Chain::from_urdf_str(UR5, "world", "tool0").unwrap();
    assert_eq!(tool0.dof(), 6);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn ur5_urdf_agrees_with_its_dh_table(q in prop::array::uniform6(-PI..PI)) {
        let (a, b) = (tool_position(&ur5(), &q), tool_position(&ur5_dh(), &q));
        prop_assert!((a - b).norm() < 1e-12, "{a} vs {b}");
    }

    #[test]
    fn iiwa_urdf_agrees_with_its_dh_table(q in prop::array::uniform7(-2.9..2.9f64)) {
        let urdf = iiwa();
        let dh = iiwa_dh();
        // Both end 0.126 m past the wrist centre along the flange axis.
        let (a, b) = (tool_position(&urdf, &q), tool_position(&dh, &q));
        prop_assert!((a - b).norm() < 1e-12, "{a} vs {b}");
        let mut d = urdf.new_data();
        urdf.update_frames(&q, &mut d).unwrap();
        let mut e = dh.new_data();
        dh.update_frames(&q, &mut e).unwrap();
        // The elbow (frame 4) sits at the same place in both models.
        let (ea, eb) = (d.frame(4).unwrap().translation.vector, e.frame(5).unwrap().translation.vector);
        prop_assert!((ea - eb).norm() < 1e-12);
    }
}
