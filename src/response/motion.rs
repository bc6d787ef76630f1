//! The blade's equations of motion at one time point: Lagrange's equations in the modal
//! coordinates solved for the accelerations (the paper's Eq. 34), and their residual at
//! given accelerations, whose dual parts give the accelerations' derivatives without any
//! Hessian. The force summation needs the accelerations for the momenta's rates; the
//! stability and the derivatives linearise the residual.

use nalgebra::{DMatrix, DVector, SMatrix};

use super::dual::Real;
use super::section::{
    AIRLOAD_SLOTS, DISPLACEMENT_ROWS, FieldMap, KineticWithAir, LOCALS, RATE_ROWS, add_modal_blocks,
};
use super::unsteady::{LagState, with_lags};
use super::{Body, ForwardFlight, SpatialPoint};
use crate::flight::{TRIM_VARIABLES, Trim};
use crate::linalg::Factorised;
use crate::structure::element::{self, FIELDS, PITCH, field};

/// The equations of motion at one force-summation point of a state.
pub struct AccelerationAt {
    /// The modal accelerations p̈.
    pub pddot: DVector<f64>,
    /// The modal mass matrix ∂²L/∂ṗ², factorised.
    pub mass: Factorised,
    /// At each spatial point of the model, what the design derivatives need.
    pub(super) points: Vec<PointForces>,
}

/// A time point's inputs of [`ForwardFlight::along_motion`], lifted once for all its
/// spatial points into dual numbers whose derivative parts are rates along the motion:
/// the trim (constant), the azimuth (unit rate) and the Peters–He coefficients where
/// given (constant in time; `None`: the model's own).
pub(super) struct MotionInputs<T> {
    trim: [num_dual::Dual<T>; TRIM_VARIABLES],
    azimuth: num_dual::Dual<T>,
    inflow: Option<Vec<num_dual::Dual<T>>>,
}

impl<T: Real> MotionInputs<T> {
    pub(super) fn new(trim: &[T; TRIM_VARIABLES], psi: f64, inflow: Option<&[T]>) -> Self {
        use num_dual::Dual;
        MotionInputs {
            trim: trim.map(Dual::from_re),
            azimuth: Dual::new(T::from(psi), T::one()),
            inflow: inflow.map(|c| c.iter().map(|&a| Dual::from_re(a)).collect()),
        }
    }
}

/// The field forces at one spatial point of a force-summation point.
pub(super) struct PointForces {
    /// ∂L/∂f + Q: the kinetic minus the elastic energy's gradient plus the airloads.
    pub(super) force: [f64; FIELDS],
    /// The kinetic energy's (with the apparent mass) Hessian: rows the fields, columns
    /// the [`element::VARS`] variables.
    pub(super) kinetic_hessian: SMatrix<f64, FIELDS, { element::VARS }>,
}

impl ForwardFlight {
    /// Modal accelerations from the equations of motion (the paper's Eq. 34): Lagrange's
    /// equations d/dψ(∂L/∂ṗ) − ∂L/∂p = Q solved for p̈,
    /// p̈ = (∂²L/∂ṗ²)⁻¹ [∂L/∂p + Q − (∂²L/∂ṗ∂p) ṗ − (∂²L/∂ṗ∂ℓ) ℓ̇],
    /// with ℓ the pitch and pitch rate that the controls prescribe.
    pub fn acceleration(
        &self,
        p: &DVector<f64>,
        pdot: &DVector<f64>,
        trim: &Trim,
        psi: f64,
    ) -> DVector<f64> {
        assert!(
            !self.unsteady,
            "the accelerations at a modal state alone: unsteady lift's states are not given"
        );
        self.acceleration_at(p, pdot, &trim.to_array(), psi, &[]).0
    }

    /// The accelerations at a modal state and the lag states `lags`, with the modal mass
    /// matrix ∂²L/∂ṗ², on the model's own points and inflow.
    pub(super) fn acceleration_at(
        &self,
        p: &DVector<f64>,
        pdot: &DVector<f64>,
        trim: &[f64; TRIM_VARIABLES],
        psi: f64,
        lags: &[LagState<f64>],
    ) -> (DVector<f64>, DMatrix<f64>) {
        self.acceleration_with(&self.points, p, pdot, trim, psi, lags, None, &mut |_, _| {})
    }

    /// [`Self::acceleration`] for the points `points` in any number type, at the lag
    /// states `lags` of the aerodynamic points (none with quasi-steady lift). Only the
    /// kinetic energy depends on the rates, so only its Hessian is needed; the strain
    /// energy and the airloads enter through their values.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn acceleration_with<T: Real>(
        &self,
        points: &[SpatialPoint<T>],
        p: &DVector<T>,
        pdot: &DVector<T>,
        trim: &[T; TRIM_VARIABLES],
        psi: f64,
        lags: &[LagState<T>],
        inflow: Option<&[T]>,
        keep: &mut dyn FnMut(&[T; FIELDS], &element::DensityDerivatives<T>),
    ) -> (DVector<T>, DMatrix<T>) {
        let m = p.len();
        let mut r_d = DVector::zeros(m);
        let mut j_rd = DMatrix::zeros(m, m);
        let mut j_rr = DMatrix::zeros(m, m);
        let mut j_rl = DMatrix::zeros(m, 2);
        for (point, lag) in with_lags(points, lags) {
            let map = self.field_map(point, p, pdot);
            let f = map.f;
            let locals = self.locals_with(trim, point.x, psi, inflow);
            let station = self.station(point, locals[0], locals[1]);
            let mut d = element::DensityDerivatives::zeros();
            let (kinetic, strain) = self.densities(point);
            kinetic.add_hessian(&mut d, &f, &station);
            let mut g: [T; FIELDS] = std::array::from_fn(|i| d.gradient[i]);
            if let Some(strain) = &strain {
                let mut gs = nalgebra::SVector::<T, { element::VARS }>::zeros();
                strain.add_gradient(&mut gs, &f, &station, -1.0);
                for (i, gi) in g.iter_mut().enumerate() {
                    *gi += gs[i];
                }
            }
            if let Body::Section(_, Some(airfoil)) = &point.body {
                let lag = lag.map(|(_, l)| l.sum());
                let q = self.generalised_airloads(point, airfoil, &f, &locals, lag);
                for (k, &slot) in AIRLOAD_SLOTS.iter().enumerate() {
                    g[slot] += q[k];
                }
            }
            keep(&g, &d);
            let w = T::from(point.weight);
            let gv = DVector::from_column_slice(&g[DISPLACEMENT_ROWS]);
            r_d.gemv_tr(w, &map.displacement_rows(), &gv, T::one());
            let h = SMatrix::<T, FIELDS, FIELDS>::from_fn(|i, j| d.hessian[(i, j)]);
            add_modal_blocks(&h, &map, w, [None, None, Some(&mut j_rd), Some(&mut j_rr)]);
            // ∂²U̇/∂p∂ṗ = −S: the foreshortening's curvature of the field map.
            j_rd -= &point.foreshortening * (g[field::RATE0] * w);
            let h_l = SMatrix::<T, FIELDS, 2>::from_fn(|i, j| d.hessian[(i, PITCH + j)]);
            let h_l_rates = h_l.rows(RATE_ROWS.start, RATE_ROWS.len());
            j_rl.gemm_tr(w, &map.rate_rows(), &h_l_rates, T::one());
        }
        let (s, c) = psi.sin_cos();
        let pitch_rate = -trim[1] * s + trim[2] * c;
        let pitch_acceleration = -trim[1] * c - trim[2] * s;
        let rhs =
            r_d - &j_rd * pdot - j_rl.column(0) * pitch_rate - j_rl.column(1) * pitch_acceleration;
        (crate::structure::solve_dense(j_rr.clone(), rhs), j_rr)
    }

    /// The fields and locals at a point as dual numbers whose derivative parts are their
    /// rates along the motion: ḟ = (∂f/∂p)ṗ + (∂f/∂ṗ)p̈, and the pitch and air velocity's
    /// rates through the azimuth of `inputs`, with the induced inflow at its Peters–He
    /// coefficients where it has them ([`Self::locals_with`]); with the field map, for
    /// the equations of motion.
    #[allow(clippy::type_complexity)]
    pub(super) fn along_motion<T: Real>(
        &self,
        point: &SpatialPoint<T>,
        (p, pdot, pddot): (&DVector<T>, &DVector<T>, &DVector<T>),
        inputs: &MotionInputs<T>,
    ) -> (
        FieldMap<T>,
        [num_dual::Dual<T>; FIELDS],
        [num_dual::Dual<T>; LOCALS],
    ) {
        let map = self.field_map(point, p, pdot);
        let rates = map.rates(pdot, pddot);
        let (fields, locals) = self.moving(point, &map.f, &rates, inputs);
        (map, fields, locals)
    }

    /// [`Self::along_motion`]'s fields and locals without the field map, which the
    /// force summation does not read.
    #[allow(clippy::type_complexity)]
    pub(super) fn fields_along_motion<T: Real>(
        &self,
        point: &SpatialPoint<T>,
        motion: (&DVector<T>, &DVector<T>, &DVector<T>),
        inputs: &MotionInputs<T>,
    ) -> ([num_dual::Dual<T>; FIELDS], [num_dual::Dual<T>; LOCALS]) {
        let (f, rates) = self.field_values_and_rates(point, motion);
        self.moving(point, &f, &rates, inputs)
    }

    /// The fields with their rates, and the locals along the motion.
    #[allow(clippy::type_complexity)]
    fn moving<T: Real>(
        &self,
        point: &SpatialPoint<T>,
        f: &[T; FIELDS],
        rates: &[T; FIELDS],
        inputs: &MotionInputs<T>,
    ) -> ([num_dual::Dual<T>; FIELDS], [num_dual::Dual<T>; LOCALS]) {
        let fields = std::array::from_fn(|i| num_dual::Dual::new(f[i], rates[i]));
        let locals = self.locals_with(
            &inputs.trim,
            point.x,
            inputs.azimuth,
            inputs.inflow.as_deref(),
        );
        (fields, locals)
    }

    /// The equations of motion's residual in modal form, E = d/dψ(∂L/∂ṗ) − ∂L/∂p − Q,
    /// at given accelerations p̈, without any Hessian: ∂L/∂ṗ by first-order dual numbers,
    /// its rate along the motion by a second dual number carrying ḟ and the pitch rate.
    /// Zero at the accelerations of [`Self::acceleration`]; in dual numbers along a
    /// design or state direction (p̈ held), its derivative part δE gives the
    /// accelerations' derivative δp̈ = −(∂²L/∂ṗ²)⁻¹δE.
    ///
    /// `lags` are the aerodynamic points' lag states at ψ (none with quasi-steady lift):
    /// they enter the airloads' values, and their derivative parts carry a change of
    /// them along the direction; so do the Peters–He coefficients `inflow`, where given
    /// (`None`: the model's own).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn motion_equation_with<T: Real>(
        &self,
        points: &[SpatialPoint<T>],
        (p, pdot, pddot): (&DVector<T>, &DVector<T>, &DVector<T>),
        trim: &[T; TRIM_VARIABLES],
        psi: f64,
        lags: &[LagState<T>],
        inflow: Option<&[T]>,
    ) -> DVector<T> {
        use num_dual::Dual;
        let m = p.len();
        let mut e = DVector::zeros(m);
        let inputs = MotionInputs::new(trim, psi, inflow);
        for (point, lag) in with_lags(points, lags) {
            let (map, fields, locals) = self.along_motion(point, (p, pdot, pddot), &inputs);
            let station = self.station(point, locals[0], locals[1]);
            let mut g = nalgebra::SVector::<Dual<T>, { element::VARS }>::zeros();
            let (kinetic, strain) = self.densities(point);
            let kinetic = KineticWithAir {
                inertia: kinetic.inertia.moments_map(Dual::from_re),
                airfoil: kinetic.airfoil,
            };
            element::add_gradient(&mut g, &fields, &station, &kinetic, 1.0);
            let values: [T; FIELDS] = std::array::from_fn(|i| map.f[i]);
            let local_values = locals.map(|l| l.re);
            let mut force: [T; FIELDS] = std::array::from_fn(|i| g[i].re);
            // The strain energy does not depend on the rates, so its gradient's rate along
            // the motion meets only zero rows of ∂f/∂ṗ: its value is all that is needed.
            if let Some(strain) = &strain {
                let at = self.station(point, local_values[0], local_values[1]);
                let mut gs = nalgebra::SVector::<T, { element::VARS }>::zeros();
                strain.add_gradient(&mut gs, &values, &at, -1.0);
                for (i, fi) in force.iter_mut().enumerate() {
                    *fi += gs[i];
                }
            }
            if let Body::Section(_, Some(airfoil)) = &point.body {
                let lag = lag.map(|(_, l)| l.sum());
                let q = self.generalised_airloads(point, airfoil, &values, &local_values, lag);
                for (k, &slot) in AIRLOAD_SLOTS.iter().enumerate() {
                    force[slot] += q[k];
                }
            }
            let w = T::from(point.weight);
            let g_rate = DVector::from_fn(FIELDS, |i, _| g[i].eps);
            let g_value = DVector::from_column_slice(&force);
            // d/dψ(∂f/∂ṗ)ᵀ g: only the foreshortening row moves, by −(Sṗ)ᵀ.
            let moving = &point.foreshortening * pdot * g[field::RATE0].re;
            e += (map.dv.transpose() * g_rate - moving - map.dp.transpose() * g_value) * w;
        }
        e
    }

    /// The accelerations and modal mass matrices at every force-summation point of a
    /// state, computed once and shared by the derivatives along every design variable.
    pub fn accelerations(&self, nodal: &DMatrix<f64>, trim: &Trim) -> Vec<AccelerationAt> {
        let t = trim.to_array();
        let shapes = self.mesh.points_with(&self.loads_rule);
        self.over_time_points(&shapes, |shape| {
            let (p, pdot) = self.modal_state(nodal, shape);
            let lags = self.lag_states_at(nodal, shape);
            let mut points = Vec::with_capacity(self.points.len());
            let mut keep = |g: &[f64; FIELDS], d: &element::DensityDerivatives<f64>| {
                points.push(PointForces {
                    force: *g,
                    kinetic_hessian: d.hessian.fixed_rows::<FIELDS>(0).into_owned(),
                })
            };
            let (pddot, mass) = self.acceleration_with(
                &self.points,
                &p,
                &pdot,
                &t,
                shape.psi,
                &lags,
                None,
                &mut keep,
            );
            AccelerationAt {
                pddot,
                mass: Factorised::new(&mass).expect("the modal mass matrix is finite"),
                points,
            }
        })
    }
}
