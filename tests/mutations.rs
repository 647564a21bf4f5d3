//! Mutated specs through the library's loaders (issue 9, item 29): every
//! shipped file in `designs/` (three design specs, a points file, two
//! optimisation specs) with keys dropped or renamed, values retyped, extreme
//! numbers (1e308, -1e308, 5e-324, 0, -0, 1e400), huge arrays, NaN and
//! infinity as strings and nested wrong types, fed through the functions the
//! CLI loads them with:
//!
//! - design specs: `DesignSpec::from_json`, `DesignSpec::validate`,
//!   `Design::from_checked` (`analyse`,
//!   `workspace`, `profile`, `map`);
//! - points files: `spec::parse_json::<PointsSpec>`, `PointsSpec::validate`;
//! - optimisation specs: `optimise::job::parse_spec`, then `Objective::new`
//!   (what `cspr optimise` runs before the search) and, for an accepted spec,
//!   the cost at the initial design and at both corners of the free
//!   parameters' box, which must be finite.
//!
//! Whether a mutated file must be refused is decided here, not by the code
//! under test: structurally by the published JSON Schema in `schemas/`
//! (required keys, types, enums, unknown keys), semantically by the ranges
//! and rules the README documents (restated in [`violations`]). Then:
//!
//! - no panic (no case is timed: the work is bounded by the counts of
//!   mutations and cases, never by the host's speed);
//! - a file that must be refused gives an error that starts with the file's
//!   name and names the offending field (for a structural error the mutated
//!   path, or its parent and the key; for a range or rule, one of the fields
//!   the rule names), in at most 1000 characters, numbers written short
//!   (no run of more than 20 digits);
//! - a file that may be accepted is accepted.

mod common;
use common::{manifest, read_json};

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use cspr::defaults::{
    Tolerances, ACCELERATION_MAX, GRAVITY_RANGE, MASS, MAX_ANALYSE_POINTS, MAX_COORDINATE, MAX_GRID_POINTS,
    MAX_OPTIMISER_ITERATIONS, MAX_OPTIMISER_PARTICLES, MAX_OPTIMISER_STARTS, MAX_TASK_GRID_POINTS, MIN_PAIR_RATIO,
    PAYLOAD_MAX, TENSION,
};
use cspr::design::Design;
use cspr::optimise::objective::Objective;
use cspr::spec::{DesignSpec, PointsSpec};
use proptest::prelude::*;
use serde_json::{json, Value};

// ---------------------------------------------------------------- the files

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Design,
    Points,
    Optimise,
}

struct Shipped {
    name: String,
    kind: Kind,
    doc: Value,
    schema: jsonschema::Validator,
}

fn shipped() -> Vec<Shipped> {
    let mut out = Vec::new();
    let mut files: Vec<PathBuf> = std::fs::read_dir(manifest("designs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    for path in files {
        let doc = read_json(&path);
        let kind = if doc.get("family").is_some() {
            Kind::Optimise
        } else if doc.get("points").is_some() {
            Kind::Points
        } else {
            Kind::Design
        };
        let schema = match kind {
            Kind::Design => "design-spec",
            Kind::Points => "points",
            Kind::Optimise => "optimise-spec",
        };
        let schema =
            jsonschema::validator_for(&read_json(&manifest(&format!("schemas/{schema}.schema.json")))).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        out.push(Shipped {
            name,
            kind,
            doc,
            schema,
        });
    }
    for kind in [Kind::Design, Kind::Points, Kind::Optimise] {
        assert!(out.iter().any(|s| s.kind == kind), "no shipped {kind:?} file");
    }
    out
}

// ------------------------------------------------------------------ paths

#[derive(Debug, Clone, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

fn path_str(p: &[Seg]) -> String {
    let mut s = String::new();
    for seg in p {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

fn get<'a>(v: &'a Value, p: &[Seg]) -> Option<&'a Value> {
    p.iter().try_fold(v, |v, seg| match seg {
        Seg::Key(k) => v.get(k),
        Seg::Index(i) => v.get(i),
    })
}

fn get_mut<'a>(v: &'a mut Value, p: &[Seg]) -> Option<&'a mut Value> {
    p.iter().try_fold(v, |v, seg| match seg {
        Seg::Key(k) => v.get_mut(k),
        Seg::Index(i) => v.get_mut(*i),
    })
}

/// Every node below the root.
fn all_paths(v: &Value) -> Vec<Vec<Seg>> {
    fn walk(v: &Value, at: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
        match v {
            Value::Object(m) => {
                for (k, x) in m {
                    at.push(Seg::Key(k.clone()));
                    out.push(at.clone());
                    walk(x, at, out);
                    at.pop();
                }
            }
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    at.push(Seg::Index(i));
                    out.push(at.clone());
                    walk(x, at, out);
                    at.pop();
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(v, &mut Vec::new(), &mut out);
    out
}

// -------------------------------------------------------------- mutations

/// Tokens that are no JSON value serde_json can hold: a mutation writes the
/// sentinel string `RAW_SENTINEL + token`, spliced into the text as the bare
/// token.
const RAW_SENTINEL: &str = "\u{1}raw\u{1}";
const RAW_TOKENS: [&str; 2] = ["1e400", "-1e400"];

#[derive(Debug, Clone)]
enum Mutation {
    /// remove an object member
    Drop,
    /// rename an object member
    Rename(String),
    /// replace the value
    Set(Value),
    /// replace the value by a raw token (`1e400`)
    Raw(&'static str),
    /// remove an array's last element
    Truncate,
}

/// A JSON value nested `depth` arrays deep around a number.
fn nested(depth: usize) -> Value {
    (0..depth).fold(json!(1.5), |v, _| json!([v]))
}

/// Every mutation of the node at `p` (whose current value is `v`).
fn mutations_of(p: &[Seg], v: &Value) -> Vec<Mutation> {
    let mut m = Vec::new();
    if let Some(Seg::Key(k)) = p.last() {
        m.push(Mutation::Drop);
        m.push(Mutation::Rename(format!("{k}x")));
        m.push(Mutation::Rename(k.to_uppercase()));
        m.push(Mutation::Rename(format!(" {k}")));
        m.push(Mutation::Rename(String::new()));
    }
    for x in [
        json!(1e308),
        json!(-1e308),
        json!(5e-324),
        json!(0),
        json!(-0.0),
        json!("NaN"),
        json!("Infinity"),
        json!("-inf"),
        json!("1e308"),
        json!(true),
        Value::Null,
        json!([]),
        json!({}),
        json!([[[[1]]]]),
        json!({"min": {"max": [null]}}),
        json!([{"x": [{}]}]),
        nested(200),
    ] {
        m.push(Mutation::Set(x));
    }
    m.push(Mutation::Raw("1e400"));
    m.push(Mutation::Raw("-1e400"));
    // huge arrays: of the node's own first element, or of numbers
    let first = v.as_array().and_then(|a| a.first()).cloned();
    let elem = first.unwrap_or(json!(0.25));
    let size = serde_json::to_string(&elem).unwrap().len().max(1);
    let n = (1_000_000 / size).clamp(1000, 100_000);
    m.push(Mutation::Set(Value::Array(vec![elem; n])));
    if v.is_array() {
        m.push(Mutation::Truncate);
    }
    m
}

fn describe(p: &[Seg], m: &Mutation) -> String {
    let what = match m {
        Mutation::Drop => "drop".to_string(),
        Mutation::Rename(k) => format!("rename to {k:?}"),
        Mutation::Set(Value::Array(a)) if a.len() >= 1000 => format!("a {}-element array", a.len()),
        Mutation::Set(v) => {
            let t = v.to_string();
            if t.len() > 60 {
                format!("{}...", &t[..60])
            } else {
                t
            }
        }
        Mutation::Raw(t) => t.to_string(),
        Mutation::Truncate => "drop the last element".into(),
    };
    format!("{}: {what}", path_str(p))
}

/// Apply a mutation; false when the path no longer exists.
fn apply(doc: &mut Value, p: &[Seg], m: &Mutation) -> bool {
    let (parent, last) = p.split_at(p.len() - 1);
    let Some(parent) = get_mut(doc, parent) else {
        return false;
    };
    match (m, &last[0]) {
        (Mutation::Drop, Seg::Key(k)) => parent.as_object_mut().and_then(|o| o.remove(k)).is_some(),
        (Mutation::Rename(new), Seg::Key(k)) => {
            let Some(o) = parent.as_object_mut() else { return false };
            let Some(v) = o.remove(k) else { return false };
            o.insert(new.clone(), v);
            true
        }
        (Mutation::Drop | Mutation::Rename(_), _) => false,
        (Mutation::Truncate, _) => {
            let Some(node) = get_mut(parent, last) else {
                return false;
            };
            node.as_array_mut().and_then(|a| a.pop()).is_some()
        }
        (Mutation::Set(v), _) => {
            let Some(node) = get_mut(parent, last) else {
                return false;
            };
            *node = v.clone();
            true
        }
        (Mutation::Raw(t), _) => {
            let Some(node) = get_mut(parent, last) else {
                return false;
            };
            *node = json!(format!("{RAW_SENTINEL}{t}"));
            true
        }
    }
}

/// The document's text, raw tokens spliced in; and whether there are any.
fn text_of(doc: &Value) -> (String, bool) {
    let mut t = serde_json::to_string_pretty(doc).unwrap();
    let mut any = false;
    for r in RAW_TOKENS {
        let quoted = serde_json::to_string(&format!("{RAW_SENTINEL}{r}")).unwrap();
        any |= t.contains(&quoted);
        t = t.replace(&quoted, r);
    }
    (t, any)
}

// ----------------------------------------------------- the documented rules

fn f(v: &Value) -> Option<f64> {
    v.as_f64()
}

/// A number that is not (finite with |v| <= 1e6): "coordinates must be
/// finite with magnitude <= 1e6".
fn out_of_range(v: f64) -> bool {
    !(v.is_finite() && v.abs() <= MAX_COORDINATE)
}

/// The fields a schema-valid document breaks, by the README's rules (each
/// entry is what the error must name; empty: the document is valid).
fn violations(kind: Kind, d: &Value) -> Vec<String> {
    let mut v = Vec::new();
    match kind {
        Kind::Points => {
            let pts = d["points"].as_array().unwrap();
            if pts.is_empty() || pts.len() > MAX_ANALYSE_POINTS {
                v.push("points".into());
            }
            for (i, p) in pts.iter().enumerate() {
                let c = p.as_array().unwrap();
                if c.len() != 3 {
                    v.push(format!("points[{i}]"));
                }
                for (k, x) in c.iter().enumerate() {
                    if out_of_range(f(x).unwrap()) {
                        v.push(format!("points[{i}][{k}]"));
                    }
                }
            }
        }
        Kind::Design => {
            shared_sections(d, MAX_GRID_POINTS, &mut v);
            if v.is_empty() {
                geometry(d, &mut v);
            }
        }
        Kind::Optimise => {
            shared_sections(d, MAX_TASK_GRID_POINTS, &mut v);
            if let Some(b) = d.get("installation_space").filter(|b| !b.is_null()) {
                boxed(b, "installation_space", &mut v);
            }
            family(&d["family"], &mut v);
            let w = &d["objective"]["weights"];
            let weight = |k: &str| w.get(k).map_or(1.0, |x| f(x).unwrap());
            for k in ["sigma_r", "sigma_p"] {
                if weight(k) < 0.0 {
                    v.push(format!("objective.weights.{k}"));
                }
            }
            let robustness = d.get("robustness").filter(|r| !r.is_null());
            let robust_weight = robustness.and_then(|r| r.get("weight")).map_or(0.0, |x| f(x).unwrap());
            if weight("sigma_r") + weight("sigma_p") <= 0.0 && robust_weight <= 0.0 {
                v.push("objective.weights".into());
            }
            if let Some(r) = robustness {
                robustness_rules(r, &d["family"], &mut v);
            }
            if let Some(p) = d.get("pareto").filter(|p| !p.is_null()) {
                let levels = p.get("levels").map_or(Some(3), Value::as_u64);
                if !levels.is_some_and(|l| (2..=cspr::defaults::MAX_MARGIN_LEVELS as u64).contains(&l)) {
                    v.push("pareto.levels".into());
                }
            }
            let c = &d["constraints"];
            if c.get("min_tension_margin")
                .is_some_and(|x| !(TENSION.0..=TENSION.1).contains(&f(x).unwrap()))
            {
                v.push("constraints.min_tension_margin".into());
            }
            for k in ["min_det_m_sup", "min_pi_a_ratio"] {
                if c.get(k).is_some_and(|x| !(0.0..1.0).contains(&f(x).unwrap())) {
                    v.push(format!("constraints.{k}"));
                }
            }
            if c.get("min_cable_distance")
                .and_then(f)
                .is_some_and(|x| !(0.0..=MAX_COORDINATE).contains(&x))
            {
                v.push("constraints.min_cable_distance".into());
            }
            let o = &d["optimiser"];
            let count = |k: &str, lo: u64, hi: usize, v: &mut Vec<String>| {
                if let Some(x) = o.get(k).filter(|x| !x.is_null()) {
                    if !x.as_u64().is_some_and(|n| n >= lo && n <= hi as u64) {
                        v.push(format!("optimiser.{k}"));
                    }
                }
            };
            count("starts", 1, MAX_OPTIMISER_STARTS, &mut v);
            count("max_iterations", 1, MAX_OPTIMISER_ITERATIONS, &mut v);
            count("seed", 0, usize::MAX, &mut v);
            count("particles", 2, MAX_OPTIMISER_PARTICLES, &mut v);
            if o.get("particles").is_some_and(|x| !x.is_null())
                && o.get("method").and_then(Value::as_str) != Some("particle-swarm")
            {
                v.push("optimiser.particles".into());
            }
            if o.get("tolerance").is_some_and(|x| f(x).unwrap() < 0.0) {
                v.push("optimiser.tolerance".into());
            }
        }
    }
    v
}

/// The `robustness` section (README, "Robust designs"): E > 0 and at most
/// MAX_ROBUST_PLACEMENT_RATIO times the smallest segment half-length the
/// family allows, weight >= 0, max_rotation in [1e-9, pi], and a weight > 0 or
/// a max_rotation.
fn robustness_rules(r: &Value, fam: &Value, v: &mut Vec<String>) {
    let lowest = |p: &Value| param(p).iter().map(|(_, x)| *x).fold(f64::INFINITY, f64::min);
    let smallest = if fam["kind"] == "symmetric" {
        lowest(&fam["platform_radius"])
    } else {
        fam["pairs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| lowest(&p["half_length"]))
            .fold(f64::INFINITY, f64::min)
    };
    let e = f(&r["placement_error"]).unwrap();
    if !(e > 0.0 && e <= cspr::defaults::MAX_ROBUST_PLACEMENT_RATIO * smallest) {
        v.push("robustness.placement_error".into());
    }
    let weight = r.get("weight").map_or(0.0, |x| f(x).unwrap());
    if weight < 0.0 {
        v.push("robustness.weight".into());
    }
    match r.get("max_rotation").filter(|x| !x.is_null()).map(|x| f(x).unwrap()) {
        Some(m) if !(cspr::defaults::MIN_ROTATION_BOUND..=std::f64::consts::PI).contains(&m) => {
            v.push("robustness.max_rotation".into())
        }
        None if weight == 0.0 => v.push("robustness".into()),
        _ => {}
    }
}

/// `{"min": [x, y, z], "max": [x, y, z]}` with min < max on every axis.
fn boxed(b: &Value, field: &str, v: &mut Vec<String>) {
    let mut ok = true;
    for k in ["min", "max"] {
        let c = b[k].as_array().unwrap();
        if c.len() != 3 {
            v.push(format!("{field}.{k}"));
            ok = false;
        }
        for (i, x) in c.iter().enumerate() {
            if out_of_range(f(x).unwrap()) {
                v.push(format!("{field}.{k}[{i}]"));
                ok = false;
            }
        }
    }
    if ok && (0..3).any(|i| f(&b["min"][i]).unwrap() >= f(&b["max"][i]).unwrap()) {
        v.push(field.to_string());
    }
}

/// name, mass, gravity, workspace, tension_limits, wrench_set.
fn shared_sections(d: &Value, max_points: usize, v: &mut Vec<String>) {
    if d["name"].as_str().unwrap().trim().is_empty() {
        v.push("name".into());
    }
    let in_range = |x: f64, (lo, hi): (f64, f64)| x >= lo && x <= hi;
    if !in_range(f(&d["mass"]).unwrap(), MASS) {
        v.push("mass".into());
    }
    if let Some(g) = d.get("gravity").and_then(f) {
        if !in_range(g, GRAVITY_RANGE) {
            v.push("gravity".into());
        }
    }
    if let Some(w) = d.get("workspace").filter(|w| !w.is_null()) {
        boxed(&w["box"], "workspace.box", v);
        let n = w["points_per_axis"].as_array().unwrap();
        let field = "workspace.points_per_axis";
        if n.len() != 3 {
            v.push(field.into());
        }
        let counts: Vec<Option<u64>> = n.iter().map(Value::as_u64).collect();
        for (k, c) in counts.iter().enumerate() {
            if !c.is_some_and(|c| c >= 1) {
                v.push(format!("{field}[{k}]"));
            }
        }
        if n.len() == 3 && counts.iter().all(|c| c.is_some_and(|c| c >= 1)) {
            let total = counts.iter().try_fold(1u64, |acc, c| acc.checked_mul(c.unwrap()));
            if total.is_none_or(|t| t > max_points as u64) {
                v.push(field.into());
            }
        }
    }
    // a cable diameter: a length from 0 to the coordinate bound
    if d.get("cable_diameter")
        .and_then(f)
        .is_some_and(|x| !(0.0..=MAX_COORDINATE).contains(&x))
    {
        v.push("cable_diameter".into());
    }
    if let Some(t) = d.get("tension_limits").filter(|t| !t.is_null()) {
        let min = t.get("min").map_or(0.0, |x| f(x).unwrap());
        if !(min >= TENSION.0 && min < TENSION.1) {
            v.push("tension_limits.min".into());
        }
        if let Some(max) = t.get("max").and_then(f) {
            if !(max > min && max <= TENSION.1) {
                v.push("tension_limits.max".into());
            }
        }
    }
    if let Some(w) = d.get("wrench_set").filter(|w| !w.is_null()) {
        if let Some(p) = w.get("payload") {
            let p: Vec<f64> = p.as_array().unwrap().iter().map(|x| f(x).unwrap()).collect();
            if p.len() != 2 || !(p[0] >= 0.0 && p[0] <= p[1] && p[1] <= PAYLOAD_MAX) {
                v.push("wrench_set.payload".into());
            }
        }
        if let Some(a) = w.get("acceleration") {
            let a = a.as_array().unwrap();
            if a.len() != 3 {
                v.push("wrench_set.acceleration".into());
            }
            for (k, x) in a.iter().enumerate() {
                if !(0.0..=ACCELERATION_MAX).contains(&f(x).unwrap()) {
                    v.push(format!("wrench_set.acceleration[{k}]"));
                }
            }
        }
    }
    for key in ["exit_points", "attachment_points"] {
        if let Some(pts) = d.get(key) {
            for (i, p) in pts.as_array().unwrap().iter().enumerate() {
                for (k, x) in p.as_array().unwrap().iter().enumerate() {
                    if out_of_range(f(x).unwrap()) {
                        v.push(format!("{key}[{i}][{k}]"));
                    }
                }
            }
        }
    }
}

/// Parallelograms within 1e-6 of the design size, pairs not degenerate, a
/// design at least 1e-30 units across (README, "Design spec").
fn geometry(d: &Value, v: &mut Vec<String>) {
    let pts = |key: &str| -> Vec<[f64; 3]> {
        d[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| [f(&p[0]).unwrap(), f(&p[1]).unwrap(), f(&p[2]).unwrap()])
            .collect()
    };
    let (a, b) = (pts("exit_points"), pts("attachment_points"));
    let norm = |x: [f64; 3]| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
    let sub = |x: [f64; 3], y: [f64; 3]| [x[0] - y[0], x[1] - y[1], x[2] - y[2]];
    let c = a.iter().fold([0.0; 3], |s, p| {
        [s[0] + p[0] / 6.0, s[1] + p[1] / 6.0, s[2] + p[2] / 6.0]
    });
    let scale = a
        .iter()
        .map(|p| norm(sub(*p, c)))
        .chain(b.iter().map(|p| norm(*p)))
        .fold(0.0, f64::max);
    if scale < cspr::defaults::MIN_DESIGN_SIZE {
        v.push("exit_points".into());
        return;
    }
    let tol = Tolerances::default();
    for k in 0..3 {
        let (i, j) = (2 * k, 2 * k + 1);
        let mismatch = norm(sub(sub(a[j], a[i]), sub(b[j], b[i])));
        if mismatch > tol.parallelogram * scale || norm(sub(b[j], b[i])) <= tol.degenerate_pair * scale {
            v.push(format!("pair ({},{})", i + 1, j + 1));
        }
    }
}

/// A family parameter: fixed (a number) or free (min, max, init).
fn param(v: &Value) -> Vec<(&'static str, f64)> {
    match v {
        Value::Object(o) => {
            let (min, max) = (f(&o["min"]).unwrap(), f(&o["max"]).unwrap());
            let init = o.get("init").map_or(0.5 * (min + max), |x| f(x).unwrap());
            vec![("min", min), ("max", max), ("init", init)]
        }
        x => vec![("", f(x).unwrap())],
    }
}

/// The family's rules (README, "The optimisation spec").
fn family(fam: &Value, v: &mut Vec<String>) {
    let mut params: Vec<(String, Value)> = Vec::new();
    let get = |o: &Value, k: &str, default: f64| o.get(k).cloned().unwrap_or(json!(default));
    if fam["kind"] == "symmetric" {
        params.push(("frame_radius".into(), fam["frame_radius"].clone()));
        params.push(("frame_height".into(), get(fam, "frame_height", 0.0)));
        params.push(("frame_rotation".into(), get(fam, "frame_rotation", 90.0)));
        params.push(("platform_radius".into(), fam["platform_radius"].clone()));
        params.push(("segment_angle".into(), get(fam, "segment_angle", 0.0)));
    } else {
        let pairs = fam["pairs"].as_array().unwrap();
        if pairs.len() != 3 {
            v.push("family.pairs".into());
        }
        let midpoint = fam.get("midpoint").is_none_or(|m| m == true);
        for (k, p) in pairs.iter().enumerate() {
            let anchor = p["anchor"].as_array().unwrap();
            if anchor.len() != 3 {
                v.push(format!("family.pairs[{k}].anchor"));
            }
            for (c, a) in anchor.iter().enumerate() {
                params.push((format!("pairs[{k}].anchor[{c}]"), a.clone()));
            }
            params.push((format!("pairs[{k}].azimuth"), p["azimuth"].clone()));
            params.push((format!("pairs[{k}].elevation"), get(p, "elevation", 0.0)));
            params.push((format!("pairs[{k}].half_length"), p["half_length"].clone()));
            let offset = p.get("offset").filter(|o| !o.is_null());
            match offset {
                Some(o) => {
                    let o = o.as_array().unwrap();
                    if midpoint || o.len() != 3 {
                        v.push(format!("family.pairs[{k}].offset"));
                    }
                    for (c, x) in o.iter().enumerate() {
                        params.push((format!("pairs[{k}].offset[{c}]"), x.clone()));
                    }
                }
                None if !midpoint => v.push(format!("family.pairs[{k}].offset")),
                None => {}
            }
        }
    }
    if params.iter().all(|(_, p)| !p.is_object()) {
        v.push("family".into());
    }
    let segment = |n: &str| n == "platform_radius" || n.ends_with("half_length");
    let angle = |n: &str| {
        if n.ends_with("elevation") {
            Some(90.0)
        } else if n.ends_with("angle") || n.ends_with("rotation") || n.ends_with("azimuth") {
            Some(360.0)
        } else {
            None
        }
    };
    let mut frame: f64 = 0.0;
    for (name, p) in &params {
        let field = format!("family.{name}");
        let values = param(p);
        if let [(_, min), (_, max), (_, init)] = values[..] {
            if min >= max {
                v.push(field.clone());
            } else if !(min..=max).contains(&init) {
                v.push(format!("{field}.init"));
            }
        }
        for (k, x) in &values {
            let at = if k.is_empty() {
                field.clone()
            } else {
                format!("{field}.{k}")
            };
            let positive = name.ends_with("radius") || name.ends_with("half_length");
            if out_of_range(*x) || (positive && *x <= 0.0) || angle(name).is_some_and(|a| x.abs() > a) {
                v.push(at);
            }
        }
        if angle(name).is_none() && !segment(name) {
            frame = values.iter().fold(frame, |m, (_, x)| m.max(x.abs()));
        }
    }
    for (name, p) in &params {
        let lowest = param(p).iter().map(|(_, x)| *x).fold(f64::INFINITY, f64::min);
        if segment(name) && lowest < MIN_PAIR_RATIO * frame {
            v.push(format!("family.{name}"));
        }
    }
}

// ------------------------------------------------------------ the loaders

/// How [`load`] says that it accepted a spec whose cost is not finite.
const NON_FINITE: &str = "ACCEPTED, but not finite";

/// Load a file's text the way the CLI does; Err is the message printed (or,
/// for an accepted optimisation spec, [`NON_FINITE`] and where).
fn load(kind: Kind, text: &str, origin: &str) -> Result<(), String> {
    let e = |e: cspr::spec::SpecError| e.to_string();
    match kind {
        Kind::Design => {
            // as the CLI: every section validated once, then the geometry
            let checked = DesignSpec::from_json(text, origin)
                .map_err(e)?
                .validate(origin)
                .map_err(e)?;
            Design::from_checked(&checked, origin, cspr::defaults::Tolerances::default()).map_err(e)?;
        }
        Kind::Points => {
            let p: PointsSpec = cspr::spec::parse_json(text, origin).map_err(e)?;
            p.validate(origin).map_err(e)?;
        }
        Kind::Optimise => {
            let spec = cspr::optimise::job::parse_spec(text, origin, None).map_err(e)?;
            let objective = Objective::new(&spec, origin).map_err(e)?;
            let family = objective.family();
            let init = family.initial();
            let free: Vec<f64> = family.free().iter().map(|&i| init[i]).collect();
            let bounds = family.free_bounds();
            let lower: Vec<f64> = bounds.iter().map(|b| b.0).collect();
            let upper: Vec<f64> = bounds.iter().map(|b| b.1).collect();
            for (what, x) in [("initial", &free), ("lower corner", &lower), ("upper corner", &upper)] {
                let c = objective.cost(x);
                if !c.is_finite() {
                    return Err(format!("{NON_FINITE}: the cost at the {what} {x:?} is {c}"));
                }
            }
        }
    }
    Ok(())
}

// ------------------------------------------------------------ the check

/// What a mutation must show in its error (any one of these), when it is
/// refused for its structure.
fn structural_needles(doc_before: &Value, p: &[Seg], m: &Mutation) -> Vec<Vec<String>> {
    let full = path_str(p);
    let parent = path_str(&p[..p.len() - 1]);
    let with_parent = |x: String| {
        if parent.is_empty() {
            vec![x]
        } else {
            vec![parent.clone(), x]
        }
    };
    match (m, p.last().unwrap()) {
        (Mutation::Drop, Seg::Key(k)) => vec![with_parent(format!("`{k}`")), vec![full]],
        (Mutation::Rename(new), Seg::Key(k)) => {
            // a later mutation inside it is reported under the new name
            let renamed = path_str(&[&p[..p.len() - 1], &[Seg::Key(new.clone())]].concat());
            vec![
                with_parent(format!("`{new}`")),
                with_parent(format!("`{k}`")),
                vec![full],
                vec![renamed],
            ]
        }
        _ => {
            // the value's own path; for a value inside an array of numbers,
            // the array (a count or a rule over the array names it)
            let mut n = vec![vec![full]];
            if get(doc_before, &p[..p.len() - 1]).is_some_and(Value::is_array) {
                n.push(vec![parent]);
            }
            n
        }
    }
}

/// Run one mutated document (mutations already applied) and check it.
fn check(file: &Shipped, mutated: &Value, applied: &[(Vec<Seg>, Mutation)]) -> Result<(), String> {
    let (text, raw) = text_of(mutated);
    let origin = format!("mutated/{}", file.name);
    let what = applied
        .iter()
        .map(|(p, m)| describe(p, m))
        .collect::<Vec<_>>()
        .join("; ");
    let result = catch_unwind(AssertUnwindSafe(|| load(file.kind, &text, &origin)));
    let result = result.map_err(|_| format!("{}: {what}: PANICKED", file.name))?;
    if let Err(m) = &result {
        if m.starts_with(NON_FINITE) {
            return Err(format!("{}: {what}: {m}", file.name));
        }
    }
    // decide what must happen, from the schema and the documented rules
    let structural_ok = !raw && file.schema.is_valid(mutated);
    let rules = if structural_ok {
        violations(file.kind, mutated)
    } else {
        Vec::new()
    };
    let must_refuse = !structural_ok || !rules.is_empty();
    match (must_refuse, result) {
        (false, Ok(())) => Ok(()),
        (false, Err(msg)) => Err(format!(
            "{}: {what}: valid by the schema and the README, but refused: {msg}",
            file.name
        )),
        (true, Ok(())) => Err(format!(
            "{}: {what}: ACCEPTED, but {}",
            file.name,
            if structural_ok {
                format!("the README's rules are broken at {rules:?}")
            } else {
                "the schema refuses it".to_string()
            }
        )),
        (true, Err(msg)) => {
            let fail = |why: &str| Err(format!("{}: {what}: {why}: {msg}", file.name));
            if !msg.starts_with(&format!("{origin}: ")) {
                return fail("the message does not start with the file's name");
            }
            if msg.chars().count() > 1000 {
                return fail(&format!("the message is {} characters long", msg.chars().count()));
            }
            let longest_digits = msg
                .split(|c: char| !c.is_ascii_digit())
                .map(str::len)
                .max()
                .unwrap_or(0);
            if longest_digits > 20 {
                return fail("a number in the message is not written short");
            }
            let named = if structural_ok {
                rules.iter().any(|r| msg.contains(r.as_str()))
            } else {
                let before = &file.doc;
                applied.iter().any(|(p, m)| {
                    structural_needles(before, p, m)
                        .iter()
                        .any(|all| all.iter().all(|n| msg.contains(n.as_str())))
                })
            };
            if named {
                Ok(())
            } else if structural_ok {
                fail(&format!("the message names none of {rules:?}"))
            } else {
                fail("the message does not name the mutated field")
            }
        }
    }
}

/// Every single mutation of every node of every shipped file.
#[test]
fn every_single_mutation_of_the_shipped_specs() {
    let files = shipped();
    let (mut cases, mut refused) = (0usize, 0usize);
    let mut failures = Vec::new();
    for file in &files {
        assert!(file.schema.is_valid(&file.doc), "{} is valid as shipped", file.name);
        assert!(
            violations(file.kind, &file.doc).is_empty(),
            "{}: {:?}",
            file.name,
            violations(file.kind, &file.doc)
        );
        assert_eq!(
            load(file.kind, &text_of(&file.doc).0, &file.name),
            Ok(()),
            "{} loads as shipped",
            file.name
        );
        for p in all_paths(&file.doc) {
            let v = get(&file.doc, &p).unwrap().clone();
            for m in mutations_of(&p, &v) {
                let mut d = file.doc.clone();
                if !apply(&mut d, &p, &m) {
                    continue;
                }
                cases += 1;
                let applied = [(p.clone(), m)];
                match check(file, &d, &applied) {
                    Ok(()) => {
                        let must = !file.schema.is_valid(&d)
                            || !violations(file.kind, &d).is_empty()
                            || matches!(applied[0].1, Mutation::Raw(_));
                        refused += must as usize;
                    }
                    Err(e) => failures.push(e),
                }
            }
        }
    }
    eprintln!(
        "{cases} mutations of {} files, {refused} refused as they must be, {} accepted",
        files.len(),
        cases - refused - failures.len(),
    );
    assert!(
        failures.is_empty(),
        "{} of {cases} mutations failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(cases > 3000 && refused > cases / 2, "{cases} cases, {refused} refused");
}

/// The bugs the sweep found, each pinned down (fixed in `src/spec.rs`,
/// `src/spec/optimise.rs` and `src/optimise/objective.rs`).
#[test]
fn regressions_found_by_the_sweep() {
    let files = shipped();
    let find = |name: &str| files.iter().find(|f| f.name == name).unwrap();
    let set = |file: &Shipped, p: &str, v: Value| {
        let mut d = file.doc.clone();
        *d.pointer_mut(p).unwrap_or_else(|| panic!("{p}")) = v;
        text_of(&d).0
    };
    let proto = find("prototype-mm.json");
    let opt = find("prototype-mm-opt.json");
    let hall = find("hall-m-opt.json");

    // 1. An optional section that is null (the schema allows it) is no
    //    section, as when it is absent; it was refused as "not an object".
    for key in ["workspace", "tension_limits", "wrench_set"] {
        let mut without = proto.doc.clone();
        without.as_object_mut().unwrap().remove(key);
        let a = DesignSpec::from_json(&set(proto, &format!("/{key}"), Value::Null), "n.json").unwrap();
        let b = DesignSpec::from_json(&text_of(&without).0, "n.json").unwrap();
        assert_eq!(a, b, "{key}: null");
    }
    assert_eq!(
        load(Kind::Optimise, &set(opt, "/installation_space", Value::Null), "n.json"),
        Ok(())
    );
    // ... and a required one still is refused by name
    for key in ["workspace", "family", "objective", "constraints", "optimiser"] {
        let e = load(Kind::Optimise, &set(opt, &format!("/{key}"), Value::Null), "n.json").unwrap_err();
        assert!(e.starts_with(&format!("n.json: {key}: ")), "{key}: {e}");
    }

    // 2. A section replaced by a huge array: the message says what was found
    //    instead of repeating it (it was 500 kB long).
    let e = load(
        Kind::Design,
        &set(proto, "/workspace", json!(vec![0.25; 100_000])),
        "h.json",
    )
    .unwrap_err();
    assert_eq!(
        e,
        "h.json: workspace: expected a JSON object {...}, found an array of 100000 values"
    );
    let e = load(
        Kind::Optimise,
        &set(hall, "/family/kind", json!(vec![0.25; 100_000])),
        "h.json",
    )
    .unwrap_err();
    assert!(
        e.starts_with("h.json: family.kind: an array of 100000 values: expected") && e.len() < 200,
        "{e}"
    );

    // 3. Extreme numbers in messages are written short (they were written
    //    out to 309 digits or 324 decimals).
    for (file, kind, p, v, needle) in [
        (
            opt,
            Kind::Optimise,
            "/family/frame_radius/max",
            json!(1e308),
            "family.frame_radius.max: 1e308: expected",
        ),
        (
            opt,
            Kind::Optimise,
            "/family/platform_radius/min",
            json!(5e-324),
            "family.platform_radius: 5e-324 mm: a segment",
        ),
        (
            opt,
            Kind::Optimise,
            "/constraints/min_det_m_sup",
            json!(-1e308),
            "constraints.min_det_m_sup: -1e308: expected",
        ),
        (
            opt,
            Kind::Optimise,
            "/objective/weights/sigma_p",
            json!(-1e308),
            "objective.weights.sigma_p: -1e308: expected",
        ),
        (
            hall,
            Kind::Optimise,
            "/family/pairs/0/azimuth/max",
            json!(5e-324),
            "max = 5e-324: expected min < max",
        ),
        (
            proto,
            Kind::Design,
            "/workspace/box/min/2",
            json!(5e-324),
            "min z = 5e-324 is not below max z = -200",
        ),
    ] {
        let e = load(kind, &set(file, p, v), "x.json").unwrap_err();
        assert!(e.contains(needle), "{p}: {e}");
    }

    // 4. A margin no cable can meet is refused by name (1e308 N overflowed
    //    the penalty: an infinite cost at every design); the bound is the
    //    largest tension limit, 1e9 N, itself accepted.
    let e = load(
        Kind::Optimise,
        &set(opt, "/constraints/min_tension_margin", json!(1e308)),
        "m.json",
    )
    .unwrap_err();
    assert_eq!(
        e,
        "m.json: constraints.min_tension_margin: 1e308 N: expected a margin from 0 to 1e9 N"
    );
    assert_eq!(
        load(
            Kind::Optimise,
            &set(opt, "/constraints/min_tension_margin", json!(1e9)),
            "m.json"
        ),
        Ok(())
    );

    // 5. Any finite weights keep the cost finite (a weight of 1e308
    //    overflowed it; two gave NaN at the initial design): only their
    //    ratio counts, and load() checks the cost at the initial design and
    //    at both corners of the bounds.
    let mut d = opt.doc.clone();
    d["objective"]["weights"] = json!({"sigma_r": 1e308, "sigma_p": 1e308});
    assert_eq!(load(Kind::Optimise, &text_of(&d).0, "w.json"), Ok(()));
    let spec = cspr::optimise::job::parse_spec(&text_of(&d).0, "w.json", None).unwrap();
    let same = cspr::optimise::job::parse_spec(&text_of(&opt.doc).0, "w.json", None).unwrap();
    let (a, b) = (Objective::new(&spec, "w").unwrap(), Objective::new(&same, "w").unwrap());
    for x in [[900.0, 50.0, 10.0], [2500.0, 140.0, -60.0]] {
        assert_eq!(a.cost(&x), b.cost(&x), "equal weights: the same cost at {x:?}");
    }

    // 6. A value nested deeper than serde_json's tree allows, elsewhere in
    //    the file, no longer hides the family's field paths.
    let mut d = hall.doc.clone();
    d["gravity"] = nested(200);
    d["family"]["pairs"] = json!(1e308);
    let e = load(Kind::Optimise, &text_of(&d).0, "d.json").unwrap_err();
    assert!(e.starts_with("d.json: family.pairs: invalid type"), "{e}");
}

/// A points file over the cap of `cspr analyse` is refused naming the field
/// and the count.
#[test]
fn a_points_file_over_the_cap_is_refused() {
    let n = MAX_ANALYSE_POINTS + 1;
    let mut text = String::with_capacity(12 * n);
    text.push_str("{\"points\": [");
    for i in 0..n {
        if i > 0 {
            text.push(',');
        }
        text.push_str("[0,0,-1]");
    }
    text.push_str("]}");
    let e = load(Kind::Points, &text, "big.json").unwrap_err();
    assert!(e.starts_with("big.json: points: ") && e.contains(&n.to_string()), "{e}");
}

fn arb_mutations() -> impl Strategy<Value = (usize, Vec<(prop::sample::Index, prop::sample::Index)>)> {
    (
        0usize..64,
        prop::collection::vec((any::<prop::sample::Index>(), any::<prop::sample::Index>()), 1..=3),
    )
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 600,
        // the closure form cannot locate the crate root for a regressions
        // file; failing inputs are printed (shrunk) instead
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// One to three mutations at once, anywhere: the error names one of the
    /// mutated fields (or a rule's field), or the file is accepted when the
    /// schema and the rules allow it.
    #[test]
    fn combined_mutations_are_refused_by_name_or_accepted((file_pick, picks) in arb_mutations()) {
        thread_local!(static FILES: Vec<Shipped> = shipped());
        FILES.with(|files| {
            let file = &files[file_pick % files.len()];
            let mut d = file.doc.clone();
            let mut applied = Vec::new();
            for (node, which) in &picks {
                let paths = all_paths(&d);
                if paths.is_empty() {
                    break;
                }
                let p = node.get(&paths).clone();
                let v = get(&d, &p).unwrap().clone();
                let ms = mutations_of(&p, &v);
                let m = which.get(&ms).clone();
                if apply(&mut d, &p, &m) {
                    applied.push((p, m));
                }
            }
            prop_assume!(!applied.is_empty());
            let r = check(file, &d, &applied);
            prop_assert!(r.is_ok(), "{}", r.unwrap_err());
            Ok(())
        })?;
    }
}
