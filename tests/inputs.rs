//! Input bounds and sanity (issue 9, items 7-10), through the binary:
//! physical bounds on mass, gravity, payload, acceleration and tension
//! limits (a field error, never "internal error" and never a silently
//! changed result); designs singular at every pose refused at load with the
//! reason; `map` without any extent refused; implausible sizes for the unit
//! warned about.

mod common;
use common::{manifest, run};

use std::path::Path;
use std::process::Output;

use serde_json::{json, Value};
use tempfile::TempDir;

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn default_design() -> Value {
    serde_json::from_str(&std::fs::read_to_string(manifest("designs/prototype-mm.json")).unwrap()).unwrap()
}

fn write(dir: &Path, name: &str, v: &Value) -> String {
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string_pretty(v).unwrap()).unwrap();
    p.display().to_string()
}

/// Item 7: every physical input has a stated range; out of it a field
/// error (exit 1) names the field and the value; at its edges every command
/// still gives finite numbers.
#[test]
fn physical_inputs_are_bounded() {
    let dir = TempDir::new().unwrap();
    type Edit = fn(&mut Value);
    let cases: Vec<(Edit, &[&str])> = vec![
        (|d| d["mass"] = json!(1e308), &["mass", "1e308 kg", "1e-6 to 1e6 kg"]),
        (|d| d["mass"] = json!(5e-324), &["mass", "5e-324 kg"]),
        (|d| d["gravity"] = json!(1e-300), &["gravity", "1e-300"]),
        (|d| d["gravity"] = json!(2e3), &["gravity", "2000"]),
        (
            |d| d["wrench_set"]["payload"] = json!([0.0, 1e300]),
            &["wrench_set.payload", "1e300"],
        ),
        (
            |d| d["wrench_set"]["acceleration"] = json!([1.0, 1e300, 1.0]),
            &["wrench_set.acceleration[1]", "1e300"],
        ),
        (
            |d| d["tension_limits"] = json!({"min": 1.0, "max": 1e300}),
            &["tension_limits.max", "1e300"],
        ),
        (
            |d| d["tension_limits"] = json!({"min": 2e9}),
            &["tension_limits.min", "2000000000 N"],
        ),
    ];
    for (edit, needles) in cases {
        let mut d = default_design();
        edit(&mut d);
        let p = write(dir.path(), "d.json", &d);
        for args in [
            vec!["analyse", &p, "--point", "0,0,-900"],
            vec!["workspace", &p, "--n", "5,5,5"],
        ] {
            let o = run(&args);
            let e = stderr(&o);
            assert_eq!(o.status.code(), Some(1), "{needles:?}: {e}");
            assert!(needles.iter().all(|n| e.contains(n)), "{needles:?}: {e}");
            assert!(!e.contains("internal error"), "{e}");
        }
    }
    // at the edges of the ranges everything is finite
    let mut d = default_design();
    d["mass"] = json!(1e6);
    d["gravity"] = json!(1e3);
    d["wrench_set"] = json!({"payload": [0.0, 1e6], "acceleration": [1e4, 1e4, 1e4]});
    d["tension_limits"] = json!({"min": 0.0, "max": 1e9});
    let p = write(dir.path(), "edge.json", &d);
    for args in [
        vec!["analyse", &p, "--point", "0,0,-900"],
        vec!["workspace", &p, "--n", "9,9,9"],
        vec!["workspace", &p, "--n", "5,5,5", "--tension-solver", "clarabel"],
    ] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(!out.contains("NaN") && !out.contains("Infinity"), "{out}");
        let v: Value = serde_json::from_str(&out).unwrap();
        // item 13: `unsolved` counts only points a solver could not solve,
        // and a margin always comes with its place
        if args[0] == "workspace" {
            assert_eq!(v["unsolved"], 0, "{out}");
            assert_eq!(v["min_tension_margin"].is_null(), v["min_tension_margin_at"].is_null());
        }
    }
    // the smallest mass gives the same static workspace as any other (the
    // static workspace does not depend on the mass)
    let count = |mass: f64| {
        let mut d = default_design();
        d["mass"] = json!(mass);
        d.as_object_mut().unwrap().remove("tension_limits");
        d.as_object_mut().unwrap().remove("wrench_set");
        let p = write(dir.path(), "m.json", &d);
        let o = run(&["workspace", &p, "--n", "15,15,9"]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let v: Value = serde_json::from_slice(&o.stdout).unwrap();
        v["in_sew"].as_u64().unwrap()
    };
    assert_eq!(count(1e-6), count(1.2));
}

/// Item 8: a design singular at every pose is refused at load, with the
/// reason: pair exit points collinear (actuation), segment lines concurrent
/// (radial segments) or all parallel (constraint).
#[test]
fn designs_singular_everywhere_are_refused() {
    let dir = TempDir::new().unwrap();
    let ring = |radial: bool, heights: [f64; 3]| {
        let mut a = Vec::new();
        let mut b = Vec::new();
        for (k, height) in heights.iter().enumerate() {
            let th = (90.0 + 120.0 * k as f64).to_radians();
            let (c, s) = (th.cos(), th.sin());
            let u = if radial { [c, s, 0.0] } else { [-s, c, 0.0] };
            let anchor = [1000.0 * c, 1000.0 * s, *height];
            for sign in [1.0, -1.0] {
                let bi = [100.0 * sign * u[0], 100.0 * sign * u[1], 0.0];
                b.push(json!(bi));
                a.push(json!([anchor[0] + bi[0], anchor[1] + bi[1], anchor[2] + bi[2]]));
            }
        }
        json!({"name": "ring", "unit": "mm", "exit_points": a, "attachment_points": b, "mass": 1.0})
    };
    let ok = write(dir.path(), "ok.json", &ring(false, [0.0; 3]));
    assert_eq!(run(&["analyse", &ok, "--point", "0,0,-900"]).status.code(), Some(0));
    let radial = write(dir.path(), "radial.json", &ring(true, [0.0; 3]));
    // radial segments at different heights: their lines are skew, and the
    // design is singular only where the poses say so
    let skew = write(dir.path(), "skew.json", &ring(true, [0.0, 200.0, -150.0]));
    assert_eq!(run(&["analyse", &skew, "--point", "0,0,-900"]).status.code(), Some(0));
    let o = run(&["analyse", &radial, "--point", "0,0,-900"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("attachment_points") && e.contains("constraint-singular everywhere"),
        "{e}"
    );
    // collinear pair exit points: squash the ring onto the x axis
    let mut flat = ring(false, [0.0; 3]);
    for key in ["exit_points"] {
        for p in flat[key].as_array_mut().unwrap() {
            p[1] = json!(0.0);
        }
    }
    for p in flat["attachment_points"].as_array_mut().unwrap() {
        p[1] = json!(0.0);
    }
    let flat = write(dir.path(), "flat.json", &flat);
    let o = run(&["workspace", &flat, "--n", "3,3,3", "--box=-100,-100,-900,100,100,-500"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("exit_points") && e.contains("actuation-singular everywhere"),
        "{e}"
    );
}

/// Item 9: `map` without --box2d and without a workspace section takes the
/// exit points' extent, and refuses one of zero width.
#[test]
fn map_refuses_a_zero_width_default_slice() {
    let dir = TempDir::new().unwrap();
    // every exit point in the plane x = 0: pair exit points (0, 1000, 0),
    // (0, -500, 800), (0, -500, -800) with segments along y, z and y + z
    // (neither collinear nor concurrent: a valid design)
    let anchors = [[0.0, 1000.0, 0.0], [0.0, -500.0, 800.0], [0.0, -500.0, -800.0]];
    let halves = [[0.0, 50.0, 0.0], [0.0, 0.0, 50.0], [0.0, 35.355, 35.355]];
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for k in 0..3 {
        for sign in [1.0, -1.0] {
            let bi: Vec<f64> = halves[k].iter().map(|h| sign * h).collect();
            a.push(json!([
                anchors[k][0] + bi[0],
                anchors[k][1] + bi[1],
                anchors[k][2] + bi[2]
            ]));
            b.push(json!(bi));
        }
    }
    let d = json!({"name": "thin", "unit": "mm", "exit_points": a, "attachment_points": b, "mass": 1.0});
    let p = write(dir.path(), "thin.json", &d);
    assert_eq!(run(&["analyse", &p, "--point", "300,0,-900"]).status.code(), Some(0));
    let o = run(&["map", &p, "--z", "-900", "--n", "10,10"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("no width in x") && e.contains("--box2d"), "{e}");
    let o = run(&["map", &p, "--z", "-900", "--n", "10,10", "--box2d=-100,-100,100,100"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let mut wide = default_design();
    wide.as_object_mut().unwrap().remove("workspace");
    let p = write(dir.path(), "wide.json", &wide);
    assert_eq!(run(&["map", &p, "--z", "-900", "--n", "10,10"]).status.code(), Some(0));
}

/// Item 10: a design whose size is implausible for its unit (a 2.4 mm
/// robot: metres written as millimetres; a 2 km one in metres) gets a
/// warning, and still runs.
#[test]
fn implausible_sizes_for_the_unit_are_warned_about() {
    let dir = TempDir::new().unwrap();
    let scaled = |factor: f64, unit: &str| {
        let mut d = default_design();
        d["unit"] = json!(unit);
        for key in ["exit_points", "attachment_points"] {
            for p in d[key].as_array_mut().unwrap() {
                for x in p.as_array_mut().unwrap() {
                    *x = json!(x.as_f64().unwrap() * factor);
                }
            }
        }
        d.as_object_mut().unwrap().remove("workspace");
        d
    };
    for (name, factor, unit, point) in [
        ("tiny.json", 1e-3, "mm", "0,0,-0.9"),
        ("huge.json", 1.0, "m", "0,0,-900"),
        ("fine.json", 1.0, "mm", "0,0,-900"),
    ] {
        let p = write(dir.path(), name, &scaled(factor, unit));
        let o = run(&["analyse", &p, "--point", point]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let warned = stderr(&o).contains("implausible for a cable robot");
        assert_eq!(warned, name != "fine.json", "{name}: {}", stderr(&o));
    }
}
