//! Seeded spawn of the blocks: world.md's grid and ring, jitter and orientation rule.
//!
//! ```
//! use reach_stacking::{scene::SceneConfig, spawn::{spawn_blocks, BlockKind}};
//! let scene = SceneConfig::default();
//! let blocks = spawn_blocks(&scene, 7);
//! assert_eq!(blocks.len(), 16); // 4 static per team, 8 on the turntable
//! assert_eq!(blocks.iter().filter(|b| b.kind == BlockKind::Dynamic).count(), 8);
//! assert_eq!(spawn_blocks(&scene, 7), blocks); // same seed, same world
//! assert!(blocks.iter().all(|b| b.pose.translation.z == 0.23));
//! ```

use crate::scene::{SceneConfig, StaticPlacement, Team};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, PI, TAU};

/// A block's identity: its index in the world, as the detector reports it.
pub type BlockId = usize;

/// Where a block belongs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BlockKind {
    /// One of a team's static blocks (Value 1).
    Static(Team),
    /// A turntable block (Value 2).
    Dynamic,
}

impl BlockKind {
    /// The block's Value in the competition's score.
    pub fn value(self) -> f64 {
        match self {
            BlockKind::Static(_) => 1.0,
            BlockKind::Dynamic => 2.0,
        }
    }
}

/// A block to create: identity, kind and initial pose (world frame).
#[derive(Clone, Debug, PartialEq)]
pub struct BlockSpawn {
    /// Index of the block.
    pub id: BlockId,
    /// Static (whose) or dynamic.
    pub kind: BlockKind,
    /// Pose at spawn, before the drop.
    pub pose: Isometry3<f64>,
}

/// The blocks of `scene` for `seed`: blue's static blocks, red's, then the turntable's, ids in
/// that order. The same seed gives the same blocks.
pub fn spawn_blocks(scene: &SceneConfig, seed: u64) -> Vec<BlockSpawn> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut blocks = Vec::new();
    for team in Team::ALL {
        let placed = match scene.blocks.static_placement {
            StaticPlacement::Grid => static_positions(scene, team, &mut rng)
                .into_iter()
                .map(|p| (p, orientation(scene, &mut rng)))
                .collect::<Vec<_>>(),
            StaticPlacement::Random => random_placement(scene, team, &mut rng),
            StaticPlacement::Listed => listed_placement(scene, team),
        };
        for (position, rotation) in placed {
            let pose = Isometry3::from_parts(Translation3::from(position), rotation);
            let id = blocks.len();
            blocks.push(BlockSpawn {
                id,
                kind: BlockKind::Static(team),
                pose,
            });
        }
    }
    for position in dynamic_positions(scene, &mut rng) {
        let pose =
            Isometry3::from_parts(Translation3::from(position), orientation(scene, &mut rng));
        let id = blocks.len();
        blocks.push(BlockSpawn {
            id,
            kind: BlockKind::Dynamic,
            pose,
        });
    }
    blocks
}

/// The 2 x 2 grid centred on the team's static platform, each point jittered.
fn static_positions(scene: &SceneConfig, team: Team, rng: &mut ChaCha8Rng) -> Vec<Vector3<f64>> {
    let b = &scene.blocks;
    let [cx, cy] = scene.team(team).static_platform;
    let half = 0.5 * b.static_pitch;
    let grid = [(-half, -half), (-half, half), (half, -half), (half, half)];
    grid.iter()
        .take(b.static_per_team)
        .map(|(dx, dy)| {
            let jx = symmetric(rng, b.static_jitter);
            let jy = symmetric(rng, b.static_jitter);
            Vector3::new(cx + dx + jx, cy + dy + jy, b.spawn_z)
        })
        .collect()
}

/// The team's static blocks where the scene lists them, upright (red's mirrored in y).
fn listed_placement(scene: &SceneConfig, team: Team) -> Vec<(Vector3<f64>, UnitQuaternion<f64>)> {
    let b = &scene.blocks;
    let [cx, cy] = scene.team(team).static_platform;
    let mirror = if team == Team::Blue { 1.0 } else { -1.0 };
    b.static_listed
        .iter()
        .take(b.static_per_team)
        .map(|[dx, dy, yaw]| {
            let p = Vector3::new(cx + dx, cy + mirror * dy, b.spawn_z);
            let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), mirror * yaw.to_radians());
            (p, r)
        })
        .collect()
}

/// Tries at one random placement before it starts again with no block placed.
const PLACEMENT_TRIES: usize = 200;

/// The team's static blocks at random on its platform: each position uniform where the
/// block lies wholly on the platform whatever its yaw, the orientation by world.md's rule,
/// accepted if its centre is `static_min_center_distance` from every other's and the
/// footprints are 2 mm apart.
fn random_placement(
    scene: &SceneConfig,
    team: Team,
    rng: &mut ChaCha8Rng,
) -> Vec<(Vector3<f64>, UnitQuaternion<f64>)> {
    let b = &scene.blocks;
    let [cx, cy] = scene.team(team).static_platform;
    let reach_x = (0.5 * scene.platform.size[0] - FRAC_1_SQRT_2 * b.size).max(0.0);
    let reach_y = (0.5 * scene.platform.size[1] - FRAC_1_SQRT_2 * b.size).max(0.0);
    loop {
        let mut placed: Vec<(Vector3<f64>, UnitQuaternion<f64>)> = Vec::new();
        for _ in 0..PLACEMENT_TRIES {
            if placed.len() == b.static_per_team {
                return placed;
            }
            let p = Vector3::new(
                cx + symmetric(rng, reach_x),
                cy + symmetric(rng, reach_y),
                b.spawn_z,
            );
            let r = orientation(scene, rng);
            let clear = placed.iter().all(|(q, s)| {
                (p - q).xy().norm() >= b.static_min_center_distance
                    && !footprints_overlap(&p, &r, q, s, 0.5 * b.size + 0.001)
            });
            if clear {
                placed.push((p, r));
            }
        }
        if placed.len() == b.static_per_team {
            return placed;
        }
    }
}

/// Whether the squares of half side `half` that two cubes (upright or on a side: a face
/// down either way) leave on the table, at `p` and `q`, overlap (separating axes).
fn footprints_overlap(
    p: &Vector3<f64>,
    r: &UnitQuaternion<f64>,
    q: &Vector3<f64>,
    s: &UnitQuaternion<f64>,
    half: f64,
) -> bool {
    let axes = |rot: &UnitQuaternion<f64>| {
        let yaw = crate::strategy::perception::face_yaw(rot);
        [
            nalgebra::Vector2::new(yaw.cos(), yaw.sin()),
            nalgebra::Vector2::new(-yaw.sin(), yaw.cos()),
        ]
    };
    let (a, b) = (axes(r), axes(s));
    let d = (p - q).xy();
    a.iter().chain(b.iter()).all(|n| {
        let extent =
            |ax: &[nalgebra::Vector2<f64>; 2]| half * (ax[0].dot(n).abs() + ax[1].dot(n).abs());
        d.dot(n).abs() < extent(&a) + extent(&b)
    })
}

/// Evenly spaced on the turntable's ring, each angle and position jittered.
fn dynamic_positions(scene: &SceneConfig, rng: &mut ChaCha8Rng) -> Vec<Vector3<f64>> {
    let b = &scene.blocks;
    let [cx, cy] = scene.turntable.center;
    let n = b.dynamic_count;
    (0..n)
        .map(|k| {
            let jitter = symmetric(rng, b.dynamic_angle_jitter_deg.to_radians());
            let angle = TAU * k as f64 / n as f64 + jitter;
            let jx = symmetric(rng, b.dynamic_jitter[0]);
            let jy = symmetric(rng, b.dynamic_jitter[1]);
            let x = cx + b.dynamic_radius * angle.cos() + jx;
            let y = cy + b.dynamic_radius * angle.sin() + jy;
            Vector3::new(x, y, b.spawn_z)
        })
        .collect()
}

/// Yaw uniform in [0, 2 pi); roll and pitch each one of 0, 90, 180 degrees (any face up).
fn orientation(scene: &SceneConfig, rng: &mut ChaCha8Rng) -> UnitQuaternion<f64> {
    let yaw = rng.random_range(0.0..TAU);
    let quarter = [0.0, FRAC_PI_2, PI];
    // Draw the face angles even when unused so a scene's other blocks do not shift.
    let roll = quarter[rng.random_range(0..3)];
    let pitch = quarter[rng.random_range(0..3)];
    let (roll, pitch) = if scene.blocks.any_face_up {
        (roll, pitch)
    } else {
        (0.0, 0.0)
    };
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll)
}

/// Uniform in [-half_width, half_width] (exactly 0 for a zero width).
fn symmetric(rng: &mut ChaCha8Rng, half_width: f64) -> f64 {
    if half_width > 0.0 {
        rng.random_range(-half_width..=half_width)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn static_blocks_sit_on_their_grid_within_the_jitter() {
        let scene = SceneConfig::default();
        for seed in 0..20 {
            for b in spawn_blocks(&scene, seed) {
                let BlockKind::Static(team) = b.kind else {
                    continue;
                };
                let [cx, cy] = scene.team(team).static_platform;
                let dx = (b.pose.translation.x - cx).abs() - 0.0635;
                let dy = (b.pose.translation.y - cy).abs() - 0.0635;
                assert!(dx.abs() <= 0.0125 + 1e-12 && dy.abs() <= 0.0125 + 1e-12);
            }
        }
    }

    #[test]
    fn random_placements_keep_their_distance_and_stay_on_the_platform() {
        let mut scene = SceneConfig::default();
        scene.blocks.static_placement = StaticPlacement::Random;
        for d in [0.07, 0.08, 0.09] {
            scene.blocks.static_min_center_distance = d;
            for seed in 0..20 {
                let blocks: Vec<_> = spawn_blocks(&scene, seed)
                    .into_iter()
                    .filter(|b| b.kind == BlockKind::Static(Team::Blue))
                    .collect();
                assert_eq!(blocks.len(), 4);
                let [cx, cy] = scene.blue.static_platform;
                for (i, a) in blocks.iter().enumerate() {
                    let p = a.pose.translation.vector;
                    let edge = 0.125 - 0.0508 * FRAC_1_SQRT_2;
                    assert!((p.x - cx).abs() <= edge && (p.y - cy).abs() <= edge);
                    for b in &blocks[i + 1..] {
                        let q = b.pose.translation.vector;
                        assert!((p - q).xy().norm() >= d, "seed {seed}: {p} {q}");
                        assert!(!footprints_overlap(
                            &p,
                            &a.pose.rotation,
                            &q,
                            &b.pose.rotation,
                            0.0254
                        ));
                    }
                }
            }
        }
    }

    #[test]
    fn some_block_lies_on_its_side_over_a_few_seeds() {
        let scene = SceneConfig::default();
        let sideways = (0..5)
            .flat_map(|seed| spawn_blocks(&scene, seed))
            .filter(|b| (b.pose.rotation * Vector3::z()).z.abs() < 0.5)
            .count();
        assert!(sideways > 0);
    }
}
