//! `perceive saliency`: saliency maps, their evaluation on fixation datasets and the camera
//! policies of seed chapter 2.
//!
//! - `map IMAGE --model emi -o map.png`: one model's map of one image (grey PNG at the
//!   image's size; `--heat` for a colour map).
//! - `eval --dataset DIR --model emi,itti,sun,spectral -o DIR`: per-image scores of every
//!   model, their means and paired t-tests against EMI (`report.md`, `results.json`,
//!   `per_image.csv`, `scores.svg`, `example.png` after Figure 2.2).
//! - `fit-sun --images DIR -o sun.json`: SUN's natural-image statistics.
//! - `movie --images DIR -o DIR`: Figures 2.3(b) and 2.4 (mean salience of movies against
//!   camera speed and for the Fixed, Moving and Saccade-like policies).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use plotters::prelude::*;

use perceive::saliency::dataset::{list_images, read_images_within, FixationDataset};
use perceive::saliency::evaluate::{
    evaluate, prepare, EvalSettings, Evaluation, MAP_METRICS, POINT_METRICS,
};
use perceive::saliency::itti::{Itti, IttiSettings};
use perceive::saliency::metrics::MetricOptions;
use perceive::saliency::models::{ModelKind, Models};
use perceive::saliency::sun::SunModel;
use perceive::saliency::{EmiSettings, RgbImage, StaticEmi};

/// Arguments of `perceive saliency`.
#[derive(Debug, Args)]
pub struct SaliencyArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: SaliencyCommand,
}

/// The `saliency` subcommands.
#[derive(Debug, Subcommand)]
pub enum SaliencyCommand {
    /// One model's saliency map of one image.
    Map(MapArgs),
    /// Score models on a fixation dataset.
    Eval(EvalArgs),
    /// Fit SUN's natural-image statistics on a folder of images.
    FitSun(FitSunArgs),
    /// Figures 2.3(b) and 2.4: salience of movies by camera speed and camera policy.
    Movie(super::saliency_movie::MovieArgs),
}

/// Model options shared by `map` and `eval`.
#[derive(Debug, Args)]
pub struct ModelArgs {
    /// EMI settings (TOML, the fields of `EmiSettings`); defaults otherwise.
    #[arg(long)]
    pub emi: Option<PathBuf>,
    /// SUN statistics (JSON written by `perceive saliency fit-sun`).
    #[arg(long)]
    pub sun: Option<PathBuf>,
    /// Longest side the image is scaled to before the model runs (0: as it is).
    #[arg(long, default_value_t = 256)]
    pub max_side: usize,
    /// Centre-bias σ as a share of each side.
    #[arg(long, default_value_t = 0.25)]
    pub center_sigma: f64,
}

/// Arguments of `perceive saliency map`.
#[derive(Debug, Args)]
pub struct MapArgs {
    /// The image (JPEG or PNG).
    pub image: PathBuf,
    /// The model: emi, itti, sun, spectral or center.
    #[arg(long, default_value = "emi")]
    pub model: ModelKind,
    /// Write a colour heat map instead of grey.
    #[arg(long)]
    pub heat: bool,
    /// Output PNG.
    #[arg(short, long)]
    pub out: PathBuf,
    /// Model options.
    #[command(flatten)]
    pub models: ModelArgs,
}

/// Arguments of `perceive saliency eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The dataset directory (stimuli/ with fixation_maps/ and/or fixations.csv).
    #[arg(long)]
    pub dataset: PathBuf,
    /// Models, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "emi,itti,sun,spectral,center"
    )]
    pub model: Vec<ModelKind>,
    /// The first pixel of the fixation CSV's coordinates (overrides dataset.toml).
    #[arg(long)]
    pub origin: Option<f64>,
    /// Metric conventions: mit or pysaliency.
    #[arg(long, default_value = "mit")]
    pub metrics: String,
    /// Seed of the metrics' random draws.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output directory.
    #[arg(short, long)]
    pub out: PathBuf,
    /// Model options.
    #[command(flatten)]
    pub models: ModelArgs,
}

/// Arguments of `perceive saliency fit-sun`.
#[derive(Debug, Args)]
pub struct FitSunArgs {
    /// Folder of training images (JPEG or PNG).
    #[arg(long)]
    pub images: PathBuf,
    /// Longest side the images are scaled to (keep it the same as `--max-side` elsewhere).
    #[arg(long, default_value_t = 256)]
    pub max_side: usize,
    /// Output JSON.
    #[arg(short, long)]
    pub out: PathBuf,
}

/// Runs `perceive saliency`.
pub fn run(args: SaliencyArgs) -> Result<()> {
    match args.command {
        SaliencyCommand::Map(a) => map(a),
        SaliencyCommand::Eval(a) => eval(a),
        SaliencyCommand::FitSun(a) => fit_sun(a),
        SaliencyCommand::Movie(a) => super::saliency_movie::run(a),
    }
}

/// Reads EMI settings from TOML.
pub fn read_emi_settings(path: Option<&Path>) -> Result<EmiSettings> {
    let Some(path) = path else {
        return Ok(EmiSettings::default());
    };
    let text =
        perceive::io::read_text(path).with_context(|| format!("reading {}", path.display()))?;
    let settings: EmiSettings =
        toml::from_str(&text).with_context(|| format!("{}: EMI settings", path.display()))?;
    settings
        .validate()
        .with_context(|| format!("{}", path.display()))?;
    Ok(settings)
}

fn build_models(args: &ModelArgs, wanted: &[ModelKind]) -> Result<Models> {
    let emi = StaticEmi::new(read_emi_settings(args.emi.as_deref())?)?;
    let sun = match &args.sun {
        Some(path) => Some(SunModel::read(path)?),
        None if wanted.contains(&ModelKind::Sun) => bail!(
            "the sun model needs --sun FILE (statistics from `perceive saliency fit-sun --images DIR -o FILE`)"
        ),
        None => None,
    };
    if !(args.center_sigma.is_finite() && args.center_sigma > 0.0) {
        bail!("--center-sigma must be positive, got {}", args.center_sigma);
    }
    Ok(Models {
        emi,
        itti: Itti::new(IttiSettings::default()),
        sun,
        center_sigma: args.center_sigma,
    })
}

fn map(args: MapArgs) -> Result<()> {
    let models = build_models(&args.models, &[args.model])?;
    let image = RgbImage::read(&args.image)?;
    let small = if args.models.max_side > 0 {
        image.fit_within(args.models.max_side)
    } else {
        image.clone()
    };
    let m = models
        .map(args.model, &small)
        .with_context(|| format!("{}", args.image.display()))?;
    let m = m.resized(image.width, image.height);
    if args.heat {
        m.heat_map().write_png(&args.out)?;
    } else {
        m.write_png(&args.out)?;
    }
    eprintln!("wrote {}", args.out.display());
    Ok(())
}

fn fit_sun(args: FitSunArgs) -> Result<()> {
    let paths = list_images(&args.images)?;
    let images = read_images_within(&paths, args.max_side)?;
    let model = SunModel::fit(&images, args.max_side, 4)?;
    model.write(&args.out)?;
    eprintln!(
        "fitted SUN on {} images ({} features) → {}",
        images.len(),
        model.spatial.len(),
        args.out.display()
    );
    Ok(())
}

fn eval(args: EvalArgs) -> Result<()> {
    let models = build_models(&args.models, &args.model)?;
    let dataset = FixationDataset::load(&args.dataset, args.origin)?;
    let mut metrics = match args.metrics.as_str() {
        "mit" => MetricOptions::mit(),
        "pysaliency" => MetricOptions::pysaliency(),
        other => bail!("--metrics {other:?}: mit or pysaliency"),
    };
    metrics.seed = args.seed;
    let settings = EvalSettings {
        models: args.model.clone(),
        reference: ModelKind::Emi,
        max_side: args.models.max_side,
        metrics,
    };
    let bar = ProgressBar::new(dataset.items.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("scoring [{bar:40}] {pos}/{len} images ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let result = evaluate(&dataset, &models, &settings, &|| bar.inc(1))?;
    bar.finish_and_clear();
    write_eval_report(&args, &dataset, &models, &result)?;
    print_summary(&result);
    eprintln!("wrote {}", args.out.join("report.md").display());
    Ok(())
}

fn print_summary(result: &Evaluation) {
    for m in &result.models {
        let line: Vec<String> = POINT_METRICS
            .iter()
            .chain(&MAP_METRICS)
            .filter_map(|k| m.summary.get(*k).map(|(mean, _)| format!("{k} {mean:.3}")))
            .collect();
        println!("{:<9} {}", m.model.name(), line.join("  "));
    }
}

fn write_eval_report(
    args: &EvalArgs,
    dataset: &FixationDataset,
    models: &Models,
    result: &Evaluation,
) -> Result<()> {
    let out = &args.out;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let json = serde_json::to_vec_pretty(result)?;
    perceive::io::write_atomic(&out.join("results.json"), &json)?;
    let metrics = reported_metrics(result);
    perceive::io::write_atomic(
        &out.join("per_image.csv"),
        per_image_csv(result, &metrics).as_bytes(),
    )?;
    let md = eval_report(args, dataset, result, &metrics);
    perceive::io::write_atomic(&out.join("report.md"), md.as_bytes())?;
    plot_scores(&out.join("scores.svg"), result)?;
    write_example(&out.join("example.png"), dataset, models, result)?;
    Ok(())
}

/// The metrics some model was scored on, in the order of the tables.
fn reported_metrics(result: &Evaluation) -> Vec<&'static str> {
    POINT_METRICS
        .iter()
        .chain(&MAP_METRICS)
        .copied()
        .filter(|k| result.models.iter().any(|m| m.summary.contains_key(*k)))
        .collect()
}

/// `per_image.csv`: a row per model and image.
fn per_image_csv(result: &Evaluation, metrics: &[&str]) -> String {
    let mut csv = format!("model,image,{}\n", metrics.join(","));
    for m in &result.models {
        for s in &m.per_image {
            let values: Vec<String> = metrics
                .iter()
                .map(|k| s.scores.get(*k).map_or(String::new(), |v| format!("{v}")))
                .collect();
            csv.push_str(&format!("{},{},{}\n", m.model, s.image, values.join(",")));
        }
    }
    csv
}

/// `report.md` of `saliency eval`: the settings, the means, the paired tests, each image.
fn eval_report(
    args: &EvalArgs,
    dataset: &FixationDataset,
    result: &Evaluation,
    metrics: &[&str],
) -> String {
    let mut md = String::new();
    md.push_str(&format!(
        "# Saliency models on {}\n\n{} stimuli, maps at a longest side of {} px, metrics after the {} code \
         (duplicates {:?}, AUC-Judd negatives {:?}, fixation blur {:?}); seed {}.\n",
        dataset.root.display(),
        result.images,
        result.settings.max_side,
        args.metrics,
        result.settings.metrics.duplicates,
        result.settings.metrics.negatives,
        result.settings.metrics.blur,
        result.settings.metrics.seed,
    ));
    if result.dropped_fixations > 0 {
        md.push_str(&format!(
            "{} fixation points outside their image were dropped.\n",
            result.dropped_fixations
        ));
    }
    md.push_str("\n## Mean (sd) over images\n\n");
    md.push_str(&table_header("model", metrics));
    for m in &result.models {
        md.push_str(&format!("| {} |", m.model));
        for k in metrics {
            match m.summary.get(*k) {
                Some((mean, sd)) => md.push_str(&format!(" {mean:.3} ({sd:.3}) |")),
                None => md.push_str(" — |"),
            }
        }
        md.push('\n');
    }
    md.push_str(
        "\n2afc: the seed's two-alternative forced choice (share right; the seed reports SUN 77.3 %, \
         Itti 81.17 %, EMI 81.77 % on 429 NUSEF images). kl: lower is better.\n",
    );
    if !result.tests.is_empty() {
        md.push_str("\n## Paired t-tests over images (reference − other)\n\n| metric | reference | other | mean difference | t | df | p |\n|---|---|---|---|---|---|---|\n");
        for t in &result.tests {
            md.push_str(&format!(
                "| {} | {} | {} | {:+.4} | {:.2} | {} | {:.2e} |\n",
                t.metric, t.reference, t.other, t.mean_difference, t.t, t.df, t.p
            ));
        }
    }
    md.push_str("\n![scores](scores.svg)\n\n![example](example.png)\n\nThe example is the first stimulus: the image, the top 20 % of EMI, then each model's map and the human fixation map (Figure 2.2's layout).\n");
    md.push_str(&per_image_tables(result, metrics));
    md
}

/// Per model, the score of every image.
fn per_image_tables(result: &Evaluation, metrics: &[&str]) -> String {
    let mut md = String::new();
    for m in &result.models {
        md.push_str(&format!("\n## {} per image\n\n", m.model));
        md.push_str(&table_header("image", metrics));
        for s in &m.per_image {
            md.push_str(&format!("| {} |", s.image));
            for k in metrics {
                match s.scores.get(*k) {
                    Some(v) => md.push_str(&format!(" {v:.3} |")),
                    None => md.push_str(" — |"),
                }
            }
            md.push('\n');
        }
    }
    md
}

/// `| first | m1 | m2 | … |` and its rule.
fn table_header(first: &str, metrics: &[&str]) -> String {
    let mut h = format!("| {first} |");
    for k in metrics {
        h.push_str(&format!(" {k} |"));
    }
    h.push_str("\n|---|");
    h.push_str(&"---|".repeat(metrics.len()));
    h.push('\n');
    h
}

fn plot_scores(path: &Path, result: &Evaluation) -> Result<()> {
    let metrics: Vec<&str> = ["2afc", "auc_judd", "auc_borji", "sauc", "cc", "sim"]
        .into_iter()
        .filter(|k| result.models.iter().any(|m| m.summary.contains_key(*k)))
        .collect();
    perceive::report::write_svg(path, (900, 420), |root| {
        let n_models = result.models.len().max(1) as f64;
        let mut chart = ChartBuilder::on(root)
            .caption("mean score ± sd over images", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(-0.5f64..metrics.len() as f64 - 0.5, 0.0f64..1.05)?;
        let labels = metrics.clone();
        chart
            .configure_mesh()
            .x_labels(metrics.len().max(1))
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    labels
                        .get(i as usize)
                        .map_or(String::new(), |s| s.to_string())
                } else {
                    String::new()
                }
            })
            .disable_x_mesh()
            .draw()?;
        for (j, m) in result.models.iter().enumerate() {
            let colour = Palette99::pick(j).to_rgba();
            let offset = (j as f64 - (n_models - 1.0) / 2.0) * 0.7 / n_models;
            let points: Vec<(f64, f64, f64)> = metrics
                .iter()
                .enumerate()
                .filter_map(|(i, k)| {
                    m.summary
                        .get(*k)
                        .map(|&(mean, sd)| (i as f64 + offset, mean, sd))
                })
                .collect();
            let width = 0.6 / n_models;
            chart
                .draw_series(points.iter().map(|&(x, mean, _)| {
                    Rectangle::new(
                        [(x - width / 2.0, 0.0), (x + width / 2.0, mean)],
                        colour.filled(),
                    )
                }))?
                .label(m.model.name())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 10, y + 5)], colour.filled())
                });
            for &(x, mean, sd) in &points {
                chart.draw_series(LineSeries::new(
                    [(x, (mean - sd).max(0.0)), (x, (mean + sd).min(1.05))],
                    BLACK.stroke_width(1),
                ))?;
            }
        }
        perceive::report::draw_legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
        Ok(())
    })
}

/// Stimulus | EMI's top 20 % | each model's heat map | fixation map, side by side.
fn write_example(
    path: &Path,
    dataset: &FixationDataset,
    models: &Models,
    result: &Evaluation,
) -> Result<()> {
    let Some(item) = dataset.items.first() else {
        return Ok(());
    };
    let prepared = prepare(item, result.settings.max_side, &result.settings.metrics)?;
    let img = &prepared.image;
    let mut tiles = vec![img.clone()];
    if let Ok(emi) = models.map(ModelKind::Emi, img) {
        let mut sorted = emi.data.clone();
        sorted.sort_by(|a, b| b.total_cmp(a));
        let cut = sorted[(sorted.len() / 5).min(sorted.len() - 1)];
        let mut top = img.clone();
        for (px, v) in top.data.chunks_exact_mut(3).zip(&emi.data) {
            if *v < cut {
                px.iter_mut().for_each(|c| *c /= 4);
            }
        }
        tiles.push(top);
    }
    for m in &result.models {
        tiles.push(models.map(m.model, img)?.heat_map());
    }
    tiles.push(prepared.fixation_map.heat_map());
    let gap = 4;
    let width = tiles.iter().map(|t| t.width).sum::<usize>() + gap * (tiles.len() - 1);
    let height = img.height;
    let mut data = vec![255u8; 3 * width * height];
    let mut x0 = 0;
    for t in &tiles {
        for y in 0..t.height.min(height) {
            let src = &t.data[3 * y * t.width..3 * (y + 1) * t.width];
            let at = 3 * (y * width + x0);
            data[at..at + src.len()].copy_from_slice(src);
        }
        x0 += t.width + gap;
    }
    RgbImage::new(width, height, data)?.write_png(path)?;
    Ok(())
}
