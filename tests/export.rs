//! `cspr export` through the binary (issue 10): the DXF read back with the
//! dxf crate (its three views) and audited by ezdxf, the CSV parsed, the
//! OpenSCAD variables parsed and the model rendered by openscad; every
//! expected point computed here from the JSON (the input spec or the
//! report's `design` section), not by cspr's Design.

mod common;
use common::{manifest, openscad, read_json, run, show, text, write_json, BIN};

use std::path::{Path, PathBuf};

use dxf::entities::EntityType;
use dxf::Drawing;
use serde_json::{json, Value};

type P3 = [f64; 3];

/// What the export must show, from the JSON alone.
struct Expected {
    unit: String,
    a: [P3; 6],
    b: [P3; 6],
    task_box: Option<(P3, P3)>,
    /// P: the task box centre, else the exit points' centroid in x, y, half
    /// their largest horizontal distance from it below the lowest one
    p: P3,
}

fn triple(v: &Value) -> P3 {
    let c: Vec<f64> = v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    [c[0], c[1], c[2]]
}

fn six(v: &Value) -> [P3; 6] {
    let list: Vec<P3> = v.as_array().unwrap().iter().map(triple).collect();
    list.try_into().unwrap()
}

impl Expected {
    /// From a design spec or a design report (its `design` section).
    fn of(input: &Value) -> Self {
        let d = if input.get("schema_version").is_some() {
            &input["design"]
        } else {
            input
        };
        let a = six(&d["exit_points"]);
        let task_box = d
            .get("workspace")
            .map(|w| (triple(&w["box"]["min"]), triple(&w["box"]["max"])));
        let p = match task_box {
            Some((lo, hi)) => [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k])),
            None => {
                let c = [0, 1].map(|k| a.iter().map(|p| p[k]).sum::<f64>() / 6.0);
                let reach = a
                    .iter()
                    .map(|p| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt())
                    .fold(0.0, f64::max);
                let lowest = a.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
                [c[0], c[1], lowest - 0.5 * reach]
            }
        };
        Expected {
            unit: d["unit"].as_str().unwrap().to_string(),
            a,
            b: six(&d["attachment_points"]),
            task_box,
            p,
        }
    }

    /// B_i at the drawn position: P + b_i.
    fn attachment(&self, i: usize) -> P3 {
        [0, 1, 2].map(|k| self.p[k] + self.b[i][k])
    }

    /// A*_k: the mean of a_i - b_i over pair k.
    fn frame(&self, k: usize) -> P3 {
        let (i, j) = (2 * k, 2 * k + 1);
        [0, 1, 2].map(|c| 0.5 * ((self.a[i][c] - self.b[i][c]) + (self.a[j][c] - self.b[j][c])))
    }

    /// The smallest and largest x of everything drawn.
    fn x_range(&self) -> (f64, f64) {
        let mut xs: Vec<f64> = self.a.iter().map(|p| p[0]).collect();
        xs.extend((0..6).map(|i| self.attachment(i)[0]));
        xs.extend((0..3).map(|k| self.frame(k)[0]));
        if let Some((lo, hi)) = self.task_box {
            xs.extend([lo[0], hi[0]]);
        }
        (
            xs.iter().copied().fold(f64::INFINITY, f64::min),
            xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    }
}

const PAIRS: [(usize, usize); 3] = [(0, 1), (2, 3), (4, 5)];

fn export(input: &Path, format: &str, out: &Path) -> std::process::Output {
    let args = [
        "export".as_ref(),
        input.as_os_str(),
        "--format".as_ref(),
        format.as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ];
    let o = run(&args);
    assert!(o.status.success(), "{} failed: {}", show(&args), text(&o.stderr));
    o
}

/// A small optimisation of a shipped spec: its design report.
fn report_of(dir: &Path, spec: &str) -> PathBuf {
    let mut s = read_json(&manifest(spec));
    s["workspace"]["points_per_axis"] = json!([3, 3, 3]);
    s["optimiser"] = json!({"method": "nelder-mead", "starts": 1, "max_iterations": 20, "seed": 7});
    let stem = Path::new(spec).file_stem().unwrap().to_string_lossy().into_owned();
    let spec_path = write_json(dir, &format!("{stem}.json"), &s);
    let out = dir.join(format!("{stem}.report.json"));
    let o = run(&[
        "optimise".as_ref(),
        spec_path.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--no-plots".as_ref(),
    ]);
    assert!(
        matches!(o.status.code(), Some(0 | 3)),
        "optimise {spec}: {}",
        text(&o.stderr)
    );
    out
}

/// The inputs: two optimise reports (mm and m, one with pairs at different
/// heights) and plain design specs with and without a task box.
fn inputs(dir: &Path) -> Vec<PathBuf> {
    let mut no_box = read_json(&manifest("designs/asymmetric-mm.json"));
    no_box.as_object_mut().unwrap().remove("workspace");
    vec![
        report_of(dir, "designs/prototype-mm-opt.json"),
        report_of(dir, "designs/hall-m-opt.json"),
        manifest("designs/reference-m.json"),
        manifest("designs/asymmetric-mm.json"),
        write_json(dir, "no-box.json", &no_box),
    ]
}

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

// ---------------------------------------------------------------- DXF

fn close(p: [f64; 2], q: [f64; 2]) -> bool {
    (0..2).all(|k| (p[k] - q[k]).abs() <= 1e-10 + 1e-12 * q[k].abs())
}

fn xy(p: &dxf::Point) -> [f64; 2] {
    assert_eq!(p.z, 0.0, "an entity off the drawing plane");
    [p.x, p.y]
}

/// Every expected item matched by exactly one found item (`same` decides).
fn match_all<T: std::fmt::Debug, U: std::fmt::Debug>(
    what: &str,
    found: &[T],
    expected: &[U],
    same: impl Fn(&T, &U) -> bool,
) {
    assert_eq!(
        found.len(),
        expected.len(),
        "{what}: found {found:?}, expected {expected:?}"
    );
    let mut used = vec![false; found.len()];
    for e in expected {
        let k = (0..found.len()).find(|&k| !used[k] && same(&found[k], e));
        let k = k.unwrap_or_else(|| panic!("{what}: nothing at {e:?} among {found:?}"));
        used[k] = true;
    }
}

fn on<'a>(dr: &'a Drawing, layer: &str) -> Vec<&'a EntityType> {
    dr.entities()
        .filter(|e| e.common.layer == layer)
        .map(|e| &e.specific)
        .collect()
}

fn points(dr: &Drawing, layer: &str) -> Vec<[f64; 2]> {
    on(dr, layer)
        .into_iter()
        .filter_map(|e| match e {
            EntityType::ModelPoint(p) => Some(xy(&p.location)),
            _ => None,
        })
        .collect()
}

fn circles(dr: &Drawing, layer: &str) -> Vec<([f64; 2], f64)> {
    on(dr, layer)
        .into_iter()
        .filter_map(|e| match e {
            EntityType::Circle(c) => Some((xy(&c.center), c.radius)),
            _ => None,
        })
        .collect()
}

fn p3(p: &dxf::Point) -> P3 {
    [p.x, p.y, p.z]
}

/// Every LINE of a layer, all views, with its z.
fn lines3(dr: &Drawing, layer: &str) -> Vec<(P3, P3)> {
    on(dr, layer)
        .into_iter()
        .filter_map(|e| match e {
            EntityType::Line(l) => Some((p3(&l.p1), p3(&l.p2))),
            _ => None,
        })
        .collect()
}

fn close3(p: P3, q: P3) -> bool {
    (0..3).all(|k| (p[k] - q[k]).abs() <= 1e-10 + 1e-12 * q[k].abs())
}

/// Either direction of a 3-D segment.
fn same_segment3(f: &(P3, P3), e: &(P3, P3)) -> bool {
    (close3(f.0, e.0) && close3(f.1, e.1)) || (close3(f.0, e.1) && close3(f.1, e.0))
}

fn texts(dr: &Drawing) -> Vec<(String, [f64; 2])> {
    on(dr, "TEXT")
        .into_iter()
        .filter_map(|e| match e {
            EntityType::Text(t) => Some((t.value.clone(), xy(&t.location))),
            _ => None,
        })
        .collect()
}

/// Either direction of a segment.
fn same_segment(f: &([f64; 2], [f64; 2]), e: &([f64; 2], [f64; 2])) -> bool {
    (close(f.0, e.0) && close(f.1, e.1)) || (close(f.0, e.1) && close(f.1, e.0))
}

/// The number after `key` (e.g. "dx = ") in the one title starting with
/// `view`.
fn stated_offset(dr: &Drawing, view: &str, key: &str) -> f64 {
    let titles: Vec<String> = texts(dr)
        .into_iter()
        .map(|(t, _)| t)
        .filter(|t| t.starts_with(view))
        .collect();
    assert_eq!(titles.len(), 1, "one {view} title: {titles:?}");
    let rest = titles[0]
        .split(key)
        .nth(1)
        .unwrap_or_else(|| panic!("the title states {key:?}: {}", titles[0]));
    rest.split(' ').next().unwrap().parse().expect("the offset is a number")
}

fn check_dxf(path: &Path, e: &Expected) {
    let dr = Drawing::load_file(path).unwrap_or_else(|err| panic!("{}: not readable: {err}", path.display()));
    let code = dr.header.default_drawing_units as i32;
    assert_eq!(code, if e.unit == "mm" { 4 } else { 6 }, "$INSUNITS for {}", e.unit);
    let layers: Vec<String> = dr.layers().map(|l| l.name.clone()).collect();
    for l in [
        "EXIT_POINTS",
        "PAIR_SEGMENTS",
        "PLATFORM",
        "CABLES",
        "FRAME",
        "TASK_BOX",
        "TEXT",
    ] {
        assert!(layers.iter().any(|n| n == l), "no layer {l} in {layers:?}");
    }
    let dx = stated_offset(&dr, "SIDE VIEW", "dx = ");
    let (x0, x1) = e.x_range();
    assert!(
        dx > x1 - x0,
        "side view offset {dx} overlaps the top view (x from {x0} to {x1})"
    );
    let dx3 = stated_offset(&dr, "3-D VIEW", "dx3 = ");
    assert_eq!(dx3, 2.0 * dx, "the 3-D view's title says dx3 is twice dx");
    assert!(
        x0 + dx3 > x1 + dx,
        "3-D view offset {dx3} overlaps the side view (x from {} to {})",
        x0 + dx,
        x1 + dx
    );
    // the LINEs of the 3-D view lie right of a cut between it and the side
    // view; those of the flat views left of it, in the plane z = 0
    let cut = 0.5 * (x1 + dx + x0 + dx3);
    let in_3d = |l: &(P3, P3)| l.0[0] > cut && l.1[0] > cut;
    let flat = |p: P3| {
        assert_eq!(p[2], 0.0, "a flat view's LINE off the drawing plane at {p:?}");
        [p[0], p[1]]
    };
    let lines = |layer: &str| -> Vec<([f64; 2], [f64; 2])> {
        lines3(&dr, layer)
            .into_iter()
            .filter(|l| !in_3d(l))
            .map(|(p, q)| (flat(p), flat(q)))
            .collect()
    };
    let lines_3d = |layer: &str| -> Vec<(P3, P3)> { lines3(&dr, layer).into_iter().filter(in_3d).collect() };
    // both views: (x, y) and (x + dx, z)
    let views = |p: P3| [[p[0], p[1]], [p[0] + dx, p[2]]];
    let all = |pts: &[P3]| -> Vec<[f64; 2]> { pts.iter().flat_map(|&p| views(p)).collect() };
    let seg = |p: P3, q: P3| -> [([f64; 2], [f64; 2]); 2] {
        let (u, v) = (views(p), views(q));
        [(u[0], v[0]), (u[1], v[1])]
    };
    let bs: Vec<P3> = (0..6).map(|i| e.attachment(i)).collect();

    match_all("exit points", &points(&dr, "EXIT_POINTS"), &all(&e.a), |f, x| {
        close(*f, *x)
    });
    let rings = circles(&dr, "EXIT_POINTS");
    match_all("exit point circles", &rings, &all(&e.a), |f, x| close(f.0, *x));
    let r = rings[0].1;
    assert!(r > 0.0 && r < 0.05 * (x1 - x0), "circle radius {r}");

    let mut platform: Vec<P3> = bs.clone();
    platform.push(e.p);
    match_all("platform points", &points(&dr, "PLATFORM"), &all(&platform), |f, x| {
        close(*f, *x)
    });
    let rings_b = circles(&dr, "PLATFORM");
    match_all("attachment circles", &rings_b, &all(&bs), |f, x| close(f.0, *x));
    assert!(rings.iter().chain(&rings_b).all(|c| c.1 == r), "one circle radius");

    let mut pair_lines = Vec::new();
    for &(i, j) in &PAIRS {
        pair_lines.extend(seg(e.a[i], e.a[j]));
        pair_lines.extend(seg(bs[i], bs[j]));
    }
    match_all("pair segments", &lines("PAIR_SEGMENTS"), &pair_lines, same_segment);
    let cables: Vec<_> = (0..6).flat_map(|i| seg(e.a[i], bs[i])).collect();
    match_all("cables", &lines("CABLES"), &cables, same_segment);
    let frame: Vec<_> = (0..3).flat_map(|k| seg(e.frame(k), e.frame((k + 1) % 3))).collect();
    match_all("frame", &lines("FRAME"), &frame, same_segment);

    let boxes: Vec<_> = match e.task_box {
        None => Vec::new(),
        Some((lo, hi)) => {
            let mut v = Vec::new();
            for (shift, j) in [(0.0, 1), (dx, 2)] {
                let c = [[lo[0], lo[j]], [hi[0], lo[j]], [hi[0], hi[j]], [lo[0], hi[j]]].map(|p| [p[0] + shift, p[1]]);
                v.extend((0..4).map(|k| (c[k], c[(k + 1) % 4])));
            }
            v
        }
    };
    match_all("task box", &lines("TASK_BOX"), &boxes, same_segment);

    // the outline: one closed loop through the six attachment points in the
    // top view, going round once; the side view draws the same edges
    let outline = lines("PLATFORM");
    assert_eq!(outline.len(), 12, "platform outline: {outline:?}");
    let split = 0.5 * (x1 + x0 + dx);
    let (top, side): (Vec<_>, Vec<_>) = outline.into_iter().partition(|l| l.0[0] < split && l.1[0] < split);
    let index = |p: [f64; 2]| {
        (0..6)
            .find(|&i| close(p, views(bs[i])[0]))
            .unwrap_or_else(|| panic!("outline vertex {p:?} is no attachment point"))
    };
    let mut next = [usize::MAX; 6];
    for l in &top {
        next[index(l.0)] = index(l.1);
    }
    let mut at = 0;
    let mut seen = [false; 6];
    for _ in 0..6 {
        assert!(at < 6 && !seen[at], "the outline is not one loop: {next:?}");
        seen[at] = true;
        at = next[at];
    }
    assert_eq!(at, 0, "the outline does not close: {next:?}");
    let c = [0, 1].map(|k| bs.iter().map(|p| p[k]).sum::<f64>() / 6.0);
    let ang = |i: usize| (bs[i][1] - c[1]).atan2(bs[i][0] - c[0]);
    let turn: f64 = (0..6)
        .map(|i| {
            let d = ang(next[i]) - ang(i);
            d.sin().atan2(d.cos())
        })
        .sum();
    assert!(
        (turn.abs() - std::f64::consts::TAU).abs() < 1e-9,
        "outline turns {turn}"
    );
    let side_edges: Vec<_> = (0..6).map(|i| seg(bs[i], bs[next[i]])[1]).collect();
    match_all("side view outline", &side, &side_edges, same_segment);

    // the 3-D view: the same segments at (x + dx3, y, z), z the design's
    let at3 = |p: P3| [p[0] + dx3, p[1], p[2]];
    let seg3 = |p: P3, q: P3| (at3(p), at3(q));
    // every cable from A_i to B_i, in that direction
    let cables3: Vec<_> = (0..6).map(|i| seg3(e.a[i], bs[i])).collect();
    match_all("3-D view cables (A_i -> B_i)", &lines_3d("CABLES"), &cables3, |f, x| {
        close3(f.0, x.0) && close3(f.1, x.1)
    });
    let pairs3: Vec<_> = PAIRS
        .iter()
        .flat_map(|&(i, j)| [seg3(e.a[i], e.a[j]), seg3(bs[i], bs[j])])
        .collect();
    match_all(
        "3-D view pair segments",
        &lines_3d("PAIR_SEGMENTS"),
        &pairs3,
        same_segment3,
    );
    let outline3: Vec<_> = (0..6).map(|i| seg3(bs[i], bs[next[i]])).collect();
    match_all("3-D view outline", &lines_3d("PLATFORM"), &outline3, same_segment3);
    let frame3: Vec<_> = (0..3).map(|k| seg3(e.frame(k), e.frame((k + 1) % 3))).collect();
    match_all("3-D view frame", &lines_3d("FRAME"), &frame3, same_segment3);
    // the task box: its 8 corners, an edge between every two that differ in
    // one coordinate alone
    let box3: Vec<_> = match e.task_box {
        None => Vec::new(),
        Some((lo, hi)) => {
            let corners: Vec<P3> = (0..8)
                .map(|m: usize| [0, 1, 2].map(|k| if m & (1 << k) == 0 { lo[k] } else { hi[k] }))
                .collect();
            let mut v = Vec::new();
            for (n, p) in corners.iter().enumerate() {
                for q in &corners[n + 1..] {
                    if (0..3).filter(|&k| p[k] != q[k]).count() == 1 {
                        v.push(seg3(*p, *q));
                    }
                }
            }
            v
        }
    };
    assert_eq!(box3.len(), if e.task_box.is_some() { 12 } else { 0 });
    match_all("3-D view task box", &lines_3d("TASK_BOX"), &box3, same_segment3);
    assert!(
        lines_3d("EXIT_POINTS").is_empty() && lines_3d("TEXT").is_empty(),
        "LINEs on layers that hold none"
    );

    // labels near their points, both views; titles and the note
    let t = texts(&dr);
    // 13 per flat view, the 3-D view's title, the note
    assert_eq!(t.len(), 2 * 13 + 2, "texts: {t:?}");
    for (name, pts) in [("A", &e.a[..]), ("B", &bs[..])] {
        for (i, p) in pts.iter().enumerate() {
            let label = format!("{name}{}", i + 1);
            let at: Vec<[f64; 2]> = t.iter().filter(|(v, _)| *v == label).map(|(_, q)| *q).collect();
            match_all(&label, &at, &views(*p), |f, x| {
                ((f[0] - x[0]).powi(2) + (f[1] - x[1]).powi(2)).sqrt() < 3.0 * r
            });
        }
    }
    let note: Vec<&String> = t
        .iter()
        .map(|(v, _)| v)
        .filter(|v| v.starts_with("cspr export"))
        .collect();
    assert_eq!(note.len(), 1);
    let placed = if e.task_box.is_some() {
        "task box centre"
    } else {
        "no task box"
    };
    assert!(
        note[0].contains(placed) && note[0].contains(&format!("[{}]", e.unit)),
        "note: {}",
        note[0]
    );
}

#[test]
fn dxf_round_trip_shows_every_point_in_all_three_views() {
    let dir = tempdir();
    for input in inputs(dir.path()) {
        let e = Expected::of(&read_json(&input));
        let out = dir.path().join("drawing.dxf");
        export(&input, "dxf", &out);
        check_dxf(&out, &e);
        // the same input gives the same bytes
        let first = std::fs::read(&out).unwrap();
        export(&input, "dxf", &out);
        assert_eq!(
            first,
            std::fs::read(&out).unwrap(),
            "{}: not reproducible",
            input.display()
        );
    }
}

// ---------------------------------------------------------------- ezdxf

/// The Python of the virtualenv that `make ezdxf` creates (with ezdxf
/// pinned) in the target directory: `$CARGO_TARGET_DIR/venv` (relative to
/// the repository when relative), the directory of the binary under test
/// (TARGET/release/cspr), then `target/venv`. Missing, the test fails
/// naming `make ezdxf`.
fn ezdxf_python() -> PathBuf {
    let mut dirs = Vec::new();
    if let Some(t) = std::env::var_os("CARGO_TARGET_DIR") {
        dirs.push(manifest("").join(t));
    }
    if let Some(t) = Path::new(BIN).parent().and_then(Path::parent) {
        dirs.push(t.to_path_buf());
    }
    dirs.push(manifest("target"));
    let mut tried: Vec<PathBuf> = dirs.iter().map(|d| d.join("venv/bin/python")).collect();
    tried.dedup();
    tried.iter().find(|p| p.is_file()).cloned().unwrap_or_else(|| {
        panic!(
            "ezdxf is not installed: no virtualenv python at {tried:?}; run `make ezdxf` \
             (python3 -m venv TARGET/venv and pip install ezdxf; `make test` does it)"
        )
    })
}

/// ezdxf's checks of every DXF named on the command line: `readfile` and
/// `audit()`, then the `recover` loader, and every warning ezdxf logs; one
/// summary line per file, each finding below it; exit 1 on any finding.
const AUDIT: &str = r#"
import logging, sys
import ezdxf
from ezdxf import recover

class Keep(logging.Handler):
    def __init__(self):
        super().__init__(logging.WARNING)
        self.seen = []
    def emit(self, record):
        self.seen.append(record.getMessage())

keep = Keep()
logging.getLogger("ezdxf").addHandler(keep)
print("ezdxf", ezdxf.__version__)
bad = 0
for path in sys.argv[1:]:
    doc = ezdxf.readfile(path)
    audit = doc.audit()
    _, rec = recover.readfile(path)
    found = [("audit fix", e) for e in audit.fixes] + [("audit error", e) for e in audit.errors]
    found += [("recover fix", e) for e in rec.fixes] + [("recover error", e) for e in rec.errors]
    print(f"{path}: audit {len(audit.fixes)} fixes, {len(audit.errors)} errors; "
          f"recover {len(rec.fixes)} fixes, {len(rec.errors)} errors; {len(keep.seen)} warnings")
    for kind, e in found:
        print(f"  {kind} {e.code}: {e.message}")
    for w in keep.seen:
        print(f"  warning: {w}")
    bad += len(found) + len(keep.seen)
    keep.seen.clear()
sys.exit(1 if bad else 0)
"#;

/// ezdxf (the CAD library's own auditor, stricter than the dxf crate's
/// reader) loads every exported DXF without fixing anything: the shipped
/// designs in mm and m, and the inputs of the round trip (two optimise
/// reports, a design without a task box).
#[test]
fn ezdxf_audits_every_exported_dxf_with_nothing_to_fix() {
    let python = ezdxf_python();
    let dir = tempdir();
    let mut sources = vec![manifest("designs/prototype-mm.json")];
    sources.extend(inputs(dir.path()));
    let mut files = Vec::new();
    for (k, input) in sources.iter().enumerate() {
        let out = dir
            .path()
            .join(format!("{k}-{}.dxf", input.file_stem().unwrap().to_string_lossy()));
        export(input, "dxf", &out);
        files.push(out);
    }
    let o = std::process::Command::new(&python)
        .arg("-c")
        .arg(AUDIT)
        .args(&files)
        .output()
        .unwrap_or_else(|err| panic!("cannot start {}: {err} (run `make ezdxf`)", python.display()));
    let (out, err) = (text(&o.stdout), text(&o.stderr));
    let hint = if err.contains("ModuleNotFoundError") {
        " (no ezdxf in that virtualenv: run `make ezdxf`)"
    } else {
        ""
    };
    assert!(
        o.status.success(),
        "ezdxf found something to fix in the DXF export ({} exited with {:?}){hint}:\n{out}{err}",
        python.display(),
        o.status.code()
    );
    for f in &files {
        let line = format!(
            "{}: audit 0 fixes, 0 errors; recover 0 fixes, 0 errors; 0 warnings",
            f.display()
        );
        assert!(
            out.lines().any(|l| l == line),
            "no clean audit of {}:\n{out}{err}",
            f.display()
        );
    }
}

// ---------------------------------------------------------------- CSV

#[test]
fn csv_has_one_row_per_cable_with_its_pair() {
    let dir = tempdir();
    for input in inputs(dir.path()) {
        let e = Expected::of(&read_json(&input));
        let out = dir.path().join("cables.csv");
        export(&input, "csv", &out);
        let body = std::fs::read_to_string(&out).unwrap();
        let rows: Vec<&str> = body.lines().collect();
        let u = &e.unit;
        assert_eq!(
            rows[0],
            format!("cable,pair,a_x_{u},a_y_{u},a_z_{u},b_x_{u},b_y_{u},b_z_{u}")
        );
        assert_eq!(rows.len(), 7, "{body}");
        let pair_of = |i: usize| PAIRS.iter().position(|&(p, q)| p == i || q == i).unwrap() + 1;
        for (i, row) in rows[1..].iter().enumerate() {
            let f: Vec<&str> = row.split(',').collect();
            assert_eq!(f.len(), 8, "{row}");
            assert_eq!(f[0].parse::<usize>().unwrap(), i + 1);
            assert_eq!(f[1].parse::<usize>().unwrap(), pair_of(i), "{row}");
            let v: Vec<f64> = f[2..].iter().map(|x| x.parse().unwrap()).collect();
            // shortest round-trip numbers: exactly the input's values
            assert_eq!(v[..3], e.a[i], "{row}");
            assert_eq!(v[3..], e.b[i], "{row}");
        }
    }
}

// ---------------------------------------------------------------- OpenSCAD

/// The numbers of `name = [ ... ];` in a .scad text.
fn scad_numbers(t: &str, name: &str) -> Vec<f64> {
    let head = format!("\n{name} = [");
    let start = t.find(&head).unwrap_or_else(|| panic!("no variable {name}")) + head.len();
    let mut depth = 1;
    let mut end = start;
    for (k, ch) in t[start..].char_indices() {
        depth += match ch {
            '[' => 1,
            ']' => -1,
            _ => 0,
        };
        if depth == 0 {
            end = start + k;
            break;
        }
    }
    // drop the `// A1` comments, keep the numbers
    t[start..end]
        .lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join(" ")
        .split(|c: char| c == ',' || c == '[' || c == ']' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap_or_else(|_| panic!("{name}: '{s}' is not a number")))
        .collect()
}

fn flat(p: &[P3]) -> Vec<f64> {
    p.iter().flatten().copied().collect()
}

#[test]
fn scad_variables_are_the_points_and_openscad_renders_it() {
    let dir = tempdir();
    let inputs = inputs(dir.path());
    for input in &inputs {
        let e = Expected::of(&read_json(input));
        let out = dir.path().join("model.scad");
        export(input, "scad", &out);
        let t = std::fs::read_to_string(&out).unwrap();
        assert_eq!(scad_numbers(&t, "A"), flat(&e.a));
        assert_eq!(scad_numbers(&t, "b"), flat(&e.b));
        let p = scad_numbers(&t, "P");
        assert!(
            p.iter().zip(e.p).all(|(x, y)| (x - y).abs() <= 1e-12 * (1.0 + y.abs())),
            "P {p:?} vs {:?}",
            e.p
        );
        assert!(t.contains(&format!("unit = \"{}\";", e.unit)));
        // each cable runs from its exit point to the platform's B_i = P + b_i
        assert!(
            t.contains("for (i = [0:5]) cable(A[i], P + b[i], cable_radius);"),
            "the cables' ends: {t}"
        );
        assert!(t.contains(&format!("every length below is in {}", e.unit)));
        match e.task_box {
            Some((lo, hi)) => {
                assert_eq!(scad_numbers(&t, "box_min"), lo.to_vec());
                assert_eq!(scad_numbers(&t, "box_max"), hi.to_vec());
                assert!(t.contains("%translate(box_min) cube(box_max - box_min);"));
            }
            None => assert!(!t.contains("box_min")),
        }
    }
    // the render: `make openscad` installs it (make test does)
    let Some(bin) = openscad() else {
        panic!("openscad is not installed: run `make openscad` (apt-get install -y openscad) to render the .scad test");
    };
    for input in &inputs[..2] {
        let scad = dir.path().join("render.scad");
        let stl = dir.path().join("render.stl");
        export(input, "scad", &scad);
        let o = std::process::Command::new(&bin)
            .arg("-o")
            .arg(&stl)
            .arg(&scad)
            .output()
            .unwrap();
        let log = text(&o.stderr);
        assert!(o.status.success(), "openscad failed on {}: {log}", input.display());
        assert!(!log.contains("WARNING") && !log.contains("ERROR"), "openscad: {log}");
        let stl_text = std::fs::read_to_string(&stl).unwrap();
        assert!(stl_text.starts_with("solid") && stl_text.matches("facet normal").count() > 100);
        let e = Expected::of(&read_json(input));
        let t = std::fs::read_to_string(&scad).unwrap();
        let radius: f64 = t
            .split("\ncable_radius = ")
            .nth(1)
            .and_then(|rest| rest.split(';').next())
            .and_then(|v| v.parse().ok())
            .expect("a cable_radius variable");
        cables_cross_a_plane_where_they_must(&stl_text, &e, radius);
    }
}

/// The triangles of an ASCII STL.
fn stl_triangles(stl: &str) -> Vec<[P3; 3]> {
    let vertices: Vec<P3> = stl
        .lines()
        .filter_map(|l| l.trim().strip_prefix("vertex "))
        .map(|v| {
            let c: Vec<f64> = v.split_whitespace().map(|x| x.parse().unwrap()).collect();
            [c[0], c[1], c[2]]
        })
        .collect();
    assert_eq!(vertices.len() % 3, 0);
    vertices.chunks(3).map(|t| [t[0], t[1], t[2]]).collect()
}

/// The rendered cables, cut by the horizontal plane halfway between the
/// lowest exit point and the highest attachment point B_i = P + b_i: every
/// point of the cut lies on the section of one cable A_i B_i (an ellipse of
/// semi-axes r and r / cos(tilt) about where the segment meets the plane),
/// and each of the six cables is cut. A cable drawn to another end (b_i
/// without P, say) is cut elsewhere or not at all.
fn cables_cross_a_plane_where_they_must(stl: &str, e: &Expected, radius: f64) {
    let top = e.a.iter().map(|a| a[2]).fold(f64::INFINITY, f64::min);
    let bottom = (0..6).map(|i| e.attachment(i)[2]).fold(f64::NEG_INFINITY, f64::max);
    assert!(top - bottom > 10.0 * radius, "no room between frame and platform");
    let z = 0.5 * (top + bottom);
    // where each cable's axis meets the plane, and how far its section reaches
    let crossings: Vec<([f64; 2], f64)> = (0..6)
        .map(|i| {
            let (a, b) = (e.a[i], e.attachment(i));
            let t = (a[2] - z) / (a[2] - b[2]);
            let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let cos = d[2].abs() / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            ([a[0] + t * d[0], a[1] + t * d[1]], 1.01 * radius / cos)
        })
        .collect();
    let mut cut = [0usize; 6];
    for tri in stl_triangles(stl) {
        for (p, q) in [(tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])] {
            if (p[2] - z) * (q[2] - z) >= 0.0 {
                continue;
            }
            let s = (z - p[2]) / (q[2] - p[2]);
            let x = [p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])];
            let near = crossings
                .iter()
                .position(|(c, reach)| ((x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2)).sqrt() <= *reach);
            match near {
                Some(i) => cut[i] += 1,
                None => panic!("the model crosses z = {z} at {x:?}, on no cable: {crossings:?}"),
            }
        }
    }
    assert!(
        cut.iter().all(|&n| n >= 8),
        "cables cut at z = {z}: {cut:?} edge crossings"
    );
}

// ---------------------------------------------------------------- rejections

#[test]
fn bad_command_lines_and_inputs_are_refused() {
    let dir = tempdir();
    let spec = manifest("designs/prototype-mm.json");
    let out = dir.path().join("x.dxf");
    let s = spec.to_str().unwrap();
    let o = out.to_str().unwrap();
    for (args, code, says) in [
        (vec!["export", s, "--format", "step", "--out", o], 2, "step"),
        (vec!["export", s, "--format", "dxf"], 2, "--out"),
        (vec!["export", s, "--out", o], 2, "--format"),
        (vec!["export", s, "--format", "csv", "--out", s], 2, "input"),
    ] {
        let r = run(&args);
        assert_eq!(r.status.code(), Some(code), "{}: {}", show(&args), text(&r.stderr));
        assert!(text(&r.stderr).contains(says), "{}: {}", show(&args), text(&r.stderr));
        assert!(!out.exists(), "{}: wrote {o}", show(&args));
    }
    // a format that does not match the file name is written, with a warning
    let r = run(&["export", s, "--format", "csv", "--out", o]);
    assert_eq!(r.status.code(), Some(0), "{}", text(&r.stderr));
    assert!(
        text(&r.stderr).contains("writing CSV (--format csv) into a file not named .csv"),
        "{}",
        text(&r.stderr)
    );
    std::fs::remove_file(&out).unwrap();
    // JSON that is no design and no report: a points file, an optimisation
    // spec, a report of another command
    let points = manifest("designs/prototype-mm.points.json");
    let opt = manifest("designs/prototype-mm-opt.json");
    let other = write_json(
        dir.path(),
        "profile.json",
        &json!({"schema_version": 1, "kind": "profile", "samples": []}),
    );
    // a report of another format version: refused by its version, not read
    let design: Value =
        serde_json::from_str(&std::fs::read_to_string(manifest("designs/prototype-mm.json")).unwrap()).unwrap();
    let newer = write_json(
        dir.path(),
        "newer.json",
        &json!({"schema_version": 2, "name": "prototype", "design": design}),
    );
    let r = run(&["export", newer.to_str().unwrap(), "--format", "dxf", "--out", o]);
    assert_eq!(r.status.code(), Some(1), "{}", text(&r.stderr));
    assert!(
        text(&r.stderr).contains("schema_version: 2: this cspr reads optimise reports of version 1"),
        "{}",
        text(&r.stderr)
    );
    for input in [&points, &opt, &other, &newer] {
        let args = [
            "export".as_ref(),
            input.as_os_str(),
            "--format".as_ref(),
            "dxf".as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
        ];
        let r = run(&args);
        assert_eq!(r.status.code(), Some(1), "{}: {}", show(&args), text(&r.stderr));
        assert!(
            text(&r.stderr).contains(&input.display().to_string()),
            "{}",
            text(&r.stderr)
        );
        assert!(!out.exists());
    }
    // the input is left as it was when --out names it
    let before = std::fs::read(&spec).unwrap();
    run(&["export", s, "--format", "dxf", "--out", s]);
    assert_eq!(before, std::fs::read(&spec).unwrap());
}
