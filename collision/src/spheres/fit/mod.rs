//! Sphere models generated from collision geometry (meshes and primitives), for the SIMD
//! sphere checker.
//!
//! The cover is conservative by construction and checked exactly: every mesh vertex, and
//! every point of every triangle (not only sample points), lies in the union of the spheres.
//! How: points on the surface (the corners of pieces no longer than
//! [`SphereFitOptions::spacing`]) are covered greedily by balls around grid points inside
//! the solid, each allowed its depth plus the overshoot `delta`; the spheres then shrink to
//! what only they cover and move to the smallest ball around it when that is tighter; last,
//! every piece is checked to lie in one sphere, split where it does not, and a sphere grows
//! by the (micrometre) sliver a leaf still misses.

mod greedy;
mod report;
mod robot;
mod sample;
mod solid;

use crate::error::{CollisionError, non_negative, positive};
use crate::shape::{Primitive, Shape};
use nalgebra::{Isometry3, Point3};
pub use robot::{LinkSpheres, RobotSpheres, SpherePairs};
use solid::{P, Solid};

/// What the fit aims for.
///
/// ```
/// use reach_collision::SphereFitTarget;
/// assert_ne!(SphereFitTarget::MaxOvershoot(0.01), SphereFitTarget::Spheres(8));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SphereFitTarget {
    /// No sphere reaches further than this beyond the geometry (m), plus at most half of
    /// [`SphereFitOptions::spacing`] where a sliver between surface points had to be
    /// closed; as few spheres as the greedy cover needs for it.
    MaxOvershoot(f64),
    /// At most this many spheres per link, with the smallest overshoot the search finds.
    Spheres(usize),
    /// At most this many spheres over the whole robot, one overshoot for every link (for
    /// [`RobotSpheres::fit`](crate::RobotSpheres::fit); a single link takes it as [`SphereFitTarget::Spheres`]).
    TotalSpheres(usize),
}

/// How spheres are fitted to a link's geometry.
///
/// ```
/// use reach_collision::{SphereFitOptions, SphereFitTarget};
/// let o = SphereFitOptions::default();
/// assert_eq!(o.padding, 0.0);
/// assert_eq!(o.target, SphereFitTarget::MaxOvershoot(0.01));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct SphereFitOptions {
    /// Added to every radius after fitting (m, >= 0): the spheres then cover the geometry
    /// grown by this much.
    pub padding: f64,
    /// Overshoot or sphere count.
    pub target: SphereFitTarget,
    /// Longest edge of the surface pieces whose corners the greedy cover takes (m); finer
    /// gives tighter spheres and a slower fit. Coverage is exact at any spacing.
    pub spacing: f64,
    /// Candidate centres: grid points inside the geometry, this many along the longest
    /// side of its box.
    pub grid_cells: usize,
}

impl Default for SphereFitOptions {
    /// No padding, 1 cm overshoot, 1.5 cm pieces, 16 grid cells.
    fn default() -> Self {
        SphereFitOptions {
            padding: 0.0,
            target: SphereFitTarget::MaxOvershoot(0.01),
            spacing: 0.015,
            grid_cells: 16,
        }
    }
}

impl SphereFitOptions {
    fn validate(&self) -> Result<(), CollisionError> {
        non_negative(|| "sphere fit padding".into(), self.padding)?;
        positive(|| "sphere fit spacing".into(), self.spacing)?;
        match self.target {
            SphereFitTarget::MaxOvershoot(d) => {
                positive(|| "sphere fit overshoot".into(), d)?;
            }
            SphereFitTarget::Spheres(0) | SphereFitTarget::TotalSpheres(0) => {
                return Err(CollisionError::InvalidSize {
                    what: "sphere fit target count".into(),
                    value: 0.0,
                });
            }
            _ => {}
        }
        if self.grid_cells == 0 {
            return Err(CollisionError::InvalidSize {
                what: "sphere fit grid cells".into(),
                value: 0.0,
            });
        }
        Ok(())
    }
}

/// One piece of a link's collision geometry, in the link frame.
///
/// ```
/// use reach_collision::{FitShape, Primitive, Shape};
/// let ball = Primitive::at(Shape::sphere(0.1)?, [0.0, 0.0, 0.2]);
/// let shapes = [FitShape::Primitive(&ball)];
/// assert!(matches!(shapes[0], FitShape::Primitive(_)));
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Copy, Debug)]
pub enum FitShape<'a> {
    /// A primitive at its pose.
    Primitive(&'a Primitive),
    /// A closed triangle mesh: vertices, triangles as vertex indices, and `link_from_mesh`.
    Mesh {
        /// Vertices in the mesh frame.
        vertices: &'a [Point3<f64>],
        /// Triangles, outward-facing or not (the inside test does not rely on it).
        triangles: &'a [[u32; 3]],
        /// `link_from_mesh`.
        pose: Isometry3<f64>,
    },
}

/// What a fit produced for one link, and how good it is.
///
/// ```
/// use reach_collision::{fit_spheres, FitShape, Primitive, Shape, SphereFitOptions};
/// let rod = Primitive::at(Shape::capsule(0.05, 0.1)?, [0.0; 3]);
/// let fit = fit_spheres(&[FitShape::Primitive(&rod)], &SphereFitOptions::default())?;
/// assert_eq!(fit.report.count, fit.spheres.len());
/// assert_eq!(fit.report.vertex_misses, 0);
/// // The allowance plus at most half a piece, where a gap between surface points was closed.
/// assert!(fit.report.max_overshoot <= 0.01 + 0.0075 && fit.report.volume_ratio >= 1.0);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct LinkSphereReport {
    /// The link (or body) name; empty from [`fit_spheres`].
    pub link: String,
    /// Number of spheres.
    pub count: usize,
    /// How far the spheres reach beyond the geometry at most (m), measured on each
    /// sphere's surface and two inner shells.
    pub max_overshoot: f64,
    /// The spheres' union volume over the geometry's, counted on a grid.
    pub volume_ratio: f64,
    /// Surface points the cover was fitted to (every vertex among them).
    pub surface_points: usize,
    /// Surface points (and so vertices) outside every sphere: 0 by construction.
    pub vertex_misses: usize,
    /// The price per sphere the greedy cover ran with (m^3 of volume outside the geometry
    /// that one sphere fewer is worth); infinite for [`SphereFitTarget::MaxOvershoot`].
    pub price: f64,
}

/// A link's spheres and the report on them.
///
/// ```
/// # use reach_collision::{fit_spheres, FitShape, Primitive, Shape, SphereFitOptions};
/// let cube = Primitive::at(Shape::cuboid([0.05; 3])?, [0.0; 3]);
/// let fit = fit_spheres(&[FitShape::Primitive(&cube)], &SphereFitOptions::default())?;
/// assert!(fit.spheres.iter().all(|(_, r)| *r > 0.0));
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct FittedSpheres {
    /// (centre in the link frame, radius), padding included.
    pub spheres: Vec<(Point3<f64>, f64)>,
    /// Count, overshoot, volume ratio.
    pub report: LinkSphereReport,
}

/// The fitter's state for one link: the solid, its surface points and the candidates.
struct LinkFit {
    solid: Solid,
    samples: sample::Samples,
    candidates: greedy::Candidates,
    spacing: f64,
}

impl LinkFit {
    fn new(shapes: &[FitShape<'_>], options: &SphereFitOptions) -> Result<LinkFit, CollisionError> {
        options.validate()?;
        let (mut meshes, mut primitives) = (Vec::new(), Vec::new());
        for shape in shapes {
            match shape {
                FitShape::Primitive(p) => {
                    p.validate("fitted primitive")?;
                    match &p.shape {
                        Shape::TriMesh {
                            vertices,
                            triangles,
                        } => meshes.push((vertices.as_slice(), triangles.as_slice(), p.pose)),
                        shape => primitives.push((shape, p.pose)),
                    }
                }
                FitShape::Mesh {
                    vertices,
                    triangles,
                    pose,
                } => meshes.push((*vertices, *triangles, *pose)),
            }
        }
        let solid =
            Solid::new(&meshes, &primitives).ok_or_else(|| CollisionError::EmptyGeometry {
                what:
                    "the geometry to fit spheres to (no triangles, or an index past the vertices)"
                        .into(),
            })?;
        let samples = sample::Samples::new(&solid, options.spacing);
        let candidates = greedy::Candidates::new(&solid, options.grid_cells);
        Ok(LinkFit {
            solid,
            samples,
            candidates,
            spacing: options.spacing,
        })
    }

    /// The finished cover: greedy over allowances up to `max_delta` at sphere price
    /// `price` (infinite: fewest spheres at `max_delta`), recentred, gaps closed, padded,
    /// measured.
    fn finish(&self, table: &greedy::Table, price: f64, padding: f64) -> FittedSpheres {
        let points = &self.samples.points;
        let mut spheres = table.cover(&self.samples, price);
        greedy::recentre(&self.solid, points, &mut spheres);
        sample::close_gaps(&self.solid, self.spacing, &mut spheres);
        for s in &mut spheres {
            s.1 += padding;
        }
        let report = LinkSphereReport {
            link: String::new(),
            count: spheres.len(),
            max_overshoot: spheres
                .iter()
                .map(|s| report::sphere_overshoot(&self.solid, *s, 256))
                .fold(0.0, f64::max),
            volume_ratio: report::volume_ratio(&self.solid, &spheres, 40),
            surface_points: points.len(),
            vertex_misses: report::misses(points, &spheres),
            price,
        };
        let spheres = spheres
            .into_iter()
            .map(|(c, r)| (Point3::from(c), r))
            .collect();
        FittedSpheres { spheres, report }
    }

    /// The table for a count target: allowances up to the link's own size.
    fn count_table(&self) -> greedy::Table {
        let size = (0..3)
            .map(|k| self.solid.hi[k] - self.solid.lo[k])
            .fold(0.0, f64::max);
        greedy::Table::new(&self.candidates, &self.samples, (0.5 * size).max(0.01))
    }
}

/// The price (m^3, on a log scale over 1e-9 .. 1e-1, widened up to 1e6 while `count` there
/// is still above `n`) at which `count` first drops to `n` or below: the search keeps the
/// cheapest price that meets the target.
pub(crate) fn search_price(n: usize, mut count: impl FnMut(f64) -> usize) -> f64 {
    let (mut lo, mut hi) = (1e-9f64.ln(), 1e-1f64.ln());
    if count(lo.exp()) <= n {
        return lo.exp();
    }
    // Prices scale with a link's surface (robot budgets): a small robot's may need more
    // than the first bracket; widen it a hundredfold at a time.
    while hi < 1e6f64.ln() && count(hi.exp()) > n {
        lo = hi;
        hi += 100f64.ln();
    }
    for _ in 0..14 {
        let mid = 0.5 * (lo + hi);
        if count(mid.exp()) <= n {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi.exp()
}

/// Fits spheres to one link's geometry, conservatively: surface points (the corners of
/// triangle pieces no longer than [`SphereFitOptions::spacing`]) are covered greedily by balls
/// around grid points inside the solid, the spheres shrink and re-centre where that is
/// tighter, and every piece is checked to lie wholly in one sphere ([`LinkSphereReport`]
/// says what is measured).
///
/// # Errors
/// Bad options ([`CollisionError::InvalidSize`]), a bad primitive, or no geometry.
///
/// ```
/// use reach_collision::{fit_spheres, FitShape, Primitive, Shape, SphereFitOptions, SphereFitTarget};
/// let rod = Primitive::at(Shape::cylinder(0.03, 0.2)?, [0.0; 3]);
/// let few = SphereFitOptions { target: SphereFitTarget::Spheres(4), ..Default::default() };
/// let fit = fit_spheres(&[FitShape::Primitive(&rod)], &few)?;
/// assert!(fit.spheres.len() <= 4 && fit.report.vertex_misses == 0);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
pub fn fit_spheres(
    shapes: &[FitShape<'_>],
    options: &SphereFitOptions,
) -> Result<FittedSpheres, CollisionError> {
    Ok(LinkFit::new(shapes, options)?.fit(options))
}

/// Measures any sphere set (VAMP's hand-made one, say) against a link's geometry: count,
/// overshoot, volume ratio, and how many surface points at `spacing` lie outside every
/// sphere.
///
/// # Errors
/// A bad primitive, a bad spacing, or no geometry.
///
/// ```
/// use reach_collision::{measure_spheres, FitShape, Primitive, Shape};
/// use nalgebra::Point3;
/// let cube = Primitive::at(Shape::cuboid([0.05; 3])?, [0.0; 3]);
/// let inscribed = measure_spheres(&[FitShape::Primitive(&cube)], &[(Point3::origin(), 0.05)], 0.005)?;
/// assert!(inscribed.vertex_misses > 0 && inscribed.max_overshoot < 1e-9);
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
pub fn measure_spheres(
    shapes: &[FitShape<'_>],
    spheres: &[(Point3<f64>, f64)],
    spacing: f64,
) -> Result<LinkSphereReport, CollisionError> {
    let options = SphereFitOptions {
        spacing,
        grid_cells: 1,
        ..Default::default()
    };
    let fit = LinkFit::new(shapes, &options)?;
    let balls: Vec<(P, f64)> = spheres.iter().map(|(c, r)| (c.coords.into(), *r)).collect();
    Ok(LinkSphereReport {
        link: String::new(),
        count: balls.len(),
        max_overshoot: balls
            .iter()
            .map(|s| report::sphere_overshoot(&fit.solid, *s, 256))
            .fold(0.0, f64::max),
        volume_ratio: report::volume_ratio(&fit.solid, &balls, 40),
        surface_points: fit.samples.points.len(),
        vertex_misses: report::misses(&fit.samples.points, &balls),
        price: 0.0,
    })
}
