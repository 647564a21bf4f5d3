//! Outputs never destroy anything (issue 9, items 1-6), through the binary:
//! an output that is an input or another output is a usage error before any
//! work; outputs are checked before the computation and written together at
//! the end, keeping a replaced file's mode and refusing read-only ones;
//! Ctrl-C leaves no temporary file; plot paths of the wrong kind are
//! refused; oversized inputs are refused before they are read.

mod common;
use common::{manifest, run, BIN};

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use tempfile::TempDir;

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A copy of the default design in `dir`.
fn design_in(dir: &Path) -> PathBuf {
    let p = dir.join("d.json");
    std::fs::copy(manifest("designs/prototype-mm.json"), &p).unwrap();
    p
}

/// Every file in `dir` (names), sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Item 1: an output that is an input (also through a symlink or another
/// spelling), or two outputs on one path, is a usage error before any work,
/// and the input is untouched.
#[test]
fn outputs_may_not_be_inputs_or_each_other() {
    let dir = TempDir::new().unwrap();
    let d = design_in(dir.path());
    let before = std::fs::read(&d).unwrap();
    let link = dir.path().join("link.json");
    #[cfg(unix)]
    std::os::unix::fs::symlink(&d, &link).unwrap();
    let dotted = dir.path().join(".").join("d.json");
    let points = dir.path().join("p.json");
    std::fs::write(&points, r#"{"points": [[0, 0, -900]]}"#).unwrap();
    let x = dir.path().join("x.json");
    let svg = dir.path().join("x.svg");
    let s = |p: &Path| p.display().to_string();
    let mut cases: Vec<Vec<String>> = vec![
        vec![
            "analyse".into(),
            s(&d),
            "--point".into(),
            "0,0,-900".into(),
            "--out".into(),
            s(&d),
        ],
        vec![
            "analyse".into(),
            s(&d),
            "--point".into(),
            "0,0,-900".into(),
            "--out".into(),
            s(&dotted),
        ],
        vec![
            "analyse".into(),
            s(&d),
            "--points".into(),
            s(&points),
            "--out".into(),
            s(&points),
        ],
        vec![
            "workspace".into(),
            s(&d),
            "--out".into(),
            s(&x),
            "--grid-out".into(),
            s(&x),
        ],
        vec!["workspace".into(), s(&d), "--grid-out".into(), s(&d)],
        vec![
            "profile".into(),
            s(&d),
            "--x".into(),
            "0".into(),
            "--y".into(),
            "0".into(),
            "--z-min".into(),
            "-2000".into(),
            "--z-max".into(),
            "-100".into(),
            "--out".into(),
            s(&svg),
            "--plot".into(),
            s(&svg),
        ],
    ];
    if cfg!(unix) {
        cases.push(vec![
            "analyse".into(),
            s(&d),
            "--point".into(),
            "0,0,-900".into(),
            "--out".into(),
            s(&link),
        ]);
    }
    for args in cases {
        let o = run(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(
            e.contains("is an input of this run") || e.contains("is also written by"),
            "{args:?}: {e}"
        );
        assert_eq!(std::fs::read(&d).unwrap(), before, "{args:?} changed the design");
        assert!(!x.exists() && !svg.exists(), "{args:?} wrote an output");
    }
    assert_eq!(
        std::fs::read_to_string(&points).unwrap(),
        r#"{"points": [[0, 0, -900]]}"#
    );
}

/// Item 3: outputs are checked before the computation (a folder where a
/// file is expected, a read-only file, a missing folder), so a failing run
/// changes no output; a replaced file keeps its mode.
#[cfg(unix)]
#[test]
fn outputs_are_checked_first_and_written_together() {
    use std::os::unix::fs::PermissionsExt;
    let dir = TempDir::new().unwrap();
    let d = design_in(dir.path());
    let csv = dir.path().join("g.csv");
    std::fs::write(&csv, "old csv").unwrap();
    let s = |p: &Path| p.display().to_string();
    let folder = dir.path().join("afolder");
    std::fs::create_dir(&folder).unwrap();
    let readonly = dir.path().join("ro.json");
    std::fs::write(&readonly, "read-only").unwrap();
    std::fs::set_permissions(&readonly, std::fs::Permissions::from_mode(0o444)).unwrap();
    for (out, needle) in [
        (s(&folder), "it is a folder"),
        (s(&readonly), "read-only file"),
        (s(&dir.path().join("no/such/r.json")), "does not exist"),
    ] {
        let o = run(&[
            "workspace",
            &s(&d),
            "--n",
            "9,9,9",
            "--grid-out",
            &s(&csv),
            "--out",
            &out,
        ]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{out}: {e}");
        assert!(e.contains("cannot write output") && e.contains(needle), "{out}: {e}");
        assert_eq!(
            std::fs::read_to_string(&csv).unwrap(),
            "old csv",
            "{out}: the CSV was replaced"
        );
    }
    assert_eq!(std::fs::read_to_string(&readonly).unwrap(), "read-only");
    // both outputs appear, the replaced CSV keeps its mode, no temporary is left
    std::fs::set_permissions(&csv, std::fs::Permissions::from_mode(0o640)).unwrap();
    let json = dir.path().join("w.json");
    let o = run(&[
        "workspace",
        &s(&d),
        "--n",
        "9,9,9",
        "--grid-out",
        &s(&csv),
        "--out",
        &s(&json),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&csv).unwrap().starts_with("x_mm,"));
    assert!(json.is_file());
    assert_eq!(std::fs::metadata(&csv).unwrap().permissions().mode() & 0o777, 0o640);
    let new_mode = std::fs::metadata(&json).unwrap().permissions().mode() & 0o777;
    assert!(
        new_mode & 0o600 == 0o600 && new_mode & 0o002 == 0,
        "new file mode {new_mode:o}"
    );
    assert!(
        listing(dir.path()).iter().all(|n| !n.ends_with(".tmp")),
        "{:?}",
        listing(dir.path())
    );
}

/// Item 4: Ctrl-C (SIGINT) during a long run leaves no temporary file and
/// no partial output.
#[cfg(unix)]
#[test]
fn interrupt_leaves_no_temporary_files() {
    let dir = TempDir::new().unwrap();
    let d = design_in(dir.path());
    let csv = dir.path().join("big.csv");
    let mut child = common::Watched::spawn(&[
        OsStr::new("workspace"),
        d.as_os_str(),
        OsStr::new("--n"),
        OsStr::new("300,300,200"),
        OsStr::new("--tension-solver"),
        OsStr::new("clarabel"),
        OsStr::new("--grid-out"),
        csv.as_os_str(),
    ]);
    // the signal arrives during the evaluation, however busy the machine
    child.wait_for("workspace: evaluating");
    child.signal("-INT");
    let (code, stderr) = child.finish();
    assert_eq!(code, Some(130), "{stderr}");
    assert_eq!(listing(dir.path()), vec!["d.json".to_string()], "left behind");
}

/// Item 5: `map --plot` takes a folder and refuses an image file name;
/// `profile --plot` writes SVG and refuses another extension. Item 6: an
/// input larger than 64 MiB (or endless) is refused before it is read.
#[test]
fn plot_paths_of_the_wrong_kind_and_huge_inputs_are_refused() {
    let dir = TempDir::new().unwrap();
    let d = design_in(dir.path());
    let s = |p: &Path| p.display().to_string();
    for name in ["m.png", "m.SVG"] {
        let p = dir.path().join(name);
        let o = run(&["map", &s(&d), "--z", "-900", "--n", "20,20", "--plot", &s(&p)]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("into a folder"), "{}", stderr(&o));
        assert!(!p.exists());
    }
    let maps = dir.path().join("maps");
    let o = run(&["map", &s(&d), "--z", "-900", "--n", "20,20", "--plot", &s(&maps)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        listing(&maps),
        vec!["cable_distance.png", "sigma_p.png", "sigma_r.png", "tension_margin.png"]
    );
    let png = dir.path().join("p.png");
    let profile = |plot: &Path| {
        run(&[
            "profile",
            &s(&d),
            "--x",
            "0",
            "--y",
            "0",
            "--z-min",
            "-2000",
            "--z-max",
            "-100",
            "--n",
            "20",
            "--plot",
            &s(plot),
        ])
    };
    let o = profile(&png);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("SVG") && !png.exists(), "{}", stderr(&o));
    let svg = dir.path().join("p.svg");
    assert_eq!(profile(&svg).status.code(), Some(0));
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    #[cfg(unix)]
    {
        let o = run(&["analyse", "/dev/zero", "--point", "0,0,0"]);
        assert_eq!(o.status.code(), Some(1));
        assert!(stderr(&o).contains("larger than 64 MiB"), "{}", stderr(&o));
    }
    let big = dir.path().join("big.json");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len((64 << 20) + 1).unwrap();
    let o = run(&["analyse", &s(&big), "--point", "0,0,0"]);
    assert!(stderr(&o).contains("larger than 64 MiB"), "{}", stderr(&o));
    let o = run(&["analyse", &s(&d), "--points", &s(&big)]);
    assert!(stderr(&o).contains("larger than 64 MiB"), "{}", stderr(&o));
}

/// Issue 20: an existing folder given as `optimise --out` is an output
/// error (exit 1, "it is a folder"), as in every other command, not a
/// command-line error about the plot folder; nothing is written into it.
#[test]
fn optimise_out_an_existing_folder_is_an_output_error() {
    let dir = TempDir::new().unwrap();
    let folder = dir.path().join("reports");
    std::fs::create_dir(&folder).unwrap();
    let spec = manifest("designs/prototype-mm-opt.json");
    let o = run(&["optimise", spec.to_str().unwrap(), "--out", folder.to_str().unwrap()]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("--out") && e.contains("it is a folder"), "{e}");
    assert!(listing(&folder).is_empty(), "{:?}", listing(&folder));
    // a report given as the spec, where its default --out is the report
    // itself: named as a report (exit 1), not as an input to protect
    let cwd = dir.path().join("run");
    std::fs::create_dir_all(cwd.join("reports")).unwrap();
    let report = cwd.join("reports/lab.json");
    let o = run(&[
        "optimise",
        spec.to_str().unwrap(),
        "--out",
        report.to_str().unwrap(),
        "--no-plots",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let before = std::fs::read(&report).unwrap();
    let o = Command::new(BIN)
        .current_dir(&cwd)
        .args(["optimise", "reports/lab.json"])
        .output()
        .unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("not an optimisation spec"), "{e}");
    assert_eq!(std::fs::read(&report).unwrap(), before);
}

/// Item 14: numbers print as the shortest decimal that reads back, in
/// exponent form when extreme: in CSV rows and in error messages.
#[test]
fn extreme_numbers_print_short() {
    let dir = TempDir::new().unwrap();
    let d = design_in(dir.path());
    let s = |p: &Path| p.display().to_string();
    let csv = dir.path().join("g.csv");
    let o = run(&[
        "workspace",
        &s(&d),
        "--box=-1e-320,0,-900,1,1,-800",
        "--n",
        "2,2,2",
        "--grid-out",
        &s(&csv),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.contains("\n-1e-320,0,-900,"), "{text}");
    assert!(text.lines().all(|l| l.len() < 200), "{text}");
    let o = run(&["analyse", &s(&d), "--point", "1e300,0,0"]);
    let e = stderr(&o);
    assert!(e.contains("1e300") && e.len() < 300, "{e}");
}

/// Item 12: Clarabel margins are deterministic: the same CSV, byte for
/// byte, on 1, 2 or 7 threads.
#[test]
fn clarabel_margins_do_not_depend_on_the_thread_count() {
    let dir = TempDir::new().unwrap();
    let d = design_in(dir.path());
    let csv = |threads: &str| {
        let out = dir.path().join(format!("c{threads}.csv"));
        let o = Command::new(BIN)
            .env("RAYON_NUM_THREADS", threads)
            .args([
                OsStr::new("workspace"),
                d.as_os_str(),
                OsStr::new("--n"),
                OsStr::new("12,12,12"),
                OsStr::new("--tension-solver"),
                OsStr::new("clarabel"),
                OsStr::new("--grid-out"),
                out.as_os_str(),
            ])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        std::fs::read(&out).unwrap()
    };
    let one = csv("1");
    assert!(one == csv("2"), "1 and 2 threads differ");
    assert!(one == csv("7"), "1 and 7 threads differ");
}

/// A reader that stops early (`cspr analyse ... | head -2`) is not an
/// error: no message, exit 0 (found by a new-user trial).
#[test]
fn a_closed_stdout_pipe_is_not_an_error() {
    use std::io::{BufRead, BufReader};
    let dir = TempDir::new().unwrap();
    let points: Vec<String> = (0..20_000)
        .map(|i| format!("[{}, {}, -900]", (i % 100) as f64 - 50.0, (i / 100) as f64 - 100.0))
        .collect();
    let p = dir.path().join("p.json");
    std::fs::write(&p, format!("{{\"points\": [{}]}}", points.join(","))).unwrap();
    let design = manifest("designs/prototype-mm.json");
    for format in ["csv", "json"] {
        let mut child = std::process::Command::new(BIN)
            .arg("analyse")
            .args([
                design.as_os_str(),
                "--points".as_ref(),
                p.as_os_str(),
                "--format".as_ref(),
                format.as_ref(),
            ])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut out = BufReader::new(child.stdout.take().unwrap());
        let mut line = String::new();
        for _ in 0..2 {
            out.read_line(&mut line).unwrap();
        }
        drop(out);
        let done = child.wait_with_output().unwrap();
        assert_eq!(done.status.code(), Some(0), "{format}: {}", stderr(&done));
        assert!(done.stderr.is_empty(), "{format}: {}", stderr(&done));
    }
}
