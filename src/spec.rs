//! The JSON input formats (design specs and point lists) and their validation.
//!
//! Parsing goes through `serde_path_to_error`, so a type error names the field
//! it happened in (`mass: invalid type: string "heavy", expected f64`); the
//! semantic checks after parsing name the field, the index and the value.
//! Every section is checked once, by [`DesignSpec::validate`], which returns
//! the typed values ([`CheckedSpec`]: points, mass, gravity, the grid, the
//! [`Requirement`]) that the rest of cspr reads. Nothing here knows about
//! kinematics: [`crate::design::Design::from_checked`] does the geometric
//! checks (parallelograms, degenerate pairs).

use std::fmt;
use std::path::Path;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::defaults::{
    ACCELERATION_MAX, GRAVITY, GRAVITY_RANGE, MASS, MAX_ANALYSE_POINTS, MAX_COORDINATE, MAX_GRID_POINTS,
    MAX_INPUT_BYTES, PAYLOAD_MAX, TENSION,
};
use crate::task::{Accuracy, Requirement, TensionLimits, WrenchSet};

pub mod optimise;
pub mod starter;

/// The length unit of every length in a design spec, a points file and the
/// reports made from them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
pub enum Unit {
    /// metres
    #[serde(rename = "m")]
    M,
    /// millimetres
    #[serde(rename = "mm")]
    Mm,
}

impl Unit {
    /// The unit's symbol as written in specs and reports.
    pub fn symbol(self) -> &'static str {
        match self {
            Unit::M => "m",
            Unit::Mm => "mm",
        }
    }

    /// How many metres one unit is.
    pub fn metres(self) -> f64 {
        match self {
            Unit::M => 1.0,
            Unit::Mm => 1e-3,
        }
    }
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol())
    }
}

/// The origin of values given as command-line flags, in errors (an error
/// with this origin is a usage error: exit code 2).
pub const COMMAND_LINE: &str = "command line";

/// Six points, one per cable.
pub type Points6 = [Vector3<f64>; 6];

/// A design spec exactly as written in JSON (see docs/guide/analysing.md, "Design spec").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignSpec {
    /// Free-form design name, copied into every report.
    pub name: String,
    /// Length unit of every length in the spec.
    pub unit: Unit,
    /// Frame exit points a_1..a_6, frame coordinates, z up.
    #[schemars(length(equal = 6), inner(length(equal = 3)))]
    pub exit_points: Vec<Vec<f64>>,
    /// Platform attachment points b_1..b_6, platform frame, relative to P.
    #[schemars(length(equal = 6), inner(length(equal = 3)))]
    pub attachment_points: Vec<Vec<f64>>,
    /// Platform mass in kg (> 0).
    pub mass: f64,
    /// Gravity in m/s^2 along -z (> 0); 9.81 when omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<f64>,
    /// The task workspace: a box and a grid over it (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub workspace: Option<WorkspaceSpec>,
    /// Per-cable tension limits in N (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tension_limits: Option<TensionLimitsSpec>,
    /// The wrenches the cables must be able to supply (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrench_set: Option<WrenchSetSpec>,
    /// Cable diameter, design unit (>= 0; 0 when omitted): two cables whose
    /// axes come closer than this touch.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cable_diameter: Option<f64>,
    /// A convex body fixed to the platform (optional): no cable may enter it
    /// except at its own attachment point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub platform_body: Option<PlatformBodySpec>,
    /// The accuracy asked of the platform over the task box (optional): the
    /// reports give the actuator accuracy it needs, and the platform errors
    /// of a given actuator accuracy.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accuracy: Option<AccuracySpec>,
}

/// `"accuracy"`: what the platform must hold, or how good the actuators are
/// (at least one value; each > 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AccuracySpec {
    /// the largest position error of P allowed, design unit
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<f64>,
    /// the largest platform rotation allowed, rad (at most pi)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation: Option<f64>,
    /// the actuators' accuracy: the largest error of any cable length,
    /// design unit
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuator_error: Option<f64>,
}

impl AccuracySpec {
    /// Check every given value (> 0, a length within the coordinate range,
    /// a rotation at most pi) and that one is given.
    pub fn validate(&self, origin: &str) -> Result<Accuracy, SpecError> {
        let length = |v: Option<f64>, field: &str| -> Result<Option<f64>, SpecError> {
            match v {
                Some(x) if x.is_nan() || x <= 0.0 => Err(SpecError::invalid(
                    origin,
                    field,
                    format!("{}: expected a length > 0 in the design unit", fmt_num(x)),
                )),
                Some(x) => check_length(x, field, origin).map(Some),
                None => Ok(None),
            }
        };
        let position = length(self.position, "accuracy.position")?;
        let actuator_error = length(self.actuator_error, "accuracy.actuator_error")?;
        let rotation = match self.rotation {
            Some(r) if !(r.is_finite() && r > 0.0 && r <= std::f64::consts::PI) => {
                return Err(SpecError::invalid(
                    origin,
                    "accuracy.rotation",
                    format!("{}: expected a rotation in rad, > 0 and at most pi", fmt_num(r)),
                ))
            }
            r => r,
        };
        if position.is_none() && rotation.is_none() && actuator_error.is_none() {
            return Err(SpecError::invalid(
                origin,
                "accuracy",
                "empty: give position (design unit) and / or rotation (rad) the platform must hold, or the \
                 actuators' actuator_error (design unit)",
            ));
        }
        Ok(Accuracy {
            position,
            rotation,
            actuator_error,
        })
    }
}

/// `"platform_body": {"vertices": [[x, y, z], ...]}`: the corners of a
/// convex body relative to P, design unit (4 to 256; their convex hull).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlatformBodySpec {
    /// the corners, relative to P, design unit
    #[schemars(inner(length(equal = 3)))]
    pub vertices: Vec<Vec<f64>>,
}

impl PlatformBodySpec {
    /// Check the corners (count, coordinates, a hull with an inside); the
    /// body.
    pub fn validate(&self, origin: &str) -> Result<crate::hull::PlatformBody, SpecError> {
        let most = crate::hull::MAX_BODY_VERTICES;
        if !(4..=most).contains(&self.vertices.len()) {
            return Err(SpecError::invalid(
                origin,
                "platform_body.vertices",
                format!(
                    "{} vertices: expected 4 to {most} corners [x, y, z]",
                    self.vertices.len()
                ),
            ));
        }
        let mut pts = Vec::with_capacity(self.vertices.len());
        for (k, v) in self.vertices.iter().enumerate() {
            pts.push(point3(v, &format!("platform_body.vertices[{k}]"), origin)?);
        }
        crate::hull::PlatformBody::new(&pts)
            .map_err(|e| SpecError::invalid(origin, "platform_body.vertices", e.to_string()))
    }
}

/// `"workspace": {"box": {"min": [x,y,z], "max": [x,y,z]}, "points_per_axis": [nx, ny, nz]}`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceSpec {
    /// the box, design unit
    #[serde(rename = "box")]
    pub bounds: BoxSpec,
    /// grid points per axis (inclusive linspaces; 1 means the min value)
    pub points_per_axis: Vec<usize>,
}

/// An axis-aligned box, design unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// lower corner [x, y, z]
    pub min: Vec<f64>,
    /// upper corner [x, y, z]
    pub max: Vec<f64>,
}

/// `"tension_limits": {"min": 1.0, "max": 400.0}`, N per cable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TensionLimitsSpec {
    /// smallest tension, N (>= 0; 0 when omitted)
    #[serde(default)]
    pub min: f64,
    /// largest tension, N (> min; unbounded when omitted)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
}

/// `"wrench_set": {"payload": [0.0, 2.0], "acceleration": [ax, ay, az]}`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WrenchSetSpec {
    /// extra mass carried, kg: [lowest, highest] (0 <= lowest <= highest)
    #[serde(default = "zero_payload")]
    pub payload: Vec<f64>,
    /// acceleration bounds per axis, m/s^2 (>= 0): |a_k| <= bound
    #[serde(default = "zero_acceleration")]
    pub acceleration: Vec<f64>,
}

fn zero_payload() -> Vec<f64> {
    vec![0.0, 0.0]
}

fn zero_acceleration() -> Vec<f64> {
    vec![0.0; 3]
}

/// A validated workspace grid request: inclusive linspaces per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSpec {
    /// lower corner, design unit
    pub min: Vector3<f64>,
    /// upper corner, design unit
    pub max: Vector3<f64>,
    /// points per axis (>= 1)
    pub n: [usize; 3],
}

impl WorkspaceSpec {
    /// Check the box and counts.
    pub fn validate(&self, origin: &str) -> Result<GridSpec, SpecError> {
        let min = point3(&self.bounds.min, "workspace.box.min", origin)?;
        let max = point3(&self.bounds.max, "workspace.box.max", origin)?;
        let n = grid_counts(&self.points_per_axis, "workspace.points_per_axis", origin)?;
        check_box(&min, &max, "workspace.box", origin)?;
        Ok(GridSpec { min, max, n })
    }
}

/// Check that min < max on every axis.
pub fn check_box(min: &Vector3<f64>, max: &Vector3<f64>, field: &str, origin: &str) -> Result<(), SpecError> {
    for k in 0..3 {
        if min[k] >= max[k] {
            let axis = ["x", "y", "z"][k];
            return Err(SpecError::invalid(
                origin,
                field,
                format!(
                    "min {axis} = {} is not below max {axis} = {}: expected min < max",
                    fmt_num(min[k]),
                    fmt_num(max[k])
                ),
            ));
        }
    }
    Ok(())
}

/// Check points-per-axis counts: three integers >= 1 with a bounded product.
pub fn grid_counts(n: &[usize], field: &str, origin: &str) -> Result<[usize; 3], SpecError> {
    if n.len() != 3 {
        return Err(SpecError::invalid(
            origin,
            field,
            format!("expected 3 counts [nx, ny, nz], found {}", n.len()),
        ));
    }
    if let Some(k) = n.iter().position(|&c| c == 0) {
        return Err(SpecError::invalid(
            origin,
            format!("{field}[{k}]"),
            "0 points: expected at least 1 (1 means the min value)",
        ));
    }
    let total = n.iter().try_fold(1usize, |acc, &c| acc.checked_mul(c));
    match total {
        Some(t) if t <= MAX_GRID_POINTS => Ok([n[0], n[1], n[2]]),
        _ => Err(SpecError::invalid(
            origin,
            field,
            format!("{n:?} asks for more than {MAX_GRID_POINTS} points"),
        )),
    }
}

impl TensionLimitsSpec {
    /// Check 0 <= min < max; the limits (max +inf when omitted).
    pub fn validate(&self, origin: &str) -> Result<TensionLimits, SpecError> {
        let (lo, hi) = TENSION;
        if !(self.min.is_finite() && self.min >= lo && self.min < hi) {
            return Err(SpecError::invalid(
                origin,
                "tension_limits.min",
                format!("{} N: expected {lo} to {hi:e} N", fmt_num(self.min)),
            ));
        }
        let max = self.max.unwrap_or(f64::INFINITY);
        if let Some(m) = self.max {
            if !(m.is_finite() && m > self.min && m <= hi) {
                return Err(SpecError::invalid(
                    origin,
                    "tension_limits.max",
                    format!(
                        "{} N: expected a number above min = {} N, at most {hi:e} N",
                        fmt_num(m),
                        fmt_num(self.min)
                    ),
                ));
            }
        }
        Ok(TensionLimits { min: self.min, max })
    }
}

impl WrenchSetSpec {
    /// Check the payload range and acceleration bounds; the wrench set of a
    /// platform of `mass` (kg) under `gravity` (m/s^2), both checked already.
    pub fn validate(&self, origin: &str, mass: f64, gravity: f64) -> Result<WrenchSet, SpecError> {
        if self.payload.len() != 2 {
            return Err(SpecError::invalid(
                origin,
                "wrench_set.payload",
                format!("expected [lowest, highest] in kg, found {} values", self.payload.len()),
            ));
        }
        let (lo, hi) = (self.payload[0], self.payload[1]);
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo <= hi && hi <= PAYLOAD_MAX) {
            return Err(SpecError::invalid(
                origin,
                "wrench_set.payload",
                format!(
                    "[{}, {}] kg: expected 0 <= lowest <= highest <= {PAYLOAD_MAX:e} kg",
                    fmt_num(lo),
                    fmt_num(hi)
                ),
            ));
        }
        if self.acceleration.len() != 3 {
            return Err(SpecError::invalid(
                origin,
                "wrench_set.acceleration",
                format!(
                    "expected 3 bounds [ax, ay, az] in m/s^2, found {}",
                    self.acceleration.len()
                ),
            ));
        }
        let mut a = [0.0; 3];
        for (k, &v) in self.acceleration.iter().enumerate() {
            if !(v.is_finite() && (0.0..=ACCELERATION_MAX).contains(&v)) {
                return Err(SpecError::invalid(
                    origin,
                    format!("wrench_set.acceleration[{k}]"),
                    format!(
                        "{} m/s^2: expected a bound from 0 to {ACCELERATION_MAX:e} m/s^2",
                        fmt_num(v)
                    ),
                ));
            }
            a[k] = v;
        }
        Ok(WrenchSet {
            mass,
            gravity,
            payload: [lo, hi],
            acceleration: a,
        })
    }
}

/// A list of platform positions, in the design's unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PointsSpec {
    /// The unit of the points (optional; when given it must be the design's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<Unit>,
    /// Positions of P, frame coordinates.
    pub points: Vec<Vec<f64>>,
}

/// Why an input file or value was rejected. Every message names the file or
/// field, and the offending value where there is one.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    /// The file could not be read at all.
    #[error("{path}: cannot read file: {source}")]
    Io {
        /// the file
        path: String,
        /// the OS error
        source: std::io::Error,
    },
    /// The file is not valid JSON, or a field has the wrong type, is missing
    /// or is unknown.
    #[error("{path}: {message}")]
    Json {
        /// the file
        path: String,
        /// serde's message, prefixed by the field path
        message: String,
    },
    /// A field parsed but its value is not acceptable.
    #[error("{origin}: {field}: {message}")]
    Invalid {
        /// the file (or command-line flag) the value came from
        origin: String,
        /// the field, with index, e.g. `exit_points[3]`
        field: String,
        /// what is wrong and what was expected
        message: String,
    },
}

impl SpecError {
    /// A semantic error in `field` of the input from `origin`.
    pub fn invalid(origin: &str, field: impl Into<String>, message: impl Into<String>) -> Self {
        SpecError::Invalid {
            origin: origin.to_string(),
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Parse JSON text into `T`, naming the failing field in the error. The
/// top level must be a JSON object (serde would also take an array of the
/// fields in order, which no one writes on purpose).
pub fn parse_json<T: serde::de::DeserializeOwned>(text: &str, origin: &str) -> Result<T, SpecError> {
    parse_json_with_sections(text, origin, &[])
}

/// [`parse_json`], insisting also that the nested sections at these dotted
/// paths, where present, are JSON objects (serde's derived readers would
/// take an array of the fields in order there too). Syntax errors are
/// reported as such (with line and column), before any field is read.
pub fn parse_json_with_sections<T: serde::de::DeserializeOwned>(
    text: &str,
    origin: &str,
    sections: &[&str],
) -> Result<T, SpecError> {
    let fail = |message: String| SpecError::Json {
        path: origin.to_string(),
        message,
    };
    if text.trim().is_empty() {
        return Err(fail("file is empty: expected a JSON object {...}".into()));
    }
    let value: serde_json::Value = match serde_json::from_str(text) {
        Ok(v) => v,
        Err(e) => {
            // a value that does not fit (a number out of range, nesting
            // too deep) has a field; a syntax error has only a place, and is
            // reported first: the typed parse would name a field before it
            // that a buffered section (the family) cannot locate
            let message = e.to_string();
            let of_a_value = ["number out of range", "recursion limit exceeded"];
            if of_a_value.iter().any(|m| message.starts_with(m)) {
                let de = &mut serde_json::Deserializer::from_str(text);
                if let Err(typed) = serde_path_to_error::deserialize::<_, T>(&mut *de) {
                    let path = short_path(&typed.path().to_string());
                    if !(path.is_empty() || path == "." || path.ends_with('?')) {
                        return Err(fail(format!("{path}: {}", typed.into_inner())));
                    }
                }
            }
            return Err(fail(format!(
                "not valid JSON: {e} (JSON has no NaN, Infinity, comments or trailing commas)"
            )));
        }
    };
    let found = match &value {
        serde_json::Value::Object(_) => None,
        serde_json::Value::Array(_) => Some("an array"),
        serde_json::Value::String(_) => Some("a string"),
        serde_json::Value::Number(_) => Some("a number"),
        serde_json::Value::Bool(_) => Some("a boolean"),
        serde_json::Value::Null => Some("null"),
    };
    if let Some(found) = found {
        return Err(fail(format!(
            "expected a JSON object {{...}} at the top level, found {found}"
        )));
    }
    for path in sections {
        let mut v = Some(&value);
        for key in path.split('.') {
            v = v.and_then(|x| x.get(key));
        }
        // null is left to the typed parse: an optional section's null means
        // "none", as the schema says; a required one's is an error there
        if let Some(v) = v.filter(|v| !v.is_object() && !v.is_null()) {
            return Err(SpecError::invalid(
                origin,
                *path,
                format!("expected a JSON object {{...}}, found {}", brief(v)),
            ));
        }
    }
    // from the text (not the value), so that errors keep their line and column
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(&mut *de).map_err(|e| {
        let path = short_path(&e.path().to_string());
        let inner = e.into_inner();
        fail(if path.is_empty() || path == "." {
            inner.to_string()
        } else {
            format!("{path}: {inner}")
        })
    })
}

/// Longest run of one repeated component (`[0][0]...`) a JSON path in an
/// error message shows in full.
pub const MAX_PATH_RUN: usize = 3;

/// A JSON path (`a.b[3].c`) for an error message: a run of more than
/// [`MAX_PATH_RUN`] equal components (a value nested 128 levels deep) is
/// written as its first, the count left out and its last, so the fields
/// around it stay named.
pub fn short_path(path: &str) -> String {
    // components: split before every '.' and '['
    let mut parts: Vec<&str> = Vec::new();
    let mut start = 0;
    for (i, c) in path.char_indices() {
        if i > start && (c == '.' || c == '[') {
            parts.push(&path[start..i]);
            start = i;
        }
    }
    parts.push(&path[start..]);
    let mut out = String::with_capacity(path.len().min(256));
    let mut k = 0;
    while k < parts.len() {
        let run = parts[k..].iter().take_while(|p| **p == parts[k]).count();
        if run > MAX_PATH_RUN {
            out.push_str(&format!("{0}...({1} more {0})...{0}", parts[k], run - 2));
        } else {
            out.push_str(&parts[k..k + run].concat());
        }
        k += run;
    }
    out
}

/// A JSON value for an error message: as written when short, else what it
/// is (a huge array is not repeated back).
pub fn brief(v: &serde_json::Value) -> String {
    let text = v.to_string();
    if text.chars().count() <= 60 {
        return text;
    }
    match v {
        serde_json::Value::Array(a) => format!("an array of {} values", a.len()),
        serde_json::Value::Object(o) => format!("an object with {} keys", o.len()),
        serde_json::Value::String(t) => format!("a string of {} characters", t.chars().count()),
        other => text.chars().take(60).collect::<String>() + if other.is_number() { "" } else { "..." },
    }
}

/// Read a file as UTF-8 text.
///
/// At most [`MAX_INPUT_BYTES`] are read (a larger file, or an endless one
/// such as /dev/zero, is refused without reading the rest).
pub fn read_text(path: &Path) -> Result<String, SpecError> {
    use std::io::Read;
    let io = |source| SpecError::Io {
        path: path.display().to_string(),
        source,
    };
    if path.is_dir() {
        return Err(io(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "is a folder, not a file",
        )));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes))
        .map_err(io)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(SpecError::Json {
            path: path.display().to_string(),
            message: format!(
                "larger than {} MiB: not a spec or points file cspr reads (the limit keeps a wrong file from \
                 filling the memory)",
                MAX_INPUT_BYTES >> 20
            ),
        });
    }
    String::from_utf8(bytes).map_err(|e| SpecError::Json {
        path: path.display().to_string(),
        message: format!(
            "not UTF-8 text (byte {}): expected a JSON file",
            e.utf8_error().valid_up_to()
        ),
    })
}

/// Version of the optimise report format (its `schema_version`): the
/// reports whose `design` section this parser reads, and what `cspr
/// optimise` writes ([`crate::report::optimise::SCHEMA_VERSION`]).
pub const OPTIMISE_REPORT_VERSION: u32 = 1;

impl DesignSpec {
    /// Read and parse a design spec; the semantic checks are in
    /// [`DesignSpec::validate`] and in [`crate::design::Design::new`].
    pub fn from_file(path: &Path) -> Result<Self, SpecError> {
        let text = read_text(path)?;
        Self::from_json(&text, &path.display().to_string())
    }

    /// Parse a design spec from JSON text; `origin` names it in errors.
    ///
    /// A design report of `cspr optimise` (of version
    /// [`OPTIMISE_REPORT_VERSION`]) is read as its `design` section,
    /// so the optimum can be analysed as it is; an optimisation spec gets a
    /// message that says what to do with it.
    pub fn from_json(text: &str, origin: &str) -> Result<Self, SpecError> {
        if let Ok(serde_json::Value::Object(top)) = serde_json::from_str::<serde_json::Value>(text) {
            if top.contains_key("schema_version") && top.get("design").is_some_and(|d| d.is_object()) {
                if top["schema_version"].as_u64() != Some(u64::from(OPTIMISE_REPORT_VERSION)) {
                    return Err(SpecError::invalid(
                        origin,
                        "schema_version",
                        format!(
                            "{}: this cspr reads optimise reports of version {OPTIMISE_REPORT_VERSION}",
                            top["schema_version"]
                        ),
                    ));
                }
                let inner = serde_json::to_string(&top["design"]).map_err(|e| SpecError::Json {
                    path: origin.to_string(),
                    message: e.to_string(),
                })?;
                return Self::from_json(&inner, &format!("{origin}: design"));
            }
            if top.contains_key("front") && top.contains_key("knee") {
                return Err(SpecError::invalid(
                    origin,
                    "front",
                    "this is a `cspr pareto` report, not a design: each entry of its \"front\" has a \"design\" \
                     section (e.g. `jq '.front[K].design' FRONT.json > design.json`, K = its \"knee\" for the knee)",
                ));
            }
            if top.contains_key("axes") && top.contains_key("grid_points") {
                return Err(SpecError::invalid(
                    origin,
                    "axes",
                    "this is a `cspr sweep` report, not a design: its \"best\" point names the parameters; set \
                     them in the spec and run `cspr optimise`, or take a design from `cspr optimise` or `cspr \
                     pareto`",
                ));
            }
            if top.contains_key("family") && !top.contains_key("exit_points") {
                return Err(SpecError::invalid(
                    origin,
                    "family",
                    "this is an optimisation spec, not a design: run `cspr optimise` on it, then use its \
                     report (reports/NAME.json), whose \"design\" section is the optimum",
                ));
            }
        }
        parse_json_with_sections(
            text,
            origin,
            &["workspace", "workspace.box", "tension_limits", "wrench_set", "accuracy"],
        )
    }

    /// Gravity in m/s^2 (the default when omitted).
    pub fn gravity_or_default(&self) -> f64 {
        self.gravity.unwrap_or(GRAVITY)
    }

    /// Check every field once (counts, coordinate counts, finiteness and
    /// ranges, in the order of the spec, the first error returned) and
    /// return the values, typed.
    pub fn validate(&self, origin: &str) -> Result<CheckedSpec, SpecError> {
        if self.name.trim().is_empty() {
            return Err(SpecError::invalid(origin, "name", "must not be empty"));
        }
        let exit_points = six_points(&self.exit_points, "exit_points", origin)?;
        let attachment_points = six_points(&self.attachment_points, "attachment_points", origin)?;
        let mass = check_mass(self.mass).map_err(|m| SpecError::invalid(origin, "mass", m))?;
        let gravity = match self.gravity {
            Some(g) => check_gravity(g).map_err(|m| SpecError::invalid(origin, "gravity", m))?,
            None => GRAVITY,
        };
        let workspace = self.workspace.as_ref().map(|w| w.validate(origin)).transpose()?;
        let cable_diameter = match self.cable_diameter {
            Some(d) => check_length(d, "cable_diameter", origin)?,
            None => 0.0,
        };
        let platform_body = self.platform_body.as_ref().map(|b| b.validate(origin)).transpose()?;
        let accuracy = self.accuracy.as_ref().map(|a| a.validate(origin)).transpose()?;
        let limits = self.tension_limits.as_ref().map(|t| t.validate(origin)).transpose()?;
        let wrench = self
            .wrench_set
            .as_ref()
            .map(|w| w.validate(origin, mass, gravity))
            .transpose()?;
        Ok(CheckedSpec {
            name: self.name.clone(),
            unit: self.unit,
            exit_points,
            attachment_points,
            mass,
            gravity,
            workspace,
            requirement: Requirement::from_sections(mass, gravity, limits, wrench),
            cable_diameter,
            platform_body,
            accuracy,
        })
    }
}

/// A design spec checked by [`DesignSpec::validate`]: its values, typed. The
/// geometric checks follow in [`crate::design::Design::from_checked`].
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedSpec {
    /// the design name (not blank)
    pub name: String,
    /// the length unit
    pub unit: Unit,
    /// a_1..a_6, design unit
    pub exit_points: Points6,
    /// b_1..b_6, design unit
    pub attachment_points: Points6,
    /// platform mass, kg (within [`MASS`])
    pub mass: f64,
    /// gravity, m/s^2 along -z (within [`GRAVITY_RANGE`]; [`GRAVITY`] when omitted)
    pub gravity: f64,
    /// the `workspace` grid, if the spec has one
    pub workspace: Option<GridSpec>,
    /// the `tension_limits` and `wrench_set` sections (no limits and
    /// gravity alone where they are omitted)
    pub requirement: Requirement,
    /// the cable diameter, design unit (0 when omitted)
    pub cable_diameter: f64,
    /// the platform's body, if the spec has one
    pub platform_body: Option<crate::hull::PlatformBody>,
    /// the `accuracy` section, if given
    pub accuracy: Option<Accuracy>,
}

impl PointsSpec {
    /// Read and parse a points file.
    pub fn from_file(path: &Path) -> Result<Self, SpecError> {
        let text = read_text(path)?;
        parse_json(&text, &path.display().to_string())
    }

    /// Check every point has three finite, in-range coordinates, and that
    /// there are 1 to [`MAX_ANALYSE_POINTS`] of them.
    pub fn validate(&self, origin: &str) -> Result<Vec<Vector3<f64>>, SpecError> {
        if self.points.is_empty() {
            return Err(SpecError::invalid(
                origin,
                "points",
                "is empty: give at least one [x, y, z]",
            ));
        }
        if self.points.len() > MAX_ANALYSE_POINTS {
            return Err(SpecError::invalid(
                origin,
                "points",
                format!(
                    "{} points: cspr analyse reports at most {MAX_ANALYSE_POINTS} (its full report is ~3 kB per \
                     point); for grids use cspr workspace --grid-out",
                    self.points.len()
                ),
            ));
        }
        self.points
            .iter()
            .enumerate()
            .map(|(i, c)| point3(c, &format!("points[{i}]"), origin))
            .collect()
    }
}

/// A platform mass in kg within [`MASS`], or what is wrong with it: the one
/// check of a mass, for specs ([`DesignSpec::validate`]) and for
/// [`crate::design::Design::new`].
pub fn check_mass(kg: f64) -> Result<f64, String> {
    in_range(kg, "kg", MASS)
}

/// A length that may be 0 (a cable diameter, a distance bound): finite,
/// 0 to [`MAX_COORDINATE`] in the design unit; else an error naming `field`.
pub fn check_length(v: f64, field: &str, origin: &str) -> Result<f64, SpecError> {
    if v.is_finite() && (0.0..=MAX_COORDINATE).contains(&v) {
        Ok(v)
    } else {
        Err(SpecError::invalid(
            origin,
            field,
            format!(
                "{}: expected a length from 0 to {MAX_COORDINATE:e} in the design unit",
                fmt_num(v)
            ),
        ))
    }
}

/// Gravity in m/s^2 within [`GRAVITY_RANGE`], or what is wrong with it (as
/// [`check_mass`]).
pub fn check_gravity(g: f64) -> Result<f64, String> {
    in_range(g, "m/s^2", GRAVITY_RANGE)
}

/// v if lo <= v <= hi (a physical range: see [`crate::defaults::MASS`]),
/// else the message of the field's error.
fn in_range(v: f64, unit: &str, (lo, hi): (f64, f64)) -> Result<f64, String> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(format!(
            "{} {unit} is not allowed: expected {lo:e} to {hi:e} {unit}",
            fmt_num(v)
        ))
    }
}

/// A number as the shortest decimal that reads back as the same f64, in
/// exponent form when very large or small (`1e-320`, not 320 zeros).
pub fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if v != 0.0 && v.is_finite() && !(1e-4..1e15).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn six_points(list: &[Vec<f64>], field: &str, origin: &str) -> Result<[Vector3<f64>; 6], SpecError> {
    if list.len() != 6 {
        return Err(SpecError::invalid(
            origin,
            field,
            format!(
                "expected 6 points (one per cable, pairs (1,2), (3,4), (5,6)), found {}",
                list.len()
            ),
        ));
    }
    let mut out = [Vector3::zeros(); 6];
    for (i, c) in list.iter().enumerate() {
        out[i] = point3(c, &format!("{field}[{i}]"), origin)?;
    }
    Ok(out)
}

/// Parse one `[x, y, z]` triple, naming `field` in any error.
pub fn point3(c: &[f64], field: &str, origin: &str) -> Result<Vector3<f64>, SpecError> {
    if c.len() != 3 {
        return Err(SpecError::invalid(
            origin,
            field,
            format!("expected 3 coordinates [x, y, z], found {}", c.len()),
        ));
    }
    for (k, &v) in c.iter().enumerate() {
        check_coordinate(v).map_err(|m| SpecError::invalid(origin, format!("{field}[{k}]"), m))?;
    }
    Ok(Vector3::new(c[0], c[1], c[2]))
}

/// The one range check of a coordinate (or of any position-like number a
/// spec or a flag gives): finite, magnitude <= [`MAX_COORDINATE`]. The error
/// is the message.
pub fn check_coordinate(v: f64) -> Result<f64, String> {
    check_number(v, "coordinates")
}

/// [`check_coordinate`] for numbers of another kind (`what`: "lengths",
/// "biases"), named so in the message.
fn check_number(v: f64, what: &str) -> Result<f64, String> {
    if v.is_finite() && v.abs() <= MAX_COORDINATE {
        Ok(v)
    } else {
        Err(format!(
            "{} is out of range: {what} must be finite with magnitude <= {MAX_COORDINATE:e}",
            fmt_num(v)
        ))
    }
}

/// The one parser of comma-separated command-line coordinates: `K` numbers
/// named by `names` (e.g. `"x,y,z"` or `"xmin,ymin,xmax,ymax"`), negative
/// values allowed, each range-checked by [`check_coordinate`]; errors name
/// `flag` and the offending part.
pub fn parse_coordinates<const K: usize>(text: &str, flag: &str, names: &str) -> Result<[f64; K], SpecError> {
    parse_numbers::<K>(text, flag, names, "coordinates")
}

/// [`parse_coordinates`] for a list of numbers of another kind (`what`:
/// "lengths", "biases"), named so in the messages.
pub fn parse_numbers<const K: usize>(text: &str, flag: &str, names: &str, what: &str) -> Result<[f64; K], SpecError> {
    let bad = |message: String| SpecError::invalid(COMMAND_LINE, flag, format!("'{text}': {message}"));
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != K {
        return Err(bad(format!("expected {K} {what} {names}, found {}", parts.len())));
    }
    let labels: Vec<&str> = names.split(',').collect();
    let mut out = [0.0; K];
    for (k, p) in parts.iter().enumerate() {
        let label = labels.get(k).copied().unwrap_or("value");
        let v: f64 = p
            .parse()
            .map_err(|_| bad(format!("{label} = '{p}' is not a number (expected {names})")))?;
        out[k] = check_number(v, what).map_err(|m| bad(format!("{label} = {m}")))?;
    }
    Ok(out)
}

/// One command-line coordinate (`--z`, `--x`, ...), range-checked.
pub fn coordinate_flag(v: f64, flag: &str) -> Result<f64, SpecError> {
    check_coordinate(v).map_err(|m| SpecError::invalid(COMMAND_LINE, flag, m))
}

/// Parse a command-line point `x,y,z` (negative numbers allowed).
pub fn parse_point_arg(text: &str, flag: &str) -> Result<Vector3<f64>, SpecError> {
    parse_coordinates::<3>(text, flag, "x,y,z").map(Vector3::from)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_arg_accepts_negatives_and_rejects_garbage() {
        assert_eq!(
            parse_point_arg("-1, 2.5,-3e-1", "--point").unwrap(),
            Vector3::new(-1.0, 2.5, -0.3)
        );
        let e = parse_point_arg("1,2", "--point").unwrap_err().to_string();
        assert!(e.contains("expected 3 coordinates"), "{e}");
        let e = parse_point_arg("1,x,2", "--point").unwrap_err().to_string();
        assert!(e.contains("y = 'x' is not a number"), "{e}");
        let e = parse_point_arg("1,inf,2", "--point").unwrap_err().to_string();
        assert!(e.contains("out of range"), "{e}");
    }

    /// One validation path: `validate` returns every section typed, as the
    /// design, the workspace grid and the requirement read them (no second
    /// check of a section anywhere), and a design spec's mass and gravity
    /// are refused by the same check, word for word, as `Design::new` refuses
    /// them.
    #[test]
    fn validate_returns_every_section_typed() {
        use crate::design::Design;
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/prototype-mm.json");
        let spec = DesignSpec::from_file(&path).unwrap();
        let c = spec.validate("p.json").unwrap();
        let design = Design::from_checked(&c, "p.json", Default::default()).unwrap();
        assert_eq!((design.mass(), design.gravity()), (c.mass, c.gravity));
        assert_eq!((design.a(), design.b()), (&c.exit_points, &c.attachment_points));
        assert_eq!((c.name.as_str(), c.unit), ("prototype_mm", Unit::Mm));
        let grid = c.workspace.expect("the spec has a workspace");
        assert_eq!(grid.n, [57, 57, 29]);
        assert_eq!(
            (grid.min, grid.max),
            (
                Vector3::new(-700.0, -700.0, -1600.0),
                Vector3::new(700.0, 700.0, -200.0)
            )
        );
        let r = c.requirement;
        assert!(r.explicit);
        assert_eq!(r.limits, TensionLimits { min: 1.0, max: 60.0 });
        assert_eq!(
            r.wrench,
            WrenchSet {
                mass: 1.2,
                gravity: 9.81,
                payload: [0.0, 1.0],
                acceleration: [1.0, 1.0, 2.0]
            }
        );
        // without the optional sections: the static equilibrium of the design
        let bare = DesignSpec {
            workspace: None,
            tension_limits: None,
            wrench_set: None,
            gravity: None,
            ..spec.clone()
        };
        let c = bare.validate("p.json").unwrap();
        let design = Design::from_checked(&c, "p.json", Default::default()).unwrap();
        assert_eq!(c.gravity, crate::defaults::GRAVITY);
        assert_eq!(c.workspace, None);
        assert_eq!(
            c.requirement,
            Requirement::static_equilibrium(design.mass(), design.gravity())
        );
        // only a max: min 0; only a payload: no acceleration
        let some = DesignSpec {
            tension_limits: Some(TensionLimitsSpec {
                min: 0.0,
                max: Some(9.0),
            }),
            wrench_set: Some(WrenchSetSpec {
                payload: vec![0.5, 0.5],
                acceleration: zero_acceleration(),
            }),
            ..bare.clone()
        };
        let r = some.validate("p.json").unwrap().requirement;
        assert!(r.explicit);
        assert_eq!(r.limits, TensionLimits { min: 0.0, max: 9.0 });
        assert_eq!((r.wrench.payload, r.wrench.acceleration), ([0.5, 0.5], [0.0; 3]));
        // mass and gravity: one check, the same words from the spec and from Design::new
        for (mass, gravity, field) in [(0.0, 9.81, "mass"), (2e6, 9.81, "mass"), (1.0, 1e4, "gravity")] {
            let bad = DesignSpec {
                mass,
                gravity: Some(gravity),
                ..bare.clone()
            };
            let from_spec = match bad.validate("p.json") {
                Err(SpecError::Invalid { field: f, message, .. }) => (f, message),
                other => panic!("{mass} {gravity}: {other:?}"),
            };
            let d = &design;
            let from_design = Design::new("d", d.unit(), *d.a(), *d.b(), mass, gravity, d.tol()).unwrap_err();
            assert_eq!(from_spec, (from_design.field.clone(), from_design.message.clone()));
            assert_eq!(from_design.field, field);
            assert!(
                from_design.message.contains("is not allowed: expected"),
                "{from_design}"
            );
        }
    }

    #[test]
    fn json_errors_name_the_field() {
        let e = parse_json::<PointsSpec>(r#"{"points": [[1, 2, "a"]]}"#, "p.json")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("p.json: points[0][2]:"), "{e}");
        let e = parse_json::<PointsSpec>(r#"{"point": []}"#, "p.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `point`"), "{e}");
    }
}
