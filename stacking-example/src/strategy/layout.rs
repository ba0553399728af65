//! What a team knows about the world before the match: where its robot stands, where the
//! platforms are, how big a block is (world.md, the scene config). Nothing here is ground
//! truth about the blocks: those the strategy learns from its camera.

use crate::scene::{SceneConfig, Team};
use crate::strategy::TaskError;
use nalgebra::{Isometry3, Vector2, Vector3};
use reach_collision::{Primitive, Scene, Shape};

/// Distance from the robot's base (along x) where the no-go zone below the handling height
/// begins: the arm's own column and shoulder stand closer than this.
const KEEP_OUT_START: f64 = 0.3;

/// One team's view of the world's fixed layout (world frame).
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// The team.
    pub team: Team,
    /// Pose of the robot's base in the world.
    pub world_from_base: Isometry3<f64>,
    /// Centre (x, y) of the platform the static blocks start on.
    pub static_platform: Vector2<f64>,
    /// Centre (x, y) of the platform the tower is built on.
    pub goal_platform: Vector2<f64>,
    /// Half the platforms' side along x and y.
    pub platform_half: Vector2<f64>,
    /// Height of the platforms' top faces.
    pub platform_top: f64,
    /// Edge length of a block.
    pub block_size: f64,
    /// The fixed obstacles (tables, platforms, turntable, the zone below the handling
    /// height in front of the robot), world frame.
    pub obstacles: Scene,
    /// The turntable's size and height as the team knows them, with the tracker's priors
    /// for its centre and rate (`[strategy]` of the scene, else a scene-independent
    /// guess): the tracker learns centre and rate from the camera.
    pub turntable: TurntableLayout,
    /// The wrist camera's intrinsics.
    pub camera: CameraModel,
}

/// The turntable's geometry and the priors of its centre and rate (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurntableLayout {
    /// Centre of the disc (x, y): the prior, not the truth.
    pub centre: Vector2<f64>,
    /// Radius of the disc.
    pub radius: f64,
    /// Height of its top face.
    pub top: f64,
    /// Its rate about +z (rad/s): the prior, not the truth.
    pub rate: f64,
}

/// A pinhole camera with square pixels: which points it sees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraModel {
    /// Focal length (px).
    pub focal: f64,
    /// Image width (px).
    pub width: f64,
    /// Image height (px).
    pub height: f64,
    /// Half size of the square around a block's centre that must be in the image (m).
    pub margin: f64,
}

impl CameraModel {
    /// Whether a block centred at `p` (camera frame) is in view with `inset` pixels to spare
    /// at every edge (0: the detector's own rule).
    ///
    /// ```
    /// use reach_stacking::strategy::layout::CameraModel;
    /// let c = CameraModel { focal: 494.0, width: 800.0, height: 448.0, margin: 0.025 };
    /// assert!(c.sees(&nalgebra::Vector3::new(0.0, 0.0, 0.3), 0.0));
    /// assert!(!c.sees(&nalgebra::Vector3::new(0.0, 0.0, -0.3), 0.0));
    /// ```
    pub fn sees(&self, p: &Vector3<f64>, inset: f64) -> bool {
        // Behind the camera, in its plane, or NaN: not seen.
        if p.z.is_nan() || p.z <= 0.0 {
            return false;
        }
        let (cx, cy) = (0.5 * self.width, 0.5 * self.height);
        [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
            .iter()
            .all(|(sx, sy)| {
                let u = self.focal * (p.x + sx * self.margin) / p.z + cx;
                let v = self.focal * (p.y + sy * self.margin) / p.z + cy;
                (inset..=self.width - inset).contains(&u)
                    && (inset..=self.height - inset).contains(&v)
            })
    }
}

impl Layout {
    /// `team`'s layout in `scene`.
    ///
    /// # Errors
    /// [`TaskError::Collision`] if a dimension makes no valid obstacle (a validated scene
    /// always does).
    ///
    /// ```
    /// use reach_stacking::{scene::{SceneConfig, Team}, strategy::Layout};
    /// let layout = Layout::new(&SceneConfig::default(), Team::Blue)?;
    /// assert_eq!(layout.goal_platform.y, 0.821);
    /// assert!(layout.obstacles.object("platform_goal_blue").is_some());
    /// # Ok::<(), reach_stacking::strategy::TaskError>(())
    /// ```
    pub fn new(scene: &SceneConfig, team: Team) -> Result<Layout, TaskError> {
        let own = scene.team(team);
        let [px, py, top] = scene.platform.size;
        let base = own.base;
        Ok(Layout {
            team,
            world_from_base: Isometry3::translation(base[0], base[1], base[2]),
            static_platform: Vector2::from(own.static_platform),
            goal_platform: Vector2::from(own.goal_platform),
            platform_half: Vector2::new(0.5 * px, 0.5 * py),
            platform_top: top,
            block_size: scene.blocks.size,
            obstacles: obstacles(scene, team)?,
            turntable: TurntableLayout {
                centre: Vector2::from(scene.strategy.prior_center()),
                radius: scene.turntable.radius,
                top: scene.turntable.top_z,
                rate: scene.strategy.prior_rate(),
            },
            camera: camera_model(scene),
        })
    }

    /// Height of the centre of a block resting on the turntable.
    pub fn turntable_rest_z(&self) -> f64 {
        self.turntable.top + 0.5 * self.block_size
    }

    /// Whether a point lies over the goal platform (within `margin` of its edges).
    pub fn over_goal_platform(&self, p: &Vector3<f64>, margin: f64) -> bool {
        let d = p.xy() - self.goal_platform;
        d.x.abs() <= self.platform_half.x + margin && d.y.abs() <= self.platform_half.y + margin
    }

    /// Height of the centre of a block resting in tower layer `layer` (0 on the platform).
    ///
    /// ```
    /// # use reach_stacking::{scene::{SceneConfig, Team}, strategy::Layout};
    /// let layout = Layout::new(&SceneConfig::default(), Team::Blue)?;
    /// assert!((layout.layer_z(0) - 0.2254).abs() < 1e-12);
    /// # Ok::<(), reach_stacking::strategy::TaskError>(())
    /// ```
    pub fn layer_z(&self, layer: usize) -> f64 {
        self.platform_top + self.block_size * (0.5 + layer as f64)
    }

    /// Whether a point lies over the static platform (within `margin` of its edges).
    pub fn over_static_platform(&self, p: &Vector3<f64>, margin: f64) -> bool {
        let d = p.xy() - self.static_platform;
        d.x.abs() <= self.platform_half.x + margin && d.y.abs() <= self.platform_half.y + margin
    }
}

fn camera_model(scene: &SceneConfig) -> CameraModel {
    let c = &scene.camera;
    CameraModel {
        focal: 0.5 * c.width / (0.5 * c.hfov_deg.to_radians()).tan(),
        width: c.width,
        height: c.height,
        margin: c.margin,
    }
}

/// Both teams' tables and platforms, the turntable, and for `team` the zone under the
/// handling height in front of its robot (world.md: no part but the base below the platforms'
/// top while a block is handled).
fn obstacles(scene: &SceneConfig, team: Team) -> Result<Scene, TaskError> {
    let mut out = Scene::new();
    let [tx, ty, tz] = scene.table.size;
    let [px, py, ph] = scene.platform.size;
    for t in Team::ALL {
        let c = scene.team(t);
        let name = t.name();
        let table = cuboid([0.5 * tx, 0.5 * ty, 0.5 * tz], c.table_center)?;
        out.add(&format!("table_{name}"), table)?;
        for (what, [x, y]) in [("static", c.static_platform), ("goal", c.goal_platform)] {
            let platform = cuboid([0.5 * px, 0.5 * py, 0.5 * ph], [x, y, 0.5 * ph])?;
            out.add(&format!("platform_{what}_{name}"), platform)?;
        }
    }
    let tt = &scene.turntable;
    let disc = Shape::cylinder(tt.radius, 0.5 * tt.thickness)?;
    let disc_z = tt.top_z - 0.5 * tt.thickness;
    out.add(
        "turntable_disc",
        Primitive::at(disc, [tt.center[0], tt.center[1], disc_z]),
    )?;
    let column_half = 0.5 * (tt.top_z - tt.thickness);
    let column = Shape::cylinder(tt.support_radius, column_half)?;
    out.add(
        "turntable_support",
        Primitive::at(column, [tt.center[0], tt.center[1], column_half]),
    )?;
    out.add("keep_out", keep_out(scene, team)?)?;
    Ok(out)
}

/// The box from the table top to the platforms' top over the team's table, from
/// [`KEEP_OUT_START`] in front of the base to the table's far edge.
fn keep_out(scene: &SceneConfig, team: Team) -> Result<Primitive, TaskError> {
    let own = scene.team(team);
    let [tx, ty, tz] = scene.table.size;
    let table_top = own.table_center[2] + 0.5 * tz;
    let x0 = own.base[0] + KEEP_OUT_START;
    let x1 = own.table_center[0] + 0.5 * tx;
    let height = scene.platform.size[2] - table_top;
    let half = [0.5 * (x1 - x0).max(1e-3), 0.5 * ty, 0.5 * height.max(1e-3)];
    let centre = [0.5 * (x0 + x1), own.table_center[1], table_top + half[2]];
    cuboid(half, centre)
}

fn cuboid(half: [f64; 3], centre: [f64; 3]) -> Result<Primitive, TaskError> {
    Ok(Primitive::at(Shape::cuboid(half)?, centre))
}
