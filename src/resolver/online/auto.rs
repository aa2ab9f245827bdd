//! `horizon = "auto"` ([`OnlineSettings::auto`]): the smallest horizon whose online plan of
//! the stream's first samples (the *probe*) stays within a joint-travel and a mean-ω
//! tolerance of the offline (position) plan of the same samples.
//!
//! The probe is planned as a path of its own (offline, then online at H = 10, 20, 30, … up
//! to [`AutoHorizon::max_horizon`] and at most half the probe), and the first H meeting both
//! tolerances is taken; if none does, the largest tried. What the probe cannot see is the
//! rest of the stream: a stretch further on that needs a longer look-ahead (a climb of φ
//! the window must see coming) is not measured. The defaults are therefore tighter than
//! the quality one asks of the whole path, and the probe long: on Case 3 they pick the
//! horizon that meets +10 % travel and 2 % mean ω over the whole path (BENCHMARKS.md,
//! "Online at 1 ms").

use super::{OnlineSettings, MAX_HORIZON};
use crate::arm::Arm;
use crate::resolver::error::{ResolveError, Result};
use crate::resolver::{self, Method, ResolverSettings, SettingField};
use crate::trajectory::Sample;
use serde::Serialize;

/// How [`OnlineSettings::auto`] picks the horizon (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AutoHorizon {
    /// The part of the path the choice is measured on: its first ⌈probe·N⌉ samples
    /// (0 < probe ≤ 1; at least [`AUTO_MIN_PROBE`], or the whole path if shorter).
    pub probe: f64,
    /// Largest joint-travel excess of the online plan of the probe over its offline plan,
    /// as a fraction (0.03 = +3 %).
    pub travel: f64,
    /// Largest |mean ω − offline mean ω| / offline mean ω on the probe.
    pub omega: f64,
    /// Largest horizon tried.
    pub max_horizon: usize,
}

impl Default for AutoHorizon {
    /// The first 70 % of the path, +6.5 % travel, 1 % mean ω, H ≤ 400.
    fn default() -> Self {
        AutoHorizon {
            probe: 0.7,
            travel: 0.065,
            omega: 0.01,
            max_horizon: 400,
        }
    }
}

/// Horizons tried: multiples of this.
pub const AUTO_STEP: usize = 10;

/// The fewest samples probed (unless the path is shorter).
pub const AUTO_MIN_PROBE: usize = 2 * AUTO_STEP;

impl AutoHorizon {
    /// Check: 0 < probe ≤ 1, tolerances finite and ≥ 0,
    /// [`AUTO_STEP`] ≤ max_horizon ≤ [`MAX_HORIZON`]. Errors name the field.
    pub fn validate(&self) -> Result<()> {
        if !(self.probe > 0.0 && self.probe <= 1.0) {
            return Err(ResolveError::setting(
                SettingField::AutoProbe,
                self.probe,
                "must be in (0, 1]: the part of the path probed",
            ));
        }
        for (field, x) in [
            (SettingField::AutoTravel, self.travel),
            (SettingField::AutoOmega, self.omega),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(ResolveError::setting(field, x, "must be finite and ≥ 0"));
            }
        }
        if self.max_horizon < AUTO_STEP || self.max_horizon > MAX_HORIZON {
            return Err(ResolveError::setting(
                SettingField::AutoMaxHorizon,
                self.max_horizon as f64,
                format!("must be in {AUTO_STEP}..={MAX_HORIZON} samples"),
            ));
        }
        Ok(())
    }
}

/// One horizon tried on the probe.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ProbeResult {
    /// H.
    pub horizon: usize,
    /// Joint travel of the online plan over the offline one, − 1.
    pub travel_excess: f64,
    /// (mean ω online − mean ω offline) / mean ω offline.
    pub omega_deviation: f64,
}

impl ProbeResult {
    /// Whether both tolerances of `auto` hold.
    #[must_use]
    pub fn meets(&self, auto: &AutoHorizon) -> bool {
        self.travel_excess <= auto.travel && self.omega_deviation.abs() <= auto.omega
    }
}

/// The horizon `auto` chose and what the probe measured there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AutoChoice {
    /// Samples probed.
    pub probe: usize,
    /// Horizons tried.
    pub tried: usize,
    /// The measurement at the chosen horizon.
    pub chosen: ProbeResult,
    /// Whether it met the tolerances (false: no horizon tried did; the largest was taken).
    pub met: bool,
}

/// Samples probed of a path of `n`: ⌈probe·n⌉, at least [`AUTO_MIN_PROBE`], at most n.
#[must_use]
pub fn probe_len(auto: &AutoHorizon, n: usize) -> usize {
    ((auto.probe * n as f64).ceil() as usize)
        .max(AUTO_MIN_PROBE)
        .min(n)
}

/// The horizons `auto` tries on a probe of `probe` samples: H = 10, 20, … ≤ min(max_horizon,
/// probe / 2) (at least H = 10).
#[must_use]
pub fn horizons(auto: &AutoHorizon, probe: usize) -> Vec<usize> {
    let top = auto.max_horizon.min(probe / 2).max(AUTO_STEP);
    (1..=top / AUTO_STEP).map(|i| i * AUTO_STEP).collect()
}

/// The probe's measurements at `horizons` (each against the offline plan of the probe):
/// the first [`probe_len`] of `samples`, planned with `settings` by
/// the position method and by the online method at each horizon. Stops after the first
/// horizon meeting `auto`'s tolerances if `stop`.
pub fn probe(
    arm: &Arm,
    samples: &[Sample],
    settings: &ResolverSettings,
    auto: &AutoHorizon,
    horizons: &[usize],
    stop: bool,
) -> Result<Vec<ProbeResult>> {
    auto.validate()?;
    let probe = &samples[..probe_len(auto, samples.len())];
    let offline = settings.modified(|b| {
        b.method = Method::Position;
        b.online.auto = None;
    })?;
    let reference = resolver::resolve_model(arm, probe, &offline, &|| {})?;
    let travel0 = resolver::joint_travel(&reference.samples);
    let omega0 = reference.verification.omega_mean;
    let mut out = Vec::new();
    for &h in horizons {
        let s = settings.modified(|b| {
            b.method = Method::Online;
            b.online = OnlineSettings {
                horizon: h,
                auto: None,
            };
        })?;
        let online = resolver::resolve_model(arm, probe, &s, &|| {})?;
        let r = ProbeResult {
            horizon: h,
            travel_excess: resolver::joint_travel(&online.samples) / travel0 - 1.0,
            omega_deviation: online.verification.omega_mean / omega0 - 1.0,
        };
        out.push(r);
        if stop && r.meets(auto) {
            break;
        }
    }
    Ok(out)
}

/// The horizon for `samples` by `auto` (see the module docs).
pub fn choose(
    arm: &Arm,
    samples: &[Sample],
    settings: &ResolverSettings,
    auto: &AutoHorizon,
) -> Result<AutoChoice> {
    let n = probe_len(auto, samples.len());
    let hs = horizons(auto, n);
    let tried = probe(arm, samples, settings, auto, &hs, true)?;
    let met = tried.iter().find(|r| r.meets(auto)).copied();
    let last = tried.last().copied();
    match met.map(|r| (r, true)).or(last.map(|r| (r, false))) {
        Some((chosen, met)) => Ok(AutoChoice {
            probe: n,
            tried: tried.len(),
            chosen,
            met,
        }),
        None => Err(ResolveError::setting(
            SettingField::AutoMaxHorizon,
            auto.max_horizon as f64,
            "no horizon to try",
        )),
    }
}
