//! What a model of a pneumatic arm needs to know of the arm, apart from any simulator: its
//! URDF and, per joint, the potentiometer calibration, the cylinder's mean area per pressure
//! volt and the linkage's moment arm. The arm's file (`sim::ArmConfig::description`) gives it;
//! the physics inverse model (`control::PhysicsInverseModel`) is fitted with it.

use std::path::PathBuf;

use super::LinkageConfig;

/// One joint's constants.
#[derive(Debug, Clone, PartialEq)]
pub struct JointDescription {
    /// Joint name, as in the URDF.
    pub name: String,
    /// Nominal potentiometer gain γ (V/rad).
    pub pot_gain: f64,
    /// Nominal potentiometer offset β (V).
    pub pot_offset: f64,
    /// Mean of the piston and annulus areas over the pressure sensor's volts per pascal
    /// (m² per V), which turns a pressure-difference reading into a force.
    pub area_per_volt: f64,
    /// The cylinder's linkage (its moment arm J(θ)).
    pub linkage: LinkageConfig,
}

/// The arm: its URDF and its joints' constants.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmDescription {
    /// The URDF of the rigid bodies.
    pub urdf: PathBuf,
    /// The joints the arm's file describes.
    pub joints: Vec<JointDescription>,
}
