//! The sphere model's obstacles (boxes, spheres, capsules, cylinders, point clouds) and a
//! 4-wide bounding box tree over them, so a query touches few obstacles however many there
//! are.

use super::lanes::{F8, LANE_BITS, LANES, Lane, P3, dot3, load3, splat3, sub3};
use crate::cloud::PointCloud;
use crate::scene::Scene;
use crate::shape::Shape;
use nalgebra::{Isometry3, Vector3};
use std::sync::Arc;
use wide::f64x4;

/// One obstacle, stored for the sphere tests: its constants in `f64` for the scalar check
/// (`S = f64`), and splatted for the lanes ([`Lane::Stored`], [`Obstacle::splatted`]).
#[derive(Clone, Debug)]
pub(crate) enum Obstacle<S = f64> {
    Sphere {
        c: [S; 3],
        r: S,
    },
    /// A box whose axes are the frame's.
    AlignedBox {
        c: [S; 3],
        h: [S; 3],
    },
    /// A box turned about z only (MotionBenchMaker's are): `x` and `y` are the horizontal
    /// components of its first two axes, its third is +-z.
    YawBox {
        c: [S; 3],
        x: [S; 2],
        y: [S; 2],
        h: [S; 3],
    },
    /// A turned box: `axes[i]` is its i-th axis in the scene frame.
    Box {
        c: [S; 3],
        axes: [[S; 3]; 3],
        h: [S; 3],
    },
    /// Segment from `a` along `ab`; `inv_len2` is 1 / |ab|^2 (0 for a point).
    Capsule {
        a: [S; 3],
        ab: [S; 3],
        inv_len2: S,
        r: S,
    },
    /// A cylinder whose axis is +-z: centre, radius, half length.
    UprightCylinder {
        c: [S; 3],
        r: S,
        h: S,
    },
    /// Centre, unit axis, radius, half length.
    Cylinder {
        c: [S; 3],
        u: [S; 3],
        r: S,
        h: S,
    },
    /// Balls about the points of a cloud, found through its grid.
    Cloud(Arc<PointCloud>),
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl Obstacle {
    /// The obstacle for a scene shape; hulls become their bounding box (conservative).
    pub(crate) fn from_shape(shape: &Shape, pose: &Isometry3<f64>) -> Obstacle {
        let c = arr(&pose.translation.vector);
        let axis = |i: usize| arr(&(pose.rotation * Vector3::ith(i, 1.0)));
        match shape {
            Shape::Sphere { radius } => Obstacle::Sphere { c, r: *radius },
            Shape::Cuboid { half_extents } => boxed(pose, arr(half_extents)),
            Shape::Capsule {
                radius,
                half_length,
            } => {
                let u = axis(2);
                let a = [
                    c[0] - u[0] * half_length,
                    c[1] - u[1] * half_length,
                    c[2] - u[2] * half_length,
                ];
                let ab = [
                    2.0 * half_length * u[0],
                    2.0 * half_length * u[1],
                    2.0 * half_length * u[2],
                ];
                let len2 = dot3(ab, ab);
                let inv_len2 = if len2 > 0.0 { 1.0 / len2 } else { 0.0 };
                Obstacle::Capsule {
                    a,
                    ab,
                    inv_len2,
                    r: *radius,
                }
            }
            Shape::Cylinder {
                radius,
                half_length,
            } => {
                let u = axis(2);
                match u[0] == 0.0 && u[1] == 0.0 {
                    true => Obstacle::UprightCylinder {
                        c,
                        r: *radius,
                        h: *half_length,
                    },
                    false => Obstacle::Cylinder {
                        c,
                        u,
                        r: *radius,
                        h: *half_length,
                    },
                }
            }
            Shape::ConvexHull { .. } | Shape::TriMesh { .. } => {
                let (lo, hi) = shape.local_aabb();
                let centre = pose * nalgebra::center(&lo, &hi);
                let shifted = Isometry3::from_parts(centre.into(), pose.rotation);
                boxed(&shifted, arr(&(0.5 * (hi - lo))))
            }
        }
    }

    /// The same obstacle with every constant splatted for the lanes (`F8::splat`, so a lane
    /// test reads the values the scalar `T::splat` would give).
    pub(crate) fn splatted(&self) -> Obstacle<F8> {
        let v = |x: f64| F8::splat(x);
        let v2 = |a: [f64; 2]| a.map(v);
        let v3 = |a: [f64; 3]| a.map(v);
        match self {
            Obstacle::Sphere { c, r } => Obstacle::Sphere {
                c: v3(*c),
                r: v(*r),
            },
            Obstacle::AlignedBox { c, h } => Obstacle::AlignedBox {
                c: v3(*c),
                h: v3(*h),
            },
            Obstacle::YawBox { c, x, y, h } => Obstacle::YawBox {
                c: v3(*c),
                x: v2(*x),
                y: v2(*y),
                h: v3(*h),
            },
            Obstacle::Box { c, axes, h } => Obstacle::Box {
                c: v3(*c),
                axes: axes.map(v3),
                h: v3(*h),
            },
            Obstacle::Capsule { a, ab, inv_len2, r } => Obstacle::Capsule {
                a: v3(*a),
                ab: v3(*ab),
                inv_len2: v(*inv_len2),
                r: v(*r),
            },
            Obstacle::UprightCylinder { c, r, h } => Obstacle::UprightCylinder {
                c: v3(*c),
                r: v(*r),
                h: v(*h),
            },
            Obstacle::Cylinder { c, u, r, h } => Obstacle::Cylinder {
                c: v3(*c),
                u: v3(*u),
                r: v(*r),
                h: v(*h),
            },
            Obstacle::Cloud(cloud) => Obstacle::Cloud(Arc::clone(cloud)),
        }
    }

    /// Distance from the point `p` to the obstacle (zero inside).
    pub(crate) fn distance(&self, p: [f64; 3]) -> f64 {
        // With a zero radius, excess is dist^2 for the boxes and cylinders, and
        // |p - core|^2 - r^2 for the round shapes.
        match self {
            Obstacle::Sphere { r, .. } | Obstacle::Capsule { r, .. } => {
                let core = (self.excess(p, 0.0) + r * r).max(0.0).sqrt();
                (core - r).max(0.0)
            }
            Obstacle::Cloud(cloud) => cloud.distance(&p.into()),
            _ => self.excess(p, 0.0).max(0.0).sqrt(),
        }
    }

    /// Axis-aligned bounding box (min, max).
    pub(crate) fn aabb(&self) -> ([f64; 3], [f64; 3]) {
        let (c, half) = match self {
            Obstacle::Cloud(cloud) => {
                let (lo, hi) = cloud.aabb();
                return (lo.into(), hi.into());
            }
            Obstacle::Sphere { c, r } => (*c, [*r; 3]),
            Obstacle::AlignedBox { c, h } => (*c, *h),
            Obstacle::YawBox { c, x, y, h } => (
                *c,
                [
                    x[0].abs() * h[0] + y[0].abs() * h[1],
                    x[1].abs() * h[0] + y[1].abs() * h[1],
                    h[2],
                ],
            ),
            Obstacle::Box { c, axes, h } => (
                *c,
                std::array::from_fn(|k| (0..3).map(|i| axes[i][k].abs() * h[i]).sum()),
            ),
            Obstacle::Capsule { a, ab, r, .. } => {
                let c = std::array::from_fn(|k| a[k] + 0.5 * ab[k]);
                (c, std::array::from_fn(|k| 0.5 * ab[k].abs() + r))
            }
            Obstacle::UprightCylinder { c, r, h } => (*c, [*r, *r, *h]),
            Obstacle::Cylinder { c, u, r, h } => {
                // Extent along k: h |u_k| for the axis plus r sqrt(1 - u_k^2) for the disc.
                (
                    *c,
                    std::array::from_fn(|k| {
                        h * u[k].abs() + r * (1.0 - u[k] * u[k]).max(0.0).sqrt()
                    }),
                )
            }
        };
        (
            std::array::from_fn(|k| c[k] - half[k]),
            std::array::from_fn(|k| c[k] + half[k]),
        )
    }
}

impl<S: Copy> Obstacle<S> {
    /// `dist(p, obstacle)^2 - r^2` or an equivalent whose sign is the same: at most zero
    /// when the ball of radius `r` at `p` touches the obstacle.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(crate) fn excess<T: Lane<Stored = S>>(&self, p: P3<T>, r: T) -> T {
        match self {
            Obstacle::Sphere { c, r: rc } => {
                let d = sub3(p, load3(*c));
                let reach = r + T::load(*rc);
                excess_of(dot3(d, d), reach)
            }
            // Functions, not closures, for the per-axis terms: a closure can be left out of
            // line, and then it runs without the batch's AVX2.
            Obstacle::AlignedBox { c, h } => {
                let d = sub3(p, load3(*c));
                let (x, y, z) = (beyond(d[0], h[0]), beyond(d[1], h[1]), beyond(d[2], h[2]));
                excess_of(dot3([x, y, z], [x, y, z]), r)
            }
            Obstacle::YawBox { c, x, y, h } => {
                let d = sub3(p, load3(*c));
                let (u, v) = (
                    d[1].mul_add(T::load(x[1]), d[0] * T::load(x[0])),
                    d[1].mul_add(T::load(y[1]), d[0] * T::load(y[0])),
                );
                let (x, y, z) = (beyond(u, h[0]), beyond(v, h[1]), beyond(d[2], h[2]));
                excess_of(dot3([x, y, z], [x, y, z]), r)
            }
            Obstacle::Box { c, axes, h } => {
                let d = sub3(p, load3(*c));
                let (x, y, z) = (
                    beyond(dot3(d, load3(axes[0])), h[0]),
                    beyond(dot3(d, load3(axes[1])), h[1]),
                    beyond(dot3(d, load3(axes[2])), h[2]),
                );
                excess_of(dot3([x, y, z], [x, y, z]), r)
            }
            Obstacle::Capsule {
                a,
                ab,
                inv_len2,
                r: rc,
            } => {
                let (a, ab) = (load3(*a), load3(*ab));
                let ap = sub3(p, a);
                let t = (dot3(ap, ab) * T::load(*inv_len2))
                    .max(T::splat(0.0))
                    .min(T::splat(1.0));
                let d = [
                    (-ab[0]).mul_add(t, ap[0]),
                    (-ab[1]).mul_add(t, ap[1]),
                    (-ab[2]).mul_add(t, ap[2]),
                ];
                let reach = r + T::load(*rc);
                excess_of(dot3(d, d), reach)
            }
            Obstacle::UprightCylinder { c, r: rc, h } => {
                let d = sub3(p, load3(*c));
                let radial = d[1].mul_add(d[1], d[0] * d[0]).sqrt();
                let dr = (radial - T::load(*rc)).max(T::splat(0.0));
                let dz = (d[2].abs() - T::load(*h)).max(T::splat(0.0));
                excess_of(dz.mul_add(dz, dr * dr), r)
            }
            Obstacle::Cylinder { c, u, r: rc, h } => {
                let d = sub3(p, load3(*c));
                let z = dot3(d, load3(*u));
                let radial = (-z).mul_add(z, dot3(d, d)).max(T::splat(0.0)).sqrt();
                let dr = (radial - T::load(*rc)).max(T::splat(0.0));
                let dz = (z.abs() - T::load(*h)).max(T::splat(0.0));
                excess_of(dz.mul_add(dz, dr * dr), r)
            }
            Obstacle::Cloud(cloud) => cloud_excess(cloud, p, r),
        }
    }
}

/// `d2 - r^2`: how far a squared distance `d2` exceeds the squared reach `r` (in `f64`,
/// rounded as `d2 - r * r` is).
#[cfg_attr(not(debug_assertions), inline(always))]
pub(crate) fn excess_of<T: Lane>(d2: T, r: T) -> T {
    (-r).mul_add(r, d2)
}

/// How far `v` lies beyond the half extent `h` (zero within it).
#[cfg_attr(not(debug_assertions), inline(always))]
fn beyond<T: Lane>(v: T, h: T::Stored) -> T {
    (v.abs() - T::load(h)).max(T::splat(0.0))
}

/// `min over points q of |p - q|^2 - (r + r_cloud)^2`, lane by lane: the points come from
/// the grid cells around every lane's ball, and the scan stops once every lane touches.
#[cfg_attr(not(debug_assertions), inline(always))]
fn cloud_excess<T: Lane>(cloud: &PointCloud, p: P3<T>, r: T) -> T {
    let reach = r + T::splat(cloud.radius());
    let bound = reach.lane_max();
    let lo = std::array::from_fn(|k| p[k].lane_min() - bound);
    let hi = std::array::from_fn(|k| p[k].lane_max() + bound);
    let all = T::splat(-1.0).hit_mask();
    // Far beyond any scene, and finite in f32.
    let mut best = T::splat(1e30);
    // Loops, not a visitor closure: everything must inline into the batch's AVX2 copy.
    for row in cloud.rows(lo, hi) {
        for q in row {
            let d = sub3(p, splat3(*q));
            best = best.min(excess_of(dot3(d, d), reach));
            if best.hit_mask() == all {
                return best;
            }
        }
    }
    best
}

fn boxed(pose: &Isometry3<f64>, h: [f64; 3]) -> Obstacle {
    let c = arr(&pose.translation.vector);
    if pose.rotation.angle() == 0.0 {
        return Obstacle::AlignedBox { c, h };
    }
    let axes: [[f64; 3]; 3] = std::array::from_fn(|i| arr(&(pose.rotation * Vector3::ith(i, 1.0))));
    // Only exact zeros: the special form must be the same box, not a close one.
    if axes[0][2] == 0.0 && axes[1][2] == 0.0 && axes[2][0] == 0.0 && axes[2][1] == 0.0 {
        let (x, y) = ([axes[0][0], axes[0][1]], [axes[1][0], axes[1][1]]);
        return Obstacle::YawBox { c, x, y, h };
    }
    Obstacle::Box { c, axes, h }
}

/// The obstacles of a scene, with a tree over their boxes.
#[derive(Clone, Debug)]
pub(crate) struct World {
    pub(crate) obstacles: Vec<Obstacle>,
    /// The same obstacles splatted for the lanes ([`Obstacle::splatted`]).
    pub(crate) lanes: Vec<Obstacle<F8>>,
    tree: Tree4,
    /// In a scene of at most [`FLAT`] obstacles, their boxes eight to a chunk: one pass
    /// of vector compares over them all costs less than the tree's walk (and none of its
    /// hard-to-predict branches). Empty in larger scenes.
    flat: Vec<FlatBoxes>,
}

/// Scenes of at most this many obstacles are searched without the tree
/// (MotionBenchMaker's have 7 to 12).
const FLAT: usize = 32;

/// The boxes of up to eight obstacles, lane `i` the `8 c + i`-th obstacle's, in `f32`
/// rounded outwards so that no box shrinks; unused lanes hold empty boxes.
#[derive(Clone, Debug)]
struct FlatBoxes {
    lo: [F8; 3],
    hi: [F8; 3],
}

/// Bit i set where box `a` (the same box in every lane) and the `i`-th box of `b` lie
/// apart: on some axis, one lies beyond the other (false for NaN). [`Lane::apart_bits`]'s
/// element loops.
#[cfg_attr(not(debug_assertions), inline(always))]
pub(crate) fn apart_bits(a: ([F8; 3], [F8; 3]), b: (&[F8; 3], &[F8; 3])) -> u32 {
    let ((alo, ahi), (blo, bhi)) = (a, b);
    let mut apart = ahi[0].simd_lt(blo[0]) | bhi[0].simd_lt(alo[0]);
    for k in 1..3 {
        apart = apart | ahi[k].simd_lt(blo[k]) | bhi[k].simd_lt(alo[k]);
    }
    apart.bitmask()
}

/// The largest `f32` at most `x` (NaN stays NaN).
fn f32_down(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) > x { f.next_down() } else { f }
}

/// The smallest `f32` at least `x` (NaN stays NaN).
fn f32_up(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) < x { f.next_up() } else { f }
}

impl FlatBoxes {
    fn new(boxes: &[Aabb]) -> Vec<FlatBoxes> {
        boxes
            .chunks(LANES)
            .map(|chunk| {
                let mut flat = FlatBoxes {
                    lo: [F8([f32::INFINITY; LANES]); 3],
                    hi: [F8([f32::NEG_INFINITY; LANES]); 3],
                };
                for (i, (lo, hi)) in chunk.iter().enumerate() {
                    for k in 0..3 {
                        flat.lo[k].0[i] = f32_down(lo[k]);
                        flat.hi[k].0[i] = f32_up(hi[k]);
                    }
                }
                flat
            })
            .collect()
    }
}

impl World {
    pub(crate) fn new(scene: &Scene) -> World {
        let obstacles: Vec<Obstacle> = scene
            .objects()
            .iter()
            .enumerate()
            .map(|(i, o)| match scene.shared_cloud(i) {
                Some(cloud) => Obstacle::Cloud(Arc::clone(cloud)),
                None => Obstacle::from_shape(&o.primitive.shape, &o.primitive.pose),
            })
            .collect();
        let boxes: Vec<_> = obstacles.iter().map(Obstacle::aabb).collect();
        World {
            tree: Tree4::new(&boxes),
            flat: match boxes.len() <= FLAT {
                true => FlatBoxes::new(&boxes),
                false => Vec::new(),
            },
            lanes: obstacles.iter().map(Obstacle::splatted).collect(),
            obstacles,
        }
    }
}

impl World {
    /// Calls `visit` with every obstacle whose box meets the box `lo..hi` (and perhaps one
    /// that misses it by less than `f32` rounding), until it returns true; returns whether
    /// it did. A NaN bound does not filter on its axis (as in the tree).
    /// The lanes `T` of the caller run the flat scenes' box tests (in the batch's AVX2 copy,
    /// its AVX registers).
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(crate) fn near<T: Lane>(
        &self,
        lo: [f64; 3],
        hi: [f64; 3],
        mut visit: impl FnMut(usize) -> bool,
    ) -> bool {
        if self.flat.is_empty() {
            return self.tree.query(lo, hi, visit);
        }
        let (qlo, qhi) = (
            lo.map(|v| F8([f32_down(v); LANES])),
            hi.map(|v| F8([f32_up(v); LANES])),
        );
        for (c, chunk) in self.flat.iter().enumerate() {
            let mut bits = !T::apart_bits((qlo, qhi), (&chunk.lo, &chunk.hi)) & LANE_BITS;
            while bits != 0 {
                let i = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let o = c * LANES + i;
                if o < self.obstacles.len() && visit(o) {
                    return true;
                }
            }
        }
        false
    }
}

const EMPTY: u32 = u32::MAX;
const LEAF: u32 = 1 << 31;

/// One node: the boxes of up to four children, side by side for one SIMD test.
#[derive(Clone, Debug)]
struct Node {
    lo: [[f64; 4]; 3],
    hi: [[f64; 4]; 3],
    /// A node index, `LEAF | obstacle`, or `EMPTY`.
    child: [u32; 4],
}

/// A 4-ary bounding-box tree built top-down by median splits.
#[derive(Clone, Debug, Default)]
pub(crate) struct Tree4 {
    nodes: Vec<Node>,
    depth: usize,
    leaves: usize,
}

/// Deepest tree the query's fixed stack (three waiting siblings a level) can walk.
const MAX_DEPTH: usize = 10;
const STACK: usize = 3 * MAX_DEPTH + 1;

type Aabb = ([f64; 3], [f64; 3]);

impl Tree4 {
    pub(crate) fn new(boxes: &[Aabb]) -> Tree4 {
        let mut tree = Tree4 {
            leaves: boxes.len(),
            ..Tree4::default()
        };
        let mut items: Vec<usize> = (0..boxes.len()).collect();
        if !items.is_empty() {
            tree.depth = tree.build(boxes, &mut items).1;
        }
        tree
    }

    /// Builds the node for `items` and returns its index and the subtree's depth.
    fn build(&mut self, boxes: &[Aabb], items: &mut [usize]) -> (u32, usize) {
        let index = self.nodes.len();
        self.nodes.push(Node {
            lo: [[f64::INFINITY; 4]; 3],
            hi: [[f64::NEG_INFINITY; 4]; 3],
            child: [EMPTY; 4],
        });
        sort_along_widest_axis(boxes, items);
        let chunk = items.len().div_ceil(4).max(1);
        let mut depth = 1;
        for (slot, group) in items.chunks_mut(chunk).enumerate() {
            let (lo, hi) = union(boxes, group);
            let child = if group.len() == 1 {
                LEAF | group[0] as u32
            } else {
                let (child, below) = self.build(boxes, group);
                depth = depth.max(below + 1);
                child
            };
            let node = &mut self.nodes[index];
            node.child[slot] = child;
            for k in 0..3 {
                (node.lo[k][slot], node.hi[k][slot]) = (lo[k], hi[k]);
            }
        }
        (index as u32, depth)
    }

    /// Calls `visit` with every obstacle whose box meets the box `lo..hi`, until it returns
    /// true; returns whether it did.
    #[cfg_attr(not(debug_assertions), inline(always))]
    pub(crate) fn query(
        &self,
        lo: [f64; 3],
        hi: [f64; 3],
        mut visit: impl FnMut(usize) -> bool,
    ) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        if self.depth > MAX_DEPTH {
            // Too deep for the fixed stack (millions of obstacles): visit them all (a loop,
            // not `Iterator::any`, whose closure would stay out of the AVX2 copy).
            for o in 0..self.leaves {
                if visit(o) {
                    return true;
                }
            }
            return false;
        }
        let (qlo, qhi) = (lo.map(f64x4::splat), hi.map(f64x4::splat));
        let mut stack = [0u32; STACK];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            let mut overlap = f64x4::splat(f64::from_bits(u64::MAX));
            for k in 0..3 {
                let (nlo, nhi) = (f64x4::new(node.lo[k]), f64x4::new(node.hi[k]));
                overlap = overlap & nlo.simd_le(qhi[k]) & nhi.simd_ge(qlo[k]);
            }
            let mut bits = overlap.to_bitmask();
            while bits != 0 {
                let slot = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let child = node.child[slot];
                if child & LEAF != 0 {
                    if visit((child & !LEAF) as usize) {
                        return true;
                    }
                } else {
                    // Three siblings wait on each level at most: within STACK.
                    stack[top] = child;
                    top += 1;
                }
            }
        }
        false
    }
}

fn union(boxes: &[Aabb], items: &[usize]) -> Aabb {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for &i in items {
        for k in 0..3 {
            lo[k] = lo[k].min(boxes[i].0[k]);
            hi[k] = hi[k].max(boxes[i].1[k]);
        }
    }
    (lo, hi)
}

fn sort_along_widest_axis(boxes: &[Aabb], items: &mut [usize]) {
    let centre = |i: usize, k: usize| 0.5 * (boxes[i].0[k] + boxes[i].1[k]);
    let spread = |k: usize| {
        let (lo, hi) = items
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &i| {
                (lo.min(centre(i, k)), hi.max(centre(i, k)))
            });
        hi - lo
    };
    let axis = (0..3)
        .max_by(|&a, &b| spread(a).total_cmp(&spread(b)))
        .unwrap_or(0);
    items.sort_by(|&a, &b| centre(a, axis).total_cmp(&centre(b, axis)));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_boxes_find_exactly_the_overlapping_boxes() {
        use std::cmp::Ordering;
        // Boxes and queries on a grid of 1/64 m, exact in f32, so "exactly" is exact.
        let mut scene = Scene::new();
        for i in 0..13 {
            let x = f64::from(i) / 8.0;
            let shape = Shape::cuboid([1.0 / 64.0; 3]).unwrap();
            scene
                .add(
                    &format!("box {i}"),
                    crate::Primitive::at(shape, [x, 0.0, 0.0]),
                )
                .unwrap();
        }
        let world = World::new(&scene);
        assert_eq!(world.flat.len(), 2);
        for (lo, hi) in [
            ([0.25, -1.0, -1.0], [0.75, 1.0, 1.0]),
            (
                [0.25 + 1.0 / 64.0, 0.0, 0.0],
                [0.375 - 1.0 / 32.0, 0.0, 0.0],
            ),
            ([-1.0, -1.0, -1.0], [-0.5, 0.0, 0.0]),
            ([1.4, 0.0, f64::NAN], [1.6, 0.0, 0.0]),
        ] {
            let mut found = Vec::new();
            world.near::<f64>(lo, hi, |i| {
                found.push(i);
                false
            });
            let expected: Vec<usize> = (0..13)
                .filter(|&i| {
                    let (l, h) = world.obstacles[i].aabb();
                    // A NaN bound filters nothing: it is never beyond a box.
                    let beyond = |a: f64, b: f64| a.partial_cmp(&b) == Some(Ordering::Greater);
                    (0..3).all(|k| !beyond(l[k], hi[k]) && !beyond(lo[k], h[k]))
                })
                .collect();
            assert_eq!(found, expected, "{lo:?} {hi:?}");
        }
        let mut first = None;
        assert!(world.near::<f64>([0.0; 3], [2.0; 3], |i| {
            first = Some(i);
            true
        }));
        assert_eq!(first, Some(0));
    }

    #[test]
    fn tree_finds_exactly_the_overlapping_boxes() {
        let boxes: Vec<Aabb> = (0..37)
            .map(|i| {
                let x = f64::from(i) * 0.1;
                ([x, 0.0, 0.0], [x + 0.05, 0.05, 0.05])
            })
            .collect();
        let tree = Tree4::new(&boxes);
        for (lo, hi) in [
            ([0.32, 0.0, 0.0], [0.71, 1.0, 1.0]),
            ([-1.0, -1.0, -1.0], [-0.5, 0.0, 0.0]),
        ] {
            let mut found = Vec::new();
            tree.query(lo, hi, |i| {
                found.push(i);
                false
            });
            found.sort();
            let expected: Vec<usize> = (0..boxes.len())
                .filter(|&i| (0..3).all(|k| boxes[i].0[k] <= hi[k] && boxes[i].1[k] >= lo[k]))
                .collect();
            assert_eq!(found, expected);
        }
    }

    /// The yawed box and the upright cylinder are the general box and cylinder, with the
    /// zero terms left out: the same excess and box at points all around them.
    #[test]
    fn upright_forms_equal_the_general_ones() {
        let pose = Isometry3::new(Vector3::new(0.4, -0.2, 0.3), Vector3::z() * 0.7);
        let tilted = pose * Isometry3::rotation(Vector3::x() * 0.3);
        let kept = Obstacle::from_shape(&Shape::cuboid([0.1, 0.2, 0.05]).unwrap(), &tilted);
        assert!(matches!(kept, Obstacle::Box { .. }), "{kept:?}");
        let shapes = [
            (Shape::cuboid([0.1, 0.2, 0.05]).unwrap(), pose),
            (Shape::cylinder(0.08, 0.15).unwrap(), pose),
        ];
        for (shape, pose) in &shapes {
            let fast = Obstacle::from_shape(shape, pose);
            let axes = std::array::from_fn(|i| arr(&(pose.rotation * Vector3::ith(i, 1.0))));
            let c = arr(&pose.translation.vector);
            let general = match (shape, &fast) {
                (Shape::Cuboid { half_extents }, Obstacle::YawBox { .. }) => Obstacle::Box {
                    c,
                    axes,
                    h: arr(half_extents),
                },
                (
                    Shape::Cylinder {
                        radius,
                        half_length,
                    },
                    Obstacle::UprightCylinder { .. },
                ) => Obstacle::Cylinder {
                    c,
                    u: axes[2],
                    r: *radius,
                    h: *half_length,
                },
                _ => panic!("{pose:?} gave {fast:?}"),
            };
            for i in 0..500 {
                let t = f64::from(i);
                let p = [
                    0.4 + 0.3 * (t * 0.37).sin(),
                    -0.2 + 0.3 * (t * 0.91).cos(),
                    0.3 + 0.3 * (t * 0.53).sin(),
                ];
                let (a, b) = (fast.excess(p, 0.02), general.excess(p, 0.02));
                assert!((a - b).abs() < 1e-12, "{fast:?} at {p:?}: {a} vs {b}");
            }
            let (lo, hi) = (fast.aabb(), general.aabb());
            for k in 0..3 {
                assert!((lo.0[k] - hi.0[k]).abs() < 1e-15 && (lo.1[k] - hi.1[k]).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn excess_signs_match_distances() {
        let obstacles = [
            Obstacle::Sphere {
                c: [0.0; 3],
                r: 0.5,
            },
            Obstacle::AlignedBox {
                c: [0.0; 3],
                h: [0.5; 3],
            },
            Obstacle::Cylinder {
                c: [0.0; 3],
                u: [0.0, 0.0, 1.0],
                r: 0.5,
                h: 0.5,
            },
            Obstacle::Capsule {
                a: [0.0, 0.0, -0.5],
                ab: [0.0, 0.0, 1.0],
                inv_len2: 1.0,
                r: 0.5,
            },
        ];
        for o in &obstacles {
            // Along x every one of them ends at 0.5.
            assert!((o.distance([0.8, 0.0, 0.0]) - 0.3).abs() < 1e-12, "{o:?}");
            assert!(o.excess([0.8, 0.0, 0.0], 0.31) < 0.0 && o.excess([0.8, 0.0, 0.0], 0.29) > 0.0);
            assert_eq!(o.distance([0.1, 0.1, 0.1]), 0.0);
        }
    }

    #[test]
    fn splatted_obstacles_answer_as_the_scalar_ones() {
        use nalgebra::{Translation3, UnitQuaternion};
        let turned = |roll: f64, yaw: f64| {
            Isometry3::from_parts(
                Translation3::new(0.2, -0.1, 0.3),
                UnitQuaternion::from_euler_angles(roll, 0.0, yaw),
            )
        };
        let shapes = [
            (Shape::Sphere { radius: 0.2 }, turned(0.0, 0.0)),
            (Shape::cuboid([0.1, 0.2, 0.3]).unwrap(), turned(0.0, 0.0)),
            (Shape::cuboid([0.1, 0.2, 0.3]).unwrap(), turned(0.0, 0.7)),
            (Shape::cuboid([0.1, 0.2, 0.3]).unwrap(), turned(0.4, 0.7)),
            (Shape::capsule(0.1, 0.2).unwrap(), turned(0.4, 0.7)),
            (Shape::cylinder(0.1, 0.2).unwrap(), turned(0.0, 0.7)),
            (Shape::cylinder(0.1, 0.2).unwrap(), turned(0.4, 0.7)),
        ];
        let kinds: Vec<Obstacle> = shapes
            .iter()
            .map(|(s, pose)| Obstacle::from_shape(s, pose))
            .collect();
        // Every stored form is covered: aligned and turned boxes, upright and turned cylinders.
        assert!(matches!(kinds[1], Obstacle::AlignedBox { .. }));
        assert!(matches!(kinds[2], Obstacle::YawBox { .. }));
        assert!(matches!(kinds[3], Obstacle::Box { .. }));
        assert!(matches!(kinds[5], Obstacle::UprightCylinder { .. }));
        assert!(matches!(kinds[6], Obstacle::Cylinder { .. }));
        let point = |i: usize, k: usize| 0.25 + 0.6 * (((i * 7 + k * 3) % 11) as f64 / 10.0 - 0.5);
        for o in &kinds {
            let lanes = o.splatted();
            for i in 0..40 {
                let p: [f64; 3] = std::array::from_fn(|k| point(i, k));
                let r = 0.02 + 0.01 * (i % 5) as f64;
                let scalar = o.excess(p, r);
                let lane = lanes.excess(splat3::<F8>(p), F8::splat(r));
                for x in lane.0 {
                    // The same answer in f32: equal signs wherever f32 rounding cannot flip one.
                    assert!(
                        (f64::from(x) - scalar).abs() <= 1e-5 * (1.0 + scalar.abs()),
                        "{o:?} {p:?}"
                    );
                }
            }
        }
    }
}
