//! The TRAC-IK protocol on the Franka Panda: N targets from uniformly random in-limit
//! configurations (fixed RNG seed), each solved from the mid-limits configuration and again
//! from a random in-limit seed; a success is a configuration within the limits whose tool is
//! within 1e-5 m and 1e-5 rad of the target, found within 5 ms. Times include failures.
//!
//! ```text
//! cargo run --release --manifest-path benches/Cargo.toml -p reach-bench-ik --bin ik_benchmark -- [--targets N] [--json] [--only NAME,..]
//! ```

use nalgebra::Isometry3;
use reach_bench_ik::{
    BUDGET, Summary, TOLERANCE_M, TOLERANCE_RAD, check, k_panda, poses, random_configurations,
    summarise, to_k,
};
use reach_ik::{
    GradientDescent, IkSolver, LevenbergMarquardt, PandaIk, RestartOptions, Restarts,
    default_solver,
};
use reach_kinematics::{Chain, robots};
use std::sync::Arc;
use std::time::Instant;

/// Solves a target from a seed, leaving the answer in the output buffer.
type SolveFn = Box<dyn FnMut(&Isometry3<f64>, &[f64; 7], &mut [f64; 7])>;

/// One solver under test: a name as in the JSON, its settings, and a closure that solves a
/// target from a seed and leaves its answer in the output buffer.
struct Contender {
    name: &'static str,
    settings: String,
    solve: SolveFn,
}

fn reach_solver(name: &'static str, settings: &str, mut solver: Box<dyn IkSolver>) -> Contender {
    Contender {
        name,
        settings: settings.to_owned(),
        solve: Box::new(move |target, seed, out| {
            // A failure leaves the best configuration in `out`; the check decides.
            let _ = solver.solve(target, seed, out);
        }),
    }
}

fn k_solver(settings: String, solver: k::JacobianIkSolver<f64>) -> Contender {
    let arm = k_panda();
    Contender {
        name: "k",
        settings,
        solve: Box::new(move |target, seed, out| {
            use k::InverseKinematicsSolver;
            arm.set_joint_positions_clamped(seed);
            let _ = solver.solve(&arm, &to_k(target));
            let q = arm.joint_positions();
            out.copy_from_slice(&q[..7]);
        }),
    }
}

fn contenders(chain: &Arc<Chain>) -> Vec<Contender> {
    let tolerance = (TOLERANCE_M, TOLERANCE_RAD);
    vec![
        reach_solver(
            "reach",
            "default_solver (closed form + LM + restarts)",
            default_solver(chain.clone()),
        ),
        reach_solver(
            "reach-numeric",
            "Restarts<LevenbergMarquardt>, what default_solver gives a chain that is no Panda",
            Box::new(
                Restarts::new(
                    LevenbergMarquardt::new(chain.clone()),
                    RestartOptions::default(),
                )
                .expect("valid options"),
            ),
        ),
        reach_solver(
            "panda-analytic",
            "PandaIk, q7 sweep at 0.05 rad",
            Box::new(PandaIk::new(chain.clone()).expect("a Panda")),
        ),
        reach_solver(
            "seed-gradient-descent",
            "GradientDescent defaults (500 iterations)",
            Box::new(GradientDescent::new(chain.clone())),
        ),
        k_solver(
            "JacobianIkSolver::default() (1e-3 m, 5e-3 rad, 10 iterations)".into(),
            k::JacobianIkSolver::default(),
        ),
        k_solver(
            "default tolerance, 100 iterations".into(),
            k::JacobianIkSolver::new(0.001, 0.005, 0.5, 100),
        ),
        k_solver(
            format!(
                "tolerance {:e} m / {:e} rad, 100 iterations",
                tolerance.0, tolerance.1
            ),
            k::JacobianIkSolver::new(tolerance.0, tolerance.1, 0.5, 100),
        ),
    ]
}

fn run(
    contender: &mut Contender,
    chain: &Chain,
    targets: &[Isometry3<f64>],
    seeds: &[[f64; 7]],
) -> Summary {
    let mut data = chain.new_data();
    let mut out = [0.0; 7];
    // Warm caches and branch predictors on a few targets first.
    for (target, seed) in targets.iter().zip(seeds).take(50) {
        (contender.solve)(target, seed, &mut out);
    }
    let (mut times, mut successes, mut worst) = (Vec::with_capacity(targets.len()), 0, 0.0f64);
    for (target, seed) in targets.iter().zip(seeds) {
        let start = Instant::now();
        (contender.solve)(target, seed, &mut out);
        let elapsed = start.elapsed();
        times.push(elapsed.as_secs_f64() * 1e6);
        let (ok, position_error) = check(chain, &mut data, &out, target);
        worst = worst.max(position_error);
        if ok && elapsed <= BUDGET {
            successes += 1;
        }
    }
    summarise(times, successes, worst)
}

struct Args {
    targets: usize,
    json: bool,
    only: Option<Vec<String>>,
}

fn parse_args() -> Result<Args, String> {
    let mut args = Args {
        targets: 10_000,
        json: false,
        only: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(arg) = it.next() {
        match arg.as_str() {
            "--json" => args.json = true,
            "--targets" => {
                let v = it.next().ok_or("--targets needs a number")?;
                args.targets = v
                    .parse()
                    .map_err(|_| format!("--targets: `{v}` is not a count"))?;
            }
            "--only" => {
                let v = it
                    .next()
                    .ok_or("--only needs a comma-separated list of names")?;
                args.only = Some(v.split(',').map(str::to_owned).collect());
            }
            other => {
                return Err(format!(
                    "unknown argument `{other}` (use --targets N, --json, --only NAME,..)"
                ));
            }
        }
    }
    if args.targets == 0 {
        return Err("--targets must be at least 1".into());
    }
    Ok(args)
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("ik_benchmark: {e}");
            std::process::exit(2);
        }
    };
    let chain = Arc::new(robots::panda());
    let targets = poses(&chain, &random_configurations(args.targets, 42));
    let seed_sets = [
        (
            "mid-limits",
            vec![<[f64; 7]>::try_from(chain.mid_limits()).expect("7 joints"); args.targets],
        ),
        ("random", random_configurations(args.targets, 4242)),
    ];
    let mut rows = Vec::new();
    for mut contender in contenders(&chain) {
        if args
            .only
            .as_ref()
            .is_some_and(|o| !o.iter().any(|n| n == contender.name))
        {
            continue;
        }
        for (seed_name, seeds) in &seed_sets {
            let summary = run(&mut contender, &chain, &targets, seeds);
            if !args.json {
                print_row(contender.name, &contender.settings, seed_name, &summary);
            }
            rows.push((
                contender.name,
                contender.settings.clone(),
                *seed_name,
                summary,
            ));
        }
    }
    if args.json {
        print_json(args.targets, &rows);
    }
}

fn print_row(name: &str, settings: &str, seed: &str, s: &Summary) {
    println!(
        "{name:<22} {seed:<10} success {:>8.4} %  mean {:>9.2} us  median {:>9.2} us  p95 {:>9.2} us  max err {:>9.2e} m  ({settings})",
        100.0 * s.success_rate,
        s.mean_us,
        s.median_us,
        s.p95_us,
        s.max_position_error_m
    );
}

fn print_json(targets: usize, rows: &[(&str, String, &str, Summary)]) {
    let solvers: Vec<_> = rows
        .iter()
        .map(|(name, settings, seed, s)| {
            serde_json::json!({
                "name": name,
                "settings": settings,
                "seed": seed,
                "success_rate": s.success_rate,
                "mean_us": s.mean_us,
                "median_us": s.median_us,
                "p95_us": s.p95_us,
                "max_position_error_m": s.max_position_error_m,
            })
        })
        .collect();
    let report = serde_json::json!({
        "targets": targets,
        "tolerance_m": TOLERANCE_M,
        "tolerance_rad": TOLERANCE_RAD,
        "budget_ms": BUDGET.as_secs_f64() * 1e3,
        "solvers": solvers,
    });
    println!("{report}");
}
