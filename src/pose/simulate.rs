//! Simulated trajectory logs (for `cspr trajectory` without a robot): a
//! rest-to-rest motion of the translating platform through waypoints, each
//! segment a straight line with the minimum-jerk (quintic) profile
//! s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, which starts and ends with zero
//! velocity and acceleration. The commanded lengths are the inverse
//! kinematics of the translational pose; the measured ones are what an
//! encoder would read: quantise(commanded + bias_i + N(0, noise^2)), seeded.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

use crate::design::{Design, Vec3};
use crate::pose::trajectory::{Log, LogRow};
use crate::pose::Singularity;

/// The commanded motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// the points P stops at, in order (at least two), design unit
    pub waypoints: Vec<Vec3>,
    /// duration of each segment, s (> 0)
    pub segment_duration: f64,
    /// sample rate, Hz (> 0)
    pub rate: f64,
}

/// The encoder model of the measured lengths.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoder {
    /// standard deviation of the Gaussian reading noise, design unit (>= 0)
    pub noise: f64,
    /// constant offset of each cable's reading, design unit
    pub bias: [f64; 6],
    /// reading resolution, design unit: readings are multiples of it (0: none)
    pub quantisation: f64,
    /// seed of the noise
    pub seed: u64,
}

impl Encoder {
    /// A perfect encoder: readings equal the commanded lengths.
    pub fn exact() -> Self {
        Encoder {
            noise: 0.0,
            bias: [0.0; 6],
            quantisation: 0.0,
            seed: 0,
        }
    }
}

/// The minimum-jerk profile s(tau) on [0, 1] (clamped outside).
pub fn min_jerk(tau: f64) -> f64 {
    let s = tau.clamp(0.0, 1.0);
    s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
}

/// The total duration of a motion, s.
pub fn total_duration(m: &Motion) -> f64 {
    m.segment_duration * (m.waypoints.len().saturating_sub(1)) as f64
}

/// How many samples [`sample_times`] gives (computed without allocating,
/// to check a limit first; saturates for absurd inputs).
pub fn sample_count(total: f64, rate: f64) -> usize {
    let k = (total * rate * (1.0 + 1e-12)).floor();
    if !(k.is_finite() && k >= 0.0) || k >= (usize::MAX / 2) as f64 {
        return usize::MAX;
    }
    let k = k as usize;
    k + 1 + usize::from(needs_end(total, rate, k))
}

/// Whether the last sample k / rate falls short of the end (by more than
/// rounding: a billionth of the sample period or of the motion, whichever
/// is shorter; a rate below 1 / total still ends at the end).
fn needs_end(total: f64, rate: f64, k: usize) -> bool {
    total - k as f64 / rate > 1e-9 * total.min(1.0 / rate)
}

/// The sample times k / rate for k = 0, 1, ... up to `total`, and `total`
/// itself when the rate does not divide it (the motion ends at rest there).
pub fn sample_times(total: f64, rate: f64) -> Vec<f64> {
    let k = (total * rate * (1.0 + 1e-12)).floor() as usize;
    let mut t: Vec<f64> = (0..=k).map(|i| i as f64 / rate).collect();
    if needs_end(total, rate, k) {
        t.push(total);
    }
    t
}

/// The position of P at time `t` (clamped to the motion).
pub fn position_at(m: &Motion, t: f64) -> Vec3 {
    let w = &m.waypoints;
    let segments = w.len() - 1;
    let u = (t / m.segment_duration).clamp(0.0, segments as f64);
    let k = (u.floor() as usize).min(segments - 1);
    w[k] + (w[k + 1] - w[k]) * min_jerk(u - k as f64)
}

/// Why a pose cannot be part of a motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PoseProblem {
    /// singular: the cable lengths do not determine the pose there
    #[error(
        "the pose is {}-singular there",
        match .0 { Singularity::Actuation => "actuation", Singularity::Constraint => "constraint" }
    )]
    Singular(Singularity),
    /// outside the static equilibrium workspace: a cable would be slack
    #[error("it is outside the static equilibrium workspace (a cable would be slack: the robot cannot rest there)")]
    OutsideSew,
}

/// Why a motion cannot be simulated.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum SimulateError {
    /// a waypoint the platform cannot reach or rest at
    #[error("waypoint {index}: {problem}")]
    Waypoint {
        /// 0-based index into the waypoints
        index: usize,
        /// what is wrong there
        problem: PoseProblem,
    },
    /// the straight segment between two good waypoints leaves the workspace
    #[error(
        "the segment from waypoint {} to {} passes through ({}, {}, {}) at t = {} s, where {problem}",
        .segment, .segment + 1, crate::spec::fmt_num(.position.x), crate::spec::fmt_num(.position.y),
        crate::spec::fmt_num(.position.z), crate::spec::fmt_num(*.t)
    )]
    Path {
        /// 0-based index of the segment (from waypoint `segment`)
        segment: usize,
        /// the first sample time where it fails, s
        t: f64,
        /// the position there
        position: Vec3,
        /// what is wrong there
        problem: PoseProblem,
    },
    /// the encoder model makes a reading <= 0 (bias or noise larger than
    /// the cable)
    #[error("at t = {} s the reading of cable {} would be {} (<= 0): bias or noise too large", crate::spec::fmt_num(*.t), .cable + 1, crate::spec::fmt_num(*.value))]
    NonPositiveReading {
        /// time, s
        t: f64,
        /// 0-based cable
        cable: usize,
        /// the reading
        value: f64,
    },
}

/// Whether the platform can be at rest at `p` (non-singular, every cable
/// taut under gravity).
pub fn check_pose(design: &Design, p: &Vec3) -> Result<(), PoseProblem> {
    let r = crate::pose::evaluate(design, p);
    if let Some(kind) = r.singularity() {
        return Err(PoseProblem::Singular(kind));
    }
    if !r.in_sew {
        return Err(PoseProblem::OutsideSew);
    }
    Ok(())
}

/// `x` rounded to a multiple of `q` (`x` itself for q = 0). For a
/// resolution whose inverse is a whole number (0.1, 0.01, 1e-3) the
/// multiple is formed as k / (1 / q), the double nearest the decimal
/// (1488.1, not 1488.1000000000001).
pub fn quantise(x: f64, q: f64) -> f64 {
    if q <= 0.0 {
        return x;
    }
    let k = (x / q).round();
    let inv = 1.0 / q;
    if (inv - inv.round()).abs() <= 1e-9 * inv {
        k / inv.round()
    } else {
        k * q
    }
}

/// Standard normal pairs by the Box-Muller transform.
fn normal_pair(rng: &mut Xoshiro256PlusPlus) -> (f64, f64) {
    // u1 in (0, 1]: ln u1 finite
    let u1 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random();
    let r = (-2.0 * u1.ln()).sqrt();
    let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
    (r * c, r * s)
}

/// The log of `motion` read by `encoder`: every waypoint and every sample of
/// the path checked by [`check_pose`] first. The same inputs give the same
/// log (the noise is drawn in row order from one seeded generator; the
/// parallel parts are exact functions of a row).
pub fn simulate(design: &Design, motion: &Motion, encoder: &Encoder) -> Result<Log, SimulateError> {
    assert!(motion.waypoints.len() >= 2, "a motion has two waypoints or more");
    for (index, p) in motion.waypoints.iter().enumerate() {
        check_pose(design, p).map_err(|problem| SimulateError::Waypoint { index, problem })?;
    }
    let times = sample_times(total_duration(motion), motion.rate);
    let positions: Vec<Vec3> = times.par_iter().map(|&t| position_at(motion, t)).collect();
    let bad = (0..times.len())
        .into_par_iter()
        .find_first(|&k| check_pose(design, &positions[k]).is_err());
    if let Some(k) = bad {
        let segments = motion.waypoints.len() - 1;
        return Err(SimulateError::Path {
            segment: ((times[k] / motion.segment_duration).floor() as usize).min(segments - 1),
            t: times[k],
            position: positions[k],
            problem: check_pose(design, &positions[k]).unwrap_err(),
        });
    }
    let commanded: Vec<[f64; 6]> = positions
        .par_iter()
        .map(|p| crate::pose::cable_lengths(design, p))
        .collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(encoder.seed);
    let q = encoder.quantisation;
    let mut rows = Vec::with_capacity(times.len());
    for (k, &t) in times.iter().enumerate() {
        let mut noise = [0.0; 6];
        if encoder.noise > 0.0 {
            for pair in 0..3 {
                let (a, b) = normal_pair(&mut rng);
                noise[2 * pair] = encoder.noise * a;
                noise[2 * pair + 1] = encoder.noise * b;
            }
        }
        let c = commanded[k];
        let mut measured = [0.0; 6];
        for i in 0..6 {
            let raw = c[i] + encoder.bias[i] + noise[i];
            let m = quantise(raw, q);
            if m.is_nan() || m <= 0.0 {
                return Err(SimulateError::NonPositiveReading { t, cable: i, value: m });
            }
            measured[i] = m;
        }
        rows.push(LogRow {
            t,
            commanded: c,
            measured,
        });
    }
    Ok(Log { rows })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_jerk_is_rest_to_rest() {
        let h = 1e-5;
        assert_eq!((min_jerk(0.0), min_jerk(1.0), min_jerk(0.5)), (0.0, 1.0, 0.5));
        for tau in [0.0, 1.0] {
            // velocity and acceleration vanish at both ends
            let v = (min_jerk(tau + h) - min_jerk(tau - h)) / (2.0 * h);
            let a = (min_jerk(tau + h) - 2.0 * min_jerk(tau) + min_jerk(tau - h)) / (h * h);
            // (one-sided at the clamp: s = 1 - 10 h^3, a = -10 h)
            assert!(v.abs() < 1e-8 && a.abs() < 1e-3, "tau {tau}: v {v}, a {a}");
        }
        // peak velocity 15/8 at the middle
        let v = (min_jerk(0.5 + h) - min_jerk(0.5 - h)) / (2.0 * h);
        assert!((v - 1.875).abs() < 1e-6);
    }

    #[test]
    fn quantised_readings_are_the_nearest_multiples() {
        assert_eq!(quantise(1488.0612, 0.1), 1488.1);
        assert_eq!(quantise(1488.0612, 0.0), 1488.0612);
        assert_eq!(quantise(-0.26, 0.5), -0.5);
        assert_eq!(quantise(7.4, 3.0), 6.0);
        assert_eq!(quantise(1.23456, 0.001), 1.235);
    }

    #[test]
    fn samples_cover_the_motion_at_the_rate() {
        assert_eq!(sample_times(1.0, 4.0), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(sample_times(1.0, 3.0).len(), 4);
        assert_eq!(sample_times(1.1, 2.0), vec![0.0, 0.5, 1.0, 1.1]);
        // 0.3 * 10 is 3.0000000000000004 in floating point: no extra sample
        assert_eq!(sample_times(0.3, 10.0).len(), 4);
        for (t, r) in [(1.0, 4.0), (1.1, 2.0), (0.3, 10.0), (7.0, 3.0)] {
            assert_eq!(sample_count(t, r), sample_times(t, r).len());
        }
        assert_eq!(sample_count(1e300, 1e300), usize::MAX);
    }

    #[test]
    fn waypoints_are_reached_at_rest() {
        let m = Motion {
            waypoints: vec![
                Vec3::new(0.0, 0.0, -1.0),
                Vec3::new(0.2, 0.0, -1.0),
                Vec3::new(0.2, 0.1, -0.8),
            ],
            segment_duration: 2.0,
            rate: 10.0,
        };
        assert_eq!(position_at(&m, 0.0), m.waypoints[0]);
        assert_eq!(position_at(&m, 2.0), m.waypoints[1]);
        assert_eq!(position_at(&m, 4.0), m.waypoints[2]);
        assert_eq!(position_at(&m, 1.0), Vec3::new(0.1, 0.0, -1.0));
    }

    #[test]
    fn the_encoder_model_is_seeded_biased_and_quantised() {
        let d = crate::fixtures::reference_design(Vec3::zeros());
        let m = Motion {
            waypoints: vec![Vec3::new(0.0, 0.0, -1.0), Vec3::new(0.1, 0.05, -0.9)],
            segment_duration: 1.0,
            rate: 50.0,
        };
        let exact = simulate(&d, &m, &Encoder::exact()).unwrap();
        assert!(exact.rows.iter().all(|r| r.measured == r.commanded));
        let e = Encoder {
            noise: 1e-4,
            bias: [1e-3, 0.0, 0.0, 0.0, 0.0, -1e-3],
            quantisation: 1e-5,
            seed: 3,
        };
        let a = simulate(&d, &m, &e).unwrap();
        assert_eq!(a, simulate(&d, &m, &e).unwrap());
        assert_ne!(a, simulate(&d, &m, &Encoder { seed: 4, ..e }).unwrap());
        // readings are multiples of the resolution; the bias is the mean
        // error, the noise its spread
        let n = a.rows.len() as f64;
        let mut mean = [0.0; 6];
        for r in &a.rows {
            for (i, m) in mean.iter_mut().enumerate() {
                let k = r.measured[i] / 1e-5;
                assert!((k - k.round()).abs() < 1e-6, "{}", r.measured[i]);
                *m += (r.measured[i] - r.commanded[i]) / n;
            }
        }
        assert!((mean[0] - 1e-3).abs() < 1e-4 && (mean[5] + 1e-3).abs() < 1e-4 && mean[2].abs() < 1e-4);
        let var: f64 = a
            .rows
            .iter()
            .map(|r| (r.measured[2] - r.commanded[2]).powi(2))
            .sum::<f64>()
            / n;
        assert!((var.sqrt() / 1e-4 - 1.0).abs() < 0.3, "sd {}", var.sqrt());
    }

    #[test]
    fn unreachable_and_singular_points_are_refused() {
        let d = crate::fixtures::reference_design(Vec3::zeros());
        let m = |w: Vec<Vec3>| Motion {
            waypoints: w,
            segment_duration: 1.0,
            rate: 20.0,
        };
        let e = Encoder::exact();
        let inside = Vec3::new(0.0, 0.0, -1.0);
        // on the plane of the exit points: actuation-singular
        let err = simulate(&d, &m(vec![inside, Vec3::new(0.0, 0.0, 0.0)]), &e).unwrap_err();
        assert!(
            matches!(
                err,
                SimulateError::Waypoint {
                    index: 1,
                    problem: PoseProblem::Singular(Singularity::Actuation)
                }
            ),
            "{err}"
        );
        // far outside the exit-point triangle: slack cables
        let err = simulate(&d, &m(vec![Vec3::new(3.0, 0.0, -1.0), inside]), &e).unwrap_err();
        assert!(
            matches!(
                err,
                SimulateError::Waypoint {
                    index: 0,
                    problem: PoseProblem::OutsideSew
                }
            ),
            "{err}"
        );
    }

    /// A rate too low for even one period still samples the end.
    #[test]
    fn a_very_low_rate_still_ends_at_the_end() {
        for rate in [1e-10, 0.1, 0.3] {
            let t = sample_times(4.0, rate);
            assert_eq!(*t.last().unwrap(), 4.0, "rate {rate}: {t:?}");
            assert_eq!(t.len(), sample_count(4.0, rate), "rate {rate}");
        }
        assert_eq!(sample_times(4.0, 0.5), vec![0.0, 2.0, 4.0]);
    }
}
