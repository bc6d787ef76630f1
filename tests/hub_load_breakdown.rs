//! The breakdown of the N_b/rev hub loads (`hub_load_breakdown` in `analyze --json`):
//! the two integrals add up to the total; each mode's part is the force summation's
//! first derivative along that mode's coordinate history (against a central difference
//! of the force summation itself); and what the modes' first-order parts leave over,
//! beyond the static part, is of second order in the vibration.

use nalgebra::{DMatrix, DVector};
use rotoropt::analysis::{Analysis, COMPONENTS};
use rotoropt::hub_load_breakdown::{self, HubLoadBreakdown};
use rotoropt::response::{LoadHarmonics, NewtonSettings};

mod common;

fn baseline() -> Analysis {
    let p = common::baseline();
    let settings = NewtonSettings::for_derivatives();
    Analysis::run(&p, &settings).unwrap()
}

/// The fixed-frame N_b/rev (cos, sin) of the six loads, summed over the parts given.
fn fixed(parts: &[LoadHarmonics<f64>], nb: usize) -> [(f64, f64); 6] {
    std::array::from_fn(|k| {
        parts.iter().fold((0.0, 0.0), |(c, s), h| {
            let i = h.fixed_orders.iter().position(|&n| n == nb).unwrap();
            (c + h.fixed[i].0[k], s + h.fixed[i].1[k])
        })
    })
}

/// The solution's modal accelerations at the force-summation points, times `scale`.
fn accelerations(a: &Analysis, scale: f64) -> Vec<DVector<f64>> {
    a.accelerations.iter().map(|x| &x.pddot * scale).collect()
}

/// The nodal values `reference + scale (nodal − reference)` in the modes `modes`, the
/// others held at the reference.
fn scaled_state(
    a: &Analysis,
    reference: &DVector<f64>,
    modes: &[usize],
    scale: f64,
) -> DMatrix<f64> {
    let nodal = &a.solution.nodal;
    DMatrix::from_fn(nodal.nrows(), nodal.ncols(), |i, j| {
        let s = if modes.contains(&j) { scale } else { 0.0 };
        reference[j] + s * (nodal[(i, j)] - reference[j])
    })
}

fn check_names(a: &Analysis, b: &HubLoadBreakdown) {
    let names: Vec<String> = a.model.modes.summary().iter().map(|m| m.name()).collect();
    assert_eq!(names.len(), a.model.modes_kept());
    for (_, l) in b.loads() {
        let got: Vec<&str> = l.modes.iter().map(|m| m.mode.as_str()).collect();
        assert_eq!(got, names);
    }
    assert!(names.iter().any(|n| n == "lag 2"), "{names:?}");
}

#[test]
fn the_integrals_add_up_to_the_total_and_the_modes_are_named_as_modes_names_them() {
    let a = baseline();
    let b = hub_load_breakdown::hub_load_breakdown(&a);
    check_names(&a, &b);
    let reported = a.hub_loads.fixed_at(b.harmonic).unwrap();
    for (k, (name, l)) in b.loads().into_iter().enumerate() {
        assert_eq!(name, COMPONENTS[k]);
        // The total is the analysis's own.
        assert_eq!(
            (l.total.cos, l.total.sin),
            (reported.cos[k], reported.sin[k])
        );
        let sum = l.aerodynamic.plus(l.inertial);
        let error = sum.minus(l.total).amplitude() / l.total.amplitude();
        assert!(
            error < 1e-9,
            "{name}: aerodynamic + inertial off by {error:e} of the total"
        );
        // Neither integral is the whole load: the split says something.
        assert!(
            l.aerodynamic.amplitude() > 0.05 * l.total.amplitude(),
            "{name}"
        );
        assert!(
            l.inertial.amplitude() > 0.05 * l.total.amplitude(),
            "{name}"
        );
        let modal = l.modes.iter().fold(l.remainder, |s, m| s.plus(m.load));
        assert!(
            modal.minus(l.total).amplitude() < 1e-12 * l.total.amplitude(),
            "{name}"
        );
        for m in &l.modes {
            let split = m.aerodynamic.plus(m.inertial).minus(m.load).amplitude();
            assert!(split <= 1e-12 * l.total.amplitude(), "{name} {}", m.mode);
        }
    }
}

#[test]
fn each_modal_part_is_the_force_summations_derivative_along_that_modes_history() {
    let a = baseline();
    let b = hub_load_breakdown::hub_load_breakdown(&a);
    let (model, trim, nb) = (&a.model, &a.solution.trim, b.harmonic);
    let reference = hub_load_breakdown::mean_state(&a);
    let names: Vec<String> = model.modes.summary().iter().map(|m| m.name()).collect();
    // A flap mode, a lag mode, and the torsion mode (pitch coupling).
    for wanted in ["flap 1", "lag 2", "torsion 1"] {
        let j = names.iter().position(|n| n == wanted).unwrap();
        let h = 1e-4;
        let at = |s: f64| {
            let nodal = scaled_state(&a, &reference, &[j], s);
            let pddot: Vec<DVector<f64>> = accelerations(&a, s)
                .into_iter()
                .map(|x| DVector::from_fn(x.len(), |k, _| if k == j { x[k] } else { 0.0 }))
                .collect();
            fixed(&model.load_harmonic_parts(&nodal, trim, &pddot), nb)
        };
        let (plus, minus) = (at(h), at(-h));
        for (k, (name, l)) in b.loads().into_iter().enumerate() {
            let part = l.mode(wanted).unwrap().load;
            let central = (
                (plus[k].0 - minus[k].0) / (2.0 * h),
                (plus[k].1 - minus[k].1) / (2.0 * h),
            );
            let error = (central.0 - part.cos).hypot(central.1 - part.sin);
            // Against the total: a part far below it needs no more digits than that.
            let scale = part.amplitude().max(1e-3 * l.total.amplitude());
            assert!(
                error < 1e-6 * scale,
                "{name}, {wanted}: central difference ({:e}, {:e}), linearisation ({:e}, {:e})",
                central.0,
                central.1,
                part.cos,
                part.sin
            );
        }
    }
}

#[test]
fn what_the_modal_parts_leave_beyond_the_static_part_is_of_second_order() {
    // The vibration scaled by s about the mean deflection (every mode, its rate and its
    // acceleration): the loads less the static part less s × the modal parts must fall as
    // s², so halving s quarters it. A modal part wrong in any term would leave a share
    // of it that falls as s only.
    let a = baseline();
    let b = hub_load_breakdown::hub_load_breakdown(&a);
    let (model, trim, nb) = (&a.model, &a.solution.trim, b.harmonic);
    let reference = hub_load_breakdown::mean_state(&a);
    let all: Vec<usize> = (0..model.modes_kept()).collect();
    let left = |s: f64| -> [f64; 6] {
        let nodal = scaled_state(&a, &reference, &all, s);
        let loads = fixed(
            &model.load_harmonic_parts(&nodal, trim, &accelerations(&a, s)),
            nb,
        );
        std::array::from_fn(|k| {
            let l = b.loads()[k].1;
            let first = l.modes.iter().fold(l.static_part, |sum, m| {
                sum.plus(rotoropt::hub_load_breakdown::Phasor {
                    cos: s * m.load.cos,
                    sin: s * m.load.sin,
                })
            });
            (loads[k].0 - first.cos).hypot(loads[k].1 - first.sin)
        })
    };
    let (half, quarter) = (left(0.5), left(0.25));
    for (k, name) in COMPONENTS.iter().enumerate() {
        let ratio = half[k] / quarter[k];
        assert!(
            (3.5..4.5).contains(&ratio),
            "{name}: the nonlinear rest falls by {ratio} when the vibration halves"
        );
    }
    // At the full vibration the rest is the remainder less the static part.
    let full = left(1.0);
    for (k, (name, l)) in b.loads().into_iter().enumerate() {
        let rest = l.remainder.minus(l.static_part).amplitude();
        assert!(
            (full[k] - rest).abs() <= 1e-9 * l.total.amplitude(),
            "{name}"
        );
    }
}
