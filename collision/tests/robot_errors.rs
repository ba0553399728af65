//! Every bad description file is a typed error naming what and where.

use reach_collision::{CollisionError, LoadOptions, PackageMap, RobotModel, Srdf};
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("reach_robot_errors_{}_{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A two-link robot whose arm link has `geometry`.
fn urdf(geometry: &str) -> String {
    format!(
        r#"<robot name="r">
  <link name="base"/>
  <link name="arm"><collision><geometry>{geometry}</geometry></collision></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#
    )
}

fn load(xml: &str, folder: &Path, packages: &PackageMap) -> Result<RobotModel, CollisionError> {
    RobotModel::from_urdf_str(
        xml,
        Some(folder),
        packages,
        "base",
        "arm",
        &LoadOptions::default(),
    )
}

#[test]
fn a_missing_mesh_names_the_link_the_uri_and_the_path() {
    let dir = temp_dir("missing");
    let err = load(
        &urdf(r#"<mesh filename="meshes/arm.stl"/>"#),
        &dir,
        &PackageMap::new(),
    )
    .unwrap_err();
    let CollisionError::MissingMesh { link, uri, path } = &err else {
        panic!("{err}")
    };
    assert_eq!((link.as_str(), uri.as_str()), ("arm", "meshes/arm.stl"));
    assert_eq!(path, &dir.join("meshes/arm.stl"));
    assert!(err.to_string().contains("arm.stl"));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn an_unreadable_mesh_is_an_error_not_a_skip() {
    let dir = temp_dir("unreadable");
    std::fs::write(
        dir.join("arm.stl"),
        b"solid nothing\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n",
    )
    .unwrap();
    std::fs::write(dir.join("arm.ply"), b"ply\n").unwrap();
    for file in ["arm.stl", "arm.ply"] {
        let xml = urdf(&format!(r#"<mesh filename="file://{file}"/>"#));
        let err = load(&xml, &dir, &PackageMap::new()).unwrap_err();
        assert!(
            matches!(&err, CollisionError::UnreadableMesh { link, path, .. } if link == "arm" && path == &dir.join(file)),
            "{file}: {err}"
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn an_unknown_package_is_named() {
    let xml = urdf(r#"<mesh filename="package://reach_no_such_pkg/meshes/arm.stl"/>"#);
    let err = load(&xml, Path::new("."), &PackageMap::new().without_env()).unwrap_err();
    assert!(
        matches!(&err, CollisionError::UnknownPackage { package, link, .. }
        if package == "reach_no_such_pkg" && link == "arm")
    );
}

#[test]
fn bad_primitive_sizes_are_errors() {
    for geometry in [
        r#"<sphere radius="0"/>"#,
        r#"<cylinder radius="0.1" length="-1"/>"#,
    ] {
        let err = load(&urdf(geometry), Path::new("."), &PackageMap::new()).unwrap_err();
        assert!(
            matches!(
                err,
                CollisionError::Urdf { .. } | CollisionError::InvalidSize { .. }
            ),
            "{geometry}: {err}"
        );
    }
}

#[test]
fn a_malformed_urdf_is_an_error() {
    let err = load(
        "<robot name=\"r\"><link name=",
        Path::new("."),
        &PackageMap::new(),
    )
    .unwrap_err();
    assert!(matches!(err, CollisionError::Urdf { .. }), "{err}");
}

#[test]
fn bad_srdfs_are_errors() {
    let xml = urdf(r#"<box size="0.1 0.1 0.1"/>"#);
    let model = load(&xml, Path::new("."), &PackageMap::new()).unwrap();
    for text in [
        "<robot name=\"r\"><disable_collisions link1=\"arm\"/></robot>",
        "<robot name=\"r\"><link_sphere_approximation link=\"arm\"><sphere center=\"0 0\" radius=\"1\"/></link_sphere_approximation></robot>",
        "<robot name=\"r\"><link_sphere_approximation link=\"arm\"><sphere center=\"0 0 x\" radius=\"1\"/></link_sphere_approximation></robot>",
        "<robot name=\"r\"><group_state name=\"s\" group=\"g\"><joint name=\"j\" value=\"nan\"/></group_state></robot>",
        "<robot name=\"r\"><group name=\"g\"><chain base_link=\"base\"/></group></robot>",
        "<robot name=\"r\"",
        "<scene name=\"r\"/>",
        "<robot/>",
    ] {
        let err = model.clone().with_srdf_str(text).unwrap_err();
        assert!(matches!(err, CollisionError::Srdf { .. }), "{text}: {err}");
    }
    let unknown = "<robot name=\"r\"><disable_collisions link1=\"arm\" link2=\"wrist\"/></robot>";
    let err = model.clone().with_srdf_str(unknown).unwrap_err();
    assert!(
        matches!(&err, CollisionError::SrdfUnknownLink { element, link }
        if element == "disable_collisions" && link == "wrist")
    );
    let chain = "<robot name=\"r\"><group name=\"g\"><chain base_link=\"base\" tip_link=\"tcp\"/></group></robot>";
    assert!(matches!(
        model.clone().with_srdf_str(chain),
        Err(CollisionError::SrdfUnknownLink { .. })
    ));
    assert!(matches!(
        Srdf::from_file("/no/such.srdf"),
        Err(CollisionError::Io { .. })
    ));
    assert!(matches!(
        model.with_srdf("/no/such.srdf"),
        Err(CollisionError::Io { .. })
    ));
}

#[test]
fn visual_geometry_is_used_only_when_asked() {
    let xml = r#"<robot name="r">
  <link name="base"/>
  <link name="arm"><visual><origin xyz="0 0 0.2"/><geometry><sphere radius="0.05"/></geometry></visual></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#;
    let plain = load(xml, Path::new("."), &PackageMap::new()).unwrap();
    assert!(plain.geometry().body("arm").is_none());
    let options = LoadOptions {
        visual_fallback: true,
    };
    let with =
        RobotModel::from_urdf_str(xml, None, &PackageMap::new(), "base", "arm", &options).unwrap();
    let p = &with.geometry().body("arm").unwrap().primitives[0];
    assert_eq!(p.pose.translation.vector.z, 0.2);
}
