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
pub trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// All lanes set to `v` (same instruction set as `self`).
    fn splat_like(self, v: f64) -> Self;
    /// self * b + c, fused where the instruction set has FMA (AVX2, AVX-512),
    /// two roundings on the portable path.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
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
pub struct Lanes<S: pulp::Simd> {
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

/// A 3-vector of lanes.
#[derive(Debug, Clone, Copy)]
pub struct V3<T> {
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
