//! Four f64 values that move together: the state of four scenarios in one AVX register.
//!
//! Every operation is the IEEE operation of each lane on its own, in the same order as the
//! scalar code (Rust fuses a·b + c only where `mul_add` says so), so a scenario integrated in
//! a lane gives the same bits as the scalar f64 reference. The operations are written over
//! `[f64; 4]` and vectorised by LLVM: 256-bit `vaddpd`/`vmulpd`/`vfmadd` where the caller is
//! compiled for AVX2 and FMA (`multiversion`, chosen at run time), SSE2 pairs and library
//! `fma` calls otherwise.

use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use super::real::Arith;

/// Scenarios per lane bundle.
pub const LANES: usize = 4;

#[repr(C, align(32))]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct F64x4(pub [f64; LANES]);

// SAFETY: four f64, all-zero bits are 0.0 in every lane.
unsafe impl bytemuck::Zeroable for F64x4 {}

impl F64x4 {
    #[inline(always)]
    fn map2(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        F64x4([f(self.0[0], other.0[0]), f(self.0[1], other.0[1]), f(self.0[2], other.0[2]), f(self.0[3], other.0[3])])
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        F64x4([f(self.0[0]), f(self.0[1]), f(self.0[2]), f(self.0[3])])
    }

    /// Each lane rounded down (as `f64::floor`).
    #[inline(always)]
    pub fn floor(self) -> Self {
        self.map(f64::floor)
    }

    /// Lane `l`'s value.
    #[inline(always)]
    pub fn lane(self, l: usize) -> f64 {
        self.0[l]
    }
}

macro_rules! lane_op {
    ($trait:ident, $fn:ident, $assign:ident, $afn:ident, $op:tt) => {
        impl $trait for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $fn(self, other: F64x4) -> F64x4 {
                self.map2(other, |a, b| a $op b)
            }
        }
        impl $assign for F64x4 {
            #[inline(always)]
            fn $afn(&mut self, other: F64x4) {
                *self = self.map2(other, |a, b| a $op b);
            }
        }
    };
}

lane_op!(Add, add, AddAssign, add_assign, +);
lane_op!(Sub, sub, SubAssign, sub_assign, -);
lane_op!(Mul, mul, MulAssign, mul_assign, *);

impl Div for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn div(self, other: F64x4) -> F64x4 {
        self.map2(other, |a, b| a / b)
    }
}

impl Neg for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn neg(self) -> F64x4 {
        self.map(|a| -a)
    }
}

/// A scalar every lane shares (a broadcast).
impl From<f64> for F64x4 {
    #[inline(always)]
    fn from(x: f64) -> Self {
        F64x4([x; LANES])
    }
}

impl Arith for F64x4 {
    const ZERO: Self = F64x4([0.0; LANES]);
    const ONE: Self = F64x4([1.0; LANES]);
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        F64x4([x; LANES])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f64::abs)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        self.map2(other, f64::max)
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        F64x4(std::array::from_fn(|l| self.0[l].mul_add(a.0[l], b.0[l])))
    }
    #[inline(always)]
    fn positive_or(self, if_positive: Self, otherwise: Self) -> Self {
        F64x4(std::array::from_fn(|l| if self.0[l] > 0.0 { if_positive.0[l] } else { otherwise.0[l] }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_lane_is_its_scalar_operation() {
        let a = F64x4([1.5, -2.0, 1e-300, f64::NAN]);
        let b = F64x4([0.1, 3.0, 1e300, 2.0]);
        for l in 0..LANES {
            let (x, y) = (a.0[l], b.0[l]);
            let same = |got: f64, want: f64| got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan());
            assert!(same((a + b).lane(l), x + y));
            assert!(same((a - b).lane(l), x - y));
            assert!(same((a * b).lane(l), x * y));
            assert!(same((a / b).lane(l), x / y));
            assert!(same((-a).lane(l), -x));
            assert!(same(a.abs().lane(l), x.abs()));
            assert!(same(a.max(b).lane(l), x.max(y)));
            assert!(same(b.sqrt().lane(l), y.sqrt()));
            assert!(same(a.mul_add(b, a).lane(l), x.mul_add(y, x)));
        }
    }
}
