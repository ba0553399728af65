//! Tool pose and Jacobian of the Franka Panda: reach beside the `k` crate, on the same URDF
//! and the same random in-limit configurations.
//!
//! `cargo bench --manifest-path benches/Cargo.toml -p reach-bench-kinematics`

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::SMatrix;
use reach_bench_kinematics::{k_panda, random_configurations};
use reach_kinematics::robots;
use std::hint::black_box;

const CONFIGURATIONS: usize = 1024;

fn panda_fk(c: &mut Criterion) {
    let qs = random_configurations(CONFIGURATIONS, 7);
    let chain = robots::panda();
    let mut data = chain.new_data();
    let arm = k_panda();
    let mut group = c.benchmark_group("panda_fk");
    let mut i = 0;
    group.bench_function("reach", |b| {
        b.iter(|| {
            i = (i + 1) % CONFIGURATIONS;
            black_box(chain.forward_kinematics(black_box(&qs[i]), &mut data).ok())
        })
    });
    group.bench_function("k", |b| {
        b.iter(|| {
            i = (i + 1) % CONFIGURATIONS;
            arm.set_joint_positions_unchecked(black_box(&qs[i]));
            black_box(arm.end_transform())
        })
    });
    group.finish();
}

fn panda_jacobian(c: &mut Criterion) {
    let qs = random_configurations(CONFIGURATIONS, 11);
    let chain = robots::panda();
    let mut data = chain.new_data();
    let mut jacobian = SMatrix::<f64, 6, 7>::zeros();
    let arm = k_panda();
    let mut group = c.benchmark_group("panda_jacobian");
    let mut i = 0;
    group.bench_function("reach", |b| {
        b.iter(|| {
            i = (i + 1) % CONFIGURATIONS;
            chain
                .jacobian_into(black_box(&qs[i]), &mut data, &mut jacobian)
                .ok();
            black_box(&jacobian);
        })
    });
    group.bench_function("k", |b| {
        b.iter(|| {
            i = (i + 1) % CONFIGURATIONS;
            arm.set_joint_positions_unchecked(black_box(&qs[i]));
            black_box(k::jacobian(&arm))
        })
    });
    group.finish();
}

criterion_group!(benches, panda_fk, panda_jacobian);
criterion_main!(benches);
