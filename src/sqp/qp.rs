//! The QP subproblem, in scaled variables, handed to Clarabel.
//!
//! The step is solved for in units of the trust radius, d = Δ·p, with the objective
//! divided by σ = Δ·max(1, ‖g‖∞): Clarabel's tolerances are absolute, and without this
//! a small trust region (after rejected steps, or close to the solution) would be of
//! the same size as the interior-point's own residuals, leaving the step and the duals
//! unresolved.
//!
//! Inequality rows that cannot become active anywhere in twice the step box are left
//! out (their duals are zero): divided by a small trust radius their constants would be
//! huge (an inactive constraint at -1 against a radius of 1e-10 is a row bound of 1e10),
//! and Clarabel, whose tolerances are absolute, fails on such rows while the radius
//! shrinks after rejected steps. That was every QP failing at radii below about 1e-10
//! close to an optimum, until the run stopped with the trust region collapsed.
//!
//! Clarabel solves min ½zᵀPz + qᵀz s.t. Az + s = b, s ∈ K. Rows are ordered
//! zero cone (linearised equalities) first, then the nonnegative cone (linearised
//! inequalities, step box, elastic slack signs), so that the duals `z` of the first
//! rows are directly the Lagrange multipliers in the convention
//! ∇f + J_eqᵀμ + J_inᵀλ = 0.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};

/// Linearisation at the current iterate: all matrices row-major, scaled variables.
pub(crate) struct QpData<'a> {
    pub n: usize,
    pub hessian: &'a [f64],
    pub grad: &'a [f64],
    pub jac_eq: &'a [f64],
    pub c_eq: &'a [f64],
    pub jac_in: &'a [f64],
    pub c_in: &'a [f64],
    /// Lower and upper limits on the step: bounds intersected with the trust region.
    pub lower: &'a [f64],
    pub upper: &'a [f64],
}

/// How the QP is posed.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Mode {
    /// Linearised constraints imposed exactly.
    Plain,
    /// Linearised constraints relaxed by nonnegative slacks with this l1 price, which is
    /// always feasible (zero step, slacks equal to the violations).
    Elastic(f64),
}

pub(crate) struct QpSolution {
    pub step: Vec<f64>,
    pub mult_eq: Vec<f64>,
    pub mult_in: Vec<f64>,
}

pub(crate) enum QpOutcome {
    Solved(QpSolution),
    Infeasible,
    Failed,
}

/// Solves the QP with the step measured in units of `radius` (finite and positive).
pub(crate) fn solve(
    data: &QpData<'_>,
    mode: Mode,
    regularisation: f64,
    radius: f64,
    tol: f64,
    max_iter: u32,
) -> QpOutcome {
    let n = data.n;
    let m_eq = data.c_eq.len();
    // The inequality rows kept: those whose linearisation can reach zero within twice
    // the step box.
    let kept: Vec<usize> = (0..data.c_in.len())
        .filter(|&r| {
            let row = &data.jac_in[r * n..(r + 1) * n];
            let reach: f64 = row
                .iter()
                .zip(data.lower.iter().zip(data.upper))
                .map(|(a, (l, h))| (a * l).max(a * h))
                .sum();
            data.c_in[r] + 2.0 * reach >= 0.0 || reach.is_nan()
        })
        .collect();
    let m_in = kept.len();
    let (n_slack, penalty) = match mode {
        Mode::Plain => (0, 0.0),
        Mode::Elastic(p) => (2 * m_eq + m_in, p),
    };
    let nv = n + n_slack;
    let g_max = data.grad.iter().fold(1.0f64, |m, g| m.max(g.abs()));
    let sigma = radius * g_max;
    // In p = d/Δ and τ = slack/(Δ·w): P = Δ²B/σ, q = Δg/σ, slack price Δwν/σ, rows
    // (J p)/w ≤ -c/(Δw), w per row (below).
    let p_scale = radius * radius / sigma;
    let q_scale = radius / sigma;

    // P: upper triangle only — Clarabel silently ignores the lower one.
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..=j {
            let mut v = data.hessian[i * n + j];
            if i == j {
                v += regularisation;
            }
            v *= p_scale;
            if v != 0.0 || i == j {
                pi.push(i);
                pj.push(j);
                pv.push(v);
            }
        }
    }
    let p = CscMatrix::new_from_triplets(nv, nv, pi, pj, pv);

    // Each linearised-constraint row divided by w = max(1, |c|/Δ), its constant's size,
    // and its elastic slacks measured in units of Δ·w: far from feasibility with a small
    // radius, -c/Δ would otherwise be in the thousands against steps p of order 1, and
    // Clarabel stalls (InsufficientProgress) on the elastic QP it is there to solve.
    let weight: Vec<f64> = data
        .c_eq
        .iter()
        .chain(kept.iter().map(|&k| &data.c_in[k]))
        .map(|c| (c.abs() / radius).max(1.0))
        .collect();
    let mut q: Vec<f64> = data.grad.iter().map(|g| g * q_scale).collect();
    if n_slack > 0 {
        for w in &weight[..m_eq] {
            q.extend([penalty * q_scale * w; 2]);
        }
        q.extend(weight[m_eq..].iter().map(|w| penalty * q_scale * w));
    }

    let row_in = m_eq;
    let row_box_up = m_eq + m_in;
    let row_box_lo = row_box_up + n;
    let row_slack = row_box_lo + n;
    let m = row_slack + n_slack;
    let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
    let mut push = |i: usize, j: usize, v: f64| {
        if v != 0.0 {
            ai.push(i);
            aj.push(j);
            av.push(v);
        }
    };
    for (r, w) in weight[..m_eq].iter().enumerate() {
        for j in 0..n {
            push(r, j, data.jac_eq[r * n + j] / w);
        }
    }
    for (r, &k) in kept.iter().enumerate() {
        for j in 0..n {
            push(row_in + r, j, data.jac_in[k * n + j] / weight[m_eq + r]);
        }
    }
    for j in 0..n {
        push(row_box_up + j, j, 1.0);
        push(row_box_lo + j, j, -1.0);
    }
    if n_slack > 0 {
        // Equalities: J d - p + n' = -c; inequalities: J d - t <= -c; all slacks >= 0.
        for r in 0..m_eq {
            let (cp, cn) = (n + 2 * r, n + 2 * r + 1);
            push(r, cp, -1.0);
            push(r, cn, 1.0);
            push(row_slack + 2 * r, cp, -1.0);
            push(row_slack + 2 * r + 1, cn, -1.0);
        }
        for r in 0..m_in {
            let ct = n + 2 * m_eq + r;
            push(row_in + r, ct, -1.0);
            push(row_slack + 2 * m_eq + r, ct, -1.0);
        }
    }
    let a = CscMatrix::new_from_triplets(m, nv, ai, aj, av);

    let mut b = Vec::with_capacity(m);
    b.extend(
        data.c_eq
            .iter()
            .zip(&weight)
            .map(|(c, w)| -c / (radius * w)),
    );
    b.extend(
        kept.iter()
            .zip(&weight[m_eq..])
            .map(|(&k, w)| -data.c_in[k] / (radius * w)),
    );
    b.extend(data.upper.iter().map(|u| u / radius));
    b.extend(data.lower.iter().map(|l| -l / radius));
    b.resize(m, 0.0);

    let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
    if m_eq > 0 {
        cones.push(ZeroConeT(m_eq));
    }
    cones.push(NonnegativeConeT(m - m_eq));

    let settings = DefaultSettings {
        verbose: false,
        max_iter,
        tol_gap_abs: tol,
        tol_gap_rel: tol,
        tol_feas: tol,
        // AlmostSolved is accepted, so its "reduced" tolerances must still give duals
        // good enough for the KKT test; Clarabel's defaults (~1e-4) do not.
        reduced_tol_gap_abs: 1e3 * tol,
        reduced_tol_gap_rel: 1e3 * tol,
        reduced_tol_feas: 1e3 * tol,
        // Presolve would drop rows and shift the dual indices we read back.
        presolve_enable: false,
        max_threads: 1,
        ..DefaultSettings::default()
    };
    let Ok(mut solver) = DefaultSolver::new(&p, &q, &a, &b, &cones, settings) else {
        return QpOutcome::Failed;
    };
    solver.solve();
    let sol = &solver.solution;
    match sol.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let step: Vec<f64> = sol.x[..n].iter().map(|p| p * radius).collect();
            if step.iter().chain(&sol.z).any(|v| !v.is_finite()) {
                return QpOutcome::Failed;
            }
            // Back from the scaled KKT system: z = σ z'' / (Δ w).
            let z_scale = sigma / radius;
            let mut mult_in = vec![0.0; data.c_in.len()];
            for (r, &k) in kept.iter().enumerate() {
                mult_in[k] = sol.z[row_in + r] * z_scale / weight[m_eq + r];
            }
            QpOutcome::Solved(QpSolution {
                step,
                mult_eq: (0..m_eq).map(|r| sol.z[r] * z_scale / weight[r]).collect(),
                mult_in,
            })
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            QpOutcome::Infeasible
        }
        _ => QpOutcome::Failed,
    }
}
