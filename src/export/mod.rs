//! Files made from a report for other tools and readers (issue 10): CAD
//! exports of a design, a DXF drawing ([`dxf`]), an OpenSCAD model ([`scad`])
//! and a cable table ([`csv`]), each a pure function from a
//! [`scene::Scene`] (a design placed at its platform position, with its task
//! box) to the file's bytes or text, written by `cspr export`; and the
//! one-page HTML report ([`html`]) of `cspr html`.

pub mod csv;
pub mod dxf;
pub mod html;
pub mod scad;
pub mod scene;
