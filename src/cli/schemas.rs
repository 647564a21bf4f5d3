//! `cspr schemas`: the JSON Schemas of the specs and reports
//! ([`crate::schemas`]) into a folder.

use std::path::PathBuf;

use clap::Args;

use super::{CliError, Outputs};

/// The arguments of `cspr schemas`.
#[derive(Debug, Args)]
pub(super) struct SchemasArgs {
    /// Folder to write the *.schema.json files into (made when missing).
    #[arg(long, value_name = "DIR")]
    pub(super) out_dir: PathBuf,
}

/// `cspr schemas`: every schema written into a new or empty folder, atomically.
pub(super) fn schemas(args: SchemasArgs) -> Result<(), CliError> {
    let all = crate::schemas::all();
    let names: Vec<&str> = all.iter().map(|(n, _)| *n).collect();
    let target = crate::io::Output {
        flag: "--out-dir",
        path: &args.out_dir,
        target: crate::io::Target::Folder(&names),
    };
    let mut outputs = Outputs::plan(&[], &[target])?;
    for (name, text) in &all {
        outputs
            .staging
            .put_in_new_folder(&args.out_dir.join(name), text.as_bytes())?;
    }
    outputs.finish("", None)
}
