//! How the cost of the exact design derivatives grows with the discretisation: the
//! baseline (5 beam elements, 8 modes, 6 quartic time elements, 30 design variables) and
//! variants with more or fewer beam elements, modes and time elements, one at a time.
//! For each: one trimmed analysis, and the derivatives of every output with respect to
//! all the problem's design variables (the six kinds over every element) by the direct
//! method from that analysis (`sensitivity::analytic_from`). Medians of 5 interleaved
//! runs in one process, single thread.
//!
//! Run with `cargo bench --bench sensitivity_growth`.

use std::time::{Duration, Instant};

use rotoropt::analysis::Analysis;
use rotoropt::problem::{ModeCounts, Problem};
use rotoropt::response::NewtonSettings;
use rotoropt::sensitivity::{self, GradientMethod};
use rotoropt::structure::refine;

fn median(mut samples: Vec<Duration>) -> Duration {
    samples.sort();
    samples[samples.len() / 2]
}

fn time(f: &dyn Fn()) -> Duration {
    let start = Instant::now();
    f();
    start.elapsed()
}

fn main() {
    let base = Problem::from_file(std::path::Path::new("problems/lim-chopra-baseline.json"))
        .expect("the baseline problem loads");
    let settings = NewtonSettings {
        max_iterations: 40,
        tolerance: 1e-12,
        ..NewtonSettings::default()
    };
    let modes = |flap, lag, torsion, axial| {
        let mut p = base.clone();
        p.discretisation.modes = ModeCounts {
            flap,
            lag,
            torsion,
            axial,
        };
        p
    };
    let time_elements = |n| {
        let mut p = base.clone();
        p.discretisation.time_elements = n;
        p
    };
    let cases: Vec<(&str, Problem)> = vec![
        ("baseline", base.clone()),
        ("beam elements x2", refine(&base, 2)),
        ("beam elements x3", refine(&base, 3)),
        ("modes 6 (2/2/1/1)", modes(2, 2, 1, 1)),
        ("modes 10 (3/3/2/2)", modes(3, 3, 2, 2)),
        ("time elements 4", time_elements(4)),
        ("time elements 8", time_elements(8)),
    ];
    println!(
        "| case | beam elements | modes | time elements | unknowns | design variables | analysis | derivatives | per variable | derivatives / analysis |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let runs = 5;
    for (name, p) in cases {
        // Interleaved, so that both medians see the same load on the shared machine.
        let analysed = Analysis::run(&p, &settings).unwrap();
        let all = p.design_variables();
        let (mut analyses, mut directs) = (Vec::new(), Vec::new());
        for _ in 0..runs {
            analyses.push(time(&|| {
                Analysis::run(&p, &settings).unwrap();
            }));
            directs.push(time(&|| {
                sensitivity::analytic_from(&analysed, &all, GradientMethod::Direct, &[0.0])
                    .unwrap();
            }));
        }
        let (analysis, derivatives) = (median(analyses), median(directs));
        let model = &analysed.model;
        let variables = all.len();
        println!(
            "| {name} | {} | {} | {} | {} | {variables} | {:.0} ms | {:.0} ms | {:.1} ms | {:.2} |",
            p.blade.elements.len(),
            model.modes_kept(),
            p.discretisation.time_elements,
            model.unknowns(),
            analysis.as_secs_f64() * 1e3,
            derivatives.as_secs_f64() * 1e3,
            derivatives.as_secs_f64() * 1e3 / variables as f64,
            derivatives.as_secs_f64() / analysis.as_secs_f64(),
        );
    }
}
