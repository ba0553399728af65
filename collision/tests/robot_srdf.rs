//! SRDF read and write, and the allowed-collision matrix generated as MoveIt's setup
//! assistant does, against franka_description's SRDF (the vamp fixture's `panda.srdf`).

use reach_collision::{
    DisableReason, DisabledCollision, EndEffector, GroupState, LinkSphereApproximation,
    MatrixOptions, MeshMode, PackageMap, ParryChecker, ParryOptions, RobotModel, Scene, Srdf,
    SrdfGroup, SrdfSphere,
};
use std::collections::BTreeMap;
use std::path::PathBuf;

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/vamp_panda")
}

fn model() -> RobotModel {
    let packages = PackageMap::new()
        .with("meshes", dir().join("meshes"))
        .without_env();
    RobotModel::from_urdf_file(
        dir().join("panda.urdf"),
        &packages,
        "panda_link0",
        "panda_hand",
    )
    .unwrap()
}

/// In how many of `n` random configurations (seeded, within the limits) links `a` and `b`
/// touch, with the exact triangle-mesh check and every other pair allowed.
fn pair_collisions(model: &RobotModel, a: &str, b: &str, n: usize) -> usize {
    use rand::{RngExt, SeedableRng};
    let names: Vec<String> = model
        .geometry()
        .bodies()
        .iter()
        .map(|b| b.name.clone())
        .collect();
    let mut srdf = Srdf::new("panda");
    for (i, x) in names.iter().enumerate() {
        for y in &names[i + 1..] {
            if key(x, y) != key(a, b) {
                srdf.disabled_collisions
                    .push(DisabledCollision::new(x, y, DisableReason::Never));
            }
        }
    }
    let only = model.clone().with_srdf_description(srdf).unwrap();
    let options = ParryOptions {
        mesh: MeshMode::TriMesh,
        ..Default::default()
    };
    let mut checker = only.checker::<ParryChecker>(Scene::new(), options).unwrap();
    let chain = model.chain();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    (0..n)
        .filter(|_| {
            let q: Vec<f64> = (0..chain.dof())
                .map(|i| rng.random_range(chain.lower_limits()[i]..=chain.upper_limits()[i]))
                .collect();
            checker.in_collision(&q).unwrap()
        })
        .count()
}

fn key(a: &str, b: &str) -> (String, String) {
    if a <= b {
        (a.into(), b.into())
    } else {
        (b.into(), a.into())
    }
}

#[test]
fn the_vamp_srdf_reads_as_written() {
    let srdf = Srdf::from_file(dir().join("panda.srdf")).unwrap();
    assert_eq!(srdf.robot_name, "panda");
    let arm = srdf.groups.iter().find(|g| g.name == "panda_arm").unwrap();
    assert_eq!(
        arm.chains,
        vec![("panda_link0".into(), "panda_link8".into())]
    );
    let ready = srdf
        .group_states
        .iter()
        .find(|s| s.name == "ready")
        .unwrap();
    assert_eq!(ready.joints[3], ("panda_joint4".to_string(), vec![-2.356]));
    // The file's own `disable_collisions` lines, counted as text.
    let text = std::fs::read_to_string(dir().join("panda.srdf")).unwrap();
    assert_eq!(
        srdf.disabled_collisions.len(),
        text.matches("<disable_collisions").count()
    );
    let pair = &srdf.disabled_collisions[0];
    assert_eq!(
        (pair.link1.as_str(), pair.link2.as_str()),
        ("panda_link0", "panda_link1")
    );
    assert_eq!(pair.reason, DisableReason::Adjacent);
}

#[test]
fn an_srdf_round_trips_through_its_text() {
    let mut srdf = Srdf::from_file(dir().join("panda.srdf")).unwrap();
    srdf.groups.push(SrdfGroup {
        name: "hand".into(),
        links: vec!["panda_hand".into(), "panda_leftfinger".into()],
        joints: vec!["panda_finger_joint1".into()],
        subgroups: vec!["panda_arm".into()],
        ..Default::default()
    });
    srdf.end_effectors.push(EndEffector {
        name: "hand & <co>".into(),
        parent_link: "panda_link8".into(),
        group: "hand".into(),
        parent_group: Some("panda_arm".into()),
    });
    srdf.group_states.push(GroupState {
        name: "odd".into(),
        group: "panda_arm".into(),
        joints: vec![("panda_joint1".into(), vec![0.1 + 0.2, -1e-300, 1.0 / 3.0])],
    });
    srdf.sphere_approximations.push(LinkSphereApproximation {
        link: "panda_link1".into(),
        spheres: vec![
            SrdfSphere {
                center: [0.0, -0.08, 1.0 / 7.0],
                radius: 0.06,
            },
            SrdfSphere {
                center: [1e-17, 0.0, -0.03],
                radius: 0.0,
            },
        ],
    });
    srdf.disabled_collisions.push(DisabledCollision::new(
        "panda_link1",
        "panda_hand",
        DisableReason::Other("User".into()),
    ));
    let text = srdf.to_xml_string();
    let back = Srdf::from_str(&text).unwrap();
    assert_eq!(back, srdf);
    assert_eq!(back.to_xml_string(), text);
    let path = std::env::temp_dir().join(format!("reach_srdf_rt_{}.srdf", std::process::id()));
    srdf.write_file(&path).unwrap();
    assert_eq!(Srdf::from_file(&path).unwrap(), srdf);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn the_generated_matrix_agrees_with_franka_description() {
    let model = model();
    let generated = model
        .generate_collision_matrix(&MatrixOptions::default())
        .unwrap();
    let reference = Srdf::from_file(dir().join("panda.srdf")).unwrap();
    let ours: BTreeMap<_, _> = generated
        .iter()
        .map(|p| (key(&p.link1, &p.link2), p.reason.clone()))
        .collect();
    assert_eq!(ours.len(), generated.len(), "each pair once");
    // Every pair of links joined by a joint is adjacent (panda_link8 has no geometry, so
    // panda_link7 and panda_hand are neighbours).
    for i in 0..7 {
        let pair = key(&format!("panda_link{i}"), &format!("panda_link{}", i + 1));
        assert_eq!(ours.get(&pair), Some(&DisableReason::Adjacent), "{pair:?}");
    }
    assert_eq!(
        ours.get(&key("panda_link7", "panda_hand")),
        Some(&DisableReason::Adjacent)
    );
    // On the pairs of links the chain has, the reference disables every pair we disable
    // and only those, except the differences printed (the test's report).
    let bodies: Vec<&str> = model
        .geometry()
        .bodies()
        .iter()
        .map(|b| b.name.as_str())
        .collect();
    let on_chain = |p: &DisabledCollision| {
        bodies.contains(&p.link1.as_str()) && bodies.contains(&p.link2.as_str())
    };
    let theirs: BTreeMap<_, _> = reference
        .disabled_collisions
        .iter()
        .filter(|p| on_chain(p))
        .map(|p| (key(&p.link1, &p.link2), p.reason.clone()))
        .collect();
    let only_ours: Vec<_> = ours.keys().filter(|k| !theirs.contains_key(*k)).collect();
    let only_theirs: Vec<_> = theirs.keys().filter(|k| !ours.contains_key(*k)).collect();
    println!("generated only: {only_ours:?}");
    println!("reference only: {only_theirs:?}");
    // The reference disables one pair we find in collision in a few sampled
    // configurations: link2-link6, counted below with the exact checker.
    assert_eq!(only_theirs, vec![&key("panda_link2", "panda_link6")]);
    let hits = pair_collisions(&model, "panda_link2", "panda_link6", 10_000);
    println!("panda_link2-panda_link6 in collision in {hits} of 10000 random configurations");
    assert!(hits > 0);
    // The pairs we disable beyond it are the two the fixture's README names and link5
    // with the right finger, all in contact at q = 0, so `Default`.
    let extra = [
        key("panda_link5", "panda_link7"),
        key("panda_hand", "panda_link5"),
        key("panda_link5", "panda_rightfinger"),
    ];
    assert_eq!(only_ours.len(), extra.len(), "{only_ours:?}");
    for k in &only_ours {
        assert!(extra.contains(k), "unexpected extra pair {k:?}");
        assert_eq!(ours[*k], DisableReason::Default);
    }
    // Written out as SRDF and read back.
    let srdf = model
        .srdf_with_generated_matrix(&MatrixOptions::default())
        .unwrap();
    assert_eq!(
        Srdf::from_str(&srdf.to_xml_string())
            .unwrap()
            .disabled_collisions,
        generated
    );
}
