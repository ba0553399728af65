//! Scratch exploration of the solvers.
use rand::{RngExt, SeedableRng};
use reach_ik::*;
use reach_kinematics::robots;
use std::time::Instant;

fn run(
    name: &str,
    solver: &mut dyn IkSolver,
    targets: &[nalgebra::Isometry3<f64>],
    seeds: &[Vec<f64>],
) {
    let chain = solver.chain().clone();
    let mut data = chain.new_data();
    let mut q = vec![0.0; 7];
    let mut times = vec![];
    let mut ok = 0;
    let mut its = 0;
    let mut slow = 0;
    let _ = slow;
    for (t, s) in targets.iter().zip(seeds) {
        let t0 = Instant::now();
        let r = solver.solve(t, s, &mut q);
        let dt = t0.elapsed().as_secs_f64() * 1e6;
        times.push(dt);
        if let Ok(r) = r {
            let p = chain.forward_kinematics(&q, &mut data).unwrap();
            let (d, a) = distance_and_angle(&p, t);
            if d <= 1e-5 && a <= 1e-5 && chain.within_limits(&q) {
                ok += 1;
                its += r.iterations;
                if dt > 5000.0 {
                    slow += 1;
                }
            }
        }
    }
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    times.sort_by(f64::total_cmp);
    let n = times.len();
    println!(
        "{name:>24}: success {:.4} mean {:.2} us p50 {:.2} p95 {:.2} max {:.1} it {:.1}",
        ok as f64 / n as f64,
        mean,
        times[n / 2],
        times[n * 95 / 100],
        times[n - 1],
        its as f64 / ok.max(1) as f64
    );
}

fn main() {
    let chain = std::sync::Arc::new(robots::panda());
    let mut data = chain.new_data();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let (lo, hi) = (chain.lower_limits().to_vec(), chain.upper_limits().to_vec());
    let n: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(10000);
    let mut targets = vec![];
    let mut random_seeds = vec![];
    for _ in 0..n {
        let q: Vec<f64> = (0..7).map(|i| rng.random_range(lo[i]..hi[i])).collect();
        targets.push(chain.forward_kinematics(&q, &mut data).unwrap());
        random_seeds.push(
            (0..7)
                .map(|i| rng.random_range(lo[i]..hi[i]))
                .collect::<Vec<f64>>(),
        );
    }
    let mid = vec![chain.mid_limits(); n];
    let which = std::env::args().nth(2).unwrap_or_default();
    if which.is_empty() || which.contains('p') {
        run(
            "panda mid",
            &mut PandaSolver::new(chain.clone()).unwrap(),
            &targets,
            &mid,
        );
        run(
            "panda random",
            &mut PandaSolver::new(chain.clone()).unwrap(),
            &targets,
            &random_seeds,
        );
        run(
            "analytic mid",
            &mut PandaIk::new(chain.clone()).unwrap(),
            &targets,
            &mid,
        );
    }
    if which.contains('t') {
        for (margin, gain, ed) in [
            (0.0, 0.0, 0.1),
            (0.0, 0.0, 0.2),
            (0.0, 0.0, 0.5),
            (0.05, 0.02, 0.3),
        ] {
            let o = LmOptions {
                limit_margin: margin,
                limit_gain: gain,
                error_damping: ed,
                ..Default::default()
            };
            run(
                &format!("lm margin {margin} {gain} {ed}"),
                &mut LevenbergMarquardt::with_options(chain.clone(), o).unwrap(),
                &targets,
                &mid,
            );
            run(
                &format!("lm+r margin {margin} {gain} {ed}"),
                &mut Restarts::new(
                    LevenbergMarquardt::with_options(chain.clone(), o).unwrap(),
                    Default::default(),
                )
                .unwrap(),
                &targets,
                &random_seeds,
            );
        }
        for w in [0.3, 3.0] {
            let o = LmOptions {
                rotation_weight: w,
                ..Default::default()
            };
            run(
                &format!("lm weight {w}"),
                &mut LevenbergMarquardt::with_options(chain.clone(), o).unwrap(),
                &targets,
                &mid,
            );
        }
    }
    if which.is_empty() || which.contains('l') {
        run(
            "lm mid",
            &mut LevenbergMarquardt::new(chain.clone()),
            &targets,
            &mid,
        );
        run(
            "lm restarts mid",
            &mut Restarts::new(LevenbergMarquardt::new(chain.clone()), Default::default()).unwrap(),
            &targets,
            &mid,
        );
    }
    if which.contains('m') {
        let q = chain.mid_limits();
        let mut d = chain.new_data();
        let t0 = Instant::now();
        for _ in 0..1_000_000 {
            chain
                .update_frames(std::hint::black_box(&q), &mut d)
                .unwrap();
        }
        println!("update_frames {:.1} ns", t0.elapsed().as_secs_f64() * 1e3);
        let mut j = nalgebra::Matrix6xX::zeros(7);
        let tp = nalgebra::Point3::from(chain.tool().translation.vector);
        let t0 = Instant::now();
        for _ in 0..1_000_000 {
            chain
                .point_jacobian_into(std::hint::black_box(&d), 7, &tp, &mut j)
                .unwrap();
        }
        println!("point_jacobian {:.1} ns", t0.elapsed().as_secs_f64() * 1e3);
        let target = nalgebra::IsometryMatrix3::identity();
        let t0 = Instant::now();
        for _ in 0..1_000_000 {
            std::hint::black_box(pose_error(std::hint::black_box(d.tool_pose()), &target));
        }
        println!("pose_error {:.1} ns", t0.elapsed().as_secs_f64() * 1e3);
    }
    if which.contains('g') {
        run(
            "gd mid",
            &mut GradientDescent::new(chain.clone()),
            &targets,
            &mid,
        );
    }
}
