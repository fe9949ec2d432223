//! Trial sequences and Simulations I and II (seed 4.4.1-4.4.2).
//!
//! A trial (4.4.1): vision looks at the object (colours → materials, geometry); the internal model
//! takes the belief's densities; the arm reaches out and is handed the object; the controller
//! holds it for three seconds; proprioception's torques and accelerations update the belief
//! (4.19). The object's vertical displacement is the drop (negative) or lift (positive) of
//! Figures 4.3, 4.4, 4.6 and 4.7.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::arm::{
    displacement, measured_trial, simulate_holding, Arm, GeometryScope, SensorNoise,
    SimulationSettings,
};
use super::objects::{HeldObject, Material};
use super::perception::{DensityChoice, VisualMaterials};
use super::AffordanceError;

/// The arm, its timing, its senses and how it picks densities: everything a trial needs.
#[derive(Debug, Clone)]
pub struct Lab {
    /// The arm.
    pub arm: Arm,
    /// Integration and control timing.
    pub settings: SimulationSettings,
    /// Sensor noise.
    pub noise: SensorNoise,
    /// Mean or sampled densities for the internal model.
    pub choice: DensityChoice,
}

/// The belief over each material's density at one point of a sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BeliefSnapshot {
    /// Mean per material (kg/m³).
    pub mean: Vec<f64>,
    /// Standard deviation per material (kg/m³).
    pub sd: Vec<f64>,
}

impl BeliefSnapshot {
    fn of(vision: &VisualMaterials) -> Self {
        let b = vision.belief();
        Self {
            mean: b.mean.iter().copied().collect(),
            sd: b.std_devs().iter().copied().collect(),
        }
    }
}

/// One trial's outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialOutcome {
    /// The object.
    pub object: String,
    /// Its true mass (kg).
    pub true_mass: f64,
    /// The mass the internal model gave it (kg).
    pub believed_mass: f64,
    /// The signed largest vertical displacement of its centroid (m): negative = drop.
    pub displacement: f64,
    /// Its centroid's height at the end of the hold, relative to the hand-over (m).
    pub final_height: f64,
    /// RMS over the hold's samples and joints of the true joint accelerations (rad/s²).
    pub acceleration_rms: f64,
    /// RMS of the applied joint torques (N·m).
    pub torque_rms: f64,
    /// Times since the hand-over (s).
    pub time: Vec<f64>,
    /// Centroid height relative to the hand-over (m).
    pub height: Vec<f64>,
}

/// A sequence of trials and the belief before the first and after each.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sequence {
    /// Material names, in belief order.
    pub materials: Vec<String>,
    /// True density of each material (kg/m³).
    pub true_densities: Vec<f64>,
    /// `beliefs[0]` is the prior over the materials of the first trials; `beliefs[k]` follows
    /// trial `k`.
    pub beliefs: Vec<BeliefSnapshot>,
    /// The trials.
    pub trials: Vec<TrialOutcome>,
}

impl Lab {
    /// One trial with `object`; updates `vision`'s belief at precision `eta`.
    pub fn trial(
        &self,
        vision: &mut VisualMaterials,
        object: &HeldObject,
        eta: f64,
        rng: &mut impl Rng,
    ) -> Result<TrialOutcome, AffordanceError> {
        object.validate()?;
        let perceived = vision.perceive(object, self.noise.geometry, rng)?;
        let controlled = match self.noise.geometry_scope {
            GeometryScope::Everywhere => perceived.geometry.clone(),
            GeometryScope::Estimator => vision.perceive(object, 0.0, rng)?.geometry,
        };
        let densities = vision.densities(self.choice, rng);
        // A sampled density can fall below zero; a body cannot have negative mass.
        let usable: Vec<f64> = densities.iter().map(|d| d.max(0.0)).collect();
        let believed = controlled.inertia(&usable)?;
        let truth = object.true_inertia();
        let record = simulate_holding(
            &self.arm,
            &truth,
            &believed,
            &object.centroid(),
            &self.settings,
        )?;
        let data = measured_trial(&self.arm, &record, &perceived.geometry, &self.noise, rng)?;
        vision.update(&data, eta)?;
        let rms = |f: fn(&super::arm::Sample) -> &Vec<f64>| {
            let (sum, count) = record.samples.iter().fold((0.0, 0usize), |(s, c), x| {
                (s + f(x).iter().map(|v| v * v).sum::<f64>(), c + f(x).len())
            });
            (sum / count.max(1) as f64).sqrt()
        };
        Ok(TrialOutcome {
            acceleration_rms: rms(|s| &s.qdd),
            torque_rms: rms(|s| &s.tau),
            object: object.name.clone(),
            true_mass: truth.mass,
            believed_mass: believed.mass,
            displacement: displacement(&record.height),
            final_height: record.height.last().copied().unwrap_or(0.0),
            time: record.samples.iter().map(|s| s.time).collect(),
            height: record.height,
        })
    }

    /// Trials with `objects` in order from the prior `N(prior_mean, prior_sd²)` per colour.
    pub fn sequence(
        &self,
        vision: &mut VisualMaterials,
        objects: &[HeldObject],
        eta: f64,
        known: &[Material],
        rng: &mut impl Rng,
    ) -> Result<Sequence, AffordanceError> {
        check_eta(eta)?;
        // The prior over the materials the objects show, before the first trial.
        for o in objects {
            for p in &o.parts {
                if vision.material_of(p.colour).is_none() {
                    vision.learn_colour(p.colour, prior_of(vision));
                }
            }
        }
        let mut beliefs = vec![BeliefSnapshot::of(vision)];
        let mut trials = Vec::with_capacity(objects.len());
        for o in objects {
            trials.push(self.trial(vision, o, eta, rng)?);
            beliefs.push(BeliefSnapshot::of(vision));
        }
        let (materials, true_densities) = vision
            .colours()
            .iter()
            .map(|c| {
                known
                    .iter()
                    .find(|m| m.colour == *c)
                    .map(|m| (m.name.clone(), m.density))
                    .ok_or_else(|| {
                        AffordanceError::config(
                            "materials",
                            format!("colour {c:?} is none of the configured materials"),
                        )
                    })
            })
            .collect::<Result<Vec<_>, _>>()?
            .into_iter()
            .unzip();
        Ok(Sequence {
            materials,
            true_densities,
            beliefs,
            trials,
        })
    }
}

/// The prior mean new colours get (the vision's own default).
fn prior_of(vision: &VisualMaterials) -> f64 {
    vision.prior().0
}

/// Checks an observation precision.
pub(crate) fn check_eta(eta: f64) -> Result<(), AffordanceError> {
    if !(eta.is_finite() && eta > 0.0) {
        return Err(AffordanceError::config(
            "eta",
            format!("observation precision {eta} must be positive"),
        ));
    }
    Ok(())
}

/// Simulation I (Mounoud & Bower 1974): rods of one material in order of length, then a decoy
/// that looks the same but is far less dense.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Simulation1 {
    /// Training rod lengths, presented in this order (m); the seed's Table 5.3 rods.
    pub lengths: Vec<f64>,
    /// Rod radius (m).
    pub radius: f64,
    /// The rods' material.
    pub material: Material,
    /// The decoy's true density (kg/m³): it shows the material's colour.
    pub decoy_density: f64,
    /// Which training rod (1-based) the decoy's length matches.
    pub decoy_matches: usize,
    /// Prior mean density of an unseen colour (kg/m³).
    pub prior_mean: f64,
    /// Prior standard deviation (kg/m³).
    pub prior_sd: f64,
    /// Observation precision η of (4.19), 1/(N·m)².
    pub eta: f64,
}

impl Default for Simulation1 {
    fn default() -> Self {
        Self {
            lengths: vec![0.135, 0.185, 0.23, 0.27],
            radius: 0.025,
            material: Material::steel(),
            decoy_density: 900.0,
            decoy_matches: 4,
            prior_mean: 2000.0,
            prior_sd: 3000.0,
            eta: 1e-4,
        }
    }
}

impl Simulation1 {
    /// The training rods and the decoy, in presentation order.
    pub fn objects(&self) -> Result<Vec<HeldObject>, AffordanceError> {
        if self.lengths.is_empty() {
            return Err(AffordanceError::config("sim1.lengths", "is empty"));
        }
        if self.decoy_matches == 0 || self.decoy_matches > self.lengths.len() {
            return Err(AffordanceError::config(
                "sim1.decoy_matches",
                format!(
                    "{} must name one of the {} rods (1-based)",
                    self.decoy_matches,
                    self.lengths.len()
                ),
            ));
        }
        let mut objects: Vec<HeldObject> = self
            .lengths
            .iter()
            .enumerate()
            .map(|(i, &l)| {
                HeldObject::rod(
                    &format!("rod {} ({:.1} cm)", i + 1, l * 100.0),
                    &self.material,
                    l,
                    self.radius,
                )
            })
            .collect();
        let mut decoy = HeldObject::rod(
            "decoy",
            &self.material,
            self.lengths[self.decoy_matches - 1],
            self.radius,
        );
        decoy.parts[0].density = self.decoy_density;
        objects.push(decoy);
        for o in &objects {
            o.validate()?;
        }
        Ok(objects)
    }

    /// Runs it.
    pub fn run(&self, lab: &Lab, rng: &mut impl Rng) -> Result<Sequence, AffordanceError> {
        let mut vision = VisualMaterials::new(self.prior_mean, self.prior_sd)?;
        lab.sequence(
            &mut vision,
            &self.objects()?,
            self.eta,
            std::slice::from_ref(&self.material),
            rng,
        )
    }
}

/// Simulation II (centre of mass): objects of three aligned ellipsoids, wood-wood-steel and
/// steel-wood-wood (equal masses, different centres of mass), each presented `repeats` times in
/// alternation, then a decoy that looks like the first but is built like the second.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Simulation2 {
    /// Length of each ellipsoid (m).
    pub segment_length: f64,
    /// Radius of each ellipsoid (m).
    pub radius: f64,
    /// The light material.
    pub wood: Material,
    /// The dense material.
    pub steel: Material,
    /// Presentations of each training object.
    pub repeats: usize,
    /// Prior mean density of an unseen colour (kg/m³).
    pub prior_mean: f64,
    /// Prior standard deviation (kg/m³).
    pub prior_sd: f64,
    /// Observation precision η of (4.19), 1/(N·m)².
    pub eta: f64,
}

impl Default for Simulation2 {
    fn default() -> Self {
        Self {
            segment_length: 0.1,
            radius: 0.025,
            wood: Material::wood(),
            steel: Material::steel(),
            repeats: 3,
            prior_mean: 2000.0,
            prior_sd: 3000.0,
            eta: 0.1,
        }
    }
}

impl Simulation2 {
    /// Object 1 (steel far from the hand), object 2 (steel at the hand) and the decoy
    /// (object 1's colours on object 2's materials), as in Figure 4.5.
    pub fn training_objects(&self) -> Result<[HeldObject; 3], AffordanceError> {
        let (w, s) = (&self.wood, &self.steel);
        let one = HeldObject::segmented("object 1", &[w, w, s], self.segment_length, self.radius);
        let two = HeldObject::segmented("object 2", &[s, w, w], self.segment_length, self.radius);
        let mut decoy = one.clone();
        decoy.name = "decoy".into();
        for (d, t) in decoy.parts.iter_mut().zip(&two.parts) {
            d.density = t.density;
        }
        for o in [&one, &two, &decoy] {
            o.validate()?;
        }
        Ok([one, two, decoy])
    }

    /// The presentation order: 1, 2, 1, 2, … then the decoy.
    pub fn objects(&self) -> Result<Vec<HeldObject>, AffordanceError> {
        let [one, two, decoy] = self.training_objects()?;
        let mut objects = Vec::with_capacity(2 * self.repeats + 1);
        for _ in 0..self.repeats {
            objects.push(one.clone());
            objects.push(two.clone());
        }
        objects.push(decoy);
        Ok(objects)
    }

    /// Runs it.
    pub fn run(&self, lab: &Lab, rng: &mut impl Rng) -> Result<Sequence, AffordanceError> {
        let mut vision = VisualMaterials::new(self.prior_mean, self.prior_sd)?;
        lab.sequence(
            &mut vision,
            &self.objects()?,
            self.eta,
            &[self.wood.clone(), self.steel.clone()],
            rng,
        )
    }
}
