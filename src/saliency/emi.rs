//! Static expected motion information (seed 2.2, equations 2.1-2.21).
//!
//! For a pixel `x` of an image `f` with `c` channels, the Jacobian `J` (2.5) of the channels
//! with respect to the image coordinates gives the posterior precision of a small displacement
//! `Θ` after seeing the next image, `η_θ + η_w J'J` (2.11), with `J'J = Σ_i J_i'J_i` summed
//! over channels (2.12). The expected information the next image brings about the motion at
//! `x` is the entropy drop (2.14)-(2.18), (2.20)-(2.21):
//!
//! ```text
//! I(x) = ½ log |η_θ + η_w J'J| − ½ log |η_θ|          (η_θ scalar: |η_θ| = η_θ² in 2-D)
//! M(S) = Σ_{x ∈ S} I(x)                               (2.19)
//! ```
//!
//! `J'J` is pooled over a neighbourhood (box or Gaussian) before the determinant, the usual
//! structure-tensor estimate: a single pixel's `J'J` has rank one, so without pooling only
//! the gradient's magnitude matters and the aperture problem is invisible.
//!
//! The map is computed in horizontal strips of rows: derivatives, `J'J`, pooling and the log
//! determinant of one strip stay in cache. Strips are independent, so [`StaticEmi::map_parallel`]
//! runs them on the rayon pool with the same result byte for byte. On x86-64 with AVX2 the
//! inner loops are compiled a second time for AVX2 and chosen at run time; the arithmetic is
//! the same (Rust does not contract `a·b + c` into FMA), so both paths give the same bytes.

use rayon::prelude::*;

use super::image::{correlate_line, gaussian_kernel, reflect101, ColorSpace, Plane, RgbImage};
use super::SaliencyError;

/// How the image derivatives `∂f_i/∂x` of (2.5)-(2.6) are taken.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Derivative {
    /// 3×3 Sobel, unnormalised (8 × the gradient of a ramp), as OpenCV's `Sobel(ksize=3)`.
    Sobel,
    /// Derivative of a Gaussian of standard deviation `sigma` pixels (unit gain on a ramp).
    Gaussian {
        /// Scale in pixels.
        sigma: f32,
    },
}

/// How `J'J` is pooled over a neighbourhood before the determinant.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Pooling {
    /// Per pixel.
    None,
    /// Mean over a `(2r+1)²` square.
    Box {
        /// Radius in pixels.
        radius: usize,
    },
    /// Gaussian-weighted mean of standard deviation `sigma` pixels.
    Gaussian {
        /// Scale in pixels.
        sigma: f32,
    },
}

/// Parameters of the static EMI map.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EmiSettings {
    /// Derivative filter.
    pub derivative: Derivative,
    /// Neighbourhood pooling of `J'J`.
    pub pooling: Pooling,
    /// Prior precision `η_θ` of the displacement (isotropic; (2.9)).
    pub eta_theta: f32,
    /// Sensor-noise precision `η_w` (2.9).
    pub eta_w: f32,
    /// Channels the Jacobian is taken of.
    pub color_space: ColorSpace,
    /// Weight of each channel's `J_i'J_i` in (2.12); empty means all 1.
    pub channel_weights: Vec<f32>,
}

impl Default for EmiSettings {
    fn default() -> Self {
        Self {
            derivative: Derivative::Sobel,
            pooling: Pooling::Box { radius: 2 },
            eta_theta: 1.0,
            eta_w: 100.0,
            color_space: ColorSpace::Rgb,
            channel_weights: Vec::new(),
        }
    }
}

impl EmiSettings {
    /// Checks the settings; the error names the field.
    pub fn validate(&self) -> Result<(), SaliencyError> {
        let bad = |what: &str| Err(SaliencyError::Settings(format!("EMI: {what}")));
        if !(self.eta_theta.is_finite() && self.eta_theta > 0.0) {
            return bad(&format!(
                "eta_theta must be positive, got {}",
                self.eta_theta
            ));
        }
        if !(self.eta_w.is_finite() && self.eta_w >= 0.0) {
            return bad(&format!("eta_w must be non-negative, got {}", self.eta_w));
        }
        if let Derivative::Gaussian { sigma } = self.derivative {
            if !(sigma.is_finite() && (0.3..=20.0).contains(&sigma)) {
                return bad(&format!(
                    "derivative sigma must be in [0.3, 20], got {sigma}"
                ));
            }
        }
        match self.pooling {
            Pooling::Box { radius } if radius > 64 => {
                return bad(&format!(
                    "box pooling radius must be at most 64, got {radius}"
                ))
            }
            Pooling::Gaussian { sigma }
                if !(sigma.is_finite() && (0.3..=20.0).contains(&sigma)) =>
            {
                return bad(&format!("pooling sigma must be in [0.3, 20], got {sigma}"))
            }
            _ => {}
        }
        let channels = if self.color_space == ColorSpace::Gray {
            1
        } else {
            3
        };
        if !self.channel_weights.is_empty() {
            if self.channel_weights.len() != channels {
                return bad(&format!(
                    "{} channel weights for {channels} channels",
                    self.channel_weights.len()
                ));
            }
            if self
                .channel_weights
                .iter()
                .any(|w| !(w.is_finite() && *w >= 0.0))
            {
                return bad("channel weights must be finite and non-negative");
            }
        }
        Ok(())
    }
}

/// The pooled structure tensor `J'J` per pixel: `[[xx, xy], [xy, yy]]`.
#[derive(Debug, Clone, PartialEq)]
pub struct StructureTensor {
    /// `Σ_i w_i (∂f_i/∂x₁)²`.
    pub xx: Plane,
    /// `Σ_i w_i ∂f_i/∂x₁ · ∂f_i/∂x₂`.
    pub xy: Plane,
    /// `Σ_i w_i (∂f_i/∂x₂)²`.
    pub yy: Plane,
}

/// A prepared static EMI model: validated settings and their filter kernels.
#[derive(Debug, Clone)]
pub struct StaticEmi {
    settings: EmiSettings,
    kernels: Kernels,
}

#[derive(Debug, Clone)]
struct Kernels {
    /// Derivative radius.
    r: usize,
    /// Smoothing kernel across the derivative direction (length 2r+1).
    smooth: Vec<f32>,
    /// Derivative kernel (correlation; length 2r+1).
    deriv: Vec<f32>,
    sobel: bool,
    /// Pooling radius.
    p: usize,
    /// Pooling kernel (length 2p+1).
    pool: Vec<f32>,
    box_pool: bool,
    weights: Vec<f32>,
}

const STRIP_ROWS: usize = 32;

impl StaticEmi {
    /// Validates `settings` and builds the filter kernels.
    pub fn new(settings: EmiSettings) -> Result<Self, SaliencyError> {
        settings.validate()?;
        let (r, smooth, deriv, sobel) = match settings.derivative {
            Derivative::Sobel => (1, vec![1.0, 2.0, 1.0], vec![-1.0, 0.0, 1.0], true),
            Derivative::Gaussian { sigma } => {
                let smooth = gaussian_kernel(sigma);
                let r = smooth.len() / 2;
                let deriv: Vec<f32> = smooth
                    .iter()
                    .enumerate()
                    .map(|(k, g)| (k as f32 - r as f32) * g / (sigma * sigma))
                    .collect();
                // unit gain on a ramp: Σ_k k · d[k] = 1
                let gain: f32 = deriv
                    .iter()
                    .enumerate()
                    .map(|(k, d)| (k as f32 - r as f32) * d)
                    .sum();
                let deriv = deriv.iter().map(|d| d / gain).collect();
                (r, smooth, deriv, false)
            }
        };
        let pool = match settings.pooling {
            Pooling::None => vec![1.0],
            Pooling::Box { radius } => vec![1.0 / (2 * radius + 1) as f32; 2 * radius + 1],
            Pooling::Gaussian { sigma } => gaussian_kernel(sigma),
        };
        let p = pool.len() / 2;
        let channels = if settings.color_space == ColorSpace::Gray {
            1
        } else {
            3
        };
        let weights = if settings.channel_weights.is_empty() {
            vec![1.0; channels]
        } else {
            settings.channel_weights.clone()
        };
        Ok(Self {
            kernels: Kernels {
                r,
                smooth,
                deriv,
                sobel,
                p,
                pool,
                box_pool: matches!(settings.pooling, Pooling::Box { .. }),
                weights,
            },
            settings,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &EmiSettings {
        &self.settings
    }

    /// The per-pixel EMI map `I(x)` (2.20)-(2.21) of `image`, on the calling thread.
    pub fn map(&self, image: &RgbImage) -> Plane {
        self.run(image, false, self.logdet_sink())
    }

    /// [`StaticEmi::map`] with strips on the rayon pool; identical output.
    pub fn map_parallel(&self, image: &RgbImage) -> Plane {
        self.run(image, true, self.logdet_sink())
    }

    /// The pooled structure tensor `J'J` (2.12) of `image`.
    pub fn structure_tensor(&self, image: &RgbImage) -> StructureTensor {
        let (w, h) = (image.width, image.height);
        let mut planes = [Plane::zeros(w, h), Plane::zeros(w, h), Plane::zeros(w, h)];
        let sink = |rows: [&[f32]; 3], out: &mut [f32]| {
            // pack xx | xy | yy into a 3w output row
            let w = rows[0].len();
            for (k, row) in rows.iter().enumerate() {
                out[k * w..(k + 1) * w].copy_from_slice(row);
            }
        };
        let packed = self.run_rows(image, false, 3, sink);
        for (y, row) in packed.chunks_exact(3 * w).enumerate() {
            for (k, plane) in planes.iter_mut().enumerate() {
                plane.data[y * w..(y + 1) * w].copy_from_slice(&row[k * w..(k + 1) * w]);
            }
        }
        let [xx, xy, yy] = planes;
        StructureTensor { xx, xy, yy }
    }

    fn logdet_sink(&self) -> impl Fn([&[f32]; 3], &mut [f32]) + Sync + '_ {
        let (eta_theta, eta_w) = (self.settings.eta_theta, self.settings.eta_w);
        move |rows: [&[f32]; 3], out: &mut [f32]| information_row(rows, eta_theta, eta_w, out)
    }

    fn run<S>(&self, image: &RgbImage, parallel: bool, sink: S) -> Plane
    where
        S: Fn([&[f32]; 3], &mut [f32]) + Sync,
    {
        let data = self.run_rows(image, parallel, 1, sink);
        Plane {
            width: image.width,
            height: image.height,
            data,
        }
    }

    /// Runs the strips; `sink` turns a row of pooled `(xx, xy, yy)` into `out_width · w` values.
    fn run_rows<S>(&self, image: &RgbImage, parallel: bool, out_width: usize, sink: S) -> Vec<f32>
    where
        S: Fn([&[f32]; 3], &mut [f32]) + Sync,
    {
        let (w, h) = (image.width, image.height);
        let planes = match self.settings.color_space {
            ColorSpace::Rgb => None,
            space => Some(image.channels(space)),
        };
        let source = Source {
            image,
            planes: planes.as_deref(),
        };
        let mut out = vec![0.0f32; out_width * w * h];
        let strip_len = STRIP_ROWS * out_width * w;
        let job = |scratch: &mut Scratch, (index, chunk): (usize, &mut [f32])| {
            let y0 = index * STRIP_ROWS;
            let y1 = (y0 + STRIP_ROWS).min(h);
            let strip = Strip {
                y0,
                y1,
                out: chunk,
                out_width,
            };
            run_strip_dispatch(scratch, &source, &self.kernels, strip, &sink);
        };
        if parallel {
            out.par_chunks_mut(strip_len)
                .enumerate()
                .for_each_init(Scratch::default, job);
        } else {
            let mut scratch = Scratch::default();
            out.chunks_mut(strip_len)
                .enumerate()
                .for_each(|item| job(&mut scratch, item));
        }
        out
    }
}

/// `M(S)` (2.19): the sum of the EMI map over the window `[x0, x0+w) × [y0, y0+h)`, clipped
/// to the map.
pub fn window_information(map: &Plane, x0: usize, y0: usize, w: usize, h: usize) -> f64 {
    let (x1, y1) = ((x0 + w).min(map.width), (y0 + h).min(map.height));
    (y0.min(y1)..y1)
        .map(|y| {
            map.data[y * map.width + x0.min(x1)..y * map.width + x1]
                .iter()
                .map(|&v| v as f64)
                .sum::<f64>()
        })
        .sum()
}

/// One row of `I = ½ ln |η_θ I + η_w J'J| − ln η_θ` from pooled tensor rows.
#[inline(always)]
fn information_row(rows: [&[f32]; 3], eta_theta: f32, eta_w: f32, out: &mut [f32]) {
    let offset = eta_theta.ln();
    let [xx, xy, yy] = rows;
    for (((o, &a), &b), &c) in out.iter_mut().zip(xx).zip(xy).zip(yy) {
        let p = eta_theta + eta_w * a;
        let q = eta_theta + eta_w * c;
        let s = eta_w * b;
        let det = (p * q - s * s).max(f32::MIN_POSITIVE);
        // the information is never negative; the fast log's rounding could make it −1e-7
        *o = (0.5 * ln_positive(det) - offset).max(0.0);
    }
}

/// Natural log of a positive normal `x` to about 1e-7 relative: `x = m · 2^e` with
/// `m ∈ [√½, √2)`, `ln m = 2 atanh((m − 1)/(m + 1))` by its odd series to `t⁹`. Branch-free,
/// so it vectorises.
#[inline(always)]
pub fn ln_positive(x: f32) -> f32 {
    let bits = x.to_bits();
    let exponent = ((bits >> 23) & 0xff) as i32 - 127;
    let mantissa = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let big = mantissa > std::f32::consts::SQRT_2;
    let m = if big { mantissa * 0.5 } else { mantissa };
    let e = if big { exponent + 1 } else { exponent } as f32;
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    let series =
        t * (2.0 + t2 * (2.0 / 3.0 + t2 * (2.0 / 5.0 + t2 * (2.0 / 7.0 + t2 * (2.0 / 9.0)))));
    series + e * std::f32::consts::LN_2
}

/// Output rows `[y0, y1)`, `out_width · width` values each.
struct Strip<'a> {
    y0: usize,
    y1: usize,
    out: &'a mut [f32],
    out_width: usize,
}

/// Buffers one strip needs, kept from strip to strip.
#[derive(Default)]
struct Scratch {
    hd: Vec<f32>,
    hs: Vec<f32>,
    row: Vec<f32>,
    tensor: Vec<f32>,
    jx: Vec<f32>,
    jy: Vec<f32>,
    vertical: Vec<f32>,
    pooled: Vec<f32>,
}

/// Where the channel rows come from: the RGB bytes directly, or converted planes.
struct Source<'a> {
    image: &'a RgbImage,
    planes: Option<&'a [Plane]>,
}

impl Source<'_> {
    fn channels(&self) -> usize {
        self.planes.map_or(3, |p| p.len())
    }

    /// Writes row `y` of channel `c` into `out`.
    #[inline(always)]
    fn row(&self, y: usize, c: usize, out: &mut [f32]) {
        let w = self.image.width;
        match self.planes {
            Some(planes) => out.copy_from_slice(&planes[c].data[y * w..(y + 1) * w]),
            None => {
                let bytes = &self.image.data[3 * y * w..3 * (y + 1) * w];
                for (o, px) in out.iter_mut().zip(bytes.chunks_exact(3)) {
                    *o = px[c] as f32 * (1.0 / 255.0);
                }
            }
        }
    }
}

fn run_strip_dispatch<S>(
    scratch: &mut Scratch,
    source: &Source,
    k: &Kernels,
    strip: Strip<'_>,
    sink: &S,
) where
    S: Fn([&[f32]; 3], &mut [f32]) + Sync,
{
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F (checked just above).
            unsafe { run_strip_avx512(scratch, source, k, strip, sink) };
            return;
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { run_strip_avx2(scratch, source, k, strip, sink) };
            return;
        }
    }
    run_strip(scratch, source, k, strip, sink)
}

/// `run_strip` compiled again with a target feature enabled (chosen at run time).
macro_rules! strip_with_feature {
    ($name:ident, $feature:literal) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $feature)]
        unsafe fn $name<S>(
            scratch: &mut Scratch,
            source: &Source,
            k: &Kernels,
            strip: Strip<'_>,
            sink: &S,
        ) where
            S: Fn([&[f32]; 3], &mut [f32]) + Sync,
        {
            run_strip(scratch, source, k, strip, sink)
        }
    };
}

strip_with_feature!(run_strip_avx512, "avx512f");
strip_with_feature!(run_strip_avx2, "avx2");

/// Output rows `[y0, y1)`: horizontal filters of the input rows the strip needs, the vertical
/// filters and `J'J` of the rows the pooling needs, then pooling and the sink.
#[inline(always)]
fn run_strip<S>(scratch: &mut Scratch, source: &Source, k: &Kernels, strip: Strip<'_>, sink: &S)
where
    S: Fn([&[f32]; 3], &mut [f32]) + Sync,
{
    let Strip {
        y0,
        y1,
        out,
        out_width,
    } = strip;
    let (w, h) = (source.image.width, source.image.height);
    let nch = source.channels();
    let (r, p) = (k.r, k.p);
    let lo = y0.saturating_sub(p + r);
    let hi = (y1 + p + r).min(h);
    let n_in = hi - lo;
    // horizontal derivative and smoothing of every needed input row and channel
    let Scratch {
        hd,
        hs,
        row,
        tensor,
        jx,
        jy,
        vertical,
        pooled,
    } = scratch;
    hd.resize(n_in * nch * w, 0.0);
    hs.resize(n_in * nch * w, 0.0);
    row.resize(w, 0.0);
    for j in lo..hi {
        for c in 0..nch {
            source.row(j, c, row);
            let at = ((j - lo) * nch + c) * w;
            let (d, s) = (&mut hd[at..at + w], &mut hs[at..at + w]);
            if k.sobel {
                sobel_rows(row, d, s);
            } else {
                correlate_line(row, &k.deriv, d);
                correlate_line(row, &k.smooth, s);
            }
        }
    }
    let index = |j: isize| -> usize {
        let j = reflect101(j, h);
        debug_assert!(j >= lo && j < hi);
        j - lo
    };
    // J'J rows for t in [y0 − p, y1 + p)
    let n_t = (y1 - y0) + 2 * p;
    tensor.resize(3 * n_t * w, 0.0);
    jx.resize(w, 0.0);
    jy.resize(w, 0.0);
    for ti in 0..n_t {
        let rho = reflect101(y0 as isize - p as isize + ti as isize, h) as isize;
        let (xx_row, rest) = tensor[3 * ti * w..3 * (ti + 1) * w].split_at_mut(w);
        let (xy_row, yy_row) = rest.split_at_mut(w);
        let (xx_row, xy_row, yy_row) = (&mut xx_row[..w], &mut xy_row[..w], &mut yy_row[..w]);
        if k.sobel && nch == 3 {
            // the three channels in one pass: 15 loads and 3 stores per pixel
            let (a, b, cc) = (index(rho - 1), index(rho), index(rho + 1));
            fn row(buf: &[f32], j: usize, c: usize, w: usize) -> &[f32] {
                let at = (j * 3 + c) * w;
                &buf[at..at + w]
            }
            let d = |c| (row(hd, a, c, w), row(hd, b, c, w), row(hd, cc, c, w));
            let s = |c| (row(hs, a, c, w), row(hs, cc, c, w));
            let ((d00, d01, d02), (d10, d11, d12), (d20, d21, d22)) = (d(0), d(1), d(2));
            let ((s00, s02), (s10, s12), (s20, s22)) = (s(0), s(1), s(2));
            let [w0, w1, w2] = [k.weights[0], k.weights[1], k.weights[2]];
            for x in 0..w {
                let gx0 = d00[x] + 2.0 * d01[x] + d02[x];
                let gy0 = s02[x] - s00[x];
                let gx1 = d10[x] + 2.0 * d11[x] + d12[x];
                let gy1 = s12[x] - s10[x];
                let gx2 = d20[x] + 2.0 * d21[x] + d22[x];
                let gy2 = s22[x] - s20[x];
                xx_row[x] = w0 * (gx0 * gx0) + w1 * (gx1 * gx1) + w2 * (gx2 * gx2);
                xy_row[x] = w0 * (gx0 * gy0) + w1 * (gx1 * gy1) + w2 * (gx2 * gy2);
                yy_row[x] = w0 * (gy0 * gy0) + w1 * (gy1 * gy1) + w2 * (gy2 * gy2);
            }
            continue;
        }
        xx_row.iter_mut().for_each(|v| *v = 0.0);
        xy_row.iter_mut().for_each(|v| *v = 0.0);
        yy_row.iter_mut().for_each(|v| *v = 0.0);
        for c in 0..nch {
            let weight = k.weights[c];
            let at = |j: usize| (j * nch + c) * w;
            if k.sobel {
                let (a, b, cc) = (index(rho - 1), index(rho), index(rho + 1));
                let (d0, d1, d2) = (
                    &hd[at(a)..at(a) + w],
                    &hd[at(b)..at(b) + w],
                    &hd[at(cc)..at(cc) + w],
                );
                let (s0, s2) = (&hs[at(a)..at(a) + w], &hs[at(cc)..at(cc) + w]);
                for x in 0..w {
                    let gx = d0[x] + 2.0 * d1[x] + d2[x];
                    let gy = s2[x] - s0[x];
                    xx_row[x] += weight * (gx * gx);
                    xy_row[x] += weight * (gx * gy);
                    yy_row[x] += weight * (gy * gy);
                }
            } else {
                let (jx, jy) = (&mut jx[..w], &mut jy[..w]);
                jx.iter_mut().for_each(|v| *v = 0.0);
                jy.iter_mut().for_each(|v| *v = 0.0);
                for q in 0..=2 * r {
                    let j = index(rho + q as isize - r as isize);
                    let (ws, wd) = (k.smooth[q], k.deriv[q]);
                    let (d, s) = (&hd[at(j)..at(j) + w], &hs[at(j)..at(j) + w]);
                    for x in 0..w {
                        jx[x] += ws * d[x];
                        jy[x] += wd * s[x];
                    }
                }
                for x in 0..w {
                    let (gx, gy) = (jx[x], jy[x]);
                    xx_row[x] += weight * (gx * gx);
                    xy_row[x] += weight * (gx * gy);
                    yy_row[x] += weight * (gy * gy);
                }
            }
        }
    }
    // pooling: vertical then horizontal, then the sink. Box pooling keeps running column sums
    // (add the row entering the window, subtract the one leaving it) and sums shifted slices
    // along the row; other kernels correlate.
    vertical.resize(3 * w, 0.0);
    pooled.resize(3 * w, 0.0);
    let box_scale = 1.0 / ((2 * p + 1) * (2 * p + 1)) as f32;
    for (yi, out_row) in out.chunks_exact_mut(out_width * w).enumerate() {
        if p == 0 {
            let t = &tensor[3 * yi * w..3 * (yi + 1) * w];
            sink([&t[..w], &t[w..2 * w], &t[2 * w..]], out_row);
            continue;
        }
        let row_of = |i: usize| &tensor[3 * i * w..3 * (i + 1) * w];
        if k.box_pool {
            if yi == 0 {
                vertical.iter_mut().for_each(|v| *v = 0.0);
                for q in 0..=2 * p {
                    for (v, s) in vertical.iter_mut().zip(row_of(q)) {
                        *v += s;
                    }
                }
            } else {
                let (enter, leave) = (row_of(yi + 2 * p), row_of(yi - 1));
                for ((v, e), l) in vertical.iter_mut().zip(enter).zip(leave) {
                    *v += e - l;
                }
            }
            for c in 0..3 {
                box_line(
                    &vertical[c * w..(c + 1) * w],
                    p,
                    box_scale,
                    &mut pooled[c * w..(c + 1) * w],
                );
            }
        } else {
            vertical.iter_mut().for_each(|v| *v = 0.0);
            for (q, &weight) in k.pool.iter().enumerate() {
                for (v, s) in vertical.iter_mut().zip(row_of(yi + q)) {
                    *v += weight * s;
                }
            }
            for c in 0..3 {
                correlate_line(
                    &vertical[c * w..(c + 1) * w],
                    &k.pool,
                    &mut pooled[c * w..(c + 1) * w],
                );
            }
        }
        sink([&pooled[..w], &pooled[w..2 * w], &pooled[2 * w..]], out_row);
    }
}

/// `dst[x] = scale · Σ_{|k| ≤ p} src[reflect(x + k)]`.
#[inline(always)]
fn box_line(src: &[f32], p: usize, scale: f32, dst: &mut [f32]) {
    let n = src.len();
    if n <= 2 * p {
        for (x, d) in dst.iter_mut().enumerate() {
            let s: f32 = (0..=2 * p)
                .map(|k| src[reflect101(x as isize + k as isize - p as isize, n)])
                .sum();
            *d = scale * s;
        }
        return;
    }
    let m = n - 2 * p;
    let interior = &mut dst[p..n - p];
    match p {
        // one pass for the common radii
        1 => {
            let (a, b, c) = (&src[..m], &src[1..m + 1], &src[2..m + 2]);
            for x in 0..m {
                interior[x] = scale * (a[x] + b[x] + c[x]);
            }
        }
        2 => {
            let (a, b, c) = (&src[..m], &src[1..m + 1], &src[2..m + 2]);
            let (d, e) = (&src[3..m + 3], &src[4..m + 4]);
            for x in 0..m {
                interior[x] = scale * (a[x] + b[x] + c[x] + d[x] + e[x]);
            }
        }
        _ => {
            interior.copy_from_slice(&src[..m]);
            for k in 1..=2 * p {
                for (d, s) in interior.iter_mut().zip(&src[k..m + k]) {
                    *d += s;
                }
            }
            interior.iter_mut().for_each(|d| *d *= scale);
        }
    }
    for x in (0..p).chain(n - p..n) {
        let s: f32 = (0..=2 * p)
            .map(|k| src[reflect101(x as isize + k as isize - p as isize, n)])
            .sum();
        dst[x] = scale * s;
    }
}

/// 3-tap horizontal derivative `[-1, 0, 1]` and smoothing `[1, 2, 1]`, reflect-101.
#[inline(always)]
fn sobel_rows(row: &[f32], d: &mut [f32], s: &mut [f32]) {
    let w = row.len();
    if w < 3 {
        for x in 0..w {
            let l = row[reflect101(x as isize - 1, w)];
            let r = row[reflect101(x as isize + 1, w)];
            d[x] = r - l;
            s[x] = l + 2.0 * row[x] + r;
        }
        return;
    }
    for x in 1..w - 1 {
        d[x] = row[x + 1] - row[x - 1];
        s[x] = row[x - 1] + 2.0 * row[x] + row[x + 1];
    }
    d[0] = 0.0;
    s[0] = 2.0 * row[1] + 2.0 * row[0];
    d[w - 1] = 0.0;
    s[w - 1] = 2.0 * row[w - 2] + 2.0 * row[w - 1];
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp_image(w: usize, h: usize, gx: f32, gy: f32) -> RgbImage {
        let mut data = Vec::with_capacity(3 * w * h);
        for y in 0..h {
            for x in 0..w {
                let v = (100.0 + gx * x as f32 + gy * y as f32).round() as u8;
                data.extend_from_slice(&[v, v, v]);
            }
        }
        RgbImage::new(w, h, data).unwrap()
    }

    #[test]
    fn ln_positive_matches_std() {
        for &x in &[1e-30f32, 1e-6, 0.3, 1.0, 1.4, 2.0, 7.5, 1e6, 3.0e38] {
            let (a, b) = (ln_positive(x), x.ln());
            assert!((a - b).abs() <= 2e-6 * b.abs().max(1.0), "{x}: {a} vs {b}");
        }
    }

    #[test]
    fn flat_image_carries_no_information() {
        let emi = StaticEmi::new(EmiSettings::default()).unwrap();
        let map = emi.map(&ramp_image(20, 10, 0.0, 0.0));
        assert!(map.data.iter().all(|&v| v.abs() < 1e-6));
    }

    #[test]
    fn a_ramp_gives_the_closed_form_rank_one_information() {
        // grey ramp of 1 grey level per column: per channel ∂f/∂x = 8/255 with Sobel, so
        // J'J = diag(3 (8/255)², 0) and I = ½ ln(1 + η_w · 3 (8/255)²) away from the borders.
        let settings = EmiSettings::default();
        let emi = StaticEmi::new(settings.clone()).unwrap();
        let map = emi.map(&ramp_image(40, 12, 1.0, 0.0));
        let g = 8.0f32 / 255.0;
        let want = 0.5 * (1.0 + settings.eta_w * 3.0 * g * g).ln();
        let got = map.at(20, 6);
        assert!((got - want).abs() < 1e-5, "{got} vs {want}");
    }

    #[test]
    fn corners_beat_edges_beat_flat() {
        // a bright square on dark: a corner constrains both directions of motion
        let (w, h) = (40, 40);
        let mut data = vec![20u8; 3 * w * h];
        for y in 10..30 {
            for x in 10..30 {
                data[3 * (y * w + x)..3 * (y * w + x) + 3].copy_from_slice(&[220, 220, 220]);
            }
        }
        let img = RgbImage::new(w, h, data).unwrap();
        let map = StaticEmi::new(EmiSettings::default()).unwrap().map(&img);
        let (corner, edge, flat) = (map.at(10, 10), map.at(20, 10), map.at(20, 20));
        assert!(corner > edge && edge > flat, "{corner} {edge} {flat}");
    }

    #[test]
    fn parallel_gaussian_and_colour_paths_agree_with_serial() {
        let (w, h) = (71, 53);
        let data: Vec<u8> = (0..3 * w * h).map(|i| ((i * 7919) % 251) as u8).collect();
        let img = RgbImage::new(w, h, data).unwrap();
        for settings in [
            EmiSettings::default(),
            EmiSettings {
                derivative: Derivative::Gaussian { sigma: 1.2 },
                pooling: Pooling::Gaussian { sigma: 2.0 },
                color_space: ColorSpace::Lab,
                channel_weights: vec![1.0, 0.5, 0.5],
                ..EmiSettings::default()
            },
            EmiSettings {
                pooling: Pooling::None,
                color_space: ColorSpace::Gray,
                ..EmiSettings::default()
            },
        ] {
            let emi = StaticEmi::new(settings).unwrap();
            let a = emi.map(&img);
            assert_eq!(a, emi.map_parallel(&img));
            assert!(a.data.iter().all(|v| v.is_finite() && *v >= -1e-6));
        }
    }

    #[test]
    fn simd_and_portable_paths_give_the_same_bytes() {
        let (w, h) = (67, 40);
        let data: Vec<u8> = (0..3 * w * h).map(|i| ((i * 7919) % 253) as u8).collect();
        let img = RgbImage::new(w, h, data).unwrap();
        for settings in [
            EmiSettings::default(),
            EmiSettings {
                derivative: Derivative::Gaussian { sigma: 1.5 },
                pooling: Pooling::Gaussian { sigma: 1.0 },
                color_space: ColorSpace::Opponent,
                ..EmiSettings::default()
            },
        ] {
            let emi = StaticEmi::new(settings).unwrap();
            let planes = match emi.settings.color_space {
                ColorSpace::Rgb => None,
                space => Some(img.channels(space)),
            };
            let source = Source {
                image: &img,
                planes: planes.as_deref(),
            };
            let (mut a, mut b) = (vec![0.0f32; w * 32], vec![0.0f32; w * 32]);
            let strip = |out| Strip {
                y0: 0,
                y1: 32,
                out,
                out_width: 1,
            };
            let sink = emi.logdet_sink();
            run_strip(
                &mut Scratch::default(),
                &source,
                &emi.kernels,
                strip(&mut a),
                &sink,
            );
            run_strip_dispatch(
                &mut Scratch::default(),
                &source,
                &emi.kernels,
                strip(&mut b),
                &sink,
            );
            assert_eq!(a, b);
        }
    }

    #[test]
    fn strip_boundaries_do_not_show() {
        // the map of a tall image equals the map computed on its own rows, strip by strip:
        // compare with a direct (unstriped) evaluation of the formula
        let (w, h) = (9, 70);
        let data: Vec<u8> = (0..3 * w * h).map(|i| ((i * 31) % 256) as u8).collect();
        let img = RgbImage::new(w, h, data).unwrap();
        let settings = EmiSettings::default();
        let map = StaticEmi::new(settings.clone()).unwrap().map(&img);
        let ch = img.channels(ColorSpace::Rgb);
        let sobel = |p: &Plane, x: usize, y: usize| {
            let g = |dx: isize, dy: isize| {
                p.at(
                    reflect101(x as isize + dx, w),
                    reflect101(y as isize + dy, h),
                )
            };
            let gx = g(1, -1) - g(-1, -1) + 2.0 * (g(1, 0) - g(-1, 0)) + g(1, 1) - g(-1, 1);
            let gy = g(-1, 1) - g(-1, -1) + 2.0 * (g(0, 1) - g(0, -1)) + g(1, 1) - g(1, -1);
            (gx, gy)
        };
        let mut t = vec![[0.0f32; 3]; w * h];
        for y in 0..h {
            for x in 0..w {
                for p in &ch {
                    let (gx, gy) = sobel(p, x, y);
                    t[y * w + x][0] += gx * gx;
                    t[y * w + x][1] += gx * gy;
                    t[y * w + x][2] += gy * gy;
                }
            }
        }
        for y in 0..h {
            for x in 0..w {
                let mut s = [0.0f32; 3];
                for dy in -2..=2isize {
                    for dx in -2..=2isize {
                        let q =
                            t[reflect101(y as isize + dy, h) * w + reflect101(x as isize + dx, w)];
                        for k in 0..3 {
                            s[k] += q[k] / 25.0;
                        }
                    }
                }
                let det = (1.0 + 100.0 * s[0]) * (1.0 + 100.0 * s[2]) - (100.0 * s[1]).powi(2);
                let want = 0.5 * det.ln();
                let got = map.at(x, y);
                assert!(
                    (got - want).abs() < 2e-4 * want.abs().max(1.0),
                    "({x},{y}) {got} {want}"
                );
            }
        }
    }

    #[test]
    fn bad_settings_are_named() {
        let e = StaticEmi::new(EmiSettings {
            eta_theta: 0.0,
            ..EmiSettings::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("eta_theta"), "{e}");
        let e = StaticEmi::new(EmiSettings {
            channel_weights: vec![1.0],
            ..EmiSettings::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("channel weights"), "{e}");
    }
}
