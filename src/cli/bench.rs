//! `cspr bench`: the speed of the per-pose kernels ([`crate::bench`]).

use clap::Args;

use super::{spinner, CliError, Outputs};
use crate::defaults::MAX_BENCH_POSES;
use crate::spec::{SpecError, COMMAND_LINE};

/// The arguments of `cspr bench`.
#[derive(Debug, Args)]
pub(super) struct BenchArgs {
    /// Poses per timed batch.
    #[arg(long, default_value_t = 1_000_000)]
    pub(super) poses: usize,
}

/// `cspr bench`: the kernels' figures as a JSON report on stdout.
pub(super) fn bench(args: BenchArgs) -> Result<(), CliError> {
    if !(1..=MAX_BENCH_POSES).contains(&args.poses) {
        return Err(SpecError::invalid(
            COMMAND_LINE,
            "--poses",
            format!("{}: expected 1 to {MAX_BENCH_POSES} poses", args.poses),
        )
        .into());
    }
    let bar = spinner();
    let report = crate::bench::run(args.poses, &|what| {
        if let Some(b) = &bar {
            b.set_message(format!("measuring: {what}"));
        }
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Outputs::plan(&[], &[])?.finish_json(&report, None)
}
