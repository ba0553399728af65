//! Flat-arena search trees: states in one `Vec<f64>` with stride `dof`, parent indices.

use crate::space::weighted_sq_wrapped;
use crate::{JointSpace, Path};

const ROOT: u32 = u32::MAX;

/// A tree of states. Nearest neighbour is a linear scan over the flat storage: at the
/// tree sizes these planners reach on arm problems (tens to a few thousand nodes) a scan
/// is a few nanoseconds per node, streams through memory, and costs nothing to insert
/// into, where a k-d tree pays for every insertion and pointer chasing.
#[derive(Debug, Clone, Default)]
pub(crate) struct Tree {
    dof: usize,
    states: Vec<f64>,
    parents: Vec<u32>,
}

impl Tree {
    /// Empties the tree (keeping its memory) and makes `root` its only node.
    pub(crate) fn reset(&mut self, root: &[f64]) {
        self.dof = root.len();
        self.states.clear();
        self.parents.clear();
        self.states.extend_from_slice(root);
        self.parents.push(ROOT);
    }

    /// Adds `q` as another root (a tree grown from several goals at once).
    pub(crate) fn push_root(&mut self, q: &[f64]) {
        self.states.extend_from_slice(q);
        self.parents.push(ROOT);
    }

    pub(crate) fn len(&self) -> usize {
        self.parents.len()
    }

    /// Adds `q` as a child of `parent`, returning the new node's index.
    pub(crate) fn push(&mut self, q: &[f64], parent: usize) -> usize {
        self.states.extend_from_slice(q);
        // Trees never approach 4 billion nodes: memory would run out first.
        self.parents.push(parent as u32);
        self.parents.len() - 1
    }

    pub(crate) fn state(&self, i: usize) -> &[f64] {
        &self.states[i * self.dof..(i + 1) * self.dof]
    }

    /// Parent of node `i` (`None` for the root).
    pub(crate) fn parent(&self, i: usize) -> Option<usize> {
        match self.parents[i] {
            ROOT => None,
            p => Some(p as usize),
        }
    }

    /// Index of the node nearest to `q` under the space's metric.
    pub(crate) fn nearest(&self, q: &[f64], space: &JointSpace) -> usize {
        let w_sq = space.weights_squared();
        if space.has_continuous() {
            return nearest_wrapped(&self.states, self.dof, q, w_sq, space.continuous());
        }
        // Fixed sizes let the compiler unroll the inner loop; the common arms get one.
        let unit = space.unit_weights();
        match self.dof {
            2 => nearest_fixed::<2>(&self.states, q, w_sq, unit),
            3 => nearest_fixed::<3>(&self.states, q, w_sq, unit),
            6 => nearest_fixed::<6>(&self.states, q, w_sq, unit),
            7 => nearest_fixed::<7>(&self.states, q, w_sq, unit),
            _ => nearest_dyn(&self.states, self.dof, q, w_sq),
        }
    }

    /// Appends the states from node `i` up to the root (in that order) to `path`.
    pub(crate) fn push_branch(&self, mut i: usize, path: &mut Path) {
        loop {
            path.push_unchecked(self.state(i));
            match self.parents[i] {
                ROOT => break,
                p => i = p as usize,
            }
        }
    }

    /// Appends the states from the root down to node `i` to `path`.
    pub(crate) fn push_branch_reversed(&self, i: usize, path: &mut Path) {
        let start = path.len();
        self.push_branch(i, path);
        let dof = self.dof;
        let flat = path.flat_mut();
        let tail = &mut flat[start * dof..];
        let n = tail.len() / dof;
        for k in 0..n / 2 {
            let (front, back) = tail.split_at_mut((n - 1 - k) * dof);
            front[k * dof..(k + 1) * dof].swap_with_slice(&mut back[..dof]);
        }
    }
}

fn nearest_fixed<const N: usize>(states: &[f64], q: &[f64], w_sq: &[f64], unit: bool) -> usize {
    let (Ok(q), Ok(w)) = (<&[f64; N]>::try_from(q), <&[f64; N]>::try_from(w_sq)) else {
        return nearest_dyn(states, N, q, w_sq);
    };
    // Unit weights (the default) skip a multiply a joint: `(1 * e) * e` is `e * e` exactly,
    // so the scan finds the same node.
    match unit {
        true => scan_fixed::<N, true>(states, q, w),
        false => scan_fixed::<N, false>(states, q, w),
    }
}

fn scan_fixed<const N: usize, const UNIT: bool>(
    states: &[f64],
    q: &[f64; N],
    w: &[f64; N],
) -> usize {
    let (mut best, mut best_d) = (0, f64::INFINITY);
    for (i, s) in states.chunks_exact(N).enumerate() {
        let mut d = 0.0;
        for k in 0..N {
            let e = s[k] - q[k];
            d += if UNIT { e * e } else { w[k] * e * e };
        }
        if d < best_d {
            best_d = d;
            best = i;
        }
    }
    best
}

fn nearest_dyn(states: &[f64], dof: usize, q: &[f64], w_sq: &[f64]) -> usize {
    let (mut best, mut best_d) = (0, f64::INFINITY);
    for (i, s) in states.chunks_exact(dof.max(1)).enumerate() {
        let d = crate::space::weighted_sq(s, q, w_sq);
        if d < best_d {
            best_d = d;
            best = i;
        }
    }
    best
}

/// The scan for spaces with continuous joints (the short way round on those).
fn nearest_wrapped(states: &[f64], dof: usize, q: &[f64], w_sq: &[f64], cont: &[bool]) -> usize {
    let (mut best, mut best_d) = (0, f64::INFINITY);
    for (i, s) in states.chunks_exact(dof.max(1)).enumerate() {
        let d = weighted_sq_wrapped(s, q, w_sq, cont);
        if d < best_d {
            best_d = d;
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_and_branches() {
        let mut t = Tree::default();
        t.reset(&[0.0, 0.0]);
        let a = t.push(&[1.0, 0.0], 0);
        let b = t.push(&[2.0, 0.0], a);
        let _ = t.push(&[0.0, 5.0], 0);
        let space = JointSpace::new(vec![-10.0; 2], vec![10.0; 2]).unwrap();
        assert_eq!(t.nearest(&[1.9, 0.2], &space), b);
        assert_eq!(t.nearest(&[0.0, 0.6], &space), 0);
        // With joint 1 continuous, 5.9 is 0.38 from 0 (through the seam): the root wins
        // over (0, 5).
        let wrapped = space.clone().with_continuous(vec![false, true]).unwrap();
        assert_eq!(t.nearest(&[0.0, 5.9], &space), 3);
        assert_eq!(t.nearest(&[0.0, 5.9], &wrapped), 0);
        let mut p = Path::new(2);
        t.push_branch_reversed(b, &mut p);
        assert_eq!(p.as_flat(), &[0.0, 0.0, 1.0, 0.0, 2.0, 0.0]);
        let mut p = Path::new(2);
        t.push_branch(b, &mut p);
        assert_eq!(p.as_flat(), &[2.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn fixed_and_dynamic_scans_agree() {
        let mut t = Tree::default();
        let mut x = 0.37_f64;
        let mut next = || {
            x = (x * 9301.0 + 0.49297).fract();
            x
        };
        let root: Vec<f64> = (0..7).map(|_| next()).collect();
        t.reset(&root);
        for i in 0..200 {
            let q: Vec<f64> = (0..7).map(|_| next()).collect();
            t.push(&q, i / 2);
        }
        let w = [1.0, 2.0, 0.5, 1.0, 1.0, 3.0, 1.0];
        let w_root: Vec<f64> = w.iter().map(|x: &f64| x.sqrt()).collect();
        let space = JointSpace::new(vec![-10.0; 7], vec![10.0; 7])
            .unwrap()
            .with_weights(w_root)
            .unwrap();
        // Unit weights take their own scan.
        let unit = JointSpace::new(vec![-10.0; 7], vec![10.0; 7]).unwrap();
        for _ in 0..50 {
            let q: Vec<f64> = (0..7).map(|_| next()).collect();
            for space in [&space, &unit] {
                assert_eq!(
                    t.nearest(&q, space),
                    nearest_dyn(&t.states, 7, &q, space.weights_squared())
                );
            }
        }
    }
}
