//! What is at one spatial point of the blade, at one time point: the section's fields
//! from the modal state (the field map, with the foreshortening), the locals the trim
//! prescribes (pitch, pitch rate, air velocity), the section's station, its kinetic
//! and elastic energy densities, its airloads, and the force-summation quantities
//! (airload, momenta) that the loads sum over the span. Everything here is generic in the
//! number type, so that the layers above take values, Jacobians and design derivatives
//! from the same code.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use num_dual::{DualNum, DualSVec64};

use super::dual::{Real, jacobian, seeded};
use super::inflow::disk_flow;
use super::{Body, ForwardFlight, SpatialPoint};
use crate::aero::{self, AeroSection};
use crate::flight::{TRIM_VARIABLES, Trim};
use crate::problem::InflowModel;
use crate::structure::element::{self, FIELDS, KineticParts, MassMoments, Station, field};

/// Local inputs of the airloads besides the fields: pitch change, pitch rate, and the
/// air velocity at the section in the rotating hub frame.
pub(crate) const LOCALS: usize = 5;

/// Variables the point loads are differentiated in: fields, then the locals.
pub(super) const LOAD_VARS: usize = FIELDS + LOCALS;

/// Outputs of the point loads used by force summation: aerodynamic force and moment
/// about the hub, blade momentum and angular momentum, and the apparent mass's.
pub(crate) const LOAD_OUTPUTS: usize = 18;

/// The field slots the airloads' generalised forces act on: u, v, w, φ.
pub(super) const AIRLOAD_SLOTS: [usize; 4] = [field::U, field::V, field::W, field::PHI];

/// The blade's kinetic energy and the air's apparent mass: they share the section
/// motion, so they are differentiated together.
#[derive(Debug, Clone)]
pub(crate) struct KineticWithAir<T> {
    /// Mass moments of the section or point mass, by the part of the kinetic energy they
    /// are in (the bending rotary inertia's option, [`element::KineticParts`]).
    pub inertia: KineticParts<MassMoments<T>>,
    /// The airfoil, where the section is outboard of the cut-out.
    pub airfoil: Option<AeroSection>,
}

impl<T: DualNum<Primitive = f64> + Copy> element::Density<T, 14> for KineticWithAir<T> {
    const SLOTS: [usize; 14] = element::KINETIC_VARIABLES;
    fn eval<S: DualNum<Primitive = f64> + Copy>(
        &self,
        f: &[S; FIELDS],
        station: &Station<S>,
        lift: fn(T) -> S,
    ) -> S {
        let motions = KineticParts::of(
            &self.inertia,
            f,
            station,
            element::section_motion(f, station),
        );
        let mut t = element::kinetic_energy_of_parts(&motions, &self.inertia.moments_map(lift));
        if let Some(a) = &self.airfoil {
            t += aero::apparent_mass_density(a, &motions.whole);
        }
        t
    }
}

impl<T: DualNum<Primitive = f64> + Copy> KineticWithAir<T> {
    /// Adds the exact gradient and Hessian of the kinetic energy and the apparent mass to
    /// `out`, from their structure as quadratic forms ([`element::add_quadratic_hessian`];
    /// equal to the hyper-dual pass of [`element::add_hessian`] to round-off, far cheaper).
    pub(super) fn add_hessian(
        &self,
        out: &mut element::DensityDerivatives<T>,
        f: &[T; FIELDS],
        station: &Station<T>,
    ) {
        element::add_quadratic_hessian(out, f, station, &self.inertia, 1.0);
        if let Some(airfoil) = &self.airfoil {
            element::add_quadratic_hessian(out, f, station, airfoil, 1.0);
        }
    }
}

/// The fields at a point and their Jacobians in p and ṗ (16 × m each).
pub(super) struct FieldMap<T: nalgebra::Scalar> {
    pub(super) f: [T; FIELDS],
    pub(super) dp: DMatrix<T>,
    pub(super) dv: DMatrix<T>,
}

/// The rows of the fields' Jacobian in p that can be nonzero: the displacements and,
/// through the foreshortening's rate, u̇.
pub(super) const DISPLACEMENT_ROWS: std::ops::Range<usize> = 0..field::RATE0 + 1;
/// The rows of the fields' Jacobian in ṗ that can be nonzero: the rates.
pub(super) const RATE_ROWS: std::ops::Range<usize> = field::RATE0..FIELDS;

/// The foreshortening's part of ∂u′/∂p_j, v′ ∂v′/∂p_j + w′ ∂w′/∂p_j (subtracted: the
/// strain u′ + (v′² + w′²)/2 is held by the elastic stretch).
fn strain_slope_term<T: Real>(f: &[T; FIELDS], point: &SpatialPoint<T>, j: usize) -> T {
    f[field::V1] * point.displacement[(field::V1, j)]
        + f[field::W1] * point.displacement[(field::W1, j)]
}

impl<T: Real> FieldMap<T> {
    /// The fields' rates along the motion, ḟ = dp ṗ + dv p̈, over the map's nonzero rows
    /// only ([`DISPLACEMENT_ROWS`], [`RATE_ROWS`]).
    pub(super) fn rates(&self, pdot: &DVector<T>, pddot: &DVector<T>) -> [T; FIELDS] {
        let mut rates = [T::zero(); FIELDS];
        for j in 0..pdot.len() {
            for i in DISPLACEMENT_ROWS {
                rates[i] += self.dp[(i, j)] * pdot[j];
            }
        }
        let mut from_accelerations = [T::zero(); FIELDS];
        for j in 0..pddot.len() {
            for i in RATE_ROWS {
                from_accelerations[i] += self.dv[(i, j)] * pddot[j];
            }
        }
        rates[field::RATE0] += from_accelerations[field::RATE0];
        for i in RATE_ROWS.skip(1) {
            rates[i] = from_accelerations[i];
        }
        rates
    }
}

impl<T: nalgebra::Scalar> FieldMap<T> {
    /// dp's [`DISPLACEMENT_ROWS`], the rest being zero.
    pub(super) fn displacement_rows(&self) -> nalgebra::DMatrixView<'_, T> {
        self.dp
            .rows(DISPLACEMENT_ROWS.start, DISPLACEMENT_ROWS.len())
    }

    /// dv's [`RATE_ROWS`], the rest being zero.
    pub(super) fn rate_rows(&self) -> nalgebra::DMatrixView<'_, T> {
        self.dv.rows(RATE_ROWS.start, RATE_ROWS.len())
    }
}

/// Adds `w` times the modal blocks of a point's field Hessian `a` through its field
/// map, dpᵀ a dp, dpᵀ a dv, dvᵀ a dp and dvᵀ a dv, to `blocks` (in that order; `None`
/// skips one). Only the field map's nonzero rows enter, and nothing is allocated: this
/// runs at every point of every Jacobian and of the accelerations.
pub(super) fn add_modal_blocks<T: Real>(
    a: &SMatrix<T, FIELDS, FIELDS>,
    map: &FieldMap<T>,
    w: T,
    mut blocks: [Option<&mut DMatrix<T>>; 4],
) {
    let (dp, dv) = (map.displacement_rows(), map.rate_rows());
    let (p, r) = (DISPLACEMENT_ROWS, RATE_ROWS);
    let a_p = a.columns(p.start, p.len());
    let a_r = a.columns(r.start, r.len());
    for j in 0..dp.ncols() {
        let a_dp: SVector<T, FIELDS> = a_p * dp.column(j);
        let a_dv: SVector<T, FIELDS> = a_r * dv.column(j);
        let rows = [
            (a_dp.rows(p.start, p.len()), &dp),
            (a_dv.rows(p.start, p.len()), &dp),
            (a_dp.rows(r.start, r.len()), &dv),
            (a_dv.rows(r.start, r.len()), &dv),
        ];
        for (block, (column, left)) in blocks.iter_mut().zip(rows) {
            if let Some(block) = block {
                for i in 0..left.ncols() {
                    block[(i, j)] += w * left.column(i).dot(&column);
                }
            }
        }
    }
}

/// The elastic energy at a point, taken with −: a beam section's strain energy or the
/// hinge springs'.
pub(super) enum Elastic<T> {
    Beam(element::Strain<T>),
    Hinge(element::HingeSpring),
}

impl<T: DualNum<Primitive = f64> + Copy> Elastic<T> {
    /// Adds `scale` times its gradient to `out`.
    pub(super) fn add_gradient(
        &self,
        out: &mut nalgebra::SVector<T, { element::VARS }>,
        f: &[T; FIELDS],
        station: &Station<T>,
        scale: f64,
    ) {
        match self {
            Elastic::Beam(s) => element::add_gradient(out, f, station, s, scale),
            Elastic::Hinge(h) => element::add_gradient(out, f, station, h, scale),
        }
    }

    /// Adds `scale` times its gradient and Hessian to `out`.
    pub(super) fn add_hessian(
        &self,
        out: &mut element::DensityDerivatives<T>,
        f: &[T; FIELDS],
        station: &Station<T>,
        scale: f64,
    ) {
        match self {
            Elastic::Beam(s) => s.add_hessian(out, f, station, scale),
            Elastic::Hinge(h) => element::add_hessian(out, f, station, h, scale),
        }
    }
}

/// The flow at one aerodynamic section ([`ForwardFlight::section_flows`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SectionFlow {
    /// Radius x/R.
    pub x: f64,
    /// Spanwise quadrature weight (a length, in R).
    pub weight: f64,
    /// Angle of attack at the three-quarter chord, radians; `None` in reverse flow.
    pub angle_of_attack: Option<f64>,
    /// Mach number M_tip|w| of the relative wind in the section's plane (0 without a
    /// tip Mach number).
    pub mach: f64,
}

impl ForwardFlight {
    /// The section fields at a spatial point and their derivatives in the modal
    /// coordinates and velocities.
    ///
    /// The axial modes carry the elastic stretch u_e; the axial displacement is
    /// u = u_e − s with the foreshortening s(x) = ½∫₀ˣ(v′² + w′²)dx = ½pᵀS(x)p, so the
    /// strain u′ + (v′² + w′²)/2 is the elastic u_e′ and bending does not have to stretch
    /// the stiff axial modes to shorten the blade (which would lock the flapping).
    pub(super) fn field_map<T: Real>(
        &self,
        point: &SpatialPoint<T>,
        p: &DVector<T>,
        pdot: &DVector<T>,
    ) -> FieldMap<T> {
        let m = p.len();
        let mut dp = DMatrix::zeros(FIELDS, m);
        let mut dv = DMatrix::zeros(FIELDS, m);
        dp.rows_mut(0, 10).copy_from(&point.displacement);
        dv.rows_mut(10, 6).copy_from(&point.rate);
        let f = self.fields_with(point, p, pdot, |j, sp, sv| {
            dp[(field::U, j)] -= sp;
            dp[(field::RATE0, j)] -= sv;
            dv[(field::RATE0, j)] -= sp;
        });
        for j in 0..m {
            dp[(field::U1, j)] -= strain_slope_term(&f, point, j);
        }
        FieldMap { f, dp, dv }
    }

    /// The section fields at a spatial point, without their derivatives: what most
    /// passes that only evaluate the loads read.
    pub(super) fn field_values<T: Real>(
        &self,
        point: &SpatialPoint<T>,
        p: &DVector<T>,
        pdot: &DVector<T>,
    ) -> [T; FIELDS] {
        self.fields_with(point, p, pdot, |_, _, _| {})
    }

    /// The section fields at a spatial point and their rates along the motion,
    /// ḟ = (∂f/∂p)ṗ + (∂f/∂ṗ)p̈: the sums of [`FieldMap::rates`] on
    /// [`Self::field_map`]'s map, term by term in the same order, without building the
    /// map (the force summation's passes need no more, and in many-lane dual numbers
    /// the map's matrices cost more than the fields).
    pub(super) fn field_values_and_rates<T: Real>(
        &self,
        point: &SpatialPoint<T>,
        (p, pdot, pddot): (&DVector<T>, &DVector<T>, &DVector<T>),
    ) -> ([T; FIELDS], [T; FIELDS]) {
        let m = p.len();
        let (mut sp, mut sv) = (Vec::with_capacity(m), Vec::with_capacity(m));
        let f = self.fields_with(point, p, pdot, |_, a, b| {
            sp.push(a);
            sv.push(b);
        });
        let (d, r) = (&point.displacement, &point.rate);
        let mut rates = [T::zero(); FIELDS];
        for j in 0..m {
            for (i, rate) in rates[..10].iter_mut().enumerate() {
                let dp = match i {
                    field::U => d[(i, j)] - sp[j],
                    field::U1 => d[(i, j)] - strain_slope_term(&f, point, j),
                    _ => d[(i, j)],
                };
                *rate += dp * pdot[j];
            }
            rates[field::RATE0] += -sv[j] * pdot[j];
        }
        let mut from_accelerations = [T::zero(); FIELDS - 10];
        for j in 0..m {
            for (i, rate) in from_accelerations.iter_mut().enumerate() {
                let dv = if i == 0 { r[(i, j)] - sp[j] } else { r[(i, j)] };
                *rate += dv * pddot[j];
            }
        }
        rates[field::RATE0] += from_accelerations[0];
        rates[11..].copy_from_slice(&from_accelerations[1..]);
        (f, rates)
    }

    /// The fields' values, handing the foreshortening's (S p)_j and (S ṗ)_j to `column`
    /// for each mode j as they are summed: the one computation of the values behind
    /// [`Self::field_map`], [`Self::field_values`] and [`Self::field_values_and_rates`].
    fn fields_with<T: Real>(
        &self,
        point: &SpatialPoint<T>,
        p: &DVector<T>,
        pdot: &DVector<T>,
        mut column: impl FnMut(usize, T, T),
    ) -> [T; FIELDS] {
        let m = p.len();
        // f = base + dp p + dv ṗ before the foreshortening, summed in place: this runs
        // at every point of every pass, where temporaries would cost more than the sums.
        let mut f: [T; FIELDS] =
            std::array::from_fn(|i| if i < 10 { point.base[i] } else { T::zero() });
        for j in 0..m {
            for (i, fi) in f[..10].iter_mut().enumerate() {
                *fi += point.displacement[(i, j)] * p[j];
            }
            for (i, fi) in f[10..].iter_mut().enumerate() {
                *fi += point.rate[(i, j)] * pdot[j];
            }
        }
        let (v1, w1) = (f[field::V1], f[field::W1]);
        let s = &point.foreshortening;
        let (mut psp, mut psv) = (T::zero(), T::zero());
        for j in 0..m {
            let (mut sp, mut sv) = (T::zero(), T::zero());
            for i in 0..m {
                sp += s[(j, i)] * p[i];
                sv += s[(j, i)] * pdot[i];
            }
            psp += p[j] * sp;
            psv += p[j] * sv;
            column(j, sp, sv);
        }
        f[field::U] -= psp * 0.5;
        f[field::U1] -= (v1 * v1 + w1 * w1) * 0.5;
        f[field::RATE0] -= psv;
        f
    }

    /// Adds w times the second-derivative terms of the field map contracted with the
    /// field forces g, Σᵢ gᵢ ∂²fᵢ/∂p² to `pp` and Σᵢ gᵢ ∂²fᵢ/∂p∂ṗ to `pv` and (its
    /// transpose) `vp`: the foreshortening's, in u, u′ and u̇.
    pub(super) fn add_field_curvature(
        &self,
        point: &SpatialPoint<f64>,
        g: &[f64; FIELDS],
        w: f64,
        pp: &mut DMatrix<f64>,
        pv: &mut DMatrix<f64>,
        vp: &mut DMatrix<f64>,
    ) {
        let s = &point.foreshortening;
        let (v1, w1) = (
            point.displacement.row(field::V1),
            point.displacement.row(field::W1),
        );
        let m = s.nrows();
        for j in 0..m {
            for i in 0..m {
                pp[(i, j)] -=
                    w * (s[(i, j)] * g[field::U] + (v1[i] * v1[j] + w1[i] * w1[j]) * g[field::U1]);
                pv[(i, j)] -= w * s[(i, j)] * g[field::RATE0];
                vp[(i, j)] -= w * s[(j, i)] * g[field::RATE0];
            }
        }
    }

    /// Pitch change, pitch rate and air velocity at radius x and azimuth ψ, and their
    /// derivatives with respect to the trim.
    pub(crate) fn locals(
        &self,
        trim: &Trim,
        x: f64,
        psi: f64,
    ) -> ([f64; LOCALS], SMatrix<f64, LOCALS, TRIM_VARIABLES>) {
        let out = self.locals_at(&seeded(trim.to_array()), x, psi);
        (out.map(|v| v.re), jacobian(&out))
    }

    /// [`locals_of`] at radius x and azimuth ψ for this flight condition and inflow model.
    pub(super) fn locals_at<S, P>(&self, trim: &[S; TRIM_VARIABLES], x: f64, psi: P) -> [S; LOCALS]
    where
        S: DualNum<Primitive = f64> + Copy,
        P: Into<S> + Copy + DualNum<Primitive = f64>,
    {
        self.locals_with(trim, x, psi, None)
    }

    /// [`Self::locals_at`] with the Peters–He states' coefficients `inflow` in the locals'
    /// number type instead of the model's own (`None`: the model's): dual coefficients
    /// carry a change of the states into the induced inflow.
    pub(super) fn locals_with<S, P>(
        &self,
        trim: &[S; TRIM_VARIABLES],
        x: f64,
        psi: P,
        inflow: Option<&[S]>,
    ) -> [S; LOCALS]
    where
        S: DualNum<Primitive = f64> + Copy,
        P: Into<S> + Copy + DualNum<Primitive = f64>,
    {
        let induced = self.dynamic_inflow.as_ref().map(|d| match inflow {
            Some(coefficients) => d.induced_with(coefficients, x, psi.into()),
            None => d.induced(x, psi).into(),
        });
        locals_of(
            trim,
            x,
            psi,
            self.flight.advance_ratio,
            self.inflow,
            induced,
        )
    }

    pub(super) fn station<S: crate::lanes::Kinematic, T: Real>(
        &self,
        point: &SpatialPoint<T>,
        pitch: S,
        pitch_rate: S,
    ) -> Station<S> {
        let model = &self.elements[point.element];
        let base = model.station(point.xi, self.precone, 1.0, 0.0, 0.0);
        Station {
            x: base.x,
            pitch: S::from(base.pitch) + pitch,
            pitch_rate: S::from(base.pitch_rate) + pitch_rate,
            twist_rate: S::from(base.twist_rate),
            precone: base.precone,
            rotation: base.rotation,
        }
    }

    /// The densities at a spatial point: kinetic energy with the air's apparent mass
    /// (taken with +), and the strain energy of a section (taken with −).
    pub(super) fn densities<T: Real>(
        &self,
        point: &SpatialPoint<T>,
    ) -> (KineticWithAir<T>, Option<Elastic<T>>) {
        let inertia = self
            .inertia(point)
            .unwrap_or_else(|| KineticParts::whole(MassMoments::point(T::zero(), T::zero())));
        match &point.body {
            Body::Section(section, airfoil) => (
                KineticWithAir {
                    inertia,
                    airfoil: airfoil.clone(),
                },
                Some(Elastic::Beam(element::Strain(section.stiffness_moments()))),
            ),
            Body::Point(_) => (
                KineticWithAir {
                    inertia,
                    airfoil: None,
                },
                None,
            ),
            Body::Hinge(spring) => (
                KineticWithAir {
                    inertia,
                    airfoil: None,
                },
                Some(Elastic::Hinge(*spring)),
            ),
        }
    }

    /// The mass moments at a point by the part of the kinetic energy they are in: a
    /// section's as the structure's modes take them ([`element::Section::inertia`], with
    /// the bending rotary inertia or without it), a point mass's in the whole motion;
    /// none at the massless hinge springs.
    pub(super) fn inertia<T: Real>(
        &self,
        point: &SpatialPoint<T>,
    ) -> Option<KineticParts<MassMoments<T>>> {
        match &point.body {
            Body::Section(section, _) => {
                let rotary = self.elements[point.element].bending_rotary_inertia;
                Some(section.inertia(rotary))
            }
            Body::Point(moments) => Some(KineticParts::whole(*moments)),
            Body::Hinge(_) => None,
        }
    }

    /// Airloads as generalised forces on (u, v, w, φ) at a point, in any number type,
    /// with the point's lag states' sum z₁ + z₂ where the lift is unsteady.
    pub(super) fn generalised_airloads<S: DualNum<Primitive = f64> + Copy, T: Real>(
        &self,
        point: &SpatialPoint<T>,
        airfoil: &AeroSection,
        fields: &[S; FIELDS],
        locals: &[S; LOCALS],
        lag: Option<S>,
    ) -> [S; 4] {
        let station = self.station(point, locals[0], locals[1]);
        let motion = element::section_motion(fields, &station);
        let air = [locals[2], locals[3], locals[4]];
        aero::section_loads(airfoil, &motion, &air, self.precone, lag).generalised
    }

    /// Force-summation quantities at a spatial point, in any number type: airload and
    /// its moment about the hub (left at zero without `airloads`), momentum and angular
    /// momentum of the blade and of the apparent mass; `lag` is the point's lag states'
    /// sum z₁ + z₂ where the lift is unsteady.
    pub(super) fn point_outputs<S: DualNum<Primitive = f64> + Copy, T: Real>(
        &self,
        point: &SpatialPoint<T>,
        fields: &[S; FIELDS],
        locals: &[S; LOCALS],
        lift: fn(T) -> S,
        airloads: bool,
        lag: Option<S>,
    ) -> ([S; LOAD_OUTPUTS], [S; 4]) {
        let station = self.station(point, locals[0], locals[1]);
        let motion = element::section_motion(fields, &station);
        let mut out = [S::zero(); LOAD_OUTPUTS];
        let mut generalised = [S::zero(); 4];
        // Massless and out of the air, the springs carry nothing to the hub.
        let Some(inertia) = self.inertia(point) else {
            return (out, generalised);
        };
        let motions = KineticParts::of(&inertia, fields, &station, motion);
        let (lin, ang) = element::momentum_of_parts(&motions, &inertia.moments_map(lift));
        let motion = motions.whole;
        out[6..9].copy_from_slice(&lin);
        out[9..12].copy_from_slice(&ang);
        if let Body::Section(_, Some(a)) = &point.body {
            if airloads {
                let air = [locals[2], locals[3], locals[4]];
                let loads = aero::section_loads(a, &motion, &air, self.precone, lag);
                out[0..3].copy_from_slice(&loads.force);
                out[3..6].copy_from_slice(&loads.hub_moment);
                generalised = loads.generalised;
            }
            let (lin, ang) = aero::apparent_mass_momentum(a, &motion);
            out[12..15].copy_from_slice(&lin);
            out[15..18].copy_from_slice(&ang);
        }
        (out, generalised)
    }

    /// The airfoil table every aerodynamic section shares, if the problem has one.
    pub(crate) fn airfoil_table(&self) -> Option<&std::sync::Arc<crate::aero::Interpolant>> {
        self.points.iter().find_map(|point| match &point.body {
            Body::Section(_, Some(airfoil)) => airfoil.table.as_ref(),
            _ => None,
        })
    }

    /// The angle of attack of every aerodynamic section at azimuth ψ, with its radius and
    /// spanwise quadrature weight (`None` in reverse flow): what the model's validity is
    /// judged by. It is the geometric angle of the instantaneous wind, also where the lift
    /// lags by unsteady states (whose effective angle is smaller in magnitude).
    pub(crate) fn section_flows(
        &self,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        psi: f64,
    ) -> Vec<SectionFlow> {
        let (e, xi) = self.mesh.locate(psi);
        let shape = self.mesh.shape(e, xi, 0.0);
        let (p, pdot) = self.modal_state(nodal, &shape);
        let controls = trim.to_array();
        self.points
            .iter()
            .filter_map(|point| {
                let Body::Section(_, Some(airfoil)) = &point.body else {
                    return None;
                };
                let f = self.field_values(point, &p, &pdot);
                let locals: [f64; LOCALS] = self.locals_at(&controls, point.x, psi);
                let station = self.station(point, locals[0], locals[1]);
                let motion = element::section_motion(&f, &station);
                let air = [locals[2], locals[3], locals[4]];
                let wind = aero::section_wind(airfoil, &motion, &air);
                Some(SectionFlow {
                    x: point.x,
                    weight: point.weight,
                    angle_of_attack: aero::angle_of_attack(&wind),
                    mach: airfoil.tip_mach * wind.speed_squared().sqrt(),
                })
            })
            .collect()
    }
}

/// Fields and locals as dual numbers, each seeded in its own direction.
pub(super) fn seeded_vars(
    f: &[f64; FIELDS],
    locals: &[f64; LOCALS],
) -> [DualSVec64<LOAD_VARS>; LOAD_VARS] {
    seeded(std::array::from_fn(|i| {
        if i < FIELDS { f[i] } else { locals[i - FIELDS] }
    }))
}

/// Pitch change, pitch rate and air velocity (rotating hub frame) at (x, ψ) from the trim.
/// The induced inflow is `induced` where the model's states give it (Peters–He), else
/// the linear inflow of `model` about the trim's λ₀.
pub(crate) fn locals_of<
    S: DualNum<Primitive = f64> + Copy,
    P: Into<S> + Copy + DualNum<Primitive = f64>,
>(
    trim: &[S; TRIM_VARIABLES],
    x: f64,
    psi: P,
    mu: f64,
    model: InflowModel,
    induced: Option<S>,
) -> [S; LOCALS] {
    let (s, c): (S, S) = (psi.sin().into(), psi.cos().into());
    let pitch = trim[0] + trim[1] * c + trim[2] * s;
    let pitch_rate = -trim[1] * s + trim[2] * c;
    let (air, mu_in, lambda) = disk_flow(trim, mu);
    let induced = induced.unwrap_or_else(|| {
        let (kx, ky) = aero::inflow_gradients(model, mu_in, lambda);
        trim[5] * (S::one() + kx * (c * x) + ky * (s * x))
    });
    [
        pitch,
        pitch_rate,
        air[0] * c + air[1] * s,
        -air[0] * s + air[1] * c,
        air[2] - induced,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight;
    use crate::problem::Problem;

    /// The baseline's model at a deformed, moving state (p, ṗ) away from rest.
    fn baseline_moving() -> (ForwardFlight, DVector<f64>, DVector<f64>) {
        let problem = Problem::from_json(
            include_str!("../../problems/lim-chopra-baseline.json"),
            "problems/lim-chopra-baseline.json",
        )
        .unwrap();
        let model = ForwardFlight::new(&problem).unwrap();
        let m = model.modes_kept();
        let p = DVector::from_fn(m, |i, _| 0.02 * (1.0 + i as f64).sin());
        let pdot = DVector::from_fn(m, |i, _| 0.03 * (2.0 + i as f64).cos());
        (model, p, pdot)
    }

    /// The structured Hessian of the kinetic energy with the apparent mass equals the
    /// hyper-dual pass through the whole density at every spatial point of the baseline,
    /// at a deformed, moving state away from the rigid trim. Both are exact, so they agree
    /// to round-off; 1e-12 of the largest entry leaves room for the order of the sums.
    #[test]
    fn kinetic_hessians_from_structure_equal_the_hyper_dual_pass() {
        let (model, p, pdot) = baseline_moving();
        let mut trim = flight::rigid_trim(&model.flight);
        trim.theta_1c = 0.02;
        let mut with_air = 0;
        for point in &model.points {
            let f = model.field_values(point, &p, &pdot);
            let (locals, _) = model.locals(&trim, point.x, 0.7);
            let station = model.station(point, locals[0], locals[1]);
            let (kinetic, _) = model.densities(point);
            with_air += usize::from(kinetic.airfoil.is_some());
            let mut fast = element::DensityDerivatives::zeros();
            kinetic.add_hessian(&mut fast, &f, &station);
            let mut reference = element::DensityDerivatives::zeros();
            element::add_hessian(&mut reference, &f, &station, &kinetic, 1.0);
            let scale = reference.hessian.amax().max(reference.gradient.amax());
            let worst = (fast.hessian - reference.hessian)
                .amax()
                .max((fast.gradient - reference.gradient).amax());
            assert!(
                worst <= 1e-12 * scale,
                "x = {}: {worst:e} of {scale:e}",
                point.x
            );
        }
        assert!(with_air > 0, "no point with an airfoil was checked");
    }

    /// The fields' values and rates without the field map are the map's, to the bit
    /// (the same products summed in the same order), and the map's rates are the full
    /// products dp ṗ + dv p̈ over all its rows (round-off only), at every spatial point
    /// of the baseline at a deformed, moving, accelerating state.
    #[test]
    fn fields_and_rates_without_the_map_are_the_maps() {
        let (model, p, pdot) = baseline_moving();
        let m = model.modes_kept();
        let pddot = DVector::from_fn(m, |i, _| 0.05 * (3.0 + i as f64).sin());
        for point in &model.points {
            let map = model.field_map(point, &p, &pdot);
            let rates = map.rates(&pdot, &pddot);
            let (f, direct) = model.field_values_and_rates(point, (&p, &pdot, &pddot));
            assert_eq!(f, map.f, "x = {}", point.x);
            assert_eq!(f, model.field_values(point, &p, &pdot), "x = {}", point.x);
            assert_eq!(direct, rates, "x = {}", point.x);
            let full = &map.dp * &pdot + &map.dv * &pddot;
            let scale = full.amax();
            assert!(scale > 0.0);
            for i in 0..FIELDS {
                assert!(
                    (rates[i] - full[i]).abs() <= 1e-14 * scale,
                    "x = {}, field {i}: {} against {}",
                    point.x,
                    rates[i],
                    full[i]
                );
            }
        }
    }
}
