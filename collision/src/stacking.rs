//! The stacking task's world (tables, platforms, turntable, blocks) as a built-in scene.

use crate::scene::{Scene, SceneObject};
use crate::shape::{Primitive, Shape};
use nalgebra::{Isometry3, Vector3};

/// Which frame a built-in scene is expressed in.
///
/// ```
/// use reach_collision::{StackingFrame, StackingWorld};
/// let w = StackingWorld::default();
/// let blue = w.scene(StackingFrame::BlueBase);
/// let world = w.scene(StackingFrame::World);
/// let y = |s: &reach_collision::Scene| s.object("platform_goal").unwrap().primitive.pose.translation.vector.y;
/// assert!((y(&world) - y(&blue) - 0.99).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum StackingFrame {
    /// World origin at the turntable centre, z up, table top at z = 0.
    World,
    /// The blue robot's base frame (the world shifted by the blue base position), the frame
    /// of the shared planning queries.
    BlueBase,
    /// The red robot's base frame.
    RedBase,
}

/// Every dimension of the stacking world (`shared/world.md`), with its defaults. Positions
/// are in the world frame, metres.
///
/// The table top is modelled as in the shared planning queries: one slab whose top is
/// z = 0, reaching from behind the robot to past the turntable centre, with a square hole
/// where the robot's base stands (so the base link never touches it). The platforms,
/// turntable disc and its support, the blue team's four static blocks (at their nominal grid
/// positions, without the spawn jitter) and a tower on the goal platform stand on it.
///
/// ```
/// use reach_collision::{StackingFrame, StackingWorld};
/// let world = StackingWorld::default();
/// let scene = world.scene(StackingFrame::BlueBase);
/// let goal = scene.object("platform_goal").unwrap().primitive.pose.translation.vector;
/// assert!((goal - nalgebra::Vector3::new(0.562, -0.169, 0.1)).norm() < 1e-12);
/// assert_eq!(scene.objects().len(), 14);
/// let both = StackingWorld { include_red: true, ..world }.scene(StackingFrame::World);
/// assert!(both.object("red_platform_goal").is_some());
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct StackingWorld {
    /// The blue robot's base position (its base frame has no rotation).
    pub blue_base: [f64; 3],
    /// The red robot's base position.
    pub red_base: [f64; 3],
    /// x range of the table top.
    pub table_x: [f64; 2],
    /// y of the table's far edge behind the blue base, and of its near edge beyond the
    /// turntable centre (the red table mirrors both).
    pub table_y: [f64; 2],
    /// Thickness of the table slab below z = 0.
    pub table_thickness: f64,
    /// Half the side of the square hole around each robot base.
    pub base_hole_half: f64,
    /// Half extents of a platform (its top is at twice the z half extent).
    pub platform_half_extents: [f64; 3],
    /// Centre (x, y) of the blue static-block platform.
    pub static_platform: [f64; 2],
    /// Centre (x, y) of the blue goal platform.
    pub goal_platform: [f64; 2],
    /// Centre (x, y) of the turntable.
    pub turntable_centre: [f64; 2],
    /// Radius of the turntable disc.
    pub turntable_radius: f64,
    /// Height of the turntable's top face.
    pub turntable_top: f64,
    /// Thickness of the turntable disc.
    pub turntable_thickness: f64,
    /// Radius of the column the disc stands on.
    pub turntable_support_radius: f64,
    /// Edge length of a block (a cube).
    pub block_size: f64,
    /// Pitch of the 2 x 2 grid of static blocks on their platform.
    pub block_pitch: f64,
    /// Whether the four static blocks stand on the static platform.
    pub static_blocks: bool,
    /// How many blocks are stacked on the goal platform.
    pub tower_blocks: usize,
    /// Whether the red team's table, platforms and static blocks are in the scene too.
    pub include_red: bool,
}

impl Default for StackingWorld {
    fn default() -> Self {
        StackingWorld {
            blue_base: [0.0, 0.99, 0.0],
            red_base: [0.0, -0.99, 0.0],
            table_x: [-0.462, 1.062],
            table_y: [1.371, -0.41],
            table_thickness: 0.04,
            base_hole_half: 0.07,
            platform_half_extents: [0.125, 0.125, 0.1],
            static_platform: [0.562, 1.159],
            goal_platform: [0.562, 0.821],
            turntable_centre: [0.0, 0.0],
            turntable_radius: 0.3048,
            turntable_top: 0.2,
            turntable_thickness: 0.01,
            turntable_support_radius: 0.05,
            block_size: 0.0508,
            block_pitch: 0.127,
            static_blocks: true,
            tower_blocks: 2,
            include_red: false,
        }
    }
}

const OBSTACLE: &str = "obstacle";
const BLOCK: &str = "block";

impl StackingWorld {
    /// Pose of a frame in the world: the world itself or a robot's base frame.
    ///
    /// ```
    /// use reach_collision::{StackingFrame, StackingWorld};
    /// let w = StackingWorld::default().world_from(StackingFrame::BlueBase);
    /// assert_eq!(w.translation.vector.y, 0.99);
    /// ```
    pub fn world_from(&self, frame: StackingFrame) -> Isometry3<f64> {
        let base = match frame {
            StackingFrame::World => [0.0; 3],
            StackingFrame::BlueBase => self.blue_base,
            StackingFrame::RedBase => self.red_base,
        };
        Isometry3::translation(base[0], base[1], base[2])
    }

    /// The scene in `frame`. Object names follow the shared planning queries
    /// (`table_front`, `platform_static`, `turntable_disc`, `block_0`, `tower_0`, ...);
    /// red objects carry a `red_` prefix. Blocks have role `block`, the rest `obstacle`.
    ///
    /// A world with a non-positive or non-finite dimension gives the objects it can still
    /// make and leaves out the ones it cannot.
    ///
    /// ```
    /// use reach_collision::{StackingFrame, StackingWorld};
    /// let scene = StackingWorld { tower_blocks: 3, ..Default::default() }.scene(StackingFrame::BlueBase);
    /// let top = scene.object("tower_2").unwrap().primitive.pose.translation.vector.z;
    /// assert!((top - (0.2254 + 2.0 * 0.0508)).abs() < 1e-12);
    /// ```
    pub fn scene(&self, frame: StackingFrame) -> Scene {
        // The order of the shared planning queries' scene: tables, platforms, turntable,
        // blocks.
        let mut objects = Vec::new();
        self.table("", self.blue_base, self.table_y, &mut objects);
        self.platforms("", self.static_platform, self.goal_platform, &mut objects);
        self.turntable(&mut objects);
        self.blocks("", self.static_platform, self.goal_platform, &mut objects);
        if self.include_red {
            self.red_side(&mut objects);
        }
        let mut scene = Scene::new();
        for object in objects {
            // Invalid dimensions leave the object out rather than panicking.
            let _ = scene.add_object(object);
        }
        scene.transformed(&self.world_from(frame).inverse())
    }

    fn red_side(&self, out: &mut Vec<SceneObject>) {
        let mirror = |[x, y]: [f64; 2]| [x, -y];
        let red_y = [-self.table_y[0], -self.table_y[1]];
        self.table("red_", self.red_base, red_y, out);
        let (stat, goal) = (mirror(self.static_platform), mirror(self.goal_platform));
        self.platforms("red_", stat, goal, out);
        self.blocks("red_", stat, goal, out);
    }

    /// The table slab as four boxes around the base hole: in front of, behind, and to
    /// either side of the base.
    fn table(&self, prefix: &str, base: [f64; 3], y: [f64; 2], out: &mut Vec<SceneObject>) {
        let (y_lo, y_hi) = (y[0].min(y[1]), y[0].max(y[1]));
        let [x_lo, x_hi] = self.table_x;
        let h = self.base_hole_half;
        let (bx, by) = (base[0], base[1]);
        let parts = [
            ("table_front", [bx + h, x_hi], [y_lo, y_hi]),
            ("table_back", [x_lo, bx - h], [y_lo, y_hi]),
            ("table_left", [bx - h, bx + h], [by + h, y_hi]),
            ("table_right", [bx - h, bx + h], [y_lo, by - h]),
        ];
        for (name, xs, ys) in parts {
            let zs = [-self.table_thickness, 0.0];
            out.push(slab(&format!("{prefix}{name}"), xs, ys, zs, OBSTACLE));
        }
    }

    fn platforms(&self, prefix: &str, stat: [f64; 2], goal: [f64; 2], out: &mut Vec<SceneObject>) {
        let half = self.platform_half_extents;
        for (name, [x, y]) in [("platform_static", stat), ("platform_goal", goal)] {
            out.push(boxed(
                &format!("{prefix}{name}"),
                [x, y, half[2]],
                half,
                OBSTACLE,
            ));
        }
    }

    /// The static blocks on their 2 x 2 grid, and (blue only) the tower on the goal platform.
    fn blocks(&self, prefix: &str, stat: [f64; 2], goal: [f64; 2], out: &mut Vec<SceneObject>) {
        let top = 2.0 * self.platform_half_extents[2];
        let half_block = 0.5 * self.block_size;
        if self.static_blocks {
            let offset = 0.5 * self.block_pitch;
            for (i, (dx, dy)) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
                .into_iter()
                .enumerate()
            {
                let centre = [
                    stat[0] + dx * offset,
                    stat[1] + dy * offset,
                    top + half_block,
                ];
                out.push(boxed(
                    &format!("{prefix}block_{i}"),
                    centre,
                    [half_block; 3],
                    BLOCK,
                ));
            }
        }
        if prefix.is_empty() {
            for i in 0..self.tower_blocks {
                let z = top + half_block + i as f64 * self.block_size;
                out.push(boxed(
                    &format!("tower_{i}"),
                    [goal[0], goal[1], z],
                    [half_block; 3],
                    BLOCK,
                ));
            }
        }
    }

    fn turntable(&self, out: &mut Vec<SceneObject>) {
        let [x, y] = self.turntable_centre;
        let disc_z = self.turntable_top - 0.5 * self.turntable_thickness;
        let support_len = self.turntable_top - self.turntable_thickness;
        let parts = [
            (
                "turntable_disc",
                self.turntable_radius,
                0.5 * self.turntable_thickness,
                disc_z,
            ),
            (
                "turntable_support",
                self.turntable_support_radius,
                0.5 * support_len,
                0.5 * support_len,
            ),
        ];
        for (name, radius, half_length, z) in parts {
            let shape = Shape::Cylinder {
                radius,
                half_length,
            };
            let primitive = Primitive::at(shape, [x, y, z]);
            out.push(SceneObject {
                name: name.into(),
                primitive,
                role: Some(OBSTACLE.into()),
            });
        }
    }
}

fn boxed(name: &str, centre: [f64; 3], half: [f64; 3], role: &str) -> SceneObject {
    let shape = Shape::Cuboid {
        half_extents: Vector3::from(half),
    };
    SceneObject {
        name: name.into(),
        primitive: Primitive::at(shape, centre),
        role: Some(role.into()),
    }
}

fn slab(name: &str, xs: [f64; 2], ys: [f64; 2], zs: [f64; 2], role: &str) -> SceneObject {
    let centre = [
        0.5 * (xs[0] + xs[1]),
        0.5 * (ys[0] + ys[1]),
        0.5 * (zs[0] + zs[1]),
    ];
    let half = [
        0.5 * (xs[1] - xs[0]),
        0.5 * (ys[1] - ys[0]),
        0.5 * (zs[1] - zs[0]),
    ];
    boxed(name, centre, half, role)
}

/// The default stacking world in the blue robot's base frame: the scene of the shared
/// planning queries (14 objects).
///
/// ```
/// let scene = reach_collision::stacking_scene();
/// let tower = scene.object("tower_1").unwrap().primitive.pose.translation.vector;
/// assert!((tower.z - 0.2762).abs() < 1e-12);
/// ```
pub fn stacking_scene() -> Scene {
    StackingWorld::default().scene(StackingFrame::BlueBase)
}
