//! End-to-end tests of the `cspr` binary: the shipped reference cases, the
//! `--point` flag, every rejection path (exit code, message, no output file),
//! singular poses, and `cspr bench`.
//!
//! Expected numbers come only from `tests/cases/*/expected.json`; every other
//! check is derived from the output itself (e.g. |J_p s|_2 = sigma_p) or from
//! the inputs. Bad inputs are generated from the shipped good designs.

mod common;
use common::{parse_report, read_json, run, text, write_json};

use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};
use std::process::Output;

use serde_json::{json, Value};
use tempfile::TempDir;

const CASES: [&str; 2] = ["reference-m", "asymmetric-mm"];
const REL: f64 = 1e-9;

// ---------------------------------------------------------------- helpers

fn case_dir(case: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases").join(case)
}

fn design_path(case: &str) -> PathBuf {
    case_dir(case).join("design.json")
}

fn points_path(case: &str) -> PathBuf {
    case_dir(case).join("points.json")
}

/// An array of `OsString` arguments (paths and strings mixed freely).
macro_rules! args {
    ($($a:expr),* $(,)?) => { [$(OsString::from(AsRef::<OsStr>::as_ref(&$a))),*] };
}

/// Run, require success with an empty stderr, and return stdout.
fn run_ok(args: &[OsString]) -> String {
    let out = run(args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{args:?} failed\nstderr: {}",
        text(&out.stderr)
    );
    // a design whose cables cross in the region analysed says so (tests of
    // that warning are in tests/interference.rs); nothing else is expected
    let stderr = text(&out.stderr);
    let rest: Vec<&str> = stderr
        .lines()
        .filter(|l| !(l.starts_with("warning: ") && l.contains(": cables ") && l.contains(" cross ")))
        .collect();
    assert!(rest.is_empty(), "{args:?}: stderr not empty: {stderr}");
    String::from_utf8(out.stdout).expect("stdout is UTF-8")
}

fn analyse_ok(args: &[OsString]) -> Value {
    let mut full = args!["analyse"].to_vec();
    full.extend_from_slice(args);
    parse_report(&run_ok(&full))
}

fn poses(report: &Value) -> &Vec<Value> {
    report["poses"].as_array().expect("report has a poses array")
}

fn f(v: &Value, at: &str) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("{at}: expected a number, found {v}"))
}

fn numbers(v: &Value, at: &str) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("{at}: expected an array, found {v}"))
        .iter()
        .enumerate()
        .map(|(i, x)| f(x, &format!("{at}[{i}]")))
        .collect()
}

fn position(pose: &Value) -> Vec<f64> {
    numbers(&pose["position"], "position")
}

/// Compare `got` to `expected`: numbers to `REL` relative to the magnitude of
/// their innermost array (max |expected|) or of the scalar, booleans, strings
/// and nulls exactly, every key of an expected object must be present.
fn compare(expected: &Value, got: &Value, at: &str) {
    match expected {
        Value::Null => assert!(got.is_null(), "{at}: expected null, got {got}"),
        Value::Bool(b) => assert_eq!(got.as_bool(), Some(*b), "{at}: expected {b}, got {got}"),
        Value::String(s) => assert_eq!(got.as_str(), Some(s.as_str()), "{at}"),
        Value::Number(n) => {
            let e = n.as_f64().unwrap();
            let g = f(got, at);
            assert!(
                (g - e).abs() <= REL * e.abs(),
                "{at}: expected {e:e}, got {g:e} (tolerance {:e})",
                REL * e.abs()
            );
        }
        Value::Array(items) => {
            let g = got
                .as_array()
                .unwrap_or_else(|| panic!("{at}: expected an array, got {got}"));
            assert_eq!(g.len(), items.len(), "{at}: array length");
            if !items.is_empty() && items.iter().all(Value::is_number) {
                let e = numbers(expected, at);
                let gv = numbers(got, at);
                let mag = e.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
                for (i, (x, y)) in e.iter().zip(&gv).enumerate() {
                    assert!(
                        (y - x).abs() <= REL * mag,
                        "{at}[{i}]: expected {x:e}, got {y:e} (tolerance {:e} = 1e-9 * {mag:e})",
                        REL * mag
                    );
                }
            } else {
                for (i, (x, y)) in items.iter().zip(g).enumerate() {
                    compare(x, y, &format!("{at}[{i}]"));
                }
            }
        }
        Value::Object(map) => {
            for (k, x) in map {
                let y = got.get(k).unwrap_or_else(|| panic!("{at}: key {k} missing in output"));
                compare(x, y, &format!("{at}.{k}"));
            }
        }
    }
}

/// |J_block s|_2 for the rows of `jacobian` (null rows are not allowed here).
fn block_norm(jacobian: &[Vec<f64>], s: &[f64]) -> f64 {
    jacobian
        .iter()
        .map(|row| row.iter().zip(s).map(|(a, b)| a * b).sum::<f64>().powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The worst sign vector of a block is a sign vector with s_1 = +1, attains
/// sigma (|J s|_2 = sigma to 1e-9 relative), and no sign vector does better.
fn check_worst(pose: &Value, block: &str, rows: std::ops::Range<usize>, sigma_key: &str, at: &str) {
    let worst = &pose["worst_errors"][block];
    let sigma = &pose[sigma_key];
    if sigma.is_null() {
        assert!(
            worst.is_null(),
            "{at}: {sigma_key} is null but worst_errors.{block} = {worst}"
        );
        return;
    }
    let sigma = f(sigma, sigma_key);
    let s = numbers(worst, &format!("{at}.worst_errors.{block}"));
    assert_eq!(s.len(), 6, "{at}: worst_errors.{block} must have 6 entries");
    assert!(
        s.iter().all(|&x| x == 1.0 || x == -1.0),
        "{at}: worst_errors.{block} = {s:?} is not a sign vector"
    );
    assert_eq!(s[0], 1.0, "{at}: worst_errors.{block} must have s_1 = +1: {s:?}");
    let j: Vec<Vec<f64>> = rows
        .map(|r| numbers(&pose["jacobian"][r], &format!("{at}.jacobian[{r}]")))
        .collect();
    let norm = block_norm(&j, &s);
    assert!(
        (norm - sigma).abs() <= REL * sigma,
        "{at}: |J_{block} s|_2 = {norm:e} but {sigma_key} = {sigma:e} (s = {s:?})"
    );
    for bits in 0..64u32 {
        let t: Vec<f64> = (0..6).map(|c| if bits >> c & 1 == 1 { -1.0 } else { 1.0 }).collect();
        let n = block_norm(&j, &t);
        assert!(
            n <= sigma * (1.0 + REL),
            "{at}: sign vector {t:?} gives |J_{block} t|_2 = {n:e} > {sigma_key} = {sigma:e}"
        );
    }
}

/// The fields that are never null (only optional quantities may be null).
fn check_never_null(pose: &Value, at: &str) {
    assert_eq!(position(pose).len(), 3, "{at}: position");
    let lengths = numbers(&pose["lengths"], &format!("{at}.lengths"));
    assert_eq!(lengths.len(), 6, "{at}: lengths");
    assert!(
        lengths.iter().all(|l| l.is_finite() && *l >= 0.0),
        "{at}: lengths {lengths:?}"
    );
    f(&pose["det_m_sup"], &format!("{at}.det_m_sup"));
    f(&pose["pi_a"], &format!("{at}.pi_a"));
    assert!(pose["in_sew"].is_boolean(), "{at}: in_sew must be a boolean");
    let sing = &pose["singularity"];
    assert!(
        sing.is_null() || sing == "actuation" || sing == "constraint",
        "{at}: singularity = {sing}"
    );
    let jac = pose["jacobian"].as_array().expect("jacobian array");
    assert_eq!(jac.len(), 6, "{at}: jacobian rows");
    for (r, row) in jac.iter().enumerate() {
        if !row.is_null() {
            assert_eq!(numbers(row, &format!("{at}.jacobian[{r}]")).len(), 6);
        }
    }
}

fn write_text(dir: &Path, name: &str, t: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, t).unwrap();
    p
}

/// A copy of a shipped design changed by `edit`, written into `dir`.
fn design_variant(dir: &Path, case: &str, name: &str, edit: impl FnOnce(&mut Value)) -> PathBuf {
    let mut d = read_json(&design_path(case));
    edit(&mut d);
    write_json(dir, name, &d)
}

fn entries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

fn check_rejection(out: &Output, code: i32, needles: &[&str], what: &str) {
    let stderr = text(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(code),
        "{what}: exit code\nstderr: {stderr}\nstdout: {}",
        text(&out.stdout)
    );
    assert!(
        stderr.starts_with("error:"),
        "{what}: stderr must begin with 'error:': {stderr}"
    );
    for n in needles {
        assert!(stderr.contains(n), "{what}: stderr does not mention {n:?}: {stderr}");
    }
    assert!(out.stdout.is_empty(), "{what}: stdout not empty: {}", text(&out.stdout));
}

/// `cspr <args>` must fail with `code`, a message beginning with "error:" and
/// containing every needle, nothing on stdout; the same with `--out FILE`,
/// which must then not be created, with nothing else left in its folder.
fn expect_rejected(args: &[OsString], code: i32, needles: &[&str]) {
    let what = format!("{args:?}");
    check_rejection(&run(args), code, needles, &what);
    let dir = TempDir::new().unwrap();
    let target = dir.path().join("report.json");
    let mut with_out = args.to_vec();
    with_out.push("--out".into());
    with_out.push(target.clone().into());
    check_rejection(&run(&with_out), code, needles, &format!("{what} --out"));
    assert!(!target.exists(), "{what}: --out file was created");
    assert!(
        entries(dir.path()).is_empty(),
        "{what}: left files behind: {:?}",
        entries(dir.path())
    );
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

// ------------------------------------------------- 1. reference cases

fn check_case_report(case: &str, report: &Value) {
    let expected = read_json(&case_dir(case).join("expected.json"));
    let design = read_json(&design_path(case));
    assert_eq!(report["design"], design["name"], "{case}: top-level design");
    assert_eq!(report["unit"], design["unit"], "{case}: top-level unit");
    assert_eq!(report["design"], expected["design"], "{case}: design vs expected.json");
    assert_eq!(report["unit"], expected["unit"], "{case}: unit vs expected.json");
    let exp_poses = poses(&expected);
    let got_poses = poses(report);
    assert!(!exp_poses.is_empty(), "{case}: expected.json has no poses");
    assert_eq!(got_poses.len(), exp_poses.len(), "{case}: number of poses");
    assert_eq!(
        got_poses.len(),
        read_json(&points_path(case))["points"].as_array().unwrap().len(),
        "{case}: one pose per point"
    );
    for (i, (e, g)) in exp_poses.iter().zip(got_poses).enumerate() {
        let at = format!("{case} poses[{i}]");
        assert!(
            e.as_object().is_some_and(|m| !m.is_empty()),
            "{at}: empty expected pose"
        );
        compare(e, g, &at);
        check_never_null(g, &at);
        assert!(g.get("singularity").is_some(), "{at}: no singularity key");
        let we = g
            .get("worst_errors")
            .unwrap_or_else(|| panic!("{at}: no worst_errors key"));
        assert!(
            we.get("position").is_some() && we.get("rotation").is_some(),
            "{at}: worst_errors must have position and rotation: {we}"
        );
        // A pose with finite expected sigma_p and sigma_r is regular.
        if e["sigma_p"].is_number() && e["sigma_r"].is_number() {
            assert!(
                g["singularity"].is_null(),
                "{at}: regular pose reported {}",
                g["singularity"]
            );
        }
        check_worst(g, "position", 0..3, "sigma_p", &at);
        check_worst(g, "rotation", 3..6, "sigma_r", &at);
    }
}

#[test]
fn reference_cases_on_stdout_match_expected() {
    for case in CASES {
        let report = analyse_ok(&args![design_path(case), "--points", points_path(case)]);
        check_case_report(case, &report);
    }
}

#[test]
fn reference_cases_with_out_file_match_expected_and_stdout() {
    for case in CASES {
        let dir = TempDir::new().unwrap();
        let target = dir.path().join("report.json");
        let printed = run_ok(&args!["analyse", design_path(case), "--points", points_path(case)]);
        let quiet = run_ok(&args![
            "analyse",
            design_path(case),
            "--points",
            points_path(case),
            "--out",
            target
        ]);
        assert!(quiet.is_empty(), "{case}: --out must print nothing, printed {quiet}");
        assert_eq!(
            entries(dir.path()),
            vec!["report.json".to_string()],
            "{case}: folder content"
        );
        let written = std::fs::read_to_string(&target).unwrap();
        assert_eq!(written, printed, "{case}: --out file differs from stdout");
        check_case_report(case, &parse_report(&written));
        // Overwriting an existing file works and still leaves no temp files.
        run_ok(&args![
            "analyse",
            design_path(case),
            "--point",
            "0,0,-1",
            "--out",
            target
        ]);
        assert_eq!(poses(&read_json(&target)).len(), 1, "{case}: overwritten report");
        assert_eq!(
            entries(dir.path()),
            vec!["report.json".to_string()],
            "{case}: after overwrite"
        );
    }
}

// ------------------------------------------------------ 2. --point parsing

#[test]
fn point_flag_forms_and_order() {
    let d = design_path("reference-m");
    let spaced = run_ok(&args!["analyse", d, "--point", "0,0,-0.5"]);
    let joined = run_ok(&args!["analyse", d, "--point=0,0,-0.5"]);
    assert_eq!(spaced, joined, "--point X and --point=X must give the same report");
    let r = parse_report(&spaced);
    assert_eq!(poses(&r).len(), 1);
    assert_eq!(position(&poses(&r)[0]), vec![0.0, 0.0, -0.5]);

    // A value starting with a hyphen, in both forms.
    for form in [
        args!["--point", "-0.1,0.2,-0.7"].to_vec(),
        args!["--point=-0.1,0.2,-0.7"].to_vec(),
    ] {
        let mut a = args!["analyse", d].to_vec();
        a.extend(form);
        let out = run_ok(&a);
        let p = poses(&parse_report(&out))[0].clone();
        assert_eq!(position(&p), vec![-0.1, 0.2, -0.7], "{a:?}");
    }

    // Several flags accumulate in order; spaces around numbers are accepted.
    let r = analyse_ok(&args![
        d,
        "--point",
        "0,0,-0.5",
        "--point=-0.1,0.2,-0.7",
        "--point",
        "-0.3, 0.1 ,-1.2"
    ]);
    let got: Vec<Vec<f64>> = poses(&r).iter().map(position).collect();
    assert_eq!(
        got,
        vec![vec![0.0, 0.0, -0.5], vec![-0.1, 0.2, -0.7], vec![-0.3, 0.1, -1.2]]
    );
}

#[test]
fn point_flags_follow_points_file() {
    let case = "reference-m";
    let d = design_path(case);
    let file_points: Vec<Vec<f64>> = read_json(&points_path(case))["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| numbers(p, "points"))
        .collect();
    let single = analyse_ok(&args![d, "--point", "-0.1,0.2,-0.7"]);
    let from_file = analyse_ok(&args![d, "--points", points_path(case)]);
    // Flags before the file on the command line: the file's points still come first.
    let r = analyse_ok(&args![
        d,
        "--point",
        "-0.1,0.2,-0.7",
        "--points",
        points_path(case),
        "--point=0,0,-0.5"
    ]);
    let got: Vec<Vec<f64>> = poses(&r).iter().map(position).collect();
    let mut want = file_points.clone();
    want.push(vec![-0.1, 0.2, -0.7]);
    want.push(vec![0.0, 0.0, -0.5]);
    assert_eq!(got, want);
    // Each pose is the same whichever way its point was given.
    for (i, p) in poses(&from_file).iter().enumerate() {
        assert_eq!(&poses(&r)[i], p, "file pose {i} changed when combined with --point");
    }
    assert_eq!(&poses(&r)[file_points.len()], &poses(&single)[0]);
}

// ----------------------------------------------------- 3. rejection paths

#[test]
fn rejects_unreadable_or_malformed_design_files() {
    let dir = TempDir::new().unwrap();
    let missing = dir.path().join("no-such-design.json");
    expect_rejected(
        &args!["analyse", missing, "--point", "0,0,-1"],
        1,
        &[&s(&missing), "cannot read file"],
    );
    let not_json = write_text(dir.path(), "not-json.json", "this is not JSON\n");
    expect_rejected(
        &args!["analyse", not_json, "--point", "0,0,-1"],
        1,
        &[&s(&not_json), "at line 1 column"],
    );
    let empty = write_text(dir.path(), "empty.json", "");
    expect_rejected(
        &args!["analyse", empty, "--point", "0,0,-1"],
        1,
        &[&s(&empty), "file is empty"],
    );
    // A points file that does not exist.
    let missing_points = dir.path().join("no-such-points.json");
    expect_rejected(
        &args!["analyse", design_path("reference-m"), "--points", missing_points],
        1,
        &[&s(&missing_points), "cannot read file"],
    );
}

#[test]
fn rejects_missing_unknown_and_mistyped_fields() {
    let dir = TempDir::new().unwrap();
    let case = "reference-m";
    let cases: Vec<(PathBuf, Vec<&str>)> = vec![
        (
            design_variant(dir.path(), case, "no-mass.json", |d| {
                d.as_object_mut().unwrap().remove("mass");
            }),
            vec!["missing field `mass`"],
        ),
        (
            design_variant(dir.path(), case, "mas.json", |d| {
                let m = d.as_object_mut().unwrap();
                let v = m.remove("mass").unwrap();
                m.insert("mas".into(), v);
            }),
            vec!["unknown field `mas`"],
        ),
        (
            design_variant(dir.path(), case, "exit-point.json", |d| {
                d["exit_point"] = d["exit_points"].clone();
            }),
            vec!["unknown field `exit_point`"],
        ),
        (
            design_variant(dir.path(), case, "five.json", |d| {
                d["exit_points"].as_array_mut().unwrap().pop();
            }),
            vec!["exit_points", "expected 6 points", "found 5"],
        ),
        (
            design_variant(dir.path(), case, "two-coords.json", |d| {
                d["exit_points"][2].as_array_mut().unwrap().pop();
            }),
            vec!["exit_points[2]", "expected 3 coordinates", "found 2"],
        ),
        (
            design_variant(dir.path(), case, "string-coord.json", |d| {
                d["attachment_points"][1][1] = json!("x");
            }),
            vec!["attachment_points[1][1]", "\"x\"", "expected f64"],
        ),
        (
            design_variant(dir.path(), case, "cm.json", |d| d["unit"] = json!("cm")),
            vec!["unit", "`cm`"],
        ),
    ];
    for (path, needles) in cases {
        let mut n = vec![s(&path)];
        n.extend(needles.iter().map(|x| x.to_string()));
        let n: Vec<&str> = n.iter().map(String::as_str).collect();
        expect_rejected(&args!["analyse", path, "--point", "0,0,-1"], 1, &n);
    }
}

#[test]
fn rejects_out_of_range_and_nonpositive_values() {
    let dir = TempDir::new().unwrap();
    let case = "reference-m";
    // 1e400 cannot be held in a serde_json::Value: write a sentinel and replace it.
    let sentinel = design_variant(dir.path(), case, "sentinel.json", |d| d["mass"] = json!(123456.5));
    let huge_text = std::fs::read_to_string(&sentinel).unwrap().replace("123456.5", "1e400");
    assert!(huge_text.contains("1e400"));
    let huge = write_text(dir.path(), "huge.json", &huge_text);
    let cases: Vec<(PathBuf, Vec<&str>)> = vec![
        (huge, vec!["mass", "out of range"]),
        (
            design_variant(dir.path(), case, "far.json", |d| d["exit_points"][4][0] = json!(1e7)),
            vec!["exit_points[4][0]", "10000000", "out of range", "1e6"],
        ),
        (
            design_variant(dir.path(), case, "mass0.json", |d| d["mass"] = json!(0.0)),
            vec!["mass", "0 kg", "1e-6 to 1e6 kg"],
        ),
        (
            design_variant(dir.path(), case, "mass-1.json", |d| d["mass"] = json!(-1.0)),
            vec!["mass", "-1 kg", "1e-6 to 1e6 kg"],
        ),
        (
            design_variant(dir.path(), case, "g0.json", |d| d["gravity"] = json!(0.0)),
            vec!["gravity", "0 m/s^2", "1e-3 to 1e3 m/s^2"],
        ),
        (
            // the reference design shrunk to 1e-31 m
            design_variant(dir.path(), case, "tiny.json", |d| {
                for key in ["exit_points", "attachment_points"] {
                    for p in d[key].as_array_mut().unwrap() {
                        for x in p.as_array_mut().unwrap() {
                            *x = json!(x.as_f64().unwrap() * 1e-31);
                        }
                    }
                }
            }),
            vec!["exit_points", "across", "1e-30 m", "check the unit"],
        ),
        (
            design_variant(dir.path(), case, "noname.json", |d| d["name"] = json!("")),
            vec!["name", "must not be empty"],
        ),
        (
            design_variant(dir.path(), case, "blank-name.json", |d| d["name"] = json!("   ")),
            vec!["name", "must not be empty"],
        ),
    ];
    for (path, needles) in cases {
        let mut n = vec![s(&path)];
        n.extend(needles.iter().map(|x| x.to_string()));
        let n: Vec<&str> = n.iter().map(String::as_str).collect();
        expect_rejected(&args!["analyse", path, "--point", "0,0,-1"], 1, &n);
    }
}

#[test]
fn rejects_broken_and_degenerate_parallelograms() {
    let dir = TempDir::new().unwrap();
    for case in CASES {
        let unit = read_json(&design_path(case))["unit"].as_str().unwrap().to_string();
        // Move a_4 (index 3) by 1 mm in x (1e-3 in a metre design): pair (3,4)
        // mismatches by that much, far above the 1e-6 relative tolerance.
        let shift = if unit == "mm" { 1.0 } else { 1e-3 };
        let broken = design_variant(dir.path(), case, &format!("{case}-broken.json"), |d| {
            let x = f(&d["exit_points"][3][0], "a_4.x");
            d["exit_points"][3][0] = json!(x + shift);
        });
        let mismatch = format!("mismatch {shift:.3e} {unit}");
        expect_rejected(
            &args!["analyse", broken, "--point", "0,0,-1"],
            1,
            &[
                &s(&broken),
                "exit_points[3]",
                "pair (3,4)",
                "not a parallelogram",
                &mismatch,
            ],
        );
        // b_6 = b_5 and a_6 = a_5: pair (5,6) is degenerate.
        let degenerate = design_variant(dir.path(), case, &format!("{case}-degenerate.json"), |d| {
            d["exit_points"][5] = d["exit_points"][4].clone();
            d["attachment_points"][5] = d["attachment_points"][4].clone();
        });
        expect_rejected(
            &args!["analyse", degenerate, "--point", "0,0,-1"],
            1,
            &[&s(&degenerate), "attachment_points[5]", "pair (5,6)", "degenerate"],
        );
    }
}

#[test]
fn rejects_bad_points_files() {
    let dir = TempDir::new().unwrap();
    let d = design_path("reference-m");
    let cases: [(&str, &str, &[&str]); 9] = [
        (
            "two.json",
            r#"{"points": [[0, 0, -1], [1, 2]]}"#,
            &["points[1]", "found 2"],
        ),
        ("four.json", r#"{"points": [[1, 2, 3, 4]]}"#, &["points[0]", "found 4"]),
        ("entry.json", r#"{"points": [[0, 0, -1], 5]}"#, &["points[1]", "5"]),
        (
            "string.json",
            r#"{"points": [[0, 0, "a"]]}"#,
            &["points[0][2]", "\"a\""],
        ),
        ("scalar.json", "42", &["found a number"]),
        // A bare list of points instead of {"points": [...]}.
        (
            "bare.json",
            "[[0, 0, -1]]",
            &["expected a JSON object", "found an array"],
        ),
        (
            "unknown.json",
            r#"{"points": [[0, 0, -1]], "units": "m"}"#,
            &["unknown field `units`"],
        ),
        (
            "other-unit.json",
            r#"{"points": [[0, 0, -1]], "unit": "mm"}"#,
            &["unit", "the points are in mm", "is in m"],
        ),
        ("empty.json", r#"{"points": []}"#, &["points", "empty"]),
    ];
    for (name, body, needles) in cases {
        let p = write_text(dir.path(), name, body);
        let mut n = vec![s(&p)];
        n.extend(needles.iter().map(|x| x.to_string()));
        let n: Vec<&str> = n.iter().map(String::as_str).collect();
        expect_rejected(&args!["analyse", d, "--points", p], 1, &n);
        // Also when good --point values are given as well.
        expect_rejected(&args!["analyse", d, "--points", p, "--point", "0,0,-1"], 1, &n);
    }
}

#[test]
fn rejects_bad_point_flags_and_no_points() {
    let d = design_path("reference-m");
    expect_rejected(
        &args!["analyse", d, "--point", "0,0"],
        2,
        &["--point", "0,0", "expected 3 coordinates", "found 2"],
    );
    expect_rejected(
        &args!["analyse", d, "--point", "0,a,-1"],
        2,
        &["--point", "0,a,-1", "'a' is not a number"],
    );
    expect_rejected(
        &args!["analyse", d, "--point", "0,0,-1", "--point=-1,0,x"],
        2,
        &["--point", "-1,0,x", "'x' is not a number"],
    );
    expect_rejected(
        &args!["analyse", d, "--point", "0,0,1e7"],
        2,
        &["--point", "0,0,1e7", "out of range"],
    );
    expect_rejected(&args!["analyse", d], 2, &["no positions given"]);
}

#[test]
fn usage_errors_exit_2() {
    let d = design_path("reference-m");
    expect_rejected(&args!["analyse", d, "--point", "0,0,-1", "--bogus"], 2, &["--bogus"]);
    expect_rejected(&args!["analyse", "--point", "0,0,-1"], 2, &["<DESIGN>"]);
    // (Not through expect_rejected: a trailing --out would become --point's value.)
    check_rejection(
        &run(&args!["analyse", d, "--point"]),
        2,
        &["--point"],
        "--point without value",
    );
    expect_rejected(&args!["frobnicate"], 2, &["frobnicate"]);
}

#[test]
fn unwritable_out_is_rejected_and_leaves_nothing() {
    let dir = TempDir::new().unwrap();
    let target = dir.path().join("missing-folder").join("report.json");
    let out = run(&args![
        "analyse",
        design_path("reference-m"),
        "--point",
        "0,0,-1",
        "--out",
        target
    ]);
    check_rejection(
        &out,
        1,
        &[&s(&target), "cannot write output"],
        "--out into a missing folder",
    );
    assert!(!target.exists());
    assert!(entries(dir.path()).is_empty(), "left files: {:?}", entries(dir.path()));
    // A folder as the output file.
    let out = run(&args![
        "analyse",
        design_path("reference-m"),
        "--point",
        "0,0,-1",
        "--out",
        dir.path()
    ]);
    check_rejection(&out, 1, &[&s(dir.path()), "cannot write output"], "--out onto a folder");
    assert!(entries(dir.path()).is_empty(), "left files: {:?}", entries(dir.path()));
}

// ------------------------------------------------------- 4. singular poses

fn check_singular_pose(pose: &Value, at: &str) {
    check_never_null(pose, at);
    assert!(!pose["singularity"].is_null(), "{at}: not reported singular: {pose}");
    assert_eq!(pose["in_sew"], json!(false), "{at}: in_sew");
    assert!(
        pose["tensions"].is_null(),
        "{at}: tensions must be null: {}",
        pose["tensions"]
    );
    check_worst(pose, "position", 0..3, "sigma_p", at);
    check_worst(pose, "rotation", 3..6, "sigma_r", at);
}

#[test]
fn actuation_singularity_on_plane_pi() {
    // reference-m: the A* triangle and every b_i lie in z = 0 (midpoint design),
    // so P = (0, 0, 0) is on the plane Pi.
    let design = read_json(&design_path("reference-m"));
    for key in ["exit_points", "attachment_points"] {
        for p in design[key].as_array().unwrap() {
            assert_eq!(numbers(p, key)[2], 0.0, "reference-m is expected to be planar");
        }
    }
    let r = analyse_ok(&args![design_path("reference-m"), "--point", "0,0,0"]);
    let pose = &poses(&r)[0];
    let at = "reference-m (0,0,0)";
    check_singular_pose(pose, at);
    assert_eq!(pose["singularity"], json!("actuation"), "{at}");
    assert!(pose["sigma_p"].is_null(), "{at}: sigma_p = {}", pose["sigma_p"]);
    for r in 0..3 {
        assert!(pose["jacobian"][r].is_null(), "{at}: jacobian row {r} must be null");
    }
    for k in ["sigma_p_xy", "sigma_p_z", "spectral_p", "inf_p", "pair_tensions"] {
        assert!(pose[k].is_null(), "{at}: {k} must be null, is {}", pose[k]);
    }
    assert_eq!(f(&pose["det_m_sup"], "det_m_sup"), 0.0, "{at}: det_m_sup");
}

/// A midpoint design with integer coordinates (exact in JSON and f64) built
/// from asymmetric-mm: A*_k and b_i rounded to whole millimetres.
fn integer_design() -> (Value, [[f64; 3]; 3]) {
    let mut d = read_json(&design_path("asymmetric-mm"));
    let a = d["exit_points"].clone();
    let b = d["attachment_points"].clone();
    let mut exits = Vec::new();
    let mut attach = Vec::new();
    let mut stars = [[0.0; 3]; 3];
    for k in 0..3 {
        let ai = numbers(&a[2 * k], "a");
        let bi = numbers(&b[2 * k], "b");
        let bk: Vec<f64> = bi.iter().map(|x| x.round()).collect();
        let star: Vec<f64> = (0..3).map(|c| (ai[c] - bi[c]).round()).collect();
        stars[k] = [star[0], star[1], star[2]];
        for sign in [1.0, -1.0] {
            attach.push((0..3).map(|c| sign * bk[c]).collect::<Vec<f64>>());
            exits.push((0..3).map(|c| star[c] + sign * bk[c]).collect::<Vec<f64>>());
        }
    }
    d["exit_points"] = json!(exits);
    d["attachment_points"] = json!(attach);
    d["name"] = json!("integer_midpoint");
    (d, stars)
}

#[test]
fn zero_length_cable_poses_are_singular() {
    // reference-m at p = a_1 - b_1 (computed from the file's values).
    let design = read_json(&design_path("reference-m"));
    let a1 = numbers(&design["exit_points"][0], "a_1");
    let b1 = numbers(&design["attachment_points"][0], "b_1");
    let p: Vec<f64> = (0..3).map(|c| a1[c] - b1[c]).collect();
    let dir = TempDir::new().unwrap();
    let pts = write_json(dir.path(), "p.json", &json!({ "points": [p] }));
    let r = analyse_ok(&args![design_path("reference-m"), "--points", pts]);
    check_singular_pose(&poses(&r)[0], "reference-m p = a_1 - b_1");

    // An exact (integer) design, P at each A*_k in turn: the pair's two cables
    // have length exactly zero. A regular pose first, to show the design is sane.
    let (design, stars) = integer_design();
    let dpath = write_json(dir.path(), "integer.json", &design);
    let mut points = vec![vec![0.0, 0.0, -900.0]];
    points.extend(stars.iter().map(|s| s.to_vec()));
    let pts = write_json(dir.path(), "stars.json", &json!({ "points": points }));
    let r = analyse_ok(&args![dpath, "--points", pts]);
    let ps = poses(&r);
    assert_eq!(ps.len(), 4);
    let regular = &ps[0];
    check_never_null(regular, "integer design (0,0,-900)");
    assert!(
        regular["singularity"].is_null(),
        "integer design must be regular at (0,0,-900)"
    );
    check_worst(regular, "position", 0..3, "sigma_p", "integer design (0,0,-900)");
    for k in 0..3 {
        let at = format!("integer design p = A*_{}", k + 1);
        let pose = &ps[k + 1];
        check_singular_pose(pose, &at);
        let lengths = numbers(&pose["lengths"], "lengths");
        assert_eq!(
            (lengths[2 * k], lengths[2 * k + 1]),
            (0.0, 0.0),
            "{at}: lengths {lengths:?}"
        );
    }
}

/// p = a_1 - b_1 of the shipped asymmetric-mm design: the cable length is
/// rounding noise (about 1e-14 mm), which must count as zero length.
#[test]
fn zero_length_cable_of_shipped_asymmetric_design_is_singular() {
    let design = read_json(&design_path("asymmetric-mm"));
    let a1 = numbers(&design["exit_points"][0], "a_1");
    let b1 = numbers(&design["attachment_points"][0], "b_1");
    let p: Vec<f64> = (0..3).map(|c| a1[c] - b1[c]).collect();
    let dir = TempDir::new().unwrap();
    let pts = write_json(dir.path(), "p.json", &json!({ "points": [p] }));
    let r = analyse_ok(&args![design_path("asymmetric-mm"), "--points", pts]);
    check_singular_pose(&poses(&r)[0], "asymmetric-mm p = a_1 - b_1");
}

/// serde's derived struct deserialisers would also accept a JSON array in
/// place of an object (a points file `[[[0, 0, -1]]]`, a design written as a
/// positional array): both must be rejected.
#[test]
fn arrays_in_place_of_objects_are_rejected() {
    let dir = TempDir::new().unwrap();
    let p = write_text(dir.path(), "nested.json", "[[[0, 0, -1]]]");
    expect_rejected(
        &args!["analyse", design_path("reference-m"), "--points", p],
        1,
        &[&s(&p)],
    );
    let d = read_json(&design_path("reference-m"));
    let positional = json!([
        d["name"],
        d["unit"],
        d["exit_points"],
        d["attachment_points"],
        d["mass"]
    ]);
    let dp = write_json(dir.path(), "positional.json", &positional);
    expect_rejected(&args!["analyse", dp, "--point", "0,0,-1"], 1, &[&s(&dp)]);
}

// ------------------------------------------------------------- 5. bench

#[test]
fn bench_reports_positive_rates() {
    let out = run_ok(&args!["bench", "--poses", "20000"]);
    let v = parse_report(&out);
    for k in [
        "sensitivity_poses_per_second",
        "midpoint_poses_per_second",
        "full_poses_per_second",
        "fma_vectors_per_second_peak",
        "fma_peak_gflops",
        "lanes",
        "threads",
    ] {
        let x = f(&v[k], k);
        assert!(x.is_finite() && x > 0.0, "{k} = {x}");
    }
    assert!(
        v["threads"].as_u64().is_some_and(|t| t >= 1),
        "threads = {}",
        v["threads"]
    );
}

/// `--threads N` (issue 9, item 17) sets the worker threads of every
/// parallel command (bench reports how many it used) and changes no byte of
/// a result; 0 or an absurd count is a usage error naming the flag.
#[test]
fn threads_flag_sets_the_workers_and_changes_no_result() {
    let v = parse_report(&run_ok(&args!["bench", "--poses", "2000", "--threads", "3"]));
    assert_eq!(v["threads"], 3);
    let proto = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/prototype-mm.json");
    let ws = |t: &str| run_ok(&args!["workspace", proto, "--n", "23,19,17", "--threads", t]);
    let without_time = |s: String| {
        let mut v: serde_json::Value = serde_json::from_str(&s).unwrap();
        v.as_object_mut().unwrap().remove("elapsed_s");
        v
    };
    assert_eq!(without_time(ws("1")), without_time(ws("2")));
    let map = |t: &str| run_ok(&args!["map", proto, "--z", "-900", "--n", "31,29", "--threads", t]);
    assert_eq!(map("1"), map("4"));
    let profile = |t: &str| {
        run_ok(&args![
            "profile",
            proto,
            "--x",
            "100",
            "--y",
            "50",
            "--z-min",
            "-2000",
            "--z-max",
            "-200",
            "--threads",
            t
        ])
    };
    assert_eq!(profile("1"), profile("2"));
    for bad in ["0", "100000", "two"] {
        let out = run(&args!["analyse", proto, "--point", "0,0,-900", "--threads", bad]);
        check_rejection(&out, 2, &["--threads"], "--threads");
    }
}

/// One parser and one range check for every coordinate (issue 9, item 22):
/// a point, a box, a slice, a single height and a spec file's coordinate out
/// of range all get the same words, naming the flag or field (exit 2 for a
/// flag, 1 for a file).
#[test]
fn every_coordinate_has_one_range_check_and_one_wording() {
    let proto = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/prototype-mm.json");
    let words = "is out of range: coordinates must be finite with magnitude <= 1e6";
    let cases: Vec<(Vec<OsString>, &str)> = vec![
        (args!["analyse", proto, "--point", "0,0,1e7"].to_vec(), "--point"),
        (args!["analyse", proto, "--point", "0,inf,-5"].to_vec(), "--point"),
        (
            args!["workspace", proto, "--box=-1,-1,-1,1,1,1e7", "--n", "2,2,2"].to_vec(),
            "--box",
        ),
        (
            args!["map", proto, "--z", "-900", "--box2d=-1e7,-1,1,1"].to_vec(),
            "--box2d",
        ),
        (args!["map", proto, "--z", "NaN"].to_vec(), "--z"),
        (
            args!["profile", proto, "--x", "0", "--y", "0", "--z-min", "-1e9", "--z-max", "0"].to_vec(),
            "--z-min",
        ),
    ];
    for (argv, flag) in cases {
        let out = run(&argv);
        check_rejection(&out, 2, &[flag, words], &format!("{argv:?}"));
    }
    let dir = TempDir::new().unwrap();
    let mut d = read_json(&proto);
    d["exit_points"][4][0] = json!(1e7);
    let bad = write_json(dir.path(), "far.json", &d);
    let out = run(&args!["analyse", bad, "--point", "0,0,-900"]);
    check_rejection(&out, 1, &["exit_points[4][0]", words], "spec coordinate");
}

#[test]
fn bench_rejects_zero_and_bad_poses() {
    let out = run(&args!["bench", "--poses", "0"]);
    check_rejection(&out, 2, &["--poses"], "bench --poses 0");
    let out = run(&args!["bench", "--poses", "-5"]);
    check_rejection(&out, 2, &["-5"], "bench --poses -5");
}

/// `analyse` honours the spec's tension limits and wrench set (issue 9,
/// item 15): every pose has the workspace engine's `tension_margin` and
/// `wrench_feasible`; a pose in the static workspace whose tensions break
/// the limits is not wrench-feasible; without limits the margin is the
/// smallest tension and `wrench_feasible` is null.
#[test]
fn analyse_reports_tension_margins() {
    let dir = TempDir::new().unwrap();
    let proto = Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/prototype-mm.json");
    let points = ["0,0,-900", "690,690,-250", "-500,300,-1500"];
    let mut argv: Vec<OsString> = args!["analyse", proto].to_vec();
    for p in points {
        argv.push("--point".into());
        argv.push(p.into());
    }
    let report = parse_report(&run_ok(&argv));
    let mut saw = (false, false);
    for (i, p) in points.iter().enumerate() {
        let pose = &report["poses"][i];
        let t = pose["tension_margin"].as_f64().expect("a margin");
        assert_eq!(pose["wrench_feasible"].as_bool(), Some(t >= 0.0));
        if pose["in_sew"] == true && t < 0.0 {
            saw.0 = true;
        }
        if t >= 0.0 {
            saw.1 = true;
        }
        // the same margin as cspr workspace on a one-point grid at the pose
        let c: Vec<f64> = p.split(',').map(|x| x.parse().unwrap()).collect();
        let csv = dir.path().join(format!("g{i}.csv"));
        let bx = format!(
            "--box={},{},{},{},{},{}",
            c[0],
            c[1],
            c[2],
            c[0] + 1.0,
            c[1] + 1.0,
            c[2] + 1.0
        );
        run_ok(&args!["workspace", proto, bx, "--n", "1,1,1", "--grid-out", csv]);
        let text = std::fs::read_to_string(&csv).unwrap();
        let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
        let want: f64 = row[8].parse().unwrap();
        assert!((t - want).abs() <= 1e-9 * (1.0 + want.abs()), "{p}: {t} vs {want}");
    }
    assert!(
        saw.0 && saw.1,
        "the points cover a taut-but-infeasible pose and a feasible one"
    );
    // without limits or a wrench set: the smallest tension, no feasibility
    let reference = parse_report(&run_ok(&args![
        "analyse",
        design_path("reference-m"),
        "--point",
        "0,0,-0.9"
    ]));
    let pose = &reference["poses"][0];
    let smallest = pose["tensions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!((pose["tension_margin"].as_f64().unwrap() - smallest).abs() < 1e-12);
    assert!(pose["wrench_feasible"].is_null());
}

/// One singularity threshold (issue 9, item 11): a pose 1e-6 mm from plane
/// Pi is reported actuation-singular (no huge sigma_p, no 1e9 N tensions),
/// the margin there is null, and every pose reports its clearance.
#[test]
fn near_singular_poses_are_singular_not_huge() {
    let d = design_path("asymmetric-mm");
    let spec: Value = read_json(&d);
    let pt = |i: usize, key: &str| -> [f64; 3] {
        let v = &spec[key][i];
        [v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap()]
    };
    let star: Vec<[f64; 3]> = [0, 2, 4]
        .iter()
        .map(|&i| {
            let (a, b) = (pt(i, "exit_points"), pt(i, "attachment_points"));
            [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
        })
        .collect();
    let sub = |p: [f64; 3], q: [f64; 3]| [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
    let (u, v) = (sub(star[1], star[0]), sub(star[2], star[0]));
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let c: Vec<f64> = (0..3).map(|k| (star[0][k] + star[1][k] + star[2][k]) / 3.0).collect();
    let at = |h: f64| {
        let p: Vec<String> = (0..3).map(|k| format!("{}", c[k] - h * n[k] / len)).collect();
        p.join(",")
    };
    let report = parse_report(&run_ok(&args!["analyse", d, "--point", at(1e-6), "--point", at(400.0)]));
    let near = &report["poses"][0];
    assert_eq!(near["singularity"], "actuation", "{near:#}");
    assert!(near["sigma_p"].is_null() && near["tensions"].is_null() && near["tension_margin"].is_null());
    assert!(near["clearance"].as_f64().unwrap() <= 1e-6);
    let far = &report["poses"][1];
    assert!(far["singularity"].is_null(), "{far:#}");
    let clearance = far["clearance"].as_f64().unwrap();
    let det = far["det_m_sup"].as_f64().unwrap().abs();
    let ratio = far["pi_a_ratio"].as_f64().unwrap();
    assert!(
        clearance > 1e-6 && clearance == det.min(ratio) && ratio <= 1.0,
        "{far:#}"
    );
    assert!(far["sigma_p"].as_f64().unwrap() < 1e6 && far["tension_margin"].is_number());
}
