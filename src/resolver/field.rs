//! The settings fields that the resolver's errors name ([`ResolveError::InvalidSetting`](crate::resolver::ResolveError::InvalidSetting)):
//! one variant per checked field, shown as its Rust path (`ResolverSettings::grid`). The
//! `config` layer maps each to its TOML key with an exhaustive `match`.

use std::fmt;

/// A checked field of the resolver's settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum SettingField {
    /// `ResolverSettings::grid`, candidates per sample.
    Grid,
    /// `ResolverSettings::singular_margin`.
    SingularMargin,
    /// `ResolverSettings::min_manipulability`.
    MinManipulability,
    /// `ResolverSettings::min_manipulability_fraction`.
    MinManipulabilityFraction,
    /// `ResolverSettings::max_phi_step`.
    MaxPhiStep,
    /// `QpSettings::max_iterations`.
    MaxIterations,
    /// `QpSettings::trust_region`.
    TrustRegion,
    /// `QpSettings::tolerance`.
    Tolerance,
    /// `QpSettings::proximal`.
    Proximal,
    /// `QpSettings::max_joint_speed` (per joint).
    MaxJointSpeed,
    /// `QpSettings::max_joint_acceleration` (per joint).
    MaxJointAcceleration,
    /// `VelocitySettings::feedback_gain`.
    FeedbackGain,
    /// `VelocitySettings::null_space_gain`.
    NullSpaceGain,
    /// `VelocitySettings::start_phi`.
    StartPhi,
    /// `OnlineSettings::horizon`.
    Horizon,
    /// `AutoHorizon::probe` (`horizon = "auto"`).
    AutoProbe,
    /// `AutoHorizon::travel`.
    AutoTravel,
    /// `AutoHorizon::omega`.
    AutoOmega,
    /// `AutoHorizon::max_horizon`.
    AutoMaxHorizon,
    /// `CoarseSettings::knots`.
    CoarseKnots,
    /// `CoarseSettings::max_refinements`.
    CoarseMaxRefinements,
    /// The reference sample count of [`super::online::OnlineResolver::new`].
    OnlineReferenceSamples,
    /// `Weights::manipulability`.
    WeightManipulability,
    /// `Weights::travel`.
    WeightTravel,
    /// `Weights::joint_weights` (per joint).
    JointWeights,
    /// `Weights::theta2_hold`.
    WeightTheta2Hold,
    /// `Weights::smoothness`.
    WeightSmoothness,
    /// `ClearanceSettings::min_clearance`.
    MinClearance,
    /// The soft clearance cost's band, mm.
    ClearanceBand,
    /// The soft clearance cost's weight.
    WeightClearance,
}

impl SettingField {
    /// The field as `Type::field`.
    #[must_use]
    pub fn rust_path(self) -> &'static str {
        match self {
            SettingField::Grid => "ResolverSettings::grid",
            SettingField::SingularMargin => "ResolverSettings::singular_margin",
            SettingField::MinManipulability => "ResolverSettings::min_manipulability",
            SettingField::MinManipulabilityFraction => {
                "ResolverSettings::min_manipulability_fraction"
            }
            SettingField::MaxPhiStep => "ResolverSettings::max_phi_step",
            SettingField::MaxIterations => "QpSettings::max_iterations",
            SettingField::TrustRegion => "QpSettings::trust_region",
            SettingField::Tolerance => "QpSettings::tolerance",
            SettingField::Proximal => "QpSettings::proximal",
            SettingField::MaxJointSpeed => "QpSettings::max_joint_speed",
            SettingField::MaxJointAcceleration => "QpSettings::max_joint_acceleration",
            SettingField::FeedbackGain => "VelocitySettings::feedback_gain",
            SettingField::NullSpaceGain => "VelocitySettings::null_space_gain",
            SettingField::StartPhi => "VelocitySettings::start_phi",
            SettingField::Horizon => "OnlineSettings::horizon",
            SettingField::AutoProbe => "AutoHorizon::probe",
            SettingField::AutoTravel => "AutoHorizon::travel",
            SettingField::AutoOmega => "AutoHorizon::omega",
            SettingField::AutoMaxHorizon => "AutoHorizon::max_horizon",
            SettingField::CoarseKnots => "CoarseSettings::knots",
            SettingField::CoarseMaxRefinements => "CoarseSettings::max_refinements",
            SettingField::OnlineReferenceSamples => "OnlineResolver::n_ref",
            SettingField::WeightManipulability => "Weights::manipulability",
            SettingField::WeightTravel => "Weights::travel",
            SettingField::JointWeights => "Weights::joint_weights",
            SettingField::WeightTheta2Hold => "Weights::theta2_hold",
            SettingField::WeightSmoothness => "Weights::smoothness",
            SettingField::MinClearance => "ClearanceSettings::min_clearance",
            SettingField::ClearanceBand => "ClearanceSettings::clearance_band",
            SettingField::WeightClearance => "ClearanceSettings::clearance_weight",
        }
    }
}

impl fmt::Display for SettingField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.rust_path())
    }
}
