//! Finite elements in time over one revolution (Eqs. 10–16 of the paper).
//!
//! One revolution is cut into N_t equal time elements, each a Lagrange polynomial of
//! order k on k + 1 equally spaced nodes. Neighbouring elements share their end node and
//! the last element's end node is the first element's start node, which is the periodic
//! condition (Eq. 14) built into the numbering: N_t·k nodes, each carrying the modal
//! coordinates.

use std::f64::consts::PI;

use crate::quadrature::gauss_legendre;
use crate::structure::element::lagrange;

/// The time mesh.
#[derive(Debug, Clone)]
pub struct TimeMesh {
    /// Number of time elements N_t.
    pub elements: usize,
    /// Lagrange order k.
    pub order: usize,
    /// Quadrature of the weak form in each element, (ξ, weight) on [0, 1].
    pub quadrature: Vec<(f64, f64)>,
}

/// Shape functions of a time element at one point.
#[derive(Debug, Clone)]
pub struct TimeShape {
    /// Global node of each local node.
    pub nodes: Vec<usize>,
    /// N_i at the point.
    pub value: Vec<f64>,
    /// dN_i/dψ at the point.
    pub rate: Vec<f64>,
    /// Azimuth ψ of the point.
    pub psi: f64,
    /// Quadrature weight in ψ (the rule's weight times the element length).
    pub weight: f64,
}

impl TimeMesh {
    /// A mesh of `elements` elements of order `order`, with `points` Gauss points each.
    pub fn new(elements: usize, order: usize, points: usize) -> Self {
        TimeMesh {
            elements,
            order,
            quadrature: gauss_legendre(points),
        }
    }

    /// Number of distinct time nodes (the periodic condition removes one per element).
    pub fn nodes(&self) -> usize {
        self.elements * self.order
    }

    /// Length of one element in ψ.
    pub fn element_length(&self) -> f64 {
        2.0 * PI / self.elements as f64
    }

    /// Azimuth of a global node.
    #[cfg(test)]
    pub(crate) fn node_azimuth(&self, node: usize) -> f64 {
        self.element_length() * node as f64 / self.order as f64
    }

    /// Shape functions of element `element` at local coordinate ξ with weight `weight`.
    pub(crate) fn shape(&self, element: usize, xi: f64, weight: f64) -> TimeShape {
        let k = self.order;
        let local: Vec<f64> = (0..=k).map(|i| i as f64 / k as f64).collect();
        let h = self.element_length();
        let (value, rate): (Vec<f64>, Vec<f64>) = (0..=k)
            .map(|i| {
                let (v, d) = lagrange(&local, i, xi);
                (v, d / h)
            })
            .unzip();
        TimeShape {
            nodes: (0..=k).map(|i| (element * k + i) % self.nodes()).collect(),
            value,
            rate,
            psi: h * (element as f64 + xi),
            weight: weight * h,
        }
    }

    /// The shape functions at every quadrature point of the weak form, element by element.
    pub(crate) fn quadrature_points(&self) -> Vec<TimeShape> {
        self.points_with(&self.quadrature)
    }

    /// The shape functions at the points of another rule in every element.
    pub(crate) fn points_with(&self, rule: &[(f64, f64)]) -> Vec<TimeShape> {
        (0..self.elements)
            .flat_map(|e| rule.iter().map(move |&(xi, w)| (e, xi, w)))
            .map(|(e, xi, w)| self.shape(e, xi, w))
            .collect()
    }

    /// The element and local coordinate of azimuth ψ (taken modulo 2π).
    pub(crate) fn locate(&self, psi: f64) -> (usize, f64) {
        let t = psi.rem_euclid(2.0 * PI) / self.element_length();
        let element = (t.floor() as usize).min(self.elements - 1);
        (element, t - element as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shape_functions_reproduce_a_periodic_polynomial_interpolant() {
        // Interpolate sin ψ at the nodes and check value and rate against it within the
        // interpolation error of 6 quartic elements.
        let mesh = TimeMesh::new(6, 4, 6);
        let nodal: Vec<f64> = (0..mesh.nodes())
            .map(|n| mesh.node_azimuth(n).sin())
            .collect();
        for point in mesh.quadrature_points() {
            let value: f64 = point
                .nodes
                .iter()
                .zip(&point.value)
                .map(|(&n, v)| nodal[n] * v)
                .sum();
            let rate: f64 = point
                .nodes
                .iter()
                .zip(&point.rate)
                .map(|(&n, v)| nodal[n] * v)
                .sum();
            assert!((value - point.psi.sin()).abs() < 1e-4);
            assert!((rate - point.psi.cos()).abs() < 1e-3);
        }
        let total: f64 = mesh.quadrature_points().iter().map(|p| p.weight).sum();
        assert!((total - 2.0 * PI).abs() < 1e-13);
    }
}
