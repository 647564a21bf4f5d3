//! `cspr workspace`: the summary of a workspace grid
//! ([`crate::workspace::summary`]), optionally every grid point as CSV.

use std::path::PathBuf;

use clap::Args;

use super::{
    counts, design_of, log_stage, optional_files, progress_bar, warn_body, warn_crossings, warn_touching, CliError,
    Outputs,
};
use crate::defaults::MAX_GRID_OUT_POINTS;
use crate::design::Vec3;
use crate::spec::{DesignSpec, SpecError, COMMAND_LINE};

/// The arguments of `cspr workspace`.
#[derive(Debug, Args)]
pub(super) struct WorkspaceArgs {
    /// Design spec (JSON).
    design: PathBuf,
    /// Box xmin,ymin,zmin,xmax,ymax,zmax in the design's unit (overrides the
    /// spec's workspace.box; negative values accepted).
    #[arg(
        long = "box",
        value_name = "XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX",
        allow_hyphen_values = true
    )]
    bounds: Option<String>,
    /// Points per axis nx,ny,nz (overrides workspace.points_per_axis).
    #[arg(long, value_name = "NX,NY,NZ", allow_hyphen_values = true)]
    n: Option<String>,
    /// How tension margins are computed.
    #[arg(long, value_enum, default_value_t = SolverChoice::ClosedForm)]
    tension_solver: SolverChoice,
    /// Write the summary here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also write every grid point's values as CSV (atomically).
    #[arg(long, value_name = "FILE.csv")]
    grid_out: Option<PathBuf>,
    /// Also report the coupled-actuation indices (one motor per pair:
    /// sigma_p_common, sigma_p_mismatch, sigma_r_mismatch) over the SEW
    /// points, pose by pose (slower than the kernel, about 1 us per point).
    #[arg(long)]
    coupled: bool,
}

/// Tension-margin solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum SolverChoice {
    /// the square system's closed form (fast default)
    ClosedForm,
    /// the linear programme solved by Clarabel (general, certifying)
    Clarabel,
}

/// The grid of `cspr workspace`: the spec's workspace section with `--box`
/// and `--n` (each optional) put over it, in one step.
pub(super) fn resolve_grid(
    from_spec: Option<crate::workspace::grid::Grid>,
    bounds: Option<&str>,
    n: Option<&str>,
    origin: &str,
) -> Result<crate::workspace::grid::Grid, CliError> {
    let (min, max) = match (bounds, &from_spec) {
        (Some(b), _) => {
            let v = crate::spec::parse_coordinates::<6>(b, "--box", "xmin,ymin,zmin,xmax,ymax,zmax")?;
            let (min, max) = (Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]));
            crate::spec::check_box(&min, &max, "--box", COMMAND_LINE)?;
            (min, max)
        }
        (None, Some(g)) => (Vec3::from(g.min), Vec3::from(g.max)),
        (None, None) => {
            return Err(CliError::Usage(format!(
                "{origin}: no workspace box: give --box=xmin,ymin,zmin,xmax,ymax,zmax or a \"workspace\" section"
            )))
        }
    };
    let n = match (n, &from_spec) {
        (Some(t), _) => crate::spec::grid_counts(&counts(t, "--n")?, "--n", COMMAND_LINE)?,
        (None, Some(g)) => g.n,
        (None, None) => {
            return Err(CliError::Usage(format!(
                "{origin}: no grid size: give --n nx,ny,nz or workspace.points_per_axis"
            )))
        }
    };
    Ok(crate::workspace::grid::Grid {
        min: min.into(),
        max: max.into(),
        n,
    })
}

/// `cspr workspace`: the summary on stdout or --out, the grid CSV in --grid-out.
pub(super) fn workspace(args: WorkspaceArgs) -> Result<(), CliError> {
    use crate::kernel::WorkspaceKernel;
    use crate::workspace::{grid::Grid, summary};

    let origin = args.design.display().to_string();
    let spec = DesignSpec::from_file(&args.design)?;
    let checked = spec.validate(&origin)?;
    let design = design_of(&checked, &args.design)?;
    let req = checked.requirement;
    let grid = resolve_grid(
        checked.workspace.map(Grid::from),
        args.bounds.as_deref(),
        args.n.as_deref(),
        &origin,
    )?;
    let outs = optional_files(&[("--out", &args.out), ("--grid-out", &args.grid_out)]);
    let mut outputs = Outputs::plan(&[args.design.as_path()], &outs)?;
    if args.grid_out.is_some() && grid.len() > MAX_GRID_OUT_POINTS {
        return Err(SpecError::invalid(
            COMMAND_LINE,
            "--grid-out",
            format!(
                "the grid has {} points; --grid-out writes at most {MAX_GRID_OUT_POINTS} (use a coarser --n)",
                grid.len()
            ),
        )
        .into());
    }
    let kernel = WorkspaceKernel::new(&design, &req).with_interference();
    let level = crate::kernel::detected_level();
    let clarabel = args.tension_solver == SolverChoice::Clarabel;
    let (fast, lp) = crate::defaults::PROGRESS_MIN_POINTS;
    let min_total = if clarabel { lp } else { fast };
    let bar = progress_bar(grid.len() as u64, min_total as u64);
    if bar.is_none() && grid.len() >= min_total {
        log_stage(&format!(
            "workspace: evaluating {} grid points ({} tension margins)",
            grid.len(),
            if clarabel { "Clarabel LP" } else { "closed-form" }
        ));
    }
    let progress = |done: u64| {
        if let Some(b) = &bar {
            b.set_position(done);
        }
    };
    let started = std::time::Instant::now();
    let lp_margin = crate::workspace::feasibility::clarabel_margin_fn(&design, &req.wrench, req.limits, grid.n[0]);
    let margin_fn = clarabel.then_some(lp_margin);
    let margin_override = margin_fn.as_ref().map(|f| f as &summary::MarginFn);
    // with --grid-out the points are kept (evaluated once, then summarised);
    // without, the summary streams the rows
    let (summary, points) = if args.grid_out.is_some() {
        let points = summary::evaluate_grid(&kernel, &grid, level, margin_override, &progress);
        (summary::summarise_points(&grid, &points), Some(points))
    } else {
        let s = summary::summarise(&kernel, &grid, level, margin_override, &progress);
        (s, None)
    };
    let coupled = args
        .coupled
        .then(|| crate::workspace::coupled::coupled_summary(&design, &grid));
    let elapsed_s = started.elapsed().as_secs_f64();
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let solver = if clarabel { "clarabel" } else { "closed-form" };
    let given = (spec.tension_limits.is_some(), spec.wrench_set.is_some());
    let mut report = crate::report::WorkspaceReport::new(&design, grid, &req, given, solver, &summary, elapsed_s);
    report.coupled = coupled.flatten();
    report.accuracy = checked
        .accuracy
        .map(|a| crate::workspace::accuracy::accuracy_budget(&design, &grid, &a));
    if let Some(a) = &report.accuracy {
        super::warnings::tell_accuracy(a, design.unit(), "the grid");
    }
    if let Some(body) = &checked.platform_body {
        report.metrics.measure_body(&design, body, &grid);
        let m = &report.metrics;
        let at = m.min_body_clearance_at.map(Vec3::from);
        warn_body(
            &args.design,
            &design,
            checked.cable_diameter,
            m.min_body_clearance.zip(m.min_body_clearance_cable).zip(at),
        );
    }
    let m = &report.metrics;
    let crossing: Vec<(usize, usize)> = m.crossing_cables.iter().map(|&[i, j]| (i - 1, j - 1)).collect();
    warn_crossings(
        &args.design,
        &crossing,
        "somewhere in the box (exact check, not sampled)",
    );
    if crossing.is_empty() {
        let closest = m
            .min_cable_distance
            .zip(m.min_cable_distance_at)
            .zip(m.min_cable_distance_cables)
            .map(|((d, at), [i, j])| (d, (i - 1, j - 1), Vec3::from(at)));
        warn_touching(&args.design, &design, checked.cable_diameter, closest);
    }
    // everything is computed before anything is written
    let csv = points.map(|p| crate::report::grid_csv(&grid, &p, design.unit(), req.explicit));
    if let (Some(path), Some(csv)) = (&args.grid_out, &csv) {
        outputs.staging.put(path, csv.as_bytes())?;
    }
    outputs.finish_json(&report, args.out.as_deref())
}
