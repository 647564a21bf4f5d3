//! The one-page HTML report of an optimisation (`cspr html`): the design's
//! parameters, metrics and constraints beside the initial design's, the
//! figures and, where there is one, the Pareto front, in one self-contained
//! file (inline SVG, PNG as `data:` URLs, an inline stylesheet; no script and
//! no network reference). The page is a pure function of the report and its
//! rendered figures: no date and no timing, so the same report gives the
//! same bytes.

use base64::Engine as _;
use std::fmt::Write as _;

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;

use crate::optimise::solvers::StartRecord;
use crate::spec::optimise::MethodSpec;
use crate::spec::{DesignSpec, Unit};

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
    /// sigma_r, sigma_p along the vertical line through the box centre
    pub profile: Figure,
    /// best cost per iteration of every start
    pub convergence: Figure,
    /// The Pareto front, when there is one: the hook for a multi-objective
    /// command (none writes a front yet). `Some` adds a "Pareto front"
    /// section after the convergence; `None` leaves it out.
    pub pareto: Option<Figure>,
}

/// Names and values in the report's order (a JSON object).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Ordered<T>(pub Vec<(String, T)>);

impl<T> Ordered<T> {
    /// The value of `name`.
    pub fn get(&self, name: &str) -> Option<&T> {
        self.0.iter().find(|(k, _)| k == name).map(|(_, v)| v)
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Ordered<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = Ordered<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("an object")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some(kv) = m.next_entry()? {
                    out.push(kv);
                }
                Ok(Ordered(out))
            }
        }
        d.deserialize_map(V(std::marker::PhantomData))
    }
}

/// A JSON value with its objects' keys in the file's order.
#[derive(Debug, Clone, PartialEq)]
pub enum Tree {
    /// null
    Null,
    /// true or false
    Bool(bool),
    /// a whole number
    Int(i64),
    /// any other number
    Float(f64),
    /// a string
    Str(String),
    /// an array
    List(Vec<Tree>),
    /// an object
    Object(Ordered<Tree>),
}

impl<'de> Deserialize<'de> for Tree {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Tree;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a JSON value")
            }
            fn visit_unit<E: de::Error>(self) -> Result<Tree, E> {
                Ok(Tree::Null)
            }
            fn visit_none<E: de::Error>(self) -> Result<Tree, E> {
                Ok(Tree::Null)
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<Tree, E> {
                Ok(Tree::Bool(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Tree, E> {
                Ok(Tree::Int(v))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Tree, E> {
                Ok(i64::try_from(v).map_or(Tree::Float(v as f64), Tree::Int))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Tree, E> {
                Ok(Tree::Float(v))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Tree, E> {
                Ok(Tree::Str(v.into()))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut s: A) -> Result<Tree, A::Error> {
                let mut out = Vec::new();
                while let Some(v) = s.next_element()? {
                    out.push(v);
                }
                Ok(Tree::List(out))
            }
            fn visit_map<A: MapAccess<'de>>(self, m: A) -> Result<Tree, A::Error> {
                Ordered::deserialize(de::value::MapAccessDeserializer::new(m)).map(Tree::Object)
            }
        }
        d.deserialize_any(V)
    }
}

impl Tree {
    /// The value at a dotted path (`sigma_p.mean`).
    pub fn at(&self, path: &str) -> Option<&Tree> {
        path.split('.').try_fold(self, |t, k| match t {
            Tree::Object(o) => o.get(k),
            _ => None,
        })
    }
}

/// The parts of an optimise report the page shows (README, "The design
/// report"); other fields are ignored, timings on purpose.
#[derive(Debug, Clone, Deserialize)]
pub struct ReportView {
    /// version of the report format
    pub schema_version: u32,
    /// the program that wrote it
    pub tool: ToolView,
    /// the spec's name
    pub name: String,
    /// length unit of every length in the report
    pub unit: Unit,
    /// the spec it was made from
    pub spec: SpecView,
    /// the seed of every random choice
    pub seed: u64,
    /// the search settings
    pub solver: SolverView,
    /// how tension margins were computed during the search
    pub tension_solver: String,
    /// `symmetric` or `free`
    pub family: String,
    /// the search was stopped by Ctrl-C / SIGTERM
    pub interrupted: bool,
    /// every constraint holds at the optimum
    pub feasible: bool,
    /// the best start's cost settled
    pub converged: bool,
    /// objective evaluations of the search
    pub evaluations: u64,
    /// the optimum as a plain design spec
    pub design: DesignSpec,
    /// the initial design
    pub initial_design: DesignSpec,
    /// every family parameter at the optimum
    pub parameters: Ordered<f64>,
    /// every family parameter of the initial design
    pub initial_parameters: Ordered<f64>,
    /// the free parameters: bounds, init, optimum
    pub free_parameters: Vec<FreeView>,
    /// the objective and its terms at both designs
    pub objective: ObjectiveView,
    /// the workspace summary of the optimum
    pub metrics: Tree,
    /// the same for the initial design
    pub initial_metrics: Tree,
    /// the constraints at the optimum (null: not set)
    pub constraints: Ordered<Option<ConstraintView>>,
    /// the constraints at the initial design
    pub initial_constraints: Ordered<Option<ConstraintView>>,
    /// the optimum's tension margins by the Clarabel LP
    pub clarabel_check: Tree,
    /// the placement-tolerance rotation of both designs (absent or null
    /// without a `robustness` section)
    #[serde(default)]
    pub robustness: Option<Tree>,
    /// the start whose result was taken
    pub best_start: usize,
    /// every start
    pub trace: Vec<StartView>,
    /// units of the reported quantities
    pub units: Ordered<String>,
}

/// `tool`.
#[derive(Debug, Clone, Deserialize)]
pub struct ToolView {
    /// `cspr`
    pub name: String,
    /// its version
    pub version: String,
}

/// `spec`.
#[derive(Debug, Clone, Deserialize)]
pub struct SpecView {
    /// as given on the command line
    pub path: String,
    /// SHA-256 of the file's bytes, hex
    pub sha256: String,
}

/// `solver`.
#[derive(Debug, Clone, Deserialize)]
pub struct SolverView {
    /// the search method
    pub method: MethodSpec,
    /// starts of the multi-start
    pub starts: usize,
    /// iteration cap per start
    pub max_iterations: usize,
    /// particles per swarm (particle swarm only)
    pub particles: Option<usize>,
    /// cost change that ends a start
    pub tolerance: f64,
}

/// An entry of `free_parameters`.
#[derive(Debug, Clone, Deserialize)]
pub struct FreeView {
    /// its name (JSON path inside `family`)
    pub name: String,
    /// lower bound
    pub min: f64,
    /// upper bound
    pub max: f64,
    /// start value
    pub init: f64,
    /// at the optimum
    pub value: f64,
    /// `"min"` or `"max"` when the optimum is at a bound
    pub at_bound: Option<String>,
}

/// `objective`.
#[derive(Debug, Clone, Deserialize)]
pub struct ObjectiveView {
    /// the statistic over the task grid
    pub statistic: String,
    /// at the initial design
    pub initial: Tree,
    /// at the optimum
    pub optimum: Tree,
}

/// A row of `constraints`.
#[derive(Debug, Clone, Deserialize)]
pub struct ConstraintView {
    /// what it asks
    pub description: String,
    /// the value at the design
    pub value: f64,
    /// the bound
    pub bound: f64,
    /// `<=` or `>=`
    pub relation: String,
    /// unit of value and bound
    pub unit: String,
    /// it holds
    pub holds: bool,
}

/// An entry of `trace`.
#[derive(Debug, Clone, Deserialize)]
pub struct StartView {
    /// the start's number
    pub start: usize,
    /// free parameters it started from
    pub initial: Vec<f64>,
    /// the best free parameters it found
    pub best: Vec<f64>,
    /// the cost there
    pub cost: f64,
    /// iterations done
    pub iterations: usize,
    /// Nelder-Mead restarts
    pub restarts: usize,
    /// cost evaluations of this start
    pub evaluations: u64,
    /// why it stopped
    pub termination: String,
    /// the best cost so far after each (stride-th) iteration
    pub trace: Vec<f64>,
    /// iterations between trace entries
    pub trace_stride: usize,
}

impl StartView {
    /// As the optimiser's record (for [`crate::figures::optimise::convergence_plot_of`]).
    pub fn record(&self) -> StartRecord {
        StartRecord {
            start: self.start,
            initial: self.initial.clone(),
            best: self.best.clone(),
            cost: self.cost,
            iterations: self.iterations,
            restarts: self.restarts,
            evaluations: self.evaluations,
            termination: self.termination.clone(),
            trace: self.trace.clone(),
            trace_stride: self.trace_stride,
        }
    }
}

/// Read an optimise report from its JSON text: refused, naming what was
/// expected, when it is another kind of JSON (another cspr report, a spec).
pub fn parse_report(text: &str) -> Result<ReportView, ReportError> {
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

/// Escape text for HTML (element content and quoted attribute values).
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A number as the page writes it: 7 significant digits, exponent form
/// outside 1e-3 to 1e5.
pub fn number(v: f64) -> String {
    crate::plot::fmt_sig(v, 7)
}

/// A value of the report as the page writes it (null: "n/a").
fn value(t: Option<&Tree>) -> String {
    match t {
        None | Some(Tree::Null) => "n/a".into(),
        Some(Tree::Bool(b)) => if *b { "yes" } else { "no" }.into(),
        Some(Tree::Int(i)) => i.to_string(),
        Some(Tree::Float(f)) => number(*f),
        Some(Tree::Str(s)) => escape(s),
        Some(Tree::List(l)) => format!("({})", l.iter().map(|t| value(Some(t))).collect::<Vec<_>>().join(", ")),
        Some(Tree::Object(_)) => "…".into(),
    }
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
fn metric_unit(path: &str, units: &Ordered<String>) -> String {
    let u = |k: &str| units.get(k).cloned().unwrap_or_default();
    let head = path.split('.').next().unwrap_or(path);
    match head {
        "sigma_p" | "worst_sigma_p" => u("sigma_p"),
        "sigma_r" | "worst_sigma_r" => u("sigma_r"),
        "sew_volume" => u("volume"),
        "min_tension_margin" => u("tension"),
        "sew_fraction" | "min_det_m_sup" | "min_pi_a_ratio" => "1".into(),
        "points" | "in_sew" | "wrench_feasible" | "unsolved" | "singular" => "points".into(),
        "min_cable_distance" | "min_body_clearance" => u("length"),
        "min_cable_distance_cables" | "crossing_cables" => "cables (1-based)".into(),
        "min_body_clearance_cable" => "cable (1-based)".into(),
        _ => String::new(),
    }
}

/// The metric rows: (dotted path, path of where it occurs), every scalar of
/// `metrics` in the report's order; a position (`X_at`, `X.position`) is
/// the "where" of its value, not a row.
fn metric_rows(metrics: &Tree) -> Vec<(String, Option<String>)> {
    fn walk(t: &Tree, prefix: &str, out: &mut Vec<(String, Option<String>)>) {
        let Tree::Object(o) = t else { return };
        for (k, v) in &o.0 {
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            if k.ends_with("_at") || k == "position" {
                continue;
            }
            match v {
                Tree::Object(inner) => {
                    if inner.get("value").is_some() && inner.get("position").is_some() {
                        out.push((format!("{path}.value"), Some(format!("{path}.position"))));
                    } else {
                        walk(v, &path, out);
                    }
                }
                _ => {
                    let at = format!("{k}_at");
                    let at = o.get(&at).map(|_| {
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

const STYLE: &str = "body{font-family:DejaVu Sans,Verdana,sans-serif;margin:2em auto;max-width:1100px;\
color:#222;padding:0 1em}h1{margin-bottom:.2em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;\
margin-top:1.6em}table{border-collapse:collapse;margin:.5em 0;font-size:.9em}th,td{border:1px solid #ccc;\
padding:.25em .6em;text-align:left}td.n{text-align:right;font-variant-numeric:tabular-nums}\
th{background:#f3f3f3}dl{display:grid;grid-template-columns:max-content auto;gap:.2em 1em}dt{font-weight:bold}\
dd{margin:0;overflow-wrap:anywhere}.ok{color:#176317}.bad{color:#b00020;font-weight:bold}\
figure{margin:1em 0}figure svg,figure img{max-width:100%;height:auto;border:1px solid #ddd}\
figcaption{font-size:.9em;color:#555}";

/// The page: header (design name, unit, tool, spec hash, seed, status),
/// parameters, metrics and objective, constraints, the starts, the figures
/// and, with `figures.pareto`, the Pareto front. Every text taken from the
/// report is escaped.
pub fn html(r: &ReportView, figures: &Figures) -> String {
    let mut h = String::new();
    let name = escape(&r.name);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <meta name=\"generator\" content=\"{} {}\">\n<title>{name}: cspr design report</title>\n\
         <style>{STYLE}</style>\n</head>\n<body>\n",
        escape(&r.tool.name),
        escape(&r.tool.version)
    );
    header(&mut h, r);
    parameters(&mut h, r);
    metrics(&mut h, r);
    robustness(&mut h, r);
    constraints(&mut h, r);
    starts(&mut h, r);
    let f = figures;
    section_figures(&mut h, "layout", "Layout", &[&f.layout]);
    section_figures(&mut h, "maps", "Sensitivity maps", &[&f.sigma_r_map, &f.sigma_p_map]);
    section_figures(&mut h, "profile", "Profile", &[&f.profile]);
    section_figures(&mut h, "convergence", "Convergence", &[&f.convergence]);
    if let Some(p) = &f.pareto {
        section_figures(&mut h, "pareto", "Pareto front", &[p]);
    }
    h.push_str("</body>\n</html>\n");
    h
}

fn yes_no(ok: bool, yes: &str, no: &str) -> String {
    if ok {
        format!("<span class=\"ok\">{yes}</span>")
    } else {
        format!("<span class=\"bad\">{no}</span>")
    }
}

fn header(h: &mut String, r: &ReportView) {
    let method = match r.solver.method {
        MethodSpec::NelderMead => "Nelder-Mead".to_string(),
        MethodSpec::ParticleSwarm => format!(
            "particle swarm ({} particles)",
            r.solver.particles.map_or("default".into(), |p| p.to_string())
        ),
    };
    let status = format!(
        "{}; {}{}",
        yes_no(r.feasible, "feasible", "INFEASIBLE"),
        yes_no(r.converged, "converged", "not converged"),
        if r.interrupted {
            "; <span class=\"bad\">interrupted</span>"
        } else {
            ""
        }
    );
    let _ = write!(
        h,
        "<header id=\"summary\">\n<h1 id=\"design-name\">{}</h1>\n<p>cspr design report: the optimum of a {} \
         family beside the initial design.</p>\n<dl>\n",
        escape(&r.name),
        escape(&r.family)
    );
    let rows: [(&str, String); 9] = [
        ("status", status),
        ("unit", escape(r.unit.symbol())),
        ("tool", format!("{} {}", escape(&r.tool.name), escape(&r.tool.version))),
        ("spec", format!("<code>{}</code>", escape(&r.spec.path))),
        ("spec SHA-256", format!("<code>{}</code>", escape(&r.spec.sha256))),
        ("seed", r.seed.to_string()),
        (
            "search",
            format!(
                "{method}, {} starts, at most {} iterations each, tolerance {}; {} evaluations; best start {}",
                r.solver.starts,
                r.solver.max_iterations,
                number(r.solver.tolerance),
                r.evaluations,
                r.best_start
            ),
        ),
        ("tension margins", escape(&r.tension_solver)),
        (
            "objective",
            format!(
                "{} over the task grid: {} at the optimum, {} at the initial design",
                escape(&r.objective.statistic),
                value(r.objective.optimum.at("objective")),
                value(r.objective.initial.at("objective"))
            ),
        ),
    ];
    for (k, v) in rows {
        let _ = writeln!(h, "<dt>{k}</dt><dd>{v}</dd>");
    }
    h.push_str("</dl>\n</header>\n");
}

fn parameters(h: &mut String, r: &ReportView) {
    h.push_str(
        "<section id=\"parameters\">\n<h2>Parameters</h2>\n<table>\n<thead><tr><th>name</th><th>initial</th>\
         <th>optimum</th><th>unit</th><th>min</th><th>max</th><th>at bound</th></tr></thead>\n<tbody>\n",
    );
    for (name, v) in &r.parameters.0 {
        let free = r.free_parameters.iter().find(|p| &p.name == name);
        let init = r.initial_parameters.get(name).copied();
        let cell = |x: Option<f64>| x.map_or("fixed".into(), number);
        let _ = writeln!(
            h,
            "<tr><td><code>{}</code></td><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td>\
             <td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td></tr>",
            escape(name),
            init.map_or("n/a".into(), number),
            number(*v),
            parameter_unit(name, r.unit),
            cell(free.map(|p| p.min)),
            cell(free.map(|p| p.max)),
            free.and_then(|p| p.at_bound.as_deref()).map_or(String::new(), escape)
        );
    }
    h.push_str("</tbody>\n</table>\n</section>\n");
}

fn metrics(h: &mut String, r: &ReportView) {
    h.push_str(
        "<section id=\"metrics\">\n<h2>Metrics</h2>\n<p>Over the task grid (statistics over the points in the \
         static equilibrium workspace), as <code>cspr workspace</code> reports them.</p>\n<table>\n<thead><tr>\
         <th>metric</th><th>initial</th><th>optimum</th><th>unit</th><th>where (optimum)</th></tr></thead>\n<tbody>\n",
    );
    let units = &r.units;
    for key in [
        "objective",
        "cost",
        "sigma_r",
        "sigma_p",
        "sigma_r_ratio",
        "sigma_p_ratio",
    ] {
        let unit = match key {
            "sigma_r" => units.get("sigma_r").cloned().unwrap_or_default(),
            _ => "1".into(),
        };
        let _ = writeln!(
            h,
            "<tr><td><code>objective.{key}</code></td><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td>\
             <td></td></tr>",
            value(r.objective.initial.at(key)),
            value(r.objective.optimum.at(key)),
            escape(&unit)
        );
    }
    for (path, at) in metric_rows(&r.metrics) {
        let _ = writeln!(
            h,
            "<tr><td><code>{}</code></td><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td><td>{}</td></tr>",
            escape(&path),
            value(r.initial_metrics.at(&path)),
            value(r.metrics.at(&path)),
            escape(&metric_unit(&path, units)),
            at.map_or(String::new(), |a| value(r.metrics.at(&a)))
        );
    }
    h.push_str("</tbody>\n</table>\n<p>Clarabel recheck of the optimum's tension margins: ");
    let c = &r.clarabel_check;
    let _ = write!(
        h,
        "complete {}, holds {}, smallest margin {} {}, largest difference from the closed form {} {}, unsolved \
         {}.</p>\n</section>\n",
        value(c.at("complete")),
        value(c.at("holds")),
        value(c.at("min_tension_margin")),
        escape(units.get("tension").map_or("", |s| s.as_str())),
        value(c.at("largest_difference")),
        escape(units.get("tension").map_or("", |s| s.as_str())),
        value(c.at("unsolved"))
    );
}

/// The robustness section: the spec's settings, both designs' statistics
/// and their nonlinear checks.
fn robustness(h: &mut String, r: &ReportView) {
    let Some(t) = r.robustness.as_ref().filter(|t| !matches!(t, Tree::Null)) else {
        return;
    };
    let s = |k: &str| value(t.at(&format!("settings.{k}")));
    let _ = write!(
        h,
        "<section id=\"robustness\">\n<h2>Robustness</h2>\n<p>Placement errors up to {} {} on every coordinate \
         of every exit and attachment point, nominal cable lengths: the first-order {} platform rotation, its {} over \
         the task grid (weight {}, {}).</p>\n<table>\n<thead><tr><th></th><th>initial</th><th>optimum</th>\
         <th>unit</th></tr></thead>\n<tbody>\n",
        s("placement_error"),
        escape(r.unit.symbol()),
        s("rotation"),
        s("statistic"),
        s("weight"),
        match t.at("settings.max_rotation") {
            None | Some(Tree::Null) => "no bound".to_string(),
            b => format!("bound {} rad", value(b)),
        },
    );
    for (key, label, unit) in [
        ("rotation", "statistic over the grid (first order)", "rad"),
        ("worst_at", "the worst grid point", r.unit.symbol()),
        ("first_order", "there, first order", "rad"),
        ("nonlinear", "there by the direct kinematics", "rad"),
        ("ratio", "nonlinear / first order", "1"),
        ("unconverged", "direct-kinematics solves unconverged", "solves"),
    ] {
        let _ = writeln!(
            h,
            "<tr><td>{label}</td><td class=\"n\">{}</td><td class=\"n\">{}</td><td>{unit}</td></tr>",
            value(t.at(&format!("initial.{key}"))),
            value(t.at(&format!("optimum.{key}"))),
        );
    }
    h.push_str("</tbody>\n</table>\n</section>\n");
}

fn constraints(h: &mut String, r: &ReportView) {
    h.push_str(
        "<section id=\"constraints\">\n<h2>Constraints</h2>\n<table>\n<thead><tr><th>constraint</th>\
         <th>requirement</th><th>initial</th><th>optimum</th><th>unit</th><th>holds (initial)</th>\
         <th>holds (optimum)</th></tr></thead>\n<tbody>\n",
    );
    for (name, row) in &r.constraints.0 {
        let initial = r.initial_constraints.get(name).and_then(|c| c.as_ref());
        match row {
            None => {
                let _ = writeln!(
                    h,
                    "<tr><td><code>{}</code></td><td colspan=\"6\">not set in the spec</td></tr>",
                    escape(name)
                );
            }
            Some(c) => {
                let _ = writeln!(
                    h,
                    "<tr><td><code>{}</code></td><td>{}: value {} {}</td><td class=\"n\">{}</td>\
                     <td class=\"n\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                    escape(name),
                    escape(&c.description),
                    escape(&c.relation),
                    number(c.bound),
                    initial.map_or("n/a".into(), |i| number(i.value)),
                    number(c.value),
                    escape(&c.unit),
                    initial.map_or("n/a".into(), |i| yes_no(i.holds, "yes", "no")),
                    yes_no(c.holds, "yes", "no")
                );
            }
        }
    }
    h.push_str("</tbody>\n</table>\n</section>\n");
}

fn starts(h: &mut String, r: &ReportView) {
    let names: Vec<String> = r.free_parameters.iter().map(|p| escape(&p.name)).collect();
    let _ = write!(
        h,
        "<section id=\"starts\">\n<h2>Starts</h2>\n<p>Free parameters in the order {}.</p>\n<table>\n<thead><tr>\
         <th>start</th><th>from</th><th>to</th><th>cost</th><th>iterations</th><th>restarts</th>\
         <th>evaluations</th><th>stopped</th></tr></thead>\n<tbody>\n",
        names.join(", ")
    );
    let list = |v: &[f64]| v.iter().map(|&x| number(x)).collect::<Vec<_>>().join(", ");
    for s in &r.trace {
        let _ = writeln!(
            h,
            "<tr><td>{}{}</td><td>{}</td><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td>\
             <td class=\"n\">{}</td><td class=\"n\">{}</td><td>{}</td></tr>",
            s.start,
            if s.start == r.best_start { " (best)" } else { "" },
            list(&s.initial),
            list(&s.best),
            number(s.cost),
            s.iterations,
            s.restarts,
            s.evaluations,
            escape(&s.termination)
        );
    }
    h.push_str("</tbody>\n</table>\n</section>\n");
}

fn section_figures(h: &mut String, id: &str, title: &str, figures: &[&Figure]) {
    let _ = writeln!(h, "<section id=\"{id}\">\n<h2>{title}</h2>");
    for f in figures {
        let _ = writeln!(h, "<figure>\n<h3>{}</h3>", escape(&f.title));
        match &f.image {
            Image::Svg(svg) => {
                h.push_str(&inline_svg(svg, &f.title));
                h.push('\n');
            }
            Image::Png(png) => {
                let _ = writeln!(
                    h,
                    "<img alt=\"{}\" src=\"data:image/png;base64,{}\">",
                    escape(&f.title),
                    base64::engine::general_purpose::STANDARD.encode(png)
                );
            }
        }
        let _ = writeln!(h, "<figcaption>{}</figcaption>\n</figure>", escape(&f.caption));
    }
    h.push_str("</section>\n");
}

/// An SVG document as an element of the page: without an XML declaration
/// and without the namespace attribute (HTML gives `<svg>` its namespace),
/// so the page names no URL; labelled for screen readers.
fn inline_svg(svg: &str, title: &str) -> String {
    let mut s = svg.trim();
    if s.starts_with("<?xml") {
        s = s.find("?>").map_or(s, |i| s[i + 2..].trim_start());
    }
    let s = s.replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1);
    s.replacen(
        "<svg ",
        &format!("<svg role=\"img\" aria-label=\"{}\" ", escape(title)),
        1,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escape_covers_the_markup_characters() {
        assert_eq!(
            escape("<script>alert('x')</script> & \"q\""),
            "&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; &quot;q&quot;"
        );
    }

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
        let t: Tree = serde_json::from_str(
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
        assert_eq!(value(t.at("min_det_m_sup_at")), "(0, 0, -1)");
        assert_eq!(value(t.at("sew_volume")), "n/a");
        assert_eq!(value(t.at("points")), "8");
    }

    /// A report made by the optimiser itself, with a hostile design name.
    fn hostile_report() -> ReportView {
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
        assert!(page.contains(
            "<h1 id=\"design-name\">&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; &quot;co&quot;</h1>"
        ));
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
