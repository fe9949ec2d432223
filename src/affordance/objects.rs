//! The objects of the Chapter 4 simulations as the world holds them: unions of uniform-material
//! solid ellipsoids (seed 4.3.1) whose colour is all that vision reports about their material.
//!
//! An object's frame has its origin at the grasp point and its x axis along the object, away
//! from the hand; the arm holds it with that axis continuing the hand's own (see [`super::arm`]).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::dynamics::{CompositeObject, Part, RigidInertia};

use super::AffordanceError;

/// A material: its name, the colour it shows, and its true density (kg/m³).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Name, for reports.
    pub name: String,
    /// sRGB colour vision sees.
    pub colour: [u8; 3],
    /// True density (kg/m³), hidden from the robot.
    pub density: f64,
}

impl Material {
    /// Pine-like wood, 500 kg/m³ (PARAMETERS.md §4: pine 450-550).
    pub fn wood() -> Self {
        Self {
            name: "wood".into(),
            colour: [150, 105, 60],
            density: 500.0,
        }
    }

    /// Steel, 7850 kg/m³.
    pub fn steel() -> Self {
        Self {
            name: "steel".into(),
            colour: [140, 145, 155],
            density: 7850.0,
        }
    }
}

/// One ellipsoid of an object: where it is, its semi-axes, what it shows and what it is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectPart {
    /// Centre in the object frame (m).
    pub center: [f64; 3],
    /// Semi-axes along the object frame's x, y, z (m).
    pub semi_axes: [f64; 3],
    /// The colour vision sees.
    pub colour: [u8; 3],
    /// The true density (kg/m³); a decoy's differs from what its colour suggests.
    pub density: f64,
}

impl ObjectPart {
    /// A part of `material` centred at `x` along the object, `length` long and `radius` thick.
    pub fn along(material: &Material, x: f64, length: f64, radius: f64) -> Self {
        Self {
            center: [x, 0.0, 0.0],
            semi_axes: [length / 2.0, radius, radius],
            colour: material.colour,
            density: material.density,
        }
    }

    fn geometry(&self, material: usize) -> Part {
        Part::ellipsoid(
            Vector3::from(self.center),
            Vector3::from(self.semi_axes),
            material,
        )
    }
}

/// An object as the world holds it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeldObject {
    /// Name, for reports.
    pub name: String,
    /// Its ellipsoids.
    pub parts: Vec<ObjectPart>,
}

impl HeldObject {
    /// Checks that every part has finite positive semi-axes, a finite centre and a positive
    /// density; errors name the object and the part.
    pub fn validate(&self) -> Result<(), AffordanceError> {
        if self.parts.is_empty() {
            return Err(AffordanceError::config(
                format!("object {:?}", self.name),
                "has no parts",
            ));
        }
        for (i, p) in self.parts.iter().enumerate() {
            let bad_axes = p.semi_axes.iter().any(|a| !(a.is_finite() && *a > 0.0));
            let bad_centre = p.center.iter().any(|c| !c.is_finite());
            if bad_axes || bad_centre || !(p.density.is_finite() && p.density > 0.0) {
                return Err(AffordanceError::config(
                    format!("object {:?} part {i}", self.name),
                    format!(
                        "semi-axes {:?} and density {} must be positive and the centre {:?} finite",
                        p.semi_axes, p.density, p.center
                    ),
                ));
            }
        }
        Ok(())
    }

    /// A rod: one ellipsoid of `material`, `length` long and `radius` thick, held at one end.
    pub fn rod(name: &str, material: &Material, length: f64, radius: f64) -> Self {
        Self {
            name: name.into(),
            parts: vec![ObjectPart::along(material, length / 2.0, length, radius)],
        }
    }

    /// Aligned ellipsoids of equal `length` and `radius`, the first at the hand, made of
    /// `materials` in order (Simulation II, Figure 4.5).
    pub fn segmented(name: &str, materials: &[&Material], length: f64, radius: f64) -> Self {
        Self {
            name: name.into(),
            parts: materials
                .iter()
                .enumerate()
                .map(|(i, m)| ObjectPart::along(m, (i as f64 + 0.5) * length, length, radius))
                .collect(),
        }
    }

    /// Its true mass (kg).
    pub fn mass(&self) -> f64 {
        self.parts.iter().map(|p| p.density * volume(p)).sum()
    }

    /// Its true inertia in the object frame: each part's own density (4.7-4.13).
    pub fn true_inertia(&self) -> RigidInertia {
        self.parts.iter().fold(RigidInertia::zero(), |acc, p| {
            acc.add(&p.geometry(0).inertia(p.density))
        })
    }

    /// The geometric centre (volume-weighted centroid) in the object frame: the point whose
    /// height the simulations report.
    pub fn centroid(&self) -> Vector3<f64> {
        let total: f64 = self.parts.iter().map(volume).sum();
        self.parts
            .iter()
            .map(|p| Vector3::from(p.center) * volume(p))
            .sum::<Vector3<f64>>()
            / total
    }

    /// Its reach along x from the grasp (m): where the far end strikes.
    pub fn length(&self) -> f64 {
        self.parts
            .iter()
            .map(|p| p.center[0] + p.semi_axes[0])
            .fold(0.0, f64::max)
    }

    /// The same object grasped at its other end: mirrored along x about its middle.
    pub fn grasped_at_other_end(&self, name: &str) -> Self {
        let near = self
            .parts
            .iter()
            .map(|p| p.center[0] - p.semi_axes[0])
            .fold(f64::INFINITY, f64::min);
        let far = self.length();
        Self {
            name: name.into(),
            parts: self
                .parts
                .iter()
                .map(|p| ObjectPart {
                    center: [near + far - p.center[0], -p.center[1], p.center[2]],
                    ..p.clone()
                })
                .collect(),
        }
    }

    /// The geometry with part `i` made of `materials[i]`, for the density map `H A` (C.10).
    pub fn composite(
        &self,
        materials: &[usize],
        count: usize,
    ) -> Result<CompositeObject, AffordanceError> {
        let parts = self
            .parts
            .iter()
            .zip(materials)
            .map(|(p, &m)| p.geometry(m))
            .collect();
        Ok(CompositeObject::new(parts, count)?)
    }
}

/// Volume of an ellipsoid part (m³), as the dynamics module's [`Part::volume`] has it.
fn volume(p: &ObjectPart) -> f64 {
    p.geometry(0).volume()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_other_grasp_mirrors_the_object_and_keeps_its_mass() {
        let hammer = HeldObject {
            name: "hammer".into(),
            parts: vec![
                ObjectPart::along(&Material::wood(), 0.12, 0.24, 0.015),
                ObjectPart::along(&Material::steel(), 0.27, 0.06, 0.03),
            ],
        };
        let other = hammer.grasped_at_other_end("hammer, steel end");
        assert!((other.length() - hammer.length()).abs() < 1e-12);
        assert!((other.parts[1].center[0] - 0.03).abs() < 1e-12);
        assert!((other.mass() - hammer.mass()).abs() < 1e-12);
        let (a, b) = (hammer.true_inertia().com().x, other.true_inertia().com().x);
        assert!((a + b - hammer.length()).abs() < 1e-12 && a > b);
    }

    #[test]
    fn a_part_with_zero_length_is_named() {
        let mut rod = HeldObject::rod("rod", &Material::steel(), 0.2, 0.02);
        rod.parts[0].semi_axes[2] = 0.0;
        let e = rod.validate().unwrap_err().to_string();
        assert!(e.contains("\"rod\" part 0"), "{e}");
    }
}
