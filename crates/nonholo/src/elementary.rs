//! sin, cos, sinc and ln in plain arithmetic (no table, no call, no branch but selects), so that a
//! loop over lanes of robots vectorizes and each lane's result is the scalar call's to the bit.
//! Within an ulp or two of libm's; [`sincos`] hands arguments beyond [`REDUCED`] to libm.

use std::f64::consts::{FRAC_2_PI, FRAC_PI_4, LN_2, SQRT_2};

/// |x| \[rad\] up to which [`sincos_reduced`] holds: x − k·π/2 is exact in three parts for
/// |k| < 2^20 (Cody and Waite 1980, "Software Manual for the Elementary Functions").
pub const REDUCED: f64 = 1e6;

/// π/2 in three parts: the first two of 30 significant bits, so that k times each is exact for
/// |k| < 2^20 (their sum is π/2 to about 2^-150).
const PI_2_PARTS: [f64; 3] = [1.570796325802803, 9.920935791635221e-10, 5.170182981794105e-19];

/// 1.5·2^52: adding it rounds a double of magnitude below 2^51 to an integer, held in the low
/// bits of the sum.
const ROUNDER: f64 = 6755399441055744.0;

// The polynomials' coefficients: near-minimax fits, rounded to doubles, that `tools/minimax.py`
// derives and prints (the Python suite checks these against it).

/// (sin r / r − 1)/r² in r², |r| ≤ π/4: fit error 2.0e-17.
const SIN: [f64; 6] = [
    -0.16666666666666666,
    0.008333333333330948,
    -0.00019841269836758574,
    2.755731610255244e-06,
    -2.5051131845003624e-08,
    1.5918129294866608e-10,
];

/// (cos r − 1)/r² in r², |r| ≤ π/4: fit error 2.0e-19.
const COS: [f64; 7] = [
    -0.5,
    0.04166666666666664,
    -0.0013888888888880775,
    2.480158729369346e-05,
    -2.7557315566341895e-07,
    2.0875886738047052e-09,
    -1.1367998654022494e-11,
];

/// atanh f / f in f², |f| ≤ (√2 − 1)/(√2 + 1): fit error 1.2e-18.
const ATANH: [f64; 8] = [
    1.0,
    0.33333333333333826,
    0.1999999999965117,
    0.1428571438032084,
    0.11111098528363024,
    0.09091815840114664,
    0.07656264074182095,
    0.07404855180327638,
];

/// The polynomial `c[0] + c[1]·z + … + c[N−1]·z^(N−1)` by Horner's rule, from the last
/// coefficient (not from 0·z + c[N−1], which the compiler may not simplify: 0·inf is NaN).
#[inline(always)]
fn horner<const N: usize>(c: &[f64; N], z: f64) -> f64 {
    c[..N - 1].iter().rev().fold(c[N - 1], |acc, &ci| acc * z + ci)
}

/// (sin x, cos x) for |x| ≤ [`REDUCED`] (and NaN for NaN): x reduced by the nearest multiple
/// k·π/2 (then `sincos_in_quadrant`).
#[inline(always)]
pub fn sincos_reduced(x: f64) -> (f64, f64) {
    let shifted = x * FRAC_2_PI + ROUNDER;
    let k = shifted - ROUNDER;
    let [p1, p2, p3] = PI_2_PARTS;
    sincos_in_quadrant(((x - k * p1) - k * p2) - k * p3, shifted.to_bits())
}

/// (sin, cos) of r + q·π/2 for |r| ≤ π/4, where the two low bits of `quadrant` are q mod 4:
/// the polynomials at r, the quadrant chosen by selects.
#[inline(always)]
pub(crate) fn sincos_in_quadrant(r: f64, quadrant: u64) -> (f64, f64) {
    let r2 = r * r;
    let (sin, cos) = (r + r * r2 * horner(&SIN, r2), 1.0 + r2 * horner(&COS, r2));
    let (sin, cos) = if quadrant & 1 == 0 { (sin, cos) } else { (cos, -sin) };
    if quadrant & 2 == 0 {
        (sin, cos)
    } else {
        (-sin, -cos)
    }
}

/// (sin x, cos x): [`sincos_reduced`] within [`REDUCED`], libm's beyond.
#[inline]
pub fn sincos(x: f64) -> (f64, f64) {
    if x.abs() <= REDUCED {
        sincos_reduced(x)
    } else {
        libm::sincos(x)
    }
}

/// sin(x)/x (1 at 0, unnormalized, unlike numpy's): within π/4 a polynomial (`sinc_series`),
/// exact to an ulp at 0 and without a division; beyond, `sin_x()` / x, where
/// `sin_x` gives sin x (it is not called within π/4).
#[inline(always)]
pub fn sinc(x: f64, sin_x: impl FnOnce() -> f64) -> f64 {
    if x.abs() <= FRAC_PI_4 {
        sinc_series(x)
    } else {
        sin_x() / x
    }
}

/// sin(x)/x for |x| ≤ π/4: [`sincos_reduced`]'s sine polynomial over x.
#[inline(always)]
pub(crate) fn sinc_series(x: f64) -> f64 {
    let x2 = x * x;
    1.0 + x2 * horner(&SIN, x2)
}

/// A uniform number in [0, 1) of 52 bits: a double with the exponent of 1.0 and the high 52
/// bits of `bits` as its mantissa, minus 1.
#[inline(always)]
pub(crate) fn unit_interval(bits: u64) -> f64 {
    f64::from_bits((bits >> 12) | 1f64.to_bits()) - 1.0
}

/// ln x for a positive normal x: with its exponent e and mantissa m in (√2/2, √2],
/// ln x = e ln 2 + 2 atanh((m − 1)/(m + 1)), atanh by a polynomial.
#[inline(always)]
pub(crate) fn ln(x: f64) -> f64 {
    const MANTISSA: u64 = (1 << 52) - 1;
    let bits = x.to_bits();
    let m = f64::from_bits((bits & MANTISSA) | 1f64.to_bits());
    // The biased exponent as a double: its bits as the mantissa of 2^52, minus 2^52.
    let biased = f64::from_bits((bits >> 52) | 0x4330_0000_0000_0000) - 4503599627370496.0;
    let (m, e) = if m > SQRT_2 { (0.5 * m, biased - 1022.0) } else { (m, biased - 1023.0) };
    let f = (m - 1.0) / (m + 1.0);
    e * LN_2 + 2.0 * f * horner(&ATANH, f * f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{rngs::StdRng, Rng, SeedableRng};

    /// Within 1.5 ulp of 1 of libm's sin and cos on seeded arguments up to [`REDUCED`] (and near
    /// multiples of π/2, where the reduction cancels), libm's own beyond, NaN for NaN and ±inf.
    #[test]
    fn sincos_is_libms_within_an_ulp() {
        let mut rng = StdRng::seed_from_u64(11);
        for i in 0..400_000 {
            let x = match i % 4 {
                0 => rng.random_range(-4.0..4.0),
                1 => rng.random_range(-REDUCED..REDUCED),
                2 => (rng.random_range(-600_000i64..600_000) as f64) * std::f64::consts::FRAC_PI_2,
                _ => 10f64.powf(rng.random_range(-300.0..6.0)) * if rng.random_bool(0.5) { 1.0 } else { -1.0 },
            };
            let ((s, c), (s0, c0)) = (sincos(x), libm::sincos(x));
            let worst = (s - s0).abs().max((c - c0).abs());
            assert!(worst <= 1.5 * f64::EPSILON, "sincos({x:e}) = ({s}, {c}), libm ({s0}, {c0})");
        }
        for x in [1e7, -3.3e15, 1e300] {
            assert_eq!(sincos(x), libm::sincos(x));
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(sincos(x).0.is_nan() && sincos(x).1.is_nan(), "{x}");
        }
        assert_eq!(sincos(0.0), (0.0, 1.0));
    }

    /// sinc within 1.5 ulp of libm's sin x / x (and 1 at 0) across π/4, where it switches from
    /// its series to the quotient.
    #[test]
    fn sinc_is_sin_over_x() {
        let mut rng = StdRng::seed_from_u64(17);
        for _ in 0..200_000 {
            let x: f64 = rng.random_range(-1.6..1.6) * 10f64.powi(-rng.random_range(0..8));
            let exact = libm::sin(x) / x;
            let ours = sinc(x, || libm::sin(x));
            assert!((ours - exact).abs() <= 1.5 * f64::EPSILON, "sinc({x:e}) = {ours}, libm {exact}");
        }
        assert_eq!(sinc(0.0, || unreachable!("no sine within π/4")), 1.0);
    }

    /// Within 2 ulp of libm's ln over seeded numbers from 1e-300 to 1e300, and exact at 1.
    #[test]
    fn ln_is_libms_within_two_ulp() {
        let mut rng = StdRng::seed_from_u64(13);
        for i in 0..400_000 {
            let x = if i % 2 == 0 { rng.random_range(1e-17..1.0) } else { 10f64.powf(rng.random_range(-300.0..300.0)) };
            let (ours, exact) = (ln(x), libm::log(x));
            assert!(
                (ours - exact).abs() <= 2.0 * f64::EPSILON * exact.abs().max(1.0),
                "ln({x:e}) = {ours}, libm {exact}"
            );
        }
        assert_eq!(ln(1.0), 0.0);
    }

    /// The 52-bit uniform: 0 for no bits, the largest below 1 for all of them, j·2^-52 for the
    /// bits j·2^12.
    #[test]
    fn unit_interval_spans_zero_to_one() {
        assert_eq!(unit_interval(0), 0.0);
        assert_eq!(unit_interval(u64::MAX), 1.0 - f64::EPSILON);
        assert_eq!(unit_interval(12345 << 12), 12345.0 * f64::EPSILON);
    }
}
