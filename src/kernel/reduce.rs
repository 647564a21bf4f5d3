//! The reduction of a segment of workspace-kernel output (at most
//! [`MAX_SEGMENT`] points of one grid row) to what a grid summary needs:
//! counts, sums, extremes, and which registers hold values above the
//! percentile floors. One SIMD register of points at a time, like the
//! kernel: the summary's statistics at the kernel's pace
//! ([`crate::workspace::summary`]).

use super::batch::{run_at, BatchOp, SimdLevel};
use super::workspace::ReadColumns;

/// The longest segment [`reduce_segment`] takes (the register bitmask has
/// one bit per register, at one point per register on the portable path).
pub(crate) const MAX_SEGMENT: usize = 512;

/// A segment's counts, sums and extremes. Counts: actuation-singular,
/// constraint-singular (and not actuation-singular), unsolved (regular with
/// a NaN margin), feasible (regular with a margin >= 0) and in the SEW
/// (regular with a min tension > 0). Sums over in-SEW points: sigma_p,
/// sigma_r and the point weights. Minima (+inf where nothing counts):
/// |det M_sup| and the pi_A ratio over all points, the cable distance over
/// points where it is finite, the margin over regular points with one.
/// Maxima (-inf where nothing counts): sigma_p and sigma_r over in-SEW points.
/// A NaN never wins an extreme.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SegmentStats {
    /// actuation, constraint, unsolved, feasible, in SEW
    pub counts: [u64; 5],
    /// sigma_p, sigma_r, weight
    pub sums: [f64; 3],
    /// det, pi ratio, cable distance, margin
    pub low: [f64; 4],
    /// sigma_p, sigma_r
    pub high: [f64; 2],
    /// bit r set: register r (points r * lanes .. (r + 1) * lanes) has an
    /// in-SEW point with sigma_p or sigma_r above its floor
    pub above: [u64; MAX_SEGMENT / 64],
    /// points per register
    pub lanes: usize,
}

/// Point `k`'s contributions as the reduction counts them: regular, in
/// SEW, the minima's candidates and the maxima's (the scalar form of one
/// lane; also what locates an extreme's point).
#[inline(always)]
pub(crate) fn point_values(c: &ReadColumns<'_>, k: usize) -> (bool, bool, [f64; 4], [f64; 2]) {
    let regular = c.actuation[k] > 0.0 && c.constraint[k] > 0.0;
    let sew = regular && c.min_tension[k] > 0.0;
    let (m, cd) = (c.margin[k], c.cable_distance[k]);
    let low = [
        c.det_m_sup[k],
        c.pi_a_ratio[k],
        if cd.is_finite() { cd } else { f64::INFINITY },
        if regular && !m.is_nan() { m } else { f64::INFINITY },
    ];
    let high = [
        if sew { c.sigma_p[k] } else { f64::NEG_INFINITY },
        if sew { c.sigma_r[k] } else { f64::NEG_INFINITY },
    ];
    (regular, sew, low, high)
}

/// Reduce `c` (weights `w_yz * wx[k]`), registers flagged against
/// `floors` (sigma_p, sigma_r), at `level` (downgraded as the kernels
/// are). The sums are added lane by lane in point order, then across the
/// lanes in a fixed order: for a given level they depend on the segment's
/// points only.
pub(crate) fn reduce_segment(
    level: SimdLevel,
    c: &ReadColumns<'_>,
    wx: &[f64],
    w_yz: f64,
    floors: [f64; 2],
) -> SegmentStats {
    let n = c.sigma_p.len();
    assert!(
        n <= MAX_SEGMENT && wx.len() == n,
        "a segment of at most {MAX_SEGMENT} points"
    );
    let mut out = SegmentStats {
        counts: [0; 5],
        sums: [0.0; 3],
        low: [f64::INFINITY; 4],
        high: [f64::NEG_INFINITY; 2],
        above: [0; MAX_SEGMENT / 64],
        lanes: 1,
    };
    run_at(
        level,
        Reduce {
            c,
            wx,
            w_yz,
            floors,
            out: &mut out,
        },
    );
    out
}

struct Reduce<'a, 'c> {
    c: &'a ReadColumns<'c>,
    wx: &'a [f64],
    w_yz: f64,
    floors: [f64; 2],
    out: &'a mut SegmentStats,
}

impl BatchOp for Reduce<'_, '_> {
    fn run_portable(self) {
        let c = self.c;
        let o = self.out;
        for k in 0..c.sigma_p.len() {
            let (regular, sew, low, high) = point_values(c, k);
            let m = c.margin[k];
            o.counts[0] += (c.actuation[k] <= 0.0) as u64;
            o.counts[1] += (c.actuation[k] > 0.0 && c.constraint[k] <= 0.0) as u64;
            o.counts[2] += (regular && m.is_nan()) as u64;
            o.counts[3] += (regular && m >= 0.0) as u64;
            o.counts[4] += sew as u64;
            if sew {
                o.sums[0] += c.sigma_p[k];
                o.sums[1] += c.sigma_r[k];
                o.sums[2] += self.w_yz * self.wx[k];
                if c.sigma_p[k] > self.floors[0] || c.sigma_r[k] > self.floors[1] {
                    o.above[k / 64] |= 1 << (k % 64);
                }
            }
            for (acc, x) in o.low.iter_mut().zip(low) {
                if x < *acc {
                    *acc = x;
                }
            }
            for (acc, x) in o.high.iter_mut().zip(high) {
                if x > *acc {
                    *acc = x;
                }
            }
        }
        o.lanes = 1;
    }
}

impl pulp::WithSimd for Reduce<'_, '_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let c = self.c;
        let n = c.sigma_p.len();
        let lanes = S::F64_LANES;
        let zero = simd.splat_f64s(0.0);
        let one = simd.splat_f64s(1.0);
        let inf = simd.splat_f64s(f64::INFINITY);
        let neg_inf = simd.splat_f64s(f64::NEG_INFINITY);
        let w_yz = simd.splat_f64s(self.w_yz);
        let (floor_p, floor_r) = (simd.splat_f64s(self.floors[0]), simd.splat_f64s(self.floors[1]));
        let mut counts = [zero; 5];
        let mut sums = [zero; 3];
        let mut low = [inf; 4];
        let mut high = [neg_inf; 2];
        // lane indices, for the validity mask of the last register
        let iota: [f64; 16] = std::array::from_fn(|i| i as f64);
        let iota = simd.partial_load_f64s(&iota[..lanes.min(16)]);
        let load = |col: &[f64], at: usize| simd.partial_load_f64s(&col[at..(at + lanes).min(n)]);
        let mut r = 0;
        let mut at = 0;
        while at < n {
            let valid = simd.less_than_f64s(iota, simd.splat_f64s((n - at) as f64));
            let (p, q) = (load(c.sigma_p, at), load(c.sigma_r, at));
            let (a, con) = (load(c.actuation, at), load(c.constraint, at));
            let (t, m) = (load(c.min_tension, at), load(c.margin, at));
            let (d, pi, cd) = (
                load(c.det_m_sup, at),
                load(c.pi_a_ratio, at),
                load(c.cable_distance, at),
            );
            let w = simd.mul_f64s(w_yz, load(self.wx, at));
            let a_ok = simd.greater_than_f64s(a, zero);
            let actuation = simd.and_m64s(valid, simd.less_than_or_equal_f64s(a, zero));
            let constraint = simd.and_m64s(simd.and_m64s(valid, a_ok), simd.less_than_or_equal_f64s(con, zero));
            let regular = simd.and_m64s(simd.and_m64s(valid, a_ok), simd.greater_than_f64s(con, zero));
            let solved = simd.equal_f64s(m, m);
            let unsolved = simd.and_m64s(regular, simd.not_m64s(solved));
            let feasible = simd.and_m64s(regular, simd.greater_than_or_equal_f64s(m, zero));
            let sew = simd.and_m64s(regular, simd.greater_than_f64s(t, zero));
            for (acc, mask) in counts.iter_mut().zip([actuation, constraint, unsolved, feasible, sew]) {
                *acc = simd.add_f64s(*acc, simd.select_f64s(mask, one, zero));
            }
            for (acc, x) in sums.iter_mut().zip([p, q, w]) {
                *acc = simd.add_f64s(*acc, simd.select_f64s(sew, x, zero));
            }
            let finite_cd = simd.and_m64s(valid, simd.less_than_f64s(simd.abs_f64s(cd), inf));
            let candidates = [
                simd.select_f64s(valid, d, inf),
                simd.select_f64s(valid, pi, inf),
                simd.select_f64s(finite_cd, cd, inf),
                simd.select_f64s(simd.and_m64s(regular, solved), m, inf),
            ];
            for (acc, x) in low.iter_mut().zip(candidates) {
                *acc = simd.select_f64s(simd.less_than_f64s(x, *acc), x, *acc);
            }
            for (acc, x) in high.iter_mut().zip([p, q]) {
                let x = simd.select_f64s(sew, x, neg_inf);
                *acc = simd.select_f64s(simd.greater_than_f64s(x, *acc), x, *acc);
            }
            let above = simd.and_m64s(
                sew,
                simd.or_m64s(simd.greater_than_f64s(p, floor_p), simd.greater_than_f64s(q, floor_r)),
            );
            if simd.first_true_m64s(above) < lanes {
                self.out.above[r / 64] |= 1 << (r % 64);
            }
            r += 1;
            at += lanes;
        }
        let o = self.out;
        for (dst, v) in o.counts.iter_mut().zip(counts) {
            *dst = simd.reduce_sum_f64s(v) as u64;
        }
        for (dst, v) in o.sums.iter_mut().zip(sums) {
            *dst = simd.reduce_sum_f64s(v);
        }
        for (dst, v) in o.low.iter_mut().zip(low) {
            *dst = simd.reduce_min_f64s(v);
        }
        for (dst, v) in o.high.iter_mut().zip(high) {
            *dst = simd.reduce_max_f64s(v);
        }
        o.lanes = lanes;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Columns of `n` points cycling through every case: singular of each
    /// kind, a NaN margin, an infinite cable distance, out of the SEW, and
    /// regular in-SEW points with varied values (ties included).
    fn columns(n: usize) -> [Vec<f64>; 9] {
        let mut c: [Vec<f64>; 9] = Default::default();
        for k in 0..n {
            let v = ((k * 37) % 23) as f64 * 0.25 + 0.5;
            let case = k % 7;
            let row = [
                v,
                2.0 * v,
                if case == 0 { 0.0 } else { 1.0 },
                if case == 1 { -1.0 } else { 1.0 },
                if case == 2 { -0.5 } else { v - 1.0 },
                match case {
                    3 => f64::NAN,
                    4 => -v,
                    _ => v - 2.0,
                },
                v * 0.01,
                if case == 5 { f64::NAN } else { v * 0.02 },
                if case == 6 { f64::INFINITY } else { v },
            ];
            for (col, x) in c.iter_mut().zip(row) {
                col.push(x);
            }
        }
        c
    }

    fn read(c: &[Vec<f64>; 9]) -> ReadColumns<'_> {
        ReadColumns {
            sigma_p: &c[0],
            sigma_r: &c[1],
            actuation: &c[2],
            constraint: &c[3],
            min_tension: &c[4],
            margin: &c[5],
            det_m_sup: &c[6],
            pi_a_ratio: &c[7],
            cable_distance: &c[8],
        }
    }

    /// Every level against a scalar brute force over [`point_values`]:
    /// counts and extremes exactly, sums to rounding, and every in-SEW
    /// point above a floor in a flagged register; segments of 1 to 512
    /// points (whole and partial registers).
    #[test]
    fn every_level_matches_brute_force() {
        for n in [1, 3, 8, 13, 64, 101, MAX_SEGMENT] {
            let c = columns(n);
            let cols = read(&c);
            let wx: Vec<f64> = (0..n).map(|k| if k == 0 || k + 1 == n { 0.5 } else { 1.0 }).collect();
            let floors = [3.0, 7.5];
            let (mut counts, mut sums) = ([0u64; 5], [0.0f64; 3]);
            let (mut low, mut high) = ([f64::INFINITY; 4], [f64::NEG_INFINITY; 2]);
            let mut flagged = vec![];
            for k in 0..n {
                let (regular, sew, l, h) = point_values(&cols, k);
                counts[0] += (c[2][k] <= 0.0) as u64;
                counts[1] += (c[2][k] > 0.0 && c[3][k] <= 0.0) as u64;
                counts[2] += (regular && c[5][k].is_nan()) as u64;
                counts[3] += (regular && c[5][k] >= 0.0) as u64;
                counts[4] += sew as u64;
                if sew {
                    sums[0] += c[0][k];
                    sums[1] += c[1][k];
                    sums[2] += 0.25 * wx[k];
                    if c[0][k] > floors[0] || c[1][k] > floors[1] {
                        flagged.push(k);
                    }
                }
                for q in 0..4 {
                    low[q] = if l[q] < low[q] { l[q] } else { low[q] };
                }
                for q in 0..2 {
                    high[q] = if h[q] > high[q] { h[q] } else { high[q] };
                }
            }
            for level in [SimdLevel::Avx512, SimdLevel::Avx2, SimdLevel::Portable] {
                let s = reduce_segment(level, &cols, &wx, 0.25, floors);
                assert_eq!((s.counts, s.low, s.high), (counts, low, high), "{level:?} n {n}");
                for (a, b) in s.sums.iter().zip(sums) {
                    assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{level:?} {a} {b}");
                }
                for &k in &flagged {
                    let r = k / s.lanes;
                    assert!(s.above[r / 64] >> (r % 64) & 1 == 1, "{level:?} n {n} point {k}");
                }
                // and only those registers
                for r in 0..MAX_SEGMENT {
                    let set = s.above[r / 64] >> (r % 64) & 1 == 1;
                    assert_eq!(set, flagged.iter().any(|&k| k / s.lanes == r), "{level:?} register {r}");
                }
            }
            assert!(n < 7 || counts.iter().all(|&x| x > 0), "{counts:?}");
        }
    }
}
