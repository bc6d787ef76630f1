//! The rotor design problem handed to the SQP: its gradients against central
//! differences, and a run interrupted and resumed from a checkpoint.

use rotoropt::optimization::RotorProblem;
use rotoropt::problem::{DesignKind, DesignVariableSpec, Problem};
use rotoropt::sqp::{NlpProblem, Sqp};

/// The shipped optimisation problem cut to three design variables at the 70% span
/// element, with non-structural mass present so that the mass and inertia constraints
/// have derivatives.
fn small_problem() -> Problem {
    let mut p = Problem::from_json(
        include_str!("../problems/lim-chopra-optimization.json"),
        "problems/lim-chopra-optimization.json",
    )
    .unwrap();
    p.blade.elements[3].nsm = 0.01;
    let spec = |kind, lower, upper| DesignVariableSpec {
        kind,
        elements: Some(vec![3]),
        lower,
        upper,
        scale: None,
    };
    p.design_variables = vec![
        spec(DesignKind::Nsm, 0.0, 0.05),
        spec(DesignKind::CgOffset, -0.011, 0.011),
        spec(DesignKind::EiLag, 0.01876, 0.03484),
    ];
    p.optimization.as_mut().unwrap().max_iterations = 3;
    p.validate("small").unwrap();
    p
}

/// Objective (a sum of squared normalised 4P loads) and every constraint (frequency
/// bands, mass, inertia) against central differences at 1e-4 of each variable's range:
/// within 1e-6 of each row's largest scaled component.
#[test]
fn rotor_problem_gradients_match_central_differences() {
    let p = small_problem();
    let mut rotor = RotorProblem::new(&p).unwrap();
    let x = rotor.start_values();
    rotor.evaluate(&x).unwrap();
    let g = rotor.gradients(&x).unwrap();
    let scales: Vec<f64> = p.design_variables().iter().map(|v| v.scale).collect();
    let mut rows = vec![g.objective.clone()];
    rows.extend(g.inequality.clone());
    let mut fd = vec![vec![0.0; x.len()]; rows.len()];
    for j in 0..x.len() {
        let h = 1e-4 * scales[j];
        let mut at = |delta: f64| {
            let mut y = x.clone();
            y[j] += delta;
            let v = rotor.evaluate(&y).unwrap();
            let mut all = vec![v.objective];
            all.extend(v.inequality);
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
        for (x, y) in sa.iter().zip(&sf) {
            assert!(
                (x - y).abs() <= 1e-6 * largest + 1e-12,
                "row {i}: {sa:?} vs {sf:?}"
            );
        }
    }
}

/// A run stopped after its first iteration, its state sent through JSON (as
/// `optimize` checkpoints it) and resumed on a fresh problem object, ends with the same
/// iterates, bit for bit, as an uninterrupted run.
#[test]
fn an_interrupted_run_resumes_to_the_same_result() {
    let p = small_problem();
    let whole = {
        let mut rotor = RotorProblem::new(&p).unwrap();
        let sqp = Sqp::new(rotor.settings());
        let x0 = rotor.start_values();
        let mut state = sqp.start(&mut rotor, &x0).unwrap();
        sqp.run(&mut rotor, &mut state, |_, _| {
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
        state
    };
    let resumed = {
        let mut rotor = RotorProblem::new(&p).unwrap();
        let sqp = Sqp::new(rotor.settings());
        let x0 = rotor.start_values();
        let mut state = sqp.start(&mut rotor, &x0).unwrap();
        sqp.run(&mut rotor, &mut state, |_, _| {
            std::ops::ControlFlow::Break(())
        })
        .unwrap();
        let text = serde_json::to_string(&state).unwrap();
        let mut state: rotoropt::sqp::SqpState = serde_json::from_str(&text).unwrap();
        let mut fresh = RotorProblem::new(&p).unwrap();
        sqp.run(&mut fresh, &mut state, |_, _| {
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
        state
    };
    assert_eq!(whole.iteration(), resumed.iteration());
    assert_eq!(whole.x(), resumed.x());
    assert_eq!(whole.objective().to_bits(), resumed.objective().to_bits());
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
        gradients: GradientMethod::Analytic,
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
