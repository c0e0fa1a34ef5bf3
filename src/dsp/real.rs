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
    /// tanh, as x·P(x²)/Q(x²) of [`TANH_NUMERATOR`] and [`TANH_DENOMINATOR`] on x clamped to
    /// ±[`TANH_CLAMP`]: within 3·10⁻⁷ of tanh everywhere, odd, in the operations the shader
    /// writes (so the twin keeps its bits) and in lane arithmetic (so it vectorises, where a
    /// library tanh is a call per lane).
    #[inline(always)]
    fn tanh(self) -> Self {
        let limit = Self::from_f64(TANH_CLAMP);
        let x = -(-self.max(-limit)).max(-limit);
        let x2 = x * x;
        x * horner(x2, &TANH_NUMERATOR) / horner(x2, &TANH_DENOMINATOR)
    }
}

/// The polynomial of `coefficients` (lowest power first) at `x`, by Horner's rule.
#[inline(always)]
fn horner<R: Arith>(x: R, coefficients: &[f64]) -> R {
    let last = coefficients.len() - 1;
    let mut p = R::from_f64(coefficients[last]);
    for i in (0..last).rev() {
        p = p.mul_add(x, R::from_f64(coefficients[i]));
    }
    p
}

/// Where [`Arith::tanh`] clamps its argument: past it the approximation's tanh rounds to 1 in
/// f32 (the constants of Eigen's `generic_fast_tanh_float`, a minimax fit).
pub const TANH_CLAMP: f64 = 7.905_311_107_635_498;

/// [`Arith::tanh`]'s numerator P(x²), lowest power first.
pub const TANH_NUMERATOR: [f64; 7] = [
    4.893_524_558_917_86e-3,
    6.372_619_288_754_36e-4,
    1.485_722_357_179_79e-5,
    5.122_297_090_371_14e-8,
    -8.604_671_522_137_35e-11,
    2.000_187_904_824_77e-13,
    -2.760_768_477_423_55e-16,
];

/// [`Arith::tanh`]'s denominator Q(x²), lowest power first.
pub const TANH_DENOMINATOR: [f64; 4] =
    [4.893_525_185_543_85e-3, 2.268_434_632_439_00e-3, 1.185_347_056_866_54e-4, 1.198_258_394_667_02e-6];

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
    fn tanh_is_within_its_bound_of_the_librarys_and_saturates() {
        let mut worst: (f64, f64) = (0.0, 0.0);
        for i in -300_000..=300_000 {
            let x = i as f64 * 1e-4;
            worst.0 = worst.0.max((Arith::tanh(x) - x.tanh()).abs());
            worst.1 = worst.1.max((Arith::tanh(x as f32) as f64 - x.tanh()).abs());
            assert_eq!(Arith::tanh(-x), -Arith::tanh(x), "odd at {x}");
        }
        assert!(worst.0 < 3e-7 && worst.1 < 5e-7, "worst error (f64, f32) {worst:?}");
        assert!((Arith::tanh(1e-9) / 1e-9 - 1.0).abs() < 2e-7, "slope 1 at 0");
        for x in [TANH_CLAMP, 1e3, f64::INFINITY] {
            assert_eq!(Arith::tanh(x), Arith::tanh(TANH_CLAMP));
            assert!((Arith::tanh(-x as f32) + 1.0).abs() < 3e-7);
        }
    }
}
