//! The cable table: one row per cable with its pair, its exit point a_i
//! (frame) and its attachment point b_i (platform frame, relative to P), in
//! the design unit, shortest round-trip numbers.

use crate::design::Design;
use crate::spec::fmt_num;

use super::scene::PAIRS;

/// The header row, the unit in every length column's name.
pub fn header(unit: crate::spec::Unit) -> String {
    let u = unit.symbol();
    let mut cols = vec!["cable".to_string(), "pair".to_string()];
    for point in ["a", "b"] {
        for axis in ["x", "y", "z"] {
            cols.push(format!("{point}_{axis}_{u}"));
        }
    }
    cols.join(",")
}

/// The pair (1 to 3) of cable `i` (zero-based).
pub fn pair_of(i: usize) -> usize {
    PAIRS.iter().position(|&(p, q)| p == i || q == i).map_or(0, |k| k + 1)
}

/// The whole table: the header, then cables 1 to 6, each line ending in `\n`.
pub fn cables_csv(design: &Design) -> String {
    let mut out = header(design.unit());
    out.push('\n');
    for i in 0..6 {
        let (a, b) = (design.a()[i], design.b()[i]);
        let nums: Vec<String> = a.iter().chain(b.iter()).map(|&v| fmt_num(v)).collect();
        out.push_str(&format!("{},{},{}\n", i + 1, pair_of(i), nums.join(",")));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_row_per_cable_with_its_pair() {
        let d = crate::fixtures::reference_design(crate::design::Vec3::zeros());
        let t = cables_csv(&d);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 7);
        assert_eq!(
            lines[0],
            format!(
                "cable,pair,a_x_{u},a_y_{u},a_z_{u},b_x_{u},b_y_{u},b_z_{u}",
                u = d.unit()
            )
        );
        for (i, line) in lines[1..].iter().enumerate() {
            let f: Vec<&str> = line.split(',').collect();
            assert_eq!(f.len(), 8);
            assert_eq!(f[0], (i + 1).to_string());
            assert_eq!(f[1], (i / 2 + 1).to_string());
            let v: Vec<f64> = f[2..].iter().map(|x| x.parse().unwrap()).collect();
            for k in 0..3 {
                assert_eq!(v[k], d.a()[i][k]);
                assert_eq!(v[3 + k], d.b()[i][k]);
            }
        }
    }
}
