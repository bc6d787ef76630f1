//! The structured quasi-Newton Hessian of a least-squares objective.
//!
//! Where the objective is a sum of squares f = Σᵢ rᵢ(x)² (the vibration objective: the
//! normalised cosine and sine parts of the N_b/rev hub loads), its Hessian is
//! 2JᵀJ + 2Σᵢ rᵢ∇²rᵢ, and the first term, the Gauss–Newton term, comes exactly from the
//! residuals' Jacobian J that the gradient needs anyway. The Lagrangian Hessian the QP
//! wants is then
//!
//! ```text
//! B = 2JᵀJ + A,   A ≈ 2Σᵢ rᵢ∇²rᵢ + Σⱼ λⱼ∇²cⱼ,
//! ```
//!
//! and only A, what the Jacobian leaves out, is learnt from the steps: a structured
//! secant method in the family of Dennis, Gay and Welsch (NL2SOL, 1981). Their secant
//! condition for the residual curvature is A s = y♯ with
//!
//! ```text
//! y♯ = 2(J₊ − J)ᵀ r₊ + (∇c₊ − ∇c)ᵀλ,
//! ```
//!
//! the change of the gradient's residual-weighted part (which vanishes for residuals
//! that are zero or linear, so A does not invent curvature the Gauss–Newton term
//! already has) plus the constraints' part with the step's multipliers. A is updated by
//! Powell's damped BFGS ([`super::bfgs::damped_update`]), which keeps it positive
//! definite, so B is too, as Clarabel needs. Plain BFGS on the whole of B must learn the
//! objective's curvature from one step at a time; here it is known at every iterate
//! from the first.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::exact;

/// The least-squares structure of an objective f(x) = Σᵢ rᵢ(x)² at one point
/// ([`super::NlpProblem::least_squares`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LeastSquares {
    /// The residuals rᵢ: their squares sum to the objective.
    pub residuals: Vec<f64>,
    /// Their gradients, one row per residual, with respect to the problem's variables
    /// x (not scaled).
    pub jacobian: Vec<Vec<f64>>,
}

/// Which approximation of the Lagrangian Hessian the QP subproblems use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum HessianApproximation {
    /// The Gauss–Newton term of a least-squares objective, exact, plus a damped-BFGS
    /// approximation of the rest (the module's method), wherever the problem gives its
    /// residuals; damped BFGS where it does not.
    #[default]
    StructuredGaussNewton,
    /// Powell's damped BFGS on the whole Lagrangian Hessian, for problems with no
    /// least-squares structure (or to compare).
    DampedBfgs,
}

/// The residuals and their Jacobian in the scaled variables u (x = lower + scale·u).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct ScaledLeastSquares {
    #[serde(with = "exact::vec")]
    residuals: Vec<f64>,
    /// m×n, row-major.
    #[serde(with = "exact::vec")]
    jacobian: Vec<f64>,
}

/// The relative agreement asked of Σ rᵢ² with the objective before the structure is
/// used: the two come from the same analysis, so they agree to round-off or the
/// problem has reported something else.
const OBJECTIVE_AGREEMENT: f64 = 1e-9;

impl ScaledLeastSquares {
    /// `given` in the scaled variables, or `None` where it does not describe the
    /// objective `objective` over `n` variables (wrong sizes, non-finite numbers, or
    /// squares that do not sum to it), so that a faulty report falls back to BFGS
    /// rather than steering the QP wrongly.
    pub(crate) fn new(given: &LeastSquares, scale: &[f64], objective: f64) -> Option<Self> {
        let n = scale.len();
        if given.residuals.len() != given.jacobian.len()
            || given.jacobian.iter().any(|row| row.len() != n)
        {
            return None;
        }
        let sum: f64 = given.residuals.iter().map(|r| r * r).sum();
        if !sum.is_finite()
            || (sum - objective).abs() > OBJECTIVE_AGREEMENT * objective.abs().max(1e-300)
        {
            return None;
        }
        let jacobian: Vec<f64> = given
            .jacobian
            .iter()
            .flat_map(|row| row.iter().zip(scale).map(|(g, s)| g * s))
            .collect();
        jacobian
            .iter()
            .all(|v| v.is_finite())
            .then(|| ScaledLeastSquares {
                residuals: given.residuals.clone(),
                jacobian,
            })
    }

    fn rows(&self) -> usize {
        self.residuals.len()
    }

    fn row(&self, i: usize, n: usize) -> &[f64] {
        &self.jacobian[i * n..(i + 1) * n]
    }

    /// The Gauss–Newton term 2JᵀJ (n×n, row-major) plus `correction`.
    pub(crate) fn hessian(&self, correction: &[f64], n: usize) -> Vec<f64> {
        let mut b = correction.to_vec();
        for i in 0..self.rows() {
            let row = self.row(i, n);
            for (a, ja) in row.iter().enumerate() {
                if *ja == 0.0 {
                    continue;
                }
                for (c, jc) in row.iter().enumerate() {
                    b[a * n + c] += 2.0 * ja * jc;
                }
            }
        }
        b
    }

    /// 2(J₊ − J)ᵀr₊, `self` being the new point's and `old` the last one's: the
    /// residual part of the structured secant target y♯; `None` if the residuals are
    /// not the same ones.
    pub(crate) fn residual_curvature(&self, old: &Self, n: usize) -> Option<Vec<f64>> {
        if old.rows() != self.rows() {
            return None;
        }
        let mut y = vec![0.0; n];
        for i in 0..self.rows() {
            let r = self.residuals[i];
            for (k, (new, was)) in self.row(i, n).iter().zip(old.row(i, n)).enumerate() {
                y[k] += 2.0 * (new - was) * r;
            }
        }
        Some(y)
    }

    /// The objective's gradient 2Jᵀr they imply (for the tests: it must be the
    /// problem's own).
    #[cfg(test)]
    fn gradient(&self, n: usize) -> Vec<f64> {
        (0..n)
            .map(|k| {
                2.0 * (0..self.rows())
                    .map(|i| self.residuals[i] * self.row(i, n)[k])
                    .sum::<f64>()
            })
            .collect()
    }
}

/// The starting correction A₀ = a₀I: a hundredth of the Gauss–Newton term's largest
/// diagonal entry (at least 1e-8), small enough not to mask the objective's curvature,
/// large enough that directions the residuals do not see are held by the trust region
/// rather than left flat. Unlike plain BFGS's start it is not rescaled on the first
/// update: it already has the objective's scale, and y♯ᵀy♯/sᵀy♯ would impose the
/// largest curvature seen along one step on every direction.
pub(crate) fn initial_correction(least_squares: &ScaledLeastSquares, n: usize) -> Vec<f64> {
    let zero = vec![0.0; n * n];
    let gauss_newton = least_squares.hessian(&zero, n);
    let largest = (0..n).map(|i| gauss_newton[i * n + i]).fold(0.0, f64::max);
    let a0 = (1e-2 * largest).max(1e-8);
    let mut a = zero;
    for i in 0..n {
        a[i * n + i] = a0;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::super::bfgs::dot;
    use super::*;

    /// sᵀ(2JᵀJ)s.
    fn gauss_newton_curvature(least_squares: &ScaledLeastSquares, s: &[f64], n: usize) -> f64 {
        (0..least_squares.rows())
            .map(|i| 2.0 * dot(least_squares.row(i, n), s).powi(2))
            .sum()
    }

    fn given() -> LeastSquares {
        LeastSquares {
            residuals: vec![0.5, -1.0],
            jacobian: vec![vec![1.0, 2.0, 0.0], vec![0.0, -1.0, 3.0]],
        }
    }

    #[test]
    fn the_gauss_newton_term_is_twice_j_transpose_j_in_scaled_variables() {
        let scale = [2.0, 1.0, 0.5];
        let objective = 0.25 + 1.0;
        let ls = ScaledLeastSquares::new(&given(), &scale, objective).unwrap();
        let b = ls.hessian(&[0.0; 9], 3);
        // Scaled rows: (2, 2, 0) and (0, -1, 1.5).
        let expected = [8.0, 8.0, 0.0, 8.0, 10.0, -3.0, 0.0, -3.0, 4.5];
        assert_eq!(b, expected);
        let s = [0.1, -0.2, 0.3];
        let sbs: f64 = (0..3)
            .map(|i| s[i] * (0..3).map(|j| b[i * 3 + j] * s[j]).sum::<f64>())
            .sum();
        assert!((sbs - gauss_newton_curvature(&ls, &s, 3)).abs() < 1e-15);
        // 2Jᵀr in u: the chain rule of the objective's own gradient.
        assert_eq!(ls.gradient(3), vec![2.0, 4.0, -3.0]);
    }

    #[test]
    fn residuals_that_do_not_make_the_objective_are_refused() {
        let scale = [1.0; 3];
        assert!(ScaledLeastSquares::new(&given(), &scale, 1.25).is_some());
        assert!(ScaledLeastSquares::new(&given(), &scale, 1.26).is_none());
        let mut short = given();
        short.jacobian[1].pop();
        assert!(ScaledLeastSquares::new(&short, &scale, 1.25).is_none());
        let mut nan = given();
        nan.jacobian[0][0] = f64::NAN;
        assert!(ScaledLeastSquares::new(&nan, &scale, 1.25).is_none());
    }

    /// For linear residuals the Jacobian does not change, so y♯ has no residual part
    /// and A learns nothing the Gauss–Newton term already holds.
    #[test]
    fn linear_residuals_have_no_residual_curvature() {
        let scale = [1.0; 3];
        let a = ScaledLeastSquares::new(&given(), &scale, 1.25).unwrap();
        let mut moved = given();
        moved.residuals = vec![2.0, 0.0];
        let b = ScaledLeastSquares::new(&moved, &scale, 4.0).unwrap();
        assert_eq!(b.residual_curvature(&a, 3).unwrap(), vec![0.0; 3]);
        let mut fewer = moved.clone();
        fewer.residuals.pop();
        fewer.jacobian.pop();
        let c = ScaledLeastSquares::new(&fewer, &scale, 4.0).unwrap();
        assert!(c.residual_curvature(&a, 3).is_none());
    }
}
