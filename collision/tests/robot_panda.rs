//! The Panda as VAMP models it (URDF with OBJ collision meshes, SRDF), read from its files.

use nalgebra::Point3;
use reach_collision::{
    DisableReason, DisabledCollision, MeshMode, PackageMap, ParryChecker, ParryOptions, RobotModel,
    Scene, Shape, SphereChecker,
};
use std::collections::BTreeSet;
use std::path::PathBuf;

const NEUTRAL: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/vamp_panda")
}

fn packages() -> PackageMap {
    PackageMap::new()
        .with("meshes", dir().join("meshes"))
        .without_env()
}

fn model() -> RobotModel {
    RobotModel::from_urdf_file(
        dir().join("panda.urdf"),
        &packages(),
        "panda_link0",
        "panda_hand",
    )
    .unwrap()
}

/// The file's own vertices (`v` lines) and triangles (`f` lines, fanned, 1-based or
/// negative indices), counted without any mesh library.
fn obj_by_hand(name: &str) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let text = std::fs::read_to_string(dir().join("meshes/collision").join(name)).unwrap();
    let (mut v, mut f) = (Vec::new(), Vec::new());
    for line in text.lines() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let c: Vec<f64> = words.take(3).map(|w| w.parse().unwrap()).collect();
                v.push([c[0], c[1], c[2]]);
            }
            Some("f") => {
                let idx: Vec<usize> = words
                    .map(|w| {
                        let i: i64 = w.split('/').next().unwrap().parse().unwrap();
                        if i < 0 {
                            (v.len() as i64 + i) as usize
                        } else {
                            i as usize - 1
                        }
                    })
                    .collect();
                for k in 1..idx.len() - 1 {
                    f.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    (v, f)
}

fn mesh_of(model: &RobotModel, link: &str) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let body = model.geometry().body(link).unwrap();
    assert_eq!(body.primitives.len(), 1);
    match &body.primitives[0].shape {
        Shape::TriMesh {
            vertices,
            triangles,
        } => (vertices.clone(), triangles.clone()),
        other => panic!("{link} is not a mesh: {other:?}"),
    }
}

/// A position as the f32 the mesh reader stores, for exact comparison.
fn key(p: [f64; 3]) -> [u32; 3] {
    p.map(|c| (c as f32).to_bits())
}

#[test]
fn link6_reads_every_group_of_the_obj() {
    let model = model();
    let (vertices, triangles) = mesh_of(&model, "panda_link6");
    let (file_v, file_f) = obj_by_hand("link6.obj");
    let referenced: BTreeSet<[u32; 3]> = file_f.iter().flatten().map(|&i| key(file_v[i])).collect();
    // 942 of the file's 966 `v` lines are used by faces, all at distinct positions.
    assert_eq!(referenced.len(), 942);
    let used: BTreeSet<u32> = triangles.iter().flatten().copied().collect();
    assert_eq!(used.len(), 942);
    assert_eq!(triangles.len(), file_f.len());
    let as_keys = |t: [usize; 3], at: &dyn Fn(usize) -> [f64; 3]| t.map(|i| key(at(i)));
    let ours: BTreeSet<[[u32; 3]; 3]> = triangles
        .iter()
        .map(|t| as_keys(t.map(|i| i as usize), &|i| vertices[i].coords.into()))
        .collect();
    let file: BTreeSet<[[u32; 3]; 3]> =
        file_f.iter().map(|&t| as_keys(t, &|i| file_v[i])).collect();
    assert_eq!(ours, file);
}

#[test]
fn mesh_bounding_boxes_equal_the_files() {
    let model = model();
    for (link, file) in [
        ("panda_link0", "link0.obj"),
        ("panda_link3", "link3.obj"),
        ("panda_link6", "link6.obj"),
        ("panda_hand", "hand.obj"),
    ] {
        let (file_v, file_f) = obj_by_hand(file);
        let used: BTreeSet<usize> = file_f.iter().flatten().copied().collect();
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for &i in &used {
            for k in 0..3 {
                lo[k] = lo[k].min(file_v[i][k]);
                hi[k] = hi[k].max(file_v[i][k]);
            }
        }
        let (ours_lo, ours_hi) = model.geometry().body(link).unwrap().primitives[0]
            .shape
            .local_aabb();
        for k in 0..3 {
            assert!((ours_lo[k] - lo[k]).abs() < 1e-6, "{link} lower {k}");
            assert!((ours_hi[k] - hi[k]).abs() < 1e-6, "{link} upper {k}");
        }
    }
}

#[test]
fn every_link_with_geometry_gets_a_body_on_its_frame() {
    let model = model();
    for i in 0..8 {
        assert!(model.geometry().body(&format!("panda_link{i}")).is_some());
    }
    // vamp's fingers are fixed (open at 6.5 cm): off the base-to-tip path, on the hand's frame.
    for finger in ["panda_leftfinger", "panda_rightfinger"] {
        let body = model.geometry().body(finger).unwrap();
        assert_eq!(body.primitives.len(), 1);
        let hand = model.chain().link("panda_hand").unwrap().frame();
        assert_eq!(model.chain().link(finger).unwrap().frame(), hand);
    }
    assert!(model.skipped_links().is_empty());
}

#[test]
fn parry_checks_the_meshes_in_both_modes() {
    let model = model().with_srdf(dir().join("panda.srdf")).unwrap();
    let zero = [0.0; 7];
    // The vamp SRDF leaves link5-link7 and hand-link5 enabled, and their meshes overlap at
    // q = 0 by about 1.3 cm (the fixture's README; so does link5 with the right finger);
    // the neutral pose is free.
    for mesh in [MeshMode::ConvexHull, MeshMode::TriMesh] {
        let options = ParryOptions {
            mesh,
            ..Default::default()
        };
        let mut checker = model
            .checker::<ParryChecker>(Scene::new(), options)
            .unwrap();
        assert!(checker.in_collision(&zero).unwrap(), "{mesh:?} at q = 0");
        assert!(
            !checker.in_collision(&NEUTRAL).unwrap(),
            "{mesh:?} at neutral"
        );
    }
    let mut srdf = model.srdf().unwrap().clone();
    for (a, b) in [
        ("panda_link5", "panda_link7"),
        ("panda_link5", "panda_hand"),
        ("panda_link5", "panda_rightfinger"),
    ] {
        srdf.disabled_collisions
            .push(DisabledCollision::new(a, b, DisableReason::Never));
    }
    let relaxed = model.clone().with_srdf_description(srdf).unwrap();
    for mesh in [MeshMode::ConvexHull, MeshMode::TriMesh] {
        let options = ParryOptions {
            mesh,
            ..Default::default()
        };
        let mut checker = relaxed
            .checker::<ParryChecker>(Scene::new(), options)
            .unwrap();
        assert!(
            !checker.in_collision(&zero).unwrap(),
            "{mesh:?} at q = 0 with the pairs off"
        );
    }
    // Only the SRDF's pairs are allowed, as in MoveIt: no adjacent-frame rule.
    let bare = model.with_srdf_str(r#"<robot name="panda"/>"#).unwrap();
    assert!(bare.geometry().allowed_pairs().is_empty());
    assert!(!bare.geometry().adjacent_allowed());
}

#[test]
fn convex_hulls_contain_every_mesh_collision() {
    use rand::{RngExt, SeedableRng};
    let model = model().with_srdf(dir().join("panda.srdf")).unwrap();
    let checker = |mesh| {
        let options = ParryOptions {
            mesh,
            ..Default::default()
        };
        model
            .checker::<ParryChecker>(Scene::new(), options)
            .unwrap()
    };
    let (mut hull, mut exact) = (checker(MeshMode::ConvexHull), checker(MeshMode::TriMesh));
    let chain = model.chain();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut hits = 0;
    for _ in 0..500 {
        let q: Vec<f64> = (0..7)
            .map(|i| rng.random_range(chain.lower_limits()[i]..=chain.upper_limits()[i]))
            .collect();
        let by_mesh = exact.in_collision(&q).unwrap();
        hits += usize::from(by_mesh);
        assert!(
            !by_mesh || hull.in_collision(&q).unwrap(),
            "hull misses a mesh contact at {q:?}"
        );
    }
    assert!(hits > 10, "the sample has collisions to compare ({hits})");
}

#[test]
fn the_sphere_backend_fits_spheres_to_the_meshes() {
    // Every mesh body gets fitted spheres (at most 8 each by default).
    let model = model();
    let checker = model
        .checker::<SphereChecker>(Scene::new(), Default::default())
        .unwrap();
    for body in model.geometry().bodies() {
        let spheres = checker.backend().body_spheres(&body.name).unwrap();
        assert!(!spheres.is_empty() && spheres.len() <= 8, "{}", body.name);
    }
}
