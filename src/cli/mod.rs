//! Command-line interface (clap). Thin: parse arguments, call the library,
//! write the output, turn errors into a message on stderr and an exit code.
//!
//! Exit codes: 0 success; 1 invalid input or an output that cannot be written
//! (the message names the file, field and value); 2 bad command-line usage.
//!
//! One file per command: `analyse.rs`, `workspace.rs`, `profile.rs`,
//! `map.rs`, `optimise.rs`, `pareto.rs`, `sweep.rs`, `dkp.rs`, `errors.rs`,
//! `tolerance.rs`, `trajectory.rs`, `simulate.rs`, `html.rs`, `export.rs`,
//! `schemas.rs`, `bench.rs`; the helpers they share in `common.rs`,
//! `outputs.rs` and `warnings.rs`.

use std::ffi::OsString;

use clap::{Parser, Subcommand};

use crate::spec::{SpecError, COMMAND_LINE};

mod analyse;
mod bench;
mod common;
mod compare;
mod dkp;
mod errors;
mod export;
mod html;
mod init;
mod map;
mod optimise;
mod optimise_warnings;
mod outputs;
mod pareto;
mod profile;
mod schemas;
mod simulate;
mod sweep;
mod tolerance;
mod trajectory;
mod warnings;
mod workspace;

// the helpers the commands share, by the names they use (`super::Outputs`);
// the public ones at the paths they have always had (`crate::cli::load_design`)
pub(crate) use common::check_work;
use common::{check_error_bound, check_samples, counts, design_of, log_stage, progress_bar, spinner, svg_plot_path};
pub use common::{clip_quoted, load_design, EXIT_INFEASIBLE, EXIT_INTERRUPTED, EXIT_NO_POSE, MAX_ECHOED, MAX_MESSAGE};
use outputs::{ensure_finite, file, optional_files, Outputs};
use warnings::{warn_about_pose, warn_body, warn_crossings, warn_touching};
use workspace::resolve_grid;

/// Design and check purely-translational cable-suspended parallel robots.
#[derive(Debug, Parser)]
#[command(name = "cspr", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Worker threads of the parallel parts (default: RAYON_NUM_THREADS,
    /// else one per core); results do not depend on it.
    #[arg(long, global = true, value_name = "N")]
    threads: Option<usize>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Evaluate a design at given positions: lengths, J = M^-T, sigma_p,
    /// sigma_r and their splits, norms, singularities, tensions (JSON).
    Analyse(analyse::AnalyseArgs),
    /// Summarise a workspace grid: static equilibrium and wrench-feasible
    /// workspace, sigma_p / sigma_r statistics, worst points (JSON).
    Workspace(workspace::WorkspaceArgs),
    /// Sensitivities along a vertical line and their minima (the paper's
    /// Fig. 3), JSON, optionally an SVG plot.
    Profile(profile::ProfileArgs),
    /// Maps of sigma_r and sigma_p on a horizontal slice with the static
    /// workspace boundary and the singularity loci (Figs. 2, 4), JSON and PNGs.
    Map(map::MapArgs),
    /// Write a starter optimisation spec (JSON) from a room, a task box and
    /// the platform's mass: the free family fitted under the room's ceiling,
    /// ready for `cspr optimise`.
    Init(init::InitArgs),
    /// Optimise a design: search a family of layouts for the smallest
    /// sigma_r / sigma_p over the task workspace under its constraints, write
    /// the design report (JSON) and its plots.
    Optimise(optimise::OptimiseArgs),
    /// The Pareto front of sigma_r against sigma_p of an optimisation spec
    /// (the epsilon-constraint method over the optimiser, the same
    /// constraints), its knee and the weighted optimum (JSON, optionally an
    /// SVG plot).
    Pareto(pareto::ParetoArgs),
    /// Parameter study of an optimisation spec: J, sigma_r, sigma_p, the
    /// margins, clearances and feasibility over a 1-D or 2-D sweep of family
    /// parameters (JSON, a line plot or heatmaps).
    Sweep(sweep::SweepArgs),
    /// Direct kinematics: the pose (position and rotation) that six cable
    /// lengths give, by Newton / Levenberg-Marquardt (JSON).
    Dkp(dkp::DkpArgs),
    /// Error analysis at a pose: the nonlinear platform (direct kinematics)
    /// under cable-length errors bounded by D, at the 64 sign vertices and at
    /// random samples, against the bounds sigma_p D and sigma_r D (JSON).
    Errors(errors::ErrorsArgs),
    /// Manufacturing tolerances: the platform's position and rotation errors
    /// when every coordinate of every exit and attachment point is off by at
    /// most E, by the direct kinematics (64 worst-first-order vertices and
    /// random samples) beside the first-order model, at a pose or over a
    /// grid (JSON).
    Tolerance(tolerance::ToleranceArgs),
    /// Trajectory validation (the paper's Fig. 6): for each row of a CSV log
    /// of commanded and measured (encoder) cable lengths, the direct
    /// kinematics of both, the position error and rotation angle between
    /// them against sigma_p |d rho|_inf and sigma_r |d rho|_inf (JSON,
    /// optionally an SVG plot).
    Trajectory(trajectory::TrajectoryArgs),
    /// Write such a log (CSV) for a rest-to-rest motion through given points:
    /// minimum-jerk profile, encoder noise, bias and quantisation, seeded.
    Simulate(simulate::SimulateArgs),
    /// Optimise reports side by side: parameters, objective, metrics,
    /// constraints, build sheets and accuracy, with the differences from the
    /// first (JSON, optionally an HTML page).
    Compare(compare::CompareArgs),
    /// One-page HTML report of an optimise report: parameters, metrics,
    /// constraints, layout, maps, profile, convergence, in one self-contained
    /// file (inline SVG and PNG, no network).
    Html(html::HtmlArgs),
    /// CAD exports of a design (from an optimise report or a design spec): a
    /// DXF drawing (top and side views on named layers), an OpenSCAD model or
    /// a CSV table of the cables, in the design unit.
    Export(export::ExportArgs),
    /// Write the JSON Schemas of the design spec, the points file, the
    /// optimisation spec and the reports (optimise, analyse, workspace,
    /// profile, map, dkp, errors, tolerance, trajectory, pareto, sweep,
    /// compare) into a folder.
    Schemas(schemas::SchemasArgs),
    /// Measure the kernels, the workspace summary and the optimiser's
    /// objective on this machine (JSON on stdout).
    Bench(bench::BenchArgs),
}

/// Everything that can go wrong after the command line parsed.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// bad input file or value
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// output could not be written
    #[error(transparent)]
    Write(#[from] crate::io::WriteError),
    /// outputs refused before the work
    #[error(transparent)]
    Output(#[from] crate::io::OutputError),
    /// a plot could not be drawn
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// anything else, already worded for the user
    #[error("{0}")]
    Other(String),
    /// a command line that cannot work (exit code 2), already worded
    #[error("{0}")]
    Usage(String),
}

/// Run the command line; returns the process exit code.
pub fn run<I: IntoIterator<Item = OsString>>(args: I) -> i32 {
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let signals = Signals::install();
    let result = match threads(cli.threads) {
        Err(e) => Err(e),
        Ok(()) => match cli.command {
            Command::Analyse(a) => analyse::analyse(a).map(|_| 0),
            Command::Workspace(w) => workspace::workspace(w).map(|_| 0),
            Command::Profile(p) => profile::profile(p).map(|_| 0),
            Command::Map(m) => map::map(m).map(|_| 0),
            Command::Optimise(o) => optimise::optimise(o, &signals),
            Command::Pareto(a) => pareto::pareto(a, &signals),
            Command::Sweep(a) => sweep::sweep(a).map(|_| 0),
            Command::Dkp(a) => dkp::dkp(a),
            Command::Errors(a) => errors::errors(a).map(|_| 0),
            Command::Tolerance(a) => tolerance::tolerance(a).map(|_| 0),
            Command::Trajectory(a) => trajectory::trajectory(a),
            Command::Simulate(a) => simulate::simulate(a).map(|_| 0),
            Command::Html(a) => html::html(a).map(|_| 0),
            Command::Compare(a) => compare::compare(a).map(|_| 0),
            Command::Export(a) => export::export(a).map(|_| 0),
            Command::Init(a) => init::init(a).map(|_| 0),
            Command::Schemas(a) => schemas::schemas(a).map(|_| 0),
            Command::Bench(b) => bench::bench(b).map(|_| 0),
        },
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", clip_quoted(&e.to_string()));
            let usage = match &e {
                CliError::Usage(_) | CliError::Output(crate::io::OutputError::Usage(_)) => true,
                CliError::Spec(SpecError::Invalid { origin, .. }) => origin == COMMAND_LINE,
                _ => false,
            };
            if usage {
                2
            } else {
                1
            }
        }
    }
}

/// Start `--threads` worker threads (else rayon's default).
fn threads(n: Option<usize>) -> Result<(), CliError> {
    let Some(n) = n else { return Ok(()) };
    let max = crate::defaults::MAX_THREADS;
    if !(1..=max).contains(&n) {
        return Err(SpecError::invalid(COMMAND_LINE, "--threads", format!("{n}: expected 1 to {max} threads")).into());
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build_global()
        .map_err(|e| CliError::Other(format!("--threads {n}: cannot start the threads: {e}")))
}

/// Ctrl-C and SIGTERM, for every command: the temporary files of outputs not
/// yet written are removed and the process exits with 130; except while a
/// command has asked for a graceful stop (the optimiser's search), when the
/// first signal only sets `interrupt` and a second one exits.
struct Signals {
    interrupt: std::sync::Arc<std::sync::atomic::AtomicBool>,
    graceful: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

impl Signals {
    fn install() -> Self {
        use std::sync::atomic::{AtomicBool, Ordering};
        use std::sync::Arc;
        let s = Signals {
            interrupt: Arc::new(AtomicBool::new(false)),
            graceful: Arc::new(AtomicBool::new(false)),
        };
        let (interrupt, graceful) = (s.interrupt.clone(), s.graceful.clone());
        // when the first stop request came: a second within SIGNAL_WINDOW
        // (`timeout` signals the process, then its group) is the same request
        let first = std::sync::Mutex::new(None::<std::time::Instant>);
        let _ = ctrlc::set_handler(move || {
            if graceful.load(Ordering::SeqCst) {
                let mut at = first.lock().unwrap_or_else(|e| e.into_inner());
                if !interrupt.swap(true, Ordering::SeqCst) {
                    *at = Some(std::time::Instant::now());
                    eprintln!("\ninterrupted: stopping and writing the best result so far (again to quit at once)");
                    return;
                }
                if at.is_some_and(|t| t.elapsed() < SIGNAL_WINDOW) {
                    return;
                }
            }
            crate::io::remove_live_temporaries();
            std::process::exit(EXIT_INTERRUPTED);
        });
        s
    }
}

/// A second stop request within this time of the first is the same request
/// (not "quit at once"): `timeout` and a terminal's process group deliver
/// one signal twice.
pub const SIGNAL_WINDOW: std::time::Duration = std::time::Duration::from_secs(1);
