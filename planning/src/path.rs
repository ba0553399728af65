//! Joint-space paths: waypoints joined by straight segments.

use crate::space::{check_finite, l2, lerp_into};
use crate::{JointSpace, PlanError};

/// A sequence of joint states (waypoints) joined by straight joint-space segments, stored
/// flat (`dof` numbers per waypoint) like the planners' trees.
///
/// ```
/// use reach_planning::Path;
///
/// let path = Path::from_waypoints(&[[0.0, 0.0], [3.0, 4.0], [3.0, 5.0]])?;
/// assert_eq!(path.len(), 3);
/// assert_eq!(path.last(), Some(&[3.0, 5.0][..]));
/// assert_eq!(path.length(), 6.0);
/// # Ok::<(), reach_planning::PlanError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    dof: usize,
    states: Vec<f64>,
}

impl Path {
    /// An empty path of `dof`-joint states (`dof` of 0 is accepted but holds nothing).
    ///
    /// ```
    /// let path = reach_planning::Path::new(7);
    /// assert!(path.is_empty());
    /// assert_eq!(path.dof(), 7);
    /// ```
    pub fn new(dof: usize) -> Self {
        Self {
            dof,
            states: Vec::new(),
        }
    }

    /// A path from waypoints of equal length.
    ///
    /// # Errors
    /// [`PlanError::WrongLength`] if the waypoints differ in length or there are none,
    /// [`PlanError::NonFinite`] for a NaN or infinite entry.
    ///
    /// ```
    /// use reach_planning::{Path, PlanError};
    /// let err = Path::from_waypoints(&[vec![0.0, 1.0], vec![2.0]]).unwrap_err();
    /// assert!(matches!(err, PlanError::WrongLength { expected: 2, got: 1, .. }));
    /// ```
    pub fn from_waypoints<W: AsRef<[f64]>>(waypoints: &[W]) -> Result<Self, PlanError> {
        let Some(first) = waypoints.first() else {
            return Err(PlanError::WrongLength {
                what: "waypoints",
                expected: 1,
                got: 0,
            });
        };
        let mut path = Self::new(first.as_ref().len());
        for w in waypoints {
            path.push(w.as_ref())?;
        }
        Ok(path)
    }

    /// A path from `dof`-strided flat storage.
    ///
    /// # Errors
    /// [`PlanError::WrongLength`] if `dof` is 0 or does not divide the length,
    /// [`PlanError::NonFinite`] for a NaN or infinite entry.
    ///
    /// ```
    /// let path = reach_planning::Path::from_flat(2, vec![0.0, 0.0, 1.0, 1.0])?;
    /// assert_eq!(path.waypoint(1), Some(&[1.0, 1.0][..]));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn from_flat(dof: usize, states: Vec<f64>) -> Result<Self, PlanError> {
        if dof == 0 || !states.len().is_multiple_of(dof) {
            let got = if dof == 0 { 0 } else { states.len() % dof };
            return Err(PlanError::WrongLength {
                what: "flat path",
                expected: dof.max(1),
                got,
            });
        }
        check_finite("flat path", &states)?;
        Ok(Self { dof, states })
    }

    /// Appends a waypoint.
    ///
    /// # Errors
    /// [`PlanError::WrongLength`] or [`PlanError::NonFinite`].
    ///
    /// ```
    /// let mut path = reach_planning::Path::new(2);
    /// path.push(&[1.0, 2.0])?;
    /// assert!(path.push(&[1.0]).is_err());
    /// assert_eq!(path.len(), 1);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn push(&mut self, q: &[f64]) -> Result<(), PlanError> {
        crate::space::check_len("waypoint", self.dof, q.len())?;
        check_finite("waypoint", q)?;
        self.states.extend_from_slice(q);
        Ok(())
    }

    /// Appends a waypoint known to have `dof` finite entries (planner internals).
    pub(crate) fn push_unchecked(&mut self, q: &[f64]) {
        self.states.extend_from_slice(q);
    }

    /// Number of joints per waypoint.
    ///
    /// ```
    /// assert_eq!(reach_planning::Path::new(3).dof(), 3);
    /// ```
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Number of waypoints.
    ///
    /// ```
    /// let path = reach_planning::Path::from_waypoints(&[[0.0], [1.0]])?;
    /// assert_eq!(path.len(), 2);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn len(&self) -> usize {
        self.states.len().checked_div(self.dof).unwrap_or(0)
    }

    /// Whether the path has no waypoint.
    ///
    /// ```
    /// assert!(reach_planning::Path::new(1).is_empty());
    /// ```
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Waypoint `i`, if there is one.
    ///
    /// ```
    /// let path = reach_planning::Path::from_waypoints(&[[0.0], [1.0]])?;
    /// assert_eq!(path.waypoint(1), Some(&[1.0][..]));
    /// assert_eq!(path.waypoint(2), None);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn waypoint(&self, i: usize) -> Option<&[f64]> {
        let start = i.checked_mul(self.dof)?;
        self.states.get(start..start.checked_add(self.dof)?)
    }

    /// The first waypoint.
    ///
    /// ```
    /// let path = reach_planning::Path::from_waypoints(&[[0.0], [1.0]])?;
    /// assert_eq!(path.first(), Some(&[0.0][..]));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn first(&self) -> Option<&[f64]> {
        self.waypoint(0)
    }

    /// The last waypoint.
    ///
    /// ```
    /// let path = reach_planning::Path::from_waypoints(&[[0.0], [1.0]])?;
    /// assert_eq!(path.last(), Some(&[1.0][..]));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn last(&self) -> Option<&[f64]> {
        self.len().checked_sub(1).and_then(|i| self.waypoint(i))
    }

    /// The waypoints in order.
    ///
    /// ```
    /// let path = reach_planning::Path::from_waypoints(&[[0.0, 1.0], [2.0, 3.0]])?;
    /// let firsts: Vec<f64> = path.waypoints().map(|w| w[0]).collect();
    /// assert_eq!(firsts, [0.0, 2.0]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn waypoints(&self) -> std::slice::ChunksExact<'_, f64> {
        self.states.chunks_exact(self.dof.max(1))
    }

    /// The flat storage (`dof` numbers per waypoint).
    ///
    /// ```
    /// let path = reach_planning::Path::from_waypoints(&[[0.0, 1.0], [2.0, 3.0]])?;
    /// assert_eq!(path.as_flat(), &[0.0, 1.0, 2.0, 3.0]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn as_flat(&self) -> &[f64] {
        &self.states
    }

    /// The waypoints as separate vectors.
    ///
    /// ```
    /// let path = reach_planning::Path::from_waypoints(&[[0.0], [1.0]])?;
    /// assert_eq!(path.to_waypoints(), vec![vec![0.0], vec![1.0]]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn to_waypoints(&self) -> Vec<Vec<f64>> {
        self.waypoints().map(<[f64]>::to_vec).collect()
    }

    /// Mutable flat storage for in-place tools of this crate.
    pub(crate) fn flat_mut(&mut self) -> &mut Vec<f64> {
        &mut self.states
    }

    /// Total length in joint units (plain Euclidean norm of each segment).
    ///
    /// ```
    /// let path = reach_planning::Path::from_waypoints(&[[0.0, 0.0], [0.0, 2.0], [1.0, 2.0]])?;
    /// assert_eq!(path.length(), 3.0);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn length(&self) -> f64 {
        self.segments().map(|(a, b)| l2(a, b)).sum()
    }

    /// Total length in the space's weighted metric.
    ///
    /// ```
    /// use reach_planning::{JointSpace, Path};
    /// let space = JointSpace::new(vec![-5.0; 2], vec![5.0; 2])?.with_weights(vec![2.0, 1.0])?;
    /// let path = Path::from_waypoints(&[[0.0, 0.0], [1.0, 0.0]])?;
    /// assert_eq!(path.weighted_length(&space), 2.0);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn weighted_length(&self, space: &JointSpace) -> f64 {
        self.segments().map(|(a, b)| space.distance(a, b)).sum()
    }

    /// Consecutive waypoint pairs.
    ///
    /// ```
    /// let path = reach_planning::Path::from_waypoints(&[[0.0], [1.0], [3.0]])?;
    /// let steps: Vec<f64> = path.segments().map(|(a, b)| b[0] - a[0]).collect();
    /// assert_eq!(steps, [1.0, 2.0]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn segments(&self) -> impl Iterator<Item = (&[f64], &[f64])> + '_ {
        self.waypoints().zip(self.waypoints().skip(1))
    }

    /// Checks that every waypoint fits `space` (length, finite, inside the bounds).
    ///
    /// # Errors
    /// The first [`JointSpace::check_state`] error, named `"waypoint"`.
    ///
    /// ```
    /// use reach_planning::{JointSpace, Path};
    /// let space = JointSpace::new(vec![0.0], vec![1.0])?;
    /// assert!(Path::from_waypoints(&[[0.0], [1.0]])?.check_in(&space).is_ok());
    /// assert!(Path::from_waypoints(&[[0.0], [2.0]])?.check_in(&space).is_err());
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn check_in(&self, space: &JointSpace) -> Result<(), PlanError> {
        crate::space::check_len("waypoint", space.dof(), self.dof)?;
        self.waypoints()
            .try_for_each(|w| space.check_state("waypoint", w))
    }

    /// The same path with extra waypoints so that consecutive ones are at most
    /// `resolution` apart (plain Euclidean norm); the original waypoints are kept.
    ///
    /// # Errors
    /// [`PlanError::InvalidParameter`] unless `resolution` is finite and positive.
    ///
    /// ```
    /// let path = reach_planning::Path::from_waypoints(&[[0.0], [1.0]])?;
    /// let fine = path.resample(0.3)?;
    /// assert_eq!(fine.len(), 5); // 0, 0.25, 0.5, 0.75, 1
    /// assert_eq!(fine.waypoint(1), Some(&[0.25][..]));
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn resample(&self, resolution: f64) -> Result<Self, PlanError> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(PlanError::InvalidParameter {
                name: "resolution",
                value: resolution,
                expected: "finite and > 0",
            });
        }
        let mut out = Self::new(self.dof);
        let mut buf = vec![0.0; self.dof];
        if let Some(first) = self.first() {
            out.push_unchecked(first);
        }
        for (a, b) in self.segments() {
            let n = (l2(a, b) / resolution).ceil().max(1.0) as usize;
            for k in 1..n {
                lerp_into(a, b, k as f64 / n as f64, &mut buf);
                out.push_unchecked(&buf);
            }
            out.push_unchecked(b);
        }
        Ok(out)
    }

    /// Removes waypoints that add nothing: repeats of the previous waypoint and waypoints
    /// within `tolerance` (joint units) of the straight segment joining their neighbours.
    /// Returns how many were removed. The end points always stay.
    ///
    /// No validity check is made: the new segments lie within `tolerance` of the old path,
    /// so with a tolerance near zero they cover no new states.
    ///
    /// ```
    /// let mut path = reach_planning::Path::from_waypoints(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [2.0, 3.0]])?;
    /// assert_eq!(path.remove_collinear(1e-9), 1);
    /// assert_eq!(path.to_waypoints(), vec![vec![0.0, 0.0], vec![2.0, 2.0], vec![2.0, 3.0]]);
    /// # Ok::<(), reach_planning::PlanError>(())
    /// ```
    pub fn remove_collinear(&mut self, tolerance: f64) -> usize {
        let (dof, n) = (self.dof, self.len());
        if n < 2 {
            return 0;
        }
        // `kept` is the number of waypoints already compacted to the front.
        let mut kept = 1;
        for i in 1..n {
            let is_last = i + 1 == n;
            let prev = &self.states[(kept - 1) * dof..kept * dof];
            let cur = &self.states[i * dof..(i + 1) * dof];
            let drop = if is_last {
                false
            } else {
                let next = &self.states[(i + 1) * dof..(i + 2) * dof];
                l2(prev, cur) <= tolerance || distance_to_segment(cur, prev, next) <= tolerance
            };
            if !drop {
                self.states.copy_within(i * dof..(i + 1) * dof, kept * dof);
                kept += 1;
            }
        }
        // A last waypoint within `tolerance` of the one before it would leave a (nearly)
        // zero-length segment: drop the earlier one, so the end point stays exact.
        if kept >= 2 && l2(self.state(kept - 2), self.state(kept - 1)) <= tolerance {
            self.states
                .copy_within((kept - 1) * dof..kept * dof, (kept - 2) * dof);
            kept -= 1;
        }
        self.states.truncate(kept * dof);
        n - kept
    }

    fn state(&self, i: usize) -> &[f64] {
        &self.states[i * self.dof..(i + 1) * self.dof]
    }
}

/// Euclidean distance from `p` to the segment `a`-`b`.
pub(crate) fn distance_to_segment(p: &[f64], a: &[f64], b: &[f64]) -> f64 {
    let (mut ab_ab, mut ap_ab) = (0.0, 0.0);
    for ((&p, &a), &b) in p.iter().zip(a).zip(b) {
        ab_ab += (b - a) * (b - a);
        ap_ab += (p - a) * (b - a);
    }
    let t = if ab_ab > 0.0 {
        (ap_ab / ab_ab).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.iter()
        .zip(a)
        .zip(b)
        .map(|((&p, &a), &b)| {
            let d = p - ((1.0 - t) * a + t * b);
            d * d
        })
        .sum::<f64>()
        .sqrt()
}
