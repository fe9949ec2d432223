//! The simulated camera beside a scenario (seed 5.2.4, Table 5.3): the arm is driven through
//! the scenario with the rod presented, and while it holds the rod the camera of
//! [`crate::vision::capture::HoldCapture`] renders frames of it, which the vision pipeline
//! measures.

use super::scenario::{run_scenario_observed, Scenario};
use super::ExperimentError;
use crate::objects::Rod;
use crate::sim::PneumaticArm;
use crate::vision::capture::{CaptureSettings, CapturedFrame, HoldCapture};
use crate::vision::{measure_frame, MeasureSettings, ObjectMode, RodSummary};

/// Runs `scenario` on `arm` (built from URDF text `urdf`) with `rod` presented, and calls
/// `on_frame` with each frame captured while the arm holds it. It is an error for the
/// scenario to end before every frame is taken.
pub fn capture_holding(
    arm: &mut PneumaticArm,
    urdf: &str,
    scenario: &Scenario,
    rod: &Rod,
    settings: &CaptureSettings,
    seed: u64,
    mut on_frame: impl FnMut(CapturedFrame) -> Result<(), ExperimentError>,
) -> Result<(), ExperimentError> {
    let grasp_frame = arm.config().grasp_frame.clone();
    let mut capture = HoldCapture::new(urdf, &grasp_frame, settings.clone(), seed)?;
    run_scenario_observed(
        arm,
        scenario,
        Some(rod.clone()),
        seed,
        |_| {},
        |step| -> Result<(), ExperimentError> {
            match capture.observe(step.time_secs, step.angles_rad, step.held)? {
                Some(frame) => on_frame(frame),
                None => Ok(()),
            }
        },
    )?;
    if !capture.done() {
        return Err(ExperimentError::Capture(format!(
            "scenario {:?} ended after {} of {} frames: the arm must hold the rod for {:.1} s \
             (settle {:.1} s, then {} frames at {} fps)",
            scenario.name,
            capture.taken(),
            settings.frames,
            settings.settle_secs + settings.frames as f64 / settings.fps,
            settings.settle_secs,
            settings.frames,
            settings.fps
        )));
    }
    Ok(())
}

/// The rod measured by the simulated camera while the arm holds it in `scenario` (seed
/// Table 5.3): every captured frame through [`measure_frame`] in red mode, summarised.
pub fn measure_holding(
    arm: &mut PneumaticArm,
    urdf: &str,
    scenario: &Scenario,
    rod: &Rod,
    settings: &CaptureSettings,
    seed: u64,
) -> Result<RodSummary, ExperimentError> {
    let k = settings.intrinsics;
    let measure = MeasureSettings::default();
    let mut measurements = Vec::new();
    capture_holding(arm, urdf, scenario, rod, settings, seed, |captured| {
        measurements.push(measure_frame(
            &captured.frame,
            &k,
            ObjectMode::Red,
            &measure,
        )?);
        Ok(())
    })?;
    Ok(RodSummary::of(&measurements))
}
