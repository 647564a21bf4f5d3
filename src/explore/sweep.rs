//! Parameter studies (`cspr sweep`): the objective of an optimisation spec
//! evaluated on a line or a regular 2-D grid of values of one or two family
//! parameters, every other parameter at its initial value.
//!
//! A swept parameter may be free or fixed in the spec (e.g. `frame_height`,
//! fixed at 0 in the shipped specs). Its values are in the family's own
//! parameter units: the design unit for lengths, degrees for angles
//! ([`parameter_unit`]). A sweep may leave a free parameter's bounds (each
//! point says so in [`SweepPoint::outside_bounds`]) but not the values the
//! spec itself accepts for that parameter (a radius > 0, an angle within
//! +-360 deg, a segment not degenerate against the frame): [`check_ranges`]
//! runs the spec's own checks on the swept ranges.
//!
//! [`sweep`] is a pure function of the objective and the axes: the designs
//! are evaluated in parallel (rayon) and returned in a fixed order, the first
//! axis varying fastest, so the result does not depend on the thread count.

use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;

use crate::defaults::{MAX_SWEEP_AXES, MAX_SWEEP_POINTS};
use crate::design::family::{Family, MAX_PARAMETERS};
use crate::optimise::constraints::Holds;
use crate::optimise::objective::{Evaluation, Objective};
use crate::spec::optimise::OptimiseSpec;
use crate::spec::{fmt_num, SpecError, Unit, COMMAND_LINE};

/// The flag the axes come from, named in every error.
pub const FLAG: &str = "--param";

/// One `--param NAME=LO:HI:N` as written: a name and `n` values evenly
/// spaced from `lo` to `hi` (both included).
#[derive(Debug, Clone, PartialEq)]
pub struct AxisRequest {
    /// the text as given, for messages
    pub text: String,
    /// the parameter's name (its JSON path inside `family`)
    pub name: String,
    /// first value
    pub lo: f64,
    /// last value
    pub hi: f64,
    /// number of values (>= 2)
    pub n: usize,
}

/// A `--param` error naming the flag and the text.
fn bad(text: &str, message: impl std::fmt::Display) -> SpecError {
    SpecError::invalid(COMMAND_LINE, FLAG, format!("'{text}': {message}"))
}

/// Parse `NAME=LO:HI:N` (finite numbers, LO < HI, N a whole number >= 2).
pub fn parse_axis(text: &str) -> Result<AxisRequest, SpecError> {
    let form = "expected NAME=LO:HI:N, e.g. platform_radius=40:150:12";
    let (name, range) = text.split_once('=').ok_or_else(|| bad(text, form))?;
    let name = name.trim();
    if name.is_empty() {
        return Err(bad(text, format!("no parameter name: {form}")));
    }
    let parts: Vec<&str> = range.split(':').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(bad(
            text,
            format!("'{range}' has {} field(s), not LO:HI:N: {form}", parts.len()),
        ));
    }
    let number = |what: &str, s: &str| -> Result<f64, SpecError> {
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(bad(text, format!("{what} '{s}' is not a finite number"))),
        }
    };
    let (lo, hi) = (number("LO", parts[0])?, number("HI", parts[1])?);
    let n = parts[2]
        .parse::<usize>()
        .map_err(|_| bad(text, format!("N '{}' is not a whole number >= 2", parts[2])))?;
    if n < 2 {
        return Err(bad(text, format!("N = {n}: expected at least 2 values")));
    }
    if lo >= hi {
        return Err(bad(
            text,
            format!(
                "LO = {} is not below HI = {}: expected LO < HI",
                fmt_num(lo),
                fmt_num(hi)
            ),
        ));
    }
    Ok(AxisRequest {
        text: text.to_string(),
        name: name.to_string(),
        lo,
        hi,
        n,
    })
}

/// A swept parameter: where it is in the family's vector and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// its name (JSON path inside `family`)
    pub name: String,
    /// its position in the family's parameter vector
    pub index: usize,
    /// its unit ([`parameter_unit`])
    pub unit: String,
    /// the values, evenly spaced, first and last exactly as given
    pub values: Vec<f64>,
    /// its value at the initial design
    pub initial: f64,
    /// (min, max) when the parameter is free in the spec, None when fixed
    pub bounds: Option<(f64, f64)>,
}

/// `n` evenly spaced values from `lo` to `hi`, both exact.
pub fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            if i + 1 == n {
                hi
            } else {
                lo + (hi - lo) * i as f64 / (n - 1) as f64
            }
        })
        .collect()
}

/// The unit of a family parameter: `deg` for the angles (`segment_angle`,
/// `frame_rotation`, `azimuth`, `elevation`), else the design unit.
pub fn parameter_unit(name: &str, unit: Unit) -> String {
    let angle = ["angle", "rotation", "azimuth", "elevation"]
        .iter()
        .any(|s| name.ends_with(s));
    if angle {
        "deg".into()
    } else {
        unit.symbol().to_string()
    }
}

/// Refuse more than [`MAX_SWEEP_AXES`] axes, or more than
/// [`MAX_SWEEP_POINTS`] designs in all (none is refused by [`axes`]): a
/// check of the counts alone, before any value is made.
pub fn check_count(requests: &[AxisRequest]) -> Result<(), SpecError> {
    let given: Vec<String> = requests.iter().map(|r| format!("'{}'", r.text)).collect();
    if requests.len() > MAX_SWEEP_AXES {
        return Err(SpecError::invalid(
            COMMAND_LINE,
            FLAG,
            format!(
                "{} given ({}): expected one (a line) or two (a map)",
                requests.len(),
                given.join(", ")
            ),
        ));
    }
    let total = requests.iter().try_fold(1usize, |t, r| t.checked_mul(r.n));
    if total.is_none_or(|t| t > MAX_SWEEP_POINTS) {
        let counts: Vec<String> = requests.iter().map(|r| r.n.to_string()).collect();
        return Err(SpecError::invalid(
            COMMAND_LINE,
            FLAG,
            format!(
                "{}: {} designs: expected at most {MAX_SWEEP_POINTS} in all (fewer values per parameter)",
                given.join(", "),
                counts.join(" x ")
            ),
        ));
    }
    Ok(())
}

/// The axes of the requests against a family: one or two, each a family
/// parameter named once, at most [`MAX_SWEEP_POINTS`] designs in all.
pub fn axes(family: &Family, requests: &[AxisRequest]) -> Result<Vec<Axis>, SpecError> {
    if requests.is_empty() {
        return Err(SpecError::invalid(
            COMMAND_LINE,
            FLAG,
            "missing: give one or two --param NAME=LO:HI:N",
        ));
    }
    check_count(requests)?;
    let params = family.parameters();
    let mut out: Vec<Axis> = Vec::new();
    for r in requests {
        let Some(index) = params.iter().position(|p| p.name == r.name) else {
            let names: Vec<&str> = params.iter().map(|p| p.name.as_str()).collect();
            return Err(bad(
                &r.text,
                format!(
                    "unknown parameter '{}': this family's parameters are {}",
                    r.name,
                    names.join(", ")
                ),
            ));
        };
        if out.iter().any(|a| a.index == index) {
            return Err(bad(
                &r.text,
                format!("{} is swept twice: give two different parameters", r.name),
            ));
        }
        let spec = &params[index].spec;
        out.push(Axis {
            name: r.name.clone(),
            index,
            unit: parameter_unit(&r.name, family.unit()),
            values: linspace(r.lo, r.hi, r.n),
            initial: spec.init(),
            bounds: spec.is_free().then(|| (spec.lowest(), spec.highest())),
        });
    }
    Ok(out)
}

/// Run the spec's own checks of a parameter's values on each swept range:
/// the spec with each swept parameter made free over [lo, hi] must
/// validate (a radius > 0, an angle within +-360 deg, a segment not
/// degenerate against the frame, ...). The error names `--param`, the text
/// and the spec's message.
pub fn check_ranges(spec: &OptimiseSpec, requests: &[AxisRequest]) -> Result<(), SpecError> {
    let mut value = serde_json::to_value(spec).map_err(|e| SpecError::invalid(COMMAND_LINE, FLAG, e.to_string()))?;
    for r in requests {
        let pointer = format!(
            "/family/{}",
            r.name.replace('[', "/").replace(']', "").replace('.', "/")
        );
        let Some(slot) = value.pointer_mut(&pointer) else {
            return Err(bad(&r.text, format!("no parameter {} in the spec's family", r.name)));
        };
        *slot = serde_json::json!({"min": r.lo, "max": r.hi, "init": r.lo});
    }
    let text = value.to_string();
    let origin = "the swept spec";
    let widened = OptimiseSpec::from_json(&text, origin)?;
    match widened.validate(origin) {
        Ok(_) => Ok(()),
        Err(SpecError::Invalid { field, message, .. }) => {
            let r = requests
                .iter()
                .find(|r| field.starts_with(&format!("family.{}", r.name)))
                .unwrap_or(&requests[0]);
            Err(bad(
                &r.text,
                format!("{field}: {message} (the spec's check on the swept range)"),
            ))
        }
        Err(e) => Err(bad(&requests[0].text, e)),
    }
}

/// One evaluated design of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    /// the swept parameters' values, in axis order
    pub values: Vec<f64>,
    /// the objective's evaluation (J, both indices, task metrics)
    pub evaluation: Evaluation,
    /// which constraints hold
    pub holds: Holds,
    /// the swept parameters (by name) whose value lies outside their
    /// spec bounds (free parameters only)
    pub outside_bounds: Vec<String>,
}

impl SweepPoint {
    /// The names of the constraints that fail, in the order of the optimise
    /// report's `constraints` (`non_singular`, `min_det_m_sup`,
    /// `min_pi_a_ratio`, `min_tension_margin`, `installation_space`,
    /// `robustness`, `cable_distance`, `cable_crossings`).
    pub fn failing(&self) -> Vec<&'static str> {
        failing(&self.holds)
    }
}

/// The names of the constraints that fail.
pub fn failing(h: &Holds) -> Vec<&'static str> {
    [
        ("non_singular", h.non_singular),
        ("min_det_m_sup", h.min_det_m_sup),
        ("min_pi_a_ratio", h.min_pi_a_ratio),
        ("min_tension_margin", h.min_tension_margin),
        ("installation_space", h.installation_space),
        ("robustness", h.robustness),
        ("cable_distance", h.cable_distance),
        ("cable_crossings", h.cable_crossings),
    ]
    .into_iter()
    .filter(|(_, holds)| !holds)
    .map(|(n, _)| n)
    .collect()
}

/// What a sweep found.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepResult {
    /// the axes
    pub axes: Vec<Axis>,
    /// every design, the first axis varying fastest: point `i` of a 2-D
    /// sweep has axis 0 at value `i % n0` and axis 1 at `i / n0`
    pub points: Vec<SweepPoint>,
    /// the initial design (every parameter at its init value)
    pub initial: SweepPoint,
    /// where the other parameters were held, one value per parameter
    pub base: Vec<f64>,
}

impl SweepResult {
    /// The feasible point with the smallest J (the first one on a tie).
    pub fn best(&self) -> Option<usize> {
        let mut best: Option<usize> = None;
        for (i, p) in self.points.iter().enumerate() {
            let better = best.is_none_or(|b| p.evaluation.objective < self.points[b].evaluation.objective);
            if p.evaluation.feasible && better {
                best = Some(i);
            }
        }
        best
    }
}

/// The swept values of point `i` (first axis fastest).
pub fn point_values(axes: &[Axis], mut i: usize) -> Vec<f64> {
    axes.iter()
        .map(|a| {
            let v = a.values[i % a.values.len()];
            i /= a.values.len();
            v
        })
        .collect()
}

/// Evaluate one design: every parameter at its value in `base` but the
/// swept ones.
fn evaluate(objective: &Objective, axes: &[Axis], base: &[f64], values: Vec<f64>) -> SweepPoint {
    let mut full = [0.0; MAX_PARAMETERS];
    let full = &mut full[..base.len()];
    full.copy_from_slice(base);
    for (a, &v) in axes.iter().zip(&values) {
        full[a.index] = v;
    }
    let evaluation = objective.evaluate(full);
    let holds = Holds::of(
        &evaluation.task,
        objective.criteria(),
        objective.requirement().explicit,
        evaluation.installation_excess,
    );
    let outside_bounds = axes
        .iter()
        .zip(&values)
        .filter(|(a, &v)| a.bounds.is_some_and(|(lo, hi)| v < lo || v > hi))
        .map(|(a, _)| a.name.clone())
        .collect();
    SweepPoint {
        values,
        evaluation,
        holds,
        outside_bounds,
    }
}

/// Evaluate every design of the sweep (in parallel, returned in order),
/// the other parameters held at `base` (the family's initial values, or an
/// optimum; one value per parameter of the family), and the initial
/// design. `progress` gets the number of designs done now and then (from
/// any thread).
pub fn sweep(objective: &Objective, axes: &[Axis], base: &[f64], progress: &(dyn Fn(u64) + Sync)) -> SweepResult {
    assert_eq!(
        base.len(),
        objective.family().parameters().len(),
        "one base value per parameter"
    );
    let total: usize = axes.iter().map(|a| a.values.len()).product();
    let done = AtomicU64::new(0);
    let points = (0..total)
        .into_par_iter()
        .map(|i| {
            let p = evaluate(objective, axes, base, point_values(axes, i));
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
            p
        })
        .collect();
    let initial = objective.family().initial();
    let initial = evaluate(objective, axes, &initial, axes.iter().map(|a| a.initial).collect());
    SweepResult {
        axes: axes.to_vec(),
        points,
        initial,
        base: base.to_vec(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> OptimiseSpec {
        let text = r#"{"name": "t", "unit": "mm", "mass": 1.0,
            "family": {"kind": "symmetric", "frame_radius": 1200,
                       "platform_radius": {"min": 40, "max": 150, "init": 80}, "segment_angle": 30},
            "workspace": {"box": {"min": [-150, -150, -1400], "max": [150, 150, -600]}, "points_per_axis": [4, 4, 4]}}"#;
        OptimiseSpec::from_json(text, "t.json").unwrap()
    }

    fn message(e: SpecError) -> String {
        e.to_string()
    }

    #[test]
    fn parse_axis_reads_the_form_and_refuses_the_rest() {
        let a = parse_axis("segment_angle=-80:80:9").unwrap();
        assert_eq!((a.name.as_str(), a.lo, a.hi, a.n), ("segment_angle", -80.0, 80.0, 9));
        for (text, says) in [
            ("segment_angle", "expected NAME=LO:HI:N"),
            ("=1:2:3", "no parameter name"),
            ("r=1:2", "2 field(s)"),
            ("r=a:2:3", "LO 'a'"),
            ("r=1:inf:3", "HI 'inf'"),
            ("r=1:2:x", "N 'x'"),
            ("r=1:2:1", "at least 2"),
            ("r=2:2:3", "not below HI"),
            ("r=3:2:3", "not below HI"),
        ] {
            let m = message(parse_axis(text).unwrap_err());
            assert!(
                m.contains("--param") && m.contains(text) && m.contains(says),
                "{text}: {m}"
            );
        }
    }

    #[test]
    fn axes_name_parameters_and_cap_the_points() {
        let f = Family::from_spec(&spec());
        let r = |t: &str| parse_axis(t).unwrap();
        let a = axes(&f, &[r("platform_radius=40:150:12"), r("frame_height=-100:100:3")]).unwrap();
        assert_eq!((a[0].index, a[1].index), (3, 1));
        assert_eq!((a[0].bounds, a[1].bounds), (Some((40.0, 150.0)), None));
        assert_eq!(a[0].values.len(), 12);
        assert_eq!((a[0].values[0], a[0].values[11]), (40.0, 150.0));
        assert_eq!(a[1].values, vec![-100.0, 0.0, 100.0]);
        assert_eq!(parameter_unit("segment_angle", Unit::Mm), "deg");
        assert_eq!(parameter_unit("pairs[0].anchor[2]", Unit::M), "m");
        let m = message(axes(&f, &[r("radius=1:2:3")]).unwrap_err());
        assert!(
            m.contains("unknown parameter 'radius'") && m.contains("platform_radius, segment_angle"),
            "{m}"
        );
        let m = message(axes(&f, &[r("frame_radius=1:2:3"), r("frame_radius=3:4:3")]).unwrap_err());
        assert!(m.contains("twice"), "{m}");
        let three = [
            r("frame_radius=1:2:2"),
            r("frame_height=1:2:2"),
            r("segment_angle=1:2:2"),
        ];
        assert!(message(axes(&f, &three).unwrap_err()).contains("3 given"));
        let m = message(axes(&f, &[r("frame_radius=1:2:101"), r("frame_height=1:2:100")]).unwrap_err());
        assert!(m.contains("101 x 100") && m.contains("at most 10000"), "{m}");
        assert!(axes(&f, &[r("frame_radius=1:2:100"), r("frame_height=1:2:100")]).is_ok());
        assert!(axes(&f, &[r("frame_radius=1:2:10001")]).is_err());
    }

    #[test]
    fn check_ranges_runs_the_specs_checks() {
        let s = spec();
        let r = |t: &str| parse_axis(t).unwrap();
        assert!(check_ranges(&s, &[r("platform_radius=10:300:5"), r("segment_angle=-80:80:5")]).is_ok());
        let m = message(check_ranges(&s, &[r("frame_radius=-10:300:5")]).unwrap_err());
        assert!(
            m.contains("'frame_radius=-10:300:5'") && m.contains("family.frame_radius"),
            "{m}"
        );
        let m = message(check_ranges(&s, &[r("segment_angle=0:400:5")]).unwrap_err());
        assert!(m.contains("family.segment_angle"), "{m}");
    }

    /// Points come in the documented order, values exactly the axes', the
    /// initial design at J = 1, and a swept fixed parameter is never outside
    /// its bounds while a free one is flagged.
    #[test]
    fn sweep_order_and_flags() {
        let s = spec();
        let o = Objective::new(&s, "t.json").unwrap();
        let r = |t: &str| parse_axis(t).unwrap();
        let a = axes(o.family(), &[r("platform_radius=30:150:3"), r("frame_height=-50:50:2")]).unwrap();
        let res = sweep(&o, &a, &o.family().initial(), &|_| {});
        assert_eq!(res.points.len(), 6);
        let v: Vec<Vec<f64>> = res.points.iter().map(|p| p.values.clone()).collect();
        assert_eq!(v[1], vec![90.0, -50.0]);
        assert_eq!(v[3], vec![30.0, 50.0]);
        assert_eq!(res.points[0].outside_bounds, vec!["platform_radius".to_string()]);
        assert!(res.points[1].outside_bounds.is_empty());
        assert_eq!(res.initial.evaluation.objective, 1.0);
        assert_eq!(res.initial.values, vec![80.0, 0.0]);
        // each point equals its own evaluation
        let mut full = o.family().initial();
        full[3] = 90.0;
        full[1] = -50.0;
        assert_eq!(res.points[1].evaluation, o.evaluate(&full));
        assert!(res.best().is_some_and(|b| res.points[b].evaluation.feasible));
    }
}
