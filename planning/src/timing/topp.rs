//! Time-optimal path parameterisation by reachability analysis (the TOPP-RA idea) under
//! velocity and acceleration limits, on a [`BlendedPath`].
//!
//! State `x = sdot^2`, control `u = sddot`, so joint `j`'s acceleration
//! `q'_j u + q''_j x` is linear in both. Straight pieces have constant `q'` and `q'' = 0`:
//! their limits are two scalars and each is one exact interval (accelerate, cruise,
//! decelerate, with the switch points solved in closed form). Blends get a uniform grid of
//! `grid` intervals with `u` constant on each (`x_{i+1} = x_i + 2 delta u_i`). A backward
//! pass computes the largest controllable `x` at every node (in closed form: the
//! admissible-`u` bounds are linear in `x`), and a forward pass takes the largest `u` that
//! stays controllable, which is time optimal for the discretised problem.

use super::JointLimits;
use super::blend::{BlendedPath, PieceKind};

/// Joints whose path tangent is below this are treated as not moving along the path.
const EPS: f64 = 1e-12;
/// Limits are used shrunk by this factor, so rounding never lifts a sample above them.
const SAFETY: f64 = 1.0 - 1e-9;
/// Share of the jerk limit left to the filter's `q' * s'''` term on blends (the rest
/// covers the path-curvature terms `q''' s'^3 + 3 q'' s' s''`).
const BLEND_JERK_SHARE: f64 = 0.7;
/// Share of the jerk limit allowed for `q''' s'^3` on blends: a velocity cap.
const BLEND_CURVE_JERK: f64 = 0.2;
/// Velocity limits on blends are used shrunk by this: between grid nodes `|q'|` varies,
/// and the filter averages the speed over its window.
const BLEND_VELOCITY_MARGIN: f64 = 0.995;
/// Acceleration limits on blends are used shrunk by this, for the filter's averaging.
const BLEND_ACCELERATION_MARGIN: f64 = 0.97;
/// Velocity limits on straight pieces are used shrunk by this: where a straight piece
/// cruising at its limit meets a blend, the filter averages speeds from both.
const LINE_VELOCITY_MARGIN: f64 = 0.9995;

/// One piece of the raw (not yet jerk-filtered) profile: constant `sddot = acc`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RawPiece {
    pub(crate) t0: f64,
    pub(crate) dur: f64,
    pub(crate) s0: f64,
    pub(crate) v0: f64,
    pub(crate) acc: f64,
    /// A rest at an exact corner, lasting the filter's width.
    pub(crate) dwell: bool,
    /// Jerk per unit change of `sddot` per unit filter time: `max_j |q'_j| / J_j`, over
    /// the blend share on blends.
    pub(crate) weight: f64,
}

/// The raw profile: pieces in time order from `s = 0` at rest to `s = end` at rest.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RawProfile {
    pub(crate) pieces: Vec<RawPiece>,
    pub(crate) end: f64,
    pub(crate) duration: f64,
    /// Per piece, the integral of `s` over time up to its start (see
    /// [`integrate`](Self::integrate)), and the total.
    cum: Vec<f64>,
    cum_end: f64,
}

#[derive(Debug, Clone, Copy)]
enum Interval {
    Line {
        acc: f64,
        v2: f64,
        len: f64,
        weight: f64,
    },
    Grid {
        delta: f64,
        weight: f64,
    },
}

#[derive(Debug, Clone, Copy)]
struct Node {
    s: f64,
    mvc: f64,
    scale: f64,
    stop: bool,
    blend: bool,
}

/// Scratch of the two passes: nodes, their path derivatives (flat, `dof` per node).
struct Grid<'a> {
    limits: &'a JointLimits,
    dof: usize,
    nodes: Vec<Node>,
    intervals: Vec<Interval>,
    d1: Vec<f64>,
    d2: Vec<f64>,
    /// `(A_j, beta_j)` of one node's moving joints, reused.
    terms_scratch: Vec<(f64, f64)>,
    /// `(A_j, beta_j)` per node and joint, after the build.
    ab: Vec<(f64, f64)>,
}

/// Times `path` at `limits`, blends slowed by `scales[corner]` (1 = the full limits),
/// with `grid` intervals per blend.
pub(crate) fn parameterize(
    path: &BlendedPath,
    limits: &JointLimits,
    scales: &[f64],
    grid: usize,
) -> RawProfile {
    let mut g = Grid::build(path, limits, scales, grid.max(1));
    g.cache_terms();
    let k = g.backward();
    let x = g.forward(&k);
    g.pieces(&x, path.length())
}

impl<'a> Grid<'a> {
    fn build(path: &BlendedPath, limits: &'a JointLimits, scales: &[f64], grid: usize) -> Self {
        let dof = path.dof();
        let mut g = Self {
            limits,
            dof,
            nodes: Vec::new(),
            intervals: Vec::new(),
            d1: Vec::new(),
            d2: Vec::new(),
            terms_scratch: Vec::new(),
            ab: Vec::new(),
        };
        let pieces = path.pieces();
        // Room for every node up front: no regrowth while building.
        let nodes = 1 + pieces.len() * grid;
        g.nodes.reserve(nodes);
        g.intervals.reserve(nodes);
        g.d1.reserve(nodes * dof);
        g.d2.reserve(nodes * dof);
        let mut buf = vec![0.0; 4 * dof];
        g.push_node(path, 0, 0.0, 1.0, false, &mut buf);
        for (p, piece) in pieces.iter().enumerate() {
            let next = (p + 1).min(pieces.len() - 1);
            let end = piece.s0 + piece.len;
            match piece.kind {
                PieceKind::Line { .. } => {
                    let near_blend = [p.wrapping_sub(1), p + 1].iter().any(|&q| {
                        matches!(pieces.get(q).map(|x| x.kind), Some(PieceKind::Blend { .. }))
                    });
                    let interval = g.line_interval(path, p, piece.len, near_blend, &mut buf);
                    g.intervals.push(interval);
                    g.push_node(path, next, end, 1.0, false, &mut buf);
                }
                PieceKind::Blend { corner } => {
                    let scale = scales.get(corner).copied().unwrap_or(1.0);
                    if let Some(last) = g.nodes.last_mut() {
                        // The junction's own cap is the straight piece's (`q'' = 0` there);
                        // the scale slows the first grid interval's acceleration.
                        last.scale = last.scale.min(scale);
                        last.blend = true;
                    }
                    let delta = piece.len / grid as f64;
                    for k in 1..=grid {
                        let weight = g.weight_at(g.nodes.len() - 1) / BLEND_JERK_SHARE;
                        g.intervals.push(Interval::Grid { delta, weight });
                        let (owner, s) = if k == grid {
                            (next, end)
                        } else {
                            (p, piece.s0 + k as f64 * delta)
                        };
                        g.push_node(path, owner, s, scale, k < grid, &mut buf);
                    }
                }
            }
        }
        g
    }

    /// Node at `s`, derivatives from piece `owner` (the piece that starts there).
    fn push_node(
        &mut self,
        path: &BlendedPath,
        owner: usize,
        s: f64,
        scale: f64,
        blend: bool,
        buf: &mut [f64],
    ) {
        let dof = self.dof;
        let (_, rest) = buf.split_at_mut(dof);
        let (d1, rest) = rest.split_at_mut(dof);
        let (d2, d3) = rest.split_at_mut(dof);
        path.derivatives_of_piece(owner, s, d1, d2, d3);
        let stop = matches!(
            path.pieces().get(owner).map(|p| p.kind),
            Some(PieceKind::Line {
                stop_at_start: true
            })
        ) && (s - path.pieces()[owner].s0).abs() <= 0.0;
        let mvc = if stop {
            0.0
        } else if blend {
            self.mvc(d1, d2, d3, scale, BLEND_VELOCITY_MARGIN)
        } else {
            self.mvc(d1, d2, d3, scale, 1.0)
        };
        self.d1.extend_from_slice(d1);
        self.d2.extend_from_slice(d2);
        self.nodes.push(Node {
            s,
            mvc,
            scale,
            stop,
            blend,
        });
    }

    /// Largest admissible `x` at a point: velocity limits, the acceleration limits (the
    /// admissible `u` interval must be non-empty), and on curved pieces a cap keeping
    /// `|q'''| sdot^3` within a share of the jerk limit.
    fn mvc(&mut self, d1: &[f64], d2: &[f64], d3: &[f64], scale: f64, v_margin: f64) -> f64 {
        let (v, a) = (self.limits.velocity(), self.limits.acceleration());
        let a_margin = if v_margin < 1.0 {
            BLEND_ACCELERATION_MARGIN
        } else {
            1.0
        };
        let v_scale = scale * SAFETY * v_margin;
        let scale = scale * SAFETY * a_margin;
        let mut x = f64::INFINITY;
        for j in 0..self.dof {
            if d1[j].abs() > EPS {
                x = x.min((v[j] * v_scale / d1[j]).powi(2));
            } else if d2[j].abs() > 0.0 {
                x = x.min(a[j] * scale / d2[j].abs());
            }
        }
        if let Some(jerk) = self.limits.jerk() {
            // One cube root for the tightest joint: `x^(3/2) |q'''_j| <= share J_j`.
            let tightest = (0..self.dof)
                .filter(|&j| d3[j] != 0.0)
                .map(|j| BLEND_CURVE_JERK * jerk[j] * scale / d3[j].abs())
                .fold(f64::INFINITY, f64::min);
            // `x^3 <= tightest^2` already holds for most nodes: no cube root there.
            if tightest.is_finite() && x * x * x > tightest * tightest {
                x = x.min(tightest.cbrt().powi(2));
            }
        }
        // lo_j(x) <= hi_k(x) and lo_k(x) <= hi_j(x) for every pair of moving joints:
        // |beta_j - beta_k| x <= A_j + A_k, with A = a / |q'| and beta = -q'' / q'.
        let mut terms = std::mem::take(&mut self.terms_scratch);
        terms.clear();
        terms.extend(
            (0..self.dof)
                .filter(|&j| d1[j].abs() > EPS)
                .map(|j| (a[j] * scale / d1[j].abs(), -d2[j] / d1[j])),
        );
        for (n, &(aj, bj)) in terms.iter().enumerate() {
            for &(ak, bk) in &terms[n + 1..] {
                let slope = (bj - bk).abs();
                if slope > 0.0 {
                    x = x.min((aj + ak) / slope);
                }
            }
        }
        self.terms_scratch = terms;
        x
    }

    fn weight_at(&self, node: usize) -> f64 {
        let jerk = self.limits.jerk();
        let d1 = &self.d1[node * self.dof..(node + 1) * self.dof];
        match jerk {
            Some(jerk) => d1
                .iter()
                .zip(jerk)
                .map(|(d, j)| d.abs() / j)
                .fold(0.0, f64::max),
            None => 0.0,
        }
    }

    fn line_interval(
        &self,
        path: &BlendedPath,
        p: usize,
        len: f64,
        near_blend: bool,
        buf: &mut [f64],
    ) -> Interval {
        let margin = if near_blend {
            LINE_VELOCITY_MARGIN
        } else {
            1.0
        };
        let dof = self.dof;
        let (_, rest) = buf.split_at_mut(dof);
        let (d1, rest) = rest.split_at_mut(dof);
        let (d2, d3) = rest.split_at_mut(dof);
        path.derivatives_of_piece(p, path.pieces()[p].s0, d1, d2, d3);
        let (v, a) = (self.limits.velocity(), self.limits.acceleration());
        let (mut acc, mut vel) = (f64::INFINITY, f64::INFINITY);
        for j in 0..dof {
            if d1[j].abs() > EPS {
                acc = acc.min(a[j] * SAFETY / d1[j].abs());
                vel = vel.min(v[j] * SAFETY * margin / d1[j].abs());
            }
        }
        let weight = match self.limits.jerk() {
            Some(jerk) => d1
                .iter()
                .zip(jerk)
                .map(|(d, j)| d.abs() / j)
                .fold(0.0, f64::max),
            None => 0.0,
        };
        Interval::Line {
            acc: if acc.is_finite() { acc } else { 1.0 },
            v2: vel * vel,
            len,
            weight,
        }
    }

    /// Caches every node's `u`-bound terms (`lo = -A + beta x`, `hi = A + beta x` per
    /// joint; `A = inf`, `beta = 0` for a joint that does not move there, which leaves
    /// every bound alone), so the passes divide nothing.
    fn cache_terms(&mut self) {
        let mut ab = Vec::with_capacity(self.nodes.len() * self.dof);
        for (i, node) in self.nodes.iter().enumerate() {
            let margin = if node.blend {
                BLEND_ACCELERATION_MARGIN
            } else {
                1.0
            };
            for j in 0..self.dof {
                let (d1, d2) = (self.d1[i * self.dof + j], self.d2[i * self.dof + j]);
                ab.push(if d1.abs() <= EPS {
                    (f64::INFINITY, 0.0)
                } else {
                    let a = self.limits.acceleration()[j] * node.scale * SAFETY * margin;
                    (a / d1.abs(), -d2 / d1)
                });
            }
        }
        self.ab = ab;
    }

    /// `(A, beta)` of joint `j` at node `i` (see [`cache_terms`](Self::cache_terms)).
    fn terms(&self, i: usize, j: usize) -> (f64, f64) {
        self.ab[i * self.dof + j]
    }

    /// The largest controllable `x` at each node (ending at rest).
    fn backward(&self) -> Vec<f64> {
        let n = self.nodes.len();
        let mut k = vec![0.0; n];
        for i in (0..n.saturating_sub(1)).rev() {
            let next = k[i + 1];
            let mut hi = self.nodes[i].mvc;
            match self.intervals[i] {
                Interval::Line { acc, v2, len, .. } => {
                    hi = hi.min(v2).min(next + 2.0 * len * acc);
                }
                Interval::Grid { delta, .. } => {
                    let inv = 1.0 / (2.0 * delta);
                    for j in 0..self.dof {
                        {
                            let (big_a, beta) = self.terms(i, j);
                            let c = beta + inv;
                            if c > 0.0 {
                                hi = hi.min((next * inv + big_a) / c);
                            }
                        }
                        // The same `u` must also be admissible at the interval's end,
                        // at `x + 2 delta u`: `u (1 - 2 delta beta') >= -A' + beta' x`.
                        {
                            let (big_a, beta) = self.terms(i + 1, j);
                            let c_end = 1.0 - 2.0 * delta * beta;
                            let c = beta / c_end + inv;
                            if c_end > 0.0 && c > 0.0 {
                                hi = hi.min((next * inv + big_a / c_end) / c);
                            }
                        }
                    }
                }
            }
            k[i] = if i == 0 || self.nodes[i].stop {
                0.0
            } else {
                hi.max(0.0)
            };
        }
        k
    }

    /// Greedy forward pass from rest: the largest `u` that keeps the next node controllable.
    fn forward(&self, k: &[f64]) -> Vec<f64> {
        let n = self.nodes.len();
        let mut x = vec![0.0; n];
        for i in 0..n.saturating_sub(1) {
            let xi = x[i];
            x[i + 1] = match self.intervals[i] {
                Interval::Line { acc, v2, len, .. } => k[i + 1].min(xi + 2.0 * len * acc).min(v2),
                Interval::Grid { delta, .. } => {
                    let mut u = (k[i + 1] - xi) / (2.0 * delta);
                    for j in 0..self.dof {
                        {
                            let (big_a, beta) = self.terms(i, j);
                            u = u.min(big_a + beta * xi);
                        }
                        {
                            let (big_a, beta) = self.terms(i + 1, j);
                            let c_end = 1.0 - 2.0 * delta * beta;
                            if c_end > 0.0 {
                                u = u.min((big_a + beta * xi) / c_end);
                            }
                        }
                    }
                    xi + 2.0 * delta * u
                }
            }
            .max(0.0);
        }
        x
    }

    /// The time pieces of the profile `x` at the nodes.
    fn pieces(&self, x: &[f64], end: f64) -> RawProfile {
        let mut out = Vec::with_capacity(self.nodes.len() + 2 * self.intervals.len());
        for (i, interval) in self.intervals.iter().enumerate() {
            let (s0, x0, x1) = (self.nodes[i].s, x[i], x[i + 1]);
            if self.nodes[i].stop && i > 0 {
                out.push(RawPiece {
                    t0: 0.0,
                    dur: 0.0,
                    s0,
                    v0: 0.0,
                    acc: 0.0,
                    dwell: true,
                    weight: 0.0,
                });
            }
            match *interval {
                Interval::Grid { delta, weight } => grid_piece(&mut out, s0, delta, x0, x1, weight),
                Interval::Line {
                    acc,
                    v2,
                    len,
                    weight,
                } => line_pieces(&mut out, s0, len, (x0, x1), (acc, v2), weight),
            }
        }
        let mut profile = RawProfile {
            pieces: out,
            end,
            duration: 0.0,
            cum: Vec::new(),
            cum_end: 0.0,
        };
        profile.retime(0.0);
        profile
    }
}

fn grid_piece(out: &mut Vec<RawPiece>, s0: f64, delta: f64, x0: f64, x1: f64, weight: f64) {
    if delta <= 0.0 {
        return;
    }
    let (v0, v1) = (x0.sqrt(), x1.sqrt());
    let acc = (x1 - x0) / (2.0 * delta);
    let dur = if v0 + v1 > 1e-12 {
        2.0 * delta / (v0 + v1)
    } else {
        (2.0 * delta / acc.max(1e-12)).sqrt()
    };
    out.push(RawPiece {
        t0: 0.0,
        dur,
        s0,
        v0,
        acc,
        dwell: false,
        weight,
    });
}

/// Accelerate at `acc` from `x0`, cruise at `v2` if reached, decelerate to `x1`, over
/// `len`: the fastest admissible profile on a straight piece.
fn line_pieces(
    out: &mut Vec<RawPiece>,
    s0: f64,
    len: f64,
    (x0, x1): (f64, f64),
    (acc, v2): (f64, f64),
    weight: f64,
) {
    if len <= 0.0 {
        return;
    }
    let peak = ((x0 + x1 + 2.0 * acc * len) / 2.0).min(v2).max(x0.max(x1));
    let (v0, vp, v1) = (x0.sqrt(), peak.sqrt(), x1.sqrt());
    let up = ((peak - x0) / (2.0 * acc)).max(0.0);
    let down = ((peak - x1) / (2.0 * acc)).max(0.0);
    let cruise = (len - up - down).max(0.0);
    let mut s = s0;
    let mut push = |dur: f64, v: f64, a: f64, ds: f64| {
        if dur > 0.0 {
            out.push(RawPiece {
                t0: 0.0,
                dur,
                s0: s,
                v0: v,
                acc: a,
                dwell: false,
                weight,
            });
        }
        s += ds;
    };
    push((vp - v0) / acc, v0, acc, up);
    if vp > 0.0 {
        push(cruise / vp, vp, 0.0, cruise);
    }
    push((vp - v1) / acc, vp, -acc, down);
}

impl RawProfile {
    /// Sets the start times, with every dwell lasting `dwell` seconds.
    pub(crate) fn retime(&mut self, dwell: f64) {
        let mut t = 0.0;
        for p in &mut self.pieces {
            if p.dwell {
                p.dur = dwell;
            }
            p.t0 = t;
            t += p.dur;
        }
        self.duration = t;
    }

    /// Sets the running integral of `s` at every piece's start, for
    /// [`at_integral`](Self::at_integral) (after the last [`retime`](Self::retime)).
    pub(crate) fn integrate(&mut self) {
        self.cum.clear();
        self.cum.reserve(self.pieces.len());
        let mut sum = 0.0;
        for p in &self.pieces {
            self.cum.push(sum);
            let x = p.dur;
            sum += x * (p.s0 + x * (0.5 * p.v0 + p.acc * x * (1.0 / 6.0)));
        }
        self.cum_end = sum;
    }

    /// `(s, sdot, sddot, integral of s from 0 to t)` at raw time `t`; `hint` as in
    /// [`locate`](Self::locate). The integral's differences over a filter window give the
    /// filtered position to about 1e-13 (the verification's use; sampling keeps
    /// [`window_excess`](Self::window_excess), exact to rounding).
    pub(crate) fn at_integral(&self, t: f64, hint: &mut usize) -> (f64, f64, f64, f64) {
        if t <= 0.0 {
            return (0.0, 0.0, 0.0, 0.0);
        }
        if t >= self.duration || self.cum.len() != self.pieces.len() {
            let tail = self.end * (t - self.duration).max(0.0);
            let (s, v, a) = self.at(t, hint);
            return (s, v, a, self.cum_end + tail);
        }
        let i = self.locate(t, hint);
        let p = &self.pieces[i];
        let x = t - p.t0;
        (
            p.s0 + x * (p.v0 + 0.5 * p.acc * x),
            p.v0 + p.acc * x,
            p.acc,
            self.cum[i] + x * (p.s0 + x * (0.5 * p.v0 + p.acc * x * (1.0 / 6.0))),
        )
    }

    /// Index of the piece holding raw time `t` (in [0, duration)), starting the search at
    /// `hint` (the answer for an earlier time, or anything past the end): samples in time
    /// order then cost O(1) each.
    pub(crate) fn locate(&self, t: f64, hint: &mut usize) -> usize {
        let n = self.pieces.len();
        if *hint >= n || self.pieces[*hint].t0 > t {
            *hint = self.pieces.partition_point(|p| p.t0 <= t).saturating_sub(1);
        }
        while *hint + 1 < n && self.pieces[*hint + 1].t0 <= t {
            *hint += 1;
        }
        *hint
    }

    /// The first raw time at which `s` reaches `target` (0 before the start, the duration
    /// past the end), searching forward from piece `hint` (the answer's piece for a
    /// smaller `target`): the profile's `s` never decreases.
    pub(crate) fn time_of(&self, target: f64, hint: &mut usize) -> f64 {
        if target <= 0.0 {
            return 0.0;
        }
        // The last piece starting below `target`: `s` crosses it there.
        while *hint + 1 < self.pieces.len() && self.pieces[*hint + 1].s0 < target {
            *hint += 1;
        }
        let Some(p) = self.pieces.get(*hint) else {
            return self.duration;
        };
        let d = (target - p.s0).max(0.0);
        // `s0 + v0 x + acc x^2 / 2 = target`, in the form without cancellation.
        let root = (p.v0 * p.v0 + 2.0 * p.acc * d).max(0.0).sqrt();
        let x = if p.v0 + root > 0.0 {
            2.0 * d / (p.v0 + root)
        } else {
            p.dur
        };
        p.t0 + x.clamp(0.0, p.dur)
    }

    /// `(s, sdot, sddot)` at raw time `t` (at rest outside [0, duration]); `hint` as in
    /// [`locate`](Self::locate).
    pub(crate) fn at(&self, t: f64, hint: &mut usize) -> (f64, f64, f64) {
        if t <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        if t >= self.duration {
            return (self.end, 0.0, 0.0);
        }
        let p = &self.pieces[self.locate(t, hint)];
        let x = t - p.t0;
        (p.s0 + x * (p.v0 + 0.5 * p.acc * x), p.v0 + p.acc * x, p.acc)
    }

    /// `integral over [a, a + width] of (s(t) - s(a)) dt`: small terms only, so the
    /// filtered position keeps full precision.
    pub(crate) fn window_excess(&self, a: f64, width: f64, s_a: f64, hint: &mut usize) -> f64 {
        let b = a + width;
        let mut sum = 0.0;
        // Before the start s = 0, after the end s = end.
        if a < 0.0 {
            sum += (0.0 - s_a) * (b.min(0.0) - a);
        }
        if b > self.duration {
            sum += (self.end - s_a) * (b - a.max(self.duration));
        }
        let mut i = self.locate(a.max(0.0), hint);
        while let Some(p) = self.pieces.get(i) {
            if p.t0 >= b {
                break;
            }
            let lo = (a.max(p.t0) - p.t0).max(0.0);
            let hi = (b.min(p.t0 + p.dur) - p.t0).max(lo);
            let (l2, h2) = (lo * lo, hi * hi);
            sum += (p.s0 - s_a) * (hi - lo)
                + p.v0 * (h2 - l2) / 2.0
                + p.acc * (h2 * hi - l2 * lo) / 6.0;
            i += 1;
        }
        sum
    }

    /// The filter width that keeps `|q'_j| |sddot(t + w) - sddot(t)| / w <= J_j`: the
    /// smallest `w` (fixed point) above the largest change of `sddot` between any two
    /// pieces a window of width `w` can see, times the pieces' weights.
    pub(crate) fn filter_width(&mut self) -> f64 {
        let mut width = 0.0;
        for _ in 0..8 {
            self.retime(width);
            let need = self.jump_need(width);
            if need <= width {
                return width;
            }
            width = need * (1.0 + 1e-9);
        }
        self.retime(width);
        width
    }

    fn jump_need(&self, width: f64) -> f64 {
        let rest = RawPiece {
            t0: f64::NEG_INFINITY,
            dur: f64::INFINITY,
            s0: 0.0,
            v0: 0.0,
            acc: 0.0,
            dwell: false,
            weight: 0.0,
        };
        let n = self.pieces.len();
        let get = |i: usize| -> (f64, f64, f64, f64) {
            // Index 0 is the rest before the start, n + 1 the rest after the end.
            if i == 0 {
                (f64::NEG_INFINITY, 0.0, rest.acc, 0.0)
            } else if i == n + 1 {
                (self.duration, f64::INFINITY, 0.0, 0.0)
            } else {
                let p = &self.pieces[i - 1];
                (p.t0, p.t0 + p.dur, p.acc, p.weight)
            }
        };
        let mut need: f64 = 0.0;
        for i in 0..=n {
            let (_, end_i, acc_i, w_i) = get(i);
            for k in i + 1..=n + 1 {
                let (start_k, _, acc_k, w_k) = get(k);
                if start_k - end_i > width && k > i + 1 {
                    break;
                }
                need = need.max((acc_i - acc_k).abs() * w_i.max(w_k));
            }
        }
        need
    }
}
