//! Which dense kernel to use for the 6 x 7 solves of velocity IK and damped least squares, and
//! the Panda position-IK solvers side by side with the `k` crate.
//!
//! `cargo bench --manifest-path benches/Cargo.toml -p reach-bench-ik --bench solve`
//!
//! The kernels all compute the damped least-squares step `dq = J^T (J J^T + l I)^-1 e` (or the
//! pseudo-inverse solution) on the same Panda Jacobians: nalgebra with the fixed-size
//! `SMatrix<6, 7>`, nalgebra with the run-time-sized `Matrix6xX` as reach-ik stores it (Gram
//! matrix by rank-one updates, 6 x 6 Cholesky on the stack), nalgebra's 7 x 7 normal equations,
//! and faer's dynamic matrices.

use criterion::{Criterion, criterion_group, criterion_main};
use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use nalgebra::{Cholesky, Matrix6, Matrix6xX, SMatrix, SVD, SymmetricEigen, Vector6};
use reach_bench_ik::{k_panda, poses, random_configurations, to_k};
use reach_ik::{IkSolver, LevenbergMarquardt, PandaIk, default_solver};
use reach_kinematics::robots;
use std::hint::black_box;
use std::sync::Arc;

const SAMPLES: usize = 256;
const DAMPING: f64 = 1e-4;

fn jacobians() -> Vec<SMatrix<f64, 6, 7>> {
    let chain = robots::panda();
    let mut data = chain.new_data();
    random_configurations(SAMPLES, 7)
        .iter()
        .map(|q| {
            let mut j = SMatrix::<f64, 6, 7>::zeros();
            chain.jacobian_into(q, &mut data, &mut j).expect("valid");
            j
        })
        .collect()
}

fn errors() -> Vec<Vector6<f64>> {
    random_configurations(SAMPLES, 8)
        .iter()
        .map(|q| Vector6::from_fn(|i, _| q[i] * 0.01))
        .collect()
}

fn dls_fixed(j: &SMatrix<f64, 6, 7>, e: &Vector6<f64>) -> SMatrix<f64, 7, 1> {
    let a = j * j.transpose() + Matrix6::identity() * DAMPING;
    let y = Cholesky::new(a).map(|c| c.solve(e)).unwrap_or_default();
    j.transpose() * y
}

fn dls_normal_7x7(j: &SMatrix<f64, 6, 7>, e: &Vector6<f64>) -> SMatrix<f64, 7, 1> {
    let a = j.transpose() * j + SMatrix::<f64, 7, 7>::identity() * DAMPING;
    Cholesky::new(a)
        .map(|c| c.solve(&(j.transpose() * e)))
        .unwrap_or_default()
}

fn dls_dynamic(j: &Matrix6xX<f64>, e: &Vector6<f64>, dq: &mut [f64]) {
    let mut a = Matrix6::identity() * DAMPING;
    for column in j.column_iter() {
        a.ger(1.0, &column, &column, 1.0);
    }
    let y = Cholesky::new(a).map(|c| c.solve(e)).unwrap_or_default();
    for (i, d) in dq.iter_mut().enumerate() {
        *d = j.column(i).dot(&y);
    }
}

fn dls_faer(j: &Mat<f64>, e: &Mat<f64>) -> Mat<f64> {
    let mut a = j * j.transpose();
    for i in 0..6 {
        a[(i, i)] += DAMPING;
    }
    let y = a
        .llt(Side::Lower)
        .map(|c| c.solve(e))
        .unwrap_or_else(|_| Mat::zeros(6, 1));
    j.transpose() * &y
}

fn pinv_gram_eigen(j: &SMatrix<f64, 6, 7>, e: &Vector6<f64>) -> SMatrix<f64, 7, 1> {
    let eigen = SymmetricEigen::new(j * j.transpose());
    let cutoff = 1e-12 * eigen.eigenvalues.amax();
    let mut y = Vector6::zeros();
    for (i, &v) in eigen.eigenvalues.iter().enumerate() {
        if v > cutoff {
            let u = eigen.eigenvectors.column(i);
            y += u * (u.dot(e) / v);
        }
    }
    j.transpose() * y
}

fn pinv_svd_fixed(j: &SMatrix<f64, 6, 7>, e: &Vector6<f64>) -> SMatrix<f64, 7, 1> {
    // The 7 x 6 transpose has more rows than columns, which nalgebra's SVD solve wants.
    let svd = SVD::new(j.transpose(), true, true);
    svd.pseudo_inverse(1e-12)
        .map(|p| p.transpose() * e)
        .unwrap_or_default()
}

fn pinv_faer(j: &Mat<f64>, e: &Mat<f64>) -> Mat<f64> {
    match j.thin_svd() {
        Ok(svd) => svd.pseudoinverse() * e,
        Err(_) => Mat::zeros(7, 1),
    }
}

fn kernels(c: &mut Criterion) {
    let js = jacobians();
    let es = errors();
    let dynamic: Vec<Matrix6xX<f64>> = js
        .iter()
        .map(|j| Matrix6xX::from_column_slice(j.as_slice()))
        .collect();
    let faer_js: Vec<Mat<f64>> = js
        .iter()
        .map(|j| Mat::from_fn(6, 7, |r, c| j[(r, c)]))
        .collect();
    let faer_es: Vec<Mat<f64>> = es.iter().map(|e| Mat::from_fn(6, 1, |r, _| e[r])).collect();
    agree(&js, &es, &dynamic, &faer_js, &faer_es);
    let mut group = c.benchmark_group("dls_6x7");
    let mut i = 0;
    let mut next = || {
        i = (i + 1) % SAMPLES;
        i
    };
    group.bench_function("nalgebra_fixed_6x6_gram", |b| {
        b.iter(|| {
            let k = next();
            black_box(dls_fixed(&js[k], &es[k]))
        })
    });
    group.bench_function("nalgebra_fixed_7x7_normal", |b| {
        b.iter(|| {
            let k = next();
            black_box(dls_normal_7x7(&js[k], &es[k]))
        })
    });
    let mut dq = [0.0; 7];
    group.bench_function("nalgebra_dynamic_6x6_gram (reach-ik)", |b| {
        b.iter(|| {
            let k = next();
            dls_dynamic(&dynamic[k], &es[k], &mut dq);
            black_box(dq)
        })
    });
    group.bench_function("faer", |b| {
        b.iter(|| {
            let k = next();
            black_box(dls_faer(&faer_js[k], &faer_es[k]))
        })
    });
    group.finish();
    let mut group = c.benchmark_group("pinv_6x7");
    group.bench_function("nalgebra_6x6_gram_eigen (reach-ik)", |b| {
        b.iter(|| {
            let k = next();
            black_box(pinv_gram_eigen(&js[k], &es[k]))
        })
    });
    group.bench_function("nalgebra_fixed_svd", |b| {
        b.iter(|| {
            let k = next();
            black_box(pinv_svd_fixed(&js[k], &es[k]))
        })
    });
    group.bench_function("faer_svd", |b| {
        b.iter(|| {
            let k = next();
            black_box(pinv_faer(&faer_js[k], &faer_es[k]))
        })
    });
    group.finish();
}

/// The kernels compute the same thing (so the timings compare like with like).
fn agree(
    js: &[SMatrix<f64, 6, 7>],
    es: &[Vector6<f64>],
    dynamic: &[Matrix6xX<f64>],
    faer_js: &[Mat<f64>],
    faer_es: &[Mat<f64>],
) {
    for k in 0..SAMPLES {
        let reference = dls_fixed(&js[k], &es[k]);
        let mut dq = [0.0; 7];
        dls_dynamic(&dynamic[k], &es[k], &mut dq);
        let faer = dls_faer(&faer_js[k], &faer_es[k]);
        let normal = dls_normal_7x7(&js[k], &es[k]);
        let pinv = pinv_gram_eigen(&js[k], &es[k]);
        let svd = pinv_svd_fixed(&js[k], &es[k]);
        let faer_pinv = pinv_faer(&faer_js[k], &faer_es[k]);
        for r in 0..7 {
            let tol = 1e-6 * (1.0 + reference.norm());
            assert!((dq[r] - reference[r]).abs() < tol);
            assert!((faer[(r, 0)] - reference[r]).abs() < tol);
            assert!((normal[r] - reference[r]).abs() < tol);
            let tol = 1e-6 * (1.0 + svd.norm());
            assert!((pinv[r] - svd[r]).abs() < tol, "{pinv} {svd}");
            assert!((faer_pinv[(r, 0)] - svd[r]).abs() < tol);
        }
    }
}

fn panda_ik(c: &mut Criterion) {
    let chain = Arc::new(robots::panda());
    let targets = poses(&chain, &random_configurations(SAMPLES, 42));
    let mid = chain.mid_limits();
    let mut group = c.benchmark_group("panda_ik_mid_limits_seed");
    let mut i = 0;
    let mut q = [0.0; 7];
    let mut solvers: Vec<(&str, Box<dyn IkSolver>)> = vec![
        ("reach_default", default_solver(chain.clone())),
        (
            "reach_panda_analytic",
            Box::new(PandaIk::new(chain.clone()).expect("a Panda")),
        ),
        (
            "reach_lm_single_attempt",
            Box::new(LevenbergMarquardt::new(chain.clone())),
        ),
    ];
    for (name, solver) in solvers.iter_mut() {
        group.bench_function(*name, |b| {
            b.iter(|| {
                i = (i + 1) % SAMPLES;
                black_box(solver.solve(&targets[i], &mid, &mut q).ok())
            })
        });
    }
    let arm = k_panda();
    let k_targets: Vec<_> = targets.iter().map(to_k).collect();
    let solver = k::JacobianIkSolver::new(1e-5, 1e-5, 0.5, 100);
    group.bench_function("k_100_iterations", |b| {
        use k::InverseKinematicsSolver;
        b.iter(|| {
            i = (i + 1) % SAMPLES;
            arm.set_joint_positions_clamped(&mid);
            black_box(solver.solve(&arm, &k_targets[i]).ok())
        })
    });
    group.finish();
}

criterion_group!(benches, kernels, panda_ik);
criterion_main!(benches);
