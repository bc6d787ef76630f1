//! Finite elements in time over one revolution (Eqs. 10–16 of the paper).
//!
//! One revolution is cut into N_t equal time elements, each a Lagrange polynomial of
//! order k on k + 1 equally spaced nodes. Neighbouring elements share their end node and
//! the last element's end node is the first element's start node, which is the periodic
//! condition (Eq. 14) built into the numbering: N_t·k nodes, each carrying the modal
//! coordinates.

use std::f64::consts::PI;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::quadrature::gauss_legendre;
use crate::structure::element::lagrange;

/// How far a frequency of the time mesh may lie from the harmonic its nodal shape is
/// and still stand for it (relative): the low harmonics of quartic elements are within
/// 0.5% (6 × 4: 1 to 5/rev within 0.5%, 6/rev the first beyond, at 6.19).
pub const MESH_FREQUENCY_TOLERANCE: f64 = 0.01;

/// How close a kept mode may come to a frequency of the time mesh that misrepresents its
/// harmonic before the discrete periodic problem is called resonant there (relative). An
/// optimiser's design with torsion 2 0.64% from such a frequency made the coupled
/// Jacobian nearly singular along torsion 2 (smallest singular value 2e-4, the next 6e-2)
/// and Newton stalled at a residual of 2e-6 (`tests/data/mesh-resonance.json`); designs
/// 1.4% away converged as usual. Nearness alone does no harm where the harmonic is barely
/// forced: the baseline on 6 elements of order 5 has torsion 2 0.05% from the mesh's
/// harmonic 12 and converges to within 0.12% of the 4P loads on 12 elements of order 4. So the
/// resonance is named as the likely cause when Newton fails
/// ([`crate::response::MeshResonance`]), not warned of on a converged solution.
pub const MESH_RESONANCE_BAND: f64 = 0.01;

/// One frequency of the periodic spectrum of the time mesh: a natural frequency of the
/// discrete operator the weak form gives an undamped oscillator, ∫(δṗ ṗ − ω² δp p) dψ,
/// with the harmonic its nodal shape is (the largest of its discrete Fourier
/// coefficients at the equally spaced nodes).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeshFrequency {
    /// The frequency, /rev.
    pub frequency: f64,
    /// The harmonic of its nodal shape, /rev.
    pub harmonic: usize,
}

impl MeshFrequency {
    /// Whether it stands for its harmonic to [`MESH_FREQUENCY_TOLERANCE`]; one that does
    /// not is a frequency at which the discrete problem resonates and the rotor does not.
    pub fn resolves_harmonic(&self) -> bool {
        let n = self.harmonic as f64;
        (self.frequency - n).abs() <= MESH_FREQUENCY_TOLERANCE * n.max(1.0)
    }
}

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

    /// The periodic spectrum of the mesh ([`MeshFrequency`]), lowest first: the
    /// generalised eigenvalues ω² of ∫ṄṄᵀ dψ against ∫NNᵀ dψ over the revolution. The
    /// low ones are the harmonics 0, 1, 1, 2, 2, …; the highest misrepresent theirs by
    /// tens of per cent (6 quartic elements put harmonic 9 at 9.65 and 12.46/rev), so a
    /// mode near one of those is resonant in the discrete problem alone.
    pub fn frequencies(&self) -> Vec<MeshFrequency> {
        let n = self.nodes();
        let (mut mass, mut stiffness) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        for shape in self.quadrature_points() {
            for (a, &i) in shape.nodes.iter().enumerate() {
                for (b, &j) in shape.nodes.iter().enumerate() {
                    mass[(i, j)] += shape.weight * shape.value[a] * shape.value[b];
                    stiffness[(i, j)] += shape.weight * shape.rate[a] * shape.rate[b];
                }
            }
        }
        // The Lagrange mass matrix is positive definite: reduce to a standard symmetric
        // problem through its Cholesky factor L, C = L⁻¹ K L⁻ᵀ, with shapes L⁻ᵀ y.
        let l = mass
            .cholesky()
            .expect("the time elements' mass matrix is positive definite")
            .unpack();
        let l_inv = l
            .clone()
            .try_inverse()
            .expect("a Cholesky factor with a positive diagonal is invertible");
        let c: DMatrix<f64> = &l_inv * stiffness * l_inv.transpose();
        let eigen = nalgebra::SymmetricEigen::new((&c + c.transpose()) * 0.5);
        let shapes = l_inv.transpose() * &eigen.eigenvectors;
        let mut out: Vec<MeshFrequency> = (0..n)
            .map(|k| MeshFrequency {
                frequency: eigen.eigenvalues[k].max(0.0).sqrt(),
                harmonic: dominant_harmonic(shapes.column(k).as_slice()),
            })
            .collect();
        out.sort_by(|a, b| a.frequency.total_cmp(&b.frequency));
        out
    }

    /// The frequency of the mesh nearest `frequency` among those that misrepresent their
    /// harmonic ([`MeshFrequency::resolves_harmonic`]), where it lies within `band`
    /// (relative) of it.
    pub fn resonance_near(&self, frequency: f64, band: f64) -> Option<MeshFrequency> {
        self.frequencies()
            .into_iter()
            .filter(|f| !f.resolves_harmonic())
            .filter(|f| (f.frequency - frequency).abs() <= band * frequency)
            .min_by(|a, b| {
                (a.frequency - frequency)
                    .abs()
                    .total_cmp(&(b.frequency - frequency).abs())
            })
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

/// The harmonic with the largest discrete Fourier coefficient of values at equally
/// spaced azimuths over one revolution.
fn dominant_harmonic(values: &[f64]) -> usize {
    let n = values.len();
    let amplitude = |h: usize| {
        let (c, s) = values
            .iter()
            .enumerate()
            .fold((0.0, 0.0), |(c, s), (k, v)| {
                let psi = 2.0 * PI * (h * k) as f64 / n as f64;
                (c + v * psi.cos(), s + v * psi.sin())
            });
        c.hypot(s)
    };
    (0..=n / 2)
        .max_by(|&a, &b| amplitude(a).total_cmp(&amplitude(b)))
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mesh_spectrum_is_the_harmonics_then_its_own() {
        // The low frequencies of the periodic d²/dψ² are the harmonics 0, 1, 1, 2, 2, …
        // (quartic elements converge as h⁸ in the eigenvalue, so 6 elements give 1 to
        // 5/rev within 0.6%); the top of the spectrum is the mesh's own. The values at 6 × 4
        // are those of the same matrices assembled and solved independently (numpy):
        // 6.022 and 6.189 for harmonic 6, 9.650 and 12.455 for 9, 18.621 for the
        // Nyquist harmonic 12.
        let f = TimeMesh::new(6, 4, 6).frequencies();
        assert_eq!(f.len(), 24);
        assert!(f[0].frequency.abs() < 1e-6 && f[0].harmonic == 0);
        for n in 1..=5 {
            for k in [2 * n - 1, 2 * n] {
                assert_eq!(f[k].harmonic, n);
                assert!(
                    (f[k].frequency - n as f64).abs() < 0.006 * n as f64,
                    "{:?}",
                    f[k]
                );
                assert!(f[k].resolves_harmonic());
            }
        }
        for (k, frequency, harmonic) in [
            (12, 6.189, 6),
            (17, 9.650, 9),
            (18, 12.455, 9),
            (23, 18.621, 12),
        ] {
            assert_eq!(f[k].harmonic, harmonic);
            assert!((f[k].frequency - frequency).abs() < 1e-3, "{:?}", f[k]);
        }
        assert!(!f[18].resolves_harmonic());
        // Torsion 2 of an optimiser's design at 12.536/rev sits 0.65% from 12.455.
        let near = TimeMesh::new(6, 4, 6).resonance_near(12.536, MESH_RESONANCE_BAND);
        assert_eq!(near.map(|f| f.harmonic), Some(9));
        assert!(
            TimeMesh::new(7, 4, 6)
                .resonance_near(12.536, MESH_RESONANCE_BAND)
                .is_none()
        );
        // The baseline's torsion 2 at 13.53/rev is 4% from 14.128 (harmonic 10).
        assert!(
            TimeMesh::new(6, 4, 6)
                .resonance_near(13.53, MESH_RESONANCE_BAND)
                .is_none()
        );
    }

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
