//! The mean hub loads (what the trim equations balance) linearised once in every
//! spatial point's data and mass moments, and their partial derivative along a design
//! variable at fixed state from that linearisation.

use nalgebra::DMatrix;
use num_dual::Dual64;

use super::{FieldsAlong, PointData, StateAlong};
use crate::flight::Trim;
use crate::response::section::LOAD_OUTPUTS;
use crate::response::{BladeLoadsAt, Body, DesignTangent, ForwardFlight, SpatialPoint, hub_loads};
use crate::structure::element::{self, FIELDS, KineticParts, MassMoments, field};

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

impl ForwardFlight {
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
            let weights = hub_loads::mean_weights(at.psi, self.flight.blades) * at.weight;
            let w: [[f64; LOAD_OUTPUTS]; 6] =
                std::array::from_fn(|o| std::array::from_fn(|q| weights[(o, q)]));
            for ((point, kept), out) in self.points.iter().zip(&at.points).zip(&mut points) {
                let f = self.field_values(point, &p, &pdot);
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
            let w = hub_loads::mean_weights(at.psi, self.flight.blades) * at.weight;
            for (o, x) in mean.iter_mut().enumerate() {
                *x += point.weight
                    * (0..3)
                        .map(|q| w[(o, 6 + q)] * lin[q] + w[(o, 9 + q)] * ang[q])
                        .sum::<f64>();
            }
        }
        mean
    }
}
