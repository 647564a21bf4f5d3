//! `cspr init` (issue 20, item 9): the starter spec from a room, a task box
//! and a mass, through the binary. The new user's lab (a 4 m x 3 m room
//! with a 3 m ceiling, a 1 m x 1 m x 0.8 m box, 2 kg payload) and a hall
//! optimise as written to feasible designs whose build sheet lies in the
//! room; the spec is what the flags say (the room as installation space, z
//! up, the box as task grid, the masses in the wrench set); every mistake
//! names its flag; an existing file is never replaced.

mod common;
use common::{read_json, run, text};

use serde_json::Value;
use std::path::Path;

const LAB_ROOM: &str = "--room=0,0,0,4,3,3";
const LAB_BOX: &str = "--box=1.5,1,0.2,2.5,2,1.0";

fn init(dir: &Path, name: &str, args: &[&str]) -> (std::path::PathBuf, String) {
    let out = dir.join(name);
    let mut all = vec!["init"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", out.to_str().unwrap()]);
    let o = run(&all);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", text(&o.stderr));
    (out, text(&o.stderr))
}

/// The number at a dotted path.
fn num(v: &Value, path: &str) -> f64 {
    let x = path.split('.').fold(v, |v, k| &v[k]);
    x.as_f64()
        .unwrap_or_else(|| panic!("{path}: expected a number, found {x}"))
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

/// Every free parameter's range and every fixed value of the family, per
/// pair: (anchor x, y, z) as (lowest, highest).
fn anchor_ranges(spec: &Value) -> Vec<[(f64, f64); 3]> {
    let range = |p: &Value| match p {
        Value::Number(n) => (n.as_f64().unwrap(), n.as_f64().unwrap()),
        o => (num(o, "min"), num(o, "max")),
    };
    spec["family"]["pairs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let a = p["anchor"].as_array().unwrap();
            [range(&a[0]), range(&a[1]), range(&a[2])]
        })
        .collect()
}

/// Optimise `spec` with plots; (exit code, stderr, report).
fn optimise(dir: &Path, spec: &Path) -> (Option<i32>, String, Value) {
    let out = dir.join(format!("{}-report.json", spec.file_stem().unwrap().to_string_lossy()));
    let o = run(&["optimise", spec.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    (o.status.code(), text(&o.stderr), read_json(&out))
}

/// The spec says what the flags say, and its pair points can only lie in
/// the room, under the ceiling and above the box.
#[test]
fn the_spec_is_the_room_the_box_and_the_masses() {
    let dir = tempfile::tempdir().unwrap();
    let (path, stderr) = init(
        dir.path(),
        "lab.json",
        &["--unit", "m", LAB_ROOM, LAB_BOX, "--mass", "1", "--payload", "2"],
    );
    assert!(!stderr.contains("hint:") && !stderr.contains("warning:"), "{stderr}");
    assert!(stderr.contains("cspr optimise"), "{stderr}");
    let s = read_json(&path);
    assert_eq!(s["name"], "lab");
    assert_eq!(s["unit"], "m");
    assert_eq!(num(&s, "mass"), 1.0);
    assert_eq!(floats(&s["installation_space"]["min"]), [0.0, 0.0, 0.0]);
    assert_eq!(floats(&s["installation_space"]["max"]), [4.0, 3.0, 3.0]);
    assert_eq!(floats(&s["workspace"]["box"]["min"]), [1.5, 1.0, 0.2]);
    assert_eq!(floats(&s["workspace"]["box"]["max"]), [2.5, 2.0, 1.0]);
    assert_eq!(floats(&s["wrench_set"]["payload"]), [0.0, 2.0]);
    assert_eq!(s["family"]["kind"], "free");
    for section in [
        "gravity",
        "cable_diameter",
        "tension_limits",
        "wrench_set",
        "objective",
        "constraints",
        "optimiser",
        "accuracy",
    ] {
        assert!(s.get(section).is_some(), "{section} missing");
    }
    let max_tension = num(&s, "tension_limits.max");
    assert!(
        max_tension > 3.0 * 9.81,
        "the weight with the payload exceeds {max_tension} N"
    );
    for (k, [x, y, z]) in anchor_ranges(&s).iter().enumerate() {
        assert!(
            x.0 > 0.0 && x.1 < 4.0 && y.0 > 0.0 && y.1 < 3.0,
            "pair {k}: {x:?} {y:?}"
        );
        assert!(
            z.0 > 1.0 && z.1 < 3.0,
            "pair {k}: z {z:?} not between the box top and the ceiling"
        );
    }
    // A*_3's region lies below A*_1's and left of A*_2's: no two pair
    // points can meet inside a region, a triangle stays possible
    let r = anchor_ranges(&s);
    assert!(r[0][1].0 >= r[2][1].1 && r[1][0].0 >= r[2][0].1, "{r:?}");
    // written to stdout without --out, the same bytes
    let o = run(&[
        "init",
        "--unit",
        "m",
        LAB_ROOM,
        LAB_BOX,
        "--mass",
        "1",
        "--payload",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let stdout: Value = serde_json::from_slice(&o.stdout).unwrap();
    let mut file = s.clone();
    file["name"] = stdout["name"].clone();
    assert_eq!(stdout, file);
}

/// The new user's lab, in m and in mm, and a hall: each optimises as
/// written to a feasible design, the build sheet's exit points lie in the
/// room and above the box, and `cspr html` makes its page.
#[test]
fn starter_specs_optimise_to_feasible_designs_in_the_room() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &[&str], [f64; 6], f64); 3] = [
        (
            "lab.json",
            &["--unit", "m", LAB_ROOM, LAB_BOX, "--mass", "1", "--payload", "2"],
            [0.0, 0.0, 0.0, 4.0, 3.0, 3.0],
            1.0,
        ),
        (
            "lab-mm.json",
            &[
                "--unit",
                "mm",
                "--room=0,0,0,4000,3000,3000",
                "--box=1500,1000,200,2500,2000,1000",
                "--mass",
                "1",
                "--payload",
                "2",
            ],
            [0.0, 0.0, 0.0, 4000.0, 3000.0, 3000.0],
            1000.0,
        ),
        (
            "hall.json",
            &[
                "--unit",
                "m",
                "--room=-4.5,-3.5,0,4.5,4.5,4",
                "--box=-1,-1,0.3,1,1,1.8",
                "--mass",
                "10",
                "--payload",
                "5",
            ],
            [-4.5, -3.5, 0.0, 4.5, 4.5, 4.0],
            1.8,
        ),
    ];
    let mut objectives = Vec::new();
    for (name, args, room, box_top) in cases {
        let (spec, _) = init(dir.path(), name, args);
        let (code, stderr, r) = optimise(dir.path(), &spec);
        assert_eq!(code, Some(0), "{name}: {stderr}");
        assert_eq!(r["feasible"], true, "{name}: {stderr}");
        assert_eq!(r["converged"], true, "{name}: {stderr}");
        assert_eq!(r["clarabel_check"]["holds"], true, "{name}");
        assert!(
            num(&r, "metrics.min_tension_margin") >= num(&read_json(&spec), "constraints.min_tension_margin"),
            "{name}"
        );
        let cables = r["build"]["cables"].as_array().unwrap();
        assert_eq!(cables.len(), 6);
        for c in cables {
            let a = floats(&c["exit_point"]);
            for k in 0..3 {
                assert!(
                    a[k] >= room[k] && a[k] <= room[k + 3],
                    "{name}: exit point {a:?} outside the room"
                );
            }
            assert!(a[2] > box_top, "{name}: exit point {a:?} not above the task box");
            assert!(num(c, "tension_min") > 0.0 && num(c, "stroke") > 0.0, "{name}: {c}");
        }
        let page = dir.path().join(format!("{name}.html"));
        let report = dir.path().join(format!(
            "{}-report.json",
            Path::new(name).file_stem().unwrap().to_string_lossy()
        ));
        let o = run(&["html", report.to_str().unwrap(), "--out", page.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", text(&o.stderr));
        assert!(std::fs::read_to_string(&page).unwrap().contains("Build sheet"));
        objectives.push(num(&r, "objective.optimum.objective"));
    }
    // the same lab in m and in mm: the same search
    assert!((objectives[0] - objectives[1]).abs() < 1e-6, "{objectives:?}");
}

/// Every mistake names its flag and exits 2; an existing file is kept.
#[test]
fn mistakes_name_their_flag_and_nothing_is_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.json");
    let o = |extra: &[&str]| {
        let mut args = vec!["init", "--unit", "m", "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        run(&args)
    };
    for (args, needle) in [
        (
            vec![LAB_ROOM, "--box=1.5,1,0.2,5,2,1", "--mass", "1"],
            "--box: x from 1.5 to 5 m leaves the room",
        ),
        (
            vec![LAB_ROOM, "--box=1.5,1,0.2,2.5,2,3", "--mass", "1"],
            "--box: its top, z = 3 m, leaves no height",
        ),
        (
            vec!["--room=0,0,3,4,3,0", LAB_BOX, "--mass", "1"],
            "--room: z min = 3 is not below z max = 0",
        ),
        (
            vec!["--room=0,0,0,4,3", LAB_BOX, "--mass", "1"],
            "--room: expected 6 numbers",
        ),
        (
            vec![LAB_ROOM, LAB_BOX, "--mass", "1", "--payload", "-1"],
            "--payload: -1: expected",
        ),
        (vec![LAB_ROOM, LAB_BOX, "--mass", "0"], "--mass: 0: expected"),
    ] {
        let r = o(&args);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", text(&r.stderr));
        assert!(text(&r.stderr).contains(needle), "{args:?}: {}", text(&r.stderr));
        assert!(!out.exists(), "{args:?} wrote a file");
    }
    std::fs::write(&out, "my edited spec").unwrap();
    let r = o(&[LAB_ROOM, LAB_BOX, "--mass", "1"]);
    assert_eq!(r.status.code(), Some(1), "{}", text(&r.stderr));
    assert!(text(&r.stderr).contains("does not replace"), "{}", text(&r.stderr));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "my edited spec");
}
