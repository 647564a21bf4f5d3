//! Lane types for the batch kernels: the same kernel source runs on one pose
//! (`f64`) or on a register of poses (`Lanes<S>`, structure of arrays).
//!
//! `Lanes<S>` wraps a `pulp` SIMD register type together with its
//! instruction-set token `S` (AVX-512: 8 poses, AVX2: 4, scalar: 1), so the
//! kernels can be written with ordinary operators. pulp selects the
//! instruction set at run time from a default release build. Dot and cross
//! products use fused multiply-add where the instruction set has it, so SIMD
//! and portable results agree to rounding, not bit for bit.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Arithmetic the kernels need, for one lane (`f64`) or several (`Lanes`).
pub(crate) trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// All lanes set to `v` (same instruction set as `self`).
    fn splat_like(self, v: f64) -> Self;
    /// self * b + c, fused where the instruction set has FMA (AVX2, AVX-512),
    /// two roundings on the portable path.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// Square root (correctly rounded).
    fn sqrt(self) -> Self;
    /// 1 / sqrt(self) for positive, finite lanes, within ~1 ulp: with AVX-512
    /// the 14-bit estimate `vrsqrt14pd` refined by one fourth-order step on the
    /// FMA ports (the divider is the bottleneck of the kernels: one zmm square
    /// root costs ~24 cycles of it); elsewhere 1 / sqrt (two roundings). 0 and
    /// +inf give NaN with the estimate: callers clamp first.
    fn rsqrt(self) -> Self;
    /// True when [`Lane::rsqrt`] runs on an estimate (cheaper than a square
    /// root), false when it is 1 / sqrt. A constant per type, folded away.
    fn has_rsqrt_estimate(self) -> bool;
    /// Absolute value.
    fn abs(self) -> Self;
    /// Larger of the two.
    fn max(self, o: Self) -> Self;
    /// Smaller of the two.
    fn min(self, o: Self) -> Self;
    /// `then` where `self <= bound`, else `otherwise`, lane by lane.
    fn select_le(self, bound: Self, then: Self, otherwise: Self) -> Self;
}

impl Lane for f64 {
    #[inline(always)]
    fn splat_like(self, v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        self * b + c
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn rsqrt(self) -> Self {
        1.0 / f64::sqrt(self)
    }
    #[inline(always)]
    fn has_rsqrt_estimate(self) -> bool {
        false
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        if self > o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        if self < o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn select_le(self, bound: Self, then: Self, otherwise: Self) -> Self {
        if self <= bound {
            then
        } else {
            otherwise
        }
    }
}

/// A SIMD register of f64 lanes with its instruction-set token.
#[derive(Clone, Copy)]
pub(crate) struct Lanes<S: pulp::Simd> {
    /// the instruction-set token (zero-sized)
    pub simd: S,
    /// the register
    pub v: S::f64s,
}

macro_rules! lanes_binop {
    ($trait:ident, $method:ident, $f:ident) => {
        impl<S: pulp::Simd> $trait for Lanes<S> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, o: Self) -> Self {
                Lanes {
                    simd: self.simd,
                    v: self.simd.$f(self.v, o.v),
                }
            }
        }
    };
}
lanes_binop!(Add, add, add_f64s);
lanes_binop!(Sub, sub, sub_f64s);
lanes_binop!(Mul, mul, mul_f64s);
lanes_binop!(Div, div, div_f64s);

impl<S: pulp::Simd> Neg for Lanes<S> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Lanes {
            simd: self.simd,
            v: self.simd.neg_f64s(self.v),
        }
    }
}

impl<S: pulp::Simd> Lane for Lanes<S> {
    #[inline(always)]
    fn splat_like(self, v: f64) -> Self {
        Lanes {
            simd: self.simd,
            v: self.simd.splat_f64s(v),
        }
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        Lanes {
            simd: self.simd,
            v: self.simd.mul_add_e_f64s(self.v, b.v, c.v),
        }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Lanes {
            simd: self.simd,
            v: self.simd.sqrt_f64s(self.v),
        }
    }
    #[inline(always)]
    fn rsqrt(self) -> Self {
        match rsqrt_estimate(self.simd, self.v) {
            Some(y) => refine_rsqrt(self, Lanes { simd: self.simd, v: y }),
            None => self.splat_like(1.0) / self.sqrt(),
        }
    }
    #[inline(always)]
    fn has_rsqrt_estimate(self) -> bool {
        is_v4::<S>()
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Lanes {
            simd: self.simd,
            v: self.simd.abs_f64s(self.v),
        }
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Lanes {
            simd: self.simd,
            v: self.simd.max_f64s(self.v, o.v),
        }
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        Lanes {
            simd: self.simd,
            v: self.simd.min_f64s(self.v, o.v),
        }
    }
    #[inline(always)]
    fn select_le(self, bound: Self, then: Self, otherwise: Self) -> Self {
        let m = self.simd.less_than_or_equal_f64s(self.v, bound.v);
        Lanes {
            simd: self.simd,
            v: self.simd.select_f64s(m, then.v, otherwise.v),
        }
    }
}

/// Two SIMD registers of f64 lanes treated as one lane type: every
/// operation is issued for both registers back to back, so two independent
/// dependency chains interleave instruction by instruction and the long
/// square-root and division latencies overlap.
#[derive(Clone, Copy)]
pub(crate) struct Lanes2<S: pulp::Simd> {
    /// the instruction-set token (zero-sized)
    pub simd: S,
    /// the registers
    pub v: [S::f64s; 2],
}

macro_rules! lanes2_binop {
    ($trait:ident, $method:ident, $f:ident) => {
        impl<S: pulp::Simd> $trait for Lanes2<S> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, o: Self) -> Self {
                let s = self.simd;
                Lanes2 {
                    simd: s,
                    v: [s.$f(self.v[0], o.v[0]), s.$f(self.v[1], o.v[1])],
                }
            }
        }
    };
}
lanes2_binop!(Add, add, add_f64s);
lanes2_binop!(Sub, sub, sub_f64s);
lanes2_binop!(Mul, mul, mul_f64s);
lanes2_binop!(Div, div, div_f64s);

impl<S: pulp::Simd> Neg for Lanes2<S> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        let s = self.simd;
        Lanes2 {
            simd: s,
            v: [s.neg_f64s(self.v[0]), s.neg_f64s(self.v[1])],
        }
    }
}

macro_rules! lanes2_unary {
    ($method:ident, $f:ident) => {
        #[inline(always)]
        fn $method(self) -> Self {
            let s = self.simd;
            Lanes2 {
                simd: s,
                v: [s.$f(self.v[0]), s.$f(self.v[1])],
            }
        }
    };
}

impl<S: pulp::Simd> Lane for Lanes2<S> {
    #[inline(always)]
    fn splat_like(self, v: f64) -> Self {
        let r = self.simd.splat_f64s(v);
        Lanes2 {
            simd: self.simd,
            v: [r, r],
        }
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        let s = self.simd;
        Lanes2 {
            simd: s,
            v: [
                s.mul_add_e_f64s(self.v[0], b.v[0], c.v[0]),
                s.mul_add_e_f64s(self.v[1], b.v[1], c.v[1]),
            ],
        }
    }
    lanes2_unary!(sqrt, sqrt_f64s);
    #[inline(always)]
    fn rsqrt(self) -> Self {
        let s = self.simd;
        match (rsqrt_estimate(s, self.v[0]), rsqrt_estimate(s, self.v[1])) {
            (Some(a), Some(b)) => refine_rsqrt(self, Lanes2 { simd: s, v: [a, b] }),
            _ => self.splat_like(1.0) / self.sqrt(),
        }
    }
    #[inline(always)]
    fn has_rsqrt_estimate(self) -> bool {
        is_v4::<S>()
    }
    lanes2_unary!(abs, abs_f64s);
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        let s = self.simd;
        Lanes2 {
            simd: s,
            v: [s.max_f64s(self.v[0], o.v[0]), s.max_f64s(self.v[1], o.v[1])],
        }
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        let s = self.simd;
        Lanes2 {
            simd: s,
            v: [s.min_f64s(self.v[0], o.v[0]), s.min_f64s(self.v[1], o.v[1])],
        }
    }
    #[inline(always)]
    fn select_le(self, bound: Self, then: Self, otherwise: Self) -> Self {
        let s = self.simd;
        let m0 = s.less_than_or_equal_f64s(self.v[0], bound.v[0]);
        let m1 = s.less_than_or_equal_f64s(self.v[1], bound.v[1]);
        Lanes2 {
            simd: s,
            v: [
                s.select_f64s(m0, then.v[0], otherwise.v[0]),
                s.select_f64s(m1, then.v[1], otherwise.v[1]),
            ],
        }
    }
}

/// True when `S` is pulp's AVX-512 token (resolved at compile time).
#[inline(always)]
fn is_v4<S: pulp::Simd>() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::any::TypeId::of::<S>() == std::any::TypeId::of::<pulp::x86::V4>()
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// AVX-512's `vrsqrt14pd` (relative error < 2^-14) when `S` is pulp's
/// AVX-512 token, `None` for every other instruction set (AVX2 has no f64
/// estimate).
#[inline(always)]
fn rsqrt_estimate<S: pulp::Simd>(simd: S, x: S::f64s) -> Option<S::f64s> {
    #[cfg(target_arch = "x86_64")]
    {
        use std::mem::transmute_copy;
        if is_v4::<S>() {
            // SAFETY: S is V4, so S::f64s is f64x8 (same type, same layout).
            unsafe {
                let v4: pulp::x86::V4 = transmute_copy(&simd);
                let x: pulp::f64x8 = transmute_copy(&x);
                let y: pulp::f64x8 = pulp::cast(v4.avx512f._mm512_rsqrt14_pd(pulp::cast(x)));
                return Some(transmute_copy(&y));
            }
        }
    }
    let _ = (simd, x);
    None
}

/// One fourth-order correction of an estimate y of 1/sqrt(x): with
/// e = 1 - x y^2, 1/sqrt(x) = y (1 - e)^(-1/2) = y (1 + e/2 + 3e^2/8 + 5e^3/16 + ...),
/// so the relative error goes from |e| / 2 < 2^-14 to about 35 e^4 / 128 < 2^-53
/// (rounding level) in six FMA-port operations (two Newton steps take eight).
#[inline(always)]
fn refine_rsqrt<T: Lane>(x: T, y: T) -> T {
    let e = (-(x * y)).mul_add(y, x.splat_like(1.0));
    let p = e
        .mul_add(x.splat_like(5.0 / 16.0), x.splat_like(3.0 / 8.0))
        .mul_add(e, x.splat_like(0.5));
    (y * e).mul_add(p, y)
}

/// A 3-vector of lanes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct V3<T> {
    /// x
    pub x: T,
    /// y
    pub y: T,
    /// z
    pub z: T,
}

impl<T: Lane> V3<T> {
    /// Each component set from a constant vector, in the lanes of `like`.
    #[inline(always)]
    pub fn splat(like: T, v: [f64; 3]) -> Self {
        V3 {
            x: like.splat_like(v[0]),
            y: like.splat_like(v[1]),
            z: like.splat_like(v[2]),
        }
    }
    /// self x o
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        V3 {
            x: self.y.mul_add(o.z, -(self.z * o.y)),
            y: self.z.mul_add(o.x, -(self.x * o.z)),
            z: self.x.mul_add(o.y, -(self.y * o.x)),
        }
    }
    /// self . o
    #[inline(always)]
    pub fn dot(self, o: Self) -> T {
        self.x.mul_add(o.x, self.y.mul_add(o.y, self.z * o.z))
    }
    /// s self
    #[inline(always)]
    pub fn scale(self, s: T) -> Self {
        V3 {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
}

impl<T: Lane> Add for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V3 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}

impl<T: Lane> Sub for V3<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Inputs from 1e-300 to 1e300 with varied mantissas, and the extremes.
    fn inputs() -> Vec<f64> {
        let mut xs: Vec<f64> = (0..6000)
            .map(|i| {
                let m = 1.0 + (i as f64 * 0.618_033_988_75).fract();
                m * 10f64.powf(-300.0 + 0.1 * i as f64)
            })
            .collect();
        xs.extend([f64::MIN_POSITIVE, 1.0, 4.0, 0.25, 2.0, 3.0, f64::MAX / 4.0, f64::MAX]);
        // subnormals: the kernels' clamp is the smallest one
        xs.extend([
            f64::from_bits(1),
            f64::from_bits(3),
            f64::from_bits(1 << 30),
            f64::MIN_POSITIVE / 3.0,
        ]);
        xs
    }

    /// Largest error of `f` against 1 / sqrt(x) in f64, in units of eps (of
    /// the result, so subnormal inputs count like any other).
    fn worst_rsqrt_error(f: impl Fn(&[f64; 8]) -> [f64; 8]) -> f64 {
        let xs = inputs();
        let mut worst: f64 = 0.0;
        for c in xs.chunks(8) {
            let mut x = [1.0; 8];
            x[..c.len()].copy_from_slice(c);
            let y = f(&x);
            for (xi, yi) in x.iter().zip(y) {
                let exact = 1.0 / xi.sqrt();
                worst = worst.max(((yi - exact) / exact).abs() / f64::EPSILON);
            }
        }
        worst
    }

    #[test]
    fn rsqrt_is_accurate_at_every_level() {
        let scalar = worst_rsqrt_error(|x| x.map(|v| v.rsqrt()));
        assert_eq!(scalar, 0.0);
        #[cfg(target_arch = "x86_64")]
        {
            if let Some(simd) = pulp::x86::V4::try_new() {
                use pulp::Simd;
                // the estimate path must really be taken
                assert!(rsqrt_estimate(simd, simd.splat_f64s(2.0)).is_some());
                assert!(Lanes {
                    simd,
                    v: simd.splat_f64s(2.0)
                }
                .has_rsqrt_estimate());
                let e = worst_rsqrt_error(|x| {
                    let v = Lanes {
                        simd,
                        v: pulp::cast(*x),
                    }
                    .rsqrt();
                    pulp::cast(v.v)
                });
                // measured 1.13 (against 1 / sqrt, itself within 0.75 eps)
                assert!(e <= 1.5, "AVX-512 rsqrt is {e} eps off");
                let two = Lanes2 {
                    simd,
                    v: [simd.splat_f64s(2.0); 2],
                }
                .rsqrt();
                let two: [f64; 8] = pulp::cast(two.v[1]);
                assert!((two[0] - std::f64::consts::FRAC_1_SQRT_2).abs() <= 2.0 * f64::EPSILON);
            }
            if let Some(simd) = pulp::x86::V3::try_new() {
                use pulp::Simd;
                assert!(rsqrt_estimate(simd, simd.splat_f64s(2.0)).is_none());
                assert!(!Lanes {
                    simd,
                    v: simd.splat_f64s(2.0)
                }
                .has_rsqrt_estimate());
            }
        }
    }
}
