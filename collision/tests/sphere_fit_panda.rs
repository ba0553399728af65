//! Spheres fitted to the Panda's collision meshes (VAMP's / MotionBenchMaker's model in
//! `fixtures/vamp_panda`), checked independently of the fitter: every vertex and randomly
//! sampled surface point inside at random joint configurations, the sphere checker colliding
//! whenever the exact mesh check (parry triangle meshes) does in cluttered MBM scenes, and the
//! per-link report's figures recomputed here.

use nalgebra::{Isometry3, IsometryMatrix3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::{Ball, Cuboid, Cylinder, SharedShape, TriMesh};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reach_collision::{
    Body, FitShape, RobotChecker, RobotGeometry, RobotSpheres, Scene, Shape, SphereChecker,
    SphereFitOptions, SphereFitTarget, SphereOptions, fit_spheres,
};
use reach_kinematics::Chain;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

type Mesh = (Vec<Point3<f64>>, Vec<[u32; 3]>);

/// A minimal OBJ reader for the fixtures: `v` and `f` lines (indices global across groups,
/// polygons fanned), nothing else.
fn read_obj(path: &Path) -> Mesh {
    let text = std::fs::read_to_string(path).unwrap();
    let (mut vertices, mut triangles) = (Vec::new(), Vec::new());
    for line in text.lines() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let c: Vec<f64> = words.take(3).map(|w| w.parse().unwrap()).collect();
                vertices.push(Point3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                let idx: Vec<u32> = words
                    .map(|w| w.split('/').next().unwrap().parse::<u32>().unwrap() - 1)
                    .collect();
                for k in 1..idx.len() - 1 {
                    triangles.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    (vertices, triangles)
}

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// A body of the Panda: name, chain link, mesh, link_from_mesh.
struct PandaBody {
    name: &'static str,
    link: &'static str,
    mesh: Mesh,
    pose: Isometry3<f64>,
}

/// The bodies of `panda.urdf`: each link's collision mesh, the fingers fixed on the hand at
/// MBM's opening (their joints' origins in the URDF; the right one turned about z).
fn panda_bodies() -> Vec<PandaBody> {
    let dir = fixtures().join("vamp_panda/meshes/collision");
    let mut out: Vec<PandaBody> = (0..8)
        .map(|i| PandaBody {
            name: [
                "panda_link0",
                "panda_link1",
                "panda_link2",
                "panda_link3",
                "panda_link4",
                "panda_link5",
                "panda_link6",
                "panda_link7",
            ][i],
            link: [
                "panda_link0",
                "panda_link1",
                "panda_link2",
                "panda_link3",
                "panda_link4",
                "panda_link5",
                "panda_link6",
                "panda_link7",
            ][i],
            mesh: read_obj(&dir.join(format!("link{i}.obj"))),
            pose: Isometry3::identity(),
        })
        .collect();
    out.push(PandaBody {
        name: "panda_hand",
        link: "panda_hand",
        mesh: read_obj(&dir.join("hand.obj")),
        pose: Isometry3::identity(),
    });
    let finger = read_obj(&dir.join("finger.obj"));
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI);
    out.push(PandaBody {
        name: "panda_leftfinger",
        link: "panda_hand",
        mesh: finger.clone(),
        pose: Isometry3::translation(0.0, 0.065, 0.0584),
    });
    out.push(PandaBody {
        name: "panda_rightfinger",
        link: "panda_hand",
        mesh: finger,
        pose: Isometry3::from_parts(Translation3::new(0.0, -0.065, 0.0584), turn),
    });
    out
}

fn chain() -> Chain {
    Chain::from_urdf_file(
        fixtures().join("vamp_panda/panda.urdf"),
        "panda_link0",
        "panda_hand",
    )
    .unwrap()
}

/// The fitted model (80 spheres over the robot, padding 0), once for all tests.
fn model() -> &'static (
    Vec<PandaBody>,
    RobotSpheres,
    Vec<reach_collision::LinkSphereReport>,
) {
    static MODEL: OnceLock<(
        Vec<PandaBody>,
        RobotSpheres,
        Vec<reach_collision::LinkSphereReport>,
    )> = OnceLock::new();
    MODEL.get_or_init(|| {
        let bodies = panda_bodies();
        let shapes: Vec<(String, Vec<FitShape<'_>>)> = bodies
            .iter()
            .map(|b| {
                let shape = FitShape::Mesh {
                    vertices: &b.mesh.0,
                    triangles: &b.mesh.1,
                    pose: b.pose,
                };
                (b.name.to_string(), vec![shape])
            })
            .collect();
        let options = SphereFitOptions {
            target: SphereFitTarget::TotalSpheres(80),
            ..Default::default()
        };
        let (model, reports) = RobotSpheres::fit_shapes(&shapes, &options).unwrap();
        (bodies, model, reports)
    })
}

fn random_q(chain: &Chain, rng: &mut ChaCha8Rng) -> Vec<f64> {
    chain
        .lower_limits()
        .iter()
        .zip(chain.upper_limits())
        .map(|(lo, hi)| rng.random_range(*lo..*hi))
        .collect()
}

fn inside_any(p: &Point3<f64>, spheres: &[(Point3<f64>, f64)]) -> bool {
    spheres.iter().any(|(c, r)| (p - c).norm() <= *r + 1e-9)
}

/// Random points on each triangle (uniform barycentric), in the mesh frame.
fn surface_samples(mesh: &Mesh, per_triangle: usize, rng: &mut ChaCha8Rng) -> Vec<Point3<f64>> {
    let mut out = Vec::new();
    for t in &mesh.1 {
        let [a, b, c] = t.map(|i| mesh.0[i as usize]);
        for _ in 0..per_triangle {
            let (mut u, mut v): (f64, f64) =
                (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            out.push(a + (b - a) * u + (c - a) * v);
        }
    }
    out
}

#[test]
fn count_budget_holds_with_no_vertex_misses() {
    let (_, model, reports) = model();
    assert!(model.sphere_count() <= 80, "{}", model.sphere_count());
    for r in reports {
        assert_eq!(r.vertex_misses, 0, "{}", r.link);
        eprintln!(
            "{}: {} spheres, overshoot {:.4} m, volume ratio {:.2}",
            r.link, r.count, r.max_overshoot, r.volume_ratio
        );
    }
}

#[test]
fn every_vertex_and_surface_point_inside_at_random_configurations() {
    let (bodies, model, _) = model();
    let chain = chain();
    let mut data = chain.new_data();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let samples: Vec<Vec<Point3<f64>>> = bodies
        .iter()
        .map(|b| {
            let mut points = b.mesh.0.clone();
            points.extend(surface_samples(&b.mesh, 8, &mut rng));
            points.iter().map(|p| b.pose * p).collect()
        })
        .collect();
    let mut misses = 0;
    for _ in 0..50 {
        let q = random_q(&chain, &mut rng);
        chain.update_frames(&q, &mut data).unwrap();
        for (b, points) in bodies.iter().zip(&samples) {
            let link = chain.link(b.link).unwrap();
            let world_from_link = chain.link_pose(link, &data).unwrap();
            let spheres: Vec<(Point3<f64>, f64)> = model
                .link(b.name)
                .unwrap()
                .spheres
                .iter()
                .map(|(c, r)| (world_from_link * c, *r))
                .collect();
            misses += points
                .iter()
                .filter(|p| !inside_any(&(world_from_link * *p), &spheres))
                .count();
        }
    }
    assert_eq!(misses, 0);
}

fn parry_pose(m: &IsometryMatrix3<f64>) -> Pose {
    let q = UnitQuaternion::from_rotation_matrix(&m.rotation);
    Pose::from(Isometry3::from_parts(m.translation, q))
}

/// The scene's objects as parry shapes (boxes, cylinders along z, spheres).
fn parry_scene(scene: &Scene) -> Vec<(SharedShape, Pose)> {
    scene
        .objects()
        .iter()
        .map(|o| {
            let pose = o.primitive.pose;
            match &o.primitive.shape {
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
                other => panic!("unexpected obstacle {other:?}"),
            }
        })
        .collect()
}

fn mbm_scene(name: &str) -> Scene {
    let text = std::fs::read_to_string(fixtures().join("mbm").join(name)).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    // The files give each rotation three ways; the scene reader takes one.
    for o in v["scene"]["objects"].as_array_mut().unwrap() {
        let o = o.as_object_mut().unwrap();
        o.remove("axis");
        o.remove("quat_xyzw");
    }
    Scene::from_json_str(&v["scene"].to_string()).unwrap()
}

/// A geometry whose bodies are placeholders (hulls of the meshes) with every pair
/// allowed, so the sphere checker answers the world check with the given spheres only.
fn world_only_geometry(bodies: &[PandaBody]) -> RobotGeometry {
    let mut g = RobotGeometry::new();
    for b in bodies {
        let hull: Vec<Point3<f64>> = b.mesh.0.iter().map(|p| b.pose * p).collect();
        let shape = Shape::convex_hull(hull).unwrap();
        let primitive = reach_collision::Primitive::new(shape, Isometry3::identity());
        g.add_body(Body::new(b.name, b.link, vec![primitive]))
            .unwrap();
    }
    for (i, a) in bodies.iter().enumerate() {
        for b in &bodies[i + 1..] {
            g.allow(a.name, b.name).unwrap();
        }
    }
    g
}

#[test]
fn spheres_collide_whenever_the_exact_meshes_do() {
    let (bodies, model, _) = model();
    let chain = chain();
    let trimeshes: Vec<TriMesh> = bodies
        .iter()
        .map(|b| {
            let v = b
                .mesh
                .0
                .iter()
                .map(|p| b.pose * p)
                .map(|p| Vector::new(p.x, p.y, p.z))
                .collect();
            TriMesh::new(v, b.mesh.1.clone()).unwrap()
        })
        .collect();
    let options = SphereOptions {
        spheres: Some(model.clone()),
        ..Default::default()
    };
    let (mut exact_hits, mut misses) = (0, 0);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut data = chain.new_data();
    for scene_file in [
        "cage_001.json",
        "bookshelf_small_001.json",
        "table_pick_001.json",
        "box_001.json",
    ] {
        let scene = mbm_scene(scene_file);
        let obstacles = parry_scene(&scene);
        let geometry = world_only_geometry(bodies);
        let mut checker =
            RobotChecker::<SphereChecker>::new(chain.clone(), geometry, scene, options.clone())
                .unwrap();
        for _ in 0..250 {
            let q = random_q(&chain, &mut rng);
            chain.update_frames(&q, &mut data).unwrap();
            let exact = bodies.iter().zip(&trimeshes).any(|(b, mesh)| {
                let pose =
                    parry_pose(&chain.link_pose(chain.link(b.link).unwrap(), &data).unwrap());
                obstacles.iter().any(|(shape, at)| {
                    query::intersection_test(&pose, mesh, at, &**shape)
                        .unwrap()
                        .intersecting
                })
            });
            let spheres = !checker.is_free(&q);
            exact_hits += usize::from(exact);
            misses += usize::from(exact && !spheres);
        }
    }
    assert!(
        exact_hits > 50,
        "the scenes should be cluttered: {exact_hits} hits"
    );
    assert_eq!(misses, 0);
}

/// Volume of a closed mesh (divergence theorem).
fn mesh_volume(mesh: &Mesh) -> f64 {
    mesh.1
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.0[i as usize].coords);
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum::<f64>()
        .abs()
}

#[test]
fn report_figures_recomputed() {
    let dir = fixtures().join("vamp_panda/meshes/collision");
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for file in ["link1.obj", "finger.obj"] {
        let mesh = read_obj(&dir.join(file));
        let shapes = [FitShape::Mesh {
            vertices: &mesh.0,
            triangles: &mesh.1,
            pose: Isometry3::identity(),
        }];
        let fit = fit_spheres(
            &shapes,
            &SphereFitOptions {
                target: SphereFitTarget::Spheres(6),
                ..Default::default()
            },
        )
        .unwrap();
        let r = &fit.report;
        assert_eq!(r.count, fit.spheres.len());
        assert!(r.count <= 6);
        // Volume ratio: Monte Carlo over the spheres' box against the exact mesh volume.
        let (lo, hi) = fit.spheres.iter().fold(
            (
                Vector3::repeat(f64::INFINITY),
                Vector3::repeat(f64::NEG_INFINITY),
            ),
            |(lo, hi), (c, r)| {
                (
                    lo.inf(&(c.coords - Vector3::repeat(*r))),
                    hi.sup(&(c.coords + Vector3::repeat(*r))),
                )
            },
        );
        let n = 200_000;
        let hits = (0..n)
            .filter(|_| {
                let p = Point3::from(Vector3::from_fn(|k, _| rng.random_range(lo[k]..hi[k])));
                inside_any(&p, &fit.spheres)
            })
            .count();
        let union = (hi - lo).product() * hits as f64 / n as f64;
        let ratio = union / mesh_volume(&mesh);
        assert!(
            (ratio - r.volume_ratio).abs() < 0.08 * ratio,
            "{file}: {ratio} vs {}",
            r.volume_ratio
        );
        // Overshoot: the farthest of random points on the spheres from the mesh (parry's
        // distance to the surface, for points outside the mesh's solid).
        let parry_mesh = TriMesh::new(
            mesh.0.iter().map(|p| Vector::new(p.x, p.y, p.z)).collect(),
            mesh.1.clone(),
        )
        .unwrap();
        let solid = parry3d_f64::shape::TriMesh::with_flags(
            mesh.0.iter().map(|p| Vector::new(p.x, p.y, p.z)).collect(),
            mesh.1.clone(),
            parry3d_f64::shape::TriMeshFlags::ORIENTED
                | parry3d_f64::shape::TriMeshFlags::MERGE_DUPLICATE_VERTICES,
        )
        .unwrap();
        let mut worst = 0.0f64;
        for (c, radius) in &fit.spheres {
            for _ in 0..2000 {
                let d = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0f64));
                if d.norm() < 1e-3 {
                    continue;
                }
                let p = c + d.normalize() * *radius;
                let v = Vector::new(p.x, p.y, p.z);
                use parry3d_f64::query::PointQuery;
                if !solid.project_local_point(v, false).is_inside {
                    worst = worst.max(parry_mesh.distance_to_local_point(v, false));
                }
            }
        }
        assert!(
            worst <= r.max_overshoot + 2e-3,
            "{file}: sampled {worst} > reported {}",
            r.max_overshoot
        );
        assert!(
            worst >= r.max_overshoot - 5e-3,
            "{file}: sampled {worst} << reported {}",
            r.max_overshoot
        );
    }
}

/// At a 1 cm overshoot the base's mesh has spheres centred on the one vertex they hold; the
/// fitter still returns positive radii, so the sphere checker takes the fit.
#[test]
fn fitted_radii_are_positive() {
    let mesh = read_obj(&fixtures().join("vamp_panda/meshes/collision/link0.obj"));
    let shapes = [FitShape::Mesh {
        vertices: &mesh.0,
        triangles: &mesh.1,
        pose: Isometry3::identity(),
    }];
    let fit = fit_spheres(
        &shapes,
        &SphereFitOptions {
            target: SphereFitTarget::MaxOvershoot(0.01),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(!fit.spheres.is_empty());
    for (c, r) in &fit.spheres {
        assert!(*r > 0.0, "sphere at {c} has radius {r}");
    }
    for v in &mesh.0 {
        assert!(
            inside_any(v, &fit.spheres),
            "vertex {v} outside the spheres"
        );
    }
}
