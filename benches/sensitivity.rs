//! The paper's Fig. 4 measured here: the time for the derivatives of every output with
//! respect to 1, 5, 10, 20 and 30 design variables by central differences, the direct
//! and the adjoint method, in one run, with the ratios. Medians of repeated runs for the
//! analytic methods; one run each for the finite differences (which repeat 2n analyses).
//!
//! Run with `cargo bench --bench sensitivity`.

use std::time::{Duration, Instant};

use rotoropt::problem::{DesignVariableSpec, Problem};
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
    let analysis = median(
        (0..5)
            .map(|_| {
                let start = Instant::now();
                rotoropt::analysis::Analysis::run(&base, &settings).unwrap();
                start.elapsed()
            })
            .collect(),
    );
    println!(
        "one trimmed analysis: {:.0} ms (median of 5)\n",
        analysis.as_secs_f64() * 1e3
    );
    println!(
        "| design variables | central differences | direct | adjoint | FD / direct | direct / analysis | derivatives beyond the analysis / analysis |"
    );
    println!("|---|---|---|---|---|---|---|");
    for n in [1, 5, 10, 20, 30] {
        let mut p = base.clone();
        p.design_variables = all[..n]
            .iter()
            .map(|v| DesignVariableSpec {
                kind: v.kind,
                elements: Some(vec![v.element]),
                lower: v.lower,
                upper: v.upper,
                scale: Some(v.scale),
            })
            .collect();
        let time = |f: &dyn Fn()| {
            let start = Instant::now();
            f();
            start.elapsed()
        };
        let fd = time(&|| {
            sensitivity::finite_difference(&p, 1e-4, &settings, &mut |_, _| {}).unwrap();
        });
        let runs = 3;
        let direct = median(
            (0..runs)
                .map(|_| {
                    time(&|| {
                        sensitivity::analytic(&p, Method::Direct, &settings).unwrap();
                    })
                })
                .collect(),
        );
        let adjoint = median(
            (0..runs)
                .map(|_| {
                    time(&|| {
                        sensitivity::analytic(&p, Method::Adjoint, &settings).unwrap();
                    })
                })
                .collect(),
        );
        // The analytic methods include their own analysis; what the derivatives add is
        // the rest.
        println!(
            "| {n} | {:.2} s | {:.2} s | {:.2} s | {:.1} | {:.2} | {:.2} |",
            fd.as_secs_f64(),
            direct.as_secs_f64(),
            adjoint.as_secs_f64(),
            fd.as_secs_f64() / direct.as_secs_f64(),
            direct.as_secs_f64() / analysis.as_secs_f64(),
            (direct.as_secs_f64() - analysis.as_secs_f64()) / analysis.as_secs_f64()
        );
    }
}
