//! Design derivatives of the residual and of the hub loads from the linearisations the
//! analysis keeps: the weak form's field forces and their Jacobians at the last Newton
//! Jacobian, the blade loads' Jacobians and the kinetic Hessians at the force-summation
//! points. Each design variable then costs products with small matrices at every point
//! instead of a dual-number pass through the section kinematics. The rates of the
//! momenta along the motion (which need the kinetic energy's third derivatives) are
//! linearised once per force-summation point, from their closed forms in many-direction
//! hyper-dual numbers; only a point whose mass moments a variable moves is evaluated
//! along it.
//!
//! A design variable changes the data of every point (the modes and the stretched
//! equilibrium) and the section of its element's points (its mass moments or
//! stiffnesses). The first enters through the field map, whose derivative is written out
//! here; the second through the energies, which are linear in the mass moments and in
//! the stiffnesses a design variable moves, so their gradients at the changed section
//! are gradients at the section's derivative.

// The loops over fields, modes and outputs index several arrays at once, as the formulas
// they implement do.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector, SMatrix};
use num_dual::{Dual, Dual64, DualSVec64};

use super::dual::{Real, jacobian, seeded};
use super::loads::{BladeLoadsAt, LoadHarmonics, PointLoads};
use super::motion::{AccelerationAt, PointForces};
use super::section::{AIRLOAD_SLOTS, LOAD_OUTPUTS, LOAD_VARS, LOCALS};
use super::trim::trim_equations;
use super::{Body, DesignTangent, ForwardFlight, Solution, SpatialPoint, map_point, point_key};
use crate::aero;
use crate::flight::{TRIM_VARIABLES, Trim};
use crate::lanes::HyperDualLanes;
use crate::structure::element::{self, FIELDS, KineticParts, MassMoments, field};

/// The fields at a point of a design tangent along the motion, and their derivatives
/// along a direction (the design's data change and a state change δp, δṗ, with p̈ held):
/// f, δf, ḟ, δḟ, and the foreshortening products the field map's Jacobians need.
struct FieldsAlong {
    f: [f64; FIELDS],
    df: [f64; FIELDS],
    fdot: [f64; FIELDS],
    dfdot: [f64; FIELDS],
    /// S p and S ṗ.
    sp: Vec<f64>,
    sv: Vec<f64>,
    /// δ(S p) and δ(S ṗ).
    dsp: Vec<f64>,
    dsv: Vec<f64>,
    /// S p̈; scratch: δS p, δS ṗ, δS p̈.
    sa: Vec<f64>,
    ds_p: Vec<f64>,
    ds_v: Vec<f64>,
    ds_a: Vec<f64>,
}

/// A design tangent's point data, values and derivative parts apart (contiguous, for the
/// products with the modal state): displacement fields (10 × m), rate fields (6 × m) and
/// foreshortening (m × m) by columns, and the equilibrium's fields.
struct PointData {
    displacement: [Vec<f64>; 2],
    rate: [Vec<f64>; 2],
    foreshortening: [Vec<f64>; 2],
    base: [[f64; 10]; 2],
    /// Whether the design moves the point's mass moments or stiffnesses ([`moved`]).
    moved: bool,
}

impl PointData {
    fn new(point: &SpatialPoint<Dual64>) -> Self {
        let split = |x: &DMatrix<Dual64>| {
            [
                x.as_slice().iter().map(|d| d.re).collect(),
                x.as_slice().iter().map(|d| d.eps).collect(),
            ]
        };
        PointData {
            displacement: split(&point.displacement),
            rate: split(&point.rate),
            foreshortening: split(&point.foreshortening),
            base: [point.base.map(|d| d.re), point.base.map(|d| d.eps)],
            moved: moved(point),
        }
    }
}

/// The plain part of [`FieldsAlong`] at one point of one time point.
struct PlainFields {
    f: [f64; FIELDS],
    fdot: [f64; FIELDS],
    sp: Vec<f64>,
    sv: Vec<f64>,
    sa: Vec<f64>,
}

/// The modal state along the motion at a time point and its change (δp, δṗ), if any.
struct StateAlong<'a> {
    p: &'a [f64],
    pdot: &'a [f64],
    pddot: &'a [f64],
    change: Option<(&'a [f64], &'a [f64])>,
}

impl FieldsAlong {
    /// Buffers for `m` modes.
    fn new(m: usize) -> Self {
        FieldsAlong {
            f: [0.0; FIELDS],
            df: [0.0; FIELDS],
            fdot: [0.0; FIELDS],
            dfdot: [0.0; FIELDS],
            sp: vec![0.0; m],
            sv: vec![0.0; m],
            dsp: vec![0.0; m],
            dsv: vec![0.0; m],
            sa: vec![0.0; m],
            ds_p: vec![0.0; m],
            ds_v: vec![0.0; m],
            ds_a: vec![0.0; m],
        }
    }

    /// Fills in the field map of [`ForwardFlight::field_map`] and its rate along the motion,
    /// with their derivatives, from the point's plain data and its change, in the state
    /// `s` (the buffers are reused: the
    /// derivatives visit every point of every time point for every design variable).
    /// The plain part (the dual numbers' values: the same for every design variable) is
    /// taken from `plain` where given.
    fn fill(&mut self, point: &PointData, s: &StateAlong, plain: Option<&PlainFields>) {
        let m = s.p.len();
        let out = self;
        match plain {
            Some(kept) => {
                (out.f, out.fdot) = (kept.f, kept.fdot);
                out.sp.copy_from_slice(&kept.sp);
                out.sv.copy_from_slice(&kept.sv);
                out.sa.copy_from_slice(&kept.sa);
            }
            None => out.fill_plain(point, s),
        }
        // The matrices are stored by columns: one column per mode. (The slices cut to m
        // let the inner loops run without bounds checks.)
        let [d, dd] = &point.displacement;
        let [r, dr] = &point.rate;
        let [fs, dfs] = &point.foreshortening;
        let (p, v, a) = (&s.p[..m], &s.pdot[..m], &s.pddot[..m]);
        // The data's change at the state held: δD p, δR ṗ, δS p and so on.
        let (mut df, mut dfdot) = (point.base[1], [0.0; 10]);
        for (j, dx) in dd.chunks_exact(10).enumerate() {
            for i in 0..10 {
                df[i] += dx[i] * p[j];
                dfdot[i] += dx[i] * v[j];
            }
        }
        let (mut dr_f, mut dr_fdot) = ([0.0; 6], [0.0; 6]);
        for (j, dx) in dr.chunks_exact(6).enumerate() {
            for i in 0..6 {
                dr_f[i] += dx[i] * v[j];
                dr_fdot[i] += dx[i] * a[j];
            }
        }
        // S is symmetric: its column i is its row i.
        for (i, dx) in dfs.chunks_exact(m).enumerate() {
            let dx = &dx[..m];
            let (mut dsp, mut dsv, mut dsa) = (0.0, 0.0, 0.0);
            for j in 0..m {
                dsp += dx[j] * p[j];
                dsv += dx[j] * v[j];
                dsa += dx[j] * a[j];
            }
            (out.ds_p[i], out.ds_v[i], out.ds_a[i]) = (dsp, dsv, dsa);
        }
        out.dsp.copy_from_slice(&out.ds_p);
        out.dsv.copy_from_slice(&out.ds_v);
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        // Foreshortening: u −= ½pᵀSp, u′ −= ½(v′² + w′²), u̇ −= pᵀSṗ.
        let mut d_psp_half = 0.5 * dot(p, &out.ds_p);
        let mut d_psv = dot(p, &out.ds_v);
        let mut d_rate = dot(v, &out.ds_v) + dot(p, &out.ds_a);
        // The state's change at the data held: D δp, R δṗ, S δp and so on.
        if let Some((dp, dv)) = s.change {
            let (dp, dv) = (&dp[..m], &dv[..m]);
            for (j, x) in d.chunks_exact(10).enumerate() {
                for i in 0..10 {
                    df[i] += x[i] * dp[j];
                    dfdot[i] += x[i] * dv[j];
                }
            }
            for (j, x) in r.chunks_exact(6).enumerate() {
                for i in 0..6 {
                    dr_f[i] += x[i] * dv[j];
                }
            }
            for (i, x) in fs.chunks_exact(m).enumerate() {
                let x = &x[..m];
                let (mut sdp, mut sdv) = (0.0, 0.0);
                for j in 0..m {
                    sdp += x[j] * dp[j];
                    sdv += x[j] * dv[j];
                }
                out.dsp[i] += sdp;
                out.dsv[i] += sdv;
            }
            d_psp_half += dot(&out.sp, dp);
            d_psv += dot(&out.sv, dp) + dot(&out.sp, dv);
            d_rate += 2.0 * dot(&out.sv, dv) + dot(&out.sa, dp);
        }
        out.df[..10].copy_from_slice(&df);
        out.dfdot[..10].copy_from_slice(&dfdot);
        out.df[field::RATE0..].copy_from_slice(&dr_f);
        out.dfdot[field::RATE0..].copy_from_slice(&dr_fdot);
        let (u, u1, r0) = (field::U, field::U1, field::RATE0);
        out.df[u] -= d_psp_half;
        out.dfdot[u] -= d_psv;
        out.df[r0] -= d_psv;
        out.dfdot[r0] -= d_rate;
        let (v1, w1) = (out.f[field::V1], out.f[field::W1]);
        let (dv1, dw1) = (out.df[field::V1], out.df[field::W1]);
        let (v1d, w1d) = (out.fdot[field::V1], out.fdot[field::W1]);
        let (dv1d, dw1d) = (out.dfdot[field::V1], out.dfdot[field::W1]);
        out.df[u1] -= v1 * dv1 + w1 * dw1;
        out.dfdot[u1] -= dv1 * v1d + v1 * dv1d + dw1 * w1d + w1 * dw1d;
    }

    /// The plain part of [`Self::fill`]: the fields, their rates and S p, S ṗ, S p̈.
    fn fill_plain(&mut self, point: &PointData, s: &StateAlong) {
        let m = s.p.len();
        let out = self;
        for i in 0..10 {
            (out.f[i], out.fdot[i]) = (point.base[0][i], 0.0);
        }
        for (j, column) in point.displacement[0].chunks_exact(10).enumerate() {
            for (i, x) in column.iter().enumerate() {
                out.f[i] += x * s.p[j];
                out.fdot[i] += x * s.pdot[j];
            }
        }
        for k in field::RATE0..FIELDS {
            (out.f[k], out.fdot[k]) = (0.0, 0.0);
        }
        for (j, column) in point.rate[0].chunks_exact(6).enumerate() {
            for (i, x) in column.iter().enumerate() {
                out.f[field::RATE0 + i] += x * s.pdot[j];
                out.fdot[field::RATE0 + i] += x * s.pddot[j];
            }
        }
        for (i, row) in point.foreshortening[0].chunks_exact(m).enumerate() {
            let (mut sp, mut sv, mut sa) = (0.0, 0.0, 0.0);
            for (j, x) in row.iter().enumerate() {
                sp += x * s.p[j];
                sv += x * s.pdot[j];
                sa += x * s.pddot[j];
            }
            (out.sp[i], out.sv[i], out.sa[i]) = (sp, sv, sa);
        }
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let (psp, psv) = (dot(s.p, &out.sp), dot(s.p, &out.sv));
        let (u, u1, r0) = (field::U, field::U1, field::RATE0);
        out.f[u] -= 0.5 * psp;
        out.fdot[u] -= psv;
        out.f[r0] -= psv;
        out.fdot[r0] -= dot(s.pdot, &out.sv) + dot(s.p, &out.sa);
        let (v1, w1) = (out.f[field::V1], out.f[field::W1]);
        let (v1d, w1d) = (out.fdot[field::V1], out.fdot[field::W1]);
        out.f[u1] -= 0.5 * (v1 * v1 + w1 * w1);
        out.fdot[u1] -= v1 * v1d + w1 * w1d;
    }

    /// The plain part of a point's fields, to keep for [`Self::fill`].
    fn plain(&self) -> PlainFields {
        PlainFields {
            f: self.f,
            fdot: self.fdot,
            sp: self.sp.clone(),
            sv: self.sv.clone(),
            sa: self.sa.clone(),
        }
    }

    /// Adds `w`·δ(∂f/∂p)ᵀ x to `out`: the field map's change against a fixed vector.
    fn add_displacement_change_transpose(
        &self,
        point: &PointData,
        x: &[f64; FIELDS],
        w: f64,
        out: &mut [f64],
    ) {
        let (u, u1, r0) = (field::U, field::U1, field::RATE0);
        let (v1, w1) = (self.f[field::V1], self.f[field::W1]);
        let (dv1, dw1) = (self.df[field::V1], self.df[field::W1]);
        let [d, dd] = &point.displacement;
        let columns = d.chunks_exact(10).zip(dd.chunks_exact(10));
        for (j, (o, (column, d_column))) in out.iter_mut().zip(columns).enumerate() {
            let mut sum = 0.0;
            for i in 0..10 {
                sum += d_column[i] * x[i];
            }
            let (v1j, w1j) = (column[field::V1], column[field::W1]);
            let (dv1j, dw1j) = (d_column[field::V1], d_column[field::W1]);
            sum -= self.dsp[j] * x[u];
            sum -= (dv1 * v1j + v1 * dv1j + dw1 * w1j + w1 * dw1j) * x[u1];
            sum -= self.dsv[j] * x[r0];
            *o += w * sum;
        }
    }

    /// Adds `w`·(∂f/∂p)ᵀ δx to `out`: the plain field map against a change.
    fn add_displacement_transpose(
        &self,
        point: &PointData,
        dx: &[f64; FIELDS],
        w: f64,
        out: &mut [f64],
    ) {
        let (u, u1, r0) = (field::U, field::U1, field::RATE0);
        let (v1, w1) = (self.f[field::V1], self.f[field::W1]);
        for (j, (o, column)) in out
            .iter_mut()
            .zip(point.displacement[0].chunks_exact(10))
            .enumerate()
        {
            let mut sum = 0.0;
            for i in 0..10 {
                sum += column[i] * dx[i];
            }
            sum -= self.sp[j] * dx[u];
            sum -= (v1 * column[field::V1] + w1 * column[field::W1]) * dx[u1];
            sum -= self.sv[j] * dx[r0];
            *o += w * sum;
        }
    }

    /// Adds `w`·δ(∂f/∂ṗ)ᵀ x to `out`.
    fn add_rate_change_transpose(
        &self,
        point: &PointData,
        x: &[f64; FIELDS],
        w: f64,
        out: &mut [f64],
    ) {
        add_rate_columns(&point.rate[1], &self.dsp, x, w, out);
    }

    /// Adds `w`·(∂f/∂ṗ)ᵀ δx to `out`.
    fn add_rate_transpose(&self, point: &PointData, dx: &[f64; FIELDS], w: f64, out: &mut [f64]) {
        add_rate_columns(&point.rate[0], &self.sp, dx, w, out);
    }
}

/// Adds `w`·Aᵀx to `out` for the rate rows of a field map or of its change: A's column j
/// is `columns`' j-th six rates, with −`s`ⱼ in u̇ (the foreshortening's, u̇ −= pᵀSṗ).
fn add_rate_columns(columns: &[f64], s: &[f64], x: &[f64; FIELDS], w: f64, out: &mut [f64]) {
    let r0 = field::RATE0;
    for (j, (o, column)) in out.iter_mut().zip(columns.chunks_exact(6)).enumerate() {
        let mut sum = 0.0;
        for i in 0..6 {
            sum += column[i] * x[r0 + i];
        }
        sum -= s[j] * x[r0];
        *o += w * sum;
    }
}

/// Length of a point's local inputs y = (f, ℓ, ḟ, ℓ̇): the fields and locals, then their
/// rates along the motion.
const Y: usize = 2 * LOAD_VARS;

/// Where the rates start in y.
const RATES: usize = LOAD_VARS;

/// The entries of y the linearisation can depend on: the fields and locals, and the
/// rates of the kinetic variables (the energy sees no rate of u′, v″, w″, φ′ or of the
/// air velocity). The others' columns are zero, so products skip them.
const ACTIVE: [usize; 35] = {
    assert!(element::PITCH == FIELDS && element::PITCH_RATE == FIELDS + 1);
    let mut out = [0; 35];
    let mut i = 0;
    while i < LOAD_VARS {
        out[i] = i;
        i += 1;
    }
    // The pitch and pitch rate sit right after the fields in y as in the variables.
    let rates = element::KINETIC_VARIABLES;
    let mut j = 0;
    while j < rates.len() {
        out[LOAD_VARS + j] = RATES + rates[j];
        j += 1;
    }
    out
};

/// The kinetic variables the momenta are linearised along: all but the pitch and pitch
/// rate, whose columns are the twist's and twist rate's.
const SEED_VARIABLES: [usize; SEEDS] = {
    let mut out = [0; SEEDS];
    let (mut i, mut j) = (0, 0);
    while i < element::KINETIC_VARIABLES.len() {
        let slot = element::KINETIC_VARIABLES[i];
        if slot != element::PITCH && slot != element::PITCH_RATE {
            out[j] = slot;
            j += 1;
        }
        i += 1;
    }
    assert!(j == SEEDS);
    out
};

/// How many [`SEED_VARIABLES`] there are.
const SEEDS: usize = element::KINETIC_VARIABLES.len() - 2;

/// Each kinetic variable's lane among the [`SEED_VARIABLES`] (by its slot; zero for the
/// others). The section turns with θ + φ and at θ̇ + φ̇ and is otherwise blind to the
/// pitch: the pitch's and pitch rate's lanes are the twist's and twist rate's.
const LANE: [usize; element::VARS] = {
    let mut out = [0; element::VARS];
    let mut i = 0;
    while i < element::KINETIC_VARIABLES.len() {
        let slot = element::KINETIC_VARIABLES[i];
        let seed = if slot == element::PITCH {
            field::PHI
        } else if slot == element::PITCH_RATE {
            field::RATE0 + 5
        } else {
            slot
        };
        let mut lane = 0;
        while SEED_VARIABLES[lane] != seed {
            lane += 1;
        }
        out[slot] = lane;
        i += 1;
    }
    out
};

/// The kinetic energy's gradient in the six rates and the section momenta of a point.
struct Momenta<S> {
    /// The kinetic energy per unit mass moment ([`element::kinetic_bases`]), by part.
    bases: KineticParts<[S; 4]>,
    rates: [S; 6],
    linear: [S; 3],
    angular: [S; 3],
    linear_am: [S; 3],
    angular_am: [S; 3],
}

/// The equations of motion and the root loads at one spatial point of one
/// force-summation point, linearised in the point's inputs y (weighted by the point's
/// quadrature weight).
struct MotionPoint {
    /// The root loads' change per unit change of each [`ACTIVE`] entry of y, with the
    /// accelerations' answer folded in: ∂L/∂y + Q ∂E/∂y, Q the time point's
    /// [`MotionLinearisation::acceleration_loads`]. Six sums per change δy instead of
    /// m + 6.
    d_history: [[f64; 6]; ACTIVE.len()],
    /// The kinetic gradient's rate Ġ at the rate fields (zero elsewhere).
    gdot: [f64; FIELDS],
    /// The kinetic gradient at u̇.
    g0: f64,
    /// The field forces ∂L/∂f + Q.
    force: [f64; FIELDS],
    /// The kinetic gradient per unit mass moment.
    bases: KineticBases,
    /// The plain fields.
    plain: PlainFields,
}

/// [`ForwardFlight::motion_linearisation`]: by force-summation point, then spatial point
/// of the model; with the locals along the motion.
pub struct MotionLinearisation {
    points: Vec<Vec<MotionPoint>>,
    locals: LocalsAlong,
    /// At each force-summation point, what a change δE of the equations of motion at
    /// fixed accelerations does to the root loads once the accelerations answer it:
    /// δp̈ = −M⁻¹δE moves the momenta by (∂P/∂ṗ) δp̈, and the loads are minus their rates,
    /// so δL = Q δE with Q = (∂P/∂ṗ) M⁻¹ (6 × m).
    acceleration_loads: Vec<DMatrix<f64>>,
}

/// The gradients of the kinetic energy per unit of each mass moment at a point
/// ([`element::kinetic_basis_gradients_of_parts`]), by part of the kinetic energy.
type KineticBases = KineticParts<[nalgebra::SVector<f64, { element::VARS }>; 4]>;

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

/// One spatial point's share of the mean hub loads' linearisation: their derivatives
/// with respect to the point's data (base fields, displacement and rate fields per mode,
/// foreshortening matrix) and mass moments, summed over the time points.
struct MeanCoefficients {
    base: [[f64; 6]; 10],
    displacement: Vec<[f64; 6]>,
    rate: Vec<[f64; 6]>,
    foreshortening: Vec<[f64; 6]>,
    /// By part of the kinetic energy.
    moments: KineticParts<[[f64; 6]; 4]>,
}

/// [`ForwardFlight::mean_linearisation`]: by spatial point of the model.
pub struct MeanLinearisation(Vec<MeanCoefficients>);

/// Every design tangent's [`PointData`], by variable then point.
fn point_data(tangents: &[DesignTangent]) -> Vec<Vec<PointData>> {
    tangents
        .iter()
        .map(|t| t.points.iter().map(PointData::new).collect())
        .collect()
}

/// Whether a design moves a point's mass moments or stiffnesses: all the energies see of
/// its section. (The parts of the kinetic energy split the section's mass moments by its
/// mass and radii of gyration, which move only with the moments themselves.)
fn moved(point: &SpatialPoint<Dual64>) -> bool {
    let (stiffness, mass) = match &point.body {
        Body::Section(s, _) => {
            let k = s.stiffness_moments().map(|x| x.eps);
            (k != k.map(|_| 0.0), s.mass_moments().map(|x| x.eps))
        }
        Body::Point(m) => (false, m.map(|x| x.eps)),
        Body::Hinge(_) => return false,
    };
    stiffness || mass != mass.map(|_| 0.0)
}

/// `y += a x` for a matrix with the fields as rows.
fn add_product<const C: usize>(y: &mut [f64; FIELDS], a: &SMatrix<f64, FIELDS, C>, x: &[f64; C]) {
    for (i, yi) in y.iter_mut().enumerate() {
        let mut s = 0.0;
        for (j, xj) in x.iter().enumerate() {
            s += a[(i, j)] * xj;
        }
        *yi += s;
    }
}

/// The locals (pitch, pitch rate, air velocity) and their rates along the motion at a
/// point, with their derivatives in the trim.
struct LocalsAt {
    value: [f64; LOCALS],
    rate: [f64; LOCALS],
    d_value: SMatrix<f64, LOCALS, TRIM_VARIABLES>,
    d_rate: SMatrix<f64, LOCALS, TRIM_VARIABLES>,
}

/// [`LocalsAt`] at every spatial point of the model at every force-summation point of a
/// trim: they depend on the trim alone, so all design variables share them.
struct LocalsAlong(Vec<Vec<LocalsAt>>);

impl ForwardFlight {
    /// The derivative parts of a point's mass moments, by part of the kinetic energy
    /// (none for a massless hinge).
    fn mass_change(&self, point: &SpatialPoint<Dual64>) -> Option<KineticParts<MassMoments<f64>>> {
        self.inertia(point).map(|k| k.moments_map(|x| x.eps))
    }

    /// The gradients of the kinetic bases of the parts of a point's kinetic energy.
    fn kinetic_bases_at<T: Real>(
        &self,
        point: &SpatialPoint<T>,
        f: &[f64; FIELDS],
        station: &element::Station<f64>,
    ) -> KineticBases {
        let parts = self
            .inertia(point)
            .map_or(KineticParts::whole(()), |k| k.map(|_| ()));
        element::kinetic_basis_gradients_of_parts(&parts, f, station)
    }

    /// The locals along the motion at every force-summation point, for
    /// [`Self::load_harmonics_kept`].
    fn locals_along(&self, trim: &Trim) -> LocalsAlong {
        let shapes = self.mesh.points_with(&self.loads_rule);
        LocalsAlong(
            shapes
                .iter()
                .map(|shape| {
                    self.points
                        .iter()
                        .map(|point| self.locals_along_at(trim, point.x, shape.psi))
                        .collect()
                })
                .collect(),
        )
    }

    fn locals_along_at(&self, trim: &Trim, x: f64, psi: f64) -> LocalsAt {
        // The trim seeded in its own directions, the azimuth carrying the rate.
        let trim = seeded(trim.to_array()).map(Dual::from_re);
        let azimuth = Dual::new(DualSVec64::from_re(psi), DualSVec64::from_re(1.0));
        let along = self.locals_at(&trim, x, azimuth);
        LocalsAt {
            value: along.map(|x| x.re.re),
            rate: along.map(|x| x.eps.re),
            d_value: jacobian(&along.map(|x| x.re)),
            d_rate: jacobian(&along.map(|x| x.eps)),
        }
    }

    /// For each point of a design tangent, the index of the same point of the plain
    /// model: none for a point mass that only the design adds (zero at the baseline).
    fn plain_indices(&self, tangent: &DesignTangent) -> Vec<Option<usize>> {
        let keys: Vec<_> = self.points.iter().map(point_key).collect();
        tangent
            .points
            .iter()
            .map(|q| {
                let key = point_key(q);
                keys.iter().position(|k| *k == key)
            })
            .collect()
    }

    /// For each variable and each point of the plain model, the variable's point there.
    fn by_plain_point(&self, plain: &[Vec<Option<usize>>]) -> Vec<Vec<Option<usize>>> {
        plain
            .iter()
            .map(|indices| {
                let mut out = vec![None; self.points.len()];
                for (s, c) in indices.iter().enumerate() {
                    if let Some(c) = c {
                        out[*c] = Some(s);
                    }
                }
                out
            })
            .collect()
    }

    /// The change of the field forces ∂L/∂f that a design makes at fixed fields: its
    /// mass moments' and stiffnesses' derivatives. The kinetic energy is linear in the
    /// mass moments and the strain energy in the stiffnesses a design variable moves, so
    /// the change is the gradient of the energies at the derivative parts (exact; the
    /// strain part is taken in dual numbers, which would also hold beyond linearity).
    fn section_force_change(
        &self,
        point: &SpatialPoint<Dual64>,
        f: &[f64; FIELDS],
        (pitch, pitch_rate): (f64, f64),
        bases: Option<&KineticBases>,
        out: &mut [f64; FIELDS],
    ) {
        let Some(moments) = self.mass_change(point) else {
            return;
        };
        let own;
        let bases = match bases {
            Some(b) => b,
            None => {
                own = self.kinetic_bases_at(point, f, &self.station(point, pitch, pitch_rate));
                &own
            }
        };
        for (part, part_moments) in bases.zip(&moments) {
            for (basis, moment) in part.iter().zip(part_moments.to_array()) {
                for (o, gi) in out.iter_mut().zip(basis.iter()) {
                    *o += moment * gi;
                }
            }
        }
        if let Body::Section(section, _) = &point.body {
            let fd = f.map(Dual64::from);
            let st = self.station(point, Dual64::from(pitch), Dual64::from(pitch_rate));
            let strain = element::strain_gradient(&fd, section, &st);
            for (o, s) in out.iter_mut().zip(strain) {
                *o -= s.eps;
            }
        }
    }

    /// The weak form's [`WeakFormLinearisation`] at a solution.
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
        let loads = &solution.weak_form.loads;
        let mean = self.mean_linearisation(&solution.nodal, &solution.trim, loads);
        let (mean_loads, _) = super::hub_loads::mean_hub_loads(self, loads);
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
                let kept = &solution.weak_form.points[k][c];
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
        let loads = &solution.weak_form.loads;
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

    /// The mean hub loads on the time points of `loads` (fixed state) linearised in
    /// every spatial point's data and mass moments, for [`Self::mean_loads_partial`]: the
    /// data a design changes do not depend on time, so the sum over the time points is
    /// taken once for all design variables.
    pub fn mean_linearisation(
        &self,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        loads: &[BladeLoadsAt],
    ) -> MeanLinearisation {
        let m = nodal.ncols();
        let t = trim.to_array();
        let mut points: Vec<MeanCoefficients> = self
            .points
            .iter()
            .map(|point| MeanCoefficients {
                base: [[0.0; 6]; 10],
                displacement: vec![[0.0; 6]; 10 * m],
                rate: vec![[0.0; 6]; 6 * m],
                foreshortening: vec![[0.0; 6]; m * m],
                moments: self
                    .inertia(point)
                    .map_or(KineticParts::whole(()), |k| k.map(|_| ()))
                    .map(|_| [[0.0; 6]; 4]),
            })
            .collect();
        for at in loads {
            let (p, pdot) = self.modal_state(nodal, &at.shape);
            let weights = super::hub_loads::mean_weights(at.psi, self.flight.blades) * at.weight;
            let w: [[f64; LOAD_OUTPUTS]; 6] =
                std::array::from_fn(|o| std::array::from_fn(|q| weights[(o, q)]));
            for ((point, kept), out) in self.points.iter().zip(&at.points).zip(&mut points) {
                let f = self.field_map(point, &p, &pdot).f;
                // ∂mean/∂f at this point, with u′'s foreshortening folded into v′ and w′.
                let mut c = [[0.0; 6]; FIELDS];
                for (i, ci) in c.iter_mut().enumerate() {
                    let column: [f64; LOAD_OUTPUTS] =
                        std::array::from_fn(|q| kept.jacobian[(q, i)]);
                    for (co, wo) in ci.iter_mut().zip(&w) {
                        *co =
                            point.weight * wo.iter().zip(&column).map(|(a, b)| a * b).sum::<f64>();
                    }
                }
                for o in 0..6 {
                    let cu1 = c[field::U1][o];
                    c[field::V1][o] -= cu1 * f[field::V1];
                    c[field::W1][o] -= cu1 * f[field::W1];
                }
                let add = |to: &mut [f64; 6], c: &[f64; 6], x: f64| {
                    for (t, c) in to.iter_mut().zip(c) {
                        *t += c * x;
                    }
                };
                for i in 0..10 {
                    add(&mut out.base[i], &c[i], 1.0);
                    for j in 0..m {
                        add(&mut out.displacement[i * m + j], &c[i], p[j]);
                    }
                }
                for r in 0..6 {
                    for j in 0..m {
                        add(&mut out.rate[r * m + j], &c[field::RATE0 + r], pdot[j]);
                    }
                }
                let (cu, cr) = (&c[field::U], &c[field::RATE0]);
                for i in 0..m {
                    for j in 0..m {
                        let to = &mut out.foreshortening[i * m + j];
                        add(to, cu, -0.5 * p[i] * p[j]);
                        add(to, cr, -p[i] * pdot[j]);
                    }
                }
                if matches!(point.body, Body::Hinge(_)) {
                    continue;
                }
                // The momenta per unit mass moment (the airloads do not depend on them).
                let locals = self.locals_at(&t, point.x, at.psi);
                let station = self.station(point, locals[0], locals[1]);
                let motion = element::section_motion(&f, &station);
                let motions = KineticParts::of(&out.moments, &f, &station, motion);
                let add_bases = |motion: &element::SectionMotion<f64>,
                                 bases: &mut [[f64; 6]; 4]| {
                    for (b, basis) in bases.iter_mut().enumerate() {
                        let moments = MassMoments::from_array(std::array::from_fn(|k| {
                            if k == b { 1.0 } else { 0.0 }
                        }));
                        let (lin, ang) = element::momentum(motion, &moments);
                        for (o, x) in basis.iter_mut().enumerate() {
                            *x += point.weight
                                * (0..3)
                                    .map(|q| w[o][6 + q] * lin[q] + w[o][9 + q] * ang[q])
                                    .sum::<f64>();
                        }
                    }
                };
                add_bases(&motions.whole, &mut out.moments.whole);
                if let (Some(motion), Some(bases)) =
                    (&motions.torsional, &mut out.moments.torsional)
                {
                    add_bases(motion, bases);
                }
            }
        }
        MeanLinearisation(points)
    }

    /// The partial derivative of the mean hub loads on the time points of `loads` with
    /// respect to a design variable at fixed state, from their linearisation
    /// ([`Self::mean_linearisation`]): equal to [`Self::mean_hub_loads_with`] with the
    /// tangent on the force-summation points.
    pub fn mean_loads_partial(
        &self,
        tangent: &DesignTangent,
        linearisation: &MeanLinearisation,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        loads: &[BladeLoadsAt],
    ) -> [f64; 6] {
        let m = nodal.ncols();
        let plain = self.plain_indices(tangent);
        let mut mean = [0.0; 6];
        let mut add = |coefficient: &[f64; 6], change: f64| {
            for (x, c) in mean.iter_mut().zip(coefficient) {
                *x += c * change;
            }
        };
        for (s, point) in tangent.points.iter().enumerate() {
            let moments = self.mass_change(point);
            let Some(c) = plain[s] else {
                // A point mass only the design adds: its momenta at its moments' change.
                if let Some(change) = moments {
                    let added = self.added_point_mean(point, &change, nodal, trim, loads);
                    add(&added, 1.0);
                }
                continue;
            };
            let k = &linearisation.0[c];
            for i in 0..10 {
                add(&k.base[i], point.base[i].eps);
            }
            for (j, column) in point.displacement.as_slice().chunks_exact(10).enumerate() {
                for (i, x) in column.iter().enumerate() {
                    add(&k.displacement[i * m + j], x.eps);
                }
            }
            for (j, column) in point.rate.as_slice().chunks_exact(6).enumerate() {
                for (r, x) in column.iter().enumerate() {
                    add(&k.rate[r * m + j], x.eps);
                }
            }
            for (j, column) in point.foreshortening.as_slice().chunks_exact(m).enumerate() {
                for (i, x) in column.iter().enumerate() {
                    add(&k.foreshortening[i * m + j], x.eps);
                }
            }
            if let Some(change) = moments {
                for (bases, change) in k.moments.zip(&change) {
                    for (basis, x) in bases.iter().zip(change.to_array()) {
                        add(basis, x);
                    }
                }
            }
        }
        mean
    }

    /// The mean hub loads of a point mass's momenta at mass moments `moments`, on the
    /// time points of `loads`.
    fn added_point_mean(
        &self,
        point: &SpatialPoint<Dual64>,
        moments: &KineticParts<MassMoments<f64>>,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        loads: &[BladeLoadsAt],
    ) -> [f64; 6] {
        let m = nodal.ncols();
        let zero = vec![0.0; m];
        let t = trim.to_array();
        let mut fields = FieldsAlong::new(m);
        let data = PointData::new(point);
        let mut mean = [0.0; 6];
        for at in loads {
            let (p, pdot) = self.modal_state(nodal, &at.shape);
            let state = StateAlong {
                p: p.as_slice(),
                pdot: pdot.as_slice(),
                pddot: &zero,
                change: None,
            };
            fields.fill(&data, &state, None);
            let locals = self.locals_at(&t, point.x, at.psi);
            let station = self.station(point, locals[0], locals[1]);
            let motion = element::section_motion(&fields.f, &station);
            let motions = KineticParts::of(moments, &fields.f, &station, motion);
            let (lin, ang) = element::momentum_of_parts(&motions, moments);
            let w = super::hub_loads::mean_weights(at.psi, self.flight.blades) * at.weight;
            for (o, x) in mean.iter_mut().enumerate() {
                *x += point.weight
                    * (0..3)
                        .map(|q| w[(o, 6 + q)] * lin[q] + w[(o, 9 + q)] * ang[q])
                        .sum::<f64>();
            }
        }
        mean
    }

    /// The equations of motion and the root loads linearised at every spatial point of
    /// every force-summation point of the analysis, for [`Self::load_harmonics_kept`]:
    /// computed once, shared by all design variables.
    ///
    /// The rates of the momenta along the motion (the kinetic energy's gradient in the
    /// rates for the equations of motion, the section momenta for the root loads) are
    /// differentiated in the fields and locals by one evaluation of their closed forms
    /// in many-direction hyper-dual numbers ([`crate::lanes`]: an ε₁ per kinetic
    /// variable, ε₂ along the motion); the field
    /// forces' Jacobian comes from the kinetic Hessian kept by the accelerations, the
    /// closed-form elastic gradient in dual numbers and the airloads' Jacobian kept by
    /// the blade loads.
    pub fn motion_linearisation(
        &self,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        accelerations: &[AccelerationAt],
        loads: &[BladeLoadsAt],
    ) -> MotionLinearisation {
        let m = nodal.ncols();
        let locals = self.locals_along(trim);
        let shapes = self.mesh.points_with(&self.loads_rule);
        let acceleration_loads: Vec<DMatrix<f64>> = accelerations
            .iter()
            .zip(loads)
            .map(|(acc, at)| {
                // Rows 6.. and 12.. are the blade's and the air's momenta. M is symmetric:
                // Q's rows are M⁻¹ times (∂P/∂ṗ)'s rows.
                let rows: Vec<_> = (0..6)
                    .map(|row| {
                        let dp = DVector::from_fn(m, |j, _| {
                            at.d_pdot[(6 + row, j)] + at.d_pdot[(12 + row, j)]
                        });
                        acc.mass
                            .solve(&dp)
                            .expect("the modal mass matrix is positive definite")
                            .transpose()
                    })
                    .collect();
                DMatrix::from_rows(&rows)
            })
            .collect();
        let lifted: Vec<PointData> = self
            .points
            .iter()
            .map(|q| PointData::new(&map_point(q, Dual64::from)))
            .collect();
        let points = shapes
            .iter()
            .enumerate()
            .map(|(k, shape)| {
                let (p, pdot) = self.modal_state(nodal, shape);
                let acc = &accelerations[k];
                self.points
                    .iter()
                    .enumerate()
                    .map(|(c, point)| {
                        self.motion_point(
                            (point, &lifted[c]),
                            (&p, &pdot, &acc.pddot),
                            &acceleration_loads[k],
                            &locals.0[k][c],
                            &acc.points[c],
                            &loads[k].points[c],
                        )
                    })
                    .collect()
            })
            .collect();
        MotionLinearisation {
            points,
            locals,
            acceleration_loads,
        }
    }

    fn motion_point(
        &self,
        (point, lifted): (&SpatialPoint<f64>, &PointData),
        (p, pdot, pddot): (&DVector<f64>, &DVector<f64>, &DVector<f64>),
        acceleration_loads: &DMatrix<f64>,
        locals: &LocalsAt,
        forces: &PointForces,
        kept: &PointLoads,
    ) -> MotionPoint {
        let m = p.len();
        let map = self.field_map(point, p, pdot);
        let (l, ldot) = (locals.value, locals.rate);
        let plain = {
            let mut fields = FieldsAlong::new(m);
            let state = StateAlong {
                p: p.as_slice(),
                pdot: pdot.as_slice(),
                pddot: pddot.as_slice(),
                change: None,
            };
            fields.fill_plain(lifted, &state);
            fields.plain()
        };
        // One many-direction hyper-dual evaluation: ε₁ along each kinetic variable (its
        // lane), ε₂ along the motion, so ε₁ε₂ is the rate's derivative.
        let slot_value = |slot: usize| match slot {
            element::PITCH => (l[0], ldot[0]),
            element::PITCH_RATE => (l[1], ldot[1]),
            i => (plain.f[i], plain.fdot[i]),
        };
        // One evaluation with a first direction per seed (its lane) and the motion as the
        // second direction; each lane then reads as that seed's hyper-dual evaluation.
        type Lanes = HyperDualLanes<SEEDS>;
        // Set in place: built by std::array::from_fn, each would be moved through memory.
        let mut fields = [Lanes::constant(0.0); FIELDS];
        for (slot, x) in fields.iter_mut().enumerate() {
            (x.re, x.eps2) = slot_value(slot);
        }
        for (lane, &slot) in SEED_VARIABLES.iter().enumerate() {
            fields[slot].eps1[lane] = 1.0;
        }
        // The pitch and pitch rate plain: their columns are taken from φ and φ̇.
        let along = |(v, r): (f64, f64)| Lanes::variable(v, SEEDS, r);
        let station = self.station(
            point,
            along(slot_value(element::PITCH)),
            along(slot_value(element::PITCH_RATE)),
        );
        let momenta = self.momenta(point, &fields, &station, Lanes::from, true);
        // ∂/∂y of a value, and of its rate along the motion: a variable's slot is its
        // place in y (the pitch and pitch rate follow the fields in both, see ACTIVE).
        let value_row = |x: &Lanes| -> [f64; Y] {
            let mut row = [0.0; Y];
            for slot in element::KINETIC_VARIABLES {
                row[slot] = x.eps1[LANE[slot]];
            }
            row
        };
        let rate_row = |x: &Lanes| -> [f64; Y] {
            let mut row = [0.0; Y];
            for slot in element::KINETIC_VARIABLES {
                row[slot] = x.eps1eps2[LANE[slot]];
                row[RATES + slot] = x.eps1[LANE[slot]];
            }
            row
        };
        // The field forces' Jacobian: kinetic Hessian, minus the elastic one, plus the
        // airloads'.
        let mut d_force = [[0.0; Y]; FIELDS];
        for (i, row) in d_force.iter_mut().enumerate() {
            for j in 0..element::VARS {
                row[j] = forces.kinetic_hessian[(i, j)];
            }
        }
        match &point.body {
            Body::Section(section, airfoil) => {
                let section = section.map(Dual64::from);
                for slot in element::STRAIN_VARIABLES {
                    let d =
                        |s: usize| Dual64::new(slot_value(s).0, if s == slot { 1.0 } else { 0.0 });
                    let f: [Dual64; FIELDS] = std::array::from_fn(d);
                    let st = self.station(point, d(element::PITCH), Dual64::from(l[1]));
                    let strain = element::strain_gradient(&f, &section, &st);
                    for (row, g) in d_force.iter_mut().zip(&strain) {
                        row[slot] -= g.eps;
                    }
                }
                if airfoil.is_some() {
                    for (k, &slot) in AIRLOAD_SLOTS.iter().enumerate() {
                        for j in 0..LOAD_VARS {
                            d_force[slot][j] += kept.airloads[(k, j)];
                        }
                    }
                }
            }
            Body::Hinge(h) => {
                d_force[field::V1][field::V1] -= h.lag;
                d_force[field::W1][field::W1] -= h.flap;
            }
            Body::Point(_) => {}
        }
        let w = point.weight;
        // ∂L/∂y = w [∂f_aero/∂y − k × ∂P/∂y − ∂Ṗ/∂y − ∂ṗ_am/∂y], forces then moments.
        let mut d_loads = [[0.0; Y]; 6];
        for block in 0..2 {
            let (own, air) = if block == 0 {
                (&momenta.linear, &momenta.linear_am)
            } else {
                (&momenta.angular, &momenta.angular_am)
            };
            let values = [value_row(&own[0]), value_row(&own[1])];
            for i in 0..3 {
                let (own_rate, air_rate) = (rate_row(&own[i]), rate_row(&air[i]));
                for y in 0..Y {
                    let aero = if y < LOAD_VARS {
                        kept.jacobian[(3 * block + i, y)]
                    } else {
                        0.0
                    };
                    let k_cross = match i {
                        0 => -values[1][y],
                        1 => values[0][y],
                        _ => 0.0,
                    };
                    d_loads[3 * block + i][y] = w * (aero - k_cross - own_rate[y] - air_rate[y]);
                }
            }
        }
        let mut gdot = [0.0; FIELDS];
        for (r, x) in momenta.rates.iter().enumerate() {
            gdot[field::RATE0 + r] = x.eps2;
        }
        // The kinetic bases' gradients are the evaluations' first directional derivatives.
        let bases = momenta.bases.map(|part| {
            let mut bases = [nalgebra::SVector::<f64, { element::VARS }>::zeros(); 4];
            for slot in element::KINETIC_VARIABLES {
                for (b, x) in bases.iter_mut().zip(part) {
                    b[slot] = x.eps1[LANE[slot]];
                }
            }
            bases
        });
        // The accelerations' share Q ∂E/∂y, with ∂E/∂y = w [(∂f/∂ṗ)ᵀ ∂Ġ/∂y − (Sṗ) ∂G_u̇/∂y
        // − (∂f/∂p)ᵀ ∂g/∂y]: Q taken into the field map's columns first, so ∂E/∂y itself
        // (m rows) is never formed.
        let folded = |column: &dyn Fn(usize) -> f64| -> [f64; 6] {
            std::array::from_fn(|row| {
                w * (0..m)
                    .map(|j| acceleration_loads[(row, j)] * column(j))
                    .sum::<f64>()
            })
        };
        let mut d_history = [[0.0; 6]; Y];
        for (y, column) in d_history.iter_mut().enumerate() {
            for (d, loads) in column.iter_mut().zip(&d_loads) {
                *d = loads[y];
            }
        }
        let mut add = |q: [f64; 6], row: &[f64]| {
            for (column, x) in d_history.iter_mut().zip(row) {
                for (d, q) in column.iter_mut().zip(&q) {
                    *d += q * x;
                }
            }
        };
        for r in 0..6 {
            let rate_row = rate_row(&momenta.rates[r]);
            add(folded(&|j| map.dv[(field::RATE0 + r, j)]), &rate_row);
        }
        // The field forces and G_u̇ depend on the fields and locals, not their rates.
        let g0_row = value_row(&momenta.rates[0]);
        add(folded(&|j| -plain.sv[j]), &g0_row[..LOAD_VARS]);
        for (i, row) in d_force.iter().enumerate() {
            if (0..m).any(|j| map.dp[(i, j)] != 0.0) {
                add(folded(&|j| -map.dp[(i, j)]), &row[..LOAD_VARS]);
            }
        }
        let d_history = ACTIVE.map(|y| d_history[y]);
        MotionPoint {
            d_history,
            gdot,
            g0: momenta.rates[0].re,
            force: forces.force,
            bases,
            plain,
        }
    }

    /// The kinetic energy's gradient in the rates and the section momenta (with the
    /// apparent mass's, where `air`) of a point, in any number type.
    fn momenta<S: crate::lanes::Kinematic, T: Real>(
        &self,
        point: &SpatialPoint<T>,
        fields: &[S; FIELDS],
        station: &element::Station<S>,
        lift: impl Fn(T) -> S + Copy,
        air: bool,
    ) -> Momenta<S> {
        let zero = [S::zero(); 3];
        let mut out = Momenta {
            bases: KineticParts::whole([S::zero(); 4]),
            rates: [S::zero(); 6],
            linear: zero,
            angular: zero,
            linear_am: zero,
            angular_am: zero,
        };
        let Some(inertia) = self.inertia(point) else {
            return out;
        };
        let inertia = inertia.moments_map(lift);
        let airfoil = match &point.body {
            Body::Section(_, a) => *a,
            _ => None,
        };
        let motion = element::section_motion(fields, station);
        let directions = element::rate_directions(fields, station);
        let motions = KineticParts::of(&inertia, fields, station, motion);
        let part_directions =
            element::rate_directions_of_parts(&inertia, fields, station, directions);
        out.bases = motions.map(element::kinetic_bases);
        out.rates = element::kinetic_rate_gradient_of_parts(&motions, &part_directions, &inertia);
        (out.linear, out.angular) = element::momentum_of_parts(&motions, &inertia);
        if let (Some(a), true) = (&airfoil, air) {
            let am = aero::apparent_mass_rate_gradient(a, &motion, &directions);
            for (g, x) in out.rates.iter_mut().zip(am) {
                *g = *g + x;
            }
            (out.linear_am, out.angular_am) = aero::apparent_mass_momentum(a, &motion);
        }
        out
    }

    /// The total derivatives of the load harmonics along design variables, given the
    /// derivatives of the converged state (nodal values node by node, then the trim),
    /// from the analysis's linearisation ([`Self::motion_linearisation`]): equal to
    /// [`Self::load_harmonics_derivative`] for each. All variables are taken together,
    /// point by point, so that each point's linearisation is read once.
    ///
    /// At each force-summation point the equations of motion's change at p̈ held gives
    /// the accelerations' change δp̈ = −M⁻¹δE; the root loads' change follows with the
    /// momenta's dependence on p̈ (∂P/∂ṗ, from the blade loads) for δp̈. For the change
    /// of the point's inputs y that is folded into the linearisation (six sums per point
    /// and variable); the field map's and the section's own changes of δE go through
    /// the same fold, Q δE, once per time point. A design's
    /// change of a section's mass moments enters through the momenta at the changed
    /// moments (they are linear in them), evaluated along the motion in dual numbers.
    #[allow(clippy::too_many_arguments)]
    pub fn load_harmonics_kept(
        &self,
        tangents: &[DesignTangent],
        d_states: &[DVector<f64>],
        nodal: &DMatrix<f64>,
        trim: &Trim,
        accelerations: &[AccelerationAt],
        linearisation: &MotionLinearisation,
    ) -> Vec<LoadHarmonics<f64>> {
        let m = nodal.ncols();
        let n_resp = self.mesh.nodes() * m;
        let shapes = self.mesh.points_with(&self.loads_rule);
        let (nk, nv) = (shapes.len(), tangents.len());
        let states: Vec<_> = shapes
            .iter()
            .map(|shape| self.modal_state(nodal, shape))
            .collect();
        // Each variable's state change at every force-summation point, and its trim change.
        let changes: Vec<Vec<_>> = d_states
            .iter()
            .map(|dz| {
                let d_nodal = DMatrix::from_fn(nodal.nrows(), m, |i, j| dz[i * m + j]);
                shapes
                    .iter()
                    .map(|shape| self.modal_state(&d_nodal, shape))
                    .collect()
            })
            .collect();
        let d_trims: Vec<SMatrix<f64, TRIM_VARIABLES, 1>> = d_states
            .iter()
            .map(|dz| SMatrix::from_fn(|k, _| dz[n_resp + k]))
            .collect();
        let plain: Vec<Vec<Option<usize>>> =
            tangents.iter().map(|t| self.plain_indices(t)).collect();
        let at_plain = self.by_plain_point(&plain);
        let data = point_data(tangents);
        let state = |k: usize, v: usize| {
            let (p, pdot) = &states[k];
            let (dp, dpdot) = &changes[v][k];
            StateAlong {
                p: p.as_slice(),
                pdot: pdot.as_slice(),
                pddot: accelerations[k].pddot.as_slice(),
                change: Some((dp.as_slice(), dpdot.as_slice())),
            }
        };
        let mut fields = FieldsAlong::new(m);
        // The equations of motion's and the root loads' changes by time point and variable.
        let mut de = vec![vec![0.0; m]; nk * nv];
        let mut d_loads = vec![[0.0; 6]; nk * nv];
        // Point by point, so that a point's linearisation and each variable's data at it
        // are read once for all variables and time points.
        for c in 0..self.points.len() {
            for k in 0..nk {
                let kept = &linearisation.points[k][c];
                let locals = &linearisation.locals.0[k][c];
                for v in 0..nv {
                    let Some(s) = at_plain[v][c] else { continue };
                    let point = &tangents[v].points[s];
                    let data = &data[v][s];
                    fields.fill(data, &state(k, v), Some(&kept.plain));
                    let w = point.weight;
                    let (dl, dldot) = (locals.d_value * d_trims[v], locals.d_rate * d_trims[v]);
                    let mut full = [0.0; Y];
                    full[..FIELDS].copy_from_slice(&fields.df);
                    full[RATES..RATES + FIELDS].copy_from_slice(&fields.dfdot);
                    for i in 0..LOCALS {
                        full[FIELDS + i] = dl[i];
                        full[RATES + FIELDS + i] = dldot[i];
                    }
                    let dy: [f64; ACTIVE.len()] = std::array::from_fn(|i| full[ACTIVE[i]]);
                    let (de, d_loads) = (&mut de[k * nv + v], &mut d_loads[k * nv + v]);
                    for (column, x) in kept.d_history.iter().zip(&dy) {
                        for (d, a) in d_loads.iter_mut().zip(column) {
                            *d += a * x;
                        }
                    }
                    for (e, dsv) in de.iter_mut().zip(&fields.dsv) {
                        *e -= w * dsv * kept.g0;
                    }
                    // The field map's change against the kept values: (δ∂f/∂ṗ)ᵀĠ and
                    // −(δ∂f/∂p)ᵀg.
                    fields.add_rate_change_transpose(data, &kept.gdot, w, de);
                    let minus_force = kept.force.map(|x| -x);
                    fields.add_displacement_change_transpose(data, &minus_force, w, de);
                    if data.moved {
                        let section = (locals, Some(&kept.bases));
                        self.add_section_change((point, data), &fields, section, w, de, d_loads);
                    }
                }
            }
        }
        // Points only a design adds (a point mass at zero non-structural mass): their
        // section change alone, with their own locals.
        for (v, tangent) in tangents.iter().enumerate() {
            for (s, point) in tangent.points.iter().enumerate() {
                if plain[v][s].is_some() || !data[v][s].moved {
                    continue;
                }
                for (k, shape) in shapes.iter().enumerate() {
                    fields.fill(&data[v][s], &state(k, v), None);
                    let locals = self.locals_along_at(trim, point.x, shape.psi);
                    let (de, d_loads) = (&mut de[k * nv + v], &mut d_loads[k * nv + v]);
                    let section = (&locals, None);
                    let at = (point, &data[v][s]);
                    self.add_section_change(at, &fields, section, point.weight, de, d_loads);
                }
            }
        }
        (0..nv)
            .map(|v| {
                let history: Vec<[f64; 6]> = (0..nk)
                    .map(|k| {
                        let q = &linearisation.acceleration_loads[k];
                        let de = &de[k * nv + v];
                        let mut d = d_loads[k * nv + v];
                        for (row, d) in d.iter_mut().enumerate() {
                            *d += (0..m).map(|j| q[(row, j)] * de[j]).sum::<f64>();
                        }
                        d
                    })
                    .collect();
                self.harmonics_of(&shapes, &history)
            })
            .collect()
    }

    /// Adds what a design's change of a point's mass moments and stiffnesses does to the
    /// equations of motion and the root loads at fixed fields: the momenta and the field
    /// forces at the derivative parts (both linear in them).
    fn add_section_change(
        &self,
        (point, data): (&SpatialPoint<Dual64>, &PointData),
        fields: &FieldsAlong,
        (locals, bases): (&LocalsAt, Option<&KineticBases>),
        w: f64,
        de: &mut [f64],
        d_loads: &mut [f64; 6],
    ) {
        let (l, ldot) = (locals.value, locals.rate);
        let mut force = [0.0; FIELDS];
        self.section_force_change(point, &fields.f, (l[0], l[1]), bases, &mut force);
        let minus_force = force.map(|x| -x);
        fields.add_displacement_transpose(data, &minus_force, w, de);
        // A stiffness moves no momentum.
        if self.mass_change(point).is_none_or(|m| m.is_zero()) {
            return;
        }
        let f: [Dual<f64>; FIELDS] =
            std::array::from_fn(|i| Dual::new(fields.f[i], fields.fdot[i]));
        let station = self.station(point, Dual::new(l[0], ldot[0]), Dual::new(l[1], ldot[1]));
        let change = self.momenta(point, &f, &station, |x: Dual64| Dual::from_re(x.eps), false);
        let mut gdot = [0.0; FIELDS];
        for (r, x) in change.rates.iter().enumerate() {
            gdot[field::RATE0 + r] = x.eps;
        }
        fields.add_rate_transpose(data, &gdot, w, de);
        for (j, e) in de.iter_mut().enumerate() {
            *e -= w * fields.sv[j] * change.rates[0].re;
        }
        for block in 0..2 {
            let own = if block == 0 {
                &change.linear
            } else {
                &change.angular
            };
            let k_cross = [-own[1].re, own[0].re, 0.0];
            for i in 0..3 {
                d_loads[3 * block + i] -= w * (k_cross[i] + own[i].eps);
            }
        }
    }
}
