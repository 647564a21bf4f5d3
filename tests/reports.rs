//! The output layer (issue 9, item 28): what the reports say, not only what
//! the numerics compute.
//!
//! - Every report kind (`analyse`, `workspace`, `profile`, `map`,
//!   `optimise`, `dkp`, `errors`, `tolerance` at a point and over a grid,
//!   `trajectory`, `sweep`, `pareto`), in m and in mm, made by the binary,
//!   has exactly the keys of its published schema in
//!   `schemas/` (checked strictly: no key missing, none extra, at every
//!   level), and each schema's keys are the ones the README documents (the
//!   lists below are written from the README, not from the code); and it
//!   reads back through its Rust report type (`cspr::report::...`, what
//!   `cspr html` reads) to the same JSON, key order included: the type that
//!   writes a report describes it completely.
//! - Every report's `units` is the documented one for its design unit, and
//!   the unit strings agree with the numbers (the same robot written in m and
//!   in mm reports values whose ratios are what the unit strings say).
//! - Every cell of a `map` and every sample of a `profile` equals what
//!   `cspr analyse` (the reference per-pose path) reports at that point.
//! - Each overlay of a map is drawn from its own field (plane Pi from det
//!   M_sup, quadric Sigma from pi_A, the static boundary from the smallest
//!   tension, the wrench-feasible boundary from the margin), checked against
//!   `pose::evaluate` at every cell; each profile series is its column.

mod common;
use common::{manifest, num, parse_report, read_json, run, show, write_json};

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use cspr::design::{Design, Vec3};
use cspr::pose::evaluate;
use cspr::report::PoseReport;
use cspr::spec::DesignSpec;
use serde_json::{json, Value};
use tempfile::TempDir;

/// Workspace kernel vs reference path (different formulas, ~1e-12 apart).
const REL: f64 = 1e-9;

// ------------------------------------------------------------------ helpers

/// Run, require exit code 0 (or `code`) and return stdout.
fn run_code<S: AsRef<OsStr>>(args: &[S], code: i32) -> String {
    let out = run(args);
    assert_eq!(
        out.status.code(),
        Some(code),
        "cspr {} failed\nstderr: {}",
        show(args),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("stdout is UTF-8")
}

fn run_json<S: AsRef<OsStr>>(args: &[S]) -> Value {
    parse_report(&run_code(args, 0))
}

fn load(path: &Path) -> (DesignSpec, Design) {
    let spec = DesignSpec::from_file(path).unwrap_or_else(|e| panic!("{e}"));
    let design = Design::from_spec(&spec, &path.display().to_string()).unwrap_or_else(|e| panic!("{e}"));
    (spec, design)
}

/// |got - want| <= rel * scale.
fn close(got: f64, want: f64, rel: f64, scale: f64, what: &str) {
    assert!(
        (got - want).abs() <= rel * scale,
        "{what}: got {got:e}, want {want:e} (tolerance {:e})",
        rel * scale
    );
}

/// An optional number: null exactly where the reference is null, else close.
fn same_optional(got: &Value, want: &Value, what: &str) {
    match want.as_f64() {
        None => assert!(want.is_null() && got.is_null(), "{what}: got {got}, want {want}"),
        Some(w) => close(num(got, what), w, REL, w.abs(), what),
    }
}

const PROTOTYPE: &str = "designs/prototype-mm.json";
const REFERENCE: &str = "tests/cases/reference-m/design.json";
const GENERAL: &str = "tests/cases/general-m/design.json";

// ------------------------------------------------- the reports to check

/// An optimisation spec of a symmetric family with every length divided by
/// `k` (mm -> m with k = 1000): the same robot in another unit.
fn opt_spec_in(spec: &Value, unit: &str, k: f64) -> Value {
    let mut s = spec.clone();
    s["unit"] = json!(unit);
    let scale = |v: &mut Value| match v {
        Value::Number(n) => *v = json!(n.as_f64().unwrap() / k),
        Value::Object(o) => {
            for (_, x) in o.iter_mut() {
                *x = json!(x.as_f64().unwrap() / k);
            }
        }
        other => panic!("not a length: {other}"),
    };
    assert_eq!(s["family"]["kind"], "symmetric");
    for key in ["frame_radius", "frame_height", "platform_radius"] {
        scale(&mut s["family"][key]);
    }
    for at in ["/cable_diameter", "/constraints/min_cable_distance"] {
        if let Some(length) = s.pointer_mut(at) {
            scale(length);
        }
    }
    for corner in ["min", "max"] {
        for x in s["workspace"]["box"][corner].as_array_mut().unwrap() {
            *x = json!(x.as_f64().unwrap() / k);
        }
        if let Some(room) = s.get_mut("installation_space") {
            for x in room[corner].as_array_mut().unwrap() {
                *x = json!(x.as_f64().unwrap() / k);
            }
        }
    }
    s
}

/// `cspr sweep` of the frame radius over [lo, hi] (3 values) and `cspr
/// pareto` (3 points) of an optimisation spec.
fn explore(dir: &Path, spec: &Value, stem: &str, lo: f64, hi: f64) -> (Value, Value) {
    let path = write_json(dir, &format!("{stem}.json"), spec);
    let sweep = run_json(&[
        "sweep".to_string(),
        path.display().to_string(),
        format!("--param=frame_radius={lo}:{hi}:3"),
    ]);
    let front = dir.join(format!("{stem}.front.json"));
    run_code(
        &[
            "pareto".as_ref(),
            path.as_os_str(),
            "--points=3".as_ref(),
            "--out".as_ref(),
            front.as_os_str(),
        ],
        0,
    );
    (sweep, read_json(&front))
}

/// One report made by the binary: which command, the design unit, the JSON.
struct Made {
    kind: &'static str,
    what: String,
    unit: &'static str,
    report: Value,
}

/// Every kind of report, in m and mm, with and without a requirement, with
/// singular poses, through the binary.
fn make_reports(dir: &Path) -> Vec<Made> {
    let mut out = Vec::new();
    let mut push = |kind, what: &str, unit, report| {
        out.push(Made {
            kind,
            what: what.to_string(),
            unit,
            report,
        })
    };
    let proto = manifest(PROTOTYPE);
    let reference = manifest(REFERENCE);
    let general = manifest(GENERAL);
    for (design, unit, points) in [
        (&proto, "mm", ["0,0,-900", "0,0,0", "690,690,-250"]),
        (&reference, "m", ["0,0,-0.9", "0,0,0", "0.9,0,-0.5"]),
        (&general, "m", ["0,0,-1.2", "1.2,0.8,-0.5", "0.3,0.9,-1.6"]),
    ] {
        let name = design.display().to_string();
        let mut a: Vec<&OsStr> = vec!["analyse".as_ref(), design.as_os_str()];
        for p in &points {
            a.push("--point".as_ref());
            a.push(p.as_ref());
        }
        let analysed = run_json(&a);
        push("analyse", &name, unit, analysed.clone());
        let (zmin, zmax) = if unit == "mm" {
            ("-1500", "100")
        } else {
            ("-1.5", "0.1")
        };
        push(
            "profile",
            &name,
            unit,
            run_json(&[
                "profile".as_ref(),
                design.as_os_str(),
                "--x=0".as_ref(),
                "--y=0".as_ref(),
                format!("--z-min={zmin}").as_ref(),
                format!("--z-max={zmax}").as_ref(),
                "--n=17".as_ref(),
            ]),
        );
        let (z, b) = if unit == "mm" {
            ("-900", "-800,-800,800,800")
        } else {
            ("-0.9", "-0.8,-0.8,0.8,0.8")
        };
        push(
            "map",
            &name,
            unit,
            run_json(&[
                "map".as_ref(),
                design.as_os_str(),
                format!("--z={z}").as_ref(),
                format!("--box2d={b}").as_ref(),
                "--n=5,4".as_ref(),
            ]),
        );
        let bx = if unit == "mm" {
            "-700,-700,-1600,700,700,-200"
        } else {
            "-0.7,-0.7,-1.6,0.7,0.7,0"
        };
        push(
            "workspace",
            &name,
            unit,
            run_json(&[
                "workspace".as_ref(),
                design.as_os_str(),
                format!("--box={bx}").as_ref(),
                "--n=5,5,4".as_ref(),
                "--coupled".as_ref(),
            ]),
        );
        // the lengths of the first point, a few per mille off (a rotated pose)
        let lengths: Vec<String> = (0..6)
            .map(|i| {
                (num(&analysed["poses"][0]["lengths"][i], "length") * (1.0 + 0.002 * (i as f64 - 2.5))).to_string()
            })
            .collect();
        let lengths = lengths.join(",");
        let (point, delta) = (points[0], if unit == "mm" { "1" } else { "0.001" });
        push(
            "dkp",
            &name,
            unit,
            run_json(&[
                "dkp".as_ref(),
                design.as_os_str(),
                format!("--lengths={lengths}").as_ref(),
            ]),
        );
        let (placement, bx) = if unit == "mm" {
            ("0.5", "--box=-300,-300,-1400,300,300,-600")
        } else {
            ("0.0005", "--box=-0.3,-0.3,-1.4,0.3,0.3,-0.6")
        };
        push(
            "tolerance",
            &name,
            unit,
            run_json(&[
                "tolerance".as_ref(),
                design.as_os_str(),
                format!("--point={point}").as_ref(),
                format!("--placement={placement}").as_ref(),
                "--samples=20".as_ref(),
            ]),
        );
        push(
            "tolerance-grid",
            &name,
            unit,
            run_json(&[
                "tolerance".as_ref(),
                design.as_os_str(),
                bx.as_ref(),
                "--n=2,2,2".as_ref(),
                format!("--placement={placement}").as_ref(),
                "--samples=5".as_ref(),
            ]),
        );
        let log = dir.join(format!("{}.csv", design.file_stem().unwrap().to_string_lossy()));
        let to = if unit == "mm" { "50,20,-850" } else { "0.05,0.02,-0.85" };
        run_code(
            &[
                "simulate".as_ref(),
                design.as_os_str(),
                format!("--from={point}").as_ref(),
                format!("--to={to}").as_ref(),
                "--duration=1".as_ref(),
                "--rate=5".as_ref(),
                format!("--noise={placement}").as_ref(),
                "--out".as_ref(),
                log.as_os_str(),
            ],
            0,
        );
        push(
            "trajectory",
            &name,
            unit,
            run_json(&[
                "trajectory".as_ref(),
                design.as_os_str(),
                "--log".as_ref(),
                log.as_os_str(),
            ]),
        );
        push(
            "errors",
            &name,
            unit,
            run_json(&[
                "errors".as_ref(),
                design.as_os_str(),
                format!("--point={point}").as_ref(),
                "--delta".as_ref(),
                delta.as_ref(),
                "--samples=50".as_ref(),
            ]),
        );
    }
    // both feasible (exit 0), with their plots
    for (spec, unit) in [
        ("designs/prototype-mm-opt.json", "mm"),
        ("designs/hall-m-opt.json", "m"),
    ] {
        let stem = Path::new(spec).file_stem().unwrap().to_string_lossy().into_owned();
        let report = dir.join(format!("{stem}.json"));
        run_code(
            &[
                "optimise".as_ref(),
                manifest(spec).as_os_str(),
                "--out".as_ref(),
                report.as_os_str(),
                "--plots".as_ref(),
                dir.join(&stem).as_os_str(),
            ],
            0,
        );
        push("optimise", spec, unit, read_json(&report));
    }
    // the exploration commands, on one spec in mm and the same robot in m
    let mm = read_json(&manifest(FRONT_SPEC));
    for (spec, unit, k) in [(mm.clone(), "mm", 1.0), (opt_spec_in(&mm, "m", 1000.0), "m", 1000.0)] {
        let (sweep, front) = explore(dir, &spec, &format!("front-{unit}"), 800.0 / k, 1600.0 / k);
        push("sweep", FRONT_SPEC, unit, sweep);
        push("pareto", FRONT_SPEC, unit, front);
    }
    out
}

/// The optimisation spec the exploration reports are made from (one free
/// parameter, the frame radius; a real sigma_r / sigma_p trade-off).
const FRONT_SPEC: &str = "designs/frame-radius-mm-opt.json";

// ------------------------------------------------ 1. keys against schemas

fn schema_file(kind: &str) -> PathBuf {
    manifest("schemas").join(format!("{kind}-report.schema.json"))
}

/// The schema with `"additionalProperties": false` on every object schema
/// that lists properties and says nothing about others: a key the schema
/// does not publish fails validation, as does a published required key
/// that is missing.
fn strict(schema: &Value) -> Value {
    match schema {
        Value::Object(m) => {
            let mut out: serde_json::Map<String, Value> = m.iter().map(|(k, v)| (k.clone(), strict(v))).collect();
            if m.contains_key("properties") && !m.contains_key("additionalProperties") {
                out.insert("additionalProperties".into(), json!(false));
            }
            Value::Object(out)
        }
        Value::Array(a) => Value::Array(a.iter().map(strict).collect()),
        other => other.clone(),
    }
}

/// The keys of a schema object (resolving a `$ref` into `$defs`).
fn schema_keys(root: &Value, node: &Value) -> Vec<String> {
    let node = resolve(root, node);
    let mut k: Vec<String> = node["properties"]
        .as_object()
        .unwrap_or_else(|| panic!("no properties in {node}"))
        .keys()
        .cloned()
        .collect();
    k.sort();
    k
}

fn resolve<'a>(root: &'a Value, node: &'a Value) -> &'a Value {
    if let Some(r) = node.get("$ref").and_then(Value::as_str) {
        let name = r.strip_prefix("#/$defs/").unwrap_or_else(|| panic!("ref {r}"));
        return resolve(root, &root["$defs"][name]);
    }
    // an optional object: anyOf [object, null]
    if let Some(alts) = node.get("anyOf").and_then(Value::as_array) {
        if let Some(obj) = alts
            .iter()
            .find(|a| a.get("$ref").is_some() || a.get("properties").is_some())
        {
            return resolve(root, obj);
        }
    }
    if let Some(items) = node.get("items") {
        return resolve(root, items);
    }
    node
}

fn sorted(list: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = list.iter().map(|s| s.to_string()).collect();
    v.sort();
    v
}

// The documented key sets (README: "cspr analyse", "The workspace", "The
// design report"; profile and map under "The workspace").
const HEAD: [&str; 4] = ["design", "unit", "format_version", "units"];
const ANALYSE_POSE: [&str; 29] = [
    "position",
    "lengths",
    "jacobian",
    "sigma_p",
    "sigma_r",
    "sigma_p_xy",
    "sigma_p_z",
    "sigma_r_xy",
    "sigma_r_z",
    "spectral_p",
    "spectral_r",
    "inf_p",
    "inf_r",
    "det_m_sup",
    "pi_a",
    "pi_a_ratio",
    "clearance",
    "pair_tensions",
    "tensions",
    "in_sew",
    "tension_margin",
    "wrench_feasible",
    "singularity",
    "worst_errors",
    "coupled",
    "min_cable_distance",
    "closest_cables",
    "body_clearance",
    "body_clearance_cable",
];
// README: "Coupled actuation"
const COUPLED_POSE: [&str; 4] = [
    "sigma_p_common",
    "sigma_p_mismatch",
    "sigma_r_common",
    "sigma_r_mismatch",
];
// README: "Direct kinematics" and "Error analysis"
const DKP: [&str; 11] = [
    "lengths",
    "guess",
    "position",
    "rotation_vector",
    "rotation_angle",
    "residual",
    "iterations",
    "converged",
    "status",
    "singularity",
    "clearance",
];
const ERRORS: [&str; 9] = [
    "position", "delta", "sigma_p", "sigma_r", "bounds", "vertex", "random", "seed", "units",
];
// README: "Manufacturing tolerances"
const TOLERANCE: [&str; 7] = [
    "position",
    "placement",
    "seed",
    "first_order",
    "worst",
    "vertex",
    "random",
];
const TOLERANCE_FIRST_ORDER: [&str; 6] = [
    "position_sensitivity",
    "rotation_sensitivity",
    "position",
    "rotation",
    "worst_position_signs",
    "worst_rotation_signs",
];
const TOLERANCE_STATS: [&str; 14] = [
    "samples",
    "unconverged",
    "max_position_error",
    "mean_position_error",
    "rms_position_error",
    "max_rotation_error",
    "mean_rotation_error",
    "rms_rotation_error",
    "max_position_ratio",
    "max_rotation_ratio",
    "position_linearisation_error",
    "rotation_linearisation_error",
    "worst_position_placement",
    "worst_rotation_placement",
];
const TOLERANCE_GRID: [&str; 15] = [
    "grid",
    "points",
    "outside_sew",
    "singular_points",
    "solves",
    "unconverged",
    "first_order_position",
    "first_order_rotation",
    "position",
    "rotation",
    "rms_position_error",
    "rms_rotation_error",
    "placement",
    "samples",
    "seed",
];
// README: "Trajectories"
const TRAJECTORY_ROW: [&str; 15] = [
    "t",
    "status",
    "commanded_position",
    "commanded_rotation_angle",
    "measured_position",
    "length_error",
    "position_error",
    "rotation_angle",
    "sigma_p",
    "sigma_r",
    "position_bound",
    "rotation_bound",
    "position_ratio",
    "rotation_ratio",
    "singularity",
];
const ERROR_STATS: [&str; 10] = [
    "samples",
    "unconverged",
    "max_position_error",
    "max_rotation_error",
    "max_position_ratio",
    "max_rotation_ratio",
    "worst_position_pattern",
    "worst_rotation_pattern",
    "position_linearisation_error",
    "rotation_linearisation_error",
];
const UNITS: [&str; 6] = [
    "length",
    "position_sensitivity",
    "rotation_sensitivity",
    "det_m_sup",
    "pi_a",
    "tension",
];
const WORKSPACE_UNITS: [&str; 7] = [
    "length",
    "volume",
    "sigma_p",
    "sigma_r",
    "tension",
    "payload",
    "acceleration",
];
const WORKSPACE_METRICS: [&str; 25] = [
    "points",
    "singular",
    "in_sew",
    "sew_fraction",
    "sew_volume",
    "wrench_feasible",
    "unsolved",
    "sigma_p",
    "sigma_r",
    "worst_sigma_p",
    "worst_sigma_r",
    "min_tension_margin",
    "min_tension_margin_at",
    "min_det_m_sup",
    "min_det_m_sup_at",
    "min_pi_a_ratio",
    "min_pi_a_ratio_at",
    "min_cable_distance",
    "min_cable_distance_at",
    "min_cable_distance_cables",
    "interference_free",
    "crossing_cables",
    "min_body_clearance",
    "min_body_clearance_at",
    "min_body_clearance_cable",
];
const PROFILE_POINT: [&str; 11] = [
    "z",
    "sigma_p",
    "sigma_p_xy",
    "sigma_p_z",
    "sigma_r",
    "sigma_r_xy",
    "sigma_r_z",
    "in_sew",
    "singularity",
    "det_m_sup",
    "pi_a",
];
const OPTIMISE: [&str; 36] = [
    "schema_version",
    "tool",
    "name",
    "unit",
    "spec",
    "seed",
    "solver",
    "tension_solver",
    "family",
    "interrupted",
    "feasible",
    "converged",
    "evaluations",
    "elapsed_s",
    "search_s",
    "objective_evaluations_per_second",
    "design",
    "initial_design",
    "parameters",
    "initial_parameters",
    "free_parameters",
    "objective",
    "metrics",
    "initial_metrics",
    "constraints",
    "initial_constraints",
    "clarabel_check",
    "robustness",
    "best_start",
    "trace",
    "units",
    "plots",
    "build",
    "accuracy",
    "failures",
    "hints",
];
/// The build sheet (README, "Build sheet and accuracy budget"): the names
/// are a fixed interface.
const BUILD: [&str; 5] = ["points", "tension_points", "loads", "cables", "pairs"];
const BUILD_CABLE: [&str; 15] = [
    "cable",
    "pair",
    "exit_point",
    "attachment_point",
    "length_min",
    "length_min_at",
    "length_max",
    "length_max_at",
    "stroke",
    "tension_min",
    "tension_min_at",
    "tension_min_load",
    "tension_max",
    "tension_max_at",
    "tension_max_load",
];
const BUILD_PAIR: [&str; 8] = [
    "pair",
    "cables",
    "tension_min",
    "tension_min_at",
    "tension_min_load",
    "tension_max",
    "tension_max_at",
    "tension_max_load",
];
const ACCURACY: [&str; 16] = [
    "position",
    "rotation",
    "actuator_error",
    "points",
    "singular_points",
    "sigma_p_max",
    "sigma_p_max_at",
    "sigma_r_max",
    "sigma_r_max_at",
    "required_actuator_error",
    "required_actuator_error_at",
    "required_actuator_error_by",
    "position_error",
    "position_error_at",
    "rotation_error",
    "rotation_error_at",
];

/// The build sheet and the accuracy budget of a workspace or optimise
/// report's schema have the documented keys.
fn check_build_and_accuracy(s: &Value, kind: &str) {
    let b = resolve(s, &s["properties"]["build"]);
    assert_eq!(schema_keys(s, b), sorted(&BUILD), "{kind}: build");
    assert_eq!(
        schema_keys(s, &b["properties"]["cables"]),
        sorted(&BUILD_CABLE),
        "{kind}: build.cables"
    );
    assert_eq!(
        schema_keys(s, &b["properties"]["pairs"]),
        sorted(&BUILD_PAIR),
        "{kind}: build.pairs"
    );
    let c = resolve(s, &b["properties"]["cables"]);
    assert_eq!(
        schema_keys(s, &c["properties"]["tension_max_load"]),
        sorted(&["payload", "acceleration"]),
        "{kind}: a load case"
    );
    assert_eq!(
        schema_keys(s, &s["properties"]["accuracy"]),
        sorted(&ACCURACY),
        "{kind}: accuracy"
    );
}

fn metrics_keys() -> Vec<&'static str> {
    WORKSPACE_METRICS.to_vec()
}

/// Each published schema lists the documented keys: top level, per pose,
/// per profile sample, units, and the nested summary objects.
#[test]
fn published_schemas_have_the_documented_keys() {
    let schema = |kind: &str| read_json(&schema_file(kind));
    let with = |extra: &[&str]| -> Vec<String> {
        let mut v: Vec<&str> = HEAD.to_vec();
        v.extend_from_slice(extra);
        sorted(&v)
    };

    let s = schema("analyse");
    assert_eq!(schema_keys(&s, &s), with(&["poses"]), "analyse: top level");
    assert_eq!(
        schema_keys(&s, &s["properties"]["poses"]),
        sorted(&ANALYSE_POSE),
        "analyse: pose"
    );
    let pose = resolve(&s, &s["properties"]["poses"]);
    assert_eq!(
        schema_keys(&s, &pose["properties"]["worst_errors"]),
        sorted(&["position", "rotation"])
    );
    assert_eq!(
        schema_keys(&s, &s["properties"]["units"]),
        sorted(&UNITS),
        "analyse: units"
    );
    assert_eq!(schema_keys(&s, &pose["properties"]["coupled"]), sorted(&COUPLED_POSE));

    let s = schema("workspace");
    let mut top: Vec<&str> = metrics_keys();
    top.extend([
        "grid",
        "tension_solver",
        "tension_limits",
        "wrench_set",
        "coupled",
        "build",
        "accuracy",
        "elapsed_s",
    ]);
    assert_eq!(schema_keys(&s, &s), with(&top), "workspace: top level");
    check_build_and_accuracy(&s, "workspace");
    assert_eq!(schema_keys(&s, &s["properties"]["units"]), sorted(&WORKSPACE_UNITS));
    assert_eq!(schema_keys(&s, &s["properties"]["grid"]), sorted(&["min", "max", "n"]));
    assert_eq!(
        schema_keys(&s, &s["properties"]["tension_limits"]),
        sorted(&["min", "max"])
    );
    assert_eq!(
        schema_keys(&s, &s["properties"]["wrench_set"]),
        sorted(&["payload", "acceleration", "vertices"])
    );
    assert_eq!(
        schema_keys(&s, &s["properties"]["singular"]),
        sorted(&["actuation", "constraint"])
    );
    for k in ["sigma_p", "sigma_r"] {
        assert_eq!(
            schema_keys(&s, &s["properties"][k]),
            sorted(&["mean", "p95", "max"]),
            "{k}"
        );
        let w = format!("worst_{k}");
        assert_eq!(
            schema_keys(&s, &s["properties"][w.as_str()]),
            sorted(&["value", "position"]),
            "{w}"
        );
    }

    let c = resolve(&s, &s["properties"]["coupled"]);
    assert_eq!(
        schema_keys(&s, c),
        sorted(&[
            "in_sew",
            "sigma_p_common",
            "sigma_p_mismatch",
            "sigma_r_mismatch",
            "max_sigma_r_common"
        ])
    );
    assert_eq!(
        schema_keys(&s, &c["properties"]["sigma_r_mismatch"]),
        sorted(&["mean", "p95", "max", "worst_at"])
    );

    let s = schema("dkp");
    let mut top = HEAD.to_vec();
    top.extend(DKP);
    assert_eq!(schema_keys(&s, &s), sorted(&top), "dkp: top level");
    assert_eq!(
        schema_keys(&s, &s["properties"]["units"]),
        sorted(&["length", "rotation"])
    );
    let s = schema("errors");
    let mut top = HEAD.to_vec();
    top.extend(ERRORS.iter().filter(|k| **k != "units"));
    assert_eq!(schema_keys(&s, &s), sorted(&top), "errors: top level");
    assert_eq!(schema_keys(&s, &s["properties"]["vertex"]), sorted(&ERROR_STATS));
    assert_eq!(schema_keys(&s, &s["properties"]["random"]), sorted(&ERROR_STATS));
    assert_eq!(
        schema_keys(&s, &s["properties"]["bounds"]),
        sorted(&["position", "rotation"])
    );
    assert_eq!(
        schema_keys(&s, &s["properties"]["units"]),
        sorted(&["length", "sigma_r", "rotation", "ratio"])
    );

    let s = schema("tolerance");
    let mut top = HEAD.to_vec();
    top.extend(TOLERANCE);
    assert_eq!(schema_keys(&s, &s), sorted(&top), "tolerance: top level");
    assert_eq!(
        schema_keys(&s, &s["properties"]["first_order"]),
        sorted(&TOLERANCE_FIRST_ORDER)
    );
    assert_eq!(schema_keys(&s, &s["properties"]["vertex"]), sorted(&TOLERANCE_STATS));
    assert_eq!(
        schema_keys(&s, &s["properties"]["worst"]),
        sorted(&["position_error", "rotation_error"])
    );
    let s = schema("tolerance-grid");
    let mut top = HEAD.to_vec();
    top.extend(TOLERANCE_GRID);
    assert_eq!(schema_keys(&s, &s), sorted(&top), "tolerance grid: top level");
    for k in ["first_order_position", "first_order_rotation", "position", "rotation"] {
        assert_eq!(
            schema_keys(&s, &s["properties"][k]),
            sorted(&["max", "mean", "at"]),
            "{k}"
        );
    }
    let s = schema("trajectory");
    assert_eq!(
        schema_keys(&s, &s),
        with(&["log", "rows", "summary"]),
        "trajectory: top level"
    );
    assert_eq!(schema_keys(&s, &s["properties"]["rows"]), sorted(&TRAJECTORY_ROW));

    let s = schema("profile");
    assert_eq!(
        schema_keys(&s, &s),
        with(&["x", "y", "points", "minimum_sigma_p", "minimum_sigma_r"]),
        "profile: top level"
    );
    assert_eq!(schema_keys(&s, &s["properties"]["points"]), sorted(&PROFILE_POINT));
    for k in ["minimum_sigma_p", "minimum_sigma_r"] {
        assert_eq!(
            schema_keys(&s, &s["properties"][k]),
            sorted(&["z", "value", "at_interval_end", "in_sew"]),
            "{k}"
        );
    }
    assert_eq!(schema_keys(&s, &s["properties"]["units"]), sorted(&UNITS));

    let s = schema("map");
    assert_eq!(
        schema_keys(&s, &s),
        with(&[
            "z",
            "x",
            "y",
            "sigma_p",
            "sigma_r",
            "in_sew",
            "wrench_feasible",
            "tension_margin",
            "cable_distance",
            "crossings"
        ]),
        "map: top level"
    );
    let items = resolve(&s, &s["properties"]["crossings"]["items"]);
    assert_eq!(
        schema_keys(&s, items),
        sorted(&["cables", "everywhere", "segments"]),
        "map: crossings"
    );
    assert_eq!(schema_keys(&s, &s["properties"]["units"]), sorted(&UNITS));

    let s = read_json(&manifest("schemas/optimise-report.schema.json"));
    assert_eq!(schema_keys(&s, &s), sorted(&OPTIMISE), "optimise: top level");
    check_build_and_accuracy(&s, "optimise");
    assert_eq!(
        schema_keys(&s, &s["properties"]["failures"]),
        sorted(&["constraint", "message", "at", "cables", "load", "value", "limit"]),
        "optimise: failures"
    );
    assert_eq!(
        schema_keys(&s, &s["properties"]["hints"]),
        sorted(&["kind", "message"]),
        "optimise: hints"
    );
    assert_eq!(schema_keys(&s, &s["properties"]["units"]), sorted(&WORKSPACE_UNITS));
    for k in ["metrics", "initial_metrics"] {
        assert_eq!(
            schema_keys(&s, &s["properties"][k]),
            sorted(&metrics_keys()),
            "optimise: {k}"
        );
    }
}

/// A report read through its type and written again: the same text.
fn reads_back<T: serde::Serialize + serde::de::DeserializeOwned>(m: &Made) {
    let text = serde_json::to_string_pretty(&m.report).unwrap();
    let typed: T = serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(&text))
        .unwrap_or_else(|e| panic!("{} report of {}: not read by its type: {e}", m.kind, m.what));
    let again = serde_json::to_string_pretty(&typed).unwrap();
    assert!(
        again == text,
        "{} report of {}: written again by its type, it differs",
        m.kind,
        m.what
    );
}

/// Every report read back through its report type.
fn read_back(m: &Made) {
    use cspr::report as r;
    match m.kind {
        "analyse" => reads_back::<r::AnalyseReport>(m),
        "workspace" => reads_back::<r::WorkspaceReport>(m),
        "profile" => reads_back::<r::ProfileReport>(m),
        "map" => reads_back::<r::MapReport>(m),
        "optimise" => reads_back::<r::optimise::OptimiseReport>(m),
        "dkp" => reads_back::<r::direct::DkReport>(m),
        "errors" => reads_back::<r::errors::ErrorReport>(m),
        "tolerance" => reads_back::<r::tolerance::ToleranceReport>(m),
        "tolerance-grid" => reads_back::<r::tolerance::ToleranceGridReport>(m),
        "trajectory" => reads_back::<r::trajectory::TrajectoryReport>(m),
        "sweep" => reads_back::<r::sweep::SweepReport>(m),
        "pareto" => reads_back::<r::pareto::ParetoReport>(m),
        k => panic!("no report type for {k}"),
    }
}

/// Every report the binary writes validates against its published schema
/// made strict: no documented key missing, no undocumented key, at every
/// level; and reads back through its report type to the same JSON.
#[test]
fn every_report_has_exactly_the_keys_of_its_published_schema() {
    let dir = TempDir::new().unwrap();
    let reports = make_reports(dir.path());
    for kind in [
        "analyse",
        "workspace",
        "profile",
        "map",
        "optimise",
        "dkp",
        "errors",
        "tolerance",
        "tolerance-grid",
        "trajectory",
        "sweep",
        "pareto",
    ] {
        assert!(reports.iter().any(|m| m.kind == kind), "no {kind} report made");
        let published = read_json(&schema_file(kind));
        let validator = jsonschema::validator_for(&strict(&published)).unwrap_or_else(|e| panic!("{kind}: {e}"));
        let plain = jsonschema::validator_for(&published).unwrap();
        for m in reports.iter().filter(|m| m.kind == kind) {
            let errors: Vec<String> = validator
                .iter_errors(&m.report)
                .map(|e| format!("{e} at {}", e.instance_path()))
                .collect();
            assert!(errors.is_empty(), "{kind} report of {}: {errors:#?}", m.what);
            assert!(plain.is_valid(&m.report));
            read_back(m);
            // the strict schema can fail: a renamed key does not validate
            let mut renamed = m.report.clone();
            let obj = renamed.as_object_mut().unwrap();
            let v = obj.remove("units").unwrap();
            obj.insert("unit_names".into(), v);
            assert!(!validator.is_valid(&renamed), "{kind}: a renamed key passes");
        }
    }
}

// ------------------------------------------------------------- 2. units

/// The units every report must state for design unit `u`, from the README's
/// tables (analyse's "unit" column; the workspace summary's quantities).
fn documented_units(kind: &str, u: &str) -> Value {
    match kind {
        "analyse" | "profile" | "map" => json!({
            "length": u,
            "position_sensitivity": "1 (unit/unit, dimensionless)",
            "rotation_sensitivity": format!("rad/{u}"),
            "det_m_sup": "1 (dimensionless)",
            "pi_a": format!("{u}^3"),
            "tension": "N",
        }),
        "workspace" | "optimise" | "pareto" => json!({
            "length": u,
            "volume": format!("{u}^3"),
            "sigma_p": "1 (dimensionless)",
            "sigma_r": format!("rad/{u}"),
            "tension": "N",
            "payload": "kg",
            "acceleration": "m/s^2",
        }),
        "dkp" => json!({"length": u, "rotation": "rad"}),
        "sweep" => json!({
            "parameters": "per axis (axes[k].unit): the design unit for lengths, deg for angles",
            "objective": "1 (dimensionless, 1 at the initial design)",
            "sigma_r": format!("rad/{u}"),
            "sigma_p": "1 (unit/unit, dimensionless)",
            "tension_margin": "N",
            "clearance": "1 (dimensionless, 0 to 1)",
            "length": u,
        }),
        "tolerance" | "tolerance-grid" => json!({
            "length": u,
            "rotation": "rad",
            "position_sensitivity": "1 (unit/unit, dimensionless)",
            "rotation_sensitivity": format!("rad/{u}"),
            "ratio": "1 (dimensionless)",
        }),
        "trajectory" => json!({
            "time": "s",
            "length": u,
            "rotation": "rad",
            "sigma_p": "1 (unit/unit, dimensionless)",
            "sigma_r": format!("rad/{u}"),
            "ratio": "1 (dimensionless)",
        }),
        "errors" => json!({
            "length": u,
            "sigma_r": format!("rad/{u}"),
            "rotation": "rad",
            "ratio": "1 (dimensionless)",
        }),
        _ => panic!("{kind}"),
    }
}

#[test]
fn every_report_states_the_documented_units() {
    let dir = TempDir::new().unwrap();
    let reports = make_reports(dir.path());
    let mut seen = std::collections::BTreeSet::new();
    for m in &reports {
        assert_eq!(m.report["unit"], m.unit, "{} report of {}: unit", m.kind, m.what);
        assert_eq!(
            m.report["units"],
            documented_units(m.kind, m.unit),
            "{} report of {}: units",
            m.kind,
            m.what
        );
        seen.insert((m.kind, m.unit));
    }
    for kind in [
        "analyse",
        "workspace",
        "profile",
        "map",
        "optimise",
        "dkp",
        "errors",
        "tolerance",
        "tolerance-grid",
        "trajectory",
        "sweep",
        "pareto",
    ] {
        for unit in ["m", "mm"] {
            assert!(seen.contains(&(kind, unit)), "no {kind} report in {unit}");
        }
    }
}

/// The power of the design's length unit in a unit string: "mm" 1, "rad/mm"
/// -1, "mm^3" 3, "N" and "1 (dimensionless)" 0.
fn length_power(unit_string: &str, u: &str) -> i32 {
    let s = unit_string.split(" (").next().unwrap();
    let (num, den) = s.split_once('/').unwrap_or((s, ""));
    let power = |part: &str| -> i32 {
        part.split('*')
            .map(|t| match t.split_once('^') {
                Some((b, e)) if b == u => e.parse::<i32>().unwrap(),
                None if t == u => 1,
                _ => 0,
            })
            .sum()
    };
    power(num) - power(den)
}

/// The same robot in m and in mm (every length times 1000): each reported
/// number differs by 1000^k, k the power of the length unit in its unit
/// string. So the unit strings say what the numbers are.
#[test]
fn unit_strings_agree_with_the_numbers() {
    let dir = TempDir::new().unwrap();
    let m_spec = read_json(&manifest(GENERAL));
    let mut mm_spec = m_spec.clone();
    mm_spec["unit"] = json!("mm");
    for key in ["exit_points", "attachment_points"] {
        for p in mm_spec[key].as_array_mut().unwrap() {
            for x in p.as_array_mut().unwrap() {
                *x = json!(x.as_f64().unwrap() * 1000.0);
            }
        }
    }
    let m_path = write_json(dir.path(), "m.json", &m_spec);
    let mm_path = write_json(dir.path(), "mm.json", &mm_spec);
    let points = [[0.0, 0.0, -1.2], [0.4, -0.3, -0.8], [1.2, 0.8, -0.5]];
    let arg = |p: &[f64; 3], f: f64| format!("--point={},{},{}", p[0] * f, p[1] * f, p[2] * f);
    let analyse = |path: &Path, f: f64| {
        let mut a: Vec<String> = vec!["analyse".into(), path.display().to_string()];
        a.extend(points.iter().map(|p| arg(p, f)));
        run_json(&a)
    };
    let (rm, rmm) = (analyse(&m_path, 1.0), analyse(&mm_path, 1000.0));
    let ratio_check = |unit_key: &str, vm: &Value, vmm: &Value, what: &str, units_m: &Value, units_mm: &Value| {
        let km = length_power(units_m[unit_key].as_str().unwrap(), "m");
        let kmm = length_power(units_mm[unit_key].as_str().unwrap(), "mm");
        assert_eq!(km, kmm, "{what}: units {} vs {}", units_m[unit_key], units_mm[unit_key]);
        let factor = 1000f64.powi(km);
        let flat = |v: &Value| -> Vec<f64> {
            match v {
                Value::Array(a) => a
                    .iter()
                    .flat_map(|x| x.as_array().cloned().unwrap_or(vec![x.clone()]))
                    .map(|x| num(&x, what))
                    .collect(),
                x => vec![num(x, what)],
            }
        };
        let (a, b) = (flat(vm), flat(vmm));
        assert_eq!(a.len(), b.len(), "{what}");
        let mag = a.iter().fold(0.0_f64, |s, x| s.max(x.abs())) * factor;
        assert!(mag > 0.0, "{what}: all zero");
        for (x, y) in a.iter().zip(&b) {
            close(*y, x * factor, REL, mag, &format!("{what} ({unit_key}: x 1000^{km})"));
        }
    };
    let (um, umm) = (&rm["units"], &rmm["units"]);
    for (i, (pm, pmm)) in rm["poses"]
        .as_array()
        .unwrap()
        .iter()
        .zip(rmm["poses"].as_array().unwrap())
        .enumerate()
    {
        for (key, unit_key) in [
            ("position", "length"),
            ("lengths", "length"),
            ("sigma_p", "position_sensitivity"),
            ("sigma_p_xy", "position_sensitivity"),
            ("sigma_p_z", "position_sensitivity"),
            ("spectral_p", "position_sensitivity"),
            ("inf_p", "position_sensitivity"),
            ("sigma_r", "rotation_sensitivity"),
            ("sigma_r_xy", "rotation_sensitivity"),
            ("sigma_r_z", "rotation_sensitivity"),
            ("spectral_r", "rotation_sensitivity"),
            ("inf_r", "rotation_sensitivity"),
            ("det_m_sup", "det_m_sup"),
            ("pi_a", "pi_a"),
            ("tensions", "tension"),
            ("pair_tensions", "tension"),
            ("tension_margin", "tension"),
            ("min_cable_distance", "length"),
        ] {
            ratio_check(unit_key, &pm[key], &pmm[key], &format!("poses[{i}].{key}"), um, umm);
        }
        let rows = |p: &Value, r: std::ops::Range<usize>| json!(p["jacobian"].as_array().unwrap()[r].to_vec());
        ratio_check(
            "position_sensitivity",
            &rows(pm, 0..3),
            &rows(pmm, 0..3),
            &format!("poses[{i}].jacobian[0..3]"),
            um,
            umm,
        );
        ratio_check(
            "rotation_sensitivity",
            &rows(pm, 3..6),
            &rows(pmm, 3..6),
            &format!("poses[{i}].jacobian[3..6]"),
            um,
            umm,
        );
    }
    // the workspace summary of the same box
    let ws = |path: &Path, f: f64| {
        let b: Vec<String> = [-0.6, -0.6, -1.6, 0.6, 0.6, -0.4]
            .iter()
            .map(|v| format!("{}", v * f))
            .collect();
        run_json(&[
            "workspace".to_string(),
            path.display().to_string(),
            format!("--box={}", b.join(",")),
            "--n=6,6,5".into(),
        ])
    };
    let (wm, wmm) = (ws(&m_path, 1.0), ws(&mm_path, 1000.0));
    assert_eq!(wm["points"], wmm["points"]);
    assert_eq!(wm["in_sew"], wmm["in_sew"]);
    for (key, unit_key) in [
        ("sew_volume", "volume"),
        ("min_tension_margin", "tension"),
        ("min_tension_margin_at", "length"),
    ] {
        ratio_check(unit_key, &wm[key], &wmm[key], key, &wm["units"], &wmm["units"]);
    }
    for (key, unit_key) in [("sigma_p", "sigma_p"), ("sigma_r", "sigma_r")] {
        for stat in ["mean", "p95", "max"] {
            ratio_check(
                unit_key,
                &wm[key][stat],
                &wmm[key][stat],
                &format!("{key}.{stat}"),
                &wm["units"],
                &wmm["units"],
            );
        }
    }
    // the exploration commands on one optimisation spec in mm and in m: a
    // sweep evaluates the same designs; a front's searches run the same
    // steps in both (to rounding, hence compared to 1e-6: a unit wrong by
    // 1000^k still shows)
    let mm = read_json(&manifest(FRONT_SPEC));
    let (sm, fm) = explore(dir.path(), &opt_spec_in(&mm, "m", 1000.0), "x-m", 0.8, 1.6);
    let (smm, fmm) = explore(dir.path(), &mm, "x-mm", 800.0, 1600.0);
    let (us_m, us_mm) = (&sm["units"], &smm["units"]);
    assert_eq!(sm["points"].as_array().unwrap().len(), 3);
    for i in 0..3 {
        for (key, unit_key) in [
            ("objective", "objective"),
            ("sigma_r", "sigma_r"),
            ("sigma_p", "sigma_p"),
            ("min_tension_margin", "tension_margin"),
            ("min_det_m_sup", "clearance"),
            ("min_pi_a_ratio", "clearance"),
            ("min_cable_distance", "length"),
        ] {
            let (a, b) = (&sm["points"][i][key], &smm["points"][i][key]);
            ratio_check(unit_key, a, b, &format!("sweep points[{i}].{key}"), us_m, us_mm);
        }
    }
    let axis_units = |r: &Value| json!({"length": r["axes"][0]["unit"]});
    let (am, amm) = (axis_units(&sm), axis_units(&smm));
    ratio_check(
        "length",
        &sm["axes"][0]["values"],
        &smm["axes"][0]["values"],
        "sweep axis",
        &am,
        &amm,
    );
    let (fu_m, fu_mm) = (&fm["units"], &fmm["units"]);
    let (front_m, front_mm) = (fm["front"].as_array().unwrap(), fmm["front"].as_array().unwrap());
    assert_eq!(front_m.len(), front_mm.len(), "the same front in m and mm");
    assert!(front_m.len() >= 3);
    for (e_m, e_mm) in front_m.iter().zip(front_mm) {
        for (key, unit_key, v_m, v_mm) in [
            ("sigma_r", "sigma_r", &e_m["sigma_r"], &e_mm["sigma_r"]),
            ("sigma_p", "sigma_p", &e_m["sigma_p"], &e_mm["sigma_p"]),
            (
                "metrics.sigma_r.mean",
                "sigma_r",
                &e_m["metrics"]["sigma_r"]["mean"],
                &e_mm["metrics"]["sigma_r"]["mean"],
            ),
            (
                "metrics.sew_volume",
                "volume",
                &e_m["metrics"]["sew_volume"],
                &e_mm["metrics"]["sew_volume"],
            ),
            (
                "metrics.min_cable_distance",
                "length",
                &e_m["metrics"]["min_cable_distance"],
                &e_mm["metrics"]["min_cable_distance"],
            ),
            (
                "frame_radius",
                "length",
                &e_m["parameters"]["frame_radius"],
                &e_mm["parameters"]["frame_radius"],
            ),
        ] {
            let k = length_power(fu_m[unit_key].as_str().unwrap(), "m");
            assert_eq!(k, length_power(fu_mm[unit_key].as_str().unwrap(), "mm"), "pareto {key}");
            let (x, y) = (num(v_m, key), num(v_mm, key));
            close(
                y,
                x * 1000f64.powi(k),
                1e-6,
                y.abs(),
                &format!("pareto {key} (x 1000^{k})"),
            );
        }
    }
}

// ------------------------------------- 3. map and profile vs cspr analyse

/// `cspr analyse` at the given points (one run, a points file).
fn analyse_at(dir: &Path, design: &Path, points: &[[f64; 3]]) -> Vec<Value> {
    let pf = write_json(dir, "cells.json", &json!({ "points": points }));
    let r = run_json(&[
        OsStr::new("analyse"),
        design.as_os_str(),
        OsStr::new("--points"),
        pf.as_os_str(),
    ]);
    let poses = r["poses"].as_array().unwrap().clone();
    assert_eq!(poses.len(), points.len());
    poses
}

/// Every cell of `cspr map` against `cspr analyse` at the cell: sigma_p,
/// sigma_r, in_sew and wrench_feasible (with the spec's requirement: the
/// analyse pose's own `wrench_feasible`, i.e. its margin >= 0). Returns the
/// counts (cells, taut but infeasible, feasible, singular).
fn check_map_against_analyse(dir: &Path, design: &Path, z: f64, b: [f64; 4], n: (usize, usize)) -> [usize; 4] {
    let r = run_json(&[
        OsStr::new("map"),
        design.as_os_str(),
        format!("--z={z}").as_ref(),
        format!("--box2d={},{},{},{}", b[0], b[1], b[2], b[3]).as_ref(),
        format!("--n={},{}", n.0, n.1).as_ref(),
    ]);
    let xs: Vec<f64> = r["x"].as_array().unwrap().iter().map(|v| num(v, "x")).collect();
    let ys: Vec<f64> = r["y"].as_array().unwrap().iter().map(|v| num(v, "y")).collect();
    assert_eq!((xs.len(), ys.len()), n);
    let zz = num(&r["z"], "z");
    let cells: Vec<[f64; 3]> = ys.iter().flat_map(|&y| xs.iter().map(move |&x| [x, y, zz])).collect();
    let poses = analyse_at(dir, design, &cells);
    let spec = read_json(design);
    let explicit = spec.get("tension_limits").is_some() || spec.get("wrench_set").is_some();
    assert_eq!(
        r["wrench_feasible"].is_null(),
        !explicit,
        "wrench_feasible null exactly without a requirement"
    );
    let weight = num(&spec["mass"], "mass") * 9.81;
    let mut counts = [0; 4];
    for (c, pose) in poses.iter().enumerate() {
        let (ix, iy) = (c % n.0, c / n.0);
        let at = format!(
            "{} map at ({}, {}, {zz}) [{iy}][{ix}]",
            design.display(),
            xs[ix],
            ys[iy]
        );
        counts[0] += 1;
        same_optional(&r["sigma_p"][iy][ix], &pose["sigma_p"], &format!("{at} sigma_p"));
        same_optional(&r["sigma_r"][iy][ix], &pose["sigma_r"], &format!("{at} sigma_r"));
        if let Some(t) = pose["tensions"].as_array() {
            let least = t.iter().map(|x| num(x, "tension")).fold(f64::INFINITY, f64::min);
            assert!(
                least.abs() > 1e-9 * weight,
                "{at}: a tension within rounding of 0, pick another grid"
            );
        } else {
            counts[3] += 1;
        }
        assert_eq!(r["in_sew"][iy][ix], pose["in_sew"], "{at}: in_sew");
        // the maps' tension margin and cable distance are analyse's numbers
        // (the kernel against the pose path: close, null at the same cells)
        match (r["tension_margin"][iy][ix].as_f64(), pose["tension_margin"].as_f64()) {
            (Some(got), Some(want)) => assert!(
                (got - want).abs() <= 1e-9 * weight.max(want.abs()),
                "{at}: tension_margin {got} N, analyse {want} N"
            ),
            (got, want) => assert!(
                got.is_none() && want.is_none(),
                "{at}: tension_margin {got:?}, analyse {want:?}"
            ),
        }
        let (got, want) = (
            num(&r["cable_distance"][iy][ix], "cable_distance"),
            num(&pose["min_cable_distance"], "min_cable_distance"),
        );
        let scale = xs[xs.len() - 1] - xs[0];
        assert!(
            (got - want).abs() <= 1e-9 * scale,
            "{at}: cable_distance {got}, analyse {want}"
        );
        if explicit {
            let want = &pose["wrench_feasible"];
            match pose["tension_margin"].as_f64() {
                Some(t) => {
                    assert!(
                        t.abs() > 1e-9 * weight,
                        "{at}: margin within rounding of 0, pick another grid"
                    );
                    assert_eq!(
                        &r["wrench_feasible"][iy][ix], want,
                        "{at}: wrench_feasible (margin {t} N)"
                    );
                    if pose["in_sew"] == true && t < 0.0 {
                        counts[1] += 1;
                    }
                    counts[2] += (t >= 0.0) as usize;
                }
                // singular: not feasible
                None => assert_eq!(r["wrench_feasible"][iy][ix], false, "{at}: singular cell"),
            }
        }
    }
    counts
}

#[test]
fn map_cells_match_analyse_at_the_same_points() {
    let dir = TempDir::new().unwrap();
    // the prototype (midpoint, mm, limits and a wrench set) at the paper's
    // height, out to where the tensions break the limits and the cables slacken
    let c = check_map_against_analyse(
        dir.path(),
        &manifest(PROTOTYPE),
        -900.0,
        [-1100.0, -1000.0, 1300.0, 1250.0],
        (23, 21),
    );
    eprintln!("prototype map: {c:?} (cells, taut but infeasible, feasible, singular)");
    assert!(
        c[1] > 0 && c[2] > 0,
        "prototype: need taut-but-infeasible and feasible cells: {c:?}"
    );
    // the general case (non-midpoint, m) below its frame ...
    let general = manifest(GENERAL);
    let c = check_map_against_analyse(dir.path(), &general, -1.2, [-1.6, -1.2, 1.4, 1.7], (19, 17));
    eprintln!("general map: {c:?}");
    assert!(c[1] > 0 && c[2] > 0, "general: {c:?}");
    // ... and through the centroid of its pair exit points, which is on
    // plane Pi (actuation-singular: nulls)
    let (_, d) = load(&general);
    let ctr = d.a_star().iter().sum::<Vec3>() / 3.0;
    let c = check_map_against_analyse(
        dir.path(),
        &general,
        ctr.z,
        [ctr.x - 1.3, ctr.y - 1.3, ctr.x + 1.3, ctr.y + 1.3],
        (13, 13),
    );
    eprintln!("general map through the A* centroid: {c:?}");
    assert!(c[3] >= 1, "the slice through the centroid has a singular cell: {c:?}");
    // the reference design has no requirement: wrench_feasible is null
    check_map_against_analyse(dir.path(), &manifest(REFERENCE), -0.9, [-0.9, -0.9, 0.9, 0.9], (9, 9));
}

/// Every sample of `cspr profile` against `cspr analyse` at its point: the
/// six indices, in_sew and singularity; the minima are analyse's values at
/// their heights and no sample is below them.
fn check_profile_against_analyse(dir: &Path, design: &Path, x: f64, y: f64, z: (f64, f64), n: usize) -> usize {
    let r = run_json(&[
        OsStr::new("profile"),
        design.as_os_str(),
        format!("--x={x}").as_ref(),
        format!("--y={y}").as_ref(),
        format!("--z-min={}", z.0).as_ref(),
        format!("--z-max={}", z.1).as_ref(),
        format!("--n={n}").as_ref(),
    ]);
    assert_eq!((num(&r["x"], "x"), num(&r["y"], "y")), (x, y));
    let samples = r["points"].as_array().unwrap();
    assert_eq!(samples.len(), n);
    let mut points: Vec<[f64; 3]> = samples.iter().map(|s| [x, y, num(&s["z"], "z")]).collect();
    let minima = ["minimum_sigma_p", "minimum_sigma_r"];
    for m in minima {
        points.push([x, y, num(&r[m]["z"], m)]);
    }
    let poses = analyse_at(dir, design, &points);
    let keys = [
        "sigma_p",
        "sigma_p_xy",
        "sigma_p_z",
        "sigma_r",
        "sigma_r_xy",
        "sigma_r_z",
    ];
    let mut singular = 0;
    for (i, (s, pose)) in samples.iter().zip(&poses).enumerate() {
        let at = format!("{} profile sample {i} (z = {})", design.display(), s["z"]);
        for k in keys {
            // the same reference path: equal, not merely close
            assert_eq!(s[k], pose[k], "{at}: {k}");
        }
        assert_eq!(s["in_sew"], pose["in_sew"], "{at}: in_sew");
        assert_eq!(s["singularity"], pose["singularity"], "{at}: singularity");
        singular += !s["singularity"].is_null() as usize;
    }
    // the columns can be told apart: a swapped or copied column would fail
    for (a, b) in [
        ("sigma_p_xy", "sigma_p_z"),
        ("sigma_r_xy", "sigma_r_z"),
        ("sigma_p", "sigma_p_xy"),
        ("sigma_r", "sigma_r_xy"),
        ("sigma_p", "sigma_p_z"),
        ("sigma_r", "sigma_r_z"),
    ] {
        assert!(
            poses.iter().any(|p| p[a]
                .as_f64()
                .zip(p[b].as_f64())
                .is_some_and(|(u, v)| (u - v).abs() > 1e-6 * u.abs())),
            "{}: {a} and {b} never differ on this line",
            design.display()
        );
    }
    for (m, key, pose) in [(minima[0], "sigma_p", &poses[n]), (minima[1], "sigma_r", &poses[n + 1])] {
        let v = num(&r[m]["value"], m);
        assert_eq!(
            v,
            num(&pose[key], key),
            "{}: {m}.value is {key} at its z",
            design.display()
        );
        for s in samples {
            if let Some(x) = s[key].as_f64() {
                assert!(v <= x, "{}: {m} = {v} above a sample's {key} = {x}", design.display());
            }
        }
    }
    singular
}

#[test]
fn profile_samples_match_analyse_at_the_same_points() {
    let dir = TempDir::new().unwrap();
    // through the prototype's exit-point plane z = 0 (a sample exactly there:
    // -1500 + 1600 * 150 / 160 = 0), off the axis
    let s = check_profile_against_analyse(dir.path(), &manifest(PROTOTYPE), 30.0, -20.0, (-1500.0, 100.0), 161);
    assert!(s >= 1, "the prototype's line has a singular sample at z = 0");
    check_profile_against_analyse(dir.path(), &manifest(GENERAL), 0.1, -0.2, (-3.5, -0.2), 120);
    check_profile_against_analyse(dir.path(), &manifest(REFERENCE), 0.05, 0.02, (-2.5, -0.05), 90);
}

// -------------------------------------------- 4. overlays and series

/// The documented overlays of a map (README, `cspr map`): label words,
/// colour, style.
fn overlay_named<'a>(overlays: &'a [cspr::plot::Overlay], words: &str) -> &'a cspr::plot::Overlay {
    let found: Vec<_> = overlays.iter().filter(|o| o.label.contains(words)).collect();
    assert_eq!(
        found.len(),
        1,
        "one overlay labelled '{words}' in {:?}",
        overlays.iter().map(|o| &o.label).collect::<Vec<_>>()
    );
    found[0]
}

/// Each overlay of a map is drawn from its own field, checked against the
/// reference path at every cell: the static boundary (white) from the
/// smallest tension, plane Pi (red) from det M_sup, quadric Sigma (black)
/// from pi_A, the wrench-feasible boundary (magenta, dashed, only with a
/// requirement) from the margin that `cspr analyse` reports.
#[test]
fn map_overlays_are_drawn_from_their_own_fields() {
    use cspr::plot::OverlayStyle;
    let path = manifest(GENERAL);
    let (spec, design) = load(&path);
    let req = spec.validate("general").unwrap().requirement;
    assert!(req.explicit);
    let kernel = cspr::kernel::WorkspaceKernel::new(&design, &req);
    let ctr = design.a_star().iter().sum::<Vec3>() / 3.0;
    // two slices: below the frame (taut and slack, feasible and not) and
    // through the A* centroid (plane Pi crosses it: det M_sup changes sign)
    let mut layers = 0;
    for (z, half) in [(-1.2, 1.5), (ctr.z, 1.3), (-0.3, 1.5)] {
        let (nx, ny) = (17, 15);
        let m = cspr::workspace::map::slice_map(
            &design,
            &kernel,
            z,
            (ctr.x - half, ctr.x + half),
            (ctr.y - half, ctr.y + half),
            (nx, ny),
        );
        let crossing = m.crossings.len();
        assert_eq!(
            cspr::figures::map_overlays(&m, false).len(),
            3 + crossing,
            "no wrench-feasible boundary without a requirement"
        );
        let overlays = cspr::figures::map_overlays(&m, true);
        assert_eq!(overlays.len(), 4 + crossing);
        // each crossing layer: the signed distance from the pair's crossing
        // plane n.p = n.u (n = c x (u - v)) where its foot is a crossing (the
        // two cables meet there), undefined where it is not
        for c in &m.crossings {
            let (i, j) = c.cables;
            let o = overlay_named(&overlays, &format!("cables {}-{} cross", i + 1, j + 1));
            assert_eq!((o.colour, o.style), ((255, 140, 0), OverlayStyle::Dashed));
            let (a, b) = (design.a(), design.b());
            let (u, v, cc) = (a[i] - b[i], a[j] - b[j], b[j] - b[i]);
            let n = cc.cross(&(u - v)).normalize();
            let mut defined = 0;
            for (k, g) in o.field.iter().enumerate() {
                let p = Vec3::new(m.coord(0, k % nx), m.coord(1, k / nx), z);
                let offset = n.dot(&p) - n.dot(&u);
                let foot = p - n * offset;
                let meet = cspr::pose::interference::cable_distance(&design, &foot, i, j);
                if g.is_nan() {
                    assert!(meet > 1e-9, "{}: cell {k}: the foot is a crossing", o.label);
                } else {
                    defined += 1;
                    assert!(
                        (g - offset).abs() <= 1e-9 && meet <= 1e-9,
                        "{}: cell {k}: {g} vs {offset}, {meet}",
                        o.label
                    );
                }
            }
            assert!(defined > 0, "{}: no defined cell", o.label);
            layers += 1;
        }
        let sew = overlay_named(&overlays, "static workspace");
        let pi = overlay_named(&overlays, "plane Pi");
        let sigma = overlay_named(&overlays, "quadric Sigma");
        let wrench = overlay_named(&overlays, "wrench-feasible");
        assert_eq!((sew.colour, sew.style), ((255, 255, 255), OverlayStyle::Solid));
        assert_eq!((pi.colour, pi.style), ((220, 20, 20), OverlayStyle::Solid));
        assert_eq!((sigma.colour, sigma.style), ((0, 0, 0), OverlayStyle::Solid));
        assert_eq!((wrench.colour, wrench.style), ((255, 0, 255), OverlayStyle::Dashed));
        let mut want = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
        for i in 0..nx * ny {
            let p = Vec3::new(m.coord(0, i % nx), m.coord(1, i / nx), z);
            let e = evaluate(&design, &p);
            let report = PoseReport::from_result(&e, &req, design.d_norm_product());
            want[0].push(
                e.tensions
                    .map_or(f64::NAN, |t| t.iter().copied().fold(f64::INFINITY, f64::min)),
            );
            want[1].push(e.det_m_sup);
            want[2].push(e.pi_a);
            want[3].push(report.tension_margin.unwrap_or(f64::NAN));
        }
        for (o, w, what) in [
            (sew, &want[0], "smallest tension"),
            (pi, &want[1], "det M_sup"),
            (sigma, &want[2], "pi_A"),
            (wrench, &want[3], "tension margin"),
        ] {
            assert_eq!(o.field.len(), nx * ny, "{}", o.label);
            let mag = w.iter().filter(|v| v.is_finite()).fold(0.0_f64, |s, v| s.max(v.abs()));
            for (i, (g, x)) in o.field.iter().zip(w).enumerate() {
                if x.is_nan() {
                    assert!(
                        g.is_nan(),
                        "{} at cell {i} (z = {z}): {g}, want undefined ({what})",
                        o.label
                    );
                } else {
                    close(
                        *g,
                        *x,
                        REL,
                        mag,
                        &format!("{} at cell {i} (z = {z}) against {what}", o.label),
                    );
                }
            }
        }
        if z == ctr.z {
            let signs = |f: &[f64]| (f.iter().any(|v| *v > 0.0), f.iter().any(|v| *v < 0.0));
            assert_eq!(
                signs(&pi.field),
                (true, true),
                "plane Pi crosses the slice through the centroid"
            );
        }
    }
    assert!(layers > 0, "no slice with a crossing layer was checked");
}

/// Each series of the profile plot is the report's column of its name.
#[test]
fn profile_plot_series_are_the_report_columns() {
    let (_, design) = load(&manifest(GENERAL));
    let p = cspr::workspace::profile::profile(&design, 0.1, -0.2, -3.0, -0.2, 40);
    let report = cspr::report::ProfileReport::new(&design, p);
    let json = serde_json::to_value(&report).unwrap();
    let panels = cspr::figures::profile_panels(&report, design.unit());
    let zs: Vec<f64> = json["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| num(&s["z"], "z"))
        .collect();
    for (panel, base) in panels.iter().zip(["sigma_r", "sigma_p"]) {
        let labels: Vec<&str> = panel.series.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(labels, [base.to_string(), format!("{base},xy"), format!("{base},z")]);
        for s in &panel.series {
            let key = s.label.replace(',', "_");
            assert_eq!(s.xs, zs, "{}: abscissae", s.label);
            let column: Vec<f64> = json["points"]
                .as_array()
                .unwrap()
                .iter()
                .map(|q| q[key.as_str()].as_f64().unwrap_or(f64::NAN))
                .collect();
            assert_eq!(s.ys.len(), column.len());
            for (i, (a, b)) in s.ys.iter().zip(&column).enumerate() {
                assert!(
                    a == b || (a.is_nan() && b.is_nan()),
                    "{} sample {i}: plotted {a}, column {key} = {b}",
                    s.label
                );
            }
        }
        let m = &json[format!("minimum_{base}")];
        assert_eq!(panel.markers.len(), 1);
        assert_eq!(
            (panel.markers[0].0, panel.markers[0].1),
            (num(&m["z"], "z"), num(&m["value"], "value"))
        );
    }
}
