//! The scalar the kernels compute with: [`f64`] for one state, [`F64x4`] for four states at
//! once (SIMD across states, every lane holding the same quantity for its own state).
//!
//! Each kernel of [`crate::algorithms`] and the spatial algebra of [`crate::spatial`] are
//! written once, generic over [`Real`]; the robot's parameters stay `f64` and are broadcast
//! (`T::splat`) where they meet the state's quantities, as RigidBodyDynamics.jl keeps the
//! model's scalar apart from the state's and simba's `SimdRealField` serves one value or a
//! SIMD lane with one body of code. A dual number can implement the trait to carry
//! derivatives through the same kernels.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real scalar (or a lane of several, one per state) that the kernels compute with.
///
/// Arithmetic is lane-wise; [`Real::splat`] broadcasts a model parameter.
///
/// ```
/// use robodyn::scalar::{F64x4, Real};
/// fn hypot2<T: Real>(x: T, y: T) -> T {
///     x * x + y * y
/// }
/// assert_eq!(hypot2(3.0, 4.0), 25.0);
/// let v = hypot2(F64x4([3.0, 0.0, 1.0, 2.0]), F64x4::splat(4.0));
/// assert_eq!(v, F64x4([25.0, 16.0, 17.0, 20.0]));
/// ```
pub trait Real:
    nalgebra::Scalar
    + Copy
    + Debug
    + Send
    + Sync
    + num_traits::Zero
    + num_traits::One
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + Mul<f64, Output = Self>
{
    /// How many states one value holds.
    const LANES: usize;
    const ZERO: Self;
    const ONE: Self;

    /// The same value in every lane.
    fn splat(x: f64) -> Self;

    /// Lane k (k < [`Real::LANES`]).
    fn lane(&self, k: usize) -> f64;

    /// |x|, lane by lane.
    fn abs(self) -> Self;

    /// The larger of the two, lane by lane.
    fn max(self, other: Self) -> Self;

    /// sin and cos of every value of `x`, into `sin` and `cos` (all of one length).
    fn sin_cos_slice(x: &[Self], sin: &mut [Self], cos: &mut [Self]);

    /// self·a + b. Two roundings for `f64` and [`F64x4`]; one (a fused multiply-add) in the
    /// copies of the kernels compiled for CPUs with FMA ([`crate::cpu_path`]), which compute
    /// with a scalar of their own that overrides this method.
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        self * a + b
    }
}

impl Real for f64 {
    const LANES: usize = 1;
    const ZERO: f64 = 0.0;
    const ONE: f64 = 1.0;

    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }

    #[inline(always)]
    fn lane(&self, _k: usize) -> f64 {
        *self
    }

    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }

    #[inline(always)]
    fn max(self, other: f64) -> f64 {
        f64::max(self, other)
    }

    #[inline(always)]
    fn sin_cos_slice(x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
        crate::spatial::sin_cos_slice(x, sin, cos);
    }
}

/// Number of states an [`F64x4`] holds.
pub const LANES: usize = 4;

/// Four f64 lanes, one per state, with lane-wise arithmetic.
///
/// The operations are plain loops over a 32-byte aligned `[f64; 4]`, which the compiler
/// turns into vector instructions (AVX on x86-64, NEON pairs on aarch64) in each
/// dispatched copy of a kernel. Each lane computes what the one-state kernels compute, so
/// the results agree with them to rounding.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C, align(32))]
pub struct F64x4(pub [f64; LANES]);

impl F64x4 {
    pub const ZERO: F64x4 = F64x4([0.0; LANES]);

    #[inline(always)]
    pub fn splat(x: f64) -> F64x4 {
        F64x4([x; LANES])
    }

    /// The lanes as one flat slice of f64 (lane k of value i at 4i + k).
    #[inline(always)]
    fn flat(x: &[F64x4]) -> &[f64] {
        // SAFETY: F64x4 is repr(C) around [f64; 4], without padding.
        unsafe { std::slice::from_raw_parts(x.as_ptr().cast::<f64>(), x.len() * LANES) }
    }

    #[inline(always)]
    fn flat_mut(x: &mut [F64x4]) -> &mut [f64] {
        // SAFETY: as in `flat`; the borrow is unique.
        unsafe { std::slice::from_raw_parts_mut(x.as_mut_ptr().cast::<f64>(), x.len() * LANES) }
    }
}

/// `[f(0), f(1), …]` over the lanes, written out so that it always inlines.
#[inline(always)]
fn each_lane(f: impl Fn(usize) -> f64) -> [f64; LANES] {
    [f(0), f(1), f(2), f(3)]
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt, $atr:ident, $af:ident) => {
        impl $tr for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $f(self, o: F64x4) -> F64x4 {
                F64x4(each_lane(|k| self.0[k] $op o.0[k]))
            }
        }
        impl $tr<f64> for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $f(self, o: f64) -> F64x4 {
                F64x4(each_lane(|k| self.0[k] $op o))
            }
        }
        impl $atr for F64x4 {
            #[inline(always)]
            fn $af(&mut self, o: F64x4) {
                *self = *self $op o;
            }
        }
    };
}
lane_op!(Add, add, +, AddAssign, add_assign);
lane_op!(Sub, sub, -, SubAssign, sub_assign);
lane_op!(Mul, mul, *, MulAssign, mul_assign);
lane_op!(Div, div, /, DivAssign, div_assign);

impl Mul<F64x4> for f64 {
    type Output = F64x4;
    #[inline(always)]
    fn mul(self, o: F64x4) -> F64x4 {
        o * self
    }
}

impl Neg for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn neg(self) -> F64x4 {
        F64x4(each_lane(|k| -self.0[k]))
    }
}

impl num_traits::Zero for F64x4 {
    #[inline(always)]
    fn zero() -> F64x4 {
        F64x4::ZERO
    }
    fn is_zero(&self) -> bool {
        self.0.iter().all(|x| *x == 0.0)
    }
}

impl num_traits::One for F64x4 {
    #[inline(always)]
    fn one() -> F64x4 {
        F64x4::splat(1.0)
    }
}

impl Real for F64x4 {
    const LANES: usize = LANES;
    const ZERO: F64x4 = F64x4([0.0; LANES]);
    const ONE: F64x4 = F64x4([1.0; LANES]);

    #[inline(always)]
    fn splat(x: f64) -> F64x4 {
        F64x4([x; LANES])
    }

    #[inline(always)]
    fn lane(&self, k: usize) -> f64 {
        self.0[k]
    }

    #[inline(always)]
    fn abs(self) -> F64x4 {
        F64x4(each_lane(|k| self.0[k].abs()))
    }

    #[inline(always)]
    fn max(self, o: F64x4) -> F64x4 {
        F64x4(each_lane(|k| self.0[k].max(o.0[k])))
    }

    #[inline(always)]
    fn sin_cos_slice(x: &[F64x4], sin: &mut [F64x4], cos: &mut [F64x4]) {
        let n = x.len();
        let (sin, cos) = (&mut sin[..n], &mut cos[..n]);
        let mut within = true;
        for i in 0..n {
            (sin[i], cos[i]) = crate::spatial::sin_cos_reduced(x[i]);
            within &= crate::spatial::within_reduced_range(x[i]);
        }
        if !within {
            crate::spatial::sin_cos_slice(
                F64x4::flat(x),
                F64x4::flat_mut(sin),
                F64x4::flat_mut(cos),
            );
        }
    }
}

/// The fused multiply-add of a scalar, one rounding: an instruction where the code is
/// compiled for FMA, a library call elsewhere. Only the dispatched FMA copies use it.
pub(crate) trait FusedMulAdd: Real {
    fn fused_mul_add(self, a: Self, b: Self) -> Self;
}

impl FusedMulAdd for f64 {
    #[inline(always)]
    fn fused_mul_add(self, a: f64, b: f64) -> f64 {
        f64::mul_add(self, a, b)
    }
}

impl FusedMulAdd for F64x4 {
    #[inline(always)]
    fn fused_mul_add(self, a: F64x4, b: F64x4) -> F64x4 {
        F64x4(each_lane(|k| f64::mul_add(self.0[k], a.0[k], b.0[k])))
    }
}

/// A scalar `T` (one state or a lane of four) whose [`Real::mul_add`] is fused: the scalar
/// of the kernels' copies compiled for AVX2 + FMA ([`crate::dispatch`]). Every other
/// operation is `T`'s. It has `T`'s layout, so the workspace's buffers are viewed as
/// buffers of it in place ([`fused`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(transparent)]
pub(crate) struct Fused<T>(pub T);

macro_rules! fused_op {
    ($tr:ident, $f:ident, $op:tt, $atr:ident, $af:ident) => {
        impl<T: FusedMulAdd> $tr for Fused<T> {
            type Output = Fused<T>;
            #[inline(always)]
            fn $f(self, o: Fused<T>) -> Fused<T> {
                Fused(self.0 $op o.0)
            }
        }
        impl<T: FusedMulAdd> $atr for Fused<T> {
            #[inline(always)]
            fn $af(&mut self, o: Fused<T>) {
                self.0 = self.0 $op o.0;
            }
        }
    };
}
fused_op!(Add, add, +, AddAssign, add_assign);
fused_op!(Sub, sub, -, SubAssign, sub_assign);
fused_op!(Mul, mul, *, MulAssign, mul_assign);
fused_op!(Div, div, /, DivAssign, div_assign);

impl<T: FusedMulAdd> Mul<f64> for Fused<T> {
    type Output = Fused<T>;
    #[inline(always)]
    fn mul(self, o: f64) -> Fused<T> {
        Fused(self.0 * o)
    }
}

impl<T: FusedMulAdd> Neg for Fused<T> {
    type Output = Fused<T>;
    #[inline(always)]
    fn neg(self) -> Fused<T> {
        Fused(-self.0)
    }
}

impl<T: FusedMulAdd> num_traits::Zero for Fused<T> {
    #[inline(always)]
    fn zero() -> Fused<T> {
        Fused(T::ZERO)
    }
    fn is_zero(&self) -> bool {
        self.0.is_zero()
    }
}

impl<T: FusedMulAdd> num_traits::One for Fused<T> {
    #[inline(always)]
    fn one() -> Fused<T> {
        Fused(T::ONE)
    }
}

impl<T: FusedMulAdd> Real for Fused<T> {
    const LANES: usize = T::LANES;
    const ZERO: Fused<T> = Fused(T::ZERO);
    const ONE: Fused<T> = Fused(T::ONE);

    #[inline(always)]
    fn splat(x: f64) -> Fused<T> {
        Fused(T::splat(x))
    }

    #[inline(always)]
    fn lane(&self, k: usize) -> f64 {
        self.0.lane(k)
    }

    #[inline(always)]
    fn abs(self) -> Fused<T> {
        Fused(self.0.abs())
    }

    #[inline(always)]
    fn max(self, o: Fused<T>) -> Fused<T> {
        Fused(self.0.max(o.0))
    }

    #[inline(always)]
    fn sin_cos_slice(x: &[Fused<T>], sin: &mut [Fused<T>], cos: &mut [Fused<T>]) {
        let n = x.len();
        let (sin, cos) = (&mut sin[..n], &mut cos[..n]);
        // SAFETY: Fused<T> is repr(transparent) over T; the borrows stay unique.
        let (x, sin, cos) = unsafe {
            (
                std::slice::from_raw_parts(x.as_ptr().cast::<T>(), n),
                std::slice::from_raw_parts_mut(sin.as_mut_ptr().cast::<T>(), n),
                std::slice::from_raw_parts_mut(cos.as_mut_ptr().cast::<T>(), n),
            )
        };
        T::sin_cos_slice(x, sin, cos);
    }

    #[inline(always)]
    fn mul_add(self, a: Fused<T>, b: Fused<T>) -> Fused<T> {
        Fused(self.0.fused_mul_add(a.0, b.0))
    }
}

/// A type that holds scalars `T` (`f64` or [`F64x4`]) and has the same layout with
/// [`Fused<T>`] in their place.
///
/// # Safety
/// `Self::Fused` must have the layout of `Self`, with each `T` replaced by `Fused<T>`
/// (`repr(transparent)`): `repr(C)` structs of such fields, arrays, nalgebra's fixed-size
/// matrices (`repr(C)` over a `repr(transparent)` array).
pub(crate) unsafe trait Fusable {
    type Fused;
}

// SAFETY: Fused<T> is repr(transparent) over T.
unsafe impl Fusable for f64 {
    type Fused = Fused<f64>;
}
// SAFETY: as above.
unsafe impl Fusable for F64x4 {
    type Fused = Fused<F64x4>;
}
// SAFETY: nalgebra's Matrix is repr(C) over its storage; ArrayStorage is repr(transparent)
// over [[T; R]; C]; the phantom fields are zero-sized.
unsafe impl<T: Fusable, const R: usize, const C: usize> Fusable
    for nalgebra::Matrix<T, nalgebra::Const<R>, nalgebra::Const<C>, nalgebra::ArrayStorage<T, R, C>>
{
    type Fused = nalgebra::Matrix<
        T::Fused,
        nalgebra::Const<R>,
        nalgebra::Const<C>,
        nalgebra::ArrayStorage<T::Fused, R, C>,
    >;
}
// SAFETY: an array of N elements of each layout.
unsafe impl<T: Fusable, const N: usize> Fusable for [T; N] {
    type Fused = [T::Fused; N];
}

/// A borrowed buffer viewed with [`Fused`] scalars ([`fused::of`]) or as it is
/// ([`plain::of`]): the one spelling of a kernel call's arguments in both dispatched copies.
pub(crate) trait View {
    type Plain;
    type Fused;
    fn plain(self) -> Self::Plain;
    fn fused(self) -> Self::Fused;
}

impl<'a, E: Fusable> View for &'a [E] {
    type Plain = &'a [E];
    type Fused = &'a [E::Fused];
    #[inline(always)]
    fn plain(self) -> &'a [E] {
        self
    }
    #[inline(always)]
    fn fused(self) -> &'a [E::Fused] {
        // SAFETY: E::Fused has E's layout (Fusable), so the slice is reinterpreted in place.
        unsafe { std::slice::from_raw_parts(self.as_ptr().cast(), self.len()) }
    }
}

impl<'a, E: Fusable> View for &'a mut [E] {
    type Plain = &'a mut [E];
    type Fused = &'a mut [E::Fused];
    #[inline(always)]
    fn plain(self) -> &'a mut [E] {
        self
    }
    #[inline(always)]
    fn fused(self) -> &'a mut [E::Fused] {
        // SAFETY: as above; the borrow stays unique.
        unsafe { std::slice::from_raw_parts_mut(self.as_mut_ptr().cast(), self.len()) }
    }
}

impl<'a, E: Fusable> View for &'a Vec<E> {
    type Plain = &'a [E];
    type Fused = &'a [E::Fused];
    #[inline(always)]
    fn plain(self) -> &'a [E] {
        self
    }
    #[inline(always)]
    fn fused(self) -> &'a [E::Fused] {
        self.as_slice().fused()
    }
}

impl<'a, E: Fusable> View for &'a mut Vec<E> {
    type Plain = &'a mut [E];
    type Fused = &'a mut [E::Fused];
    #[inline(always)]
    fn plain(self) -> &'a mut [E] {
        self
    }
    #[inline(always)]
    fn fused(self) -> &'a mut [E::Fused] {
        self.as_mut_slice().fused()
    }
}

/// Buffers as they are: the baseline copy of a dispatched kernel computes with `f64` and
/// [`F64x4`].
pub(crate) mod plain {
    /// `x` unchanged (a `Vec` as its slice).
    #[inline(always)]
    pub(crate) fn of<X: super::View>(x: X) -> X::Plain {
        x.plain()
    }
}

/// Buffers viewed with [`Fused`](super::Fused) scalars: the AVX2 + FMA copy of a dispatched
/// kernel computes with them, so that its multiply-adds are fused.
pub(crate) mod fused {
    /// `x`'s scalars `T` seen as `Fused<T>`, in place.
    #[inline(always)]
    pub(crate) fn of<X: super::View>(x: X) -> X::Fused {
        x.fused()
    }
}
