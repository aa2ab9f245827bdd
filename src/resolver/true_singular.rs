//! The singular φ of a calibrated robot's true chain in the candidate grid (issue 21;
//! docs/CONVENTIONS.md, "Singular φ on the true chain").
//!
//! The grid, the DP and the SQP run on the nominal arm, and the path is polished onto the
//! true chain at the same φ (`polish`), so a candidate φ is also the polished sample's φ on
//! the chain. The nominal prediction's singular φ₀ of a sample moves on the chain (by up
//! to about the square root of the deviation), so each one, on each branch the resolver
//! runs that it applies to, is refined on the chain ([`Robot::refine_singular_set`]) and
//! the refined φ are added to the sample's singular set, as singular φ of that branch
//! alone: the grid then excludes φ within `singular_margin` of the nominal and of the
//! refined φ (the union), and the DP, the SQP and the verification keep that margin too.
//! A φ₀ whose refinement fails (no start solved, or σ_min still falling at the edge of the
//! window) keeps its nominal exclusion only; the polished path's verification still
//! refuses any sample whose σ_min on the chain is singular.
//!
//! Only the position method's grid (also with `branch = "auto"`) is given the refined set;
//! the online, velocity and coarse-to-fine methods keep the nominal one.

use crate::ik::Branch;
use crate::robot::Robot;
use crate::singularity::{BranchSet, SingularPhi, SingularSet};
use crate::trajectory::Sample;
use rayon::prelude::*;

/// A calibrated robot and its TCP samples (the grid's rows, in the world).
#[derive(Clone, Copy)]
pub(crate) struct TrueSingular<'a> {
    pub(crate) robot: &'a Robot,
    pub(crate) samples: &'a [Sample],
}

impl TrueSingular<'_> {
    /// Each sample's singular set with the refined φ of its predicted φ₀ added, for the
    /// branches in `branches` (module docs). Sets with a pose condition (singular at every
    /// φ) are left alone. Sample by sample in parallel; the result does not depend on the
    /// thread count.
    pub(crate) fn extend(&self, sets: &mut [SingularSet], branches: &[Branch]) {
        let n = sets.len().min(self.samples.len());
        sets[..n]
            .par_iter_mut()
            .zip(&self.samples[..n])
            .for_each(|(set, s)| self.extend_one(set, s, branches));
    }

    fn extend_one(&self, set: &mut SingularSet, s: &Sample, branches: &[Branch]) {
        if set.is_pose_singular() || set.singular_phis.is_empty() {
            return;
        }
        let mut added: Vec<SingularPhi> = Vec::new();
        for &b in branches {
            for (nominal, refined) in self.robot.refine_singular_set(&s.pose, set, b) {
                // A failed refinement keeps the nominal exclusion only (module docs).
                if let Ok(points) = refined {
                    added.extend(points.into_iter().map(|p| SingularPhi {
                        phi: p.phi,
                        branches: BranchSet::of(b),
                        half_width: 0.0,
                        ..nominal
                    }));
                }
            }
        }
        set.singular_phis.extend(added);
        set.singular_phis.sort_by(|a, b| a.phi.total_cmp(&b.phi));
    }
}
