//! The stages of one IK solution (steps 2-5 of the parent module's doc): the planar part
//! for φ (`planar`), the elbow (`elbow`), the wrist (`wrist`), and their assembly into the
//! joints of one branch (`assemble`, `finish`, `aligned_neg`).

use super::lanes::Atan2Lanes;
use super::{IkProblem, IkSolution, SplitColumn, WRIST_ALIGNED_TOL};
use crate::error::kinematics::Result;
use crate::error::kinematics::{check_finite, KinematicsError};
use crate::fastmath::atan2;
use crate::ik::Sign;
use crate::joints::{wrap_to_pi, Joints};
use crate::vec2::{cross as cross2, dot as dot2};
use std::f64::consts::PI;

/// Planar (φ-dependent, branch-independent) part of a solution, plane coordinates (h, v).
#[derive(Debug, Clone, Copy)]
pub(super) struct Planar {
    pub(super) a: [f64; 2],
    pub(super) aw: [f64; 2],
    /// d3·cos|ψ|/|AW| and d3·sin|ψ|/|AW|: AE = along·AW ± across·rot90(AW).
    pub(super) along: f64,
    pub(super) across: f64,
    pub(super) phi: f64,
}

/// Joints 3, 4 and the frame-4 angle for GK1 = +1 on one elbow side.
#[derive(Debug, Clone, Copy)]
pub(super) struct Elbow {
    pub(super) theta3: f64,
    pub(super) theta4: f64,
    pub(super) c234: f64,
    pub(super) s234: f64,
    /// AE and EW in plane coordinates.
    pub(super) ae: [f64; 2],
    pub(super) ew: [f64; 2],
    /// The approach vector in frame 4 (GK1 = +1): (c5·s6, c6, s5·s6).
    pub(super) a47: [f64; 3],
}

impl IkProblem {
    pub(super) fn out_of_range(&self, phi: f64, note: &str) -> KinematicsError {
        KinematicsError::PhiOutOfRange {
            phi: wrap_to_pi(phi),
            feasible: format!("{}{note}", self.feasible()),
        }
    }

    #[inline(always)]
    pub(super) fn planar(&self, phi: f64) -> Result<Planar> {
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
    pub(super) fn elbow<L: Atan2Lanes>(&self, pl: &Planar, side: Sign, lanes: L) -> Elbow {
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
    pub(super) fn wrist<L: Atan2Lanes>(&self, el: &Elbow, lanes: L) -> ([f64; 3], bool) {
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
    pub(super) fn assemble(
        &self,
        pl: &Planar,
        gk1: Sign,
        el: &Elbow,
        w: ([f64; 3], bool),
    ) -> IkSolution {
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

    /// Wrist and assembly for one (GK1, GK3) on a computed elbow. GK3 = −1 is derived from
    /// GK3 = +1 by (θ5 + π, −θ6, θ7 + π), so `solve` and `solve_all` agree to the bit.
    #[inline(always)]
    pub(super) fn finish<L: Atan2Lanes>(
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
    pub(super) fn aligned_neg<L: Atan2Lanes>(
        &self,
        pl: &Planar,
        el: &Elbow,
        lanes: L,
    ) -> IkSolution {
        let ([t5, t6, t7], _) = self.wrist(el, lanes);
        // θ6 = 0: θ5 − θ7 = atan2(n_z, n_x) shifts by π; θ6 = π: θ5 + θ7 shifts by π.
        let t5 = wrap_to_pi(t5 + PI);
        let mut sol = self.assemble(pl, Sign::Neg, el, ([t5, t6, t7], true));
        sol.wrist_aligned = true;
        sol
    }
}
