//! Repeat the bench's 10^6-point workspace summary (general design, tension
//! limits, wrench set) for a profiler: `perf record -e cpu-clock --
//! target/release/examples/summary_profile [repeats]`; prints the best time.

use cspr::design::Vec3;
use cspr::fixtures::{bench_grid, bench_requirement, reference_design};
use cspr::kernel::{detected_level, WorkspaceKernel};
use cspr::workspace::summary::summarise;

fn main() {
    let repeats: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(200);
    let design = reference_design(Vec3::new(0.013, -0.021, 0.008));
    let kernel = WorkspaceKernel::new(&design, &bench_requirement(&design));
    let grid = bench_grid();
    let mut best = f64::INFINITY;
    for _ in 0..repeats {
        let t = std::time::Instant::now();
        std::hint::black_box(summarise(&kernel, &grid, detected_level(), None, &|_| {}));
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!(
        "best {:.3} ms, {:.1} M points/s",
        best * 1e3,
        grid.len() as f64 / best / 1e6
    );
}
