//! Adversarial inputs to the exploration and export commands (issue
//! "Reliability of the exploration and export commands"): each case ran as
//! written once ended in an abort, a panic, injected code or a wrong number;
//! now each gives a clear error or a correct result.

mod common;
use common::{manifest, run, text};

/// Sweep counts far past the cap are refused from the counts alone,
/// before any value is made: no 8 TB allocation (exit 134), no "capacity
/// overflow" panic (exit 101), for one axis and for a product that
/// overflows usize.
#[test]
fn huge_sweeps_are_refused_before_anything_is_allocated() {
    let spec = manifest("designs/prototype-mm-opt.json");
    for params in [
        vec!["frame_radius=800:3000:1000000000000"],
        vec!["frame_radius=800:3000:18446744073709551615"],
        vec!["frame_radius=800:3000:300000000"],
        vec!["frame_radius=800:3000:9223372036854775808", "segment_angle=-80:80:4"],
        vec!["frame_radius=800:3000:101", "segment_angle=-80:80:100"],
    ] {
        let mut args = vec!["sweep".to_string(), spec.display().to_string()];
        for p in &params {
            args.push(format!("--param={p}"));
        }
        let o = run(&args);
        let e = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{params:?}: {e}");
        assert!(
            e.contains("--param") && e.contains("expected at most 10000 in all"),
            "{params:?}: {e}"
        );
        assert!(!e.contains("panicked") && e.lines().count() <= 2, "{params:?}: {e}");
    }
}

/// The largest number in openscad's CSG tree of a model (every position,
/// radius, length and matrix entry, and the small facet settings): how far
/// the geometry it describes can reach.
fn csg_extent(csg: &str) -> f64 {
    csg.split(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E')))
        .filter_map(|w| w.parse::<f64>().ok())
        .map(f64::abs)
        .fold(0.0, f64::max)
}

/// A design name that is OpenSCAD code after a newline (or a carriage
/// return) stays in its comment: the .scad text has it on the comment line,
/// escaped, and openscad's CSG tree of it has no 12 m sphere (the model stays
/// within the design's size). The CSV export carries no user text.
#[test]
fn a_design_name_cannot_inject_openscad_code() {
    let dir = tempfile::TempDir::new().unwrap();
    let mut spec = common::read_json(&manifest("designs/prototype-mm.json"));
    let extent = |s: &serde_json::Value| {
        ["exit_points", "attachment_points"]
            .iter()
            .flat_map(|k| s[*k].as_array().unwrap().iter())
            .flat_map(|p| p.as_array().unwrap().iter().map(|x| x.as_f64().unwrap().abs()))
            .fold(0.0, f64::max)
    };
    let size = extent(&spec);
    for name in ["x\nsphere(12345);", "x\rsphere(12345);", "x\u{2028}sphere(12345);\n//"] {
        spec["name"] = serde_json::json!(name);
        let input = common::write_json(dir.path(), "evil.json", &spec);
        let scad = dir.path().join("evil.scad");
        let o = run(&[
            "export".as_ref(),
            input.as_os_str(),
            "--format=scad".as_ref(),
            "--out".as_ref(),
            scad.as_os_str(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let t = std::fs::read_to_string(&scad).unwrap();
        let first = t.lines().next().unwrap();
        assert!(
            first.starts_with("// cspr export") && first.contains("sphere(12345);"),
            "{first}"
        );
        assert!(
            !t.lines().any(|l| l.trim_start().starts_with("sphere")) && !t.contains('\r') && !t.contains('\u{2028}'),
            "{t}"
        );
        let csv = dir.path().join("evil.csv");
        run(&[
            "export".as_ref(),
            input.as_os_str(),
            "--format=csv".as_ref(),
            "--out".as_ref(),
            csv.as_os_str(),
        ]);
        assert!(!std::fs::read_to_string(&csv).unwrap().contains("sphere"));
        let csg = dir.path().join("evil.csg");
        let o = std::process::Command::new("openscad")
            .arg("-o")
            .arg(&csg)
            .arg(&scad)
            .output()
            .expect("openscad is installed (make openscad; make test does)");
        assert!(o.status.success(), "{}", text(&o.stderr));
        let got = csg_extent(&std::fs::read_to_string(&csg).unwrap());
        assert!(
            got <= 1.5 * size && got < 12000.0,
            "the model reaches {got} mm, the design {size} mm"
        );
    }
}

/// Error bounds below what the direct kinematics resolves are refused with
/// the limit named (a delta of 1e-15 mm once gave a ratio of 0 with exit 0,
/// 5e-324 an internal error; a quantisation of 5e-324 wrote inf for every
/// length); at the limit itself the vertex ratio is still 1 to 1e-3.
#[test]
fn error_bounds_below_the_solver_resolution_are_refused() {
    let design = manifest("designs/prototype-mm.json");
    let d = design.to_str().unwrap();
    let scale = cspr::cli::load_design(&design).unwrap().scale();
    for args in [
        vec!["errors", d, "--point=100,-50,-900", "--delta=1e-15"],
        vec!["errors", d, "--point=100,-50,-900", "--delta=5e-324"],
        vec!["tolerance", d, "--point=100,-50,-900", "--placement=1e-15"],
        vec![
            "simulate",
            d,
            "--from=0,0,-900",
            "--to=100,0,-900",
            "--quantisation=5e-324",
        ],
    ] {
        let o = run(&args);
        let e = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(
            e.contains("1e-8 of the design size") && !e.contains("internal"),
            "{args:?}: {e}"
        );
    }
    let at_limit = format!("--delta={}", 1.0001e-8 * scale);
    let o = run(&["errors", d, "--point=100,-50,-900", at_limit.as_str()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let r = common::parse_report(&text(&o.stdout));
    let ratio = r["vertex"]["max_position_ratio"].as_f64().unwrap();
    assert!((ratio - 1.0).abs() < 1e-3, "{ratio}");
    // quantisation 0 (off) still runs
    let o = run(&["simulate", d, "--from=0,0,-900", "--to=100,0,-900", "--quantisation=0"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(!text(&o.stdout).contains("inf"));
}

/// Long values are not echoed whole: a 1 MB `unit`, `statistic` or
/// `method` string gives an error line of a few hundred characters that
/// still names the field; short values are echoed as they are.
#[test]
fn errors_echo_long_values_cut() {
    let dir = tempfile::TempDir::new().unwrap();
    let huge = "x".repeat(1 << 20);
    let mut design = common::read_json(&manifest("designs/prototype-mm.json"));
    design["unit"] = serde_json::json!(huge);
    let d = common::write_json(dir.path(), "unit.json", &design);
    let o = run(&["workspace".as_ref(), d.as_os_str()]);
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{}", &e[..e.len().min(300)]);
    assert!(
        e.len() < 1000 && e.contains("unit") && e.contains("[1048576 characters]"),
        "{e}"
    );
    let spec = common::read_json(&manifest("designs/prototype-mm-opt.json"));
    for (path, field) in [("/objective/statistic", "statistic"), ("/optimiser/method", "method")] {
        let mut s = spec.clone();
        *s.pointer_mut(path).unwrap() = serde_json::json!(huge);
        let f = common::write_json(dir.path(), "spec.json", &s);
        let o = run(&["optimise".as_ref(), f.as_os_str()]);
        let e = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{field}: {}", &e[..e.len().min(300)]);
        assert!(e.len() < 1000 && e.contains(field), "{field}: {e}");
    }
    design["unit"] = serde_json::json!("furlong");
    let d = common::write_json(dir.path(), "unit.json", &design);
    let e = text(&run(&["workspace".as_ref(), d.as_os_str()]).stderr);
    assert!(e.contains("furlong"), "{e}");
}

#[test]
fn clipping_keeps_short_quotes_and_prose() {
    use cspr::cli::clip_quoted;
    let long = "y".repeat(200);
    assert_eq!(
        clip_quoted("the design's unit 'mm' is fine"),
        "the design's unit 'mm' is fine"
    );
    let got = clip_quoted(&format!("unknown variant `{long}`, expected `mm`"));
    assert_eq!(
        got,
        format!(
            "unknown variant `{}... [200 characters]`, expected `mm`",
            "y".repeat(60)
        )
    );
    let got = clip_quoted(&format!("field: '{long}' and \"{long}\""));
    assert_eq!(got.matches("... [200 characters]").count(), 2, "{got}");
    let prose = format!("{} it's", "word ".repeat(1000));
    assert!(clip_quoted(&prose).ends_with("[message cut: 5005 characters]"));
}

/// A design name with a comma or a newline: `cspr simulate` writes it as a
/// JSON string in the log's header, and `cspr trajectory` reads it back
/// whole, so the same design gets no warning and another one does (its
/// name on one line: no control character reaches the terminal).
#[test]
fn a_simulated_log_names_its_design_whatever_the_name() {
    let dir = tempfile::TempDir::new().unwrap();
    let mut spec = common::read_json(&manifest("designs/prototype-mm.json"));
    spec["name"] = serde_json::json!("lab 3, rig \"B\"\nsecond line");
    let design = common::write_json(dir.path(), "odd.json", &spec);
    let log = dir.path().join("log.csv");
    let o = run(&[
        "simulate".as_ref(),
        design.as_os_str(),
        "--from=0,0,-900".as_ref(),
        "--to=50,0,-900".as_ref(),
        "--duration=0.2".as_ref(),
        "--out".as_ref(),
        log.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let header = std::fs::read_to_string(&log).unwrap();
    assert!(header
        .lines()
        .next()
        .unwrap()
        .starts_with("# cspr simulate: design \"lab 3, rig"));
    let o = run(&[
        "trajectory".as_ref(),
        design.as_os_str(),
        "--log".as_ref(),
        log.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(!text(&o.stderr).contains("was simulated for"), "{}", text(&o.stderr));
    spec["name"] = serde_json::json!("lab 3");
    let other = common::write_json(dir.path(), "other.json", &spec);
    let o = run(&[
        "trajectory".as_ref(),
        other.as_os_str(),
        "--log".as_ref(),
        log.as_os_str(),
    ]);
    assert!(
        // on one line: the name's line break written as its code point
        text(&o.stderr).contains("was simulated for the design 'lab 3, rig \"B\"\\u{000A}second line'"),
        "{}",
        text(&o.stderr)
    );
}

/// `--out` through a dangling symlink writes the link's target and keeps
/// the link (it was replaced by a plain file); a link into a missing folder
/// is refused before the work, naming the path.
#[test]
fn a_dangling_symlink_out_is_written_through() {
    let dir = tempfile::TempDir::new().unwrap();
    let design = manifest("designs/prototype-mm.json");
    let target = dir.path().join("real-report.json");
    let link = dir.path().join("link.json");
    std::os::unix::fs::symlink("real-report.json", &link).unwrap();
    let o = run(&[
        "workspace".as_ref(),
        design.as_os_str(),
        "--n=3,3,3".as_ref(),
        "--out".as_ref(),
        link.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    let r = common::parse_report(&std::fs::read_to_string(&target).unwrap());
    assert_eq!(r["points"], 27);
    let nowhere = dir.path().join("nowhere.json");
    std::os::unix::fs::symlink(dir.path().join("missing/dir/r.json"), &nowhere).unwrap();
    let o = run(&[
        "workspace".as_ref(),
        design.as_os_str(),
        "--n=3,3,3".as_ref(),
        "--out".as_ref(),
        nowhere.as_os_str(),
    ]);
    assert_ne!(o.status.code(), Some(0));
    assert!(
        text(&o.stderr).contains("nowhere.json") || text(&o.stderr).contains("missing"),
        "{}",
        text(&o.stderr)
    );
    assert!(std::fs::symlink_metadata(&nowhere).unwrap().file_type().is_symlink());
}

/// A character above U+FFFF in a design name reaches the DXF as the text
/// "[U+1F600]" (DXF's \U+XXXX escape has four digits: readers took
/// \U+1F600 as U+1F60 and a "0"); characters of the BMP round-trip.
#[test]
fn dxf_text_carries_no_five_digit_escapes() {
    let dir = tempfile::TempDir::new().unwrap();
    let mut spec = common::read_json(&manifest("designs/prototype-mm.json"));
    spec["name"] = serde_json::json!("rig \u{1F600} é");
    let design = common::write_json(dir.path(), "emoji.json", &spec);
    let out = dir.path().join("d.dxf");
    let o = run(&[
        "export".as_ref(),
        design.as_os_str(),
        "--format=dxf".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let raw = String::from_utf8_lossy(&std::fs::read(&out).unwrap()).to_string();
    assert!(
        !raw.contains("\\U+1F600") && !raw.contains("\\U+1F60"),
        "a five-digit escape"
    );
    let dr = dxf::Drawing::load_file(&out).unwrap();
    let found = dr.entities().any(|e| match &e.specific {
        dxf::entities::EntityType::Text(t) => t.value.contains("cspr export of rig [U+1F600] é"),
        _ => false,
    });
    assert!(found, "the name, read back");
}

/// The total work is estimated before a search and refused above
/// `--max-work` (1e12 task-point evaluations by default) with the estimate
/// and what to lower: 1,000 starts x 10^6 iterations x 10^4 particles over
/// the grid ran without a word. The shipped spec stays well below, and a
/// raised limit lets a large search start.
#[test]
fn total_work_is_bounded_before_the_search() {
    let dir = tempfile::TempDir::new().unwrap();
    let mut spec = common::read_json(&manifest("designs/prototype-mm-opt.json"));
    spec["optimiser"] = serde_json::json!({
        "method": "particle-swarm", "starts": 1000, "max_iterations": 1000000, "particles": 10000, "seed": 1
    });
    let big = common::write_json(dir.path(), "big.json", &spec);
    for command in ["optimise", "pareto"] {
        let o = run(&[
            command.as_ref(),
            big.as_os_str(),
            "--out".as_ref(),
            dir.path().join("r.json").as_os_str(),
        ]);
        let e = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{command}: {e}");
        assert!(
            e.contains("--max-work") && e.contains("task-point evaluations") && e.contains("above the limit 1.00e12"),
            "{command}: {e}"
        );
        assert!(!dir.path().join("r.json").exists());
    }
    // the estimate: 1000 starts x 10000 particles x (10^6 + 1) x 1000 points
    let o = run(&[
        "optimise".as_ref(),
        big.as_os_str(),
        "--no-plots".as_ref(),
        "--max-work=1e9".as_ref(),
    ]);
    assert!(
        text(&o.stderr).contains("1.00e16 task-point evaluations (1.00e13 objective evaluations x 1000 grid points"),
        "{}",
        text(&o.stderr)
    );
    // a small search under a raised or lowered limit
    let o = run(&[
        "optimise".as_ref(),
        manifest("designs/prototype-mm-opt.json").as_os_str(),
        "--out".as_ref(),
        dir.path().join("ok.json").as_os_str(),
        "--no-plots".as_ref(),
        "--max-work=1e8".as_ref(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // the bound holds: Nelder-Mead here, a swarm in the hall spec
    for (path, report) in [
        ("designs/prototype-mm-opt.json", dir.path().join("ok.json")),
        ("designs/hall-m-opt.json", dir.path().join("hall.json")),
    ] {
        if !report.exists() {
            let o = run(&[
                "optimise".as_ref(),
                manifest(path).as_os_str(),
                "--out".as_ref(),
                report.as_os_str(),
                "--no-plots".as_ref(),
            ]);
            assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        }
        let r = common::parse_report(&std::fs::read_to_string(&report).unwrap());
        let spec = cspr::spec::optimise::OptimiseSpec::from_file(&manifest(path)).unwrap();
        let bound = cspr::optimise::solvers::evaluation_bound(
            &cspr::optimise::solvers::SolverSettings::of(&spec),
            cspr::design::family::Family::from_spec(&spec).free().len(),
        );
        let done = r["evaluations"].as_u64().unwrap();
        assert!(done > 0 && done <= bound, "{path}: {done} evaluations, bound {bound}");
    }
    let o = run(&[
        "optimise".as_ref(),
        manifest("designs/prototype-mm-opt.json").as_os_str(),
        "--no-plots".as_ref(),
        "--max-work=1e6".as_ref(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
}

/// Ctrl-C in `cspr pareto`: the searches stop, the front found so far is
/// written with `"interrupted": true`, exit 130; a second signal right
/// after the first (as `timeout` sends to the process, then its group) is
/// the same request, not "quit at once". The searches are made long enough
/// (10^6 iterations each over 64000 points) that only the interrupt ends
/// them; each returns its best so far (the initial design is feasible).
#[cfg(unix)]
#[test]
fn pareto_is_interrupted_gracefully() {
    let dir = tempfile::TempDir::new().unwrap();
    let mut spec = common::read_json(&manifest("designs/frame-radius-mm-opt.json"));
    spec["workspace"]["points_per_axis"] = serde_json::json!([40, 40, 40]);
    spec["optimiser"]["max_iterations"] = serde_json::json!(1_000_000);
    spec["optimiser"]["tolerance"] = serde_json::json!(0.0);
    let path = common::write_json(dir.path(), "long.json", &spec);
    let out = dir.path().join("front.json");
    let mut child = common::Watched::spawn(&[
        "pareto".as_ref(),
        path.as_os_str(),
        "--points=4".as_ref(),
        "--max-work=1e20".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    // before the first search
    child.wait_for("optimisations over 64000 task grid points");
    child.signal_twice();
    let (code, stderr) = child.finish();
    assert_eq!(code, Some(130), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    let r = common::parse_report(&std::fs::read_to_string(&out).unwrap());
    assert_eq!(r["interrupted"], true);
    assert!(!r["front"].as_array().unwrap().is_empty(), "{r:#}");
}

/// `cspr optimise --out FIFO` with no reader: once the search is over, a
/// SIGTERM ends the process (exit 130) instead of leaving it blocked on the
/// FIFO (it stayed alive 17 minutes after `timeout 15`), and no temporary
/// file is left. The test signals once, after the line that says the
/// report is being written; a 10-minute guard catches a real hang.
#[cfg(unix)]
#[test]
fn a_signal_ends_a_write_blocked_on_a_fifo() {
    let dir = tempfile::TempDir::new().unwrap();
    let fifo = dir.path().join("out.json");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let mut child = common::Watched::spawn(&[
        "optimise".as_ref(),
        manifest("designs/prototype-mm-opt.json").as_os_str(),
        "--no-plots".as_ref(),
        "--out".as_ref(),
        fifo.as_os_str(),
    ]);
    // past the search: one signal must end it
    child.wait_for("writing the report");
    child.signal("-TERM");
    let (code, stderr) = child.finish_guarded();
    assert_eq!(code, Some(130), "{stderr}");
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n != "out.json")
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

/// A deeply nested wrong value gives a short path: a long run of one
/// component written as its count (128-component paths were echoed whole),
/// the fields around it still named; short paths are untouched.
#[test]
fn deep_paths_are_shortened() {
    use cspr::spec::short_path;
    assert_eq!(short_path("family.pairs[0].offset[1]"), "family.pairs[0].offset[1]");
    let deep: String = std::iter::once("wrench_set".to_string())
        .chain((0..128).map(|_| "[0]".to_string()))
        .collect();
    assert_eq!(short_path(&deep), "wrench_set[0]...(126 more [0])...[0]");
    assert_eq!(short_path("a[0][0][0].b"), "a[0][0][0].b");
    assert_eq!(
        short_path("family.pairs[0].anchor[0][0][0][0][0]"),
        "family.pairs[0].anchor[0]...(3 more [0])...[0]"
    );
    let dir = tempfile::TempDir::new().unwrap();
    let mut spec = common::read_json(&manifest("designs/prototype-mm-opt.json"));
    let mut v = serde_json::json!(1.0);
    for _ in 0..128 {
        v = serde_json::json!([v]);
    }
    spec["tension_limits"]["min"] = v;
    let f = common::write_json(dir.path(), "deep.json", &spec);
    let o = run(&["optimise".as_ref(), f.as_os_str()]);
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("tension_limits") && e.len() < 400, "{e}");
}

/// The counts whose documented maxima did not fit about 1 GB and a minute
/// on 2 cores are capped where they do (README "Largest runs"): a map of
/// 2000 x 2000 samples, 10^6 random error samples, 10^7 tolerance solves.
/// One past each cap is a usage error naming the flag and the cap; the cap
/// itself is accepted (checked here for the map, the cheap one).
#[test]
fn the_largest_runs_are_capped_where_they_fit() {
    let design = manifest("designs/prototype-mm.json");
    let d = design.to_str().unwrap();
    for (args, flag, cap) in [
        (vec!["map", d, "--z", "-900", "--n", "2001,2"], "--n", "2 to 2000"),
        (
            vec![
                "errors",
                d,
                "--point=100,-50,-900",
                "--delta",
                "1",
                "--samples",
                "1000001",
            ],
            "--samples",
            "1000000",
        ),
        (
            vec![
                "tolerance",
                d,
                "--box=-250,-250,-1300,250,250,-500",
                "--n=10,10,10",
                "--placement=1",
                "--samples=9937",
            ],
            "--samples",
            "10000000 solves",
        ),
    ] {
        let o = run(&args);
        let e = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert!(e.contains(flag) && e.contains(cap), "{args:?}: {e}");
    }
    // 1000 x (64 + 9936) is exactly 10^7 solves: accepted (not run here)
    let o = run(&["map", d, "--z", "-900", "--n", "2000,2", "--out", "/dev/null"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
}

/// A JSON report is streamed into its file: the file holds the same bytes
/// as the report printed to stdout, for the largest kinds (a map, a
/// trajectory) and a small one.
#[test]
fn streamed_reports_equal_the_printed_ones() {
    let dir = tempfile::TempDir::new().unwrap();
    let design = manifest("designs/prototype-mm.json");
    let d = design.to_str().unwrap();
    let log = dir.path().join("log.csv");
    let o = run(&[
        "simulate",
        d,
        "--from=0,0,-900",
        "--to=100,50,-1000",
        "--duration",
        "1",
        "--rate",
        "20",
        "--noise",
        "0.2",
        "--out",
        log.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let l = log.to_str().unwrap();
    for args in [
        vec!["map", d, "--z", "-900", "--n", "30,20"],
        vec!["trajectory", d, "--log", l],
        vec!["dkp", d, "--lengths", "1500,1500,1488,1488,1508,1508"],
    ] {
        let printed = run(&args);
        assert_eq!(printed.status.code(), Some(0), "{args:?}: {}", text(&printed.stderr));
        let file = dir.path().join("out.json");
        let mut with_out = args.clone();
        with_out.extend(["--out", file.to_str().unwrap()]);
        let o = run(&with_out);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", text(&o.stderr));
        let written = std::fs::read(&file).unwrap();
        assert_eq!(written, printed.stdout, "{args:?}");
        assert!(written.ends_with(b"}\n"), "{args:?}");
        serde_json::from_slice::<serde_json::Value>(&written).unwrap();
    }
}

/// A spec with two errors is refused with the precise one: the field path
/// of a bad value (never the bare enclosing `family`, whose buffered reader
/// cannot locate it), or a syntax error as such, with its line. Issue 19:
/// a family type error before a trailing comma gave "family: invalid type:
/// string "x", expected f64".
#[test]
fn a_spec_with_two_errors_names_the_precise_one() {
    let dir = tempfile::TempDir::new().unwrap();
    let good = std::fs::read_to_string(manifest("designs/prototype-mm-opt.json")).unwrap();
    let bad_min = |t: &str| t.replacen("\"min\": 800.0", "\"min\": \"x\"", 1);
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "a family type error, then a trailing comma",
            format!("{},}}", bad_min(&good).trim_end().trim_end_matches('}')),
            "not valid JSON: trailing comma at line",
        ),
        (
            "a family type error and a number out of range before it",
            bad_min(&good).replacen("\"mass\": 1.2", "\"mass\": 1e999", 1),
            "family.frame_radius.min: invalid type: string \"x\"",
        ),
        (
            "a family type error and a number out of range after it",
            bad_min(&good).replacen("\"init\": 80.0", "\"init\": 1e999", 1),
            "family.platform_radius.init: number out of range",
        ),
        (
            "two family type errors",
            bad_min(&good).replacen("\"init\": 80.0", "\"init\": true", 1),
            "family.frame_radius.min: invalid type: string \"x\"",
        ),
        (
            "a family given twice, the first not an object",
            bad_min(&good).replacen("\"mass\": 1.2,", "\"mass\": 1.2, \"family\": 3,", 1),
            "family: given twice",
        ),
        (
            "a top-level type error and a family one",
            bad_min(&good).replacen("\"mass\": 1.2", "\"mass\": \"heavy\"", 1),
            "family.frame_radius.min: invalid type",
        ),
    ];
    for (what, spec, expected) in cases {
        assert_ne!(spec, good, "{what}: the edit did not apply");
        let path = dir.path().join("two.json");
        std::fs::write(&path, &spec).unwrap();
        let o = run(&[std::ffi::OsStr::new("optimise"), path.as_os_str()]);
        let e = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{what}: {e}");
        assert!(e.contains(expected), "{what}: {e}");
        assert!(!e.contains(": family: invalid type"), "{what}: {e}");
    }
}
