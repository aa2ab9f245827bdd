//! Singularity analysis (the paper's §3-4, corrected: docs/CONVENTIONS.md,
//! "Singular conditions" and "Errata of the paper").
//!
//! - [`classify`]: how far a joint configuration is from each of the four conditions;
//! - [`predict`]: for a pose, the redundancy angles φ at which the arm is singular, per
//!   branch, and the conditions that hold for every φ;
//! - [`SingularSet::distance`]: the cheap "how far is this φ from a singular one" the
//!   resolver calls for every candidate;
//! - [`numeric_singular_phis`]: the σ_min(J) sweep that backs every prediction (tests);
//! - [`paper_type1_pose`], [`paper_type2_pose`]: the poses of the paper's Case 2.
//!
//! # Joint-space conditions (Table 2, signs restored)
//!
//! | # | joint space | meaning | type |
//! |---|---|---|---|
//! | 1 | s6 = 0, s3 = 0 | axes 5 ∥ 7, S-A-E straight | I, avoidable |
//! | 2 | s6 = 0, s5 = 0 | axes 5 ∥ 7, axis 6 normal to plane P | I, avoidable |
//! | 3 | d2·c2 + d3·c23 + d4·s234 = 0 | W on the joint-1 axis | II, unavoidable |
//! | 4 | c4 = 0, s3 = 0 | S, A, E, W collinear | II, avoidable except on the outer boundary |
//!
//! Derivation (equivalent to the paper's block elimination of Eq. 19-34, done with the
//! geometric Jacobian of [`crate::jacobian`]). W moves only with joints 1-4: joint 1 moves it
//! normal to plane P at speed r = d2·c2 + d3·c23 + d4·s234 (the horizontal reach, Eq. 43),
//! joints 2-4 (axes ∥ k, normal to P) move it inside P with velocities k × (W − S),
//! k × (W − A), k × (W − E), which span P unless S, A, E, W are collinear. EW ∥ AE ⇔ c4 = 0
//! (AE ∝ (c23, s23), EW ∝ (s234, −c234) in (x₁, z₀)), S-A-E straight ⇔ s3 = 0.
//!
//! - s6 ≠ 0: the wrist axes z5, z6, z7 span all angular velocities, so J is singular iff
//!   the 3×4 position block is: r = 0 (condition 3) or S, A, E, W collinear (condition 4).
//! - s6 = 0: z7 = ±z5 and the wrist spans only z5, z6. Eliminating them leaves a 4×4 block
//!   (angular velocity along m = z5 × z6, and the three linear ones) whose determinant is
//!   ±r·(k·m)·d2·d3·s3 with k·m = ±s5 (in frame 4, z5 = (0, −1, 0), z6 = (s5, 0, −c5)):
//!   singular iff r = 0 (3), s3 = 0 (1) or s5 = 0 (2). This is det S₂₁ = d2·d3·s3·s5·(d2·c2 + d3·c23 + d4·s234) of
//!   the paper's Eq. 27.
//!
//! So the four conditions are complete; the tests check it by minimising σ_min from random
//! starts. [`classify`] reports a residual per condition (see [`Classification::residuals`]):
//! max(|s6|, |s3|), max(|s6|, |s5|), |r|/(d2 + d3 + d4), max(|c4|, |s3|); each is
//! dimensionless, and a condition holds when its residual is ≤ the tolerance
//! ([`CLASSIFY_TOLERANCE`] = 1e-4 by default, or the caller's margin).
//!
//! # Prediction in pose space (the paper's §4, corrected)
//!
//! Work in plane P with coordinates (h, v): h along u = (p_x, p_y, 0)/r, v along z₀, origin
//! S. A rotation about k = (p_y, −p_x, 0)/r is counter-clockwise there, so φ is the plain
//! angle from SW to SA, and the elbow side GK1·GK2 is the sign of AW × AE (docs/CONVENTIONS.md, "Branches").
//!
//! **Type I (conditions 1, 2).** The identity s5·s6 = GK1·(a·k) (docs/CONVENTIONS.md, "Branches") gives:
//! s6 = 0 is possible only when a·k = 0, i.e. p_x·a_y − p_y·a_x = 0 (Eq. 36; tolerance
//! [`PredictTolerance::plane`] on |a·k|). Then s5 = 0 wherever s6 ≠ 0, so the self-motion
//! passes through condition 2 at **every** φ where EW ∥ ±a (not only at the paper's φ1/φ2,
//! and the paper's claim that condition 2 cannot be predicted is wrong). With |EW| = d4 that
//! puts the elbow at
//!
//! E± = W ∓ d4·a,
//!
//! and A on circle(S, d2) ∩ circle(E±, d3): with D = |SE±| and
//! cos α = (d2² + D² − d3²)/(2·d2·D), A is at angle ∠SE± ± α, so φ = ∠SE± ± α − ∠SW: up to
//! two φ per E±, four per pose. Each φ is singular on the 4 branches whose E side
//! sign(AW × AE±) it has (all 8 if E± is on the line AW).
//!
//! The circles are tangent when D = d2 + d3 (θ3 = 0) or D = |d2 − d3| (θ3 = π): condition 1
//! (and 2) holds at the double root, which is the paper's
//! φ1 = arccos(((d2+d3)² + |SW|² − d4²)/(2(d2+d3)|SW|)) (Eq. 38) or, for θ3 = π with d3 > d2,
//! π − φ2 with φ2 = arccos(((d2−d3)² + |SW|² − d4²)/(2|d2−d3||SW|)) (Eq. 40; the text's ±φ2
//! is wrong for this geometry) — only one sign of which is singular, the one whose EW ∥ ±a.
//! A double root is invisible to a sign-change search and ill-conditioned under rounded
//! data, so a circle gap max(D − (d2 + d3), |d2 − d3| − D) within
//! [`PredictTolerance::length`] (1e-3 mm) is treated as tangency: one entry (condition 1) at
//! the tangent direction, its [`SingularPhi::gap`] reporting how near (the paper's 4-digit
//! Type I pose misses by 5.7e-5 mm), and, when the circles do cross,
//! [`SingularPhi::half_width`] = α giving the two exact roots φ ± α.
//!
//! **Type II, condition 3** depends on the position only: r ≤ [`PredictTolerance::length`]
//! is the pose condition 3 (unavoidable; the IK is undefined there).
//!
//! **Type II, condition 4**: S, A, E, W collinear needs A on the line SW, φ = 0 (A towards
//! W) or φ = π, and |SW| = d2 + σ3·d3 + σ4·d4 (φ = 0) or −d2 + σ3·d3 + σ4·d4 (φ = π) for
//! signs σ3, σ4. So for each c = d2 ± d3 ± d4: |SW| = c > 0 is singular at φ = 0 and
//! |SW| = −c > 0 at φ = π (Eq. 45 with signs restored; for the default geometry
//! d2 + d3 + d4 = 70, d2 + d3 − d4 = 30, d2 − d3 + d4 = 10 at φ = 0 and
//! −(d2 − d3 − d4) = 30 at φ = π, so X_e2 with |SW| = 30 is singular at both 0 and π).
//! The triangle A-E-W is then degenerate (ψ = 0 or π), so both elbow sides coincide: all
//! 8 branches. At the reach limits (|SW| = d2 + d3 + d4, or the inner limit when it is > 0)
//! the feasible set is that single φ: boundary, unavoidable, and a pose condition.
//!
//! GK3 never matters (the wrist flip negates z6 only), and (GK1, GK2) → (−GK1, −GK2) is the
//! same physical arm, so every set of branches is a union of elbow sides.
//!
//! All of this is checked against σ_min(J) sweeps in `tests/singularity.rs`.

// `!(x > y)` is used on purpose below: it is true for NaN, which must take the safe branch.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod cases;
mod conditions;
mod numeric;
mod predict;

pub use cases::{
    paper_type1_pose, paper_type2_pose, PAPER_TYPE1_APPROACH, PAPER_TYPE1_ORIENTATION,
    PAPER_TYPE1_POSITION, PAPER_X_E2,
};
pub use conditions::{
    classify, classify_with_tolerance, Classification, ConditionSet, SingularityKind,
    SingularityType, CLASSIFY_TOLERANCE,
};
pub use numeric::{
    numeric_singular_phis, phi_grid, sample, sweep, Criterion, PhiGrid, PhiSample, SweepOptions,
};
pub use predict::{predict, predict_with, BranchSet, PredictTolerance, SingularPhi, SingularSet};
