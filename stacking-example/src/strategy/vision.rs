//! Detections the task can trust under noise, bias and dropouts.
//!
//! The seed's competition was lost to a z error of its vision. The camera's depth is its
//! weakest reading (about 1 cm of noise on a real AprilTag pipeline, and a bias that can
//! drift); its bearing is much better. So:
//!
//! - A block resting on a surface of known height (a platform, the turntable) takes its z
//!   from the geometry, never from the camera, and its x, y from where the ray from the
//!   camera through the detection meets that height: the depth, its noise and any bias
//!   along the ray drop out entirely.
//! - Every such detection is also a measurement of the camera's error: the detected height
//!   minus the known one is `b_z + r_z b_d` for a constant error `b_z` in world z and
//!   `b_d` along the viewing ray (whose unit vector has the vertical component `r_z`).
//!   A robust least-squares fit of the two over the recent detections (rays at different
//!   angles tell them apart; a weak prior splits them while the angles are alike) is taken
//!   out of every detection before anything else: learnt from the static blocks at the
//!   first look, sharpened by the turntable's, and applied to the tower's blocks too,
//!   whose heights tell how many layers really stand.
//! - A block's yaw is the circular mean of its face yaw (modulo a quarter turn) over the
//!   frames that saw it, and its position the mean of theirs.

use crate::hardware::Detection;
use crate::strategy::layout::CameraModel;
use crate::strategy::perception::{BlockEstimate, face_yaw, world_from_block};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use std::f64::consts::FRAC_PI_2;

/// Largest z error a sample of the bias may show (m): beyond it the block is not where it
/// was assumed to rest (on another block, tipped), not a bias.
const MAX_BIAS_SAMPLE: f64 = 0.045;
/// Samples of the z error kept for the fit.
const BIAS_WINDOW: usize = 400;
/// Samples needed before the fit replaces the prior of no error.
const MIN_BIAS_SAMPLES: usize = 3;
/// The prior's spread of each bias (m): weak, it only splits the two while every ray
/// comes down at about the same angle.
const BIAS_PRIOR: f64 = 0.05;
/// Residual beyond which a sample's weight falls off in the fit (m; Huber's threshold).
const BIAS_HUBER: f64 = 0.01;

/// One detection in the world: the block's pose as reported and the camera's centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sighting {
    /// The block's tag.
    pub id: usize,
    /// The detected pose in the world, uncorrected.
    pub pose: Isometry3<f64>,
    /// The camera's centre in the world when it saw it.
    pub camera: Vector3<f64>,
}

/// The camera as the task uses it: calibration, intrinsics, and the z error learnt so far.
#[derive(Clone, Debug, PartialEq)]
pub struct Vision {
    ee_from_camera: Isometry3<f64>,
    camera: CameraModel,
    /// (vertical component of the unit ray, z error) of recent sightings at rest.
    samples: Vec<(f64, f64)>,
    next: usize,
    /// Constant error in world z (m).
    z_bias: f64,
    /// Constant error along the viewing ray (m).
    depth_bias: f64,
}

impl Vision {
    /// A camera at `ee_from_camera` (its calibration) with intrinsics `camera`.
    pub fn new(ee_from_camera: &Isometry3<f64>, camera: CameraModel) -> Vision {
        Vision {
            ee_from_camera: *ee_from_camera,
            camera,
            samples: Vec::new(),
            next: 0,
            z_bias: 0.0,
            depth_bias: 0.0,
        }
    }

    /// The calibration.
    pub fn ee_from_camera(&self) -> &Isometry3<f64> {
        &self.ee_from_camera
    }

    /// The intrinsics.
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// The camera's constant error in world z learnt so far (m; positive: blocks look
    /// higher than they are).
    pub fn z_bias(&self) -> f64 {
        self.z_bias
    }

    /// The camera's constant error along its viewing ray learnt so far (m; positive:
    /// blocks look farther than they are).
    pub fn depth_bias(&self) -> f64 {
        self.depth_bias
    }

    /// The detections of one frame in the world, the tool at `world_from_ee`.
    pub fn sightings(
        &self,
        world_from_ee: &Isometry3<f64>,
        detections: &[Detection],
    ) -> Vec<Sighting> {
        let camera = (world_from_ee * self.ee_from_camera).translation.vector;
        detections
            .iter()
            .map(|d| Sighting {
                id: d.id,
                pose: world_from_block(world_from_ee, &self.ee_from_camera, &d.camera_from_block),
                camera,
            })
            .collect()
    }

    /// Whether the camera at `world_from_ee` sees a block centred at `p` (world) with
    /// `inset` pixels to spare.
    pub fn in_view(&self, world_from_ee: &Isometry3<f64>, p: &Vector3<f64>, inset: f64) -> bool {
        let camera_from_world = (world_from_ee * self.ee_from_camera).inverse();
        self.camera.sees(
            &(camera_from_world * nalgebra::Point3::from(*p)).coords,
            inset,
        )
    }

    /// Learns from a sighting of a block believed to rest with its centre at `rest_z`.
    /// Returns whether it was taken (a z error too large to be a bias is not).
    pub fn learn_rest(&mut self, s: &Sighting, rest_z: f64) -> bool {
        let error = s.pose.translation.z - rest_z;
        let Some(ray) = (s.pose.translation.vector - s.camera).try_normalize(1e-9) else {
            return false;
        };
        if error.is_nan() || error.abs() > MAX_BIAS_SAMPLE {
            return false;
        }
        if self.samples.len() < BIAS_WINDOW {
            self.samples.push((ray.z, error));
        } else {
            self.samples[self.next] = (ray.z, error);
            self.next = (self.next + 1) % BIAS_WINDOW;
        }
        if self.samples.len() >= MIN_BIAS_SAMPLES {
            (self.depth_bias, self.z_bias) =
                fit_biases(&self.samples, self.depth_bias, self.z_bias);
        }
        true
    }

    /// The sighting with the learnt errors taken out.
    pub fn corrected(&self, s: &Sighting) -> Isometry3<f64> {
        let mut pose = s.pose;
        let p = pose.translation.vector;
        let ray = (p - s.camera)
            .try_normalize(1e-9)
            .unwrap_or_else(Vector3::zeros);
        pose.translation.vector = p - ray * self.depth_bias - Vector3::z() * self.z_bias;
        pose
    }

    /// The pose of a block known to rest at `rest_z`: its x, y where the ray from the camera
    /// through the (corrected) detection meets that height, its z that height, its rotation
    /// as detected.
    pub fn on_plane(&self, s: &Sighting, rest_z: f64) -> Isometry3<f64> {
        let p = self.corrected(s).translation.vector;
        let ray = p - s.camera;
        let mut position = Vector3::new(p.x, p.y, rest_z);
        // A ray that does not come down onto the plane (never from a camera over the
        // table) keeps the detected x, y.
        if ray.z < -1e-6 {
            let t = (rest_z - s.camera.z) / ray.z;
            if t > 0.0 {
                position = s.camera + ray * t;
                position.z = rest_z;
            }
        }
        Isometry3::from_parts(position.into(), s.pose.rotation)
    }
}

/// The depth and z biases `(b_d, b_z)` that best explain the z errors `e = b_z + r_z b_d`
/// of `samples` `(r_z, e)`: a few reweighted least-squares steps (Huber weights, from the
/// last estimate) with a weak prior of no bias.
fn fit_biases(samples: &[(f64, f64)], depth: f64, z: f64) -> (f64, f64) {
    let (mut bd, mut bz) = (depth, z);
    let prior = 1.0 / (BIAS_PRIOR * BIAS_PRIOR);
    for _ in 0..4 {
        // Normal equations of [r_z 1] [b_d b_z]^T = e.
        let (mut a11, mut a12, mut a22, mut y1, mut y2) = (prior, 0.0, prior, 0.0, 0.0);
        for &(r, e) in samples {
            let residual = e - bz - r * bd;
            let w = if residual.abs() <= BIAS_HUBER {
                1.0
            } else {
                BIAS_HUBER / residual.abs()
            } / (BIAS_HUBER * BIAS_HUBER);
            a11 += w * r * r;
            a12 += w * r;
            a22 += w;
            y1 += w * r * e;
            y2 += w * e;
        }
        let det = a11 * a22 - a12 * a12;
        if det.is_nan() || det.abs() <= 1e-12 {
            break;
        }
        bd = (a22 * y1 - a12 * y2) / det;
        bz = (a11 * y2 - a12 * y1) / det;
    }
    (bd, bz)
}

/// The circular mean of face yaws (period a quarter turn), in [0, pi/2), from the sums of
/// `cos 4 yaw` and `sin 4 yaw`.
pub fn mean_face_yaw(cos_sum: f64, sin_sum: f64) -> f64 {
    (sin_sum.atan2(cos_sum) / 4.0).rem_euclid(FRAC_PI_2)
}

/// `rotation` turned about the world's z so that its face yaw becomes `yaw`.
pub fn with_face_yaw(rotation: &UnitQuaternion<f64>, yaw: f64) -> UnitQuaternion<f64> {
    let mut turn = (yaw - face_yaw(rotation)).rem_euclid(FRAC_PI_2);
    if turn > 0.5 * FRAC_PI_2 {
        turn -= FRAC_PI_2;
    }
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn) * rotation
}

/// Blocks of several frames merged: each block's position averaged over the frames that
/// saw it, its yaw the circular mean of theirs, its face up from the first.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameMerge {
    blocks: Vec<Merged>,
    /// Frames added.
    pub frames: usize,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Merged {
    id: usize,
    first: UnitQuaternion<f64>,
    sum: Vector3<f64>,
    cos4: f64,
    sin4: f64,
    weight: f64,
    count: usize,
    /// Sum and sum of squares of the single frames' x, y (the scatter of the detections).
    raw: (nalgebra::Vector2<f64>, f64, usize),
}

impl FrameMerge {
    /// Counts one frame.
    pub fn next_frame(&mut self) {
        self.frames += 1;
    }

    /// Adds one block's pose from the current frame.
    pub fn add(&mut self, id: usize, pose: &Isometry3<f64>) {
        self.add_weighted(id, pose, 1.0);
        let p = pose.translation.vector.xy();
        if let Some(b) = self.blocks.iter_mut().find(|b| b.id == id) {
            b.raw.0 += p;
            b.raw.1 += p.norm_squared();
            b.raw.2 += 1;
        }
    }

    /// The scatter of block `id`'s single-frame x, y: the standard deviation per axis
    /// (m); `None` before two frames.
    pub fn spread(&self, id: usize) -> Option<f64> {
        let b = self.blocks.iter().find(|b| b.id == id)?;
        let (sum, sq, n) = b.raw;
        if n < 2 {
            return None;
        }
        let n = n as f64;
        let var = (sq - sum.norm_squared() / n) / (n - 1.0);
        Some((0.5 * var.max(0.0)).sqrt())
    }

    /// Adds a pose that counts as `weight` frames (an earlier estimate of that many).
    pub fn add_weighted(&mut self, id: usize, pose: &Isometry3<f64>, weight: f64) {
        let yaw = 4.0 * face_yaw(&pose.rotation);
        let p = pose.translation.vector * weight;
        let (c, s) = (weight * yaw.cos(), weight * yaw.sin());
        match self.blocks.iter_mut().find(|b| b.id == id) {
            Some(b) => {
                b.sum += p;
                b.cos4 += c;
                b.sin4 += s;
                b.weight += weight;
                b.count += 1;
            }
            None => self.blocks.push(Merged {
                id,
                first: pose.rotation,
                sum: p,
                cos4: c,
                sin4: s,
                weight,
                count: 1,
                raw: (nalgebra::Vector2::zeros(), 0.0, 0),
            }),
        }
    }

    /// Whether block `id` was seen.
    pub fn has(&self, id: usize) -> bool {
        self.blocks.iter().any(|b| b.id == id)
    }

    /// How often block `id` was added.
    pub fn count(&self, id: usize) -> usize {
        self.blocks
            .iter()
            .find(|b| b.id == id)
            .map_or(0, |b| b.count)
    }

    /// The total weight of block `id`'s poses (frames).
    pub fn weight(&self, id: usize) -> f64 {
        self.blocks
            .iter()
            .find(|b| b.id == id)
            .map_or(0.0, |b| b.weight)
    }

    /// Every block seen, merged, in the order first seen.
    pub fn estimates(&self) -> Vec<BlockEstimate> {
        self.blocks
            .iter()
            .map(|b| BlockEstimate {
                id: b.id,
                pose: Isometry3::from_parts(
                    (b.sum / b.weight).into(),
                    with_face_yaw(&b.first, mean_face_yaw(b.cos4, b.sin4)),
                ),
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::strategy::perception::top_down;

    fn vision() -> Vision {
        let camera = CameraModel {
            focal: 494.0,
            width: 800.0,
            height: 448.0,
            margin: 0.025,
        };
        Vision::new(&reach_collision::panda::sim_ee_from_camera(), camera)
    }

    #[test]
    fn a_depth_error_drops_out_on_a_known_plane() {
        let v = vision();
        let tool = top_down(&Vector3::new(0.5, 0.1, 0.5), 0.3);
        let camera = (tool * v.ee_from_camera()).translation.vector;
        let truth = Vector3::new(0.56, 0.14, 0.2254);
        // 2 cm too far along the ray.
        let seen = truth + (truth - camera).normalize() * 0.02;
        let s = Sighting {
            id: 1,
            pose: Isometry3::translation(seen.x, seen.y, seen.z),
            camera,
        };
        let p = v.on_plane(&s, 0.2254).translation.vector;
        assert!((p - truth).norm() < 1e-12, "{p} vs {truth}");
    }

    #[test]
    fn a_z_bias_is_learnt_from_blocks_at_rest() {
        let mut v = vision();
        for k in 0..9 {
            let s = Sighting {
                id: k,
                pose: Isometry3::translation(0.5, 0.1 * k as f64, 0.2254 + 0.02 + 1e-4 * k as f64),
                camera: Vector3::new(0.5, 0.0, 0.6),
            };
            assert!(v.learn_rest(&s, 0.2254));
        }
        // All rays straight down: the prior splits the error between the two biases, and
        // together they account for it.
        let down = v.corrected(&Sighting {
            id: 0,
            pose: Isometry3::translation(0.5, 0.0, 0.2254 + 0.0204),
            camera: Vector3::new(0.5, 0.0, 0.6),
        });
        assert!(
            (down.translation.z - 0.2254).abs() < 2e-3,
            "{}",
            down.translation.z
        );
        let far = Sighting {
            id: 9,
            pose: Isometry3::translation(0.5, 0.1, 0.2254 + 0.0508),
            camera: Vector3::new(0.5, 0.0, 0.6),
        };
        assert!(!v.learn_rest(&far, 0.2254), "a block on a block is no bias");
    }

    #[test]
    fn rays_at_different_angles_tell_a_depth_bias_from_a_z_bias() {
        let mut v = vision();
        let camera = Vector3::new(0.0, 0.0, 0.6);
        for k in 0..120 {
            let truth = Vector3::new(
                -0.3 + 0.015 * (k % 40) as f64,
                0.05 * (k / 40) as f64,
                0.2254,
            );
            let ray = (truth - camera).normalize();
            let seen = truth + ray * 0.02;
            let s = Sighting {
                id: k,
                pose: Isometry3::translation(seen.x, seen.y, seen.z),
                camera,
            };
            v.learn_rest(&s, 0.2254);
        }
        assert!((v.depth_bias() - 0.02).abs() < 2e-3, "{}", v.depth_bias());
        assert!(v.z_bias().abs() < 2e-3, "{}", v.z_bias());
    }

    #[test]
    fn face_yaws_average_across_the_quarter_turn() {
        let mut m = FrameMerge::default();
        for yaw in [0.02, FRAC_PI_2 - 0.02, 0.01, FRAC_PI_2 - 0.01] {
            m.add(3, &Isometry3::rotation(Vector3::z() * yaw));
        }
        let [b] = m.estimates()[..] else {
            panic!("one block");
        };
        let yaw = face_yaw(&b.pose.rotation);
        assert!(yaw < 1e-9 || FRAC_PI_2 - yaw < 1e-9, "mean yaw {yaw}");
    }
}
