//! The paper's Fig. 4 measured here: the time for the derivatives of every output with
//! respect to 1, 5, 10, 20 and 30 design variables by central differences, the direct
//! and the adjoint method, in one run, with the ratios. Medians of 5 interleaved runs of
//! one analysis, the analytic methods (which include their own analysis) and the direct
//! method's derivatives alone, from a fresh analysis already run (`analytic_from`, what the
//! optimiser pays for a gradient); one run each for the finite differences (which repeat
//! 2n analyses).
//!
//! Run with `cargo bench --bench sensitivity`. For profiling,
//! `cargo bench --bench sensitivity -- phases` prints only the phase table (medians of
//! 21), and `-- phases NAME` only the phases whose names contain NAME (medians of 101).

use std::time::{Duration, Instant};

use rotoropt::problem::Problem;
use rotoropt::response::NewtonSettings;
use rotoropt::sensitivity::{self, GradientMethod};

fn median(mut samples: Vec<Duration>) -> Duration {
    samples.sort();
    samples[samples.len() / 2]
}

fn main() {
    let base = Problem::from_file(std::path::Path::new("problems/lim-chopra-baseline.json"))
        .expect("the baseline problem loads");
    let all = base.design_variables();
    let settings = NewtonSettings {
        max_iterations: 40,
        tolerance: 1e-12,
        ..NewtonSettings::default()
    };
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "phases") {
        let only = args.get(i + 1).filter(|a| !a.starts_with('-'));
        let runs = if only.is_some() { 101 } else { 21 };
        phases(&base, &settings, runs, only.map(String::as_str));
        return;
    }
    println!(
        "| design variables | analysis | central differences | direct | adjoint | derivatives alone | FD / direct | FD / derivatives alone | derivatives alone / analysis |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for n in [1, 5, 10, 20, 30] {
        let mut p = base.clone();
        p.design_variables = all[..n].iter().map(|v| v.spec()).collect();
        let time = |f: &dyn Fn()| {
            let start = Instant::now();
            f();
            start.elapsed()
        };
        let fd = time(&|| {
            sensitivity::finite_difference(&p, 1e-4, &settings, &mut |_, _| {}).unwrap();
        });
        // The machine is shared: the analysis, direct and adjoint runs are interleaved so
        // that each ratio compares runs made under the same load.
        let runs = 5;
        let variables = p.design_variables();
        let mut samples = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for _ in 0..runs {
            samples.0.push(time(&|| {
                rotoropt::analysis::Analysis::run(&p, &settings).unwrap();
            }));
            samples.1.push(time(&|| {
                sensitivity::analytic(&p, GradientMethod::Direct, &settings).unwrap();
            }));
            samples.2.push(time(&|| {
                sensitivity::analytic(&p, GradientMethod::Adjoint, &settings).unwrap();
            }));
            // A fresh analysis each time: the derivatives take the converged Jacobian and
            // the force summation's linearisation on first use, and pay for them here.
            let analysed = rotoropt::analysis::Analysis::run(&p, &settings).unwrap();
            samples.3.push(time(&|| {
                sensitivity::analytic_from(&analysed, &variables, GradientMethod::Direct, &[0.0])
                    .unwrap();
            }));
        }
        let [analysis, direct, adjoint, alone] =
            [samples.0, samples.1, samples.2, samples.3].map(|s| median(s).as_secs_f64());
        println!(
            "| {n} | {:.0} ms | {:.2} s | {:.2} s | {:.2} s | {:.1} ms | {:.1} | {:.0} | {:.2} |",
            analysis * 1e3,
            fd.as_secs_f64(),
            direct,
            adjoint,
            alone * 1e3,
            fd.as_secs_f64() / direct,
            fd.as_secs_f64() / alone,
            alone / analysis
        );
    }
    phases(&base, &settings, 5, None);
}

/// Where the 30-variable derivatives' time goes, phase by phase (medians of `runs`); only
/// the phases whose names contain `only`, where given.
fn phases(problem: &Problem, settings: &NewtonSettings, runs: usize, only: Option<&str>) {
    use rotoropt::analysis::Analysis;
    let variables = problem.design_variables();
    let analysis = Analysis::run(problem, settings).unwrap();
    let (model, solution) = (&analysis.model, &analysis.solution);
    let solves = sensitivity::direct_solves(&analysis, &variables).unwrap();
    let mut rows: Vec<(&str, f64)> = Vec::new();
    let mut time = |name: &'static str, f: &mut dyn FnMut()| {
        if only.is_some_and(|o| !name.contains(o)) {
            return;
        }
        let samples = (0..runs)
            .map(|_| {
                let start = Instant::now();
                f();
                start.elapsed()
            })
            .collect();
        rows.push((name, median(samples).as_secs_f64() * 1e3));
    };
    time("design tangents", &mut || {
        model.design_tangents(&variables).unwrap();
    });
    let weak = model.weak_form_linearisation(solution);
    time("weak form's linearisation (once)", &mut || {
        model.weak_form_linearisation(solution);
    });
    time("residual partials", &mut || {
        model.residual_partials_kept(&solves.tangents, solution, &weak);
    });
    time(
        "direct solves (all of the above, factorisation, back-substitutions)",
        &mut || {
            sensitivity::direct_solves(&analysis, &variables).unwrap();
        },
    );
    let mean = model.mean_linearisation(&solution.nodal, &solution.trim, analysis.blade_loads());
    time("mean loads' linearisation (once)", &mut || {
        model.mean_linearisation(&solution.nodal, &solution.trim, analysis.blade_loads());
    });
    time("mean loads' partials", &mut || {
        for t in &solves.tangents {
            model.mean_loads_partial(
                t,
                &mean,
                &solution.nodal,
                &solution.trim,
                analysis.blade_loads(),
            );
        }
    });
    let linearise = || {
        model.motion_linearisation(
            &solution.nodal,
            &solution.trim,
            &analysis.accelerations,
            analysis.blade_loads(),
        )
    };
    let motion = linearise();
    time("motion linearisation (once)", &mut || {
        linearise();
    });
    time("load harmonics' derivatives", &mut || {
        model.load_harmonics_kept(
            &solves.tangents,
            &solves.states,
            &solution.nodal,
            &solution.trim,
            &analysis.accelerations,
            &motion,
        );
    });
    time(
        "the linearisations the analysis leaves to the derivatives (converged Jacobian, force summation's)",
        &mut || {
            model.residual_and_jacobian(&solution.nodal, &solution.trim);
            model.blade_loads(&solution.nodal, &solution.trim);
        },
    );
    time(
        "all the derivatives from the analysis (analytic_from, those linearisations taken already)",
        &mut || {
            sensitivity::analytic_from(&analysis, &variables, GradientMethod::Direct, &[0.0])
                .unwrap();
        },
    );
    time("one analysis", &mut || {
        Analysis::run(problem, settings).unwrap();
    });
    println!();
    println!(
        "| phase ({} design variables) | median of {runs} |",
        variables.len()
    );
    println!("|---|---|");
    for (name, ms) in rows {
        println!("| {name} | {ms:.1} ms |");
    }
}
