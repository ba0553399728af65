//! The URDF loader on files as users bring them (issue 13): non-unit axes, missing limits,
//! xacro files, documents that are not robots, missing files, broken mimic tags.

use reach_kinematics::{Chain, KinematicsError};
use std::path::PathBuf;

/// base -> a (revolute j1) -> b (`joint` of the given type and body) -> tip (fixed).
fn urdf(joint: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<!-- a comment that mentions <xacro:macro> and ${{x}} is no xacro -->
<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <link name="base"/><link name="a"/><link name="b"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  {joint}
  <joint name="t" type="fixed"><parent link="b"/><child link="tip"/><origin xyz="0.1 0 0"/></joint>
</robot>"#
    )
}

fn j2(kind: &str, body: &str) -> String {
    format!(
        r#"<joint name="j2" type="{kind}"><parent link="a"/><child link="b"/><origin xyz="0 0 0.2"/>{body}</joint>"#
    )
}

const LIMIT: &str = r#"<limit lower="-2" upper="2" effort="1" velocity="1"/>"#;

#[test]
fn non_unit_axes_are_normalised() {
    for (axis, unit) in [
        ("0 0 2", [0.0, 0.0, 1.0]),
        ("0 0.7071 0.7071", [0.0, 0.5f64.sqrt(), 0.5f64.sqrt()]),
        ("0 -1.0000001 0", [0.0, -1.0, 0.0]),
        ("3 4 0", [0.6, 0.8, 0.0]),
    ] {
        let xml = urdf(&j2("revolute", &format!(r#"<axis xyz="{axis}"/>{LIMIT}"#)));
        let chain = Chain::from_urdf_str(&xml, "base", "tip").unwrap();
        let got = chain.joints()[1].axis().into_inner();
        let err = (got - nalgebra::Vector3::from(unit)).norm();
        assert!(err < 1e-15, "{axis}: {got:?}");
        // A turn about the normalised axis leaves the axis alone and moves the tip a circle.
        let mut data = chain.new_data();
        let tool = chain.forward_kinematics(&[0.0, 1.0], &mut data).unwrap();
        let lever = tool.translation.vector - data.frames()[2].translation.vector;
        assert!((lever.norm() - 0.1).abs() < 1e-12);
    }
    // A prismatic joint along `0 0 5` moves 1 m per metre of q.
    let xml = urdf(&j2("prismatic", &format!(r#"<axis xyz="0 0 5"/>{LIMIT}"#)));
    let chain = Chain::from_urdf_str(&xml, "base", "tip").unwrap();
    let tool = chain
        .forward_kinematics(&[0.0, 0.5], &mut chain.new_data())
        .unwrap();
    assert!((tool.translation.z - 0.7).abs() < 1e-12);
}

#[test]
fn revolute_and_prismatic_joints_without_limit_are_errors() {
    for kind in ["revolute", "prismatic"] {
        let xml = urdf(&j2(kind, r#"<axis xyz="0 1 0"/>"#));
        let e = Chain::from_urdf_str(&xml, "base", "tip").unwrap_err();
        assert!(
            matches!(e, KinematicsError::MissingLimits { ref joint, kind: ref k } if joint == "j2" && k == kind),
            "{e}"
        );
        assert!(e.to_string().contains("continuous"), "{e}");
    }
    // Continuous joints need none, and an off-path extra joint without one is refused too.
    let xml = urdf(&j2("continuous", r#"<axis xyz="0 1 0"/>"#));
    assert!(Chain::from_urdf_str(&xml, "base", "tip").is_ok());
    let e = Chain::from_urdf_str(&urdf(&j2("revolute", "")), "base", "a").unwrap_err();
    assert!(
        matches!(e, KinematicsError::MissingLimits { ref joint, .. } if joint == "j2"),
        "{e}"
    );
}

#[test]
fn xacro_files_are_refused_with_a_hint() {
    let macro_use = urdf(&j2("continuous", "")).replace(
        "<link name=\"tip\"/>",
        "<link name=\"tip\"/><xacro:include filename=\"arm.xacro\"/>",
    );
    let substitution = urdf(&j2("continuous", r#"<origin xyz="0 0 ${length}"/>"#));
    for xml in [macro_use, substitution] {
        let e = Chain::from_urdf_str(&xml, "base", "tip").unwrap_err();
        assert!(matches!(e, KinematicsError::Xacro { .. }), "{e}");
        assert!(
            e.to_string().contains("xacro file.urdf.xacro > file.urdf"),
            "{e}"
        );
    }
    // By extension, before reading: the path need not exist.
    let e = Chain::from_urdf_file("/nowhere/ur5.urdf.xacro", "base", "tip").unwrap_err();
    assert!(
        matches!(e, KinematicsError::Xacro { ref what } if what.contains("ur5.urdf.xacro")),
        "{e}"
    );
    // A file with xacro text and a .urdf name.
    let dir = std::env::temp_dir().join(format!("reach-kin-xacro-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("arm.urdf");
    std::fs::write(
        &path,
        urdf(&j2("continuous", r#"<origin xyz="0 0 ${l}"/>"#)),
    )
    .unwrap();
    let e = Chain::from_urdf_file(&path, "base", "tip").unwrap_err();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(
        matches!(e, KinematicsError::Xacro { ref what } if what.contains("arm.urdf")),
        "{e}"
    );
}

#[test]
fn a_document_that_is_not_a_robot_is_refused() {
    let xml = urdf(&j2("continuous", ""))
        .replace("<robot name=\"r\"", "<sdf name=\"r\"")
        .replace("</robot>", "</sdf>");
    let e = Chain::from_urdf_str(&xml, "base", "tip").unwrap_err();
    assert!(
        matches!(e, KinematicsError::NotARobot { ref root } if root == "sdf"),
        "{e}"
    );
}

#[test]
fn a_missing_file_is_an_io_error_naming_the_path() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots/no_such_robot.urdf");
    let e = Chain::from_urdf_file(&path, "base", "tip").unwrap_err();
    assert!(
        matches!(e, KinematicsError::Io { path: ref p, .. } if *p == path),
        "{e}"
    );
    assert!(e.to_string().contains("no_such_robot.urdf"), "{e}");
}

#[test]
fn broken_mimic_tags_off_the_path_are_errors() {
    let gripper = |mimic: &str, extra: &str| {
        format!(
            r#"<robot name="g"><link name="base"/><link name="palm"/><link name="f1"/><link name="f2"/>
            <joint name="j" type="continuous"><parent link="base"/><child link="palm"/></joint>
            <joint name="f1_joint" type="prismatic"><parent link="palm"/><child link="f1"/>
              <limit lower="0" upper="0.04" effort="1" velocity="1"/>{extra}</joint>
            <joint name="f2_joint" type="prismatic"><parent link="palm"/><child link="f2"/>
              <limit lower="0" upper="0.04" effort="1" velocity="1"/>{mimic}</joint>
            <link name="world"/><joint name="w" type="fixed"><parent link="world"/><child link="base"/></joint>
            </robot>"#
        )
    };
    let cases = [
        (r#"<mimic joint="nope"/>"#, "", "no joint of that name"),
        (r#"<mimic joint="w"/>"#, "", "not revolute"),
        (
            r#"<mimic joint="f1_joint"/>"#,
            r#"<mimic joint="f2_joint"/>"#,
            "cycle",
        ),
        (
            r#"<mimic joint="f1_joint" multiplier="inf"/>"#,
            "",
            "not finite",
        ),
    ];
    for (mimic, extra, reason) in cases {
        let e = Chain::from_urdf_str(&gripper(mimic, extra), "base", "palm").unwrap_err();
        assert!(
            matches!(e, KinematicsError::InvalidMimic { reason: ref r, .. } if r.contains(reason)),
            "{mimic}: {e}"
        );
    }
    let ok = Chain::from_urdf_str(
        &gripper(r#"<mimic joint="f1_joint" multiplier="-1"/>"#, ""),
        "base",
        "palm",
    )
    .unwrap();
    assert_eq!(ok.extra_joints().len(), 1);
}
