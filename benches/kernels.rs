//! Criterion benches of the kernels `cspr bench` measures: the batch
//! sensitivity kernels (structure-of-arrays fast path, array-of-structs
//! convenience path, portable path), the full per-pose evaluation, and the
//! workspace summary.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use cspr::design::Vec3;
use cspr::fixtures::{bench_points, bench_requirement, reference_design};
use cspr::kernel::{
    detected_level, BatchIo, Exec, PositionBuffer, Sensitivity, SensitivityBatch, SensitivityKernel, SimdLevel,
    WorkspaceKernel,
};
use cspr::pose::evaluate;
use cspr::workspace::grid::Grid;
use cspr::workspace::summary::summarise;

fn kernels(c: &mut Criterion) {
    let general = reference_design(Vec3::new(0.013, -0.021, 0.008));
    let midpoint = reference_design(Vec3::zeros());
    let points = bench_points(1 << 16);
    let soa = PositionBuffer::from_points(&points);
    let mut out = SensitivityBatch::with_len(points.len());
    let mut aos = vec![Sensitivity::default(); points.len()];

    let mut g = c.benchmark_group("sensitivity");
    g.throughput(Throughput::Elements(points.len() as u64));
    for (name, design, mid) in [("general", &general, false), ("midpoint", &midpoint, true)] {
        let k = SensitivityKernel::with_form(design, mid);
        g.bench_function(format!("{name}/soa_1_thread"), |b| {
            b.iter(|| k.eval_batch(Exec::SERIAL, BatchIo::Soa(black_box(soa.view()), out.columns())))
        });
        g.bench_function(format!("{name}/soa_all_threads"), |b| {
            b.iter(|| k.eval_batch(Exec::PARALLEL, BatchIo::Soa(black_box(soa.view()), out.columns())))
        });
        g.bench_function(format!("{name}/aos_1_thread"), |b| {
            b.iter(|| k.eval_batch(Exec::SERIAL, BatchIo::Aos(black_box(&points), &mut aos)))
        });
        g.bench_function(format!("{name}/portable_1_thread"), |b| {
            let portable = Exec::serial_at(SimdLevel::Portable);
            b.iter(|| k.eval_batch(portable, BatchIo::Soa(black_box(soa.view()), out.columns())))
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

    let mut w = c.benchmark_group("workspace");
    let grid = Grid {
        min: [-0.5, -0.5, -1.5],
        max: [0.5, 0.5, -0.2],
        n: [50, 50, 40],
    };
    let wk = WorkspaceKernel::new(&general, &bench_requirement(&general));
    w.throughput(Throughput::Elements(grid.len() as u64));
    w.bench_function("summary_closed_form_all_threads", |b| {
        b.iter(|| summarise(&wk, black_box(&grid), detected_level(), None, &|_| {}))
    });
    // the exact whole-box crossing check of all 15 pairs (every objective
    // evaluation runs it once)
    let clear = cspr::fixtures::clear_design(cspr::design::Vec3::new(0.01, 0.0, 0.0));
    let task = cspr::workspace::interference::Region::cuboid(
        cspr::design::Vec3::new(-0.25, -0.25, -1.3),
        cspr::design::Vec3::new(0.25, 0.25, -0.5),
    );
    w.bench_function("crossing_mask_15_pairs", |b| {
        b.iter(|| cspr::workspace::interference::crossing_mask(black_box(&clear), black_box(&task)))
    });
    w.finish();
}

criterion_group!(benches, kernels);
criterion_main!(benches);
