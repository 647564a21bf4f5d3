//! The house's rules, read from the code (issue 17): which module of `src/`
//! refers to which (`use crate::...`, `use super::...` and inline
//! `crate::...` paths, outside comments and test modules), at the level of
//! files. Two rules: no import circle, and the numerics (`optimise`,
//! `explore`, `workspace`, `kernel`, `pose`) do not know the outputs
//! (`report`, `figures`, `plot`, `export`, `cli`).
//!
//! The second is a ratchet while issue 17 is open: the imports it has still
//! to remove are listed exactly, so a new one fails, and so does one that
//! is gone (then remove it from the list).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Every .rs file under `dir`.
fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file: `src/a/b.rs` -> `a::b`, `src/a/mod.rs` ->
/// `a`, `src/a.rs` -> `a` (lib.rs and main.rs: the crate root, "").
fn module_of(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
    if parts.last().is_some_and(|l| l == "mod") {
        parts.pop();
    }
    if parts.len() == 1 && (parts[0] == "lib" || parts[0] == "main") {
        parts.clear();
    }
    parts.join("::")
}

/// A `use` tree's paths with its braces expanded: `a::{b, c::{d, e}}` ->
/// `a::b`, `a::c::d`, `a::c::e`.
fn expand(tree: &str) -> Vec<String> {
    let tree = tree.trim();
    let Some(open) = tree.find('{') else {
        return vec![tree.split(" as ").next().unwrap().trim().to_string()];
    };
    let prefix = &tree[..open];
    let close = tree.rfind('}').unwrap_or(tree.len());
    let inner = &tree[open + 1..close.max(open + 1)];
    let mut items = Vec::new();
    let (mut depth, mut start) = (0, 0);
    for (i, c) in inner.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                items.push(&inner[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    items.push(&inner[start..]);
    items
        .into_iter()
        .filter(|s| !s.trim().is_empty())
        .flat_map(|s| expand(s).into_iter().map(move |p| format!("{prefix}{p}")))
        .collect()
}

/// The code of a file without comments and without its test module (from
/// a `#[cfg(test)]` followed by `mod` on; another `#[cfg(test)]` item, a
/// `use` say, is left out alone).
fn code(text: &str) -> String {
    let mut out = String::new();
    let mut lines = text.lines().peekable();
    while let Some(line) = lines.next() {
        let t = line.trim_start();
        if t.starts_with("#[cfg(test)]") {
            match lines.peek().map(|l| l.trim_start()) {
                Some(n) if n.starts_with("mod ") || n.starts_with("pub mod ") => break,
                _ => {
                    lines.next();
                    continue;
                }
            }
        }
        if t.starts_with("//") {
            continue;
        }
        out.push_str(line.split(" // ").next().unwrap());
        out.push('\n');
    }
    out
}

/// A path relative to `module` (`super::`, repeated, `self::`, a child
/// module's name, or `crate::`) as a path from the crate root, or None for
/// another crate's path.
fn absolute(module: &str, path: &str, modules: &BTreeSet<String>) -> Option<String> {
    if let Some(r) = path.strip_prefix("crate::") {
        return Some(r.to_string());
    }
    let mut base: Vec<&str> = if module.is_empty() {
        Vec::new()
    } else {
        module.split("::").collect()
    };
    let mut rest = path;
    let mut relative = false;
    loop {
        if let Some(r) = rest.strip_prefix("super::") {
            base.pop();
            rest = r;
            relative = true;
        } else if let Some(r) = rest.strip_prefix("self::") {
            rest = r;
            relative = true;
        } else {
            break;
        }
    }
    let joined = |r: &str| {
        if base.is_empty() {
            r.to_string()
        } else {
            format!("{}::{r}", base.join("::"))
        }
    };
    let first = rest.split("::").next().unwrap_or("");
    // `use child::x` in a module names its own child (2018 paths)
    if relative || modules.contains(&joined(first)) {
        Some(joined(rest))
    } else {
        None
    }
}

/// The modules a file's code refers to (paths resolved to the longest
/// module that exists; its own children left out).
fn references(module: &str, code: &str, modules: &BTreeSet<String>) -> BTreeSet<String> {
    let mut paths = Vec::new();
    // use statements (a line that starts one, any visibility, possibly over
    // several lines)
    let lines: Vec<&str> = code.lines().collect();
    let mut i = 0;
    while i < lines.len() {
        let t = lines[i].trim_start();
        let t = match t.strip_prefix("pub") {
            Some(r) if r.starts_with('(') => r.split_once(')').map_or(r, |(_, after)| after).trim_start(),
            Some(r) if r.starts_with(' ') => r.trim_start(),
            _ => t,
        };
        i += 1;
        let Some(first) = t.strip_prefix("use ") else { continue };
        let mut tree = first.to_string();
        while !tree.contains(';') && i < lines.len() {
            tree.push(' ');
            tree.push_str(lines[i].trim());
            i += 1;
        }
        let tree: String = tree
            .split(';')
            .next()
            .unwrap()
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ");
        paths.extend(expand(&tree).iter().filter_map(|p| absolute(module, p, modules)));
    }
    // inline paths (`crate::a::f()`, `super::b::g()`), not inside another
    // identifier or path
    for start in ["crate::", "super::"] {
        for (i, _) in code.match_indices(start) {
            // `pub(in crate::x)` is a visibility, not a use
            let before = &code[..i];
            if before.ends_with("(in ")
                || before
                    .chars()
                    .last()
                    .is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':')
            {
                continue;
            }
            let tail: String = code[i..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                .collect();
            paths.extend(absolute(module, &tail, modules));
        }
    }
    paths
        .into_iter()
        .filter_map(|p| {
            let parts: Vec<&str> = p.split("::").filter(|s| !s.is_empty()).collect();
            (1..=parts.len())
                .rev()
                .map(|k| parts[..k].join("::"))
                .find(|m| modules.contains(m))
        })
        // a module's own children are its parts: the re-exports of a
        // `mod.rs` (`pub use output::render`) are its interface, not a layer
        // it builds on, while a child's use of its parent counts
        .filter(|m| m != module && !(module.is_empty() || m.starts_with(&format!("{module}::"))))
        .collect()
}

/// The module graph of `src/`.
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut all = Vec::new();
    files(&src, &mut all);
    let modules: BTreeSet<String> = all
        .iter()
        .map(|f| module_of(&src, f))
        .filter(|m| !m.is_empty())
        .collect();
    all.iter()
        .map(|f| {
            let m = module_of(&src, f);
            let refs = references(&m, &code(&std::fs::read_to_string(f).unwrap()), &modules);
            (m, refs)
        })
        .filter(|(m, _)| !m.is_empty())
        .collect()
}

/// The import circles: strongly connected components of more than one
/// module (Tarjan), each sorted.
fn circles(g: &BTreeMap<String, BTreeSet<String>>) -> BTreeSet<Vec<String>> {
    struct Tarjan<'a> {
        g: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        out: BTreeSet<Vec<String>>,
    }
    impl<'a> Tarjan<'a> {
        fn visit(&mut self, v: &'a str) {
            let n = self.index.len();
            self.index.insert(v, n);
            self.low.insert(v, n);
            self.stack.push(v);
            self.on.insert(v);
            for w in self.g.get(v).into_iter().flatten() {
                let w = w.as_str();
                if !self.g.contains_key(w) {
                    continue;
                }
                if !self.index.contains_key(w) {
                    self.visit(w);
                    let l = self.low[v].min(self.low[w]);
                    self.low.insert(v, l);
                } else if self.on.contains(w) {
                    let l = self.low[v].min(self.index[w]);
                    self.low.insert(v, l);
                }
            }
            if self.low[v] == self.index[v] {
                let mut c = Vec::new();
                loop {
                    let w = self.stack.pop().unwrap();
                    self.on.remove(w);
                    c.push(w.to_string());
                    if w == v {
                        break;
                    }
                }
                if c.len() > 1 {
                    c.sort();
                    self.out.insert(c);
                }
            }
        }
    }
    let mut t = Tarjan {
        g,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        out: BTreeSet::new(),
    };
    for v in g.keys() {
        if !t.index.contains_key(v.as_str()) {
            t.visit(v);
        }
    }
    t.out
}

fn top(m: &str) -> &str {
    m.split("::").next().unwrap()
}

/// The reader itself, on snippets: braces, `super::` (repeated), a child
/// module's name, visibilities, inline paths, comments, a `#[cfg(test)]`
/// item and the test module.
#[test]
fn the_reader_resolves_every_kind_of_reference() {
    let modules: BTreeSet<String> = ["a", "a::b", "a::b::k", "a::c", "d", "d::e", "f", "g"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let code_text = code(
        "use crate::d::{e::X, Y};\nuse super::c::Z as W;\n// use crate::nothing;\nfn f() { crate::d::e::g(); }\n\
         #[cfg(test)]\nuse crate::g::T;\npub(in crate::a) use k::V;\nfn h() { super::super::f::x(); }\n\
         use std::fmt;\n#[cfg(test)]\nmod tests { use crate::a::c; }\n",
    );
    let refs = references("a::b", &code_text, &modules);
    // a::b::k (`use k::V`) is a::b's own child: a part, not a dependency
    let want: BTreeSet<String> = ["d::e", "d", "a::c", "f"].iter().map(|s| s.to_string()).collect();
    assert_eq!(refs, want);
    let g: BTreeMap<String, BTreeSet<String>> =
        [("a", vec!["b"]), ("b", vec!["c"]), ("c", vec!["a"]), ("d", vec!["a"])]
            .into_iter()
            .map(|(k, v)| (k.to_string(), v.into_iter().map(String::from).collect()))
            .collect();
    let want: BTreeSet<Vec<String>> = [vec!["a".to_string(), "b".into(), "c".into()]].into_iter().collect();
    assert_eq!(circles(&g), want);
}

/// No import circle: every module refers only to modules that do not refer
/// back to it, directly or through others.
#[test]
fn no_import_circle() {
    let g = graph();
    assert!(g.len() > 50, "the reader found only {} modules", g.len());
    let found = circles(&g);
    assert!(
        found.is_empty(),
        "import circles (modules that refer to each other, directly or through others): {found:?}"
    );
}

/// The numerics do not know the outputs: no module of the optimiser, the
/// explorers, the workspace, the kernels or the per-pose layer refers to a
/// report, a figure, a plot, an export or the CLI.
#[test]
fn the_numerics_do_not_import_the_outputs() {
    let numerics = ["optimise", "explore", "workspace", "kernel", "pose"];
    let outputs = ["report", "figures", "plot", "export", "cli"];
    let found: BTreeSet<(String, String)> = graph()
        .into_iter()
        .filter(|(m, _)| numerics.contains(&top(m)))
        .flat_map(|(m, refs)| {
            refs.into_iter()
                .filter(|r| outputs.contains(&top(r)))
                .map(move |r| (m.clone(), r))
        })
        .collect();
    assert_eq!(found, BTreeSet::new(), "(module, output module it refers to)");
}
