//! The number types the model is evaluated in, and vector dual numbers seeded one
//! direction per variable, which give a Jacobian in one evaluation.

use nalgebra::SMatrix;
use num_dual::{DualNum, DualSVec64, DualVec};

/// Number types the model can be evaluated in.
pub trait Real: DualNum<Primitive = f64> + Copy + nalgebra::RealField {}

impl<T: DualNum<Primitive = f64> + Copy + nalgebra::RealField> Real for T {}

/// Each value a vector dual number seeded in its own direction: a Jacobian in `N`
/// variables by one evaluation.
pub(super) fn seeded<const N: usize>(values: [f64; N]) -> [DualSVec64<N>; N] {
    std::array::from_fn(|i| {
        DualVec::new(
            values[i],
            num_dual::Derivative::derivative_generic(nalgebra::Const::<N>, nalgebra::U1, i),
        )
    })
}

/// The derivative part of a vector dual number (zeros where it carries none).
pub(super) fn derivatives<const N: usize>(x: &DualSVec64<N>) -> [f64; N] {
    x.eps
        .0
        .as_ref()
        .map_or([0.0; N], |e| std::array::from_fn(|j| e[j]))
}

/// The Jacobian of outputs evaluated on [`seeded`] variables: row i is output i's
/// [`derivatives`].
pub(super) fn jacobian<const R: usize, const N: usize>(
    out: &[DualSVec64<N>; R],
) -> SMatrix<f64, R, N> {
    let rows = out.each_ref().map(derivatives);
    SMatrix::from_fn(|i, j| rows[i][j])
}
