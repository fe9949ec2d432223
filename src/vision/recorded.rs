//! RGBD frames read back from a recording: `/camera/color/image_raw` (`rgb8`),
//! `/camera/depth/image_raw` (`16UC1` millimetres or `32FC1` metres, REP 118) and
//! `/camera/camera_info`, paired by their stamps, streamed so that a long recording is never
//! held in memory.

use std::collections::BTreeMap;
use std::path::Path;

use super::camera::Intrinsics;
use super::image::{ColorImage, DepthImage, RgbdFrame};
use super::VisionError;
use crate::dataset::messages::{CameraInfo, Image};
use crate::dataset::reader::visit_messages;
use crate::dataset::{topics, DatasetError};

#[derive(Default)]
struct Pending {
    color: Option<ColorImage>,
    depth: Option<DepthImage>,
    info: Option<Intrinsics>,
}

fn at(path: &Path, topic: &str, t: u64, reason: impl std::fmt::Display) -> VisionError {
    VisionError::Format {
        path: path.to_path_buf(),
        reason: format!("{topic} at {t} ns: {reason}"),
    }
}

fn color_of(path: &Path, image: Image) -> Result<ColorImage, VisionError> {
    let t = image.stamp_ns;
    let (w, h) = (image.width as usize, image.height as usize);
    if image.encoding != "rgb8" {
        return Err(at(
            path,
            topics::CAMERA_COLOR,
            t,
            format!("encoding {:?} is not rgb8", image.encoding),
        ));
    }
    let mut rgb = Vec::with_capacity(3 * w * h);
    for row in image.data.chunks_exact(image.step as usize).take(h) {
        let pixels = row.get(..3 * w).ok_or_else(|| {
            at(
                path,
                topics::CAMERA_COLOR,
                t,
                "step is shorter than 3 × width",
            )
        })?;
        rgb.extend_from_slice(pixels);
    }
    Ok(ColorImage {
        width: w,
        height: h,
        rgb,
    })
}

fn depth_of(path: &Path, image: Image) -> Result<DepthImage, VisionError> {
    let t = image.stamp_ns;
    let (w, h) = (image.width as usize, image.height as usize);
    let bytes_per_pixel = match image.encoding.as_str() {
        "16UC1" | "mono16" => 2,
        "32FC1" => 4,
        other => {
            return Err(at(
                path,
                topics::CAMERA_DEPTH,
                t,
                format!("encoding {other:?} is not 16UC1 or 32FC1"),
            ))
        }
    };
    let mut metres = Vec::with_capacity(w * h);
    for row in image.data.chunks_exact(image.step as usize).take(h) {
        let pixels = row.get(..bytes_per_pixel * w).ok_or_else(|| {
            at(
                path,
                topics::CAMERA_DEPTH,
                t,
                "step is shorter than the row",
            )
        })?;
        for p in pixels.chunks_exact(bytes_per_pixel) {
            let z = if bytes_per_pixel == 2 {
                f32::from(u16::from_le_bytes([p[0], p[1]])) / 1000.0
            } else {
                f32::from_le_bytes([p[0], p[1], p[2], p[3]])
            };
            // REP 118: NaN (and 0) mean no depth.
            metres.push(if z.is_finite() && z > 0.0 { z } else { 0.0 });
        }
    }
    Ok(DepthImage {
        width: w,
        height: h,
        metres,
    })
}

fn intrinsics_of(path: &Path, info: &CameraInfo) -> Result<Intrinsics, VisionError> {
    let k = Intrinsics {
        width: info.width as usize,
        height: info.height as usize,
        fx: info.k[0],
        fy: info.k[4],
        cx: info.k[2],
        cy: info.k[5],
        depth_units_per_metre: 1000.0,
    };
    k.validate()
        .map_err(|reason| at(path, topics::CAMERA_INFO, info.stamp_ns, reason))?;
    Ok(k)
}

/// Calls `on_frame` with (stamp in ns, frame, intrinsics) for every stamp that has a colour
/// image, a depth image and camera info, in stamp order of completion; returns how many.
pub fn for_each_recorded_frame(
    path: &Path,
    mut on_frame: impl FnMut(u64, RgbdFrame, Intrinsics) -> Result<(), VisionError>,
) -> Result<usize, VisionError> {
    let mut pending: BTreeMap<u64, Pending> = BTreeMap::new();
    let mut frames = 0;
    let decode = |e: DatasetError| VisionError::Format {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    visit_messages(path, |m| -> Result<(), VisionError> {
        let stamp = match m.topic.as_str() {
            topics::CAMERA_COLOR => {
                let image = Image::decode(&m.data).map_err(decode)?;
                let t = image.stamp_ns;
                pending.entry(t).or_default().color = Some(color_of(path, image)?);
                t
            }
            topics::CAMERA_DEPTH => {
                let image = Image::decode(&m.data).map_err(decode)?;
                let t = image.stamp_ns;
                pending.entry(t).or_default().depth = Some(depth_of(path, image)?);
                t
            }
            topics::CAMERA_INFO => {
                let info = CameraInfo::decode(&m.data).map_err(decode)?;
                let t = info.stamp_ns;
                pending.entry(t).or_default().info = Some(intrinsics_of(path, &info)?);
                t
            }
            _ => return Ok(()),
        };
        let complete = pending
            .get(&stamp)
            .is_some_and(|p| p.color.is_some() && p.depth.is_some() && p.info.is_some());
        if !complete {
            return Ok(());
        }
        if let Some(Pending {
            color: Some(color),
            depth: Some(depth),
            info: Some(info),
        }) = pending.remove(&stamp)
        {
            on_frame(stamp, RgbdFrame::new(color, depth)?, info)?;
            frames += 1;
        }
        Ok(())
    })?;
    Ok(frames)
}
