//! The inequality constraints of the rotor problem, listed once from the problem's
//! `optimization` section and its flight conditions: their names, values and gradients
//! all come from the one list, so a new kind of constraint (modal damping, say) is one
//! more variant here.
//!
//! Where each applies: the frequency bands once, in the modes of the first condition
//! (they depend on the flight only through the reference pitch); a hover damping
//! constraint once per distinct C_W/σ among its conditions (every condition by
//! default); a forward-flight one once per distinct flight among the conditions it
//! names (the first by default); mass and inertia once. The list is the first
//! condition's constraints in the order they had before there were several conditions,
//! then each further condition's, so that a single-condition problem's list, and its
//! names, are what they were.

use std::collections::BTreeMap;

use crate::analysis::Analysis;
use crate::modes::{Mode, ModeSet};
use crate::output::Output;
use crate::problem::{
    DampingConstraint, DesignVariable, Flight, ModeKind, Optimization, Problem, StabilityFlight,
};
use crate::sensitivity::{Gradient, Sensitivities};
use crate::sqp::EvaluationError;
use crate::structure::DofKind;

use super::{autorotational_inertia, blade_mass, mass_and_inertia_derivatives};

/// One inequality constraint `g(x) <= 0`.
#[derive(Debug, Clone, PartialEq)]
pub enum Constraint {
    /// A rotating frequency at or above `bound` /rev.
    FrequencyMin {
        /// The kind of mode.
        mode: ModeKind,
        /// 1 for the lowest of its kind.
        index: usize,
        /// Lowest allowed frequency, /rev.
        bound: f64,
    },
    /// A rotating frequency at or below `bound` /rev.
    FrequencyMax {
        /// The kind of mode.
        mode: ModeKind,
        /// 1 for the lowest of its kind.
        index: usize,
        /// Highest allowed frequency, /rev.
        bound: f64,
    },
    /// A mode's damping ratio at or above `bound`.
    DampingMin {
        /// The kind of mode.
        mode: ModeKind,
        /// 1 for the lowest of its kind.
        index: usize,
        /// Lowest allowed damping ratio.
        bound: f64,
        /// Where the stability is analysed.
        case: StabilityCase,
        /// The advance ratio of the case's condition (for its name).
        advance_ratio: f64,
        /// Its C_W/σ (for its name).
        weight_coefficient: f64,
    },
    /// Blade mass at most `ratio` times the starting design's.
    MassMax {
        /// The allowed ratio.
        ratio: f64,
    },
    /// Autorotational inertia at least `ratio` times the starting design's.
    InertiaMin {
        /// The required ratio.
        ratio: f64,
    },
}

/// What a constraint is measured against: the starting design's mass and inertia.
#[derive(Debug, Clone, Copy)]
pub struct Reference {
    /// Blade mass of the starting design.
    pub mass: f64,
    /// Autorotational inertia of the starting design.
    pub inertia: f64,
}

/// The constraints of an optimization section over the objective's flight conditions
/// `flights` (the first is the design point), in the order of the SQP's inequality
/// vector: frequency bands (min before max), then the damping constraints of the first
/// condition, then mass, then inertia; then the damping constraints of each further
/// condition, in the order of `o.damping`.
pub(super) fn list(o: &Optimization, flights: &[Flight]) -> Vec<Constraint> {
    let mut list = Vec::new();
    for band in &o.frequency_bands {
        if let Some(bound) = band.min {
            list.push(Constraint::FrequencyMin {
                mode: band.mode,
                index: band.index,
                bound,
            });
        }
        if let Some(bound) = band.max {
            list.push(Constraint::FrequencyMax {
                mode: band.mode,
                index: band.index,
                bound,
            });
        }
    }
    let damping_in = |condition: usize| {
        o.damping
            .iter()
            .filter(move |d| applies_in(d, flights).contains(&condition))
            .map(move |d| Constraint::DampingMin {
                mode: d.mode,
                index: d.index,
                bound: d.min_damping_ratio,
                case: StabilityCase::of(d, condition),
                advance_ratio: flights[condition].advance_ratio,
                weight_coefficient: flights[condition].weight_coefficient_over_solidity,
            })
    };
    list.extend(damping_in(0));
    if let Some(ratio) = o.max_mass_ratio {
        list.push(Constraint::MassMax { ratio });
    }
    if let Some(ratio) = o.min_inertia_ratio {
        list.push(Constraint::InertiaMin { ratio });
    }
    for condition in 1..flights.len() {
        list.extend(damping_in(condition));
    }
    list
}

/// The conditions (indices into `flights`) where damping constraint `d` is evaluated:
/// of those it names (by default every one in hover, the first in forward flight),
/// the first of each distinct hover weight (hover) or flight (forward flight), in
/// increasing order. Two conditions that fly the stability analysis alike give one
/// constraint, not the same one twice.
pub(crate) fn applies_in(d: &DampingConstraint, flights: &[Flight]) -> Vec<usize> {
    let named: Vec<usize> = match (&d.conditions, d.flight) {
        (Some(listed), _) => listed.clone(),
        (None, StabilityFlight::Hover) => (0..flights.len()).collect(),
        (None, StabilityFlight::ForwardFlight) => vec![0],
    };
    let alike = |a: &Flight, b: &Flight| {
        a.weight_coefficient_over_solidity == b.weight_coefficient_over_solidity
            && (d.flight == StabilityFlight::Hover || a.advance_ratio == b.advance_ratio)
    };
    let mut applies: Vec<usize> = named
        .iter()
        .map(|&c| {
            (0..c)
                .find(|&j| alike(&flights[j], &flights[c]))
                .unwrap_or(c)
        })
        .collect();
    applies.sort_unstable();
    applies.dedup();
    applies
}

fn mode_name(mode: ModeKind, index: usize) -> String {
    crate::modes::mode_name(mode.into(), index)
}

/// The kept mode of `analysis` named `kind` `index`.
fn kept_mode(analysis: &Analysis, kind: ModeKind, index: usize) -> Option<&Mode> {
    kept_in(&analysis.model.modes, kind, index)
}

fn kept_in(modes: &ModeSet, kind: ModeKind, index: usize) -> Option<&Mode> {
    let kind = DofKind::from(kind);
    modes
        .kept
        .iter()
        .map(|&i| &modes.all[i])
        .find(|m| m.kind == kind && m.kind_index == index)
}

/// A kept mode's rotating frequency, /rev.
fn frequency(analysis: &Analysis, kind: ModeKind, index: usize) -> f64 {
    kept_mode(analysis, kind, index)
        .map(|m| m.frequency_per_rev)
        .expect("validation keeps band modes among the kept ones")
}

/// Why the design `analysis` solves cannot be held to `constraints`: a mode that a
/// frequency or damping constraint names has no clear identity there
/// ([`Mode::identity_warning`]), so the constraint would read whichever of a mixture
/// took the name. The optimiser refuses such a design as it refuses one that does not
/// trim, and steps back towards designs whose modes name themselves: an optimum found
/// by reading a torsion floor on a half-flap mode is no optimum (a start of the
/// several-starts study reached a 28% lower objective that way).
pub(super) fn identity_refusal(constraints: &[Constraint], analysis: &Analysis) -> Option<String> {
    constraints.iter().filter_map(Constraint::mode).find_map(|(kind, index)| {
        let warning = kept_mode(analysis, kind, index)?.identity_warning()?;
        Some(format!(
            "the design is refused because {} is constrained and its name is a guess ({warning})",
            mode_name(kind, index)
        ))
    })
}

/// Where a damping constraint's stability analysis runs: the flight, the Floquet steps
/// (zero in hover, where there are none) and the condition flown. Constraints sharing
/// one share the analysis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct StabilityCase {
    /// Hover or forward flight.
    pub flight: StabilityFlight,
    /// Runge–Kutta steps a revolution of the Floquet transition matrix (0 in hover).
    pub steps: usize,
    /// The objective's flight condition (index) whose flight is analysed, in hover at
    /// its C_W/σ: the first of those alike ([`applies_in`]).
    pub condition: usize,
}

impl StabilityCase {
    /// The case of damping constraint `d` in condition `condition`.
    fn of(d: &DampingConstraint, condition: usize) -> Self {
        StabilityCase {
            flight: d.flight,
            steps: match d.flight {
                StabilityFlight::Hover => 0,
                StabilityFlight::ForwardFlight => d.floquet_steps,
            },
            condition,
        }
    }
}

/// The damping ratios (`damping_ratio_lag_1`, …) of each stability case a design's
/// constraints need, with their gradients when the gradients are asked for.
pub type Damping = BTreeMap<StabilityCase, BTreeMap<Output, Gradient>>;

/// The stability cases the constraints need, each once.
pub(super) fn stability_cases(constraints: &[Constraint]) -> Vec<StabilityCase> {
    let mut cases: Vec<StabilityCase> = constraints.iter().filter_map(Constraint::case).collect();
    cases.sort();
    cases.dedup();
    cases
}

/// The design `problem`, flown in the case's condition, in the case's flight (hover at
/// the condition's C_W/σ, or the condition's forward flight).
pub(super) fn stability_problem(problem: &Problem, case: StabilityCase) -> Problem {
    let mut p = problem.derived();
    if case.flight == StabilityFlight::Hover {
        p.flight.advance_ratio = 0.0;
    }
    p
}

impl Constraint {
    /// The mode a frequency or damping constraint names.
    pub fn mode(&self) -> Option<(ModeKind, usize)> {
        match *self {
            Constraint::FrequencyMin { mode, index, .. }
            | Constraint::FrequencyMax { mode, index, .. }
            | Constraint::DampingMin { mode, index, .. } => Some((mode, index)),
            Constraint::MassMax { .. } | Constraint::InertiaMin { .. } => None,
        }
    }

    /// The stability case of a damping constraint.
    pub fn case(&self) -> Option<StabilityCase> {
        match *self {
            Constraint::DampingMin { case, .. } => Some(case),
            _ => None,
        }
    }

    /// The damping ratio output a damping constraint reads, from its case.
    fn damping<'a>(&self, damping: &'a Damping) -> Result<&'a Gradient, EvaluationError> {
        let Constraint::DampingMin {
            mode, index, case, ..
        } = *self
        else {
            unreachable!("only damping constraints read damping ratios")
        };
        let output = Output::DampingRatio {
            kind: mode.into(),
            index,
        };
        let flight = case.flight;
        damping
            .get(&case)
            .and_then(|outputs| outputs.get(&output))
            .ok_or_else(|| {
                EvaluationError::new(format!(
                    "no exponent of the {flight:?} stability analysis could be labelled {} (fewer exponents than kept modes: the eigenanalysis failed): the design is taken as failed",
                    mode_name(mode, index)
                ))
            })
    }

    /// A label for tables and plots, e.g. `lag 2 ≥ 4.15/rev`.
    pub fn name(&self) -> String {
        match self {
            Constraint::FrequencyMin { mode, index, bound } => {
                format!("{} ≥ {bound}/rev", mode_name(*mode, *index))
            }
            Constraint::FrequencyMax { mode, index, bound } => {
                format!("{} ≤ {bound}/rev", mode_name(*mode, *index))
            }
            Constraint::DampingMin {
                mode,
                index,
                bound,
                case,
                advance_ratio,
                weight_coefficient,
            } => {
                // The first condition's keep the names they had with one condition.
                let place = match (case.flight, case.condition) {
                    (StabilityFlight::Hover, 0) => "hover".to_string(),
                    (StabilityFlight::ForwardFlight, 0) => "forward flight".to_string(),
                    (StabilityFlight::Hover, _) => format!("hover, C_W/σ {weight_coefficient}"),
                    (StabilityFlight::ForwardFlight, _) => {
                        format!("forward flight, μ {advance_ratio}, C_W/σ {weight_coefficient}")
                    }
                };
                format!("{} damping ≥ {bound} ({place})", mode_name(*mode, *index))
            }
            Constraint::MassMax { ratio } => format!("mass ≤ {ratio} × start"),
            Constraint::InertiaMin { ratio } => format!("inertia ≥ {ratio} × start"),
        }
    }

    /// g at the design `problem` whose trimmed analysis is `analysis` and whose damping
    /// ratios are `damping`; an error where a constrained mode cannot be found.
    pub fn value(
        &self,
        problem: &Problem,
        analysis: &Analysis,
        damping: &Damping,
        reference: &Reference,
    ) -> Result<f64, EvaluationError> {
        Ok(match *self {
            Constraint::DampingMin { bound, .. } => bound - self.damping(damping)?.value,
            _ => self
                .value_from(problem, reference, |mode, index| {
                    Some(frequency(analysis, mode, index))
                })
                .expect("only a damping constraint needs the damping"),
        })
    }

    /// g where it needs no trimmed analysis: a frequency band's from the design's modes
    /// `modes` (those the forward-flight model computes, at the reference pitch), the
    /// mass and inertia in closed form; `None` for a damping constraint, and for a band
    /// whose mode is not kept or whose name is a guess there (the evaluation refuses
    /// such a design, [`identity_refusal`]).
    pub fn design_value(
        &self,
        problem: &Problem,
        modes: &ModeSet,
        reference: &Reference,
    ) -> Option<f64> {
        self.value_from(problem, reference, |mode, index| {
            kept_in(modes, mode, index)
                .filter(|m| m.identity_warning().is_none())
                .map(|m| m.frequency_per_rev)
        })
    }

    /// g of every kind but damping (`None`), the frequencies read by `frequency`.
    fn value_from(
        &self,
        problem: &Problem,
        reference: &Reference,
        frequency: impl Fn(ModeKind, usize) -> Option<f64>,
    ) -> Option<f64> {
        match *self {
            Constraint::FrequencyMin { mode, index, bound } => {
                Some(bound - frequency(mode, index)?)
            }
            Constraint::FrequencyMax { mode, index, bound } => {
                Some(frequency(mode, index)? - bound)
            }
            Constraint::MassMax { ratio } => Some(blade_mass(problem) / reference.mass - ratio),
            Constraint::DampingMin { .. } => None,
            Constraint::InertiaMin { ratio } => {
                Some(ratio - autorotational_inertia(problem) / reference.inertia)
            }
        }
    }

    /// ∇g over the design variables, from the design's sensitivities (and its damping
    /// ratios' gradients).
    pub fn gradient(
        &self,
        problem: &Problem,
        variables: &[DesignVariable],
        sensitivities: &Sensitivities,
        damping: &Damping,
        reference: &Reference,
    ) -> Result<Vec<f64>, EvaluationError> {
        // Mass and inertia in closed form, for whichever property each variable is.
        let closed_form = |derivative: &dyn Fn(&DesignVariable) -> f64| -> Vec<f64> {
            variables.iter().map(derivative).collect()
        };
        Ok(match *self {
            Constraint::FrequencyMin { mode, index, .. } => sensitivities.outputs
                [&Output::frequency(mode.into(), index)]
                .gradient
                .iter()
                .map(|g| -g)
                .collect(),
            Constraint::FrequencyMax { mode, index, .. } => sensitivities.outputs
                [&Output::frequency(mode.into(), index)]
                .gradient
                .clone(),
            Constraint::DampingMin { .. } => {
                self.damping(damping)?.gradient.iter().map(|g| -g).collect()
            }
            Constraint::MassMax { .. } => closed_form(&|v| {
                mass_and_inertia_derivatives(problem, v.kind, v.element).0 / reference.mass
            }),
            Constraint::InertiaMin { .. } => closed_form(&|v| {
                // A plain 0 where the property moves no inertia (not −0).
                match mass_and_inertia_derivatives(problem, v.kind, v.element).1 {
                    0.0 => 0.0,
                    d => -d / reference.inertia,
                }
            }),
        })
    }
}
