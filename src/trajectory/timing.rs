//! Time scaling: the trajectory is x(t) = path(τ(t)), with the path parametrised by its own
//! time τ (the waypoint or row times) and a time law τ(t) over the same span [t₀, t₁].
//!
//! - [`Timing::AsGiven`]: τ = t (the path's own timing; speed jumps at the ends);
//! - [`Timing::RestToRest`]: τ = t₀ + T·s(u), u = (t − t₀)/T, T = t₁ − t₀, with the quintic
//!   s(u) = 10u³ − 15u⁴ + 6u⁵: s(0) = 0, s(1) = 1, s′ = s″ = 0 at both ends, so velocity and
//!   acceleration are zero at both ends whatever the path (the path then passes its waypoint
//!   k at t = τ⁻¹(t_k), not at t_k). Peak speed factor s′(½) = 15/8;
//! - [`Timing::TimeOptimal`]: τ = t while the path is sampled and resolved; the fastest
//!   time law within joint (and TCP) limits is then found from the resolved joint path
//!   ([`crate::time_optimal::retime`]), so it is not a function of τ alone.

use serde::{Deserialize, Serialize};

/// How time runs along the path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Timing {
    /// τ = t: the path's own times.
    #[default]
    AsGiven,
    /// A quintic time law over the whole span: zero velocity and acceleration at both ends.
    RestToRest,
    /// The path's own times for sampling and resolving ([`Timing::scale`] as
    /// [`Timing::AsGiven`]); the output is retimed afterwards, time-optimally
    /// ([`crate::time_optimal::retime`]).
    TimeOptimal,
}

/// τ(t) and its first two time derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimeScale {
    /// Path time τ, s.
    pub tau: f64,
    /// dτ/dt (unitless).
    pub rate: f64,
    /// d²τ/dt², 1/s.
    pub acceleration: f64,
}

impl Timing {
    /// τ(t), dτ/dt, d²τ/dt² for `t` in the span `[t0, t1]` (t1 > t0).
    ///
    /// ```
    /// use redres::trajectory::Timing;
    /// let s = Timing::RestToRest.scale(0.0, 10.0, 10.0);
    /// assert_eq!((s.tau, s.rate, s.acceleration), (10.0, 0.0, 0.0));
    /// let mid = Timing::RestToRest.scale(0.0, 10.0, 5.0);
    /// assert!((mid.tau - 5.0).abs() < 1e-15 && (mid.rate - 1.875).abs() < 1e-15);
    /// ```
    #[must_use]
    pub fn scale(self, t0: f64, t1: f64, t: f64) -> TimeScale {
        match self {
            Timing::AsGiven | Timing::TimeOptimal => TimeScale {
                tau: t,
                rate: 1.0,
                acceleration: 0.0,
            },
            Timing::RestToRest => {
                let big_t = t1 - t0;
                let u = (t - t0) / big_t;
                let v = 1.0 - u;
                let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
                // Exact at the ends: τ(t₁) = t₁ (the last sample lands on the last knot).
                let tau = if t == t1 { t1 } else { t0 + big_t * s };
                TimeScale {
                    tau,
                    rate: 30.0 * u * u * v * v,
                    acceleration: 60.0 * u * v * (v - u) / big_t,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_derivatives_match_finite_differences() {
        let (t0, t1) = (2.0, 7.0);
        let h = 1e-5;
        for i in 1..50 {
            let t = t0 + (t1 - t0) * i as f64 / 50.0;
            let s = |t| Timing::RestToRest.scale(t0, t1, t);
            let d = (s(t + h).tau - s(t - h).tau) / (2.0 * h);
            let dd = (s(t + h).rate - s(t - h).rate) / (2.0 * h);
            assert!((d - s(t).rate).abs() < 1e-8, "{t}");
            assert!((dd - s(t).acceleration).abs() < 1e-8, "{t}");
        }
        let end = Timing::RestToRest.scale(t0, t1, t0);
        assert_eq!((end.tau, end.rate, end.acceleration), (t0, 0.0, 0.0));
    }
}
