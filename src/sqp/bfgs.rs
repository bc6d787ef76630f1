//! Damped BFGS update of a dense, row-major, symmetric positive definite matrix.

/// Powell's damped BFGS update of `b` (n×n, row-major) with step `s` and gradient change
/// `y`.
///
/// The Lagrangian Hessian is indefinite in general, so plain BFGS would either lose
/// definiteness or have to skip updates; Powell's damping replaces `y` by a convex
/// combination with `B s` that keeps `sᵀr ≥ 0.2 sᵀBs`, which keeps `B` positive definite
/// (Clarabel needs a PSD `P`) while still updating every iteration.
///
/// On the first update the diagonal start D is rescaled by `yᵀD⁻¹y / sᵀy` (Shanno–Phua
/// in the variables where D is the identity) when that is positive, because the start
/// has no information about the curvature scale.
/// Returns false (and leaves `b` untouched) when the step is too small to carry
/// curvature information or the result would not be finite.
pub(crate) fn damped_update(b: &mut [f64], n: usize, s: &[f64], y: &[f64], first: bool) -> bool {
    let s_norm2: f64 = s.iter().map(|v| v * v).sum();
    if s_norm2.is_nan() || s_norm2 <= 1e-300 {
        return false;
    }
    if first {
        let sy: f64 = dot(s, y);
        let yy: f64 = (0..n).map(|i| y[i] * y[i] / b[i * n + i]).sum();
        if sy > 0.0 && yy > 0.0 {
            // Bounded so that a wildly scaled first step cannot wreck the start.
            let gamma = (yy / sy).clamp(1e-6, 1e6);
            for i in 0..n {
                let diagonal = b[i * n + i];
                for j in 0..n {
                    b[i * n + j] = if i == j { gamma * diagonal } else { 0.0 };
                }
            }
        }
    }
    let bs = mat_vec(b, n, s);
    let sbs = dot(s, &bs);
    if !sbs.is_finite() || sbs <= 0.0 {
        return false;
    }
    let sy = dot(s, y);
    let theta = if sy >= 0.2 * sbs {
        1.0
    } else {
        0.8 * sbs / (sbs - sy)
    };
    let r: Vec<f64> = y
        .iter()
        .zip(&bs)
        .map(|(yi, bsi)| theta * yi + (1.0 - theta) * bsi)
        .collect();
    let sr = dot(s, &r);
    if !sr.is_finite() || sr <= 0.0 {
        return false;
    }
    let mut updated = b.to_vec();
    for i in 0..n {
        for j in 0..n {
            updated[i * n + j] += r[i] * r[j] / sr - bs[i] * bs[j] / sbs;
        }
    }
    // Rounding makes the formula very slightly asymmetric; Clarabel reads only the upper
    // triangle, so mirror it to keep what we store equal to what the QP sees.
    for i in 0..n {
        for j in (i + 1)..n {
            updated[j * n + i] = updated[i * n + j];
        }
    }
    if updated.iter().all(|v| v.is_finite()) {
        b.copy_from_slice(&updated);
        true
    } else {
        false
    }
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

pub(crate) fn mat_vec(a: &[f64], n: usize, v: &[f64]) -> Vec<f64> {
    (0..n).map(|i| dot(&a[i * n..(i + 1) * n], v)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn update_satisfies_secant_when_curvature_positive() {
        let n = 2;
        let mut b = vec![1.0, 0.0, 0.0, 1.0];
        let s = [0.1, -0.2];
        let y = [0.3, -0.1];
        assert!(damped_update(&mut b, n, &s, &y, false));
        let bs = mat_vec(&b, n, &s);
        assert!((bs[0] - y[0]).abs() < 1e-12 && (bs[1] - y[1]).abs() < 1e-12);
    }

    #[test]
    fn damping_keeps_positive_definite_on_negative_curvature() {
        let n = 2;
        let mut b = vec![1.0, 0.0, 0.0, 1.0];
        let s = [1.0, 0.0];
        let y = [-1.0, 0.0];
        assert!(damped_update(&mut b, n, &s, &y, false));
        let det = b[0] * b[3] - b[1] * b[2];
        assert!(b[0] > 0.0 && det > 0.0);
    }
}
