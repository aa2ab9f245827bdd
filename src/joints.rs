//! Joint vectors θ1..θ7 (radians), finite by construction; one joint's limits
//! ([`JointLimit`]); the 2π-representatives of an angle ([`representative_near`],
//! [`continue_from`]); the joints' names ([`JOINT_NAMES`]).

use crate::error::kinematics::{check_all_finite, KinematicsError, Result};
use nalgebra::SVector;
use serde::Serialize;
use std::f64::consts::{PI, TAU};

/// Names of the seven revolute joints, θ1..θ7 in order (the exported URDF's and the ROS
/// joint trajectory's).
pub const JOINT_NAMES: [&str; 7] = [
    "joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7",
];

/// Wrap an angle to (−π, π].
///
/// ```
/// use redres::wrap_to_pi;
/// use std::f64::consts::PI;
/// assert_eq!(wrap_to_pi(PI), PI);
/// assert_eq!(wrap_to_pi(-PI), PI);
/// assert!((wrap_to_pi(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
/// ```
#[must_use]
#[inline]
pub fn wrap_to_pi(a: f64) -> f64 {
    // At most one turn off (the common case: the sum of two wrapped angles): selects, not
    // jumps, since which side is unpredictable; the same operations as the reduction below.
    if a > -3.0 * PI && a <= 3.0 * PI {
        let down = if a > PI { a - 2.0 * PI } else { a };
        return if a <= -PI { a + 2.0 * PI } else { down };
    }
    let mut w = a % (2.0 * PI); // in (-2π, 2π)
    if w <= -PI {
        w += 2.0 * PI;
    } else if w > PI {
        w -= 2.0 * PI;
    }
    w
}

/// Seven joint angles θ1..θ7 in radians. Always finite.
///
/// Joint angles produced by redres are wrapped to (−π, π]; angles given by a caller are
/// kept as given (FK does not care).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Joints(SVector<f64, 7>);

impl Joints {
    /// Checked constructor: rejects NaN and ±∞, naming the joint index (0-based).
    ///
    /// ```
    /// use redres::Joints;
    /// assert!(Joints::try_new([0.0; 7]).is_ok());
    /// let err = Joints::try_new([0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]).unwrap_err();
    /// assert!(err.to_string().contains("joints[2]"));
    /// ```
    pub fn try_new(q: [f64; 7]) -> Result<Self> {
        check_all_finite("joints", &q)?;
        Ok(Joints(SVector::from(q)))
    }

    /// From a slice of exactly seven angles.
    pub fn from_slice(q: &[f64]) -> Result<Self> {
        let arr: [f64; 7] = q.try_into().map_err(|_| KinematicsError::WrongCount {
            what: "joints",
            expected: "7",
            got: q.len(),
        })?;
        Self::try_new(arr)
    }

    /// Unchecked constructor for values the crate computed itself.
    pub(crate) fn new_unchecked(q: [f64; 7]) -> Self {
        Joints(SVector::from(q))
    }

    /// Angle of joint `j` (0-based: `get(0)` is θ1); `None` for `j ≥ 7`.
    ///
    /// ```
    /// use redres::Joints;
    /// let q = Joints::try_new([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]).unwrap();
    /// assert_eq!(q.get(6), Some(0.7));
    /// assert_eq!(q.get(7), None);
    /// ```
    #[must_use]
    pub fn get(&self, j: usize) -> Option<f64> {
        self.0.get(j).copied()
    }

    /// As an array `[θ1, …, θ7]`.
    #[must_use]
    pub fn to_array(&self) -> [f64; 7] {
        self.0.into()
    }

    /// As a nalgebra vector.
    #[must_use]
    pub fn as_vector(&self) -> &SVector<f64, 7> {
        &self.0
    }

    /// Every angle wrapped to (−π, π].
    #[must_use]
    pub fn wrapped(&self) -> Self {
        Joints(self.0.map(wrap_to_pi))
    }

    /// Largest angular distance to `other`, joint by joint, modulo 2π.
    #[must_use]
    pub fn max_angle_diff(&self, other: &Joints) -> f64 {
        (0..7)
            .map(|j| wrap_to_pi(self.0[j] - other.0[j]).abs())
            .fold(0.0, f64::max)
    }
}

/// Unwrap a sequence of angles: each one shifted by a multiple of 2π to lie within π of
/// the one before (continuous across ±π), the first one unchanged.
///
/// ```
/// use redres::joints::unwrap_angles;
/// let v = unwrap_angles([3.0, -3.0, 3.1].into_iter());
/// assert!((v[1] - (2.0 * std::f64::consts::PI - 3.0)).abs() < 1e-12);
/// assert!((v[2] - 3.1).abs() < 1e-12);
/// ```
pub fn unwrap_angles(v: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for x in v {
        let y = match out.last() {
            Some(&p) => p + wrap_to_pi(x - p),
            None => x,
        };
        out.push(y);
    }
    out
}

/// A closed interval `[min, max]` of one joint's angle, in radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct JointLimit {
    min: f64,
    max: f64,
}

impl JointLimit {
    /// Checked constructor: −π ≤ min ≤ max ≤ π (joint angles are compared wrapped to
    /// (−π, π]). `joint` (1-based) is used in the error.
    pub fn new(joint: usize, min: f64, max: f64) -> Result<Self> {
        use std::f64::consts::PI;
        if min.is_finite() && max.is_finite() && min <= max && min >= -PI && max <= PI {
            Ok(JointLimit { min, max })
        } else {
            Err(KinematicsError::InvalidLimits { joint, min, max })
        }
    }
    /// No limit: the whole circle (−π, π].
    pub const FREE: JointLimit = JointLimit {
        min: -std::f64::consts::PI,
        max: std::f64::consts::PI,
    };
    /// Lower bound, rad.
    #[must_use]
    pub fn min(&self) -> f64 {
        self.min
    }
    /// Upper bound, rad.
    #[must_use]
    pub fn max(&self) -> f64 {
        self.max
    }
    /// Whether this is the whole circle [−π, π].
    #[must_use]
    pub fn is_free(&self) -> bool {
        self.min <= -std::f64::consts::PI && self.max >= std::f64::consts::PI
    }

    /// Whether `q` (already wrapped to (−π, π]) lies in the interval.
    #[must_use]
    pub fn contains(&self, q: f64) -> bool {
        q >= self.min && q <= self.max
    }

    /// Checked constructor for any finite interval `min ≤ max`, also beyond [−π, π]
    /// (a joint with a range of ±170°, ±2π or [−3.2, 3.2] in the user's joint space, see
    /// [`crate::robot`]). `joint` (1-based) is used in the error.
    ///
    /// ```
    /// use redres::JointLimit;
    /// use std::f64::consts::PI;
    /// let l = JointLimit::new_any(2, -2.0 * PI, 2.0 * PI).unwrap();
    /// assert!(l.admits(3.0 * PI / 2.0));
    /// assert!(JointLimit::new_any(2, 1.0, -1.0).is_err());
    /// assert!(JointLimit::new_any(2, f64::NEG_INFINITY, 1.0).is_err());
    /// ```
    pub fn new_any(joint: usize, min: f64, max: f64) -> Result<Self> {
        if min.is_finite() && max.is_finite() && min <= max {
            Ok(JointLimit { min, max })
        } else {
            Err(KinematicsError::NotAnInterval { joint, min, max })
        }
    }

    /// Whether the interval lies within [−π, π] (a limit [`Self::new`] accepts).
    #[must_use]
    pub fn is_within_pi(&self) -> bool {
        use std::f64::consts::PI;
        self.min >= -PI && self.max <= PI
    }

    /// Whether some 2π-representative `q + 2πk` of `q` lies in the interval.
    ///
    /// For a limit within [−π, π] and `q` wrapped to (−π, π] this is [`Self::contains`]
    /// except at the single point q = π when min = −π (the same physical angle).
    #[must_use]
    pub fn admits(&self, q: f64) -> bool {
        representative_near(q, self.min, Some(*self)).is_some()
    }
}

/// The 2π-representative `q + 2πk` of `q` nearest `seed` that lies within `limit`
/// (`None`: a continuous joint, every representative allowed), or `None` if no
/// representative lies within the limit.
///
/// Ties (`q + 2πk` and `q + 2π(k+1)` equally far from `seed`) go to the upper one, so
/// with seed 0 and no limit an angle in (−π, π] is returned unchanged, bit for bit.
///
/// ```
/// use redres::{joints::representative_near, JointLimit};
/// use std::f64::consts::PI;
/// // Continuous joint: the representative nearest the seed.
/// let q = representative_near(-3.0, 3.0, None).unwrap();
/// assert!((q - (2.0 * PI - 3.0)).abs() < 1e-15);
/// // Limited to [0, 4]: −1 has the representative 2π − 1 ≈ 5.28, outside; −2.5 has 3.78.
/// let l = JointLimit::new_any(1, 0.0, 4.0).unwrap();
/// assert!(representative_near(-1.0, 0.0, Some(l)).is_none());
/// assert!((representative_near(-2.5, 0.0, Some(l)).unwrap() - (2.0 * PI - 2.5)).abs() < 1e-15);
/// ```
#[must_use]
pub fn representative_near(q: f64, seed: f64, limit: Option<JointLimit>) -> Option<f64> {
    // The common case, an angle already within 3 rad of its seed (an IK joint near the
    // default seed 0) and within its limits, is `q` itself: the general path below gives
    // exactly that (|seed − q| < 3 < π makes `nearest` 0, so `q` is the first candidate
    // and the others are ≥ 2π − 3 from the seed), without its divisions (7 of them per
    // IK solution, ~5 % of a Python `Arm.ik` call in a perf profile of 2026-12-25).
    // |seed − q| < 3 also means both are finite.
    if (seed - q).abs() < 3.0 && limit.is_none_or(|l| l.min() <= q && q <= l.max()) {
        return Some(q);
    }
    representative_general(q, seed, limit)
}

/// [`representative_near`] without its shortcut.
fn representative_general(q: f64, seed: f64, limit: Option<JointLimit>) -> Option<f64> {
    if !(q.is_finite() && seed.is_finite()) {
        return None;
    }
    let nearest = floor_near_zero((seed - q) / TAU + 0.5);
    let at = |k: f64| if k == 0.0 { q } else { q + TAU * k };
    let Some(l) = limit else {
        return Some(at(nearest));
    };
    let (lo, hi) = (l.min(), l.max());
    let k_lo = ((lo - q) / TAU).ceil();
    let k_hi = ((hi - q) / TAU).floor();
    let k = nearest.clamp(k_lo.min(k_hi), k_hi.max(k_lo));
    // The k from the divisions can be one off at the ends in floating point: try the
    // neighbours, nearest the seed first, and keep the first inside [lo, hi].
    let mut best: Option<f64> = None;
    for cand in [k, k - 1.0, k + 1.0] {
        let v = at(cand);
        if v >= lo && v <= hi {
            let better = match best {
                None => true,
                Some(b) => (v - seed).abs() < (b - seed).abs(),
            };
            if better {
                best = Some(v);
            }
        }
    }
    best
}

/// `x.floor()`, with the common case `0 ≤ x < 1` (an angle already nearest its seed)
/// answered by a comparison: exactly the same value (floor(x) is ±0 there, and callers
/// only compare it with 0 or add it), without the call `floor` is on a baseline x86-64
/// target.
#[inline]
fn floor_near_zero(x: f64) -> f64 {
    if (0.0..1.0).contains(&x) {
        0.0
    } else {
        x.floor()
    }
}

/// The 2π-representative of `q` nearest `prev` (no limit applied): the angle reached from
/// `prev` by a move of at most π. Ties go to the upper representative.
#[must_use]
pub fn continue_from(q: f64, prev: f64) -> f64 {
    let k = floor_near_zero((prev - q) / TAU + 0.5);
    if k == 0.0 {
        q
    } else {
        q + TAU * k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_near_zero_is_floor() {
        let mut xs = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            f64::EPSILON,
            1.0 - f64::EPSILON / 2.0,
            -f64::MIN_POSITIVE,
            f64::MIN_POSITIVE,
            1.0 + f64::EPSILON,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e300,
            -1e300,
        ];
        let mut x = -3.0;
        while x < 3.0 {
            xs.push(x);
            xs.push(f64::from_bits(x.to_bits() + 1));
            x += 0.125;
        }
        for x in xs {
            // Equal as numbers (the sign of a zero is not used by the callers).
            assert_eq!(floor_near_zero(x), x.floor(), "{x}");
        }
        assert!(floor_near_zero(f64::NAN).is_nan());
    }

    /// The shortcut of `representative_near` gives the general path's bits, or its `None`,
    /// on angles around it (within 3 rad of the seed and beyond), with and without limits
    /// (limits at the angle itself included).
    #[test]
    fn representative_shortcut_is_the_general_path() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut checked = 0;
        for i in 0..200_000 {
            let seed = if i % 3 == 0 {
                0.0
            } else {
                (next() - 0.5) * 20.0
            };
            let q = seed + (next() - 0.5) * 8.0;
            let limit = match i % 4 {
                0 => None,
                1 => JointLimit::new_any(1, q - next() * 3.0, q + next() * 3.0).ok(),
                2 => JointLimit::new_any(1, q, q + next()).ok(),
                _ => JointLimit::new_any(1, seed - 4.0, seed + 4.0).ok(),
            };
            let fast = representative_near(q, seed, limit);
            let general = representative_general(q, seed, limit);
            assert_eq!(
                fast.map(f64::to_bits),
                general.map(f64::to_bits),
                "{q} {seed} {limit:?}"
            );
            checked += usize::from((seed - q).abs() < 3.0);
        }
        assert!(checked > 100_000);
        for (q, seed) in [
            (3.0, 0.0),
            (-3.0, 0.0),
            (f64::NAN, 0.0),
            (0.0, f64::INFINITY),
        ] {
            assert_eq!(
                representative_near(q, seed, None).map(f64::to_bits),
                representative_general(q, seed, None).map(f64::to_bits)
            );
        }
    }
}
