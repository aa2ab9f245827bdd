//! Where a config error is: the TOML key of a Rust field, the line of a key, the key at
//! a parse error.

use crate::error::Error;
use crate::resolver::SettingField;
use crate::resolver::{RateKind, ResolveError};
use crate::trajectory::TrajectoryError;
use std::path::Path;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// The config key of a settings field (`ResolverSettings::grid` → `candidates.count`);
/// `None` for a field no config sets (the online resolver's reference sample count).
///
/// ```
/// use redres::config::key_of_field;
/// use redres::resolver::SettingField;
/// assert_eq!(key_of_field(SettingField::MaxJointSpeed), Some("constraints.max_joint_speed"));
/// assert_eq!(key_of_field(SettingField::OnlineReferenceSamples), None);
/// ```
#[must_use]
pub fn key_of_field(field: SettingField) -> Option<&'static str> {
    // Exhaustive, no wildcard: a new field does not compile until it has its key (or
    // `None`).
    Some(match field {
        SettingField::Grid => "candidates.count",
        SettingField::SingularMargin => "candidates.singular_margin",
        SettingField::MinManipulability => "candidates.min_manipulability",
        SettingField::MinManipulabilityFraction => "candidates.min_manipulability_fraction",
        SettingField::MaxPhiStep => "dp.max_phi_step",
        SettingField::MaxIterations => "qp.max_iterations",
        SettingField::TrustRegion => "qp.trust_region",
        SettingField::Tolerance => "qp.tolerance",
        SettingField::Proximal => "qp.proximal",
        SettingField::MaxJointSpeed => "constraints.max_joint_speed",
        SettingField::MaxJointAcceleration => "constraints.max_joint_acceleration",
        SettingField::FeedbackGain => "velocity.feedback_gain",
        SettingField::NullSpaceGain => "velocity.null_space_gain",
        SettingField::StartPhi => "velocity.start_phi",
        SettingField::Horizon => "online.horizon",
        SettingField::AutoProbe => "online.auto_probe",
        SettingField::AutoTravel => "online.auto_travel",
        SettingField::AutoOmega => "online.auto_omega",
        SettingField::AutoMaxHorizon => "online.auto_max_horizon",
        SettingField::OnlineReferenceSamples => return None,
        SettingField::CoarseKnots => "coarse_to_fine.knots",
        SettingField::CoarseMaxRefinements => "coarse_to_fine.max_refinements",
        SettingField::WeightManipulability => "weights.manipulability",
        SettingField::WeightTravel => "weights.travel",
        SettingField::JointWeights => "weights.joint_weights",
        SettingField::WeightTheta2Hold => "weights.theta2_hold",
        SettingField::WeightSmoothness => "weights.smoothness",
        SettingField::MinClearance => "constraints.min_clearance",
        SettingField::ClearanceBand => "constraints.clearance_band",
        SettingField::WeightClearance => "weights.clearance",
    })
}

/// 1-based line of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The line of `key` (`"a.b"`, `"a.b[i]"`, or any path of names and indices such as
/// `"obstacles[1].normal[2]"`) in `text`, if it is there.
pub(super) fn line_of_key(text: &str, key: &str) -> Option<usize> {
    let root = DeTable::parse(text).ok()?;
    let mut cur: Option<&Spanned<DeValue>> = None;
    for part in key.split('.') {
        let (name, indices) = match part.split_once('[') {
            Some((n, rest)) => (n, Some(rest)),
            None => (part, None),
        };
        let table = match cur {
            None => root.get_ref(),
            Some(v) => v.get_ref().as_table()?,
        };
        let mut v = table.get(name)?;
        if let Some(rest) = indices {
            for i in rest.split('[') {
                let i = i.trim_end_matches(']').parse::<usize>().ok()?;
                v = v.get_ref().as_array()?.get(i)?;
            }
        }
        cur = Some(v);
    }
    Some(line_of(text, cur?.span().start))
}

/// The dotted key whose entry holds byte `offset` (the deepest one).
fn key_at(text: &str, offset: usize) -> Option<String> {
    fn search(table: &DeTable, offset: usize, prefix: &str) -> Option<String> {
        for (k, v) in table.iter() {
            let name = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            if let Some(t) = v.get_ref().as_table() {
                if let Some(found) = search(t, offset, &name) {
                    return Some(found);
                }
            }
            if k.span().contains(&offset) || v.span().contains(&offset) {
                return Some(name);
            }
        }
        None
    }
    let root = DeTable::parse(text).ok()?;
    search(root.get_ref(), offset, "")
}

/// A TOML (syntax or schema) error as [`Error::Config`] with its line and key.
pub(super) fn parse_error(text: &str, e: &toml::de::Error) -> Error {
    let reason = e.message().replace('\n', " ");
    let (line, key) = match e.span() {
        Some(span) => (
            Some(line_of(text, span.start)),
            key_at(text, span.start).unwrap_or_else(|| "<file>".into()),
        ),
        None => (None, "<file>".into()),
    };
    Error::Config {
        file: None,
        line,
        key,
        reason,
    }
}

/// The config text an error is reported against (none after validation).
struct Keys<'a> {
    text: Option<&'a str>,
}

impl Keys<'_> {
    /// The line of `key`, when there is a text and it holds the key.
    fn line(&self, key: &str) -> Option<usize> {
        self.text.and_then(|t| line_of_key(t, key))
    }

    /// An [`Error::Config`] at `key` (and its line).
    fn config(&self, key: &str, reason: String) -> Error {
        Error::Config {
            file: None,
            line: self.line(key),
            key: key.into(),
            reason,
        }
    }
}

/// An error of the library below `config` reported under the config key it concerns,
/// with the key's line when `text` is given. Errors that name no setting pass unchanged.
pub(super) fn config_error(e: Error, text: Option<&str>) -> Error {
    let at = Keys { text };
    let (line, config) = (|key: &str| at.line(key), |key: &str, r| at.config(key, r));
    match e {
        Error::Resolve(r) => resolve_error(*r, text),
        Error::Timing(te) => super::time_optimal::timing_error(te, &line),
        Error::Trajectory(TrajectoryError::NotIncreasing {
            what: "Waypoint::t",
            index,
            value,
            previous,
        }) => {
            let key = format!("trajectory.times[{index}]");
            Error::Setting {
                file: None,
                line: line(&key),
                key,
                value,
                expected: format!(
                    "must be > the previous time {previous} (times increase strictly: no duplicate or zero-length segment)"
                ),
            }
        }
        Error::Trajectory(e @ TrajectoryError::TooFewWaypoints { .. }) => {
            config("trajectory.waypoints", e.to_string())
        }
        Error::Trajectory(TrajectoryError::Waypoint { index, source, .. }) if text.is_some() => {
            config(
                &format!("trajectory.waypoints[{index}]"),
                source.to_string(),
            )
        }
        Error::Config {
            file,
            line: None,
            key,
            reason,
        } => Error::Config {
            file,
            line: line(&key),
            key,
            reason,
        },
        Error::Setting {
            file,
            line: None,
            key,
            value,
            expected,
        } => Error::Setting {
            file,
            line: line(&key),
            key,
            value,
            expected,
        },
        other => other,
    }
}

/// A resolver error under the config key of the setting it names.
fn resolve_error(e: ResolveError, text: Option<&str>) -> Error {
    let at = Keys { text };
    let (line, config) = (|key: &str| at.line(key), |key: &str, r| at.config(key, r));
    match e {
        ResolveError::InvalidSetting {
            field,
            index,
            value,
            expected,
        } => {
            let base = key_of_field(field).unwrap_or(field.rust_path()).to_string();
            let key = match index {
                Some(i) => format!("{base}[{i}]"),
                None => base.clone(),
            };
            Error::Setting {
                file: None,
                // A per-joint setting given as one number has no element line: the key's.
                line: line(&key).or_else(|| line(&base)),
                key,
                value,
                expected,
            }
        }
        e @ ResolveError::JointRate { .. } => joint_rate(e, None, text),
        ResolveError::NoFeasibleBranch { tried } => Error::NoFeasibleBranch {
            tried: tried
                .into_iter()
                .map(|(b, e)| (b, resolve_error(e, text)))
                .collect(),
        },
        e @ ResolveError::AllWeightsZero => config("weights", e.to_string()),
        e @ ResolveError::TooManyCells { .. } => {
            config("trajectory.samples, candidates.count", e.to_string())
        }
        // A lower layer's error inside the resolver's, under its key if it has one.
        e @ (ResolveError::Kinematics(_)
        | ResolveError::Robot(_)
        | ResolveError::Trajectory(_)
        | ResolveError::JointTrajectory(_)) => config_error(Error::from(e), text),
        other => Error::Resolve(Box::new(other)),
    }
}

/// [`ResolveError::JointRate`] under its key, with the duration of the time-optimal timing
/// of the same path when it is known; any other error as [`resolve_error`] reports it.
pub(super) fn joint_rate(e: ResolveError, time_optimal: Option<f64>, text: Option<&str>) -> Error {
    let ResolveError::JointRate {
        kind,
        joint,
        index,
        t,
        needed,
        allowed,
        duration,
        with_limit,
    } = e
    else {
        return resolve_error(e, text);
    };
    let key = match kind {
        RateKind::Speed => "constraints.max_joint_speed",
        RateKind::Acceleration => "constraints.max_joint_acceleration",
    };
    let (unit, kept) = (kind.unit(), kind.kept());
    let fastest = time_optimal.map_or(String::new(), |d| {
        format!(
            " (slowed uniformly); timed time-optimally, slowed only where a limit binds \
             (trajectory.timing = \"time_optimal\"), it takes {d:.4} s"
        )
    });
    Error::Config {
        file: None,
        line: text.and_then(|t| line_of_key(t, key)),
        key: key.into(),
        reason: format!(
            "joint {joint} needs {needed:.4} {unit} at sample {index} (t = {t:.3} s), over its limit {allowed} {unit}: the same path over a duration of at least {duration:.4} s keeps every {kept}{fastest}; with the limit the resolver stopped: {}",
            resolve_error(*with_limit, text)
        ),
    }
}

/// `e` with the config file named, when it is a config error.
pub(super) fn with_file(e: Error, path: &Path) -> Error {
    match e {
        Error::Config {
            file,
            line,
            key,
            reason,
        } => Error::Config {
            file: file.or_else(|| Some(path.to_path_buf())),
            line,
            key,
            reason,
        },
        Error::Setting {
            line,
            key,
            value,
            expected,
            ..
        } => Error::Setting {
            file: Some(path.to_path_buf()),
            line,
            key,
            value,
            expected,
        },
        other => other,
    }
}
