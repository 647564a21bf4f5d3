//! `cspr pareto` through the binary, against a front computed here
//! independently: a one-parameter family (the frame radius) whose two
//! indices have their minima at different radii, scanned densely with the
//! reference path `pose::evaluate`; plus non-domination, re-evaluation of
//! every front design with `cspr workspace`, determinism and rejections.

mod common;
use common::{grid_points, num, parse_report, run, symmetric_points, text, write_json};

use cspr::defaults::Tolerances;
use cspr::design::{Design, Vec3};
use cspr::pose::evaluate;
use cspr::spec::Unit;
use rayon::prelude::*;
use serde_json::{json, Value};
use tempfile::TempDir;

const BOX: ([f64; 3], [f64; 3], [usize; 3]) = ([-250.0, -250.0, -1300.0], [250.0, 250.0, -500.0], [6, 6, 6]);

/// Only the frame radius is free: platform radius 100 mm, segments 20 deg
/// off tangential, no tension requirement beyond the SEW.
fn spec() -> Value {
    json!({
        "name": "radius-front", "unit": "mm", "mass": 1.2,
        "family": {
            "kind": "symmetric", "frame_radius": {"min": 600.0, "max": 3000.0, "init": 1200.0},
            "frame_height": 0.0, "frame_rotation": 90.0, "platform_radius": 100.0, "segment_angle": 20.0
        },
        "workspace": {"box": {"min": BOX.0, "max": BOX.1}, "points_per_axis": BOX.2},
        "objective": {"statistic": "mean", "weights": {"sigma_r": 1.0, "sigma_p": 1.0}},
        "constraints": {"min_tension_margin": 0.0, "min_det_m_sup": 0.001, "min_pi_a_ratio": 0.001},
        "optimiser": {"method": "nelder-mead", "starts": 3, "max_iterations": 600, "seed": 5}
    })
}

/// (mean sigma_p, mean sigma_r) over the task grid at frame radius R, by
/// the reference path; None when a point is singular or outside the SEW.
fn means(radius: f64, points: &[Vec3]) -> Option<(f64, f64)> {
    let (a, b) = symmetric_points(radius, 0.0, 90.0, 100.0, 20.0);
    let d = Design::new("", Unit::Mm, a, b, 1.2, 9.81, Tolerances::default()).ok()?;
    let (mut sp, mut sr) = (0.0, 0.0);
    for p in points {
        let r = evaluate(&d, p);
        if !r.in_sew {
            return None;
        }
        sp += r.position_indices?.sigma;
        sr += r.rotation_indices?.sigma;
    }
    Some((sp / points.len() as f64, sr / points.len() as f64))
}

/// The minimum of f on [lo, hi] by a 1 mm scan and golden-section search.
fn minimum(f: &(dyn Fn(f64) -> f64 + Sync), lo: f64, hi: f64) -> (f64, f64) {
    let scan: Vec<(f64, f64)> = (lo as i64..=hi as i64)
        .into_par_iter()
        .map(|k| (k as f64, f(k as f64)))
        .collect();
    let i = (0..scan.len())
        .min_by(|&a, &b| scan[a].1.total_cmp(&scan[b].1))
        .unwrap();
    assert!(i > 0 && i + 1 < scan.len(), "minimum at the scan's end: {:?}", scan[i]);
    let (mut a, mut b) = (scan[i - 1].0, scan[i + 1].0);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    while b - a > 1e-6 {
        let (x1, x2) = (b - g * (b - a), a + g * (b - a));
        if f(x1) < f(x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    let x = 0.5 * (a + b);
    (x, f(x))
}

fn pareto(dir: &std::path::Path, spec: &Value, extra: &[&str]) -> (std::process::Output, Value) {
    let path = write_json(dir, "spec.json", spec);
    let out = dir.join("front.json");
    let mut args = vec![
        "pareto".to_string(),
        path.display().to_string(),
        "--out".into(),
        out.display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let o = run(&args);
    let v = if o.status.success() {
        parse_report(&std::fs::read_to_string(&out).unwrap())
    } else {
        Value::Null
    };
    (o, v)
}

/// The ends are the single-objective optima of a dense scan, every entry
/// lies on the scanned front, none dominates another.
#[test]
fn the_front_of_a_one_parameter_family_matches_a_dense_scan() {
    let dir = TempDir::new().unwrap();
    let (o, r) = pareto(
        dir.path(),
        &spec(),
        &["--points=7", "--plot", dir.path().join("front.svg").to_str().unwrap()],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let points = grid_points(BOX.0, BOX.1, BOX.2);
    let sp = |radius: f64| means(radius, &points).map_or(f64::INFINITY, |m| m.0);
    let sr = |radius: f64| means(radius, &points).map_or(f64::INFINITY, |m| m.1);
    let (r_p, min_p) = minimum(&sp, 600.0, 3000.0);
    let (r_r, min_r) = minimum(&sr, 600.0, 3000.0);
    assert!(
        r_r < r_p - 100.0,
        "the indices' optima must differ for a front: {r_r} vs {r_p}"
    );
    let front = r["front"].as_array().unwrap();
    assert!(front.len() >= 5, "{} points", front.len());
    let radius = |e: &Value| num(&e["parameters"]["frame_radius"], "frame_radius");
    let (first, last) = (&front[0], front.last().unwrap());
    eprintln!(
        "scan: min sigma_p {min_p} at R = {r_p}, min sigma_r {min_r} at R = {r_r}; front ends at R = {} and {}",
        radius(first),
        radius(last)
    );
    // the ends: the single-objective minima, to the ends' refinement
    // tolerance (END_TOLERANCE = 1e-6) and the optimiser's
    let tol = 2.0 * cspr::explore::pareto::END_TOLERANCE;
    assert!((num(&first["sigma_p"], "") - min_p).abs() <= tol * min_p, "{first}");
    assert!((num(&last["sigma_r"], "") - min_r).abs() <= tol * min_r, "{last}");
    assert!((radius(first) - r_p).abs() < 5.0 && (radius(last) - r_r).abs() < 5.0);
    // every entry: the reference path's indices at its radius, on the
    // scanned front (between the two optima, sigma_p rising as sigma_r falls)
    let mut previous: Option<(f64, f64)> = None;
    for e in front {
        let (p, q) = (num(&e["sigma_p"], "sigma_p"), num(&e["sigma_r"], "sigma_r"));
        let (p_ref, q_ref) = means(radius(e), &points).unwrap();
        assert!((p - p_ref).abs() <= 1e-9 * p && (q - q_ref).abs() <= 1e-9 * q, "{e}");
        let rad = radius(e);
        assert!(
            rad >= r_r - 5.0 && rad <= r_p + 5.0,
            "R = {rad} is off the front [{r_r}, {r_p}]"
        );
        if let Some((p0, q0)) = previous {
            assert!(
                p > p0 && q < q0,
                "not ordered by sigma_p / not a trade-off: {p0},{q0} then {p},{q}"
            );
        }
        previous = Some((p, q));
        assert_eq!(e["feasible"], true);
    }
    // non-domination, pairwise
    for a in front {
        for b in front {
            let (pa, ra, pb, rb) = (
                num(&a["sigma_p"], ""),
                num(&a["sigma_r"], ""),
                num(&b["sigma_p"], ""),
                num(&b["sigma_r"], ""),
            );
            assert!(!(pa <= pb && ra <= rb && (pa < pb || ra < rb)), "{a} dominates {b}");
        }
    }
    // the epsilon grid: each interior point was optimised under a bound
    // p_lo + (p_hi - p_lo) k / (N - 1), k = 1 .. N - 2, on the sigma_p ratio
    // (the ends' ratios; N the points asked for), and meets it
    let n = r["points"].as_u64().unwrap() as usize;
    assert_eq!(n, 7);
    let ratio = |e: &Value| num(&e["sigma_p_ratio"], "sigma_p_ratio");
    let (p_lo, p_hi) = (ratio(first), ratio(last));
    let grid: Vec<f64> = (1..n - 1)
        .map(|k| p_lo + (p_hi - p_lo) * k as f64 / (n - 1) as f64)
        .collect();
    // (the ends and the weighted optimum, also on this front, have none)
    let interior: Vec<&Value> = front.iter().filter(|e| !e["bound"].is_null()).collect();
    assert_eq!(interior.len(), n - 2, "every interior search is on this front");
    assert!(
        first["bound"].is_null() && last["bound"].is_null(),
        "the ends have no eps"
    );
    for (e, want) in interior.iter().zip(&grid) {
        let bound = num(&e["bound"], "bound");
        assert_eq!(bound, *want, "an interior bound off the epsilon grid {grid:?}: {e}");
        assert!(ratio(e) <= bound * (1.0 + 1e-12), "the bound is not met: {e}");
    }
    let knee = r["knee"].as_u64().unwrap() as usize;
    assert!(
        knee > 0 && knee + 1 < front.len(),
        "the knee of a convex front is inside: {knee}"
    );
    let svg = std::fs::read_to_string(dir.path().join("front.svg")).unwrap();
    for needle in ["knee", "weighted optimum", "initial design", "rad/mm"] {
        assert!(svg.contains(needle), "the plot lacks {needle}");
    }
}

/// `cspr workspace` on each entry's design reproduces its metrics; the same
/// seed gives the same front; bad arguments are refused.
#[test]
fn entries_re_evaluate_and_the_front_is_deterministic() {
    let dir = TempDir::new().unwrap();
    let (o, r) = pareto(dir.path(), &spec(), &["--points=4"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    for (k, e) in r["front"]
        .as_array()
        .unwrap()
        .iter()
        .chain([&r["weighted"], &r["initial"]])
        .enumerate()
    {
        let design = write_json(dir.path(), &format!("d{k}.json"), &e["design"]);
        let w = run(&["workspace", design.to_str().unwrap()]);
        assert_eq!(w.status.code(), Some(0), "{}", text(&w.stderr));
        let mut got = parse_report(&text(&w.stdout));
        let mut want = e["metrics"].clone();
        for v in [&mut got, &mut want] {
            let m = v.as_object_mut().unwrap();
            for key in [
                "design",
                "unit",
                "format_version",
                "units",
                "grid",
                "tension_solver",
                "tension_limits",
                "wrench_set",
                "coupled",
                "build",
                "accuracy",
                "elapsed_s",
            ] {
                m.remove(key);
            }
        }
        assert_eq!(got, want, "entry {k}");
    }
    // the published schema, and the README's keys
    let schema = common::read_json(&common::manifest("schemas/pareto-report.schema.json"));
    let v = jsonschema::validator_for(&schema).unwrap();
    assert!(
        v.is_valid(&r),
        "{:?}",
        v.iter_errors(&r).map(|e| e.to_string()).collect::<Vec<_>>()
    );
    let mut keys: Vec<&str> = r.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort();
    let mut documented = vec![
        "tool",
        "name",
        "unit",
        "spec",
        "seed",
        "solver",
        "statistic",
        "scales",
        "points",
        "front",
        "knee",
        "dropped",
        "weighted",
        "initial",
        "third_axis",
        "interrupted",
        "evaluations",
        "elapsed_s",
        "units",
    ];
    documented.sort();
    assert_eq!(keys, documented);
    let mut entry: Vec<&str> = r["front"][0].as_object().unwrap().keys().map(String::as_str).collect();
    entry.sort();
    assert_eq!(
        entry,
        [
            "bound",
            "design",
            "feasible",
            "largest_margin",
            "margin_floor",
            "metrics",
            "min_tension_margin",
            "parameters",
            "sigma_p",
            "sigma_p_ratio",
            "sigma_r",
            "sigma_r_ratio",
            "tolerance_rotation"
        ]
    );
    assert_eq!(r["front"][0]["tolerance_rotation"], Value::Null);
    assert_eq!(r["third_axis"], Value::Null);
    let (_, again) = pareto(dir.path(), &spec(), &["--points=4", "--threads=1"]);
    assert_eq!(again["front"], r["front"]);
    assert_eq!(again["weighted"], r["weighted"]);
    let design_only = write_json(dir.path(), "plain.json", &r["initial"]["design"]);
    for (args, code, needle) in [
        (vec!["--points=1"], 2, "--points"),
        (vec!["--points=51"], 2, "--points"),
        (vec!["--plot=front.png"], 2, "SVG"),
    ] {
        let (o, _) = pareto(dir.path(), &spec(), &args);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {}", text(&o.stderr));
        assert!(text(&o.stderr).contains(needle), "{args:?}: {}", text(&o.stderr));
    }
    let o = run(&["pareto", design_only.to_str().unwrap()]);
    assert_ne!(o.status.code(), Some(0));
    assert!(text(&o.stderr).contains("family"), "{}", text(&o.stderr));
}

/// (mean sigma_p, mean sigma_r) at frame radius R and segment angle s (deg),
/// by the reference path; None when a point is singular or outside the SEW.
fn means_at(radius: f64, angle: f64, points: &[Vec3]) -> Option<(f64, f64)> {
    let (a, b) = symmetric_points(radius, 0.0, 90.0, 100.0, angle);
    let d = Design::new("", Unit::Mm, a, b, 1.2, 9.81, Tolerances::default()).ok()?;
    let (mut sp, mut sr) = (0.0, 0.0);
    for p in points {
        let r = evaluate(&d, p);
        if !r.in_sew {
            return None;
        }
        sp += r.position_indices?.sigma;
        sr += r.rotation_indices?.sigma;
    }
    Some((sp / points.len() as f64, sr / points.len() as f64))
}

/// Two free parameters where sigma_p ignores one (a midpoint design's
/// sigma_p does not depend on the segments, so not on the segment angle):
/// the sigma_p-alone optimum leaves the angle wherever the search put it,
/// and only the lexicographic refinement (then sigma_r, under sigma_p's
/// optimum) makes the sigma_p end non-dominated. Checked against a scan by
/// the reference path: the end's sigma_p is the smallest there is, and its
/// sigma_r the smallest at that sigma_p.
#[test]
fn the_sigma_p_end_is_refined_when_sigma_p_ignores_a_parameter() {
    let dir = TempDir::new().unwrap();
    let mut s = spec();
    s["family"]["segment_angle"] = json!({"min": -80.0, "max": 80.0, "init": 50.0});
    let (o, r) = pareto(dir.path(), &s, &["--points=3"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let points = grid_points(BOX.0, BOX.1, BOX.2);
    // the premise: sigma_p does not see the segment angle
    let (p1, _) = means_at(1500.0, 50.0, &points).unwrap();
    let (p2, _) = means_at(1500.0, -10.0, &points).unwrap();
    assert!(
        (p1 - p2).abs() <= 1e-12 * p1,
        "sigma_p depends on the angle: {p1} vs {p2}"
    );
    let sp = |radius: f64| means_at(radius, 0.0, &points).map_or(f64::INFINITY, |m| m.0);
    let (r_p, min_p) = minimum(&sp, 600.0, 3000.0);
    // the smallest sigma_r at R_p: scan the angle in 0.01 deg, then refine
    let sr = |angle: f64| means_at(r_p, angle / 100.0, &points).map_or(f64::INFINITY, |m| m.1);
    let (best_angle, min_r) = minimum(&sr, -8000.0, 8000.0);
    let end = &r["front"][0];
    let (p, q) = (num(&end["sigma_p"], "sigma_p"), num(&end["sigma_r"], "sigma_r"));
    eprintln!(
        "scan: min sigma_p {min_p} at R = {r_p}, then min sigma_r {min_r} at s = {} deg; end: {p}, {q} at {}",
        best_angle / 100.0,
        end["parameters"]
    );
    let tol = 2.0 * cspr::explore::pareto::END_TOLERANCE;
    assert!(
        p <= min_p * (1.0 + tol),
        "the end's sigma_p {p} is not the smallest, {min_p}"
    );
    // not weakly dominated: no design as good in sigma_p is better in sigma_r
    // (the end may gain a little more within its 1e-6 slack on sigma_p)
    assert!(
        q <= min_r * (1.0 + 1e-6),
        "the sigma_p end is dominated: sigma_r {q} where {min_r} is reached at the same sigma_p"
    );
}

/// The smallest tension under gravity over the task grid at frame radius R,
/// by the reference path (the margin without tension limits or a wrench
/// set); None when a point is singular.
fn min_tension(radius: f64, points: &[Vec3]) -> Option<f64> {
    let (a, b) = symmetric_points(radius, 0.0, 90.0, 100.0, 20.0);
    let d = Design::new("", Unit::Mm, a, b, 1.2, 9.81, Tolerances::default()).ok()?;
    let mut least = f64::INFINITY;
    for p in points {
        for t in evaluate(&d, p).tensions? {
            least = least.min(t);
        }
    }
    Some(least)
}

/// The third axis: with `"pareto": {"third_axis": "min_tension_margin"}`
/// the front gains margin levels and the largest-margin design. Here the
/// margin rises with R (a scan by the reference path says so), so the
/// largest margin is at the upper bound, R = 3000 mm, and equals the
/// reference path's there; every entry meets its level's bound, and no
/// entry dominates another in the three objectives.
#[test]
fn a_margin_axis_adds_levels_and_stays_non_dominated() {
    let dir = TempDir::new().unwrap();
    let mut s = spec();
    s["pareto"] = json!({"third_axis": "min_tension_margin", "levels": 3});
    let (o, r) = pareto(
        dir.path(),
        &s,
        &["--points=5", "--plot", dir.path().join("f.svg").to_str().unwrap()],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let points = grid_points(BOX.0, BOX.1, BOX.2);
    let scan: Vec<f64> = (6..=30)
        .map(|k| min_tension(100.0 * k as f64, &points).unwrap())
        .collect();
    assert!(scan.windows(2).all(|w| w[1] > w[0]), "{scan:?}");
    let axis = &r["third_axis"];
    assert_eq!(
        axis["settings"],
        json!({"third_axis": "min_tension_margin", "levels": 3})
    );
    let largest = num(&axis["largest_margin"], "largest_margin");
    let want = min_tension(3000.0, &points).unwrap();
    assert!((largest - want).abs() <= 1e-9 * want, "{largest} vs {want}");
    let floors: Vec<f64> = axis["margin_floors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| num(f, "floor"))
        .collect();
    assert_eq!(floors.len(), 2);
    assert!(floors[0] < floors[1] && floors[1] < largest, "{floors:?}");
    // evenly spaced up to the largest margin: lowest + (largest - lowest) l / 3
    let step = floors[1] - floors[0];
    assert!(
        (largest - floors[1] - step).abs() <= 1e-9 * largest,
        "{floors:?} {largest}"
    );
    // each raised level's design is known: above the sigma_p optimum both
    // indices rise with R, so the best design under floor f is the smallest
    // R whose margin reaches f (bisection on the reference path)
    for &f in &floors {
        let (mut lo, mut hi) = (1200.0, 3000.0);
        assert!(min_tension(lo, &points).unwrap() < f);
        while hi - lo > 1e-6 {
            let mid = 0.5 * (lo + hi);
            if min_tension(mid, &points).unwrap() >= f {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let at: Vec<f64> = r["front"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|e| e["margin_floor"].as_f64() == Some(f))
            .map(|e| num(&e["parameters"]["frame_radius"], "R"))
            .collect();
        assert_eq!(at.len(), 1, "floor {f}: {at:?}");
        assert!(
            (at[0] - hi).abs() < 0.05,
            "floor {f}: R = {} mm, bisection {hi} mm",
            at[0]
        );
    }
    // the first level is the two-index front of the same spec: each of its
    // designs is on the three-axis front
    let (o, plain) = pareto(dir.path(), &spec(), &["--points=5"]);
    assert_eq!(o.status.code(), Some(0));
    for e in plain["front"].as_array().unwrap() {
        let radius = num(&e["parameters"]["frame_radius"], "R");
        assert!(
            r["front"]
                .as_array()
                .unwrap()
                .iter()
                .any(|x| (num(&x["parameters"]["frame_radius"], "R") - radius).abs() < 1e-6
                    && x["margin_floor"].is_null()),
            "R = {radius} mm of the two-index front is missing"
        );
    }
    let front = r["front"].as_array().unwrap();
    let widest: Vec<&Value> = front.iter().filter(|e| e["largest_margin"] == true).collect();
    assert_eq!(widest.len(), 1);
    assert!((num(&widest[0]["parameters"]["frame_radius"], "R") - 3000.0).abs() < 1e-6);
    let mut levels_seen = std::collections::BTreeSet::new();
    let obj = |e: &Value| {
        (
            num(&e["sigma_p"], "sigma_p"),
            num(&e["sigma_r"], "sigma_r"),
            num(&e["min_tension_margin"], "margin"),
        )
    };
    for e in front {
        assert_eq!(e["feasible"], true);
        if let Some(f) = e["margin_floor"].as_f64() {
            assert!(num(&e["min_tension_margin"], "margin") >= f, "{e:#}");
            levels_seen.insert(floors.iter().position(|&x| x == f).expect("a floor of the report"));
        }
        // the margin is the reference path's smallest tension at that R
        let radius = num(&e["parameters"]["frame_radius"], "R");
        let m = min_tension(radius, &points).unwrap();
        assert!(
            (obj(e).2 - m).abs() <= 1e-9 * m.abs().max(1.0),
            "R = {radius}: {} vs {m}",
            obj(e).2
        );
    }
    assert_eq!(levels_seen.len(), 2, "every raised level has a point on the front");
    for a in front {
        for b in front {
            let (pa, ra, ma) = obj(a);
            let (pb, rb, mb) = obj(b);
            // to 1e-9 (relative for the indices, of the weight m g for margins)
            let (tol, weight) = (1e-9, 1.2 * 9.81);
            let no_worse = pa <= pb * (1.0 + tol) && ra <= rb * (1.0 + tol) && ma >= mb - tol * weight;
            let better = pa < pb * (1.0 - tol) || ra < rb * (1.0 - tol) || ma > mb + tol * weight;
            assert!(!(no_worse && better), "{a:#} dominates {b:#}");
        }
    }
    // sorted by sigma_p; the knee is a point of the spec's own level
    assert!(front.windows(2).all(|w| obj(&w[0]).0 <= obj(&w[1]).0));
    let knee = &front[r["knee"].as_u64().unwrap() as usize];
    assert!(knee["margin_floor"].is_null() && knee["largest_margin"] == false);
    let svg = std::fs::read_to_string(dir.path().join("f.svg")).unwrap();
    assert!(
        svg.contains("largest tension margin") && svg.contains("margin &gt;= "),
        "legend"
    );
}

/// Issue 20, item 7: the symmetric family is one robot every 120 deg of
/// `frame_rotation`; with the rotation free over a full turn, each front
/// entry has it reduced to one period [0, 120), its metrics are its
/// design's (re-evaluated by `cspr workspace`), and no two entries are one
/// layout (the same six exit points, in any order).
#[test]
fn rotated_copies_of_a_layout_count_once() {
    let dir = TempDir::new().unwrap();
    let mut s = spec();
    s["family"]["frame_rotation"] = json!({"min": 0.0, "max": 360.0, "init": 200.0});
    let (o, r) = pareto(dir.path(), &s, &["--points=5"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let front = r["front"].as_array().unwrap();
    let mut layouts: Vec<Vec<[i64; 3]>> = Vec::new();
    for (k, e) in front.iter().chain([&r["weighted"]]).enumerate() {
        let rot = e["parameters"]["frame_rotation"].as_f64().unwrap();
        assert!((0.0..120.0).contains(&rot), "entry {k}: frame_rotation {rot}");
        let design = write_json(dir.path(), &format!("r{k}.json"), &e["design"]);
        let w = run(&["workspace", design.to_str().unwrap()]);
        assert_eq!(w.status.code(), Some(0), "{}", text(&w.stderr));
        let got = parse_report(&text(&w.stdout));
        for key in ["sigma_p", "sigma_r", "min_tension_margin"] {
            assert_eq!(got[key], e["metrics"][key], "entry {k}: {key}");
        }
        if k < front.len() {
            // the exit points to 1e-3 mm, as a set
            let mut pts: Vec<[i64; 3]> = e["design"]["exit_points"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| std::array::from_fn(|c| (p[c].as_f64().unwrap() * 1e3).round() as i64))
                .collect();
            pts.sort();
            assert!(!layouts.contains(&pts), "entry {k} repeats a layout: {pts:?}");
            layouts.push(pts);
        }
    }
}
