//! Output files: written atomically, so a failed run never leaves a partial file.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Why an output could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot write output: {source}")]
pub struct WriteError {
    /// the target file
    pub path: String,
    /// the OS error
    pub source: std::io::Error,
}

/// A fresh temporary path next to `path` (same folder, hidden, unique per
/// process and call), ending in `suffix`; also returns the folder. Next to a
/// symlink's target for a symlink ([`rename_target`]), and in the system's
/// temporary folder for a special file ([`is_special`]), whose folder (/dev)
/// is no place for it.
pub fn temp_beside(path: &Path, suffix: &str) -> std::io::Result<(PathBuf, PathBuf)> {
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let base = rename_target(path);
    let dir = if is_special(path) {
        std::env::temp_dir()
    } else {
        match base.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        }
    };
    let name = base
        .file_name()
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"))?;
    let serial = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(
        ".{}.tmp-{}-{serial}{suffix}",
        name.to_string_lossy(),
        std::process::id()
    ));
    Ok((dir, tmp))
}

/// True when `path` exists (through symlinks) and is neither a regular file
/// nor a folder: a device such as /dev/null or /dev/stdout, or a FIFO. Those
/// are written in place: renaming a file over them would replace the device
/// (as root, /dev/null would become a regular file).
pub fn is_special(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

/// Where an atomic write must land: an existing symlink's target (so the
/// link survives), else `path` itself.
pub fn rename_target(path: &Path) -> PathBuf {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()),
        _ => path.to_path_buf(),
    }
}

/// Finish an atomic write: flush the written temporary file to disk, rename
/// it over `path` (over a symlink's target) and make the rename durable (best
/// effort: not every platform lets a folder be opened); a special file
/// ([`is_special`]) gets the bytes copied in instead, and `tmp` is removed.
/// The caller removes `tmp` on failure.
pub fn commit_temp(tmp: &Path, path: &Path, dir: &Path) -> std::io::Result<()> {
    if is_special(path) {
        let mut out = std::fs::OpenOptions::new().write(true).open(path)?;
        std::io::copy(&mut std::fs::File::open(tmp)?, &mut out)?;
        return std::fs::remove_file(tmp);
    }
    std::fs::File::open(tmp)?.sync_all()?;
    std::fs::rename(tmp, rename_target(path))?;
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Write `bytes` to `path` atomically: a temporary file in the same folder is
/// written, flushed to disk and renamed over the target (over a symlink's
/// target, keeping the link). Special files such as /dev/null, /dev/stdout
/// or a FIFO are written in place.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let err = |source| WriteError {
        path: path.display().to_string(),
        source,
    };
    if is_special(path) {
        return std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .and_then(|mut f| f.write_all(bytes))
            .map_err(err);
    }
    let (dir, tmp) = temp_beside(path, "").map_err(err)?;
    let result = std::fs::File::create(&tmp)
        .and_then(|mut f| f.write_all(bytes))
        .and_then(|_| commit_temp(&tmp, path, &dir));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(err)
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
        let e = write_atomic(&p, b"x").unwrap_err().to_string();
        assert!(e.contains("cannot write output"), "{e}");
    }
}
