//! Every class of bad problem file gives a clear error naming the file, the JSON path of
//! the field, the value and what is allowed; malformed JSON gives line and column; the
//! binary exits with code 2 and never panics.
//!
//! Each test starts from the shipped baseline, mutates it (as a `serde_json::Value`, or
//! as text for malformed JSON) and checks the error variant, its path and its message.

use std::path::PathBuf;
use std::process::Command;

use rotoropt::problem::{Problem, ProblemError};
use serde_json::{Value, json};

const BASELINE: &str = include_str!("../problems/lim-chopra-baseline.json");

/// The file name the mutated problems are reported under.
const FILE: &str = "problems/mutated-baseline.json";

fn baseline() -> Value {
    serde_json::from_str(BASELINE).expect("the baseline is valid JSON")
}

/// Sets the field at a JSON pointer (which must exist, or its parent must be an object).
fn set(problem: &mut Value, pointer: &str, value: Value) {
    match problem.pointer_mut(pointer) {
        Some(slot) => *slot = value,
        None => {
            let (parent, key) = pointer.rsplit_once('/').expect("a pointer has a '/'");
            problem
                .pointer_mut(parent)
                .and_then(Value::as_object_mut)
                .unwrap_or_else(|| panic!("no object at {parent}"))
                .insert(key.to_string(), value);
        }
    }
}

/// Removes the field at a JSON pointer.
fn remove(problem: &mut Value, pointer: &str) -> Value {
    let (parent, key) = pointer.rsplit_once('/').expect("a pointer has a '/'");
    problem
        .pointer_mut(parent)
        .and_then(Value::as_object_mut)
        .unwrap_or_else(|| panic!("no object at {parent}"))
        .remove(key)
        .unwrap_or_else(|| panic!("no field at {pointer}"))
}

fn load(problem: &Value) -> Result<Problem, ProblemError> {
    let text = serde_json::to_string_pretty(problem).expect("a Value serialises");
    Problem::from_json(&text, FILE)
}

fn assert_contains(message: &str, part: &str) {
    assert!(
        message.contains(part),
        "message {message:?} does not contain {part:?}"
    );
}

/// The problem must fail validation at `path` with `value`; the message must name the
/// file, the path, the value and contain each of `allowed`. Returns the message.
fn expect_invalid(problem: &Value, path: &str, value: &str, allowed: &[&str]) -> String {
    let error = load(problem).expect_err("the mutated problem must be rejected");
    let message = error.to_string();
    match &error {
        ProblemError::Invalid {
            file,
            path: p,
            value: v,
            allowed: a,
        } => {
            assert_eq!(file, FILE, "{message}");
            assert_eq!(p, path, "{message}");
            assert_eq!(v, value, "{message}");
            assert!(!a.is_empty(), "{message}: says nothing of what is allowed");
        }
        other => panic!("expected ProblemError::Invalid at {path}, got {other:?}"),
    }
    assert_contains(&message, FILE);
    assert_contains(&message, &format!("{path} = {value}"));
    for part in allowed {
        assert_contains(&message, part);
    }
    message
}

/// The text must fail to parse at `path`; the message must name the file, the path,
/// the line and column, and contain each of `words`. Returns (line, column, message).
fn expect_json(text: &str, path: &str, words: &[&str]) -> (usize, usize, String) {
    let error = Problem::from_json(text, FILE).expect_err("the text must be rejected");
    let message = error.to_string();
    match &error {
        ProblemError::Json {
            file,
            line,
            column,
            path: p,
            message: m,
        } => {
            assert_eq!(file, FILE, "{message}");
            assert_eq!(p, path, "{message}");
            assert!(*line >= 1, "{message}");
            assert!(
                !m.contains(" at line "),
                "{message}: the position is repeated in the message"
            );
            assert_contains(&message, &format!("{FILE}:{line}:{column}: {path}: "));
            for word in words {
                assert_contains(&message, word);
            }
            (*line, *column, message)
        }
        other => panic!("expected ProblemError::Json at {path}, got {other:?}"),
    }
}

/// 1-based line and column of byte offset `at` in `text` (ASCII text).
fn line_column(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = at - before.rfind('\n').map_or(0, |newline| newline + 1) + 1;
    (line, column)
}

/// Byte offset of the `n`th (0-based) occurrence of `needle` in `text`.
fn nth_offset(text: &str, needle: &str, n: usize) -> usize {
    text.match_indices(needle)
        .nth(n)
        .unwrap_or_else(|| panic!("{needle:?} does not occur {} times", n + 1))
        .0
}

// ---------------------------------------------------------------------------------------
// The baseline itself.

#[test]
fn baseline_loads_and_validates() {
    let problem = Problem::from_json(BASELINE, FILE).expect("the baseline is valid");
    problem.validate(FILE).expect("the baseline validates");
    assert_eq!(problem.rotor.blades, 4);
    assert_eq!(problem.rotor.chord, 0.055);
    assert_eq!(problem.blade.elements.len(), 5);
    assert_eq!(problem.discretisation.modes.total(), 8);

    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("problems/lim-chopra-baseline.json");
    let from_disk = Problem::from_file(&path).expect("the shipped file loads from disk");
    assert_eq!(from_disk, problem);

    // What the program writes, it reads back unchanged.
    let again = Problem::from_json(&problem.to_json(), "round-trip.json").expect("round trip");
    assert_eq!(again, problem);
}

// ---------------------------------------------------------------------------------------
// Malformed JSON: line and column.

#[test]
fn truncated_file_gives_line_and_column() {
    assert!(BASELINE.is_ascii(), "line_column counts bytes");
    // Cut the file just after `"ei_lag": 0.0268,` of element 2.
    let field = nth_offset(BASELINE, "\"ei_lag\": 0.0268,", 2);
    let cut = field + "\"ei_lag\": 0.0268,".len();
    let text = &BASELINE[..cut];
    let (line, column, message) = expect_json(text, "blade.elements[2]", &["EOF"]);
    assert_eq!((line, column), line_column(text, cut - 1), "{message}");

    // Cut in the middle of a number, in the flight condition.
    let cut = nth_offset(BASELINE, "\"advance_ratio\": 0.3", 0) + "\"advance_ratio\": 0.".len();
    let text = &BASELINE[..cut];
    let (line, column, message) = expect_json(text, "flight.advance_ratio", &["EOF"]);
    assert_eq!(line, line_column(text, cut - 1).0, "{message}");
    assert!(column >= line_column(text, cut - 1).1, "{message}");

    // An empty file (serde_json reports column 0: before the first character).
    let (line, _, _) = expect_json("", ".", &["EOF"]);
    assert_eq!(line, 1);
}

#[test]
fn stray_comma_gives_line_and_column() {
    // A trailing comma after the last field of element 2.
    let last = nth_offset(BASELINE, "\"nsm_station\": 0.5", 2) + "\"nsm_station\": 0.5".len();
    let text = format!("{},{}", &BASELINE[..last], &BASELINE[last..]);
    let brace = last + 1 + text[last + 1..].find('}').expect("the element closes");
    let (line, column, message) = expect_json(&text, "blade.elements[2]", &["trailing comma"]);
    assert_eq!((line, column), line_column(&text, brace), "{message}");
    assert_contains(&message, &format!("{FILE}:{line}:{column}: "));
    assert!(!message.contains(".?"), "{message}: unclear path");

    // A doubled comma between two fields of element 2.
    let comma = nth_offset(BASELINE, "\"ei_lag\": 0.0268,", 2) + "\"ei_lag\": 0.0268".len();
    let text = format!("{},{}", &BASELINE[..=comma], &BASELINE[comma + 1..]);
    let (line, column, message) = expect_json(&text, "blade.elements[2]", &[]);
    assert_eq!((line, column), line_column(&text, comma + 1), "{message}");

    // A trailing comma at the end of the element list.
    let end = nth_offset(BASELINE, "}\n    ]", 0) + 1;
    let text = format!("{},{}", &BASELINE[..end], &BASELINE[end..]);
    let bracket = end + 1 + text[end + 1..].find(']').expect("the list closes");
    let (line, column, message) = expect_json(&text, "blade.elements", &["trailing comma"]);
    assert_eq!((line, column), line_column(&text, bracket), "{message}");
}

#[test]
fn trailing_text_after_the_problem_is_an_error() {
    let text = format!("{BASELINE}\n}}\n");
    let (line, _, message) = expect_json(&text, ".", &["trailing characters"]);
    assert_eq!(line, BASELINE.lines().count() + 2, "{message}");
}

// ---------------------------------------------------------------------------------------
// Shape of the file: missing, unknown and mistyped fields.

#[test]
fn missing_field_names_the_field_and_its_object() {
    let mut problem = baseline();
    remove(&mut problem, "/blade/elements/2/ei_lag");
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(&text, "blade.elements[2]", &["missing field `ei_lag`"]);

    let mut problem = baseline();
    remove(&mut problem, "/flight/fuselage_cg/below_hub");
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(&text, "flight.fuselage_cg", &["missing field `below_hub`"]);

    let mut problem = baseline();
    remove(&mut problem, "/discretisation");
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(&text, ".", &["missing field `discretisation`"]);
}

#[test]
fn unknown_field_names_the_field() {
    let mut problem = baseline();
    let value = remove(&mut problem, "/blade/elements/2/ei_lag");
    set(&mut problem, "/blade/elements/2/ei_lagg", value);
    let text = serde_json::to_string_pretty(&problem).unwrap();
    let (_, _, message) = expect_json(
        &text,
        "blade.elements[2].ei_lagg",
        &["unknown field `ei_lagg`", "expected one of", "`ei_lag`"],
    );
    assert_contains(&message, "`nsm_station`");

    // At the top level, and in a nested object.
    let mut problem = baseline();
    let value = remove(&mut problem, "/discretisation");
    set(&mut problem, "/discretization", value);
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(
        &text,
        "discretization",
        &["unknown field `discretization`", "`discretisation`"],
    );

    let mut problem = baseline();
    set(&mut problem, "/discretisation/modes/bending", json!(2));
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(
        &text,
        "discretisation.modes.bending",
        &["unknown field `bending`", "`flap`", "`axial`"],
    );
}

#[test]
fn wrong_type_names_the_value_and_the_type_expected() {
    let mut problem = baseline();
    set(&mut problem, "/blade/elements/2/ei_lag", json!("0.0268"));
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(
        &text,
        "blade.elements[2].ei_lag",
        &["invalid type", "string \"0.0268\"", "f64"],
    );

    let mut problem = baseline();
    set(&mut problem, "/rotor/blades", json!(4.5));
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(&text, "rotor.blades", &["4.5", "usize"]);

    let mut problem = baseline();
    set(&mut problem, "/discretisation/modes/flap", json!(-1));
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(&text, "discretisation.modes.flap", &["-1", "usize"]);

    let mut problem = baseline();
    set(&mut problem, "/blade/elements", json!({}));
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(&text, "blade.elements", &["invalid type", "sequence"]);

    let mut problem = baseline();
    set(&mut problem, "/airfoil/drag", Value::Null);
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(&text, "airfoil.drag", &["null", "f64"]);
}

#[test]
fn unknown_inflow_model_lists_the_models() {
    let mut problem = baseline();
    set(&mut problem, "/flight/inflow", json!("momentum"));
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(
        &text,
        "flight.inflow",
        &[
            "unknown variant `momentum`",
            "`uniform`",
            "`drees`",
            "`pitt_peters`",
        ],
    );

    // Case matters: the names are snake case.
    let mut problem = baseline();
    set(&mut problem, "/flight/inflow", json!("Drees"));
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(
        &text,
        "flight.inflow",
        &["unknown variant `Drees`", "`drees`"],
    );
}

#[test]
fn unknown_hub_type_lists_the_hub_types() {
    let mut problem = baseline();
    set(&mut problem, "/rotor/hub", json!("teetering"));
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(
        &text,
        "rotor.hub",
        &[
            "unknown variant `teetering`",
            "`hingeless`",
            "`articulated`",
        ],
    );
}

#[test]
fn hinges_must_match_the_hub_type() {
    let mut problem = baseline();
    set(&mut problem, "/rotor/hinge", json!({"flap_spring": 0.0}));
    expect_invalid(
        &problem,
        "rotor.hinge",
        "{…}",
        &["hingeless hub has no hinges"],
    );
    let mut problem = baseline();
    set(&mut problem, "/rotor/hub", json!("articulated"));
    expect_invalid(&problem, "rotor.hinge", "absent", &["needs rotor.hinge"]);
    set(&mut problem, "/rotor/hinge", json!({}));
    expect_invalid(&problem, "rotor.hinge", "{}", &["at least one hinge"]);
    for field in ["flap_spring", "lag_spring"] {
        set(&mut problem, "/rotor/hinge", json!({ field: -0.1 }));
        expect_invalid(
            &problem,
            &format!("rotor.hinge.{field}"),
            "-0.1",
            &["must be zero or positive"],
        );
    }
    set(
        &mut problem,
        "/rotor/hinge",
        json!({"flap_spring": 0.0, "lag": 0.1}),
    );
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(
        &text,
        "rotor.hinge.lag",
        &["unknown field `lag`", "`lag_spring`"],
    );
    set(
        &mut problem,
        "/rotor/hinge",
        json!({"flap_spring": 0.0, "lag_spring": 0.16}),
    );
    load(&problem).expect("an articulated hub with both hinges is valid");
}

// ---------------------------------------------------------------------------------------
// Section properties.

#[test]
fn zero_and_negative_stiffness_are_rejected() {
    for field in ["ei_flap", "ei_lag", "gj", "ea"] {
        for (value, shown) in [(0.0, "0"), (-0.0268, "-0.0268"), (-200.0, "-200")] {
            let mut problem = baseline();
            set(
                &mut problem,
                &format!("/blade/elements/2/{field}"),
                json!(value),
            );
            expect_invalid(
                &problem,
                &format!("blade.elements[2].{field}"),
                shown,
                &["must be positive"],
            );
        }
    }
}

#[test]
fn zero_and_negative_mass_are_rejected() {
    for (value, shown) in [(0.0, "0"), (-1.0, "-1")] {
        let mut problem = baseline();
        set(&mut problem, "/blade/elements/0/mass", json!(value));
        expect_invalid(
            &problem,
            "blade.elements[0].mass",
            shown,
            &["must be positive"],
        );
    }
}

#[test]
fn negative_radii_of_gyration_are_rejected() {
    for field in ["k_a", "k_m1", "k_m2"] {
        let mut problem = baseline();
        set(
            &mut problem,
            &format!("/blade/elements/4/{field}"),
            json!(-0.01),
        );
        expect_invalid(
            &problem,
            &format!("blade.elements[4].{field}"),
            "-0.01",
            &["must be zero or positive"],
        );
    }
    let mut problem = baseline();
    set(&mut problem, "/blade/elements/4/k_m1", json!(0.0));
    set(&mut problem, "/blade/elements/4/k_m2", json!(0.0));
    expect_invalid(
        &problem,
        "blade.elements[4].k_m2",
        "0",
        &["cannot both be zero", "torsional inertia"],
    );
}

#[test]
fn offsets_outside_the_chord_are_rejected() {
    // c/R = 0.055 with the elastic axis at quarter chord: the leading edge is 0.01375
    // ahead of it and the trailing edge 0.04125 behind.
    let cases = [
        ("cg_offset", 0.02, "0.02"),   // ahead of the leading edge
        ("cg_offset", -0.05, "-0.05"), // behind the trailing edge
        ("nsm_offset", 0.03, "0.03"),  // ahead of the leading edge
        ("nsm_offset", -0.5, "-0.5"),  // behind the trailing edge
        ("ac_offset", 0.014, "0.014"), // just ahead of the leading edge
        ("tension_offset", -0.042, "-0.042"),
    ];
    for (field, value, shown) in cases {
        let mut problem = baseline();
        // Element values only: bounds of the design variables are tested on their own.
        remove(&mut problem, "/design_variables");
        set(
            &mut problem,
            &format!("/blade/elements/3/{field}"),
            json!(value),
        );
        let message = expect_invalid(
            &problem,
            &format!("blade.elements[3].{field}"),
            shown,
            &[
                "must lie within the chord",
                "trailing edge",
                "leading edge",
                "c/R = 0.055",
                "25% chord",
            ],
        );
        assert_contains(&message, "0.01375");
        assert_contains(&message, "-0.04125");
    }
    // On the edges is inside.
    let mut problem = baseline();
    // Element values only: bounds of the design variables are tested on their own.
    remove(&mut problem, "/design_variables");
    set(&mut problem, "/blade/elements/3/cg_offset", json!(0.01));
    set(&mut problem, "/blade/elements/3/nsm_offset", json!(-0.04));
    load(&problem).expect("offsets inside the chord are allowed");
}

#[test]
fn non_structural_mass_is_checked() {
    let mut problem = baseline();
    // Element values only: bounds of the design variables are tested on their own.
    remove(&mut problem, "/design_variables");
    set(&mut problem, "/blade/elements/4/nsm", json!(-0.1));
    expect_invalid(
        &problem,
        "blade.elements[4].nsm",
        "-0.1",
        &["must be zero or positive"],
    );

    for (value, shown) in [(1.5, "1.5"), (-0.1, "-0.1")] {
        let mut problem = baseline();
        // Element values only: bounds of the design variables are tested on their own.
        remove(&mut problem, "/design_variables");
        set(&mut problem, "/blade/elements/4/nsm", json!(0.2));
        set(&mut problem, "/blade/elements/4/nsm_station", json!(value));
        expect_invalid(
            &problem,
            "blade.elements[4].nsm_station",
            shown,
            &["must lie in [0, 1]"],
        );
    }

    let mut problem = baseline();
    // Element values only: bounds of the design variables are tested on their own.
    remove(&mut problem, "/design_variables");
    set(&mut problem, "/blade/elements/4/nsm", json!(0.2));
    set(&mut problem, "/blade/elements/4/nsm_station", json!(1.0));
    load(&problem).expect("a tip mass at the end of the last element is allowed");
}

#[test]
fn pretwist_out_of_range_is_rejected() {
    let mut problem = baseline();
    set(&mut problem, "/blade/elements/1/pretwist_deg", json!(-90.0));
    expect_invalid(
        &problem,
        "blade.elements[1].pretwist_deg",
        "-90",
        &["must lie in [-45, 45]"],
    );
}

// ---------------------------------------------------------------------------------------
// The blade as a whole.

#[test]
fn element_lengths_must_add_up_to_the_blade() {
    for (index, length) in [(4, 0.3), (4, 0.1), (0, 0.2000001)] {
        let mut problem = baseline();
        set(
            &mut problem,
            &format!("/blade/elements/{index}/length"),
            json!(length),
        );
        let error = load(&problem).expect_err("the blade is the wrong length");
        let ProblemError::Invalid { path, value, .. } = &error else {
            panic!("expected ProblemError::Invalid, got {error:?}");
        };
        assert_eq!(path, "blade.elements[*].length");
        let total: f64 = value.parse().expect("the value is the total length");
        assert!((total - (0.8 + length)).abs() < 1e-12, "{error}");
        expect_invalid(
            &problem,
            "blade.elements[*].length",
            value,
            &["element lengths must add up to the blade length 1"],
        );
    }

    // A zero or negative element length is named by element.
    for (value, shown) in [(0.0, "0"), (-0.2, "-0.2")] {
        let mut problem = baseline();
        set(&mut problem, "/blade/elements/1/length", json!(value));
        expect_invalid(
            &problem,
            "blade.elements[1].length",
            shown,
            &["must be positive"],
        );
    }
}

#[test]
fn empty_element_list_is_rejected() {
    let mut problem = baseline();
    set(&mut problem, "/blade/elements", json!([]));
    expect_invalid(
        &problem,
        "blade.elements",
        "[]",
        &["at least one beam element"],
    );
}

#[test]
fn elastic_axis_outside_the_chord_is_rejected() {
    let mut problem = baseline();
    set(&mut problem, "/blade/elastic_axis_chord", json!(1.25));
    expect_invalid(
        &problem,
        "blade.elastic_axis_chord",
        "1.25",
        &["must lie in [0, 1]"],
    );
}

// ---------------------------------------------------------------------------------------
// The rotor.

#[test]
fn solidity_inconsistent_with_chord_is_rejected() {
    // The paper prints c/R = 0.55; σ = 0.07 with four blades needs c/R = 0.055.
    let mut problem = baseline();
    set(&mut problem, "/rotor/chord", json!(0.55));
    expect_invalid(
        &problem,
        "rotor.solidity",
        "0.07",
        &[
            "must agree with N_b c/(πR)",
            "4 × 0.55",
            "0.70028",
            "rotor.chord",
        ],
    );

    // And the other way: the right chord with the wrong number of blades.
    let mut problem = baseline();
    set(&mut problem, "/rotor/blades", json!(3));
    expect_invalid(
        &problem,
        "rotor.solidity",
        "0.07",
        &["3 × 0.055", "0.05252"],
    );
}

#[test]
fn zero_blades_are_rejected() {
    let mut problem = baseline();
    set(&mut problem, "/rotor/blades", json!(0));
    expect_invalid(&problem, "rotor.blades", "0", &["must be at least 1"]);
}

#[test]
fn zero_and_negative_lock_number_are_rejected() {
    for (value, shown) in [(0.0, "0"), (-5.5, "-5.5")] {
        let mut problem = baseline();
        set(&mut problem, "/rotor/lock_number", json!(value));
        expect_invalid(&problem, "rotor.lock_number", shown, &["must be positive"]);
    }
}

#[test]
fn chord_and_solidity_out_of_range_are_rejected() {
    let mut problem = baseline();
    set(&mut problem, "/rotor/chord", json!(0.0));
    expect_invalid(&problem, "rotor.chord", "0", &["must be positive"]);

    let mut problem = baseline();
    set(&mut problem, "/rotor/solidity", json!(-0.07));
    expect_invalid(&problem, "rotor.solidity", "-0.07", &["must lie in (0, 1)"]);
}

// ---------------------------------------------------------------------------------------
// The flight condition and the airfoil.

#[test]
fn negative_and_absurd_advance_ratio_are_rejected() {
    for (value, shown) in [(-0.1, "-0.1"), (5.0, "5"), (0.61, "0.61")] {
        let mut problem = baseline();
        set(&mut problem, "/flight/advance_ratio", json!(value));
        expect_invalid(
            &problem,
            "flight.advance_ratio",
            shown,
            &["must lie in [0, 0.6]"],
        );
    }
    // Hover and the top of the range are allowed.
    for value in [0.0, 0.6] {
        let mut problem = baseline();
        set(&mut problem, "/flight/advance_ratio", json!(value));
        load(&problem).expect("an advance ratio in [0, 0.6] is allowed");
    }
}

#[test]
fn flight_and_airfoil_out_of_range_are_rejected() {
    let mut problem = baseline();
    set(
        &mut problem,
        "/flight/weight_coefficient_over_solidity",
        json!(0.0),
    );
    expect_invalid(
        &problem,
        "flight.weight_coefficient_over_solidity",
        "0",
        &["must be positive"],
    );

    let mut problem = baseline();
    set(&mut problem, "/flight/flat_plate_area", json!(-0.01));
    expect_invalid(
        &problem,
        "flight.flat_plate_area",
        "-0.01",
        &["must be zero or positive"],
    );

    let mut problem = baseline();
    set(&mut problem, "/airfoil/lift_slope", json!(0.0));
    expect_invalid(&problem, "airfoil.lift_slope", "0", &["must be positive"]);

    let mut problem = baseline();
    set(&mut problem, "/airfoil/drag", json!(-0.01));
    expect_invalid(
        &problem,
        "airfoil.drag",
        "-0.01",
        &["must be zero or positive"],
    );
}

// ---------------------------------------------------------------------------------------
// The discretisation.

#[test]
fn zero_modes_in_total_are_rejected() {
    let mut problem = baseline();
    set(
        &mut problem,
        "/discretisation/modes",
        json!({"flap": 0, "lag": 0, "torsion": 0, "axial": 0}),
    );
    let error = load(&problem).expect_err("no modes is an error");
    let message = error.to_string();
    let ProblemError::Invalid { path, value, .. } = &error else {
        panic!("expected ProblemError::Invalid, got {error:?}");
    };
    assert_eq!(path, "discretisation.modes");
    expect_invalid(
        &problem,
        "discretisation.modes",
        value,
        &[
            "at least one mode",
            "flap + lag + torsion + axial must be at least 1",
        ],
    );
    assert_contains(&message, FILE);

    // One mode of any kind is enough.
    let mut problem = baseline();
    set(
        &mut problem,
        "/discretisation/modes",
        json!({"flap": 1, "lag": 0, "torsion": 0, "axial": 0}),
    );
    load(&problem).expect("one mode is allowed");
}

#[test]
fn more_modes_of_a_kind_than_exist_are_rejected() {
    // Five elements: 10 flap, 10 lag, 10 torsion and 15 axial degrees of freedom.
    for (kind, count, available) in [
        ("flap", 11, 10),
        ("lag", 11, 10),
        ("torsion", 11, 10),
        ("axial", 16, 15),
    ] {
        let mut problem = baseline();
        set(
            &mut problem,
            &format!("/discretisation/modes/{kind}"),
            json!(count),
        );
        expect_invalid(
            &problem,
            &format!("discretisation.modes.{kind}"),
            &count.to_string(),
            &[
                &format!("must be from 0 to {available}"),
                &format!("at most {available} {kind} modes exist with 5 beam elements"),
            ],
        );
        // Exactly as many as exist is allowed by the validation.
        let mut problem = baseline();
        set(
            &mut problem,
            &format!("/discretisation/modes/{kind}"),
            json!(available),
        );
        load(&problem).expect("as many modes as degrees of freedom is allowed");
    }
}

#[test]
fn absurd_mode_counts_do_not_overflow() {
    // usize::MAX + 1 would wrap to 0 (or panic) if the total were taken first.
    let mut problem = baseline();
    set(&mut problem, "/discretisation/modes/flap", json!(u64::MAX));
    set(&mut problem, "/discretisation/modes/lag", json!(1));
    expect_invalid(
        &problem,
        "discretisation.modes.flap",
        &u64::MAX.to_string(),
        &["at most 10 flap modes exist"],
    );
}

#[test]
fn zero_time_order_and_time_elements_are_rejected() {
    let mut problem = baseline();
    set(&mut problem, "/discretisation/time_order", json!(0));
    expect_invalid(
        &problem,
        "discretisation.time_order",
        "0",
        &["must be at least 1"],
    );

    let mut problem = baseline();
    set(&mut problem, "/discretisation/time_elements", json!(0));
    expect_invalid(
        &problem,
        "discretisation.time_elements",
        "0",
        &["must be at least 1"],
    );

    let mut problem = baseline();
    set(&mut problem, "/discretisation/time_order", json!(9));
    expect_invalid(
        &problem,
        "discretisation.time_order",
        "9",
        &["must be from 1 to 8"],
    );
}

#[test]
fn reference_pitch_out_of_range_is_rejected() {
    let mut problem = baseline();
    set(
        &mut problem,
        "/discretisation/reference_pitch_deg",
        json!(45.0),
    );
    expect_invalid(
        &problem,
        "discretisation.reference_pitch_deg",
        "45",
        &["must lie in [-30, 30]"],
    );
}

// ---------------------------------------------------------------------------------------
// The binary.

/// A file in the temporary directory with a name no other test run uses.
fn temp_file(name: &str, text: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let dir = std::env::temp_dir().join(format!(
        "rotoropt-problem-validation-{}-{nanos}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).expect("create a temporary directory");
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write the temporary problem file");
    path
}

struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

fn rotoropt(args: &[&str]) -> Run {
    let output = Command::new(env!("CARGO_BIN_EXE_rotoropt"))
        .args(args)
        .output()
        .expect("run rotoropt");
    Run {
        code: output.status.code(),
        stdout: String::from_utf8_lossy(&output.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
    }
}

fn assert_clean_failure(run: &Run, code: i32, parts: &[&str]) {
    assert_eq!(run.code, Some(code), "stderr: {}", run.stderr);
    assert!(!run.stderr.contains("panicked"), "panic: {}", run.stderr);
    assert!(run.stderr.starts_with("error: "), "stderr: {}", run.stderr);
    for part in parts {
        assert_contains(&run.stderr, part);
    }
    assert!(run.stdout.is_empty(), "stdout on error: {}", run.stdout);
}

#[test]
fn cli_rejects_an_invalid_file_with_exit_code_2() {
    let mut problem = baseline();
    set(&mut problem, "/blade/elements/2/ei_lag", json!(-0.0268));
    let path = temp_file(
        "negative-ei-lag.json",
        &serde_json::to_string_pretty(&problem).unwrap(),
    );
    let file = path.to_str().expect("a UTF-8 temporary path");
    for args in [vec!["modes", file], vec!["modes", file, "--json"]] {
        let run = rotoropt(&args);
        assert_clean_failure(
            &run,
            2,
            &[
                file,
                "blade.elements[2].ei_lag = -0.0268",
                "must be positive",
            ],
        );
    }
    std::fs::remove_dir_all(path.parent().unwrap()).ok();
}

#[test]
fn cli_rejects_malformed_json_with_line_and_column() {
    let last = nth_offset(BASELINE, "\"nsm_station\": 0.5", 2) + "\"nsm_station\": 0.5".len();
    let text = format!("{},{}", &BASELINE[..last], &BASELINE[last..]);
    let brace = last + 1 + text[last + 1..].find('}').unwrap();
    let (line, column) = line_column(&text, brace);
    let path = temp_file("stray-comma.json", &text);
    let file = path.to_str().expect("a UTF-8 temporary path");
    let run = rotoropt(&["modes", file]);
    assert_clean_failure(
        &run,
        2,
        &[&format!(
            "{file}:{line}:{column}: blade.elements[2]: trailing comma"
        )],
    );
    std::fs::remove_dir_all(path.parent().unwrap()).ok();
}

#[test]
fn cli_rejects_absurd_mode_counts_without_panicking() {
    let mut problem = baseline();
    set(&mut problem, "/discretisation/modes/flap", json!(u64::MAX));
    set(&mut problem, "/discretisation/modes/lag", json!(1));
    let path = temp_file(
        "absurd-modes.json",
        &serde_json::to_string_pretty(&problem).unwrap(),
    );
    let file = path.to_str().expect("a UTF-8 temporary path");
    let run = rotoropt(&["modes", file]);
    assert_clean_failure(&run, 2, &[file, "discretisation.modes.flap"]);
    std::fs::remove_dir_all(path.parent().unwrap()).ok();
}

#[test]
fn cli_reports_a_nonexistent_file() {
    let dir = temp_file("placeholder.json", "{}");
    let missing = dir.parent().unwrap().join("no-such-problem.json");
    let file = missing.to_str().expect("a UTF-8 temporary path");
    let run = rotoropt(&["modes", file]);
    assert!(
        run.code.is_some_and(|code| code != 0),
        "stderr: {}",
        run.stderr
    );
    assert_clean_failure(
        &run,
        run.code.unwrap(),
        &[file, "cannot read the problem file"],
    );
    std::fs::remove_dir_all(dir.parent().unwrap()).ok();

    // And through the library.
    let error = Problem::from_file(&missing).expect_err("no such file");
    assert!(matches!(error, ProblemError::Io { .. }), "{error:?}");
    assert_contains(&error.to_string(), file);
}

// ---------------------------------------------------------------------------------------
// Design variables.

#[test]
fn baseline_names_the_papers_thirty_design_variables() {
    let problem = load(&baseline()).unwrap();
    let variables = problem.design_variables();
    assert_eq!(variables.len(), 30);
    assert_eq!(variables[0].name(), "nsm[0]");
    assert_eq!(variables[29].name(), "gj[4]");
}

#[test]
fn unknown_design_variable_kind_lists_the_kinds() {
    let mut problem = baseline();
    set(&mut problem, "/design_variables/0/kind", json!("chord"));
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(&text, "design_variables[0].kind", &["chord", "ei_lag"]);
}

#[test]
fn design_variable_on_an_element_that_does_not_exist_is_rejected() {
    let mut problem = baseline();
    set(&mut problem, "/design_variables/4/elements", json!([1, 7]));
    expect_invalid(
        &problem,
        "design_variables[4].elements[1]",
        "7",
        &["elements 0 to 4"],
    );
}

#[test]
fn crossed_design_variable_bounds_are_rejected() {
    let mut problem = baseline();
    set(&mut problem, "/design_variables/3/lower", json!(0.02));
    set(&mut problem, "/design_variables/3/upper", json!(0.01));
    expect_invalid(
        &problem,
        "design_variables[3].lower",
        "0.02",
        &["below upper"],
    );
}

#[test]
fn a_baseline_value_outside_its_bounds_is_rejected() {
    let mut problem = baseline();
    set(&mut problem, "/design_variables/4/lower", json!(0.03));
    expect_invalid(
        &problem,
        "blade.elements[0].ei_lag",
        "0.0268",
        &["outside its design-variable bounds [0.03"],
    );
}

#[test]
fn non_physical_design_variable_bounds_are_rejected() {
    let mut problem = baseline();
    set(&mut problem, "/design_variables/5/lower", json!(-0.001));
    expect_invalid(
        &problem,
        "design_variables[5].lower",
        "-0.001",
        &["positive"],
    );
    let mut problem = baseline();
    set(&mut problem, "/design_variables/2/upper", json!(0.5));
    expect_invalid(
        &problem,
        "design_variables[2].upper",
        "0.5",
        &["within the chord"],
    );
}

/// k_m2, the one design-variable kind added through README's checklist, is held to the
/// radius of gyration's range like the property itself.
#[test]
fn a_chordwise_mass_radius_design_variable_beyond_its_range_is_rejected() {
    let mut problem = baseline();
    problem["design_variables"]
        .as_array_mut()
        .unwrap()
        .push(json!({"kind": "k_m2", "lower": 0.0, "upper": 0.6}));
    expect_invalid(&problem, "design_variables[6].upper", "0.6", &["[0, 0.5]"]);
}

#[test]
fn a_design_variable_named_twice_is_rejected() {
    let mut problem = baseline();
    let first = problem["design_variables"][0].clone();
    problem["design_variables"]
        .as_array_mut()
        .unwrap()
        .push(first);
    expect_invalid(&problem, "design_variables", "nsm[0]", &["named once"]);
}

const OPTIMIZATION: &str = include_str!("../problems/lim-chopra-optimization.json");

/// The shipped optimisation problem with two flight conditions in its objective.
fn with_flight_conditions() -> Value {
    let mut problem: Value = serde_json::from_str(OPTIMIZATION).expect("valid JSON");
    set(
        &mut problem,
        "/optimization/flight_conditions",
        json!([
            {"advance_ratio": 0.3, "weight_coefficient_over_solidity": 0.07, "weight": 1.0},
            {"advance_ratio": 0.15, "weight_coefficient_over_solidity": 0.08}
        ]),
    );
    problem
}

#[test]
fn flight_conditions_load_with_the_weight_defaulting_to_one() {
    let p = load(&with_flight_conditions()).expect("the conditions are valid");
    let c = &p.optimization.unwrap().flight_conditions;
    assert_eq!(c.len(), 2);
    assert_eq!(c[1].weight, 1.0);
    assert_eq!(c[1].advance_ratio, 0.15);
}

#[test]
fn flight_conditions_out_of_range_are_rejected() {
    let cases = [
        ("advance_ratio", json!(0.7), "0.7", "must lie in [0, 0.6]"),
        ("advance_ratio", json!(-0.1), "-0.1", "must lie in [0, 0.6]"),
        (
            "weight_coefficient_over_solidity",
            json!(0.0),
            "0",
            "must be positive",
        ),
        ("weight", json!(-1.0), "-1", "must be zero or positive"),
    ];
    for (field, value, shown, allowed) in cases {
        let mut problem = with_flight_conditions();
        set(
            &mut problem,
            &format!("/optimization/flight_conditions/1/{field}"),
            value,
        );
        expect_invalid(
            &problem,
            &format!("optimization.flight_conditions[1].{field}"),
            shown,
            &[allowed],
        );
    }
}

#[test]
fn flight_conditions_with_no_positive_weight_are_rejected() {
    let mut problem = with_flight_conditions();
    set(
        &mut problem,
        "/optimization/flight_conditions/0/weight",
        json!(0.0),
    );
    set(
        &mut problem,
        "/optimization/flight_conditions/1/weight",
        json!(0.0),
    );
    expect_invalid(
        &problem,
        "optimization.flight_conditions",
        "all weights zero",
        &["at least one flight condition a positive weight"],
    );
}

/// A damping constraint's `conditions` index the flight conditions: one past the last,
/// any index but 0 where none are listed, an empty list and an index named twice are
/// each refused at the entry's path, with the value and what is allowed.
#[test]
fn damping_condition_indices_outside_the_conditions_are_rejected() {
    let with = |problem: &mut Value, conditions: Value| {
        set(problem, "/optimization/damping/1/conditions", conditions);
    };
    let mut problem = with_flight_conditions();
    with(&mut problem, json!([0, 2]));
    let message = expect_invalid(
        &problem,
        "optimization.damping[1].conditions[1]",
        "2",
        &["optimization.flight_conditions", "lists 2 (0 to 1)"],
    );
    assert_contains(&message, "an index into");

    let mut problem: Value = serde_json::from_str(OPTIMIZATION).expect("valid JSON");
    with(&mut problem, json!([1]));
    expect_invalid(
        &problem,
        "optimization.damping[1].conditions[0]",
        "1",
        &[
            "lists no optimization.flight_conditions",
            "0 is the only index",
        ],
    );

    let mut problem = with_flight_conditions();
    with(&mut problem, json!([]));
    expect_invalid(
        &problem,
        "optimization.damping[1].conditions",
        "[]",
        &["at least one flight condition"],
    );

    let mut problem = with_flight_conditions();
    with(&mut problem, json!([1, 0, 1]));
    expect_invalid(
        &problem,
        "optimization.damping[1].conditions[2]",
        "1",
        &["each condition once"],
    );

    let mut problem = with_flight_conditions();
    with(&mut problem, json!([-1]));
    let message = load(&problem)
        .expect_err("a negative index is refused")
        .to_string();
    assert_contains(&message, "optimization.damping[1].conditions[0]");

    // Within the conditions: accepted, and kept.
    let mut problem = with_flight_conditions();
    with(&mut problem, json!([1, 0]));
    let p = load(&problem).expect("indices 1 and 0 of two conditions are valid");
    assert_eq!(
        p.optimization.unwrap().damping[1].conditions,
        Some(vec![1, 0])
    );
}

#[test]
fn a_flight_condition_with_an_unknown_or_missing_field_is_rejected() {
    let mut problem = with_flight_conditions();
    set(
        &mut problem,
        "/optimization/flight_conditions/1/mu",
        json!(0.2),
    );
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(
        &text,
        "optimization.flight_conditions[1].mu",
        &["unknown field `mu`", "advance_ratio"],
    );

    let mut problem = with_flight_conditions();
    remove(
        &mut problem,
        "/optimization/flight_conditions/0/advance_ratio",
    );
    let text = serde_json::to_string_pretty(&problem).unwrap();
    expect_json(
        &text,
        "optimization.flight_conditions[0]",
        &["missing field `advance_ratio`"],
    );
}

#[test]
fn damping_constraints_name_a_kept_mode_a_ratio_and_enough_steps() {
    let cases = [
        ("index", json!(4), "4", "keeps 2 modes of this kind"),
        ("index", json!(0), "0", "indices 1 to 2"),
        (
            "min_damping_ratio",
            json!(1.5),
            "1.5",
            "must lie in (-1, 1)",
        ),
        ("floquet_steps", json!(2), "2", "at least 8"),
    ];
    for (field, value, shown, allowed) in cases {
        let mut problem: Value = serde_json::from_str(OPTIMIZATION).expect("valid JSON");
        set(
            &mut problem,
            &format!("/optimization/damping/0/{field}"),
            value,
        );
        expect_invalid(
            &problem,
            &format!("optimization.damping[0].{field}"),
            shown,
            &[allowed],
        );
    }
    let mut problem: Value = serde_json::from_str(OPTIMIZATION).expect("valid JSON");
    set(
        &mut problem,
        "/optimization/damping/0/flight",
        json!("cruise"),
    );
    let error = load(&problem)
        .expect_err("an unknown flight is an error")
        .to_string();
    assert!(error.contains("optimization.damping[0].flight"), "{error}");
    assert!(
        error.contains("hover") && error.contains("forward_flight"),
        "{error}"
    );
}

/// A design variable's kind is a section property that can be one: another property
/// (`mass`, which derivatives can be taken of but no design variable names) is refused
/// as an unknown name is, at its path, with the kinds that are allowed.
#[test]
fn a_design_variable_kind_must_be_a_design_property() {
    for kind in ["mass", "ei_lagg"] {
        let mut problem = baseline();
        set(&mut problem, "/design_variables/0/kind", kind.into());
        let text = serde_json::to_string_pretty(&problem).unwrap();
        expect_json(
            &text,
            "design_variables[0].kind",
            &[
                &format!("unknown variant `{kind}`"),
                "expected one of `nsm`, `nsm_offset`, `cg_offset`, `ei_flap`, `ei_lag`, `gj`",
            ],
        );
    }
}
