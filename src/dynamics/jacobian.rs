//! Geometric Jacobians of frames (seed A.4-A.5, `J_k = ∂x_k/∂θ`), in world-aligned axes at the
//! frame origin, linear rows first: `[ẋ; ω] = J θ̇` (Pinocchio's `LOCAL_WORLD_ALIGNED`).

use nalgebra::Vector3;

use super::kinematics::{forward_kinematics, frame_placement, joint_axis_in_world};
use super::model::{Data, Model};
use super::DynamicsError;

/// The 6 × n Jacobian of frame `frame` at configuration `q`, written to `data.jacobian`.
pub fn frame_jacobian<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    frame: usize,
) -> Result<&'d nalgebra::Matrix6xX<f64>, DynamicsError> {
    if frame >= model.frames.len() {
        return Err(DynamicsError::UnknownFrame {
            name: format!("#{frame}"),
        });
    }
    forward_kinematics(model, data, q)?;
    let point = frame_placement(model, data, frame).translation;
    data.jacobian.as_mut_slice().fill(0.0);
    if let Some(body) = model.frames[frame].body {
        for k in model.ancestors(body) {
            let (axis, origin) = joint_axis_in_world(model, data, k);
            let lin: Vector3<f64> = axis.cross(&(point - origin));
            let mut col = data.jacobian.column_mut(k);
            col.fixed_rows_mut::<3>(0).copy_from(&lin);
            col.fixed_rows_mut::<3>(3).copy_from(&axis);
        }
    }
    Ok(&data.jacobian)
}
