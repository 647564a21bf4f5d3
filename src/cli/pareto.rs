//! `cspr pareto`: the sigma_r / sigma_p front of an optimisation spec
//! ([`crate::explore::pareto`]).

use std::path::PathBuf;

use clap::Args;

use super::{CliError, Outputs};
use crate::spec::{SpecError, COMMAND_LINE};

/// The arguments of `cspr pareto`.
#[derive(Debug, Args)]
pub(super) struct ParetoArgs {
    /// Optimisation spec (JSON with a "family" section, as for `cspr
    /// optimise`).
    spec: PathBuf,
    /// Points of the front, its two ends included (each one optimisation).
    #[arg(long, value_name = "N", default_value_t = 9)]
    points: usize,
    /// Write the report here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also draw the front (SVG).
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
    /// Seed of every search (overrides optimiser.seed).
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
    /// Most task-point evaluations (objective evaluations x task grid
    /// points, estimated at the caps, over every search) to start; default
    /// 1e12.
    #[arg(long, value_name = "N")]
    max_work: Option<f64>,
}

/// Run `cspr pareto`.
pub(super) fn pareto(args: ParetoArgs, signals: &super::Signals) -> Result<i32, CliError> {
    use crate::explore::pareto::{front, FrontError};
    use crate::optimise::job;

    super::svg_plot_path(args.plot.as_deref(), "Pareto fronts")?;
    let max = crate::defaults::MAX_FRONT_POINTS;
    if !(2..=max).contains(&args.points) {
        return Err(SpecError::invalid(
            COMMAND_LINE,
            "--points",
            format!("{}: expected 2 to {max} points (the two ends included)", args.points),
        )
        .into());
    }
    let outs = super::optional_files(&[("--out", &args.out), ("--plot", &args.plot)]);
    let mut outputs = Outputs::plan(&[args.spec.as_path()], &outs)?;
    let origin = args.spec.display().to_string();
    let text = crate::spec::read_text(&args.spec)?;
    let spec = job::parse_spec(&text, &origin, args.seed)?;
    super::warnings::warn_before_search(&args.spec, &spec)?;
    // every search of every level
    let levels = spec.pareto.as_ref().map_or(1, |p| p.levels);
    let searches = 1 + (args.points + 2) * levels + usize::from(levels > 1);
    {
        // each with at most as many warm starts as searches before it
        let settings = crate::optimise::solvers::SolverSettings {
            warm_starts: vec![Vec::new(); searches],
            ..crate::optimise::solvers::SolverSettings::of(&spec)
        };
        let per_search = crate::optimise::solvers::evaluation_bound(
            &settings,
            crate::design::family::Family::from_spec(&spec).free().len(),
        );
        super::check_work(
            per_search as f64 * searches as f64,
            spec.workspace.points_per_axis.iter().product::<usize>(),
            args.max_work,
        )?;
    }
    // Ctrl-C / SIGTERM: the first ends the searches (each returns its best
    // so far, the rest start stopped), and the front found is written; set
    // before the start line, which a script may act on
    signals.graceful.store(true, std::sync::atomic::Ordering::SeqCst);
    let started = std::time::Instant::now();
    super::log_stage(&format!(
        "pareto: {searches} optimisations over {} task grid points",
        spec.workspace.points_per_axis.iter().product::<usize>()
    ));
    let bar = super::spinner();
    // on a terminal a spinner, else a line per search done (a log, and the
    // point where the interrupt test signals)
    let progress = |done: usize, total: usize| match &bar {
        Some(b) => b.set_message(format!("optimisation {done} of {total}")),
        None => super::log_stage(&format!("pareto: optimisation {done} of {total} done")),
    };
    let f = front(&spec, &origin, args.points, &signals.interrupt, &progress).map_err(|e| match e {
        FrontError::Spec(s) => CliError::Spec(s),
        other => CliError::Other(format!("{origin}: {other}")),
    })?;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let objective = crate::optimise::objective::Objective::new(&spec, &origin)?;
    let report = crate::report::pareto::ParetoReport::new(
        &spec,
        &text,
        &origin,
        &objective,
        &f,
        args.points,
        started.elapsed().as_secs_f64(),
    )
    .map_err(CliError::Other)?;
    super::ensure_finite(&report)?;
    if let Some(path) = &args.plot {
        let svg = crate::figures::pareto::pareto_plot(path, &crate::figures::pareto::FrontView::of(&report))?;
        outputs.staging.put(path, svg.as_bytes())?;
    }
    outputs.finish_json(&report, args.out.as_deref())?;
    let levels = report.third_axis.as_ref().map_or(String::new(), |t| {
        format!(", {} margin levels", t.margin_floors.len() + 1)
    });
    eprintln!(
        "{}: front of {} non-dominated design{} ({} left out{levels}{}), {} evaluations in {:.2} s -> {}",
        crate::export::one_line(&report.name),
        report.front.len(),
        if report.front.len() == 1 { "" } else { "s" },
        report.dropped,
        if report.interrupted {
            ", interrupted: the front may be incomplete"
        } else {
            ""
        },
        report.evaluations,
        report.elapsed_s,
        args.out
            .as_ref()
            .map_or("stdout".to_string(), |p| p.display().to_string())
    );
    Ok(if report.interrupted { super::EXIT_INTERRUPTED } else { 0 })
}
