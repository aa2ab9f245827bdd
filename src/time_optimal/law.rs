//! The result of a time-optimal parameterisation: the path speed on the grid, the time law
//! s(t) it implies (s̈ constant on each stage), which limit binds where, and sampling at any
//! time.

use super::spline::{JointPath, PathPoint};
use serde::Serialize;

/// A limit of a time-optimal parameterisation: a joint's, or a [`RateLimit`](super::RateLimit).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Limit {
    /// The speed limit of `joint` (1-based).
    Speed {
        /// The joint (1-based).
        joint: usize,
    },
    /// The acceleration limit of `joint` (1-based).
    Acceleration {
        /// The joint (1-based).
        joint: usize,
    },
    /// The rate limit `index` (from 0) of those given to
    /// [`parameterize_with`](super::parameterize_with).
    Rate {
        /// Its index in the list (from 0).
        index: usize,
    },
}

impl std::fmt::Display for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Limit::Speed { joint } => write!(f, "joint {joint}'s speed limit"),
            Limit::Acceleration { joint } => write!(f, "joint {joint}'s acceleration limit"),
            Limit::Rate { index } => write!(f, "rate limit {index}"),
        }
    }
}

/// The limit closest to binding on one stage, and how close.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StageLimit {
    /// The limit with the largest usage on the stage.
    pub limit: Limit,
    /// Its largest |q̇_j|/v_j or |q̈_j|/a_j over the stage (1: active).
    pub usage: f64,
}

/// The path parameter and its time derivatives at one time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PathState {
    /// Time from the start, s.
    pub t: f64,
    /// Path parameter.
    pub s: f64,
    /// ds/dt.
    pub sdot: f64,
    /// d²s/dt² (that of the stage holding t; at a grid point, the stage after it).
    pub sddot: f64,
}

/// The time-optimal time law on a grid: ṡ at each grid point, s̈ constant on each stage.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeLaw {
    /// The grid s₀ < … < s_N.
    pub s: Vec<f64>,
    /// ṡ at each grid point.
    pub sdot: Vec<f64>,
    /// s̈ on each stage [s_i, s_{i+1}] (N numbers): (ṡ_{i+1}² − ṡ_i²)/(2Δ_i).
    pub sddot: Vec<f64>,
    /// The time at each grid point, from t₀ = 0: t_{i+1} = t_i + 2Δ_i/(ṡ_i + ṡ_{i+1}).
    pub t: Vec<f64>,
    /// The limit closest to binding on each stage.
    pub binding: Vec<StageLimit>,
    /// Refinement rounds run (cuts added between grid points; 0: none were needed).
    pub rounds: usize,
}

impl TimeLaw {
    /// The duration, s.
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// s, ṡ and s̈ at time `t` (clamped to [0, duration]): on stage i, s̈ = s̈_i is constant,
    /// so s = s_i + ṡ_i·τ + s̈_i·τ²/2 with τ = t − t_i.
    #[must_use]
    pub fn state_at(&self, t: f64) -> PathState {
        let n = self.t.len();
        let t = if t.is_nan() {
            0.0
        } else {
            t.clamp(0.0, self.duration())
        };
        let i = match self.t.partition_point(|&x| x <= t) {
            0 => 0,
            p => (p - 1).min(n - 2),
        };
        let u = self.sddot[i];
        if t >= self.t[i + 1] {
            // The end (t within the last stage otherwise).
            return PathState {
                t,
                s: self.s[i + 1],
                sdot: self.sdot[i + 1],
                sddot: u,
            };
        }
        let tau = t - self.t[i];
        let s =
            (self.s[i] + self.sdot[i] * tau + 0.5 * u * tau * tau).clamp(self.s[i], self.s[i + 1]);
        let sdot = (self.sdot[i] + u * tau).max(0.0);
        PathState {
            t,
            s,
            sdot,
            sddot: u,
        }
    }

    /// The time at which the path reaches `s` (clamped to the grid's span): on stage i,
    /// ṡ(s)² = ṡ_i² + 2s̈_i(s − s_i) and t = t_i + 2(s − s_i)/(ṡ_i + ṡ(s)).
    #[must_use]
    pub fn time_at(&self, s: f64) -> f64 {
        let n = self.s.len();
        let s = if s.is_nan() {
            self.s[0]
        } else {
            s.clamp(self.s[0], self.s[n - 1])
        };
        let i = match self.s.partition_point(|&x| x <= s) {
            0 => 0,
            p => (p - 1).min(n - 2),
        };
        let d = s - self.s[i];
        if d <= 0.0 {
            return self.t[i];
        }
        if s >= self.s[i + 1] {
            return self.t[i + 1];
        }
        let v = (self.sdot[i] * self.sdot[i] + 2.0 * self.sddot[i] * d)
            .max(0.0)
            .sqrt();
        let mean = self.sdot[i] + v;
        if mean > 0.0 {
            (self.t[i] + 2.0 * d / mean).min(self.t[i + 1])
        } else {
            self.t[i]
        }
    }

    /// The states at t = 0, dt, 2dt, … and at the duration (the last step shorter, or up to
    /// 1e-9·dt longer). `dt` must be finite and > 0 (else only the two ends are returned).
    #[must_use]
    pub fn resample(&self, dt: f64) -> Vec<PathState> {
        let total = self.duration();
        let steps = if dt.is_finite() && dt > 0.0 {
            // A last step under 1e-9·dt is merged into the one before.
            ((total / dt) - 1e-9).ceil().max(1.0) as usize
        } else {
            1
        };
        (0..=steps)
            .map(|k| {
                let t = if k == steps { total } else { k as f64 * dt };
                self.state_at(t)
            })
            .collect()
    }
}

/// q, q̇ and q̈ of every joint at one time.
#[derive(Debug, Clone, PartialEq)]
pub struct JointState {
    /// The time and path state.
    pub state: PathState,
    /// Joint values, rad.
    pub q: Vec<f64>,
    /// q̇ = q′·ṡ, rad/s.
    pub dq: Vec<f64>,
    /// q̈ = q′·s̈ + q″·ṡ², rad/s².
    pub ddq: Vec<f64>,
}

impl JointPath {
    /// q, q̇, q̈ of the path at a path state (the chain rule on the spline).
    #[must_use]
    pub fn joint_state(&self, state: PathState) -> JointState {
        let PathPoint { q, dq: d1, ddq: d2 } = self.evaluate(state.s);
        let dq = d1.iter().map(|d| d * state.sdot).collect();
        let ddq = d1
            .iter()
            .zip(&d2)
            .map(|(d1, d2)| d1 * state.sddot + d2 * state.sdot * state.sdot)
            .collect();
        JointState { state, q, dq, ddq }
    }
}
