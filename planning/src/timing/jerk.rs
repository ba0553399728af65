//! The jerk-limited trajectory: the reachability profile filtered by a moving average in
//! time, verified at the control period, with blends slowed (and at last dropped) until
//! every sample is within the limits.

use super::blend::{BlendedPath, PieceKind};
use super::topp::{RawProfile, parameterize};
use super::{JointLimits, MotionState, TimingOptions};
use crate::{Path, PlanError, StateValidityChecker};

/// Rounds of slowing the blends whose samples break a limit.
const SLOW_ROUNDS: usize = 6;
/// Rounds (after those) of replacing such blends by exact corners.
const CORNER_ROUNDS: usize = 3;
/// Factor on a failing blend's limits per round.
const SLOW_FACTOR: f64 = 0.8;
/// The verification's limits, shrunk by far more than the error of its position (see
/// `RawProfile::at_integral`), so every sample it passes is strictly within the limits.
const VERIFY_MARGIN: f64 = 1.0 - 1e-10;
/// A failing blend is slowed to this fraction of what its worst sample allowed.
const SLOW_MARGIN: f64 = 0.99;

/// A time-optimal (on its grid), jerk-limited trajectory along a [`BlendedPath`]: it
/// starts and ends at rest, never stops at a blended waypoint, and sampled at
/// [`TimingOptions::period`] every joint's velocity, acceleration and jerk is within
/// [`JointLimits`] (verified when it is built). Every sample lies on the blended path,
/// whose blends the validity checker has seen.
///
/// This is what a controller streams: `sample_into(k * period, &mut state)` for `k = 0,
/// 1, ...` until [`duration`](Self::duration) (sample 0 is the start at rest, and after
/// the end the state stays at rest at the goal).
///
/// ```
/// use reach_planning::{JointLimits, MotionState, Path, SmoothTrajectory, TimingOptions};
///
/// let path = Path::from_waypoints(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])?;
/// let limits = JointLimits::new(&[2.0, 2.0], &[10.0, 10.0], Some(&[5000.0, 5000.0]))?;
/// let mut free = |_: &[f64]| true;
/// let traj = SmoothTrajectory::plan(&path, &limits, &TimingOptions::default(), &mut free)?;
/// // Faster than stopping at the corner: two rest-to-rest moves of 1 rad take 2 x 0.7 s.
/// assert!(traj.duration() < 1.3);
/// let mut state = MotionState::new(2);
/// traj.sample_into(0.0, &mut state);
/// assert_eq!(state, MotionState::at_rest(&[0.0, 0.0]));
/// traj.sample_into(0.3, &mut state);
/// assert!(state.velocity[0].abs() <= 2.0 && state.jerk[1].abs() <= 5000.0);
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SmoothTrajectory {
    path: BlendedPath,
    raw: RawProfile,
    width: f64,
    scales: Vec<f64>,
}

impl SmoothTrajectory {
    /// Blends `path` (checking each blend with `validity`, see [`BlendedPath::new`]) and
    /// times it at `limits`.
    ///
    /// # Errors
    /// [`PlanError::WrongLength`] for an empty path or limits of another length,
    /// [`PlanError::InvalidParameter`] for options out of range.
    ///
    /// ```
    /// use reach_planning::{JointLimits, Path, PlanError, SmoothTrajectory, TimingOptions};
    /// let path = Path::from_waypoints(&[[0.0], [1.0]])?;
    /// let limits = JointLimits::new(&[1.0, 1.0], &[1.0, 1.0], None)?;
    /// let err = SmoothTrajectory::plan(&path, &limits, &TimingOptions::default(), &mut |_: &[f64]| true);
    /// assert!(matches!(err, Err(PlanError::WrongLength { what: "limits", .. })));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn plan(
        path: &Path,
        limits: &JointLimits,
        options: &TimingOptions,
        validity: &mut dyn StateValidityChecker,
    ) -> Result<Self, PlanError> {
        check_options(path.dof(), limits, options)?;
        let blended = BlendedPath::new(path, options.blend_fraction, options.resolution, validity)?;
        Self::from_blended(blended, limits, options)
    }

    /// Times an already blended path (see [`plan`](Self::plan)).
    ///
    /// # Errors
    /// As [`plan`](Self::plan).
    ///
    /// ```
    /// use reach_planning::{BlendedPath, JointLimits, Path, SmoothTrajectory, TimingOptions};
    /// let path = Path::from_waypoints(&[[0.0], [1.0]])?;
    /// let blended = BlendedPath::new(&path, 0.5, 0.01, &mut |_: &[f64]| true)?;
    /// let limits = JointLimits::new(&[1.0], &[1.0], None)?;
    /// let t = SmoothTrajectory::from_blended(blended, &limits, &TimingOptions::default())?;
    /// assert!((t.duration() - 2.0).abs() < 1e-6); // 1 rad at 1 rad/s^2 peak 1 rad/s: a triangle
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn from_blended(
        path: BlendedPath,
        limits: &JointLimits,
        options: &TimingOptions,
    ) -> Result<Self, PlanError> {
        check_options(path.dof(), limits, options)?;
        let mut path = path;
        let mut scales = vec![1.0; path.corners().len()];
        for round in 0..SLOW_ROUNDS + CORNER_ROUNDS {
            let traj = Self::timed(path, limits, &scales, options.grid_per_blend);
            let Some(bad) = traj.violations(limits, options.period) else {
                return Ok(traj);
            };
            path = traj.path;
            let failing: Vec<bool> = bad.iter().map(|&r| r > 1.0).collect();
            if round < SLOW_ROUNDS && failing.iter().any(|&b| b) {
                for (s, &r) in scales.iter_mut().zip(&bad) {
                    if r > 1.0 {
                        // Slow by the excess, and at least by a little, so rounds converge.
                        *s *= (SLOW_MARGIN / r).clamp(SLOW_FACTOR, 0.99);
                    }
                }
            } else if failing.iter().any(|&b| b) {
                path = path.without_blends(&failing);
            } else {
                break;
            }
        }
        // Exact corners everywhere: straight pieces only, within the limits by construction.
        let exact = vec![true; path.corners().len()];
        Ok(Self::timed(
            path.without_blends(&exact),
            limits,
            &scales,
            options.grid_per_blend,
        ))
    }

    fn timed(path: BlendedPath, limits: &JointLimits, scales: &[f64], grid: usize) -> Self {
        let mut raw = parameterize(&path, limits, scales, grid);
        let width = if limits.jerk().is_some() {
            raw.filter_width()
        } else {
            0.0
        };
        raw.integrate();
        Self {
            path,
            raw,
            width,
            scales: scales.to_vec(),
        }
    }

    /// The factor on each blend's limits that the verification settled on (1 where the
    /// first timing passed; see [`SmoothTrajectory`]).
    ///
    /// ```
    /// use reach_planning::{JointLimits, Path, SmoothTrajectory, TimingOptions};
    /// let path = Path::from_waypoints(&[[0.0], [1.0], [0.0]])?;
    /// let limits = JointLimits::new(&[1.0], &[2.0], None)?;
    /// let t = SmoothTrajectory::plan(&path, &limits, &TimingOptions::default(), &mut |_: &[f64]| true)?;
    /// assert_eq!(t.blend_scales().len(), 1);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn blend_scales(&self) -> &[f64] {
        &self.scales
    }

    /// For each corner, the worst ratio of a sample to a limit charged to its blend (0 if
    /// none; `None` if no sample passes a limit). A sample on a straight piece is charged to
    /// the blends at its ends.
    ///
    /// Only samples whose filter window can see a blend or a junction of two straight
    /// pieces are evaluated (see [`check_windows`](Self::check_windows)): a window on a
    /// single straight piece is within the limits by construction (velocity and
    /// acceleration averages of admissible values along a constant direction, jerk bounded
    /// by the filter width).
    fn violations(&self, limits: &JointLimits, period: f64) -> Option<Vec<f64>> {
        let mut bad = vec![0.0f64; self.path.corners().len()];
        let mut any = false;
        let dof = self.path.dof();
        let mut state = MotionState::new(dof);
        let mut hints = Hints::default();
        let duration = self.duration();
        let last = (duration / period).ceil() as usize;
        let pieces = self.path.pieces();
        let mut next_k = 0usize;
        for (lo, hi) in self.check_windows(period) {
            let k0 = ((lo / period).floor().max(0.0) as usize).max(next_k);
            let k1 = ((hi / period).ceil().max(0.0) as usize).min(last);
            for k in k0..=k1 {
                let t = (k as f64 * period).min(duration);
                if self.within_at(t, limits, &mut hints) {
                    continue;
                }
                let p = self.eval_derivatives(t, &mut state, &mut hints);
                // Past a limit, even where the division rounds the ratio down to 1.
                let ratio = worst_ratio(&state, limits).max(1.0 + 1e-12);
                any = true;
                for q in [p.wrapping_sub(1), p, p + 1] {
                    if let Some(PieceKind::Blend { corner }) = pieces.get(q).map(|x| x.kind) {
                        bad[corner] = bad[corner].max(ratio);
                    }
                }
            }
            next_k = next_k.max(k1 + 1);
        }
        any.then_some(bad)
    }

    /// Time intervals (in order) outside which every filter window lies on a single
    /// straight piece: for each blend and each junction of two straight pieces, from the
    /// raw time at which `s` reaches its start to the raw time at which `s` reaches its
    /// end plus the filter width, widened by a sample each side against rounding.
    fn check_windows(&self, period: f64) -> impl Iterator<Item = (f64, f64)> + '_ {
        let pieces = self.path.pieces();
        let mut hint = 0usize;
        (0..pieces.len()).filter_map(move |p| {
            let piece = pieces[p];
            let (lo, hi) = match (piece.kind, p.checked_sub(1).map(|q| pieces[q].kind)) {
                (PieceKind::Blend { .. }, _) => (piece.s0, piece.s0 + piece.len),
                // The junction at this line's start, if the piece before is a line too.
                (PieceKind::Line { .. }, Some(PieceKind::Line { .. })) => (piece.s0, piece.s0),
                _ => return None,
            };
            let t_in = self.raw.time_of(lo, &mut hint);
            let t_out = self.raw.time_of(hi, &mut hint);
            Some((t_in - period, t_out + self.width + period))
        })
    }

    /// Duration in seconds, from rest to rest.
    ///
    /// ```
    /// use reach_planning::{JointLimits, Path, SmoothTrajectory, TimingOptions};
    /// let still = Path::from_waypoints(&[[0.5]])?;
    /// let limits = JointLimits::new(&[1.0], &[1.0], Some(&[100.0]))?;
    /// let t = SmoothTrajectory::plan(&still, &limits, &TimingOptions::default(), &mut |_: &[f64]| true)?;
    /// assert_eq!(t.duration(), 0.0);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn duration(&self) -> f64 {
        self.raw.duration + self.width
    }

    /// Width of the moving-average filter in seconds (0 without jerk limits): the time the
    /// jerk limits cost over the velocity-and-acceleration optimum.
    ///
    /// ```
    /// use reach_planning::{JointLimits, Path, SmoothTrajectory, TimingOptions};
    /// let path = Path::from_waypoints(&[[0.0], [2.0]])?;
    /// let limits = JointLimits::new(&[1.0], &[2.0], Some(&[1000.0]))?;
    /// let t = SmoothTrajectory::plan(&path, &limits, &TimingOptions::default(), &mut |_: &[f64]| true)?;
    /// assert!((t.filter_width() - 2.0 / 1000.0).abs() < 1e-9); // a / j
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn filter_width(&self) -> f64 {
        self.width
    }

    /// The blended path the trajectory follows.
    ///
    /// ```
    /// use reach_planning::{JointLimits, Path, SmoothTrajectory, TimingOptions};
    /// let path = Path::from_waypoints(&[[0.0], [2.0]])?;
    /// let limits = JointLimits::new(&[1.0], &[2.0], None)?;
    /// let t = SmoothTrajectory::plan(&path, &limits, &TimingOptions::default(), &mut |_: &[f64]| true)?;
    /// assert_eq!(t.path().length(), 2.0);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn path(&self) -> &BlendedPath {
        &self.path
    }

    /// Number of joints.
    ///
    /// ```
    /// use reach_planning::{JointLimits, Path, SmoothTrajectory, TimingOptions};
    /// let path = Path::from_waypoints(&[[0.0, 1.0]])?;
    /// let limits = JointLimits::new(&[1.0; 2], &[2.0; 2], None)?;
    /// let t = SmoothTrajectory::plan(&path, &limits, &TimingOptions::default(), &mut |_: &[f64]| true)?;
    /// assert_eq!(t.dof(), 2);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn dof(&self) -> usize {
        self.path.dof()
    }

    /// The state at time `t` (clamped to [0, duration]).
    ///
    /// ```
    /// use reach_planning::{JointLimits, Path, SmoothTrajectory, TimingOptions};
    /// let path = Path::from_waypoints(&[[0.0], [2.0]])?;
    /// let limits = JointLimits::new(&[1.0], &[2.0], Some(&[1000.0]))?;
    /// let t = SmoothTrajectory::plan(&path, &limits, &TimingOptions::default(), &mut |_: &[f64]| true)?;
    /// let end = t.sample(t.duration() + 1.0);
    /// assert!((end.position[0] - 2.0).abs() < 1e-12 && end.velocity[0] == 0.0);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn sample(&self, t: f64) -> MotionState {
        let mut state = MotionState::new(self.dof());
        self.sample_into(t, &mut state);
        state
    }

    /// As [`sample`](Self::sample), into `out` (no allocation; its vectors need `dof`
    /// entries, extra ones are left alone).
    ///
    /// ```
    /// use reach_planning::{JointLimits, MotionState, Path, SmoothTrajectory, TimingOptions};
    /// let path = Path::from_waypoints(&[[0.0], [2.0]])?;
    /// let limits = JointLimits::new(&[1.0], &[2.0], Some(&[1000.0]))?;
    /// let t = SmoothTrajectory::plan(&path, &limits, &TimingOptions::default(), &mut |_: &[f64]| true)?;
    /// let mut s = MotionState::new(1);
    /// t.sample_into(t.duration() / 2.0, &mut s);
    /// assert!((s.position[0] - 1.0).abs() < 1e-9 && (s.velocity[0] - 1.0).abs() < 1e-9);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn sample_into(&self, t: f64, out: &mut MotionState) {
        self.eval(t, out, &mut Hints::default());
    }

    /// The path parameter at time `t` (see [`BlendedPath`]).
    ///
    /// ```
    /// use reach_planning::{JointLimits, Path, SmoothTrajectory, TimingOptions};
    /// let path = Path::from_waypoints(&[[0.0], [2.0]])?;
    /// let limits = JointLimits::new(&[1.0], &[2.0], None)?;
    /// let t = SmoothTrajectory::plan(&path, &limits, &TimingOptions::default(), &mut |_: &[f64]| true)?;
    /// assert_eq!(t.path_parameter(t.duration()), 2.0);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn path_parameter(&self, t: f64) -> f64 {
        self.filtered(t, &mut Hints::default()).0
    }

    /// `(s, s', s'', s''')` of the filtered profile at `t`: the moving average of the raw
    /// profile over `[t - width, t]`.
    fn filtered(&self, t: f64, hints: &mut Hints) -> (f64, f64, f64, f64) {
        let t = if t.is_nan() {
            0.0
        } else {
            t.clamp(0.0, self.duration())
        };
        let w = self.width;
        if w <= 0.0 {
            let (s, v, a) = self.raw.at(t, &mut hints.raw_b);
            return (s, v, a, 0.0);
        }
        let a = t - w;
        let (sa, va, aa) = self.raw.at(a, &mut hints.raw_a);
        let (sb, vb, ab) = self.raw.at(t, &mut hints.raw_b);
        let mut from = hints.raw_a;
        let s = (sa + self.raw.window_excess(a, w, sa, &mut from) / w).clamp(0.0, self.raw.end);
        let inv = 1.0 / w;
        (s, (sb - sa) * inv, (vb - va) * inv, (ab - aa) * inv)
    }

    /// Whether every joint's velocity, acceleration and jerk at `t` is within `limits`
    /// (shrunk by [`VERIFY_MARGIN`]; no division: the common case), in one pass over the
    /// joints.
    fn within_at(&self, t: f64, limits: &JointLimits, hints: &mut Hints) -> bool {
        let (s, sd, sdd, sddd) = self.filtered_fast(t, hints);
        let p = self.path.piece_at_from(s, &mut hints.piece);
        let (lv, la, lj) = (limits.velocity(), limits.acceleration(), limits.jerk());
        let (sd2, sd3, sdsdd3) = (sd * sd, sd * sd * sd, 3.0 * sd * sdd);
        let m = VERIFY_MARGIN;
        // Without short circuits, so the loop over the joints has no branches.
        self.path.fold_derivatives(p, s, true, |ok, j, d1, d2, d3| {
            let v = d1 * sd;
            let a = d1 * sdd + d2 * sd2;
            let jerk = d3 * sd3 + d2 * sdsdd3 + d1 * sddd;
            let jerk_limit = lj.map_or(f64::INFINITY, |lj| lj[j]);
            ok & (v.abs() <= m * lv[j]) & (a.abs() <= m * la[j]) & (jerk.abs() <= m * jerk_limit)
        })
    }

    /// Velocity, acceleration and jerk at `t` into `out` (its position is left alone), and
    /// the index of the path piece: the verification's evaluation.
    fn eval_derivatives(&self, t: f64, out: &mut MotionState, hints: &mut Hints) -> usize {
        let (s, sd, sdd, sddd) = self.filtered_fast(t, hints);
        let p = self.path.piece_at_from(s, &mut hints.piece);
        self.path.derivatives_of_piece(
            p,
            s,
            &mut out.velocity,
            &mut out.acceleration,
            &mut out.jerk,
        );
        chain_rule(out, (sd, sdd, sddd));
        p
    }

    /// As [`filtered`](Self::filtered), with the position from the running integral of
    /// the raw profile (to about 1e-13, no loop over the window's pieces): the
    /// verification's evaluation.
    fn filtered_fast(&self, t: f64, hints: &mut Hints) -> (f64, f64, f64, f64) {
        let w = self.width;
        if w <= 0.0 {
            return self.filtered(t, hints);
        }
        let t = t.clamp(0.0, self.duration());
        let (sa, va, aa, fa) = self.raw.at_integral(t - w, &mut hints.raw_a);
        let (sb, vb, ab, fb) = self.raw.at_integral(t, &mut hints.raw_b);
        let inv = 1.0 / w;
        let s = ((fb - fa) * inv).clamp(sa.min(sb), sa.max(sb));
        (s, (sb - sa) * inv, (vb - va) * inv, (ab - aa) * inv)
    }

    /// Writes the state at `t` into `out` and returns the path parameter.
    fn eval(&self, t: f64, out: &mut MotionState, hints: &mut Hints) -> (f64, usize) {
        let (s, sd, sdd, sddd) = self.filtered(t, hints);
        let MotionState {
            position,
            velocity,
            acceleration,
            jerk,
        } = out;
        let p = self.path.piece_at_from(s, &mut hints.piece);
        self.path
            .eval_piece(p, s, position, Some((velocity, acceleration, jerk)));
        chain_rule(out, (sd, sdd, sddd));
        (s, p)
    }
}

/// Turns the path derivatives `(q', q'', q''')` held in `out`'s velocity, acceleration and
/// jerk into time derivatives, given `(s', s'', s''')`.
fn chain_rule(out: &mut MotionState, (sd, sdd, sddd): (f64, f64, f64)) {
    for ((v, a), j) in out
        .velocity
        .iter_mut()
        .zip(out.acceleration.iter_mut())
        .zip(out.jerk.iter_mut())
    {
        let (d1, d2, d3) = (*v, *a, *j);
        *v = d1 * sd;
        *a = d1 * sdd + d2 * sd * sd;
        *j = d3 * sd * sd * sd + 3.0 * d2 * sd * sdd + d1 * sddd;
    }
}

/// Where the previous evaluation found its pieces: samples in time order start there.
#[derive(Debug, Clone, Copy)]
struct Hints {
    raw_a: usize,
    raw_b: usize,
    piece: usize,
}

impl Default for Hints {
    fn default() -> Self {
        Self {
            raw_a: usize::MAX,
            raw_b: usize::MAX,
            piece: usize::MAX,
        }
    }
}

/// The largest ratio of a joint's velocity, acceleration or (if bounded) jerk to its limit.
fn worst_ratio(state: &MotionState, limits: &JointLimits) -> f64 {
    let ratio = |x: &[f64], l: &[f64]| {
        x.iter()
            .zip(l)
            .map(|(x, l)| x.abs() / l)
            .fold(0.0, f64::max)
    };
    let v = ratio(&state.velocity, limits.velocity());
    let a = ratio(&state.acceleration, limits.acceleration());
    let j = limits.jerk().map_or(0.0, |jl| ratio(&state.jerk, jl));
    v.max(a).max(j)
}

fn check_options(
    dof: usize,
    limits: &JointLimits,
    options: &TimingOptions,
) -> Result<(), PlanError> {
    if limits.dof() != dof {
        return Err(PlanError::WrongLength {
            what: "limits",
            expected: dof,
            got: limits.dof(),
        });
    }
    if !(options.period.is_finite() && options.period > 0.0) {
        return Err(PlanError::InvalidParameter {
            name: "period",
            value: options.period,
            expected: "finite and > 0",
        });
    }
    if options.grid_per_blend == 0 {
        return Err(PlanError::InvalidParameter {
            name: "grid_per_blend",
            value: 0.0,
            expected: ">= 1",
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every sample of `traj` checked, the worst ratio charged as `violations` does.
    fn brute_force(traj: &SmoothTrajectory, limits: &JointLimits, period: f64) -> Vec<f64> {
        let mut bad = vec![0.0f64; traj.path.corners().len()];
        let mut state = MotionState::new(traj.dof());
        let n = (traj.duration() / period).ceil() as usize;
        for k in 0..=n {
            let (_, p) = traj.eval(k as f64 * period, &mut state, &mut Hints::default());
            let ratio = worst_ratio(&state, limits);
            if ratio <= 1.0 {
                continue;
            }
            for q in [p.wrapping_sub(1), p, p + 1] {
                if let Some(PieceKind::Blend { corner }) = traj.path.pieces().get(q).map(|x| x.kind)
                {
                    bad[corner] = bad[corner].max(ratio);
                }
            }
        }
        bad
    }

    /// The verification evaluates only the samples near blends and line junctions: on
    /// coarse grids that break the limits, it finds exactly what checking every sample finds.
    #[test]
    fn windowed_verification_matches_every_sample() {
        let waypoints = [
            [0.0, 0.0, 0.0],
            [0.6, 0.1, -0.2],
            [0.7, 0.7, 0.1],
            [0.1, 0.9, 0.5],
            [0.1, 0.9, 1.2],
            [-0.4, 0.2, 1.0],
        ];
        let path = Path::from_waypoints(&waypoints).unwrap();
        let limits =
            JointLimits::new(&[2.0, 1.5, 2.5], &[10.0, 7.5, 12.0], Some(&[5e3, 4e3, 6e3])).unwrap();
        let mut blended = BlendedPath::new(&path, 0.5, 0.01, &mut |_: &[f64]| true).unwrap();
        // One exact corner, so a junction of two straight pieces is covered as well.
        blended = blended.without_blends(&[false, false, true, false]);
        let mut found = 0;
        for grid in [1, 2, 3, 5, 30] {
            let scales = vec![1.0; blended.corners().len()];
            let traj = SmoothTrajectory::timed(blended.clone(), &limits, &scales, grid);
            let every = brute_force(&traj, &limits, 0.001);
            match traj.violations(&limits, 0.001) {
                Some(bad) => {
                    found += 1;
                    // The same corners charged, the same worst ratios (the verification's
                    // position comes from a running integral: equal to ~1e-13).
                    for (b, e) in bad.iter().zip(&every) {
                        assert_eq!(*b == 0.0, *e == 0.0, "grid {grid}: {bad:?} vs {every:?}");
                        assert!(
                            (b - e).abs() <= 1e-9 * e,
                            "grid {grid}: {bad:?} vs {every:?}"
                        );
                    }
                }
                None => assert!(every.iter().all(|&r| r == 0.0), "grid {grid}: {every:?}"),
            }
        }
        assert!(found > 0, "the coarse grids were expected to break a limit");
    }
}
