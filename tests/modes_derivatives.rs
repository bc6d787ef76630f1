//! Exact derivatives of the element matrices, frequencies and mode shapes against
//! central finite differences.
//!
//! The blade here is deliberately general (pitch, precone, pretwist, c.g., tension-axis
//! and non-structural mass offsets all non-zero), so that every coupling term of the
//! Lagrangian density has a derivative to check. Steps are relative 1e-4 of a typical
//! size of each property: the truncation error of the central difference is then
//! ~1e-8 relative and round-off (the axial entries are ~EA/l = 1000) ~1e-9, so six significant digits is a real test.

use nalgebra::DMatrix;
use rotoropt::modes::{self, ModeSet};
use rotoropt::problem::Problem;
use rotoropt::structure::{BladeStructure, Property};

mod common;

fn general_blade() -> Problem {
    let mut p = common::baseline();
    p.rotor.precone_deg = 2.5;
    p.discretisation.reference_pitch_deg = Some(8.0);
    for (i, e) in p.blade.elements.iter_mut().enumerate() {
        let s = i as f64;
        e.pretwist_deg = -1.6;
        e.cg_offset = 0.002 - 0.0012 * s;
        e.tension_offset = 0.001 * (s - 2.0);
        e.mass = 1.0 + 0.1 * s;
        e.ei_flap *= 1.0 + 0.05 * s;
        e.nsm = if i % 2 == 1 { 0.02 + 0.01 * s } else { 0.0 };
        e.nsm_offset = -0.003 + 0.001 * s;
        e.nsm_station = 0.3 + 0.1 * s;
    }
    p
}

fn structure(p: &Problem) -> BladeStructure<f64> {
    BladeStructure::from_problem(p, rotoropt::flight::reference_pitch(p))
}

fn modes_of(p: &Problem) -> ModeSet {
    modes::rotating_modes(&structure(p), None, 1.0, &p.discretisation.modes).unwrap()
}

/// A typical magnitude of each property, for the finite-difference step.
fn typical(property: Property, value: f64) -> f64 {
    let floor = match property {
        Property::CgOffset | Property::TensionOffset | Property::NsmOffset => 0.005,
        Property::Nsm => 0.05,
        _ => 0.0,
    };
    value.abs().max(floor)
}

fn perturbed(p: &Problem, element: usize, property: Property, delta: f64) -> Problem {
    let mut q = p.clone();
    *property.value_mut(&mut q.blade.elements[element]) += delta;
    q
}

fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0, |a, x| a.max(x.abs()))
}

#[test]
fn matrix_derivatives_match_central_differences() {
    let p = general_blade();
    let s = structure(&p);
    for element in 0..p.blade.elements.len() {
        for property in Property::ALL {
            let h = 3e-5 * typical(property, property.value(&p.blade.elements[element]));
            let analytic = modes::matrix_derivatives(&s, element, property, 1.0);
            let plus = structure(&perturbed(&p, element, property, h)).rotating_matrices(1.0);
            let minus = structure(&perturbed(&p, element, property, -h)).rotating_matrices(1.0);
            for (name, a, fp, fm) in [
                ("M", &analytic.mass, &plus.mass, &minus.mass),
                (
                    "G",
                    &analytic.gyroscopic,
                    &plus.gyroscopic,
                    &minus.gyroscopic,
                ),
                ("K", &analytic.stiffness, &plus.stiffness, &minus.stiffness),
            ] {
                let fd = (fp - fm) / (2.0 * h);
                let scale = max_abs(a).max(max_abs(&fd));
                let error = max_abs(&(a - &fd));
                assert!(
                    error <= 1e-6 * scale + 1e-12,
                    "d{name}/d{}[{element}]: error {error:e}, scale {scale:e}",
                    property.name()
                );
            }
        }
    }
}

/// Frequencies and mode shapes: each derivative is compared in scaled form (times the
/// property's typical size, so that all design variables are in the same units) with
/// the largest scaled derivative of the same output over all design variables, which is
/// what "six significant digits of the largest gradient component" means.
#[test]
fn frequency_and_mode_shape_derivatives_match_central_differences() {
    let p = general_blade();
    let s = structure(&p);
    let base = modes_of(&p);
    let kept = base.kept.len();
    // (design variable, mode, scaled analytic dω, scaled FD dω, scaled dφ error, scaled |dφ|)
    let mut rows = Vec::new();
    for element in 0..p.blade.elements.len() {
        for property in Property::ALL {
            let size = typical(property, property.value(&p.blade.elements[element]));
            // Eigenvectors carry round-off of about ε‖K‖/gap ~ 1e-10 (the stiff axial
            // modes set ‖K‖), so a two-point difference cannot resolve six digits; the
            // sixth-order central stencil can, at a step large enough to beat it.
            let h = 2e-3 * size;
            let d = modes::matrix_derivatives(&s, element, property, 1.0);
            let analytic = modes::mode_derivatives(&base, &d).unwrap();
            let at = |k: f64| modes_of(&perturbed(&p, element, property, k * h));
            let sets: Vec<ModeSet> = [3.0, 2.0, 1.0, -1.0, -2.0, -3.0].map(at).into();
            for (k, (&i, da)) in base.kept.iter().zip(&analytic).enumerate() {
                let picked: Vec<&modes::Mode> = sets.iter().map(|s| &s.all[s.kept[k]]).collect();
                for m in &picked {
                    assert_eq!(
                        (m.kind, m.kind_index),
                        (base.all[i].kind, base.all[i].kind_index)
                    );
                }
                const WEIGHTS: [f64; 6] = [1.0, -9.0, 45.0, -45.0, 9.0, -1.0];
                let fd: f64 = picked
                    .iter()
                    .zip(WEIGHTS)
                    .map(|(m, w)| w * m.frequency_per_rev)
                    .sum::<f64>()
                    / (60.0 * h);
                let fd_shape = picked
                    .iter()
                    .zip(WEIGHTS)
                    .fold(nalgebra::DVector::zeros(da.shape.len()), |acc, (m, w)| {
                        acc + &m.shape * w
                    })
                    / (60.0 * h);
                rows.push((
                    (element, property),
                    k,
                    da.frequency * size,
                    fd * size,
                    (&da.shape - &fd_shape).amax() * size,
                    da.shape.amax() * size,
                ));
            }
        }
    }
    for k in 0..kept {
        let mine = rows.iter().filter(|r| r.1 == k);
        let largest_frequency = mine.clone().fold(0.0_f64, |a, r| a.max(r.2.abs()));
        let largest_shape = mine.clone().fold(0.0_f64, |a, r| a.max(r.5));
        for ((element, property), _, analytic, fd, shape_error, _) in mine {
            assert!(
                (analytic - fd).abs() <= 1e-6 * largest_frequency,
                "dω{}/d{}[{element}] (scaled): {analytic} vs {fd}, largest {largest_frequency}",
                k + 1,
                property.name()
            );
            assert!(
                *shape_error <= 1e-6 * largest_shape,
                "dφ{}/d{}[{element}] (scaled): error {shape_error:e}, largest {largest_shape:e}",
                k + 1,
                property.name()
            );
        }
    }
}

/// The matrix derivatives as they are computed (the element matrices of the moments'
/// derivatives, the equilibrium's move through the elements' axial tangents) against the
/// whole stretched assembly redone in dual numbers, the path they replace: for every
/// property of every element of the general blade the two sum the same terms in
/// different orders, so they agree to round-off (below 1e-14 of the largest entry;
/// 1e-12 leaves a margin). Entries that are zero in exact arithmetic come out as
/// round-off in the dual assembly (~1e-26), hence the absolute floor.
#[test]
fn matrix_derivatives_equal_the_dual_assembly() {
    let p = general_blade();
    let s = structure(&p);
    for element in 0..p.blade.elements.len() {
        for property in Property::ALL {
            let fast = modes::matrix_derivatives(&s, element, property, 1.0);
            let dual = s.seeded(element, property).rotating_matrices(1.0);
            let eps = |m: &DMatrix<num_dual::Dual64>| m.map(|x| x.eps);
            let equilibrium = DMatrix::from_iterator(
                dual.equilibrium.len(),
                1,
                dual.equilibrium.iter().map(|x| x.eps),
            );
            let fast_equilibrium =
                DMatrix::from_column_slice(fast.equilibrium.len(), 1, fast.equilibrium.as_slice());
            for (name, a, b) in [
                ("M", fast.mass.clone(), eps(&dual.mass)),
                ("G", fast.gyroscopic.clone(), eps(&dual.gyroscopic)),
                ("K", fast.stiffness.clone(), eps(&dual.stiffness)),
                ("q0", fast_equilibrium, equilibrium),
            ] {
                let scale = max_abs(&a).max(max_abs(&b));
                let error = max_abs(&(&a - &b));
                assert!(
                    error <= 1e-12 * scale + 1e-18,
                    "d{name}/d{}[{element}]: error {error:e}, scale {scale:e}",
                    property.name()
                );
            }
        }
    }
}
