//! Articulated-body dynamics and inertial-parameter identification (seed chapter 4, 4.2-4.3.1,
//! appendices A, B and C), in f64 with nalgebra.
//!
//! The layout follows Pinocchio's: an immutable [`Model`] built once from a URDF, a mutable
//! [`Data`] of scratch space, and one free function per algorithm:
//!
//! | algorithm | file | seed |
//! |---|---|---|
//! | forward kinematics, frame placements | [`kinematics`] | A.1-A.3 |
//! | geometric Jacobians | [`jacobian`] | A.4-A.5 |
//! | inverse dynamics (RNEA), bias and gravity torques | [`rnea`] | A.6-A.7, A.47 |
//! | mass matrix (CRBA) | [`crba`] | A.8 |
//! | forward dynamics (ABA; CRBA + Cholesky) | [`aba`] | A.6 |
//! | joint-torque regressor, known/unknown split | [`regressor`] | A.49-A.51, B.1-B.2 |
//! | base parameters | [`base_parameters`] | — |
//! | physical consistency | [`consistency`] | — |
//! | ellipsoid objects | [`ellipsoid`] | 4.7-4.17, C.1-C.11 |
//! | Bayesian density estimation | [`density`] | 4.19, C.13 |
//!
//! ```
//! use perceive::dynamics::{load_urdf_file, rnea, aba};
//! let model = load_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/human_arm_7dof.urdf")).unwrap();
//! let mut data = model.data();
//! let (q, qd, qdd) = (vec![0.3; 7], vec![0.1; 7], vec![-0.5; 7]);
//! let tau = rnea(&model, &mut data, &q, &qd, &qdd).unwrap().clone();
//! let back = aba(&model, &mut data, &q, &qd, tau.as_slice()).unwrap();
//! assert!((back[3] - qdd[3]).abs() < 1e-9);
//! ```

pub mod aba;
pub mod base_parameters;
pub mod consistency;
pub mod crba;
pub mod density;
pub mod ellipsoid;
pub mod jacobian;
pub mod kinematics;
pub mod model;
pub mod regressor;
pub mod rnea;
pub mod spatial;
pub mod urdf;

pub use aba::{aba, forward_dynamics_crba};
pub use base_parameters::{base_parameters, BaseParameters};
pub use consistency::{check_model_parameters, check_parameters, InertiaViolation};
pub use crba::{crba, mass_matrix_and_bias};
pub use density::{DensityBelief, ObjectTrial};
pub use ellipsoid::{CompositeObject, Part, Shape};
pub use jacobian::frame_jacobian;
pub use kinematics::{forward_kinematics, frame_placement};
pub use model::{Data, Frame, Joint, Model, PARAMETERS_PER_LINK, STANDARD_GRAVITY};
pub use regressor::{joint_torque_regressor, ParameterSplit};
pub use rnea::{bias_forces, gravity_torques, rnea};
pub use spatial::{JointAxis, RigidInertia, Transform};
pub use urdf::{load_urdf_file, load_urdf_str};

/// Errors of the dynamics module; each names the offending item.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DynamicsError {
    /// The URDF file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// File path.
        path: String,
        /// OS error.
        message: String,
    },
    /// The URDF is not well-formed or not a tree.
    #[error("{source_name}: malformed URDF: {message}")]
    Urdf {
        /// File or robot name.
        source_name: String,
        /// What the parser said.
        message: String,
    },
    /// An error in a URDF file's contents, with the file it came from.
    #[error("{path}: {source}")]
    InFile {
        /// File path.
        path: String,
        /// What is wrong in it.
        source: Box<DynamicsError>,
    },
    /// A joint type that perceive does not model.
    #[error("joint {joint:?} (child link {link:?}) has type {kind:?}; supported types are revolute, continuous and fixed")]
    UnsupportedJoint {
        /// Joint name.
        joint: String,
        /// Its child link.
        link: String,
        /// The type found.
        kind: String,
    },
    /// A joint whose description is unusable.
    #[error("joint {joint:?}: {reason}")]
    InvalidJoint {
        /// Joint name.
        joint: String,
        /// What is wrong.
        reason: String,
    },
    /// A link whose description is unusable.
    #[error("link {link:?}: {reason}")]
    InvalidLink {
        /// Link name.
        link: String,
        /// What is wrong.
        reason: String,
    },
    /// A link's inertia is not physically consistent.
    #[error("link {link:?}: {violation}")]
    InconsistentInertia {
        /// Link name.
        link: String,
        /// The violation.
        violation: InertiaViolation,
    },
    /// A vector or matrix has the wrong size.
    #[error("{what} has {found} entries, expected {expected}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Expected size.
        expected: usize,
        /// Size found.
        found: usize,
    },
    /// A state entry is NaN or infinite.
    #[error("{what}[{index}] = {value} is not finite")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// Entry index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A frame name or index that the model does not have.
    #[error("no frame {name:?} in the model")]
    UnknownFrame {
        /// The name asked for.
        name: String,
    },
    /// The mass matrix could not be factored.
    #[error("mass matrix of the {dof}-DoF model is not positive definite")]
    SingularMassMatrix {
        /// Degrees of freedom.
        dof: usize,
    },
    /// An ellipsoid object part is unusable.
    #[error("object part {part}: {reason}")]
    InvalidObject {
        /// Part index.
        part: usize,
        /// What is wrong.
        reason: String,
    },
    /// A density belief or its update is unusable.
    #[error("density belief: {reason}")]
    InvalidBelief {
        /// What is wrong.
        reason: String,
    },
}
