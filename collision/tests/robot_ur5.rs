//! The UR5 of example-robot-data (binary STL collision meshes, an SRDF) from its files.

use reach_collision::{
    MeshMode, PackageMap, ParryChecker, ParryOptions, Primitive, RobotModel, Scene, Shape,
};
use std::path::PathBuf;

fn package() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/example-robot-data")
}

fn ur() -> PathBuf {
    package().join("robots/ur_description")
}

fn model() -> RobotModel {
    let packages = PackageMap::new()
        .with("example-robot-data", package())
        .without_env();
    RobotModel::from_urdf_file(
        ur().join("urdf/ur5_robot.urdf"),
        &packages,
        "base_link",
        "tool0",
    )
    .unwrap()
    .with_srdf(ur().join("srdf/ur5.srdf"))
    .unwrap()
}

/// The corners of a binary STL's bounding box, read from its bytes by hand.
fn stl_box(name: &str) -> ([f64; 3], [f64; 3], usize) {
    let bytes = std::fs::read(ur().join("meshes/ur5/collision").join(name)).unwrap();
    let count = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
    assert_eq!(bytes.len(), 84 + 50 * count, "{name} is a binary STL");
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for t in 0..count {
        for v in 0..3 {
            for k in 0..3 {
                let at = 84 + 50 * t + 12 + 12 * v + 4 * k;
                let c = f64::from(f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()));
                lo[k] = lo[k].min(c);
                hi[k] = hi[k].max(c);
            }
        }
    }
    (lo, hi, count)
}

#[test]
fn every_arm_link_has_its_mesh_with_the_files_bounds() {
    let model = model();
    for (link, file) in [
        ("base_link", "base.stl"),
        ("shoulder_link", "shoulder.stl"),
        ("upper_arm_link", "upperarm.stl"),
        ("forearm_link", "forearm.stl"),
        ("wrist_1_link", "wrist1.stl"),
        ("wrist_2_link", "wrist2.stl"),
        ("wrist_3_link", "wrist3.stl"),
    ] {
        let body = model.geometry().body(link).unwrap();
        let Shape::TriMesh { triangles, .. } = &body.primitives[0].shape else {
            panic!("{link} is not a mesh");
        };
        let (lo, hi, count) = stl_box(file);
        assert_eq!(triangles.len(), count, "{link}");
        let (our_lo, our_hi) = body.primitives[0].shape.local_aabb();
        for k in 0..3 {
            assert!((our_lo[k] - lo[k]).abs() < 1e-9 && (our_hi[k] - hi[k]).abs() < 1e-9);
        }
    }
    assert_eq!(model.chain().dof(), 6);
}

#[test]
fn the_ur5_checks_against_itself_and_a_wall() {
    let model = model();
    let home = [0.0, -1.57, 1.57, -1.57, -1.57, 0.0];
    // Elbow folded back onto the upper arm: the forearm passes through the shoulder.
    let folded = [0.0, -1.57, 3.1, 0.0, 0.0, 0.0];
    for mesh in [MeshMode::ConvexHull, MeshMode::TriMesh] {
        let options = ParryOptions {
            mesh,
            ..Default::default()
        };
        let mut checker = model
            .checker::<ParryChecker>(Scene::new(), options.clone())
            .unwrap();
        assert!(checker.is_free(&home), "{mesh:?}");
        assert!(!checker.is_free(&folded), "{mesh:?}");
        // A box in front of the tool at home.
        let mut data = model.chain().new_data();
        let tool = model.chain().forward_kinematics(&home, &mut data).unwrap();
        let at = tool.translation.vector;
        let mut scene = Scene::new();
        scene
            .add(
                "box",
                Primitive::at(Shape::cuboid([0.03; 3]).unwrap(), at.into()),
            )
            .unwrap();
        let mut checker = model.checker::<ParryChecker>(scene, options).unwrap();
        assert!(
            !checker.is_free(&home),
            "{mesh:?}: the wrist mesh reaches the tool point"
        );
    }
}
