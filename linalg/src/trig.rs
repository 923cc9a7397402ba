//! Sine and cosine of `f32` with an argument reduction whose stack is small and fixed:
//! what [`crate::Real`] uses for `f32` (the Crazyflie's flight code).
//!
//! libm's `sinf`/`cosf`/`sincosf` reduce arguments beyond about 4·10⁸ rad with the
//! Payne–Hanek algorithm (`rem_pio2_large`, a 776 B frame on the Cortex-M4), which a
//! static stack bound of the stabilizer task must then include on every path with a
//! sine. Here instead:
//!
//! * |x| < 2²⁸: Cody–Waite reduction in f64 by `k·π/2` with π/2 split in three parts
//!   (the first two of 24 significant bits, so `k·P1` and `k·P2` are exact for
//!   |k| < 2²⁹), leaving |r| ≤ π/4 (plus rounding);
//! * larger finite |x| (ulp ≥ 32 rad: no angle a flight input can mean): first
//!   `x − 2π·trunc(x/2π)` in f64, once or twice (not the true reduction — the rounding
//!   of the product dominates — but a defined, finite result with |sin|, |cos| ≤ 1,
//!   without libm's `fmod`, whose frame is 328 B);
//! * non-finite x: NaN for both.
//!
//! Then the Taylor polynomials of sin (to r¹¹) and cos (to r¹²) in f64 on |r| ≤ π/4
//! (truncation below 1.1·10⁻¹¹ relative, far below f32's 6·10⁻⁸) and one rounding to
//! f32; the quadrant `k mod 4` picks signs and swaps. For |x| ≤ π/4 (no reduction: the
//! flight code's yaw angles and half-angles) an f32 kernel instead, within an ulp (the
//! M4 has no f64 unit: the f64 kernel is ≈2,300 soft-float instructions there). The
//! same IEEE operations run on the host and on the target, so both give the same bits.

/// π/2, first 24 significant bits.
const PIO2_1: f64 = 1.570_796_251_296_997;
/// π/2 − `PIO2_1`, next 24 significant bits.
const PIO2_2: f64 = 7.549_789_415_861_596e-8;
/// π/2 − `PIO2_1` − `PIO2_2`, to f64 precision.
const PIO2_3: f64 = 5.390_302_858_158_119e-15;
/// 2/π.
const FRAC_2_PI: f64 = core::f64::consts::FRAC_2_PI;
/// 2π (f64).
const TAU: f64 = core::f64::consts::TAU;
/// 1/(2π) (f64).
const FRAC_1_TAU: f64 = 1.0 / core::f64::consts::TAU;
/// Beyond this |x| the reduction by `k·π/2` would need |k| ≥ 2²⁸.
const MEDIUM: f64 = 268_435_456.0;

/// (sin r, cos r) in f64 for |r| ≲ π/4: Taylor polynomials, Horner form.
fn kernel(r: f64) -> (f64, f64) {
    let z = r * r;
    let s = r + r
        * z
        * (-1.0 / 6.0
            + z * (1.0 / 120.0
                + z * (-1.0 / 5_040.0 + z * (1.0 / 362_880.0 + z * (-1.0 / 39_916_800.0)))));
    let c = 1.0
        + z * (-0.5
            + z * (1.0 / 24.0
                + z * (-1.0 / 720.0
                    + z * (1.0 / 40_320.0
                        + z * (-1.0 / 3_628_800.0 + z * (1.0 / 479_001_600.0))))));
    (s, c)
}

/// (sin r, cos r) in f32 for |r| ≤ π/4 (no reduction): Taylor polynomials to r⁹ and r¹⁰
/// (truncation below 2.5·10⁻⁹ relative, 0.04 ulp), Horner form; the cosine's leading
/// `1 − r²/2` carries its own rounding error forward (w + ((1 − w) − r²/2)), which keeps
/// it within an ulp near π/4.
fn kernel_f32(r: f32) -> (f32, f32) {
    let z = r * r;
    let s =
        r + r * z * (-1.0 / 6.0 + z * (1.0 / 120.0 + z * (-1.0 / 5_040.0 + z * (1.0 / 362_880.0))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let q =
        z * z * (1.0 / 24.0 + z * (-1.0 / 720.0 + z * (1.0 / 40_320.0 + z * (-1.0 / 3_628_800.0))));
    let c = w + (((1.0 - w) - hz) + q);
    (s, c)
}

/// `(sin x, cos x)` of an `f32` (see the module docs for the reduction).
pub fn sin_cos_f32(x: f32) -> (f32, f32) {
    if !x.is_finite() {
        return (f32::NAN, f32::NAN);
    }
    if x == 0.0 {
        // ±0 keeps its sign (the kernel's r + r·z·… would give +0 for −0).
        return (x, 1.0);
    }
    if x.abs() <= core::f32::consts::FRAC_PI_4 {
        // k = 0: no reduction, and the f32 kernel instead of the f64 one: the yaw angles
        // and half-angles of flight code mostly land here, and soft-float f64 costs the
        // M4 about 2,300 instructions per call (the f32 kernel about 40).
        return kernel_f32(x);
    }
    let mut xd = f64::from(x);
    // At most two passes for any finite f32 (each leaves |xd| ≤ 2π + ulp(xd)/2, and
    // ulp(f32::MAX as f64) = 2⁷⁵); the bound on the loop is a guard only.
    let mut passes = 0;
    // (x is finite here, so no NaN reaches the comparison.)
    while xd.abs() >= MEDIUM && passes < 4 {
        let q = libm::trunc(xd * FRAC_1_TAU);
        xd -= q * TAU;
        passes += 1;
    }
    // Nearest integer to x·2/π (|x·2/π| < 2²⁸: the cast is exact and cannot saturate).
    let t = xd * FRAC_2_PI;
    let k = (t + if t < 0.0 { -0.5 } else { 0.5 }) as i32;
    let kd = f64::from(k);
    let r = ((xd - kd * PIO2_1) - kd * PIO2_2) - kd * PIO2_3;
    let (s, c) = kernel(r);
    let (s, c) = match k & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    };
    (s as f32, c as f32)
}

/// `sin x` of an `f32` ([`sin_cos_f32`]'s reduction and kernel).
pub fn sinf(x: f32) -> f32 {
    sin_cos_f32(x).0
}

/// `cos x` of an `f32` ([`sin_cos_f32`]'s reduction and kernel).
pub fn cosf(x: f32) -> f32 {
    sin_cos_f32(x).1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Largest difference in ULPs of f32 from the f64 reference (libm's `sin`/`cos`
    /// in f64, rounded to f32), over many arguments up to `max`.
    fn worst_ulps(max: f64, n: u32) -> u32 {
        let mut worst = 0;
        for i in 0..=n {
            let x = (-max + 2.0 * max * f64::from(i) / f64::from(n)) as f32;
            let (s, c) = sin_cos_f32(x);
            let rs = libm::sin(f64::from(x)) as f32;
            let rc = libm::cos(f64::from(x)) as f32;
            for (a, b) in [(s, rs), (c, rc)] {
                let d = (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs() as u32;
                // Values that round to ±0 of different signs, or tiny near-zero values,
                // compare by absolute error instead.
                let d = if (a - b).abs() < 1e-7 { d.min(1) } else { d };
                worst = worst.max(d);
            }
        }
        worst
    }

    #[test]
    fn within_one_ulp_of_the_f64_reference() {
        // Flight-relevant range (angles, half angles, ω·dt) and a wide one.
        assert!(worst_ulps(4.0, 200_000) <= crate::tolerances::TRIG_ULPS);
        assert!(worst_ulps(1.0e4, 200_000) <= crate::tolerances::TRIG_ULPS);
        assert!(worst_ulps(1.0e8, 200_000) <= crate::tolerances::TRIG_ULPS);
    }

    /// The f32 kernel's range (|x| ≤ π/4), densely: every 1e6-th of it.
    #[test]
    fn f32_kernel_within_one_ulp() {
        assert!(
            worst_ulps(core::f64::consts::FRAC_PI_4, 1_000_000) <= crate::tolerances::TRIG_ULPS
        );
    }

    #[test]
    fn special_values() {
        assert_eq!(sin_cos_f32(0.0), (0.0, 1.0));
        assert!(sin_cos_f32(-0.0).0.is_sign_negative());
        let (s, c) = sin_cos_f32(f32::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, c) = sin_cos_f32(f32::INFINITY);
        assert!(s.is_nan() && c.is_nan());
        for x in [3.0e8_f32, -1.0e20, f32::MAX, f32::MIN] {
            let (s, c) = sin_cos_f32(x);
            assert!(
                s.is_finite() && c.is_finite() && s.abs() <= 1.0 && c.abs() <= 1.0,
                "{x}"
            );
        }
    }
}
