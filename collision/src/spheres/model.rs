//! The sphere model proper: bodies of primitive groups of spheres, and the tests over them,
//! written once for one configuration (`f64`) and for eight (`f32x8` lanes).

use super::SphereOptions;
use super::cover::{self, Ball};
use super::lanes::{F8, Lane, P3, dot3, sub3};
use super::world::World;
use crate::error::{CollisionError, non_negative, positive};
use crate::geometry::{ResolvedBody, RobotGeometry};
use crate::scene::Scene;
use nalgebra::{IsometryMatrix3, Point3, Vector3};
use reach_kinematics::{Chain, JointKind};
use std::ops::Range;

/// One body: its groups and spheres, and the ball around them all (frame coordinates).
#[derive(Clone, Debug)]
pub(super) struct SphereBody {
    pub(super) name: String,
    pub(super) frame: usize,
    pub(super) groups: Range<usize>,
    pub(super) spheres: Range<usize>,
    pub(super) bound: Ball,
    /// The bound's centre in `f32`, as the lanes transform it.
    bound32: [f32; 3],
}

/// Bodies on a few consecutive frames, tested as one box before their bodies are: most of
/// an arm is far from most obstacles and from most of itself.
#[derive(Clone, Debug)]
struct Cluster {
    bodies: Vec<usize>,
    /// Bodies checked against the world, farthest from the base first.
    world: Vec<usize>,
}

/// The self-collision pairs between two clusters (or within one).
#[derive(Clone, Debug)]
struct PairBlock {
    clusters: (usize, usize),
    pairs: Range<usize>,
}

/// Frames per cluster.
const CLUSTER_FRAMES: usize = 3;

/// Obstacles a cluster's bodies test directly; a cluster near more goes body by body
/// through the tree.
const CANDIDATES: usize = 32;

/// The spheres covering one primitive, and the ball around them.
#[derive(Clone, Debug)]
pub(super) struct Group {
    pub(super) spheres: Range<usize>,
    bound: Ball,
    /// The bound's centre in `f32`, as the lanes transform it.
    bound32: [f32; 3],
}

/// The radii the tests use: of every body's ball, group's ball and sphere. The model's own
/// are those of its balls; a swept check grows them ([`super::sweep`]).
#[derive(Clone, Debug, Default)]
pub(super) struct Radii {
    pub(super) body: Vec<f64>,
    pub(super) group: Vec<f64>,
    pub(super) sphere: Vec<f64>,
    /// Per self pair `(a, b)`, added to every ball of `a` and of `b` in that pair's tests:
    /// zero for the model's own; for a stretch, what each may move relative to the other.
    pub(super) pair: Vec<[f64; 2]>,
    /// `body`, `group` and `sphere` as the lanes test them, grown by their margin and in
    /// `f32` ([`Radii::update_lanes`]), so a test reads each without converting it.
    lanes: [Vec<f32>; 3],
}

impl Radii {
    /// Brings the lanes' copies of the radii up to date (loops over slices sized once, so
    /// that they inline into the batch's AVX2 copy with [`Sweep::grow`](super::sweep::Sweep::grow)).
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(super) fn update_lanes(&mut self) {
        for (out, radii) in self
            .lanes
            .iter_mut()
            .zip([&self.body, &self.group, &self.sphere])
        {
            out.resize(radii.len(), 0.0);
            for (o, r) in out.iter_mut().zip(radii) {
                // What `F8::radius(r)` would compute from the `f64` radius.
                *o = (r + F8::MARGIN) as f32;
            }
        }
    }

    /// Radii `range` of `kind` ([`Radii::ball`]'s), in `f64` and as the lanes read them:
    /// two slices of the same length.
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn balls(&self, kind: usize, range: Range<usize>) -> (&[f64], &[f32]) {
        let f64s = [&self.body, &self.group, &self.sphere][kind];
        (&f64s[range.clone()], &self.lanes[kind][range])
    }

    /// Radius `i` of `kind` (0 body, 1 group, 2 sphere) as lanes of `T`: `T::radius` of the
    /// `f64` radius, read from the lanes' copy where `T` has lanes.
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn ball<T: Lane>(&self, kind: usize, i: usize) -> T {
        let f64s = [&self.body, &self.group, &self.sphere][kind];
        // Closures: only the copy the type reads is indexed (and bounds-checked).
        T::ball_radius(|| f64s[i], || self.lanes[kind][i])
    }
}

/// [`Radii::ball`]'s kinds.
const BODY: usize = 0;
const GROUP: usize = 1;
const SPHERE: usize = 2;

/// Everything fixed once built.
#[derive(Clone, Debug)]
pub(super) struct Model {
    pub(super) bodies: Vec<SphereBody>,
    pub(super) groups: Vec<Group>,
    /// Centre (in the body's frame) and padded radius of every sphere.
    pub(super) spheres: Vec<Ball>,
    /// The spheres' centres in `f32`, as the lanes transform them.
    centres32: Vec<[f32; 3]>,
    world: World,
    /// Clusters farthest from the base first: in manipulation the hand is the likeliest
    /// to hit something, so the checks exit early.
    clusters: Vec<Cluster>,
    /// Self-collision pairs, sorted by the clusters of their bodies.
    pub(super) self_pairs: Vec<(usize, usize)>,
    blocks: Vec<PairBlock>,
    pub(super) frames_needed: usize,
    /// The radii of the balls above.
    pub(super) radii: Radii,
    /// Per sphere, per joint (`dof` entries a sphere): a bound on the speed of the sphere's
    /// centre per unit speed of the joint, over every configuration; `None` when the
    /// chain has no such bound here (prismatic joints; [`super::sweep::sphere_rates`]).
    pub(super) rates: Option<super::sweep::Rates>,
}

/// Per-query positions of bodies, groups and spheres, transformed lazily.
#[derive(Clone, Debug)]
pub(super) struct Poses<T> {
    body: Vec<P3<T>>,
    group: Vec<P3<T>>,
    centres: Vec<P3<T>>,
    /// Per body and per cluster, the query that placed it ([`Poses::query`] while it is
    /// placed in this one): a new query starts by counting up, not by clearing flags.
    body_ready: Vec<u32>,
    /// Per group, how many of its spheres (from the first) are placed.
    group_placed: Vec<u32>,
    /// Lanes' box (low, high corner) of each cluster, and whether it is up to date.
    cluster_box: Vec<(P3<T>, P3<T>)>,
    cluster_ready: Vec<u32>,
    /// The current query's number, from 1 (0 marks nothing placed).
    query: u32,
    /// The obstacles near a body, gathered where a cluster has too many near it to list.
    near: Vec<u32>,
}

impl<T: Lane> Poses<T> {
    pub(super) fn new(model: &Model) -> Poses<T> {
        let zero = [T::splat(0.0); 3];
        Poses {
            body: vec![zero; model.bodies.len()],
            group: vec![zero; model.groups.len()],
            centres: vec![zero; model.spheres.len()],
            body_ready: vec![0; model.bodies.len()],
            group_placed: vec![0; model.groups.len()],
            cluster_box: vec![(zero, zero); model.clusters.len()],
            cluster_ready: vec![0; model.clusters.len()],
            query: 0,
            near: Vec::new(),
        }
    }

    /// Starts a query: every body and cluster unplaced.
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn next_query(&mut self) {
        self.query = self.query.wrapping_add(1);
        if self.query == 0 {
            // Wrapped after 2^32 queries: clear the marks once and count from 1 again.
            self.body_ready.fill(0);
            self.cluster_ready.fill(0);
            self.query = 1;
        }
    }
}

/// Where frames come from: a slice of poses for one configuration, SIMD frames for eight.
pub(super) trait Frames<T: Lane> {
    /// Writes the point `p` of frame `frame` in world coordinates into `out`, coordinate
    /// by coordinate: returned whole, an eight-lane point is moved as a 96-byte aggregate,
    /// which LLVM copies in 16-byte pieces and then computes in 4-lane halves.
    /// `p32` is `p` in `f32` (stored so, the lanes need no conversion).
    fn transform(&self, frame: usize, p: [f64; 3], p32: [f32; 3], out: &mut P3<T>);
}

/// A point in `f32`, as the lanes read the model's centres.
fn to_f32(p: [f64; 3]) -> [f32; 3] {
    p.map(|v| v as f32)
}

impl Frames<f64> for [IsometryMatrix3<f64>] {
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn transform(&self, frame: usize, p: [f64; 3], _: [f32; 3], out: &mut P3<f64>) {
        let w = self[frame] * Point3::from(p);
        *out = [w.x, w.y, w.z];
    }
}

/// When a check may stop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Stop {
    /// At the first contact in any lane.
    Any,
    /// When lane 0 collides (then the first colliding lane is known) or all lanes do.
    First,
    /// When all lanes collide: the mask says which do.
    All,
}

/// One query's inputs and the lanes found colliding so far.
struct Query<'q, T, F: ?Sized> {
    enabled: &'q [bool],
    radii: &'q Radii,
    frames: &'q F,
    poses: &'q mut Poses<T>,
    stop: Stop,
    lanes: u32,
    mask: u32,
}

impl<T, F: ?Sized> Query<'_, T, F> {
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn done(&self) -> bool {
        self.stop.done(self.mask, self.lanes)
    }
}

impl Stop {
    /// Whether a query over `lanes` may stop with `mask` found colliding.
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn done(self, mask: u32, lanes: u32) -> bool {
        match self {
            Stop::Any => mask != 0,
            Stop::First => mask & 1 != 0 || mask == lanes,
            Stop::All => mask == lanes,
        }
    }
}

impl Model {
    pub(super) fn build(
        chain: &Chain,
        geometry: &RobotGeometry,
        scene: &Scene,
        options: &SphereOptions,
    ) -> Result<Model, CollisionError> {
        non_negative(|| "sphere padding".into(), options.padding)?;
        positive(|| "sphere overshoot".into(), options.overshoot)?;
        let resolved = geometry.resolve(chain)?;
        let given = given_spheres(chain, geometry, &resolved.bodies, options)?;
        let (bodies, groups, spheres) = covers(&resolved.bodies, &given, options);
        let checked: Vec<bool> = resolved.bodies.iter().map(|b| b.check_world).collect();
        let clusters = clusters(&bodies, &checked);
        let mut self_pairs = resolved.self_pairs;
        self_pairs.retain(|&(a, b)| !never_touch(chain, &bodies, &spheres, a, b));
        let blocks = pair_blocks(&clusters, &mut self_pairs);
        let frames_needed = bodies.iter().map(|b| b.frame + 1).max().unwrap_or(0);
        let world = World::new(scene);
        let mut radii = Radii {
            body: bodies.iter().map(|b| b.bound.1).collect(),
            group: groups.iter().map(|g| g.bound.1).collect(),
            sphere: spheres.iter().map(|s| s.1).collect(),
            pair: vec![[0.0; 2]; self_pairs.len()],
            lanes: Default::default(),
        };
        radii.update_lanes();
        let rates = super::sweep::sphere_rates(chain, &bodies, &spheres, &self_pairs);
        Ok(Model {
            radii,
            rates,
            bodies,
            groups,
            centres32: spheres.iter().map(|s| to_f32(s.0)).collect(),
            spheres,
            world,
            clusters,
            self_pairs,
            blocks,
            frames_needed,
        })
    }

    /// Replaces the obstacles by those of `scene`; the robot's part is kept.
    pub(super) fn set_scene(&mut self, scene: &Scene) {
        self.world = World::new(scene);
    }

    /// Bit mask of the lanes in collision (see [`Stop`] for when it returns early), with
    /// the model's own radii.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(super) fn collisions<T: Lane, F: Frames<T> + ?Sized>(
        &self,
        enabled: &[bool],
        frames: &F,
        poses: &mut Poses<T>,
        stop: Stop,
        lanes: u32,
    ) -> u32 {
        self.collisions_with(&self.radii, enabled, frames, poses, stop, lanes)
    }

    /// [`Model::collisions`] with the balls' radii `radii`.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(super) fn collisions_with<T: Lane, F: Frames<T> + ?Sized>(
        &self,
        radii: &Radii,
        enabled: &[bool],
        frames: &F,
        poses: &mut Poses<T>,
        stop: Stop,
        lanes: u32,
    ) -> u32 {
        let mut q = Query {
            enabled,
            radii,
            frames,
            poses,
            stop,
            lanes,
            mask: 0,
        };
        // Bodies are placed a cluster at a time, when first needed: a contact found in the
        // first cluster tested (the hand's, mostly) leaves the others' untouched.
        q.poses.next_query();
        for c in 0..self.clusters.len() {
            if self.cluster_world_hits(&mut q, c) {
                return q.mask;
            }
        }
        for block in &self.blocks {
            if self.block_hits(&mut q, block) {
                return q.mask;
            }
        }
        // No early stop: every body must have been placed, so that lanes with a
        // non-finite pose are in the mask.
        for c in 0..self.clusters.len() {
            self.place_cluster(&mut q, c);
        }
        q.mask
    }

    /// Places the balls of cluster `c`'s bodies and brings the lanes' box of the cluster
    /// (their union) up to date. A lane with a non-finite pose (NaN joint values) joins
    /// the mask: a collision, never a free pass.
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn place_cluster<T: Lane, F: Frames<T> + ?Sized>(&self, q: &mut Query<'_, T, F>, c: usize) {
        if q.poses.cluster_ready[c] == q.poses.query {
            return;
        }
        // The box grows in locals and is stored once. From +-infinity, the first body's
        // min and max are its own bounds (NaN included).
        let (mut lo, mut hi) = (
            [T::splat(f64::INFINITY); 3],
            [T::splat(f64::NEG_INFINITY); 3],
        );
        for &b in &self.clusters[c].bodies {
            let centre = &mut q.poses.body[b];
            q.frames.transform(
                self.bodies[b].frame,
                self.bodies[b].bound.0,
                self.bodies[b].bound32,
                centre,
            );
            q.mask |= (centre[0] + centre[1] + centre[2]).non_finite_mask();
            let r = q.radii.ball::<T>(BODY, b);
            for k in 0..3 {
                lo[k] = lo[k].min(centre[k] - r);
                hi[k] = hi[k].max(centre[k] + r);
            }
        }
        q.poses.cluster_box[c] = (lo, hi);
        q.poses.cluster_ready[c] = q.poses.query;
    }

    /// Tests the bodies of cluster `c` against the enabled obstacles whose boxes meet the
    /// cluster's (found once, so each body tests only those, without a tree query of its
    /// own); true when the query may stop.
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn cluster_world_hits<T: Lane, F: Frames<T> + ?Sized>(
        &self,
        q: &mut Query<'_, T, F>,
        c: usize,
    ) -> bool {
        if self.clusters[c].world.is_empty() {
            return false;
        }
        self.place_cluster(q, c);
        if q.done() {
            return true;
        }
        let (lo, hi) = &q.poses.cluster_box[c];
        let lo = [lo[0].lane_min(), lo[1].lane_min(), lo[2].lane_min()];
        let hi = [hi[0].lane_max(), hi[1].lane_max(), hi[2].lane_max()];
        let mut near = [0u32; CANDIDATES];
        let mut count = 0;
        let overflow = self.world.near::<T>(lo, hi, |o| {
            if !q.enabled.get(o).copied().unwrap_or(false) {
                return false;
            }
            if count == CANDIDATES {
                return true;
            }
            near[count] = o as u32;
            count += 1;
            false
        });
        let bodies = &self.clusters[c].world;
        // Loops, not closures: closures around these calls are too big to be inlined, and
        // everything must inline into the batch's AVX2 copy to run with AVX2.
        if overflow {
            for &b in bodies {
                if self.world_hits(q, b) {
                    return true;
                }
            }
            return false;
        }
        for &b in bodies {
            for &o in &near[..count] {
                if self.obstacle_hits(q, b, o as usize) {
                    return true;
                }
            }
        }
        false
    }

    /// Tests a block of body pairs if the boxes of their clusters meet in a lane not yet
    /// known to collide; true when the query may stop.
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn block_hits<T: Lane, F: Frames<T> + ?Sized>(
        &self,
        q: &mut Query<'_, T, F>,
        block: &PairBlock,
    ) -> bool {
        let (ca, cb) = block.clusters;
        self.place_cluster(q, ca);
        self.place_cluster(q, cb);
        if q.done() {
            return true;
        }
        if ca != cb {
            let ((alo, ahi), (blo, bhi)) = (&q.poses.cluster_box[ca], &q.poses.cluster_box[cb]);
            // Boxes meet where, on every axis, neither lies beyond the other.
            let mut gap = alo[0] - bhi[0];
            for k in 0..3 {
                gap = gap.max(alo[k] - bhi[k]).max(blo[k] - ahi[k]);
            }
            if gap.hit_mask() & !q.mask == 0 {
                return false;
            }
        }
        // A loop, not a closure: everything must inline into the batch's AVX2 copy. The
        // pairs and their growths are sliced once, so the loop indexes neither.
        let radii = q.radii;
        let pairs = &self.self_pairs[block.pairs.clone()];
        for (&pair, &grow) in pairs.iter().zip(&radii.pair[block.pairs.clone()]) {
            if self.pair_hits(q, pair, grow) {
                return true;
            }
        }
        false
    }

    /// Tests body `b` against the obstacles near it; true when the query may stop.
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn world_hits<T: Lane, F: Frames<T> + ?Sized>(
        &self,
        q: &mut Query<'_, T, F>,
        b: usize,
    ) -> bool {
        let (centre, radius) = (q.poses.body[b], q.radii.body[b]);
        let reach = radius + T::MARGIN;
        let lo = std::array::from_fn(|k| centre[k].lane_min() - reach);
        let hi = std::array::from_fn(|k| centre[k].lane_max() + reach);
        // Gathered, then tested in a loop: a closure around the tests is too big to be
        // inlined, and everything must inline into the batch's AVX2 copy.
        let mut near = std::mem::take(&mut q.poses.near);
        near.clear();
        let enabled = q.enabled;
        self.world.near::<T>(lo, hi, |o| {
            if enabled.get(o).copied().unwrap_or(false) {
                near.push(o as u32);
            }
            false
        });
        let mut hit = false;
        for &o in &near {
            if self.obstacle_hits(q, b, o as usize) {
                hit = true;
                break;
            }
        }
        q.poses.near = near;
        hit
    }

    /// Tests body `b` against obstacle `o`: its ball, then its groups' balls, then their
    /// spheres, in the lanes not yet known to collide; true when the query may stop.
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn obstacle_hits<T: Lane, F: Frames<T> + ?Sized>(
        &self,
        q: &mut Query<'_, T, F>,
        b: usize,
        o: usize,
    ) -> bool {
        let body = &self.bodies[b];
        let obstacle = &T::obstacles(&self.world)[o];
        let near = obstacle
            .excess(q.poses.body[b], q.radii.ball(BODY, b))
            .hit_mask();
        if near & !q.mask == 0 {
            return false;
        }
        self.place_body(b, q.frames, q.poses);
        for g in body.groups.clone() {
            if obstacle
                .excess(q.poses.group[g], q.radii.ball(GROUP, g))
                .hit_mask()
                & !q.mask
                == 0
            {
                continue;
            }
            // Spheres are placed as the loop reaches them: one that touches leaves the
            // rest of its group unplaced. The group's slices are cut once (all the same
            // length), so the loop indexes nothing.
            let range = self.groups[g].spheres.clone();
            let (r64, r32) = q.radii.balls(SPHERE, range.clone());
            let model = self.spheres[range.clone()]
                .iter()
                .zip(&self.centres32[range.clone()]);
            let poses = q.poses.centres[range].iter_mut();
            let placed = &mut q.poses.group_placed[g];
            let (stop, lanes) = (q.stop, q.lanes);
            for (i, (((ball, c32), pose), (r64, r32))) in
                model.zip(poses).zip(r64.iter().zip(r32)).enumerate()
            {
                if i >= *placed as usize {
                    q.frames.transform(body.frame, ball.0, *c32, pose);
                    *placed += 1;
                }
                let r = T::ball_radius(|| *r64, || *r32);
                q.mask |= obstacle.excess(*pose, r).hit_mask();
                if stop.done(q.mask, lanes) {
                    return true;
                }
            }
        }
        false
    }

    /// Tests the bodies of a self pair `(a, b)` against each other; true when the query may
    /// stop. They are tested with the model's own radii grown by the pair's `grow` (its
    /// [`Radii::pair`]): a stretch grows each body by what it moves relative to the other.
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn pair_hits<T: Lane, F: Frames<T> + ?Sized>(
        &self,
        q: &mut Query<'_, T, F>,
        (a, b): (usize, usize),
        [grow_a, grow_b]: [f64; 2],
    ) -> bool {
        let (ba, bb) = (&self.bodies[a], &self.bodies[b]);
        let near = ball_excess(
            q.poses.body[a],
            self.radii.body[a] + grow_a,
            q.poses.body[b],
            self.radii.body[b] + grow_b,
        );
        if near.hit_mask() & !q.mask == 0 {
            return false;
        }
        self.place_body(a, q.frames, q.poses);
        self.place_body(b, q.frames, q.poses);
        for ga in ba.groups.clone() {
            for gb in bb.groups.clone() {
                if self.group_pair_hits(q, (ga, ba.frame, grow_a), (gb, bb.frame, grow_b)) {
                    return true;
                }
            }
        }
        false
    }

    #[cfg_attr(not(debug_assertions), inline(always))]
    fn group_pair_hits<T: Lane, F: Frames<T> + ?Sized>(
        &self,
        q: &mut Query<'_, T, F>,
        (ga, fa, grow_a): (usize, usize, f64),
        (gb, fb, grow_b): (usize, usize, f64),
    ) -> bool {
        let (a, b) = (&self.groups[ga], &self.groups[gb]);
        let near = ball_excess(
            q.poses.group[ga],
            self.radii.group[ga] + grow_a,
            q.poses.group[gb],
            self.radii.group[gb] + grow_b,
        );
        if near.hit_mask() & !q.mask == 0 {
            return false;
        }
        self.place_group(ga, fa, q.frames, q.poses);
        self.place_group(gb, fb, q.frames, q.poses);
        // Slices cut once, so the loops index nothing; each radius is put in lanes once.
        let sphere = |g: &Group| {
            let r = g.spheres.clone();
            q.poses.centres[r.clone()].iter().zip(&self.radii.sphere[r])
        };
        let (stop, lanes) = (q.stop, q.lanes);
        for (ci, &ri) in sphere(a) {
            let ri = T::radius(ri + grow_a);
            for (cj, &rj) in sphere(b) {
                q.mask |= lane_ball_excess(*ci, ri, *cj, T::radius(rj + grow_b)).hit_mask();
                if stop.done(q.mask, lanes) {
                    return true;
                }
            }
        }
        false
    }

    /// Transforms a body's group bounds, once per query.
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn place_body<T: Lane, F: Frames<T> + ?Sized>(
        &self,
        b: usize,
        frames: &F,
        poses: &mut Poses<T>,
    ) {
        if poses.body_ready[b] == poses.query {
            return;
        }
        let body = &self.bodies[b];
        for g in body.groups.clone() {
            let group = &self.groups[g];
            frames.transform(
                body.frame,
                group.bound.0,
                group.bound32,
                &mut poses.group[g],
            );
            poses.group_placed[g] = 0;
        }
        poses.body_ready[b] = poses.query;
    }

    /// Transforms those of a group's spheres not yet placed in this query (after its body
    /// was placed).
    #[cfg_attr(not(debug_assertions), inline(always))]
    fn place_group<T: Lane, F: Frames<T> + ?Sized>(
        &self,
        g: usize,
        frame: usize,
        frames: &F,
        poses: &mut Poses<T>,
    ) {
        let spheres = self.groups[g].spheres.clone();
        let placed = spheres.start + poses.group_placed[g] as usize;
        for s in placed..spheres.end {
            frames.transform(
                frame,
                self.spheres[s].0,
                self.centres32[s],
                &mut poses.centres[s],
            );
        }
        poses.group_placed[g] = spheres.len() as u32;
    }

    /// Smallest clearance between the spheres and the enabled obstacles or checked pairs.
    pub(super) fn distance(
        &self,
        enabled: &[bool],
        frames: &[IsometryMatrix3<f64>],
        poses: &mut Poses<f64>,
    ) -> f64 {
        poses.next_query();
        for (b, body) in self.bodies.iter().enumerate() {
            self.place_body(b, frames, poses);
            for g in body.groups.clone() {
                self.place_group(g, body.frame, frames, poses);
            }
        }
        let mut best = f64::INFINITY;
        for &b in self.clusters.iter().flat_map(|c| &c.world) {
            for (obstacle, _) in self
                .world
                .obstacles
                .iter()
                .zip(enabled)
                .filter(|(_, on)| **on)
            {
                for s in self.bodies[b].spheres.clone() {
                    best = best.min(obstacle.distance(poses.centres[s]) - self.spheres[s].1);
                }
            }
        }
        for &(a, b) in &self.self_pairs {
            for i in self.bodies[a].spheres.clone() {
                for j in self.bodies[b].spheres.clone() {
                    let d = sub3(poses.centres[i], poses.centres[j]);
                    best = best.min(dot3(d, d).sqrt() - self.spheres[i].1 - self.spheres[j].1);
                }
            }
        }
        best.max(0.0)
    }
}

/// `|a - b|^2 - (ra + rb)^2`: at most zero when the balls touch.
#[cfg_attr(not(debug_assertions), inline(always))]
fn ball_excess<T: Lane>(a: P3<T>, ra: f64, b: P3<T>, rb: f64) -> T {
    lane_ball_excess(a, T::radius(ra), b, T::radius(rb))
}

/// [`ball_excess`] with the radii already in lanes.
#[cfg_attr(not(debug_assertions), inline(always))]
fn lane_ball_excess<T: Lane>(a: P3<T>, ra: T, b: P3<T>, rb: T) -> T {
    let d = sub3(a, b);
    super::world::excess_of(dot3(d, d), ra + rb)
}

/// A ball containing all of `balls` (centre of their bounding box, radius to the farthest).
fn bounding_ball(balls: &[Ball]) -> Ball {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for (c, r) in balls {
        for k in 0..3 {
            lo[k] = lo[k].min(c[k] - r);
            hi[k] = hi[k].max(c[k] + r);
        }
    }
    let centre: [f64; 3] = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
    let reach = |(c, r): &Ball| dot3(sub3(*c, centre), sub3(*c, centre)).sqrt() + r;
    (centre, balls.iter().map(reach).fold(0.0, f64::max))
}

/// Whether the kinematics can never bring bodies `a` and `b` into contact for joint values
/// within the chain's limits: every sphere of the body further out, swept through the
/// joints between them, misses every sphere of the other.
///
/// Sweeping a ball (centre `c`, radius `r`) about a joint axis through a full revolution
/// gives at most the ball about `c`'s foot on the axis with radius `r` plus `c`'s distance
/// from the axis; the foot lies on the axis, so it is fixed in the parent frame. That bound
/// serves every joint but the one next to the nearer body, which is swept over its limited
/// range only ([`sweep_misses`]). A prismatic joint between them means no proof.
fn never_touch(chain: &Chain, bodies: &[SphereBody], spheres: &[Ball], a: usize, b: usize) -> bool {
    let (near, far) = if bodies[a].frame <= bodies[b].frame {
        (a, b)
    } else {
        (b, a)
    };
    let (first, last) = (bodies[near].frame + 1, bodies[far].frame);
    if first > last {
        return false;
    }
    // Frames off the path (past the chain's dof + 1) do not follow this sequence (the
    // fingers ride on the hand, not on each other): no proof, the pair stays.
    let joint = |k: usize| {
        chain
            .joints()
            .get(k - 1)
            .filter(|j| k <= chain.dof() && j.kind() != JointKind::Prismatic)
    };
    if (first..=last).any(|k| joint(k).is_none()) {
        return false;
    }
    let others = &spheres[bodies[near].spheres.clone()];
    spheres[bodies[far].spheres.clone()].iter().all(|&(c, r)| {
        let (mut centre, mut radius) = (Vector3::from(c), r);
        for k in (first + 1..=last).rev() {
            let Some(j) = joint(k) else { return false };
            let axis = j.axis().into_inner();
            let foot = axis * centre.dot(&axis);
            radius += (centre - foot).norm();
            centre = (j.origin() * Point3::from(foot)).coords;
        }
        joint(first).is_some_and(|j| sweep_misses(j, (centre, radius), others))
    })
}

/// Angle steps a sweep is cut into at most (2^14 over the range).
const SWEEP_DEPTH: u32 = 14;

/// Whether the ball `(c, r)` (child frame of `joint`), turned over the joint's range
/// (the limits bound the joint value, the turn is that plus its offset; a full turn when
/// unlimited), misses every ball of `others` (parent frame). Over an
/// angle interval of half-width `h` about `t`, the centre stays within `rho * h` of its
/// place at `t` (the arc is at most that long, `rho` its distance from the axis), so the
/// ball stays inside the ball of radius `r + rho * h` there; an interval whose bound
/// touches something is halved, down to [`SWEEP_DEPTH`] halvings.
fn sweep_misses(
    joint: &reach_kinematics::Joint,
    (c, r): (Vector3<f64>, f64),
    others: &[Ball],
) -> bool {
    let limits = joint.limits();
    let (lo, hi) = match limits.lower.is_finite() && limits.upper.is_finite() {
        true => (limits.lower, limits.upper),
        false => (-std::f64::consts::PI, std::f64::consts::PI),
    };
    if hi < lo {
        return false;
    }
    let axis = joint.axis();
    let rho = (c - axis.into_inner() * c.dot(axis)).norm();
    let misses = |t: f64, h: f64| {
        let rot = nalgebra::Rotation3::from_axis_angle(axis, t + joint.offset());
        let p = joint.origin() * Point3::from(rot * c);
        let reach = r + rho * h;
        others
            .iter()
            .all(|(o, ro)| (Vector3::from(*o) - p.coords).norm() > reach + ro)
    };
    // Depth-first over the interval tree, with an explicit stack (no allocation beyond it).
    let mut stack = vec![(lo, hi, 0u32)];
    while let Some((a, b, depth)) = stack.pop() {
        let (t, h) = (0.5 * (a + b), 0.5 * (b - a));
        if misses(t, h) {
            continue;
        }
        if depth >= SWEEP_DEPTH || h == 0.0 {
            return false;
        }
        stack.push((a, t, depth + 1));
        stack.push((t, b, depth + 1));
    }
    true
}

/// Bodies grouped by [`CLUSTER_FRAMES`] consecutive frames, farthest from the base first.
fn clusters(bodies: &[SphereBody], check_world: &[bool]) -> Vec<Cluster> {
    let last = bodies.iter().map(|b| b.frame).max().unwrap_or(0) / CLUSTER_FRAMES;
    (0..=last)
        .rev()
        .map(|c| {
            let members: Vec<usize> = (0..bodies.len())
                .filter(|&b| bodies[b].frame / CLUSTER_FRAMES == c)
                .collect();
            let mut world: Vec<usize> = members
                .iter()
                .copied()
                .filter(|&b| check_world[b])
                .collect();
            world.sort_by_key(|&b| std::cmp::Reverse(bodies[b].frame));
            Cluster {
                bodies: members,
                world,
            }
        })
        .filter(|c| !c.bodies.is_empty())
        .collect()
}

/// The sphere covers of every body's primitives: bodies, their groups (one per primitive)
/// and the padded spheres.
fn covers(
    resolved: &[ResolvedBody],
    given: &[Option<Vec<Ball>>],
    options: &SphereOptions,
) -> (Vec<SphereBody>, Vec<Group>, Vec<Ball>) {
    let (mut bodies, mut groups, mut spheres) = (Vec::new(), Vec::new(), Vec::new());
    let cap = options.max_spheres_per_shape.max(1);
    for (body, given) in resolved.iter().zip(given) {
        let (first_group, first_sphere) = (groups.len(), spheres.len());
        let sets: Vec<Vec<Ball>> = match given {
            Some(balls) => split(balls),
            // A primitive's cover of many spheres (a box's grid) in groups of neighbours,
            // so an obstacle near one corner skips the rest.
            None => body
                .primitives
                .iter()
                .flat_map(|p| {
                    let balls = cover::cover(&p.shape, &p.pose, options.overshoot, cap);
                    match balls.len() > COVER_GROUP {
                        true => split(&balls),
                        false => vec![balls],
                    }
                })
                .collect(),
        };
        for balls in sets {
            let start = spheres.len();
            spheres.extend(balls.into_iter().map(|(c, r)| (c, r + options.padding)));
            let bound = bounding_ball(&spheres[start..]);
            groups.push(Group {
                spheres: start..spheres.len(),
                bound32: to_f32(bound.0),
                bound,
            });
        }
        bodies.push(SphereBody {
            name: body.name.clone(),
            frame: body.frame,
            groups: first_group..groups.len(),
            spheres: first_sphere..spheres.len(),
            bound32: to_f32(bounding_ball(&spheres[first_sphere..]).0),
            bound: bounding_ball(&spheres[first_sphere..]),
        });
    }
    (bodies, groups, spheres)
}

/// Covers of more spheres than this are split into groups ([`split`]).
const COVER_GROUP: usize = 8;

/// Spheres per group of a given (fitted) body or a split cover: a body's bound, then a
/// group's, reject most obstacles before its spheres are placed. Few large groups beat many
/// small ones: on MotionBenchMaker's problems 16 cost about 3 % less per state than 4, as
/// each group's test costs about what a sphere's does.
const GIVEN_GROUP: usize = 16;

/// A given body's spheres in groups of at most [`GIVEN_GROUP`] neighbours: halved along
/// the axis their centres spread most on, again and again (compact groups have small
/// bounding balls, which reject more obstacles before their spheres are tested).
fn split(balls: &[Ball]) -> Vec<Vec<Ball>> {
    if balls.len() <= GIVEN_GROUP {
        return vec![balls.to_vec()];
    }
    let spread = |k: usize| {
        let (lo, hi) = balls
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), b| {
                (l.min(b.0[k]), h.max(b.0[k]))
            });
        hi - lo
    };
    let axis = (0..3)
        .max_by(|&a, &b| spread(a).total_cmp(&spread(b)))
        .unwrap_or(0);
    let mut sorted = balls.to_vec();
    sorted.sort_by(|a, b| a.0[axis].total_cmp(&b.0[axis]));
    // Cut where both halves fill whole groups as far as they can.
    let groups = sorted.len().div_ceil(GIVEN_GROUP);
    let cut = (groups / 2) * sorted.len() / groups;
    let (left, right) = sorted.split_at(cut.max(1));
    let mut out = split(left);
    out.extend(split(right));
    out
}

/// Per body, the spheres `options.spheres` gives it, moved from its link frame into its
/// chain frame (checked: finite centres, positive radii, at least one sphere); else, for a
/// body with a triangle mesh, spheres fitted to all its shapes with `options.fit`; else
/// `None` (the primitives' covers).
fn given_spheres(
    chain: &Chain,
    geometry: &RobotGeometry,
    resolved: &[ResolvedBody],
    options: &SphereOptions,
) -> Result<Vec<Option<Vec<Ball>>>, CollisionError> {
    geometry
        .bodies()
        .iter()
        .zip(resolved)
        .map(|(body, placed)| {
            let Some(link) = options.spheres.as_ref().and_then(|m| m.link(&body.name)) else {
                return fitted(placed, options);
            };
            let frame_from_link = chain
                .link(&body.link)
                .ok_or_else(|| CollisionError::UnknownLink {
                    name: body.link.clone(),
                })?
                .frame_from_link();
            if link.spheres.is_empty() {
                return Err(CollisionError::EmptyGeometry {
                    what: format!("the given spheres of body {}", body.name),
                });
            }
            link.spheres
                .iter()
                .map(|(c, r)| {
                    positive(
                        || format!("a given sphere radius of body {}", body.name),
                        *r,
                    )?;
                    let p = frame_from_link * c;
                    if !p.coords.iter().all(|x| x.is_finite()) {
                        return Err(CollisionError::NonFinitePose {
                            what: format!("a given sphere centre of body {}", body.name),
                        });
                    }
                    Ok(([p.x, p.y, p.z], *r))
                })
                .collect::<Result<Vec<Ball>, _>>()
                .map(Some)
        })
        .collect()
}

/// Spheres fitted to a body with a triangle mesh (in its chain frame, unpadded: the
/// padding comes with the covers); `None` for a body of primitives only.
fn fitted(
    body: &ResolvedBody,
    options: &SphereOptions,
) -> Result<Option<Vec<Ball>>, CollisionError> {
    let mesh = |p: &crate::shape::Primitive| matches!(p.shape, crate::shape::Shape::TriMesh { .. });
    if !body.primitives.iter().any(mesh) {
        return Ok(None);
    }
    let shapes: Vec<super::FitShape<'_>> = body
        .primitives
        .iter()
        .map(super::FitShape::Primitive)
        .collect();
    let fit = super::fit_spheres(&shapes, &options.fit)?;
    Ok(Some(
        fit.spheres
            .iter()
            .map(|(c, r)| ([c.x, c.y, c.z], *r))
            .collect(),
    ))
}

/// Sorts the pairs by the clusters of their bodies and cuts them into one block per pair
/// of clusters.
fn pair_blocks(clusters: &[Cluster], pairs: &mut [(usize, usize)]) -> Vec<PairBlock> {
    let cluster_of = |b: usize| {
        clusters
            .iter()
            .position(|c| c.bodies.contains(&b))
            .unwrap_or(0)
    };
    let key = |&(a, b): &(usize, usize)| {
        let (ca, cb) = (cluster_of(a), cluster_of(b));
        (ca.min(cb), ca.max(cb))
    };
    pairs.sort_by_key(key);
    let mut blocks: Vec<PairBlock> = Vec::new();
    for (i, pair) in pairs.iter().enumerate() {
        match blocks.last_mut() {
            Some(block) if block.clusters == key(pair) => block.pairs.end = i + 1,
            _ => blocks.push(PairBlock {
                clusters: key(pair),
                pairs: i..i + 1,
            }),
        }
    }
    blocks
}

#[cfg(test)]
mod tests {
    use super::*;
    use reach_kinematics::nalgebra::Isometry3;
    use reach_kinematics::{ChainBuilder, JointLimits, JointSpec};

    fn one_joint(limits: Option<JointLimits>) -> Chain {
        let spec = JointSpec::revolute("j", Isometry3::translation(0.0, 0.0, 0.5), Vector3::z());
        let spec = match limits {
            Some(l) => spec.with_limits(l),
            None => spec,
        };
        ChainBuilder::new().joint(spec).build().unwrap()
    }

    /// A ball at (1, 0) of the child frame turned about z by a quarter turn sweeps the arc
    /// from (1, 0) to (0, 1), 0.5 above the parent's origin.
    #[test]
    fn a_limited_sweep_misses_only_what_lies_off_its_arc() {
        let chain = one_joint(Some(JointLimits::new(0.0, std::f64::consts::FRAC_PI_2)));
        let joint = &chain.joints()[0];
        let ball = (Vector3::new(1.0, 0.0, 0.0), 0.1);
        let at = |x: f64, y: f64, r: f64| [([x, y, 0.5], r)];
        // Behind and below the arc: free over the quarter turn.
        assert!(sweep_misses(joint, ball, &at(-1.0, 0.0, 0.1)));
        assert!(sweep_misses(joint, ball, &at(0.0, -1.0, 0.1)));
        // On the arc (45 degrees), and just within reach of its end: touched.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!(!sweep_misses(joint, ball, &at(h, h, 0.01)));
        assert!(!sweep_misses(joint, ball, &at(0.0, 1.09, 0.0)));
        // Just out of reach of its end: free (the bound tightens as the steps halve).
        assert!(sweep_misses(joint, ball, &at(0.0, 1.11, 0.0)));
        // Unlimited: a full turn reaches (-1, 0) too.
        let full = one_joint(None);
        assert!(!sweep_misses(&full.joints()[0], ball, &at(-1.0, 0.0, 0.1)));
    }

    /// On the MotionBenchMaker Panda the limited sweeps prove pairs apart (a full turn of
    /// every joint proved none there).
    #[test]
    fn limited_sweeps_drop_pairs_on_the_mbm_panda() {
        let chain = reach_kinematics::robots::panda();
        let geometry = crate::panda::mbm_geometry().unwrap();
        let options = SphereOptions {
            padding: 0.0,
            overshoot: 0.01,
            ..Default::default()
        };
        let resolved = geometry.resolve(&chain).unwrap();
        let model = Model::build(&chain, &geometry, &Scene::new(), &options).unwrap();
        assert!(model.self_pairs.len() < resolved.self_pairs.len());
        assert!(
            model
                .self_pairs
                .iter()
                .all(|p| resolved.self_pairs.contains(p))
        );
    }

    /// Queries are told apart by their number: answers stay right across its wrap.
    #[test]
    fn queries_stay_apart_across_the_count_wrapping() {
        let chain = reach_kinematics::robots::panda();
        let geometry = crate::panda::geometry(&Default::default()).unwrap();
        let scene = crate::stacking_scene();
        let model = Model::build(&chain, &geometry, &scene, &Default::default()).unwrap();
        let mut poses = Poses::<f64>::new(&model);
        let mut data = chain.new_data();
        let mut check = |q: &[f64], poses: &mut Poses<f64>| {
            chain.update_frames(q, &mut data).unwrap();
            let enabled = vec![true; scene.objects().len()];
            model.collisions(&enabled, data.frames(), poses, Stop::Any, 1) != 0
        };
        let free = reach_kinematics::robots::PANDA_NEUTRAL;
        let blocked = [0.0, 1.7, 0.0, -0.3, 0.0, 2.0, 0.0]; // the hand in the table
        poses.query = u32::MAX - 2;
        for _ in 0..3 {
            assert!(check(&blocked, &mut poses));
            assert!(!check(&free, &mut poses));
        }
        assert!(poses.query < 10, "{}", poses.query);
        assert!((model.distance(&[true; 0], data.frames(), &mut poses)).is_finite());
    }
}
