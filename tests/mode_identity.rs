//! Mode identity wherever the design goes (issue 14): the stability exponents, the fan
//! diagram's curves and the optimiser's frequency and damping constraints carry the
//! structural modes' own labels, each kept mode exactly once, through crossings, locks
//! and the torsion/second-lag coalescence of an aft c.g.

use rotoropt::analysis::Analysis;
use rotoropt::modes::{self, ModeSet};
use rotoropt::optimization::RotorProblem;
use rotoropt::output::Output;
use rotoropt::plots;
use rotoropt::problem::Problem;
use rotoropt::response::NewtonSettings;
use rotoropt::sqp::NlpProblem;
use rotoropt::stability::{self, InHover, Stability, mode_name};
use rotoropt::structure::{BladeStructure, DofKind};

mod common;

/// Floquet steps a revolution: above the 168 the baseline's kept modes need.
const STEPS: usize = 180;

/// The baseline with every element's GJ times `factor`, at advance ratio `mu`.
fn torsion_softened(factor: f64, mu: f64) -> Problem {
    let mut p = common::baseline();
    p.design_variables.clear();
    p.flight.advance_ratio = mu;
    for e in &mut p.blade.elements {
        e.gj *= factor;
    }
    p.validate("GJ scaled").unwrap();
    p
}

/// The baseline with a uniform section c.g. at `chord_fraction` of the chord (the
/// elastic axis is at 25%), at advance ratio `mu`.
fn cg_at(chord_fraction: f64, mu: f64) -> Problem {
    let mut p = common::baseline();
    p.design_variables.clear();
    p.flight.advance_ratio = mu;
    let offset = (0.25 - chord_fraction) * p.rotor.chord;
    for e in &mut p.blade.elements {
        e.cg_offset = offset;
    }
    p.validate("c.g. moved").unwrap();
    p
}

/// The trimmed analysis and its stability report.
fn stability_of(p: &Problem) -> (Analysis, Stability) {
    let a = Analysis::run(p, &NewtonSettings::default()).unwrap();
    let s = stability::stability(&a, STEPS, InHover::Eigenanalysis);
    (a, s)
}

fn kept_labels(modes: &ModeSet) -> Vec<(DofKind, usize)> {
    modes
        .kept
        .iter()
        .map(|&i| (modes.all[i].kind, modes.all[i].kind_index))
        .collect()
}

/// Every kept mode labels exactly one exponent, or two marked locked; every exponent
/// not locked nor coalesced sits near its mode's frequency (within 10%: the air moves
/// flap 1's by 5% at an aft c.g.; the nearest other mode is 38% away); torsion 1 is
/// there.
fn assert_one_to_one(what: &str, a: &Analysis, s: &Stability) {
    let modes = &a.model.modes;
    for (kind, index) in kept_labels(modes) {
        let carrying: Vec<_> = s
            .modes
            .iter()
            .filter(|m| m.kind == kind && m.index == index)
            .collect();
        let name = mode_name(kind, index);
        match carrying.len() {
            1 => assert!(!carrying[0].locked, "{what}: {name} alone but locked"),
            2 => assert!(
                carrying.iter().all(|m| m.locked),
                "{what}: {name} labels two exponents that are not a locked pair: {carrying:?}"
            ),
            n => panic!("{what}: {name} labels {n} exponents: {s:?}"),
        }
        let structural = modes
            .kept
            .iter()
            .map(|&i| &modes.all[i])
            .find(|m| m.kind == kind && m.kind_index == index)
            .unwrap()
            .frequency_per_rev;
        for m in carrying {
            if !m.locked && m.coalesced_with.is_none() {
                // In hover the damped frequency or |λ|; in forward flight the branch was
                // taken nearest the mode, so the check is the weaker there.
                let off = |f: f64| (f / structural - 1.0).abs();
                let undamped = m.real_part.hypot(m.frequency_per_rev);
                assert!(
                    off(undamped).min(off(m.frequency_per_rev)) < 0.1,
                    "{what}: {name}'s exponent at {}/rev, the mode at {structural}/rev",
                    m.frequency_per_rev
                );
            }
        }
    }
    assert_eq!(
        s.modes.len(),
        modes.kept.len() + s.modes.iter().filter(|m| m.locked).count() / 2,
        "{what}: exponents other than the kept modes' in {s:?}"
    );
    assert!(
        s.modes
            .iter()
            .any(|m| m.kind == DofKind::Torsion && m.index == 1),
        "{what}: no torsion 1 in {s:?}"
    );
}

/// The instability, where there is one, is the torsion/second-lag flutter: every growing
/// exponent is torsion 1 or coalesced with it, and a damping constraint on torsion 1
/// sees negative damping.
fn assert_torsion_flutter(what: &str, s: &Stability) {
    assert!(!s.stable, "{what}: stable: {s:?}");
    for m in s.modes.iter().filter(|m| m.real_part >= 0.0) {
        let torsion = m.kind == DofKind::Torsion && m.index == 1;
        assert!(
            torsion || m.coalesced_with.as_deref() == Some("torsion 1"),
            "{what}: {} grows: {s:?}",
            mode_name(m.kind, m.index)
        );
    }
    let seen = stability::sensitivity::output_values(s)[&Output::DampingRatio {
        kind: DofKind::Torsion,
        index: 1,
    }];
    assert!(
        seen < 0.0,
        "{what}: torsion 1 damping seen as {seen}: {s:?}"
    );
}

#[test]
fn softened_torsion_keeps_its_label_in_hover_and_forward_flight() {
    for mu in [0.0, 0.3] {
        let p = torsion_softened(0.2, mu);
        let (a, s) = stability_of(&p);
        let what = format!("GJ × 0.2, μ = {mu}");
        assert_one_to_one(&what, &a, &s);
        // Torsion 1 has dropped below flap 2 and lag 2: the exponent called torsion is
        // the one at its frequency, not a second flap 1.
        let torsion = s
            .modes
            .iter()
            .find(|m| m.kind == DofKind::Torsion && m.index == 1)
            .unwrap();
        assert!(torsion.frequency_per_rev < 3.0, "{what}: {torsion:?}");
        assert!(s.stable, "{what}: {s:?}");
    }
}

#[test]
fn cg_at_30_percent_chord_is_labelled_one_to_one_and_stable() {
    for mu in [0.0, 0.3] {
        let (a, s) = stability_of(&cg_at(0.30, mu));
        let what = format!("c.g. 30%, μ = {mu}");
        assert_one_to_one(&what, &a, &s);
        assert!(s.stable, "{what}: {s:?}");
    }
}

#[test]
fn cg_at_35_percent_chord_flutters_in_torsion() {
    for mu in [0.0, 0.3] {
        let (a, s) = stability_of(&cg_at(0.35, mu));
        let what = format!("c.g. 35%, μ = {mu}");
        assert_one_to_one(&what, &a, &s);
        assert_torsion_flutter(&what, &s);
    }
}

#[test]
fn cg_at_40_percent_chord_flutters_in_torsion() {
    for mu in [0.0, 0.3] {
        let (a, s) = stability_of(&cg_at(0.40, mu));
        let what = format!("c.g. 40%, μ = {mu}");
        assert_one_to_one(&what, &a, &s);
        assert_torsion_flutter(&what, &s);
    }
}

/// In hover at 35% chord torsion 1 and lag 2 have merged into one frequency: the report
/// names the pair both ways and its note says which grows.
#[test]
fn a_coalesced_pair_is_reported_as_such() {
    let (_, s) = stability_of(&cg_at(0.35, 0.0));
    let pair: Vec<_> = s
        .modes
        .iter()
        .filter(|m| m.coalesced_with.is_some())
        .collect();
    assert_eq!(pair.len(), 2, "{s:?}");
    assert_eq!(
        pair[0].coalesced_with.as_deref(),
        Some(mode_name(pair[1].kind, pair[1].index).as_str())
    );
    assert_eq!(
        pair[1].coalesced_with.as_deref(),
        Some(mode_name(pair[0].kind, pair[0].index).as_str())
    );
    let grows = pair
        .iter()
        .max_by(|a, b| a.real_part.total_cmp(&b.real_part))
        .unwrap();
    let notes = s.notes();
    let expected = format!("{} grows", mode_name(grows.kind, grows.index));
    assert!(
        notes
            .iter()
            .any(|n| n.contains("coalesced") && n.contains(&expected)),
        "{notes:?}"
    );
    // The baseline has nothing to say.
    let (_, base) = stability_of(&cg_at(0.25, 0.0));
    assert!(base.notes().is_empty(), "{:?}", base.notes());
}

/// A fan diagram's plotted curves, and the modes at the design speed.
fn fan_of(p: &Problem) -> (Vec<plots::Series>, ModeSet) {
    let structure = BladeStructure::from_problem(p, rotoropt::flight::reference_pitch(p));
    let counts = &p.discretisation.modes;
    let diagram = modes::fan_diagram(&structure, None, counts, 1.2).unwrap();
    let nominal = modes::rotating_modes(&structure, None, 1.0, counts).unwrap();
    (plots::fan_series(&diagram), nominal)
}

/// The fan diagram's curves carry their modes' labels: at the design speed each drawn
/// curve passes through `modes`' frequency for its label; the curves above the plotted
/// band (the axial modes) are not drawn, nor is any point above it.
fn assert_fan_labelled(what: &str, p: &Problem) {
    let (series, nominal) = fan_of(p);
    let curves: Vec<_> = series.iter().filter(|s| !s.reference).collect();
    assert_eq!(curves.len(), nominal.kept.len(), "{what}");
    let (low, high) = plots::FAN_FREQUENCY_RANGE;
    for &i in &nominal.kept {
        let m = &nominal.all[i];
        let name = mode_name(m.kind, m.kind_index);
        let curve = curves
            .iter()
            .find(|s| s.label == name)
            .unwrap_or_else(|| panic!("{what}: no curve labelled {name}"));
        let drawn: Vec<_> = curve.points.iter().filter(|q| q.1.is_finite()).collect();
        assert!(
            drawn.iter().all(|q| (low..=high).contains(&q.1)),
            "{what}: {name} drawn outside the band"
        );
        if m.frequency_per_rev > high {
            assert!(drawn.is_empty(), "{what}: {name} drawn at {drawn:?}");
            continue;
        }
        let at_design: Vec<_> = drawn.iter().filter(|q| q.0 == 1.0).collect();
        assert_eq!(at_design.len(), 1, "{what}: {name}");
        assert!(
            (at_design[0].1 - m.frequency_per_rev).abs() < 1e-12,
            "{what}: {name} plotted at {} against {}",
            at_design[0].1,
            m.frequency_per_rev
        );
        // Followed by shape, a curve moves smoothly: no jump to another mode.
        for w in drawn.windows(2) {
            let step = (w[1].0 - w[0].0).abs();
            assert!(
                (w[1].1 - w[0].1).abs() <= 2.0 * step * high,
                "{what}: {name} jumps from {:?} to {:?}",
                w[0],
                w[1]
            );
        }
    }
}

#[test]
fn fan_diagram_curves_carry_their_modes_labels() {
    assert_fan_labelled("baseline", &common::baseline());
    // Torsion 1 below flap 2 and lag 2 at the design speed.
    assert_fan_labelled("GJ × 0.2", &torsion_softened(0.2, 0.3));
}

#[test]
fn clipping_stops_a_curve_at_the_edge() {
    let clipped = plots::clip(
        &[(0.0, 6.0), (1.0, 10.0), (2.0, 12.0), (3.0, 4.0)],
        (0.0, 8.0),
    );
    let finite: Vec<_> = clipped
        .iter()
        .copied()
        .filter(|q| q.1.is_finite())
        .collect();
    assert_eq!(finite, vec![(0.0, 6.0), (0.5, 8.0), (2.5, 8.0), (3.0, 4.0)]);
    // A gap between the runs, so the edge is not drawn along.
    let gap = clipped.iter().position(|q| !q.1.is_finite()).unwrap();
    assert_eq!(clipped[gap - 1], (0.5, 8.0));
    assert_eq!(clipped[gap + 1], (2.5, 8.0));
}

/// The optimiser's problem of the hover baseline with one design variable per element
/// of `kind` between `lower` and `upper`, and constraints on torsion 1: frequency at
/// least 4.2/rev and hover damping at least 0.015.
fn torsion_constrained(kind: &str, lower: f64, upper: f64) -> RotorProblem {
    hover_problem(
        kind,
        lower,
        upper,
        serde_json::json!({
            "frequency_bands": [{ "mode": "torsion", "index": 1, "min": 4.2 }],
            "damping": [{ "mode": "torsion", "index": 1, "min_damping_ratio": 0.015 }]
        }),
    )
}

/// The optimiser's problem of the hover baseline with one design variable per element
/// of `kind` between `lower` and `upper`, and the given `optimization` section.
fn hover_problem(
    kind: &str,
    lower: f64,
    upper: f64,
    optimization: serde_json::Value,
) -> RotorProblem {
    let mut json: serde_json::Value =
        serde_json::from_str(include_str!("../problems/lim-chopra-baseline.json")).unwrap();
    json["flight"]["advance_ratio"] = 0.0.into();
    json["design_variables"] =
        serde_json::json!([{ "kind": kind, "lower": lower, "upper": upper }]);
    json["optimization"] = optimization;
    let p = Problem::from_json(&json.to_string(), "constrained").unwrap();
    RotorProblem::new(&p).unwrap()
}

/// GJ scaled down from the baseline until torsion 1 has passed lag 2 (4.26/rev, at GJ ×
/// 0.84) and flap 2 (3.41/rev, near × 0.5): both constraints on torsion 1 are evaluated at
/// every design. The frequency constraint changes smoothly through both crossings, the
/// damping constraint through the lag 2 crossing. (At the flap 2 crossing the two
/// aeroelastic exponents veer near × 0.46, their eigenvectors half torsion and half flap, and the
/// torsion label passes from one branch to the other: a step of 0.035 in the damping,
/// left for a later change.) Smooth is judged locally, since the damping changes ever
/// faster as torsion nears flap 2: no step more than three times the larger of its
/// neighbours (a label passed to another mode is one isolated jump).
#[test]
fn torsion_constraints_are_continuous_through_the_crossings() {
    let gj = common::baseline().blade.elements[0].gj;
    let mut problem = torsion_constrained("gj", 0.1 * gj, 1.5 * gj);
    let start = problem.start_values();
    let factors: Vec<f64> = (0..=24).map(|k| 1.0 - 0.025 * k as f64).collect();
    let values: Vec<Vec<f64>> = factors
        .iter()
        .map(|f| {
            let x: Vec<f64> = start.iter().map(|v| v * f).collect();
            problem
                .evaluate(&x)
                .unwrap_or_else(|e| panic!("GJ × {f}: {e:?}"))
                .inequality
        })
        .collect();
    // Torsion 1 went from above lag 2 to below flap 2.
    assert!(4.2 - values[0][0] > 4.26 && 4.2 - values[24][0] < 3.41);
    // GJ × 0.5 is the last design before the exponents' veer.
    for (k, name, last) in [(0, "frequency", 24), (1, "damping", 20)] {
        let values = &values[..=last];
        let steps: Vec<f64> = values
            .windows(2)
            .map(|w| (w[1][k] - w[0][k]).abs())
            .collect();
        for j in 0..steps.len() {
            let before = if j > 0 { steps[j - 1] } else { 0.0 };
            let after = steps.get(j + 1).copied().unwrap_or(0.0);
            assert!(
                steps[j] <= 3.0 * before.max(after),
                "{name} constraint jumps by {} between GJ × {} and × {} (neighbouring steps \
                 {before}, {after}): {values:?}",
                steps[j],
                factors[j],
                factors[j + 1]
            );
        }
    }
}

/// A c.g. at 35% chord makes torsion flutter: the torsion damping constraint is
/// evaluated, and violated, where it used to fail the evaluation.
#[test]
fn aft_cg_violates_the_torsion_damping_constraint() {
    let chord = common::baseline().rotor.chord;
    let mut problem = torsion_constrained("cg_offset", -0.2 * chord, 0.2 * chord);
    let start = problem.start_values();
    let aft = vec![-0.10 * chord; start.len()];
    let at_start = problem.evaluate(&start).unwrap().inequality;
    assert!(at_start[1] < 0.0, "baseline torsion damping {at_start:?}");
    let at_aft = problem
        .evaluate(&aft)
        .unwrap_or_else(|e| panic!("c.g. at 35% chord: {e:?}"))
        .inequality;
    // g = 0.015 − ζ > 0.015: the damping seen is negative.
    assert!(at_aft[1] > 0.015, "{at_aft:?}");
}

/// The baseline without design variables, with every element's EI lag times `factor`,
/// derived from the file as an optimiser's or a sweep's design is (so that its modes are
/// named against the file's where their energy is ambiguous).
fn lag_softened(factor: f64) -> Problem {
    let mut file = common::baseline();
    file.design_variables.clear();
    let mut p = file.derived();
    for e in &mut p.blade.elements {
        e.ei_lag *= factor;
    }
    p
}

fn design_modes(p: &Problem) -> ModeSet {
    let pitch = rotoropt::flight::reference_pitch(p);
    let structure = BladeStructure::from_problem(p, pitch);
    let start = BladeStructure::start_of(p, pitch);
    modes::rotating_modes(&structure, start.as_ref(), 1.0, &p.discretisation.modes).unwrap()
}

/// Lag 2 veers with flap 2 near EI lag × 0.49 (3.39 and 3.43/rev, their energies half and
/// half). Through the veer the two modes keep one flap and one lag label; where the
/// energy has no two-to-one majority they are named after the file's modes by shape, and
/// where that match has no two-to-one majority either (the designs at which the names
/// pass from one branch to the other) the modes and the analysis say so.
#[test]
fn veering_modes_are_named_after_the_start_design() {
    let (mut matched, mut ambiguous, mut against_energy) = (0, 0, 0);
    for k in 0..=150 {
        let factor = 0.485 + 0.0001 * k as f64;
        let set = design_modes(&lag_softened(factor));
        let veering: Vec<_> = set
            .kept
            .iter()
            .map(|&i| &set.all[i])
            .filter(|m| (3.3..3.5).contains(&m.frequency_per_rev))
            .collect();
        assert_eq!(veering.len(), 2, "EI lag × {factor}");
        let mut names: Vec<_> = veering
            .iter()
            .map(|m| mode_name(m.kind, m.kind_index))
            .collect();
        names.sort();
        assert_eq!(names, ["flap 2", "lag 2"], "EI lag × {factor}");
        for m in &veering {
            let [_, lag, flap, _] = m.energy_fractions;
            let majority = lag.max(flap) / lag.min(flap);
            assert_eq!(
                m.matched.is_some(),
                majority < modes::ENERGY_MAJORITY,
                "EI lag × {factor}: {m:?}"
            );
            if let Some(s) = m.matched {
                matched += 1;
                assert_eq!((s.kind, s.kind_index), (m.kind, m.kind_index));
                assert_eq!(s.ambiguous, s.mac < modes::MATCH_MAJORITY * s.runner_up_mac);
                // The runner-up is the other veering mode's namesake.
                assert_ne!(s.runner_up, (s.kind, s.kind_index));
                ambiguous += usize::from(s.ambiguous);
                let by_energy = if lag > flap {
                    DofKind::Lag
                } else {
                    DofKind::Flap
                };
                against_energy += usize::from(by_energy != m.kind);
            }
        }
        assert_eq!(
            set.identity_warnings().len(),
            veering
                .iter()
                .filter(|m| m.matched.is_some_and(|s| s.ambiguous))
                .count()
        );
    }
    // The shapes, not the energy, decided somewhere (the softened lag modes resemble the
    // file's flap 2 before their energy turns), and the hand-over was caught.
    assert!(
        matched > 0 && against_energy > 0 && ambiguous > 0,
        "{matched} {against_energy} {ambiguous}"
    );
    // The file's own design, and a design derived from it unchanged, are named by energy
    // alone, as before.
    for set in [
        design_modes(&common::baseline()),
        design_modes(&lag_softened(1.0)),
    ] {
        assert!(set.all.iter().all(|m| m.matched.is_none()));
    }
}

/// An analysis at the hand-over design warns that a kept mode's name is a guess.
#[test]
fn an_ambiguous_name_is_reported_by_the_analysis() {
    let factor = 0.4905;
    assert!(
        !design_modes(&lag_softened(factor))
            .identity_warnings()
            .is_empty()
    );
    let mut p = lag_softened(factor);
    p.flight.advance_ratio = 0.0;
    let a = Analysis::run(&p, &NewtonSettings::default()).unwrap();
    let warnings = rotoropt::analysis::validity(&a);
    assert!(
        warnings
            .iter()
            .any(|w| w.kind == rotoropt::analysis::ValidityKind::ModeIdentity
                && w.value < modes::MATCH_MAJORITY
                && w.message.contains("mode identity ambiguous")),
        "EI lag × {factor}: {warnings:?}"
    );
}

/// Named jointly, two modes that each hold more flap than lag energy (a torsion part
/// takes the rest) take one flap and one lag label when their shapes are the start
/// design's flap and lag modes mixed: named one by one, both would be flap.
#[test]
fn mixed_modes_are_named_together() {
    use nalgebra::{DMatrix, DVector};
    use rotoropt::modes::Mode;
    let mode = |kind, kind_index, fractions: [f64; 4], shape: [f64; 3]| Mode {
        kind,
        kind_index,
        eigenvalue: 1.0,
        frequency_per_rev: 1.0,
        energy_fractions: fractions,
        matched: None,
        shape: DVector::from_column_slice(&shape),
    };
    // Dofs: lag, flap, torsion; the identity mass matrix.
    let reference = [
        mode(DofKind::Lag, 1, [0.0, 1.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        mode(DofKind::Flap, 1, [0.0, 0.0, 1.0, 0.0], [0.0, 1.0, 0.0]),
        mode(DofKind::Torsion, 1, [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0]),
    ];
    let shape = |lag: f64, flap: f64, torsion: f64| [lag.sqrt(), flap.sqrt(), torsion.sqrt()];
    let mut design = vec![
        mode(DofKind::Flap, 1, [0.0, 0.3, 0.5, 0.2], shape(0.3, 0.5, 0.2)),
        mode(
            DofKind::Flap,
            2,
            [0.0, 0.4, 0.45, 0.15],
            shape(0.4, 0.45, 0.15),
        ),
        mode(
            DofKind::Torsion,
            1,
            [0.0, 0.05, 0.05, 0.9],
            shape(0.05, 0.05, 0.9),
        ),
    ];
    modes::label_against(&mut design, 8, &reference, &DMatrix::identity(3, 3));
    let names: Vec<_> = design
        .iter()
        .map(|m| mode_name(m.kind, m.kind_index))
        .collect();
    assert_eq!(names, ["flap 1", "lag 1", "torsion 1"]);
    assert!(design[2].matched.is_none());
    // With the identity mass and pure reference modes each criterion is an energy
    // fraction: lag by 0.4 against flap by 0.45, and flap by 0.5 against lag by 0.3, both
    // short of two to one, so both names are guesses and say so.
    let second = design[1].matched.unwrap();
    assert!((second.mac - 0.4).abs() < 1e-12, "{second:?}");
    assert_eq!(second.runner_up, (DofKind::Flap, 1));
    assert!((second.runner_up_mac - 0.45).abs() < 1e-12 && second.ambiguous);
    let first = design[0].matched.unwrap();
    assert!(
        (first.mac - 0.5).abs() < 1e-12 && first.ambiguous,
        "{first:?}"
    );
    let warning = design[1].identity_warning().unwrap();
    assert!(
        warning.contains("named lag 1 after the start design's lag 1"),
        "{warning}"
    );
}

/// The baseline with the c.g. at 30% chord and every element's GJ times `factor`,
/// derived from the file (so that its modes are named against the file's).
fn aft_cg_torsion_scaled(factor: f64) -> Problem {
    let mut file = common::baseline();
    file.design_variables.clear();
    let mut p = file.derived();
    let offset = (0.25 - 0.30) * p.rotor.chord;
    for e in &mut p.blade.elements {
        e.cg_offset = offset;
        e.gj *= factor;
    }
    p
}

/// Whether the name torsion 2 is on the upper of the two modes between 13 and 15/rev.
fn torsion_2_on_upper_branch(set: &ModeSet) -> bool {
    let pair: Vec<_> = set
        .all
        .iter()
        .filter(|m| (13.0..15.0).contains(&m.frequency_per_rev))
        .collect();
    assert_eq!(pair.len(), 2, "two modes between 13 and 15/rev");
    pair[1].kind == DofKind::Torsion && pair[1].kind_index == 2
}

/// With the c.g. at 30% chord, torsion 2 (kept) crosses flap 4 (left out by the counts)
/// as GJ grows past about 1.05 times the baseline's: the two veer, and the name torsion
/// 2 passes from the lower branch to the upper. Kept alone, the named mode would change
/// from one branch to the other there, and the hub loads with it. Both are kept where
/// the name is a guess, so the basis spans the same plane on both sides: across the
/// designs where the name passes (found by bisection to 1e-9 in the factor) the 4P loads
/// agree to 1e-6 relative, where a step of 1e-9 moves them by about that fraction of
/// their gradient (well below 1e-6), and a basis that swapped a mode would move them by
/// the left-out mode's share (the 4.8e-3 jump of the optimisation's objective where
/// axial 1 and lag 4 veer).
#[test]
fn a_kept_mode_veering_with_a_left_out_one_keeps_both() {
    let (mut below, mut above) = (1.0, 1.2);
    assert!(!torsion_2_on_upper_branch(&design_modes(
        &aft_cg_torsion_scaled(below)
    )));
    assert!(torsion_2_on_upper_branch(&design_modes(
        &aft_cg_torsion_scaled(above)
    )));
    while above - below > 1e-9 {
        let middle = 0.5 * (below + above);
        if torsion_2_on_upper_branch(&design_modes(&aft_cg_torsion_scaled(middle))) {
            above = middle;
        } else {
            below = middle;
        }
    }
    let kept_frequencies = |set: &ModeSet| -> Vec<f64> {
        set.kept
            .iter()
            .map(|&i| set.all[i].frequency_per_rev)
            .collect()
    };
    let (lower, upper) = (
        design_modes(&aft_cg_torsion_scaled(below)),
        design_modes(&aft_cg_torsion_scaled(above)),
    );
    for set in [&lower, &upper] {
        assert_eq!(set.partners.len(), 1, "one mode kept as a partner");
        let partner = &set.all[set.partners[0]];
        assert!(
            (13.0..15.0).contains(&partner.frequency_per_rev),
            "the partner is the other member of the veering pair: {partner:?}"
        );
    }
    for (a, b) in kept_frequencies(&lower)
        .iter()
        .zip(kept_frequencies(&upper))
    {
        assert!((a - b).abs() < 1e-6, "kept frequencies {a} and {b}");
    }
    let loads = |factor: f64| {
        Analysis::run(&aft_cg_torsion_scaled(factor), &NewtonSettings::default())
            .unwrap()
            .vibratory_hub_loads()
    };
    let (l, u) = (loads(below), loads(above));
    for (k, (a, b)) in l.iter().zip(&u).enumerate() {
        assert!(
            (a - b).abs() <= 1e-6 * a.abs().max(b.abs()),
            "4P load {k}: {a:e} below and {b:e} above where torsion 2's name passes"
        );
    }
}

/// A design where a constrained mode's name is a guess is refused by the optimiser's
/// evaluation, as a design that does not trim is (the step is rejected and a shorter
/// one tried), with the reason; the same problem evaluates at designs whose modes
/// name themselves. Lag 2 and flap 2 veer near EI lag × 0.49, and a band on lag 2 is
/// the constraint.
#[test]
fn a_constrained_mode_without_a_clear_name_refuses_the_design() {
    let ei_lag = common::baseline().blade.elements[0].ei_lag;
    let mut problem = hover_problem(
        "ei_lag",
        0.1 * ei_lag,
        1.5 * ei_lag,
        serde_json::json!({ "frequency_bands": [{ "mode": "lag", "index": 2, "min": 3.0 }] }),
    );
    let ambiguous = (0..=150)
        .map(|k| 0.485 + 0.0001 * k as f64)
        .find(|&f| {
            let set = design_modes(&lag_softened(f));
            set.kept.iter().any(|&i| {
                let m = &set.all[i];
                m.kind == DofKind::Lag && m.kind_index == 2 && m.identity_warning().is_some()
            })
        })
        .expect("lag 2's name is a guess somewhere in the veering");
    let start = problem.start_values();
    let at = |f: f64| -> Vec<f64> { start.iter().map(|v| v * f).collect() };
    let refused = problem.evaluate(&at(ambiguous)).unwrap_err();
    assert!(
        refused
            .message
            .contains("lag 2 is constrained and its name is a guess"),
        "{}",
        refused.message
    );
    for f in [1.0, 0.6] {
        problem
            .evaluate(&at(f))
            .unwrap_or_else(|e| panic!("EI lag × {f}: {}", e.message));
    }
}

/// A derived design written out (as `optimum.json` is) carries the file's blade as
/// `mode_names_from`, so that read back it names its modes as the run did: here a
/// design where two modes share a veering and one is named by shape. A
/// `mode_names_from` on another mesh is refused, naming the field.
#[test]
fn a_written_design_names_its_modes_as_the_run_did() {
    let design = aft_cg_torsion_scaled(1.05);
    let written = design.to_json();
    assert!(written.contains("\"mode_names_from\""));
    let read = Problem::from_json(&written, "optimum.json").unwrap();
    let labels = |set: &ModeSet| -> Vec<(DofKind, usize, u64)> {
        set.kept
            .iter()
            .map(|&i| {
                let m = &set.all[i];
                (m.kind, m.kind_index, m.frequency_per_rev.to_bits())
            })
            .collect()
    };
    let (ours, theirs) = (design_modes(&design), design_modes(&read));
    assert!(
        ours.all.iter().any(|m| m.matched.is_some()),
        "a mode named by shape"
    );
    assert_eq!(labels(&ours), labels(&theirs));

    let mut json: serde_json::Value = serde_json::from_str(&written).unwrap();
    json["mode_names_from"]["elements"][0]["length"] = 0.1.into();
    json["mode_names_from"]["elements"][1]["length"] = 0.3.into();
    let error = Problem::from_json(&json.to_string(), "optimum.json").unwrap_err();
    let message = error.to_string();
    assert!(
        message.contains("mode_names_from.elements[*].length"),
        "{message}"
    );
}
