//! The coupled residual's partial derivatives along the design variables at fixed state,
//! from the weak form's field forces and Jacobians kept at the last Newton Jacobian:
//! each variable costs products with the kept matrices at every point, the trim rows
//! from the mean hub loads' linearisation ([`super::mean_loads`]).

use nalgebra::{DVector, SMatrix};
use num_dual::Dual64;

use super::mean_loads::MeanLinearisation;
use super::{
    FieldsAlong, KineticBases, PlainFields, PointData, StateAlong, add_product, point_data,
};
use crate::flight::TRIM_VARIABLES;
use crate::response::trim::trim_equations;
use crate::response::{DesignTangent, ForwardFlight, Solution, hub_loads, map_point};
use crate::structure::element::FIELDS;

/// What [`ForwardFlight::residual_partials_kept`] needs besides the solution, computed
/// once for all design variables: the kinetic energy's gradients per unit mass moment at every spatial point of every
/// time point of the weak form (a variable's change of a section's mass moments changes
/// its kinetic gradient by these) and the trim equations' mean hub loads linearised.
pub struct WeakFormLinearisation {
    bases: Vec<Vec<KineticBases>>,
    plain: Vec<Vec<PlainFields>>,
    /// The pitch and pitch rate at each point.
    pitch: Vec<Vec<(f64, f64)>>,
    mean: MeanLinearisation,
    /// The trim equations' derivatives in the mean hub loads.
    trim_jacobian: SMatrix<f64, TRIM_VARIABLES, 12>,
}

impl ForwardFlight {
    /// The weak form's `WeakFormLinearisation` at a solution.
    pub fn weak_form_linearisation(&self, solution: &Solution) -> WeakFormLinearisation {
        let t = solution.trim.to_array();
        let m = solution.nodal.ncols();
        let lifted: Vec<PointData> = self
            .points
            .iter()
            .map(|q| PointData::new(&map_point(q, Dual64::from)))
            .collect();
        let mut fields = FieldsAlong::new(m);
        let zero = vec![0.0; m];
        let (mut bases, mut plain, mut pitch) = (Vec::new(), Vec::new(), Vec::new());
        for shape in self.mesh.quadrature_points() {
            let (p, pdot) = self.modal_state(&solution.nodal, &shape);
            let state = StateAlong {
                p: p.as_slice(),
                pdot: pdot.as_slice(),
                pddot: &zero,
                change: None,
            };
            let (mut b, mut f, mut l) = (Vec::new(), Vec::new(), Vec::new());
            for (point, data) in self.points.iter().zip(&lifted) {
                fields.fill_plain(data, &state);
                let locals = self.locals_at(&t, point.x, shape.psi);
                let station = self.station(point, locals[0], locals[1]);
                b.push(self.kinetic_bases_at(point, &fields.f, &station));
                f.push(fields.plain());
                l.push((locals[0], locals[1]));
            }
            bases.push(b);
            plain.push(f);
            pitch.push(l);
        }
        let loads = &self.converged_system(solution).weak_form.loads;
        let mean = self.mean_linearisation(&solution.nodal, &solution.trim, loads);
        let (mean_loads, _) = hub_loads::mean_hub_loads(self, loads);
        let (_, trim_jacobian) = trim_equations(&self.flight, &mean_loads, &solution.trim);
        WeakFormLinearisation {
            bases,
            plain,
            pitch,
            mean,
            trim_jacobian,
        }
    }

    /// The partial derivatives of the coupled residual with respect to design variables at
    /// fixed state, from the weak form's linearisation kept in the solution: equal to
    /// [`Self::residual_partial`] for each, without a pass through the section
    /// kinematics. All variables are taken together, point by point, so that each point's
    /// linearisation is read once.
    pub fn residual_partials_kept(
        &self,
        tangents: &[DesignTangent],
        solution: &Solution,
        linearisation: &WeakFormLinearisation,
    ) -> Vec<DVector<f64>> {
        let nodal = &solution.nodal;
        let m = nodal.ncols();
        let n_resp = self.mesh.nodes() * m;
        let shapes = self.mesh.quadrature_points();
        let (nk, nv) = (shapes.len(), tangents.len());
        let plain: Vec<Vec<Option<usize>>> =
            tangents.iter().map(|t| self.plain_indices(t)).collect();
        let at_plain = self.by_plain_point(&plain);
        let data = point_data(tangents);
        let states: Vec<_> = shapes
            .iter()
            .map(|shape| self.modal_state(nodal, shape))
            .collect();
        let zero = vec![0.0; m];
        let state = |k: usize| StateAlong {
            p: states[k].0.as_slice(),
            pdot: states[k].1.as_slice(),
            pddot: &zero,
            change: None,
        };
        let t = solution.trim.to_array();
        let mut fields = FieldsAlong::new(m);
        // The weak form's terms' changes by time point and variable.
        let mut r_d = vec![vec![0.0; m]; nk * nv];
        let mut r_r = vec![vec![0.0; m]; nk * nv];
        let mut add_point = |fields: &FieldsAlong,
                             (data, w): (&PointData, f64),
                             (g, dg): (&[f64; FIELDS], &[f64; FIELDS]),
                             at: usize| {
            // δ((∂f/∂p)ᵀ g) and δ((∂f/∂ṗ)ᵀ g): the map's change and the forces' change.
            fields.add_displacement_change_transpose(data, g, w, &mut r_d[at]);
            fields.add_displacement_transpose(data, dg, w, &mut r_d[at]);
            fields.add_rate_change_transpose(data, g, w, &mut r_r[at]);
            fields.add_rate_transpose(data, dg, w, &mut r_r[at]);
        };
        for c in 0..self.points.len() {
            for k in 0..nk {
                let kept = &self.converged_system(solution).weak_form.points[k][c];
                let state_k = state(k);
                for (v, tangent) in tangents.iter().enumerate() {
                    let Some(s) = at_plain[v][c] else { continue };
                    let point = &tangent.points[s];
                    fields.fill(&data[v][s], &state_k, Some(&linearisation.plain[k][c]));
                    let mut dg = [0.0; FIELDS];
                    add_product(&mut dg, &kept.jacobian, &fields.df);
                    if data[v][s].moved {
                        let pitch = linearisation.pitch[k][c];
                        let bases = Some(&linearisation.bases[k][c]);
                        self.section_force_change(point, &fields.f, pitch, bases, &mut dg);
                    }
                    let at = (&data[v][s], point.weight);
                    add_point(&fields, at, (&kept.force, &dg), k * nv + v);
                }
            }
        }
        // Points only a design adds: their section change alone.
        for (v, tangent) in tangents.iter().enumerate() {
            for (s, point) in tangent.points.iter().enumerate() {
                if plain[v][s].is_some() || !data[v][s].moved {
                    continue;
                }
                for (k, shape) in shapes.iter().enumerate() {
                    fields.fill(&data[v][s], &state(k), None);
                    let locals = self.locals_at(&t, point.x, shape.psi);
                    let mut dg = [0.0; FIELDS];
                    self.section_force_change(
                        point,
                        &fields.f,
                        (locals[0], locals[1]),
                        None,
                        &mut dg,
                    );
                    let at = (&data[v][s], point.weight);
                    add_point(&fields, at, (&[0.0; FIELDS], &dg), k * nv + v);
                }
            }
        }
        let loads = &self.converged_system(solution).weak_form.loads;
        tangents
            .iter()
            .enumerate()
            .map(|(v, tangent)| {
                let mut r = DVector::zeros(n_resp + TRIM_VARIABLES);
                for (k, shape) in shapes.iter().enumerate() {
                    let (r_d, r_r) = (&r_d[k * nv + v], &r_r[k * nv + v]);
                    for (a, &node) in shape.nodes.iter().enumerate() {
                        for i in 0..m {
                            r[node * m + i] +=
                                (r_d[i] * shape.value[a] + r_r[i] * shape.rate[a]) * shape.weight;
                        }
                    }
                }
                let d_mean = self.mean_loads_partial(
                    tangent,
                    &linearisation.mean,
                    nodal,
                    &solution.trim,
                    loads,
                );
                for i in 0..TRIM_VARIABLES {
                    r[n_resp + i] = (0..6)
                        .map(|j| linearisation.trim_jacobian[(i, j)] * d_mean[j])
                        .sum();
                }
                r
            })
            .collect()
    }
}
