//! The surface as points to cover: every mesh vertex, and the corners of every triangle's
//! pieces no longer than the requested spacing; and the exact check that whole
//! triangles lie in the union of the spheres, growing a sphere where a sliver between
//! grid points is left out.

use super::solid::{P, Solid};
use std::collections::HashSet;

/// Points on the surface, each once (grid points that triangles share are merged).
pub(crate) struct Samples {
    pub(crate) points: Vec<P>,
}

/// Calls `f` with the pieces of triangle `t`: halves along the longest edge until no
/// edge is longer than `spacing` (so a long thin triangle gives a row of pieces, not a
/// grid). `onto` moves each new corner (onto a curved primitive's true surface).
fn pieces(t: [P; 3], spacing: f64, onto: &dyn Fn(P) -> P, f: &mut dyn FnMut([P; 3])) {
    let lengths = [dist(t[0], t[1]), dist(t[1], t[2]), dist(t[2], t[0])];
    let (e, longest) = (0..3)
        .map(|e| (e, lengths[e]))
        .fold((0, 0.0), |best, x| if x.1 > best.1 { x } else { best });
    if longest <= spacing || !longest.is_finite() {
        f(t);
        return;
    }
    let (a, b, c) = (t[e], t[(e + 1) % 3], t[(e + 2) % 3]);
    let m = onto(std::array::from_fn(|k| 0.5 * (a[k] + b[k])));
    pieces([a, m, c], spacing, onto, f);
    pieces([m, b, c], spacing, onto, f);
}

/// Calls `f` with every piece of every triangle of `solid`.
pub(crate) fn for_each_piece(solid: &Solid, spacing: f64, f: &mut dyn FnMut([P; 3])) {
    for (t, curved) in &solid.triangles {
        let onto = |p: P| match curved {
            Some(part) => solid.onto_boundary(*part, p),
            None => p,
        };
        pieces(t.map(&onto), spacing, &onto, f);
    }
}

pub(crate) fn dist(a: P, b: P) -> f64 {
    let d: [f64; 3] = std::array::from_fn(|k| a[k] - b[k]);
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

impl Samples {
    /// The corners of `solid`'s pieces at `spacing` (every mesh vertex among them); points
    /// of curved primitives lie on their true surface.
    pub(crate) fn new(solid: &Solid, spacing: f64) -> Samples {
        let mut seen: HashSet<[i64; 3]> = HashSet::new();
        let mut points = Vec::new();
        // Merge points closer than a micrometre (shared edges give the same points up to
        // rounding).
        let key = |p: P| p.map(|x| (x * 1e6).round() as i64);
        for_each_piece(solid, spacing, &mut |t| {
            for p in t {
                if seen.insert(key(p)) {
                    points.push(p);
                }
            }
        });
        Samples { points }
    }
}

/// Grows spheres until every triangle of `solid` lies in their union, checked exactly: a
/// (sub-)triangle whose corners all lie in one sphere is covered (balls are convex);
/// otherwise it is cut into four, down to `depth` levels, and a leaf still in no single
/// sphere grows the sphere that needs the least growth to hold it. Returns the largest
/// growth.
pub(crate) fn close_gaps(solid: &Solid, spacing: f64, spheres: &mut [(P, f64)]) -> f64 {
    let mut grown = 0.0f64;
    for_each_piece(solid, spacing, &mut |t| {
        grown = grown.max(cover_piece(t, 6, spheres));
    });
    grown
}

fn holds(s: &(P, f64), t: &[P; 3]) -> bool {
    t.iter().all(|&p| dist(p, s.0) <= s.1)
}

/// Covers triangle `t` as [`close_gaps`] says; returns the growth it needed.
fn cover_piece(t: [P; 3], depth: usize, spheres: &mut [(P, f64)]) -> f64 {
    if spheres.iter().any(|s| holds(s, &t)) {
        return 0.0;
    }
    if depth == 0 {
        let need = |s: &(P, f64)| t.iter().map(|&p| dist(p, s.0)).fold(0.0, f64::max) - s.1;
        let Some(best) =
            (0..spheres.len()).min_by(|&a, &b| need(&spheres[a]).total_cmp(&need(&spheres[b])))
        else {
            return 0.0;
        };
        let growth = need(&spheres[best]).max(0.0);
        // A hair more than needed, so the check above passes despite rounding.
        spheres[best].1 += growth + 1e-12;
        return growth;
    }
    let mid = |a: P, b: P| -> P { std::array::from_fn(|k| 0.5 * (a[k] + b[k])) };
    let (ab, bc, ca) = (mid(t[0], t[1]), mid(t[1], t[2]), mid(t[2], t[0]));
    [[t[0], ab, ca], [ab, t[1], bc], [ca, bc, t[2]], [ab, bc, ca]]
        .into_iter()
        .map(|child| cover_piece(child, depth - 1, spheres))
        .fold(0.0, f64::max)
}
