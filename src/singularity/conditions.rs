//! The four joint-space singularity conditions (paper Table 2; docs/CONVENTIONS.md,
//! "Singular conditions") and
//! [`classify`], which measures how far a configuration is from each.

use crate::arm::Arm;
use crate::joints::Joints;
use serde::{Serialize, Serializer};
use std::fmt;

/// Default tolerance of [`classify`] on the (dimensionless) residuals: 1e-4.
///
/// Data rounded to 4 digits leave residuals of this order: the paper's Type I
/// configuration at φ1 (X_e1 with its 4-digit approach vector) has max(|s6|, |s3|) =
/// 9.1e-6 and σ_min = 6.4e-6, λ = 0.90, and is meant to be singular. A residual of 1e-4
/// keeps σ_min(J) ≲ 1e-4 for the paper's geometry.
pub const CLASSIFY_TOLERANCE: f64 = 1e-4;

/// Type I (wrist, s6 = 0; avoidable by φ) or Type II (position; joints 1-4).
///
/// Serialises as `"I"` or `"II"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SingularityType {
    /// Conditions 1 and 2: axes 5 and 7 aligned (s6 = 0). Always avoidable by φ.
    I,
    /// Conditions 3 and 4: the position part (joints 1-4) loses rank.
    II,
}

impl SingularityType {
    /// `"I"` or `"II"`.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            SingularityType::I => "I",
            SingularityType::II => "II",
        }
    }
}

impl fmt::Display for SingularityType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for SingularityType {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

/// One of the four singularity conditions of Table 2 (signs restored: docs/CONVENTIONS.md,
/// "Singular conditions").
///
/// Serialises as its number 1-4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SingularityKind {
    /// Condition 1: s6 = 0 and s3 = 0. Wrist axes 5 and 7 aligned and S-A-E straight
    /// (θ3 = 0 or π). Type I, avoidable by φ.
    WristAlignedArmStraight = 1,
    /// Condition 2: s6 = 0 and s5 = 0. Wrist axes 5 and 7 aligned and axis 6 parallel to
    /// the axes 2-3-4 (normal to plane P). Type I, avoidable by φ.
    WristAlignedAxis6Normal = 2,
    /// Condition 3: d2·c2 + d3·c23 + d4·s234 = 0. The horizontal reach of W is zero: W on the
    /// joint-1 axis. Type II, unavoidable (fixed by the position alone).
    WristOnJoint1Axis = 3,
    /// Condition 4: c4 = 0 and s3 = 0 (⇔ c4 = 0 and c34 = 0). S, A, E, W collinear.
    /// Type II; avoidable by φ except on the workspace boundary |SW| = d2 + d3 + d4.
    ArmCollinear = 4,
}

impl SingularityKind {
    /// The four conditions in order.
    pub const ALL: [SingularityKind; 4] = [
        SingularityKind::WristAlignedArmStraight,
        SingularityKind::WristAlignedAxis6Normal,
        SingularityKind::WristOnJoint1Axis,
        SingularityKind::ArmCollinear,
    ];

    /// The condition number 1-4 of Table 2.
    #[must_use]
    pub fn number(self) -> u8 {
        self as u8
    }

    /// From the condition number 1-4.
    ///
    /// ```
    /// use redres::singularity::SingularityKind;
    /// for k in SingularityKind::ALL {
    ///     assert_eq!(SingularityKind::from_number(k.number()), Some(k));
    /// }
    /// assert_eq!(SingularityKind::from_number(5), None);
    /// ```
    #[must_use]
    pub fn from_number(n: u8) -> Option<Self> {
        match n {
            1 => Some(SingularityKind::WristAlignedArmStraight),
            2 => Some(SingularityKind::WristAlignedAxis6Normal),
            3 => Some(SingularityKind::WristOnJoint1Axis),
            4 => Some(SingularityKind::ArmCollinear),
            _ => None,
        }
    }

    /// Type I (conditions 1, 2) or Type II (conditions 3, 4).
    #[must_use]
    pub fn singularity_type(self) -> SingularityType {
        match self {
            SingularityKind::WristAlignedArmStraight | SingularityKind::WristAlignedAxis6Normal => {
                SingularityType::I
            }
            SingularityKind::WristOnJoint1Axis | SingularityKind::ArmCollinear => {
                SingularityType::II
            }
        }
    }

    /// Whether a change of φ alone can leave the condition for a fixed pose. False only for
    /// condition 3; condition 4 is avoidable except on the reach boundary, which
    /// [`super::SingularPhi::avoidable`] reports per pose.
    #[must_use]
    pub fn avoidable_by_phi(self) -> bool {
        !matches!(self, SingularityKind::WristOnJoint1Axis)
    }

    /// The joint-space equations, as text.
    #[must_use]
    pub fn equation(self) -> &'static str {
        match self {
            SingularityKind::WristAlignedArmStraight => "s6 = 0 and s3 = 0",
            SingularityKind::WristAlignedAxis6Normal => "s6 = 0 and s5 = 0",
            SingularityKind::WristOnJoint1Axis => "d2·c2 + d3·c23 + d4·s234 = 0",
            SingularityKind::ArmCollinear => "c4 = 0 and s3 = 0",
        }
    }
}

impl fmt::Display for SingularityKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "condition {} ({})", self.number(), self.equation())
    }
}

impl Serialize for SingularityKind {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(self.number())
    }
}

/// A set of singularity conditions; serialises as the increasing list of their numbers
/// (`[1, 3]`).
///
/// ```
/// use redres::singularity::{ConditionSet, SingularityKind};
/// let set: ConditionSet = [SingularityKind::ArmCollinear, SingularityKind::WristAlignedArmStraight]
///     .into_iter()
///     .collect();
/// assert!(set.contains(SingularityKind::ArmCollinear));
/// assert_eq!(set.numbers(), [1, 4]);
/// assert_eq!(serde_json::to_string(&set).unwrap(), "[1,4]");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct ConditionSet(u8);

impl ConditionSet {
    /// The empty set.
    pub const EMPTY: ConditionSet = ConditionSet(0);

    fn bit(kind: SingularityKind) -> u8 {
        1 << (kind.number() - 1)
    }

    /// Add `kind`.
    pub fn insert(&mut self, kind: SingularityKind) {
        self.0 |= Self::bit(kind);
    }

    /// Whether `kind` is in the set.
    #[must_use]
    pub fn contains(self, kind: SingularityKind) -> bool {
        self.0 & Self::bit(kind) != 0
    }

    /// Whether the set is empty.
    #[must_use]
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The number of conditions in the set.
    #[must_use]
    pub fn len(self) -> usize {
        self.0.count_ones() as usize
    }

    /// The conditions, in increasing order.
    pub fn iter(self) -> impl Iterator<Item = SingularityKind> {
        SingularityKind::ALL
            .into_iter()
            .filter(move |k| self.contains(*k))
    }

    /// The condition numbers (1-4), in increasing order.
    #[must_use]
    pub fn numbers(self) -> Vec<u8> {
        self.iter().map(SingularityKind::number).collect()
    }
}

impl FromIterator<SingularityKind> for ConditionSet {
    fn from_iter<I: IntoIterator<Item = SingularityKind>>(iter: I) -> Self {
        let mut s = ConditionSet::EMPTY;
        for k in iter {
            s.insert(k);
        }
        s
    }
}

impl Serialize for ConditionSet {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.iter())
    }
}

/// How far a configuration is from each condition: see [`classify`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Classification {
    /// Residuals of conditions 1-4 (index 0 is condition 1), each dimensionless, ≥ 0 and
    /// 0 exactly on the condition:
    /// 1. max(|s6|, |s3|);
    /// 2. max(|s6|, |s5|);
    /// 3. |d2·c2 + d3·c23 + d4·s234| / (d2 + d3 + d4), the horizontal reach of W as a
    ///    fraction of the largest reach;
    /// 4. max(|c4|, |s3|).
    pub residuals: [f64; 4],
    /// Signed horizontal reach of W, d2·c2 + d3·c23 + d4·s234, in mm (= ±√(p_x² + p_y²)).
    pub horizontal_reach: f64,
    /// The tolerance the residuals were compared with.
    pub tolerance: f64,
    /// The conditions whose residual is ≤ `tolerance` (serialised as their numbers).
    pub conditions: ConditionSet,
}

impl Classification {
    /// The residual of one condition.
    #[must_use]
    pub fn residual(&self, kind: SingularityKind) -> f64 {
        self.residuals[usize::from(kind.number() - 1)]
    }

    /// Whether `kind` holds within the tolerance.
    #[must_use]
    pub fn holds(&self, kind: SingularityKind) -> bool {
        self.residual(kind) <= self.tolerance
    }

    /// The numbers (1-4) of the conditions that hold, increasing (what `redres fk --json`
    /// reports as `conditions`).
    #[must_use]
    pub fn condition_numbers(&self) -> Vec<u8> {
        self.conditions.numbers()
    }

    /// The conditions that hold, in increasing order.
    #[must_use]
    pub fn kinds(&self) -> Vec<SingularityKind> {
        self.conditions.iter().collect()
    }

    /// Whether any condition holds.
    #[must_use]
    pub fn is_singular(&self) -> bool {
        !self.conditions.is_empty()
    }

    /// The nearest condition and its residual (the margin of the configuration).
    #[must_use]
    pub fn nearest(&self) -> (SingularityKind, f64) {
        let mut best = (SingularityKind::WristAlignedArmStraight, self.residuals[0]);
        for (k, &r) in SingularityKind::ALL.iter().zip(self.residuals.iter()) {
            if r < best.1 {
                best = (*k, r);
            }
        }
        best
    }
}

/// [`classify_with_tolerance`] with [`CLASSIFY_TOLERANCE`].
///
/// ```
/// use redres::{Arm, Joints, singularity::{classify, SingularityKind}};
/// let arm = Arm::paper();
/// // θ3 = 0 and θ6 = 0: condition 1.
/// let q = Joints::try_new([0.1, 0.2, 0.0, 0.4, 0.5, 0.0, 0.7]).unwrap();
/// let c = classify(&arm, &q);
/// assert!(c.holds(SingularityKind::WristAlignedArmStraight));
/// assert_eq!(c.condition_numbers(), &[1]);
/// ```
#[must_use]
pub fn classify(arm: &Arm, q: &Joints) -> Classification {
    classify_with_tolerance(arm, q, CLASSIFY_TOLERANCE)
}

/// The residual of each condition at `q` (see [`Classification::residuals`]) and which
/// hold within `tolerance` (a NaN tolerance counts as 0). Uses only the joint angles and
/// the geometry; never panics and never returns NaN.
///
/// A caller that wants a safety margin passes a larger tolerance, e.g. 0.05.
#[must_use]
pub fn classify_with_tolerance(arm: &Arm, q: &Joints, tolerance: f64) -> Classification {
    let tolerance = if tolerance.is_nan() { 0.0 } else { tolerance };
    let g = arm.geometry();
    let (d2, d3, d4) = (g.d2(), g.d3(), g.d4());
    // Wrapped first: sums of huge (finite) angles would overflow to ∞ and give NaN.
    let t = q.wrapped().to_array();
    let s3 = t[2].sin();
    let c4 = t[3].cos();
    let s5 = t[4].sin();
    let s6 = t[5].sin();
    let c2 = t[1].cos();
    let c23 = (t[1] + t[2]).cos();
    let s234 = (t[1] + t[2] + t[3]).sin();
    // Scale by the largest link so that the sum cannot overflow for huge geometries.
    let scale = d2.max(d3).max(d4);
    let reach_scaled = (d2 / scale) * c2 + (d3 / scale) * c23 + (d4 / scale) * s234;
    let max_scaled = d2 / scale + d3 / scale + d4 / scale;
    let residuals = [
        s6.abs().max(s3.abs()),
        s6.abs().max(s5.abs()),
        reach_scaled.abs() / max_scaled,
        c4.abs().max(s3.abs()),
    ];
    let conditions = SingularityKind::ALL
        .iter()
        .zip(residuals.iter())
        .filter(|(_, &r)| r <= tolerance)
        .map(|(k, _)| *k)
        .collect();
    Classification {
        residuals,
        horizontal_reach: reach_scaled * scale,
        tolerance,
        conditions,
    }
}
