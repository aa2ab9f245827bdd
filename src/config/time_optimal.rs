//! `trajectory.timing = "time_optimal"`: the joint limits of `[constraints]` and the keys
//! only this timing reads, into [`RetimeSettings`]; and the errors of
//! [`crate::time_optimal`] under the keys they concern.

use super::{cfg, setting};
use crate::error::{Error, Result};
use crate::time_optimal::{Limit, RetimeSettings, TimingError, TCP_SPEED};
use crate::trajectory::Timing;

/// The keys read only with `timing = "time_optimal"`.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct TimeOptimalKeys {
    /// `trajectory.start_path_speed`.
    pub(super) start_path_speed: Option<f64>,
    /// `trajectory.end_path_speed`.
    pub(super) end_path_speed: Option<f64>,
    /// `constraints.max_tcp_speed`, mm/s.
    pub(super) max_tcp_speed: Option<f64>,
    /// `constraints.max_tcp_angular_speed`, rad/s.
    pub(super) max_tcp_angular_speed: Option<f64>,
    /// `output.rate_hz`.
    pub(super) rate_hz: Option<f64>,
}

/// The settings of a time-optimal timing (`None` for another timing, which must not
/// give the keys only it reads). `speed` and `acceleration` are
/// `constraints.max_joint_speed` and `max_joint_acceleration` as read (7 numbers each,
/// `inf` = no limit; `.1` whether given as 7 numbers), both required here;
/// `timing_line` the line of `trajectory.timing`, for a missing one.
pub(super) fn settings(
    timing: Timing,
    keys: &TimeOptimalKeys,
    speed: Option<([f64; 7], bool)>,
    acceleration: Option<([f64; 7], bool)>,
    timing_line: Option<usize>,
) -> Result<Option<RetimeSettings>> {
    let given = [
        ("trajectory.start_path_speed", keys.start_path_speed),
        ("trajectory.end_path_speed", keys.end_path_speed),
        ("constraints.max_tcp_speed", keys.max_tcp_speed),
        (
            "constraints.max_tcp_angular_speed",
            keys.max_tcp_angular_speed,
        ),
        ("output.rate_hz", keys.rate_hz),
    ];
    if timing != Timing::TimeOptimal {
        if let Some((key, _)) = given.iter().find(|(_, v)| v.is_some()) {
            return Err(cfg(
                *key,
                "read only with trajectory.timing = \"time_optimal\"",
            ));
        }
        return Ok(None);
    }
    let required = |key: &str, v: Option<([f64; 7], bool)>| {
        v.ok_or_else(|| Error::Config {
            file: None,
            line: timing_line,
            key: key.into(),
            reason: "missing: trajectory.timing = \"time_optimal\" needs both \
                     constraints.max_joint_speed (rad/s) and max_joint_acceleration (rad/s²), \
                     one number or 7 (inf = no limit)"
                .into(),
        })
    };
    let speed = required("constraints.max_joint_speed", speed)?;
    let acceleration = required("constraints.max_joint_acceleration", acceleration)?;
    for (key, (v, seven)) in [
        ("constraints.max_joint_speed", speed),
        ("constraints.max_joint_acceleration", acceleration),
    ] {
        if let Some(j) = v.iter().position(|&x| !(x > 0.0)) {
            let key = if seven {
                format!("{key}[{j}]")
            } else {
                key.to_string()
            };
            return Err(setting(&key, v[j], "must be > 0 (inf: no limit)"));
        }
    }
    let (speed, acceleration) = (speed.0, acceleration.0);
    for (key, v) in &given[2..4] {
        if let Some(v) = *v {
            if !(v > 0.0) {
                return Err(setting(key, v, "must be > 0 (inf: no limit)"));
            }
        }
    }
    for (key, v) in &given[..2] {
        if let Some(v) = *v {
            if !(v.is_finite() && v >= 0.0) {
                return Err(setting(key, v, "must be finite and ≥ 0 (0: at rest)"));
            }
        }
    }
    if let Some(r) = keys.rate_hz {
        if !(r.is_finite() && r > 0.0) {
            return Err(setting("output.rate_hz", r, "must be finite and > 0"));
        }
    }
    let mut s = RetimeSettings::new(speed, acceleration);
    s.limits.start_path_speed = keys.start_path_speed.unwrap_or(0.0);
    s.limits.end_path_speed = keys.end_path_speed.unwrap_or(0.0);
    s.max_tcp_speed = keys.max_tcp_speed.filter(|v| v.is_finite());
    s.max_tcp_angular_speed = keys.max_tcp_angular_speed.filter(|v| v.is_finite());
    Ok(Some(s))
}

/// The config key of a [`Limit`] of a retiming, and its unit.
fn limit_key(limit: Limit) -> (String, &'static str) {
    match limit {
        Limit::Speed { joint } => (
            format!("constraints.max_joint_speed[{}]", joint - 1),
            "rad/s",
        ),
        Limit::Acceleration { joint } => (
            format!("constraints.max_joint_acceleration[{}]", joint - 1),
            "rad/s²",
        ),
        Limit::Rate { index } if index == TCP_SPEED => ("constraints.max_tcp_speed".into(), "mm/s"),
        Limit::Rate { .. } => ("constraints.max_tcp_angular_speed".into(), "rad/s"),
    }
}

/// The key of a [`Limits`] field named in a [`TimingError`].
fn field_key(what: &str) -> Option<&'static str> {
    Some(match what {
        "Limits::max_joint_speed" => "constraints.max_joint_speed",
        "Limits::max_joint_acceleration" => "constraints.max_joint_acceleration",
        "Limits::start_path_speed" => "trajectory.start_path_speed",
        "Limits::end_path_speed" => "trajectory.end_path_speed",
        _ => return None,
    })
}

/// A [`TimingError`] under the config key it concerns, with that key's line from `line`;
/// one about the path itself (no IK between samples, a joint leaving its limits) as it is.
pub(super) fn timing_error(te: TimingError, line: &dyn Fn(&str) -> Option<usize>) -> Error {
    let config = |key: &str, reason: String| Error::Config {
        file: None,
        line: line(key),
        key: key.into(),
        reason,
    };
    match te {
        TimingError::InvalidLimit { what, index, value } => {
            let key = match (what, field_key(what)) {
                (_, Some(k)) => format!("{k}[{index}]"),
                _ => limit_key(Limit::Rate { index }).0,
            };
            Error::Setting {
                file: None,
                line: line(&key),
                key,
                value,
                expected: "must be > 0 (inf: no limit)".into(),
            }
        }
        TimingError::InvalidPathSpeed { what, value } => {
            let key = field_key(what).unwrap_or("trajectory");
            Error::Setting {
                file: None,
                line: line(key),
                key: key.into(),
                value,
                expected: "must be finite and ≥ 0".into(),
            }
        }
        TimingError::StartTooFast { requested, max } => config(
            "trajectory.start_path_speed",
            format!(
                "{requested}: the limits can be kept from a path speed of at most {max:.6e} there"
            ),
        ),
        TimingError::EndUnreachable { requested, s, .. } => config(
            "trajectory.end_path_speed",
            format!(
                "{requested}: no admissible path speed at s = {s} leads to it within the limits"
            ),
        ),
        TimingError::EndSpeedOverLimit {
            what,
            path_speed,
            limit,
            value,
            max,
        } => {
            let (key, unit) = limit_key(limit);
            let end = if what == "Limits::start_path_speed" {
                "start"
            } else {
                "end"
            };
            config(
                field_key(what).unwrap_or("trajectory"),
                format!("{path_speed}: at the {end} the path would need {value:.6} {unit}, over {key} = {max} {unit}"),
            )
        }
        TimingError::GridTooCoarse {
            limit,
            s,
            usage,
            rounds,
        } => {
            let (key, _) = limit_key(limit);
            config(
                "trajectory.samples",
                format!(
                    "{key} is exceeded {:.2e} relative between grid points near path time {s} after {rounds} refinement rounds: raise trajectory.samples",
                    usage - 1.0
                ),
            )
        }
        e @ TimingError::InterpolationTooCoarse { .. } => {
            config("trajectory.samples", e.to_string())
        }
        e @ TimingError::NotExact { .. } => config("resolver.method", e.to_string()),
        TimingError::InvalidRate { value } => Error::Setting {
            file: None,
            line: line("output.rate_hz"),
            key: "output.rate_hz".into(),
            value,
            expected: "must be finite and > 0".into(),
        },
        other => Error::Timing(other),
    }
}

/// The settings of a time-optimal retiming from keys given by name (e.g. Python's
/// `Plan.retime(**kw)`): `max_joint_speed` and `max_joint_acceleration` (required: a number
/// or 7, `inf` = no limit), `max_tcp_speed`, `max_tcp_angular_speed`, `start_path_speed`,
/// `end_path_speed` and `rate_hz` (optional). Each is checked as in a config file and
/// named by its config key; another key is an error. Returns the settings and the rate.
///
/// ```
/// let t: toml::Table = toml::from_str("max_joint_speed = 0.5\nmax_joint_acceleration = [1, 1, 1, 1, 1, 1, inf]\nrate_hz = 100").unwrap();
/// let (s, rate) = redres::config::retime_settings(&t).unwrap();
/// assert_eq!((s.limits.max_joint_speed[3], rate), (0.5, Some(100.0)));
/// let t: toml::Table = toml::from_str("max_joint_speed = 0.5").unwrap();
/// let e = redres::config::retime_settings(&t).unwrap_err().to_string();
/// assert!(e.contains("constraints.max_joint_acceleration") && e.contains("missing"), "{e}");
/// ```
pub fn retime_settings(keys: &toml::Table) -> Result<(RetimeSettings, Option<f64>)> {
    const KNOWN: [&str; 7] = [
        "max_joint_speed",
        "max_joint_acceleration",
        "max_tcp_speed",
        "max_tcp_angular_speed",
        "start_path_speed",
        "end_path_speed",
        "rate_hz",
    ];
    if let Some(k) = keys.keys().find(|k| !KNOWN.contains(&k.as_str())) {
        return Err(cfg(
            k.as_str(),
            format!(
                "not a retiming setting (expected one of {})",
                KNOWN.join(", ")
            ),
        ));
    }
    let number = |key: &str, full: &str| -> Result<Option<f64>> {
        match keys.get(key) {
            None => Ok(None),
            Some(v) => v
                .as_float()
                .or_else(|| v.as_integer().map(|i| i as f64))
                .map(Some)
                .ok_or_else(|| cfg(full, format!("expected a number, got {v}"))),
        }
    };
    let joints = |key: &str, unit: &str| -> Result<Option<([f64; 7], bool)>> {
        let full = format!("constraints.{key}");
        keys.get(key)
            .map(|v| super::validate::per_joint(&full, unit, v).map(|a| (a, v.is_array())))
            .transpose()
    };
    let given = TimeOptimalKeys {
        start_path_speed: number("start_path_speed", "trajectory.start_path_speed")?,
        end_path_speed: number("end_path_speed", "trajectory.end_path_speed")?,
        max_tcp_speed: number("max_tcp_speed", "constraints.max_tcp_speed")?,
        max_tcp_angular_speed: number(
            "max_tcp_angular_speed",
            "constraints.max_tcp_angular_speed",
        )?,
        rate_hz: number("rate_hz", "output.rate_hz")?,
    };
    let s = settings(
        Timing::TimeOptimal,
        &given,
        joints("max_joint_speed", "rad/s")?,
        joints("max_joint_acceleration", "rad/s²")?,
        None,
    )?;
    let s = s.ok_or_else(|| cfg("trajectory.timing", "no time-optimal settings"))?;
    Ok((s, given.rate_hz))
}
