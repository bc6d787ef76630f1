//! What the SQP solves: the problem's interface ([`NlpProblem`]), what an evaluation
//! returns ([`Values`], [`Jacobians`]) and how it fails ([`EvaluationError`]).

use serde::{Deserialize, Serialize};

use super::LeastSquares;
/// Failure of a function or gradient evaluation at a trial point.
///
/// During the iteration this is not fatal: the step is rejected, the trust region
/// shrinks and a shorter step is tried.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, thiserror::Error)]
#[error("evaluation failed: {message}")]
pub struct EvaluationError {
    /// Why the evaluation failed, for the history and logs.
    pub message: String,
}

impl EvaluationError {
    /// An evaluation error with the given explanation.
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
        }
    }
}

/// Objective and constraint values at one point.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Values {
    /// f(x).
    pub objective: f64,
    /// c_eq(x), driven to zero; length [`NlpProblem::num_equality`].
    pub equality: Vec<f64>,
    /// c_in(x), kept `<= 0`; length [`NlpProblem::num_inequality`].
    pub inequality: Vec<f64>,
}

/// First derivatives at one point, with respect to the unscaled variables x.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Jacobians {
    /// ∇f(x), length n.
    pub objective: Vec<f64>,
    /// One dense row ∇c_eq_i(x) (length n) per equality constraint.
    pub equality: Vec<Vec<f64>>,
    /// One dense row ∇c_in_j(x) (length n) per inequality constraint.
    pub inequality: Vec<Vec<f64>>,
}

/// A smooth nonlinear program with first derivatives.
///
/// Values and gradients are separate calls so that rejected trial points cost only a
/// function evaluation. Both take `&mut self` so that an implementation may cache or
/// warm-start (say, reuse the last converged aeroelastic solution).
pub trait NlpProblem {
    /// Number of variables n.
    fn dimension(&self) -> usize;
    /// Lower and upper bounds, each of length n; all must be finite with `lower < upper`
    /// (they define the scaling).
    fn bounds(&self) -> (Vec<f64>, Vec<f64>);
    /// Number of equality constraints `c_eq(x) = 0`.
    fn num_equality(&self) -> usize;
    /// Number of inequality constraints `c_in(x) <= 0`.
    fn num_inequality(&self) -> usize;
    /// Optional positive scale per variable, `x = lower + scale·u`; `None` means
    /// `upper - lower`, so that the box maps to [0, 1]. Given scales are also the units
    /// of the stationarity test ([`super::KktResidual::stationarity`]); without them that test
    /// is in x itself.
    fn variable_scale(&self) -> Option<Vec<f64>> {
        None
    }
    /// Objective and constraint values at `x` (always within the bounds).
    fn evaluate(&mut self, x: &[f64]) -> Result<Values, EvaluationError>;
    /// Objective gradient and constraint Jacobian rows at `x`; called only at accepted
    /// points, right after [`NlpProblem::evaluate`] at the same `x`.
    fn gradients(&mut self, x: &[f64]) -> Result<Jacobians, EvaluationError>;
    /// Where the objective is a sum of squares Σ rᵢ², the residuals and their Jacobian
    /// at `x`; called right after [`NlpProblem::gradients`] at the same `x`, with
    /// [`super::HessianApproximation::StructuredGaussNewton`]. `None` (the default) means no
    /// such structure, and the Hessian is damped BFGS.
    fn least_squares(&mut self, _x: &[f64]) -> Option<LeastSquares> {
        None
    }
    /// The values at `x` of those constraints that cost little beside
    /// [`NlpProblem::evaluate`] (say, ones that depend on the design alone where the
    /// objective needs a simulation), `None` in place of each that does not; `None`
    /// (the default) where there are none. The solver uses them to correct a trial step
    /// for those constraints' curvature before it pays for an evaluation there
    /// ([`super::SqpSettings::cheap_corrections`]). Each value must be the one
    /// [`NlpProblem::evaluate`] would give at `x`.
    fn cheap_constraints(&mut self, _x: &[f64]) -> Option<CheapValues> {
        None
    }
}

/// The constraint values [`NlpProblem::cheap_constraints`] gives: one entry per
/// constraint, `None` where that constraint is not cheap.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CheapValues {
    /// c_eq(x) where cheap; length [`NlpProblem::num_equality`].
    pub equality: Vec<Option<f64>>,
    /// c_in(x) where cheap; length [`NlpProblem::num_inequality`].
    pub inequality: Vec<Option<f64>>,
}

/// Adapter that makes an [`NlpProblem`] out of two closures.
pub struct ClosureProblem<F, G> {
    lower: Vec<f64>,
    upper: Vec<f64>,
    num_equality: usize,
    num_inequality: usize,
    evaluate: F,
    gradients: G,
}

impl<F, G> ClosureProblem<F, G>
where
    F: FnMut(&[f64]) -> Result<Values, EvaluationError>,
    G: FnMut(&[f64]) -> Result<Jacobians, EvaluationError>,
{
    /// A problem with the given bounds (which fix n), constraint counts, value closure
    /// and gradient closure.
    pub fn new(
        lower: Vec<f64>,
        upper: Vec<f64>,
        num_equality: usize,
        num_inequality: usize,
        evaluate: F,
        gradients: G,
    ) -> Self {
        Self {
            lower,
            upper,
            num_equality,
            num_inequality,
            evaluate,
            gradients,
        }
    }
}

impl<F, G> NlpProblem for ClosureProblem<F, G>
where
    F: FnMut(&[f64]) -> Result<Values, EvaluationError>,
    G: FnMut(&[f64]) -> Result<Jacobians, EvaluationError>,
{
    fn dimension(&self) -> usize {
        self.lower.len()
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (self.lower.clone(), self.upper.clone())
    }
    fn num_equality(&self) -> usize {
        self.num_equality
    }
    fn num_inequality(&self) -> usize {
        self.num_inequality
    }
    fn evaluate(&mut self, x: &[f64]) -> Result<Values, EvaluationError> {
        (self.evaluate)(x)
    }
    fn gradients(&mut self, x: &[f64]) -> Result<Jacobians, EvaluationError> {
        (self.gradients)(x)
    }
}
