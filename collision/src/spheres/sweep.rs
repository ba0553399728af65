//! Stretches of an edge proven free with one state each.
//!
//! Along a straight edge the joints move at constant rates, so a sphere's centre moves at
//! most `v = sum_j rate_j |to_j - from_j|` per unit of the edge's parameter, where `rate_j`
//! bounds the centre's speed per unit speed of joint `j` over every configuration (the
//! distance from joint `j`'s axis to the centre, bounded by the lengths of the links in
//! between). Over a stretch of half-width `h` about a state, the sphere stays inside the
//! sphere at that state grown by `h v`; so if every grown sphere (and every ball around
//! them, grown by the most any of its spheres moves) is free at the middle state, every
//! configuration of the stretch is free, and with it every state the plain check would
//! test there. Stretches whose middle state fails are split and tried again, down to the
//! states themselves, so the answer is the plain check's.

use super::cover::Ball;
use super::model::{Model, Radii, SphereBody};
use reach_kinematics::{Chain, JointSource};

/// Largest growth (m) of a sphere for a stretch to be tried at once: beyond it a stretch
/// near an obstacle fails and costs a check for nothing.
pub(super) const MAX_GROWTH: f64 = 0.03;

/// Each level of stretches is this many times shorter than the one before.
pub(super) const SPLIT: usize = 2;

/// Shortest stretch (states) tried at once; shorter ones are checked state by state.
pub(super) const MIN_STRETCH: usize = 4;

/// Bounds on the spheres' speeds per unit speed of each chain joint.
#[derive(Clone, Debug)]
pub(super) struct Rates {
    /// Per joint, one entry a sphere (joint-major, so an edge's sums run over contiguous
    /// spheres): a bound on the speed of the sphere's centre per unit speed of the
    /// joint, over every configuration.
    pub(super) sphere: Vec<f64>,
    /// Per joint, the largest over the spheres: the speed bound of any sphere, in `dof`
    /// products, which decides cheaply whether an edge is worth sweeping.
    pub(super) most: Vec<f64>,
    /// Per self pair: which of its two bodies moves relative to the other (1 for the
    /// second) and the first joint that moves it so (the joints before move both as one
    /// rigid whole); `None` where that does not hold (a frame off the path driven by a chain
    /// joint), and both grow by all they move.
    pub(super) pairs: Vec<Option<(usize, usize)>>,
}

impl Rates {
    /// A bound on every sphere's speed along the edge `from` -> `to`; summed last joint
    /// first, as [`Sweep::set_edge`] sums each sphere's, so it holds in floating point too.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(super) fn fastest_bound(&self, from: &[f64], to: &[f64]) -> f64 {
        let moves = from.iter().zip(to).map(|(a, b)| (b - a).abs());
        self.most.iter().zip(moves).rev().map(|(r, m)| r * m).sum()
    }
}

/// Per sphere and chain joint (`dof` entries a sphere), a bound on the speed of the
/// sphere's centre per unit speed of the joint, over every configuration; `None` when a
/// prismatic chain joint, or a frame off the path driven by one, leaves it unbounded
/// (those chains keep the plain check).
///
/// A frame's origin moves at most `origin_j` and the frame turns at most `turn_j` per unit
/// speed of joint `j`; a point at distance `d` from its frame's origin then moves at most
/// `origin_j + d turn_j`. A child frame at offset `t` from its parent's origin inherits
/// `origin + |t| turn` and `turn`, and its own joint adds its multiplier to `turn`.
pub(super) fn sphere_rates(
    chain: &Chain,
    bodies: &[SphereBody],
    spheres: &[Ball],
    self_pairs: &[(usize, usize)],
) -> Option<Rates> {
    let dof = chain.dof();
    let extras = chain.extra_frames();
    let frames = 1 + dof + extras.len();
    let (mut origin, mut turn) = (vec![0.0; frames * dof], vec![0.0; frames * dof]);
    // Per frame, the number of leading chain joints that move it, each as part of one
    // rigid whole with everything after it (the chain frame it rides on); `None` for a
    // frame a chain joint also turns on its own.
    let mut rigid_after: Vec<Option<usize>> = (0..=dof).map(Some).collect();
    let mut child = |parent: usize, frame: usize, reach: f64, own: Option<(usize, f64)>| {
        for j in 0..dof {
            origin[frame * dof + j] = origin[parent * dof + j] + reach * turn[parent * dof + j];
            turn[frame * dof + j] = turn[parent * dof + j];
        }
        if let Some((j, m)) = own {
            turn[frame * dof + j] += m.abs();
        }
    };
    for (i, joint) in chain.joints().iter().enumerate() {
        if !joint.kind().is_rotational() {
            return None;
        }
        child(
            i,
            i + 1,
            joint.origin().translation.vector.norm(),
            Some((i, 1.0)),
        );
    }
    for (k, e) in extras.iter().enumerate() {
        let (parent, frame) = (e.parent_frame(), 1 + dof + k);
        let mut reach = e.origin().translation.vector.norm();
        let own = match (e.kind().is_rotational(), e.source()) {
            (true, JointSource::Chain(j)) => Some((j, e.multiplier())),
            (false, JointSource::Chain(_)) => return None,
            (true, JointSource::Extra(_)) => None,
            (false, JointSource::Extra(j)) => {
                // A slide fixed during an edge: as far as the joint's limits let it reach.
                let limits = chain.extra_joints().get(j)?.limits();
                let slide = |v: f64| (e.multiplier() * v + e.offset()).abs();
                reach += slide(limits.lower).max(slide(limits.upper));
                None
            }
        };
        if parent >= frame || !reach.is_finite() || own.is_some_and(|(j, _)| j >= dof) {
            return None;
        }
        rigid_after.push(rigid_after[parent].filter(|_| own.is_none()));
        child(parent, frame, reach, own);
    }
    let mut rates = Vec::with_capacity(spheres.len() * dof);
    for body in bodies {
        for (c, _) in &spheres[body.spheres.clone()] {
            let d = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
            let f = body.frame * dof;
            rates.extend((0..dof).map(|j| origin[f + j] + d * turn[f + j]));
        }
    }
    let count = rates.len() / dof.max(1);
    let rates: Vec<f64> = (0..dof)
        .flat_map(|j| (0..count).map(move |s| (j, s)))
        .map(|(j, s)| rates[s * dof + j])
        .collect();
    let most = rates
        .chunks_exact(count.max(1))
        .map(|column| column.iter().copied().fold(0.0, f64::max))
        .collect();
    let pairs = self_pairs
        .iter()
        .map(|&(a, b)| {
            let (da, db) = (rigid_after[bodies[a].frame]?, rigid_after[bodies[b].frame]?);
            Some(if da <= db { (1, da) } else { (0, db) })
        })
        .collect();
    rates.iter().all(|r| r.is_finite()).then_some(Rates {
        sphere: rates,
        most,
        pairs,
    })
}

/// The buffers of a swept edge check.
#[derive(Clone, Debug, Default)]
pub(super) struct Sweep {
    /// How far (m) each sphere, group ball and body ball moves per unit of the edge's
    /// parameter.
    pub(super) speed: Radii,
    /// Per body, `dof + 1` entries: the most any of its spheres moves per unit of the
    /// edge's parameter through joints `d..` (entry `d`).
    after: Vec<f64>,
    /// How far each joint moves over the edge (rad, or m).
    moves: Vec<f64>,
    /// The radii grown for the current level.
    pub(super) radii: Radii,
    /// Stretches of states (first, last; 1-based) to try at the current level, and those
    /// left for the next.
    pub(super) stretches: Vec<(u32, u32)>,
    pub(super) next: Vec<(u32, u32)>,
}

impl Sweep {
    /// Sets each ball's speed along the edge `from` -> `to`, and returns the fastest.
    /// Inlined into the batch's AVX2 copy, where its sums and maxima run four to a vector.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(super) fn set_edge(
        &mut self,
        model: &Model,
        rates: &Rates,
        from: &[f64],
        to: &[f64],
    ) -> f64 {
        let dof = from.len();
        let count = model.spheres.len();
        self.moves.clear();
        self.moves
            .extend(from.iter().zip(to).map(|(a, b)| (b - a).abs()));
        let speed = &mut self.speed;
        // Every entry is written below (the last joint's products first), so the buffers
        // are zeroed only when their sizes change: `after`'s entries `dof` stay zero.
        if speed.sphere.len() != count || dof == 0 {
            speed.sphere.clear();
            speed.sphere.resize(count, 0.0);
        }
        let after = model.bodies.len() * (dof + 1);
        if self.after.len() != after {
            self.after.clear();
            self.after.resize(after, 0.0);
        }
        // Joint by joint, last first, over all spheres at once: after joint `j`, a
        // sphere's running sum is its speed through joints `j..` (its share of each
        // body's `after[j]`), and after joint 0 its speed.
        for j in (0..dof).rev() {
            let m = self.moves[j];
            let column = &rates.sphere[j * count..(j + 1) * count];
            if j + 1 == dof {
                // The first term: `0 + r m` is `r m` exactly (both are non-negative).
                for (v, r) in speed.sphere.iter_mut().zip(column) {
                    *v = r * m;
                }
            } else {
                for (v, r) in speed.sphere.iter_mut().zip(column) {
                    *v += r * m;
                }
            }
            for (b, body) in model.bodies.iter().enumerate() {
                self.after[b * (dof + 1) + j] = most(&speed.sphere[body.spheres.clone()]);
            }
        }
        // Loops over slices sized once, not `extend` over a `map`: LLVM left that out of
        // line, compiled without AVX2.
        speed.group.resize(model.groups.len(), 0.0);
        for (v, g) in speed.group.iter_mut().zip(&model.groups) {
            *v = most(&speed.sphere[g.spheres.clone()]);
        }
        speed.body.resize(model.bodies.len(), 0.0);
        for (v, b) in speed.body.iter_mut().zip(&model.bodies) {
            *v = most(&speed.sphere[b.spheres.clone()]);
        }
        most(&speed.sphere)
    }

    /// Grows the model's radii by `half_width` (in the edge's parameter) times each ball's
    /// speed. Loops over slices sized once, not `extend` over a `map` (LLVM left those out
    /// of line, compiled without AVX2), inlined into the batch's AVX2 copy.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(super) fn grow(&mut self, model: &Model, half_width: f64) {
        let (radii, speed) = (&mut self.radii, &self.speed);
        grown(
            &mut radii.sphere,
            &model.radii.sphere,
            &speed.sphere,
            half_width,
        );
        grown(
            &mut radii.group,
            &model.radii.group,
            &speed.group,
            half_width,
        );
        grown(&mut radii.body, &model.radii.body, &speed.body, half_width);
        radii.update_lanes();
        let Some(rates) = &model.rates else {
            radii.pair.clear();
            return;
        };
        let stride = rates.most.len() + 1;
        let after = &self.after;
        radii
            .pair
            .resize(model.self_pairs.len().min(rates.pairs.len()), [0.0; 2]);
        let pairs = model.self_pairs.iter().zip(&rates.pairs);
        for (out, (&(a, b), how)) in radii.pair.iter_mut().zip(pairs) {
            *out = match *how {
                Some((0, d)) => [half_width * after[a * stride + d], 0.0],
                Some((_, d)) => [0.0, half_width * after[b * stride + d]],
                None => [
                    half_width * after[a * stride],
                    half_width * after[b * stride],
                ],
            };
        }
    }
}

/// `out[i] = base[i] + half_width * speed[i]`, as many as both have.
#[cfg_attr(not(debug_assertions), inline(always))]
fn grown(out: &mut Vec<f64>, base: &[f64], speed: &[f64], half_width: f64) {
    out.resize(base.len().min(speed.len()), 0.0);
    for ((o, r), v) in out.iter_mut().zip(base).zip(speed) {
        *o = r + half_width * v;
    }
}

/// The largest of `values` (0 if none; all are finite and non-negative), in four
/// independent running maxima, so it does not wait on one chain of comparisons.
#[cfg_attr(not(debug_assertions), inline(always))]
fn most(values: &[f64]) -> f64 {
    // A plain comparison, not `f64::max`: without NaN to handle it is one `maxpd` for two
    // values, where `f64::max`'s NaN rule cost three instructions a value.
    let max = |a: f64, b: f64| if b > a { b } else { a };
    let mut acc = [0.0f64; 4];
    let mut chunks = values.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            acc[k] = max(acc[k], c[k]);
        }
    }
    let rest = chunks.remainder().iter().copied().fold(0.0, max);
    acc.iter().copied().fold(rest, max)
}

/// The longest stretch (states, a power of [`SPLIT`] times [`MIN_STRETCH`]) of an edge of
/// `states` states whose spheres grow at most [`MAX_GROWTH`] when the fastest moves
/// `fastest` over the whole edge; `None` if even [`MIN_STRETCH`] states grow more, or the
/// edge has fewer than two such stretches.
pub(super) fn longest_stretch(states: usize, fastest: f64) -> Option<usize> {
    let growth = |len: usize| fastest * (len - 1) as f64 / (2 * states) as f64;
    let mut len = MIN_STRETCH;
    if growth(len) > MAX_GROWTH || states < 2 * len {
        return None;
    }
    while growth(len * SPLIT) <= MAX_GROWTH && states >= 2 * len * SPLIT {
        len *= SPLIT;
    }
    Some(len)
}

#[cfg(test)]
mod tests {
    use super::super::SphereChecker;
    use super::*;
    use crate::{Body, Primitive, RobotGeometry, Scene, Shape, panda};
    use rand::{RngExt, SeedableRng};
    use reach_kinematics::robots;

    /// The Panda from its URDF, and a ball on each finger: frames off the path, on slides.
    fn panda_with_fingers() -> (Chain, RobotGeometry) {
        let chain = Chain::from_urdf_str(robots::PANDA_URDF, "panda_link0", "panda_hand_tcp")
            .expect("the URDF loads");
        assert!(!chain.extra_frames().is_empty());
        let mut g = panda::geometry(&Default::default()).expect("the geometry builds");
        for finger in ["panda_leftfinger", "panda_rightfinger"] {
            let ball = Primitive::at(Shape::sphere(0.012).unwrap(), [0.0, 0.0, 0.03]);
            let pad = format!("{finger} pad");
            g.add_body(Body::new(&pad, finger, vec![ball])).unwrap();
            for other in [
                "panda_hand",
                "panda_leftfinger",
                "panda_rightfinger",
                "camera",
            ] {
                g.allow(&pad, other).unwrap();
            }
        }
        g.allow("panda_leftfinger pad", "panda_rightfinger pad")
            .unwrap();
        (chain, g)
    }

    /// Boxes about the arm's workspace, so that random edges both hit and miss.
    fn clutter() -> Scene {
        let mut scene = Scene::new();
        let boxes = [
            ([0.5, 0.0, 0.3], [0.05, 0.3, 0.02]),
            ([0.0, 0.5, 0.5], [0.2, 0.03, 0.2]),
            ([-0.4, -0.3, 0.4], [0.03, 0.2, 0.3]),
            ([0.3, -0.4, 0.7], [0.1, 0.1, 0.1]),
        ];
        for (k, (at, half)) in boxes.into_iter().enumerate() {
            let shape = Shape::cuboid(half).unwrap();
            scene
                .add(&format!("box {k}"), Primitive::at(shape, at))
                .unwrap();
        }
        scene
    }

    /// A random configuration, a random end within `reach` of it along each joint, and the
    /// number of states 0.005 rad apart between them (a dense check).
    fn dense_edge(chain: &Chain, rng: &mut impl RngExt, reach: f64) -> (Vec<f64>, Vec<f64>, usize) {
        let from = random_q(chain, rng);
        let to: Vec<f64> = from
            .iter()
            .map(|v| v + rng.random_range(-reach..reach))
            .collect();
        let length = from
            .iter()
            .zip(&to)
            .map(|(a, b)| (b - a).powi(2))
            .sum::<f64>()
            .sqrt();
        let n = (length / 0.005).ceil() as usize;
        (from, to, n)
    }

    fn random_q(chain: &Chain, rng: &mut impl RngExt) -> Vec<f64> {
        let (lo, hi) = (chain.lower_limits(), chain.upper_limits());
        lo.iter()
            .zip(hi)
            .map(|(l, h)| rng.random_range(*l..*h))
            .collect()
    }

    /// Every sphere's centre, in the base frame, at `q`.
    fn centres(chain: &Chain, c: &SphereChecker, q: &[f64]) -> Vec<[f64; 3]> {
        let mut data = chain.new_data();
        chain.update_frames(q, &mut data).unwrap();
        let frames = data.frames();
        let mut out = Vec::new();
        for body in &c.model.bodies {
            for (centre, _) in &c.model.spheres[body.spheres.clone()] {
                let p = frames[body.frame] * nalgebra::Point3::from(*centre);
                out.push([p.x, p.y, p.z]);
            }
        }
        out
    }

    #[test]
    fn no_sphere_moves_faster_than_its_bound_along_an_edge() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for (chain, g) in [
            (
                robots::panda(),
                panda::geometry(&Default::default()).unwrap(),
            ),
            panda_with_fingers(),
        ] {
            let mut c = SphereChecker::new(&chain, &g, &Scene::new(), &Default::default()).unwrap();
            let rates = c.model.rates.clone().expect("a revolute chain has bounds");
            let off_path = c
                .model
                .bodies
                .iter()
                .filter(|b| b.frame > chain.dof())
                .count();
            assert_eq!(off_path > 0, !chain.extra_frames().is_empty());
            let mut tightest: f64 = 0.0;
            for _ in 0..200 {
                let (from, to) = (random_q(&chain, &mut rng), random_q(&chain, &mut rng));
                c.batch.sweep.set_edge(&c.model, &rates, &from, &to);
                let speed = c.batch.sweep.speed.sphere.clone();
                assert!(
                    rates.fastest_bound(&from, &to) >= speed.iter().copied().fold(0.0, f64::max)
                );
                // Displacement over a step of the edge's parameter, against speed x step.
                let (t, dt) = (rng.random_range(0.0..0.99), 0.01);
                let at = |t: f64| -> Vec<f64> {
                    from.iter().zip(&to).map(|(a, b)| a + t * (b - a)).collect()
                };
                let (p0, p1) = (
                    centres(&chain, &c, &at(t)),
                    centres(&chain, &c, &at(t + dt)),
                );
                for ((a, b), v) in p0.iter().zip(&p1).zip(&speed) {
                    let moved =
                        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2))
                            .sqrt();
                    assert!(moved <= v * dt + 1e-12, "moved {moved} > bound {}", v * dt);
                    if *v > 0.0 {
                        tightest = tightest.max(moved / (v * dt));
                    }
                }
            }
            // The bound is not vacuous: some sphere comes within half of it.
            assert!(tightest > 0.5, "tightest ratio {tightest}");
        }
    }

    #[test]
    fn a_swept_edge_answers_as_its_states_do() {
        edges_answer_as_their_states_do(clutter(), 11, 0.4);
    }

    /// Self pairs grow by what one body moves relative to the other: edges that fold the
    /// arm onto itself, in an empty scene.
    #[test]
    fn a_swept_edge_meets_the_arm_itself_as_its_states_do() {
        edges_answer_as_their_states_do(Scene::new(), 12, 0.8);
    }

    fn edges_answer_as_their_states_do(scene: Scene, seed: u64, reach: f64) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        for (chain, g) in [
            (
                robots::panda(),
                panda::geometry(&Default::default()).unwrap(),
            ),
            panda_with_fingers(),
        ] {
            let mut c = SphereChecker::new(&chain, &g, &scene, &Default::default()).unwrap();
            let rates = c.model.rates.clone().unwrap();
            let (mut free, mut blocked) = (0, 0);
            for _ in 0..300 {
                let (from, to, n) = dense_edge(&chain, &mut rng, reach);
                assert!(longest_stretch(n, rates.fastest_bound(&from, &to)).is_some());
                let states: Vec<f64> = (1..=n)
                    .flat_map(|k| {
                        let t = k as f64 / n as f64;
                        from.iter().zip(&to).map(move |(a, b)| a + t * (b - a))
                    })
                    .collect();
                let plain = c.first_collision(&states).is_none();
                assert_eq!(
                    c.edge_is_free(&from, &to, n),
                    plain,
                    "edge {from:?} -> {to:?}"
                );
                if plain { free += 1 } else { blocked += 1 }
            }
            assert!(free > 30 && blocked > 30, "{free} free, {blocked} blocked");
        }
    }

    /// Edges that graze a 1 mm ball with the fastest sphere at one state (the ball 0.3 mm
    /// into it, square to its motion, so one or two states touch it) are blocked, as their
    /// states are: a stretch's growth too small to reach back to that state would pass them.
    #[test]
    fn an_edge_grazing_a_small_ball_at_one_state_is_blocked() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (chain, g) = panda_with_fingers();
        let mut open = SphereChecker::new(&chain, &g, &Scene::new(), &Default::default()).unwrap();
        let rates = open.model.rates.clone().unwrap();
        let mut grazed = 0;
        while grazed < 60 {
            let (from, to, n) = dense_edge(&chain, &mut rng, 0.3);
            if !open.edge_is_free(&from, &to, n) {
                continue; // blocked by the arm itself
            }
            open.batch.sweep.set_edge(&open.model, &rates, &from, &to);
            let speed = &open.batch.sweep.speed.sphere;
            let s = (0..speed.len())
                .max_by(|&a, &b| speed[a].total_cmp(&speed[b]))
                .unwrap();
            let k = rng.random_range(2..n - 1);
            let at = |k: usize| -> Vec<f64> {
                let t = k as f64 / n as f64;
                from.iter().zip(&to).map(|(a, b)| a + t * (b - a)).collect()
            };
            let c = nalgebra::Vector3::from(centres(&chain, &open, &at(k))[s]);
            let ahead = nalgebra::Vector3::from(centres(&chain, &open, &at(k + 1))[s]);
            let behind = nalgebra::Vector3::from(centres(&chain, &open, &at(k - 1))[s]);
            let motion = (ahead - behind).normalize();
            let side = motion
                .cross(&nalgebra::Vector3::new(0.3, -0.5, 0.8))
                .normalize();
            let ball = 0.001;
            let p = c + side * (open.model.radii.sphere[s] + ball - 0.0003);
            let mut scene = Scene::new();
            scene
                .add(
                    "grain",
                    Primitive::at(Shape::sphere(ball).unwrap(), [p.x, p.y, p.z]),
                )
                .unwrap();
            let mut c = SphereChecker::new(&chain, &g, &scene, &Default::default()).unwrap();
            let states: Vec<f64> = (1..=n).flat_map(&at).collect();
            let hit = c.first_collision(&states);
            assert!(hit.is_some(), "state {k} touches the grain");
            assert!(
                !c.edge_is_free(&from, &to, n),
                "edge {from:?} -> {to:?}, state {k}"
            );
            grazed += 1;
        }
    }

    /// Edges that end at the first state where the arm touches itself or a box (every state
    /// before free) are blocked: a growth too small to reach from a stretch's middle to that
    /// last state would pass them.
    #[test]
    fn an_edge_ending_at_its_first_contact_is_blocked() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let robots = || {
            [
                (
                    robots::panda(),
                    panda::geometry(&Default::default()).unwrap(),
                ),
                panda_with_fingers(),
            ]
        };
        // The arm against itself, then against the boxes too.
        for ((chain, g), scene) in robots()
            .into_iter()
            .zip([Scene::new(), Scene::new()])
            .chain(robots().into_iter().zip([clutter(), clutter()]))
        {
            let mut c = SphereChecker::new(&chain, &g, &scene, &Default::default()).unwrap();
            let mut found = 0;
            while found < 40 {
                let (from, far, n) = dense_edge(&chain, &mut rng, 1.5);
                let at = |k: usize| -> Vec<f64> {
                    let t = k as f64 / n as f64;
                    from.iter()
                        .zip(&far)
                        .map(|(a, b)| a + t * (b - a))
                        .collect()
                };
                let states: Vec<f64> = (1..=n).flat_map(&at).collect();
                let first = match c.first_collision(&from) {
                    None => c.first_collision(&states).map(|i| i + 1),
                    Some(_) => None,
                };
                let Some(k) = first.filter(|&k| k >= 16) else {
                    continue;
                };
                // The same states 1..=k, on the edge that ends at state k.
                assert!(
                    !c.edge_is_free(&from, &at(k), k),
                    "edge {from:?} -> {:?}",
                    at(k)
                );
                assert!(c.edge_is_free(&from, &at(k - 1), k - 1));
                found += 1;
            }
        }
    }

    #[test]
    fn prismatic_chains_keep_the_plain_check() {
        let urdf = r#"<robot name="slide">
            <link name="base"/><link name="cart"/>
            <joint name="j" type="prismatic"><parent link="base"/><child link="cart"/>
              <axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>
            </robot>"#;
        let chain = Chain::from_urdf_str(urdf, "base", "cart").unwrap();
        let mut g = RobotGeometry::new();
        let ball = Primitive::at(Shape::sphere(0.05).unwrap(), [0.0; 3]);
        g.add_body(Body::new("cart", "cart", vec![ball])).unwrap();
        let c = SphereChecker::new(&chain, &g, &Scene::new(), &Default::default()).unwrap();
        assert!(c.model.rates.is_none());
    }
}
