//! A single joint's jerk-limited motion from `(p0, v0, a0)` to `(pf, vf, 0)`: the online
//! step's own solver (no allocation, no polynomial root finding beyond a bracketed scalar
//! search).
//!
//! Every time-optimal third-order profile has bang-bang jerk, with jerk 0 only where the
//! acceleration or the velocity sits at its limit (Pontryagin with state constraints). Its
//! velocity peaks (acceleration 0) once, at `vp`, so it is a time-optimal *velocity change*
//! from `(v0, a0)` to `(vp, 0)`, a cruise at `vp` (only at `|vp| = V`), and a velocity
//! change from `(vp, 0)` to `(vf, 0)`: seven segments. The same family with a cruise at
//! `|vp| < V` gives every longer duration the synchronisation needs.

/// Relative slack on the velocity and acceleration of the current state, for rounding.
const STATE_SLACK: f64 = 1e-9;
/// Scalar search: iterations of the bracketed secant (Anderson-Bjoerck) method.
const SEARCH_ITERATIONS: usize = 60;
/// The scalar searches stop at this distance from the target position (radians): far
/// below what a joint encoder resolves, and each step re-solves from the state reached.
const RESIDUAL: f64 = 1e-12;
/// A knot this close to the target position (radians) is a root: time-optimal motions
/// keep the peak velocity exactly at a knot (the rest of a velocity change, or none), so
/// rounding leaves it a hair off, where a double root shows no sign change.
const KNOT_RESIDUAL: f64 = 1e-10;
/// Sub-intervals per region between the breakpoints of the distance function.
const SPLITS: usize = 1;

/// Velocity, acceleration and jerk limits of one joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Limits1 {
    pub(crate) v: f64,
    pub(crate) a: f64,
    pub(crate) j: f64,
    inv_a: f64,
    inv_j: f64,
}

impl Limits1 {
    /// Velocity, acceleration and jerk limits (finite, positive).
    pub(crate) fn new(v: f64, a: f64, j: f64) -> Self {
        Self {
            v,
            a,
            j,
            inv_a: 1.0 / a,
            inv_j: 1.0 / j,
        }
    }
}

/// The time-optimal change from `(v, a)` to `(target, 0)`: jerk `sigma J` for `t[0]`,
/// 0 for `t[1]` (at acceleration `sigma A`), `-sigma J` for `t[2]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct VelocityChange {
    sigma: f64,
    t: [f64; 3],
    /// Distance covered.
    d: f64,
}

impl VelocityChange {
    #[inline]
    fn new(v: f64, a: f64, target: f64, l: Limits1) -> Self {
        let stop = v + a * a.abs() * (0.5 * l.inv_j);
        let sigma = if target >= stop { 1.0 } else { -1.0 };
        let (v, a, target) = (sigma * v, sigma * a, sigma * target);
        let peak2 = l.j * (target - v) + 0.5 * a * a;
        let peak = peak2.max(0.0).sqrt();
        let t = if peak <= l.a {
            [((peak - a) * l.inv_j).max(0.0), 0.0, peak * l.inv_j]
        } else {
            let plateau = (target - v - (l.a * l.a - 0.5 * a * a) * l.inv_j) * l.inv_a;
            [
                ((l.a - a) * l.inv_j).max(0.0),
                plateau.max(0.0),
                l.a * l.inv_j,
            ]
        };
        // Distance, in the mirrored frame.
        let (t1, t2, t3) = (t[0], t[1], t[2]);
        let ap = a + l.j * t1;
        let v1 = v + t1 * (a + 0.5 * l.j * t1);
        let d1 = t1 * (v + t1 * (0.5 * a + l.j * t1 * (1.0 / 6.0)));
        let v2 = v1 + ap * t2;
        let d2 = t2 * (v1 + 0.5 * ap * t2);
        let d3 = t3 * (v2 + t3 * (0.5 * ap - l.j * t3 * (1.0 / 6.0)));
        Self {
            sigma,
            t,
            d: sigma * (d1 + d2 + d3),
        }
    }

    /// As [`new`](Self::new) from zero acceleration: the velocity is then point symmetric
    /// about the middle, so the distance is the mean velocity times the duration.
    #[inline]
    fn from_zero_acceleration(v: f64, target: f64, l: Limits1) -> Self {
        let sigma = if target >= v { 1.0 } else { -1.0 };
        let change = (target - v).abs();
        let peak = (l.j * change).sqrt();
        let t = if peak <= l.a {
            let ramp = peak * l.inv_j;
            [ramp, 0.0, ramp]
        } else {
            let ramp = l.a * l.inv_j;
            [ramp, (change * l.inv_a - ramp).max(0.0), ramp]
        };
        Self {
            sigma,
            t,
            d: 0.5 * (v + target) * (t[0] + t[1] + t[2]),
        }
    }

    fn duration(&self) -> f64 {
        self.t[0] + self.t[1] + self.t[2]
    }
}

/// Seven segments of constant jerk from `(p0, v0, a0)`; after the last, constant velocity.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Profile {
    p0: f64,
    v0: f64,
    a0: f64,
    jerk: [f64; 7],
    dur: [f64; 7],
    /// Total duration.
    pub(crate) duration: f64,
    /// The peak velocity.
    pub(crate) vp: f64,
}

/// The candidate with peak velocity `vp`: both velocity changes, their time and distance.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    first: VelocityChange,
    second: VelocityChange,
}

impl Candidate {
    #[inline]
    fn new(v0: f64, a0: f64, vp: f64, vf: f64, l: Limits1) -> Self {
        Self {
            first: VelocityChange::new(v0, a0, vp, l),
            second: VelocityChange::from_zero_acceleration(vp, vf, l),
        }
    }
    fn time(&self) -> f64 {
        self.first.duration() + self.second.duration()
    }
    fn dist(&self) -> f64 {
        self.first.d + self.second.d
    }
}

/// Whether `(v0, a0)` can be brought to rest acceleration within the velocity limit.
pub(crate) fn admissible(v0: f64, a0: f64, l: Limits1) -> bool {
    let slack = 1.0 + STATE_SLACK;
    v0.abs() <= l.v * slack
        && a0.abs() <= l.a * slack
        && (v0 + a0 * a0.abs() * (0.5 * l.inv_j)).abs() <= l.v * slack
}

impl Profile {
    fn build(p0: f64, v0: f64, a0: f64, c: &Candidate, vp: f64, cruise: f64, l: Limits1) -> Self {
        let (f, s) = (c.first, c.second);
        let jerk = [
            f.sigma * l.j,
            0.0,
            -f.sigma * l.j,
            0.0,
            s.sigma * l.j,
            0.0,
            -s.sigma * l.j,
        ];
        let dur = [
            f.t[0],
            f.t[1],
            f.t[2],
            cruise.max(0.0),
            s.t[0],
            s.t[1],
            s.t[2],
        ];
        Self {
            vp,
            p0,
            v0,
            a0,
            jerk,
            dur,
            duration: dur.iter().sum(),
        }
    }

    /// The time-optimal profile to `(pf, vf, 0)`; `None` if the start or the target state
    /// is outside the limits.
    pub(crate) fn time_optimal(
        (p0, v0, a0): (f64, f64, f64),
        (pf, vf): (f64, f64),
        l: Limits1,
    ) -> Option<Self> {
        if !admissible(v0, a0, l) || vf.abs() > l.v {
            return None;
        }
        let (v0, a0) = clamp_state(v0, a0, l);
        let dp = pf - p0;
        let top = Candidate::new(v0, a0, l.v, vf, l);
        if top.dist() <= dp {
            let cruise = (dp - top.dist()) / l.v;
            return Some(Self::build(p0, v0, a0, &top, l.v, cruise, l));
        }
        let bottom = Candidate::new(v0, a0, -l.v, vf, l);
        if bottom.dist() >= dp {
            let cruise = (dp - bottom.dist()) / -l.v;
            return Some(Self::build(p0, v0, a0, &bottom, -l.v, cruise, l));
        }
        // D(-V) < dp < D(V): a root of D(vp) = dp in between; the fastest of those found.
        let stop = (v0 + a0 * a0.abs() * (0.5 * l.inv_j)).clamp(-l.v, l.v);
        let (d_top, d_bottom) = (top.dist() - dp, bottom.dist() - dp);
        let f = |vp: f64| {
            let c = Candidate::new(v0, a0, vp, vf, l);
            (c.dist() - dp, c)
        };
        // The two ends are known already.
        let f_knot = |vp: f64| {
            if vp == l.v {
                d_top
            } else if vp == -l.v {
                d_bottom
            } else {
                f(vp).0
            }
        };
        let mut best: Option<(f64, Candidate)> = None;
        let knots = [-l.v, stop, vf.clamp(-l.v, l.v), l.v];
        for_brackets(knots, f_knot, |lo, hi, flo, fhi| {
            let (vp, _, c) = solve(&f, (lo, hi), (flo, fhi));
            let c = c.unwrap_or_else(|| f(vp).1);
            if best.is_none_or(|(_, b)| c.time() < b.time()) {
                best = Some((vp, c));
            }
        });
        let (vp, c) = best?;
        Some(Self::build(p0, v0, a0, &c, vp, 0.0, l))
    }

    /// A profile to `(pf, vf, 0)` lasting exactly `duration` (at least the time-optimal
    /// one's, `optimal`): the same family with a cruise at
    /// `|vp| <= V`. `None` where no member of the family lasts that long (a blocked
    /// duration).
    pub(crate) fn with_duration(
        (p0, v0, a0): (f64, f64, f64),
        (pf, vf): (f64, f64),
        l: Limits1,
        duration: f64,
        optimal: &Self,
    ) -> Option<Self> {
        let (v0, a0) = clamp_state(v0, a0, l);
        let dp = pf - p0;
        // g(vp) = D(vp) + vp * cruise(vp) - dp, cruise = duration - T(vp) >= 0.
        let g = |vp: f64| {
            let c = Candidate::new(v0, a0, vp, vf, l);
            let cruise = duration - c.time();
            let value = if cruise < 0.0 {
                f64::NAN
            } else {
                c.dist() + vp * cruise - dp
            };
            (value, c)
        };
        let g_value = |vp: f64| g(vp).0;
        // A feasible root and its candidate.
        let accept = |(vp, value, c): (f64, f64, Option<Candidate>)| -> Option<(f64, Candidate)> {
            let (value, c) = match c {
                Some(c) => (value, c),
                None => g(vp),
            };
            value.is_finite().then_some((vp, c))
        };
        let mut found: Option<(f64, Candidate)> = None;
        // Usually the slower motion cruises at a lower speed: a root between the optimal
        // peak and standing still. At the optimal peak, `D + vp * cruise = dp` over the
        // optimal duration: what is left is the extra cruise at that peak.
        let optimal_vp = optimal.vp;
        let (g_opt, g_zero) = (optimal_vp * (duration - optimal.duration), g_value(0.0));
        if g_opt * g_zero <= 0.0 {
            let (ends, values) = if optimal_vp < 0.0 {
                ((optimal_vp, 0.0), (g_opt, g_zero))
            } else {
                ((0.0, optimal_vp), (g_zero, g_opt))
            };
            found = accept(solve(&g, ends, values));
        }
        if found.is_none() {
            let stop = (v0 + a0 * a0.abs() * (0.5 * l.inv_j)).clamp(-l.v, l.v);
            let knots = [-l.v, stop, vf.clamp(-l.v, l.v), l.v, 0.0, optimal_vp];
            for_brackets(knots, g_value, |lo, hi, glo, ghi| {
                if found.is_none() {
                    found = accept(solve(&g, (lo, hi), (glo, ghi)));
                }
            });
        }
        let (vp, c) = found?;
        let cruise = (duration - c.time()).max(0.0);
        Some(Self::build(p0, v0, a0, &c, vp, cruise, l))
    }

    /// `(p, v, a, j)` at time `t >= 0` (after the end: constant velocity, the target's).
    pub(crate) fn at(&self, t: f64) -> (f64, f64, f64, f64) {
        let mut state = (self.p0, self.v0, self.a0);
        let mut left = t.max(0.0);
        for (&j, &d) in self.jerk.iter().zip(&self.dur) {
            if left < d {
                let (p, v, a) = advance(state, j, left);
                return (p, v, a, j);
            }
            state = advance(state, j, d);
            left -= d;
        }
        let (p, v, _) = state;
        // Past the end: the acceleration is 0 up to rounding.
        (p + v * left, v, 0.0, 0.0)
    }
}

/// The state after `x` seconds at jerk `j`.
fn advance((p, v, a): (f64, f64, f64), j: f64, x: f64) -> (f64, f64, f64) {
    (
        p + x * (v + x * (0.5 * a + x * j / 6.0)),
        v + x * (a + 0.5 * j * x),
        a + j * x,
    )
}

/// The current state clamped into the limits (it is admissible up to rounding).
fn clamp_state(v0: f64, a0: f64, l: Limits1) -> (f64, f64) {
    (v0.clamp(-l.v, l.v), a0.clamp(-l.a, l.a))
}

/// Calls `found(lo, hi, f(lo), f(hi))` for each sign change of `f` between consecutive
/// `knots` (sorted here), each interval split in `SPLITS`. NaN values (infeasible points)
/// never bracket.
fn for_brackets<const N: usize>(
    mut knots: [f64; N],
    f: impl Fn(f64) -> f64,
    mut found: impl FnMut(f64, f64, f64, f64),
) {
    knots.sort_unstable_by(f64::total_cmp);
    let mut prev: Option<(f64, f64)> = None;
    let mut visit = |x: f64, found: &mut dyn FnMut(f64, f64, f64, f64)| {
        if prev.is_some_and(|(px, _)| x <= px) {
            return;
        }
        let fx = f(x);
        if fx.abs() <= KNOT_RESIDUAL {
            // A root at a knot, possibly a double one (a cusp of the distance touching
            // the target) that no sign change would show.
            found(x, x, 0.0, 0.0);
        } else if let Some((px, pf)) = prev
            && pf * fx <= 0.0
            && pf != 0.0
        {
            found(px, x, pf, fx);
        }
        prev = Some((x, if fx.abs() <= KNOT_RESIDUAL { 0.0 } else { fx }));
    };
    for w in knots.windows(2) {
        for k in 0..SPLITS {
            visit(w[0] + (w[1] - w[0]) * k as f64 / SPLITS as f64, &mut found);
        }
    }
    if let Some(&last) = knots.last() {
        visit(last, &mut found);
    }
}

/// A root of `f` in `[lo, hi]` where `f(lo)` and `f(hi)` differ in sign (regula falsi
/// with the Anderson-Bjoerck correction): `(x, f(x), what f computed there)`, the last
/// `None` where `x` is a bracket end (not evaluated here). `f(x)` may be NaN (an
/// infeasible point inside the bracket): the caller rejects it.
fn solve<T>(
    f: &impl Fn(f64) -> (f64, T),
    (mut lo, mut hi): (f64, f64),
    (mut flo, mut fhi): (f64, f64),
) -> (f64, f64, Option<T>) {
    if flo == 0.0 {
        return (lo, 0.0, None);
    }
    if fhi == 0.0 {
        return (hi, 0.0, None);
    }
    let mut side = 0i8;
    for _ in 0..SEARCH_ITERATIONS {
        let x = (lo * fhi - hi * flo) / (fhi - flo);
        let x = if x.is_finite() && x > lo && x < hi {
            x
        } else {
            0.5 * (lo + hi)
        };
        let (fx, at) = f(x);
        if !fx.is_finite()
            || fx.abs() <= RESIDUAL
            || hi - lo <= 1e-15 * (1.0 + hi.abs().max(lo.abs()))
        {
            return (x, fx, Some(at));
        }
        // Anderson-Bjoerck: when the same end moves twice, scale the other end's value.
        if (fx > 0.0) == (fhi > 0.0) {
            if side == 1 {
                let m = 1.0 - fx / fhi;
                flo *= if m > 0.0 { m } else { 0.5 };
            }
            hi = x;
            fhi = fx;
            side = 1;
        } else {
            if side == -1 {
                let m = 1.0 - fx / flo;
                fhi *= if m > 0.0 { m } else { 0.5 };
            }
            lo = x;
            flo = fx;
            side = -1;
        }
    }
    if flo.abs() < fhi.abs() {
        (lo, flo, None)
    } else {
        (hi, fhi, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shortcut from zero acceleration is the general velocity change there.
    #[test]
    fn zero_acceleration_shortcut_matches_the_general_change() {
        let l = Limits1::new(2.0, 10.0, 5000.0);
        for &(v, target) in &[
            (0.0, 1.5),
            (1.5, -2.0),
            (-0.3, -0.31),
            (0.2, 0.2),
            (1.0, 0.0),
        ] {
            let (a, b) = (
                VelocityChange::new(v, 0.0, target, l),
                VelocityChange::from_zero_acceleration(v, target, l),
            );
            assert!(
                (a.duration() - b.duration()).abs() < 1e-12,
                "{v} -> {target}"
            );
            assert!(
                (a.d - b.d).abs() < 1e-12,
                "{v} -> {target}: {} vs {}",
                a.d,
                b.d
            );
        }
    }

    /// Every profile ends at the target state, and the root search finds a root.
    #[test]
    fn profiles_end_at_the_target() {
        let l = Limits1::new(2.0, 10.0, 5000.0);
        let cases = [
            ((0.0, 0.0, 0.0), (1.0, 0.0)),
            ((0.0, 1.9, 5.0), (0.1, -1.0)),
            ((0.5, -1.0, -9.0), (0.5, 1.0)),
            ((0.0, 0.0, 0.0), (1e-6, 0.0)),
        ];
        for (start, goal) in cases {
            let p = Profile::time_optimal(start, goal, l).unwrap();
            let (q, v, a, _) = p.at(p.duration);
            assert!(
                (q - goal.0).abs() < 1e-9 && (v - goal.1).abs() < 1e-9,
                "{start:?}"
            );
            assert!(a.abs() < 1e-9);
            let slow = Profile::with_duration(start, goal, l, p.duration + 0.3, &p).unwrap();
            assert!((slow.duration - p.duration - 0.3).abs() < 1e-12);
            let (q, v, _, _) = slow.at(slow.duration);
            assert!(
                (q - goal.0).abs() < 1e-9 && (v - goal.1).abs() < 1e-9,
                "{start:?}"
            );
        }
    }
}
