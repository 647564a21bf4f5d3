//! `cspr profile`: the sensitivities along a vertical line
//! ([`crate::workspace::profile`]), optionally drawn as SVG.

use std::path::PathBuf;

use clap::Args;

use super::{load_design, optional_files, svg_plot_path, warn_crossings, CliError, Outputs};
use crate::design::Vec3;
use crate::spec::{coordinate_flag, SpecError, COMMAND_LINE};

/// The arguments of `cspr profile`.
#[derive(Debug, Args)]
pub(super) struct ProfileArgs {
    /// Design spec (JSON).
    design: PathBuf,
    /// x of the vertical line, design unit.
    #[arg(long, allow_hyphen_values = true)]
    x: f64,
    /// y of the vertical line, design unit.
    #[arg(long, allow_hyphen_values = true)]
    y: f64,
    /// Lowest z, design unit.
    #[arg(long, allow_hyphen_values = true)]
    z_min: f64,
    /// Highest z, design unit.
    #[arg(long, allow_hyphen_values = true)]
    z_max: f64,
    /// Samples (>= 2).
    #[arg(long, default_value_t = 400)]
    n: usize,
    /// Write the JSON here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also draw the profile as SVG.
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
}

/// `cspr profile`: the report on stdout or --out, the plot in --plot.
pub(super) fn profile(args: ProfileArgs) -> Result<(), CliError> {
    svg_plot_path(args.plot.as_deref(), "profiles")?;
    let outs = optional_files(&[("--out", &args.out), ("--plot", &args.plot)]);
    let mut outputs = Outputs::plan(&[args.design.as_path()], &outs)?;
    let design = load_design(&args.design)?;
    let (x, y) = (coordinate_flag(args.x, "--x")?, coordinate_flag(args.y, "--y")?);
    let (z0, z1) = (
        coordinate_flag(args.z_min, "--z-min")?,
        coordinate_flag(args.z_max, "--z-max")?,
    );
    if z0 >= z1 {
        return Err(SpecError::invalid(
            COMMAND_LINE,
            "--z-min",
            format!("{z0} is not below --z-max {z1}: expected z-min < z-max"),
        )
        .into());
    }
    let max = crate::defaults::MAX_PROFILE_SAMPLES;
    if !(2..=max).contains(&args.n) {
        return Err(SpecError::invalid(COMMAND_LINE, "--n", format!("{}: expected 2 to {max} samples", args.n)).into());
    }
    let line = crate::workspace::interference::Region::segment(Vec3::new(x, y, z0), Vec3::new(x, y, z1));
    warn_crossings(
        &args.design,
        &crate::workspace::interference::crossing_pairs(&design, &line),
        "on the profile's line (exact check, not sampled)",
    );
    let p = crate::workspace::profile::profile(&design, x, y, z0, z1, args.n);
    let report = crate::report::ProfileReport::new(&design, p);
    if let Some(path) = &args.plot {
        let svg = crate::figures::profile_plot(path, &report, design.unit())?;
        outputs.staging.put(path, svg.as_bytes())?;
    }
    outputs.finish_json(&report, args.out.as_deref())
}
