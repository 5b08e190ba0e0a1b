//! Run-time choice of the instruction set the hot kernels run with.
//!
//! The crate is compiled for the baseline of its target (x86-64: SSE2), so that one build
//! runs on every CPU of that architecture. On x86-64 the hot kernels are compiled once
//! more, for AVX2 + FMA, and each call takes that copy when the running CPU supports it
//! (detected once, at the first call).
//!
//! There is no AVX-512 copy: compiled with AVX-512 enabled for a generic CPU, LLVM packs the
//! kernels' 3-vectors and four-state lanes into 512-bit registers with many shuffles, and
//! nearly every kernel ran slower than its AVX2 copy on an AVX-512 Xeon (one call on UR5:
//! CRBA 404 ns against 297 ns, ABA 1.00 µs against 0.71 µs, the Jacobian 218 ns against
//! 148 ns; batched RNEA 122 ns per state against 107 ns). AVX-512 CPUs run the AVX2 + FMA
//! copy. Users who build for one machine only can still compile everything for it with `RUSTFLAGS="-C target-cpu=native"`;
//! the dispatch then costs one predictable branch per call.
//!
//! The environment variable `ROBODYN_CPU` (`baseline` or `avx2`), read at the
//! first call, caps the choice below what the CPU offers, to compare the paths.

use std::sync::atomic::{AtomicU8, Ordering};

/// An instruction set the kernels can run with, narrowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[non_exhaustive]
pub enum CpuPath {
    /// The target's baseline (SSE2 on x86-64, NEON on aarch64).
    Baseline,
    /// x86-64 with AVX2 and FMA (Haswell and later, Zen; also taken on AVX-512 CPUs).
    Avx2Fma,
}

impl CpuPath {
    /// "baseline" or "avx2+fma".
    pub fn as_str(&self) -> &'static str {
        match self {
            CpuPath::Baseline => "baseline",
            CpuPath::Avx2Fma => "avx2+fma",
        }
    }

    fn from_u8(x: u8) -> CpuPath {
        match x {
            1 => CpuPath::Avx2Fma,
            _ => CpuPath::Baseline,
        }
    }
}

impl std::fmt::Display for CpuPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

const UNKNOWN: u8 = u8::MAX;
static PATH: AtomicU8 = AtomicU8::new(UNKNOWN);

/// The widest path this CPU supports.
fn detect() -> CpuPath {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
        {
            return CpuPath::Avx2Fma;
        }
    }
    CpuPath::Baseline
}

/// The path the kernels take on this CPU: the widest it supports, capped by `ROBODYN_CPU`.
///
/// ```
/// let path = robodyn::cpu_path();
/// assert!(["baseline", "avx2+fma"].contains(&path.as_str()));
/// ```
#[inline]
pub fn cpu_path() -> CpuPath {
    let x = PATH.load(Ordering::Relaxed);
    if x != UNKNOWN {
        return CpuPath::from_u8(x);
    }
    choose()
}

#[cold]
fn choose() -> CpuPath {
    let mut path = detect();
    if let Ok(cap) = std::env::var("ROBODYN_CPU") {
        let cap = match cap.trim() {
            "baseline" => Some(CpuPath::Baseline),
            "avx2" | "avx2+fma" => Some(CpuPath::Avx2Fma),
            _ => None,
        };
        if let Some(cap) = cap {
            path = path.min(cap);
        }
    }
    PATH.store(path as u8, Ordering::Relaxed);
    path
}

/// Defines a function whose body is compiled for each [`CpuPath`] and run with the one
/// [`cpu_path`] chose. Everything the body calls with `#[inline]` or `#[inline(always)]`
/// is compiled into each copy. Generic parameters are not supported: the body may call
/// generic code, instantiated for each copy.
///
/// In the body, `arith::of(buffer)` (or [`view!`]) passes a workspace buffer to a kernel generic over
/// [`Real`](crate::scalar::Real): as it is in the baseline copy, and viewed with
/// [`Fused`](crate::scalar::Fused) scalars in the AVX2 + FMA copy, whose multiply-adds
/// ([`Real::mul_add`](crate::scalar::Real::mul_add)) are then single instructions with one
/// rounding. Rust never fuses `a * b + c` by itself, and an explicit fused multiply-add in
/// the baseline copy would be a library call, so the scalar type is what differs.
macro_rules! dispatched {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[allow(clippy::too_many_arguments)]
                #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
                fn avx2($($arg: $ty),*) $(-> $ret)? {
                    #[allow(unused_imports)]
                    use $crate::scalar::fused as arith;
                    $body
                }
                match $crate::dispatch::cpu_path() {
                    // SAFETY: cpu_path() reports only paths whose features this CPU has.
                    $crate::dispatch::CpuPath::Avx2Fma => return unsafe { avx2($($arg),*) },
                    $crate::dispatch::CpuPath::Baseline => {}
                }
            }
            #[allow(unused_imports)]
            use $crate::scalar::plain as arith;
            $body
        }
    };
}
pub(crate) use dispatched;

/// In a [`dispatched!`] body, `view!(a, b, …)` rebinds each named buffer to `arith::of`
/// of it (its view for this copy), so that the kernel call is written with the plain names.
macro_rules! view {
    ($($x:ident),+ $(,)?) => {
        $(let $x = arith::of($x);)+
    };
}
pub(crate) use view;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chosen_path_is_supported_by_this_cpu() {
        let path = cpu_path();
        assert!(path <= detect());
        #[cfg(target_arch = "x86_64")]
        if path >= CpuPath::Avx2Fma {
            assert!(std::arch::is_x86_feature_detected!("avx2"));
            assert!(std::arch::is_x86_feature_detected!("fma"));
        }
        assert_eq!(cpu_path(), path, "the choice is made once");
    }
}
