//! The salience of movies by camera speed and policy (seed Figures 2.3(b) and 2.4) as a run:
//! movies slide a field of view over background images, a camera with time constant τ (2.26)
//! blurs them, and Itti (with flicker), SUN (with temporal features) and EMI (dynamic,
//! 2.22-2.25, and static per frame) rate each movie by its mean salience. `perceive saliency
//! movie` reports it.

use rayon::prelude::*;
use serde::Serialize;

use super::ExperimentError;
use crate::saliency::dynamic::DynamicSettings;
use crate::saliency::itti::{Itti, IttiSettings, ItttNormalization};
use crate::saliency::movie::{
    policy_trajectory, render, standard_path, MovieConfig, MovieRaters, MovieRating, MovieSettings,
    Policy, Trajectory,
};
use crate::saliency::sun::SunModel;
use crate::saliency::{RgbImage, SaliencyError, StaticEmi};

/// Figure 2.3(b) at one speed and time constant.
#[derive(Debug, Serialize)]
pub struct SpeedPoint {
    /// Camera time constant τ (frames).
    pub tau: f64,
    /// Speed α.
    pub alpha: f64,
    /// Mean over backgrounds.
    pub mean: MovieRating,
    /// Per background.
    pub per_background: Vec<MovieRating>,
}

/// Figure 2.4: one policy under one camera condition.
#[derive(Debug, Clone, Serialize)]
pub struct PolicyPoint {
    /// The camera condition (sharp or blur).
    pub condition: &'static str,
    /// Its time constant τ (frames).
    pub tau: f64,
    /// The camera's policy.
    pub policy: Policy,
    /// Mean over backgrounds.
    pub mean: MovieRating,
    /// Per background.
    pub per_background: Vec<MovieRating>,
}

/// Figure 2.4 at one pair of the settings the seed leaves open.
#[derive(Debug, Serialize)]
pub struct SweepPoint {
    /// Dynamic-EMI diffusion q (px²/frame).
    pub diffusion: f32,
    /// Policy speed (px/frame).
    pub policy_speed: f64,
    /// The policies' ratings.
    pub policies: Vec<PolicyPoint>,
}

/// Everything a movie run rated.
#[derive(Debug, Serialize)]
pub struct MovieResults {
    /// The background images.
    pub backgrounds: Vec<String>,
    /// The movie and dynamic-EMI settings.
    pub settings: MovieConfig,
    /// Figure 2.3(b): every speed and time constant.
    pub speed: Vec<SpeedPoint>,
    /// Figure 2.4 at the settings.
    pub policies: Vec<PolicyPoint>,
    /// Figure 2.4 at each pair of the sweep.
    pub policy_sweep: Vec<SweepPoint>,
}

/// What a movie run rates besides the movie settings.
#[derive(Debug, Clone)]
pub struct MovieRun {
    /// Speeds α of Figure 2.3(b).
    pub alpha: Vec<f64>,
    /// Camera time constants τ of Figure 2.3(b) (frames).
    pub tau: Vec<f64>,
    /// Figure 2.4's camera conditions: a name and its τ.
    pub conditions: [(&'static str, f64); 2],
    /// Dynamic-EMI diffusions of the policy sweep (none: no sweep).
    pub sweep_diffusion: Vec<f32>,
    /// Policy speeds of the policy sweep (none: no sweep).
    pub sweep_policy_speed: Vec<f64>,
    /// Itti's normalisation operator.
    pub itti_normalization: ItttNormalization,
}

impl MovieRun {
    /// Movies the run renders and rates per background, for a progress bar.
    pub fn movies_per_background(&self, config: &MovieConfig) -> usize {
        let (speeds, diffusions) = self.grid(config);
        self.tau.len() * self.alpha.len() + 2 * Policy::ALL.len() * speeds.len() * diffusions.len()
    }

    /// Figure 2.4 at the settings is one more point of the sweep's grid: the settings' speed
    /// and diffusion join the swept ones, and every speed's movies are rated once.
    fn grid(&self, config: &MovieConfig) -> (Vec<f64>, Vec<f32>) {
        let mut speeds = self.sweep_policy_speed.clone();
        if !speeds.contains(&config.movie.policy_speed) {
            speeds.push(config.movie.policy_speed);
        }
        let mut diffusions = self.sweep_diffusion.clone();
        if !diffusions.contains(&config.dynamic.diffusion) {
            diffusions.push(config.dynamic.diffusion);
        }
        (speeds, diffusions)
    }
}

/// Rates the movies of `run` over `backgrounds` (named `names`) with SUN's spatial statistics
/// `sun`, whose temporal ones are fitted here on the standard-speed movies; `tick` is called
/// once per movie rated.
pub fn rate_movies(
    config: MovieConfig,
    names: Vec<String>,
    backgrounds: &[RgbImage],
    mut sun: SunModel,
    run: &MovieRun,
    tick: &(dyn Fn() + Sync),
) -> Result<MovieResults, ExperimentError> {
    let movie = &config.movie;
    // SUN's temporal statistics: the standard-speed movies (α = 1, τ = 1)
    let training: Vec<Vec<RgbImage>> = backgrounds
        .par_iter()
        .map(|bg| {
            let frames = render(bg, &standard_path(bg, movie, 1.0), movie, 1.0)?;
            Ok(frames.into_iter().map(|f| f.image).collect())
        })
        .collect::<Result<_, SaliencyError>>()?;
    sun.fit_temporal(&training)?;
    let emi = StaticEmi::new(config.dynamic.emi.clone())?;
    let itti = Itti::new(IttiSettings {
        normalization: run.itti_normalization,
        ..IttiSettings::default()
    });
    let raters = MovieRaters {
        dynamic: config.dynamic.clone(),
        emi: &emi,
        itti: &itti,
        sun: &sun,
    };
    let (sweep_diffusion, sweep_policy_speed) = (&run.sweep_diffusion, &run.sweep_policy_speed);
    let (speeds, diffusions) = run.grid(&config);
    let conditions = run.conditions;
    // per background: the speed grid
    let ratings: Vec<Vec<MovieRating>> = backgrounds
        .par_iter()
        .map(|bg| {
            let mut speed = Vec::new();
            for &tau in &run.tau {
                for &alpha in &run.alpha {
                    let path = standard_path(bg, movie, alpha);
                    speed.push(rate_movie(&raters, bg, &path, movie, tau, tick)?);
                }
            }
            Ok(speed)
        })
        .collect::<Result<_, SaliencyError>>()?;
    let mut speed = Vec::new();
    for (ti, &tau) in run.tau.iter().enumerate() {
        for (ai, &alpha) in run.alpha.iter().enumerate() {
            let k = ti * run.alpha.len() + ai;
            let per: Vec<MovieRating> = ratings.iter().map(|r| r[k]).collect();
            speed.push(SpeedPoint {
                tau,
                alpha,
                mean: mean_rating(&per),
                per_background: per,
            });
        }
    }
    let by_speed: Vec<Vec<Vec<PolicyPoint>>> = speeds
        .iter()
        .map(|&policy_speed| {
            let swept_movie = MovieSettings {
                policy_speed,
                ..movie.clone()
            };
            rate_policies(
                backgrounds,
                &swept_movie,
                &raters,
                &conditions,
                &diffusions,
                tick,
            )
        })
        .collect::<Result<_, SaliencyError>>()?;
    let at = |policy_speed: f64, diffusion: f32| {
        let v = speeds.iter().position(|&x| x == policy_speed).unwrap_or(0);
        let d = diffusions.iter().position(|&x| x == diffusion).unwrap_or(0);
        by_speed[v][d].clone()
    };
    let policies = at(movie.policy_speed, config.dynamic.diffusion);
    let mut policy_sweep = Vec::new();
    for &diffusion in sweep_diffusion {
        for &policy_speed in sweep_policy_speed {
            policy_sweep.push(SweepPoint {
                diffusion,
                policy_speed,
                policies: at(policy_speed, diffusion),
            });
        }
    }
    Ok(MovieResults {
        backgrounds: names,
        settings: config,
        speed,
        policies,
        policy_sweep,
    })
}

/// The mean of ratings over backgrounds.
pub fn mean_rating(v: &[MovieRating]) -> MovieRating {
    let n = v.len().max(1) as f64;
    let sum = |f: fn(&MovieRating) -> f64| v.iter().map(f).sum::<f64>() / n;
    MovieRating {
        emi: sum(|r| r.emi),
        emi_gain: sum(|r| r.emi_gain),
        emi_static: sum(|r| r.emi_static),
        itti: sum(|r| r.itti),
        sun: sum(|r| r.sun),
    }
}

/// Renders and rates one movie over `bg`.
fn rate_movie(
    raters: &MovieRaters,
    bg: &RgbImage,
    trajectory: &Trajectory,
    movie: &MovieSettings,
    tau: f64,
    tick: &(dyn Fn() + Sync),
) -> Result<MovieRating, SaliencyError> {
    let frames = render(bg, trajectory, movie, tau)?;
    let rating = raters.rate(&frames, bg.width, bg.height)?;
    tick();
    Ok(rating)
}

/// Figure 2.4's ratings, every policy under every camera condition averaged over the
/// backgrounds, once per dynamic-EMI diffusion in `diffusions` (the other models, which do
/// not depend on it, rate each movie once).
fn rate_policies(
    backgrounds: &[RgbImage],
    movie: &MovieSettings,
    raters: &MovieRaters,
    conditions: &[(&'static str, f64)],
    diffusions: &[f32],
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<Vec<PolicyPoint>>, SaliencyError> {
    // per background, per movie: one rating per diffusion
    let ratings: Vec<Vec<Vec<MovieRating>>> = backgrounds
        .par_iter()
        .map(|bg| {
            let mut out = Vec::new();
            for &(_, tau) in conditions {
                for policy in Policy::ALL {
                    let path = policy_trajectory(policy, bg, movie);
                    let frames = render(bg, &path, movie, tau)?;
                    let all = raters.rate(&frames, bg.width, bg.height)?;
                    let per_diffusion = diffusions
                        .iter()
                        .map(|&diffusion| {
                            if diffusion == raters.dynamic.diffusion {
                                tick();
                                return Ok(all);
                            }
                            let settings = DynamicSettings {
                                diffusion,
                                ..raters.dynamic.clone()
                            };
                            let (emi, emi_gain) =
                                raters.rate_dynamic(&frames, bg.width, bg.height, &settings)?;
                            tick();
                            Ok(MovieRating {
                                emi,
                                emi_gain,
                                ..all
                            })
                        })
                        .collect::<Result<Vec<_>, SaliencyError>>()?;
                    out.push(per_diffusion);
                }
            }
            Ok(out)
        })
        .collect::<Result<_, SaliencyError>>()?;
    let mut by_diffusion = Vec::new();
    for d in 0..diffusions.len() {
        let mut policies = Vec::new();
        for (ci, &(condition, tau)) in conditions.iter().enumerate() {
            for (pi, &policy) in Policy::ALL.iter().enumerate() {
                let k = ci * Policy::ALL.len() + pi;
                let per: Vec<MovieRating> = ratings.iter().map(|r| r[k][d]).collect();
                policies.push(PolicyPoint {
                    condition,
                    tau,
                    policy,
                    mean: mean_rating(&per),
                    per_background: per,
                });
            }
        }
        by_diffusion.push(policies);
    }
    Ok(by_diffusion)
}
