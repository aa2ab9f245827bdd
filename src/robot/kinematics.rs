//! The robot's kinematics in the user's frames and joints: FK, Jacobians, IK with the
//! 2π-representatives within the limits, continuous paths and the way back.

use super::*;

impl Robot {
    /// Forward kinematics of the user's joints: the TCP and the wrist (frame 7 at W), both
    /// in the world.
    #[must_use]
    pub fn fk(&self, q: &Joints) -> RobotFk {
        if let Some(c) = &self.chain {
            return Self::chain_fk(c, &self.tool, q);
        }
        let w0 = crate::fk::fk(&self.arm, &self.to_model(q));
        let (tcp, wrist) = self.tcp_and_wrist(&w0);
        RobotFk { tcp, wrist }
    }

    /// The geometric Jacobian at W in the world frame, columns for the user's joints
    /// (rows: angular velocity, then linear velocity of W; mm).
    #[must_use]
    pub fn jacobian_wrist(&self, q: &Joints) -> Jacobian {
        if let Some(c) = &self.chain {
            return c.jacobian_wrist(&q.to_array());
        }
        let mut j = jacobian::jacobian(&self.arm, &self.to_model(q));
        if !self.base_identity {
            let r = *self.base.rotation();
            let top = r * j.fixed_view::<3, 7>(0, 0);
            let bottom = r * j.fixed_view::<3, 7>(3, 0);
            j.fixed_view_mut::<3, 7>(0, 0).copy_from(&top);
            j.fixed_view_mut::<3, 7>(3, 0).copy_from(&bottom);
        }
        for (c, m) in self.joints.iter().enumerate() {
            if m.direction == Sign::Neg {
                let col = -j.column(c);
                j.set_column(c, &col);
            }
        }
        j
    }

    /// The geometric Jacobian at the TCP in the world frame, columns for the user's joints:
    /// v_tcp = v_W + ω × (p_tcp − p_W). Same rank and same ω = √det(JJᵀ) as
    /// [`Self::jacobian_wrist`] (see the module docs).
    #[must_use]
    pub fn jacobian_tcp(&self, q: &Joints) -> Jacobian {
        if let Some(c) = &self.chain {
            return c.jacobian(&q.to_array());
        }
        let mut j = self.jacobian_wrist(q);
        if self.tool_identity {
            return j;
        }
        let f = self.fk(q);
        let r = f.tcp.position() - f.wrist.position();
        for c in 0..7 {
            let w = Vector3::new(j[(0, c)], j[(1, c)], j[(2, c)]);
            let dv = w.cross(&r);
            for k in 0..3 {
                j[(3 + k, c)] += dv[k];
            }
        }
        j
    }

    /// ω, λ and σ_min at W (the model's, independent of base, tool and joint conventions;
    /// on a robot with a true chain, the chain's at its W).
    #[must_use]
    pub fn dexterity(&self, q: &Joints) -> Dexterity {
        if let Some(c) = &self.chain {
            let j = c.jacobian_wrist(&q.to_array());
            let w = jacobian::manipulability_of(&j);
            return Dexterity {
                manipulability: w,
                singular_index: jacobian::singular_index(w),
                sigma_min: jacobian::sigma_min_of(&j),
            };
        }
        jacobian::dexterity(&self.arm, &self.to_model(q))
    }

    /// The model's IK problem for a TCP pose in the world (wrist pose base⁻¹·T·tool⁻¹).
    pub fn ik_problem(&self, tcp: &Pose) -> Result<IkProblem, RobotError> {
        Ok(IkProblem::new(&self.arm, &self.wrist_pose(tcp))?)
    }

    /// IK for one branch at redundancy angle `phi`: the user's joints putting the TCP at
    /// `tcp`, each the 2π-representative within the limits nearest `seed` (default 0).
    pub fn ik(
        &self,
        tcp: &Pose,
        phi: f64,
        branch: Branch,
        seed: Option<&Joints>,
    ) -> Result<RobotIkSolution, RobotError> {
        let problem = match (self.ik_problem(tcp), &self.chain) {
            (Ok(p), _) => p,
            // Beyond the nominal reach, maybe not the true chain's.
            (Err(e), Some(c)) => {
                let q = self
                    .beyond_reach_ik(c, tcp, phi, branch)
                    .map_err(|found| found.unwrap_or(e))?;
                return Ok(self.user_joints_solution(&q, false, seed));
            }
            (Err(e), None) => return Err(e),
        };
        if let Some(c) = &self.chain {
            let (q, wrist_aligned) = self.exact_ik(c, &problem, tcp, phi, branch)?;
            return Ok(self.user_joints_solution(&q, wrist_aligned, seed));
        }
        let sol = problem.solve(phi, branch)?;
        Ok(self.user_solution(&sol, seed))
    }

    /// IK for all 8 branches at `phi`, in the order of [`Branch::ALL`].
    pub fn ik_all(
        &self,
        tcp: &Pose,
        phi: f64,
        seed: Option<&Joints>,
    ) -> Result<[RobotIkSolution; 8], RobotError> {
        let problem = match (self.ik_problem(tcp), &self.chain) {
            (Ok(p), _) => p,
            (Err(e), Some(c)) => {
                let mut out = Vec::with_capacity(8);
                for b in Branch::ALL {
                    match self.beyond_reach_ik(c, tcp, phi, b) {
                        Ok(q) => out.push(self.user_joints_solution(&q, false, seed)),
                        Err(found) => return Err(found.unwrap_or(e)),
                    }
                }
                return out.try_into().map_err(|_| e);
            }
            (Err(e), None) => return Err(e),
        };
        if let Some(c) = &self.chain {
            let mut out = Vec::with_capacity(8);
            for b in Branch::ALL {
                let (q, aligned) = self.exact_ik(c, &problem, tcp, phi, b)?;
                out.push(self.user_joints_solution(&q, aligned, seed));
            }
            return out.try_into().map_err(|_| {
                RobotError::Kinematics(crate::error::kinematics::KinematicsError::WrongCount {
                    what: "ik_all",
                    expected: "8",
                    got: 0,
                })
            });
        }
        let all = problem.solve_all(phi)?;
        Ok(all.map(|s| self.user_solution(&s, seed)))
    }

    /// A model IK solution in the user's joint space, representatives chosen near `seed`.
    #[must_use]
    pub fn user_solution(
        &self,
        sol: &crate::ik::IkSolution,
        seed: Option<&Joints>,
    ) -> RobotIkSolution {
        let user = self.to_user(&sol.joints);
        let (joints, limits) = self.representatives(&user, seed);
        RobotIkSolution {
            joints,
            limits,
            wrist_aligned: sol.wrist_aligned,
        }
    }

    /// User joints (already on the true chain) as a solution, representatives near `seed`.
    fn user_joints_solution(
        &self,
        user: &Joints,
        wrist_aligned: bool,
        seed: Option<&Joints>,
    ) -> RobotIkSolution {
        let (joints, limits) = self.representatives(user, seed);
        RobotIkSolution {
            joints,
            limits,
            wrist_aligned,
        }
    }

    /// Per joint, the 2π-representative of `q` within the limits nearest `seed` (default
    /// 0); a joint with none keeps the representative nearest the seed and is reported
    /// (the first such joint) in [`Limits::Outside`].
    #[must_use]
    pub fn representatives(&self, q: &Joints, seed: Option<&Joints>) -> (Joints, Limits) {
        let mut out = [0.0; 7];
        let mut limits = Limits::Within;
        for j in 0..7 {
            let s = seed.map_or(0.0, |s| s.as_vector()[j]);
            out[j] = match representative_near(q.as_vector()[j], s, self.limits[j]) {
                Some(v) => v,
                None => {
                    if limits == Limits::Within {
                        limits = Limits::Outside { joint: j + 1 };
                    }
                    continue_from(q.as_vector()[j], s)
                }
            };
        }
        (Joints::new_unchecked(out), limits)
    }

    /// [`Self::representatives`] as a `Result`: the first joint with no representative
    /// within its limits is an error naming it.
    pub fn representative_within_limits(
        &self,
        q: &Joints,
        seed: Option<&Joints>,
    ) -> Result<Joints, RobotError> {
        let (joints, limits) = self.representatives(q, seed);
        match limits {
            Limits::Within => Ok(joints),
            Limits::Outside { joint } => {
                let l = self.limits[joint - 1].unwrap_or(JointLimit::FREE);
                Err(RobotError::OutsideLimits {
                    joint,
                    value: q.as_vector()[joint - 1],
                    min: l.min(),
                    max: l.max(),
                })
            }
        }
    }

    /// The continuity step of a path: each joint's 2π-representative of `q` nearest `prev`
    /// (so no joint moves more than π), then the limits checked on it. `sample` is used in
    /// the error.
    pub fn continue_joints(
        &self,
        q: &Joints,
        prev: &Joints,
        sample: usize,
    ) -> Result<Joints, RobotError> {
        let mut out = [0.0; 7];
        for j in 0..7 {
            let v = continue_from(q.as_vector()[j], prev.as_vector()[j]);
            if let Some(l) = self.limits[j] {
                if !(v >= l.min() && v <= l.max()) {
                    return Err(RobotError::PathOutsideLimits {
                        sample,
                        joint: j + 1,
                        value: v,
                        min: l.min(),
                        max: l.max(),
                    });
                }
            }
            out[j] = v;
        }
        Ok(Joints::new_unchecked(out))
    }

    /// A continuous joint path in the user's space from any 2π-representatives (e.g. the
    /// resolver's wrapped model joints mapped by [`Self::to_user`]): sample 0 is the
    /// representative within the limits nearest `seed` (default 0), every later sample the
    /// one nearest its predecessor ([`Self::continue_joints`]).
    pub fn continuous_path(
        &self,
        path: &[Joints],
        seed: Option<&Joints>,
    ) -> Result<Vec<Joints>, RobotError> {
        let mut out = Vec::with_capacity(path.len());
        let Some(first) = path.first() else {
            return Ok(out);
        };
        let mut prev = self
            .representative_within_limits(first, seed)
            .map_err(|e| match e {
                RobotError::OutsideLimits {
                    joint,
                    value,
                    min,
                    max,
                } => RobotError::PathOutsideLimits {
                    sample: 0,
                    joint,
                    value,
                    min,
                    max,
                },
                other => other,
            })?;
        out.push(prev);
        for (i, q) in path.iter().enumerate().skip(1) {
            prev = self.continue_joints(q, &prev, i)?;
            out.push(prev);
        }
        Ok(out)
    }

    /// The way back: the user's joints → (TCP pose in the world, φ, branch), so that
    /// [`Self::ik`] at (pose, φ, branch) gives the joints back (mod 2π).
    pub fn recover(&self, q: &Joints) -> Result<RobotRecovered, RobotError> {
        if let Some(c) = &self.chain {
            return self.chain_recover(c, q);
        }
        let r = crate::ik::recover(&self.arm, &self.to_model(q))?;
        Ok(RobotRecovered {
            tcp: self.tcp_pose(&r.pose),
            phi: r.phi,
            branch: r.branch,
        })
    }

    /// The model's frames {1}..{7} in the world for the user's joints.
    #[must_use]
    pub fn frames_world(&self, q: &Joints) -> [crate::fk::Frame; 7] {
        let mut f = frames(&self.arm, &self.to_model(q));
        if !self.base_identity {
            let b = Rigid::of(&self.base);
            for fr in &mut f {
                let t = b.then(&Rigid {
                    r: fr.rotation,
                    p: fr.origin,
                });
                fr.rotation = t.r;
                fr.origin = t.p;
            }
        }
        f
    }

    /// The points O, S, A, E, W, TCP (world, mm) of the nominal model at the user's joints,
    /// from one pass of the frames: the same numbers as [`Self::frames_world`]'s origins
    /// of frames {2}..{5} and [`Self::fk`]'s TCP, each of which runs the frames again (the
    /// collision grid's skeletons; the true chain is not used).
    #[must_use]
    pub(crate) fn nominal_points(&self, q: &Joints) -> [Vector3<f64>; 6] {
        let m = frames(&self.arm, &self.to_model(q));
        let w0 = Pose::new_unchecked(Rotation3::from_matrix_unchecked(m[6].rotation), m[6].origin);
        let tcp = *self.tcp_and_wrist(&w0).0.position();
        let b = Rigid::of(&self.base);
        let world = |f: &crate::fk::Frame| {
            if self.base_identity {
                f.origin
            } else {
                b.then(&Rigid {
                    r: f.rotation,
                    p: f.origin,
                })
                .p
            }
        };
        [
            *self.base.position(),
            world(&m[1]),
            world(&m[2]),
            world(&m[3]),
            world(&m[4]),
            tcp,
        ]
    }
}
