//! The docs tell the truth (issue 9, item 19; issue 20, item 10): every
//! command of `cspr --help` is in the README's table and the command
//! reference, whose synopses (and the guides') name exactly the flags of
//! `cspr COMMAND --help`; the caps and the minimum Rust they state are the
//! code's; every file a page links (README, docs/, docs/guide/,
//! docs/reference/) is in the repository; the README stays under 300 lines;
//! `make test` adds the components it needs.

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

/// Every markdown page of the user docs: the README, the guides, the
/// references and the background notes, as (path, text).
fn pages() -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = vec![("README.md".to_string(), file("README.md"))];
    for dir in ["docs", "docs/guide", "docs/reference"] {
        let mut names: Vec<String> = std::fs::read_dir(root.join(dir))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".md"))
            .collect();
        names.sort();
        for n in names {
            let rel = format!("{dir}/{n}");
            out.push((rel.clone(), file(&rel)));
        }
    }
    out
}

/// The commands of `cspr --help`.
fn commands() -> Vec<String> {
    let help = Command::new(BIN).arg("--help").output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout).into_owned();
    let list = &help[help.find("Commands:").unwrap()..help.find("Options:").unwrap()];
    list.lines()
        .skip(1)
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

/// The command reference's synopsis of every command, and the guides'
/// wherever they show one, name exactly the flags of its `--help`.
#[test]
fn synopses_match_the_command_line() {
    let reference = file("docs/reference/commands.md");
    let guides: String = pages()
        .into_iter()
        .filter(|(p, _)| p.starts_with("docs/guide/"))
        .map(|(_, t)| t)
        .collect();
    let commands = commands();
    assert!(commands.len() >= 18, "{commands:?}");
    for command in &commands {
        let help = Command::new(BIN).args([command, "--help"]).output().unwrap();
        assert!(help.status.success());
        let mut help = flags(&String::from_utf8_lossy(&help.stdout));
        // clap's own and the global flag (documented once, for every command)
        for f in ["--help", "--threads"] {
            help.remove(f);
        }
        let mut documented = flags(&synopsis(&reference, command));
        documented.remove("--threads");
        assert_eq!(documented, help, "cspr {command}: docs/reference/commands.md vs --help");
        if guides.contains(&format!("\ncspr {command} ")) {
            let mut shown = flags(&synopsis(&guides, command));
            shown.remove("--threads");
            assert_eq!(shown, help, "cspr {command}: the guide's synopsis vs --help");
        }
        assert!(
            reference.contains(&format!("| [`cspr {command}`](#cspr-{command}) |")),
            "cspr {command} is not in the reference's table"
        );
        assert!(
            file("README.md").contains(&format!("`cspr {command}`")),
            "README's table lacks cspr {command}"
        );
    }
    assert!(reference.contains("Every command takes `--threads N`"));
}

#[test]
fn docs_state_the_codes_limits_and_links() {
    let readme = file("README.md");
    assert!(
        readme.lines().count() <= 300,
        "README has {} lines",
        readme.lines().count()
    );
    let all: String = pages().into_iter().map(|(_, t)| t).collect();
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
    assert!(all.contains("at most 10^8 points"));
    assert_eq!(cspr::defaults::MAX_ANALYSE_POINTS, 1_000_000);
    assert!(all.contains("at\nmost 10^6 positions") || all.contains("at most 10^6 positions"));
    assert_eq!(cspr::defaults::MAX_INPUT_BYTES, 64 << 20);
    assert!(all.contains("larger than 64 MiB"));
    assert_eq!(cspr::defaults::MAX_LOG_ROWS, 1_000_000);
    assert!(all.contains("At most\n10^6 data rows and 320 MiB"));
    assert_eq!(cspr::defaults::MAX_LOG_BYTES, 320 << 20);
    // every relative link of every page, and every docs/ file the README
    // names, exists
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (page, text) in pages() {
        let dir = Path::new(&page).parent().unwrap().to_path_buf();
        for part in text.split("](").skip(1) {
            let target = &part[..part.find(')').unwrap()];
            if target.starts_with("http") || target.starts_with('#') {
                continue;
            }
            let path = target.split('#').next().unwrap();
            assert!(
                root.join(&dir).join(path).exists(),
                "{page} links {target}, which is not in the repository"
            );
        }
    }
    let mut named = Vec::new();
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

/// The library guide's snippet is `examples/library.rs` (which `cargo test`
/// compiles) between its markers, line for line (issue 9, item 27).
#[test]
fn library_snippet_is_the_compiled_example() {
    let readme = file("docs/guide/library.md");
    let at = readme
        .find("## Library\n\n```rust\n")
        .expect("docs/guide/library.md has a Library section with a rust block");
    let rest = &readme[at + "## Library\n\n```rust\n".len()..];
    let shown: Vec<&str> = rest[..rest.find("```").unwrap()].lines().collect();
    let example = file("examples/library.rs");
    let body = &example[example.find("// README begin\n").unwrap() + "// README begin\n".len()..];
    let body = &body[..body.find("    // README end").unwrap()];
    let code: Vec<&str> = body.lines().map(|l| l.strip_prefix("    ").unwrap_or(l)).collect();
    assert_eq!(
        shown, code,
        "docs/guide/library.md's block differs from examples/library.rs"
    );
}
