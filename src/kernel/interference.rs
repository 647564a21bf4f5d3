//! The smallest distance between two of the six cables for a register of
//! poses: the kernel form of [`crate::pose::interference::cable_clearance`]
//! (the same clamped closest points of two segments), branch-free.
//!
//! Both cables of a parallelogram share l_k = A*_k - p, so the 12 pairs of
//! cables from two different parallelograms k, m come in three groups of
//! four that share |l_k|^2, |l_m|^2 and l_k . l_m, hence one denominator:
//! six reciprocals per pose for all 15 pairs, and one square root for the
//! smallest squared distance. The offsets r = b_i - b_j between the
//! cables' attachment points do not depend on the pose and are built once.

use super::lanes::{Lane, V3};

/// The parallelogram pairs of pairs (k < m).
const PAIR_PAIRS: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];

/// Per-design constants of the cable-distance kernel, in design sizes (the
/// scaling of [`super::sensitivity::KernelDesign`]).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct CableConsts {
    /// for each pair of parallelograms (k, m) of [`PAIR_PAIRS`], the four
    /// offsets b_i - b_j, i of pair k and j of pair m (i, j in cable order)
    pub offsets: [[[f64; 3]; 4]; 3],
    /// d_k = b_i - b_j within parallelogram k
    pub d: [[f64; 3]; 3],
}

impl CableConsts {
    /// From the attachment points b_1..b_6, already divided by the size.
    pub fn new(b: &[[f64; 3]; 6]) -> Self {
        let sub = |p: [f64; 3], q: [f64; 3]| [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
        let mut offsets = [[[0.0; 3]; 4]; 3];
        for (g, &(k, m)) in PAIR_PAIRS.iter().enumerate() {
            let mut n = 0;
            for i in [2 * k, 2 * k + 1] {
                for j in [2 * m, 2 * m + 1] {
                    offsets[g][n] = sub(b[i], b[j]);
                    n += 1;
                }
            }
        }
        CableConsts {
            offsets,
            d: [sub(b[0], b[1]), sub(b[2], b[3]), sub(b[4], b[5])],
        }
    }
}

#[inline(always)]
fn clamp01<T: Lane>(x: T) -> T {
    x.max(x.splat_like(0.0)).min(x.splat_like(1.0))
}

/// 1 / x for x > 0: the refined reciprocal square root squared where the
/// lane type has an estimate (no division), else a division.
#[inline(always)]
fn recip<T: Lane>(x: T) -> T {
    if x.has_rsqrt_estimate() {
        let r = x.rsqrt();
        r * r
    } else {
        x.splat_like(1.0) / x
    }
}

/// The smallest squared distance between any two of the six cables, in
/// squared design sizes, given the pair cable vectors l_k (design sizes).
/// A zero-length cable (l_k = 0: a singular pose) gives a finite value.
#[inline(always)]
pub(crate) fn min_cable_distance_sq<T: Lane>(c: &CableConsts, l: &[V3<T>; 3]) -> T {
    let like = l[0].x;
    let tiny = like.splat_like(f64::MIN_POSITIVE);
    let aa = [l[0].dot(l[0]), l[1].dot(l[1]), l[2].dot(l[2])];
    let inv_aa = [recip(aa[0].max(tiny)), recip(aa[1].max(tiny)), recip(aa[2].max(tiny))];
    let mut best = like.splat_like(f64::INFINITY);
    // the two cables of one parallelogram: parallel, |d_k| apart across
    for k in 0..3 {
        let d = V3::splat(like, c.d[k]);
        let f = l[k].dot(d) * inv_aa[k];
        let t = clamp01(f);
        let s = clamp01(t - f);
        let w = d + l[k].scale(s - t);
        best = best.min(w.dot(w));
    }
    // cables of two parallelograms
    for (g, &(k, m)) in PAIR_PAIRS.iter().enumerate() {
        let (d1, d2) = (l[k], l[m]);
        let (a, e) = (aa[k], aa[m]);
        let b = d1.dot(d2);
        // a e - b^2 >= 0; 0 for parallel cables, whose closest points the
        // clamping below finds from any first guess
        let inv_den = recip((a * e - b * b).max(tiny));
        for r in &c.offsets[g] {
            let r = V3::splat(like, *r);
            let (cc, f) = (d1.dot(r), d2.dot(r));
            let s0 = clamp01((b * f - cc * e) * inv_den);
            let t = clamp01(b.mul_add(s0, f) * inv_aa[m]);
            let s = clamp01(b.mul_add(t, -cc) * inv_aa[k]);
            let w = r + d1.scale(s) - d2.scale(t);
            best = best.min(w.dot(w));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::Vec3;
    use crate::pose::interference::cable_clearance;

    /// The kernel's smallest distance (scalar lanes) against the reference
    /// path's, over positions of a midpoint and a general design, crossing
    /// cables included.
    #[test]
    fn the_kernel_form_is_the_reference_path() {
        for offset in [Vec3::zeros(), Vec3::new(0.013, -0.021, 0.008)] {
            let d = crate::fixtures::reference_design(offset);
            let b = d.b().map(|v| [v.x, v.y, v.z]);
            let c = CableConsts::new(&b);
            let mut small = 0;
            for i in 0..400 {
                let t = i as f64;
                let p = Vec3::new(
                    0.8 * (0.37 * t).sin(),
                    0.7 * (0.91 * t).cos(),
                    -1.6 + 1.7 * (0.13 * t).sin().abs(),
                );
                let l: [V3<f64>; 3] = std::array::from_fn(|k| {
                    let v = d.a_star()[k] - p;
                    V3 { x: v.x, y: v.y, z: v.z }
                });
                let got = min_cable_distance_sq(&c, &l).sqrt();
                let want = cable_clearance(&d, &p).distance;
                assert!((got - want).abs() <= 1e-9, "{p:?}: {got} vs {want}");
                small += (want < 0.05) as usize;
            }
            assert!(small > 5, "few close approaches: {small}");
        }
    }
}
