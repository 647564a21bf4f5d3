//! The side-by-side page of `cspr compare --html`: one table per section
//! of [`crate::report::compare::SECTIONS`], a column per report and one per
//! difference from the first, the rows that differ marked.

use maud::{html, Markup, PreEscaped, DOCTYPE};
use serde_json::Value;

use super::html::{number, STYLE};
use crate::report::compare::{CompareReport, SECTIONS};

/// Extra style: rows that differ.
const DIFF_STYLE: &str = "tr.d td{background:#fff6d6}td.same{color:#888}";

fn cell(v: &Value) -> Markup {
    match v {
        Value::Number(n) => html! { td class="n" { (number(n.as_f64().unwrap_or(f64::NAN))) } },
        Value::Bool(b) => html! { td { @if *b { span class="ok" { "yes" } } @else { span class="bad" { "no" } } } },
        Value::Null => html! { td class="same" { "none" } },
        Value::String(s) => html! { td { (s) } },
        Value::Array(a) => {
            let parts: Vec<String> = a
                .iter()
                .map(|x| x.as_f64().map_or_else(|| x.to_string(), number))
                .collect();
            html! { td class="n" { "(" (parts.join(", ")) ")" } }
        }
        Value::Object(_) => html! { td { (v.to_string()) } },
    }
}

/// The page.
pub fn compare_html(c: &CompareReport) -> String {
    let names: Vec<String> = c.reports.iter().map(|r| format!("{} ({})", r.name, r.file)).collect();
    let page = html! {
        (DOCTYPE) "\n"
        html lang="en" {
            "\n" head {
                "\n" meta charset="utf-8";
                "\n" meta name="generator" content={ (c.tool.name) " " (c.tool.version) };
                "\n" title { "cspr comparison: " (names.join(" vs ")) }
                "\n" style { (PreEscaped(STYLE)) (PreEscaped(DIFF_STYLE)) }
                "\n"
            }
            "\n" body {
                "\n" h1 { "Comparison of " (c.reports.len()) " designs" }
                p { (c.differing) " of " (c.rows.len()) " values differ (marked); differences are each design's value minus design 1's. Unit: " (c.unit.symbol()) "." }
                table {
                    tr { th { "#" } th { "design" } th { "file" } th { "family" } th { "feasible" } th { "converged" } }
                    @for (i, r) in c.reports.iter().enumerate() {
                        tr {
                            td { (i + 1) } td { (r.name) } td { code { (r.file) } } td { (r.family) }
                            (cell(&Value::Bool(r.feasible))) (cell(&Value::Bool(r.converged)))
                        }
                    }
                }
                @for (section, what) in SECTIONS {
                    "\n" section id=(section) {
                        h2 { (section) } p { (what) }
                        table {
                            tr {
                                th { "key" } th { "unit" }
                                @for i in 1..=c.reports.len() { th { "design " (i) } }
                                @for i in 2..=c.reports.len() { th { "\u{394} " (i) } }
                            }
                            @for row in c.rows.iter().filter(|r| r.section == section) {
                                tr class=[row.differs.then_some("d")] {
                                    td { code { (row.key) } } td { (row.unit) }
                                    @for v in &row.values { (cell(v)) }
                                    @for d in row.difference.iter().skip(1) {
                                        @match d {
                                            Some(d) => td class="n" { (number(*d)) },
                                            None => td class="same" { "" },
                                        }
                                    }
                                }
                            }
                        }
                    }
                }
            }
            "\n"
        }
        "\n"
    };
    page.into_string()
}
