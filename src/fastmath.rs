//! Fast, accurate `atan2` and `sin_cos` for the IK's inner loop.
//!
//! glibc's `atan2` costs ~18 ns a call here and dominated the closed-form IK. `atan2` uses
//! the Cephes (S. L. Moshier) degree-(4, 5) rational approximation of atan on
//! |u| ≤ tan(π/8), reached branch-free from (y, x) by octant symmetry and one division;
//! `sin_cos` uses the Cephes polynomials after one shared Cody–Waite reduction. Both agree
//! with libm to ≤ 5e-16 (tested on 10⁶ arguments, edge cases and signed zeros included).

#![allow(clippy::excessive_precision)] // the published Cephes coefficients, kept verbatim

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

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

const TAN_PI_8: f64 = 0.414_213_562_373_095_03; // tan(π/8)

/// atan2(y, x) in (−π, π], agreeing with `f64::atan2` to a few ulp for finite arguments
/// (and for infinities and signed zeros in the usual quadrant conventions). NaN in → NaN out.
///
/// Branch-free on the common path (selects, not jumps: the IK feeds it arguments whose
/// octant is unpredictable): reduce to u ∈ [−tan(π/8), tan(π/8)] by one division —
/// u = min/max, or (min − max)/(min + max) with π/4 added back — then the Cephes rational
/// approximation of atan(u), then undo the octant.
#[inline(always)]
#[must_use]
pub fn atan2(y: f64, x: f64) -> f64 {
    if atan2_is_edge(y, x) {
        return y.atan2(x); // rare edge cases: defer to libm
    }
    atan2_core(y, x)
}

/// Whether (y, x) is one of the cases [`atan2`] hands to libm (a zero or a non-finite
/// argument), where [`atan2_core`] does not apply.
#[inline(always)]
pub(crate) fn atan2_is_edge(y: f64, x: f64) -> bool {
    !(x.is_finite() && y.is_finite()) || x == 0.0 || y == 0.0
}

/// The branch-free body of [`atan2`] for finite, nonzero x and y: the same operations, so
/// the batched IK (which tests [`atan2_is_edge`] per lane) agrees with it to the bit.
#[inline(always)]
pub(crate) fn atan2_core(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = (ax.min(ay), ax.max(ay));
    let big = lo > TAN_PI_8 * hi;
    let num = if big { lo - hi } else { lo };
    let den = if big { lo + hi } else { hi };
    let (base, more) = if big {
        (FRAC_PI_4, 0.5 * MOREBITS)
    } else {
        (0.0, 0.0)
    };
    let u = num / den;
    let z = u * u;
    let p = (((P[0] * z + P[1]) * z + P[2]) * z + P[3]) * z + P[4];
    let q = ((((z + Q[0]) * z + Q[1]) * z + Q[2]) * z + Q[3]) * z + Q[4];
    let r = base + (u * z * p / q + more + u);
    let r = if ay > ax { FRAC_PI_2 - r } else { r };
    let r = if x < 0.0 { PI - r } else { r };
    r.copysign(y)
}

/// [`atan2`] of `N` independent pairs, lane by lane: the same operations per lane (so the
/// same bits as `N` calls), laid out so that the compiler can run the lanes in one vector.
/// The rare edge lanes (a zero or non-finite argument) go to libm as in [`atan2`].
#[inline(always)]
#[must_use]
pub fn atan2_lanes<const N: usize>(y: [f64; N], x: [f64; N]) -> [f64; N] {
    let core: [f64; N] = std::array::from_fn(|l| atan2_core(y[l], x[l]));
    std::array::from_fn(|l| {
        if atan2_is_edge(y[l], x[l]) {
            y[l].atan2(x[l])
        } else {
            core[l]
        }
    })
}

/// [`atan2_lanes`] of four pairs in one AVX vector: the operations of [`atan2_core`], lane
/// by lane and in the same order (abs, min/max, compare, one division, the two Horner
/// polynomials, a second division, the octant undone by selects, copysign), so the same
/// bits; the edge lanes go to libm as in [`atan2`]. Written out with intrinsics because
/// LLVM left `atan2_lanes` scalar in the scalar IK (`IkProblem::solve`): there the lanes
/// cost four times the instructions.
///
/// # Safety
/// The CPU must support AVX2 (the IK calls it only through a token built after checking
/// `isa::Isa::Avx2`, inside functions compiled with AVX2).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
#[must_use]
pub(crate) unsafe fn atan2_x4(y: [f64; 4], x: [f64; 4]) -> [f64; 4] {
    use std::arch::x86_64::*;
    // The arithmetic intrinsics are safe to call here: AVX2 is enabled on this function.
    // SAFETY: unaligned loads of four f64 from `[f64; 4]` arrays that live for the whole
    // call.
    let (vy, vx) = unsafe { (_mm256_loadu_pd(y.as_ptr()), _mm256_loadu_pd(x.as_ptr())) };
    let sign = _mm256_set1_pd(-0.0);
    let (ax, ay) = (_mm256_andnot_pd(sign, vx), _mm256_andnot_pd(sign, vy));
    let (lo, hi) = (_mm256_min_pd(ax, ay), _mm256_max_pd(ax, ay));
    let big = _mm256_cmp_pd::<_CMP_GT_OQ>(lo, _mm256_mul_pd(_mm256_set1_pd(TAN_PI_8), hi));
    let num = _mm256_blendv_pd(lo, _mm256_sub_pd(lo, hi), big);
    let den = _mm256_blendv_pd(hi, _mm256_add_pd(lo, hi), big);
    let base = _mm256_and_pd(big, _mm256_set1_pd(FRAC_PI_4));
    let more = _mm256_and_pd(big, _mm256_set1_pd(0.5 * MOREBITS));
    let u = _mm256_div_pd(num, den);
    let z = _mm256_mul_pd(u, u);
    // One Horner step, acc·z + k.
    macro_rules! step {
        ($acc:expr, $k:expr) => {
            _mm256_add_pd(_mm256_mul_pd($acc, z), _mm256_set1_pd($k))
        };
    }
    let p = step!(
        step!(step!(step!(_mm256_set1_pd(P[0]), P[1]), P[2]), P[3]),
        P[4]
    );
    let q0 = _mm256_add_pd(z, _mm256_set1_pd(Q[0]));
    let q = step!(step!(step!(step!(q0, Q[1]), Q[2]), Q[3]), Q[4]);
    let frac = _mm256_div_pd(_mm256_mul_pd(_mm256_mul_pd(u, z), p), q);
    let r = _mm256_add_pd(base, _mm256_add_pd(_mm256_add_pd(frac, more), u));
    let steep = _mm256_cmp_pd::<_CMP_GT_OQ>(ay, ax);
    let r = _mm256_blendv_pd(r, _mm256_sub_pd(_mm256_set1_pd(FRAC_PI_2), r), steep);
    let left = _mm256_cmp_pd::<_CMP_LT_OQ>(vx, _mm256_setzero_pd());
    let r = _mm256_blendv_pd(r, _mm256_sub_pd(_mm256_set1_pd(PI), r), left);
    let r = _mm256_or_pd(_mm256_andnot_pd(sign, r), _mm256_and_pd(sign, vy));
    // Edge lanes: a zero or a non-finite argument (|·| < ∞ is false for ∞ and NaN).
    let inf = _mm256_set1_pd(f64::INFINITY);
    let finite = _mm256_and_pd(
        _mm256_cmp_pd::<_CMP_LT_OQ>(ax, inf),
        _mm256_cmp_pd::<_CMP_LT_OQ>(ay, inf),
    );
    let zero = _mm256_or_pd(
        _mm256_cmp_pd::<_CMP_EQ_OQ>(vx, _mm256_setzero_pd()),
        _mm256_cmp_pd::<_CMP_EQ_OQ>(vy, _mm256_setzero_pd()),
    );
    let ones = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
    let edge = _mm256_movemask_pd(_mm256_or_pd(_mm256_xor_pd(finite, ones), zero)) != 0;
    let mut out = [0.0; 4];
    // SAFETY: an unaligned store of four f64 into `out`, a `[f64; 4]`.
    unsafe { _mm256_storeu_pd(out.as_mut_ptr(), r) };
    if edge {
        for l in 0..4 {
            if atan2_is_edge(y[l], x[l]) {
                out[l] = y[l].atan2(x[l]);
            }
        }
    }
    out
}

// Cephes sin/cos (S. L. Moshier): polynomials on [−π/4, π/4] after reduction by π/2
// split in three parts (Cody–Waite), exact for |x| up to ~1e5·π.
const SINCOF: [f64; 6] = [
    1.589_623_015_765_465_680_60e-10,
    -2.505_074_776_285_780_728_66e-8,
    2.755_731_362_138_572_452_13e-6,
    -1.984_126_982_958_953_859_96e-4,
    8.333_333_333_322_118_588_78e-3,
    -1.666_666_666_666_663_072_95e-1,
];
const COSCOF: [f64; 6] = [
    -1.135_853_652_138_768_173_00e-11,
    2.087_570_084_197_473_167_78e-9,
    -2.755_731_417_929_673_881_12e-7,
    2.480_158_728_885_170_453_48e-5,
    -1.388_888_888_887_305_641_16e-3,
    4.166_666_666_666_659_292_18e-2,
];
const DP1: f64 = 7.853_981_256_484_985_351_56e-1;
const DP2: f64 = 3.774_894_707_930_798_176_68e-8;
const DP3: f64 = 2.695_151_429_079_059_526_45e-15;

/// (sin x, cos x) for |x| ≤ 1e4 by one shared reduction; libm beyond (and for NaN/∞).
/// Agrees with `f64::sin_cos` to ~1e-16 absolute (tested on 10⁶ arguments).
#[inline(always)]
#[must_use]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if !(x.abs() <= 1e4) {
        return x.sin_cos();
    }
    // q = nearest multiple of π/2; z = x − q·π/2 in [−π/4, π/4] (π/2 = 2·(DP1 + DP2 + DP3)).
    // Round to nearest by truncation (a libm `round` call costs more than all the rest).
    let t = x * std::f64::consts::FRAC_2_PI;
    let qi = (t + if t >= 0.0 { 0.5 } else { -0.5 }) as i64;
    let q = qi as f64;
    let z = ((x - q * (2.0 * DP1)) - q * (2.0 * DP2)) - q * (2.0 * DP3);
    let zz = z * z;
    let poly =
        |c: &[f64; 6]| ((((c[0] * zz + c[1]) * zz + c[2]) * zz + c[3]) * zz + c[4]) * zz + c[5];
    let s = z + z * zz * poly(&SINCOF);
    let c = 1.0 - 0.5 * zz + zz * zz * poly(&COSCOF);
    // Quadrant without a jump (it is unpredictable for random φ): odd q swaps sin and cos;
    // q ≡ 2, 3 (mod 4) negates the sine, q ≡ 1, 2 the cosine.
    let q4 = qi & 3;
    let swap = q4 & 1 == 1;
    let (s1, c1) = (if swap { c } else { s }, if swap { s } else { c });
    let sign_s = 1.0 - 2.0 * ((q4 >> 1) & 1) as f64;
    let sign_c = 1.0 - 2.0 * (((q4 + 1) >> 1) & 1) as f64;
    (sign_s * s1, sign_c * c1)
}

/// [`sin_cos`] of four arguments in AVX vectors: the same IEEE operations lane by lane
/// (the reduction's rounding by truncation as `round_pd` towards zero, the quadrant from
/// q by float arithmetic, exact on these integers), so the same bits; lanes with |x| > 1e4
/// or not finite go to libm as in [`sin_cos`]. The FK of the exact IK's Newton step calls
/// it for its seven joints (`benches/chain.rs`, "newton step parts").
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
#[must_use]
pub(crate) unsafe fn sin_cos_x4(x: [f64; 4]) -> ([f64; 4], [f64; 4]) {
    use std::arch::x86_64::*;
    // SAFETY: an unaligned load of four f64 from `x`, which lives for the whole call.
    let vx = unsafe { _mm256_loadu_pd(x.as_ptr()) };
    let set = _mm256_set1_pd;
    let t = _mm256_mul_pd(vx, set(std::f64::consts::FRAC_2_PI));
    let pos = _mm256_cmp_pd::<_CMP_GE_OQ>(t, _mm256_setzero_pd());
    let half = _mm256_blendv_pd(set(-0.5), set(0.5), pos);
    // `as i64` truncates; + 0.0 turns a −0 into the +0 the integer round trip gives.
    let q = _mm256_add_pd(
        _mm256_round_pd::<{ _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC }>(_mm256_add_pd(t, half)),
        _mm256_setzero_pd(),
    );
    let z = _mm256_sub_pd(
        _mm256_sub_pd(
            _mm256_sub_pd(vx, _mm256_mul_pd(q, set(2.0 * DP1))),
            _mm256_mul_pd(q, set(2.0 * DP2)),
        ),
        _mm256_mul_pd(q, set(2.0 * DP3)),
    );
    let zz = _mm256_mul_pd(z, z);
    let poly = |c: &[f64; 6]| {
        let mut acc = set(c[0]);
        for &k in &c[1..] {
            acc = _mm256_add_pd(_mm256_mul_pd(acc, zz), set(k));
        }
        acc
    };
    let s = _mm256_add_pd(z, _mm256_mul_pd(_mm256_mul_pd(z, zz), poly(&SINCOF)));
    let c = _mm256_add_pd(
        _mm256_sub_pd(set(1.0), _mm256_mul_pd(set(0.5), zz)),
        _mm256_mul_pd(_mm256_mul_pd(zz, zz), poly(&COSCOF)),
    );
    // q mod 4 (exact: q is an integer below 2^15 here).
    let q4 = _mm256_sub_pd(
        q,
        _mm256_mul_pd(
            set(4.0),
            _mm256_round_pd::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(_mm256_mul_pd(
                q,
                set(0.25),
            )),
        ),
    );
    let eq = |k: f64| _mm256_cmp_pd::<_CMP_EQ_OQ>(q4, set(k));
    let swap = _mm256_or_pd(eq(1.0), eq(3.0));
    let (s1, c1) = (_mm256_blendv_pd(s, c, swap), _mm256_blendv_pd(c, s, swap));
    let neg_s = _mm256_cmp_pd::<_CMP_GE_OQ>(q4, set(2.0));
    let neg_c = _mm256_or_pd(eq(1.0), eq(2.0));
    let sign_s = _mm256_blendv_pd(set(1.0), set(-1.0), neg_s);
    let sign_c = _mm256_blendv_pd(set(1.0), set(-1.0), neg_c);
    let (mut so, mut co) = ([0.0; 4], [0.0; 4]);
    // SAFETY: unaligned stores of four f64 into `so` and `co`, both `[f64; 4]`.
    unsafe {
        _mm256_storeu_pd(so.as_mut_ptr(), _mm256_mul_pd(sign_s, s1));
        _mm256_storeu_pd(co.as_mut_ptr(), _mm256_mul_pd(sign_c, c1));
    }
    for l in 0..4 {
        if !(x[l].abs() <= 1e4) {
            (so[l], co[l]) = x[l].sin_cos();
        }
    }
    (so, co)
}

#[cfg(test)]
mod tests {
    use super::{atan2, sin_cos};

    /// [`super::sin_cos_x4`] is [`sin_cos`] to the bit, edge lanes included.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn sin_cos_x4_is_sin_cos_bit_for_bit() {
        if !crate::isa::Isa::Avx2.available() {
            return;
        }
        let mut xs: Vec<f64> = (0..200_000)
            .map(|i| -30.0 + 60.0 * i as f64 / 200_000.0)
            .collect();
        let pi = std::f64::consts::PI;
        for k in -8..=8 {
            let m = f64::from(k) * pi / 4.0;
            xs.extend([m, m.next_up(), m.next_down()]);
        }
        xs.extend([0.0, -0.0, 1e-300, -1e-300, 9999.9, 1e4, -1e4, 2e4, 1e300]);
        xs.extend([f64::NAN, f64::INFINITY, f64::NEG_INFINITY]);
        while !xs.len().is_multiple_of(4) {
            xs.push(0.5);
        }
        for c in xs.chunks(4) {
            let x = [c[0], c[1], c[2], c[3]];
            // SAFETY: the CPU has AVX2 (checked above).
            let (s, co) = unsafe { super::sin_cos_x4(x) };
            for l in 0..4 {
                let (s0, c0) = sin_cos(x[l]);
                assert_eq!(
                    (s[l].to_bits(), co[l].to_bits()),
                    (s0.to_bits(), c0.to_bits()),
                    "{}",
                    x[l]
                );
            }
        }
    }

    #[test]
    fn sin_cos_agrees_with_libm() {
        let mut worst = 0.0f64;
        let n = 1_000_000;
        for i in 0..=n {
            let x = -20.0 + 40.0 * i as f64 / n as f64;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        assert!(worst < 3e-16, "worst absolute error {worst:e}");
        let mut worst_far = 0.0f64;
        for i in 0..=100_000 {
            let x = -1e4 + 2e4 * i as f64 / 100_000.0 + 1e-3 * (i % 7) as f64;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst_far = worst_far.max((s - s0).abs()).max((c - c0).abs());
        }
        assert!(
            worst_far < 1e-15,
            "worst absolute error up to 1e4: {worst_far:e}"
        );
        for x in [
            0.0,
            -0.0,
            std::f64::consts::PI,
            -std::f64::consts::PI,
            1e-300,
            9999.9,
            1e4,
            2e4,
            1e300,
        ] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!((s - s0).abs() < 1e-12 && (c - c0).abs() < 1e-12, "{x}");
        }
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
    }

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

    /// The AVX copy gives `atan2`'s bits in every lane: random arguments over many
    /// magnitudes and signs, every octant boundary, and edge lanes (zeros of both signs,
    /// infinities, NaN) mixed with ordinary ones.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx_lanes_are_atan2_to_the_bit() {
        if !crate::isa::Isa::Avx2.available() {
            return; // no AVX2: nothing on this CPU runs the copy
        }
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
        let check = |y: [f64; 4], x: [f64; 4]| {
            // SAFETY: AVX2 checked above.
            let v = unsafe { super::atan2_x4(y, x) };
            for l in 0..4 {
                assert!(
                    same(v[l], atan2(y[l], x[l])),
                    "lane {l}: atan2({}, {})",
                    y[l],
                    x[l]
                );
            }
        };
        let mut s: u64 = 0x2545_F491_4F6C_DD1D;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let arg = |next: &mut dyn FnMut() -> u64| {
            let a = (next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
            a * 2f64.powi(((next() % 60) as i32) - 30)
        };
        for _ in 0..250_000 {
            let y = [0; 4].map(|_| arg(&mut next));
            let x = [0; 4].map(|_| arg(&mut next));
            check(y, x);
        }
        let t = super::TAN_PI_8;
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            t,
            -t,
            1.0 / t,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1e-300,
            -1e300,
        ];
        for &a in &special {
            for &b in &special {
                check([a, 0.5, b, -2.0], [b, -0.25, a, 3.0]);
            }
        }
        // The octant boundaries themselves, where a compare off by equality changes the
        // branch and the bits: lo = fl(tan(π/8)·hi) (the reduction's test), lo = hi (the
        // steep test), for random hi and all signs.
        for _ in 0..20_000 {
            let h = arg(&mut next).abs().max(1e-300);
            let lo = t * h;
            check([lo, h, -lo, h], [h, lo, -h, -h]);
            check([-lo, -h, h, -h], [-h, -lo, h, h]);
        }
    }
}
