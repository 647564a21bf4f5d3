//! The README's "Library" section, as code that `cargo test` compiles (and
//! clippy checks); `tests/docs.rs` checks that the README shows exactly the
//! lines between the markers. Run it from the repository root:
//! `cargo run --release --example library`.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // README begin
    use cspr::{design::Design, kernel::*, pose::evaluate, spec::DesignSpec};
    use cspr::{optimise::objective::Objective, spec::optimise::OptimiseSpec};

    let spec = DesignSpec::from_file("designs/prototype-mm.json".as_ref())?;
    let design = Design::from_spec(&spec, "prototype-mm.json")?; // immutable, precomputed
    let one = evaluate(&design, &nalgebra::Vector3::new(0.0, 0.0, -900.0)); // everything, exact
    println!("sigma_p = {:?}", one.position_indices.map(|i| i.sigma));

    // sigma_p, sigma_r of many poses: positions as structure of arrays
    let (xs, ys, zs) = (
        vec![0.0, 100.0, -250.0],
        vec![0.0, 50.0, 80.0],
        vec![-900.0, -1000.0, -1200.0],
    );
    let kernel = SensitivityKernel::new(&design); // per-design constants
    let mut out = SensitivityBatch::with_len(xs.len());
    kernel.eval_batch(
        Exec::PARALLEL,
        BatchIo::Soa(Positions::new(&xs, &ys, &zs), out.columns()),
    );
    println!("sigma_r = {:?} rad/mm", out.sigma_r);

    // the optimiser's objective, for your own search or a parameter study
    let spec = OptimiseSpec::from_file("designs/prototype-mm-opt.json".as_ref())?;
    let objective = Objective::new(&spec, "prototype-mm-opt.json")?; // task grid laid out once
    let cost = objective.cost(&[1652.3, 150.0, -4.86]); // R, r, s near the optimum; any thread
    let e = objective.evaluate(&objective.family().initial()); // J, violations, task metrics
    println!("cost {cost}, J at the initial design {}", e.objective);
    // README end
    Ok(())
}
