//! The key reference in docs/reference/ is the JSON Schemas in schemas/
//! (issue 20, item 10): every key of every spec and report, with its type
//! and its meaning (the doc comment of its Rust field), one table per
//! schema, generated here from the committed schemas and compared with the
//! committed pages. tests/optimise.rs checks that the schemas are the
//! types'; so a key added, renamed or re-documented in the code fails one
//! of the two until both are regenerated (`make schemas reference`).
//! `CSPR_WRITE_REFERENCE=1` writes the pages instead of comparing.

use serde_json::{Map, Value};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// One documented key.
struct Row {
    path: String,
    ty: String,
    meaning: String,
}

fn def<'a>(defs: &'a Map<String, Value>, node: &Value) -> Option<(&'a str, &'a Value)> {
    let r = node.get("$ref")?.as_str()?;
    let name = r.strip_prefix("#/$defs/")?;
    defs.get_key_value(name).map(|(k, v)| (k.as_str(), v))
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ").replace('|', "\\|")
}

/// The type of a schema node, in a few words.
fn ty(node: &Value, defs: &Map<String, Value>, depth: usize) -> String {
    if depth > 8 {
        return "object".into();
    }
    if let Some((_, d)) = def(defs, node) {
        return ty(d, defs, depth + 1);
    }
    if let Some(c) = node.get("const") {
        return c.to_string();
    }
    if let Some(e) = node.get("enum").and_then(Value::as_array) {
        return e.iter().map(Value::to_string).collect::<Vec<_>>().join(" \\| ");
    }
    for key in ["anyOf", "oneOf"] {
        if let Some(vs) = node.get(key).and_then(Value::as_array) {
            let mut parts: Vec<String> = Vec::new();
            for v in vs {
                let t = ty(v, defs, depth + 1);
                if !parts.contains(&t) {
                    parts.push(t);
                }
            }
            return parts.join(" \\| ");
        }
    }
    if let Some(items) = node.get("items") {
        return format!("array of {}", ty(items, defs, depth + 1));
    }
    match node.get("type") {
        Some(Value::String(t)) if t == "object" => match node.get("additionalProperties") {
            Some(ap @ Value::Object(_)) if node.get("properties").is_none() => {
                format!("map of {}", ty(ap, defs, depth + 1))
            }
            _ => "object".into(),
        },
        Some(Value::String(t)) => t.clone(),
        Some(Value::Array(ts)) => ts.iter().filter_map(Value::as_str).collect::<Vec<_>>().join(" \\| "),
        _ => "any".into(),
    }
}

/// The schemas whose keys lie under a node: itself, its reference, the
/// variants of an option or a union, its array items.
fn bearers<'a>(
    node: &'a Value,
    defs: &'a Map<String, Value>,
    stack: &mut Vec<String>,
    out: &mut Vec<(&'a Value, Option<String>)>,
    variant: Option<String>,
) {
    if let Some((name, d)) = def(defs, node) {
        if stack.iter().any(|s| s == name) {
            return;
        }
        stack.push(name.to_string());
        bearers(d, defs, stack, out, variant);
        stack.pop();
        return;
    }
    if node.get("properties").is_some() {
        out.push((node, variant.clone()));
    }
    for key in ["anyOf", "oneOf", "allOf"] {
        if let Some(vs) = node.get(key).and_then(Value::as_array) {
            for v in vs {
                // a tagged variant: its `kind` names it
                let tag = v
                    .get("properties")
                    .and_then(|p| p.get("kind"))
                    .and_then(|k| k.get("const"))
                    .and_then(Value::as_str)
                    .map(|k| format!("kind {k}"));
                bearers(v, defs, stack, out, tag.or(variant.clone()));
            }
        }
    }
    if let Some(items) = node.get("items") {
        bearers(items, defs, stack, out, variant);
    }
}

fn walk(node: &Value, defs: &Map<String, Value>, path: &str, stack: &mut Vec<String>, rows: &mut Vec<Row>) {
    let mut found = Vec::new();
    bearers(node, defs, stack, &mut found, None);
    for (schema, variant) in found {
        let array = schema.get("properties").is_some() && node_is_array(node, defs);
        let Some(props) = schema.get("properties").and_then(Value::as_object) else {
            continue;
        };
        for (key, child) in props {
            let p = match (path.is_empty(), array) {
                (true, _) => key.clone(),
                (false, true) => format!("{path}[].{key}"),
                (false, false) => format!("{path}.{key}"),
            };
            let meaning = child
                .get("description")
                .and_then(Value::as_str)
                .or_else(|| {
                    def(defs, child)
                        .and_then(|(_, d)| d.get("description"))
                        .and_then(Value::as_str)
                })
                .unwrap_or("");
            let meaning = match &variant {
                Some(v) => format!("({v}) {}", one_line(meaning)),
                None => one_line(meaning),
            };
            rows.push(Row {
                path: p.clone(),
                ty: ty(child, defs, 0),
                meaning,
            });
            if let Some((name, _)) = def(defs, child) {
                if stack.iter().any(|s| s == name) {
                    continue;
                }
            }
            walk(child, defs, &p, stack, rows);
        }
    }
}

/// Whether a node is an array (directly, by reference or as an option).
fn node_is_array(node: &Value, defs: &Map<String, Value>) -> bool {
    if let Some((_, d)) = def(defs, node) {
        return node_is_array(d, defs);
    }
    if node.get("items").is_some() {
        return true;
    }
    node.get("anyOf")
        .and_then(Value::as_array)
        .is_some_and(|vs| vs.iter().any(|v| node_is_array(v, defs)))
}

fn page(title: &str, intro: &str, files: &[&str]) -> String {
    let mut out = format!("# {title}\n\n{intro}\n");
    for f in files {
        let schema: Value =
            serde_json::from_str(&std::fs::read_to_string(root().join("schemas").join(f)).unwrap()).unwrap();
        let defs = schema
            .get("$defs")
            .and_then(Value::as_object)
            .cloned()
            .unwrap_or_default();
        let mut rows = Vec::new();
        walk(&schema, &defs, "", &mut Vec::new(), &mut rows);
        let name = f.trim_end_matches(".schema.json");
        out.push_str(&format!(
            "\n## {name}\n\n[`schemas/{f}`](../../schemas/{f}): {}\n\n| key | type | meaning |\n|---|---|---|\n",
            one_line(schema.get("description").and_then(Value::as_str).unwrap_or(""))
        ));
        let undocumented: Vec<&str> = rows
            .iter()
            .filter(|r| r.meaning.is_empty())
            .map(|r| r.path.as_str())
            .collect();
        assert!(
            undocumented.is_empty(),
            "{f}: keys without a doc comment: {undocumented:?}"
        );
        for r in rows {
            out.push_str(&format!("| `{}` | {} | {} |\n", r.path, r.ty, r.meaning));
        }
    }
    out
}

fn schema_files(reports: bool) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(root().join("schemas"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".schema.json") && n.contains("-report") == reports)
        .collect();
    v.sort();
    v
}

fn check(rel: &str, text: &str) {
    let path: &Path = &root().join(rel);
    if std::env::var_os("CSPR_WRITE_REFERENCE").is_some() {
        std::fs::write(path, text).unwrap();
        return;
    }
    let committed = std::fs::read_to_string(path).unwrap_or_default();
    if committed != text {
        let line = committed
            .lines()
            .zip(text.lines())
            .position(|(a, b)| a != b)
            .map_or(committed.lines().count().min(text.lines().count()), |i| i);
        panic!(
            "{rel} is not the schemas' reference (first difference at line {}: committed {:?}, schemas {:?}): run `make reference`",
            line + 1,
            committed.lines().nth(line),
            text.lines().nth(line)
        );
    }
}

#[test]
fn the_key_reference_is_the_schemas() {
    let specs = schema_files(false);
    let reports = schema_files(true);
    assert!(specs.len() >= 3 && reports.len() >= 12, "{specs:?} {reports:?}");
    let s: Vec<&str> = specs.iter().map(String::as_str).collect();
    let r: Vec<&str> = reports.iter().map(String::as_str).collect();
    check(
        "docs/reference/specs.md",
        &page(
            "Reference: spec keys",
            "Every key of the inputs cspr reads (design spec, points file, optimisation spec), generated from the \
             JSON Schemas in `schemas/` by `tests/reference.rs` (which fails when they differ). `a.b` is key `b` \
             inside `a`; `a[].b` is key `b` of each element of the list `a`; `(kind free)` marks a key of one variant. \
             Units are in the meaning; lengths are in the spec's `unit`. The guide explains how to use them: \
             [docs/guide/](../guide/).",
            &s,
        ),
    );
    check(
        "docs/reference/reports.md",
        &page(
            "Reference: report keys",
            "Every key of every JSON report cspr writes, generated from the JSON Schemas in `schemas/` by \
             `tests/reference.rs` (which fails when they differ). `a.b` is key `b` inside `a`; `a[].b` is key `b` \
             of each element of the list `a`. Units are in the meaning and in each report's `units`; lengths are \
             in the design's `unit`.",
            &r,
        ),
    );
    // every key of a sample of each is in the page: the walk reaches the leaves
    let specs_md = std::fs::read_to_string(root().join("docs/reference/specs.md")).unwrap_or_default();
    for key in [
        "`family.pairs[].half_length`",
        "`constraints.min_cable_distance`",
        "`accuracy.actuator_error`",
        "`family.frame_radius.init`",
    ] {
        assert!(
            specs_md.contains(key) || std::env::var_os("CSPR_WRITE_REFERENCE").is_some(),
            "{key}"
        );
    }
    let reports_md = std::fs::read_to_string(root().join("docs/reference/reports.md")).unwrap_or_default();
    for key in [
        "`build.cables[].tension_max_load.acceleration`",
        "`accuracy.required_actuator_error_at`",
        "`metrics.sigma_p.p95`",
        "`rows[].difference`",
        "`objective.margin_backoff_n`",
    ] {
        assert!(
            reports_md.contains(key) || std::env::var_os("CSPR_WRITE_REFERENCE").is_some(),
            "{key}"
        );
    }
}
