//! `cspr export`: CAD exports of a design (issue 10) from a design report of
//! `cspr optimise` (its `design` section) or a plain design spec
//! ([`crate::export`]).

use std::path::PathBuf;

use clap::Args;

use super::{design_of, file, CliError, Outputs};
use crate::design::Vec3;
use crate::export::scene::Scene;
use crate::spec::DesignSpec;

/// The arguments of `cspr export`.
#[derive(Debug, Args)]
pub(super) struct ExportArgs {
    /// Design report of `cspr optimise` (its "design" section is drawn) or a
    /// design spec (JSON); the platform is drawn at the centre of its
    /// workspace box, else below the exit points.
    report: PathBuf,
    /// What to write.
    #[arg(long, value_enum)]
    format: ExportFormat,
    /// Write the file here (atomically).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

/// The formats of `cspr export`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ExportFormat {
    /// DXF drawing: top and side views on named layers, in the design unit
    Dxf,
    /// OpenSCAD model: exit points, cables, platform, task box
    Scad,
    /// one row per cable: index, pair, a, b (design unit)
    Csv,
}

/// Run `cspr export`.
pub(super) fn export(args: ExportArgs) -> Result<(), CliError> {
    let outputs = Outputs::plan(&[args.report.as_path()], &[file("--out", &args.out)])?;
    let origin = args.report.display().to_string();
    let spec = DesignSpec::from_file(&args.report)?.validate(&origin)?;
    let design = design_of(&spec, &args.report)?;
    let task_box = spec.workspace.map(|g| (Vec3::from(g.min), Vec3::from(g.max)));
    let scene = Scene::new(&design, task_box);
    let bytes = match args.format {
        ExportFormat::Dxf => crate::export::dxf::dxf_bytes(&scene)
            .map_err(|e| CliError::Other(format!("internal error: the DXF drawing cannot be written: {e}")))?,
        ExportFormat::Scad => crate::export::scad::scad_text(&scene).into_bytes(),
        ExportFormat::Csv => crate::export::csv::cables_csv(&design).into_bytes(),
    };
    let wanted = match args.format {
        ExportFormat::Dxf => "dxf",
        ExportFormat::Scad => "scad",
        ExportFormat::Csv => "csv",
    };
    if args.out.extension().is_none_or(|e| !e.eq_ignore_ascii_case(wanted)) {
        eprintln!(
            "warning: --out {}: writing {} (--format {wanted}) into a file not named .{wanted}",
            args.out.display(),
            wanted.to_uppercase()
        );
    }
    let mut outputs = outputs;
    outputs.staging.put(&args.out, &bytes)?;
    outputs.finish("", None)
}
