//! Capturing RGBD frames of the arm while it holds the rod (seed 5.2.4: the rod's size
//! "averaged over 60 frames"): fed the arm's joint angles each control period, it places a
//! fixed camera aimed at the hand once the grasp has settled, then renders a frame every 1/fps
//! seconds until it has as many as asked. `experiment::capture` runs it beside a scenario.

use serde::{Deserialize, Serialize};

use super::camera::{DepthNoise, Intrinsics};
use super::image::RgbdFrame;
use super::render::{RgbdCamera, SceneObject};
use super::scene::{ArmScene, CameraRig};
use super::VisionError;
use crate::objects::Rod;

/// What to capture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CaptureSettings {
    /// Where the camera stands.
    pub rig: CameraRig,
    /// The depth sensor's errors.
    pub noise: DepthNoise,
    /// Intrinsics of the camera.
    pub intrinsics: Intrinsics,
    /// Frames to capture.
    pub frames: usize,
    /// Frame rate (Hz); the Kinect v1 runs at 30.
    pub fps: f64,
    /// Wait after the grasp before the first frame (s).
    pub settle_secs: f64,
}

impl Default for CaptureSettings {
    fn default() -> Self {
        Self {
            rig: CameraRig::default(),
            noise: DepthNoise::default(),
            intrinsics: Intrinsics::kinect(),
            frames: 60,
            fps: 30.0,
            settle_secs: 0.5,
        }
    }
}

/// One captured frame.
#[derive(Debug, Clone, PartialEq)]
pub struct CapturedFrame {
    /// Simulation time (s).
    pub time_secs: f64,
    /// The images.
    pub frame: RgbdFrame,
}

/// Frames of the held rod, taken while a scenario runs.
#[derive(Debug, Clone)]
pub struct HoldCapture {
    scene: ArmScene,
    settings: CaptureSettings,
    camera: Option<RgbdCamera>,
    backdrop: Vec<SceneObject>,
    grasp_secs: Option<f64>,
    next_secs: f64,
    taken: usize,
    seed: u64,
}

impl HoldCapture {
    /// A capture of the arm of URDF text `urdf` holding objects at `grasp_frame`.
    pub fn new(
        urdf: &str,
        grasp_frame: &str,
        settings: CaptureSettings,
        seed: u64,
    ) -> Result<Self, VisionError> {
        if settings.frames == 0 || !(settings.fps.is_finite() && settings.fps > 0.0) {
            return Err(VisionError::Settings(format!(
                "capture of {} frames at {} fps: both must be positive",
                settings.frames, settings.fps
            )));
        }
        settings
            .intrinsics
            .validate()
            .map_err(|e| VisionError::Settings(e.0))?;
        Ok(Self {
            scene: ArmScene::from_urdf(urdf, grasp_frame)?,
            settings,
            camera: None,
            backdrop: Vec::new(),
            grasp_secs: None,
            next_secs: f64::INFINITY,
            taken: 0,
            seed,
        })
    }

    /// Whether every frame has been taken.
    pub fn done(&self) -> bool {
        self.taken >= self.settings.frames
    }

    /// Frames taken so far.
    pub fn taken(&self) -> usize {
        self.taken
    }

    /// The camera, once placed.
    pub fn camera(&self) -> Option<&RgbdCamera> {
        self.camera.as_ref()
    }

    /// Called once per control period with the arm's true joint angles and the rod it holds;
    /// returns a frame when one is due.
    pub fn observe(
        &mut self,
        time_secs: f64,
        angles_rad: &[f64],
        held: Option<&Rod>,
    ) -> Result<Option<CapturedFrame>, VisionError> {
        let Some(rod) = held else {
            return Ok(None);
        };
        if self.done() {
            return Ok(None);
        }
        let grasp = *self.grasp_secs.get_or_insert(time_secs);
        if self.camera.is_none() {
            if time_secs + 1e-9 < grasp + self.settings.settle_secs {
                return Ok(None);
            }
            self.next_secs = time_secs;
        }
        if time_secs + 1e-9 < self.next_secs {
            return Ok(None);
        }
        let mut scene = self.scene.scene(angles_rad, Some(rod))?;
        if self.camera.is_none() {
            let rod_pose = self.scene.grasp_pose(angles_rad)?;
            let target = self
                .scene
                .frame_pose(angles_rad, &self.settings.rig.target_frame)?;
            let mut backdrop = super::render::Scene::default();
            let pose = self.settings.rig.place(
                &target,
                Some(rod_pose.rotation.column(2).into_owned()),
                &mut backdrop,
            )?;
            self.backdrop = backdrop.objects;
            self.camera = Some(RgbdCamera {
                intrinsics: self.settings.intrinsics,
                world_from_camera: pose,
                noise: self.settings.noise,
                color_noise: 2.0,
            });
        }
        let Some(camera) = self.camera.as_ref() else {
            return Ok(None);
        };
        // The wall and floor stay where the rig put them when the camera was placed.
        scene.objects.extend(self.backdrop.iter().cloned());
        let frame_seed = self
            .seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add(self.taken as u64);
        let frame = camera.render(&scene, frame_seed);
        self.taken += 1;
        self.next_secs += 1.0 / self.settings.fps;
        Ok(Some(CapturedFrame { time_secs, frame }))
    }
}
