//! Criterion benches of the per-pose kernels (same kernels as `cspr bench`).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use cspr::bench::{bench_points, reference_design};
use cspr::design::Vec3;
use cspr::kernel::{Sensitivity, SensitivityKernel, SimdLevel};
use cspr::pose::evaluate;

fn kernels(c: &mut Criterion) {
    let general = reference_design(Vec3::new(0.013, -0.021, 0.008));
    let midpoint = reference_design(Vec3::zeros());
    let points = bench_points(1 << 16);
    let mut out = vec![Sensitivity::default(); points.len()];

    let mut g = c.benchmark_group("sensitivity");
    g.throughput(Throughput::Elements(points.len() as u64));
    for (name, design, mid) in [("general", &general, false), ("midpoint", &midpoint, true)] {
        let k = SensitivityKernel::with_form(design, mid);
        g.bench_function(format!("{name}/simd_1_thread"), |b| {
            b.iter(|| k.eval_batch_serial(black_box(&points), &mut out))
        });
        g.bench_function(format!("{name}/portable_1_thread"), |b| {
            b.iter(|| k.eval_batch_serial_at(SimdLevel::Portable, black_box(&points), &mut out))
        });
        g.bench_function(format!("{name}/simd_all_threads"), |b| {
            b.iter(|| k.eval_batch(black_box(&points), &mut out))
        });
    }
    g.finish();

    let mut f = c.benchmark_group("full");
    let few = &points[..4096];
    f.throughput(Throughput::Elements(few.len() as u64));
    f.bench_function("general/evaluate_1_thread", |b| {
        b.iter_batched(
            || Vec::with_capacity(few.len()),
            |mut v| {
                v.extend(few.iter().map(|p| evaluate(&general, black_box(p))));
                v
            },
            BatchSize::SmallInput,
        )
    });
    f.finish();
}

criterion_group!(benches, kernels);
criterion_main!(benches);
