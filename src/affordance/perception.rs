//! The robot's side of the simulations: the visual system, which turns an object's colours into
//! materials and its shape into ellipsoid geometry, and the belief over each colour's density
//! that the proprioceptive system teaches (seed 4.3, Figure 4.2, components 1 and 3).
//!
//! A colour seen for the first time becomes a new material with the prior `N(μ₀, σ₀²)`; colours
//! within [`COLOUR_TOLERANCE`] of a known one are that material. The belief over all materials is
//! one Gaussian, updated after each trial by (4.19).

use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::dynamics::density::ObjectTrial;
use crate::dynamics::{CompositeObject, DensityBelief};

use super::objects::HeldObject;
use super::AffordanceError;

/// Colours closer than this (Euclidean, in sRGB units) are the same material.
pub const COLOUR_TOLERANCE: f64 = 24.0;

/// Which densities the internal model of a new object uses (seed 4.3.1 and 4.3.2 name both).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DensityChoice {
    /// The most probable densities, the belief's mean (4.4.1).
    #[default]
    Mean,
    /// One draw from the belief (4.3.2).
    Sample,
}

/// What vision makes of an object: its geometry with each part's material index.
#[derive(Debug, Clone)]
pub struct PerceivedObject {
    /// The estimated geometry, materials indexed into the belief.
    pub geometry: CompositeObject,
    /// Each part's material index.
    pub materials: Vec<usize>,
}

/// The visual system's memory: known colours and the Gaussian belief over their densities.
#[derive(Debug, Clone)]
pub struct VisualMaterials {
    colours: Vec<[u8; 3]>,
    prior_mean: f64,
    prior_sd: f64,
    belief: DensityBelief,
}

impl VisualMaterials {
    /// No colours known yet; new ones start at `N(prior_mean, prior_sd²)` (kg/m³).
    pub fn new(prior_mean: f64, prior_sd: f64) -> Result<Self, AffordanceError> {
        if !(prior_mean.is_finite() && prior_sd.is_finite() && prior_sd > 0.0) {
            return Err(AffordanceError::config(
                "prior",
                format!("mean {prior_mean} must be finite and sd {prior_sd} positive"),
            ));
        }
        Ok(Self {
            colours: Vec::new(),
            prior_mean,
            prior_sd,
            belief: DensityBelief {
                mean: DVector::zeros(0),
                covariance: DMatrix::zeros(0, 0),
            },
        })
    }

    /// Registers `colour` with its own prior mean (kg/m³) if it is new; returns its index.
    pub fn learn_colour(&mut self, colour: [u8; 3], prior_mean: f64) -> usize {
        if let Some(i) = self.material_of(colour) {
            return i;
        }
        let r = self.colours.len();
        self.colours.push(colour);
        let mut mean = DVector::zeros(r + 1);
        mean.rows_mut(0, r).copy_from(&self.belief.mean);
        mean[r] = prior_mean;
        let mut cov = DMatrix::zeros(r + 1, r + 1);
        cov.view_mut((0, 0), (r, r))
            .copy_from(&self.belief.covariance);
        cov[(r, r)] = self.prior_sd * self.prior_sd;
        self.belief = DensityBelief {
            mean,
            covariance: cov,
        };
        r
    }

    /// The known material whose colour is nearest `colour`, within [`COLOUR_TOLERANCE`].
    pub fn material_of(&self, colour: [u8; 3]) -> Option<usize> {
        let distance = |c: &[u8; 3]| {
            c.iter()
                .zip(colour)
                .map(|(&a, b)| (a as f64 - b as f64).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        self.colours
            .iter()
            .enumerate()
            .map(|(i, c)| (i, distance(c)))
            .filter(|(_, d)| *d < COLOUR_TOLERANCE)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    /// Looks at `object`: each part's colour becomes a material (new ones with the prior), and
    /// each semi-axis is seen with relative Gaussian error `geometry_noise` (the estimated
    /// geometry of 4.4.5; kept positive).
    pub fn perceive(
        &mut self,
        object: &HeldObject,
        geometry_noise: f64,
        rng: &mut impl Rng,
    ) -> Result<PerceivedObject, AffordanceError> {
        let materials: Vec<usize> = object
            .parts
            .iter()
            .map(|p| self.learn_colour(p.colour, self.prior_mean))
            .collect();
        let mut seen = object.clone();
        if geometry_noise > 0.0 {
            let noise = Normal::new(0.0, geometry_noise)
                .map_err(|e| AffordanceError::config("noise.geometry", e.to_string()))?;
            for p in &mut seen.parts {
                for a in &mut p.semi_axes {
                    *a *= (1.0 + noise.sample(rng)).max(0.05);
                }
            }
        }
        Ok(PerceivedObject {
            geometry: seen.composite(&materials, self.colours.len())?,
            materials,
        })
    }

    /// Densities for the internal model of the next object.
    pub fn densities(&self, choice: DensityChoice, rng: &mut impl Rng) -> Vec<f64> {
        match choice {
            DensityChoice::Mean => self.belief.mean.iter().copied().collect(),
            DensityChoice::Sample => {
                let r = self.belief.mean.len();
                let l = self
                    .belief
                    .covariance
                    .clone()
                    .cholesky()
                    .map(|c| c.l())
                    .unwrap_or_else(|| DMatrix::zeros(r, r));
                let z = DVector::from_iterator(
                    r,
                    (0..r).map(|_| rand_distr::StandardNormal.sample(rng)),
                );
                (&self.belief.mean + l * z).iter().copied().collect()
            }
        }
    }

    /// Updates the belief with one trial's data (4.19) at observation precision `eta`.
    pub fn update(&mut self, trial: &ObjectTrial, eta: f64) -> Result<(), AffordanceError> {
        Ok(self
            .belief
            .update(&trial.design, &trial.object_torques, eta)?)
    }

    /// The current belief.
    pub fn belief(&self) -> &DensityBelief {
        &self.belief
    }

    /// The prior `(mean, sd)` a new colour gets (kg/m³).
    pub fn prior(&self) -> (f64, f64) {
        (self.prior_mean, self.prior_sd)
    }

    /// Known colours, in material order.
    pub fn colours(&self) -> &[[u8; 3]] {
        &self.colours
    }
}
