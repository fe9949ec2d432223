//! Experiment suites (seed 5.3): a TOML names the arm, the checkpoints and the experiments;
//! each experiment runs PID and a learned controller for N seeded trials in parallel on the
//! simulated arm and measures the seed's dependent measure: δ of (5.15) after the grasp
//! (Experiments 2-4, Tables 5.6-5.8) or the tracking error ρ of (5.14) (Experiment 1,
//! Table 5.4). The visual features come from the camera: the rod is measured from simulated
//! RGBD frames (Table 5.3) before its trials.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use perceive::experiment::capture::measure_holding;
use perceive::experiment::scenario::{run_scenario_with, Scenario, Trace};
use perceive::robot::{GraspCue, InverseModel, ObjectFeatures, PidOnly, Robot};
pub use perceive::shard::Shard;
use perceive::sim::{rod, ArmConfig, PneumaticArm, Rod, SimError};
use perceive::vision::capture::CaptureSettings;
use perceive::vision::RodSummary;

use crate::controller::{BeforeGrasp, DnnComputedTorque, VisualComputedTorque};
use crate::stats::{one_sample, welch, Sample, TTest};
use crate::{CandleExpert, CandleGating};

/// A suite file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Suite {
    /// Name, for the report.
    pub name: String,
    /// Arm configuration.
    pub arm: PathBuf,
    /// The gating network over the experts of objects 1-3 (VDNN).
    pub gating: PathBuf,
    /// An expert trained with nothing in the hand, for `before_grasp = "empty_hand"`.
    #[serde(default)]
    pub empty_hand_expert: Option<PathBuf>,
    /// What VDNN feeds forward before its grasp cue says the hand has closed: "pid"
    /// (nothing), "empty_hand" or "mixture".
    #[serde(default)]
    pub before_grasp: BeforeGrasp,
    /// The protocol, fixed before the runs: the grasp cue, the decision rules, the
    /// correction.
    #[serde(default)]
    pub protocol: crate::protocol::Protocol,
    /// What each pipeline of `perceive-eval replicate` records and trains.
    #[serde(default)]
    pub replication: Option<crate::replicate::Replication>,
    /// Seed of the first trial; trial k of every controller uses seed + k.
    #[serde(default)]
    pub seed: u64,
    /// Frames the camera measures each rod over.
    #[serde(default = "default_frames")]
    pub camera_frames: usize,
    /// The grasp experiments.
    #[serde(default, rename = "grasp")]
    pub grasps: Vec<GraspExperiment>,
    /// The tracking experiment.
    #[serde(default)]
    pub tracking: Option<TrackingExperiment>,
}

fn default_frames() -> usize {
    60
}

/// The seed's mean and standard deviation for one controller.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
pub struct SeedFigure {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub sd: f64,
}

/// Experiments 2-4: the Mounoud & Bower trial with one rod.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GraspExperiment {
    /// Name.
    pub name: String,
    /// The seed's table.
    pub table: String,
    /// Scenario (raise, grasp, hold).
    pub scenario: PathBuf,
    /// The rod.
    pub object: String,
    /// Trials per controller.
    pub trials: usize,
    /// The joint δ is read on.
    #[serde(default = "default_joint")]
    pub joint: String,
    /// The period after the grasp δ looks over (s).
    #[serde(default = "default_window")]
    pub window_secs: f64,
    /// The target reading of that joint during the hold (V), for the one-sample test.
    pub target_volts: f64,
    /// A recording of this rod whose camera measurement (`/object` with `measured`) gives the
    /// visual features, as the gate's training recordings gave theirs; without it the camera
    /// measures the rod in this experiment's scenario.
    #[serde(default)]
    pub features_from: Option<PathBuf>,
    /// The seed's VDNN figure.
    pub seed_vdnn: Option<SeedFigure>,
    /// The seed's PID figure.
    pub seed_pid: Option<SeedFigure>,
}

fn default_joint() -> String {
    "elbow_flexion".into()
}

fn default_window() -> f64 {
    0.5
}

/// Experiment 1: tracking a long trajectory holding a rod, PID against DNN CT.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TrackingExperiment {
    /// Name.
    pub name: String,
    /// The seed's table.
    pub table: String,
    /// Scenario (the trajectory).
    pub scenario: PathBuf,
    /// The rod held.
    pub object: String,
    /// The expert trained on that rod (DNN CT).
    pub expert: PathBuf,
    /// Trials per controller.
    pub trials: usize,
    /// Delay penalty α of (5.14), per control period.
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// Longest delay tried (control periods).
    #[serde(default = "default_delay")]
    pub max_delay: usize,
    /// Seconds at the start left out of the error (the grasp).
    #[serde(default)]
    pub skip_secs: f64,
    /// The seed's DNN CT figure.
    pub seed_dnn: Option<SeedFigure>,
    /// The seed's PID figure.
    pub seed_pid: Option<SeedFigure>,
}

fn default_alpha() -> f64 {
    0.01
}

fn default_delay() -> usize {
    50
}

/// Which controller a trial ran.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    /// The cascaded PID alone (5.6)-(5.8).
    Pid,
    /// Visual computed torque with learned models.
    Vdnn,
    /// DNN computed torque with one expert (5.13).
    DnnCt,
}

impl ControllerKind {
    /// The seed's name.
    pub fn label(self) -> &'static str {
        match self {
            ControllerKind::Pid => "PID",
            ControllerKind::Vdnn => "VDNN",
            ControllerKind::DnnCt => "DNN CT",
        }
    }
}

/// One trial.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Trial {
    /// Controller.
    pub controller: ControllerKind,
    /// Seed.
    pub seed: u64,
    /// The dependent measure: δ (V) or ρ; NaN (written as null) when the trial failed.
    #[serde(deserialize_with = "null_as_nan_one")]
    pub measure: f64,
    /// Why the trial has no measure: the simulated arm blew up under the controller (an
    /// unstable controller is a result, not a crash of the suite).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
    /// For tracking, the delay s of (5.14) (control periods).
    pub delay: Option<usize>,
    /// When the grasp happened (s), as the simulation has it (for the report only).
    pub grasp_secs: Option<f64>,
    /// When the protocol's grasp cue (the controller's own signal) said the hand had closed
    /// (s); the load follows it by `grasp_secs − cue_secs`.
    #[serde(default)]
    pub cue_secs: Option<f64>,
    /// Periods where the model failed and PID ran alone.
    pub fallbacks: usize,
    /// The measured joint's readings from 1 s before to 2 s after the grasp (V), one per period.
    pub around_grasp: Vec<f64>,
    /// For a tracking experiment's first trial (the report's Figure 5.11), the measured
    /// joint's desired and measured readings (V), one pair per period over
    /// [`TRACKING_TRACE_SECS`] after the skipped start; empty otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tracking_trace: Vec<[f64; 2]>,
    /// Per joint, the mean squared tracking error (V²) after the first second, no delay
    /// (NaN, written as null, where a trace has none).
    #[serde(deserialize_with = "null_as_nan")]
    pub joint_errors: Vec<f64>,
    /// The true joint angles from 1 s before to 2 s after the grasp (not written to
    /// `results.json`; the report draws the arm from them).
    #[serde(skip)]
    pub window: TrialWindow,
}

/// Reads a number written by serde_json, which writes NaN as null.
fn null_as_nan_one<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v: Option<f64> = Deserialize::deserialize(d)?;
    Ok(v.unwrap_or(f64::NAN))
}

/// Reads numbers written by serde_json, which writes NaN as null.
fn null_as_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let values: Vec<Option<f64>> = Deserialize::deserialize(d)?;
    Ok(values.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

/// A trial's states around the grasp, one row per control period.
#[derive(Debug, Clone, Default)]
pub struct TrialWindow {
    /// Time relative to the grasp (s).
    pub times: Vec<f64>,
    /// The arm's joint names (the columns of `angles_rad`).
    pub joints: Vec<String>,
    /// True joint angles (rad).
    pub angles_rad: Vec<Vec<f64>>,
    /// Whether the rod is held.
    pub holding: Vec<bool>,
}

impl TrialWindow {
    fn of(trace: &Trace) -> Self {
        let Some(g) = trace.grasp_time_secs else {
            return Self::default();
        };
        let mut w = Self {
            joints: trace.joints.clone(),
            ..Self::default()
        };
        for (k, &t) in trace.time_secs.iter().enumerate() {
            if t >= g - 1.0 - 1e-9 && t < g + 2.0 - 1e-9 {
                w.times.push(t - g);
                w.angles_rad
                    .push(trace.angles_rad.get(k).cloned().unwrap_or_default());
                w.holding
                    .push(trace.holding.get(k).copied().unwrap_or(false));
            }
        }
        w
    }
}

/// Keyframes of a representative trial, for the report's image strip: the arm, the rod and the
/// measured joint's link (the elbow) over the window, in world coordinates (m).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct ArmStrip {
    /// Which trial: controller and seed.
    pub trial: String,
    /// Keyframe times relative to the grasp (s).
    pub times: Vec<f64>,
    /// Per keyframe, the links' origins from the root to the grasp frame.
    pub chains: Vec<Vec<[f64; 3]>>,
    /// Per keyframe, the held rod's two ends (when held).
    pub rods: Vec<Option<[[f64; 3]; 2]>>,
    /// The traced link's origin at every period of the window.
    pub trace: Vec<[f64; 3]>,
    /// The traced link.
    pub traced: String,
}

/// Keyframe times of the strip, relative to the grasp (s).
const STRIP_TIMES: [f64; 6] = [-1.0, -0.5, 0.0, 0.5, 1.0, 1.5];

/// The strip of `trial` (its window) on the arm of `config` holding `object`, tracing the link
/// that joint `traced_joint` moves; `None` when the trial has no window.
pub fn arm_strip(
    config: &ArmConfig,
    trial: &Trial,
    object: &Rod,
    traced_joint: &str,
) -> SuiteResult<Option<ArmStrip>> {
    let w = &trial.window;
    if w.times.is_empty() {
        return Ok(None);
    }
    let urdf = perceive::io::read_text(&config.urdf)
        .map_err(|e| SuiteError::Invalid(format!("reading {}: {e}", config.urdf.display())))?;
    let model = perceive::dynamics::urdf::load_urdf_str(&urdf)?;
    let mut scene = perceive::vision::scene::ArmScene::from_urdf(&urdf, &config.grasp_frame)?;
    // the model's order of q from the trace's columns
    let order = scene
        .joint_names()
        .iter()
        .map(|n| joint_index(&w.joints, n))
        .collect::<SuiteResult<Vec<_>>>()?;
    let traced = model
        .joints
        .iter()
        .find(|j| j.name == traced_joint)
        .map(|j| j.link.clone())
        .ok_or_else(|| SuiteError::Invalid(format!("the URDF has no joint {traced_joint:?}")))?;
    let q_at = |k: usize| -> Vec<f64> { order.iter().map(|&c| w.angles_rad[k][c]).collect() };
    let point = |v: perceive::vision::render::Point| [v.x, v.y, v.z];
    let mut strip = ArmStrip {
        trial: format!("{}, seed {}", trial.controller.label(), trial.seed),
        traced: traced.clone(),
        ..ArmStrip::default()
    };
    for k in 0..w.times.len() {
        strip
            .trace
            .push(point(scene.frame_pose(&q_at(k), &traced)?.translation));
    }
    for &t in &STRIP_TIMES {
        let Some(k) = w.times.iter().position(|&s| s >= t - 1e-9) else {
            continue;
        };
        let q = q_at(k);
        strip.times.push(w.times[k]);
        strip
            .chains
            .push(scene.chain_to_grasp(&q)?.into_iter().map(point).collect());
        strip.rods.push(if w.holding[k] {
            let pose = scene.grasp_pose(&q)?;
            let half = pose.rotation.column(2) * (0.5 * object.length_m);
            Some([
                point(pose.translation - half),
                point(pose.translation + half),
            ])
        } else {
            None
        });
    }
    Ok(Some(strip))
}

/// A controller's trials summarised.
#[derive(Debug, Clone, Serialize)]
pub struct ControllerResult {
    /// Controller.
    pub controller: ControllerKind,
    /// The dependent measure over trials.
    pub sample: Option<Sample>,
    /// The seed's figure.
    pub seed: Option<SeedFigure>,
    /// One-sample test against the target (grasp experiments).
    pub against_target: Option<TTest>,
    /// Every trial.
    pub trials: Vec<Trial>,
}

/// An experiment's result.
#[derive(Debug, Clone, Serialize)]
pub struct ExperimentResult {
    /// Name.
    pub name: String,
    /// The seed's table.
    pub table: String,
    /// The rod.
    pub object: String,
    /// The rod's measured features (length, radius in m) the learned controller was given.
    pub features: Vec<f64>,
    /// What the measure is.
    pub measure: String,
    /// The target (V) for grasp experiments.
    pub target_volts: Option<f64>,
    /// PID, then the learned controller.
    pub controllers: Vec<ControllerResult>,
    /// Welch's test, learned − PID.
    pub learned_vs_pid: Option<TTest>,
    /// The gate's weights over its experts for these features (VDNN).
    pub gate_weights: Option<Vec<f64>>,
    /// Joint names, in the order of each trial's `joint_errors`.
    pub joints: Vec<String>,
    /// The learned controller's models and their validation fits.
    pub model_fits: Vec<ModelFit>,
    /// The learned controller's first trial drawn as keyframes (not written to `results.json`).
    #[serde(skip)]
    pub strip: Option<ArmStrip>,
}

/// Errors of a suite run.
pub type SuiteResult<T> = Result<T, SuiteError>;

/// Errors of a suite: its file, its runs, its parts and its report. Each names what it is
/// about (the suite file, the part, the experiment).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SuiteError {
    /// A suite, part or setting that cannot be used (the message names it).
    #[error("{0}")]
    Invalid(String),
    /// A learned controller.
    #[error(transparent)]
    Eval(#[from] crate::EvalError),
    /// The simulated arm.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A run on the simulated arm, or its camera.
    #[error(transparent)]
    Experiment(#[from] perceive::experiment::ExperimentError),
    /// A sharded run's parts.
    #[error(transparent)]
    Shard(#[from] perceive::shard::ShardError),
    /// Drawing or writing the report.
    #[error(transparent)]
    Report(#[from] perceive::report::ReportError),
    /// Writing an output.
    #[error(transparent)]
    Output(#[from] perceive::io::OutputError),
    /// A checkpoint.
    #[error(transparent)]
    Checkpoint(#[from] perceive::checkpoint::CheckpointError),
    /// The arm's model.
    #[error(transparent)]
    Dynamics(#[from] perceive::dynamics::DynamicsError),
    /// The camera's scene.
    #[error(transparent)]
    Vision(#[from] perceive::vision::VisionError),
    /// Writing `results.json`.
    #[error("results.json: {0}")]
    Json(#[from] serde_json::Error),
    /// A folder that cannot be made.
    #[error("{0}")]
    Io(String),
}

impl Suite {
    /// Reads a suite file; relative paths in it are relative to the working directory.
    pub fn load(path: &Path) -> SuiteResult<Self> {
        let text = perceive::io::read_text(path)
            .map_err(|e| SuiteError::Invalid(format!("reading suite {}: {e}", path.display())))?;
        let suite: Suite = toml::from_str(&text)
            .map_err(|e| SuiteError::Invalid(format!("suite {}: {e}", path.display())))?;
        for g in &suite.grasps {
            if g.trials < 2 {
                return Err(SuiteError::Invalid(format!(
                    "suite {}: {} needs at least 2 trials per controller for its statistics",
                    path.display(),
                    g.name
                )));
            }
            if rod(&g.object).is_none() {
                return Err(SuiteError::Invalid(format!(
                    "suite {}: {}: unknown rod {:?}",
                    path.display(),
                    g.name,
                    g.object
                )));
            }
        }
        let names: Vec<&str> = suite
            .tracking
            .iter()
            .map(|t| t.name.as_str())
            .chain(suite.grasps.iter().map(|g| g.name.as_str()))
            .collect();
        suite.protocol.validate(&names).map_err(|e| {
            SuiteError::Invalid(format!("suite {}: [protocol]: {e}", path.display()))
        })?;
        if let Some(t) = &suite.tracking {
            if t.trials < 2 {
                return Err(SuiteError::Invalid(format!(
                    "suite {}: {} needs at least 2 trials",
                    path.display(),
                    t.name
                )));
            }
            if rod(&t.object).is_none() {
                return Err(SuiteError::Invalid(format!(
                    "suite {}: {}: unknown rod {:?}",
                    path.display(),
                    t.name,
                    t.object
                )));
            }
        }
        Ok(suite)
    }
}

/// The rod's length and radius measured by the simulated camera while the arm holds it in
/// the Mounoud & Bower trial (seed 5.2.4).
pub fn measure_features(
    config: &ArmConfig,
    scenario: &Scenario,
    rod: &Rod,
    frames: usize,
    seed: u64,
) -> SuiteResult<(ObjectFeatures, RodSummary)> {
    let urdf = perceive::io::read_text(&config.urdf)
        .map_err(|e| SuiteError::Invalid(format!("reading {}: {e}", config.urdf.display())))?;
    let mut arm = PneumaticArm::new(config.clone(), seed)?;
    let settings = CaptureSettings {
        frames,
        ..CaptureSettings::default()
    };
    let summary = measure_holding(&mut arm, &urdf, scenario, rod, &settings, seed)?;
    match (summary.length_m, summary.radius_m) {
        (Some(l), Some(r)) => Ok((
            ObjectFeatures {
                length_m: l.mean,
                radius_m: r.mean,
            },
            summary,
        )),
        _ => Err(SuiteError::Invalid(format!(
            "the camera found no rod {} in {frames} frames",
            rod.label
        ))),
    }
}

/// The column of joint `name` in a trace (the arm's joint order).
/// The camera's measurement of the rod a recording holds (its `/object` message with
/// `measured` set): length and radius (m).
pub fn recorded_features(path: &Path) -> SuiteResult<ObjectFeatures> {
    perceive::dataset::reader::read_objects(path)
        .map_err(|e| SuiteError::Invalid(format!("reading {}: {e}", path.display())))?
        .into_iter()
        .find(|(_, o)| o.measured)
        .map(|(_, o)| ObjectFeatures {
            length_m: o.length_m,
            radius_m: o.radius_m,
        })
        .ok_or_else(|| {
            SuiteError::Invalid(format!(
                "{} has no camera measurement of its rod (an /object message with measured set)",
                path.display()
            ))
        })
}

/// The protocol's grasp cue on the arm of `config`, from what a controller is told of it.
fn grasp_cue(config: &ArmConfig, protocol: &crate::protocol::Protocol) -> SuiteResult<GraspCue> {
    Ok(PneumaticArm::new(config.clone(), 0)?
        .grasp_cue(protocol.grasp_signal, protocol.grasp_closed_fraction))
}

/// The arm's joint names, in the order of a trace's columns.
fn joint_names(config: &ArmConfig) -> SuiteResult<Vec<String>> {
    Ok(PneumaticArm::new(config.clone(), 0)?.joint_names().to_vec())
}

/// The column of joint `name` among a trace's `names`.
fn joint_index(names: &[String], name: &str) -> SuiteResult<usize> {
    names
        .iter()
        .position(|j| j == name)
        .ok_or_else(|| SuiteError::Invalid(format!("the arm has no joint {name:?}")))
}

fn around_grasp(trace: &Trace, j: usize) -> Vec<f64> {
    let Some(g) = trace.grasp_time_secs else {
        return Vec::new();
    };
    trace
        .time_secs
        .iter()
        .zip(&trace.q_volts)
        .filter(|(t, _)| **t >= g - 1.0 - 1e-9 && **t < g + 2.0 - 1e-9)
        .map(|(_, q)| q[j])
        .collect()
}

/// Seconds of the tracking trace a tracking experiment's first trial keeps.
pub const TRACKING_TRACE_SECS: f64 = 20.0;

/// The desired and measured readings of joint `j` from `from` s over [`TRACKING_TRACE_SECS`].
fn tracking_trace(trace: &Trace, j: usize, from: f64) -> Vec<[f64; 2]> {
    trace
        .time_secs
        .iter()
        .zip(trace.q_desired_volts.iter().zip(&trace.q_volts))
        .filter(|(t, _)| **t >= from - 1e-9 && **t < from + TRACKING_TRACE_SECS - 1e-9)
        .map(|(_, (d, q))| [d[j], q[j]])
        .collect()
}

/// Builds a trial's controller; models are loaded per trial so trials run in parallel.
type MakeController<'a> = dyn Fn() -> SuiteResult<Box<dyn InverseModel>> + Sync + 'a;

/// A trial's dependent measure from its trace, and the delay where (5.14) has one.
type MeasureFn<'a> = dyn Fn(&Trace) -> Option<(f64, Option<usize>)> + Sync + 'a;

/// The `format` of a suite's part files ([`perceive::shard`]). A suite's trials are numbered
/// in the order they are listed (the tracking experiment, then the grasp experiments; in each,
/// PID's trials, then the learned controller's, by trial number) and each shard runs its
/// share; every trial keeps its own seed, so the shards together run exactly the trials of one
/// whole run.
pub const PART_FORMAT: &str = "perceive-eval suite part 2";

/// What an experiment is, apart from its trials: every shard computes the same.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExperimentMeta {
    /// Name.
    pub name: String,
    /// The seed's table.
    pub table: String,
    /// The rod.
    pub object: String,
    /// The rod's measured features (length, radius in m) the learned controller was given.
    pub features: Vec<f64>,
    /// What the measure is.
    pub measure: String,
    /// The target (V) for grasp experiments.
    pub target_volts: Option<f64>,
    /// The gate's weights over its experts for these features (VDNN).
    pub gate_weights: Option<Vec<f64>>,
    /// Joint names, in the order of each trial's `joint_errors`.
    pub joints: Vec<String>,
    /// The controllers (PID, then the learned one) with the seed's figures.
    pub controllers: Vec<(ControllerKind, Option<SeedFigure>)>,
    /// Trials per controller.
    pub trials: usize,
    /// The seed of trial 0 (trial k uses seed + k).
    pub seed: u64,
    /// The learned controller's models and their validation fits.
    #[serde(default)]
    pub model_fits: Vec<ModelFit>,
}

/// A learned model's validation fit from its checkpoint's manifest (seed 5.2.2: the network's
/// Pearson r against the physics model's, fitted on the same windows).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelFit {
    /// The checkpoint (run directory).
    pub checkpoint: String,
    /// The network's validation r.
    pub network_r: Option<f64>,
    /// The physics model's validation r, where the run fitted one.
    pub physics_r: Option<f64>,
    /// The network's validation r per joint (`pearson_r.JOINT` in the manifest).
    #[serde(default)]
    pub network_r_joints: Vec<f64>,
    /// The physics model's validation r per joint.
    #[serde(default)]
    pub physics_r_joints: Vec<f64>,
}

impl ModelFit {
    fn of(checkpoint: impl Into<String>, manifest: &perceive::checkpoint::Manifest) -> Self {
        let per_joint = |prefix: &str| -> Vec<f64> {
            let values: Vec<f64> = manifest
                .joint_names
                .iter()
                .filter_map(|j| manifest.metrics.get(&format!("{prefix}.{j}")).copied())
                .collect();
            if values.len() == manifest.joint_names.len() {
                values
            } else {
                Vec::new()
            }
        };
        Self {
            checkpoint: checkpoint.into(),
            network_r: manifest.metrics.get("pearson_r").copied(),
            physics_r: manifest.metrics.get("physics_pearson_r").copied(),
            network_r_joints: per_joint("pearson_r"),
            physics_r_joints: per_joint("physics_pearson_r"),
        }
    }
}

/// An expert's run directory as the gate at `gating` names it (relative to the gate's run
/// directory, or absolute), with `dir/..` steps folded.
fn expert_dir(gating: &Path, dir: &str) -> String {
    let mut out = PathBuf::new();
    for c in gating.join(dir).components() {
        match c {
            std::path::Component::ParentDir if out.file_name().is_some() => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out.display().to_string()
}

/// The trials of one experiment that one shard ran.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ExperimentPart {
    /// The experiment.
    pub meta: ExperimentMeta,
    /// Per controller (in the order of `meta.controllers`), this shard's trials.
    pub trials: Vec<Vec<Trial>>,
    /// The report's keyframes of the learned controller's first trial, from the shard that
    /// ran it.
    pub strip: Option<ArmStrip>,
}

/// What one shard of a suite found (the whole suite for [`Shard::WHOLE`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SuitePart {
    /// Suite name.
    pub suite: String,
    /// The suite's protocol (the same in every part).
    pub protocol: crate::protocol::Protocol,
    /// The experiments in the order run.
    pub experiments: Vec<ExperimentPart>,
}

/// An experiment ready to run.
struct Prepared<'a> {
    meta: ExperimentMeta,
    scenario: Scenario,
    object: Rod,
    /// The joint whose readings around the grasp are kept.
    joint: usize,
    /// The joint whose link the keyframes trace.
    traced_joint: String,
    /// Where a tracking experiment's first trial starts its tracking trace (s).
    trace_from: Option<f64>,
    measure: Box<MeasureFn<'a>>,
    makers: Vec<Box<MakeController<'a>>>,
    /// The protocol's grasp cue on this arm.
    cue: GraspCue,
}

/// Runs `prepared`'s trials that `shard` takes, numbering them from `*unit` on.
fn run_prepared(
    config: &ArmConfig,
    prepared: Prepared,
    shard: Shard,
    unit: &mut usize,
    progress: &(dyn Fn(&str) + Sync),
) -> SuiteResult<ExperimentPart> {
    let (trials, seed) = (prepared.meta.trials, prepared.meta.seed);
    let mut per_controller = Vec::new();
    for ((kind, _), make) in prepared.meta.controllers.iter().zip(&prepared.makers) {
        let ks: Vec<usize> = (0..trials).filter(|k| shard.takes(*unit + k)).collect();
        *unit += trials;
        progress(&format!(
            "{}: {} of {trials} trials of {}{}",
            prepared.meta.name,
            ks.len(),
            kind.label(),
            if shard == Shard::WHOLE {
                String::new()
            } else {
                format!(" (shard {shard})")
            }
        ));
        let run: Vec<Trial> = ks
            .into_par_iter()
            .map(|k| run_trial(config, &prepared, *kind, make.as_ref(), seed + k as u64))
            .collect::<SuiteResult<_>>()?;
        per_controller.push(run);
    }
    // The learned controller's (the last one's) first trial, where this shard ran it.
    let strip = match per_controller.last().and_then(|t| t.first()) {
        Some(first) if first.seed == seed => {
            arm_strip(config, first, &prepared.object, &prepared.traced_joint)?
        }
        _ => None,
    };
    Ok(ExperimentPart {
        meta: prepared.meta,
        trials: per_controller,
        strip,
    })
}

fn run_trial(
    config: &ArmConfig,
    prepared: &Prepared,
    kind: ControllerKind,
    make: &MakeController,
    trial_seed: u64,
) -> SuiteResult<Trial> {
    let mut arm = PneumaticArm::new(config.clone(), trial_seed)?;
    let mut controller = make()?;
    let trace = match run_scenario_with(
        &mut arm,
        &prepared.scenario,
        Some(prepared.object.clone()),
        trial_seed,
        controller.as_mut(),
        |_| {},
        |_| Ok::<(), SimError>(()),
    ) {
        Ok(trace) => trace,
        Err(e @ SimError::BlowUp { .. }) => {
            return Ok(Trial {
                controller: kind,
                seed: trial_seed,
                measure: f64::NAN,
                failure: Some(e.to_string()),
                delay: None,
                grasp_secs: None,
                cue_secs: None,
                fallbacks: 0,
                around_grasp: Vec::new(),
                tracking_trace: Vec::new(),
                joint_errors: vec![f64::NAN; arm.joint_names().len()],
                window: TrialWindow::default(),
            })
        }
        Err(e) => return Err(e.into()),
    };
    let (value, delay) = (prepared.measure)(&trace).ok_or_else(|| {
        SuiteError::Invalid(format!(
            "{} trial with seed {trial_seed}: no measure (was the rod grasped?)",
            kind.label()
        ))
    })?;
    Ok(Trial {
        controller: kind,
        seed: trial_seed,
        measure: value,
        failure: None,
        delay,
        grasp_secs: trace.grasp_time_secs,
        cue_secs: prepared
            .cue
            .first_closed(
                trace
                    .q_desired_volts
                    .iter()
                    .zip(&trace.q_volts)
                    .map(|(d, q)| (d.as_slice(), q.as_slice())),
            )
            .map(|k| trace.time_secs[k]),
        fallbacks: trace.feed_forward_fallbacks,
        around_grasp: around_grasp(&trace, prepared.joint),
        tracking_trace: match prepared.trace_from {
            Some(from) if trial_seed == prepared.meta.seed => {
                tracking_trace(&trace, prepared.joint, from)
            }
            _ => Vec::new(),
        },
        window: TrialWindow::of(&trace),
        joint_errors: (0..trace.joints.len())
            .map(|j| {
                trace
                    .tracking_error_of(&[j], 100, 0.0, 0)
                    .map_or(f64::NAN, |(e, _)| e)
            })
            .collect(),
    })
}

/// A controller's trials summarised: the sample of the trials that did not fail and its test
/// against `target`.
pub(crate) fn summarise(
    kind: ControllerKind,
    trials: Vec<Trial>,
    seed: Option<SeedFigure>,
    target: Option<f64>,
) -> ControllerResult {
    let values: Vec<f64> = trials
        .iter()
        .filter(|t| t.failure.is_none())
        .map(|t| t.measure)
        .collect();
    let sample = Sample::of(&values);
    ControllerResult {
        controller: kind,
        against_target: sample
            .as_ref()
            .zip(target)
            .and_then(|(s, t)| one_sample(s, t)),
        sample,
        seed,
        trials,
    }
}

/// Welch's test of the learned controller (the second) against PID (the first).
pub(crate) fn learned_vs_pid(controllers: &[ControllerResult]) -> Option<TTest> {
    let pid = controllers.first()?.sample?;
    let learned = controllers.get(1)?.sample?;
    welch(&learned, &pid)
}

/// Prepares one grasp experiment: PID and VDNN on `g.object`, `g.trials` each.
fn prepare_grasp<'a>(
    suite: &'a Suite,
    config: &ArmConfig,
    g: &GraspExperiment,
    progress: &(dyn Fn(&str) + Sync),
) -> SuiteResult<Prepared<'a>> {
    let scenario = Scenario::load(&g.scenario)?;
    let object =
        rod(&g.object).ok_or_else(|| SuiteError::Invalid(format!("unknown rod {:?}", g.object)))?;
    let features = match &g.features_from {
        Some(path) => recorded_features(path)?,
        None => {
            progress(&format!(
                "{}: measuring rod {} with the camera",
                g.name, object.label
            ));
            measure_features(config, &scenario, &object, suite.camera_frames, suite.seed)?.0
        }
    };
    let names = joint_names(config)?;
    let joint = joint_index(&names, &g.joint)?;
    let window = g.window_secs;
    let measure = move |trace: &Trace| trace.delta_after_grasp(joint, window).map(|d| (d, None));
    let pid = || -> SuiteResult<Box<dyn InverseModel>> { Ok(Box::new(PidOnly)) };
    let vdnn_features = features;
    let cue = grasp_cue(config, &suite.protocol)?;
    let vdnn = move || -> SuiteResult<Box<dyn InverseModel>> {
        let gating = CandleGating::load(&suite.gating)?;
        let empty = match &suite.empty_hand_expert {
            Some(p) => Some(CandleExpert::load(p)?),
            None => None,
        };
        Ok(Box::new(VisualComputedTorque::new(
            gating,
            vdnn_features,
            empty,
            suite.before_grasp,
            cue,
        )?))
    };
    let (weights, model_fits) = {
        let gating = CandleGating::load(&suite.gating)?;
        let fits = gating
            .manifest
            .experts
            .iter()
            .zip(&gating.experts)
            .map(|(r, e)| ModelFit::of(expert_dir(&suite.gating, &r.dir), &e.manifest))
            .collect::<Vec<_>>();
        let weights =
            VisualComputedTorque::new(gating, features, None, BeforeGrasp::Pid, cue)?.weights()?;
        (weights, fits)
    };
    Ok(Prepared {
        meta: ExperimentMeta {
            name: g.name.clone(),
            table: g.table.clone(),
            object: g.object.clone(),
            features: features.values().to_vec(),
            measure: format!(
                "δ (5.15): {} reading farthest from the target over {window} s after the grasp (V)",
                g.joint
            ),
            target_volts: Some(g.target_volts),
            gate_weights: Some(weights),
            joints: names,
            controllers: vec![
                (ControllerKind::Pid, g.seed_pid),
                (ControllerKind::Vdnn, g.seed_vdnn),
            ],
            trials: g.trials,
            seed: suite.seed,
            model_fits,
        },
        scenario,
        object,
        joint,
        traced_joint: g.joint.clone(),
        trace_from: None,
        measure: Box::new(measure),
        makers: vec![Box::new(pid), Box::new(vdnn)],
        cue,
    })
}

/// Prepares the tracking experiment: PID and DNN CT with the rod's own expert.
fn prepare_tracking<'a>(
    suite: &Suite,
    config: &ArmConfig,
    t: &'a TrackingExperiment,
) -> SuiteResult<Prepared<'a>> {
    let scenario = Scenario::load(&t.scenario)?;
    let object =
        rod(&t.object).ok_or_else(|| SuiteError::Invalid(format!("unknown rod {:?}", t.object)))?;
    let skip = (t.skip_secs / 0.01).round() as usize;
    let (alpha, max_delay) = (t.alpha, t.max_delay);
    // The arm's joints: the hand, closed on the rod, cannot reach its target and would only
    // add the same constant error to both controllers.
    let names = joint_names(config)?;
    let hand = joint_index(&names, &config.hand_joint)?;
    let joints: Vec<usize> = (0..names.len()).filter(|&j| j != hand).collect();
    let measure = move |trace: &Trace| {
        trace
            .tracking_error_of(&joints, skip, alpha, max_delay)
            .map(|(rho, s)| (rho, Some(s)))
    };
    let elbow = joint_index(&names, "elbow_flexion")?;
    let tracking_expert = CandleExpert::load(&t.expert)?;
    let pid = || -> SuiteResult<Box<dyn InverseModel>> { Ok(Box::new(PidOnly)) };
    let dnn = || -> SuiteResult<Box<dyn InverseModel>> {
        Ok(Box::new(DnnComputedTorque::new(CandleExpert::load(
            &t.expert,
        )?)?))
    };
    Ok(Prepared {
        meta: ExperimentMeta {
            name: t.name.clone(),
            table: t.table.clone(),
            object: t.object.clone(),
            features: Vec::new(),
            measure: format!("ρ (5.14): mean squared tracking error over the arm's joints, the hand left out (V²), plus {alpha} per period of delay"),
            target_volts: None,
            gate_weights: None,
            joints: names,
            controllers: vec![
                (ControllerKind::Pid, t.seed_pid),
                (ControllerKind::DnnCt, t.seed_dnn),
            ],
            trials: t.trials,
            seed: suite.seed,
            model_fits: vec![ModelFit::of(t.expert.display().to_string(), &tracking_expert.manifest)],
        },
        scenario,
        object,
        joint: elbow,
        traced_joint: "elbow_flexion".into(),
        trace_from: Some(t.skip_secs),
        measure: Box::new(measure),
        makers: vec![Box::new(pid), Box::new(dnn)],
        cue: grasp_cue(config, &suite.protocol)?,
    })
}

/// Runs the trials of `suite` that `shard` takes (all of them for [`Shard::WHOLE`]): the
/// tracking experiment, then the grasp experiments.
pub fn run_suite(
    suite: &Suite,
    config: &ArmConfig,
    shard: Shard,
    progress: &(dyn Fn(&str) + Sync),
) -> SuiteResult<SuitePart> {
    let mut unit = 0;
    let mut experiments = Vec::new();
    if let Some(t) = &suite.tracking {
        let prepared = prepare_tracking(suite, config, t)?;
        experiments.push(run_prepared(config, prepared, shard, &mut unit, progress)?);
    }
    for g in &suite.grasps {
        let prepared = prepare_grasp(suite, config, g, progress)?;
        experiments.push(run_prepared(config, prepared, shard, &mut unit, progress)?);
    }
    Ok(SuitePart {
        suite: suite.name.clone(),
        protocol: suite.protocol.clone(),
        experiments,
    })
}

/// Runs one grasp experiment of `suite`, all its trials, on its own.
pub fn run_grasp(
    suite: &Suite,
    config: &ArmConfig,
    g: &GraspExperiment,
    progress: &(dyn Fn(&str) + Sync),
) -> SuiteResult<ExperimentResult> {
    let prepared = prepare_grasp(suite, config, g, progress)?;
    run_alone(suite, config, prepared, progress)
}

/// Runs a tracking experiment of `suite`, all its trials, on its own.
pub fn run_tracking(
    suite: &Suite,
    config: &ArmConfig,
    t: &TrackingExperiment,
    progress: &(dyn Fn(&str) + Sync),
) -> SuiteResult<ExperimentResult> {
    let prepared = prepare_tracking(suite, config, t)?;
    run_alone(suite, config, prepared, progress)
}

/// The result of one prepared experiment run whole.
fn run_alone(
    suite: &Suite,
    config: &ArmConfig,
    prepared: Prepared<'_>,
    progress: &(dyn Fn(&str) + Sync),
) -> SuiteResult<ExperimentResult> {
    let name = prepared.meta.name.clone();
    let experiment = run_prepared(config, prepared, Shard::WHOLE, &mut 0, progress)?;
    let part = SuitePart {
        suite: suite.name.clone(),
        protocol: suite.protocol.clone(),
        experiments: vec![experiment],
    };
    let (_, _, mut results) = assemble(&[(name.clone(), Shard::WHOLE, part)])?;
    results
        .pop()
        .ok_or_else(|| SuiteError::Invalid(format!("{name}: no result")))
}

/// The experiments' results from the parts of every shard of one suite run (one part for a
/// whole run), each with the name it was read from: trials in seed order, summaries and tests
/// over all of them. The same trials give the same results, however they were sharded. Parts
/// from different suites, shard counts or settings, a missing or repeated shard, and a trial
/// missing or run twice are errors naming the part.
pub fn assemble(
    parts: &[(String, Shard, SuitePart)],
) -> SuiteResult<(String, crate::protocol::Protocol, Vec<ExperimentResult>)> {
    perceive::shard::check_complete(parts.iter().map(|(name, shard, _)| (name.as_str(), *shard)))?;
    let Some((first_name, _, first)) = parts.first() else {
        return Err(SuiteError::Invalid("no parts to merge".to_string()));
    };
    for (name, _, part) in parts {
        let same = part.suite == first.suite
            && part.protocol == first.protocol
            && part.experiments.len() == first.experiments.len()
            && part
                .experiments
                .iter()
                .zip(&first.experiments)
                .all(|(a, b)| {
                    a.meta == b.meta
                        && a.trials.len() == a.meta.controllers.len()
                        && a.trials
                            .iter()
                            .flatten()
                            .all(|t| t.measure.is_finite() != t.failure.is_some())
                });
        if !same {
            return Err(SuiteError::Invalid(format!("{name}: its experiments differ from {first_name}'s (another suite file, --trials or \
             checkpoints?)")));
        }
    }
    let mut results = Vec::new();
    for (e, exp) in first.experiments.iter().enumerate() {
        let meta = &exp.meta;
        if !matches!(meta.features.len(), 0 | 2) {
            return Err(SuiteError::Invalid(format!(
                "{first_name}: {}: {} visual features where the camera measures two (the rod's \
             length and radius) or none are given",
                meta.name,
                meta.features.len()
            )));
        }
        let mut controllers = Vec::new();
        for (c, (kind, seed_figure)) in meta.controllers.iter().enumerate() {
            let mut trials: Vec<Trial> = parts
                .iter()
                .flat_map(|(_, _, p)| p.experiments[e].trials[c].iter().cloned())
                .collect();
            trials.sort_by_key(|t| t.seed);
            let seeds_whole = trials
                .iter()
                .map(|t| t.seed)
                .eq(meta.seed..meta.seed + meta.trials as u64)
                && trials.iter().all(|t| t.controller == *kind);
            if !seeds_whole {
                return Err(SuiteError::Invalid(format!(
                    "{}: {} has {} trials in the parts where the suite runs {} (a part run with \
                 other settings?)",
                    meta.name,
                    kind.label(),
                    trials.len(),
                    meta.trials
                )));
            }
            controllers.push(summarise(*kind, trials, *seed_figure, meta.target_volts));
        }
        let strip = parts
            .iter()
            .find_map(|(_, _, p)| p.experiments[e].strip.clone());
        results.push(ExperimentResult {
            name: meta.name.clone(),
            table: meta.table.clone(),
            object: meta.object.clone(),
            features: meta.features.clone(),
            measure: meta.measure.clone(),
            target_volts: meta.target_volts,
            learned_vs_pid: learned_vs_pid(&controllers),
            controllers,
            gate_weights: meta.gate_weights.clone(),
            joints: meta.joints.clone(),
            model_fits: meta.model_fits.clone(),
            strip,
        });
    }
    Ok((first.suite.clone(), first.protocol.clone(), results))
}
