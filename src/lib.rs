//! # redres
//!
//! Kinematics, singularity analysis and optimisation-based redundancy resolution for the
//! 7-DOF arm of Shi et al., *Kinematics and Singularity Analysis of a 7-DOF Redundant
//! Manipulator* (Sensors 2021): seven revolute joints, joints 2-3-4 parallel, a spherical
//! wrist 5-6-7, link lengths d1..d4.
//!
//! Conventions (millimetres, radians, modified D-H, RPY, the meaning of φ and of the
//! branches, the singular conditions and the paper's errata) are stated in the
//! repository's `docs/CONVENTIONS.md` (sections "Units and frames", "D-H table", "Pose
//! vector", "Redundancy angle φ", "Branches", "Singular conditions", "Errata of the
//! paper"); each module states the ones it uses.
//!
//! - [`fk`]: forward kinematics and the named points S, A, E, W;
//! - [`jacobian`]: geometric Jacobian, ω = √det(JJᵀ) (and its closed form),
//!   λ = 1/(ω+1), σ_min;
//! - [`ik`]: closed-form IK for (pose, φ, branch), the feasible φ set, and the way back;
//! - [`singularity`]: the four joint-space conditions and their prediction in pose/φ space;
//! - [`trajectory`]: paths through pose waypoints or dense timed poses (straight line +
//!   slerp, C² SO(3) spline, or the paper's per-RPY splines) under a time law
//!   (`as_given`, `rest_to_rest`); [`path_csv`]: dense paths from CSV text;
//! - [`joint_trajectory`]: joint velocities/accelerations of a resolved path and its ROS
//!   `JointTrajectory` form;
//! - [`time_optimal`]: the fastest timing of a joint path under joint speed and
//!   acceleration limits (TOPP-RA);
//! - [`resolver`]: φ(t) along a trajectory — candidate grid (rayon), dynamic programming,
//!   sequential Clarabel QP, verification; or the velocity-level baseline
//!   ([`resolver::velocity`]);
//! - [`robot`]: a real robot above the arm — base and tool frames, the manufacturer's joint
//!   zeros and directions, limits in the user's joint space, continuous joints;
//! - [`collision`]: the arm's link capsules, obstacles (sphere, box, capsule, cylinder,
//!   half-space) and the clearance (signed distance, pair, witness points), self-collision
//!   included;
//! - [`urdf`]: export of the arm as a URDF robot description; [`urdf_import`]: a URDF
//!   chain with this arm's topology as a [`robot::Robot`];
//! - [`config`] and [`plan`]: TOML runs and their outputs; [`plot`]: the figures (and the
//!   GIF of [`plot::animation`]); [`view`]: the offline HTML viewer of a plan.
//!
//! The resolver solves, over φ_0..φ_{N−1} within admissible intervals chosen by DP,
//!
//! min −(w_ω/N) Σ ω_i/ω_ref + w_q (N−1) Σ_i Σ_j W_j Δθ_ij² + w_2 (N−1) Σ_i Δθ_i2²
//!     + w_φ (N−1)³ Σ_i (Δ²φ_i)²
//!
//! subject to joint limits and optional joint-speed limits, with θ_i = IK(X_i, φ_i, branch)
//! exact at every sample (see [`resolver::cost`] and [`resolver::qp`]).
//!
//! The library never panics on bad input; it returns an [`Error`] saying what and where.

#![deny(missing_docs)]
// Every unsafe operation sits in its own `unsafe` block with a `// SAFETY:` comment saying
// why it is sound (the CPU feature detected at run time, the pointer within the slice …).
#![deny(unsafe_op_in_unsafe_fn, clippy::undocumented_unsafe_blocks)]
// `!(x > y)` is used on purpose: it is true for NaN, which must be rejected too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Index loops over samples and joints read like the formulas they implement.
#![allow(clippy::needless_range_loop)]
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod arm;
pub mod chain;
pub mod collision;
#[cfg(feature = "config")]
pub mod config;
pub mod error;
mod fastmath;
pub mod fk;
mod hugepages;
pub mod ik;
mod isa;
pub mod jacobian;
pub mod joint_trajectory;
pub mod joints;
#[cfg(any(feature = "config", feature = "plot"))]
pub mod output;
#[cfg(feature = "config")]
pub mod path_csv;
#[cfg(feature = "config")]
pub mod plan;
#[cfg(feature = "plot")]
pub mod plot;
pub mod pose;
pub mod resolver;
pub mod robot;
pub mod singularity;
#[cfg(feature = "config")]
pub mod sweep;
pub mod time_optimal;
pub mod trajectory;
pub mod urdf;
#[cfg(feature = "config")]
pub mod urdf_import;
mod vec2;
#[cfg(feature = "plot")]
pub mod view;

pub use arm::{Arm, Geometry, JointLimit};
pub use error::{Error, KinematicsError, Result};
pub use ik::{Branch, Sign};
pub use joints::{wrap_to_pi, Joints};
pub use pose::{Pose, Rpy};

/// The README's Rust examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;
