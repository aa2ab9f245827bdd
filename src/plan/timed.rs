//! A run retimed time-optimally (`trajectory.timing = "time_optimal"`, or
//! [`retime`] after the fact): the resolved path's fastest timing within the limits
//! ([`crate::time_optimal::retime`]), its rows (one per sample, or at `output.rate_hz`),
//! and what `trajectory.csv`, `joint_trajectory.json`, `summary.json` and the figures
//! take from it.

use super::PlanResult;
use crate::config::{self, Plan};
use crate::error::{Error, Result};
use crate::joint_trajectory::{JointDerivatives, JointTrajectory};
use crate::resolver::Resolution;
use crate::time_optimal::{limit_name, Knot, Limits, RetimeSettings, Retimed, TimedSample, ACTIVE};
use crate::trajectory::{Sample, Timing};
use rayon::prelude::*;
use serde_json::json;
use std::borrow::Cow;
use std::fmt::Write as _;

/// The most rows a resampling may write.
const MAX_ROWS: f64 = 1e7;

/// A retimed run: the time law and the rows written.
#[derive(Debug, Clone)]
pub struct TimedRun {
    /// The resolved path and its time-optimal time law.
    pub retimed: Retimed,
    /// The output rows: one per trajectory sample, or at `rate_hz`.
    pub rows: Vec<TimedSample>,
    /// The resampling rate, Hz (`None`: the samples).
    pub rate_hz: Option<f64>,
    /// Wall time of the retiming and the rows, s.
    pub seconds: f64,
}

/// The knots of a resolution: each sample's path time, φ and joints.
fn knots(samples: &[Sample], res: &Resolution) -> Vec<Knot> {
    samples
        .iter()
        .zip(&res.samples)
        .map(|(s, r)| Knot {
            tau: s.time_scale.tau,
            phi: r.phi,
            joints: r.joints,
        })
        .collect()
}

/// Retime the resolved path of `plan` (its robot and trajectory) under `settings`, with
/// rows at the samples or at `rate_hz`. Errors are the core's ([`Error::Timing`]).
pub fn retime_resolution(
    plan: &Plan,
    samples: &[Sample],
    res: &Resolution,
    settings: &RetimeSettings,
    rate_hz: Option<f64>,
) -> Result<TimedRun> {
    let clock = std::time::Instant::now();
    let retimed = crate::time_optimal::retime(
        &plan.robot,
        &plan.trajectory,
        res.branch,
        &knots(samples, res),
        settings,
    )?;
    let rows = match rate_hz {
        Some(r) => {
            if retimed.duration() * r > MAX_ROWS {
                return Err(Error::Setting {
                    file: None,
                    line: None,
                    key: "output.rate_hz".into(),
                    value: r,
                    expected: format!(
                        "gives more than 10⁷ rows over the {:.3} s of the time-optimal timing",
                        retimed.duration()
                    ),
                });
            }
            retimed.resample(r)?
        }
        None => retimed.at_samples(),
    };
    Ok(TimedRun {
        retimed,
        rows,
        rate_hz,
        seconds: clock.elapsed().as_secs_f64(),
    })
}

/// `plan` and `run` retimed under `settings` (rows at `rate_hz`, or at the samples): the
/// plan's timing becomes `"time_optimal"` (its joint limits those of `settings`), the run
/// keeps its resolution and gains the time law. Errors name the config keys.
pub fn retime(
    plan: &Plan,
    run: &PlanResult,
    settings: RetimeSettings,
    rate_hz: Option<f64>,
) -> Result<(Plan, PlanResult)> {
    let mut p = plan.clone();
    p.trajectory = p.trajectory.clone().with_timing(Timing::TimeOptimal);
    let timed = retime_resolution(&p, &run.samples, &run.resolution, &settings, rate_hz)
        .map_err(config::field_error_to_key)?;
    p.time_optimal = Some(settings);
    p.output.rate_hz = rate_hz;
    let mut r = run.clone();
    r.timed = Some(timed);
    Ok((p, r))
}

/// The duration of the time-optimal timing of the path that `plan` resolves without its
/// joint speed and acceleration limits, under those limits (+∞ where none): for the
/// error that says the limits cannot be kept in the path's own time. `None` if that path
/// or its timing cannot be found.
pub(super) fn time_optimal_duration(plan: &Plan, samples: &[Sample]) -> Option<f64> {
    let qp = &plan.settings.qp;
    let (speed, acc) = (qp.max_joint_speed, qp.max_joint_acceleration);
    let free = plan
        .settings
        .modified(|s| {
            s.qp.max_joint_speed = None;
            s.qp.max_joint_acceleration = None;
        })
        .ok()?;
    let res = crate::resolver::resolve(&plan.robot, samples, &free, &|| {}).ok()?;
    let settings = RetimeSettings::new(
        speed.unwrap_or([f64::INFINITY; 7]),
        acc.unwrap_or([f64::INFINITY; 7]),
    );
    let retimed = crate::time_optimal::retime(
        &plan.robot,
        &plan.trajectory,
        res.branch,
        &knots(samples, &res),
        &settings,
    )
    .ok()?;
    Some(retimed.duration())
}

/// `trajectory.csv` of a retimed run: the columns of [`super::trajectory_csv`], then
/// `s,sdot,sddot` (the path time and its rates); dq, ddq from the time law.
pub(super) fn timed_csv(timed: &TimedRun) -> String {
    let mut s = String::from(
        "t,phi,q1,q2,q3,q4,q5,q6,q7,manipulability,singular_index,pos_err,rot_err,\
         dq1,dq2,dq3,dq4,dq5,dq6,dq7,ddq1,ddq2,ddq3,ddq4,ddq5,ddq6,ddq7,s,sdot,sddot\n",
    );
    const ROWS: usize = 128;
    let chunks: Vec<String> = timed
        .rows
        .par_chunks(ROWS)
        .map(|rows| {
            let mut s = String::with_capacity(rows.len() * 640);
            for r in rows {
                let _ = write!(s, "{},{}", r.state.t, r.phi);
                for q in r.joints {
                    let _ = write!(s, ",{q}");
                }
                let omega = r.manipulability;
                let _ = write!(
                    s,
                    ",{},{},{},{}",
                    omega,
                    crate::jacobian::singular_index(omega),
                    r.pos_err,
                    r.rot_err
                );
                for v in r.dq.iter().chain(&r.ddq) {
                    let _ = write!(s, ",{v}");
                }
                let _ = writeln!(s, ",{},{},{}", r.state.s, r.state.sdot, r.state.sddot);
            }
            s
        })
        .collect();
    s.extend(chunks);
    s
}

/// `joint_trajectory.json` of a retimed run: one point per row.
pub(super) fn timed_joint_trajectory(timed: &TimedRun) -> Result<JointTrajectory> {
    let rows = &timed.rows;
    let t: Vec<f64> = rows.iter().map(|r| r.state.t).collect();
    let q: Vec<[f64; 7]> = rows.iter().map(|r| r.joints).collect();
    let d = JointDerivatives {
        velocities: rows.iter().map(|r| r.dq).collect(),
        accelerations: rows.iter().map(|r| r.ddq).collect(),
    };
    Ok(JointTrajectory::new(&t, &q, &d)?)
}

/// `summary.json`'s `time_optimal`: the duration, the uniform one beside it, the limits,
/// the grid, and which limit binds where (`binding`: the stretches of consecutive stages
/// where the same limit is active, within 1 %, or none; `binding_time`: seconds per limit;
/// `active_fraction`: the share of the duration with some limit active).
#[must_use]
pub fn time_optimal_json(timed: &TimedRun) -> serde_json::Value {
    let r = &timed.retimed;
    let law = &r.law;
    let st = &r.settings;
    let l: &Limits = &st.limits;
    let finite =
        |v: &[f64]| -> Vec<Option<f64>> { v.iter().map(|x| x.is_finite().then_some(*x)).collect() };
    let mut segments: Vec<serde_json::Value> = Vec::new();
    let mut time: std::collections::BTreeMap<String, f64> = Default::default();
    let mut active = 0.0;
    let mut i = 0;
    let n = law.binding.len();
    while i < n {
        let key = |k: usize| {
            let b = law.binding[k];
            (b.usage >= ACTIVE).then_some(b.limit)
        };
        let here = key(i);
        let mut j = i + 1;
        while j < n && key(j) == here {
            j += 1;
        }
        let dt = law.t[j] - law.t[i];
        let name = here.map_or_else(|| "none".to_string(), limit_name);
        if here.is_some() {
            active += dt;
        }
        *time.entry(name.clone()).or_default() += dt;
        segments.push(json!({
            "limit": name,
            "from_t": law.t[i],
            "to_t": law.t[j],
            "from_s": law.s[i],
            "to_s": law.s[j],
        }));
        i = j;
    }
    json!({
        "duration": r.duration(),
        "uniform_duration": r.uniform_duration(),
        "path_duration": law.s[law.s.len() - 1] - law.s[0],
        "limits": {
            "max_joint_speed": finite(&l.max_joint_speed),
            "max_joint_acceleration": finite(&l.max_joint_acceleration),
            "max_tcp_speed": st.max_tcp_speed,
            "max_tcp_angular_speed": st.max_tcp_angular_speed,
            "start_path_speed": l.start_path_speed,
            "end_path_speed": l.end_path_speed,
        },
        "grid_points": law.s.len(),
        "max_subdivisions": r.subdivisions.iter().copied().max().unwrap_or(1),
        "refinement_rounds": law.rounds,
        "interpolation_error": r.interpolation_error,
        "rate_hz": timed.rate_hz,
        "rows": timed.rows.len(),
        "active_fraction": active / r.duration(),
        "binding_time": time,
        "binding": segments,
    })
}

/// What the figures draw of a run: the samples, the resolution and the waypoint times,
/// in the time of the run's time law (retimed: each sample at its new time).
#[must_use]
pub fn figure_inputs<'a>(
    plan: &Plan,
    run: &'a PlanResult,
) -> (Cow<'a, [Sample]>, Cow<'a, Resolution>, Vec<f64>) {
    let knots: Vec<f64> = plan.trajectory.waypoints().iter().map(|w| w.t).collect();
    let Some(timed) = &run.timed else {
        return (
            Cow::Borrowed(&run.samples),
            Cow::Borrowed(&run.resolution),
            knots,
        );
    };
    let law = &timed.retimed.law;
    let mut samples = run.samples.clone();
    let mut res = run.resolution.clone();
    for (s, r) in samples.iter_mut().zip(res.samples.iter_mut()) {
        let t = law.time_at(s.time_scale.tau);
        s.t = t;
        r.t = t;
    }
    let knots = knots.iter().map(|&k| law.time_at(k)).collect();
    (Cow::Owned(samples), Cow::Owned(res), knots)
}
