//! Section aerodynamics: quasi-steady strip theory with the non-circulatory terms, on
//! the deformed blade, and the inflow models.
//!
//! The relative air velocity at the section comes from the blade's inertial motion
//! ([`SectionMotion`]) and the air velocity at the disk (free stream plus inflow),
//! resolved on the deformed, pitched section: chordwise (a), normal (b) and spanwise (e₁).
//! With w the air velocity relative to the elastic axis and w_b the normal component at
//! the three-quarter chord (which carries the pitch-rate term of quasi-steady thin
//! airfoil theory), the section loads per unit span are
//!
//! * normal force ½ρc a w_b |w| (a flat plate's c_n = a sin α, so c_l = aα for small
//!   angles),
//! * chordwise force ½ρc [a w_b² (−w_a)/|w| + c_d |w| w_a] (the forward tilt of the lift
//!   vector, and profile drag along the relative wind),
//! * radial drag ½ρc c_d |w| w_e₁,
//! * moment about the a.c. ½ρc² c_m |w|², plus the lift at the a.c. offset,
//!
//! and the non-circulatory terms of Theodorsen's theory with C(k) = 1: the rate terms
//! πρb²Uα̇ (lift) and −πρb²(½ − a)bUα̇ (moment) here, and the apparent mass of the air as
//! a kinetic energy ([`apparent_mass_density`]), which the response treats like the
//! blade's own inertia.
//!
//! **Reverse flow.** Where the blade section moves backwards through the air (the
//! retreating side inboard of μ sin ψ = −r), the same expressions hold: the normal force
//! follows the normal component of the relative wind and the lift stays perpendicular to
//! it, so nothing is divided by the tangential velocity and nothing blows up at U_T = 0.
//! Stall and compressibility are not modelled.

use num_dual::DualNum;
use serde::{Deserialize, Serialize};

use crate::problem::{InflowModel, Problem};
use crate::structure::element::{SectionMotion, Vec3, cross, dot, per_rate, vector};

/// Aerodynamic constants of a section, non-dimensional.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AeroSection {
    /// ½ρc = γ/(6a) in units of m0/R.
    pub half_rho_chord: f64,
    /// Lift-curve slope a.
    pub lift_slope: f64,
    /// Profile drag coefficient.
    pub drag: f64,
    /// Pitching moment coefficient about the a.c.
    pub moment: f64,
    /// Chord c/R.
    pub chord: f64,
    /// Aerodynamic-centre offset forward of the elastic axis.
    pub ac_offset: f64,
    /// Apparent mass per length πρc²/4.
    pub apparent_mass: f64,
}

impl AeroSection {
    /// The constants of element `element` of a problem.
    pub fn from_problem(problem: &Problem, element: usize) -> Self {
        let a = problem.airfoil.lift_slope;
        let c = problem.rotor.chord;
        let gamma = problem.rotor.lock_number;
        // γ = ρacR⁴/I_b with I_b = m0R³/3 gives ρc = γ/(3a) in units of m0/R.
        let rho_chord = gamma / (3.0 * a);
        AeroSection {
            half_rho_chord: 0.5 * rho_chord,
            lift_slope: a,
            drag: problem.airfoil.drag,
            moment: problem.airfoil.moment,
            chord: c,
            ac_offset: problem.blade.elements[element].ac_offset,
            apparent_mass: std::f64::consts::PI * rho_chord * c / 4.0,
        }
    }

    /// Chordwise position (forward of the elastic axis) of the three-quarter chord.
    pub fn three_quarter_chord(&self) -> f64 {
        self.ac_offset - 0.5 * self.chord
    }

    /// Chordwise position (forward of the elastic axis) of the mid-chord.
    pub fn mid_chord(&self) -> f64 {
        self.ac_offset - 0.25 * self.chord
    }

    /// Theodorsen's a: the elastic axis aft of mid-chord, in semichords (−½ for an
    /// elastic axis at the quarter chord, where the mid-chord is a quarter chord aft).
    pub fn theodorsen_a(&self) -> f64 {
        self.mid_chord() / (0.5 * self.chord)
    }
}

/// Aerodynamic loads per unit span on a section.
#[derive(Debug, Clone, Copy)]
pub struct SectionLoads<S> {
    /// Force in the rotating hub frame.
    pub force: Vec3<S>,
    /// Moment about the hub centre in the rotating hub frame.
    pub hub_moment: Vec3<S>,
    /// Generalised forces on the fields u, v, w (blade frame) and φ.
    pub generalised: [S; 4],
}

/// The section's angle of attack at the three-quarter chord, radians, from the same
/// relative wind [`section_loads`] uses; `None` where the section moves backwards
/// through the air (reverse flow), where an angle measured from the leading edge has no
/// meaning for the linear airfoil.
pub fn angle_of_attack(
    aero: &AeroSection,
    motion: &SectionMotion<f64>,
    air: &Vec3<f64>,
) -> Option<f64> {
    let m = motion;
    let w: Vec3<f64> = vector(|i| air[i] - m.v0[i]);
    let eta34 = aero.three_quarter_chord();
    let w34: Vec3<f64> = vector(|i| w[i] - m.va[i] * eta34);
    let tangential = -dot(&w, &m.a);
    let normal = dot(&w34, &m.b);
    (tangential > 0.0).then(|| normal.atan2(tangential))
}

/// Quasi-steady section loads. `air` is the air velocity at the section in the rotating
/// hub frame (free stream plus inflow, positive where the air goes).
pub fn section_loads<S: DualNum<Primitive = f64> + Copy>(
    aero: &AeroSection,
    motion: &SectionMotion<S>,
    air: &Vec3<S>,
    precone: f64,
) -> SectionLoads<S> {
    let m = motion;
    let w: Vec3<S> = vector(|i| air[i] - m.v0[i]);
    let eta34 = aero.three_quarter_chord();
    let w34: Vec3<S> = vector(|i| w[i] - m.va[i] * eta34);
    let w_a = dot(&w, &m.a);
    let w_b = dot(&w34, &m.b);
    let w_r = dot(&w, &m.e1);
    // The square root is smooth wherever the section sees any wind; the floor only keeps
    // it finite at an exact stagnation point.
    let speed2 = w_a * w_a + w_b * w_b + 1e-14;
    let speed = speed2.sqrt();
    // The inertial turning rate of the chord line about the span axis, α̇.
    let alpha_rate = dot(&m.va, &m.b);
    let tangential = -w_a;
    let q = aero.half_rho_chord;
    let a = aero.lift_slope;
    let normal_circulatory = w_b * speed * (q * a);
    let normal = normal_circulatory + tangential * alpha_rate * aero.apparent_mass;
    let chordwise = (w_b * w_b * tangential / speed) * (q * a) + w_a * speed * (q * aero.drag);
    let radial = w_r * speed * (q * aero.drag);
    let half_chord = 0.5 * aero.chord;
    let moment = speed2 * (q * aero.chord * aero.moment) + normal_circulatory * aero.ac_offset
        - tangential * alpha_rate * (aero.apparent_mass * (0.5 - aero.theodorsen_a()) * half_chord);
    let force: Vec3<S> = vector(|i| m.a[i] * chordwise + m.b[i] * normal + m.e1[i] * radial);
    let r_cross_f = cross(&m.r0, &force);
    let hub_moment: Vec3<S> = vector(|i| r_cross_f[i] + m.e1[i] * moment);
    // Virtual work F·δr₀ + M δφ, with δr₀ in the hub frame the preconed blade-frame
    // displacement: the blade-frame force components are Pᵀ F.
    let (sb, cb) = (precone.sin(), precone.cos());
    let generalised = [
        force[0] * cb + force[2] * sb,
        force[1],
        -force[0] * sb + force[2] * cb,
        moment,
    ];
    SectionLoads {
        force,
        hub_moment,
        generalised,
    }
}

/// The apparent mass of the air as a kinetic energy per unit span,
/// ½(πρc²/4)[(ṙ_mid·b)² + (c²/32)(ȧ·b)²], with rates relative to the rotating frame. Its
/// Lagrange equations are the acceleration terms of Theodorsen's non-circulatory lift
/// πρb²(ḧ − baα̈) and moment πρb²(abḧ − b²(1/8 + a²)α̈), for any elastic-axis position.
pub fn apparent_mass_density<S: DualNum<Primitive = f64> + Copy>(
    aero: &AeroSection,
    motion: &SectionMotion<S>,
) -> S {
    let (normal, rotation) = apparent_mass_rates(aero, motion);
    (normal * normal + rotation * rotation * (aero.chord * aero.chord / 32.0))
        * (0.5 * aero.apparent_mass)
}

/// The apparent-mass energy's gradient in the six rates (u̇, v̇, v̇′, ẇ, ẇ′, φ̇), in closed
/// form, with the rates' directions of [`crate::structure::element::rate_directions`].
pub fn apparent_mass_rate_gradient<S: crate::lanes::Kinematic>(
    aero: &AeroSection,
    motion: &SectionMotion<S>,
    directions: &[[Vec3<S>; 3]; 6],
) -> [S; 6] {
    let (normal, rotation) = apparent_mass_rates(aero, motion);
    let mid = aero.mid_chord();
    let spin = aero.chord * aero.chord / 32.0;
    per_rate(|r| {
        let [d0, da, _] = &directions[r];
        let d_mid: Vec3<S> = vector(|i| d0[i] + da[i] * mid);
        (normal * dot(&d_mid, &motion.b) + rotation * dot(da, &motion.b) * spin)
            * aero.apparent_mass
    })
}

/// Normal velocity of the mid-chord and turning rate of the chord, relative to the
/// rotating frame.
fn apparent_mass_rates<S: crate::lanes::Kinematic>(
    aero: &AeroSection,
    m: &SectionMotion<S>,
) -> (S, S) {
    let mid = aero.mid_chord();
    let v_mid: Vec3<S> = vector(|i| m.r0_rate[i] + m.a_rate[i] * mid);
    (dot(&v_mid, &m.b), dot(&m.a_rate, &m.b))
}

/// Momentum and angular momentum about the hub (rotating axes) of the apparent mass:
/// the air's share of the force summation, whose rate is taken in the rotating frame
/// because the apparent-mass energy is.
pub fn apparent_mass_momentum<S: crate::lanes::Kinematic>(
    aero: &AeroSection,
    m: &SectionMotion<S>,
) -> (Vec3<S>, Vec3<S>) {
    let (normal, rotation) = apparent_mass_rates(aero, m);
    let mid = aero.mid_chord();
    let p_normal = normal * aero.apparent_mass;
    let linear: Vec3<S> = vector(|i| m.b[i] * p_normal);
    let r_mid: Vec3<S> = vector(|i| m.r0[i] + m.a[i] * mid);
    let arm = cross(&r_mid, &linear);
    let spin = rotation * (aero.apparent_mass * aero.chord * aero.chord / 32.0);
    let angular: Vec3<S> = vector(|i| arm[i] + m.e1[i] * spin);
    (linear, angular)
}

/// Coefficients of the linear inflow λ_i(r, ψ) = λ₀(1 + κ_x r cos ψ + κ_y r sin ψ).
///
/// `mu` is the in-plane advance ratio and `lambda` the total inflow ratio (positive
/// down through the disk); the wake skew angle is χ = atan(μ/λ).
pub fn inflow_gradients<S: DualNum<Primitive = f64> + Copy>(
    model: InflowModel,
    mu: S,
    lambda: S,
) -> (S, S) {
    match model {
        InflowModel::Uniform => (S::zero(), S::zero()),
        InflowModel::Drees => {
            // κ_x = (4/3)(1 − cos χ − 1.8μ²)/sin χ, κ_y = −2μ (Johnson, Helicopter
            // Theory, Eq. 4.2.29), written without the 0/0 at μ = 0: (1 − cos χ)/sin χ =
            // tan(χ/2) and μ²/sin χ = μ√(μ² + λ²).
            let r = (mu * mu + lambda * lambda).sqrt();
            let half_skew_tan = mu / (r + lambda);
            ((half_skew_tan - mu * r * 1.8) * (4.0 / 3.0), mu * (-2.0))
        }
        InflowModel::PittPeters => {
            let r = (mu * mu + lambda * lambda).sqrt();
            let half_skew_tan = mu / (r + lambda);
            (
                half_skew_tan * (15.0 * std::f64::consts::PI / 23.0),
                S::zero(),
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drees_coefficients_match_the_textbook_form() {
        let (mu, lambda): (f64, f64) = (0.3, 0.04);
        let chi = (mu / lambda).atan();
        let kx = (4.0 / 3.0) * (1.0 - chi.cos() - 1.8 * mu * mu) / chi.sin();
        let (got_x, got_y) = inflow_gradients(InflowModel::Drees, mu, lambda);
        assert!((got_x - kx).abs() < 1e-13);
        assert!((got_y + 2.0 * mu).abs() < 1e-15);
        let (hover_x, hover_y) = inflow_gradients(InflowModel::Drees, 0.0, lambda);
        assert_eq!((hover_x, hover_y), (0.0, 0.0));
    }
}
