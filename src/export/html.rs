//! The one-page HTML report of an optimisation (`cspr html`): the design's
//! parameters, metrics and constraints beside the initial design's, the
//! figures and, where there is one, the Pareto front, in one self-contained
//! file (inline SVG, PNG as `data:` URLs, an inline stylesheet; no script and
//! no network reference). The page is a pure function of the report and its
//! rendered figures: no date and no timing, so the same report gives the
//! same bytes.

use base64::Engine as _;
use maud::{html, Markup, PreEscaped, DOCTYPE};
use serde_json::Value;

use crate::optimise::constraints::ConstraintRow;
use crate::optimise::solvers::StartRecord;
use crate::report::optimise::{ObjectiveTerms, OptimiseReport};
use crate::report::WorkspaceUnits;
use crate::spec::optimise::MethodSpec;
use crate::spec::Unit;
use crate::workspace::robustness::RobustnessCheck;

/// Why a JSON file is not a report this page can be made from.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// valid JSON, but not the report of `cspr optimise`
    #[error(
        "not an optimise report: expected the JSON report of `cspr optimise SPEC.json --out REPORT.json` \
         (an object with {expected}), {found}"
    )]
    NotOptimise {
        /// the keys looked for
        expected: String,
        /// what the file has instead
        found: String,
    },
    /// an optimise report with a field of the wrong shape, or of another version
    #[error("{field}: {message}")]
    Invalid {
        /// JSON path of the field
        field: String,
        /// what is wrong
        message: String,
    },
    /// not JSON
    #[error("not JSON: {0}")]
    Json(String),
}

/// The keys that tell an optimise report from the other reports.
pub const OPTIMISE_KEYS: [&str; 6] = [
    "schema_version",
    "free_parameters",
    "metrics",
    "initial_metrics",
    "trace",
    "design",
];

/// An image to embed.
#[derive(Debug, Clone, PartialEq)]
pub enum Image {
    /// an SVG document, inlined as an `<svg>` element
    Svg(String),
    /// PNG bytes, embedded as a `data:image/png;base64,` URL
    Png(Vec<u8>),
}

/// A figure of the page.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// the figure's heading and its image's alternative text
    pub title: String,
    /// what it shows
    pub caption: String,
    /// the image
    pub image: Image,
}

/// Every figure of the page.
#[derive(Debug, Clone, PartialEq)]
pub struct Figures {
    /// top and side views of the optimum over the initial design
    pub layout: Figure,
    /// sigma_r map at mid-height of the task box
    pub sigma_r_map: Figure,
    /// sigma_p map at mid-height of the task box
    pub sigma_p_map: Figure,
    /// the other slice maps, shown after those two: the tension margin and
    /// the smallest cable distance at mid-height, then all four at the
    /// bottom and at the top of the task box
    pub maps: Vec<Figure>,
    /// sigma_r, sigma_p along the vertical line through the box centre
    pub profile: Figure,
    /// best cost per iteration of every start
    pub convergence: Figure,
    /// The Pareto front, when there is one (`cspr html --pareto
    /// FRONT.json` draws it from a `cspr pareto` report of the same spec).
    /// `Some` adds a "Pareto front" section after the convergence; `None`
    /// leaves it out.
    pub pareto: Option<Figure>,
}

/// Read an optimise report from its JSON text: refused, naming what was
/// expected, when it is another kind of JSON (another cspr report, a spec).
pub fn parse_report(text: &str) -> Result<OptimiseReport, ReportError> {
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| ReportError::Json(e.to_string()))?;
    let expected = OPTIMISE_KEYS.map(|k| format!("\"{k}\"")).join(", ");
    let Some(top) = value.as_object() else {
        return Err(ReportError::NotOptimise {
            expected,
            found: "found no JSON object".into(),
        });
    };
    let missing: Vec<&str> = OPTIMISE_KEYS.into_iter().filter(|k| !top.contains_key(*k)).collect();
    if !missing.is_empty() || !top["design"].is_object() {
        let found = if top.contains_key("front") && top.contains_key("knee") {
            "found a `cspr pareto` report (give it as --pareto beside its spec's optimise report)".to_string()
        } else if top.contains_key("axes") && top.contains_key("grid_points") {
            "found a `cspr sweep` report".to_string()
        } else if top.contains_key("family") && !top.contains_key("schema_version") {
            "found an optimisation spec (run `cspr optimise` on it first)".to_string()
        } else if let Some(d) = top.get("design").and_then(|d| d.as_str()) {
            format!("found the report of another cspr command (on design \"{d}\")")
        } else if top.contains_key("exit_points") {
            "found a design spec".to_string()
        } else if missing.is_empty() {
            "found \"design\" that is not a design spec".to_string()
        } else {
            format!(
                "it has no {}",
                missing
                    .iter()
                    .map(|k| format!("\"{k}\""))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        return Err(ReportError::NotOptimise { expected, found });
    }
    let v = top["schema_version"].as_u64();
    if v != Some(crate::report::optimise::SCHEMA_VERSION as u64) {
        return Err(ReportError::Invalid {
            field: "schema_version".into(),
            message: format!(
                "{}: this cspr reads optimise reports of version {}",
                top["schema_version"],
                crate::report::optimise::SCHEMA_VERSION
            ),
        });
    }
    let mut de = serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(&mut de).map_err(|e| ReportError::Invalid {
        field: e.path().to_string(),
        message: e.inner().to_string(),
    })
}

/// A number as the page writes it: 7 significant digits, exponent form
/// outside 1e-3 to 1e5.
pub fn number(v: f64) -> String {
    crate::plot::fmt_sig(v, 7)
}

/// A number of the page, or "n/a" where the report has null (a value that
/// is infinite at a singular pose).
fn num(v: f64) -> String {
    if v.is_finite() {
        number(v)
    } else {
        "n/a".into()
    }
}

/// An optional number of the page (null: "n/a").
fn opt(v: Option<f64>) -> String {
    v.map_or("n/a".into(), num)
}

/// A list of numbers as the page writes it: "(1, 2, 3)".
fn list(v: &[f64]) -> String {
    format!("({})", v.iter().map(|&x| num(x)).collect::<Vec<_>>().join(", "))
}

/// A value of the report walked generically (the metric table) as the page
/// writes it, unescaped (null: "n/a").
fn value(v: Option<&Value>) -> String {
    match v {
        None | Some(Value::Null) => "n/a".into(),
        Some(Value::Bool(b)) => if *b { "yes" } else { "no" }.into(),
        Some(Value::Number(n)) => match n.as_i64() {
            Some(i) => i.to_string(),
            None => n.as_f64().map_or("n/a".into(), num),
        },
        Some(Value::String(s)) => s.clone(),
        Some(Value::Array(l)) => format!("({})", l.iter().map(|t| value(Some(t))).collect::<Vec<_>>().join(", ")),
        Some(Value::Object(_)) => "…".into(),
    }
}

/// The value at a dotted path (`sigma_p.mean`) of a JSON object.
fn at<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.').try_fold(v, |t, k| t.as_object().and_then(|o| o.get(k)))
}

/// The name a value of an enum has in the report (`closed-form`).
fn serde_name<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// The unit of a family parameter: angles in degrees, the rest lengths.
pub fn parameter_unit(name: &str, unit: Unit) -> &'static str {
    let last = name.rsplit('.').next().unwrap_or(name);
    if ["rotation", "angle", "azimuth", "elevation"]
        .iter()
        .any(|w| last.contains(w))
    {
        "deg"
    } else {
        unit.symbol()
    }
}

/// The unit of a metric (a dotted path inside `metrics`), from the report's
/// `units`.
fn metric_unit(path: &str, units: &WorkspaceUnits) -> String {
    let head = path.split('.').next().unwrap_or(path);
    match head {
        "sigma_p" | "worst_sigma_p" => units.sigma_p.clone(),
        "sigma_r" | "worst_sigma_r" => units.sigma_r.clone(),
        "sew_volume" => units.volume.clone(),
        "min_tension_margin" => units.tension.clone(),
        "sew_fraction" | "min_det_m_sup" | "min_pi_a_ratio" => "1".into(),
        "points" | "in_sew" | "wrench_feasible" | "unsolved" | "singular" => "points".into(),
        "min_cable_distance" | "min_body_clearance" => units.length.clone(),
        "min_cable_distance_cables" | "crossing_cables" => "cables (1-based)".into(),
        "min_body_clearance_cable" => "cable (1-based)".into(),
        _ => String::new(),
    }
}

/// The metric rows: (dotted path, path of where it occurs), every scalar of
/// `metrics` in the report's order; a position (`X_at`, `X.position`) is
/// the "where" of its value, not a row.
fn metric_rows(metrics: &Value) -> Vec<(String, Option<String>)> {
    fn walk(t: &Value, prefix: &str, out: &mut Vec<(String, Option<String>)>) {
        let Value::Object(o) = t else { return };
        for (k, v) in o {
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            if k.ends_with("_at") || k == "position" {
                continue;
            }
            match v {
                Value::Object(inner) => {
                    if inner.contains_key("value") && inner.contains_key("position") {
                        out.push((format!("{path}.value"), Some(format!("{path}.position"))));
                    } else {
                        walk(v, &path, out);
                    }
                }
                _ => {
                    let at = format!("{k}_at");
                    let at = o.contains_key(&at).then(|| {
                        if prefix.is_empty() {
                            at.clone()
                        } else {
                            format!("{prefix}.{at}")
                        }
                    });
                    out.push((path, at));
                }
            }
        }
    }
    let mut out = Vec::new();
    walk(metrics, "", &mut out);
    out
}

pub(crate) const STYLE: &str = "body{font-family:DejaVu Sans,Verdana,sans-serif;margin:2em auto;max-width:1100px;\
color:#222;padding:0 1em}h1{margin-bottom:.2em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;\
margin-top:1.6em}table{border-collapse:collapse;margin:.5em 0;font-size:.9em}th,td{border:1px solid #ccc;\
padding:.25em .6em;text-align:left}td.n{text-align:right;font-variant-numeric:tabular-nums}\
th{background:#f3f3f3}dl{display:grid;grid-template-columns:max-content auto;gap:.2em 1em}dt{font-weight:bold}\
dd{margin:0;overflow-wrap:anywhere}.ok{color:#176317}.bad{color:#b00020;font-weight:bold}\
figure{margin:1em 0}figure svg,figure img{max-width:100%;height:auto;border:1px solid #ddd}\
figcaption{font-size:.9em;color:#555}";

/// The page: header (design name, unit, tool, spec hash, seed, status),
/// parameters, metrics and objective, constraints, the starts, the figures
/// and, with `figures.pareto`, the Pareto front. The template escapes every
/// text (maud); only the stylesheet and the SVG figures, which cspr writes,
/// go in as they are.
pub fn html(r: &OptimiseReport, figures: &Figures) -> String {
    let f = figures;
    let page = html! {
        (DOCTYPE) "\n"
        html lang="en" {
            "\n" head {
                "\n" meta charset="utf-8";
                "\n" meta name="viewport" content="width=device-width, initial-scale=1";
                "\n" meta name="generator" content={ (r.tool.name) " " (r.tool.version) };
                "\n" title { (r.name) ": cspr design report" }
                "\n" style { (PreEscaped(STYLE)) }
                "\n"
            }
            "\n" body {
                "\n"
                (header(r))
                (parameters(r))
                (metrics(r))
                (robustness(r))
                (constraints(r))
                (build(r))
                (accuracy(r))
                (starts(r))
                (section_figures("layout", "Layout", &[&f.layout]))
                (section_figures(
                    "maps",
                    "Maps at the bottom, middle and top of the task box",
                    &[&f.sigma_r_map, &f.sigma_p_map].into_iter().chain(&f.maps).collect::<Vec<_>>()
                ))
                (section_figures("profile", "Profile", &[&f.profile]))
                (section_figures("convergence", "Convergence", &[&f.convergence]))
                @if let Some(p) = &f.pareto {
                    (section_figures("pareto", "Pareto front", &[p]))
                }
            }
            "\n"
        }
        "\n"
    };
    page.into_string()
}

/// A titled list of (key, message) items, nothing when there are none (the
/// failures and the hints of a report).
fn labelled_list<'a>(title: &str, id: &str, items: impl Iterator<Item = (&'a str, &'a str)>) -> Markup {
    let items: Vec<(&str, &str)> = items.collect();
    html! {
        @if !items.is_empty() {
            p { (title) } "\n"
            ul id=(id) {
                "\n"
                @for (key, message) in &items { li { code { (key) } ": " (message) } "\n" }
            }
            "\n"
        }
    }
}

fn yes_no(ok: bool, yes: &str, no: &str) -> Markup {
    html! {
        @if ok { span class="ok" { (yes) } } @else { span class="bad" { (no) } }
    }
}

fn header(r: &OptimiseReport) -> Markup {
    let method = match r.solver.method {
        MethodSpec::NelderMead => "Nelder-Mead".to_string(),
        MethodSpec::ParticleSwarm => format!(
            "particle swarm ({} particles)",
            r.solver.particles.map_or("default".into(), |p| p.to_string())
        ),
    };
    let status = html! {
        (yes_no(r.feasible, "feasible", "INFEASIBLE")) "; " (yes_no(r.converged, "converged", "not converged"))
        @if r.interrupted { "; " span class="bad" { "interrupted" } }
    };
    let search = format!(
        "{method}, {} starts, at most {} iterations each, tolerance {}; {} evaluations; best start {}",
        r.solver.starts,
        r.solver.max_iterations,
        number(r.solver.tolerance),
        r.evaluations,
        r.best_start
    );
    let objective = format!(
        "{} over the task grid: {} at the optimum, {} at the initial design",
        r.objective.statistic.name(),
        num(r.objective.optimum.objective),
        num(r.objective.initial.objective)
    );
    let rows: [(&str, Markup); 9] = [
        ("status", status),
        ("unit", html! { (r.unit.symbol()) }),
        ("tool", html! { (r.tool.name) " " (r.tool.version) }),
        ("spec", html! { code { (r.spec.path) } }),
        ("spec SHA-256", html! { code { (r.spec.sha256) } }),
        ("seed", html! { (r.seed) }),
        ("search", html! { (search) }),
        ("tension margins", html! { (serde_name(&r.tension_solver)) }),
        ("objective", html! { (objective) }),
    ];
    html! {
        header id="summary" {
            "\n" h1 id="design-name" { (r.name) }
            "\n" p { "cspr design report: the optimum of a " (r.family) " family beside the initial design." }
            "\n" dl {
                "\n"
                @for (k, v) in rows { dt { (k) } dd { (v) } "\n" }
            }
            "\n"
        }
        "\n"
    }
}

fn parameters(r: &OptimiseReport) -> Markup {
    let cell = |x: Option<f64>| x.map_or("fixed".into(), num);
    html! {
        section id="parameters" {
            "\n" h2 { "Parameters" }
            "\n" table {
                "\n" thead { tr {
                    th { "name" } th { "initial" } th { "optimum" } th { "unit" } th { "min" } th { "max" }
                    th { "at bound" }
                } }
                "\n" tbody {
                    "\n"
                    @for (name, v) in &r.parameters.0 {
                        @let free = r.free_parameters.iter().find(|p| &p.name == name);
                        @let init = r.initial_parameters.0.iter().find(|(k, _)| k == name).map(|(_, v)| *v);
                        tr {
                            td { code { (name) } }
                            td class="n" { (opt(init)) }
                            td class="n" { (num(*v)) }
                            td { (parameter_unit(name, r.unit)) }
                            td class="n" { (cell(free.map(|p| p.min))) }
                            td class="n" { (cell(free.map(|p| p.max))) }
                            td { (free.and_then(|p| p.at_bound.as_deref()).unwrap_or("")) }
                        }
                        "\n"
                    }
                }
                "\n"
            }
            "\n"
        }
        "\n"
    }
}

/// The objective's terms in the order of the metric table.
fn terms(t: &ObjectiveTerms) -> [(&'static str, f64); 6] {
    [
        ("objective", t.objective),
        ("cost", t.cost),
        ("sigma_r", t.sigma_r),
        ("sigma_p", t.sigma_p),
        ("sigma_r_ratio", t.sigma_r_ratio),
        ("sigma_p_ratio", t.sigma_p_ratio),
    ]
}

fn metrics(r: &OptimiseReport) -> Markup {
    // the metric table walks the workspace summary generically, in the
    // report's order, so a new metric shows without a change here
    let json = |m| serde_json::to_value(m).unwrap_or(Value::Null);
    let (optimum, initial) = (json(&r.metrics), json(&r.initial_metrics));
    let units = &r.units;
    let c = &r.clarabel_check;
    let yes = |b: bool| if b { "yes" } else { "no" };
    html! {
        section id="metrics" {
            "\n" h2 { "Metrics" }
            "\n" p {
                "Over the task grid (statistics over the points in the static equilibrium workspace), as "
                code { "cspr workspace" } " reports them."
            }
            "\n" table {
                "\n" thead { tr {
                    th { "metric" } th { "initial" } th { "optimum" } th { "unit" } th { "where (optimum)" }
                } }
                "\n" tbody {
                    "\n"
                    @for ((key, i), (_, o)) in terms(&r.objective.initial).into_iter().zip(terms(&r.objective.optimum)) {
                        tr {
                            td { code { "objective." (key) } }
                            td class="n" { (num(i)) }
                            td class="n" { (num(o)) }
                            td { (if key == "sigma_r" { units.sigma_r.as_str() } else { "1" }) }
                            td {}
                        }
                        "\n"
                    }
                    @for (path, where_) in metric_rows(&optimum) {
                        tr {
                            td { code { (path) } }
                            td class="n" { (value(at(&initial, &path))) }
                            td class="n" { (value(at(&optimum, &path))) }
                            td { (metric_unit(&path, units)) }
                            td { (where_.map_or(String::new(), |w| value(at(&optimum, &w)))) }
                        }
                        "\n"
                    }
                }
                "\n"
            }
            "\n" p {
                "Clarabel recheck of the optimum's tension margins: complete " (yes(c.complete))
                ", holds " (c.holds.map_or("n/a", yes))
                ", smallest margin " (opt(c.min_tension_margin)) " " (units.tension)
                ", largest difference from the closed form " (opt(c.largest_difference)) " " (units.tension)
                ", unsolved " (c.unsolved) "."
            }
            "\n"
        }
        "\n"
    }
}

/// The rows of the robustness table at one design.
fn robustness_rows(c: &RobustnessCheck) -> [String; 6] {
    [
        num(c.rotation),
        c.worst_at.map_or("n/a".into(), |p| list(&p)),
        opt(c.first_order),
        opt(c.nonlinear),
        opt(c.ratio),
        c.unconverged.to_string(),
    ]
}

/// The robustness section: the spec's settings, both designs' statistics
/// and their nonlinear checks.
fn robustness(r: &OptimiseReport) -> Markup {
    let Some(t) = &r.robustness else {
        return html! {};
    };
    let s = &t.settings;
    let bound = s
        .max_rotation
        .map_or("no bound".to_string(), |b| format!("bound {} rad", num(b)));
    let labels = [
        ("statistic over the grid (first order)", "rad"),
        ("the worst grid point", r.unit.symbol()),
        ("there, first order", "rad"),
        ("there by the direct kinematics", "rad"),
        ("nonlinear / first order", "1"),
        ("direct-kinematics solves unconverged", "solves"),
    ];
    let rows = labels
        .into_iter()
        .zip(robustness_rows(&t.initial).into_iter().zip(robustness_rows(&t.optimum)));
    html! {
        section id="robustness" {
            "\n" h2 { "Robustness" }
            "\n" p {
                "Placement errors up to " (num(s.placement_error)) " " (r.unit.symbol())
                " on every coordinate of every exit and attachment point, nominal cable lengths: the first-order "
                (s.rotation.name()) " platform rotation, its " (s.statistic.name()) " over the task grid (weight "
                (num(s.weight)) ", " (bound) ")."
            }
            "\n" table {
                "\n" thead { tr { th {} th { "initial" } th { "optimum" } th { "unit" } } }
                "\n" tbody {
                    "\n"
                    @for ((label, unit), (i, o)) in rows {
                        tr { td { (label) } td class="n" { (i) } td class="n" { (o) } td { (unit) } }
                        "\n"
                    }
                }
                "\n"
            }
            "\n"
        }
        "\n"
    }
}

fn constraint_row(name: &str, c: Option<&ConstraintRow>, initial: Option<&ConstraintRow>) -> Markup {
    html! {
        @match c {
            None => { tr { td { code { (name) } } td colspan="6" { "not set in the spec" } } }
            Some(c) => {
                tr {
                    td { code { (name) } }
                    td { (c.description) ": value " (c.relation) " " (num(c.bound)) }
                    td class="n" { (opt(initial.and_then(|i| i.value))) }
                    td class="n" { (opt(c.value)) }
                    td { (c.unit) }
                    td {
                        @match initial {
                            Some(i) => { (yes_no(i.holds, "yes", "no")) }
                            None => { "n/a" }
                        }
                    }
                    td { (yes_no(c.holds, "yes", "no")) }
                }
            }
        }
        "\n"
    }
}

fn constraints(r: &OptimiseReport) -> Markup {
    let initial = r.initial_constraints.rows();
    html! {
        section id="constraints" {
            "\n" h2 { "Constraints" }
            "\n" table {
                "\n" thead { tr {
                    th { "constraint" } th { "requirement" } th { "initial" } th { "optimum" } th { "unit" }
                    th { "holds (initial)" } th { "holds (optimum)" }
                } }
                "\n" tbody {
                    "\n"
                    @for (name, row) in r.constraints.rows() {
                        @let before = initial.iter().find(|(n, _)| *n == name).and_then(|(_, c)| *c);
                        (constraint_row(name, row, before))
                    }
                }
                "\n"
            }
            "\n"
            (labelled_list("Why the optimum fails:", "failures", r.failures.iter().map(|f| (&*f.constraint, &*f.message))))
            (labelled_list("Found before the search:", "hints", r.hints.iter().map(|h| (&*h.kind, &*h.message))))
        }
        "\n"
    }
}

/// The build sheet: per cable its points, length range, stroke and tension
/// range; per pair its total's range (absent from older reports).
fn build(r: &OptimiseReport) -> Markup {
    let Some(b) = &r.build else {
        return html! {};
    };
    let u = r.unit.symbol();
    let at = |p: Option<[f64; 3]>| p.map_or("n/a".into(), |p| list(&p));
    html! {
        section id="build" {
            "\n" h2 { "Build sheet" }
            "\n" p {
                "What to build, for the optimum: cable lengths over the " (b.points) " task grid points, tensions over the "
                (b.tension_points) " non-singular ones under each of the " (b.loads)
                " load cases of the wrench set (a negative tension: the cable goes slack there)."
            }
            "\n" table {
                "\n" thead { tr {
                    th { "cable" } th { "pair" } th { "exit point a_i (" (u) ")" } th { "attachment point b_i (" (u) ")" }
                    th { "length min (" (u) ")" } th { "length max (" (u) ")" } th { "stroke (" (u) ")" }
                    th { "tension min (N)" } th { "tension max (N)" } th { "tension max at (" (u) ")" }
                } }
                "\n" tbody {
                    "\n"
                    @for c in &b.cables {
                        tr {
                            td class="n" { (c.cable) } td class="n" { (c.pair) }
                            td { (list(&c.exit_point)) } td { (list(&c.attachment_point)) }
                            td class="n" { (num(c.length_min)) } td class="n" { (num(c.length_max)) }
                            td class="n" { (num(c.stroke)) }
                            td class="n" { (opt(c.tension_min)) } td class="n" { (opt(c.tension_max)) }
                            td { (at(c.tension_max_at)) }
                        }
                        "\n"
                    }
                }
                "\n"
            }
            "\n" table {
                "\n" thead { tr {
                    th { "pair" } th { "cables" } th { "total tension min (N)" } th { "total tension max (N)" }
                    th { "max at (" (u) ")" }
                } }
                "\n" tbody {
                    "\n"
                    @for p in &b.pairs {
                        tr {
                            td class="n" { (p.pair) } td { (p.cables[0]) ", " (p.cables[1]) }
                            td class="n" { (opt(p.tension_min)) } td class="n" { (opt(p.tension_max)) }
                            td { (at(p.tension_max_at)) }
                        }
                        "\n"
                    }
                }
                "\n"
            }
            "\n"
        }
        "\n"
    }
}

/// The accuracy budget: the spec's `accuracy` section answered in words and
/// numbers (only with the section).
fn accuracy(r: &OptimiseReport) -> Markup {
    let Some(a) = &r.accuracy else {
        return html! {};
    };
    let u = r.unit.symbol();
    let rows: [(&str, String, String); 5] = [
        ("largest sigma_p over the grid", opt(a.sigma_p_max), "1".into()),
        ("largest sigma_r over the grid", opt(a.sigma_r_max), format!("rad/{u}")),
        ("actuator accuracy needed", opt(a.required_actuator_error), u.into()),
        (
            "worst position error of the given actuators",
            opt(a.position_error),
            u.into(),
        ),
        (
            "worst rotation of the given actuators",
            opt(a.rotation_error),
            "rad".into(),
        ),
    ];
    html! {
        section id="accuracy" {
            "\n" h2 { "Accuracy" }
            "\n"
            @for s in crate::report::accuracy::sentences(a, r.unit, "the task grid") {
                p { (s) "." } "\n"
            }
            table {
                "\n" thead { tr { th { "quantity" } th { "value" } th { "unit" } } }
                "\n" tbody {
                    "\n"
                    @for (label, value, unit) in rows {
                        tr { td { (label) } td class="n" { (value) } td { (unit) } }
                        "\n"
                    }
                }
                "\n"
            }
            "\n"
        }
        "\n"
    }
}

fn start_row(s: &StartRecord, best: usize) -> Markup {
    let list = |v: &[f64]| v.iter().map(|&x| num(x)).collect::<Vec<_>>().join(", ");
    html! {
        tr {
            td { (s.start) @if s.start == best { " (best)" } }
            td { (list(&s.initial)) }
            td { (list(&s.best)) }
            td class="n" { (num(s.cost)) }
            td class="n" { (s.iterations) }
            td class="n" { (s.restarts) }
            td class="n" { (s.evaluations) }
            td { (s.termination) }
        }
        "\n"
    }
}

fn starts(r: &OptimiseReport) -> Markup {
    let names: Vec<&str> = r.free_parameters.iter().map(|p| p.name.as_str()).collect();
    html! {
        section id="starts" {
            "\n" h2 { "Starts" }
            "\n" p { "Free parameters in the order " (names.join(", ")) "." }
            "\n" table {
                "\n" thead { tr {
                    th { "start" } th { "from" } th { "to" } th { "cost" } th { "iterations" } th { "restarts" }
                    th { "evaluations" } th { "stopped" }
                } }
                "\n" tbody {
                    "\n"
                    @for s in &r.trace { (start_row(s, r.best_start)) }
                }
                "\n"
            }
            "\n"
        }
        "\n"
    }
}

fn section_figures(id: &str, title: &str, figures: &[&Figure]) -> Markup {
    html! {
        section id=(id) {
            "\n" h2 { (title) }
            "\n"
            @for f in figures {
                figure {
                    "\n" h3 { (f.title) }
                    "\n"
                    @match &f.image {
                        Image::Svg(svg) => { (PreEscaped(inline_svg(svg, &f.title))) }
                        Image::Png(png) => {
                            img alt=(f.title)
                                src={ "data:image/png;base64," (base64::engine::general_purpose::STANDARD.encode(png)) };
                        }
                    }
                    "\n" figcaption { (f.caption) }
                    "\n"
                }
                "\n"
            }
        }
        "\n"
    }
}

/// An SVG document as an element of the page: without an XML declaration
/// and without the namespace attribute (HTML gives `<svg>` its namespace),
/// so the page names no URL; labelled for screen readers (the label escaped
/// by the template).
fn inline_svg(svg: &str, title: &str) -> String {
    let mut s = svg.trim();
    if s.starts_with("<?xml") {
        s = s.find("?>").map_or(s, |i| s[i + 2..].trim_start());
    }
    let s = s.replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1);
    let open = format!("<svg role=\"img\" aria-label=\"{}\" ", html! { (title) }.into_string());
    s.replacen("<svg ", &open, 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_units() {
        assert_eq!(parameter_unit("frame_radius", Unit::Mm), "mm");
        assert_eq!(parameter_unit("segment_angle", Unit::M), "deg");
        assert_eq!(parameter_unit("pairs[1].azimuth", Unit::M), "deg");
        assert_eq!(parameter_unit("pairs[0].offset[0]", Unit::M), "m");
    }

    #[test]
    fn the_svg_namespace_and_declaration_are_dropped() {
        let s = inline_svg(
            "<?xml version=\"1.0\"?>\n<svg width=\"1\" xmlns=\"http://www.w3.org/2000/svg\"><text>a</text></svg>",
            "t<",
        );
        assert_eq!(
            s,
            "<svg role=\"img\" aria-label=\"t&lt;\" width=\"1\"><text>a</text></svg>"
        );
    }

    #[test]
    fn metric_rows_follow_the_report_and_attach_positions() {
        let t: Value = serde_json::from_str(
            r#"{"points": 8, "sigma_p": {"mean": 1.5, "p95": 2, "max": 3}, "worst_sigma_p": {"value": 3,
                "position": [1, 2, 3]}, "min_det_m_sup": 0.5, "min_det_m_sup_at": [0, 0, -1], "sew_volume": null}"#,
        )
        .unwrap();
        let rows = metric_rows(&t);
        let paths: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
        assert_eq!(
            paths,
            [
                "points",
                "sigma_p.mean",
                "sigma_p.p95",
                "sigma_p.max",
                "worst_sigma_p.value",
                "min_det_m_sup",
                "sew_volume"
            ]
        );
        assert_eq!(rows[4].1.as_deref(), Some("worst_sigma_p.position"));
        assert_eq!(rows[5].1.as_deref(), Some("min_det_m_sup_at"));
        assert_eq!(value(at(&t, "min_det_m_sup_at")), "(0, 0, -1)");
        assert_eq!(value(at(&t, "sew_volume")), "n/a");
        assert_eq!(value(at(&t, "points")), "8");
        assert_eq!(value(at(&t, "sigma_p.p95")), "2");
        assert_eq!(value(at(&t, "sigma_p.mean")), "1.5");
    }

    /// The report of a run, and its text as `cspr optimise` writes it.
    fn report_text(name: &str) -> (OptimiseReport, String) {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/designs/prototype-mm-opt.json"))
            .unwrap()
            .replace(
                "\"name\": \"prototype\"",
                &format!("\"name\": {}", serde_json::to_string(name).unwrap()),
            );
        let spec = crate::optimise::job::parse_spec(&text, "t.json", None).unwrap();
        let stop = std::sync::atomic::AtomicBool::new(false);
        let job = crate::optimise::job::run(&spec, "t.json", &stop, |_| {}).unwrap();
        let report = crate::report::optimise::report_of(&spec, &text, "t.json", &job);
        let json = crate::report::to_json(&report);
        (report, json)
    }

    #[test]
    fn the_report_type_reads_back_what_it_wrote() {
        let (_, json) = report_text("prototype");
        let read = parse_report(&json).unwrap();
        // the same type both ways: every field read, none left over
        assert_eq!(crate::report::to_json(&read), json);
        // a field the type does not know is refused by name
        let extra = json.replacen("\"seed\":", "\"sede\": 1,\n  \"seed\":", 1);
        let e = parse_report(&extra).unwrap_err().to_string();
        assert!(e.contains("sede"), "{e}");
        // as is a report of another version
        let v2 = json.replacen("\"schema_version\": 1", "\"schema_version\": 2", 1);
        let e = parse_report(&v2).unwrap_err().to_string();
        assert!(
            e.starts_with("schema_version: 2: this cspr reads optimise reports of version 1"),
            "{e}"
        );
        // and a field of the wrong type, by its path
        let bad = json.replacen("\"best_start\": ", "\"best_start\": \"x\", \"was\": ", 1);
        assert!(parse_report(&bad).is_err());
        let v: Value = serde_json::from_str(&json).unwrap();
        let mut v = v;
        v["trace"][0]["cost"] = Value::String("low".into());
        let e = parse_report(&serde_json::to_string(&v).unwrap())
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("trace[0].cost: "), "{e}");
    }

    #[test]
    fn the_constraint_rows_are_the_reported_keys_in_order() {
        let (report, json) = report_text("prototype");
        let v: Value = serde_json::from_str(&json).unwrap();
        for (rows, key) in [
            (report.constraints.rows(), "constraints"),
            (report.initial_constraints.rows(), "initial_constraints"),
        ] {
            let keys: Vec<&str> = v[key].as_object().unwrap().keys().map(String::as_str).collect();
            let names: Vec<&str> = rows.iter().map(|(n, _)| *n).collect();
            assert_eq!(names, keys);
            for (n, r) in rows {
                assert_eq!(r.is_none(), v[key][n].is_null(), "{n}");
            }
        }
    }

    /// A report made by the optimiser itself, with a hostile design name.
    fn hostile_report() -> OptimiseReport {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/designs/prototype-mm-opt.json"))
            .unwrap()
            .replace(
                "\"name\": \"prototype\"",
                "\"name\": \"<script>alert('x')</script> & \\\"co\\\"\"",
            );
        assert!(text.contains("<script>"));
        let spec = crate::optimise::job::parse_spec(&text, "t.json", None).unwrap();
        let stop = std::sync::atomic::AtomicBool::new(false);
        let job = crate::optimise::job::run(&spec, "t.json", &stop, |_| {}).unwrap();
        let report = crate::report::optimise::report_of(&spec, &text, "t.json", &job);
        parse_report(&crate::report::to_json(&report)).unwrap()
    }

    fn figure(title: &str, image: Image) -> Figure {
        Figure {
            title: title.into(),
            caption: format!("caption of {title}"),
            image,
        }
    }

    fn figures(pareto: bool) -> Figures {
        let svg = || Image::Svg("<svg width=\"2\" height=\"2\" xmlns=\"http://www.w3.org/2000/svg\"></svg>".into());
        Figures {
            layout: figure("layout", svg()),
            sigma_r_map: figure("sigma_r", Image::Png(vec![0x89, b'P', b'N', b'G'])),
            sigma_p_map: figure("sigma_p", Image::Png(vec![1, 2, 3])),
            maps: vec![figure("tension margin", Image::Png(vec![4, 5]))],
            profile: figure("profile", svg()),
            convergence: figure("convergence", svg()),
            pareto: pareto.then(|| figure("front", svg())),
        }
    }

    #[test]
    fn a_hostile_design_name_is_escaped_everywhere() {
        let r = hostile_report();
        assert_eq!(r.name, "<script>alert('x')</script> & \"co\"");
        let page = html(&r, &figures(false));
        assert!(!page.to_lowercase().contains("<script"), "raw markup from the name");
        assert!(
            page.contains("<h1 id=\"design-name\">&lt;script&gt;alert('x')&lt;/script&gt; &amp; &quot;co&quot;</h1>")
        );
        assert!(page.contains("<title>&lt;script&gt;"));
        assert!(!page.contains("http:") && !page.contains("https:"));
        // deterministic, and the Pareto hook adds its section only when given
        assert_eq!(page, html(&r, &figures(false)));
        assert!(!page.contains("id=\"pareto\""));
        let with = html(&r, &figures(true));
        assert!(with.contains("<section id=\"pareto\">\n<h2>Pareto front</h2>"));
        for id in [
            "summary",
            "parameters",
            "metrics",
            "constraints",
            "starts",
            "layout",
            "maps",
            "profile",
            "convergence",
        ] {
            assert!(page.contains(&format!("id=\"{id}\"")), "no section {id}");
        }
        assert!(page.contains("src=\"data:image/png;base64,iVBORw==\""));
    }

    #[test]
    fn other_json_is_refused_naming_what_was_expected() {
        let e = parse_report(r#"{"design": "prototype", "unit": "mm", "format_version": 1}"#).unwrap_err();
        let m = e.to_string();
        assert!(
            m.contains("not an optimise report") && m.contains("cspr optimise") && m.contains("another cspr command"),
            "{m}"
        );
        let e = parse_report(r#"{"name": "p", "family": {}}"#).unwrap_err().to_string();
        assert!(e.contains("optimisation spec"), "{e}");
        assert!(parse_report("[1]").unwrap_err().to_string().contains("no JSON object"));
        assert!(matches!(parse_report("{"), Err(ReportError::Json(_))));
    }
}
