//! A link's collision geometry as a solid the fitter can query: inside tests, the depth of
//! an inside point (radius of a ball about it that stays inside), the distance of an
//! outside point, and the surface as triangles.
//!
//! Meshes are tested for inside by casting a ray along +z and summing the crossed
//! triangles' orientations (a winding number along one ray): robust to triangle soups and
//! to overlapping closed components, which a parity count or parry's pseudo-normals are not.

use crate::convert;
use crate::shape::Shape;
use nalgebra::{Isometry3, Point3};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder, SharedShape, TriMesh};

/// A point as three coordinates.
pub(crate) type P = [f64; 3];

/// A mesh for [`Solid::new`]: vertices, triangles, `link_from_mesh`.
pub(crate) type MeshIn<'a> = (&'a [Point3<f64>], &'a [[u32; 3]], Isometry3<f64>);

/// One solid of a link, in the link frame.
enum Part {
    Mesh(Box<MeshPart>),
    Exact { shape: SharedShape, pose: Pose },
}

/// A closed triangle mesh with its distance structure and its ray index.
struct MeshPart {
    trimesh: TriMesh,
    columns: Columns,
}

/// The union of a link's solids.
pub(crate) struct Solid {
    parts: Vec<Part>,
    /// The surface, as triangles in the link frame, with whether each lies on a curved
    /// primitive (its sample points are then moved onto the true surface).
    pub(crate) triangles: Vec<([P; 3], Option<usize>)>,
    /// Bounding box of the surface.
    pub(crate) lo: P,
    pub(crate) hi: P,
}

/// Triangles bucketed by their xy bounding boxes, for vertical rays.
struct Columns {
    lo: [f64; 2],
    cell: [f64; 2],
    n: [usize; 2],
    buckets: Vec<Vec<u32>>,
    triangles: Vec<[P; 3]>,
}

impl Solid {
    /// The solid of `meshes` (vertices, triangles, link_from_mesh) and `primitives`
    /// (shape, link_from_shape). `None` if there is nothing to cover.
    pub(crate) fn new(
        meshes: &[MeshIn<'_>],
        primitives: &[(&Shape, Isometry3<f64>)],
    ) -> Option<Solid> {
        let mut solid = Solid {
            parts: Vec::new(),
            triangles: Vec::new(),
            lo: [f64::INFINITY; 3],
            hi: [f64::NEG_INFINITY; 3],
        };
        for (vertices, indices, pose) in meshes {
            solid.add_mesh(vertices, indices, pose)?;
        }
        for (shape, pose) in primitives {
            solid.add_primitive(shape, pose)?;
        }
        for p in solid.triangles.iter().flat_map(|(t, _)| t) {
            solid.lo = std::array::from_fn(|k| solid.lo[k].min(p[k]));
            solid.hi = std::array::from_fn(|k| solid.hi[k].max(p[k]));
        }
        (!solid.triangles.is_empty()).then_some(solid)
    }

    fn add_mesh(
        &mut self,
        vertices: &[Point3<f64>],
        indices: &[[u32; 3]],
        pose: &Isometry3<f64>,
    ) -> Option<()> {
        let placed: Vec<P> = vertices.iter().map(|v| (pose * v).coords.into()).collect();
        let triangles: Vec<[P; 3]> = indices
            .iter()
            .map(|t| t.map(|i| placed.get(i as usize).copied()))
            .map(|[a, b, c]| Some([a?, b?, c?]))
            .collect::<Option<_>>()?;
        let parry: Vec<Vector> = placed
            .iter()
            .map(|p| Vector::new(p[0], p[1], p[2]))
            .collect();
        let trimesh = TriMesh::new(parry, indices.to_vec()).ok()?;
        self.triangles.extend(triangles.iter().map(|t| (*t, None)));
        self.parts.push(Part::Mesh(Box::new(MeshPart {
            trimesh,
            columns: Columns::new(triangles),
        })));
        Some(())
    }

    fn add_primitive(&mut self, shape: &Shape, pose: &Isometry3<f64>) -> Option<()> {
        let (parry, fix) = convert::shared_shape(shape)?;
        let pose = pose * fix;
        let (vertices, indices) = tessellate(&parry)?;
        let index = self.parts.len();
        let curved = !matches!(shape, Shape::Cuboid { .. } | Shape::ConvexHull { .. });
        for t in indices {
            let corners = t.map(|i| {
                let v = vertices[i as usize];
                (pose * Point3::new(v.x, v.y, v.z)).coords.into()
            });
            self.triangles.push((corners, curved.then_some(index)));
        }
        self.parts.push(Part::Exact {
            shape: parry,
            pose: convert::pose(&pose),
        });
        Some(())
    }

    /// The surface area (m^2): a link's sphere price scales with it, so one price over a
    /// robot asks the same mean overshoot of a finger as of an upper arm.
    pub(crate) fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|(t, _)| {
                let (u, w): (P, P) = (
                    std::array::from_fn(|k| t[1][k] - t[0][k]),
                    std::array::from_fn(|k| t[2][k] - t[0][k]),
                );
                let n = [
                    u[1] * w[2] - u[2] * w[1],
                    u[2] * w[0] - u[0] * w[2],
                    u[0] * w[1] - u[1] * w[0],
                ];
                0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
            })
            .sum()
    }

    /// Whether `p` is inside some part.
    pub(crate) fn inside(&self, p: P) -> bool {
        self.parts.iter().any(|part| part.inside(p))
    }

    /// For an inside point, the largest distance to the boundary of a part containing it
    /// (a ball of that radius about `p` lies in the solid); 0 outside.
    pub(crate) fn depth(&self, p: P) -> f64 {
        self.parts
            .iter()
            .filter(|part| part.inside(p))
            .map(|part| part.boundary_distance(p))
            .fold(0.0, f64::max)
    }

    /// Distance from `p` to the solid (0 inside).
    pub(crate) fn distance(&self, p: P) -> f64 {
        if self.inside(p) {
            return 0.0;
        }
        self.parts
            .iter()
            .map(|part| part.boundary_distance(p))
            .fold(f64::INFINITY, f64::min)
    }

    /// `p` moved onto the boundary of part `index` (for points of a curved primitive's
    /// tessellation, which lie slightly inside the true surface).
    pub(crate) fn onto_boundary(&self, index: usize, p: P) -> P {
        match &self.parts[index] {
            Part::Exact { shape, pose } => {
                let q = shape.project_point(pose, v(p), false).point;
                [q.x, q.y, q.z]
            }
            Part::Mesh(_) => p,
        }
    }
}

impl Part {
    fn inside(&self, p: P) -> bool {
        match self {
            Part::Mesh(mesh) => mesh.columns.winding(p) != 0,
            Part::Exact { shape, pose } => shape.contains_point(pose, v(p)),
        }
    }

    fn boundary_distance(&self, p: P) -> f64 {
        // parry gives the distance to the boundary negative inside a shape it knows to be
        // solid: only the size matters here.
        match self {
            Part::Mesh(mesh) => mesh.trimesh.distance_to_local_point(v(p), false).abs(),
            Part::Exact { shape, pose } => shape.distance_to_point(pose, v(p), false).abs(),
        }
    }
}

fn v(p: P) -> Vector {
    Vector::new(p[0], p[1], p[2])
}

/// A primitive's surface as triangles in its parry frame.
fn tessellate(shape: &SharedShape) -> Option<(Vec<Vector>, Vec<[u32; 3]>)> {
    const AROUND: u32 = 48;
    if let Some(b) = shape.as_shape::<Ball>() {
        return Some(b.to_trimesh(AROUND, AROUND / 2));
    }
    if let Some(c) = shape.as_shape::<Cuboid>() {
        return Some(c.to_trimesh());
    }
    if let Some(c) = shape.as_shape::<Cylinder>() {
        return Some(c.to_trimesh(AROUND));
    }
    if let Some(c) = shape.as_shape::<Capsule>() {
        return Some(c.to_trimesh(AROUND, AROUND / 2));
    }
    shape.as_convex_polyhedron().map(|c| c.to_trimesh())
}

impl Columns {
    fn new(triangles: Vec<[P; 3]>) -> Columns {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for t in &triangles {
            for p in t {
                for k in 0..2 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
        let side = ((triangles.len() as f64).sqrt().ceil() as usize).clamp(1, 64);
        let cell = [0, 1].map(|k| ((hi[k] - lo[k]) / side as f64).max(1e-9));
        let mut columns = Columns {
            lo,
            cell,
            n: [side; 2],
            buckets: vec![Vec::new(); side * side],
            triangles,
        };
        for (i, t) in columns.triangles.iter().enumerate() {
            let (a, b) = (columns.cell_of(t_min(t)), columns.cell_of(t_max(t)));
            for x in a[0]..=b[0] {
                for y in a[1]..=b[1] {
                    columns.buckets[x * side + y].push(i as u32);
                }
            }
        }
        columns
    }

    fn cell_of(&self, p: [f64; 2]) -> [usize; 2] {
        [0, 1].map(|k| {
            let c = ((p[k] - self.lo[k]) / self.cell[k]).floor();
            (c.max(0.0) as usize).min(self.n[k] - 1)
        })
    }

    /// The sum of the orientations of the triangles that the ray from `p` along +z
    /// crosses: non-zero inside a closed mesh.
    fn winding(&self, p: P) -> i32 {
        let outside = (0..2)
            .any(|k| p[k] < self.lo[k] || p[k] > self.lo[k] + self.cell[k] * self.n[k] as f64);
        if outside {
            return 0;
        }
        let [x, y] = self.cell_of([p[0], p[1]]);
        self.buckets[x * self.n[1] + y]
            .iter()
            .map(|&i| crossing(&self.triangles[i as usize], p))
            .sum()
    }
}

fn t_min(t: &[P; 3]) -> [f64; 2] {
    [0, 1].map(|k| t[0][k].min(t[1][k]).min(t[2][k]))
}

fn t_max(t: &[P; 3]) -> [f64; 2] {
    [0, 1].map(|k| t[0][k].max(t[1][k]).max(t[2][k]))
}

/// +1 or -1 if the vertical ray up from `p` crosses triangle `t` (the sign of its normal's
/// z), else 0. A ray through a shared edge counts for exactly one of the two triangles:
/// each edge's side test is computed with its end points in one fixed order.
fn crossing(t: &[P; 3], p: P) -> i32 {
    let area = orient(t[0], t[1], t[2]);
    if area == 0.0 {
        return 0;
    }
    let sign = area.signum();
    for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
        let (e, flipped) = edge(a, b, p);
        // Inside means on the same side as the triangle's interior; on the edge counts for
        // the triangle whose interior lies on the canonical edge's positive side.
        let side = if flipped { -e } else { e } * sign;
        let on_edge_ours = e == 0.0 && (if flipped { -sign } else { sign }) > 0.0;
        if side < 0.0 || (e == 0.0 && !on_edge_ours) {
            return 0;
        }
    }
    // Height of the triangle's plane above p's xy (barycentric interpolation).
    let (w0, w1, w2) = (
        orient(p, t[1], t[2]) / area,
        orient(t[0], p, t[2]) / area,
        orient(t[0], t[1], p) / area,
    );
    let z = w0 * t[0][2] + w1 * t[1][2] + w2 * t[2][2];
    if z > p[2] { sign as i32 } else { 0 }
}

/// Twice the signed xy area of (a, b, c).
fn orient(a: P, b: P, c: P) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// The side of `p` from the edge taken in lexicographic order, and whether that order
/// reverses (a, b).
fn edge(a: P, b: P, p: P) -> (f64, bool) {
    if (a[0], a[1]) <= (b[0], b[1]) {
        (orient(a, b, p), false)
    } else {
        (orient(b, a, p), true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cube() -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
        let (v, i) = Cuboid::new(Vector::new(0.1, 0.2, 0.3)).to_trimesh();
        (v.iter().map(|p| Point3::new(p.x, p.y, p.z)).collect(), i)
    }

    #[test]
    fn mesh_inside_depth_and_distance() {
        let (v, i) = cube();
        let solid = Solid::new(&[(&v, &i, Isometry3::translation(1.0, 0.0, 0.0))], &[]).unwrap();
        assert!(solid.inside([1.0, 0.0, 0.0]));
        assert!(solid.inside([1.05, 0.1, 0.2]));
        assert!(!solid.inside([1.2, 0.0, 0.0]));
        assert!(!solid.inside([1.0, 0.0, 0.31]));
        assert!((solid.depth([1.0, 0.0, 0.0]) - 0.1).abs() < 1e-12);
        assert!((solid.distance([1.0, 0.0, 0.5]) - 0.2).abs() < 1e-12);
        assert_eq!(solid.distance([1.0, 0.0, 0.0]), 0.0);
    }

    #[test]
    fn rays_through_edges_and_vertices_count_once() {
        let (v, i) = cube();
        let solid = Solid::new(&[(&v, &i, Isometry3::identity())], &[]).unwrap();
        // x = 0 and y = 0 run through the diagonals of the top and bottom faces.
        for p in [
            [0.0, 0.0, 0.0],
            [0.05, 0.1, 0.0],
            [-0.09, 0.0, -0.29],
            [0.0, 0.19, 0.1],
        ] {
            assert!(solid.inside(p), "{p:?}");
        }
        assert!(!solid.inside([0.0, 0.0, -0.4]));
    }

    #[test]
    fn primitives_join_the_union() {
        let ball = Shape::sphere(0.05).unwrap();
        let solid = Solid::new(&[], &[(&ball, Isometry3::translation(0.0, 0.0, 1.0))]).unwrap();
        assert!(solid.inside([0.0, 0.0, 1.04]));
        assert!((solid.depth([0.0, 0.0, 1.0]) - 0.05).abs() < 1e-12);
        let on = solid.onto_boundary(0, [0.0, 0.0, 1.01]);
        assert!((on[2] - 1.05).abs() < 1e-12);
    }
}
