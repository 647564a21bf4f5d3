//! Sensitivities along a vertical line (the paper's Fig. 3) and their minima.
//!
//! sigma_p(z) and sigma_r(z) are maxima of smooth functions over sign
//! vectors, so their minima are usually kinks where two maximisers cross:
//! derivative-based searches stall there. The minimum is bracketed on the
//! samples and then narrowed by golden-section search, which needs only that
//! the function is unimodal inside the bracket, down to 1e-9 relative in z.

use crate::defaults::PROFILE_MINIMUM_TOL;
use rayon::prelude::*;
use serde::Serialize;

use crate::design::{Design, Vec3};
use crate::pose::{evaluate, PoseResult, Singularity};

/// One sample of a profile. Indices are null where infinite.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProfilePoint {
    /// height of P, design unit
    pub z: f64,
    /// sigma_p
    pub sigma_p: Option<f64>,
    /// sigma_p from rows x, y
    pub sigma_p_xy: Option<f64>,
    /// sigma_p from row z
    pub sigma_p_z: Option<f64>,
    /// sigma_r, rad per unit
    pub sigma_r: Option<f64>,
    /// sigma_r from rows x, y
    pub sigma_r_xy: Option<f64>,
    /// sigma_r from row z
    pub sigma_r_z: Option<f64>,
    /// in the static equilibrium workspace
    pub in_sew: bool,
    /// null, "actuation" or "constraint"
    pub singularity: Option<Singularity>,
    /// det(M_sup) (eq. 7a), dimensionless and signed: it changes sign where
    /// the line crosses plane Pi between two samples
    pub det_m_sup: f64,
    /// pi_A (eq. 7b), unit^3, signed: it changes sign where the line
    /// crosses quadric Sigma
    pub pi_a: f64,
}

/// Where an index is smallest along the line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Minimum {
    /// height, design unit
    pub z: f64,
    /// the index there
    pub value: f64,
    /// the smallest sample is the first or the last one and the search did
    /// not move off it: the index may keep falling beyond the sampled
    /// interval, so this is the interval's minimum, not the line's
    pub at_interval_end: bool,
    /// P at `z` is in the static equilibrium workspace
    pub in_sew: bool,
}

/// A sampled profile and its located minima.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct Profile {
    /// x of the line, design unit
    pub x: f64,
    /// y of the line, design unit
    pub y: f64,
    /// samples from z_min to z_max inclusive
    pub points: Vec<ProfilePoint>,
    /// smallest sigma_p (null when it is nowhere finite)
    pub minimum_sigma_p: Option<Minimum>,
    /// smallest sigma_r (null when it is nowhere finite)
    pub minimum_sigma_r: Option<Minimum>,
}

fn sample(r: &PoseResult) -> ProfilePoint {
    let p = r.position_indices.as_ref();
    let q = r.rotation_indices.as_ref();
    ProfilePoint {
        z: r.position.z,
        sigma_p: p.map(|x| x.sigma),
        sigma_p_xy: p.map(|x| x.sigma_xy),
        sigma_p_z: p.map(|x| x.sigma_z),
        sigma_r: q.map(|x| x.sigma),
        sigma_r_xy: q.map(|x| x.sigma_xy),
        sigma_r_z: q.map(|x| x.sigma_z),
        in_sew: r.in_sew,
        singularity: r.singularity(),
        det_m_sup: r.det_m_sup,
        pi_a: r.pi_a,
    }
}

/// Sample `n >= 2` heights from `z0` to `z1` at (x, y) and locate the minima.
pub fn profile(design: &Design, x: f64, y: f64, z0: f64, z1: f64, n: usize) -> Profile {
    let n = n.max(2);
    let zs: Vec<f64> = (0..n).map(|i| crate::workspace::grid::linspace(z0, z1, n, i)).collect();
    let points: Vec<ProfilePoint> = zs
        .par_iter()
        .map(|&z| sample(&evaluate(design, &Vec3::new(x, y, z))))
        .collect();
    let at = |z: f64| evaluate(design, &Vec3::new(x, y, z));
    let sp = |z: f64| at(z).position_indices.map_or(f64::INFINITY, |i| i.sigma);
    let sr = |z: f64| at(z).rotation_indices.map_or(f64::INFINITY, |i| i.sigma);
    let in_sew = |z: f64| at(z).in_sew;
    let scale = z0.abs().max(z1.abs()).max((z1 - z0).abs());
    let vals_p: Vec<f64> = points.iter().map(|p| p.sigma_p.unwrap_or(f64::INFINITY)).collect();
    let vals_r: Vec<f64> = points.iter().map(|p| p.sigma_r.unwrap_or(f64::INFINITY)).collect();
    Profile {
        x,
        y,
        minimum_sigma_p: locate_minimum(&sp, &zs, &vals_p, scale, &in_sew),
        minimum_sigma_r: locate_minimum(&sr, &zs, &vals_r, scale, &in_sew),
        points,
    }
}

/// Bracket the smallest finite sample and narrow it by golden-section search
/// until the bracket is below [`PROFILE_MINIMUM_TOL`] of max(|z|, 1e-3 scale).
/// `in_sew` tells whether a height is in the static equilibrium workspace.
pub fn locate_minimum(
    f: &dyn Fn(f64) -> f64,
    zs: &[f64],
    values: &[f64],
    scale: f64,
    in_sew: &dyn Fn(f64) -> bool,
) -> Option<Minimum> {
    let (i, &v) = values
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let (mut a, mut c) = (zs[i.saturating_sub(1)], zs[(i + 1).min(zs.len() - 1)]);
    let (mut best_z, mut best) = (zs[i], v);
    const INV_PHI: f64 = 0.618_033_988_749_894_9;
    let mut x1 = c - INV_PHI * (c - a);
    let mut x2 = a + INV_PHI * (c - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..200 {
        let tol = PROFILE_MINIMUM_TOL * best_z.abs().max(1e-3 * scale);
        if (c - a).abs() <= tol {
            break;
        }
        if f1 <= f2 {
            c = x2;
            x2 = x1;
            f2 = f1;
            x1 = c - INV_PHI * (c - a);
            f1 = f(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + INV_PHI * (c - a);
            f2 = f(x2);
        }
        for (z, fz) in [(x1, f1), (x2, f2)] {
            if fz < best {
                best = fz;
                best_z = z;
            }
        }
    }
    let end = i == 0 || i + 1 == zs.len();
    let tol = PROFILE_MINIMUM_TOL * best_z.abs().max(1e-3 * scale);
    Some(Minimum {
        z: best_z,
        value: best,
        at_interval_end: end && (best_z - zs[i]).abs() <= tol,
        in_sew: in_sew(best_z),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn golden_section_finds_a_kink_to_1e9() {
        // max of two lines crossing at z = -0.7123456789: a kink minimum
        let f = |z: f64| (2.0 * (z + 0.7123456789)).max(-3.0 * (z + 0.7123456789)) + 1.0;
        let zs: Vec<f64> = (0..21).map(|i| -2.0 + 0.1 * i as f64).collect();
        let vals: Vec<f64> = zs.iter().map(|&z| f(z)).collect();
        let m = locate_minimum(&f, &zs, &vals, 2.0, &|_| true).unwrap();
        assert!((m.z + 0.7123456789).abs() <= 1e-9 * 0.72, "{}", m.z);
        assert!((m.value - 1.0).abs() < 1e-8);
        assert!(!m.at_interval_end && m.in_sew);
    }

    #[test]
    fn a_minimum_at_an_end_of_the_samples_is_flagged() {
        let zs: Vec<f64> = (0..21).map(|i| -2.0 + 0.1 * i as f64).collect();
        // falling towards either end, and a kink inside the first cell
        let kink = |z: f64| (2.0 * (z + 1.98)).max(-3.0 * (z + 1.98));
        for (f, end) in [
            (&(|z: f64| z) as &dyn Fn(f64) -> f64, Some(-2.0)),
            (&|z: f64| -z, Some(0.0)),
            (&kink, None),
        ] {
            let vals: Vec<f64> = zs.iter().map(|&z| f(z)).collect();
            let m = locate_minimum(f, &zs, &vals, 2.0, &|z| z > -1.0).unwrap();
            assert_eq!(m.at_interval_end, end.is_some(), "{m:?}");
            if let Some(z) = end {
                assert_eq!(m.z, z);
            }
            assert_eq!(m.in_sew, m.z > -1.0);
        }
    }
}
