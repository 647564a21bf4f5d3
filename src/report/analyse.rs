//! `cspr analyse` written as it is computed: the poses are evaluated
//! [`CHUNK`] at a time in parallel and serialised before the next chunk, so
//! memory stays O(CHUNK) whatever the point count, in one of four
//! [`PoseFormat`]s. The JSON formats are byte for byte the serialisation of
//! [`AnalyseReport`](super::AnalyseReport).

use std::cell::RefCell;
use std::io::Write;

use rayon::prelude::*;
use serde::ser::{Error as _, SerializeSeq};
use serde::{Serialize, Serializer};

use super::{Header, PoseReport, Units};
use crate::design::{Design, Vec3};
use crate::pose::Singularity;
use crate::spec::Unit;
use crate::task::Requirement;

/// Poses evaluated (in parallel) and held at a time.
pub const CHUNK: usize = 4096;

/// How `cspr analyse` writes its poses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PoseFormat {
    /// one pretty-printed JSON document (the default)
    #[default]
    Json,
    /// the same document on one line
    Compact,
    /// JSON Lines: a header object (design, unit, format_version, units,
    /// pose_count), then one pose object per line
    Jsonl,
    /// CSV: one row per pose, the scalar fields with their units in the
    /// column names (the Jacobian and the worst-error patterns are in the
    /// JSON formats only)
    Csv,
}

/// Why the poses could not be written.
#[derive(Debug, thiserror::Error)]
pub enum StreamError {
    /// the output failed
    #[error("{0}")]
    Io(#[from] std::io::Error),
    /// a number that is neither finite nor reported as null (a bug)
    #[error("internal error: a non-finite value at pose {index} ({position:?})")]
    NonFinite {
        /// index of the pose in the input order
        index: usize,
        /// its position
        position: [f64; 3],
    },
}

/// A design evaluated at `points` under a tension requirement.
#[derive(Clone, Copy)]
pub struct AnalyseJob<'a> {
    /// the design
    pub design: &'a Design,
    /// the tension limits and wrench set of the margins
    pub req: &'a Requirement,
    /// the positions, in the design's unit
    pub points: &'a [Vec3],
    /// the platform body, whose clearance each pose then reports
    pub body: Option<&'a crate::pose::body::PlatformBody>,
}

impl AnalyseJob<'_> {
    /// Evaluate the poses chunk by chunk and hand each chunk, with the index
    /// of its first pose, to `each`; stops at the first non-finite entry.
    pub fn for_each_chunk<E: From<StreamError>>(
        &self,
        mut each: impl FnMut(usize, &[PoseReport]) -> Result<(), E>,
    ) -> Result<(), E> {
        let mut buf: Vec<PoseReport> = Vec::with_capacity(CHUNK.min(self.points.len()));
        for (c, pts) in self.points.chunks(CHUNK).enumerate() {
            buf.clear();
            buf.par_extend(pts.par_iter().map(|p| {
                let mut r = PoseReport::from_result(
                    &crate::pose::evaluate(self.design, p),
                    self.req,
                    self.design.d_norm_product(),
                );
                if let Some(b) = self.body {
                    let c = crate::pose::body::body_clearance(self.design, b, p);
                    r.body_clearance = Some(c.distance);
                    r.body_clearance_cable = Some(c.cable + 1);
                }
                r
            }));
            if let Some(i) = buf.iter().position(|p| !p.is_finite()) {
                return Err(StreamError::NonFinite {
                    index: c * CHUNK + i,
                    position: buf[i].position,
                }
                .into());
            }
            each(c * CHUNK, &buf)?;
        }
        Ok(())
    }

    /// Write every pose to `w` in `format`.
    pub fn write(&self, w: &mut dyn Write, format: PoseFormat) -> Result<(), StreamError> {
        match format {
            PoseFormat::Json => self.write_json(w, true),
            PoseFormat::Compact => self.write_json(w, false),
            PoseFormat::Jsonl => self.write_jsonl(w),
            PoseFormat::Csv => self.write_csv(w),
        }
    }

    fn header(&self) -> Header<Units> {
        Header::of(self.design)
    }

    fn write_json(&self, w: &mut dyn Write, pretty: bool) -> Result<(), StreamError> {
        let doc = Document {
            header: self.header(),
            poses: Poses {
                job: *self,
                failed: RefCell::new(None),
            },
        };
        let written = if pretty {
            serde_json::to_writer_pretty(&mut *w, &doc)
        } else {
            serde_json::to_writer(&mut *w, &doc)
        };
        if let Some(e) = doc.poses.failed.into_inner() {
            return Err(e);
        }
        written.map_err(std::io::Error::from)?;
        w.write_all(b"\n")?;
        Ok(())
    }

    fn write_jsonl(&self, w: &mut dyn Write) -> Result<(), StreamError> {
        let head = JsonlHeader {
            header: self.header(),
            pose_count: self.points.len(),
        };
        serde_json::to_writer(&mut *w, &head).map_err(std::io::Error::from)?;
        w.write_all(b"\n")?;
        self.for_each_chunk(|_, poses| -> Result<(), StreamError> {
            for p in poses {
                serde_json::to_writer(&mut *w, p).map_err(std::io::Error::from)?;
                w.write_all(b"\n")?;
            }
            Ok(())
        })
    }

    fn write_csv(&self, w: &mut dyn Write) -> Result<(), StreamError> {
        w.write_all(csv_header(self.design.unit(), self.body.is_some()).as_bytes())?;
        let mut line = String::with_capacity(512);
        self.for_each_chunk(|_, poses| -> Result<(), StreamError> {
            for p in poses {
                line.clear();
                csv_row(&mut line, p);
                w.write_all(line.as_bytes())?;
            }
            Ok(())
        })
    }
}

/// The fields of [`super::AnalyseReport`], in its order, with the poses
/// computed while they are serialised.
#[derive(Serialize)]
struct Document<'a> {
    #[serde(flatten)]
    header: Header<Units>,
    poses: Poses<'a>,
}

#[derive(Serialize)]
struct JsonlHeader {
    #[serde(flatten)]
    header: Header<Units>,
    pose_count: usize,
}

/// The pose array, evaluated chunk by chunk as serde asks for it; a
/// non-finite entry stops the serialisation and is kept in `failed`.
struct Poses<'a> {
    job: AnalyseJob<'a>,
    failed: RefCell<Option<StreamError>>,
}

/// A serializer's error, or ours (kept aside, since serde's error type
/// cannot carry it).
enum Stop<E> {
    Ser(E),
    Ours(StreamError),
}

impl<E> From<StreamError> for Stop<E> {
    fn from(e: StreamError) -> Self {
        Stop::Ours(e)
    }
}

impl Serialize for Poses<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.job.points.len()))?;
        let done = self.job.for_each_chunk(|_, poses| {
            poses
                .iter()
                .try_for_each(|p| seq.serialize_element(p))
                .map_err(Stop::Ser)
        });
        match done {
            Ok(()) => seq.end(),
            Err(Stop::Ser(e)) => Err(e),
            Err(Stop::Ours(e)) => {
                let message = e.to_string();
                *self.failed.borrow_mut() = Some(e);
                Err(S::Error::custom(message))
            }
        }
    }
}

/// The CSV column names, units in the names (`_mm`, `_rad_per_mm`, `_N`).
pub fn csv_header(unit: Unit, body: bool) -> String {
    let u = unit.symbol();
    let mut cols: Vec<String> = ["x", "y", "z"].iter().map(|c| format!("{c}_{u}")).collect();
    cols.extend((1..=6).map(|i| format!("rho_{i}_{u}")));
    cols.extend(["sigma_p", "sigma_p_xy", "sigma_p_z"].map(String::from));
    cols.extend(["sigma_r", "sigma_r_xy", "sigma_r_z"].map(|c| format!("{c}_rad_per_{u}")));
    cols.push("spectral_p".into());
    cols.push(format!("spectral_r_rad_per_{u}"));
    cols.push("inf_p".into());
    cols.push(format!("inf_r_rad_per_{u}"));
    cols.extend(["sigma_p_common", "sigma_p_mismatch"].map(String::from));
    cols.extend(["sigma_r_common", "sigma_r_mismatch"].map(|c| format!("{c}_rad_per_{u}")));
    cols.push("det_m_sup".into());
    cols.push(format!("pi_a_{u}3"));
    cols.extend(["pi_a_ratio", "clearance"].map(String::from));
    cols.extend((1..=6).map(|i| format!("tau_{i}_N")));
    cols.extend(["tau_12_N", "tau_34_N", "tau_56_N"].map(String::from));
    cols.extend(["in_sew", "tension_margin_N", "wrench_feasible", "singularity"].map(String::from));
    cols.push(format!("min_cable_distance_{u}"));
    cols.push("closest_cables".into());
    if body {
        cols.push(format!("body_clearance_{u}"));
        cols.push("body_clearance_cable".into());
    }
    let mut s = cols.join(",");
    s.push('\n');
    s
}

/// One CSV row of a pose; nulls are empty fields.
fn csv_row(s: &mut String, p: &PoseReport) {
    use std::fmt::Write as _;
    let num = |s: &mut String, v: Option<f64>| {
        if let Some(v) = v {
            let _ = write!(s, "{}", crate::spec::fmt_num(v));
        }
        s.push(',');
    };
    for v in p.position.iter().chain(&p.lengths) {
        num(s, Some(*v));
    }
    for v in [
        p.sigma_p,
        p.sigma_p_xy,
        p.sigma_p_z,
        p.sigma_r,
        p.sigma_r_xy,
        p.sigma_r_z,
        p.spectral_p,
        p.spectral_r,
        p.inf_p,
        p.inf_r,
    ] {
        num(s, v);
    }
    let c = p.coupled.as_ref();
    for v in [
        c.map(|c| c.sigma_p_common),
        c.map(|c| c.sigma_p_mismatch),
        c.map(|c| c.sigma_r_common),
        c.map(|c| c.sigma_r_mismatch),
    ] {
        num(s, v);
    }
    for v in [p.det_m_sup, p.pi_a, p.pi_a_ratio, p.clearance] {
        num(s, Some(v));
    }
    for i in 0..6 {
        num(s, p.tensions.map(|t| t[i]));
    }
    for i in 0..3 {
        num(s, p.pair_tensions.map(|t| t[i]));
    }
    let _ = write!(s, "{},", p.in_sew);
    num(s, p.tension_margin);
    if let Some(f) = p.wrench_feasible {
        let _ = write!(s, "{f}");
    }
    s.push(',');
    s.push_str(match p.singularity {
        Some(Singularity::Actuation) => "actuation",
        Some(Singularity::Constraint) => "constraint",
        None => "",
    });
    s.push(',');
    num(s, Some(p.min_cable_distance));
    let _ = write!(s, "{}-{}", p.closest_cables[0], p.closest_cables[1]);
    if let (Some(d), Some(c)) = (p.body_clearance, p.body_clearance_cable) {
        s.push(',');
        num(s, Some(d));
        let _ = write!(s, "{c}");
    }
    s.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job_parts() -> (Design, Requirement, Vec<Vec3>) {
        let text = include_str!("../../designs/prototype-mm.json");
        let spec: crate::spec::DesignSpec = serde_json::from_str(text).unwrap();
        let design = Design::from_spec(&spec, "prototype-mm.json").unwrap();
        let req = spec.validate("prototype-mm.json").unwrap().requirement;
        // more than one chunk, with singular poses (on the exit points' plane)
        let points = (0..CHUNK + 37)
            .map(|i| {
                let t = i as f64 / (CHUNK + 36) as f64;
                Vec3::new(-900.0 + 1800.0 * t, 300.0 * (7.0 * t).sin(), -1500.0 + 1500.0 * t)
            })
            .collect();
        (design, req, points)
    }

    fn written(job: &AnalyseJob<'_>, f: PoseFormat) -> String {
        let mut out = Vec::new();
        job.write(&mut out, f).unwrap();
        String::from_utf8(out).unwrap()
    }

    /// The streamed JSON is the report built in memory, byte for byte, in
    /// both layouts; JSON Lines and CSV carry the same poses.
    #[test]
    fn streamed_formats_match_the_report_in_memory() {
        let (design, req, points) = job_parts();
        let job = AnalyseJob {
            body: None,
            design: &design,
            req: &req,
            points: &points,
        };
        let results: Vec<_> = points.iter().map(|p| crate::pose::evaluate(&design, p)).collect();
        let report = super::super::AnalyseReport::new(&design, &results, &req);
        assert!(report.poses.iter().any(|p| p.singularity.is_some()));
        assert_eq!(written(&job, PoseFormat::Json), super::super::to_json(&report));
        let compact = written(&job, PoseFormat::Compact);
        assert_eq!(compact, serde_json::to_string(&report).unwrap() + "\n");
        let lines = written(&job, PoseFormat::Jsonl);
        let mut lines = lines.lines();
        let head: serde_json::Value = serde_json::from_str(lines.next().unwrap()).unwrap();
        assert_eq!(head["pose_count"], points.len());
        assert_eq!(head["units"]["tension"], "N");
        let poses: Vec<serde_json::Value> = lines.map(|l| serde_json::from_str(l).unwrap()).collect();
        let full: serde_json::Value = serde_json::from_str(&compact).unwrap();
        assert_eq!(poses, full["poses"].as_array().unwrap().clone());
        let csv = written(&job, PoseFormat::Csv);
        let mut rows = csv.lines();
        let cols: Vec<&str> = rows.next().unwrap().split(',').collect();
        let rows: Vec<Vec<&str>> = rows.map(|r| r.split(',').collect()).collect();
        assert_eq!(rows.len(), points.len());
        for (row, pose) in rows.iter().zip(&report.poses) {
            assert_eq!(row.len(), cols.len());
            let field = |name: &str| row[cols.iter().position(|c| *c == name).unwrap()];
            let value = |name: &str| field(name).parse::<f64>().ok();
            assert_eq!(value("x_mm"), Some(pose.position[0]));
            assert_eq!(value("rho_6_mm"), Some(pose.lengths[5]));
            assert_eq!(value("sigma_p"), pose.sigma_p);
            assert_eq!(value("sigma_r_z_rad_per_mm"), pose.sigma_r_z);
            assert_eq!(value("spectral_r_rad_per_mm"), pose.spectral_r);
            assert_eq!(value("pi_a_mm3"), Some(pose.pi_a));
            assert_eq!(value("tau_4_N"), pose.tensions.map(|t| t[3]));
            assert_eq!(value("tau_56_N"), pose.pair_tensions.map(|t| t[2]));
            assert_eq!(value("tension_margin_N"), pose.tension_margin);
            assert_eq!(value("sigma_p_mismatch"), pose.coupled.map(|c| c.sigma_p_mismatch));
            assert_eq!(
                value("sigma_r_mismatch_rad_per_mm"),
                pose.coupled.map(|c| c.sigma_r_mismatch)
            );
            assert_eq!(field("in_sew"), pose.in_sew.to_string());
            let kind = serde_json::to_value(pose.singularity).unwrap();
            assert_eq!(field("singularity"), kind.as_str().unwrap_or(""));
        }
    }
}
