//! Visual perception of inertial affordances (seed chapter 4): a simulated 7-DoF human arm
//! learns the densities of coloured materials from the torques it feels while holding objects,
//! and uses what it has learned to hold new objects level and to choose how to grasp a novel
//! tool.
//!
//! | piece | file | seed |
//! |---|---|---|
//! | minimum angular acceleration plans (cubic; Ben-Itzhak & Karniel's bounded jerk) | [`minimum_acceleration`] | 4.3.2 |
//! | objects as coloured unions of ellipsoids | [`objects`] | 4.3.1, 4.7-4.17 |
//! | vision: colour → material, geometry; the density belief | [`perception`] | 4.3, 4.19 |
//! | the arm, RK4 integration, the model-predictive controller, one holding trial | [`arm`] | 4.1-4.6, 4.18 |
//! | Simulations I and II, trial sequences | [`experiments`] | 4.4.1-4.4.2, Figures 4.3-4.7 |
//! | grasp choice by internal simulation: hammering and tapping | [`grasp`] | 4.4.3-4.4.4, 4.20, Figures 4.10-4.11 |
//! | sensitivity of the learning effect to noise | [`sensitivity`] | 4.4.5, Figure 4.12 |
//!
//! Everything random takes a seed; the same configuration and seed give the same numbers.

pub mod arm;
pub mod config;
pub mod experiments;
pub mod grasp;
pub mod minimum_acceleration;
pub mod objects;
pub mod perception;
pub mod sensitivity;

pub use arm::{Arm, GeometryScope, SensorNoise, SimulationSettings};
pub use config::AffordanceConfig;
pub use experiments::{Lab, Sequence, TrialOutcome};
pub use objects::{HeldObject, Material, ObjectPart};
pub use perception::{DensityChoice, VisualMaterials};

use crate::dynamics::DynamicsError;

/// Errors of the affordance simulations; each names what is wrong and where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AffordanceError {
    /// The arm model or an algorithm on it failed.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// A trajectory could not be planned.
    #[error(transparent)]
    Plan(#[from] minimum_acceleration::PlanError),
    /// A configuration entry is unusable.
    #[error("{field}: {reason}")]
    Config {
        /// The entry (TOML path or object name).
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// The integration produced NaN or infinity.
    #[error("the simulation diverged (joint {joint} is no longer finite); lower simulation.dt or lengthen simulation.horizon")]
    Diverged {
        /// The first joint that diverged.
        joint: String,
    },
}

impl AffordanceError {
    /// A configuration error naming `field`.
    pub fn config(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Config {
            field: field.into(),
            reason: reason.into(),
        }
    }
}
