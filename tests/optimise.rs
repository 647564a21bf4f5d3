//! End-to-end tests of `cspr optimise` through the binary: known optimal
//! layouts (from the paper's claims and independent scans with the
//! reference path `pose::evaluate`), both solvers on the shipped specs,
//! determinism, interrupt, an infeasible task, the report and its plots,
//! every spec rejection path, and the JSON Schemas.

mod common;
use common::{grid_points, manifest, read_json, run, segments_apart, symmetric_points, text, write_json, BIN};

use std::ffi::OsStr;
use std::path::Path;
use std::process::{Command, Output};

use cspr::defaults::Tolerances;
use cspr::design::{Design, Vec3};
use cspr::pose::evaluate;
use cspr::spec::Unit;
use rayon::prelude::*;
use serde_json::{json, Value};
use tempfile::TempDir;

// ---------------------------------------------------------------- helpers

fn num(v: &Value, path: &str) -> f64 {
    let mut x = v;
    for k in path.split('.') {
        x = match k.parse::<usize>() {
            Ok(i) => &x[i],
            Err(_) => &x[k],
        };
    }
    x.as_f64().unwrap_or_else(|| panic!("{path} is not a number: {x}"))
}

/// Run `cspr optimise SPEC --out DIR/NAME.json [extra]` and return the
/// process output and the report.
fn optimise(dir: &Path, spec: &Value, name: &str, extra: &[&str]) -> (Output, Value) {
    let spec_path = write_json(dir, &format!("{name}.spec.json"), spec);
    let out = dir.join(format!("{name}.json"));
    let mut args: Vec<String> = vec![
        "optimise".into(),
        spec_path.display().to_string(),
        "--out".into(),
        out.display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let o = run(&args);
    assert!(
        out.exists(),
        "{name}: no report (exit {:?}): {}",
        o.status.code(),
        text(&o.stderr)
    );
    (o, read_json(&out))
}

/// `optimise` that must succeed with a feasible design.
fn optimise_ok(dir: &Path, spec: &Value, name: &str) -> Value {
    let (o, r) = optimise(dir, spec, name, &["--no-plots"]);
    assert_eq!(o.status.code(), Some(0), "{name}: {}", text(&o.stderr));
    assert_eq!(r["feasible"], true, "{name}: {:#}", r["constraints"]);
    r
}

/// A free parameter's optimum from a report.
fn param(r: &Value, name: &str) -> f64 {
    r["parameters"][name]
        .as_f64()
        .unwrap_or_else(|| panic!("no parameter {name}: {:#}", r["parameters"]))
}

/// A symmetric-family spec (mm) with a static requirement over a small box.
fn symmetric_spec(family: Value) -> Value {
    json!({
        "name": "test", "unit": "mm", "mass": 1.0,
        "family": family,
        "workspace": {"box": {"min": [-150, -150, -1400], "max": [150, 150, -600]}, "points_per_axis": [7, 7, 9]},
        "objective": {"statistic": "mean", "weights": {"sigma_r": 1.0, "sigma_p": 1.0}},
        "optimiser": {"method": "nelder-mead", "starts": 3, "max_iterations": 600, "seed": 3}
    })
}

/// Mean sigma_r and sigma_p over the points by the reference path (None if
/// any point is singular or outside the static workspace).
fn mean_sigmas(a: [Vec3; 6], b: [Vec3; 6], points: &[Vec3]) -> Option<(f64, f64)> {
    let d = Design::new("", Unit::Mm, a, b, 1.0, 9.81, Tolerances::default()).ok()?;
    let (mut sr, mut sp) = (0.0, 0.0);
    for p in points {
        let r = evaluate(&d, p);
        if !r.in_sew {
            return None;
        }
        sr += r.rotation_indices?.sigma;
        sp += r.position_indices?.sigma;
    }
    Some((sr / points.len() as f64, sp / points.len() as f64))
}

// ------------------------------------------------------ known optima

/// sigma_r scales as 1/size and sigma_p does not depend on the platform
/// (midpoint design, A* fixed): the platform radius goes to its upper bound,
/// where sigma_r has fallen by exactly init/max and sigma_p not at all.
#[test]
fn platform_radius_goes_to_its_upper_bound() {
    let dir = TempDir::new().unwrap();
    let spec = symmetric_spec(json!({
        "kind": "symmetric", "frame_radius": 1200.0,
        "platform_radius": {"min": 40, "max": 150, "init": 60}, "segment_angle": 30.0
    }));
    let r = optimise_ok(dir.path(), &spec, "radius");
    let fp = &r["free_parameters"][0];
    assert_eq!(fp["at_bound"], "max", "{fp}");
    assert!((param(&r, "platform_radius") - 150.0).abs() < 1e-6, "{fp}");
    let o = &r["objective"]["optimum"];
    assert!((num(o, "sigma_r_ratio") - 60.0 / 150.0).abs() < 1e-6, "{o}");
    assert!((num(o, "sigma_p_ratio") - 1.0).abs() < 1e-12, "{o}");
    // the report's design is the optimum: cspr workspace agrees with its metrics
    assert!((num(&r, "metrics.sigma_r.mean") / num(&r, "initial_metrics.sigma_r.mean") - 0.4).abs() < 1e-6);
}

/// Tangential segments beat radial ones (radial segments are
/// constraint-singular everywhere): from near-radial, the segment angle
/// goes to 0 deg, and a dense scan of the objective by the reference path
/// has its smallest value there too.
#[test]
fn tangential_segments_beat_radial_ones() {
    let dir = TempDir::new().unwrap();
    let spec = symmetric_spec(json!({
        "kind": "symmetric", "frame_radius": 1200.0, "platform_radius": 100.0,
        "segment_angle": {"min": -85, "max": 85, "init": 75}
    }));
    let r = optimise_ok(dir.path(), &spec, "angle");
    let s = param(&r, "segment_angle");
    assert!(s.abs() < 0.5, "segment angle {s} deg: expected tangential (0)");
    let points = grid_points([-150.0, -150.0, -1400.0], [150.0, 150.0, -600.0], [7, 7, 9]);
    let scan: Vec<(f64, f64)> = (-85..=85)
        .into_par_iter()
        .map(|deg| {
            let (a, b) = symmetric_points(1200.0, 0.0, 90.0, 100.0, deg as f64);
            (deg as f64, mean_sigmas(a, b, &points).map_or(f64::INFINITY, |m| m.0))
        })
        .collect();
    let best = scan.iter().copied().min_by(|x, y| x.1.total_cmp(&y.1)).unwrap();
    assert_eq!(best.0, 0.0, "{scan:?}");
    // near radial is much worse, exactly radial is singular everywhere
    assert!(scan.iter().find(|x| x.0 == 85.0).unwrap().1 > 5.0 * best.1);
    let mut radial = spec.clone();
    radial["family"]["segment_angle"] = json!(90.0);
    radial["family"]["platform_radius"] = json!({"min": 50, "max": 150, "init": 100});
    let (o, rr) = optimise(dir.path(), &radial, "radial", &["--no-plots"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    assert_eq!(rr["feasible"], false);
    assert_eq!(num(&rr, "constraints.non_singular.value"), num(&rr, "metrics.points"));
    assert_eq!(num(&rr, "metrics.singular.constraint"), num(&rr, "metrics.points"));
}

/// Cables that cross make a design infeasible, whatever else it scores:
/// with the segments fixed tangential (cables 1-4, 2-5 and 3-6 then cross
/// at every pose) every design of the family crosses, so the run ends
/// infeasible (exit 3) and both the initial and the optimum constraint rows
/// count the three pairs and name them, as the metrics do (the exact check
/// of `crossing_pairs`); 5 deg off tangential, nothing crosses and the same
/// run is feasible.
#[test]
fn crossing_cables_make_a_design_infeasible() {
    use cspr::workspace::interference::{crossing_pairs, Region};
    let dir = TempDir::new().unwrap();
    let family = |angle: f64| {
        symmetric_spec(json!({
            "kind": "symmetric", "frame_radius": {"min": 1100, "max": 1300, "init": 1200},
            "platform_radius": 100.0, "segment_angle": angle
        }))
    };
    let task = Region::cuboid(Vec3::new(-150.0, -150.0, -1400.0), Vec3::new(150.0, 150.0, -600.0));
    let (a, b) = symmetric_points(1200.0, 0.0, 90.0, 100.0, 0.0);
    let d = Design::new("", Unit::Mm, a, b, 1.0, 9.81, Tolerances::default()).unwrap();
    assert_eq!(crossing_pairs(&d, &task), vec![(0, 3), (1, 4), (2, 5)], "the premise");
    let (o, r) = optimise(dir.path(), &family(0.0), "tangential", &["--no-plots"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    assert_eq!(r["feasible"], false);
    for (constraints, metrics) in [("initial_constraints", "initial_metrics"), ("constraints", "metrics")] {
        let row = &r[constraints]["cable_crossings"];
        assert_eq!(row["value"], 3.0, "{constraints}: {row}");
        assert_eq!(row["holds"], false, "{constraints}: {row}");
        assert!(
            row["description"]
                .as_str()
                .unwrap()
                .ends_with("crossing: cables 1-4, cables 2-5, cables 3-6"),
            "{row}"
        );
        assert_eq!(
            r[metrics]["crossing_cables"],
            json!([[1, 4], [2, 5], [3, 6]]),
            "{metrics}"
        );
        assert_eq!(r[metrics]["interference_free"], false, "{metrics}");
    }
    let clear = optimise_ok(dir.path(), &family(5.0), "clear");
    assert_eq!(clear["constraints"]["cable_crossings"]["value"], 0.0);
    assert_eq!(clear["initial_constraints"]["cable_crossings"]["holds"], true);
}

/// A frame-radius optimum for a fixed task box, against a dense 1-D scan of
/// the same objective computed with the reference path: (mean sigma_r /
/// its value at R = 1500 + mean sigma_p / its value at 1500) / 2.
#[test]
fn frame_radius_optimum_matches_a_dense_scan() {
    let dir = TempDir::new().unwrap();
    let spec = symmetric_spec(json!({
        "kind": "symmetric", "frame_radius": {"min": 600, "max": 2400, "init": 1500}, "platform_radius": 100.0,
        "segment_angle": 30.0
    }));
    let r = optimise_ok(dir.path(), &spec, "frame");
    let got = param(&r, "frame_radius");
    let points = grid_points([-150.0, -150.0, -1400.0], [150.0, 150.0, -600.0], [7, 7, 9]);
    let j_at = |radius: f64| -> Option<(f64, f64)> {
        let (a, b) = symmetric_points(radius, 0.0, 90.0, 100.0, 30.0);
        mean_sigmas(a, b, &points)
    };
    let (r0, p0) = j_at(1500.0).unwrap();
    let j = |radius: f64| j_at(radius).map_or(f64::INFINITY, |(sr, sp)| 0.5 * (sr / r0 + sp / p0));
    // dense scan (1 mm steps), then golden-section inside the best bracket
    let scan: Vec<(f64, f64)> = (600..=2400).into_par_iter().map(|k| (k as f64, j(k as f64))).collect();
    let i = (0..scan.len())
        .min_by(|&a, &b| scan[a].1.total_cmp(&scan[b].1))
        .unwrap();
    assert!(
        i > 0 && i + 1 < scan.len(),
        "the scan's optimum is at a bound: {:?}",
        scan[i]
    );
    let (mut lo, mut hi) = (scan[i - 1].0, scan[i + 1].0);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    while hi - lo > 1e-6 {
        let (x1, x2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if j(x1) < j(x2) {
            hi = x2;
        } else {
            lo = x1;
        }
    }
    let best = 0.5 * (lo + hi);
    assert!((got - best).abs() < 1.0, "optimiser R = {got} mm, scan R = {best} mm");
    let reported = num(&r, "objective.optimum.objective");
    assert!((reported - j(got)).abs() < 1e-9, "{reported} vs {}", j(got));
    assert!(reported - j(best) < 1e-6, "{reported} vs the scan's {}", j(best));
    assert!((num(&r, "objective.initial.objective") - 1.0).abs() < 1e-12);
}

/// The first-order worst platform rotation under placement errors up to E
/// (2 E |J_r W|_(inf,2), W = diag(|e_i|_1)) at every point, written out
/// here from J_r of the reference path and a brute-force sign enumeration,
/// its maximum over the points (None where a point is singular).
fn max_tolerance_rotation(a: [Vec3; 6], b: [Vec3; 6], points: &[Vec3], e: f64) -> Option<f64> {
    let d = Design::new("", Unit::Mm, a, b, 1.0, 9.81, Tolerances::default()).ok()?;
    let mut worst = 0.0f64;
    for p in points {
        let jr = evaluate(&d, p).jacobian.j_r?;
        let w = nalgebra::Matrix3x6::from_fn(|r, c| {
            let l = a[c] - p - b[c];
            jr[(r, c)] * 2.0 * (l.x.abs() + l.y.abs() + l.z.abs()) / l.norm()
        });
        let mut most = 0.0f64;
        for bits in 0u32..64 {
            let s = nalgebra::Vector6::from_fn(|i, _| if bits >> i & 1 == 1 { -1.0 } else { 1.0 });
            most = most.max((w * s).norm());
        }
        worst = worst.max(e * most);
    }
    Some(worst)
}

/// A known optimum on the cable clearance bound: the symmetric family with
/// the platform radius and the segment angle free and a clearance delta
/// (`constraints.min_cable_distance`). sigma_r falls with r (so r goes to
/// its bound) and is smallest at tangential segments, where cables 1-4,
/// 2-5, 3-6 cross: the optimum turns the segments just far enough for the
/// closest two cables to keep delta apart at every grid point, at +s or its
/// mirror image -s (same J). s is found here by bisection on a brute-force
/// distance over the grid (an independent segment distance), and the
/// optimiser matches it to 0.05 deg and J to 1e-6.
#[test]
fn the_clearance_bound_sets_the_segment_angle() {
    let dir = TempDir::new().unwrap();
    let delta = 20.0;
    let mut spec = symmetric_spec(json!({
        "kind": "symmetric", "frame_radius": 1200.0,
        "platform_radius": {"min": 40, "max": 150, "init": 100},
        "segment_angle": {"min": -60, "max": 60, "init": 40}
    }));
    spec["workspace"]["points_per_axis"] = json!([5, 5, 5]);
    spec["cable_diameter"] = json!(2.0);
    spec["constraints"] = json!({"min_cable_distance": delta});
    spec["optimiser"] = json!({"method": "nelder-mead", "starts": 4, "max_iterations": 2000, "seed": 3});
    let r = optimise_ok(dir.path(), &spec, "clearance");
    assert!(
        (param(&r, "platform_radius") - 150.0).abs() < 1e-6,
        "{}",
        r["parameters"]
    );
    let got = param(&r, "segment_angle");
    let points = grid_points([-150.0, -150.0, -1400.0], [150.0, 150.0, -600.0], [5, 5, 5]);
    let closest = |angle: f64| {
        let (a, b) = symmetric_points(1200.0, 0.0, 90.0, 150.0, angle);
        points
            .par_iter()
            .map(|p| {
                let mut least = f64::INFINITY;
                for i in 0..6 {
                    for j in i + 1..6 {
                        least = least.min(segments_apart(p + b[i], a[i], p + b[j], a[j]));
                    }
                }
                least
            })
            .reduce(|| f64::INFINITY, f64::min)
    };
    // the premise: crossing at 0, clear of the bound at the range's end
    assert!(
        closest(0.0) < 1e-6 && closest(60.0) > delta,
        "{} {}",
        closest(0.0),
        closest(60.0)
    );
    let (mut lo, mut hi) = (0.0, 60.0);
    while hi - lo > 1e-9 {
        let mid = 0.5 * (lo + hi);
        if closest(mid) < delta {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let s_star = hi;
    eprintln!("bisection: s* = +-{s_star} deg; the optimiser: {got} deg");
    assert!(
        (got.abs() - s_star).abs() < 0.05,
        "segment angle {got} deg, the clearance bound is met at +-{s_star} deg"
    );
    // J there, by the reference path, against the report's
    let j_at = |angle: f64, radius: f64| {
        let (a, b) = symmetric_points(1200.0, 0.0, 90.0, radius, angle);
        mean_sigmas(a, b, &points).unwrap()
    };
    let (r0, p0) = j_at(40.0, 100.0);
    let (sr, sp) = j_at(got.signum() * s_star, 150.0);
    let want = 0.5 * (sr / r0 + sp / p0);
    let reported = num(&r, "objective.optimum.objective");
    assert!((reported - want).abs() <= 1e-6, "J {reported} vs {want} at the bound");
    assert_eq!(r["constraints"]["cable_distance"]["holds"], true);
    let d = num(&r, "constraints.cable_distance.value");
    assert!(d >= delta && d < delta * (1.0 + 1e-4), "{d}: on the bound");
    assert_eq!(r["metrics"]["interference_free"], true);
}

/// A robust optimum with a known answer: minimise sigma_p alone over the
/// frame radius with the worst-case tolerance rotation bounded. Below the
/// sigma_p optimum sigma_p falls and the tolerance rotation rises with R, so
/// the robust optimum is the R where the rotation meets its bound, found
/// here by bisection of an independent computation. The nominal optimum
/// breaks the bound; the report's nonlinear check agrees with first order.
#[test]
fn robust_optimum_sits_where_the_tolerance_bound_is_met() {
    let dir = TempDir::new().unwrap();
    let mut spec = symmetric_spec(json!({
        "kind": "symmetric", "frame_radius": {"min": 600, "max": 2400, "init": 1500}, "platform_radius": 100.0,
        "segment_angle": 30.0
    }));
    spec["objective"]["weights"] = json!({"sigma_r": 0.0, "sigma_p": 1.0});
    let nominal = optimise_ok(dir.path(), &spec, "nominal");
    let r_p = param(&nominal, "frame_radius");
    assert_eq!(nominal["robustness"], Value::Null);
    let points = grid_points([-150.0, -150.0, -1400.0], [150.0, 150.0, -600.0], [7, 7, 9]);
    let e = 0.5;
    let t = |radius: f64| {
        let (a, b) = symmetric_points(radius, 0.0, 90.0, 100.0, 30.0);
        max_tolerance_rotation(a, b, &points, e).unwrap()
    };
    let sp = |radius: f64| {
        let (a, b) = symmetric_points(radius, 0.0, 90.0, 100.0, 30.0);
        mean_sigmas(a, b, &points).unwrap().1
    };
    // the premise: sigma_p falls up to r_p, and the rotation rises from its
    // smallest value (at r_t) on, so on [r_t, r_p] the bound meets it once
    // and every R above that crossing breaks it
    let scan: Vec<(f64, f64)> = (600..=2400).step_by(10).map(|k| (k as f64, t(k as f64))).collect();
    let r_t = scan.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap().0;
    assert!(
        r_t < r_p - 100.0,
        "the rotation is smallest at {r_t} mm, sigma_p at {r_p} mm"
    );
    assert!(
        scan.windows(2).all(|w| w[0].0 < r_t || w[1].1 > w[0].1),
        "not rising above {r_t} mm"
    );
    let steps: Vec<f64> = (0..=20).map(|k| r_t + (r_p - r_t) * k as f64 / 20.0).collect();
    assert!(
        steps.windows(2).all(|w| sp(w[1]) < sp(w[0])),
        "sigma_p not falling on [{r_t}, {r_p}]"
    );
    let bound = t(r_t + 0.6 * (r_p - r_t));
    let (mut lo, mut hi) = (r_t, r_p);
    while hi - lo > 1e-7 {
        let mid = 0.5 * (lo + hi);
        if t(mid) > bound {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let r_star = lo;
    assert!(t(r_p) > bound * 1.01, "the nominal optimum meets the bound anyway");
    spec["robustness"] = json!({"placement_error": e, "max_rotation": bound});
    let (o, robust) = optimise(dir.path(), &spec, "robust", &["--no-plots"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(robust["feasible"], true);
    // first order at the bound: the direct kinematics is a little above it
    let err = text(&o.stderr);
    let above = num(&robust, "robustness.optimum.nonlinear") > bound;
    assert_eq!(err.contains("holds to first order"), above, "{err}");
    assert!(err.contains("tolerance rotation x"), "{err}");
    let got = param(&robust, "frame_radius");
    assert!(
        (got - r_star).abs() < 0.05,
        "robust R = {got} mm, bisection R = {r_star} mm"
    );
    let reported = num(&robust, "objective.optimum.tolerance_rotation");
    assert!((reported - t(got)).abs() <= 1e-9 * reported, "{reported} vs {}", t(got));
    assert!(
        reported <= bound && reported > bound * (1.0 - 1e-4),
        "{reported} vs bound {bound}"
    );
    assert_eq!(robust["constraints"]["robustness"]["holds"], true);
    assert_eq!(robust["initial_constraints"]["robustness"]["holds"], false);
    assert_eq!(num(&robust, "objective.initial.tolerance_rotation_ratio"), 1.0);
    // the report's nonlinear check at the worst grid point
    for design in ["optimum", "initial"] {
        let c = &robust["robustness"][design];
        let ratio = num(c, "ratio");
        assert!((ratio - 1.0).abs() < 0.02, "{design}: {c:#}");
        // the ratio is nonlinear over first order (not its inverse, which
        // the 2 % window above would accept as well)
        assert_eq!(
            ratio,
            num(c, "nonlinear") / num(c, "first_order"),
            "{design}: ratio = nonlinear / first_order"
        );
        assert_eq!(
            num(c, "first_order"),
            num(c, "rotation"),
            "{design}: the max is at a grid point"
        );
    }
    assert_eq!(robust["robustness"]["settings"]["rotation"], "worst-case");
    // a sweep names the bound as what fails above r_star, and nothing below
    let spec_path = write_json(dir.path(), "robust.spec.json", &spec);
    let sweep = dir.path().join("sweep.json");
    let axis = format!("frame_radius={}:{}:2", r_star - 20.0, r_star + 20.0);
    let o = run(&[
        OsStr::new("sweep"),
        spec_path.as_os_str(),
        OsStr::new("--param"),
        OsStr::new(&axis),
        OsStr::new("--out"),
        sweep.as_os_str(),
        OsStr::new("--plot"),
        dir.path().join("sweep.svg").as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let s = read_json(&sweep);
    assert_eq!(s["points"][0]["failing"], json!([]), "{:#}", s["points"][0]);
    assert_eq!(s["points"][1]["failing"], json!(["robustness"]), "{:#}", s["points"][1]);
    assert!(num(&s, "points.1.tolerance_rotation") > bound);
    let svg = std::fs::read_to_string(dir.path().join("sweep.svg")).unwrap();
    assert!(svg.contains("tolerance rotation /") && svg.contains("(robustness)"));
    // the same bound as a term: with the rotation weighted instead, the
    // optimum moves from the nominal one towards smaller frames
    spec["robustness"] = json!({"placement_error": e, "weight": 1.0});
    let weighted = optimise_ok(dir.path(), &spec, "weighted");
    let r_w = param(&weighted, "frame_radius");
    assert!(r_w < r_p - 10.0, "weighted robust R = {r_w} mm, nominal {r_p} mm");
    let j = num(&weighted, "objective.optimum.objective");
    let terms = 0.5
        * (num(&weighted, "objective.optimum.sigma_p_ratio")
            + num(&weighted, "objective.optimum.tolerance_rotation_ratio"));
    assert!((j - terms).abs() < 1e-12, "{j} vs {terms}");
}

/// The azimuth (deg, in (-180, 180]) of the tangent at vertex k of the
/// anchor triangle with its first vertex at 90 deg.
fn tangent_azimuth(k: usize) -> f64 {
    let a = 180.0 + 120.0 * k as f64;
    if a > 180.0 {
        a - 360.0
    } else {
        a
    }
}

/// From an asymmetric start of the free family, with a 3-fold symmetric
/// task (the vertical line through the centre of an equilateral anchor
/// triangle) and the segment lengths bounded, the optimum is symmetric:
/// equal segment lengths (all at the bound) and every segment tangential.
#[test]
fn free_family_recovers_the_symmetric_layout() {
    let dir = TempDir::new().unwrap();
    let pairs: Vec<Value> = (0..3)
        .map(|k| {
            let th = 90.0 + 120.0 * k as f64;
            let (s, c) = th.to_radians().sin_cos();
            let tangent = tangent_azimuth(k);
            let (az0, h0) = (tangent + [25.0, -40.0, 10.0][k], [30.0, 55.0, 80.0][k]);
            json!({
                "anchor": [1000.0 * c, 1000.0 * s, 0.0],
                "azimuth": {"min": tangent - 70.0, "max": tangent + 70.0, "init": az0},
                "half_length": {"min": 20, "max": 100, "init": h0}
            })
        })
        .collect();
    let spec = json!({
        "name": "free", "unit": "mm", "mass": 1.0,
        "family": {"kind": "free", "pairs": pairs},
        "workspace": {"box": {"min": [0, 0, -1400], "max": [1, 1, -500]}, "points_per_axis": [1, 1, 12]},
        "objective": {"statistic": "mean", "weights": {"sigma_r": 1.0, "sigma_p": 0.0}},
        "optimiser": {"method": "nelder-mead", "starts": 4, "max_iterations": 3000, "seed": 5}
    });
    let r = optimise_ok(dir.path(), &spec, "free");
    for k in 0..3 {
        let h = param(&r, &format!("pairs[{k}].half_length"));
        assert!((h - 100.0).abs() < 1e-3, "pair {k}: half length {h}");
        let tangent = tangent_azimuth(k);
        let az = param(&r, &format!("pairs[{k}].azimuth"));
        assert!(
            (az - tangent).abs() < 0.5,
            "pair {k}: azimuth {az}, tangential {tangent}"
        );
    }
    assert!(num(&r, "objective.optimum.objective") < num(&r, "objective.initial.objective"));
}

/// Both solvers on both shipped specs: the same optimum (objective to 1e-3
/// relative; the prototype's parameters too, its optimum being unique up to
/// the mirror s -> -s of the segment angle, which gives the mirror image of
/// the design, equally good: either solver may land on either).
#[test]
fn both_solvers_agree_on_the_shipped_specs() {
    let dir = TempDir::new().unwrap();
    for spec_file in ["designs/prototype-mm-opt.json", "designs/hall-m-opt.json"] {
        let base = read_json(&manifest(spec_file));
        let mut results = Vec::new();
        for method in ["nelder-mead", "particle-swarm"] {
            let mut s = base.clone();
            s["optimiser"]["method"] = json!(method);
            if method == "nelder-mead" {
                s["optimiser"].as_object_mut().unwrap().remove("particles");
                s["optimiser"]["max_iterations"] = json!(4000);
                s["optimiser"]["starts"] = json!(8);
            } else {
                s["optimiser"]["max_iterations"] = json!(1500);
            }
            let name = format!(
                "{}-{method}",
                Path::new(spec_file).file_stem().unwrap().to_string_lossy()
            );
            results.push(optimise_ok(dir.path(), &s, &name));
        }
        let (a, b) = (&results[0], &results[1]);
        let (ja, jb) = (
            num(a, "objective.optimum.objective"),
            num(b, "objective.optimum.objective"),
        );
        assert!(
            (ja - jb).abs() <= 1e-3 * ja,
            "{spec_file}: Nelder-Mead {ja}, particle swarm {jb}"
        );
        if spec_file.contains("prototype") {
            for (name, tol) in [
                ("frame_radius", 0.05),
                ("platform_radius", 1e-3),
                ("segment_angle", 1.0),
            ] {
                let (x, y) = (param(a, name), param(b, name));
                let (x, y) = if name == "segment_angle" {
                    (x.abs(), y.abs())
                } else {
                    (x, y)
                };
                assert!((x - y).abs() < tol, "{name}: {x} vs {y}");
            }
        }
    }
}

// ------------------------------------------------- the run and its report

fn without_timing(mut r: Value) -> Value {
    for k in ["elapsed_s", "search_s", "objective_evaluations_per_second"] {
        r.as_object_mut().unwrap().remove(k);
    }
    r
}

/// Run a spec file with `RAYON_NUM_THREADS` set and return the report.
fn optimise_with_threads(spec: &Path, out: &Path, threads: &str, extra: &[&str]) -> Value {
    let o = Command::new(BIN)
        .env("RAYON_NUM_THREADS", threads)
        .args([
            OsStr::new("optimise"),
            spec.as_os_str(),
            OsStr::new("--out"),
            out.as_os_str(),
        ])
        .args(extra)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    read_json(out)
}

/// The same spec and seed give the same report (timing aside) and the same
/// plots on 1 and 2 threads, for Nelder-Mead (serial starts in parallel),
/// the particle swarm (each swarm's evaluations in parallel) and Clarabel
/// margins in the search; another seed gives other start points.
#[test]
fn reports_are_deterministic_for_a_seed() {
    let dir = TempDir::new().unwrap();
    let spec = manifest("designs/prototype-mm-opt.json");
    let mut reports = Vec::new();
    for (threads, name) in [("1", "one"), ("2", "two")] {
        reports.push(optimise_with_threads(
            &spec,
            &dir.path().join(format!("{name}.json")),
            threads,
            &[],
        ));
    }
    let (mut one, mut two) = (without_timing(reports[0].clone()), without_timing(reports[1].clone()));
    // the plot paths name their folders
    one.as_object_mut().unwrap().remove("plots");
    two.as_object_mut().unwrap().remove("plots");
    assert_eq!(one, two, "reports differ between 1 and 2 threads");
    for f in [
        "layout.svg",
        "convergence.svg",
        "profile.svg",
        "sigma_r.png",
        "sigma_p.png",
        "tension_margin.png",
        "cable_distance_top.png",
    ] {
        let a = std::fs::read(dir.path().join("one").join(f)).unwrap();
        let b = std::fs::read(dir.path().join("two").join(f)).unwrap();
        assert!(a == b, "{f} differs between runs");
    }
    // the swarm, and Clarabel in the loop (small grid)
    let hall = manifest("designs/hall-m-opt.json");
    let mut lp = read_json(&spec);
    lp["workspace"]["points_per_axis"] = json!([3, 3, 3]);
    lp["optimiser"]["max_iterations"] = json!(60);
    lp["constraints"]["tension_solver"] = json!("clarabel");
    let lp = write_json(dir.path(), "lp.spec.json", &lp);
    for (spec, name) in [(&hall, "hall"), (&lp, "lp")] {
        let runs: Vec<Value> = ["1", "2"]
            .iter()
            .map(|t| {
                let out = dir.path().join(format!("{name}-{t}.json"));
                without_timing(optimise_with_threads(spec, &out, t, &["--no-plots"]))
            })
            .collect();
        assert_eq!(runs[0], runs[1], "{name}: reports differ between 1 and 2 threads");
    }
    let seeded = optimise_with_threads(
        &spec,
        &dir.path().join("seeded.json"),
        "2",
        &["--seed", "99", "--no-plots"],
    );
    assert_eq!(seeded["seed"], 99);
    assert_eq!(
        seeded["trace"][0]["initial"], one["trace"][0]["initial"],
        "start 0 is the init"
    );
    assert_ne!(seeded["trace"][1]["initial"], one["trace"][1]["initial"]);
}

/// The report: schema version, tool, spec hash, the optimum as a plain
/// design that `cspr workspace` reads (the report itself too) and that
/// reproduces the metrics, every constraint with value / bound / holds, the
/// Clarabel recheck, a trace per start, plots beside it.
#[test]
fn the_report_is_complete_and_reproducible() {
    let dir = TempDir::new().unwrap();
    let spec = read_json(&manifest("designs/prototype-mm-opt.json"));
    let (o, r) = optimise(dir.path(), &spec, "proto", &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let stderr = text(&o.stderr);
    assert!(stderr.contains("feasible") && stderr.contains("proto.json"), "{stderr}");
    assert_eq!(r["schema_version"], 1);
    assert_eq!(r["tool"]["name"], "cspr");
    // the spec's hash, by an independent tool
    let sum = Command::new("sha256sum")
        .arg(dir.path().join("proto.spec.json"))
        .output()
        .expect("sha256sum (coreutils) is needed by this test");
    let sum = text(&sum.stdout);
    assert_eq!(
        r["spec"]["sha256"].as_str().unwrap(),
        sum.split_whitespace().next().unwrap()
    );
    assert_eq!(r["tension_solver"], "closed-form");
    assert_eq!(r["interrupted"], false);
    assert!(num(&r, "evaluations") > 100.0 && num(&r, "objective_evaluations_per_second") > 0.0);
    for k in [
        "frame_radius",
        "frame_height",
        "frame_rotation",
        "platform_radius",
        "segment_angle",
    ] {
        assert!(
            r["parameters"][k].is_number() && r["initial_parameters"][k].is_number(),
            "{k}"
        );
    }
    for c in [
        "non_singular",
        "min_det_m_sup",
        "min_pi_a_ratio",
        "min_tension_margin",
        "installation_space",
        "parameter_bounds",
    ] {
        let row = &r["constraints"][c];
        assert!(
            row["bound"].is_number() && row["holds"] == true && row["value"].is_number(),
            "{c}: {row}"
        );
    }
    assert!(num(&r, "constraints.min_tension_margin.value") >= 0.5);
    assert_eq!(r["clarabel_check"]["holds"], true);
    assert!(num(&r, "clarabel_check.largest_difference") < 1e-6);
    assert_eq!(r["trace"].as_array().unwrap().len(), 4);
    for t in r["trace"].as_array().unwrap() {
        let tr = t["trace"].as_array().unwrap();
        assert_eq!(tr.len(), t["iterations"].as_u64().unwrap() as usize + 1);
        assert!(
            tr.windows(2).all(|w| w[1].as_f64() <= w[0].as_f64()),
            "trace not monotone"
        );
    }
    // the design section and the report file itself, through cspr workspace
    let design = write_json(dir.path(), "design.json", &r["design"]);
    for input in [design, dir.path().join("proto.json")] {
        let o = run(&[OsStr::new("workspace"), input.as_os_str()]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let w: Value = serde_json::from_slice(&o.stdout).unwrap();
        for (k, v) in r["metrics"].as_object().unwrap() {
            assert_eq!(&w[k], v, "metrics.{k}");
        }
    }
    let o = run(&[
        OsStr::new("analyse"),
        dir.path().join("proto.json").as_os_str(),
        OsStr::new("--point"),
        OsStr::new("0,0,-900"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    for f in ["convergence", "layout", "profile", "sigma_r_map", "sigma_p_map"] {
        let p = dir.path().join(r["plots"][f].as_str().unwrap());
        let bytes = std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        if f.ends_with("map") {
            assert_eq!(&bytes[..4], b"\x89PNG", "{f}");
        } else {
            assert!(text(&bytes).contains("<svg"), "{f}");
        }
    }
    // --no-plots writes none and reports none
    let (_, r2) = optimise(dir.path(), &spec, "bare", &["--no-plots"]);
    assert!(r2["plots"].is_null());
    assert!(!dir.path().join("bare").exists());
}

/// The plot folder of `cspr optimise`: the five first plots and the maps of
/// sigma_r, sigma_p, the tension margin and the smallest cable distance at
/// the bottom, middle and top of the spec's task box, every one listed in
/// `plots.maps` with the height it was drawn at, every PNG a 1000 x 850
/// image.
#[test]
fn plots_map_the_margin_and_cable_distance_at_three_heights() {
    let dir = TempDir::new().unwrap();
    let spec = read_json(&manifest("designs/prototype-mm-opt.json"));
    let (o, r) = optimise(dir.path(), &spec, "proto", &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let quantities = ["sigma_r", "sigma_p", "tension_margin", "cable_distance"];
    let (z0, z1) = (num(&spec, "workspace.box.min.2"), num(&spec, "workspace.box.max.2"));
    let heights = [
        ("bottom", "_bottom", z0),
        ("middle", "", 0.5 * (z0 + z1)),
        ("top", "_top", z1),
    ];
    let mut want: Vec<String> = ["convergence.svg", "layout.svg", "profile.svg"]
        .map(String::from)
        .to_vec();
    for (_, suffix, _) in heights {
        want.extend(quantities.iter().map(|q| format!("{q}{suffix}.png")));
    }
    want.sort();
    let folder = dir.path().join("proto");
    let mut got: Vec<String> = std::fs::read_dir(&folder)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    got.sort();
    assert_eq!(got, want, "the plot folder");
    let maps = r["plots"]["maps"].as_array().unwrap();
    assert_eq!(maps.len(), 12, "{maps:#?}");
    for (height, suffix, z) in heights {
        for q in quantities {
            let m = maps
                .iter()
                .find(|m| m["quantity"] == q && m["height"] == height)
                .unwrap_or_else(|| panic!("no {q} map at the {height}"));
            assert_eq!(num(m, "z"), z, "{q} at the {height}: drawn at the wrong height");
            let file = m["file"].as_str().unwrap();
            assert_eq!(file, format!("proto/{q}{suffix}.png"));
            let img = image::open(dir.path().join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
            assert_eq!((img.width(), img.height()), (1000, 850), "{file}");
        }
    }
    // the mid-height sigma maps are the ones the report always named
    assert_eq!(r["plots"]["sigma_r_map"], "proto/sigma_r.png");
    assert_eq!(r["plots"]["sigma_p_map"], "proto/sigma_p.png");
    // the heights differ, and so do the maps
    let bytes = |f: &str| std::fs::read(folder.join(f)).unwrap();
    assert_ne!(bytes("tension_margin_bottom.png"), bytes("tension_margin_top.png"));
}

/// An installation space that binds: the frame radius stops where the first
/// exit point reaches the room's wall, every exit point inside it; and the
/// other statistics: the optimiser's p95 and max of each index over all
/// points equal the `cspr workspace` statistics of the feasible optimum
/// (over in-SEW points: here all of them).
#[test]
fn installation_space_and_statistics_through_the_binary() {
    let dir = TempDir::new().unwrap();
    // sigma_p alone, no tension limits: the frame wants R of about 1.2 m,
    // the room allows exit points up to y = 1000 mm (the first vertex's pair
    // is at y = R)
    let mut spec = read_json(&manifest("designs/prototype-mm-opt.json"));
    let s = spec.as_object_mut().unwrap();
    s.remove("tension_limits");
    s.remove("wrench_set");
    spec["objective"]["weights"] = json!({"sigma_r": 0.0, "sigma_p": 1.0});
    spec["installation_space"] = json!({"min": [-3000, -3000, -100], "max": [3000, 3000, 100]});
    let open = optimise_ok(dir.path(), &spec, "open");
    assert!(
        param(&open, "frame_radius") > 1100.0,
        "{}",
        param(&open, "frame_radius")
    );
    spec["installation_space"]["max"][1] = json!(1000.0);
    let r = optimise_ok(dir.path(), &spec, "room");
    let row = &r["constraints"]["installation_space"];
    assert_eq!(row["holds"], true, "{row}");
    let ymax = r["design"]["exit_points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a[1].as_f64().unwrap())
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(ymax <= 1000.0 && ymax > 1000.0 - 0.01, "highest exit point y = {ymax}");
    assert!(num(&r, "objective.optimum.objective") > num(&open, "objective.optimum.objective"));
    let free = read_json(&manifest("designs/prototype-mm-opt.json"));
    for stat in ["mean", "p95", "max"] {
        let mut s = free.clone();
        s["objective"]["statistic"] = json!(stat);
        let r = optimise_ok(dir.path(), &s, stat);
        assert_eq!(num(&r, "metrics.in_sew"), num(&r, "metrics.points"));
        for index in ["sigma_r", "sigma_p"] {
            let (got, want) = (
                num(&r, &format!("objective.optimum.{index}")),
                num(&r, &format!("metrics.{index}.{stat}")),
            );
            assert!((got - want).abs() <= 1e-12 * want, "{stat} {index}: {got} vs {want}");
        }
        assert_eq!(num(&r, "objective.initial.objective"), 1.0, "{stat}");
    }
}

/// A search cut short by max_iterations says so: `converged` false and a
/// warning; a converged one neither.
#[test]
fn unconverged_searches_are_flagged() {
    let dir = TempDir::new().unwrap();
    let mut spec = read_json(&manifest("designs/prototype-mm-opt.json"));
    let r = optimise_ok(dir.path(), &spec, "settled");
    assert_eq!(r["converged"], true);
    spec["optimiser"]["max_iterations"] = json!(3);
    let (o, r) = optimise(dir.path(), &spec, "short", &["--no-plots"]);
    assert_eq!(r["converged"], false);
    let err = text(&o.stderr);
    assert!(
        err.contains("may not be converged") && err.contains("max_iterations = 3"),
        "{err}"
    );
}

/// Issue 20, item 5: `converged` raises no false alarms. Every shipped
/// optimisation spec and 12 randomised variants of the default one
/// (method, seed, statistic, weights, iteration budget) are run; each run
/// flagged "not converged" is run again with five times the iterations, and
/// it was a false alarm when the best cost then moved by less than the
/// tolerance (x max(1, |cost|)). Measured: 1 in 17 runs, none on a shipped
/// spec (the issue saw 4 in 6); the runs that settled but moved later, and
/// what the rule before issue 20 (a stop at max_iterations) flags, are
/// printed.
#[test]
fn not_converged_flags_raise_no_false_alarms() {
    let dir = TempDir::new().unwrap();
    let mut specs: Vec<(String, Value)> = std::fs::read_dir(manifest("designs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().ends_with("-opt.json"))
        .map(|p| (p.file_stem().unwrap().to_string_lossy().into_owned(), read_json(&p)))
        .collect();
    specs.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(specs.len() >= 5, "{specs:?}");
    // a fixed linear congruential sequence: the same variants on every run
    let mut state: u64 = 20261221;
    let mut next = |n: u64| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 33) % n
    };
    let base = read_json(&manifest("designs/prototype-mm-opt.json"));
    for k in 0..12 {
        let mut s = base.clone();
        s["workspace"]["points_per_axis"] = json!([5, 5, 5]);
        s["optimiser"]["seed"] = json!(next(1000));
        s["optimiser"]["method"] = json!(["nelder-mead", "particle-swarm"][next(2) as usize]);
        s["optimiser"]["max_iterations"] = json!([40, 150, 400, 800][next(4) as usize]);
        s["optimiser"]["starts"] = json!(1 + next(4));
        s["objective"]["statistic"] = json!(["mean", "p95", "max"][next(3) as usize]);
        s["objective"]["weights"]["sigma_p"] = json!([0.5, 1.0, 2.0][next(3) as usize]);
        specs.push((format!("random-{k}"), s));
    }
    let (mut flagged, mut false_alarms, mut missed) = (0, Vec::new(), Vec::new());
    // the rule before issue 20: every start stopped by max_iterations
    let (mut old_flagged, mut old_false_alarms) = (0, 0);
    for (name, spec) in &specs {
        let (_, r) = optimise(dir.path(), spec, name, &["--no-plots"]);
        let mut longer = spec.clone();
        let iterations = spec["optimiser"]["max_iterations"].as_u64().unwrap_or(400);
        longer["optimiser"]["max_iterations"] = json!(5 * iterations);
        let (_, l) = optimise(dir.path(), &longer, &format!("{name}-x5"), &["--no-plots"]);
        let (c, cl) = (num(&r, "objective.optimum.cost"), num(&l, "objective.optimum.cost"));
        let tolerance = r["solver"]["tolerance"].as_f64().unwrap() * c.abs().max(1.0);
        let moved = (c - cl).abs() > tolerance;
        let best = r["best_start"].as_u64().unwrap() as usize;
        if r["trace"][best]["termination"] == "maximum iterations reached" {
            old_flagged += 1;
            old_false_alarms += usize::from(!moved);
        }
        if r["converged"] == false {
            flagged += 1;
            if !moved {
                false_alarms.push(format!("{name}: {c} -> {cl}"));
            }
        } else if moved {
            missed.push(format!("{name}: {c} -> {cl}"));
        }
    }
    println!(
        "{} runs, {flagged} flagged not converged, false alarms {false_alarms:?}; settled but moved with 5x iterations: {missed:?}; the old rule flagged {old_flagged}, {old_false_alarms} of them false",
        specs.len()
    );
    assert!(flagged > 0, "no run was flagged: the variants test nothing");
    // measured: 1 false alarm in 17 runs (random-6, a particle swarm of 150
    // iterations whose best cost fell by more than the tolerance in its
    // last 30 and by 1.2e-10 in the 600 after: a trend the rule cannot
    // foresee); none on the shipped specs, whose searches all settle
    assert!(false_alarms.len() <= 1, "false alarms: {false_alarms:?}");
    assert!(
        false_alarms.iter().all(|f| f.starts_with("random-")),
        "a shipped spec raised a false alarm: {false_alarms:?}"
    );
}

/// Without --out the report goes to reports/STEM.json, plots in reports/STEM/.
#[test]
fn default_output_is_reports_stem() {
    let dir = TempDir::new().unwrap();
    let spec = write_json(
        dir.path(),
        "my-robot.json",
        &read_json(&manifest("designs/prototype-mm-opt.json")),
    );
    let o = Command::new(BIN)
        .current_dir(dir.path())
        .args([OsStr::new("optimise"), spec.as_os_str()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(dir.path().join("reports/my-robot.json").is_file());
    assert!(dir.path().join("reports/my-robot/layout.svg").is_file());
}

/// Clarabel margins in the loop: reported as used, and the same optimum as
/// the closed form (the margins agree to ~1e-9).
#[test]
fn clarabel_in_the_loop_finds_the_same_optimum() {
    let dir = TempDir::new().unwrap();
    let mut spec = read_json(&manifest("designs/prototype-mm-opt.json"));
    spec["workspace"]["points_per_axis"] = json!([3, 3, 3]);
    spec["optimiser"]["starts"] = json!(1);
    spec["optimiser"]["max_iterations"] = json!(120);
    let closed = optimise_ok(dir.path(), &spec, "closed");
    spec["constraints"]["tension_solver"] = json!("clarabel");
    let lp = optimise_ok(dir.path(), &spec, "lp");
    assert_eq!(lp["tension_solver"], "clarabel");
    let (a, b) = (
        num(&closed, "objective.optimum.objective"),
        num(&lp, "objective.optimum.objective"),
    );
    assert!((a - b).abs() < 1e-5 * a, "{a} vs {b}");
}

/// A task no design of the family can do (the anchors are fixed, so the
/// tensions are too, and the payload is too heavy for the limits): a clear
/// message, exit code 3, a report with "feasible": false that says which
/// constraint fails.
#[test]
fn an_infeasible_task_is_reported_as_such() {
    let dir = TempDir::new().unwrap();
    let mut spec = read_json(&manifest("designs/hall-m-opt.json"));
    for k in 0..3 {
        spec["family"]["pairs"][k]["anchor"][2] = json!(3.0);
    }
    spec["tension_limits"] = json!({"min": 5.0, "max": 100.0});
    spec["wrench_set"] = json!({"payload": [0.0, 20.0], "acceleration": [1.0, 1.0, 2.0]});
    spec["optimiser"]["max_iterations"] = json!(100);
    spec["optimiser"]["starts"] = json!(2);
    let (o, r) = optimise(dir.path(), &spec, "heavy", &["--no-plots"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    let stderr = text(&o.stderr);
    assert!(
        stderr.contains("INFEASIBLE") && stderr.contains("min_tension_margin"),
        "{stderr}"
    );
    assert_eq!(r["feasible"], false);
    assert_eq!(r["constraints"]["min_tension_margin"]["holds"], false);
    assert!(num(&r, "constraints.min_tension_margin.value") < 0.0);
    assert!(num(&r, "objective.optimum.violation.tension_margin") > 0.0);
    assert!(num(&r, "objective.optimum.cost") > num(&r, "objective.optimum.objective"));
}

/// Start `cspr optimise` on a spec, send SIGINT once its stderr shows the
/// line of the stage `at` (the search, or the recheck), and return the exit
/// code, stderr and the report. No delay is guessed: the signal arrives in
/// that stage however busy the machine is.
#[cfg(unix)]
fn interrupted(dir: &Path, spec: &Value, name: &str, at: &str) -> (Option<i32>, String, Value) {
    let spec_path = write_json(dir, &format!("{name}.spec.json"), spec);
    let out = dir.join(format!("{name}.json"));
    let mut child = common::Watched::spawn(&[
        OsStr::new("optimise"),
        spec_path.as_os_str(),
        OsStr::new("--no-plots"),
        // long by design: only the interrupt ends it
        OsStr::new("--max-work=1e20"),
        OsStr::new("--out"),
        out.as_os_str(),
    ]);
    child.wait_for(at);
    child.signal("-INT");
    let (code, stderr) = child.finish();
    (code, stderr, read_json(&out))
}

/// Ctrl-C stops the search and still writes the best design so far, marked
/// interrupted (exit code 130): the design is valid and the reported
/// optimum is the best cost of all starts.
#[cfg(unix)]
#[test]
fn interrupt_writes_the_best_design_so_far() {
    let dir = TempDir::new().unwrap();
    let mut spec = read_json(&manifest("designs/prototype-mm-opt.json"));
    spec["workspace"]["points_per_axis"] = json!([40, 40, 40]);
    spec["optimiser"]["max_iterations"] = json!(1_000_000);
    spec["optimiser"]["tolerance"] = json!(0.0);
    let (code, stderr, r) = interrupted(dir.path(), &spec, "long", "search: ");
    assert_eq!(code, Some(130), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    assert_eq!(r["interrupted"], true);
    let traces = r["trace"].as_array().unwrap();
    assert!(traces.iter().all(|t| t["termination"] == "interrupted"), "{traces:?}");
    let best = traces
        .iter()
        .map(|t| t["cost"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(num(&r, "objective.optimum.cost"), best);
    let design = write_json(dir.path(), "design.json", &r["design"]);
    let o = run(&[
        OsStr::new("analyse"),
        design.as_os_str(),
        OsStr::new("--point"),
        OsStr::new("0,0,-900"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
}

/// Ctrl-C with 100 starts of 10^4 particles each (an hour of first swarms
/// on 2 cores at this grid): the queued starts do not evaluate their swarms.
/// A start that began after the signal reports its start point only (one
/// evaluation, no iteration), and the report is written at once, its
/// optimum the best start. Issue 19: every queued start used to evaluate
/// its whole first swarm before looking at the interrupt.
#[cfg(unix)]
#[test]
fn interrupt_skips_the_first_swarms_of_queued_starts() {
    let dir = TempDir::new().unwrap();
    let mut spec = read_json(&manifest("designs/prototype-mm-opt.json"));
    spec["workspace"]["points_per_axis"] = json!([20, 20, 20]);
    spec["optimiser"] = json!({"method": "particle-swarm", "starts": 100, "particles": 10_000,
                               "max_iterations": 1_000_000, "tolerance": 0.0, "seed": 3});
    let (code, stderr, r) = interrupted(dir.path(), &spec, "swarms", "search: ");
    assert_eq!(code, Some(130), "{stderr}");
    assert_eq!(r["interrupted"], true);
    let traces = r["trace"].as_array().unwrap();
    assert_eq!(traces.len(), 100);
    assert!(traces.iter().all(|t| t["termination"] == "interrupted"), "{traces:?}");
    let queued: Vec<&Value> = traces
        .iter()
        .filter(|t| t["evaluations"] == 1 && t["iterations"] == 0)
        .collect();
    assert!(
        !queued.is_empty(),
        "no start was left queued by the interrupt: {:?}",
        traces.iter().map(|t| &t["evaluations"]).collect::<Vec<_>>()
    );
    for t in &queued {
        assert_eq!(t["best"], t["initial"], "{t}");
        assert_eq!(t["trace"], json!([t["cost"]]), "{t}");
    }
    let total: u64 = traces.iter().map(|t| t["evaluations"].as_u64().unwrap()).sum();
    assert!(total < 100 * 10_000, "{total} evaluations: every first swarm ran");
    let best = traces
        .iter()
        .map(|t| t["cost"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(num(&r, "objective.optimum.cost"), best);
}

/// Ctrl-C after the search, during the (slow) Clarabel recheck of a large
/// grid, stops the recheck: the report is written, interrupted, with the
/// recheck marked incomplete; and an optimum whose every closed-form
/// constraint holds is still not called feasible, since its recheck did not
/// finish (with the margin bound at 0 this design meets every constraint).
#[cfg(unix)]
#[test]
fn interrupt_during_the_recheck_is_honoured() {
    let dir = TempDir::new().unwrap();
    let mut spec = read_json(&manifest("designs/prototype-mm-opt.json"));
    spec["workspace"]["points_per_axis"] = json!([60, 60, 60]);
    spec["optimiser"]["starts"] = json!(1);
    spec["optimiser"]["max_iterations"] = json!(2);
    spec["constraints"]["min_tension_margin"] = json!(0.0);
    let (code, stderr, r) = interrupted(dir.path(), &spec, "recheck", "Clarabel recheck of the optimum: ");
    assert_eq!(code, Some(130), "{stderr}");
    assert_eq!(r["interrupted"], true);
    assert_eq!(r["trace"][0]["termination"], "maximum iterations reached");
    assert_eq!(r["clarabel_check"]["complete"], false);
    assert!(r["clarabel_check"]["holds"].is_null());
    let constraints = r["constraints"].as_object().unwrap();
    for (k, c) in constraints {
        assert!(c.is_null() || c["holds"] == true, "{k} must hold here: {c}");
    }
    assert!(constraints.values().filter(|c| !c.is_null()).count() >= 5);
    assert_eq!(r["feasible"], false, "an unchecked optimum is not reported feasible");
    // nor called INFEASIBLE on stderr, when every constraint holds
    assert!(
        stderr.contains("feasible by the closed form (the Clarabel recheck was cut short)")
            && !stderr.contains("INFEASIBLE"),
        "{stderr}"
    );
}

// ---------------------------------------------------------- rejections

/// Every way a spec can be wrong: exit code 1, a message naming the field
/// (and the value), no report.
#[test]
fn bad_specs_are_rejected_with_the_field_named() {
    let dir = TempDir::new().unwrap();
    let good = read_json(&manifest("designs/prototype-mm-opt.json"));
    let hall = read_json(&manifest("designs/hall-m-opt.json"));
    type Edit = fn(&mut Value);
    let cases: Vec<(&str, Value, Edit, &[&str])> = vec![
        (
            "unknown top key",
            good.clone(),
            |s| s["familly"] = json!({}),
            &["unknown field `familly`"],
        ),
        (
            "misspelt family key",
            good.clone(),
            |s| s["family"]["platfrom_radius"] = json!(1.0),
            &["platfrom_radius"],
        ),
        (
            "misspelt optimiser key",
            good.clone(),
            |s| s["optimiser"]["start"] = json!(2),
            &["unknown field `start`"],
        ),
        (
            "misspelt bound key",
            good.clone(),
            |s| s["family"]["platform_radius"] = json!({"min": 1, "maxi": 2}),
            &["maxi"],
        ),
        (
            "unknown kind",
            good.clone(),
            |s| s["family"]["kind"] = json!("spiral"),
            &["spiral"],
        ),
        (
            "min > max",
            good.clone(),
            |s| s["family"]["platform_radius"] = json!({"min": 150, "max": 40, "init": 80}),
            &["family.platform_radius", "min = 150"],
        ),
        (
            "init outside",
            good.clone(),
            |s| s["family"]["segment_angle"] = json!({"min": -10, "max": 10, "init": 30}),
            &["family.segment_angle.init", "30"],
        ),
        (
            "no free parameter",
            good.clone(),
            |s| {
                s["family"] = json!({"kind": "symmetric", "frame_radius": 1000, "platform_radius": 80});
            },
            &["family", "every parameter is fixed"],
        ),
        (
            "negative weight",
            good.clone(),
            |s| s["objective"]["weights"]["sigma_p"] = json!(-1.0),
            &["objective.weights.sigma_p", "-1"],
        ),
        (
            "zero weights",
            good.clone(),
            |s| s["objective"]["weights"] = json!({"sigma_r": 0.0, "sigma_p": 0.0}),
            &["objective.weights", "both weights are 0"],
        ),
        (
            "unknown statistic",
            good.clone(),
            |s| s["objective"]["statistic"] = json!("median"),
            &["objective.statistic", "median"],
        ),
        (
            "unknown method",
            good.clone(),
            |s| s["optimiser"]["method"] = json!("simplex"),
            &["optimiser.method", "simplex"],
        ),
        (
            "grid over the cap",
            good.clone(),
            |s| s["workspace"]["points_per_axis"] = json!([200, 200, 200]),
            &["workspace.points_per_axis", "8000000"],
        ),
        (
            "zero starts",
            good.clone(),
            |s| s["optimiser"]["starts"] = json!(0),
            &["optimiser.starts", "0"],
        ),
        (
            "particles with Nelder-Mead",
            good.clone(),
            |s| s["optimiser"]["particles"] = json!(10),
            &["optimiser.particles"],
        ),
        (
            "negative margin",
            good.clone(),
            |s| s["constraints"]["min_tension_margin"] = json!(-1.0),
            &["constraints.min_tension_margin", "-1"],
        ),
        (
            "clearance of 1",
            good.clone(),
            |s| s["constraints"]["min_det_m_sup"] = json!(1.0),
            &["constraints.min_det_m_sup"],
        ),
        (
            "unknown tension solver",
            good.clone(),
            |s| s["constraints"]["tension_solver"] = json!("simplex"),
            &["constraints.tension_solver"],
        ),
        (
            "negative radius",
            good.clone(),
            |s| s["family"]["frame_radius"] = json!({"min": -5, "max": 100, "init": 50}),
            &["family.frame_radius.min", "-5"],
        ),
        (
            "angle out of range",
            good.clone(),
            |s| s["family"]["segment_angle"] = json!(400),
            &["family.segment_angle", "400"],
        ),
        (
            "degenerate segment",
            good.clone(),
            |s| s["family"]["platform_radius"] = json!({"min": 1e-4, "max": 100, "init": 50}),
            &["family.platform_radius", "degenerate"],
        ),
        (
            "no workspace",
            good.clone(),
            |s| {
                s.as_object_mut().unwrap().remove("workspace");
            },
            &["missing field `workspace`"],
        ),
        (
            "section not an object",
            good.clone(),
            |s| s["optimiser"] = json!([1, 2]),
            &["optimiser"],
        ),
        (
            "installation box inverted",
            good.clone(),
            |s| s["installation_space"] = json!({"min": [0, 0, 0], "max": [-1, 1, 1]}),
            &["installation_space", "min x"],
        ),
        ("mass", good.clone(), |s| s["mass"] = json!(0.0), &["mass", "0"]),
        (
            "bad grid",
            good.clone(),
            |s| s["workspace"]["points_per_axis"] = json!([3, 0, 3]),
            &["workspace.points_per_axis[1]"],
        ),
        (
            "two pairs",
            hall.clone(),
            |s| {
                s["family"]["pairs"].as_array_mut().unwrap().pop();
            },
            &["family.pairs", "found 2"],
        ),
        (
            "anchor of two",
            hall.clone(),
            |s| s["family"]["pairs"][1]["anchor"] = json!([1.0, 2.0]),
            &["family.pairs[1].anchor", "found 2"],
        ),
        (
            "offset on a midpoint pair",
            hall.clone(),
            |s| s["family"]["pairs"][0]["offset"] = json!([0, 0, 0]),
            &["family.pairs[0].offset"],
        ),
        (
            "missing offset",
            hall.clone(),
            |s| s["family"]["midpoint"] = json!(false),
            &["family.pairs[0].offset", "missing"],
        ),
        (
            "elevation out of range",
            hall.clone(),
            |s| s["family"]["pairs"][2]["elevation"] = json!(95),
            &["family.pairs[2].elevation", "95"],
        ),
        (
            "robustness: misspelt key",
            good.clone(),
            |s| s["robustness"] = json!({"placement_error": 0.5, "max_rot": 0.01}),
            &["robustness", "unknown field `max_rot`"],
        ),
        (
            "robustness: no placement error",
            good.clone(),
            |s| s["robustness"] = json!({"max_rotation": 0.01}),
            &["robustness", "missing field `placement_error`"],
        ),
        (
            "robustness: zero placement error",
            good.clone(),
            |s| s["robustness"] = json!({"placement_error": 0, "max_rotation": 0.01}),
            &["robustness.placement_error", "0 mm", "> 0"],
        ),
        (
            "robustness: placement error against the platform",
            good.clone(),
            |s| s["robustness"] = json!({"placement_error": 5, "max_rotation": 0.01}),
            &["robustness.placement_error", "5 mm", "40 mm", "4 mm"],
        ),
        (
            "robustness: unknown rotation",
            good.clone(),
            |s| s["robustness"] = json!({"placement_error": 0.5, "rotation": "worst", "max_rotation": 0.01}),
            &["robustness.rotation", "worst-case", "rms"],
        ),
        (
            "robustness: unknown statistic",
            good.clone(),
            |s| s["robustness"] = json!({"placement_error": 0.5, "statistic": "median", "weight": 1}),
            &["robustness.statistic", "median"],
        ),
        (
            "robustness: negative weight",
            good.clone(),
            |s| s["robustness"] = json!({"placement_error": 0.5, "weight": -1}),
            &["robustness.weight", "-1"],
        ),
        (
            "robustness: zero bound",
            good.clone(),
            |s| s["robustness"] = json!({"placement_error": 0.5, "max_rotation": 0}),
            &["robustness.max_rotation", "0 rad", "1e-9"],
        ),
        (
            "robustness: bound above pi",
            good.clone(),
            |s| s["robustness"] = json!({"placement_error": 0.5, "max_rotation": 4}),
            &["robustness.max_rotation", "4 rad", "pi"],
        ),
        (
            "robustness: neither weight nor bound",
            good.clone(),
            |s| s["robustness"] = json!({"placement_error": 0.5}),
            &["robustness", "would change nothing"],
        ),
        (
            "robustness: not an object",
            good.clone(),
            |s| s["robustness"] = json!([0.5, "worst-case"]),
            &["robustness"],
        ),
        (
            "pareto: unknown axis",
            good.clone(),
            |s| s["pareto"] = json!({"third_axis": "sew_volume"}),
            &["pareto.third_axis", "sew_volume", "min_tension_margin"],
        ),
        (
            "pareto: no axis",
            good.clone(),
            |s| s["pareto"] = json!({"levels": 3}),
            &["pareto", "missing field `third_axis`"],
        ),
        (
            "pareto: one level",
            good.clone(),
            |s| s["pareto"] = json!({"third_axis": "min_tension_margin", "levels": 1}),
            &["pareto.levels", "1", "2 to 10"],
        ),
        (
            "pareto: misspelt key",
            good.clone(),
            |s| s["pareto"] = json!({"third_axis": "min_tension_margin", "level": 4}),
            &["pareto", "unknown field `level`"],
        ),
        (
            "robustness: all weights 0",
            good.clone(),
            |s| {
                s["objective"]["weights"] = json!({"sigma_r": 0, "sigma_p": 0});
                s["robustness"] = json!({"placement_error": 0.5, "max_rotation": 0.1});
            },
            &["objective.weights", "robustness.weight"],
        ),
    ];
    for (what, base, edit, needles) in cases {
        let mut spec = base;
        edit(&mut spec);
        let p = write_json(dir.path(), "bad.json", &spec);
        let out = dir.path().join("bad-report.json");
        let o = run(&[
            OsStr::new("optimise"),
            p.as_os_str(),
            OsStr::new("--out"),
            out.as_os_str(),
        ]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{what}: {err}");
        assert!(err.starts_with("error: ") && err.contains("bad.json"), "{what}: {err}");
        for n in needles {
            assert!(err.contains(n), "{what}: expected '{n}' in: {err}");
        }
        assert!(!out.exists(), "{what}: a report was written");
    }
    // a design spec given to optimise, an optimisation spec given to analyse
    let o = run(&[
        OsStr::new("optimise"),
        manifest("designs/prototype-mm.json").as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("this is a design spec"), "{}", text(&o.stderr));
    let o = run(&[
        OsStr::new("analyse"),
        manifest("designs/prototype-mm-opt.json").as_os_str(),
        OsStr::new("--point"),
        OsStr::new("0,0,-900"),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("cspr optimise"), "{}", text(&o.stderr));
    // usage errors: exit code 2
    for args in [
        vec!["optimise"],
        vec!["optimise", "x.json", "--seed", "-3"],
        vec!["optimise", "x.json", "--plots", "d", "--no-plots"],
    ] {
        assert_eq!(run(&args).status.code(), Some(2), "{args:?}");
    }
    // the report may not overwrite its spec (also through another spelling)
    let spec_copy = write_json(dir.path(), "mine.json", &good);
    let before = std::fs::read(&spec_copy).unwrap();
    for out in [spec_copy.clone(), dir.path().join(".").join("mine.json")] {
        let o = run(&[
            OsStr::new("optimise"),
            spec_copy.as_os_str(),
            OsStr::new("--out"),
            out.as_os_str(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
        assert!(
            text(&o.stderr).contains("is an input of this run"),
            "{}",
            text(&o.stderr)
        );
    }
    let reports = dir.path().join("reports");
    std::fs::create_dir_all(&reports).unwrap();
    let inside = write_json(&reports, "mine.json", &good);
    let o = Command::new(BIN)
        .current_dir(dir.path())
        .args([OsStr::new("optimise"), OsStr::new("reports/mine.json")])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert_eq!(std::fs::read(&spec_copy).unwrap(), before);
    assert_eq!(read_json(&inside), good);
    // a report given as a spec, a syntax error
    let (_, report) = optimise(dir.path(), &good, "made", &["--no-plots"]);
    let report_path = write_json(dir.path(), "made-again.json", &report);
    let o = run(&[OsStr::new("optimise"), report_path.as_os_str()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("this is a design report"),
        "{}",
        text(&o.stderr)
    );
    let broken = dir.path().join("comma.json");
    std::fs::write(&broken, r#"{"name": "x", "optimiser": {"starts": 2,}}"#).unwrap();
    let o = run(&[OsStr::new("optimise"), broken.as_os_str()]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert!(err.contains("not valid JSON") && !err.contains('?'), "{err}");
    // an output folder that does not exist fails before the search
    let o = run(&[
        OsStr::new("optimise"),
        manifest("designs/prototype-mm-opt.json").as_os_str(),
        OsStr::new("--out"),
        dir.path().join("no/such/folder/r.json").as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("does not exist"), "{}", text(&o.stderr));
}

// ------------------------------------------------------------- schemas

/// The committed schemas are the ones the types generate, and the shipped
/// specs, the design specs and a produced report validate against them.
#[test]
fn schemas_are_current_and_validate() {
    let dir = TempDir::new().unwrap();
    for (name, text) in cspr::schemas::all() {
        let committed = std::fs::read_to_string(manifest("schemas").join(name))
            .unwrap_or_else(|e| panic!("schemas/{name}: {e} (run `make schemas`)"));
        assert!(committed == text, "schemas/{name} is out of date: run `make schemas`");
    }
    let schema = |name: &str| {
        let s = read_json(&manifest("schemas").join(name));
        jsonschema::validator_for(&s).unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let check = |v: &jsonschema::Validator, what: &str, doc: &Value| {
        let errors: Vec<String> = v
            .iter_errors(doc)
            .map(|e| format!("{} at {}", e, e.instance_path()))
            .collect();
        assert!(errors.is_empty(), "{what}: {errors:#?}");
    };
    let spec_schema = schema("optimise-spec.schema.json");
    let design_schema = schema("design-spec.schema.json");
    let report_schema = schema("optimise-report.schema.json");
    for f in std::fs::read_dir(manifest("designs")).unwrap() {
        let p = f.unwrap().path();
        if p.extension() != Some(OsStr::new("json")) {
            continue;
        }
        let doc = read_json(&p);
        if doc.get("family").is_some() {
            check(&spec_schema, &p.display().to_string(), &doc);
            assert!(!design_schema.is_valid(&doc), "{} passes as a design", p.display());
        } else if doc.get("exit_points").is_some() {
            check(&design_schema, &p.display().to_string(), &doc);
        }
    }
    let (_, r) = optimise(
        dir.path(),
        &read_json(&manifest("designs/hall-m-opt.json")),
        "hall",
        &[],
    );
    check(&report_schema, "report", &r);
    check(&design_schema, "report.design", &r["design"]);
    // the schema can fail: a report with a wrong type does not validate
    let mut broken = r.clone();
    broken["feasible"] = json!("yes");
    assert!(!report_schema.is_valid(&broken));
}
