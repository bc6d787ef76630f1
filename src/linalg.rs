//! Dense linear algebra: an LU factorisation kept for several solves (the Newton steps,
//! the sensitivities' direct and adjoint solves, the modal mass matrices), and Gaussian
//! elimination generic over the number type (dual parts carry derivatives through it).

use nalgebra::{DMatrix, DVector};
use num_dual::DualNum;

/// An LU factorisation (partial pivoting) kept for several solves.
pub struct Factorised {
    lu: faer::linalg::solvers::PartialPivLu<f64>,
    n: usize,
}

impl Factorised {
    /// Factorises J; `None` if it has non-finite entries.
    pub fn new(jac: &DMatrix<f64>) -> Option<Self> {
        if !jac.iter().all(|v| v.is_finite()) {
            return None;
        }
        let n = jac.nrows();
        let a = faer::Mat::from_fn(n, n, |i, j| jac[(i, j)]);
        Some(Factorised {
            lu: a.partial_piv_lu(),
            n,
        })
    }

    /// Solves J x = b; `None` if the result is not finite (J singular).
    pub fn solve(&self, b: &DVector<f64>) -> Option<DVector<f64>> {
        use faer::linalg::solvers::Solve;
        let rhs = faer::Mat::from_fn(self.n, 1, |i, _| b[i]);
        let x = self.lu.solve(&rhs);
        let out = DVector::from_fn(self.n, |i, _| x[(i, 0)]);
        out.iter().all(|v| v.is_finite()).then_some(out)
    }

    /// Solves J x = b for each b at once (one pass over the factors for all of them);
    /// `None` if a result is not finite.
    pub(crate) fn solve_many(&self, bs: &[DVector<f64>]) -> Option<Vec<DVector<f64>>> {
        use faer::linalg::solvers::Solve;
        let rhs = faer::Mat::from_fn(self.n, bs.len(), |i, j| bs[j][i]);
        let x = self.lu.solve(&rhs);
        let out: Vec<_> = (0..bs.len())
            .map(|j| DVector::from_fn(self.n, |i, _| x[(i, j)]))
            .collect();
        out.iter()
            .all(|v| v.iter().all(|x| x.is_finite()))
            .then_some(out)
    }

    /// Solves Jᵀ x = b (the adjoint); `None` if the result is not finite.
    pub(crate) fn solve_transpose(&self, b: &DVector<f64>) -> Option<DVector<f64>> {
        use faer::linalg::solvers::SolveCore;
        let mut rhs = faer::Mat::from_fn(self.n, 1, |i, _| b[i]);
        self.lu
            .solve_transpose_in_place_with_conj(faer::Conj::No, rhs.as_mut());
        let out = DVector::from_fn(self.n, |i, _| rhs[(i, 0)]);
        out.iter().all(|v| v.is_finite()).then_some(out)
    }
}

/// An LU factorisation of J by the Schur complement of a block-diagonal part: the
/// unknowns of each of `blocks` couple among themselves only (J restricted to the
/// eliminated unknowns is block diagonal over them), so each block is factorised alone
/// and the rest solved with S = A − Σ B_b D_b⁻¹ C_b. For the Newton steps of a system
/// whose unsteady-lift states are most of the unknowns but couple, state by state, only
/// across the time nodes: the dense factorisation of the whole would cost the cube of
/// their number.
pub(crate) struct SchurFactorised {
    /// The unknowns kept in the Schur complement, in order.
    keep: Vec<usize>,
    /// Each block's unknowns, its factorisation, D_b⁻¹ C_b (block × kept) and B_b
    /// (kept × block).
    blocks: Vec<SchurBlock>,
    schur: Factorised,
    n: usize,
}

struct SchurBlock {
    index: Vec<usize>,
    lu: Factorised,
    d_inv_c: DMatrix<f64>,
    b: DMatrix<f64>,
}

impl SchurFactorised {
    /// Factorises J with the unknowns of `blocks` eliminated block by block; `None` if J
    /// has non-finite entries or a block is singular.
    pub(crate) fn new(jac: &DMatrix<f64>, blocks: &[Vec<usize>]) -> Option<Self> {
        if !jac.iter().all(|v| v.is_finite()) {
            return None;
        }
        let n = jac.nrows();
        let mut eliminated = vec![false; n];
        for block in blocks {
            for &i in block {
                eliminated[i] = true;
            }
        }
        let keep: Vec<usize> = (0..n).filter(|&i| !eliminated[i]).collect();
        let nk = keep.len();
        let mut s = DMatrix::from_fn(nk, nk, |i, j| jac[(keep[i], keep[j])]);
        let mut factored = Vec::with_capacity(blocks.len());
        for block in blocks {
            let nb = block.len();
            let d = DMatrix::from_fn(nb, nb, |i, j| jac[(block[i], block[j])]);
            let lu = Factorised::new(&d)?;
            let c: Vec<DVector<f64>> = (0..nk)
                .map(|j| DVector::from_fn(nb, |i, _| jac[(block[i], keep[j])]))
                .collect();
            let solved = lu.solve_many(&c)?;
            let d_inv_c = DMatrix::from_fn(nb, nk, |i, j| solved[j][i]);
            let b = DMatrix::from_fn(nk, nb, |i, j| jac[(keep[i], block[j])]);
            s.gemm(-1.0, &b, &d_inv_c, 1.0);
            factored.push(SchurBlock {
                index: block.clone(),
                lu,
                d_inv_c,
                b,
            });
        }
        Some(SchurFactorised {
            keep,
            blocks: factored,
            schur: Factorised::new(&s)?,
            n,
        })
    }

    /// Solves J x = b; `None` if the result is not finite (J singular).
    pub(crate) fn solve(&self, rhs: &DVector<f64>) -> Option<DVector<f64>> {
        let mut kept = DVector::from_fn(self.keep.len(), |i, _| rhs[self.keep[i]]);
        let mut partial = Vec::with_capacity(self.blocks.len());
        for block in &self.blocks {
            let r = DVector::from_fn(block.index.len(), |i, _| rhs[block.index[i]]);
            let y = block.lu.solve(&r)?;
            kept.gemv(-1.0, &block.b, &y, 1.0);
            partial.push(y);
        }
        let x_keep = self.schur.solve(&kept)?;
        let mut x = DVector::zeros(self.n);
        for (i, &k) in self.keep.iter().enumerate() {
            x[k] = x_keep[i];
        }
        for (block, mut y) in self.blocks.iter().zip(partial) {
            y.gemv(-1.0, &block.d_inv_c, &x_keep, 1.0);
            for (i, &k) in block.index.iter().enumerate() {
                x[k] = y[i];
            }
        }
        x.iter().all(|v| v.is_finite()).then_some(x)
    }
}

/// Dense Gaussian elimination with partial pivoting, generic over the number type so
/// that dual parts carry exact derivatives through the solve. For the small systems here
/// (the axial dofs), this is cheaper than converting to and from a library type.
pub(crate) fn solve_dense<T: DualNum<Primitive = f64> + Copy>(
    mut a: DMatrix<T>,
    mut b: DVector<T>,
) -> DVector<T> {
    let n = b.len();
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&i, &j| a[(i, col)].re().abs().total_cmp(&a[(j, col)].re().abs()))
            .unwrap();
        a.swap_rows(col, pivot);
        b.swap_rows(col, pivot);
        let diag = a[(col, col)];
        for row in col + 1..n {
            let factor = a[(row, col)] / diag;
            if factor.re() == 0.0 && factor == T::zero() {
                continue;
            }
            for k in col..n {
                let v = a[(col, k)];
                a[(row, k)] -= factor * v;
            }
            let v = b[col];
            b[row] -= factor * v;
        }
    }
    let mut x = DVector::from_element(n, T::zero());
    for row in (0..n).rev() {
        let mut sum = b[row];
        for k in row + 1..n {
            sum -= a[(row, k)] * x[k];
        }
        x[row] = sum / a[(row, row)];
    }
    x
}
