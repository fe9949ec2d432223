//! Objects as unions of uniform-material parts (seed 4.3.1 and appendix C): solid ellipsoids,
//! and solid cylinders for the rods of Chapter 5. Their ten inertial parameters are linear in the
//! material densities, `γ = H A δ` (C.10, C.11).
//!
//! The seed's (C.2) writes the ellipsoid inertia with a factor 1/3, which is the inertia of a
//! box with half-lengths `a, b, c`; a solid ellipsoid with semi-axes `a, b, c` has
//! `I = diag(b² + c², a² + c², a² + b²) · m / 5`, which is what is used here. A solid
//! cylinder of radius `r` and length `L` along its z axis has
//! `I = diag(3r² + L², 3r² + L², 6r²) · m / 12`.

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::spatial::{skew, RigidInertia, Transform};
use super::DynamicsError;

/// The shape of a part, in its own frame (centred at its centre of mass).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A solid ellipsoid with semi-axes `a, b, c` along x, y, z (m).
    Ellipsoid {
        /// Semi-axis lengths (m).
        semi_axes: Vector3<f64>,
    },
    /// A solid cylinder along z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length (m).
        length: f64,
    },
}

impl Shape {
    fn dimensions(&self) -> Vec<f64> {
        match self {
            Shape::Ellipsoid { semi_axes } => semi_axes.iter().copied().collect(),
            Shape::Cylinder { radius, length } => vec![*radius, *length],
        }
    }
}

/// One solid part of uniform material.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// Centre `μ_i` in the object frame (m).
    pub center: Vector3<f64>,
    /// The part's own axes in the object frame (columns).
    pub rotation: Matrix3<f64>,
    /// Its shape.
    pub shape: Shape,
    /// Index of its material (which column of `A` it belongs to).
    pub material: usize,
}

impl Part {
    /// An axis-aligned ellipsoid.
    pub fn ellipsoid(center: Vector3<f64>, semi_axes: Vector3<f64>, material: usize) -> Self {
        Self {
            center,
            rotation: Matrix3::identity(),
            shape: Shape::Ellipsoid { semi_axes },
            material,
        }
    }

    /// A cylinder whose axis is the object frame's z.
    pub fn cylinder(center: Vector3<f64>, radius: f64, length: f64, material: usize) -> Self {
        Self {
            center,
            rotation: Matrix3::identity(),
            shape: Shape::Cylinder { radius, length },
            material,
        }
    }

    /// Volume `v_i` (m³): `4/3 π a b c` for an ellipsoid, `π r² L` for a cylinder.
    pub fn volume(&self) -> f64 {
        match self.shape {
            Shape::Ellipsoid { semi_axes: s } => 4.0 / 3.0 * std::f64::consts::PI * s.x * s.y * s.z,
            Shape::Cylinder { radius, length } => std::f64::consts::PI * radius * radius * length,
        }
    }

    /// `G_i` of (C.3): rotational inertia about the centre per unit mass, in the object frame.
    pub fn unit_inertia(&self) -> Matrix3<f64> {
        let d = match self.shape {
            Shape::Ellipsoid { semi_axes } => {
                let s = semi_axes.component_mul(&semi_axes);
                Vector3::new(s.y + s.z, s.x + s.z, s.x + s.y) / 5.0
            }
            Shape::Cylinder { radius, length } => {
                let (r2, l2) = (radius * radius, length * length);
                Vector3::new(3.0 * r2 + l2, 3.0 * r2 + l2, 6.0 * r2) / 12.0
            }
        };
        self.rotation * Matrix3::from_diagonal(&d) * self.rotation.transpose()
    }

    /// The rigid inertia of this part with density `density` (kg/m³), about the object origin.
    pub fn inertia(&self, density: f64) -> RigidInertia {
        let m = density * self.volume();
        RigidInertia::from_com(m, self.center, self.unit_inertia() * m)
    }
}

/// An object made of parts of `materials` different materials.
#[derive(Debug, Clone, PartialEq)]
pub struct CompositeObject {
    /// The parts.
    pub parts: Vec<Part>,
    /// Number of materials `r`.
    pub materials: usize,
}

impl CompositeObject {
    /// Checks the geometry and material indices.
    pub fn new(parts: Vec<Part>, materials: usize) -> Result<Self, DynamicsError> {
        for (i, p) in parts.iter().enumerate() {
            let dims = p.shape.dimensions();
            let finite = p.center.iter().chain(dims.iter()).all(|v| v.is_finite());
            if !finite || dims.iter().any(|&a| a <= 0.0) {
                return Err(DynamicsError::InvalidObject {
                    part: i,
                    reason: format!(
                        "dimensions {dims:?} must be positive and the centre {:?} finite",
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
    pub fn placed(&self, frame_from_object: &Transform) -> CompositeObject {
        CompositeObject {
            parts: self
                .parts
                .iter()
                .map(|p| Part {
                    center: frame_from_object.transform_point(&p.center),
                    rotation: frame_from_object.rotation * p.rotation,
                    shape: p.shape,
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
    /// the parts directly (the reference that [`CompositeObject::density_map`] must match).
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
