//! The structured Gauss–Newton Hessian (`HessianApproximation::StructuredGaussNewton`)
//! against plain damped BFGS on least-squares problems: the same optimum, found in
//! fewer iterations; and a problem whose reported residuals do not make its objective
//! is solved exactly as with BFGS.

use rotoropt::sqp::{
    EvaluationError, HessianApproximation, Jacobians, LeastSquares, NlpProblem, Sqp, SqpResult,
    SqpSettings, Values,
};

type Residuals = fn(&[f64]) -> (Vec<f64>, Vec<Vec<f64>>);
type Constraints = fn(&[f64]) -> (Vec<f64>, Vec<Vec<f64>>);

/// min Σ rᵢ(x)² subject to c(x) ≤ 0 within bounds, with the residuals given to the
/// optimiser (`report`: true; `false` gives none; `Some(factor)` residuals scaled by it,
/// which do not make the objective unless it is 1).
struct LeastSquaresProblem {
    lower: Vec<f64>,
    upper: Vec<f64>,
    residuals: Residuals,
    constraints: Constraints,
    constraint_count: usize,
    report: Option<f64>,
}

impl NlpProblem for LeastSquaresProblem {
    fn dimension(&self) -> usize {
        self.lower.len()
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (self.lower.clone(), self.upper.clone())
    }
    fn num_equality(&self) -> usize {
        0
    }
    fn num_inequality(&self) -> usize {
        self.constraint_count
    }
    fn evaluate(&mut self, x: &[f64]) -> Result<Values, EvaluationError> {
        let (r, _) = (self.residuals)(x);
        Ok(Values {
            objective: r.iter().map(|v| v * v).sum(),
            equality: Vec::new(),
            inequality: (self.constraints)(x).0,
        })
    }
    fn gradients(&mut self, x: &[f64]) -> Result<Jacobians, EvaluationError> {
        let (r, j) = (self.residuals)(x);
        let objective = (0..x.len())
            .map(|k| 2.0 * r.iter().zip(&j).map(|(ri, row)| ri * row[k]).sum::<f64>())
            .collect();
        Ok(Jacobians {
            objective,
            equality: Vec::new(),
            inequality: (self.constraints)(x).1,
        })
    }
    fn least_squares(&mut self, x: &[f64]) -> Option<LeastSquares> {
        let factor = self.report?;
        let (r, j) = (self.residuals)(x);
        Some(LeastSquares {
            residuals: r.iter().map(|v| factor * v).collect(),
            jacobian: j
                .iter()
                .map(|row| row.iter().map(|v| factor * v).collect())
                .collect(),
        })
    }
}

fn unconstrained(_: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
    (Vec::new(), Vec::new())
}

/// Rosenbrock's function as residuals 10(x₂ − x₁²) and 1 − x₁: zero residual at (1, 1).
fn rosenbrock(x: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
    (
        vec![10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]],
        vec![vec![-20.0 * x[0], 10.0], vec![-1.0, 0.0]],
    )
}

/// A fit whose residuals stay large at the optimum, as the hub loads' do:
/// rₖ = x₁ e^{x₂ tₖ} − yₖ at tₖ = 0, ½, 1, 3/2, 2 for data no exponential fits.
fn exponential_fit(x: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let data = [1.0, 2.5, 1.5, 4.0, 3.0];
    let mut r = Vec::new();
    let mut j = Vec::new();
    for (k, y) in data.iter().enumerate() {
        let t = 0.5 * k as f64;
        let e = (x[1] * t).exp();
        r.push(x[0] * e - y);
        j.push(vec![e, x[0] * t * e]);
    }
    (r, j)
}

/// The fit held to x₁² + x₂² ≤ 2, active at the optimum.
fn inside_circle(x: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
    (
        vec![x[0] * x[0] + x[1] * x[1] - 2.0],
        vec![vec![2.0 * x[0], 2.0 * x[1]]],
    )
}

fn solve(
    residuals: Residuals,
    constraints: (Constraints, usize),
    start: &[f64],
    report: Option<f64>,
    hessian: HessianApproximation,
) -> SqpResult {
    let mut problem = LeastSquaresProblem {
        lower: vec![-10.0; start.len()],
        upper: vec![10.0; start.len()],
        residuals,
        constraints: constraints.0,
        constraint_count: constraints.1,
        report,
    };
    let settings = SqpSettings {
        hessian,
        stationarity_tolerance: 1e-8,
        ..SqpSettings::default()
    };
    Sqp::new(settings).solve(&mut problem, start).unwrap()
}

/// Both Hessians reach the same KKT point; the structured one in fewer iterations.
fn compare(what: &str, residuals: Residuals, constraints: (Constraints, usize), start: &[f64]) {
    let structured = solve(
        residuals,
        constraints,
        start,
        Some(1.0),
        HessianApproximation::StructuredGaussNewton,
    );
    let bfgs = solve(
        residuals,
        constraints,
        start,
        Some(1.0),
        HessianApproximation::DampedBfgs,
    );
    println!(
        "{what}: structured {} iterations, {} evaluations; BFGS {} iterations, {} evaluations",
        structured.iterations, structured.evaluations, bfgs.iterations, bfgs.evaluations
    );
    for (name, r) in [("structured", &structured), ("BFGS", &bfgs)] {
        assert!(r.status.is_converged(), "{what}, {name}: {:?}", r.status);
    }
    for (a, b) in structured.x.iter().zip(&bfgs.x) {
        assert!(
            (a - b).abs() < 1e-5,
            "{what}: {:?} against {:?}",
            structured.x,
            bfgs.x
        );
    }
    assert!(
        structured.iterations < bfgs.iterations,
        "{what}: {} iterations structured, {} BFGS",
        structured.iterations,
        bfgs.iterations
    );
}

#[test]
fn rosenbrock_as_least_squares() {
    compare("Rosenbrock", rosenbrock, (unconstrained, 0), &[-1.2, 1.0]);
}

#[test]
fn a_large_residual_fit() {
    compare(
        "exponential fit",
        exponential_fit,
        (unconstrained, 0),
        &[1.0, 0.0],
    );
}

#[test]
fn a_large_residual_fit_on_an_active_constraint() {
    compare(
        "exponential fit in the circle",
        exponential_fit,
        (inside_circle, 1),
        &[1.0, 0.0],
    );
    let r = solve(
        exponential_fit,
        (inside_circle, 1),
        &[1.0, 0.0],
        Some(1.0),
        HessianApproximation::StructuredGaussNewton,
    );
    let (c, _) = inside_circle(&r.x);
    assert!(c[0].abs() < 1e-7, "the circle is active: {c:?}");
}

/// Residuals that do not make the objective (scaled by 1.1) are not used: the run is the
/// BFGS run, bit for bit, as is one that gives none.
#[test]
fn residuals_that_do_not_make_the_objective_are_ignored() {
    let bfgs = solve(
        exponential_fit,
        (inside_circle, 1),
        &[1.0, 0.0],
        None,
        HessianApproximation::StructuredGaussNewton,
    );
    let wrong = solve(
        exponential_fit,
        (inside_circle, 1),
        &[1.0, 0.0],
        Some(1.1),
        HessianApproximation::StructuredGaussNewton,
    );
    let asked = solve(
        exponential_fit,
        (inside_circle, 1),
        &[1.0, 0.0],
        Some(1.0),
        HessianApproximation::DampedBfgs,
    );
    for r in [&wrong, &asked] {
        assert_eq!(r.x, bfgs.x);
        assert_eq!(r.iterations, bfgs.iterations);
    }
}
