//! Forward kinematics: the world placement of every body and frame (seed A.1-A.3: `r_k`,
//! `s_k = r_1 ⋯ r_k`, and the joint axes `v_k = s_{k-1} u_k` in world coordinates).

use nalgebra::Vector3;

use super::model::{joint_placements, Data, Model};
use super::spatial::Transform;
use super::DynamicsError;

/// Computes `world_from_body` for every body at configuration `q` (stored in `data`).
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), DynamicsError> {
    model.check_vector("q", q)?;
    joint_placements(model, data, q);
    update_world_placements(model, data);
    Ok(())
}

/// World placements from the local ones already in `data`.
#[inline]
pub(crate) fn update_world_placements(model: &Model, data: &mut Data) {
    for (i, joint) in model.joints.iter().enumerate() {
        data.world[i] = match joint.parent {
            Some(p) => data.world[p].compose(&data.local[i]),
            None => data.local[i],
        };
    }
}

/// `world_from_frame` of frame `frame` after [`forward_kinematics`].
pub fn frame_placement(model: &Model, data: &Data, frame: usize) -> Transform {
    let f = &model.frames[frame];
    match f.body {
        Some(b) => data.world[b].compose(&f.body_from_frame),
        None => f.body_from_frame,
    }
}

/// World axis `v_k` of joint `k` (A.3) and the world position of its origin, after
/// [`forward_kinematics`].
pub fn joint_axis_in_world(model: &Model, data: &Data, k: usize) -> (Vector3<f64>, Vector3<f64>) {
    let w = &data.world[k];
    (w.rotation * model.joints[k].axis.vector(), w.translation)
}
