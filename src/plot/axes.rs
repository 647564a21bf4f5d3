//! Numbers on axes: value ranges (clipped at percentiles), linear and log
//! ticks, tick labels and number formatting.

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};

/// A value range chosen from data, maybe clipped at percentiles.
#[derive(Debug, Clone, Copy)]
pub(super) struct DataRange {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) clipped_lo: bool,
    pub(super) clipped_hi: bool,
    pub(super) min: f64,
    pub(super) max: f64,
}

/// Range of finite `vals`: [min, max], except that a tail reaching beyond the
/// bulk ([q, 1-q] quantiles, spread s) by more than `trigger`*s is clipped to
/// the quantile plus `keep`*s. Fewer than 20 values are never clipped.
pub(super) fn robust_range(vals: &mut [f64], q: f64, trigger: f64, keep: f64) -> Option<DataRange> {
    if vals.is_empty() {
        return None;
    }
    vals.sort_by(f64::total_cmp);
    let n = vals.len();
    let (min, max) = (vals[0], vals[n - 1]);
    let mut r = DataRange {
        lo: min,
        hi: max,
        clipped_lo: false,
        clipped_hi: false,
        min,
        max,
    };
    if n >= 20 {
        let quant = |p: f64| vals[((p * (n - 1) as f64).round() as usize).min(n - 1)];
        let (qlo, qhi) = (quant(q), quant(1.0 - q));
        let spread = qhi - qlo;
        if spread > 0.0 {
            if max > qhi + trigger * spread {
                r.hi = qhi + keep * spread;
                r.clipped_hi = true;
            }
            if min < qlo - trigger * spread {
                r.lo = qlo - keep * spread;
                r.clipped_lo = true;
            }
        }
    }
    if r.hi <= r.lo {
        let d = if r.lo != 0.0 { 0.05 * r.lo.abs() } else { 0.5 };
        r.lo -= d;
        r.hi += d;
    }
    Some(r)
}

/// An axis: range (in plotted, maybe log10, coordinates), ticks and labels.
#[derive(Debug, Clone)]
pub(super) struct Axis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) ticks: Vec<f64>,
    pub(super) minor: Vec<f64>,
    /// coordinates are log10 of the value
    log: bool,
    /// log axis with ticks at decades only
    decades: bool,
    /// linear tick step (for label precision)
    step: f64,
    /// labels in scientific notation
    sci: bool,
}

fn nice_step(span: f64, target: usize) -> f64 {
    let raw = span / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let nice = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

fn linear_ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, f64) {
    let step = nice_step(hi - lo, target);
    if !(step.is_finite() && step > 0.0) {
        return (vec![lo, hi], hi - lo);
    }
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    let ticks = (first..=last.min(first.saturating_add(100)))
        .map(|k| {
            let v = k as f64 * step;
            if v.abs() < step * 1e-9 {
                0.0
            } else {
                v
            }
        })
        .collect();
    (ticks, step)
}

pub(super) fn linear_axis(lo: f64, hi: f64, target: usize) -> Axis {
    let (ticks, step) = linear_ticks(lo, hi, target);
    let big = ticks.iter().fold(0f64, |m, t| m.max(t.abs()));
    Axis {
        lo,
        hi,
        ticks,
        minor: Vec::new(),
        log: false,
        decades: false,
        step,
        sci: big >= 1e5 || (big > 0.0 && big < 1e-3),
    }
}

/// An axis over log10 coordinates [lo, hi].
pub(super) fn log_axis(lo: f64, hi: f64, target: usize) -> Axis {
    let k0 = (lo - 1e-9).ceil() as i64;
    let k1 = (hi + 1e-9).floor() as i64;
    let count = (k1 - k0 + 1).max(0) as usize;
    let mut axis = Axis {
        lo,
        hi,
        ticks: Vec::new(),
        minor: Vec::new(),
        log: true,
        decades: false,
        step: 1.0,
        sci: false,
    };
    if hi - lo >= 2.5 && count >= 2 {
        let stride = count.div_ceil(target.max(2)).max(1) as i64;
        axis.decades = true;
        axis.ticks = (k0..=k1)
            .filter(|k| k.rem_euclid(stride) == 0)
            .map(|k| k as f64)
            .collect();
        if axis.ticks.len() < 2 {
            axis.ticks = vec![k0 as f64, k1 as f64];
        }
        if stride == 1 && count <= 12 {
            for k in (k0 - 1)..=k1 {
                for m in 2..=9 {
                    let t = k as f64 + (m as f64).log10();
                    if t > lo && t < hi {
                        axis.minor.push(t);
                    }
                }
            }
        }
        return axis;
    }
    // less than 2.5 decades: ticks at 1, 2, 5 x 10^k (plain numbers), minor
    // ticks at the other multiples; less than ~3 such ticks: linear ticks of the value
    let mut ticks = Vec::new();
    for k in (k0 - 1)..=(k1 + 1) {
        for m in 1..=9 {
            let t = k as f64 + (m as f64).log10();
            if t >= lo - 1e-9 && t <= hi + 1e-9 {
                if [1, 2, 5].contains(&m) {
                    ticks.push(t);
                } else {
                    axis.minor.push(t);
                }
            }
        }
    }
    if ticks.len() < 3 {
        axis.minor.clear();
        let (vt, _) = linear_ticks(10f64.powf(lo), 10f64.powf(hi), target);
        ticks = vt.into_iter().filter(|v| *v > 0.0).map(f64::log10).collect();
    }
    axis.ticks = ticks;
    axis
}

/// The axis as a plotters coordinate: linear in the plotted coordinate, with
/// exactly our ticks (bold) and minor ticks (light), labelled by `label`.
impl Ranged for Axis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = (v - self.lo) / (self.hi - self.lo);
        let len = (limit.1 - limit.0) as f64;
        if len >= 0.0 {
            limit.0 + (len * t + 1e-3).floor() as i32
        } else {
            limit.0 + (len * t - 1e-3).ceil() as i32
        }
    }
    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.ticks.clone()
        }
    }
    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

impl ValueFormatter<f64> for Axis {
    fn format(v: &f64) -> String {
        fmt_sig(*v, 3)
    }
    fn format_ext(&self, v: &f64) -> String {
        self.label(*v)
    }
}

impl Axis {
    pub(super) fn label(&self, t: f64) -> String {
        if self.log {
            if self.decades {
                format!("10{}", superscript(t.round() as i64))
            } else {
                fmt_sig(10f64.powf(t), 3)
            }
        } else {
            fmt_tick(t, self.step, self.sci)
        }
    }
}

fn superscript(k: i64) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    k.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            d => d.to_digit(10).map_or(d, |i| DIGITS[i as usize]),
        })
        .collect()
}

fn trim_zeros(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A tick label with the precision of the tick step.
fn fmt_tick(v: f64, step: f64, sci: bool) -> String {
    if v == 0.0 || v.abs() < step * 1e-9 {
        return "0".into();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    if sci {
        // the exponent form of the formatter, not v / 10^exp (which overflows
        // for subnormal v and printed "infe-324")
        let exp = v.abs().log10().floor();
        let digits = (exp - step.log10().floor()).clamp(0.0, 4.0) as usize;
        let s = format!("{v:.digits$e}");
        match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", trim_zeros(m.to_string())),
            None => s,
        }
    } else {
        let decimals = (-(step.log10() + 1e-9).floor()).clamp(0.0, 10.0) as usize;
        format!("{v:.decimals$}")
    }
}

/// `v` with about `sig` significant digits, scientific when very large/small.
pub(crate) fn fmt_sig(v: f64, sig: usize) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{:.*e}", sig.saturating_sub(1), v);
        return match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", trim_zeros(m.to_string())),
            None => s,
        };
    }
    let decimals = (sig as f64 - 1.0 - a.log10().floor()).clamp(0.0, 8.0) as usize;
    trim_zeros(format!("{v:.decimals$}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_of_extreme_values() {
        assert_eq!(fmt_tick(5e-324, 5e-324, true), "5e-324");
        assert_eq!(fmt_tick(1.5e300, 1e299, true), "1.5e300");
        assert_eq!(fmt_tick(-2.5e-7, 1e-8, true), "-2.5e-7");
        assert_eq!(fmt_tick(f64::INFINITY, 1.0, true), "inf");
    }

    #[test]
    fn ticks_and_labels() {
        let a = log_axis(-3.2, 2.1, 8);
        assert_eq!(a.ticks, vec![-3.0, -2.0, -1.0, 0.0, 1.0, 2.0]);
        assert_eq!(a.label(-3.0), "10⁻³");
        let b = log_axis(0.1, 0.9, 6);
        assert!(b.ticks.len() >= 2 && !b.decades, "{:?}", b.ticks);
        assert_eq!(b.label(2f64.log10()), "2");
        let c = linear_axis(-0.05, 1.05, 6);
        assert_eq!(c.ticks.len(), 6);
        assert_eq!(c.label(0.4), "0.4");
        assert_eq!(fmt_sig(3.21e6, 3), "3.21e6");
        assert_eq!(fmt_sig(0.012345, 3), "0.0123");
        let d = linear_axis(0.0, 3e6, 4);
        assert_eq!(d.label(1e6), "1e6");
        let mut v: Vec<f64> = (1..=200).map(|i| 1.0 / (i as f64 * 0.005)).collect();
        let r = robust_range(&mut v, 0.05, 1.5, 0.5).unwrap();
        assert!(r.clipped_hi && r.hi < 100.0 && r.max == 200.0, "{r:?}");
    }
}
