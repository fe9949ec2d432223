//! Pneumatic actuation of the Chapter 5 arm (seed 5.1, equations 5.2-5.3, Figures 5.2-5.4):
//! one physical law per file.
//!
//! | law | file |
//! |---|---|
//! | ideal-gas constants, critical ratio | [`gas`] |
//! | compressible orifice flow, choked and subsonic (Richer & Hurmuzlu 2000) | [`orifice`] |
//! | proportional valve: port areas vs command voltage (Fig. 5.3), spool lag, (5.3) | [`valve`] |
//! | chamber pressure dynamics with volume change (polytropic) | [`chamber`] |
//! | double-acting cylinder: volumes and force (5.2) | [`cylinder`] |
//! | moment arm of a two-pivot linkage, `τ = J(θ) F` | [`linkage`] |
//! | seal friction (Stribeck, Coulomb, viscous) | [`friction`] |
//! | supply and atmosphere | [`supply`] |
//! | one joint's actuator, sub-stepped | [`actuator`] |
//!
//! The flow law is Richer & Hurmuzlu's (Saint-Venant form with a discharge coefficient folded
//! into the effective area), not ISO 6358: it needs no measured critical ratio `b` and is the
//! form the seed's lab literature uses.

pub mod actuator;
pub mod chamber;
pub mod cylinder;
pub mod description;
pub mod friction;
pub mod gas;
pub mod linkage;
pub mod orifice;
pub mod supply;
pub mod valve;

pub use actuator::{Actuator, ActuatorConfig, ActuatorState};
pub use cylinder::CylinderConfig;
pub use description::{ArmDescription, JointDescription};
pub use friction::FrictionConfig;
pub use gas::Gas;
pub use linkage::LinkageConfig;
pub use supply::SupplyConfig;
pub use valve::{valve_voltages, ValveConfig};

/// Errors of the pneumatics module.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PneumaticsError {
    /// A configuration value breaks a physical rule.
    #[error("{what}: {field} = {value} {rule}")]
    InvalidConfig {
        /// Which component (joint or "supply").
        what: String,
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The rule it breaks.
        rule: &'static str,
    },
}
