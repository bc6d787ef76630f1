//! The load harmonics' total derivatives along the design variables from the equations
//! of motion and the root loads linearised once at every spatial point of every
//! force-summation point ([`ForwardFlight::motion_linearisation`]): the momenta's rates
//! along the motion in many-direction hyper-dual numbers, the accelerations' answer to a
//! change folded in, so that each variable costs a few sums per point.

use nalgebra::{DMatrix, DVector, SMatrix};
use num_dual::{Dual, Dual64, DualSVec64};

use super::{FieldsAlong, KineticBases, PlainFields, PointData, StateAlong, point_data};
use crate::aero;
use crate::flight::{TRIM_VARIABLES, Trim};
use crate::lanes::HyperDualLanes;
use crate::response::dual::{Real, jacobian, seeded};
use crate::response::loads::PointLoads;
use crate::response::motion::PointForces;
use crate::response::section::{AIRLOAD_SLOTS, LOAD_VARS, LOCALS};
use crate::response::{
    AccelerationAt, BladeLoadsAt, Body, DesignTangent, ForwardFlight, LoadHarmonics, SpatialPoint,
    map_point,
};
use crate::structure::element::{self, FIELDS, KineticParts, field};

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

    /// The equations of motion and the root loads linearised at every spatial point of
    /// every force-summation point of the analysis, for [`Self::load_harmonics_kept`]:
    /// computed once, shared by all design variables.
    ///
    /// The rates of the momenta along the motion (the kinetic energy's gradient in the
    /// rates for the equations of motion, the section momenta for the root loads) are
    /// differentiated in the fields and locals by one evaluation of their closed forms
    /// in many-direction hyper-dual numbers (`crate::lanes`: an ε₁ per kinetic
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
        let indexed: Vec<(usize, &crate::time_element::TimeShape)> =
            shapes.iter().enumerate().collect();
        let points = self.over_time_points(&indexed, |&(k, shape)| {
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
        });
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
            Body::Section(_, a) => a.as_ref(),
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
