//! The blade's equations of motion linearised about the periodic solution at one
//! azimuth, controls and inflow held (what the Floquet stability integrates), and that
//! linearisation's exact total derivative along a design variable.

use nalgebra::{DMatrix, DVector};
use num_dual::{Dual64, HyperDual64};

use super::dual::Real;
use super::unsteady::{LagState, with_lags};
use super::{Body, DesignTangent, ForwardFlight, SpatialPoint, map_point};
use crate::flight::{TRIM_VARIABLES, Trim};
use crate::linalg::Factorised;

/// The linearised equations of motion at one azimuth ([`ForwardFlight::linearisation`]).
pub(crate) struct Linearisation {
    /// Azimuth ψ.
    pub psi: f64,
    /// A(ψ), for the state (δp, δṗ) (2m), and with unsteady lift the lag states δz after
    /// them ([`ForwardFlight::lag_states`] more).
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
    ///
    /// With unsteady lift y = (δp, δṗ, δz), the lag states in the nodal matrix's column
    /// order: E sees them through the airloads (−M⁻¹∂E/∂z), and their own rows are the
    /// derivatives of their state equations ż = λ(A w_b − z), which the motion drives
    /// through the downwash and the speed. Their own rates ż enter neither.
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
        let m = self.modes_kept();
        let lag_count = self.lag_states();
        let n = 2 * m + lag_count;
        let (e, xi) = self.mesh.locate(psi);
        let shape = self.mesh.shape(e, xi, 0.0);
        let (p, pdot) = self.modal_state(nodal, &shape);
        let lags = self.lag_states_at(nodal, &shape);
        let t = trim.to_array();
        let (pddot, mass) = self.acceleration_at(&p, &pdot, &t, psi, &lags);
        let mass = Factorised::new(&mass).expect("the modal mass matrix is finite");
        let lifted: Vec<SpatialPoint<Dual64>> = self
            .points
            .iter()
            .map(|q| map_point(q, Dual64::from))
            .collect();
        let trim_d = t.map(Dual64::from);
        let held = pddot.map(Dual64::from);
        let mut a = DMatrix::zeros(n, n);
        for i in 0..m {
            a[(i, m + i)] = 1.0;
        }
        for k in 0..n {
            let p_d = DVector::from_fn(m, |j, _| Dual64::new(p[j], unit(k, j)));
            let v_d = DVector::from_fn(m, |j, _| Dual64::new(pdot[j], unit(k, m + j)));
            let lag_d = seeded_lags(&lags, 2 * m, |j| unit(k, j), Dual64::new);
            let e =
                self.motion_equation_with(&lifted, (&p_d, &v_d, &held), &trim_d, psi, &lag_d, None);
            let column = mass
                .solve(&e.map(|x| -x.eps))
                .expect("the modal mass matrix is positive definite");
            for i in 0..m {
                a[(m + i, k)] = column[i];
            }
            for (row, rate) in self.lag_rows(&lifted, &lag_d, (&p_d, &v_d), &trim_d, psi, None) {
                a[(row, k)] = rate.eps;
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
    /// node by node, the lag states' after each node's modal coordinates, then the trim, as
    /// from the direct solve), exactly: δA's columns, [`Self::linearised_derivative_along`]
    /// the unit vectors.
    pub(crate) fn linearised_derivative(
        &self,
        tangent: &DesignTangent,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        d_state: &DVector<f64>,
        at: &Linearisation,
    ) -> DMatrix<f64> {
        let n = at.a.nrows();
        let units: Vec<DVector<f64>> = (0..n)
            .map(|k| DVector::from_fn(n, |j, _| unit(k, j)))
            .collect();
        let columns = self.linearised_derivative_along(tangent, nodal, trim, d_state, at, &units);
        DMatrix::from_columns(&columns)
    }

    /// δA v for each of `directions` (state vectors v = (δp, δṗ), with unsteady lift
    /// (δp, δṗ, δz)), δA the total derivative of A(ψ) along a design variable as in
    /// [`Self::linearised_derivative`]: one hyper-dual evaluation per direction, so that
    /// where only a few products are needed (an eigenvalue's derivative yᴴ δA x in hover)
    /// the whole of δA is not.
    ///
    /// A's lower block times v is a = −M⁻¹ ∂E/∂y v. Since E is linear in p̈, the residual
    /// evaluated at y + ε₁v + ε₂δy and p̈ + ε₁a + ε₂δp̈ (hyper-dual numbers, ε₂ also
    /// carrying the design tangent) has a zero ε₁ part, and its ε₁ε₂ part is
    /// δ(∂E/∂y) v + δM a, so δA v = −M⁻¹ (ε₁ε₂ part) below and 0 above: the change of M
    /// and of the accelerations (δp̈ = −M⁻¹δE, one dual evaluation) are in without any
    /// Hessian. The lag states' rows, ż = λ(A w_b − z), do not see p̈: their ε₁ε₂ part at
    /// the same point is δA v.
    pub(crate) fn linearised_derivative_along(
        &self,
        tangent: &DesignTangent,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        d_state: &DVector<f64>,
        at: &Linearisation,
        directions: &[DVector<f64>],
    ) -> Vec<DVector<f64>> {
        let (m, width) = (self.modes_kept(), self.width());
        let n = at.a.nrows();
        let n_resp = self.mesh.nodes() * width;
        let psi = at.psi;
        let nodal = DMatrix::from_fn(nodal.nrows(), width, |i, j| {
            Dual64::new(nodal[(i, j)], d_state[i * width + j])
        });
        let (e, xi) = self.mesh.locate(psi);
        let shape = self.mesh.shape(e, xi, 0.0);
        let (p, pdot) = self.modal_state(&nodal, &shape);
        let lags = self.lag_states_at(&nodal, &shape);
        let t = trim.to_array();
        let trim: [Dual64; TRIM_VARIABLES] =
            std::array::from_fn(|k| Dual64::new(t[k], d_state[n_resp + k]));
        let held = at.pddot.map(Dual64::from);
        // The Peters–He coefficients move with the design too (their part of d_state,
        // after the trim).
        let inflow: Option<Vec<Dual64>> = self.dynamic_inflow.as_ref().map(|d| {
            let first = n_resp + TRIM_VARIABLES;
            d.coefficients
                .iter()
                .enumerate()
                .map(|(k, &c)| Dual64::new(c, d_state[first + k]))
                .collect()
        });
        let e = self.motion_equation_with(
            &tangent.points,
            (&p, &pdot, &held),
            &trim,
            psi,
            &lags,
            inflow.as_deref(),
        );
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
        let inflow: Option<Vec<HyperDual64>> =
            inflow.map(|c| c.iter().map(|&d| hyper(d, 0.0)).collect());
        directions
            .iter()
            .map(|v| {
                let p_h = DVector::from_fn(m, |j, _| hyper(p[j], v[j]));
                let v_h = DVector::from_fn(m, |j, _| hyper(pdot[j], v[m + j]));
                let lag_h = seeded_lags(&lags, 2 * m, |j| v[j], hyper);
                let a_h = DVector::from_fn(m, |j, _| {
                    let along: f64 = (0..n).map(|k| at.a[(m + j, k)] * v[k]).sum();
                    hyper(Dual64::new(at.pddot[j], d_pddot[j]), along)
                });
                let e = self.motion_equation_with(
                    &points,
                    (&p_h, &v_h, &a_h),
                    &trim,
                    psi,
                    &lag_h,
                    inflow.as_deref(),
                );
                let lower = at
                    .mass
                    .solve(&e.map(|x| -x.eps1eps2))
                    .expect("the modal mass matrix is positive definite");
                let mut out = DVector::zeros(n);
                out.rows_mut(m, m).copy_from(&lower);
                let rows =
                    self.lag_rows(&points, &lag_h, (&p_h, &v_h), &trim, psi, inflow.as_deref());
                for (row, rate) in rows {
                    out[row] = rate.eps1eps2;
                }
                out
            })
            .collect()
    }

    /// The lag states' own equations, ż = λ(A w_b − z), at modal state (p, ṗ) and lag
    /// states `lags`: each state's rate with its row of A.
    fn lag_rows<T: Real>(
        &self,
        points: &[SpatialPoint<T>],
        lags: &[LagState<T>],
        state: (&DVector<T>, &DVector<T>),
        trim: &[T; TRIM_VARIABLES],
        psi: f64,
        inflow: Option<&[T]>,
    ) -> Vec<(usize, T)> {
        let first = 2 * self.modes_kept();
        let mut rows = Vec::with_capacity(lags.len() * 2);
        for (point, lag) in with_lags(points, lags) {
            let (Some((s, lag)), Body::Section(_, Some(airfoil))) = (lag, &point.body) else {
                continue;
            };
            let rates = self.lag_rates_at(point, airfoil, state, trim, psi, lag.z, inflow);
            rows.extend((0..2).map(|i| (first + 2 * s + i, rates[i])));
        }
        rows
    }
}

/// How one blade at azimuth ψ and the Peters–He inflow states move each other, linearised
/// about the periodic solution with the trim held: what couples the blades of the
/// stability analysis through the states ([`crate::stability`]). The states' values
/// α_s(t) are global (fixed frame); a blade at ψ sees the amplitudes
/// a_s = {cos, sin}(r_s ψ) α_s.
pub(crate) struct InflowCoupling {
    /// ∂ẏ/∂α: the blade state's rates per unit of each state's value (rows as A's,
    /// columns the states).
    pub to_blade: DMatrix<f64>,
    /// ∂F/∂y: the span sums F_s = ∫ f_z φ_s dx that force the states, per unit of each
    /// blade state (rows the states, columns as A's).
    pub from_blade: DMatrix<f64>,
    /// ∂F/∂α: the span sums per unit of each state's value, through the inflow the blade
    /// sees (states × states).
    pub from_states: DMatrix<f64>,
}

impl ForwardFlight {
    /// The [`InflowCoupling`] at the azimuth of the linearisation `at` (`None` without
    /// Peters–He inflow). ∂ẏ/∂α by one dual evaluation of the equations of motion (and
    /// the lag states' rows) per state, the state's mean coefficient seeded (its basis
    /// function is 1, so the seed is a unit change of α_s(t)); the span sums' derivatives
    /// from the force summation's ([`Self::blade_loads_at`]).
    pub(crate) fn inflow_coupling(
        &self,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        at: &Linearisation,
    ) -> Option<InflowCoupling> {
        let d = self.dynamic_inflow.as_ref()?;
        let (m, n, states, slots) = (
            self.modes_kept(),
            at.a.nrows(),
            d.states(),
            d.harmonics.len(),
        );
        let psi = at.psi;
        let (e, xi) = self.mesh.locate(psi);
        let shape = self.mesh.shape(e, xi, 0.0);
        let (p, pdot) = self.modal_state(nodal, &shape);
        let lags = self.lag_states_at(nodal, &shape);
        let lifted: Vec<SpatialPoint<Dual64>> = self
            .points
            .iter()
            .map(|q| map_point(q, Dual64::from))
            .collect();
        let trim_d = trim.to_array().map(Dual64::from);
        let (p_d, v_d, held) = (
            p.map(Dual64::from),
            pdot.map(Dual64::from),
            at.pddot.map(Dual64::from),
        );
        let lag_d = seeded_lags(&lags, 2 * m, |_| 0.0, Dual64::new);
        let mut to_blade = DMatrix::zeros(n, states);
        for s in 0..states {
            let coefficients: Vec<Dual64> = d
                .coefficients
                .iter()
                .enumerate()
                .map(|(k, &c)| Dual64::new(c, unit(k, s * slots)))
                .collect();
            let inflow = Some(coefficients.as_slice());
            let e = self.motion_equation_with(
                &lifted,
                (&p_d, &v_d, &held),
                &trim_d,
                psi,
                &lag_d,
                inflow,
            );
            let column = at
                .mass
                .solve(&e.map(|x| -x.eps))
                .expect("the modal mass matrix is positive definite");
            for i in 0..m {
                to_blade[(m + i, s)] = column[i];
            }
            for (row, rate) in self.lag_rows(&lifted, &lag_d, (&p_d, &v_d), &trim_d, psi, inflow) {
                to_blade[(row, s)] = rate.eps;
            }
        }
        let sums = self
            .blade_loads_at(&shape, nodal, trim)
            .inflow
            .expect("Peters–He inflow has span sums");
        let mut from_blade = DMatrix::zeros(states, n);
        from_blade.columns_mut(0, m).copy_from(&sums.forcing_p);
        from_blade.columns_mut(m, m).copy_from(&sums.forcing_pdot);
        for point in 0..sums.forcing_lag.ncols() {
            for i in 0..2 {
                from_blade
                    .column_mut(2 * m + 2 * point + i)
                    .copy_from(&sums.forcing_lag.column(point));
            }
        }
        let trig = d.azimuthal_factors(psi);
        let from_states = DMatrix::from_fn(states, states, |r, c| {
            sums.forcing_amplitudes[(r, c)] * trig[c]
        });
        Some(InflowCoupling {
            to_blade,
            from_blade,
            from_states,
        })
    }
}

/// The lag states `lags` in another number type for a derivative along a direction of
/// the state: state i of point s by `seed(z_i, component)`, the component of A's column
/// `first + 2s + i` that `direction` gives; their rates, which the airloads do not see,
/// with none.
fn seeded_lags<T: Copy, S>(
    lags: &[LagState<T>],
    first: usize,
    direction: impl Fn(usize) -> f64,
    seed: impl Fn(T, f64) -> S,
) -> Vec<LagState<S>> {
    lags.iter()
        .enumerate()
        .map(|(s, l)| LagState {
            z: std::array::from_fn(|i| seed(l.z[i], direction(first + 2 * s + i))),
            rate: l.rate.map(|r| seed(r, 0.0)),
        })
        .collect()
}

fn unit(k: usize, j: usize) -> f64 {
    if k == j { 1.0 } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, DVector};

    use super::super::Body;
    use super::super::unsteady::{LagState, with_lags};
    use crate::flight;
    use crate::problem::Problem;
    use crate::response::ForwardFlight;
    use crate::structure::element;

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

    /// With unsteady lift, A(ψ) for y = (δp, δṗ, δz) against central differences of the
    /// state's rate ẏ = (ṗ, p̈, ż): p̈ from the force summation's accelerations (which solve
    /// the equations of motion for p̈ rather than differentiate their residual at held p̈),
    /// ż from the state equations the Newton residual takes, at μ = 0.3 and a state away
    /// from the solution (every modal coordinate, velocity and lag state nonzero), on
    /// every column. The central difference's truncation error at a step of 1e-6 is of
    /// order 1e-12 of the rate's curvature and its round-off 1e-16 of ẏ over the step,
    /// 1e-10 of it; 1e-6 of each column's largest entry leaves room for both and fails a
    /// lag state seeded into the wrong point or a state equation seen with the wrong sign.
    #[test]
    fn linearisation_with_lag_states_matches_central_differences() {
        let mut problem = Problem::from_json(
            include_str!("../../problems/lim-chopra-baseline.json"),
            "problems/lim-chopra-baseline.json",
        )
        .unwrap();
        problem.airfoil.unsteady_lift = crate::problem::UnsteadyLift::Jones;
        (
            problem.discretisation.modes.flap,
            problem.discretisation.modes.lag,
            problem.discretisation.modes.torsion,
            problem.discretisation.modes.axial,
        ) = (2, 1, 1, 0);
        let model = ForwardFlight::new(&problem).unwrap();
        let (m, width) = (model.modes_kept(), model.width());
        let n = 2 * m + model.lag_states();
        let nodal = DMatrix::from_fn(model.mesh.nodes(), width, |i, j| {
            let scale = if j < m { 0.01 } else { 0.003 };
            scale * ((1 + i) as f64 * 0.7 + j as f64 * 1.3).sin()
        });
        let mut trim = flight::rigid_trim(&model.flight);
        trim.theta_1c += 0.01;
        let psi = 1.3;
        let a = model.linearised(&nodal, &trim, psi);
        assert_eq!((a.nrows(), a.ncols()), (n, n));
        let (e, xi) = model.mesh.locate(psi);
        let shape = model.mesh.shape(e, xi, 0.0);
        let (p, pdot) = model.modal_state(&nodal, &shape);
        let lags = model.lag_states_at(&nodal, &shape);
        let y0: Vec<f64> = p
            .iter()
            .chain(pdot.iter())
            .copied()
            .chain(lags.iter().flat_map(|l| l.z))
            .collect();
        let t = trim.to_array();
        let rate = |y: &[f64]| -> DVector<f64> {
            let p = DVector::from_column_slice(&y[..m]);
            let pdot = DVector::from_column_slice(&y[m..2 * m]);
            let lags: Vec<LagState<f64>> = y[2 * m..]
                .chunks(2)
                .map(|z| LagState {
                    z: [z[0], z[1]],
                    rate: [0.0; 2],
                })
                .collect();
            let (pddot, _) = model.acceleration_at(&p, &pdot, &t, psi, &lags);
            // At zero rates the state equations' residual is −ż.
            let mut zdot = Vec::new();
            for (point, lag) in with_lags(&model.points, &lags) {
                let (Some((_, lag)), Body::Section(_, Some(airfoil))) = (lag, &point.body) else {
                    continue;
                };
                let f = model.field_values(point, &p, &pdot);
                let locals = model.locals_at(&t, point.x, psi);
                let station = model.station(point, locals[0], locals[1]);
                let motion = element::section_motion(&f, &station);
                let air = [locals[2], locals[3], locals[4]];
                zdot.extend(model.lag_residual(airfoil, &motion, &air, &lag).map(|e| -e));
            }
            assert_eq!(zdot.len(), model.lag_states());
            DVector::from_iterator(
                n,
                pdot.iter()
                    .copied()
                    .chain(pddot.iter().copied())
                    .chain(zdot),
            )
        };
        let h = 1e-6;
        for k in 0..n {
            let shifted = |d: f64| {
                let mut y = y0.clone();
                y[k] += d;
                rate(&y)
            };
            let fd = (shifted(h) - shifted(-h)) / (2.0 * h);
            let exact = a.column(k);
            let scale = exact.amax().max(fd.amax());
            let worst = (&fd - exact).amax();
            assert!(
                worst <= 1e-6 * scale,
                "column {k} of {n}: worst {worst:e} of {scale:e}"
            );
        }
    }
}
