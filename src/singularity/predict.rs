//! Singularities in pose/φ space: for a pose, the redundancy angles φ at which the arm is
//! singular, per branch, from closed forms (the paper's §4, corrected: docs/CONVENTIONS.md,
//! "Singular conditions").
//! The derivations are in the [module docs](super).

use super::conditions::{SingularityKind, SingularityType};
use crate::arm::Arm;
use crate::error::kinematics::{KinematicsError, Result};
use crate::ik::{reach, Branch, FeasiblePhi, Sign, AXIS_TOLERANCE};
use crate::joints::wrap_to_pi;
use crate::pose::Pose;
use serde::ser::{SerializeSeq, SerializeStruct};
use serde::{Serialize, Serializer};
use std::f64::consts::PI;

/// Tolerances of [`predict_with`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PredictTolerance {
    /// Largest |a·k| = |p_x·a_y − p_y·a_x| / r (dimensionless; = |s5·s6| on every φ) for
    /// which the approach vector counts as lying in plane P, so that s6 = 0 is reachable.
    pub plane: f64,
    /// Largest length mismatch, in mm, accepted as equality: the circle gap at tangency
    /// (θ3 = 0 or π), | |SW| − |d2 ± d3 ± d4| | for condition 4, and the horizontal
    /// distance of W from the joint-1 axis for condition 3.
    pub length: f64,
}

impl Default for PredictTolerance {
    /// `plane = 1e-6`, `length = 1e-3` mm. The length tolerance covers the paper's Type I
    /// pose, whose 4-digit approach vector misses tangency by 5.7e-5 mm.
    fn default() -> Self {
        PredictTolerance {
            plane: 1e-6,
            length: 1e-3,
        }
    }
}

/// A bit set of the 8 branches (bit i = [`Branch::ALL`]`[i]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct BranchSet(u8);

impl BranchSet {
    /// All 8 branches.
    pub const ALL: BranchSet = BranchSet(0xff);
    /// No branch.
    pub const EMPTY: BranchSet = BranchSet(0);

    /// The set of one branch.
    #[must_use]
    pub fn of(branch: Branch) -> BranchSet {
        BranchSet(1 << branch.index())
    }

    /// The 4 branches whose elbow side GK1·GK2 is `side` (GK3 free).
    #[must_use]
    pub fn elbow_side(side: Sign) -> BranchSet {
        let mut bits = 0u8;
        for b in Branch::ALL {
            if b.elbow_side() == side {
                bits |= 1 << b.index();
            }
        }
        BranchSet(bits)
    }

    /// Whether `b` is in the set.
    #[must_use]
    pub fn contains(self, b: Branch) -> bool {
        self.0 & (1 << b.index()) != 0
    }

    /// The union.
    #[must_use]
    pub fn union(self, other: BranchSet) -> BranchSet {
        BranchSet(self.0 | other.0)
    }

    /// The branches in the order of [`Branch::ALL`].
    pub fn iter(self) -> impl Iterator<Item = Branch> {
        Branch::ALL.into_iter().filter(move |b| self.contains(*b))
    }

    /// Number of branches in the set.
    #[must_use]
    pub fn len(self) -> usize {
        self.0.count_ones() as usize
    }

    /// Whether the set is empty.
    #[must_use]
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
}

impl Serialize for BranchSet {
    /// As a list of `[g1, g2, g3]`.
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.len()))?;
        for b in self.iter() {
            seq.serialize_element(&b.to_ints())?;
        }
        seq.end()
    }
}

/// One predicted singular redundancy angle.
///
/// Serialises as `{ "phi": φ, "condition": 1-4, "type": "I"|"II", "branches": [[g1,g2,g3], …] }`
/// (the JSON of `redres singular`); the diagnostic fields are not serialised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularPhi {
    /// The redundancy angle, rad, in (−π, π].
    pub phi: f64,
    /// The condition that holds there. At a tangency (θ3 = 0 or π with s6 = 0) both 1 and 2
    /// hold; it is reported as condition 1.
    pub condition: SingularityKind,
    /// The branches that are singular at `phi` (GK3 never matters; for conditions 1 and 2
    /// the 4 of one elbow side GK1·GK2, for condition 4 all 8).
    pub branches: BranchSet,
    /// Signed mismatch in mm of the defining length equation: for condition 1 the circle
    /// gap |SE±| − (d2 + d3) or |d2 − d3| − |SE±| (> 0: the circles miss, the singularity is
    /// only approached); for condition 4, |SW| − |d2 ± d3 ± d4|; 0 for condition 2.
    pub gap: f64,
    /// Half-width (rad) of the singular neighbourhood: when near-tangent circles do cross
    /// (gap < 0), the exact singular φ are `phi ± half_width` and everything between is
    /// within the tolerance; 0 otherwise.
    pub half_width: f64,
    /// False when the singularity cannot be left by φ: on the reach boundary
    /// (|SW| = d2 + d3 + d4, or the inner limit of reach when it is > 0) the feasible set is
    /// this one φ.
    pub avoidable: bool,
    /// True on the workspace boundary (condition 4 at the reach limits), false inside.
    pub boundary: bool,
}

impl SingularPhi {
    /// Type I or II.
    #[must_use]
    pub fn singularity_type(&self) -> SingularityType {
        self.condition.singularity_type()
    }

    /// Whether `branch` is singular at this φ.
    #[must_use]
    pub fn applies_to(&self, branch: Branch) -> bool {
        self.branches.contains(branch)
    }

    /// Angular distance (rad, ≥ 0, modulo 2π) from `phi` to this singular neighbourhood.
    #[must_use]
    pub fn distance(&self, phi: f64) -> f64 {
        (wrap_to_pi(phi - self.phi).abs() - self.half_width).max(0.0)
    }
}

impl Serialize for SingularPhi {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct("SingularPhi", 4)?;
        st.serialize_field("phi", &self.phi)?;
        st.serialize_field("condition", &self.condition)?;
        st.serialize_field("type", &self.singularity_type())?;
        st.serialize_field("branches", &self.branches)?;
        st.end()
    }
}

/// The singular set of one pose: see [`predict`].
///
/// Serialises as `{ "singular_phis": […], "pose_conditions": [3, …] }` (the JSON of `redres singular`).
#[derive(Debug, Clone, PartialEq)]
pub struct SingularSet {
    /// Singular redundancy angles, sorted by φ.
    pub singular_phis: Vec<SingularPhi>,
    /// Conditions that hold for every feasible φ: 3 when W is on the joint-1 axis; 4 on the
    /// reach boundary; 1 in the degenerate geometry d2 = d3 with W − S = ±d4·a (then E = S
    /// on one elbow side for every φ). [`SingularSet::distance`] is 0 everywhere then.
    pub pose_conditions: Vec<SingularityKind>,
    /// a·k, the component of the approach vector normal to plane P (`None` when W is on the
    /// joint-1 axis, where P is undefined). Type I singularities exist only when it is
    /// within [`PredictTolerance::plane`] of 0.
    pub off_plane: Option<f64>,
    /// |SW|, mm.
    pub sw_len: f64,
    /// The feasible φ set (`None` when W is on the joint-1 axis).
    pub feasible: Option<FeasiblePhi>,
    /// The tolerances used.
    pub tolerance: PredictTolerance,
}

impl Serialize for SingularSet {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct("SingularSet", 2)?;
        st.serialize_field("singular_phis", &self.singular_phis)?;
        st.serialize_field("pose_conditions", &self.pose_conditions)?;
        st.end()
    }
}

impl SingularSet {
    /// Whether a condition holds at every φ of this pose.
    #[must_use]
    pub fn is_pose_singular(&self) -> bool {
        !self.pose_conditions.is_empty()
    }

    /// The singular φ of one branch.
    pub fn for_branch(&self, branch: Branch) -> impl Iterator<Item = &SingularPhi> + '_ {
        self.singular_phis
            .iter()
            .filter(move |s| s.applies_to(branch))
    }

    /// Angular distance (rad, modulo 2π) from `phi` to the nearest singular φ of `branch`:
    /// 0 inside a singular neighbourhood or when a pose condition holds, `+∞` when the branch
    /// has no singular φ, NaN when `phi` is not finite. No allocation; O(number of
    /// singular φ) ≤ 8.
    ///
    /// ```
    /// use redres::{Arm, Branch, singularity::{predict, paper_type2_pose}};
    /// let set = predict(&Arm::paper(), &paper_type2_pose()).unwrap();
    /// // X_e2 is singular at φ = 0 and φ = π on every branch.
    /// let d = set.distance(0.3, Branch::ALL[0]);
    /// assert!((d - 0.3).abs() < 1e-12);
    /// ```
    #[must_use]
    pub fn distance(&self, phi: f64, branch: Branch) -> f64 {
        if !phi.is_finite() {
            return f64::NAN;
        }
        if !self.pose_conditions.is_empty() {
            return 0.0;
        }
        let mut best = f64::INFINITY;
        for s in &self.singular_phis {
            if s.applies_to(branch) {
                best = best.min(s.distance(phi));
            }
        }
        best
    }

    /// The nearest singular φ of `branch` to `phi`, with its distance.
    #[must_use]
    pub fn nearest(&self, phi: f64, branch: Branch) -> Option<(&SingularPhi, f64)> {
        if !phi.is_finite() {
            return None;
        }
        let mut best: Option<(&SingularPhi, f64)> = None;
        for s in self.for_branch(branch) {
            let d = s.distance(phi);
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((s, d));
            }
        }
        best
    }
}

/// [`predict_with`] with the default [`PredictTolerance`].
///
/// ```
/// use redres::{Arm, Branch, singularity::{predict, paper_type1_pose, SingularityKind}};
/// let set = predict(&Arm::paper(), &paper_type1_pose()).unwrap();
/// // The paper's φ1 = 0.1987 (condition 1: θ3 = 0, θ6 = 0), on the E side GK1·GK2 = +1.
/// let s = set.singular_phis.iter().find(|s| s.condition == SingularityKind::WristAlignedArmStraight).unwrap();
/// assert!((s.phi - 0.1987).abs() < 1e-3);
/// assert!(s.applies_to(Branch::ALL[0]));
/// ```
pub fn predict(arm: &Arm, pose: &Pose) -> Result<SingularSet> {
    predict_with(arm, pose, &PredictTolerance::default())
}

// In plane-P coordinates (h along u = (p_x, p_y, 0)/r, v along z₀, origin S).
use crate::vec2::{cross, V2};

fn sub(a: V2, b: V2) -> V2 {
    [a[0] - b[0], a[1] - b[1]]
}

fn norm(a: V2) -> f64 {
    a[0].hypot(a[1])
}

/// The singular φ of `pose`, per branch, with the condition behind each, and the pose-level
/// conditions. Fails only when the position is out of reach
/// ([`KinematicsError::Unreachable`]); W on the joint-1 axis is the pose condition 3, not an error.
///
/// Never panics; every number in an `Ok` result is finite (candidates whose arithmetic
/// overflows are dropped).
pub fn predict_with(arm: &Arm, pose: &Pose, tol: &PredictTolerance) -> Result<SingularSet> {
    let tol = PredictTolerance {
        plane: if tol.plane.is_nan() { 0.0 } else { tol.plane },
        length: if tol.length.is_nan() { 0.0 } else { tol.length },
    };
    let g = *arm.geometry();
    let (d1, d2, d3, d4) = (g.d1(), g.d2(), g.d3(), g.d4());
    let p = pose.position();
    let r = p.x.hypot(p.y);
    let sw_len = r.hypot(p.z - d1);
    if !sw_len.is_finite() {
        let (min, max) = reach(&g);
        return Err(KinematicsError::Unreachable {
            sw: sw_len,
            min,
            max,
        });
    }
    // Reachability first (also for W on the axis).
    let feasible = FeasiblePhi::for_distance(&g, sw_len)?;
    if !(feasible.lo().is_finite() && feasible.hi().is_finite()) {
        return Err(KinematicsError::NonFiniteScalar {
            what: "feasible phi bound (the lengths overflow f64 arithmetic)",
            value: feasible.lo() + feasible.hi(),
        });
    }
    let mut pose_conditions = Vec::new();
    if r <= tol.length {
        pose_conditions.push(SingularityKind::WristOnJoint1Axis);
    }
    if !(r > AXIS_TOLERANCE) {
        return Ok(SingularSet {
            singular_phis: Vec::new(),
            pose_conditions,
            off_plane: None,
            sw_len,
            feasible: None,
            tolerance: tol,
        });
    }
    let u = [p.x / r, p.y / r];
    let sw: V2 = [r, p.z - d1];
    let theta_sw = sw[1].atan2(sw[0]);
    let a = pose.approach();
    let a_h = a.x * u[0] + a.y * u[1];
    let a_v = a.z;
    let off_plane = a.x * u[1] - a.y * u[0]; // a·k with k = (u_y, −u_x, 0)

    let mut out: Vec<SingularPhi> = Vec::new();
    let phi_of = |theta_a: f64| wrap_to_pi(theta_a - theta_sw);

    // ---- Type I: s6 = 0 needs a in P; then EW ∥ ±a, E± = W ∓ d4·a. -----------------
    if off_plane.abs() <= tol.plane {
        let n = a_h.hypot(a_v);
        if n > 0.0 {
            let ap = [a_h / n, a_v / n];
            for s in [1.0, -1.0] {
                let e: V2 = [sw[0] - s * d4 * ap[0], sw[1] - s * d4 * ap[1]];
                type_one_candidates(&g, &feasible, sw, e, &tol, &phi_of, &mut out);
                if norm(e) <= tol.length && (d2 - d3).abs() <= tol.length {
                    // d2 = d3 and E± = S: for every φ, one elbow side has E = S, so S-A-E
                    // folded (s3 = 0) with EW ∥ a (s6 = 0): condition 1 along the whole
                    // self-motion (on the side that changes with the sign of φ).
                    push_unique(
                        &mut pose_conditions,
                        SingularityKind::WristAlignedArmStraight,
                    );
                }
            }
        }
    }

    // ---- Type II, condition 4: S, A, E, W collinear at φ = 0 or π. -------------------
    type_two_candidates(&g, sw_len, &tol, &mut out, &mut pose_conditions);

    out.retain(|s| s.phi.is_finite() && s.gap.is_finite() && s.half_width.is_finite());
    out.sort_by(|x, y| x.phi.total_cmp(&y.phi).then(x.condition.cmp(&y.condition)));
    pose_conditions.sort();
    Ok(SingularSet {
        singular_phis: out,
        pose_conditions,
        off_plane: Some(off_plane),
        sw_len,
        feasible: Some(feasible),
        tolerance: tol,
    })
}

/// Condition 4 (S, A, E, W collinear) at φ = 0 or π when |SW| = |d2 ± d3 ± d4|, merged
/// per φ; on the reach boundary it is also a pose condition.
fn type_two_candidates(
    g: &crate::arm::Geometry,
    sw_len: f64,
    tol: &PredictTolerance,
    out: &mut Vec<SingularPhi>,
    pose_conditions: &mut Vec<SingularityKind>,
) {
    let (d2, d3, d4) = (g.d2(), g.d3(), g.d4());
    let (reach_min, reach_max) = reach(g);
    for (s3, s4) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        let c: f64 = d2 + s3 * d3 + s4 * d4;
        if c == 0.0 || !c.is_finite() {
            continue;
        }
        let gap = sw_len - c.abs();
        if gap.abs() > tol.length {
            continue;
        }
        let phi = if c > 0.0 { 0.0 } else { PI };
        let boundary = (sw_len - reach_max).abs() <= tol.length
            || (reach_min > 0.0 && (sw_len - reach_min).abs() <= tol.length);
        if boundary {
            push_unique(pose_conditions, SingularityKind::ArmCollinear);
        }
        if let Some(prev) = out
            .iter_mut()
            .find(|x| x.condition == SingularityKind::ArmCollinear && x.phi == phi)
        {
            if gap.abs() < prev.gap.abs() {
                prev.gap = gap;
            }
            prev.boundary |= boundary;
            prev.avoidable &= !boundary;
            continue;
        }
        out.push(SingularPhi {
            phi,
            condition: SingularityKind::ArmCollinear,
            branches: BranchSet::ALL,
            gap,
            half_width: 0.0,
            avoidable: !boundary,
            boundary,
        });
    }
}

fn push_unique(v: &mut Vec<SingularityKind>, k: SingularityKind) {
    if !v.contains(&k) {
        v.push(k);
    }
}

/// The φ at which A ∈ circle(S, d2) ∩ circle(E, d3), E being a candidate elbow point
/// (so that EW ∥ ±a): condition 1 at (near-)tangency, condition 2 at a crossing.
fn type_one_candidates(
    g: &crate::Geometry,
    feasible: &FeasiblePhi,
    w: V2,
    e: V2,
    tol: &PredictTolerance,
    phi_of: &dyn Fn(f64) -> f64,
    out: &mut Vec<SingularPhi>,
) {
    let (d2, d3) = (g.d2(), g.d3());
    let dist = norm(e);
    if !(dist > tol.length.max(0.0)) || !dist.is_finite() {
        // E at S: concentric circles (handled as a pose condition when d2 = d3).
        return;
    }
    let theta_e = e[1].atan2(e[0]);
    // > 0: the circles miss; ≤ 0: they cross; near 0: tangent (θ3 = 0 or π).
    let gap = (dist - (d2 + d3)).max((d2 - d3).abs() - dist);
    if gap > tol.length {
        return;
    }
    // cos of the angle at S between SE and SA.
    // (d2² + D² − d3²)/(2·d2·D), written without squares so that it cannot overflow.
    let cos_alpha = 0.5 * (d2 / dist + dist / d2 - (d3 / dist) * (d3 / d2));
    let alpha = cos_alpha.clamp(-1.0, 1.0).acos();
    let mut push = |theta_a: f64, condition: SingularityKind, gap: f64, half_width: f64| {
        let phi = phi_of(theta_a);
        if !phi.is_finite() || feasible.distance(phi) > 1e-9 + half_width {
            return;
        }
        let a_pt = [d2 * theta_a.cos(), d2 * theta_a.sin()];
        let aw = sub(w, a_pt);
        let ae = sub(e, a_pt);
        let c = cross(aw, ae);
        let branches = if c.abs() <= 1e-9 * norm(aw) * norm(ae) {
            BranchSet::ALL
        } else {
            BranchSet::elbow_side(Sign::of(c))
        };
        out.push(SingularPhi {
            phi,
            condition,
            branches,
            gap,
            half_width,
            avoidable: true,
            boundary: false,
        });
    };
    if gap >= -tol.length {
        // Tangency (double root): A on the line SE, on E's side (cos α ≈ +1) or opposite.
        let (centre, half) = if cos_alpha >= 0.0 {
            (theta_e, alpha)
        } else {
            (theta_e + PI, PI - alpha)
        };
        push(
            centre,
            SingularityKind::WristAlignedArmStraight,
            gap,
            if gap < 0.0 { half } else { 0.0 },
        );
    } else {
        push(
            theta_e + alpha,
            SingularityKind::WristAlignedAxis6Normal,
            0.0,
            0.0,
        );
        push(
            theta_e - alpha,
            SingularityKind::WristAlignedAxis6Normal,
            0.0,
            0.0,
        );
    }
}
