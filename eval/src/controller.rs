//! The learned controllers of seed 5.2.2 as feed-forward terms of the cascaded PID: DNN
//! computed torque (5.13), one expert's pressure differences from the desired trajectory's
//! window, and visual computed torque (VCT / VDNN, Figure 5.7), the gating network's mixture of
//! experts weighted by the rod's visual features. Before the grasp the arm holds nothing:
//! VDNN runs PID alone, the empty-hand expert, or the mixture already ([`BeforeGrasp`]); the
//! mixture at the grasp is its anticipatory force. When the grasp happens VDNN learns from its
//! own signals through a [`GraspCue`] (the hand's potentiometer or its closure command), never
//! from the simulator.

use perceive::checkpoint::{InputForm, Manifest};
use perceive::robot::{GraspCue, InverseModel, InverseModelError, ModelRequest, ObjectFeatures};

use crate::{CandleExpert, CandleGating, EvalError};

fn potentiometer_window(manifest: &Manifest, what: &str) -> Result<(usize, usize), EvalError> {
    if manifest.input_form != InputForm::Potentiometer {
        return Err(EvalError::Input {
            what: format!(
                "{what} takes {:?} inputs; a controller feeds it the desired potentiometer window",
                manifest.input_form
            ),
        });
    }
    Ok((manifest.window_before, manifest.window_after))
}

/// DNN computed torque (5.13): `p_j` of one expert on the desired window.
pub struct DnnComputedTorque {
    expert: CandleExpert,
    window: (usize, usize),
}

impl DnnComputedTorque {
    /// Wraps an expert (a potentiometer-window expert without feature inputs).
    pub fn new(expert: CandleExpert) -> Result<Self, EvalError> {
        let window = potentiometer_window(&expert.manifest, "the expert")?;
        Ok(Self { expert, window })
    }
}

impl InverseModel for DnnComputedTorque {
    fn window(&self) -> (usize, usize) {
        self.window
    }

    fn pressure_differences(
        &mut self,
        request: &ModelRequest,
    ) -> Result<Option<Vec<f64>>, InverseModelError> {
        self.expert
            .predict(request.desired_window_volts, &[])
            .map(Some)
            .map_err(|e| InverseModelError::Model(Box::new(e)))
    }
}

/// What VDNN feeds forward before the hand holds the rod.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BeforeGrasp {
    /// Nothing: PID alone until the grasp, then the mixture.
    #[default]
    Pid,
    /// The empty-hand expert until the grasp, then the mixture.
    EmptyHand,
    /// The mixture from the start, as for an object seen before it is reached for.
    Mixture,
}

/// Visual computed torque with learned models (VDNN): the gate's mixture for the rod's
/// measured features once its grasp cue says the hand has closed; before, as [`BeforeGrasp`]
/// says.
pub struct VisualComputedTorque {
    gating: CandleGating,
    features: ObjectFeatures,
    empty_hand: Option<CandleExpert>,
    before_grasp: BeforeGrasp,
    cue: GraspCue,
    window: (usize, usize),
}

impl VisualComputedTorque {
    /// The gate over its experts, fed `features` (the rod's measured length and radius, m);
    /// `empty_hand` is the expert trained with nothing in the hand, which
    /// [`BeforeGrasp::EmptyHand`] needs; `cue` says when the hand has closed.
    pub fn new(
        gating: CandleGating,
        features: ObjectFeatures,
        empty_hand: Option<CandleExpert>,
        before_grasp: BeforeGrasp,
        cue: GraspCue,
    ) -> Result<Self, EvalError> {
        if before_grasp == BeforeGrasp::EmptyHand && empty_hand.is_none() {
            return Err(EvalError::Input {
                what: "before_grasp = \"empty_hand\" needs an empty-hand expert".into(),
            });
        }
        let window = potentiometer_window(&gating.manifest, "the gating network")?;
        if let Some(e) = &empty_hand {
            let w = potentiometer_window(&e.manifest, "the empty-hand expert")?;
            if w != window || e.manifest.joint_names != gating.manifest.joint_names {
                return Err(EvalError::Input {
                    what: format!(
                        "the empty-hand expert's window {w:?} and joints must match the gate's {window:?}"
                    ),
                });
            }
        }
        // Check the features once, so that a bad measurement is an error now, not a fallback
        // every period.
        gating.weights(&features.values())?;
        Ok(Self {
            gating,
            features,
            empty_hand,
            before_grasp,
            cue,
            window,
        })
    }

    /// The gate's weights over its experts for this controller's features.
    pub fn weights(&self) -> Result<Vec<f64>, EvalError> {
        self.gating.weights(&self.features.values())
    }
}

impl InverseModel for VisualComputedTorque {
    fn window(&self) -> (usize, usize) {
        self.window
    }

    fn pressure_differences(
        &mut self,
        request: &ModelRequest,
    ) -> Result<Option<Vec<f64>>, InverseModelError> {
        let window = request.desired_window_volts;
        let closed = self.cue.update_with(request);
        let out = match (closed, self.before_grasp, &self.empty_hand) {
            (true, _, _) | (false, BeforeGrasp::Mixture, _) => self
                .gating
                .predict(window, &self.features.values())
                .map(Some),
            (false, BeforeGrasp::EmptyHand, Some(e)) => e.predict(window, &[]).map(Some),
            (false, _, _) => Ok(None),
        };
        out.map_err(|e| InverseModelError::Model(Box::new(e)))
    }
}
