//! The build sheet and the accuracy budget (issue 20, items 1 and 2),
//! through the binary, against independent routes:
//!
//! - lengths |a_i - p - b_i| and tensions by solving M tau = [f; 0] (an LU
//!   of the 6 x 6 statics matrix, eq. 1, not the Jacobian the tool uses) at
//!   every point of a fine grid and every load case of the wrench set:
//!   each reported extreme equals the brute-force one, and the reported
//!   point and load case attain it;
//! - the accuracy budget from the sigma_p and sigma_r `cspr analyse`
//!   reports at every grid point;
//! - a singular grid point, bad `accuracy` sections, and the page.

mod common;
use common::{grid_points, manifest, num, read_json, run, text, write_json};

use nalgebra::{Matrix6, Vector3, Vector6};
use serde_json::{json, Value};

type P3 = Vector3<f64>;

fn triple(v: &Value) -> P3 {
    P3::new(num(&v[0], "x"), num(&v[1], "y"), num(&v[2], "z"))
}

/// The exit and attachment points of a design spec.
fn points(spec: &Value) -> ([P3; 6], [P3; 6]) {
    let six = |k: &str| -> [P3; 6] { std::array::from_fn(|i| triple(&spec[k][i])) };
    (six("exit_points"), six("attachment_points"))
}

/// The load cases of a wrench set section: (payload, acceleration, force),
/// every payload end and acceleration sign.
fn loads(spec: &Value) -> Vec<(f64, [f64; 3], P3)> {
    let mass = num(&spec["mass"], "mass");
    let g = spec["gravity"].as_f64().unwrap_or(9.81);
    let w = &spec["wrench_set"];
    let payload: Vec<f64> = if w.is_null() {
        vec![0.0]
    } else {
        w["payload"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let acc = if w.is_null() {
        [0.0; 3]
    } else {
        [0, 1, 2].map(|k| num(&w["acceleration"][k], "acceleration"))
    };
    let mut out = Vec::new();
    for &dm in &payload {
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                for sz in [-1.0, 1.0] {
                    let a = [sx * acc[0], sy * acc[1], sz * acc[2]];
                    out.push((dm, a, P3::new(a[0], a[1], a[2] + g) * (mass + dm)));
                }
            }
        }
    }
    out
}

/// tau from M tau = [f; 0], M's columns [e_i; b_i x e_i] (eq. 1).
fn tensions(a: &[P3; 6], b: &[P3; 6], p: &P3, f: &P3) -> [f64; 6] {
    let mut m = Matrix6::zeros();
    for i in 0..6 {
        let e = (a[i] - p - b[i]).normalize();
        let moment = b[i].cross(&e);
        for k in 0..3 {
            m[(k, i)] = e[k];
            m[(k + 3, i)] = moment[k];
        }
    }
    let tau = m
        .lu()
        .solve(&Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0))
        .expect("a regular pose");
    std::array::from_fn(|i| tau[i])
}

fn close(got: f64, want: f64, what: &str) {
    assert!(
        (got - want).abs() <= 1e-9 * want.abs().max(1.0),
        "{what}: {got} against {want}"
    );
}

/// The grid of a workspace run: its box and counts.
fn grid_of(report: &Value) -> Vec<P3> {
    let g = &report["grid"];
    let arr = |k: &str| [0, 1, 2].map(|i| num(&g[k][i], k));
    let n = [0, 1, 2].map(|i| g["n"][i].as_u64().unwrap() as usize);
    grid_points(arr("min"), arr("max"), n)
}

/// Run `cspr workspace` on `spec` (written into `dir`) over a box.
fn workspace(dir: &std::path::Path, spec: &Value, bx: &str, n: &str) -> (Value, String) {
    let path = write_json(dir, "design.json", spec);
    let o = run(&[
        "workspace",
        path.to_str().unwrap(),
        &format!("--box={bx}"),
        &format!("--n={n}"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    (serde_json::from_slice(&o.stdout).unwrap(), text(&o.stderr))
}

/// Every extreme of the sheet against brute force over the grid and the
/// load cases; the reported point (and load) attains it.
fn check_sheet(spec: &Value, report: &Value) {
    let (a, b) = points(spec);
    let grid = grid_of(report);
    let cases = loads(spec);
    let sheet = &report["build"];
    assert_eq!(sheet["points"], grid.len());
    assert_eq!(
        sheet["tension_points"],
        grid.len(),
        "no point of these grids is singular"
    );
    let length = |i: usize, p: &P3| (a[i] - p - b[i]).norm();
    // tau[point][load][cable]
    let tau: Vec<Vec<[f64; 6]>> = grid
        .iter()
        .map(|p| cases.iter().map(|(_, _, f)| tensions(&a, &b, p, f)).collect())
        .collect();
    let case_of = |load: &Value| {
        cases
            .iter()
            .position(|(dm, acc, _)| {
                (num(&load["payload"], "payload") - dm).abs() < 1e-12
                    && (0..3).all(|k| (num(&load["acceleration"][k], "acceleration") - acc[k]).abs() < 1e-12)
            })
            .unwrap_or_else(|| panic!("no load case {load}"))
    };
    let index_of = |at: &Value| {
        let q = triple(at);
        grid.iter()
            .position(|p| (p - q).norm() < 1e-9 * (1.0 + q.norm()))
            .unwrap_or_else(|| panic!("{at} is no grid point"))
    };
    let fold = |vals: &mut dyn Iterator<Item = f64>| {
        vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
    };
    for i in 0..6 {
        let c = &sheet["cables"][i];
        let what = |k: &str| format!("cable {}: {k}", i + 1);
        assert_eq!(c["cable"], i + 1);
        assert_eq!(c["pair"], i / 2 + 1);
        for k in 0..3 {
            close(num(&c["exit_point"][k], "a"), a[i][k], &what("exit_point"));
            close(num(&c["attachment_point"][k], "b"), b[i][k], &what("attachment_point"));
        }
        let (lo, hi) = fold(&mut grid.iter().map(|p| length(i, p)));
        close(num(&c["length_min"], "length_min"), lo, &what("length_min"));
        close(num(&c["length_max"], "length_max"), hi, &what("length_max"));
        close(num(&c["stroke"], "stroke"), hi - lo, &what("stroke"));
        close(
            length(i, &grid[index_of(&c["length_min_at"])]),
            lo,
            &what("length_min_at"),
        );
        close(
            length(i, &grid[index_of(&c["length_max_at"])]),
            hi,
            &what("length_max_at"),
        );
        let (tlo, thi) = fold(&mut tau.iter().flat_map(|per| per.iter().map(move |t| t[i])));
        close(num(&c["tension_min"], "tension_min"), tlo, &what("tension_min"));
        close(num(&c["tension_max"], "tension_max"), thi, &what("tension_max"));
        for (key, want) in [("tension_min", tlo), ("tension_max", thi)] {
            let at = index_of(&c[format!("{key}_at")]);
            let load = case_of(&c[format!("{key}_load")]);
            close(tau[at][load][i], want, &what(&format!("{key}_at / _load")));
        }
    }
    for k in 0..3 {
        let pr = &sheet["pairs"][k];
        let (i, j) = (2 * k, 2 * k + 1);
        assert_eq!(pr["cables"], json!([i + 1, j + 1]));
        let (lo, hi) = fold(&mut tau.iter().flat_map(|per| per.iter().map(move |t| t[i] + t[j])));
        close(num(&pr["tension_min"], "pair min"), lo, &format!("pair {}: min", k + 1));
        close(num(&pr["tension_max"], "pair max"), hi, &format!("pair {}: max", k + 1));
        let at = index_of(&pr["tension_max_at"]);
        let load = case_of(&pr["tension_max_load"]);
        close(tau[at][load][i] + tau[at][load][j], hi, "pair max at");
    }
}

#[test]
fn the_build_sheet_matches_brute_force_on_a_fine_grid() {
    let dir = tempfile::tempdir().unwrap();
    // a general design with a wrench set (16 load cases) and a midpoint one
    // under gravity alone (one)
    let asym = read_json(&manifest("designs/asymmetric-mm.json"));
    let (report, _) = workspace(dir.path(), &asym, "-500,-300,-1700,500,700,-600", "13,11,9");
    assert_eq!(report["build"]["loads"], 16);
    check_sheet(&asym, &report);
    let mut proto = read_json(&manifest("designs/prototype-mm.json"));
    proto.as_object_mut().unwrap().remove("wrench_set");
    let (report, _) = workspace(dir.path(), &proto, "-250,-250,-1300,250,250,-500", "11,11,9");
    assert_eq!(report["build"]["loads"], 1);
    check_sheet(&proto, &report);
    // with a wrench set whose lowest load slackens cables: a negative
    // minimum is reported as it is, at the point and load where it occurs
    let mut hard = proto.clone();
    hard["wrench_set"] = json!({"payload": [0.0, 1.0], "acceleration": [6.0, 6.0, 2.0]});
    let (report, _) = workspace(dir.path(), &hard, "-250,-250,-1300,250,250,-500", "9,9,7");
    check_sheet(&hard, &report);
    assert!(
        report["build"]["cables"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| num(&c["tension_min"], "min") < 0.0),
        "6 m/s^2 sideways should slacken a cable"
    );
}

#[test]
fn the_accuracy_budget_follows_sigma_p_and_sigma_r_of_analyse() {
    let dir = tempfile::tempdir().unwrap();
    let mut spec = read_json(&manifest("designs/asymmetric-mm.json"));
    for (position, rotation) in [(1.0, 0.002), (1.0, 0.5), (0.01, 0.002)] {
        spec["accuracy"] = json!({"position": position, "rotation": rotation, "actuator_error": 0.1});
        let (report, stderr) = workspace(dir.path(), &spec, "-500,-300,-1700,500,700,-600", "7,6,5");
        let grid = grid_of(&report);
        let pts = write_json(
            dir.path(),
            "points.json",
            &json!({"points": grid.iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>()}),
        );
        let design = dir.path().join("design.json");
        let o = run(&["analyse", design.to_str().unwrap(), "--points", pts.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let analysed: Value = serde_json::from_slice(&o.stdout).unwrap();
        let poses = analysed["poses"].as_array().unwrap();
        let max = |k: &str| {
            poses
                .iter()
                .map(|p| num(&p[k], k))
                .enumerate()
                .fold((0, f64::NEG_INFINITY), |b, (i, v)| if v > b.1 { (i, v) } else { b })
        };
        let (ip, sp) = max("sigma_p");
        let (ir, sr) = max("sigma_r");
        let acc = &report["accuracy"];
        close(num(&acc["sigma_p_max"], "sigma_p_max"), sp, "sigma_p_max");
        close(num(&acc["sigma_r_max"], "sigma_r_max"), sr, "sigma_r_max");
        let want = (position / sp).min(rotation / sr);
        close(
            num(&acc["required_actuator_error"], "required"),
            want,
            "required_actuator_error",
        );
        let (by, at) = if position / sp <= rotation / sr {
            ("position", ip)
        } else {
            ("rotation", ir)
        };
        assert_eq!(acc["required_actuator_error_by"], by, "{position}, {rotation}");
        assert_eq!(acc["required_actuator_error_at"], analysed["poses"][at]["position"]);
        close(
            num(&acc["position_error"], "position_error"),
            0.1 * sp,
            "position_error",
        );
        close(
            num(&acc["rotation_error"], "rotation_error"),
            0.1 * sr,
            "rotation_error",
        );
        // held to the budget, the worst error pattern stays within both
        // bounds: |J_p s| <= sigma_p and |J_r s| <= sigma_r at every point
        assert!(want * sp <= position * (1.0 + 1e-12) && want * sr <= rotation * (1.0 + 1e-12));
        assert_eq!(acc["singular_points"], 0);
        assert!(
            stderr.contains("every actuator must be accurate to") && stderr.contains(&format!("the {by} bound binds")),
            "{stderr}"
        );
    }
}

#[test]
fn a_singular_grid_point_needs_an_impossible_accuracy() {
    let dir = tempfile::tempdir().unwrap();
    let mut spec = read_json(&manifest("designs/prototype-mm.json"));
    spec["accuracy"] = json!({"position": 1.0, "actuator_error": 0.1});
    // z = 0 is the exit plane: every cable horizontal, M_sup singular
    let (report, stderr) = workspace(dir.path(), &spec, "-200,-200,-600,200,200,0", "3,3,4");
    let acc = &report["accuracy"];
    assert!(acc["singular_points"].as_u64().unwrap() > 0, "{acc}");
    assert_eq!(acc["required_actuator_error"], 0.0);
    assert!(acc["sigma_p_max"].is_null() && acc["position_error"].is_null(), "{acc}");
    assert_eq!(num(&acc["sigma_p_max_at"][2], "z"), 0.0);
    assert!(stderr.contains("the design is singular at"), "{stderr}");
    assert!(!stderr.contains("must be accurate"), "{stderr}");
    let b = &report["build"];
    assert!(b["tension_points"].as_u64().unwrap() < b["points"].as_u64().unwrap());
}

#[test]
fn bad_accuracy_sections_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let spec = read_json(&manifest("designs/prototype-mm.json"));
    for (section, field) in [
        (json!({}), "accuracy"),
        (json!({"position": -1.0}), "accuracy.position"),
        (json!({"position": 0.0}), "accuracy.position"),
        (json!({"rotation": 4.0}), "accuracy.rotation"),
        (json!({"actuator_error": -0.1}), "accuracy.actuator_error"),
        (json!({"position": 1.0, "rotaton": 0.1}), "rotaton"),
        (json!([1.0, 0.1]), "accuracy"),
    ] {
        let mut s = spec.clone();
        s["accuracy"] = section.clone();
        let path = write_json(dir.path(), "bad.json", &s);
        let o = run(&[
            "workspace",
            path.to_str().unwrap(),
            "--n=3,3,3",
            "--box=-1,-1,-600,1,1,-500",
        ]);
        assert_eq!(o.status.code(), Some(1), "{section}: {}", text(&o.stderr));
        assert!(text(&o.stderr).contains(field), "{section}: {}", text(&o.stderr));
        assert!(o.stdout.is_empty());
    }
}

#[test]
fn the_optimum_has_a_build_sheet_and_the_page_shows_it() {
    let dir = tempfile::tempdir().unwrap();
    let mut spec = read_json(&manifest("designs/frame-radius-mm-opt.json"));
    spec["accuracy"] = json!({"position": 1.0, "rotation": 0.002});
    let path = write_json(dir.path(), "opt.json", &spec);
    let report = dir.path().join("report.json");
    let o = run(&[
        "optimise",
        path.to_str().unwrap(),
        "--out",
        report.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(
        o.status.code() == Some(0) || o.status.code() == Some(3),
        "{}",
        text(&o.stderr)
    );
    assert!(text(&o.stderr).contains("accuracy: to hold"), "{}", text(&o.stderr));
    let r = read_json(&report);
    // the sheet is the optimum's: its design over the task grid
    let design = &r["design"];
    let grid = common::spec_grid_points(&design["workspace"], None);
    assert_eq!(r["build"]["points"], grid.len());
    let (a, _) = points(design);
    for i in 0..6 {
        for k in 0..3 {
            close(
                num(&r["build"]["cables"][i]["exit_point"][k], "a"),
                a[i][k],
                "exit point",
            );
        }
    }
    assert!(r["accuracy"]["required_actuator_error"].as_f64().unwrap() > 0.0);
    let page = dir.path().join("page.html");
    let o = run(&["html", report.to_str().unwrap(), "--out", page.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.contains("<section id=\"build\">") && html.contains("<section id=\"accuracy\">"));
    // every exit point's coordinates, as the page writes numbers
    for ai in &a {
        let p = format!(
            "({}, {}, {})",
            cspr::export::html::number(ai.x),
            cspr::export::html::number(ai.y),
            cspr::export::html::number(ai.z)
        );
        assert!(html.contains(&p), "no exit point {p}");
    }
    assert!(html.contains("every actuator must be accurate to"));
}
