//! The suite's report (eval/reports/SUITE/): `report.md` with the seed's tables beside ours,
//! the t-tests and the findings the seed reports, checked; `results.json` with every trial;
//! per grasp experiment the elbow around the grasp (mean ± sd per controller) as SVG.

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;
use serde::Serialize;

use perceive::report::ReportError;

use crate::protocol::{FindingResult, Protocol};
use crate::stats::{Sample, TTest};
use crate::suite::{ArmStrip, ControllerKind, ExperimentResult, SuiteError, TRACKING_TRACE_SECS};

/// Everything a suite run found.
#[derive(Debug, Clone, Serialize)]
pub struct SuiteReport {
    /// Suite name.
    pub suite: String,
    /// The protocol its findings were decided by.
    pub protocol: Protocol,
    /// Independent pipelines behind it (1 for one suite run).
    pub pipelines: usize,
    /// The findings, by the protocol's rules.
    pub findings: Vec<FindingResult>,
    /// The experiments in the order run.
    pub experiments: Vec<ExperimentResult>,
}

impl SuiteReport {
    /// The report of one pipeline's experiments, its findings decided by `protocol`.
    pub fn decide(
        suite: String,
        protocol: Protocol,
        experiments: Vec<ExperimentResult>,
    ) -> Result<Self, SuiteError> {
        let findings = protocol.evaluate(&experiments)?;
        Ok(Self {
            suite,
            protocol,
            pipelines: 1,
            findings,
            experiments,
        })
    }
}

fn sample_cells(s: Option<Sample>) -> String {
    s.map_or("– | –".into(), |s| {
        format!("{:.3} | {:.3}", s.mean, s.sd)
    })
}

fn test_text(t: Option<TTest>) -> String {
    t.map_or("no spread to test".into(), |t| {
        format!("t = {:.2}, df = {:.1}, p = {:.2e}", t.t, t.df, t.p)
    })
}

/// The suite's findings as a table: per rule its test, the corrected p, d_z with its interval
/// and the verdict.
pub fn findings_table(findings: &[FindingResult], alpha: f64) -> String {
    let mut table = perceive::report::Table::new([
        "finding",
        "test",
        "n",
        "mean difference",
        "t",
        "p",
        "p (Holm)",
        "d_z [95 % CI]",
        "holds",
    ]);
    let num = |v: Option<f64>, digits: usize| v.map_or("–".into(), |v| format!("{v:.digits$}"));
    let sci = |v: Option<f64>| v.map_or("–".into(), |v| format!("{v:.2e}"));
    for f in findings {
        table.row([
            f.claim.clone(),
            f.test.clone(),
            f.n.to_string(),
            num(f.mean_difference, 4),
            num(f.t, 2),
            sci(f.p),
            sci(f.p_holm),
            match (f.effect_size, f.ci95) {
                (Some(d), Some([lo, hi])) => format!("{d:.2} [{lo:.2}, {hi:.2}]"),
                _ => "–".into(),
            },
            if f.holds { "✓" } else { "✗" }.to_string(),
        ]);
    }
    let held = findings.iter().filter(|f| f.holds).count();
    format!(
        "{}
{held} of {} findings hold (two-sided, Holm-corrected over the suite's findings, α = {alpha}).
",
        table.to_markdown(),
        findings.len()
    )
}

/// Writes `report.md`, `results.json` and the plots into `dir`.
pub fn write(dir: &Path, report: &SuiteReport) -> Result<(), SuiteError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| SuiteError::Io(format!("creating {}: {e}", dir.display())))?;
    let mut md = format!("# {}\n\n", report.suite);
    md.push_str(
        "Simulated pneumatic arm; every trial seeded (trial k of each controller uses the same \
         seed, so the trials pair). Ours beside the seed's figures. \"Learned vs PID\" is \
         Welch's two-sample test, the seed's own analysis, for comparison; the findings are \
         decided by the protocol's paired tests.\n\n",
    );
    for (i, e) in report.experiments.iter().enumerate() {
        let _ = writeln!(md, "## {} ({})\n", e.name, e.table);
        let _ = writeln!(md, "Object: rod {}. Measure: {}.\n", e.object, e.measure);
        if !e.features.is_empty() {
            let _ = writeln!(
                md,
                "Visual features from the camera: length {:.2} cm, radius {:.2} cm; gate weights {}.\n",
                100.0 * e.features[0],
                100.0 * e.features[1],
                e.gate_weights.as_ref().map_or("–".into(), |w| format!("{w:.3?}"))
            );
        }
        md.push_str(&controller_table(e));
        let _ = writeln!(md, "\nLearned vs PID: {}.", test_text(e.learned_vs_pid));
        if e.object == "decoy" {
            if let Some(v) = e
                .controllers
                .iter()
                .find(|c| c.controller == ControllerKind::Vdnn)
            {
                let _ = writeln!(
                    md,
                    "VDNN against the target {:.2} V (one-sample): {}.",
                    e.target_volts.unwrap_or_default(),
                    test_text(v.against_target)
                );
            }
        }
        md.push('\n');
        for f in report.findings.iter().filter(|f| f.experiment == e.name) {
            let _ = writeln!(md, "- {} {}", if f.holds { "✓" } else { "✗" }, f.claim);
        }
        if let Some(lag) = cue_lag(e) {
            let _ = writeln!(md, "\n{lag}");
        }
        if e.target_volts.is_none() && !e.joints.is_empty() {
            md.push_str(&joint_error_table(e));
        }
        if e.controllers
            .iter()
            .any(|c| c.trials.iter().any(|t| !t.tracking_trace.is_empty()))
        {
            let name = format!("tracking_{}_{}.svg", i + 1, e.object);
            let svg = plot_tracking(e)?;
            perceive::io::write_atomic(&dir.join(&name), svg.as_bytes())?;
            let _ = writeln!(
                md,
                "\n![the elbow tracking its desired trajectory]({name})\n\nThe elbow's desired and measured readings over {TRACKING_TRACE_SECS} s of the first trial under each controller (seed Figure 5.11).\n"
            );
        }
        if let Some(strip) = &e.strip {
            let name = format!("arm_{}_{}.svg", i + 1, e.object);
            let svg = plot_arm_strip(strip)?;
            perceive::io::write_atomic(&dir.join(&name), svg.as_bytes())?;
            let _ = writeln!(
                md,
                "\n![the arm around the grasp]({name})\n\nThe arm from 1 s before to 1.5 s after the grasp ({}): links from the base to the hand (black), the rod once held (red), the {} link's path over the window (grey).\n",
                strip.trial, strip.traced
            );
        }
        if e.target_volts.is_some() {
            let name = format!("elbow_{}_{}.svg", i + 1, e.object);
            let svg = plot_around_grasp(e)?;
            perceive::io::write_atomic(&dir.join(&name), svg.as_bytes())?;
            let _ = writeln!(md, "\n![elbow around the grasp]({name})\n");
        }
        md.push('\n');
    }
    md.push_str(&feature_table(&report.experiments));
    md.push_str(&model_fit_table(&report.experiments));
    let _ = writeln!(
        md,
        "## The seed's findings\n\nEach decided by the rule the suite's protocol fixed before the runs{}: paired t-tests on trials that share a seed, one-sample tests against the target, Cohen's d_z with its 95 % interval.\n\n{}",
        if report.protocol.fixed.is_empty() { String::new() } else { format!(" ({})", report.protocol.fixed) },
        findings_table(&report.findings, report.protocol.alpha)
    );
    perceive::io::write_atomic(&dir.join("report.md"), md.as_bytes())?;
    perceive::io::write_atomic(
        &dir.join("results.json"),
        &serde_json::to_vec_pretty(report)?,
    )?;
    Ok(())
}

/// Each controller's measure (mean, sd) beside the seed's, its trials and its model's
/// fallbacks to PID.
fn controller_table(e: &ExperimentResult) -> String {
    let mut table = perceive::report::Table::new([
        "controller",
        "mean",
        "sd",
        "seed mean",
        "seed sd",
        "trials",
        "failed (blew up)",
        "model fallbacks",
    ]);
    for c in &e.controllers {
        let seed = c.seed.map_or(["–".to_string(), "–".to_string()], |s| {
            [format!("{:.3}", s.mean), format!("{:.3}", s.sd)]
        });
        let fallbacks: usize = c.trials.iter().map(|t| t.fallbacks).sum();
        let [seed_mean, seed_sd] = seed;
        table.row([
            c.controller.label().to_string(),
            sample_cells(c.sample),
            seed_mean,
            seed_sd,
            c.trials.len().to_string(),
            c.trials
                .iter()
                .filter(|t| t.failure.is_some())
                .count()
                .to_string(),
            fallbacks.to_string(),
        ]);
    }
    table.to_markdown()
}

/// Table 5.3: each grasp experiment's rod as the camera measured it, beside its true size, and
/// the gate's weights for it.
fn feature_table(experiments: &[ExperimentResult]) -> String {
    let rows: Vec<&ExperimentResult> = experiments
        .iter()
        .filter(|e| e.features.len() >= 2)
        .collect();
    if rows.is_empty() {
        return String::new();
    }
    let mut md = String::from(
        "## Visual features (Table 5.3)\n\nThe rods as the camera pipeline measured them (the features VDNN's gate was given), beside their true sizes.\n\n",
    );
    let mut table = perceive::report::Table::new([
        "rod",
        "measured length (cm)",
        "true length (cm)",
        "measured radius (cm)",
        "true radius (cm)",
        "gate weights",
    ]);
    for e in rows {
        let truth = perceive::sim::rod(&e.object);
        let cm = |v: Option<f64>| v.map_or("–".into(), |v| format!("{:.2}", 100.0 * v));
        table.row([
            e.object.clone(),
            cm(Some(e.features[0])),
            cm(truth.as_ref().map(|r| r.length_m)),
            cm(Some(e.features[1])),
            cm(truth.as_ref().map(|r| r.radius_m)),
            e.gate_weights
                .as_ref()
                .map_or("–".into(), |w| format!("{w:.3?}")),
        ]);
    }
    md.push_str(&table.to_markdown());
    md.push('\n');
    md
}

/// The learned models' validation fits (seed 5.2.2: network r 0.97 against the physics
/// model's 0.91), each model once, with the finding that the network fits better.
fn model_fit_table(experiments: &[ExperimentResult]) -> String {
    let mut seen = std::collections::BTreeSet::new();
    let mut table = perceive::report::Table::new(["checkpoint", "network r", "physics model r"]);
    for fit in experiments.iter().flat_map(|e| &e.model_fits) {
        if !seen.insert(fit.checkpoint.clone()) {
            continue;
        }
        let r = |v: Option<f64>| v.map_or("–".into(), |v| format!("{v:.4}"));
        table.row([
            format!("`{}`", fit.checkpoint),
            r(fit.network_r),
            r(fit.physics_r),
        ]);
    }
    if table.is_empty() {
        return String::new();
    }
    let mut md = String::from("## The models' fit (seed 5.2.2)\n\nValidation Pearson r of the predicted pressure differences, from each checkpoint's manifest (the seed: network 0.97, physics model 0.91); the protocol's fit rule compares them joint by joint.\n\n");
    md.push_str(&table.to_markdown());
    md.push('\n');
    md
}

/// The lag between the protocol's grasp cue and the load on the simulated arm, over the
/// trials that have both.
fn cue_lag(e: &ExperimentResult) -> Option<String> {
    let lags: Vec<f64> = e
        .controllers
        .iter()
        .flat_map(|c| &c.trials)
        .filter_map(|t| Some(t.grasp_secs? - t.cue_secs?))
        .collect();
    let (mean, sd) = perceive::metrics::mean_sd(&lags)?;
    let (lo, hi) = lags
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    Some(format!(
        "The load followed the grasp cue by {:.0} ± {:.0} ms (range {:.0} to {:.0} ms, {} trials): the controller's own signal against the moment the simulated hand took the rod's weight.\n",
        1e3 * mean,
        1e3 * sd,
        1e3 * lo,
        1e3 * hi,
        lags.len()
    ))
}

/// Per joint, each controller's mean squared tracking error over its trials (V²).
fn joint_error_table(e: &ExperimentResult) -> String {
    let mut md = String::from(
        "\nMean squared tracking error per joint after the first second (V², no delay):\n\n",
    );
    let mut table = perceive::report::Table::new(
        std::iter::once("joint".to_string()).chain(
            e.controllers
                .iter()
                .map(|c| c.controller.label().to_string()),
        ),
    );
    for (j, name) in e.joints.iter().enumerate() {
        let means = e.controllers.iter().map(|c| {
            let v: Vec<f64> = c
                .trials
                .iter()
                .filter_map(|t| t.joint_errors.get(j).copied())
                .filter(|v| v.is_finite())
                .collect();
            if v.is_empty() {
                return "–".to_string();
            }
            format!("{:.5}", v.iter().sum::<f64>() / v.len() as f64)
        });
        table.row(std::iter::once(name.clone()).chain(means));
    }
    md.push_str(&table.to_markdown());
    md
}

fn mean_sd_rows(rows: &[&Vec<f64>]) -> Vec<(f64, f64)> {
    let len = rows.iter().map(|r| r.len()).min().unwrap_or(0);
    (0..len)
        .map(|i| {
            let v: Vec<f64> = rows.iter().map(|r| r[i]).collect();
            perceive::metrics::mean_sd(&v).unwrap_or((0.0, 0.0))
        })
        .collect()
}

/// The measured joint from 1 s before to 2 s after the grasp: mean and ± sd per controller,
/// the target as a black line (Figures 5.14, 5.17, 5.20).
/// A chart of the report's size and style in SVG: `draw` adds the series to the axes.
fn line_chart(
    caption: String,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    (x_desc, y_desc): (&str, &str),
    draw: impl FnOnce(
        &mut ChartContext<
            '_,
            SVGBackend<'_>,
            Cartesian2d<
                plotters::coord::types::RangedCoordf64,
                plotters::coord::types::RangedCoordf64,
            >,
        >,
    ) -> Result<(), ReportError>,
) -> Result<String, SuiteError> {
    Ok(perceive::report::render_svg::<ReportError>(
        (900, 450),
        |root| {
            let mut chart = ChartBuilder::on(root)
                .caption(caption, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(56)
                .build_cartesian_2d(x, y)?;
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc(y_desc)
                .draw()?;
            draw(&mut chart)?;
            perceive::report::draw_legend(&mut chart, SeriesLabelPosition::MiddleRight)?;
            Ok(())
        },
    )?)
}

/// The tracking traces of each controller's first trial: desired (black) and measured readings.
fn plot_tracking(e: &ExperimentResult) -> Result<String, SuiteError> {
    let traces: Vec<(ControllerKind, &Vec<[f64; 2]>)> = e
        .controllers
        .iter()
        .filter_map(|c| {
            c.trials
                .iter()
                .find(|t| !t.tracking_trace.is_empty())
                .map(|t| (c.controller, &t.tracking_trace))
        })
        .collect();
    let readings = perceive::report::padded_range(
        &format!("{}: the elbow's tracking traces", e.name),
        traces.iter().flat_map(|(_, t)| t.iter().flatten().copied()),
        0.05,
        0.1,
    )?;
    let at = |i: usize| i as f64 * 0.01;
    line_chart(
        format!("{}: elbow tracking (first trial)", e.name),
        0.0..TRACKING_TRACE_SECS,
        readings,
        (
            "time after the skipped start (s)",
            "elbow potentiometer (V)",
        ),
        |chart| {
            if let Some((_, first)) = traces.first() {
                chart
                    .draw_series(LineSeries::new(
                        first.iter().enumerate().map(|(i, p)| (at(i), p[0])),
                        BLACK.stroke_width(3),
                    ))?
                    .label("desired")
                    .legend(perceive::report::line_swatch(BLACK));
            }
            for (kind, trace) in &traces {
                let colour = controller_colour(*kind);
                chart
                    .draw_series(LineSeries::new(
                        trace.iter().enumerate().map(|(i, p)| (at(i), p[1])),
                        colour.stroke_width(2),
                    ))?
                    .label(kind.label())
                    .legend(perceive::report::line_swatch(colour));
            }
            Ok(())
        },
    )
}

/// PID blue, the learned controller red.
fn controller_colour(kind: ControllerKind) -> RGBColor {
    if kind == ControllerKind::Pid {
        BLUE
    } else {
        RED
    }
}

fn plot_around_grasp(e: &ExperimentResult) -> Result<String, SuiteError> {
    let series: Vec<(ControllerKind, Vec<(f64, f64)>)> = e
        .controllers
        .iter()
        .map(|c| {
            let rows: Vec<&Vec<f64>> = c
                .trials
                .iter()
                .filter(|t| !t.around_grasp.is_empty())
                .map(|t| &t.around_grasp)
                .collect();
            (c.controller, mean_sd_rows(&rows))
        })
        .collect();
    let target = e.target_volts.unwrap_or_default();
    let readings = perceive::report::padded_range(
        &format!(
            "{}: the elbow's readings around the grasp (mean ± sd)",
            e.name
        ),
        series
            .iter()
            .flat_map(|(_, s)| s.iter().flat_map(|(m, sd)| [m - sd, m + sd]))
            .chain([target]),
        0.05,
        0.1,
    )?;
    line_chart(
        format!("{}: elbow around the grasp", e.name),
        -1.0..2.0,
        readings,
        ("time from the grasp (s)", "elbow potentiometer (V)"),
        |chart| {
            chart
                .draw_series(LineSeries::new(
                    [(-1.0, target), (2.0, target)],
                    BLACK.stroke_width(3),
                ))?
                .label("target")
                .legend(perceive::report::line_swatch(BLACK));
            for (kind, s) in &series {
                let colour = controller_colour(*kind);
                let at = |i: usize| -1.0 + i as f64 * 0.01;
                chart
                    .draw_series(LineSeries::new(
                        s.iter().enumerate().map(|(i, (m, _))| (at(i), *m)),
                        colour.stroke_width(2),
                    ))?
                    .label(kind.label())
                    .legend(perceive::report::line_swatch(colour));
                for sign in [-1.0, 1.0] {
                    chart.draw_series(DashedLineSeries::new(
                        s.iter()
                            .enumerate()
                            .map(|(i, (m, sd))| (at(i), m + sign * sd)),
                        4,
                        3,
                        colour.into(),
                    ))?;
                }
            }
            Ok(())
        },
    )
}

/// The two world axes the strip spreads most along, as (horizontal, vertical): vertical is z
/// when z is one of them.
fn strip_axes(strip: &ArmStrip) -> (usize, usize) {
    let points = strip.chains.iter().flatten().chain(&strip.trace);
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let mut axes = [0usize, 1, 2];
    axes.sort_by(|&a, &b| (hi[b] - lo[b]).total_cmp(&(hi[a] - lo[a])));
    let (a, b) = (axes[0], axes[1]);
    if a == 2 {
        (b, a)
    } else if b == 2 {
        (a, b)
    } else {
        (a.min(b), a.max(b))
    }
}

/// The image strip of a trial: one panel per keyframe, the arm in a cabinet projection on the
/// plane it moves in (the third axis drawn receding at 30°, half scale, so that a rod held
/// across the plane shows), equal scales on both axes.
fn plot_arm_strip(strip: &ArmStrip) -> Result<String, SuiteError> {
    let (h, v) = strip_axes(strip);
    let d = 3 - h - v;
    let (c, s) = (
        0.5 * 30f64.to_radians().cos(),
        0.5 * 30f64.to_radians().sin(),
    );
    let project = |p: &[f64; 3]| (p[h] + c * p[d], p[v] + s * p[d]);
    let name = ["x", "y", "z"];
    let all: Vec<(f64, f64)> = strip
        .chains
        .iter()
        .flatten()
        .chain(&strip.trace)
        .chain(strip.rods.iter().flatten().flatten())
        .map(project)
        .collect();
    let what = format!("the arm strip of {}", strip.trial);
    let (x0, x1) = perceive::report::extent(&what, all.iter().map(|p| p.0))?;
    let (y0, y1) = perceive::report::extent(&what, all.iter().map(|p| p.1))?;
    // a square box around the points, so both axes share one scale
    let side = (x1 - x0).max(y1 - y0).max(0.1) * 1.1;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (xr, yr) = (
        cx - side / 2.0..cx + side / 2.0,
        cy - side / 2.0..cy + side / 2.0,
    );
    if !([xr.start, xr.end, yr.start, yr.end]
        .iter()
        .all(|v| v.is_finite()))
    {
        return Err(SuiteError::Invalid(format!(
            "{what}: its points span more than a chart's axes can"
        )));
    }
    let panels = strip.times.len().max(1);
    Ok(perceive::report::render_svg::<ReportError>(
        (260 * panels as u32, 300),
        |root| {
            for (k, area) in root.split_evenly((1, panels)).iter().enumerate() {
                let (Some(chain), Some(time)) = (strip.chains.get(k), strip.times.get(k)) else {
                    continue;
                };
                let mut chart = ChartBuilder::on(area)
                    .caption(format!("t = {time:+.1} s"), ("sans-serif", 15))
                    .margin(6)
                    .x_label_area_size(24)
                    .y_label_area_size(if k == 0 { 36 } else { 6 })
                    .build_cartesian_2d(xr.clone(), yr.clone())?;
                chart
                    .configure_mesh()
                    .disable_mesh()
                    .x_labels(3)
                    .y_labels(if k == 0 { 3 } else { 0 })
                    .x_desc(format!("{} (m), {} receding", name[h], name[d]))
                    .y_desc(if k == 0 {
                        format!("{} (m)", name[v])
                    } else {
                        String::new()
                    })
                    .draw()?;
                chart.draw_series(LineSeries::new(
                    strip.trace.iter().map(project),
                    RGBColor(170, 170, 170),
                ))?;
                chart.draw_series(LineSeries::new(
                    chain.iter().map(project),
                    BLACK.stroke_width(3),
                ))?;
                chart.draw_series(
                    chain
                        .iter()
                        .map(|p| Circle::new(project(p), 3, BLACK.filled())),
                )?;
                if let Some(Some([a, b])) = strip.rods.get(k) {
                    chart.draw_series(LineSeries::new(
                        [project(a), project(b)],
                        RED.stroke_width(5),
                    ))?;
                }
            }
            Ok(())
        },
    )?)
}

/// Each controller's mean measure in each pipeline of one experiment, beside the seed's mean
/// (dashed).
fn plot_pipeline_spread(
    experiment: &str,
    spreads: &[&crate::replicate::MeasureSpread],
    pipelines: usize,
) -> Result<String, SuiteError> {
    let values = spreads
        .iter()
        .flat_map(|s| s.means.iter().copied().chain(s.seed_mean));
    let y = perceive::report::padded_range(experiment, values, 0.1, 1e-3)?;
    let x = -0.5..pipelines as f64 - 0.5;
    line_chart(
        format!("{experiment}: each pipeline's mean"),
        x,
        y,
        ("pipeline", "mean measure"),
        |chart| {
            for s in spreads {
                let colour = controller_colour(s.controller);
                chart
                    .draw_series(
                        s.means
                            .iter()
                            .enumerate()
                            .map(|(k, m)| Circle::new((k as f64, *m), 5, colour.filled())),
                    )?
                    .label(s.controller.label())
                    .legend(perceive::report::line_swatch(colour));
                if let Some(seed) = s.seed_mean {
                    chart.draw_series(DashedLineSeries::new(
                        [(-0.5, seed), (pipelines as f64 - 0.5, seed)],
                        6,
                        4,
                        colour.into(),
                    ))?;
                }
            }
            Ok(())
        },
    )
}

/// Writes a replication into `dir`: `report.md` (the primary result per finding, the spread of
/// δ and ρ over the pipelines, the pooled figures), `results.json`, a plot per experiment,
/// each pipeline's own report in `pipeline-K/` and the pooled one in `pooled/`.
pub fn write_replication(
    dir: &Path,
    r: &crate::replicate::ReplicationReport,
) -> Result<(), SuiteError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| SuiteError::Io(format!("creating {}: {e}", dir.display())))?;
    let mut md = format!(
        "# {}: {} independent pipelines\n\nEach pipeline has its own seed and runs the whole chain: the gains procedure, the recordings, the experts and the gate, then Experiments 1-4 on what it trained. The primary result, fixed in the protocol{}: a finding replicates when its rule holds (two-sided, Holm-corrected within its pipeline, α = {}) in at least {} of the {} pipelines. Pooled figures, every pipeline's trials together, are secondary.\n\n",
        r.suite,
        r.pipelines,
        if r.protocol.fixed.is_empty() {
            String::new()
        } else {
            format!(" ({})", r.protocol.fixed)
        },
        r.protocol.alpha,
        r.protocol.pipelines_needed(r.pipelines),
        r.pipelines
    );
    md.push_str("## The findings\n\n");
    let mut table = perceive::report::Table::new([
        "finding",
        "test",
        "pipelines holding",
        "needed",
        "replicates",
        "d_z per pipeline",
    ]);
    for f in &r.findings {
        table.row([
            f.claim.clone(),
            f.test.clone(),
            format!("{} of {}", f.pipelines_holding, r.pipelines),
            f.pipelines_needed.to_string(),
            if f.holds { "✓" } else { "✗" }.to_string(),
            f.per_pipeline
                .iter()
                .map(|p| p.effect_size.map_or("–".into(), |d| format!("{d:.2}")))
                .collect::<Vec<_>>()
                .join(", "),
        ]);
    }
    md.push_str(&table.to_markdown());
    let replicated = r.findings.iter().filter(|f| f.holds).count();
    let _ = writeln!(
        md,
        "\n{replicated} of {} findings replicate.\n",
        r.findings.len()
    );
    md.push_str("## δ and ρ across the pipelines\n\nEach controller's mean measure per pipeline, beside the seed's.\n\n");
    let mut spread = perceive::report::Table::new([
        "experiment",
        "controller",
        "seed",
        "per pipeline",
        "min",
        "max",
    ]);
    for m in &r.measures {
        let (lo, hi) = m
            .means
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        let num = |v: f64| {
            if v.is_finite() {
                format!("{v:.4}")
            } else {
                "–".into()
            }
        };
        spread.row([
            m.experiment.clone(),
            m.controller.label().to_string(),
            m.seed_mean.map_or("–".into(), |v| format!("{v:.3}")),
            m.means
                .iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
                .join(", "),
            num(lo),
            num(hi),
        ]);
    }
    md.push_str(&spread.to_markdown());
    let mut experiments: Vec<&str> = Vec::new();
    for m in &r.measures {
        if !experiments.contains(&m.experiment.as_str()) {
            experiments.push(&m.experiment);
        }
    }
    for (i, e) in experiments.iter().enumerate() {
        let of: Vec<&crate::replicate::MeasureSpread> =
            r.measures.iter().filter(|m| m.experiment == *e).collect();
        let name = format!("pipelines_{}.svg", i + 1);
        let svg = plot_pipeline_spread(e, &of, r.pipelines)?;
        perceive::io::write_atomic(&dir.join(&name), svg.as_bytes())?;
        let _ = writeln!(md, "\n![{e}: each pipeline's mean]({name})\n");
    }
    if let Some(pooled) = &r.pooled {
        let _ = writeln!(
            md,
            "## Pooled (secondary)\n\nEvery pipeline's trials together; paired by seed as within a pipeline. The whole pooled report is in [pooled/](pooled/report.md).\n\n{}",
            findings_table(&pooled.findings, r.protocol.alpha)
        );
        write(&dir.join("pooled"), pooled)?;
    }
    md.push_str("## Each pipeline\n\n");
    for (k, p) in r.per_pipeline.iter().enumerate() {
        let held = p.findings.iter().filter(|f| f.holds).count();
        let _ = writeln!(
            md,
            "- [pipeline {k}](pipeline-{k}/report.md): {held} of {} findings hold",
            p.findings.len()
        );
        write(&dir.join(format!("pipeline-{k}")), p)?;
    }
    perceive::io::write_atomic(&dir.join("report.md"), md.as_bytes())?;
    perceive::io::write_atomic(&dir.join("results.json"), &serde_json::to_vec_pretty(r)?)?;
    Ok(())
}
