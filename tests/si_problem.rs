//! SI problem files (issue 19, item 1): the shipped SI twin of the baseline analyses to
//! the baseline's numbers, `convert` round-trips a file both ways, `hub_loads_4p_si` is
//! the non-dimensional loads in newtons and newton metres, and a bad SI file is refused
//! naming the file, the SI field and its value with its unit.

use std::path::Path;
use std::process::Command;

use rotoropt::analysis::{Analysis, AnalysisReport};
use rotoropt::problem::{Problem, ProblemError, Reference};
use rotoropt::response::NewtonSettings;
use serde_json::{Value, json};

mod common;

const TWIN: &str = include_str!("../problems/lim-chopra-baseline-si.json");
const TWIN_FILE: &str = "problems/lim-chopra-baseline-si.json";

/// The size the twin is written for.
const REFERENCE: Reference = Reference {
    radius_m: 4.9,
    rotor_speed_rad_s: 44.0,
    mass_per_length_kg_m: 6.0,
};

fn rotoropt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rotoropt"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rotoropt-si-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn twin() -> Value {
    serde_json::from_str(TWIN).unwrap()
}

/// Whether `a` and `b` agree to `tolerance` of the larger.
fn close(a: f64, b: f64, tolerance: f64) -> bool {
    (a - b).abs() <= tolerance * a.abs().max(b.abs())
}

/// Every number of `a` agrees with `b`'s at the same place to `tolerance` (relative),
/// and the two have the same fields and other values, but for `description` and
/// `$schema`.
fn assert_same_numbers(a: &Value, b: &Value, tolerance: f64, at: &str) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(close(x, y, tolerance), "{at}: {x} against {y}");
        }
        (Value::Object(x), Value::Object(y)) => {
            let keys = |m: &serde_json::Map<String, Value>| {
                m.keys()
                    .filter(|k| *k != "description" && *k != "$schema")
                    .cloned()
                    .collect::<Vec<_>>()
            };
            assert_eq!(keys(x), keys(y), "{at}: fields");
            for k in keys(x) {
                assert_same_numbers(&x[&k], &y[&k], tolerance, &format!("{at}.{k}"));
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}: length");
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                assert_same_numbers(p, q, tolerance, &format!("{at}[{i}]"));
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

fn report(problem: &Problem) -> AnalysisReport {
    Analysis::run(problem, &NewtonSettings::default())
        .expect("the analysis converges")
        .report()
}

#[test]
fn si_twin_analyses_to_the_baseline_numbers() {
    let loaded = Problem::load_json(TWIN, TWIN_FILE).expect("the shipped twin is valid");
    assert_eq!(loaded.reference, Some(REFERENCE));
    let baseline = common::baseline();
    // The converted problem is the baseline's to round-off, field by field.
    assert_same_numbers(
        &serde_json::to_value(&loaded.problem).unwrap(),
        &serde_json::to_value(&baseline).unwrap(),
        1e-14,
        "problem",
    );
    let (twin, base) = (report(&loaded.problem), report(&baseline));
    let t = |r: &AnalysisReport| {
        let t = r.trim;
        [
            t.theta_75_deg,
            t.theta_1c_deg,
            t.theta_1s_deg,
            t.alpha_s_deg,
            t.phi_s_deg,
            t.inflow,
        ]
    };
    let mut compared = Vec::new();
    compared.extend(t(&twin).into_iter().zip(t(&base)));
    compared.extend(
        twin.hub_loads_4p
            .to_array()
            .into_iter()
            .zip(base.hub_loads_4p.to_array()),
    );
    compared.extend(
        twin.hub_loads_mean
            .to_array()
            .into_iter()
            .zip(base.hub_loads_mean.to_array()),
    );
    compared.push((
        twin.thrust_coefficient_over_solidity,
        base.thrust_coefficient_over_solidity,
    ));
    compared.extend(
        twin.modes
            .iter()
            .zip(&base.modes)
            .map(|(a, b)| (a.frequency_per_rev, b.frequency_per_rev)),
    );
    for (k, (a, b)) in compared.into_iter().enumerate() {
        assert!(close(a, b, 1e-9), "quantity {k}: twin {a}, baseline {b}");
    }
}

#[test]
fn hub_loads_4p_si_are_the_loads_times_their_units() {
    let out = rotoropt(&["analyze", TWIN_FILE, "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    // m0Ω²R² and m0Ω²R³, written out.
    let force = 6.0 * 44.0 * 44.0 * 4.9 * 4.9;
    let moment = force * 4.9;
    for (key, unit) in [
        ("fx", force),
        ("fy", force),
        ("fz", force),
        ("mx", moment),
        ("my", moment),
        ("mz", moment),
    ] {
        let nd = v["hub_loads_4p"][key].as_f64().unwrap();
        let si = v["hub_loads_4p_si"][key].as_f64().unwrap();
        assert!(
            close(si, nd * unit, 1e-14),
            "{key}: {si} against {nd} × {unit}"
        );
    }
    let text = rotoropt(&["analyze", TWIN_FILE]);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("4P SI") && text.contains("in SI, N and N m"),
        "{text}"
    );
    let nd = rotoropt(&["analyze", "problems/lim-chopra-baseline.json", "--json"]);
    let nd: Value = serde_json::from_slice(&nd.stdout).unwrap();
    assert!(
        nd.get("hub_loads_4p_si").is_none(),
        "no reference, no SI loads"
    );
}

#[test]
fn convert_round_trips_both_ways() {
    // Non-dimensional to SI and back, for both shipped problems (the optimisation's has
    // design variables of every dimensional kind and an optimization section).
    for (name, text) in [
        (
            "lim-chopra-baseline.json",
            include_str!("../problems/lim-chopra-baseline.json"),
        ),
        (
            "lim-chopra-optimization.json",
            include_str!("../problems/lim-chopra-optimization.json"),
        ),
    ] {
        let problem = Problem::from_json(text, name).unwrap();
        let si = problem.to_si(&REFERENCE).to_json();
        let back = Problem::load_json(&si, name).unwrap();
        assert_eq!(back.reference, Some(REFERENCE));
        assert_same_numbers(
            &serde_json::to_value(&back.problem).unwrap(),
            &serde_json::to_value(&problem).unwrap(),
            1e-14,
            name,
        );
        assert_eq!(
            back.problem.schema, problem.schema,
            "{name}: $schema swapped back"
        );
    }
    // SI to non-dimensional and back, from the twin.
    let loaded = Problem::load_json(TWIN, TWIN_FILE).unwrap();
    let again = loaded.problem.to_si(&loaded.reference.unwrap());
    assert_same_numbers(
        &serde_json::to_value(&again).unwrap(),
        &twin(),
        1e-14,
        "twin",
    );
    assert_eq!(again.schema.as_deref(), Some("problem-si.schema.json"));
}

#[test]
fn convert_command_round_trips_a_file() {
    let dir = scratch("convert");
    let (si, nd) = (dir.join("si.json"), dir.join("nd.json"));
    let (si_s, nd_s) = (si.to_str().unwrap(), nd.to_str().unwrap());
    let out = rotoropt(&[
        "convert",
        "problems/lim-chopra-baseline.json",
        "--to",
        "si",
        "--radius-m",
        "4.9",
        "--rotor-speed-rad-s",
        "44",
        "--m0-kg-m",
        "6",
        "--out",
        si_s,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = rotoropt(&["convert", si_s, "--to", "nondimensional", "--out", nd_s]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let read =
        |p: &Path| -> Value { serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap() };
    assert_same_numbers(
        &read(&nd),
        &serde_json::from_str(include_str!("../problems/lim-chopra-baseline.json")).unwrap(),
        1e-14,
        "baseline",
    );
    // The SI file written is the shipped twin, but for the twin's rounding to 15 digits.
    assert_same_numbers(&read(&si), &twin(), 1e-14, "twin");
    // To stdout, SI to SI takes the file's own reference.
    let out = rotoropt(&["convert", TWIN_FILE, "--to", "si"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let same: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_same_numbers(&same, &twin(), 1e-14, "twin to si");
    // A non-dimensional file has no reference to write SI in.
    let out = rotoropt(&[
        "convert",
        "problems/lim-chopra-baseline.json",
        "--to",
        "si",
        "--radius-m",
        "4.9",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.starts_with("error: problems/lim-chopra-baseline.json: ")
            && stderr.contains("missing --rotor-speed-rad-s, --m0-kg-m"),
        "{stderr}"
    );
    let out = rotoropt(&["convert", TWIN_FILE, "--to", "si", "--m0-kg-m", "-6"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--m0-kg-m -6: must be a positive number")
    );
    // A reference the SI file could not hold is refused as the file would be.
    let out = rotoropt(&["convert", TWIN_FILE, "--to", "si", "--radius-m", "1e5"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.starts_with(&format!(
            "error: {TWIN_FILE} as SI: rotor.radius_m = 100000: must lie in"
        )),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn alternative_fields_give_the_same_problem() {
    let expected = Problem::from_json(TWIN, TWIN_FILE).unwrap();
    let same = |v: Value, what: &str| {
        let p = Problem::from_json(&v.to_string(), TWIN_FILE).unwrap();
        assert_same_numbers(
            &serde_json::to_value(&p).unwrap(),
            &serde_json::to_value(&expected).unwrap(),
            1e-13,
            what,
        );
    };
    let mut v = twin();
    let rotor = v["rotor"].as_object_mut().unwrap();
    rotor.remove("rotor_speed_rad_s");
    rotor.insert(
        "rotor_speed_rpm".into(),
        json!(44.0 * 30.0 / std::f64::consts::PI),
    );
    same(v, "rpm");
    // m0 absent: the blade's mean mass per length, 6 kg/m.
    let mut v = twin();
    v["rotor"]
        .as_object_mut()
        .unwrap()
        .remove("reference_mass_per_length_kg_m");
    same(v, "m0 from the mean");
    // The advance ratio and weight coefficient in place of the speed and weight.
    let mut v = twin();
    let flight = v["flight"].as_object_mut().unwrap();
    flight.remove("flight_speed_m_s");
    flight.remove("gross_weight_n");
    flight.insert("advance_ratio".into(), json!(0.3));
    flight.insert("weight_coefficient".into(), json!(0.07 * 0.07));
    same(v, "advance ratio and C_W");
    // A non-dimensional file may say what it is.
    let mut nd: Value =
        serde_json::from_str(include_str!("../problems/lim-chopra-baseline.json")).unwrap();
    nd["units"] = json!("nondimensional");
    let p = Problem::from_json(&nd.to_string(), "nd.json").unwrap();
    assert_eq!(p.blade, common::baseline().blade);
}

/// The message of the error reading `v` as a problem file named `bad-si.json`.
fn refusal(v: &Value) -> (ProblemError, String) {
    let text = serde_json::to_string_pretty(v).unwrap();
    let error = Problem::from_json(&text, "bad-si.json").expect_err("refused");
    let message = error.to_string();
    assert!(message.starts_with("bad-si.json"), "{message}");
    (error, message)
}

fn assert_invalid(v: &Value, path: &str, value: &str, parts: &[&str]) {
    let (error, message) = refusal(v);
    match &error {
        ProblemError::Invalid {
            path: p, value: x, ..
        } => {
            assert_eq!(p, path, "{message}");
            assert_eq!(x, value, "{message}");
        }
        other => panic!("expected an invalid value at {path}, got {other:?}"),
    }
    assert!(
        message.starts_with(&format!("bad-si.json: {path} = {value}: ")),
        "{message}"
    );
    for part in parts {
        assert!(message.contains(part), "{message:?} lacks {part:?}");
    }
}

#[test]
fn bad_si_files_are_refused_naming_the_si_field_and_value() {
    // A negative stiffness, in N m².
    let mut v = twin();
    v["blade"]["elements"][2]["ei_lag_n_m2"] = json!(-179463.3);
    assert_invalid(
        &v,
        "blade.elements[2].ei_lag_n_m2",
        "-179463.3 N m^2",
        &["ei_lag in units of m0Ω²R⁴ = -0.0268: must be positive"],
    );
    // A stiffness beyond its range, refused on its non-dimensional value.
    let mut v = twin();
    v["blade"]["elements"][0]["gj_n_m2"] = json!(1e12);
    assert_invalid(
        &v,
        "blade.elements[0].gj_n_m2",
        "1e12 N m^2",
        &[
            "gj in units of m0Ω²R⁴ = 149334: ",
            "must lie in [1e-6, 1000]",
        ],
    );
    // Both rotor speeds.
    let mut v = twin();
    v["rotor"]["rotor_speed_rpm"] = json!(420);
    assert_invalid(
        &v,
        "rotor.rotor_speed_rpm",
        "420",
        &[
            "give the rotor speed once",
            "rotor.rotor_speed_rad_s",
            "not both",
        ],
    );
    // Neither.
    let mut v = twin();
    v["rotor"]
        .as_object_mut()
        .unwrap()
        .remove("rotor_speed_rad_s");
    assert_invalid(
        &v,
        "rotor.rotor_speed_rad_s",
        "absent",
        &["rotor_speed_rpm"],
    );
    // A density whose Lock number is beyond the range.
    let mut v = twin();
    v["rotor"]["air_density_kg_m3"] = json!(100);
    assert_invalid(
        &v,
        "rotor.air_density_kg_m3",
        "100 kg/m^3",
        &[
            "the Lock number γ = 3ρacR/m0 = 414.863: ",
            "must lie in [0.001, 30]",
        ],
    );
    // A flight speed beyond the advance ratios the model covers.
    let mut v = twin();
    v["flight"]["flight_speed_m_s"] = json!(150);
    assert_invalid(
        &v,
        "flight.flight_speed_m_s",
        "150 m/s",
        &[
            "the advance ratio μ = V/(ΩR) = 0.695733: ",
            "must lie in [0, 0.6]",
        ],
    );
    // A design variable's bound in SI.
    let mut v = twin();
    v["design_variables"][0]["upper"] = json!(400);
    assert_invalid(
        &v,
        "design_variables[0].upper",
        "400 kg",
        &["upper in units of m0R", "must lie in [0, 10]"],
    );
    // A reference beyond its range.
    let mut v = twin();
    v["rotor"]["radius_m"] = json!(1e308);
    assert_invalid(
        &v,
        "rotor.radius_m",
        "1e308",
        &["must lie in [0.001, 1000]"],
    );
    let mut v = twin();
    v["rotor"]
        .as_object_mut()
        .unwrap()
        .remove("reference_mass_per_length_kg_m");
    v["blade"]["elements"][0]["mass_per_length_kg_m"] = json!(1e8);
    // Σ m l / Σ l, summed as the loader sums it.
    let l = 0.98;
    let mean = (1e8 * l + 6.0 * l + 6.0 * l + 6.0 * l + 6.0 * l) / (l + l + l + l + l);
    assert_invalid(
        &v,
        "blade.elements[*].mass_per_length_kg_m",
        &format!("mean {mean:e} kg/m"),
        &["the reference m0 when rotor.reference_mass_per_length_kg_m is absent"],
    );
    // Element lengths that do not reach the tip.
    let mut v = twin();
    v["blade"]["elements"][4]["length_m"] = json!(0.9);
    assert_invalid(
        &v,
        "blade.elements[*].length_m",
        "4.82 m",
        &["must add up to rotor.radius_m = 4.9 m"],
    );
    // A units value that is neither.
    let mut v = twin();
    v["units"] = json!("imperial");
    assert_invalid(
        &v,
        "units",
        "\"imperial\"",
        &["\"si\"", "\"nondimensional\""],
    );
}

#[test]
fn misspelt_si_files_are_refused_naming_the_field() {
    // An SI file without its "units": its SI fields are unknown to a non-dimensional
    // file (the first one met: `Value` writes its keys in order), and the message says
    // what is missing.
    let mut v = twin();
    v.as_object_mut().unwrap().remove("units");
    let (error, message) = refusal(&v);
    assert!(matches!(error, ProblemError::Json { .. }), "{message}");
    assert!(
        message.contains("blade.elements[0].ac_offset_m: unknown field `ac_offset_m`")
            && message.contains("the field is SI: an SI problem file says \"units\": \"si\""),
        "{message}"
    );
    // A required SI field left out.
    let mut v = twin();
    v["rotor"].as_object_mut().unwrap().remove("chord_m");
    let (_, message) = refusal(&v);
    assert!(
        message.contains("rotor: missing field `chord_m`"),
        "{message}"
    );
    // A non-dimensional name in an SI file: the message lists the SI names.
    let mut v = twin();
    let element = v["blade"]["elements"][1].as_object_mut().unwrap();
    let ei = element.remove("ei_lag_n_m2").unwrap();
    element.insert("ei_lag".into(), ei);
    let (_, message) = refusal(&v);
    assert!(
        message.contains("blade.elements[1].ei_lag: unknown field `ei_lag`")
            && message.contains("`ei_lag_n_m2`"),
        "{message}"
    );
}

/// The SI schema shipped beside the problem files is the one the program generates.
#[test]
fn shipped_si_schema_is_current() {
    let generated =
        serde_json::to_string_pretty(&schemars::schema_for!(rotoropt::problem::SiProblem)).unwrap();
    let shipped = include_str!("../problems/problem-si.schema.json");
    assert!(
        generated.trim() == shipped.trim(),
        "run `rotoropt schema --si > problems/problem-si.schema.json`"
    );
}
