//! Joint vectors θ1..θ7 (radians), finite by construction.

use crate::error::{check_all_finite, Result};
use nalgebra::SVector;
use serde::Serialize;
use std::f64::consts::PI;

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
        let arr: [f64; 7] = q.try_into().map_err(|_| crate::Error::WrongCount {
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
