//! Worlds, planners and an independent path checker shared by the integration tests.
#![allow(dead_code, unreachable_pub)]

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use reach_kinematics::robots::{PANDA_LOWER, PANDA_UPPER};
use reach_planning::{
    BiRrt, Hybrid, JointSpace, LineBias, LinearPlanner, Path, Planner, PotentialField,
    PotentialFieldOptions, Problem, Rrt, RrtConnect, RrtConnectOptions, Termination,
};

/// The resolution of the independent re-check (radians).
pub const RECHECK: f64 = 0.005;
/// The planners' default edge resolution.
pub const PLANNER_RESOLUTION: f64 = 1.0 / 32.0;

/// The Panda's joint box, from reach-kinematics' limits.
pub fn panda_space() -> JointSpace {
    JointSpace::new(PANDA_LOWER.to_vec(), PANDA_UPPER.to_vec()).unwrap()
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Axis-aligned boxes in joint space. Planners see the boxes grown by `pad`; the
/// re-check sees them as they are. A segment whose checked states (at most one
/// resolution apart) all clear the grown boxes then clears the true boxes everywhere.
#[derive(Debug, Clone)]
pub struct BoxWorld {
    pub space: JointSpace,
    pub boxes: Vec<(Vec<f64>, Vec<f64>)>,
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
}

pub const JOINT_PAD: f64 = PLANNER_RESOLUTION * 1.01;

impl BoxWorld {
    pub fn blocked(&self, q: &[f64], pad: f64) -> bool {
        self.boxes.iter().any(|(lo, hi)| {
            q.iter()
                .zip(lo)
                .zip(hi)
                .all(|((&x, &l), &h)| x > l - pad && x < h + pad)
        })
    }

    /// Euclidean distance from `q` to the nearest box (0 inside one).
    pub fn clearance(&self, q: &[f64]) -> f64 {
        self.boxes
            .iter()
            .map(|(lo, hi)| {
                q.iter()
                    .zip(lo)
                    .zip(hi)
                    .map(|((&x, &l), &h)| {
                        let d = (l - x).max(x - h).max(0.0);
                        d * d
                    })
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    }

    pub fn problem(&self) -> Problem {
        Problem::new(self.space.clone(), self.start.clone(), self.goal.clone()).unwrap()
    }
}

fn full(dof: usize) -> (Vec<f64>, Vec<f64>) {
    (vec![-10.0; dof], vec![10.0; dof])
}

/// A 2-D S-shaped maze in [-3, 3]^2: two walls with gaps at opposite ends.
pub fn maze() -> BoxWorld {
    BoxWorld {
        space: JointSpace::new(vec![-3.0; 2], vec![3.0; 2]).unwrap(),
        boxes: vec![
            (vec![-1.1, -3.5], vec![-0.9, 2.0]),
            (vec![0.9, -2.0], vec![1.1, 3.5]),
            // A block in the middle corridor so the way down is not one straight line.
            (vec![-0.5, -0.3], vec![0.5, 0.3]),
        ],
        start: vec![-2.5, -2.5],
        goal: vec![2.5, 2.5],
    }
}

/// A 7-D door in the Panda's joint box: joint 1 must cross a slab around 0, which is
/// open only where joint 2 is raised above 0.8 and joint 3 is below -0.5.
pub fn door7() -> BoxWorld {
    let mut below = full(7);
    below.0[0] = -0.25;
    below.1[0] = 0.25;
    below.1[1] = 0.8;
    let mut beside = full(7);
    beside.0[0] = -0.25;
    beside.1[0] = 0.25;
    beside.0[1] = 0.8;
    beside.0[2] = -0.5;
    BoxWorld {
        space: panda_space(),
        boxes: vec![below, beside],
        start: vec![-1.2, 0.0, 0.0, -1.8, 0.0, 1.8, 0.0],
        goal: vec![1.2, 0.0, 0.0, -1.8, 0.0, 1.8, 0.0],
    }
}

/// The goal of the maze boxed in on every side: no path exists.
pub fn enclosed_goal() -> BoxWorld {
    let mut world = maze();
    let (g, w, t) = (2.5, 0.3, 0.05);
    world.boxes = vec![
        (vec![g - w, g - w], vec![g + w, g - w + t]),
        (vec![g - w, g + w - t], vec![g + w, g + w]),
        (vec![g - w, g - w], vec![g - w + t, g + w]),
        (vec![g + w - t, g - w], vec![g + w, g + w]),
    ];
    world
}

/// A planar arm of seven 0.15 m links on revolute joints, among circles.
#[derive(Debug, Clone)]
pub struct PlanarArm {
    pub space: JointSpace,
    pub circles: Vec<[f64; 3]>,
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
}

pub const LINK: f64 = 0.15;
/// A joint-space step `d` moves any point of the arm by at most `L d`, with
/// `L = LINK * sqrt(1^2 + ... + 7^2)` = 1.775 m/rad: pad by one resolution's worth.
pub const ARM_PAD: f64 = 1.775 * PLANNER_RESOLUTION * 1.01;

impl PlanarArm {
    pub fn new() -> Self {
        Self {
            space: JointSpace::new(vec![-2.9; 7], vec![2.9; 7]).unwrap(),
            circles: vec![[0.0, 0.85, 0.12], [0.55, 0.55, 0.1], [-0.6, 0.45, 0.1]],
            start: vec![0.2, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0],
            goal: vec![2.9, -0.1, 0.0, 0.0, 0.0, 0.0, 0.0],
        }
    }

    /// Smallest clearance between a link and a circle (negative when they overlap).
    pub fn clearance(&self, q: &[f64]) -> f64 {
        let (mut x, mut y, mut angle) = (0.0_f64, 0.0_f64, 0.0_f64);
        let mut best = f64::INFINITY;
        for &qi in q {
            angle += qi;
            let (nx, ny) = (x + LINK * angle.cos(), y + LINK * angle.sin());
            for &[cx, cy, r] in &self.circles {
                best = best.min(segment_point_distance([x, y], [nx, ny], [cx, cy]) - r);
            }
            (x, y) = (nx, ny);
        }
        best
    }

    pub fn valid(&self, q: &[f64], pad: f64) -> bool {
        self.clearance(q) > pad
    }

    pub fn problem(&self) -> Problem {
        Problem::new(self.space.clone(), self.start.clone(), self.goal.clone()).unwrap()
    }
}

fn segment_point_distance(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    let (abx, aby) = (b[0] - a[0], b[1] - a[1]);
    let t = (((p[0] - a[0]) * abx + (p[1] - a[1]) * aby) / (abx * abx + aby * aby)).clamp(0.0, 1.0);
    ((a[0] + t * abx - p[0]).powi(2) + (a[1] + t * aby - p[1]).powi(2)).sqrt()
}

/// Checks a planned path independently of the planner: it starts at `start`, ends at
/// `goal`, every waypoint is inside the bounds, and every edge is valid at `RECHECK`
/// resolution under `valid` (which should be the unpadded obstacle test).
pub fn recheck(
    path: &Path,
    space: &JointSpace,
    start: &[f64],
    goal: &[f64],
    mut valid: impl FnMut(&[f64]) -> bool,
) -> Result<(), String> {
    if path.first() != Some(start) {
        return Err(format!("path starts at {:?}, not {start:?}", path.first()));
    }
    if path.last() != Some(goal) {
        return Err(format!("path ends at {:?}, not {goal:?}", path.last()));
    }
    for (i, w) in path.waypoints().enumerate() {
        space
            .check_state("waypoint", w)
            .map_err(|e| format!("waypoint {i}: {e}"))?;
    }
    let mut q = vec![0.0; path.dof()];
    for (i, (a, b)) in path.segments().enumerate() {
        let len: f64 = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt();
        let n = (len / RECHECK).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            for ((o, x), y) in q.iter_mut().zip(a).zip(b) {
                *o = x + t * (y - x);
            }
            if !valid(&q) {
                return Err(format!("edge {i} invalid at t = {t}: {q:?}"));
            }
        }
    }
    Ok(())
}

/// Every sampling-based planner of the crate with default options (APF has its own
/// worlds, since it needs a clearance callback).
pub fn tree_planners() -> Vec<Box<dyn Planner>> {
    vec![
        Box::new(Rrt::default()),
        Box::new(BiRrt::default()),
        Box::new(RrtConnect::default()),
        // Samples near the start-goal line (the MBM benchmark's planner).
        Box::new(
            RrtConnect::new(RrtConnectOptions {
                line_bias: Some(LineBias::default()),
                ..Default::default()
            })
            .expect("valid options"),
        ),
        Box::new(Hybrid::default()),
    ]
}

/// All planners, the potential field repelled by `clearance`.
pub fn all_planners<'a>(
    clearance: impl FnMut(&[f64]) -> f64 + 'a,
    apf: PotentialFieldOptions,
) -> Vec<Box<dyn Planner + 'a>> {
    let mut planners: Vec<Box<dyn Planner + 'a>> = vec![Box::new(LinearPlanner::new())];
    planners.extend(
        tree_planners()
            .into_iter()
            .map(|p| p as Box<dyn Planner + 'a>),
    );
    planners.push(Box::new(PotentialField::new(apf, clearance).unwrap()));
    planners
}

/// Iterations for a solve that should succeed. Generous: the potential field counts each
/// step of its random walks, and a test must not fail for want of budget.
pub fn budget() -> Termination<'static> {
    Termination::iterations(5_000_000)
}
