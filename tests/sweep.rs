//! End-to-end tests of `cspr sweep` through the binary: its values against
//! `cspr workspace` run on design specs written here from the family's
//! definition (not from the library's family code), the law sigma_r ~ 1/r
//! of a platform-radius sweep, the order of a 2-D sweep, determinism over
//! thread counts, every rejection of `--param` and `--plot`, and the plot
//! files.

mod common;
use common::{manifest, read_json, run, show, text, write_json};

use std::path::{Path, PathBuf};

use serde_json::{json, Value};
use tempfile::TempDir;

/// Relative tolerance between the objective's task evaluator and the
/// workspace summary (two code paths over the same kernel formulas).
const REL: f64 = 1e-9;

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= REL * a.abs().max(b.abs()).max(1e-300),
        "{what}: {a} vs {b}"
    );
}

fn f(v: &Value, what: &str) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{what}: not a number: {v}"))
}

/// Run `cspr sweep SPEC --param ... --out DIR/NAME.json [extra]`, require
/// exit code 0, return the report.
fn sweep_ok(dir: &Path, spec: &Path, params: &[&str], name: &str, extra: &[&str]) -> Value {
    let out = dir.join(format!("{name}.json"));
    let mut args: Vec<String> = vec!["sweep".into(), spec.display().to_string()];
    for p in params {
        args.push("--param".into());
        args.push(p.to_string());
    }
    args.extend(["--out".into(), out.display().to_string()]);
    args.extend(extra.iter().map(|s| s.to_string()));
    let o = run(&args);
    assert_eq!(o.status.code(), Some(0), "cspr {}: {}", show(&args), text(&o.stderr));
    read_json(&out)
}

/// The symmetric family's points, written out from the issue's definition
/// (independently of the library's family code): A*_k at theta_k =
/// rotation + 120 k on the circle of radius R at z = h, u_k = cos(s) t_k +
/// sin(s) n_k, b = +-r u_k, a_i = A*_k + b_i.
fn symmetric_points(radius: f64, height: f64, rotation: f64, r: f64, angle: f64) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let s = angle.to_radians();
    for k in 0..3 {
        let th = (rotation + 120.0 * k as f64).to_radians();
        let (t, n) = ([-th.sin(), th.cos(), 0.0], [th.cos(), th.sin(), 0.0]);
        let u: Vec<f64> = (0..3).map(|i| s.cos() * t[i] + s.sin() * n[i]).collect();
        let anchor = [radius * th.cos(), radius * th.sin(), height];
        for sign in [1.0, -1.0] {
            let bi = [sign * r * u[0], sign * r * u[1], sign * r * u[2]];
            b.push(bi);
            a.push([anchor[0] + bi[0], anchor[1] + bi[1], anchor[2] + bi[2]]);
        }
    }
    (a, b)
}

/// A design spec with an optimisation spec's sections and the symmetric
/// family's points at the given parameters.
fn design_spec(opt: &Value, p: [f64; 5]) -> Value {
    let (a, b) = symmetric_points(p[0], p[1], p[2], p[3], p[4]);
    let mut d = json!({"exit_points": a, "attachment_points": b});
    for k in [
        "name",
        "unit",
        "mass",
        "gravity",
        "workspace",
        "tension_limits",
        "wrench_set",
    ] {
        if let Some(v) = opt.get(k) {
            d[k] = v.clone();
        }
    }
    d
}

/// `cspr workspace` on a design spec.
fn workspace(dir: &Path, spec: &Value, name: &str) -> Value {
    let path = write_json(dir, &format!("{name}.design.json"), spec);
    let out = dir.join(format!("{name}.workspace.json"));
    let o = run(&[
        "workspace".as_ref(),
        path.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(0), "workspace {name}: {}", text(&o.stderr));
    read_json(&out)
}

/// One sweep point against `cspr workspace` on its design: the mean
/// indices (every grid point is in the SEW here, so the objective's
/// all-points mean is the workspace's SEW mean), the tension margin, both
/// clearances, the singular and SEW counts.
fn check_against_workspace(point: &Value, ws: &Value, what: &str) {
    let points = f(&ws["points"], "points");
    assert_eq!(
        f(&ws["in_sew"], "in_sew"),
        points,
        "{what}: pick a design with the whole grid in the SEW"
    );
    assert_eq!(f(&point["in_sew"], "in_sew"), points, "{what}");
    let singular = f(&ws["singular"]["actuation"], "a") + f(&ws["singular"]["constraint"], "c");
    assert_eq!(f(&point["singular"], "singular"), singular, "{what}");
    close(
        f(&point["sigma_r"], "sigma_r"),
        f(&ws["sigma_r"]["mean"], "ws sigma_r"),
        &format!("{what} sigma_r"),
    );
    close(
        f(&point["sigma_p"], "sigma_p"),
        f(&ws["sigma_p"]["mean"], "ws sigma_p"),
        &format!("{what} sigma_p"),
    );
    for (k, w) in [
        ("min_tension_margin", "min_tension_margin"),
        ("min_det_m_sup", "min_det_m_sup"),
        ("min_pi_a_ratio", "min_pi_a_ratio"),
    ] {
        close(f(&point[k], k), f(&ws[w], w), &format!("{what} {k}"));
    }
}

fn shipped() -> (PathBuf, Value) {
    let p = manifest("designs/prototype-mm-opt.json");
    let v = read_json(&p);
    (p, v)
}

/// A 1-D sweep of the frame radius of the shipped prototype spec: three of
/// its designs (some feasible, one not) give `cspr workspace` the same
/// indices, margins and clearances; the feasibility follows the spec's
/// bounds on those independent numbers.
#[test]
fn sweep_values_match_cspr_workspace() {
    let dir = TempDir::new().unwrap();
    let (spec, opt) = shipped();
    let r = sweep_ok(dir.path(), &spec, &["frame_radius=1500:2100:7"], "radius", &[]);
    assert_eq!(r["axes"][0]["name"], "frame_radius");
    assert_eq!(r["axes"][0]["unit"], "mm");
    let pts = r["points"].as_array().unwrap();
    assert_eq!(pts.len(), 7);
    let bound = f(&opt["constraints"]["min_tension_margin"], "bound");
    let mut seen = (false, false);
    for i in [0, 3, 6] {
        let radius = f(&r["axes"][0]["values"][i], "value");
        assert_eq!(f(&pts[i]["parameters"]["frame_radius"], "p"), radius);
        let ws = workspace(
            dir.path(),
            &design_spec(&opt, [radius, 0.0, 90.0, 80.0, 30.0]),
            &format!("r{i}"),
        );
        check_against_workspace(&pts[i], &ws, &format!("R = {radius}"));
        // the feasibility from the independent numbers: margin bound, and
        // the exit points inside the installation space (|x|, |y| <= 2000)
        let margin_ok = f(&ws["min_tension_margin"], "m") >= bound;
        let room_ok = radius + 80.0 <= 2000.0;
        assert_eq!(pts[i]["feasible"], margin_ok && room_ok, "R = {radius}: {}", pts[i]);
        if !margin_ok {
            assert!(pts[i]["failing"]
                .as_array()
                .unwrap()
                .contains(&json!("min_tension_margin")));
        }
        if !room_ok {
            assert!(pts[i]["failing"]
                .as_array()
                .unwrap()
                .contains(&json!("installation_space")));
        }
        seen = (
            seen.0 || pts[i]["feasible"] == true,
            seen.1 || pts[i]["feasible"] == false,
        );
    }
    assert!(
        seen.0 && seen.1,
        "expected feasible and infeasible designs among those checked"
    );
    assert_eq!(
        f(&r["feasible_points"], "n") as usize,
        pts.iter().filter(|p| p["feasible"] == true).count()
    );
    // the initial design is J = 1 by the scales
    assert_eq!(f(&r["initial"]["objective"], "J"), 1.0);
}

/// A 2-D sweep over a free and a fixed parameter (the frame height, fixed
/// at 0 in the spec): the first axis varies fastest, and a corner design
/// agrees with `cspr workspace` on its independently written spec.
#[test]
fn two_dimensional_sweep_order_and_values() {
    let dir = TempDir::new().unwrap();
    let (spec, opt) = shipped();
    let r = sweep_ok(
        dir.path(),
        &spec,
        &["segment_angle=-20:40:3", "frame_height=-100:100:2"],
        "map",
        &[],
    );
    let pts = r["points"].as_array().unwrap();
    assert_eq!(pts.len(), 6);
    assert_eq!(r["axes"][1]["free"], false);
    assert_eq!(r["axes"][1]["bounds"], Value::Null);
    assert_eq!(r["axes"][0]["unit"], "deg");
    for (i, (s, h)) in [(-20.0, -100.0), (10.0, -100.0), (40.0, -100.0), (-20.0, 100.0)]
        .iter()
        .enumerate()
    {
        assert_eq!(f(&pts[i]["parameters"]["segment_angle"], "s"), *s, "{i}");
        assert_eq!(f(&pts[i]["parameters"]["frame_height"], "h"), *h, "{i}");
        assert_eq!(
            pts[i]["outside_bounds"],
            json!([]),
            "a fixed parameter has no bounds to leave"
        );
    }
    let ws = workspace(
        dir.path(),
        &design_spec(&opt, [1200.0, 100.0, 90.0, 80.0, 40.0]),
        "corner",
    );
    check_against_workspace(&pts[5], &ws, "segment 40 deg, height 100 mm");
}

/// sigma_r scales as 1/r and sigma_p does not depend on r for a midpoint
/// design with A* fixed: along a platform-radius sweep sigma_r x r is
/// constant, the sigma_r ratio is exactly r0 / r, sigma_p does not move, and
/// the values outside the spec's bounds [40, 150] are flagged, not refused.
#[test]
fn platform_radius_sweep_follows_one_over_r() {
    let dir = TempDir::new().unwrap();
    let spec = write_json(
        dir.path(),
        "radius.spec.json",
        &json!({
            "name": "radius", "unit": "mm", "mass": 1.0,
            "family": {"kind": "symmetric", "frame_radius": 1200.0,
                       "platform_radius": {"min": 40, "max": 150, "init": 60}, "segment_angle": 30.0},
            "workspace": {"box": {"min": [-150, -150, -1400], "max": [150, 150, -600]}, "points_per_axis": [7, 7, 9]}
        }),
    );
    let r = sweep_ok(dir.path(), &spec, &["platform_radius=20:200:10"], "law", &[]);
    let pts = r["points"].as_array().unwrap();
    let first = f(&pts[0]["sigma_r"], "s") * 20.0;
    let sigma_p = f(&pts[0]["sigma_p"], "p");
    for p in pts {
        let radius = f(&p["parameters"]["platform_radius"], "r");
        let sr = f(&p["sigma_r"], "sigma_r");
        assert!(
            (sr * radius - first).abs() < 1e-12 * first,
            "r = {radius}: {}",
            sr * radius
        );
        assert!(
            (f(&p["sigma_r_ratio"], "ratio") - 60.0 / radius).abs() < 1e-12,
            "r = {radius}"
        );
        assert!(
            (f(&p["sigma_p"], "p") - sigma_p).abs() < 1e-12 * sigma_p,
            "r = {radius}"
        );
        let outside = !(40.0..=150.0).contains(&radius);
        let flagged = p["outside_bounds"] == json!(["platform_radius"]);
        assert_eq!(flagged, outside, "r = {radius}: {}", p["outside_bounds"]);
    }
    // J falls monotonically with r: the best feasible design is the largest
    assert_eq!(f(&r["best"]["index"], "best"), 9.0);
}

/// The same sweep on 1 and on 2 threads: byte-identical report and maps.
#[test]
fn sweep_is_deterministic_over_threads() {
    let dir = TempDir::new().unwrap();
    let (spec, _) = shipped();
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let plots = dir.path().join(format!("maps{threads}"));
        sweep_ok(
            dir.path(),
            &spec,
            &["frame_radius=1500:2100:9", "segment_angle=-60:60:7"],
            &format!("t{threads}"),
            &["--threads", threads, "--plot", plots.to_str().unwrap()],
        );
        let mut files = vec![std::fs::read(dir.path().join(format!("t{threads}.json"))).unwrap()];
        for name in ["objective.png", "sigma_r.png", "sigma_p.png", "min_tension_margin.png"] {
            let bytes = std::fs::read(plots.join(name)).unwrap();
            assert!(bytes.starts_with(b"\x89PNG"), "{name}");
            files.push(bytes);
        }
        outputs.push(files);
    }
    assert!(outputs[0] == outputs[1], "1 and 2 threads differ");
    // the report validates against its published schema
    let report: Value = serde_json::from_slice(&outputs[0][0]).unwrap();
    let schema = jsonschema::validator_for(&read_json(&manifest("schemas/sweep-report.schema.json"))).unwrap();
    let errors: Vec<String> = schema.iter_errors(&report).map(|e| e.to_string()).collect();
    assert!(errors.is_empty(), "{errors:?}");
}

/// The first failing constraint of every infeasible design, each once, in
/// the order of the report's `failing` lists (independently of the figure
/// code).
fn first_failing_of(r: &Value) -> Vec<String> {
    let order = [
        "non_singular",
        "min_det_m_sup",
        "min_pi_a_ratio",
        "min_tension_margin",
        "installation_space",
        "robustness",
        "cable_distance",
        "cable_crossings",
    ];
    let firsts: Vec<&str> = r["points"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|p| p["failing"].as_array().unwrap().first())
        .map(|f| f.as_str().unwrap())
        .collect();
    order
        .iter()
        .filter(|n| firsts.contains(n))
        .map(|n| n.to_string())
        .collect()
}

/// The rows of a decoded PNG below its plot: below the lowest row that is
/// black over more than a third of the width (the plot frame's bottom edge).
fn below_the_plot(img: &image::RgbImage) -> std::collections::HashSet<[u8; 3]> {
    let (w, h) = img.dimensions();
    let frame_bottom = (0..h)
        .filter(|&y| (0..w).filter(|&x| img.get_pixel(x, y).0 == [0, 0, 0]).count() as u32 > w / 3)
        .max()
        .expect("no plot frame");
    (frame_bottom + 3..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| img.get_pixel(x, y).0)
        .collect()
}

/// A sweep where several constraints fail: each infeasible design is marked
/// by its first failing constraint, the report lists those constraints
/// (`first_failing`), the 1-D plot's legend names each as "infeasible:
/// <constraint>", and each of the 2-D maps' legend shows one hatch colour
/// per constraint (below the plot).
#[test]
fn sweep_figures_name_each_failing_constraint() {
    let dir = TempDir::new().unwrap();
    let (spec, _) = shipped();
    // 1-D: the frame radius from too small (margin) to too large (room)
    let svg = dir.path().join("line.svg");
    let r = sweep_ok(
        dir.path(),
        &spec,
        &["frame_radius=1500:2100:9"],
        "line",
        &["--plot", svg.to_str().unwrap()],
    );
    let first = first_failing_of(&r);
    assert!(first.len() >= 2, "need two failing constraints: {first:?}");
    let listed: Vec<String> = r["first_failing"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    assert_eq!(listed, first, "first_failing");
    let svg = std::fs::read_to_string(&svg).unwrap();
    for c in &first {
        assert!(
            svg.contains(&format!("infeasible: {c}")),
            "the line plot's legend has no {c}"
        );
    }
    assert!(!svg.contains("infeasible (a constraint fails)"));
    // 2-D
    let maps = dir.path().join("maps");
    let r = sweep_ok(
        dir.path(),
        &spec,
        &["frame_radius=1500:2100:9", "segment_angle=-60:60:7"],
        "map",
        &["--plot", maps.to_str().unwrap()],
    );
    let first = first_failing_of(&r);
    assert!(first.len() >= 2, "need two failing constraints: {first:?}");
    assert_eq!(r["first_failing"], json!(first), "first_failing");
    // the hatch colours of the classes, in the order of first_failing
    let colours = [[200, 30, 30], [30, 70, 200], [20, 130, 50], [140, 40, 170]];
    for name in ["objective.png", "sigma_r.png", "sigma_p.png", "min_tension_margin.png"] {
        let img = image::open(maps.join(name)).unwrap().to_rgb8();
        let legend = below_the_plot(&img);
        for (c, colour) in first.iter().zip(colours) {
            assert!(legend.contains(&colour), "{name}: no legend hatch for {c} ({colour:?})");
        }
        assert!(
            !legend.contains(&colours[first.len()]),
            "{name}: a legend hatch for a constraint that does not fail first"
        );
    }
}

/// A 1-D `--plot` writes the SVG; the wrong kind of `--plot` for the sweep
/// is refused before any work, nothing written.
#[test]
fn plot_files_written_and_wrong_kinds_refused() {
    let dir = TempDir::new().unwrap();
    let (spec, _) = shipped();
    let svg = dir.path().join("line.svg");
    sweep_ok(
        dir.path(),
        &spec,
        &["segment_angle=-80:80:17"],
        "line",
        &["--plot", svg.to_str().unwrap()],
    );
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(s.starts_with("<svg") || s.starts_with("<?xml"), "{}", &s[..60]);
    assert!(s.contains("segment_angle [deg]") && s.contains("initial design"));
    let spec = spec.display().to_string();
    let out = dir.path().join("refused.json").display().to_string();
    for (params, plot, says) in [
        (vec!["segment_angle=-80:80:5"], "x.png", ".svg"),
        (vec!["segment_angle=-80:80:5"], "x", ".svg"),
        (
            vec!["segment_angle=-80:80:5", "frame_radius=1000:2000:3"],
            "x.svg",
            "folder",
        ),
        (
            vec!["segment_angle=-80:80:5", "frame_radius=1000:2000:3"],
            "x.png",
            "folder",
        ),
    ] {
        let plot = dir.path().join(plot).display().to_string();
        let mut args = vec!["sweep", spec.as_str(), "--out", out.as_str(), "--plot", plot.as_str()];
        for p in &params {
            args.extend(["--param", p]);
        }
        let o = run(&args);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{}: {err}", show(&args));
        assert!(err.contains("--plot") && err.contains(says), "{}: {err}", show(&args));
        assert!(!Path::new(&out).exists() && !Path::new(&plot).exists());
    }
}

/// Every bad `--param` is refused with exit code 2, naming the flag and the
/// value given, before anything is written.
#[test]
fn bad_params_are_refused_naming_the_flag() {
    let dir = TempDir::new().unwrap();
    let (spec, _) = shipped();
    let spec = spec.display().to_string();
    let out = dir.path().join("refused.json").display().to_string();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["radius=1:2:3"],
            "frame_radius, frame_height, frame_rotation, platform_radius, segment_angle",
        ),
        (vec!["frame_radius=2000:1000:5"], "LO < HI"),
        (vec!["frame_radius=1000:1000:5"], "LO < HI"),
        (vec!["frame_radius=1000:2000:1"], "at least 2"),
        (vec!["frame_radius=1000:2000:0"], "at least 2"),
        (vec!["frame_radius=1000:2000:2.5"], "whole number"),
        (vec!["frame_radius=1000:2000:-3"], "whole number"),
        (vec!["frame_radius=abc:2000:5"], "LO 'abc'"),
        (vec!["frame_radius=1000:nan:5"], "HI 'nan'"),
        (vec!["frame_radius=1000:inf:5"], "HI 'inf'"),
        (vec!["frame_radius=1000:2000"], "LO:HI:N"),
        (vec!["frame_radius=1000:2000:5:6"], "LO:HI:N"),
        (vec!["frame_radius"], "NAME=LO:HI:N"),
        (vec!["=1:2:3"], "no parameter name"),
        (vec!["frame_radius=1000:2000:10001"], "at most 10000"),
        (
            vec!["frame_radius=1000:2000:101", "segment_angle=-10:10:100"],
            "101 x 100",
        ),
        (
            vec![
                "frame_radius=1000:2000:3",
                "segment_angle=-10:10:3",
                "frame_height=0:10:2",
            ],
            "3 given",
        ),
        (vec!["frame_radius=1000:2000:3", "frame_radius=1000:3000:3"], "twice"),
        // the spec's own checks of a parameter's values on the swept range
        (vec!["frame_radius=-100:2000:3"], "family.frame_radius"),
        (vec!["platform_radius=0:100:3"], "family.platform_radius"),
        (vec!["segment_angle=-400:0:3"], "family.segment_angle"),
    ];
    for (params, says) in cases {
        let mut args = vec!["sweep", spec.as_str(), "--out", out.as_str()];
        for p in &params {
            args.extend(["--param", p]);
        }
        let o = run(&args);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{}: {err}", show(&args));
        assert!(err.contains("--param"), "{}: {err}", show(&args));
        assert!(
            err.contains(params.last().unwrap()) || err.contains(params[0]),
            "{}: {err}",
            show(&args)
        );
        assert!(err.contains(says), "{}: expected '{says}' in: {err}", show(&args));
        assert!(!Path::new(&out).exists());
    }
    // no --param at all: clap's usage error
    let o = run(&["sweep", spec.as_str()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("--param"));
}

/// The spec must be an optimisation spec (a family): a design spec or a
/// spec with a bad family key is refused with exit code 1, naming the field.
#[test]
fn bad_specs_are_refused() {
    let dir = TempDir::new().unwrap();
    let design = manifest("designs/prototype-mm.json");
    let o = run(&[
        "sweep".as_ref(),
        design.as_os_str(),
        "--param".as_ref(),
        "frame_radius=1:2:3".as_ref(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("family"), "{}", text(&o.stderr));
    let (_, mut opt) = shipped();
    opt["family"]["platform_radius"] = json!({"min": 40, "max": 150, "inti": 80});
    let bad = write_json(dir.path(), "bad.json", &opt);
    let o = run(&[
        "sweep".as_ref(),
        bad.as_os_str(),
        "--param".as_ref(),
        "frame_radius=1000:2000:3".as_ref(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("family.platform_radius"),
        "{}",
        text(&o.stderr)
    );
}

/// Issue 20, item 7: `--around-optimum REPORT` holds every other parameter
/// at the report's optimum: `held_at` is its parameters, and the swept
/// design at the optimum's own value is the optimum (the same objective,
/// bit for bit, as the report's). Without it they are held at the init
/// values. A report of another family is refused naming the flag.
#[test]
fn around_optimum_holds_the_other_parameters_at_the_reports_optimum() {
    let dir = TempDir::new().unwrap();
    let spec_path = manifest("designs/prototype-mm-opt.json");
    let report = dir.path().join("opt.json");
    let o = run(&[
        "optimise",
        spec_path.to_str().unwrap(),
        "--out",
        report.to_str().unwrap(),
        "--no-plots",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let r = read_json(&report);
    let s = f(&r["parameters"]["segment_angle"], "segment_angle");
    let axis = format!("segment_angle={s:?}:{:?}:2", s + 10.0);
    let around = sweep_ok(
        dir.path(),
        &spec_path,
        &[&axis],
        "around",
        &["--around-optimum", report.to_str().unwrap()],
    );
    assert_eq!(around["held_at"], r["parameters"]);
    assert_eq!(around["around_optimum"]["path"], json!(report.display().to_string()));
    let at_optimum = &around["points"][0];
    assert_eq!(at_optimum["parameters"]["segment_angle"], json!(s));
    assert_eq!(at_optimum["objective"], r["objective"]["optimum"]["objective"]);
    assert_eq!(at_optimum["feasible"], json!(true));
    // the initial design is still the spec's, and J is scaled by it
    assert_eq!(around["initial_parameters"]["frame_radius"], json!(1200.0));
    // without the flag: held at the init values
    let plain = sweep_ok(dir.path(), &spec_path, &[&axis], "plain", &[]);
    assert_eq!(plain["held_at"], plain["initial_parameters"]);
    assert!(plain["around_optimum"].is_null());
    assert_ne!(plain["points"][0]["objective"], at_optimum["objective"]);
    // a report of another family
    let hall = dir.path().join("hall.json");
    let mut h = read_json(&manifest("designs/hall-m-opt.json"));
    h["optimiser"]["starts"] = json!(1);
    h["optimiser"]["max_iterations"] = json!(5);
    let hs = write_json(dir.path(), "hall-spec.json", &h);
    let o = run(&[
        "optimise",
        hs.to_str().unwrap(),
        "--out",
        hall.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", text(&o.stderr));
    let o = run(&[
        "sweep",
        spec_path.to_str().unwrap(),
        "--param",
        &axis,
        "--around-optimum",
        hall.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("--around-optimum: its free family"),
        "{}",
        text(&o.stderr)
    );
}
