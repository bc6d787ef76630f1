//! The flight condition: trim variables, the shaft and wind frames, the vehicle's
//! weight and drag, and the rigid-blade first guess for the trim.
//!
//! Frames. The hub (shaft) frame has X aft, Y to starboard, Z up the shaft; the rotor
//! turns anticlockwise seen from above, blade azimuth ψ from downstream, so the blade
//! advances at ψ = 90°. The wind frame has X_w along the free stream (aft) and Z_w up.
//! The shaft is tilted forward by α_s and to starboard by φ_s: shaft-to-wind is
//! R_y(−α_s) R_x(−φ_s).

use num_dual::DualNum;
use serde::{Deserialize, Serialize};

use crate::problem::Problem;

/// Number of trim unknowns.
pub const TRIM_VARIABLES: usize = 6;

/// The trim unknowns, in this order in every trim vector:
/// θ_0.75, θ_1c, θ_1s, α_s, φ_s (radians) and the mean induced inflow λ₀.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Trim {
    /// Collective pitch at 0.75R.
    pub theta_75: f64,
    /// Lateral cyclic (θ = θ₀ + θ_1c cos ψ + θ_1s sin ψ).
    pub theta_1c: f64,
    /// Longitudinal cyclic.
    pub theta_1s: f64,
    /// Forward shaft tilt.
    pub alpha_s: f64,
    /// Lateral shaft tilt, to starboard.
    pub phi_s: f64,
    /// Mean induced inflow ratio λ₀ (positive down through the disk).
    pub inflow: f64,
}

impl Trim {
    /// As a vector in the trim order.
    pub fn to_array(self) -> [f64; TRIM_VARIABLES] {
        [
            self.theta_75,
            self.theta_1c,
            self.theta_1s,
            self.alpha_s,
            self.phi_s,
            self.inflow,
        ]
    }

    /// From a vector in the trim order.
    pub fn from_array(v: &[f64]) -> Trim {
        Trim {
            theta_75: v[0],
            theta_1c: v[1],
            theta_1s: v[2],
            alpha_s: v[3],
            phi_s: v[4],
            inflow: v[5],
        }
    }
}

/// Names of the trim variables, for reports.
pub(crate) const TRIM_NAMES: [&str; TRIM_VARIABLES] = [
    "theta_75", "theta_1c", "theta_1s", "alpha_s", "phi_s", "inflow",
];

/// The flight condition in non-dimensional form.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FlightCondition {
    /// Advance ratio μ.
    pub advance_ratio: f64,
    /// Vehicle weight, in m0Ω²R² (C_W ρπR²(ΩR)²).
    pub weight: f64,
    /// Fuselage drag ½ρV²f, in m0Ω²R².
    pub drag: f64,
    /// ρπR²(ΩR)² in m0Ω²R²: divides a force into a rotor coefficient (C_T = F_z / this).
    pub force_unit: f64,
    /// Weight coefficient C_W.
    pub weight_coefficient: f64,
    /// Position of the hub relative to the fuselage c.g. in shaft axes (X aft, Y
    /// starboard, Z up).
    pub hub_from_cg: [f64; 3],
    /// Number of blades.
    pub blades: usize,
    /// Solidity.
    pub solidity: f64,
    /// Lift-curve slope.
    pub lift_slope: f64,
}

impl FlightCondition {
    /// The flight condition of a problem.
    pub fn from_problem(problem: &Problem) -> Self {
        let rotor = &problem.rotor;
        let a = problem.airfoil.lift_slope;
        // ρ = γ/(3ac) in units of m0/R² (γ = ρacR⁴/I_b with I_b = m0R³/3 and c in units
        // of R).
        let rho = rotor.lock_number / (3.0 * a * rotor.chord);
        let force_unit = rho * std::f64::consts::PI;
        let f = &problem.flight;
        let weight_coefficient = f.weight_coefficient_over_solidity * rotor.solidity;
        let mu = f.advance_ratio;
        FlightCondition {
            advance_ratio: mu,
            weight: weight_coefficient * force_unit,
            // ½ρV²f with f = (f/πR²)·π.
            drag: 0.5 * rho * mu * mu * f.flat_plate_area * std::f64::consts::PI,
            force_unit,
            weight_coefficient,
            hub_from_cg: [f.fuselage_cg.x, -f.fuselage_cg.y, f.fuselage_cg.below_hub],
            blades: rotor.blades,
            solidity: rotor.solidity,
            lift_slope: a,
        }
    }
}

/// A wind-frame vector in shaft axes: R_x(φ_s) R_y(α_s) v.
pub(crate) fn wind_to_shaft<S: DualNum<Primitive = f64> + Copy>(
    alpha: S,
    phi: S,
    v: [S; 3],
) -> [S; 3] {
    let (sa, ca) = (alpha.sin(), alpha.cos());
    let (sp, cp) = (phi.sin(), phi.cos());
    let x = v[0] * ca + v[2] * sa;
    let z = -v[0] * sa + v[2] * ca;
    [x, v[1] * cp - z * sp, v[1] * sp + z * cp]
}

/// Rigid-blade, uniform-inflow trim for a first guess (Johnson, Helicopter Theory §5):
/// thrust equal to weight, the shaft tilted forward to balance the fuselage drag, the
/// cyclic that makes the first-harmonic flap moment of a rigid, non-flapping blade
/// vanish (feathering in place of flapping), and momentum inflow.
///
/// With no flapping, the thrust and the 1/rev sine component of the aerodynamic flap
/// moment of a blade with c_l = aα and no root cut-out are
/// C_T/σ = (a/2)[θ₀(1/3 + μ²/2) + μθ_1s/2 − λ/2] and (2/3)μθ₀ + θ_1s(1/4 + 3μ²/8) −
/// μλ/2 = 0, while the cosine component gives θ_1c = 0.
pub fn rigid_trim(flight: &FlightCondition) -> Trim {
    let mu = flight.advance_ratio;
    let ct = flight.weight_coefficient;
    let alpha = (flight.drag / flight.weight).atan();
    let mu_in = mu * alpha.cos();
    let mut lambda = (0.5 * ct).sqrt() + mu * alpha.sin();
    for _ in 0..100 {
        let next = mu * alpha.sin() + ct / (2.0 * (mu_in * mu_in + lambda * lambda).sqrt());
        if (next - lambda).abs() < 1e-15 {
            break;
        }
        lambda = 0.5 * (lambda + next);
    }
    let (theta_0, theta_1s) = rigid_collective_and_cyclic(flight, lambda);
    Trim {
        theta_75: theta_0,
        theta_1c: 0.0,
        theta_1s,
        alpha_s: alpha,
        phi_s: 0.0,
        inflow: lambda - mu * alpha.sin(),
    }
}

/// The closed-form collective and longitudinal cyclic of a rigid, non-flapping blade at
/// total inflow λ: the two equations of [`rigid_trim`] solved together.
pub fn rigid_collective_and_cyclic(flight: &FlightCondition, lambda: f64) -> (f64, f64) {
    let mu = flight.advance_ratio;
    let ct_sigma = flight.weight_coefficient / flight.solidity;
    let d = 1.0 + 1.5 * mu * mu;
    let theta_0 = (2.0 * ct_sigma / flight.lift_slope + 0.5 * lambda - mu * mu * lambda / d)
        / (1.0 / 3.0 + 0.5 * mu * mu - (4.0 / 3.0) * mu * mu / d);
    let theta_1s = -((8.0 / 3.0) * mu * theta_0 - 2.0 * mu * lambda) / d;
    (theta_0, theta_1s)
}

/// The collective (radians) at which a problem's coupled modes are computed: the file's
/// `discretisation.reference_pitch_deg`, or else the rigid-blade trim collective of its
/// flight condition, computed from the baseline data alone so that it does not move with
/// the design.
pub fn reference_pitch(problem: &Problem) -> f64 {
    match problem.discretisation.reference_pitch_deg {
        Some(deg) => deg.to_radians(),
        None => rigid_trim(&FlightCondition::from_problem(problem)).theta_75,
    }
}
