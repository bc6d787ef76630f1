//! The command line as a user meets it: machine output, plots, failures.

use std::process::Command;

fn rotoropt(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rotoropt"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

/// The shipped baseline problem, to edit.
/// [`rotoropt`], asserting that the command succeeded (with its stderr if not).
fn rotoropt_ok(args: &[&str]) -> std::process::Output {
    let run = rotoropt(args);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    run
}

fn baseline_json() -> serde_json::Value {
    serde_json::from_str(include_str!("../problems/lim-chopra-baseline.json")).unwrap()
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rotoropt-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn analyze_json_has_the_documented_fields() {
    let out = rotoropt(&["analyze", "problems/lim-chopra-baseline.json", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    assert_eq!(v["converged"], true);
    assert!(v["iterations"].as_u64().unwrap() >= 1);
    for key in [
        "theta_75_deg",
        "theta_1c_deg",
        "theta_1s_deg",
        "alpha_s_deg",
        "phi_s_deg",
        "inflow",
    ] {
        assert!(v["trim"][key].is_f64(), "trim.{key}");
    }
    for key in ["fx", "fy", "fz", "mx", "my", "mz"] {
        assert!(
            v["hub_loads_4p"][key].as_f64().unwrap() > 0.0,
            "hub_loads_4p.{key}"
        );
    }
    for n in 0..=6 {
        assert!(v["root_load_harmonics"][format!("{n}p")]["fz"].is_f64());
    }
    assert!(
        v.get("stability").is_none(),
        "stability only when asked for"
    );
    let b = &v["hub_load_breakdown"];
    assert_eq!(b["harmonic"], 4);
    let modes = v["modes"].as_array().unwrap().len();
    for key in ["fx", "fy", "fz", "mx", "my", "mz"] {
        for part in [
            "total",
            "aerodynamic",
            "inertial",
            "remainder",
            "static_part",
        ] {
            for trig in ["cos", "sin"] {
                assert!(
                    b[key][part][trig].is_f64(),
                    "hub_load_breakdown.{key}.{part}.{trig}"
                );
            }
        }
        let total = &b[key]["total"];
        let amplitude = total["cos"]
            .as_f64()
            .unwrap()
            .hypot(total["sin"].as_f64().unwrap());
        assert_eq!(amplitude, v["hub_loads_4p"][key].as_f64().unwrap(), "{key}");
        assert_eq!(b[key]["modes"].as_array().unwrap().len(), modes, "{key}");
    }
    assert!(
        b["fz"]["modes"]
            .as_array()
            .unwrap()
            .iter()
            .any(|m| m["mode"] == "lag 2" && m["load"]["cos"].is_f64()),
        "a mode named as `modes` names it"
    );
}

/// `analyze --threads 2` and `sensitivity --threads 2` print what one thread prints,
/// byte for byte (the time a run took is in the text summaries only), and `--threads 0`
/// is refused as a usage error.
#[test]
fn threads_print_the_same_json() {
    let problem = "problems/lim-chopra-baseline.json";
    let one = rotoropt(&["analyze", problem, "--json"]);
    let two = rotoropt(&["analyze", problem, "--json", "--threads", "2"]);
    assert!(
        two.status.success(),
        "{}",
        String::from_utf8_lossy(&two.stderr)
    );
    assert_eq!(one.stdout, two.stdout);
    let none = rotoropt(&["analyze", problem, "--json", "--threads", "0"]);
    assert_eq!(none.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&none.stderr).contains("--threads 0"));
    let optimisation = "problems/lim-chopra-optimization.json";
    let exact = ["sensitivity", optimisation, "--method", "direct", "--json"];
    let one = rotoropt(&exact);
    let two = rotoropt(&[&exact[..], &["--threads", "2"]].concat());
    assert!(
        two.status.success(),
        "{}",
        String::from_utf8_lossy(&two.stderr)
    );
    assert_eq!(one.stdout, two.stdout);
}

#[test]
fn an_optimisation_on_two_threads_writes_the_same_files() {
    // Three SQP iterations of the shipped problem: every file the same to the byte but
    // the wall times in summary.json and checkpoint.json.
    let dir = scratch("optimize-threads");
    let mut problem: serde_json::Value =
        serde_json::from_str(include_str!("../problems/lim-chopra-optimization.json")).unwrap();
    problem["optimization"]["max_iterations"] = 3.into();
    let file = dir.join("three-iterations.json");
    std::fs::write(&file, problem.to_string()).unwrap();
    let run = |threads: &str| {
        let out = dir.join(format!("threads-{threads}"));
        let o = rotoropt(&[
            "optimize",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            threads,
        ]);
        // Not converged in three iterations: exit 1, with every file written.
        assert_eq!(
            o.status.code(),
            Some(1),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        out
    };
    let (one, two) = (run("1"), run("2"));
    let timeless = |path: std::path::PathBuf| {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        for key in ["seconds", "wall_time_seconds"] {
            v.as_object_mut().unwrap().remove(key);
        }
        v
    };
    for entry in std::fs::read_dir(&one).unwrap() {
        let name = entry.unwrap().file_name();
        let name = name.to_str().unwrap();
        if name == "summary.json" || name == "checkpoint.json" {
            assert_eq!(timeless(one.join(name)), timeless(two.join(name)), "{name}");
        } else if !name.starts_with('.') {
            assert_eq!(
                std::fs::read(one.join(name)).unwrap(),
                std::fs::read(two.join(name)).unwrap(),
                "{name}"
            );
        }
    }
    let refused = rotoropt(&[
        "optimize",
        file.to_str().unwrap(),
        "--out",
        dir.join("starts").to_str().unwrap(),
        "--starts",
        "2",
        "--threads",
        "2",
    ]);
    assert_eq!(refused.status.code(), Some(2));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn analyze_json_with_stability_has_the_stability_report() {
    let out = rotoropt(&[
        "analyze",
        "problems/lim-chopra-baseline.json",
        "--json",
        "--stability",
        "--steps",
        "180",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    let s = &v["stability"];
    assert_eq!(s["method"], "Floquet");
    assert_eq!(s["stable"], true);
    let lag = s["modes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["kind"] == "lag" && m["index"] == 1)
        .expect("the first lag mode is reported");
    let zeta = lag["damping_ratio"].as_f64().unwrap();
    assert!(zeta > 0.0 && zeta < 0.05, "lag damping ratio {zeta}");
}

#[test]
fn analyze_writes_plots_a_person_can_open() {
    let dir = scratch("plots");
    let out = rotoropt(&[
        "analyze",
        "problems/lim-chopra-baseline.json",
        "--plots",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for file in [
        "tip_flap.svg",
        "tip_lag.svg",
        "tip_torsion.svg",
        "root_load_harmonics.svg",
        "hub_load_breakdown_fz.svg",
        "hub_load_breakdown_mx.svg",
        "hub_load_breakdown_my.svg",
    ] {
        let svg = std::fs::read_to_string(dir.join(file)).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("</svg>"), "{file}");
        assert!(
            svg.contains("<polyline") || svg.contains("<rect"),
            "{file} has no data"
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_run_that_does_not_converge_says_so_and_exits_non_zero() {
    // Two Newton iterations cannot trim the baseline from the rigid-blade guess.
    let out = rotoropt(&[
        "analyze",
        "problems/lim-chopra-baseline.json",
        "--json",
        "--max-iterations",
        "2",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("did not converge") || stderr.contains("singular"),
        "{stderr}"
    );
    assert!(
        stderr.contains("response residual"),
        "the residual history is printed: {stderr}"
    );
    assert!(!stderr.contains("panicked"));
    assert!(
        out.stdout.is_empty(),
        "no answer is printed as if it were one"
    );
}

#[test]
fn a_run_stalled_by_a_resonance_of_the_time_mesh_names_it_and_what_clears_it() {
    // tests/data/mesh-resonance.json: torsion 2 0.64% from a frequency that the 6 × 4
    // time mesh gives harmonic 9 (12.455/rev), where Newton stalls at a residual of 2e-6.
    let file = "tests/data/mesh-resonance.json";
    let out = rotoropt(&["analyze", file, "--json"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("did not converge"), "{stderr}");
    assert!(
        stderr.contains("likely cause: torsion 2 at 12.536/rev is 0.64% from 12.455/rev")
            && stderr.contains("harmonic 9")
            && stderr.contains("discretisation.time_elements (with 5, 8 or 9 none is)"),
        "{stderr}"
    );
    assert!(out.stdout.is_empty());
    // What the message offers works: the same design on 8 time elements converges.
    let dir = scratch("mesh-resonance");
    let mut problem: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
    problem["discretisation"]["time_elements"] = 8.into();
    let changed = dir.join("eight-elements.json");
    std::fs::write(&changed, problem.to_string()).unwrap();
    let out = rotoropt(&["analyze", changed.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn modes_json_lists_the_kept_modes() {
    let out = rotoropt(&["modes", "problems/lim-chopra-baseline.json", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let modes = v["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 8);
    assert_eq!(modes[0]["index"], 1);
    assert_eq!(modes[0]["kind"], "lag");
    let f = modes[0]["frequency_per_rev"].as_f64().unwrap();
    assert!((f - 0.70).abs() < 0.01);
}

#[test]
fn the_fan_diagram_is_written() {
    let dir = scratch("fan");
    let file = dir.join("fan.svg");
    let out = rotoropt(&[
        "modes",
        "problems/lim-chopra-baseline.json",
        "--fan",
        file.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let svg = std::fs::read_to_string(&file).unwrap();
    assert!(svg.contains("1/rev") || svg.contains("<polyline"));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn compare_puts_designs_side_by_side() {
    let out = rotoropt(&[
        "compare",
        "problems/lim-chopra-baseline.json",
        "problems/lim-chopra-optimization.json",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["designs"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    // The two files describe the same blade: the same hub loads.
    assert_eq!(rows[0]["hub_loads_4p"], rows[1]["hub_loads_4p"]);
    assert!(rows[0]["frequencies"]["lag 1"].as_f64().unwrap() > 0.6);
    // The table holds the designs' own numbers: the same blade, so no change but zero.
    let table = v["table"].as_array().unwrap();
    let row = |quantity: &str| {
        table
            .iter()
            .find(|r| r["quantity"] == quantity)
            .unwrap_or_else(|| panic!("no row {quantity}"))
    };
    assert_eq!(row("fz 4P")["values"][1], rows[1]["hub_loads_4p"]["fz"]);
    assert_eq!(
        row("lag 1 frequency")["values"][0],
        rows[0]["frequencies"]["lag 1"]
    );
    for r in table {
        assert!(r["changes"][0].is_null(), "{r}");
        if let Some(change) = r["changes"][1].as_f64() {
            assert_eq!(change, 0.0, "{r}");
        }
    }
    let one = rotoropt(&["compare", "problems/lim-chopra-baseline.json"]);
    assert_eq!(one.status.code(), Some(2), "one file is a usage error");
}

/// With a problem of several flight conditions first, each design's row gives its hub
/// loads and its objective in each condition: 1 in each for the problem's own start
/// design, the row's objective their weighted mean, the first condition (the problem's
/// own flight) the file's own loads; the constraints are named by condition, and the
/// objective in each condition is drawn.
#[test]
fn compare_gives_each_design_in_each_flight_condition() {
    let dir = scratch("compare-conditions");
    let mut v: serde_json::Value =
        serde_json::from_str(include_str!("../problems/lim-chopra-optimization.json")).unwrap();
    v["optimization"]["flight_conditions"] = serde_json::json!([
        {"advance_ratio": 0.3, "weight_coefficient_over_solidity": 0.07, "weight": 3.0},
        {"advance_ratio": 0.15, "weight_coefficient_over_solidity": 0.08, "weight": 1.0}
    ]);
    let start = dir.join("start.json");
    std::fs::write(&start, serde_json::to_string(&v).unwrap()).unwrap();
    v["blade"]["elements"][2]["ei_lag"] = 0.03.into();
    let moved = dir.join("moved.json");
    std::fs::write(&moved, serde_json::to_string(&v).unwrap()).unwrap();
    let plots = dir.join("plots");
    let out = rotoropt(&[
        "compare",
        start.to_str().unwrap(),
        moved.to_str().unwrap(),
        "--json",
        "--plots",
        plots.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["designs"].as_array().unwrap();
    let number = |v: &serde_json::Value| v.as_f64().unwrap();
    // The table has each condition's objective at each design.
    let at = v["table"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["quantity"] == "objective at μ 0.15, C_W/σ 0.08")
        .expect("a row for the second condition's objective");
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(at["values"][k], row["conditions"][1]["objective"]);
    }
    for (k, row) in rows.iter().enumerate() {
        let conditions = row["conditions"].as_array().unwrap();
        assert_eq!(conditions.len(), 2);
        assert_eq!(number(&conditions[1]["advance_ratio"]), 0.15);
        let objectives: Vec<f64> = conditions.iter().map(|c| number(&c["objective"])).collect();
        let mean = (3.0 * objectives[0] + objectives[1]) / 4.0;
        assert!((number(&row["objective"]) - mean).abs() <= 1e-12 * mean);
        for (name, own) in row["hub_loads_4p"].as_object().unwrap() {
            let there = number(&conditions[0]["hub_loads_4p"][name]);
            assert!(
                (there - number(own)).abs() <= 1e-6 * number(own),
                "{name}: {there} in condition 0, {own} in the file's own flight"
            );
        }
        for objective in objectives {
            if k == 0 {
                assert!((objective - 1.0).abs() < 1e-9, "the start: {objective}");
            } else {
                assert!(
                    (objective - 1.0).abs() > 1e-4,
                    "the moved design: {objective}"
                );
            }
        }
        assert!(
            row["constraints"]["torsion 1 damping ≥ 0.015 (hover, C_W/σ 0.08)"].is_f64(),
            "{}",
            row["constraints"]
        );
    }
    assert!(plots.join("objective_by_condition.svg").is_file());
    std::fs::remove_dir_all(dir).unwrap();
}

/// The text of `compare` is a table a person reads: every column aligned whatever the
/// length of the row's name (the constraints' names are the longest), each quantity in
/// its usual notation (a mass 1.0000, not 1.00000e0), a constraint's change a difference
/// and a load's a percentage, the same rows and numbers as `--json`'s table.
#[test]
fn compare_prints_an_aligned_table_with_each_change_as_it_is_read() {
    let dir = scratch("compare-table");
    let mut v: serde_json::Value =
        serde_json::from_str(include_str!("../problems/lim-chopra-optimization.json")).unwrap();
    let start = dir.join("start.json");
    std::fs::write(&start, serde_json::to_string(&v).unwrap()).unwrap();
    v["blade"]["elements"][2]["ei_lag"] = 0.03.into();
    v["blade"]["elements"][1]["cg_offset"] = 0.005.into();
    let moved = dir.join("moved.json");
    std::fs::write(&moved, serde_json::to_string(&v).unwrap()).unwrap();
    let files = [start.to_str().unwrap(), moved.to_str().unwrap()];
    let text = rotoropt(&["compare", files[0], files[1]]);
    assert!(
        text.status.success(),
        "{}",
        String::from_utf8_lossy(&text.stderr)
    );
    let json = rotoropt(&["compare", files[0], files[1], "--json"]);
    assert!(json.status.success());
    let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let table = v["table"].as_array().unwrap();
    let text = String::from_utf8(text.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], format!("[0] {}", files[0]));
    assert_eq!(lines[1], format!("[1] {}", files[1]));
    let header = lines[3];
    assert!(header.starts_with("quantity"), "{header}");
    // Where each right-aligned column ends, in characters, from the header.
    let end_of = |line: &str, cell: &str| {
        let at = line
            .rfind(cell)
            .unwrap_or_else(|| panic!("no {cell} in {line}"));
        line[..at].chars().count() + cell.chars().count()
    };
    let ends = [
        end_of(header, "[0]"),
        end_of(header, "[1]"),
        end_of(header, "change"),
    ];
    let body = &lines[4..];
    assert_eq!(body.len(), table.len(), "{text}");
    let name_width = header.find("unit").unwrap();
    // Half a unit in the last place a cell prints (5.488e-4: 5e-8), so that the printed
    // number is the value rounded.
    let half_unit = |cell: &str| {
        let (mantissa, exponent) = cell
            .split_once('e')
            .map_or((cell, 0), |(m, e)| (m, e.parse::<i32>().unwrap()));
        let decimals = mantissa.split('.').nth(1).map_or(0, str::len) as i32;
        0.5000001 * 10f64.powi(exponent - decimals)
    };
    for (line, row) in body.iter().zip(table) {
        let quantity = row["quantity"].as_str().unwrap();
        assert!(line.starts_with(quantity), "{line} against {quantity}");
        // The unit column starts at the same place on every line.
        let unit = row["unit"].as_str().unwrap();
        let at_unit: String = line
            .chars()
            .skip(name_width)
            .take(unit.chars().count())
            .collect();
        assert_eq!(at_unit, unit, "{line}");
        // From the right: the change (if any), then the two values, each ending under
        // its header.
        let chars: Vec<char> = line.chars().collect();
        let mut tokens = Vec::new();
        let mut end = chars.len();
        while tokens.len() < 3 && end > 0 {
            let start = chars[..end]
                .iter()
                .rposition(|c| *c == ' ')
                .map_or(0, |p| p + 1);
            tokens.push((chars[start..end].iter().collect::<String>(), end));
            end = chars[..start]
                .iter()
                .rposition(|c| *c != ' ')
                .map_or(0, |p| p + 1);
        }
        let has_change = !row["changes"][1].is_null();
        let (values, change) = if has_change {
            (&tokens[1..3], Some(&tokens[0]))
        } else {
            (&tokens[0..2], None)
        };
        assert_eq!(values[1].1, ends[0], "{line}: [0] out of line");
        assert_eq!(values[0].1, ends[1], "{line}: [1] out of line");
        for (k, (cell, _)) in [&values[1], &values[0]].into_iter().enumerate() {
            let value = row["values"][k].as_f64().unwrap();
            assert!(!cell.contains("e0"), "{line}");
            let printed: f64 = cell.parse().unwrap();
            assert!(
                (printed - value).abs() <= half_unit(cell),
                "{line}: {cell} against {value}"
            );
        }
        if let Some((cell, end)) = change {
            assert_eq!(*end, ends[2], "{line}: the change out of line");
            let change = row["changes"][1].as_f64().unwrap();
            match row["change"].as_str().unwrap() {
                "percent" => {
                    let p: f64 = cell.trim_end_matches('%').parse().unwrap();
                    assert!(cell.ends_with('%') && (p - change).abs() <= 0.051, "{line}");
                }
                "difference" => {
                    assert!(!cell.contains('%'), "{line}");
                    let d: f64 = cell.parse().unwrap();
                    let diff =
                        row["values"][1].as_f64().unwrap() - row["values"][0].as_f64().unwrap();
                    assert!(
                        (d - diff).abs() <= half_unit(cell),
                        "{line}: {d} against {diff}"
                    );
                }
                other => panic!("{line}: change {other}"),
            }
        }
    }
    let row = |quantity: &str| {
        let at = table
            .iter()
            .position(|r| r["quantity"] == quantity)
            .unwrap_or_else(|| panic!("no row {quantity}"));
        (body[at], &table[at])
    };
    let (line, _) = row("mass");
    assert!(line.contains(" 1.0000 "), "{line}");
    let (line, g) = row("g: torsion 1 damping ≥ 0.015 (hover)");
    assert_eq!(g["change"], "difference", "{line}");
    assert_eq!(row("fz 4P").1["change"], "percent");
    assert_eq!(row("ei_lag[2]").1["change"], "percent");
    assert_eq!(row("cg_offset[1]").1["change"], "difference");
    // Properties no design changes are left out.
    assert!(table.iter().all(|r| r["quantity"] != "gj[0]"));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn stability_json_lists_every_mode_with_its_damping() {
    let dir = scratch("stability");
    let mut v = baseline_json();
    v["flight"]["advance_ratio"] = 0.0.into();
    let file = dir.join("hover.json");
    std::fs::write(&file, serde_json::to_string(&v).unwrap()).unwrap();
    let out = rotoropt(&["stability", file.to_str().unwrap(), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["method"], "hover eigenanalysis");
    assert_eq!(r["stable"], true);
    let modes = r["modes"].as_array().unwrap();
    assert!(modes.len() >= 6);
    for m in modes {
        assert!(m["damping_ratio"].is_f64() && m["real_part"].as_f64().unwrap() < 0.0);
        assert!(m["kind"].is_string() && m["frequency_per_rev"].as_f64().unwrap() > 0.0);
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// `sensitivity --check` with only stiffnesses as variables: the axial frequencies'
/// gradients are exactly zero and the differences' are round-off, which the check
/// bounds instead of dividing by zero (it failed with relative disagreements of 1e16);
/// with a tolerance no difference can meet, it still fails, exit 1.
#[test]
fn sensitivity_check_bounds_a_zero_gradient_by_round_off() {
    let dir = scratch("zero-gradient");
    let mut v = baseline_json();
    v["design_variables"] = serde_json::json!([
        {"kind": "ei_flap", "elements": [2], "lower": 0.008, "upper": 0.014},
        {"kind": "gj", "elements": [2], "lower": 0.004, "upper": 0.008}
    ]);
    let file = dir.join("stiffnesses.json");
    std::fs::write(&file, serde_json::to_string(&v).unwrap()).unwrap();
    let out = rotoropt(&["sensitivity", file.to_str().unwrap(), "--check"]);
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{report}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let axial = report
        .lines()
        .find(|l| l.trim_start().starts_with("frequency_axial_1"))
        .unwrap();
    assert!(
        axial.ends_with("within the differences' round-off"),
        "{axial}"
    );
    assert!(report.contains("within round-off:"), "{report}");
    let out = rotoropt(&[
        "sensitivity",
        file.to_str().unwrap(),
        "--check",
        "--check-tolerance",
        "1e-15",
    ]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// `sensitivity --stability` adds each mode's real part and damping ratio, and `--check`
/// compares them with central differences (hover, two variables: quick).
#[test]
fn sensitivity_with_stability_has_damping_outputs_that_check() {
    let dir = scratch("damping");
    let mut v = baseline_json();
    v["flight"]["advance_ratio"] = 0.0.into();
    v["design_variables"] = serde_json::json!([
        {"kind": "cg_offset", "elements": [4], "lower": -0.011, "upper": 0.011},
        {"kind": "ei_lag", "elements": [2], "lower": 0.01876, "upper": 0.03484}
    ]);
    let file = dir.join("hover.json");
    std::fs::write(&file, serde_json::to_string(&v).unwrap()).unwrap();
    let out = rotoropt(&[
        "sensitivity",
        file.to_str().unwrap(),
        "--stability",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for name in [
        "damping_ratio_lag_1",
        "real_part_lag_1",
        "damping_ratio_torsion_1",
    ] {
        let g = &r["outputs"][name];
        assert!(g["value"].is_f64(), "{name}");
        assert_eq!(g["gradient"].as_array().unwrap().len(), 2, "{name}");
    }
    let out = rotoropt(&[
        "sensitivity",
        file.to_str().unwrap(),
        "--stability",
        "--check",
    ]);
    let report = String::from_utf8_lossy(&out.stdout);
    // The axial modes' damping (ζ ~ 1e-4 at 22 and 67 /rev) is below what the
    // differences resolve; nobody constrains it.
    for line in report
        .lines()
        .filter(|l| l.contains("damping_ratio_") && !l.contains("axial"))
    {
        assert!(line.ends_with("ok"), "{line}");
    }
    assert!(report.contains("damping_ratio_lag_1"), "{report}");
    std::fs::remove_dir_all(dir).unwrap();
}

/// `optimize` refuses a finite-difference step outside (0, 1), resuming a directory
/// with no checkpoint, and resuming a run with other gradients than it was started
/// with: each a clear message and exit code 2, before any optimisation runs.
#[test]
fn optimize_rejects_bad_gradient_options_and_a_missing_checkpoint() {
    let file = "problems/lim-chopra-optimization.json";
    let dir = scratch("optimize-options");
    let out = dir.to_str().unwrap();
    let run = rotoropt(&[
        "optimize",
        file,
        "--out",
        out,
        "--gradients",
        "fd",
        "--step",
        "2",
    ]);
    assert_eq!(run.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("--step 2") && stderr.contains("(0, 1)"),
        "{stderr}"
    );

    let run = rotoropt(&["optimize", file, "--out", out, "--resume"]);
    assert_eq!(run.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("checkpoint.json") && stderr.contains("cannot read the checkpoint"),
        "{stderr}"
    );

    // A checkpoint of an exact-gradient run (the shipped one) resumed with --gradients fd.
    std::fs::copy(
        "results/lim-chopra-optimization/checkpoint.json",
        dir.join("checkpoint.json"),
    )
    .unwrap();
    let run = rotoropt(&[
        "optimize",
        file,
        "--out",
        out,
        "--resume",
        "--gradients",
        "fd",
    ]);
    assert_eq!(run.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("resume it with the same --gradients"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sensitivity_gives_the_tip_response_at_the_azimuths_asked_for() {
    let out = rotoropt(&[
        "sensitivity",
        "problems/lim-chopra-baseline.json",
        "--json",
        "--azimuth",
        "0",
        "--azimuth",
        "135",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    for name in ["tip_flap_0deg", "tip_lag_135deg", "tip_torsion_135deg"] {
        assert_eq!(
            v["outputs"][name]["gradient"].as_array().unwrap().len(),
            30,
            "{name}"
        );
    }
    let bad = rotoropt(&[
        "sensitivity",
        "problems/lim-chopra-baseline.json",
        "--azimuth",
        "NaN",
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--azimuth NaN"));
}

/// A cheap version of the baseline for the sweep tests: one mode of each bending and
/// torsion kind and four time elements make each case a fraction of a second.
fn small_baseline(dir: &std::path::Path) -> std::path::PathBuf {
    let mut v = baseline_json();
    v.as_object_mut().unwrap().remove("$schema");
    v["discretisation"]["modes"] =
        serde_json::json!({"flap": 1, "lag": 1, "torsion": 1, "axial": 0});
    v["discretisation"]["time_elements"] = 4.into();
    let file = dir.join("small.json");
    std::fs::write(&file, serde_json::to_string(&v).unwrap()).unwrap();
    file
}

/// With the Peters–He inflow a sweep runs with each case's stability: every blade with
/// the inflow states ([`rotoropt::stability::COUPLED_METHOD`]), its damping outputs and
/// Floquet real part there, the loads the plain analysis's at the same advance ratio.
#[test]
fn a_sweep_with_inflow_states_has_loads_and_the_coupled_stability() {
    let dir = scratch("sweep-peters-he");
    let mut v = baseline_json();
    v.as_object_mut().unwrap().remove("$schema");
    v["flight"]["inflow"] = "peters_he".into();
    let file = dir.join("peters-he.json");
    std::fs::write(&file, serde_json::to_string(&v).unwrap()).unwrap();
    let out = dir.join("out");
    let run = rotoropt_ok(&[
        "sweep",
        file.to_str().unwrap(),
        "--vary",
        "advance_ratio",
        "--over",
        "0.25,0.3",
        "--floquet-steps",
        "360",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let s: serde_json::Value = serde_json::from_slice(&run.stdout).expect("stdout is JSON");
    let cases = s["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for c in cases {
        assert_eq!(c["status"], "ok", "{c}");
        assert!(c["outputs"]["fz_4p"].as_f64().unwrap() > 0.0);
        assert!(c["outputs"]["damping_ratio_torsion_1"].as_f64().unwrap() > 0.0);
        assert!(c["max_real_part"].as_f64().unwrap() < 0.0);
        assert_eq!(
            c["stability"]["method"],
            rotoropt::stability::COUPLED_METHOD,
            "{c}"
        );
    }
    let analyze = rotoropt(&["analyze", file.to_str().unwrap(), "--json"]);
    let a: serde_json::Value = serde_json::from_slice(&analyze.stdout).unwrap();
    assert_eq!(cases[1]["outputs"]["fz_4p"], a["hub_loads_4p"]["fz"]);
}

#[test]
fn sweep_writes_every_case_in_order_with_its_status() {
    let dir = scratch("sweep");
    let file = small_baseline(&dir);
    let out = dir.join("out");
    let run = rotoropt_ok(&[
        "sweep",
        file.to_str().unwrap(),
        "--vary",
        "ei_lag",
        "--over",
        "1.1,1,0.9",
        "--floquet-steps",
        "60",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).expect("stdout is JSON");
    let cases = v["cases"].as_array().unwrap();
    // In the order given, not the order the threads finish in.
    let values: Vec<f64> = cases.iter().map(|c| c["value"].as_f64().unwrap()).collect();
    assert_eq!(values, vec![1.1, 1.0, 0.9]);
    for c in cases {
        assert!(["ok", "unstable", "not_trimmed"].contains(&c["status"].as_str().unwrap()));
        assert!(c["outputs"]["fz_4p"].as_f64().unwrap() > 0.0);
        assert!(c["max_real_part"].is_f64());
    }
    // The unchanged case is the plain analysis of the file.
    let analyze = rotoropt(&["analyze", file.to_str().unwrap(), "--json"]);
    let a: serde_json::Value = serde_json::from_slice(&analyze.stdout).unwrap();
    assert_eq!(cases[1]["outputs"]["fz_4p"], a["hub_loads_4p"]["fz"]);
    // A softer lag stiffness lowers the lag frequency.
    let lag = |c: &serde_json::Value| c["outputs"]["frequency_lag_1"].as_f64().unwrap();
    assert!(lag(&cases[0]) > lag(&cases[1]) && lag(&cases[1]) > lag(&cases[2]));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 4, "{csv}");
    assert!(lines[0].starts_with("series,case,value,abscissa,status"));
    for file in ["fz_4p.svg", "root_my_3p.svg", "sweep.json"] {
        assert!(out.join(file).exists(), "{file}");
    }
    // A case that cannot trim is kept and marked, not dropped.
    let failed = rotoropt(&[
        "sweep",
        file.to_str().unwrap(),
        "--vary",
        "gj",
        "--over",
        "1",
        "--max-iterations",
        "1",
        "--json",
    ]);
    assert!(
        failed.status.success(),
        "{}",
        String::from_utf8_lossy(&failed.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&failed.stdout).unwrap();
    assert_eq!(v["cases"][0]["status"], "not_trimmed");
    assert!(
        v["cases"][0]["error"]
            .as_str()
            .unwrap()
            .contains("converge")
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn sweep_rejects_bad_values_with_what_is_allowed() {
    for (args, expected) in [
        (
            vec!["--vary", "nsm_element", "--over", "0,7"],
            "value 7: must be an element number from 0 (root) to 4 (tip)",
        ),
        (
            vec!["--vary", "ei_flap", "--over", "0.9:1.1"],
            "--over 0.9:1.1: expected start:stop:count",
        ),
        (
            vec!["--vary", "cg_offset", "--over=-0.05,0"],
            "blade.elements[0].cg_offset = -0.05: must lie within the chord",
        ),
        (
            vec!["--vary", "gj", "--over", "1", "--nsm-offset", "0.005"],
            "go with --vary nsm_element only",
        ),
    ] {
        let mut all = vec!["sweep", "problems/lim-chopra-baseline.json"];
        all.extend(&args);
        let out = rotoropt(&all);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"));
    }
}

/// `optimize --starts` and `--mass-caps` refuse what cannot be run, exit 2, before any
/// analysis, naming the option, the value and what is allowed.
#[test]
fn optimize_studies_reject_bad_starts_and_caps() {
    let dir = scratch("optimize-studies");
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    let file = "problems/lim-chopra-optimization.json";
    let cases: [(&[&str], &str); 9] = [
        (&["--starts", "0"], "at least 1"),
        (&["--starts", "2.5"], "whole number of starts"),
        (&["--mass-caps", "1.0,-1"], "positive finite"),
        (&["--mass-caps", "1.0,abc"], "`abc` is not a number"),
        (&["--mass-caps", "1.0,inf"], "positive finite"),
        (&["--mass-caps", "1.1,1.10"], "1.1 is given twice"),
        (&["--mass-caps", "5000"], "optimization.max_mass_ratio"),
        (
            &["--starts", "2", "--mass-caps", "1.0"],
            "cannot be used with",
        ),
        (
            &["--starts", "2", "--resume", "--force"],
            "cannot be used with",
        ),
    ];
    for (flags, says) in cases {
        let mut args = vec!["optimize", file, "--out", out];
        args.extend_from_slice(flags);
        let run = rotoropt(&args);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{flags:?}: {stderr}");
        assert!(stderr.contains(says), "{flags:?}: {stderr}");
    }
    assert!(
        !dir.join("out").join("start-0").exists() && !dir.join("out").join("mass-cap-1").exists(),
        "a refused study starts no run"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
