//! Lane types for the batch kernels: the same kernel source runs on one pose
//! (`f64`) or on eight poses at a time (`F8`, structure of arrays).
//!
//! `F8` is a plain `[f64; 8]` with element-wise operations written as fixed
//! loops; inside a function compiled for AVX-512 or AVX2 (see
//! [`crate::kernel::batch`]) LLVM turns each into one or two vector
//! instructions. The arithmetic is identical to the scalar path, lane by lane.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Arithmetic the kernels need, for one lane (`f64`) or several (`F8`).
pub trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// All lanes set to `v`.
    fn splat(v: f64) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// Larger of the two (either one if NaN is involved).
    fn max(self, o: Self) -> Self;
    /// `then` where `self <= bound`, else `otherwise`, lane by lane.
    fn select_le(self, bound: Self, then: Self, otherwise: Self) -> Self;
}

impl Lane for f64 {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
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
    fn select_le(self, bound: Self, then: Self, otherwise: Self) -> Self {
        if self <= bound {
            then
        } else {
            otherwise
        }
    }
}

/// Number of poses per [`F8`].
pub const WIDTH: usize = 8;

/// Eight f64 lanes, 64-byte aligned (one AVX-512 register).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub struct F8(pub [f64; WIDTH]);

macro_rules! lanewise_binop {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for F8 {
            type Output = F8;
            #[inline(always)]
            fn $method(self, o: F8) -> F8 {
                let mut r = self.0;
                for i in 0..WIDTH {
                    r[i] = r[i] $op o.0[i];
                }
                F8(r)
            }
        }
    };
}
lanewise_binop!(Add, add, +);
lanewise_binop!(Sub, sub, -);
lanewise_binop!(Mul, mul, *);
lanewise_binop!(Div, div, /);

impl Neg for F8 {
    type Output = F8;
    #[inline(always)]
    fn neg(self) -> F8 {
        let mut r = self.0;
        for x in &mut r {
            *x = -*x;
        }
        F8(r)
    }
}

impl Lane for F8 {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        F8([v; WIDTH])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let mut r = self.0;
        for x in &mut r {
            *x = x.sqrt();
        }
        F8(r)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        let mut r = self.0;
        for x in &mut r {
            *x = x.abs();
        }
        F8(r)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        let mut r = self.0;
        for i in 0..WIDTH {
            r[i] = if r[i] > o.0[i] { r[i] } else { o.0[i] };
        }
        F8(r)
    }
    #[inline(always)]
    fn select_le(self, bound: Self, then: Self, otherwise: Self) -> Self {
        let mut r = otherwise.0;
        for i in 0..WIDTH {
            if self.0[i] <= bound.0[i] {
                r[i] = then.0[i];
            }
        }
        F8(r)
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
    /// All lanes of each component set from a constant vector.
    #[inline(always)]
    pub fn splat(v: [f64; 3]) -> Self {
        V3 {
            x: T::splat(v[0]),
            y: T::splat(v[1]),
            z: T::splat(v[2]),
        }
    }
    /// self - o
    #[inline(always)]
    pub fn sub(self, o: Self) -> Self {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
    /// self x o
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        V3 {
            x: self.y * o.z - self.z * o.y,
            y: self.z * o.x - self.x * o.z,
            z: self.x * o.y - self.y * o.x,
        }
    }
    /// self . o
    #[inline(always)]
    pub fn dot(self, o: Self) -> T {
        self.x * o.x + self.y * o.y + self.z * o.z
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
    /// a self - b o (component-wise combination used by eq. 8).
    #[inline(always)]
    pub fn comb(self, a: T, o: Self, b: T) -> Self {
        V3 {
            x: self.x * a - o.x * b,
            y: self.y * a - o.y * b,
            z: self.z * a - o.z * b,
        }
    }
}
