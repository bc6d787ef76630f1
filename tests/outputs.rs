//! The typed outputs against the committed results: every output name a report holds
//! reads as an `Output` and prints back as itself, and a report read with typed keys
//! writes the same bytes again (the keys in the same order), so that typing the outputs
//! changes no file.

use std::collections::BTreeMap;

use rotoropt::output::Output;
use rotoropt::sensitivity::Sensitivities;

fn committed(path: &str) -> String {
    let path = format!("{}/{path}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Every key of `outputs` reads as an output that prints as the key, and the outputs
/// order as the keys do (serde_json keeps them in the names' order).
fn assert_keys_round_trip(outputs: &serde_json::Map<String, serde_json::Value>, what: &str) {
    assert!(outputs.len() > 50, "{what}: only {} outputs", outputs.len());
    let names: Vec<&String> = outputs.keys().collect();
    let typed: Vec<Output> = names
        .iter()
        .map(|n| n.parse().unwrap_or_else(|e| panic!("{what}: {e}")))
        .collect();
    for (name, output) in names.iter().zip(&typed) {
        assert_eq!(&output.to_string(), *name, "{what}");
    }
    let mut sorted = typed.clone();
    sorted.sort();
    assert_eq!(sorted, typed, "{what}: typed order differs from the file's");
}

#[test]
fn the_committed_sensitivities_write_back_byte_for_byte() {
    let text = committed("results/baseline/sensitivity.json");
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_keys_round_trip(value["outputs"].as_object().unwrap(), "sensitivity.json");
    let report: Sensitivities = serde_json::from_str(&text).unwrap();
    // Each kind of output is there.
    for name in [
        "theta_75_deg",
        "inflow",
        "tip_flap_0deg",
        "frequency_lag_2",
        "fz_mean",
        "fz_4p",
        "fz_4p_cos",
        "mx_4p_sin",
        "root_my_3p",
    ] {
        let output: Output = name.parse().unwrap();
        assert!(report.outputs.contains_key(&output), "{name}");
    }
    let written = serde_json::to_string_pretty(&report).unwrap();
    assert_eq!(written.trim_end(), text.trim_end());
}

#[test]
fn the_committed_sweep_outputs_write_back_byte_for_byte() {
    let text = committed("results/baseline/weight_sweep/sweep.json");
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    let cases = value["cases"].as_array().unwrap();
    assert!(!cases.is_empty());
    for (k, case) in cases.iter().enumerate() {
        let outputs = case["outputs"].as_object().unwrap();
        let what = format!("weight_sweep case {k}");
        assert_keys_round_trip(outputs, &what);
        assert!(
            outputs.keys().any(|n| n.starts_with("damping_ratio_")),
            "{what}"
        );
        let typed: BTreeMap<Output, f64> = serde_json::from_value(case["outputs"].clone()).unwrap();
        assert_eq!(
            serde_json::to_string_pretty(&typed).unwrap(),
            serde_json::to_string_pretty(&case["outputs"]).unwrap(),
            "{what}"
        );
    }
}

#[test]
fn a_misspelt_output_key_is_refused_naming_it() {
    let e = serde_json::from_str::<BTreeMap<Output, f64>>(r#"{"fz_4p": 1.0, "fz_4q": 2.0}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("\"fz_4q\" is not an output"), "{e}");
}
