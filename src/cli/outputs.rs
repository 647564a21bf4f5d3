//! The outputs of a command: every file checked before the work, staged
//! while it runs, written together at the end ([`crate::io`]).

use std::path::{Path, PathBuf};

use super::CliError;

/// The outputs of a command: staged while it runs, written together at the
/// end; the JSON report to its `--out` file, or to stdout after the files.
pub(super) struct Outputs {
    pub(super) staging: crate::io::Staging,
}

impl Outputs {
    /// Check every output before the work (see [`crate::io::plan`]).
    pub(super) fn plan(inputs: &[&Path], outputs: &[crate::io::Output<'_>]) -> Result<Self, CliError> {
        crate::io::plan(inputs, outputs)?;
        Ok(Outputs {
            staging: crate::io::Staging::new(),
        })
    }

    /// Stage rendered files (a folder output's files: the folder may be new).
    pub(super) fn put_files(&mut self, files: &crate::figures::Rendered) -> Result<(), CliError> {
        for (path, bytes) in files {
            self.staging.put_in_new_folder(path, bytes)?;
        }
        Ok(())
    }

    /// [`Outputs::finish`] for a JSON report: serialised straight into the
    /// staged file (or stdout) instead of into a string first, so that a
    /// large report (10^6 trajectory rows, a 2000 x 2000 map) is never held
    /// twice in memory.
    pub(super) fn finish_json<T: serde::Serialize>(mut self, report: &T, out: Option<&Path>) -> Result<(), CliError> {
        use std::io::Write;
        if let Some(path) = out {
            self.staging.put_streamed(path, |w| {
                crate::report::write_json(w, report).map_err(|e| crate::io::WriteError::new(path, e))
            })?;
            self.staging.commit()?;
            return Ok(());
        }
        self.staging.commit()?;
        let mut stdout = std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock());
        match crate::report::write_json(&mut stdout, report).and_then(|_| stdout.flush()) {
            // the reader stopped reading (`| head`): not an error
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
            r => r.map_err(|e| CliError::Other(format!("stdout: {e}"))),
        }
    }

    /// Stage `text` for `out`, commit everything, then print `text` to
    /// stdout when there is no `out`.
    pub(super) fn finish(mut self, text: &str, out: Option<&Path>) -> Result<(), CliError> {
        if let Some(path) = out {
            self.staging.put(path, text.as_bytes())?;
        }
        self.staging.commit()?;
        match out {
            Some(_) => Ok(()),
            None => {
                use std::io::Write;
                let mut stdout = std::io::stdout().lock();
                match stdout.write_all(text.as_bytes()).and_then(|_| stdout.flush()) {
                    // the reader stopped reading (`| head`): not an error
                    Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
                    r => r.map_err(|e| CliError::Other(format!("stdout: {e}"))),
                }
            }
        }
    }
}

/// A file output.
pub(super) fn file<'a>(flag: &'a str, path: &'a Path) -> crate::io::Output<'a> {
    crate::io::Output {
        flag,
        path,
        target: crate::io::Target::File,
    }
}

/// The file outputs among optional (flag, path) pairs.
pub(super) fn optional_files<'a>(flags: &[(&'a str, &'a Option<PathBuf>)]) -> Vec<crate::io::Output<'a>> {
    flags
        .iter()
        .filter_map(|&(f, p)| p.as_deref().map(|p| file(f, p)))
        .collect()
}

/// Refuse to write a report with a non-finite number (a bug: every value is
/// finite or null by construction).
pub(super) fn ensure_finite<T: serde::Serialize>(report: &T) -> Result<(), CliError> {
    match crate::report::finite::first_non_finite(report) {
        Some(path) => Err(CliError::Other(format!(
            "internal error: the report has a non-finite value at {path}; nothing written"
        ))),
        None => Ok(()),
    }
}
