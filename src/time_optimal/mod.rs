//! The fastest timing of a geometric joint path: time-optimal path parameterisation by
//! reachability analysis (TOPP-RA, Pham & Pham, *A New Approach to Time-Optimal Path
//! Parameterization Based on Reachability Analysis*, IEEE T-RO 34(3), 2018).
//!
//! # The problem
//! Given a joint path q(s), s ∈ [s₀, s_N], find the time law s(t) of least duration T with,
//! for every joint j and every s (not only at grid points),
//!
//! |q̇_j| = |q′_j(s)|·ṡ ≤ v_j,  |q̈_j| = |q′_j(s)·s̈ + q″_j(s)·ṡ²| ≤ a_j,
//!
//! ṡ ≥ 0, and ṡ(s₀), ṡ(s_N) given (0 by default: at rest at both ends). With x = ṡ² and
//! u = s̈ (so dx/ds = 2u), the speed limit is a bound on x and the acceleration limit is
//! linear in (u, x). A limit of +∞ is none. First-order limits on other quantities,
//! |w(s)|·ṡ ≤ max ([`RateLimit`], e.g. the TCP's speed), are bounds on x like the joint
//! speeds ([`parameterize_with`]).
//!
//! # What is interpolated
//! q(s) is a cubic spline per joint through the samples ([`JointPath`], natural or
//! not-a-knot ends): it passes through every sample exactly, and q′, q″ are its derivatives
//! (C², q′ quadratic and q″ linear between knots). The limits are kept by this spline. For
//! a resolved plan, [`retime`] makes the samples of that spline dense enough that it is
//! within 1e-12 rad of the exact path (the IK at the interpolated φ) between them, and
//! writes the exact IK at every output row.
//!
//! # The algorithm
//! A grid s₀ < s₁ < … < s_N (the knots, or finer: [`JointPath::subdivided_grid`]); on stage
//! i, [s_i, s_{i+1}] of length Δ_i, u_i is constant, so x(s_i + σ) = x_i + 2σu_i is linear
//! and x_{i+1} = x_i + 2Δ_i u_i. Each stage's constraints are linear in (u_i, x_i): the
//! limits at a set of points σ ∈ [0, Δ_i] of the stage, each with
//! q′_j(s_i + σ)·u_i + q″_j(s_i + σ)·(x_i + 2σu_i) and x_i + 2σu_i. [`parameterize`] then
//! 1. goes **backward**: the controllable set K_i = [lo_i, hi_i], the x_i from which some
//!    admissible u_i reaches K_{i+1} (K_N = {ṡ_end²}). It is the projection on x of a
//!    polygon in (u, x): a two-variable LP, solved in closed form by eliminating u
//!    (Fourier–Motzkin: each pair of constraints that bound u from opposite sides gives one
//!    bound on x; no division by a coefficient of u, so a vanishing one is harmless);
//! 2. goes **forward**, greedily: from x₀ = ṡ_start², the largest u_i admissible at x_i with
//!    x_{i+1} ∈ K_{i+1} (a bound on u from each constraint);
//! 3. **checks between grid points**: on each stage, q̈_j(s) is a quadratic in s between
//!    knots, and the speed q′_j²·x has its interior maxima where q̈_j = 0 (its derivative in
//!    s is 2q′_j·q̈_j), so the largest |q̈_j| and |q̇_j| over the stage are found exactly
//!    (ends, knots, the vertex and the roots of each quadratic). Where one exceeds its limit
//!    by more than 1e-9 relative, the point where it does (and points toward its
//!    neighbours) is added to that stage's points: a cutting plane, exact, not a margin.
//!    Steps 1–2 then run again, until no stage exceeds 1e-9, or for at most 10 rounds, after
//!    which an excess over 1e-7 is [`TimingError::GridTooCoarse`]. A rate limit's w(s) is
//!    any smooth function: it is sampled at 5 points per stage and at the vertex of the
//!    parabola through the largest (a check, not a proof, between grid points; exact on
//!    them). A stage whose ends and cuts did not change since the last round keeps its
//!    controllable set and its check (the same numbers), so later rounds cost little.
//!
//! Every stage starts with σ = 0 and σ = Δ_i (the "first-order interpolation" scheme of
//! the paper, the default of the `toppra` package): the acceleration at the far end of a
//! stage is bounded by that stage's u_i, not only by the next stage's.
//!
//! # Zero-inertia points and the ends
//! Where q′_j(s) = 0, joint j's acceleration limit does not bound u and becomes a bound on x
//! (|q″_j|·x ≤ a_j): the elimination of u treats it like any constraint, with no division by
//! q′_j, so there is no spike of u at such a point; the forward pass gives each constraint a
//! slack of 1e-12 of its own size, so a rounded q′_j ≈ 0 cannot turn into a huge bound of
//! either sign. A path that starts or ends with q′ = 0 for every joint (a path parameter at
//! rest at the ends) leaves u_0 unbounded at σ = 0, but bounded by the σ = Δ points and the
//! cuts, so the first and last stages do not chatter; ṡ must still start from 0 there
//! although the joints could start at once, which costs O(Δ) time (a finer grid, or a path
//! parameter that moves at the ends, such as the joints' arc length, removes it). A stage where nothing bounds the path
//! speed (the path does not move) is an error, [`TimingError::Unbounded`].
//!
//! # Example
//! ```
//! use redres::time_optimal::{parameterize, JointPath, Limits};
//! // One joint over 1 rad, at most 0.5 rad/s and 1 rad/s²: a trapezoid, 1/0.5 + 0.5/1 s.
//! let s: Vec<f64> = (0..=80).map(|k| k as f64 / 80.0).collect();
//! let q: Vec<[f64; 1]> = s.iter().map(|&s| [s]).collect();
//! let path = JointPath::new(&s, &q).unwrap();
//! let law = parameterize(&path, &Limits::new(vec![0.5], vec![1.0]), path.knots()).unwrap();
//! assert!((law.duration() - 2.5).abs() < 1e-9);
//! ```

mod check;
mod curves;
mod exact;
mod law;
mod spline;
mod toppra;

pub use curves::{limit_curves, LimitCurves};
pub use exact::{
    limit_name, retime, Knot, RetimeSettings, Retimed, TimedSample, ACTIVE,
    INTERPOLATION_TOLERANCE, MAX_SUBDIVISIONS, TCP_ANGULAR_SPEED, TCP_SPEED,
};
pub use law::{JointState, Limit, PathState, StageLimit, TimeLaw};
pub use spline::{Ends, JointPath, PathPoint};
pub use toppra::{parameterize, parameterize_with};

/// A first-order limit on another quantity than a joint: |w(s)|·ṡ ≤ `max`, where `rate`
/// gives |w(s)| ≥ 0, the quantity's rate per unit path speed at s (e.g. the TCP's speed
/// along the path, mm per unit s, with `max` in mm/s). It is kept at every grid point
/// exactly and checked between them by sampling ([`parameterize_with`]).
#[derive(Clone, Copy)]
pub struct RateLimit<'a> {
    /// The largest |w|·ṡ (> 0; +∞: none).
    pub max: f64,
    /// |w(s)|, finite and ≥ 0 for s on the path.
    pub rate: &'a dyn Fn(f64) -> f64,
}

impl std::fmt::Debug for RateLimit<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RateLimit")
            .field("max", &self.max)
            .finish_non_exhaustive()
    }
}

use thiserror::Error as ThisError;

/// The limits of a time-optimal parameterisation, per joint, and the path speeds at the ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// |q̇_j| ≤ this, rad/s, one per joint (> 0; +∞: no limit).
    pub max_joint_speed: Vec<f64>,
    /// |q̈_j| ≤ this, rad/s², one per joint (> 0; +∞: no limit).
    pub max_joint_acceleration: Vec<f64>,
    /// ṡ at the start (finite, ≥ 0; 0: at rest).
    pub start_path_speed: f64,
    /// ṡ at the end (finite, ≥ 0; 0: at rest).
    pub end_path_speed: f64,
}

impl Limits {
    /// Joint speed and acceleration limits, at rest at both ends.
    #[must_use]
    pub fn new(max_joint_speed: Vec<f64>, max_joint_acceleration: Vec<f64>) -> Self {
        Limits {
            max_joint_speed,
            max_joint_acceleration,
            start_path_speed: 0.0,
            end_path_speed: 0.0,
        }
    }

    /// Check against a path of `dof` joints.
    pub(crate) fn validate(&self, dof: usize) -> Result<(), TimingError> {
        for (what, v) in [
            ("Limits::max_joint_speed", &self.max_joint_speed),
            (
                "Limits::max_joint_acceleration",
                &self.max_joint_acceleration,
            ),
        ] {
            if v.len() != dof {
                return Err(TimingError::LengthMismatch {
                    what,
                    got: v.len(),
                    expected: dof,
                });
            }
            if let Some(j) = v.iter().position(|&x| !(x > 0.0)) {
                return Err(TimingError::InvalidLimit {
                    what,
                    index: j,
                    value: v[j],
                });
            }
        }
        for (what, v) in [
            ("Limits::start_path_speed", self.start_path_speed),
            ("Limits::end_path_speed", self.end_path_speed),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(TimingError::InvalidPathSpeed { what, value: v });
            }
        }
        Ok(())
    }
}

/// What is wrong with the input of a time-optimal parameterisation, or why it has none.
#[derive(Debug, Clone, PartialEq, ThisError)]
#[non_exhaustive]
pub enum TimingError {
    /// Fewer than 2 samples (or grid points).
    #[error("need at least 2 samples, got {got}")]
    TooFewSamples {
        /// The number given.
        got: usize,
    },
    /// Lists of different lengths.
    #[error("{what}: {got} entries, expected {expected}")]
    LengthMismatch {
        /// Which list.
        what: &'static str,
        /// Entries in it.
        got: usize,
        /// Entries expected.
        expected: usize,
    },
    /// A number that is NaN or infinite.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// Which numbers (`"s"`, `"q"`, `"grid"`).
        what: &'static str,
        /// The sample (or grid point) index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Path parameters that do not increase strictly.
    #[error("{what}[{index}] = {value} after {previous}: must increase strictly")]
    NotIncreasing {
        /// `"s"` or `"grid"`.
        what: &'static str,
        /// The offending index.
        index: usize,
        /// Its value.
        value: f64,
        /// The value before it.
        previous: f64,
    },
    /// A grid that does not span the path.
    #[error("the grid spans [{first}, {last}], the path [{start}, {end}]: it must start and end at the path's ends")]
    GridEnds {
        /// First grid point.
        first: f64,
        /// Last grid point.
        last: f64,
        /// The path's first knot.
        start: f64,
        /// The path's last knot.
        end: f64,
    },
    /// A limit that is zero, negative or NaN.
    #[error("{what}[{index}] = {value}: must be > 0 (+inf: no limit)")]
    InvalidLimit {
        /// The field (`"Limits::max_joint_speed"`, `"Limits::max_joint_acceleration"`,
        /// `"RateLimit::max"`).
        what: &'static str,
        /// The joint's index (from 0), or the rate limit's.
        index: usize,
        /// The value given.
        value: f64,
    },
    /// A start or end path speed that is negative or not finite.
    #[error("{what} = {value}: must be finite and ≥ 0")]
    InvalidPathSpeed {
        /// The field.
        what: &'static str,
        /// The value given.
        value: f64,
    },
    /// The start path speed is faster than any from which the limits can be kept.
    #[error(
        "Limits::start_path_speed = {requested}: the limits can be kept from at most {max:.6e}"
    )]
    StartTooFast {
        /// ṡ asked for.
        requested: f64,
        /// The largest admissible ṡ at the start.
        max: f64,
    },
    /// The end path speed cannot be reached within the limits.
    #[error("Limits::end_path_speed = {requested}: no admissible path speed at s = {s} (grid point {index}) leads to it")]
    EndUnreachable {
        /// ṡ asked for.
        requested: f64,
        /// The grid point where the backward pass found no admissible speed.
        index: usize,
        /// Its s.
        s: f64,
    },
    /// Nothing bounds the path speed on a stage (no joint moves there).
    #[error("the path speed is unbounded on [{from}, {to}]: no joint moves there (drop repeated samples)")]
    Unbounded {
        /// Start of the stage.
        from: f64,
        /// End of the stage.
        to: f64,
    },
    /// A stage that starts and ends at rest: it would take forever (two grid points, at
    /// rest at both ends).
    #[error("the path speed is 0 at both ends of the stage [{from}, {to}]: use a finer grid")]
    Stalled {
        /// Start of the stage.
        from: f64,
        /// End of the stage.
        to: f64,
    },
    /// A limit is still exceeded between grid points after the refinement rounds.
    #[error("{limit} is exceeded {:.2e} relative between grid points near s = {s} after {rounds} refinement rounds: raise the grid resolution (more samples, or a subdivided grid)", usage - 1.0)]
    GridTooCoarse {
        /// The limit.
        limit: Limit,
        /// Where.
        s: f64,
        /// The largest usage there (|q̇_j|/v_j, |q̈_j|/a_j or |w|ṡ/max).
        usage: f64,
        /// Refinement rounds run.
        rounds: usize,
    },
    /// No IK at a point of the resolved path between its samples.
    #[error("no IK at s = {s} (phi = {phi:.9} rad): {reason}")]
    Ik {
        /// Path time.
        s: f64,
        /// The interpolated φ there, rad.
        phi: f64,
        /// Why.
        reason: String,
    },
    /// A joint of the resolved path leaves its limits between samples.
    #[error("joint {joint} leaves its limits at s = {s} between the samples")]
    OutsideJointLimits {
        /// Path time.
        s: f64,
        /// The joint (1-based).
        joint: usize,
    },
    /// A sample's joints are not the IK of its pose at its φ (a path that drifts, as the
    /// velocity method's).
    #[error("sample {index}: its joints are {deviation:.3e} rad from the IK of its pose at its phi: retiming needs an exact path (the position or online method)")]
    NotExact {
        /// The sample.
        index: usize,
        /// The largest difference, rad.
        deviation: f64,
    },
    /// The joint spline stays too far from the exact IK even on the finest grid.
    #[error("the joint spline is {error:.3e} rad from the exact IK in the sample interval from s = {s}, cut into {subdivisions} pieces: the path bends too fast for its samples, raise the sample count")]
    InterpolationTooCoarse {
        /// Start of the sample interval.
        s: f64,
        /// The distance there, rad.
        error: f64,
        /// Pieces it was cut into.
        subdivisions: usize,
    },
    /// A resampling rate that is not finite and > 0.
    #[error("a resampling rate of {value} Hz: must be finite and > 0")]
    InvalidRate {
        /// The rate given, Hz.
        value: f64,
    },
    /// The path speed asked for at an end breaks a first-order limit there.
    #[error("{what} = {path_speed}: {limit} would be at {value:.6e} there, over its {max}")]
    EndSpeedOverLimit {
        /// `"Limits::start_path_speed"` or `"Limits::end_path_speed"`.
        what: &'static str,
        /// ṡ asked for.
        path_speed: f64,
        /// The limit broken (a joint's speed or a rate limit).
        limit: Limit,
        /// Its value at that path speed (|q′_j|·ṡ or |w|·ṡ).
        value: f64,
        /// The limit's maximum.
        max: f64,
    },
}

#[cfg(test)]
mod tests;
