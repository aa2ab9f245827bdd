//! The limit curves of a path: at each s, the largest path speed ṡ each kind of limit
//! admits on its own (the "maximum velocity curve" of the TOPP literature).

use super::check::rate_squared;
use super::spline::JointPath;
use super::toppra::{project, Row};
use super::{Limits, RateLimit, TimingError};

/// The largest ṡ each limit admits at each s ([`limit_curves`]); +∞ where it does not bound ṡ.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitCurves {
    /// The path parameters.
    pub s: Vec<f64>,
    /// min over the joints of v_j/|q′_j(s)|.
    pub speed: Vec<f64>,
    /// The largest ṡ for which some s̈ keeps every |q′_j·s̈ + q″_j·ṡ²| ≤ a_j.
    pub acceleration: Vec<f64>,
    /// max/|w(s)| of each rate limit (one list per limit, in order).
    pub rates: Vec<Vec<f64>>,
}

/// The limit curves of `path` under `limits` and `rates` at each of `s`.
///
/// ```
/// use redres::time_optimal::{limit_curves, JointPath, Limits};
/// // q = s²: q′ = 2s, q″ = 2; at most 1 rad/s and 2 rad/s².
/// let s: Vec<f64> = (0..=20).map(|k| k as f64 / 20.0).collect();
/// let q: Vec<[f64; 1]> = s.iter().map(|&s| [s * s]).collect();
/// let path = JointPath::new(&s, &q).unwrap();
/// let c = limit_curves(&path, &Limits::new(vec![1.0], vec![2.0]), &[], &[0.5]).unwrap();
/// assert!((c.speed[0] - 1.0).abs() < 1e-3); // 1 / |q′(0.5)|
/// assert!(c.acceleration[0].is_infinite()); // s̈ < 0 cancels q″ṡ² at any ṡ
/// ```
pub fn limit_curves(
    path: &JointPath,
    limits: &Limits,
    rates: &[RateLimit<'_>],
    s: &[f64],
) -> Result<LimitCurves, TimingError> {
    limits.validate(path.dof())?;
    let mut out = LimitCurves {
        s: s.to_vec(),
        speed: Vec::with_capacity(s.len()),
        acceleration: Vec::with_capacity(s.len()),
        rates: vec![Vec::with_capacity(s.len()); rates.len()],
    };
    let mut rows = Vec::with_capacity(2 * path.dof() + 1);
    for &si in s {
        let p = path.evaluate(si);
        let mut speed = f64::INFINITY;
        rows.clear();
        rows.push(Row {
            p: 0.0,
            r: -1.0,
            b: 0.0,
        });
        for j in 0..path.dof() {
            let (d1, d2) = (p.dq[j], p.ddq[j]);
            if d1 != 0.0 {
                speed = speed.min(limits.max_joint_speed[j] / d1.abs());
            }
            let a = limits.max_joint_acceleration[j];
            if a.is_finite() {
                rows.push(Row { p: d1, r: d2, b: a });
                rows.push(Row {
                    p: -d1,
                    r: -d2,
                    b: a,
                });
            }
        }
        out.speed.push(speed);
        let x = project(&rows).map_or(0.0, |(_, hi)| hi);
        out.acceleration.push(x.max(0.0).sqrt());
        for (k, r) in rates.iter().enumerate() {
            let w = rate_squared(r, si)?.sqrt();
            out.rates[k].push(if w > 0.0 { r.max / w } else { f64::INFINITY });
        }
    }
    Ok(out)
}
