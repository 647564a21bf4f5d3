//! Files made from a report for other tools and readers (issue 10): CAD
//! exports of a design, a DXF drawing ([`dxf`]), an OpenSCAD model ([`scad`])
//! and a cable table ([`csv`]), each a pure function from a
//! [`scene::Scene`] (a design placed at its platform position, with its task
//! box) to the file's bytes or text, written by `cspr export`; and the
//! one-page HTML report ([`html`]) of `cspr html`.

pub mod compare_page;
pub mod csv;
pub mod dxf;
pub mod html;
pub mod scad;
pub mod scene;

/// User text (a design's name) as one line for a comment in a file another
/// program parses: every control character (newlines, carriage returns,
/// tabs, NUL, ...), the Unicode line and paragraph separators and the
/// bidirectional embeddings, overrides and isolates (which reorder what a
/// terminal or editor shows) written as `\u{XXXX}`, and backslashes
/// doubled, so the text can end no comment and start no code.
pub fn one_line(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '\\' => out.push_str("\\\\"),
            c if c.is_control()
                || matches!(c, '\u{2028}' | '\u{2029}' | '\u{202A}'..='\u{202E}' | '\u{2066}'..='\u{2069}') =>
            {
                out.push_str(&format!("\\u{{{:04X}}}", c as u32));
            }
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn one_line_leaves_no_line_break_and_round_trips_the_rest() {
        let got = super::one_line("x\nsphere(12345);\r\t\u{0}a\\b\u{2028}\u{85}é😀");
        assert_eq!(
            got,
            "x\\u{000A}sphere(12345);\\u{000D}\\u{0009}\\u{0000}a\\\\b\\u{2028}\\u{0085}é😀"
        );
        assert!(!got.chars().any(|c| c.is_control()));
    }
}
