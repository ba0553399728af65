//! The built-in MotionBenchMaker Panda (`panda::mbm_geometry`) against MBM's own model (the
//! meshes of `fixtures/vamp_panda`): the hand's shapes hold every vertex of the hand's
//! mesh, and the three goals that Franka's capsules and the hand's bounding box called
//! colliding while the meshes leave them free (`table_under_pick` 037, 073, 091) are free.

use nalgebra::Point3;
use reach_collision::{
    PackageMap, ParryChecker, RobotChecker, RobotModel, Scene, Shape, SphereChecker, panda,
};
use reach_kinematics::robots;
use std::path::PathBuf;

fn tests_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests")
}

/// Whether `p` (link frame) lies in one of the body's primitives (boxes and capsules here).
fn inside(primitives: &[reach_collision::Primitive], p: Point3<f64>) -> bool {
    primitives.iter().any(|prim| {
        let local = prim.pose.inverse() * p;
        match &prim.shape {
            Shape::Cuboid { half_extents } => {
                (0..3).all(|k| local[k].abs() <= half_extents[k] + 1e-9)
            }
            Shape::Capsule {
                radius,
                half_length,
            } => {
                let z = local.z.clamp(-half_length, *half_length);
                (local - Point3::new(0.0, 0.0, z)).norm() <= radius + 1e-9
            }
            _ => false,
        }
    })
}

#[test]
fn the_hand_holds_every_vertex_of_the_hand_mesh() {
    let dir = tests_dir().join("fixtures/vamp_panda");
    let packages = PackageMap::new().with("meshes", dir.join("meshes"));
    let model = RobotModel::from_urdf_file(
        dir.join("panda.urdf"),
        &packages,
        "panda_link0",
        "panda_hand",
    )
    .unwrap();
    let built_in = panda::mbm_geometry().unwrap();
    let (urdf, chain) = (model.chain(), robots::panda());
    let (mut ud, mut bd) = (urdf.new_data(), chain.new_data());
    let q = [0.3, -0.5, 0.2, -2.0, 0.4, 1.6, 0.7];
    urdf.update_frames(&q, &mut ud).unwrap();
    chain.update_frames(&q, &mut bd).unwrap();
    let (ul, bl) = (
        urdf.link("panda_hand").unwrap(),
        chain.link("panda_hand").unwrap(),
    );
    // Mesh frame -> the built-in hand's link frame (the same frame: checked by FK).
    let rel = (bd.frames()[bl.frame()] * bl.frame_from_link()).inverse()
        * (ud.frames()[ul.frame()] * ul.frame_from_link());
    let (t, a) = (rel.translation.vector.norm(), rel.rotation.angle());
    assert!(t < 1e-6 && a < 1e-6, "{t:e} {a:e}");
    let hand = &built_in.body("panda_hand").unwrap().primitives;
    let mut vertices = 0;
    for prim in &model.geometry().body("panda_hand").unwrap().primitives {
        let Shape::TriMesh { vertices: v, .. } = &prim.shape else {
            panic!("the hand's collision geometry is a mesh");
        };
        for p in v {
            assert!(inside(hand, rel * (prim.pose * p)), "{p:?}");
            vertices += 1;
        }
    }
    assert!(vertices > 50, "{vertices}");
    // And the hand is not larger than it needs be: the old bounding box's corners are out.
    assert!(!inside(hand, Point3::new(0.0317, 0.104, -0.0259)));
}

#[test]
fn goals_the_meshes_leave_free_are_free() {
    for n in ["037", "073", "091"] {
        let path = tests_dir().join(format!("data/mbm/table_under_pick_{n}.json"));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let scene = Scene::from_json_str(&v["scene"].to_string()).unwrap();
        let mut parry = RobotChecker::<ParryChecker>::new(
            robots::panda(),
            panda::mbm_geometry().unwrap(),
            scene.clone(),
            Default::default(),
        )
        .unwrap();
        let mut spheres = RobotChecker::<SphereChecker>::new(
            robots::panda(),
            panda::mbm_geometry().unwrap(),
            scene,
            Default::default(),
        )
        .unwrap();
        for end in ["start", "goal"] {
            let q: Vec<f64> = serde_json::from_value(v["queries"][0][end].clone()).unwrap();
            assert!(parry.is_free(&q), "{n} {end}");
            // The spheres stay conservative: never free where the primitives collide (here
            // they may call the goal touching, as MBM's grasps are within a centimetre).
            if spheres.is_free(&q) {
                assert!(parry.is_free(&q));
            }
        }
    }
}
