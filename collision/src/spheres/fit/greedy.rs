//! The cover itself: candidate centres on a grid inside the solid, each with radii of its
//! depth plus an allowance `delta` (a ball inside the solid grown by `delta` stays within
//! `delta` of it); a weighted greedy set cover picks (centre, radius) pairs by newly covered
//! surface points per cost, the cost being a fixed price per sphere plus the volume the
//! sphere adds outside the solid, until every sample point is in some sphere; then each
//! sphere shrinks to what only it covers, and moves to the smallest ball around those points
//! when that sticks out no further.

use super::sample::{Samples, dist};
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
/// and how many sample points each (candidate, allowance) holds.
pub(crate) struct Table {
    candidates: Candidates,
    levels: Vec<f64>,
    counts: Vec<Vec<u32>>,
}

impl Table {
    pub(crate) fn new(candidates: &Candidates, samples: &Samples, max_delta: f64) -> Table {
        let levels = levels(max_delta);
        let candidates = candidates.with_unreachable(samples, max_delta);
        let counts = (0..candidates.centres.len())
            .map(|c| {
                let (centre, d) = (candidates.centres[c], candidates.depths[c]);
                let mut count = vec![0u32; levels.len()];
                for p in &samples.points {
                    let need = dist(*p, centre) - d;
                    if let Some(l) = levels.iter().position(|&x| need <= x) {
                        count[l] += 1;
                    }
                }
                // Cumulative: an allowance holds what the smaller ones hold.
                for l in 1..count.len() {
                    count[l] += count[l - 1];
                }
                count
            })
            .collect();
        Table {
            candidates,
            levels,
            counts,
        }
    }

    fn radius(&self, c: usize, l: usize) -> f64 {
        self.candidates.depths[c] + self.levels[l]
    }

    /// Greedy cover where a sphere costs `price` (m^3) plus its volume outside the
    /// solid; `f64::INFINITY` takes the sphere holding most (largest allowance).
    pub(crate) fn cover(&self, samples: &Samples, price: f64) -> Vec<(P, f64)> {
        let points = &samples.points;
        let cost = |c: usize, l: usize| {
            if price.is_finite() {
                price + self.candidates.excess(c, self.radius(c, l))
            } else {
                1.0
            }
        };
        let score = |gain: u32, c: usize, l: usize| gain as f64 / cost(c, l);
        let mut heap: BinaryHeap<Entry> = BinaryHeap::new();
        for c in 0..self.counts.len() {
            for l in 0..self.levels.len() {
                if price.is_finite() || l + 1 == self.levels.len() {
                    heap.push(Entry(score(self.counts[c][l], c, l), c, l));
                }
            }
        }
        let mut covered = vec![false; points.len()];
        let mut left = points.len();
        let mut chosen = Vec::new();
        while left > 0 {
            let Some(Entry(stale, c, l)) = heap.pop() else {
                break;
            };
            let (centre, r) = (self.candidates.centres[c], self.radius(c, l));
            let inside = |p: &P| dist(*p, centre) <= r;
            let gain = points
                .iter()
                .zip(&covered)
                .filter(|(p, d)| !**d && inside(p))
                .count();
            let fresh = score(gain as u32, c, l);
            if gain == 0 {
                continue;
            }
            if fresh < stale && heap.peek().is_some_and(|e| e.0 > fresh) {
                heap.push(Entry(fresh, c, l));
                continue;
            }
            for (p, done) in points.iter().zip(covered.iter_mut()) {
                if !*done && inside(p) {
                    *done = true;
                    left -= 1;
                }
            }
            chosen.push((centre, r));
        }
        shrink(points, &mut chosen);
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

/// Each sphere, latest first, shrinks to the farthest point no other sphere holds; a
/// sphere left with no such point goes.
pub(crate) fn shrink(points: &[P], spheres: &mut Vec<(P, f64)>) {
    let mut i = spheres.len();
    while i > 0 {
        i -= 1;
        let own = own_points(points, spheres, i);
        match own.iter().map(|&p| dist(p, spheres[i].0)).reduce(f64::max) {
            Some(r) => spheres[i].1 = r,
            None => {
                spheres.remove(i);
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
        let ball = enclosing_ball(&own);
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
            .max_by(|a, b| dist(*a, c).total_cmp(&dist(*b, c)))
            .unwrap_or(c);
        let t = 1.0 / (step as f64 + 1.0);
        c = std::array::from_fn(|k| c[k] + t * (far[k] - c[k]));
    }
    let r = points.iter().map(|&p| dist(p, c)).fold(0.0, f64::max);
    (c, r)
}
