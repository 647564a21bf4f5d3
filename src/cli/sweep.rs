//! `cspr sweep`: parameter studies of an optimisation spec (issue 10): the
//! objective, both indices, the margins and feasibility over a 1-D or 2-D
//! sweep of family parameters ([`crate::explore::sweep`]), as JSON and as a
//! line plot (SVG) or heatmaps (PNG).

use std::path::{Path, PathBuf};

use clap::Args;

use super::{ensure_finite, file, progress_bar, CliError, Outputs};
use crate::explore::sweep;
use crate::figures::sweep::SWEEP_MAP_FILES;
use crate::report::sweep::SweepReport;

/// The arguments of `cspr sweep`.
#[derive(Debug, Args)]
pub(super) struct SweepArgs {
    /// Optimisation spec (JSON with a "family" section).
    spec: PathBuf,
    /// A family parameter and its values: NAME=LO:HI:N, N values from LO to
    /// HI in the parameter's unit (design unit, deg for angles); once for a
    /// line, twice for a map; every other parameter at its init value (or at
    /// the optimum of --around-optimum).
    #[arg(
        long = "param",
        value_name = "NAME=LO:HI:N",
        allow_hyphen_values = true,
        required = true
    )]
    params: Vec<String>,
    /// Hold every other parameter at the optimum of this design report of
    /// `cspr optimise` on the same spec, instead of at its init value.
    #[arg(long, value_name = "REPORT.json")]
    around_optimum: Option<PathBuf>,
    /// Write the report here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// One --param: the line plot, FILE.svg. Two: a folder for
    /// objective.png, sigma_r.png, sigma_p.png and min_tension_margin.png.
    /// Infeasible designs are shaded (line) or hatched (maps), one colour or
    /// pattern per first failing constraint, named in the legend as
    /// "infeasible: <constraint>".
    #[arg(long, value_name = "FILE.svg|DIR")]
    plot: Option<PathBuf>,
}

/// Refuse a `--plot` that does not fit the sweep (before any work): one axis
/// draws an SVG file, two draw PNGs into a folder.
fn check_plot(plot: Option<&Path>, axes: usize) -> Result<(), CliError> {
    let Some(p) = plot else { return Ok(()) };
    if axes == 1 {
        return super::svg_plot_path(Some(p), "1-D sweeps");
    }
    if p.extension()
        .is_some_and(|e| ["png", "svg"].iter().any(|x| e.eq_ignore_ascii_case(x)))
    {
        return Err(CliError::Usage(format!(
            "--plot {}: a 2-D sweep writes four maps ({}) into a folder: give the folder",
            p.display(),
            SWEEP_MAP_FILES.join(", ")
        )));
    }
    Ok(())
}

/// Run `cspr sweep`.
pub(super) fn sweep(args: SweepArgs) -> Result<(), CliError> {
    let requests = args
        .params
        .iter()
        .map(|t| sweep::parse_axis(t))
        .collect::<Result<Vec<_>, _>>()?;
    // the count is the command line's alone: refused before the spec is read
    sweep::check_count(&requests)?;
    check_plot(args.plot.as_deref(), requests.len())?;
    let mut outs: Vec<_> = args.out.as_deref().map(|p| file("--out", p)).into_iter().collect();
    if let Some(p) = &args.plot {
        outs.push(if requests.len() == 1 {
            file("--plot", p)
        } else {
            crate::io::Output {
                flag: "--plot",
                path: p,
                target: crate::io::Target::Folder(&SWEEP_MAP_FILES),
            }
        });
    }
    let inputs: Vec<&Path> = std::iter::once(args.spec.as_path())
        .chain(args.around_optimum.as_deref())
        .collect();
    let mut outputs = Outputs::plan(&inputs, &outs)?;
    let origin = args.spec.display().to_string();
    let text = crate::spec::read_text(&args.spec)?;
    let spec = crate::optimise::job::parse_spec(&text, &origin, None)?;
    super::warnings::warn_before_search(&args.spec, &spec)?;
    // the cable distances are reported even where the spec sets no bound
    let objective = crate::optimise::objective::Objective::new(&spec, &origin)?.with_cable_distances();
    let axes = sweep::axes(objective.family(), &requests)?;
    sweep::check_ranges(&spec, &requests)?;
    let total: usize = axes.iter().map(|a| a.values.len()).product();
    let bar = progress_bar(total as u64, 200);
    let progress = |done: u64| {
        if let Some(b) = &bar {
            b.set_position(done);
        }
    };
    let started = std::time::Instant::now();
    let (base, around) = match &args.around_optimum {
        Some(path) => {
            let (base, info) = optimum_of(path, &spec, &text, objective.family())?;
            (base, Some(info))
        }
        None => (objective.family().initial(), None),
    };
    let result = sweep::sweep(&objective, &axes, &base, &progress);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let initial = objective
        .design(&objective.family().initial(), &spec.name)
        .map_err(|e| CliError::Other(format!("internal error: the initial design is not valid: {e}")))?;
    let report = SweepReport::new(&spec, &text, &origin, &objective, &initial, &result, around);
    ensure_finite(&report)?;
    if let Some(p) = &args.plot {
        if axes.len() == 1 {
            let svg = crate::figures::sweep::sweep_line_plot(p, &report)?;
            outputs.staging.put(p, svg.as_bytes())?;
        } else {
            outputs.put_files(&crate::figures::sweep::sweep_maps(p, &report)?)?;
        }
    }
    outputs.finish_json(&report, args.out.as_deref())?;
    eprintln!(
        "{}: {} designs ({} feasible) x {} task grid points in {:.2} s{}",
        crate::export::one_line(&report.header.design),
        report.points.len(),
        report.feasible_points,
        report.grid_points,
        started.elapsed().as_secs_f64(),
        match &report.best {
            Some(b) => format!("; best feasible J = {:.6} at point {}", b.objective, b.index),
            None => "; no swept design is feasible".into(),
        }
    );
    Ok(())
}

/// The parameter vector of an optimise report's optimum, for the family of
/// `spec` (`text` its bytes): refused when the report's parameters are not
/// the family's; a warning when it was optimised from other spec bytes.
fn optimum_of(
    path: &Path,
    spec: &crate::spec::optimise::OptimiseSpec,
    text: &str,
    family: &crate::design::family::Family,
) -> Result<(Vec<f64>, crate::report::optimise::SpecInfo), CliError> {
    let shown = path.display().to_string();
    let report_text = crate::spec::read_text(path)?;
    let report = crate::export::html::parse_report(&report_text).map_err(|e| crate::spec::SpecError::Json {
        path: shown.clone(),
        message: e.to_string(),
    })?;
    let names: Vec<&str> = family.parameters().iter().map(|p| p.name.as_str()).collect();
    let theirs: Vec<&str> = report.parameters.0.iter().map(|(n, _)| n.as_str()).collect();
    if names != theirs || report.family != spec.family.kind() {
        return Err(CliError::Other(format!(
            "{shown}: --around-optimum: its {} family has the parameters {}, and the spec's {} family {}: give a report of this spec",
            report.family,
            theirs.join(", "),
            spec.family.kind(),
            names.join(", ")
        )));
    }
    let own = crate::report::optimise::SpecInfo::of(&spec.name, text);
    if report.spec.sha256 != own.sha256 {
        eprintln!(
            "warning: {shown}: optimised from other bytes of the spec ({}) than these: holding its optimum anyway",
            report.spec.path
        );
    }
    let base = report.parameters.0.iter().map(|(_, v)| *v).collect();
    Ok((base, crate::report::optimise::SpecInfo::of(&shown, &report_text)))
}
