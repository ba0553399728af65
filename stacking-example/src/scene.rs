//! The scene: every dimension of the competition world (`shared/world.md`) as a field, with
//! the world's numbers as defaults, and the simulator's own settings (time step, contact
//! softness, finger motors, camera noise).
//!
//! Any field can be overridden from TOML; fields left out keep their defaults, unknown fields
//! are an error (a typo should not silently leave a default in place).
//!
//! ```
//! use reach_stacking::scene::SceneConfig;
//! let scene = SceneConfig::from_toml_str("[turntable]\nrate = -0.1\n[noise]\ndepth_sigma = 0.01")?;
//! assert_eq!(scene.turntable.rate, -0.1);
//! assert_eq!(scene.noise.depth_sigma, 0.01);
//! assert_eq!(scene.blocks.size, 0.0508); // untouched fields keep world.md's values
//! assert!(SceneConfig::from_toml_str("[turntable]\nrat = 1.0").is_err());
//! # Ok::<(), reach_stacking::scene::SceneError>(())
//! ```

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion};
use reach_kinematics::robots::{PANDA_FINGER_TRAVEL, PANDA_NEUTRAL};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a scene could not be loaded.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read scene file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The text is not valid TOML or does not match the scene's fields.
    #[error("bad scene{}: {source}", path.as_ref().map(|p| format!(" file {}", p.display())).unwrap_or_default())]
    Parse {
        /// The file, if the text came from one.
        path: Option<PathBuf>,
        /// The parser's message (with line and column).
        source: Box<toml::de::Error>,
    },
    /// A field has a value the simulator cannot use.
    #[error("scene field `{field}` = {value}: {reason}")]
    Invalid {
        /// Dotted path of the field, e.g. `blocks.size`.
        field: String,
        /// The offending value.
        value: f64,
        /// What it should be.
        reason: &'static str,
    },
}

/// One of the two teams (and robots) of the match.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Team {
    /// The blue robot, at +y.
    Blue,
    /// The red robot, at -y.
    Red,
}

impl Team {
    /// Both teams, blue first.
    pub const ALL: [Team; 2] = [Team::Blue, Team::Red];

    /// `"blue"` or `"red"`.
    pub fn name(self) -> &'static str {
        match self {
            Team::Blue => "blue",
            Team::Red => "red",
        }
    }

    /// 0 for blue, 1 for red.
    pub fn index(self) -> usize {
        self as usize
    }
}

impl std::fmt::Display for Team {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The whole scene. Units: metres, kilograms, seconds, newtons; angles in degrees where the
/// field name ends in `_deg`, radians otherwise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SceneConfig {
    /// Which robots are in the world (the default: blue alone; both for the two-team match).
    pub robots: Vec<Team>,
    /// Integration settings.
    pub physics: PhysicsConfig,
    /// The blue team's robot, table and platforms.
    #[serde(deserialize_with = "blue_team")]
    pub blue: TeamConfig,
    /// The red team's robot, table and platforms.
    #[serde(deserialize_with = "red_team")]
    pub red: TeamConfig,
    /// The tables (one per team).
    pub table: TableConfig,
    /// The platforms (two per team).
    pub platform: PlatformConfig,
    /// The shared turntable.
    pub turntable: TurntableConfig,
    /// Blocks and how they are spawned.
    pub blocks: BlockConfig,
    /// The simulated Panda arm.
    pub arm: ArmConfig,
    /// The simulated Franka hand.
    pub gripper: GripperConfig,
    /// The wrist camera.
    pub camera: CameraConfig,
    /// Detection noise (zero by default: the course simulator had none).
    pub noise: NoiseConfig,
    /// Faults injected on cue (none by default).
    pub faults: FaultConfig,
    /// What the strategy is told before the match (its priors), apart from the world the
    /// simulator runs.
    pub strategy: StrategyConfig,
    /// Height of a floor that catches blocks knocked off the tables (m).
    pub floor_z: f64,
}

/// Time step and contact model of the rapier world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsConfig {
    /// Time step (s).
    pub dt: f64,
    /// Gravity along z (m/s^2).
    pub gravity: f64,
    /// Solver iterations per step.
    pub solver_iterations: usize,
    /// Natural frequency of contacts between moving bodies (Hz). 300 to 1000 Hz keeps a held
    /// cube from slipping; rapier's default of 30 Hz lets it slip millimetres.
    pub contact_frequency: f64,
    /// Natural frequency of contacts against fixed bodies (Hz).
    pub static_contact_frequency: f64,
    /// Damping ratio of contacts.
    pub contact_damping_ratio: f64,
    /// Rapier's contact recycling; off, because with it blocks creep on the turntable.
    pub contact_recycling: bool,
}

/// Where one team's parts stand, in the world frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TeamConfig {
    /// The robot's base position (its frame is the world's, shifted).
    pub base: [f64; 3],
    /// Centre of the team's table box.
    pub table_center: [f64; 3],
    /// Centre (x, y) of the platform the static blocks start on.
    pub static_platform: [f64; 2],
    /// Centre (x, y) of the platform the tower is built on.
    pub goal_platform: [f64; 2],
}

/// The tables' size and surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TableConfig {
    /// Size of the table box (x, y, z).
    pub size: [f64; 3],
    /// Friction coefficient.
    pub friction: f64,
}

/// The platforms' size and surface; each stands on its table, so its top is at `size[2]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlatformConfig {
    /// Size of the platform box (x, y, height).
    pub size: [f64; 3],
    /// Friction coefficient.
    pub friction: f64,
}

/// The turntable: a disc on a column, turning about +z.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TurntableConfig {
    /// Centre (x, y) of the disc.
    pub center: [f64; 2],
    /// Radius of the disc.
    pub radius: f64,
    /// Height of the disc's top face.
    pub top_z: f64,
    /// Thickness of the disc.
    pub thickness: f64,
    /// Angular velocity about +z (rad/s; positive is counter-clockwise seen from above).
    pub rate: f64,
    /// Friction coefficient (high: blocks ride it).
    pub friction: f64,
    /// Radius of the column under the disc (it stands at z = 0).
    pub support_radius: f64,
}

/// Blocks and their seeded spawn.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BlockConfig {
    /// Edge length of the cubes.
    pub size: f64,
    /// Mass of one cube (kg).
    pub mass: f64,
    /// Friction coefficient of a cube's faces.
    pub friction: f64,
    /// Height of a block's centre when it is spawned (then it drops).
    pub spawn_z: f64,
    /// Static blocks per team, 0 to 4, on the 2 x 2 grid.
    pub static_per_team: usize,
    /// How the static blocks are placed on their platform: world.md's jittered grid, or
    /// uniformly at random (any yaw) no two centres closer than
    /// `static_min_center_distance`, every block wholly on the platform.
    pub static_placement: StaticPlacement,
    /// The least distance between two static blocks' centres of a random placement (m).
    pub static_min_center_distance: f64,
    /// The static blocks of a `"listed"` placement, the same for both teams: each
    /// `[dx, dy, yaw_deg]`, the centre's offset from the platform's centre (m, world
    /// axes, the red team's mirrored in y) and the yaw of an upright block (degrees).
    pub static_listed: Vec<[f64; 3]>,
    /// Pitch of the static grid.
    pub static_pitch: f64,
    /// Uniform jitter of each static block in x and y (+- this).
    pub static_jitter: f64,
    /// Dynamic blocks on the turntable.
    pub dynamic_count: usize,
    /// Radius of the ring of dynamic blocks.
    pub dynamic_radius: f64,
    /// Uniform jitter of each dynamic block's angle on the ring (+- this, degrees).
    pub dynamic_angle_jitter_deg: f64,
    /// Uniform jitter of each dynamic block in world x and y (+- these).
    pub dynamic_jitter: [f64; 2],
    /// Any face up (roll and pitch each one of 0, 90, 180 degrees); if false, every block
    /// spawns upright in its own frame (only the yaw is random).
    pub any_face_up: bool,
}

/// How the static blocks are placed on their platform.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StaticPlacement {
    /// world.md's 2 x 2 grid of `static_pitch`, each block jittered by `static_jitter`.
    #[default]
    Grid,
    /// Uniformly at random on the platform, any yaw, centres at least
    /// `static_min_center_distance` apart and footprints apart.
    Random,
    /// Where `static_listed` says, upright (a layout made by hand: a tight cluster, a
    /// block at the edge).
    Listed,
}

/// The simulated arm's controller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArmConfig {
    /// Joint positions at the start (rad).
    pub start: [f64; 7],
    /// A trajectory must start within this of the arm's position (rad), as a real
    /// controller refuses a jump.
    pub start_tolerance: f64,
    /// Fraction by which a commanded joint velocity may exceed Franka's limit before the
    /// controller stops the arm (its "reflex").
    pub velocity_tolerance: f64,
}

/// The simulated Franka hand: two fingers on prismatic joints with force-limited position
/// motors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GripperConfig {
    /// Travel of each finger (m); the opening is twice this.
    pub finger_travel: f64,
    /// Size of a finger pad (x across the hand, y thickness across the grip, z length).
    pub finger_size: [f64; 3],
    /// Height of the finger joints above the hand frame.
    pub finger_base: f64,
    /// Mass of a finger (kg).
    pub finger_mass: f64,
    /// Friction coefficient of the finger pads.
    pub friction: f64,
    /// Position-motor stiffness (N/m).
    pub stiffness: f64,
    /// Position-motor damping (N s/m).
    pub damping: f64,
    /// Force limit of each finger's motor (N).
    pub max_force: f64,
    /// Speed at which each finger's set point moves (m/s).
    pub speed: f64,
    /// Longest time a gripper command waits for the fingers to settle after the set point
    /// arrives (s).
    pub settle_timeout: f64,
}

/// The wrist camera.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraConfig {
    /// Pose of the camera in the end-effector (tool) frame, a 4 x 4 matrix by rows; camera
    /// z is the viewing axis, x right and y down in the image.
    pub ee_from_camera: [[f64; 4]; 4],
    /// The `ee_from_camera` the detector reports, if it differs from the true one (a
    /// calibration error); by default the true one.
    pub reported_ee_from_camera: Option<[[f64; 4]; 4]>,
    /// Image width (px).
    pub width: f64,
    /// Image height (px).
    pub height: f64,
    /// Horizontal field of view (degrees); square pixels.
    pub hfov_deg: f64,
    /// A block is seen when the points this far either side of its centre (in the image's
    /// x and y) all project inside the image.
    pub margin: f64,
    /// Size of the camera mount's calibration error, translation (m): the true camera sits
    /// this far from where `ee_from_camera` (the calibration the strategy is given) says,
    /// in a direction drawn from the world's seed. A detection's error in the world then
    /// depends on where the camera looks from: fixed for one camera pose, varying smoothly
    /// with it, so looking longer does not average it out.
    pub viewpoint_bias_m: f64,
    /// Size of the mount's calibration error, rotation (degrees), about an axis drawn from
    /// the seed.
    pub viewpoint_bias_deg: f64,
    /// Blocks hidden from the camera along its ray to their centre (behind another block,
    /// the arm, the fingers or a part of the world) are not reported.
    pub occlusion: bool,
}

/// The detector's noise model, drawn from a seeded generator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseConfig {
    /// Standard deviation of the position error along the viewing ray (m).
    pub depth_sigma: f64,
    /// Standard deviation of the position error across the ray, per axis (m).
    pub lateral_sigma: f64,
    /// Standard deviation of the orientation error about each axis (degrees).
    pub angle_sigma_deg: f64,
    /// Constant error along the viewing ray (m; positive: the block looks farther).
    pub depth_bias: f64,
    /// Constant error in world z (m; positive: the block looks higher).
    pub z_bias: f64,
    /// Probability that a visible block is not reported.
    pub dropout: f64,
}

/// Faults the simulator injects on cue, physically (a knock is an impulse, a slip the
/// fingers giving way), to test that a strategy survives them. Grasps are counted per
/// robot from 1, each closing of the fingers with a force.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FaultConfig {
    /// Grasps at whose closing the block between the fingers is knocked out of the jaws
    /// (along the hand's x, towards the middle of what it stands on): a missed grasp.
    pub missed_grasps: Vec<usize>,
    /// Grasps whose block slips out of the fingers (they give way to an opening of
    /// `slip_width`) once the hand has carried it `slip_after` metres.
    pub slips: Vec<usize>,
    /// How far the hand carries a block before a slip (m; the lift is 0.08).
    pub slip_after: f64,
    /// The fingers' opening when they give way (m).
    pub slip_width: f64,
    /// Match times (s) at which the top block of every tower (two blocks or more) is
    /// knocked off.
    pub knock_tower_at: Vec<f64>,
    /// How far a knocked block would slide on a surface like its own (m).
    pub knock_distance: f64,
}

/// What the strategy is told before the match. The simulator never reads it: a wrong
/// value here is a team's wrong belief, not a different world.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StrategyConfig {
    /// The tracker's prior for the turntable's centre (x, y, world frame); absent: the
    /// scene-independent guess [`TURNTABLE_GUESS_CENTER`].
    pub turntable_prior_center: Option<[f64; 2]>,
    /// The tracker's prior for the turntable's rate (rad/s); absent: the scene-independent
    /// guess [`TURNTABLE_GUESS_RATE`].
    pub turntable_prior_rate: Option<f64>,
}

/// The real camera preset's mount calibration error, translation (m).
pub const REAL_CAMERA_MOUNT_ERROR_M: f64 = 0.005;

/// The real camera preset's mount calibration error, rotation (degrees).
pub const REAL_CAMERA_MOUNT_ERROR_DEG: f64 = 1.0;

/// The turntable centre a team assumes when told nothing: world.md's world origin.
pub const TURNTABLE_GUESS_CENTER: [f64; 2] = [0.0, 0.0];

/// The turntable rate a team assumes when told nothing (rad/s): world.md's course value.
/// The tracker holds it loosely: centre and rate come from what the camera sees.
pub const TURNTABLE_GUESS_RATE: f64 = 0.0523;

impl StrategyConfig {
    /// The tracker's prior centre: the scene's prior or the guess.
    ///
    /// ```
    /// use reach_stacking::scene::SceneConfig;
    /// let mut scene = SceneConfig::from_toml_str("[turntable]\ncenter = [0.1, 0.0]")?;
    /// // The simulator's turntable moved; the strategy's prior did not.
    /// assert_eq!(scene.strategy.prior_center(), [0.0, 0.0]);
    /// scene = SceneConfig::from_toml_str("[strategy]\nturntable_prior_center = [0.05, 0.0]")?;
    /// assert_eq!(scene.strategy.prior_center(), [0.05, 0.0]);
    /// # Ok::<(), reach_stacking::scene::SceneError>(())
    /// ```
    pub fn prior_center(&self) -> [f64; 2] {
        self.turntable_prior_center
            .unwrap_or(TURNTABLE_GUESS_CENTER)
    }

    /// The tracker's prior rate (rad/s): the scene's prior or the guess.
    pub fn prior_rate(&self) -> f64 {
        self.turntable_prior_rate.unwrap_or(TURNTABLE_GUESS_RATE)
    }
}

impl Default for FaultConfig {
    fn default() -> Self {
        FaultConfig {
            missed_grasps: Vec::new(),
            slips: Vec::new(),
            slip_after: 0.25,
            slip_width: 0.066,
            knock_tower_at: Vec::new(),
            knock_distance: 0.1,
        }
    }
}

impl Default for SceneConfig {
    fn default() -> Self {
        SceneConfig {
            robots: vec![Team::Blue],
            physics: PhysicsConfig::default(),
            blue: TeamConfig::for_side(1.0),
            red: TeamConfig::for_side(-1.0),
            table: TableConfig::default(),
            platform: PlatformConfig::default(),
            turntable: TurntableConfig::default(),
            blocks: BlockConfig::default(),
            arm: ArmConfig::default(),
            gripper: GripperConfig::default(),
            camera: CameraConfig::default(),
            noise: NoiseConfig::default(),
            faults: FaultConfig::default(),
            strategy: StrategyConfig::default(),
            floor_z: -0.8,
        }
    }
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        PhysicsConfig {
            dt: 1.0 / 500.0,
            gravity: -9.81,
            solver_iterations: 4,
            contact_frequency: 500.0,
            static_contact_frequency: 500.0,
            contact_damping_ratio: 10.0,
            contact_recycling: false,
        }
    }
}

impl TeamConfig {
    /// world.md's layout for the team on side `y_sign` (+1 blue, -1 red).
    fn for_side(y_sign: f64) -> Self {
        TeamConfig {
            base: [0.0, y_sign * 0.99, 0.0],
            table_center: [0.0, y_sign * 0.99, -0.02],
            static_platform: [0.562, y_sign * 1.159],
            goal_platform: [0.562, y_sign * 0.821],
        }
    }
}

impl Default for TeamConfig {
    fn default() -> Self {
        TeamConfig::for_side(1.0)
    }
}

/// The fields of a `[blue]` or `[red]` table: a missing one keeps that team's own default
/// (a plain `#[serde(default)]` would fill red's gaps with blue's layout).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TeamOverride {
    base: Option<[f64; 3]>,
    table_center: Option<[f64; 3]>,
    static_platform: Option<[f64; 2]>,
    goal_platform: Option<[f64; 2]>,
}

impl TeamOverride {
    fn onto(self, team: TeamConfig) -> TeamConfig {
        TeamConfig {
            base: self.base.unwrap_or(team.base),
            table_center: self.table_center.unwrap_or(team.table_center),
            static_platform: self.static_platform.unwrap_or(team.static_platform),
            goal_platform: self.goal_platform.unwrap_or(team.goal_platform),
        }
    }
}

fn blue_team<'de, D: serde::Deserializer<'de>>(d: D) -> Result<TeamConfig, D::Error> {
    Ok(TeamOverride::deserialize(d)?.onto(TeamConfig::for_side(1.0)))
}

fn red_team<'de, D: serde::Deserializer<'de>>(d: D) -> Result<TeamConfig, D::Error> {
    Ok(TeamOverride::deserialize(d)?.onto(TeamConfig::for_side(-1.0)))
}

impl Default for TableConfig {
    fn default() -> Self {
        TableConfig {
            size: [1.524, 0.762, 0.04],
            friction: 0.6,
        }
    }
}

impl Default for PlatformConfig {
    fn default() -> Self {
        PlatformConfig {
            size: [0.25, 0.25, 0.2],
            friction: 0.6,
        }
    }
}

impl Default for TurntableConfig {
    fn default() -> Self {
        TurntableConfig {
            center: [0.0, 0.0],
            radius: 0.3048,
            top_z: 0.2,
            thickness: 0.01,
            rate: 0.0523,
            friction: 1.0,
            support_radius: 0.05,
        }
    }
}

impl Default for BlockConfig {
    fn default() -> Self {
        BlockConfig {
            size: 0.0508,
            mass: 0.1,
            friction: 1.0,
            spawn_z: 0.23,
            static_per_team: 4,
            static_placement: StaticPlacement::Grid,
            static_min_center_distance: 0.08,
            static_listed: Vec::new(),
            static_pitch: 0.127,
            static_jitter: 0.0125,
            dynamic_count: 8,
            dynamic_radius: 0.2413,
            dynamic_angle_jitter_deg: 8.8,
            dynamic_jitter: [0.0127, 0.024],
            any_face_up: true,
        }
    }
}

impl Default for ArmConfig {
    fn default() -> Self {
        ArmConfig {
            start: PANDA_NEUTRAL,
            start_tolerance: 1e-3,
            velocity_tolerance: 0.05,
        }
    }
}

impl Default for GripperConfig {
    fn default() -> Self {
        GripperConfig {
            finger_travel: PANDA_FINGER_TRAVEL,
            finger_size: [0.02, 0.02, 0.054],
            finger_base: 0.0584,
            finger_mass: 0.05,
            friction: 1.0,
            stiffness: 1.0e4,
            damping: 200.0,
            max_force: 70.0,
            speed: 0.1,
            settle_timeout: 1.0,
        }
    }
}

impl Default for CameraConfig {
    fn default() -> Self {
        CameraConfig {
            ee_from_camera: [
                [0.0, -1.0, 0.0, 0.05],
                [1.0, 0.0, 0.0, 0.0],
                [0.0, 0.0, 1.0, -0.06],
                [0.0, 0.0, 0.0, 1.0],
            ],
            reported_ee_from_camera: None,
            width: 800.0,
            height: 448.0,
            hfov_deg: 78.0,
            margin: 0.025,
            viewpoint_bias_m: 0.0,
            viewpoint_bias_deg: 0.0,
            occlusion: false,
        }
    }
}

impl Default for NoiseConfig {
    fn default() -> Self {
        NoiseConfig {
            depth_sigma: 0.0,
            lateral_sigma: 0.0,
            angle_sigma_deg: 0.0,
            depth_bias: 0.0,
            z_bias: 0.0,
            dropout: 0.0,
        }
    }
}

impl SceneConfig {
    /// Parses a scene from TOML text and validates it.
    ///
    /// # Errors
    /// [`SceneError::Parse`] for bad TOML, an unknown field or a wrong type;
    /// [`SceneError::Invalid`] for a value the simulator cannot use.
    pub fn from_toml_str(text: &str) -> Result<SceneConfig, SceneError> {
        let scene: SceneConfig = toml::from_str(text).map_err(|e| SceneError::Parse {
            path: None,
            source: Box::new(e),
        })?;
        scene.validate()?;
        Ok(scene)
    }

    /// Loads and validates a scene file.
    ///
    /// # Errors
    /// [`SceneError::Io`] if the file cannot be read, otherwise as
    /// [`from_toml_str`](Self::from_toml_str), with the path in the error.
    pub fn load(path: impl AsRef<Path>) -> Result<SceneConfig, SceneError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text).map_err(|e| match e {
            SceneError::Parse { source, .. } => SceneError::Parse {
                path: Some(path.to_path_buf()),
                source,
            },
            other => other,
        })
    }

    /// The scene as TOML (every field, so a user can start from the defaults).
    pub fn to_toml_string(&self) -> String {
        // Serialising plain numbers, vectors and tables cannot fail.
        toml::to_string_pretty(self).unwrap_or_default()
    }

    /// world.md's real camera as one preset: 1 cm of noise along the ray, 3 mm across it,
    /// 5 degrees, a 2 cm bias in world z, 10 % dropouts, a mount calibration error of 5 mm
    /// and 1 degree ([`CameraConfig::viewpoint_bias_m`]) and occlusion.
    ///
    /// ```
    /// let mut scene = reach_stacking::scene::SceneConfig::default();
    /// scene.use_real_camera();
    /// assert!(scene.camera.occlusion && scene.camera.viewpoint_bias_deg > 0.0);
    /// assert_eq!(scene.noise.z_bias, 0.02);
    /// ```
    pub fn use_real_camera(&mut self) {
        let n = &mut self.noise;
        n.depth_sigma = 0.01;
        n.lateral_sigma = 0.003;
        n.angle_sigma_deg = 5.0;
        n.z_bias = 0.02;
        n.dropout = 0.1;
        let c = &mut self.camera;
        c.viewpoint_bias_m = REAL_CAMERA_MOUNT_ERROR_M;
        c.viewpoint_bias_deg = REAL_CAMERA_MOUNT_ERROR_DEG;
        c.occlusion = true;
    }

    /// The settings of `team`.
    pub fn team(&self, team: Team) -> &TeamConfig {
        match team {
            Team::Blue => &self.blue,
            Team::Red => &self.red,
        }
    }

    /// Checks every number the simulator relies on.
    ///
    /// # Errors
    /// [`SceneError::Invalid`] naming the first bad field.
    pub fn validate(&self) -> Result<(), SceneError> {
        self.validate_world()?;
        self.validate_blocks()?;
        self.validate_robot()?;
        self.validate_camera()
    }

    fn validate_world(&self) -> Result<(), SceneError> {
        let p = &self.physics;
        range("physics.dt", p.dt, 1e-5, 0.02)?;
        finite("physics.gravity", p.gravity)?;
        range(
            "physics.solver_iterations",
            p.solver_iterations as f64,
            1.0,
            100.0,
        )?;
        positive("physics.contact_frequency", p.contact_frequency)?;
        positive(
            "physics.static_contact_frequency",
            p.static_contact_frequency,
        )?;
        non_negative("physics.contact_damping_ratio", p.contact_damping_ratio)?;
        for team in Team::ALL {
            let t = self.team(team);
            let name = team.name();
            all_finite(&format!("{name}.base"), &t.base)?;
            all_finite(&format!("{name}.table_center"), &t.table_center)?;
            all_finite(&format!("{name}.static_platform"), &t.static_platform)?;
            all_finite(&format!("{name}.goal_platform"), &t.goal_platform)?;
        }
        all_positive("table.size", &self.table.size)?;
        non_negative("table.friction", self.table.friction)?;
        all_positive("platform.size", &self.platform.size)?;
        non_negative("platform.friction", self.platform.friction)?;
        let tt = &self.turntable;
        all_finite("turntable.center", &tt.center)?;
        positive("turntable.radius", tt.radius)?;
        positive("turntable.top_z", tt.top_z)?;
        range("turntable.thickness", tt.thickness, 1e-4, tt.top_z)?;
        finite("turntable.rate", tt.rate)?;
        non_negative("turntable.friction", tt.friction)?;
        range(
            "turntable.support_radius",
            tt.support_radius,
            1e-3,
            tt.radius,
        )?;
        finite("floor_z", self.floor_z)
    }

    fn validate_blocks(&self) -> Result<(), SceneError> {
        let b = &self.blocks;
        range("blocks.size", b.size, 1e-3, 1.0)?;
        positive("blocks.mass", b.mass)?;
        non_negative("blocks.friction", b.friction)?;
        finite("blocks.spawn_z", b.spawn_z)?;
        range("blocks.static_per_team", b.static_per_team as f64, 0.0, 4.0)?;
        non_negative("blocks.static_pitch", b.static_pitch)?;
        // Four blocks wholly on the platform with centres this far apart must fit (a
        // square of side d in the square the centres may take).
        let room =
            self.platform.size[0].min(self.platform.size[1]) - std::f64::consts::SQRT_2 * b.size;
        range(
            "blocks.static_min_center_distance",
            b.static_min_center_distance,
            0.0,
            room.max(0.0),
        )?;
        non_negative("blocks.static_jitter", b.static_jitter)?;
        if b.static_placement == StaticPlacement::Listed {
            self.validate_listed()?;
        }
        range("blocks.dynamic_count", b.dynamic_count as f64, 0.0, 64.0)?;
        non_negative("blocks.dynamic_radius", b.dynamic_radius)?;
        non_negative(
            "blocks.dynamic_angle_jitter_deg",
            b.dynamic_angle_jitter_deg,
        )?;
        all_non_negative("blocks.dynamic_jitter", &b.dynamic_jitter)
    }

    /// A listed placement: four blocks at most, each wholly on the platform (whatever its
    /// yaw, as a random one), finite.
    fn validate_listed(&self) -> Result<(), SceneError> {
        let b = &self.blocks;
        range(
            "blocks.static_listed (blocks)",
            b.static_listed.len() as f64,
            0.0,
            4.0,
        )?;
        let reach = |side: f64| 0.5 * side - std::f64::consts::FRAC_1_SQRT_2 * b.size;
        let (rx, ry) = (reach(self.platform.size[0]), reach(self.platform.size[1]));
        for [dx, dy, yaw] in &b.static_listed {
            range("blocks.static_listed (dx)", *dx, -rx, rx)?;
            range("blocks.static_listed (dy)", *dy, -ry, ry)?;
            finite("blocks.static_listed (yaw_deg)", *yaw)?;
        }
        Ok(())
    }

    fn validate_robot(&self) -> Result<(), SceneError> {
        let a = &self.arm;
        all_finite("arm.start", &a.start)?;
        positive("arm.start_tolerance", a.start_tolerance)?;
        non_negative("arm.velocity_tolerance", a.velocity_tolerance)?;
        let g = &self.gripper;
        range("gripper.finger_travel", g.finger_travel, 1e-3, 0.2)?;
        all_positive("gripper.finger_size", &g.finger_size)?;
        finite("gripper.finger_base", g.finger_base)?;
        positive("gripper.finger_mass", g.finger_mass)?;
        non_negative("gripper.friction", g.friction)?;
        positive("gripper.stiffness", g.stiffness)?;
        non_negative("gripper.damping", g.damping)?;
        positive("gripper.max_force", g.max_force)?;
        positive("gripper.speed", g.speed)?;
        non_negative("gripper.settle_timeout", g.settle_timeout)
    }

    fn validate_camera(&self) -> Result<(), SceneError> {
        let c = &self.camera;
        transform("camera.ee_from_camera", &c.ee_from_camera)?;
        if let Some(reported) = &c.reported_ee_from_camera {
            transform("camera.reported_ee_from_camera", reported)?;
        }
        positive("camera.width", c.width)?;
        positive("camera.height", c.height)?;
        range("camera.hfov_deg", c.hfov_deg, 1.0, 179.0)?;
        non_negative("camera.margin", c.margin)?;
        range("camera.viewpoint_bias_m", c.viewpoint_bias_m, 0.0, 0.1)?;
        range("camera.viewpoint_bias_deg", c.viewpoint_bias_deg, 0.0, 20.0)?;
        let n = &self.noise;
        non_negative("noise.depth_sigma", n.depth_sigma)?;
        non_negative("noise.lateral_sigma", n.lateral_sigma)?;
        non_negative("noise.angle_sigma_deg", n.angle_sigma_deg)?;
        finite("noise.depth_bias", n.depth_bias)?;
        finite("noise.z_bias", n.z_bias)?;
        range("noise.dropout", n.dropout, 0.0, 1.0)?;
        let f = &self.faults;
        non_negative("faults.slip_after", f.slip_after)?;
        range(
            "faults.slip_width",
            f.slip_width,
            0.0,
            2.0 * self.gripper.finger_travel,
        )?;
        for t in &f.knock_tower_at {
            non_negative("faults.knock_tower_at", *t)?;
        }
        positive("faults.knock_distance", f.knock_distance)?;
        let st = &self.strategy;
        if let Some(c) = &st.turntable_prior_center {
            all_finite("strategy.turntable_prior_center", c)?;
        }
        if let Some(w) = st.turntable_prior_rate {
            finite("strategy.turntable_prior_rate", w)?;
        }
        Ok(())
    }
}

/// A validated 4 x 4 rigid transform as an isometry.
///
/// Only call on matrices [`SceneConfig::validate`] accepted; anything else gives the
/// nearest rotation nalgebra finds.
pub(crate) fn isometry_from_rows(m: &[[f64; 4]; 4]) -> Isometry3<f64> {
    let r = Matrix3::from_fn(|i, j| m[i][j]);
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&r));
    Isometry3::from_parts(Translation3::new(m[0][3], m[1][3], m[2][3]), rotation)
}

fn invalid(field: &str, value: f64, reason: &'static str) -> SceneError {
    SceneError::Invalid {
        field: field.to_string(),
        value,
        reason,
    }
}

fn finite(field: &str, value: f64) -> Result<(), SceneError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(invalid(field, value, "must be a finite number"))
    }
}

fn positive(field: &str, value: f64) -> Result<(), SceneError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, value, "must be finite and positive"))
    }
}

fn non_negative(field: &str, value: f64) -> Result<(), SceneError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(invalid(field, value, "must be finite and not negative"))
    }
}

fn range(field: &str, value: f64, lo: f64, hi: f64) -> Result<(), SceneError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(invalid(field, value, "is out of the allowed range"))
    }
}

fn all_finite(field: &str, values: &[f64]) -> Result<(), SceneError> {
    values.iter().try_for_each(|v| finite(field, *v))
}

fn all_positive(field: &str, values: &[f64]) -> Result<(), SceneError> {
    values.iter().try_for_each(|v| positive(field, *v))
}

fn all_non_negative(field: &str, values: &[f64]) -> Result<(), SceneError> {
    values.iter().try_for_each(|v| non_negative(field, *v))
}

/// A rigid transform: finite, orthonormal right-handed rotation, bottom row (0, 0, 0, 1).
fn transform(field: &str, m: &[[f64; 4]; 4]) -> Result<(), SceneError> {
    m.iter().try_for_each(|row| all_finite(field, row))?;
    let bottom = [0.0, 0.0, 0.0, 1.0];
    let off_bottom = m[3]
        .iter()
        .zip(bottom)
        .find(|(v, b)| (**v - b).abs() > 1e-9);
    if let Some((v, _)) = off_bottom {
        return Err(invalid(field, *v, "bottom row must be 0 0 0 1"));
    }
    let r = Matrix3::from_fn(|i, j| m[i][j]);
    let error = (r.transpose() * r - Matrix3::identity()).abs().max();
    if error > 1e-6 || r.determinant() < 0.0 {
        return Err(invalid(
            field,
            error,
            "rotation part must be orthonormal and right-handed",
        ));
    }
    Ok(())
}
