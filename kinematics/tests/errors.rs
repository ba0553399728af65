//! Every bad input returns its typed error, never a panic.

use reach_kinematics::nalgebra::{Isometry3, Matrix6xX, SMatrix, Vector3};
use reach_kinematics::{
    Chain, ChainBuilder, DhConvention, DhRow, JointLimits, JointSpec, KinematicsError, robots,
};

fn urdf(joint_type: &str, extra: &str) -> String {
    format!(
        r#"<robot name="r">
  <link name="a"/><link name="b"/><link name="c"/><link name="side"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="{joint_type}"><parent link="b"/><child link="c"/>{extra}
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j3" type="fixed"><parent link="a"/><child link="side"/></joint>
</robot>"#
    )
}

#[test]
fn malformed_xml() {
    let e = Chain::from_urdf_str("<robot name='x'><link name='a'>", "a", "a").unwrap_err();
    assert!(matches!(e, KinematicsError::Urdf { .. }), "{e}");
}

#[test]
fn unknown_base_or_tip() {
    let xml = urdf("revolute", r#"<axis xyz="0 1 0"/>"#);
    let e = Chain::from_urdf_str(&xml, "nope", "c").unwrap_err();
    assert!(
        matches!(e, KinematicsError::UnknownLink { ref name } if name == "nope"),
        "{e}"
    );
    let e = Chain::from_urdf_str(&xml, "a", "missing").unwrap_err();
    assert!(matches!(e, KinematicsError::UnknownLink { ref name } if name == "missing"));
}

#[test]
fn joints_to_undeclared_links() {
    let xml = urdf("revolute", r#"<axis xyz="0 1 0"/>"#).replace(r#"<link name="b"/>"#, "");
    assert!(!xml.contains(r#"name="b""#), "{xml}");
    let e = Chain::from_urdf_str(&xml, "a", "c").unwrap_err();
    assert!(
        matches!(e, KinematicsError::UndeclaredLink { ref joint, ref link } if joint == "j1" && link == "b"),
        "{e}"
    );
}

#[test]
fn tip_not_below_base() {
    let xml = urdf("revolute", r#"<axis xyz="0 1 0"/>"#);
    // Reversed, and on a sibling branch.
    for (base, tip) in [("c", "a"), ("side", "c")] {
        let e = Chain::from_urdf_str(&xml, base, tip).unwrap_err();
        assert!(matches!(e, KinematicsError::TipNotBelowBase { .. }), "{e}");
    }
}

#[test]
fn floating_and_planar_joints_are_rejected_by_name() {
    for kind in ["floating", "planar"] {
        let e = Chain::from_urdf_str(&urdf(kind, ""), "a", "c").unwrap_err();
        assert!(
            matches!(e, KinematicsError::UnsupportedJoint { ref joint, kind: ref k } if joint == "j2" && k == kind),
            "{e}"
        );
    }
}

#[test]
fn mimic_joints_inside_the_chain_are_rejected_by_name() {
    let xml = urdf(
        "revolute",
        r#"<axis xyz="0 1 0"/><mimic joint="j1" multiplier="2"/>"#,
    );
    let e = Chain::from_urdf_str(&xml, "a", "c").unwrap_err();
    assert!(
        matches!(e, KinematicsError::MimicJoint { ref joint, .. } if joint == "j2"),
        "{e}"
    );
}

#[test]
fn zero_and_non_finite_axes() {
    // Other lengths are normalised (tests/urdf_robustness.rs); these stay errors.
    for axis in ["0 0 0", "0 0 1e-12", "nan 0 1", "inf 0 0"] {
        let xml = urdf("revolute", &format!(r#"<axis xyz="{axis}"/>"#));
        let e = Chain::from_urdf_str(&xml, "a", "c").unwrap_err();
        assert!(
            matches!(e, KinematicsError::InvalidAxis { ref joint, .. } if joint == "j2"),
            "{axis}: {e}"
        );
    }
    let e = ChainBuilder::new()
        .joint(JointSpec::prismatic(
            "p",
            Isometry3::identity(),
            Vector3::zeros(),
        ))
        .build()
        .unwrap_err();
    assert!(matches!(e, KinematicsError::InvalidAxis { .. }));
}

#[test]
fn inverted_and_nan_limits() {
    let bad = [
        JointLimits::new(1.0, -1.0),
        JointLimits::new(f64::NAN, 1.0),
        JointLimits::new(-1.0, 1.0).with_velocity(-2.0),
        JointLimits::new(-1.0, 1.0).with_acceleration(f64::NAN),
    ];
    for limits in bad {
        let e = ChainBuilder::new()
            .joint(
                JointSpec::revolute("j", Isometry3::identity(), Vector3::z()).with_limits(limits),
            )
            .build()
            .unwrap_err();
        assert!(
            matches!(e, KinematicsError::InvalidLimits { ref joint, .. } if joint == "j"),
            "{e}"
        );
    }
    let e = Chain::from_urdf_str(
        &urdf("revolute", r#"<axis xyz="0 1 0"/>"#).replace(
            r#"lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j3""#,
            r#"lower="2" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j3""#,
        ),
        "a",
        "c",
    )
    .unwrap_err();
    assert!(
        matches!(e, KinematicsError::InvalidLimits { ref joint, .. } if joint == "j2"),
        "{e}"
    );
}

#[test]
fn empty_chains() {
    let e = Chain::from_dh(&[], DhConvention::Standard).unwrap_err();
    assert!(matches!(e, KinematicsError::EmptyChain));
    let e = ChainBuilder::new()
        .joint(JointSpec::fixed("f", Isometry3::translation(0.0, 0.0, 1.0)))
        .build()
        .unwrap_err();
    assert!(matches!(e, KinematicsError::EmptyChain));
}

#[test]
fn non_finite_parameters() {
    let e = Chain::from_dh(
        &[DhRow::revolute(f64::NAN, 0.0, 0.0, 0.0)],
        DhConvention::Modified,
    )
    .unwrap_err();
    assert!(matches!(e, KinematicsError::NonFiniteTransform { .. }));
    let e = robots::panda()
        .with_tool(Isometry3::translation(f64::INFINITY, 0.0, 0.0))
        .unwrap_err();
    assert!(matches!(e, KinematicsError::NonFiniteTransform { .. }));
}

#[test]
fn wrong_length_and_non_finite_joint_values() {
    let chain = robots::panda();
    let mut data = chain.new_data();
    let e = chain.forward_kinematics(&[0.0; 6], &mut data).unwrap_err();
    assert!(matches!(
        e,
        KinematicsError::WrongLength {
            expected: 7,
            got: 6
        }
    ));
    let e = chain.jacobian(&[0.0; 8], &mut data).unwrap_err();
    assert!(matches!(
        e,
        KinematicsError::WrongLength {
            expected: 7,
            got: 8
        }
    ));
    let mut q = robots::PANDA_NEUTRAL;
    q[3] = f64::NAN;
    let e = chain.forward_kinematics(&q, &mut data).unwrap_err();
    assert!(matches!(
        e,
        KinematicsError::NonFiniteJoint { index: 3, .. }
    ));
    q[3] = f64::NEG_INFINITY;
    let e = chain.joint_centres(&q, &mut data).unwrap_err();
    assert!(matches!(
        e,
        KinematicsError::NonFiniteJoint { index: 3, .. }
    ));
}

#[test]
fn out_of_limit_values_are_reported_by_the_limit_check_only() {
    let chain = robots::panda();
    let mut q = robots::PANDA_NEUTRAL;
    q[5] = 4.0;
    // FK is defined outside the limits; the limit check says what is wrong.
    assert!(chain.forward_kinematics(&q, &mut chain.new_data()).is_ok());
    let e = chain.check_limits(&q).unwrap_err();
    assert!(
        matches!(
            e,
            KinematicsError::OutOfLimits {
                index: 5,
                value: 4.0,
                ..
            }
        ),
        "{e}"
    );
    assert!(!chain.within_limits(&q));
    chain.clamp_to_limits(&mut q);
    assert!(chain.within_limits(&q));
}

#[test]
fn wrong_buffers_and_foreign_data() {
    let chain = robots::panda();
    let mut data = chain.new_data();
    let mut narrow = Matrix6xX::zeros(6);
    let e = chain
        .jacobian_into(&robots::PANDA_NEUTRAL, &mut data, &mut narrow)
        .unwrap_err();
    assert!(matches!(
        e,
        KinematicsError::WrongBufferShape {
            expected: 7,
            got: 6
        }
    ));
    let mut j = SMatrix::<f64, 6, 7>::zeros();
    let e = chain
        .point_jacobian_into(&data, 9, &Default::default(), &mut j)
        .unwrap_err();
    assert!(matches!(
        e,
        KinematicsError::UnknownFrame { index: 9, last: 7 }
    ));
    let planar = Chain::from_dh(
        &[DhRow::revolute(1.0, 0.0, 0.0, 0.0)],
        DhConvention::Standard,
    )
    .unwrap();
    let mut foreign = planar.new_data();
    let e = chain
        .update_frames(&robots::PANDA_NEUTRAL, &mut foreign)
        .unwrap_err();
    assert!(matches!(
        e,
        KinematicsError::MismatchedData {
            expected: 8,
            got: 2
        }
    ));
}

#[test]
fn missing_file() {
    let e = Chain::from_urdf_file("/definitely/not/here.urdf", "a", "b").unwrap_err();
    assert!(matches!(e, KinematicsError::Io { .. }));
}
