//! Recording a scenario run into a dataset (seed 5.2.2: the 120 s recordings the experts are
//! trained on): each control period's [`Step`] becomes the recording's plain messages.

use super::scenario::Step;
use crate::dataset::messages::ObjectInfo;
use crate::dataset::writer::PneumaticPeriod;
use crate::dataset::{DatasetError, DatasetWriter};

/// Records one control period of a run on a pneumatic robot: `/joint_states` (readings and
/// measured pressure differences), `/desired`, `/pneumatics`, and `/object` when a rod is
/// presented.
pub fn record_step(
    writer: &mut DatasetWriter,
    names: &[String],
    step: &Step,
) -> Result<(), DatasetError> {
    let frame = step.frame;
    let pressures = frame
        .pressures
        .as_ref()
        .ok_or_else(|| DatasetError::Invalid {
            at: "/pneumatics".into(),
            what: "the robot gives no chamber pressures to record".into(),
        })?;
    let difference = pressures.difference_volts();
    writer.record_period(&PneumaticPeriod {
        time_secs: step.time_secs,
        names,
        positions_volts: &frame.positions,
        pressure_difference_volts: &difference,
        desired_volts: step.q_desired_volts,
        p_ext_volts: &pressures.ext_volts,
        p_flex_volts: &pressures.flex_volts,
        u_ext_volts: step.ext_volts,
        u_flex_volts: step.flex_volts,
    })?;
    if let Some(rod) = step.presented {
        let stamp_ns = (step.time_secs * 1e9).round() as u64;
        writer.object(
            stamp_ns,
            &ObjectInfo {
                label: rod.label.clone(),
                length_m: rod.length_m,
                radius_m: rod.radius_m,
                mass_kg: rod.mass_kg,
                measured: false,
            },
        )?;
    }
    Ok(())
}
