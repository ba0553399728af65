//! The Panda from its description files (VAMP's / MotionBenchMaker's `vamp_panda`: URDF,
//! OBJ collision meshes, SRDF) with no hand-written geometry: load time, sphere generation
//! (80 spheres over the robot, padding 0), vertex misses, overshoot, the exact mesh check
//! (parry triangle meshes, FK included) against the sphere check, tightness against VAMP's
//! hand-made 59-sphere model over random configurations in the MBM scenes, and rrt-connect
//! on the shared stacking queries with the generated model beside the built-in one.
//!
//! ```text
//! cargo run --release --manifest-path benches/Cargo.toml -p reach-bench-description \
//!     --bin description_benchmark -- [--json] [--configs N] [--seeds S]
//! ```
//!
//! Notes on what the figures are:
//! - `load_ms` is the library's `RobotModel::from_urdf_file` + `with_srdf` (URDF chain,
//!   meshes, SRDF); the small OBJ reader below gives the exact reference check its meshes.
//! - The world check only (every body pair allowed) for the tightness and timing figures, on
//!   both sides, so the exact and sphere checks answer the same question.

use nalgebra::{Isometry3, IsometryMatrix3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::{Ball, Cuboid, Cylinder, SharedShape, TriMesh};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reach_bench_planning::{QueryFile, median, set_ignored, sphere_checker};
use reach_collision::{
    FitShape, LinkSphereReport, PackageMap, ParryChecker, ParryOptions, RobotChecker,
    RobotGeometry, RobotModel, RobotSpheres, Scene, Shape, SphereChecker, SphereFitOptions,
    SphereFitTarget, SphereOptions, measure_spheres,
};
use reach_kinematics::Chain;
use reach_planning::{
    DiscreteMotionValidator, JointSpace, Planner, Problem, RrtConnect, Termination,
};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

type Mesh = (Vec<Point3<f64>>, Vec<[u32; 3]>);

/// A body: name, chain link, mesh, link_from_mesh.
struct PandaBody {
    name: String,
    link: String,
    mesh: Mesh,
    pose: Isometry3<f64>,
}

fn read_obj(path: &Path) -> Result<Mesh, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let (mut vertices, mut triangles) = (Vec::new(), Vec::new());
    let bad = |l: &str| format!("{}: bad line {l}", path.display());
    for line in text.lines() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let c: Vec<f64> = words
                    .take(3)
                    .map(|w| w.parse().map_err(|_| bad(line)))
                    .collect::<Result<_, _>>()?;
                vertices.push(Point3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                let idx: Vec<u32> = words
                    .map(|w| {
                        w.split('/')
                            .next()
                            .and_then(|i| i.parse::<u32>().ok())
                            .map(|i| i - 1)
                            .ok_or_else(|| bad(line))
                    })
                    .collect::<Result<_, _>>()?;
                for k in 1..idx.len().saturating_sub(1) {
                    triangles.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Ok((vertices, triangles))
}

/// The URDF's links with collision meshes; the fingers (fixed joints off the chain) on the
/// hand at their joint origins.
fn panda_bodies(dir: &Path, urdf: &urdf_rs::Robot) -> Result<Vec<PandaBody>, String> {
    let mut out = Vec::new();
    for link in &urdf.links {
        for c in &link.collision {
            let urdf_rs::Geometry::Mesh { filename, .. } = &c.geometry else {
                continue;
            };
            let file = dir.join(filename.trim_start_matches("package://"));
            let origin = pose_of(&c.origin);
            let (host, at) = match urdf
                .joints
                .iter()
                .find(|j| j.child.link == link.name && link.name.contains("finger"))
            {
                Some(j) => (j.parent.link.clone(), pose_of(&j.origin) * origin),
                None => (link.name.clone(), origin),
            };
            out.push(PandaBody {
                name: link.name.clone(),
                link: host,
                mesh: read_obj(&file)?,
                pose: at,
            });
        }
    }
    Ok(out)
}

fn pose_of(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let r = UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]);
    Isometry3::from_parts(Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]), r)
}

/// VAMP's spheres (`<collision><sphere>` elements), per body, in the frame of the link
/// our body sits on.
fn vamp_spheres(urdf: &urdf_rs::Robot) -> RobotSpheres {
    let mut pairs = Vec::new();
    for link in &urdf.links {
        let spheres: Vec<(Point3<f64>, f64)> = link
            .collision
            .iter()
            .filter_map(|c| match c.geometry {
                urdf_rs::Geometry::Sphere { radius } => {
                    Some((pose_of(&c.origin) * Point3::origin(), radius))
                }
                _ => None,
            })
            .collect();
        if !spheres.is_empty() {
            pairs.push((link.name.clone(), spheres));
        }
    }
    RobotSpheres::from_pairs(pairs)
}

/// The SRDF's `disable_collisions` pairs.
fn srdf_pairs(text: &str) -> Vec<(String, String)> {
    let attr = |s: &str, name: &str| -> Option<String> {
        let start = s.find(&format!("{name}=\""))? + name.len() + 2;
        Some(s[start..].split('"').next()?.to_owned())
    };
    text.split("<disable_collisions")
        .skip(1)
        .filter_map(|s| Some((attr(s, "link1")?, attr(s, "link2")?)))
        .collect()
}

/// The model's bodies (each on its own URDF link, as the fitted spheres are) with every
/// pair allowed (`None`: the world check only) or the SRDF's pairs plus `extra`.
fn geometry(
    model: &RobotModel,
    extra: Option<&[(String, String)]>,
) -> Result<RobotGeometry, String> {
    let mut g = model.geometry().clone();
    let names: Vec<String> = g.bodies().iter().map(|b| b.name.clone()).collect();
    for (i, a) in names.iter().enumerate() {
        for b in &names[i + 1..] {
            let listed = extra.is_none_or(|l| {
                l.iter()
                    .any(|(x, y)| (x == a && y == b) || (x == b && y == a))
            });
            if listed {
                g.allow(a, b).map_err(|e| e.to_string())?;
            }
        }
    }
    Ok(g)
}

fn parry_pose(m: &IsometryMatrix3<f64>) -> Pose {
    Pose::from(Isometry3::from_parts(
        m.translation,
        UnitQuaternion::from_rotation_matrix(&m.rotation),
    ))
}

fn parry_scene(scene: &Scene) -> Vec<(SharedShape, Pose)> {
    scene
        .objects()
        .iter()
        .filter_map(|o| {
            let pose = o.primitive.pose;
            Some(match &o.primitive.shape {
                Shape::Cuboid { half_extents: h } => (
                    SharedShape::new(Cuboid::new(Vector::new(h.x, h.y, h.z))),
                    Pose::from(pose),
                ),
                Shape::Cylinder {
                    radius,
                    half_length,
                } => {
                    let y_to_z = Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
                    (
                        SharedShape::new(Cylinder::new(*half_length, *radius)),
                        Pose::from(pose * y_to_z),
                    )
                }
                Shape::Sphere { radius } => {
                    (SharedShape::new(Ball::new(*radius)), Pose::from(pose))
                }
                _ => return None,
            })
        })
        .collect()
}

/// An MBM problem file's scene (the files give each rotation three ways; the reader takes
/// one).
fn mbm_scene(path: &Path) -> Result<Scene, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut v: serde_json::Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    if let Some(objects) = v["scene"]["objects"].as_array_mut() {
        for o in objects.iter_mut().filter_map(|o| o.as_object_mut()) {
            o.remove("axis");
            o.remove("quat_xyzw");
        }
    }
    Scene::from_json_str(&v["scene"].to_string()).map_err(|e| e.to_string())
}

fn mbm_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .flat_map(|family| {
            std::fs::read_dir(family.path())
                .into_iter()
                .flatten()
                .flatten()
        })
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    files
}

struct Exact {
    meshes: Vec<TriMesh>,
}

impl Exact {
    fn new(bodies: &[PandaBody]) -> Result<Exact, String> {
        let meshes = bodies
            .iter()
            .map(|b| {
                let v = b
                    .mesh
                    .0
                    .iter()
                    .map(|p| b.pose * p)
                    .map(|p| Vector::new(p.x, p.y, p.z))
                    .collect();
                TriMesh::new(v, b.mesh.1.clone()).map_err(|e| format!("{}: {e:?}", b.name))
            })
            .collect::<Result<_, _>>()?;
        Ok(Exact { meshes })
    }

    /// FK and every body mesh against every obstacle.
    fn collides(
        &self,
        chain: &Chain,
        bodies: &[PandaBody],
        obstacles: &[(SharedShape, Pose)],
        q: &[f64],
        data: &mut reach_kinematics::ChainData,
    ) -> bool {
        if chain.update_frames(q, data).is_err() {
            return true;
        }
        bodies.iter().zip(&self.meshes).any(|(b, mesh)| {
            let Some(link) = chain.link(&b.link) else {
                return true;
            };
            let Ok(pose) = chain.link_pose(link, data) else {
                return true;
            };
            let pose = parry_pose(&pose);
            obstacles.iter().any(|(shape, at)| {
                query::intersection_test(&pose, mesh, at, &**shape).is_ok_and(|r| r.intersecting)
            })
        })
    }
}

fn random_q(chain: &Chain, rng: &mut ChaCha8Rng) -> Vec<f64> {
    chain
        .lower_limits()
        .iter()
        .zip(chain.upper_limits())
        .map(|(lo, hi)| rng.random_range(*lo..*hi))
        .collect()
}

#[derive(Default)]
struct Tightness {
    configs: usize,
    exact_collides: usize,
    vamp_accepts: usize,
    ours_accepts_of_vamp: usize,
    ours_accepts_exact_collides: usize,
    vamp_accepts_exact_collides: usize,
    /// The reference check (parry triangle meshes, built here), per configuration.
    exact_ns: Vec<f64>,
    /// reach's own exact check: `RobotChecker<ParryChecker>` on the same bodies with
    /// `ParryOptions::default()` (convex hulls of the meshes), FK included.
    reach_exact_ns: Vec<f64>,
    sphere_ns: Vec<f64>,
    /// Per scene file, the mean time of the sphere check over its configurations checked
    /// back to back (as a planner calls it), 20 rounds.
    sphere_loop_ns: Vec<f64>,
}

fn tightness(
    model: &RobotModel,
    chain: &Chain,
    bodies: &[PandaBody],
    ours: &RobotSpheres,
    vamp: &RobotSpheres,
    files: &[PathBuf],
    configs: usize,
) -> Result<Tightness, String> {
    let exact = Exact::new(bodies)?;
    let world_only = geometry(model, None)?;
    let mut vamp_bodies = RobotGeometry::new();
    for b in world_only
        .bodies()
        .iter()
        .filter(|b| vamp.link(&b.name).is_some())
    {
        vamp_bodies.add_body(b.clone()).map_err(|e| e.to_string())?;
    }
    let names: Vec<String> = vamp_bodies
        .bodies()
        .iter()
        .map(|b| b.name.clone())
        .collect();
    for (i, a) in names.iter().enumerate() {
        for b in &names[i + 1..] {
            vamp_bodies.allow(a, b).map_err(|e| e.to_string())?;
        }
    }
    let mut t = Tightness::default();
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let mut data = chain.new_data();
    let per_file = configs.div_ceil(files.len().max(1));
    for file in files {
        let scene = mbm_scene(file)?;
        let obstacles = parry_scene(&scene);
        let with = |spheres: &RobotSpheres, g: &RobotGeometry| {
            let options = SphereOptions {
                spheres: Some(spheres.clone()),
                ..Default::default()
            };
            RobotChecker::<SphereChecker>::new(chain.clone(), g.clone(), scene.clone(), options)
                .map_err(|e| e.to_string())
        };
        let (mut our_checker, mut vamp_checker) =
            (with(ours, &world_only)?, with(vamp, &vamp_bodies)?);
        let mut reach_exact = RobotChecker::<ParryChecker>::new(
            chain.clone(),
            world_only.clone(),
            scene.clone(),
            ParryOptions::default(),
        )
        .map_err(|e| e.to_string())?;
        let mut checked = Vec::new();
        for _ in 0..per_file.min(configs - t.configs) {
            let q = random_q(chain, &mut rng);
            checked.push(q.clone());
            let start = Instant::now();
            let hit = exact.collides(chain, bodies, &obstacles, &q, &mut data);
            t.exact_ns.push(start.elapsed().as_nanos() as f64);
            let start = Instant::now();
            let reach_hit = !reach_exact.is_free(&q);
            t.reach_exact_ns.push(start.elapsed().as_nanos() as f64);
            // Hulls contain their meshes: they may collide where the meshes do not, never
            // the other way round.
            assert!(reach_hit || !hit, "hulls free where the meshes collide");
            let start = Instant::now();
            let ours_free = our_checker.is_free(&q);
            t.sphere_ns.push(start.elapsed().as_nanos() as f64);
            let vamp_free = vamp_checker.is_free(&q);
            t.configs += 1;
            t.exact_collides += usize::from(hit);
            t.vamp_accepts += usize::from(vamp_free);
            t.ours_accepts_of_vamp += usize::from(vamp_free && ours_free);
            t.ours_accepts_exact_collides += usize::from(ours_free && hit);
            t.vamp_accepts_exact_collides += usize::from(vamp_free && hit);
        }
        if !checked.is_empty() {
            const ROUNDS: usize = 20;
            let start = Instant::now();
            for _ in 0..ROUNDS {
                for q in &checked {
                    std::hint::black_box(our_checker.is_free(std::hint::black_box(q)));
                }
            }
            let per = start.elapsed().as_nanos() as f64 / (ROUNDS * checked.len()) as f64;
            t.sphere_loop_ns.push(per);
        }
    }
    Ok(t)
}

/// rrt-connect on the shared stacking queries: success rate and median plan time (ms).
fn stacking(
    file: &QueryFile,
    mut checker_for: impl FnMut(&Scene) -> Result<RobotChecker<SphereChecker>, String>,
    seeds: u64,
) -> Result<(f64, f64), String> {
    let space =
        JointSpace::new(file.lower.clone(), file.upper.clone()).map_err(|e| e.to_string())?;
    let motion =
        DiscreteMotionValidator::new(1.0 / file.states_per_rad).map_err(|e| e.to_string())?;
    let mut checker = checker_for(&file.scene)?;
    let (mut times, mut solved, mut calls) = (Vec::new(), 0usize, 0usize);
    for query in &file.queries {
        set_ignored(&mut checker, query, true).map_err(|e| e.to_string())?;
        for seed in 0..seeds {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let start = Instant::now();
            let ok = Problem::new(space.clone(), query.start.clone(), query.goal.clone())
                .ok()
                .and_then(|problem| {
                    let mut planner = RrtConnect::default().with_motion_validator(motion.clone());
                    let mut stop = Termination::time(Duration::from_secs(1));
                    planner
                        .solve(&problem, &mut checker, &mut rng, &mut stop)
                        .ok()
                })
                .is_some();
            times.push(start.elapsed().as_secs_f64() * 1e3);
            calls += 1;
            solved += usize::from(ok);
        }
        set_ignored(&mut checker, query, false).map_err(|e| e.to_string())?;
    }
    Ok((solved as f64 / calls.max(1) as f64, median(&times)))
}

/// CPU time of this thread so far (s), from `/proc/thread-self/stat` (user + system, in
/// the kernel's 100 Hz clock ticks): on a shared machine it says what the work costs where
/// wall time also counts the waits for a core. `None` off Linux.
fn thread_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    // After the command name: state is field 3, utime 14 and stime 15 (1-based).
    let ticks = |i: usize| fields.get(i - 3)?.parse::<f64>().ok();
    Some((ticks(14)? + ticks(15)?) / 100.0)
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().collect();
    let flag = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .and_then(|v| v.parse::<u64>().ok())
    };
    let json_out = args.iter().any(|a| a == "--json");
    let configs = flag("--configs").unwrap_or(10_000) as usize;
    let seeds = flag("--seeds").unwrap_or(3);
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let fixture = root.join("collision/tests/fixtures/vamp_panda");
    // The shared data beside the checkout (/work/main -> /work/shared), or beside the
    // worktrees' folder (/work/wt/NAME -> /work/shared).
    let shared = [root.join("../shared"), root.join("../../shared")]
        .into_iter()
        .find(|p| p.is_dir())
        .ok_or("no shared folder next to the checkout")?;

    // The library's one call: URDF chain, collision meshes (through the package map),
    // SRDF; timed. The benchmark's own bodies (same meshes) serve the exact reference check.
    let start = Instant::now();
    let packages = PackageMap::new().with("meshes", fixture.join("meshes"));
    let model = RobotModel::from_urdf_file(
        fixture.join("panda.urdf"),
        &packages,
        "panda_link0",
        "panda_hand",
    )
    .and_then(|m| m.with_srdf(fixture.join("panda.srdf")))
    .map_err(|e| e.to_string())?;
    let load_ms = start.elapsed().as_secs_f64() * 1e3;
    let chain = model.chain().clone();
    let urdf = urdf_rs::read_file(fixture.join("panda.urdf")).map_err(|e| e.to_string())?;
    let bodies = panda_bodies(&fixture, &urdf)?;
    let srdf = std::fs::read_to_string(fixture.join("panda.srdf")).map_err(|e| e.to_string())?;
    let mut allowed = srdf_pairs(&srdf);

    let start = Instant::now();
    let cpu_start = thread_cpu_s();
    let options = SphereFitOptions {
        target: SphereFitTarget::TotalSpheres(80),
        ..Default::default()
    };
    let (ours, reports) =
        RobotSpheres::fit(model.geometry(), &options).map_err(|e| e.to_string())?;
    let sphere_gen_ms = start.elapsed().as_secs_f64() * 1e3;
    let sphere_gen_cpu_ms = thread_cpu_s()
        .zip(cpu_start)
        .map(|(end, start)| (end - start) * 1e3);

    let spherized =
        urdf_rs::read_file(fixture.join("panda_spherized.urdf")).map_err(|e| e.to_string())?;
    let vamp = vamp_spheres(&spherized);
    let vamp_misses: Vec<LinkSphereReport> = bodies
        .iter()
        .filter_map(|b| {
            let spheres = &vamp.link(&b.name)?.spheres;
            let shape = FitShape::Mesh {
                vertices: &b.mesh.0,
                triangles: &b.mesh.1,
                pose: b.pose,
            };
            let mut r = measure_spheres(&[shape], spheres, 0.005).ok()?;
            r.link.clone_from(&b.name);
            Some(r)
        })
        .collect();

    let files = mbm_files(&shared.join("planning/mbm/queries"));
    let t = tightness(&model, &chain, &bodies, &ours, &vamp, &files, configs)?;

    // The pairs example-robot-data disables and this SRDF does not (they overlap at q = 0).
    allowed.push(("panda_link5".into(), "panda_link7".into()));
    allowed.push(("panda_hand".into(), "panda_link5".into()));
    let stacking_file = QueryFile::read(&shared.join("planning/stacking_queries.json"))?;
    let mut self_geometry = geometry(&model, Some(&allowed))?;
    // The base never moves: like the built-in model, it is not checked against the table
    // around it (its spheres reach past the mesh into the table top).
    self_geometry
        .set_world_check("panda_link0", false)
        .map_err(|e| e.to_string())?;
    let generated = stacking(
        &stacking_file,
        |scene| {
            let options = SphereOptions {
                spheres: Some(ours.clone()),
                ..Default::default()
            };
            RobotChecker::new(chain.clone(), self_geometry.clone(), scene.clone(), options)
                .map_err(|e| e.to_string())
        },
        seeds,
    )?;
    let builtin = stacking(
        &stacking_file,
        |scene| sphere_checker(scene, 0.005).map_err(|e| e.to_string()),
        seeds,
    )?;

    let report = json!({
        "robots": [{
            "name": "vamp_panda",
            "load_ms": load_ms,
            "sphere_gen_ms": sphere_gen_ms,
            "sphere_gen_cpu_ms": sphere_gen_cpu_ms,
            "spheres": ours.sphere_count(),
            "vertex_misses": reports.iter().map(|r| r.vertex_misses).sum::<usize>(),
            "max_overshoot_m": reports.iter().map(|r| r.max_overshoot).fold(0.0, f64::max),
            "exact_check_us": median(&t.reach_exact_ns) / 1e3,
            "reference_trimesh_check_us": median(&t.exact_ns) / 1e3,
            "sphere_check_ns": median(&t.sphere_ns),
            "sphere_check_loop_ns": median(&t.sphere_loop_ns),
            "links": reports.iter().map(|r| json!({"link": r.link, "spheres": r.count, "max_overshoot_m": r.max_overshoot, "volume_ratio": r.volume_ratio})).collect::<Vec<_>>(),
        }],
        "tightness": {
            "configs": t.configs,
            "scenes": files.len(),
            "exact_collides": t.exact_collides,
            "vamp_accepts": t.vamp_accepts,
            "generated_accepts_of_vamp_accepted": t.ours_accepts_of_vamp as f64 / t.vamp_accepts.max(1) as f64,
            "generated_accepts_where_exact_collides": t.ours_accepts_exact_collides,
            "vamp_accepts_where_exact_collides": t.vamp_accepts_exact_collides,
            "note": "world check only (no self-collision) on every side; random configurations in the URDF's limits, spread evenly over the MBM scene files",
        },
        "vamp_spheres_vs_meshes": vamp_misses.iter().map(|r| json!({"link": r.link, "spheres": r.count, "surface_points": r.surface_points, "points_outside": r.vertex_misses, "max_overshoot_m": r.max_overshoot})).collect::<Vec<_>>(),
        "panda_stacking": {
            "success_rate": generated.0,
            "median_plan_ms": generated.1,
            "builtin_median_plan_ms": builtin.1,
            "builtin_success_rate": builtin.0,
            "seeds": seeds,
            "note": "rrt-connect, 1 s budget, 32 states/rad edges; generated model unpadded with the SRDF's pairs plus link5-link7 and hand-link5 allowed, panda_link0 not checked against the world (as the built-in model), no camera; built-in model padded 5 mm as planning_benchmark",
        },
        "notes": "load_ms: RobotModel::from_urdf_file + with_srdf (URDF, OBJ meshes via mesh-loader, SRDF); sphere_gen_ms: RobotSpheres::fit on the model's geometry, 80 spheres over the robot; the exact reference check uses the benchmark's own copy of the meshes",
    });
    if json_out {
        println!("{report}");
    } else {
        println!(
            "{}",
            serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?
        );
    }
    Ok(())
}
