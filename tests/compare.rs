//! `cspr compare` (issue 20, item 7) through the binary: every row's value
//! is the one in its report (looked up independently by its path), each
//! difference is that value minus the first report's, `differs` and
//! `differing` count them, the HTML page has a row per value, a report
//! compared with itself differs nowhere, and reports that cannot be
//! compared are refused naming why.

mod common;
use common::{manifest, read_json, run, text, write_json};

use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// A short optimisation of the default spec with `weights`, its report.
fn report(dir: &Path, name: &str, sigma_p_weight: f64) -> PathBuf {
    let mut s = read_json(&manifest("designs/prototype-mm-opt.json"));
    s["optimiser"]["starts"] = json!(1);
    s["optimiser"]["max_iterations"] = json!(60);
    s["objective"]["weights"]["sigma_p"] = json!(sigma_p_weight);
    s["accuracy"] = json!({"position": 1.0, "rotation": 0.002, "actuator_error": 0.05});
    let spec = write_json(dir, &format!("{name}-spec.json"), &s);
    let out = dir.join(format!("{name}.json"));
    let o = run(&[
        "optimise",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", text(&o.stderr));
    out
}

/// The value at a compare row's path inside a report, found from the
/// report's own JSON: `a.b[2].c` under the section's place in the report.
fn lookup(r: &Value, section: &str, key: &str) -> Value {
    let root = match section {
        "summary" => match key {
            "feasible" | "converged" | "evaluations" => return r[key].clone(),
            k => return r["objective"]["optimum"][k].clone(),
        },
        s => &r[s],
    };
    let mut v = root;
    for part in key.split('.') {
        let (name, indices) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        v = &v[name];
        for idx in indices.split(['[', ']']).filter(|s| !s.is_empty()) {
            v = &v[idx.parse::<usize>().unwrap()];
        }
    }
    v.clone()
}

fn compare(args: &[&str]) -> (Option<i32>, String, Option<Value>) {
    let mut all = vec!["compare"];
    all.extend_from_slice(args);
    let o = run(&all);
    let v = serde_json::from_slice(&o.stdout).ok();
    (o.status.code(), text(&o.stderr), v)
}

#[test]
fn rows_are_the_reports_values_and_their_differences() {
    let dir = tempfile::tempdir().unwrap();
    let a = report(dir.path(), "a", 1.0);
    let b = report(dir.path(), "b", 3.0);
    let page = dir.path().join("c.html");
    let (code, stderr, c) = compare(&[
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--html",
        page.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let c = c.unwrap();
    let schema = jsonschema::validator_for(&read_json(&manifest("schemas/compare-report.schema.json"))).unwrap();
    assert!(schema.is_valid(&c), "{:?}", schema.iter_errors(&c).next());
    let (ra, rb) = (read_json(&a), read_json(&b));
    let rows = c["rows"].as_array().unwrap();
    let mut differing = 0;
    let mut sections = std::collections::BTreeSet::new();
    for row in rows {
        let (section, key) = (row["section"].as_str().unwrap(), row["key"].as_str().unwrap());
        sections.insert(section.to_string());
        let values = row["values"].as_array().unwrap();
        let (va, vb) = (lookup(&ra, section, key), lookup(&rb, section, key));
        assert_eq!(values[0], va, "{section}.{key}");
        assert_eq!(values[1], vb, "{section}.{key}");
        let d = &row["difference"];
        assert!(d[0].is_null(), "{section}.{key}");
        match (va.as_f64(), vb.as_f64()) {
            (Some(x), Some(y)) => assert_eq!(d[1].as_f64(), Some(y - x), "{section}.{key}"),
            _ => assert!(d[1].is_null(), "{section}.{key}"),
        }
        assert_eq!(row["differs"], json!(va != vb), "{section}.{key}");
        differing += usize::from(va != vb);
    }
    assert_eq!(c["differing"], json!(differing));
    assert!(differing > 0, "the two weights gave the same design");
    for s in [
        "summary",
        "parameters",
        "metrics",
        "constraints",
        "build",
        "accuracy",
        "design",
    ] {
        assert!(sections.contains(s), "no {s} rows");
    }
    // every parameter, build-sheet cable and accuracy key is there
    for p in ra["parameters"].as_object().unwrap().keys() {
        assert!(
            rows.iter()
                .any(|r| r["section"] == "parameters" && r["key"] == p.as_str()),
            "{p}"
        );
    }
    for k in 0..6 {
        let key = format!("cables[{k}].stroke");
        let row = rows
            .iter()
            .find(|r| r["section"] == "build" && r["key"] == key.as_str())
            .unwrap();
        assert_eq!(row["unit"], "mm");
    }
    let req = rows
        .iter()
        .find(|r| r["section"] == "accuracy" && r["key"] == "required_actuator_error")
        .unwrap();
    assert_eq!(req["unit"], "mm");
    assert!(
        stderr.contains(&format!("{differing} of {} values differ", rows.len())),
        "{stderr}"
    );
    // the page: a marked row per differing value, a row per value
    let html = std::fs::read_to_string(&page).unwrap();
    assert_eq!(html.matches("<tr class=\"d\">").count(), differing);
    let header_rows = 1 + 2 + 7; // the reports table (header + 2), a header per section
    assert_eq!(html.matches("<tr").count(), rows.len() + header_rows);
}

#[test]
fn a_report_compared_with_itself_differs_nowhere() {
    let dir = tempfile::tempdir().unwrap();
    let a = report(dir.path(), "a", 1.0);
    let (code, stderr, c) = compare(&[a.to_str().unwrap(), a.to_str().unwrap(), a.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{stderr}");
    let c = c.unwrap();
    assert_eq!(c["differing"], 0);
    assert_eq!(c["reports"].as_array().unwrap().len(), 3);
    for row in c["rows"].as_array().unwrap() {
        assert_eq!(row["values"].as_array().unwrap().len(), 3);
        for d in row["difference"].as_array().unwrap().iter().skip(1) {
            assert!(d.is_null() || d.as_f64() == Some(0.0), "{row}");
        }
    }
}

#[test]
fn reports_that_cannot_be_compared_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let a = report(dir.path(), "a", 1.0);
    let a = a.to_str().unwrap();
    // one report
    let (code, stderr, _) = compare(&[a]);
    assert_eq!(code, Some(2), "{stderr}");
    // a report in another unit
    let mut m = read_json(Path::new(a));
    m["unit"] = json!("m");
    m["design"]["unit"] = json!("m");
    m["initial_design"]["unit"] = json!("m");
    let m = write_json(dir.path(), "m.json", &m);
    let (code, stderr, _) = compare(&[a, m.to_str().unwrap()]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("its unit is m") && stderr.contains("one design unit"),
        "{stderr}"
    );
    // a design spec is not a report
    let spec = manifest("designs/prototype-mm.json");
    let (code, stderr, _) = compare(&[a, spec.to_str().unwrap()]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("found a design spec"), "{stderr}");
}
