//! The sphere model: every body covered by spheres, the world as boxes, spheres, capsules and
//! cylinders; the fastest backend, with a SIMD batch query for whole edges.

mod batch;
mod cover;
mod lanes;
mod world;

use crate::checker::{Backend, Checker};
use crate::error::{CollisionError, non_negative, positive};
use crate::geometry::RobotGeometry;
use crate::scene::Scene;
use batch::Batch;
use lanes::{Lane, P3, dot3, sub3};
use nalgebra::{IsometryMatrix3, Point3};
use reach_kinematics::Chain;
use world::World;

/// How the sphere model is built.
#[derive(Clone, Debug, PartialEq)]
pub struct SphereOptions {
    /// Added to every robot sphere's radius (m): a safety margin.
    pub padding: f64,
    /// How far a cover sphere may reach beyond the primitive it covers (m); smaller means
    /// more spheres.
    pub overshoot: f64,
    /// Most spheres for one primitive; past it, spheres grow instead (still covering).
    pub max_spheres_per_shape: usize,
}

impl Default for SphereOptions {
    /// No padding, 1 cm overshoot, at most 64 spheres a primitive.
    fn default() -> Self {
        SphereOptions {
            padding: 0.0,
            overshoot: 0.01,
            max_spheres_per_shape: 64,
        }
    }
}

/// One body's spheres `first..end` and the sphere around them all (frame coordinates).
#[derive(Clone, Debug)]
struct SphereBody {
    name: String,
    frame: usize,
    first: usize,
    end: usize,
    bound: cover::Ball,
}

/// Everything fixed once built.
#[derive(Clone, Debug)]
struct Model {
    bodies: Vec<SphereBody>,
    /// Centre (in the body's frame) and padded radius of every sphere.
    spheres: Vec<cover::Ball>,
    world: World,
    /// Bodies checked against the world, farthest from the base first: in manipulation
    /// the hand is the likeliest to hit something, so the checks exit early.
    world_order: Vec<usize>,
    self_pairs: Vec<(usize, usize)>,
    frames_needed: usize,
}

/// The sphere-model checker: conservative sphere covers of the robot's primitives against
/// exact boxes, spheres, capsules and cylinders. Convex hulls in the scene are taken as their
/// bounding boxes.
///
/// Each body is tested first through the sphere around all its spheres, against a 4-wide
/// bounding-box tree of the obstacles; only obstacles that sphere touches are tested sphere
/// by sphere, and the test stops at the first contact. Self-collision works the same way over
/// the body pairs the geometry checks. Nothing is allocated after construction.
///
/// Because every cover contains its primitive, whenever the exact primitives touch an
/// obstacle the sphere model reports a collision too (it may also report contacts up to
/// about `overshoot + padding` early).
///
/// ```
/// use reach_collision::{panda, stacking_scene, RobotChecker, SphereChecker};
/// use reach_kinematics::robots;
/// let geometry = panda::geometry(&Default::default())?;
/// let mut checker = RobotChecker::<SphereChecker>::new(robots::panda(), geometry, stacking_scene(), Default::default())?;
/// assert!(checker.is_free(&robots::PANDA_NEUTRAL));
/// assert!(checker.backend().sphere_count() > 20);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug)]
pub struct SphereChecker {
    model: Model,
    enabled: Vec<bool>,
    poses: Poses<f64>,
    batch: Batch,
}

/// Per-query positions of bounding spheres and spheres, transformed lazily.
#[derive(Clone, Debug)]
struct Poses<T> {
    bound: Vec<P3<T>>,
    centres: Vec<P3<T>>,
    ready: Vec<bool>,
}

impl<T: Lane> Poses<T> {
    fn new(model: &Model) -> Poses<T> {
        let zero = [T::splat(0.0); 3];
        Poses {
            bound: vec![zero; model.bodies.len()],
            centres: vec![zero; model.spheres.len()],
            ready: vec![false; model.bodies.len()],
        }
    }
}

/// Where frames come from: a slice of poses for one configuration, SIMD frames for four.
trait Frames<T: Lane> {
    fn transform(&self, frame: usize, p: [f64; 3]) -> P3<T>;
}

impl Frames<f64> for [IsometryMatrix3<f64>] {
    #[inline(always)]
    fn transform(&self, frame: usize, p: [f64; 3]) -> P3<f64> {
        let w = self[frame] * Point3::from(p);
        [w.x, w.y, w.z]
    }
}

/// One query's inputs and the lanes found colliding so far.
struct Query<'q, T, F: ?Sized> {
    enabled: &'q [bool],
    frames: &'q F,
    poses: &'q mut Poses<T>,
    stop: Stop,
    lanes: u32,
    mask: u32,
}

impl<T, F: ?Sized> Query<'_, T, F> {
    #[inline(always)]
    fn done(&self) -> bool {
        self.stop.done(self.mask, self.lanes)
    }
}

/// When a check may stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stop {
    /// At the first contact in any lane.
    Any,
    /// When lane 0 collides: then the first colliding lane is known.
    First,
}

impl Stop {
    #[inline(always)]
    fn done(self, mask: u32, lanes: u32) -> bool {
        match self {
            Stop::Any => mask != 0,
            Stop::First => mask & 1 != 0 || mask == lanes,
        }
    }
}

impl Model {
    fn build(
        chain: &Chain,
        geometry: &RobotGeometry,
        scene: &Scene,
        options: &SphereOptions,
    ) -> Result<Model, CollisionError> {
        non_negative(|| "sphere padding".into(), options.padding)?;
        positive(|| "sphere overshoot".into(), options.overshoot)?;
        let resolved = geometry.resolve(chain)?;
        let mut bodies = Vec::new();
        let mut spheres = Vec::new();
        for body in &resolved.bodies {
            let first = spheres.len();
            for p in &body.primitives {
                let balls = cover::cover(
                    &p.shape,
                    &p.pose,
                    options.overshoot,
                    options.max_spheres_per_shape.max(1),
                );
                spheres.extend(balls.into_iter().map(|(c, r)| (c, r + options.padding)));
            }
            let bound = bounding_ball(&spheres[first..]);
            bodies.push(SphereBody {
                name: body.name.clone(),
                frame: body.frame,
                first,
                end: spheres.len(),
                bound,
            });
        }
        let mut world_order: Vec<usize> = (0..bodies.len())
            .filter(|&b| resolved.bodies[b].check_world)
            .collect();
        world_order.sort_by_key(|&b| std::cmp::Reverse(bodies[b].frame));
        let frames_needed = bodies.iter().map(|b| b.frame + 1).max().unwrap_or(0);
        Ok(Model {
            bodies,
            spheres,
            world: World::new(scene),
            world_order,
            self_pairs: resolved.self_pairs,
            frames_needed,
        })
    }

    /// Bit mask of the lanes in collision (see [`Stop`] for when it returns early).
    fn collisions<T: Lane, F: Frames<T> + ?Sized>(
        &self,
        enabled: &[bool],
        frames: &F,
        poses: &mut Poses<T>,
        stop: Stop,
        lanes: u32,
    ) -> u32 {
        let mut q = Query {
            enabled,
            frames,
            poses,
            stop,
            lanes,
            mask: 0,
        };
        for (b, body) in self.bodies.iter().enumerate() {
            let c = frames.transform(body.frame, body.bound.0);
            (q.poses.bound[b], q.poses.ready[b]) = (c, false);
            // A non-finite pose (NaN joint values) is a collision, never a free pass.
            q.mask |= (c[0] + c[1] + c[2]).non_finite_mask();
        }
        let done = q.done()
            || self.world_order.iter().any(|&b| self.world_hits(&mut q, b))
            || self
                .self_pairs
                .iter()
                .any(|&(a, b)| self.pair_hits(&mut q, a, b));
        let _ = done;
        q.mask
    }

    /// Tests body `b` against the obstacles near it; true when the query may stop.
    fn world_hits<T: Lane, F: Frames<T> + ?Sized>(
        &self,
        q: &mut Query<'_, T, F>,
        b: usize,
    ) -> bool {
        let body = &self.bodies[b];
        let (centre, radius) = (q.poses.bound[b], body.bound.1);
        let lo = std::array::from_fn(|k| centre[k].lane_min() - radius);
        let hi = std::array::from_fn(|k| centre[k].lane_max() + radius);
        self.world.tree.query(lo, hi, |o| {
            let obstacle = &self.world.obstacles[o];
            let near = obstacle.excess(centre, T::splat(radius)).hit_mask();
            // Skip obstacles that are off, or near only lanes already known to collide.
            if !q.enabled.get(o).copied().unwrap_or(false) || near & !q.mask == 0 {
                return false;
            }
            self.place(b, q.frames, q.poses);
            for s in body.first..body.end {
                q.mask |= obstacle
                    .excess(q.poses.centres[s], T::splat(self.spheres[s].1))
                    .hit_mask();
                if q.done() {
                    return true;
                }
            }
            false
        })
    }

    /// Tests bodies `a` and `b` against each other; true when the query may stop.
    fn pair_hits<T: Lane, F: Frames<T> + ?Sized>(
        &self,
        q: &mut Query<'_, T, F>,
        a: usize,
        b: usize,
    ) -> bool {
        let (ba, bb) = (&self.bodies[a], &self.bodies[b]);
        let near =
            ball_excess(q.poses.bound[a], ba.bound.1, q.poses.bound[b], bb.bound.1).hit_mask();
        if near & !q.mask == 0 {
            return false;
        }
        self.place(a, q.frames, q.poses);
        self.place(b, q.frames, q.poses);
        for i in ba.first..ba.end {
            for j in bb.first..bb.end {
                let e = ball_excess(
                    q.poses.centres[i],
                    self.spheres[i].1,
                    q.poses.centres[j],
                    self.spheres[j].1,
                );
                q.mask |= e.hit_mask();
                if q.done() {
                    return true;
                }
            }
        }
        false
    }

    /// Transforms a body's spheres, once per query.
    #[inline]
    fn place<T: Lane, F: Frames<T> + ?Sized>(&self, b: usize, frames: &F, poses: &mut Poses<T>) {
        if poses.ready[b] {
            return;
        }
        let body = &self.bodies[b];
        for s in body.first..body.end {
            poses.centres[s] = frames.transform(body.frame, self.spheres[s].0);
        }
        poses.ready[b] = true;
    }

    /// Smallest clearance between the spheres and the enabled obstacles or checked pairs.
    fn distance(
        &self,
        enabled: &[bool],
        frames: &[IsometryMatrix3<f64>],
        poses: &mut Poses<f64>,
    ) -> f64 {
        for b in 0..self.bodies.len() {
            poses.ready[b] = false;
            self.place(b, frames, poses);
        }
        let mut best = f64::INFINITY;
        for &b in &self.world_order {
            let body = &self.bodies[b];
            let live = self
                .world
                .obstacles
                .iter()
                .zip(enabled)
                .filter(|(_, on)| **on);
            for (obstacle, _) in live {
                for s in body.first..body.end {
                    best = best.min(obstacle.distance(poses.centres[s]) - self.spheres[s].1);
                }
            }
        }
        for &(a, b) in &self.self_pairs {
            for i in self.bodies[a].first..self.bodies[a].end {
                for j in self.bodies[b].first..self.bodies[b].end {
                    let d = sub3(poses.centres[i], poses.centres[j]);
                    best = best.min(dot3(d, d).sqrt() - self.spheres[i].1 - self.spheres[j].1);
                }
            }
        }
        best.max(0.0)
    }
}

/// The axis-aligned bounding box of a placed primitive, as (min, max).
pub(crate) fn bounding_box(primitive: &crate::shape::Primitive) -> ([f64; 3], [f64; 3]) {
    world::Obstacle::from_shape(&primitive.shape, &primitive.pose).aabb()
}

/// `|a - b|^2 - (ra + rb)^2`: at most zero when the balls touch.
#[inline(always)]
fn ball_excess<T: Lane>(a: P3<T>, ra: f64, b: P3<T>, rb: f64) -> T {
    let d = sub3(a, b);
    let reach = T::splat(ra + rb);
    dot3(d, d) - reach * reach
}

/// A ball containing all of `balls` (centre of their bounding box, radius to the farthest).
fn bounding_ball(balls: &[cover::Ball]) -> cover::Ball {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for (c, r) in balls {
        for k in 0..3 {
            lo[k] = lo[k].min(c[k] - r);
            hi[k] = hi[k].max(c[k] + r);
        }
    }
    let centre: [f64; 3] = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
    let radius = balls
        .iter()
        .map(|(c, r)| dot3(sub3(*c, centre), sub3(*c, centre)).sqrt() + r)
        .fold(0.0, f64::max);
    (centre, radius)
}

impl SphereChecker {
    /// Builds the sphere model of `geometry` on `chain`'s frames, against `scene` (in the
    /// chain's base frame).
    pub fn new(
        chain: &Chain,
        geometry: &RobotGeometry,
        scene: &Scene,
        options: &SphereOptions,
    ) -> Result<SphereChecker, CollisionError> {
        let model = Model::build(chain, geometry, scene, options)?;
        let poses = Poses::new(&model);
        let batch = Batch::new(chain, &model);
        Ok(SphereChecker {
            enabled: vec![true; scene.objects().len()],
            poses,
            batch,
            model,
        })
    }

    /// Number of spheres over all bodies.
    pub fn sphere_count(&self) -> usize {
        self.model.spheres.len()
    }

    /// The spheres of a body, as (centre in the body's chain frame, padded radius).
    ///
    /// ```
    /// use reach_collision::{panda, RobotChecker, Scene, SphereChecker};
    /// let g = panda::geometry(&Default::default())?;
    /// let c = RobotChecker::<SphereChecker>::new(reach_kinematics::robots::panda(), g, Scene::new(), Default::default())?;
    /// let hand = c.backend().body_spheres("panda_hand").unwrap();
    /// assert!(hand.iter().all(|(_, r)| *r >= 0.04));
    /// assert!(c.backend().body_spheres("tail").is_none());
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn body_spheres(&self, body: &str) -> Option<Vec<(Point3<f64>, f64)>> {
        let b = self.model.bodies.iter().find(|b| b.name == body)?;
        Some(
            self.model.spheres[b.first..b.end]
                .iter()
                .map(|(c, r)| (Point3::from(*c), *r))
                .collect(),
        )
    }

    /// Checks configurations stored one after another (stride = the chain's dof) with FK
    /// and sphere tests four configurations at a time, and returns the index of the first
    /// one in collision, or `None` if all are free. A configuration with a non-finite value
    /// counts as colliding; a trailing partial configuration counts as colliding at its index.
    pub fn first_collision(&mut self, configs: &[f64]) -> Option<usize> {
        self.batch
            .first_collision(&self.model, &self.enabled, configs)
    }

    /// Whether the `states` evenly spaced configurations after `from` on the straight line
    /// to `to` are all free: state `k` (1..=`states`) is `from + k / states * (to - from)`,
    /// so `to` is checked and `from` is not. The states are checked four at a time, spread
    /// along the edge (the first group holds `to` and three states a quarter of the edge
    /// apart), and the check stops at the first collision. End points of the wrong length
    /// or with non-finite values make it answer `false`.
    pub fn edge_is_free(&mut self, from: &[f64], to: &[f64], states: usize) -> bool {
        self.batch
            .edge_is_free(&self.model, &self.enabled, from, to, states)
    }
}

impl Checker for SphereChecker {
    fn in_collision(&mut self, frames: &[IsometryMatrix3<f64>]) -> bool {
        if frames.len() < self.model.frames_needed {
            return true;
        }
        self.model
            .collisions(&self.enabled, frames, &mut self.poses, Stop::Any, 1)
            != 0
    }

    fn distance(&mut self, frames: &[IsometryMatrix3<f64>]) -> Option<f64> {
        if frames.len() < self.model.frames_needed {
            return Some(0.0);
        }
        Some(self.model.distance(&self.enabled, frames, &mut self.poses))
    }
}

impl Backend for SphereChecker {
    type Options = SphereOptions;

    fn build(
        chain: &Chain,
        geometry: &RobotGeometry,
        scene: &Scene,
        options: &SphereOptions,
    ) -> Result<Self, CollisionError> {
        SphereChecker::new(chain, geometry, scene, options)
    }

    fn set_object_enabled(&mut self, index: usize, enabled: bool) {
        if let Some(slot) = self.enabled.get_mut(index) {
            *slot = enabled;
        }
    }
}
