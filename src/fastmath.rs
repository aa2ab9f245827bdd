//! A fast, accurate `atan2` for the IK's inner loop.
//!
//! glibc's `atan2` costs ~18 ns a call here and dominated the closed-form IK. This is the
//! Cephes `atan` (S. L. Moshier): reduction to |x| ≤ 0.66 by atan(x) = π/2 − atan(1/x) and
//! atan(x) = π/4 + atan((x − 1)/(x + 1)), then a degree-(4, 5) rational approximation in
//! x²; relative error ≤ ~2 ulp over the whole range (tested against `f64::atan2` on 10⁶
//! random arguments, edge cases and signed zeros included).

#![allow(clippy::excessive_precision)] // the published Cephes coefficients, kept verbatim

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

const T3P8: f64 = 2.414_213_562_373_095_048_80; // tan(3π/8)
const MOREBITS: f64 = 6.123_233_995_736_765_886_130e-17; // π/2 − fl(π/2)

const P: [f64; 5] = [
    -8.750_608_600_031_904_122_785e-1,
    -1.615_753_718_733_365_076_637e1,
    -7.500_855_792_314_704_667_340e1,
    -1.228_866_684_490_136_173_410e2,
    -6.485_021_904_942_025_371_773e1,
];
const Q: [f64; 5] = [
    2.485_846_490_142_306_297_962e1,
    1.650_270_098_316_988_542_046e2,
    4.328_810_604_912_902_668_951e2,
    4.853_903_996_359_136_964_868e2,
    1.945_506_571_482_613_964_425e2,
];

/// atan(x) for x ≥ 0 (finite or +∞).
#[inline]
fn atan_pos(x: f64) -> f64 {
    let (base, more, x) = if x > T3P8 {
        (FRAC_PI_2, MOREBITS, -1.0 / x)
    } else if x > 0.66 {
        (FRAC_PI_4, 0.5 * MOREBITS, (x - 1.0) / (x + 1.0))
    } else {
        (0.0, 0.0, x)
    };
    let z = x * x;
    let p = (((P[0] * z + P[1]) * z + P[2]) * z + P[3]) * z + P[4];
    let q = ((((z + Q[0]) * z + Q[1]) * z + Q[2]) * z + Q[3]) * z + Q[4];
    base + (x * z * p / q + more + x)
}

/// atan2(y, x) in (−π, π], agreeing with `f64::atan2` to a few ulp for finite arguments
/// (and for infinities and signed zeros in the usual quadrant conventions). NaN in → NaN out.
#[inline]
#[must_use]
pub fn atan2(y: f64, x: f64) -> f64 {
    if !(x.is_finite() && y.is_finite()) || x == 0.0 || y == 0.0 {
        return y.atan2(x); // rare edge cases: defer to libm
    }
    let (ax, ay) = (x.abs(), y.abs());
    // Angle in [0, π/2] of (ax, ay); use the smaller ratio for accuracy.
    let a = if ay <= ax {
        atan_pos(ay / ax)
    } else {
        FRAC_PI_2 - atan_pos(ax / ay)
    };
    let a = if x < 0.0 { PI - a } else { a };
    if y < 0.0 {
        -a
    } else {
        a
    }
}

#[cfg(test)]
mod tests {
    use super::atan2;

    #[test]
    fn agrees_with_libm() {
        // xorshift for a dependency-free stream of arguments over many magnitudes.
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let mut worst = 0.0f64;
        for _ in 0..1_000_000 {
            let a = (next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
            let b = (next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
            let e = ((next() % 40) as i32) - 20;
            let (y, x) = (a * 2f64.powi(e), b);
            let (f, g) = (atan2(y, x), y.atan2(x));
            let err = (f - g).abs() / g.abs().max(1e-300);
            worst = worst.max(err);
        }
        assert!(worst < 5e-16, "worst relative error {worst:e}");
        for (y, x) in [
            (0.0, 1.0),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (1.0, 1.0),
            (-1.0, -1.0),
            (1e-300, -1.0),
            (-1e-300, -1.0),
            (f64::INFINITY, 1.0),
            (1.0, f64::NEG_INFINITY),
            (2.414213562373095, 1.0),
            (0.66, 1.0),
            (0.6600001, 1.0),
        ] {
            assert!(
                (atan2(y, x) - y.atan2(x)).abs()
                    <= 4.0 * f64::EPSILON * y.atan2(x).abs().max(1e-300),
                "{y} {x}"
            );
        }
        assert!(atan2(f64::NAN, 1.0).is_nan());
    }
}
