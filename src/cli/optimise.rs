//! `cspr optimise`: the search for a design ([`crate::optimise::job`]), its
//! report and plots, and a summary on stderr.

use std::path::{Path, PathBuf};

use clap::Args;

use super::optimise_warnings::warn_about_robustness;
use super::{
    check_work, ensure_finite, file, log_stage, spinner, CliError, Outputs, Signals, EXIT_INFEASIBLE, EXIT_INTERRUPTED,
};

/// The arguments of `cspr optimise`.
#[derive(Debug, Args)]
pub(super) struct OptimiseArgs {
    /// Optimisation spec (JSON with a "family" section).
    spec: PathBuf,
    /// Write the report here (atomically); default reports/SPEC_STEM.json.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Seed of the start points and swarms (overrides optimiser.seed).
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
    /// Folder for the plots; default: the report's path without ".json".
    #[arg(long, value_name = "DIR", conflicts_with = "no_plots")]
    plots: Option<PathBuf>,
    /// Write the report only, no plots.
    #[arg(long)]
    no_plots: bool,
    /// Most task-point evaluations (objective evaluations x task grid
    /// points, estimated at the caps) to start; default 1e12.
    #[arg(long, value_name = "N")]
    max_work: Option<f64>,
}

/// `cspr optimise`: the report and its plots; exit [`EXIT_INFEASIBLE`] when
/// the best design violates a constraint, [`EXIT_INTERRUPTED`] when stopped.
pub(super) fn optimise(args: OptimiseArgs, signals: &Signals) -> Result<i32, CliError> {
    use crate::optimise::job::{self, JobError, Stage};
    use std::sync::atomic::Ordering;

    let origin = args.spec.display().to_string();
    let out = match &args.out {
        Some(p) => p.clone(),
        None => {
            let stem = args
                .spec
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "design".into());
            PathBuf::from("reports").join(format!("{stem}.json"))
        }
    };
    let plots = (!args.no_plots).then(|| args.plots.clone().unwrap_or_else(|| out.with_extension("")));
    // an existing folder as --out is refused by the output plan (exit 1)
    if plots.as_ref() == Some(&out) && !out.is_dir() {
        return Err(CliError::Usage(format!(
            "{}: the plot folder would be the report itself: give --plots DIR or an --out ending in .json",
            out.display()
        )));
    }
    // the input is read first: a report given as the spec is named as
    // such, not as an input its default --out would overwrite
    let text = crate::spec::read_text(&args.spec)?;
    let spec = job::parse_spec(&text, &origin, args.seed)?;
    if args.out.is_none() {
        // the default folder
        std::fs::create_dir_all("reports")
            .map_err(|e| CliError::Other(format!("reports: cannot create folder: {e}")))?;
    }
    // every output is checked before the search
    let mut outs = vec![file("--out", &out)];
    if let Some(dir) = &plots {
        outs.push(crate::io::Output {
            flag: "--plots",
            path: dir,
            target: crate::io::Target::Folder(&crate::figures::optimise::OPTIMISE_FILES),
        });
    }
    let mut outputs = Outputs::plan(&[args.spec.as_path()], &outs)?;
    let evaluations = crate::optimise::solvers::evaluation_bound(
        &crate::optimise::solvers::SolverSettings::of(&spec),
        crate::design::family::Family::from_spec(&spec).free().len(),
    );
    check_work(
        evaluations as f64,
        spec.workspace.points_per_axis.iter().product::<usize>(),
        args.max_work,
    )?;
    // Ctrl-C / SIGTERM: the first stops the search (the best design so far is
    // still written), a second one exits at once
    signals.graceful.store(true, Ordering::SeqCst);
    let interrupt = &signals.interrupt;
    let to_cli = |e| match e {
        JobError::Spec(s) => CliError::Spec(s),
        JobError::Failed(m) => CliError::Other(m),
    };
    let prepared = job::prepare(&spec, &origin).map_err(to_cli)?;
    if let Some(w) = &prepared.size_warning {
        eprintln!(
            "warning: {}: the initial {}",
            args.spec.display(),
            crate::export::one_line(w)
        );
    }
    for h in &prepared.hints {
        eprintln!("hint: {}", crate::export::one_line(&h.message));
    }
    let bar = spinner();
    if bar.is_none() {
        log_stage(&format!(
            "search: {} start(s), at most {} iterations each, over {} task grid points",
            spec.optimiser.starts,
            spec.optimiser.max_iterations,
            spec.workspace.points_per_axis.iter().product::<usize>()
        ));
    }
    let starts = spec.optimiser.starts as u64;
    let progress = {
        let bar = bar.clone();
        let recheck_logged = std::sync::Once::new();
        move |stage: Stage| match (&bar, stage) {
            (Some(b), Stage::Search(best)) => b.set_message(search_message(&best, evaluations, starts)),
            (Some(b), Stage::Recheck(done, total)) => {
                b.set_message(format!("Clarabel recheck of the optimum: {done} of {total} points"))
            }
            (None, Stage::Recheck(_, total)) => {
                recheck_logged.call_once(|| log_stage(&format!("Clarabel recheck of the optimum: {total} points")))
            }
            (None, Stage::Search(_)) => {}
        }
    };
    let job = prepared.run(interrupt, progress).map_err(to_cli)?;
    if let Some(w) = job.design.unit_warning() {
        eprintln!(
            "warning: {}: the optimum's {}",
            args.spec.display(),
            crate::export::one_line(&w)
        );
    }
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let mut report = crate::report::optimise::report_of(&spec, &text, &origin, &job);
    if let Some(dir) = &plots {
        match crate::figures::optimise::optimise_plots(dir, &job) {
            Ok((files, rendered)) => {
                outputs.put_files(&rendered)?;
                let folder = dir
                    .strip_prefix(out.parent().unwrap_or(Path::new("")))
                    .unwrap_or(dir)
                    .to_path_buf();
                let rel = |f: &str| folder.join(f).display().to_string();
                report.plots = Some(crate::report::optimise::PlotFiles {
                    convergence: rel(&files.convergence),
                    layout: rel(&files.layout),
                    sigma_r_map: rel(&files.sigma_r_map),
                    sigma_p_map: rel(&files.sigma_p_map),
                    profile: rel(&files.profile),
                    maps: files
                        .maps
                        .iter()
                        .map(|m| crate::report::optimise::MapFile {
                            file: rel(&m.file),
                            ..m.clone()
                        })
                        .collect(),
                });
            }
            // the search is not thrown away for a plot: the report is written
            Err(e) => eprintln!("warning: plots not written ({e}); the report is"),
        }
    }
    ensure_finite(&report)?;
    // the search is over: a stop request now (writing may block, on a FIFO
    // without a reader) ends the process at once, its temporaries removed
    signals.graceful.store(false, Ordering::SeqCst);
    log_stage("writing the report");
    // the report and its plots appear together
    outputs.finish_json(&report, Some(&out))?;
    let o = &report.objective;
    let initial = if report.initial_constraints.all_hold() {
        format!("{:.6}", o.initial.objective)
    } else {
        format!(
            "{:.6}, infeasible: cost {:.6} with its penalty",
            o.initial.objective, o.initial.cost
        )
    };
    let tolerance = match (o.optimum.tolerance_rotation, o.optimum.tolerance_rotation_ratio) {
        (Some(t), Some(ratio)) => format!(", tolerance rotation x {ratio:.4} ({} rad)", crate::plot::fmt_sig(t, 4)),
        _ => String::new(),
    };
    eprintln!(
        "{}: objective {:.6} (initial design {initial}); sigma_r x {:.4}, sigma_p x {:.4}{tolerance}; {}{}; {} \
         evaluations, search {:.2} s, run {:.2} s -> {}",
        // user text on a terminal: no control character (an escape
        // sequence, a line break) reaches it
        crate::export::one_line(&report.name),
        o.optimum.objective,
        o.optimum.sigma_r_ratio,
        o.optimum.sigma_p_ratio,
        if report.feasible {
            "feasible"
        } else if report.interrupted && report.constraints.all_hold() && !report.clarabel_check.complete {
            // Ctrl-C cut the recheck short: the closed form's verdict stands alone
            "feasible by the closed form (the Clarabel recheck was cut short)"
        } else {
            "INFEASIBLE"
        },
        if report.interrupted { ", interrupted" } else { "" },
        report.evaluations,
        report.search_s,
        report.elapsed_s,
        out.display()
    );
    if !report.converged && !report.interrupted {
        let best = &report.trace[report.best_start];
        let s = crate::optimise::solvers::settling(best, report.solver.tolerance);
        let fall = if s.change.is_finite() {
            format!(
                "its cost still fell by {} over its last {} iterations",
                crate::plot::fmt_sig(s.change, 3),
                s.window
            )
        } else {
            format!("it ran only {} iterations", best.iterations)
        };
        eprintln!(
            "warning: the best start stopped at optimiser.max_iterations = {} before its cost settled ({fall}, more \
             than the tolerance {}): the result may not be converged (raise max_iterations, or try the other method)",
            report.solver.max_iterations,
            crate::plot::fmt_sig(report.solver.tolerance, 3)
        );
    }
    if let Some(r) = &report.robustness {
        warn_about_robustness(r, report.unit);
    }
    if let Some(a) = &report.accuracy {
        super::warnings::tell_accuracy(a, report.unit, "the task grid");
    }
    if report.interrupted {
        return Ok(EXIT_INTERRUPTED);
    }
    if !report.feasible {
        let mut failing = report.constraints.failing();
        if report.clarabel_check.holds == Some(false) {
            failing.push("clarabel_check");
        }
        eprintln!(
            "warning: no design found satisfies every constraint; the best violates {} (see \"constraints\" and \
             \"failures\" in the report)",
            failing.join(", ")
        );
        for f in &report.failures {
            eprintln!("  {}: {}", f.constraint, crate::export::one_line(&f.message));
        }
        if report
            .robustness
            .as_ref()
            .is_some_and(|r| r.settings.max_rotation.is_some())
            && !failing.contains(&"robustness")
        {
            eprintln!(
                "note: the constraints compete in the search, so a robustness.max_rotation the family cannot meet \
                 together with the others can show as another constraint failing; try the spec with a looser \
                 bound (or none) to see which"
            );
        }
        return Ok(EXIT_INFEASIBLE);
    }
    Ok(0)
}

/// The search's line on a terminal: evaluations of the most the settings
/// allow, the starts ended, the best cost so far and whether a feasible
/// design has been seen (and its cost, when the best is infeasible).
fn search_message(b: &crate::optimise::objective::BestSoFar, bound: u64, starts: u64) -> String {
    let share = if bound > 0 {
        format!(" ({:.0} %)", 100.0 * b.evaluations as f64 / bound as f64)
    } else {
        String::new()
    };
    let best = if !b.cost.is_finite() {
        "no design evaluated yet".to_string()
    } else {
        match b.feasible {
            Some(f) if f == b.cost => format!("best cost {}, feasible", crate::plot::fmt_sig(f, 7)),
            Some(f) => format!(
                "best cost {} (infeasible; best feasible {})",
                crate::plot::fmt_sig(b.cost, 7),
                crate::plot::fmt_sig(f, 7)
            ),
            None => format!("best cost {}, no feasible design yet", crate::plot::fmt_sig(b.cost, 7)),
        }
    };
    format!(
        "search: {} of at most {} evaluations{share}, {} of {starts} starts done; {best}",
        b.evaluations, bound, b.starts_done
    )
}

#[cfg(test)]
mod tests {
    use super::search_message;
    use crate::optimise::objective::BestSoFar;

    #[test]
    fn the_search_line_says_the_total_the_best_and_its_feasibility() {
        let b = |cost: f64, feasible: Option<f64>| BestSoFar {
            evaluations: 2000,
            starts_done: 1,
            cost,
            feasible,
        };
        assert_eq!(
            search_message(&b(0.8847861, Some(0.8847861)), 8000, 4),
            "search: 2000 of at most 8000 evaluations (25 %), 1 of 4 starts done; best cost 0.8847861, feasible"
        );
        assert_eq!(
            search_message(&b(0.5, Some(0.9)), 8000, 4),
            "search: 2000 of at most 8000 evaluations (25 %), 1 of 4 starts done; best cost 0.5 (infeasible; best feasible 0.9)"
        );
        assert!(search_message(&b(8.0, None), 8000, 4).ends_with("best cost 8, no feasible design yet"));
        assert!(search_message(&b(f64::INFINITY, None), 8000, 4).ends_with("no design evaluated yet"));
    }
}
