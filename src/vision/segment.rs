//! Colour segmentation of the red rod with OpenCV (seed 5.2.4): RGB → HSV, two hue bands around
//! red (red wraps at 0/180 in OpenCV's 8-bit hue), an opening and a closing with an elliptic
//! kernel, then the largest 8-connected component.

use opencv::core::{self, Mat, Scalar, Size, Vec3b, CV_32S};
use opencv::imgproc;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

use super::image::ColorImage;
use super::VisionError;

/// HSV thresholds and clean-up of the red mask (OpenCV units: H 0-180, S and V 0-255).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RedThresholds {
    /// Hues up to this are red.
    pub hue_low_max: f64,
    /// Hues from this are red.
    pub hue_high_min: f64,
    /// Least saturation.
    pub saturation_min: f64,
    /// Least value (brightness).
    pub value_min: f64,
    /// Side of the opening kernel (px), removing specks; 0 = none.
    pub open_px: i32,
    /// Side of the closing kernel (px), filling pinholes; 0 = none.
    pub close_px: i32,
    /// The smallest blob that counts as the rod (px).
    pub min_area_px: usize,
}

impl Default for RedThresholds {
    fn default() -> Self {
        Self {
            hue_low_max: 10.0,
            hue_high_min: 170.0,
            saturation_min: 120.0,
            value_min: 70.0,
            open_px: 3,
            close_px: 5,
            min_area_px: 150,
        }
    }
}

/// A binary mask, one byte per pixel (1 = in).
#[derive(Debug, Clone, PartialEq)]
pub struct Mask {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// 0 or 1 per pixel, row-major.
    pub data: Vec<u8>,
}

impl Mask {
    /// How many pixels are in.
    pub fn area(&self) -> usize {
        self.data.iter().filter(|&&m| m != 0).count()
    }
}

fn cv(e: opencv::Error) -> VisionError {
    VisionError::OpenCv(e.to_string())
}

fn cleaned(mask: Mat, op: i32, side: i32) -> Result<Mat, VisionError> {
    if side <= 1 {
        return Ok(mask);
    }
    let kernel =
        imgproc::get_structuring_element_def(imgproc::MORPH_ELLIPSE, Size::new(side, side))
            .map_err(cv)?;
    let mut out = Mat::default();
    imgproc::morphology_ex_def(&mask, &mut out, op, &kernel).map_err(cv)?;
    Ok(out)
}

/// The largest red blob of `color`, or `None` when no blob reaches `min_area_px`.
pub fn segment_red(
    color: &ColorImage,
    thresholds: &RedThresholds,
) -> Result<Option<Mask>, VisionError> {
    let (w, h) = (color.width, color.height);
    if w == 0 || h == 0 || color.rgb.len() != 3 * w * h {
        return Err(VisionError::Mismatch(format!(
            "colour image {w}×{h} holds {} bytes, not {}",
            color.rgb.len(),
            3 * w * h
        )));
    }
    let rows = i32::try_from(h).map_err(|_| VisionError::Mismatch("image too tall".into()))?;
    let cols = i32::try_from(w).map_err(|_| VisionError::Mismatch("image too wide".into()))?;
    let rgb = Mat::new_rows_cols_with_bytes::<Vec3b>(rows, cols, &color.rgb).map_err(cv)?;
    let mut hsv = Mat::default();
    imgproc::cvt_color_def(&rgb, &mut hsv, imgproc::COLOR_RGB2HSV).map_err(cv)?;
    let t = thresholds;
    let mut low = Mat::default();
    core::in_range(
        &hsv,
        &Scalar::new(0.0, t.saturation_min, t.value_min, 0.0),
        &Scalar::new(t.hue_low_max, 255.0, 255.0, 0.0),
        &mut low,
    )
    .map_err(cv)?;
    let mut high = Mat::default();
    core::in_range(
        &hsv,
        &Scalar::new(t.hue_high_min, t.saturation_min, t.value_min, 0.0),
        &Scalar::new(180.0, 255.0, 255.0, 0.0),
        &mut high,
    )
    .map_err(cv)?;
    let mut red = Mat::default();
    core::bitwise_or_def(&low, &high, &mut red).map_err(cv)?;
    let red = cleaned(red, imgproc::MORPH_OPEN, t.open_px)?;
    let red = cleaned(red, imgproc::MORPH_CLOSE, t.close_px)?;
    let mut labels = Mat::default();
    let mut stats = Mat::default();
    let mut centroids = Mat::default();
    let count = imgproc::connected_components_with_stats(
        &red,
        &mut labels,
        &mut stats,
        &mut centroids,
        8,
        CV_32S,
    )
    .map_err(cv)?;
    let mut best: Option<(i32, i32)> = None;
    for label in 1..count {
        let area = *stats
            .at_2d::<i32>(label, imgproc::CC_STAT_AREA)
            .map_err(cv)?;
        if best.is_none_or(|(_, a)| area > a) {
            best = Some((label, area));
        }
    }
    let Some((label, area)) = best else {
        return Ok(None);
    };
    if (area as usize) < t.min_area_px {
        return Ok(None);
    }
    let labels = labels.data_typed::<i32>().map_err(cv)?;
    Ok(Some(Mask {
        width: w,
        height: h,
        data: labels.iter().map(|&l| u8::from(l == label)).collect(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paint(image: &mut ColorImage, u0: usize, u1: usize, v0: usize, v1: usize, rgb: [u8; 3]) {
        for v in v0..v1 {
            for u in u0..u1 {
                let i = 3 * (v * image.width + u);
                image.rgb[i..i + 3].copy_from_slice(&rgb);
            }
        }
    }

    #[test]
    fn the_largest_red_blob_is_the_mask() {
        let mut image = ColorImage::new(64, 48);
        paint(&mut image, 0, 64, 0, 48, [110, 125, 150]);
        paint(&mut image, 10, 40, 20, 26, [196, 28, 30]); // the rod, 180 px
        paint(&mut image, 50, 55, 5, 10, [200, 20, 60]); // a small red speck, 25 px
        paint(&mut image, 45, 60, 30, 45, [40, 160, 60]); // green
        let mask = segment_red(&image, &RedThresholds::default())
            .expect("opencv")
            .expect("found");
        // The elliptic opening rounds the rectangle's four corners.
        assert!((170..=180).contains(&mask.area()), "{}", mask.area());
        assert_eq!(mask.data[23 * 64 + 20], 1);
        assert_eq!(mask.data[7 * 64 + 52], 0);
    }

    #[test]
    fn no_red_is_no_mask_and_bad_buffers_are_refused() {
        let image = ColorImage::new(32, 32);
        assert!(segment_red(&image, &RedThresholds::default())
            .expect("opencv")
            .is_none());
        let broken = ColorImage {
            width: 32,
            height: 32,
            rgb: vec![0; 10],
        };
        let err = segment_red(&broken, &RedThresholds::default()).expect_err("short buffer");
        assert!(err.to_string().contains("holds 10 bytes"), "{err}");
    }
}
