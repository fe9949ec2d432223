//! The scene the simulated camera sees (seed 5.2.4): the arm's visual shapes from its URDF at
//! the current joint angles, the held rod in red plastic at the grasp frame, and a wall and a
//! floor behind and below the hand; plus where the camera stands ([`CameraRig`]).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::render::{look_at, Scene, SceneObject, Shape};
use super::VisionError;
use crate::dynamics::urdf::build_model;
use crate::dynamics::{forward_kinematics, frame_placement, Data, Model, Transform};
use crate::objects::Rod;

/// The rod's red plastic (sRGB albedo).
pub const ROD_RED: [u8; 3] = [196, 28, 30];
/// The arm's covering.
const ARM_COLOUR: [u8; 3] = [205, 200, 190];
/// The wall behind the arm.
const WALL_COLOUR: [u8; 3] = [110, 125, 150];
/// The floor.
const FLOOR_COLOUR: [u8; 3] = [95, 120, 100];

/// Where the camera looks from, relative to the hand (a fixed camera aimed at the hand when
/// capture starts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraRig {
    /// The frame the camera looks at.
    pub target_frame: String,
    /// Distance from the target (m); the Kinect v1 reads from about 0.8 m.
    pub distance_m: f64,
    /// Direction from the target towards the camera, in world coordinates; its part along the
    /// held rod's axis is removed, so the camera sees the rod side-on.
    pub direction: [f64; 3],
    /// World "up", for the image's orientation.
    pub up: [f64; 3],
    /// Distance of the wall behind the target, seen from the camera (m).
    pub wall_behind_m: f64,
    /// Height of the floor below the target (m).
    pub floor_below_m: f64,
}

impl Default for CameraRig {
    fn default() -> Self {
        Self {
            target_frame: "grasp".into(),
            distance_m: 0.9,
            direction: [1.0, -0.3, 0.35],
            up: [0.0, 0.0, 1.0],
            wall_behind_m: 1.2,
            floor_below_m: 0.6,
        }
    }
}

/// A visual shape attached to a link.
#[derive(Debug, Clone)]
struct LinkVisual {
    frame: usize,
    link_from_visual: Transform,
    geometry: urdf_rs::Geometry,
}

/// The arm's visuals, placed by forward kinematics.
#[derive(Debug, Clone)]
pub struct ArmScene {
    model: Model,
    data: Data,
    visuals: Vec<LinkVisual>,
    grasp_frame: usize,
}

fn transform_of(pose: &urdf_rs::Pose) -> Transform {
    Transform {
        rotation: crate::dynamics::spatial::rotation_from_rpy(
            pose.rpy[0],
            pose.rpy[1],
            pose.rpy[2],
        ),
        translation: Vector3::new(pose.xyz[0], pose.xyz[1], pose.xyz[2]),
    }
}

impl ArmScene {
    /// The arm of URDF text `urdf`, holding objects at link `grasp_frame`.
    pub fn from_urdf(urdf: &str, grasp_frame: &str) -> Result<Self, VisionError> {
        let robot = urdf_rs::read_from_string(urdf)
            .map_err(|e| VisionError::Scene(format!("URDF: {e}")))?;
        let model = build_model(&robot).map_err(|e| VisionError::Scene(e.to_string()))?;
        let mut visuals = Vec::new();
        for link in &robot.links {
            let frame = model.frame_index(&link.name).ok_or_else(|| {
                VisionError::Scene(format!("link {:?} has no frame in the model", link.name))
            })?;
            for visual in &link.visual {
                visuals.push(LinkVisual {
                    frame,
                    link_from_visual: transform_of(&visual.origin),
                    geometry: visual.geometry.clone(),
                });
            }
        }
        let grasp_frame = model.frame_index(grasp_frame).ok_or_else(|| {
            VisionError::Scene(format!("no link {grasp_frame:?} to hold objects at"))
        })?;
        let data = model.data();
        Ok(Self {
            model,
            data,
            visuals,
            grasp_frame,
        })
    }

    /// Joint names in the model's order (the order of `q`).
    pub fn joint_names(&self) -> Vec<String> {
        self.model.joints.iter().map(|j| j.name.clone()).collect()
    }

    fn pose(&mut self, q: &[f64]) -> Result<(), VisionError> {
        forward_kinematics(&self.model, &mut self.data, q)
            .map_err(|e| VisionError::Scene(e.to_string()))
    }

    /// The world pose of frame (link) `name` at joint angles `q`.
    pub fn frame_pose(&mut self, q: &[f64], name: &str) -> Result<Transform, VisionError> {
        let frame = self
            .model
            .frame_index(name)
            .ok_or_else(|| VisionError::Scene(format!("no frame {name:?}")))?;
        self.pose(q)?;
        Ok(frame_placement(&self.model, &self.data, frame))
    }

    /// The world origins of the links from the root to the grasp frame at `q`: the arm as a
    /// polyline (for drawing it).
    pub fn chain_to_grasp(&mut self, q: &[f64]) -> Result<Vec<Vector3<f64>>, VisionError> {
        self.pose(q)?;
        let mut chain = Vec::new();
        let mut at = Some(self.grasp_frame);
        while let Some(f) = at {
            chain.push(frame_placement(&self.model, &self.data, f).translation);
            at = self.model.frames[f]
                .parent_link
                .as_ref()
                .and_then(|p| self.model.frame_index(p));
            if chain.len() > self.model.frames.len() {
                return Err(VisionError::Scene("the link tree has a cycle".into()));
            }
        }
        chain.reverse();
        Ok(chain)
    }

    /// The world pose of the held rod's frame (axis along its z, centred) at `q`.
    pub fn grasp_pose(&mut self, q: &[f64]) -> Result<Transform, VisionError> {
        self.pose(q)?;
        Ok(frame_placement(&self.model, &self.data, self.grasp_frame))
    }

    /// The arm at `q` holding `held` (if any); no backdrop.
    pub fn scene(&mut self, q: &[f64], held: Option<&Rod>) -> Result<Scene, VisionError> {
        self.pose(q)?;
        let mut objects = Vec::new();
        for visual in &self.visuals {
            let world = frame_placement(&self.model, &self.data, visual.frame)
                .compose(&visual.link_from_visual);
            let shape = match &visual.geometry {
                urdf_rs::Geometry::Cylinder { radius, length }
                | urdf_rs::Geometry::Capsule { radius, length } => {
                    let half = world.rotation * Vector3::new(0.0, 0.0, 0.5 * length);
                    Shape::Cylinder {
                        a: world.translation - half,
                        b: world.translation + half,
                        radius: *radius,
                    }
                }
                urdf_rs::Geometry::Sphere { radius } => Shape::Sphere {
                    centre: world.translation,
                    radius: *radius,
                },
                urdf_rs::Geometry::Box { size } => Shape::Cuboid {
                    world_from_box: world,
                    half: Vector3::new(0.5 * size[0], 0.5 * size[1], 0.5 * size[2]),
                },
                // Meshes are not rendered: the arm's URDF uses primitives only.
                urdf_rs::Geometry::Mesh { .. } => continue,
            };
            objects.push(SceneObject {
                name: self.model.frames[visual.frame].name.clone(),
                shape,
                colour: ARM_COLOUR,
            });
        }
        if let Some(rod) = held {
            let grasp = frame_placement(&self.model, &self.data, self.grasp_frame);
            objects.push(rod_object(rod, &grasp));
        }
        Ok(Scene { objects })
    }
}

/// The rod as a red cylinder at `world_from_rod` (axis along its z, centred).
pub fn rod_object(rod: &Rod, world_from_rod: &Transform) -> SceneObject {
    let half = world_from_rod.rotation * Vector3::new(0.0, 0.0, 0.5 * rod.length_m);
    SceneObject {
        name: format!("rod {}", rod.label),
        shape: Shape::Cylinder {
            a: world_from_rod.translation - half,
            b: world_from_rod.translation + half,
            radius: rod.radius_m,
        },
        colour: ROD_RED,
    }
}

impl CameraRig {
    /// The camera pose aimed at `target` (world pose of the target frame) seeing a rod whose
    /// axis is `rod_axis` side-on; the scene gains the rig's wall and floor.
    pub fn place(
        &self,
        target: &Transform,
        rod_axis: Option<Vector3<f64>>,
        scene: &mut Scene,
    ) -> Result<Transform, VisionError> {
        let bad = |what: &str| VisionError::Scene(format!("camera rig: {what}"));
        if !(self.distance_m.is_finite() && self.distance_m > 0.0) {
            return Err(bad("distance_m must be positive"));
        }
        let mut direction = Vector3::from(self.direction)
            .try_normalize(1e-12)
            .ok_or_else(|| bad("direction must be non-zero"))?;
        if let Some(axis) = rod_axis.and_then(|a| a.try_normalize(1e-12)) {
            direction = (direction - axis * axis.dot(&direction))
                .try_normalize(1e-6)
                .ok_or_else(|| bad("direction is along the rod's axis"))?;
        }
        let up = Vector3::from(self.up);
        let eye = target.translation + direction * self.distance_m;
        let pose = look_at(eye, target.translation, up)
            .ok_or_else(|| bad("the viewing direction is parallel to up"))?;
        let forward = -direction;
        scene.objects.push(SceneObject {
            name: "wall".into(),
            shape: Shape::Plane {
                point: target.translation + forward * self.wall_behind_m,
                normal: direction,
            },
            colour: WALL_COLOUR,
        });
        let up_unit = up
            .try_normalize(1e-12)
            .ok_or_else(|| bad("up must be non-zero"))?;
        scene.objects.push(SceneObject {
            name: "floor".into(),
            shape: Shape::Plane {
                point: target.translation - up_unit * self.floor_below_m,
                normal: up_unit,
            },
            colour: FLOOR_COLOUR,
        });
        Ok(pose)
    }
}
