//! Hyper-dual numbers with many first directions, and the arithmetic the section
//! kinematics are written in.
//!
//! A [`HyperDualLanes<N>`] is x + Σᵢ aᵢ ε₁ᵢ + b ε₂ + Σᵢ cᵢ ε₁ᵢε₂ with ε₁ᵢε₁ⱼ = ε₂² = 0: one
//! evaluation gives a function's derivatives along N first directions and, along one
//! shared second direction, the derivatives of those. N hyper-dual evaluations with the
//! same ε₂ give the same numbers, but repeat the value's and ε₂'s arithmetic N times, and
//! their directions do not sit side by side for the compiler to vectorise. (num-dual's
//! vector duals hold their derivatives in an `Option`, which costs a branch and a copy of
//! the whole number per operation.)
//!
//! [`Kinematic`] is the arithmetic the kinematics need: every number type of num-dual has
//! it, and so has [`HyperDualLanes`].

use std::ops::{Add, Div, Mul, Neg, Sub};

use num_dual::DualNum;

/// The arithmetic of the section kinematics ([`crate::structure::element::section_motion`]
/// and the momenta built on it): field operations, mixed operations with `f64`, and the
/// few functions the kinematics call.
pub(crate) trait Kinematic:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + From<f64>
{
    /// 0.
    fn zero() -> Self;
    /// 1.
    fn one() -> Self;
    /// sin x.
    fn sin(&self) -> Self;
    /// cos x.
    fn cos(&self) -> Self;
    /// √x.
    fn sqrt(&self) -> Self;
    /// 1/x.
    fn recip(&self) -> Self;
}

impl<S: DualNum<Primitive = f64> + Copy> Kinematic for S {
    #[inline(always)]
    fn zero() -> Self {
        Self::from(0.0)
    }
    #[inline(always)]
    fn one() -> Self {
        Self::from(1.0)
    }
    #[inline(always)]
    fn sin(&self) -> Self {
        DualNum::sin(self)
    }
    #[inline(always)]
    fn cos(&self) -> Self {
        DualNum::cos(self)
    }
    #[inline(always)]
    fn sqrt(&self) -> Self {
        DualNum::sqrt(self)
    }
    #[inline(always)]
    fn recip(&self) -> Self {
        DualNum::recip(self)
    }
}

/// A hyper-dual number with `N` first directions ε₁ᵢ and one second direction ε₂.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct HyperDualLanes<const N: usize> {
    /// The value.
    pub re: f64,
    /// The derivatives along the first directions.
    pub eps1: [f64; N],
    /// The derivative along the second direction.
    pub eps2: f64,
    /// The second direction's derivatives of the first directions' derivatives.
    pub eps1eps2: [f64; N],
}

impl<const N: usize> HyperDualLanes<N> {
    /// A constant.
    #[inline(always)]
    pub(crate) fn constant(re: f64) -> Self {
        HyperDualLanes {
            re,
            eps1: [0.0; N],
            eps2: 0.0,
            eps1eps2: [0.0; N],
        }
    }

    /// x + ε₁ₗ + r ε₂: the variable of first direction `lane` (none if `lane` ≥ N), at
    /// value x and rate r along the second direction.
    #[inline(always)]
    pub(crate) fn variable(x: f64, lane: usize, r: f64) -> Self {
        let mut out = Self::constant(x);
        if let Some(e) = out.eps1.get_mut(lane) {
            *e = 1.0;
        }
        out.eps2 = r;
        out
    }

    /// f(x) from f(re), f′(re) and f″(re).
    #[inline(always)]
    fn chain_rule(&self, f0: f64, f1: f64, f2: f64) -> Self {
        HyperDualLanes {
            re: f0,
            eps1: self.eps1.map(|a| f1 * a),
            eps2: f1 * self.eps2,
            eps1eps2: std::array::from_fn(|i| {
                f1 * self.eps1eps2[i] + f2 * self.eps1[i] * self.eps2
            }),
        }
    }
}

impl<const N: usize> From<f64> for HyperDualLanes<N> {
    #[inline(always)]
    fn from(re: f64) -> Self {
        Self::constant(re)
    }
}

impl<const N: usize> Add for HyperDualLanes<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        HyperDualLanes {
            re: self.re + o.re,
            eps1: std::array::from_fn(|i| self.eps1[i] + o.eps1[i]),
            eps2: self.eps2 + o.eps2,
            eps1eps2: std::array::from_fn(|i| self.eps1eps2[i] + o.eps1eps2[i]),
        }
    }
}

impl<const N: usize> Sub for HyperDualLanes<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        HyperDualLanes {
            re: self.re - o.re,
            eps1: std::array::from_fn(|i| self.eps1[i] - o.eps1[i]),
            eps2: self.eps2 - o.eps2,
            eps1eps2: std::array::from_fn(|i| self.eps1eps2[i] - o.eps1eps2[i]),
        }
    }
}

impl<const N: usize> Mul for HyperDualLanes<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        HyperDualLanes {
            re: self.re * o.re,
            eps1: std::array::from_fn(|i| self.re * o.eps1[i] + self.eps1[i] * o.re),
            eps2: self.re * o.eps2 + self.eps2 * o.re,
            eps1eps2: std::array::from_fn(|i| {
                self.re * o.eps1eps2[i]
                    + self.eps1[i] * o.eps2
                    + self.eps2 * o.eps1[i]
                    + self.eps1eps2[i] * o.re
            }),
        }
    }
}

impl<const N: usize> Div for HyperDualLanes<N> {
    type Output = Self;
    #[allow(clippy::suspicious_arithmetic_impl)]
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self * o.recip()
    }
}

impl<const N: usize> Neg for HyperDualLanes<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self * -1.0
    }
}

impl<const N: usize> Add<f64> for HyperDualLanes<N> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, o: f64) -> Self {
        self.re += o;
        self
    }
}

impl<const N: usize> Sub<f64> for HyperDualLanes<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, o: f64) -> Self {
        self.re -= o;
        self
    }
}

impl<const N: usize> Mul<f64> for HyperDualLanes<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        HyperDualLanes {
            re: self.re * o,
            eps1: self.eps1.map(|a| a * o),
            eps2: self.eps2 * o,
            eps1eps2: self.eps1eps2.map(|a| a * o),
        }
    }
}

impl<const N: usize> Div<f64> for HyperDualLanes<N> {
    type Output = Self;
    #[allow(clippy::suspicious_arithmetic_impl)]
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        self * o.recip()
    }
}

impl<const N: usize> Kinematic for HyperDualLanes<N> {
    #[inline(always)]
    fn zero() -> Self {
        Self::constant(0.0)
    }
    #[inline(always)]
    fn one() -> Self {
        Self::constant(1.0)
    }
    #[inline(always)]
    fn sin(&self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain_rule(s, c, -s)
    }
    #[inline(always)]
    fn cos(&self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain_rule(c, -s, -c)
    }
    #[inline(always)]
    fn sqrt(&self) -> Self {
        let s = self.re.sqrt();
        let f1 = 0.5 / s;
        self.chain_rule(s, f1, -0.5 * f1 / self.re)
    }
    #[inline(always)]
    fn recip(&self) -> Self {
        let r = self.re.recip();
        self.chain_rule(r, -r * r, 2.0 * r * r * r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::HyperDual64;

    /// A function of three variables through every operation the type has.
    fn f<S: Kinematic>(x: [S; 3]) -> S {
        let [a, b, c] = x;
        let s = (a * b + c).sin() * (b - a * 2.0).cos() + (a * a + b * b + 1.0).sqrt();
        s / (c * c + 2.0) - (a / b).recip() * 0.5 + (-c) / 3.0 + S::one() - S::zero()
            + S::from(0.25) * a
            - 1.5
    }

    /// Each lane agrees with a hyper-dual evaluation of its own direction to round-off:
    /// the same derivatives by the same rules, in another order of operations.
    #[test]
    fn lanes_equal_one_hyper_dual_evaluation_per_direction() {
        let x = [0.3, -1.2, 0.7];
        let rate = [0.4, 0.9, -0.2];
        let lanes: HyperDualLanes<3> = f(std::array::from_fn(|i| {
            HyperDualLanes::variable(x[i], i, rate[i])
        }));
        for lane in 0..3 {
            let h = f(std::array::from_fn(|i| {
                HyperDual64::new(x[i], if i == lane { 1.0 } else { 0.0 }, rate[i], 0.0)
            }));
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * (1.0 + b.abs());
            assert!(close(lanes.re, h.re), "value");
            assert!(close(lanes.eps2, h.eps2), "second direction");
            assert!(close(lanes.eps1[lane], h.eps1), "lane {lane}");
            assert!(close(lanes.eps1eps2[lane], h.eps1eps2), "lane {lane} rate");
            assert!(
                h.eps1 != 0.0 && h.eps1eps2 != 0.0,
                "a direction the test sees"
            );
        }
    }
}
