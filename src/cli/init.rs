//! `cspr init`: a starter optimisation spec from a room, a task box and the
//! platform's mass ([`crate::spec::starter`]).

use std::path::{Path, PathBuf};

use clap::Args;

use super::{file, CliError, Outputs};
use crate::spec::starter::{starter_spec, StarterRequest};
use crate::spec::Unit;

/// The arguments of `cspr init` (the flag names are fixed).
#[derive(Debug, Args)]
pub(super) struct InitArgs {
    /// The design unit of every length given and written.
    #[arg(long, value_enum)]
    unit: UnitArg,
    /// The room, z up (the floor at zmin, the ceiling at zmax):
    /// xmin,ymin,zmin,xmax,ymax,zmax in the unit; it becomes the
    /// installation space, and the exit points hang under its ceiling.
    #[arg(
        long,
        value_name = "XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX",
        value_delimiter = ',',
        num_args = 1,
        allow_hyphen_values = true,
        required = true
    )]
    room: Vec<f64>,
    /// The task box (inside the room): xmin,ymin,zmin,xmax,ymax,zmax in the
    /// unit; it becomes the task grid.
    #[arg(
        long = "box",
        value_name = "XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX",
        value_delimiter = ',',
        num_args = 1,
        allow_hyphen_values = true,
        required = true
    )]
    task: Vec<f64>,
    /// The platform's mass, kg.
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    mass: f64,
    /// The largest payload it carries, kg (default 0).
    #[arg(long, value_name = "KG", default_value_t = 0.0, allow_hyphen_values = true)]
    payload: f64,
    /// Write the spec here (a new file: an existing one is not replaced);
    /// stdout without it. Its stem becomes the spec's name.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

/// The units `--unit` takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum UnitArg {
    /// metres
    M,
    /// millimetres
    Mm,
}

fn six(flag: &str, v: &[f64]) -> Result<[f64; 6], CliError> {
    v.try_into().map_err(|_| {
        CliError::Usage(format!(
            "{flag}: expected 6 numbers xmin,ymin,zmin,xmax,ymax,zmax, found {}",
            v.len()
        ))
    })
}

/// Run `cspr init`: the spec checked as `cspr optimise` reads it, its hints
/// and size warning on stderr, then written.
pub(super) fn init(args: InitArgs) -> Result<(), CliError> {
    let name = args
        .out
        .as_deref()
        .and_then(Path::file_stem)
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "lab".into());
    let request = StarterRequest {
        name,
        unit: match args.unit {
            UnitArg::M => Unit::M,
            UnitArg::Mm => Unit::Mm,
        },
        room: six("--room", &args.room)?,
        task: six("--box", &args.task)?,
        mass: args.mass,
        payload: args.payload,
    };
    let spec = starter_spec(&request).map_err(|e| CliError::Usage(e.to_string()))?;
    let mut text = serde_json::to_string_pretty(&spec)
        .map_err(|e| CliError::Other(format!("internal error: the starter spec cannot be written: {e}")))?;
    text.push('\n');
    // read back as `cspr optimise` will: a spec it refuses is a bug here
    let origin = args
        .out
        .as_ref()
        .map_or("the starter spec".into(), |p| p.display().to_string());
    let checked = crate::optimise::job::parse_spec(&text, &origin, None)
        .map_err(|e| CliError::Other(format!("internal error: the starter spec does not read back: {e}")))?;
    if let Some(out) = &args.out {
        if out.exists() {
            return Err(CliError::Other(format!(
                "{}: --out: the file exists, and cspr init does not replace a spec: remove it or give another name",
                out.display()
            )));
        }
    }
    let outs: Vec<_> = args.out.iter().map(|p| file("--out", p)).collect();
    let outputs = Outputs::plan(&[], &outs)?;
    super::warnings::warn_before_search(Path::new(&origin), &checked)?;
    outputs.finish(&text, args.out.as_deref())?;
    if let Some(out) = &args.out {
        let n: usize = checked.workspace.points_per_axis.iter().product();
        eprintln!(
            "init: {} written: the free family (3 pairs) under the ceiling of the room, {n} task grid points, platform {} kg carrying 0 to {} kg (--payload), tensions {} to {} N (put your motors' limits in tension_limits); next: cspr optimise {}",
            out.display(),
            crate::spec::fmt_num(request.mass),
            crate::spec::fmt_num(request.payload),
            crate::spec::fmt_num(checked.tension_limits.as_ref().map_or(0.0, |t| t.min)),
            crate::spec::fmt_num(checked.tension_limits.as_ref().and_then(|t| t.max).unwrap_or(f64::INFINITY)),
            out.display()
        );
    }
    Ok(())
}
