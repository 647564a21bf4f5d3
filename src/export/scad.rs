//! The OpenSCAD model: the exit points A_i as spheres, the cables as
//! cylinders from A_i to the platform's B_i = P + b_i, the platform as the
//! hull of its attachment points, the task box as a transparent cube; every
//! point a named variable in the design unit, so a CAD script can read them.
//!
//! The task box is a background object (`%`): shown see-through in the
//! preview, left out of a rendered STL (it is not a part).

use super::scene::{Scene, PAIRS};
use crate::design::Vec3;
use crate::spec::fmt_num;

/// Sphere radius at the points and cable radius, as fractions of the
/// design's scale.
const POINT_RADIUS: f64 = 0.01;
const CABLE_RADIUS: f64 = 0.003;

/// `v` (> 0) rounded to two significant digits.
fn two_digits(v: f64) -> f64 {
    let e = v.log10().floor() as i32 - 1;
    if e < 0 {
        // divide by an exact power of ten: 0.035, not 0.035000000000000003
        let k = 10f64.powi(-e);
        (v * k).round() / k
    } else {
        let k = 10f64.powi(e);
        (v / k).round() * k
    }
}

/// A point as an OpenSCAD vector `[x, y, z]`, shortest round-trip numbers.
pub fn vector(p: &Vec3) -> String {
    format!("[{}, {}, {}]", fmt_num(p.x), fmt_num(p.y), fmt_num(p.z))
}

/// A list of points as an OpenSCAD variable, one point a line with its name.
fn points_variable(name: &str, label: char, pts: &[Vec3; 6]) -> String {
    let mut out = format!("{name} = [\n");
    for (i, p) in pts.iter().enumerate() {
        let sep = if i < 5 { "," } else { "" };
        out.push_str(&format!("  {}{sep} // {label}{}\n", vector(p), i + 1));
    }
    out.push_str("];\n");
    out
}

/// The whole .scad file.
pub fn scad_text(s: &Scene) -> String {
    let d = s.design;
    let unit = d.unit();
    let mut out = String::new();
    out.push_str(&format!(
        "// cspr export: OpenSCAD model of the design \"{}\"\n",
        super::one_line(d.name())
    ));
    out.push_str(&format!(
        "// unit: {unit}; every length below is in {unit} (OpenSCAD has no unit of its own)\n"
    ));
    out.push_str(&format!("// {}\n", s.placement_note()));
    out.push_str(
        "// A: exit points A_1..A_6 (frame); b: attachment points b_1..b_6 relative to P;\n\
         // the platform's B_i = P + b_i; pairs (1,2), (3,4), (5,6) form the parallelograms\n\n",
    );
    out.push_str(&format!("unit = \"{unit}\";\n"));
    out.push_str(&points_variable("A", 'A', d.a()));
    out.push_str(&points_variable("b", 'b', d.b()));
    out.push_str(&format!("P = {};\n", vector(&s.platform)));
    let pairs: Vec<String> = PAIRS.iter().map(|(i, j)| format!("[{i}, {j}]")).collect();
    out.push_str(&format!(
        "pairs = [{}]; // zero-based cable indices\n",
        pairs.join(", ")
    ));
    if let Some((lo, hi)) = &s.task_box {
        out.push_str(&format!("box_min = {};\nbox_max = {};\n", vector(lo), vector(hi)));
    }
    out.push_str(&format!(
        "point_radius = {};\ncable_radius = {};\n$fn = 16;\n\n",
        fmt_num(two_digits(POINT_RADIUS * d.scale())),
        fmt_num(two_digits(CABLE_RADIUS * d.scale()))
    ));
    out.push_str(
        "// a cylinder of radius r from p to q\n\
         module cable(p, q, r) {\n\
         \x20 v = q - p;\n\
         \x20 translate(p) rotate([0, acos(v[2] / norm(v)), atan2(v[1], v[0])]) cylinder(h = norm(v), r = r);\n\
         }\n\n\
         // exit points\n\
         color(\"red\") for (i = [0:5]) translate(A[i]) sphere(r = point_radius);\n\
         // cables, A_i to B_i = P + b_i\n\
         color(\"steelblue\") for (i = [0:5]) cable(A[i], P + b[i], cable_radius);\n\
         // platform: the hull of its attachment points (its polygon, point_radius thick)\n\
         color(\"orange\") hull() for (i = [0:5]) translate(P + b[i]) sphere(r = point_radius);\n",
    );
    if s.task_box.is_some() {
        out.push_str(
            "// task box: transparent (background: in the preview, not in a rendered STL)\n\
             %translate(box_min) cube(box_max - box_min);\n",
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two significant digits, on both sides of 1 and at the digit
    /// boundaries (the radii the model draws).
    #[test]
    fn two_digits_keeps_two_significant_digits() {
        for (v, want) in [
            (12.53, 13.0),
            (3750.0, 3800.0),
            (0.0347, 0.035),
            (1.0, 1.0),
            (99.4, 99.0),
            (0.1049, 0.1),
            (7.0, 7.0),
        ] {
            assert_eq!(two_digits(v), want, "{v}");
        }
    }

    #[test]
    fn every_point_is_a_variable_row() {
        let d = crate::fixtures::reference_design(Vec3::zeros());
        let t = scad_text(&Scene::new(&d, Some((Vec3::repeat(-1.0), Vec3::repeat(1.0)))));
        for i in 0..6 {
            assert!(t.contains(&format!("  {}", vector(&d.a()[i]))), "A{}", i + 1);
            assert!(t.contains(&format!("// b{}", i + 1)));
        }
        assert!(t.contains("P = [0, 0, 0];"));
        assert!(t.contains("%translate(box_min) cube(box_max - box_min);"));
        let none = scad_text(&Scene::new(&d, None));
        assert!(!none.contains("box_min"));
    }
}
