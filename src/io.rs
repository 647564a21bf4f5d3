//! Output files. Every output of a run is checked before the work starts
//! ([`plan`]: not an input, not another output, a writable place, not a
//! folder or a read-only file), written to a temporary file beside its
//! target while the run goes on ([`Staging::put`]: created exclusively with
//! an unpredictable name by `tempfile`, so a planted symlink is never
//! followed), and all are renamed into place together at the end
//! ([`Staging::commit`]). A run that fails, or is stopped by Ctrl-C /
//! SIGTERM ([`remove_live_temporaries`]), changes no output and leaves no
//! temporary file behind.
//!
//! Special targets (devices such as /dev/null or /dev/stdout, FIFOs) are
//! written in place at commit time: renaming over them would replace them
//! (as root, /dev/null would become a regular file). A symlink is written
//! through: its target gets the bytes and the link stays. A replaced file
//! keeps its permissions; a new one gets the usual mode (0666 less the umask).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Why an output could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot write output: {source}")]
pub struct WriteError {
    /// the target file
    pub path: String,
    /// the OS error
    pub source: std::io::Error,
}

impl WriteError {
    /// The error `source` of writing `path`.
    pub fn new(path: &Path, source: std::io::Error) -> Self {
        WriteError {
            path: path.display().to_string(),
            source,
        }
    }
}

/// Why the outputs of a run were refused before the work.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// the command line cannot work (an output is an input or another
    /// output): a usage error
    #[error("{0}")]
    Usage(String),
    /// an output cannot be written there
    #[error("{0}")]
    Unwritable(String),
}

/// What an output path names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target<'a> {
    /// a file
    File,
    /// a folder that will hold these file names (created when missing)
    Folder(&'a [&'a str]),
}

/// One output of a run: the flag that named it, its path and what it is.
#[derive(Debug, Clone, Copy)]
pub struct Output<'a> {
    /// the flag (or argument) it came from, for messages: `--out`
    pub flag: &'a str,
    /// the path as given
    pub path: &'a Path,
    /// a file or a folder of files
    pub target: Target<'a>,
}

/// The temporary files of staged outputs not yet committed, for the signal
/// handler (a process-wide list: a signal handler has nothing else to reach).
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Remove every temporary file of outputs not yet committed (called by the
/// Ctrl-C / SIGTERM handler before the process exits).
pub fn remove_live_temporaries() {
    if let Ok(mut live) = LIVE.lock() {
        for p in live.drain(..) {
            let _ = std::fs::remove_file(p);
        }
    }
}

fn register(p: &Path) {
    if let Ok(mut live) = LIVE.lock() {
        live.push(p.to_path_buf());
    }
}

fn unregister(p: &Path) {
    if let Ok(mut live) = LIVE.lock() {
        live.retain(|q| q != p);
    }
}

/// True when `path` exists (through symlinks) and is neither a regular file
/// nor a folder: a device such as /dev/null or /dev/stdout, or a FIFO.
pub fn is_special(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

/// Where a write must land: an existing symlink's target (so the link
/// survives; a dangling link's target is created), else `path` itself.
pub fn rename_target(path: &Path) -> PathBuf {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => std::fs::canonicalize(path).unwrap_or_else(|_| link_end(path)),
        _ => path.to_path_buf(),
    }
}

/// The path a chain of symlinks ends at, followed link by link (relative
/// targets from their link's folder; at most 40 links, as the kernel):
/// where a dangling link points.
fn link_end(path: &Path) -> PathBuf {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::read_link(&p) {
            Ok(t) if t.is_absolute() => p = t,
            Ok(t) => p = folder_of(&p).join(t),
            Err(_) => break,
        }
    }
    p
}

/// The folder a path's file lives in (`.` for a bare name).
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// A path in one spelling: canonical where it exists; else the canonical
/// folder joined with the name (two spellings of one new file compare equal).
fn identity(path: &Path) -> PathBuf {
    if let Ok(c) = std::fs::canonicalize(path) {
        return c;
    }
    let name = path.file_name().map(PathBuf::from).unwrap_or_default();
    std::fs::canonicalize(folder_of(path)).map_or_else(|_| path.to_path_buf(), |d| d.join(name))
}

/// Check that a file can be created in `dir`: a temporary file made and
/// removed there (the only test that respects every permission scheme).
fn probe_folder(dir: &Path) -> std::io::Result<()> {
    tempfile::Builder::new()
        .prefix(".cspr-probe")
        .tempfile_in(dir)
        .map(drop)
}

/// Check the outputs of a run before any work: each is neither an input nor
/// another output (also through symlinks or other spellings), a file target
/// is not a folder or a read-only file, a folder target is not a file, and
/// the folder every file will be written in exists and accepts new files (a
/// folder target is made when missing: its nearest existing folder must).
pub fn plan(inputs: &[&Path], outputs: &[Output<'_>]) -> Result<(), OutputError> {
    let inputs: Vec<(PathBuf, &Path)> = inputs.iter().map(|p| (identity(p), *p)).collect();
    let mut files: Vec<(PathBuf, String)> = Vec::new();
    for o in outputs {
        let shown = o.path.display();
        let names: Vec<PathBuf> = match o.target {
            Target::File => vec![o.path.to_path_buf()],
            Target::Folder(names) => names.iter().map(|n| o.path.join(n)).collect(),
        };
        for (id, input) in &inputs {
            if *id == identity(o.path) || names.iter().any(|n| identity(n) == *id) {
                return Err(OutputError::Usage(format!(
                    "{}: {shown} is an input of this run ({}): writing it would destroy it; give {} another path",
                    o.flag,
                    input.display(),
                    o.flag
                )));
            }
        }
        for n in &names {
            let id = identity(n);
            if let Some((_, other)) = files.iter().find(|(f, _)| *f == id) {
                return Err(OutputError::Usage(format!(
                    "{}: {} is also written by {other}: give each output its own path",
                    o.flag,
                    n.display()
                )));
            }
            files.push((id, o.flag.to_string()));
        }
        let unwritable = |why: String| {
            Err(OutputError::Unwritable(format!(
                "{shown}: {}: cannot write output: {why}",
                o.flag
            )))
        };
        match o.target {
            Target::File => {
                if o.path.is_dir() {
                    return unwritable("it is a folder; give a file name".into());
                }
                if let Ok(m) = std::fs::metadata(o.path) {
                    if m.is_file() && m.permissions().readonly() {
                        return unwritable("it is a read-only file; make it writable or give another path".into());
                    }
                }
                if is_special(o.path) {
                    continue;
                }
                let dir = folder_of(&rename_target(o.path));
                if !dir.is_dir() {
                    return unwritable(format!("folder {} does not exist", dir.display()));
                }
                if let Err(e) = probe_folder(&dir) {
                    return unwritable(format!("folder {}: {e}", dir.display()));
                }
            }
            Target::Folder(_) => {
                if o.path.exists() && !o.path.is_dir() {
                    return unwritable("it exists and is not a folder; give a folder".into());
                }
                // made at commit, with any missing folder above it: the
                // nearest existing one must take new files
                let mut dir = o.path.to_path_buf();
                while !dir.exists() {
                    dir = folder_of(&dir);
                }
                if !dir.is_dir() {
                    return unwritable(format!("{} is not a folder", dir.display()));
                }
                if let Err(e) = probe_folder(&dir) {
                    return unwritable(format!("folder {}: {e}", dir.display()));
                }
            }
        }
    }
    Ok(())
}

/// One staged output.
enum Staged {
    /// a temporary file beside the target (deleted on drop)
    Temp {
        temp: tempfile::TempPath,
        target: PathBuf,
        shown: PathBuf,
    },
    /// the bytes for a special target, written in place at commit
    InPlace { bytes: Vec<u8>, target: PathBuf },
}

/// The outputs of a run written so far, none of them in place yet. Dropping
/// it uncommitted removes every temporary file.
#[derive(Default)]
pub struct Staging {
    staged: Vec<Staged>,
}

impl Drop for Staging {
    fn drop(&mut self) {
        for s in &self.staged {
            if let Staged::Temp { temp, .. } = s {
                unregister(temp);
            }
        }
    }
}

impl Staging {
    /// Nothing staged yet.
    pub fn new() -> Self {
        Staging::default()
    }

    /// Write `bytes` for the output `path`: to a fresh temporary file in the
    /// target's folder, flushed to disk; or kept in memory for a special
    /// target. The folder must exist.
    pub fn put(&mut self, path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
        if is_special(path) {
            self.staged.push(Staged::InPlace {
                bytes: bytes.to_vec(),
                target: path.to_path_buf(),
            });
            return Ok(());
        }
        self.put_streamed(path, |w| w.write_all(bytes).map_err(|e| WriteError::new(path, e)))
    }

    /// [`Staging::put`] with the bytes produced by `write`, straight into the
    /// temporary file (buffered): for outputs too large to hold in memory. A
    /// special target gets them at once, in place.
    /// When `write` fails the temporary file is removed and its error
    /// returned; write errors of the file map to `E` through [`WriteError`].
    pub fn put_streamed<E: From<WriteError>>(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> Result<(), E>,
    ) -> Result<(), E> {
        let dir = folder_of(&rename_target(path));
        if !is_special(path) && !dir.is_dir() {
            return Err(WriteError::new(
                path,
                std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    format!("folder {} does not exist", dir.display()),
                ),
            )
            .into());
        }
        if is_special(path) {
            // a device or FIFO cannot be replaced atomically anyway: the
            // bytes go straight through rather than piling up in memory
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(|e| WriteError::new(path, e))?;
            let mut buffered = std::io::BufWriter::with_capacity(1 << 16, &mut f);
            write(&mut buffered)?;
            return buffered.flush().map_err(|e| WriteError::new(path, e).into());
        }
        self.stage_file(path, write)
    }

    /// [`Staging::put`] for a file of a folder output that may not exist
    /// yet: the temporary file goes to the nearest existing folder, and
    /// commit makes the missing ones.
    pub fn put_in_new_folder(&mut self, path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
        if is_special(path) {
            self.staged.push(Staged::InPlace {
                bytes: bytes.to_vec(),
                target: path.to_path_buf(),
            });
            return Ok(());
        }
        self.stage_file(path, |w| w.write_all(bytes).map_err(|e| WriteError::new(path, e)))
    }

    /// Stage into a temporary file (a regular target).
    fn stage_file<E: From<WriteError>>(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> Result<(), E>,
    ) -> Result<(), E> {
        let err = |e| WriteError::new(path, e);
        let target = rename_target(path);
        let mut dir = folder_of(&target);
        while !dir.is_dir() {
            dir = match dir.parent() {
                Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
                _ => PathBuf::from("."),
            };
        }
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut b = tempfile::Builder::new();
        let prefix = format!(".{name}.");
        b.prefix(&prefix).suffix(".tmp");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // the usual mode of a new file (the umask applies at creation)
            b.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let file = b.tempfile_in(&dir).map_err(err)?;
        let live = file.path().to_path_buf();
        register(&live);
        // on any error the temporary file is removed as it drops
        let done = (|| {
            let mut buffered = std::io::BufWriter::with_capacity(1 << 16, file);
            write(&mut buffered)?;
            let file = buffered.into_inner().map_err(|e| err(e.into_error()))?;
            file.as_file().sync_all().map_err(err)?;
            Ok(file.into_temp_path())
        })();
        let temp = match done {
            Ok(temp) => temp,
            Err(e) => {
                unregister(&live);
                return Err(e);
            }
        };
        self.staged.push(Staged::Temp {
            temp,
            target,
            shown: path.to_path_buf(),
        });
        Ok(())
    }

    /// Put every staged output in place: missing folders are made, each
    /// temporary file is renamed over its target (keeping a replaced file's
    /// permissions), special targets are written, the folders are synced.
    pub fn commit(mut self) -> Result<(), WriteError> {
        for s in std::mem::take(&mut self.staged) {
            match s {
                Staged::InPlace { bytes, target } => std::fs::OpenOptions::new()
                    .write(true)
                    .open(&target)
                    .and_then(|mut f| f.write_all(&bytes))
                    .map_err(|e| WriteError::new(&target, e))?,
                Staged::Temp { temp, target, shown } => {
                    let err = |e| WriteError::new(&shown, e);
                    unregister(&temp);
                    let dir = folder_of(&target);
                    std::fs::create_dir_all(&dir).map_err(err)?;
                    if let Ok(m) = std::fs::metadata(&target) {
                        std::fs::set_permissions(&temp, m.permissions()).map_err(err)?;
                    }
                    temp.persist(&target).map_err(|e| err(e.error))?;
                    if let Ok(d) = std::fs::File::open(&dir) {
                        let _ = d.sync_all();
                    }
                }
            }
        }
        Ok(())
    }
}

/// Write one output at once (stage and commit): for a run with a single
/// output and nothing to check it against.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let mut s = Staging::new();
    s.put(path, bytes)?;
    s.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A FIFO is written in place (renaming over it would replace it with a
    /// regular file, as it would /dev/null), and a symlink keeps pointing
    /// at its target, which gets the bytes.
    #[cfg(unix)]
    #[test]
    fn special_files_and_symlinks_are_written_through() {
        use std::os::unix::fs::FileTypeExt;
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("pipe");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let reader = {
                let fifo = fifo.clone();
                std::thread::spawn(move || std::fs::read(fifo).unwrap())
            };
            write_atomic(&fifo, b"through the pipe").unwrap();
            // before joining: had the FIFO been replaced, the reader would wait forever
            assert!(std::fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
            assert!(is_special(&fifo));
            assert_eq!(reader.join().unwrap(), b"through the pipe");
        }
        let target = dir.path().join("target.json");
        std::fs::write(&target, b"old").unwrap();
        let link = dir.path().join("link.json");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        assert!(!is_special(&target) && !is_special(&link));
    }

    #[test]
    fn writes_and_replaces() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn missing_folder_is_an_error_and_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("no/such/out.json");
        assert!(plan(
            &[],
            &[Output {
                flag: "--out",
                path: &p,
                target: Target::File
            }]
        )
        .is_err());
        let e = write_atomic(&p, b"x").unwrap_err().to_string();
        assert!(e.contains("cannot write output") && e.contains("does not exist"), "{e}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    /// Nothing is in place before commit; dropping an uncommitted staging
    /// removes its temporary files; commit keeps a replaced file's mode.
    #[cfg(unix)]
    #[test]
    fn staged_outputs_appear_together_or_not_at_all() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.json"), dir.path().join("sub/b.svg"));
        std::fs::write(&a, b"old").unwrap();
        std::fs::set_permissions(&a, std::fs::Permissions::from_mode(0o640)).unwrap();
        {
            let mut s = Staging::new();
            s.put(&a, b"new a").unwrap();
            s.put_in_new_folder(&b, b"new b").unwrap();
            assert_eq!(std::fs::read(&a).unwrap(), b"old");
            assert!(!b.exists());
        }
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "temporaries left: {names:?}");
        let mut s = Staging::new();
        s.put(&a, b"new a").unwrap();
        s.put_in_new_folder(&b, b"new b").unwrap();
        s.commit().unwrap();
        assert_eq!(std::fs::read(&a).unwrap(), b"new a");
        assert_eq!(std::fs::read(&b).unwrap(), b"new b");
        assert_eq!(std::fs::metadata(&a).unwrap().permissions().mode() & 0o777, 0o640);
    }

    /// A symlink planted where a temporary name was predictable (the old
    /// `.NAME.tmp-PID-N`) is never followed: temporary names are random and
    /// created exclusively; and two stagings of one target use two names.
    #[cfg(unix)]
    #[test]
    fn temporaries_do_not_follow_planted_links() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim");
        std::fs::write(&victim, b"precious").unwrap();
        for n in 0..200 {
            let name = format!(".out.json.tmp-{}-{n}", std::process::id());
            std::os::unix::fs::symlink(&victim, dir.path().join(name)).unwrap();
        }
        let out = dir.path().join("out.json");
        write_atomic(&out, b"report").unwrap();
        assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
        assert_eq!(std::fs::read(&out).unwrap(), b"report");
        let (mut s1, mut s2) = (Staging::new(), Staging::new());
        s1.put(&out, b"1").unwrap();
        s2.put(&out, b"2").unwrap();
        let temp = |s: &Staging| match &s.staged[0] {
            Staged::Temp { temp, .. } => temp.to_path_buf(),
            Staged::InPlace { .. } => unreachable!(),
        };
        assert_ne!(temp(&s1), temp(&s2));
        let (t1, t2) = (temp(&s1), temp(&s2));
        let live = |p: &Path| LIVE.lock().unwrap().iter().any(|q| q == p);
        assert!(live(&t1) && live(&t2), "the signal handler's list has both");
        drop((s1, s2));
        assert!(!t1.exists() && !t2.exists() && !live(&t1) && !live(&t2));
    }

    #[test]
    fn plans_refuse_inputs_duplicates_and_folders() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("d.json");
        std::fs::write(&input, b"{}").unwrap();
        let out = |flag, path| Output {
            flag,
            path,
            target: Target::File,
        };
        let other_spelling = dir.path().join(".").join("d.json");
        let e = plan(&[&input], &[out("--out", &other_spelling)]).unwrap_err();
        assert!(
            matches!(e, OutputError::Usage(_)) && e.to_string().contains("is an input"),
            "{e}"
        );
        let x = dir.path().join("x.json");
        let e = plan(&[&input], &[out("--out", &x), out("--grid-out", &x)]).unwrap_err();
        assert!(e.to_string().contains("also written by --out"), "{e}");
        let e = plan(&[], &[out("--out", dir.path())]).unwrap_err();
        assert!(
            matches!(e, OutputError::Unwritable(_)) && e.to_string().contains("it is a folder"),
            "{e}"
        );
        let names = ["d.json"];
        let folder = Output {
            flag: "--plot",
            path: dir.path(),
            target: Target::Folder(&names),
        };
        assert!(plan(&[&input], &[folder]).is_err());
        assert!(plan(&[&input], &[out("--out", &x)]).is_ok());
    }
}
