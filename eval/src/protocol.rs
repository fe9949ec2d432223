//! The replication's protocol, written in the suite file before its runs (`[protocol]` and
//! its `[[protocol.finding]]` rules): the significance level and the correction over the
//! suite's findings, the fraction of independent pipelines in which a finding must hold to
//! replicate, the signal that tells VDNN the hand has closed, and per finding its decision
//! rule. [`evaluate`] applies the rules to a suite's results; nothing in it looks at which
//! rule gives the seed's answer.
//!
//! A rule is one of
//! - `paired_t`: the learned controller against PID on trials that share a seed (same
//!   calibration offsets, noise and trajectory), of the measure itself or of its distance to
//!   the target; holds when the Holm-corrected two-sided p is below α and the mean difference
//!   (learned − PID) has the expected sign;
//! - `one_sample_t`: one controller's measure against the experiment's target, same decision;
//! - `fit_paired_t`: the learned models' validation fit against the physics model's (seed
//!   5.2.2), per joint of every model the suite runs, on Fisher's z of Pearson r (network −
//!   physics); same decision.

use serde::{Deserialize, Serialize};

use perceive::robot::GraspSignal;

use crate::stats::{against_target, holm, paired, EffectTest};
use crate::suite::{ControllerKind, ExperimentResult, SuiteError, SuiteResult};

/// The protocol of a suite.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Protocol {
    /// When and on what grounds it was fixed (for the report).
    #[serde(default)]
    pub fixed: String,
    /// Significance level of every rule (two-sided).
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// The correction over the suite's findings.
    #[serde(default)]
    pub correction: Correction,
    /// A finding replicates when it holds in at least this fraction of the pipelines.
    #[serde(default = "default_fraction")]
    pub replicate_fraction: f64,
    /// The signal VDNN reads to know the hand has closed.
    #[serde(default)]
    pub grasp_signal: GraspSignal,
    /// The fraction of the hand's upper limit at which the hand counts as closed.
    #[serde(default = "default_closed")]
    pub grasp_closed_fraction: f64,
    /// The findings and their rules.
    #[serde(default, rename = "finding")]
    pub findings: Vec<FindingRule>,
}

fn default_alpha() -> f64 {
    0.05
}

fn default_fraction() -> f64 {
    2.0 / 3.0
}

fn default_closed() -> f64 {
    0.8
}

impl Default for Protocol {
    fn default() -> Self {
        Self {
            fixed: String::new(),
            alpha: default_alpha(),
            correction: Correction::default(),
            replicate_fraction: default_fraction(),
            grasp_signal: GraspSignal::default(),
            grasp_closed_fraction: default_closed(),
            findings: Vec::new(),
        }
    }
}

/// The correction for testing several findings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Correction {
    /// Holm's step-down over the suite's findings.
    #[default]
    Holm,
    /// None (each finding at α).
    None,
}

/// A finding's test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RuleTest {
    /// Learned − PID on trials that share a seed.
    PairedT,
    /// One controller against the target.
    OneSampleT,
    /// The network's fit against the physics model's, per joint.
    FitPairedT,
}

impl RuleTest {
    /// The name `results.json` gives it.
    pub fn name(self) -> &'static str {
        match self {
            RuleTest::PairedT => "paired_t",
            RuleTest::OneSampleT => "one_sample_t",
            RuleTest::FitPairedT => "fit_paired_t",
        }
    }
}

/// What a rule compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// The dependent measure (δ or ρ).
    #[default]
    Measure,
    /// |δ − target|.
    DistanceToTarget,
}

/// The sign the mean difference must have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Expect {
    /// Below zero (learned lower than PID; the measure below the target).
    Negative,
    /// Above zero.
    Positive,
}

/// Which controller a one-sample rule tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// PID.
    Pid,
    /// The learned controller (VDNN, DNN CT).
    #[default]
    Learned,
}

/// One finding and its decision rule.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FindingRule {
    /// Short name (`results.json`).
    pub id: String,
    /// What the seed found.
    pub claim: String,
    /// The experiment's name in the suite (not read by `fit_paired_t`).
    #[serde(default)]
    pub experiment: String,
    /// The test.
    pub test: RuleTest,
    /// What it compares.
    #[serde(default)]
    pub of: Quantity,
    /// For `one_sample_t`, the controller.
    #[serde(default)]
    pub controller: Side,
    /// The sign the mean difference must have.
    pub expect: Expect,
}

/// A finding decided on one suite run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FindingResult {
    /// The rule's id.
    pub id: String,
    /// What the seed found.
    pub claim: String,
    /// The experiment.
    pub experiment: String,
    /// `paired_t`, `one_sample_t` or `fit_paired_t`.
    pub test: String,
    /// Pairs (or values) tested.
    pub n: usize,
    /// Mean difference (learned − PID; measure − target; z network − z physics).
    pub mean_difference: Option<f64>,
    /// t.
    pub t: Option<f64>,
    /// Two-sided p.
    pub p: Option<f64>,
    /// p after the suite's correction.
    pub p_holm: Option<f64>,
    /// Cohen's d_z.
    pub effect_size: Option<f64>,
    /// 95 % confidence interval of d_z.
    pub ci95: Option<[f64; 2]>,
    /// Whether the rule holds.
    pub holds: bool,
}

impl FindingRule {
    /// The rule's test on PID's and the learned controller's measures of trials that share a
    /// seed (`pid[k]` and `learned[k]`), against `target` where the rule needs one.
    pub fn test_on(&self, pid: &[f64], learned: &[f64], target: Option<f64>) -> Option<EffectTest> {
        let of = |v: &[f64]| -> Option<Vec<f64>> {
            match self.of {
                Quantity::Measure => Some(v.to_vec()),
                Quantity::DistanceToTarget => {
                    let t = target?;
                    Some(v.iter().map(|x| (x - t).abs()).collect())
                }
            }
        };
        match self.test {
            RuleTest::PairedT => paired(&of(learned)?, &of(pid)?),
            RuleTest::OneSampleT => {
                let values = match self.controller {
                    Side::Pid => pid,
                    Side::Learned => learned,
                };
                against_target(values, target?)
            }
            RuleTest::FitPairedT => None,
        }
    }

    /// Whether a test decides the finding: corrected p below `alpha` and the mean difference
    /// of the expected sign.
    pub fn decide(
        &self,
        effect: Option<&EffectTest>,
        p_corrected: Option<f64>,
        alpha: f64,
    ) -> bool {
        let (Some(e), Some(p)) = (effect, p_corrected) else {
            return false;
        };
        let sign = match self.expect {
            Expect::Negative => e.mean_difference < 0.0,
            Expect::Positive => e.mean_difference > 0.0,
        };
        p < alpha && sign
    }
}

/// Fisher's z of a correlation, `atanh r`; `None` outside (−1, 1).
fn fisher_z(r: f64) -> Option<f64> {
    (r.is_finite() && r.abs() < 1.0).then(|| r.atanh())
}

/// Network − physics Fisher z per joint over the distinct models of `experiments`.
fn fit_differences(experiments: &[ExperimentResult]) -> Vec<f64> {
    let mut seen = std::collections::BTreeSet::new();
    let mut out = Vec::new();
    for fit in experiments.iter().flat_map(|e| &e.model_fits) {
        if !seen.insert(fit.checkpoint.clone()) {
            continue;
        }
        for (n, p) in fit.network_r_joints.iter().zip(&fit.physics_r_joints) {
            // a joint that does not move in the validation data has r = 0 for both
            if *n == 0.0 && *p == 0.0 {
                continue;
            }
            if let (Some(n), Some(p)) = (fisher_z(*n), fisher_z(*p)) {
                out.push(n - p);
            }
        }
    }
    out
}

/// Each trial's measure per controller of `e`, PID's and the learned controller's, paired by
/// seed; an error when their seeds differ.
fn paired_measures(e: &ExperimentResult) -> SuiteResult<(Vec<f64>, Vec<f64>)> {
    let of = |pid: bool| {
        e.controllers
            .iter()
            .find(|c| (c.controller == ControllerKind::Pid) == pid)
            .map(|c| {
                let mut t: Vec<(u64, f64)> = c.trials.iter().map(|t| (t.seed, t.measure)).collect();
                t.sort_by_key(|x| x.0);
                t
            })
            .unwrap_or_default()
    };
    let (pid, learned) = (of(true), of(false));
    if pid.iter().map(|x| x.0).ne(learned.iter().map(|x| x.0)) {
        return Err(SuiteError::Invalid(format!(
            "{}: PID's and the learned controller's trials do not share their seeds, so they \
             cannot be paired",
            e.name
        )));
    }
    // A pair one of whose trials failed (the arm blew up) has no difference to test.
    Ok(pid
        .into_iter()
        .zip(learned)
        .filter(|(a, b)| a.1.is_finite() && b.1.is_finite())
        .map(|(a, b)| (a.1, b.1))
        .unzip())
}

impl Protocol {
    /// Checks the numbers and that every rule names an experiment of `experiments` (the
    /// suite's names), once per id.
    pub fn validate(&self, experiments: &[&str]) -> Result<(), String> {
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            return Err(format!("alpha {} must be in (0, 1)", self.alpha));
        }
        if !(self.replicate_fraction > 0.0 && self.replicate_fraction <= 1.0) {
            return Err(format!(
                "replicate_fraction {} must be in (0, 1]",
                self.replicate_fraction
            ));
        }
        if !(self.grasp_closed_fraction > 0.0 && self.grasp_closed_fraction <= 1.0) {
            return Err(format!(
                "grasp_closed_fraction {} must be in (0, 1]",
                self.grasp_closed_fraction
            ));
        }
        let mut ids = std::collections::BTreeSet::new();
        for f in &self.findings {
            if !ids.insert(f.id.as_str()) {
                return Err(format!("finding {:?} is given twice", f.id));
            }
            if f.test != RuleTest::FitPairedT && !experiments.contains(&f.experiment.as_str()) {
                return Err(format!(
                    "finding {:?}: the suite has no experiment {:?} (it has {experiments:?})",
                    f.id, f.experiment
                ));
            }
        }
        Ok(())
    }

    /// The pipelines of `k` in which a finding must hold to replicate: the fraction of `k`
    /// rounded up, the fraction read to five places (0.66667 of 3 is 2).
    pub fn pipelines_needed(&self, k: usize) -> usize {
        ((self.replicate_fraction * k as f64) - 1e-4)
            .ceil()
            .max(1.0) as usize
    }

    /// Every finding's rule on `experiments`, corrected over the suite's findings.
    pub fn evaluate(&self, experiments: &[ExperimentResult]) -> SuiteResult<Vec<FindingResult>> {
        let mut tests = Vec::new();
        for rule in &self.findings {
            let effect = match rule.test {
                RuleTest::FitPairedT => {
                    crate::stats::against_target(&fit_differences(experiments), 0.0)
                }
                _ => {
                    let e = experiments
                        .iter()
                        .find(|e| e.name == rule.experiment)
                        .ok_or_else(|| {
                            SuiteError::Invalid(format!(
                                "finding {:?}: no experiment {:?} in the results",
                                rule.id, rule.experiment
                            ))
                        })?;
                    let (pid, learned) = paired_measures(e)?;
                    rule.test_on(&pid, &learned, e.target_volts)
                }
            };
            tests.push(effect);
        }
        let p: Vec<f64> = tests
            .iter()
            .map(|t| t.map_or(f64::NAN, |t| t.test.p))
            .collect();
        let corrected = match self.correction {
            Correction::Holm => holm(&p),
            Correction::None => p.clone(),
        };
        Ok(self
            .findings
            .iter()
            .zip(tests.iter().zip(&corrected))
            .map(|(rule, (effect, &pc))| {
                let p_holm = effect.map(|_| pc);
                FindingResult {
                    id: rule.id.clone(),
                    claim: rule.claim.clone(),
                    experiment: rule.experiment.clone(),
                    test: rule.test.name().to_string(),
                    n: effect.map_or(0, |e| e.n),
                    mean_difference: effect.map(|e| e.mean_difference),
                    t: effect.map(|e| e.test.t),
                    p: effect.map(|e| e.test.p),
                    p_holm,
                    effect_size: effect.map(|e| e.d_z),
                    ci95: effect.map(|e| e.ci95),
                    holds: rule.decide(effect.as_ref(), p_holm, self.alpha),
                }
            })
            .collect())
    }
}
