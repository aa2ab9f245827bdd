//! The paper's Cases 1 and 3 built in code (the path, the settings of `configs/case1.toml`
//! and `configs/case3.toml`), for the resolver's unit tests that need a real path: the
//! TOML configs themselves are read by the integration tests, above the core.

use super::{BranchChoice, HoldTheta2, QpSettings, ResolverSettings, Weights};
use crate::arm::Arm;
use crate::ik::{Branch, Sign};
use crate::trajectory::{PathKind, Trajectory, Waypoint};

/// A case: the arm, the trajectory, the settings and the (fixed) branch.
pub(crate) struct Case {
    pub(crate) arm: Arm,
    pub(crate) trajectory: Trajectory,
    pub(crate) settings: ResolverSettings,
    pub(crate) branch: Branch,
}

/// Knots at equally spaced times over `duration`.
fn knots(duration: f64, poses: &[[f64; 6]]) -> Vec<Waypoint> {
    let n = poses.len() - 1;
    poses
        .iter()
        .enumerate()
        .map(|(i, &pose)| Waypoint {
            t: duration * i as f64 / n as f64,
            pose,
        })
        .collect()
}

/// The settings the two cases share (grid, margins, the SQP's), with their own weights,
/// θ2 rule, φ step and SQP tolerance.
fn case_settings(
    weights: Weights,
    hold_theta2: HoldTheta2,
    max_phi_step: f64,
    tolerance: f64,
) -> ResolverSettings {
    let mut b = ResolverSettings::builder();
    b.grid = 1440;
    b.singular_margin = 0.05;
    b.min_manipulability = 100.0;
    b.min_manipulability_fraction = 0.0;
    b.branch = BranchChoice::Fixed(Branch::new(Sign::Pos, Sign::Pos, Sign::Pos));
    b.weights = weights;
    b.hold_theta2 = hold_theta2;
    b.max_phi_step = max_phi_step;
    b.qp = QpSettings {
        max_iterations: 30,
        trust_region: 0.05,
        tolerance,
        proximal: 1e-9,
        ..QpSettings::default()
    };
    b.build().unwrap()
}

/// Case 1 (`configs/case1.toml`): a straight line in the six numbers, θ2 held exactly,
/// the shortest trip.
pub(crate) fn case1() -> Case {
    let poses = [
        [30.0, 30.0, 30.0, 0.6, 0.4, 1.2],
        [40.0, 10.0, 10.0, 0.0, 0.0, 0.0],
    ];
    let weights = Weights {
        manipulability: 0.0,
        travel: 1.0,
        joint_weights: [1.0; 7],
        theta2_hold: 1.0,
        smoothness: 0.0,
    };
    Case {
        arm: Arm::paper(),
        trajectory: Trajectory::new(PathKind::RpyLinear, &knots(10.0, &poses)).unwrap(),
        settings: case_settings(weights, HoldTheta2::Exact, 0.05, 1e-9),
        branch: Branch::new(Sign::Pos, Sign::Pos, Sign::Pos),
    }
}

/// Case 3 (`configs/case3.toml`): a natural cubic spline in the six numbers through a
/// Type I and a Type II singular pose, ω weighted against travel.
pub(crate) fn case3() -> Case {
    let poses = [
        [30.0, 20.0, 10.0, 0.0, 0.6, 0.4],
        [
            30.0,
            10.0,
            10.0,
            2.2840123686637015,
            0.7157731625672088,
            -0.7327124691701608,
        ],
        [30.0, 0.0, 10.0, 0.2, 0.3, 0.5],
        [30.0, 10.0, 10.0, 0.6, 0.4, 1.2],
    ];
    let weights = Weights {
        manipulability: 1.0,
        travel: 0.002,
        joint_weights: [1.0; 7],
        theta2_hold: 0.0,
        smoothness: 1e-7,
    };
    Case {
        arm: Arm::paper(),
        trajectory: Trajectory::new(PathKind::RpyCubicSpline, &knots(100.0, &poses)).unwrap(),
        settings: case_settings(weights, HoldTheta2::Weighted, 0.02, 1e-7),
        branch: Branch::new(Sign::Pos, Sign::Pos, Sign::Pos),
    }
}
