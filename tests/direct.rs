//! Direct kinematics (issue 8), through the binary and the library: the
//! lengths of a known pose (translational or rotated) give it back; lengths
//! no pose has are reported as such (exit 3, `converged: false`), never as
//! a wrong pose; bad arguments are usage errors naming the flag; the batch
//! form is the single solve.

mod common;
use common::{manifest, run};

use cspr::design::Vec3;
use cspr::pose::direct::{self, DkOptions};
use nalgebra::Rotation3;

fn design(rel: &str) -> cspr::design::Design {
    cspr::cli::load_design(&manifest(rel)).unwrap()
}

fn csv(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(",")
}

#[test]
fn dkp_returns_the_pose_whose_lengths_it_is_given() {
    let path = manifest("designs/prototype-mm.json");
    let path = path.to_str().unwrap();
    let d = design("designs/prototype-mm.json");
    for (p, phi) in [
        (Vec3::new(100.0, -50.0, -900.0), Vec3::zeros()),
        (Vec3::new(-320.0, 210.0, -1400.0), Vec3::new(0.05, -0.02, 0.11)),
        (Vec3::new(0.0, 0.0, -600.0), Vec3::new(-0.2, 0.1, 0.0)),
    ] {
        let l = direct::lengths(&d, &p, &Rotation3::new(phi));
        let out = run(&["dkp", path, &format!("--lengths={}", csv(&l))]);
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        for key in ["position", "rotation_vector", "residual", "iterations", "converged"] {
            assert!(!v[key].is_null(), "{key} missing: {v}");
        }
        assert_eq!(v["converged"], true);
        assert_eq!(v["units"]["rotation"], "rad");
        let got = |k: &str| Vec3::from_fn(|i, _| v[k][i].as_f64().unwrap());
        assert!((got("position") - p).norm() <= 1e-12 * d.scale(), "{v}");
        assert!((got("rotation_vector") - phi).norm() <= 1e-12, "{v}");
        assert!(v["residual"].as_f64().unwrap() <= 1e-12 * d.scale());
        // the same from a guess of the user's
        let out = run(&["dkp", path, &format!("--lengths={}", csv(&l)), "--guess=0,0,-1000"]);
        let w: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(w["guess"], serde_json::json!([0.0, 0.0, -1000.0]));
        assert!((Vec3::from_fn(|i, _| w["position"][i].as_f64().unwrap()) - p).norm() <= 1e-12 * d.scale());
    }
}

/// A pair whose two cables differ by far more than the pair's segment
/// allows (|rho_i - rho_j| <= |a_i - a_j| + |b_i - b_j|): no pose has these
/// lengths, and dkp says so instead of printing one.
#[test]
fn lengths_no_pose_has_are_reported_not_solved() {
    let path = manifest("designs/prototype-mm.json");
    let out = run(&["dkp", path.to_str().unwrap(), "--lengths=1500,1500,1488,1488,1508,5000"]);
    assert_eq!(out.status.code(), Some(3), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["converged"], false);
    assert_ne!(v["status"], "converged");
    assert!(v["residual"].as_f64().unwrap() > 100.0, "{v}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("no pose found"));
}

#[test]
fn dkp_rejects_bad_lengths_and_guesses() {
    let path = manifest("designs/prototype-mm.json");
    let path = path.to_str().unwrap();
    for (args, needle) in [
        (vec!["--lengths=1,2,3,4,5"], "expected 6 lengths"),
        (vec!["--lengths=1,2,3,4,5,-6"], "must be > 0"),
        (vec!["--lengths=1,2,3,4,5,0"], "must be > 0"),
        (vec!["--lengths=1,2,3,abc,5,6"], "'abc' is not a number"),
        (vec!["--lengths=1,2,3,4,5,1e9"], "out of range: lengths must be finite"),
        (vec!["--lengths=1,2,3,4,5,6", "--guess=0,0"], "--guess"),
        (vec![], "--lengths"),
    ] {
        let mut argv = vec!["dkp", path];
        argv.extend(&args);
        let out = run(&argv);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{argv:?}: {err}");
        assert!(err.contains(needle), "{argv:?}: {err}");
        assert!(out.stdout.is_empty());
    }
}

/// The batch form solves every set as the single solve does, bit for bit,
/// on any number of threads (rayon), with or without a common start.
#[test]
fn batch_is_the_single_solve() {
    let d = design("designs/asymmetric-mm.json");
    let sets: Vec<[f64; 6]> = (0..500)
        .map(|k| {
            let t = k as f64;
            let p = Vec3::new(
                200.0 * (0.7 * t).sin(),
                150.0 * (1.1 * t).cos(),
                -800.0 - 300.0 * (0.3 * t).sin(),
            );
            let phi = Vec3::new(0.05 * (1.9 * t).sin(), 0.04 * (0.5 * t).cos(), 0.08 * (0.8 * t).sin());
            direct::lengths(&d, &p, &Rotation3::new(phi))
        })
        .collect();
    let opts = DkOptions::default();
    let mut out = vec![direct::solve(&d, &sets[0], &Vec3::zeros(), &opts); sets.len()];
    direct::solve_batch(&d, &sets, None, &opts, &mut out);
    for (l, s) in sets.iter().zip(&out) {
        let one = direct::solve(&d, l, &direct::translational_guess(&d, l), &opts);
        assert_eq!(&one, s);
        assert!(s.converged(), "{s:?}");
    }
}

/// `cspr errors` (issue 8): at the 64 vertices the nonlinear errors meet
/// the first-order bounds, |ratio - 1| <= C D / size with C measured at
/// 0.27-1.4 on the reference designs (asserted with C = 10); random samples
/// stay at or below the vertex ratios; a seed gives the same report.
#[test]
fn errors_meet_the_first_order_bounds_at_the_vertices() {
    let path = manifest("designs/prototype-mm.json");
    let path = path.to_str().unwrap();
    let d = design("designs/prototype-mm.json");
    for rel in [1e-3, 1e-4] {
        let delta = rel * d.scale();
        let args = [
            "errors",
            path,
            "--point=100,-50,-900",
            "--delta",
            &delta.to_string(),
            "--samples",
            "300",
        ];
        let out = run(&args);
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let f = |a: &str, b: &str| v[a][b].as_f64().unwrap();
        for k in ["max_position_ratio", "max_rotation_ratio"] {
            assert!((f("vertex", k) - 1.0).abs() <= 10.0 * rel, "D = {rel:e} size: {k} {v}");
            assert!(f("random", k) <= f("vertex", k) + 10.0 * rel, "{k}: {v}");
        }
        assert_eq!(v["vertex"]["samples"], 64);
        assert_eq!(v["random"]["samples"], 300);
        assert_eq!(v["units"]["rotation"], "rad");
        let sigma_p = v["sigma_p"].as_f64().unwrap();
        assert!((v["bounds"]["position"].as_f64().unwrap() - sigma_p * delta).abs() <= 1e-12 * sigma_p * delta);
        // the same seed, the same report; another seed, other samples
        assert_eq!(run(&args).stdout, out.stdout);
        let mut other = args.to_vec();
        other.extend(["--seed", "99"]);
        let w: serde_json::Value = serde_json::from_slice(&run(&other).stdout).unwrap();
        assert_eq!(w["vertex"], v["vertex"]);
        assert_ne!(w["random"], v["random"]);
    }
}

/// `--plot` draws every solved sample: one dot per vertex and random sample
/// in each of the four panels (plus three legend dots per cloud and panel),
/// with the bounds of the report in the legend; the plot is written with the
/// report, and only as SVG.
#[test]
fn errors_plot_draws_every_sample_against_the_bounds() {
    let dir = tempfile::TempDir::new().unwrap();
    let path = manifest("designs/prototype-mm.json");
    let (svg, json) = (dir.path().join("clouds.svg"), dir.path().join("e.json"));
    let args = [
        "errors".as_ref(),
        path.as_os_str(),
        "--point=100,-50,-900".as_ref(),
        "--delta=2".as_ref(),
        "--samples=300".as_ref(),
        "--plot".as_ref(),
        svg.as_os_str(),
        "--out".as_ref(),
        json.as_os_str(),
    ];
    let out = run(&args);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v = common::read_json(&json);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"));
    let dots = text.matches("<circle").count();
    assert_eq!(dots, 4 * (64 + 300) + 4 * 2 * 3, "dots drawn");
    let bound = |k: &str| cspr::spec::fmt_num(v["bounds"][k].as_f64().unwrap());
    for (k, name) in [("position", "sigma_p D"), ("rotation", "sigma_r D")] {
        // the legend rounds to 4 digits: compare the leading ones
        let b = bound(k);
        assert!(
            text.contains(&format!("first-order bound {name} = {}", &b[..4])),
            "{k}: {b}"
        );
    }
    // the plot does not change the report
    let plain = run(&args[..5]);
    assert_eq!(
        serde_json::from_slice::<serde_json::Value>(&plain.stdout).unwrap(),
        v,
        "the report with and without --plot"
    );
    let png = dir.path().join("clouds.png");
    let bad = run(&[args[..5].to_vec(), vec!["--plot".as_ref(), png.as_os_str()]].concat());
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("SVG") && !png.exists());
}

/// A guess above the exit points finds the mirror image of the hanging
/// pose: a valid solution of the equations, reported with a warning.
#[test]
fn a_mirror_pose_above_the_exit_points_is_flagged() {
    let path = manifest("designs/prototype-mm.json");
    let path = path.to_str().unwrap();
    let d = design("designs/prototype-mm.json");
    let l = direct::lengths(&d, &Vec3::new(0.0, 0.0, -900.0), &Rotation3::identity());
    let lengths = format!("--lengths={}", csv(&l));
    let below = run(&["dkp", path, &lengths]);
    assert!(below.stderr.is_empty(), "{}", String::from_utf8_lossy(&below.stderr));
    let above = run(&["dkp", path, &lengths, "--guess=0,0,500"]);
    assert_eq!(above.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&above.stdout).unwrap();
    assert!((v["position"][2].as_f64().unwrap() - 900.0).abs() < 1e-9, "{v}");
    let err = String::from_utf8_lossy(&above.stderr);
    assert!(err.contains("outside the static equilibrium workspace"), "{err}");
}

#[test]
fn errors_rejects_bad_bounds_and_singular_poses() {
    let path = manifest("designs/prototype-mm.json");
    let path = path.to_str().unwrap();
    for (args, needle) in [
        (vec!["--point=0,0,-900", "--delta", "0"], "--delta"),
        (vec!["--point=0,0,-900", "--delta", "-1"], "--delta"),
        (vec!["--point=0,0,-900", "--delta", "1e6"], "of the design size"),
        (vec!["--point=0,0,-900", "--delta", "NaN"], "--delta"),
        (vec!["--point=0,0,0", "--delta", "1"], "actuation-singular"),
        (
            vec!["--point=0,0,-900", "--delta", "1", "--samples", "100000000"],
            "--samples",
        ),
        (vec!["--point=0,0", "--delta", "1"], "--point"),
    ] {
        let mut argv = vec!["errors", path];
        argv.extend(&args);
        let out = run(&argv);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{argv:?}: {err}");
        assert!(err.contains(needle), "{argv:?}: {err}");
        assert!(out.stdout.is_empty());
    }
}

/// The solver's convergence test is relative to the design's size: the same
/// robot in m, in mm, and enlarged to 100 m in mm (where an absolute
/// tolerance would sit below the residual's rounding floor) converges alike
/// (same status at every pose, no unconverged solve), with the residual
/// within the tolerance times the size, the pose found to 1e-9 of the size,
/// and the tolerance analysis's rotations (dimensionless) the same in all
/// three.
#[test]
fn convergence_does_not_depend_on_the_unit_or_the_size() {
    use cspr::defaults::{Tolerances, DK_TOLERANCE};
    use cspr::design::Design;
    use cspr::pose::tolerance::{analyse_tolerance, ToleranceOptions};
    use cspr::spec::Unit;
    let m = design("tests/cases/reference-m/design.json");
    let copy = |unit: Unit, k: f64| {
        Design::new(
            "scaled",
            unit,
            m.a().map(|v| v * k),
            m.b().map(|v| v * k),
            m.mass(),
            m.gravity(),
            Tolerances::default(),
        )
        .unwrap()
    };
    let designs = [
        ("m", m.clone(), 1.0),
        ("mm", copy(Unit::Mm, 1e3), 1e3),
        ("100 m in mm", copy(Unit::Mm, 1e5 / m.scale()), 1e5 / m.scale()),
    ];
    assert!((designs[2].1.scale() - 1e5).abs() < 1e-6, "a 100 m robot");
    // poses in m (of the m design), translated and rotated
    let poses: Vec<(Vec3, Vec3)> = (0..40)
        .map(|k| {
            let t = k as f64;
            (
                Vec3::new(
                    0.3 * (0.7 * t).sin(),
                    0.25 * (1.3 * t).cos(),
                    -0.9 - 0.4 * (0.4 * t).sin(),
                ),
                Vec3::new(0.04 * (1.7 * t).sin(), 0.03 * (0.6 * t).cos(), 0.06 * (0.9 * t).sin()),
            )
        })
        .collect();
    let opts = DkOptions::default();
    let mut statuses: Vec<Vec<String>> = Vec::new();
    for (name, d, k) in &designs {
        let mut st = Vec::new();
        for (p, phi) in &poses {
            let p = p * *k;
            let l = direct::lengths(d, &p, &Rotation3::new(*phi));
            let s = direct::solve(d, &l, &direct::translational_guess(d, &l), &opts);
            assert!(s.converged(), "{name}: {s:?}");
            assert!(
                s.residual <= DK_TOLERANCE * d.scale(),
                "{name}: residual {:e}",
                s.residual
            );
            assert!((s.position - p).norm() <= 1e-9 * d.scale(), "{name}: {s:?} vs {p:?}");
            st.push(format!("{:?}", s.status));
        }
        statuses.push(st);
    }
    assert_eq!(statuses[0], statuses[1], "m vs mm");
    assert_eq!(statuses[0], statuses[2], "m vs 100 m in mm");
    // the tolerance analysis: 64 vertices + 100 random placements, E = 1e-4
    // of the size, every solve converged, the same rotations
    let mut worst = Vec::new();
    for (name, d, k) in &designs {
        let a = analyse_tolerance(d, &(poses[0].0 * *k), &ToleranceOptions::new(1e-4 * d.scale(), 100, 3)).unwrap();
        let (solved, unconverged) = a.solves();
        assert_eq!((solved, unconverged), (164, 0), "{name}: solves");
        worst.push(a.worst_rotation_error().unwrap());
    }
    for w in &worst[1..] {
        assert!((w - worst[0]).abs() <= 1e-6 * worst[0], "rotations differ: {worst:?}");
    }
}

/// Length sets no pose has (one cable of a pose's set at 30 % or 200 % of
/// its length, breaking the pair bound |rho_i - rho_j| <= |a_i - a_j| +
/// |b_i - b_j|, or two cables set to 3 m and 5 cm), on three reference
/// geometries: the search never claims a pose, and it recognises its
/// least-squares minimum (the cost falling by less than 1e-9 of itself for
/// five steps) and stops there, reporting no pose, rather than spending the
/// iteration cap on ever smaller gains. Measured: 533 of 540 sets end
/// no-pose within 1000 iterations; without the stall test (or with its
/// counter broken) 492 do.
#[test]
fn impossible_lengths_end_at_their_least_squares_minimum() {
    let designs = [
        cspr::fixtures::reference_design(Vec3::new(0.013, -0.021, 0.008)),
        cspr::fixtures::reference_design(Vec3::zeros()),
        cspr::fixtures::clear_design(Vec3::zeros()),
    ];
    let opts = DkOptions {
        max_iterations: 1000,
        ..DkOptions::default()
    };
    // a fixed pseudo-random sequence (xorshift) in [-1, 1)
    let mut seed = 12345u64;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let (mut sets, mut stalled) = (0, 0);
    for d in &designs {
        for k in 0..60 {
            let p = Vec3::new(0.4 * rnd(), 0.4 * rnd(), -0.2 - 1.2 * rnd().abs());
            let phi = Vec3::new(0.2 * rnd(), 0.2 * rnd(), 0.3 * rnd());
            let l = direct::lengths(d, &p, &Rotation3::new(phi));
            let mut impossible = Vec::new();
            for f in [0.3, 2.0] {
                let mut m = l;
                m[k % 6] *= f;
                let (i, j) = (k % 6, (k % 6) ^ 1);
                let bound = (d.a()[i] - d.a()[j]).norm() + (d.b()[i] - d.b()[j]).norm();
                if (m[i] - m[j]).abs() > bound {
                    impossible.push((m, direct::translational_guess(d, &m)));
                }
            }
            let mut m = l;
            (m[0], m[1]) = (3.0, 0.05);
            impossible.push((m, Vec3::new(0.0, 0.0, -0.5)));
            for (m, start) in impossible {
                let s = direct::solve(d, &m, &start, &opts);
                assert!(!s.converged() && s.residual > 1e-3, "{m:?}: {s:?}");
                sets += 1;
                stalled += usize::from(s.status == direct::DkStatus::NoPose);
            }
        }
    }
    eprintln!("{stalled} of {sets} impossible sets ended at their least-squares minimum");
    assert!(sets >= 500, "{sets} impossible sets");
    assert!(
        stalled * 100 >= sets * 95,
        "{stalled} of {sets} impossible sets ended at their least-squares minimum"
    );
}
