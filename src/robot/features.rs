//! The visual features of a held object that the gate of the mixture of experts is given
//! (seed 5.2.2, Figure 5.7): the rod's length and radius as the camera measures them. One
//! typed value instead of a bare vector, so that their order is written once.

use serde::{Deserialize, Serialize};

/// A rod's measured length and radius (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ObjectFeatures {
    /// Length along the axis (m).
    pub length_m: f64,
    /// Radius (m).
    pub radius_m: f64,
}

impl ObjectFeatures {
    /// The features' names, in the order of [`ObjectFeatures::values`] (a checkpoint's
    /// `feature_names`).
    pub const NAMES: [&'static str; 2] = ["rod_length_m", "rod_radius_m"];

    /// Number of features.
    pub const COUNT: usize = Self::NAMES.len();

    /// The values in the order of [`ObjectFeatures::NAMES`], as a network takes them.
    pub fn values(&self) -> [f64; Self::COUNT] {
        [self.length_m, self.radius_m]
    }

    /// The features of `values` given in the order of [`ObjectFeatures::NAMES`]; `None`
    /// unless there are exactly [`ObjectFeatures::COUNT`].
    pub fn from_values(values: &[f64]) -> Option<Self> {
        match *values {
            [length_m, radius_m] => Some(Self { length_m, radius_m }),
            _ => None,
        }
    }

    /// Whether both are finite and positive, as a measured rod's are.
    pub fn is_physical(&self) -> bool {
        self.values().iter().all(|v| v.is_finite() && *v > 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_come_back_in_the_order_of_the_names() {
        let f = ObjectFeatures {
            length_m: 0.23,
            radius_m: 0.025,
        };
        assert_eq!(f.values(), [0.23, 0.025]);
        assert_eq!(ObjectFeatures::from_values(&f.values()), Some(f));
        assert_eq!(ObjectFeatures::from_values(&[0.23]), None);
        assert!(f.is_physical());
        assert!(!ObjectFeatures {
            radius_m: -0.01,
            ..f
        }
        .is_physical());
    }
}
