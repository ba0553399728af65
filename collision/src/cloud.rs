//! Point clouds as obstacles: every point a ball of one radius (as VAMP's CAPT models a
//! sensed scene), indexed once by a uniform grid so a query visits only the points near it.

use crate::error::{CollisionError, positive};
use crate::shape::{Primitive, Shape};
use nalgebra::{Isometry3, Point3};

/// Most grid cells per point: beyond it the cells grow (sparse clouds in large boxes).
const CELLS_PER_POINT: usize = 4;

/// A point cloud obstacle: the union of balls of `radius` about its points, in the scene's
/// frame. Built once (validated, then sorted into a uniform grid); queries allocate nothing.
///
/// ```
/// use reach_collision::PointCloud;
/// use nalgebra::Point3;
/// let cloud = PointCloud::new(vec![Point3::new(0.5, 0.0, 0.2), Point3::new(0.5, 0.1, 0.2)], 0.01)?;
/// assert!(cloud.touches_ball(&Point3::new(0.5, 0.0, 0.25), 0.045));
/// assert!(!cloud.touches_ball(&Point3::new(0.5, 0.0, 0.25), 0.035));
/// assert!((cloud.distance(&Point3::new(0.5, 0.0, 0.3)) - 0.09).abs() < 1e-12);
/// assert!(PointCloud::new(vec![], 0.01).is_err());
/// # Ok::<(), reach_collision::CollisionError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct PointCloud {
    /// The points in the order given.
    points: Vec<Point3<f64>>,
    radius: f64,
    grid: Grid,
}

/// Points sorted by cell: cell `c` holds `sorted[start[c]..start[c + 1]]`.
#[derive(Clone, Debug, PartialEq)]
struct Grid {
    origin: [f64; 3],
    /// The largest coordinates of the points.
    top: [f64; 3],
    inv_cell: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    sorted: Vec<[f64; 3]>,
}

impl PointCloud {
    /// A cloud of balls of `radius` (positive) about `points` (at least one, all finite).
    ///
    /// ```
    /// use reach_collision::PointCloud;
    /// use nalgebra::Point3;
    /// assert!(PointCloud::new(vec![Point3::new(f64::NAN, 0.0, 0.0)], 0.01).is_err());
    /// assert!(PointCloud::new(vec![Point3::origin()], 0.0).is_err());
    /// assert_eq!(PointCloud::new(vec![Point3::origin(); 3], 0.01)?.points().len(), 3);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn new(points: Vec<Point3<f64>>, radius: f64) -> Result<PointCloud, CollisionError> {
        positive(|| "point cloud radius".into(), radius)?;
        if points.is_empty() {
            return Err(CollisionError::EmptyGeometry {
                what: "a point cloud without points".into(),
            });
        }
        if let Some(i) = points
            .iter()
            .position(|p| !p.coords.iter().all(|v| v.is_finite()))
        {
            return Err(CollisionError::NonFinitePose {
                what: format!("point {i} of a point cloud"),
            });
        }
        let grid = Grid::new(&points, radius);
        Ok(PointCloud {
            points,
            radius,
            grid,
        })
    }

    /// The points, in the order given.
    ///
    /// ```
    /// # use reach_collision::PointCloud;
    /// # use nalgebra::Point3;
    /// let cloud = PointCloud::new(vec![Point3::new(1.0, 2.0, 3.0)], 0.01)?;
    /// assert_eq!(cloud.points()[0].y, 2.0);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn points(&self) -> &[Point3<f64>] {
        &self.points
    }

    /// The radius of every point's ball (m).
    ///
    /// ```
    /// # use reach_collision::PointCloud;
    /// # use nalgebra::Point3;
    /// assert_eq!(PointCloud::new(vec![Point3::origin()], 0.02)?.radius(), 0.02);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The axis-aligned box around every ball, as (min, max) corners.
    ///
    /// ```
    /// # use reach_collision::PointCloud;
    /// # use nalgebra::Point3;
    /// let (lo, hi) = PointCloud::new(vec![Point3::origin(), Point3::new(1.0, 0.0, 0.0)], 0.1)?.aabb();
    /// assert_eq!((lo.x, hi.x, hi.z), (-0.1, 1.1, 0.1));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn aabb(&self) -> (Point3<f64>, Point3<f64>) {
        let mut lo = self.points[0];
        let mut hi = lo;
        for p in &self.points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let r = nalgebra::Vector3::repeat(self.radius);
        (lo - r, hi + r)
    }

    /// The box of [`PointCloud::aabb`] as a primitive: the stand-in a [`Scene`](crate::Scene)
    /// lists for the cloud, so checkers that know no clouds stay conservative.
    ///
    /// ```
    /// # use reach_collision::{PointCloud, Shape};
    /// # use nalgebra::Point3;
    /// let cloud = PointCloud::new(vec![Point3::new(0.5, 0.0, 0.0)], 0.1)?;
    /// let stand_in = cloud.bounding_primitive();
    /// assert!(matches!(stand_in.shape, Shape::Cuboid { half_extents } if (half_extents.x - 0.1).abs() < 1e-12));
    /// assert_eq!(stand_in.pose.translation.vector.x, 0.5);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn bounding_primitive(&self) -> Primitive {
        let (lo, hi) = self.aabb();
        let centre = nalgebra::center(&lo, &hi);
        Primitive::new(
            Shape::Cuboid {
                half_extents: 0.5 * (hi - lo),
            },
            Isometry3::translation(centre.x, centre.y, centre.z),
        )
    }

    /// Whether the ball of `radius` at `centre` touches some point's ball (touching counts).
    ///
    /// ```
    /// # use reach_collision::PointCloud;
    /// # use nalgebra::Point3;
    /// let cloud = PointCloud::new(vec![Point3::origin()], 0.1)?;
    /// assert!(cloud.touches_ball(&Point3::new(0.3, 0.0, 0.0), 0.2));
    /// assert!(!cloud.touches_ball(&Point3::new(0.3, 0.0, 0.0), 0.19));
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn touches_ball(&self, centre: &Point3<f64>, radius: f64) -> bool {
        let c = [centre.x, centre.y, centre.z];
        let reach = radius + self.radius;
        let (lo, hi) = (c.map(|v| v - reach), c.map(|v| v + reach));
        self.visit_box(lo, hi, |q| {
            let d: [f64; 3] = std::array::from_fn(|k| c[k] - q[k]);
            d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= reach * reach
        })
    }

    /// Distance from `p` to the nearest ball (zero inside one).
    ///
    /// ```
    /// # use reach_collision::PointCloud;
    /// # use nalgebra::Point3;
    /// let cloud = PointCloud::new(vec![Point3::origin(), Point3::new(2.0, 0.0, 0.0)], 0.5)?;
    /// assert!((cloud.distance(&Point3::new(1.0, 0.0, 0.0)) - 0.5).abs() < 1e-12);
    /// assert_eq!(cloud.distance(&Point3::origin()), 0.0);
    /// # Ok::<(), reach_collision::CollisionError>(())
    /// ```
    pub fn distance(&self, p: &Point3<f64>) -> f64 {
        // Not a hot path (potential fields, reports): a scan is exact and simple.
        let nearest = self
            .points
            .iter()
            .map(|q| (p - q).norm_squared())
            .fold(f64::INFINITY, f64::min);
        (nearest.sqrt() - self.radius).max(0.0)
    }

    /// Calls `visit` with every point whose grid cell meets the box `lo..hi` (a superset
    /// of the points inside it), until it returns true; returns whether it did.
    fn visit_box(
        &self,
        lo: [f64; 3],
        hi: [f64; 3],
        mut visit: impl FnMut(&[f64; 3]) -> bool,
    ) -> bool {
        self.rows(lo, hi).any(|row| row.iter().any(&mut visit))
    }

    /// The points whose grid cells meet the box `lo..hi` (a superset of the points inside
    /// it), one run of consecutive cells at a time. An iterator, not a visitor closure:
    /// the sphere checker's loops over it must inline into its AVX2 copy.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(crate) fn rows(&self, lo: [f64; 3], hi: [f64; 3]) -> Rows<'_> {
        let g = &self.grid;
        let outside = (0..3).any(|k| hi[k] < g.origin[k] || lo[k] > g.top[k]);
        let a: [usize; 3] = std::array::from_fn(|k| g.axis_cell(lo[k], k));
        let b: [usize; 3] = std::array::from_fn(|k| g.axis_cell(hi[k], k));
        Rows {
            grid: g,
            a,
            b,
            next: (!outside).then_some((a[0], a[1])),
        }
    }
}

/// The runs of points of [`PointCloud::rows`]: per cell column `(i, j)` of the box, the
/// points of its cells `a[2]..=b[2]` along z, which are consecutive.
pub(crate) struct Rows<'a> {
    grid: &'a Grid,
    a: [usize; 3],
    b: [usize; 3],
    /// The next column, `None` once done.
    next: Option<(usize, usize)>,
}

impl<'a> Iterator for Rows<'a> {
    type Item = &'a [[f64; 3]];

    #[cfg_attr(not(debug_assertions), inline(always))]
    fn next(&mut self) -> Option<&'a [[f64; 3]]> {
        let (i, j) = self.next?;
        self.next = match (j < self.b[1], i < self.b[0]) {
            (true, _) => Some((i, j + 1)),
            (false, true) => Some((i + 1, self.a[1])),
            (false, false) => None,
        };
        let g = self.grid;
        let row = (i * g.dims[1] + j) * g.dims[2];
        let (s, e) = (
            g.start[row + self.a[2]] as usize,
            g.start[row + self.b[2] + 1] as usize,
        );
        Some(&g.sorted[s..e])
    }
}

impl Grid {
    fn new(points: &[Point3<f64>], radius: f64) -> Grid {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in points {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        // Cells about as wide as the mean spacing (at least a point diameter), grown until
        // the cell count stays within a few per point.
        let size: [f64; 3] = std::array::from_fn(|k| (hi[k] - lo[k]).max(2.0 * radius));
        let volume = size[0] * size[1] * size[2];
        let mut cell = (volume / points.len() as f64).cbrt().max(2.0 * radius);
        let dims = |cell: f64| -> [usize; 3] {
            std::array::from_fn(|k| ((size[k] / cell).floor() as usize).clamp(1, 1 << 20))
        };
        while dims(cell).iter().product::<usize>() > CELLS_PER_POINT * points.len() + 64 {
            cell *= 1.5;
        }
        let dims = dims(cell);
        let mut grid = Grid {
            origin: lo,
            top: hi,
            inv_cell: 1.0 / cell,
            dims,
            start: vec![0; dims.iter().product::<usize>() + 1],
            sorted: Vec::with_capacity(points.len()),
        };
        let cells: Vec<usize> = points
            .iter()
            .map(|p| grid.cell_of([p.x, p.y, p.z]))
            .collect();
        for &c in &cells {
            grid.start[c + 1] += 1;
        }
        for c in 1..grid.start.len() {
            grid.start[c] += grid.start[c - 1];
        }
        let mut order: Vec<usize> = (0..points.len()).collect();
        order.sort_by_key(|&i| cells[i]);
        grid.sorted = order
            .iter()
            .map(|&i| [points[i].x, points[i].y, points[i].z])
            .collect();
        grid
    }

    /// The cell index along axis `k` of coordinate `v`, clamped into the grid.
    #[inline]
    fn axis_cell(&self, v: f64, k: usize) -> usize {
        let i = ((v - self.origin[k]) * self.inv_cell).floor();
        // `as` saturates: negative and NaN become 0.
        (i.max(0.0) as usize).min(self.dims[k] - 1)
    }

    fn cell_of(&self, p: [f64; 3]) -> usize {
        let [i, j, k] = std::array::from_fn(|a| self.axis_cell(p[a], a));
        (i * self.dims[1] + j) * self.dims[2] + k
    }
}
