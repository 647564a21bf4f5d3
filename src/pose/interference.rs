//! Cable-cable interference at one translational pose: cable i is the closed
//! segment from B_i = p + b_i to its exit point a_i, and the distance of two
//! cables is the exact distance of their segments (the clamped closest
//! points of Ericson, *Real-Time Collision Detection*, 5.1.9). All 15 pairs
//! count, the three pairs of one parallelogram included.
//!
//! This is the readable reference path; the workspace kernel computes the
//! smallest of the 15 for a register of poses at once
//! ([`crate::kernel::WorkspaceKernel::with_interference`]) and is tested
//! against it. Whether two cables cross anywhere in a box, exactly rather
//! than at sampled poses, is [`crate::workspace::interference`].

use crate::design::{Design, Vec3};

/// The 15 unordered cable pairs (i < j, 0-based), pair by pair of
/// parallelograms: (0,1), (0,2), ... (4,5).
pub const CABLE_PAIRS: [(usize, usize); 15] = {
    let mut out = [(0, 0); 15];
    let mut n = 0;
    let mut i = 0;
    while i < 6 {
        let mut j = i + 1;
        while j < 6 {
            out[n] = (i, j);
            n += 1;
            j += 1;
        }
        i += 1;
    }
    out
};

/// The closest points of segments [p1, q1] and [p2, q2]: the parameters
/// (s, t) in [0, 1]^2 of p1 + s (q1 - p1) and p2 + t (q2 - p2), and their
/// distance. Exact (to rounding) for every configuration, parallel,
/// collinear, crossing and zero-length segments included.
pub fn segment_distance(p1: &Vec3, q1: &Vec3, p2: &Vec3, q2: &Vec3) -> (f64, f64, f64) {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.dot(&d1), d2.dot(&d2), d2.dot(&r));
    let (s, t) = if a <= f64::MIN_POSITIVE && e <= f64::MIN_POSITIVE {
        // both points
        (0.0, 0.0)
    } else if a <= f64::MIN_POSITIVE {
        // the first is a point
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= f64::MIN_POSITIVE {
            // the second is a point
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            // the closest point of line 1 to line 2, clamped (any point for
            // parallel segments), then the closest of segment 2 to it, then
            // back to segment 1 when that was clamped
            let mut s = if denom > 0.0 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    let gap = (p1 + d1 * s) - (p2 + d2 * t);
    (s, t, gap.norm())
}

/// The closest two cables at a pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CableClearance {
    /// the smallest distance between two cables (axis to axis), design unit
    pub distance: f64,
    /// the pair at that distance (0-based, i < j; the first such pair)
    pub cables: (usize, usize),
}

/// Cable i as a segment at position p: (B_i = p + b_i, a_i).
#[inline]
pub fn cable_segment(design: &Design, p: &Vec3, i: usize) -> (Vec3, Vec3) {
    (p + design.b()[i], design.a()[i])
}

/// The distance of cables i and j at position p, design unit.
pub fn cable_distance(design: &Design, p: &Vec3, i: usize, j: usize) -> f64 {
    let (p1, q1) = cable_segment(design, p, i);
    let (p2, q2) = cable_segment(design, p, j);
    segment_distance(&p1, &q1, &p2, &q2).2
}

/// The smallest distance between any two of the six cables at position p
/// (all 15 pairs), and the pair.
pub fn cable_clearance(design: &Design, p: &Vec3) -> CableClearance {
    let mut best = CableClearance {
        distance: f64::INFINITY,
        cables: CABLE_PAIRS[0],
    };
    for &(i, j) in &CABLE_PAIRS {
        let d = cable_distance(design, p, i, j);
        if d < best.distance {
            best = CableClearance {
                distance: d,
                cables: (i, j),
            };
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// The distance by brute force: the smallest over a fine grid of (s, t),
    /// then a local refinement by a shrinking pattern search (the squared
    /// distance is a convex quadratic in (s, t), so this converges to the
    /// minimum).
    fn brute(p1: &Vec3, q1: &Vec3, p2: &Vec3, q2: &Vec3) -> f64 {
        let at = |s: f64, t: f64| ((p1 + (q1 - p1) * s) - (p2 + (q2 - p2) * t)).norm();
        let n = 200;
        let (mut bs, mut bt, mut best) = (0.0, 0.0, f64::INFINITY);
        for a in 0..=n {
            for b in 0..=n {
                let (s, t) = (a as f64 / n as f64, b as f64 / n as f64);
                let d = at(s, t);
                if d < best {
                    (bs, bt, best) = (s, t, d);
                }
            }
        }
        let mut h = 1.0 / n as f64;
        while h > 1e-14 {
            let mut moved = false;
            for (ds, dt) in [
                (h, 0.0),
                (-h, 0.0),
                (0.0, h),
                (0.0, -h),
                (h, h),
                (-h, -h),
                (h, -h),
                (-h, h),
            ] {
                let (s, t) = ((bs + ds).clamp(0.0, 1.0), (bt + dt).clamp(0.0, 1.0));
                let d = at(s, t);
                if d < best {
                    (bs, bt, best) = (s, t, d);
                    moved = true;
                }
            }
            if !moved {
                h *= 0.5;
            }
        }
        best
    }

    /// Within `rel` of the size: 1e-9 in general; nearly parallel segments
    /// (angle below ~1e-8) carry the closed form's inherent error, the
    /// length times that angle, since it takes them as parallel.
    fn check_to(p1: Vec3, q1: Vec3, p2: Vec3, q2: Vec3, what: &str, rel: f64) {
        let (s, t, d) = segment_distance(&p1, &q1, &p2, &q2);
        let want = brute(&p1, &q1, &p2, &q2);
        let size = [p1, q1, p2, q2].iter().map(|v| v.norm()).fold(1.0, f64::max);
        assert!(
            (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t),
            "{what}: s {s}, t {t}"
        );
        assert!(
            (d - want).abs() <= rel * size,
            "{what}: {d} vs brute force {want} ({p1:?} {q1:?} / {p2:?} {q2:?})"
        );
        // symmetric in the two segments and in each segment's direction
        for (a, b, c, e) in [(p2, q2, p1, q1), (q1, p1, p2, q2), (p1, q1, q2, p2)] {
            let (_, _, d2) = segment_distance(&a, &b, &c, &e);
            assert!((d2 - d).abs() <= rel * size, "{what}: not symmetric: {d2} vs {d}");
        }
    }

    fn check(p1: Vec3, q1: Vec3, p2: Vec3, q2: Vec3, what: &str) {
        check_to(p1, q1, p2, q2, what, 1e-9)
    }

    #[test]
    fn the_closed_form_is_the_brute_force_minimum() {
        let v = Vec3::new;
        // crossing, touching at an end, parallel apart and overlapping,
        // collinear apart and overlapping, perpendicular skew, zero-length
        check(v(-1., 0., 0.), v(1., 0., 0.), v(0., -1., 0.), v(0., 1., 0.), "crossing");
        check(
            v(0., 0., 0.),
            v(1., 0., 0.),
            v(1., 0., 0.),
            v(2., 1., 0.),
            "touching at an end",
        );
        check(
            v(0., 0., 0.),
            v(1., 0., 0.),
            v(0.5, 0.3, 0.),
            v(1.5, 0.3, 0.),
            "parallel, overlapping",
        );
        check(
            v(0., 0., 0.),
            v(1., 0., 0.),
            v(2., 0.3, 0.),
            v(3., 0.3, 0.),
            "parallel, apart",
        );
        check(
            v(0., 0., 0.),
            v(1., 0., 0.),
            v(2., 0., 0.),
            v(3., 0., 0.),
            "collinear, apart",
        );
        check(
            v(0., 0., 0.),
            v(1., 0., 0.),
            v(0.5, 0., 0.),
            v(3., 0., 0.),
            "collinear, overlapping",
        );
        check(
            v(0., 0., 0.),
            v(1., 0., 0.),
            v(3., 0., 0.),
            v(2., 0., 0.),
            "collinear, reversed",
        );
        check(v(0., 0., 0.), v(1., 0., 0.), v(0.5, 1., 0.7), v(0.5, -1., 0.7), "skew");
        check(
            v(0., 0., 0.),
            v(0., 0., 0.),
            v(0.5, 1., 0.7),
            v(0.5, -1., 0.7),
            "a point",
        );
        check(
            v(0., 0., 0.),
            v(1., 2., 3.),
            v(0.3, 0.2, 0.1),
            v(0.3, 0.2, 0.1),
            "the other a point",
        );
        check(v(1., 1., 1.), v(1., 1., 1.), v(0., 0., 0.), v(0., 0., 0.), "two points");
        check_to(
            v(0., 0., 0.),
            v(1., 1e-9, 0.),
            v(0., 1e-3, 0.),
            v(1., 1e-3, 1e-12),
            "nearly parallel",
            1e-8,
        );
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let mut p = || {
            Vec3::new(
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
                rng.random_range(-2.0..2.0),
            )
        };
        for k in 0..300 {
            let (p1, q1, p2, q2) = (p(), p(), p(), p());
            check(p1, q1, p2, q2, &format!("random {k}"));
            // and one crossing the other at its middle (distance 0)
            let on = p1 + (q1 - p1) * 0.37;
            check(p1, q1, on * 2.0 - p2, p2, &format!("random {k}, crossing"));
            assert!(segment_distance(&p1, &q1, &(on * 2.0 - p2), &p2).2 <= 1e-12 * 4.0);
        }
    }

    #[test]
    fn all_fifteen_pairs_count() {
        assert_eq!(CABLE_PAIRS.len(), 15);
        assert_eq!(CABLE_PAIRS[0], (0, 1));
        assert_eq!(CABLE_PAIRS[14], (4, 5));
        let d = crate::fixtures::reference_design(Vec3::new(0.013, -0.021, 0.008));
        let p = Vec3::new(0.1, -0.2, -0.9);
        let c = cable_clearance(&d, &p);
        let all: Vec<f64> = CABLE_PAIRS.iter().map(|&(i, j)| cable_distance(&d, &p, i, j)).collect();
        let least = all.iter().copied().fold(f64::INFINITY, f64::min);
        assert_eq!(c.distance, least);
        assert_eq!(cable_distance(&d, &p, c.cables.0, c.cables.1), least);
        // the two cables of a parallelogram are parallel, |d_k| apart at most
        for (k, &(i, j)) in crate::design::PAIRS.iter().enumerate() {
            assert!(cable_distance(&d, &p, i, j) <= d.d()[k].norm() * (1.0 + 1e-12));
        }
    }
}
