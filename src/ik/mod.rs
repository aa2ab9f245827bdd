//! Closed-form inverse kinematics over the redundancy angle φ (paper §2.3; docs/CONVENTIONS.md,
//! "Redundancy angle φ" and "Branches").
//!
//! For a pose (R, W), a redundancy angle φ and a branch (GK1, GK2, GK3) the five steps are:
//!
//! 1. θ1 = atan2(p_y, p_x) + (1 − GK1)·π/2 (plane P through the joint-1 axis and W);
//! 2. A = S + d2·Rot(k, φ)·SW/|SW| with k = (p_y, −p_x, 0)/r, the same point for every
//!    branch; θ2 = GK1·φ + φ_SM;
//! 3. the triangle A-E-W: ψ = GK2·arccos((d3² + |AW|² − d4²)/(2·d3·|AW|)),
//!    AE = d3·Rot(z₂, ψ)·AW/|AW| with z₂ = GK1·k; θ3 from SA to AE about z₃;
//! 4. θ4 from AE to the direction of x₄ (EW = d4·(s234·x₁ − c234·z₀));
//! 5. R⁴₇ = R⁰₄ᵀ·R with a = (c5·s6, c6, s5·s6): θ6 = GK3·atan2(√(a_x² + a_z²), a_y),
//!    θ5 = atan2(GK3·a_z, GK3·a_x), and θ7 from the remaining rotation
//!    (R⁴₆)ᵀ·R⁴₇ = RotX(π/2)·RotZ(θ7).
//!
//! Steps 2-4 are done in the coordinates (h, v) of plane P, h along u = (p_x, p_y, 0)/r and
//! v along z₀, where a rotation about k is a plain counter-clockwise rotation. Everything is
//! computed for GK1 = +1 and mapped to GK1 = −1 by the mirror symmetry of the plane
//! (θ2 → π − θ2 ... see `assemble`), so a solution costs five atan2 and one sin/cos.
//!
//! Step 5 does not use the paper's θ7 = atan2(o_y/s6, −n_y/s6): computing θ7 from the
//! rotation left after θ5 and θ6 cancels the error of θ5, so the pose is matched to
//! round-off even where s6 is small. When s6 ≤ [`WRIST_ALIGNED_TOL`] (axes 5 and 7
//! aligned) only θ5 ∓ θ7 is fixed: θ6 is set to 0 or π, θ7 to the reference angle
//! (default 0) and the solution is flagged [`IkSolution::wrist_aligned`].

mod batch;
mod branch;
mod lanes;
mod phi;
mod recover;
mod steps;

pub use batch::{PhiBatch, LANES};
pub(crate) use branch::branch_from_seq;
pub use branch::{Branch, Sign};
pub use phi::{reach, FeasiblePhi, COS_TOLERANCE};
pub use recover::{recover, Recovered};

use crate::arm::Arm;
use crate::error::kinematics::{check_finite, KinematicsError, Result};
use crate::jacobian::{omega_planar, WristSq};
use crate::joints::{wrap_to_pi, Joints};
use crate::pose::Pose;
#[cfg(target_arch = "x86_64")]
use lanes::AvxLanes;
use lanes::{Atan2Lanes, PlainLanes};
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;
use std::f64::consts::PI;

/// Below this horizontal distance (mm) of W from the joint-1 axis, θ1 is undefined.
pub const AXIS_TOLERANCE: f64 = 1e-9;

/// Below this value of |s6| the wrist counts as aligned (θ6 snapped to 0 or π).
pub const WRIST_ALIGNED_TOL: f64 = 1e-10;

/// One IK solution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct IkSolution {
    /// θ1..θ7, each wrapped to (−π, π].
    pub joints: Joints,
    /// True when axes 5 and 7 were aligned (s6 ≈ 0): θ7 was set to the reference and only
    /// θ5 ∓ θ7 is determined by the pose.
    pub wrist_aligned: bool,
}

/// One column of R (n, o or a) split along the frame of plane P for GK1 = +1:
/// its components along u = (p_x, p_y, 0)/r, along z₀, and along z₂ = k.
#[derive(Debug, Clone, Copy)]
struct SplitColumn {
    u: f64,
    z: f64,
    k: f64,
}

/// A pose prepared for repeated IK (branch- and φ-independent work done once).
///
/// ```
/// use redres::{Arm, Pose, Branch, fk, ik::IkProblem};
/// let arm = Arm::paper();
/// let pose = Pose::from_xyz_rpy([30.0, 0.0, 10.0, 0.2, 0.3, 0.5]).unwrap();
/// let prob = IkProblem::new(&arm, &pose).unwrap();
/// for sol in prob.solve_all(0.5).unwrap() {
///     let back = fk::fk(&arm, &sol.joints);
///     assert!(back.position_error(&pose) < 1e-9);
///     assert!(back.rotation_error(&pose) < 1e-9);
/// }
/// ```
#[derive(Debug, Clone, Copy)]
pub struct IkProblem {
    geometry: crate::Geometry,
    /// Unit horizontal direction of W, (p_x, p_y)/r.
    u: [f64; 2],
    /// θ1 for GK1 = +1 and −1.
    theta1: [f64; 2],
    /// φ_SM for GK1 = +1 (for −1 it is π − this).
    phi_sm: f64,
    /// SW in plane coordinates (h, v) and its length.
    sw: [f64; 2],
    sw_len: f64,
    /// d2 / |SW|.
    d2_over_sw: f64,
    /// 1 / d4.
    inv_d4: f64,
    bounds: phi::CosBounds,
    /// n, o, a split along (u, z₀, k).
    cols: [SplitColumn; 3],
    theta7_ref: f64,
}

impl IkProblem {
    /// Prepare `pose` for IK on `arm`. Fails if W is on the joint-1 axis or out of reach.
    pub fn new(arm: &Arm, pose: &Pose) -> Result<Self> {
        let g = *arm.geometry();
        let p = pose.position();
        let r = (p.x * p.x + p.y * p.y).sqrt();
        if !(r > AXIS_TOLERANCE) {
            return Err(KinematicsError::OnJoint1Axis { radius: r });
        }
        let sw = [r, p.z - g.d1()];
        let sw_len = (sw[0] * sw[0] + sw[1] * sw[1]).sqrt();
        let bounds = phi::CosBounds::new(&g, sw_len)?;
        let u = [p.x / r, p.y / r];
        let azimuth = p.y.atan2(p.x);
        let m: &Matrix3<f64> = pose.rotation();
        let split = |j: usize| SplitColumn {
            u: u[0] * m[(0, j)] + u[1] * m[(1, j)],
            z: m[(2, j)],
            k: u[1] * m[(0, j)] - u[0] * m[(1, j)],
        };
        Ok(IkProblem {
            geometry: g,
            u,
            theta1: [azimuth, wrap_to_pi(azimuth + PI)],
            phi_sm: sw[1].atan2(sw[0]),
            sw,
            sw_len,
            d2_over_sw: g.d2() / sw_len,
            inv_d4: 1.0 / g.d4(),
            bounds,
            cols: [split(0), split(1), split(2)],
            theta7_ref: 0.0,
        })
    }

    /// Use `theta7` (rad, finite) as θ7 in the aligned-wrist case instead of 0.
    pub fn with_theta7_reference(mut self, theta7: f64) -> Result<Self> {
        self.theta7_ref = check_finite("theta7 reference", theta7)?;
        Ok(self)
    }

    /// The feasible φ set of this pose.
    #[must_use]
    pub fn feasible(&self) -> FeasiblePhi {
        self.bounds.to_feasible()
    }

    /// φ_SM: the signed angle from x₁ to SW about the actual z₂ = GK1·k, so that
    /// θ2 = GK1·φ + φ_SM (π − φ_SM(+1) for GK1 = −1).
    #[must_use]
    pub fn phi_sm(&self, gk1: Sign) -> f64 {
        match gk1 {
            Sign::Pos => self.phi_sm,
            Sign::Neg => wrap_to_pi(PI - self.phi_sm),
        }
    }

    /// |SW|, mm.
    #[must_use]
    pub fn sw_len(&self) -> f64 {
        self.sw_len
    }

    /// Point A for this φ (the same for all 8 branches), base frame.
    pub fn point_a(&self, phi: f64) -> Result<Vector3<f64>> {
        let pl = self.planar(phi)?;
        Ok(Vector3::new(
            pl.a[0] * self.u[0],
            pl.a[0] * self.u[1],
            pl.a[1] + self.geometry.d1(),
        ))
    }

    /// The joints for one branch at redundancy angle `phi` (rad).
    pub fn solve(&self, phi: f64, branch: Branch) -> Result<IkSolution> {
        // AVX2, not AVX-512: the AVX-512 copy of this scalar code measured slower.
        #[cfg(target_arch = "x86_64")]
        if crate::isa::Isa::Avx2.available() {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { self.solve_avx2(phi, branch) };
        }
        self.solve_on(phi, branch, PlainLanes)
    }

    /// [`Self::solve`] compiled with AVX2 enabled, its independent atan2 calls in one
    /// vector ([`crate::fastmath::atan2_x4`]): the same IEEE operations (no FMA: Rust never
    /// contracts a·b + c), so the same bits, in three-operand VEX code.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn solve_avx2(&self, phi: f64, branch: Branch) -> Result<IkSolution> {
        // SAFETY: the caller guarantees AVX2 (this function's contract), all a token needs.
        let lanes = unsafe { AvxLanes::new() };
        self.solve_on(phi, branch, lanes)
    }

    #[inline(always)]
    fn solve_on<L: Atan2Lanes>(&self, phi: f64, branch: Branch, lanes: L) -> Result<IkSolution> {
        let pl = self.planar(phi)?;
        let el = self.elbow(&pl, branch.elbow_side(), lanes);
        Ok(self.finish(&pl, &el, branch.gk1, branch.gk3, lanes))
    }

    /// One branch's joints and the manipulability ω there (mm³), from the closed form of
    /// [`crate::jacobian::manipulability_closed_form`] on quantities the IK has already
    /// computed — no Jacobian. This is the resolver's candidate evaluation.
    pub fn solve_with_manipulability(&self, phi: f64, branch: Branch) -> Result<(IkSolution, f64)> {
        #[cfg(target_arch = "x86_64")]
        if crate::isa::Isa::Avx2.available() {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { self.solve_with_manipulability_avx2(phi, branch) };
        }
        self.solve_with_manipulability_on(phi, branch, PlainLanes)
    }

    /// [`Self::solve_with_manipulability`] compiled with AVX2 (as [`Self::solve_avx2`]).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn solve_with_manipulability_avx2(
        &self,
        phi: f64,
        branch: Branch,
    ) -> Result<(IkSolution, f64)> {
        // SAFETY: the caller guarantees AVX2 (this function's contract), all a token needs.
        let lanes = unsafe { AvxLanes::new() };
        self.solve_with_manipulability_on(phi, branch, lanes)
    }

    #[inline(always)]
    fn solve_with_manipulability_on<L: Atan2Lanes>(
        &self,
        phi: f64,
        branch: Branch,
        lanes: L,
    ) -> Result<(IkSolution, f64)> {
        let pl = self.planar(phi)?;
        let el = self.elbow(&pl, branch.elbow_side(), lanes);
        let sol = self.finish(&pl, &el, branch.gk1, branch.gk3, lanes);
        let (s5, c5) = sol.joints.as_vector()[4].sin_cos();
        let w = if sol.wrist_aligned {
            // s6 = 0: ω² = r²·T²·2·s5².
            let w = WristSq {
                s5: s5 * s5,
                c5: c5 * c5,
                s6: 0.0,
                c6: 1.0,
            };
            omega_planar(self.sw[0], pl.a, el.ae, el.ew, w)
        } else {
            let [ax, ay, az] = el.a47;
            let s6_sq = ax * ax + az * az;
            let n6 = s6_sq + ay * ay;
            let w = WristSq {
                s5: az * az / s6_sq,
                c5: ax * ax / s6_sq,
                s6: s6_sq / n6,
                c6: ay * ay / n6,
            };
            omega_planar(self.sw[0], pl.a, el.ae, el.ew, w)
        };
        Ok((sol, w))
    }

    /// The joints of all 8 branches at `phi`, in the order of [`Branch::ALL`].
    /// Shares the φ- and elbow-dependent work between branches: two elbows, two wrist
    /// solutions, and the rest by the symmetries GK3 → −GK3 (θ5 + π, −θ6, θ7 + π) and
    /// (GK1, GK2) → (−GK1, −GK2).
    pub fn solve_all(&self, phi: f64) -> Result<[IkSolution; 8]> {
        #[cfg(target_arch = "x86_64")]
        if crate::isa::Isa::Avx2.available() {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { self.solve_all_avx2(phi) };
        }
        self.solve_all_on(phi, PlainLanes)
    }

    /// [`Self::solve_all`] compiled with AVX2 (as [`Self::solve_avx2`]).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn solve_all_avx2(&self, phi: f64) -> Result<[IkSolution; 8]> {
        // SAFETY: the caller guarantees AVX2 (this function's contract), all a token needs.
        let lanes = unsafe { AvxLanes::new() };
        self.solve_all_on(phi, lanes)
    }

    #[inline(always)]
    fn solve_all_on<L: Atan2Lanes>(&self, phi: f64, lanes: L) -> Result<[IkSolution; 8]> {
        let pl = self.planar(phi)?;
        let mut out = [IkSolution {
            joints: Joints::new_unchecked([0.0; 7]),
            wrist_aligned: false,
        }; 8];
        for side in [Sign::Pos, Sign::Neg] {
            let el = self.elbow(&pl, side, lanes);
            let w = self.wrist(&el, lanes);
            let ([t5, t6, t7], aligned) = w;
            let flipped = if aligned {
                w
            } else {
                ([wrap_to_pi(t5 + PI), -t6, wrap_to_pi(t7 + PI)], false)
            };
            for gk1 in [Sign::Pos, Sign::Neg] {
                let gk2 = gk1.times(side);
                for (gk3, wr) in [(Sign::Pos, w), (Sign::Neg, flipped)] {
                    let sol = if aligned && gk1 == Sign::Neg {
                        self.aligned_neg(&pl, &el, lanes)
                    } else {
                        self.assemble(&pl, gk1, &el, wr)
                    };
                    out[Branch::new(gk1, gk2, gk3).index()] = sol;
                }
            }
        }
        Ok(out)
    }
}

/// IK for one branch: the 7 joints that put frame {7} at `pose` with redundancy angle `phi`.
///
/// ```
/// use redres::{Arm, Pose, Branch, fk, ik};
/// let arm = Arm::paper();
/// let pose = Pose::from_xyz_rpy([30.0, 0.0, 10.0, 0.2, 0.3, 0.5]).unwrap();
/// let sol = ik::solve(&arm, &pose, 0.5, Branch::ALL[0]).unwrap();
/// let back = ik::recover(&arm, &sol.joints).unwrap();
/// assert!((back.phi - 0.5).abs() < 1e-12 && back.branch == Branch::ALL[0]);
/// ```
pub fn solve(arm: &Arm, pose: &Pose, phi: f64, branch: Branch) -> Result<IkSolution> {
    IkProblem::new(arm, pose)?.solve(phi, branch)
}

/// IK for all 8 branches at `phi`, in the order of [`Branch::ALL`].
///
/// ```
/// use redres::{fk, ik, Arm, Branch, Pose};
/// let arm = Arm::paper();
/// let pose = Pose::from_xyz_rpy([30.0, 0.0, 10.0, 0.2, 0.3, 0.5]).unwrap();
/// let all = ik::solve_all(&arm, &pose, 0.5).unwrap();
/// for (sol, b) in all.iter().zip(Branch::ALL) {
///     // Every branch reaches the pose exactly, and is recovered as itself.
///     assert!(fk::fk(&arm, &sol.joints).position_error(&pose) < 1e-9);
///     assert_eq!(ik::recover(&arm, &sol.joints).unwrap().branch, b);
/// }
/// ```
pub fn solve_all(arm: &Arm, pose: &Pose, phi: f64) -> Result<[IkSolution; 8]> {
    IkProblem::new(arm, pose)?.solve_all(phi)
}

/// The feasible φ set of a pose (depends on the position only).
pub fn feasible_phi(arm: &Arm, pose: &Pose) -> Result<FeasiblePhi> {
    Ok(IkProblem::new(arm, pose)?.feasible())
}

#[cfg(test)]
mod tests;
