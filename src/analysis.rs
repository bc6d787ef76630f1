//! One trimmed forward-flight analysis of a problem, as a report: trim, convergence,
//! hub loads and root-load harmonics, non-dimensional (forces in m0Ω²R², moments in
//! m0Ω²R³).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::flight::Trim;
use crate::hub_loads::{self, Harmonic, HubLoads};
use crate::modes::ModeSummary;
use crate::problem::Problem;

use crate::response::{
    AccelerationAt, BladeLoadsAt, ForwardFlight, NewtonSettings, NewtonStep, ResponseError,
    Solution,
};
use crate::stability::Stability;

/// The six load components, in order.
pub const COMPONENTS: [&str; 6] = ["fx", "fy", "fz", "mx", "my", "mz"];

/// Six load components by name.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Loads {
    /// Force along x (fixed frame: aft; rotating frame: radial).
    pub fx: f64,
    /// Force along y (fixed: starboard; rotating: lead).
    pub fy: f64,
    /// Force along z (up).
    pub fz: f64,
    /// Moment about x (fixed: roll; rotating: about the radial axis).
    pub mx: f64,
    /// Moment about y (fixed: pitch; rotating: flap moment).
    pub my: f64,
    /// Moment about z (fixed: yaw, the rotor torque; rotating: lag moment).
    pub mz: f64,
}

impl Loads {
    /// From an array in component order.
    pub fn from_array(v: [f64; 6]) -> Self {
        Loads {
            fx: v[0],
            fy: v[1],
            fz: v[2],
            mx: v[3],
            my: v[4],
            mz: v[5],
        }
    }

    /// As an array in component order.
    pub fn to_array(self) -> [f64; 6] {
        [self.fx, self.fy, self.fz, self.mx, self.my, self.mz]
    }
}

/// Trim in degrees, as reports print it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrimReport {
    /// Collective at 0.75R, degrees.
    pub theta_75_deg: f64,
    /// Lateral cyclic, degrees.
    pub theta_1c_deg: f64,
    /// Longitudinal cyclic, degrees.
    pub theta_1s_deg: f64,
    /// Forward shaft tilt, degrees.
    pub alpha_s_deg: f64,
    /// Lateral shaft tilt (to starboard), degrees.
    pub phi_s_deg: f64,
    /// Mean induced inflow ratio λ₀.
    pub inflow: f64,
}

impl From<Trim> for TrimReport {
    fn from(t: Trim) -> Self {
        TrimReport {
            theta_75_deg: t.theta_75.to_degrees(),
            theta_1c_deg: t.theta_1c.to_degrees(),
            theta_1s_deg: t.theta_1s.to_degrees(),
            alpha_s_deg: t.alpha_s.to_degrees(),
            phi_s_deg: t.phi_s.to_degrees(),
            inflow: t.inflow,
        }
    }
}

/// The analysis report (`rotoropt analyze --json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AnalysisReport {
    /// Whether the coupled trim and response converged (always true in a report: a run
    /// that did not converge is an error).
    pub converged: bool,
    /// Newton iterations.
    pub iterations: usize,
    /// The trim.
    pub trim: TrimReport,
    /// Thrust coefficient over solidity from the mean hub force.
    pub thrust_coefficient_over_solidity: f64,
    /// Mean hub loads, fixed frame.
    pub hub_loads_mean: Loads,
    /// N_b/rev hub load amplitudes √(c² + s²), fixed frame (4P for four blades).
    pub hub_loads_4p: Loads,
    /// Cosine and sine parts of the fixed-frame hub loads at 0, N_b and 2N_b /rev.
    pub hub_load_harmonics: Vec<Harmonic>,
    /// One blade's root-load amplitudes in the rotating frame by harmonic ("0p" is the
    /// signed mean).
    pub root_load_harmonics: BTreeMap<String, Loads>,
    /// The coupled rotating modes used.
    pub modes: Vec<ModeSummary>,
    /// Residual history of the Newton iteration.
    pub residual_history: Vec<NewtonStep>,
    /// The aeroelastic stability about the trimmed solution, when asked for (`analyze
    /// --stability`): with 720 Runge–Kutta steps it costs about 20 analyses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stability: Option<Stability>,
}

/// A solved analysis: the model, the solution and its hub loads.
pub struct Analysis {
    /// The forward-flight model.
    pub model: ForwardFlight,
    /// Its converged solution.
    pub solution: Solution,
    /// Hub and root loads.
    pub hub_loads: HubLoads,
    /// The modal accelerations and factorised modal mass matrices at the force-summation
    /// points (what the hub loads were computed with; the sensitivities reuse them).
    pub accelerations: Vec<AccelerationAt>,
    /// The blade loads with their state derivatives at the force-summation points.
    pub blade_loads: Vec<BladeLoadsAt>,
}

impl Analysis {
    /// Trims the rotor of a problem and computes its loads.
    pub fn run(problem: &Problem, settings: &NewtonSettings) -> Result<Analysis, ResponseError> {
        let model = ForwardFlight::new(problem)?;
        let solution = model.solve(settings)?;
        let accelerations = model.accelerations(&solution.nodal, &solution.trim);
        let harmonics = model.load_harmonics_given(&solution.nodal, &solution.trim, &accelerations);
        let blade_loads = model.blade_loads(&solution.nodal, &solution.trim);
        let hub_loads = hub_loads::hub_loads_from(&model, &harmonics, &blade_loads);
        Ok(Analysis {
            model,
            solution,
            hub_loads,
            accelerations,
            blade_loads,
        })
    }

    /// The report.
    pub fn report(&self) -> AnalysisReport {
        let nb = self.model.flight.blades;
        let mean = self
            .hub_loads
            .fixed_at(0)
            .expect("the mean is computed")
            .cos;
        let vibratory = self
            .hub_loads
            .fixed_at(nb)
            .expect("the N_b/rev harmonic is computed")
            .amplitude();
        let root = self
            .hub_loads
            .rotating
            .iter()
            .map(|h| {
                let v = if h.n == 0 { h.cos } else { h.amplitude() };
                (format!("{}p", h.n), Loads::from_array(v))
            })
            .collect();
        let f = &self.model.flight;
        AnalysisReport {
            converged: true,
            iterations: self.solution.history.len() - 1,
            trim: self.solution.trim.into(),
            thrust_coefficient_over_solidity: mean[2] / f.force_unit / f.solidity,
            hub_loads_mean: Loads::from_array(mean),
            hub_loads_4p: Loads::from_array(vibratory),
            hub_load_harmonics: self.hub_loads.fixed.clone(),
            root_load_harmonics: root,
            modes: self.model.modes.summary(),
            residual_history: self.solution.history.clone(),
            stability: None,
        }
    }
}
