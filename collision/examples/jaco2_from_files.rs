//! A Kinova Jaco2 (j2s6s200: continuous joints 1, 4 and 6, a two-finger hand) from its
//! description files (example-robot-data: URDF, COLLADA collision meshes, decimated for the
//! fixture, SRDF), end to end: load, generate the allowed-collision matrix and a sphere
//! model, check, plan with rrt-connect in a joint space whose continuous joints wrap
//! around, and re-check the path on the exact meshes.
//!
//! (The issue asks for a Kinova Gen3; its description package's meshes are not available
//! offline here, so the Jaco2 of example-robot-data stands in: the same loader, continuous
//! joints included.)
//!
//! ```text
//! cargo run --release -p reach-collision --features planning --example jaco2_from_files
//! ```

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use reach_collision::{
    MatrixOptions, PackageMap, ParryChecker, Primitive, RobotModel, RobotSpheres, Scene, Shape,
    SphereChecker, SphereFitOptions, SphereFitTarget, SphereOptions,
};
use reach_kinematics::JointKind;
use reach_planning::{
    DiscreteMotionValidator, JointSpace, Planner, Problem, RrtConnect, Termination,
};
use std::error::Error;
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn main() -> Result<(), Box<dyn Error>> {
    let total = Instant::now();
    let package =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/example-robot-data");
    let kinova = package.join("robots/kinova_description");
    // `package://example-robot-data/...` names this folder.
    let packages = PackageMap::new().with("example-robot-data", &package);

    let start = Instant::now();
    let model = RobotModel::from_urdf_file(
        kinova.join("robots/kinova.urdf"),
        &packages,
        "base",
        "j2s6s200_end_effector",
    )?
    .with_srdf(kinova.join("srdf/kinova.srdf"))?;
    println!(
        "loaded {} joints, {} bodies in {:.1} ms",
        model.chain().dof(),
        model.geometry().bodies().len(),
        ms(start)
    );

    // The matrix as MoveIt's setup assistant makes it (fewer samples than its 10,000 to
    // keep the example short), added to the file's: the package's authors also disabled
    // pairs that touch only at poses they rule out (the generated sphere model, up to a
    // few centimetres larger than the meshes, would otherwise touch there everywhere).
    let start = Instant::now();
    let matrix = MatrixOptions {
        samples: 2000,
        ..Default::default()
    };
    let generated = model.generate_collision_matrix(&matrix)?;
    let listed = |a: &str, b: &str| {
        model
            .srdf()
            .is_some_and(|s| s.disabled_collisions.iter().any(|p| p.names(a, b)))
    };
    let also_in_file = generated
        .iter()
        .filter(|p| listed(&p.link1, &p.link2))
        .count();
    println!(
        "generated matrix: {} disabled pairs ({} of them also in the SRDF) in {:.0} ms",
        generated.len(),
        also_in_file,
        ms(start)
    );
    let mut model = model;
    for pair in &generated {
        if model.geometry().body(&pair.link1).is_some()
            && model.geometry().body(&pair.link2).is_some()
        {
            model.geometry_mut().allow(&pair.link1, &pair.link2)?;
        }
    }
    // The base stands on the table: it never moves, so it is not checked against it.
    model
        .geometry_mut()
        .set_world_check("j2s6s200_link_base", false)?;

    let start = Instant::now();
    let fit = SphereFitOptions {
        target: SphereFitTarget::TotalSpheres(40),
        ..Default::default()
    };
    let (spheres, reports) = RobotSpheres::fit(model.geometry(), &fit)?;
    println!("{} spheres in {:.0} ms", spheres.sphere_count(), ms(start));
    for r in &reports {
        println!(
            "  {:<16} {:>2} spheres, overshoot {:.3} m, volume ratio {:.2}, vertex misses {}",
            r.link, r.count, r.max_overshoot, r.volume_ratio, r.vertex_misses
        );
    }

    // A table top under the base and a post in front of the arm.
    let mut scene = Scene::new();
    // As in the stacking world, the table top has a square hole where the base stands
    // (the spheres of the first moving link reach a little below its mesh).
    for (i, (centre, half)) in [
        ([0.575, 0.0], [0.425, 1.0]),
        ([-0.575, 0.0], [0.425, 1.0]),
        ([0.0, 0.575], [0.15, 0.425]),
        ([0.0, -0.575], [0.15, 0.425]),
    ]
    .into_iter()
    .enumerate()
    {
        let top = Shape::cuboid([half[0], half[1], 0.02])?;
        scene.add(
            &format!("table{i}"),
            Primitive::at(top, [centre[0], centre[1], -0.02]),
        )?;
    }
    scene.add(
        "post",
        Primitive::at(Shape::cuboid([0.05, 0.05, 0.3])?, [0.0, 0.74, 0.3]),
    )?;
    let options = SphereOptions {
        spheres: Some(spheres),
        ..Default::default()
    };
    let mut checker = model.checker::<SphereChecker>(scene.clone(), options)?;
    let mut exact = model.checker::<ParryChecker>(scene, Default::default())?;

    // From the SRDF's "arm_up" pose turned to one side of the post to the other side
    // (joint 3 at -pi/2 is 3 pi/2 within its limits): the straight line sweeps through it.
    let a = [0.9, 2.618, 4.712, std::f64::consts::PI, 2.618, 0.0];
    let b = [-0.9, 2.618, 4.712, std::f64::consts::PI, 2.618, 0.0];
    for (name, q) in [("start", &a), ("goal", &b)] {
        if !checker.is_free(q) || !exact.is_free(q) {
            return Err(format!("the {name} state is in collision").into());
        }
    }
    println!("straight line free: {}", checker.edge_is_free(&a, &b, 200));

    let start = Instant::now();
    let chain = model.chain();
    let continuous: Vec<bool> = chain
        .joints()
        .iter()
        .map(|j| j.kind() == JointKind::Continuous)
        .collect();
    // Continuous joints have no bounds in the chain; the space samples them in [-pi, pi].
    let bound = |v: &[f64], pi: f64| -> Vec<f64> {
        v.iter()
            .map(|x| if x.is_finite() { *x } else { pi })
            .collect()
    };
    let space = JointSpace::new(
        bound(chain.lower_limits(), -std::f64::consts::PI),
        bound(chain.upper_limits(), std::f64::consts::PI),
    )?
    .with_continuous(continuous)?;
    let problem = Problem::new(space, a.to_vec(), b.to_vec())?;
    let mut planner =
        RrtConnect::default().with_motion_validator(DiscreteMotionValidator::new(1.0 / 32.0)?);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let path = planner.solve(
        &problem,
        &mut checker,
        &mut rng,
        &mut Termination::time(Duration::from_secs(2)),
    )?;
    println!("planned {} waypoints in {:.1} ms", path.len(), ms(start));

    // Every edge again on the exact meshes, 5 mrad apart.
    for (p, q) in path.segments() {
        let len = p
            .iter()
            .zip(q)
            .map(|(x, y)| (x - y).powi(2))
            .sum::<f64>()
            .sqrt();
        if !exact.edge_is_free(p, q, (len / 0.005).ceil() as usize) {
            return Err("an edge of the path hits the meshes".into());
        }
    }
    println!("path re-checked on the meshes; total {:.0} ms", ms(total));
    Ok(())
}

fn ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}
