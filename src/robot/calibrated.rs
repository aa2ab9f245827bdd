//! A robot whose true chain is not its nominal arm: built by [`Robot::from_chain`], it keeps
//! both models. FK, the Jacobians, ω, IK and `recover` are those of the true chain; the
//! nominal arm (the fitted ideal arm) seeds the IK and names the branches.
//!
//! # Exact IK
//!
//! [`Robot::ik`] on such a robot solves the nominal arm in closed form at (pose, φ, branch),
//! then Newton / LM on the true chain ([`crate::chain::solve`]) on the six pose equations
//! and φ_true(q) = φ, to [`crate::chain::TOLERANCE`]. The solution's branch signature —
//! the nominal arm's [`crate::ik::recover`] of the converged joints — must be the branch
//! asked for, else [`crate::chain::ChainError::BranchChanged`]; a non-converged iteration
//! is [`crate::chain::ChainError::NotConverged`]. Nothing approximate is returned.
//!
//! # Ideal chains
//!
//! A chain whose FK equals its fitted nominal arm's to [`crate::chain::TOLERANCE`] (rad,
//! and times [`Chain::scale`] in mm) on [`IDEAL_SAMPLES`] joint vectors is ideal:
//! [`Robot::from_chain`] then returns the nominal robot alone, whose results are today's
//! closed-form results bit for bit.

use super::*;
use crate::chain::{self, fit_nominal, Chain, ChainError, Transform};
use std::sync::Arc;

/// Joint vectors of the ideal test of [`Robot::from_chain`].
pub const IDEAL_SAMPLES: usize = 64;

/// Largest TCP position (mm) and orientation (rad) differences between the chain and the
/// robot's nominal arm on `n` deterministic joint vectors (uniform in [−π, π]).
fn nominal_deviation(robot: &Robot, chain: &Chain, n: usize) -> (f64, f64) {
    let mut state = 0x0063_6861_696e_u64;
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        ((z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * std::f64::consts::PI
    };
    let (mut pos, mut rot) = (0.0f64, 0.0f64);
    for _ in 0..n {
        let q: [f64; 7] = std::array::from_fn(|_| next());
        let ours = robot.nominal_fk(&Joints::new_unchecked(q)).tcp;
        let theirs = chain.fk(&q);
        pos = pos.max(ours.position_error(&theirs));
        rot = rot.max(ours.rotation_error(&theirs));
    }
    (pos, rot)
}

impl Robot {
    /// The robot of a true chain: its nominal arm fitted ([`crate::chain::fit_nominal`]),
    /// and the chain kept unless it is ideal (module docs). Limits continuous; set them
    /// with [`Robot::with_limits`].
    pub fn from_chain(chain: Chain) -> Result<Robot, RobotError> {
        let parts = fit_nominal(&chain)?;
        let nominal = Robot::new(parts.geometry)
            .with_base(parts.base)
            .with_tool(parts.tool)
            .with_joint_offsets(parts.offsets)?
            .with_joint_directions(parts.directions);
        let (pos, rot) = nominal_deviation(&nominal, &chain, IDEAL_SAMPLES);
        if pos <= chain::TOLERANCE * chain.scale() && rot <= chain::TOLERANCE {
            return Ok(nominal);
        }
        Ok(Robot {
            chain: Some(Arc::new(chain)),
            ..nominal
        })
    }

    /// The same robot with per-joint origin corrections `[dx, dy, dz, droll, dpitch, dyaw]`
    /// (mm, rad; [`Chain::with_corrections`]) applied to its true chain (the ideal chain of
    /// the robot if it has none). Limits are kept. All-zero corrections give the robot back
    /// unchanged (an ideal robot stays bit for bit the same).
    pub fn with_corrections(&self, corrections: &[[f64; 6]; 7]) -> Result<Robot, RobotError> {
        if corrections.iter().flatten().all(|&c| c == 0.0) {
            return Ok(self.clone());
        }
        let chain = self.true_chain()?.with_corrections(corrections)?;
        Ok(Robot::from_chain(chain)?.with_limits(self.limits))
    }

    /// The true chain, if it is not the nominal arm.
    #[must_use]
    pub fn chain(&self) -> Option<&Chain> {
        self.chain.as_deref()
    }

    /// The true chain: [`Self::chain`], or the ideal chain of the nominal arm.
    pub fn true_chain(&self) -> Result<Chain, RobotError> {
        if let Some(c) = &self.chain {
            return Ok((**c).clone());
        }
        let dirs = self.joints.map(|m| m.direction);
        let offs = self.joints.map(|m| m.offset);
        Ok(Chain::ideal(
            self.arm.geometry(),
            &self.base,
            &self.tool,
            offs,
            dirs,
        )?)
    }

    /// The nominal robot: this robot without its true chain.
    #[must_use]
    pub fn nominal(&self) -> Robot {
        Robot {
            chain: None,
            ..self.clone()
        }
    }

    /// Whether the robot has a true chain apart from its nominal arm.
    #[must_use]
    pub fn is_calibrated(&self) -> bool {
        self.chain.is_some()
    }

    /// The nominal arm's FK (the TCP and frame 7 at W, world).
    #[must_use]
    pub fn nominal_fk(&self, q: &Joints) -> RobotFk {
        let w0 = crate::fk::fk(&self.arm, &self.to_model(q));
        let (tcp, wrist) = self.tcp_and_wrist(&w0);
        RobotFk { tcp, wrist }
    }

    /// FK on the true chain: the TCP, and frame 7 of the nominal arm moved to the true W
    /// (its rotation: TCP·tool⁻¹).
    pub(super) fn chain_fk(chain: &Chain, tool: &Pose, q: &Joints) -> RobotFk {
        let t = chain.tcp_transform(&q.to_array());
        let w = t.apply(&chain.wrist_in_tool());
        let wrist = Transform {
            r: t.r * tool.rotation().transpose(),
            p: w,
        };
        RobotFk {
            tcp: t.to_pose(),
            wrist: wrist.to_pose(),
        }
    }

    /// Exact IK on the true chain for one branch (module docs): the user's joints (not
    /// yet moved to representatives) and the seed's wrist flag.
    pub(super) fn exact_ik(
        &self,
        chain: &Chain,
        problem: &IkProblem,
        tcp: &Pose,
        phi: f64,
        branch: Branch,
    ) -> Result<(Joints, bool), RobotError> {
        // The true φ may lie just outside the nominal arm's feasible set (by about the
        // chain's deviation): the seed is then taken at the nearest nominal φ.
        let f = problem.feasible();
        let seed_phi = if f.contains(phi) {
            phi
        } else {
            let margin = 1e-9_f64.min(0.5 * (f.hi() - f.lo().max(0.0)));
            let a = crate::joints::wrap_to_pi(phi)
                .abs()
                .clamp(f.lo().max(0.0) + margin, f.hi() - margin);
            if phi < 0.0 {
                -a
            } else {
                a
            }
        };
        let seed = problem.solve(seed_phi, branch)?;
        let q0 = self.to_user(&seed.joints).to_array();
        // Newton from the seed; near the fold of φ (elbow nearly straight) it may stall or
        // cross to the other elbow: then the two-stage solve, which holds the elbow first.
        let direct = chain::solve(chain, tcp, phi, &q0)
            .map_err(RobotError::from)
            .and_then(|ex| self.checked_branch(chain, ex.joints, branch));
        let q = match direct {
            Ok(q) => q,
            Err(_) => {
                let ex = chain::solve_staged(chain, tcp, phi, &q0)?;
                self.checked_branch(chain, ex.joints, branch)?
            }
        };
        Ok((q, seed.wrist_aligned))
    }

    fn checked_branch(
        &self,
        chain: &Chain,
        q: [f64; 7],
        branch: Branch,
    ) -> Result<Joints, RobotError> {
        let q = Joints::new_unchecked(q);
        let got = self.chain_branch(chain, &q)?;
        if got != branch {
            return Err(ChainError::BranchChanged {
                wanted: branch.to_string(),
                got: got.to_string(),
            }
            .into());
        }
        Ok(q)
    }

    /// The branch signature of the user's joints on the true chain, from its own points
    /// and axes (docs/CONVENTIONS.md, "The true chain"): GK1 = sign((z₀ × z₂)·SW), GK2 =
    /// GK1·sign(k·(AW × AE)), GK3 = −sign((z₅ × z₇)·z₆), with zᵢ = directionᵢ·aᵢ the true
    /// axes in the model's sense, E where axis 4 crosses the plane through S
    /// perpendicular to axis 2. On an ideal chain these are the signs of
    /// [`crate::ik::recover`].
    pub fn chain_branch(&self, chain: &Chain, q: &Joints) -> Result<Branch, RobotError> {
        let f = chain.frames(&q.to_array());
        let d = |i: usize| self.joints[i].direction.as_f64();
        let z = |i: usize| f.axes[i] * d(i);
        let s = chain.shoulder();
        let w = f.tcp.apply(&chain.wrist_in_tool());
        let cross_p = |i: usize| {
            let (o, a, n) = (f.origins[i], f.axes[i], f.axes[1]);
            let den = a.dot(&n);
            (den.abs() > 1e-9).then(|| o + a * ((s - o).dot(&n) / den))
        };
        let undefined = || RobotError::from(ChainError::PhiUndefined { iteration: 0 });
        let (a, e) = (
            cross_p(2).ok_or_else(undefined)?,
            cross_p(3).ok_or_else(undefined)?,
        );
        let sw = w - s;
        let k = sw.cross(&chain.z0());
        let gk1 = Sign::of(chain.z0().cross(&z(1)).dot(&sw));
        let gk2 = gk1.times(Sign::of(k.dot(&(w - a).cross(&(e - a)))));
        let g3 = -(z(4).cross(&z(6))).dot(&z(5));
        let gk3 = Sign::of(g3);
        Ok(Branch::new(gk1, gk2, gk3))
    }

    /// The user's joints → (TCP, φ, branch) on the true chain: φ of the chain, the branch
    /// signature of the nominal arm.
    pub(super) fn chain_recover(
        &self,
        chain: &Chain,
        q: &Joints,
    ) -> Result<RobotRecovered, RobotError> {
        let a = q.to_array();
        let phi = chain
            .phi(&a)
            .ok_or(ChainError::PhiUndefined { iteration: 0 })?;
        let branch = self.chain_branch(chain, q)?;
        Ok(RobotRecovered {
            tcp: chain.fk(&a),
            phi,
            branch,
        })
    }
}
