//! The joint-acceleration limit of an SQP run (module docs of [`super`]): the violation of
//! a path, and q̈ at the iterate from the stencils of `joint_trajectory`.

use crate::joint_trajectory::joint_derivatives;
use crate::trajectory::TimeScale;

/// The joint-acceleration limit of an SQP run: limits, time laws, q̈ stencils.
pub(crate) struct AccelerationLimit<'a> {
    pub(super) limit: [f64; 7],
    pub(super) scales: &'a [TimeScale],
    pub(super) stencils: Vec<(usize, Vec<f64>)>,
}

/// Violations up to this (relative to the limit) count as within it in the SQP (the
/// verification allows 10⁻⁶).
pub(super) const ACCELERATION_TOLERANCE: f64 = 1e-7;

impl AccelerationLimit<'_> {
    /// max_ij |q̈_ij| / limit_j − 1 (≥ 0) of the path `joints`, q̈ by
    /// [`joint_derivatives`] (what `trajectory.csv` writes); +∞ if it cannot be computed.
    pub(super) fn violation(&self, joints: &[[f64; 7]]) -> f64 {
        match joint_derivatives(self.scales, joints) {
            Ok(d) => violation_of(&d.accelerations, &self.limit),
            Err(_) => f64::INFINITY,
        }
    }

    /// q̈ at every sample from the stencils, on the joints unwrapped.
    pub(super) fn current(&self, joints: &[[f64; 7]]) -> Vec<[f64; 7]> {
        let mut u = joints.to_vec();
        for i in 1..u.len() {
            for j in 0..7 {
                u[i][j] = crate::trajectory::so3::unwrap_near(joints[i][j], u[i - 1][j]);
            }
        }
        self.stencils
            .iter()
            .map(|(lo, c)| {
                std::array::from_fn(|j| c.iter().enumerate().map(|(k, w)| w * u[lo + k][j]).sum())
            })
            .collect()
    }
}

/// max_ij |a_ij| / limit_j − 1, at least 0 (joints with an infinite limit skipped).
pub(super) fn violation_of(acc: &[[f64; 7]], limit: &[f64; 7]) -> f64 {
    let mut v = 0.0f64;
    for a in acc {
        for j in (0..7).filter(|&j| limit[j].is_finite()) {
            v = v.max(a[j].abs() / limit[j] - 1.0);
        }
    }
    v
}
