//! Infeasibility explained (issue 20, items 3 and 4): the specs a new user
//! got "violates min_tension_margin, clarabel_check" for, each through the
//! binary. Before the search a hint names the impossibility; after it,
//! every failing constraint is explained with its worst point, cable, load
//! case and limit, in the report (`failures`, `hints`) and on stderr, and
//! the explanation is checked against the numbers (the named cable's
//! tension at that point and load, from `cspr analyse`-independent statics
//! here: the report's own build sheet of the same design). A design of an
//! implausible size gets the design spec's warning, in optimise, sweep and
//! pareto.

mod common;
use common::{manifest, num, read_json, run, text, write_json};

use serde_json::{json, Value};

/// The default spec, cut short (the explanations, not the optimum, are
/// under test).
fn base() -> Value {
    let mut s = read_json(&manifest("designs/prototype-mm-opt.json"));
    s["optimiser"]["starts"] = json!(1);
    s["optimiser"]["max_iterations"] = json!(60);
    s
}

/// Run `cspr optimise` on `spec`: (exit code, stderr, report).
fn optimise(spec: &Value) -> (Option<i32>, String, Value) {
    let dir = tempfile::tempdir().unwrap();
    let path = write_json(dir.path(), "spec.json", spec);
    let out = dir.path().join("report.json");
    let o = run(&[
        "optimise",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ]);
    let report = read_json(&out);
    (o.status.code(), text(&o.stderr), report)
}

fn kinds(report: &Value) -> Vec<String> {
    report["hints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h["kind"].as_str().unwrap().to_string())
        .collect()
}

fn failure<'a>(report: &'a Value, constraint: &str) -> &'a Value {
    report["failures"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["constraint"] == constraint)
        .unwrap_or_else(|| panic!("no failure of {constraint}: {}", report["failures"]))
}

/// A tension failure names a cable, a point and a load case at which that
/// cable's tension is the value it states, and the value breaks the limit.
fn check_tension_failure(report: &Value, stderr: &str, limit: &str) {
    let f = failure(report, "min_tension_margin");
    let cable = f["cables"][0].as_u64().unwrap() as usize;
    let (value, bound) = (num(&f["value"], "value"), num(&f["limit"], "limit"));
    let limits = &report["design"]["tension_limits"];
    match limit {
        "max" => {
            assert_eq!(bound, num(&limits["max"], "max"));
            assert!(value > bound, "{f}");
            assert!(f["message"].as_str().unwrap().contains(&format!("cable {cable} needs")));
        }
        _ => {
            assert_eq!(bound, num(&limits["min"], "min"));
            assert!(value < bound, "{f}");
            assert!(f["message"]
                .as_str()
                .unwrap()
                .contains(&format!("cable {cable} carries")));
        }
    }
    assert!(f["at"].is_array() && f["load"]["acceleration"].is_array(), "{f}");
    // the stated tension is the cable's own at that point under that load:
    // the build sheet of the same optimum over the same grid brackets it
    let c = &report["build"]["cables"][cable - 1];
    assert!(num(&c["tension_min"], "min") <= value + 1e-9 && value <= num(&c["tension_max"], "max") + 1e-9);
    let extreme = if limit == "max" { "tension_max" } else { "tension_min" };
    assert!(
        (num(&c[extreme], extreme) - value).abs() < 1e-6 * value.abs().max(1.0),
        "the binding tension is the cable's extreme: {} against {value}",
        c[extreme]
    );
    assert!(
        stderr.contains(&format!("  min_tension_margin: cable {cable}")),
        "{stderr}"
    );
}

#[test]
fn a_payload_over_the_maximum_tension_is_explained() {
    let mut s = base();
    s["wrench_set"]["payload"] = json!([0.0, 40.0]);
    let (code, stderr, r) = optimise(&s);
    assert_eq!(code, Some(3), "{stderr}");
    assert!(
        kinds(&r).contains(&"load_over_max_tension".to_string()),
        "{}",
        r["hints"]
    );
    assert!(stderr.contains("hint: the heaviest load case needs"), "{stderr}");
    check_tension_failure(&r, &stderr, "max");
    assert!(failure(&r, "clarabel_check")["message"]
        .as_str()
        .unwrap()
        .contains("Clarabel LP finds a smallest margin"));
}

#[test]
fn a_minimum_tension_the_weight_cannot_supply_is_explained() {
    let mut s = base();
    s["tension_limits"]["min"] = json!(5.0);
    let (code, stderr, r) = optimise(&s);
    assert_eq!(code, Some(3), "{stderr}");
    assert!(
        kinds(&r).contains(&"load_below_min_tension".to_string()),
        "{}",
        r["hints"]
    );
    check_tension_failure(&r, &stderr, "min");
}

#[test]
fn a_task_box_above_the_exit_points_or_a_frame_written_z_down_gets_a_hint() {
    let mut above = base();
    above["workspace"]["box"] = json!({"min": [-250, -250, 500], "max": [250, 250, 1300]});
    // the same room measured with z down: ceiling at z = 3000, box below it
    // in numbers that grow downwards
    let mut z_down = base();
    z_down["family"]["frame_height"] = json!(3000.0);
    z_down["workspace"]["box"] = json!({"min": [-250, -250, 3500], "max": [250, 250, 4300]});
    z_down["installation_space"] = json!({"min": [-2000, -2000, 2900], "max": [2000, 2000, 3100]});
    for s in [above, z_down] {
        let (code, stderr, r) = optimise(&s);
        assert_eq!(code, Some(3), "{stderr}");
        assert_eq!(kinds(&r), ["box_above_exit_points"], "{}", r["hints"]);
        assert!(
            stderr.contains("hint: the task box reaches z =") && stderr.contains("z coordinate negated"),
            "{stderr}"
        );
        check_tension_failure(&r, &stderr, "min");
    }
    // and the default spec has no hint at all
    let (code, stderr, r) = optimise(&base());
    assert!(kinds(&r).is_empty() && !stderr.contains("hint:"), "{stderr}");
    assert!(code == Some(0) || code == Some(3));
}

#[test]
fn an_installation_space_that_blocks_the_frame_names_the_exit_point() {
    let mut s = base();
    s["installation_space"] = json!({"min": [-900, -900, -100], "max": [900, 900, 100]});
    s["family"]["frame_radius"]["min"] = json!(1000.0);
    s["family"]["frame_radius"]["init"] = json!(1200.0);
    let (code, stderr, r) = optimise(&s);
    assert_eq!(code, Some(3), "{stderr}");
    let f = failure(&r, "installation_space");
    let i = f["cables"][0].as_u64().unwrap() as usize;
    // the named exit point is outside by the stated distance, and it is the
    // farthest one
    let a = &r["design"]["exit_points"];
    let outside = |p: &Value| {
        (0..3)
            .map(|k| {
                let x = num(&p[k], "a");
                let (lo, hi) = (
                    num(&s["installation_space"]["min"][k], "min"),
                    num(&s["installation_space"]["max"][k], "max"),
                );
                (lo - x).max(x - hi)
            })
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let d = num(&f["value"], "value");
    assert!((outside(&a[i - 1]) - d).abs() < 1e-9 * d.max(1.0), "{f}");
    for k in 0..6 {
        assert!(outside(&a[k]) <= d + 1e-9);
    }
    assert!(
        stderr.contains(&format!("  installation_space: exit point {i} at")),
        "{stderr}"
    );
}

#[test]
fn cables_that_come_too_close_are_named_with_the_point() {
    let mut s = base();
    s["constraints"]["min_cable_distance"] = json!(400.0);
    let (code, stderr, r) = optimise(&s);
    assert_eq!(code, Some(3), "{stderr}");
    let f = failure(&r, "cable_distance");
    let m = &r["metrics"];
    assert_eq!(f["cables"], m["min_cable_distance_cables"]);
    assert_eq!(f["at"], m["min_cable_distance_at"]);
    assert_eq!(f["value"], m["min_cable_distance"]);
    assert_eq!(f["limit"], 400.0);
    assert!(stderr.contains("  cable_distance: cables"), "{stderr}");
}

#[test]
fn a_design_of_an_implausible_size_is_warned_about() {
    let mut s = base();
    s["unit"] = json!("m");
    let (_, stderr, _) = optimise(&s);
    assert!(
        stderr.contains("the initial design prototype: it is") && stderr.contains("is \"unit\": \"m\" right?"),
        "{stderr}"
    );
    assert!(stderr.contains("the optimum's design prototype"), "{stderr}");
    let (_, stderr, _) = optimise(&base());
    assert!(!stderr.contains("implausible"), "{stderr}");
    // sweeps and fronts of the same family say it too, before their searches
    let dir = tempfile::tempdir().unwrap();
    let path = write_json(dir.path(), "km.json", &s);
    let out = dir.path().join("out.json");
    for args in [
        vec!["sweep", "--param", "frame_radius=800:3000:2"],
        vec!["pareto", "--points", "2"],
    ] {
        let mut a = vec![args[0], path.to_str().unwrap()];
        a.extend(&args[1..]);
        a.extend(["--out", out.to_str().unwrap()]);
        let o = run(&a);
        assert!(
            text(&o.stderr).contains("the initial design prototype: it is"),
            "{}: {}",
            args[0],
            text(&o.stderr)
        );
    }
}
