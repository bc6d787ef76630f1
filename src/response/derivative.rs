//! Design derivatives of the residual and of the hub loads from the linearisations the
//! analysis keeps: the weak form's field forces and their Jacobians at the last Newton
//! Jacobian, the blade loads' Jacobians and the kinetic Hessians at the force-summation
//! points. Each design variable then costs products with small matrices at every point
//! instead of a dual-number pass through the section kinematics; only the rates of the
//! momenta along the motion (which need the kinetic energy's third derivatives) are
//! evaluated along each variable, in closed form and in nested first-order dual numbers.
//!
//! A design variable changes the data of every point (the modes and the stretched
//! equilibrium) and the section of its element's points (its mass moments or
//! stiffnesses). The first enters through the field map, whose derivative is written out
//! here; the second through the energies, which are linear in the mass moments and in
//! the stiffnesses a design variable moves, so their gradients at the changed section
//! are gradients at the section's derivative.

use nalgebra::{DMatrix, DVector, SMatrix};
use num_dual::{Dual, Dual64, DualSVec64, DualVec};

use super::{
    AccelerationAt, BladeLoadsAt, Body, DesignTangent, ForwardFlight, LOAD_VARS, LOCALS,
    LoadHarmonics, SpatialPoint, point_key,
};
use crate::aero;
use crate::flight::{TRIM_VARIABLES, Trim};
use crate::structure::element::{self, FIELDS, MassMoments, field};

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
}

/// The modal state along the motion at a time point and its change.
struct StateAlong<'a> {
    p: &'a [f64],
    pdot: &'a [f64],
    pddot: &'a [f64],
    dp: &'a [f64],
    dpdot: &'a [f64],
}

impl FieldsAlong {
    /// The field map of [`ForwardFlight::field_map`] and its rate along the motion, with
    /// their derivatives, from the point's plain data (the dual numbers' values) and its
    /// change (their derivative parts).
    fn new(point: &SpatialPoint<Dual64>, s: &StateAlong) -> Self {
        let m = s.p.len();
        let (d, r, base, fs) = (
            &point.displacement,
            &point.rate,
            &point.base,
            &point.foreshortening,
        );
        let mut out = FieldsAlong {
            f: [0.0; FIELDS],
            df: [0.0; FIELDS],
            fdot: [0.0; FIELDS],
            dfdot: [0.0; FIELDS],
            sp: vec![0.0; m],
            sv: vec![0.0; m],
            dsp: vec![0.0; m],
            dsv: vec![0.0; m],
        };
        for i in 0..10 {
            let (mut f, mut df, mut fd, mut dfd) = (base[i].re, base[i].eps, 0.0, 0.0);
            for j in 0..m {
                let x = d[(i, j)];
                f += x.re * s.p[j];
                df += x.eps * s.p[j] + x.re * s.dp[j];
                fd += x.re * s.pdot[j];
                dfd += x.eps * s.pdot[j] + x.re * s.dpdot[j];
            }
            (out.f[i], out.df[i], out.fdot[i], out.dfdot[i]) = (f, df, fd, dfd);
        }
        for i in 0..6 {
            let (mut f, mut df, mut fd, mut dfd) = (0.0, 0.0, 0.0, 0.0);
            for j in 0..m {
                let x = r[(i, j)];
                f += x.re * s.pdot[j];
                df += x.eps * s.pdot[j] + x.re * s.dpdot[j];
                fd += x.re * s.pddot[j];
                dfd += x.eps * s.pddot[j];
            }
            let k = field::RATE0 + i;
            (out.f[k], out.df[k], out.fdot[k], out.dfdot[k]) = (f, df, fd, dfd);
        }
        // Foreshortening: u −= ½pᵀSp, u′ −= ½(v′² + w′²), u̇ −= pᵀSṗ.
        let mut sa = vec![0.0; m];
        let (mut ds_p, mut ds_v, mut ds_a) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
        for i in 0..m {
            for j in 0..m {
                let x = fs[(i, j)];
                out.sp[i] += x.re * s.p[j];
                out.sv[i] += x.re * s.pdot[j];
                sa[i] += x.re * s.pddot[j];
                ds_p[i] += x.eps * s.p[j];
                ds_v[i] += x.eps * s.pdot[j];
                ds_a[i] += x.eps * s.pddot[j];
                out.dsp[i] += x.re * s.dp[j];
                out.dsv[i] += x.re * s.dpdot[j];
            }
            out.dsp[i] += ds_p[i];
            out.dsv[i] += ds_v[i];
        }
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let (p, v, dp, dv) = (s.p, s.pdot, s.dp, s.dpdot);
        let psp = dot(p, &out.sp);
        let d_psp_half = dot(&out.sp, dp) + 0.5 * dot(p, &ds_p);
        let psv = dot(p, &out.sv);
        let d_psv = dot(&out.sv, dp) + dot(&out.sp, dv) + dot(p, &ds_v);
        let (u, u1, r0) = (field::U, field::U1, field::RATE0);
        out.f[u] -= 0.5 * psp;
        out.df[u] -= d_psp_half;
        out.fdot[u] -= psv;
        out.dfdot[u] -= d_psv;
        out.f[r0] -= psv;
        out.df[r0] -= d_psv;
        out.fdot[r0] -= dot(v, &out.sv) + dot(p, &sa);
        out.dfdot[r0] -= 2.0 * dot(&out.sv, dv) + dot(v, &ds_v) + dot(&sa, dp) + dot(p, &ds_a);
        let (v1, w1) = (out.f[field::V1], out.f[field::W1]);
        let (dv1, dw1) = (out.df[field::V1], out.df[field::W1]);
        let (v1d, w1d) = (out.fdot[field::V1], out.fdot[field::W1]);
        let (dv1d, dw1d) = (out.dfdot[field::V1], out.dfdot[field::W1]);
        out.f[u1] -= 0.5 * (v1 * v1 + w1 * w1);
        out.df[u1] -= v1 * dv1 + w1 * dw1;
        out.fdot[u1] -= v1 * v1d + w1 * w1d;
        out.dfdot[u1] -= dv1 * v1d + v1 * dv1d + dw1 * w1d + w1 * dw1d;
        out
    }

    /// Adds `w`·δ((∂f/∂p)ᵀ x) = w·(δ(∂f/∂p)ᵀ x + (∂f/∂p)ᵀ δx) to `out`.
    fn add_displacement_transpose(
        &self,
        point: &SpatialPoint<Dual64>,
        (x, dx): (&[f64; FIELDS], &[f64; FIELDS]),
        w: f64,
        out: &mut [f64],
    ) {
        let d = &point.displacement;
        let (u, u1, r0) = (field::U, field::U1, field::RATE0);
        let (v1, w1) = (self.f[field::V1], self.f[field::W1]);
        let (dv1, dw1) = (self.df[field::V1], self.df[field::W1]);
        for (j, o) in out.iter_mut().enumerate() {
            let mut sum = 0.0;
            for i in 0..10 {
                sum += d[(i, j)].eps * x[i] + d[(i, j)].re * dx[i];
            }
            let (dv1j, dw1j) = (d[(field::V1, j)], d[(field::W1, j)]);
            sum -= self.dsp[j] * x[u] + self.sp[j] * dx[u];
            sum -= (dv1 * dv1j.re + v1 * dv1j.eps + dw1 * dw1j.re + w1 * dw1j.eps) * x[u1]
                + (v1 * dv1j.re + w1 * dw1j.re) * dx[u1];
            sum -= self.dsv[j] * x[r0] + self.sv[j] * dx[r0];
            *o += w * sum;
        }
    }

    /// Adds `w`·δ((∂f/∂ṗ)ᵀ x) to `out`.
    fn add_rate_transpose(
        &self,
        point: &SpatialPoint<Dual64>,
        (x, dx): (&[f64; FIELDS], &[f64; FIELDS]),
        w: f64,
        out: &mut [f64],
    ) {
        let r = &point.rate;
        let r0 = field::RATE0;
        for (j, o) in out.iter_mut().enumerate() {
            let mut sum = 0.0;
            for i in 0..6 {
                sum += r[(i, j)].eps * x[r0 + i] + r[(i, j)].re * dx[r0 + i];
            }
            sum -= self.dsp[j] * x[r0] + self.sp[j] * dx[r0];
            *o += w * sum;
        }
    }
}

/// Whether a design moves a point's section or mass moments.
fn moved(point: &SpatialPoint<Dual64>) -> bool {
    match &point.body {
        Body::Section(s, _) => [
            s.mass,
            s.ei_flap,
            s.ei_lag,
            s.gj,
            s.ea,
            s.k_a,
            s.k_m1,
            s.k_m2,
            s.cg_offset,
            s.tension_offset,
        ]
        .iter()
        .any(|x| x.eps != 0.0),
        Body::Point(m) => [m.mass, m.first, m.chordwise, m.flapwise]
            .iter()
            .any(|x| x.eps != 0.0),
        Body::Hinge(_) => false,
    }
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

    /// The change of the field forces ∂L/∂f that a design makes at fixed fields: its
    /// mass moments' and stiffnesses' derivatives. The kinetic energy is linear in the
    /// mass moments and the strain energy in the stiffnesses a design variable moves, so
    /// the change is the gradient of the energies at the derivative parts (exact; the
    /// strain part is taken in dual numbers, which would also hold beyond linearity).
    fn section_force_change(
        &self,
        point: &SpatialPoint<Dual64>,
        f: &[f64; FIELDS],
        pitch: f64,
        pitch_rate: f64,
        out: &mut [f64; FIELDS],
    ) {
        let station = self.station(point, pitch, pitch_rate);
        let moments = match &point.body {
            Body::Section(s, _) => s.mass_moments(),
            Body::Point(m) => *m,
            Body::Hinge(_) => return,
        };
        let mut g = nalgebra::SVector::<f64, { element::VARS }>::zeros();
        let change = moments.map(|x| x.eps);
        element::add_gradient(&mut g, f, &station, &element::Kinetic(change), 1.0);
        for (o, gi) in out.iter_mut().zip(g.iter()) {
            *o += gi;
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

    /// The partial derivative of the coupled residual with respect to a design variable
    /// at fixed state, from the weak form's linearisation kept in the solution: equal to
    /// [`Self::residual_partial`] without a pass through the section kinematics.
    pub fn residual_partial_kept(
        &self,
        tangent: &DesignTangent,
        solution: &super::Solution,
    ) -> DVector<f64> {
        let nodal = &solution.nodal;
        let m = nodal.ncols();
        let n_resp = self.mesh.nodes() * m;
        let mut r = DVector::zeros(n_resp + TRIM_VARIABLES);
        let plain = self.plain_indices(tangent);
        let zero = vec![0.0; m];
        let t = solution.trim.to_array();
        let shapes = self.mesh.quadrature_points();
        for (k, shape) in shapes.iter().enumerate() {
            let (p, pdot) = self.modal_state(nodal, shape);
            let state = StateAlong {
                p: p.as_slice(),
                pdot: pdot.as_slice(),
                pddot: &zero,
                dp: &zero,
                dpdot: &zero,
            };
            let (mut r_d, mut r_r) = (vec![0.0; m], vec![0.0; m]);
            for (s, point) in tangent.points.iter().enumerate() {
                let fields = FieldsAlong::new(point, &state);
                let (mut g, mut dg) = ([0.0; FIELDS], [0.0; FIELDS]);
                if let Some(c) = plain[s] {
                    let kept = &solution.weak_form.points[k][c];
                    g = kept.force;
                    add_product(&mut dg, &kept.jacobian, &fields.df);
                }
                if moved(point) {
                    let locals = self.locals_at(&t, point.x, shape.psi);
                    self.section_force_change(point, &fields.f, locals[0], locals[1], &mut dg);
                }
                let w = point.weight;
                fields.add_displacement_transpose(point, (&g, &dg), w, &mut r_d);
                fields.add_rate_transpose(point, (&g, &dg), w, &mut r_r);
            }
            for (a, &node) in shape.nodes.iter().enumerate() {
                for i in 0..m {
                    r[node * m + i] +=
                        (r_d[i] * shape.value[a] + r_r[i] * shape.rate[a]) * shape.weight;
                }
            }
        }
        let loads = &solution.weak_form.loads;
        let d_mean = self.mean_loads_partial(tangent, nodal, &solution.trim, loads);
        let (mean, _) = crate::hub_loads::mean_hub_loads(self, loads);
        let (_, d_residual) = super::trim_equations(&self.flight, &mean, &solution.trim);
        for i in 0..TRIM_VARIABLES {
            r[n_resp + i] = (0..6).map(|j| d_residual[(i, j)] * d_mean[j]).sum();
        }
        r
    }

    /// The partial derivative of the mean hub loads on the time points of `loads` with
    /// respect to a design variable at fixed state, from the blade loads' Jacobians.
    pub fn mean_loads_partial(
        &self,
        tangent: &DesignTangent,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        loads: &[BladeLoadsAt],
    ) -> [f64; 6] {
        let m = nodal.ncols();
        let plain = self.plain_indices(tangent);
        let zero = vec![0.0; m];
        let t = trim.to_array();
        let mut mean = [0.0; 6];
        for at in loads {
            let (p, pdot) = self.modal_state(nodal, &at.shape);
            let state = StateAlong {
                p: p.as_slice(),
                pdot: pdot.as_slice(),
                pddot: &zero,
                dp: &zero,
                dpdot: &zero,
            };
            let mut change = [0.0; super::LOAD_OUTPUTS];
            for (s, point) in tangent.points.iter().enumerate() {
                let fields = FieldsAlong::new(point, &state);
                if let Some(c) = plain[s] {
                    let j = &at.points[c].jacobian;
                    for (o, ch) in change.iter_mut().enumerate() {
                        let mut sum = 0.0;
                        for (i, df) in fields.df.iter().enumerate() {
                            sum += j[(o, i)] * df;
                        }
                        *ch += point.weight * sum;
                    }
                }
                if moved(point) {
                    // The momenta are linear in the mass moments; the airloads do not
                    // depend on them.
                    let locals = self.locals_at(&t, point.x, at.psi);
                    let station = self.station(point, locals[0], locals[1]);
                    let motion = element::section_motion(&fields.f, &station);
                    let moments = match &point.body {
                        Body::Section(s, _) => s.mass_moments(),
                        Body::Point(m) => *m,
                        Body::Hinge(_) => continue,
                    };
                    let (lin, ang) = element::momentum(&motion, &moments.map(|x| x.eps));
                    for i in 0..3 {
                        change[6 + i] += point.weight * lin[i];
                        change[9 + i] += point.weight * ang[i];
                    }
                }
            }
            let w = crate::hub_loads::mean_weights(at.psi, self.flight.blades) * at.weight;
            for (i, mi) in mean.iter_mut().enumerate() {
                for (k, ch) in change.iter().enumerate() {
                    *mi += w[(i, k)] * ch;
                }
            }
        }
        mean
    }

    /// The total derivative of the load harmonics along a design variable, given the
    /// derivative of the converged state (nodal values node by node, then the trim), from
    /// the analysis's accelerations and blade loads: equal to
    /// [`Self::load_harmonics_derivative`].
    ///
    /// At each force-summation point the equations of motion's change at p̈ held gives
    /// the accelerations' change δp̈ = −M⁻¹δE; the root loads' change follows with the
    /// momenta's dependence on p̈ (∂P/∂ṗ, from the blade loads) for δp̈.
    pub fn load_harmonics_kept(
        &self,
        tangent: &DesignTangent,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        d_state: &DVector<f64>,
        accelerations: &[AccelerationAt],
        loads: &[BladeLoadsAt],
    ) -> LoadHarmonics<f64> {
        let m = nodal.ncols();
        let n_resp = self.mesh.nodes() * m;
        let plain = self.plain_indices(tangent);
        let d_nodal = DMatrix::from_fn(nodal.nrows(), m, |i, j| d_state[i * m + j]);
        let d_trim: [f64; TRIM_VARIABLES] = std::array::from_fn(|k| d_state[n_resp + k]);
        let t = trim.to_array();
        // The trim seeded in its own directions, the azimuth carrying the rate.
        let seeded: [Dual<DualSVec64<TRIM_VARIABLES>>; TRIM_VARIABLES] = std::array::from_fn(|i| {
            let mut d = DualVec::from_re(t[i]);
            d.eps = num_dual::Derivative::derivative_generic(
                nalgebra::Const::<TRIM_VARIABLES>,
                nalgebra::U1,
                i,
            );
            Dual::from_re(d)
        });
        let shapes = self.mesh.points_with(&self.loads_rule);
        let mut history = Vec::with_capacity(shapes.len());
        for (k, shape) in shapes.iter().enumerate() {
            let acc = &accelerations[k];
            let at = &loads[k];
            let (p, pdot) = self.modal_state(nodal, shape);
            let (dp, dpdot) = self.modal_state(&d_nodal, shape);
            let state = StateAlong {
                p: p.as_slice(),
                pdot: pdot.as_slice(),
                pddot: acc.pddot.as_slice(),
                dp: dp.as_slice(),
                dpdot: dpdot.as_slice(),
            };
            let azimuth = Dual::new(DualSVec64::from_re(shape.psi), DualSVec64::from_re(1.0));
            let mut de = vec![0.0; m];
            // Totals of the 18 force-summation quantities: values' and rates' changes.
            let mut d_totals = [0.0; super::LOAD_OUTPUTS];
            let mut d_rates = [0.0; super::LOAD_OUTPUTS];
            let mut momenta = [0.0; super::LOAD_OUTPUTS];
            for (s, point) in tangent.points.iter().enumerate() {
                let fields = FieldsAlong::new(point, &state);
                // Locals and their rates, with their changes through the trim.
                let along = self.locals_at(&seeded, point.x, azimuth);
                let change = |x: &DualSVec64<TRIM_VARIABLES>| {
                    x.eps.0.as_ref().map_or(0.0, |e| {
                        (0..TRIM_VARIABLES).map(|j| e[j] * d_trim[j]).sum::<f64>()
                    })
                };
                let l: [f64; LOCALS] = along.map(|x| x.re.re);
                let dl: [f64; LOCALS] = along.map(|x| change(&x.re));
                let ldot: [f64; LOCALS] = along.map(|x| x.eps.re);
                let dldot: [f64; LOCALS] = along.map(|x| change(&x.eps));
                let both = |v: f64, dv: f64, r: f64, dr: f64| {
                    Dual::new(Dual64::new(v, dv), Dual64::new(r, dr))
                };
                let f2: [Dual<Dual64>; FIELDS] = std::array::from_fn(|i| {
                    both(fields.f[i], fields.df[i], fields.fdot[i], fields.dfdot[i])
                });
                let station = self.station(
                    point,
                    both(l[0], dl[0], ldot[0], dldot[0]),
                    both(l[1], dl[1], ldot[1], dldot[1]),
                );
                let motion = element::section_motion(&f2, &station);
                let lift = |x: Dual64| Dual::from_re(x);
                let (moments, airfoil) = match &point.body {
                    Body::Section(s, a) => (s.mass_moments().map(lift), *a),
                    Body::Point(pm) => (pm.map(lift), None),
                    Body::Hinge(_) => (MassMoments::point(Dual::from(0.0), Dual::from(0.0)), None),
                };
                // The kinetic gradient in the rates, G, along the motion.
                let directions = element::rate_directions(&f2, &station);
                let mut rates = element::kinetic_rate_gradient(&motion, &directions, &moments);
                let (mut lin, mut ang) = element::momentum(&motion, &moments);
                let (mut lin_am, mut ang_am) = ([Dual::from(0.0); 3], [Dual::from(0.0); 3]);
                if let Some(a) = &airfoil {
                    let air = aero::apparent_mass_rate_gradient(a, &motion, &directions);
                    for (g, x) in rates.iter_mut().zip(air) {
                        *g += x;
                    }
                    (lin_am, ang_am) = aero::apparent_mass_momentum(a, &motion);
                }
                if matches!(point.body, Body::Hinge(_)) {
                    (lin, ang) = ([Dual::from(0.0); 3], [Dual::from(0.0); 3]);
                }
                let w = point.weight;
                // The field forces' change: the kinetic Hessian, the elastic gradient in
                // dual numbers, the airloads' Jacobian; and the design's section change.
                let (mut g, mut dg) = ([0.0; FIELDS], [0.0; FIELDS]);
                let x_change: [f64; element::VARS] = std::array::from_fn(|i| match i {
                    element::PITCH => dl[0],
                    element::PITCH_RATE => dl[1],
                    i => fields.df[i],
                });
                if let Some(c) = plain[s] {
                    let kept = &acc.points[c];
                    g = kept.force;
                    add_product(&mut dg, &kept.kinetic_hessian, &x_change);
                    let q = &at.points[c].airloads;
                    let mut y = [0.0; LOAD_VARS];
                    y[..FIELDS].copy_from_slice(&fields.df);
                    y[FIELDS..].copy_from_slice(&dl);
                    for (slot_index, &slot) in super::AIRLOAD_SLOTS.iter().enumerate() {
                        dg[slot] += (0..LOAD_VARS)
                            .map(|j| q[(slot_index, j)] * y[j])
                            .sum::<f64>();
                    }
                    let jac = &at.points[c].jacobian;
                    for o in 0..6 {
                        d_totals[o] += w * (0..LOAD_VARS).map(|j| jac[(o, j)] * y[j]).sum::<f64>();
                    }
                }
                let fd: [Dual64; FIELDS] =
                    std::array::from_fn(|i| Dual64::new(fields.f[i], fields.df[i]));
                match &point.body {
                    Body::Section(section, _) => {
                        let st =
                            self.station(point, Dual64::new(l[0], dl[0]), Dual64::new(l[1], dl[1]));
                        let strain = element::strain_gradient(&fd, section, &st);
                        for (o, x) in dg.iter_mut().zip(strain) {
                            *o -= x.eps;
                        }
                    }
                    Body::Hinge(h) => {
                        dg[field::V1] -= h.lag * fields.df[field::V1];
                        dg[field::W1] -= h.flap * fields.df[field::W1];
                    }
                    Body::Point(_) => {}
                }
                if moved(point) {
                    // The kinetic part only: the strain part is in the dual elastic
                    // gradient above.
                    let station = self.station(point, l[0], l[1]);
                    let change = match &point.body {
                        Body::Section(sec, _) => sec.mass_moments().map(|x| x.eps),
                        Body::Point(pm) => pm.map(|x| x.eps),
                        Body::Hinge(_) => unreachable!("a hinge has no moments to move"),
                    };
                    let mut gk = nalgebra::SVector::<f64, { element::VARS }>::zeros();
                    element::add_gradient(
                        &mut gk,
                        &fields.f,
                        &station,
                        &element::Kinetic(change),
                        1.0,
                    );
                    for i in 0..FIELDS {
                        dg[i] += gk[i];
                    }
                }
                // E = Σ w [(∂f/∂ṗ)ᵀ Ġ − (Sṗ) G_u̇ − (∂f/∂p)ᵀ g].
                let mut gdot = [0.0; FIELDS];
                let mut dgdot = [0.0; FIELDS];
                for (r, x) in rates.iter().enumerate() {
                    gdot[field::RATE0 + r] = x.eps.re;
                    dgdot[field::RATE0 + r] = x.eps.eps;
                }
                fields.add_rate_transpose(point, (&gdot, &dgdot), w, &mut de);
                let (g0, dg0) = (rates[0].re.re, rates[0].re.eps);
                for (j, e) in de.iter_mut().enumerate() {
                    *e -= w * (fields.dsv[j] * g0 + fields.sv[j] * dg0);
                }
                let (minus_g, minus_dg) = (g.map(|x| -x), dg.map(|x| -x));
                fields.add_displacement_transpose(point, (&minus_g, &minus_dg), w, &mut de);
                for i in 0..3 {
                    d_totals[6 + i] += w * lin[i].re.eps;
                    d_totals[9 + i] += w * ang[i].re.eps;
                    d_totals[12 + i] += w * lin_am[i].re.eps;
                    d_totals[15 + i] += w * ang_am[i].re.eps;
                    d_rates[6 + i] += w * lin[i].eps.eps;
                    d_rates[9 + i] += w * ang[i].eps.eps;
                    d_rates[12 + i] += w * lin_am[i].eps.eps;
                    d_rates[15 + i] += w * ang_am[i].eps.eps;
                    momenta[6 + i] += w * lin[i].re.re;
                    momenta[9 + i] += w * ang[i].re.re;
                }
            }
            let d_pddot = acc
                .mass
                .solve(&DVector::from_iterator(m, de.iter().map(|x| -x)))
                .expect("the modal mass matrix is positive definite");
            let mut d_loads = [0.0; 6];
            for block in 0..2 {
                let o = 3 * block;
                let d_cross = [-d_totals[7 + o], d_totals[6 + o], 0.0];
                for i in 0..3 {
                    let through_pddot: f64 = (0..m)
                        .map(|j| {
                            (at.d_pdot[(6 + o + i, j)] + at.d_pdot[(12 + o + i, j)]) * d_pddot[j]
                        })
                        .sum();
                    d_loads[o + i] = d_totals[o + i]
                        - d_cross[i]
                        - d_rates[6 + o + i]
                        - d_rates[12 + o + i]
                        - through_pddot;
                }
            }
            let _ = momenta;
            history.push(d_loads);
        }
        self.harmonics_of(&shapes, &history)
    }
}
