//! `cspr html`: the one-page HTML report of an optimise report, its figures
//! re-rendered from the report's designs (so it does not depend on the plot
//! files beside the report, which may be missing or stale).

use std::path::{Path, PathBuf};

use clap::Args;

use super::{design_of, file, CliError, Outputs};
use crate::design::Design;
use crate::export::html::{self, Figure, Figures, Image};
use crate::report::optimise::OptimiseReport;
use crate::report::pareto::ParetoReport;
use crate::spec::{DesignSpec, SpecError};
use crate::workspace::grid::Grid;

#[derive(Debug, Args)]
pub(super) struct HtmlArgs {
    /// The design report of `cspr optimise` (JSON).
    report: PathBuf,
    /// Write the page here (atomically): one self-contained HTML file.
    #[arg(long, value_name = "FILE.html")]
    out: PathBuf,
    /// Also show the front of this `cspr pareto` report (of the same spec).
    #[arg(long, value_name = "FRONT.json")]
    pareto: Option<PathBuf>,
}

pub(super) fn html(args: HtmlArgs) -> Result<(), CliError> {
    let inputs: Vec<&Path> = std::iter::once(args.report.as_path())
        .chain(args.pareto.as_deref())
        .collect();
    let mut outputs = Outputs::plan(&inputs, &[file("--out", &args.out)])?;
    let shown = args.report.display().to_string();
    let text = crate::spec::read_text(&args.report)?;
    let report = html::parse_report(&text).map_err(|e| SpecError::Json {
        path: shown.clone(),
        message: e.to_string(),
    })?;
    drop(text);
    let mut figures = figures(&report, &shown, &args.out)?;
    if let Some(path) = &args.pareto {
        figures.pareto = Some(pareto_figure(path, &report.name, &report.spec.sha256, &args.out)?);
    }
    let page = html::html(&report, &figures);
    outputs.staging.put(&args.out, page.as_bytes())?;
    outputs.finish("", None)
}

/// A design of the report (`field`: `design` or `initial_design`) and its
/// checked spec.
fn design(spec: &DesignSpec, report: &str, field: &str) -> Result<(Design, crate::spec::CheckedSpec), CliError> {
    let origin = format!("{report}: {field}");
    let checked = spec.validate(&origin)?;
    let design = design_of(&checked, Path::new(&origin))?;
    Ok((design, checked))
}

/// Every figure of the page, drawn from the report as `cspr optimise` draws
/// them (the installation space is not in the report: the layout leaves it
/// out). `out` names the figures in error messages.
fn figures(r: &OptimiseReport, report: &str, out: &Path) -> Result<Figures, CliError> {
    use crate::figures::optimise::{convergence_plot_of, layout_plot_of, task_figures};
    let (optimum, checked) = design(&r.design, report, "design")?;
    let (initial, _) = design(&r.initial_design, report, "initial_design")?;
    let grid = Grid::from(checked.workspace.ok_or_else(|| {
        CliError::from(SpecError::invalid(
            report,
            "design.workspace",
            "missing: an optimise report's design carries its task workspace",
        ))
    })?);
    let dir = out.with_extension("");
    let convergence = convergence_plot_of(
        &dir.join("convergence.svg"),
        &r.name,
        r.solver.method,
        r.evaluations,
        r.best_start,
        &r.trace,
    )?;
    let layout = layout_plot_of(&dir.join("layout.svg"), &r.name, (&optimum, &initial), &grid, None)?;
    let mut task = task_figures(&dir, &optimum, &grid, &checked.requirement)?;
    let mut take = |name: &str| -> Result<Vec<u8>, CliError> {
        let i = task
            .iter()
            .position(|(p, _)| p.file_name().is_some_and(|f| f == name))
            .ok_or_else(|| CliError::Other(format!("internal error: no {name} rendered")))?;
        Ok(task.swap_remove(i).1)
    };
    let (sigma_r, sigma_p, profile) = (take("sigma_r.png")?, take("sigma_p.png")?, take("profile.svg")?);
    let profile =
        String::from_utf8(profile).map_err(|_| CliError::Other("internal error: profile SVG not UTF-8".into()))?;
    let unit = optimum.unit();
    let z = 0.5 * (grid.min[2] + grid.max[2]);
    let map_caption = |index: &str| {
        format!(
            "{index} of the optimum on the horizontal slice z = {} {unit} (mid-height of the task box), log colour \
             scale: grey outside the static equilibrium workspace; its boundary (white), plane Pi (red), quadric \
             Sigma (black), the wrench-feasible boundary (magenta, dashed, when the spec sets a requirement) and the \
             task box (green, dashed).",
            html::number(z)
        )
    };
    Ok(Figures {
        layout: Figure {
            title: "Layout: top and side views".into(),
            caption: "The optimum (solid) over the initial design (dashed): frame triangle A*, exit points A1 to A6, \
                      cables to the platform at the task box centre, platform, task box (green). The installation \
                      space is not recorded in the report and is not drawn."
                .into(),
            image: Image::Svg(layout),
        },
        sigma_r_map: Figure {
            title: "sigma_r map".into(),
            caption: map_caption("sigma_r, the rotational sensitivity,"),
            image: Image::Png(sigma_r),
        },
        sigma_p_map: Figure {
            title: "sigma_p map".into(),
            caption: map_caption("sigma_p, the translational sensitivity,"),
            image: Image::Png(sigma_p),
        },
        profile: Figure {
            title: "Profile along the central vertical line".into(),
            caption: format!(
                "sigma_r and sigma_p with their xy and z splits along the vertical line through the task box centre \
                 (x = {}, y = {} {unit}), over the box's height; grey outside the static equilibrium workspace, \
                 singularities marked, minima in the legend.",
                html::number(0.5 * (grid.min[0] + grid.max[0])),
                html::number(0.5 * (grid.min[1] + grid.max[1]))
            ),
            image: Image::Svg(profile),
        },
        convergence: Figure {
            title: "Convergence".into(),
            caption: "Best cost (objective + penalty) after each iteration of every start (the best start solid), \
                      and its distance to the best cost of the whole search."
                .into(),
            image: Image::Svg(convergence),
        },
        pareto: None,
    })
}

/// The front of a `cspr pareto` report as a figure of the page (a front of
/// another spec is refused).
fn pareto_figure(path: &Path, name: &str, sha256: &str, out: &Path) -> Result<Figure, CliError> {
    use crate::figures::pareto::{pareto_plot, FrontView};
    let shown = path.display().to_string();
    let bad = |message: String| {
        CliError::from(SpecError::Json {
            path: shown.clone(),
            message,
        })
    };
    let text = crate::spec::read_text(path)?;
    let mut de = serde_json::Deserializer::from_str(&text);
    let front: ParetoReport = serde_path_to_error::deserialize(&mut de).map_err(|e| match e.inner().classify() {
        serde_json::error::Category::Syntax | serde_json::error::Category::Eof => {
            bad(format!("not valid JSON: {}", e.inner()))
        }
        _ => bad(format!("not a `cspr pareto` report: {}: {}", e.path(), e.inner())),
    })?;
    if front.knee >= front.front.len() {
        return Err(bad(format!(
            "not a `cspr pareto` report: knee: {} is not an index of the {} front points",
            front.knee,
            front.front.len()
        )));
    }
    if front.name != name {
        return Err(bad(format!(
            "the front is of the spec '{}', the report of '{}': give the front of the same spec",
            crate::export::one_line(&front.name),
            crate::export::one_line(name)
        )));
    }
    // the same name is not the same spec: both reports carry its digest
    if front.spec.sha256 != sha256 {
        return Err(bad(format!(
            "the front was computed from another spec than the report (spec.sha256 {} against {}): give the front \
             of the same spec file",
            crate::cli::clip_quoted(&format!("'{}'", front.spec.sha256)),
            crate::cli::clip_quoted(&format!("'{sha256}'"))
        )));
    }
    let view = FrontView::of(&front);
    let svg = pareto_plot(&out.with_extension("").join("pareto.svg"), &view)?;
    Ok(Figure {
        title: "Pareto front".into(),
        caption: format!(
            "{} sigma_r against {} sigma_p over the task grid (from {shown}): {} non-dominated designs by the \
             epsilon-constraint method, the knee, the initial design and the weighted optimum.",
            view.statistic,
            view.statistic,
            view.front.len()
        ),
        image: Image::Svg(svg),
    })
}
