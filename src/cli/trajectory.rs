//! `cspr trajectory`: a log of commanded and measured cable lengths against
//! the first-order bounds (the paper's Fig. 6). `cspr simulate`, which
//! writes such a log, is in [`super::simulate`].

use std::path::{Path, PathBuf};

use clap::Args;

use super::{load_design, CliError, Outputs};
use crate::defaults::MAX_LOG_BYTES;
use crate::spec::SpecError;

#[derive(Debug, Args)]
pub(super) struct TrajectoryArgs {
    /// Design spec (JSON).
    design: PathBuf,
    /// The log (CSV): a header row t_s,commanded_1_U,...,commanded_6_U,
    /// measured_1_U,...,measured_6_U (U the design's unit, mm or m), then
    /// one row per sample: time in s, commanded and measured (encoder)
    /// lengths in the design's unit; '#' starts a comment line.
    #[arg(long, value_name = "FILE.csv")]
    log: PathBuf,
    /// Write the report here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also draw the errors and their bounds against time (SVG).
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
}

/// Read a log file as UTF-8 text, at most [`MAX_LOG_BYTES`].
fn read_log(path: &Path) -> Result<String, CliError> {
    use std::io::Read;
    let shown = path.display().to_string();
    let io = |source| SpecError::Io {
        path: shown.clone(),
        source,
    };
    if path.is_dir() {
        return Err(io(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "is a folder, not a file",
        ))
        .into());
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_LOG_BYTES + 1).read_to_end(&mut bytes))
        .map_err(io)?;
    let fail = |message: String| {
        CliError::from(SpecError::Json {
            path: shown.clone(),
            message,
        })
    };
    if bytes.len() as u64 > MAX_LOG_BYTES {
        return Err(fail(format!(
            "larger than {} MiB: split the log (the limit keeps a wrong file from filling the memory)",
            MAX_LOG_BYTES >> 20
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = 1 + e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count();
        fail(format!("line {line}: not UTF-8 text (byte {at}): expected a CSV log"))
    })
}

pub(super) fn trajectory(args: TrajectoryArgs) -> Result<i32, CliError> {
    super::svg_plot_path(args.plot.as_deref(), "trajectories")?;
    let outs = super::optional_files(&[("--out", &args.out), ("--plot", &args.plot)]);
    let mut outputs = Outputs::plan(&[args.design.as_path(), args.log.as_path()], &outs)?;
    let design = load_design(&args.design)?;
    let text = read_log(&args.log)?;
    let shown = args.log.display().to_string();
    let log = crate::pose::trajectory::parse_log(&text, design.unit()).map_err(|e| SpecError::Json {
        path: shown.clone(),
        message: e.to_string(),
    })?;
    // a log `cspr simulate` wrote names its design: another one is a mistake
    let written_for = text
        .lines()
        .take_while(|l| l.starts_with('#') || l.trim().is_empty())
        .find_map(|l| l.strip_prefix("# cspr simulate: design "))
        .and_then(|r| {
            if r.starts_with('"') {
                // a JSON string (what simulate writes)
                serde_json::Deserializer::from_str(r).into_iter::<String>().next()?.ok()
            } else {
                // a log of an older cspr: the name up to the first comma
                r.split(',').next().map(str::to_string)
            }
        });
    if let Some(name) = written_for.filter(|n| n != design.name()) {
        eprintln!(
            "warning: {shown} was simulated for the design '{}', this is '{}': the lengths may not fit",
            crate::export::one_line(&name),
            crate::export::one_line(design.name())
        );
    }
    drop(text);
    let a = crate::pose::trajectory::analyse_trajectory(&design, &log, &crate::pose::direct::DkOptions::default());
    let report = crate::report::trajectory::TrajectoryReport::new(&design, &shown, &a);
    super::ensure_finite(&report)?;
    if let Some(path) = &args.plot {
        let svg = crate::figures::trajectory::trajectory_plot(path, &report, design.unit())?;
        outputs.staging.put(path, svg.as_bytes())?;
    }
    outputs.finish_json(&report, args.out.as_deref())?;
    let s = &a.summary;
    if s.unconverged > 0 || s.singular > 0 {
        eprintln!(
            "warning: {} of {} rows have no bound: {} unconverged direct kinematics, {} singular commanded poses \
             (see \"status\" per row)",
            s.unconverged + s.singular,
            s.rows,
            s.unconverged,
            s.singular
        );
    }
    if s.ok == 0 {
        eprintln!(
            "no row could be checked{}",
            if s.unconverged > 0 {
                format!(
                    ": no pose has the logged lengths (are they in {}, and of this design?)",
                    design.unit()
                )
            } else {
                String::new()
            }
        );
        return Ok(super::EXIT_NO_POSE);
    }
    Ok(0)
}
