//! The structural model and its rotating modes against published numbers and closed
//! forms, not against itself.

use rotoropt::modes::{self, Mode};
use rotoropt::problem::{ModeCounts, Problem};
use rotoropt::structure::{self, BladeStructure, DofKind};

mod common;

fn all_modes(problem: &Problem, rotation: f64) -> Vec<Mode> {
    let structure =
        BladeStructure::from_problem(problem, rotoropt::flight::reference_pitch(problem));
    let matrices = structure.rotating_matrices(rotation);
    modes::free_vibration(&structure, &matrices).expect("modes")
}

fn frequency(modes: &[Mode], kind: DofKind, index: usize) -> f64 {
    modes
        .iter()
        .find(|m| m.kind == kind && m.kind_index == index)
        .unwrap_or_else(|| panic!("no {kind:?} mode {index}"))
        .frequency_per_rev
}

fn scaled(
    property: fn(&mut rotoropt::problem::ElementProperties) -> &mut f64,
    factor: f64,
) -> Problem {
    let mut p = common::baseline();
    for e in &mut p.blade.elements {
        *property(e) *= factor;
    }
    p
}

/// Paper: "The first flap, lag, and torsional frequencies are 1.13, 0.70, and 4.47/rev";
/// the second lag is 4.3/rev. The paper prints two digits, so flap and lag must agree to
/// 0.01 and the second lag to 0.05 (its last digit). Torsion within 3%: our model keeps
/// the full tension–torsion term T k_A² φ′², which raises it by 2.8% (see results/VALIDATION.md).
#[test]
fn baseline_frequencies_match_the_paper() {
    let m = all_modes(&common::baseline(), 1.0);
    let flap = frequency(&m, DofKind::Flap, 1);
    let lag = frequency(&m, DofKind::Lag, 1);
    let lag2 = frequency(&m, DofKind::Lag, 2);
    let torsion = frequency(&m, DofKind::Torsion, 1);
    assert!((flap - 1.13).abs() <= 0.01, "flap {flap}");
    assert!((lag - 0.70).abs() <= 0.01, "lag {lag}");
    assert!((lag2 - 4.3).abs() <= 0.05, "second lag {lag2}");
    assert!((torsion / 4.47 - 1.0).abs() <= 0.03, "torsion {torsion}");
}

/// Paper: +20% EI_y raises flap 1.13 → 1.14, +20% EI_z lag 0.70 → 0.75, +20% GJ torsion
/// 4.47 → 4.88, with the tolerances of the baseline test.
#[test]
fn twenty_percent_stiffer_blades_match_the_paper() {
    let flap = frequency(
        &all_modes(&scaled(|e| &mut e.ei_flap, 1.2), 1.0),
        DofKind::Flap,
        1,
    );
    let lag = frequency(
        &all_modes(&scaled(|e| &mut e.ei_lag, 1.2), 1.0),
        DofKind::Lag,
        1,
    );
    let torsion = frequency(
        &all_modes(&scaled(|e| &mut e.gj, 1.2), 1.0),
        DofKind::Torsion,
        1,
    );
    assert!((flap - 1.14).abs() <= 0.01, "flap {flap}");
    assert!((lag - 0.75).abs() <= 0.01, "lag {lag}");
    assert!((torsion / 4.88 - 1.0).abs() <= 0.03, "torsion {torsion}");
}

/// Without the tension–torsion term (k_A = 0) the torsion frequency is the paper's
/// 4.47/rev to 0.5%, which is how we know what moves it.
#[test]
fn torsion_without_tension_torsion_term_is_the_papers() {
    let torsion = frequency(
        &all_modes(&scaled(|e| &mut e.k_a, 0.0), 1.0),
        DofKind::Torsion,
        1,
    );
    assert!((torsion / 4.47 - 1.0).abs() <= 0.005, "torsion {torsion}");
}

/// A uniform cantilever in the inextensible limit with unit EI and m and no rotary
/// inertia: rotor speed λ is then the non-dimensional rotation parameter
/// λ = Ω√(mR⁴/EI) and the frequencies come out as ω√(mR⁴/EI).
fn classic_beam(elements: usize) -> Problem {
    let mut p = common::baseline();
    let template = p.blade.elements[0].clone();
    p.blade.elements = (0..elements)
        .map(|_| {
            let mut e = template.clone();
            e.length = 1.0 / elements as f64;
            e.mass = 1.0;
            e.ei_flap = 1.0;
            e.ei_lag = 1.0;
            e.gj = 1.0;
            e.ea = 1e9;
            e.k_a = 0.0;
            e.k_m1 = 0.0;
            e.k_m2 = 1e-3;
            e
        })
        .collect();
    p.discretisation.modes = ModeCounts {
        flap: 3,
        lag: 0,
        torsion: 0,
        axial: 0,
    };
    p.discretisation.reference_pitch_deg = Some(0.0);
    p
}

/// Flap bending frequencies ω√(mR⁴/EI) of the uniform rotating cantilever against the
/// rotation parameter λ, from Wright, Smith, Thresher & Wang (1982), Table 1, which agree
/// with Hodges & Rutkowski (1981) to all printed digits. The printed values have five
/// significant figures, so 0.1% is well above their rounding and well below any
/// modelling slip.
#[test]
fn uniform_rotating_cantilever_matches_the_classic_table() {
    #[rustfmt::skip]
    let table: [(f64, [f64; 3]); 7] = [
        (0.0, [3.5160, 22.0345, 61.6972]),
        (1.0, [3.6816, 22.1810, 61.8418]),
        (2.0, [4.1373, 22.6149, 62.2732]),
        (3.0, [4.7973, 23.3203, 62.9850]),
        (4.0, [5.5850, 24.2734, 63.9668]),
        (6.0, [7.3604, 26.8091, 66.6840]),
        (12.0, [13.1702, 37.6031, 79.6145]),
    ];
    let problem = classic_beam(20);
    for (lambda, expected) in table {
        let m = all_modes(&problem, lambda);
        for (k, want) in expected.iter().enumerate() {
            let got = frequency(&m, DofKind::Flap, k + 1);
            assert!(
                (got / want - 1.0).abs() < 1e-3,
                "λ = {lambda}, mode {}: {got} vs {want}",
                k + 1
            );
        }
    }
}

/// Uniform blade in torsion, no tension–torsion term: ω_n² = (GJ/(m k_m²))((2n−1)π/2)² +
/// (k_m2² − k_m1²)/k_m² at zero pitch, the propeller moment adding the last term.
#[test]
fn uniform_torsion_matches_the_closed_form_with_propeller_moment() {
    let mut p = structure::refine(&common::baseline(), 4);
    p.discretisation.reference_pitch_deg = Some(0.0);
    for e in &mut p.blade.elements {
        e.k_a = 0.0;
    }
    let e = &p.blade.elements[0];
    let km2 = e.k_m1 * e.k_m1 + e.k_m2 * e.k_m2;
    let propeller = (e.k_m2 * e.k_m2 - e.k_m1 * e.k_m1) / km2;
    let m = all_modes(&p, 1.0);
    for n in 1..=2 {
        let beta = (2 * n - 1) as f64 * std::f64::consts::FRAC_PI_2;
        let exact = (e.gj / (e.mass * km2) * beta * beta + propeller).sqrt();
        let got = frequency(&m, DofKind::Torsion, n);
        assert!(
            (got / exact - 1.0).abs() < 1e-4,
            "torsion {n}: {got} vs {exact}"
        );
    }
}

/// Frequencies converge from above as the mesh is refined (the element is a
/// conforming Rayleigh–Ritz model), and the baseline 5-element mesh is within 0.1% of
/// a 40-element one for the modes the study uses.
#[test]
fn frequencies_converge_with_the_mesh() {
    let kinds = [
        (DofKind::Lag, 1),
        (DofKind::Flap, 1),
        (DofKind::Flap, 2),
        (DofKind::Lag, 2),
        (DofKind::Torsion, 1),
    ];
    let meshes = [1, 2, 4, 8];
    let results: Vec<Vec<f64>> = meshes
        .iter()
        .map(|&r| {
            let m = all_modes(&structure::refine(&common::baseline(), r), 1.0);
            kinds.iter().map(|&(k, i)| frequency(&m, k, i)).collect()
        })
        .collect();
    for (k, _) in kinds.iter().enumerate() {
        for pair in results.windows(2) {
            assert!(pair[1][k] <= pair[0][k] + 1e-9, "not monotone: {results:?}");
        }
        let fine = results.last().unwrap()[k];
        assert!((results[0][k] / fine - 1.0).abs() < 1e-3, "{results:?}");
    }
}

/// The schema shipped beside the problem files is the one the program generates from
/// its types, so editors validate against what the program really reads.
#[test]
fn shipped_schema_is_current() {
    let generated = serde_json::to_string_pretty(&schemars::schema_for!(Problem)).unwrap();
    let shipped = include_str!("../problems/problem.schema.json");
    assert_eq!(
        shipped.trim_end(),
        generated.trim_end(),
        "run `rotoropt schema > problems/problem.schema.json`"
    );
}

/// A non-rotating uniform cantilever with a tip mass equal to its own mass (no rotary
/// inertia): the frequency equation 1 + cos β cosh β + β(M/mL)(cos β sinh β − sin β
/// cosh β) = 0 gives β₁² = 1.55730 and β₂² = 16.2501 (e.g. Blevins, Formulas for Natural
/// Frequency and Mode Shape, Table 8-8). This checks the point-mass model of the
/// non-structural mass.
#[test]
fn cantilever_with_tip_mass_matches_the_frequency_equation() {
    let mut p = classic_beam(20);
    let last = p.blade.elements.len() - 1;
    p.blade.elements[last].nsm = 1.0;
    p.blade.elements[last].nsm_station = 1.0;
    let m = all_modes(&p, 0.0);
    for (k, want) in [1.55730, 16.2501].iter().enumerate() {
        let got = frequency(&m, DofKind::Flap, k + 1);
        assert!(
            (got / want - 1.0).abs() < 1e-4,
            "mode {}: {got} vs {want}",
            k + 1
        );
    }
}

/// The Coriolis force on blade mass moving outward at u̇ is −2mΩ × u̇ = −2mu̇ in the lag
/// direction (against rotation), so the lag equation carries +2m u̇ on its left side
/// and the gyroscopic matrix has G_vu = 2∫m N_v N_u = −G_uv. Checked at the tip of a
/// uniform blade against a direct integration of the two shape functions.
#[test]
fn coriolis_coupling_has_the_sign_and_size_of_newtons_law() {
    let p = common::baseline();
    let structure = BladeStructure::from_problem(&p, 0.0);
    let g = structure.rotating_matrices(1.0).gyroscopic;
    let (u_tip, v_tip) = (
        structure.tip_dof(DofKind::Axial),
        structure.tip_dof(DofKind::Lag),
    );
    // Tip shape functions on the last element: u cubic Lagrange (ξ = 1 node), v Hermite
    // H3 = 3ξ² − 2ξ³; integrate 2 m N_u N_v over it by Simpson's rule on a fine grid.
    let l = p.blade.elements.last().unwrap().length;
    let n_u = |x: f64| x * (3.0 * x - 1.0) * (3.0 * x - 2.0) / 2.0;
    let n_v = |x: f64| 3.0 * x * x - 2.0 * x * x * x;
    let steps = 2000;
    let mut integral = 0.0;
    for k in 0..=steps {
        let x = k as f64 / steps as f64;
        let w = if k == 0 || k == steps {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        integral += w * 2.0 * n_u(x) * n_v(x);
    }
    integral *= l / (3.0 * steps as f64);
    assert!(
        (g[(v_tip, u_tip)] / integral - 1.0).abs() < 1e-9,
        "{} vs {integral}",
        g[(v_tip, u_tip)]
    );
    assert!((g[(u_tip, v_tip)] + integral).abs() < 1e-12);
}
