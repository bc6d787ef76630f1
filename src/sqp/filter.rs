//! The step-acceptance filter of Fletcher and Leyffer (Math. Programming 91, 2002), in
//! the trust-region form of Fletcher, Leyffer and Toint (SIAM J. Optim. 13, 2002), with
//! the envelope and the switching condition of Wächter and Biegler (SIAM J. Optim. 16,
//! 2005).
//!
//! A trial point is judged by two numbers, the objective f and the l1 violation θ,
//! instead of by one merit `f + νθ`: it is acceptable when no earlier point the filter
//! holds is better in both, by a margin (the envelope):
//!
//! ```text
//! θ ≤ θ_max  and, for every (θⱼ, fⱼ) in the filter and for the current point,
//! θ ≤ (1 − γ_θ)θⱼ  or  f ≤ fⱼ − γ_f θⱼ.
//! ```
//!
//! The l1 merit refuses a step that trades a second-order increase of the violation of a
//! curved constraint for a first-order decrease of the objective (the Maratos effect),
//! whatever ν is above the multipliers; the filter accepts it, and the next QP, whose
//! linearisation sees the violation, removes it. The margin and `θ_max` keep the filter
//! from accepting points that only trade one measure for the other.
//!
//! The switching condition tells which measure a step is for. When the QP predicts an
//! objective reduction Δq that dominates the violation, `Δq ≥ κ θ²`, the step is an
//! *f-type* step and must also reduce f by a fraction of Δq (the trust-region ratio
//! test on f); the point is not added to the filter. Otherwise the step is for
//! feasibility (*θ-type*): it need only be acceptable, and the point it leaves enters
//! the filter, so that the run cannot come back near it.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::exact;

/// How the SQP decides whether to accept a trial point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum StepAcceptance {
    /// The filter of this module, with the l1 merit for the elastic QP's steps.
    #[default]
    Filter,
    /// The ratio of actual to predicted reduction of the l1 exact penalty merit alone.
    L1Merit,
}

/// The envelope's relative margin on the violation.
const GAMMA_VIOLATION: f64 = 1e-5;
/// The envelope's margin on the objective, per unit of an entry's violation.
const GAMMA_OBJECTIVE: f64 = 1e-5;
/// The switching condition's factor κ.
const SWITCHING_FACTOR: f64 = 1.0;
/// `θ_max` in units of the start's violation, and at least this in absolute terms.
const MAX_VIOLATION_FACTOR: f64 = 1e4;

/// The filter: the (violation, objective) pairs that no later iterate may come near.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Filter {
    /// No trial point with a larger l1 violation is acceptable.
    #[serde(with = "exact")]
    max_violation: f64,
    /// The entries' violations.
    #[serde(with = "exact::vec")]
    violations: Vec<f64>,
    /// The entries' objectives, one per violation.
    #[serde(with = "exact::vec")]
    objectives: Vec<f64>,
}

impl Default for Filter {
    fn default() -> Self {
        Self::new(0.0)
    }
}

impl Filter {
    /// An empty filter for a run whose start has l1 violation `start_violation`.
    pub(crate) fn new(start_violation: f64) -> Self {
        Self {
            max_violation: MAX_VIOLATION_FACTOR * start_violation.max(1.0),
            violations: Vec::new(),
            objectives: Vec::new(),
        }
    }

    /// Whether `(violation, objective)` is acceptable to the filter and to the current
    /// point `current`, with `noise` the round-off of an objective comparison.
    pub(crate) fn accepts(
        &self,
        violation: f64,
        objective: f64,
        current: (f64, f64),
        noise: f64,
    ) -> bool {
        let outside = |(theta, f): (f64, f64)| {
            violation <= (1.0 - GAMMA_VIOLATION) * theta
                || objective <= f - GAMMA_OBJECTIVE * theta + noise
        };
        violation <= self.max_violation
            && outside(current)
            && self
                .violations
                .iter()
                .zip(&self.objectives)
                .all(|(t, f)| outside((*t, *f)))
    }

    /// Adds a point, dropping the entries it dominates.
    pub(crate) fn add(&mut self, violation: f64, objective: f64) {
        let (mut violations, mut objectives): (Vec<f64>, Vec<f64>) = self
            .violations
            .iter()
            .zip(&self.objectives)
            .filter(|(t, f)| !(**t >= violation && **f >= objective))
            .map(|(t, f)| (*t, *f))
            .unzip();
        violations.push(violation);
        objectives.push(objective);
        self.violations = violations;
        self.objectives = objectives;
    }

    /// Whether a step that the QP predicts to reduce the objective by
    /// `predicted_objective_reduction`, from a point of l1 violation `violation`, is
    /// for the objective (f-type) rather than for feasibility.
    pub(crate) fn is_objective_step(predicted_objective_reduction: f64, violation: f64) -> bool {
        predicted_objective_reduction > 0.0
            && predicted_objective_reduction >= SWITCHING_FACTOR * violation * violation
    }

    /// Number of entries (for tests and records).
    #[cfg(test)]
    fn len(&self) -> usize {
        self.violations.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_envelope_refuses_points_near_an_entry_and_adding_drops_dominated_ones() {
        let mut filter = Filter::new(0.0);
        filter.add(1.0, 5.0);
        filter.add(0.1, 6.0);
        assert_eq!(filter.len(), 2);
        let far = (10.0, 100.0);
        // Better in the violation than every entry, or in the objective.
        assert!(filter.accepts(0.05, 7.0, far, 0.0));
        assert!(filter.accepts(2.0, 4.0, far, 0.0));
        // Between the entries: better violation than the first, better objective than
        // the second.
        assert!(filter.accepts(0.5, 5.5, far, 0.0));
        // Dominated by an entry, or within its margin.
        assert!(!filter.accepts(1.0, 5.0, far, 0.0));
        assert!(!filter.accepts(0.1, 6.0 - 1e-7, far, 0.0));
        assert!(!filter.accepts(1.5, 5.5, far, 0.0));
        // The current point counts like an entry.
        assert!(!filter.accepts(0.05, 7.0, (0.05, 7.0), 0.0));
        // Nothing beyond the largest violation allowed.
        assert!(!filter.accepts(1e4 + 1.0, -1e9, far, 0.0));
        // A point better in both drops both entries.
        filter.add(0.05, 4.0);
        assert_eq!(filter.len(), 1);
    }

    #[test]
    fn the_switching_condition_wants_the_objective_reduction_to_dominate() {
        assert!(Filter::is_objective_step(1e-4, 1e-3));
        assert!(!Filter::is_objective_step(1e-4, 1e-1));
        assert!(!Filter::is_objective_step(-1e-4, 0.0));
        assert!(!Filter::is_objective_step(0.0, 0.0));
    }
}
