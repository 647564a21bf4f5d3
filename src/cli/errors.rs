//! `cspr errors`: the platform's errors at a pose under bounded cable-length
//! errors ([`crate::pose::errors`]), optionally drawn as SVG.

use std::path::PathBuf;

use clap::Args;

use super::{
    check_error_bound, check_samples, ensure_finite, load_design, optional_files, svg_plot_path, warn_about_pose,
    CliError, Outputs,
};
use crate::spec::{parse_point_arg, SpecError, COMMAND_LINE};

/// The arguments of `cspr errors`.
#[derive(Debug, Args)]
pub(super) struct ErrorsArgs {
    /// Design spec (JSON).
    design: PathBuf,
    /// The nominal position x,y,z, design unit.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    point: String,
    /// The bound D of every cable-length error, design unit (> 0).
    #[arg(long, value_name = "D", allow_hyphen_values = true)]
    delta: f64,
    /// Uniform random samples in the error box (besides the 64 vertices;
    /// at most 10^6).
    #[arg(long, value_name = "N", default_value_t = 1000)]
    samples: usize,
    /// Seed of the samples.
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Write the report here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also draw the error clouds against the bounds (SVG).
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
}

/// `cspr errors`: the report on stdout or --out, the plot in --plot.
pub(super) fn errors(args: ErrorsArgs) -> Result<(), CliError> {
    svg_plot_path(args.plot.as_deref(), "error clouds")?;
    let outs = optional_files(&[("--out", &args.out), ("--plot", &args.plot)]);
    let mut outputs = Outputs::plan(&[args.design.as_path()], &outs)?;
    let design = load_design(&args.design)?;
    let p = parse_point_arg(&args.point, "--point")?;
    check_error_bound(
        args.delta,
        "--delta",
        "length error",
        &design,
        crate::defaults::MAX_ERROR_BOUND,
    )?;
    check_samples(args.samples, crate::defaults::MAX_ERROR_SAMPLES)?;
    warn_about_pose(&design, &p, "--point");
    let mut cloud = crate::pose::errors::ErrorCloud::default();
    let keep = args.plot.is_some().then_some(&mut cloud);
    let a = crate::pose::errors::analyse_errors_with_cloud(&design, &p, args.delta, args.samples, args.seed, keep)
        .map_err(|e| SpecError::invalid(COMMAND_LINE, "--point", format!("'{}': {e}", args.point)))?;
    let report = crate::report::errors::ErrorReport::new(&design, p, args.delta, args.seed, &a);
    ensure_finite(&report)?;
    for (what, st) in [("vertex", Some(&a.vertex)), ("random", a.random.as_ref())] {
        let Some(st) = st.filter(|st| st.unconverged > 0) else {
            continue;
        };
        eprintln!(
            "warning: {} of {} {what} solves did not converge (no pose has those lengths near the nominal one; \
             the errors are large for this pose: sigma_p D = {} {}, sigma_r D = {} rad): left out of the \
             statistics (counted in \"unconverged\")",
            st.unconverged,
            st.samples,
            crate::plot::fmt_sig(report.bounds.position, 4),
            design.unit(),
            crate::plot::fmt_sig(report.bounds.rotation, 4)
        );
    }
    if let Some(path) = &args.plot {
        let svg = crate::figures::errors::errors_plot(path, &report, &cloud)?;
        outputs.staging.put(path, svg.as_bytes())?;
    }
    outputs.finish_json(&report, args.out.as_deref())
}
