//! Where a run stands: the iteration state a checkpoint holds ([`SqpState`]), its
//! status, KKT measures and history records, and the final result.

use serde::{Deserialize, Serialize};

use super::*;
/// Where a run stands. Only [`SqpStatus::Converged`] is success.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SqpStatus {
    /// Still iterating (also what an interrupted run reports).
    Running,
    /// All three KKT criteria (stationarity, feasibility, complementarity) are met.
    Converged,
    /// The iteration limit was reached first; the point is not a verified optimum.
    MaxIterations,
    /// The QP model has predicted no more than round-off reduction of the merit function
    /// for several iterations while the KKT tolerances are not met (tolerances tighter
    /// than the problem's precision allows, or inaccurate gradients); not verified.
    SmallStep,
    /// Steps kept being rejected (poor model or failing evaluations) until the trust
    /// radius fell below its minimum; not verified.
    TrustRegionCollapsed,
    /// No progress is possible and the constraints are still violated: probably a local
    /// minimiser of infeasibility.
    LocallyInfeasible,
}

impl SqpStatus {
    /// True only when the KKT conditions were met.
    pub fn is_converged(&self) -> bool {
        matches!(self, SqpStatus::Converged)
    }
}

/// First-order optimality measures.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct KktResidual {
    /// `‖v − P(v − ∇_v L / D)‖∞`, with `L = f + μᵀc_eq + λᵀc_in`, `P` the projection onto
    /// the bounds, and `v` the variables the problem states its scales in: `x / scale`
    /// with [`NlpProblem::variable_scale`], x itself without. `D = max(1, ‖∇_v f‖∞,
    /// max_i |μ_i|‖∇_v c_eq,i‖∞, max_j |λ_j|‖∇_v c_in,j‖∞)`: the Lagrangian gradient
    /// relative to its largest term (absolute below 1), with the components that push
    /// against an active bound removed (those are bound multipliers). So the test reads
    /// the same whatever the bounds are, and a tolerance near 1e-8 is reachable in
    /// double precision whenever the terms themselves are accurate.
    pub stationarity: f64,
    /// Largest constraint violation, `max(|c_eq|∞, max_j c_in_j⁺)`.
    pub feasibility: f64,
    /// `max_j |λ_j c_in,j| / max(1, λ_j)`: the product for small multipliers, and for
    /// large ones the distance of the constraint from active in its own units, which
    /// round-off limits to about the feasibility tolerance whatever the multiplier is.
    pub complementarity: f64,
}

impl KktResidual {
    /// Whether each measure is within its tolerance from `settings`.
    pub fn is_satisfied(&self, settings: &SqpSettings) -> bool {
        self.stationarity <= settings.stationarity_tolerance
            && self.feasibility <= settings.feasibility_tolerance
            && self.complementarity <= settings.complementarity_tolerance
    }
}

/// What happened to the step of one iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum StepOutcome {
    /// The QP step was accepted.
    Accepted,
    /// The QP step was not good enough but its second-order correction was accepted.
    AcceptedCorrection,
    /// The merit function did not decrease enough; the trust region shrank.
    Rejected,
    /// The function evaluation at the trial point failed; the trust region shrank.
    EvaluationFailed,
    /// The gradient evaluation at an otherwise acceptable point failed; the step was
    /// rejected and the trust region shrank.
    GradientFailed,
    /// Clarabel could not solve the QP even with regularisation and elastic mode; the
    /// trust region shrank.
    QpFailed,
    /// No step was attempted because the run stopped at this iterate.
    NoStep,
}

/// One line of the iteration history: the iterate at which iteration `iteration` solved
/// its QP, its KKT measures, and what became of the step taken from it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// Iteration number, from 0.
    pub iteration: usize,
    /// Iterate, unscaled.
    pub x: Vec<f64>,
    /// f(x).
    pub objective: f64,
    /// c_eq(x).
    pub equality: Vec<f64>,
    /// c_in(x).
    pub inequality: Vec<f64>,
    /// Largest constraint violation.
    pub max_violation: f64,
    /// Equality multipliers μ from this iteration's QP.
    pub multipliers_equality: Vec<f64>,
    /// Inequality multipliers λ ≥ 0 from this iteration's QP (thresholded).
    pub multipliers_inequality: Vec<f64>,
    /// KKT measures at `x` with these multipliers.
    pub kkt: KktResidual,
    /// Trust radius used for this iteration's QP.
    pub trust_radius: f64,
    /// l1 penalty used for the acceptance test.
    pub penalty: f64,
    /// Whether the QP had to be solved in elastic mode.
    pub elastic: bool,
    /// What happened to the step.
    pub outcome: StepOutcome,
    /// Function evaluations so far (failed ones included).
    pub evaluations: usize,
    /// Gradient evaluations so far (failed ones included).
    pub gradient_evaluations: usize,
    /// Status after this iteration.
    pub status: SqpStatus,
}

/// The complete iteration state: enough to resume a run exactly.
///
/// Floats are serialised as exact decimal strings so that a JSON checkpoint resumes
/// bitwise-identically. Resume with the same problem and the same [`SqpSettings`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SqpState {
    #[serde(with = "exact::vec")]
    pub(super) lower: Vec<f64>,
    #[serde(with = "exact::vec")]
    pub(super) upper: Vec<f64>,
    #[serde(with = "exact::vec")]
    pub(super) scale: Vec<f64>,
    /// Upper bounds in scaled variables (lower ones are 0).
    #[serde(with = "exact::vec")]
    pub(super) u_upper: Vec<f64>,
    /// The units of the stationarity test per variable ([`KktResidual::stationarity`]):
    /// the problem's own scales, or 1 (x itself). Empty in checkpoints from before the
    /// field, which were all of problems with their own scales: then `scale`.
    #[serde(default, with = "exact::vec")]
    pub(super) kkt_scale: Vec<f64>,
    /// Current iterate, scaled.
    #[serde(with = "exact::vec")]
    pub(super) u: Vec<f64>,
    #[serde(with = "exact")]
    pub(super) objective: f64,
    #[serde(with = "exact::vec")]
    pub(super) c_eq: Vec<f64>,
    #[serde(with = "exact::vec")]
    pub(super) c_in: Vec<f64>,
    /// Gradient and Jacobians with respect to u, Jacobians row-major.
    #[serde(with = "exact::vec")]
    pub(super) grad: Vec<f64>,
    #[serde(with = "exact::vec")]
    pub(super) jac_eq: Vec<f64>,
    #[serde(with = "exact::vec")]
    pub(super) jac_in: Vec<f64>,
    /// Hessian approximation in u, n×n row-major.
    #[serde(with = "exact::vec")]
    pub(super) hessian: Vec<f64>,
    pub(super) hessian_updated: bool,
    /// The objective's residuals and their Jacobian at the iterate, where the problem
    /// gives them and the structured Hessian is asked for ([`structured`]).
    #[serde(default)]
    pub(super) least_squares: Option<structured::ScaledLeastSquares>,
    /// The structured Hessian's learnt part A (`hessian` is 2JᵀJ + A), n×n row-major.
    #[serde(default, with = "exact::vec")]
    pub(super) correction: Vec<f64>,
    #[serde(with = "exact::vec")]
    pub(super) mult_eq: Vec<f64>,
    #[serde(with = "exact::vec")]
    pub(super) mult_in: Vec<f64>,
    #[serde(with = "exact")]
    pub(super) trust_radius: f64,
    #[serde(with = "exact")]
    pub(super) penalty: f64,
    /// The step-acceptance filter ([`filter`]), empty under [`StepAcceptance::L1Merit`].
    /// A checkpoint from before the filter resumes with an empty one (and the largest
    /// violation of a feasible start).
    #[serde(default)]
    pub(super) filter: filter::Filter,
    pub(super) iteration: usize,
    pub(super) evaluations: usize,
    pub(super) gradient_evaluations: usize,
    /// Consecutive iterations whose predicted reduction was at round-off level.
    pub(super) stalled: usize,
    pub(super) status: SqpStatus,
    #[serde(with = "exact")]
    pub(super) kkt_stationarity: f64,
    #[serde(with = "exact")]
    pub(super) kkt_feasibility: f64,
    #[serde(with = "exact")]
    pub(super) kkt_complementarity: f64,
}

impl SqpState {
    /// Current iterate, unscaled.
    pub fn x(&self) -> Vec<f64> {
        to_x(&self.lower, &self.upper, &self.scale, &self.u)
    }
    /// Current iterate in scaled variables.
    pub fn scaled_x(&self) -> &[f64] {
        &self.u
    }
    /// f at the current iterate.
    pub fn objective(&self) -> f64 {
        self.objective
    }
    /// c_eq at the current iterate.
    pub fn equality(&self) -> &[f64] {
        &self.c_eq
    }
    /// c_in at the current iterate.
    pub fn inequality(&self) -> &[f64] {
        &self.c_in
    }
    /// Largest constraint violation at the current iterate.
    pub fn max_violation(&self) -> f64 {
        max_violation(&self.c_eq, &self.c_in)
    }
    /// Latest equality multiplier estimates μ.
    pub fn multipliers_equality(&self) -> &[f64] {
        &self.mult_eq
    }
    /// Latest inequality multiplier estimates λ ≥ 0.
    pub fn multipliers_inequality(&self) -> &[f64] {
        &self.mult_in
    }
    /// Hessian approximation in scaled variables, n×n row-major.
    pub fn hessian(&self) -> &[f64] {
        &self.hessian
    }
    /// Current trust radius (scaled ∞-norm).
    pub fn trust_radius(&self) -> f64 {
        self.trust_radius
    }
    /// Current l1 penalty.
    pub fn penalty(&self) -> f64 {
        self.penalty
    }
    /// Iterations done.
    pub fn iteration(&self) -> usize {
        self.iteration
    }
    /// Function evaluations so far (failed ones included).
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }
    /// Gradient evaluations so far (failed ones included).
    pub fn gradient_evaluations(&self) -> usize {
        self.gradient_evaluations
    }
    /// Run status.
    pub fn status(&self) -> SqpStatus {
        self.status
    }
    /// KKT measures from the latest iteration (infinite before the first).
    pub fn kkt(&self) -> KktResidual {
        KktResidual {
            stationarity: self.kkt_stationarity,
            feasibility: self.kkt_feasibility,
            complementarity: self.kkt_complementarity,
        }
    }
    /// The outcome so far, with the given history.
    pub fn result(&self, history: Vec<IterationRecord>) -> SqpResult {
        SqpResult {
            status: self.status,
            x: self.x(),
            objective: self.objective,
            equality: self.c_eq.clone(),
            inequality: self.c_in.clone(),
            multipliers_equality: self.mult_eq.clone(),
            multipliers_inequality: self.mult_in.clone(),
            kkt: self.kkt(),
            iterations: self.iteration,
            evaluations: self.evaluations,
            gradient_evaluations: self.gradient_evaluations,
            history,
        }
    }

    /// The QP at the current iterate with these constraint constants and step limits.
    pub(super) fn qp_data<'a>(
        &'a self,
        c_eq: &'a [f64],
        c_in: &'a [f64],
        lower: &'a [f64],
        upper: &'a [f64],
    ) -> qp::QpData<'a> {
        qp::QpData {
            n: self.u.len(),
            hessian: &self.hessian,
            grad: &self.grad,
            jac_eq: &self.jac_eq,
            c_eq,
            jac_in: &self.jac_in,
            c_in,
            lower,
            upper,
        }
    }

    /// Step limits: the bounds intersected with a box of the given radius.
    pub(super) fn step_box(&self, r: f64) -> (Vec<f64>, Vec<f64>) {
        let lo = self.u.iter().map(|u| (-r).max(-u)).collect();
        let hi = self
            .u
            .iter()
            .zip(&self.u_upper)
            .map(|(u, h)| r.min(h - u))
            .collect();
        (lo, hi)
    }
}

/// Final outcome of [`Sqp::solve`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SqpResult {
    /// Why the run stopped; check [`SqpStatus::is_converged`].
    pub status: SqpStatus,
    /// Final iterate, unscaled.
    pub x: Vec<f64>,
    /// f(x).
    pub objective: f64,
    /// c_eq(x).
    pub equality: Vec<f64>,
    /// c_in(x).
    pub inequality: Vec<f64>,
    /// Equality multipliers μ (convention ∇f + J_eqᵀμ + J_inᵀλ + bound terms = 0).
    pub multipliers_equality: Vec<f64>,
    /// Inequality multipliers λ ≥ 0.
    pub multipliers_inequality: Vec<f64>,
    /// KKT measures at `x`.
    pub kkt: KktResidual,
    /// Iterations done.
    pub iterations: usize,
    /// Function evaluations (failed ones included).
    pub evaluations: usize,
    /// Gradient evaluations (failed ones included).
    pub gradient_evaluations: usize,
    /// One record per iteration.
    pub history: Vec<IterationRecord>,
}
