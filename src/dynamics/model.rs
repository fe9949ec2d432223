//! The robot model (immutable, built once) and its scratch data (mutable, one per thread).
//!
//! The model is a fixed-base tree of 1-DoF revolute joints in topological order (a joint's
//! parent always has a smaller index). Multi-DoF joints are chains of 1-DoF joints joined by
//! zero-length, massless links (seed appendix A). Links fixed to a moving link are merged into its
//! body, as Pinocchio does, and remain available as [`Frame`]s for kinematics.

use nalgebra::{DMatrix, DVector, Vector3};

use super::spatial::{ArticulatedInertia, JointAxis, RigidInertia, Transform};
use super::DynamicsError;

/// Standard gravity at the Earth's surface (m/s²), as the seed's simulations use (4.4).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Number of parameters per link in the seed's regressor (A.51): `m, m·b (3), Vec6[I] (6), η`.
pub const PARAMETERS_PER_LINK: usize = 11;

/// One revolute degree of freedom and the body it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Joint name (URDF `<joint name>`).
    pub name: String,
    /// Name of the link this joint moves (URDF `<child>`).
    pub link: String,
    /// Index of the parent joint, or `None` when the parent is the fixed base.
    pub parent: Option<usize>,
    /// Placement of the joint frame in the parent body frame at zero angle.
    pub parent_from_joint: Transform,
    /// Whether `parent_from_joint` has no rotation (precomputed: skips a matrix product).
    pub placement_is_translation: bool,
    /// Rotation axis in the joint frame (unit).
    pub axis: JointAxis,
    /// Inertia of the moving body (the child link plus every link fixed to it), in the joint frame.
    pub inertia: RigidInertia,
    /// Viscous friction coefficient η (N·m·s/rad), URDF `<dynamics damping>`, seed (A.47).
    pub damping: f64,
    /// Position limits (rad), `None` for a continuous joint.
    pub limits: Option<(f64, f64)>,
}

/// A named frame attached to a body (every URDF link has one).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Link name.
    pub name: String,
    /// The URDF joint that attaches this link to its parent link (`None` for the root).
    pub joint: Option<String>,
    /// The parent link (`None` for the root).
    pub parent_link: Option<String>,
    /// The body (joint index) it moves with, or `None` if fixed to the base.
    pub body: Option<usize>,
    /// Placement of the frame in that body's frame (or in the base frame).
    pub body_from_frame: Transform,
    /// Mass of this link alone, as described (kg).
    pub link_mass: f64,
}

/// A kinematic tree of revolute joints with inertias: what the dynamics algorithms need.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Robot name.
    pub name: String,
    /// Name of the root (base) link.
    pub root: String,
    /// Joints in topological order.
    pub joints: Vec<Joint>,
    /// One frame per URDF link, in document order of the tree walk.
    pub frames: Vec<Frame>,
    /// Gravity in the base frame (m/s²).
    pub gravity: Vector3<f64>,
}

impl Model {
    /// Number of degrees of freedom.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Total mass of the moving bodies (kg); the base is not counted.
    pub fn moving_mass(&self) -> f64 {
        self.joints.iter().map(|j| j.inertia.mass).sum()
    }

    /// Total mass of every link, base included (kg).
    pub fn total_mass(&self) -> f64 {
        self.frames.iter().map(|f| f.link_mass).sum()
    }

    /// Index of a joint by name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Index of a frame by link name.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// Checks that a state vector has one entry per DoF and no NaN or infinity.
    pub(crate) fn check_vector(&self, what: &'static str, v: &[f64]) -> Result<(), DynamicsError> {
        if v.len() != self.dof() {
            return Err(DynamicsError::DimensionMismatch {
                what,
                expected: self.dof(),
                found: v.len(),
            });
        }
        if let Some(index) = v.iter().position(|x| !x.is_finite()) {
            return Err(DynamicsError::NonFinite {
                what,
                index,
                value: v[index],
            });
        }
        Ok(())
    }

    /// The inertial parameters γ in the per-link layout of [`PARAMETERS_PER_LINK`] columns:
    /// link `i` holds entries `11 i .. 11 i + 11` = `[m, h (3), Vec6[I_o] (6), η]`.
    pub fn parameters(&self) -> DVector<f64> {
        let mut g = DVector::zeros(self.dof() * PARAMETERS_PER_LINK);
        for (i, j) in self.joints.iter().enumerate() {
            let p = j.inertia.to_parameters();
            let base = i * PARAMETERS_PER_LINK;
            g.as_mut_slice()[base..base + 10].copy_from_slice(&p);
            g[base + 10] = j.damping;
        }
        g
    }

    /// A copy of this model with the inertial parameters γ of [`Model::parameters`].
    pub fn with_parameters(&self, gamma: &[f64]) -> Result<Model, DynamicsError> {
        let expected = self.dof() * PARAMETERS_PER_LINK;
        if gamma.len() != expected {
            return Err(DynamicsError::DimensionMismatch {
                what: "inertial parameters",
                expected,
                found: gamma.len(),
            });
        }
        let mut model = self.clone();
        for (i, j) in model.joints.iter_mut().enumerate() {
            let base = i * PARAMETERS_PER_LINK;
            j.inertia = RigidInertia::from_parameters(&gamma[base..base + 10]);
            j.damping = gamma[base + 10];
        }
        Ok(model)
    }

    /// The permutation from the per-link layout of [`Model::parameters`] to the seed's grouped
    /// layout (A.51): all masses, then all `m·b`, then all `Vec6[I]`, then all `η`.
    /// `grouped[k] = per_link[perm[k]]`.
    pub fn seed_grouped_order(&self) -> Vec<usize> {
        let n = self.dof();
        let mut perm = Vec::with_capacity(n * PARAMETERS_PER_LINK);
        let groups: [std::ops::Range<usize>; 4] = [0..1, 1..4, 4..10, 10..11];
        for g in groups {
            for i in 0..n {
                for k in g.clone() {
                    perm.push(i * PARAMETERS_PER_LINK + k);
                }
            }
        }
        perm
    }

    /// A copy of this model with `inertia` (given in the frame of joint `joint`'s body) rigidly
    /// attached to that body: a grasped object.
    pub fn with_attached(
        &self,
        joint: usize,
        inertia: &RigidInertia,
    ) -> Result<Model, DynamicsError> {
        if joint >= self.dof() {
            return Err(DynamicsError::DimensionMismatch {
                what: "joint index",
                expected: self.dof(),
                found: joint,
            });
        }
        let mut model = self.clone();
        model.joints[joint].inertia = model.joints[joint].inertia.add(inertia);
        Ok(model)
    }

    /// A configuration drawn uniformly within the joint limits (±π for continuous joints).
    pub fn random_configuration(&self, rng: &mut impl rand::Rng) -> Vec<f64> {
        self.joints
            .iter()
            .map(|j| {
                let (lo, hi) = j
                    .limits
                    .unwrap_or((-std::f64::consts::PI, std::f64::consts::PI));
                if hi > lo {
                    rng.random_range(lo..hi)
                } else {
                    lo
                }
            })
            .collect()
    }

    /// Joint indices from `joint` up to the root, `joint` first.
    pub fn ancestors(&self, joint: usize) -> impl Iterator<Item = usize> + '_ {
        std::iter::successors(Some(joint), move |&j| self.joints[j].parent)
    }

    /// Allocates the scratch data for this model.
    pub fn data(&self) -> Data {
        Data::new(self)
    }
}

/// Scratch space and results of the algorithms (Pinocchio's `Data`, MuJoCo's `mjData`).
#[derive(Debug, Clone)]
pub struct Data {
    /// `parent_from_body` for each body at the current configuration.
    pub(crate) local: Vec<Transform>,
    /// `world_from_body` for each body.
    pub(crate) world: Vec<Transform>,
    pub(crate) omega: Vec<Vector3<f64>>,
    pub(crate) vel: Vec<Vector3<f64>>,
    pub(crate) alpha: Vec<Vector3<f64>>,
    pub(crate) acc: Vec<Vector3<f64>>,
    pub(crate) moment: Vec<Vector3<f64>>,
    pub(crate) force: Vec<Vector3<f64>>,
    pub(crate) composite: Vec<RigidInertia>,
    pub(crate) articulated: Vec<ArticulatedInertia>,
    pub(crate) u_ang: Vec<Vector3<f64>>,
    pub(crate) u_lin: Vec<Vector3<f64>>,
    pub(crate) d_inv: Vec<f64>,
    pub(crate) u_scalar: Vec<f64>,
    pub(crate) c_ang: Vec<Vector3<f64>>,
    pub(crate) c_lin: Vec<Vector3<f64>>,
    /// `(sin θ, cos θ)` of each joint at the last placement pass.
    pub(crate) sin_cos: Vec<(f64, f64)>,
    /// Joint axes in world coordinates (regressor scratch).
    pub(crate) axis_world: Vec<Vector3<f64>>,
    /// Joint torques of the last inverse-dynamics call (N·m).
    pub tau: DVector<f64>,
    /// Joint accelerations of the last forward-dynamics call (rad/s²).
    pub qdd: DVector<f64>,
    /// Joint-space mass matrix of the last CRBA call (full, symmetric).
    pub mass_matrix: DMatrix<f64>,
    /// Joint-torque regressor of the last regressor call (n × 11n).
    pub regressor: DMatrix<f64>,
    /// Geometric Jacobian of the last Jacobian call (6 × n, linear rows first).
    pub jacobian: nalgebra::Matrix6xX<f64>,
}

impl Data {
    /// Scratch data sized for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        let v = vec![Vector3::zeros(); n];
        Self {
            local: vec![Transform::identity(); n],
            world: vec![Transform::identity(); n],
            omega: v.clone(),
            vel: v.clone(),
            alpha: v.clone(),
            acc: v.clone(),
            moment: v.clone(),
            force: v.clone(),
            composite: vec![RigidInertia::zero(); n],
            articulated: vec![ArticulatedInertia::default(); n],
            u_ang: v.clone(),
            u_lin: v.clone(),
            d_inv: vec![0.0; n],
            u_scalar: vec![0.0; n],
            c_ang: v.clone(),
            c_lin: v.clone(),
            axis_world: v,
            sin_cos: vec![(0.0, 1.0); n],
            tau: DVector::zeros(n),
            qdd: DVector::zeros(n),
            mass_matrix: DMatrix::zeros(n, n),
            regressor: DMatrix::zeros(n, n * PARAMETERS_PER_LINK),
            jacobian: nalgebra::Matrix6xX::zeros(n),
        }
    }

    /// `world_from_body` of joint `i`'s body after the last kinematics pass.
    pub fn body_placement(&self, i: usize) -> &Transform {
        &self.world[i]
    }
}

/// Sets `data.local[i]` to the body placement at angle `q[i]`.
#[inline]
pub(crate) fn joint_placements(model: &Model, data: &mut Data, q: &[f64]) {
    for (i, joint) in model.joints.iter().enumerate() {
        let placement = &joint.parent_from_joint;
        let (s, c) = q[i].sin_cos();
        data.sin_cos[i] = (s, c);
        let rotation = if joint.placement_is_translation {
            joint.axis.rotation_from(s, c)
        } else {
            joint.axis.post_rotate(&placement.rotation, q[i])
        };
        data.local[i] = Transform {
            rotation,
            translation: placement.translation,
        };
    }
}
