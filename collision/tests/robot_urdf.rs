//! URDF collision elements read back: every primitive's size and origin, several elements
//! per link, mesh scale.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use reach_collision::{LoadOptions, PackageMap, RobotModel, Shape};

const XML: &str = r#"<robot name="prims">
  <link name="base">
    <collision><origin xyz="0.1 -0.2 0.3" rpy="0.5 -0.25 1.0"/><geometry><box size="0.2 0.4 0.6"/></geometry></collision>
    <collision><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <link name="arm">
    <collision><origin xyz="0 0 0.25"/><geometry><cylinder radius="0.05" length="0.5"/></geometry></collision>
    <collision><origin xyz="0 0 0.6" rpy="1.5707963267948966 0 0"/><geometry><capsule radius="0.04" length="0.2"/></geometry></collision>
    <collision><geometry><mesh filename="tetra.stl" scale="2 3 -1"/></geometry></collision>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.4"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#;

const TETRA: &str = "solid t
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 0.1 0 0
vertex 0 0.1 0
endloop
endfacet
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 0 0.1 0
vertex 0 0 0.1
endloop
endfacet
endsolid t
";

#[test]
fn primitives_and_origins_read_back() {
    let dir = std::env::temp_dir().join(format!("reach_robot_urdf_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("tetra.stl"), TETRA).unwrap();
    let model = RobotModel::from_urdf_str(
        XML,
        Some(&dir),
        &PackageMap::new(),
        "base",
        "arm",
        &LoadOptions::default(),
    )
    .unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let base = &model.geometry().body("base").unwrap().primitives;
    assert_eq!(base.len(), 2);
    assert_eq!(base[0].shape, Shape::cuboid([0.1, 0.2, 0.3]).unwrap());
    let expected = Isometry3::from_parts(
        Translation3::new(0.1, -0.2, 0.3),
        UnitQuaternion::from_euler_angles(0.5, -0.25, 1.0),
    );
    // URDF's rpy is fixed-axis roll, then pitch, then yaw: R = Rz(yaw) Ry(pitch) Rx(roll).
    let by_hand = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.0)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -0.25)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.5);
    assert!(base[0].pose.rotation.angle_to(&by_hand) < 1e-12);
    assert!((base[0].pose.translation.vector - expected.translation.vector).norm() < 1e-15);
    assert_eq!(base[1].shape, Shape::sphere(0.07).unwrap());
    assert_eq!(base[1].pose, Isometry3::identity());

    let arm = &model.geometry().body("arm").unwrap().primitives;
    assert_eq!(arm.len(), 3);
    assert_eq!(arm[0].shape, Shape::cylinder(0.05, 0.25).unwrap());
    assert_eq!(arm[0].pose.translation.vector, Vector3::new(0.0, 0.0, 0.25));
    // A URDF capsule's length is its cylinder part.
    assert_eq!(arm[1].shape, Shape::capsule(0.04, 0.1).unwrap());
    let axis = arm[1].pose.rotation * Vector3::z();
    assert!((axis - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
    let Shape::TriMesh {
        vertices,
        triangles,
    } = &arm[2].shape
    else {
        panic!("mesh")
    };
    assert_eq!(triangles.len(), 2);
    let mut found: Vec<Point3<f64>> = vertices.clone();
    found.sort_by(|a, b| {
        a.coords
            .as_slice()
            .partial_cmp(b.coords.as_slice())
            .unwrap()
    });
    let scaled = [
        [0.0, 0.0, -0.1],
        [0.0, 0.0, 0.0],
        [0.0, 0.3, 0.0],
        [0.2, 0.0, 0.0],
    ];
    for (v, e) in found.iter().zip(scaled) {
        assert!((v.coords - Vector3::from(e)).norm() < 1e-7, "{v} vs {e:?}");
    }
}
