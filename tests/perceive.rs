//! Integration tests of the root package, one binary (see tests/perceive/ for the modules).

mod perceive {
    mod affordance;
    mod cli;
    pub mod common;
    mod corrupt;
    mod dataset;
    mod density;
    mod dynamics_properties;
    mod layers;
    mod mcap_conformance;
    mod oculomotor;
    mod physics_model;
    mod pinocchio_golden;
    mod pneumatics;
    mod rapier_mirror;
    mod saliency;
    mod sim;
    mod urdf_errors;
    #[cfg(feature = "rerun")]
    mod viewer;
    mod vision;
}
