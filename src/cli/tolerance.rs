//! `cspr tolerance`: manufacturing tolerances (issue 8) at one pose or over a
//! workspace grid ([`crate::pose::tolerance`]).

use std::path::PathBuf;

use clap::Args;

use super::{file, load_design, resolve_grid, CliError, Outputs};
use crate::design::Vec3;
use crate::pose::tolerance::{self, ToleranceOptions};
use crate::report::to_json;
use crate::spec::{parse_point_arg, DesignSpec, SpecError, COMMAND_LINE};

/// The arguments of `cspr tolerance`.
#[derive(Debug, Args)]
pub(super) struct ToleranceArgs {
    /// Design spec (JSON).
    design: PathBuf,
    /// The nominal position x,y,z, design unit (else the grid of --box and
    /// --n, or of the spec's workspace section).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, conflicts_with_all = ["bounds", "n"])]
    point: Option<String>,
    /// Grid box xmin,ymin,zmin,xmax,ymax,zmax in the design's unit (overrides
    /// the spec's workspace.box).
    #[arg(
        long = "box",
        value_name = "XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX",
        allow_hyphen_values = true
    )]
    bounds: Option<String>,
    /// Grid points per axis nx,ny,nz (overrides workspace.points_per_axis).
    #[arg(long, value_name = "NX,NY,NZ", allow_hyphen_values = true)]
    n: Option<String>,
    /// The bound E of every coordinate error of every exit point A_i and
    /// attachment point B_i, design unit (> 0).
    #[arg(long, value_name = "E", allow_hyphen_values = true)]
    placement: f64,
    /// Uniform random placements per pose (besides the 64 vertices; at
    /// most 10^6, and 10^7 solves in all: points x (64 + N)).
    #[arg(long, value_name = "N", default_value_t = 1000)]
    samples: usize,
    /// Seed of the random placements.
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Write the report here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

/// Run `cspr tolerance`.
pub(super) fn tolerance(args: ToleranceArgs) -> Result<(), CliError> {
    let outs: Vec<_> = args.out.as_deref().map(|p| file("--out", p)).into_iter().collect();
    let outputs = Outputs::plan(&[args.design.as_path()], &outs)?;
    let design = load_design(&args.design)?;
    super::check_error_bound(
        args.placement,
        "--placement",
        "placement error",
        &design,
        crate::defaults::MAX_PLACEMENT_ERROR,
    )?;
    super::check_samples(args.samples, crate::defaults::MAX_TOLERANCE_SAMPLES)?;
    let opts = ToleranceOptions::new(args.placement, args.samples, args.seed);
    let text = match &args.point {
        Some(point) => {
            let p = parse_point_arg(point, "--point")?;
            super::warn_about_pose(&design, &p, "--point");
            let a = tolerance::analyse_tolerance(&design, &p, &opts)
                .map_err(|e| SpecError::invalid(COMMAND_LINE, "--point", format!("'{point}': {e}")))?;
            warn_unconverged(a.solves());
            checked(&crate::report::tolerance::ToleranceReport::new(
                &design,
                p,
                args.placement,
                args.seed,
                &a,
            ))?
        }
        None => {
            let origin = args.design.display().to_string();
            let spec = DesignSpec::from_file(&args.design)?.validate(&origin)?;
            if spec.workspace.is_none() && args.bounds.is_none() {
                return Err(CliError::Usage(format!(
                    "{origin}: no pose: give --point=x,y,z, or a grid by --box=xmin,ymin,zmin,xmax,ymax,zmax and \
                     --n=nx,ny,nz (or a \"workspace\" section)"
                )));
            }
            let grid = resolve_grid(
                spec.workspace.map(crate::workspace::grid::Grid::from),
                args.bounds.as_deref(),
                args.n.as_deref(),
                &origin,
            )?;
            let max_points = crate::defaults::MAX_TOLERANCE_GRID_POINTS;
            let max_solves = crate::defaults::MAX_TOLERANCE_SOLVES;
            let solves = grid.len().saturating_mul(64 + args.samples);
            if grid.len() > max_points || solves > max_solves {
                return Err(SpecError::invalid(
                    COMMAND_LINE,
                    if grid.len() > max_points { "--n" } else { "--samples" },
                    format!(
                        "{} grid points x (64 + {} samples) = {solves} solves: expected at most {max_points} points \
                         and {max_solves} solves (a coarser --n or fewer --samples)",
                        grid.len(),
                        args.samples
                    ),
                )
                .into());
            }
            // the statistics are over the static equilibrium workspace, as
            // `cspr workspace`'s: where the robot can rest at all
            let points: Vec<Vec3> = {
                use rayon::prelude::*;
                (0..grid.len())
                    .into_par_iter()
                    .map(|i| grid.point(i))
                    .filter(|p| crate::pose::evaluate(&design, p).in_sew)
                    .collect()
            };
            let outside_sew = grid.len() - points.len();
            if points.is_empty() {
                return Err(CliError::Other(format!(
                    "{origin}: no point of the grid is in the static equilibrium workspace: nothing to analyse \
                     (check the box and the unit)"
                )));
            }
            let none = Err(tolerance::ToleranceError::Singular(crate::pose::Singularity::Actuation));
            let mut out = vec![none; points.len()];
            tolerance::tolerance_batch(&design, &points, &opts, &mut out);
            let s = tolerance::summarise(&points, &out);
            warn_unconverged((s.solves, s.unconverged));
            if outside_sew > 0 {
                eprintln!(
                    "note: {outside_sew} of {} grid points are outside the static equilibrium workspace and left \
                     out (counted in outside_sew)",
                    grid.len()
                );
            }
            let mut report = crate::report::tolerance::ToleranceGridReport::new(
                &design,
                grid,
                args.placement,
                args.samples,
                args.seed,
                s,
            );
            report.outside_sew = outside_sew;
            checked(&report)?
        }
    };
    outputs.finish(&text, args.out.as_deref())
}

/// Unconverged solves are left out of every statistic: say so on stderr.
fn warn_unconverged((solves, unconverged): (usize, usize)) {
    if unconverged > 0 {
        eprintln!(
            "warning: {unconverged} of {solves} direct-kinematics solves did not converge: left out of the \
             statistics (counted in \"unconverged\")"
        );
    }
}

/// The report as JSON, refused when a number is not finite.
fn checked<T: serde::Serialize>(report: &T) -> Result<String, CliError> {
    super::ensure_finite(report)?;
    Ok(to_json(report))
}
