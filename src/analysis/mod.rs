//! One trimmed forward-flight analysis of a problem, as a report: trim, convergence,
//! hub loads and root-load harmonics, non-dimensional (forces in m0Ω²R², moments in
//! m0Ω²R³).

pub mod hub_load_breakdown;

use hub_load_breakdown::HubLoadBreakdown;
use std::collections::BTreeMap;
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use crate::flight::Trim;
use crate::modes::ModeSummary;
use crate::problem::{Problem, Reference};
use crate::response::hub_loads::{self, Harmonic, HubLoads};

use crate::response::{
    AccelerationAt, BladeLoadsAt, ForwardFlight, NewtonSettings, NewtonStep, ResponseError,
    Solution,
};
use crate::structure::DofKind;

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

    /// In SI for the rotor of `reference`: the forces times m0Ω²R² (N), the moments
    /// times m0Ω²R³ (N m).
    pub fn to_si(self, reference: &Reference) -> Loads {
        let (force, moment) = (reference.force(), reference.moment());
        Loads {
            fx: self.fx * force,
            fy: self.fy * force,
            fz: self.fz * force,
            mx: self.mx * moment,
            my: self.my * moment,
            mz: self.mz * moment,
        }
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
    /// The same in SI, N and N m (`analyze` of an SI problem file, whose reference
    /// gives the units: [`Loads::to_si`]; absent for a non-dimensional file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hub_loads_4p_si: Option<Loads>,
    /// Cosine and sine parts of the fixed-frame hub loads at 0, N_b and 2N_b /rev.
    pub hub_load_harmonics: Vec<Harmonic>,
    /// One blade's root-load amplitudes in the rotating frame by harmonic ("0p" is the
    /// signed mean).
    pub root_load_harmonics: BTreeMap<String, Loads>,
    /// The coupled rotating modes used.
    pub modes: Vec<ModeSummary>,
    /// Residual history of the Newton iteration.
    pub residual_history: Vec<NewtonStep>,
    /// Where the solution lies outside what the model is valid for (empty when it does
    /// not): stall, reverse flow, advance ratio. See [`validity`].
    #[serde(default)]
    pub warnings: Vec<ValidityWarning>,
    /// The aeroelastic stability about the trimmed solution, when asked for (`analyze
    /// --stability`): with 720 Runge–Kutta steps it costs about 20 analyses.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stability: Option<Stability>,
    /// What drives each N_b/rev hub load, by integral and by mode (`analyze`; see
    /// [`crate::hub_load_breakdown`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hub_load_breakdown: Option<HubLoadBreakdown>,
}

// The stability report's types are defined here, with the report that carries them, so
// that the analysis does not depend on the stability computation, which is built on a
// trimmed analysis ([`crate::stability`] fills them in and re-exports them).

/// The stability of one mode.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ModeStability {
    /// The kind of the mode that dominates the eigenvector.
    pub kind: DofKind,
    /// Its index among modes of that kind (1 is the lowest).
    pub index: usize,
    /// Frequency, /rev.
    pub frequency_per_rev: f64,
    /// Real part σ of the exponent, /rev (negative is stable).
    pub real_part: f64,
    /// Damping ratio −σ/√(σ² + ω²).
    pub damping_ratio: f64,
    /// Whether the mode's frequency is locked to a multiple of ½/rev, its exponents split
    /// into two real ones that both carry its label.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub locked: bool,
    /// The mode this one has coalesced with (`"lag 2"`): the two exponents sit at one
    /// frequency, each eigenvector holding much of both modes, one growing as the other
    /// decays.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coalesced_with: Option<String>,
    /// Whether the mode decays faster than the transition matrix resolves (Floquet only):
    /// its multiplier is below the matrix's round-off, a millionth of a millionth of the
    /// largest ([`crate::stability::UNRESOLVED_MULTIPLIER`]), where its computed exponent
    /// is noise. Its `real_part` is then the bound it lies below, ln(10⁻¹² |z|max)/2π, its
    /// damping ratio the bound's, and its frequency the mode's own.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub unresolved: bool,
    /// With every blade analysed together (the Peters–He inflow states), which
    /// multiblade copy of the mode this is: `"collective"` (the blades in phase),
    /// `"cyclic"` (one cycle of phase round the rotor, or N_b − 1), `"reactionless"`
    /// (any other, the differential collective of an even rotor among them), by the
    /// blades' discrete Fourier component that holds most of the eigenvector's modal
    /// energy. Where the copies coincide (a mode the states do not move, the axial ones)
    /// their eigenvectors mix freely and the name is that of whichever was found.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub multiblade: Option<String>,
}

/// The stability report (`rotoropt stability --json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Stability {
    /// "hover eigenanalysis" or "Floquet".
    pub method: String,
    /// Whether every mode decays.
    pub stable: bool,
    /// One entry per characteristic exponent (one of each conjugate pair), in ascending
    /// frequency, labelled by the kept mode that dominates it.
    pub modes: Vec<ModeStability>,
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
    /// The blade loads with their state derivatives at the force-summation points
    /// ([`Self::blade_loads`]).
    blade_loads: OnceLock<Vec<BladeLoadsAt>>,
}

impl Analysis {
    /// Trims the rotor of a problem and computes its loads.
    pub fn run(problem: &Problem, settings: &NewtonSettings) -> Result<Analysis, ResponseError> {
        Self::run_from(problem, settings, None)
    }

    /// [`Self::run`] with Newton's method started from `start` (see
    /// [`ForwardFlight::solve_from`]).
    pub fn run_from(
        problem: &Problem,
        settings: &NewtonSettings,
        start: Option<&crate::response::WarmStart>,
    ) -> Result<Analysis, ResponseError> {
        let mut model = ForwardFlight::new(problem)?;
        model.set_time_points_in_parallel(settings.time_points_in_parallel);
        let solution = model.solve_from(settings, start)?;
        // Every load and linearisation of the analysis sees the solved inflow states.
        let model = model.with_inflow_states(&solution.inflow);
        let accelerations = model.accelerations(&solution.nodal, &solution.trim);
        let harmonics = model.load_harmonics_given(&solution.nodal, &solution.trim, &accelerations);
        let mean = model.mean_hub_loads_with(None, &solution.nodal, &solution.trim);
        let hub_loads = hub_loads::hub_loads_from(&harmonics, &mean);
        check_trim_balance(&model, &solution, &hub_loads)?;
        Ok(Analysis {
            model,
            solution,
            hub_loads,
            accelerations,
            blade_loads: OnceLock::new(),
        })
    }

    /// The force-summation quantities and their derivatives in the state at every
    /// force-summation point, which the design derivatives linearise: taken on first
    /// use, since the analysis itself needs only their values (the mean hub loads).
    pub fn blade_loads(&self) -> &[BladeLoadsAt] {
        self.blade_loads.get_or_init(|| {
            self.model
                .blade_loads(&self.solution.nodal, &self.solution.trim)
        })
    }

    /// The N_b/rev hub load amplitudes, fixed frame, in component order: what the
    /// objective needs, without the rest of [`Self::report`] (its validity scan of the
    /// disc among it).
    pub fn vibratory_hub_loads(&self) -> [f64; 6] {
        self.hub_loads
            .fixed_at(self.model.flight.blades)
            .expect("the N_b/rev harmonic is computed")
            .amplitude()
    }

    /// The report.
    pub fn report(&self) -> AnalysisReport {
        let mean = self
            .hub_loads
            .fixed_at(0)
            .expect("the mean is computed")
            .cos;
        let vibratory = self.vibratory_hub_loads();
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
            hub_loads_4p_si: None,
            hub_load_harmonics: self.hub_loads.fixed.clone(),
            root_load_harmonics: root,
            modes: self.model.modes.summary(),
            residual_history: self.solution.history.clone(),
            warnings: validity(self),
            stability: None,
            hub_load_breakdown: None,
        }
    }
}

/// How far the force summation's mean hub loads may leave the trim equations unbalanced,
/// as a share of the weight (forces, and moments about the c.g. over the weight) and of
/// the thrust (the momentum inflow). The trim is solved with the weak form's quadrature
/// and the loads are summed with a finer rule: on a time mesh that resolves the loads,
/// the two agree to about 1e-4 of the weight (the baseline: see the tests), so 0.5% is
/// far above round-off and far below a load anyone would act on.
pub(crate) const TRIM_BALANCE_TOLERANCE: f64 = 0.005;

/// The trim equations in the order [`crate::response::trim_equations_of`] returns them.
const TRIM_EQUATIONS: [&str; 6] = [
    "longitudinal force",
    "lateral force",
    "vertical force",
    "rolling moment about the c.g.",
    "pitching moment about the c.g.",
    "momentum inflow",
];

/// A converged solution is trimmed only if the loads it reports balance the vehicle: the
/// force summation's mean hub loads, put into the trim equations, must leave each below
/// [`TRIM_BALANCE_TOLERANCE`].
fn check_trim_balance(
    model: &ForwardFlight,
    solution: &Solution,
    hub_loads: &HubLoads,
) -> Result<(), ResponseError> {
    let mean = hub_loads.fixed_at(0).expect("the mean is computed").cos;
    let trim = solution.trim.to_array();
    let x: [f64; 12] = std::array::from_fn(|i| if i < 6 { mean[i] } else { trim[i - 6] });
    let imbalance = crate::response::trim_equations_of(&model.flight, &x);
    let worst = (0..imbalance.len())
        .max_by(|&a, &b| imbalance[a].abs().total_cmp(&imbalance[b].abs()))
        .expect("six equations");
    if imbalance[worst].abs() <= TRIM_BALANCE_TOLERANCE && imbalance.iter().all(|r| r.is_finite()) {
        return Ok(());
    }
    Err(ResponseError::Unbalanced {
        equation: TRIM_EQUATIONS[worst].to_string(),
        imbalance: imbalance[worst],
        tolerance: TRIM_BALANCE_TOLERANCE,
    })
}

/// Where a solution lies outside what the model is valid for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ValidityKind {
    /// Section angles of attack beyond the linear airfoil's range (which has no stall)
    /// or past an airfoil table's stall over too much of the disc.
    Stall,
    /// Too much of the disc in reverse flow, where quasi-steady strip theory is crudest.
    ReverseFlow,
    /// An advance ratio beyond the range the trim and response were checked over.
    AdvanceRatio,
    /// The advancing tip's Mach number M_tip(1 + μ) beyond the airfoil table's largest
    /// Mach number or [`ADVANCING_TIP_MACH_LIMIT`].
    TipMach,
    /// A kept mode's name is a guess ([`crate::modes::Mode::identity_warning`]); the
    /// value is the ratio of its modal assurance criteria with its start-design namesake
    /// and with the next most like it.
    ModeIdentity,
    /// The periodic solution is unstable: a flap, lag or torsion Floquet exponent (or
    /// hover eigenvalue) with a positive real part. Reported for an optimum
    /// ([`crate::optimization`]'s summary), whose constraints may not hold every mode's
    /// damping; the value is the real part /rev.
    Unstable,
}

/// A warning that a solution lies outside the model's validity: the numbers are what the
/// model computes, but the model does not describe that flight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ValidityWarning {
    /// What is out of range.
    pub kind: ValidityKind,
    /// The value found (a share of the disc, the advance ratio, or a ratio of modal
    /// assurance criteria).
    pub value: f64,
    /// The limit it passes (a floor for the modal assurance ratio, else a ceiling).
    pub limit: f64,
    /// The warning in words.
    pub message: String,
}

/// The angle of attack up to which the linear airfoil (c_l = aα, no stall) stands for a
/// real rotor section at low Mach number, degrees: rotor airfoils stall at 12° to 15°.
pub const LINEAR_ANGLE_LIMIT_DEG: f64 = 12.0;

/// The share of the disc (by area) that may lie beyond [`LINEAR_ANGLE_LIMIT_DEG`] before
/// the solution is flagged: a few per cent near the root and the reverse-flow boundary is
/// where every rotor sees large angles without stalling as a whole.
pub(crate) const STALL_SHARE_LIMIT: f64 = 0.05;

/// The share of the disc (by area) that may be in reverse flow before the solution is
/// flagged: a circle of diameter μ, μ²/4 of the disc, so 5% is μ ≈ 0.45.
pub(crate) const REVERSE_FLOW_SHARE_LIMIT: f64 = 0.05;

/// The largest advance ratio the trim and response were checked over
/// (`tests/forward_flight.rs` trims 0 to 0.4 at three thrusts).
pub(crate) const CHECKED_ADVANCE_RATIO: f64 = 0.4;

/// The advancing tip's Mach number M_tip(1 + μ) above which a solution is flagged
/// whatever the airfoil: 0.9 is past drag divergence of every rotor section (NACA 0012's
/// is about 0.75 at zero lift, thin tip sections' 0.85 to 0.9), where shocks and
/// transonic drag rise take over, which neither the linear airfoil nor a quasi-steady
/// table with Prandtl–Glauert describes. A table is also flagged above its largest
/// tabulated Mach number, beyond which it is extended linearly.
pub const ADVANCING_TIP_MACH_LIMIT: f64 = 0.9;

/// The advancing tip's Mach number of a problem, and the limit it is held to; `None`
/// without a tip Mach number.
fn advancing_tip_mach(problem: &crate::problem::Problem) -> Option<(f64, f64, String)> {
    let tip = problem.rotor.tip_mach?;
    let advancing = tip * (1.0 + problem.flight.advance_ratio);
    let largest = problem.airfoil.table.as_ref().map(|t| {
        [&t.lift, &t.drag, &t.moment]
            .iter()
            .filter_map(|c| c.as_ref()?.mach.last().copied())
            .fold(f64::INFINITY, f64::min)
    });
    Some(match largest {
        Some(m) if m < ADVANCING_TIP_MACH_LIMIT => (
            advancing,
            m,
            format!(
                "the advancing tip's Mach number M_tip(1 + μ) = {advancing:.3} is beyond the \
                 airfoil table's largest Mach number {m}, where the table is extended \
                 linearly"
            ),
        ),
        _ => (
            advancing,
            ADVANCING_TIP_MACH_LIMIT,
            format!(
                "the advancing tip's Mach number M_tip(1 + μ) = {advancing:.3} is beyond \
                 {ADVANCING_TIP_MACH_LIMIT}, past every rotor section's drag divergence: \
                 the airfoil model has no transonic flow"
            ),
        ),
    })
}

/// Azimuths at which the disc is sampled for [`validity`] (every 5°).
const VALIDITY_AZIMUTHS: usize = 72;

/// Whether the solution lies within the model's validity: the share of the disc (area
/// r dr dψ) whose sections see angles of attack beyond [`LINEAR_ANGLE_LIMIT_DEG`] with
/// the linear airfoil, or beyond the airfoil table's own stall (the angles of its largest
/// and smallest lift at the section's Mach number) with a table, the share in reverse
/// flow, the advance ratio, and with a tip Mach number the advancing tip's Mach number.
pub fn validity(analysis: &Analysis) -> Vec<ValidityWarning> {
    let model = &analysis.model;
    let solution = &analysis.solution;
    let flows: Vec<_> = (0..VALIDITY_AZIMUTHS)
        .flat_map(|k| {
            let psi = std::f64::consts::TAU * k as f64 / VALIDITY_AZIMUTHS as f64;
            model.section_flows(&solution.nodal, &solution.trim, psi)
        })
        .collect();
    let stall = model.airfoil_table().map(|table| {
        let fastest = flows.iter().map(|f| f.mach).fold(0.0, f64::max);
        crate::aero::airfoil_table::StallAngles::new(table, fastest)
    });
    let limit = LINEAR_ANGLE_LIMIT_DEG.to_radians();
    let (mut total, mut stalled, mut reverse) = (0.0, 0.0, 0.0);
    for flow in &flows {
        let area = flow.weight * flow.x;
        total += area;
        match (flow.angle_of_attack, &stall) {
            (None, _) => reverse += area,
            (Some(alpha), Some(stall)) if stall.beyond(alpha, flow.mach) => stalled += area,
            (Some(alpha), None) if alpha.abs() > limit => stalled += area,
            _ => {}
        }
    }
    let share = |part: f64| if total > 0.0 { part / total } else { 0.0 };
    let theta = solution.trim.theta_75.to_degrees();
    let mu = model.problem.flight.advance_ratio;
    [
        (
            ValidityKind::Stall,
            share(stalled),
            STALL_SHARE_LIMIT,
            match &stall {
                None => format!(
                    "{:.0}% of the disc sees angles of attack beyond \
                     ±{LINEAR_ANGLE_LIMIT_DEG}° (limit {:.0}%): the linear airfoil has no \
                     stall, so loads there are not those of a real rotor (θ_0.75 = \
                     {theta:.1}°)",
                    100.0 * share(stalled),
                    100.0 * STALL_SHARE_LIMIT,
                ),
                Some(angles) => {
                    let (positive, negative) = angles.at(0.0);
                    format!(
                        "{:.0}% of the disc is past the airfoil table's stall, the angles of \
                         its largest and smallest lift at each section's Mach number \
                         ({:.1}° and {:.1}° at M = 0) (limit {:.0}%): the airfoil model has \
                         no dynamic stall, and past c_l,max the lift's slope, and with it the \
                         aerodynamic damping, is negative, so loads there are not those of a \
                         real rotor (θ_0.75 = {theta:.1}°)",
                        100.0 * share(stalled),
                        positive.to_degrees(),
                        negative.to_degrees(),
                        100.0 * STALL_SHARE_LIMIT,
                    )
                }
            },
        ),
        (
            ValidityKind::ReverseFlow,
            share(reverse),
            REVERSE_FLOW_SHARE_LIMIT,
            format!(
                "{:.0}% of the disc is in reverse flow (limit {:.0}%): quasi-steady strip \
                 theory is crudest there",
                100.0 * share(reverse),
                100.0 * REVERSE_FLOW_SHARE_LIMIT
            ),
        ),
        (
            ValidityKind::AdvanceRatio,
            mu,
            CHECKED_ADVANCE_RATIO,
            format!(
                "advance ratio {mu} is beyond {CHECKED_ADVANCE_RATIO}, the range the trim and \
                 response were checked over"
            ),
        ),
    ]
    .into_iter()
    .chain(
        advancing_tip_mach(&model.problem)
            .map(|(value, limit, message)| (ValidityKind::TipMach, value, limit, message)),
    )
    .filter(|(_, value, limit, _)| value > limit)
    .chain(model.modes.kept.iter().filter_map(|&i| {
        let mode = &model.modes.all[i];
        let message = mode.identity_warning()?;
        let ratio = mode.matched.map_or(f64::NAN, |m| m.mac / m.runner_up_mac);
        Some((
            ValidityKind::ModeIdentity,
            ratio,
            crate::modes::MATCH_MAJORITY,
            message,
        ))
    }))
    .map(|(kind, value, limit, message)| ValidityWarning {
        kind,
        value,
        limit,
        message,
    })
    .collect()
}
