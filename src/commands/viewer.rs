//! A simulated run in the Rerun viewer (cargo feature `rerun`, off by default): the arm as the
//! links' polyline, the held rod, the camera's pose, intrinsics, colour and depth images, and the
//! depth back-projected to a coloured point cloud in the world, on a `sim_time` timeline. The
//! stream goes to a spawned viewer or to an `.rrd` file.

use anyhow::{Context, Result};

use perceive::experiment::Trace;
use perceive::sim::Rod;
use perceive::vision::capture::{CaptureSettings, HoldCapture};
use perceive::vision::render::Point;
use perceive::vision::scene::ArmScene;

/// Where the stream goes.
pub enum Sink<'a> {
    /// A Rerun viewer, spawned.
    Spawn,
    /// An `.rrd` file.
    Save(&'a std::path::Path),
}

/// Every `CLOUD_STRIDE`-th pixel in each direction goes into the point cloud.
const CLOUD_STRIDE: usize = 4;

fn f32s(p: &Point) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

/// Streams `trace` (a run of the arm of URDF text `urdf`, holding `object` at `grasp_frame`) to
/// `sink`; the camera renders as `perceive record` does, seeded by `seed`.
pub fn stream(
    sink: Sink<'_>,
    urdf: &str,
    grasp_frame: &str,
    trace: &Trace,
    object: Option<&Rod>,
    seed: u64,
) -> Result<()> {
    let builder = rerun::RecordingStreamBuilder::new("perceive");
    let rec = match sink {
        Sink::Spawn => builder.spawn().context("spawning the Rerun viewer")?,
        Sink::Save(path) => builder
            .save(path)
            .with_context(|| format!("writing {}", path.display()))?,
    };
    let mut scene = ArmScene::from_urdf(urdf, grasp_frame)?;
    let order: Vec<usize> = scene
        .joint_names()
        .iter()
        .map(|n| {
            trace
                .joints
                .iter()
                .position(|j| j == n)
                .with_context(|| format!("the trace has no joint {n:?}"))
        })
        .collect::<Result<_>>()?;
    let settings = CaptureSettings::default();
    let intrinsics = settings.intrinsics;
    let mut capture = match object {
        Some(_) => Some(HoldCapture::new(urdf, grasp_frame, settings, seed)?),
        None => None,
    };
    rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
    let mut camera_logged = false;
    for (k, &t) in trace.time_secs.iter().enumerate() {
        rec.set_duration_secs("sim_time", t);
        let angles = &trace.angles_rad[k];
        let q: Vec<f64> = order.iter().map(|&c| angles[c]).collect();
        let held = if trace.holding.get(k).copied().unwrap_or(false) {
            object
        } else {
            None
        };
        log_arm(&rec, &mut scene, &q, held)?;
        let Some(cap) = capture.as_mut() else {
            continue;
        };
        let rod = held.cloned();
        let Some(captured) = cap.observe(t, angles, rod.as_ref())? else {
            continue;
        };
        let Some(camera) = cap.camera() else {
            continue;
        };
        if !camera_logged {
            log_camera(&rec, &camera.world_from_camera, &intrinsics)?;
            camera_logged = true;
        }
        log_frame(
            &rec,
            &captured.frame,
            &camera.world_from_camera,
            &intrinsics,
        )?;
    }
    rec.flush_blocking()?;
    Ok(())
}

/// The arm's links and joints at angles `q`, and the rod when it is held.
fn log_arm(
    rec: &rerun::RecordingStream,
    scene: &mut ArmScene,
    q: &[f64],
    held: Option<&Rod>,
) -> Result<()> {
    let chain: Vec<[f32; 3]> = scene.chain_to_grasp(q)?.iter().map(f32s).collect();
    rec.log(
        "world/arm/links",
        &rerun::LineStrips3D::new([chain.clone()])
            .with_radii([0.012])
            .with_colors([rerun::Color::from_rgb(60, 60, 60)]),
    )?;
    rec.log(
        "world/arm/joints",
        &rerun::Points3D::new(chain).with_radii([0.018]),
    )?;
    match held {
        Some(rod) => {
            let pose = scene.grasp_pose(q)?;
            let half = pose.rotation.column(2) * (0.5 * rod.length_m);
            rec.log(
                "world/arm/rod",
                &rerun::LineStrips3D::new([[
                    f32s(&(pose.translation - half)),
                    f32s(&(pose.translation + half)),
                ]])
                .with_radii([rod.radius_m as f32])
                .with_colors([rerun::Color::from_rgb(220, 30, 30)]),
            )?;
        }
        None => rec.log("world/arm/rod", &rerun::Clear::flat())?,
    }
    Ok(())
}

/// The camera's pose and intrinsics, once it is placed.
fn log_camera(
    rec: &rerun::RecordingStream,
    pose: &perceive::dynamics::Transform,
    intrinsics: &perceive::vision::Intrinsics,
) -> Result<()> {
    let r = pose.rotation;
    let columns = [0, 1, 2].map(|c| [r[(0, c)] as f32, r[(1, c)] as f32, r[(2, c)] as f32]);
    rec.log_static(
        "world/camera",
        &rerun::Transform3D::from_translation_mat3x3(f32s(&pose.translation), columns),
    )?;
    rec.log_static(
        "world/camera",
        // K by columns: [fx 0 cx; 0 fy cy; 0 0 1]
        &rerun::Pinhole::new([
            [intrinsics.fx as f32, 0.0, 0.0],
            [0.0, intrinsics.fy as f32, 0.0],
            [intrinsics.cx as f32, intrinsics.cy as f32, 1.0],
        ])
        .with_resolution([intrinsics.width as f32, intrinsics.height as f32]),
    )?;
    Ok(())
}

/// One RGBD frame: the colour and depth images, and the depth as a point cloud in the world,
/// coloured by the registered image.
fn log_frame(
    rec: &rerun::RecordingStream,
    frame: &perceive::vision::RgbdFrame,
    pose: &perceive::dynamics::Transform,
    intrinsics: &perceive::vision::Intrinsics,
) -> Result<()> {
    let (w, h) = (frame.color.width, frame.color.height);
    rec.log(
        "world/camera/color",
        &rerun::Image::from_rgb24(frame.color.rgb.clone(), [w as u32, h as u32]),
    )?;
    let depth: Vec<u8> = frame
        .depth
        .to_u16(1000.0)
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    rec.log(
        "world/camera/depth",
        &rerun::DepthImage::from_gray16(depth, [w as u32, h as u32]).with_meter(1000.0),
    )?;
    let (mut points, mut colors) = (Vec::new(), Vec::new());
    for v in (0..h).step_by(CLOUD_STRIDE) {
        for u in (0..w).step_by(CLOUD_STRIDE) {
            let z = frame.depth.at(u, v) as f64;
            if z <= 0.0 {
                continue;
            }
            let ray = intrinsics.ray(u as f64, v as f64);
            let p = pose.transform_point(&Point::new(ray[0] * z, ray[1] * z, z));
            points.push(f32s(&p));
            let i = 3 * (v * w + u);
            let c = &frame.color.rgb[i..i + 3];
            colors.push(rerun::Color::from_rgb(c[0], c[1], c[2]));
        }
    }
    rec.log(
        "world/cloud",
        &rerun::Points3D::new(points)
            .with_colors(colors)
            .with_radii([0.002]),
    )?;
    Ok(())
}
