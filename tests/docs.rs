//! The README tells the truth (issue 9, item 19): every flag of its command
//! synopses exists in `cspr COMMAND --help` and every flag of `--help` is in
//! the README; the caps and the minimum Rust it states are the code's; every
//! file it links or names is in the repository; `make test` adds the
//! components it needs.

mod common;
use common::BIN;

use std::path::Path;
use std::process::Command;

fn file(rel: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)).unwrap()
}

/// The `--flags` of a text.
fn flags(text: &str) -> std::collections::BTreeSet<String> {
    let mut out = std::collections::BTreeSet::new();
    let b = text.as_bytes();
    let mut i = 0;
    while let Some(k) = text[i..].find("--") {
        let start = i + k;
        let mut end = start + 2;
        while end < b.len() && (b[end].is_ascii_lowercase() || b[end] == b'-' || b[end].is_ascii_digit()) {
            end += 1;
        }
        let before_ok = start == 0 || !b[start - 1].is_ascii_alphanumeric();
        if end > start + 2 && before_ok {
            out.insert(text[start..end].trim_end_matches('-').to_string());
        }
        i = end;
    }
    out
}

/// The README's synopsis of `command` (the lines of its code block that
/// start with `cspr COMMAND` and their continuation lines).
fn synopsis(readme: &str, command: &str) -> String {
    let head = format!("cspr {command} ");
    let mut out = String::new();
    let mut inside = false;
    for line in readme.lines() {
        if line.starts_with(&head) {
            inside = true;
        } else if inside && !line.starts_with(' ') {
            inside = false;
        }
        if inside {
            out.push_str(line);
            out.push('\n');
        }
    }
    assert!(!out.is_empty(), "README has no synopsis of cspr {command}");
    out
}

#[test]
fn readme_synopses_match_the_command_line() {
    let readme = file("README.md");
    for command in [
        "analyse",
        "workspace",
        "profile",
        "map",
        "dkp",
        "errors",
        "tolerance",
        "trajectory",
        "simulate",
        "init",
        "optimise",
        "pareto",
        "sweep",
        "html",
        "compare",
        "export",
        "bench",
    ] {
        let help = Command::new(BIN).args([command, "--help"]).output().unwrap();
        assert!(help.status.success());
        let mut help = flags(&String::from_utf8_lossy(&help.stdout));
        // clap's own and the global flag (documented once, for every command)
        for f in ["--help", "--threads"] {
            help.remove(f);
        }
        let documented = if command == "bench" {
            // bench's synopsis is inline in "Speed"
            flags(&readme[readme.find("`cspr bench [").unwrap()..][..80])
        } else {
            flags(&synopsis(&readme, command))
        };
        let mut documented = documented;
        documented.remove("--threads");
        assert_eq!(documented, help, "cspr {command}: README synopsis vs --help");
    }
    assert!(readme.contains("Every command takes `--threads N`"));
}

#[test]
fn readme_states_the_codes_limits_and_links() {
    let readme = file("README.md");
    let cargo = file("Cargo.toml");
    let version = cargo
        .lines()
        .find_map(|l| l.strip_prefix("rust-version = "))
        .unwrap()
        .trim_matches('"');
    assert!(
        readme.contains(&format!("cargo {version} or newer")),
        "README's minimum Rust is not {version}"
    );
    assert_eq!(cspr::defaults::MAX_GRID_POINTS, 100_000_000);
    assert!(readme.contains("at most 10^8 points"));
    assert_eq!(cspr::defaults::MAX_ANALYSE_POINTS, 1_000_000);
    assert!(readme.contains("at\nmost 10^6 positions") || readme.contains("at most 10^6 positions"));
    assert_eq!(cspr::defaults::MAX_INPUT_BYTES, 64 << 20);
    assert!(readme.contains("larger than 64 MiB"));
    assert_eq!(cspr::defaults::MAX_LOG_ROWS, 1_000_000);
    assert!(readme.contains("At most\n10^6 data rows and 320 MiB"));
    assert_eq!(cspr::defaults::MAX_LOG_BYTES, 320 << 20);
    // every relative link and every docs/ file named exists
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut named = Vec::new();
    for part in readme.split("](").skip(1) {
        let target = &part[..part.find(')').unwrap()];
        if !target.starts_with("http") && !target.starts_with('#') {
            named.push(target.to_string());
        }
    }
    for (i, _) in readme.match_indices("docs/") {
        let rest = &readme[i..];
        let end = rest
            .find(|c: char| !(c.is_ascii_alphanumeric() || "/-_.".contains(c)))
            .unwrap();
        named.push(rest[..end].trim_end_matches('.').to_string());
    }
    assert!(named.iter().any(|n| n == "docs/paper-notes.md"));
    for n in &named {
        assert!(
            root.join(n).exists(),
            "README names {n}, which is not in the repository"
        );
    }
    // how to run the binary
    assert!(readme.contains("target/release/cspr") && readme.contains("cargo install --path ."));
    // make test adds rustfmt and clippy when missing
    let make = file("Makefile");
    assert!(make.contains("lint: tools") && make.contains("rustup component add rustfmt clippy"));
}

/// The README's library snippet is `examples/library.rs` (which `cargo test`
/// compiles) between its markers, line for line (issue 9, item 27).
#[test]
fn readme_library_snippet_is_the_compiled_example() {
    let readme = file("README.md");
    let at = readme
        .find("## Library\n\n```rust\n")
        .expect("README has a Library section with a rust block");
    let rest = &readme[at + "## Library\n\n```rust\n".len()..];
    let shown: Vec<&str> = rest[..rest.find("```").unwrap()].lines().collect();
    let example = file("examples/library.rs");
    let body = &example[example.find("// README begin\n").unwrap() + "// README begin\n".len()..];
    let body = &body[..body.find("    // README end").unwrap()];
    let code: Vec<&str> = body.lines().map(|l| l.strip_prefix("    ").unwrap_or(l)).collect();
    assert_eq!(shown, code, "README's Library block differs from examples/library.rs");
}
