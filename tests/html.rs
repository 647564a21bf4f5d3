//! `cspr html` end to end, in a real headless browser (issue 10): the page of
//! a report made by `cspr optimise designs/prototype-mm-opt.json` renders
//! in Chromium without console errors, its DOM has the design name, every
//! metric value, every section and every image, it names no URL, and its
//! screenshot is not blank. Needs the Debian package `chromium` (`make
//! browser` installs it; `make test` depends on that): without it these
//! tests fail, naming the package.

mod common;
use common::{browse, manifest, read_json, run, text};

use std::path::{Path, PathBuf};

use cspr::export::html::number;
use serde_json::Value;
use tempfile::TempDir;

/// The lines of Chromium's log that report the page's console (script
/// errors, failed loads, console.* calls): none is expected.
fn console_lines(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| l.contains(":CONSOLE") || l.contains("Uncaught") || l.contains("net::ERR"))
        .collect()
}

/// Optimise `spec` into `dir/NAME.json` (with plots) and make `dir/NAME.html`.
fn report_and_page(dir: &Path, spec: &Path, name: &str) -> (PathBuf, PathBuf) {
    let report = dir.join(format!("{name}.json"));
    let o = run(&[
        "optimise".as_ref(),
        spec.as_os_str(),
        "--out".as_ref(),
        report.as_os_str(),
    ]);
    assert!(o.status.success(), "optimise: {}", text(&o.stderr));
    let page = dir.join(format!("{name}.html"));
    let o = run(&["html".as_ref(), report.as_os_str(), "--out".as_ref(), page.as_os_str()]);
    assert!(o.status.success(), "html: {}", text(&o.stderr));
    (report, page)
}

/// A number of a report as the page writes it.
fn shown(v: &Value) -> String {
    match v {
        Value::Null => "n/a".into(),
        Value::Number(n) if n.is_u64() || n.is_i64() => n.to_string(),
        Value::Number(n) => number(n.as_f64().unwrap()),
        other => panic!("not a number: {other}"),
    }
}

/// Every metric of `metrics` as (dotted path, value), as the page lists them.
fn metric_leaves(v: &Value, prefix: &str, out: &mut Vec<(String, Value)>) {
    for (k, x) in v.as_object().unwrap() {
        if k.ends_with("_at") || k == "position" {
            continue;
        }
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match x {
            Value::Object(o) if o.contains_key("position") => out.push((format!("{path}.value"), o["value"].clone())),
            Value::Object(_) => metric_leaves(x, &path, out),
            _ => out.push((path, x.clone())),
        }
    }
}

/// The metric rows with a position, as (row path, path of the position):
/// `X` with a sibling `X_at`, and `X.value` of an object with `position`.
fn metric_positions(v: &Value, prefix: &str, out: &mut Vec<(String, String)>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    let o = v.as_object().unwrap();
    for (k, x) in o {
        if k.ends_with("_at") || k == "position" {
            continue;
        }
        match x {
            Value::Object(inner) if inner.contains_key("position") => {
                out.push((join(&format!("{k}.value")), join(&format!("{k}.position"))))
            }
            Value::Object(_) => metric_positions(x, &join(k), out),
            _ if o.contains_key(&format!("{k}_at")) => out.push((join(k), join(&format!("{k}_at")))),
            _ => {}
        }
    }
}

/// A dotted path as a JSON pointer.
fn pointer(path: &str) -> String {
    path.split('.').map(|p| format!("/{p}")).collect()
}

/// The text of an HTML fragment: tags dropped, entities decoded.
fn cell_text(html: &str) -> String {
    let mut out = String::new();
    let mut in_tag = false;
    for ch in html.chars() {
        match ch {
            '<' => in_tag = true,
            '>' => in_tag = false,
            c if !in_tag => out.push(c),
            _ => {}
        }
    }
    out.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&#39;", "'")
        .replace("&nbsp;", " ")
        .replace("&amp;", "&")
}

/// The body rows of the table in `<section id="ID">` of a DOM, as cell texts.
fn table_rows(dom: &str, id: &str) -> Vec<Vec<String>> {
    let head = format!("<section id=\"{id}\">");
    let start = dom.find(&head).unwrap_or_else(|| panic!("no section {id}"));
    let section = &dom[start..start + dom[start..].find("</section>").unwrap()];
    let body = &section[section.find("<tbody>").unwrap_or_else(|| panic!("{id}: no table"))..];
    let body = &body[..body.find("</tbody>").unwrap()];
    body.split("<tr>")
        .skip(1)
        .map(|row| {
            row.split("<td")
                .skip(1)
                .map(|c| cell_text(&c[c.find('>').unwrap() + 1..c.find("</td>").unwrap()]))
                .collect()
        })
        .collect()
}

/// A report value as the page writes it in a cell: null "n/a", booleans
/// yes / no, a position "(x, y, z)", strings as they are.
fn cell(v: Option<&Value>) -> String {
    match v {
        None | Some(Value::Null) => "n/a".into(),
        Some(Value::Bool(b)) => if *b { "yes" } else { "no" }.into(),
        Some(Value::String(s)) => s.clone(),
        Some(Value::Array(a)) => format!("({})", a.iter().map(|x| cell(Some(x))).collect::<Vec<_>>().join(", ")),
        Some(n) => shown(n),
    }
}

/// The unit column of a metric row, from the report's `units` (the
/// README's table of the workspace summary: counts in points, fractions and
/// clearances dimensionless).
fn metric_unit(path: &str, units: &Value) -> String {
    let u = |k: &str| units[k].as_str().unwrap().to_string();
    match path.split('.').next().unwrap() {
        "sigma_p" | "worst_sigma_p" => u("sigma_p"),
        "sigma_r" | "worst_sigma_r" => u("sigma_r"),
        "sew_volume" => u("volume"),
        "min_tension_margin" => u("tension"),
        "sew_fraction" | "min_det_m_sup" | "min_pi_a_ratio" => "1".into(),
        "points" | "in_sew" | "wrench_feasible" | "unsolved" | "singular" => "points".into(),
        "min_cable_distance" => u("length"),
        "min_cable_distance_cables" | "crossing_cables" => "cables (1-based)".into(),
        "interference_free" => String::new(),
        other => panic!("a metric the README gives no unit: {other}"),
    }
}

/// Rows keyed by their first cell; every key once.
fn keyed(rows: Vec<Vec<String>>, id: &str) -> std::collections::BTreeMap<String, Vec<String>> {
    let n = rows.len();
    let map: std::collections::BTreeMap<String, Vec<String>> = rows.into_iter().map(|r| (r[0].clone(), r)).collect();
    assert_eq!(map.len(), n, "{id}: a row twice");
    map
}

/// The rows of table `id` are `want`: row by row, then none extra.
fn same_rows(dom: &str, id: &str, want: &std::collections::BTreeMap<String, Vec<String>>) {
    let got = keyed(table_rows(dom, id), id);
    for (key, row) in want {
        assert_eq!(
            got.get(key),
            Some(row),
            "table {id}, row {key}: the page (left) vs the report (right)"
        );
    }
    let extra: Vec<&String> = got.keys().filter(|k| !want.contains_key(*k)).collect();
    assert!(extra.is_empty(), "table {id}: rows the report has not: {extra:?}");
}

/// Every cell of every table of the page against the report field it
/// stands for: parameters, metrics (initial, optimum, unit, where at the
/// optimum), robustness, constraints and starts; no row missing, none extra.
fn every_table_cell_is_its_report_field(dom: &str, r: &Value) {
    type Rows = std::collections::BTreeMap<String, Vec<String>>;
    let unit = r["unit"].as_str().unwrap();
    // parameters
    let mut want = Rows::new();
    for (name, v) in r["parameters"].as_object().unwrap() {
        let free = r["free_parameters"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["name"] == *name);
        let last = name.rsplit('.').next().unwrap();
        let deg = ["rotation", "angle", "azimuth", "elevation"]
            .iter()
            .any(|w| last.contains(w));
        let bound = |k: &str| free.map_or("fixed".to_string(), |p| cell(Some(&p[k])));
        let at_bound = free.and_then(|p| p["at_bound"].as_str()).unwrap_or("").to_string();
        let row = vec![
            name.clone(),
            cell(r["initial_parameters"].get(name)),
            cell(Some(v)),
            if deg { "deg".into() } else { unit.to_string() },
            bound("min"),
            bound("max"),
            at_bound,
        ];
        want.insert(name.clone(), row);
    }
    same_rows(dom, "parameters", &want);
    // metrics: the objective's terms, then every metric of the summary
    let mut want = Rows::new();
    for key in [
        "objective",
        "cost",
        "sigma_r",
        "sigma_p",
        "sigma_r_ratio",
        "sigma_p_ratio",
    ] {
        let path = format!("objective.{key}");
        let u = if key == "sigma_r" {
            r["units"]["sigma_r"].as_str().unwrap().to_string()
        } else {
            "1".into()
        };
        let row = vec![
            path.clone(),
            cell(r["objective"]["initial"].get(key)),
            cell(r["objective"]["optimum"].get(key)),
            u,
            String::new(),
        ];
        want.insert(path, row);
    }
    let mut leaves = Vec::new();
    metric_leaves(&r["metrics"], "", &mut leaves);
    let mut positions = Vec::new();
    metric_positions(&r["metrics"], "", &mut positions);
    for (path, v) in &leaves {
        let at = positions.iter().find(|(p, _)| p == path).map(|(_, at)| at);
        let row = vec![
            path.clone(),
            cell(r["initial_metrics"].pointer(&pointer(path))),
            cell(Some(v)),
            metric_unit(path, &r["units"]),
            at.map_or(String::new(), |at| cell(r["metrics"].pointer(&pointer(at)))),
        ];
        want.insert(path.clone(), row);
    }
    same_rows(dom, "metrics", &want);
    // robustness (only with the spec's section)
    if !r["robustness"].is_null() {
        let mut want = Rows::new();
        for (key, label, u) in [
            ("rotation", "statistic over the grid (first order)", "rad"),
            ("worst_at", "the worst grid point", unit),
            ("first_order", "there, first order", "rad"),
            ("nonlinear", "there by the direct kinematics", "rad"),
            ("ratio", "nonlinear / first order", "1"),
            ("unconverged", "direct-kinematics solves unconverged", "solves"),
        ] {
            let row = vec![
                label.to_string(),
                cell(r["robustness"]["initial"].get(key)),
                cell(r["robustness"]["optimum"].get(key)),
                u.to_string(),
            ];
            want.insert(label.to_string(), row);
        }
        same_rows(dom, "robustness", &want);
    } else {
        assert!(!dom.contains("id=\"robustness\""));
    }
    // constraints
    let mut want = Rows::new();
    for (name, c) in r["constraints"].as_object().unwrap() {
        let row = if c.is_null() {
            vec![name.clone(), "not set in the spec".into()]
        } else {
            let initial = &r["initial_constraints"][name];
            vec![
                name.clone(),
                format!(
                    "{}: value {} {}",
                    c["description"].as_str().unwrap(),
                    c["relation"].as_str().unwrap(),
                    cell(Some(&c["bound"]))
                ),
                cell(initial.get("value")),
                cell(Some(&c["value"])),
                c["unit"].as_str().unwrap().to_string(),
                cell(initial.get("holds")),
                cell(Some(&c["holds"])),
            ]
        };
        want.insert(name.clone(), row);
    }
    same_rows(dom, "constraints", &want);
    // starts
    let best = r["best_start"].as_u64().unwrap();
    let list = |v: &Value| v.as_array().unwrap().iter().map(shown).collect::<Vec<_>>().join(", ");
    let mut want = Rows::new();
    for s in r["trace"].as_array().unwrap() {
        let k = s["start"].as_u64().unwrap();
        let first = format!("{k}{}", if k == best { " (best)" } else { "" });
        let row = vec![
            first.clone(),
            list(&s["initial"]),
            list(&s["best"]),
            cell(Some(&s["cost"])),
            cell(Some(&s["iterations"])),
            cell(Some(&s["restarts"])),
            cell(Some(&s["evaluations"])),
            s["termination"].as_str().unwrap().to_string(),
        ];
        want.insert(first, row);
    }
    same_rows(dom, "starts", &want);
}

/// Decode standard base64 (independent of the encoder under test).
fn unbase64(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    } as u32;
    let b = s.trim_end_matches('=').as_bytes();
    let mut out = Vec::new();
    for chunk in b.chunks(4) {
        let n = chunk
            .iter()
            .enumerate()
            .fold(0u32, |n, (i, &c)| n | val(c) << (18 - 6 * i));
        out.extend_from_slice(&n.to_be_bytes()[1..chunk.len()]);
    }
    out
}

/// The PNGs of a page, decoded from their data URLs.
fn pngs(page: &str) -> Vec<Vec<u8>> {
    let head = "src=\"data:image/png;base64,";
    page.match_indices(head)
        .map(|(i, _)| {
            let rest = &page[i + head.len()..];
            unbase64(&rest[..rest.find('"').unwrap()])
        })
        .collect()
}

#[test]
fn the_page_renders_in_chromium_with_every_section_metric_and_image() {
    let dir = TempDir::new().unwrap();
    let (report, page) = report_and_page(dir.path(), &manifest("designs/prototype-mm-opt.json"), "prototype");
    let r = read_json(&report);
    let html = std::fs::read_to_string(&page).unwrap();
    for bad in ["http:", "https:", "<script", "<link", "@import", "url("] {
        assert!(!html.contains(bad), "the page has {bad}: it must be self-contained");
    }
    let (dom, stderr) = browse(&page, &["--dump-dom"]);
    assert!(dom.contains("</html>"), "no DOM from chromium: {stderr}");
    assert_eq!(console_lines(&stderr), Vec::<&str>::new(), "console errors");
    for bad in ["http:", "https:"] {
        assert!(!dom.contains(bad), "the DOM names a URL ({bad})");
    }
    // the design name, in the heading and the title
    let name = r["name"].as_str().unwrap();
    assert!(
        dom.contains(&format!("<h1 id=\"design-name\">{name}</h1>")),
        "no heading"
    );
    assert!(dom.contains(&format!("<title>{name}: cspr design report</title>")));
    for id in [
        "summary",
        "parameters",
        "metrics",
        "constraints",
        "starts",
        "layout",
        "maps",
        "profile",
        "convergence",
    ] {
        assert!(dom.contains(&format!("id=\"{id}\"")), "no section {id}");
    }
    assert!(!dom.contains("id=\"pareto\""), "a Pareto section without a front");
    // every cell of every table is the report field it stands for
    every_table_cell_is_its_report_field(&dom, &r);
    // the fixture tells initial from optimum in the "where" column too
    let mut positions = Vec::new();
    metric_positions(&r["metrics"], "", &mut positions);
    assert!(
        positions
            .iter()
            .any(
                |(path, at)| r["initial_metrics"].pointer(&pointer(at)) != r["metrics"].pointer(&pointer(at))
                    && !path.is_empty()
            ),
        "every position of the fixture's optimum is the initial design's: {positions:?}"
    );
    assert!(dom.contains(r["spec"]["sha256"].as_str().unwrap()));
    // three inline SVGs (layout, profile, convergence), twelve PNG maps (four
    // quantities at three heights, mid-height first): the very bytes `cspr
    // optimise` wrote beside the report
    assert_eq!(dom.matches("<svg ").count(), 3);
    assert_eq!(dom.matches("<img ").count(), 12);
    let maps = pngs(&dom);
    assert_eq!(maps.len(), 12);
    let plots = report.with_extension("");
    let mut files = vec!["sigma_r.png", "sigma_p.png", "tension_margin.png", "cable_distance.png"]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>();
    for suffix in ["_bottom", "_top"] {
        for q in ["sigma_r", "sigma_p", "tension_margin", "cable_distance"] {
            files.push(format!("{q}{suffix}.png"));
        }
    }
    // each caption states the height and the unit
    for (caption, z) in [
        ("mid-height of the task box", "-900"),
        ("bottom of the task box", "-1300"),
        ("top of the task box", "-500"),
    ] {
        assert!(
            dom.contains(&format!("z = {z} mm ({caption})")),
            "no caption at {caption}"
        );
    }
    assert!(dom.contains("The tension margin (N, linear colour scale)"));
    assert!(dom.contains("The smallest distance between two cables (mm, linear colour scale)"));
    for (png, file) in maps.iter().zip(&files) {
        assert_eq!(
            png,
            &std::fs::read(plots.join(file)).unwrap(),
            "{file} differs from optimise's"
        );
        let img = image::load_from_memory(png).unwrap();
        assert!(img.width() >= 500 && img.height() >= 400);
    }
    // the screenshot shows something, including the colour maps
    let shot = dir.path().join("shot.png");
    let (_, stderr) = browse(
        &page,
        &[
            "--window-size=1200,6000",
            "--hide-scrollbars",
            &format!("--screenshot={}", shot.display()),
        ],
    );
    assert_eq!(console_lines(&stderr), Vec::<&str>::new(), "console errors");
    let img = image::open(&shot).unwrap().to_rgb8();
    let total = (img.width() * img.height()) as usize;
    let (mut ink, mut colour) = (0usize, 0usize);
    let mut seen = std::collections::HashSet::new();
    for p in img.pixels() {
        let [r, g, b] = p.0;
        if r < 240 || g < 240 || b < 240 {
            ink += 1;
        }
        if r.max(g).max(b) - r.min(g).min(b) > 80 {
            colour += 1;
        }
        seen.insert(p.0);
    }
    assert!(
        ink * 20 > total,
        "the screenshot is nearly blank: {ink} of {total} pixels not white"
    );
    assert!(
        colour * 50 > total,
        "no colour maps on the screenshot: {colour} of {total} pixels coloured"
    );
    assert!(seen.len() > 1000, "{} colours only", seen.len());
}

#[test]
fn the_console_check_sees_script_errors() {
    // the negative control of the check above, with this Chromium
    let dir = TempDir::new().unwrap();
    let page = dir.path().join("bad.html");
    std::fs::write(
        &page,
        "<!DOCTYPE html><html><body><p>x</p><script>console.error('boom'); nosuchfunction();</script></body></html>",
    )
    .unwrap();
    let (_, stderr) = browse(&page, &["--dump-dom"]);
    let lines = console_lines(&stderr);
    assert!(lines.iter().any(|l| l.contains("boom")), "{stderr}");
    assert!(lines.iter().any(|l| l.contains("nosuchfunction")), "{stderr}");
}

#[test]
fn a_hostile_design_name_is_text_in_the_browser() {
    let dir = TempDir::new().unwrap();
    let mut spec = read_json(&manifest("designs/prototype-mm-opt.json"));
    let hostile = "<script>console.error('pwned')</script><img src=x onerror=alert(1)> & co";
    spec["name"] = hostile.into();
    spec["optimiser"]["starts"] = 1.into();
    let spec_path = common::write_json(dir.path(), "hostile-opt.json", &spec);
    let (_, page) = report_and_page(dir.path(), &spec_path, "hostile");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(!html.contains("<script") && !html.contains("<img src=x"));
    let (dom, stderr) = browse(&page, &["--dump-dom"]);
    assert_eq!(console_lines(&stderr), Vec::<&str>::new(), "the name ran as a script");
    assert!(!dom.contains("<script"));
    assert!(dom.contains(
        "<h1 id=\"design-name\">&lt;script&gt;console.error('pwned')&lt;/script&gt;&lt;img src=x onerror=alert(1)&gt; \
         &amp; co</h1>"
    ));
}

#[test]
fn the_page_is_deterministic_and_needs_no_plot_files() {
    let dir = TempDir::new().unwrap();
    let (report, page) = report_and_page(dir.path(), &manifest("designs/prototype-mm-opt.json"), "p");
    let first = std::fs::read(&page).unwrap();
    // the figures are re-rendered from the report: the plot files may go
    std::fs::remove_dir_all(report.with_extension("")).unwrap();
    let again = dir.path().join("again.html");
    let o = run(&["html".as_ref(), report.as_os_str(), "--out".as_ref(), again.as_os_str()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        first == std::fs::read(&again).unwrap(),
        "two pages of one report differ"
    );
    // a second optimisation (other timings) gives the same page
    let (_, page2) = report_and_page(dir.path(), &manifest("designs/prototype-mm-opt.json"), "p2");
    assert!(
        first == std::fs::read(&page2).unwrap(),
        "the page depends on the run's timings"
    );
}

#[test]
fn other_json_and_bad_outputs_are_refused() {
    let dir = TempDir::new().unwrap();
    let out = dir.path().join("x.html");
    for (input, says) in [
        ("designs/prototype-mm-opt.json", "found an optimisation spec"),
        ("designs/prototype-mm.json", "found a design spec"),
    ] {
        let o = run(&[
            "html".as_ref(),
            manifest(input).as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        assert_eq!(o.status.code(), Some(1), "{input}");
        let e = text(&o.stderr);
        assert!(
            e.contains("not an optimise report") && e.contains("cspr optimise") && e.contains(says),
            "{e}"
        );
        assert!(!out.exists());
    }
    // another command's report
    let ws = dir.path().join("ws.json");
    let o = run(&[
        "workspace".as_ref(),
        manifest("designs/prototype-mm.json").as_os_str(),
        "--n".as_ref(),
        "3,3,3".as_ref(),
        "--out".as_ref(),
        ws.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = run(&["html".as_ref(), ws.as_os_str(), "--out".as_ref(), out.as_os_str()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("the report of another cspr command"),
        "{}",
        text(&o.stderr)
    );
    // the output may not be the input; --out is required
    let o = run(&["html".as_ref(), ws.as_os_str(), "--out".as_ref(), ws.as_os_str()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let o = run(&["html", "r.json"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("--out"));
}

/// With `--pareto` the page shows the front of the same spec in its own
/// section, rendered in the browser; a front of another spec is refused.
#[test]
fn a_pareto_front_of_the_same_spec_is_shown() {
    let dir = TempDir::new().unwrap();
    let spec = manifest("designs/frame-radius-mm-opt.json");
    let (report, plain) = report_and_page(dir.path(), &spec, "radius");
    let front = dir.path().join("front.json");
    let o = run(&[
        "pareto".as_ref(),
        spec.as_os_str(),
        "--points=4".as_ref(),
        "--out".as_ref(),
        front.as_os_str(),
    ]);
    assert!(o.status.success(), "pareto: {}", text(&o.stderr));
    let page = dir.path().join("with-front.html");
    let o = run(&[
        "html".as_ref(),
        report.as_os_str(),
        "--pareto".as_ref(),
        front.as_os_str(),
        "--out".as_ref(),
        page.as_os_str(),
    ]);
    assert!(o.status.success(), "html --pareto: {}", text(&o.stderr));
    let (with, without) = (
        std::fs::read_to_string(&page).unwrap(),
        std::fs::read_to_string(&plain).unwrap(),
    );
    assert!(!without.contains("id=\"pareto\""));
    assert_eq!(with.matches("<svg").count(), without.matches("<svg").count() + 1);
    let (dom, stderr) = browse(&page, &["--dump-dom"]);
    assert!(
        dom.contains("<section id=\"pareto\">") && dom.contains("Pareto front of mean sigma_r"),
        "{dom:.300}"
    );
    assert!(console_lines(&stderr).is_empty(), "{stderr}");
    // the front of another spec
    let other = dir.path().join("other.json");
    let o = run(&[
        "pareto".as_ref(),
        manifest("designs/prototype-mm-opt.json").as_os_str(),
        "--points=2".as_ref(),
        "--out".as_ref(),
        other.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = run(&[
        "html".as_ref(),
        report.as_os_str(),
        "--pareto".as_ref(),
        other.as_os_str(),
        "--out".as_ref(),
        page.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("give the front of the same spec"),
        "{}",
        text(&o.stderr)
    );
    // the same name, another spec (its weights changed): refused by digest
    let mut changed: Value = serde_json::from_str(&std::fs::read_to_string(&spec).unwrap()).unwrap();
    changed["objective"]["weights"]["sigma_p"] = serde_json::json!(2.0);
    let changed_path = dir.path().join("changed.json");
    std::fs::write(&changed_path, serde_json::to_string_pretty(&changed).unwrap()).unwrap();
    let same_name = dir.path().join("same-name.json");
    let o = run(&[
        "pareto".as_ref(),
        changed_path.as_os_str(),
        "--points=2".as_ref(),
        "--out".as_ref(),
        same_name.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = run(&[
        "html".as_ref(),
        report.as_os_str(),
        "--pareto".as_ref(),
        same_name.as_os_str(),
        "--out".as_ref(),
        page.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("computed from another spec") && text(&o.stderr).contains("spec.sha256"),
        "{}",
        text(&o.stderr)
    );
}

/// A report with a `robustness` section shows it (settings, both designs'
/// first-order and nonlinear rotations, the worst point) in the browser; a
/// report without has no such section.
#[test]
fn the_robustness_section_is_shown() {
    let dir = TempDir::new().unwrap();
    let (report, page) = report_and_page(
        dir.path(),
        &manifest("designs/frame-radius-robust-mm-opt.json"),
        "robust",
    );
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let (dom, stderr) = browse(&page, &["--dump-dom"]);
    assert!(console_lines(&stderr).is_empty(), "{stderr}");
    assert!(dom.contains("<section id=\"robustness\">"), "{dom:.300}");
    every_table_cell_is_its_report_field(&dom, &r);
    assert!(dom.contains("Placement errors up to 0.5 mm") && dom.contains("bound 0.05 rad"));
    for design in ["initial", "optimum"] {
        for key in ["rotation", "first_order", "nonlinear", "ratio"] {
            let v = shown(&r["robustness"][design][key]);
            assert!(
                dom.contains(&format!("<td class=\"n\">{v}</td>")),
                "{design}.{key} = {v}"
            );
        }
    }
    let (_, plain) = report_and_page(dir.path(), &manifest("designs/frame-radius-mm-opt.json"), "plain");
    assert!(!std::fs::read_to_string(&plain).unwrap().contains("id=\"robustness\""));
}
