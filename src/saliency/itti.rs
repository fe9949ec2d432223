//! The Itti-Koch-Niebur model (Itti, Koch & Niebur 1998, "A model of saliency-based visual
//! attention for rapid scene analysis"), the seed's first baseline (2.3), with the flicker
//! channel of its video form (Itti, Dhavale & Pighin 2003) for movies (Figures 2.3, 2.4).
//!
//! Nine-level dyadic Gaussian pyramids (5-tap binomial filter, then every second pixel) of
//! intensity `I = (r+g+b)/3`, the broadly tuned colours `R, G, B, Y` (r, g, b divided by `I`
//! where `I` exceeds a tenth of its maximum), Gabor energy at 0°, 45°, 90°, 135° and, for
//! movies, flicker `|I_t − I_{t−1}|`. Centre-surround differences between centre levels
//! `c ∈ {2, 3, 4}` and surround levels `s = c + δ, δ ∈ {3, 4}`; feature maps normalised by
//! `N(·)`, added across scales at level 4 into conspicuity maps, normalised again and averaged.
//!
//! `N(·)` promotes maps with one strong peak: scale to `[0, 1]`, find the global maximum `M`
//! and the mean `m̄` of the other local maxima, multiply by `(M − m̄)²`. The first step (the
//! paper's) removes each map's amplitude, so every frame of a movie looks equally salient;
//! [`ItttNormalization::Amplitude`] skips it and multiplies by `(1 − m̄/M)²`, keeping the
//! map's units, which is what comparing salience across frames (Figure 2.3) needs.

use super::image::{Plane, RgbImage};

/// Which form of the normalisation operator `N(·)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ItttNormalization {
    /// The paper's: each map scaled to [0, 1] first.
    #[default]
    Range,
    /// Amplitude kept: `m · (1 − m̄/M)²`.
    Amplitude,
}

/// Settings of the Itti model.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IttiSettings {
    /// The normalisation operator.
    pub normalization: ItttNormalization,
    /// Gabor envelope σ in pixels of each pyramid level.
    pub gabor_sigma: f32,
    /// Gabor wavelength in pixels.
    pub gabor_wavelength: f32,
}

impl std::str::FromStr for ItttNormalization {
    type Err = crate::io::UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "range" => Ok(Self::Range),
            "amplitude" => Ok(Self::Amplitude),
            other => Err(crate::io::UnknownName {
                what: "normalisation",
                given: other.to_string(),
                choices: "range, amplitude",
            }),
        }
    }
}

impl Default for IttiSettings {
    fn default() -> Self {
        Self {
            normalization: ItttNormalization::Range,
            gabor_sigma: 2.0,
            gabor_wavelength: 5.0,
        }
    }
}

const LEVELS: usize = 9;
const CENTRES: [usize; 3] = [2, 3, 4];
const DELTAS: [usize; 2] = [3, 4];
const MAP_LEVEL: usize = 4;

/// The Itti-Koch-Niebur model.
#[derive(Debug, Clone)]
pub struct Itti {
    settings: IttiSettings,
    /// Even and odd Gabor kernels per orientation, (2r+1)² row-major.
    gabors: Vec<(Vec<f32>, Vec<f32>)>,
    radius: usize,
}

impl Itti {
    /// A model with `settings`.
    pub fn new(settings: IttiSettings) -> Self {
        let radius = (2.5 * settings.gabor_sigma).ceil() as usize;
        let gabors = [0.0f32, 45.0, 90.0, 135.0]
            .iter()
            .map(|deg| gabor_pair(deg.to_radians(), &settings, radius))
            .collect();
        Self {
            settings,
            gabors,
            radius,
        }
    }

    /// The saliency map of one image, at the image's size.
    pub fn map(&self, image: &RgbImage) -> Plane {
        self.saliency(image, None)
    }

    /// The saliency of `frame` with the flicker channel from `previous`.
    pub fn map_motion(&self, previous: &RgbImage, frame: &RgbImage) -> Plane {
        self.saliency(frame, Some(previous))
    }

    fn saliency(&self, image: &RgbImage, previous: Option<&RgbImage>) -> Plane {
        let channels = ColourChannels::of(image);
        let intensity = pyramid(&channels.i);
        let (r, g, b, y) = (
            pyramid(&channels.r),
            pyramid(&channels.g),
            pyramid(&channels.b),
            pyramid(&channels.y),
        );
        let size = (intensity[MAP_LEVEL].width, intensity[MAP_LEVEL].height);
        let n = |m: Plane| normalize(m, self.settings.normalization);

        let mut conspicuity = Vec::new();
        // intensity
        conspicuity.push(n(
            self.across_scales(size, |c, s| abs_diff(&intensity[c], &intensity[s]))
        ));
        // colour double opponency
        let rg: Vec<Plane> = (0..LEVELS).map(|l| sub(&r[l], &g[l])).collect();
        let by: Vec<Plane> = (0..LEVELS).map(|l| sub(&b[l], &y[l])).collect();
        conspicuity.push(n(self.across_scales(size, |c, s| {
            let a = n(abs_diff(&rg[c], &rg[s]));
            let b = n(abs_diff(&by[c], &by[s]));
            add(&a, &b)
        })));
        // orientation
        let mut orientation = Plane::zeros(size.0, size.1);
        for (even, odd) in &self.gabors {
            let o: Vec<Plane> = intensity
                .iter()
                .enumerate()
                .map(|(l, p)| {
                    if l >= CENTRES[0] {
                        gabor_energy(p, even, odd, self.radius)
                    } else {
                        Plane::zeros(1, 1)
                    }
                })
                .collect();
            let m = n(self.across_scales(size, |c, s| abs_diff(&o[c], &o[s])));
            orientation = add(&orientation, &m);
        }
        conspicuity.push(n(orientation));
        // flicker
        if let Some(previous) = previous {
            let before = ColourChannels::of(previous);
            let flicker = Plane {
                data: channels
                    .i
                    .data
                    .iter()
                    .zip(&before.i.data)
                    .map(|(a, b)| (a - b).abs())
                    .collect(),
                ..channels.i.clone()
            };
            let f = pyramid(&flicker);
            conspicuity.push(n(self.across_scales(size, |c, s| abs_diff(&f[c], &f[s]))));
        }
        let count = conspicuity.len() as f32;
        let mut sum = Plane::zeros(size.0, size.1);
        for c in &conspicuity {
            sum = add(&sum, c);
        }
        sum.data.iter_mut().for_each(|v| *v /= count);
        sum.resized(image.width, image.height)
    }

    /// `⊕_{c, s} N(feature(c, s))` at level 4.
    fn across_scales(
        &self,
        size: (usize, usize),
        feature: impl Fn(usize, usize) -> Plane,
    ) -> Plane {
        let mut out = Plane::zeros(size.0, size.1);
        for c in CENTRES {
            for d in DELTAS {
                let m = normalize(feature(c, c + d), self.settings.normalization);
                out = add(&out, &m.resized(size.0, size.1));
            }
        }
        out
    }
}

struct ColourChannels {
    i: Plane,
    r: Plane,
    g: Plane,
    b: Plane,
    y: Plane,
}

impl ColourChannels {
    fn of(image: &RgbImage) -> Self {
        let n = image.width * image.height;
        let mut out = [(); 5].map(|_| vec![0.0f32; n]);
        let mut max_i = 0.0f32;
        for (i, px) in image.data.chunks_exact(3).enumerate() {
            let v = (px[0] as f32 + px[1] as f32 + px[2] as f32) / (3.0 * 255.0);
            out[0][i] = v;
            max_i = max_i.max(v);
        }
        for (i, px) in image.data.chunks_exact(3).enumerate() {
            let intensity = out[0][i];
            if intensity <= max_i / 10.0 || intensity <= 0.0 {
                continue;
            }
            let [r, g, b] = [px[0], px[1], px[2]].map(|v| v as f32 / 255.0 / intensity);
            out[1][i] = (r - (g + b) / 2.0).max(0.0);
            out[2][i] = (g - (r + b) / 2.0).max(0.0);
            out[3][i] = (b - (r + g) / 2.0).max(0.0);
            out[4][i] = ((r + g) / 2.0 - (r - g).abs() / 2.0 - b).max(0.0);
        }
        let [i, r, g, b, y] = out.map(|data| Plane {
            width: image.width,
            height: image.height,
            data,
        });
        Self { i, r, g, b, y }
    }
}

/// Levels 0..8: each the previous blurred by `[1 4 6 4 1]/16` and subsampled by 2.
fn pyramid(base: &Plane) -> Vec<Plane> {
    const K: [f32; 5] = [1.0 / 16.0, 4.0 / 16.0, 6.0 / 16.0, 4.0 / 16.0, 1.0 / 16.0];
    let mut levels = vec![base.clone()];
    for _ in 1..LEVELS {
        let prev = levels.last().expect("level 0");
        let blurred = prev.separable(&K, &K);
        let (w, h) = (prev.width.div_ceil(2), prev.height.div_ceil(2));
        let mut data = Vec::with_capacity(w * h);
        for y in 0..h {
            for x in 0..w {
                data.push(blurred.at(2 * x, 2 * y));
            }
        }
        levels.push(Plane {
            width: w,
            height: h,
            data,
        });
    }
    levels
}

/// `|centre ⊖ surround|`: the surround interpolated to the centre's size.
fn abs_diff(centre: &Plane, surround: &Plane) -> Plane {
    let s = surround.resized(centre.width, centre.height);
    Plane {
        data: centre
            .data
            .iter()
            .zip(&s.data)
            .map(|(a, b)| (a - b).abs())
            .collect(),
        ..centre.clone()
    }
}

fn add(a: &Plane, b: &Plane) -> Plane {
    Plane {
        data: a.data.iter().zip(&b.data).map(|(x, y)| x + y).collect(),
        ..a.clone()
    }
}

fn sub(a: &Plane, b: &Plane) -> Plane {
    Plane {
        data: a.data.iter().zip(&b.data).map(|(x, y)| x - y).collect(),
        ..a.clone()
    }
}

/// `N(·)`: see the module documentation.
fn normalize(mut map: Plane, mode: ItttNormalization) -> Plane {
    let (lo, hi) = map.range();
    if hi <= lo || hi.is_nan() || lo.is_nan() {
        map.data.iter_mut().for_each(|v| *v = 0.0);
        return map;
    }
    if mode == ItttNormalization::Range {
        map.data.iter_mut().for_each(|v| *v = (*v - lo) / (hi - lo));
    }
    let (lo, top) = map.range();
    let threshold = lo + (top - lo) / 10.0;
    let (w, h) = (map.width, map.height);
    let (mut sum, mut count) = (0.0f64, 0usize);
    let mut global_seen = false;
    for y in 0..h {
        for x in 0..w {
            let v = map.at(x, y);
            if v < threshold {
                continue;
            }
            let mut is_max = true;
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if (dx, dy) != (0, 0)
                        && nx >= 0
                        && ny >= 0
                        && (nx as usize) < w
                        && (ny as usize) < h
                        && map.at(nx as usize, ny as usize) > v
                    {
                        is_max = false;
                    }
                }
            }
            if is_max {
                if v == top && !global_seen {
                    global_seen = true;
                } else {
                    sum += v as f64;
                    count += 1;
                }
            }
        }
    }
    let mean_others = if count > 0 {
        (sum / count as f64) as f32
    } else {
        0.0
    };
    let factor = match mode {
        ItttNormalization::Range => (top - mean_others).powi(2),
        ItttNormalization::Amplitude => (1.0 - mean_others / top).powi(2),
    };
    map.data.iter_mut().for_each(|v| *v *= factor);
    map
}

fn gabor_pair(theta: f32, s: &IttiSettings, radius: usize) -> (Vec<f32>, Vec<f32>) {
    let r = radius as i64;
    let (mut even, mut odd) = (Vec::new(), Vec::new());
    for y in -r..=r {
        for x in -r..=r {
            let (xf, yf) = (x as f32, y as f32);
            let xp = xf * theta.cos() + yf * theta.sin();
            let yp = -xf * theta.sin() + yf * theta.cos();
            let envelope = (-(xp * xp + yp * yp) / (2.0 * s.gabor_sigma * s.gabor_sigma)).exp();
            let phase = 2.0 * std::f32::consts::PI * xp / s.gabor_wavelength;
            even.push(envelope * phase.cos());
            odd.push(envelope * phase.sin());
        }
    }
    // zero mean for the even kernel, so flat regions give no response
    let mean = even.iter().sum::<f32>() / even.len() as f32;
    even.iter_mut().for_each(|v| *v -= mean);
    (even, odd)
}

/// `sqrt(even² + odd²)` of the plane correlated with a quadrature pair (borders clamped).
fn gabor_energy(p: &Plane, even: &[f32], odd: &[f32], radius: usize) -> Plane {
    let (w, h) = (p.width, p.height);
    let side = 2 * radius + 1;
    let r = radius as i64;
    let mut out = Plane::zeros(w, h);
    for y in 0..h {
        for x in 0..w {
            let (mut e, mut o) = (0.0f32, 0.0f32);
            for ky in 0..side {
                let sy = (y as i64 + ky as i64 - r).clamp(0, h as i64 - 1) as usize;
                for kx in 0..side {
                    let sx = (x as i64 + kx as i64 - r).clamp(0, w as i64 - 1) as usize;
                    let v = p.data[sy * w + sx];
                    e += even[ky * side + kx] * v;
                    o += odd[ky * side + kx] * v;
                }
            }
            out.data[y * w + x] = (e * e + o * o).sqrt();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grey(w: usize, h: usize, v: u8) -> Vec<u8> {
        vec![v; 3 * w * h]
    }

    #[test]
    fn a_colour_singleton_pops_out() {
        let (w, h) = (128, 128);
        let mut data = grey(w, h, 120);
        for y in 60..68 {
            for x in 90..98 {
                data[3 * (y * w + x)..3 * (y * w + x) + 3].copy_from_slice(&[230, 30, 30]);
            }
        }
        let map = Itti::new(IttiSettings::default()).map(&RgbImage::new(w, h, data).unwrap());
        assert_eq!((map.width, map.height), (w, h));
        let at_target = map.at(94, 64);
        let far = map.at(20, 100);
        assert!(at_target > 5.0 * far.max(1e-6), "{at_target} vs {far}");
    }

    #[test]
    fn flicker_raises_amplitude_salience_with_change() {
        let (w, h) = (96, 96);
        // 8-pixel blocks of pseudo-random grey
        let base: Vec<u8> = (0..3 * w * h)
            .map(|i| {
                let (x, y) = (i / 3 % w / 8, i / 3 / w / 8);
                ((x * 7919 + y * 104_729) % 200 + 30) as u8
            })
            .collect();
        let frame = RgbImage::new(w, h, base).unwrap();
        let model = Itti::new(IttiSettings {
            normalization: ItttNormalization::Amplitude,
            ..IttiSettings::default()
        });
        let still = model.map_motion(&frame, &frame).mean();
        let moved = model.map_motion(&frame.crop(4, 0, w, h), &frame).mean();
        assert!(moved > still, "{moved} vs {still}");
    }
}
