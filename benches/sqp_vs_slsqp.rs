//! Our SQP against the `slsqp` crate (a translation of NLopt's SLSQP) on the test
//! problems of `tests/hs/mod.rs` (the Hock–Schittkowski collection of
//! `tests/sqp_hock_schittkowski.rs`): evaluations used, optimum reached, how each stopped,
//! and the totals.
//!
//! Then both on the rotor problem: the shipped 30-variable
//! `problems/lim-chopra-optimization.json` (or with `-- --outboard` its 12-variable cut
//! `problems/lim-chopra-optimization-outboard.json`; `-- --rotor` skips the test
//! problems; `-- --hs` runs the test problems only), function and gradient evaluations
//! and trimmed analyses to the optimum, and the optimum reached.
//!
//! Run with `CARGO_TARGET_DIR=... cargo bench --bench sqp_vs_slsqp [-- --rotor] [-- --outboard]
//! [-- --hs]`.
//!
//! Counting: our solver evaluates the objective and all constraints in one
//! `evaluate` call, and all first derivatives in one `gradients` call. SLSQP calls the
//! objective and each constraint separately, always with a gradient request; its
//! counts below are objective calls (each also computes a gradient), which corresponds
//! to one combined evaluation of values and derivatives at a point. The `slsqp` API takes
//! only inequality constraints, so each equality `h = 0` is passed as `h <= 0` and
//! `-h <= 0`.

#[allow(dead_code)]
#[path = "../tests/hs/mod.rs"]
mod hs;

use std::cell::{Cell, RefCell};
use std::time::Instant;

use rotoropt::optimization::RotorProblem;
use rotoropt::problem::Problem;
use rotoropt::sqp::{Jacobians, NlpProblem, Sqp, SqpSettings, Values};
use slsqp::StopTols;

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let has = |flag: &str| args.iter().any(|a| a == flag);
    if !has("--rotor") {
        test_problems();
    }
    if has("--hs") {
        return;
    }
    rotor(if has("--outboard") {
        "problems/lim-chopra-optimization-outboard.json"
    } else {
        "problems/lim-chopra-optimization.json"
    });
}

/// One solver's tally over the collection.
#[derive(Default)]
struct Tally {
    solved: usize,
    /// Stops that claim success (ours: `Converged`; SLSQP: any `Ok` status).
    claimed: usize,
    /// Claimed successes at the published optimum.
    claimed_solved: usize,
    evaluations: usize,
    gradients: usize,
}

impl Tally {
    fn add(&mut self, solved: bool, claimed: bool, evaluations: usize, gradients: usize) {
        self.solved += usize::from(solved);
        self.claimed += usize::from(claimed);
        self.claimed_solved += usize::from(claimed && solved);
        self.evaluations += evaluations;
        self.gradients += gradients;
    }
}

fn test_problems() {
    println!(
        "{:<16} | {:<52} | {:<52}",
        "problem", "our SQP", "slsqp (NLopt SLSQP)"
    );
    println!(
        "{:<16} | {:>5} {:>5} {:>9} {:>9} {:>9} {:<12} | {:>5} {:>5} {:>9} {:>9} {:>9} {:<12}",
        "",
        "f-ev",
        "g-ev",
        "|x-x*|",
        "|f-f*|",
        "viol",
        "stop",
        "f-ev",
        "g-ev",
        "|x-x*|",
        "|f-f*|",
        "viol",
        "stop"
    );
    let (mut ours_total, mut theirs_total) = (Tally::default(), Tally::default());
    let problems = hs::all_problems();
    for problem in &problems {
        let row = |x: &[f64], f: f64| {
            format!(
                "{:>9.1e} {:>9.1e} {:>9.1e}",
                max_abs_diff(x, &problem.x_star),
                (f - problem.f_star).abs(),
                problem.violation(x)
            )
        };

        let mut p = problem.clone();
        let ours = Sqp::new(SqpSettings::default()).solve(&mut p, &problem.x0);
        let ours_text = match &ours {
            Ok(r) => {
                let stop = format!("{:?}", r.status);
                ours_total.add(
                    problem.at_optimum(&r.x, r.objective),
                    r.status.is_converged(),
                    r.evaluations,
                    r.gradient_evaluations,
                );
                format!(
                    "{:>5} {:>5} {} {stop:<12}",
                    r.evaluations,
                    r.gradient_evaluations,
                    row(&r.x, r.objective)
                )
            }
            Err(e) => format!("error: {e}"),
        };

        // SLSQP does not project the start onto the bounds itself.
        let x0: Vec<f64> = problem
            .x0
            .iter()
            .zip(problem.lower.iter().zip(&problem.upper))
            .map(|(x, (l, u))| x.clamp(*l, *u))
            .collect();
        let bounds: Vec<(f64, f64)> = problem
            .lower
            .iter()
            .copied()
            .zip(problem.upper.iter().copied())
            .collect();
        let f_calls = Cell::new(0usize);
        let g_calls = Cell::new(0usize);
        let objective = |x: &[f64], g: Option<&mut [f64]>, _: &mut ()| {
            f_calls.set(f_calls.get() + 1);
            if let Some(g) = g {
                g_calls.set(g_calls.get() + 1);
                g.copy_from_slice(&problem.derivatives(x).objective);
            }
            (problem.values)(x).objective
        };
        type Con<'a> = Box<dyn Fn(&[f64], Option<&mut [f64]>, &mut ()) -> f64 + 'a>;
        let mut cons: Vec<Con> = Vec::new();
        for k in 0..problem.m_in {
            cons.push(Box::new(
                move |x: &[f64], g: Option<&mut [f64]>, _: &mut ()| {
                    if let Some(g) = g {
                        g.copy_from_slice(&problem.derivatives(x).inequality[k]);
                    }
                    (problem.values)(x).inequality[k]
                },
            ));
        }
        for k in 0..problem.m_eq {
            for sign in [1.0, -1.0] {
                cons.push(Box::new(
                    move |x: &[f64], g: Option<&mut [f64]>, _: &mut ()| {
                        if let Some(g) = g {
                            for (gi, a) in g.iter_mut().zip(&problem.derivatives(x).equality[k]) {
                                *gi = sign * a;
                            }
                        }
                        sign * (problem.values)(x).equality[k]
                    },
                ));
            }
        }
        // `&dyn Fn` implements the crate's `Func` through its blanket impl.
        type ConRef<'a> = &'a dyn Fn(&[f64], Option<&mut [f64]>, &mut ()) -> f64;
        let cons_ref: Vec<ConRef> = cons.iter().map(|c| c.as_ref()).collect();
        let stop = StopTols {
            ftol_rel: 1e-14,
            xtol_rel: 1e-12,
            ..StopTols::default()
        };
        let outcome = slsqp::minimize(objective, &x0, &bounds, &cons_ref, (), 2000, Some(stop));
        let (status, claimed, x, f) = match outcome {
            Ok((s, x, f)) => (format!("{s:?}"), true, x, f),
            Err((s, x, f)) => (format!("{s:?}!"), false, x, f),
        };
        theirs_total.add(
            problem.at_optimum(&x, f),
            claimed,
            f_calls.get(),
            g_calls.get(),
        );
        println!(
            "{:<16} | {ours_text} | {:>5} {:>5} {} {status:<12}",
            problem.name,
            f_calls.get(),
            g_calls.get(),
            row(&x, f)
        );
    }
    println!("(`!`: SLSQP's failure statuses)");
    println!();
    println!(
        "{} problems | solved | success stops | of which at the optimum | f-evals | g-evals",
        problems.len()
    );
    for (name, t) in [("our SQP", &ours_total), ("slsqp", &theirs_total)] {
        println!(
            "{name:<12} | {} | {} | {} | {} | {}",
            t.solved, t.claimed, t.claimed_solved, t.evaluations, t.gradients
        );
    }
}

/// Values and gradients at the last point asked for, so that SLSQP's separate calls for
/// the objective and each constraint at one point cost one analysis and one gradient.
struct Cached {
    rotor: RotorProblem,
    x: Vec<f64>,
    values: Option<Values>,
    jacobians: Option<Jacobians>,
    failures: usize,
}

impl Cached {
    /// Value `pick(values)` at x and, if `g` is given, its gradient `pick_row` (in the
    /// scaled variables u, x = lower + scale·u) into `g`; NaN if the analysis fails.
    fn at(
        &mut self,
        x: Vec<f64>,
        scales: &[f64],
        g: Option<&mut [f64]>,
        pick: &dyn Fn(&Values) -> f64,
        pick_row: &dyn Fn(&Jacobians) -> Vec<f64>,
    ) -> f64 {
        if x != self.x {
            self.x = x;
            self.jacobians = None;
            self.values = self.rotor.evaluate(&self.x).ok();
            if self.values.is_none() {
                self.failures += 1;
            }
        }
        let Some(values) = &self.values else {
            return f64::NAN;
        };
        let value = pick(values);
        if let Some(g) = g {
            if self.jacobians.is_none() {
                self.jacobians = self.rotor.gradients(&self.x).ok();
            }
            match &self.jacobians {
                Some(j) => {
                    for ((gi, d), s) in g.iter_mut().zip(pick_row(j)).zip(scales) {
                        *gi = d * s;
                    }
                }
                None => g.iter_mut().for_each(|gi| *gi = f64::NAN),
            }
        }
        value
    }
}

/// Our SQP and SLSQP on the rotor problem of `path`, both in the same scaled variables
/// u in [0, 1] (SLSQP has no scaling of its own; unscaled, the variables differ by
/// orders of magnitude).
fn rotor(path: &str) {
    let problem = Problem::from_file(std::path::Path::new(path)).expect("shipped problem");
    let variables = problem.design_variables();
    let scales: Vec<f64> = variables.iter().map(|v| v.upper - v.lower).collect();
    let lower: Vec<f64> = variables.iter().map(|v| v.lower).collect();
    let to_x = |u: &[f64]| -> Vec<f64> {
        u.iter()
            .zip(&lower)
            .zip(&scales)
            .map(|((u, l), s)| l + s * u)
            .collect()
    };

    let mut ours = RotorProblem::new(&problem).unwrap();
    let start = ours.analyses;
    let x0 = ours.start_values();
    let t = Instant::now();
    let result = Sqp::new(ours.settings()).solve(&mut ours, &x0).unwrap();
    let our_time = t.elapsed();
    let our_analyses = ours.analyses - start;
    let our_violation = result.inequality.iter().fold(0.0_f64, |m, g| m.max(*g));

    let rotor = RotorProblem::new(&problem).unwrap();
    let m = rotor.num_inequality();
    let start = rotor.analyses;
    let cache = RefCell::new(Cached {
        rotor,
        x: Vec::new(),
        values: None,
        jacobians: None,
        failures: 0,
    });
    let f_calls = Cell::new(0usize);
    let g_calls = Cell::new(0usize);
    let objective = |u: &[f64], g: Option<&mut [f64]>, _: &mut ()| {
        f_calls.set(f_calls.get() + 1);
        if g.is_some() {
            g_calls.set(g_calls.get() + 1);
        }
        cache
            .borrow_mut()
            .at(to_x(u), &scales, g, &|v| v.objective, &|j| {
                j.objective.clone()
            })
    };
    type Con<'a> = Box<dyn Fn(&[f64], Option<&mut [f64]>, &mut ()) -> f64 + 'a>;
    let cons: Vec<Con> = (0..m)
        .map(|k| {
            let (cache, scales, to_x) = (&cache, &scales, &to_x);
            Box::new(move |u: &[f64], g: Option<&mut [f64]>, _: &mut ()| {
                cache
                    .borrow_mut()
                    .at(to_x(u), scales, g, &|v| v.inequality[k], &|j| {
                        j.inequality[k].clone()
                    })
            }) as Con
        })
        .collect();
    type ConRef<'a> = &'a dyn Fn(&[f64], Option<&mut [f64]>, &mut ()) -> f64;
    let cons_ref: Vec<ConRef> = cons.iter().map(|c| c.as_ref()).collect();
    let u0: Vec<f64> = x0
        .iter()
        .zip(&lower)
        .zip(&scales)
        .map(|((x, l), s)| (x - l) / s)
        .collect();
    let bounds = vec![(0.0, 1.0); u0.len()];
    // Stop on a relative change of the objective of 1e-6 (ours stops on the KKT
    // stationarity 1e-3 of the problem file; 1e-6 in f is what that buys near the
    // optimum, f changing by about |∇f|·|d| ~ 1e-3·1e-3).
    let stop = StopTols {
        ftol_rel: 1e-6,
        xtol_rel: 1e-8,
        ..StopTols::default()
    };
    let t = Instant::now();
    let outcome = slsqp::minimize(objective, &u0, &bounds, &cons_ref, (), 500, Some(stop));
    let slsqp_time = t.elapsed();
    let (status, u, f) = match outcome {
        Ok((s, x, f)) => (format!("{s:?}"), x, f),
        Err((s, x, f)) => (format!("{s:?} (failure)"), x, f),
    };
    let x = to_x(&u);
    let mut check = RotorProblem::new(&problem).unwrap();
    let values = check.evaluate(&x).unwrap();
    let violation = values.inequality.iter().fold(0.0_f64, |m, g| m.max(*g));
    drop(cons_ref);
    drop(cons);
    let cache = cache.into_inner();
    let slsqp_analyses = cache.rotor.analyses - start;
    let apart = result
        .x
        .iter()
        .zip(&x)
        .zip(&scales)
        .map(|((a, b), s)| (a - b).abs() / s)
        .fold(0.0, f64::max);

    println!();
    println!(
        "rotor problem {path}: {} variables, {m} constraints",
        variables.len()
    );
    println!(
        "{:<22} {:>6} {:>6} {:>9} {:>12} {:>10} {:>9}  status",
        "", "f-ev", "g-ev", "analyses", "objective", "violation", "time"
    );
    println!(
        "{:<22} {:>6} {:>6} {:>9} {:>12.6} {:>10.1e} {:>8.1?}  {:?}, {} it, KKT {:.1e}",
        "our SQP",
        result.evaluations,
        result.gradient_evaluations,
        our_analyses,
        result.objective,
        our_violation,
        our_time,
        result.status,
        result.iterations,
        result.kkt.stationarity
    );
    println!(
        "{:<22} {:>6} {:>6} {:>9} {:>12.6} {:>10.1e} {:>8.1?}  {status}, {} failed analyses",
        "slsqp (NLopt SLSQP)",
        f_calls.get(),
        g_calls.get(),
        slsqp_analyses,
        f,
        violation,
        slsqp_time,
        cache.failures
    );
    println!(
        "optima apart by at most {apart:.2e} of a variable's range; objectives {:.6} vs {:.6}",
        result.objective, values.objective
    );
}
