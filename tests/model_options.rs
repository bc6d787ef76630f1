//! The model options of `discretisation` (rotary_inertia, tension_torsion,
//! stretched_tension): what each term does to the baseline's frequencies, that the
//! defaults are today's model, and that the forward-flight commands take them (the
//! stretched tension alone is refused there).
//!
//! The sizes in (b) are those an independent BModes-style rotating-beam code found for
//! each term (issue 15), quoted there to two significant digits; the tolerance of each is
//! 0.1 percentage point, the rounding of those digits with a margin for the mesh.

use std::process::Command;

use rotoropt::modes::{self, Mode};
use rotoropt::problem::{ModeCounts, Problem};
use rotoropt::structure::{BladeStructure, DofKind};

mod common;

const BASELINE: &str = include_str!("../problems/lim-chopra-baseline.json");

/// The baseline with the named options off and three modes of each bending kind.
fn without(options: &[&str]) -> Problem {
    let mut p = common::baseline();
    let d = &mut p.discretisation;
    for option in options {
        match *option {
            "rotary_inertia" => d.rotary_inertia = false,
            "tension_torsion" => d.tension_torsion = false,
            "stretched_tension" => d.stretched_tension = false,
            other => panic!("no option {other}"),
        }
    }
    p
}

fn all_modes(problem: &Problem) -> Vec<Mode> {
    let structure =
        BladeStructure::from_problem(problem, rotoropt::flight::reference_pitch(problem));
    let matrices = structure.rotating_matrices(1.0);
    modes::free_vibration(&structure, &matrices).expect("modes")
}

fn frequency(modes: &[Mode], kind: DofKind, index: usize) -> f64 {
    modes
        .iter()
        .find(|m| m.kind == kind && m.kind_index == index)
        .unwrap_or_else(|| panic!("no {kind:?} mode {index}"))
        .frequency_per_rev
}

/// How much higher, in percent, `kind index` is with the full model than without `option`.
fn raised_by(option: &str, kind: DofKind, index: usize) -> f64 {
    let full = frequency(&all_modes(&common::baseline()), kind, index);
    let reduced = frequency(&all_modes(&without(&[option])), kind, index);
    100.0 * (full / reduced - 1.0)
}

fn assert_percent(option: &str, kind: DofKind, index: usize, expected: f64) {
    let got = raised_by(option, kind, index);
    assert!(
        (got - expected).abs() <= 0.1,
        "{kind:?} {index} with {option}: {got:+.3}% against {expected:+.1}%"
    );
}

fn rotoropt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rotoropt"))
        .args(args)
        .output()
        .expect("rotoropt runs")
}

/// The problem `p` as a file in a scratch directory.
fn write(p: &Problem, name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rotoropt-model-options-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(name);
    std::fs::write(&file, p.to_json()).unwrap();
    file
}

/// (a) Paper: "the first ... torsional frequency is 4.47/rev", second lag 4.3/rev. With
/// the two terms the paper's code leaves out removed, our `modes` gives both within 0.3%.
#[test]
fn without_rotary_inertia_and_tension_torsion_the_paper_frequencies_come_out() {
    let file = write(
        &without(&["rotary_inertia", "tension_torsion"]),
        "paper-like.json",
    );
    let out = rotoropt(&["modes", "--json", file.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let find = |kind: &str, index: u64| {
        json["modes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["kind"] == kind && m["kind_index"] == index)
            .unwrap_or_else(|| panic!("no {kind} {index}"))["frequency_per_rev"]
            .as_f64()
            .unwrap()
    };
    let (lag2, torsion1) = (find("lag", 2), find("torsion", 1));
    assert!((lag2 / 4.3 - 1.0).abs() <= 0.003, "lag 2 = {lag2}");
    assert!(
        (torsion1 / 4.47 - 1.0).abs() <= 0.003,
        "torsion 1 = {torsion1}"
    );
}

/// (b) The tension–torsion stiffness T k_A² raises torsion 1 by 2.8% and, the section's
/// tension axis being on its elastic axis, leaves the bending modes alone.
#[test]
fn tension_torsion_raises_the_torsion_frequency() {
    assert_percent("tension_torsion", DofKind::Torsion, 1, 2.8);
    for (kind, index) in [(DofKind::Lag, 1), (DofKind::Flap, 1), (DofKind::Lag, 2)] {
        let change = raised_by("tension_torsion", kind, index);
        assert!(change.abs() < 1e-4, "{kind:?} {index} moved {change}%");
    }
}

/// (b) The bending rotary inertia with its centrifugal softening lowers lag 2 by 1.0%,
/// lag 3 by 2.4% and flap 3 by 0.7%; the torsional inertia stays, so torsion 1 does not
/// move (to the coupling of torsion with bending, below 0.01%).
#[test]
fn rotary_inertia_lowers_the_higher_bending_frequencies() {
    let mut full = common::baseline();
    let mut reduced = without(&["rotary_inertia"]);
    let three = ModeCounts {
        flap: 3,
        lag: 3,
        torsion: 1,
        axial: 0,
    };
    full.discretisation.modes = three.clone();
    reduced.discretisation.modes = three;
    let (full, reduced) = (all_modes(&full), all_modes(&reduced));
    let lowered = |kind, index| {
        100.0 * (1.0 - frequency(&full, kind, index) / frequency(&reduced, kind, index))
    };
    for (kind, index, expected) in [
        (DofKind::Lag, 2, 1.0),
        (DofKind::Lag, 3, 2.4),
        (DofKind::Flap, 3, 0.7),
    ] {
        let got = lowered(kind, index);
        assert!(
            (got - expected).abs() <= 0.1,
            "{kind:?} {index}: {got:.3}% lower, expected {expected}%"
        );
    }
    let torsion = lowered(DofKind::Torsion, 1);
    assert!(torsion.abs() < 0.01, "torsion 1 moved {torsion}%");
}

/// (b) The tension of the stretched equilibrium (larger than the rigid blade's, the load
/// growing as the blade stretches) raises lag 1 by 0.23%; here to 0.03 points, the
/// issue's figure having three decimals.
#[test]
fn stretched_tension_raises_the_first_lag_frequency() {
    let got = raised_by("stretched_tension", DofKind::Lag, 1);
    assert!((got - 0.23).abs() <= 0.03, "lag 1: {got:+.3}%");
}

/// (c) With every option at its default the frequencies are today's, as committed in
/// results/baseline/modes.json (to the last bit: the default model is the same
/// arithmetic), and a problem file that spells the defaults out is the
/// same problem, written back without them.
#[test]
fn the_defaults_are_the_full_model_of_today() {
    let committed: serde_json::Value =
        serde_json::from_str(include_str!("../results/baseline/modes.json")).unwrap();
    let problem = common::baseline();
    let structure =
        BladeStructure::from_problem(&problem, rotoropt::flight::reference_pitch(&problem));
    let set = modes::rotating_modes(&structure, None, 1.0, &problem.discretisation.modes).unwrap();
    let ours = set.summary();
    let theirs = committed["modes"].as_array().unwrap();
    assert_eq!(ours.len(), theirs.len());
    for (m, c) in ours.iter().zip(theirs) {
        let expected = c["frequency_per_rev"].as_f64().unwrap();
        assert_eq!(m.frequency_per_rev, expected, "mode {}", m.index);
    }

    let mut spelled: serde_json::Value = serde_json::from_str(BASELINE).unwrap();
    for option in ["rotary_inertia", "tension_torsion", "stretched_tension"] {
        spelled["discretisation"][option] = true.into();
    }
    let spelled = Problem::from_json(&spelled.to_string(), "spelled.json").unwrap();
    assert_eq!(spelled, problem);
    let written = problem.to_json();
    for option in ["rotary_inertia", "tension_torsion", "stretched_tension"] {
        assert!(!written.contains(option), "{option} written out");
    }
    let off = without(&["tension_torsion"]).to_json();
    assert!(off.contains("\"tension_torsion\": false"), "{off}");
}

/// (d) Without tension–torsion (a section property, so in every code path) and without
/// the bending rotary inertia (a split of the kinetic energy that the response takes as
/// the modes do) the rotor trims, and the exact design derivatives still agree with
/// central differences (tests/sensitivity.rs holds the rotary inertia's to more digits);
/// the stretched tension, which the forward-flight response keeps, is refused there with
/// the field named and exit code 2, and taken by `modes`.
#[test]
fn forward_flight_takes_tension_torsion_and_rotary_inertia_off_and_refuses_the_other() {
    for option in ["tension_torsion", "rotary_inertia"] {
        let file = write(&without(&[option]), &format!("no-{option}.json"));
        let out = rotoropt(&["analyze", "--json", file.to_str().unwrap()]);
        assert!(
            out.status.success(),
            "{option}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }

    let mut design: serde_json::Value =
        serde_json::from_str(include_str!("../problems/lim-chopra-optimization.json")).unwrap();
    design.as_object_mut().unwrap().remove("$schema");
    design["discretisation"]["tension_torsion"] = false.into();
    design["discretisation"]["rotary_inertia"] = false.into();
    // The non-structural mass moves every frequency, the axial ones too: with the
    // stiffnesses alone their gradients are zero and the relative check has no scale.
    design["design_variables"] = serde_json::json!([
        {"kind": "nsm", "lower": 0.0, "upper": 0.05},
        {"kind": "gj", "lower": 0.004305, "upper": 0.007995},
        {"kind": "ei_lag", "lower": 0.01876, "upper": 0.03484}
    ]);
    let design = Problem::from_json(&design.to_string(), "design.json").unwrap();
    let file = write(&design, "design-paper-like.json");
    let out = rotoropt(&["sensitivity", "--check", file.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );

    let option = "stretched_tension";
    let file = write(&without(&[option]), &format!("no-{option}.json"));
    let path = file.to_str().unwrap();
    for command in ["analyze", "stability", "sensitivity"] {
        let out = rotoropt(&[command, path]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{command} {option}: {stderr}");
        assert!(
            stderr.contains(&format!("discretisation.{option} = false")),
            "{command}: {stderr}"
        );
    }
    assert!(rotoropt(&["modes", path]).status.success());
}
