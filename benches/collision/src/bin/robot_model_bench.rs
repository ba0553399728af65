//! Robots from their description files: load time (URDF + meshes + SRDF), exact mesh check
//! time (FK included) with meshes as convex hulls and as triangle meshes, how often the two
//! disagree, and the time to generate the allowed-collision matrix.
//!
//!   cargo run --release --manifest-path benches/Cargo.toml --bin robot_model_bench [-- --json]

use rand::{RngExt, SeedableRng};
use reach_collision::{
    MatrixOptions, MeshMode, PackageMap, ParryChecker, ParryOptions, RobotChecker, RobotModel,
    Scene,
};
use std::path::PathBuf;
use std::time::Instant;

fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../collision/tests/fixtures")
}

fn load_panda() -> RobotModel {
    let dir = fixtures().join("vamp_panda");
    let packages = PackageMap::new()
        .with("meshes", dir.join("meshes"))
        .without_env();
    RobotModel::from_urdf_file(
        dir.join("panda.urdf"),
        &packages,
        "panda_link0",
        "panda_hand",
    )
    .and_then(|m| m.with_srdf(dir.join("panda.srdf")))
    .expect("the vamp Panda loads")
}

fn load_ur5() -> RobotModel {
    let package = fixtures().join("example-robot-data");
    let ur = package.join("robots/ur_description");
    let packages = PackageMap::new()
        .with("example-robot-data", &package)
        .without_env();
    RobotModel::from_urdf_file(
        ur.join("urdf/ur5_robot.urdf"),
        &packages,
        "base_link",
        "tool0",
    )
    .and_then(|m| m.with_srdf(ur.join("srdf/ur5.srdf")))
    .expect("the UR5 loads")
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn configs(model: &RobotModel, n: usize) -> Vec<Vec<f64>> {
    let chain = model.chain();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    (0..n)
        .map(|_| {
            (0..chain.dof())
                .map(|i| {
                    let (lo, hi) = (chain.lower_limits()[i], chain.upper_limits()[i]);
                    let (lo, hi) = if lo.is_finite() {
                        (lo, hi)
                    } else {
                        (-std::f64::consts::PI, std::f64::consts::PI)
                    };
                    rng.random_range(lo..=hi)
                })
                .collect()
        })
        .collect()
}

/// Mean microseconds per check and the verdicts.
fn time_checks(checker: &mut RobotChecker<ParryChecker>, qs: &[Vec<f64>]) -> (f64, Vec<bool>) {
    let mut verdicts = Vec::with_capacity(qs.len());
    let start = Instant::now();
    for q in qs {
        verdicts.push(!checker.is_free(q));
    }
    (
        start.elapsed().as_secs_f64() * 1e6 / qs.len() as f64,
        verdicts,
    )
}

fn robot(name: &str, load: fn() -> RobotModel, scene: Scene, json: bool) -> String {
    let load_ms = median(
        (0..15)
            .map(|_| {
                let t = Instant::now();
                std::hint::black_box(load());
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect(),
    );
    let model = load();
    let qs = configs(&model, 10_000);
    let mut out = Vec::new();
    let mut verdicts = Vec::new();
    for mesh in [MeshMode::ConvexHull, MeshMode::TriMesh] {
        let options = ParryOptions {
            mesh,
            ..Default::default()
        };
        let mut checker = model
            .checker::<ParryChecker>(scene.clone(), options)
            .unwrap();
        time_checks(&mut checker, &qs[..1000]); // warm up
        let (us, v) = time_checks(&mut checker, &qs);
        let hits = v.iter().filter(|&&h| h).count();
        out.push((mesh, us, hits));
        verdicts.push(v);
    }
    let hull_only = (0..qs.len())
        .filter(|&i| verdicts[0][i] && !verdicts[1][i])
        .count();
    let mesh_only = (0..qs.len())
        .filter(|&i| !verdicts[0][i] && verdicts[1][i])
        .count();
    let t = Instant::now();
    let pairs = model
        .generate_collision_matrix(&MatrixOptions::default())
        .unwrap();
    let matrix_ms = t.elapsed().as_secs_f64() * 1e3;
    if json {
        format!(
            "{{\"name\":\"{name}\",\"load_ms\":{load_ms:.2},\"hull_check_us\":{:.2},\"trimesh_check_us\":{:.2},\
             \"hull_in_collision\":{},\"trimesh_in_collision\":{},\"hull_only\":{hull_only},\"trimesh_only\":{mesh_only},\
             \"matrix_ms\":{matrix_ms:.1},\"matrix_pairs\":{}}}",
            out[0].1,
            out[1].1,
            out[0].2,
            out[1].2,
            pairs.len()
        )
    } else {
        format!(
            "{name:8} load {load_ms:7.2} ms | hull {:6.2} us ({} hits) | trimesh {:6.2} us ({} hits) | \
             hull-only {hull_only}, trimesh-only {mesh_only} of {} | matrix {matrix_ms:.0} ms, {} pairs",
            out[0].1,
            out[0].2,
            out[1].1,
            out[1].2,
            qs.len(),
            pairs.len()
        )
    }
}

fn main() {
    let json = std::env::args().any(|a| a == "--json");
    let rows = [
        robot("panda", load_panda, Scene::new(), json),
        robot("ur5", load_ur5, Scene::new(), json),
    ];
    if json {
        println!("{{\"robots\":[{}]}}", rows.join(","));
    } else {
        println!("random configurations within the limits, one thread, FK included");
        rows.iter().for_each(|r| println!("{r}"));
    }
}
