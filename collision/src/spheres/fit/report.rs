//! Measures of a sphere set against the solid it covers.

use super::sample::dist;
use super::solid::{P, Solid};

/// `n` nearly even directions (a Fibonacci sphere).
fn directions(n: usize) -> impl Iterator<Item = P> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n).map(move |i| {
        let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
        let r = (1.0 - z * z).sqrt();
        let phi = golden * i as f64;
        [r * phi.cos(), r * phi.sin(), z]
    })
}

/// How far the ball reaches beyond the solid: the largest distance to the solid over
/// `n` points on its surface and as many on the shells at 1/2 and 3/4 of its radius.
pub(crate) fn sphere_overshoot(solid: &Solid, (c, r): (P, f64), n: usize) -> f64 {
    let mut worst = 0.0f64;
    for shell in [1.0, 0.75, 0.5] {
        for d in directions(n) {
            let p = std::array::from_fn(|k| c[k] + shell * r * d[k]);
            worst = worst.max(solid.distance(p));
        }
    }
    worst
}

/// The union's volume over the solid's, both counted on one grid of about `cells` points
/// along the longest side of the box around solid and spheres.
pub(crate) fn volume_ratio(solid: &Solid, spheres: &[(P, f64)], cells: usize) -> f64 {
    let (mut lo, mut hi) = (solid.lo, solid.hi);
    for (c, r) in spheres {
        for k in 0..3 {
            lo[k] = lo[k].min(c[k] - r);
            hi[k] = hi[k].max(c[k] + r);
        }
    }
    let step = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max) / cells as f64;
    let n: [usize; 3] = std::array::from_fn(|k| ((hi[k] - lo[k]) / step).ceil() as usize);
    let (mut in_spheres, mut in_solid) = (0usize, 0usize);
    for i in 0..n[0] {
        for j in 0..n[1] {
            for k in 0..n[2] {
                let f = [i, j, k];
                let p: P = std::array::from_fn(|a| {
                    lo[a] + (f[a] as f64 + 0.5) * step + 1.1e-7 * (a + 1) as f64
                });
                in_spheres += usize::from(spheres.iter().any(|s| dist(p, s.0) <= s.1));
                in_solid += usize::from(solid.inside(p));
            }
        }
    }
    in_spheres as f64 / in_solid.max(1) as f64
}

/// Number of `points` in no sphere.
pub(crate) fn misses(points: &[P], spheres: &[(P, f64)]) -> usize {
    points
        .iter()
        .filter(|&&p| !spheres.iter().any(|s| dist(p, s.0) <= s.1))
        .count()
}
