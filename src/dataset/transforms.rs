//! The robot's frames as `tf2_msgs/TFMessage` transforms for `/tf` and `/tf_static`, from the
//! URDF's kinematic tree and our forward kinematics, so that Foxglove's 3D panel and Rerun's MCAP
//! import show the moving arm beside `/robot_description` with no custom code.
//!
//! Every URDF link is a frame named after it. A moving joint gives one `/tf` transform per
//! control period (its parent link → its child link, the joint's placement at the recorded true
//! angle); links fixed to a body, or to the base, give one `/tf_static` transform each (the body's
//! link → the fixed link).

use nalgebra::{Rotation3, UnitQuaternion};

use super::messages::{FrameTransform, TfMessage};
use super::DatasetError;
use crate::dynamics::kinematics::forward_kinematics;
use crate::dynamics::model::{Data, Model};
use crate::dynamics::spatial::Transform;

/// A URDF's frames, ready to turn joint angles into transforms.
pub struct RobotFrames {
    model: Model,
    data: Data,
    /// For each recorded joint, its index in the model.
    order: Vec<usize>,
    q: Vec<f64>,
}

/// `(translation, quaternion [x, y, z, w])` of a transform.
pub fn pose_of(t: &Transform) -> ([f64; 3], [f64; 4]) {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(t.rotation));
    let v = t.translation;
    ([v.x, v.y, v.z], [q.i, q.j, q.k, q.w])
}

fn transform(parent: &str, child: &str, t: &Transform) -> FrameTransform {
    let (translation, rotation) = pose_of(t);
    FrameTransform {
        parent: parent.to_string(),
        child: child.to_string(),
        translation,
        rotation,
    }
}

impl RobotFrames {
    /// The frames of URDF text `urdf`, with the recorded joints named `joint_names` (in the
    /// order of the angles given to [`RobotFrames::moving`]).
    pub fn new(urdf: &str, joint_names: &[String]) -> Result<Self, DatasetError> {
        let invalid = |what: String| DatasetError::Invalid {
            at: "/robot_description".into(),
            what,
        };
        let model =
            crate::dynamics::urdf::load_urdf_str(urdf).map_err(|e| invalid(e.to_string()))?;
        let order = joint_names
            .iter()
            .map(|n| {
                model.joint_index(n).ok_or_else(|| {
                    invalid(format!("joint {n:?} is not a moving joint of the URDF"))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        if order.len() != model.dof() {
            return Err(invalid(format!(
                "{} recorded joints for a URDF with {} moving joints",
                order.len(),
                model.dof()
            )));
        }
        let data = Data::new(&model);
        let q = vec![0.0; model.dof()];
        Ok(Self {
            model,
            data,
            order,
            q,
        })
    }

    /// The name of the body a joint moves (its child link), or the root.
    fn body_link(&self, body: Option<usize>) -> &str {
        match body {
            Some(b) => &self.model.joints[b].link,
            None => &self.model.root,
        }
    }

    /// The transforms of links fixed to a body or to the base (`/tf_static`).
    pub fn fixed(&self) -> Vec<FrameTransform> {
        self.model
            .frames
            .iter()
            .filter(|f| f.name != self.body_link(f.body))
            .map(|f| transform(self.body_link(f.body), &f.name, &f.body_from_frame))
            .collect()
    }

    /// The moving joints' transforms at `angles_rad` (recorded order) (`/tf`).
    pub fn moving(&mut self, angles_rad: &[f64]) -> Result<Vec<FrameTransform>, DatasetError> {
        self.place(angles_rad)?;
        Ok(self
            .model
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| transform(self.body_link(j.parent), &j.link, &self.data.local[i]))
            .collect())
    }

    /// Forward kinematics at `angles_rad` (recorded order).
    fn place(&mut self, angles_rad: &[f64]) -> Result<(), DatasetError> {
        if angles_rad.len() != self.order.len() || angles_rad.iter().any(|a| !a.is_finite()) {
            return Err(DatasetError::Invalid {
                at: "/tf".into(),
                what: format!(
                    "want {} finite joint angles, got {:?}",
                    self.order.len(),
                    angles_rad
                ),
            });
        }
        for (&i, &a) in self.order.iter().zip(angles_rad) {
            self.q[i] = a;
        }
        forward_kinematics(&self.model, &mut self.data, &self.q).map_err(|e| {
            DatasetError::Invalid {
                at: "/tf".into(),
                what: e.to_string(),
            }
        })
    }

    /// [`RobotFrames::moving`] into `message` (stamped `stamp_ns`), reusing its frame names when
    /// it already holds this robot's joints: the recording's per-period path.
    pub fn moving_into(
        &mut self,
        stamp_ns: u64,
        angles_rad: &[f64],
        message: &mut TfMessage,
    ) -> Result<(), DatasetError> {
        if message.transforms.len() != self.model.dof() {
            message.transforms = self.moving(angles_rad)?;
        } else {
            self.place(angles_rad)?;
            for (i, t) in message.transforms.iter_mut().enumerate() {
                (t.translation, t.rotation) = pose_of(&self.data.local[i]);
            }
        }
        message.stamp_ns = stamp_ns;
        Ok(())
    }

    /// The world placement of link `name` after [`RobotFrames::moving`] (for checks).
    pub fn world_placement(&self, name: &str) -> Option<Transform> {
        let f = self.model.frame_index(name)?;
        Some(crate::dynamics::kinematics::frame_placement(
            &self.model,
            &self.data,
            f,
        ))
    }

    /// The root link (the world frame of the recording).
    pub fn root(&self) -> &str {
        &self.model.root
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reused_messages_equal_fresh_ones_and_bad_angles_are_refused() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/pneumatic_arm.urdf");
        let urdf = std::fs::read_to_string(path).expect("urdf");
        let model = crate::dynamics::urdf::load_urdf_str(&urdf).expect("model");
        let names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
        let mut frames = RobotFrames::new(&urdf, &names).expect("frames");
        let mut message = TfMessage {
            stamp_ns: 0,
            transforms: Vec::new(),
        };
        for (k, scale) in [0.2, -0.4, 0.7].into_iter().enumerate() {
            let angles: Vec<f64> = (0..names.len()).map(|j| scale * j as f64).collect();
            frames
                .moving_into(k as u64, &angles, &mut message)
                .expect("moving_into");
            assert_eq!(message.transforms, frames.moving(&angles).expect("moving"));
            assert_eq!(message.stamp_ns, k as u64);
        }
        assert!(frames.moving(&[0.0]).is_err());
        assert!(frames.moving(&vec![f64::NAN; names.len()]).is_err());
        let unknown = RobotFrames::new(&urdf, &["no_such_joint".to_string()])
            .err()
            .expect("unknown joint");
        assert!(unknown.to_string().contains("no_such_joint"), "{unknown}");
    }
}
