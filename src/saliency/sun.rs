//! SUN, saliency using natural statistics (Zhang, Tong, Marks, Shan & Cottrell 2008), the
//! seed's second baseline (2.3): bottom-up saliency is the self-information `−log p(F = f)`
//! of local features under the statistics of natural images. Features are difference-of-
//! Gaussian responses of the intensity and two colour-opponent channels at four scales; each
//! response's distribution is a generalised Gaussian `p(f) ∝ exp(−|f/σ|^θ)` fitted to a
//! training set of images by matching `E|f|` and `E f²`; the features are taken as independent
//! so the saliency is `Σ_i |f_i/σ_i|^θ_i` (constants dropped).
//!
//! For movies (Figure 2.3) the model adds spatio-temporal features as SUNDAy does (Zhang, Tong
//! & Cottrell 2009): every spatial feature's response is passed through a difference-of-
//! exponentials (DoE) temporal filter, two leaky running averages of the response with
//! different memories, so a feature that stays put gives no temporal response and one that
//! changes does. The running averages weight a new frame by `ρ / (1 + ρ)` with `ρ = 1` and
//! `ρ = 2` (the two temporal scales of Butko et al.'s FastSUN, 2008). Each DoE feature's
//! statistics are fitted on training movies, like the spatial ones on images.

use statrs::function::gamma::ln_gamma;

use super::image::{Plane, RgbImage};
use super::SaliencyError;

/// The DoG scales in pixels (σ; the surround is 1.6 σ).
pub const SCALES: [f32; 4] = [1.0, 2.0, 4.0, 8.0];

/// The fitted distribution of one feature.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FeatureStatistics {
    /// Channel: 0 intensity, 1 red-green, 2 blue-yellow.
    pub channel: usize,
    /// DoG centre scale σ in pixels.
    pub sigma: f32,
    /// Whether the feature is temporal (of the frame difference).
    pub temporal: bool,
    /// Generalised-Gaussian scale.
    pub scale: f64,
    /// Generalised-Gaussian shape θ (2 Gaussian, 1 Laplacian).
    pub shape: f64,
}

/// A fitted SUN model.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SunModel {
    /// Longest side the images were scaled to when fitting (and are scaled to when rating).
    pub max_side: usize,
    /// The spatial features.
    pub spatial: Vec<FeatureStatistics>,
    /// The temporal features (empty unless fitted on movies).
    #[serde(default)]
    pub temporal: Vec<FeatureStatistics>,
    /// Images (or frame pairs) the statistics came from.
    pub training_images: usize,
}

/// Intensity, red-green and blue-yellow channels in [0, 1] units.
fn sun_channels(image: &RgbImage) -> [Plane; 3] {
    let n = image.width * image.height;
    let mut c = [vec![0.0f32; n], vec![0.0f32; n], vec![0.0f32; n]];
    for (i, px) in image.data.chunks_exact(3).enumerate() {
        let [r, g, b] = [px[0], px[1], px[2]].map(|v| v as f32 / 255.0);
        c[0][i] = (r + g + b) / 3.0;
        c[1][i] = r - g;
        c[2][i] = b - (r + g) / 2.0;
    }
    c.map(|data| Plane {
        width: image.width,
        height: image.height,
        data,
    })
}

fn dog(plane: &Plane, sigma: f32) -> Plane {
    let a = plane.gaussian_blurred(sigma);
    let b = plane.gaussian_blurred(1.6 * sigma);
    Plane {
        data: a.data.iter().zip(&b.data).map(|(x, y)| x - y).collect(),
        ..a
    }
}

/// Fits a generalised Gaussian by the moment ratio `(E|f|)² / E f² = Γ(2/θ)² / (Γ(1/θ) Γ(3/θ))`,
/// increasing in θ, solved by bisection on θ ∈ [0.05, 10].
pub fn fit_generalized_gaussian(values: &[f32]) -> Result<(f64, f64), SaliencyError> {
    let n = values.len() as f64;
    let m1 = values.iter().map(|v| v.abs() as f64).sum::<f64>() / n;
    let m2 = values.iter().map(|v| (*v as f64).powi(2)).sum::<f64>() / n;
    if !(m2 > 0.0 && m2.is_finite()) {
        return Err(SaliencyError::Mismatch(
            "SUN: a feature is zero on every training pixel (use images with texture)".into(),
        ));
    }
    let target = m1 * m1 / m2;
    let ratio = |t: f64| (2.0 * ln_gamma(2.0 / t) - ln_gamma(1.0 / t) - ln_gamma(3.0 / t)).exp();
    let (mut lo, mut hi) = (0.05f64, 10.0f64);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if ratio(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let shape = 0.5 * (lo + hi);
    let scale = (m2 * (ln_gamma(1.0 / shape) - ln_gamma(3.0 / shape)).exp()).sqrt();
    Ok((scale, shape))
}

impl SunModel {
    /// Fits the spatial statistics on `images` (each scaled to `max_side`), from every
    /// `stride`-th pixel of every image.
    pub fn fit(images: &[RgbImage], max_side: usize, stride: usize) -> Result<Self, SaliencyError> {
        if images.is_empty() {
            return Err(SaliencyError::Mismatch("SUN: no training images".into()));
        }
        let mut samples: Vec<Vec<f32>> = vec![Vec::new(); 3 * SCALES.len()];
        for image in images {
            let img = image.fit_within(max_side);
            let channels = sun_channels(&img);
            for (c, plane) in channels.iter().enumerate() {
                for (s, &sigma) in SCALES.iter().enumerate() {
                    let r = dog(plane, sigma);
                    samples[c * SCALES.len() + s].extend(r.data.iter().step_by(stride.max(1)));
                }
            }
        }
        let mut spatial = Vec::new();
        for c in 0..3 {
            for (s, &sigma) in SCALES.iter().enumerate() {
                let (scale, shape) = fit_generalized_gaussian(&samples[c * SCALES.len() + s])?;
                spatial.push(FeatureStatistics {
                    channel: c,
                    sigma,
                    temporal: false,
                    scale,
                    shape,
                });
            }
        }
        Ok(Self {
            max_side,
            spatial,
            temporal: Vec::new(),
            training_images: images.len(),
        })
    }

    /// Fits the temporal statistics: one DoE feature per spatial feature, from every third
    /// pixel of every frame after the first of each training movie.
    pub fn fit_temporal(&mut self, movies: &[Vec<RgbImage>]) -> Result<(), SaliencyError> {
        let mut samples: Vec<Vec<f32>> = vec![Vec::new(); self.spatial.len()];
        let mut frames = 0;
        for movie in movies {
            let mut filters = TemporalFilters::default();
            for (k, frame) in movie.iter().enumerate() {
                let responses = self.spatial_responses(frame);
                let changes = filters.update(&responses);
                if k > 0 {
                    for (s, change) in samples.iter_mut().zip(&changes) {
                        s.extend(change.data.iter().step_by(3));
                    }
                    frames += 1;
                }
            }
        }
        if frames == 0 {
            return Err(SaliencyError::Mismatch(
                "SUN: no frame pairs to fit temporal statistics on".into(),
            ));
        }
        self.temporal = self
            .spatial
            .iter()
            .zip(&samples)
            .map(|(f, s)| {
                let (scale, shape) = fit_generalized_gaussian(s)?;
                Ok(FeatureStatistics {
                    temporal: true,
                    scale,
                    shape,
                    ..*f
                })
            })
            .collect::<Result<_, SaliencyError>>()?;
        Ok(())
    }

    /// Each spatial feature's DoG response to `image`, in the order of `spatial`.
    fn spatial_responses(&self, image: &RgbImage) -> Vec<Plane> {
        let channels = sun_channels(image);
        self.spatial
            .iter()
            .map(|f| dog(&channels[f.channel], f.sigma))
            .collect()
    }

    /// The self-information map of `image` at its own size.
    pub fn map(&self, image: &RgbImage) -> Plane {
        let mut out = Plane::zeros(image.width, image.height);
        for (f, response) in self.spatial.iter().zip(self.spatial_responses(image)) {
            add_information(&mut out, &response, f);
        }
        out
    }

    /// A rater of one movie, frame by frame (the temporal filters start at the first frame).
    pub fn movie(&self) -> SunMovie<'_> {
        SunMovie {
            model: self,
            filters: TemporalFilters::default(),
        }
    }

    /// Reads a model written by [`SunModel::write`].
    pub fn read(path: &std::path::Path) -> Result<Self, SaliencyError> {
        let bytes = SaliencyError::read_file(path)?;
        let model: Self = serde_json::from_slice(&bytes).map_err(|e| SaliencyError::Format {
            path: path.to_path_buf(),
            reason: format!("not a SUN model: {e}"),
        })?;
        let bad = model.spatial.iter().chain(&model.temporal).any(|f| {
            !(f.scale > 0.0 && f.scale.is_finite() && f.shape > 0.0 && f.shape.is_finite())
        });
        if model.spatial.is_empty() || bad {
            return Err(SaliencyError::Format {
                path: path.to_path_buf(),
                reason: "a SUN model needs spatial features with positive finite scale and shape"
                    .into(),
            });
        }
        // the temporal features are the DoE filters of the spatial ones, feature by feature
        let paired = model.temporal.is_empty()
            || (model.temporal.len() == model.spatial.len()
                && model.temporal.iter().zip(&model.spatial).all(|(t, s)| {
                    t.temporal && !s.temporal && t.channel == s.channel && t.sigma == s.sigma
                }));
        if !paired {
            return Err(SaliencyError::Format {
                path: path.to_path_buf(),
                reason: format!(
                    "its {} temporal features do not match its {} spatial features one for one \
                     (same channel and scale, in order)",
                    model.temporal.len(),
                    model.spatial.len()
                ),
            });
        }
        Ok(model)
    }

    /// Writes the model as JSON (atomically).
    pub fn write(&self, path: &std::path::Path) -> Result<(), SaliencyError> {
        let mut text = serde_json::to_vec_pretty(self).map_err(|e| SaliencyError::Format {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        text.push(b'\n');
        crate::io::write_atomic(path, &text)?;
        Ok(())
    }
}

/// SUN over a movie: the spatio-temporal self-information of each frame in turn.
pub struct SunMovie<'a> {
    model: &'a SunModel,
    filters: TemporalFilters,
}

impl SunMovie<'_> {
    /// The self-information of the next frame: its spatial features plus the DoE responses
    /// of their change (zero at the first frame, where the filters start).
    pub fn step(&mut self, frame: &RgbImage) -> Plane {
        let responses = self.model.spatial_responses(frame);
        let mut out = Plane::zeros(frame.width, frame.height);
        for (f, response) in self.model.spatial.iter().zip(&responses) {
            add_information(&mut out, response, f);
        }
        let changes = self.filters.update(&responses);
        for (f, change) in self.model.temporal.iter().zip(&changes) {
            add_information(&mut out, change, f);
        }
        out
    }
}

/// The DoE filters of every feature: two leaky running averages that weight a new response
/// by `ρ / (1 + ρ)`, `ρ` = [`DOE_RATES`].
#[derive(Debug, Default)]
struct TemporalFilters {
    averages: Vec<[Plane; 2]>,
}

/// The DoE filters' rates `ρ` (FastSUN's first two temporal scales).
const DOE_RATES: [f32; 2] = [1.0, 2.0];

impl TemporalFilters {
    /// Takes the next frame's responses and returns each feature's DoE response (fast
    /// average minus slow); the first frame fills both averages.
    fn update(&mut self, responses: &[Plane]) -> Vec<Plane> {
        if self.averages.len() != responses.len() {
            self.averages = responses.iter().map(|r| [r.clone(), r.clone()]).collect();
        }
        let [slow, fast] = DOE_RATES.map(|rho| rho / (1.0 + rho));
        self.averages
            .iter_mut()
            .zip(responses)
            .map(|([a_slow, a_fast], r)| {
                let mut change = Plane::zeros(r.width, r.height);
                for (((s, f), c), &v) in a_slow
                    .data
                    .iter_mut()
                    .zip(a_fast.data.iter_mut())
                    .zip(change.data.iter_mut())
                    .zip(&r.data)
                {
                    *s += slow * (v - *s);
                    *f += fast * (v - *f);
                    *c = *f - *s;
                }
                change
            })
            .collect()
    }
}

fn add_information(out: &mut Plane, response: &Plane, f: &FeatureStatistics) {
    let (scale, shape) = (f.scale as f32, f.shape as f32);
    for (o, r) in out.data.iter_mut().zip(&response.data) {
        *o += (r.abs() / scale).powf(shape);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn generalized_gaussian_fit_recovers_gaussian_and_laplacian_shapes() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let normal: Vec<f32> = (0..200_000)
            .map(|_| rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng))
            .map(|v: f64| (0.5 * v) as f32)
            .collect();
        let (scale, shape) = fit_generalized_gaussian(&normal).unwrap();
        // a Gaussian of sd 0.5 is a generalised Gaussian with θ = 2, scale √2 · 0.5
        assert!((shape - 2.0).abs() < 0.05, "{shape}");
        assert!((scale - 0.5 * 2f64.sqrt()).abs() < 0.01, "{scale}");
        let laplace: Vec<f32> = (0..200_000)
            .map(|_| {
                let u: f64 = rng.random_range(-0.5..0.5);
                (-u.signum() * (1.0 - 2.0 * u.abs()).ln()) as f32
            })
            .collect();
        let (scale, shape) = fit_generalized_gaussian(&laplace).unwrap();
        assert!(
            (shape - 1.0).abs() < 0.05 && (scale - 1.0).abs() < 0.03,
            "{shape} {scale}"
        );
    }

    #[test]
    fn rare_features_are_salient() {
        // textured training images; then one image with a single bright blob on grey
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let train: Vec<RgbImage> = (0..3)
            .map(|_| {
                let data = (0..3 * 64 * 64)
                    .map(|_| rng.random_range(90..160u8))
                    .collect();
                RgbImage::new(64, 64, data).unwrap()
            })
            .collect();
        let model = SunModel::fit(&train, 64, 2).unwrap();
        let mut data = vec![128u8; 3 * 64 * 64];
        for y in 30..34 {
            for x in 30..34 {
                data[3 * (y * 64 + x)..3 * (y * 64 + x) + 3].copy_from_slice(&[250, 40, 40]);
            }
        }
        let map = model.map(&RgbImage::new(64, 64, data).unwrap());
        assert!(map.at(32, 32) > 10.0 * map.at(5, 5).max(1e-3));
    }

    #[test]
    fn a_still_movie_adds_no_temporal_information_and_a_moving_one_does() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let world: Vec<u8> = (0..3 * 96 * 64)
            .map(|_| rng.random_range(60..200u8))
            .collect();
        let world = RgbImage::new(96, 64, world).unwrap();
        let window = |x: usize| world.crop(x, 0, 48, 48);
        let mut model = SunModel::fit(std::slice::from_ref(&world), 96, 2).unwrap();
        // training movies: the window sliding one pixel per frame
        model
            .fit_temporal(&[(0..12).map(window).collect()])
            .unwrap();
        assert_eq!(model.temporal.len(), model.spatial.len());
        assert!(model.temporal.iter().all(|f| f.temporal && f.scale > 0.0));
        // a written model reads back; one whose temporal features do not pair is refused
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sun.json");
        model.write(&path).unwrap();
        assert_eq!(SunModel::read(&path).unwrap(), model);
        let mut unpaired = model.clone();
        unpaired.temporal.truncate(3);
        unpaired.write(&path).unwrap();
        let e = SunModel::read(&path).unwrap_err().to_string();
        assert!(
            e.contains("sun.json") && e.contains("3 temporal features"),
            "{e}"
        );
        // a still camera: every frame scores as the static map
        let mut still = model.movie();
        for _ in 0..3 {
            let map = still.step(&window(10));
            assert_eq!(map, model.map(&window(10)));
        }
        // a camera that jumps four pixels a frame: rarer changes, more information
        let mut moving = model.movie();
        moving.step(&window(0));
        let (mut spatial, mut total) = (0.0, 0.0);
        for k in 1..6 {
            spatial += model.map(&window(4 * k)).mean();
            total += moving.step(&window(4 * k)).mean();
        }
        assert!(total > 1.2 * spatial, "{total} vs {spatial}");
    }
}
