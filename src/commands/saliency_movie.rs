//! `perceive saliency movie`: Figures 2.3(b) and 2.4 of the seed. Movies slide a field of
//! view over background images; a camera with time constant τ (2.26) blurs them; Itti (with
//! flicker), SUN (with temporal features) and EMI (dynamic, 2.22-2.25, and static per frame)
//! rate each movie by its mean salience.
//!
//! - Figure 2.3(b): the standard path at speeds α ∈ {1, 4/3, 2, 4, 10, 20} for τ ∈ {1, 2}.
//! - Figure 2.4: policies Fixed, Moving and Saccade-like with a sharp camera (τ → 0) and a
//!   blurring one.
//!
//! Writes `report.md` (tables and whether each model rises or falls with speed, and which
//! policy it prefers), `results.json`, `fig_2_3b.svg` and `fig_2_4.svg`.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use clap::Args;
use plotters::prelude::*;

use perceive::experiment::saliency_movie::{
    rate_movies, MovieResults, MovieRun, PolicyPoint, SpeedPoint, SweepPoint,
};
use perceive::saliency::dataset::{list_images, read_images_within};
use perceive::saliency::itti::ItttNormalization;
use perceive::saliency::movie::{MovieConfig, MovieRating, MovingPath, Policy};
use perceive::saliency::sun::SunModel;

/// Arguments of `perceive saliency movie`.
#[derive(Debug, Args)]
pub struct MovieArgs {
    /// Folder of background images (JPEG or PNG); the first `--count` in name order are used.
    #[arg(long)]
    pub images: PathBuf,
    /// Backgrounds to use (the seed uses 20).
    #[arg(long, default_value_t = 20)]
    pub count: usize,
    /// Longest side the backgrounds are scaled to.
    #[arg(long, default_value_t = 320)]
    pub max_side: usize,
    /// SUN's spatial statistics (JSON from `perceive saliency fit-sun`); the temporal ones are
    /// fitted on the standard-speed movies of these backgrounds.
    #[arg(long)]
    pub sun: PathBuf,
    /// Speeds α of Figure 2.3(b), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,1.3333,2,4,10,20")]
    pub alpha: Vec<f64>,
    /// Camera time constants τ of Figure 2.3(b), in frames.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub tau: Vec<f64>,
    /// Itti's normalisation operator for movies: range (the paper's: every map scaled to
    /// [0, 1] first) or amplitude (each map keeps its units).
    #[arg(long, default_value = "range")]
    pub itti_normalization: ItttNormalization,
    /// τ of Figure 2.4's sharp (high temporal resolution) camera.
    #[arg(long, default_value_t = 0.0)]
    pub tau_sharp: f64,
    /// τ of Figure 2.4's blurring camera.
    #[arg(long, default_value_t = 2.0)]
    pub tau_blur: f64,
    /// Movie and dynamic-EMI settings (TOML with `[movie]` = `MovieSettings` and `[dynamic]`
    /// = `DynamicSettings`); defaults otherwise.
    #[arg(long)]
    pub settings: Option<PathBuf>,
    /// Dynamic-EMI diffusions q (px²/frame) of the policy sweep: Figure 2.4 again at every
    /// pair of these and `--sweep-policy-speed`, to show how much its preferences depend on
    /// the two settings the seed does not give.
    #[arg(long, value_delimiter = ',', default_value = "0.003,0.01,0.05")]
    pub sweep_diffusion: Vec<f32>,
    /// Policy speeds (px/frame) of the policy sweep.
    #[arg(long, value_delimiter = ',', default_value = "12,24,48")]
    pub sweep_policy_speed: Vec<f64>,
    /// Skips the policy sweep (Figures 2.3(b) and 2.4 only).
    #[arg(long)]
    pub no_policy_sweep: bool,
    /// Output directory.
    #[arg(short, long)]
    pub out: PathBuf,
}

const MODELS: [&str; 5] = ["emi", "emi_gain", "emi_static", "itti", "sun"];

fn value(r: &MovieRating, model: &str) -> f64 {
    match model {
        "emi" => r.emi,
        "emi_gain" => r.emi_gain,
        "emi_static" => r.emi_static,
        "itti" => r.itti,
        _ => r.sun,
    }
}

/// Runs `perceive saliency movie`.
pub fn run(args: MovieArgs) -> Result<()> {
    let config = match &args.settings {
        Some(p) => MovieConfig::load(p)?,
        None => MovieConfig::default(),
    };
    check_args(&args)?;
    let mut paths = list_images(&args.images)?;
    paths.truncate(args.count);
    let backgrounds = read_images_within(&paths, args.max_side)?;
    let movie = &config.movie;
    for (bg, p) in backgrounds.iter().zip(&paths) {
        if bg.width < movie.fov_width + 16 || bg.height < movie.fov_height + 16 {
            bail!(
                "{}: a {}×{} background is too small for a {}×{} field of view",
                p.display(),
                bg.width,
                bg.height,
                movie.fov_width,
                movie.fov_height
            );
        }
    }
    let run = MovieRun {
        alpha: args.alpha.clone(),
        tau: args.tau.clone(),
        conditions: [("sharp", args.tau_sharp), ("blur", args.tau_blur)],
        sweep_diffusion: if args.no_policy_sweep {
            Vec::new()
        } else {
            args.sweep_diffusion.clone()
        },
        sweep_policy_speed: if args.no_policy_sweep {
            Vec::new()
        } else {
            args.sweep_policy_speed.clone()
        },
        itti_normalization: args.itti_normalization,
    };
    let sun = SunModel::read(&args.sun)?;
    let bar = super::progress_bar(
        (run.movies_per_background(&config) * backgrounds.len()) as u64,
        "movies [{bar:40}] {pos}/{len} ETA {eta}",
    );
    let names = paths.iter().map(|p| p.display().to_string()).collect();
    let results = rate_movies(config, names, &backgrounds, sun, &run, &|| bar.inc(1))?;
    bar.finish_and_clear();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    perceive::io::write_atomic(
        &args.out.join("results.json"),
        &serde_json::to_vec_pretty(&results)?,
    )?;
    plot_speed(&args.out.join("fig_2_3b.svg"), &results, &args.tau)?;
    plot_policies(&args.out.join("fig_2_4.svg"), &results)?;
    let md = report(&results, &args);
    perceive::io::write_atomic(&args.out.join("report.md"), md.as_bytes())?;
    println!("{md}");
    eprintln!("wrote {}", args.out.join("report.md").display());
    Ok(())
}

/// Renders and rates one movie over `bg`, ticking the bar.
/// The speeds and diffusions of the arguments must be positive (the diffusions non-negative).
fn check_args(args: &MovieArgs) -> Result<()> {
    if args.alpha.is_empty() || args.alpha.iter().any(|a| !(a.is_finite() && *a > 0.0)) {
        bail!("--alpha: positive speeds, got {:?}", args.alpha);
    }
    if args
        .sweep_diffusion
        .iter()
        .any(|q| !(q.is_finite() && *q >= 0.0))
    {
        bail!(
            "--sweep-diffusion: non-negative diffusions, got {:?}",
            args.sweep_diffusion
        );
    }
    if args
        .sweep_policy_speed
        .iter()
        .any(|v| !(v.is_finite() && *v > 0.0))
    {
        bail!(
            "--sweep-policy-speed: positive speeds, got {:?}",
            args.sweep_policy_speed
        );
    }
    Ok(())
}

/// The policy each model rates highest under `condition`.
fn preferred(policies: &[PolicyPoint], condition: &str, model: &str) -> &'static str {
    policies
        .iter()
        .filter(|p| p.condition == condition)
        .max_by(|a, b| value(&a.mean, model).total_cmp(&value(&b.mean, model)))
        .map_or("—", |p| p.policy.letter())
}

/// Each model's values over a set of conditions, divided by their largest.
fn normalized(values: &[f64]) -> Vec<f64> {
    let top = values.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    values
        .iter()
        .map(|v| if top > 0.0 { v / top } else { *v })
        .collect()
}

fn report(r: &MovieResults, args: &MovieArgs) -> String {
    let mut md = format!(
        "# Salience of movies by camera speed and policy (seed Figures 2.3, 2.4)\n\n{} backgrounds \
         (longest side {} px), field of view {}×{} px, {} frames per movie, standard speed {} px/frame, \
         policy speed {} px/frame, Moving's path {} (seed {}), dynamic EMI diffusion q = {} \
         px²/frame, η_w = {}.\n\
         Values are means over backgrounds of each movie's mean salience, normalised by the \
         model's largest value in the table.\n\n\
         Columns: `emi_gain` is the seed's measure of a policy, EMI (2.19) of the pixels the \
         camera sees under the dynamic prior of (2.20)-(2.24), per frame; `emi` the information \
         held about the whole motion field, per frame; `emi_static` static EMI of each frame \
         alone; `itti` Itti-Koch with flicker; `sun` SUN with SUNDAy's temporal features.\n",
        r.backgrounds.len(),
        args.max_side,
        r.settings.movie.fov_width,
        r.settings.movie.fov_height,
        r.settings.movie.frames,
        r.settings.movie.standard_speed,
        r.settings.movie.policy_speed,
        match r.settings.movie.moving_path {
            MovingPath::Random => "through random waypoints",
            MovingPath::Ellipse => "an ellipse",
        },
        r.settings.movie.seed,
        r.settings.dynamic.diffusion,
        r.settings.dynamic.emi.eta_w,
    );
    md.push_str(&speed_section(r, args));
    md.push_str(&policy_section(r));
    if !r.policy_sweep.is_empty() {
        md.push_str(&sweep_table(&r.policy_sweep));
    }
    md.push_str("\n![Figure 2.3(b)](fig_2_3b.svg)\n\n![Figure 2.4](fig_2_4.svg)\n");
    md
}

/// Figure 2.3(b): each model's salience along the standard path by speed, and its trend.
fn speed_section(r: &MovieResults, args: &MovieArgs) -> String {
    let mut md = String::new();
    md.push_str("\n## Figure 2.3(b): speed along the standard path\n\n| τ | α |");
    for m in MODELS {
        md.push_str(&format!(" {m} |"));
    }
    md.push_str("\n|---|---|");
    md.push_str(&"---|".repeat(MODELS.len()));
    md.push('\n');
    let columns: Vec<Vec<f64>> = MODELS
        .iter()
        .map(|m| {
            normalized(
                &r.speed
                    .iter()
                    .map(|p| value(&p.mean, m))
                    .collect::<Vec<_>>(),
            )
        })
        .collect();
    for (i, p) in r.speed.iter().enumerate() {
        md.push_str(&format!("| {} | {:.3} |", p.tau, p.alpha));
        for c in &columns {
            md.push_str(&format!(" {:.3} |", c[i]));
        }
        md.push('\n');
    }
    md.push_str(
        "\nFrom the slowest to the fastest speed, per τ (Spearman's ρ of salience on α):\n\n| τ |",
    );
    for m in MODELS {
        md.push_str(&format!(" {m} |"));
    }
    md.push_str("\n|---|");
    md.push_str(&"---|".repeat(MODELS.len()));
    md.push('\n');
    for &tau in &args.tau {
        md.push_str(&format!("| {tau} |"));
        let pts: Vec<&SpeedPoint> = r.speed.iter().filter(|p| p.tau == tau).collect();
        for m in MODELS {
            let alphas: Vec<f64> = pts.iter().map(|p| p.alpha).collect();
            let vals: Vec<f64> = pts.iter().map(|p| value(&p.mean, m)).collect();
            let rho = perceive::metrics::spearman(&alphas, &vals);
            let word = if rho > 0.5 {
                "rises"
            } else if rho < -0.5 {
                "falls"
            } else {
                "flat"
            };
            md.push_str(&format!(" {word} ({rho:+.2}) |"));
        }
        md.push('\n');
    }
    md.push_str("\nThe seed: Itti's and SUN's salience rise with speed; EMI's falls under blur.\n");
    md
}

/// Figure 2.4: each model's salience by camera policy, and the policy it prefers.
fn policy_section(r: &MovieResults) -> String {
    let mut md = String::new();
    md.push_str("\n## Figure 2.4: camera policies\n\n| camera | policy |");
    for m in MODELS {
        md.push_str(&format!(" {m} |"));
    }
    md.push_str("\n|---|---|");
    md.push_str(&"---|".repeat(MODELS.len()));
    md.push('\n');
    for cond in ["sharp", "blur"] {
        let pts: Vec<&PolicyPoint> = r.policies.iter().filter(|p| p.condition == cond).collect();
        let cols: Vec<Vec<f64>> = MODELS
            .iter()
            .map(|m| normalized(&pts.iter().map(|p| value(&p.mean, m)).collect::<Vec<_>>()))
            .collect();
        for (i, p) in pts.iter().enumerate() {
            md.push_str(&format!(
                "| {} (τ {}) | {} |",
                cond,
                p.tau,
                p.policy.letter()
            ));
            for c in &cols {
                md.push_str(&format!(" {:.3} |", c[i]));
            }
            md.push('\n');
        }
    }
    md.push_str("\nPreferred policy (highest salience):\n\n| camera |");
    for m in MODELS {
        md.push_str(&format!(" {m} |"));
    }
    md.push_str("\n|---|");
    md.push_str(&"---|".repeat(MODELS.len()));
    md.push('\n');
    for cond in ["sharp", "blur"] {
        md.push_str(&format!("| {cond} |"));
        for m in MODELS {
            md.push_str(&format!(" {} |", preferred(&r.policies, cond, m)));
        }
        md.push('\n');
    }
    md.push_str(
        "\nThe seed: without blur all three models prefer M; with blur Itti and SUN still prefer M \
         while EMI prefers S.\n",
    );
    md
}

/// The preferred policies of Figure 2.4 (sharp / blurring camera) at every swept setting,
/// and how often each model makes the seed's choice.
fn sweep_table(sweep: &[SweepPoint]) -> String {
    let mut md = String::from(
        "\n## Figure 2.4 over the settings the seed leaves open\n\nThe preferred policy with the \
         sharp / the blurring camera, at each dynamic-EMI diffusion q (px²/frame) and policy \
         speed (px/frame; Moving's speed and Saccade-like's flight speed):\n\n| q | speed |",
    );
    for m in MODELS {
        md.push_str(&format!(" {m} |"));
    }
    md.push_str("\n|---|---|");
    md.push_str(&"---|".repeat(MODELS.len()));
    md.push('\n');
    for p in sweep {
        md.push_str(&format!("| {} | {} |", p.diffusion, p.policy_speed));
        for m in MODELS {
            md.push_str(&format!(
                " {} / {} |",
                preferred(&p.policies, "sharp", m),
                preferred(&p.policies, "blur", m)
            ));
        }
        md.push('\n');
    }
    md.push_str("\nSettings at which a model makes the seed's choices (M / M for Itti and SUN, M / S for EMI):\n\n|");
    for m in MODELS {
        md.push_str(&format!(" {m} |"));
    }
    md.push('\n');
    md.push('|');
    md.push_str(&"---|".repeat(MODELS.len()));
    md.push_str("\n|");
    for m in MODELS {
        let seed_blur = if m.starts_with("emi") { "S" } else { "M" };
        let agree = sweep
            .iter()
            .filter(|p| {
                preferred(&p.policies, "sharp", m) == "M"
                    && preferred(&p.policies, "blur", m) == seed_blur
            })
            .count();
        md.push_str(&format!(" {agree} of {} |", sweep.len()));
    }
    md.push('\n');
    md
}

fn plot_speed(path: &Path, r: &MovieResults, taus: &[f64]) -> Result<()> {
    perceive::report::write_svg(path, (900, 420), |root| {
        let panels = root.split_evenly((1, taus.len().max(1)));
        let amax = r.speed.iter().map(|p| p.alpha).fold(1.0, f64::max);
        for (panel, &tau) in panels.iter().zip(taus) {
            let pts: Vec<&SpeedPoint> = r.speed.iter().filter(|p| p.tau == tau).collect();
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("τ = {tau} frames"), ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(45)
                .build_cartesian_2d((0.9f64..amax * 1.1).log_scale(), 0.0f64..1.05)?;
            chart
                .configure_mesh()
                .x_desc("speed α")
                .y_desc("normalised mean salience")
                .draw()?;
            for (j, m) in MODELS.iter().enumerate() {
                let vals = normalized(&pts.iter().map(|p| value(&p.mean, m)).collect::<Vec<_>>());
                let colour = Palette99::pick(j).to_rgba();
                let series: Vec<(f64, f64)> =
                    pts.iter().zip(&vals).map(|(p, &v)| (p.alpha, v)).collect();
                chart
                    .draw_series(LineSeries::new(series.clone(), colour.stroke_width(2)))?
                    .label(*m)
                    .legend(perceive::report::line_swatch(colour.stroke_width(2)));
                chart.draw_series(series.iter().map(|&p| Circle::new(p, 3, colour.filled())))?;
            }
            perceive::report::draw_legend(&mut chart, SeriesLabelPosition::LowerLeft)?;
        }
        Ok(())
    })
}

fn plot_policies(path: &Path, r: &MovieResults) -> Result<()> {
    perceive::report::write_svg(path, (900, 420), |root| {
        let panels = root.split_evenly((1, 2));
        for (panel, cond) in panels.iter().zip(["sharp", "blur"]) {
            let pts: Vec<&PolicyPoint> =
                r.policies.iter().filter(|p| p.condition == cond).collect();
            let tau = pts.first().map_or(0.0, |p| p.tau);
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!(
                        "({}) {cond} camera, τ = {tau}",
                        if cond == "sharp" { "a" } else { "b" }
                    ),
                    ("sans-serif", 18),
                )
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(45)
                .build_cartesian_2d(-0.5f64..MODELS.len() as f64 - 0.5, 0.0f64..1.05)?;
            chart
                .configure_mesh()
                .x_labels(MODELS.len())
                .x_label_formatter(&|x| {
                    let i = x.round();
                    if (x - i).abs() < 1e-6 && i >= 0.0 {
                        MODELS
                            .get(i as usize)
                            .map_or(String::new(), |s| s.to_string())
                    } else {
                        String::new()
                    }
                })
                .disable_x_mesh()
                .y_desc("normalised mean salience")
                .draw()?;
            for (pi, &policy) in Policy::ALL.iter().enumerate() {
                let colour = Palette99::pick(pi + 4).to_rgba();
                let mut bars = Vec::new();
                for (mi, m) in MODELS.iter().enumerate() {
                    let vals =
                        normalized(&pts.iter().map(|p| value(&p.mean, m)).collect::<Vec<_>>());
                    let x = mi as f64 + (pi as f64 - 1.0) * 0.25;
                    bars.push(Rectangle::new(
                        [(x - 0.11, 0.0), (x + 0.11, vals[pi])],
                        colour.filled(),
                    ));
                }
                chart
                    .draw_series(bars)?
                    .label(policy.letter())
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 10, y + 5)], colour.filled())
                    });
            }
            perceive::report::draw_legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        }
        Ok(())
    })
}
