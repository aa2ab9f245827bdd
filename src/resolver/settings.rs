//! The resolver's settings: [`ResolverSettings`] is valid by construction — it is made only
//! by [`ResolverSettingsBuilder::build`], which checks every number — so [`super::resolve`]
//! does not check them again. Read the values through `Deref` (`settings.grid`); change them
//! with [`ResolverSettings::modified`] or a builder.

use super::coarse::CoarseSettings;
use super::cost::Weights;
use super::online::OnlineSettings;
use super::velocity::VelocitySettings;
use super::SettingField;
use crate::arm::Arm;
use crate::ik::Branch;
use crate::resolver::error::{check_positive, ResolveError, Result};
use serde::{de, Deserialize, Deserializer, Serialize, Serializer};
use std::ops::Deref;

/// Which resolver to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Position level (the default): candidate grid, DP, SQP; every pose exact.
    #[default]
    Position,
    /// Velocity level: resolved-rate control with a null-space ω gradient ([`super::velocity`]).
    Velocity,
    /// Streaming position level with a lookahead window ([`super::online`]); every pose
    /// exact.
    Online,
    /// The position method on a coarse subset of the samples, φ interpolated to every
    /// sample and checked there, refined where a check fails ([`super::coarse`]): for
    /// long, dense paths; every pose exact.
    CoarseToFine,
}

impl Method {
    /// `"position"`, `"velocity"`, `"online"` or `"coarse_to_fine"` (its serialised name).
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Position => "position",
            Method::Velocity => "velocity",
            Method::Online => "online",
            Method::CoarseToFine => "coarse_to_fine",
        }
    }
}

/// Which branch to resolve on. Serialises as `"auto"` or `[g1, g2, g3]` (each ±1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BranchChoice {
    /// This branch for the whole path.
    Fixed(Branch),
    /// The branch of least cost. Without joint limits only GK1·GK2 changes the cost (the
    /// other sign pairs are the same physical arm), so (+,+,+) and (+,−,+) are compared;
    /// with joint limits all 8. Every branch whose grid and DP (or θ2 scan) succeed is
    /// refined by the SQP and verified (in parallel over the branches), and the branch of
    /// the lowest final true cost wins; ties go to the first in this order. The costs share
    /// one ω_ref (the largest admissible ω over all the grids), so they compare.
    ///
    /// Why not compare the DP start paths and refine only the winner: on Case 3 under seven
    /// limits ±2.96 rad (8 branches, 2 feasible) the DP ranks (+1,+1,−1) first (start cost
    /// −0.1748 against −0.1103) but after the SQP (+1,−1,+1) is lower (−0.28613 against
    /// −0.28555); refining both took 3.5 s of SQP wall time against 2.5 s for the DP's pick
    /// alone (2 cores, loaded). [`PositionReport::branches`](super::PositionReport) reports
    /// every branch, [`PositionReport::selection`](super::PositionReport) the choice.
    Auto,
}

impl BranchChoice {
    /// The branches to evaluate on `arm`.
    #[must_use]
    pub fn branches(&self, arm: &Arm) -> Vec<Branch> {
        match self {
            BranchChoice::Fixed(b) => vec![*b],
            BranchChoice::Auto if arm.is_unlimited() => vec![Branch::ALL[0], Branch::ALL[2]],
            BranchChoice::Auto => Branch::ALL.to_vec(),
        }
    }
}

/// How θ2 is kept still.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HoldTheta2 {
    /// Through the weight [`Weights::theta2_hold`] only (the default).
    #[default]
    Weighted,
    /// As a hard constraint: θ2 constant along the whole path (to the solver's tolerance).
    Exact,
}

/// SQP settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QpSettings {
    /// Most SQP iterations.
    pub max_iterations: usize,
    /// Initial trust-region radius |δ_i| ≤ Δ, rad.
    pub trust_region: f64,
    /// Stop when the step (or Δ) falls below this, rad.
    pub tolerance: f64,
    /// Proximal weight ρ on Σ δ².
    pub proximal: f64,
    /// Optional speed limit of each joint (θ1..θ7), rad/s (linearised per step; +∞ for a
    /// joint without one).
    pub max_joint_speed: Option<[f64; 7]>,
    /// Optional acceleration limit of each joint (θ1..θ7), rad/s² (+∞ for a joint without
    /// one), on the q̈ of [`crate::joint_trajectory::joint_derivatives`] (what
    /// `trajectory.csv` writes). The DP cannot keep it (its state is first order): the
    /// SQP's rows on q̈ (linearised) are relaxed to the start path's violation and the SQP
    /// reduces it; a result that still breaks it is an error naming the joint, the
    /// sample and the shortest duration that keeps every limit. Position method only.
    pub max_joint_acceleration: Option<[f64; 7]>,
}

impl Default for QpSettings {
    fn default() -> Self {
        QpSettings {
            max_iterations: 30,
            trust_region: 0.05,
            tolerance: 1e-7,
            proximal: 1e-9,
            max_joint_speed: None,
            max_joint_acceleration: None,
        }
    }
}

/// The fields of [`ResolverSettings`], unchecked: set them, then [`build`](Self::build).
///
/// ```
/// use redres::resolver::{ResolverSettings, ResolverSettingsBuilder};
/// let s = ResolverSettingsBuilder { grid: 720, ..Default::default() }.build().unwrap();
/// assert_eq!(s.grid, 720);
/// assert!(ResolverSettings::builder().grid(3).build().is_err()); // M ≥ 8
/// ```
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResolverSettingsBuilder {
    /// Position (default) or velocity method.
    pub method: Method,
    /// Settings of the velocity method (unused by the others).
    pub velocity: VelocitySettings,
    /// Settings of the online method (unused by the others).
    pub online: OnlineSettings,
    /// Settings of the coarse-to-fine method (unused by the others; serialised only when
    /// not the defaults).
    #[serde(skip_serializing_if = "CoarseSettings::is_default")]
    pub coarse_to_fine: CoarseSettings,
    /// φ candidates per sample, M ≥ 8 (grid spacing 2π/M).
    pub grid: usize,
    /// Exclude φ closer than this to a predicted singular φ, rad.
    pub singular_margin: f64,
    /// Exclude φ with ω below this, mm³ (absolute; 0 = none). ω scales with the cube of
    /// the arm's size, so prefer [`min_manipulability_fraction`](Self::min_manipulability_fraction).
    pub min_manipulability: f64,
    /// Exclude φ with ω below this fraction of ω_ref, the largest admissible ω of the
    /// candidate grid(s) (0 ≤ f < 1; 0 = none): scale-free, the same meaning on any arm.
    /// The online method takes ω_ref as the largest admissible ω seen so far. With both
    /// floors, the higher one excludes.
    pub min_manipulability_fraction: f64,
    /// Branch choice.
    pub branch: BranchChoice,
    /// Cost weights.
    pub weights: Weights,
    /// θ2 hold mode.
    pub hold_theta2: HoldTheta2,
    /// Largest φ change between consecutive samples allowed in the DP, rad.
    pub max_phi_step: f64,
    /// SQP settings.
    pub qp: QpSettings,
}

impl Default for ResolverSettingsBuilder {
    fn default() -> Self {
        ResolverSettingsBuilder {
            method: Method::Position,
            velocity: VelocitySettings::default(),
            online: OnlineSettings::default(),
            coarse_to_fine: CoarseSettings::default(),
            grid: 1440,
            singular_margin: 0.05,
            min_manipulability: 0.0,
            min_manipulability_fraction: 0.01,
            branch: BranchChoice::Fixed(Branch::ALL[0]),
            weights: Weights::default(),
            hold_theta2: HoldTheta2::Weighted,
            max_phi_step: 0.05,
            qp: QpSettings::default(),
        }
    }
}

impl ResolverSettingsBuilder {
    /// Check every number and make the settings. Errors name the field
    /// ([`ResolveError::InvalidSetting`], e.g. `ResolverSettings::grid`).
    pub fn build(self) -> Result<ResolverSettings> {
        self.validate()?;
        Ok(ResolverSettings(self))
    }

    /// Set [`grid`](Self::grid).
    #[must_use]
    pub fn grid(mut self, m: usize) -> Self {
        self.grid = m;
        self
    }

    /// Set [`method`](Self::method).
    #[must_use]
    pub fn method(mut self, method: Method) -> Self {
        self.method = method;
        self
    }

    /// Set [`branch`](Self::branch).
    #[must_use]
    pub fn branch(mut self, branch: BranchChoice) -> Self {
        self.branch = branch;
        self
    }

    /// Set [`weights`](Self::weights).
    #[must_use]
    pub fn weights(mut self, weights: Weights) -> Self {
        self.weights = weights;
        self
    }

    /// Check every number without building; errors name the field
    /// ([`ResolveError::InvalidSetting`]). Always `Ok` on a built [`ResolverSettings`].
    pub fn validate(&self) -> Result<()> {
        if self.grid < 8 || self.grid > 1 << 20 {
            return Err(ResolveError::setting(
                SettingField::Grid,
                self.grid as f64,
                "must be in 8..=1048576",
            ));
        }
        check_positive(SettingField::SingularMargin, self.singular_margin, false)?;
        check_positive(
            SettingField::MinManipulability,
            self.min_manipulability,
            true,
        )?;
        let f = self.min_manipulability_fraction;
        if !(0.0..1.0).contains(&f) {
            return Err(ResolveError::setting(
                SettingField::MinManipulabilityFraction,
                f,
                "must be in [0, 1)",
            ));
        }
        check_positive(SettingField::MaxPhiStep, self.max_phi_step, false)?;
        check_positive(SettingField::TrustRegion, self.qp.trust_region, false)?;
        check_positive(SettingField::Tolerance, self.qp.tolerance, false)?;
        check_positive(SettingField::Proximal, self.qp.proximal, true)?;
        if let Some(v) = self.qp.max_joint_speed {
            for (j, &vj) in v.iter().enumerate() {
                if !(vj > 0.0) || vj.is_nan() {
                    return Err(ResolveError::InvalidSetting {
                        field: SettingField::MaxJointSpeed,
                        index: Some(j),
                        value: vj,
                        expected: "must be > 0 (+∞: no limit)".into(),
                    });
                }
            }
        }
        if let Some(a) = self.qp.max_joint_acceleration {
            for (j, &aj) in a.iter().enumerate() {
                if !(aj > 0.0) || aj.is_nan() {
                    return Err(ResolveError::InvalidSetting {
                        field: SettingField::MaxJointAcceleration,
                        index: Some(j),
                        value: aj,
                        expected: "must be > 0 (+∞: no limit)".into(),
                    });
                }
            }
            if self.method == Method::Online {
                return Err(ResolveError::Unsupported {
                    what: "QpSettings::max_joint_acceleration with Method::Online",
                    reason: "the online method does not enforce acceleration limits: use the position method",
                });
            }
        }
        if self.qp.max_iterations == 0 {
            return Err(ResolveError::setting(
                SettingField::MaxIterations,
                0.0,
                "must be ≥ 1",
            ));
        }
        self.velocity.validate()?;
        self.online.validate()?;
        self.coarse_to_fine.validate()?;
        self.weights.validate()
    }
}

/// Everything the resolver needs besides the arm and the samples, checked: made only by
/// [`ResolverSettingsBuilder::build`] (or [`Default`]). Read the fields through `Deref`.
///
/// ```
/// use redres::resolver::{HoldTheta2, ResolverSettings};
/// let s = ResolverSettings::default();
/// assert_eq!(s.grid, 1440);
/// let held = s.modified(|b| b.hold_theta2 = HoldTheta2::Exact).unwrap();
/// assert_eq!(held.hold_theta2, HoldTheta2::Exact);
/// assert!(s.modified(|b| b.singular_margin = -1.0).is_err());
/// ```
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
#[serde(transparent)]
pub struct ResolverSettings(ResolverSettingsBuilder);

impl Deref for ResolverSettings {
    type Target = ResolverSettingsBuilder;
    fn deref(&self) -> &ResolverSettingsBuilder {
        &self.0
    }
}

impl ResolverSettings {
    /// A builder with the defaults.
    #[must_use]
    pub fn builder() -> ResolverSettingsBuilder {
        ResolverSettingsBuilder::default()
    }

    /// A builder holding these settings.
    #[must_use]
    pub fn to_builder(&self) -> ResolverSettingsBuilder {
        self.0.clone()
    }

    /// These settings changed by `change`, checked again.
    pub fn modified(&self, change: impl FnOnce(&mut ResolverSettingsBuilder)) -> Result<Self> {
        let mut b = self.to_builder();
        change(&mut b);
        b.build()
    }
}

impl Serialize for BranchChoice {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            BranchChoice::Fixed(b) => b.serialize(s),
            BranchChoice::Auto => s.serialize_str("auto"),
        }
    }
}

/// The message of every malformed branch choice.
const BRANCH_EXPECTED: &str = "\"auto\" or [g1, g2, g3] with each 1 or -1";

impl<'de> Deserialize<'de> for BranchChoice {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        d.deserialize_any(BranchChoiceVisitor)
    }
}

struct BranchChoiceVisitor;

impl<'de> de::Visitor<'de> for BranchChoiceVisitor {
    type Value = BranchChoice;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(BRANCH_EXPECTED)
    }
    fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<BranchChoice, E> {
        if v == "auto" {
            Ok(BranchChoice::Auto)
        } else {
            Err(E::invalid_value(de::Unexpected::Str(v), &self))
        }
    }
    fn visit_seq<A: de::SeqAccess<'de>>(
        self,
        seq: A,
    ) -> std::result::Result<BranchChoice, A::Error> {
        crate::ik::branch_from_seq(seq, &self).map(BranchChoice::Fixed)
    }
}
