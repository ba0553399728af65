//! Tracking the turntable's blocks: the seed's Eq. 22 fitted to detections over time.
//!
//! Every block riding the turntable follows
//!
//! ```text
//! x = c_x + r cos(a + w t),   y = c_y + r sin(a + w t),   z = z_0,   phi = phi_0 + w t
//! ```
//!
//! with the disc's centre `c` and rate `w` shared by all blocks and a radius `r`, phase `a`
//! and face yaw `phi_0` of its own. [`TurntableTracker`] keeps each block's sightings
//! (time, x, y, face yaw) and fits all the unknowns at once by robust least squares
//! (Gauss-Newton with Huber weights, gross outliers dropped), so blocks seen from far away,
//! from different poses, at different times, all sharpen the one shared motion. Times are
//! taken relative to the observations' mean time, where phase and rate are uncorrelated.
//!
//! A block that is no longer where Eq. 22 puts it (knocked, or put back by a failed grasp)
//! shows as a run of large residuals: its older sightings are dropped and its track starts
//! again. A block that should be in view but is not seen for a while (taken by the other
//! robot, knocked off) is forgotten.
//!
//! ```
//! use nalgebra::{UnitQuaternion, Vector2, Vector3};
//! use reach_stacking::strategy::tracking::{TrackOptions, TurntableTracker};
//! let mut tracker = TurntableTracker::new(TrackOptions::default());
//! // Two blocks on a disc turning at 0.05 rad/s about (0.1, 0.2), seen for 4 s.
//! for k in 0..40 {
//!     let t = 0.1 * k as f64;
//!     for (id, r, a) in [(8, 0.24, 1.0), (9, 0.22, 2.0)] {
//!         let angle = a + 0.05 * t;
//!         let p = Vector3::new(0.1 + r * angle.cos(), 0.2 + r * angle.sin(), 0.2254);
//!         tracker.observe(t, id, &p, &UnitQuaternion::from_euler_angles(0.0, 0.0, angle));
//!     }
//! }
//! let fit = tracker.fit().unwrap();
//! assert!((fit.centre - Vector2::new(0.1, 0.2)).norm() < 1e-6);
//! assert!((fit.rate - 0.05).abs() < 1e-8);
//! let later = tracker.predict(9, 14.0).unwrap();
//! let angle: f64 = 2.0 + 0.05 * 14.0;
//! assert!((later.position.xy() - Vector2::new(0.1 + 0.22 * angle.cos(), 0.2 + 0.22 * angle.sin())).norm() < 1e-6);
//! ```

use crate::strategy::perception::face_yaw;
use crate::strategy::vision::mean_face_yaw;
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector2, Vector3};
use std::f64::consts::FRAC_PI_2;

/// Sightings of a block before the slope of its angle starts a fit's rate.
const MIN_SLOPE_SIGHTINGS: usize = 10;

/// Time a block must have been seen over before the slope of its angle starts a fit's
/// rate (s).
const MIN_SLOPE_SPAN: f64 = 0.8;

/// Settings of the tracker.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackOptions {
    /// The centre as measured before the match, and how far off it may be (m): a weak
    /// prior that keeps the fit posed while only one block has been seen.
    pub centre_prior: Option<(Vector2<f64>, f64)>,
    /// The rate as measured in the lab, and how far off it may be (rad/s).
    pub rate_prior: Option<(f64, f64)>,
    /// Height of the blocks' centres (the resting height on the disc).
    pub rest_z: f64,
    /// The sightings' error the priors are weighed against (m): a prior of spread `sigma`
    /// counts as much as `(measurement_sigma / sigma)^2` sightings' worth, so a few seconds
    /// of sightings outweigh a wrong prior.
    pub measurement_sigma: f64,
    /// Residual (m) beyond which a sighting's weight falls off (Huber's threshold).
    pub robust_scale: f64,
    /// Residual (m) beyond which a sighting is left out of the fit.
    pub outlier: f64,
    /// Sightings in a row this far (m) from the fit mean the block was moved.
    pub jump: f64,
    /// How many sightings in a row, that far off, mean it.
    pub jump_count: usize,
    /// Most sightings kept per block (the oldest go first).
    pub max_sightings: usize,
    /// Gauss-Newton iterations of one fit.
    pub iterations: usize,
    /// Frames in a row in which a block predicted well in view was not seen before it is
    /// forgotten.
    pub max_misses: usize,
}

impl Default for TrackOptions {
    fn default() -> Self {
        TrackOptions {
            centre_prior: None,
            rate_prior: None,
            rest_z: 0.2254,
            measurement_sigma: 0.003,
            robust_scale: 0.006,
            outlier: 0.03,
            jump: 0.02,
            jump_count: 3,
            max_sightings: 300,
            iterations: 12,
            max_misses: 12,
        }
    }
}

/// One sighting of a block on the turntable.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Sight {
    time: f64,
    position: Vector2<f64>,
    /// Face yaw, in [0, pi/2).
    yaw: f64,
}

#[derive(Clone, Debug, PartialEq)]
struct Track {
    id: usize,
    sights: Vec<Sight>,
    radius: f64,
    /// Angle about the centre at the reference time.
    phase: f64,
    /// Face yaw at the reference time.
    yaw: f64,
    misses: usize,
}

/// One tracked block's part of the fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockTrack {
    /// The block's tag.
    pub id: usize,
    /// Its distance from the centre (m).
    pub radius: f64,
    /// Its angle about the centre at the fit's reference time (rad).
    pub phase: f64,
    /// Its face yaw at the reference time, in [0, pi/2) (rad).
    pub yaw: f64,
    /// Sightings it was fitted to.
    pub sightings: usize,
    /// Time from its first sighting to its last (s).
    pub span: f64,
    /// Match time of its last sighting (s).
    pub last_seen: f64,
}

/// The fitted motion of the turntable and its blocks.
#[derive(Clone, Debug, PartialEq)]
pub struct TurntableFit {
    /// The disc's centre (x, y).
    pub centre: Vector2<f64>,
    /// Its rate about +z (rad/s).
    pub rate: f64,
    /// The time the phases refer to (s).
    pub reference_time: f64,
    /// Root mean square of the fit's position residuals (m), outliers aside.
    pub rms: f64,
    /// Each block.
    pub blocks: Vec<BlockTrack>,
}

/// Where Eq. 22 puts a block at a time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prediction {
    /// Its centre.
    pub position: Vector3<f64>,
    /// Its velocity (m/s).
    pub velocity: Vector3<f64>,
    /// Its face yaw, in [0, pi/2).
    pub yaw: f64,
}

/// Why no fit could be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrackError {
    /// Not enough sightings for the unknowns.
    #[error("{sightings} sightings are too few to fit the turntable")]
    TooFew {
        /// Sightings held.
        sightings: usize,
    },
    /// The normal equations were singular (every sighting in one place, say).
    #[error("the turntable fit is singular")]
    Singular,
}

/// Sightings of the turntable's blocks over time and the fit of Eq. 22 to them.
#[derive(Clone, Debug, PartialEq)]
pub struct TurntableTracker {
    options: TrackOptions,
    tracks: Vec<Track>,
    fit: Option<TurntableFit>,
    /// The best-posed fit so far of the disc's centre and rate, from its sightings alone
    /// (no prior), and its information: a prior for later fits, once the blocks that
    /// posed it are gone (picked up), so a fit of one block on a short arc stays on it.
    anchor: Option<Anchor>,
}

/// What an earlier fit learnt of the centre (x, y) and rate, and how well.
#[derive(Clone, Debug, PartialEq)]
struct Anchor {
    estimate: nalgebra::Vector3<f64>,
    information: nalgebra::Matrix3<f64>,
}

impl TurntableTracker {
    /// An empty tracker.
    pub fn new(options: TrackOptions) -> Self {
        TurntableTracker {
            options,
            tracks: Vec::new(),
            fit: None,
            anchor: None,
        }
    }

    /// The settings.
    pub fn options(&self) -> &TrackOptions {
        &self.options
    }

    /// Adds a sighting of block `id` at match time `time`, at `position` (world) with
    /// `rotation` (only its face yaw is used).
    pub fn observe(
        &mut self,
        time: f64,
        id: usize,
        position: &Vector3<f64>,
        rotation: &UnitQuaternion<f64>,
    ) {
        if !(time.is_finite() && position.iter().all(|v| v.is_finite())) {
            return;
        }
        let sight = Sight {
            time,
            position: position.xy(),
            yaw: face_yaw(rotation),
        };
        let max = self.options.max_sightings.max(1);
        match self.tracks.iter_mut().find(|t| t.id == id) {
            Some(track) => {
                if track.sights.len() >= max {
                    track.sights.remove(0);
                }
                track.sights.push(sight);
                track.misses = 0;
            }
            None => self.tracks.push(Track {
                id,
                sights: vec![sight],
                radius: 0.0,
                phase: 0.0,
                yaw: sight.yaw,
                misses: 0,
            }),
        }
    }

    /// Counts a frame in which block `id` should have been seen and was not; after the
    /// options' number of such frames in a row it is forgotten. Returns whether it was.
    pub fn missed(&mut self, id: usize) -> bool {
        let Some(track) = self.tracks.iter_mut().find(|t| t.id == id) else {
            return false;
        };
        track.misses += 1;
        if track.misses >= self.options.max_misses {
            self.remove(id);
            return true;
        }
        false
    }

    /// Forgets block `id` (picked up, or gone).
    pub fn remove(&mut self, id: usize) {
        self.tracks.retain(|t| t.id != id);
        if let Some(fit) = &mut self.fit {
            fit.blocks.retain(|b| b.id != id);
        }
    }

    /// The blocks tracked, by tag.
    pub fn ids(&self) -> Vec<usize> {
        self.tracks.iter().map(|t| t.id).collect()
    }

    /// Sightings held of block `id`.
    pub fn sightings(&self, id: usize) -> usize {
        self.tracks
            .iter()
            .find(|t| t.id == id)
            .map_or(0, |t| t.sights.len())
    }

    /// The last fit, if any.
    pub fn last_fit(&self) -> Option<&TurntableFit> {
        self.fit.as_ref()
    }

    /// Fits Eq. 22 to every sighting held (restarting the track of a block that was moved)
    /// and keeps the result for [`predict`](Self::predict).
    ///
    /// # Errors
    /// [`TrackError`] when there are too few sightings or they pin nothing down; the last
    /// fit is kept.
    pub fn fit(&mut self) -> Result<&TurntableFit, TrackError> {
        let mut fit = self.solve()?;
        if self.restart_moved(&fit) {
            fit = self.solve()?;
        }
        Ok(self.fit.insert(fit))
    }

    /// Where Eq. 22 puts block `id` at match time `time`, by the last fit.
    pub fn predict(&self, id: usize, time: f64) -> Option<Prediction> {
        let fit = self.fit.as_ref()?;
        let b = fit.blocks.iter().find(|b| b.id == id)?;
        let tau = time - fit.reference_time;
        let angle = b.phase + fit.rate * tau;
        let (s, c) = angle.sin_cos();
        Some(Prediction {
            position: Vector3::new(
                fit.centre.x + b.radius * c,
                fit.centre.y + b.radius * s,
                self.options.rest_z,
            ),
            velocity: Vector3::new(-s, c, 0.0) * (b.radius * fit.rate),
            yaw: (b.yaw + fit.rate * tau).rem_euclid(FRAC_PI_2),
        })
    }

    /// One robust fit of every track.
    fn solve(&mut self) -> Result<TurntableFit, TrackError> {
        let count: usize = self.tracks.iter().map(|t| t.sights.len()).sum();
        let priors = usize::from(self.options.centre_prior.is_some()) * 2
            + usize::from(self.options.rate_prior.is_some());
        let unknowns = 3 + 2 * self.tracks.len();
        if self.tracks.is_empty() || 2 * count + priors < unknowns + 1 {
            return Err(TrackError::TooFew { sightings: count });
        }
        let reference_time = self.mean_time();
        let (mut centre, mut rate) = self.initial(reference_time);
        self.init_tracks(&centre, rate, reference_time);
        let mut scale = f64::INFINITY;
        for iteration in 0..self.options.iterations {
            // Gross outliers are left out once the first steps have settled the fit.
            if iteration >= 3 {
                scale = self.options.outlier;
            }
            let step = self.gauss_newton_step(&centre, rate, reference_time, scale)?;
            centre += Vector2::new(step[0], step[1]);
            rate += step[2];
            for (i, track) in self.tracks.iter_mut().enumerate() {
                track.radius += step[3 + 2 * i];
                track.phase += step[4 + 2 * i];
            }
            if step.norm() < 1e-10 {
                break;
            }
        }
        self.fit_yaws(rate, reference_time);
        self.update_anchor(&centre, rate, reference_time, scale);
        Ok(self.summary(centre, rate, reference_time))
    }

    fn mean_time(&self) -> f64 {
        let (sum, n) = self
            .tracks
            .iter()
            .flat_map(|t| &t.sights)
            .fold((0.0, 0usize), |(s, n), x| (s + x.time, n + 1));
        sum / n.max(1) as f64
    }

    /// The starting centre and rate: the last fit's; else the centre prior (or a circle
    /// through all sightings) and the median slope of the blocks' angles about it, seen
    /// long enough (the rate prior only when no block has been: a prior may have the
    /// sign wrong).
    fn initial(&self, t_ref: f64) -> (Vector2<f64>, f64) {
        let all: Vec<Vector2<f64>> = self
            .tracks
            .iter()
            .flat_map(|t| t.sights.iter().map(|s| s.position))
            .collect();
        let centre = match (&self.fit, self.options.centre_prior) {
            (Some(fit), _) => fit.centre,
            (None, Some((c, _))) => c,
            (None, None) => circle_centre(&all).unwrap_or_else(|| mean(&all)),
        };
        let rate = match (&self.fit, self.options.rate_prior) {
            (Some(fit), _) => fit.rate,
            (None, prior) => self
                .median_slope(&centre, t_ref)
                .or(prior.map(|(w, _)| w))
                .unwrap_or(0.0),
        };
        (centre, rate)
    }

    /// The median over blocks seen long enough of the slope of their unwrapped angle about
    /// `centre`; `None` without such a block.
    fn median_slope(&self, centre: &Vector2<f64>, t_ref: f64) -> Option<f64> {
        let mut slopes: Vec<f64> = self
            .tracks
            .iter()
            .filter(|t| {
                let span = t.sights.last().map_or(0.0, |s| s.time)
                    - t.sights.first().map_or(0.0, |s| s.time);
                t.sights.len() >= MIN_SLOPE_SIGHTINGS && span >= MIN_SLOPE_SPAN
            })
            .filter_map(|t| {
                let angles = unwrapped_angles(&t.sights, centre);
                let times: Vec<f64> = t.sights.iter().map(|s| s.time - t_ref).collect();
                line_slope(&times, &angles)
            })
            .collect();
        if slopes.is_empty() {
            return None;
        }
        slopes.sort_by(f64::total_cmp);
        Some(slopes[slopes.len() / 2])
    }

    /// Each track's radius and phase from its sightings about `centre` at `rate`.
    fn init_tracks(&mut self, centre: &Vector2<f64>, rate: f64, t_ref: f64) {
        for track in &mut self.tracks {
            let (mut c, mut s, mut r) = (0.0, 0.0, 0.0);
            for sight in &track.sights {
                let d = sight.position - centre;
                let back = d.y.atan2(d.x) - rate * (sight.time - t_ref);
                c += back.cos();
                s += back.sin();
                r += d.norm();
            }
            track.radius = r / track.sights.len() as f64;
            track.phase = s.atan2(c);
        }
    }

    /// One Gauss-Newton step with Huber weights; sightings further than `outlier` from the
    /// model are left out. The unknowns: centre x, y, rate, then each track's radius and
    /// phase.
    fn gauss_newton_step(
        &self,
        centre: &Vector2<f64>,
        rate: f64,
        t_ref: f64,
        outlier: f64,
    ) -> Result<DVector<f64>, TrackError> {
        let (mut h, mut g) = self.normal_equations(centre, rate, t_ref, outlier);
        let n = h.nrows();
        self.add_priors(&mut h, &mut g, centre, rate);
        // A touch of damping keeps a barely posed fit (one block, a short arc) stable.
        for k in 0..n {
            h[(k, k)] += 1e-9 + 1e-6 * h[(k, k)];
        }
        let step = h.cholesky().ok_or(TrackError::Singular)?.solve(&(-g));
        if step.iter().all(|v| v.is_finite()) {
            Ok(step)
        } else {
            Err(TrackError::Singular)
        }
    }

    /// Keeps the fit's centre and rate as the anchor if its sightings alone pin the rate
    /// down better than the anchor's did.
    fn update_anchor(&mut self, centre: &Vector2<f64>, rate: f64, t_ref: f64, outlier: f64) {
        let (h, _) = self.normal_equations(centre, rate, t_ref, outlier);
        let Some(inverse) = h.cholesky().map(|c| c.inverse()) else {
            return;
        };
        let covariance = inverse.fixed_view::<3, 3>(0, 0).into_owned();
        let Some(information) = covariance.try_inverse() else {
            return;
        };
        let better = self
            .anchor
            .as_ref()
            .is_none_or(|a| information[(2, 2)] > a.information[(2, 2)]);
        if better && information.iter().all(|v| v.is_finite()) {
            self.anchor = Some(Anchor {
                estimate: nalgebra::Vector3::new(centre.x, centre.y, rate),
                information,
            });
        }
    }

    /// The Gauss-Newton normal equations of the sightings alone (Huber weights, those
    /// further than `outlier` left out), in units of the measurement error's variance (as
    /// are the priors' weights).
    fn normal_equations(
        &self,
        centre: &Vector2<f64>,
        rate: f64,
        t_ref: f64,
        outlier: f64,
    ) -> (DMatrix<f64>, DVector<f64>) {
        let n = 3 + 2 * self.tracks.len();
        let mut h = DMatrix::<f64>::zeros(n, n);
        let mut g = DVector::<f64>::zeros(n);
        for (i, track) in self.tracks.iter().enumerate() {
            let (ri, ai) = (3 + 2 * i, 4 + 2 * i);
            for sight in &track.sights {
                let tau = sight.time - t_ref;
                let angle = track.phase + rate * tau;
                let u = Vector2::new(angle.cos(), angle.sin());
                let perp = Vector2::new(-angle.sin(), angle.cos());
                let e = sight.position - centre - u * track.radius;
                let norm = e.norm();
                if norm > outlier {
                    continue;
                }
                let w = huber_weight(norm, self.options.robust_scale);
                // d e / d(unknown) for the four unknowns this sighting depends on.
                let columns = [
                    (0, Vector2::new(-1.0, 0.0)),
                    (1, Vector2::new(0.0, -1.0)),
                    (2, -perp * (track.radius * tau)),
                    (ri, -u),
                    (ai, -perp * track.radius),
                ];
                for (a, ja) in &columns {
                    g[*a] += w * ja.dot(&e);
                    for (b, jb) in &columns {
                        h[(*a, *b)] += w * ja.dot(jb);
                    }
                }
            }
        }
        (h, g)
    }

    fn add_priors(
        &self,
        h: &mut DMatrix<f64>,
        g: &mut DVector<f64>,
        centre: &Vector2<f64>,
        rate: f64,
    ) {
        let m = self.options.measurement_sigma;
        if let Some((c0, sigma)) = self.options.centre_prior {
            let w = (m / sigma.max(1e-9)).powi(2);
            for k in 0..2 {
                h[(k, k)] += w;
                g[k] += w * (centre[k] - c0[k]);
            }
        }
        if let Some((w0, sigma)) = self.options.rate_prior {
            let w = (m / sigma.max(1e-12)).powi(2);
            h[(2, 2)] += w;
            g[2] += w * (rate - w0);
        }
        if let Some(a) = &self.anchor {
            // The anchor's information is in units of the measurement variance, as the
            // sightings' normal equations are.
            let d = nalgebra::Vector3::new(centre.x, centre.y, rate) - a.estimate;
            let pull = a.information * d;
            for i in 0..3 {
                g[i] += pull[i];
                for j in 0..3 {
                    h[(i, j)] += a.information[(i, j)];
                }
            }
        }
    }

    /// Each track's face yaw at the reference time: the circular mean (period a quarter
    /// turn) of its sightings' yaws turned back by the rate.
    fn fit_yaws(&mut self, rate: f64, t_ref: f64) {
        for track in &mut self.tracks {
            let (mut c, mut s) = (0.0, 0.0);
            for sight in &track.sights {
                let back = 4.0 * (sight.yaw - rate * (sight.time - t_ref));
                c += back.cos();
                s += back.sin();
            }
            track.yaw = mean_face_yaw(c, s);
        }
    }

    fn summary(&self, centre: Vector2<f64>, rate: f64, t_ref: f64) -> TurntableFit {
        let (mut sum, mut n) = (0.0, 0usize);
        let blocks = self
            .tracks
            .iter()
            .map(|t| {
                for s in &t.sights {
                    let e = residual(s, &centre, rate, t_ref, t).norm();
                    if e <= self.options.outlier {
                        sum += e * e;
                        n += 1;
                    }
                }
                let first = t.sights.first().map_or(0.0, |s| s.time);
                let last = t.sights.last().map_or(0.0, |s| s.time);
                BlockTrack {
                    id: t.id,
                    radius: t.radius,
                    phase: t.phase,
                    yaw: t.yaw,
                    sightings: t.sights.len(),
                    span: last - first,
                    last_seen: last,
                }
            })
            .collect();
        TurntableFit {
            centre,
            rate,
            reference_time: t_ref,
            rms: (sum / n.max(1) as f64).sqrt(),
            blocks,
        }
    }

    /// Drops the older sightings of every block whose latest ones all lie far from `fit`
    /// (it was moved); returns whether any was.
    fn restart_moved(&mut self, fit: &TurntableFit) -> bool {
        let (jump, count) = (self.options.jump, self.options.jump_count.max(1));
        let mut any = false;
        for track in &mut self.tracks {
            // The run of far sightings at the end of the track.
            let far = track
                .sights
                .iter()
                .rev()
                .take_while(|s| {
                    residual(s, &fit.centre, fit.rate, fit.reference_time, track).norm() > jump
                })
                .count();
            if far >= count && far < track.sights.len() {
                track.sights.drain(..track.sights.len() - far);
                any = true;
            }
        }
        any
    }
}

fn residual(s: &Sight, centre: &Vector2<f64>, rate: f64, t_ref: f64, t: &Track) -> Vector2<f64> {
    let angle = t.phase + rate * (s.time - t_ref);
    s.position - centre - Vector2::new(angle.cos(), angle.sin()) * t.radius
}

/// Huber's weight of a residual of size `e` at threshold `k`.
fn huber_weight(e: f64, k: f64) -> f64 {
    if e <= k { 1.0 } else { k / e }
}

fn mean(points: &[Vector2<f64>]) -> Vector2<f64> {
    points.iter().sum::<Vector2<f64>>() / points.len().max(1) as f64
}

/// The centre of the circle through `points` in the least-squares sense (Kasa's fit:
/// `x^2 + y^2 + D x + E y + F = 0` is linear in D, E, F); `None` if they are collinear.
fn circle_centre(points: &[Vector2<f64>]) -> Option<Vector2<f64>> {
    if points.len() < 3 {
        return None;
    }
    let o = mean(points);
    let mut a = nalgebra::Matrix3::<f64>::zeros();
    let mut b = Vector3::<f64>::zeros();
    for p in points {
        let d = p - o;
        let row = Vector3::new(d.x, d.y, 1.0);
        a += row * row.transpose();
        b -= row * d.norm_squared();
    }
    let x = a.try_inverse()? * b;
    let centre = o + Vector2::new(-0.5 * x[0], -0.5 * x[1]);
    centre.iter().all(|v| v.is_finite()).then_some(centre)
}

/// The angles of `sights` about `centre`, unwrapped along time.
fn unwrapped_angles(sights: &[Sight], centre: &Vector2<f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::with_capacity(sights.len());
    for s in sights {
        let d = s.position - centre;
        let mut a = d.y.atan2(d.x);
        if let Some(&last) = out.last() {
            a = last + crate::strategy::perception::wrap_angle(a - last);
        }
        out.push(a);
    }
    out
}

/// The least-squares slope of `y` over `x`; `None` without spread in `x`.
fn line_slope(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len() as f64;
    if x.len() < 2 {
        return None;
    }
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    (sxx > 0.25).then(|| sxy / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kasa_finds_the_centre_of_an_arc() {
        let points: Vec<Vector2<f64>> = (0..20)
            .map(|k| {
                let a = 1.0 + 0.05 * k as f64;
                Vector2::new(0.3 + 0.2 * a.cos(), -0.1 + 0.2 * a.sin())
            })
            .collect();
        let c = circle_centre(&points).unwrap();
        assert!((c - Vector2::new(0.3, -0.1)).norm() < 1e-9);
    }

    #[test]
    fn a_moved_block_starts_its_track_again() {
        let mut tracker = TurntableTracker::new(TrackOptions::default());
        let seen = |tracker: &mut TurntableTracker, t: f64, id: usize, r: f64, a: f64| {
            let angle = a + 0.05 * t;
            let p = Vector3::new(r * angle.cos(), r * angle.sin(), 0.2254);
            tracker.observe(t, id, &p, &UnitQuaternion::identity());
        };
        for k in 0..60 {
            let t = 0.1 * k as f64;
            seen(&mut tracker, t, 8, 0.24, 0.5);
            // Block 9 is knocked 4 cm outwards at t = 5 s.
            let r = if t < 5.0 { 0.22 } else { 0.26 };
            seen(&mut tracker, t, 9, r, 2.0);
        }
        tracker.fit().unwrap();
        let p = tracker.predict(9, 8.0).unwrap().position;
        assert!(
            (p.xy().norm() - 0.26).abs() < 1e-6,
            "radius {}",
            p.xy().norm()
        );
        assert!((tracker.last_fit().unwrap().rate - 0.05).abs() < 1e-9);
    }
}
