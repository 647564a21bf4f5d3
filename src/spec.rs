//! The JSON input formats (design specs and point lists) and their validation.
//!
//! Parsing goes through `serde_path_to_error`, so a type error names the field
//! it happened in (`mass: invalid type: string "heavy", expected f64`); the
//! semantic checks after parsing name the field, the index and the value.
//! Nothing here knows about kinematics: [`crate::design::Design::new`] does the
//! geometric checks (parallelograms, degenerate pairs).

use std::fmt;
use std::path::Path;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::defaults::MAX_COORDINATE;

/// The length unit of every length in a design spec, a points file and the
/// reports made from them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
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

/// Six points, one per cable.
pub type Points6 = [Vector3<f64>; 6];

/// A design spec exactly as written in JSON (see README, "Design spec").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSpec {
    /// Free-form design name, copied into every report.
    pub name: String,
    /// Length unit of every length in the spec.
    pub unit: Unit,
    /// Frame exit points a_1..a_6, frame coordinates, z up.
    pub exit_points: Vec<Vec<f64>>,
    /// Platform attachment points b_1..b_6, platform frame, relative to P.
    pub attachment_points: Vec<Vec<f64>>,
    /// Platform mass in kg (> 0).
    pub mass: f64,
    /// Gravity in m/s^2 along -z (> 0); 9.81 when omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<f64>,
}

/// A list of platform positions, in the design's unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointsSpec {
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
    let fail = |message: String| SpecError::Json {
        path: origin.to_string(),
        message,
    };
    if text.trim().is_empty() {
        return Err(fail("file is empty: expected a JSON object {...}".into()));
    }
    if !text.trim_start().starts_with('{') {
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| fail(format!("not valid JSON: {e}")))?;
        let found = match value {
            serde_json::Value::Array(_) => "an array",
            serde_json::Value::String(_) => "a string",
            serde_json::Value::Number(_) => "a number",
            serde_json::Value::Bool(_) => "a boolean",
            _ => "null",
        };
        return Err(fail(format!(
            "expected a JSON object {{...}} at the top level, found {found}"
        )));
    }
    let de = &mut serde_json::Deserializer::from_str(text);
    let parsed: T = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        fail(if path.is_empty() || path == "." {
            inner.to_string()
        } else {
            format!("{path}: {inner}")
        })
    })?;
    de.end().map_err(|e| fail(format!("not valid JSON: {e}")))?;
    Ok(parsed)
}

/// Read a file as UTF-8 text.
pub fn read_text(path: &Path) -> Result<String, SpecError> {
    std::fs::read_to_string(path).map_err(|source| SpecError::Io {
        path: path.display().to_string(),
        source,
    })
}

impl DesignSpec {
    /// Read and parse a design spec; the semantic checks are in
    /// [`DesignSpec::validate`] and in [`crate::design::Design::new`].
    pub fn from_file(path: &Path) -> Result<Self, SpecError> {
        let text = read_text(path)?;
        parse_json(&text, &path.display().to_string())
    }

    /// Gravity in m/s^2 (the default when omitted).
    pub fn gravity_or_default(&self) -> f64 {
        self.gravity.unwrap_or(crate::defaults::GRAVITY)
    }

    /// Check counts, coordinate counts, finiteness and ranges; return the
    /// exit and attachment points as vectors.
    pub fn validate(&self, origin: &str) -> Result<(Points6, Points6), SpecError> {
        if self.name.trim().is_empty() {
            return Err(SpecError::invalid(origin, "name", "must not be empty"));
        }
        let a = six_points(&self.exit_points, "exit_points", origin)?;
        let b = six_points(&self.attachment_points, "attachment_points", origin)?;
        positive_finite(self.mass, "mass", "kg", origin)?;
        if let Some(g) = self.gravity {
            positive_finite(g, "gravity", "m/s^2", origin)?;
        }
        Ok((a, b))
    }
}

impl PointsSpec {
    /// Read and parse a points file.
    pub fn from_file(path: &Path) -> Result<Self, SpecError> {
        let text = read_text(path)?;
        parse_json(&text, &path.display().to_string())
    }

    /// Check every point has three finite, in-range coordinates.
    pub fn validate(&self, origin: &str) -> Result<Vec<Vector3<f64>>, SpecError> {
        if self.points.is_empty() {
            return Err(SpecError::invalid(
                origin,
                "points",
                "is empty: give at least one [x, y, z]",
            ));
        }
        self.points
            .iter()
            .enumerate()
            .map(|(i, c)| point3(c, &format!("points[{i}]"), origin))
            .collect()
    }
}

fn positive_finite(v: f64, field: &str, unit: &str, origin: &str) -> Result<(), SpecError> {
    if !v.is_finite() || v <= 0.0 {
        return Err(SpecError::invalid(
            origin,
            field,
            format!("{v} {unit} is not allowed: expected a finite number > 0"),
        ));
    }
    Ok(())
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
        if !v.is_finite() || v.abs() > MAX_COORDINATE {
            return Err(SpecError::invalid(
                origin,
                format!("{field}[{k}]"),
                format!("{v} is out of range: coordinates must be finite with magnitude <= {MAX_COORDINATE:e}"),
            ));
        }
    }
    Ok(Vector3::new(c[0], c[1], c[2]))
}

/// Parse a command-line point `x,y,z` (negative numbers allowed).
pub fn parse_point_arg(text: &str, flag: &str) -> Result<Vector3<f64>, SpecError> {
    let bad = |message: String| SpecError::invalid("command line", flag, format!("'{text}': {message}"));
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(bad(format!("expected 3 coordinates x,y,z, found {}", parts.len())));
    }
    let mut c = [0.0; 3];
    for (k, p) in parts.iter().enumerate() {
        let axis = ["x", "y", "z"][k];
        let v: f64 = p
            .parse()
            .map_err(|_| bad(format!("{axis} = '{p}' is not a number (expected x,y,z)")))?;
        if !v.is_finite() || v.abs() > MAX_COORDINATE {
            return Err(bad(format!(
                "{axis} = {p} is out of range: coordinates must be finite with magnitude <= {MAX_COORDINATE:e}"
            )));
        }
        c[k] = v;
    }
    Ok(Vector3::new(c[0], c[1], c[2]))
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
