//! The seed report's reference values for the Panda, on both the URDF and the DH chain.

use reach_kinematics::nalgebra::{Matrix3, Point3, Vector3};
use reach_kinematics::{Chain, robots};

const TOL: f64 = 1e-9;

fn both() -> [(&'static str, Chain); 2] {
    [("urdf", robots::panda()), ("dh", robots::panda_dh())]
}

#[test]
fn tool_pose_at_the_seed_configuration() {
    for (name, chain) in both() {
        let tool = chain
            .forward_kinematics(&robots::PANDA_SEED_CONFIGURATION, &mut chain.new_data())
            .unwrap();
        let p = tool.translation.vector;
        assert!(
            (p - Vector3::new(0.5545, 0.0, 0.5215)).norm() < TOL,
            "{name}: {p}"
        );
        let r = tool.rotation.to_rotation_matrix().into_inner();
        let expected = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
        assert!((r - expected).abs().max() < TOL, "{name}: {r}");
    }
}

#[test]
fn joint_centres_at_the_seed_configuration() {
    let expected = [
        [0.0, 0.0, 0.141],
        [0.0, 0.0, 0.333],
        [0.0, 0.0, 0.528],
        [0.0825, 0.0, 0.649],
        [0.2075, 0.0, 0.7315],
        [0.4665, 0.015, 0.7315],
        [0.5545, 0.0, 0.6805],
        [0.5545, 0.0, 0.5215],
    ];
    for (name, chain) in both() {
        let got = chain
            .joint_centres(&robots::PANDA_SEED_CONFIGURATION, &mut chain.new_data())
            .unwrap();
        assert_eq!(got.len(), expected.len());
        for (i, (g, e)) in got.iter().zip(expected).enumerate() {
            assert!(
                (g - Point3::from(e)).norm() < TOL,
                "{name} centre {i}: {g} vs {e:?}"
            );
        }
    }
}

#[test]
fn panda_limits_and_tool_point() {
    let chain = robots::panda();
    assert_eq!(chain.dof(), 7);
    assert_eq!(chain.lower_limits(), robots::PANDA_LOWER);
    assert_eq!(chain.upper_limits(), robots::PANDA_UPPER);
    for (i, joint) in chain.joints().iter().enumerate() {
        assert_eq!(joint.limits().velocity, Some(robots::PANDA_VELOCITY[i]));
        assert_eq!(
            joint.limits().acceleration,
            Some(robots::PANDA_ACCELERATION[i])
        );
    }
    // The tool point sits 0.103 m along the hand's z.
    let mut data = chain.new_data();
    chain
        .update_frames(&robots::PANDA_NEUTRAL, &mut data)
        .unwrap();
    let hand = chain
        .link_pose(chain.link("panda_hand").unwrap(), &data)
        .unwrap();
    let tool = data.tool_pose();
    let offset = hand.inverse() * tool;
    assert!((offset.translation.vector - Vector3::new(0.0, 0.0, 0.103)).norm() < 1e-12);
    assert!((offset.rotation.matrix() - Matrix3::identity()).abs().max() < 1e-12);
}

#[test]
fn neutral_pose_hangs_the_hand_down_in_front() {
    // Franka's "ready" pose: tool in front of the base, pointing down.
    let chain = robots::panda();
    let tool = chain
        .forward_kinematics(&robots::PANDA_NEUTRAL, &mut chain.new_data())
        .unwrap();
    let p = tool.translation.vector;
    assert!(
        p.x > 0.25 && p.x < 0.35 && p.y.abs() < 1e-3 && p.z > 0.4 && p.z < 0.5,
        "{p}"
    );
    let approach = tool.rotation * Vector3::z();
    assert!(approach.z < -0.999, "{approach}");
}
