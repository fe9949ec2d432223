//! Images for the saliency models: 8-bit RGB stimuli read from JPEG/PNG, single-channel float
//! planes (maps, channels), colour spaces (RGB, CIE Lab, opponent), separable Gaussian
//! filtering, area/bilinear resizing and PNG output of maps.

use std::path::Path;

use super::SaliencyError;

/// Largest decoded image the readers accept (bytes): 64 MiB, 22 megapixels of RGB. A few
/// kilobytes of JPEG can declare 65,000 × 675 pixels; the pixels and the model's planes (four
/// bytes per channel) would otherwise take gigabytes and seconds.
pub const MAX_DECODED_BYTES: u64 = 64 << 20;

/// An 8-bit RGB image, rows top to bottom, pixels interleaved `r g b`.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbImage {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `3 · width · height` bytes.
    pub data: Vec<u8>,
}

/// A single-channel float image, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Plane {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// `width · height` values.
    pub data: Vec<f32>,
}

/// The colour space of the channels the models see; every channel is scaled to about [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ColorSpace {
    /// sRGB values / 255.
    #[default]
    Rgb,
    /// CIE L*a*b* (D65) with L/100, a/100, b/100.
    Lab,
    /// Opponent channels (R−G)/√2, (R+G−2B)/√6, (R+G+B)/√3 of RGB / 255.
    Opponent,
    /// Luminance (R+G+B)/3 only.
    Gray,
}

impl std::str::FromStr for ColorSpace {
    type Err = crate::io::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "rgb" => Ok(Self::Rgb),
            "lab" => Ok(Self::Lab),
            "opponent" => Ok(Self::Opponent),
            "gray" => Ok(Self::Gray),
            other => Err(crate::io::UnknownName {
                what: "colour space",
                given: other.to_string(),
                choices: "rgb, lab, opponent, gray",
            }),
        }
    }
}

impl RgbImage {
    /// An image of `width × height` from interleaved bytes; errors when the sizes disagree.
    pub fn new(width: usize, height: usize, data: Vec<u8>) -> Result<Self, SaliencyError> {
        if width == 0 || height == 0 {
            return Err(SaliencyError::Mismatch(format!(
                "an image of {width}×{height} pixels has no pixels"
            )));
        }
        if data.len() != 3 * width * height {
            return Err(SaliencyError::Mismatch(format!(
                "{} bytes for a {width}×{height} RGB image (want {})",
                data.len(),
                3 * width * height
            )));
        }
        Ok(Self {
            width,
            height,
            data,
        })
    }

    /// Reads a JPEG or PNG file (grey images become three equal channels) of at most
    /// [`MAX_DECODED_BYTES`] decoded.
    pub fn read(path: &Path) -> Result<Self, SaliencyError> {
        let bytes = SaliencyError::read_file(path)?;
        let format = |e: image::ImageError| SaliencyError::Format {
            path: path.to_path_buf(),
            reason: format!(
                "not a readable image (at most {} MiB decoded): {e}",
                MAX_DECODED_BYTES >> 20
            ),
        };
        let reader = || {
            image::ImageReader::new(std::io::Cursor::new(&bytes))
                .with_guessed_format()
                .map_err(|e| format(e.into()))
        };
        // The header's size first: the RGB pixels are allocated before they are decoded.
        let (w, h) = reader()?.into_dimensions().map_err(format)?;
        if 3 * u64::from(w) * u64::from(h) > MAX_DECODED_BYTES {
            return Err(SaliencyError::Format {
                path: path.to_path_buf(),
                reason: format!(
                    "the image declares {w}×{h} pixels, more than the {} MiB of RGB this reader decodes",
                    MAX_DECODED_BYTES >> 20
                ),
            });
        }
        if let Some((w, h, bits_per_pixel)) = png_header(&bytes) {
            crate::io::check_png_declared_size(w, h, bits_per_pixel, bytes.len() as u64).map_err(
                |reason| SaliencyError::Format {
                    path: path.to_path_buf(),
                    reason: reason.0,
                },
            )?;
        }
        let mut reader = reader()?;
        let mut limits = image::Limits::default();
        limits.max_alloc = Some(MAX_DECODED_BYTES);
        reader.limits(limits);
        let decoded = reader.decode().map_err(format)?;
        let rgb = decoded.to_rgb8();
        let (w, h) = (rgb.width() as usize, rgb.height() as usize);
        Self::new(w, h, rgb.into_raw()).map_err(|e| SaliencyError::Format {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
    }

    /// Writes the image as PNG (atomically).
    pub fn write_png(&self, path: &Path) -> Result<(), SaliencyError> {
        write_png_bytes(
            path,
            self.width,
            self.height,
            image::ColorType::Rgb8,
            &self.data,
        )
    }

    /// The channels of the image in `space`, each a plane.
    pub fn channels(&self, space: ColorSpace) -> Vec<Plane> {
        let n = self.width * self.height;
        let count = if space == ColorSpace::Gray { 1 } else { 3 };
        let mut planes = vec![vec![0.0f32; n]; count];
        // the sRGB decoding of each byte value, once
        let linear: Vec<f32> = if space == ColorSpace::Lab {
            (0..=255u8)
                .map(|v| srgb_to_linear(v as f32 / 255.0))
                .collect()
        } else {
            Vec::new()
        };
        for (i, px) in self.data.chunks_exact(3).enumerate() {
            let [r, g, b] = [px[0], px[1], px[2]].map(|v| v as f32 / 255.0);
            match space {
                ColorSpace::Rgb => {
                    planes[0][i] = r;
                    planes[1][i] = g;
                    planes[2][i] = b;
                }
                ColorSpace::Gray => planes[0][i] = (r + g + b) / 3.0,
                ColorSpace::Opponent => {
                    planes[0][i] = (r - g) / std::f32::consts::SQRT_2;
                    planes[1][i] = (r + g - 2.0 * b) / 6.0f32.sqrt();
                    planes[2][i] = (r + g + b) / 3.0f32.sqrt();
                }
                ColorSpace::Lab => {
                    let [l, a, bb] = linear_to_lab(
                        linear[px[0] as usize],
                        linear[px[1] as usize],
                        linear[px[2] as usize],
                    );
                    planes[0][i] = l / 100.0;
                    planes[1][i] = a / 100.0;
                    planes[2][i] = bb / 100.0;
                }
            }
        }
        planes
            .into_iter()
            .map(|data| Plane {
                width: self.width,
                height: self.height,
                data,
            })
            .collect()
    }

    /// Resizes by area averaging (shrinking) or bilinear interpolation (growing), per channel.
    pub fn resized(&self, width: usize, height: usize) -> Self {
        if width == self.width && height == self.height {
            return self.clone();
        }
        let mut out = vec![0u8; 3 * width * height];
        for c in 0..3 {
            let plane = Plane {
                width: self.width,
                height: self.height,
                data: self
                    .data
                    .iter()
                    .skip(c)
                    .step_by(3)
                    .map(|&v| v as f32)
                    .collect(),
            };
            let r = plane.resized(width, height);
            for (i, v) in r.data.iter().enumerate() {
                out[3 * i + c] = v.round().clamp(0.0, 255.0) as u8;
            }
        }
        Self {
            width,
            height,
            data: out,
        }
    }

    /// The image scaled so that its longer side is at most `max_side` (aspect kept).
    pub fn fit_within(&self, max_side: usize) -> Self {
        let (w, h) = fit_size(self.width, self.height, max_side);
        self.resized(w, h)
    }

    /// The window `[x0, x0 + width) × [y0, y0 + height)` (clamped at the borders).
    pub fn crop(&self, x0: usize, y0: usize, width: usize, height: usize) -> Self {
        let mut data = Vec::with_capacity(3 * width * height);
        for y in 0..height {
            let sy = (y0 + y).min(self.height - 1);
            for x in 0..width {
                let sx = (x0 + x).min(self.width - 1);
                let i = 3 * (sy * self.width + sx);
                data.extend_from_slice(&self.data[i..i + 3]);
            }
        }
        Self {
            width,
            height,
            data,
        }
    }
}

/// The size and bits per pixel a PNG's header declares, read by the png crate (`None` for bytes
/// that are not a PNG with a well-formed IHDR, which the decoder then refuses itself).
fn png_header(bytes: &[u8]) -> Option<(u32, u32, u32)> {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let info = decoder.read_header_info().ok()?;
    Some((info.width, info.height, crate::io::png_bits_per_pixel(info)))
}

/// The size `(w, h)` of a `width × height` image scaled so its longer side is `max_side` at most.
pub fn fit_size(width: usize, height: usize, max_side: usize) -> (usize, usize) {
    let long = width.max(height);
    if long <= max_side || max_side == 0 {
        return (width, height);
    }
    let s = max_side as f64 / long as f64;
    (
        ((width as f64 * s).round() as usize).max(1),
        ((height as f64 * s).round() as usize).max(1),
    )
}

/// sRGB in [0, 1] to linear light.
fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// sRGB in [0, 1] to CIE L*a*b* under D65.
#[cfg(test)]
fn srgb_to_lab(r: f32, g: f32, b: f32) -> [f32; 3] {
    linear_to_lab(srgb_to_linear(r), srgb_to_linear(g), srgb_to_linear(b))
}

/// Linear RGB to CIE L*a*b* under D65.
fn linear_to_lab(r: f32, g: f32, b: f32) -> [f32; 3] {
    let x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047;
    let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    let z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883;
    let f = |t: f32| {
        if t > 0.008856 {
            t.cbrt()
        } else {
            7.787 * t + 16.0 / 116.0
        }
    };
    let (fx, fy, fz) = (f(x), f(y), f(z));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

impl Plane {
    /// A plane of `width × height` zeros.
    pub fn zeros(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            data: vec![0.0; width * height],
        }
    }

    /// A plane from values; errors when the sizes disagree.
    pub fn new(width: usize, height: usize, data: Vec<f32>) -> Result<Self, SaliencyError> {
        if data.len() != width * height || data.is_empty() {
            return Err(SaliencyError::Mismatch(format!(
                "{} values for a {width}×{height} map",
                data.len()
            )));
        }
        Ok(Self {
            width,
            height,
            data,
        })
    }

    /// The value at column `x`, row `y`.
    #[inline]
    pub fn at(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.width + x]
    }

    /// Reads an 8-bit grey (or colour, averaged) JPEG/PNG as values in [0, 1].
    pub fn read(path: &Path) -> Result<Self, SaliencyError> {
        let rgb = RgbImage::read(path)?;
        Ok(rgb.channels(ColorSpace::Gray).remove(0))
    }

    /// Smallest and largest value.
    pub fn range(&self) -> (f32, f32) {
        self.data
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    }

    /// Mean value.
    pub fn mean(&self) -> f64 {
        self.data.iter().map(|&v| v as f64).sum::<f64>() / self.data.len().max(1) as f64
    }

    /// The plane rescaled to [0, 1] (all zeros when constant).
    pub fn normalized(&self) -> Self {
        let (lo, hi) = self.range();
        let span = hi - lo;
        let data = if span > 0.0 && span.is_finite() {
            self.data.iter().map(|&v| (v - lo) / span).collect()
        } else {
            vec![0.0; self.data.len()]
        };
        Self {
            width: self.width,
            height: self.height,
            data,
        }
    }

    /// Resizes by area averaging when shrinking an axis, bilinear interpolation (pixel
    /// centres aligned) when growing it; axes are handled separably.
    pub fn resized(&self, width: usize, height: usize) -> Self {
        if width == self.width && height == self.height {
            return self.clone();
        }
        let rows: Vec<Vec<f32>> = self
            .data
            .chunks_exact(self.width)
            .map(|row| resample_line(row, width))
            .collect();
        let mut out = vec![0.0f32; width * height];
        let mut column = vec![0.0f32; self.height];
        for x in 0..width {
            for (y, row) in rows.iter().enumerate() {
                column[y] = row[x];
            }
            for (y, v) in resample_line(&column, height).into_iter().enumerate() {
                out[y * width + x] = v;
            }
        }
        Self {
            width,
            height,
            data: out,
        }
    }

    /// Separable Gaussian blur of standard deviation `sigma` pixels (kernel ±3σ, borders
    /// reflected as OpenCV's BORDER_REFLECT_101).
    pub fn gaussian_blurred(&self, sigma: f32) -> Self {
        if sigma <= 0.0 {
            return self.clone();
        }
        let kernel = gaussian_kernel(sigma);
        self.separable(&kernel, &kernel)
    }

    /// Correlates rows with `kx` and columns with `ky` (odd lengths, centred), reflect-101.
    pub fn separable(&self, kx: &[f32], ky: &[f32]) -> Self {
        let (w, h) = (self.width, self.height);
        let mut tmp = vec![0.0f32; w * h];
        for (src, dst) in self.data.chunks_exact(w).zip(tmp.chunks_exact_mut(w)) {
            correlate_line(src, kx, dst);
        }
        let mut out = vec![0.0f32; w * h];
        let r = (ky.len() / 2) as isize;
        for (y, dst) in out.chunks_exact_mut(w).enumerate() {
            for (k, &weight) in ky.iter().enumerate() {
                let sy = reflect101(y as isize + k as isize - r, h);
                let src = &tmp[sy * w..(sy + 1) * w];
                for (d, s) in dst.iter_mut().zip(src) {
                    *d += weight * s;
                }
            }
        }
        Self {
            width: w,
            height: h,
            data: out,
        }
    }

    /// Writes the plane as an 8-bit grey PNG, rescaled to its own range.
    pub fn write_png(&self, path: &Path) -> Result<(), SaliencyError> {
        let n = self.normalized();
        let bytes: Vec<u8> = n
            .data
            .iter()
            .map(|v| (v * 255.0).round().clamp(0.0, 255.0) as u8)
            .collect();
        write_png_bytes(path, self.width, self.height, image::ColorType::L8, &bytes)
    }

    /// The plane rescaled to its range and coloured with a perceptual colour map (a heat map
    /// for reports).
    pub fn heat_map(&self) -> RgbImage {
        let n = self.normalized();
        let mut data = Vec::with_capacity(3 * n.data.len());
        for &v in &n.data {
            data.extend_from_slice(&inferno(v));
        }
        RgbImage {
            width: self.width,
            height: self.height,
            data,
        }
    }
}

/// A 5-stop approximation of matplotlib's `inferno` colour map at `t` in [0, 1].
fn inferno(t: f32) -> [u8; 3] {
    const STOPS: [[f32; 3]; 5] = [
        [0.0, 0.0, 4.0],
        [87.0, 16.0, 110.0],
        [188.0, 55.0, 84.0],
        [249.0, 142.0, 9.0],
        [252.0, 255.0, 164.0],
    ];
    let t = t.clamp(0.0, 1.0) * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f32;
    let mut rgb = [0u8; 3];
    for (c, out) in rgb.iter_mut().enumerate() {
        *out = (STOPS[i][c] * (1.0 - f) + STOPS[i + 1][c] * f).round() as u8;
    }
    rgb
}

fn write_png_bytes(
    path: &Path,
    width: usize,
    height: usize,
    color: image::ColorType,
    bytes: &[u8],
) -> Result<(), SaliencyError> {
    let mut encoded = Vec::new();
    image::codecs::png::PngEncoder::new(&mut encoded)
        .write_image(bytes, width as u32, height as u32, color.into())
        .map_err(|e| SaliencyError::Format {
            path: path.to_path_buf(),
            reason: format!("encoding PNG: {e}"),
        })?;
    crate::io::write_atomic(path, &encoded)?;
    Ok(())
}

use image::ImageEncoder;

/// Reflect-101 index (`-1 → 1`, `n → n − 2`) of `i` into `0..n`.
#[inline]
pub fn reflect101(i: isize, n: usize) -> usize {
    if n == 1 {
        return 0;
    }
    let n = n as isize;
    let period = 2 * (n - 1);
    let mut m = i.rem_euclid(period);
    if m >= n {
        m = period - m;
    }
    m as usize
}

/// A normalised Gaussian kernel of standard deviation `sigma`, radius ⌈3σ⌉.
pub fn gaussian_kernel(sigma: f32) -> Vec<f32> {
    let r = (3.0 * sigma).ceil().max(1.0) as isize;
    let mut k: Vec<f32> = (-r..=r)
        .map(|i| (-(i * i) as f32 / (2.0 * sigma * sigma)).exp())
        .collect();
    let s: f32 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= s);
    k
}

/// `dst[x] = Σ_k kernel[k] · src[reflect(x + k − r)]`.
///
/// The interior reads `src` directly; each border (and a line shorter than the kernel) reads a
/// reflect-101 padded copy of the few samples it needs, so every output is the same
/// vectorisable multiply-add over the kernel taps, summed in tap order.
pub fn correlate_line(src: &[f32], kernel: &[f32], dst: &mut [f32]) {
    let n = src.len();
    let r = kernel.len() / 2;
    let padded = |from: isize, len: usize| -> Vec<f32> {
        (from..from + len as isize)
            .map(|i| src[reflect101(i, n)])
            .collect()
    };
    if n > 2 * r {
        accumulate_taps(src, kernel, &mut dst[r..n - r]);
        accumulate_taps(&padded(-(r as isize), 3 * r), kernel, &mut dst[..r]);
        accumulate_taps(
            &padded((n - 2 * r) as isize, 3 * r),
            kernel,
            &mut dst[n - r..],
        );
    } else {
        accumulate_taps(&padded(-(r as isize), n + 2 * r), kernel, dst);
    }
}

/// `dst[i] = Σ_k kernel[k] · padded[i + k]`, in tap order.
fn accumulate_taps(padded: &[f32], kernel: &[f32], dst: &mut [f32]) {
    dst.fill(0.0);
    let n = dst.len();
    for (k, &weight) in kernel.iter().enumerate() {
        for (d, s) in dst.iter_mut().zip(&padded[k..k + n]) {
            *d += weight * s;
        }
    }
}

/// Resamples one line to `n` samples: area averaging when shrinking, bilinear when growing.
fn resample_line(src: &[f32], n: usize) -> Vec<f32> {
    let m = src.len();
    if n == m {
        return src.to_vec();
    }
    let scale = m as f64 / n as f64;
    if n < m {
        (0..n)
            .map(|i| {
                let (a, b) = (i as f64 * scale, (i + 1) as f64 * scale);
                let (mut sum, mut weight) = (0.0f64, 0.0f64);
                let mut j = a.floor() as usize;
                while (j as f64) < b && j < m {
                    let overlap = (b.min(j as f64 + 1.0) - a.max(j as f64)).max(0.0);
                    sum += overlap * src[j] as f64;
                    weight += overlap;
                    j += 1;
                }
                (sum / weight.max(1e-12)) as f32
            })
            .collect()
    } else {
        (0..n)
            .map(|i| {
                let x = ((i as f64 + 0.5) * scale - 0.5).clamp(0.0, (m - 1) as f64);
                let j = x.floor() as usize;
                let f = (x - j as f64) as f32;
                let k = (j + 1).min(m - 1);
                src[j] * (1.0 - f) + src[k] * f
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_png_declaring_more_pixels_than_its_file_holds_is_refused_before_decoding() {
        let dir = tempfile::tempdir().unwrap();
        // A black 1500 × 1500 image deflates about 1000:1, close to deflate's limit, and reads.
        let black = RgbImage::new(1500, 1500, vec![0; 3 * 1500 * 1500]).unwrap();
        let whole = dir.path().join("black.png");
        black.write_png(&whole).unwrap();
        assert_eq!(RgbImage::read(&whole).unwrap(), black);
        // Its first 200 bytes still declare 6.75 MB of pixels.
        let bytes = std::fs::read(&whole).unwrap();
        assert_eq!(png_header(&bytes), Some((1500, 1500, 24)));
        let cut = dir.path().join("cut.png");
        std::fs::write(&cut, &bytes[..200]).unwrap();
        let error = RgbImage::read(&cut).unwrap_err().to_string();
        assert!(error.contains("cut.png"), "{error}");
        assert!(
            error.contains("1500×1500 pixels of 24 bits") && error.contains("200-byte file"),
            "{error}"
        );
        // Not a PNG, or a PNG without its IHDR: no header to check.
        assert_eq!(png_header(b"\xff\xd8\xff"), None);
        assert_eq!(png_header(&bytes[..20]), None);
    }

    #[test]
    fn correlate_line_equals_the_reflected_sum_at_every_length() {
        // every line length against kernels wider and narrower than the line
        for n in 1..=24usize {
            for r in 0..=9usize {
                let src: Vec<f32> = (0..n).map(|i| ((i * 37 + 11) % 17) as f32 - 8.0).collect();
                let kernel: Vec<f32> = (0..=2 * r).map(|k| 0.25 + k as f32 * 0.5).collect();
                let mut dst = vec![f32::NAN; n];
                correlate_line(&src, &kernel, &mut dst);
                for (x, &d) in dst.iter().enumerate() {
                    let mut want = 0.0f32;
                    for (k, w) in kernel.iter().enumerate() {
                        want += w * src[reflect101(x as isize + k as isize - r as isize, n)];
                    }
                    assert_eq!(d, want, "n {n} r {r} x {x}");
                }
            }
        }
    }

    #[test]
    fn reflect101_matches_opencv_convention() {
        assert_eq!(reflect101(-1, 5), 1);
        assert_eq!(reflect101(-2, 5), 2);
        assert_eq!(reflect101(5, 5), 3);
        assert_eq!(reflect101(6, 5), 2);
        assert_eq!(reflect101(2, 5), 2);
    }

    #[test]
    fn area_resize_preserves_mean_and_bilinear_is_exact_on_constants() {
        let p = Plane::new(4, 2, vec![0., 1., 2., 3., 4., 5., 6., 7.]).unwrap();
        let r = p.resized(2, 1);
        assert_eq!(r.data, vec![2.5, 4.5]);
        let c = Plane::new(2, 2, vec![3.0; 4]).unwrap().resized(5, 3);
        assert!(c.data.iter().all(|&v| (v - 3.0).abs() < 1e-6));
    }

    #[test]
    fn gaussian_blur_keeps_the_sum_of_an_interior_impulse() {
        let mut p = Plane::zeros(21, 21);
        p.data[10 * 21 + 10] = 1.0;
        let b = p.gaussian_blurred(2.0);
        let sum: f32 = b.data.iter().sum();
        assert!((sum - 1.0).abs() < 1e-5, "{sum}");
        assert!(b.at(10, 10) > b.at(12, 10) && b.at(12, 10) > b.at(14, 10));
    }

    #[test]
    fn lab_of_white_and_black() {
        let [l, a, b] = srgb_to_lab(1.0, 1.0, 1.0);
        assert!((l - 100.0).abs() < 0.1 && a.abs() < 0.5 && b.abs() < 0.5);
        assert!(srgb_to_lab(0.0, 0.0, 0.0)[0].abs() < 1e-3);
    }
}
