//! Force summation: one blade's root loads at a time point, F = f_aero − k×P − Ṗ − ṗ_am
//! with the momenta's rates along the motion (the accelerations from [`super::motion`]),
//! their harmonics in the rotating frame and the hub loads' in the fixed frame, and the
//! blade totals of the force-summation quantities with their state derivatives (what the
//! trim equations' mean and the harmonic parts of [`super::hub_loads`] are built from).
//! Beside each: its derivative along a design variable by one dual-number pass, the
//! reference the kept linearisations ([`super::derivative`]) are tested against.

use nalgebra::{DMatrix, DVector, SMatrix};
use num_dual::{Dual64, DualNum, DualSVec64};

use super::dual::{Real, derivatives};
use super::motion::{AccelerationAt, MotionInputs};
use super::section::{
    DISPLACEMENT_ROWS, FieldMap, LOAD_OUTPUTS, LOAD_VARS, LOCALS, RATE_ROWS, seeded_vars,
};
use super::unsteady::with_lags;
use super::{Body, DesignTangent, ForwardFlight, SpatialPoint, map_point};
use crate::aero;
use crate::flight::{TRIM_VARIABLES, Trim};
use crate::structure::element::{self, FIELDS};
use crate::time_element::TimeShape;

/// Modes a pass of [`ForwardFlight::modal_load_harmonic_parts`] carries at once: the
/// baseline's eight in one pass, whose value part is then computed once (each lane's
/// arithmetic is the same whatever their number, so the breakdown is too, to the bit).
const MODE_LANES: usize = 8;

/// One blade's root loads at a time point (forces then moments) and apart the two
/// integrals of the force summation they add up to.
#[derive(Debug, Clone, Copy)]
struct RootLoadParts<T> {
    total: [T; 6],
    /// f_aero − ṗ_am: the airloads and the apparent mass of the air.
    aerodynamic: [T; 6],
    /// −k×P − Ṗ: the blade's own momentum.
    inertial: [T; 6],
}

/// Cosine and sine parts of the load harmonics, six components each.
#[derive(Debug, Clone)]
pub struct LoadHarmonics<T> {
    /// The fixed-frame orders, /rev.
    pub fixed_orders: Vec<usize>,
    /// Fixed-frame hub loads at those orders: (cos, sin).
    pub fixed: Vec<([T; 6], [T; 6])>,
    /// One blade's rotating-frame root loads at 0..6/rev: (cos, sin); the mean is the
    /// cosine part at 0.
    pub rotating: Vec<([T; 6], [T; 6])>,
}

impl<T: Copy> LoadHarmonics<T> {
    /// The same harmonics through `f`.
    pub fn map<S>(&self, f: impl Fn(T) -> S + Copy) -> LoadHarmonics<S> {
        let both = |(c, s): &([T; 6], [T; 6])| (c.map(f), s.map(f));
        LoadHarmonics {
            fixed_orders: self.fixed_orders.clone(),
            fixed: self.fixed.iter().map(both).collect(),
            rotating: self.rotating.iter().map(both).collect(),
        }
    }
}

/// Blade totals of the force-summation quantities at one time point and their
/// derivatives: F_aero, M_aero (about the hub), P, H, p_am, h_am in rotating axes.
#[derive(Debug, Clone)]
pub struct BladeLoadsAt {
    /// Azimuth.
    pub psi: f64,
    /// Quadrature weight in ψ.
    pub weight: f64,
    /// The 18 values.
    pub values: [f64; LOAD_OUTPUTS],
    /// Derivatives with respect to p (18 × m).
    pub d_p: DMatrix<f64>,
    /// Derivatives with respect to ṗ (18 × m).
    pub d_pdot: DMatrix<f64>,
    /// Derivatives with respect to the trim (18 × 6).
    pub d_trim: DMatrix<f64>,
    /// Derivatives with respect to each aerodynamic point's lag-state sum z₁ + z₂
    /// (18 × aerodynamic points; none with quasi-steady lift).
    pub d_lag: DMatrix<f64>,
    /// The time shape functions of the point.
    pub shape: TimeShape,
    /// At each spatial point of the model, the Jacobians in the fields and locals, kept
    /// for the design derivatives.
    pub(super) points: Vec<PointLoads>,
    /// With Peters–He inflow, the span sums that force its states and the totals'
    /// derivatives in the states' amplitudes.
    pub(super) inflow: Option<InflowSums>,
}

/// One time point's quantities of the Peters–He inflow: the span sums F_s = ∫ f_z φ_s dx
/// of the normal airload against each state's shape (what τ̂ projects), with their
/// derivatives, and the blade totals' derivatives in the shapes' amplitudes a_s(ψ) (the
/// induced inflow is Σ_s φ_s(x) a_s(ψ), and ∂(normal air velocity)/∂a_s = −φ_s(x)).
#[derive(Debug, Clone)]
pub(super) struct InflowSums {
    /// F_s.
    pub(super) forcing: Vec<f64>,
    /// ∂F/∂p, ∂F/∂ṗ (states × m).
    pub(super) forcing_p: DMatrix<f64>,
    pub(super) forcing_pdot: DMatrix<f64>,
    /// ∂F/∂trim (states × 6).
    pub(super) forcing_trim: DMatrix<f64>,
    /// ∂F/∂a (states × states).
    pub(super) forcing_amplitudes: DMatrix<f64>,
    /// ∂F/∂(z₁ + z₂) of each aerodynamic point (states × aerodynamic points; none with
    /// quasi-steady lift).
    pub(super) forcing_lag: DMatrix<f64>,
    /// ∂(blade totals)/∂a (18 × states).
    pub(super) values_amplitudes: DMatrix<f64>,
}

impl InflowSums {
    fn new(states: usize, modes: usize, lags: usize) -> Self {
        InflowSums {
            forcing_lag: DMatrix::zeros(states, lags),
            forcing: vec![0.0; states],
            forcing_p: DMatrix::zeros(states, modes),
            forcing_pdot: DMatrix::zeros(states, modes),
            forcing_trim: DMatrix::zeros(states, TRIM_VARIABLES),
            forcing_amplitudes: DMatrix::zeros(states, states),
            values_amplitudes: DMatrix::zeros(LOAD_OUTPUTS, states),
        }
    }
}

/// The force-summation quantities of one spatial point differentiated in its fields and
/// locals (the [`LOAD_VARS`] variables).
#[derive(Debug, Clone)]
pub(super) struct PointLoads {
    /// The [`LOAD_OUTPUTS`] quantities.
    pub(super) jacobian: SMatrix<f64, LOAD_OUTPUTS, LOAD_VARS>,
    /// The airloads as generalised forces on u, v, w, φ.
    pub(super) airloads: SMatrix<f64, 4, LOAD_VARS>,
}

/// The blade totals of one time point's force-summation quantities as they are summed
/// over the spatial points, each point's derivatives in its fields and locals chained
/// to p, ṗ and the trim; [`Self::finish`] gives the [`BladeLoadsAt`].
#[derive(Debug, Clone)]
pub(super) struct BladeLoadsSum {
    values: [f64; LOAD_OUTPUTS],
    d_p: DMatrix<f64>,
    d_pdot: DMatrix<f64>,
    d_trim: DMatrix<f64>,
    d_lag: DMatrix<f64>,
    points: Vec<PointLoads>,
    inflow: Option<InflowSums>,
}

impl BladeLoadsSum {
    /// Empty sums for `modes` modes, `lags` aerodynamic points with lag states and room
    /// for `points` spatial points.
    pub(super) fn new(modes: usize, lags: usize, points: usize) -> Self {
        BladeLoadsSum {
            values: [0.0; LOAD_OUTPUTS],
            d_p: DMatrix::zeros(LOAD_OUTPUTS, modes),
            d_pdot: DMatrix::zeros(LOAD_OUTPUTS, modes),
            d_trim: DMatrix::zeros(LOAD_OUTPUTS, TRIM_VARIABLES),
            d_lag: DMatrix::zeros(LOAD_OUTPUTS, lags),
            points: Vec::with_capacity(points),
            inflow: None,
        }
    }

    /// Adds the Peters–He forcing's derivative in aerodynamic point `s`'s lag-state sum,
    /// whose shapes there are `shapes`, from its z force's derivative `force_z` (weighted
    /// already, [`super::unsteady::LagTerms::loads`]); after [`Self::add_inflow`] of a
    /// point.
    pub(super) fn add_inflow_lag(&mut self, s: usize, shapes: &[f64], force_z: f64) {
        let sums = self.inflow.as_mut().expect("add_inflow ran first");
        for (k, &phi) in shapes.iter().enumerate() {
            sums.forcing_lag[(k, s)] += phi * force_z;
        }
    }

    /// Adds the Peters–He quantities of the point added last ([`Self::add`]), whose
    /// states' shapes there are `shapes` (φ_s(x)), with its field map, the locals' trim
    /// Jacobian and weight.
    pub(super) fn add_inflow(
        &mut self,
        shapes: &[f64],
        map: &FieldMap<f64>,
        locals_trim: &SMatrix<f64, LOCALS, TRIM_VARIABLES>,
        weight: f64,
        value_z: f64,
    ) {
        let kept = self.points.last().expect("the point was added");
        let lags = self.d_lag.ncols();
        let sums = self
            .inflow
            .get_or_insert_with(|| InflowSums::new(shapes.len(), map.dp.ncols(), lags));
        let normal = FIELDS + 4;
        // The z force (row 2) against each shape: its Jacobian row chained as the totals'.
        let row = kept.jacobian.row(2);
        let fields_p = row.columns(DISPLACEMENT_ROWS.start, DISPLACEMENT_ROWS.len());
        let fields_v = row.columns(RATE_ROWS.start, RATE_ROWS.len());
        let d_p = fields_p * map.displacement_rows();
        let d_pdot = fields_v * map.rate_rows();
        let d_trim = row.fixed_columns::<LOCALS>(FIELDS) * locals_trim;
        for (s, &phi) in shapes.iter().enumerate() {
            let w = weight * phi;
            sums.forcing[s] += w * value_z;
            for j in 0..d_p.ncols() {
                sums.forcing_p[(s, j)] += w * d_p[j];
                sums.forcing_pdot[(s, j)] += w * d_pdot[j];
            }
            for j in 0..TRIM_VARIABLES {
                sums.forcing_trim[(s, j)] += w * d_trim[j];
            }
            for (t, &phi_t) in shapes.iter().enumerate() {
                sums.forcing_amplitudes[(s, t)] -= w * phi_t * kept.jacobian[(2, normal)];
            }
            for k in 0..LOAD_OUTPUTS {
                sums.values_amplitudes[(k, s)] -= w * kept.jacobian[(k, normal)];
            }
        }
    }

    /// Adds the force and hub moment's derivative in the lag-state sum of aerodynamic
    /// point `s` (weighted already, [`super::unsteady::LagTerms::loads`]).
    pub(super) fn add_lag(&mut self, s: usize, loads: &[f64; 6]) {
        for (k, d) in loads.iter().enumerate() {
            self.d_lag[(k, s)] += d;
        }
    }

    /// Adds a spatial point of quadrature weight `weight`: its outputs and generalised
    /// airloads ([`ForwardFlight::point_loads`]), differentiated in its fields and locals,
    /// with its field map and the locals' trim Jacobian.
    pub(super) fn add(
        &mut self,
        (out, generalised): &PointOutputs,
        map: &FieldMap<f64>,
        locals_trim: &SMatrix<f64, LOCALS, TRIM_VARIABLES>,
        weight: f64,
    ) {
        let mut kept = PointLoads {
            jacobian: SMatrix::zeros(),
            airloads: SMatrix::zeros(),
        };
        let rows = out.iter().chain(generalised).enumerate();
        for (k, o) in rows {
            for (j, d) in derivatives(o).into_iter().enumerate() {
                if k < LOAD_OUTPUTS {
                    kept.jacobian[(k, j)] = d;
                } else {
                    kept.airloads[(k - LOAD_OUTPUTS, j)] = d;
                }
            }
        }
        // Chained through the field map's nonzero rows and the locals' trim Jacobian.
        let fields_p = kept
            .jacobian
            .columns(DISPLACEMENT_ROWS.start, DISPLACEMENT_ROWS.len());
        let fields_v = kept.jacobian.columns(RATE_ROWS.start, RATE_ROWS.len());
        let locals = kept.jacobian.fixed_columns::<LOCALS>(FIELDS);
        self.d_p
            .gemm(weight, &fields_p, &map.displacement_rows(), 1.0);
        self.d_pdot.gemm(weight, &fields_v, &map.rate_rows(), 1.0);
        self.d_trim.gemm(weight, &locals, locals_trim, 1.0);
        for (value, o) in self.values.iter_mut().zip(out) {
            *value += weight * o.re;
        }
        self.points.push(kept);
    }

    /// The sums, at the time point `shape`.
    pub(super) fn finish(self, shape: &TimeShape) -> BladeLoadsAt {
        BladeLoadsAt {
            psi: shape.psi,
            weight: shape.weight,
            values: self.values,
            d_p: self.d_p,
            d_pdot: self.d_pdot,
            d_trim: self.d_trim,
            d_lag: self.d_lag,
            shape: shape.clone(),
            points: self.points,
            inflow: self.inflow,
        }
    }
}

/// A spatial point's force-summation quantities and its generalised airloads on
/// (u, v, w, φ), as dual numbers in its fields and locals (the [`LOAD_VARS`] variables).
pub(super) type PointOutputs = (
    [DualSVec64<LOAD_VARS>; LOAD_OUTPUTS],
    [DualSVec64<LOAD_VARS>; 4],
);

impl ForwardFlight {
    /// [`Self::point_outputs`] at fields `f` and locals `locals`, differentiated in both,
    /// at the lag-state sum `lag` (held).
    pub(super) fn point_loads(
        &self,
        point: &SpatialPoint<f64>,
        f: &[f64; FIELDS],
        locals: &[f64; LOCALS],
        lag: Option<f64>,
    ) -> PointOutputs {
        let v = seeded_vars(f, locals);
        let fields: [DualSVec64<LOAD_VARS>; FIELDS] = std::array::from_fn(|i| v[i]);
        let loc: [DualSVec64<LOAD_VARS>; LOCALS] = std::array::from_fn(|i| v[FIELDS + i]);
        let lag = lag.map(DualSVec64::from_re);
        self.point_outputs(point, &fields, &loc, DualSVec64::from, true, lag)
    }

    /// Force-summation quantities of the whole blade at a time point, with derivatives.
    pub(crate) fn blade_loads_at(
        &self,
        shape: &TimeShape,
        nodal: &DMatrix<f64>,
        trim: &Trim,
    ) -> BladeLoadsAt {
        let (p, pdot) = self.modal_state(nodal, shape);
        let lags = self.lag_states_at(nodal, shape);
        let mut sum = BladeLoadsSum::new(self.modes_kept(), lags.len(), self.points.len());
        for (point, lag) in with_lags(&self.points, &lags) {
            let map = self.field_map(point, &p, &pdot);
            let (locals, locals_trim) = self.locals(trim, point.x, shape.psi);
            let outputs = self.point_loads(point, &map.f, &locals, lag.map(|(_, l)| l.sum()));
            if let (Some((s, lag)), Body::Section(_, Some(airfoil))) = (lag, &point.body) {
                let terms = self.lag_terms(point, airfoil, &map, &locals, &locals_trim, &lag);
                sum.add_lag(s, &terms.loads);
            }
            sum.add(&outputs, &map, &locals_trim, point.weight);
            // The totals' derivatives in the Peters–He states, for the mean loads' columns
            // in them ([`super::hub_loads::harmonic_part`]).
            if let Some(d) = &self.dynamic_inflow {
                let (shapes, value_z) = (d.shapes_at(point.x), outputs.0[2].re);
                sum.add_inflow(&shapes, &map, &locals_trim, point.weight, value_z);
            }
        }
        sum.finish(shape)
    }

    /// Force-summation quantities of the whole blade at a time point, values only, for
    /// the points `points` in any number type.
    pub(super) fn blade_load_values<T: Real>(
        &self,
        points: &[SpatialPoint<T>],
        shape: &TimeShape,
        nodal: &DMatrix<T>,
        trim: &[T; TRIM_VARIABLES],
    ) -> [T; LOAD_OUTPUTS] {
        let (p, pdot) = self.modal_state(nodal, shape);
        let lags = self.lag_states_at(nodal, shape);
        let mut values = [T::zero(); LOAD_OUTPUTS];
        for (point, lag) in with_lags(points, &lags) {
            let f = self.field_values(point, &p, &pdot);
            let locals = self.locals_at(trim, point.x, shape.psi);
            let lag = lag.map(|(_, l)| l.sum());
            let out = self.point_outputs(point, &f, &locals, |x| x, true, lag).0;
            for k in 0..LOAD_OUTPUTS {
                values[k] += out[k] * point.weight;
            }
        }
        values
    }

    /// Blade loads at every force-summation point of the revolution.
    pub fn blade_loads(&self, nodal: &DMatrix<f64>, trim: &Trim) -> Vec<BladeLoadsAt> {
        let shapes = self.mesh.points_with(&self.loads_rule);
        self.over_time_points(&shapes, |shape| self.blade_loads_at(shape, nodal, trim))
    }

    /// One blade's root loads in the rotating frame at azimuth ψ (forces then moments),
    /// F = f_aero − k×P − Ṗ − ṗ_am with the momentum rates along the motion: the fields'
    /// rates ḟ = (∂f/∂p)ṗ + (∂f/∂ṗ)p̈ with p̈ from the equations of motion, and the
    /// rates of the pitch and of the air velocity, carried by one dual number; with its
    /// two integrals apart as well, the aerodynamic f_aero − ṗ_am (the air's apparent
    /// mass with the airload) and the inertial −k×P − Ṗ. The induced inflow is at the
    /// Peters–He coefficients `inflow` where given (`None`: the model's own).
    fn root_load_parts_with<T: Real>(
        &self,
        points: &[SpatialPoint<T>],
        nodal: &DMatrix<T>,
        trim: &[T; TRIM_VARIABLES],
        psi: f64,
        pddot: Option<DVector<T>>,
        inflow: Option<&[T]>,
    ) -> RootLoadParts<T> {
        let (e, xi) = self.mesh.locate(psi);
        let shape = self.mesh.shape(e, xi, 0.0);
        let (p, pdot) = self.modal_state(nodal, &shape);
        let lags = self.lag_states_at(nodal, &shape);
        let pddot = pddot.unwrap_or_else(|| {
            self.acceleration_with(points, &p, &pdot, trim, psi, &lags, inflow, &mut |_, _| {})
                .0
        });
        let inputs = MotionInputs::new(trim, psi, inflow);
        let mut totals = [num_dual::Dual::<T>::from_re(T::zero()); LOAD_OUTPUTS];
        for (point, lag) in with_lags(points, &lags) {
            let (fields, locals) = self.fields_along_motion(point, (&p, &pdot, &pddot), &inputs);
            // Only the momenta's rates are needed: the airloads are taken at their values.
            let out = self
                .point_outputs(
                    point,
                    &fields,
                    &locals,
                    num_dual::Dual::from_re,
                    false,
                    None,
                )
                .0;
            for k in 0..LOAD_OUTPUTS {
                totals[k] += out[k] * point.weight;
            }
            if let Body::Section(_, Some(airfoil)) = &point.body {
                let local_values = locals.map(|l| l.re);
                let station = self.station(point, local_values[0], local_values[1]);
                let values = fields.map(|f| f.re);
                let motion = element::section_motion(&values, &station);
                let air = [local_values[2], local_values[3], local_values[4]];
                let lag = lag.map(|(_, l)| l.sum());
                let loads = aero::section_loads(airfoil, &motion, &air, self.precone, lag);
                for i in 0..3 {
                    totals[i].re += loads.force[i] * point.weight;
                    totals[3 + i].re += loads.hub_moment[i] * point.weight;
                }
            }
        }
        let mut parts = RootLoadParts {
            total: [T::zero(); 6],
            aerodynamic: [T::zero(); 6],
            inertial: [T::zero(); 6],
        };
        for block in 0..2 {
            let o = 3 * block;
            let momentum = [totals[6 + o].re, totals[7 + o].re];
            let k_cross = [-momentum[1], momentum[0], T::zero()];
            for i in 0..3 {
                parts.total[o + i] =
                    totals[o + i].re - k_cross[i] - totals[6 + o + i].eps - totals[12 + o + i].eps;
                parts.aerodynamic[o + i] = totals[o + i].re - totals[12 + o + i].eps;
                parts.inertial[o + i] = -k_cross[i] - totals[6 + o + i].eps;
            }
        }
        parts
    }

    /// One blade's root loads in the rotating frame at azimuth ψ (forces then moments).
    pub(crate) fn root_loads(&self, nodal: &DMatrix<f64>, trim: &Trim, psi: f64) -> [f64; 6] {
        self.root_load_parts_with(&self.points, nodal, &trim.to_array(), psi, None, None)
            .total
    }

    /// The harmonics of the root loads (rotating frame, 0 to 6/rev) and of the hub loads
    /// (fixed frame, N_b and 2N_b/rev), cosine and sine parts, from the root-load time
    /// history on the force-summation rule; for the points `points` in any number type,
    /// with the induced inflow at the Peters–He coefficients `inflow` where given.
    fn load_harmonics_with<T: Real>(
        &self,
        points: &[SpatialPoint<T>],
        nodal: &DMatrix<T>,
        trim: &[T; TRIM_VARIABLES],
        accelerations: Option<&[DVector<T>]>,
        inflow: Option<&[T]>,
    ) -> LoadHarmonics<T> {
        let shapes = self.mesh.points_with(&self.loads_rule);
        let indexed: Vec<(usize, &TimeShape)> = shapes.iter().enumerate().collect();
        let history: Vec<[T; 6]> = self.over_time_points(&indexed, |&(k, shape)| {
            let given = accelerations.map(|a| a[k].clone());
            self.root_load_parts_with(points, nodal, trim, shape.psi, given, inflow)
                .total
        });
        self.harmonics_of(&shapes, &history)
    }

    /// The harmonics of the root and hub loads of a state.
    pub(crate) fn load_harmonics(&self, nodal: &DMatrix<f64>, trim: &Trim) -> LoadHarmonics<f64> {
        self.load_harmonics_with(&self.points, nodal, &trim.to_array(), None, None)
    }

    /// [`Self::load_harmonics`] with the accelerations of [`Self::accelerations`].
    pub(crate) fn load_harmonics_given(
        &self,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        accelerations: &[AccelerationAt],
    ) -> LoadHarmonics<f64> {
        let pddot: Vec<DVector<f64>> = accelerations.iter().map(|a| a.pddot.clone()).collect();
        self.load_harmonics_with(&self.points, nodal, &trim.to_array(), Some(&pddot), None)
    }

    /// The harmonics of the aerodynamic and the inertial parts of the root loads
    /// ([`Self::root_load_parts_with`]), in that order, with the accelerations given at
    /// every force-summation point.
    fn load_harmonic_parts_with<T: Real>(
        &self,
        points: &[SpatialPoint<T>],
        nodal: &DMatrix<T>,
        trim: &[T; TRIM_VARIABLES],
        accelerations: &[DVector<T>],
    ) -> [LoadHarmonics<T>; 2] {
        let shapes = self.mesh.points_with(&self.loads_rule);
        let given: Vec<(&TimeShape, &DVector<T>)> = shapes.iter().zip(accelerations).collect();
        let parts: Vec<RootLoadParts<T>> = self.over_time_points(&given, |&(shape, a)| {
            self.root_load_parts_with(points, nodal, trim, shape.psi, Some(a.clone()), None)
        });
        let aerodynamic: Vec<[T; 6]> = parts.iter().map(|p| p.aerodynamic).collect();
        let inertial: Vec<[T; 6]> = parts.iter().map(|p| p.inertial).collect();
        [
            self.harmonics_of(&shapes, &aerodynamic),
            self.harmonics_of(&shapes, &inertial),
        ]
    }

    /// The harmonics of the aerodynamic and the inertial parts of a state's root and hub
    /// loads, in that order, with the modal accelerations `pddot` at every force-summation
    /// point: with those of [`Self::accelerations`] they add up to
    /// `Self::load_harmonics_given` (to round-off: the same terms summed apart).
    pub fn load_harmonic_parts(
        &self,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        pddot: &[DVector<f64>],
    ) -> [LoadHarmonics<f64>; 2] {
        self.load_harmonic_parts_with(&self.points, nodal, &trim.to_array(), pddot)
    }

    /// Each kept mode's first-order part of a state's load harmonics (aerodynamic and
    /// inertial parts, in that order), about the blade at rest at the modal coordinates
    /// `reference` with the trim held: the force summation linearised there and applied
    /// to that mode's coordinate history alone (p_j − reference_j, ṗ_j, and p̈_j from
    /// `pddot`, the solution's modal accelerations at every force-summation point). The
    /// linearisation is the force summation itself evaluated in dual numbers, as
    /// [`Self::load_harmonics_derivative`] does along a design variable, so it holds
    /// every term the loads hold; [`MODE_LANES`] modes at a time share one pass, whose
    /// value part is the loads of the blade held at rest there (the static part, returned
    /// first).
    #[allow(clippy::type_complexity)]
    pub(crate) fn modal_load_harmonic_parts(
        &self,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        pddot: &[DVector<f64>],
        reference: &DVector<f64>,
    ) -> ([LoadHarmonics<f64>; 2], Vec<[LoadHarmonics<f64>; 2]>) {
        type Lanes = DualSVec64<MODE_LANES>;
        let m = self.modes_kept();
        let points: Vec<SpatialPoint<Lanes>> = self
            .points
            .iter()
            .map(|p| map_point(p, Lanes::from))
            .collect();
        let t = trim.to_array().map(Lanes::from);
        let mut static_part = None;
        let mut modal = Vec::with_capacity(m);
        for first in (0..m).step_by(MODE_LANES) {
            // Lane l carries mode first + l (lanes beyond the last mode carry nothing).
            let lanes = |k: usize, value: f64| {
                Lanes::new(
                    0.0,
                    num_dual::Derivative::some(nalgebra::SVector::from_fn(|l, _| {
                        if first + l == k { value } else { 0.0 }
                    })),
                )
            };
            // The lag states, if any, are held at the solution's.
            let nodal = DMatrix::from_fn(nodal.nrows(), nodal.ncols(), |i, k| {
                if k < m {
                    lanes(k, nodal[(i, k)] - reference[k]) + reference[k]
                } else {
                    Lanes::from(nodal[(i, k)])
                }
            });
            let pddot: Vec<DVector<Lanes>> = pddot
                .iter()
                .map(|a| DVector::from_fn(m, |k, _| lanes(k, a[k])))
                .collect();
            let parts = self.load_harmonic_parts_with(&points, &nodal, &t, &pddot);
            static_part.get_or_insert_with(|| parts.each_ref().map(|h| h.map(|x| x.re)));
            for l in 0..MODE_LANES.min(m - first) {
                modal.push(parts.each_ref().map(|h| h.map(|x| derivatives(&x)[l])));
            }
        }
        let static_part = static_part.unwrap_or_else(|| {
            let nodal = DMatrix::from_fn(nodal.nrows(), nodal.ncols(), |i, j| {
                if j < m { reference[j] } else { nodal[(i, j)] }
            });
            let at_rest = vec![DVector::zeros(m); pddot.len()];
            self.load_harmonic_parts_with(&self.points, &nodal, &trim.to_array(), &at_rest)
        });
        (static_part, modal)
    }

    /// The harmonics of a root-load time history on the force-summation points.
    pub(super) fn harmonics_of<T: DualNum<Primitive = f64> + Copy>(
        &self,
        shapes: &[TimeShape],
        history: &[[T; 6]],
    ) -> LoadHarmonics<T> {
        let nb = self.flight.blades;
        let fixed_orders = [nb, 2 * nb];
        let mut fixed = vec![([T::zero(); 6], [T::zero(); 6]); fixed_orders.len()];
        let mut rotating = vec![([T::zero(); 6], [T::zero(); 6]); 7];
        for (shape, &r) in shapes.iter().zip(history) {
            let (s, c) = shape.psi.sin_cos();
            let mut turned = r;
            for block in 0..2 {
                let o = 3 * block;
                turned[o] = r[o] * c - r[o + 1] * s;
                turned[o + 1] = r[o] * s + r[o + 1] * c;
            }
            for (n, slot) in rotating.iter_mut().enumerate() {
                let (cn, sn) = if n == 0 {
                    (1.0 / (2.0 * std::f64::consts::PI), 0.0)
                } else {
                    let (sn, cn) = (n as f64 * shape.psi).sin_cos();
                    (cn / std::f64::consts::PI, sn / std::f64::consts::PI)
                };
                for (i, &value) in r.iter().enumerate() {
                    slot.0[i] += value * (shape.weight * cn);
                    slot.1[i] += value * (shape.weight * sn);
                }
            }
            for (k, slot) in fixed.iter_mut().enumerate() {
                let n = fixed_orders[k] as f64;
                let (sn, cn) = (n * shape.psi).sin_cos();
                let scale = nb as f64 / std::f64::consts::PI * shape.weight;
                for (i, &value) in turned.iter().enumerate() {
                    slot.0[i] += value * (scale * cn);
                    slot.1[i] += value * (scale * sn);
                }
            }
        }
        LoadHarmonics {
            fixed_orders: fixed_orders.to_vec(),
            fixed,
            rotating,
        }
    }

    /// The total derivative of the load harmonics along a design variable, given the
    /// derivative of the converged state (nodal values node by node, then the trim) and
    /// the state's accelerations: one evaluation in dual numbers that carries the design
    /// tangent and the state's derivative together, with the accelerations' derivative
    /// from the equations of motion δp̈ = −(∂²L/∂ṗ²)⁻¹δE (first derivatives only).
    ///
    /// A pass through the whole model for every variable: the reference that
    /// [`Self::load_harmonics_kept`], which the sensitivities use, is tested against, and
    /// what they use where the lift is unsteady or the inflow has states (the kept
    /// linearisations carry neither the lag states nor the Peters–He coefficients, which
    /// follow the trim in `d_state`).
    pub fn load_harmonics_derivative(
        &self,
        tangent: &DesignTangent,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        d_state: &DVector<f64>,
        accelerations: &[AccelerationAt],
    ) -> LoadHarmonics<f64> {
        let m = self.modes_kept();
        // The nodal matrix with its lag states, if any, each with its derivative.
        let width = self.width();
        let n_resp = self.mesh.nodes() * width;
        let nodal = DMatrix::from_fn(nodal.nrows(), width, |i, j| {
            Dual64::new(nodal[(i, j)], d_state[i * width + j])
        });
        let t = trim.to_array();
        let trim: [Dual64; TRIM_VARIABLES] =
            std::array::from_fn(|k| Dual64::new(t[k], d_state[n_resp + k]));
        let inflow: Option<Vec<Dual64>> = self.dynamic_inflow.as_ref().map(|d| {
            let first = n_resp + TRIM_VARIABLES;
            d.coefficients
                .iter()
                .enumerate()
                .map(|(k, &a)| Dual64::new(a, d_state[first + k]))
                .collect()
        });
        let shapes = self.mesh.points_with(&self.loads_rule);
        let pddot: Vec<DVector<Dual64>> = shapes
            .iter()
            .zip(accelerations)
            .map(|(shape, AccelerationAt { pddot, mass, .. })| {
                let (p, pdot) = self.modal_state(&nodal, shape);
                let lags = self.lag_states_at(&nodal, shape);
                let held = pddot.map(Dual64::from);
                let e = self.motion_equation_with(
                    &tangent.points,
                    (&p, &pdot, &held),
                    &trim,
                    shape.psi,
                    &lags,
                    inflow.as_deref(),
                );
                let change = mass
                    .solve(&e.map(|x| -x.eps))
                    .expect("the modal mass matrix is positive definite");
                DVector::from_fn(m, |j, _| Dual64::new(pddot[j], change[j]))
            })
            .collect();
        self.load_harmonics_with(
            &tangent.points,
            &nodal,
            &trim,
            Some(&pddot),
            inflow.as_deref(),
        )
        .map(|x| x.eps)
    }
}
