//! Helpers shared by the integration tests (`mod common;` in each): the
//! binary, paths in the repository, JSON files, running cspr. Each test
//! binary uses a different subset, hence `dead_code` is allowed here.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use cspr::design::Vec3;
use serde_json::Value;

/// The cspr binary cargo built for these tests.
pub const BIN: &str = env!("CARGO_BIN_EXE_cspr");

/// A path in the repository.
pub fn manifest(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Run cspr with `args`, capturing its output.
pub fn run<S: AsRef<OsStr>>(args: &[S]) -> Output {
    Command::new(BIN)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot start {BIN}: {e}"))
}

/// Bytes as text (lossy).
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A JSON file, parsed.
pub fn read_json(path: &Path) -> Value {
    let t = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&t).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Write `v` as pretty JSON to `dir/name` and return the path.
pub fn write_json(dir: &Path, name: &str, v: &Value) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string_pretty(v).unwrap()).unwrap();
    p
}

/// The command line of `args`, for messages.
pub fn show<S: AsRef<OsStr>>(args: &[S]) -> String {
    args.iter()
        .map(|a| a.as_ref().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join(" ")
}

/// Strict parse of a report: no NaN / Infinity tokens, one JSON object.
pub fn parse_report(report: &str) -> Value {
    for bad in ["NaN", "Infinity"] {
        assert!(!report.contains(bad), "report contains {bad}:\n{report}");
    }
    let v: Value = serde_json::from_str(report).unwrap_or_else(|e| panic!("not one JSON value: {e}\n{report}"));
    assert!(v.is_object(), "report is not an object: {report}");
    v
}

/// A JSON number, or a panic naming `at`.
pub fn num(v: &Value, at: &str) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("{at}: expected a number, found {v}"))
}

/// The symmetric family's points, written out from the definition
/// (independently of the library's family code).
pub fn symmetric_points(radius: f64, height: f64, rotation: f64, r: f64, angle: f64) -> ([Vec3; 6], [Vec3; 6]) {
    let mut a = [Vec3::zeros(); 6];
    let mut b = [Vec3::zeros(); 6];
    for k in 0..3 {
        let th = (rotation + 120.0 * k as f64).to_radians();
        let t = Vec3::new(-th.sin(), th.cos(), 0.0);
        let n = Vec3::new(th.cos(), th.sin(), 0.0);
        let u = angle.to_radians().cos() * t + angle.to_radians().sin() * n;
        let anchor = Vec3::new(radius * th.cos(), radius * th.sin(), height);
        b[2 * k] = r * u;
        b[2 * k + 1] = -r * u;
        a[2 * k] = anchor + b[2 * k];
        a[2 * k + 1] = anchor + b[2 * k + 1];
    }
    (a, b)
}

/// The points of a box grid in the order of `cspr workspace` (x fastest).
pub fn grid_points(min: [f64; 3], max: [f64; 3], n: [usize; 3]) -> Vec<Vec3> {
    let v = |k: usize, i: usize| {
        if n[k] == 1 {
            min[k]
        } else {
            min[k] + (max[k] - min[k]) * i as f64 / (n[k] - 1) as f64
        }
    };
    let mut out = Vec::new();
    for iz in 0..n[2] {
        for iy in 0..n[1] {
            for ix in 0..n[0] {
                out.push(Vec3::new(v(0, ix), v(1, iy), v(2, iz)));
            }
        }
    }
    out
}

/// How long a child may go without printing the line a test waits for
/// before the test calls it hung: a guard against a real hang only, far
/// above any run on a loaded machine (no test asserts on speed).
pub const HANG_GUARD: std::time::Duration = std::time::Duration::from_secs(600);

/// A running cspr whose stderr is read line by line on a thread, so that a
/// test can act when the child reaches a stage (the line it logs there)
/// instead of after a guessed delay.
pub struct Watched {
    pub child: std::process::Child,
    lines: std::sync::mpsc::Receiver<String>,
    seen: Vec<String>,
}

impl Watched {
    /// Start cspr with `args`, stdout discarded, stderr watched.
    pub fn spawn<S: AsRef<OsStr>>(args: &[S]) -> Self {
        use std::io::BufRead;
        let mut child = Command::new(BIN)
            .args(args)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {BIN}: {e}"));
        let stderr = child.stderr.take().unwrap();
        let (tx, lines) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in std::io::BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Watched {
            child,
            lines,
            seen: Vec::new(),
        }
    }

    /// Block until a stderr line contains `needle`; panics (with what was
    /// printed) when the child ends first, or prints nothing new for
    /// [`HANG_GUARD`].
    pub fn wait_for(&mut self, needle: &str) {
        use std::sync::mpsc::RecvTimeoutError;
        loop {
            match self.lines.recv_timeout(HANG_GUARD) {
                Ok(line) => {
                    let hit = line.contains(needle);
                    self.seen.push(line);
                    if hit {
                        return;
                    }
                }
                Err(RecvTimeoutError::Disconnected) => {
                    panic!(
                        "cspr ended before printing {needle:?}; stderr:\n{}",
                        self.seen.join("\n")
                    )
                }
                Err(RecvTimeoutError::Timeout) => panic!(
                    "cspr printed nothing for {HANG_GUARD:?} while the test waited for {needle:?} (hung?); \
                     stderr:\n{}",
                    self.seen.join("\n")
                ),
            }
        }
    }

    /// Send SIGINT and then SIGTERM to the child from this process, two
    /// system calls back to back (as `timeout` signals a process and then
    /// its group): no process start between them, so however busy the
    /// machine they arrive within the second-signal window.
    #[cfg(unix)]
    pub fn signal_twice(&self) {
        let pid = self.child.id() as libc::pid_t;
        // SAFETY: kill(2) on the pid of a child this test spawned and has
        // not yet reaped
        let sent = unsafe { [libc::kill(pid, libc::SIGINT), libc::kill(pid, libc::SIGTERM)] };
        assert_eq!(sent, [0, 0], "kill failed");
    }

    /// Send `signal` (e.g. "-INT") to the child.
    pub fn signal(&self, signal: &str) {
        let killed = Command::new("kill")
            .args([signal, &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(killed.success(), "kill {signal} failed");
    }

    /// [`Watched::finish`], but a child still running after [`HANG_GUARD`]
    /// is killed and the test fails (a hang, not a slow machine).
    pub fn finish_guarded(self) -> (Option<i32>, String) {
        let Watched {
            mut child,
            lines,
            mut seen,
        } = self;
        let (tx, rx) = std::sync::mpsc::channel();
        let pid = child.id();
        std::thread::spawn(move || {
            let _ = tx.send(child.wait().map(|s| s.code()));
        });
        match rx.recv_timeout(HANG_GUARD) {
            Ok(code) => {
                seen.extend(lines.iter());
                (code.unwrap(), seen.join("\n"))
            }
            Err(_) => {
                let _ = Command::new("kill").args(["-KILL", &pid.to_string()]).status();
                panic!("cspr still running {HANG_GUARD:?} after the test expected it to end (hung?)");
            }
        }
    }

    /// Wait for the child to end: its exit code and its whole stderr.
    pub fn finish(mut self) -> (Option<i32>, String) {
        let status = self.child.wait().unwrap();
        self.seen.extend(self.lines.iter());
        (status.code(), self.seen.join("\n"))
    }
}

/// The distance of segments [p1, q1] and [p2, q2] by an independent route:
/// the distance from a point of the first to the second segment (project,
/// clamp) is convex along the first, so a ternary search finds its minimum.
pub fn segments_apart(
    p1: cspr::design::Vec3,
    q1: cspr::design::Vec3,
    p2: cspr::design::Vec3,
    q2: cspr::design::Vec3,
) -> f64 {
    let to_second = |x: cspr::design::Vec3| {
        let d = q2 - p2;
        let t = ((x - p2).dot(&d) / d.dot(&d)).clamp(0.0, 1.0);
        (x - (p2 + d * t)).norm()
    };
    let at = |s: f64| to_second(p1 + (q1 - p1) * s);
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..100 {
        let (a, b) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
        if at(a) < at(b) {
            hi = b;
        } else {
            lo = a;
        }
    }
    at(0.5 * (lo + hi)).min(at(0.0)).min(at(1.0))
}

/// The grid points of a spec's `workspace` section (its box, `n` points per
/// axis, or the spec's own `points_per_axis`), in the order of `cspr
/// workspace`.
pub fn spec_grid_points(workspace: &Value, n: Option<[usize; 3]>) -> Vec<cspr::design::Vec3> {
    let triple = |v: &Value| [0, 1, 2].map(|k| v[k].as_f64().unwrap());
    let n = n.unwrap_or_else(|| [0, 1, 2].map(|k| workspace["points_per_axis"][k].as_u64().unwrap() as usize));
    grid_points(triple(&workspace["box"]["min"]), triple(&workspace["box"]["max"]), n)
}

/// The browser: `$CHROMIUM`, else `chromium` on the PATH.
pub fn chromium() -> PathBuf {
    let name = std::env::var_os("CHROMIUM").unwrap_or_else(|| "chromium".into());
    let found = Command::new(&name).arg("--version").output();
    match found {
        Ok(o) if o.status.success() => PathBuf::from(name),
        _ => panic!(
            "these tests need a headless browser: the Debian package `chromium` was not found ({:?} --version \
             failed); install it with `make browser` (apt-get install -y chromium) or set CHROMIUM",
            name
        ),
    }
}

/// Run headless Chromium on `page` with `args` (a fresh profile each time);
/// returns (stdout, stderr).
pub fn browse(page: &Path, args: &[&str]) -> (String, String) {
    let profile = tempfile::TempDir::new().unwrap();
    let url = format!("file://{}", page.canonicalize().unwrap().display());
    let o = Command::new("timeout")
        .arg("180")
        .arg(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--enable-logging=stderr",
            "--v=0",
            "--no-first-run",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(args)
        .arg(&url)
        .output()
        .expect("cannot start timeout/chromium");
    assert!(
        o.status.success(),
        "chromium {args:?} {url} failed: {}",
        text(&o.stderr)
    );
    (text(&o.stdout), text(&o.stderr))
}

/// openscad on the PATH, if installed (`make openscad`).
pub fn openscad() -> Option<PathBuf> {
    std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join("openscad"))
            .find(|p| p.is_file())
    })
}
