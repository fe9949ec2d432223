//! When the hand has closed on an object, decided from the controller's own signals: the
//! hand's potentiometer, or the hand's own closure command. A controller that changes what it
//! feeds forward at the grasp (VDNN, seed 5.3) asks a [`GraspCue`] each period instead of the
//! simulator, which alone knows when a rod's inertia is attached; the lag between the cue and
//! the load is part of what a real controller faces.

use serde::{Deserialize, Serialize};

use super::ModelRequest;

/// Which of the controller's signals says that the hand has closed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GraspSignal {
    /// The hand joint's potentiometer reading (a sensor).
    #[default]
    HandPotentiometer,
    /// The hand joint's desired reading now (the controller's own command).
    HandCommand,
}

/// A latch on the hand's closure: closed once the chosen reading has travelled from
/// `open_volts` to `closed_volts`, open again once it falls back below half that travel (so
/// that a noisy reading near the threshold does not chatter).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspCue {
    signal: GraspSignal,
    joint: usize,
    open_volts: f64,
    closed_volts: f64,
    closed: bool,
}

impl GraspCue {
    /// A cue on joint `joint` (the hand) whose reading goes from `open_volts` (open) to
    /// `closed_volts` (closed on an object); either direction.
    pub fn new(signal: GraspSignal, joint: usize, open_volts: f64, closed_volts: f64) -> Self {
        Self {
            signal,
            joint,
            open_volts,
            closed_volts,
            closed: false,
        }
    }

    /// The signal it reads.
    pub fn signal(&self) -> GraspSignal {
        self.signal
    }

    /// The fraction of the travel from open to closed that `volts` has made (1 is closed).
    pub fn travel(&self, volts: f64) -> f64 {
        let span = self.closed_volts - self.open_volts;
        if span == 0.0 || !span.is_finite() {
            return 0.0;
        }
        (volts - self.open_volts) / span
    }

    /// Updates the latch with this period's desired (`desired_now`) and measured
    /// (`measured`) readings (V, one per joint) and says whether the hand is closed. A reading
    /// that is missing or not finite leaves the latch as it was.
    pub fn update(&mut self, desired_now: &[f64], measured: &[f64]) -> bool {
        let reading = match self.signal {
            GraspSignal::HandPotentiometer => measured.get(self.joint),
            GraspSignal::HandCommand => desired_now.get(self.joint),
        };
        if let Some(v) = reading.copied().filter(|v| v.is_finite()) {
            let x = self.travel(v);
            if x >= 1.0 {
                self.closed = true;
            } else if x < 0.5 {
                self.closed = false;
            }
        }
        self.closed
    }

    /// [`GraspCue::update`] with a model's request.
    pub fn update_with(&mut self, request: &ModelRequest) -> bool {
        self.update(request.desired_now_volts, &request.sensors.positions)
    }

    /// The first of rows of desired and measured readings at which the cue closes, from a
    /// fresh latch: the period a controller with this cue would have seen the grasp.
    pub fn first_closed<'a>(
        &self,
        rows: impl IntoIterator<Item = (&'a [f64], &'a [f64])>,
    ) -> Option<usize> {
        let mut cue = Self {
            closed: false,
            ..*self
        };
        rows.into_iter()
            .position(|(desired, measured)| cue.update(desired, measured))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_latch_closes_at_full_travel_and_opens_below_half() {
        // A hand whose reading falls as it closes (a negative potentiometer gain).
        let mut cue = GraspCue::new(GraspSignal::HandPotentiometer, 1, 4.0, 2.0);
        let desired = [0.0, 0.0];
        let closed = |cue: &mut GraspCue, v: f64| cue.update(&desired, &[9.0, v]);
        assert!(!closed(&mut cue, 3.0));
        assert!(!closed(&mut cue, 2.01));
        assert!(closed(&mut cue, 2.0));
        assert!(
            closed(&mut cue, 2.9),
            "noise above half the travel keeps it"
        );
        assert!(closed(&mut cue, f64::NAN), "a bad reading keeps it");
        assert!(!closed(&mut cue, 3.01));
        let command = GraspCue::new(GraspSignal::HandCommand, 0, 0.0, 1.0);
        let rows: Vec<(Vec<f64>, Vec<f64>)> =
            (0..10).map(|k| (vec![k as f64 / 4.0], vec![0.0])).collect();
        let at = command.first_closed(rows.iter().map(|(d, m)| (d.as_slice(), m.as_slice())));
        assert_eq!(at, Some(4));
        assert_eq!(
            GraspCue::new(GraspSignal::HandCommand, 0, 1.0, 1.0).travel(5.0),
            0.0
        );
    }
}
