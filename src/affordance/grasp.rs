//! Simulations III and IV (seed 4.4.3-4.4.4): choosing how to grasp a novel tool by internal
//! simulation alone.
//!
//! The tool (Figure 4.8) is a wooden handle with a steel head, materials the robot knows only
//! from Simulation II's objects. For each grasp (the wooden end in the hand, `g_w`, or the steel
//! end, `g_s`) the controller plans a minimum-angular-acceleration swing from a raised posture
//! down to the strike posture, arriving with the speed that delivers the task's impulse to the
//! nail through the effective mass at the striking end (Khatib's operational-space inertia,
//! `m = 1 / (uᵀ J M⁻¹ Jᵀ u)`), and computes the torque it would need through the internal model
//! built from the current belief. The reward is inversely proportional to the squared torque,
//! `r = 1 / ∫ Σ τ² dt`, and the choice probability is the softmax (4.20) with `α` in N²·m²·s.
//! Hammering asks for a large impulse, tapping for a small one.

use std::collections::BTreeMap;

use nalgebra::{DVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::dynamics::spatial::skew;
use crate::dynamics::{crba, frame_jacobian, rnea, RigidInertia};

use super::arm::Arm;
use super::experiments::{check_eta, Lab, Sequence, Simulation2};
use super::minimum_acceleration::Cubic;
use super::objects::{HeldObject, Material, ObjectPart};
use super::perception::VisualMaterials;
use super::AffordanceError;

/// A striking task: the impulse to deliver and how the swing goes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SwingTask {
    /// Name, for reports.
    pub name: String,
    /// Impulse to deliver to the nail (N·s): force × contact time.
    pub impulse: f64,
    /// Swing duration (s).
    pub duration: f64,
    /// The raised posture as offsets from the strike posture (joint name → rad).
    pub raise: BTreeMap<String, f64>,
    /// Softmax scale α of (4.20) (N²·m²·s, the rewards being 1/(N²·m²·s)).
    pub alpha: f64,
}

impl SwingTask {
    /// Hammering: 200 N over 5 ms.
    pub fn hammering() -> Self {
        Self {
            name: "hammering".into(),
            impulse: 1.0,
            duration: 0.3,
            raise: BTreeMap::from([
                ("elbow_flexion".into(), -0.5),
                ("wrist_flexion".into(), -0.5),
            ]),
            alpha: 1000.0,
        }
    }

    /// Tapping: 2 N over 5 ms.
    pub fn tapping() -> Self {
        Self {
            name: "tapping".into(),
            impulse: 0.01,
            ..Self::hammering()
        }
    }

    fn validate(&self, field: &str) -> Result<(), AffordanceError> {
        for (name, v) in [
            ("impulse", self.impulse),
            ("duration", self.duration),
            ("alpha", self.alpha),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(AffordanceError::config(
                    format!("{field}.{name}"),
                    format!("{v} must be positive"),
                ));
            }
        }
        if self.raise.values().all(|a| *a == 0.0) {
            return Err(AffordanceError::config(
                format!("{field}.raise"),
                "the raised posture must differ from the strike posture",
            ));
        }
        Ok(())
    }
}

/// What one planned swing costs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SwingCost {
    /// `∫ Σ τ² dt` (N²·m²·s).
    pub cost: f64,
    /// Effective mass at the striking end along its motion (kg).
    pub effective_mass: f64,
    /// Speed of the striking end at the strike (m/s).
    pub strike_speed: f64,
}

/// Plans the swing of `task` with an object of `inertia` (object frame) whose striking end is
/// `tip` (object frame), and integrates its squared torque over `samples` midpoints.
pub fn swing_cost(
    arm: &Arm,
    inertia: &RigidInertia,
    tip: &Vector3<f64>,
    task: &SwingTask,
    samples: usize,
) -> Result<SwingCost, AffordanceError> {
    let model = arm.holding(inertia)?;
    let n = model.dof();
    let strike = arm.posture.clone();
    let mut start = strike.clone();
    for (name, offset) in &task.raise {
        let j = model
            .joint_index(name)
            .ok_or_else(|| AffordanceError::config("raise", format!("no joint {name:?}")))?;
        start[j] += offset;
    }
    let mut data = model.data();
    let mass = crba(&model, &mut data, &strike)?.clone();
    let mass_inverse = mass
        .cholesky()
        .ok_or(crate::dynamics::DynamicsError::SingularMassMatrix { dof: n })?
        .inverse();
    let mut kin = arm.model.data();
    let grasp = arm.grasp_placement(&mut kin, &strike)?;
    let tip_world = arm
        .object_placement(&mut kin, &strike)?
        .transform_point(tip);
    let jacobian = frame_jacobian(&arm.model, &mut kin, &strike, arm.grasp_frame)?.clone();
    let lever = skew(&(tip_world - grasp.translation));
    let j_tip = jacobian.fixed_rows::<3>(0) - lever * jacobian.fixed_rows::<3>(3);
    let direction = DVector::from_iterator(n, strike.iter().zip(&start).map(|(s, r)| s - r));
    let direction = direction.normalize();
    let tip_rate = &j_tip * &direction;
    let u = tip_rate.normalize();
    let mobility = (u.transpose() * &j_tip * &mass_inverse * j_tip.transpose() * u)[(0, 0)];
    let effective_mass = 1.0 / mobility;
    let strike_speed = task.impulse / effective_mass;
    let joint_speed = strike_speed / tip_rate.norm();
    let plans: Vec<Cubic> = (0..n)
        .map(|j| {
            Cubic::new(
                start[j],
                0.0,
                strike[j],
                joint_speed * direction[j],
                task.duration,
            )
        })
        .collect();
    let h = task.duration / samples as f64;
    let mut cost = 0.0;
    for k in 0..samples {
        let t = (k as f64 + 0.5) * h;
        let states: Vec<_> = plans.iter().map(|p| p.at(t)).collect();
        let q: Vec<f64> = states.iter().map(|s| s.position).collect();
        let qd: Vec<f64> = states.iter().map(|s| s.velocity).collect();
        let qdd: Vec<f64> = states.iter().map(|s| s.acceleration).collect();
        cost += rnea(&model, &mut data, &q, &qd, &qdd)?.norm_squared() * h;
    }
    Ok(SwingCost {
        cost,
        effective_mass,
        strike_speed,
    })
}

/// The two grasps of the tool.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Grasp {
    /// `g_w`: the wooden end in the hand, striking with the steel head.
    WoodEnd,
    /// `g_s`: the steel end in the hand, striking with the handle.
    SteelEnd,
}

/// Simulations III and IV: the tool, the two tasks, the learning rates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraspChoice {
    /// Handle length (m).
    pub handle_length: f64,
    /// Handle radius (m).
    pub handle_radius: f64,
    /// Head semi-axes (m): along the handle, across, and its long axis across the handle.
    pub head_semi_axes: [f64; 3],
    /// Hammering (Simulation III).
    pub hammering: SwingTask,
    /// Tapping (Simulation IV).
    pub tapping: SwingTask,
    /// Training trials (Simulation II's objects 1 and 2 in alternation).
    pub trials: usize,
    /// The low learning rate: observation precision η of (4.19), 1/(N·m)².
    pub eta_low: f64,
    /// The high learning rate.
    pub eta_high: f64,
    /// Prior mean of the wood colour (kg/m³); the steel colour's prior mean is solved so that
    /// hammering starts at p = 0.5, as the seed chose it.
    pub prior_mean: f64,
    /// Prior standard deviation (kg/m³).
    pub prior_sd: f64,
    /// Midpoints of the torque integral.
    pub samples: usize,
}

impl Default for GraspChoice {
    fn default() -> Self {
        Self {
            handle_length: 0.24,
            handle_radius: 0.015,
            head_semi_axes: [0.025, 0.025, 0.05],
            hammering: SwingTask::hammering(),
            tapping: SwingTask::tapping(),
            trials: 10,
            eta_low: 1e-3,
            eta_high: 1.0,
            prior_mean: 2000.0,
            prior_sd: 3000.0,
            samples: 200,
        }
    }
}

/// A choice under one belief.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Choice {
    /// Reward of `g_w`.
    pub reward_wood_end: f64,
    /// Reward of `g_s`.
    pub reward_steel_end: f64,
    /// Probability of choosing the correct grasp (4.20).
    pub p_correct: f64,
}

/// One task's learning curves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskLearning {
    /// The task's name.
    pub task: String,
    /// The grasp that the true densities make cheaper.
    pub correct: Grasp,
    /// Costs of both grasps under the true densities.
    pub true_costs: [SwingCost; 2],
    /// Per learning rate `(η, choices after 0, 1, … trials)`.
    pub curves: Vec<(f64, Vec<Choice>)>,
}

/// Both simulations' results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspLearning {
    /// The steel colour's prior mean that makes hammering start at p = 0.5 (kg/m³).
    pub steel_prior_mean: f64,
    /// The training sequences, per learning rate.
    pub sequences: Vec<(f64, Sequence)>,
    /// Hammering (III) and tapping (IV).
    pub tasks: Vec<TaskLearning>,
}

impl GraspChoice {
    /// The tool held at its wooden end (`g_w`), and at its steel end (`g_s`).
    pub fn tools(&self, wood: &Material, steel: &Material) -> [HeldObject; 2] {
        let [a, b, c] = self.head_semi_axes;
        let head_x = self.handle_length + a;
        let wood_end = HeldObject {
            name: "tool, wooden end in the hand".into(),
            parts: vec![
                ObjectPart::along(
                    wood,
                    self.handle_length / 2.0,
                    self.handle_length,
                    self.handle_radius,
                ),
                ObjectPart {
                    center: [head_x, 0.0, 0.0],
                    semi_axes: [a, b, c],
                    colour: steel.colour,
                    density: steel.density,
                },
            ],
        };
        let steel_end = wood_end.grasped_at_other_end("tool, steel end in the hand");
        [wood_end, steel_end]
    }

    fn validate(&self) -> Result<(), AffordanceError> {
        self.hammering.validate("grasp.hammering")?;
        self.tapping.validate("grasp.tapping")?;
        check_eta(self.eta_low)?;
        check_eta(self.eta_high)?;
        if self.samples == 0 || self.trials == 0 {
            return Err(AffordanceError::config(
                "grasp.samples / grasp.trials",
                "must be at least 1",
            ));
        }
        Ok(())
    }

    /// Rewards and `p(correct)` of `task` with densities `[wood, steel]`.
    pub fn choose(
        &self,
        arm: &Arm,
        materials: [&Material; 2],
        task: &SwingTask,
        densities: [f64; 2],
        correct: Grasp,
    ) -> Result<Choice, AffordanceError> {
        let mut rewards = [0.0; 2];
        for (r, c) in rewards
            .iter_mut()
            .zip(self.costs(arm, materials, task, densities)?)
        {
            *r = 1.0 / c.cost;
        }
        let [rw, rs] = rewards;
        // (4.20), written as a logistic of the reward difference (no overflow).
        let p_wood = 1.0 / (1.0 + (-task.alpha * (rw - rs)).exp());
        Ok(Choice {
            reward_wood_end: rw,
            reward_steel_end: rs,
            p_correct: match correct {
                Grasp::WoodEnd => p_wood,
                Grasp::SteelEnd => 1.0 - p_wood,
            },
        })
    }

    /// The swing costs of `[g_w, g_s]` with densities `[wood, steel]`.
    pub fn costs(
        &self,
        arm: &Arm,
        [wood, steel]: [&Material; 2],
        task: &SwingTask,
        [dw, ds]: [f64; 2],
    ) -> Result<[SwingCost; 2], AffordanceError> {
        let tools = self.tools(
            &Material {
                density: dw,
                ..wood.clone()
            },
            &Material {
                density: ds,
                ..steel.clone()
            },
        );
        let cost = |tool: &HeldObject| {
            swing_cost(
                arm,
                &tool.true_inertia(),
                &Vector3::new(tool.length(), 0.0, 0.0),
                task,
                self.samples,
            )
        };
        Ok([cost(&tools[0])?, cost(&tools[1])?])
    }

    /// The steel prior mean (wood fixed at `prior_mean`) where hammering's rewards are equal:
    /// bisection on the reward difference between the wood prior and 20 000 kg/m³ (below the
    /// wood prior there can be a second balance, with steel believed lighter than wood).
    pub fn balanced_steel_prior(
        &self,
        arm: &Arm,
        materials: [&Material; 2],
    ) -> Result<f64, AffordanceError> {
        let gap = |steel: f64| -> Result<f64, AffordanceError> {
            let c = self.choose(
                arm,
                materials,
                &self.hammering,
                [self.prior_mean, steel],
                Grasp::WoodEnd,
            )?;
            Ok(c.reward_wood_end - c.reward_steel_end)
        };
        let (mut lo, mut hi) = (self.prior_mean.max(1.0), 20_000.0);
        let (g_lo, g_hi) = (gap(lo)?, gap(hi)?);
        if g_lo.signum() == g_hi.signum() {
            return Err(AffordanceError::config(
                "grasp.prior_mean",
                format!(
                    "no steel prior in [{lo}, 20000] kg/m³ balances the hammering grasps for wood at {} kg/m³",
                    self.prior_mean
                ),
            ));
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if gap(mid)?.signum() == g_lo.signum() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(0.5 * (lo + hi))
    }

    /// Runs both simulations: for each learning rate, the training sequence, and after each
    /// trial the choice for each task under the belief's mean.
    pub fn run(
        &self,
        lab: &Lab,
        sim2: &Simulation2,
        rng_for: impl Fn(usize) -> rand_chacha::ChaCha8Rng,
    ) -> Result<GraspLearning, AffordanceError> {
        self.validate()?;
        let (wood, steel) = (&sim2.wood, &sim2.steel);
        let materials = [wood, steel];
        let steel_prior = self.balanced_steel_prior(&lab.arm, materials)?;
        let [one, two, _] = sim2.training_objects()?;
        let objects: Vec<HeldObject> = (0..self.trials)
            .map(|k| if k % 2 == 0 { one.clone() } else { two.clone() })
            .collect();
        let truth = [wood.density, steel.density];
        let mut tasks: Vec<TaskLearning> = Vec::new();
        for task in [&self.hammering, &self.tapping] {
            let costs = self.costs(&lab.arm, materials, task, truth)?;
            let correct = if costs[0].cost <= costs[1].cost {
                Grasp::WoodEnd
            } else {
                Grasp::SteelEnd
            };
            tasks.push(TaskLearning {
                task: task.name.clone(),
                correct,
                true_costs: costs,
                curves: Vec::new(),
            });
        }
        let mut sequences = Vec::new();
        for (i, eta) in [self.eta_low, self.eta_high].into_iter().enumerate() {
            let mut vision = VisualMaterials::new(self.prior_mean, self.prior_sd)?;
            vision.learn_colour(wood.colour, self.prior_mean);
            vision.learn_colour(steel.colour, steel_prior);
            let mut rng = rng_for(i);
            let sequence = lab.sequence(
                &mut vision,
                &objects,
                eta,
                &[wood.clone(), steel.clone()],
                &mut rng,
            )?;
            for (t, task) in tasks.iter_mut().zip([&self.hammering, &self.tapping]) {
                let choices = sequence
                    .beliefs
                    .iter()
                    .map(|b| {
                        let d = [b.mean[0].max(0.0), b.mean[1].max(0.0)];
                        self.choose(&lab.arm, materials, task, d, t.correct)
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                t.curves.push((eta, choices));
            }
            sequences.push((eta, sequence));
        }
        Ok(GraspLearning {
            steel_prior_mean: steel_prior,
            sequences,
            tasks,
        })
    }
}
