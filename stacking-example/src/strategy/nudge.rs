//! Separating blocks that no grasp fits between: a planned push with the closed gripper.
//!
//! Seen from above, every block is a square and the closed fingers a pad of
//! [`PAD_DEPTH`] by [`PAD_WIDTH`]. A nudge pushes one block by a few centimetres along one
//! of its face normals or a near neighbour's, the pad's broad side on the face, and with
//! it the block in line in front of it, if any. A push counts only if the pad's start keeps
//! [`NudgeGeometry::margin`] from every other block, the blocks' sweeps keep
//! [`SLIDE_PAST`] from every block not beside their way, and the moved blocks end the
//! margin inside the platform's edge; of those, the one whose layout afterwards leaves the
//! widest finger clearance for some grasp wins. The arm's own 3-D check of the motions,
//! with the fingers closed ([`Motion::set_closed_fingers`]), is the caller's.
//!
//! [`Motion::set_closed_fingers`]: crate::strategy::motion::Motion::set_closed_fingers

use crate::hardware::{ARM_DOF, Arm, BlockDetector, Clock, Gripper, Robot};
use crate::strategy::Player;
use crate::strategy::TaskError;
use crate::strategy::log::Phase;
use crate::strategy::motion::{BlockObstacle, LineSpeed, above};
use crate::strategy::perception::{BlockEstimate, face_yaw, top_down, wrap_angle};
use crate::strategy::player::{block_name, block_obstacle};
use crate::trajectory::SampledTrajectory;
use nalgebra::{Isometry3, Vector2, Vector3};
use reach_collision::panda::{FINGER_BASE, FINGER_LENGTH, FINGER_THICKNESS};
use reach_kinematics::robots::PANDA_TCP_OFFSET;
use std::f64::consts::{FRAC_PI_2, PI};

/// The closed fingers' extent along the push (m): one finger's thickness.
pub const PAD_DEPTH: f64 = 0.02;
/// The closed fingers' extent across the push (m): both fingers side by side.
pub const PAD_WIDTH: f64 = 0.04;
/// Least gap between the pushed block's sweep and a block not beside its way (m).
pub const SLIDE_PAST: f64 = 0.002;
/// Push lengths tried (m), shortest first.
pub const PUSH_LENGTHS: [f64; 4] = [0.02, 0.03, 0.045, 0.06];
/// How far off square to the push a block pushed along may be turned (rad); a pushed block
/// may be turned twice as far (its face meets the pad's corner first and turns square).
pub const SQUARE_TO_PUSH: f64 = 0.15;
/// How far two blocks' estimates may reach into each other and still count as touching
/// (m): the perception's error.
pub const OVERLAP: f64 = 0.003;
/// Face normals closer than this are one push direction (rad).
const SAME_DIRECTION: f64 = 0.02;

/// A block as the planner sees it from above.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    /// The block's id.
    pub id: usize,
    /// Centre (world x, y).
    pub centre: Vector2<f64>,
    /// Yaw of one of its vertical faces' normals (rad).
    pub yaw: f64,
}

/// Sizes the planner needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NudgeGeometry {
    /// Edge of a block (m).
    pub block_size: f64,
    /// Centre of the platform the blocks rest on (world x, y).
    pub platform_centre: Vector2<f64>,
    /// Half the platform's sides (m).
    pub platform_half: Vector2<f64>,
    /// The opening of the fingers for a grasp, for the clearance a layout leaves (m).
    pub finger_opening: f64,
    /// A finger's footprint, thickness across the grip and width along it (m).
    pub finger: f64,
    /// Room kept from other blocks and from the platform's edge (m): the perception's
    /// error and the push's own drift.
    pub margin: f64,
    /// Gap between the pad and the block's face at the start of the push (m).
    pub standoff: f64,
}

/// One planned push.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nudge {
    /// The block pushed.
    pub block: usize,
    /// The block in front of it that it pushes along, if any.
    pub along: Option<usize>,
    /// Unit direction of the push (world x, y).
    pub direction: Vector2<f64>,
    /// How far the block moves (m).
    pub length: f64,
    /// Where the pad's centre starts (world x, y), `standoff` behind the face.
    pub pad_start: Vector2<f64>,
    /// The widest finger clearance of any grasp in the layout after the push (m).
    pub clearance: f64,
}

/// The corners of a `hx` by `hy` (half sides) rectangle at `centre`, its x axis at `yaw`.
fn rectangle(centre: Vector2<f64>, yaw: f64, hx: f64, hy: f64) -> [Vector2<f64>; 4] {
    let (s, c) = yaw.sin_cos();
    let (u, v) = (Vector2::new(c, s), Vector2::new(-s, c));
    [
        centre - u * hx - v * hy,
        centre + u * hx - v * hy,
        centre + u * hx + v * hy,
        centre - u * hx + v * hy,
    ]
}

/// How far apart two convex quadrilaterals are along the best separating axis of their
/// edges' normals (m): positive, a lower bound of their distance; negative, they overlap
/// by at least that much along every such axis.
///
/// ```
/// use nalgebra::Vector2;
/// use reach_stacking::strategy::nudge::separation;
/// let square = |x: f64| [Vector2::new(x, 0.0), Vector2::new(x + 1.0, 0.0),
///     Vector2::new(x + 1.0, 1.0), Vector2::new(x, 1.0)];
/// assert!((separation(&square(0.0), &square(1.5)) - 0.5).abs() < 1e-12);
/// assert!((separation(&square(0.0), &square(0.75)) + 0.25).abs() < 1e-12);
/// ```
pub fn separation(a: &[Vector2<f64>; 4], b: &[Vector2<f64>; 4]) -> f64 {
    let mut best = f64::NEG_INFINITY;
    for poly in [a, b] {
        for i in 0..4 {
            let e = poly[(i + 1) % 4] - poly[i];
            let n = Vector2::new(e.y, -e.x).normalize();
            let (alo, ahi) = extent(a, &n);
            let (blo, bhi) = extent(b, &n);
            best = best.max((blo - ahi).max(alo - bhi));
        }
    }
    best
}

fn extent(p: &[Vector2<f64>; 4], n: &Vector2<f64>) -> (f64, f64) {
    p.iter()
        .map(|q| q.dot(n))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| {
            (lo.min(d), hi.max(d))
        })
}

impl NudgeGeometry {
    fn square(&self, centre: Vector2<f64>, yaw: f64) -> [Vector2<f64>; 4] {
        let h = 0.5 * self.block_size;
        rectangle(centre, yaw, h, h)
    }

    /// The widest clearance (m) between the fingers of some grasp and the other blocks in
    /// `blocks`: for every block and both its grasp axes, the least separation of either
    /// finger (at the grasp opening) from any other block; the best of those.
    ///
    /// ```
    /// use nalgebra::Vector2;
    /// use reach_stacking::strategy::nudge::{Footprint, NudgeGeometry};
    /// let g = NudgeGeometry { block_size: 0.05, platform_centre: Vector2::zeros(),
    ///     platform_half: Vector2::new(0.125, 0.125), finger_opening: 0.058, finger: 0.02,
    ///     margin: 0.005, standoff: 0.008 };
    /// let at = |id, x, y| Footprint { id, centre: Vector2::new(x, y), yaw: 0.0 };
    /// // Alone, nothing is in the way.
    /// assert_eq!(g.best_clearance(&[at(0, 0.0, 0.0)]), f64::INFINITY);
    /// // Two blocks 6 cm apart along x: closing along y has room, along x not.
    /// let c = g.best_clearance(&[at(0, 0.0, 0.0), at(1, 0.06, 0.0)]);
    /// assert!(c > 0.01);
    /// ```
    pub fn best_clearance(&self, blocks: &[Footprint]) -> f64 {
        let mut best = f64::NEG_INFINITY;
        for b in blocks {
            for k in 0..2 {
                best = best.max(self.grasp_clearance(b, b.yaw + k as f64 * FRAC_PI_2, blocks));
            }
        }
        best
    }

    /// The clearance of the fingers closing along `axis` (its yaw) on block `b`.
    fn grasp_clearance(&self, b: &Footprint, axis: f64, blocks: &[Footprint]) -> f64 {
        let (s, c) = axis.sin_cos();
        let u = Vector2::new(c, s);
        let offset = 0.5 * self.finger_opening + 0.5 * self.finger;
        let fingers = [1.0, -1.0].map(|side| {
            let h = 0.5 * self.finger;
            rectangle(b.centre + u * (side * offset), axis, h, h)
        });
        blocks
            .iter()
            .filter(|o| o.id != b.id)
            .flat_map(|o| {
                let sq = self.square(o.centre, o.yaw);
                fingers.iter().map(move |f| separation(f, &sq))
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Whether a block's square at `centre` keeps the margin inside the platform.
    fn on_platform(&self, centre: Vector2<f64>, yaw: f64) -> bool {
        let m = self.margin;
        self.square(centre, yaw).iter().all(|p| {
            let d = p - self.platform_centre;
            d.x.abs() <= self.platform_half.x - m && d.y.abs() <= self.platform_half.y - m
        })
    }

    /// Half the extent of block `b` along a line at `yaw` (m): half its side when square
    /// to it, up to half its diagonal.
    fn half_extent(&self, b: &Footprint, yaw: f64) -> f64 {
        let turn = (b.yaw - yaw).rem_euclid(FRAC_PI_2);
        0.5 * self.block_size * (turn.cos() + turn.sin())
    }

    /// The push of block `b` along `direction` by `length` (and of the block right in
    /// front of it, in line and near square to the push, by what is left after their gap),
    /// if the pad's start keeps the margin from every other block, the blocks' sweeps
    /// [`SLIDE_PAST`], and their ends stay the margin inside the platform; with the best
    /// clearance of the layout after it. A block turned to the push is swept as the
    /// rectangle around it.
    fn push(
        &self,
        b: &Footprint,
        direction: Vector2<f64>,
        length: f64,
        blocks: &[Footprint],
    ) -> Option<Nudge> {
        let yaw = direction.y.atan2(direction.x);
        let back = self.half_extent(b, yaw) + self.standoff + 0.5 * PAD_DEPTH;
        let pad_start = b.centre - direction * back;
        let pad = rectangle(pad_start, yaw, 0.5 * PAD_DEPTH, 0.5 * PAD_WIDTH);
        let mut moved = vec![(*b, length)];
        if let Some((front, gap)) = self.in_front(b, direction, length, blocks) {
            moved.push((*front, length - gap));
        }
        let mut after: Vec<Footprint> = blocks.to_vec();
        for (m, travel) in &moved {
            let end = m.centre + direction * *travel;
            if !self.on_platform(end, m.yaw) {
                return None;
            }
            if let Some(f) = after.iter_mut().find(|f| f.id == m.id) {
                f.centre = end;
            }
        }
        let is_moved = |id: usize| moved.iter().any(|(m, _)| m.id == id);
        for o in blocks.iter().filter(|o| !is_moved(o.id)) {
            let sq = self.square(o.centre, o.yaw);
            if separation(&pad, &sq) < self.margin {
                return None;
            }
            for (m, travel) in &moved {
                // A neighbour beside the way (the estimates reaching into each other by
                // no more than the perception's error) is slid past; any other must keep
                // clear of the sweep.
                if self.across_gap(m, o, direction) >= -OVERLAP {
                    continue;
                }
                let sweep = self.sweep(m, direction, *travel);
                let end = self.square(m.centre + direction * *travel, m.yaw);
                if separation(&sweep, &sq) < SLIDE_PAST || separation(&end, &sq) < SLIDE_PAST {
                    return None;
                }
            }
        }
        Some(Nudge {
            block: b.id,
            along: moved.get(1).map(|(m, _)| m.id),
            direction,
            length,
            pad_start,
            clearance: self.best_clearance(&after),
        })
    }

    /// The gap between blocks `m` and `o` across a push along `direction` (m): negative,
    /// one is partly in front of the other.
    fn across_gap(&self, m: &Footprint, o: &Footprint, direction: Vector2<f64>) -> f64 {
        let yaw = direction.y.atan2(direction.x) + FRAC_PI_2;
        let across = Vector2::new(yaw.cos(), yaw.sin());
        (o.centre - m.centre).dot(&across).abs()
            - self.half_extent(m, yaw)
            - self.half_extent(o, yaw)
    }

    /// The rectangle block `m` sweeps moving `travel` along `direction`: around the block
    /// at every point of its way, square to the push.
    fn sweep(&self, m: &Footprint, direction: Vector2<f64>, travel: f64) -> [Vector2<f64>; 4] {
        let yaw = direction.y.atan2(direction.x);
        let along = self.half_extent(m, yaw);
        let across = self.half_extent(m, yaw + FRAC_PI_2);
        let mid = m.centre + direction * (0.5 * travel);
        rectangle(mid, yaw, along + 0.5 * travel, across)
    }

    /// The block `b`'s sweep along `direction` by `length` would meet, with the gap between
    /// them along the push, if it is in line (its centre within a quarter block of `b`'s
    /// line) and near square to the push (within [`SQUARE_TO_PUSH`]); `None` if none is met
    /// or the one met is not so (the push is then refused by the sweep check). Blocks the
    /// estimates put a few millimetres into each other (the perception's error) touch.
    fn in_front<'a>(
        &self,
        b: &Footprint,
        direction: Vector2<f64>,
        length: f64,
        blocks: &'a [Footprint],
    ) -> Option<(&'a Footprint, f64)> {
        let across = Vector2::new(-direction.y, direction.x);
        let yaw = direction.y.atan2(direction.x);
        let sweep = self.sweep(b, direction, length);
        blocks
            .iter()
            .filter(|o| o.id != b.id)
            .filter(|o| separation(&sweep, &self.square(o.centre, o.yaw)) < SLIDE_PAST)
            .filter(|o| (o.centre - b.centre).dot(&across).abs() < 0.25 * self.block_size)
            .filter(|o| {
                let turn = (o.yaw - yaw).rem_euclid(FRAC_PI_2);
                turn.min(FRAC_PI_2 - turn) < SQUARE_TO_PUSH
            })
            .map(|o| {
                let reach = self.half_extent(b, yaw) + self.half_extent(o, yaw);
                (o, (o.centre - b.centre).dot(&direction) - reach)
            })
            .filter(|(_, gap)| *gap >= -OVERLAP && *gap < length)
            .map(|(o, gap)| (o, gap.max(0.0)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Every admissible push of every block along its four face normals by each of
    /// [`PUSH_LENGTHS`], best first: widest clearance afterwards, then the shorter push.
    ///
    /// ```
    /// use nalgebra::Vector2;
    /// use reach_stacking::strategy::nudge::{Footprint, NudgeGeometry};
    /// let g = NudgeGeometry { block_size: 0.05, platform_centre: Vector2::zeros(),
    ///     platform_half: Vector2::new(0.125, 0.125), finger_opening: 0.058, finger: 0.02,
    ///     margin: 0.005, standoff: 0.008 };
    /// // A tight 2 x 2 cluster in the platform's middle, 5 mm gaps.
    /// let at = |id, x: f64, y: f64| Footprint { id, centre: Vector2::new(x, y), yaw: 0.0 };
    /// let cluster = [at(0, -0.0275, -0.0275), at(1, 0.0275, -0.0275),
    ///     at(2, -0.0275, 0.0275), at(3, 0.0275, 0.0275)];
    /// // No finger fits anywhere; the best push (one block pushing the one in front of it
    /// // along, as nothing gets behind a block from the cluster's inside) makes room.
    /// assert!(g.best_clearance(&cluster) < 0.0);
    /// let best = g.pushes(&cluster)[0];
    /// assert!(best.along.is_some() && best.clearance > 0.005);
    /// ```
    pub fn pushes(&self, blocks: &[Footprint]) -> Vec<Nudge> {
        let mut out = Vec::new();
        for b in blocks {
            for direction in self.directions(b, blocks) {
                for length in PUSH_LENGTHS {
                    out.extend(self.push(b, direction, length, blocks));
                }
            }
        }
        out.sort_by(|a, b| {
            b.clearance
                .total_cmp(&a.clearance)
                .then(a.length.total_cmp(&b.length))
        });
        out
    }

    /// The directions block `b` may be pushed in: its four face normals, and those of the
    /// blocks near it (a block whose estimate is turned a little from its neighbours' is
    /// pushed square to them, the pad turning it as it goes), each once.
    fn directions(&self, b: &Footprint, blocks: &[Footprint]) -> Vec<Vector2<f64>> {
        let near = 2.0 * self.block_size;
        let mut yaws: Vec<f64> = Vec::new();
        let own = std::iter::once(b);
        let others = blocks
            .iter()
            .filter(|o| o.id != b.id && (o.centre - b.centre).norm() < near);
        for f in own.chain(others) {
            let base = f.yaw.rem_euclid(FRAC_PI_2);
            let fresh = yaws.iter().all(|y| {
                let d = (y - base).rem_euclid(FRAC_PI_2);
                d.min(FRAC_PI_2 - d) > SAME_DIRECTION
            });
            if fresh && (f.id == b.id || self.turn_to(b, base) < SQUARE_TO_PUSH * 2.0) {
                yaws.push(base);
            }
        }
        yaws.iter()
            .flat_map(|y| (0..4).map(move |k| y + k as f64 * FRAC_PI_2))
            .map(|y| Vector2::new(y.cos(), y.sin()))
            .collect()
    }

    /// How far block `b` is turned from being square to a line at `yaw` (rad).
    fn turn_to(&self, b: &Footprint, yaw: f64) -> f64 {
        let turn = (b.yaw - yaw).rem_euclid(FRAC_PI_2);
        turn.min(FRAC_PI_2 - turn)
    }
}

/// Nudges the static task makes at most in one match.
pub(crate) const MAX_NUDGES: usize = 6;
/// Heights of the fingertips above the platform during a push (m), lowest first: the
/// lowest at which the hand's model clears the pushed block's top and its neighbours'. A
/// block pushed at height `h` slides rather than tips while `mu * h < size / 2` (`mu` the
/// platform's friction, 0.6: the simulator takes the lesser of two surfaces'), so the
/// highest keeps `h` under 0.042 m.
const PUSH_TIP_HEIGHTS: [f64; 4] = [0.024, 0.032, 0.037, 0.041];
/// Room kept from the other blocks and the platform's edge (m).
const PUSH_MARGIN: f64 = 0.006;
/// Gap between the pad and the face at the push's start (m).
const PUSH_STANDOFF: f64 = 0.014;
/// Planned pushes tried in the 3-D model before giving up.
const PUSH_TRIES: usize = 64;
/// The push's tool speed: slow, so the block slides along without jumping.
const PUSH_SPEED: LineSpeed = LineSpeed {
    speed: 0.04,
    acceleration: 0.2,
};

/// A push planned in 3-D: the joints above its start, the descent and the push.
struct PushPlan {
    nudge: Nudge,
    q_above: [f64; ARM_DOF],
    descent: SampledTrajectory,
    push: SampledTrajectory,
}

impl Player {
    /// The planner's geometry for the static platform.
    fn nudge_geometry(&self) -> NudgeGeometry {
        NudgeGeometry {
            block_size: self.layout.block_size,
            platform_centre: self.layout.static_platform,
            platform_half: self.layout.platform_half,
            finger_opening: self.motion.options().narrow_finger_width,
            finger: FINGER_THICKNESS,
            margin: PUSH_MARGIN,
            standoff: PUSH_STANDOFF,
        }
    }

    /// When no grasp is free: pushes one of `blocks` with the closed gripper where the
    /// layout afterwards leaves the fingers the most room, the first such push whose
    /// motions the 3-D model finds clear. `false` if none does (nothing moved).
    ///
    /// # Errors
    /// [`TaskError`] when a device fails or a planned motion is refused.
    pub(crate) fn nudge<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        blocks: &[BlockEstimate],
    ) -> Result<bool, TaskError> {
        let mut phase = self.begin(&robot.clock);
        let footprints: Vec<Footprint> = blocks
            .iter()
            .map(|b| Footprint {
                id: b.id,
                centre: b.pose.translation.vector.xy(),
                yaw: face_yaw(&b.pose.rotation),
            })
            .collect();
        let pushes = self.nudge_geometry().pushes(&footprints);
        let plan = Self::compute(&mut phase, || self.plan_push(blocks, &pushes))?;
        let Some(plan) = plan else {
            let note = format!("{} pushes, none clear in 3-D", pushes.len());
            self.end(&robot.clock, phase, Phase::Nudge, None, note);
            return Ok(false);
        };
        let n = plan.nudge;
        let block = Some(n.block);
        let note = format!(
            "block {}{} {:.0} mm towards {:.0} deg (then {:.1} mm of room)",
            n.block,
            n.along
                .map_or(String::new(), |a| format!(" (with block {a})")),
            1e3 * n.length,
            n.direction.y.atan2(n.direction.x).to_degrees(),
            1e3 * n.clearance
        );
        self.end(&robot.clock, phase, Phase::Nudge, block, note.clone());
        self.event(&robot.clock, format!("nudge: {note}"));
        let name = block_name(n.block);
        // The approach with the fingers closing (inside the narrow model's).
        self.motion.set_enabled(&name, true)?;
        self.move_to(robot, Phase::Approach, block, &plan.q_above, Some(0.0))?;
        self.run_planned(robot, Phase::Descend, block, plan.descent)?;
        let along = n.along.map(block_name);
        for n in std::iter::once(&name).chain(along.as_ref()) {
            self.motion.set_enabled(n, false)?;
        }
        self.run_planned(robot, Phase::Nudge, block, plan.push)?;
        self.retreat_from_push(robot, block)?;
        for n in std::iter::once(&name).chain(along.as_ref()) {
            self.motion.set_enabled(n, true)?;
        }
        self.motion.set_closed_fingers(false)?;
        Ok(true)
    }

    /// Takes the closed fingers up from the push's end: straight up at the usual speed,
    /// else slowly (a line near the arm's limits may only time slowly), else the
    /// planner's move to the joints above.
    ///
    /// # Errors
    /// [`TaskError`] when a device fails or no motion up plans.
    fn retreat_from_push<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        block: Option<usize>,
    ) -> Result<(), TaskError> {
        let q = Self::joints(&mut robot.arm)?;
        let tool = self.motion.tool_pose(&q)?;
        let up = Isometry3::from_parts(
            above(&tool.translation.vector, self.options.approach_height).into(),
            tool.rotation,
        );
        for speed in [self.options.line, PUSH_SPEED] {
            let planned = self.motion.plan_line(&q, &up, speed, "retreat");
            if let Ok(trajectory) = planned {
                self.log_move(&robot.clock, Phase::Retreat, block);
                return self.run_planned(robot, Phase::Retreat, block, trajectory);
            }
        }
        let q_up = self
            .motion
            .solve_top_down(&up)
            .ok_or(TaskError::Unreachable { what: "retreat" })?;
        self.move_to(robot, Phase::Retreat, block, &q_up, None)
    }

    /// Runs a planned trajectory as a logged phase.
    fn run_planned<A: Arm, G: Gripper, D: BlockDetector, C: Clock>(
        &mut self,
        robot: &mut Robot<A, G, D, C>,
        kind: Phase,
        block: Option<usize>,
        trajectory: SampledTrajectory,
    ) -> Result<(), TaskError> {
        use crate::trajectory::JointTrajectory;
        let phase = self.begin(&robot.clock);
        let note = format!("{:.2} s", trajectory.duration());
        Self::run_motion(robot, Box::new(trajectory), None)?;
        self.end(&robot.clock, phase, kind, block, note);
        Ok(())
    }

    /// The first of `pushes` (at most [`PUSH_TRIES`]) whose motions are clear with the
    /// closed fingers: the joints above the pad's start, the straight descent to it among
    /// every block, the straight push with the pushed block left out. Leaves the
    /// closed model on (and every block in) if one is found.
    fn plan_push(
        &mut self,
        blocks: &[BlockEstimate],
        pushes: &[Nudge],
    ) -> Result<Option<PushPlan>, TaskError> {
        let obstacles: Vec<BlockObstacle> = blocks
            .iter()
            .map(|b| block_obstacle(b.id, &b.pose))
            .collect();
        self.set_obstacles(&obstacles)?;
        self.motion.set_closed_fingers(true)?;
        let tip = FINGER_BASE + FINGER_LENGTH - PANDA_TCP_OFFSET;
        for nudge in pushes.iter().take(PUSH_TRIES) {
            let yaw = nudge.direction.y.atan2(nudge.direction.x);
            for height in PUSH_TIP_HEIGHTS {
                let z = self.layout.platform_top + height + tip;
                for turn in [0.0, PI] {
                    if let Some(plan) = self.plan_one_push(nudge, wrap_angle(yaw + turn), z)? {
                        return Ok(Some(plan));
                    }
                }
            }
        }
        self.motion.set_closed_fingers(false)?;
        Ok(None)
    }

    /// One push with the tool at `yaw` and height `z`, if its motions are clear.
    fn plan_one_push(
        &mut self,
        nudge: &Nudge,
        yaw: f64,
        z: f64,
    ) -> Result<Option<PushPlan>, TaskError> {
        let at = |xy: Vector2<f64>, dz: f64| top_down(&Vector3::new(xy.x, xy.y, z + dz), yaw);
        let start = at(nudge.pad_start, 0.0);
        let above_start = at(nudge.pad_start, self.options.approach_height);
        let end_xy = nudge.pad_start + nudge.direction * (PUSH_STANDOFF + nudge.length);
        let end = at(end_xy, 0.0);
        let Some(q_above) = self.motion.solve_top_down(&above_start) else {
            return Ok(None);
        };
        if !self.motion.is_free(&q_above) {
            return Ok(None);
        }
        let line = self.options.line;
        let Ok(descent) = self
            .motion
            .plan_line(&q_above, &start, line, "nudge descent")
        else {
            return Ok(None);
        };
        let Some(q_start) = descent.samples().last().copied() else {
            return Ok(None);
        };
        let names: Vec<String> = std::iter::once(nudge.block)
            .chain(nudge.along)
            .map(block_name)
            .collect();
        for n in &names {
            self.motion.set_enabled(n, false)?;
        }
        let push = self.motion.plan_line(&q_start, &end, PUSH_SPEED, "nudge");
        for n in &names {
            self.motion.set_enabled(n, true)?;
        }
        Ok(push.ok().map(|push| PushPlan {
            nudge: *nudge,
            q_above,
            descent,
            push,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geometry() -> NudgeGeometry {
        NudgeGeometry {
            block_size: 0.0508,
            platform_centre: Vector2::new(0.562, 1.159),
            platform_half: Vector2::new(0.125, 0.125),
            finger_opening: 0.058,
            finger: 0.02,
            margin: 0.005,
            standoff: 0.008,
        }
    }

    #[test]
    fn separation_of_rotated_squares_matches_the_corner_distance() {
        // A square turned 45 degrees, its corner 1 cm from an upright one's face.
        let g = geometry();
        let h = 0.5 * g.block_size;
        let a = g.square(Vector2::zeros(), 0.0);
        let x = h + 0.01 + h * std::f64::consts::SQRT_2;
        let b = g.square(Vector2::new(x, 0.0), std::f64::consts::FRAC_PI_4);
        assert!((separation(&a, &b) - 0.01).abs() < 1e-12);
        assert!((separation(&b, &a) - 0.01).abs() < 1e-12);
    }

    #[test]
    fn no_push_leaves_the_platform_or_runs_into_a_block() {
        let g = geometry();
        let c = g.platform_centre;
        // One block near the +x edge, another right behind it (-x).
        let edge = Footprint {
            id: 0,
            centre: c + Vector2::new(0.125 - 0.0254 - 0.01, 0.0),
            yaw: 0.0,
        };
        let behind = Footprint {
            id: 1,
            centre: edge.centre - Vector2::new(0.0558, 0.0),
            yaw: 0.0,
        };
        let pushes = g.pushes(&[edge, behind]);
        assert!(!pushes.is_empty());
        for p in &pushes {
            let b = if p.block == 0 { edge } else { behind };
            let end = b.centre + p.direction * p.length;
            assert!(g.on_platform(end, b.yaw), "{p:?}");
            // Block 0 has 1 cm to the edge: nothing pushes it (or pushes 1 into it) along +x.
            assert!(p.direction.x < 0.5, "{p:?}");
            // Block 0 along -x pushes block 1 along (in line, 5 mm behind it).
            if p.block == 0 && p.direction.x < -0.5 {
                assert_eq!(p.along, Some(1), "{p:?}");
            }
        }
        // Sideways pushes of either block alone exist.
        assert!(
            pushes
                .iter()
                .any(|p| p.along.is_none() && p.direction.y.abs() > 0.5)
        );
    }

    #[test]
    fn a_cluster_seen_through_a_noisy_camera_still_has_pushes() {
        // The cluster in the platform's +x +y corner as the real camera's estimates put it:
        // 1-2 mm closer than the true 5 mm gaps, block 1 turned 9 degrees from its
        // neighbours (the true blocks are within 3 degrees).
        let g = geometry();
        let c = g.platform_centre;
        let at = |id, x: f64, y: f64, deg: f64| Footprint {
            id,
            centre: c + Vector2::new(x, y),
            yaw: deg.to_radians(),
        };
        let blocks = [
            at(0, 0.0146, 0.0180, 90.0),
            at(1, 0.0691, 0.0173, 80.8),
            at(2, 0.0137, 0.0715, 1.4),
            at(3, 0.0724, 0.0735, 89.8),
        ];
        assert!(g.best_clearance(&blocks) < 0.0);
        let pushes = g.pushes(&blocks);
        let best = pushes.first().copied().expect("a push");
        assert!(best.clearance > 0.015, "{best:?}");
        for p in &pushes {
            // The pushed block ends on the platform.
            let b = blocks[p.block];
            assert!(
                g.on_platform(b.centre + p.direction * p.length, b.yaw),
                "{p:?}"
            );
        }
        // Block 1 is pushed square to block 0 (along -x), not along its own turned face.
        assert!(
            pushes
                .iter()
                .any(|p| p.block == 1 && p.along == Some(0) && p.direction.x < -0.999),
            "{pushes:?}"
        );
    }

    #[test]
    fn a_neighbour_beside_the_way_is_slid_past_but_one_in_front_is_not() {
        let g = geometry();
        let c = g.platform_centre;
        let at = |id, x: f64, y: f64| Footprint {
            id,
            centre: c + Vector2::new(x, y),
            yaw: 0.0,
        };
        let pushed = at(0, 0.0, 0.0);
        // Beside it in y, the estimates 2 mm into each other: still slid past along x.
        let beside = at(1, 0.0, 0.0508 - 0.002);
        let plus_x = Vector2::new(1.0, 0.0);
        assert!(g.push(&pushed, plus_x, 0.03, &[pushed, beside]).is_some());
        // Half a block into the way in front, 1 cm ahead: refused (not in line to push it
        // along, not beside the way).
        let ahead = at(1, 0.0508 + 0.01, 0.025);
        assert!(g.push(&pushed, plus_x, 0.03, &[pushed, ahead]).is_none());
        // In line 1 cm ahead: pushed along by what is left after the gap.
        let in_line = at(1, 0.0508 + 0.01, 0.0);
        let n = g.push(&pushed, plus_x, 0.03, &[pushed, in_line]).unwrap();
        assert_eq!(n.along, Some(1));
    }
}
