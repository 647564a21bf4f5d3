//! `cspr analyse`: a design evaluated at given positions
//! ([`crate::report::analyse`]), written as the poses are computed.

use std::path::{Path, PathBuf};

use clap::Args;

use super::{design_of, file, warn_body, warn_crossings, warn_touching, CliError, Outputs};
use crate::design::Vec3;
use crate::spec::{parse_point_arg, DesignSpec, PointsSpec, SpecError};

/// The arguments of `cspr analyse`.
#[derive(Debug, Args)]
pub(super) struct AnalyseArgs {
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

/// `cspr analyse`: the report on stdout or --out, streamed pose by pose.
pub(super) fn analyse(args: AnalyseArgs) -> Result<(), CliError> {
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
