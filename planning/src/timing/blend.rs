//! The geometric path that is timed: straight segments joined by curvature-continuous
//! quintic blends, each blend checked by the caller's validity checker.

use crate::space::l2;
use crate::validity::BisectionOrder;
use crate::{Path, PlanError, StateValidityChecker};

/// Number of polynomial coefficients of a piece (quintic).
const COEFFS: usize = 6;
/// Blends are halved this many times before a corner falls back to the exact waypoint.
const SHRINK_STEPS: usize = 3;

/// What happened at one interior waypoint.
///
/// ```
/// use reach_planning::{BlendedPath, Path};
/// let path = Path::from_waypoints(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])?;
/// let blended = BlendedPath::new(&path, 0.4, 0.01, &mut |_: &[f64]| true)?;
/// let corner = blended.corners()[0];
/// assert_eq!(corner.requested, 0.4);
/// assert_eq!(corner.used, 0.4);
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CornerBlend {
    /// The blend distance asked for: how far before and after the waypoint (along each
    /// segment, joint units) the curve leaves and rejoins the straight path.
    pub requested: f64,
    /// The distance kept after the collision check: `requested`, a halving of it, or 0 for
    /// the exact corner (where the arm stops).
    pub used: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum PieceKind {
    /// A straight piece; `stop_at_start` when it starts at an exact corner.
    Line { stop_at_start: bool },
    /// The blend at interior waypoint `corner` (index among the corners).
    Blend { corner: usize },
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Piece {
    pub(crate) s0: f64,
    pub(crate) len: f64,
    pub(crate) kind: PieceKind,
}

/// A path through waypoints that does not stop at them: straight segments joined at each
/// interior waypoint by a quintic Bezier blend that starts `d` before the waypoint and
/// ends `d` after it (`d` a fraction of the shorter adjacent segment). The blend's control
/// points lie on the two segments, equally spaced, so the curve stays inside the corner's
/// triangle, and its first and second derivatives match the segments' (tangent equal,
/// curvature zero) at both ends: the path is C2, which a jerk-limited timing needs.
///
/// The path parameter `s` is arc length on straight pieces and `2d` times the Bezier
/// parameter on a blend, so `|dq/ds| <= 1` everywhere and equals 1 at every junction.
///
/// Every blend is what the caller's checker sees: its states no further apart than the
/// resolution are checked (bisection order, so a collision fails early); a blend that
/// fails is halved, up to three times, and then the corner is kept exact.
///
/// ```
/// use reach_planning::{BlendedPath, Path};
/// let path = Path::from_waypoints(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])?;
/// // Only the two segments themselves are free: every blend collides.
/// let mut validity = |q: &[f64]| q[1].abs() < 1e-12 || (q[0] - 1.0).abs() < 1e-12;
/// let blended = BlendedPath::new(&path, 0.4, 0.01, &mut validity)?;
/// assert_eq!(blended.corners()[0].used, 0.0); // fell back to the exact corner
/// let mut q = [0.0; 2];
/// blended.position_into(1.0, &mut q);
/// assert_eq!(q, [1.0, 0.0]);
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BlendedPath {
    dof: usize,
    pieces: Vec<Piece>,
    /// Per piece, `COEFFS * dof` power-basis coefficients in `sigma = s - s0`
    /// (`coeffs[(p * COEFFS + k) * dof + j]`).
    coeffs: Vec<f64>,
    corners: Vec<CornerBlend>,
    waypoints: Path,
}

impl BlendedPath {
    /// Blends `path` at every interior waypoint with distance `fraction` times the shorter
    /// adjacent segment (`fraction` in [0, 0.5]; 0 keeps every corner exact), checking each
    /// blend with `validity` at states at most `resolution` apart. Collinear and repeated
    /// waypoints are merged first. The straight parts are sub-segments of the path's own
    /// segments, which the planner has already checked.
    ///
    /// # Errors
    /// [`PlanError::WrongLength`] for an empty path, [`PlanError::InvalidParameter`] for a
    /// `fraction` outside [0, 0.5] or a `resolution` that is not finite and positive.
    ///
    /// ```
    /// use reach_planning::{BlendedPath, Path, PlanError};
    /// let path = Path::from_waypoints(&[[0.0], [1.0]])?;
    /// let err = BlendedPath::new(&path, 0.7, 0.01, &mut |_: &[f64]| true).unwrap_err();
    /// assert!(matches!(err, PlanError::InvalidParameter { name: "blend_fraction", .. }));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn new(
        path: &Path,
        fraction: f64,
        resolution: f64,
        validity: &mut dyn StateValidityChecker,
    ) -> Result<Self, PlanError> {
        if !(0.0..=0.5).contains(&fraction) {
            return Err(PlanError::InvalidParameter {
                name: "blend_fraction",
                value: fraction,
                expected: "in [0, 0.5]",
            });
        }
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(PlanError::InvalidParameter {
                name: "resolution",
                value: resolution,
                expected: "finite and > 0",
            });
        }
        let waypoints = merged(path)?;
        let n = waypoints.len();
        let lengths: Vec<f64> = waypoints.segments().map(|(a, b)| l2(a, b)).collect();
        let mut corners = Vec::with_capacity(n.saturating_sub(2));
        let mut scratch = BlendScratch::new(waypoints.dof());
        for i in 1..n.saturating_sub(1) {
            let requested = fraction * lengths[i - 1].min(lengths[i]);
            let mut used = requested;
            let mut tries = 0;
            while used > 0.0 {
                scratch.set(&waypoints, i, used);
                if scratch.is_valid(resolution, validity) {
                    break;
                }
                tries += 1;
                used = if tries > SHRINK_STEPS {
                    0.0
                } else {
                    used / 2.0
                };
            }
            corners.push(CornerBlend { requested, used });
        }
        Ok(Self::build(waypoints, corners))
    }

    /// The same geometry with the blends at the given corners replaced by exact corners (no
    /// new states: the straight segments were checked by the planner).
    pub(crate) fn without_blends(&self, exact: &[bool]) -> Self {
        let corners = self
            .corners
            .iter()
            .zip(exact)
            .map(|(c, &e)| CornerBlend {
                requested: c.requested,
                used: if e { 0.0 } else { c.used },
            })
            .collect();
        Self::build(self.waypoints.clone(), corners)
    }

    fn build(waypoints: Path, corners: Vec<CornerBlend>) -> Self {
        let dof = waypoints.dof();
        let mut out = Self {
            dof,
            pieces: Vec::new(),
            coeffs: Vec::new(),
            corners,
            waypoints,
        };
        let mut scratch = BlendScratch::new(dof);
        let n = out.waypoints.len();
        let mut s = 0.0;
        for k in 0..n.saturating_sub(1) {
            let (a, b) = (out.wp(k), out.wp(k + 1));
            let len = l2(&a, &b);
            let d_in = if k > 0 { out.corners[k - 1].used } else { 0.0 };
            let d_out = if k + 2 < n { out.corners[k].used } else { 0.0 };
            let dir: Vec<f64> = a.iter().zip(&b).map(|(x, y)| (y - x) / len).collect();
            let start: Vec<f64> = a.iter().zip(&dir).map(|(x, u)| x + d_in * u).collect();
            let line_len = (len - d_in - d_out).max(0.0);
            let stop_at_start = k > 0 && d_in == 0.0;
            out.push_line(s, line_len, &start, &dir, stop_at_start);
            s += line_len;
            if d_out > 0.0 {
                scratch.set(&out.waypoints, k + 1, d_out);
                out.push_blend(s, 2.0 * d_out, &scratch.control, k);
                s += 2.0 * d_out;
            }
        }
        if out.pieces.is_empty() {
            // A single waypoint: a zero-length line so evaluation has a piece.
            let start = out.wp(0);
            out.push_line(0.0, 0.0, &start, &vec![0.0; dof], false);
        }
        out
    }

    fn wp(&self, i: usize) -> Vec<f64> {
        self.waypoints.waypoint(i).unwrap_or(&[]).to_vec()
    }

    fn push_line(&mut self, s0: f64, len: f64, start: &[f64], dir: &[f64], stop_at_start: bool) {
        self.pieces.push(Piece {
            s0,
            len,
            kind: PieceKind::Line { stop_at_start },
        });
        self.coeffs.extend_from_slice(start);
        self.coeffs.extend_from_slice(dir);
        self.coeffs
            .extend(std::iter::repeat_n(0.0, (COEFFS - 2) * self.dof));
    }

    fn push_blend(&mut self, s0: f64, len: f64, control: &[f64], corner: usize) {
        self.pieces.push(Piece {
            s0,
            len,
            kind: PieceKind::Blend { corner },
        });
        let base = self.coeffs.len();
        self.coeffs.resize(base + COEFFS * self.dof, 0.0);
        bezier_to_power(control, self.dof, len, &mut self.coeffs[base..]);
    }

    /// Number of joints.
    ///
    /// ```
    /// use reach_planning::{BlendedPath, Path};
    /// let p = BlendedPath::new(&Path::from_waypoints(&[[0.0, 1.0]])?, 0.5, 0.1, &mut |_: &[f64]| true)?;
    /// assert_eq!(p.dof(), 2);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Total length of the path parameter `s`.
    ///
    /// ```
    /// use reach_planning::{BlendedPath, Path};
    /// let path = Path::from_waypoints(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])?;
    /// let p = BlendedPath::new(&path, 0.0, 0.1, &mut |_: &[f64]| true)?;
    /// assert_eq!(p.length(), 2.0);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn length(&self) -> f64 {
        self.pieces.last().map_or(0.0, |p| p.s0 + p.len)
    }

    /// The blend kept at each interior waypoint (of the merged path).
    ///
    /// ```
    /// use reach_planning::{BlendedPath, Path};
    /// let path = Path::from_waypoints(&[[0.0], [1.0], [0.0]])?;
    /// let p = BlendedPath::new(&path, 0.25, 0.1, &mut |_: &[f64]| true)?;
    /// assert_eq!(p.corners().len(), 1);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn corners(&self) -> &[CornerBlend] {
        &self.corners
    }

    /// The waypoints blended through (the input path with collinear waypoints merged).
    ///
    /// ```
    /// use reach_planning::{BlendedPath, Path};
    /// let path = Path::from_waypoints(&[[0.0], [0.5], [1.0]])?;
    /// let p = BlendedPath::new(&path, 0.25, 0.1, &mut |_: &[f64]| true)?;
    /// assert_eq!(p.waypoints().len(), 2);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn waypoints(&self) -> &Path {
        &self.waypoints
    }

    pub(crate) fn pieces(&self) -> &[Piece] {
        &self.pieces
    }

    /// Index of the piece holding `s` (the later one at a junction).
    pub(crate) fn piece_at(&self, s: f64) -> usize {
        self.pieces.partition_point(|p| p.s0 <= s).saturating_sub(1)
    }

    /// As [`piece_at`](Self::piece_at), searching forward from `hint` (the answer for a
    /// smaller `s`, or anything past the end).
    pub(crate) fn piece_at_from(&self, s: f64, hint: &mut usize) -> usize {
        let n = self.pieces.len();
        if *hint >= n || self.pieces[*hint].s0 > s {
            *hint = self.piece_at(s);
        }
        while *hint + 1 < n && self.pieces[*hint + 1].s0 <= s {
            *hint += 1;
        }
        *hint
    }

    /// Position at path parameter `s` (clamped to [0, length]), into `q` (`dof` entries).
    ///
    /// ```
    /// use reach_planning::{BlendedPath, Path};
    /// let path = Path::from_waypoints(&[[0.0, 0.0], [2.0, 0.0]])?;
    /// let p = BlendedPath::new(&path, 0.5, 0.1, &mut |_: &[f64]| true)?;
    /// let mut q = [0.0; 2];
    /// p.position_into(0.5, &mut q);
    /// assert_eq!(q, [0.5, 0.0]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn position_into(&self, s: f64, q: &mut [f64]) {
        let p = self.piece_at(s);
        self.eval_piece(p, s, q, None);
    }

    /// Position and the first three derivatives with respect to `s` at `s`.
    ///
    /// ```
    /// use reach_planning::{BlendedPath, Path};
    /// let path = Path::from_waypoints(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])?;
    /// let p = BlendedPath::new(&path, 0.5, 0.1, &mut |_: &[f64]| true)?;
    /// let (mut q, mut d1, mut d2, mut d3) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
    /// p.derivatives_into(0.25, &mut q, &mut d1, &mut d2, &mut d3);
    /// assert_eq!(d1, [1.0, 0.0]); // on the first straight piece
    /// assert_eq!(d2, [0.0, 0.0]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn derivatives_into(
        &self,
        s: f64,
        q: &mut [f64],
        d1: &mut [f64],
        d2: &mut [f64],
        d3: &mut [f64],
    ) {
        let p = self.piece_at(s);
        self.eval_piece(p, s, q, Some((d1, d2, d3)));
    }

    /// Folds `f(acc, joint, q', q'', q''')` over the joints of piece `p` at `s` (clamped
    /// into the piece): the verification's check without writing the derivatives out.
    #[inline]
    pub(crate) fn fold_derivatives<A>(
        &self,
        p: usize,
        s: f64,
        init: A,
        mut f: impl FnMut(A, usize, f64, f64, f64) -> A,
    ) -> A {
        let Some(piece) = self.pieces.get(p) else {
            return init;
        };
        let dof = self.dof;
        let x = (s - piece.s0).clamp(0.0, piece.len);
        let c = &self.coeffs[p * COEFFS * dof..(p + 1) * COEFFS * dof];
        let (_, c) = c.split_at(dof);
        let (c1, c) = c.split_at(dof);
        let (c2, c) = c.split_at(dof);
        let (c3, c) = c.split_at(dof);
        let (c4, c5) = c.split_at(dof);
        let rows = c1.iter().zip(c2).zip(c3).zip(c4).zip(c5);
        let mut acc = init;
        for (j, ((((c1, c2), c3), c4), c5)) in rows.enumerate() {
            let d1 = c1 + x * (2.0 * c2 + x * (3.0 * c3 + x * (4.0 * c4 + x * 5.0 * c5)));
            let d2 = 2.0 * c2 + x * (6.0 * c3 + x * (12.0 * c4 + x * 20.0 * c5));
            let d3 = 6.0 * c3 + x * (24.0 * c4 + x * 60.0 * c5);
            acc = f(acc, j, d1, d2, d3);
        }
        acc
    }

    /// The first three derivatives of piece `p` at `s` (clamped into the piece), without
    /// the position: what the verification needs.
    pub(crate) fn derivatives_of_piece(
        &self,
        p: usize,
        s: f64,
        d1: &mut [f64],
        d2: &mut [f64],
        d3: &mut [f64],
    ) {
        let Some(piece) = self.pieces.get(p) else {
            return;
        };
        let dof = self.dof;
        let x = (s - piece.s0).clamp(0.0, piece.len);
        let c = &self.coeffs[p * COEFFS * dof..(p + 1) * COEFFS * dof];
        let (_, c) = c.split_at(dof);
        let (c1, c) = c.split_at(dof);
        let (c2, c) = c.split_at(dof);
        let (c3, c) = c.split_at(dof);
        let (c4, c5) = c.split_at(dof);
        let rows = c1.iter().zip(c2).zip(c3).zip(c4).zip(c5);
        for (((((c1, c2), c3), c4), c5), ((d1, d2), d3)) in
            rows.zip(d1.iter_mut().zip(d2.iter_mut()).zip(d3.iter_mut()))
        {
            *d1 = c1 + x * (2.0 * c2 + x * (3.0 * c3 + x * (4.0 * c4 + x * 5.0 * c5)));
            *d2 = 2.0 * c2 + x * (6.0 * c3 + x * (12.0 * c4 + x * 20.0 * c5));
            *d3 = 6.0 * c3 + x * (24.0 * c4 + x * 60.0 * c5);
        }
    }

    /// Evaluates piece `p` at `s` (clamped into the piece) by Horner's rule.
    pub(crate) fn eval_piece(
        &self,
        p: usize,
        s: f64,
        q: &mut [f64],
        derivs: Option<(&mut [f64], &mut [f64], &mut [f64])>,
    ) {
        let Some(piece) = self.pieces.get(p) else {
            return;
        };
        let x = (s - piece.s0).clamp(0.0, piece.len);
        let c = &self.coeffs[p * COEFFS * self.dof..(p + 1) * COEFFS * self.dof];
        let dof = self.dof;
        let at = |k: usize, j: usize| c[k * dof + j];
        let horner = |j: usize| {
            let mut v = at(5, j);
            for k in (0..5).rev() {
                v = v * x + at(k, j);
            }
            v
        };
        for (j, qj) in q.iter_mut().enumerate().take(dof) {
            *qj = horner(j);
        }
        let Some((d1, d2, d3)) = derivs else {
            return;
        };
        for j in 0..dof.min(d1.len()).min(d2.len()).min(d3.len()) {
            let (c1, c2, c3, c4, c5) = (at(1, j), at(2, j), at(3, j), at(4, j), at(5, j));
            d1[j] = c1 + x * (2.0 * c2 + x * (3.0 * c3 + x * (4.0 * c4 + x * 5.0 * c5)));
            d2[j] = 2.0 * c2 + x * (6.0 * c3 + x * (12.0 * c4 + x * 20.0 * c5));
            d3[j] = 6.0 * c3 + x * (24.0 * c4 + x * 60.0 * c5);
        }
    }
}

/// The path with repeated and collinear waypoints merged, checked non-empty.
fn merged(path: &Path) -> Result<Path, PlanError> {
    if path.is_empty() {
        return Err(PlanError::WrongLength {
            what: "path",
            expected: 1,
            got: 0,
        });
    }
    let mut waypoints = path.clone();
    waypoints.remove_collinear(1e-12);
    Ok(waypoints)
}

/// The six Bezier control points of one blend, and a state buffer for checking it.
struct BlendScratch {
    dof: usize,
    control: Vec<f64>,
    coeffs: Vec<f64>,
    q: Vec<f64>,
}

impl BlendScratch {
    fn new(dof: usize) -> Self {
        Self {
            dof,
            control: vec![0.0; COEFFS * dof],
            coeffs: vec![0.0; COEFFS * dof],
            q: vec![0.0; dof],
        }
    }

    /// Control points of the blend of distance `d` at waypoint `i`: equally spaced (0.4 d
    /// apart) along the incoming and the outgoing segment, so the curve leaves and joins
    /// them with the same tangent and zero curvature.
    fn set(&mut self, waypoints: &Path, i: usize, d: f64) {
        let (Some(prev), Some(w), Some(next)) = (
            waypoints.waypoint(i - 1),
            waypoints.waypoint(i),
            waypoints.waypoint(i + 1),
        ) else {
            return;
        };
        let (len_in, len_out) = (l2(prev, w), l2(w, next));
        const OFFSETS: [f64; COEFFS] = [-1.0, -0.6, -0.2, 0.2, 0.6, 1.0];
        for (k, &o) in OFFSETS.iter().enumerate() {
            for j in 0..self.dof {
                let dir = if o < 0.0 {
                    (w[j] - prev[j]) / len_in
                } else {
                    (next[j] - w[j]) / len_out
                };
                self.control[k * self.dof + j] = w[j] + o * d * dir;
            }
        }
        bezier_to_power(&self.control, self.dof, 1.0, &mut self.coeffs);
    }

    /// Checks the blend at states at most `resolution` apart: `|dB/dtau| <= 2 d` (the
    /// control polygon's legs are 0.4 d, times the degree 5), so `ceil(2 d / resolution)`
    /// steps in `tau` suffice.
    fn is_valid(&mut self, resolution: f64, validity: &mut dyn StateValidityChecker) -> bool {
        let span = l2(
            &self.control[..self.dof],
            &self.control[self.dof..2 * self.dof],
        ) * 5.0;
        let steps = ((span / resolution).ceil() as usize).clamp(1, 1 << 20);
        let dof = self.dof;
        BisectionOrder::new(steps).all(|k| {
            let tau = k as f64 / steps as f64;
            for j in 0..dof {
                let mut v = self.coeffs[5 * dof + j];
                for c in (0..5).rev() {
                    v = v * tau + self.coeffs[c * dof + j];
                }
                self.q[j] = v;
            }
            validity.is_valid(&self.q)
        })
    }
}

/// Power-basis coefficients of the quintic Bezier with `control` points, in the variable
/// `sigma = tau * len` (so `c_k / len^k`).
fn bezier_to_power(control: &[f64], dof: usize, len: f64, out: &mut [f64]) {
    const BINOM: [[f64; COEFFS]; COEFFS] = [
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 2.0, 1.0, 0.0, 0.0, 0.0],
        [1.0, 3.0, 3.0, 1.0, 0.0, 0.0],
        [1.0, 4.0, 6.0, 4.0, 1.0, 0.0],
        [1.0, 5.0, 10.0, 10.0, 5.0, 1.0],
    ];
    let mut scale = 1.0;
    for k in 0..COEFFS {
        for j in 0..dof {
            let mut sum = 0.0;
            for i in 0..=k {
                let sign = if (k - i) % 2 == 0 { 1.0 } else { -1.0 };
                sum += sign * BINOM[k][i] * control[i * dof + j];
            }
            out[k * dof + j] = BINOM[5][k] * sum / scale;
        }
        scale *= len;
    }
}
