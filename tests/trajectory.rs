//! `cspr simulate` and `cspr trajectory` (issue 8, the paper's Fig. 6),
//! through the binary, checked against routes that do not share their code:
//! the path and the cable lengths recomputed here from the design file, the
//! poses by `cspr dkp`, the indices by `cspr analyse`, and the exact pose of
//! an equal bias on all six cables.

mod common;
use common::{manifest, num, parse_report, run, show, text};

use nalgebra::{Rotation3, Vector3};
use serde_json::Value;
use std::path::{Path, PathBuf};

type V3 = Vector3<f64>;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cspr-trajectory-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn v3(v: &Value) -> V3 {
    V3::new(num(&v[0], "x"), num(&v[1], "y"), num(&v[2], "z"))
}

/// The exit and attachment points of a design file, read here.
fn points(design: &Path) -> ([V3; 6], [V3; 6]) {
    let d = common::read_json(design);
    let at = |key: &str| -> [V3; 6] { std::array::from_fn(|i| v3(&d[key][i])) };
    (at("exit_points"), at("attachment_points"))
}

/// The design size as cspr defines it (largest distance of an exit point
/// from their centroid or of an attachment point from P): only used to
/// scale tolerances, so the larger of the two is enough.
fn size(design: &Path) -> f64 {
    let (a, b) = points(design);
    let c = a.iter().sum::<V3>() / 6.0;
    a.iter()
        .map(|x| (x - c).norm())
        .chain(b.iter().map(|x| x.norm()))
        .fold(0.0, f64::max)
}

/// Run `cspr simulate` into `dir/log.csv`; the log's text.
fn simulate(design: &Path, dir: &Path, args: &[&str]) -> String {
    let out = dir.join("log.csv");
    let mut argv = vec!["simulate".to_string(), design.display().to_string()];
    argv.extend(args.iter().map(|s| s.to_string()));
    argv.extend(["--out".into(), out.display().to_string()]);
    let o = run(&argv);
    assert_eq!(o.status.code(), Some(0), "{}: {}", show(&argv), text(&o.stderr));
    std::fs::read_to_string(out).unwrap()
}

/// Run `cspr trajectory` on `dir/log.csv`; the report.
fn trajectory(design: &Path, dir: &Path) -> Value {
    let argv = [
        "trajectory".to_string(),
        design.display().to_string(),
        "--log".into(),
        dir.join("log.csv").display().to_string(),
    ];
    let o = run(&argv);
    assert_eq!(o.status.code(), Some(0), "{}: {}", show(&argv), text(&o.stderr));
    parse_report(&text(&o.stdout))
}

/// A data row of a log: t, commanded, measured, and the fields' text.
type Row = (f64, [f64; 6], [f64; 6], Vec<String>);

/// The data rows of a log: (t, commanded, measured), as numbers and as the
/// fields' text.
fn rows(csv: &str) -> Vec<Row> {
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().unwrap();
    assert!(header.starts_with("t_s,commanded_1_"), "{header}");
    lines
        .map(|l| {
            let f: Vec<String> = l.split(',').map(str::to_string).collect();
            let x: Vec<f64> = f.iter().map(|s| s.parse().unwrap()).collect();
            (
                x[0],
                std::array::from_fn(|i| x[1 + i]),
                std::array::from_fn(|i| x[7 + i]),
                f,
            )
        })
        .collect()
}

/// The minimum-jerk path through `w`, `duration` per segment, at time t.
fn path(w: &[V3], duration: f64, t: f64) -> V3 {
    let k = ((t / duration).floor() as usize).min(w.len() - 2);
    let tau = (t - k as f64 * duration) / duration;
    let s = 10.0 * tau.powi(3) - 15.0 * tau.powi(4) + 6.0 * tau.powi(5);
    w[k] + (w[k + 1] - w[k]) * s
}

/// A perfect encoder: the commanded lengths are |a_i - p - b_i| of the
/// path, the measured ones the same, and the analysis gives the path back
/// with no error.
#[test]
fn an_exact_encoder_gives_the_path_and_no_error() {
    for (rel, w) in [
        (
            "designs/prototype-mm.json",
            vec![
                V3::new(0.0, 0.0, -900.0),
                V3::new(300.0, -200.0, -1100.0),
                V3::new(-250.0, 150.0, -700.0),
            ],
        ),
        (
            "tests/cases/general-m/design.json",
            vec![V3::new(0.1, 0.0, -0.9), V3::new(-0.2, 0.1, -1.2)],
        ),
    ] {
        let design = manifest(rel);
        let dir = tmp("exact");
        let arg = |p: &V3| format!("{},{},{}", p.x, p.y, p.z);
        let mut args = vec![
            format!("--from={}", arg(&w[0])),
            format!("--to={}", arg(w.last().unwrap())),
        ];
        for p in &w[1..w.len() - 1] {
            args.push(format!("--via={}", arg(p)));
        }
        args.extend(["--duration=1.5".into(), "--rate=40".into()]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let csv = simulate(&design, &dir, &args);
        let (a, b) = points(&design);
        let scale = size(&design);
        let log = rows(&csv);
        let segments = w.len() - 1;
        assert_eq!(log.len(), 1 + (segments as f64 * 1.5 * 40.0) as usize, "{rel}");
        for (k, (t, c, m, _)) in log.iter().enumerate() {
            assert_eq!(*t, k as f64 / 40.0);
            assert_eq!(c, m);
            let p = path(&w, 1.5, *t);
            for i in 0..6 {
                assert!(
                    (c[i] - (a[i] - p - b[i]).norm()).abs() <= 1e-12 * scale,
                    "{rel} t {t} cable {i}"
                );
            }
        }
        let r = trajectory(&design, &dir);
        assert_eq!(r["units"]["time"], "s");
        let rows = r["rows"].as_array().unwrap();
        assert_eq!(rows.len(), log.len());
        for (row, (t, ..)) in rows.iter().zip(&log) {
            assert_eq!(row["status"], "ok", "{row}");
            let p = path(&w, 1.5, *t);
            assert!(
                (v3(&row["commanded_position"]) - p).norm() <= 1e-12 * scale,
                "{rel}: {row}"
            );
            assert!(num(&row["commanded_rotation_angle"], "angle") <= 1e-12, "{row}");
            assert!(num(&row["position_error"], "dp") <= 1e-12 * scale, "{row}");
            assert!(num(&row["rotation_angle"], "angle") <= 1e-12, "{row}");
            assert_eq!(num(&row["length_error"], "d rho"), 0.0);
            // no error, no ratio (the bound is 0)
            assert!(
                row["position_ratio"].is_null() && row["rotation_ratio"].is_null(),
                "{row}"
            );
        }
        let s = &r["summary"];
        assert_eq!(
            (s["ok"].as_u64(), s["unconverged"].as_u64()),
            (Some(log.len() as u64), Some(0))
        );
        assert!(s["max_position_ratio"].is_null());
    }
}

/// With noise, bias and quantisation every row's errors stay within their
/// first-order bounds up to the second-order allowance, and a few rows
/// agree with `cspr dkp` on the two length sets and with `cspr analyse` at
/// the commanded position.
#[test]
fn noisy_readings_stay_within_the_bounds_and_agree_with_dkp() {
    let design = manifest("designs/prototype-mm.json");
    let dpath = design.to_str().unwrap();
    let dir = tmp("noisy");
    let csv = simulate(
        &design,
        &dir,
        &[
            "--from=0,0,-900",
            "--via=300,-200,-1100",
            "--to=-250,150,-700",
            "--duration=3",
            "--rate=50",
            "--noise=0.3",
            "--quantisation=0.1",
            "--bias=0.2,-0.1,0,0.3,-0.2,0.1",
            "--seed=5",
        ],
    );
    let log = rows(&csv);
    let r = trajectory(&design, &dir);
    let scale = size(&design);
    let rows = r["rows"].as_array().unwrap();
    let mut worst: f64 = 0.0;
    for (row, (_, c, m, f)) in rows.iter().zip(&log) {
        assert_eq!(row["status"], "ok", "{row}");
        // |d rho|_inf from the log itself
        let d = (0..6).map(|i| (m[i] - c[i]).abs()).fold(0.0, f64::max);
        assert!((num(&row["length_error"], "d") - d).abs() <= 1e-12 * scale);
        assert!(d > 0.0, "{f:?}");
        let allowance = 1.0 + 10.0 * d / scale;
        for (err, bound, sigma) in [
            ("position_error", "position_bound", "sigma_p"),
            ("rotation_angle", "rotation_bound", "sigma_r"),
        ] {
            let (e, b) = (num(&row[err], err), num(&row[bound], bound));
            assert!((b - num(&row[sigma], sigma) * d).abs() <= 1e-12 * b);
            assert!(e <= b * allowance, "{err} {e} > {bound} {b}: {row}");
            worst = worst.max(e / b);
        }
    }
    eprintln!("largest ratio to the first-order bound: {worst:.4}");
    assert_eq!(r["summary"]["rows_over_position_bound"], 0);
    assert_eq!(r["summary"]["rows_over_rotation_bound"], 0);
    // a few rows by the other route
    for k in [0, 77, 150, 299] {
        let (_, _, _, f) = &log[k];
        let row = &rows[k];
        let dkp = |lengths: &[String]| -> Value {
            let o = run(&["dkp", dpath, &format!("--lengths={}", lengths.join(","))]);
            assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
            parse_report(&text(&o.stdout))
        };
        let (c, m) = (dkp(&f[1..7]), dkp(&f[7..13]));
        let (pc, pm) = (v3(&c["position"]), v3(&m["position"]));
        assert!((pc - v3(&row["commanded_position"])).norm() <= 1e-9 * scale, "row {k}");
        assert!((pm - v3(&row["measured_position"])).norm() <= 1e-9 * scale, "row {k}");
        let e = num(&row["position_error"], "dp");
        assert!(
            ((pm - pc).norm() - e).abs() <= 1e-9 * scale,
            "row {k}: {} vs {e}",
            (pm - pc).norm()
        );
        let rot = |v: &Value| Rotation3::new(v3(&v["rotation_vector"]));
        let angle = (rot(&m) * rot(&c).inverse()).angle();
        assert!((angle - num(&row["rotation_angle"], "angle")).abs() <= 1e-9, "row {k}");
        // sigma_p and sigma_r at the commanded position by cspr analyse
        let o = run(&["analyse", dpath, &format!("--point={},{},{}", pc.x, pc.y, pc.z)]);
        let a = parse_report(&text(&o.stdout));
        for key in ["sigma_p", "sigma_r"] {
            let (x, y) = (num(&a["poses"][0][key], key), num(&row[key], key));
            assert!((x - y).abs() <= 1e-9 * x, "row {k} {key}: {x} vs {y}");
        }
    }
}

/// The same bias b on all six cables: every pair keeps equal lengths, so
/// the measured pose is a translation (no rotation) to the point whose
/// distances from the pair exit points A*_k are rho_k + b; on the central
/// line of the symmetric reference design (A* on a circle of radius 1 m in
/// z = 0) that is straight down, to z' = -sqrt((sqrt(1 + z^2) + b)^2 - 1).
#[test]
fn an_equal_bias_translates_the_platform_without_rotating_it() {
    let b = 2e-3;
    for (rel, from, to) in [
        (
            "tests/cases/reference-m/design.json",
            "--from=0,0,-0.6",
            "--to=0,0,-1.4",
        ),
        (
            "tests/cases/general-m/design.json",
            "--from=0.1,0,-0.9",
            "--to=-0.2,0.1,-1.2",
        ),
    ] {
        let design = manifest(rel);
        let dir = tmp("bias");
        simulate(
            &design,
            &dir,
            &[from, to, "--duration=1", "--rate=10", &format!("--bias={b}")],
        );
        let r = trajectory(&design, &dir);
        let (a, att) = points(&design);
        let a_star: [V3; 3] = std::array::from_fn(|k| a[2 * k] - att[2 * k]);
        for row in r["rows"].as_array().unwrap() {
            assert!(num(&row["rotation_angle"], "angle") <= 1e-12, "{rel}: {row}");
            let (pc, pm) = (v3(&row["commanded_position"]), v3(&row["measured_position"]));
            for s in &a_star {
                assert!(((s - pm).norm() - (s - pc).norm() - b).abs() <= 1e-12, "{rel}: {row}");
            }
            if rel.contains("reference") {
                let zm = -(((1.0 + pc.z * pc.z).sqrt() + b).powi(2) - 1.0).sqrt();
                assert!(
                    pm.x.abs() <= 1e-12 && pm.y.abs() <= 1e-12 && (pm.z - zm).abs() <= 1e-12,
                    "{row}"
                );
            }
        }
    }
}

#[test]
fn a_seed_gives_the_same_log_and_another_seed_another() {
    let design = manifest("designs/prototype-mm.json");
    let args = [
        "--from=0,0,-900",
        "--to=200,100,-1000",
        "--rate=20",
        "--noise=0.2",
        "--quantisation=0.05",
    ];
    let (d1, d2, d3) = (tmp("seed1"), tmp("seed2"), tmp("seed3"));
    let a = simulate(&design, &d1, &args);
    let with_threads = {
        let out = d2.join("log.csv");
        let mut argv = vec!["--threads=1", "simulate", design.to_str().unwrap()];
        argv.extend(args);
        argv.extend(["--out", out.to_str().unwrap()]);
        assert_eq!(run(&argv).status.code(), Some(0));
        std::fs::read_to_string(out).unwrap()
    };
    assert_eq!(a, with_threads, "same seed, byte-identical (on 1 thread too)");
    let mut other = args.to_vec();
    other.push("--seed=2");
    let b = simulate(&design, &d3, &other);
    assert_ne!(a, b);
    // the same commanded lengths, other readings
    let (ra, rb) = (rows(&a), rows(&b));
    assert!(ra.iter().zip(&rb).all(|(x, y)| x.1 == y.1));
    assert!(ra.iter().zip(&rb).any(|(x, y)| x.2 != y.2));
    // the report does not depend on the threads either
    let report = |threads: &str, dir: &Path| {
        let o = run(&[
            threads,
            "trajectory",
            design.to_str().unwrap(),
            "--log",
            dir.join("log.csv").to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0));
        o.stdout
    };
    assert_eq!(report("--threads=1", &d1), report("--threads=2", &d1));
}

#[test]
fn malformed_logs_are_refused_with_line_and_column() {
    let design = manifest("designs/prototype-mm.json");
    let dir = tmp("malformed");
    let good = simulate(
        &design,
        &dir,
        &["--from=0,0,-900", "--to=100,0,-900", "--rate=2", "--duration=1"],
    );
    // 3 comment lines, the header on line 4, data from line 5
    assert_eq!(good.lines().take_while(|l| l.starts_with('#')).count(), 3);
    let line = |n: usize| good.lines().nth(n - 1).unwrap().to_string();
    let with_line = |n: usize, new: &str| {
        let mut l: Vec<String> = good.lines().map(str::to_string).collect();
        l[n - 1] = new.to_string();
        l.join("\n") + "\n"
    };
    let field = |n: usize, k: usize, v: &str| {
        let mut f: Vec<String> = line(n).split(',').map(str::to_string).collect();
        f[k - 1] = v.into();
        with_line(n, &f.join(","))
    };
    let cases: Vec<(String, &str)> = vec![
        (
            field(6, 3, "12x"),
            "line 6, column 3 (commanded_2_mm): '12x' is not a number",
        ),
        (
            field(5, 9, "inf"),
            "line 5, column 9 (measured_2_mm): 'inf' is not a finite number",
        ),
        (
            field(7, 13, "-3"),
            "line 7, column 13 (measured_6_mm): cable length -3 mm is not > 0",
        ),
        (
            field(6, 1, "0"),
            "line 6, column 1 (t_s): time 0 s is not after the previous row's 0 s (line 5)",
        ),
        (
            with_line(6, line(6).rsplit_once(',').unwrap().0),
            "line 6, column 13 (measured_6_mm): found 12 fields, expected 13",
        ),
        (
            with_line(4, &line(4).replace("_mm", "_m")),
            "line 4, column 2 (commanded_1_m): the log's lengths are in m, the design's in mm",
        ),
        (
            with_line(4, &line(4).replace("measured_4_mm", "measured_4")),
            "line 4, column 11 (measured_4): unknown column",
        ),
        ("# nothing\n".into(), "line 1: no header row"),
        (
            with_line(4, &line(4).replace(',', ";")),
            "line 4: the fields are separated by semicolons: expected commas",
        ),
        (
            with_line(4, &line(4).replace(',', "\t")),
            "line 4: the fields are separated by tabs",
        ),
        (
            with_line(4, &format!("{}\ns,mm,mm,mm,mm,mm,mm,mm,mm,mm,mm,mm,mm", line(4))),
            "line 5, column 1 (t_s): 's' is not a number (a units row under the header? start it with # to make it a comment)",
        ),
        (format!("{}\n", line(4)), "line 1: no data rows after the header"),
    ];
    let log = dir.join("bad.csv");
    let out = dir.join("out.json");
    for (csv, needle) in cases {
        std::fs::write(&log, &csv).unwrap();
        let o = run(&[
            "trajectory",
            design.to_str().unwrap(),
            "--log",
            log.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{needle}: {err}");
        assert!(
            err.contains(&format!("{}: {needle}", log.display())),
            "want {needle}\n got {err}"
        );
        assert!(!out.exists(), "nothing is written for a bad log");
    }
    // what a spreadsheet adds is read as the plain log: a byte-order mark,
    // quotes, CRLF and trailing empty columns
    let plain = {
        std::fs::write(&log, &good).unwrap();
        let o = run(&["trajectory", design.to_str().unwrap(), "--log", log.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        parse_report(&text(&o.stdout))
    };
    let spreadsheet: String = "\u{feff}".to_string()
        + &good
            .lines()
            .map(|l| {
                if l.starts_with('#') {
                    l.to_string()
                } else {
                    l.split(',').map(|f| format!("\"{f}\"")).collect::<Vec<_>>().join(",") + ",,"
                }
            })
            .collect::<Vec<_>>()
            .join("\r\n");
    std::fs::write(&log, &spreadsheet).unwrap();
    let o = run(&["trajectory", design.to_str().unwrap(), "--log", log.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(parse_report(&text(&o.stdout))["rows"], plain["rows"]);
    // not text at all
    std::fs::write(&log, b"t_s\n\xff\xfe").unwrap();
    let o = run(&["trajectory", design.to_str().unwrap(), "--log", log.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o.stderr).contains("line 2: not UTF-8"), "{}", text(&o.stderr));
}

#[test]
fn simulate_refuses_bad_arguments_naming_the_flag() {
    let design = manifest("designs/prototype-mm.json");
    let d = design.to_str().unwrap();
    let base = ["--from=0,0,-900", "--to=100,0,-900"];
    for (extra, flag, needle) in [
        (vec!["--rate=0"], "--rate", "expected a sample rate > 0"),
        (vec!["--rate=-5"], "--rate", "expected a sample rate > 0"),
        (vec!["--rate=NaN"], "--rate", "NaN"),
        (
            vec!["--rate=1e6", "--duration=10"],
            "--rate",
            "more than 1000000 samples",
        ),
        (vec!["--duration=0"], "--duration", "> 0 s"),
        (vec!["--noise=-1"], "--noise", "-1: expected a value >= 0"),
        (vec!["--noise=1e4"], "--noise", "0.1 of the design size"),
        (vec!["--quantisation=-0.1"], "--quantisation", ">= 0"),
        (vec!["--bias=1,2,3"], "--bias", "expected 6 biases"),
        (vec!["--bias=abc"], "--bias", "'abc' is not a number"),
        (vec!["--bias=-1e4"], "--bias", "0.1 of the design size"),
        (
            vec!["--via=5000,0,-900"],
            "--via",
            "'5000,0,-900': it is outside the static equilibrium workspace",
        ),
        (vec!["--via=0,0,0"], "--via", "actuation-singular"),
    ] {
        let mut argv = vec!["simulate", d];
        argv.extend(base);
        argv.extend(&extra);
        let o = run(&argv);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{argv:?}: {err}");
        assert!(err.contains(flag) && err.contains(needle), "{argv:?}: {err}");
        assert!(o.stdout.is_empty());
    }
    for (from, to, flag) in [
        ("--from=0,0,100", "--to=0,0,-900", "--from"),
        ("--from=0,0,-900", "--to=0,1e9,0", "--to"),
    ] {
        let o = run(&["simulate", d, from, to]);
        assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
        assert!(text(&o.stderr).contains(flag), "{}", text(&o.stderr));
    }
}

#[test]
fn the_plot_shows_both_errors_and_bounds_against_time() {
    let design = manifest("designs/prototype-mm.json");
    let dir = tmp("plot");
    simulate(
        &design,
        &dir,
        &["--from=0,0,-900", "--to=200,100,-1000", "--rate=20", "--noise=0.2"],
    );
    let (svg, json) = (dir.join("fig.svg"), dir.join("r.json"));
    let log = dir.join("log.csv");
    let argv = [
        "trajectory",
        design.to_str().unwrap(),
        "--log",
        log.to_str().unwrap(),
        "--out",
        json.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ];
    let o = run(&argv);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(o.stdout.is_empty());
    let s = std::fs::read_to_string(&svg).unwrap();
    for label in [
        "sigma_p |d rho|_inf [mm] (first-order bound)",
        "|dp|_2 [mm] (direct kinematics)",
        "sigma_r |d rho|_inf [rad] (first-order bound)",
        "t [s]",
        "position error [mm]",
        "rotation angle [rad]",
    ] {
        assert!(s.contains(label), "the plot lacks {label}");
    }
    assert_eq!(common::read_json(&json)["log"], log.to_str().unwrap());
    // a plot that is not SVG, and an output that is the log, are usage errors
    let o = run(&[
        "trajectory",
        design.to_str().unwrap(),
        "--log",
        log.to_str().unwrap(),
        "--plot",
        "x.png",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&[
        "trajectory",
        design.to_str().unwrap(),
        "--log",
        log.to_str().unwrap(),
        "--out",
        log.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
}

/// A log of another design is flagged; a log no row of which has a pose
/// (lengths in m under `_mm` headers) writes its report and exits 3 with a
/// hint at the unit.
#[test]
fn a_log_of_another_design_or_unit_is_flagged() {
    let design = manifest("designs/prototype-mm.json");
    let dir = tmp("flagged");
    let good = simulate(
        &design,
        &dir,
        &["--from=0,0,-900", "--to=100,0,-900", "--rate=2", "--duration=1"],
    );
    let log = dir.join("log.csv");
    std::fs::write(&log, &good).unwrap();
    let other = manifest("designs/asymmetric-mm.json");
    let o = run(&["trajectory", other.to_str().unwrap(), "--log", log.to_str().unwrap()]);
    assert!(
        text(&o.stderr).contains("was simulated for the design 'prototype_mm'"),
        "{}",
        text(&o.stderr)
    );
    // the same numbers in m
    let in_m: String = good
        .lines()
        .map(|l| {
            if l.starts_with('#') || l.starts_with("t_s") {
                return l.to_string();
            }
            let f: Vec<String> = l
                .split(',')
                .enumerate()
                .map(|(k, v)| {
                    if k == 0 {
                        v.to_string()
                    } else {
                        (v.parse::<f64>().unwrap() / 1000.0).to_string()
                    }
                })
                .collect();
            f.join(",")
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&log, in_m).unwrap();
    let o = run(&["trajectory", design.to_str().unwrap(), "--log", log.to_str().unwrap()]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("no row could be checked: no pose has the logged lengths (are they in mm"),
        "{err}"
    );
    let r = parse_report(&text(&o.stdout));
    assert_eq!(r["summary"]["ok"], 0);
    assert_eq!(r["summary"]["unconverged"], r["summary"]["rows"]);
}
