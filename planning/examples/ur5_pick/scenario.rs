//! The UR5 pick, shared by the `ur5_pick` example (which prints it) and
//! `tests/ur5_pick.rs` (which checks it): a UR5-class arm from its URDF, collision geometry
//! from primitives, IK to a grasp pose above a block, a path around a box planned by
//! RRT-Connect, timed at the arm's limits.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use reach_collision::nalgebra::{
    Isometry3, IsometryMatrix3, Translation3, UnitQuaternion, Vector3,
};
use reach_collision::{RobotChecker, RobotGeometry, Scene, SphereChecker, SphereOptions};
use reach_ik::{
    IkReport, IkSolver, LevenbergMarquardt, LmOptions, RestartOptions, Restarts, Tolerance,
};
use reach_kinematics::Chain;
use reach_planning::{
    DiscreteMotionValidator, JointSpace, Path, Planner, Problem, RrtConnect, RrtConnectOptions,
    Simplifier, Termination, Trajectory,
};
use std::error::Error;
use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::Arc;

/// Where the UR5's URDF and collision geometry live.
pub(crate) const ROBOTS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../kinematics/robots");

/// The gripper's fingertips (the tool point) beyond the flange frame `tool0`, along its z (m).
pub(crate) const FINGERTIPS: f64 = 0.15;

/// The arm's configuration at the start: elbow up, gripper down, 0.15 m above the table on
/// the right of the box (y < 0).
pub(crate) const START: [f64; 6] = [-0.85, -1.45, 1.65, -1.77, -FRAC_PI_2, 0.0];

/// Joint acceleration limits (rad/s^2). The URDF has velocity limits but no acceleration
/// limits (URDF cannot express them); 5 rad/s^2 is the conservative value MoveIt
/// configurations for UR arms use.
pub(crate) const ACCELERATION: [f64; 6] = [5.0; 6];

/// Edge resolution of the planner (rad): states on an edge are at most this far apart.
pub(crate) const RESOLUTION: f64 = 1.0 / 64.0;

/// Padding of the sphere model the planner checks with (m). Between two checked states a
/// joint motion of at most `RESOLUTION / 2` moves any point of this arm by at most
/// 1.6 m/rad x `RESOLUTION / 2` (the root of the sum of the squared largest lever arms,
/// 1 m about the shoulder and less further out), 1.25 cm: a padding above that keeps the
/// whole edge of the unpadded primitives free.
pub(crate) const PADDING: f64 = 0.015;

/// The world in the robot's base frame (z up, the table top at z = 0): a 0.4 m tall box
/// between the start and the block to pick.
pub(crate) const SCENE: &str = r#"
frame = "base_link"

[[objects]]
name = "table"
type = "box"
center = [0.25, 0.0, -0.02]
half_extents = [0.75, 0.8, 0.02]

[[objects]]
name = "box"
role = "obstacle"
type = "box"
center = [0.45, 0.0, 0.2]
half_extents = [0.08, 0.08, 0.2]

[[objects]]
name = "block"
role = "block"
type = "box"
center = [0.35, 0.35, 0.025]
half_extents = [0.025, 0.025, 0.025]
"#;

/// The arm, its geometry and its world.
#[derive(Debug, Clone)]
pub(crate) struct Robot {
    /// `base_link` to the fingertips.
    pub(crate) chain: Arc<Chain>,
    /// Capsules on the links and boxes for the gripper.
    pub(crate) geometry: RobotGeometry,
    /// Table, box and block, in the base frame.
    pub(crate) scene: Scene,
}

impl Robot {
    /// Loads the URDF (`base_link` to `tool0`, with the fingertips as tool point), the
    /// geometry file and the scene.
    pub(crate) fn load() -> Result<Robot, Box<dyn Error>> {
        let flange = Chain::from_urdf_file(format!("{ROBOTS}/ur5.urdf"), "base_link", "tool0")?;
        let fingertips = with_offset(flange.tool(), FINGERTIPS);
        let chain = Arc::new(flange.with_tool(fingertips)?);
        let geometry = RobotGeometry::from_path(format!("{ROBOTS}/ur5_collision.toml"))?;
        let scene = Scene::from_toml_str(SCENE)?;
        Ok(Robot {
            chain,
            geometry,
            scene,
        })
    }

    /// The URDF's velocity limits (rad/s).
    pub(crate) fn velocity_limits(&self) -> Result<Vec<f64>, Box<dyn Error>> {
        let limits = self.chain.joints().iter().map(|j| j.limits().velocity);
        let limits: Option<Vec<f64>> = limits.collect();
        Ok(limits.ok_or("the URDF gives no velocity limit for some joint")?)
    }
}

/// `last_frame_from_tool` moved `distance` further along the tool's z: the chain's tool
/// transform is relative to the last joint's frame, so compose rather than replace it.
fn with_offset(last_from_tool: &IsometryMatrix3<f64>, distance: f64) -> Isometry3<f64> {
    let rotation = UnitQuaternion::from_rotation_matrix(&last_from_tool.rotation);
    Isometry3::from_parts(last_from_tool.translation, rotation)
        * Translation3::new(0.0, 0.0, distance)
}

/// The grasp pose: fingertips 0.1 m above the block's top, pointing down, the fingers across
/// the block's y faces.
pub(crate) fn grasp_target() -> Isometry3<f64> {
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
    Isometry3::from_parts(Translation3::new(0.35, 0.35, 0.15), down)
}

/// What the pick produced.
#[derive(Debug, Clone)]
pub(crate) struct Pick {
    /// The tool pose asked for.
    pub(crate) target: Isometry3<f64>,
    /// The IK solution: the path's last waypoint.
    pub(crate) goal: Vec<f64>,
    /// How the IK solve went.
    pub(crate) ik: IkReport,
    /// Whether the straight joint-space line from start to goal is free in the planner's
    /// model (it is not: the box is in the way).
    pub(crate) straight_line_free: bool,
    /// The planned path, start to goal.
    pub(crate) path: Path,
    /// The path timed at the velocity limits and `ACCELERATION`.
    pub(crate) trajectory: Trajectory,
}

/// Solves the IK, plans and times the motion. Deterministic: seeded generators, iteration
/// budgets rather than time budgets.
pub(crate) fn pick(robot: &Robot) -> Result<Pick, Box<dyn Error>> {
    let options = SphereOptions {
        padding: PADDING,
        ..Default::default()
    };
    let mut checker = RobotChecker::<SphereChecker>::new(
        (*robot.chain).clone(),
        robot.geometry.clone(),
        robot.scene.clone(),
        options,
    )?;
    let target = grasp_target();
    let (goal, ik) = collision_free_ik(robot, &target, &mut |q| checker.is_free(q))?;

    let chain = &robot.chain;
    let space = JointSpace::new(chain.lower_limits().to_vec(), chain.upper_limits().to_vec())?;
    let states = (space.distance(&START, &goal) / RESOLUTION).ceil() as usize;
    let straight_line_free = checker.edge_is_free(&START, &goal, states);
    let problem = Problem::new(space, START.to_vec(), goal.clone())?;
    let path = plan(&problem, &mut |q| checker.is_free(q))?;
    let trajectory = Trajectory::new(&path, &robot.velocity_limits()?, &ACCELERATION)?;
    Ok(Pick {
        target,
        goal,
        ik,
        straight_line_free,
        path,
        trajectory,
    })
}

/// RRT-Connect with edges checked at `RESOLUTION`, then shortened. Random shortcuts after
/// RRT-Connect's vertex reduction shorten the detour; a second vertex reduction drops the
/// waypoints they leave behind, and with them the stops the trajectory makes at each.
fn plan(
    problem: &Problem,
    validity: &mut dyn FnMut(&[f64]) -> bool,
) -> Result<Path, Box<dyn Error>> {
    let options = RrtConnectOptions {
        shortcut_attempts: 50,
        ..Default::default()
    };
    let mut motion = DiscreteMotionValidator::new(RESOLUTION)?;
    let mut planner = RrtConnect::new(options)?.with_motion_validator(motion.clone());
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut stop = Termination::iterations(20_000);
    let mut validity = |q: &[f64]| validity(q);
    let mut path = planner.solve(problem, &mut validity, &mut rng, &mut stop)?;
    Simplifier::new().reduce_vertices(&mut path, problem.space(), &mut validity, &mut motion);
    Ok(path)
}

/// IK to 1e-9 m and 1e-9 rad, seeded first from the start configuration (the nearest
/// solution is the likeliest to be reachable), then from random configurations, until a
/// solution is collision free.
fn collision_free_ik(
    robot: &Robot,
    target: &Isometry3<f64>,
    is_free: &mut dyn FnMut(&[f64]) -> bool,
) -> Result<(Vec<f64>, IkReport), Box<dyn Error>> {
    let tolerance = Tolerance {
        position: 1e-9,
        angle: 1e-9,
    };
    let lm_options = LmOptions {
        tolerance,
        ..Default::default()
    };
    let lm = LevenbergMarquardt::with_options(robot.chain.clone(), lm_options)?;
    let restarts = RestartOptions {
        time_budget: None,
        ..Default::default()
    };
    let mut solver = Restarts::new(lm, restarts)?;
    let space = JointSpace::new(
        robot.chain.lower_limits().to_vec(),
        robot.chain.upper_limits().to_vec(),
    )?;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut seed = START.to_vec();
    let mut q = vec![0.0; robot.chain.dof()];
    for attempt in 0..32 {
        if attempt > 0 {
            space.sample(&mut rng, &mut seed);
        }
        if let Ok(report) = solver.solve(target, &seed, &mut q)
            && is_free(&q)
        {
            return Ok((q, report));
        }
    }
    Err("no collision-free IK solution from 32 seeds".into())
}
