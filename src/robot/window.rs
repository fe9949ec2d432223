//! The input window of an inverse model (seed 5.2.2, Figure 5.6): for time t, every joint's
//! readings over `t − b … t + f`, joint-major. One builder, [`ModelWindow::fill`], makes it for
//! training (from a recording's measured readings, `dataset::Windows`) and for control (from
//! the desired trajectory, `control::ControlLoop`), so that a model is given in control the very
//! layout it was trained on.

use serde::{Deserialize, Serialize};

/// What an expert's per-joint input is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum InputForm {
    /// Raw potentiometer readings over `t − b … t + f` (the seed's form): the network learns
    /// its own differentiating filter.
    #[default]
    Potentiometer,
    /// Joint position, velocity and acceleration at t (the form of public inverse-dynamics
    /// datasets), per joint.
    PositionVelocityAcceleration,
}

/// The shape of a potentiometer window: `joints` joints, `before` samples before the centre
/// and `after` after it, one sample period apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModelWindow {
    /// Number of joints J.
    pub joints: usize,
    /// Samples before the centre (b).
    pub before: usize,
    /// Samples after the centre (f).
    pub after: usize,
}

impl ModelWindow {
    /// The window of `joints` joints over `before` and `after` samples.
    pub fn new(joints: usize, before: usize, after: usize) -> Self {
        Self {
            joints,
            before,
            after,
        }
    }

    /// Samples per joint, `b + f + 1`.
    pub fn width(&self) -> usize {
        self.before + self.after + 1
    }

    /// Values in a window, `J × (b + f + 1)`.
    pub fn len(&self) -> usize {
        self.joints * self.width()
    }

    /// Whether the window holds no value (no joints).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Writes into `window` (of [`ModelWindow::len`] values) the window whose samples are
    /// `samples`: the k-th (k = 0 … b + f) holds every joint's reading `k − b` sample periods
    /// from the centre. The layout is joint-major: joint j's samples, oldest first, at
    /// `j·(b + f + 1) …`.
    pub fn fill<S: AsRef<[f64]>>(&self, samples: impl IntoIterator<Item = S>, window: &mut [f64]) {
        let width = self.width();
        for (k, sample) in samples.into_iter().enumerate().take(width) {
            for (j, &v) in sample.as_ref().iter().take(self.joints).enumerate() {
                window[j * width + k] = v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_window_is_joint_major_oldest_first() {
        let w = ModelWindow::new(2, 1, 1);
        let samples = [[1.0, 10.0], [2.0, 20.0], [3.0, 30.0]];
        let mut out = vec![0.0; w.len()];
        w.fill(samples, &mut out);
        assert_eq!(out, [1.0, 2.0, 3.0, 10.0, 20.0, 30.0]);
        assert_eq!((w.width(), w.len()), (3, 6));
    }
}
