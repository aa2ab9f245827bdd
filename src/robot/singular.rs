//! Singular φ of a robot: the nominal arm's closed-form prediction
//! ([`Robot::singular_set`]) and, on the true chain, each predicted φ refined to the
//! minimum of σ_min along the pose's self-motion ([`Robot::refine_singular_phi`],
//! [`crate::chain::refine_singular`]; docs/CONVENTIONS.md, "Singular φ on the true chain").

use super::*;
use crate::chain::{refine_singular, Chain, ChainSingular, SingularWindow};
use crate::joints::wrap_to_pi;
use crate::singularity::{predict, SingularPhi, SingularSet};

/// Where the refinement starts, φ₀ + each of these (rad), on the branch: φ₀ itself and the
/// nearest φ on each side that the exact IK solves. Where the nominal crossing separates
/// on the true chain, the branch's solutions below and above φ₀ lie on different curves,
/// each with its own minimum of σ_min: both are refined.
const START_OFFSETS: [f64; 9] = [0.0, 0.02, -0.02, 0.05, -0.05, 0.15, -0.15, 0.3, -0.3];

/// A start whose σ_min is below this is the singular point itself (an ideal chain at the
/// nominal φ₀), where the tangent of the self-motion is undefined: not used.
const START_SIGMA: f64 = 1e-8;

/// Two refined points closer than this (rad, per joint modulo 2π) are one.
const SAME_POINT: f64 = 1e-6;

impl Robot {
    /// The nominal arm's predicted singular φ of a TCP pose (the closed form of
    /// [`crate::singularity::predict`] at the wrist pose base⁻¹·T·tool⁻¹), per model branch.
    pub fn singular_set(&self, tcp: &Pose) -> Result<SingularSet, RobotError> {
        Ok(predict(&self.arm, &self.wrist_pose(tcp))?)
    }

    /// The nominal singular φ₀ of `tcp` on `branch`, refined on the true chain (the ideal
    /// chain of the nominal arm for a robot without one): from the exact IK at φ₀ (when
    /// not singular itself; Newton on the chain from the nominal closed form, branch
    /// checked) and at the nearest φ on each side of φ₀ it solves, the minimum
    /// of σ_min along each self-motion curve within `window`
    /// ([`crate::chain::refine_singular`]). The distinct minima found (one or two: the two
    /// sides of a crossing the true chain separates), by φ; an error when no start solved
    /// or no walk bracketed a minimum (the last error).
    pub fn refine_singular_phi(
        &self,
        tcp: &Pose,
        phi0: f64,
        branch: Branch,
        window: &SingularWindow,
    ) -> Result<Vec<ChainSingular>, RobotError> {
        let owned;
        let chain = match self.chain() {
            Some(c) => c,
            None => {
                owned = self.true_chain()?;
                &owned
            }
        };
        let mut last: Option<RobotError> = None;
        let mut found: Vec<ChainSingular> = Vec::new();
        let (mut below, mut above) = (false, false);
        for d in START_OFFSETS {
            // Starts inside the window only (half of it: room to walk past φ₀).
            if (d > 0.0 && above) || (d < 0.0 && below) || d.abs() >= 0.5 * window.phi {
                continue;
            }
            let q = match self.singular_start(chain, tcp, wrap_to_pi(phi0 + d), branch) {
                Ok(q) => q,
                Err(e) => {
                    last = Some(e);
                    continue;
                }
            };
            if d == 0.0 && !(crate::jacobian::sigma_min_of(&chain.jacobian_wrist(&q)) > START_SIGMA)
            {
                continue;
            }
            above |= d > 0.0;
            below |= d < 0.0;
            match refine_singular(chain, tcp, phi0, &q, window) {
                Ok(r) => {
                    let same = |o: &ChainSingular| {
                        (0..7).all(|j| wrap_to_pi(o.joints[j] - r.joints[j]).abs() < SAME_POINT)
                    };
                    if !found.iter().any(same) {
                        found.push(r);
                    }
                }
                Err(e) => last = Some(e.into()),
            }
        }
        if found.is_empty() {
            return Err(last.unwrap_or_else(|| {
                RobotError::from(crate::chain::ChainError::TraceFailed { steps: 0 })
            }));
        }
        found.sort_by(|a, b| a.phi.total_cmp(&b.phi));
        Ok(found)
    }

    /// A start of the refinement: the exact IK at `phi` on `branch` by Newton on the chain
    /// from the nominal closed form (no fallback: where Newton fails, the next start is
    /// tried; the fallbacks of [`Self::ik`] walk whole self-motion curves, far more work
    /// than the refinement itself), the branch checked on the chain. On a robot without a
    /// chain, the closed form.
    fn singular_start(
        &self,
        chain: &Chain,
        tcp: &Pose,
        phi: f64,
        branch: Branch,
    ) -> Result<[f64; 7], RobotError> {
        if self.chain.is_none() {
            return Ok(self.ik(tcp, phi, branch, None)?.joints.to_array());
        }
        let seed = self.ik_problem(tcp)?.solve(phi, branch)?;
        let q0 = self.to_user(&seed.joints).to_array();
        let ex = crate::chain::solve(chain, tcp, phi, &q0)?;
        let q = Joints::new_unchecked(ex.joints);
        let got = self.chain_branch(chain, &q)?;
        if got != branch {
            return Err(crate::chain::ChainError::BranchChanged {
                wanted: branch.to_string(),
                got: got.to_string(),
            }
            .into());
        }
        Ok(ex.joints)
    }

    /// Every predicted singular φ₀ of `set` (the [`Self::singular_set`] of `tcp`) that
    /// applies to `branch`, refined on the true chain ([`Self::refine_singular_phi`]),
    /// each within φ₀ ± the smaller of [`SingularWindow::DEFAULT`] and half the distance to
    /// the nearest other predicted φ of the branch (so that each φ₀ is refined to its own
    /// minimum, not to a neighbour's). A pose singular at every φ gives nothing.
    pub fn refine_singular_set(
        &self,
        tcp: &Pose,
        set: &SingularSet,
        branch: Branch,
    ) -> Vec<(SingularPhi, Result<Vec<ChainSingular>, RobotError>)> {
        if set.is_pose_singular() {
            return Vec::new();
        }
        let own: Vec<&SingularPhi> = set.for_branch(branch).collect();
        own.iter()
            .enumerate()
            .map(|(i, s)| {
                let apart = own
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .map(|(_, o)| wrap_to_pi(o.phi - s.phi).abs() - o.half_width - s.half_width)
                    .fold(f64::INFINITY, f64::min);
                let window = SingularWindow {
                    phi: SingularWindow::DEFAULT.phi.min(0.5 * apart),
                    ..SingularWindow::DEFAULT
                };
                (**s, self.refine_singular_phi(tcp, s.phi, branch, &window))
            })
            .collect()
    }
}
