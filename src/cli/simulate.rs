//! `cspr simulate`: the log of a rest-to-rest motion, without a robot (the
//! input of `cspr trajectory`).

use std::path::PathBuf;

use clap::Args;

use super::{file, load_design, CliError, Outputs};
use crate::defaults::{MAX_ERROR_BOUND, MAX_LOG_ROWS, MAX_SIMULATE_RATE};
use crate::design::{Design, Vec3};
use crate::pose::simulate::{self, Encoder, Motion, SimulateError};
use crate::spec::{fmt_num, parse_point_arg, SpecError, COMMAND_LINE};

#[derive(Debug, Args)]
pub(super) struct SimulateArgs {
    /// Design spec (JSON).
    design: PathBuf,
    /// Start point x,y,z, design unit (the platform rests there).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    from: String,
    /// Intermediate rest point x,y,z, design unit (repeatable, in order).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    via: Vec<String>,
    /// End point x,y,z, design unit.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    to: String,
    /// Duration of each rest-to-rest segment, s (minimum-jerk profile).
    #[arg(long, value_name = "S", default_value_t = crate::defaults::SIMULATE_SEGMENT_S, allow_hyphen_values = true)]
    duration: f64,
    /// Sample rate, Hz.
    #[arg(long, value_name = "HZ", default_value_t = crate::defaults::SIMULATE_RATE_HZ, allow_hyphen_values = true)]
    rate: f64,
    /// Standard deviation of the Gaussian encoder noise, design unit (>= 0).
    #[arg(long, value_name = "SIGMA", default_value_t = 0.0, allow_hyphen_values = true)]
    noise: f64,
    /// Constant encoder offset, design unit: one value for every cable or
    /// six, b1,...,b6.
    #[arg(long, value_name = "B|B1,...,B6", default_value = "0", allow_hyphen_values = true)]
    bias: String,
    /// Encoder resolution, design unit: readings are rounded to multiples of
    /// it (0: not rounded).
    #[arg(long, value_name = "Q", default_value_t = 0.0, allow_hyphen_values = true)]
    quantisation: f64,
    /// Seed of the noise.
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Write the log (CSV) here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE.csv")]
    out: Option<PathBuf>,
}

/// A usage error of `flag`.
fn bad(flag: &str, message: String) -> CliError {
    SpecError::invalid(COMMAND_LINE, flag, message).into()
}

/// The largest encoder error (noise, bias, resolution) taken: the bound of
/// `cspr errors --delta`.
fn check_encoder_value(v: f64, flag: &str, design: &Design, signed: bool) -> Result<f64, CliError> {
    let max = MAX_ERROR_BOUND * design.scale();
    let ok = v.is_finite() && (signed || v >= 0.0) && v.abs() <= max;
    if ok {
        return Ok(v);
    }
    Err(bad(
        flag,
        format!(
            "{}: expected {} at most {} {} ({MAX_ERROR_BOUND} of the design size)",
            fmt_num(v),
            if signed { "a magnitude" } else { "a value >= 0 and" },
            fmt_num(max),
            design.unit()
        ),
    ))
}

/// `--quantisation`: 0 (none) or at least MIN_ERROR_BOUND of the design
/// size (a finer step is below what the lengths resolve, and divides them
/// into infinities).
fn check_quantisation(q: f64, design: &Design) -> Result<f64, CliError> {
    let min = crate::defaults::MIN_ERROR_BOUND * design.scale();
    if q == 0.0 || q >= min {
        return Ok(q);
    }
    Err(bad(
        "--quantisation",
        format!(
            "{}: expected 0 (none) or a step of at least {} {} ({:e} of the design size: the lengths resolve no finer)",
            fmt_num(q),
            crate::plot::fmt_sig(min, 3),
            design.unit(),
            crate::defaults::MIN_ERROR_BOUND
        ),
    ))
}

/// `--bias`: one value for all six cables, or six.
fn parse_bias(text: &str, design: &Design) -> Result<[f64; 6], CliError> {
    let b = if text.contains(',') {
        crate::spec::parse_numbers::<6>(text, "--bias", "b1,b2,b3,b4,b5,b6", "biases")?
    } else {
        let v: f64 = text
            .trim()
            .parse()
            .map_err(|_| bad("--bias", format!("'{text}' is not a number (expected b or b1,...,b6)")))?;
        [v; 6]
    };
    for v in b {
        check_encoder_value(v, "--bias", design, true)?;
    }
    Ok(b)
}

pub(super) fn simulate(args: SimulateArgs) -> Result<(), CliError> {
    let outs: Vec<_> = args.out.as_deref().map(|p| file("--out", p)).into_iter().collect();
    let outputs = Outputs::plan(&[args.design.as_path()], &outs)?;
    let design = load_design(&args.design)?;
    // the waypoints with the flag and text they came from
    let mut points: Vec<(&str, &str, Vec3)> = vec![("--from", &args.from, parse_point_arg(&args.from, "--from")?)];
    for v in &args.via {
        points.push(("--via", v, parse_point_arg(v, "--via")?));
    }
    points.push(("--to", &args.to, parse_point_arg(&args.to, "--to")?));
    if !(args.duration.is_finite() && args.duration > 0.0) {
        return Err(bad(
            "--duration",
            format!("{}: expected a segment duration > 0 s", fmt_num(args.duration)),
        ));
    }
    if !(args.rate.is_finite() && args.rate > 0.0 && args.rate <= MAX_SIMULATE_RATE) {
        return Err(bad(
            "--rate",
            format!(
                "{}: expected a sample rate > 0 and at most {} Hz",
                fmt_num(args.rate),
                fmt_num(MAX_SIMULATE_RATE)
            ),
        ));
    }
    let motion = Motion {
        waypoints: points.iter().map(|p| p.2).collect(),
        segment_duration: args.duration,
        rate: args.rate,
    };
    let total = simulate::total_duration(&motion);
    let n = simulate::sample_count(total, args.rate);
    if n > MAX_LOG_ROWS {
        return Err(bad(
            "--rate",
            format!(
                "{} Hz over {} s ({} segment{} of {} s) is more than {MAX_LOG_ROWS} samples: lower --rate or \
                 --duration",
                fmt_num(args.rate),
                fmt_num(total),
                points.len() - 1,
                if points.len() == 2 { "" } else { "s" },
                fmt_num(args.duration)
            ),
        ));
    }
    let encoder = Encoder {
        noise: check_encoder_value(args.noise, "--noise", &design, false)?,
        bias: parse_bias(&args.bias, &design)?,
        quantisation: check_quantisation(
            check_encoder_value(args.quantisation, "--quantisation", &design, false)?,
            &design,
        )?,
        seed: args.seed,
    };
    let log = simulate::simulate(&design, &motion, &encoder).map_err(|e| match e {
        SimulateError::Waypoint { index, problem } => {
            let (flag, text, _) = points[index];
            bad(flag, format!("'{text}': {problem}"))
        }
        SimulateError::Path {
            segment,
            t,
            position,
            problem,
        } => {
            let (f0, t0, _) = points[segment];
            let (f1, t1, _) = points[segment + 1];
            bad(
                f1,
                format!(
                    "'{t1}': the straight segment from {f0} {t0} to {f1} {t1} passes through ({}, {}, {}) at t = {} \
                     s, where {problem}: add a --via point around it",
                    fmt_num(position.x),
                    fmt_num(position.y),
                    fmt_num(position.z),
                    fmt_num(t)
                ),
            )
        }
        e @ SimulateError::NonPositiveReading { .. } => bad("--bias", format!("'{}': {e}", args.bias)),
    })?;
    let unit = design.unit();
    let route: Vec<String> = points
        .iter()
        .map(|(_, _, p)| format!("({}, {}, {})", fmt_num(p.x), fmt_num(p.y), fmt_num(p.z)))
        .collect();
    let comments = vec![
        // the name as a JSON string: a comma or a newline in it stays inside
        format!(
            "cspr simulate: design {}, lengths in {unit}, time in s",
            serde_json::to_string(design.name()).expect("a string serialises")
        ),
        format!(
            "rest-to-rest through {} ({} s per segment, minimum-jerk profile), {} Hz, {} samples",
            route.join(" -> "),
            fmt_num(args.duration),
            fmt_num(args.rate),
            log.rows.len()
        ),
        format!(
            "encoder: noise sigma {} {unit}, bias [{}] {unit}, quantisation {} {unit}, seed {}",
            fmt_num(encoder.noise),
            encoder.bias.map(fmt_num).join(", "),
            fmt_num(encoder.quantisation),
            encoder.seed
        ),
    ];
    let text = crate::pose::trajectory::write_log(&log, unit, &comments);
    outputs.finish(&text, args.out.as_deref())
}
