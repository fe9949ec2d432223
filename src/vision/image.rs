//! Colour and depth images of an RGBD frame, and their PNG files: 8-bit colour (any PNG colour
//! type, read as RGB) and 16-bit grayscale depth in [`Intrinsics::depth_units_per_metre`]
//! units, 0 = no depth.
//!
//! [`Intrinsics::depth_units_per_metre`]: super::Intrinsics::depth_units_per_metre

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use super::{Intrinsics, VisionError};
use crate::dataset::messages::{CameraInfo, Image};
use crate::dataset::writer::CAMERA_FRAME;

/// An 8-bit RGB image, rows top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct ColorImage {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// R, G, B per pixel, row-major.
    pub rgb: Vec<u8>,
}

/// A depth image in metres; 0 means the sensor reported no depth there.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    /// Width (px).
    pub width: usize,
    /// Height (px).
    pub height: usize,
    /// Depth z (m) per pixel, row-major; 0 = none.
    pub metres: Vec<f32>,
}

/// A registered colour + depth pair.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbdFrame {
    /// The colour image.
    pub color: ColorImage,
    /// The depth image, pixel for pixel with the colour.
    pub depth: DepthImage,
}

impl RgbdFrame {
    /// The frame as a recording's messages at `time_ns`: the colour image (`rgb8`), the depth
    /// image (`16UC1` millimetres, REP 118) and the camera's intrinsics, in the camera's
    /// optical frame.
    pub fn messages(&self, time_ns: u64, intrinsics: &Intrinsics) -> (Image, Image, CameraInfo) {
        let (w, h) = (self.color.width as u32, self.color.height as u32);
        let frame_id = CAMERA_FRAME.to_string();
        let color = Image {
            stamp_ns: time_ns,
            frame_id: frame_id.clone(),
            height: h,
            width: w,
            encoding: "rgb8".into(),
            step: 3 * w,
            data: self.color.rgb.clone(),
        };
        let depth = Image {
            stamp_ns: time_ns,
            frame_id: frame_id.clone(),
            height: h,
            width: w,
            encoding: "16UC1".into(),
            step: 2 * w,
            data: self
                .depth
                .to_u16(1000.0)
                .iter()
                .flat_map(|v| v.to_le_bytes())
                .collect(),
        };
        let k = intrinsics;
        let info = CameraInfo {
            stamp_ns: time_ns,
            frame_id,
            height: h,
            width: w,
            k: [k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0],
        };
        (color, depth, info)
    }

    /// Pairs the two images, refusing different sizes.
    pub fn new(color: ColorImage, depth: DepthImage) -> Result<Self, VisionError> {
        if (color.width, color.height) != (depth.width, depth.height) {
            return Err(VisionError::Mismatch(format!(
                "colour is {}×{} but depth is {}×{}",
                color.width, color.height, depth.width, depth.height
            )));
        }
        Ok(Self { color, depth })
    }
}

impl ColorImage {
    /// A black image.
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            rgb: vec![0; width * height * 3],
        }
    }

    /// Reads a PNG of any colour type and bit depth as 8-bit RGB (alpha dropped, gray spread).
    pub fn read_png(path: &Path) -> Result<Self, VisionError> {
        let (width, height, color, bytes) =
            decode_png(path, png::Transformations::normalize_to_color8())?;
        let channels = match color {
            png::ColorType::Grayscale => 1,
            png::ColorType::GrayscaleAlpha => 2,
            png::ColorType::Rgb => 3,
            png::ColorType::Rgba => 4,
            png::ColorType::Indexed => {
                return Err(format_error(path, "an indexed PNG was not expanded"))
            }
        };
        let mut rgb = Vec::with_capacity(width * height * 3);
        for px in bytes.chunks_exact(channels).take(width * height) {
            if channels < 3 {
                rgb.extend_from_slice(&[px[0]; 3]);
            } else {
                rgb.extend_from_slice(&px[..3]);
            }
        }
        Ok(Self { width, height, rgb })
    }

    /// Writes an 8-bit RGB PNG atomically.
    pub fn write_png(&self, path: &Path) -> Result<(), VisionError> {
        write_png(
            path,
            self.width,
            self.height,
            png::ColorType::Rgb,
            png::BitDepth::Eight,
            &self.rgb,
        )
    }

    /// The pixel at column `u`, row `v`.
    pub fn pixel(&self, u: usize, v: usize) -> [u8; 3] {
        let i = 3 * (v * self.width + u);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }
}

impl DepthImage {
    /// An image with no depth anywhere.
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            metres: vec![0.0; width * height],
        }
    }

    /// Depth from 16-bit values in `units_per_metre` (0 = none).
    pub fn from_u16(width: usize, height: usize, values: &[u16], units_per_metre: f64) -> Self {
        Self {
            width,
            height,
            metres: values
                .iter()
                .map(|&v| (f64::from(v) / units_per_metre) as f32)
                .collect(),
        }
    }

    /// 16-bit values in `units_per_metre`, rounded; depth beyond the 16-bit range reads 0.
    pub fn to_u16(&self, units_per_metre: f64) -> Vec<u16> {
        self.metres
            .iter()
            .map(|&z| {
                let v = (f64::from(z) * units_per_metre).round();
                if v.is_finite() && v > 0.0 && v <= f64::from(u16::MAX) {
                    v as u16
                } else {
                    0
                }
            })
            .collect()
    }

    /// Reads a 16-bit grayscale PNG whose values are `units_per_metre`.
    pub fn read_png(path: &Path, units_per_metre: f64) -> Result<Self, VisionError> {
        let (width, height, color, bytes) = decode_png(path, png::Transformations::IDENTITY)?;
        if color != png::ColorType::Grayscale || bytes.len() < 2 * width * height {
            return Err(format_error(
                path,
                &format!("a depth image must be 16-bit grayscale, this one is {color:?} with {} bytes for {width}×{height} pixels", bytes.len()),
            ));
        }
        let values: Vec<u16> = bytes
            .chunks_exact(2)
            .take(width * height)
            .map(|b| u16::from_be_bytes([b[0], b[1]]))
            .collect();
        Ok(Self::from_u16(width, height, &values, units_per_metre))
    }

    /// Writes a 16-bit grayscale PNG in `units_per_metre`.
    pub fn write_png(&self, path: &Path, units_per_metre: f64) -> Result<(), VisionError> {
        let bytes: Vec<u8> = self
            .to_u16(units_per_metre)
            .iter()
            .flat_map(|v| v.to_be_bytes())
            .collect();
        write_png(
            path,
            self.width,
            self.height,
            png::ColorType::Grayscale,
            png::BitDepth::Sixteen,
            &bytes,
        )
    }

    /// Depth (m) at column `u`, row `v`; 0 = none.
    pub fn at(&self, u: usize, v: usize) -> f32 {
        self.metres[v * self.width + u]
    }

    /// A picture of the depth for people: near is bright, far is dark, no depth is black
    /// (the 2nd and 98th percentiles of the valid depths span the gray levels).
    pub fn to_view(&self) -> ColorImage {
        let mut valid: Vec<f32> = self.metres.iter().copied().filter(|z| *z > 0.0).collect();
        let mut view = ColorImage::new(self.width, self.height);
        if valid.is_empty() {
            return view;
        }
        valid.sort_by(f32::total_cmp);
        let near = valid[valid.len() / 50];
        let far = valid[valid.len() - 1 - valid.len() / 50].max(near + 1e-3);
        for (px, &z) in view.rgb.chunks_exact_mut(3).zip(&self.metres) {
            if z > 0.0 {
                let level = 40.0 + 215.0 * (1.0 - ((z - near) / (far - near)).clamp(0.0, 1.0));
                px.fill(level.round() as u8);
            }
        }
        view
    }

    /// How many pixels have depth.
    pub fn valid_pixels(&self) -> usize {
        self.metres.iter().filter(|z| **z > 0.0).count()
    }
}

fn format_error(path: &Path, reason: &str) -> VisionError {
    VisionError::Format {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    }
}

/// Largest decoded PNG the readers accept (bytes): 1 GiB, a 16-bit depth image of 23170².
const MAX_PNG_BYTES: u64 = 1 << 30;

fn decode_png(
    path: &Path,
    transformations: png::Transformations,
) -> Result<(usize, usize, png::ColorType, Vec<u8>), VisionError> {
    let io = |e| VisionError::Io {
        path: path.to_path_buf(),
        source: e,
    };
    let file = File::open(path).map_err(io)?;
    let file_len = file.metadata().map_err(io)?.len();
    let mut decoder = png::Decoder::new(BufReader::new(file));
    decoder.set_transformations(transformations);
    let mut reader = decoder
        .read_info()
        .map_err(|e| format_error(path, &format!("not a readable PNG: {e}")))?;
    // The pixels are allocated before they are decoded, so the header's size is checked
    // against what the file can hold, and against what this reader decodes at most.
    let info = reader.info();
    let (width, height) = info.size();
    crate::io::check_png_declared_size(
        width,
        height,
        crate::io::png_bits_per_pixel(info),
        file_len,
    )
    .map_err(|reason| format_error(path, &reason.0))?;
    let size = reader
        .output_buffer_size()
        .filter(|&size| size as u64 <= MAX_PNG_BYTES)
        .ok_or_else(|| {
            format_error(
                path,
                &format!(
                    "the header declares {width}×{height} pixels, more than the {} MiB this reader decodes",
                    MAX_PNG_BYTES >> 20
                ),
            )
        })?;
    let mut bytes = vec![0; size];
    let info = reader
        .next_frame(&mut bytes)
        .map_err(|e| format_error(path, &format!("PNG data: {e}")))?;
    bytes.truncate(info.buffer_size());
    Ok((
        info.width as usize,
        info.height as usize,
        info.color_type,
        bytes,
    ))
}

fn write_png(
    path: &Path,
    width: usize,
    height: usize,
    color: png::ColorType,
    depth: png::BitDepth,
    bytes: &[u8],
) -> Result<(), VisionError> {
    let encode_error = |e: png::EncodingError| VisionError::Format {
        path: path.to_path_buf(),
        reason: format!("PNG encoding: {e}"),
    };
    let mut encoded = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut encoded, width as u32, height as u32);
        encoder.set_color(color);
        encoder.set_depth(depth);
        let mut writer = encoder.write_header().map_err(encode_error)?;
        writer.write_image_data(bytes).map_err(encode_error)?;
        writer.finish().map_err(encode_error)?;
    }
    crate::io::write_atomic(path, &encoded)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_png_round_trips_in_its_units() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("depth.png");
        let mut depth = DepthImage::new(4, 3);
        depth.metres[5] = 1.2345;
        depth.metres[7] = 7.0; // beyond 6.5535 m at 0.1 mm: reads as no depth
        depth.write_png(&path, 10000.0).expect("write");
        let back = DepthImage::read_png(&path, 10000.0).expect("read");
        assert!((back.metres[5] - 1.2345).abs() < 1e-4);
        assert_eq!(back.metres[7], 0.0);
        assert_eq!(back.valid_pixels(), 1);
    }

    #[test]
    fn a_valid_one_bit_png_is_read_though_its_8_bit_pixels_exceed_1032_times_its_file() {
        // 4096 × 4096 black pixels of one bit deflate to a few kilobytes; expanded to 8 bits they
        // are 16.8 MB, more than 1032 × the file. Only the header's own data is bounded by it.
        let (width, height) = (4096u32, 4096u32);
        let mut encoded = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut encoded, width, height);
            encoder.set_color(png::ColorType::Grayscale);
            encoder.set_depth(png::BitDepth::One);
            let mut writer = encoder.write_header().unwrap();
            writer
                .write_image_data(&vec![0; (width as usize / 8) * height as usize])
                .unwrap();
            writer.finish().unwrap();
        }
        assert!(
            (width * height) as usize > 1032 * encoded.len(),
            "{}",
            encoded.len()
        );
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("black_1bit.png");
        std::fs::write(&path, &encoded).unwrap();
        let image = ColorImage::read_png(&path).unwrap();
        assert_eq!((image.width, image.height), (4096, 4096));
        assert!(image.rgb.iter().all(|&v| v == 0));
        // Cut to its first 100 bytes, the same header is refused before its pixels are allocated.
        std::fs::write(&path, &encoded[..100]).unwrap();
        let error = ColorImage::read_png(&path).unwrap_err().to_string();
        assert!(
            error.contains("more than the 100-byte file can hold"),
            "{error}"
        );
    }

    #[test]
    fn colour_png_round_trips_and_depth_reader_refuses_it() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("color.png");
        let mut color = ColorImage::new(3, 2);
        color.rgb[3..6].copy_from_slice(&[200, 10, 20]);
        color.write_png(&path).expect("write");
        assert_eq!(ColorImage::read_png(&path).expect("read"), color);
        let err = DepthImage::read_png(&path, 1000.0).expect_err("8-bit RGB is not depth");
        assert!(err.to_string().contains("16-bit grayscale"), "{err}");
    }

    #[test]
    fn frames_of_different_sizes_are_refused() {
        let err = RgbdFrame::new(ColorImage::new(4, 3), DepthImage::new(4, 4)).expect_err("sizes");
        assert!(err.to_string().contains("4×3"), "{err}");
    }
}
