//! Gauss–Legendre quadrature on [0, 1].

/// The n-point Gauss–Legendre rule on [0, 1] as (point, weight) pairs, which integrates
/// polynomials of degree 2n − 1 exactly. Points by Newton's method on the Legendre
/// polynomial from the Chebyshev-like first guess; converges to round-off in a few steps.
pub(crate) fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    assert!(n >= 1, "a quadrature rule needs at least one point");
    let mut rule = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut derivative = 0.0;
        for _ in 0..100 {
            // Legendre recurrence for P_n(x) and P_{n−1}(x).
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let (pn, pn1) = if n == 1 { (x, 1.0) } else { (p1, p0) };
            derivative = n as f64 * (x * pn - pn1) / (x * x - 1.0);
            let step = pn / derivative;
            x -= step;
            if step.abs() < 1e-16 {
                break;
            }
        }
        let weight = 2.0 / ((1.0 - x * x) * derivative * derivative);
        rule.push((0.5 * (1.0 - x), 0.5 * weight));
    }
    rule.sort_by(|a, b| a.0.total_cmp(&b.0));
    rule
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_integrate_their_polynomial_degree_exactly() {
        for n in 1..=16 {
            let rule = gauss_legendre(n);
            let total: f64 = rule.iter().map(|(_, w)| w).sum();
            assert!((total - 1.0).abs() < 1e-14, "n = {n}");
            let degree = 2 * n - 1;
            let integral: f64 = rule.iter().map(|(x, w)| w * x.powi(degree as i32)).sum();
            assert!(
                (integral - 1.0 / (degree as f64 + 1.0)).abs() < 1e-14,
                "n = {n}: {integral}"
            );
        }
    }
}
