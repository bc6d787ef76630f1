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

mod load_harmonics;
mod mean_loads;
mod residual;

use nalgebra::{DMatrix, SMatrix};
use num_dual::Dual64;

use super::dual::Real;
use super::{Body, DesignTangent, ForwardFlight, SpatialPoint, point_key};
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

/// The gradients of the kinetic energy per unit of each mass moment at a point
/// ([`element::kinetic_basis_gradients_of_parts`]), by part of the kinetic energy.
type KineticBases = KineticParts<[nalgebra::SVector<f64, { element::VARS }>; 4]>;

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
}
