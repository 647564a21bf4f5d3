//! Helpers that several commands share: loading a design, reading and
//! checking flags, the exit codes, progress on stderr and the wording of
//! error messages.

use std::path::Path;

use super::CliError;
use crate::design::Design;
use crate::spec::{DesignSpec, SpecError, COMMAND_LINE};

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

/// Load and validate a design spec file (warning on stderr when its size is
/// implausible for its unit).
pub fn load_design(path: &Path) -> Result<Design, CliError> {
    let spec = DesignSpec::from_file(path)?.validate(&path.display().to_string())?;
    design_of(&spec, path)
}

/// The design of a checked spec, with the unit warning.
pub(super) fn design_of(spec: &crate::spec::CheckedSpec, path: &Path) -> Result<Design, CliError> {
    let origin = path.display().to_string();
    let design = Design::from_checked(spec, &origin, crate::defaults::Tolerances::default())?;
    if let Some(w) = design.unit_warning() {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok(design)
}

/// Parse `k` comma-separated counts from a flag.
pub(super) fn counts(text: &str, flag: &str) -> Result<Vec<usize>, SpecError> {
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
pub(super) fn progress_bar(total: u64, min_total: u64) -> Option<indicatif::ProgressBar> {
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

/// Exit code of `cspr dkp` when no pose was found (the report is written,
/// with `"converged": false`), as of `cspr optimise` for no feasible design.
pub const EXIT_NO_POSE: i32 = 3;

/// Check an error bound given by `flag` (`what`: "length error",
/// "placement error"): > 0 and at most `fraction` of the design size.
pub(super) fn check_error_bound(
    v: f64,
    flag: &str,
    what: &str,
    design: &Design,
    fraction: f64,
) -> Result<(), CliError> {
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
pub(super) fn check_samples(n: usize, max: usize) -> Result<(), CliError> {
    if n <= max {
        return Ok(());
    }
    Err(SpecError::invalid(COMMAND_LINE, "--samples", format!("{n}: expected 0 to {max} samples")).into())
}

/// Refuse a `--plot` file that is not an SVG (before any work).
pub(super) fn svg_plot_path(plot: Option<&Path>, what: &str) -> Result<(), CliError> {
    match plot {
        Some(p) if p.extension().is_none_or(|e| !e.eq_ignore_ascii_case("svg")) => Err(CliError::Usage(format!(
            "--plot {}: {what} are drawn as SVG: give a file name ending in .svg",
            p.display()
        ))),
        _ => Ok(()),
    }
}

/// Exit code of `cspr optimise` when the best design found violates a
/// constraint (the report is written, with `"feasible": false`).
pub const EXIT_INFEASIBLE: i32 = 3;

/// Exit code of `cspr optimise` when Ctrl-C or SIGTERM stopped the search
/// (the report of the best design so far is written, `"interrupted": true`).
pub const EXIT_INTERRUPTED: i32 = 130;

/// A stderr spinner with a message, on a terminal only.
/// One line on stderr as a long stage begins, where stderr is no terminal
/// (a log file, a batch job, CI) and so shows no progress bar.
pub(super) fn log_stage(line: &str) {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        eprintln!("{line}");
    }
}

pub(super) fn spinner() -> Option<indicatif::ProgressBar> {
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
