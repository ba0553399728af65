//! The simulated wrist camera: a pinhole at `ee_from_camera` on the tool frame, world.md's
//! visibility rule, and a seeded noise model.

use crate::hardware::Detection;
use crate::scene::{NoiseConfig, SceneConfig, Team, isometry_from_rows};
use crate::spawn::BlockId;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::TAU;

/// The camera mount's calibration error for `team`'s robot: a translation of
/// `viewpoint_bias_m` and a rotation of `viewpoint_bias_deg`, in directions drawn from a
/// stream of the world's seed of its own (the noise stream is left as it was).
fn mount_error(scene: &SceneConfig, seed: u64, team: Team) -> Isometry3<f64> {
    let c = &scene.camera;
    let stream = seed ^ 0xCA11_B4A7_0000_0000 ^ (team.index() as u64 + 1);
    let mut rng = ChaCha8Rng::seed_from_u64(stream);
    let mut direction = || {
        let z: f64 = rng.random_range(-1.0..1.0);
        let a: f64 = rng.random_range(0.0..TAU);
        let r = (1.0 - z * z).sqrt();
        Vector3::new(r * a.cos(), r * a.sin(), z)
    };
    let shift = direction() * c.viewpoint_bias_m;
    let axis = direction() * c.viewpoint_bias_deg.to_radians();
    Isometry3::from_parts(
        Translation3::from(shift),
        UnitQuaternion::from_scaled_axis(axis),
    )
}

/// A pinhole camera with square pixels.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Pinhole {
    /// Focal length (px).
    pub(crate) focal: f64,
    pub(crate) width: f64,
    pub(crate) height: f64,
    /// Half size of the square around a block's centre that must be in view (m).
    pub(crate) margin: f64,
}

impl Pinhole {
    /// Whether a block centred at `p` (camera frame) counts as seen: in front of the camera,
    /// with the four points `margin` either side of it in x and y all inside the image.
    pub(crate) fn sees(&self, p: &Point3<f64>) -> bool {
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
                (0.0..=self.width).contains(&u) && (0.0..=self.height).contains(&v)
            })
    }
}

/// One robot's camera: where it is on the hand, what it reports, and its noise.
#[derive(Debug)]
pub(crate) struct SimCamera {
    ee_from_camera: Isometry3<f64>,
    reported_ee_from_camera: Isometry3<f64>,
    pinhole: Pinhole,
    noise: NoiseConfig,
    occlusion: bool,
    rng: ChaCha8Rng,
}

impl SimCamera {
    /// The camera of `team`'s robot; its noise stream derives from the world's seed.
    pub(crate) fn new(scene: &SceneConfig, seed: u64, team: Team) -> Self {
        let c = &scene.camera;
        let calibrated = isometry_from_rows(&c.ee_from_camera);
        let reported = c
            .reported_ee_from_camera
            .as_ref()
            .map_or(calibrated, isometry_from_rows);
        let ee_from_camera = calibrated * mount_error(scene, seed, team);
        let focal = 0.5 * c.width / (0.5 * c.hfov_deg.to_radians()).tan();
        // A stream apart from the spawn's, one per team.
        let stream = seed ^ 0x5EED_CA3E_0000_0000 ^ (team.index() as u64 + 1);
        SimCamera {
            ee_from_camera,
            reported_ee_from_camera: reported,
            pinhole: Pinhole {
                focal,
                width: c.width,
                height: c.height,
                margin: c.margin,
            },
            noise: scene.noise.clone(),
            occlusion: c.occlusion,
            rng: ChaCha8Rng::seed_from_u64(stream),
        }
    }

    /// The calibration the detector reports.
    pub(crate) fn reported_ee_from_camera(&self) -> Isometry3<f64> {
        self.reported_ee_from_camera
    }

    /// Whether hidden blocks go unreported.
    pub(crate) fn occludes(&self) -> bool {
        self.occlusion
    }

    /// The true camera pose for an end effector at `world_from_ee`.
    pub(crate) fn world_from_camera(&self, world_from_ee: &Isometry3<f64>) -> Isometry3<f64> {
        world_from_ee * self.ee_from_camera
    }

    /// Detections of the blocks at `blocks` (world poses) for an end effector at
    /// `world_from_ee`, with noise and dropouts drawn from the camera's stream.
    pub(crate) fn detect(
        &mut self,
        world_from_ee: &Isometry3<f64>,
        blocks: &[(BlockId, Isometry3<f64>)],
    ) -> Vec<Detection> {
        let world_from_camera = self.world_from_camera(world_from_ee);
        let camera_from_world = world_from_camera.inverse();
        let mut seen = Vec::new();
        for (id, world_from_block) in blocks {
            let camera_from_block = camera_from_world * world_from_block;
            if !self
                .pinhole
                .sees(&Point3::from(camera_from_block.translation.vector))
            {
                continue;
            }
            let noisy = self.perturb(&camera_from_block, &camera_from_world);
            if self.rng.random::<f64>() >= self.noise.dropout {
                seen.push(Detection {
                    id: *id,
                    camera_from_block: noisy,
                });
            }
        }
        seen
    }

    /// The noise model: Gaussian errors along the viewing ray and across it, a Gaussian
    /// rotation about each axis, a constant bias along the ray and one in world z.
    fn perturb(
        &mut self,
        camera_from_block: &Isometry3<f64>,
        camera_from_world: &Isometry3<f64>,
    ) -> Isometry3<f64> {
        let n = self.noise.clone();
        let p = camera_from_block.translation.vector;
        let ray = p.try_normalize(1e-9).unwrap_or_else(Vector3::z);
        let across1 = ray
            .cross(&Vector3::x())
            .try_normalize(1e-6)
            .unwrap_or_else(|| ray.cross(&Vector3::y()).normalize());
        let across2 = ray.cross(&across1);
        // Always draw every number, so the stream does not depend on which sigmas are zero.
        let [d, l1, l2, a1, a2, a3] = [(); 6].map(|_| self.gaussian());
        let world_z = camera_from_world.rotation * Vector3::new(0.0, 0.0, n.z_bias);
        let position = p
            + ray * (n.depth_sigma * d + n.depth_bias)
            + (across1 * l1 + across2 * l2) * n.lateral_sigma
            + world_z;
        let sigma = n.angle_sigma_deg.to_radians();
        let tilt = UnitQuaternion::from_scaled_axis(Vector3::new(a1, a2, a3) * sigma);
        Isometry3::from_parts(
            Translation3::from(position),
            tilt * camera_from_block.rotation,
        )
    }

    /// A standard normal draw (Box-Muller).
    fn gaussian(&mut self) -> f64 {
        let u1: f64 = 1.0 - self.rng.random::<f64>(); // in (0, 1]: the log stays finite
        let u2: f64 = self.rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pinhole() -> Pinhole {
        let focal = 400.0 / 39f64.to_radians().tan();
        Pinhole {
            focal,
            width: 800.0,
            height: 448.0,
            margin: 0.025,
        }
    }

    #[test]
    fn the_focal_length_is_worlds() {
        assert!((pinhole().focal - 494.0).abs() < 0.5);
    }

    #[test]
    fn visibility_needs_the_whole_square_in_view() {
        let cam = pinhole();
        assert!(cam.sees(&Point3::new(0.0, 0.0, 0.3)));
        assert!(!cam.sees(&Point3::new(0.0, 0.0, -0.3)), "behind the camera");
        // Half the image is 0.3 * 400 / 494 = 0.243 m wide at 0.3 m; the centre inside but a
        // corner out is not seen.
        assert!(cam.sees(&Point3::new(0.21, 0.0, 0.3)));
        assert!(!cam.sees(&Point3::new(0.23, 0.0, 0.3)));
        assert!(!cam.sees(&Point3::new(0.0, 0.125, 0.3)));
    }
}
