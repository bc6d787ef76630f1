//! The SQP optimiser against published optima of the Hock & Schittkowski collection
//! and the constrained Rosenbrock problem; the problems are in the module `hs`
//! (`tests/hs/mod.rs`), shared with `benches/sqp_vs_slsqp.rs`.

mod hs;

use std::ops::ControlFlow;

use hs::{Kind, Problem, all_problems, hs6, hs71, hs73, hs76, rosenbrock, rosenbrock_reference};
use rotoropt::sqp::{
    EvaluationError, IterationRecord, Jacobians, NlpProblem, Sqp, SqpResult, SqpSettings, SqpState,
    SqpStatus, StepOutcome, Values,
};

fn report(p: &Problem, r: &SqpResult) {
    println!(
        "{:<16} status {:?}, {} iterations, {} f-evals, {} g-evals, f = {:.10}, x = {:?}, kkt = {:?}",
        p.name,
        r.status,
        r.iterations,
        r.evaluations,
        r.gradient_evaluations,
        r.objective,
        r.x,
        r.kkt
    );
}

fn assert_optimum(p: &Problem, r: &SqpResult, x_star: &[f64], f_star: f64, tol: f64) {
    report(p, r);
    assert!(
        r.status.is_converged(),
        "{}: not converged: {:?}",
        p.name,
        r.status
    );
    assert!(
        (r.objective - f_star).abs() <= tol,
        "{}: f = {} vs published {}",
        p.name,
        r.objective,
        f_star
    );
    for (i, (a, b)) in r.x.iter().zip(x_star).enumerate() {
        assert!(
            (a - b).abs() <= tol,
            "{}: x[{i}] = {a} vs published {b}",
            p.name
        );
    }
}

fn solve(p: &mut Problem) -> SqpResult {
    let x0 = p.x0.clone();
    Sqp::new(SqpSettings::default()).solve(p, &x0).unwrap()
}

fn check_published(mut p: Problem) -> SqpResult {
    let r = solve(&mut p);
    let (x_star, f_star) = (p.x_star.clone(), p.f_star);
    assert_optimum(&p, &r, &x_star, f_star, 1e-6);
    r
}

/// First-order conditions at a returned point, checked here from the problem's own
/// derivatives and the returned multipliers, independently of the solver's residual:
/// the Lagrangian gradient in the problem's variables, with the components that push
/// against an active bound removed, relative to the size of its terms; the violation;
/// the signs and complementarity of the inequality multipliers. Returns what fails.
fn first_order_failures(p: &Problem, r: &SqpResult) -> Vec<String> {
    let mut failures = Vec::new();
    let j = p.derivatives(&r.x);
    let mut grad = j.objective.clone();
    let mut size = hs_inf_norm(&j.objective);
    for (row, m) in j.equality.iter().zip(&r.multipliers_equality) {
        size = size.max(m.abs() * hs_inf_norm(row));
        for (g, a) in grad.iter_mut().zip(row) {
            *g += m * a;
        }
    }
    for (row, l) in j.inequality.iter().zip(&r.multipliers_inequality) {
        size = size.max(l.abs() * hs_inf_norm(row));
        for (g, a) in grad.iter_mut().zip(row) {
            *g += l * a;
        }
    }
    for (i, g) in grad.iter().enumerate() {
        let range = p.upper[i] - p.lower[i];
        let at_lower = r.x[i] - p.lower[i] <= 1e-9 * range;
        let at_upper = p.upper[i] - r.x[i] <= 1e-9 * range;
        let held = (at_lower && *g > 0.0) || (at_upper && *g < 0.0);
        if !held && g.abs() > 1e-6 * size.max(1.0) {
            failures.push(format!("Lagrangian gradient {g} in x[{i}]"));
        }
    }
    let violation = p.violation(&r.x);
    if violation > 1e-7 {
        failures.push(format!("violation {violation}"));
    }
    let c_in = (p.values)(&r.x).inequality;
    for (k, (l, c)) in r.multipliers_inequality.iter().zip(&c_in).enumerate() {
        if *l < 0.0 || (l * c).abs() > 1e-7 {
            failures.push(format!("multiplier {l} of inequality {k} at {c}"));
        }
    }
    failures
}

fn hs_inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// The published optima as transcribed: f(x*) is the published f* and x* is feasible,
/// to the published digits, so that a typing error in a problem cannot pass for a
/// solver failure (or the reverse).
#[test]
fn published_optima_are_consistent() {
    let problems = all_problems();
    assert!(problems.len() >= 30, "{} problems", problems.len());
    for p in &problems {
        let e = (p.values)(&p.x_star);
        let scale = p.f_star.abs().max(1.0);
        assert!(
            (e.objective - p.f_star).abs() <= 1e-5 * scale,
            "{}: f(x*) = {} against the published {}",
            p.name,
            e.objective,
            p.f_star
        );
        assert!(
            p.violation(&p.x_star) <= 1e-5,
            "{}: x* violates by {}",
            p.name,
            p.violation(&p.x_star)
        );
        assert!(
            p.x_star
                .iter()
                .zip(p.lower.iter().zip(&p.upper))
                .all(|(x, (l, u))| x >= l && x <= u),
            "{}: x* outside the bounds",
            p.name
        );
        assert_eq!(e.equality.len(), p.m_eq, "{}", p.name);
        assert_eq!(e.inequality.len(), p.m_in, "{}", p.name);
    }
    for kind in [Kind::WideBounds, Kind::EqualityHeavy, Kind::Degenerate] {
        assert!(
            problems.iter().any(|p| p.kind == kind),
            "no {kind:?} problem"
        );
    }
}

/// The forward-mode derivatives against central differences, at the start and at x*.
#[test]
fn derivatives_match_central_differences() {
    for p in all_problems() {
        for x in [&p.x0, &p.x_star] {
            let j = p.derivatives(x);
            for i in 0..x.len() {
                let h = 1e-6 * x[i].abs().max(1.0);
                let (mut up, mut down) = (x.clone(), x.clone());
                up[i] += h;
                down[i] -= h;
                let (eu, ed) = ((p.values)(&up), (p.values)(&down));
                let fd = (eu.objective - ed.objective) / (2.0 * h);
                let tol = 1e-5 * fd.abs().max(1.0);
                assert!(
                    (fd - j.objective[i]).abs() <= tol,
                    "{}: df/dx{i} {} against {fd}",
                    p.name,
                    j.objective[i]
                );
                let rows = j.equality.iter().chain(&j.inequality);
                let ups = eu.equality.iter().chain(&eu.inequality);
                let downs = ed.equality.iter().chain(&ed.inequality);
                for ((row, u), d) in rows.zip(ups).zip(downs) {
                    let fd = (u - d) / (2.0 * h);
                    assert!(
                        (fd - row[i]).abs() <= 1e-5 * fd.abs().max(1.0),
                        "{}: constraint derivative {} against {fd}",
                        p.name,
                        row[i]
                    );
                }
            }
        }
    }
}

/// Problems whose published start leads this method to another local minimum than the
/// published one: HS16 to (-0.991, 0.995) on x1 + x2^2 >= 0 (f = 3.98), HS20 to the
/// mirror image (-0.5, √3/2) of its optimum (f = 81.5 + 25√3), both starts projected
/// onto the bound x1 >= -2 or -0.5 first.
const OTHER_LOCAL_MINIMUM: [&str; 2] = ["HS16", "HS20"];

/// The whole collection from the published starts: every problem reaches its published
/// optimum and says `Converged`, and every `Converged` is a first-order point by an
/// independent check (so none is claimed at an infeasible or non-stationary point).
#[test]
fn collection_converges_to_published_optima() {
    let mut failures = Vec::new();
    let (mut evaluations, mut gradients, mut solved) = (0, 0, 0);
    let problems = all_problems();
    for mut p in problems.clone() {
        let r = solve(&mut p);
        report(&p, &r);
        evaluations += r.evaluations;
        gradients += r.gradient_evaluations;
        let optimum = p.at_optimum(&r.x, r.objective);
        if r.status.is_converged() {
            let wrong = first_order_failures(&p, &r);
            if !wrong.is_empty() {
                failures.push(format!("{}: Converged, but {wrong:?}", p.name));
            }
        }
        solved += usize::from(optimum);
        let elsewhere = OTHER_LOCAL_MINIMUM.contains(&p.name);
        if elsewhere && !(r.status.is_converged() && r.objective > p.f_star) {
            failures.push(format!(
                "{}: expected Converged at a local minimum above f* = {}, got {:?} at f = {}",
                p.name, p.f_star, r.status, r.objective
            ));
        } else if !optimum && !elsewhere {
            failures.push(format!(
                "{}: ended at f = {} (published {}), {:?}",
                p.name, r.objective, p.f_star, r.status
            ));
        } else if !r.status.is_converged() {
            failures.push(format!(
                "{}: at the published optimum but {:?}",
                p.name, r.status
            ));
        }
    }
    println!(
        "{solved} of {} solved; total: {evaluations} function and {gradients} gradient evaluations",
        problems.len()
    );
    assert_eq!(solved, problems.len() - OTHER_LOCAL_MINIMUM.len());
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn hs6_infeasible_start() {
    let p = hs6();
    let v0 = (p.values)(&p.x0).equality[0].abs();
    assert!(v0 > 1.0, "HS6 start is meant to be infeasible");
    let r = check_published(p);
    assert!(r.kkt.feasibility <= SqpSettings::default().feasibility_tolerance);
}

#[test]
fn hs71_infeasible_start() {
    let p = hs71();
    assert!(
        (p.values)(&p.x0).equality[0] > 10.0,
        "HS71 start is meant to be infeasible"
    );
    check_published(p);
}

#[test]
fn rosenbrock_on_unit_disk() {
    let mut p = rosenbrock();
    let r = solve(&mut p);
    let (x_ref, f_ref, lambda_ref) = rosenbrock_reference();
    println!("Rosenbrock KKT reference: x = {x_ref:?}, f = {f_ref}, lambda = {lambda_ref}");
    // The refined reference agrees with the published 4-digit numbers …
    assert!((x_ref[0] - 0.7864).abs() < 5e-5 && (x_ref[1] - 0.6177).abs() < 5e-5);
    assert!((f_ref - 0.0457).abs() < 5e-5);
    // … and the SQP reaches it to 1e-6, with the matching multiplier.
    assert_optimum(&p, &r, &x_ref, f_ref, 1e-6);
    assert!((r.multipliers_inequality[0] - lambda_ref).abs() < 1e-5 * lambda_ref.abs().max(1.0));
}

/// The reported KKT residual is within tolerance, and the multipliers match known ones.
/// HS71: the Ipopt documentation's HS71 example prints λ = (-0.5522937, 0.1614686) for
/// g1 = x1x2x3x4 >= 25 and g2 = Σx² = 40 with Lagrangian f + λᵀg; in this crate's
/// convention (c_in = 25 - Π x <= 0, c_eq = Σx² - 40) these are λ_in = 0.5522937 and
/// μ = 0.1614686. They are also re-derived below from stationarity at the published x*.
/// HS76: λ = (5/11, 0, 0) exactly (see `hs76`).
#[test]
fn kkt_residual_and_multipliers() {
    let settings = SqpSettings::default();
    let mut p = hs71();
    let r = solve(&mut p);
    assert!(r.status.is_converged());
    assert!(r.kkt.stationarity <= settings.stationarity_tolerance);
    assert!(r.kkt.feasibility <= settings.feasibility_tolerance);
    assert!(r.kkt.complementarity <= settings.complementarity_tolerance);
    let last = r.history.last().unwrap();
    assert_eq!(last.kkt, r.kkt);
    println!(
        "HS71 multipliers: mu = {:?}, lambda = {:?}",
        r.multipliers_equality, r.multipliers_inequality
    );

    // Components 2 and 4 of ∇f + λ∇c_in + μ∇c_eq = 0 at the published x* (x2, x4 not at
    // a bound) give λ and μ independently of the solver.
    let xs = &p.x_star;
    let j = p.derivatives(xs);
    let g = &j.objective;
    let ji = &j.inequality[0];
    let je = &j.equality[0];
    let (a, b, c, d) = (ji[1], je[1], ji[3], je[3]);
    let det = a * d - b * c;
    let lambda_star = (-g[1] * d + g[3] * b) / det;
    let mu_star = (-a * g[3] + c * g[1]) / det;
    println!("HS71 multipliers from published x*: mu = {mu_star}, lambda = {lambda_star}");
    assert!((lambda_star - 0.5522937).abs() < 1e-5 && (mu_star - 0.1614686).abs() < 1e-5);
    assert!((r.multipliers_inequality[0] - 0.5522937).abs() < 1e-6);
    assert!((r.multipliers_equality[0] - 0.1614686).abs() < 1e-6);

    let mut p = hs76();
    let r = solve(&mut p);
    assert!(r.kkt.is_satisfied(&settings));
    let expected = [5.0 / 11.0, 0.0, 0.0];
    for (a, b) in r.multipliers_inequality.iter().zip(expected) {
        assert!(
            (a - b).abs() < 1e-7,
            "HS76 multipliers {:?}",
            r.multipliers_inequality
        );
    }
}

/// Wraps a problem so that some evaluations fail, as a non-converging rotor analysis
/// would: the 3rd, 6th, 9th and 12th evaluations, any point in a small hole near the
/// path or with x[0] in `wall`, and the second gradient evaluation.
struct Flaky {
    inner: Problem,
    /// Also fail every `every`-th evaluation, for the whole run (0: never).
    every: usize,
    /// Fail at these evaluation calls.
    fixed: Vec<usize>,
    /// Fail within 0.05 of this point.
    hole: Option<[f64; 2]>,
    calls: usize,
    gradient_calls: usize,
    failures: usize,
    wall: std::ops::Range<f64>,
}

impl NlpProblem for Flaky {
    fn dimension(&self) -> usize {
        self.inner.dimension()
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        self.inner.bounds()
    }
    fn num_equality(&self) -> usize {
        self.inner.m_eq
    }
    fn num_inequality(&self) -> usize {
        self.inner.m_in
    }
    fn evaluate(&mut self, x: &[f64]) -> Result<Values, EvaluationError> {
        self.calls += 1;
        let in_hole = self
            .hole
            .is_some_and(|h| (x[0] - h[0]).hypot(x[1] - h[1]) < 0.05);
        let periodic = self.every > 0 && self.calls.is_multiple_of(self.every);
        if self.fixed.contains(&self.calls) || periodic || in_hole || self.wall.contains(&x[0]) {
            self.failures += 1;
            return Err(EvaluationError::new("analysis did not converge"));
        }
        self.inner.evaluate(x)
    }
    fn gradients(&mut self, x: &[f64]) -> Result<Jacobians, EvaluationError> {
        self.gradient_calls += 1;
        if self.gradient_calls == 2 {
            self.failures += 1;
            return Err(EvaluationError::new("sensitivity solve failed"));
        }
        self.inner.gradients(x)
    }
}

#[test]
fn failing_evaluations_are_rejected_steps() {
    let mut p = Flaky {
        inner: rosenbrock(),
        every: 0,
        fixed: vec![3, 6, 9, 12],
        hole: Some([0.5, 0.25]),
        calls: 0,
        gradient_calls: 0,
        failures: 0,
        wall: 0.0..0.0,
    };
    let r = Sqp::new(SqpSettings::default())
        .solve(&mut p, &[0.0, 0.0])
        .unwrap();
    let (x_ref, f_ref, _) = rosenbrock_reference();
    assert_optimum(&p.inner, &r, &x_ref, f_ref, 1e-6);
    let failed = r
        .history
        .iter()
        .filter(|h| h.outcome == StepOutcome::EvaluationFailed)
        .count();
    let gradient_failed = r
        .history
        .iter()
        .filter(|h| h.outcome == StepOutcome::GradientFailed)
        .count();
    println!(
        "{} failures injected: {failed} failed evaluations, {gradient_failed} failed gradients",
        p.failures
    );
    assert!(failed >= 2 && gradient_failed == 1);
    assert_eq!(r.evaluations, p.calls);
    assert_eq!(r.gradient_evaluations, p.gradient_calls);
    // A rejected step leaves the iterate where it was.
    for w in r.history.windows(2) {
        if matches!(
            w[0].outcome,
            StepOutcome::EvaluationFailed | StepOutcome::GradientFailed
        ) {
            assert_eq!(w[0].x, w[1].x);
            assert!(w[1].trust_radius < w[0].trust_radius);
        }
    }

    // A band of failures between the start and the optimum cannot be crossed: the run
    // must end with an honest non-converged status, not a panic or a false success.
    let mut p = Flaky {
        inner: rosenbrock(),
        every: 0,
        fixed: vec![3, 6, 9, 12],
        hole: Some([0.5, 0.25]),
        calls: 0,
        gradient_calls: 0,
        failures: 0,
        wall: 0.3..0.4,
    };
    let r = Sqp::new(SqpSettings::default())
        .solve(&mut p, &[0.0, 0.0])
        .unwrap();
    println!(
        "behind a wall of failures: {:?} after {} iterations",
        r.status, r.iterations
    );
    assert!(!r.status.is_converged());
    assert!(r.x[0] < 0.3);
}

#[test]
fn elastic_mode_from_infeasible_start_with_small_trust_region() {
    // With a move limit of 0.002 (scaled) the linearised equality Σx² = 40 cannot be met
    // from Σx² = 52 within the first trust regions, so the elastic QP must supply steps.
    let mut p = hs71();
    let settings = SqpSettings {
        initial_trust_radius: 0.002,
        ..SqpSettings::default()
    };
    let x0 = p.x0.clone();
    let r = Sqp::new(settings).solve(&mut p, &x0).unwrap();
    let elastic = r.history.iter().filter(|h| h.elastic).count();
    println!("HS71 small radius: {elastic} elastic iterations");
    assert!(elastic > 0);
    assert_optimum(&p, &r, &p.x_star, p.f_star, 1e-6);
}

#[test]
fn checkpoint_and_resume_is_bitwise_identical() {
    let sqp = Sqp::new(SqpSettings::default());
    for make in [hs71 as fn() -> Problem, rosenbrock, hs73] {
        let mut p = make();
        let x0 = p.x0.clone();
        let full = sqp.solve(&mut p, &x0).unwrap();

        // Interrupted after every few iterations, each time through a JSON checkpoint and
        // a fresh problem object, as a restarted process would.
        let mut p = make();
        let mut state = sqp.start(&mut p, &x0).unwrap();
        let mut history: Vec<IterationRecord> = Vec::new();
        loop {
            let mut taken = 0;
            sqp.run(&mut p, &mut state, |_, rec| {
                history.push(rec.clone());
                taken += 1;
                if taken == 3 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            })
            .unwrap();
            let json = serde_json::to_string(&state).unwrap();
            let restored: SqpState = serde_json::from_str(&json).unwrap();
            assert_eq!(restored, state);
            state = restored;
            p = make();
            if state.status() != SqpStatus::Running {
                break;
            }
        }
        let resumed = state.result(history);
        assert!(full.status.is_converged());
        assert_eq!(full.status, resumed.status);
        assert_eq!(full.iterations, resumed.iterations);
        assert_eq!(full.evaluations, resumed.evaluations);
        assert_eq!(full.gradient_evaluations, resumed.gradient_evaluations);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&full.x), bits(&resumed.x));
        assert_eq!(full.objective.to_bits(), resumed.objective.to_bits());
        assert_eq!(full.history.len(), resumed.history.len());
        for (a, b) in full.history.iter().zip(&resumed.history) {
            assert_eq!(bits(&a.x), bits(&b.x));
            assert_eq!(a, b);
        }
        // The history records are serialisable too.
        let _ = serde_json::to_string(&full.history).unwrap();
    }
}

#[test]
fn invalid_bounds_are_rejected() {
    let mut p = hs6();
    p.upper[0] = f64::INFINITY;
    let x0 = p.x0.clone();
    assert!(Sqp::new(SqpSettings::default()).solve(&mut p, &x0).is_err());
}

#[test]
fn iteration_limit_is_reported() {
    let mut p = hs71();
    let x0 = p.x0.clone();
    let settings = SqpSettings {
        max_iterations: 2,
        ..SqpSettings::default()
    };
    let r = Sqp::new(settings).solve(&mut p, &x0).unwrap();
    assert_eq!(r.status, SqpStatus::MaxIterations);
    assert!(!r.status.is_converged());
}

#[test]
fn persistent_failures_every_third_evaluation() {
    // One evaluation in three fails for the whole run, wherever it is: the radius keeps
    // being cut, and the run must still reach the optimum.
    for make in [rosenbrock as fn() -> Problem, hs71, hs73] {
        let inner = make();
        let x0 = inner.x0.clone();
        let mut p = Flaky {
            inner,
            every: 3,
            fixed: Vec::new(),
            hole: None,
            calls: 0,
            gradient_calls: 0,
            failures: 0,
            wall: -1e9..-1e9,
        };
        let r = Sqp::new(SqpSettings::default()).solve(&mut p, &x0).unwrap();
        let (x_star, f_star) = (p.inner.x_star.clone(), p.inner.f_star);
        println!("{} failures injected", p.failures);
        assert_optimum(&p.inner, &r, &x_star, f_star, 1e-6);
        assert!(p.failures >= r.evaluations / 3 - 1);
    }
}

/// The same problems with every side the collection leaves open bounded at ±10, ±1e3
/// and ±1e4: the stationarity test is in x, relative to the gradient terms, so the width
/// of the box does not change whether the optimum is recognised. With the test in the
/// bounds-scaled variables, ±1e4 made the tolerance 1e-8 mean 5e-13 in x, and the runs
/// from these feasible starts ended in round-off stops (or, at ±1e4, in every QP
/// failing until the trust region collapsed).
#[test]
fn wide_bounds_do_not_change_the_stop() {
    for make in [
        hs::hs12 as fn() -> Problem,
        hs::hs28,
        hs::hs35,
        hs76,
        hs::hs43,
    ] {
        for width in [10.0, 1e3, 1e4] {
            let mut p = make();
            for (l, u) in p.lower.iter_mut().zip(p.upper.iter_mut()) {
                if *l == -hs::WIDE {
                    *l = -width;
                }
                if *u == hs::WIDE {
                    *u = width;
                }
            }
            assert!(p.violation(&p.x0) == 0.0, "{}: a feasible start", p.name);
            let r = solve(&mut p);
            report(&p, &r);
            assert!(
                r.status.is_converged() && p.at_optimum(&r.x, r.objective),
                "{} within ±{width}: {:?} at f = {}",
                p.name,
                r.status,
                r.objective
            );
            assert!(first_order_failures(&p, &r).is_empty());
        }
    }
}

/// From an infeasible start with a small move limit the QP is elastic, and the needed
/// multiplier (about 450 on HS15's x1x2 >= 1 at x1 = 0.5) is far above the initial
/// penalty 1: the elastic steps must still reduce the violation (the penalty raised
/// from what the elastic QP can achieve), and the run must reach the optimum rather
/// than stop `LocallyInfeasible` where the linearisation can still be satisfied.
#[test]
fn elastic_penalty_follows_the_needed_multiplier() {
    for radius in [1e-3, 1e-4] {
        let mut p = hs::hs15();
        let settings = SqpSettings {
            initial_trust_radius: radius,
            ..SqpSettings::default()
        };
        let x0 = p.x0.clone();
        let r = Sqp::new(settings).solve(&mut p, &x0).unwrap();
        report(&p, &r);
        let elastic = r.history.iter().filter(|h| h.elastic).count();
        let penalty = r.history.last().unwrap().penalty;
        println!("radius {radius}: {elastic} elastic iterations, final penalty {penalty}");
        assert!(elastic > 0);
        assert!(penalty > 300.0, "penalty {penalty}");
        assert!(r.status.is_converged() && p.at_optimum(&r.x, r.objective));
        // Every elastic step taken reduced the violation or the merit: none of the
        // records before the end is a stop.
        assert!(
            r.history
                .iter()
                .all(|h| h.status != SqpStatus::LocallyInfeasible)
        );
    }
}

/// The other side of never saying `LocallyInfeasible` while the linearised violation can
/// be reduced: where it cannot, the run must say so. x1 + x2 >= 3 and x1 + x2 <= 1
/// cannot both hold, and the l1 violation is least (2) on the band 1 <= x1 + x2 <= 3;
/// from (0, 0) the elastic steps reach it and then nothing reduces it.
#[test]
fn an_infeasible_problem_is_reported_infeasible() {
    let mut p = rotoropt::sqp::ClosureProblem::new(
        vec![-1e3; 2],
        vec![1e3; 2],
        0,
        2,
        |x: &[f64]| {
            Ok(Values {
                objective: (x[0] - x[1]).powi(2),
                equality: vec![],
                inequality: vec![3.0 - x[0] - x[1], x[0] + x[1] - 1.0],
            })
        },
        |x: &[f64]| {
            let d = 2.0 * (x[0] - x[1]);
            Ok(Jacobians {
                objective: vec![d, -d],
                equality: vec![],
                inequality: vec![vec![-1.0, -1.0], vec![1.0, 1.0]],
            })
        },
    );
    let r = Sqp::new(SqpSettings::default())
        .solve(&mut p, &[0.0, 0.0])
        .unwrap();
    let sum = r.x[0] + r.x[1];
    println!(
        "{:?} after {} iterations at {:?}, violation {}",
        r.status, r.iterations, r.x, r.kkt.feasibility
    );
    assert_eq!(r.status, SqpStatus::LocallyInfeasible);
    assert!((1.0 - 1e-6..=3.0 + 1e-6).contains(&sum), "x1 + x2 = {sum}");

    // A nonlinear one, x1^2 + x2^2 + 1 = 0, ends at its least violation (x = 0) only in
    // the limit of an infinite penalty: whatever the stop, it is not `Converged`.
    let mut p = rotoropt::sqp::ClosureProblem::new(
        vec![-1e3; 2],
        vec![1e3; 2],
        1,
        0,
        |x: &[f64]| {
            Ok(Values {
                objective: x[0] + 2.0 * x[1],
                equality: vec![x[0] * x[0] + x[1] * x[1] + 1.0],
                inequality: vec![],
            })
        },
        |x: &[f64]| {
            Ok(Jacobians {
                objective: vec![1.0, 2.0],
                equality: vec![vec![2.0 * x[0], 2.0 * x[1]]],
                inequality: vec![],
            })
        },
    );
    let r = Sqp::new(SqpSettings::default())
        .solve(&mut p, &[3.0, -2.0])
        .unwrap();
    println!(
        "{:?} after {} iterations at {:?}",
        r.status, r.iterations, r.x
    );
    assert!(!r.status.is_converged());
    assert!(r.x.iter().all(|x| x.abs() < 1e-3), "{:?}", r.x);
}
