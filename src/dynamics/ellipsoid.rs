//! Objects as unions of uniform-material ellipsoids (seed 4.3.1 and appendix C): their ten
//! inertial parameters are linear in the material densities, `γ = H A δ` (C.10, C.11).
//!
//! The seed's (C.2) writes the ellipsoid inertia with a factor 1/3, which is the inertia of a
//! box with half-lengths `a, b, c`; a solid ellipsoid with semi-axes `a, b, c` has
//! `I = diag(b² + c², a² + c², a² + b²) · m / 5`, which is what is used here.

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::spatial::{skew, RigidInertia, Transform};
use super::DynamicsError;

/// One solid ellipsoid of uniform material.
#[derive(Debug, Clone, PartialEq)]
pub struct Ellipsoid {
    /// Centre `μ_i` in the object frame (m).
    pub center: Vector3<f64>,
    /// Semi-axis lengths `a, b, c` along the ellipsoid's own axes (m).
    pub semi_axes: Vector3<f64>,
    /// The ellipsoid's axes in the object frame (columns).
    pub rotation: Matrix3<f64>,
    /// Index of its material (which column of `A` it belongs to).
    pub material: usize,
}

impl Ellipsoid {
    /// An axis-aligned ellipsoid.
    pub fn aligned(center: Vector3<f64>, semi_axes: Vector3<f64>, material: usize) -> Self {
        Self {
            center,
            semi_axes,
            rotation: Matrix3::identity(),
            material,
        }
    }

    /// Volume `v_i = 4/3 π a b c` (m³).
    pub fn volume(&self) -> f64 {
        4.0 / 3.0 * std::f64::consts::PI * self.semi_axes.x * self.semi_axes.y * self.semi_axes.z
    }

    /// `G_i` of (C.3): rotational inertia about the centre per unit mass, in the object frame.
    pub fn unit_inertia(&self) -> Matrix3<f64> {
        let s = self.semi_axes.component_mul(&self.semi_axes);
        let d = Matrix3::from_diagonal(&Vector3::new(s.y + s.z, s.x + s.z, s.x + s.y)) / 5.0;
        self.rotation * d * self.rotation.transpose()
    }

    /// The rigid inertia of this ellipsoid with density `density` (kg/m³), about the object origin.
    pub fn inertia(&self, density: f64) -> RigidInertia {
        let m = density * self.volume();
        RigidInertia::from_com(m, self.center, self.unit_inertia() * m)
    }
}

/// An object made of ellipsoids of `materials` different materials.
#[derive(Debug, Clone, PartialEq)]
pub struct EllipsoidObject {
    /// The parts.
    pub parts: Vec<Ellipsoid>,
    /// Number of materials `r`.
    pub materials: usize,
}

impl EllipsoidObject {
    /// Checks the geometry and material indices.
    pub fn new(parts: Vec<Ellipsoid>, materials: usize) -> Result<Self, DynamicsError> {
        for (i, p) in parts.iter().enumerate() {
            let finite = p
                .center
                .iter()
                .chain(p.semi_axes.iter())
                .all(|v| v.is_finite());
            if !finite || p.semi_axes.iter().any(|&a| a <= 0.0) {
                return Err(DynamicsError::InvalidObject {
                    part: i,
                    reason: format!(
                        "semi-axes {:?} must be positive and the centre {:?} finite",
                        p.semi_axes.as_slice(),
                        p.center.as_slice()
                    ),
                });
            }
            if p.material >= materials {
                return Err(DynamicsError::InvalidObject {
                    part: i,
                    reason: format!("material {} but only {materials} materials", p.material),
                });
            }
        }
        Ok(Self { parts, materials })
    }

    /// The same object described in another frame: `frame_from_object` places the object.
    pub fn placed(&self, frame_from_object: &Transform) -> EllipsoidObject {
        EllipsoidObject {
            parts: self
                .parts
                .iter()
                .map(|p| Ellipsoid {
                    center: frame_from_object.transform_point(&p.center),
                    semi_axes: p.semi_axes,
                    rotation: frame_from_object.rotation * p.rotation,
                    material: p.material,
                })
                .collect(),
            materials: self.materials,
        }
    }

    /// `A` of (C.9): `A_ij = v_i` if part `i` is made of material `j`, else 0 (n × r).
    pub fn volume_matrix(&self) -> DMatrix<f64> {
        let mut a = DMatrix::zeros(self.parts.len(), self.materials);
        for (i, p) in self.parts.iter().enumerate() {
            a[(i, p.material)] = p.volume();
        }
        a
    }

    /// `H` of (C.11): column `i` is `[1; d_i; Vec6[G_i − [d_i]×²]]` (10 × n).
    pub fn parameter_matrix(&self) -> DMatrix<f64> {
        let mut h = DMatrix::zeros(10, self.parts.len());
        for (i, p) in self.parts.iter().enumerate() {
            let d = p.center;
            let s = skew(&d);
            let g = p.unit_inertia() - s * s;
            // A unit-mass body at d_i with inertia G_i about its centre, in the ten-parameter form.
            let col = RigidInertia {
                mass: 1.0,
                first_moment: d,
                rotational: g,
            }
            .to_parameters();
            h.column_mut(i).copy_from_slice(&col);
        }
        h
    }

    /// `H A` (10 × r): maps densities to the ten inertial parameters, γ = H A δ (C.10).
    pub fn density_map(&self) -> DMatrix<f64> {
        self.parameter_matrix() * self.volume_matrix()
    }

    /// The ten inertial parameters `[m, m·x, Vec6[I]]` for densities `δ` (kg/m³), by summing
    /// the parts directly (the reference that [`EllipsoidObject::density_map`] must match).
    pub fn inertia(&self, densities: &[f64]) -> Result<RigidInertia, DynamicsError> {
        if densities.len() != self.materials {
            return Err(DynamicsError::DimensionMismatch {
                what: "densities",
                expected: self.materials,
                found: densities.len(),
            });
        }
        Ok(self.parts.iter().fold(RigidInertia::zero(), |acc, p| {
            acc.add(&p.inertia(densities[p.material]))
        }))
    }
}
