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
use nalgebra::Vector3;
use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::Arc;

/// Where the fallback of the exact IK may start (module docs): φ ± these (rad).
const TRACE_STARTS: [f64; 4] = [0.02, 0.1, 0.3, 0.6];

/// W nearer than this (mm) to nominal axis 1 is also tried reflected through it
/// ([`Robot::moved_target_ik`]): 10× the largest joint-origin translation of the issue's
/// calibrated chains (2 mm), summed over a few joints.
pub const AXIS1_REFLECT: f64 = 20.0;

/// φ's each side of 0 over the nominal feasible set, per branch, where the global fallback
/// of the exact IK starts ([`Robot::swept_ik`]).
const SWEEP_STARTS: usize = 6;

/// Most corrections of the target in [`Robot::corrected_seed_ik`].
const CORRECTED_SEED_ITERATIONS: usize = 8;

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
        let seed = self.seed(problem, phi, branch)?;
        let q0 = self.to_user(&seed.joints).to_array();
        // Newton from the seed; near the fold of φ (elbow nearly straight) it may stall or
        // cross to the other elbow: then the two-stage solve, which holds the elbow first.
        // The branch check from the iteration's own frames where it left them.
        let direct = chain::solve_framed(chain, tcp, phi, &q0)
            .map_err(RobotError::from)
            .and_then(|(ex, f)| match f {
                Some(f) => self.checked_branch_at(chain, ex.joints, &f, branch),
                None => self.checked_branch(chain, ex.joints, branch),
            });
        let newton = match direct {
            Ok(q) => Ok(q),
            Err(_) => chain::solve_staged(chain, tcp, phi, &q0)
                .map_err(RobotError::from)
                .and_then(|ex| self.checked_branch(chain, ex.joints, branch)),
        };
        match newton {
            Ok(q) => Ok((q, seed.wrist_aligned)),
            Err(first) => match self.traced_ik(chain, problem, tcp, phi, branch) {
                Ok(q) => Ok((q, seed.wrist_aligned)),
                Err(
                    e @ RobotError::Chain(
                        ChainError::NoSolutionNear { .. }
                        | ChainError::NoSolutionOnSelfMotion { .. },
                    ),
                ) => Err(e),
                Err(_) => Err(first),
            },
        }
    }

    /// The nominal closed form at φ, or at the nearest nominal φ when the true φ lies just
    /// outside the nominal arm's feasible set (by about the chain's deviation).
    fn seed(
        &self,
        problem: &IkProblem,
        phi: f64,
        branch: Branch,
    ) -> Result<crate::ik::IkSolution, RobotError> {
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
        Ok(problem.solve(seed_phi, branch)?)
    }

    /// The fallbacks when Newton from the seed fails (module docs): the closed form at a
    /// corrected target ([`Self::corrected_seed_ik`]), Newton from the seeds
    /// of the other branches, one sign away first (near a singular set the true chain's
    /// solution may lie nearer the neighbour's seed; near axis 1 the nominal θ1 may be the
    /// true one's mirror), then, from starts that solve the pose on this branch
    /// (the pose with the elbow or joint 1 held at the seed's, or pose and φ at φ's
    /// nearby with the most room from the nominal fold), following the self-motion of the
    /// pose on the true chain to φ ([`chain::solve_traced`]). Its
    /// [`ChainError::NoSolutionNear`] reports what the curve followed showed instead (a
    /// fold of the true chain before φ, or only other branches' signatures there): local
    /// evidence, not a proof that the branch has no solution at φ.
    fn traced_ik(
        &self,
        chain: &Chain,
        problem: &IkProblem,
        tcp: &Pose,
        phi: f64,
        branch: Branch,
    ) -> Result<Joints, RobotError> {
        if let Some(q) = self.corrected_seed_ik(chain, tcp, phi, branch) {
            return Ok(q);
        }
        if let Some(q) = self.moved_target_ik(chain, tcp, phi, branch) {
            return Ok(q);
        }
        // One sign away first (near its singular set), then the rest (W near axis 1, where
        // the nominal θ1 may be the true one's mirror).
        let mut others = Branch::ALL;
        others.sort_by_key(|o| {
            [
                o.gk1 != branch.gk1,
                o.gk2 != branch.gk2,
                o.gk3 != branch.gk3,
            ]
            .iter()
            .filter(|&&d| d)
            .count()
        });
        for &other in others.iter().skip(1) {
            let Ok(seed) = self.seed(problem, phi, other) else {
                continue;
            };
            let q0 = self.to_user(&seed.joints).to_array();
            if let Ok(ex) = chain::solve(chain, tcp, phi, &q0) {
                if let Ok(q) = self.checked_branch(chain, ex.joints, branch) {
                    return Ok(q);
                }
            }
        }
        let phi = crate::joints::wrap_to_pi(phi);
        let mut starts: Vec<[f64; 7]> = Vec::new();
        let mut last = RobotError::from(ChainError::TraceFailed { steps: 0 });
        let mut evidence = None;
        let mut try_start = |start: [f64; 7], starts: &mut Vec<[f64; 7]>| -> Option<Joints> {
            if self.checked_branch(chain, start, branch).is_err() {
                return None;
            }
            // Another start on the same stretch of the curve says nothing new.
            if starts
                .iter()
                .any(|s| (0..7).all(|i| (s[i] - start[i]).abs() < 1e-6))
            {
                return None;
            }
            starts.push(start);
            let mut accept = |q: &[f64; 7]| {
                self.chain_branch(chain, &Joints::new_unchecked(*q)).ok() == Some(branch)
            };
            match chain::solve_traced(chain, tcp, phi, &start, &mut accept) {
                Ok(ex) => self.checked_branch(chain, ex.joints, branch).ok(),
                Err(e @ ChainError::NoSolutionNear { .. }) => {
                    evidence.get_or_insert(e);
                    None
                }
                Err(e) => {
                    last = e.into();
                    None
                }
            }
        };
        if let Ok(seed) = self.seed(problem, phi, branch) {
            let q0 = self.to_user(&seed.joints).to_array();
            // The elbow held, then joint 1 held at the seed's and turned by quarter turns
            // (near axis 1 joint 1 moves along the self-motion and the nominal θ1 may be
            // far from the true one).
            let holds = [(3, 0.0), (0, 0.0), (0, PI), (0, FRAC_PI_2), (0, -FRAC_PI_2)];
            for (joint, turn) in holds {
                let mut from = q0;
                from[joint] += turn;
                if let Ok(ex) = chain::solve_pose_holding(chain, tcp, joint, &from) {
                    if let Some(q) = try_start(ex.joints, &mut starts) {
                        return Ok(q);
                    }
                }
            }
        }
        // φ's nearby, the most room from the nominal fold first.
        let mut near: Vec<(f64, f64)> = TRACE_STARTS
            .iter()
            .flat_map(|d| [phi + d, phi - d])
            .filter_map(|p| self.fold_room(problem, tcp, p).map(|r| (r, p)))
            .collect();
        near.sort_by(|a, b| b.0.total_cmp(&a.0));
        for (_, start_phi) in near {
            let Ok(seed) = problem.solve(start_phi, branch) else {
                continue;
            };
            let q0 = self.to_user(&seed.joints).to_array();
            let Ok(start) = chain::solve(chain, tcp, start_phi, &q0) else {
                continue;
            };
            if let Some(q) = try_start(start.joints, &mut starts) {
                return Ok(q);
            }
        }
        // Last, the global fallback: whole self-motion curves walked from starts on every
        // branch spread over the nominal feasible set.
        match self.swept_ik(chain, problem, tcp, phi, branch) {
            Ok(q) => Ok(q),
            Err(e @ ChainError::NoSolutionOnSelfMotion { curves, .. }) if curves > 0 => {
                Err(e.into())
            }
            Err(_) => Err(evidence.map_or(last, RobotError::from)),
        }
    }

    /// The global fallback of the exact IK ([`chain::solve_on_self_motion`]): starts that
    /// solve the pose with the elbow held at the nominal closed form's, for every branch
    /// (this one first) at [`SWEEP_STARTS`] φ each side spread over the nominal feasible
    /// set; the self-motion curve through each is walked once around and its crossings of
    /// φ on this branch taken. When every curve closes and no crossing is on this branch,
    /// the error is the evidence that the (pose, φ, branch) does not exist on the chain.
    pub(super) fn swept_ik(
        &self,
        chain: &Chain,
        problem: &IkProblem,
        tcp: &Pose,
        phi: f64,
        branch: Branch,
    ) -> Result<Joints, ChainError> {
        let f = problem.feasible();
        let (lo, hi) = (f.lo().max(0.0), f.hi());
        let mut others = Branch::ALL;
        others.sort_by_key(|o| *o != branch);
        let mut starts = Vec::new();
        for &b in &others {
            for k in 0..SWEEP_STARTS {
                let a = lo + (k as f64 + 0.5) / SWEEP_STARTS as f64 * (hi - lo);
                for p in [a, -a] {
                    let Ok(seed) = problem.solve(p, b) else {
                        continue;
                    };
                    let q0 = self.to_user(&seed.joints).to_array();
                    // Joint 1 also turned by π: near axis 1 the nominal θ1 may be the
                    // mirror of the true one.
                    let mut mirrored = q0;
                    mirrored[0] += PI;
                    for from in [q0, mirrored] {
                        if let Ok(ex) = chain::solve_pose_holding(chain, tcp, 3, &from) {
                            starts.push(ex.joints);
                        }
                    }
                }
            }
        }
        let mut accept = |q: &[f64; 7]| {
            self.chain_branch(chain, &Joints::new_unchecked(*q)).ok() == Some(branch)
        };
        let ex = chain::solve_on_self_motion(chain, tcp, phi, &starts, &mut accept)?;
        self.checked_branch(chain, ex.joints, branch)
            .map_err(|_| ChainError::BranchChanged {
                wanted: branch.to_string(),
                got: String::from("another"),
            })
    }

    /// The closed form at a corrected target (module docs): the nominal arm solved at T′
    /// and φ′, moved by the true chain's error at the last solution (T′ ← T*·T(q)⁻¹·T′,
    /// φ′ ← φ′ + φ* − φ(q)) until that error is below 1e-3 (rad, and relative to the
    /// chain's scale), then Newton on the true chain from there. Near axis 1, where the
    /// nominal W may lie across the axis from the true one, this moves the seed to the true
    /// side.
    fn corrected_seed_ik(
        &self,
        chain: &Chain,
        tcp: &Pose,
        phi: f64,
        branch: Branch,
    ) -> Option<Joints> {
        let target = Transform::of(tcp);
        let (mut t_nom, mut phi_nom) = (target, phi);
        for _ in 0..CORRECTED_SEED_ITERATIONS {
            let problem = self.ik_problem(&t_nom.to_pose()).ok()?;
            let seed = self.seed(&problem, phi_nom, branch).ok()?;
            let q = self.to_user(&seed.joints).to_array();
            let t = chain.tcp_transform(&q);
            let err_phi = crate::joints::wrap_to_pi(phi - chain.phi(&q)?);
            let err_pos = (t.p - target.p).norm() / chain.scale();
            let err_rot = t.to_pose().rotation_error(tcp);
            if err_pos.max(err_rot).max(err_phi.abs()) < 1e-3 {
                let ex = chain::solve(chain, tcp, phi, &q).ok()?;
                return self.checked_branch(chain, ex.joints, branch).ok();
            }
            t_nom = target.then(&t.inverse()).then(&t_nom);
            phi_nom += err_phi;
        }
        None
    }

    /// Seeds from the nominal closed form at a moved target, Newton on the true one: W
    /// reflected through nominal axis 1 when it lies within [`AXIS1_REFLECT`] mm of it (the
    /// true W may lie across the true axis: the nominal θ1 is then the mirror of the true
    /// one), and W pulled into the nominal reach when it lies beyond (the true chain may
    /// reach a little farther). Every branch's seed, this branch's first.
    pub(super) fn moved_target_ik(
        &self,
        chain: &Chain,
        tcp: &Pose,
        phi: f64,
        branch: Branch,
    ) -> Option<Joints> {
        let w = self.wrist_pose(tcp);
        let p = *w.position();
        let g = self.arm.geometry();
        let s = Vector3::new(0.0, 0.0, g.d1());
        let mut moved = Vec::with_capacity(2);
        if p.x.hypot(p.y) < AXIS1_REFLECT {
            moved.push(Vector3::new(-p.x, -p.y, p.z));
        }
        let (lo, hi) = crate::ik::reach(g);
        let sw = p - s;
        let len = sw.norm();
        let slack = 1e-9 * hi;
        if len > 0.0 && (len > hi - slack || len < lo + slack) {
            let to = len.clamp(lo + 2.0 * slack, hi - 2.0 * slack);
            moved.push(s + sw * (to / len));
        }
        let mut others = Branch::ALL;
        others.sort_by_key(|o| *o != branch);
        for p2 in moved {
            let rot = nalgebra::Rotation3::from_matrix_unchecked(*w.rotation());
            let tcp2 = self.tcp_pose(&Pose::new_unchecked(rot, p2));
            let Ok(problem) = self.ik_problem(&tcp2) else {
                continue;
            };
            for &b in &others {
                let Ok(seed) = self.seed(&problem, phi, b) else {
                    continue;
                };
                let q0 = self.to_user(&seed.joints).to_array();
                if let Ok(ex) = chain::solve(chain, tcp, phi, &q0) {
                    if let Ok(q) = self.checked_branch(chain, ex.joints, branch) {
                        return Some(q);
                    }
                }
            }
        }
        None
    }

    /// Exact IK where the nominal arm cannot reach the pose (the true chain may reach a
    /// little farther): [`Self::moved_target_ik`], then the global fallback
    /// ([`Self::swept_ik`]) with the nominal seeds of the target pulled into the nominal
    /// reach. `Err(None)`: nothing could be tried (then the nominal arm's refusal stands).
    pub(super) fn beyond_reach_ik(
        &self,
        chain: &Chain,
        tcp: &Pose,
        phi: f64,
        branch: Branch,
    ) -> Result<Joints, Option<RobotError>> {
        if let Some(q) = self.moved_target_ik(chain, tcp, phi, branch) {
            return Ok(q);
        }
        let w = self.wrist_pose(tcp);
        let p = *w.position();
        let g = self.arm.geometry();
        let s = Vector3::new(0.0, 0.0, g.d1());
        let (lo, hi) = crate::ik::reach(g);
        let sw = p - s;
        let len = sw.norm();
        if !(len > 0.0) {
            return Err(None);
        }
        let slack = 1e-9 * hi;
        let to = len.clamp(lo + 2.0 * slack, hi - 2.0 * slack);
        let rot = nalgebra::Rotation3::from_matrix_unchecked(*w.rotation());
        let pulled = self.tcp_pose(&Pose::new_unchecked(rot, s + sw * (to / len)));
        let problem = self.ik_problem(&pulled).map_err(|_| None)?;
        match self.swept_ik(chain, &problem, tcp, phi, branch) {
            Ok(q) => Ok(q),
            Err(e @ ChainError::NoSolutionOnSelfMotion { curves, .. }) if curves > 0 => {
                Err(Some(e.into()))
            }
            Err(_) => Err(None),
        }
    }

    /// How far (mm) the nominal arm at (pose, φ) is from the fold of φ: from |AW| = d3 + d4
    /// (elbow straight) and |AW| = |d3 − d4| (folded); `None` outside the feasible set.
    fn fold_room(&self, problem: &IkProblem, tcp: &Pose, phi: f64) -> Option<f64> {
        let g = self.arm.geometry();
        let a = problem.point_a(phi).ok()?;
        let aw = (self.wrist_pose(tcp).position() - a).norm();
        let room = ((g.d3() + g.d4()) - aw).min(aw - (g.d3() - g.d4()).abs());
        (room > 0.0).then_some(room)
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
