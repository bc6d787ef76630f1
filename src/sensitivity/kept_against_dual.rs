//! The design derivatives from the linearisations the analysis keeps (the fast path the
//! sensitivities take) equal the dual-number passes through the whole model, for all 30
//! baseline design variables: residual partial, mean-load partial and the load
//! harmonics' total derivative. Both are exact, so they agree to round-off; 1e-11 of the
//! largest component leaves room for the different order of the sums.

use crate::analysis::Analysis;
use crate::problem::Problem;
use crate::response::{LoadHarmonics, NewtonSettings};
use crate::sensitivity;

fn worst(fast: &[f64], reference: &[f64]) -> f64 {
    let scale = reference.iter().fold(0f64, |m, v| m.max(v.abs()));
    let diff = fast
        .iter()
        .zip(reference)
        .fold(0f64, |m, (a, b)| m.max((a - b).abs()));
    if scale == 0.0 { diff } else { diff / scale }
}

fn flat(h: &LoadHarmonics<f64>) -> Vec<f64> {
    h.fixed
        .iter()
        .chain(&h.rotating)
        .flat_map(|(c, s)| c.iter().chain(s.iter()).copied().collect::<Vec<_>>())
        .collect()
}

fn baseline() -> Problem {
    Problem::from_json(
        include_str!("../../problems/lim-chopra-baseline.json"),
        "problems/lim-chopra-baseline.json",
    )
    .unwrap()
}

#[test]
fn kept_linearisations_equal_the_dual_passes() {
    assert_kept_equal_dual(&baseline());
}

/// Without the bending rotary inertia the kinetic energy has a second part, with its own
/// mass moments and kinetic bases, which the kept linearisations carry apart: they still
/// equal the dual passes through the response's densities.
#[test]
fn kept_linearisations_equal_the_dual_passes_without_bending_rotary_inertia() {
    let mut p = baseline();
    p.discretisation.rotary_inertia = false;
    assert_kept_equal_dual(&p);
}

fn assert_kept_equal_dual(p: &Problem) {
    let variables = p.design_variables();
    assert_eq!(variables.len(), 30);
    let settings = NewtonSettings::for_derivatives();
    let a = Analysis::run(p, &settings).unwrap();
    let (model, s) = (&a.model, &a.solution);
    let solves = sensitivity::direct_solves(&a, &variables).unwrap();
    let bases = model.weak_form_linearisation(s);
    let mean = model.mean_linearisation(&s.nodal, &s.trim, a.blade_loads());
    let linearisation =
        model.motion_linearisation(&s.nodal, &s.trim, &a.accelerations, a.blade_loads());
    let harmonics = model.load_harmonics_kept(
        &solves.tangents,
        &solves.states,
        &s.nodal,
        &s.trim,
        &a.accelerations,
        &linearisation,
    );
    let partials = model.residual_partials_kept(&solves.tangents, s, &bases);
    for (j, tangent) in solves.tangents.iter().enumerate() {
        let name = variables[j].name();
        let fast = &partials[j];
        let reference = model.residual_partial(tangent, &s.nodal, &s.trim);
        let w = worst(fast.as_slice(), reference.as_slice());
        assert!(w <= 1e-11, "{name}: residual partial {w:e}");
        let fast = model.mean_loads_partial(tangent, &mean, &s.nodal, &s.trim, a.blade_loads());
        let reference = model.mean_hub_loads_with(Some(tangent), &s.nodal, &s.trim);
        let w = worst(&fast, &reference);
        assert!(w <= 1e-11, "{name}: mean loads {w:e}");
        let dz = &solves.states[j];
        let fast = &harmonics[j];
        let reference =
            model.load_harmonics_derivative(tangent, &s.nodal, &s.trim, dz, &a.accelerations);
        let w = worst(&flat(fast), &flat(&reference));
        assert!(w <= 1e-11, "{name}: load harmonics {w:e}");
    }
}
