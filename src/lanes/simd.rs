//! `F64x4`: four f64 lanes, one per state, with lane-wise arithmetic.
//!
//! The operations are plain loops over a 32-byte aligned `[f64; 4]`, which the compiler
//! turns into vector instructions (AVX on x86-64, NEON pairs on aarch64) without any
//! target-specific code. Each lane computes what the one-state kernels compute, so the
//! results agree with them to rounding.

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// Number of states evaluated together.
pub const LANES: usize = 4;

#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C, align(32))]
pub struct F64x4(pub [f64; LANES]);

impl F64x4 {
    pub const ZERO: F64x4 = F64x4([0.0; LANES]);

    #[inline(always)]
    pub fn splat(x: f64) -> F64x4 {
        F64x4([x; LANES])
    }
}

/// `[f(0), f(1), …]` over the lanes, written out so that it always inlines.
#[inline(always)]
pub fn each_lane(f: impl Fn(usize) -> f64) -> [f64; LANES] {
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
use std::ops::{DivAssign, MulAssign};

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
