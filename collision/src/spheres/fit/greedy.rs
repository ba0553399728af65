//! The cover itself: candidate centres on a grid inside the solid, each with radii of its
//! depth plus an allowance `delta` (a ball inside the solid grown by `delta` stays within
//! `delta` of it); a weighted greedy set cover picks (centre, radius) pairs by newly covered
//! surface points per cost, the cost being a fixed price per sphere plus the volume the
//! sphere adds outside the solid, until every sample point is in some sphere; then each
//! sphere shrinks to what only it covers, and moves to the smallest ball around those points
//! when that sticks out no further.

use super::sample::{Samples, dist};

fn dist2(a: P, b: P) -> f64 {
    let d: [f64; 3] = std::array::from_fn(|k| a[k] - b[k]);
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}
use super::solid::{P, Solid};
use std::collections::BinaryHeap;

/// The 26 grid directions (unit vectors) along which a candidate's distance to the
/// outside is measured.
fn directions() -> Vec<P> {
    let mut out = Vec::new();
    for x in -1i32..=1 {
        for y in -1i32..=1 {
            for z in -1i32..=1 {
                if (x, y, z) != (0, 0, 0) {
                    let n = f64::from(x * x + y * y + z * z).sqrt();
                    out.push([f64::from(x) / n, f64::from(y) / n, f64::from(z) / n]);
                }
            }
        }
    }
    out
}

/// Candidate centres with their depths and, per grid direction, how far the solid
/// reaches from them.
pub(crate) struct Candidates {
    pub(crate) centres: Vec<P>,
    pub(crate) depths: Vec<f64>,
    exits: Vec<[f64; 26]>,
}

impl Candidates {
    /// Grid points inside `solid`, `cells` along the longest side of its box (offset by an
    /// irrational fraction of a cell, so no ray of the inside test runs along a mesh edge).
    pub(crate) fn new(solid: &Solid, cells: usize) -> Candidates {
        let size: [f64; 3] = std::array::from_fn(|k| solid.hi[k] - solid.lo[k]);
        let step = size.iter().copied().fold(0.0, f64::max) / cells.max(1) as f64;
        let n = size.map(|s| ((s / step).ceil() as usize).max(1));
        let at = |f: [i64; 3]| -> P {
            std::array::from_fn(|a| {
                let centre = solid.lo[a] + 0.5 * size[a];
                centre + (f[a] as f64 + 0.5 - 0.5 * n[a] as f64) * step + 1.3e-7 * (a + 1) as f64
            })
        };
        let index = |f: [i64; 3]| -> Option<usize> {
            let ok = (0..3).all(|a| f[a] >= 0 && (f[a] as usize) < n[a]);
            ok.then(|| (f[0] as usize * n[1] + f[1] as usize) * n[2] + f[2] as usize)
        };
        let mut inside = vec![false; n[0] * n[1] * n[2]];
        let (mut centres, mut depths, mut cells_in) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..n[0] as i64 {
            for j in 0..n[1] as i64 {
                for k in 0..n[2] as i64 {
                    let d = solid.depth(at([i, j, k]));
                    if d > 0.0 {
                        inside[index([i, j, k]).unwrap_or(0)] = true;
                        centres.push(at([i, j, k]));
                        depths.push(d);
                        cells_in.push([i, j, k]);
                    }
                }
            }
        }
        let dirs = directions();
        let exits = cells_in
            .iter()
            .zip(&depths)
            .map(|(f, d)| {
                std::array::from_fn(|u| {
                    let g = dirs[u].map(|x| x.signum() as i64);
                    let unit = step * dirs[u].iter().map(|x| x.abs()).fold(0.0, f64::max).recip();
                    let mut steps = 1i64;
                    while index([0, 1, 2].map(|a| f[a] + g[a] * steps)).is_some_and(|x| inside[x]) {
                        steps += 1;
                    }
                    // The last inside grid point, plus half a step; never below the depth.
                    (unit * (steps as f64 - 0.5)).max(*d)
                })
            })
            .collect();
        Candidates {
            centres,
            depths,
            exits,
        }
    }

    /// Volume of the ball of radius `r` about candidate `c` outside the solid, estimated
    /// from the 26 exit distances (each direction stands for 1/26 of the sphere).
    fn excess(&self, c: usize, r: f64) -> f64 {
        let w = 4.0 * std::f64::consts::PI / 26.0 / 3.0;
        self.exits[c]
            .iter()
            .map(|&s| w * (r * r * r - s.min(r).powi(3)))
            .sum()
    }

    /// These candidates and, as candidates of their own (depth 0), the sample points none
    /// of them reaches at `delta`, so the cover always exists.
    fn with_unreachable(&self, samples: &Samples, delta: f64) -> Candidates {
        let reached = |p: &P| {
            self.centres
                .iter()
                .zip(&self.depths)
                .any(|(c, d)| dist(*c, *p) <= d + delta)
        };
        let (mut centres, mut depths) = (self.centres.clone(), self.depths.clone());
        let mut exits = self.exits.clone();
        for p in samples.points.iter().filter(|p| !reached(p)) {
            if !centres[self.centres.len()..]
                .iter()
                .any(|c| dist(*c, *p) <= delta)
            {
                centres.push(*p);
                depths.push(0.0);
                exits.push([0.0; 26]);
            }
        }
        Candidates {
            centres,
            depths,
            exits,
        }
    }
}

/// The allowances tried for each candidate, up to `max_delta`.
pub(crate) fn levels(max_delta: f64) -> Vec<f64> {
    let mut out: Vec<f64> = [0.005, 0.01, 0.015, 0.02, 0.03, 0.045, 0.065]
        .into_iter()
        .filter(|&d| d < max_delta)
        .collect();
    out.push(max_delta);
    out
}

/// The greedy's table: candidates (with the unreachable points added), the allowances,
/// and, per (candidate, allowance), the sample points it holds as a bit set (cumulative:
/// an allowance holds what the smaller ones hold), so a gain is a few popcounts.
pub(crate) struct Table {
    candidates: Candidates,
    levels: Vec<f64>,
    /// Words per bit set.
    words: usize,
    /// Bit sets, `(candidate * levels + level) * words` onwards.
    sets: Vec<u64>,
    /// Points per (candidate, level).
    counts: Vec<u32>,
    /// Volume outside the solid per (candidate, level).
    excess: Vec<f64>,
    points: usize,
}

impl Table {
    pub(crate) fn new(candidates: &Candidates, samples: &Samples, max_delta: f64) -> Table {
        let levels = levels(max_delta);
        let candidates = candidates.with_unreachable(samples, max_delta);
        let (nl, points) = (levels.len(), samples.points.len());
        let words = points.div_ceil(64);
        let mut sets = vec![0u64; candidates.centres.len() * nl * words];
        // The points by coordinate, so the distance loop below runs in vector lanes.
        let axis = |k: usize| -> Vec<f64> { samples.points.iter().map(|p| p[k]).collect() };
        let (xs, ys, zs) = (axis(0), axis(1), axis(2));
        let mut d2 = vec![0.0f64; 64];
        for (c, set) in sets.chunks_exact_mut(nl * words).enumerate() {
            let (centre, d) = (candidates.centres[c], candidates.depths[c]);
            // A point is held at every level whose radius reaches it (squared, so no
            // square root per pair).
            let reach: Vec<f64> = levels.iter().map(|x| (d + x) * (d + x)).collect();
            for w in 0..words {
                let range = w * 64..((w + 1) * 64).min(points);
                let n = range.len();
                for (((out, x), y), z) in d2
                    .iter_mut()
                    .zip(&xs[range.clone()])
                    .zip(&ys[range.clone()])
                    .zip(&zs[range])
                {
                    let (dx, dy, dz) = (x - centre[0], y - centre[1], z - centre[2]);
                    *out = dx * dx + dy * dy + dz * dz;
                }
                for (l, &r) in reach.iter().enumerate() {
                    set[l * words + w] = d2[..n]
                        .iter()
                        .enumerate()
                        .fold(0u64, |bits, (i, &v)| bits | (u64::from(v <= r) << i));
                }
            }
        }
        let counts = sets
            .chunks_exact(words.max(1))
            .map(|w| w.iter().map(|x| x.count_ones()).sum())
            .collect();
        let excess = (0..candidates.centres.len())
            .flat_map(|c| levels.iter().map(move |x| (c, x)))
            .map(|(c, x)| candidates.excess(c, candidates.depths[c] + x))
            .collect();
        Table {
            candidates,
            levels,
            words,
            sets,
            counts,
            excess,
            points,
        }
    }

    fn radius(&self, c: usize, l: usize) -> f64 {
        self.candidates.depths[c] + self.levels[l]
    }

    fn set(&self, c: usize, l: usize) -> &[u64] {
        let at = (c * self.levels.len() + l) * self.words;
        &self.sets[at..at + self.words]
    }

    /// Greedy cover where a sphere costs `price` (m^3) plus its volume outside the
    /// solid; `f64::INFINITY` takes the sphere holding most (largest allowance).
    pub(crate) fn cover(&self, samples: &Samples, price: f64) -> Vec<(P, f64)> {
        let nl = self.levels.len();
        let cost = |c: usize, l: usize| {
            if price.is_finite() {
                price + self.excess[c * nl + l]
            } else {
                1.0
            }
        };
        let score = |gain: u32, c: usize, l: usize| gain as f64 / cost(c, l);
        let entries: Vec<Entry> = (0..self.candidates.centres.len())
            .flat_map(|c| (0..nl).map(move |l| (c, l)))
            .filter(|&(_, l)| price.is_finite() || l + 1 == nl)
            .map(|(c, l)| Entry(score(self.counts[c * nl + l], c, l), c, l))
            .collect();
        let mut heap = BinaryHeap::from(entries);
        let mut covered = vec![0u64; self.words];
        let mut left = self.points;
        let mut chosen = Vec::new();
        let mut sets = Vec::new();
        while left > 0 {
            let Some(Entry(stale, c, l)) = heap.pop() else {
                break;
            };
            let set = self.set(c, l);
            let gain: u32 = set
                .iter()
                .zip(&covered)
                .map(|(s, d)| (s & !d).count_ones())
                .sum();
            let fresh = score(gain, c, l);
            if gain == 0 {
                continue;
            }
            if fresh < stale && heap.peek().is_some_and(|e| e.0 > fresh) {
                heap.push(Entry(fresh, c, l));
                continue;
            }
            for (d, s) in covered.iter_mut().zip(set) {
                *d |= s;
            }
            left -= gain as usize;
            chosen.push((self.candidates.centres[c], self.radius(c, l)));
            sets.push(set.to_vec());
        }
        shrink_sets(&samples.points, &mut chosen, &mut sets);
        chosen
    }
}

/// A heap entry: score, candidate, allowance level.
struct Entry(f64, usize, usize);

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == std::cmp::Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    /// Higher score first; ties to the lower candidate and level, so runs repeat exactly.
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0
            .total_cmp(&other.0)
            .then(other.1.cmp(&self.1))
            .then(other.2.cmp(&self.2))
    }
}

/// The smallest radius the fitter returns (0.1 mm).
pub(crate) const MIN_RADIUS: f64 = 1e-4;

/// Each sphere, latest first, shrinks to the farthest point no other sphere holds; a
/// sphere left with no such point goes. `sets[i]` holds the points sphere `i` holds (updated as it
/// shrinks), so "held by no other sphere" is a few word operations.
fn shrink_sets(points: &[P], spheres: &mut Vec<(P, f64)>, sets: &mut Vec<Vec<u64>>) {
    let mut i = spheres.len();
    while i > 0 {
        i -= 1;
        let words = sets[i].len();
        let mut others = vec![0u64; words];
        for (j, s) in sets.iter().enumerate() {
            if j != i {
                for (o, w) in others.iter_mut().zip(s) {
                    *o |= w;
                }
            }
        }
        let c = spheres[i].0;
        let mut r = None::<f64>;
        for (w, (s, o)) in sets[i].iter().zip(&others).enumerate() {
            let mut own = s & !o;
            while own != 0 {
                let p = points[w * 64 + own.trailing_zeros() as usize];
                r = Some(r.map_or(dist(p, c), |x| x.max(dist(p, c))));
                own &= own - 1;
            }
        }
        match r {
            Some(r) => {
                // A centre on the only point it holds would give radius 0, which no checker
                // takes; a larger sphere still holds everything it did.
                let r = r.max(MIN_RADIUS);
                spheres[i].1 = r;
                // What the shrunk sphere still holds.
                for (w, s) in sets[i].iter_mut().enumerate() {
                    let mut bits = *s;
                    while bits != 0 {
                        let b = bits.trailing_zeros() as usize;
                        if dist(points[w * 64 + b], c) > r {
                            *s &= !(1u64 << b);
                        }
                        bits &= bits - 1;
                    }
                }
            }
            None => {
                spheres.remove(i);
                sets.remove(i);
            }
        }
    }
}

/// The points that sphere `i` holds and no other sphere does.
pub(crate) fn own_points(points: &[P], spheres: &[(P, f64)], i: usize) -> Vec<P> {
    let (c, r) = spheres[i];
    points
        .iter()
        .filter(|&&p| dist(p, c) <= r)
        .filter(|&&p| {
            !spheres
                .iter()
                .enumerate()
                .any(|(j, s)| j != i && dist(p, s.0) <= s.1)
        })
        .copied()
        .collect()
}

/// Moves each sphere to the smallest ball around the points only it holds, when that ball
/// is smaller and sticks out of the solid no further than the sphere did; returns how
/// many moved.
pub(crate) fn recentre(solid: &Solid, points: &[P], spheres: &mut [(P, f64)]) -> usize {
    let mut moved = 0;
    for i in 0..spheres.len() {
        let own = own_points(points, spheres, i);
        if own.len() < 2 {
            continue;
        }
        let (centre, radius) = enclosing_ball(&own);
        // Coincident points (duplicated vertices) give radius 0.
        let ball = (centre, radius.max(MIN_RADIUS));
        if ball.1 >= spheres[i].1 {
            continue;
        }
        let before = super::report::sphere_overshoot(solid, spheres[i], 64);
        if super::report::sphere_overshoot(solid, ball, 64) <= before {
            spheres[i] = ball;
            moved += 1;
        }
    }
    moved
}

/// A near-smallest ball around `points` (Badoiu-Clarkson steps towards the farthest
/// point, then the radius to the farthest): it always holds every point.
pub(crate) fn enclosing_ball(points: &[P]) -> (P, f64) {
    let mut c = points[0];
    for step in 1..=400 {
        let far = points
            .iter()
            .copied()
            .max_by(|a, b| dist2(*a, c).total_cmp(&dist2(*b, c)))
            .unwrap_or(c);
        let t = 1.0 / (step as f64 + 1.0);
        c = std::array::from_fn(|k| c[k] + t * (far[k] - c[k]));
    }
    let r = points.iter().map(|&p| dist(p, c)).fold(0.0, f64::max);
    (c, r)
}
