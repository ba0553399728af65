//! Conservative sphere covers of primitives: every point of the primitive lies in some
//! sphere, and no sphere reaches further than a set overshoot beyond it (where the shape
//! allows; see each cover).

use crate::shape::Shape;
use nalgebra::{Isometry3, Point3, Vector3};

/// A sphere: centre and radius.
pub(crate) type Ball = ([f64; 3], f64);

/// Spheres covering `shape` at `pose`, in the pose's parent frame, each reaching at most
/// about `overshoot` beyond the shape, with at most `max_spheres` spheres per shape (past
/// that the spheres grow instead, still covering).
pub(crate) fn cover(
    shape: &Shape,
    pose: &Isometry3<f64>,
    overshoot: f64,
    max_spheres: usize,
) -> Vec<Ball> {
    let local = match shape {
        Shape::Sphere { radius } => vec![([0.0; 3], *radius)],
        Shape::Capsule {
            radius,
            half_length,
        } => capsule(*radius, *half_length, overshoot, max_spheres),
        Shape::Cuboid { half_extents } => grid(
            Point3::from(-half_extents),
            Point3::from(*half_extents),
            overshoot,
            max_spheres,
            |_, _| true,
        ),
        Shape::Cylinder {
            radius,
            half_length,
        } => {
            let (r, h) = (*radius, *half_length);
            let keep = |c: [f64; 3], e: [f64; 3]| {
                // Keep the cells whose rectangle in x-y comes within r of the axis.
                let dx = (c[0].abs() - e[0]).max(0.0);
                let dy = (c[1].abs() - e[1]).max(0.0);
                dx * dx + dy * dy <= r * r
            };
            grid(
                Point3::new(-r, -r, -h),
                Point3::new(r, r, h),
                overshoot,
                max_spheres,
                keep,
            )
        }
        // Meshes never get here: the sphere checker refuses them when it is built.
        Shape::ConvexHull { .. } | Shape::TriMesh { .. } => {
            let (lo, hi) = shape.local_aabb();
            grid(lo, hi, overshoot, max_spheres, |_, _| true)
        }
    };
    local
        .into_iter()
        .map(|(c, r)| {
            let p = pose * Point3::from(c);
            ([p.x, p.y, p.z], r)
        })
        .collect()
}

/// Spheres along the core segment, spaced `s` apart with radius `sqrt(r^2 + (s/2)^2)`:
/// a point within `r` of the segment is within `s/2` (along the axis) of a centre, so
/// within that radius of it.
fn capsule(r: f64, h: f64, overshoot: f64, max_spheres: usize) -> Vec<Ball> {
    if h == 0.0 {
        return vec![([0.0; 3], r)];
    }
    let reach = r + overshoot;
    let max_spacing = 2.0 * (reach * reach - r * r).sqrt();
    let gaps = ((2.0 * h / max_spacing).ceil() as usize).clamp(1, max_spheres.max(2) - 1);
    let spacing = 2.0 * h / gaps as f64;
    let radius = r.hypot(0.5 * spacing);
    (0..=gaps)
        .map(|i| ([0.0, 0.0, -h + spacing * i as f64], radius))
        .collect()
}

/// The box `lo..hi` cut into a grid of cells, each covered by the sphere through its
/// corners; cells are split along their longest side until a sphere sticks out of its
/// cell by at most `overshoot` beyond the cell's thinnest half extent. `keep` drops cells
/// (given centre and half extents) that miss the shape.
fn grid(
    lo: Point3<f64>,
    hi: Point3<f64>,
    overshoot: f64,
    max_spheres: usize,
    keep: impl Fn([f64; 3], [f64; 3]) -> bool,
) -> Vec<Ball> {
    let size: Vector3<f64> = hi - lo;
    let mut n = [1usize; 3];
    let half =
        |n: &[usize; 3]| -> [f64; 3] { std::array::from_fn(|k| 0.5 * size[k] / n[k] as f64) };
    loop {
        let e = half(&n);
        let radius = Vector3::from(e).norm();
        let thinnest = e.iter().copied().fold(f64::INFINITY, f64::min);
        let widest = (0..3).max_by(|&a, &b| e[a].total_cmp(&e[b])).unwrap_or(0);
        let mut next = n;
        next[widest] += 1;
        if radius - thinnest <= overshoot || next.iter().product::<usize>() > max_spheres {
            break;
        }
        n = next;
    }
    let e = half(&n);
    let radius = Vector3::from(e).norm();
    let mut balls = Vec::new();
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                let c = [
                    lo.x + e[0] * (2 * i + 1) as f64,
                    lo.y + e[1] * (2 * j + 1) as f64,
                    lo.z + e[2] * (2 * k + 1) as f64,
                ];
                if keep(c, e) {
                    balls.push((c, radius));
                }
            }
        }
    }
    balls
}

#[cfg(test)]
mod tests {
    use super::*;

    fn covered(balls: &[Ball], p: [f64; 3]) -> bool {
        balls.iter().any(|(c, r)| {
            let d = Vector3::new(p[0] - c[0], p[1] - c[1], p[2] - c[2]);
            d.norm() <= r + 1e-12
        })
    }

    #[test]
    fn capsule_cover_contains_the_capsule_surface() {
        let balls = capsule(0.06, 0.0715, 0.005, 64);
        for i in 0..=40 {
            let z = -0.0715 + 0.143 * f64::from(i) / 40.0;
            for a in 0..12 {
                let t = f64::from(a) * std::f64::consts::PI / 6.0;
                assert!(covered(&balls, [0.06 * t.cos(), 0.06 * t.sin(), z]));
            }
        }
        assert!(covered(&balls, [0.0, 0.0, 0.0715 + 0.06]));
        assert!(balls.iter().all(|(_, r)| *r <= 0.065 + 1e-12));
    }

    #[test]
    fn box_cover_contains_corners_and_respects_overshoot() {
        let (lo, hi) = (
            Point3::new(-0.03, -0.1, -0.033),
            Point3::new(0.03, 0.1, 0.033),
        );
        let balls = grid(lo, hi, 0.01, 64, |_, _| true);
        for corner in 0..8 {
            let pick = |bit: usize, a: f64, b: f64| if corner & bit == 0 { a } else { b };
            assert!(covered(
                &balls,
                [
                    pick(1, lo.x, hi.x),
                    pick(2, lo.y, hi.y),
                    pick(4, lo.z, hi.z)
                ]
            ));
        }
        let thinnest = 0.03;
        assert!(
            balls.iter().all(|(_, r)| *r - thinnest <= 0.01 + 1e-12),
            "{balls:?}"
        );
    }
}
