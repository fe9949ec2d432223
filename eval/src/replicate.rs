//! Whole-pipeline replication (`perceive-eval replicate`): K independent pipelines, each with
//! its own seed, each recording the rods on the starting arm (`perceive record`), training the
//! experts and the gate (`perceive-train`), tuning the gains by the protocol's procedure
//! (`perceive tune`) and running the suite's Experiments 1-4 with them on what it trained. The recorders and trainers run as programs,
//! so perceive-eval never links burn. Pipeline k writes its suite part as
//! `WORK/parts/part-k-of-K.json` ([`perceive::shard`]): a cluster spreads the pipelines as
//! shards (`--shard I/N` runs the pipelines k with k mod N = I) and `replicate-merge` decides.
//!
//! The primary result, fixed in the protocol: a finding replicates when it holds (its rule,
//! Holm-corrected within its pipeline) in at least the protocol's fraction of the K pipelines.
//! The pooled figures (every pipeline's trials together) are secondary.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde::{Deserialize, Serialize};

use perceive::shard::Shard;

use crate::protocol::FindingResult;
use crate::report::SuiteReport;
use crate::suite::{ControllerKind, ExperimentResult, Suite, SuiteError, SuitePart, SuiteResult};

/// The format of a pipeline's part file.
pub const PIPELINE_FORMAT: &str = "perceive-eval pipeline part 1";

/// What each pipeline records and trains (the suite's `[replication]`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Replication {
    /// Pipelines K of a run without `--pipelines`.
    #[serde(default = "default_pipelines")]
    pub pipelines: usize,
    /// Seed of pipeline 0; pipeline k uses seed + k for its gains search and training, and
    /// 100 (seed + k) + i for the recording of its i-th rod.
    #[serde(default)]
    pub seed: u64,
    /// Arm configuration the recordings run on and the gains procedure starts from.
    pub arm: PathBuf,
    /// Arguments of `perceive tune` (the protocol's gains procedure), without `--arm`,
    /// `--seed` and `-o`.
    pub tune: Vec<String>,
    /// The scenario recorded while the arm holds each rod.
    pub record_scenario: PathBuf,
    /// Seconds recorded per rod.
    pub record_seconds: f64,
    /// Rods recorded, each with its own expert.
    pub rods: Vec<String>,
    /// The rods whose experts the gate mixes (the seed: 1-3).
    pub gate_rods: Vec<String>,
    /// Seconds recorded of the decoy (for its camera features).
    pub decoy_seconds: f64,
    /// Training configuration of the experts.
    pub expert_config: PathBuf,
    /// Training configuration of the gate.
    pub gating_config: PathBuf,
}

fn default_pipelines() -> usize {
    3
}

impl Replication {
    /// Checks the numbers and that the suite's experiments use rods the pipeline records.
    pub fn validate(&self, suite: &Suite) -> Result<(), String> {
        if self.pipelines == 0 {
            return Err("pipelines must be at least 1".into());
        }
        for (what, s) in [
            ("record_seconds", self.record_seconds),
            ("decoy_seconds", self.decoy_seconds),
        ] {
            if !(s.is_finite() && s > 0.0 && s <= 86_400.0) {
                return Err(format!("{what} {s} must be in (0, 86400]"));
            }
        }
        if let Some(r) = self.gate_rods.iter().find(|r| !self.rods.contains(r)) {
            return Err(format!("gate rod {r:?} is not among the recorded rods"));
        }
        if let Some(t) = &suite.tracking {
            if !self.rods.contains(&t.object) {
                return Err(format!(
                    "{}: rod {:?} has no expert in a pipeline (rods {:?})",
                    t.name, t.object, self.rods
                ));
            }
        }
        if let Some(g) = suite
            .grasps
            .iter()
            .find(|g| g.object != "decoy" && !self.rods.contains(&g.object))
        {
            return Err(format!(
                "{}: rod {:?} is not recorded in a pipeline (rods {:?})",
                g.name, g.object, self.rods
            ));
        }
        Ok(())
    }
}

/// The programs a pipeline runs.
#[derive(Debug, Clone)]
pub struct Programs {
    /// `perceive`.
    pub perceive: PathBuf,
    /// `perceive-train`.
    pub train: PathBuf,
}

impl Programs {
    /// `perceive` and `perceive-train` in `dir` (a build's `target/release`).
    pub fn in_dir(dir: &Path) -> Self {
        Self {
            perceive: dir.join("perceive"),
            train: dir.join("perceive-train"),
        }
    }
}

/// Settings that shorten a replication (the demo's), applied to every pipeline alike.
#[derive(Debug, Clone, Copy, Default)]
pub struct Shortened {
    /// Seconds recorded per rod instead of the suite's.
    pub record_seconds: Option<f64>,
    /// Trials per controller instead of the suite's.
    pub trials: Option<usize>,
}

fn run_program(program: &Path, args: &[String], log: &Path) -> SuiteResult<()> {
    let line = format!(
        "{} {}",
        program.display(),
        args.iter()
            .map(|a| if a.contains(' ') {
                format!("{a:?}")
            } else {
                a.clone()
            })
            .collect::<Vec<_>>()
            .join(" ")
    );
    let output = Command::new(program)
        .args(args)
        .output()
        .map_err(|e| SuiteError::Invalid(format!("running {line}: {e}")))?;
    let mut text = format!("$ {line}\n").into_bytes();
    text.extend_from_slice(&output.stdout);
    text.extend_from_slice(&output.stderr);
    use std::io::Write as _;
    let appended = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(log)
        .and_then(|mut f| f.write_all(&text));
    appended.map_err(|e| SuiteError::Io(format!("writing {}: {e}", log.display())))?;
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        let tail: Vec<&str> = stderr.lines().rev().take(5).collect();
        return Err(SuiteError::Invalid(format!(
            "{line} failed ({}): {}",
            output.status,
            tail.into_iter().rev().collect::<Vec<_>>().join(" / ")
        )));
    }
    Ok(())
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// The recording of `rod` in pipeline directory `dir`.
fn recording(dir: &Path, rod: &str) -> PathBuf {
    dir.join(format!("free_holding_obj{rod}.mcap"))
}

/// The expert of `rod` in pipeline directory `dir`.
fn expert(dir: &Path, rod: &str) -> PathBuf {
    dir.join(format!("expert_obj{rod}"))
}

/// The suite as pipeline `k` runs it: its own arm, checkpoints and recordings, and trial seeds
/// of its own (the suite's seed + 1000 k).
pub fn pipeline_suite(suite: &Suite, dir: &Path, k: usize, shortened: Shortened) -> Suite {
    let mut s = suite.clone();
    s.arm = dir.join("tuning").join("arm.toml");
    s.gating = dir.join("gating");
    s.empty_hand_expert = None;
    s.seed = suite.seed + 1000 * k as u64;
    if let Some(t) = &mut s.tracking {
        t.expert = expert(dir, &t.object);
        if let Some(n) = shortened.trials {
            t.trials = n;
        }
    }
    for g in &mut s.grasps {
        g.features_from = Some(recording(dir, &g.object));
        if let Some(n) = shortened.trials {
            g.trials = n;
        }
    }
    s
}

/// Runs pipeline `k` in `dir` (made afresh): gains, recordings, training, the suite; returns
/// the suite's part.
pub fn run_pipeline(
    suite: &Suite,
    replication: &Replication,
    programs: &Programs,
    k: usize,
    dir: &Path,
    shortened: Shortened,
    progress: &(dyn Fn(&str) + Sync),
) -> SuiteResult<SuitePart> {
    if dir.exists() {
        std::fs::remove_dir_all(dir)
            .map_err(|e| SuiteError::Io(format!("clearing {}: {e}", dir.display())))?;
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| SuiteError::Io(format!("creating {}: {e}", dir.display())))?;
    let log = dir.join("pipeline.log");
    let seed = replication.seed + k as u64;
    let say = |what: &str| progress(&format!("pipeline {k} (seed {seed}): {what}"));
    let seconds = shortened
        .record_seconds
        .unwrap_or(replication.record_seconds);
    let rods: Vec<(String, f64)> = replication
        .rods
        .iter()
        .map(|r| (r.clone(), seconds))
        .chain(std::iter::once((
            "decoy".to_string(),
            replication.decoy_seconds.min(seconds),
        )))
        .collect();
    for (i, (rod, secs)) in rods.iter().enumerate() {
        say(&format!("recording rod {rod}"));
        run_program(
            &programs.perceive,
            &[
                "record".into(),
                "--scenario".into(),
                s(&replication.record_scenario),
                "--arm".into(),
                s(&replication.arm),
                "--object".into(),
                rod.clone(),
                "--seed".into(),
                (100 * seed + i as u64).to_string(),
                "--seconds".into(),
                secs.to_string(),
                "-o".into(),
                s(&recording(dir, rod)),
            ],
            &log,
        )?;
    }
    for rod in &replication.rods {
        say(&format!("training the expert of rod {rod}"));
        run_program(
            &programs.train,
            &[
                "expert".into(),
                "--config".into(),
                s(&replication.expert_config),
                "--seed".into(),
                seed.to_string(),
                "--dataset".into(),
                s(&recording(dir, rod)),
                "--out".into(),
                s(&expert(dir, rod)),
            ],
            &log,
        )?;
    }
    say("training the gate");
    let mut gate = vec![
        "gating".to_string(),
        "--config".into(),
        s(&replication.gating_config),
        "--seed".into(),
        seed.to_string(),
        "--out".into(),
        s(&dir.join("gating")),
        "--expert".into(),
    ];
    gate.extend(replication.gate_rods.iter().map(|r| s(&expert(dir, r))));
    gate.push("--dataset".into());
    gate.extend(replication.gate_rods.iter().map(|r| s(&recording(dir, r))));
    run_program(&programs.train, &gate, &log)?;
    say("gains");
    let mut tune = replication.tune.clone();
    tune.extend([
        "--arm".into(),
        s(&replication.arm),
        "--seed".into(),
        seed.to_string(),
        "-o".into(),
        s(&dir.join("tuning")),
    ]);
    run_program(
        &programs.perceive,
        &[vec!["tune".to_string()], tune].concat(),
        &log,
    )?;
    say("Experiments 1-4");
    let ours = pipeline_suite(suite, dir, k, shortened);
    let config = perceive::sim::ArmConfig::load(&ours.arm)?;
    crate::suite::run_suite(&ours, &config, Shard::WHOLE, &|m| say(m))
}

/// Writes pipeline `k` of `count`'s part into `work/parts`.
pub fn write_pipeline(
    work: &Path,
    k: usize,
    count: usize,
    part: &SuitePart,
) -> SuiteResult<PathBuf> {
    Ok(perceive::shard::write_part(
        &work.join("parts"),
        PIPELINE_FORMAT,
        Shard { index: k, count },
        part,
    )?)
}

/// One finding over the pipelines.
#[derive(Debug, Clone, Serialize)]
pub struct ReplicatedFinding {
    /// The rule's id.
    pub id: String,
    /// What the seed found.
    pub claim: String,
    /// The experiment.
    pub experiment: String,
    /// The test of every pipeline (`paired_t`, …).
    pub test: String,
    /// Pipelines in which it holds.
    pub pipelines_holding: usize,
    /// Pipelines it must hold in to replicate.
    pub pipelines_needed: usize,
    /// The primary result: it replicates.
    pub holds: bool,
    /// Pooled over every pipeline's trials (secondary): two-sided p.
    pub p: Option<f64>,
    /// Pooled, Holm-corrected over the suite's findings.
    pub p_holm: Option<f64>,
    /// Pooled d_z.
    pub effect_size: Option<f64>,
    /// Pooled 95 % interval of d_z.
    pub ci95: Option<[f64; 2]>,
    /// Pooled mean difference.
    pub mean_difference: Option<f64>,
    /// Per pipeline: whether it holds, its mean difference, d_z and corrected p.
    pub per_pipeline: Vec<FindingResult>,
}

/// A controller's mean measure in each pipeline.
#[derive(Debug, Clone, Serialize)]
pub struct MeasureSpread {
    /// Experiment.
    pub experiment: String,
    /// Controller.
    pub controller: ControllerKind,
    /// The seed's mean, where it gives one.
    pub seed_mean: Option<f64>,
    /// The pipeline's mean, per pipeline.
    pub means: Vec<f64>,
}

/// The replication's result (`results.json`).
#[derive(Debug, Clone, Serialize)]
pub struct ReplicationReport {
    /// Suite name.
    pub suite: String,
    /// Pipelines K.
    pub pipelines: usize,
    /// The protocol.
    pub protocol: crate::protocol::Protocol,
    /// Per finding, over the pipelines.
    pub findings: Vec<ReplicatedFinding>,
    /// δ and ρ across pipelines.
    pub measures: Vec<MeasureSpread>,
    /// Every pipeline's report.
    #[serde(skip)]
    pub per_pipeline: Vec<SuiteReport>,
    /// Every pipeline's trials together (secondary).
    #[serde(skip)]
    pub pooled: Option<SuiteReport>,
}

/// Every pipeline's trials of each experiment together (their seeds differ by pipeline).
fn pooled_experiments(reports: &[SuiteReport]) -> Vec<ExperimentResult> {
    let Some(first) = reports.first() else {
        return Vec::new();
    };
    let mut pooled = first.experiments.clone();
    for other in &reports[1..] {
        for (p, e) in pooled.iter_mut().zip(&other.experiments) {
            for (pc, ec) in p.controllers.iter_mut().zip(&e.controllers) {
                pc.trials.extend(ec.trials.iter().cloned());
            }
            p.model_fits.extend(e.model_fits.iter().cloned());
        }
    }
    for p in &mut pooled {
        p.controllers = std::mem::take(&mut p.controllers)
            .into_iter()
            .map(|c| crate::suite::summarise(c.controller, c.trials, c.seed, p.target_volts))
            .collect();
        p.learned_vs_pid = crate::suite::learned_vs_pid(&p.controllers);
        p.strip = None;
    }
    pooled
}

/// Decides the replication from every pipeline's part (all K of them, each once).
pub fn decide(parts: &[(String, Shard, SuitePart)]) -> SuiteResult<ReplicationReport> {
    perceive::shard::check_complete(parts.iter().map(|(n, s, _)| (n.as_str(), *s)))?;
    let mut ordered: Vec<&(String, Shard, SuitePart)> = parts.iter().collect();
    ordered.sort_by_key(|(_, s, _)| s.index);
    let mut reports = Vec::new();
    for (name, _, part) in &ordered {
        let (suite, protocol, experiments) =
            crate::suite::assemble(&[(name.clone(), Shard::WHOLE, part.clone())])?;
        reports.push(SuiteReport::decide(suite, protocol, experiments)?);
    }
    let first = reports
        .first()
        .ok_or_else(|| SuiteError::Invalid("no pipelines to decide".into()))?;
    if reports
        .iter()
        .any(|r| r.suite != first.suite || r.protocol != first.protocol)
    {
        return Err(SuiteError::Invalid(
            "the pipelines ran different suites or protocols".into(),
        ));
    }
    let protocol = first.protocol.clone();
    let k = reports.len();
    let needed = protocol.pipelines_needed(k);
    let mut pooled = SuiteReport::decide(
        first.suite.clone(),
        protocol.clone(),
        pooled_experiments(&reports),
    )?;
    pooled.pipelines = k;
    let findings = pooled
        .findings
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let per: Vec<FindingResult> = reports.iter().map(|r| r.findings[i].clone()).collect();
            let holding = per.iter().filter(|p| p.holds).count();
            ReplicatedFinding {
                id: f.id.clone(),
                claim: f.claim.clone(),
                experiment: f.experiment.clone(),
                test: f.test.clone(),
                pipelines_holding: holding,
                pipelines_needed: needed,
                holds: holding >= needed,
                p: f.p,
                p_holm: f.p_holm,
                effect_size: f.effect_size,
                ci95: f.ci95,
                mean_difference: f.mean_difference,
                per_pipeline: per,
            }
        })
        .collect();
    let mut measures = Vec::new();
    for (e, exp) in first.experiments.iter().enumerate() {
        for (c, ctrl) in exp.controllers.iter().enumerate() {
            measures.push(MeasureSpread {
                experiment: exp.name.clone(),
                controller: ctrl.controller,
                seed_mean: ctrl.seed.map(|s| s.mean),
                means: reports
                    .iter()
                    .filter_map(|r| r.experiments[e].controllers[c].sample.map(|s| s.mean))
                    .collect(),
            });
        }
    }
    Ok(ReplicationReport {
        suite: first.suite.clone(),
        pipelines: k,
        protocol,
        findings,
        measures,
        per_pipeline: reports,
        pooled: Some(pooled),
    })
}
