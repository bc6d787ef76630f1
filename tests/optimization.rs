//! The rotor design problem handed to the SQP: its gradients against central
//! differences, and a run interrupted and resumed from a checkpoint.

use rotoropt::optimization::{Bound, RotorProblem};
use rotoropt::problem::{
    DampingConstraint, DesignVariableSpec, FlightCondition, ModeKind, Problem, Property,
    StabilityFlight,
};
use rotoropt::sqp::{NlpProblem, Sqp};

mod common;

/// The shipped optimisation problem cut to three design variables at the 70% span
/// element, with non-structural mass present so that the mass and inertia constraints
/// have derivatives.
fn small_problem() -> Problem {
    let mut p = common::shipped_problem_at_element_3(&[
        (Property::Nsm, 0.0, 0.05),
        (Property::CgOffset, -0.011, 0.011),
        (Property::EiLag, 0.01876, 0.03484),
    ]);
    p.optimization.as_mut().unwrap().max_iterations = 3;
    p.validate("small").unwrap();
    p
}

/// The constraints [`NlpProblem::cheap_constraints`] gives, those of the design alone
/// (the frequency bands from a free-vibration analysis, mass and inertia), are what an
/// evaluation gives there, bit for bit, with no trimmed analysis run; the damping
/// constraints, which need one, are not given.
#[test]
fn cheap_constraints_are_the_evaluations_values_without_an_analysis() {
    let p = small_problem();
    let mut rotor = RotorProblem::new(&p).unwrap();
    let names = rotoropt::optimization::constraint_names(&p);
    let variables = p.design_variables();
    // Off the start (more non-structural mass, the c.g. moved, EI lag up), where the
    // frequencies, mass and inertia differ from the baseline's.
    let x: Vec<f64> = rotor
        .start_values()
        .iter()
        .zip(&variables)
        .map(|(x, v)| x + 0.3 * v.scale)
        .collect();
    let before = (rotor.analyses, rotor.newton_iterations);
    let cheap = rotor
        .cheap_constraints(&x)
        .expect("the rotor problem has cheap constraints");
    assert_eq!((rotor.analyses, rotor.newton_iterations), before);
    assert_eq!(rotor.free_vibrations, 1);
    assert!(cheap.equality.is_empty());
    let values = rotor.evaluate(&x).unwrap();
    assert_eq!(cheap.inequality.len(), values.inequality.len());
    let mut given = 0;
    for ((name, cheap), evaluated) in names.iter().zip(&cheap.inequality).zip(&values.inequality) {
        if name.contains("damping") {
            assert_eq!(*cheap, None, "{name} needs a trimmed analysis");
        } else {
            assert_eq!(*cheap, Some(*evaluated), "{name}");
            given += 1;
        }
    }
    // Four frequency bounds (flap 2 has two), mass and inertia.
    assert_eq!(given, 6);
}

/// Objective and every constraint row of `p`'s rotor problem against central
/// differences at 1e-4 of each variable's range: within 1e-6 of each row's largest
/// scaled component (the central-difference truncation error at that step is of order
/// 1e-8 relative, the Newton tolerance 1e-12 keeps round-off below that).
///
/// The objective's residuals (the Gauss–Newton Hessian's) are checked with it: their
/// squares sum to the objective and 2Jᵀr is its gradient, to round-off, and each row of
/// their Jacobian J passes the same test against central differences of the residuals.
fn assert_gradients_match_central_differences(p: &Problem) {
    let mut rotor = RotorProblem::new(p).unwrap();
    let x = rotor.start_values();
    let objective = rotor.evaluate(&x).unwrap().objective;
    let g = rotor.gradients(&x).unwrap();
    let ls = rotor.least_squares(&x).expect("the objective's residuals");
    let sum: f64 = ls.residuals.iter().map(|r| r * r).sum();
    assert!(
        (sum - objective).abs() <= 1e-13 * objective,
        "{sum} against {objective}"
    );
    for (k, gk) in g.objective.iter().enumerate() {
        let from_residuals: f64 = 2.0
            * ls.residuals
                .iter()
                .zip(&ls.jacobian)
                .map(|(r, row)| r * row[k])
                .sum::<f64>();
        assert!((from_residuals - gk).abs() <= 1e-12 * gk.abs().max(1e-300));
    }
    let scales: Vec<f64> = p.design_variables().iter().map(|v| v.scale).collect();
    let mut rows = vec![g.objective.clone()];
    rows.extend(g.inequality.clone());
    rows.extend(ls.jacobian.clone());
    let mut fd = vec![vec![0.0; x.len()]; rows.len()];
    for j in 0..x.len() {
        let h = 1e-4 * scales[j];
        let mut at = |delta: f64| {
            let mut y = x.clone();
            y[j] += delta;
            let v = rotor.evaluate(&y).unwrap();
            rotor.gradients(&y).unwrap();
            let mut all = vec![v.objective];
            all.extend(v.inequality);
            all.extend(rotor.least_squares(&y).unwrap().residuals);
            all
        };
        let (plus, minus) = (at(h), at(-h));
        for (i, row) in fd.iter_mut().enumerate() {
            row[j] = (plus[i] - minus[i]) / (2.0 * h);
        }
    }
    for (i, (a, f)) in rows.iter().zip(&fd).enumerate() {
        let scaled =
            |r: &Vec<f64>| -> Vec<f64> { r.iter().zip(&scales).map(|(x, s)| x * s).collect() };
        let (sa, sf) = (scaled(a), scaled(f));
        let largest = sa.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        assert!(
            largest > 0.0,
            "row {i} is all zero: the check would be empty"
        );
        for (x, y) in sa.iter().zip(&sf) {
            assert!(
                (x - y).abs() <= 1e-6 * largest + 1e-12,
                "row {i}: {sa:?} vs {sf:?}"
            );
        }
    }
}

/// Objective (a sum of squared normalised 4P loads) and every constraint (frequency
/// bands, mass, inertia) against central differences.
#[test]
fn rotor_problem_gradients_match_central_differences() {
    assert_gradients_match_central_differences(&small_problem());
}

/// The gradients at the design evaluated last come from that evaluation's trimmed
/// analyses (the optimiser asks for them where it has just evaluated): the same numbers
/// as from analyses of their own, with no analysis run; at another design they are its
/// own again.
#[test]
fn gradients_reuse_the_evaluated_designs_analyses() {
    let p = small_problem();
    let mut fresh = RotorProblem::new(&p).unwrap();
    let x = fresh.start_values();
    let before = fresh.analyses;
    let alone = fresh.gradients(&x).unwrap();
    let own = fresh.analyses - before;
    // The forward-flight condition and the hover stability case each trim once.
    assert_eq!(own, 2, "the gradients alone run their own analyses");
    let mut reusing = RotorProblem::new(&p).unwrap();
    reusing.evaluate(&x).unwrap();
    let before = reusing.analyses;
    let reused = reusing.gradients(&x).unwrap();
    assert_eq!(
        reusing.analyses, before,
        "no analysis beyond the evaluation's"
    );
    assert_eq!(reused.objective, alone.objective);
    assert_eq!(reused.inequality, alone.inequality);
    // Evaluated elsewhere last: the gradients at x are x's, from analyses of their own.
    let mut y = x.clone();
    y[0] += 0.1 * p.design_variables()[0].scale;
    reusing.evaluate(&y).unwrap();
    let before = reusing.analyses;
    let again = reusing.gradients(&x).unwrap();
    assert_eq!(reusing.analyses - before, own);
    assert_eq!(again.objective, alone.objective);
    assert_eq!(again.inequality, alone.inequality);
}

/// Two flight conditions other than the problem's own, weighted 2:1.
fn two_conditions(mut p: Problem) -> Problem {
    p.optimization.as_mut().unwrap().flight_conditions = vec![
        FlightCondition {
            advance_ratio: 0.35,
            weight_coefficient_over_solidity: 0.08,
            weight: 2.0,
        },
        FlightCondition {
            advance_ratio: 0.2,
            weight_coefficient_over_solidity: 0.06,
            weight: 1.0,
        },
    ];
    p.validate("two conditions").unwrap();
    p
}

/// The objective summed over two flight conditions: its gradient (the weighted sum of
/// the conditions' exact sensitivities) and the constraints' against central
/// differences.
#[test]
fn multi_condition_gradients_match_central_differences() {
    assert_gradients_match_central_differences(&two_conditions(small_problem()));
}

/// The multi-condition objective at a moved design is the weighted mean (2:1) of the
/// single-condition objectives, each normalised in its own condition, and is 1 at the
/// start; the constraints are the first condition's, then the hover damping at the
/// second condition's C_W/σ, as a single-condition problem there has it.
#[test]
fn multi_condition_objective_is_the_weighted_mean_of_the_conditions() {
    let p = two_conditions(small_problem());
    let single = |k: usize| RotorProblem::new(&single_condition(&p, k)).unwrap();
    let mut both = RotorProblem::new(&p).unwrap();
    let x0 = both.start_values();
    assert!((both.evaluate(&x0).unwrap().objective - 1.0).abs() < 1e-9);
    // Stiffer in lag, more mass, c.g. forward: every load changes.
    let x: Vec<f64> = x0
        .iter()
        .zip([0.01, 0.005, 0.005])
        .map(|(a, d)| a + d)
        .collect();
    let v = both.evaluate(&x).unwrap();
    let (a, b) = (
        single(0).evaluate(&x).unwrap(),
        single(1).evaluate(&x).unwrap(),
    );
    assert!((a.objective - 1.0).abs() > 1e-3 && (b.objective - 1.0).abs() > 1e-3);
    let mean = (2.0 * a.objective + b.objective) / 3.0;
    assert!(
        (v.objective - mean).abs() <= 1e-12 * mean,
        "{} vs {mean}",
        v.objective
    );
    // The same constraints to the Newton tolerance (1e-12), not bit for bit: each
    // analysis starts from the nearest design this problem object has evaluated, and
    // `both` had evaluated the start first.
    let names = rotoropt::optimization::constraint_names(&p);
    let first = rotoropt::optimization::constraint_names(&single_condition(&p, 0));
    let second = rotoropt::optimization::constraint_names(&single_condition(&p, 1));
    assert_eq!(names[..first.len()], first[..]);
    let further: Vec<(f64, f64)> = second
        .iter()
        .zip(&b.inequality)
        .filter(|(name, _)| name.ends_with("(hover)"))
        .map(|(name, &h)| {
            let named = name.replace("(hover)", "(hover, C_W/σ 0.06)");
            let k = names.iter().position(|n| *n == named).expect(&named);
            (v.inequality[k], h)
        })
        .collect();
    assert_eq!(further.len(), 2, "the lag and torsion hover damping");
    assert_eq!(names.len(), first.len() + further.len());
    let pairs = v.inequality.iter().zip(&a.inequality);
    for (g, h) in pairs.map(|(g, h)| (*g, *h)).chain(further) {
        assert!(
            (g - h).abs() <= 1e-10,
            "{:?} vs {:?} and {:?}",
            v.inequality,
            a.inequality,
            b.inequality
        );
    }
}

/// `p` with its `k`th flight condition as its own flight, and no others.
fn single_condition(p: &Problem, k: usize) -> Problem {
    let mut q = p.clone();
    let o = q.optimization.as_mut().unwrap();
    let c = o.flight_conditions.remove(k);
    o.flight_conditions.clear();
    q.flight.advance_ratio = c.advance_ratio;
    q.flight.weight_coefficient_over_solidity = c.weight_coefficient_over_solidity;
    q
}

/// The shipped problem's constraint names, as a single-condition run names them.
const SHIPPED_NAMES: [&str; 8] = [
    "lag 2 ≥ 4.15/rev",
    "flap 2 ≥ 3.2/rev",
    "flap 2 ≤ 3.8/rev",
    "torsion 1 ≥ 4.2/rev",
    "lag 1 damping ≥ 0.01 (hover)",
    "torsion 1 damping ≥ 0.015 (hover)",
    "mass ≤ 1.1 × start",
    "inertia ≥ 1 × start",
];

fn condition(advance_ratio: f64, weight_coefficient_over_solidity: f64) -> FlightCondition {
    FlightCondition {
        advance_ratio,
        weight_coefficient_over_solidity,
        weight: 1.0,
    }
}

/// A forward-flight (Floquet) damping constraint on the first torsion mode.
fn floquet_torsion(conditions: Option<Vec<usize>>, floquet_steps: usize) -> DampingConstraint {
    DampingConstraint {
        mode: ModeKind::Torsion,
        index: 1,
        min_damping_ratio: 0.01,
        flight: StabilityFlight::ForwardFlight,
        floquet_steps,
        conditions,
    }
}

/// Where each constraint applies, by its name: the frequency bands, mass and inertia
/// once; hover damping once per distinct C_W/σ (the first condition's keeping their
/// single-condition names); forward-flight damping in the conditions it names, once per
/// distinct flight. The first condition's constraints come first, as a single-condition
/// problem lists them.
#[test]
fn constraints_are_listed_and_named_by_condition() {
    let shipped = small_problem();
    assert_eq!(
        rotoropt::optimization::constraint_names(&shipped),
        SHIPPED_NAMES
    );
    // The problem's own flight listed as the one condition: the same names.
    let mut own = shipped.clone();
    own.optimization.as_mut().unwrap().flight_conditions = vec![condition(0.3, 0.07)];
    own.validate("own").unwrap();
    assert_eq!(
        rotoropt::optimization::constraint_names(&own),
        SHIPPED_NAMES
    );

    let mut p = shipped.clone();
    let o = p.optimization.as_mut().unwrap();
    o.flight_conditions = vec![
        condition(0.3, 0.07),
        condition(0.15, 0.07),
        condition(0.35, 0.08),
        condition(0.3, 0.08),
        condition(0.35, 0.08),
    ];
    o.damping.push(floquet_torsion(Some(vec![4, 0, 2, 3]), 180));
    o.damping.push(floquet_torsion(None, 90));
    p.validate("five conditions").unwrap();
    let mut expected: Vec<String> = SHIPPED_NAMES.map(String::from).to_vec();
    expected.splice(
        6..6,
        vec!["torsion 1 damping ≥ 0.01 (forward flight)".to_string(); 2],
    );
    expected.extend(
        [
            // μ = 0.15 at 0.07: hover as the first condition, and no Floquet named.
            // μ = 0.35 at 0.08 (and its twin, condition 4):
            "lag 1 damping ≥ 0.01 (hover, C_W/σ 0.08)",
            "torsion 1 damping ≥ 0.015 (hover, C_W/σ 0.08)",
            "torsion 1 damping ≥ 0.01 (forward flight, μ 0.35, C_W/σ 0.08)",
            // μ = 0.3 at 0.08: hover as condition 2.
            "torsion 1 damping ≥ 0.01 (forward flight, μ 0.3, C_W/σ 0.08)",
        ]
        .map(String::from),
    );
    assert_eq!(rotoropt::optimization::constraint_names(&p), expected);

    // Hover limited to the conditions named: the second's thrust is the first's.
    let o = p.optimization.as_mut().unwrap();
    o.damping.truncate(2);
    o.damping[0].conditions = Some(vec![0, 1]);
    o.damping[1].conditions = Some(vec![1]);
    let names = rotoropt::optimization::constraint_names(&p);
    assert_eq!(names[..], SHIPPED_NAMES[..], "hover at 0.07 is the first's");
    p.optimization.as_mut().unwrap().damping[1].conditions = Some(vec![3]);
    let names = rotoropt::optimization::constraint_names(&p);
    assert_eq!(names.len(), 8);
    assert!(!names.contains(&SHIPPED_NAMES[5].to_string()));
    assert_eq!(names[7], "torsion 1 damping ≥ 0.015 (hover, C_W/σ 0.08)");
}

/// The constraints of a further condition, hover and forward flight (Floquet) damping,
/// against central differences, with the objective over both conditions. Without the
/// axial modes (up to 66/rev, which a Floquet analysis needs 168 Runge–Kutta steps a
/// revolution to resolve) the highest kept mode is torsion 2 at 13.5/rev, and 48 steps
/// resolve it: the derivatives are checked, not the converged damping.
#[test]
fn further_condition_constraint_gradients_match_central_differences() {
    let mut p = small_problem();
    p.discretisation.modes.axial = 0;
    let o = p.optimization.as_mut().unwrap();
    o.flight_conditions = vec![condition(0.3, 0.07), condition(0.35, 0.08)];
    o.damping.push(floquet_torsion(Some(vec![1]), 48));
    p.validate("a further condition").unwrap();
    let names = rotoropt::optimization::constraint_names(&p);
    assert_eq!(
        names[8..],
        [
            "lag 1 damping ≥ 0.01 (hover, C_W/σ 0.08)",
            "torsion 1 damping ≥ 0.015 (hover, C_W/σ 0.08)",
            "torsion 1 damping ≥ 0.01 (forward flight, μ 0.35, C_W/σ 0.08)",
        ]
    );
    assert_gradients_match_central_differences(&p);
}

/// A run stopped after its first iteration, its state sent through JSON (as
/// `optimize` checkpoints it) and resumed on a fresh problem object, ends with the same
/// iterates, bit for bit, as an uninterrupted run.
#[test]
fn an_interrupted_run_resumes_to_the_same_result() {
    let warm = assert_resumes_to_the_same_result(&small_problem());
    assert!(!warm.contains("stability_in"), "one condition: {warm}");
}

/// The same with two conditions, each with its own hover analysis (the second's warm
/// starts kept apart from the first's).
#[test]
fn an_interrupted_multi_condition_run_resumes_to_the_same_result() {
    let warm = assert_resumes_to_the_same_result(&two_conditions(small_problem()));
    assert!(warm.contains(r#"{"stability":"hover"}"#), "{warm}");
    assert!(
        warm.contains(r#"{"stability_in":{"flight":"hover","condition":1}}"#),
        "{warm}"
    );
}

/// Returns the warm starts' JSON, as checkpointed.
fn assert_resumes_to_the_same_result(p: &Problem) -> String {
    let whole = {
        let mut rotor = RotorProblem::new(p).unwrap();
        let sqp = Sqp::new(rotor.settings());
        let x0 = rotor.start_values();
        let mut state = sqp.start(&mut rotor, &x0).unwrap();
        sqp.run(&mut rotor, &mut state, |_, _| {
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
        state
    };
    let (resumed, warm) = {
        let mut rotor = RotorProblem::new(p).unwrap();
        let sqp = Sqp::new(rotor.settings());
        let x0 = rotor.start_values();
        let mut state = sqp.start(&mut rotor, &x0).unwrap();
        sqp.run(&mut rotor, &mut state, |_, _| {
            std::ops::ControlFlow::Break(())
        })
        .unwrap();
        let text = serde_json::to_string(&state).unwrap();
        let mut state: rotoropt::sqp::SqpState = serde_json::from_str(&text).unwrap();
        // The analyses' warm starts are the rest of the optimiser's state, and go through
        // the checkpoint's JSON with it.
        let warm = serde_json::to_string(&rotor.warm_starts).unwrap();
        let mut fresh = RotorProblem::new(p).unwrap();
        fresh.warm_starts = serde_json::from_str(&warm).unwrap();
        assert_eq!(fresh.warm_starts, rotor.warm_starts);
        sqp.run(&mut fresh, &mut state, |_, _| {
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
        (state, warm)
    };
    assert_eq!(whole.iteration(), resumed.iteration());
    assert_eq!(whole.x(), resumed.x());
    assert_eq!(whole.objective().to_bits(), resumed.objective().to_bits());
    warm
}

/// A scratch directory for one test, emptied first.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rotoropt-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The library driver killed mid-run (a panic in the progress callback, after the
/// checkpoint of iteration 1 is written) and resumed from its checkpoint writes the same
/// optimum.json, byte for byte, as an uninterrupted run, and counts the same analyses.
#[test]
fn the_driver_resumes_a_killed_run_to_the_same_optimum() {
    use rotoropt::optimization::{GradientMethod, RunOptions, run};
    let p = small_problem();
    let options = |dir: &std::path::Path, resume| RunOptions {
        out: dir.to_path_buf(),
        resume,
        force: false,
        gradients: GradientMethod::Direct,
        time_points_in_parallel: false,
    };
    let whole_dir = scratch("whole");
    let whole = run(&p, "small", &options(&whole_dir, false), &mut |_| {}).unwrap();

    let killed_dir = scratch("killed");
    let killed = std::panic::catch_unwind(|| {
        run(&p, "small", &options(&killed_dir, false), &mut |record| {
            assert!(record.iteration < 1, "killed");
        })
    });
    assert!(killed.is_err(), "the run should have been killed");
    assert!(
        !killed_dir.join("optimum.json").exists(),
        "a killed run writes no optimum"
    );
    let resumed = run(&p, "small", &options(&killed_dir, true), &mut |_| {}).unwrap();

    let read = |dir: &std::path::Path| std::fs::read_to_string(dir.join("optimum.json")).unwrap();
    assert_eq!(read(&whole_dir), read(&killed_dir));
    assert_eq!(whole.summary.iterations, resumed.summary.iterations);
    assert_eq!(whole.summary.analyses, resumed.summary.analyses);
    assert_eq!(
        whole.summary.newton_iterations,
        resumed.summary.newton_iterations
    );
    assert_eq!(whole.history, resumed.history);
    for file in [
        "history.csv",
        "summary.json",
        "objective_history.svg",
        "constraint_history.svg",
        "hub_loads_4p.svg",
        "design_nsm.svg",
        "design_cg_offset.svg",
        "design_ei_lag.svg",
    ] {
        assert!(killed_dir.join(file).exists(), "{file} missing");
    }
    let _ = std::fs::remove_dir_all(&whole_dir);
    let _ = std::fs::remove_dir_all(&killed_dir);
}

/// The last iterate read as a design: a variable within round-off of a bound is put at
/// it and listed as an active bound, and the offset of a non-structural mass that has
/// gone to zero is inactive, put back at its start value; a variable clear of its
/// bounds is left where it is.
#[test]
fn the_optimum_is_reported_at_its_bounds_and_without_idle_offsets() {
    let mut p = small_problem();
    p.design_variables.push(DesignVariableSpec {
        kind: Property::NsmOffset,
        elements: Some(vec![3]),
        lower: -0.011,
        upper: 0.011,
        scale: None,
    });
    p.validate("with an offset").unwrap();
    let rotor = RotorProblem::new(&p).unwrap();
    let start = rotor.start_values();
    let names: Vec<String> = rotor.variables().iter().map(|v| v.name()).collect();
    assert_eq!(
        names,
        ["nsm[3]", "cg_offset[3]", "ei_lag[3]", "nsm_offset[3]"]
    );
    // nsm 6.6e-16 above its lower bound 0, EI lag 1e-12 of its range below its upper
    // bound, the c.g. clear of both, the offset moved by round-off.
    let lag_range = 0.03484 - 0.01876;
    let x = [6.6e-16, 0.003, 0.03484 - 1e-12 * lag_range, 4.3e-15];
    let design = rotor.design_at_optimum(&x);
    assert_eq!(design.x, vec![0.0, 0.003, 0.03484, start[3]]);
    let at: Vec<(String, Bound)> = design
        .active_bounds
        .iter()
        .map(|b| (b.variable.clone(), b.bound))
        .collect();
    assert_eq!(
        at,
        [
            ("nsm[3]".to_string(), Bound::Lower),
            ("ei_lag[3]".to_string(), Bound::Upper)
        ]
    );
    assert_eq!(design.inactive.len(), 1);
    assert_eq!(design.inactive[0].variable, "nsm_offset[3]");
    // With mass on the element, the offset is a design variable like the others.
    let with_mass = rotor.design_at_optimum(&[0.01, 0.003, 0.03, 0.002]);
    assert_eq!(with_mass.x, vec![0.01, 0.003, 0.03, 0.002]);
    assert!(with_mass.active_bounds.is_empty() && with_mass.inactive.is_empty());
}
