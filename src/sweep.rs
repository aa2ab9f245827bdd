//! Weight sweeps: one plan per value of one weight, each summarised by its mean ω and its
//! joint travel, with the velocity method on the same config as a reference point
//! (`redres sweep`).
//!
//! The plans run in parallel (rayon, one task per value); each result depends only on its
//! own settings, so the table is the same whatever the thread count.
//!
//! ```no_run
//! use redres::{config, sweep};
//! let p = config::load(std::path::Path::new("configs/case3.toml"))?;
//! let s = sweep::run(&p, "travel", &[0.0, 1e-3])?;
//! println!("{}", sweep::csv(&s));
//! # Ok::<(), redres::Error>(())
//! ```

use crate::config::Plan;
use crate::error::{Error, Result};
use crate::resolver::{Method, Resolution};
use rayon::prelude::*;
use std::fmt::Write as _;

/// The weights a sweep can vary (`[weights]` keys).
pub const WEIGHTS: [&str; 4] = ["manipulability", "travel", "theta2_hold", "smoothness"];

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    /// The weight's value (`None`: the velocity-method reference).
    pub value: Option<f64>,
    /// Mean ω over the samples, mm³.
    pub omega_mean: f64,
    /// Smallest ω, mm³.
    pub omega_min: f64,
    /// Joint travel Σ_i Σ_j |Δθ_ij| (wrapped), rad.
    pub travel: f64,
    /// Largest position error, mm (the velocity method drifts).
    pub max_pos_err: f64,
}

/// The result of [`run`].
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// The weight swept.
    pub weight: String,
    /// One point per value, in the order given.
    pub points: Vec<SweepPoint>,
    /// The velocity method on the same config.
    pub baseline: SweepPoint,
}

/// Joint travel Σ_i Σ_j |Δθ_ij| of a resolution, rad.
#[must_use]
pub fn joint_travel(res: &Resolution) -> f64 {
    crate::resolver::joint_travel(&res.samples)
}

fn point(value: Option<f64>, res: &Resolution) -> SweepPoint {
    SweepPoint {
        value,
        omega_mean: res.verification.omega_mean,
        omega_min: res.verification.omega_min,
        travel: joint_travel(res),
        max_pos_err: res.verification.max_pos_err,
    }
}

/// Plan `plan` (position method) once per value of the weight `weight` (one of
/// [`WEIGHTS`]), and once with the velocity method. Errors name the weight and value.
pub fn run(plan: &Plan, weight: &str, values: &[f64]) -> Result<Sweep> {
    if !WEIGHTS.contains(&weight) {
        return Err(Error::Config {
            file: None,
            line: None,
            key: format!("weights.{weight}"),
            reason: format!("not a weight to sweep: use one of {}", WEIGHTS.join(", ")),
        });
    }
    if values.is_empty() {
        return Err(Error::Config {
            file: None,
            line: None,
            key: format!("weights.{weight}"),
            reason: "no values to sweep".into(),
        });
    }
    let with = |m: Method, v: Option<f64>| -> Result<Plan> {
        let mut p = plan.clone();
        p.settings = p.settings.modified(|s| {
            s.method = m;
            if let Some(v) = v {
                match weight {
                    "manipulability" => s.weights.manipulability = v,
                    "travel" => s.weights.travel = v,
                    "theta2_hold" => s.weights.theta2_hold = v,
                    _ => s.weights.smoothness = v,
                }
            }
        })?;
        Ok(p)
    };
    let runs: Vec<Result<SweepPoint>> = values
        .par_iter()
        .map(|&v| {
            let p = with(Method::Position, Some(v))?;
            let r = crate::plan::run(&p, &|| {}).map_err(|e| Error::Config {
                file: None,
                line: None,
                key: format!("weights.{weight} = {v}"),
                reason: e.to_string(),
            })?;
            Ok(point(Some(v), &r.resolution))
        })
        .collect();
    let points = runs.into_iter().collect::<Result<Vec<_>>>()?;
    let b = crate::plan::run(&with(Method::Velocity, None)?, &|| {})?;
    Ok(Sweep {
        weight: weight.to_string(),
        points,
        baseline: point(None, &b.resolution),
    })
}

/// `sweep.csv`: `method,<weight>,omega_mean,omega_min,joint_travel,max_pos_err`, one row per
/// value, then the velocity reference (weight column empty).
#[must_use]
pub fn csv(s: &Sweep) -> String {
    let mut out = format!(
        "method,{},omega_mean,omega_min,joint_travel,max_pos_err\n",
        s.weight
    );
    for p in s.points.iter().chain(std::iter::once(&s.baseline)) {
        let (m, v) = match p.value {
            Some(v) => ("position", v.to_string()),
            None => ("velocity", String::new()),
        };
        let _ = writeln!(
            out,
            "{m},{v},{},{},{},{}",
            p.omega_mean, p.omega_min, p.travel, p.max_pos_err
        );
    }
    out
}
