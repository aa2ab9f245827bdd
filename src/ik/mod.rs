//! Closed-form inverse kinematics over the redundancy angle φ (paper §2.3, SPEC.md §4).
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
//! v along z₀, where a rotation about k is a plain counter-clockwise rotation.
//!
//! Step 5 does not use the paper's θ7 = atan2(o_y/s6, −n_y/s6): computing θ7 from the
//! rotation left after θ5 and θ6 cancels the error of θ5, so the pose is matched to
//! round-off even where s6 is small. When s6 ≤ [`WRIST_ALIGNED_TOL`] (axes 5 and 7
//! aligned) only θ5 ∓ θ7 is fixed: θ6 is set to 0 or π, θ7 to the reference angle
//! (default 0) and the solution is flagged [`IkSolution::wrist_aligned`] (SPEC.md §4).

mod branch;
mod phi;
mod recover;

pub use branch::{Branch, Sign};
pub use phi::{reach, FeasiblePhi, PHI_TOLERANCE};
pub use recover::{recover, Recovered};

use crate::arm::Arm;
use crate::error::{check_finite, Error, Result};
use crate::joints::{wrap_to_pi, Joints};
use crate::pose::Pose;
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
    rotation: Matrix3<f64>,
    /// Unit horizontal direction of W, (p_x, p_y)/r.
    u: [f64; 2],
    /// atan2(p_y, p_x).
    azimuth: f64,
    /// SW in plane coordinates (h, v).
    sw: [f64; 2],
    sw_len: f64,
    feasible: FeasiblePhi,
    theta7_ref: f64,
}

/// Planar (φ-dependent, branch-independent) part of a solution.
#[derive(Debug, Clone, Copy)]
struct Planar {
    a: [f64; 2],
    aw: [f64; 2],
    aw_len: f64,
    /// cos and sin of |ψ|.
    cos_psi: f64,
    sin_psi: f64,
}

impl IkProblem {
    /// Prepare `pose` for IK on `arm`. Fails if W is on the joint-1 axis or out of reach.
    pub fn new(arm: &Arm, pose: &Pose) -> Result<Self> {
        let g = *arm.geometry();
        let p = pose.position();
        let r = p.x.hypot(p.y);
        if !(r > AXIS_TOLERANCE) {
            return Err(Error::OnJoint1Axis { radius: r });
        }
        let sw = [r, p.z - g.d1()];
        let sw_len = sw[0].hypot(sw[1]);
        let feasible = FeasiblePhi::for_distance(&g, sw_len)?;
        Ok(IkProblem {
            geometry: g,
            rotation: *pose.rotation(),
            u: [p.x / r, p.y / r],
            azimuth: p.y.atan2(p.x),
            sw,
            sw_len,
            feasible,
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
    pub fn feasible(&self) -> &FeasiblePhi {
        &self.feasible
    }

    /// |SW|, mm.
    #[must_use]
    pub fn sw_len(&self) -> f64 {
        self.sw_len
    }

    /// Point A for this φ (the same for all 8 branches), base frame.
    pub fn point_a(&self, phi: f64) -> Result<Vector3<f64>> {
        let pl = self.planar(phi)?;
        Ok(self.to_base(pl.a) + Vector3::new(0.0, 0.0, self.geometry.d1()))
    }

    fn to_base(&self, hv: [f64; 2]) -> Vector3<f64> {
        Vector3::new(hv[0] * self.u[0], hv[0] * self.u[1], hv[1])
    }

    fn planar(&self, phi: f64) -> Result<Planar> {
        let phi = check_finite("phi", phi)?;
        if !self.feasible.contains(phi) {
            return Err(Error::PhiOutOfRange {
                phi: wrap_to_pi(phi),
                feasible: self.feasible.to_string(),
            });
        }
        let g = &self.geometry;
        let (d2, d3, d4) = (g.d2(), g.d3(), g.d4());
        let (s, c) = phi.sin_cos();
        let k = d2 / self.sw_len;
        let [h, v] = self.sw;
        let a = [k * (c * h - s * v), k * (s * h + c * v)];
        let aw = [h - a[0], v - a[1]];
        let aw_len = aw[0].hypot(aw[1]);
        if !(aw_len > 0.0) {
            // Only possible when d3 = d4 and A = W: the elbow is then anywhere on a circle.
            return Err(Error::PhiOutOfRange {
                phi: wrap_to_pi(phi),
                feasible: format!("{} (A coincides with W here)", self.feasible),
            });
        }
        let cos_psi =
            ((d3 * d3 + aw_len * aw_len - d4 * d4) / (2.0 * d3 * aw_len)).clamp(-1.0, 1.0);
        let sin_psi = (1.0 - cos_psi * cos_psi).max(0.0).sqrt();
        Ok(Planar {
            a,
            aw,
            aw_len,
            cos_psi,
            sin_psi,
        })
    }

    /// Elbow-side part: given σ = GK1·GK2, the vectors AE and EW in plane coordinates.
    fn elbow(&self, pl: &Planar, side: Sign) -> ([f64; 2], [f64; 2]) {
        let d3 = self.geometry.d3();
        let s = side.as_f64() * pl.sin_psi;
        let c = pl.cos_psi;
        let e = [pl.aw[0] / pl.aw_len, pl.aw[1] / pl.aw_len];
        let ae = [d3 * (c * e[0] - s * e[1]), d3 * (s * e[0] + c * e[1])];
        let ew = [pl.aw[0] - ae[0], pl.aw[1] - ae[1]];
        (ae, ew)
    }

    /// Joints 1-4 for GK1, and frame-4 axes, from the planar vectors.
    fn arm_joints(
        &self,
        pl: &Planar,
        ae: [f64; 2],
        ew: [f64; 2],
        gk1: Sign,
    ) -> ([f64; 4], [Vector3<f64>; 3]) {
        let g1 = gk1.as_f64();
        let theta1 = wrap_to_pi(self.azimuth + if g1 > 0.0 { 0.0 } else { PI });
        let t2 = pl.a[1].atan2(g1 * pl.a[0]);
        let t23 = ae[1].atan2(g1 * ae[0]);
        let t234 = (g1 * ew[0]).atan2(-ew[1]);
        let ew_len = ew[0].hypot(ew[1]);
        let (s234, c234) = (g1 * ew[0] / ew_len, -ew[1] / ew_len);
        let x1 = Vector3::new(g1 * self.u[0], g1 * self.u[1], 0.0);
        let z0 = Vector3::z();
        let x4 = x1 * c234 + z0 * s234;
        let y4 = z0 * c234 - x1 * s234;
        let z4 = Vector3::new(x1.y, -x1.x, 0.0);
        (
            [theta1, t2, wrap_to_pi(t23 - t2), wrap_to_pi(t234 - t23)],
            [x4, y4, z4],
        )
    }

    /// Wrist joints 5-7 from frame-4 axes.
    fn wrist(&self, axes4: &[Vector3<f64>; 3], gk3: Sign) -> ([f64; 3], bool) {
        let r = &self.rotation;
        let col = |j: usize| Vector3::new(r[(0, j)], r[(1, j)], r[(2, j)]);
        let (n, o, a) = (col(0), col(1), col(2));
        let [x4, y4, z4] = axes4;
        // R⁴₇ columns.
        let n47 = Vector3::new(x4.dot(&n), y4.dot(&n), z4.dot(&n));
        let o47 = Vector3::new(x4.dot(&o), y4.dot(&o), z4.dot(&o));
        let (ax, ay, az) = (x4.dot(&a), y4.dot(&a), z4.dot(&a));
        let s6_abs = ax.hypot(az);
        if s6_abs <= WRIST_ALIGNED_TOL {
            let t7 = self.theta7_ref;
            let (t5, t6) = if ay > 0.0 {
                // θ6 = 0: n47 = (cos(θ5 − θ7), 0, sin(θ5 − θ7)).
                (n47.z.atan2(n47.x) + t7, 0.0)
            } else {
                // θ6 = π: n47 = (−cos(θ5 + θ7), 0, −sin(θ5 + θ7)).
                ((-n47.z).atan2(-n47.x) - t7, PI)
            };
            return ([wrap_to_pi(t5), t6, wrap_to_pi(t7)], true);
        }
        let g3 = gk3.as_f64();
        let t6 = g3 * s6_abs.atan2(ay);
        let t5 = (g3 * az).atan2(g3 * ax);
        let (s5, c5) = t5.sin_cos();
        let (s6, c6) = t6.sin_cos();
        // Rot(θ7) part: (R⁴₆)ᵀ R⁴₇ = RotX(π/2)·RotZ(θ7) = [[c7, −s7, 0], [0, 0, −1], [s7, c7, 0]].
        let m0 = Vector3::new(c5 * c6, -s6, s5 * c6); // first column of R⁴₆
        let m2 = Vector3::new(s5, 0.0, -c5); // third column of R⁴₆
        let s7 = m2.dot(&n47) - m0.dot(&o47);
        let c7 = m0.dot(&n47) + m2.dot(&o47);
        let t7 = s7.atan2(c7);
        ([wrap_to_pi(t5), wrap_to_pi(t6), t7], false)
    }

    /// The joints for one branch at redundancy angle `phi` (rad).
    pub fn solve(&self, phi: f64, branch: Branch) -> Result<IkSolution> {
        let pl = self.planar(phi)?;
        let (ae, ew) = self.elbow(&pl, branch.elbow_side());
        let (q4, axes) = self.arm_joints(&pl, ae, ew, branch.gk1);
        let (w, aligned) = self.wrist(&axes, branch.gk3);
        Ok(IkSolution {
            joints: Joints::new_unchecked([q4[0], q4[1], q4[2], q4[3], w[0], w[1], w[2]]),
            wrist_aligned: aligned,
        })
    }

    /// The joints of all 8 branches at `phi`, in the order of [`Branch::ALL`].
    /// Shares the φ- and elbow-dependent work between branches.
    pub fn solve_all(&self, phi: f64) -> Result<[IkSolution; 8]> {
        let pl = self.planar(phi)?;
        let elbows = [self.elbow(&pl, Sign::Pos), self.elbow(&pl, Sign::Neg)];
        let mut out = [IkSolution {
            joints: Joints::new_unchecked([0.0; 7]),
            wrist_aligned: false,
        }; 8];
        for (gk1, gk2) in [
            (Sign::Pos, Sign::Pos),
            (Sign::Pos, Sign::Neg),
            (Sign::Neg, Sign::Pos),
            (Sign::Neg, Sign::Neg),
        ] {
            let side = gk1.times(gk2);
            let (ae, ew) = elbows[usize::from(side == Sign::Neg)];
            let (q4, axes) = self.arm_joints(&pl, ae, ew, gk1);
            for gk3 in [Sign::Pos, Sign::Neg] {
                let (w, aligned) = self.wrist(&axes, gk3);
                out[Branch::new(gk1, gk2, gk3).index()] = IkSolution {
                    joints: Joints::new_unchecked([q4[0], q4[1], q4[2], q4[3], w[0], w[1], w[2]]),
                    wrist_aligned: aligned,
                };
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
pub fn solve_all(arm: &Arm, pose: &Pose, phi: f64) -> Result<[IkSolution; 8]> {
    IkProblem::new(arm, pose)?.solve_all(phi)
}

/// The feasible φ set of a pose (depends on the position only).
pub fn feasible_phi(arm: &Arm, pose: &Pose) -> Result<FeasiblePhi> {
    Ok(*IkProblem::new(arm, pose)?.feasible())
}
