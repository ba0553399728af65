//! Links off the base-to-tip path (issue 13): fixed ones ride on their parent's frame, ones
//! moved by mimic or extra joints get frames of their own after the chain frames. Poses are
//! checked against hand-computed values and against the same link loaded as a chain tip.

use approx::assert_relative_eq;
use reach_kinematics::nalgebra::{
    IsometryMatrix3, Matrix3, Matrix6xX, Point3, Rotation3, Translation3, Unit, Vector3,
};
use reach_kinematics::{Chain, ChainData, JointSource, KinematicsError, robots};
use std::path::PathBuf;

fn vamp_panda() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../collision/tests/fixtures/vamp_panda/panda.urdf")
}

fn pose(chain: &Chain, data: &ChainData, link: &str) -> IsometryMatrix3<f64> {
    let link = chain.link(link).unwrap_or_else(|| panic!("no link {link}"));
    let by_frames = data.frames()[link.frame()] * link.frame_from_link();
    assert_eq!(chain.link_pose(link, data).unwrap(), by_frames);
    by_frames
}

fn assert_pose(got: &IsometryMatrix3<f64>, expected: &IsometryMatrix3<f64>, tol: f64) {
    let err = (got.to_homogeneous() - expected.to_homogeneous())
        .abs()
        .max();
    assert!(
        err < tol,
        "pose off by {err:e}:\n{got}\nexpected\n{expected}"
    );
}

/// A two-joint arm with a camera mount on link 1 (two fixed joints away), `tool0` as the tip
/// with `ee_link` past it, a `world` link above the base, and a wrist-mimic joint that
/// follows joint 2 (multiplier -0.5, offset 0.25) carrying a cable guide.
const ARM: &str = r#"<robot name="arm">
  <link name="world"/><link name="base_link"/><link name="l1"/><link name="l2"/>
  <link name="flange"/><link name="tool0"/><link name="ee_link"/>
  <link name="mount"/><link name="camera"/><link name="guide"/><link name="guide_tip"/>
  <joint name="world_joint" type="fixed">
    <parent link="world"/><child link="base_link"/><origin xyz="0.5 -0.2 0.1" rpy="0 0 1.0"/>
  </joint>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="l1"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/><origin xyz="0 0 0.2" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="flange_joint" type="fixed">
    <parent link="l2"/><child link="flange"/><origin xyz="0.4 0 0"/>
  </joint>
  <joint name="tool0_joint" type="fixed">
    <parent link="flange"/><child link="tool0"/><origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <joint name="ee_joint" type="fixed">
    <parent link="tool0"/><child link="ee_link"/><origin xyz="0 0 0.02" rpy="0 -1.5707963267948966 0"/>
  </joint>
  <joint name="mount_joint" type="fixed">
    <parent link="l1"/><child link="mount"/><origin xyz="0.05 0 0.1" rpy="0 0 0.3"/>
  </joint>
  <joint name="camera_joint" type="fixed">
    <parent link="mount"/><child link="camera"/><origin xyz="0 0.03 0.02" rpy="0.2 -0.4 0"/>
  </joint>
  <joint name="guide_joint" type="revolute">
    <parent link="l2"/><child link="guide"/><origin xyz="0.2 0 0.05"/><axis xyz="0 0 2"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="j2" multiplier="-0.5" offset="0.25"/>
  </joint>
  <joint name="guide_tip_joint" type="fixed">
    <parent link="guide"/><child link="guide_tip"/><origin xyz="0.1 0 0"/>
  </joint>
</robot>"#;

fn origin(xyz: [f64; 3], rpy: [f64; 3]) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

fn rot_z(angle: f64) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::identity(),
        Rotation3::from_euler_angles(0.0, 0.0, angle),
    )
}

#[test]
fn fixed_links_off_the_path_ride_on_their_frames() {
    let chain = Chain::from_urdf_str(ARM, "base_link", "tool0").unwrap();
    assert_eq!(chain.dof(), 2);
    assert!(chain.extra_joints().is_empty());
    let names: Vec<_> = chain
        .links()
        .iter()
        .map(|l| (l.name(), l.frame()))
        .collect();
    // By frame; path links first within a frame; the guide on extra frame 3.
    assert_eq!(
        names,
        [
            ("base_link", 0),
            ("world", 0),
            ("l1", 1),
            ("mount", 1),
            ("camera", 1),
            ("l2", 2),
            ("flange", 2),
            ("tool0", 2),
            ("ee_link", 2),
            ("guide", 3),
            ("guide_tip", 3),
        ]
    );
    let mut data = chain.new_data();
    let q = [0.7, -1.1];
    chain.update_frames(&q, &mut data).unwrap();
    // Hand-computed from the joint origins.
    let l1 = origin([0.0, 0.0, 0.3], [0.0; 3]) * rot_z(q[0]);
    let l2 = l1 * origin([0.0, 0.0, 0.2], [std::f64::consts::FRAC_PI_2, 0.0, 0.0]) * rot_z(q[1]);
    let tool0 = l2 * origin([0.45, 0.0, 0.0], [0.0, std::f64::consts::FRAC_PI_2, 0.0]);
    let ee = tool0 * origin([0.0, 0.0, 0.02], [0.0, -std::f64::consts::FRAC_PI_2, 0.0]);
    let camera = l1
        * origin([0.05, 0.0, 0.1], [0.0, 0.0, 0.3])
        * origin([0.0, 0.03, 0.02], [0.2, -0.4, 0.0]);
    let world = origin([0.5, -0.2, 0.1], [0.0, 0.0, 1.0]).inverse();
    assert_pose(data.tool_pose(), &tool0, 1e-12);
    assert_pose(&pose(&chain, &data, "ee_link"), &ee, 1e-12);
    assert_pose(&pose(&chain, &data, "camera"), &camera, 1e-12);
    assert_pose(&pose(&chain, &data, "world"), &world, 1e-12);
    // The same links loaded as chain tips agree.
    let to_ee = Chain::from_urdf_str(ARM, "base_link", "ee_link").unwrap();
    assert_pose(
        &pose(&chain, &data, "ee_link"),
        &data_tool(&to_ee, &q),
        1e-12,
    );
    let to_camera = Chain::from_urdf_str(ARM, "base_link", "camera").unwrap();
    assert_pose(
        &pose(&chain, &data, "camera"),
        &data_tool(&to_camera, &q[..1]),
        1e-12,
    );
}

fn data_tool(chain: &Chain, q: &[f64]) -> IsometryMatrix3<f64> {
    let mut data = chain.new_data();
    chain.update_frames(q, &mut data).unwrap();
    *data.tool_pose()
}

#[test]
fn a_joint_mimicking_a_chain_joint_follows_q_with_multiplier_and_offset() {
    let chain = Chain::from_urdf_str(ARM, "base_link", "tool0").unwrap();
    let guide = &chain.extra_frames()[0];
    assert_eq!(guide.source(), JointSource::Chain(1));
    assert_eq!(
        (guide.multiplier(), guide.offset(), guide.parent_frame()),
        (-0.5, 0.25, 2)
    );
    // The axis `0 0 2` is normalised.
    assert_eq!(guide.axis().into_inner(), Vector3::z());
    let mut data = chain.new_data();
    for q in [[0.0, 0.0], [0.7, -1.1], [-2.0, 2.9]] {
        chain.update_frames(&q, &mut data).unwrap();
        let l2 = data.frames()[2];
        let expected = l2 * origin([0.2, 0.0, 0.05], [0.0; 3]) * rot_z(-0.5 * q[1] + 0.25);
        assert_pose(&data.frames()[3], &expected, 1e-12);
        let tip = expected * origin([0.1, 0.0, 0.0], [0.0; 3]);
        assert_pose(&pose(&chain, &data, "guide_tip"), &tip, 1e-12);
    }
    // Against the path machinery: the same file without the mimic, guide_tip as the tip, and
    // the guide joint given the mimic's value.
    let plain = ARM.replace(r#"<mimic joint="j2" multiplier="-0.5" offset="0.25"/>"#, "");
    let to_tip = Chain::from_urdf_str(&plain, "base_link", "guide_tip").unwrap();
    let q = [0.4, 0.9];
    chain.update_frames(&q, &mut data).unwrap();
    let reference = data_tool(&to_tip, &[q[0], q[1], -0.5 * q[1] + 0.25]);
    assert_pose(&pose(&chain, &data, "guide_tip"), &reference, 1e-12);
}

#[test]
fn point_jacobian_on_a_mimic_frame_matches_finite_differences() {
    let chain = Chain::from_urdf_str(ARM, "base_link", "tool0").unwrap();
    let mut data = chain.new_data();
    let point = Point3::new(0.1, 0.02, -0.03);
    let q = [0.3, -0.8];
    chain.update_frames(&q, &mut data).unwrap();
    let mut j = Matrix6xX::zeros(2);
    chain.point_jacobian_into(&data, 3, &point, &mut j).unwrap();
    let at = |q: &[f64], data: &mut ChainData| {
        chain.update_frames(q, data).unwrap();
        (data.frames()[3] * point, data.frames()[3].rotation)
    };
    let h = 1e-6;
    for i in 0..2 {
        let (mut plus, mut minus) = (q, q);
        plus[i] += h;
        minus[i] -= h;
        let ((p1, r1), (p0, r0)) = (at(&plus, &mut data), at(&minus, &mut data));
        let linear = (p1 - p0) / (2.0 * h);
        // Angular velocity from the rotation's derivative: skew(w) = dR R^T.
        let r = at(&q, &mut data).1;
        let w: Matrix3<f64> = (r1.matrix() - r0.matrix()) / (2.0 * h) * r.matrix().transpose();
        let angular = Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        assert_relative_eq!(
            j.fixed_view::<3, 1>(0, i).into_owned(),
            linear,
            epsilon = 1e-7
        );
        assert_relative_eq!(
            j.fixed_view::<3, 1>(3, i).into_owned(),
            angular,
            epsilon = 1e-7
        );
    }
}

#[test]
fn panda_fingers_at_6_5_cm_against_hand_computed_poses() {
    let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp").unwrap();
    assert_eq!(chain.extra_joints().len(), 1);
    let mut data = chain.new_data();
    chain
        .set_extra_position(&mut data, "panda_finger_joint1", 0.0325)
        .unwrap();
    chain
        .update_frames(&robots::PANDA_SEED_CONFIGURATION, &mut data)
        .unwrap();
    // At the seed configuration the hand is at (0.5545, 0, 0.6245) pointing down, rotation
    // diag(1, -1, -1) (DESIGN.md); the finger joints sit 0.0584 m along the hand's z.
    let down =
        Rotation3::from_matrix_unchecked(Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0)));
    let hand = IsometryMatrix3::from_parts(Translation3::new(0.5545, 0.0, 0.6245), down);
    assert_pose(&pose(&chain, &data, "panda_hand"), &hand, 1e-9);
    let left = IsometryMatrix3::from_parts(Translation3::new(0.5545, -0.0325, 0.5661), down);
    let right = IsometryMatrix3::from_parts(Translation3::new(0.5545, 0.0325, 0.5661), down);
    assert_pose(&pose(&chain, &data, "panda_leftfinger"), &left, 1e-9);
    assert_pose(&pose(&chain, &data, "panda_rightfinger"), &right, 1e-9);
    // The left finger as a chain tip, its joint then the eighth coordinate.
    let to_finger =
        Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_leftfinger").unwrap();
    let mut q = robots::PANDA_SEED_CONFIGURATION.to_vec();
    q.push(0.0325);
    assert_pose(
        &pose(&chain, &data, "panda_leftfinger"),
        &data_tool(&to_finger, &q),
        1e-12,
    );
    // Closing moves both fingers; the arm's frames stay where they were.
    let arm = data.frames()[..8].to_vec();
    chain.set_extra_positions(&mut data, &[0.0]).unwrap();
    chain
        .update_frames(&robots::PANDA_SEED_CONFIGURATION, &mut data)
        .unwrap();
    assert_eq!(&data.frames()[..8], arm.as_slice());
    let gap = pose(&chain, &data, "panda_leftfinger").translation.vector
        - pose(&chain, &data, "panda_rightfinger").translation.vector;
    assert!(gap.norm() < 1e-15);
}

#[test]
fn the_right_finger_mimics_a_chain_joint_when_the_left_finger_is_the_tip() {
    let chain =
        Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_leftfinger").unwrap();
    assert_eq!(chain.dof(), 8);
    assert!(chain.extra_joints().is_empty());
    assert_eq!(chain.extra_frames()[0].source(), JointSource::Chain(7));
    let mut data = chain.new_data();
    let mut q = robots::PANDA_NEUTRAL.to_vec();
    q.push(0.02);
    chain.update_frames(&q, &mut data).unwrap();
    let left = pose(&chain, &data, "panda_leftfinger");
    let right = pose(&chain, &data, "panda_rightfinger");
    let hand = pose(&chain, &data, "panda_hand");
    assert_relative_eq!(
        hand.inverse() * left * Point3::origin(),
        Point3::new(0.0, 0.02, 0.0584),
        epsilon = 1e-12
    );
    assert_relative_eq!(
        hand.inverse() * right * Point3::origin(),
        Point3::new(0.0, -0.02, 0.0584),
        epsilon = 1e-12
    );
    // A point on the right finger moves with q[7] along the hand's -y.
    let mut j = Matrix6xX::zeros(8);
    let frame = chain.link("panda_rightfinger").unwrap().frame();
    chain
        .point_jacobian_into(&data, frame, &Point3::origin(), &mut j)
        .unwrap();
    let minus_y = hand.rotation * -Vector3::y();
    assert_relative_eq!(
        j.fixed_view::<3, 1>(0, 7).into_owned(),
        minus_y,
        epsilon = 1e-12
    );
}

#[test]
fn mimic_of_an_extra_joint_with_multiplier_and_offset() {
    // A gripper whose second jaw turns at -2x the first plus 0.1 rad.
    let xml = r#"<robot name="g">
      <link name="base"/><link name="palm"/><link name="jaw1"/><link name="jaw2"/>
      <joint name="j" type="continuous"><parent link="base"/><child link="palm"/><axis xyz="0 0 1"/></joint>
      <joint name="jaw1_joint" type="revolute">
        <parent link="palm"/><child link="jaw1"/><origin xyz="0 0.02 0.1"/><axis xyz="1 0 0"/>
        <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/>
      </joint>
      <joint name="jaw2_joint" type="revolute">
        <parent link="palm"/><child link="jaw2"/><origin xyz="0 -0.02 0.1" rpy="0 0 3.141592653589793"/>
        <axis xyz="1 0 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/>
        <mimic joint="jaw1_joint" multiplier="-2" offset="0.1"/>
      </joint>
    </robot>"#;
    let chain = Chain::from_urdf_str(xml, "base", "palm").unwrap();
    assert_eq!(chain.extra_joints()[0].name(), "jaw1_joint");
    let mut data = chain.new_data();
    chain
        .set_extra_position(&mut data, "jaw1_joint", 0.3)
        .unwrap();
    chain.update_frames(&[0.4], &mut data).unwrap();
    let palm = rot_z(0.4);
    let rot_x = |a: f64| Rotation3::from_axis_angle(&Unit::new_unchecked(Vector3::x()), a);
    let jaw2 = palm
        * origin([0.0, -0.02, 0.1], [0.0, 0.0, std::f64::consts::PI])
        * IsometryMatrix3::from_parts(Translation3::identity(), rot_x(-2.0 * 0.3 + 0.1));
    assert_pose(&pose(&chain, &data, "jaw2"), &jaw2, 1e-12);
    let jaw1 = palm
        * origin([0.0, 0.02, 0.1], [0.0; 3])
        * IsometryMatrix3::from_parts(Translation3::identity(), rot_x(0.3));
    assert_pose(&pose(&chain, &data, "jaw1"), &jaw1, 1e-12);
}

#[test]
fn extra_joint_errors() {
    let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp").unwrap();
    let mut data = chain.new_data();
    let e = chain
        .set_extra_position(&mut data, "panda_finger_joint2", 0.01)
        .unwrap_err();
    assert!(
        matches!(e, KinematicsError::UnknownExtraJoint { ref name } if name == "panda_finger_joint2")
    );
    let e = chain
        .set_extra_position(&mut data, "panda_finger_joint1", f64::INFINITY)
        .unwrap_err();
    assert!(
        matches!(e, KinematicsError::NonFiniteExtraPosition { value, .. } if value.is_infinite())
    );
    let e = chain
        .set_extra_position(&mut data, "panda_finger_joint1", -0.001)
        .unwrap_err();
    assert!(matches!(
        e,
        KinematicsError::ExtraOutOfLimits {
            lower: 0.0,
            upper: 0.04,
            ..
        }
    ));
    let e = chain
        .set_extra_positions(&mut data, &[0.01, 0.01])
        .unwrap_err();
    assert!(matches!(
        e,
        KinematicsError::WrongLength {
            expected: 1,
            got: 2
        }
    ));
    assert_eq!(
        data.extra_positions(),
        &[0.0],
        "failed calls change nothing"
    );
    // Data of the finger-less Panda does not fit.
    let mut arm_data = robots::panda().new_data();
    let e = chain
        .update_frames(&robots::PANDA_NEUTRAL, &mut arm_data)
        .unwrap_err();
    assert!(matches!(
        e,
        KinematicsError::MismatchedData {
            expected: 10,
            got: 8
        }
    ));
    let e = chain
        .set_extra_position(&mut arm_data, "panda_finger_joint1", 0.01)
        .unwrap_err();
    assert!(matches!(e, KinematicsError::MismatchedData { .. }));
}

#[test]
fn vamp_panda_loads_with_its_fixed_fingers() {
    for tip in ["panda_hand", "panda_link8"] {
        let chain = Chain::from_urdf_file(vamp_panda(), "panda_link0", tip).unwrap();
        assert_eq!(chain.dof(), 7);
        assert!(
            chain.extra_frames().is_empty(),
            "VAMP's finger joints are fixed"
        );
        let mut data = chain.new_data();
        chain
            .update_frames(&robots::PANDA_SEED_CONFIGURATION, &mut data)
            .unwrap();
        let down = Rotation3::from_matrix_unchecked(Matrix3::from_diagonal(&Vector3::new(
            1.0, -1.0, -1.0,
        )));
        let at = |x, y, z| IsometryMatrix3::from_parts(Translation3::new(x, y, z), down);
        assert_pose(
            &pose(&chain, &data, "panda_hand"),
            &at(0.5545, 0.0, 0.6245),
            1e-9,
        );
        // The file fixes each finger 0.065 m from the hand's axis, 0.0584 m along it.
        assert_pose(
            &pose(&chain, &data, "panda_leftfinger"),
            &at(0.5545, -0.065, 0.5661),
            1e-9,
        );
        assert_pose(
            &pose(&chain, &data, "panda_rightfinger"),
            &at(0.5545, 0.065, 0.5661),
            1e-9,
        );
        assert_pose(
            &pose(&chain, &data, "panda_grasptarget"),
            &at(0.5545, 0.0, 0.5195),
            1e-9,
        );
        for link in ["panda_leftfinger", "panda_rightfinger", "panda_grasptarget"] {
            assert_eq!(chain.link(link).unwrap().frame(), 7);
        }
    }
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Every link, on the path or off it, is its frame times its fixed transform; fixed
        /// links off the path equal their parent link times the joint origin; the fingers
        /// equal the hand times the finger joint's origin and slide.
        #[test]
        fn off_path_links_follow_their_parents(
            q in proptest::collection::vec(-2.8f64..2.8, 7),
            opening in 0.0f64..=0.04,
        ) {
            let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp").unwrap();
            let mut data = chain.new_data();
            chain.set_extra_position(&mut data, "panda_finger_joint1", opening).unwrap();
            chain.update_frames(&q, &mut data).unwrap();
            let hand = pose(&chain, &data, "panda_hand");
            let slide = |y: f64| IsometryMatrix3::from_parts(Translation3::new(0.0, y, 0.0584), Rotation3::identity());
            assert_pose(&pose(&chain, &data, "panda_leftfinger"), &(hand * slide(opening)), 1e-12);
            assert_pose(&pose(&chain, &data, "panda_rightfinger"), &(hand * slide(-opening)), 1e-12);
            // `world` sits at the inverse of the identity virtual joint: on the base.
            assert_pose(&pose(&chain, &data, "world"), &IsometryMatrix3::identity(), 1e-15);
            // The arm's frames equal the finger-less Panda's.
            let arm = robots::panda();
            let mut arm_data = arm.new_data();
            arm.update_frames(&q, &mut arm_data).unwrap();
            prop_assert_eq!(&data.frames()[..8], arm_data.frames());
        }

        #[test]
        fn fixed_links_off_the_arm_path_equal_their_parent_times_the_origin(
            q in proptest::collection::vec(-3.0f64..3.0, 2),
        ) {
            let chain = Chain::from_urdf_str(ARM, "base_link", "tool0").unwrap();
            let mut data = chain.new_data();
            chain.update_frames(&q, &mut data).unwrap();
            let mount = pose(&chain, &data, "l1") * origin([0.05, 0.0, 0.1], [0.0, 0.0, 0.3]);
            assert_pose(&pose(&chain, &data, "mount"), &mount, 1e-12);
            let camera = mount * origin([0.0, 0.03, 0.02], [0.2, -0.4, 0.0]);
            assert_pose(&pose(&chain, &data, "camera"), &camera, 1e-12);
            let ee = pose(&chain, &data, "tool0") * origin([0.0, 0.0, 0.02], [0.0, -std::f64::consts::FRAC_PI_2, 0.0]);
            assert_pose(&pose(&chain, &data, "ee_link"), &ee, 1e-12);
            let guide = pose(&chain, &data, "l2") * origin([0.2, 0.0, 0.05], [0.0; 3]) * rot_z(0.25 - 0.5 * q[1]);
            assert_pose(&pose(&chain, &data, "guide"), &guide, 1e-12);
        }
    }
}
