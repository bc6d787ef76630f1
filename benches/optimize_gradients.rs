//! Time to the optimum with exact gradients against central differences, in one run.
//!
//! Run with `CARGO_TARGET_DIR=... cargo bench --bench optimize_gradients [-- --full]`.
//!
//! 1. On the shipped 30-variable problem: the cost of one gradient, exact (direct
//!    method) against central differences (2n + 1 = 61 analyses), median of 3 each,
//!    next to one trimmed analysis: the per-iteration cost ratio.
//! 2. On the 12-variable outboard problem (problems/lim-chopra-optimization-outboard.json),
//!    or with `--full` on the 30-variable one: the whole optimisation to its optimum
//!    both ways, through `optimization::run` exactly as `rotoropt optimize` runs it:
//!    wall time, iterations, analyses, the optimum reached and how far apart the two
//!    optima are.

use std::time::Instant;

use rotoropt::optimization::{GradientMethod, OptimizationOutcome, RotorProblem, RunOptions, run};
use rotoropt::problem::Problem;
use rotoropt::sqp::NlpProblem;

/// Relative step of the finite differences, as `optimize --gradients fd` defaults it.
const STEP: f64 = 1e-4;
const REPEATS: usize = 3;

fn median(mut t: Vec<f64>) -> f64 {
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn load(path: &str) -> Problem {
    Problem::from_file(std::path::Path::new(path)).expect("the shipped problems are valid")
}

/// Seconds of one call of `f`, median of [`REPEATS`].
fn time(mut f: impl FnMut()) -> f64 {
    median(
        (0..REPEATS)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64()
            })
            .collect(),
    )
}

fn per_gradient(problem: &Problem) {
    let mut rotor = RotorProblem::new(problem).unwrap();
    let x = rotor.start_values();
    let analysis = time(|| {
        rotor.evaluate(&x).unwrap();
    });
    let analytic = time(|| {
        rotor.gradients(&x).unwrap();
    });
    let mut fd =
        RotorProblem::new(problem)
            .unwrap()
            .with_gradients(GradientMethod::FiniteDifference {
                relative_step: STEP,
            });
    let finite = time(|| {
        fd.gradients(&x).unwrap();
    });
    let n = x.len();
    println!(
        "{n} variables, median of {REPEATS}: one analysis {analysis:.2} s, exact gradient {analytic:.2} s, \
         central-difference gradient ({} analyses) {finite:.1} s: FD/exact = {:.1}",
        2 * n + 1,
        finite / analytic
    );
    println!(
        "  per iteration (one evaluation + one gradient): exact {:.2} s, FD {:.1} s, ratio {:.1}",
        analysis + analytic,
        analysis + finite,
        (analysis + finite) / (analysis + analytic)
    );
}

fn optimise(problem: &Problem, gradients: GradientMethod, tag: &str) -> OptimizationOutcome {
    let out = std::env::temp_dir().join(format!("rotoropt-bench-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let options = RunOptions {
        out: out.clone(),
        resume: false,
        force: false,
        gradients,
        time_points_in_parallel: false,
    };
    let outcome = run(problem, tag, &options, &mut |r| {
        eprint!(
            "\r{tag}: iteration {} objective {:.5} KKT {:.1e}   ",
            r.iteration, r.objective, r.kkt.stationarity
        );
    })
    .unwrap();
    eprintln!();
    let _ = std::fs::remove_dir_all(&out);
    outcome
}

fn to_optimum(path: &str) {
    let problem = load(path);
    let variables = problem.design_variables();
    let exact = optimise(&problem, GradientMethod::Direct, "exact");
    let fd = optimise(
        &problem,
        GradientMethod::FiniteDifference {
            relative_step: STEP,
        },
        "fd",
    );
    println!("{path}: {} variables, to the optimum", variables.len());
    println!(
        "{:<20} {:>10} {:>10} {:>10} {:>12} {:>10} {:>22}",
        "gradients", "status", "iterations", "analyses", "objective", "time s", "4P load changes %"
    );
    for (name, o) in [("exact", &exact), ("central differences", &fd)] {
        let s = &o.summary;
        let changes: Vec<String> = s.conditions[0]
            .hub_loads
            .iter()
            .map(|l| format!("{:+.1}", l.change_percent))
            .collect();
        println!(
            "{name:<20} {:>10} {:>10} {:>10} {:>12.6} {:>10.1} {:>22}",
            format!("{:?}", s.status),
            s.iterations,
            s.analyses,
            s.objective,
            s.wall_time_seconds,
            changes.join(" ")
        );
    }
    let x = |o: &OptimizationOutcome| o.history.last().unwrap().x.clone();
    let apart = x(&exact)
        .iter()
        .zip(x(&fd))
        .zip(&variables)
        .map(|((a, b), v)| (a - b).abs() / v.scale)
        .fold(0.0, f64::max);
    println!(
        "optima apart by at most {apart:.2e} of a variable's range; objectives differ by {:.2e}; \
         time to the optimum FD/exact = {:.1}",
        (exact.summary.objective - fd.summary.objective).abs(),
        fd.summary.wall_time_seconds / exact.summary.wall_time_seconds
    );
}

fn main() {
    let full = std::env::args().any(|a| a == "--full");
    per_gradient(&load("problems/lim-chopra-optimization.json"));
    to_optimum(if full {
        "problems/lim-chopra-optimization.json"
    } else {
        "problems/lim-chopra-optimization-outboard.json"
    });
}
