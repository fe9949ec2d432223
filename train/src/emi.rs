//! The differentiable EMI layer (seed 2.2, equations 2.5-2.21) and its fit to human fixations.
//!
//! [`EmiLayer`] computes the same map as `perceive::saliency::StaticEmi` with Sobel derivatives
//! and Gaussian pooling, as burn tensor operations, so gradients flow to the image and to the
//! model's parameters: `η_w`, `η_θ`, the pooling scale σ and the channel weights of (2.12),
//! each kept positive through its logarithm. Borders are reflected (reflect-101), as in the core.
//!
//! [`fit`] fits those parameters to a fixation dataset by gradient descent (Adam) on a
//! differentiable surrogate: the fixations' log-likelihood under the density
//! `p(x) = softmax_x(β · I(x))` (β is fitted too), or their normalised scanpath saliency, and
//! scores the map before and after with the core's metrics.

use std::path::{Path, PathBuf};

use crate::error::{Context, Result};
use burn::module::{Module, Param, ParamId};
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::activation::log_softmax;
use burn::tensor::module::conv2d;
use burn::tensor::ops::{ConvOptions, PadMode};
use burn::tensor::{Device, Tensor, TensorData};
use indicatif::{ProgressBar, ProgressStyle};
use perceive::saliency::dataset::FixationDataset;
use perceive::saliency::evaluate::{evaluate, prepare, EvalSettings, Evaluation};
use perceive::saliency::itti::{Itti, IttiSettings};
use perceive::saliency::metrics::MetricOptions;
use perceive::saliency::models::{ModelKind, Models};
use perceive::saliency::{ColorSpace, Derivative, EmiSettings, Pooling, RgbImage, StaticEmi};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

/// The surrogate the fit maximises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// Mean log-likelihood of the fixations under `softmax(β · I)`.
    LogLikelihood,
    /// Normalised scanpath saliency (mean z-scored map at the fixations).
    Nss,
}

/// A fit's configuration (`train/configs/emi.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EmiFitConfig {
    /// Initial `η_w`.
    pub eta_w: f32,
    /// Initial `η_θ`.
    pub eta_theta: f32,
    /// Initial pooling σ (pixels).
    pub sigma: f32,
    /// Largest pooling radius (pixels): the kernel's support; σ is kept below a third of it.
    pub max_pool_radius: usize,
    /// Initial β of the fixation density.
    pub beta: f32,
    /// The surrogate.
    pub objective: Objective,
    /// Longest side the images are scaled to.
    pub max_side: usize,
    /// Passes over the images.
    pub epochs: usize,
    /// Adam's learning rate (on the log-parameters).
    pub learning_rate: f64,
    /// Seed of the image order and the metrics' draws.
    pub seed: u64,
}

impl Default for EmiFitConfig {
    fn default() -> Self {
        Self {
            eta_w: 100.0,
            eta_theta: 1.0,
            sigma: 1.0,
            max_pool_radius: 12,
            beta: 1.0,
            objective: Objective::LogLikelihood,
            max_side: 128,
            epochs: 20,
            learning_rate: 0.05,
            seed: 0,
        }
    }
}

impl EmiFitConfig {
    /// Reads and checks a configuration; errors name the file and the field.
    pub fn load(path: &Path) -> Result<Self> {
        let text =
            perceive::io::read_text(path).with_context(|| format!("reading {}", path.display()))?;
        let c: Self =
            toml::from_str(&text).with_context(|| format!("{}: EMI fit config", path.display()))?;
        c.validate().with_context(|| path.display().to_string())?;
        Ok(c)
    }

    /// Checks the values.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("eta_w", self.eta_w),
            ("eta_theta", self.eta_theta),
            ("sigma", self.sigma),
            ("beta", self.beta),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(crate::error::TrainError::Invalid(format!(
                    "{name} must be positive, got {v}"
                )));
            }
        }
        if self.max_pool_radius < 1 || self.max_pool_radius > 64 {
            return Err(crate::error::TrainError::Invalid(format!(
                "max_pool_radius must be in 1..=64, got {}",
                self.max_pool_radius
            )));
        }
        if 3.0 * self.sigma > self.max_pool_radius as f32 {
            return Err(crate::error::TrainError::Invalid(format!(
                "sigma {} needs max_pool_radius of at least {}",
                self.sigma,
                (3.0 * self.sigma).ceil()
            )));
        }
        if self.max_side < 16 {
            return Err(crate::error::TrainError::Invalid(format!(
                "max_side must be at least 16, got {}",
                self.max_side
            )));
        }
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return Err(crate::error::TrainError::Invalid(format!(
                "learning_rate must be positive, got {}",
                self.learning_rate
            )));
        }
        Ok(())
    }
}

/// The EMI map as a burn module.
#[derive(Module, Debug)]
pub struct EmiLayer {
    /// `ln η_w`, `[1]`.
    pub log_eta_w: Param<Tensor<1>>,
    /// `ln η_θ`, `[1]`.
    pub log_eta_theta: Param<Tensor<1>>,
    /// `ln σ` of the pooling, `[1]`.
    pub log_sigma: Param<Tensor<1>>,
    /// `ln w_i` of the channel weights, `[C]`.
    pub log_channel_weights: Param<Tensor<1>>,
    /// `ln β` of the fixation density, `[1]`.
    pub log_beta: Param<Tensor<1>>,
    /// Pooling support radius (not trained).
    pub radius: usize,
}

fn param(values: Vec<f32>, id: u64, device: &Device) -> Param<Tensor<1>> {
    let n = values.len();
    let t = Tensor::<1>::from_data(TensorData::new(values, [n]), device);
    let t = if device.is_autodiff() {
        t.require_grad()
    } else {
        t
    };
    Param::initialized(ParamId::from(id), t)
}

fn scalar(t: &Param<Tensor<1>>) -> f32 {
    t.val()
        .into_data()
        .as_slice::<f32>()
        .ok()
        .and_then(|s| s.first().copied())
        .unwrap_or(f32::NAN)
}

impl EmiLayer {
    /// A layer with `channels` channels and the given starting values.
    pub fn new(config: &EmiFitConfig, channels: usize, device: &Device) -> Self {
        Self {
            log_eta_w: param(vec![config.eta_w.ln()], 1, device),
            log_eta_theta: param(vec![config.eta_theta.ln()], 2, device),
            log_sigma: param(vec![config.sigma.ln()], 3, device),
            log_channel_weights: param(vec![0.0; channels], 4, device),
            log_beta: param(vec![config.beta.ln()], 5, device),
            radius: config.max_pool_radius,
        }
    }

    /// The information map `I(x)` (2.21) of `image` (`[B, C, H, W]`, values in [0, 1]):
    /// `[B, 1, H, W]`.
    pub fn forward(&self, image: Tensor<4>) -> Tensor<4> {
        let device = image.device();
        let [_, c, _, _] = image.dims();
        // Sobel derivatives, one depthwise convolution per direction
        let sobel_x = [-1.0f32, 0.0, 1.0, -2.0, 0.0, 2.0, -1.0, 0.0, 1.0];
        let sobel_y = [-1.0f32, -2.0, -1.0, 0.0, 0.0, 0.0, 1.0, 2.0, 1.0];
        let kernel = |k: [f32; 9]| {
            let v: Vec<f32> = (0..c).flat_map(|_| k).collect();
            Tensor::<4>::from_data(TensorData::new(v, [c, 1, 3, 3]), &device)
        };
        let padded = image.pad([(1, 1), (1, 1)], PadMode::Reflect);
        let depthwise = ConvOptions::new([1, 1], [0, 0], [1, 1], c);
        let jx = conv2d(padded.clone(), kernel(sobel_x), None, depthwise.clone());
        let jy = conv2d(padded, kernel(sobel_y), None, depthwise);
        // J'J summed over channels with weights (2.12)
        let w = self.log_channel_weights.val().exp().reshape([1, c, 1, 1]);
        let xx = (jx.clone() * jx.clone() * w.clone()).sum_dim(1);
        let xy = (jx.clone() * jy.clone() * w.clone()).sum_dim(1);
        let yy = (jy.clone() * jy * w).sum_dim(1);
        let (xx, xy, yy) = (self.pool(xx), self.pool(xy), self.pool(yy));
        // I = ½ ln |η_θ I + η_w J'J| − ln η_θ
        let eta_w = self.log_eta_w.val().exp().reshape([1, 1, 1, 1]);
        let eta_theta = self.log_eta_theta.val().exp().reshape([1, 1, 1, 1]);
        let p = xx * eta_w.clone() + eta_theta.clone();
        let q = yy * eta_w.clone() + eta_theta;
        let s = xy * eta_w;
        let det = p * q - s.clone() * s;
        det.log().mul_scalar(0.5) - self.log_eta_theta.val().reshape([1, 1, 1, 1])
    }

    /// Gaussian pooling of a `[B, 1, H, W]` map: separable, reflect-101 borders, the kernel
    /// built from σ inside the graph so σ gets a gradient.
    fn pool(&self, x: Tensor<4>) -> Tensor<4> {
        let device = x.device();
        let r = self.radius;
        let k = 2 * r + 1;
        let offsets: Vec<f32> = (0..k).map(|i| i as f32 - r as f32).collect();
        let sq = Tensor::<1>::from_data(TensorData::new(offsets, [k]), &device).powf_scalar(2.0);
        let sigma = self.log_sigma.val().exp();
        let two_var = (sigma.clone() * sigma).mul_scalar(2.0);
        let g = (sq.neg() / two_var).exp();
        let g = g.clone() / g.sum();
        let vertical = g.clone().reshape([1, 1, k, 1]);
        let horizontal = g.reshape([1, 1, 1, k]);
        let options = ConvOptions::new([1, 1], [0, 0], [1, 1], 1);
        let x = conv2d(
            x.pad([(r, r), (0, 0)], PadMode::Reflect),
            vertical,
            None,
            options.clone(),
        );
        conv2d(
            x.pad([(0, 0), (r, r)], PadMode::Reflect),
            horizontal,
            None,
            options,
        )
    }

    /// The surrogate loss (to minimise) of one image's map `[1, 1, H, W]` against its
    /// fixations as a `[1, H·W]` weight row (fixation counts over their total).
    pub fn loss(
        &self,
        map: Tensor<4>,
        fixation_weights: Tensor<2>,
        objective: Objective,
    ) -> Tensor<1> {
        let [_, _, h, w] = map.dims();
        let flat = map.reshape([1, h * w]);
        match objective {
            Objective::LogLikelihood => {
                let beta = self.log_beta.val().exp().reshape([1, 1]);
                let logp = log_softmax(flat * beta, 1);
                (logp * fixation_weights).sum().neg()
            }
            Objective::Nss => {
                let mean = flat.clone().mean_dim(1);
                let centred = flat - mean;
                let sd = centred
                    .clone()
                    .powf_scalar(2.0)
                    .mean_dim(1)
                    .sqrt()
                    .add_scalar(1e-6);
                ((centred / sd) * fixation_weights).sum().neg()
            }
        }
    }

    /// The fitted parameters as the core's settings (Sobel, Gaussian pooling, RGB).
    pub fn settings(&self) -> EmiSettings {
        let weights = self
            .log_channel_weights
            .val()
            .exp()
            .into_data()
            .as_slice::<f32>()
            .map(|s| s.to_vec())
            .unwrap_or_default();
        EmiSettings {
            derivative: Derivative::Sobel,
            pooling: Pooling::Gaussian {
                sigma: scalar(&self.log_sigma).exp(),
            },
            eta_theta: scalar(&self.log_eta_theta).exp(),
            eta_w: scalar(&self.log_eta_w).exp(),
            color_space: ColorSpace::Rgb,
            channel_weights: weights,
        }
    }

    /// β of the fixation density.
    pub fn beta(&self) -> f32 {
        scalar(&self.log_beta).exp()
    }
}

/// An image as a `[1, 3, H, W]` tensor in [0, 1].
pub fn image_tensor(image: &RgbImage, device: &Device) -> Tensor<4> {
    let (w, h) = (image.width, image.height);
    let mut v = vec![0.0f32; 3 * w * h];
    for (i, px) in image.data.chunks_exact(3).enumerate() {
        for c in 0..3 {
            v[c * w * h + i] = px[c] as f32 / 255.0;
        }
    }
    Tensor::<4>::from_data(TensorData::new(v, [1, 3, h, w]), device)
}

/// One image of the fit.
struct Sample {
    image: Tensor<4>,
    fixations: Tensor<2>,
}

/// Metric → (before, after) means over images.
pub type BeforeAfter = Vec<(String, f64, f64)>;

/// What a fit reports.
#[derive(Debug, Serialize)]
pub struct EmiFitReport {
    /// The configuration.
    pub config: EmiFitConfig,
    /// The dataset.
    pub dataset: PathBuf,
    /// Images with fixation points that were fitted.
    pub images: usize,
    /// Mean loss per epoch.
    pub loss: Vec<f64>,
    /// Settings before.
    pub before: EmiSettings,
    /// Settings after.
    pub after: EmiSettings,
    /// β after.
    pub beta: f32,
    /// Metric → (before, after) means over images.
    pub metrics: BeforeAfter,
    /// Held-out dataset scores, metric → (before, after), when one was given.
    pub held_out: Option<(PathBuf, BeforeAfter)>,
}

fn models_for(settings: &EmiSettings) -> Result<Models> {
    Ok(Models {
        emi: StaticEmi::new(settings.clone())?,
        itti: Itti::new(IttiSettings::default()),
        sun: None,
        center_sigma: 0.25,
    })
}

fn score(
    dataset: &FixationDataset,
    settings: &EmiSettings,
    config: &EmiFitConfig,
) -> Result<Evaluation> {
    let eval = EvalSettings {
        models: vec![ModelKind::Emi],
        reference: ModelKind::Emi,
        max_side: config.max_side,
        metrics: MetricOptions {
            seed: config.seed,
            ..MetricOptions::mit()
        },
    };
    Ok(evaluate(dataset, &models_for(settings)?, &eval, &|| ())?)
}

fn compare(before: &Evaluation, after: &Evaluation) -> BeforeAfter {
    let (b, a) = (&before.models[0].summary, &after.models[0].summary);
    b.iter()
        .filter_map(|(k, (vb, _))| a.get(k).map(|(va, _)| (k.clone(), *vb, *va)))
        .collect()
}

/// Fits EMI's parameters on `dataset` (its stimuli with fixation points) and writes
/// `report.md`, `emi.toml` (the fitted `EmiSettings`, for `perceive saliency --emi`),
/// `metrics.json` and `loss.svg` into `out`.
pub fn fit(
    dataset_dir: &Path,
    held_out: Option<&Path>,
    config: &EmiFitConfig,
    out: &Path,
) -> Result<EmiFitReport> {
    config.validate()?;
    let dataset = FixationDataset::load(dataset_dir, None)?;
    let device = Device::flex().autodiff();
    let mut samples = Vec::new();
    for item in dataset.items.iter().filter(|i| !i.fixations.is_empty()) {
        let p = prepare(item, config.max_side, &MetricOptions::mit())?;
        let (w, h) = (p.image.width, p.image.height);
        let mut weights = vec![0.0f32; w * h];
        for f in &p.fixations {
            let (x, y) = (f.x.round() as usize, f.y.round() as usize);
            weights[y.min(h - 1) * w + x.min(w - 1)] += 1.0 / p.fixations.len() as f32;
        }
        samples.push(Sample {
            image: image_tensor(&p.image, &device),
            fixations: Tensor::<2>::from_data(TensorData::new(weights, [1, w * h]), &device),
        });
    }
    if samples.is_empty() {
        return Err(crate::error::TrainError::Invalid(format!(
            "{}: no stimulus has fixation points (the fit needs fixations.csv)",
            dataset_dir.display()
        )));
    }
    let mut layer = EmiLayer::new(config, 3, &device);
    let before = layer.settings();
    let mut optim = AdamConfig::new().init();
    let bar = ProgressBar::new((config.epochs * samples.len()) as u64);
    bar.set_style(
        ProgressStyle::with_template("fitting EMI [{bar:40}] {pos}/{len} ETA {eta} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(config.seed);
    let mut order: Vec<usize> = (0..samples.len()).collect();
    let mut history = Vec::new();
    let max_log_sigma = (config.max_pool_radius as f32 / 3.0).ln();
    for _ in 0..config.epochs {
        order.shuffle(&mut rng);
        let mut sum = 0.0;
        for &i in &order {
            let s = &samples[i];
            let loss = layer.loss(
                layer.forward(s.image.clone()),
                s.fixations.clone(),
                config.objective,
            );
            let value = loss.clone().into_scalar::<f32>() as f64;
            if !value.is_finite() {
                return Err(crate::error::TrainError::Invalid(format!(
                    "the fit diverged (loss {value}); lower learning_rate"
                )));
            }
            sum += value;
            let grads = GradientsParams::from_grads(loss.backward(), &layer);
            layer = optim.step(config.learning_rate, layer, grads);
            // keep σ inside the kernel's support
            if scalar(&layer.log_sigma) > max_log_sigma {
                layer.log_sigma = param(vec![max_log_sigma], 3, &device);
            }
            bar.inc(1);
        }
        let mean = sum / samples.len() as f64;
        bar.set_message(format!("loss {mean:.4}"));
        history.push(mean);
    }
    bar.finish_and_clear();
    let after = layer.settings();
    let metrics = compare(
        &score(&dataset, &before, config)?,
        &score(&dataset, &after, config)?,
    );
    let held = match held_out {
        Some(dir) => {
            let d = FixationDataset::load(dir, None)?;
            Some((
                dir.to_path_buf(),
                compare(&score(&d, &before, config)?, &score(&d, &after, config)?),
            ))
        }
        None => None,
    };
    let report = EmiFitReport {
        config: config.clone(),
        dataset: dataset_dir.to_path_buf(),
        images: samples.len(),
        loss: history,
        before,
        after,
        beta: layer.beta(),
        metrics,
        held_out: held,
    };
    write_report(&report, out)?;
    Ok(report)
}

fn write_report(r: &EmiFitReport, out: &Path) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let toml_text = toml::to_string(&r.after)?;
    perceive::io::write_atomic(&out.join("emi.toml"), toml_text.as_bytes())?;
    perceive::io::write_atomic(&out.join("metrics.json"), &serde_json::to_vec_pretty(r)?)?;
    let mut md = format!(
        "# EMI fitted to fixations\n\n{} images of {} at a longest side of {} px, {} epochs of Adam \
         (learning rate {}) on the {:?} surrogate; seed {}.\n\n| parameter | before | after |\n|---|---|---|\n",
        r.images,
        r.dataset.display(),
        r.config.max_side,
        r.config.epochs,
        r.config.learning_rate,
        r.config.objective,
        r.config.seed
    );
    let pool = |s: &EmiSettings| match s.pooling {
        Pooling::Gaussian { sigma } => sigma,
        _ => f32::NAN,
    };
    md.push_str(&format!(
        "| η_w | {:.4} | {:.4} |\n",
        r.before.eta_w, r.after.eta_w
    ));
    md.push_str(&format!(
        "| η_θ | {:.4} | {:.4} |\n",
        r.before.eta_theta, r.after.eta_theta
    ));
    md.push_str(&format!(
        "| pooling σ (px) | {:.3} | {:.3} |\n",
        pool(&r.before),
        pool(&r.after)
    ));
    let w: Vec<String> = r
        .after
        .channel_weights
        .iter()
        .map(|v| format!("{v:.3}"))
        .collect();
    md.push_str(&format!(
        "| channel weights (R, G, B) | 1, 1, 1 | {} |\n",
        w.join(", ")
    ));
    md.push_str(&format!("| β | {:.3} | {:.3} |\n", r.config.beta, r.beta));
    md.push_str("\n## Scores (mean over images; the core's metrics, MIT conventions)\n\n| metric | before | after |\n|---|---|---|\n");
    for (k, b, a) in &r.metrics {
        md.push_str(&format!("| {k} | {b:.4} | {a:.4} |\n"));
    }
    if let Some((dir, rows)) = &r.held_out {
        md.push_str(&format!(
            "\n## Held out: {}\n\n| metric | before | after |\n|---|---|---|\n",
            dir.display()
        ));
        for (k, b, a) in rows {
            md.push_str(&format!("| {k} | {b:.4} | {a:.4} |\n"));
        }
    }
    md.push_str("\n![loss](loss.svg)\n\n`emi.toml` holds the fitted settings: `perceive saliency map IMAGE --emi emi.toml`.\n");
    perceive::io::write_atomic(&out.join("report.md"), md.as_bytes())?;
    crate::report::plot_series(
        &out.join("loss.svg"),
        "EMI fit: surrogate loss per epoch",
        "epoch",
        "loss",
        &r.loss,
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_image(w: usize, h: usize, seed: usize) -> RgbImage {
        let data = (0..3 * w * h)
            .map(|i| ((i * 7919 + seed * 104_729) % 251) as u8)
            .collect();
        RgbImage::new(w, h, data).unwrap()
    }

    fn values(t: Tensor<4>) -> Vec<f32> {
        t.into_data().as_slice::<f32>().unwrap().to_vec()
    }

    #[test]
    fn the_layer_computes_the_core_map() {
        // σ = 1 with a radius of 3 is the core's Gaussian pooling kernel exactly
        let config = EmiFitConfig {
            max_pool_radius: 3,
            ..EmiFitConfig::default()
        };
        let device = Device::flex();
        let layer = EmiLayer::new(&config, 3, &device);
        let img = test_image(23, 17, 1);
        let ours = values(layer.forward(image_tensor(&img, &device)));
        let core = StaticEmi::new(layer.settings()).unwrap().map(&img);
        let worst = ours
            .iter()
            .zip(&core.data)
            .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
            .fold(0.0f32, f32::max);
        assert!(worst < 1e-4, "largest relative difference {worst}");
    }

    fn loss_of(layer: &EmiLayer, image: Tensor<4>, fix: &Tensor<2>, objective: Objective) -> f64 {
        layer
            .loss(layer.forward(image), fix.clone(), objective)
            .into_scalar::<f32>() as f64
    }

    #[test]
    fn gradients_match_finite_differences() {
        let (w, h) = (12, 10);
        let img = test_image(w, h, 2);
        let mut weights = vec![0.0f32; w * h];
        for &(x, y) in &[(3usize, 4usize), (8, 2), (6, 7)] {
            weights[y * w + x] = 1.0 / 3.0;
        }
        let config = EmiFitConfig {
            max_pool_radius: 3,
            eta_w: 30.0,
            ..EmiFitConfig::default()
        };
        for objective in [Objective::LogLikelihood, Objective::Nss] {
            let ad = Device::flex().autodiff();
            let layer = EmiLayer::new(&config, 3, &ad);
            let image = image_tensor(&img, &ad).require_grad();
            let fix = Tensor::<2>::from_data(TensorData::new(weights.clone(), [1, w * h]), &ad);
            let loss = layer.loss(layer.forward(image.clone()), fix, objective);
            let grads = loss.backward();
            let g_image: Vec<f32> = image
                .grad(&grads)
                .unwrap()
                .into_data()
                .as_slice::<f32>()
                .unwrap()
                .to_vec();
            let params = GradientsParams::from_grads(grads, &layer);
            // a parameter outside the graph (β under NSS) has no gradient: zero
            let g_param = |p: &Param<Tensor<1>>| -> Vec<f32> {
                params
                    .get::<1>(p.id)
                    .map(|g| g.into_data().as_slice::<f32>().unwrap().to_vec())
                    .unwrap_or_else(|| vec![0.0; 3])
            };
            let analytic = [
                g_param(&layer.log_eta_w)[0],
                g_param(&layer.log_eta_theta)[0],
                g_param(&layer.log_sigma)[0],
                g_param(&layer.log_channel_weights)[2],
                g_param(&layer.log_beta)[0],
            ];
            // finite differences on the plain device
            let dev = Device::flex();
            let fix = Tensor::<2>::from_data(TensorData::new(weights.clone(), [1, w * h]), &dev);
            let base = image_tensor(&img, &dev);
            let h_step = 1e-2f32;
            for (k, &a) in analytic.iter().enumerate() {
                let nudged = |delta: f32| {
                    let mut l = EmiLayer::new(&config, 3, &dev);
                    let bump = |p: &Param<Tensor<1>>, at: usize| {
                        let mut v = p.val().into_data().as_slice::<f32>().unwrap().to_vec();
                        v[at] += delta;
                        param(v, 9, &dev)
                    };
                    match k {
                        0 => l.log_eta_w = bump(&l.log_eta_w, 0),
                        1 => l.log_eta_theta = bump(&l.log_eta_theta, 0),
                        2 => l.log_sigma = bump(&l.log_sigma, 0),
                        3 => l.log_channel_weights = bump(&l.log_channel_weights, 2),
                        _ => l.log_beta = bump(&l.log_beta, 0),
                    }
                    loss_of(&l, base.clone(), &fix, objective)
                };
                let numeric = (nudged(h_step) - nudged(-h_step)) / (2.0 * h_step as f64);
                let err = (a as f64 - numeric).abs();
                assert!(
                    err < 0.02 * numeric.abs().max(0.05),
                    "{objective:?} parameter {k}: autodiff {a}, finite difference {numeric}"
                );
            }
            // a few pixels of the image
            let plain = EmiLayer::new(&config, 3, &dev);
            let base_values = values(base.clone());
            for &i in &[5usize, 3 * w * h / 2 + 17, 3 * w * h - 9] {
                let at = |delta: f32| {
                    let mut v = base_values.clone();
                    v[i] += delta;
                    let t = Tensor::<4>::from_data(TensorData::new(v, [1, 3, h, w]), &dev);
                    loss_of(&plain, t, &fix, objective)
                };
                let step = 1e-2f32;
                let numeric = (at(step) - at(-step)) / (2.0 * step as f64);
                let err = (g_image[i] as f64 - numeric).abs();
                assert!(
                    err < 0.03 * numeric.abs().max(0.05),
                    "{objective:?} pixel {i}: autodiff {}, finite difference {numeric}",
                    g_image[i]
                );
            }
        }
    }

    #[test]
    fn bad_configs_name_the_field() {
        let e = EmiFitConfig {
            eta_w: -1.0,
            ..EmiFitConfig::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("eta_w"), "{e}");
        let e = EmiFitConfig {
            sigma: 5.0,
            max_pool_radius: 6,
            ..EmiFitConfig::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("max_pool_radius"), "{e}");
    }
}
