//! Command-line interface (clap). Thin: parse arguments, call the library,
//! write the output, turn errors into a message on stderr and an exit code.
//!
//! Exit codes: 0 success; 1 invalid input or an output that cannot be written
//! (the message names the file, field and value); 2 bad command-line usage.

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand};
use rayon::prelude::*;

use crate::design::{Design, Vec3};
use crate::report::{to_json, AnalyseReport};
use crate::spec::{parse_point_arg, DesignSpec, PointsSpec, SpecError};

/// Design and check purely-translational cable-suspended parallel robots.
#[derive(Debug, Parser)]
#[command(name = "cspr", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Evaluate a design at given positions: lengths, J = M^-T, sigma_p,
    /// sigma_r and their splits, norms, singularities, tensions (JSON).
    Analyse(AnalyseArgs),
    /// Measure the per-pose kernels on this machine (JSON on stdout).
    Bench(BenchArgs),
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
}

#[derive(Debug, Args)]
struct BenchArgs {
    /// Poses per timed batch.
    #[arg(long, default_value_t = 1_000_000)]
    poses: usize,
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
    /// anything else, already worded for the user
    #[error("{0}")]
    Other(String),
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
    let result = match cli.command {
        Command::Analyse(a) => analyse(a),
        Command::Bench(b) => bench(b),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}

/// Load and validate a design spec file.
pub fn load_design(path: &Path) -> Result<Design, CliError> {
    let spec = DesignSpec::from_file(path)?;
    Ok(Design::from_spec(&spec, &path.display().to_string())?)
}

fn analyse(args: AnalyseArgs) -> Result<(), CliError> {
    let design = load_design(&args.design)?;
    let mut points: Vec<Vec3> = Vec::new();
    if let Some(p) = &args.points {
        points.extend(PointsSpec::from_file(p)?.validate(&p.display().to_string())?);
    }
    for text in &args.point {
        points.push(parse_point_arg(text, "--point")?);
    }
    if points.is_empty() {
        return Err(CliError::Other(
            "no positions given: use --points POINTS.json and/or --point x,y,z".into(),
        ));
    }
    let results: Vec<_> = points.par_iter().map(|p| crate::pose::evaluate(&design, p)).collect();
    let report = AnalyseReport::new(&design, &results);
    if let Some((i, _)) = report.poses.iter().enumerate().find(|(_, p)| !p.is_finite()) {
        return Err(CliError::Other(format!(
            "internal error: a non-finite value at pose {i} ({:?}); nothing written",
            report.poses[i].position
        )));
    }
    emit(&to_json(&report), args.out.as_deref())
}

fn bench(args: BenchArgs) -> Result<(), CliError> {
    if args.poses == 0 {
        return Err(CliError::Other("--poses: must be at least 1".into()));
    }
    let report = crate::bench::run(args.poses);
    emit(&to_json(&report), None)
}

/// Print to stdout, or write the file atomically.
fn emit(text: &str, out: Option<&Path>) -> Result<(), CliError> {
    match out {
        Some(path) => Ok(crate::io::write_atomic(path, text.as_bytes())?),
        None => {
            use std::io::Write;
            let mut stdout = std::io::stdout().lock();
            stdout
                .write_all(text.as_bytes())
                .and_then(|_| stdout.flush())
                .map_err(|e| CliError::Other(format!("stdout: {e}")))
        }
    }
}
