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
