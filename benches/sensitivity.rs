//! The paper's Fig. 4 measured here: the time for the derivatives of every output with
//! respect to 1, 5, 10, 20 and 30 design variables by central differences, the direct
//! and the adjoint method, in one run, with the ratios. Medians of 5 interleaved runs of
//! one analysis and the analytic methods (which include their own analysis); one run
//! each for the finite differences (which repeat 2n analyses).
//!
//! Run with `cargo bench --bench sensitivity`.

use std::time::{Duration, Instant};

use rotoropt::problem::Problem;
use rotoropt::response::NewtonSettings;
use rotoropt::sensitivity::{self, Method};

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
    };
    println!(
        "| design variables | analysis | central differences | direct | adjoint | FD / direct | FD / (direct − analysis) | (direct − analysis) / analysis |"
    );
    println!("|---|---|---|---|---|---|---|---|");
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
        let mut samples = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..runs {
            samples.0.push(time(&|| {
                rotoropt::analysis::Analysis::run(&p, &settings).unwrap();
            }));
            samples.1.push(time(&|| {
                sensitivity::analytic(&p, Method::Direct, &settings).unwrap();
            }));
            samples.2.push(time(&|| {
                sensitivity::analytic(&p, Method::Adjoint, &settings).unwrap();
            }));
        }
        let (analysis, direct, adjoint) = (median(samples.0), median(samples.1), median(samples.2));
        // The analytic methods include their own analysis; what the derivatives add is
        // the rest.
        let beyond = direct.as_secs_f64() - analysis.as_secs_f64();
        println!(
            "| {n} | {:.0} ms | {:.2} s | {:.2} s | {:.2} s | {:.1} | {:.0} | {:.2} |",
            analysis.as_secs_f64() * 1e3,
            fd.as_secs_f64(),
            direct.as_secs_f64(),
            adjoint.as_secs_f64(),
            fd.as_secs_f64() / direct.as_secs_f64(),
            fd.as_secs_f64() / beyond,
            beyond / analysis.as_secs_f64()
        );
    }
}
