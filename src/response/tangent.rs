//! The design tangents: the model data (modes, stretched equilibrium, sections) with
//! their exact derivatives along each design variable in dual parts, the spatial points
//! built from them by projecting the derivatives in plain numbers.

use nalgebra::{DMatrix, DVector, SMatrix};
use num_dual::Dual64;

use super::{
    Body, DesignTangent, ForwardFlight, SLOPE_ROWS, SpatialPoint, build_points, element_rows,
    shape_times,
};
use crate::modes::{self, ModesError};
use crate::problem::DesignVariable;
use crate::quadrature::gauss_legendre;
use crate::structure::element::{self, DISPLACEMENT_ROWS, ElementModel, MassMoments, field};

/// What the derivative parts of the design tangents' points need from the plain model,
/// computed once for all the design variables: per point, its shape matrix and its slope
/// moments QΦ (empty at the hinge, which nothing foreshortens), and each element's over
/// its whole length.
struct Projections {
    shapes: Vec<SMatrix<f64, 10, { element::ELEMENT_DOFS }>>,
    slope_moments: Vec<DMatrix<f64>>,
    element_slope_moments: Vec<DMatrix<f64>>,
}

impl ForwardFlight {
    /// The model's data with the exact derivative with respect to each design variable in
    /// dual parts: the modes (shapes by the full-basis expansion), the stretched
    /// equilibrium and the element's section.
    pub fn design_tangents(
        &self,
        variables: &[DesignVariable],
    ) -> Result<Vec<DesignTangent>, ModesError> {
        let plain = modes::PlainElements::new(&self.modal_structure, 1.0, &self.modes.matrices);
        // The plain model's points with every non-structural mass, zero or not, so that
        // a tangent that adds one finds its values here too.
        let points = build_points(
            &self.problem,
            &self.elements,
            &self.geometry(),
            &self.basis,
            &self.modes.matrices.equilibrium,
            |_| true,
        );
        let projections = self.projections(&points);
        variables
            .iter()
            .map(|v| self.design_tangent(&plain, &points, &projections, v))
            .collect()
    }

    fn design_tangent(
        &self,
        plain: &modes::PlainElements,
        points: &[SpatialPoint<f64>],
        projections: &Projections,
        variable: &DesignVariable,
    ) -> Result<DesignTangent, ModesError> {
        let property = variable.kind;
        let d = plain.derivatives(variable.element, property);
        let shapes = modes::mode_derivatives(&self.modes, &d)?;
        let d_basis = DMatrix::from_fn(self.basis.nrows(), self.basis.ncols(), |i, j| {
            shapes[j].shape[i]
        });
        let seeded = self.geometry().seeded(variable.element, property);
        Ok(DesignTangent {
            points: self.tangent_points(
                points,
                projections,
                &seeded.elements,
                &d_basis,
                &d.equilibrium,
            ),
            basis: self.basis.zip_map(&d_basis, Dual64::new),
            equilibrium: self
                .modes
                .matrices
                .equilibrium
                .zip_map(&d.equilibrium, Dual64::new),
            frequencies: shapes.iter().map(|s| s.frequency).collect(),
        })
    }

    /// The [`Projections`] of the plain points `plain`.
    fn projections(&self, plain: &[SpatialPoint<f64>]) -> Projections {
        let rule = gauss_legendre(3);
        let locals: Vec<_> = (0..self.elements.len())
            .map(|e| element_rows(&self.modal_structure.dof_map(e), &self.basis))
            .collect();
        // Q Φ with Q = Σ w SᵀS over element e up to ξ = upto, S the slope rows of the
        // shape matrix at the Gauss points of [`build_points`]' slope Gram matrix ΦᵀQΦ.
        let slope_moments = |e: usize, upto: f64| {
            let length = self.elements[e].length;
            let mut total = DMatrix::zeros(element::ELEMENT_DOFS, self.basis.ncols());
            for &(xi, w) in &rule {
                let b = element::shape_matrix(xi * upto, length);
                let slopes =
                    DMatrix::from_fn(2, element::ELEMENT_DOFS, |r, c| b[(SLOPE_ROWS[r], c)]);
                total += slopes.transpose() * (&slopes * &locals[e]) * (w * upto * length);
            }
            total
        };
        Projections {
            shapes: plain
                .iter()
                .map(|p| element::shape_matrix(p.xi, self.elements[p.element].length))
                .collect(),
            slope_moments: plain
                .iter()
                .map(|p| match p.body {
                    Body::Hinge(_) => DMatrix::zeros(0, 0),
                    _ => slope_moments(p.element, p.xi),
                })
                .collect(),
            element_slope_moments: (0..self.elements.len())
                .map(|e| slope_moments(e, 1.0))
                .collect(),
        }
    }

    /// The spatial points of a design tangent, what [`build_points`] gives in dual
    /// numbers for the `seeded` elements, basis Φ + ε dΦ and equilibrium q₀ + ε dq₀: the
    /// values from the plain model's points `plain` (each non-structural mass included),
    /// the derivative parts by the same projections of dΦ and dq₀ in plain numbers (the
    /// foreshortening's, d(ΦᵀQΦ) = (QΦ)ᵀdΦ + dΦᵀ(QΦ), from the slope moments QΦ of
    /// `projections`).
    fn tangent_points(
        &self,
        plain: &[SpatialPoint<f64>],
        projections: &Projections,
        seeded: &[ElementModel<Dual64>],
        d_basis: &DMatrix<f64>,
        d_equilibrium: &DVector<f64>,
    ) -> Vec<SpatialPoint<Dual64>> {
        let m = self.basis.ncols();
        let d_q0 = DMatrix::from_column_slice(d_equilibrium.len(), 1, d_equilibrium.as_slice());
        let locals: Vec<_> = (0..self.elements.len())
            .map(|e| {
                let map = self.modal_structure.dof_map(e);
                (element_rows(&map, d_basis), element_rows(&map, &d_q0))
            })
            .collect();
        let d_gram = |slope_moments: &DMatrix<f64>, e: usize| {
            let cross = slope_moments.tr_mul(&locals[e].0);
            &cross + cross.transpose()
        };
        let mut d_inboard = vec![DMatrix::zeros(m, m)];
        for (e, moments) in projections.element_slope_moments.iter().enumerate() {
            let next = &d_inboard[e] + d_gram(moments, e);
            d_inboard.push(next);
        }
        let dual = |value: &DMatrix<f64>, eps: &DMatrix<f64>| value.zip_map(eps, Dual64::new);
        plain
            .iter()
            .zip(projections.shapes.iter().zip(&projections.slope_moments))
            .filter_map(|(point, (b, slope_moments))| {
                let e = point.element;
                let (d_local, d_local_q0) = &locals[e];
                let pm = seeded[e].point_mass;
                let stretched = |body| {
                    (
                        body,
                        shape_times(b, &DISPLACEMENT_ROWS, d_local_q0),
                        &d_inboard[e] + d_gram(slope_moments, e),
                    )
                };
                let (body, d_base, d_foreshortening) = match &point.body {
                    Body::Section(_, airfoil) => {
                        stretched(Body::Section(seeded[e].section, airfoil.clone()))
                    }
                    Body::Point(_) if pm.mass.re > 0.0 || pm.mass.eps != 0.0 => {
                        stretched(Body::Point(MassMoments::point(pm.mass, pm.offset)))
                    }
                    Body::Point(_) => return None,
                    // At the root, unstretched, and with nothing inboard to foreshorten.
                    Body::Hinge(spring) => (
                        Body::Hinge(*spring),
                        DMatrix::zeros(10, 1),
                        DMatrix::zeros(m, m),
                    ),
                };
                Some(SpatialPoint {
                    weight: point.weight,
                    element: e,
                    xi: point.xi,
                    x: point.x,
                    displacement: dual(
                        &point.displacement,
                        &shape_times(b, &DISPLACEMENT_ROWS, d_local),
                    ),
                    rate: dual(&point.rate, &shape_times(b, &field::WITH_RATE, d_local)),
                    base: std::array::from_fn(|r| Dual64::new(point.base[r], d_base[r])),
                    foreshortening: dual(&point.foreshortening, &d_foreshortening),
                    body,
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use num_dual::Dual64;

    use super::super::{Body, SpatialPoint, build_points, point_key};
    use crate::problem::Problem;
    use crate::response::ForwardFlight;
    use crate::structure::element::MassMoments;

    /// The largest difference between two lists of dual numbers, in value and in
    /// derivative parts, each relative to the largest of its kind.
    fn relative_errors(a: &[Dual64], b: &[Dual64]) -> (f64, f64) {
        let worst = |part: fn(&Dual64) -> f64| {
            let scale = a.iter().chain(b).fold(0.0_f64, |m, x| m.max(part(x).abs()));
            let error = a
                .iter()
                .zip(b)
                .fold(0.0_f64, |m, (x, y)| m.max((part(x) - part(y)).abs()));
            if scale == 0.0 { 0.0 } else { error / scale }
        };
        (worst(|x| x.re), worst(|x| x.eps))
    }

    /// The design tangents' points (the plain points' values, derivative parts projected
    /// in plain numbers) against the generic point builder run in dual numbers on the
    /// tangent's basis and equilibrium, the path they replace. A blade with precone
    /// (so that c.g. offsets move the stretch), offsets, and non-structural masses on
    /// some elements only (so that a zero one adds a point) exercises every case. The two
    /// sum the same terms in different orders: agreement to round-off (observed below 1e-14
    /// of the largest entry of each quantity; 1e-12 leaves a margin).
    #[test]
    fn tangent_points_equal_the_dual_build() {
        let mut problem = Problem::from_json(
            include_str!("../../problems/lim-chopra-baseline.json"),
            "problems/lim-chopra-baseline.json",
        )
        .unwrap();
        problem.rotor.precone_deg = 2.5;
        for (i, e) in problem.blade.elements.iter_mut().enumerate() {
            e.cg_offset = 0.002 - 0.0012 * i as f64;
            e.nsm = if i % 2 == 1 { 0.02 } else { 0.0 };
            e.nsm_offset = 0.003;
        }
        let model = ForwardFlight::new(&problem).unwrap();
        let variables = problem.design_variables();
        let tangents = model.design_tangents(&variables).unwrap();
        let geometry = model.geometry();
        for (v, tangent) in variables.iter().zip(&tangents) {
            let seeded = geometry.seeded(v.element, v.kind);
            let reference = build_points(
                &problem,
                &seeded.elements,
                &geometry,
                &tangent.basis,
                &tangent.equilibrium,
                |pm| pm.mass.re > 0.0 || pm.mass.eps != 0.0,
            );
            assert_eq!(tangent.points.len(), reference.len(), "{v:?}");
            let gather = |points: &[SpatialPoint<Dual64>]| -> Vec<Vec<Dual64>> {
                let mut parts = vec![Vec::new(); 5];
                for p in points {
                    parts[0].extend(p.displacement.iter());
                    parts[1].extend(p.rate.iter());
                    parts[2].extend(p.base.iter());
                    parts[3].extend(p.foreshortening.iter());
                    let mass = |m: MassMoments<Dual64>| [m.mass, m.first, m.chordwise, m.flapwise];
                    match &p.body {
                        Body::Section(s, _) => {
                            let k = s.stiffness_moments();
                            parts[4].extend(mass(s.mass_moments()));
                            parts[4].extend([
                                k.axial,
                                k.axial_offset,
                                k.axial_polar,
                                k.lag,
                                k.flap,
                                k.torsion,
                            ]);
                        }
                        Body::Point(m) => parts[4].extend(mass(*m)),
                        Body::Hinge(_) => {}
                    }
                }
                parts
            };
            for (a, b) in tangent.points.iter().zip(&reference) {
                assert_eq!(point_key(a), point_key(b), "{v:?}");
            }
            let names = ["displacement", "rate", "base", "foreshortening", "body"];
            for ((name, a), b) in names
                .iter()
                .zip(gather(&tangent.points))
                .zip(gather(&reference))
            {
                let (value, derivative) = relative_errors(&a, &b);
                assert!(
                    value <= 1e-12 && derivative <= 1e-12,
                    "{v:?} {name}: value {value:e}, derivative {derivative:e}"
                );
            }
        }
    }
}
