//! User text through every writer that copies it (issue 19): random
//! Unicode, control characters and each format's own syntax as a design's
//! name, from `cspr optimise` through `export` (DXF, SCAD, CSV), `html`,
//! `simulate` (a CSV log) and `trajectory`, and the SVG plots. Every output
//! is read back by its own parser (JSON by serde_json, SVG by an XML
//! parser, DXF by the `dxf` crate, the HTML page by Chromium, the SCAD model
//! by openscad, the log by `cspr trajectory`), and only the intended
//! entities are present: the same ones, in the same order, as for a plain
//! name; where the format carries the name, it reads back as written.

mod common;
use common::{browse, manifest, openscad, read_json, run, text, write_json};

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use serde_json::{json, Value};

/// The awkward characters (controls, line and paragraph separators,
/// non-characters, a combining mark, astral ones) and the fragments of the
/// formats' syntax a name is made of.
fn pieces() -> (Vec<char>, Vec<&'static str>) {
    let awkward = vec![
        '\n',
        '\r',
        '\t',
        '\0',
        '\u{1}',
        '\u{8}',
        '\u{b}',
        '\u{c}',
        '\u{1b}',
        '\u{7f}',
        '\u{85}',
        '\u{2028}',
        '\u{2029}',
        '\u{feff}',
        '\u{fffe}',
        '\u{ffff}',
        '\u{301}',
        '\u{1F600}',
        '\u{10FFFF}',
        'é',
        '°',
    ];
    let syntax = vec![
        "<",
        ">",
        "&",
        "\"",
        "'",
        ";",
        "{",
        "}",
        "(",
        ")",
        "\\",
        "/*",
        "*/",
        "//",
        "$fn=3;",
        "sphere(12345);",
        "<script>alert(1)</script>",
        "</title>",
        "<!--",
        "-->",
        "]]>",
        "&amp;",
        "&#0;",
        "\n0\nLINE\n",
        "\r\n  0\r\nEOF\r\n",
        "^J",
        "\\P",
        "%%c",
        ",",
        "#",
        "\"a\",\"b\"",
        "{\"x\":1}",
        "\\u0000",
    ];
    (awkward, syntax)
}

/// A piece of a name: any character, a control or otherwise awkward one,
/// or a fragment of one of the formats' syntax.
fn piece() -> impl Strategy<Value = String> {
    let (awkward, syntax) = pieces();
    prop_oneof![
        4 => any::<char>().prop_map(String::from),
        3 => prop::sample::select(awkward).prop_map(String::from),
        3 => prop::sample::select(syntax).prop_map(String::from),
        2 => "[a-zA-Z0-9 _-]{1,6}",
    ]
}

/// A design name: one to twelve pieces, not blank (a blank name is refused).
fn name() -> impl Strategy<Value = String> {
    prop::collection::vec(piece(), 1..12).prop_map(|v| {
        let mut s = v.concat();
        if s.trim().is_empty() {
            s.push('x');
        }
        s
    })
}

/// The files of one run of every writer for a design named `name`.
struct Outputs {
    report: Value,
    trajectory: Value,
    /// every SVG: the optimiser's plots and the trajectory plot
    svgs: Vec<PathBuf>,
    dxf: PathBuf,
    scad: PathBuf,
    cables_csv: Vec<u8>,
    log: String,
    html: PathBuf,
    /// what `cspr trajectory` said on stderr
    trajectory_stderr: String,
    /// what `cspr optimise` and `cspr sweep` said on stderr (their
    /// summaries name the design)
    optimise_stderr: String,
    sweep_stderr: String,
}

fn ok(args: &[&str]) -> String {
    let o = run(args);
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {e}");
    e
}

/// Optimise a small version of the shipped spec named `name` (same seed,
/// so the same design whatever the name), then run every writer on it.
fn outputs(dir: &Path, name: &str) -> Outputs {
    std::fs::create_dir_all(dir).unwrap();
    let mut spec = read_json(&manifest("designs/prototype-mm-opt.json"));
    spec["name"] = json!(name);
    spec["workspace"]["points_per_axis"] = json!([3, 3, 3]);
    spec["optimiser"] = json!({"method": "nelder-mead", "starts": 1, "max_iterations": 3, "seed": 1});
    let spec = write_json(dir, "spec.json", &spec);
    let p = |f: &str| dir.join(f).to_str().unwrap().to_string();
    let (report, plots) = (p("r.json"), p("plots"));
    let optimise_stderr = ok(&["optimise", spec.to_str().unwrap(), "--out", &report, "--plots", &plots]);
    for (format, out) in [("dxf", "r.dxf"), ("scad", "r.scad"), ("csv", "r.csv")] {
        ok(&["export", &report, "--format", format, "--out", &p(out)]);
    }
    ok(&["html", &report, "--out", &p("r.html")]);
    let sweep_stderr = ok(&[
        "sweep",
        spec.to_str().unwrap(),
        "--param",
        "frame_radius=1000:2000:2",
        "--out",
        &p("sweep.json"),
    ]);
    let log = p("log.csv");
    ok(&[
        "simulate",
        &report,
        "--from=0,0,-900",
        "--to=50,20,-950",
        "--duration",
        "1",
        "--rate",
        "10",
        "--out",
        &log,
    ]);
    let trajectory_stderr = ok(&[
        "trajectory",
        &report,
        "--log",
        &log,
        "--out",
        &p("t.json"),
        "--plot",
        &p("t.svg"),
    ]);
    let mut svgs: Vec<PathBuf> = std::fs::read_dir(dir.join("plots"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|f| f.extension().is_some_and(|x| x == "svg"))
        .collect();
    svgs.sort();
    svgs.push(dir.join("t.svg"));
    Outputs {
        report: read_json(&dir.join("r.json")),
        trajectory: read_json(&dir.join("t.json")),
        svgs,
        dxf: dir.join("r.dxf"),
        scad: dir.join("r.scad"),
        cables_csv: std::fs::read(dir.join("r.csv")).unwrap(),
        log: std::fs::read_to_string(&log).unwrap(),
        html: dir.join("r.html"),
        trajectory_stderr,
        optimise_stderr,
        sweep_stderr,
    }
}

/// A character XML 1.0 does not allow, escaped or not.
fn not_xml(c: char) -> bool {
    (c < ' ' && !matches!(c, '\t' | '\n' | '\r')) || matches!(c, '\u{FFFE}' | '\u{FFFF}')
}

/// The elements of an SVG in document order (names and attribute names),
/// read by an XML parser; every text and attribute value XML-legal.
fn svg_elements(path: &Path) -> Vec<String> {
    use xml::reader::{EventReader, XmlEvent};
    let bytes = std::fs::read(path).unwrap();
    let mut out = Vec::new();
    for e in EventReader::new(bytes.as_slice()) {
        match e.unwrap_or_else(|e| panic!("{}: not XML: {e}", path.display())) {
            XmlEvent::StartElement { name, attributes, .. } => {
                for a in &attributes {
                    assert!(!a.value.chars().any(not_xml), "{}: {:?}", path.display(), a.value);
                }
                let attrs: Vec<String> = attributes.iter().map(|a| a.name.local_name.clone()).collect();
                out.push(format!("{}[{}]", name.local_name, attrs.join(",")));
            }
            XmlEvent::Characters(t) | XmlEvent::CData(t) => {
                assert!(!t.chars().any(not_xml), "{}: {t:?}", path.display());
            }
            _ => {}
        }
    }
    out
}

/// The kinds of a DXF's entities in order, and its texts, read by the
/// `dxf` crate.
fn dxf_entities(path: &Path) -> (Vec<String>, Vec<String>) {
    use dxf::entities::EntityType;
    let d = dxf::Drawing::load_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut kinds = Vec::new();
    let mut texts = Vec::new();
    for e in d.entities() {
        let kind = format!("{:?}", e.specific);
        kinds.push(kind.split(['(', ' ', '{']).next().unwrap().to_string());
        match &e.specific {
            EntityType::Text(t) => texts.push(t.value.clone()),
            EntityType::MText(t) => texts.push(t.text.clone()),
            _ => {}
        }
    }
    (kinds, texts)
}

/// openscad's CSG tree of a .scad file: the geometry it describes, with
/// the comments gone.
fn csg(scad: &Path) -> String {
    let bin = openscad().expect("openscad is not installed: run `make openscad` (apt-get install -y openscad)");
    // a file of its own per call: tests running at once read the shared
    // plain model's tree, and one path beside it would be written by one
    // while the other reads it
    let out = tempfile::Builder::new().suffix(".csg").tempfile().unwrap();
    let o = std::process::Command::new(bin)
        .arg("-o")
        .arg(out.path())
        .arg(scad)
        .output()
        .unwrap();
    assert!(o.status.success(), "openscad {}: {}", scad.display(), text(&o.stderr));
    std::fs::read_to_string(out.path()).unwrap()
}

/// The tags of an HTML document as Chromium parsed it (its serialised DOM:
/// text is escaped there, so every `<` outside a quoted attribute value
/// starts a tag).
fn html_tags(page: &Path) -> Vec<String> {
    let (dom, _) = browse(page, &["--dump-dom"]);
    let mut tags = Vec::new();
    let mut chars = dom.chars().peekable();
    while let Some(c) = chars.next() {
        if c != '<' {
            continue;
        }
        let mut tag = String::new();
        let mut quote = None;
        for c in chars.by_ref() {
            match (quote, c) {
                (None, '>') => break,
                (None, '"' | '\'') => quote = Some(c),
                (Some(q), c) if c == q => quote = None,
                (None, c) if tag.len() < 64 && !c.is_whitespace() && !tag.contains(' ') => tag.push(c),
                (None, _) if !tag.ends_with(' ') && !tag.is_empty() => tag.push(' '),
                _ => {}
            }
        }
        tags.push(tag.split(' ').next().unwrap().to_string());
    }
    tags
}

/// The log's comment lines (before its header).
fn comment_lines(log: &str) -> Vec<&str> {
    log.lines().take_while(|l| !l.starts_with("t_s,")).collect()
}

fn plain() -> &'static (tempfile::TempDir, Outputs) {
    static PLAIN: std::sync::OnceLock<(tempfile::TempDir, Outputs)> = std::sync::OnceLock::new();
    PLAIN.get_or_init(|| {
        let dir = tempfile::TempDir::new().unwrap();
        let o = outputs(dir.path(), "plain");
        (dir, o)
    })
}

/// Every writer, one name: the outputs parse, their entities are the plain
/// name's, and the name reads back where the format carries it.
fn inert_in_every_writer(name: &str) -> Result<(), TestCaseError> {
    let (_keep, base) = plain();
    let dir = tempfile::TempDir::new().unwrap();
    let o = outputs(dir.path(), name);
    // JSON: the name as written
    prop_assert_eq!(&o.report["name"], &json!(name));
    prop_assert_eq!(&o.trajectory["design"], &json!(name));
    // SVG: the same elements and attributes, every character legal
    prop_assert_eq!(o.svgs.len(), base.svgs.len());
    for (svg, plain_svg) in o.svgs.iter().zip(&base.svgs) {
        prop_assert_eq!(svg_elements(svg), svg_elements(plain_svg), "{}", svg.display());
    }
    // DXF: the same entities; its title text has the name (characters
    // above U+FFFF and controls as [U+XXXX])
    let (kinds, texts) = dxf_entities(&o.dxf);
    let (plain_kinds, plain_texts) = dxf_entities(&base.dxf);
    prop_assert_eq!(kinds, plain_kinds);
    prop_assert_eq!(texts.len(), plain_texts.len());
    let shown: String = name
        .chars()
        .map(|c| {
            if c.is_control() || c as u32 > 0xFFFF {
                format!("[U+{:04X}]", c as u32)
            } else {
                c.to_string()
            }
        })
        .collect();
    let title = format!("cspr export of {shown} [mm]");
    prop_assert!(
        texts.iter().any(|t| t.starts_with(&title)),
        "{:?} in {:?}",
        title,
        texts
    );
    // SCAD: the name stays in its comment line; the geometry is the
    // plain name's
    let scad = std::fs::read_to_string(&o.scad).unwrap();
    let plain_scad = std::fs::read_to_string(&base.scad).unwrap();
    prop_assert_eq!(scad.lines().count(), plain_scad.lines().count());
    prop_assert_eq!(csg(&o.scad), csg(&base.scad));
    // CSV: the cable table carries no user text
    prop_assert_eq!(&o.cables_csv, &base.cables_csv);
    // the log: as many comment lines, each a comment; its design is
    // this one (no "simulated for another design" warning), every row read
    let (comments, plain_comments) = (comment_lines(&o.log), comment_lines(&base.log));
    prop_assert_eq!(comments.len(), plain_comments.len(), "{:?}", comments);
    prop_assert!(comments.iter().all(|l| l.starts_with("# ")), "{:?}", comments);
    prop_assert!(
        !o.trajectory_stderr.contains("simulated for"),
        "{}",
        o.trajectory_stderr
    );
    prop_assert_eq!(&o.trajectory["summary"]["rows"], &base.trajectory["summary"]["rows"]);
    // the terminal: no control character but the line ends, as many lines
    for (said, plain_said) in [
        (&o.optimise_stderr, &base.optimise_stderr),
        (&o.sweep_stderr, &base.sweep_stderr),
    ] {
        prop_assert!(!said.chars().any(|c| c.is_control() && c != '\n'), "{:?}", said);
        prop_assert_eq!(said.lines().count(), plain_said.lines().count(), "{}", said);
    }
    // HTML: the same tags, as Chromium parsed the page
    prop_assert_eq!(html_tags(&o.html), html_tags(&base.html));
    Ok(())
}

/// Every awkward character and every syntax fragment of `piece`, at once
/// (the random cases below draw a few of them each).
#[test]
fn every_awkward_piece_at_once_is_inert() {
    let (awkward, syntax) = pieces();
    let all: String = awkward.iter().collect::<String>() + &syntax.concat();
    inert_in_every_writer(&all).unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig {
        // each case runs every writer, Chromium and openscad once (3 s
        // here): a few by default, more in `make test-full`
        cases: 3,
        // the closure form cannot locate the crate root for a regressions
        // file; failing inputs are printed (shrunk) instead
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Every writer, any name (see `inert_in_every_writer`).
    #[test]
    fn user_text_is_inert_in_every_writer(name in name()) {
        inert_in_every_writer(&name)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 40,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// The same, with forty names (`make test-full`).
    #[test]
    #[ignore = "heavy: 40 runs of every writer (about two minutes); make test-full runs it"]
    fn user_text_is_inert_in_every_writer_many_names(name in name()) {
        inert_in_every_writer(&name)?;
    }
}
