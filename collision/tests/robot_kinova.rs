//! The Kinova Jaco2 (j2s6s200, continuous joints) of example-robot-data, its COLLADA meshes
//! decimated (see the fixture's SOURCE.md), from its files.

use reach_collision::{MatrixOptions, PackageMap, ParryChecker, RobotModel, Scene, Shape, Srdf};
use std::path::PathBuf;

fn package() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/example-robot-data")
}

fn kinova() -> PathBuf {
    package().join("robots/kinova_description")
}

fn model() -> RobotModel {
    let packages = PackageMap::new()
        .with("example-robot-data", package())
        .without_env();
    let urdf = kinova().join("robots/kinova.urdf");
    RobotModel::from_urdf_file(urdf, &packages, "base", "j2s6s200_end_effector")
        .unwrap()
        .with_srdf(kinova().join("srdf/kinova.srdf"))
        .unwrap()
}

/// Triangle count and z range of a fixture COLLADA file, read from its text by hand.
fn dae_facts(name: &str) -> (usize, f64, f64) {
    let text = std::fs::read_to_string(kinova().join("meshes").join(name)).unwrap();
    let count = text.split("<triangles count=\"").nth(1).unwrap();
    let count: usize = count[..count.find('"').unwrap()].parse().unwrap();
    let floats = text.split("<float_array").nth(1).unwrap();
    let floats = &floats[floats.find('>').unwrap() + 1..floats.find("</float_array>").unwrap()];
    let values: Vec<f64> = floats
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let z = values.iter().skip(2).step_by(3);
    let (lo, hi) = z.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
        (lo.min(v), hi.max(v))
    });
    (count, lo, hi)
}

#[test]
fn every_arm_link_reads_its_collada_mesh() {
    let model = model();
    assert_eq!(model.chain().dof(), 6);
    for (link, file) in [
        ("j2s6s200_link_base", "base.dae"),
        ("j2s6s200_link_2", "arm.dae"),
        ("j2s6s200_link_6", "hand_2finger.dae"),
    ] {
        let body = model.geometry().body(link).unwrap();
        let (count, lo, hi) = dae_facts(file);
        let meshes: Vec<_> = body
            .primitives
            .iter()
            .filter_map(|p| match &p.shape {
                Shape::TriMesh { triangles, .. } => Some((p, triangles.len())),
                _ => None,
            })
            .collect();
        // The link's first collision element is its own mesh (rings may follow).
        let (first, triangles) = meshes[0];
        assert_eq!(triangles, count, "{link}");
        let (our_lo, our_hi) = first.shape.local_aabb();
        assert!(
            (our_lo.z - lo).abs() < 1e-6 && (our_hi.z - hi).abs() < 1e-6,
            "{link}"
        );
    }
}

#[test]
fn the_jaco_checks_with_a_generated_matrix() {
    let model = model();
    // The package's SRDF disables no pair: touching neighbours make every pose a collision.
    let mut bare = model
        .checker::<ParryChecker>(Scene::new(), Default::default())
        .unwrap();
    let srdf = model.srdf().unwrap();
    let arm_up: Vec<f64> = srdf.group_states[0]
        .joints
        .iter()
        .map(|(_, v)| v[0])
        .collect();
    assert!(!bare.is_free(&arm_up));
    let options = MatrixOptions {
        samples: 2000,
        ..Default::default()
    };
    let generated = model.srdf_with_generated_matrix(&options).unwrap();
    let reread = Srdf::from_str(&generated.to_xml_string()).unwrap();
    let model = model.with_srdf_description(reread).unwrap();
    let mut checker = model
        .checker::<ParryChecker>(Scene::new(), Default::default())
        .unwrap();
    assert!(checker.is_free(&arm_up));
    // Joint 3 folds the forearm back onto the upper arm at its lower limit's mirror.
    let folded = [arm_up[0], arm_up[1], 0.0, arm_up[3], arm_up[4], arm_up[5]];
    assert!(!checker.is_free(&folded));
}
