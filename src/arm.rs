//! The immutable arm model: link lengths d1..d4 and optional joint limits
//! ([`JointLimit`], defined in [`crate::joints`]).

use crate::error::kinematics::{KinematicsError, Result};
pub use crate::joints::JointLimit;
use serde::{Deserialize, Serialize};

/// Link lengths of the arm, in millimetres (docs/CONVENTIONS.md, "Units and frames"):
/// d1 = |OS|, d2 = |SA|, d3 = |AE|, d4 = |EW|.
///
/// Construct with [`Geometry::new`], which checks that each length is finite and > 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Geometry {
    d: [f64; 4],
}

impl Geometry {
    /// The paper's simulation geometry: d1 = 10, d2 = 20, d3 = 30, d4 = 20 mm.
    pub const PAPER: Geometry = Geometry {
        d: [10.0, 20.0, 30.0, 20.0],
    };

    /// Largest accepted link length, mm (1 km): beyond it squares of lengths lose the
    /// precision the closed forms need.
    pub const MAX_LENGTH: f64 = 1e6;

    /// Checked constructor: each length finite, strictly positive and ≤ [`Self::MAX_LENGTH`].
    ///
    /// ```
    /// use redres::Geometry;
    /// assert!(Geometry::new(10.0, 20.0, 30.0, 20.0).is_ok());
    /// assert!(Geometry::new(10.0, -1.0, 30.0, 20.0).is_err());
    /// assert!(Geometry::new(10.0, 20.0, f64::NAN, 20.0).is_err());
    /// ```
    pub fn new(d1: f64, d2: f64, d3: f64, d4: f64) -> Result<Self> {
        let d = [d1, d2, d3, d4];
        for (i, &v) in d.iter().enumerate() {
            if !(v.is_finite() && v > 0.0 && v <= Self::MAX_LENGTH) {
                return Err(KinematicsError::InvalidGeometry {
                    index: i + 1,
                    value: v,
                });
            }
        }
        Ok(Geometry { d })
    }

    /// From a slice of exactly four lengths.
    pub fn from_slice(d: &[f64]) -> Result<Self> {
        match d {
            [d1, d2, d3, d4] => Self::new(*d1, *d2, *d3, *d4),
            _ => Err(KinematicsError::WrongCount {
                what: "geometry",
                expected: "4 (d1,d2,d3,d4)",
                got: d.len(),
            }),
        }
    }

    /// d1 = |OS|, base to shoulder.
    #[must_use]
    pub fn d1(&self) -> f64 {
        self.d[0]
    }
    /// d2 = |SA|, shoulder to A.
    #[must_use]
    pub fn d2(&self) -> f64 {
        self.d[1]
    }
    /// d3 = |AE|, A to elbow.
    #[must_use]
    pub fn d3(&self) -> f64 {
        self.d[2]
    }
    /// d4 = |EW|, elbow to wrist centre.
    #[must_use]
    pub fn d4(&self) -> f64 {
        self.d[3]
    }
    /// All four as an array `[d1, d2, d3, d4]`.
    #[must_use]
    pub fn as_array(&self) -> [f64; 4] {
        self.d
    }
}

impl Default for Geometry {
    fn default() -> Self {
        Self::PAPER
    }
}

impl<'de> Deserialize<'de> for Geometry {
    fn deserialize<D: serde::Deserializer<'de>>(de: D) -> std::result::Result<Self, D::Error> {
        let d = <[f64; 4]>::deserialize(de)?;
        Geometry::new(d[0], d[1], d[2], d[3]).map_err(serde::de::Error::custom)
    }
}

/// The arm: geometry plus joint limits (all free by default).
///
/// Immutable and `Send + Sync`; every algorithm is a pure function of `&Arm`.
///
/// ```
/// use redres::{Arm, Geometry, JointLimit, Joints};
/// let arm = Arm::new(Geometry::new(10.0, 20.0, 30.0, 20.0).unwrap());
/// assert_eq!(arm, Arm::paper());
/// let mut limits = [JointLimit::FREE; 7];
/// limits[1] = JointLimit::new(2, -1.0, 1.0).unwrap(); // θ2 ∈ [−1, 1] rad
/// let limited = arm.clone().with_limits(limits);
/// let q = Joints::try_new([0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
/// assert!(arm.within_limits(&q) && !limited.within_limits(&q));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Arm {
    geometry: Geometry,
    limits: [JointLimit; 7],
}

impl Arm {
    /// The arm with the paper's geometry and no joint limits.
    #[must_use]
    pub fn paper() -> Self {
        Self::new(Geometry::PAPER)
    }

    /// An arm with the given geometry and no joint limits.
    #[must_use]
    pub fn new(geometry: Geometry) -> Self {
        Arm {
            geometry,
            limits: [JointLimit::FREE; 7],
        }
    }

    /// The same arm with joint limits.
    #[must_use]
    pub fn with_limits(mut self, limits: [JointLimit; 7]) -> Self {
        self.limits = limits;
        self
    }

    /// Link lengths.
    #[must_use]
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// Joint limits θ1..θ7.
    #[must_use]
    pub fn limits(&self) -> &[JointLimit; 7] {
        &self.limits
    }

    /// Whether no joint is limited.
    #[must_use]
    pub fn is_unlimited(&self) -> bool {
        self.limits.iter().all(JointLimit::is_free)
    }

    /// Whether every joint of `q` is within its limit.
    #[must_use]
    pub fn within_limits(&self, q: &crate::Joints) -> bool {
        self.first_limit_violation(q).is_none()
    }

    /// The 0-based index of the first joint outside its limit, if any.
    ///
    /// A limit within [−π, π] is checked on the angle as given ([`JointLimit::contains`], as
    /// always); a wider one (from [`JointLimit::new_any`]) on the angle's 2π-representatives
    /// ([`JointLimit::admits`]), since redres's joint angles are wrapped to (−π, π].
    #[must_use]
    pub fn first_limit_violation(&self, q: &crate::Joints) -> Option<usize> {
        (0..7).find(|&j| {
            let l = &self.limits[j];
            if l.is_within_pi() {
                !l.contains(q.as_vector()[j])
            } else {
                !l.admits(q.as_vector()[j])
            }
        })
    }
}

impl Default for Arm {
    fn default() -> Self {
        Self::paper()
    }
}
