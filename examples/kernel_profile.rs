//! Time one kernel, best of repeats totalling ~2e7 poses, for A/B comparisons of kernel
//! changes (and instruction counts with `valgrind --tool=callgrind`, which
//! does not decode AVX-512: use avx2).
//! Usage: kernel_profile [general|midpoint] [avx512|avx2|portable] [poses] [serial|parallel]
//! serial (default): one thread at the given level; parallel: the rayon pool
//! at the best level the CPU has (the level argument is then ignored).

use cspr::design::Vec3;
use cspr::fixtures::{bench_points, reference_design};
use cspr::kernel::{BatchIo, Exec, PositionBuffer, SensitivityBatch, SensitivityKernel, SimdLevel};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let form = args.get(1).map_or("general", |s| s.as_str());
    let level = match args.get(2).map_or("avx2", |s| s.as_str()) {
        "avx512" => SimdLevel::Avx512,
        "portable" => SimdLevel::Portable,
        _ => SimdLevel::Avx2,
    };
    let n: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let parallel = args.get(4).is_some_and(|s| s == "parallel");
    let offset = if form == "midpoint" {
        Vec3::zeros()
    } else {
        Vec3::new(0.013, -0.021, 0.008)
    };
    let design = reference_design(offset);
    let k = SensitivityKernel::new(&design);
    let points = PositionBuffer::from_points(&bench_points(n));
    let mut out = SensitivityBatch::with_len(n);
    // best of a fixed number of repetitions (about 2e7 poses in all, at least 5)
    let reps = (20_000_000 / n.max(1)).max(5);
    let mut dt = f64::INFINITY;
    for _ in 0..reps {
        let t = std::time::Instant::now();
        let exec = if parallel {
            Exec::PARALLEL
        } else {
            Exec::serial_at(level)
        };
        k.eval_batch(exec, BatchIo::Soa(points.view(), out.columns()));
        dt = dt.min(t.elapsed().as_secs_f64());
    }
    let s: f64 = out.sigma_p.iter().chain(&out.sigma_r).sum();
    println!(
        "{form} {level:?}: {:.1} M poses/s (checksum {s:.6e})",
        n as f64 / dt / 1e6
    );
}
