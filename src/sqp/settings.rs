//! The solver's settings ([`SqpSettings`]) and their check.

use serde::{Deserialize, Serialize};

use super::{HessianApproximation, SqpError, StepAcceptance};
/// Solver settings. Lengths (trust radii) are in scaled variables, where the bounds box
/// is [0, 1] per variable by default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SqpSettings {
    /// Iterations (QP solves followed by a step attempt, accepted or not) before giving
    /// up with [`super::SqpStatus::MaxIterations`].
    pub max_iterations: usize,
    /// Tolerance on the projected Lagrangian gradient relative to the size of its
    /// terms, see [`super::KktResidual::stationarity`].
    pub stationarity_tolerance: f64,
    /// Tolerance on the largest constraint violation, in the constraints' own units.
    pub feasibility_tolerance: f64,
    /// Tolerance on the largest |λ_j c_in_j| / max(1, λ_j), see
    /// [`super::KktResidual::complementarity`].
    pub complementarity_tolerance: f64,
    /// Initial trust radius (move limit), ∞-norm in scaled variables.
    pub initial_trust_radius: f64,
    /// Largest trust radius.
    pub max_trust_radius: f64,
    /// The run stops with [`super::SqpStatus::TrustRegionCollapsed`] when the radius falls below
    /// this.
    pub min_trust_radius: f64,
    /// Initial l1 penalty ν; it only grows, to stay above the multipliers.
    pub initial_penalty: f64,
    /// ν is raised to at least this factor times the largest multiplier magnitude.
    pub penalty_factor: f64,
    /// Upper limit on ν.
    pub max_penalty: f64,
    /// Smallest ratio of actual to predicted merit reduction for accepting a step.
    pub acceptance_ratio: f64,
    /// Inequality multipliers below this (relative to the largest |multiplier|, at least
    /// absolute) are taken as zero: interior-point duals of inactive constraints are
    /// small but not zero.
    pub multiplier_threshold: f64,
    /// Try a second-order correction before rejecting a step.
    pub second_order_correction: bool,
    /// At most this many second-order corrections of each trial step for the curvature
    /// of the constraints the problem evaluates cheaply
    /// ([`super::NlpProblem::cheap_constraints`]), made before the step is evaluated
    /// (a correction that cannot descend halves the step instead, and counts as one);
    /// 0 evaluates the QP's step as it is.
    pub cheap_corrections: usize,
    /// Gap and feasibility tolerance for Clarabel on the QP subproblem; it should be
    /// well below the KKT tolerances.
    pub qp_tolerance: f64,
    /// Clarabel iteration limit per QP.
    pub qp_max_iterations: u32,
    /// The Lagrangian Hessian's approximation.
    pub hessian: HessianApproximation,
    /// The rule that accepts or refuses trial points.
    pub step_acceptance: StepAcceptance,
}

impl Default for SqpSettings {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            stationarity_tolerance: 1e-8,
            feasibility_tolerance: 1e-9,
            complementarity_tolerance: 1e-9,
            initial_trust_radius: 0.1,
            max_trust_radius: 1.0,
            min_trust_radius: 1e-12,
            initial_penalty: 1.0,
            penalty_factor: 1.5,
            max_penalty: 1e10,
            acceptance_ratio: 0.1,
            multiplier_threshold: 1e-8,
            second_order_correction: true,
            cheap_corrections: 3,
            qp_tolerance: 1e-11,
            qp_max_iterations: 200,
            hessian: HessianApproximation::default(),
            step_acceptance: StepAcceptance::default(),
        }
    }
}

impl SqpSettings {
    pub(super) fn validate(&self) -> Result<(), SqpError> {
        let positive = [
            ("stationarity_tolerance", self.stationarity_tolerance),
            ("feasibility_tolerance", self.feasibility_tolerance),
            ("complementarity_tolerance", self.complementarity_tolerance),
            ("initial_trust_radius", self.initial_trust_radius),
            ("max_trust_radius", self.max_trust_radius),
            ("min_trust_radius", self.min_trust_radius),
            ("initial_penalty", self.initial_penalty),
            ("max_penalty", self.max_penalty),
            ("qp_tolerance", self.qp_tolerance),
        ];
        for (name, v) in positive {
            if !(v > 0.0 && v.is_finite()) {
                return Err(SqpError::InvalidSettings(format!(
                    "{name} must be positive and finite, got {v}"
                )));
            }
        }
        if !(self.acceptance_ratio > 0.0 && self.acceptance_ratio < 1.0) {
            return Err(SqpError::InvalidSettings(
                "acceptance_ratio must lie in (0, 1)".into(),
            ));
        }
        if self.penalty_factor.is_nan()
            || self.penalty_factor < 1.0
            || self.multiplier_threshold.is_nan()
            || self.multiplier_threshold < 0.0
        {
            return Err(SqpError::InvalidSettings(
                "penalty_factor must be >= 1 and multiplier_threshold >= 0".into(),
            ));
        }
        Ok(())
    }
}
