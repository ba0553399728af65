//! Times the planners on the shared stacking queries with a crude sphere model of the
//! Panda written here (spheres along the DH links, no fingers detail), to see where the
//! time goes before the collision crate's checker exists:
//!
//! ```text
//! cargo run --release -p reach-planning --example stacking_timing -- ../shared/planning/stacking_queries.json [seeds]
//! ```
//!
//! It prints, per planner, the success rate, the median and 95th percentile of the whole
//! `solve` call, the median number of validity checks, and the planner's own time (solve
//! time minus time inside the checker), so the figures can be projected onto any checker
//! cost. The robot model is NOT reach's collision model; benchmarks belong in `benches/`.

use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use reach_planning::{
    BiRrt, Hybrid, JointSpace, LinearPlanner, Planner, PotentialField, PotentialFieldOptions,
    Problem, Rrt, RrtConnect, Termination, Trajectory, panda,
};
use serde_json::Value;

#[derive(Debug, Clone, Copy)]
enum Shape {
    Box { c: [f64; 3], h: [f64; 3] },
    Cylinder { c: [f64; 3], r: f64, half: f64 },
}

impl Shape {
    fn distance(&self, p: [f64; 3]) -> f64 {
        match *self {
            Shape::Box { c, h } => {
                let mut outside = 0.0;
                let mut inside = f64::NEG_INFINITY;
                for k in 0..3 {
                    let d = (p[k] - c[k]).abs() - h[k];
                    outside += d.max(0.0).powi(2);
                    inside = inside.max(d);
                }
                if outside > 0.0 {
                    outside.sqrt()
                } else {
                    inside
                }
            }
            Shape::Cylinder { c, r, half } => {
                let radial = ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt() - r;
                let axial = (p[2] - c[2]).abs() - half;
                let (a, b) = (radial.max(0.0), axial.max(0.0));
                if a > 0.0 || b > 0.0 {
                    (a * a + b * b).sqrt()
                } else {
                    radial.max(axial)
                }
            }
        }
    }
}

/// Standard DH rows (a, alpha, d) of the Panda, theta offset -pi/4 on the last.
const DH: [(f64, f64, f64); 7] = [
    (0.0, -std::f64::consts::FRAC_PI_2, 0.333),
    (0.0, std::f64::consts::FRAC_PI_2, 0.0),
    (0.0825, std::f64::consts::FRAC_PI_2, 0.316),
    (-0.0825, -std::f64::consts::FRAC_PI_2, 0.0),
    (0.0, std::f64::consts::FRAC_PI_2, 0.384),
    (0.088, std::f64::consts::FRAC_PI_2, 0.0),
    (0.0, 0.0, 0.210),
];

/// Sphere centres (in frame i's coordinates) and radii, frame 0 = base.
const SPHERES: [(usize, [f64; 3], f64); 17] = [
    (0, [0.0, 0.0, 0.15], 0.08),
    (0, [0.0, 0.0, 0.27], 0.08),
    (1, [0.0, 0.0, 0.0], 0.08),
    (2, [0.0, -0.1, 0.0], 0.07),
    (2, [0.0, -0.2, 0.0], 0.07),
    (3, [0.0, 0.0, 0.0], 0.07),
    (4, [0.0, 0.0, -0.25], 0.06),
    (4, [0.0, 0.0, -0.15], 0.06),
    (4, [0.0, 0.0, 0.0], 0.07),
    (5, [0.0, 0.0, 0.0], 0.07),
    (5, [0.0, 0.0, 0.08], 0.05),
    (6, [0.0, 0.0, 0.0], 0.06),
    (7, [0.0, 0.0, -0.11], 0.06),
    // Hand and fingers (frame 7 is the tool point, z along the approach).
    (7, [0.0, 0.0, -0.06], 0.05),
    (7, [0.0, 0.06, -0.07], 0.03),
    (7, [0.0, -0.06, -0.07], 0.03),
    (7, [0.0, 0.0, -0.02], 0.02),
];

struct Robot {
    obstacles: Vec<Shape>,
    padding: f64,
}

impl Robot {
    fn clearance(&self, q: &[f64]) -> f64 {
        let mut r = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut t = [0.0; 3];
        let mut best = f64::INFINITY;
        let mut frame = 0;
        for &(f, local, radius) in &SPHERES {
            while frame < f {
                let (a, alpha, d) = DH[frame];
                let theta = q[frame]
                    - if frame == 6 {
                        std::f64::consts::FRAC_PI_4
                    } else {
                        0.0
                    };
                (r, t) = dh_step(r, t, a, alpha, d, theta);
                frame += 1;
            }
            let p = [
                t[0] + r[0][0] * local[0] + r[0][1] * local[1] + r[0][2] * local[2],
                t[1] + r[1][0] * local[0] + r[1][1] * local[1] + r[1][2] * local[2],
                t[2] + r[2][0] * local[0] + r[2][1] * local[1] + r[2][2] * local[2],
            ];
            for o in &self.obstacles {
                best = best.min(o.distance(p) - radius);
            }
        }
        best
    }

    fn valid(&self, q: &[f64]) -> bool {
        self.clearance(q) > self.padding
    }
}

fn dh_step(
    r: [[f64; 3]; 3],
    t: [f64; 3],
    a: f64,
    alpha: f64,
    d: f64,
    theta: f64,
) -> ([[f64; 3]; 3], [f64; 3]) {
    let (st, ct) = theta.sin_cos();
    let (sa, ca) = alpha.sin_cos();
    // Local transform Rz(theta) Tz(d) Tx(a) Rx(alpha).
    let l = [
        [ct, -st * ca, st * sa],
        [st, ct * ca, -ct * sa],
        [0.0, sa, ca],
    ];
    let lt = [a * ct, a * st, d];
    let mut nr = [[0.0; 3]; 3];
    let mut nt = t;
    for i in 0..3 {
        for j in 0..3 {
            nr[i][j] = (0..3).map(|k| r[i][k] * l[k][j]).sum();
        }
        nt[i] += (0..3).map(|k| r[i][k] * lt[k]).sum::<f64>();
    }
    (nr, nt)
}

fn vec3(v: &Value) -> [f64; 3] {
    let a: Vec<f64> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    [a[0], a[1], a[2]]
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

struct Query {
    name: String,
    hard: bool,
    start: Vec<f64>,
    goal: Vec<f64>,
    robot: Robot,
}

fn load(path: &str, padding: f64) -> Vec<Query> {
    let text = std::fs::read_to_string(path).expect("read the queries file");
    let doc: Value = serde_json::from_str(&text).expect("parse the queries file");
    let objects = doc["scene"]["objects"].as_array().unwrap();
    let shape = |o: &Value| match o["type"].as_str().unwrap() {
        "box" => Shape::Box {
            c: vec3(&o["center"]),
            h: vec3(&o["half_extents"]),
        },
        _ => Shape::Cylinder {
            c: vec3(&o["center"]),
            r: o["radius"].as_f64().unwrap(),
            half: o["length"].as_f64().unwrap() / 2.0,
        },
    };
    doc["queries"]
        .as_array()
        .unwrap()
        .iter()
        .map(|q| {
            let ignore: Vec<&str> = q["ignore_objects"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| s.as_str().unwrap())
                .collect();
            let obstacles = objects
                .iter()
                .filter(|o| !ignore.contains(&o["name"].as_str().unwrap()))
                .map(shape)
                .collect();
            Query {
                name: q["name"].as_str().unwrap().to_string(),
                hard: q["hard"].as_bool().unwrap(),
                start: floats(&q["start"]),
                goal: floats(&q["goal"]),
                robot: Robot { obstacles, padding },
            }
        })
        .collect()
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * p).round() as usize]
}

fn planners<'a>(robot: &'a Robot) -> Vec<Box<dyn Planner + 'a>> {
    let apf = PotentialFieldOptions {
        influence: 0.05,
        repulsive_gain: 0.001,
        ..Default::default()
    };
    vec![
        Box::new(LinearPlanner::new()),
        Box::new(Rrt::default()),
        Box::new(BiRrt::default()),
        Box::new(RrtConnect::default()),
        Box::new(PotentialField::new(apf, |q: &[f64]| robot.clearance(q)).unwrap()),
        Box::new(Hybrid::default()),
    ]
}

fn main() {
    let mut args = std::env::args().skip(1);
    let file = args
        .next()
        .unwrap_or_else(|| "../shared/planning/stacking_queries.json".into());
    let seeds: u64 = args.next().map(|s| s.parse().unwrap()).unwrap_or(100);
    let padding: f64 = args.next().map(|s| s.parse().unwrap()).unwrap_or(0.0);
    let verbose = args.next().is_some();
    let queries = load(&file, padding);
    let space = JointSpace::panda();

    // Cost of one check.
    let q0 = &queries[0];
    let t0 = Instant::now();
    let mut n = 0;
    for k in 0..20_000 {
        let mut q = q0.start.clone();
        q[0] += (k as f64) * 1e-5;
        n += q0.robot.valid(&q) as usize;
    }
    let check_ns = t0.elapsed().as_nanos() as f64 / 20_000.0;
    println!("crude sphere checker: {check_ns:.0} ns per state ({n} valid)");
    for q in &queries {
        println!(
            "  {:<34} hard={} start valid={} goal valid={}",
            q.name,
            q.hard,
            q.robot.valid(&q.start),
            q.robot.valid(&q.goal)
        );
    }

    let names: Vec<&str> = planners(&queries[0].robot)
        .iter()
        .map(|p| p.name())
        .collect();
    println!(
        "\n{:<12} {:>7} {:>9} {:>9} {:>9} {:>8} {:>9} {:>11} {:>11} {:>8} {:>8}",
        "planner",
        "success",
        "med ms",
        "p95 ms",
        "hard ms",
        "checks",
        "own us",
        "@150ns med",
        "@150ns hard",
        "exec s",
        "len"
    );
    for (index, name) in names.iter().enumerate() {
        let mut rows: Vec<[f64; 6]> = Vec::new(); // ms, hard, checks, own us, exec s, len
        let mut ok = 0;
        for q in &queries {
            let problem = Problem::new(space.clone(), q.start.clone(), q.goal.clone()).unwrap();
            let mut planner = planners(&q.robot).remove(index);
            let mut per_query = Vec::new();
            for seed in 0..seeds {
                // Pass 1, timed: the real checker, recording its answers.
                let mut answers = Vec::new();
                let mut validity = |x: &[f64]| {
                    let v = q.robot.valid(x);
                    answers.push(v);
                    v
                };
                let mut stop = Termination::time(Duration::from_secs(2));
                let t = Instant::now();
                let result = planner.solve(
                    &problem,
                    &mut validity,
                    &mut ChaCha8Rng::seed_from_u64(seed),
                    &mut stop,
                );
                let ms = t.elapsed().as_secs_f64() * 1e3;
                // Pass 2: replay the answers (about 1 ns a call), which isolates the
                // planner's own time; the search is identical given identical answers.
                let reps = 5;
                let t = Instant::now();
                for _ in 0..reps {
                    let mut i = 0;
                    let mut replay = |_: &[f64]| {
                        i += 1;
                        answers.get(i - 1).copied().unwrap_or(false)
                    };
                    let mut stop = Termination::time(Duration::from_secs(2));
                    let _ = planner.solve(
                        &problem,
                        &mut replay,
                        &mut ChaCha8Rng::seed_from_u64(seed),
                        &mut stop,
                    );
                }
                let own_us = t.elapsed().as_secs_f64() * 1e6 / reps as f64;
                let (exec, len) = match &result {
                    Ok(path) => {
                        ok += 1;
                        let traj =
                            Trajectory::new(path, &panda::MAX_VELOCITY, &panda::MAX_ACCELERATION)
                                .unwrap();
                        (traj.duration(), path.length())
                    }
                    Err(_) => (f64::NAN, f64::NAN),
                };
                let row = [
                    ms,
                    q.hard as u8 as f64,
                    answers.len() as f64,
                    own_us,
                    exec,
                    len,
                ];
                per_query.push(row);
                rows.push(row);
            }
            if verbose {
                let col = |k: usize| {
                    percentile(&mut per_query.iter().map(|r| r[k]).collect::<Vec<_>>(), 0.5)
                };
                println!(
                    "    {:<34} ms {:>8.4} checks {:>6.0} own us {:>7.2}",
                    q.name,
                    col(0),
                    col(2),
                    col(3)
                );
            }
        }
        let col = |k: usize, hard_only: bool| -> Vec<f64> {
            rows.iter()
                .filter(|r| !hard_only || r[1] > 0.5)
                .map(|r| r[k])
                .filter(|x| x.is_finite())
                .collect()
        };
        let projected = |hard_only: bool| -> f64 {
            let mut v: Vec<f64> = rows
                .iter()
                .filter(|r| !hard_only || r[1] > 0.5)
                .map(|r| r[3] * 1e-3 + r[2] * 150e-6)
                .collect();
            percentile(&mut v, 0.5)
        };
        let total = queries.len() as f64 * seeds as f64;
        println!(
            "{:<12} {:>6.1}% {:>9.4} {:>9.4} {:>9.4} {:>8.0} {:>9.2} {:>11.4} {:>11.4} {:>8.3} {:>8.3}",
            name,
            100.0 * ok as f64 / total,
            percentile(&mut col(0, false), 0.5),
            percentile(&mut col(0, false), 0.95),
            percentile(&mut col(0, true), 0.5),
            percentile(&mut col(2, false), 0.5),
            percentile(&mut col(3, false), 0.5),
            projected(false),
            projected(true),
            percentile(&mut col(4, false), 0.5),
            percentile(&mut col(5, false), 0.5),
        );
    }
}
