//! `cspr compare`: optimise reports side by side ([`crate::report::compare`]),
//! as JSON and optionally as an HTML page.

use std::path::{Path, PathBuf};

use clap::Args;

use super::{CliError, Outputs};
use crate::spec::SpecError;

/// The arguments of `cspr compare`.
#[derive(Debug, Args)]
pub(super) struct CompareArgs {
    /// Two or more design reports of `cspr optimise` (JSON), in one design
    /// unit; the first is the one the differences are taken from.
    #[arg(required = true, num_args = 2.., value_name = "REPORT.json")]
    reports: Vec<PathBuf>,
    /// Write the comparison (JSON) here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Also write the side-by-side page here: one self-contained HTML file.
    #[arg(long, value_name = "FILE.html")]
    html: Option<PathBuf>,
}

/// Run `cspr compare`.
pub(super) fn compare(args: CompareArgs) -> Result<(), CliError> {
    let inputs: Vec<&Path> = args.reports.iter().map(PathBuf::as_path).collect();
    let outs = super::optional_files(&[("--out", &args.out), ("--html", &args.html)]);
    let mut outputs = Outputs::plan(&inputs, &outs)?;
    let mut reports = Vec::new();
    for path in &args.reports {
        let shown = path.display().to_string();
        let text = crate::spec::read_text(path)?;
        let report = crate::export::html::parse_report(&text).map_err(|e| SpecError::Json {
            path: shown.clone(),
            message: e.to_string(),
        })?;
        reports.push((shown, report));
    }
    let c = crate::report::compare::compare(&reports).map_err(|e| CliError::Other(e.to_string()))?;
    if let Some(page) = &args.html {
        outputs
            .staging
            .put(page, crate::export::compare_page::compare_html(&c).as_bytes())?;
    }
    eprintln!(
        "compare: {} designs, {} of {} values differ (objective {})",
        c.reports.len(),
        c.differing,
        c.rows.len(),
        c.rows
            .iter()
            .find(|r| r.section == "summary" && r.key == "objective")
            .map(|r| r
                .values
                .iter()
                .map(|v| v.as_f64().map_or("none".into(), |x| crate::plot::fmt_sig(x, 7)))
                .collect::<Vec<_>>()
                .join(" vs "))
            .unwrap_or_default()
    );
    super::ensure_finite(&c)?;
    outputs.finish_json(&c, args.out.as_deref())
}
