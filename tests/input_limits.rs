//! What cannot run is refused before anything is allocated, and what converges checks
//! itself before it calls itself an answer: the cases of the issue that found them
//! (absurd sizes and magnitudes, a time mesh too coarse for the loads, weights that cannot
//! be normalised, flights outside the model's validity, exit codes and options), each with
//! the exit code and the message it now gets. The binary is run as a user runs it.

use std::path::PathBuf;
use std::process::{Command, Output};

use rotoropt::analysis::{Analysis, ValidityKind};
use rotoropt::problem::Problem;
use rotoropt::response::{NewtonSettings, ResponseError};
use serde_json::{Value, json};

fn rotoropt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rotoropt"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

fn baseline() -> Value {
    serde_json::from_str(include_str!("../problems/lim-chopra-baseline.json")).unwrap()
}

/// Writes a problem for one case into the test's scratch directory.
fn write(name: &str, problem: &Value) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rotoropt-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.json"));
    std::fs::write(&path, serde_json::to_string_pretty(problem).unwrap()).unwrap();
    path
}

/// The run must exit with `code`, its stderr naming each of `parts`.
fn expect(out: &Output, code: i32, parts: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(code), "{stderr}");
    for part in parts {
        assert!(
            stderr.contains(part),
            "{stderr:?} does not contain {part:?}"
        );
    }
    stderr
}

fn with(edit: impl FnOnce(&mut Value)) -> Value {
    let mut p = baseline();
    edit(&mut p);
    p
}

#[test]
fn sizes_beyond_the_limits_are_refused_naming_the_field_and_the_estimate() {
    let cases: [(&str, Value, &str, &str); 3] = [
        (
            "time-elements-100000",
            with(|p| p["discretisation"]["time_elements"] = json!(100_000)),
            "discretisation.time_elements = 100000",
            "TB of memory",
        ),
        (
            "time-elements-1000",
            with(|p| p["discretisation"]["time_elements"] = json!(1000)),
            "discretisation.time_elements = 1000",
            "GB of memory",
        ),
        (
            "elements-2000",
            with(|p| {
                let mut element = p["blade"]["elements"][0].clone();
                element["length"] = json!(1.0 / 2000.0);
                p["blade"]["elements"] = Value::Array(vec![element; 2000]);
                p.as_object_mut().unwrap().remove("design_variables");
            }),
            "blade.elements = 2000 elements",
            "of work",
        ),
    ];
    for (name, problem, field, estimate) in cases {
        let file = write(name, &problem);
        let file = file.to_str().unwrap();
        let started = std::time::Instant::now();
        let out = rotoropt(&["analyze", file]);
        let stderr = expect(&out, 2, &[file, field, estimate, "--allow-large"]);
        // Stability checks its steps against the modes, which it must not compute for a
        // problem the limits refuse.
        let out = rotoropt(&["stability", file, "--steps", "180"]);
        expect(&out, 2, &[file, field, estimate]);
        // Refused from the estimate, not after trying: well under the time a run takes.
        assert!(started.elapsed().as_secs() < 20, "{name}: {stderr}");
    }
    let base = "problems/lim-chopra-baseline.json";
    let out = rotoropt(&["stability", base, "--steps", "100000000"]);
    expect(&out, 2, &[base, "--steps = 100000000", "--max-minutes"]);
    let out = rotoropt(&["modes", base, "--refine", "64", "--max-minutes", "0.5"]);
    expect(&out, 2, &[base, "--refine = 64", "the limit is 30.0 s"]);
    let out = rotoropt(&["sweep", base, "--vary", "gj", "--over", "1:2:100000000"]);
    expect(&out, 2, &["1:2:100000000", "10000 cases"]);

    let damping = with(|p| {
        p["optimization"] = json!({
            "damping": [{"mode": "lag", "index": 1, "min_damping_ratio": 0.01,
                         "flight": "forward_flight", "floquet_steps": 1_000_000_000usize}]
        });
    });
    let file = write("floquet-steps", &damping);
    let out = rotoropt(&[
        "optimize",
        file.to_str().unwrap(),
        "--out",
        "/nonexistent/x",
    ]);
    expect(
        &out,
        2,
        &[
            "optimization.damping[0].floquet_steps = 1000000000",
            "of work",
        ],
    );
}

#[test]
fn the_limits_are_the_users_to_raise() {
    let file = write(
        "time-elements-40",
        &with(|p| p["discretisation"]["time_elements"] = json!(40)),
    );
    let file = file.to_str().unwrap();
    let out = rotoropt(&["--max-minutes", "0.01", "analyze", file]);
    expect(
        &out,
        2,
        &["discretisation.time_elements = 40", "the limit is 0.6 s"],
    );
    // The limit is a global option: before or after the command.
    let out = rotoropt(&["analyze", file, "--max-minutes", "0.01"]);
    expect(&out, 2, &["the limit is 0.6 s"]);
    let out = rotoropt(&["analyze", file, "--max-minutes", "0.01", "--allow-large"]);
    expect(&out, 0, &[]);
    let out = rotoropt(&["modes", file, "--max-memory-gb", "-1"]);
    expect(&out, 2, &["--max-memory-gb -1", "positive"]);
}

#[test]
fn absurd_magnitudes_are_input_errors_in_short_form() {
    for (pointer, value, shown) in [
        ("/blade/elements/0/mass", json!(1e308), "1e308"),
        ("/blade/elements/1/ea", json!(1e308), "1e308"),
        ("/blade/elements/2/k_a", json!(1e308), "1e308"),
        ("/blade/elements/2/k_m1", json!(1e308), "1e308"),
        ("/blade/elements/2/k_m2", json!(1e308), "1e308"),
        ("/blade/elements/3/ei_lag", json!(1e-300), "1e-300"),
        ("/rotor/lock_number", json!(1e308), "1e308"),
        ("/airfoil/lift_slope", json!(1e-320), "1e-320"),
    ] {
        let problem = with(|p| *p.pointer_mut(pointer).unwrap() = value);
        let file = write("magnitude", &problem);
        let out = rotoropt(&["analyze", file.to_str().unwrap()]);
        let field = pointer[1..].replace('/', ".");
        let field = regex_free_path(&field);
        let stderr = expect(&out, 2, &[&format!("{field} = {shown}: must lie in [")]);
        assert!(stderr.len() < 400, "a short message: {stderr}");
    }
}

/// `blade.elements.0.mass` as the error names it: `blade.elements[0].mass`.
fn regex_free_path(dotted: &str) -> String {
    let mut out = String::new();
    for part in dotted.split('.') {
        if part.chars().all(|c| c.is_ascii_digit()) {
            out += &format!("[{part}]");
        } else {
            if !out.is_empty() {
                out.push('.');
            }
            out += part;
        }
    }
    out
}

/// The meaningful extremes the project itself uses stay legal.
#[test]
fn the_meaningful_extremes_are_admitted() {
    let mut p = Problem::from_file("problems/lim-chopra-baseline.json".as_ref()).unwrap();
    p.design_variables.clear();
    p.optimization = None;
    for e in &mut p.blade.elements {
        e.ei_flap *= 1000.0;
        e.ei_lag *= 1000.0;
        e.gj *= 1000.0;
        e.ea = 200.0 * 25_000.0;
        e.k_m1 = 1e-4;
    }
    p.rotor.chord = 0.001;
    p.rotor.solidity = p.rotor.blades as f64 * 0.001 / std::f64::consts::PI;
    p.flight.weight_coefficient_over_solidity = 1e-4;
    p.validate("extremes").unwrap();
}

#[test]
fn a_utf8_byte_order_mark_is_accepted_and_bad_bytes_are_placed() {
    let text = include_str!("../problems/lim-chopra-baseline.json");
    let dir = std::env::temp_dir().join(format!("rotoropt-bom-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bom = dir.join("bom.json");
    std::fs::write(&bom, format!("\u{feff}{text}")).unwrap();
    Problem::from_file(&bom).expect("a byte-order mark is not an error");

    let latin1 = dir.join("latin1.json");
    let mut bytes = text.as_bytes().to_vec();
    let at = text.find("\"description\"").unwrap() + 20;
    bytes[at] = 0xe9;
    std::fs::write(&latin1, bytes).unwrap();
    let message = Problem::from_file(&latin1).unwrap_err().to_string();
    assert!(message.contains("not UTF-8 text (byte 0xe9)"), "{message}");
    assert!(message.contains("latin1.json:"), "{message}");
}

#[test]
fn a_time_mesh_too_coarse_for_the_loads_is_an_input_error() {
    for (elements, order) in [(1, 1), (1, 2), (2, 1), (2, 4), (5, 2)] {
        let problem = with(|p| {
            p["discretisation"]["time_elements"] = json!(elements);
            p["discretisation"]["time_order"] = json!(order);
        });
        let file = write("coarse", &problem);
        let out = rotoropt(&["analyze", file.to_str().unwrap()]);
        expect(
            &out,
            2,
            &[
                &format!("discretisation.time_elements = {elements}"),
                "at least 11 nodes",
            ],
        );
    }
    // The convergence study's coarsest rows stay legal.
    for (elements, order) in [(3, 4), (6, 2)] {
        let problem = with(|p| {
            p["discretisation"]["time_elements"] = json!(elements);
            p["discretisation"]["time_order"] = json!(order);
        });
        let text = serde_json::to_string(&problem).unwrap();
        Problem::from_json(&text, "coarse").unwrap();
    }
}

/// A converged solution whose force summation does not balance the trim is not called
/// trimmed. Built past the validation (which refuses the mesh) to show the check itself
/// catches what the issue found: one linear time element trims to C_T/σ 0.05 against
/// C_W/σ 0.07.
#[test]
fn a_solution_whose_loads_do_not_balance_the_trim_is_refused() {
    let mut p = Problem::from_file("problems/lim-chopra-baseline.json".as_ref()).unwrap();
    for (elements, order) in [(1, 1), (2, 1), (1, 2)] {
        p.discretisation.time_elements = elements;
        p.discretisation.time_order = order;
        match Analysis::run(&p, &NewtonSettings::default()) {
            Err(ResponseError::Unbalanced {
                imbalance,
                tolerance,
                ..
            }) => {
                assert!(
                    imbalance.abs() > tolerance,
                    "{elements} × {order}: {imbalance}"
                )
            }
            Err(other) => panic!("{elements} × {order}: {other}"),
            Ok(_) => panic!("{elements} × {order} was called trimmed"),
        }
    }
    // The check's margin on meshes that resolve the loads: the imbalance is far below the
    // tolerance (1.4e-5 of the weight at 3 × 4, 1.6e-5 at 6 × 2, 5e-6 at the baseline's 6 × 4).
    for (elements, order) in [(3, 4), (6, 2), (6, 4)] {
        p.discretisation.time_elements = elements;
        p.discretisation.time_order = order;
        Analysis::run(&p, &NewtonSettings::default())
            .unwrap_or_else(|e| panic!("{elements} × {order}: {e}"));
    }
}

#[test]
fn weights_that_cannot_be_normalised_are_refused() {
    let shipped: Value =
        serde_json::from_str(include_str!("../problems/lim-chopra-optimization.json")).unwrap();
    let mut p = shipped.clone();
    p["optimization"]["objective"] = json!({"fx": 1e308, "fy": 1e308});
    let file = write("weights", &p);
    let out = rotoropt(&[
        "optimize",
        file.to_str().unwrap(),
        "--out",
        "/nonexistent/x",
    ]);
    expect(
        &out,
        2,
        &["optimization.objective.fx = 1e308", "normalised"],
    );

    let mut p = shipped;
    p["optimization"]["flight_conditions"] = json!([
        {"advance_ratio": 0.3, "weight_coefficient_over_solidity": 0.07, "weight": 1e308},
        {"advance_ratio": 0.2, "weight_coefficient_over_solidity": 0.07, "weight": 1e308}
    ]);
    let file = write("condition-weights", &p);
    let out = rotoropt(&[
        "optimize",
        file.to_str().unwrap(),
        "--out",
        "/nonexistent/x",
    ]);
    expect(
        &out,
        2,
        &[
            "optimization.flight_conditions[0].weight = 1e308",
            "normalised",
        ],
    );
}

#[test]
fn a_flight_outside_the_models_validity_says_so() {
    let problem = with(|p| p["flight"]["advance_ratio"] = json!(0.6));
    let file = write("mu-0.6", &problem);
    let out = rotoropt(&["analyze", file.to_str().unwrap(), "--json"]);
    let stderr = expect(&out, 0, &["warning: ", "no stall", "advance ratio 0.6"]);
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    let kinds: Vec<&str> = report["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["kind"].as_str().unwrap())
        .collect();
    assert!(
        kinds.contains(&"stall") && kinds.contains(&"advance_ratio"),
        "{stderr}"
    );

    // The baseline lies within: no warning.
    let p = Problem::from_file("problems/lim-chopra-baseline.json".as_ref()).unwrap();
    let analysis = Analysis::run(&p, &NewtonSettings::default()).unwrap();
    assert!(analysis.report().warnings.is_empty());
    // At μ = 0.45 the linear airfoil is already beyond its range over much of the disc.
    let mut q = p.clone();
    q.flight.advance_ratio = 0.45;
    let analysis = Analysis::run(&q, &NewtonSettings::default()).unwrap();
    let warnings = analysis.report().warnings;
    assert!(
        warnings.iter().any(|w| w.kind == ValidityKind::Stall),
        "{warnings:?}"
    );
}

#[test]
fn input_errors_of_the_options_exit_2_and_negative_values_are_values() {
    let base = "problems/lim-chopra-baseline.json";
    let out = rotoropt(&["analyze", base, "--max-iterations", "0"]);
    expect(&out, 2, &["--max-iterations 0"]);
    let bare = with(|p| {
        p.as_object_mut().unwrap().remove("design_variables");
    });
    let file = write("no-design-variables", &bare);
    let file = file.to_str().unwrap();
    let out = rotoropt(&["sensitivity", file]);
    expect(&out, 2, &[file, "design_variables = absent"]);
    let out = rotoropt(&["sensitivity", base, "--azimuth", "-90", "--json"]);
    let stderr = expect(&out, 0, &[]);
    let report: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|_| panic!("{stderr}"));
    assert!(
        report["outputs"].get("tip_flap_-90deg").is_some(),
        "{:?}",
        report["outputs"]
            .as_object()
            .unwrap()
            .keys()
            .collect::<Vec<_>>()
    );
}

#[test]
fn every_help_says_what_the_exit_codes_mean() {
    for command in [
        &[][..],
        &["modes"],
        &["analyze"],
        &["sensitivity"],
        &["optimize"],
        &["compare"],
        &["convergence"],
        &["stability"],
        &["sweep"],
        &["reproduce"],
    ] {
        let mut args = command.to_vec();
        args.push("--help");
        let out = rotoropt(&args);
        let help = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{command:?}");
        for part in [
            "Exit status:",
            "0  success",
            "1  the run failed",
            "2  bad input",
        ] {
            assert!(help.contains(part), "{command:?} --help lacks {part:?}");
        }
    }
    let help = rotoropt(&["optimize", "--help"]);
    assert!(String::from_utf8_lossy(&help.stdout).contains("its iteration limit included"));
    let help = rotoropt(&["reproduce", "--help"]);
    assert!(String::from_utf8_lossy(&help.stdout).contains("about 2 minutes"));
}
