//! The blade's equations of motion linearised about the periodic solution at one
//! azimuth, controls and inflow held (what the Floquet stability integrates), and that
//! linearisation's exact total derivative along a design variable.

use nalgebra::{DMatrix, DVector};
use num_dual::{Dual64, HyperDual64};

use super::{DesignTangent, ForwardFlight, SpatialPoint, map_point};
use crate::flight::{TRIM_VARIABLES, Trim};
use crate::linalg::Factorised;

/// The linearised equations of motion at one azimuth ([`ForwardFlight::linearisation`]).
pub(crate) struct Linearisation {
    /// Azimuth ψ.
    pub psi: f64,
    /// A(ψ), 2m × 2m, for the state (δp, δṗ).
    pub a: DMatrix<f64>,
    /// The solution's accelerations p̈ at ψ.
    pub(super) pddot: DVector<f64>,
    /// The modal mass matrix ∂²L/∂ṗ² at ψ.
    pub(super) mass: Factorised,
}

impl ForwardFlight {
    /// The blade's equations of motion linearised about a periodic solution at azimuth ψ,
    /// controls and inflow held: ẏ = A(ψ) y for y = (δp, δṗ), with
    /// A = [[0, I], [−M⁻¹∂E/∂p, −M⁻¹∂E/∂ṗ]], M = ∂²L/∂ṗ² and E the equations of motion's
    /// residual at the solution's accelerations. The derivatives of E come from one dual
    /// evaluation per direction, without any Hessian of the Lagrangian.
    pub fn linearised(&self, nodal: &DMatrix<f64>, trim: &Trim, psi: f64) -> DMatrix<f64> {
        self.linearisation(nodal, trim, psi).a
    }

    /// [`Self::linearised`] with the accelerations and the factorised modal mass matrix
    /// that its design derivative needs.
    pub(crate) fn linearisation(
        &self,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        psi: f64,
    ) -> Linearisation {
        assert!(!self.unsteady, "{}", super::UNSTEADY_LIFT_NOT_IN_STABILITY);
        let m = self.modes_kept();
        let (p, pdot) = self.state_at(nodal, psi);
        let t = trim.to_array();
        let (pddot, mass) =
            self.acceleration_with(&self.points, &p, &pdot, &t, psi, &[], &mut |_, _| {});
        let mass = Factorised::new(&mass).expect("the modal mass matrix is finite");
        let lifted: Vec<SpatialPoint<Dual64>> = self
            .points
            .iter()
            .map(|q| map_point(q, Dual64::from))
            .collect();
        let trim_d = t.map(Dual64::from);
        let held = pddot.map(Dual64::from);
        let mut a = DMatrix::zeros(2 * m, 2 * m);
        for i in 0..m {
            a[(i, m + i)] = 1.0;
        }
        for k in 0..2 * m {
            let p_d = DVector::from_fn(m, |j, _| Dual64::new(p[j], if k == j { 1.0 } else { 0.0 }));
            let v_d = DVector::from_fn(m, |j, _| {
                Dual64::new(pdot[j], if k == m + j { 1.0 } else { 0.0 })
            });
            let e = self.motion_equation_with(&lifted, (&p_d, &v_d, &held), &trim_d, psi, &[]);
            let column = mass
                .solve(&e.map(|x| -x.eps))
                .expect("the modal mass matrix is positive definite");
            for i in 0..m {
                a[(m + i, k)] = column[i];
            }
        }
        Linearisation {
            psi,
            a,
            pddot,
            mass,
        }
    }

    /// The total derivative of A(ψ) along a design variable: through the model's data (the
    /// design tangent) and through the periodic solution and trim (`d_state`, nodal values
    /// node by node then the trim, as from the direct solve), exactly: δA's columns,
    /// [`Self::linearised_derivative_along`] the unit vectors.
    pub(crate) fn linearised_derivative(
        &self,
        tangent: &DesignTangent,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        d_state: &DVector<f64>,
        at: &Linearisation,
    ) -> DMatrix<f64> {
        let n = 2 * self.modes_kept();
        let units: Vec<DVector<f64>> = (0..n)
            .map(|k| DVector::from_fn(n, |j, _| unit(k, j)))
            .collect();
        let columns = self.linearised_derivative_along(tangent, nodal, trim, d_state, at, &units);
        DMatrix::from_columns(&columns)
    }

    /// δA v for each of `directions` (state vectors v = (δp, δṗ)), δA the total
    /// derivative of A(ψ) along a design variable as in [`Self::linearised_derivative`]:
    /// one hyper-dual evaluation per direction, so that where only a few products are
    /// needed (an eigenvalue's derivative yᴴ δA x in hover) the whole of δA is not.
    ///
    /// A's lower block times v is a = −M⁻¹ ∂E/∂y v. Since E is linear in p̈, the residual
    /// evaluated at y + ε₁v + ε₂δy and p̈ + ε₁a + ε₂δp̈ (hyper-dual numbers, ε₂ also
    /// carrying the design tangent) has a zero ε₁ part, and its ε₁ε₂ part is
    /// δ(∂E/∂y) v + δM a, so δA v = −M⁻¹ (ε₁ε₂ part) below and 0 above: the change of M
    /// and of the accelerations (δp̈ = −M⁻¹δE, one dual evaluation) are in without any
    /// Hessian.
    pub(crate) fn linearised_derivative_along(
        &self,
        tangent: &DesignTangent,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        d_state: &DVector<f64>,
        at: &Linearisation,
        directions: &[DVector<f64>],
    ) -> Vec<DVector<f64>> {
        let m = self.modes_kept();
        let n_resp = self.mesh.nodes() * m;
        let psi = at.psi;
        let nodal = DMatrix::from_fn(nodal.nrows(), m, |i, j| {
            Dual64::new(nodal[(i, j)], d_state[i * m + j])
        });
        let (e, xi) = self.mesh.locate(psi);
        let (p, pdot) = self.modal_state(&nodal, &self.mesh.shape(e, xi, 0.0));
        let t = trim.to_array();
        let trim: [Dual64; TRIM_VARIABLES] =
            std::array::from_fn(|k| Dual64::new(t[k], d_state[n_resp + k]));
        let held = at.pddot.map(Dual64::from);
        let e = self.motion_equation_with(&tangent.points, (&p, &pdot, &held), &trim, psi, &[]);
        let d_pddot = at
            .mass
            .solve(&e.map(|x| -x.eps))
            .expect("the modal mass matrix is positive definite");
        // ε₁ along the state direction, ε₂ along the design.
        let hyper = |d: Dual64, eps1: f64| HyperDual64::new(d.re, eps1, d.eps, 0.0);
        let points: Vec<SpatialPoint<HyperDual64>> = tangent
            .points
            .iter()
            .map(|q| map_point(q, |d| hyper(d, 0.0)))
            .collect();
        let trim = trim.map(|d| hyper(d, 0.0));
        directions
            .iter()
            .map(|v| {
                let p_h = DVector::from_fn(m, |j, _| hyper(p[j], v[j]));
                let v_h = DVector::from_fn(m, |j, _| hyper(pdot[j], v[m + j]));
                let a_h = DVector::from_fn(m, |j, _| {
                    let along: f64 = (0..2 * m).map(|k| at.a[(m + j, k)] * v[k]).sum();
                    hyper(Dual64::new(at.pddot[j], d_pddot[j]), along)
                });
                let e = self.motion_equation_with(&points, (&p_h, &v_h, &a_h), &trim, psi, &[]);
                let lower = at
                    .mass
                    .solve(&e.map(|x| -x.eps1eps2))
                    .expect("the modal mass matrix is positive definite");
                DVector::from_fn(2 * m, |i, _| if i < m { 0.0 } else { lower[i - m] })
            })
            .collect()
    }
}

fn unit(k: usize, j: usize) -> f64 {
    if k == j { 1.0 } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use nalgebra::DMatrix;

    use super::super::Body;
    use crate::flight;
    use crate::problem::Problem;
    use crate::response::ForwardFlight;

    /// The forward-flight response's inertia is the structure's modes' with either
    /// setting of `discretisation.rotary_inertia`: with the air taken away, the equations
    /// of motion linearised at rest at the stretched equilibrium and the reference pitch
    /// (in hover, the cyclic at zero) have the kept modes' frequencies once their
    /// gyroscopic (velocity) block, which the modes' eigenproblem has no counterpart of, is
    /// set aside. The two share no code for this: the modes come from the element
    /// matrices' eigenproblem, the linearisation from dual-number passes through the
    /// response's densities in modal coordinates, with its own foreshortening kinematics.
    /// Without the bending rotary inertia they agree to 1e-8 (observed 3e-10: the modes'
    /// eigensolver and the dual passes' round-off), gyroscopic block or not (nothing
    /// couples at rest: the axial modes are left out here). Taking the bending rotary
    /// inertia out lowers lag 2 by 1.0% and lag 3 by 2.4% (tests/model_options.rs): a
    /// response that kept the full section inertia while the modes left it out would miss
    /// them by that much, a million times the tolerance.
    ///
    /// With the bending rotary inertia the first lag and flap modes differ by up to 2.5e-5
    /// (observed; the other modes by 1e-6 and less), a difference between the modes'
    /// eigenproblem and the response's linearisation in the slope terms of the rotary
    /// inertia that the default model has always had and that this test does not chase;
    /// held to 5e-5. Its gyroscopic block then moves the frequencies by up to 2.4e-4
    /// (torsion 1: the rotary inertia couples the bending slopes' rates with the twist
    /// rate), held to 3e-4.
    #[test]
    fn at_rest_in_vacuum_the_response_has_the_modes_frequencies() {
        let frequencies = |a: &DMatrix<f64>| {
            let mut out: Vec<f64> = a
                .complex_eigenvalues()
                .iter()
                .filter(|l| l.im > 0.0)
                .map(|l| l.im)
                .collect();
            out.sort_by(f64::total_cmp);
            out
        };
        for rotary_inertia in [true, false] {
            let mut problem = Problem::from_json(
                include_str!("../../problems/lim-chopra-baseline.json"),
                "problems/lim-chopra-baseline.json",
            )
            .unwrap();
            problem.flight.advance_ratio = 0.0;
            problem.discretisation.rotary_inertia = rotary_inertia;
            (
                problem.discretisation.modes.flap,
                problem.discretisation.modes.lag,
            ) = (3, 3);
            problem.discretisation.modes.axial = 0;
            let mut model = ForwardFlight::new(&problem).unwrap();
            for point in &mut model.points {
                if let Body::Section(_, airfoil) = &mut point.body {
                    *airfoil = None;
                }
            }
            let m = model.modes_kept();
            let mut trim = flight::rigid_trim(&model.flight);
            (trim.theta_75, trim.theta_1c, trim.theta_1s) =
                (flight::reference_pitch(&problem), 0.0, 0.0);
            let at_rest = DMatrix::zeros(model.mesh.nodes(), m);
            let a = model.linearised(&at_rest, &trim, 0.0);
            let mut undamped = a.clone();
            undamped.view_mut((m, m), (m, m)).fill(0.0);
            let mut modes: Vec<(f64, String)> = model
                .modes
                .kept
                .iter()
                .map(|&k| {
                    let mode = &model.modes.all[k];
                    let name = crate::modes::mode_name(mode.kind, mode.kind_index);
                    (mode.frequency_per_rev, name)
                })
                .collect();
            modes.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (ours, gyroscopic) = (frequencies(&undamped), frequencies(&a));
            assert_eq!(ours.len(), modes.len(), "rotary inertia {rotary_inertia}");
            for ((got, with_gyroscopic), (expected, name)) in
                ours.iter().zip(&gyroscopic).zip(&modes)
            {
                let agree = if rotary_inertia { 5e-5 } else { 1e-8 };
                assert!(
                    (got / expected - 1.0).abs() <= agree,
                    "rotary inertia {rotary_inertia}, {name}: {got} /rev against the modes' \
                     {expected}"
                );
                let moved = (with_gyroscopic / got - 1.0).abs();
                let most = if rotary_inertia { 3e-4 } else { 1e-8 };
                assert!(
                    moved <= most,
                    "rotary inertia {rotary_inertia}, {name}: the gyroscopic block moves it by {moved:e}"
                );
            }
        }
    }
}
