//! What a run leaves to look at: `train.log`, `metrics.json`, `report.md` with per-joint
//! tables, and `loss.svg` (training and validation loss per epoch).

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::Context;
use plotters::prelude::*;

use crate::expert::ExpertResult;
use crate::fit::{EpochRecord, FitOutcome};
use perceive::checkpoint::DatasetDigest;

/// The run's `train.log` (appended; a resumed run continues it).
pub struct RunLog {
    path: PathBuf,
    file: std::fs::File,
}

impl RunLog {
    /// Opens `dir/train.log`, truncating it unless resuming.
    pub fn open(dir: &Path, resume: bool) -> crate::error::Result<Self> {
        let path = dir.join("train.log");
        let file = std::fs::OpenOptions::new()
            .create(true)
            .append(resume)
            .write(true)
            .truncate(!resume)
            .open(&path)
            .with_context(|| format!("opening {}", path.display()))?;
        Ok(Self { path, file })
    }

    /// Starts a run in `dir`: creates it, opens the log and writes the run's `config.toml`.
    pub fn start(
        dir: &Path,
        config: &crate::config::RunConfig,
        resume: bool,
    ) -> crate::error::Result<Self> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let log = Self::open(dir, resume)?;
        perceive::io::write_atomic(
            &dir.join("config.toml"),
            toml::to_string(config)?.as_bytes(),
        )?;
        Ok(log)
    }

    /// Writes one line (and traces it).
    pub fn line(&mut self, text: &str) -> crate::error::Result<()> {
        tracing::info!("{text}");
        writeln!(self.file, "{text}").with_context(|| format!("writing {}", self.path.display()))
    }
}

/// `loss.svg`: training and validation loss per epoch, log scale.
pub fn write_loss_plot(path: &Path, history: &[EpochRecord]) -> crate::error::Result<()> {
    Ok(
        perceive::report::write_svg::<perceive::report::ReportError>(path, (720, 420), |root| {
            let values: Vec<f64> = history
                .iter()
                .flat_map(|r| [r.train_loss, r.validation_loss])
                .filter(|v| v.is_finite() && *v > 0.0)
                .collect();
            let lo = values
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min)
                .max(1e-8);
            let hi = values.iter().copied().fold(0.0, f64::max).max(lo * 10.0);
            let epochs = history.len().max(2) as f64;
            let mut chart = ChartBuilder::on(root)
                .caption("Loss per epoch (normalised MSE)", ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(60)
                .build_cartesian_2d(1.0..epochs, (lo * 0.8..hi * 1.2).log_scale())?;
            chart
                .configure_mesh()
                .x_desc("epoch")
                .y_desc("loss")
                .draw()?;
            chart
                .draw_series(LineSeries::new(
                    history.iter().map(|r| (r.epoch as f64 + 1.0, r.train_loss)),
                    &BLUE,
                ))?
                .label("training")
                .legend(perceive::report::line_swatch(BLUE));
            chart
                .draw_series(LineSeries::new(
                    history
                        .iter()
                        .map(|r| (r.epoch as f64 + 1.0, r.validation_loss)),
                    &RED,
                ))?
                .label("validation")
                .legend(perceive::report::line_swatch(RED));
            perceive::report::draw_legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
            Ok(())
        })?,
    )
}

/// One series against its index (1-based), linear axes: a loss that may be negative.
pub fn plot_series(
    path: &Path,
    caption: &str,
    x_desc: &str,
    y_desc: &str,
    values: &[f64],
) -> crate::error::Result<()> {
    plot_named_series(path, caption, x_desc, y_desc, &[("", values)])
}

/// Named series against their indices (1-based), linear axes, with a legend when named.
pub fn plot_named_series(
    path: &Path,
    caption: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[(&str, &[f64])],
) -> crate::error::Result<()> {
    Ok(
        perceive::report::write_svg::<perceive::report::ReportError>(path, (720, 420), |root| {
            let finite = series
                .iter()
                .flat_map(|(_, v)| v.iter().copied())
                .filter(|v| v.is_finite());
            let lo = finite.clone().fold(f64::INFINITY, f64::min);
            let hi = finite.fold(f64::NEG_INFINITY, f64::max);
            let (lo, hi) = if lo.is_finite() && hi > lo {
                (lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
            } else {
                (lo.min(0.0) - 1.0, hi.max(0.0) + 1.0)
            };
            let longest = series.iter().map(|(_, v)| v.len()).max().unwrap_or(0);
            let mut chart = ChartBuilder::on(root)
                .caption(caption, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(60)
                .build_cartesian_2d(1.0..longest.max(2) as f64, lo..hi)?;
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc(y_desc)
                .draw()?;
            let colours = [BLUE, RED, GREEN, BLACK];
            for (k, (name, values)) in series.iter().enumerate() {
                let colour = colours[k % colours.len()];
                let drawn = chart.draw_series(LineSeries::new(
                    values.iter().enumerate().map(|(i, &v)| (i as f64 + 1.0, v)),
                    colour,
                ))?;
                if !name.is_empty() {
                    drawn
                        .label(*name)
                        .legend(perceive::report::line_swatch(colour));
                }
            }
            if series.iter().any(|(name, _)| !name.is_empty()) {
                perceive::report::draw_legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
            }
            Ok(())
        })?,
    )
}

/// `report.md`, `metrics.json` and `loss.svg` of an expert run.
pub fn write_expert_report(
    dir: &Path,
    digests: &[DatasetDigest],
    joint_names: &[String],
    result: &ExpertResult,
    outcome: &FitOutcome,
) -> crate::error::Result<()> {
    write_loss_plot(&dir.join("loss.svg"), &outcome.history)?;
    perceive::io::write_atomic(
        &dir.join("metrics.json"),
        serde_json::to_string_pretty(result)?.as_bytes(),
    )?;
    let mut md = String::new();
    md.push_str("# Inverse-dynamics expert\n\n");
    md.push_str(&format!(
        "Datasets: {}. Windows: {} training, {} validation (time blocks). Best epoch {} of {} ({:?}).\n\n",
        digests
            .iter()
            .map(|d| format!("`{}`", d.path))
            .collect::<Vec<_>>()
            .join(", "),
        result.training_rows,
        result.validation_rows,
        result.best_epoch + 1,
        result.epochs,
        result.stop
    ));
    md.push_str(
        "Validation fit of the pressure differences (seed 5.2.2: physics 0.91, network 0.97).\n\n",
    );
    let mut table = perceive::report::Table::new([
        "joint",
        "network r",
        "network nMSE",
        "physics r",
        "physics nMSE",
    ]);
    for (k, name) in joint_names.iter().enumerate() {
        let (pr, pn) = result
            .physics
            .as_ref()
            .map_or(("–".into(), "–".into()), |p| {
                (
                    format!("{:.4}", p.pearson_r[k]),
                    format!("{:.4}", p.nmse[k]),
                )
            });
        table.row([
            name.clone(),
            format!("{:.4}", result.network.pearson_r[k]),
            format!("{:.4}", result.network.nmse[k]),
            pr,
            pn,
        ]);
    }
    let (pr, pn) = result
        .physics
        .as_ref()
        .map_or(("–".into(), "–".into()), |p| {
            (
                format!("{:.4}", p.overall_r),
                format!("{:.4}", p.overall_nmse),
            )
        });
    table.row([
        "**mean**".to_string(),
        format!("**{:.4}**", result.network.overall_r),
        format!("**{:.4}**", result.network.overall_nmse),
        format!("**{pr}**"),
        format!("**{pn}**"),
    ]);
    md.push_str(&table.to_markdown());
    md.push_str("\n![loss](loss.svg)\n");
    perceive::io::write_atomic(&dir.join("report.md"), md.as_bytes())?;
    Ok(())
}

/// A markdown table of evaluations: r, nMSE, the mean bias of the predicted pressure
/// differences and, for a gate, its mean weights over the experts.
pub fn evaluation_table(results: &[(PathBuf, crate::gating::DatasetEvaluation)]) -> String {
    let mut t = perceive::report::Table::new([
        "checkpoint",
        "dataset",
        "sample",
        "rod length, radius (m)",
        "r",
        "nMSE",
        "mean bias (V)",
        "gate weights",
    ]);
    let joined = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    for (c, e) in results {
        t.row([
            c.display().to_string(),
            e.dataset.to_string(),
            if e.in_sample { "in sample" } else { "held out" }.to_string(),
            joined(&e.features),
            format!("{:.4}", e.metrics.overall_r),
            format!("{:.4}", e.metrics.overall_nmse),
            format!("{:+.4}", e.mean_bias()),
            if e.mean_weights.is_empty() {
                "–".to_string()
            } else {
                joined(&e.mean_weights)
            },
        ]);
    }
    t.to_markdown()
}

/// `dir/results.json` and `dir/report.md` of an evaluation: the held-out table holds only
/// recordings that no part of the model saw (by digest); recordings that trained the model or
/// its experts are listed apart, as in-sample.
pub fn write_evaluation(
    dir: &Path,
    results: &[(PathBuf, crate::gating::DatasetEvaluation)],
) -> crate::error::Result<()> {
    let json: Vec<serde_json::Value> = results
        .iter()
        .map(|(c, e)| serde_json::json!({"checkpoint": c.display().to_string(), "evaluation": e, "mean_bias": e.mean_bias()}))
        .collect();
    perceive::io::write_atomic(
        &dir.join("results.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    let (in_sample, held_out): (Vec<_>, Vec<_>) =
        results.iter().cloned().partition(|(_, e)| e.in_sample);
    let mut md = String::from(
        "# Learned inverse models on held-out recordings\n\nPearson r and nMSE of the predicted pressure differences over every window; the mean bias is the mean over joints of (mean predicted − mean measured): positive when a model expects a heavier object than it holds (seed 5.3: the decoy is over-lifted). Gate weights are the mean mixture weights over the experts, in the gate's order. A recording is held out when its SHA-256 is in no training manifest of the model or of its experts.\n\n",
    );
    if held_out.is_empty() {
        md.push_str("No recording here is held out from every model.\n");
    } else {
        md.push_str(&evaluation_table(&held_out));
    }
    if !in_sample.is_empty() {
        md.push_str("\n## In sample (not held out)\n\nRecordings that trained the model or one of its experts, for reference.\n\n");
        md.push_str(&evaluation_table(&in_sample));
    }
    perceive::io::write_atomic(&dir.join("report.md"), md.as_bytes())?;
    Ok(())
}
