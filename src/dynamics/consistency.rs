//! Physical consistency of inertial parameters: positive mass, a positive-definite rotational
//! inertia about the centre of mass, and the triangle inequality of its principal moments
//! (`I₁ + I₂ ≥ I₃` for every ordering; Traversaro et al. 2016). Estimates from the regressor
//! (A.49) are not constrained, so they are checked before they are used as a model.

use nalgebra::{Matrix3, SymmetricEigen};

use super::model::{Model, PARAMETERS_PER_LINK};
use super::spatial::RigidInertia;

/// What is wrong with one body's inertial parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InertiaViolation {
    /// Mass below zero.
    #[error("mass {mass} kg is negative")]
    NegativeMass {
        /// The mass.
        mass: f64,
    },
    /// The rotational inertia about the centre of mass is not positive definite.
    #[error("inertia about the centre of mass is not positive definite (principal moments {moments:?} kg·m²)")]
    NotPositiveDefinite {
        /// Eigenvalues, ascending.
        moments: [f64; 3],
    },
    /// The principal moments break the triangle inequality.
    #[error("principal moments {moments:?} kg·m² break the triangle inequality (largest exceeds the sum of the others)")]
    TriangleInequality {
        /// Eigenvalues, ascending.
        moments: [f64; 3],
    },
    /// A massless body with a non-zero inertia.
    #[error("massless body has a non-zero inertia (principal moments {moments:?} kg·m²)")]
    MasslessWithInertia {
        /// Eigenvalues, ascending.
        moments: [f64; 3],
    },
}

/// Principal moments (ascending) of a symmetric matrix.
pub fn principal_moments(inertia: &Matrix3<f64>) -> [f64; 3] {
    let sym = (inertia + inertia.transpose()) * 0.5;
    let mut e: Vec<f64> = SymmetricEigen::new(sym)
        .eigenvalues
        .iter()
        .copied()
        .collect();
    e.sort_by(f64::total_cmp);
    [e[0], e[1], e[2]]
}

/// Checks one link given its mass and its rotational inertia about its centre of mass.
/// A massless link must have zero inertia (the zero-length links of multi-DoF joints).
pub fn check_link_inertia(mass: f64, inertia_about_com: &Matrix3<f64>) -> Option<InertiaViolation> {
    let moments = principal_moments(inertia_about_com);
    let scale = moments.iter().fold(0.0f64, |a, m| a.max(m.abs()));
    let tol = 1e-12 + 1e-9 * scale;
    if mass < 0.0 {
        return Some(InertiaViolation::NegativeMass { mass });
    }
    if mass == 0.0 {
        return (scale > 1e-12).then_some(InertiaViolation::MasslessWithInertia { moments });
    }
    if moments[0] <= 0.0 {
        return Some(InertiaViolation::NotPositiveDefinite { moments });
    }
    if moments[0] + moments[1] < moments[2] - tol {
        return Some(InertiaViolation::TriangleInequality { moments });
    }
    None
}

/// Checks ten parameters `[m, h, Vec6[I_o]]` (the per-link layout of [`Model::parameters`]).
pub fn check_parameters(parameters: &[f64]) -> Option<InertiaViolation> {
    let inertia = RigidInertia::from_parameters(parameters);
    if inertia.mass < 0.0 {
        return Some(InertiaViolation::NegativeMass { mass: inertia.mass });
    }
    check_link_inertia(inertia.mass, &inertia.inertia_about_com())
}

/// Checks every body of an estimated parameter vector γ (11 per link); returns the joint name
/// and the violation for each inconsistent body.
pub fn check_model_parameters(model: &Model, gamma: &[f64]) -> Vec<(String, InertiaViolation)> {
    model
        .joints
        .iter()
        .enumerate()
        .filter_map(|(i, joint)| {
            let base = i * PARAMETERS_PER_LINK;
            let block = gamma.get(base..base + 10)?;
            check_parameters(block).map(|v| (joint.name.clone(), v))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_a_solid_box_and_refuses_broken_inertias() {
        let box_inertia = Matrix3::from_diagonal(&nalgebra::Vector3::new(0.02, 0.03, 0.04));
        assert_eq!(check_link_inertia(1.0, &box_inertia), None);
        assert!(matches!(
            check_link_inertia(-1.0, &box_inertia),
            Some(InertiaViolation::NegativeMass { .. })
        ));
        let broken = Matrix3::from_diagonal(&nalgebra::Vector3::new(0.01, 0.01, 0.05));
        assert!(matches!(
            check_link_inertia(1.0, &broken),
            Some(InertiaViolation::TriangleInequality { .. })
        ));
        let indefinite = Matrix3::from_diagonal(&nalgebra::Vector3::new(-0.01, 0.02, 0.02));
        assert!(matches!(
            check_link_inertia(1.0, &indefinite),
            Some(InertiaViolation::NotPositiveDefinite { .. })
        ));
        assert_eq!(check_link_inertia(0.0, &Matrix3::zeros()), None);
    }
}
