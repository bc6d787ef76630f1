//! A rigid articulated blade (hinges at the hub centre, no offset) against the classical
//! closed forms (Johnson, Helicopter Theory §12.2 and §12.10; Rotorcraft Aeromechanics
//! ch. 16 and 18).
//!
//! The blade is the baseline's made rigid (stiffnesses × 1000, EA 1e5, tiny radii of
//! gyration), hinged in flap with no spring, with uniform mass (I_b = m0R³/3), no
//! profile drag unless stated, a small chord (c/R = 0.001 at the baseline Lock number,
//! so that the model's terms of order c/R stay small) and a nearly unloaded rotor
//! (C_W/σ = 1e-4: pitch and inflow of order 1e-3) with no fuselage drag.
//!
//! What the model carries beyond the closed forms, all O(c/R), derived here:
//! - the air's apparent mass adds ε = ∫(πρc²/4)x²dx / I_b = γπc/(12a) to the flap
//!   inertia (2.3e-4 here);
//! - with the blade flapped by β, the rotation Ω has the component Ω sin β along the span,
//!   so the chord line turns in inertial space and the normal wind varies along the
//!   chord: flow curvature. The three-quarter-chord downwash c/2·Ωβ it brings is an
//!   anti-spring (γc/12)·I_b (4.6e-4 here). It brings no normal apparent-mass force:
//!   that is the rate of the normal relative wind (Kirchhoff), and in steady coning the
//!   section's velocity Ω × r turns with the chord, so the normal wind is constant
//!   (src/aero.rs derives it). Fed to Theodorsen's Uα̇ lift, the inertial turning rate
//!   would add a further anti-spring ε·I_b, which the hover test tells apart;
//! - in forward flight the lift in the reverse-flow region still damps (|U_T| where the
//!   classical form has U_T): the mean flap damping becomes (γ/8)(1 + μ⁴/8), since
//!   ∫₀¹x²|x + μ sin ψ|dx averages to 1/4 + μ⁴/32. The apparent-mass terms of the free
//!   stream turning in the rotating frame (the −μβ sin ψ and μ cos ψ β̇ of the rate of
//!   U_P) are periodic with zero mean and leave the trace of the flap equation alone.
//!
//! So (1 + ε)β̈ + (γ/8)(1 + …)β̇ + (1 − γc/12)β = 0 in hover, and the product of the
//! Floquet multipliers is exp(−(πγ/4)(1 + μ⁴/8)/(1 + ε)).

use std::f64::consts::PI;

use rotoropt::analysis::Analysis;
use rotoropt::problem::{Hinge, HubType, ModeCounts, Problem};
use rotoropt::response::NewtonSettings;
use rotoropt::stability::{self, InHover, ModeStability, Stability};
use rotoropt::structure::DofKind;

mod common;

const CHORD: f64 = 0.001;

fn rigid_articulated(hinge: Hinge, modes: ModeCounts, drag: f64, advance_ratio: f64) -> Problem {
    let mut p = common::baseline();
    p.design_variables.clear();
    p.rotor.hub = HubType::Articulated;
    p.rotor.hinge = Some(hinge);
    p.rotor.chord = CHORD;
    p.rotor.solidity = p.rotor.blades as f64 * CHORD / PI;
    p.airfoil.drag = drag;
    for e in &mut p.blade.elements {
        e.ei_flap *= 1000.0;
        e.ei_lag *= 1000.0;
        e.gj *= 1000.0;
        e.ea = 1e5;
        e.k_m1 = 1e-4;
        e.k_m2 = 2e-4;
    }
    p.flight.advance_ratio = advance_ratio;
    p.flight.weight_coefficient_over_solidity = 1e-4;
    p.flight.flat_plate_area = 0.0;
    p.discretisation.modes = modes;
    p.validate("rigid articulated blade").unwrap();
    p
}

fn flap_only() -> ModeCounts {
    ModeCounts {
        flap: 1,
        lag: 0,
        torsion: 0,
        axial: 0,
    }
}

fn free_flap_hinge() -> Hinge {
    Hinge {
        flap_spring: Some(0.0),
        lag_spring: None,
    }
}

fn stability_of(p: &Problem, steps: usize, in_hover: InHover) -> Stability {
    let a = Analysis::run(p, &NewtonSettings::default()).unwrap();
    stability::stability(&a, steps, in_hover)
}

fn only(s: &Stability, kind: DofKind) -> &ModeStability {
    let found: Vec<&ModeStability> = s.modes.iter().filter(|m| m.kind == kind).collect();
    assert_eq!(found.len(), 1, "{s:?}");
    found[0]
}

fn gamma_and_epsilon(p: &Problem) -> (f64, f64) {
    let gamma = p.rotor.lock_number;
    (gamma, gamma * PI * CHORD / (12.0 * p.airfoil.lift_slope))
}

/// Hover, ν_β = 1: s = −γ/16 ± i√(1 − (γ/16)²). With the O(c/R) terms, σ = −γ/(16(1 + ε))
/// and ω² = (1 − γc/12)/(1 + ε) − σ². Each term moves the exponent by more than the
/// tolerance it is checked to: the apparent-mass inertia moves σ by −2.3e-4 (relative)
/// and ω by −1.0e-4, the three-quarter-chord downwash ω by −2.6e-4, and the coning's
/// inertial rate fed to the apparent mass (the anti-spring ε that the model leaves out)
/// would move ω by a further −1.3e-4. The model agrees with the corrected form to 2e-5
/// (measured 4e-6 in σ, 2e-6 in ω; what is left: the pitch and inflow of the small
/// thrust); the classical form holds to the sum of the terms (2.3e-4 of σ, 3.6e-4 of ω:
/// tolerances 5e-4 and 1e-3).
#[test]
fn rigid_flapping_blade_in_hover_has_the_closed_form_exponents() {
    let p = rigid_articulated(free_flap_hinge(), flap_only(), 0.0, 0.0);
    let (gamma, eps) = gamma_and_epsilon(&p);
    let s = stability_of(&p, 360, InHover::Eigenanalysis);
    assert_eq!(s.method, "hover eigenanalysis");
    let flap = only(&s, DofKind::Flap);
    let (sigma, omega) = (flap.real_part, flap.frequency_per_rev);
    let classical_sigma = -gamma / 16.0;
    let classical_omega = (1.0 - (gamma / 16.0).powi(2)).sqrt();
    eprintln!(
        "σ = {sigma:.8}, classical {classical_sigma:.8}; ω = {omega:.8}, classical {classical_omega:.8}"
    );
    assert!((sigma / classical_sigma - 1.0).abs() < 5e-4, "{flap:?}");
    assert!((omega / classical_omega - 1.0).abs() < 1e-3, "{flap:?}");
    let sigma_c = classical_sigma / (1.0 + eps);
    let omega_of = |stiffness: f64| (stiffness / (1.0 + eps) - sigma_c * sigma_c).sqrt();
    let downwash = gamma * CHORD / 12.0;
    let omega_c = omega_of(1.0 - downwash);
    eprintln!(
        "with the O(c/R) terms: σ {sigma_c:.8}, ω {omega_c:.8}; apparent-mass inertia alone ω {:.8}; with the inertial-rate anti-spring ω {:.8}",
        omega_of(1.0),
        omega_of(1.0 - downwash - eps)
    );
    assert!((sigma / sigma_c - 1.0).abs() < 2e-5, "{sigma} vs {sigma_c}");
    assert!((omega / omega_c - 1.0).abs() < 2e-5, "{omega} vs {omega_c}");
    // The Floquet route over a revolution of constant coefficients gives the same.
    let f = stability_of(&p, 360, InHover::Floquet);
    let ff = only(&f, DofKind::Flap);
    assert!((ff.real_part - sigma).abs() < 1e-7, "{ff:?} vs {flap:?}");
}

/// The product of the two Floquet multipliers is exp(∫tr A dψ) = exp(−πγ/4) at every
/// advance ratio: the periodic terms of the flap damping average out. Here with the
/// model's reverse flow, (1 + μ⁴/8), and apparent mass, 1/(1 + ε), to 5e-5: the
/// apparent-mass factor moves the product by 2.3e-4 and the reverse-flow factor by
/// 1.2e-5, 2.0e-4, 1.0e-3 and 3.2e-3 at μ = 0.1 to 0.4: the check fails without the
/// apparent mass at every μ and without the reverse flow from μ = 0.2 on (measured
/// agreement 3e-6 to 1.5e-5, the largest at μ = 0.3; not traced further). The classical
/// value itself within μ⁴/8 + 2ε.
#[test]
fn rigid_flapping_blade_floquet_multipliers_multiply_to_the_closed_form() {
    for mu in [0.1, 0.2, 0.3, 0.4] {
        let p = rigid_articulated(free_flap_hinge(), flap_only(), 0.0, mu);
        let (gamma, eps) = gamma_and_epsilon(&p);
        let s = stability_of(&p, 360, InHover::Eigenanalysis);
        assert_eq!(s.method, "Floquet");
        // One conjugate pair (reported once) or two real multipliers.
        let exponent_sum: f64 = s
            .modes
            .iter()
            .map(|m| {
                let fraction = (2.0 * m.frequency_per_rev).fract();
                let real = fraction.min(1.0 - fraction) < 1e-9;
                if real { m.real_part } else { 2.0 * m.real_part }
            })
            .sum();
        let log_product = 2.0 * PI * exponent_sum;
        let classical = -PI * gamma / 4.0;
        let corrected = classical * (1.0 + mu.powi(4) / 8.0) / (1.0 + eps);
        eprintln!(
            "μ = {mu}: ln(z₁z₂) = {log_product:.8}, classical {classical:.8}, with reverse flow and apparent mass {corrected:.8}"
        );
        assert!(
            (log_product / corrected - 1.0).abs() < 5e-5,
            "μ = {mu}: {log_product} vs {corrected}"
        );
        assert!(
            (log_product / classical - 1.0).abs() < mu.powi(4) / 8.0 + 2.0 * eps,
            "μ = {mu}: {log_product} vs {classical}"
        );
    }
}

/// Rigid flap and lag hinged at the hub centre, lag spring for ν_ζ = 0.7, hover at
/// (nearly) zero pitch and thrust: the lag equation decouples from flap (the couplings
/// are proportional to θ, λ and the coning) and its damping is the profile drag's,
/// (1/I_b)∫ρc c_d x³dx = γc_d/(4a) (∂D/∂U_T = ρc c_d U_T), so the real part of the lag
/// exponent is −γc_d/(8a) (Johnson, Helicopter Theory §12.10). Tolerance 5e-4: what the
/// small trim thrust adds (measured 8.8e-4 at C_W/σ = 1e-3, 1.7e-4 at the 1e-4 here).
#[test]
fn rigid_flap_lag_in_hover_has_the_profile_drag_lag_damping() {
    let p = rigid_articulated(
        Hinge {
            flap_spring: Some(0.0),
            lag_spring: Some(0.49 / 3.0),
        },
        ModeCounts {
            flap: 1,
            lag: 1,
            torsion: 0,
            axial: 0,
        },
        0.01,
        0.0,
    );
    let s = stability_of(&p, 360, InHover::Eigenanalysis);
    let lag = only(&s, DofKind::Lag);
    let a = p.airfoil.lift_slope;
    let closed = -p.rotor.lock_number * p.airfoil.drag / (8.0 * a);
    eprintln!("lag σ = {:.8e}, closed form {closed:.8e}", lag.real_part);
    assert!(
        (lag.real_part / closed - 1.0).abs() < 5e-4,
        "{lag:?} vs {closed}"
    );
    assert!(s.stable, "{s:?}");
}
