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
mod phi;
mod recover;

pub use batch::{PhiBatch, LANES};
pub(crate) use branch::branch_from_seq;
pub use branch::{Branch, Sign};
pub use phi::{reach, FeasiblePhi, COS_TOLERANCE};
pub use recover::{recover, Recovered};

use crate::arm::Arm;
use crate::error::{check_finite, Error, Result};
use crate::fastmath::{atan2, atan2_lanes};
use crate::jacobian::{omega_planar, WristSq};
use crate::joints::{wrap_to_pi, Joints};
use crate::pose::Pose;
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;
use std::f64::consts::PI;

/// How the IK runs its independent atan2 calls side by side (the same bits either way).
trait Atan2Lanes: Copy {
    fn atan2_2(self, y: [f64; 2], x: [f64; 2]) -> [f64; 2];
    fn atan2_4(self, y: [f64; 4], x: [f64; 4]) -> [f64; 4];
}

/// Lane arrays in plain Rust ([`atan2_lanes`]), for any target.
#[derive(Clone, Copy)]
struct PlainLanes;

impl Atan2Lanes for PlainLanes {
    #[inline(always)]
    fn atan2_2(self, y: [f64; 2], x: [f64; 2]) -> [f64; 2] {
        atan2_lanes(y, x)
    }
    #[inline(always)]
    fn atan2_4(self, y: [f64; 4], x: [f64; 4]) -> [f64; 4] {
        atan2_lanes(y, x)
    }
}

#[cfg(target_arch = "x86_64")]
use avx_lanes::AvxLanes;

#[cfg(target_arch = "x86_64")]
mod avx_lanes {
    /// One AVX vector ([`crate::fastmath::atan2_x4`]; two pairs are padded with (1, 1)).
    /// A token: its field is private to this module, so the only way to get one is the
    /// unsafe [`AvxLanes::new`].
    #[derive(Clone, Copy)]
    pub(super) struct AvxLanes(());

    impl AvxLanes {
        /// # Safety
        /// The CPU must support AVX2.
        #[inline(always)]
        pub(super) unsafe fn new() -> Self {
            AvxLanes(())
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl Atan2Lanes for AvxLanes {
    #[inline(always)]
    fn atan2_2(self, y: [f64; 2], x: [f64; 2]) -> [f64; 2] {
        let [a, b, _, _] = self.atan2_4([y[0], y[1], 1.0, 1.0], [x[0], x[1], 1.0, 1.0]);
        [a, b]
    }
    #[inline(always)]
    fn atan2_4(self, y: [f64; 4], x: [f64; 4]) -> [f64; 4] {
        // SAFETY: an `AvxLanes` exists only where the CPU has AVX2 (`AvxLanes::new`).
        unsafe { crate::fastmath::atan2_x4(y, x) }
    }
}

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

/// Planar (φ-dependent, branch-independent) part of a solution, plane coordinates (h, v).
#[derive(Debug, Clone, Copy)]
struct Planar {
    a: [f64; 2],
    aw: [f64; 2],
    /// d3·cos|ψ|/|AW| and d3·sin|ψ|/|AW|: AE = along·AW ± across·rot90(AW).
    along: f64,
    across: f64,
    phi: f64,
}

/// Joints 3, 4 and the frame-4 angle for GK1 = +1 on one elbow side.
#[derive(Debug, Clone, Copy)]
struct Elbow {
    theta3: f64,
    theta4: f64,
    c234: f64,
    s234: f64,
    /// AE and EW in plane coordinates.
    ae: [f64; 2],
    ew: [f64; 2],
    /// The approach vector in frame 4 (GK1 = +1): (c5·s6, c6, s5·s6).
    a47: [f64; 3],
}

use crate::vec2::{cross as cross2, dot as dot2};

impl IkProblem {
    /// Prepare `pose` for IK on `arm`. Fails if W is on the joint-1 axis or out of reach.
    pub fn new(arm: &Arm, pose: &Pose) -> Result<Self> {
        let g = *arm.geometry();
        let p = pose.position();
        let r = (p.x * p.x + p.y * p.y).sqrt();
        if !(r > AXIS_TOLERANCE) {
            return Err(Error::OnJoint1Axis { radius: r });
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

    fn out_of_range(&self, phi: f64, note: &str) -> Error {
        Error::PhiOutOfRange {
            phi: wrap_to_pi(phi),
            feasible: format!("{}{note}", self.feasible()),
        }
    }

    #[inline(always)]
    fn planar(&self, phi: f64) -> Result<Planar> {
        let phi = check_finite("phi", phi)?;
        let (s, c) = crate::fastmath::sin_cos(phi);
        if !self.bounds.admits(c) {
            return Err(self.out_of_range(phi, ""));
        }
        // Outside (−π, π] use the angle whose sine and cosine were computed (libm reduces
        // huge arguments exactly; `φ mod 2π` in floating point would not match them).
        let phi = if phi > -PI && phi <= PI {
            phi
        } else {
            s.atan2(c)
        };
        let g = &self.geometry;
        let (d3, d4) = (g.d3(), g.d4());
        let k = self.d2_over_sw;
        let [h, v] = self.sw;
        let a = [k * (c * h - s * v), k * (s * h + c * v)];
        let aw = [h - a[0], v - a[1]];
        let m2 = aw[0] * aw[0] + aw[1] * aw[1];
        if !(m2 > 0.0) {
            // Only possible when d3 = d4 and A = W: the elbow is then anywhere on a circle.
            return Err(self.out_of_range(phi, " (A coincides with W here)"));
        }
        // Triangle A-E-W without |AW| itself: with m = |AW| and K = (d3² + m² − d4²)/2,
        // d3·cos ψ / m = K/m² and d3·sin ψ / m = √(d3²m² − K²)/m², so
        // AE = (K·AW ± √(d3²m² − K²)·rot90(AW))/m² — one division and one square root, side
        // by side, instead of a chain of two roots and a division.
        let mut k_tri = 0.5 * (d3 * d3 + m2 - d4 * d4);
        let mut disc = d3 * d3 * m2 - k_tri * k_tri;
        if disc < 0.0 {
            // At a bound of the feasible set (within COS_TOLERANCE): E on the line AW.
            k_tri = k_tri.signum() * d3 * m2.sqrt();
            disc = 0.0;
        }
        let inv_m2 = 1.0 / m2;
        Ok(Planar {
            a,
            aw,
            phi,
            along: k_tri * inv_m2,
            across: disc.sqrt() * inv_m2,
        })
    }

    /// θ3, θ4 and c234, s234 for GK1 = +1 with E on `side` (= GK1·GK2) of AW.
    ///
    /// For GK1 = −1 and the same physical elbow: θ3 → −θ3, θ4 → −θ4 − π, and frame 4 has
    /// x₄ → −x₄, z₄ → −z₄ (see [`Self::assemble`]).
    #[inline(always)]
    fn elbow<L: Atan2Lanes>(&self, pl: &Planar, side: Sign, lanes: L) -> Elbow {
        let s = side.as_f64() * pl.across;
        let c = pl.along;
        let ae = [c * pl.aw[0] - s * pl.aw[1], s * pl.aw[0] + c * pl.aw[1]];
        let ew = [pl.aw[0] - ae[0], pl.aw[1] - ae[1]];
        // |EW| = d4 by construction: normalise by one Newton step of 1/√q around q = 1
        // (error ≈ (3/8)(q − 1)², q − 1 ~ 1e-16) instead of a square root and a division,
        // which sit on the critical path.
        let q = (ew[0] * ew[0] + ew[1] * ew[1]) * self.inv_d4 * self.inv_d4;
        let inv_ew = self.inv_d4 * (1.5 - 0.5 * q);
        // θ3: angle from SA to AE about z₂ = k (counter-clockwise in (h, v)); θ4: angle from
        // AE to x₄ = rot90(EW)/|EW| about z₄ = k. Side by side (independent).
        let [theta3, theta4] = lanes.atan2_2(
            [cross2(pl.a, ae), dot2(ae, ew)],
            [dot2(pl.a, ae), -cross2(ae, ew)],
        );
        // EW = d4·(s234·u − c234·z₀) for GK1 = +1.
        let (c234, s234) = (-ew[1] * inv_ew, ew[0] * inv_ew);
        let a = &self.cols[2];
        Elbow {
            theta3,
            theta4,
            c234,
            s234,
            ae,
            ew,
            a47: [c234 * a.u + s234 * a.z, c234 * a.z - s234 * a.u, a.k],
        }
    }

    /// Wrist joints θ5, θ6, θ7 for GK1 = +1 (frame 4 from `el`) and GK3 = +1.
    ///
    /// For GK1 = −1 (same physical elbow) R⁴₇ → diag(−1, 1, −1)·R⁴₇, i.e. θ5 → θ5 + π.
    #[inline(always)]
    fn wrist<L: Atan2Lanes>(&self, el: &Elbow, lanes: L) -> ([f64; 3], bool) {
        let (c, s) = (el.c234, el.s234);
        // R⁴₇ entries: x₄ = c·u + s·z₀, y₄ = c·z₀ − s·u, z₄ = k.
        let x4 = |col: &SplitColumn| c * col.u + s * col.z;
        let y4 = |col: &SplitColumn| c * col.z - s * col.u;
        let [n, o, _] = &self.cols;
        let [ax, ay, az] = el.a47;
        let s6_sq = ax * ax + az * az;
        let n47 = [x4(n), y4(n), n.k];
        if s6_sq <= WRIST_ALIGNED_TOL * WRIST_ALIGNED_TOL {
            let t7 = self.theta7_ref;
            let (t5, t6) = if ay > 0.0 {
                // θ6 = 0: n₄₇ = (cos(θ5 − θ7), 0, sin(θ5 − θ7)).
                (atan2(n47[2], n47[0]) + t7, 0.0)
            } else {
                // θ6 = π: n₄₇ = (−cos(θ5 + θ7), 0, −sin(θ5 + θ7)).
                (atan2(-n47[2], -n47[0]) - t7, PI)
            };
            return ([wrap_to_pi(t5), t6, wrap_to_pi(t7)], true);
        }
        let o47 = [x4(o), y4(o), o.k];
        // (a_x, a_y, a_z) is a unit vector: s6² + c6² = 1 up to round-off; one Newton step.
        let inv_n6 = 1.5 - 0.5 * (s6_sq + ay * ay);
        let c6 = ay * inv_n6;
        // (R⁴₆)ᵀ·R⁴₇ = RotX(π/2)·RotZ(θ7) = [[c7, −s7, 0], [0, 0, −1], [s7, c7, 0]];
        // m0, m2: first and third columns of R⁴₆, both multiplied by s6 (c5·s6 = a_x,
        // s5·s6 = a_z): atan2 does not see the common factor, and no square root or
        // division is left on the path to θ7.
        let m0 = [ax * c6, -s6_sq * inv_n6, az * c6];
        let m2 = [az, 0.0, -ax];
        let dot3 = |p: [f64; 3], q: [f64; 3]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
        let s7 = dot3(m2, n47) - dot3(m0, o47);
        let c7 = dot3(m0, n47) + dot3(m2, o47);
        // θ6, θ5 (a₄₇ = (c5·s6, c6, s5·s6) with s6 > 0 for GK3 = +1) and θ7 side by side.
        let [t6, t5, t7, _] = lanes.atan2_4([s6_sq.sqrt(), az, s7, 1.0], [ay, ax, c7, 1.0]);
        ([t5, t6, t7], false)
    }

    /// Put the joints together for (GK1, elbow, wrist), mapping the GK1 = +1 quantities.
    #[inline(always)]
    fn assemble(&self, pl: &Planar, gk1: Sign, el: &Elbow, w: ([f64; 3], bool)) -> IkSolution {
        let ([t5, t6, t7], aligned) = w;
        let q = match gk1 {
            Sign::Pos => [
                self.theta1[0],
                wrap_to_pi(pl.phi + self.phi_sm),
                el.theta3,
                el.theta4,
                t5,
                t6,
                t7,
            ],
            Sign::Neg => [
                self.theta1[1],
                wrap_to_pi(PI - self.phi_sm - pl.phi),
                -el.theta3,
                wrap_to_pi(-el.theta4 - PI),
                if aligned { t5 } else { wrap_to_pi(t5 + PI) },
                t6,
                t7,
            ],
        };
        IkSolution {
            joints: Joints::new_unchecked(q),
            wrist_aligned: aligned,
        }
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
        // SAFETY (the token): the caller guarantees AVX2.
        self.solve_on(phi, branch, unsafe { AvxLanes::new() })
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
        // SAFETY (the token): the caller guarantees AVX2.
        self.solve_with_manipulability_on(phi, branch, unsafe { AvxLanes::new() })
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

    /// Wrist and assembly for one (GK1, GK3) on a computed elbow. GK3 = −1 is derived from
    /// GK3 = +1 by (θ5 + π, −θ6, θ7 + π), so `solve` and `solve_all` agree to the bit.
    #[inline(always)]
    fn finish<L: Atan2Lanes>(
        &self,
        pl: &Planar,
        el: &Elbow,
        gk1: Sign,
        gk3: Sign,
        lanes: L,
    ) -> IkSolution {
        let w = self.wrist(el, lanes);
        let ([t5, t6, t7], aligned) = w;
        if aligned && gk1 == Sign::Neg {
            return self.aligned_neg(pl, el, lanes);
        }
        let wr = if aligned || gk3 == Sign::Pos {
            w
        } else {
            ([wrap_to_pi(t5 + PI), -t6, wrap_to_pi(t7 + PI)], false)
        };
        self.assemble(pl, gk1, el, wr)
    }

    /// Aligned wrist for GK1 = −1: frame 4 has x₄, z₄ negated, so n₄₇ → (−n_x, n_y, −n_z).
    #[inline(always)]
    fn aligned_neg<L: Atan2Lanes>(&self, pl: &Planar, el: &Elbow, lanes: L) -> IkSolution {
        let ([t5, t6, t7], _) = self.wrist(el, lanes);
        // θ6 = 0: θ5 − θ7 = atan2(n_z, n_x) shifts by π; θ6 = π: θ5 + θ7 shifts by π.
        let t5 = wrap_to_pi(t5 + PI);
        let mut sol = self.assemble(pl, Sign::Neg, el, ([t5, t6, t7], true));
        sol.wrist_aligned = true;
        sol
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
        // SAFETY (the token): the caller guarantees AVX2.
        self.solve_all_on(phi, unsafe { AvxLanes::new() })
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
mod tests {
    use super::*;
    use crate::fk::fk;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn same(a: &IkSolution, b: &IkSolution) -> bool {
        let (qa, qb) = (a.joints.to_array(), b.joints.to_array());
        a.wrist_aligned == b.wrist_aligned && (0..7).all(|j| qa[j].to_bits() == qb[j].to_bits())
    }

    /// The AVX copies of `solve`, `solve_all` and `solve_with_manipulability` against the
    /// plain ones (which the other tests see only on a CPU without AVX2), to the bit:
    /// random poses and φ (some infeasible), the aligned wrist, φ outside (−π, π].
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx_copies_of_the_scalar_solvers_are_the_plain_ones_to_the_bit() {
        assert!(
            crate::isa::Isa::Avx2.available(),
            "this test needs a CPU with AVX2 (the AVX copies are what it checks)"
        );
        let arm = Arm::paper();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut cases: Vec<(IkProblem, f64)> = Vec::new();
        while cases.len() < 20_000 {
            let q: [f64; 7] = std::array::from_fn(|_| rng.gen_range(-PI..PI));
            let Ok(prob) = IkProblem::new(&arm, &fk(&arm, &Joints::try_new(q).unwrap())) else {
                continue;
            };
            cases.push((prob, rng.gen_range(-4.0..4.0)));
        }
        let q = Joints::try_new([0.3, 0.4, 0.5, 0.6, 0.7, 0.0, 0.2]).unwrap();
        let aligned = recover(&arm, &q).unwrap();
        let prob = IkProblem::new(&arm, &fk(&arm, &q)).unwrap();
        for phi in [aligned.phi, -aligned.phi, 7.0, 0.0, PI, -PI] {
            cases.push((prob, phi));
        }
        let (mut solved, mut failed, mut wrist_aligned) = (0, 0, 0);
        for (prob, phi) in &cases {
            // SAFETY: AVX2 checked above.
            let all_avx = unsafe { prob.solve_all_avx2(*phi) };
            match (all_avx, prob.solve_all_on(*phi, PlainLanes)) {
                (Ok(a), Ok(b)) => assert!(a.iter().zip(&b).all(|(x, y)| same(x, y)), "φ = {phi}"),
                (Err(_), Err(_)) => {}
                (a, b) => panic!("φ = {phi}: {a:?} vs {b:?}"),
            }
            for branch in Branch::ALL {
                // SAFETY: as above.
                let (a, b) = (
                    unsafe { prob.solve_avx2(*phi, branch) },
                    prob.solve_on(*phi, branch, PlainLanes),
                );
                match (a, b) {
                    (Ok(a), Ok(b)) => {
                        assert!(same(&a, &b), "solve, φ = {phi}, {branch}");
                        solved += 1;
                        wrist_aligned += usize::from(a.wrist_aligned);
                    }
                    (Err(_), Err(_)) => failed += 1,
                    (a, b) => panic!("φ = {phi}, {branch}: {a:?} vs {b:?}"),
                }
                // SAFETY: as above.
                let a = unsafe { prob.solve_with_manipulability_avx2(*phi, branch) };
                let b = prob.solve_with_manipulability_on(*phi, branch, PlainLanes);
                match (a, b) {
                    (Ok((a, wa)), Ok((b, wb))) => {
                        assert!(same(&a, &b) && wa.to_bits() == wb.to_bits(), "ω, φ = {phi}");
                    }
                    (Err(_), Err(_)) => {}
                    (a, b) => panic!("φ = {phi}, {branch}: {a:?} vs {b:?}"),
                }
            }
        }
        assert!(
            solved > 50_000 && failed > 5_000 && wrist_aligned > 0,
            "{solved} {failed} {wrist_aligned}"
        );
    }
}
