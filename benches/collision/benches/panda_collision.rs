//! Collision checks of the Franka Panda in the built-in stacking scene: forward kinematics
//! plus the full world and self check, with the sphere model and with parry, and the sphere
//! model's SIMD batch over 64 states of a collision-free edge.
//!
//! `cargo bench --manifest-path benches/Cargo.toml -p reach-bench-collision`

use criterion::{Criterion, criterion_group, criterion_main};
use reach_bench_collision::{
    FREE_EDGE, edge_configurations, random_configurations, stacking_checker,
};
use reach_collision::{ParryChecker, SphereChecker};
use std::hint::black_box;

const CONFIGURATIONS: usize = 1024;

fn panda_collision(c: &mut Criterion) {
    let qs = random_configurations(CONFIGURATIONS, 23);
    let mut spheres = stacking_checker::<SphereChecker>();
    let mut parry = stacking_checker::<ParryChecker>();
    let colliding = qs.iter().filter(|q| !spheres.is_free(&q[..])).count();
    println!("random configurations in collision (spheres): {colliding} of {CONFIGURATIONS}");
    let (from, to) = FREE_EDGE;
    let edge = edge_configurations(&from, &to, 64);
    assert_eq!(
        spheres.first_collision(&edge),
        None,
        "the benchmark edge must be free"
    );

    let mut group = c.benchmark_group("panda_collision");
    let mut i = 0;
    group.bench_function("spheres", |b| {
        b.iter(|| {
            i = (i + 1) % CONFIGURATIONS;
            black_box(spheres.is_free(black_box(&qs[i])))
        })
    });
    group.bench_function("parry", |b| {
        b.iter(|| {
            i = (i + 1) % CONFIGURATIONS;
            black_box(parry.is_free(black_box(&qs[i])))
        })
    });
    group.bench_function("spheres_batch64", |b| {
        b.iter(|| black_box(spheres.first_collision(black_box(&edge))))
    });
    group.bench_function("spheres_edge64", |b| {
        b.iter(|| black_box(spheres.edge_is_free(black_box(&from), black_box(&to), 64)))
    });
    let free: Vec<[f64; 7]> = qs.iter().copied().filter(|q| spheres.is_free(q)).collect();
    group.bench_function("spheres_free", |b| {
        b.iter(|| {
            i = (i + 1) % free.len();
            black_box(spheres.is_free(black_box(&free[i])))
        })
    });
    group.bench_function("parry_free", |b| {
        b.iter(|| {
            i = (i + 1) % free.len();
            black_box(parry.is_free(black_box(&free[i])))
        })
    });
    group.finish();
}

criterion_group!(benches, panda_collision);
criterion_main!(benches);
