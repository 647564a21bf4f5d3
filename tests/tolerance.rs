//! `cspr tolerance` (issue 8: manufacturing tolerances), through the binary
//! and the library on the shipped designs: closed forms of the built robot's
//! pose, the nonlinear vertex worst against the first-order worst, the grid
//! against the one-point route on any thread count, non-convergence reported
//! and left out, bad arguments refused naming the flag.

mod common;
use common::{manifest, num, parse_report, run, show, text};

use cspr::design::{Design, Vec3};
use cspr::pose::direct::DkOptions;
use cspr::pose::tolerance::{self, Placement, ToleranceOptions};
use serde_json::Value;

fn design(rel: &str) -> Design {
    cspr::cli::load_design(&manifest(rel)).unwrap()
}

fn path(rel: &str) -> String {
    manifest(rel).to_str().unwrap().to_string()
}

/// Run cspr, expect exit 0, parse the report strictly.
fn report(args: &[&str]) -> Value {
    let out = run(args);
    assert_eq!(out.status.code(), Some(0), "{}: {}", show(args), text(&out.stderr));
    parse_report(&text(&out.stdout))
}

fn solved(d: &Design, p: &Vec3, pl: &Placement) -> (Vec3, Vec3) {
    tolerance::placement_response(d, p, pl, &DkOptions::default())
        .unwrap()
        .expect("converged")
}

/// Every A_i moved by t moves the platform by t, every B_i by t moves it by
/// -t, without rotation (the same robot, moved): exact on the general
/// asymmetric design.
#[test]
fn common_shifts_move_the_platform_rigidly() {
    let d = design("designs/asymmetric-mm.json");
    let t = Vec3::new(1.5, -0.8, 2.2);
    let zero = [Vec3::zeros(); 6];
    for p in [Vec3::new(100.0, -50.0, -900.0), Vec3::new(-250.0, 180.0, -1300.0)] {
        let (dp, dphi) = solved(&d, &p, &Placement::new(&[t; 6], &zero));
        assert!((dp - t).norm() <= 1e-10 && dphi.norm() <= 1e-14, "{dp:?} {dphi:?}");
        let (dp, dphi) = solved(&d, &p, &Placement::new(&zero, &[t; 6]));
        assert!((dp + t).norm() <= 1e-10 && dphi.norm() <= 1e-14, "{dp:?} {dphi:?}");
    }
}

/// The reference case (tests/cases/reference-m: midpoint, symmetric,
/// tangential segments; the shipped designs/reference-m.json turns them 30
/// deg, so that its cables do not cross), P on
/// the axis at z0: both exit points of every pair moved apart by E each
/// along the segment. With R = I every length becomes sqrt(R^2 + z^2 + E^2)
/// (the shift is orthogonal to the radius and the axis), so the platform
/// rises to z = -sqrt(z0^2 - E^2) without turning: error |z0| - sqrt(z0^2 -
/// E^2), second order in E (the first-order model gives 0).
#[test]
fn exit_points_apart_on_the_axis_follow_the_closed_form() {
    let d = design("tests/cases/reference-m/design.json");
    for z0 in [-0.6f64, -1.0, -1.5] {
        let p = Vec3::new(0.0, 0.0, z0);
        for e in [5e-3, 5e-4] {
            let da: [Vec3; 6] = std::array::from_fn(|i| {
                let (bi, bj) = (d.b()[i - i % 2], d.b()[i - i % 2 + 1]);
                let u = (bi - bj).normalize() * e;
                if i % 2 == 0 {
                    u
                } else {
                    -u
                }
            });
            let pl = Placement::new(&da, &[Vec3::zeros(); 6]);
            let (dp, dphi) = solved(&d, &p, &pl);
            let rise = -z0 - (z0 * z0 - e * e).sqrt();
            assert!(
                (dp - Vec3::new(0.0, 0.0, rise)).norm() <= 1e-13 && dphi.norm() <= 1e-13,
                "z0 {z0}, E {e}: {dp:?} vs rise {rise}, {dphi:?}"
            );
            let (lp, lr) = tolerance::first_order_response(&d, &p, &pl).unwrap();
            assert!(lp.norm() <= 1e-15 && lr.norm() <= 1e-15);
        }
    }
}

/// The issue's case on a shipped design: pair (1,2)'s exit points moved
/// apart along the segment, off the axis. Midpoint architecture: the
/// first-order position error is 0, the rotation J_r g; the nonlinear angle
/// over |J_r g| is 1 + C E / size, C = 0.71 measured on this pose.
#[test]
fn one_pair_apart_turns_the_platform_as_first_order_predicts() {
    let d = design("designs/prototype-mm.json");
    let p = Vec3::new(300.0, -200.0, -900.0);
    let u = (d.b()[0] - d.b()[1]).normalize();
    for rel in [1e-3, 1e-4, 1e-5] {
        let e = rel * d.scale();
        let mut da = [Vec3::zeros(); 6];
        (da[0], da[1]) = (u * e, -u * e);
        let pl = Placement::new(&da, &[Vec3::zeros(); 6]);
        let (lp, lr) = tolerance::first_order_response(&d, &p, &pl).unwrap();
        assert!(lp.norm() <= 1e-12 * e && lr.norm() > 0.0, "{lp:?} {lr:?}");
        let (dp, dphi) = solved(&d, &p, &pl);
        let ratio = dphi.norm() / lr.norm();
        eprintln!(
            "E = {rel:e} size: angle / first order - 1 = {:.3} E / size",
            (ratio - 1.0) / rel
        );
        assert!((ratio - 1.0).abs() <= 10.0 * rel, "E = {rel:e} size: ratio {ratio}");
        assert!(dp.norm() <= 10.0 * e * rel, "|dp| = {:e} is not O(E^2)", dp.norm());
    }
}

/// One pose through the binary: the vertex worst is the first-order worst
/// to 1 + C E / size, C the same at E = 1e-3 and 1e-4 size (the deviation
/// is of first order in E: the model is exact to first order), the random
/// worst at or below it, and the report is the library's; a seed gives the
/// same report, another seed other samples.
#[test]
fn one_pose_meets_the_first_order_worst_at_the_vertices() {
    let file = path("designs/prototype-mm.json");
    let d = design("designs/prototype-mm.json");
    let p = Vec3::new(100.0, -50.0, -900.0);
    let mut constants = std::collections::BTreeMap::new();
    for rel in [1e-3, 1e-4] {
        let e = rel * d.scale();
        let es = e.to_string();
        let args = [
            "tolerance",
            &file,
            "--point=100,-50,-900",
            "--placement",
            &es,
            "--samples",
            "300",
        ];
        let v = report(&args);
        assert_eq!(v["units"]["rotation"], "rad");
        assert_eq!(
            (v["vertex"]["samples"].clone(), v["random"]["samples"].clone()),
            (64.into(), 300.into())
        );
        let fo = &v["first_order"];
        let (bp, br) = (num(&fo["position"], "position"), num(&fo["rotation"], "rotation"));
        assert!((bp - num(&fo["position_sensitivity"], "s") * e).abs() <= 1e-12 * bp);
        for (k, b) in [("position", bp), ("rotation", br)] {
            let vertex = num(&v["vertex"][format!("max_{k}_error")], k);
            let random = num(&v["random"][format!("max_{k}_error")], k);
            // measured 1 + C E / size with C = 2.1 (position), 16.8-19.0
            // (rotation) on the shipped prototype (segments 30 deg off
            // tangential); 2.0 and 2.8-5.0 on its earlier, nearly tangential
            // layout
            assert!(
                (vertex / b - 1.0).abs() <= 25.0 * rel,
                "{k}: vertex {vertex} vs first order {b}"
            );
            constants
                .entry(k)
                .or_insert_with(Vec::new)
                .push((vertex / b - 1.0) / rel);
            assert!(
                random <= vertex * (1.0 + 10.0 * rel),
                "{k}: random {random} > vertex {vertex}"
            );
            assert_eq!(v["worst"][format!("{k}_error")], serde_json::json!(vertex.max(random)));
            eprintln!("E = {rel:e} size: {k} C = {:.2}", (vertex / b - 1.0) / rel);
        }
        let lib = tolerance::analyse_tolerance(&d, &p, &ToleranceOptions::new(e, 300, 1)).unwrap();
        assert_eq!(
            num(&v["vertex"]["max_position_error"], "v"),
            lib.vertex.max_position_error.unwrap()
        );
        assert_eq!(
            num(&v["random"]["rms_rotation_error"], "r"),
            lib.random.unwrap().rms_rotation_error.unwrap()
        );
        assert_eq!(run(&args).stdout, run(&args).stdout);
        let mut other = args.to_vec();
        other.extend(["--seed", "7"]);
        let w = report(&other);
        assert_eq!(w["vertex"], v["vertex"]);
        assert_ne!(w["random"], v["random"]);
    }
    for (k, c) in constants {
        assert!((c[0] - c[1]).abs() <= 0.2 * c[1].abs(), "{k}: C {c:?} changes with E");
    }
}

/// A grid: the same report on 1 and 2 threads; its worst point's worst
/// error is the one-point route's at that point with the point's seed.
#[test]
fn grid_is_the_one_point_route_on_any_thread_count() {
    let file = path("designs/prototype-mm.json");
    let base = [
        "tolerance",
        file.as_str(),
        "--box=-300,-300,-1400,300,300,-600",
        "--n=3,3,2",
        "--placement=0.5",
        "--samples=100",
        "--seed=5",
    ];
    let one = run(&[&base[..], &["--threads", "1"]].concat());
    let two = run(&[&base[..], &["--threads", "2"]].concat());
    assert_eq!(one.status.code(), Some(0), "{}", text(&one.stderr));
    assert_eq!(one.stdout, two.stdout);
    let v = parse_report(&text(&one.stdout));
    assert_eq!(
        (v["points"].clone(), v["singular_points"].clone()),
        (18.into(), 0.into())
    );
    assert_eq!(v["solves"], 18 * 164);
    assert_eq!(v["unconverged"], 0);
    let grid = cspr::workspace::grid::Grid {
        min: [-300.0, -300.0, -1400.0],
        max: [300.0, 300.0, -600.0],
        n: [3, 3, 2],
    };
    for key in ["position", "rotation"] {
        let at: Vec<f64> = (0..3).map(|i| num(&v[key]["at"][i], "at")).collect();
        let k = (0..grid.len())
            .find(|&k| grid.point(k) == Vec3::new(at[0], at[1], at[2]))
            .expect("the worst point is a grid point");
        let seed = tolerance::point_seed(5, k).to_string();
        let point = format!("--point={},{},{}", at[0], at[1], at[2]);
        let w = report(&[
            "tolerance",
            &file,
            &point,
            "--placement=0.5",
            "--samples=100",
            "--seed",
            &seed,
        ]);
        assert_eq!(w["worst"][format!("{key}_error")], v[key]["max"], "{key}");
        // the first-order worst need not be at the same point: bounded by the grid's
        assert!(num(&w["first_order"][key], key) <= num(&v[format!("first_order_{key}")]["max"], key));
    }
}

/// Near the exit plane the built robot's lengths often have no pose near
/// the nominal one: those solves are counted in `unconverged`, left out of
/// the statistics and announced on stderr, never reported as a pose.
#[test]
fn unconverged_solves_are_reported_and_left_out() {
    let file = path("designs/prototype-mm.json");
    let args = ["tolerance", &file, "--point=0,0,-5", "--placement=1", "--samples=200"];
    let out = run(&args);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let v = parse_report(&text(&out.stdout));
    let unconverged = v["vertex"]["unconverged"].as_u64().unwrap() + v["random"]["unconverged"].as_u64().unwrap();
    assert!(unconverged > 0, "{v}");
    assert!(text(&out.stderr).contains(&format!(
        "{unconverged} of 264 direct-kinematics solves did not converge"
    )));
    // every reported worst placement gives, re-solved, the reported error
    let d = design("designs/prototype-mm.json");
    let p = Vec3::new(0.0, 0.0, -5.0);
    let placement = |w: &Value| {
        let arr = |k: &str| -> [Vec3; 6] { std::array::from_fn(|i| Vec3::from_fn(|c, _| num(&w[k][i][c], k))) };
        Placement::new(&arr("a"), &arr("b"))
    };
    for set in ["vertex", "random"] {
        let pl = placement(&v[set]["worst_position_placement"]);
        let (dp, _) = solved(&d, &p, &pl);
        assert_eq!(dp.norm(), num(&v[set]["max_position_error"], set));
    }
}

#[test]
fn bad_arguments_are_refused_naming_the_flag() {
    let file = path("designs/prototype-mm.json");
    let dir = tempfile::tempdir().unwrap();
    let mut spec = common::read_json(&manifest("designs/prototype-mm.json"));
    spec.as_object_mut().unwrap().remove("workspace");
    let bare = common::write_json(dir.path(), "bare.json", &spec);
    let bare = bare.to_str().unwrap();
    let p = "--point=0,0,-900";
    for (args, needle) in [
        (vec![file.as_str(), p, "--placement=0"], "--placement"),
        (vec![file.as_str(), p, "--placement=-1"], "--placement"),
        (vec![file.as_str(), p, "--placement=NaN"], "--placement"),
        (vec![file.as_str(), p, "--placement=inf"], "--placement"),
        (vec![file.as_str(), p, "--placement=1e4"], "of the design size"),
        (
            vec![file.as_str(), p, "--placement=1", "--samples=100000000"],
            "--samples",
        ),
        (vec![file.as_str(), "--point=0,0", "--placement=1"], "--point"),
        (
            vec![file.as_str(), "--point=0,0,0", "--placement=1"],
            "actuation-singular",
        ),
        (
            vec![file.as_str(), p, "--box=-1,-1,-2,1,1,-1", "--placement=1"],
            "--box",
        ),
        (vec![file.as_str(), "--placement=1", "--n=1000,1000,1000"], "--n"),
        (
            vec![file.as_str(), "--placement=1", "--n=100,100,100", "--samples=0"],
            "at most 100000 points",
        ),
        (
            vec![file.as_str(), "--placement=1", "--n=100,100,1", "--samples=100000"],
            "--samples",
        ),
        (
            vec![file.as_str(), "--placement=1", "--box=1,0,0,0,1,1", "--n=2,2,2"],
            "--box",
        ),
        (vec![bare, "--placement=1"], "give --point"),
        (vec![file.as_str(), p], "--placement"),
    ] {
        let mut argv = vec!["tolerance"];
        argv.extend(&args);
        let out = run(&argv);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{}: {err}", show(&argv));
        assert!(err.contains(needle), "{}: {err}", show(&argv));
        assert!(out.stdout.is_empty());
    }
}
