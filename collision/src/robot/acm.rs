//! The allowed-collision matrix generated the way MoveIt's setup assistant does it:
//! adjacent links, pairs in collision at the default configuration, pairs (nearly) always
//! in collision, and pairs never in collision over random configurations.

use super::RobotModel;
use super::srdf::{DisableReason, DisabledCollision, Srdf};
use crate::convert;
use crate::error::CollisionError;
use crate::geometry::BodyKind;
use crate::parry_checker::{MeshMode, part_shape};
use nalgebra::IsometryMatrix3;
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use parry3d_f64::math::Pose;
use parry3d_f64::query;
use parry3d_f64::shape::SharedShape;
use rand::{RngExt, SeedableRng};
use std::collections::{HashSet, VecDeque};

/// Options of [`RobotModel::generate_collision_matrix`].
///
/// ```
/// let options = reach_collision::MatrixOptions::default();
/// assert_eq!(options.samples, 10_000);
/// assert_eq!(options.always_fraction, 0.95);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct MatrixOptions {
    /// Random configurations sampled (uniform within the joint limits; continuous joints
    /// in [-pi, pi]). MoveIt's default: 10,000.
    pub samples: usize,
    /// A pair in collision in at least this fraction of the samples is disabled as
    /// `Always` (MoveIt: 95 %).
    pub always_fraction: f64,
    /// Disable pairs in collision at the default configuration (every joint at 0, clamped
    /// into its limits) as `Default`, as MoveIt does.
    pub default_state: bool,
    /// How meshes are checked (triangle meshes by default, like MoveIt's FCL).
    pub mesh: MeshMode,
    /// Seed of the sampler, so a matrix can be generated again identically.
    pub seed: u64,
}

impl Default for MatrixOptions {
    fn default() -> Self {
        MatrixOptions {
            samples: 10_000,
            always_fraction: 0.95,
            default_state: true,
            mesh: MeshMode::TriMesh,
            seed: 0,
        }
    }
}

/// One body as parry shapes in its chain frame.
struct PairBody {
    frame: usize,
    parts: Vec<(SharedShape, Pose)>,
}

impl RobotModel {
    /// The pairs of links that need no collision check, found as MoveIt's setup assistant
    /// finds them: `Adjacent` (joined by a joint, links without geometry in between not
    /// counting), `Default`, `Always` and `Never` (over [`MatrixOptions::samples`] random
    /// configurations). Only links with geometry on the chain take part.
    ///
    /// ```
    /// use reach_collision::{DisableReason, MatrixOptions, PackageMap, RobotModel};
    /// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/vamp_panda");
    /// let packages = PackageMap::new().with("meshes", format!("{dir}/meshes"));
    /// let model = RobotModel::from_urdf_file(format!("{dir}/panda.urdf"), &packages, "panda_link0", "panda_hand")?;
    /// let pairs = model.generate_collision_matrix(&MatrixOptions { samples: 200, ..Default::default() })?;
    /// assert!(pairs.iter().any(|p| p.names("panda_link0", "panda_link1") && p.reason == DisableReason::Adjacent));
    /// assert!(!pairs.iter().any(|p| p.names("panda_link0", "panda_hand")));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn generate_collision_matrix(
        &self,
        options: &MatrixOptions,
    ) -> Result<Vec<DisabledCollision>, CollisionError> {
        let fraction = options.always_fraction;
        if !(fraction > 0.0 && fraction <= 1.0) {
            return Err(CollisionError::InvalidSize {
                what: "the matrix's always-in-collision fraction (in (0, 1])".into(),
                value: fraction,
            });
        }
        if options.samples == 0 {
            return Err(CollisionError::InvalidSize {
                what: "the matrix's sample count".into(),
                value: 0.0,
            });
        }
        let resolved = self.geometry.resolve(&self.chain)?;
        let names: Vec<&str> = resolved.bodies.iter().map(|b| b.name.as_str()).collect();
        let is_link = |i: usize| self.geometry.bodies()[i].kind == BodyKind::Link;
        let mut bodies = Vec::with_capacity(resolved.bodies.len());
        for body in &resolved.bodies {
            let mut parts = Vec::new();
            for p in &body.primitives {
                let (shape, fix) = part_shape(&p.shape, options.mesh).ok_or_else(|| {
                    CollisionError::EmptyGeometry {
                        what: format!("{} (parry cannot build this shape)", body.name),
                    }
                })?;
                parts.push((shape, convert::pose(&(p.pose * fix))));
            }
            bodies.push(PairBody {
                frame: body.frame,
                parts,
            });
        }
        let adjacent = self.adjacent_links();
        let mut out = Vec::new();
        let mut open = Vec::new();
        for i in (0..bodies.len()).filter(|&i| is_link(i)) {
            for j in (i + 1..bodies.len()).filter(|&j| is_link(j)) {
                let key = ordered(names[i], names[j]);
                if adjacent.contains(&key) {
                    out.push(DisabledCollision::new(
                        names[i],
                        names[j],
                        DisableReason::Adjacent,
                    ));
                } else {
                    open.push((i, j));
                }
            }
        }
        let mut sampler = Sampler::new(self, &bodies);
        if options.default_state {
            let mut q = vec![0.0; self.chain.dof()];
            self.chain.clamp_to_limits(&mut q);
            sampler.place(&q)?;
            open.retain(|&(i, j)| {
                let hit = sampler.touch(i, j);
                if hit {
                    out.push(DisabledCollision::new(
                        names[i],
                        names[j],
                        DisableReason::Default,
                    ));
                }
                !hit
            });
        }
        out.extend(
            sampler
                .sample(&open, options)?
                .into_iter()
                .map(|(i, j, reason)| DisabledCollision::new(names[i], names[j], reason)),
        );
        Ok(out)
    }

    /// The SRDF of this model (its own, or a new one named after the robot) with the
    /// generated matrix in place of its `disable_collisions` entries.
    ///
    /// ```
    /// use reach_collision::{MatrixOptions, PackageMap, RobotModel, Srdf};
    /// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/vamp_panda");
    /// let packages = PackageMap::new().with("meshes", format!("{dir}/meshes"));
    /// let model = RobotModel::from_urdf_file(format!("{dir}/panda.urdf"), &packages, "panda_link0", "panda_hand")?;
    /// let srdf = model.srdf_with_generated_matrix(&MatrixOptions { samples: 100, ..Default::default() })?;
    /// assert_eq!(Srdf::from_str(&srdf.to_xml_string())?, srdf);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn srdf_with_generated_matrix(
        &self,
        options: &MatrixOptions,
    ) -> Result<Srdf, CollisionError> {
        let mut srdf = self
            .srdf
            .clone()
            .unwrap_or_else(|| Srdf::new(self.chain.name()));
        srdf.disabled_collisions = self.generate_collision_matrix(options)?;
        Ok(srdf)
    }

    /// Pairs of links with geometry joined by a joint, links without geometry in between
    /// being transparent (MoveIt's connection graph).
    fn adjacent_links(&self) -> HashSet<(String, String)> {
        let has_geometry = |l: &str| self.with_geometry.iter().any(|g| g == l);
        let neighbours = |l: &str| -> Vec<&str> {
            let up = self
                .joints
                .iter()
                .filter(|(_, c)| c == l)
                .map(|(p, _)| p.as_str());
            let down = self
                .joints
                .iter()
                .filter(|(p, _)| p == l)
                .map(|(_, c)| c.as_str());
            up.chain(down).collect()
        };
        let mut pairs = HashSet::new();
        for start in self.with_geometry.iter() {
            let mut seen: HashSet<&str> = HashSet::from([start.as_str()]);
            let mut queue: VecDeque<&str> = VecDeque::from([start.as_str()]);
            while let Some(link) = queue.pop_front() {
                for n in neighbours(link) {
                    if !seen.insert(n) {
                        continue;
                    }
                    if has_geometry(n) {
                        pairs.insert(ordered(start, n));
                    } else {
                        queue.push_back(n);
                    }
                }
            }
        }
        pairs
    }
}

fn ordered(a: &str, b: &str) -> (String, String) {
    if a <= b {
        (a.to_owned(), b.to_owned())
    } else {
        (b.to_owned(), a.to_owned())
    }
}

/// Bodies placed at one configuration.
struct Sampler<'a> {
    model: &'a RobotModel,
    bodies: &'a [PairBody],
    data: reach_kinematics::ChainData,
    poses: Vec<Vec<Pose>>,
    boxes: Vec<Aabb>,
}

impl<'a> Sampler<'a> {
    fn new(model: &'a RobotModel, bodies: &'a [PairBody]) -> Sampler<'a> {
        Sampler {
            model,
            bodies,
            data: model.chain.new_data(),
            poses: bodies
                .iter()
                .map(|b| vec![Pose::IDENTITY; b.parts.len()])
                .collect(),
            boxes: vec![Aabb::new_invalid(); bodies.len()],
        }
    }

    fn place(&mut self, q: &[f64]) -> Result<(), CollisionError> {
        self.model.chain.update_frames(q, &mut self.data)?;
        let frames: &[IsometryMatrix3<f64>] = self.data.frames();
        for (b, body) in self.bodies.iter().enumerate() {
            let frame = convert::pose_from_matrix(&frames[body.frame]);
            let mut bounds = Aabb::new_invalid();
            for (k, (shape, frame_from_shape)) in body.parts.iter().enumerate() {
                let pose = frame * *frame_from_shape;
                bounds.merge(&shape.compute_aabb(&pose));
                self.poses[b][k] = pose;
            }
            self.boxes[b] = bounds;
        }
        Ok(())
    }

    /// Whether bodies `i` and `j` touch; a pair parry cannot test counts as touching.
    fn touch(&self, i: usize, j: usize) -> bool {
        if !self.boxes[i].intersects(&self.boxes[j]) {
            return false;
        }
        let (a, b) = (&self.bodies[i], &self.bodies[j]);
        a.parts.iter().zip(&self.poses[i]).any(|((sa, _), pa)| {
            b.parts.iter().zip(&self.poses[j]).any(|((sb, _), pb)| {
                query::intersection_test(pa, &**sa, pb, &**sb).map_or(true, |r| r.intersecting)
            })
        })
    }

    /// `Always` and `Never` pairs among `open` over random configurations. A pair stops
    /// being sampled once it has been free too often to be `Always` and touched once.
    fn sample(
        &mut self,
        open: &[(usize, usize)],
        options: &MatrixOptions,
    ) -> Result<Vec<(usize, usize, DisableReason)>, CollisionError> {
        let n = options.samples;
        let allowed_free = ((1.0 - options.always_fraction) * n as f64).floor() as usize;
        let mut hits = vec![0usize; open.len()];
        let mut free = vec![0usize; open.len()];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(options.seed);
        let chain = &self.model.chain;
        let range = |i: usize| {
            let (lo, hi) = (chain.lower_limits()[i], chain.upper_limits()[i]);
            if lo.is_finite() && hi.is_finite() {
                (lo, hi)
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            }
        };
        let mut q = vec![0.0; chain.dof()];
        for _ in 0..n {
            for (i, v) in q.iter_mut().enumerate() {
                let (lo, hi) = range(i);
                *v = if hi > lo {
                    rng.random_range(lo..=hi)
                } else {
                    lo
                };
            }
            self.place(&q)?;
            for (k, &(i, j)) in open.iter().enumerate() {
                if hits[k] > 0 && free[k] > allowed_free {
                    continue;
                }
                // Bodies on one frame keep their relative pose: the first sample decides.
                if self.bodies[i].frame == self.bodies[j].frame && hits[k] + free[k] > 0 {
                    continue;
                }
                if self.touch(i, j) {
                    hits[k] += 1;
                } else {
                    free[k] += 1;
                }
            }
        }
        let mut out = Vec::new();
        for (k, &(i, j)) in open.iter().enumerate() {
            let same_frame = self.bodies[i].frame == self.bodies[j].frame;
            if hits[k] == 0 {
                out.push((i, j, DisableReason::Never));
            } else if free[k] <= allowed_free || (same_frame && free[k] == 0) {
                out.push((i, j, DisableReason::Always));
            }
        }
        Ok(out)
    }
}
