//! PID gains by grid search (seed 5.2.3): minimise the tracking error ρ of (5.14), with the
//! delay penalty α, joint by joint: each joint's grid is searched with the other joints at
//! their best so far, over seeded trials of one scenario with each training rod. `perceive
//! tune` runs it and writes the tuned arm configuration.
//!
//! The search is sequential over joints, so a sharded run ([`crate::shard`]) goes joint by
//! joint: each joint's grid points are split over the shards ([`score_points`]) and a merge
//! picks the best ([`choose`]) before the next joint's shards start.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::scenario::{run_scenario_observed, Scenario};
use super::ExperimentError;
use crate::objects::Rod;
use crate::robot::{PidGains, Robot};
use crate::sim::{ArmConfig, PneumaticArm, SimError};

/// What to search.
#[derive(Debug, Clone)]
pub struct GainGrid {
    /// Values of k_p.
    pub kp: Vec<f64>,
    /// Values of k_i.
    pub ki: Vec<f64>,
    /// Values of k_d.
    pub kd: Vec<f64>,
    /// Delay penalty α of (5.14), per control period.
    pub alpha: f64,
    /// Longest delay tried (control periods).
    pub max_delay: usize,
    /// Rows left out at the start of each trial (the arm leaving its rest pose).
    pub skip_rows: usize,
    /// Seed of the first trial; the trial with rod k uses seed + k.
    pub seed: u64,
}

/// One joint's outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointGains {
    /// Joint.
    pub joint: String,
    /// Gains before the search.
    pub before: PidGains,
    /// Gains chosen.
    pub after: PidGains,
    /// ρ before (infinite, written as null, when a trial blew up).
    #[serde(deserialize_with = "null_as_infinity")]
    pub rho_before: f64,
    /// ρ after.
    #[serde(deserialize_with = "null_as_infinity")]
    pub rho_after: f64,
    /// The delay s of (5.14) at the chosen gains (control periods).
    pub delay_after: usize,
}

/// Reads a ρ written by serde_json, which writes an infinite one as null.
fn null_as_infinity<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v: Option<f64> = Deserialize::deserialize(d)?;
    Ok(v.unwrap_or(f64::INFINITY))
}

/// A score of (5.14): ρ (`None` when a trial blew up: infinite) and its delay.
pub type Score = (Option<f64>, usize);

fn score_of((rho, delay): (f64, usize)) -> Score {
    (rho.is_finite().then_some(rho), delay)
}

/// ρ of joint `j` averaged over `rods`; infinity if a trial fails (a blow-up).
fn objective(
    config: &ArmConfig,
    scenario: &Scenario,
    rods: &[Rod],
    j: usize,
    grid: &GainGrid,
) -> (f64, usize) {
    let mut total = 0.0;
    let mut delay = 0;
    for (k, r) in rods.iter().enumerate() {
        let seed = grid.seed + k as u64;
        let Ok(mut arm) = PneumaticArm::new(config.clone(), seed) else {
            return (f64::INFINITY, 0);
        };
        let trace = run_scenario_observed(
            &mut arm,
            scenario,
            Some(r.clone()),
            seed,
            |_| {},
            |_| Ok::<(), SimError>(()),
        );
        let rho = trace
            .ok()
            .and_then(|t| t.tracking_error_of(&[j], grid.skip_rows, grid.alpha, grid.max_delay));
        match rho {
            Some((rho, s)) if rho.is_finite() => {
                total += rho;
                delay = delay.max(s);
            }
            _ => return (f64::INFINITY, 0),
        }
    }
    (total / rods.len() as f64, delay)
}

/// The grid's points (k_p, k_i, k_d) in search order.
pub fn grid_points(grid: &GainGrid) -> Vec<(f64, f64, f64)> {
    let mut points = Vec::new();
    for &kp in &grid.kp {
        for &ki in &grid.ki {
            for &kd in &grid.kd {
                points.push((kp, ki, kd));
            }
        }
    }
    points
}

fn bad_grid(reason: String) -> SimError {
    SimError::Config {
        what: "gain grid".into(),
        reason,
    }
}

/// Checks the grid and the rods.
pub fn check_grid(grid: &GainGrid, rods: &[Rod]) -> Result<(), SimError> {
    for (name, values) in [("kp", &grid.kp), ("ki", &grid.ki), ("kd", &grid.kd)] {
        if values.is_empty() || values.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(bad_grid(format!(
                "{name} {values:?} needs finite values of at least 0"
            )));
        }
    }
    if rods.is_empty() || !(grid.alpha.is_finite() && grid.alpha >= 0.0) {
        return Err(bad_grid("needs rods and a finite α of at least 0".into()));
    }
    Ok(())
}

/// The arm's joint names in search order.
pub fn joint_names(config: &ArmConfig) -> Result<Vec<String>, SimError> {
    Ok(PneumaticArm::new(config.clone(), 0)?.joint_names().to_vec())
}

/// The `[[joint]]` entry of joint `name`.
fn entry_of(config: &ArmConfig, name: &str) -> Result<usize, SimError> {
    config
        .joint
        .iter()
        .position(|c| c.name == name)
        .ok_or_else(|| bad_grid(format!("joint {name:?} has no [[joint]] entry")))
}

/// Joint `j`'s name, its `[[joint]]` entry and its gains in `config`.
fn joint_at(config: &ArmConfig, j: usize) -> Result<(String, usize, PidGains), SimError> {
    let name = joint_names(config)?
        .into_iter()
        .nth(j)
        .ok_or_else(|| bad_grid(format!("the arm has no joint {j}")))?;
    let entry = entry_of(config, &name)?;
    let before = config.joint[entry].pid;
    Ok((name, entry, before))
}

/// Joint `j`'s score with its `[[joint]]` entry's gains set to `(kp, ki, kd)` and the rest of
/// its PID as `before`, the other joints as in `config`.
fn score_with(
    config: &ArmConfig,
    scenario: &Scenario,
    rods: &[Rod],
    (j, entry, before): (usize, usize, PidGains),
    (kp, ki, kd): (f64, f64, f64),
    grid: &GainGrid,
) -> Score {
    let mut trial = config.clone();
    trial.joint[entry].pid = PidGains {
        kp,
        ki,
        kd,
        ..before
    };
    score_of(objective(&trial, scenario, rods, j, grid))
}

/// Joint `j`'s score at `config`'s gains, and at each grid point of `indices` (into
/// [`grid_points`]) with the other joints as in `config`; `progress` is called per point.
pub fn score_points(
    config: &ArmConfig,
    scenario: &Scenario,
    rods: &[Rod],
    j: usize,
    grid: &GainGrid,
    indices: &[usize],
    progress: &(dyn Fn() + Sync),
) -> Result<(Score, Vec<(usize, Score)>), SimError> {
    let (_, entry, before) = joint_at(config, j)?;
    let points = grid_points(grid);
    let at_before = score_of(objective(config, scenario, rods, j, grid));
    let scored = indices
        .par_iter()
        .map(|&p| {
            let score = score_with(config, scenario, rods, (j, entry, before), points[p], grid);
            progress();
            (p, score)
        })
        .collect();
    Ok((at_before, scored))
}

/// Sets joint `j`'s gains in `config` to the best of `scored` (every grid point, in point
/// order), keeping the current gains when no point beats `at_before`; returns the outcome.
pub fn choose(
    config: &mut ArmConfig,
    j: usize,
    grid: &GainGrid,
    at_before: Score,
    scored: &[(usize, Score)],
) -> Result<JointGains, SimError> {
    let (name, entry, before) = joint_at(config, j)?;
    let points = grid_points(grid);
    let rho = |s: Score| s.0.unwrap_or(f64::INFINITY);
    let mut best = (at_before, before);
    for &(p, score) in scored {
        if rho(score) < rho(best.0) {
            let (kp, ki, kd) = points[p];
            best = (
                score,
                PidGains {
                    kp,
                    ki,
                    kd,
                    ..before
                },
            );
        }
    }
    config.joint[entry].pid = best.1;
    Ok(JointGains {
        joint: name.clone(),
        before,
        after: best.1,
        rho_before: rho(at_before),
        rho_after: rho(best.0),
        delay_after: best.0 .1,
    })
}

/// Searches `grid` joint by joint from `config`'s gains; returns the tuned configuration and
/// each joint's outcome. `progress` is called once per grid point tried.
pub fn search_gains(
    config: &ArmConfig,
    scenario: &Scenario,
    rods: &[Rod],
    grid: &GainGrid,
    progress: &(dyn Fn() + Sync),
) -> Result<(ArmConfig, Vec<JointGains>), SimError> {
    check_grid(grid, rods)?;
    let mut config = config.clone();
    let all: Vec<usize> = (0..grid_points(grid).len()).collect();
    let mut results = Vec::new();
    for j in 0..joint_names(&config)?.len() {
        let (at_before, scored) = score_points(&config, scenario, rods, j, grid, &all, progress)?;
        results.push(choose(&mut config, j, grid, at_before, &scored)?);
    }
    Ok((config, results))
}

/// The `format` of the part files of a sharded search ([`crate::shard`]).
pub const PART_FORMAT: &str = "perceive tune part 1";

/// What a sharded search was asked: every part and stage of one search carries the same.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneSettings {
    /// The arm configuration file the search starts from, as given.
    pub arm: String,
    /// The scenario file, as given.
    pub scenario: String,
    /// The rods' labels.
    pub objects: Vec<String>,
    /// Values of k_p.
    pub kp: Vec<f64>,
    /// Values of k_i.
    pub ki: Vec<f64>,
    /// Values of k_d.
    pub kd: Vec<f64>,
    /// Delay penalty α.
    pub alpha: f64,
    /// Longest delay tried.
    pub max_delay: usize,
    /// Seed of the trials.
    pub seed: u64,
}

impl TuneSettings {
    /// The grid these settings search, scoring each trial from 1 s on (the first second is
    /// the arm leaving its rest pose).
    pub fn grid(&self) -> GainGrid {
        GainGrid {
            kp: self.kp.clone(),
            ki: self.ki.clone(),
            kd: self.kd.clone(),
            alpha: self.alpha,
            max_delay: self.max_delay,
            skip_rows: 100,
            seed: self.seed,
        }
    }
}

/// Where a search stands after its first joints: the configuration with their gains chosen
/// and their outcomes. A merge of joint j's parts writes the stage that joint j + 1's shards
/// start from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneStage {
    /// The search.
    pub settings: TuneSettings,
    /// The arm with the gains chosen so far.
    pub config: ArmConfig,
    /// The outcomes of joints 0..results.len().
    pub results: Vec<JointGains>,
}

/// One shard's share of one joint's grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TunePart {
    /// The stage the shard started from (its next joint is the one scored).
    pub stage: TuneStage,
    /// The joint's score at the stage's gains.
    pub at_before: Score,
    /// (grid point, score) of this shard's points.
    pub scored: Vec<(usize, Score)>,
}

/// The stage after the joint the parts score, from every shard's part (each with the name it
/// was read from). Parts of different searches or stages, a missing or repeated shard and a
/// grid point missing or scored twice are errors naming the part.
pub fn merge_parts(
    parts: &[(String, crate::shard::Shard, TunePart)],
) -> Result<TuneStage, ExperimentError> {
    crate::shard::check_complete(parts.iter().map(|(name, shard, _)| (name.as_str(), *shard)))?;
    let (first_name, _, first) = parts
        .first()
        .ok_or_else(|| ExperimentError::Parts("no parts to merge".into()))?;
    let grid = first.stage.settings.grid();
    let n = grid_points(&grid).len();
    let mut scored: Vec<Option<Score>> = vec![None; n];
    for (name, _, part) in parts {
        if !(part.stage == first.stage && part.at_before == first.at_before) {
            return Err(ExperimentError::Parts(format!(
                "{name} belongs to another search or joint than {first_name} (its settings, stage \
             or starting gains differ)"
            )));
        }
        for &(p, score) in &part.scored {
            let slot = scored.get_mut(p).ok_or_else(|| {
                ExperimentError::Parts(format!("{name}: grid point {p} is out of range"))
            })?;
            if slot.is_some() {
                return Err(ExperimentError::Parts(format!(
                    "{name}: grid point {p} is scored twice"
                )));
            }
            if !(score.0.is_none_or(|r| r.is_finite() && r >= 0.0)) {
                return Err(ExperimentError::Parts(format!(
                    "{name}: grid point {p} has a score {:?}",
                    score.0
                )));
            }
            *slot = Some(score);
        }
    }
    let scored: Vec<(usize, Score)> = scored
        .into_iter()
        .enumerate()
        .map(|(p, s)| {
            s.map(|s| (p, s)).ok_or_else(|| {
                ExperimentError::Parts(format!("grid point {p} is in none of the parts"))
            })
        })
        .collect::<Result<_, ExperimentError>>()?;
    let mut stage = first.stage.clone();
    let j = stage.results.len();
    let outcome = choose(&mut stage.config, j, &grid, first.at_before, &scored)?;
    stage.results.push(outcome);
    Ok(stage)
}

/// The seed's procedure (5.2.3), with its hand adaptation written down as a rule: each joint
/// in isolation (the other joints at their starting gains), on three-value geometric grids of
/// k_p, k_i and k_d around a centre, `c / r, c, c · r`. After each round, when the minimum lies
/// at a border of any grid, the grids are centred on it (shifted toward the border minimum,
/// the same ratio); once it is interior, the grids are refined once around it (ratio √r) and
/// the search stops. After `rounds` rounds a minimum still at a border is kept, and reported
/// as such. The joints' chosen gains are combined into the whole arm's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AdaptiveSettings {
    /// Most rounds per joint (the first included).
    pub rounds: usize,
    /// The first rounds' ratio r between neighbouring grid values.
    pub ratio: f64,
    /// Delay penalty α of (5.14), per control period.
    pub alpha: f64,
    /// Longest delay tried (control periods).
    pub max_delay: usize,
    /// Rows left out at the start of each trial.
    pub skip_rows: usize,
    /// Seed of the first trial; the trial with rod k uses seed + k.
    pub seed: u64,
}

/// What one round of a joint's adaptive search tried and decided.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdaptiveRound {
    /// The k_p, k_i and k_d grids.
    pub grids: [[f64; 3]; 3],
    /// The best point of the round.
    pub best: [f64; 3],
    /// Its ρ (infinite, written as null, when every point blew up).
    #[serde(deserialize_with = "null_as_infinity")]
    pub rho: f64,
    /// The gains whose best value lay at a border of their grid.
    pub at_border: Vec<String>,
    /// What followed: "shift", "refine", "stop" or "kept at the border".
    pub step: String,
}

/// One joint's adaptive search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AdaptiveJoint {
    /// The outcome, as a fixed grid reports it.
    pub gains: JointGains,
    /// Its rounds.
    pub rounds: Vec<AdaptiveRound>,
    /// Whether the minimum was interior (false: kept at the border after the last round).
    pub interior: bool,
}

impl AdaptiveSettings {
    fn grid(&self) -> GainGrid {
        GainGrid {
            kp: Vec::new(),
            ki: Vec::new(),
            kd: Vec::new(),
            alpha: self.alpha,
            max_delay: self.max_delay,
            skip_rows: self.skip_rows,
            seed: self.seed,
        }
    }
}

const GAIN_NAMES: [&str; 3] = ["kp", "ki", "kd"];

/// Joint `j`'s adaptive search from `config`'s gains, the other joints as they are there.
fn adaptive_joint(
    config: &ArmConfig,
    scenario: &Scenario,
    rods: &[Rod],
    j: usize,
    settings: &AdaptiveSettings,
    progress: &(dyn Fn() + Sync),
) -> Result<AdaptiveJoint, SimError> {
    let (name, entry, before) = joint_at(config, j)?;
    let start = [before.kp, before.ki, before.kd];
    if let Some(g) = start.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(bad_grid(format!(
            "{name}: the adaptive search scales the starting gains, and {} is {}",
            GAIN_NAMES[g], start[g]
        )));
    }
    let grid = settings.grid();
    let at_before = score_of(objective(config, scenario, rods, j, &grid));
    let rho = |s: Score| s.0.unwrap_or(f64::INFINITY);
    let mut cache: Vec<([f64; 3], Score)> = vec![(start, at_before)];
    let (mut centre, mut ratio, mut refined) = (start, settings.ratio, false);
    let mut rounds = Vec::new();
    let mut interior = false;
    for round in 0..settings.rounds {
        let grids = centre.map(|c| [c / ratio, c, c * ratio]);
        let points: Vec<[f64; 3]> = grid_points(&GainGrid {
            kp: grids[0].to_vec(),
            ki: grids[1].to_vec(),
            kd: grids[2].to_vec(),
            ..grid.clone()
        })
        .into_iter()
        .map(|(kp, ki, kd)| [kp, ki, kd])
        .collect();
        let known = |cache: &[([f64; 3], Score)], p: &[f64; 3]| {
            cache.iter().find(|(q, _)| q == p).map(|(_, s)| *s)
        };
        let new: Vec<[f64; 3]> = points
            .iter()
            .filter(|p| known(&cache, p).is_none())
            .copied()
            .collect();
        let scored: Vec<([f64; 3], Score)> = new
            .par_iter()
            .map(|&[kp, ki, kd]| {
                let at = (j, entry, before);
                let score = score_with(config, scenario, rods, at, (kp, ki, kd), &grid);
                progress();
                ([kp, ki, kd], score)
            })
            .collect();
        cache.extend(scored);
        let (best, best_score) = points
            .iter()
            .map(|p| (*p, known(&cache, p).unwrap_or((None, 0))))
            .fold(None, |acc: Option<([f64; 3], Score)>, (p, s)| match acc {
                Some((_, b)) if rho(b) <= rho(s) => acc,
                _ => Some((p, s)),
            })
            .ok_or_else(|| bad_grid("an empty grid".into()))?;
        let at_border: Vec<String> = (0..3)
            .filter(|&g| best[g] != grids[g][1])
            .map(|g| GAIN_NAMES[g].to_string())
            .collect();
        let last = round + 1 == settings.rounds;
        let step = if !at_border.is_empty() && !refined {
            if last {
                "kept at the border"
            } else {
                "shift"
            }
        } else if !refined && !last {
            "refine"
        } else {
            interior = true;
            "stop"
        };
        rounds.push(AdaptiveRound {
            grids,
            best,
            rho: rho(best_score),
            at_border,
            step: step.to_string(),
        });
        match step {
            "shift" => centre = best,
            "refine" => {
                centre = best;
                ratio = ratio.sqrt();
                refined = true;
            }
            _ => break,
        }
    }
    // The best point seen, if it beats the starting gains.
    let (best, best_score) = cache.iter().fold((start, at_before), |(p, s), (q, t)| {
        if rho(*t) < rho(s) {
            (*q, *t)
        } else {
            (p, s)
        }
    });
    let after = PidGains {
        kp: best[0],
        ki: best[1],
        kd: best[2],
        ..before
    };
    Ok(AdaptiveJoint {
        gains: JointGains {
            joint: name.clone(),
            before,
            after,
            rho_before: rho(at_before),
            rho_after: rho(best_score),
            delay_after: best_score.1,
        },
        rounds,
        interior,
    })
}

/// The seed's gain search ([`AdaptiveSettings`]): every joint in isolation from `config`'s
/// gains, then the chosen gains together; returns the tuned configuration and each joint's
/// search. `progress` is called once per point scored.
pub fn adaptive_search(
    config: &ArmConfig,
    scenario: &Scenario,
    rods: &[Rod],
    settings: &AdaptiveSettings,
    progress: &(dyn Fn() + Sync),
) -> Result<(ArmConfig, Vec<AdaptiveJoint>), SimError> {
    if rods.is_empty() || !(settings.alpha.is_finite() && settings.alpha >= 0.0) {
        return Err(bad_grid("needs rods and a finite α of at least 0".into()));
    }
    if !(settings.ratio.is_finite() && settings.ratio > 1.0) || settings.rounds == 0 {
        return Err(bad_grid(format!(
            "the adaptive search needs a ratio above 1 (got {}) and at least one round",
            settings.ratio
        )));
    }
    let joints = joint_names(config)?.len();
    let results: Vec<AdaptiveJoint> = (0..joints)
        .into_par_iter()
        .map(|j| adaptive_joint(config, scenario, rods, j, settings, progress))
        .collect::<Result<_, _>>()?;
    let mut tuned = config.clone();
    for r in &results {
        let entry = entry_of(&tuned, &r.gains.joint)?;
        tuned.joint[entry].pid = r.gains.after;
    }
    Ok((tuned, results))
}
