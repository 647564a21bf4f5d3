//! `cspr dkp`: the direct kinematics of one length set
//! ([`crate::pose::direct`]), reported with its status.

use std::path::PathBuf;

use clap::Args;

use super::{ensure_finite, file, load_design, CliError, Outputs, EXIT_NO_POSE};
use crate::pose::direct;
use crate::spec::{parse_point_arg, SpecError, COMMAND_LINE};

/// The arguments of `cspr dkp`.
#[derive(Debug, Args)]
pub(super) struct DkpArgs {
    /// Design spec (JSON).
    design: PathBuf,
    /// The six cable lengths l1,...,l6, design unit.
    #[arg(long, value_name = "L1,L2,L3,L4,L5,L6", allow_hyphen_values = true)]
    lengths: String,
    /// Start of the search x,y,z (default: the position whose purely
    /// translational lengths are closest to the given ones).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    guess: Option<String>,
    /// Write the report here (atomically) instead of stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

/// `cspr dkp`: the report on stdout or --out; exit [`EXIT_NO_POSE`] when no
/// pose was found.
pub(super) fn dkp(args: DkpArgs) -> Result<i32, CliError> {
    let outs: Vec<_> = args.out.as_deref().map(|p| file("--out", p)).into_iter().collect();
    let outputs = Outputs::plan(&[args.design.as_path()], &outs)?;
    let design = load_design(&args.design)?;
    let lengths = crate::spec::parse_numbers::<6>(&args.lengths, "--lengths", "l1,l2,l3,l4,l5,l6", "lengths")?;
    if let Some(i) = lengths.iter().position(|&l| l <= 0.0) {
        return Err(SpecError::invalid(
            COMMAND_LINE,
            "--lengths",
            format!(
                "'{}': l{} = {}: cable lengths must be > 0",
                args.lengths,
                i + 1,
                crate::spec::fmt_num(lengths[i])
            ),
        )
        .into());
    }
    let guess = match &args.guess {
        Some(g) => parse_point_arg(g, "--guess")?,
        None => direct::translational_guess(&design, &lengths),
    };
    let s = direct::solve(&design, &lengths, &guess, &direct::DkOptions::default());
    let report = crate::report::direct::DkReport::new(&design, lengths, guess, &s);
    ensure_finite(&report)?;
    outputs.finish_json(&report, args.out.as_deref())?;
    if s.converged() && !crate::pose::evaluate(&design, &s.position).in_sew {
        eprintln!(
            "warning: the pose found is outside the static equilibrium workspace: the robot cannot rest there \
             (a pose above the exit points is the mirror image of a hanging one); try --guess=x,y,z where the \
             platform hangs"
        );
    }
    if !s.converged() {
        eprintln!(
            "no pose found: {} after {} iteration{}, the lengths are matched only to {} {} (see status)",
            match s.status {
                direct::DkStatus::NoPose => "the search stalled at a least-squares minimum",
                _ => "the iteration cap was reached",
            },
            s.iterations,
            if s.iterations == 1 { "" } else { "s" },
            crate::spec::fmt_num(s.residual),
            design.unit()
        );
        return Ok(EXIT_NO_POSE);
    }
    Ok(0)
}
