//! Command-line interface (clap). Thin: parse arguments, call the library,
//! write the output, turn errors into a message on stderr and an exit code.
//!
//! Exit codes: 0 success; 1 invalid input or an output that cannot be written
//! (the message names the file, field and value); 2 bad command-line usage.

use crate::defaults::MAX_GRID_OUT_POINTS;
use std::ffi::OsString;
use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand};

use crate::design::{Design, Vec3};
use crate::spec::{coordinate_flag, parse_point_arg, DesignSpec, PointsSpec, SpecError, COMMAND_LINE};

mod bench;
mod dkp;
mod export;
mod html;
mod pareto;
mod schemas;
mod sweep;
mod tolerance;
mod trajectory;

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
    Analyse(AnalyseArgs),
    /// Summarise a workspace grid: static equilibrium and wrench-feasible
    /// workspace, sigma_p / sigma_r statistics, worst points (JSON).
    Workspace(WorkspaceArgs),
    /// Sensitivities along a vertical line and their minima (the paper's
    /// Fig. 3), JSON, optionally an SVG plot.
    Profile(ProfileArgs),
    /// Maps of sigma_r and sigma_p on a horizontal slice with the static
    /// workspace boundary and the singularity loci (Figs. 2, 4), JSON and PNGs.
    Map(MapArgs),
    /// Optimise a design: search a family of layouts for the smallest
    /// sigma_r / sigma_p over the task workspace under its constraints, write
    /// the design report (JSON) and its plots.
    Optimise(OptimiseArgs),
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
    Errors(ErrorsArgs),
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
    Simulate(trajectory::SimulateArgs),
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
    /// profile, map, dkp, errors, tolerance, trajectory, pareto, sweep) into a folder.
    Schemas(schemas::SchemasArgs),
    /// Measure the kernels, the workspace summary and the optimiser's
    /// objective on this machine (JSON on stdout).
    Bench(bench::BenchArgs),
}

#[derive(Debug, Args)]
struct ErrorsArgs {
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

#[derive(Debug, Args)]
struct OptimiseArgs {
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

#[derive(Debug, Args)]
struct ProfileArgs {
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

#[derive(Debug, Args)]
struct MapArgs {
    /// Design spec (JSON).
    design: PathBuf,
    /// Height of the slice, design unit.
    #[arg(long, allow_hyphen_values = true)]
    z: f64,
    /// xmin,ymin,xmax,ymax (default: the spec's workspace box, else the exit
    /// points' extent).
    #[arg(long, value_name = "XMIN,YMIN,XMAX,YMAX", allow_hyphen_values = true)]
    box2d: Option<String>,
    /// Samples nx,ny (2 to 2000 each).
    #[arg(long, value_name = "NX,NY", default_value = "161,161", allow_hyphen_values = true)]
    n: String,
    /// Write the JSON here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Write sigma_r.png and sigma_p.png into this folder.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

#[derive(Debug, Args)]
struct WorkspaceArgs {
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

#[derive(Debug, Args)]
struct AnalyseArgs {
    /// Design spec (JSON).
    design: PathBuf,
    /// Points file {"points": [[x, y, z], ...]}, in the design's unit.
    #[arg(long, value_name = "POINTS.json")]
    points: Option<PathBuf>,
    /// One position x,y,z in the design's unit (repeatable; negative values
    /// accepted: --point -1,0,-2 or --point=-1,0,-2).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    point: Vec<String>,
    /// Write the report here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Output format; every format is written as the poses are computed, so
    /// memory stays small for millions of points.
    #[arg(long, value_enum, default_value_t = FormatChoice::Json)]
    format: FormatChoice,
}

/// Output format of `cspr analyse`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum FormatChoice {
    /// one pretty-printed JSON document
    Json,
    /// the same document on one line
    Compact,
    /// JSON Lines: a header line, then one pose per line
    Jsonl,
    /// one row per pose, units in the column names (no Jacobian, no
    /// worst-error patterns)
    Csv,
}

impl From<FormatChoice> for crate::report::analyse::PoseFormat {
    fn from(f: FormatChoice) -> Self {
        use crate::report::analyse::PoseFormat;
        match f {
            FormatChoice::Json => PoseFormat::Json,
            FormatChoice::Compact => PoseFormat::Compact,
            FormatChoice::Jsonl => PoseFormat::Jsonl,
            FormatChoice::Csv => PoseFormat::Csv,
        }
    }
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

/// Refuse a search whose estimated work, `evaluations` (an upper bound) x
/// `points` task grid points, is above `--max-work` (default
/// [`crate::defaults::MAX_WORK`]); on a terminal, say the estimate.
pub(crate) fn check_work(evaluations: f64, points: usize, max: Option<f64>) -> Result<(), CliError> {
    let work = evaluations * points as f64;
    let cap = max.unwrap_or(crate::defaults::MAX_WORK);
    if !(cap.is_finite() && cap > 0.0) {
        return Err(SpecError::invalid(
            COMMAND_LINE,
            "--max-work",
            format!(
                "{}: expected a positive number of task-point evaluations",
                crate::spec::fmt_num(cap)
            ),
        )
        .into());
    }
    // the 2-core rate of the default spec, for a rough time
    let hours = work / 1e8 / 3600.0;
    if work > cap {
        return Err(SpecError::invalid(
            COMMAND_LINE,
            "--max-work",
            format!(
                "the search may take up to {work:.2e} task-point evaluations ({evaluations:.2e} objective evaluations \
                 x {points} grid points, about {hours:.1} h at 10^8 points/s), above the limit {cap:.2e}: lower \
                 optimiser.starts, max_iterations, particles or the grid, or raise --max-work"
            ),
        )
        .into());
    }
    if std::io::IsTerminal::is_terminal(&std::io::stderr()) && work > 1e9 {
        eprintln!(
            "work: at most {work:.2e} task-point evaluations (about {:.0} s at 10^8 points/s)",
            work / 1e8
        );
    }
    Ok(())
}

/// Longest quoted value an error message echoes in full, characters.
pub const MAX_ECHOED: usize = 80;

/// Longest error message printed in full, characters.
pub const MAX_MESSAGE: usize = 2000;

/// An error message with every quoted value ('...', "...", `...`) longer
/// than [`MAX_ECHOED`] characters cut to its start and its length, and the
/// whole message to [`MAX_MESSAGE`]: a 1 MB `unit` string gives a short
/// line, not a 1 MB one. An apostrophe between letters (the design's) is
/// not a quote.
pub fn clip_quoted(msg: &str) -> String {
    let chars: Vec<char> = msg.chars().collect();
    let mut out = String::with_capacity(msg.len().min(4 * MAX_MESSAGE));
    let mut k = 0;
    let letter = |i: Option<usize>| i.and_then(|i| chars.get(i)).is_some_and(|c| c.is_alphanumeric());
    while k < chars.len() {
        let q = chars[k];
        let opens = matches!(q, '"' | '`') || (q == '\'' && !letter(k.checked_sub(1)));
        let close = if opens {
            (k + 1..chars.len()).find(|&j| chars[j] == q && (q != '\'' || !letter(Some(j + 1))))
        } else {
            None
        };
        match close {
            Some(j) if j - k - 1 > MAX_ECHOED => {
                out.push(q);
                out.extend(&chars[k + 1..k + 1 + MAX_ECHOED - 20]);
                out.push_str(&format!("... [{} characters]", j - k - 1));
                out.push(q);
                k = j + 1;
            }
            Some(j) => {
                out.extend(&chars[k..=j]);
                k = j + 1;
            }
            None => {
                out.push(q);
                k += 1;
            }
        }
    }
    let n = out.chars().count();
    if n > MAX_MESSAGE {
        let mut cut: String = out.chars().take(MAX_MESSAGE).collect();
        cut.push_str(&format!("... [message cut: {n} characters]"));
        return cut;
    }
    out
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
            Command::Analyse(a) => analyse(a).map(|_| 0),
            Command::Workspace(w) => workspace(w).map(|_| 0),
            Command::Profile(p) => profile(p).map(|_| 0),
            Command::Map(m) => map(m).map(|_| 0),
            Command::Optimise(o) => optimise(o, &signals),
            Command::Pareto(a) => pareto::pareto(a, &signals),
            Command::Sweep(a) => sweep::sweep(a).map(|_| 0),
            Command::Dkp(a) => dkp::dkp(a),
            Command::Errors(a) => errors(a).map(|_| 0),
            Command::Tolerance(a) => tolerance::tolerance(a).map(|_| 0),
            Command::Trajectory(a) => trajectory::trajectory(a),
            Command::Simulate(a) => trajectory::simulate(a).map(|_| 0),
            Command::Html(a) => html::html(a).map(|_| 0),
            Command::Export(a) => export::export(a).map(|_| 0),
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

/// The outputs of a command: staged while it runs, written together at the
/// end; the JSON report to its `--out` file, or to stdout after the files.
struct Outputs {
    staging: crate::io::Staging,
}

impl Outputs {
    /// Check every output before the work (see [`crate::io::plan`]).
    fn plan(inputs: &[&Path], outputs: &[crate::io::Output<'_>]) -> Result<Self, CliError> {
        crate::io::plan(inputs, outputs)?;
        Ok(Outputs {
            staging: crate::io::Staging::new(),
        })
    }

    /// Stage rendered files (a folder output's files: the folder may be new).
    fn put_files(&mut self, files: &crate::figures::Rendered) -> Result<(), CliError> {
        for (path, bytes) in files {
            self.staging.put_in_new_folder(path, bytes)?;
        }
        Ok(())
    }

    /// [`Outputs::finish`] for a JSON report: serialised straight into the
    /// staged file (or stdout) instead of into a string first, so that a
    /// large report (10^6 trajectory rows, a 2000 x 2000 map) is never held
    /// twice in memory.
    fn finish_json<T: serde::Serialize>(mut self, report: &T, out: Option<&Path>) -> Result<(), CliError> {
        use std::io::Write;
        if let Some(path) = out {
            self.staging.put_streamed(path, |w| {
                crate::report::write_json(w, report).map_err(|e| crate::io::WriteError::new(path, e))
            })?;
            self.staging.commit()?;
            return Ok(());
        }
        self.staging.commit()?;
        let mut stdout = std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock());
        match crate::report::write_json(&mut stdout, report).and_then(|_| stdout.flush()) {
            // the reader stopped reading (`| head`): not an error
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
            r => r.map_err(|e| CliError::Other(format!("stdout: {e}"))),
        }
    }

    /// Stage `text` for `out`, commit everything, then print `text` to
    /// stdout when there is no `out`.
    fn finish(mut self, text: &str, out: Option<&Path>) -> Result<(), CliError> {
        if let Some(path) = out {
            self.staging.put(path, text.as_bytes())?;
        }
        self.staging.commit()?;
        match out {
            Some(_) => Ok(()),
            None => {
                use std::io::Write;
                let mut stdout = std::io::stdout().lock();
                match stdout.write_all(text.as_bytes()).and_then(|_| stdout.flush()) {
                    // the reader stopped reading (`| head`): not an error
                    Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
                    r => r.map_err(|e| CliError::Other(format!("stdout: {e}"))),
                }
            }
        }
    }
}

/// A file output.
fn file<'a>(flag: &'a str, path: &'a Path) -> crate::io::Output<'a> {
    crate::io::Output {
        flag,
        path,
        target: crate::io::Target::File,
    }
}

/// The file outputs among optional (flag, path) pairs.
fn optional_files<'a>(flags: &[(&'a str, &'a Option<PathBuf>)]) -> Vec<crate::io::Output<'a>> {
    flags
        .iter()
        .filter_map(|&(f, p)| p.as_deref().map(|p| file(f, p)))
        .collect()
}

/// Load and validate a design spec file (warning on stderr when its size is
/// implausible for its unit).
pub fn load_design(path: &Path) -> Result<Design, CliError> {
    let spec = DesignSpec::from_file(path)?.validate(&path.display().to_string())?;
    design_of(&spec, path)
}

/// The design of a checked spec, with the unit warning.
fn design_of(spec: &crate::spec::CheckedSpec, path: &Path) -> Result<Design, CliError> {
    let origin = path.display().to_string();
    let design = Design::from_checked(spec, &origin, crate::defaults::Tolerances::default())?;
    if let Some(w) = design.unit_warning() {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok(design)
}

/// Cable pairs (0-based) as the reports name them: "1-4, 2-5".
fn cable_list(pairs: &[(usize, usize)]) -> String {
    pairs
        .iter()
        .map(|(i, j)| format!("{}-{}", i + 1, j + 1))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A warning on stderr when cables cross `where_` (the exact check of
/// [`crate::workspace::interference`]).
fn warn_crossings(path: &Path, pairs: &[(usize, usize)], where_: &str) {
    if !pairs.is_empty() {
        eprintln!(
            "warning: {}: cables {} cross {where_}: the platform cannot be there without them passing \
             through each other (see README, \"Cable interference\")",
            path.display(),
            cable_list(pairs)
        );
    }
}

/// A warning on stderr when the two closest cables come within the cable
/// diameter (they touch) somewhere on the points analysed.
fn warn_touching(path: &Path, design: &Design, diameter: f64, closest: Option<(f64, (usize, usize), Vec3)>) {
    if let Some((d, pair, at)) = closest.filter(|c| c.0 < diameter) {
        eprintln!(
            "warning: {}: cables {} come within {} {u} of each other at ({}) {u}, below cable_diameter = {} {u}: \
             they touch",
            path.display(),
            cable_list(&[pair]),
            crate::plot::fmt_sig(d, 4),
            at.iter()
                .map(|&x| crate::plot::fmt_sig(x, 6))
                .collect::<Vec<_>>()
                .join(", "),
            crate::spec::fmt_num(diameter),
            u = design.unit()
        );
    }
}

/// A warning on stderr when a cable enters the platform body, or its axis
/// comes within half the cable diameter of it, somewhere on the points
/// analysed: ((clearance, cable 1-based), where).
fn warn_body(path: &Path, design: &Design, diameter: f64, closest: Option<((f64, usize), Vec3)>) {
    let Some(((d, cable), at)) = closest else { return };
    let at = at
        .iter()
        .map(|&x| crate::plot::fmt_sig(x, 6))
        .collect::<Vec<_>>()
        .join(", ");
    let u = design.unit();
    if d <= 0.0 {
        eprintln!(
            "warning: {}: cable {cable} passes through the platform body at ({at}) {u} (see README, \"Cable \
             interference\")",
            path.display()
        );
    } else if d < 0.5 * diameter {
        eprintln!(
            "warning: {}: cable {cable} comes within {} {u} of the platform body at ({at}) {u}, below half the \
             cable_diameter = {} {u}: it touches",
            path.display(),
            crate::plot::fmt_sig(d, 4),
            crate::spec::fmt_num(diameter)
        );
    }
}

fn analyse(args: AnalyseArgs) -> Result<(), CliError> {
    let inputs: Vec<&Path> = std::iter::once(args.design.as_path())
        .chain(args.points.as_deref())
        .collect();
    let outs: Vec<_> = args.out.as_deref().map(|p| file("--out", p)).into_iter().collect();
    let outputs = Outputs::plan(&inputs, &outs)?;
    let origin = args.design.display().to_string();
    let spec = DesignSpec::from_file(&args.design)?.validate(&origin)?;
    let design = design_of(&spec, &args.design)?;
    let req = spec.requirement;
    let mut points: Vec<Vec3> = Vec::new();
    if let Some(p) = &args.points {
        let file = PointsSpec::from_file(p)?;
        let origin = p.display().to_string();
        if let Some(u) = file.unit.filter(|&u| u != design.unit()) {
            return Err(SpecError::invalid(
                &origin,
                "unit",
                format!(
                    "\"{u}\": the points are in {u}, the design {} is in {}; write both in one unit",
                    args.design.display(),
                    design.unit()
                ),
            )
            .into());
        }
        points.extend(file.validate(&origin)?);
    }
    for text in &args.point {
        points.push(parse_point_arg(text, "--point")?);
    }
    if points.is_empty() {
        return Err(CliError::Usage(
            "no positions given: use --points POINTS.json and/or --point x,y,z".into(),
        ));
    }
    {
        // the closest cables over the points, and the pairs that cross at one
        use rayon::prelude::*;
        let clear: Vec<_> = points
            .par_iter()
            .map(|p| crate::pose::interference::cable_clearance(&design, p))
            .collect();
        let touching = 1e-9 * design.scale();
        let crossing: Vec<(usize, usize)> = crate::pose::interference::CABLE_PAIRS
            .iter()
            .copied()
            .filter(|&(i, j)| {
                clear.iter().zip(&points).any(|(c, p)| {
                    c.distance <= touching && crate::pose::interference::cable_distance(&design, p, i, j) <= touching
                })
            })
            .collect();
        let at = |k: usize| points[k];
        warn_crossings(&args.design, &crossing, "at some of the positions analysed");
        let closest = (0..clear.len())
            .min_by(|&a, &b| clear[a].distance.total_cmp(&clear[b].distance))
            .map(|k| (clear[k].distance, clear[k].cables, at(k)));
        if crossing.is_empty() {
            warn_touching(&args.design, &design, spec.cable_diameter, closest);
        }
    }
    if let Some(body) = &spec.platform_body {
        use rayon::prelude::*;
        let closest = points
            .par_iter()
            .map(|p| (crate::pose::body::body_clearance(&design, body, p), *p))
            .min_by(|a, b| a.0.distance.total_cmp(&b.0.distance))
            .map(|(c, p)| ((c.distance, c.cable + 1), p));
        warn_body(&args.design, &design, spec.cable_diameter, closest);
    }
    let job = crate::report::analyse::AnalyseJob {
        body: spec.platform_body.as_ref(),
        design: &design,
        req: &req,
        points: &points,
    };
    let format = args.format.into();
    let stopped = |e: crate::report::analyse::StreamError, shown: &Path| match e {
        crate::report::analyse::StreamError::Io(e) => CliError::Write(crate::io::WriteError::new(shown, e)),
        e => CliError::Other(format!("{e}; nothing written")),
    };
    let mut outputs = outputs;
    match args.out.as_deref() {
        Some(path) => {
            outputs
                .staging
                .put_streamed(path, |w| job.write(w, format).map_err(|e| stopped(e, path)))?;
            outputs.staging.commit()?;
        }
        None => {
            // stdout cannot be staged: an internal error after the first
            // chunk leaves a truncated document there (and exit code 1)
            let mut stdout = std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock());
            match job
                .write(&mut stdout, format)
                .and_then(|_| std::io::Write::flush(&mut stdout).map_err(Into::into))
            {
                // the reader stopped reading (`| head`): not an error
                Err(crate::report::analyse::StreamError::Io(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => {}
                r => r.map_err(|e| stopped(e, Path::new("stdout")))?,
            }
        }
    }
    Ok(())
}

/// Parse `k` comma-separated counts from a flag.
fn counts(text: &str, flag: &str) -> Result<Vec<usize>, SpecError> {
    text.split(',')
        .map(|p| {
            p.trim().parse::<usize>().map_err(|_| {
                SpecError::invalid(
                    COMMAND_LINE,
                    flag,
                    format!("'{text}': '{}' is not a whole number >= 1", p.trim()),
                )
            })
        })
        .collect()
}

/// A stderr progress bar for long runs on a terminal; silent otherwise.
fn progress_bar(total: u64, min_total: u64) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if total < min_total || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(total);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} points ({eta} left)")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    Some(bar)
}

/// The grid of `cspr workspace`: the spec's workspace section with `--box`
/// and `--n` (each optional) put over it, in one step.
fn resolve_grid(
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

fn workspace(args: WorkspaceArgs) -> Result<(), CliError> {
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

fn profile(args: ProfileArgs) -> Result<(), CliError> {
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

/// The slice of `cspr map`: `--box2d` over the spec's workspace box over the
/// exit points' extent, and `--n`, in one step: x range, y range, samples.
#[allow(clippy::type_complexity)]
fn resolve_slice(
    from_spec: Option<crate::workspace::grid::Grid>,
    design: &Design,
    box2d: Option<&str>,
    n_text: &str,
    origin: &str,
) -> Result<((f64, f64), (f64, f64), (usize, usize)), CliError> {
    let (x, y) = match (box2d, from_spec) {
        (Some(b), _) => {
            let v = crate::spec::parse_coordinates::<4>(b, "--box2d", "xmin,ymin,xmax,ymax")?;
            if v[0] >= v[2] || v[1] >= v[3] {
                return Err(SpecError::invalid(
                    COMMAND_LINE,
                    "--box2d",
                    format!("'{b}': expected xmin < xmax and ymin < ymax"),
                )
                .into());
            }
            ((v[0], v[2]), (v[1], v[3]))
        }
        (None, Some(g)) => ((g.min[0], g.max[0]), (g.min[1], g.max[1])),
        (None, None) => {
            let lo = design.a().iter().fold(Vec3::repeat(f64::INFINITY), |m, a| m.inf(a));
            let hi = design.a().iter().fold(Vec3::repeat(f64::NEG_INFINITY), |m, a| m.sup(a));
            for (axis, l, h) in [("x", lo.x, hi.x), ("y", lo.y, hi.y)] {
                if h <= l {
                    return Err(CliError::Usage(format!(
                        "{origin}: no --box2d and no workspace section, and the exit points span no width in \
                         {axis} (all at {axis} = {l}): give --box2d=xmin,ymin,xmax,ymax"
                    )));
                }
            }
            ((lo.x, hi.x), (lo.y, hi.y))
        }
    };
    let n = counts(n_text, "--n")?;
    let max = crate::defaults::MAX_MAP_SAMPLES_PER_AXIS;
    if n.len() != 2 || n.iter().any(|&k| !(2..=max).contains(&k)) {
        return Err(SpecError::invalid(
            COMMAND_LINE,
            "--n",
            format!("'{}': expected nx,ny, each 2 to {max}", n_text),
        )
        .into());
    }
    Ok((x, y, (n[0], n[1])))
}

fn map(args: MapArgs) -> Result<(), CliError> {
    use crate::kernel::WorkspaceKernel;
    use crate::workspace::grid::Grid;
    let origin = args.design.display().to_string();
    let spec = DesignSpec::from_file(&args.design)?.validate(&origin)?;
    let design = design_of(&spec, &args.design)?;
    let req = spec.requirement;
    let z = coordinate_flag(args.z, "--z")?;
    if let Some(p) = &args.plot {
        if p.extension()
            .is_some_and(|e| ["png", "svg"].iter().any(|x| e.eq_ignore_ascii_case(x)))
        {
            return Err(CliError::Usage(format!(
                "--plot {}: map writes two images ({}) into a folder: give the folder",
                p.display(),
                crate::figures::MAP_FILES.join(", ")
            )));
        }
    }
    let mut outs: Vec<_> = args.out.as_deref().map(|p| file("--out", p)).into_iter().collect();
    if let Some(p) = &args.plot {
        outs.push(crate::io::Output {
            flag: "--plot",
            path: p,
            target: crate::io::Target::Folder(&crate::figures::MAP_FILES),
        });
    }
    let mut outputs = Outputs::plan(&[args.design.as_path()], &outs)?;
    let (x, y, n) = resolve_slice(
        spec.workspace.map(Grid::from),
        &design,
        args.box2d.as_deref(),
        &args.n,
        &origin,
    )?;
    let kernel = WorkspaceKernel::new(&design, &req);
    let m = crate::workspace::map::slice_map(&design, &kernel, z, x, y, n);
    if let Some(dir) = &args.plot {
        outputs.put_files(&crate::figures::map_plots(dir, &design, &m, req.explicit)?)?;
    }
    let report = crate::report::MapReport::new(&design, &m, req.explicit);
    outputs.finish_json(&report, args.out.as_deref())
}

/// Exit code of `cspr dkp` when no pose was found (the report is written,
/// with `"converged": false`), as of `cspr optimise` for no feasible design.
pub const EXIT_NO_POSE: i32 = 3;

/// Warn on stderr when a non-singular pose given by `flag` is one the robot
/// cannot rest at (outside the static equilibrium workspace: a cable would
/// be slack under gravity) or is close to a singularity (the indices are
/// then large, often a sign of a point in the wrong unit).
fn warn_about_pose(design: &Design, p: &Vec3, flag: &str) {
    let r = crate::pose::evaluate(design, p);
    if r.singularity().is_some() {
        return;
    }
    let at = format!("{flag} {},{},{}", p.x, p.y, p.z);
    if !r.in_sew {
        let slack = r
            .tensions
            .map(|t| t.iter().copied().fold(f64::INFINITY, f64::min))
            .map(|t| format!(" (smallest tension {} N)", crate::plot::fmt_sig(t, 4)))
            .unwrap_or_default();
        eprintln!(
            "warning: {at} is outside the static equilibrium workspace{slack}: the robot cannot rest there; the \
             analysis is of the geometry alone"
        );
    }
    let pi_a_ratio = (r.pi_a.abs() / design.d_norm_product()).min(1.0);
    let clearance = r.det_m_sup.abs().min(pi_a_ratio);
    if clearance < crate::defaults::NEAR_SINGULAR_CLEARANCE {
        eprintln!(
            "warning: {at} is close to a singularity (clearance {}): the first-order bounds are large there \
             (is the point in {}?)",
            crate::plot::fmt_sig(clearance, 3),
            design.unit()
        );
    }
}

/// Refuse to write a report with a non-finite number (a bug: every value is
/// finite or null by construction).
fn ensure_finite<T: serde::Serialize>(report: &T) -> Result<(), CliError> {
    match crate::report::finite::first_non_finite(report) {
        Some(path) => Err(CliError::Other(format!(
            "internal error: the report has a non-finite value at {path}; nothing written"
        ))),
        None => Ok(()),
    }
}

/// Check an error bound given by `flag` (`what`: "length error",
/// "placement error"): > 0 and at most `fraction` of the design size.
fn check_error_bound(v: f64, flag: &str, what: &str, design: &Design, fraction: f64) -> Result<(), CliError> {
    let max = fraction * design.scale();
    let min = crate::defaults::MIN_ERROR_BOUND * design.scale();
    if v.is_finite() && v >= min && v <= max {
        return Ok(());
    }
    let why = if v.is_finite() && v > 0.0 && v < min {
        format!(
            " (below {:e} of the design size the direct kinematics, which resolves lengths to {:e} of it, cannot \
             measure the error)",
            crate::defaults::MIN_ERROR_BOUND,
            crate::defaults::DK_TOLERANCE
        )
    } else {
        String::new()
    };
    Err(SpecError::invalid(
        COMMAND_LINE,
        flag,
        format!(
            "{}: expected a {what} bound from {} to {} {} ({:e} to {fraction} of the design size){why}",
            crate::spec::fmt_num(v),
            crate::plot::fmt_sig(min, 3),
            crate::spec::fmt_num(max),
            design.unit(),
            crate::defaults::MIN_ERROR_BOUND,
        ),
    )
    .into())
}

/// Check a `--samples` count: at most `max`.
fn check_samples(n: usize, max: usize) -> Result<(), CliError> {
    if n <= max {
        return Ok(());
    }
    Err(SpecError::invalid(COMMAND_LINE, "--samples", format!("{n}: expected 0 to {max} samples")).into())
}

/// Refuse a `--plot` file that is not an SVG (before any work).
fn svg_plot_path(plot: Option<&Path>, what: &str) -> Result<(), CliError> {
    match plot {
        Some(p) if p.extension().is_none_or(|e| !e.eq_ignore_ascii_case("svg")) => Err(CliError::Usage(format!(
            "--plot {}: {what} are drawn as SVG: give a file name ending in .svg",
            p.display()
        ))),
        _ => Ok(()),
    }
}

fn errors(args: ErrorsArgs) -> Result<(), CliError> {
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

/// Exit code of `cspr optimise` when the best design found violates a
/// constraint (the report is written, with `"feasible": false`).
pub const EXIT_INFEASIBLE: i32 = 3;

/// Exit code of `cspr optimise` when Ctrl-C or SIGTERM stopped the search
/// (the report of the best design so far is written, `"interrupted": true`).
pub const EXIT_INTERRUPTED: i32 = 130;

/// A second stop request within this time of the first is the same request
/// (not "quit at once"): `timeout` and a terminal's process group deliver
/// one signal twice.
pub const SIGNAL_WINDOW: std::time::Duration = std::time::Duration::from_secs(1);

fn optimise(args: OptimiseArgs, signals: &Signals) -> Result<i32, CliError> {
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
    if plots.as_ref() == Some(&out) {
        return Err(CliError::Usage(format!(
            "{}: the plot folder would be the report itself: give --plots DIR or an --out ending in .json",
            out.display()
        )));
    }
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
    let text = crate::spec::read_text(&args.spec)?;
    let spec = job::parse_spec(&text, &origin, args.seed)?;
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
    let bar = spinner();
    if bar.is_none() {
        log_stage(&format!(
            "search: {} start(s), at most {} iterations each, over {} task grid points",
            spec.optimiser.starts,
            spec.optimiser.max_iterations,
            spec.workspace.points_per_axis.iter().product::<usize>()
        ));
    }
    let progress = {
        let bar = bar.clone();
        let recheck_logged = std::sync::Once::new();
        move |stage: Stage| match (&bar, stage) {
            (Some(b), Stage::Search(n)) => b.set_message(format!("search: {n} evaluations")),
            (Some(b), Stage::Recheck(done, total)) => {
                b.set_message(format!("Clarabel recheck of the optimum: {done} of {total} points"))
            }
            (None, Stage::Recheck(_, total)) => {
                recheck_logged.call_once(|| log_stage(&format!("Clarabel recheck of the optimum: {total} points")))
            }
            (None, Stage::Search(_)) => {}
        }
    };
    let job = job::run(&spec, &origin, interrupt, progress).map_err(|e| match e {
        JobError::Spec(s) => CliError::Spec(s),
        JobError::Failed(m) => CliError::Other(m),
    })?;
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
        if report.feasible { "feasible" } else { "INFEASIBLE" },
        if report.interrupted { ", interrupted" } else { "" },
        report.evaluations,
        report.search_s,
        report.elapsed_s,
        out.display()
    );
    if !report.converged && !report.interrupted {
        eprintln!(
            "warning: every start stopped at optimiser.max_iterations = {} before its cost settled: the result may \
             not be converged (raise max_iterations, or try the other method)",
            report.solver.max_iterations
        );
    }
    if let Some(r) = &report.robustness {
        warn_about_robustness(r, report.unit);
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
            "warning: no design found satisfies every constraint; the best violates {} (see \"constraints\" in \
             the report)",
            failing.join(", ")
        );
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

/// Warnings about a robustness section's result: a bound that holds to first
/// order but not by the direct kinematics at the worst grid point; a
/// first-order model off by more than 10 % there (the placement error is not
/// small for this design) or with unconverged solves; a bound so large it
/// looks like degrees.
fn warn_about_robustness(r: &crate::report::optimise::RobustnessReport, unit: crate::spec::Unit) {
    use crate::plot::fmt_sig;
    let c = &r.optimum;
    if let (Some(bound), Some(nonlinear)) = (r.settings.max_rotation, c.nonlinear) {
        if c.rotation <= bound
            && nonlinear > bound
            && r.settings.statistic == crate::workspace::evaluator::Statistic::Max
        {
            eprintln!(
                "warning: the robustness bound {} rad holds to first order ({} rad), but the direct kinematics at \
                 the worst grid point gives {} rad (ratio {}): lower max_rotation by that ratio if the bound must \
                 hold for the built robot",
                fmt_sig(bound, 4),
                fmt_sig(c.rotation, 6),
                fmt_sig(nonlinear, 6),
                c.ratio.map_or("n/a".into(), |x| fmt_sig(x, 4))
            );
        }
    }
    for (which, c) in [("optimum", &r.optimum), ("initial design", &r.initial)] {
        let off = c.ratio.is_some_and(|x| (x - 1.0).abs() > 0.1);
        if off || c.unconverged > 0 {
            eprintln!(
                "warning: at the {which}'s worst grid point the first-order tolerance model is {} (nonlinear / \
                 first order = {}, {} of {} solves unconverged): placement_error = {} {unit} is not small for this \
                 design; check with cspr tolerance, or use a smaller one",
                if off { "off by more than 10 %" } else { "uncertain" },
                c.ratio.map_or("n/a".into(), |x| fmt_sig(x, 4)),
                c.unconverged,
                c.samples + 64,
                fmt_sig(r.settings.placement_error, 6),
            );
        }
    }
    if let Some(bound) = r.settings.max_rotation.filter(|&b| b > 0.5) {
        eprintln!(
            "note: robustness.max_rotation = {} rad is {} deg: the bound is in rad",
            fmt_sig(bound, 4),
            fmt_sig(bound.to_degrees(), 4)
        );
    }
}

/// A stderr spinner with a message, on a terminal only.
/// One line on stderr as a long stage begins, where stderr is no terminal
/// (a log file, a batch job, CI) and so shows no progress bar.
fn log_stage(line: &str) {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        eprintln!("{line}");
    }
}

fn spinner() -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new_spinner();
    if let Ok(style) = indicatif::ProgressStyle::with_template("{spinner} {elapsed_precise} {msg}") {
        bar.set_style(style);
    }
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    Some(bar)
}
