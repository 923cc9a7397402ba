//! The scalar trait shared by every rfr algorithm.
//!
//! [`Real`] is implemented for `f32` and `f64`. Transcendental functions come from
//! [`libm`] (the same code on the host and on the microcontroller, so host f32 results
//! predict target f32 results). Two functions are special on the Cortex-M4F
//! (`thumbv7em-none-eabihf`), where `libm` would be a software routine:
//!
//! * [`Real::sqrt`] for `f32` executes the FPU instruction `vsqrt.f32` (14 cycles);
//! * [`Real::mul_add`] for `f32` executes `vfma.f32` (fused, one rounding).
//!
//! Stable Rust cannot name FPU registers as inline-asm operands on this target (the
//! `sreg` class needs the `vfp2` feature, i.e. double precision, which the M4F lacks), so
//! the operands travel through core registers (`vmov`). `scripts/check-target-asm.sh`
//! disassembles a target build and fails if `sqrtf`/`fmaf` are linked.
//!
//! On other targets `mul_add` is `libm::fma` (correctly rounded, software where the
//! CPU has no FMA): hot loops use plain `*` and `+` instead.

use core::fmt::{Debug, Display};
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, Sub, SubAssign};

/// A real scalar: `f32` or `f64`.
///
/// Methods mirror `std`'s float methods so code reads the same with and without `std`.
pub trait Real:
    Copy
    + Clone
    + Default
    + Debug
    + Display
    + PartialEq
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Rem<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + core::iter::Sum
    + Send
    + Sync
    + 'static
{
    /// 0
    const ZERO: Self;
    /// 1
    const ONE: Self;
    /// 2
    const TWO: Self;
    /// 0.5
    const HALF: Self;
    /// π
    const PI: Self;
    /// π / 2
    const FRAC_PI_2: Self;
    /// 2π
    const TAU: Self;
    /// Machine epsilon (distance from 1 to the next larger number).
    const EPSILON: Self;
    /// `√EPSILON`, correctly rounded: a constant, where `EPSILON.sqrt()` runs the
    /// square root at run time (the Cortex-M4F's is not constant-folded).
    const SQRT_EPSILON: Self;
    /// Largest finite value.
    const MAX: Self;
    /// Smallest positive normal value.
    const MIN_POSITIVE: Self;
    /// +∞
    const INFINITY: Self;
    /// −∞
    const NEG_INFINITY: Self;
    /// A quiet NaN.
    const NAN: Self;

    /// Converts from `f64` (rounding to nearest for `f32`).
    fn from_f64(x: f64) -> Self;
    /// Converts from `f32` (exact).
    fn from_f32(x: f32) -> Self;
    /// Converts to `f64` (exact).
    fn to_f64(self) -> f64;
    /// Converts to `f32` (rounding to nearest for `f64`).
    fn to_f32(self) -> f32;
    /// Converts a small integer exactly (|i| < 2²⁴).
    fn from_i32(i: i32) -> Self;

    /// Square root; NaN for negative input. `vsqrt.f32` on the Cortex-M4F.
    fn sqrt(self) -> Self;
    /// `self * a + b`, fused where the target has an FMA instruction.
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// Sine (radians).
    fn sin(self) -> Self;
    /// Cosine (radians).
    fn cos(self) -> Self;
    /// Sine and cosine together.
    fn sin_cos(self) -> (Self, Self);
    /// Tangent (radians).
    fn tan(self) -> Self;
    /// Arc sine; NaN outside [−1, 1] — clamp first where rounding can push the argument out.
    fn asin(self) -> Self;
    /// Arc cosine; NaN outside [−1, 1] — clamp first where rounding can push the argument out.
    fn acos(self) -> Self;
    /// Arc tangent.
    fn atan(self) -> Self;
    /// Four-quadrant arc tangent of `self / x`.
    fn atan2(self, x: Self) -> Self;
    /// eˣ
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// `self` raised to a float power.
    fn powf(self, e: Self) -> Self;
    /// `self` raised to an integer power (repeated squaring; exact for small powers).
    fn powi(self, n: i32) -> Self {
        let mut base = if n < 0 { Self::ONE / self } else { self };
        let mut e = n.unsigned_abs();
        let mut acc = Self::ONE;
        while e > 0 {
            if e & 1 == 1 {
                acc *= base;
            }
            base *= base;
            e >>= 1;
        }
        acc
    }
    /// Absolute value.
    fn abs(self) -> Self;
    /// `sqrt(self² + y²)` without undue overflow.
    fn hypot(self, y: Self) -> Self;
    /// Largest integer ≤ self.
    fn floor(self) -> Self;
    /// Smallest integer ≥ self.
    fn ceil(self) -> Self;
    /// Nearest integer, ties away from zero.
    fn round(self) -> Self;
    /// Magnitude of `self` with the sign of `sign`.
    fn copysign(self, sign: Self) -> Self;
    /// True unless NaN or ±∞.
    fn is_finite(self) -> bool;
    /// True for NaN.
    fn is_nan(self) -> bool;
    /// `lo < self ≤ hi` (false for NaN), for bounds with `+0 ≤ lo < hi ≤ +∞`, as one
    /// unsigned comparison of the bit patterns (non-negative floats are ordered as their
    /// bits, and a set sign bit or a NaN falls outside any such range). Two float
    /// comparisons cost six instructions and a constant on the Cortex-M4 (compare,
    /// flag transfer and branch each); with constant bounds this is three or four.
    fn in_open_closed(self, lo: Self, hi: Self) -> bool;
    /// `lo ≤ self ≤ hi` (false for NaN), for bounds with `0 < lo ≤ hi ≤ +∞`, as one
    /// unsigned comparison of the bit patterns, like [`Self::in_open_closed`] (a zero `lo`
    /// would leave `−0` out).
    fn in_closed(self, lo: Self, hi: Self) -> bool;
    /// The diagonal of a 9×9 `p` (rows) bounded to `[lo, hi]` for `0 < lo ≤ hi ≤ +∞`: an
    /// entry below `lo` (−0 and −∞ included) becomes `lo`, above `hi` or NaN becomes `hi`,
    /// the others are left alone. Returns whether every entry was within `±hi` before
    /// (false for NaN). All in integer compares of the bit patterns.
    fn bound_diagonal9(p: &mut [[Self; 9]; 9], lo: Self, hi: Self) -> bool;
    /// `+0` if `|self| < tiny`, else `self` (NaN kept), for `tiny ≥ +0` and not NaN: one
    /// integer comparison of the bit patterns with the sign shifted out, where the float
    /// form costs an abs, a compare, a flag transfer and a float move.
    fn flush_below(self, tiny: Self) -> Self;
    /// The test of [`Self::flush_below`] alone: `|self| < tiny` (false for NaN), for
    /// `tiny ≥ +0` and not NaN; true exactly where `flush_below` replaces `self` by `+0`.
    fn below(self, tiny: Self) -> bool;

    /// The smaller of two values; if one is NaN the other is returned.
    #[inline]
    fn min(self, other: Self) -> Self {
        if self.is_nan() || other < self {
            other
        } else {
            self
        }
    }
    /// The larger of two values; if one is NaN the other is returned.
    #[inline]
    fn max(self, other: Self) -> Self {
        if self.is_nan() || other > self {
            other
        } else {
            self
        }
    }
    /// Restricts to `[lo, hi]`; NaN maps to `lo` (a defined value, never NaN).
    #[inline]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        if self.is_nan() || self < lo {
            lo
        } else if self > hi {
            hi
        } else {
            self
        }
    }
    /// −1, 0 or +1 (0 for ±0 and NaN).
    #[inline]
    fn signum(self) -> Self {
        if self > Self::ZERO {
            Self::ONE
        } else if self < Self::ZERO {
            -Self::ONE
        } else {
            Self::ZERO
        }
    }
    /// Square.
    #[inline]
    fn sq(self) -> Self {
        self * self
    }

    /// `p ← p − (k wᵀ + w kᵀ)` on a symmetric 9×9 `p` (rows): each upper-triangle entry
    /// `p_ij − (k_i w_j + w_i k_j)` is computed once and stored at `(i, j)` and `(j, i)`
    /// (the expression is symmetric under the swap, so `p` stays exactly symmetric).
    /// Returns the rounded sum of `|p_ij|` over the new strict upper triangle, row by row
    /// (NaN if any entry is NaN). On the Cortex-M4F the `f32` version is one assembly
    /// block with the same operations: rows moved with `vldm`/`vstm`, `k` and `w` held in
    /// registers throughout.
    fn sym_rank2_sub9(p: &mut [[Self; 9]; 9], k: &[Self; 9], w: &[Self; 9]) -> Self;
}

/// [`Real::sym_rank2_sub9`] in plain arithmetic: the default for every type, and the
/// reference the Cortex-M4F kernel is tested against.
#[inline(always)]
pub fn sym_rank2_sub9_generic<T: Real>(p: &mut [[T; 9]; 9], k: &[T; 9], w: &[T; 9]) -> T {
    let mut sum = T::ZERO;
    for i in 0..9 {
        p[i][i] -= k[i] * w[i] + w[i] * k[i];
        for j in (i + 1)..9 {
            let v = p[i][j] - (k[i] * w[j] + w[i] * k[j]);
            sum += v.abs();
            p[i][j] = v;
            p[j][i] = v;
        }
    }
    sum
}

macro_rules! impl_real {
    ($t:ident, $m:ident, $bits:ty, $sbits:ty, $sqrt:path, $fma:path,
     $sin:path, $cos:path, $sincos:path, $tan:path, $asin:path, $acos:path, $atan:path,
     $atan2:path, $exp:path, $ln:path, $pow:path, $hypot:path, $floor:path, $ceil:path,
     $round:path, $copysign:path, $fabs:path, $sqrt_eps:expr, $rank2:path) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const ONE: Self = 1.0;
            const TWO: Self = 2.0;
            const HALF: Self = 0.5;
            const PI: Self = core::$m::consts::PI;
            const FRAC_PI_2: Self = core::$m::consts::FRAC_PI_2;
            const TAU: Self = core::$m::consts::TAU;
            const EPSILON: Self = $t::EPSILON;
            const SQRT_EPSILON: Self = $sqrt_eps;
            const MAX: Self = $t::MAX;
            const MIN_POSITIVE: Self = $t::MIN_POSITIVE;
            const INFINITY: Self = $t::INFINITY;
            const NEG_INFINITY: Self = $t::NEG_INFINITY;
            const NAN: Self = $t::NAN;

            #[inline(always)]
            fn from_f64(x: f64) -> Self {
                x as $t
            }
            #[inline(always)]
            fn from_f32(x: f32) -> Self {
                x as $t
            }
            #[inline(always)]
            fn to_f64(self) -> f64 {
                self as f64
            }
            #[inline(always)]
            fn to_f32(self) -> f32 {
                self as f32
            }
            #[inline(always)]
            fn from_i32(i: i32) -> Self {
                i as $t
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                $sqrt(self)
            }
            #[inline(always)]
            fn mul_add(self, a: Self, b: Self) -> Self {
                $fma(self, a, b)
            }
            #[inline]
            fn sin(self) -> Self {
                $sin(self)
            }
            #[inline]
            fn cos(self) -> Self {
                $cos(self)
            }
            #[inline]
            fn sin_cos(self) -> (Self, Self) {
                $sincos(self)
            }
            #[inline]
            fn tan(self) -> Self {
                $tan(self)
            }
            #[inline]
            fn asin(self) -> Self {
                $asin(self)
            }
            #[inline]
            fn acos(self) -> Self {
                $acos(self)
            }
            #[inline]
            fn atan(self) -> Self {
                $atan(self)
            }
            #[inline]
            fn atan2(self, x: Self) -> Self {
                $atan2(self, x)
            }
            #[inline]
            fn exp(self) -> Self {
                $exp(self)
            }
            #[inline]
            fn ln(self) -> Self {
                $ln(self)
            }
            #[inline]
            fn powf(self, e: Self) -> Self {
                $pow(self, e)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                $fabs(self)
            }
            #[inline(always)]
            fn sym_rank2_sub9(p: &mut [[Self; 9]; 9], k: &[Self; 9], w: &[Self; 9]) -> Self {
                $rank2(p, k, w)
            }
            #[inline]
            fn hypot(self, y: Self) -> Self {
                $hypot(self, y)
            }
            #[inline]
            fn floor(self) -> Self {
                $floor(self)
            }
            #[inline]
            fn ceil(self) -> Self {
                $ceil(self)
            }
            #[inline]
            fn round(self) -> Self {
                $round(self)
            }
            #[inline]
            fn copysign(self, sign: Self) -> Self {
                $copysign(self, sign)
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                $t::is_finite(self)
            }
            #[inline(always)]
            fn is_nan(self) -> bool {
                $t::is_nan(self)
            }
            #[inline(always)]
            fn below(self, tiny: Self) -> bool {
                (tiny.to_bits() << 1) > (self.to_bits() << 1)
            }
            #[inline(always)]
            fn flush_below(self, tiny: Self) -> Self {
                // Without the sign bit, non-negative floats are ordered as their bits and
                // every NaN lies above ∞, so this is `|self| < tiny` for such `tiny`.
                // Selected as bits: a float select keeps the value in the FPU and moves
                // it to a core register for the compare.
                let x = self.to_bits();
                $t::from_bits(if (tiny.to_bits() << 1) > (x << 1) {
                    0
                } else {
                    x
                })
            }
            #[inline(always)]
            fn in_open_closed(self, lo: Self, hi: Self) -> bool {
                // bits(self) ∈ [bits(lo) + 1, bits(hi)]. Both forms below test exactly
                // that for every bit pattern; which one is cheaper depends on whether
                // its constants are Thumb-2 immediates (the choice folds away when the
                // bounds are constants).
                let (x, lo, hi): ($bits, $bits, $bits) =
                    (self.to_bits(), lo.to_bits(), hi.to_bits());
                let top = <$bits>::MAX >> 1;
                if hi == $t::MAX.to_bits() {
                    // Shifted so that hi lands on the largest signed value: above it
                    // everything is negative, and the wrapped-around patterns (sign
                    // set) land below lo. For an upper bound of MAX the shift is 2²³
                    // (f32) and both constants are immediates: add, compare, branch.
                    let off = top - hi;
                    (x.wrapping_add(off) as $sbits) > (lo.wrapping_add(off) as $sbits)
                } else {
                    // One unsigned range test.
                    x.wrapping_sub(lo.wrapping_add(1)) < hi.wrapping_sub(lo)
                }
            }
            #[inline(always)]
            fn bound_diagonal9(p: &mut [[Self; 9]; 9], lo: Self, hi: Self) -> bool {
                let (lo, hi): ($bits, $bits) = (lo.to_bits(), hi.to_bits());
                let range = hi.wrapping_sub(lo);
                // Sign shifted out: |x| ≤ hi as bits, and NaN above the pattern of ∞.
                let (abs_hi, abs_inf) = (hi << 1, $t::INFINITY.to_bits() << 1);
                let mut in_bounds = true;
                for (i, row) in p.iter_mut().enumerate() {
                    let x = row[i].to_bits();
                    if x.wrapping_sub(lo) > range {
                        in_bounds &= (x << 1) <= abs_hi;
                        // Below lo: a set sign bit (negative as a signed integer) or a
                        // smaller pattern; NaN is neither (it becomes hi).
                        let below = ((x as $sbits) < (lo as $sbits)) && (x << 1) <= abs_inf;
                        row[i] = $t::from_bits(if below { lo } else { hi });
                    }
                }
                in_bounds
            }
            #[inline(always)]
            fn in_closed(self, lo: Self, hi: Self) -> bool {
                // bits(self) ∈ [bits(lo), bits(hi)]: one unsigned range test.
                let (x, lo, hi): ($bits, $bits, $bits) =
                    (self.to_bits(), lo.to_bits(), hi.to_bits());
                x.wrapping_sub(lo) <= hi.wrapping_sub(lo)
            }
        }
    };
}

impl_real!(
    f32,
    f32,
    u32,
    i32,
    hw::sqrtf,
    hw::fmaf,
    // Not libm's: no large-argument reduction on the flight code's stack (crate::trig).
    crate::trig::sinf,
    crate::trig::cosf,
    crate::trig::sin_cos_f32,
    libm::tanf,
    libm::asinf,
    libm::acosf,
    libm::atanf,
    libm::atan2f,
    libm::expf,
    libm::logf,
    libm::powf,
    libm::hypotf,
    libm::floorf,
    libm::ceilf,
    libm::roundf,
    libm::copysignf,
    hw::fabsf,
    // 2^-11.5 rounded to nearest
    f32::from_bits(0x39b5_04f3),
    hw::sym_rank2_sub9
);
impl_real!(
    f64,
    f64,
    u64,
    i64,
    libm::sqrt,
    libm::fma,
    libm::sin,
    libm::cos,
    libm::sincos,
    libm::tan,
    libm::asin,
    libm::acos,
    libm::atan,
    libm::atan2,
    libm::exp,
    libm::log,
    libm::pow,
    libm::hypot,
    libm::floor,
    libm::ceil,
    libm::round,
    libm::copysign,
    hw::fabs,
    // 2^-26, exact
    f64::from_bits(0x3e50_0000_0000_0000),
    sym_rank2_sub9_generic
);

/// Target-specific leaf operations.
mod hw {
    /// |x| by clearing the sign bit (one instruction everywhere, no libm call).
    #[inline(always)]
    pub fn fabsf(x: f32) -> f32 {
        f32::from_bits(x.to_bits() & 0x7fff_ffff)
    }
    /// |x| by clearing the sign bit.
    #[inline(always)]
    pub fn fabs(x: f64) -> f64 {
        f64::from_bits(x.to_bits() & 0x7fff_ffff_ffff_ffff)
    }

    #[cfg(not(all(target_arch = "arm", target_os = "none", target_abi = "eabihf")))]
    pub use libm::{fmaf, sqrtf};

    /// [`super::Real::sym_rank2_sub9`] for `f32` off the Cortex-M4F.
    #[cfg(not(all(target_arch = "arm", target_os = "none", target_abi = "eabihf")))]
    #[inline(always)]
    pub fn sym_rank2_sub9(p: &mut [[f32; 9]; 9], k: &[f32; 9], w: &[f32; 9]) -> f32 {
        super::sym_rank2_sub9_generic(p, k, w)
    }

    /// [`super::Real::sym_rank2_sub9`] on the Cortex-M4F: `k` in s14–s22, `w` in s23–s31,
    /// one row of the upper triangle (diagonal first) loaded into s0–s8 by `vldm`, updated
    /// in place and stored back by `vstm`, each off-diagonal entry also stored to its
    /// mirror. The operations and their order are those of `sym_rank2_sub9_generic`
    /// (`vmul`, `vmul`, `vadd`, `vsub` per entry: no fused or chained multiply-add), so
    /// the results are the same bit for bit. The compiler keeps every value in the FPU
    /// registers across 45 entries only by spilling; here none is spilled.
    #[cfg(all(target_arch = "arm", target_os = "none", target_abi = "eabihf"))]
    #[inline(always)]
    #[allow(unsafe_code)]
    pub fn sym_rank2_sub9(p: &mut [[f32; 9]; 9], k: &[f32; 9], w: &[f32; 9]) -> f32 {
        let sum: u32;
        // SAFETY: reads `k`, `w` (9 floats each) and reads and writes `p` (81 floats)
        // through pointers derived from the references, at offsets below 324 bytes; no
        // stack; every FPU register it writes is declared clobbered.
        unsafe {
            core::arch::asm!(
                "vldmia {k}, {{s14-s22}}",
                "vldmia {w}, {{s23-s31}}",
                "vldmia {p}, {{s0-s8}}",
                "vmul.f32 s9, s14, s23",
                "vadd.f32 s9, s9, s9",
                "vsub.f32 s0, s0, s9",
                "vmul.f32 s9, s14, s24",
                "vmul.f32 s10, s23, s15",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s1, s1, s9",
                "vabs.f32 s11, s1",
                "vstr s1, [{p}, #36]",
                "vmul.f32 s9, s14, s25",
                "vmul.f32 s10, s23, s16",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s2, s2, s9",
                "vabs.f32 s9, s2",
                "vadd.f32 s11, s11, s9",
                "vstr s2, [{p}, #72]",
                "vmul.f32 s9, s14, s26",
                "vmul.f32 s10, s23, s17",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s3, s3, s9",
                "vabs.f32 s9, s3",
                "vadd.f32 s11, s11, s9",
                "vstr s3, [{p}, #108]",
                "vmul.f32 s9, s14, s27",
                "vmul.f32 s10, s23, s18",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s4, s4, s9",
                "vabs.f32 s9, s4",
                "vadd.f32 s11, s11, s9",
                "vstr s4, [{p}, #144]",
                "vmul.f32 s9, s14, s28",
                "vmul.f32 s10, s23, s19",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s5, s5, s9",
                "vabs.f32 s9, s5",
                "vadd.f32 s11, s11, s9",
                "vstr s5, [{p}, #180]",
                "vmul.f32 s9, s14, s29",
                "vmul.f32 s10, s23, s20",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s6, s6, s9",
                "vabs.f32 s9, s6",
                "vadd.f32 s11, s11, s9",
                "vstr s6, [{p}, #216]",
                "vmul.f32 s9, s14, s30",
                "vmul.f32 s10, s23, s21",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s7, s7, s9",
                "vabs.f32 s9, s7",
                "vadd.f32 s11, s11, s9",
                "vstr s7, [{p}, #252]",
                "vmul.f32 s9, s14, s31",
                "vmul.f32 s10, s23, s22",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s8, s8, s9",
                "vabs.f32 s9, s8",
                "vadd.f32 s11, s11, s9",
                "vstr s8, [{p}, #288]",
                "vstmia {p}, {{s0-s8}}",
                "add {t}, {p}, #40",
                "vldmia {t}, {{s0-s7}}",
                "vmul.f32 s9, s15, s24",
                "vadd.f32 s9, s9, s9",
                "vsub.f32 s0, s0, s9",
                "vmul.f32 s9, s15, s25",
                "vmul.f32 s10, s24, s16",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s1, s1, s9",
                "vabs.f32 s9, s1",
                "vadd.f32 s11, s11, s9",
                "vstr s1, [{p}, #76]",
                "vmul.f32 s9, s15, s26",
                "vmul.f32 s10, s24, s17",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s2, s2, s9",
                "vabs.f32 s9, s2",
                "vadd.f32 s11, s11, s9",
                "vstr s2, [{p}, #112]",
                "vmul.f32 s9, s15, s27",
                "vmul.f32 s10, s24, s18",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s3, s3, s9",
                "vabs.f32 s9, s3",
                "vadd.f32 s11, s11, s9",
                "vstr s3, [{p}, #148]",
                "vmul.f32 s9, s15, s28",
                "vmul.f32 s10, s24, s19",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s4, s4, s9",
                "vabs.f32 s9, s4",
                "vadd.f32 s11, s11, s9",
                "vstr s4, [{p}, #184]",
                "vmul.f32 s9, s15, s29",
                "vmul.f32 s10, s24, s20",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s5, s5, s9",
                "vabs.f32 s9, s5",
                "vadd.f32 s11, s11, s9",
                "vstr s5, [{p}, #220]",
                "vmul.f32 s9, s15, s30",
                "vmul.f32 s10, s24, s21",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s6, s6, s9",
                "vabs.f32 s9, s6",
                "vadd.f32 s11, s11, s9",
                "vstr s6, [{p}, #256]",
                "vmul.f32 s9, s15, s31",
                "vmul.f32 s10, s24, s22",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s7, s7, s9",
                "vabs.f32 s9, s7",
                "vadd.f32 s11, s11, s9",
                "vstr s7, [{p}, #292]",
                "vstmia {t}, {{s0-s7}}",
                "add {t}, {p}, #80",
                "vldmia {t}, {{s0-s6}}",
                "vmul.f32 s9, s16, s25",
                "vadd.f32 s9, s9, s9",
                "vsub.f32 s0, s0, s9",
                "vmul.f32 s9, s16, s26",
                "vmul.f32 s10, s25, s17",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s1, s1, s9",
                "vabs.f32 s9, s1",
                "vadd.f32 s11, s11, s9",
                "vstr s1, [{p}, #116]",
                "vmul.f32 s9, s16, s27",
                "vmul.f32 s10, s25, s18",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s2, s2, s9",
                "vabs.f32 s9, s2",
                "vadd.f32 s11, s11, s9",
                "vstr s2, [{p}, #152]",
                "vmul.f32 s9, s16, s28",
                "vmul.f32 s10, s25, s19",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s3, s3, s9",
                "vabs.f32 s9, s3",
                "vadd.f32 s11, s11, s9",
                "vstr s3, [{p}, #188]",
                "vmul.f32 s9, s16, s29",
                "vmul.f32 s10, s25, s20",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s4, s4, s9",
                "vabs.f32 s9, s4",
                "vadd.f32 s11, s11, s9",
                "vstr s4, [{p}, #224]",
                "vmul.f32 s9, s16, s30",
                "vmul.f32 s10, s25, s21",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s5, s5, s9",
                "vabs.f32 s9, s5",
                "vadd.f32 s11, s11, s9",
                "vstr s5, [{p}, #260]",
                "vmul.f32 s9, s16, s31",
                "vmul.f32 s10, s25, s22",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s6, s6, s9",
                "vabs.f32 s9, s6",
                "vadd.f32 s11, s11, s9",
                "vstr s6, [{p}, #296]",
                "vstmia {t}, {{s0-s6}}",
                "add {t}, {p}, #120",
                "vldmia {t}, {{s0-s5}}",
                "vmul.f32 s9, s17, s26",
                "vadd.f32 s9, s9, s9",
                "vsub.f32 s0, s0, s9",
                "vmul.f32 s9, s17, s27",
                "vmul.f32 s10, s26, s18",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s1, s1, s9",
                "vabs.f32 s9, s1",
                "vadd.f32 s11, s11, s9",
                "vstr s1, [{p}, #156]",
                "vmul.f32 s9, s17, s28",
                "vmul.f32 s10, s26, s19",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s2, s2, s9",
                "vabs.f32 s9, s2",
                "vadd.f32 s11, s11, s9",
                "vstr s2, [{p}, #192]",
                "vmul.f32 s9, s17, s29",
                "vmul.f32 s10, s26, s20",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s3, s3, s9",
                "vabs.f32 s9, s3",
                "vadd.f32 s11, s11, s9",
                "vstr s3, [{p}, #228]",
                "vmul.f32 s9, s17, s30",
                "vmul.f32 s10, s26, s21",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s4, s4, s9",
                "vabs.f32 s9, s4",
                "vadd.f32 s11, s11, s9",
                "vstr s4, [{p}, #264]",
                "vmul.f32 s9, s17, s31",
                "vmul.f32 s10, s26, s22",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s5, s5, s9",
                "vabs.f32 s9, s5",
                "vadd.f32 s11, s11, s9",
                "vstr s5, [{p}, #300]",
                "vstmia {t}, {{s0-s5}}",
                "add {t}, {p}, #160",
                "vldmia {t}, {{s0-s4}}",
                "vmul.f32 s9, s18, s27",
                "vadd.f32 s9, s9, s9",
                "vsub.f32 s0, s0, s9",
                "vmul.f32 s9, s18, s28",
                "vmul.f32 s10, s27, s19",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s1, s1, s9",
                "vabs.f32 s9, s1",
                "vadd.f32 s11, s11, s9",
                "vstr s1, [{p}, #196]",
                "vmul.f32 s9, s18, s29",
                "vmul.f32 s10, s27, s20",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s2, s2, s9",
                "vabs.f32 s9, s2",
                "vadd.f32 s11, s11, s9",
                "vstr s2, [{p}, #232]",
                "vmul.f32 s9, s18, s30",
                "vmul.f32 s10, s27, s21",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s3, s3, s9",
                "vabs.f32 s9, s3",
                "vadd.f32 s11, s11, s9",
                "vstr s3, [{p}, #268]",
                "vmul.f32 s9, s18, s31",
                "vmul.f32 s10, s27, s22",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s4, s4, s9",
                "vabs.f32 s9, s4",
                "vadd.f32 s11, s11, s9",
                "vstr s4, [{p}, #304]",
                "vstmia {t}, {{s0-s4}}",
                "add {t}, {p}, #200",
                "vldmia {t}, {{s0-s3}}",
                "vmul.f32 s9, s19, s28",
                "vadd.f32 s9, s9, s9",
                "vsub.f32 s0, s0, s9",
                "vmul.f32 s9, s19, s29",
                "vmul.f32 s10, s28, s20",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s1, s1, s9",
                "vabs.f32 s9, s1",
                "vadd.f32 s11, s11, s9",
                "vstr s1, [{p}, #236]",
                "vmul.f32 s9, s19, s30",
                "vmul.f32 s10, s28, s21",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s2, s2, s9",
                "vabs.f32 s9, s2",
                "vadd.f32 s11, s11, s9",
                "vstr s2, [{p}, #272]",
                "vmul.f32 s9, s19, s31",
                "vmul.f32 s10, s28, s22",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s3, s3, s9",
                "vabs.f32 s9, s3",
                "vadd.f32 s11, s11, s9",
                "vstr s3, [{p}, #308]",
                "vstmia {t}, {{s0-s3}}",
                "add {t}, {p}, #240",
                "vldmia {t}, {{s0-s2}}",
                "vmul.f32 s9, s20, s29",
                "vadd.f32 s9, s9, s9",
                "vsub.f32 s0, s0, s9",
                "vmul.f32 s9, s20, s30",
                "vmul.f32 s10, s29, s21",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s1, s1, s9",
                "vabs.f32 s9, s1",
                "vadd.f32 s11, s11, s9",
                "vstr s1, [{p}, #276]",
                "vmul.f32 s9, s20, s31",
                "vmul.f32 s10, s29, s22",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s2, s2, s9",
                "vabs.f32 s9, s2",
                "vadd.f32 s11, s11, s9",
                "vstr s2, [{p}, #312]",
                "vstmia {t}, {{s0-s2}}",
                "add {t}, {p}, #280",
                "vldmia {t}, {{s0-s1}}",
                "vmul.f32 s9, s21, s30",
                "vadd.f32 s9, s9, s9",
                "vsub.f32 s0, s0, s9",
                "vmul.f32 s9, s21, s31",
                "vmul.f32 s10, s30, s22",
                "vadd.f32 s9, s9, s10",
                "vsub.f32 s1, s1, s9",
                "vabs.f32 s9, s1",
                "vadd.f32 s11, s11, s9",
                "vstr s1, [{p}, #316]",
                "vstmia {t}, {{s0-s1}}",
                "vldr s0, [{p}, #320]",
                "vmul.f32 s9, s22, s31",
                "vadd.f32 s9, s9, s9",
                "vsub.f32 s0, s0, s9",
                "vstr s0, [{p}, #320]",
                "vmov {sum}, s11",
                p = in(reg) p.as_mut_ptr(),
                k = in(reg) k.as_ptr(),
                w = in(reg) w.as_ptr(),
                t = out(reg) _,
                sum = lateout(reg) sum,
                out("s0") _, out("s1") _, out("s2") _, out("s3") _,
                out("s4") _, out("s5") _, out("s6") _, out("s7") _,
                out("s8") _, out("s9") _, out("s10") _, out("s11") _,
                out("s12") _, out("s13") _, out("s14") _, out("s15") _,
                out("s16") _, out("s17") _, out("s18") _, out("s19") _,
                out("s20") _, out("s21") _, out("s22") _, out("s23") _,
                out("s24") _, out("s25") _, out("s26") _, out("s27") _,
                out("s28") _, out("s29") _, out("s30") _, out("s31") _,
                options(nostack),
            );
        }
        f32::from_bits(sum)
    }

    /// `vsqrt.f32` on the Cortex-M4F. The operand travels through a core register
    /// because stable Rust has no `sreg` operand class on this target; `s15` is
    /// declared clobbered.
    #[cfg(all(target_arch = "arm", target_os = "none", target_abi = "eabihf"))]
    #[inline(always)]
    #[allow(unsafe_code)]
    pub fn sqrtf(x: f32) -> f32 {
        let r: u32;
        // SAFETY: pure register arithmetic on the FPU; no memory, no stack; the
        // scratch register s15 is declared as clobbered.
        unsafe {
            core::arch::asm!(
                "vmov s15, {x}",
                "vsqrt.f32 s15, s15",
                "vmov {r}, s15",
                x = in(reg) x.to_bits(),
                r = lateout(reg) r,
                out("s15") _,
                options(pure, nomem, nostack),
            );
        }
        f32::from_bits(r)
    }

    /// `vfma.f32` on the Cortex-M4F (fused multiply-add, one rounding).
    #[cfg(all(target_arch = "arm", target_os = "none", target_abi = "eabihf"))]
    #[inline(always)]
    #[allow(unsafe_code)]
    pub fn fmaf(a: f32, b: f32, c: f32) -> f32 {
        let r: u32;
        // SAFETY: pure register arithmetic on the FPU; s13–s15 are declared clobbered.
        unsafe {
            core::arch::asm!(
                "vmov s13, {a}",
                "vmov s14, {b}",
                "vmov s15, {c}",
                "vfma.f32 s15, s13, s14",
                "vmov {r}, s15",
                a = in(reg) a.to_bits(),
                b = in(reg) b.to_bits(),
                c = in(reg) c.to_bits(),
                r = lateout(reg) r,
                out("s13") _,
                out("s14") _,
                out("s15") _,
                options(pure, nomem, nostack),
            );
        }
        f32::from_bits(r)
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::Real;

    fn generic_identities<T: Real>() {
        let x = T::from_f64(0.3);
        let (s, c) = x.sin_cos();
        assert!((s * s + c * c - T::ONE).abs() <= T::from_f64(4.0) * T::EPSILON);
        assert_eq!(T::from_f64(9.0).sqrt(), T::from_f64(3.0));
        assert_eq!(T::from_f64(2.0).powi(10), T::from_f64(1024.0));
        assert_eq!(T::from_f64(2.0).powi(-2), T::from_f64(0.25));
        assert_eq!(T::NAN.clamp(-T::ONE, T::ONE), -T::ONE);
        assert_eq!(T::NAN.max(T::ONE), T::ONE);
        assert_eq!(T::NAN.min(T::ONE), T::ONE);
        assert_eq!((-T::TWO).abs(), T::TWO);
        assert_eq!(T::from_f64(-0.0).signum(), T::ZERO);
        assert!(!T::INFINITY.is_finite());
        assert!(T::NAN.is_nan());
        // mul_add is fused: (1+ε)(1−ε) − 1 = −ε² exactly, which the unfused form loses.
        let e = T::EPSILON;
        assert_eq!((T::ONE + e).mul_add(T::ONE - e, -T::ONE), -(e * e));
    }

    /// `in_open_closed` agrees with `lo < x && x <= hi`, and `in_closed` with
    /// `lo <= x && x <= hi`, on the special values, values next to the bounds and a sweep
    /// of bit patterns (every sign, NaN payloads, subnormals).
    #[test]
    fn in_open_closed_is_the_float_comparison() {
        let bounds = [
            (0.0f32, 1.0f32),
            (0.0, f32::INFINITY),
            (f32::MIN_POSITIVE, f32::MAX),
            (f32::MIN_POSITIVE, f32::INFINITY),
            (1e-3, 2.5),
        ];
        let mut xs = std::vec![
            0.0f32,
            -0.0,
            1.0,
            -1.0,
            f32::MIN_POSITIVE,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            f32::from_bits(1),
            f32::from_bits(0x8000_0001),
            f32::from_bits(0x7fc0_0001),
            f32::from_bits(0xffff_ffff),
        ];
        for (lo, hi) in bounds {
            for b in [lo, hi] {
                xs.extend([b, f32::from_bits(b.to_bits() + 1), -b]);
                if b.to_bits() > 0 {
                    xs.push(f32::from_bits(b.to_bits() - 1));
                }
            }
        }
        let mut k = 0x9e37_79b9u32;
        for _ in 0..100_000 {
            k ^= k << 13;
            k ^= k >> 17;
            k ^= k << 5;
            xs.push(f32::from_bits(k));
        }
        for (lo, hi) in bounds {
            for &x in &xs {
                assert_eq!(
                    x.in_open_closed(lo, hi),
                    lo < x && x <= hi,
                    "{x:e} in ({lo:e}, {hi:e}]"
                );
                if lo > 0.0 {
                    assert_eq!(
                        x.in_closed(lo, hi),
                        lo <= x && x <= hi,
                        "{x:e} in [{lo:e}, {hi:e}]"
                    );
                }
                let (x, lo, hi) = (f64::from(x), f64::from(lo), f64::from(hi));
                assert_eq!(
                    x.in_open_closed(lo, hi),
                    lo < x && x <= hi,
                    "{x:e} in ({lo:e}, {hi:e}]"
                );
                if lo > 0.0 {
                    assert_eq!(
                        x.in_closed(lo, hi),
                        lo <= x && x <= hi,
                        "{x:e} in [{lo:e}, {hi:e}]"
                    );
                }
            }
        }
    }

    #[test]
    fn sqrt_epsilon_is_the_rounded_square_root() {
        assert_eq!(f32::SQRT_EPSILON.to_bits(), f32::EPSILON.sqrt().to_bits());
        assert_eq!(f64::SQRT_EPSILON.to_bits(), f64::EPSILON.sqrt().to_bits());
        assert_eq!(
            <f32 as Real>::SQRT_EPSILON.to_bits(),
            (f64::from(f32::EPSILON).sqrt() as f32).to_bits()
        );
    }

    /// `bound_diagonal9` agrees bit for bit with the float rule (below lo → lo, above hi
    /// or NaN → hi) and its `±hi` flag with `|d| ≤ hi`, on special values, values next to
    /// the bounds and a sweep of bit patterns, for f32 and f64.
    #[test]
    fn bound_diagonal9_is_the_float_rule() {
        let bounds = [
            (1e-6f32, 100.0f32),
            (f32::MIN_POSITIVE, f32::INFINITY),
            (1.0, 1.0),
        ];
        let mut xs = std::vec![
            0.0f32,
            -0.0,
            1.0,
            -1.0,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            f32::from_bits(1),
            f32::from_bits(0x8000_0001),
            f32::from_bits(0xffff_ffff),
        ];
        for (lo, hi) in bounds {
            for b in [lo, hi] {
                xs.extend([
                    b,
                    -b,
                    f32::from_bits(b.to_bits() + 1),
                    f32::from_bits(b.to_bits() - 1),
                ]);
            }
        }
        let mut k = 0x2545_f491u32;
        for _ in 0..20_000 {
            k ^= k << 13;
            k ^= k >> 17;
            k ^= k << 5;
            xs.push(f32::from_bits(k));
        }
        fn rule<T: Real>(d: T, lo: T, hi: T) -> T {
            if d >= lo && d <= hi {
                d
            } else if d < lo {
                lo
            } else {
                hi
            }
        }
        fn check<T: Real>(xs: &[T], lo: T, hi: T) {
            for c in xs.chunks(9) {
                let mut p = [[T::ZERO; 9]; 9];
                for (i, &x) in c.iter().enumerate() {
                    p[i][i] = x;
                }
                let mut q = p;
                let ok = T::bound_diagonal9(&mut q, lo, hi);
                let want = (0..9).all(|i| p[i][i].abs() <= hi);
                assert_eq!(ok, want, "{c:?} in [{lo}, {hi}]");
                for i in 0..9 {
                    let (a, b) = (q[i][i], rule(p[i][i], lo, hi));
                    assert!(
                        a == b || (a.is_nan() && b.is_nan()),
                        "{:?} -> {a:?}",
                        p[i][i]
                    );
                    assert!(
                        !a.is_nan() && (a != T::ZERO || b.copysign(T::ONE) == a.copysign(T::ONE))
                    );
                }
            }
        }
        for (lo, hi) in bounds {
            check(&xs, lo, hi);
            let xd: std::vec::Vec<f64> = xs.iter().map(|&x| f64::from(x)).collect();
            check(&xd, f64::from(lo), f64::from(hi));
        }
    }

    /// `flush_below` agrees bit for bit with `if x.abs() < tiny { +0 } else { x }` on
    /// the special values, values next to the thresholds and a sweep of bit patterns,
    /// and `below` with `x.abs() < tiny`.
    #[test]
    fn flush_below_is_the_float_select() {
        let tinies = [
            0.0f32,
            -0.0,
            f32::from_bits(1),
            f32::MIN_POSITIVE,
            1e-18,
            1.0,
            f32::INFINITY,
        ];
        let mut xs = std::vec![
            0.0f32,
            -0.0,
            f32::NAN,
            -f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY
        ];
        for t in tinies {
            let t = t.abs();
            xs.extend([t, -t, f32::from_bits(t.to_bits() + 1)]);
            if t.to_bits() > 0 {
                xs.extend([
                    f32::from_bits(t.to_bits() - 1),
                    -f32::from_bits(t.to_bits() - 1),
                ]);
            }
        }
        let mut k = 0x9e37_79b9u32;
        for _ in 0..100_000 {
            k ^= k << 13;
            k ^= k >> 17;
            k ^= k << 5;
            xs.push(f32::from_bits(k));
        }
        for t in &tinies {
            for &x in &xs {
                let want = if x.abs() < *t { 0.0 } else { x };
                assert_eq!(
                    x.flush_below(*t).to_bits(),
                    want.to_bits(),
                    "{x:e} below {t:e}"
                );
                assert_eq!(x.below(*t), x.abs() < *t, "{x:e} below {t:e}");
                let (x, t) = (f64::from(x), f64::from(*t));
                let want = if x.abs() < t { 0.0 } else { x };
                assert_eq!(
                    x.flush_below(t).to_bits(),
                    want.to_bits(),
                    "{x:e} below {t:e}"
                );
                assert_eq!(x.below(t), x.abs() < t, "{x:e} below {t:e}");
            }
        }
    }

    #[test]
    fn identities_f32() {
        generic_identities::<f32>();
    }
    #[test]
    fn identities_f64() {
        generic_identities::<f64>();
    }
}
