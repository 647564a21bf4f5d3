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
    let bounds = crate::figures::MapBounds {
        min_tension_margin: Some(r.constraints.min_tension_margin.bound),
        min_cable_distance: Some(r.constraints.cable_distance.bound),
    };
    let (mut task, maps) = task_figures(&dir, &optimum, &grid, &checked.requirement, bounds)?;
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
    let mut others = Vec::new();
    let mut sigma_captions = (String::new(), String::new());
    // mid-height first, then the bottom and the top
    let order = |h: &str| match h {
        "middle" => 0,
        "bottom" => 1,
        _ => 2,
    };
    let mut maps = maps;
    maps.sort_by_key(|m| order(&m.height));
    for m in &maps {
        let caption = map_caption(m, unit, &bounds);
        let name = match m.quantity.as_str() {
            "tension_margin" => "tension margin",
            "cable_distance" => "cable distance",
            q => q,
        };
        let title = format!("{name} map, {} of the task box", m.height);
        if m.height == "middle" && m.quantity == "sigma_r" {
            sigma_captions.0 = caption;
        } else if m.height == "middle" && m.quantity == "sigma_p" {
            sigma_captions.1 = caption;
        } else {
            others.push(Figure {
                title,
                caption,
                image: Image::Png(take(&m.file)?),
            });
        }
    }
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
            caption: sigma_captions.0,
            image: Image::Png(sigma_r),
        },
        sigma_p_map: Figure {
            title: "sigma_p map".into(),
            caption: sigma_captions.1,
            image: Image::Png(sigma_p),
        },
        maps: others,
        profile: Figure {
            title: "Profile along the central vertical line".into(),
            caption: format!(
                "sigma_r and sigma_p with their xy and z splits along the vertical line through the task box centre \
                 (x = {}, y = {} {unit}), over the box's height; shaded grey outside the static equilibrium \
                 workspace (SEW), singularities marked, minima in the legend.",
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

/// The caption of a slice map: what it shows, its height and unit, and what
/// is drawn over it.
fn map_caption(
    m: &crate::report::optimise::MapFile,
    unit: crate::spec::Unit,
    bounds: &crate::figures::MapBounds,
) -> String {
    let what = match m.quantity.as_str() {
        "sigma_r" => format!("sigma_r, the rotational sensitivity (rad/{unit}, log colour scale),"),
        "sigma_p" => "sigma_p, the translational sensitivity (1, log colour scale),".to_string(),
        "tension_margin" => "The tension margin (N, linear colour scale)".to_string(),
        _ => format!("The smallest distance between two cables ({unit}, linear colour scale)"),
    };
    let bound = match m.quantity.as_str() {
        "tension_margin" => bounds
            .min_tension_margin
            .map(|b| format!(", the margin bound {} N (cyan, dashed)", html::number(b)))
            .unwrap_or_default(),
        "cable_distance" => bounds
            .min_cable_distance
            .filter(|&b| b > 0.0)
            .map(|b| format!(", the cable distance bound {} {unit} (cyan, dashed)", html::number(b)))
            .unwrap_or_default(),
        _ => String::new(),
    };
    let height = match m.height.as_str() {
        "middle" => "mid-height",
        "bottom" => "bottom",
        _ => "top",
    };
    format!(
        "{what} of the optimum on the horizontal slice z = {} {unit} ({height} of the task box): hatched outside the \
         static equilibrium workspace (SEW); its boundary (white), plane Pi (red), quadric Sigma (black), the \
         wrench-feasible boundary (magenta, dashed, when the spec sets a requirement){bound} and the task box (green, \
         dashed).",
        html::number(m.z)
    )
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
