//! Box-constrained quadratic programs `min ½ x'Hx + g'x` s.t. `lower ≤ x ≤ upper`, by projected
//! Newton (Tassa, Mansard & Todorov 2014, "Control-limited differential dynamic programming"):
//! the dimensions at a bound whose gradient pushes outwards are clamped; a Newton step on the
//! free ones, projected onto the box with an Armijo line search.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

/// A solution of the box QP.
pub struct BoxQp {
    /// The minimiser.
    pub x: DVector<f64>,
    /// Which dimensions are free (not clamped) at the solution.
    pub free: Vec<bool>,
    /// Cholesky factor of `H` restricted to the free dimensions (none when all are clamped).
    pub free_cholesky: Option<Cholesky<f64, Dyn>>,
}

fn objective(h: &DMatrix<f64>, g: &DVector<f64>, x: &DVector<f64>) -> f64 {
    0.5 * x.dot(&(h * x)) + g.dot(x)
}

fn project(x: &mut DVector<f64>, lower: &DVector<f64>, upper: &DVector<f64>) {
    for i in 0..x.len() {
        x[i] = x[i].clamp(lower[i], upper[i]);
    }
}

fn restricted(h: &DMatrix<f64>, free: &[bool]) -> (Vec<usize>, DMatrix<f64>) {
    let idx: Vec<usize> = (0..free.len()).filter(|&i| free[i]).collect();
    let sub = DMatrix::from_fn(idx.len(), idx.len(), |r, c| h[(idx[r], idx[c])]);
    (idx, sub)
}

/// Solves the box QP from `start` (or 0, projected); `None` when `H` is not positive definite
/// on the free dimensions.
pub fn solve(
    h: &DMatrix<f64>,
    g: &DVector<f64>,
    lower: &DVector<f64>,
    upper: &DVector<f64>,
    start: Option<&DVector<f64>>,
) -> Option<BoxQp> {
    let n = g.len();
    let mut x = start.cloned().unwrap_or_else(|| DVector::zeros(n));
    project(&mut x, lower, upper);
    let mut free = vec![true; n];
    let mut chol: Option<Cholesky<f64, Dyn>> = None;
    let mut value = objective(h, g, &x);
    for _ in 0..100 {
        let grad = g + h * &x;
        let new_free: Vec<bool> = (0..n)
            .map(|i| {
                let at_lower = x[i] <= lower[i] && grad[i] > 0.0;
                let at_upper = x[i] >= upper[i] && grad[i] < 0.0;
                !(at_lower || at_upper)
            })
            .collect();
        if new_free.iter().all(|f| !f) {
            free = new_free;
            break;
        }
        if chol.is_none() || new_free != free {
            let (_, sub) = restricted(h, &new_free);
            chol = Some(sub.cholesky()?);
        }
        free = new_free;
        let (idx, _) = restricted(h, &free);
        let grad_free = DVector::from_fn(idx.len(), |r, _| grad[idx[r]]);
        if grad_free.norm() < 1e-10 {
            break;
        }
        let step_free = -chol.as_ref()?.solve(&grad_free);
        let mut direction = DVector::zeros(n);
        for (r, &i) in idx.iter().enumerate() {
            direction[i] = step_free[r];
        }
        let mut step = 1.0;
        let mut improved = false;
        while step > 1e-12 {
            let mut candidate = &x + step * &direction;
            project(&mut candidate, lower, upper);
            let v = objective(h, g, &candidate);
            if v - value < 0.1 * grad.dot(&(&candidate - &x)) {
                let gain = value - v;
                x = candidate;
                value = v;
                improved = gain > 1e-14 * value.abs().max(1.0);
                break;
            }
            step *= 0.6;
        }
        if !improved {
            break;
        }
    }
    let free_cholesky = if free.iter().any(|f| *f) {
        let (_, sub) = restricted(h, &free);
        Some(sub.cholesky()?)
    } else {
        None
    };
    Some(BoxQp {
        x,
        free,
        free_cholesky,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unconstrained_minimum_inside_the_box_is_the_newton_step() {
        let h = DMatrix::from_row_slice(2, 2, &[2.0, 0.5, 0.5, 1.0]);
        let g = DVector::from_vec(vec![-1.0, 0.3]);
        let big = DVector::from_element(2, 10.0);
        let r = solve(&h, &g, &-&big, &big, None).unwrap();
        let want = -h.clone().cholesky().unwrap().solve(&g);
        assert!((r.x - want).norm() < 1e-9);
        assert!(r.free.iter().all(|f| *f));
    }

    #[test]
    fn bounds_clamp_and_free_dimensions_reoptimise() {
        // min ½(x² + y²) − 3x − y + 0.5xy with x ≤ 1: x clamps at 1, y minimises y − 1 + 0.5 = 0
        let h = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.5, 1.0]);
        let g = DVector::from_vec(vec![-3.0, -1.0]);
        let lower = DVector::from_vec(vec![-5.0, -5.0]);
        let upper = DVector::from_vec(vec![1.0, 5.0]);
        let r = solve(&h, &g, &lower, &upper, None).unwrap();
        assert!((r.x[0] - 1.0).abs() < 1e-12, "{}", r.x);
        assert!((r.x[1] - 0.5).abs() < 1e-9, "{}", r.x);
        assert_eq!(r.free, vec![false, true]);
    }
}
