//! The branch signature of joints on the true chain (docs/CONVENTIONS.md, "The true
//! chain") and the exact IK's check of it, from the chain's frames at the joints: computed
//! here, or those the Newton iteration left at its solution
//! ([`crate::chain::solve_framed`]; issue 21: that saves the exact IK one `Chain::frames`,
//! ~160 ns of its ~2.3 µs).

use super::*;
use crate::chain::{Chain, ChainError, ChainFrames};

impl Robot {
    pub(super) fn checked_branch(
        &self,
        chain: &Chain,
        q: [f64; 7],
        branch: Branch,
    ) -> Result<Joints, RobotError> {
        self.checked_branch_at(chain, q, &chain.frames(&q), branch)
    }

    /// [`Self::checked_branch`] with `f` the frames at `q` (to round-off).
    pub(super) fn checked_branch_at(
        &self,
        chain: &Chain,
        q: [f64; 7],
        f: &ChainFrames,
        branch: Branch,
    ) -> Result<Joints, RobotError> {
        let got = self.branch_at(chain, f)?;
        if got != branch {
            return Err(ChainError::BranchChanged {
                wanted: branch.to_string(),
                got: got.to_string(),
            }
            .into());
        }
        Ok(Joints::new_unchecked(q))
    }

    /// The branch signature of the user's joints on the true chain, from its own points
    /// and axes (docs/CONVENTIONS.md, "The true chain"): GK1 = sign((z₀ × z₂)·SW), GK2 =
    /// GK1·sign(k·(AW × AE)), GK3 = −sign((z₅ × z₇)·z₆), with zᵢ = directionᵢ·aᵢ the true
    /// axes in the model's sense, E where axis 4 crosses the plane through S
    /// perpendicular to axis 2. On an ideal chain these are the signs of
    /// [`crate::ik::recover`].
    pub fn chain_branch(&self, chain: &Chain, q: &Joints) -> Result<Branch, RobotError> {
        self.branch_at(chain, &chain.frames(&q.to_array()))
    }

    /// [`Self::chain_branch`] from the frames `f` at the joints.
    fn branch_at(&self, chain: &Chain, f: &ChainFrames) -> Result<Branch, RobotError> {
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain;

    /// The frames the Newton iteration returns are those at its joints to round-off, and
    /// the branch from them is `chain_branch`'s, on calibrated chains over random poses.
    #[test]
    fn branch_from_the_solves_frames_is_chain_branch() {
        let ideal = Robot::new(Geometry::new(150.0, 280.0, 240.0, 120.0).unwrap())
            .with_tool(Pose::from_xyz_rpy([0.0, 5.0, 60.0, 0.0, 0.2, 0.0]).unwrap());
        let mut x = 0.71f64;
        let mut next = || {
            x = (x * 9301.0 + 0.4927).fract();
            x * 2.0 - 1.0
        };
        let mut framed = 0;
        for c in 0..4 {
            let corr: [[f64; 6]; 7] = std::array::from_fn(|_| {
                let mut v = |s: f64| s * next();
                [v(1.1), v(1.1), v(1.1), v(0.0055), v(0.0055), v(0.0055)]
            });
            let cal = ideal.with_corrections(&corr).unwrap();
            let chain = cal.chain().unwrap().clone();
            for _ in 0..300 {
                let q: [f64; 7] = std::array::from_fn(|_| next() * 3.1);
                let Some(phi) = chain.phi(&q) else { continue };
                let target = chain.fk(&q);
                let seed: [f64; 7] = std::array::from_fn(|i| q[i] + 0.01 * next());
                let Ok((ex, Some(f))) = chain::solve_framed(&chain, &target, phi, &seed) else {
                    continue;
                };
                let exact = chain.frames(&ex.joints);
                let tol = 1e-9;
                for i in 0..7 {
                    assert!((f.origins[i] - exact.origins[i]).norm() <= tol * chain.scale());
                    assert!((f.axes[i] - exact.axes[i]).norm() <= tol);
                }
                assert!((f.tcp.p - exact.tcp.p).norm() <= tol * chain.scale());
                assert!((f.tcp.r - exact.tcp.r).norm() <= tol);
                assert!((f.flange.p - exact.flange.p).norm() <= tol * chain.scale());
                assert!((f.flange.r - exact.flange.r).norm() <= tol);
                let joints = Joints::new_unchecked(ex.joints);
                assert_eq!(
                    cal.branch_at(&chain, &f).ok(),
                    cal.chain_branch(&chain, &joints).ok(),
                    "chain {c}, q {q:?}"
                );
                framed += 1;
            }
        }
        assert!(framed > 800, "{framed}");
    }
}
