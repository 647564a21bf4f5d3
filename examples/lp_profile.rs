//! Time the Clarabel tension LP per pose on one thread (the bench's design,
//! requirement and points), the default route (the small LP on the binding
//! row) against the full LP at every pose: `lp_profile [poses]`; for a
//! profiler, `perf record -e cpu-clock -- target/release/examples/lp_profile`.

use cspr::design::Vec3;
use cspr::fixtures::{bench_points, bench_requirement, reference_design};
use cspr::workspace::feasibility::{ClarabelSolver, TensionSolver};

fn main() {
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(4000);
    let design = reference_design(Vec3::new(0.013, -0.021, 0.008));
    let req = bench_requirement(&design);
    let ms: Vec<_> = bench_points(n)
        .iter()
        .map(|p| {
            let g = cspr::pose::PoseGeometry::at(&design, p);
            cspr::pose::m_matrix_pairs(&design, &g.cables)
        })
        .collect();
    let mut margins = vec![];
    for (name, mut lp) in [
        ("small LP", ClarabelSolver::new(&req.wrench, req.limits)),
        ("full LP", ClarabelSolver::new(&req.wrench, req.limits).with_full_lp()),
    ] {
        let t = std::time::Instant::now();
        let got: Vec<f64> = ms.iter().map(|m| lp.margin(m).unwrap_or(f64::NAN)).collect();
        let s = t.elapsed().as_secs_f64();
        println!(
            "{name}: {:.1} us per pose; poses decided by (small, full) LP: {:?}",
            s / n as f64 * 1e6,
            lp.decided()
        );
        margins.push(got);
    }
    let worst = margins[0]
        .iter()
        .zip(&margins[1])
        .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
        .fold(0.0f64, f64::max);
    println!("largest relative difference: {worst:.1e}");
}
