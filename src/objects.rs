//! The presented objects of Chapter 5: red rods of radius 2.5 cm (seed Tables 5.3 and 5.5),
//! solid cylinders of uniform density built with the part-object code of the dynamics module.

use nalgebra::Vector3;

use crate::dynamics::{CompositeObject, Part, RigidInertia, Transform};

/// One rod.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Rod {
    /// Label as in the seed: "1", "2", "3", "decoy", "4".
    pub label: String,
    /// Length (m).
    pub length_m: f64,
    /// Radius (m).
    pub radius_m: f64,
    /// Mass (kg).
    pub mass_kg: f64,
}

/// The five rods of Tables 5.3/5.5: objects 1-3 (training), the decoy (as long as object 3,
/// far lighter) and object 4 (novel).
pub fn seed_rods() -> Vec<Rod> {
    [
        ("1", 0.135, 0.310),
        ("2", 0.185, 0.445),
        ("3", 0.230, 0.550),
        ("decoy", 0.230, 0.150),
        ("4", 0.270, 0.650),
    ]
    .into_iter()
    .map(|(label, length_m, mass_kg)| Rod {
        label: label.to_string(),
        length_m,
        radius_m: 0.025,
        mass_kg,
    })
    .collect()
}

/// The rod with `label`, if there is one.
pub fn rod(label: &str) -> Option<Rod> {
    seed_rods().into_iter().find(|r| r.label == label)
}

/// A command-line object choice: a rod label, or `none` for no object.
pub fn parse_object(choice: &str) -> Result<Option<Rod>, crate::io::InvalidValue> {
    if choice == "none" {
        return Ok(None);
    }
    rod(choice).map(Some).ok_or_else(|| {
        let labels: Vec<String> = seed_rods().into_iter().map(|r| r.label).collect();
        crate::io::InvalidValue(format!(
            "--object {choice:?}: not one of {labels:?} or \"none\""
        ))
    })
}

impl Rod {
    /// The rod as a one-part object in its own frame (axis along z, centred).
    pub fn object(&self) -> CompositeObject {
        CompositeObject {
            parts: vec![Part::cylinder(
                Vector3::zeros(),
                self.radius_m,
                self.length_m,
                0,
            )],
            materials: 1,
        }
    }

    /// Uniform density (kg/m³).
    pub fn density(&self) -> f64 {
        self.mass_kg / (std::f64::consts::PI * self.radius_m * self.radius_m * self.length_m)
    }

    /// Its inertia when held at `body_from_rod` (the grasp pose in the holding body's frame).
    pub fn inertia_in(&self, body_from_rod: &Transform) -> RigidInertia {
        let placed = self.object().placed(body_from_rod);
        let part = &placed.parts[0];
        part.inertia(self.density())
    }
}
