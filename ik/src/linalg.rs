//! Small dense kernels shared by the velocity and position solvers, generic over the
//! Jacobian's column count so the same code serves `Matrix6xX` and fixed `SMatrix<6, N>`.
//!
//! Every 6 x n solve goes through the 6 x 6 Gram matrix `J J^T`: for n >= 6 that is the
//! smaller system, it lives on the stack, and Cholesky or a 6 x 6 symmetric eigensolve on it
//! costs a fraction of an SVD of J (see the `solve` bench in `benches/ik`).

use nalgebra::{Cholesky, Dim, Matrix, Matrix6, Storage, SymmetricEigen, U6, Vector6};

/// `M J J^T M + (I - M)` for the row mask M: the Gram matrix of the constrained rows, with
/// free rows replaced by identity rows so it stays 6 x 6 and invertible there.
pub(crate) fn masked_gram<C: Dim, S: Storage<f64, U6, C>>(
    j: &Matrix<f64, U6, C, S>,
    mask: &[bool; 6],
) -> Matrix6<f64> {
    let mut a = Matrix6::zeros();
    for r in 0..6 {
        for c in r..6 {
            let v = if mask[r] && mask[c] {
                j.row(r).dot(&j.row(c))
            } else if r == c {
                1.0
            } else {
                0.0
            };
            a[(r, c)] = v;
            a[(c, r)] = v;
        }
    }
    a
}

/// `A^+ rhs` for a symmetric positive semi-definite A, dropping eigenvalues below
/// `rel_tol * max eigenvalue` (the pseudo-inverse of a rank-deficient Gram matrix).
pub(crate) fn pinv_solve_sym(a: &Matrix6<f64>, rhs: &Vector6<f64>, rel_tol: f64) -> Vector6<f64> {
    let eigen = SymmetricEigen::new(*a);
    let largest = eigen.eigenvalues.amax();
    let cutoff = (rel_tol * largest).max(f64::MIN_POSITIVE);
    let mut out = Vector6::zeros();
    for (i, &value) in eigen.eigenvalues.iter().enumerate() {
        if value > cutoff {
            let u = eigen.eigenvectors.column(i);
            out += u * (u.dot(rhs) / value);
        }
    }
    out
}

/// `(A + damping I)^-1 rhs` by Cholesky; `None` if it is not positive definite.
pub(crate) fn damped_solve(
    a: &Matrix6<f64>,
    damping: &Vector6<f64>,
    rhs: &Vector6<f64>,
) -> Option<Vector6<f64>> {
    let mut m = *a;
    for i in 0..6 {
        m[(i, i)] += damping[i];
    }
    Cholesky::new(m).map(|c| c.solve(rhs))
}

/// `out <- J^T y` into a slice of length n.
pub(crate) fn transpose_mul_into<C: Dim, S: Storage<f64, U6, C>>(
    j: &Matrix<f64, U6, C, S>,
    y: &Vector6<f64>,
    out: &mut [f64],
) {
    for (i, o) in out.iter_mut().enumerate() {
        *o = j.column(i).dot(y);
    }
}

/// `J x` for x a slice of length n.
pub(crate) fn mul_slice<C: Dim, S: Storage<f64, U6, C>>(
    j: &Matrix<f64, U6, C, S>,
    x: &[f64],
) -> Vector6<f64> {
    let mut out = Vector6::zeros();
    for (i, &xi) in x.iter().enumerate() {
        out += j.column(i) * xi;
    }
    out
}
