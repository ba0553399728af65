//! The fault options of the command line: camera noise, bias and dropouts, missed grasps,
//! slips and knocks, each overriding the scene file's `[noise]` and `[faults]` fields.

use reach_stacking::scene::SceneConfig;

/// Faults to inject (each overrides the scene's field of the same meaning).
#[derive(Clone, Debug, Default, clap::Args)]
pub(crate) struct FaultArgs {
    /// world.md's real camera: 1 cm depth noise, 3 mm across the ray, 5 degrees, a 2 cm z
    /// bias, 10 % dropouts, a 5 mm / 1 degree mount calibration error (the viewpoint bias)
    /// and occlusion (the options below override its parts).
    #[arg(long, global = true)]
    real_camera: bool,
    /// Detection noise along the viewing ray, standard deviation (m).
    #[arg(long, global = true)]
    noise_depth: Option<f64>,
    /// Detection noise across the ray, standard deviation per axis (m).
    #[arg(long, global = true)]
    noise_lateral: Option<f64>,
    /// Detection noise in orientation, standard deviation about each axis (degrees).
    #[arg(long, global = true)]
    noise_angle: Option<f64>,
    /// A constant error of every detection in world z (m; the seed's failure).
    #[arg(long, global = true, allow_hyphen_values = true)]
    z_bias: Option<f64>,
    /// A constant error of every detection along its viewing ray (m).
    #[arg(long, global = true, allow_hyphen_values = true)]
    depth_bias: Option<f64>,
    /// Probability that a visible block is not reported.
    #[arg(long, global = true)]
    dropout: Option<f64>,
    /// Grasps (per robot, from 1) at which the block is knocked out of the closing jaws.
    #[arg(long, global = true, value_delimiter = ',')]
    miss_grasp: Vec<usize>,
    /// Grasps whose block slips out of the fingers on the way to the tower.
    #[arg(long, global = true, value_delimiter = ',')]
    slip: Vec<usize>,
    /// Match times (s) at which each tower's top block is knocked off.
    #[arg(long, global = true, value_delimiter = ',')]
    knock_tower_at: Vec<f64>,
}

impl FaultArgs {
    /// Writes the options given into `scene`.
    pub(crate) fn apply(&self, scene: &mut SceneConfig) {
        if self.real_camera {
            scene.use_real_camera();
        }
        let n = &mut scene.noise;
        let set = |field: &mut f64, value: Option<f64>| {
            if let Some(v) = value {
                *field = v;
            }
        };
        set(&mut n.depth_sigma, self.noise_depth);
        set(&mut n.lateral_sigma, self.noise_lateral);
        set(&mut n.angle_sigma_deg, self.noise_angle);
        set(&mut n.z_bias, self.z_bias);
        set(&mut n.depth_bias, self.depth_bias);
        set(&mut n.dropout, self.dropout);
        let f = &mut scene.faults;
        if !self.miss_grasp.is_empty() {
            f.missed_grasps = self.miss_grasp.clone();
        }
        if !self.slip.is_empty() {
            f.slips = self.slip.clone();
        }
        if !self.knock_tower_at.is_empty() {
            f.knock_tower_at = self.knock_tower_at.clone();
        }
    }
}
