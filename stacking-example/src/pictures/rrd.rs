//! The world as a rerun recording (`.rrd`), from a record's frames (feature `rerun`).
//!
//! Entities, in the viewer's 3-D space (z up, metres, the world frame):
//!
//! - `world/env/*`: the tables, platforms and the turntable's column (static boxes and a
//!   cylinder); `world/turntable`: the disc, turning with the record's angle.
//! - `world/blocks/{id}`: every block, a box moving with its true pose over sim time (blue
//!   and red static blocks, yellow dynamic ones); its `pose` component holds the pose in
//!   full f64 (`[x, y, z, qx, qy, qz, qw]`), the last one the ground truth the match was
//!   judged on when the recording is of a match just played.
//! - `world/{team}/{link}`: each arm link (`panda_link0` to `panda_hand`) and finger with the
//!   simulator's collision primitives (reach-collision's capsules, the hand's box, the
//!   camera's box, the finger pads), moving with the recorded link poses.
//! - `world/{team}/panda_hand/camera`: the wrist camera, its frustum a pinhole with the
//!   scene's intrinsics.
//! - `world/{team}/detections`: each camera frame's detections, where the detector put them
//!   (green within 3 mm of the truth, orange within 10 mm, red beyond: the noise);
//!   `.../missed`: boxes at the true pose of blocks the strategy expected but the frame
//!   lacked (the dropouts).
//! - `world/{team}/plan`: each planned motion as a line strip of tool positions (joint
//!   moves blue, lines orange, follows purple), from its start; `.../obstacles`: the block
//!   boxes it was planned against.
//! - `world/{team}/tracker`: the turntable fit's centre, every tracked block where the fit
//!   puts it, and the chosen intercept point.
//! - `plots/{team}/gripper_width` (m), `plots/{team}/score` (the tower's score now, ground
//!   truth), `plots/{team}/plan_ms/{kind}` (each move's planning time, ms).
//! - `log/{team}`: text entries for each phase (phase, block, note), each grasp's outcome
//!   and each event.
//!
//! One timeline, `sim_time` (the match's time, a duration in seconds).

use crate::pictures::replay::Replay;
use crate::record::{Frame, RobotFrame};
use crate::scene::{SceneConfig, Team};
use crate::sim::BlockState;
use crate::strategy::log::{
    DetectionFrame, FitRecord, GraspRecord, MoveKind, MoveRecord, PhaseRecord, pose_array,
};
use nalgebra::{Isometry3, Matrix4, Quaternion, Rotation3, Translation3, UnitQuaternion};
use reach_collision::panda::PandaGeometryOptions;
use reach_collision::{Primitive, Shape};
use reach_kinematics::robots;
use rerun::external::arrow::array::{ArrayRef, Float64Array};
use rerun::{RecordingStream, RecordingStreamBuilder};
use std::path::Path;
use std::sync::Arc;
use thiserror::Error;

/// The timeline: the match's time.
pub const TIMELINE: &str = "sim_time";
/// The full-precision pose component of blocks and links (`[x, y, z, qx, qy, qz, qw]`).
pub const POSE: &str = "pose";

/// Why a recording could not be written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RrdError {
    /// The rerun SDK failed (the file could not be created, say).
    #[error(transparent)]
    Rerun(#[from] rerun::RecordingStreamError),
    /// The data could not be flushed to the file.
    #[error("flushing the recording: {0}")]
    Flush(String),
    /// The Panda's collision geometry could not be built.
    #[error(transparent)]
    Geometry(#[from] reach_collision::CollisionError),
    /// Forward kinematics refused a recorded joint vector.
    #[error(transparent)]
    Kinematics(#[from] reach_kinematics::KinematicsError),
}

type Result<T> = std::result::Result<T, RrdError>;

/// Writes `replay` (on `scene`'s world) to `path` as a rerun recording. `end`, if given, is
/// the match's end time and its ground truth blocks, logged in full precision after the
/// last frame.
///
/// # Errors
/// [`RrdError`] if the file or a part of the world cannot be written.
pub fn write(
    path: &Path,
    scene: &SceneConfig,
    replay: &Replay,
    end: Option<(f64, &[BlockState])>,
) -> Result<()> {
    let rec = RecordingStreamBuilder::new("reach-stacking").save(path)?;
    let mut w = Writer::new(rec, scene, replay)?;
    w.statics()?;
    for frame in replay.frames() {
        w.frame(frame)?;
    }
    if let Some((t, blocks)) = end {
        w.rec.set_duration_secs(TIMELINE, t);
        for b in blocks {
            w.block_pose(b.id, &pose_array(&b.pose))?;
        }
    }
    w.rec
        .flush_blocking()
        .map_err(|e| RrdError::Flush(e.to_string()))?;
    Ok(())
}

/// The entity path of block `id`.
pub fn block_entity(id: usize) -> String {
    format!("world/blocks/{id}")
}

/// The entity path of a robot's link.
pub fn link_entity(team: Team, link: &str) -> String {
    format!("world/{}/{link}", team.name())
}

struct Writer<'a> {
    rec: RecordingStream,
    scene: &'a SceneConfig,
    /// The record's frames: the ground truth the detections are measured against.
    frames: &'a [Frame],
    /// Each team's chain (its base where the record has the team's `panda_link0`).
    chains: Vec<(Team, reach_kinematics::Chain, reach_kinematics::ChainData)>,
    teams: Vec<Team>,
}

fn iso(p: &[f64; 7]) -> Isometry3<f64> {
    let q = UnitQuaternion::from_quaternion(Quaternion::new(p[6], p[3], p[4], p[5]));
    Isometry3::from_parts(Translation3::new(p[0], p[1], p[2]), q)
}

fn f32s<const N: usize>(v: [f64; N]) -> [f32; N] {
    v.map(|x| x as f32)
}

fn transform(pose: &Isometry3<f64>) -> rerun::Transform3D {
    let t = pose.translation.vector;
    let q = pose.rotation;
    rerun::Transform3D::from_translation_rotation(
        f32s([t.x, t.y, t.z]),
        rerun::Quaternion::from_xyzw(f32s([q.i, q.j, q.k, q.w])),
    )
}

fn rgb(c: [u8; 3]) -> rerun::Color {
    rerun::Color::from_rgb(c[0], c[1], c[2])
}

fn quat(q: &UnitQuaternion<f64>) -> rerun::Quaternion {
    rerun::Quaternion::from_xyzw(f32s([q.i, q.j, q.k, q.w]))
}

impl<'a> Writer<'a> {
    fn new(rec: RecordingStream, scene: &'a SceneConfig, replay: &'a Replay) -> Result<Self> {
        let mut chains = Vec::new();
        for robot in &replay.frames()[0].robots {
            let base = robot
                .link("panda_link0")
                .map_or_else(Isometry3::identity, |p| iso(&p));
            let chain = robots::panda().with_base(base)?;
            let data = chain.new_data();
            chains.push((robot.team, chain, data));
        }
        Ok(Writer {
            rec,
            scene,
            frames: replay.frames(),
            teams: replay.teams(),
            chains,
        })
    }

    fn statics(&mut self) -> Result<()> {
        self.rec
            .log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        self.environment()?;
        for team in self.teams.clone() {
            self.robot_geometry(team)?;
        }
        Ok(())
    }

    fn environment(&self) -> Result<()> {
        let s = self.scene;
        let [tx, ty, tz] = s.table.size;
        let [px, py, ph] = s.platform.size;
        for team in Team::ALL {
            let t = s.team(team);
            let name = team.name();
            let table = rerun::Boxes3D::from_centers_and_half_sizes(
                [f32s(t.table_center)],
                [f32s([0.5 * tx, 0.5 * ty, 0.5 * tz])],
            )
            .with_colors([rgb([150, 120, 90])])
            .with_fill_mode(rerun::FillMode::Solid);
            self.rec
                .log_static(format!("world/env/table_{name}"), &table)?;
            for (what, [x, y]) in [("static", t.static_platform), ("goal", t.goal_platform)] {
                let platform = rerun::Boxes3D::from_centers_and_half_sizes(
                    [f32s([x, y, 0.5 * ph])],
                    [f32s([0.5 * px, 0.5 * py, 0.5 * ph])],
                )
                .with_colors([rgb([190, 190, 190])])
                .with_fill_mode(rerun::FillMode::Solid)
                .with_labels([format!("{what} platform ({name})")]);
                self.rec
                    .log_static(format!("world/env/{what}_platform_{name}"), &platform)?;
            }
        }
        let tt = &s.turntable;
        let column = tt.top_z - tt.thickness;
        let support =
            rerun::Cylinders3D::from_lengths_and_radii([column as f32], [tt.support_radius as f32])
                .with_centers([f32s([tt.center[0], tt.center[1], 0.5 * column])])
                .with_colors([rgb([120, 120, 120])])
                .with_fill_mode(rerun::FillMode::Solid);
        self.rec
            .log_static("world/env/turntable_support", &support)?;
        let disc =
            rerun::Cylinders3D::from_lengths_and_radii([tt.thickness as f32], [tt.radius as f32])
                .with_colors([rgb([90, 90, 110])])
                .with_fill_mode(rerun::FillMode::Solid);
        self.rec.log_static("world/turntable/disc", &disc)?;
        // A radius drawn on the disc, so its turning shows.
        let mark = rerun::LineStrips3D::new([[
            [0.0, 0.0, 0.5 * tt.thickness as f32 + 1e-3],
            [tt.radius as f32, 0.0, 0.5 * tt.thickness as f32 + 1e-3],
        ]])
        .with_colors([rgb([255, 255, 255])]);
        self.rec.log_static("world/turntable/mark", &mark)?;
        let size = 0.5 * s.blocks.size;
        for b in &self.frames[0].blocks {
            let id = b.id;
            let colour = match b.kind.as_ref() {
                "static_blue" => [40, 90, 220],
                "static_red" => [220, 50, 40],
                _ => [235, 200, 30],
            };
            let cube = rerun::Boxes3D::from_half_sizes([f32s([size; 3])])
                .with_colors([rgb(colour)])
                .with_fill_mode(rerun::FillMode::Solid)
                .with_labels([format!("{id}")]);
            self.rec.log_static(block_entity(id), &cube)?;
        }
        Ok(())
    }

    fn robot_geometry(&self, team: Team) -> Result<()> {
        let c = &self.scene.camera;
        let ee_from_camera = isometry_from_rows(&c.ee_from_camera);
        let options = PandaGeometryOptions {
            finger_width: 2.0 * robots::PANDA_FINGER_TRAVEL,
            ee_from_camera: Some(ee_from_camera),
        };
        let geometry = reach_collision::panda::geometry(&options)?;
        // Each link's bodies; the fingers move on their own in the record, so they are
        // drawn from their own poses below rather than at the model's fixed opening.
        let mut links: Vec<(&str, Vec<Primitive>)> = Vec::new();
        for body in geometry
            .bodies()
            .iter()
            .filter(|b| !b.name.contains("finger"))
        {
            match links.iter_mut().find(|(l, _)| *l == body.link) {
                Some((_, shapes)) => shapes.extend(body.primitives.iter().cloned()),
                None => links.push((body.link.as_str(), body.primitives.clone())),
            }
        }
        for (link, shapes) in &links {
            let path = format!("{}/geometry", link_entity(team, link));
            self.log_primitives(&path, shapes, [235, 235, 235])?;
        }
        let half = self.scene.gripper.finger_size.map(|s| 0.5 * s);
        for (finger, side) in [("panda_leftfinger", 1.0), ("panda_rightfinger", -1.0)] {
            // The pad's inner face on the finger's origin, the pad away from the grip.
            let pad = Primitive::at(Shape::cuboid(half)?, [0.0, side * half[1], 0.0]);
            let path = format!("{}/geometry", link_entity(team, finger));
            self.log_primitives(&path, &[pad], [60, 60, 60])?;
        }
        let hand_from_camera =
            Isometry3::translation(0.0, 0.0, robots::PANDA_TCP_OFFSET) * ee_from_camera;
        let camera = format!("{}/camera", link_entity(team, "panda_hand"));
        self.rec
            .log_static(camera.as_str(), &transform(&hand_from_camera))?;
        let focal = 0.5 * c.width / (0.5 * c.hfov_deg.to_radians()).tan();
        let pinhole = rerun::Pinhole::from_focal_length_and_resolution(
            [focal as f32, focal as f32],
            [c.width as f32, c.height as f32],
        )
        .with_image_plane_distance(0.08);
        self.rec.log_static(format!("{camera}/image"), &pinhole)?;
        Ok(())
    }

    /// Logs `shapes` (in the entity's frame) as rerun primitives under `path`.
    fn log_primitives(&self, path: &str, shapes: &[Primitive], colour: [u8; 3]) -> Result<()> {
        let (mut caps, mut cyls, mut boxes, mut balls) = (vec![], vec![], vec![], vec![]);
        for p in shapes {
            match &p.shape {
                Shape::Capsule {
                    radius,
                    half_length,
                } => caps.push((p.pose, *radius, *half_length)),
                Shape::Cylinder {
                    radius,
                    half_length,
                } => cyls.push((p.pose, *radius, *half_length)),
                Shape::Sphere { radius } => balls.push((p.pose, *radius)),
                Shape::Cuboid { half_extents } => boxes.push((
                    p.pose,
                    f32s([half_extents.x, half_extents.y, half_extents.z]),
                )),
                other => {
                    let (lo, hi) = other.local_aabb();
                    let centre = p.pose * nalgebra::Point3::from(0.5 * (lo.coords + hi.coords));
                    let half = 0.5 * (hi - lo);
                    let pose = Isometry3::from_parts(centre.coords.into(), p.pose.rotation);
                    boxes.push((pose, f32s([half.x, half.y, half.z])));
                }
            }
        }
        let c = rgb(colour);
        if !caps.is_empty() {
            // Rerun's capsule runs from its origin along +z.
            let starts = caps.iter().map(|(pose, _, h)| {
                let s = pose * nalgebra::Point3::new(0.0, 0.0, -h);
                f32s([s.x, s.y, s.z])
            });
            let a = rerun::Capsules3D::from_lengths_and_radii(
                caps.iter().map(|(_, _, h)| (2.0 * h) as f32),
                caps.iter().map(|(_, r, _)| *r as f32),
            )
            .with_translations(starts)
            .with_quaternions(caps.iter().map(|(pose, ..)| quat(&pose.rotation)))
            .with_colors([c]);
            self.rec.log_static(format!("{path}/capsules"), &a)?;
        }
        if !cyls.is_empty() {
            let a = rerun::Cylinders3D::from_lengths_and_radii(
                cyls.iter().map(|(_, _, h)| (2.0 * h) as f32),
                cyls.iter().map(|(_, r, _)| *r as f32),
            )
            .with_centers(cyls.iter().map(|(pose, ..)| {
                let t = pose.translation.vector;
                f32s([t.x, t.y, t.z])
            }))
            .with_quaternions(cyls.iter().map(|(pose, ..)| quat(&pose.rotation)))
            .with_colors([c]);
            self.rec.log_static(format!("{path}/cylinders"), &a)?;
        }
        if !boxes.is_empty() {
            let a = rerun::Boxes3D::from_centers_and_half_sizes(
                boxes.iter().map(|(pose, _)| {
                    let t = pose.translation.vector;
                    f32s([t.x, t.y, t.z])
                }),
                boxes.iter().map(|(_, h)| *h),
            )
            .with_quaternions(boxes.iter().map(|(pose, _)| quat(&pose.rotation)))
            .with_colors([c])
            .with_fill_mode(rerun::FillMode::Solid);
            self.rec.log_static(format!("{path}/boxes"), &a)?;
        }
        if !balls.is_empty() {
            let a = rerun::Ellipsoids3D::from_centers_and_radii(
                balls.iter().map(|(pose, _)| {
                    let t = pose.translation.vector;
                    f32s([t.x, t.y, t.z])
                }),
                balls.iter().map(|(_, r)| *r as f32),
            )
            .with_colors([c])
            .with_fill_mode(rerun::FillMode::Solid);
            self.rec.log_static(format!("{path}/spheres"), &a)?;
        }
        Ok(())
    }

    fn frame(&mut self, f: &Frame) -> Result<()> {
        self.rec.set_duration_secs(TIMELINE, f.t);
        let tt = &self.scene.turntable;
        let disc = Isometry3::from_parts(
            Translation3::new(tt.center[0], tt.center[1], tt.top_z - 0.5 * tt.thickness),
            UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), f.turntable_angle),
        );
        self.rec.log("world/turntable", &transform(&disc))?;
        for b in &f.blocks {
            self.block_pose(b.id, &b.pose)?;
        }
        for tower in &f.towers {
            let path = format!("plots/{}/score", tower.team.name());
            self.rec.log(path, &rerun::Scalars::single(tower.score))?;
        }
        for robot in &f.robots {
            self.robot(f.t, robot)?;
        }
        Ok(())
    }

    /// A block's pose: the box's transform and the full-precision pose.
    fn block_pose(&self, id: usize, pose: &[f64; 7]) -> Result<()> {
        let path = block_entity(id);
        self.rec.log(path.as_str(), &transform(&iso(pose)))?;
        let exact: ArrayRef = Arc::new(Float64Array::from(pose.to_vec()));
        let values = rerun::AnyValues::default().with_component_from_data(POSE, exact);
        self.rec.log(path.as_str(), &values)?;
        Ok(())
    }

    fn robot(&mut self, t: f64, robot: &RobotFrame) -> Result<()> {
        let team = robot.team;
        for (name, pose) in &robot.links {
            self.rec
                .log(link_entity(team, name), &transform(&iso(pose)))?;
        }
        let width = format!("plots/{}/gripper_width", team.name());
        self.rec
            .log(width, &rerun::Scalars::single(robot.gripper_width))?;
        let log = &robot.log;
        for p in &log.phases {
            self.phase(team, p)?;
        }
        for m in &log.moves {
            self.planned(team, m)?;
        }
        for c in &log.camera {
            self.detections(team, c)?;
        }
        for fit in &log.fits {
            self.fit(team, fit)?;
        }
        for g in &log.grasps {
            self.grasp(team, g)?;
        }
        for (time, what) in &log.events {
            self.rec.set_duration_secs(TIMELINE, *time);
            let entry =
                rerun::TextLog::new(format!("event: {what}")).with_level(rerun::TextLogLevel::WARN);
            self.rec.log(format!("log/{}", team.name()), &entry)?;
        }
        self.rec.set_duration_secs(TIMELINE, t);
        Ok(())
    }

    fn phase(&self, team: Team, p: &PhaseRecord) -> Result<()> {
        self.rec.set_duration_secs(TIMELINE, p.start);
        let block = p.block.map_or(String::new(), |b| format!(" block {b}"));
        let text = format!(
            "{}{block} ({:.3} s, planning {:.2} ms): {}",
            p.phase.name(),
            p.end - p.start,
            p.plan_ms,
            p.note
        );
        let entry = rerun::TextLog::new(text).with_level(rerun::TextLogLevel::INFO);
        self.rec.log(format!("log/{}", team.name()), &entry)?;
        Ok(())
    }

    fn grasp(&self, team: Team, g: &GraspRecord) -> Result<()> {
        self.rec.set_duration_secs(TIMELINE, g.time);
        let text = format!(
            "grasp of block {} (try {}): width {:.1} mm, {}",
            g.block,
            g.attempt,
            1e3 * g.width,
            g.outcome.name()
        );
        let entry = rerun::TextLog::new(text).with_level(rerun::TextLogLevel::INFO);
        self.rec.log(format!("log/{}", team.name()), &entry)?;
        Ok(())
    }

    fn planned(&mut self, team: Team, m: &MoveRecord) -> Result<()> {
        self.rec.set_duration_secs(TIMELINE, m.start_time);
        let Some((_, chain, data)) = self.chains.iter_mut().find(|(t, ..)| *t == team) else {
            return Ok(());
        };
        let mut strip = Vec::with_capacity(m.waypoints.len());
        for q in &m.waypoints {
            let tool = chain.forward_kinematics(q, data)?;
            let p = tool.translation.vector;
            strip.push(f32s([p.x, p.y, p.z]));
        }
        let colour = match m.kind {
            MoveKind::Joint => [31, 119, 180],
            MoveKind::Line => [255, 127, 14],
            MoveKind::Follow => [148, 103, 189],
        };
        let label = format!(
            "{} ({}), {:.2} ms",
            m.phase.name(),
            m.kind.name(),
            m.plan_ms
        );
        let path = format!("world/{}/plan", team.name());
        let line = rerun::LineStrips3D::new([strip])
            .with_colors([rgb(colour)])
            .with_radii([0.003f32])
            .with_labels([label]);
        self.rec.log(path.as_str(), &line)?;
        let boxes = rerun::Boxes3D::from_centers_and_half_sizes(
            m.obstacles
                .iter()
                .map(|o| f32s([o.pose[0], o.pose[1], o.pose[2]])),
            m.obstacles.iter().map(|o| f32s(o.half_extents)),
        )
        .with_quaternions(m.obstacles.iter().map(|o| quat(&iso(&o.pose).rotation)))
        .with_labels(m.obstacles.iter().map(|o| o.name.clone()))
        .with_colors([rgb([255, 0, 255])])
        .with_fill_mode(rerun::FillMode::MajorWireframe);
        self.rec.log(format!("{path}/obstacles"), &boxes)?;
        let scalar = format!("plots/{}/plan_ms/{}", team.name(), m.kind.name());
        self.rec.log(scalar, &rerun::Scalars::single(m.plan_ms))?;
        Ok(())
    }

    fn detections(&self, team: Team, c: &DetectionFrame) -> Result<()> {
        self.rec.set_duration_secs(TIMELINE, c.time);
        let path = format!("world/{}/detections", team.name());
        let truth = |id: usize| crate::pictures::plots::true_position(self.frames, id, c.time);
        let mut points = Vec::new();
        let mut colours = Vec::new();
        let mut labels = Vec::new();
        for d in &c.detections {
            let p = [d.pose[0], d.pose[1], d.pose[2]];
            let error = truth(d.id).map(|t| {
                let e: f64 = (0..3).map(|k| (p[k] - t[k]).powi(2)).sum();
                e.sqrt()
            });
            points.push(f32s(p));
            colours.push(rgb(error_colour(error)));
            labels.push(match error {
                Some(e) => format!("{} ({:.1} mm off)", d.id, 1e3 * e),
                None => format!("{}", d.id),
            });
        }
        let seen = rerun::Points3D::new(points)
            .with_colors(colours)
            .with_radii([0.006f32])
            .with_labels(labels);
        self.rec.log(path.as_str(), &seen)?;
        let half = 0.5 * self.scene.blocks.size;
        let missed: Vec<[f32; 3]> = c
            .missed
            .iter()
            .filter_map(|id| truth(*id))
            .map(f32s)
            .collect();
        let boxes = rerun::Boxes3D::from_centers_and_half_sizes(
            missed.iter().copied(),
            missed.iter().map(|_| f32s([half * 1.15; 3])),
        )
        .with_colors([rgb([230, 30, 30])])
        .with_fill_mode(rerun::FillMode::MajorWireframe)
        .with_labels(c.missed.iter().map(|id| format!("missed {id}")));
        self.rec.log(format!("{path}/missed"), &boxes)?;
        Ok(())
    }

    fn fit(&self, team: Team, fit: &FitRecord) -> Result<()> {
        self.rec.set_duration_secs(TIMELINE, fit.time);
        let z = self.scene.turntable.top_z + 0.5 * self.scene.blocks.size;
        let path = format!("world/{}/tracker", team.name());
        let centre = rerun::Points3D::new([f32s([fit.centre[0], fit.centre[1], z])])
            .with_colors([rgb([0, 200, 255])])
            .with_radii([0.008f32])
            .with_labels([format!("centre, {:.4} rad/s", fit.rate)]);
        self.rec.log(format!("{path}/centre"), &centre)?;
        let predicted = rerun::Points3D::new(fit.predictions.iter().map(|p| f32s(p.position)))
            .with_colors([rgb([0, 200, 255])])
            .with_radii([0.005f32])
            .with_labels(
                fit.predictions
                    .iter()
                    .map(|p| format!("{} predicted", p.id)),
            );
        self.rec.log(format!("{path}/predicted"), &predicted)?;
        if let Some(i) = &fit.intercept {
            let point = rerun::Points3D::new([f32s(i.position)])
                .with_colors([rgb([255, 0, 128])])
                .with_radii([0.01f32])
                .with_labels([format!("intercept of {} at {:.2} s", i.id, i.time)]);
            self.rec.log(format!("{path}/intercept"), &point)?;
        }
        Ok(())
    }
}

fn isometry_from_rows(rows: &[[f64; 4]; 4]) -> Isometry3<f64> {
    let m = Matrix4::from_fn(|i, j| rows[i][j]);
    let r = Rotation3::from_matrix(&m.fixed_view::<3, 3>(0, 0).into_owned());
    Isometry3::from_parts(
        Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

fn error_colour(error: Option<f64>) -> [u8; 3] {
    match error {
        Some(e) if e <= 0.003 => [40, 200, 60],
        Some(e) if e <= 0.010 => [255, 160, 0],
        Some(_) => [230, 30, 30],
        None => [200, 200, 200],
    }
}
