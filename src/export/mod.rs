//! CAD exports of a design (issue 10): a DXF drawing ([`dxf`]), an OpenSCAD
//! model ([`scad`]) and a cable table ([`csv`]), each a pure function from a
//! [`scene::Scene`] (a design placed at its platform position, with its task
//! box) to the file's bytes or text. `cspr export` writes them.

pub mod csv;
pub mod dxf;
pub mod scad;
pub mod scene;
