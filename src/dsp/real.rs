//! The scalar the solver is written over: f64 on the CPU reference path, f32 on the GPU
//! (and in the CPU emulation of the GPU's arithmetic). The stages of a step need only
//! [`Arith`], so they also run over [`super::lanes::Lanes`]: four f64 or eight f32 scenarios
//! at once.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A coefficient of a step over `R`: `R` itself, or a scalar that every lane of `R` shares
/// (converted by a broadcast, so a shared coefficient costs one scalar, not a lane-wide copy).
pub(crate) trait Coef<R>: Copy + Into<R> {}

impl<R, C: Copy + Into<R>> Coef<R> for C {}

/// The arithmetic of one integration step: what a scalar and a bundle of SIMD lanes share.
pub trait Arith:
    Copy
    + Send
    + Sync
    + Default
    + Debug
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + bytemuck::Zeroable
{
    /// The scalar of each lane (the type itself for a scalar).
    type Scalar: Real;
    const ZERO: Self;
    const ONE: Self;
    /// The lanes of `values`, one value after another: an element-wise loop over them is
    /// vectorised along the array, where a loop over the values themselves may be vectorised
    /// across values, with every register transposed in and out.
    fn flat(values: &[Self]) -> &[Self::Scalar];
    fn flat_mut(values: &mut [Self]) -> &mut [Self::Scalar];
    /// The value (in every lane).
    fn from_f64(x: f64) -> Self;
    fn abs(self) -> Self;
    fn max(self, other: Self) -> Self;
    /// `if_positive` where self > 0, else `otherwise` (lane by lane; `select` in WGSL).
    fn positive_or(self, if_positive: Self, otherwise: Self) -> Self;
    /// self·a + b: in f64 (the reference) rounded once, one instruction where the CPU has
    /// FMA and a correctly rounded library call where it has not, so the bits are the same on
    /// both; in f32 (the GPU's arithmetic) rounded twice, as the shader writes it (WGSL leaves
    /// a·b + c's fusion to the adapter; lavapipe does not fuse, and the twin keeps its bits).
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// tanh of the value clamped to ±[`TANH_CLAMP`], where tanh is 1 to the last bit of f64
    /// (a shader's exp-based tanh overflows to NaN past about ±44 in f32).
    fn tanh(self) -> Self;
}

/// Where [`Arith::tanh`] clamps its argument: tanh(20) = 1 − 8.5·10⁻¹⁸ rounds to 1 in f64 and f32.
pub const TANH_CLAMP: f64 = 20.0;

/// A scalar: one value, ordered, convertible back to f64 and to a sample index.
pub trait Real: Arith + PartialOrd {
    fn to_f64(self) -> f64;
    fn floor(self) -> Self;
    /// Truncation to an unsigned sample index (the value is known to be ≥ 0).
    fn to_index(self) -> u32;
}

macro_rules! impl_real {
    ($t:ty, $mul_add:expr) => {
        impl Arith for $t {
            type Scalar = $t;
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            #[inline(always)]
            fn flat(values: &[Self]) -> &[Self] {
                values
            }
            #[inline(always)]
            fn flat_mut(values: &mut [Self]) -> &mut [Self] {
                values
            }
            #[inline(always)]
            fn from_f64(x: f64) -> Self {
                x as $t
            }
            #[inline(always)]
            fn abs(self) -> Self {
                <$t>::abs(self)
            }
            #[inline(always)]
            fn max(self, other: Self) -> Self {
                <$t>::max(self, other)
            }
            #[inline(always)]
            fn mul_add(self, a: Self, b: Self) -> Self {
                $mul_add(self, a, b)
            }
            #[inline(always)]
            fn tanh(self) -> Self {
                let limit = TANH_CLAMP as $t;
                self.clamp(-limit, limit).tanh()
            }
            #[inline(always)]
            fn positive_or(self, if_positive: Self, otherwise: Self) -> Self {
                if self > 0.0 {
                    if_positive
                } else {
                    otherwise
                }
            }
        }
        impl Real for $t {
            #[inline(always)]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline(always)]
            fn floor(self) -> Self {
                <$t>::floor(self)
            }
            #[inline(always)]
            fn to_index(self) -> u32 {
                self as u32
            }
        }
    };
}

impl_real!(f32, |x: f32, a: f32, b: f32| x * a + b);
impl_real!(f64, f64::mul_add);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clamped_tanh_is_tanh_and_saturates_to_one() {
        assert_eq!(Arith::tanh(0.5f64), 0.5f64.tanh());
        assert_eq!(Arith::tanh(-3.0f32), (-3.0f32).tanh());
        for x in [TANH_CLAMP, 1e3, f64::INFINITY] {
            assert_eq!(Arith::tanh(x), 1.0);
            assert_eq!(Arith::tanh(-x as f32), -1.0);
        }
        assert_eq!(TANH_CLAMP.tanh(), 1.0, "the clamp changes no f64 value");
    }
}
