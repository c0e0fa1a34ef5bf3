//! Values that move together: the state of several scenarios in one AVX register, four in
//! f64 (`Lanes<f64, 4>`, the reference) or eight in f32 (`Lanes<f32, 8>`, the GPU's arithmetic).
//!
//! Every operation is the IEEE operation of each lane on its own, in the same order as the
//! scalar code (Rust fuses a·b + c only where `mul_add` says so), so a scenario integrated in
//! a lane gives the same bits as the scalar code at its precision. The operations are loops
//! over `[T; N]` that LLVM vectorises: 256-bit `vaddpd`/`vmulps`/`vfmadd` where the caller is
//! compiled for AVX2 and FMA (`multiversion`, chosen at run time), SSE2 pairs and library
//! `fma` calls otherwise.

// Indexed loops on purpose: iterator adaptors may be left out of line, and then compiled
// without the AVX of the step that calls them.
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use super::real::{Arith, Real};

/// `N` scenarios' values of one quantity, aligned as one 256-bit register.
#[repr(C, align(32))]
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Lanes<T, const N: usize>(pub(crate) [T; N]);

// SAFETY: an array of f32 or f64; all-zero bits are 0.0 in every lane.
unsafe impl<T: Real, const N: usize> bytemuck::Zeroable for Lanes<T, N> {}

impl<T: Real, const N: usize> Default for Lanes<T, N> {
    fn default() -> Self {
        Lanes([T::ZERO; N])
    }
}

impl<T: Real, const N: usize> Lanes<T, N> {
    /// `Lanes` is `repr(C)` over `[T; N]`: checked to hold no padding, so that
    /// [`Arith::flat`] may view an array of it as its scalars.
    const NO_PADDING: () = assert!(std::mem::size_of::<Self>() == N * std::mem::size_of::<T>(), "lanes with padding");

    // Plain loops, not `array::from_fn`: its closures are not inlined into the AVX version.
    #[inline(always)]
    fn map2(self, other: Self, f: impl Fn(T, T) -> T) -> Self {
        let mut out = self.0;
        for l in 0..N {
            out[l] = f(self.0[l], other.0[l]);
        }
        Lanes(out)
    }

    #[inline(always)]
    fn map(self, f: impl Fn(T) -> T) -> Self {
        let mut out = self.0;
        for l in 0..N {
            out[l] = f(self.0[l]);
        }
        Lanes(out)
    }

    /// Each lane rounded down (as the scalar `floor`).
    #[inline(always)]
    pub(crate) fn floor(self) -> Self {
        self.map(T::floor)
    }

    /// Lane `l`'s value.
    #[inline(always)]
    pub(crate) fn lane(self, l: usize) -> T {
        self.0[l]
    }
}

macro_rules! lane_op {
    ($trait:ident, $fn:ident, $assign:ident, $afn:ident, $op:tt) => {
        impl<T: Real, const N: usize> $trait for Lanes<T, N> {
            type Output = Self;
            #[inline(always)]
            fn $fn(self, other: Self) -> Self {
                self.map2(other, |a, b| a $op b)
            }
        }
        impl<T: Real, const N: usize> $assign for Lanes<T, N> {
            #[inline(always)]
            fn $afn(&mut self, other: Self) {
                *self = self.map2(other, |a, b| a $op b);
            }
        }
    };
}

lane_op!(Add, add, AddAssign, add_assign, +);
lane_op!(Sub, sub, SubAssign, sub_assign, -);
lane_op!(Mul, mul, MulAssign, mul_assign, *);
lane_op!(Div, div, DivAssign, div_assign, /);

impl<T: Real, const N: usize> Neg for Lanes<T, N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

/// A scalar every lane shares (a broadcast).
impl<T: Real, const N: usize> From<T> for Lanes<T, N> {
    #[inline(always)]
    fn from(x: T) -> Self {
        Lanes([x; N])
    }
}

impl<T: Real, const N: usize> Arith for Lanes<T, N> {
    type Scalar = T;
    const ZERO: Self = Lanes([T::ZERO; N]);
    const ONE: Self = Lanes([T::ONE; N]);
    #[inline(always)]
    fn flat(values: &[Self]) -> &[T] {
        let () = Self::NO_PADDING;
        // SAFETY: `Lanes` is `repr(C)` over `[T; N]` with no padding (`NO_PADDING`).
        unsafe { std::slice::from_raw_parts(values.as_ptr().cast(), values.len() * N) }
    }
    #[inline(always)]
    fn flat_mut(values: &mut [Self]) -> &mut [T] {
        let () = Self::NO_PADDING;
        // SAFETY: as in `flat`; the borrow is the values' own.
        unsafe { std::slice::from_raw_parts_mut(values.as_mut_ptr().cast(), values.len() * N) }
    }
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        Lanes([T::from_f64(x); N])
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(T::abs)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        self.map2(other, T::max)
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        let mut out = self.0;
        for l in 0..N {
            out[l] = self.0[l].mul_add(a.0[l], b.0[l]);
        }
        Lanes(out)
    }
    #[inline(always)]
    fn positive_or(self, if_positive: Self, otherwise: Self) -> Self {
        let mut out = otherwise.0;
        for l in 0..N {
            if self.0[l] > T::ZERO {
                out[l] = if_positive.0[l];
            }
        }
        Lanes(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each lane of every operation on `a` and `b` against the scalar operation.
    fn assert_lane_by_lane<T: Real, const N: usize>(a: Lanes<T, N>, b: Lanes<T, N>) {
        let same = |got: T, want: T| {
            let (g, w) = (got.to_f64(), want.to_f64());
            g.to_bits() == w.to_bits() || (g.is_nan() && w.is_nan())
        };
        for l in 0..N {
            let (x, y) = (a.0[l], b.0[l]);
            assert!(same((a + b).lane(l), x + y));
            assert!(same((a - b).lane(l), x - y));
            assert!(same((a * b).lane(l), x * y));
            assert!(same((a / b).lane(l), x / y));
            assert!(same((-a).lane(l), -x));
            assert!(same(a.abs().lane(l), x.abs()));
            assert!(same(a.max(b).lane(l), x.max(y)));
            assert!(same(a.floor().lane(l), x.floor()));
            assert!(same(a.mul_add(b, a).lane(l), x.mul_add(y, x)));
            assert!(same(a.positive_or(a, b).lane(l), x.positive_or(x, y)));
            assert!(same(a.tanh().lane(l), Arith::tanh(x)));
        }
    }

    #[test]
    fn every_lane_is_its_scalar_operation() {
        assert_lane_by_lane::<f64, 4>(Lanes([1.5, -2.0, 1e-300, f64::NAN]), Lanes([0.1, 3.0, 1e300, 2.0]));
        assert_lane_by_lane(
            Lanes::<f32, 8>([1.5, -2.0, 1e-30, f32::NAN, 0.1, -0.0, 3.3e38, 7.0]),
            Lanes([0.1, 3.0, 1e30, 2.0, 1e-7, 1.0, 3.3e38, -7.0]),
        );
    }
}
