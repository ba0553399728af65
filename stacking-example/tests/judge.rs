//! The judge of grasps against hand-made cases: a block held between both fingers and lifted
//! is held; a block resting between open fingers, or pressed by one finger only, is not.

mod common;

use common::{down, ik, line};
use nalgebra::{Isometry3, Vector3};
use reach_kinematics::{Chain, robots};
use reach_stacking::hardware::{Arm, Clock, Gripper};
use reach_stacking::scene::{SceneConfig, Team};
use reach_stacking::sim::{SimError, SimRobot, Simulation};
use reach_stacking::spawn::BlockKind;
use reach_stacking::trajectory::WaypointTrajectory;

/// A world with one block on the blue static platform, the hand over it with open fingers.
struct Case {
    sim: Simulation,
    robot: SimRobot,
    chain: Chain,
    block: usize,
    centre: Vector3<f64>,
}

fn case() -> Result<Case, SimError> {
    let mut scene = SceneConfig::default();
    scene.blocks.static_per_team = 0;
    scene.blocks.dynamic_count = 0;
    let sim = Simulation::new(&scene, 0)?;
    let [x, y] = scene.blue.static_platform;
    let block = sim.world().add_block(
        &Isometry3::translation(x, y, 0.226),
        BlockKind::Static(Team::Blue),
    );
    let mut robot = sim.robot(Team::Blue)?;
    robot.clock.wait(0.3)?;
    let chain = robots::panda().with_base(Isometry3::translation(0.0, 0.99, 0.0))?;
    let centre = sim.world().block(block).unwrap().pose.translation.vector;
    Ok(Case {
        sim,
        robot,
        chain,
        block,
        centre,
    })
}

impl Case {
    /// The tool from over `at` straight down to it.
    fn down_to(&mut self, at: Vector3<f64>) -> Result<(), SimError> {
        let mut data = self.chain.new_data();
        let (over, to) = (down(at + Vector3::z() * 0.1, 0.0), down(at, 0.0));
        let q0 = self.robot.arm.state()?.position;
        let q_over = ik(&self.chain, &mut data, &over, q0);
        let first = WaypointTrajectory::timed(&[q0, q_over], 0.6)?;
        self.robot.arm.execute(Box::new(first))?;
        let descent = line(&self.chain, &over, &to, q_over, 0.1);
        self.robot.arm.execute(Box::new(descent))
    }

    /// The tool straight up by `height` from where it is.
    fn lift(&mut self, height: f64) -> Result<(), SimError> {
        let here = self.sim_tool();
        let up = Isometry3::from_parts(
            (here.translation.vector + Vector3::z() * height).into(),
            here.rotation,
        );
        let q = self.robot.arm.state()?.position;
        let path = line(&self.chain, &here, &up, q, 0.2);
        self.robot.arm.execute(Box::new(path))?;
        self.robot.clock.wait(0.3)
    }

    fn sim_tool(&self) -> Isometry3<f64> {
        let world = self.sim.world();
        world.robot_state(Team::Blue).unwrap().world_from_ee
    }

    fn holds(&self) -> usize {
        self.sim.world().judged_holds(Team::Blue).unwrap().len()
    }
}

#[test]
fn a_block_pinched_and_lifted_is_held() -> Result<(), SimError> {
    let mut c = case()?;
    c.robot.gripper.open(0.08)?;
    c.down_to(c.centre)?;
    c.robot.gripper.grasp(0.0508, 40.0)?;
    // Closed on it but still on the platform: both fingers, yet supported.
    let on_platform = c.sim.world().grasp_contacts(Team::Blue, c.block).unwrap();
    assert_eq!(on_platform.fingers, [true, true]);
    assert!(on_platform.supported && !on_platform.held());
    assert_eq!(c.holds(), 0);
    c.lift(0.05)?;
    let lifted = c.sim.world().grasp_contacts(Team::Blue, c.block).unwrap();
    assert!(lifted.held(), "{lifted:?}");
    let world = c.sim.world();
    let holds = world.judged_holds(Team::Blue)?;
    assert_eq!(holds.len(), 1);
    assert_eq!(holds[0].block, c.block);
    Ok(())
}

#[test]
fn a_block_resting_between_open_fingers_is_not_held() -> Result<(), SimError> {
    let mut c = case()?;
    c.robot.gripper.open(0.08)?;
    c.down_to(c.centre)?;
    c.robot.clock.wait(0.5)?;
    let contacts = c.sim.world().grasp_contacts(Team::Blue, c.block).unwrap();
    assert_eq!(contacts.fingers, [false, false]);
    assert!(!contacts.held());
    // The hand goes up without it.
    c.lift(0.05)?;
    assert_eq!(c.holds(), 0);
    let z = c.sim.world().block(c.block).unwrap().pose.translation.z;
    assert!((z - c.centre.z).abs() < 2e-3, "the block moved to z {z}");
    Ok(())
}

#[test]
fn a_block_pressed_by_one_finger_only_is_not_held() -> Result<(), SimError> {
    let mut c = case()?;
    // Fingers closed beside the block (the grip axis is world y at yaw 0), then opened so
    // that the near finger's outer face presses the block's side.
    c.robot.gripper.grasp(0.0, 20.0)?;
    let beside = c.centre + Vector3::new(0.0, 0.0254 + 0.02 + 0.007, 0.0);
    c.down_to(beside)?;
    c.robot.gripper.open(0.03)?;
    c.robot.clock.wait(0.3)?;
    let contacts = c.sim.world().grasp_contacts(Team::Blue, c.block).unwrap();
    assert_eq!(
        contacts.fingers.iter().filter(|f| **f).count(),
        1,
        "{contacts:?}"
    );
    assert!(!contacts.held());
    c.lift(0.05)?;
    assert_eq!(c.holds(), 0);
    Ok(())
}
