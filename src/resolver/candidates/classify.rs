//! Classifying a solved (or unsolvable) candidate: joint limits, singular margin, ω
//! ([`Cell`]), for one cell or along a row.

use super::*;

/// Classify a solved (or unsolvable) candidate: limits, singular margin, ω.
#[inline(always)]
pub(super) fn classify(
    arm: &Arm,
    set: &SingularSet,
    settings: &ResolverSettings,
    phi: f64,
    branch: Branch,
    solved: Option<(IkSolution, f64)>,
) -> (Cell, f64, [f64; 7]) {
    match solved {
        None => (Cell::Infeasible, f64::NAN, [f64::NAN; 7]),
        Some((sol, w)) => {
            let q = sol.joints.to_array();
            let cell = if !arm.within_limits(&sol.joints) {
                Cell::JointLimit
            } else if set.distance(phi, branch) < settings.singular_margin {
                Cell::NearSingular
            } else if w < settings.min_manipulability {
                Cell::LowManipulability
            } else {
                Cell::Admissible
            };
            (cell, w, q)
        }
    }
}

/// [`classify`] for one row, with what does not change along it looked up once: the joint
/// limits and the singular φ of the branch. The same tests in the same order, so the same
/// cells (checked against [`evaluate_cell`](super::evaluate_cell) in the tests).
pub(super) struct RowClassifier<'a> {
    limits: [(f64, f64); 7],
    /// Limits beyond [−π, π] (a robot's, mapped to the model): checked on the angle's
    /// 2π-representatives ([`JointLimit::admits`]) as [`Arm::within_limits`] does.
    wide: [Option<crate::arm::JointLimit>; 7],
    /// `None` when a pose condition holds (distance 0 everywhere).
    singular: Option<Vec<&'a SingularPhi>>,
    margin: f64,
    min_manipulability: f64,
    /// Whether no joint is limited ([`Arm::is_unlimited`]): then joints within [−π, π]
    /// are within every limit.
    pub(super) unlimited: bool,
}

impl<'a> RowClassifier<'a> {
    pub(super) fn new(
        arm: &Arm,
        set: &'a SingularSet,
        settings: &ResolverSettings,
        branch: Branch,
    ) -> Self {
        let l = arm.limits();
        RowClassifier {
            limits: std::array::from_fn(|j| (l[j].min(), l[j].max())),
            wide: std::array::from_fn(|j| (!l[j].is_within_pi()).then_some(l[j])),
            singular: set
                .pose_conditions
                .is_empty()
                .then(|| set.for_branch(branch).collect()),
            margin: settings.singular_margin,
            min_manipulability: settings.min_manipulability,
            unlimited: arm.is_unlimited(),
        }
    }

    /// [`SingularSet::distance`] for the row's branch.
    #[inline(always)]
    fn distance(&self, phi: f64) -> f64 {
        if !phi.is_finite() {
            return f64::NAN;
        }
        match &self.singular {
            None => 0.0,
            Some(list) => list
                .iter()
                .fold(f64::INFINITY, |b, s| b.min(s.distance(phi))),
        }
    }

    #[inline(always)]
    pub(super) fn classify(
        &self,
        phi: f64,
        solved: Option<(IkSolution, f64)>,
    ) -> (Cell, f64, [f64; 7]) {
        match solved {
            None => (Cell::Infeasible, f64::NAN, [f64::NAN; 7]),
            Some((sol, w)) => {
                let q = sol.joints.to_array();
                let within = (0..7).all(|j| match self.wide[j] {
                    None => q[j] >= self.limits[j].0 && q[j] <= self.limits[j].1,
                    Some(l) => l.admits(q[j]),
                });
                let cell = if !within {
                    Cell::JointLimit
                } else if self.distance(phi) < self.margin {
                    Cell::NearSingular
                } else if w < self.min_manipulability {
                    Cell::LowManipulability
                } else {
                    Cell::Admissible
                };
                (cell, w, q)
            }
        }
    }

    /// [`Self::classify`] of a solution whose joints were not computed but lie in
    /// [−π, π] ([`IkProblem::solve_batch_omega`]'s kernel lanes), on an arm with no joint
    /// limit (`unlimited`): such joints are within every limit (each is [−π, π] or wider),
    /// so the same tests after the first give the same cell.
    #[inline(always)]
    pub(super) fn classify_free(&self, phi: f64, w: f64) -> Cell {
        if self.distance(phi) < self.margin {
            Cell::NearSingular
        } else if w < self.min_manipulability {
            Cell::LowManipulability
        } else {
            Cell::Admissible
        }
    }
}
