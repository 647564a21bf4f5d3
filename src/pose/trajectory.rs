//! Trajectory validation (the paper's Sec. IV and Fig. 6): a log of the
//! commanded cable lengths and the measured ones (encoder readings) over
//! time; at every row the direct kinematics of both gives the commanded and
//! the real pose, whose distance |dp|_2 and relative rotation angle are
//! compared with the first-order bounds sigma_p |d rho|_inf and
//! sigma_r |d rho|_inf at the commanded position.
//!
//! # The log (CSV)
//!
//! One header row naming the 13 columns, then one row per sample:
//!
//! ```text
//! # comment lines start with '#'; blank lines are skipped
//! t_s,commanded_1_mm,...,commanded_6_mm,measured_1_mm,...,measured_6_mm
//! 0,1655.2,1655.2,1668.1,1668.1,1712.9,1712.9,1655.21,1655.19,...
//! ```
//!
//! `t_s` is the time in seconds (finite, strictly increasing); the length
//! columns carry the design's unit in their names (`_mm` or `_m`), so a log
//! in another unit than the design is refused, not misread. The columns may
//! come in any order; each must appear once and no other may. Fields are
//! separated by commas, spaces around them are ignored, and every length
//! must be finite and > 0. Errors name the line (1-based, comment and blank
//! lines counted) and the column (1-based field number and its header name).

use nalgebra::Rotation3;
use rayon::prelude::*;

use crate::design::Design;
use crate::pose::direct::{self, DkOptions, DkSolution};
use crate::pose::Singularity;
use crate::spec::{fmt_num, Unit};

/// Number of columns of a log: time, six commanded and six measured lengths.
pub const LOG_COLUMNS: usize = 13;

/// The time column's name.
pub const TIME_COLUMN: &str = "t_s";

/// One sample of a log.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogRow {
    /// time, s
    pub t: f64,
    /// the commanded lengths rho_1..rho_6, design unit
    pub commanded: [f64; 6],
    /// the measured lengths (encoder readings), design unit
    pub measured: [f64; 6],
}

impl LogRow {
    /// d rho = measured - commanded, design unit.
    pub fn d_rho(&self) -> [f64; 6] {
        std::array::from_fn(|i| self.measured[i] - self.commanded[i])
    }
}

/// A trajectory log: rows in time order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Log {
    /// the samples
    pub rows: Vec<LogRow>,
}

/// The place of a malformed field: its 1-based number in the row and the
/// header's name for it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Column {
    /// field number, 1-based
    pub number: usize,
    /// the column's name in the header (or what it is, beyond the header)
    pub name: String,
}

/// Why a log was refused: the line (1-based, counting comment and blank
/// lines), the column where one is to blame, and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("line {line}{}: {problem}", column.as_ref().map(|c| format!(", column {} ({})", c.number, c.name)).unwrap_or_default())]
pub struct LogError {
    /// line number, 1-based
    pub line: usize,
    /// the field, if one is to blame
    pub column: Option<Column>,
    /// what is wrong and what was expected
    pub problem: String,
}

/// The 13 column names of a log in `unit`, in the order `cspr simulate`
/// writes them: `t_s`, `commanded_1_U`..`commanded_6_U`,
/// `measured_1_U`..`measured_6_U`.
pub fn column_names(unit: Unit) -> [String; LOG_COLUMNS] {
    std::array::from_fn(|k| match k {
        0 => TIME_COLUMN.to_string(),
        1..=6 => format!("commanded_{k}_{unit}"),
        _ => format!("measured_{}_{unit}", k - 6),
    })
}

/// What a header name means: the column slot (0 time, 1..=6 commanded,
/// 7..=12 measured) and the unit its name carries.
fn header_slot(name: &str) -> Option<(usize, Option<Unit>)> {
    if name == TIME_COLUMN {
        return Some((0, None));
    }
    let (kind, rest) = if let Some(r) = name.strip_prefix("commanded_") {
        (0, r)
    } else if let Some(r) = name.strip_prefix("measured_") {
        (6, r)
    } else {
        return None;
    };
    let (index, unit) = rest.split_once('_')?;
    let i: usize = index.parse().ok().filter(|i| (1..=6).contains(i))?;
    let unit = [Unit::M, Unit::Mm].into_iter().find(|u| u.symbol() == unit)?;
    Some((kind + i, Some(unit)))
}

/// Split a line into at most `LOG_COLUMNS + 1` trimmed fields (no
/// allocation); returns the fields and how many there are in all.
fn fields(line: &str) -> ([&str; LOG_COLUMNS + 1], usize) {
    let mut out = [""; LOG_COLUMNS + 1];
    let mut n = 0;
    // empty fields after the last column (a spreadsheet's trailing commas)
    // do not count
    let mut last_filled = 0;
    for f in line.split(',') {
        // a spreadsheet may quote every field
        let f = f.trim();
        let f = f
            .strip_prefix('"')
            .and_then(|g| g.strip_suffix('"'))
            .unwrap_or(f)
            .trim();
        if n < out.len() {
            out[n] = f;
        }
        n += 1;
        if !f.is_empty() {
            last_filled = n;
        }
    }
    (out, n.min(LOG_COLUMNS).max(last_filled))
}

/// Parse a log whose lengths are in `unit` (see the module documentation
/// for the format). At most [`crate::defaults::MAX_LOG_ROWS`] data rows.
pub fn parse_log(text: &str, unit: Unit) -> Result<Log, LogError> {
    let names = column_names(unit);
    let expected = names.join(",");
    let err = |line: usize, column: Option<Column>, problem: String| LogError { line, column, problem };
    let col = |number: usize, name: &str| {
        Some(Column {
            number,
            name: name.to_string(),
        })
    };
    // slot_of[field] = column slot, from the header
    let mut slot_of: Option<[usize; LOG_COLUMNS]> = None;
    let mut header_names: [&str; LOG_COLUMNS] = [""; LOG_COLUMNS];
    let mut rows: Vec<LogRow> = Vec::new();
    let mut last_line = 0;
    let mut previous: Option<(f64, usize)> = None;
    // a spreadsheet's "CSV UTF-8" starts with a byte-order mark
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        last_line = line;
        let s = raw.trim();
        if s.is_empty() || s.starts_with('#') {
            continue;
        }
        let (f, n) = fields(s);
        let Some(slots) = slot_of else {
            // the header
            if f[0].parse::<f64>().is_ok() {
                return Err(err(
                    line,
                    None,
                    format!("expected the header row {expected}, found a row of numbers"),
                ));
            }
            if n == 1 {
                if let Some(sep) = [';', '\t'].into_iter().find(|c| s.contains(*c)) {
                    return Err(err(
                        line,
                        None,
                        format!(
                            "the fields are separated by {}: expected commas, the header {expected} (export the \
                             spreadsheet as comma-separated CSV)",
                            if sep == ';' { "semicolons" } else { "tabs" }
                        ),
                    ));
                }
            }
            let mut slots = [usize::MAX; LOG_COLUMNS];
            let mut seen: [Option<usize>; LOG_COLUMNS] = [None; LOG_COLUMNS];
            for (j, name) in f.iter().take(n.min(LOG_COLUMNS + 1)).enumerate() {
                let number = j + 1;
                if j >= LOG_COLUMNS {
                    return Err(err(
                        line,
                        col(number, name),
                        format!("more than {LOG_COLUMNS} columns: expected {expected}"),
                    ));
                }
                let Some((slot, u)) = header_slot(name) else {
                    return Err(err(
                        line,
                        col(number, name),
                        format!("unknown column '{name}': expected the columns {expected} (in any order)"),
                    ));
                };
                if let Some(u) = u.filter(|&u| u != unit) {
                    return Err(err(
                        line,
                        col(number, name),
                        format!(
                            "the log's lengths are in {u}, the design's in {unit}: write the log in {unit} \
                             (column {})",
                            names[slot]
                        ),
                    ));
                }
                if let Some(before) = seen[slot] {
                    return Err(err(
                        line,
                        col(number, name),
                        format!("column '{name}' appears twice (also column {})", before + 1),
                    ));
                }
                seen[slot] = Some(j);
                slots[j] = slot;
                header_names[j] = name;
            }
            let missing: Vec<&str> = (0..LOG_COLUMNS)
                .filter(|&s| seen[s].is_none())
                .map(|s| names[s].as_str())
                .collect();
            if !missing.is_empty() {
                return Err(err(
                    line,
                    None,
                    format!(
                        "the header lacks the column{} {}: expected {expected}",
                        if missing.len() == 1 { "" } else { "s" },
                        missing.join(", ")
                    ),
                ));
            }
            slot_of = Some(slots);
            continue;
        };
        if n != LOG_COLUMNS {
            let (number, name) = if n < LOG_COLUMNS {
                (n + 1, header_names[n])
            } else {
                (LOG_COLUMNS + 1, "beyond the header")
            };
            return Err(err(
                line,
                col(number, name),
                format!("found {n} fields, expected {LOG_COLUMNS} (one per header column)"),
            ));
        }
        if rows.len() == crate::defaults::MAX_LOG_ROWS {
            return Err(err(
                line,
                None,
                format!("more than {} data rows: split the log", crate::defaults::MAX_LOG_ROWS),
            ));
        }
        let mut v = [0.0; LOG_COLUMNS];
        for j in 0..LOG_COLUMNS {
            let text = f[j];
            let here = || col(j + 1, header_names[j]);
            let slot = slots[j];
            if text.is_empty() {
                return Err(err(line, here(), "empty field: expected a number".into()));
            }
            let first_row = rows.is_empty();
            let x: f64 = text.parse().map_err(|_| {
                let hint = if first_row {
                    " (a units row under the header? start it with # to make it a comment)"
                } else {
                    ""
                };
                err(line, here(), format!("'{text}' is not a number{hint}"))
            })?;
            if !x.is_finite() {
                return Err(err(line, here(), format!("'{text}' is not a finite number")));
            }
            if slot == 0 {
                if let Some((t0, l0)) = previous {
                    if x <= t0 {
                        return Err(err(
                            line,
                            here(),
                            format!(
                                "time {} s is not after the previous row's {} s (line {l0}): times must increase",
                                fmt_num(x),
                                fmt_num(t0)
                            ),
                        ));
                    }
                }
                previous = Some((x, line));
            } else if x <= 0.0 {
                return Err(err(
                    line,
                    here(),
                    format!("cable length {} {unit} is not > 0", fmt_num(x)),
                ));
            } else if x > crate::defaults::MAX_COORDINATE {
                return Err(err(
                    line,
                    here(),
                    format!(
                        "cable length {} {unit} is out of range (at most {:e})",
                        fmt_num(x),
                        crate::defaults::MAX_COORDINATE
                    ),
                ));
            }
            v[slot] = x;
        }
        rows.push(LogRow {
            t: v[0],
            commanded: std::array::from_fn(|i| v[1 + i]),
            measured: std::array::from_fn(|i| v[7 + i]),
        });
    }
    if slot_of.is_none() {
        return Err(err(
            last_line.max(1),
            None,
            format!("no header row (the log is empty): expected {expected}"),
        ));
    }
    if rows.is_empty() {
        return Err(err(
            last_line,
            None,
            "no data rows after the header: the log is empty".into(),
        ));
    }
    Ok(Log { rows })
}

/// The log as CSV text: `comments` as `# ` lines, the header of
/// [`column_names`], one row per sample (numbers as the shortest decimal
/// that reads back as the same value). [`parse_log`] reads it back exactly.
pub fn write_log(log: &Log, unit: Unit, comments: &[String]) -> String {
    let mut s = String::with_capacity(64 * (comments.len() + 1) + 230 * log.rows.len());
    for c in comments {
        for l in c.lines() {
            s.push_str("# ");
            s.push_str(l);
            s.push('\n');
        }
    }
    s.push_str(&column_names(unit).join(","));
    s.push('\n');
    for r in &log.rows {
        s.push_str(&fmt_num(r.t));
        for x in r.commanded.iter().chain(&r.measured) {
            s.push(',');
            s.push_str(&fmt_num(*x));
        }
        s.push('\n');
    }
    s
}

/// How a row's analysis ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "kebab-case")]
pub enum RowStatus {
    /// both poses found, the commanded one regular: errors, bounds, ratios
    Ok,
    /// both poses found, but the commanded pose is singular: errors without
    /// bounds (sigma_p or sigma_r is infinite)
    Singular,
    /// the direct kinematics of the commanded lengths did not converge
    CommandedUnconverged,
    /// the direct kinematics of the measured lengths did not converge
    MeasuredUnconverged,
}

/// The analysis of one row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowAnalysis {
    /// time, s
    pub t: f64,
    /// how it ended
    pub status: RowStatus,
    /// the commanded pose (direct kinematics of the commanded lengths,
    /// started at their translational guess)
    pub commanded: DkSolution,
    /// the measured pose (direct kinematics of the measured lengths,
    /// started at the commanded position)
    pub measured: DkSolution,
    /// |d rho|_inf = max_i |measured_i - commanded_i|, design unit
    pub d_rho_inf: f64,
    /// |p_m - p_c|_2, design unit (None unless both poses were found)
    pub position_error: Option<f64>,
    /// angle of R_m R_c^T, rad (None unless both poses were found)
    pub rotation_angle: Option<f64>,
    /// sigma_p at the commanded position (None when infinite or unknown)
    pub sigma_p: Option<f64>,
    /// sigma_r at the commanded position, rad per unit (None when infinite
    /// or unknown)
    pub sigma_r: Option<f64>,
    /// the singularity of the commanded (translational) pose, if any
    pub singularity: Option<Singularity>,
    /// d rho is below the solver's resolution (DK tolerance times the
    /// design size): ratios are not defined
    pub below_resolution: bool,
}

impl RowAnalysis {
    /// sigma_p |d rho|_inf, design unit.
    pub fn position_bound(&self) -> Option<f64> {
        self.sigma_p.map(|s| s * self.d_rho_inf)
    }

    /// sigma_r |d rho|_inf, rad.
    pub fn rotation_bound(&self) -> Option<f64> {
        self.sigma_r.map(|s| s * self.d_rho_inf)
    }

    /// |dp|_2 / (sigma_p |d rho|_inf): None without a bound or when d rho is
    /// below the solver's resolution.
    pub fn position_ratio(&self) -> Option<f64> {
        ratio(self.position_error, self.position_bound(), self.below_resolution)
    }

    /// rotation angle / (sigma_r |d rho|_inf), likewise.
    pub fn rotation_ratio(&self) -> Option<f64> {
        ratio(self.rotation_angle, self.rotation_bound(), self.below_resolution)
    }
}

fn ratio(value: Option<f64>, bound: Option<f64>, below_resolution: bool) -> Option<f64> {
    match (value, bound) {
        (Some(v), Some(b)) if !below_resolution && b > 0.0 => Some(v / b),
        _ => None,
    }
}

/// A value and the time of the row it came from.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AtTime {
    /// the value
    pub value: f64,
    /// time of its row, s
    pub t: f64,
}

/// The worst of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySummary {
    /// rows of the log
    pub rows: usize,
    /// rows with status "ok"
    pub ok: usize,
    /// rows whose commanded pose is singular (errors without bounds)
    pub singular: usize,
    /// rows whose direct kinematics (commanded or measured) did not converge
    pub unconverged: usize,
    /// max |d rho|_inf over the rows, design unit
    pub max_length_error: Option<AtTime>,
    /// max |dp|_2, design unit
    pub max_position_error: Option<AtTime>,
    /// max rotation angle, rad
    pub max_rotation_angle: Option<AtTime>,
    /// max |dp|_2 / (sigma_p |d rho|_inf)
    pub max_position_ratio: Option<AtTime>,
    /// max angle / (sigma_r |d rho|_inf)
    pub max_rotation_ratio: Option<AtTime>,
    /// rows whose position error exceeds its first-order bound (ratio > 1;
    /// by a second-order amount C |d rho| / size at most, see
    /// docs/paper-notes.md)
    pub rows_over_position_bound: usize,
    /// rows whose rotation angle exceeds its first-order bound
    pub rows_over_rotation_bound: usize,
}

/// The analysis of a whole log.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryAnalysis {
    /// one per log row, in order
    pub rows: Vec<RowAnalysis>,
    /// the worst values
    pub summary: TrajectorySummary,
}

/// Analyse one row: both direct kinematics, the errors, the indices at the
/// commanded position. Fixed-size throughout (no allocation).
pub fn analyse_row(design: &Design, row: &LogRow, opts: &DkOptions) -> RowAnalysis {
    let c = direct::solve(
        design,
        &row.commanded,
        &direct::translational_guess(design, &row.commanded),
        opts,
    );
    // warm start: the real pose is near the commanded one
    let start = if c.converged() {
        c.position
    } else {
        direct::translational_guess(design, &row.measured)
    };
    let m = direct::solve(design, &row.measured, &start, opts);
    let d_rho_inf = row.d_rho().iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let both = c.converged() && m.converged();
    let (position_error, rotation_angle) = if both {
        let relative: Rotation3<f64> = m.rotation * c.rotation.inverse();
        (
            Some((m.position - c.position).norm()),
            Some(direct::rotation_vector(&relative).norm()),
        )
    } else {
        (None, None)
    };
    let (mut sigma_p, mut sigma_r, mut singularity) = (None, None, None);
    if c.converged() {
        let at = crate::pose::evaluate(design, &c.position);
        singularity = at.singularity();
        if singularity.is_none() {
            sigma_p = at.position_indices.map(|x| x.sigma);
            sigma_r = at.rotation_indices.map(|x| x.sigma);
        }
    }
    let status = if !c.converged() {
        RowStatus::CommandedUnconverged
    } else if !m.converged() {
        RowStatus::MeasuredUnconverged
    } else if singularity.is_some() || sigma_p.is_none() || sigma_r.is_none() {
        RowStatus::Singular
    } else {
        RowStatus::Ok
    };
    RowAnalysis {
        t: row.t,
        status,
        commanded: c,
        measured: m,
        d_rho_inf,
        position_error,
        rotation_angle,
        sigma_p,
        sigma_r,
        singularity,
        below_resolution: d_rho_inf <= opts.tolerance * design.scale(),
    }
}

/// Analyse every row of `log` (in parallel; the result does not depend on
/// the number of threads) and summarise.
pub fn analyse_trajectory(design: &Design, log: &Log, opts: &DkOptions) -> TrajectoryAnalysis {
    let rows: Vec<RowAnalysis> = log.rows.par_iter().map(|r| analyse_row(design, r, opts)).collect();
    let summary = summarise(&rows);
    TrajectoryAnalysis { rows, summary }
}

/// The summary of analysed rows (the first row attaining a maximum wins).
pub fn summarise(rows: &[RowAnalysis]) -> TrajectorySummary {
    let max_of = |f: &dyn Fn(&RowAnalysis) -> Option<f64>| -> Option<AtTime> {
        rows.iter().fold(None, |best: Option<AtTime>, r| match f(r) {
            Some(v) if best.is_none_or(|b| v > b.value) => Some(AtTime { value: v, t: r.t }),
            _ => best,
        })
    };
    let count = |s: RowStatus| rows.iter().filter(|r| r.status == s).count();
    TrajectorySummary {
        rows: rows.len(),
        ok: count(RowStatus::Ok),
        singular: count(RowStatus::Singular),
        unconverged: count(RowStatus::CommandedUnconverged) + count(RowStatus::MeasuredUnconverged),
        max_length_error: max_of(&|r| Some(r.d_rho_inf)),
        max_position_error: max_of(&|r| r.position_error),
        max_rotation_angle: max_of(&|r| r.rotation_angle),
        max_position_ratio: max_of(&|r| r.position_ratio()),
        max_rotation_ratio: max_of(&|r| r.rotation_ratio()),
        rows_over_position_bound: rows
            .iter()
            .filter(|r| r.position_ratio().is_some_and(|x| x > 1.0))
            .count(),
        rows_over_rotation_bound: rows
            .iter()
            .filter(|r| r.rotation_ratio().is_some_and(|x| x > 1.0))
            .count(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::Vec3;

    fn header(unit: Unit) -> String {
        column_names(unit).join(",")
    }

    fn row(t: f64, l: f64) -> String {
        let mut s = fmt_num(t);
        for _ in 0..12 {
            s.push_str(&format!(",{l}"));
        }
        s
    }

    #[test]
    fn a_written_log_reads_back_exactly() {
        let log = Log {
            rows: (0..5)
                .map(|k| LogRow {
                    t: 0.1 * k as f64,
                    commanded: std::array::from_fn(|i| 1.0 + 0.1 * i as f64 + 1e-7 * k as f64),
                    measured: std::array::from_fn(|i| 1.0 / 3.0 + i as f64 * std::f64::consts::PI),
                })
                .collect(),
        };
        let text = write_log(&log, Unit::M, &["made by a test".into(), "two\nlines".into()]);
        assert!(text.starts_with("# made by a test\n# two\n# lines\nt_s,commanded_1_m,"));
        assert_eq!(parse_log(&text, Unit::M).unwrap(), log);
    }

    #[test]
    fn columns_in_any_order_with_comments_and_crlf() {
        let mut names = column_names(Unit::Mm).to_vec();
        names.reverse();
        let values: Vec<String> = (0..13).map(|k| format!("{}", 100 + k)).collect();
        let text = format!("# c\r\n\r\n{}\r\n  {} \r\n", names.join(" , "), values.join(","));
        let log = parse_log(&text, Unit::Mm).unwrap();
        // reversed: the last field is t_s, the first is measured_6
        assert_eq!(log.rows[0].t, 112.0);
        assert_eq!(log.rows[0].measured[5], 100.0);
        assert_eq!(log.rows[0].commanded[0], 111.0);
    }

    #[test]
    fn malformed_logs_name_line_and_column() {
        let h = header(Unit::Mm);
        let cases: Vec<(String, &str)> = vec![
            (String::new(), "line 1: no header row"),
            ("# only a comment\n".into(), "line 1: no header row"),
            (format!("{h}\n"), "line 1: no data rows"),
            (format!("{}\n", row(0.0, 1.0)), "line 1: expected the header row"),
            (
                format!("# c\n{}\n", h.replace("measured_3_mm", "measured_3_m")),
                "line 2, column 10 (measured_3_m): the log's lengths are in m, the design's in mm",
            ),
            (
                format!("{}\n", h.replace("commanded_2_mm", "cmd_2")),
                "line 1, column 3 (cmd_2): unknown column",
            ),
            (
                format!("{}\n", h.replace("commanded_2_mm", "commanded_1_mm")),
                "line 1, column 3 (commanded_1_mm): column 'commanded_1_mm' appears twice (also column 2)",
            ),
            (
                format!("{}\n", h.replace(",measured_6_mm", "")),
                "line 1: the header lacks the column measured_6_mm",
            ),
            (
                format!("{h},extra\n"),
                "line 1, column 14 (extra): more than 13 columns",
            ),
            (
                format!(
                    "# a\n\n{h}\n{}\n# b\n{}\n",
                    row(0.0, 1.0),
                    row(1.0, 1.0).replacen(",1", ",x", 1)
                ),
                "line 6, column 2 (commanded_1_mm): 'x' is not a number",
            ),
            (
                format!("{h}\n{}\n", row(0.0, 1.0).replacen(",1", ",NaN", 1)),
                "line 2, column 2 (commanded_1_mm): 'NaN' is not a finite number",
            ),
            (
                format!("{h}\n{}\n", row(0.0, 1.0).replacen(",1", ",", 1)),
                "line 2, column 2 (commanded_1_mm): empty field",
            ),
            (
                format!("{h}\n{}\n", row(0.0, 0.0)),
                "line 2, column 2 (commanded_1_mm): cable length 0 mm is not > 0",
            ),
            (
                format!("{h}\n{}\n", row(0.0, -2.0)),
                "line 2, column 2 (commanded_1_mm): cable length -2 mm is not > 0",
            ),
            (
                format!("{h}\n{}\n{}\n", row(1.0, 1.0), row(1.0, 1.0)),
                "line 3, column 1 (t_s): time 1 s is not after the previous row's 1 s (line 2)",
            ),
            (
                format!("{h}\n{}\n", row(0.0, 1.0).rsplit_once(',').unwrap().0),
                "line 2, column 13 (measured_6_mm): found 12 fields, expected 13",
            ),
            (
                format!("{h}\n{},1\n", row(0.0, 1.0)),
                "line 2, column 14 (beyond the header): found 14 fields",
            ),
            (
                format!("{h}\n{}\n", row(f64::INFINITY, 1.0)),
                "line 2, column 1 (t_s): 'inf' is not a finite number",
            ),
        ];
        for (text, needle) in cases {
            let e = parse_log(&text, Unit::Mm).unwrap_err().to_string();
            assert!(e.starts_with(needle), "{text:?}:\n  got  {e}\n  want {needle}");
        }
    }

    /// Lengths of known poses: the commanded pose is found, the measured one
    /// (lengths of a nearby rotated pose) too, with the errors of the two
    /// known poses.
    #[test]
    fn a_row_gives_the_errors_of_known_poses() {
        let d = crate::fixtures::reference_design(Vec3::new(0.013, -0.021, 0.008));
        let p = Vec3::new(0.1, -0.05, -0.8);
        let (dp, phi) = (Vec3::new(1e-4, -2e-4, 3e-5), Vec3::new(2e-4, 1e-4, -3e-4));
        let row = LogRow {
            t: 0.0,
            commanded: direct::lengths(&d, &p, &Rotation3::identity()),
            measured: direct::lengths(&d, &(p + dp), &Rotation3::new(phi)),
        };
        let r = analyse_row(&d, &row, &DkOptions::default());
        assert_eq!(r.status, RowStatus::Ok);
        assert!((r.position_error.unwrap() - dp.norm()).abs() <= 1e-12 * d.scale());
        assert!((r.rotation_angle.unwrap() - phi.norm()).abs() <= 1e-12);
        assert!(r.position_ratio().unwrap() > 0.0 && r.rotation_ratio().unwrap() > 0.0);
        let s = summarise(&[r]);
        assert_eq!((s.rows, s.ok, s.singular, s.unconverged), (1, 1, 0, 0));
        // the same lengths: no error, no ratio
        let same = LogRow {
            measured: row.commanded,
            ..row
        };
        let r = analyse_row(&d, &same, &DkOptions::default());
        assert!(r.position_error.unwrap() <= 1e-14 * d.scale() && r.rotation_angle.unwrap() <= 1e-14);
        assert_eq!((r.position_ratio(), r.rotation_ratio()), (None, None));
    }

    #[test]
    fn rows_without_poses_are_counted_not_reported_as_numbers() {
        let d = crate::fixtures::reference_design(Vec3::zeros());
        let ok = direct::lengths(&d, &Vec3::new(0.0, 0.0, -0.8), &Rotation3::identity());
        let mut impossible = ok;
        impossible[5] += 1.0; // a pair's cables 1 m apart: no pose
        let rows = [
            LogRow {
                t: 0.0,
                commanded: impossible,
                measured: ok,
            },
            LogRow {
                t: 1.0,
                commanded: ok,
                measured: impossible,
            },
        ];
        let a = analyse_trajectory(&d, &Log { rows: rows.to_vec() }, &DkOptions::default());
        assert_eq!(a.rows[0].status, RowStatus::CommandedUnconverged);
        assert_eq!(a.rows[1].status, RowStatus::MeasuredUnconverged);
        assert!(a
            .rows
            .iter()
            .all(|r| r.position_error.is_none() && r.position_ratio().is_none()));
        assert_eq!((a.summary.unconverged, a.summary.ok), (2, 0));
        assert_eq!(a.summary.max_position_error, None);
    }
}
