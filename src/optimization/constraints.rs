//! The inequality constraints of the rotor problem, listed once from the problem's
//! `optimization` section: their names, values and gradients all come from the one
//! list, so a new kind of constraint (modal damping, say) is one more variant here.

use crate::analysis::Analysis;
use crate::problem::{DesignKind, DesignVariable, ModeKind, Optimization, Problem};
use crate::sensitivity::Sensitivities;

use super::{autorotational_inertia, blade_mass, nsm_station};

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

/// The constraints of an optimization section, in the order of the SQP's inequality
/// vector: frequency bands (min before max), then mass, then inertia.
pub fn list(o: &Optimization) -> Vec<Constraint> {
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
    if let Some(ratio) = o.max_mass_ratio {
        list.push(Constraint::MassMax { ratio });
    }
    if let Some(ratio) = o.min_inertia_ratio {
        list.push(Constraint::InertiaMin { ratio });
    }
    list
}

fn mode_name(mode: ModeKind, index: usize) -> String {
    format!("{mode:?} {index}").to_lowercase()
}

/// Name of the sensitivity output holding a mode's frequency.
fn frequency_output(mode: ModeKind, index: usize) -> String {
    format!("frequency_{}_{index}", format!("{mode:?}").to_lowercase())
}

/// A kept mode's rotating frequency, /rev.
fn frequency(analysis: &Analysis, kind: ModeKind, index: usize) -> f64 {
    let wanted = format!("{kind:?}").to_lowercase();
    analysis
        .model
        .modes
        .kept
        .iter()
        .map(|&i| &analysis.model.modes.all[i])
        .find(|m| format!("{:?}", m.kind).to_lowercase() == wanted && m.kind_index == index)
        .map(|m| m.frequency_per_rev)
        .expect("validation keeps band modes among the kept ones")
}

impl Constraint {
    /// A label for tables and plots, e.g. `lag 2 ≥ 4.15/rev`.
    pub fn name(&self) -> String {
        match self {
            Constraint::FrequencyMin { mode, index, bound } => {
                format!("{} ≥ {bound}/rev", mode_name(*mode, *index))
            }
            Constraint::FrequencyMax { mode, index, bound } => {
                format!("{} ≤ {bound}/rev", mode_name(*mode, *index))
            }
            Constraint::MassMax { ratio } => format!("mass ≤ {ratio} × start"),
            Constraint::InertiaMin { ratio } => format!("inertia ≥ {ratio} × start"),
        }
    }

    /// g at the design `problem` whose trimmed analysis is `analysis`.
    pub fn value(&self, problem: &Problem, analysis: &Analysis, reference: &Reference) -> f64 {
        match *self {
            Constraint::FrequencyMin { mode, index, bound } => {
                bound - frequency(analysis, mode, index)
            }
            Constraint::FrequencyMax { mode, index, bound } => {
                frequency(analysis, mode, index) - bound
            }
            Constraint::MassMax { ratio } => blade_mass(problem) / reference.mass - ratio,
            Constraint::InertiaMin { ratio } => {
                ratio - autorotational_inertia(problem) / reference.inertia
            }
        }
    }

    /// ∇g over the design variables, from the design's sensitivities.
    pub fn gradient(
        &self,
        problem: &Problem,
        variables: &[DesignVariable],
        sensitivities: &Sensitivities,
        reference: &Reference,
    ) -> Vec<f64> {
        // Mass and inertia change only with the non-structural mass (a c.g. shift keeps
        // the mass), exactly: d(mass)/d(m_ns) = 1, d(inertia)/d(m_ns) = x_ns².
        let nsm = |scale: &dyn Fn(usize) -> f64| -> Vec<f64> {
            variables
                .iter()
                .map(|v| match v.kind {
                    DesignKind::Nsm => scale(v.element),
                    _ => 0.0,
                })
                .collect()
        };
        match *self {
            Constraint::FrequencyMin { mode, index, .. } => sensitivities.outputs
                [&frequency_output(mode, index)]
                .gradient
                .iter()
                .map(|g| -g)
                .collect(),
            Constraint::FrequencyMax { mode, index, .. } => sensitivities.outputs
                [&frequency_output(mode, index)]
                .gradient
                .clone(),
            Constraint::MassMax { .. } => nsm(&|_| 1.0 / reference.mass),
            Constraint::InertiaMin { .. } => nsm(&|e| {
                let r = nsm_station(problem, e);
                -r * r / reference.inertia
            }),
        }
    }
}
