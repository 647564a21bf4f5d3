//! `cspr compare` (issue 20, item 7): optimise reports side by side. Every
//! value of their parameters, objective, metrics, constraints, build sheets
//! and accuracy budgets becomes a row with one value per report and its
//! difference from the first report's.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::optimise::{OptimiseReport, ToolInfo};
use crate::spec::Unit;

/// The sections compared, in order: (key in the report, what it holds).
pub const SECTIONS: [(&str, &str); 7] = [
    ("summary", "feasibility, convergence and the objective at the optimum"),
    ("parameters", "the family parameters at the optimum"),
    ("metrics", "the workspace metrics of the optimum over the task grid"),
    ("constraints", "each constraint's value, bound and whether it holds"),
    ("build", "the build sheet: cable lengths, strokes and tensions"),
    ("accuracy", "the accuracy budget"),
    ("design", "the exit points a_i and attachment points b_i"),
];

/// One compared report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ComparedReport {
    /// the file, as given
    pub file: String,
    /// the design's name
    pub name: String,
    /// the family searched
    pub family: String,
    /// every constraint holds at its optimum
    pub feasible: bool,
    /// its search settled
    pub converged: bool,
}

/// One value compared across the reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CompareRow {
    /// one of [`SECTIONS`]
    pub section: String,
    /// the path inside the section, e.g. `sigma_p.mean` or `cables[2].stroke`
    pub key: String,
    /// the unit of the values ("" for counts, flags and text)
    pub unit: String,
    /// one per report, in the order given (null where a report has none)
    pub values: Vec<Value>,
    /// each number minus the first report's (null for text, flags, a
    /// missing value, and the first report itself)
    pub difference: Vec<Option<f64>>,
    /// some value is not the first report's
    pub differs: bool,
}

/// The comparison (`cspr compare`).
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CompareReport {
    /// the program that compared them
    pub tool: ToolInfo,
    /// the design unit of every report
    pub unit: Unit,
    /// the reports, in the order given
    pub reports: Vec<ComparedReport>,
    /// every compared value, section by section
    pub rows: Vec<CompareRow>,
    /// how many rows differ
    pub differing: usize,
}

/// Why reports cannot be compared.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CompareError(pub String);

impl std::fmt::Display for CompareError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// The leaves of a JSON value under `prefix`: numbers, flags and text,
/// and short numeric arrays (a point) kept whole.
fn leaves(prefix: &str, v: &Value, out: &mut Vec<(String, Value)>) {
    let is_point = |a: &Vec<Value>| a.len() <= 3 && !a.is_empty() && a.iter().all(Value::is_number);
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                leaves(&key, x, out);
            }
        }
        Value::Array(a) if !is_point(a) && !a.is_empty() => {
            for (i, x) in a.iter().enumerate() {
                leaves(&format!("{prefix}[{i}]"), x, out);
            }
        }
        _ => out.push((prefix.to_string(), v.clone())),
    }
}

/// The unit of a leaf, from its key (the reports' own units).
fn unit_of(section: &str, key: &str, unit: Unit) -> String {
    let u = unit.symbol();
    match section {
        "parameters" => return crate::explore::sweep::parameter_unit(key, unit),
        "design" => return u.to_string(),
        _ => {}
    }
    // the last name of the path, without an index
    let last = key.rsplit('.').next().unwrap_or(key);
    let last = last.split('[').next().unwrap_or(last);
    let counts = [
        "points",
        "tension_points",
        "loads",
        "cable",
        "pair",
        "cables",
        "unsolved",
        "in_sew",
        "wrench_feasible",
        "actuation",
        "constraint",
        "evaluations",
        "singular_points",
    ];
    let has = |s: &str| last.contains(s);
    if counts.contains(&last) || last.ends_with("_cables") || last.ends_with("_by") {
        String::new()
    } else if last.ends_with("_at") || last == "position" || last.ends_with("_point") {
        u.to_string()
    } else if last.ends_with("ratio") || last.ends_with("fraction") || has("det_m_sup") || key.contains("sigma_p") {
        "1".into()
    } else if key.contains("sigma_r") {
        format!("rad/{u}")
    } else if has("tension") || has("margin") {
        "N".into()
    } else if has("volume") {
        format!("{u}^3")
    } else if has("rotation") {
        "rad".into()
    } else if has("payload") {
        "kg".into()
    } else if has("acceleration") {
        "m/s^2".into()
    } else if ["length", "stroke", "distance", "clearance", "position", "error"]
        .iter()
        .any(|s| has(s))
    {
        u.to_string()
    } else {
        String::new()
    }
}

fn json<T: Serialize>(x: &T) -> Result<Value, CompareError> {
    serde_json::to_value(x).map_err(|e| CompareError(format!("internal error: {e}")))
}

/// The sections of one report as (section, leaves), in [`SECTIONS`] order.
/// A section's leaves: (path, value).
type Leaves = Vec<(String, Value)>;

fn sections(r: &OptimiseReport) -> Result<Vec<(&'static str, Leaves)>, CompareError> {
    let summary = serde_json::json!({
        "feasible": r.feasible,
        "converged": r.converged,
        "objective": r.objective.optimum.objective,
        "cost": r.objective.optimum.cost,
        "sigma_r_ratio": r.objective.optimum.sigma_r_ratio,
        "sigma_p_ratio": r.objective.optimum.sigma_p_ratio,
        "evaluations": r.evaluations,
    });
    let design = serde_json::json!({
        "exit_points": r.design.exit_points,
        "attachment_points": r.design.attachment_points,
    });
    let mut out = Vec::new();
    for (name, v) in [
        ("summary", summary),
        ("parameters", json(&r.parameters)?),
        ("metrics", json(&r.metrics)?),
        ("constraints", json(&r.constraints)?),
        ("build", json(&r.build)?),
        ("accuracy", json(&r.accuracy)?),
        ("design", design),
    ] {
        let mut l = Vec::new();
        leaves("", &v, &mut l);
        // a constraint's description, relation and unit are the same text in every report
        l.retain(|(k, _)| {
            !(name == "constraints"
                && (k.ends_with(".description") || k.ends_with(".relation") || k.ends_with(".unit")))
        });
        out.push((name, l));
    }
    Ok(out)
}

/// Compare reports (at least two, one design unit), each with its file name.
pub fn compare(reports: &[(String, OptimiseReport)]) -> Result<CompareReport, CompareError> {
    if reports.len() < 2 {
        return Err(CompareError(format!(
            "expected at least two reports to compare, found {}",
            reports.len()
        )));
    }
    let unit = reports[0].1.unit;
    if let Some((f, r)) = reports.iter().find(|(_, r)| r.unit != unit) {
        return Err(CompareError(format!(
            "{f}: its unit is {}, and {}'s is {}: compare reports in one design unit",
            r.unit.symbol(),
            reports[0].0,
            unit.symbol()
        )));
    }
    let all: Vec<_> = reports.iter().map(|(_, r)| sections(r)).collect::<Result<_, _>>()?;
    let mut rows = Vec::new();
    for (s, (section, _)) in SECTIONS.iter().enumerate() {
        // every key of any report, in first-seen order
        let mut keys: Vec<&String> = Vec::new();
        for r in &all {
            for (k, _) in &r[s].1 {
                if !keys.contains(&k) {
                    keys.push(k);
                }
            }
        }
        for key in keys {
            let values: Vec<Value> = all
                .iter()
                .map(|r| {
                    r[s].1
                        .iter()
                        .find(|(k, _)| k == key)
                        .map_or(Value::Null, |(_, v)| v.clone())
                })
                .collect();
            let first = values[0].as_f64();
            let difference = values
                .iter()
                .enumerate()
                .map(|(i, v)| match (i, first, v.as_f64()) {
                    (0, _, _) => None,
                    (_, Some(a), Some(b)) => Some(b - a),
                    _ => None,
                })
                .collect();
            let differs = values.iter().any(|v| *v != values[0]);
            let unit = match *section {
                // a constraint's value and bound: in its row's unit
                "constraints" if !key.ends_with(".holds") => reports
                    .iter()
                    .flat_map(|(_, r)| r.constraints.rows())
                    .find(|(name, row)| row.is_some() && key.split('.').next() == Some(*name))
                    .and_then(|(_, row)| row.map(|r| r.unit.clone()))
                    .unwrap_or_default(),
                "constraints" => String::new(),
                _ => unit_of(section, key, unit),
            };
            rows.push(CompareRow {
                section: section.to_string(),
                unit,
                key: key.clone(),
                values,
                difference,
                differs,
            });
        }
    }
    Ok(CompareReport {
        tool: ToolInfo::this(),
        unit,
        reports: reports
            .iter()
            .map(|(f, r)| ComparedReport {
                file: f.clone(),
                name: r.name.clone(),
                family: r.family.clone(),
                feasible: r.feasible,
                converged: r.converged,
            })
            .collect(),
        differing: rows.iter().filter(|r| r.differs).count(),
        rows,
    })
}
