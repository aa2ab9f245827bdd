//! Cartesian trajectories through pose waypoints `[x, y, z, roll, pitch, yaw]`.
//!
//! Two kinds (the paper's §5):
//! - [`PathKind::Linear`]: piecewise-linear in each component between waypoints (Case 1's
//!   straight line);
//! - [`PathKind::CubicSpline`]: a natural cubic spline through the waypoints, per component
//!   (Case 3), second derivative zero at both ends.
//!
//! Each of the six components is interpolated independently against time, as the paper
//! does; the RPY angles are therefore interpolated as numbers (no slerp). Sampling returns
//! the pose and its first time derivative at equally spaced times.

use crate::error::{check_all_finite, Error, Result};
use crate::pose::Pose;
use serde::{Deserialize, Serialize};

/// How waypoints are joined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PathKind {
    /// Piecewise linear per component.
    Linear,
    /// Natural cubic spline per component.
    CubicSpline,
}

/// A pose waypoint at a time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Waypoint {
    /// Time, s.
    pub t: f64,
    /// `[x, y, z, roll, pitch, yaw]`, mm and rad.
    pub pose: [f64; 6],
}

/// One sample of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// `[x, y, z, roll, pitch, yaw]` at `t`.
    pub xyz_rpy: [f64; 6],
    /// Time derivative of `xyz_rpy` (mm/s, rad/s).
    pub velocity: [f64; 6],
    /// The pose.
    pub pose: Pose,
}

/// A trajectory: knots, values and (for splines) second derivatives per component.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    kind: PathKind,
    times: Vec<f64>,
    values: Vec<[f64; 6]>,
    /// Second derivatives at the knots (zero for linear).
    second: Vec<[f64; 6]>,
}

impl Trajectory {
    /// A trajectory through `waypoints` (at least 2, times finite and strictly increasing,
    /// poses finite).
    ///
    /// ```
    /// use redres::trajectory::{PathKind, Trajectory, Waypoint};
    /// let w = |t, x| Waypoint { t, pose: [x, 10.0, 10.0, 0.0, 0.0, 0.0] };
    /// let tr = Trajectory::new(PathKind::CubicSpline, &[w(0.0, 30.0), w(1.0, 35.0), w(2.0, 30.0)]).unwrap();
    /// let (p, _) = tr.evaluate(1.0);
    /// assert!((p[0] - 35.0).abs() < 1e-12);
    /// ```
    pub fn new(kind: PathKind, waypoints: &[Waypoint]) -> Result<Self> {
        if waypoints.len() < 2 {
            return Err(Error::TooFewWaypoints {
                got: waypoints.len(),
            });
        }
        for (i, w) in waypoints.iter().enumerate() {
            check_all_finite("waypoint pose", &w.pose).map_err(|e| Error::Waypoint {
                index: i,
                t: w.t,
                source: Box::new(e),
            })?;
            if !w.t.is_finite() {
                return Err(Error::NonFinite {
                    what: "Waypoint::t",
                    index: i,
                    value: w.t,
                });
            }
            if i > 0 && !(w.t > waypoints[i - 1].t) {
                return Err(Error::NotIncreasing {
                    what: "Waypoint::t",
                    index: i,
                    value: w.t,
                    previous: waypoints[i - 1].t,
                });
            }
        }
        let times: Vec<f64> = waypoints.iter().map(|w| w.t).collect();
        let values: Vec<[f64; 6]> = waypoints.iter().map(|w| w.pose).collect();
        let second = match kind {
            PathKind::Linear => vec![[0.0; 6]; values.len()],
            PathKind::CubicSpline => natural_second_derivatives(&times, &values),
        };
        Ok(Trajectory {
            kind,
            times,
            values,
            second,
        })
    }

    /// The kind of interpolation.
    #[must_use]
    pub fn kind(&self) -> PathKind {
        self.kind
    }

    /// First and last knot times.
    #[must_use]
    pub fn time_span(&self) -> (f64, f64) {
        (self.times[0], self.times[self.times.len() - 1])
    }

    /// The waypoints.
    #[must_use]
    pub fn waypoints(&self) -> Vec<Waypoint> {
        self.times
            .iter()
            .zip(&self.values)
            .map(|(&t, &pose)| Waypoint { t, pose })
            .collect()
    }

    /// Value and time derivative at `t` (clamped to the time span).
    #[must_use]
    pub fn evaluate(&self, t: f64) -> ([f64; 6], [f64; 6]) {
        let (t0, t1) = self.time_span();
        let t = t.clamp(t0, t1);
        // Segment index: last knot ≤ t, at most n − 2.
        let n = self.times.len();
        let seg = match self.times.partition_point(|&k| k <= t) {
            0 => 0,
            p => (p - 1).min(n - 2),
        };
        let (ta, tb) = (self.times[seg], self.times[seg + 1]);
        let h = tb - ta;
        let (a, b) = ((tb - t) / h, (t - ta) / h);
        let (ya, yb) = (&self.values[seg], &self.values[seg + 1]);
        let (ma, mb) = (&self.second[seg], &self.second[seg + 1]);
        let mut val = [0.0; 6];
        let mut der = [0.0; 6];
        for c in 0..6 {
            val[c] = a * ya[c]
                + b * yb[c]
                + ((a * a * a - a) * ma[c] + (b * b * b - b) * mb[c]) * h * h / 6.0;
            der[c] = (yb[c] - ya[c]) / h
                + (-(3.0 * a * a - 1.0) * ma[c] + (3.0 * b * b - 1.0) * mb[c]) * h / 6.0;
        }
        (val, der)
    }

    /// `count` ≥ 2 samples equally spaced in time over the whole span, ends included.
    pub fn sample(&self, count: usize) -> Result<Vec<Sample>> {
        if count < 2 {
            return Err(Error::TooFewSamples { got: count });
        }
        let (t0, t1) = self.time_span();
        (0..count)
            .map(|i| {
                let t = if i + 1 == count {
                    t1
                } else {
                    t0 + (t1 - t0) * i as f64 / (count - 1) as f64
                };
                let (xyz_rpy, velocity) = self.evaluate(t);
                let pose = Pose::from_xyz_rpy(xyz_rpy).map_err(|e| Error::Waypoint {
                    index: i,
                    t,
                    source: Box::new(e),
                })?;
                Ok(Sample {
                    t,
                    xyz_rpy,
                    velocity,
                    pose,
                })
            })
            .collect()
    }
}

/// Second derivatives of the natural cubic spline (M₀ = M_n = 0) through `(t, y)`, for each
/// of the six components: the tridiagonal system solved by the Thomas algorithm.
fn natural_second_derivatives(t: &[f64], y: &[[f64; 6]]) -> Vec<[f64; 6]> {
    let n = t.len();
    let mut m = vec![[0.0; 6]; n];
    if n < 3 {
        return m;
    }
    // Interior equations i = 1..n−2:
    // h_{i−1} M_{i−1} + 2(h_{i−1} + h_i) M_i + h_i M_{i+1} = 6(Δ_i − Δ_{i−1}).
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    for c in 0..6 {
        let k = n - 2;
        let mut diag = vec![0.0; k];
        let mut upper = vec![0.0; k];
        let mut rhs = vec![0.0; k];
        for j in 0..k {
            let i = j + 1;
            diag[j] = 2.0 * (h[i - 1] + h[i]);
            upper[j] = h[i];
            rhs[j] = 6.0 * ((y[i + 1][c] - y[i][c]) / h[i] - (y[i][c] - y[i - 1][c]) / h[i - 1]);
        }
        // Forward sweep (lower[j] = h[j] for row j, j ≥ 1).
        for j in 1..k {
            let w = h[j] / diag[j - 1];
            diag[j] -= w * upper[j - 1];
            rhs[j] -= w * rhs[j - 1];
        }
        let mut x = vec![0.0; k];
        x[k - 1] = rhs[k - 1] / diag[k - 1];
        for j in (0..k - 1).rev() {
            x[j] = (rhs[j] - upper[j] * x[j + 1]) / diag[j];
        }
        for j in 0..k {
            m[j + 1][c] = x[j];
        }
    }
    m
}
