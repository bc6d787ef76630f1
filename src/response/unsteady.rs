//! The unsteady-lift states ([`crate::aero::unsteady`]) in the finite elements in time:
//! two states z₁, z₂ at every aerodynamic spatial point, discretised with the modal
//! coordinates' time shape functions (nodal values at the time nodes, periodic) and
//! their state equations taken in Galerkin weak form with the same test functions,
//!
//!   ∫ N_a [ż_i − (|w|/b) b_i (A_i w_b − z_i)] dψ = 0,
//!
//! solved in the same Newton system as the response and the trim. They are the last
//! columns of the nodal matrix: column m + 2s + i holds state i of the s-th aerodynamic
//! point (spatial points in order, those with an airfoil), so that the unknowns are
//! node by node the m modal coordinates and then the states, and then the trim. Where
//! the airloads are evaluated at any azimuth (the weak form's points, the force
//! summation's), the states are the shape functions' interpolation of the nodal values,
//! which is what the discretisation says they are.

use nalgebra::{DMatrix, DVector};
use num_dual::{Dual64, DualNum, DualSVec64};

use super::dual::{Real, derivatives};
use super::section::{DISPLACEMENT_ROWS, FieldMap, LOAD_VARS, LOCALS, RATE_ROWS, seeded_vars};
use super::{Body, ForwardFlight, SpatialPoint};
use crate::aero::{self, AeroSection, unsteady};
use crate::flight::TRIM_VARIABLES;
use crate::structure::element::{self, FIELDS, Vec3};
use crate::time_element::TimeShape;

/// The two lag states of one aerodynamic point at a time point, and their rates.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LagState<T> {
    /// z₁, z₂.
    pub(crate) z: [T; 2],
    /// dz₁/dψ, dz₂/dψ.
    pub(crate) rate: [T; 2],
}

impl<T: Real> LagState<T> {
    /// z₁ + z₂, what the circulation adds to the direct share of the downwash.
    pub(crate) fn sum(&self) -> T {
        self.z[0] + self.z[1]
    }
}

/// At one aerodynamic point of one time point, the lag states' terms of the Jacobian:
/// the state equations' residuals and derivatives, and the airloads' derivatives in
/// z₁ + z₂.
#[derive(Debug, Clone)]
pub(super) struct LagTerms {
    /// The state equations' residuals E_i = ż_i − λ_i (A_i w_b − z_i).
    pub(super) residual: [f64; 2],
    /// λ_i = b_i|w|/b: ∂E_i/∂z_i (and ∂E_i/∂ż_i = 1).
    pub(super) relaxation: [f64; 2],
    /// ∂E_i/∂p and ∂E_i/∂ṗ through the field map (m each), and ∂E_i/∂trim.
    pub(super) d_p: [DVector<f64>; 2],
    pub(super) d_pdot: [DVector<f64>; 2],
    pub(super) d_trim: [[f64; TRIM_VARIABLES]; 2],
    /// ∂E_i/∂(normal air velocity, locals[4]): where the Peters–He states' inflow enters.
    pub(super) d_normal: [f64; 2],
    /// The point's radius (where the Peters–He shapes are taken).
    pub(super) x: f64,
    /// The modal generalised airloads' derivative in z₁ + z₂ (m), times the point's
    /// spanwise weight.
    pub(super) airloads: DVector<f64>,
    /// The force and hub moment's derivative in z₁ + z₂ (6), times the point's spanwise
    /// weight: the force summation's.
    pub(super) loads: [f64; 6],
}

/// The downwash w_b that drives the states and the speed |w| they relax at: the same
/// three-quarter-chord normal wind and in-plane speed as [`aero::section_loads`].
pub(crate) fn lag_drive<S: DualNum<Primitive = f64> + Copy>(
    airfoil: &AeroSection,
    motion: &element::SectionMotion<S>,
    air: &Vec3<S>,
) -> (S, S) {
    let wind = aero::section_wind(airfoil, motion, air);
    (wind.normal, wind.speed_squared().sqrt())
}

impl ForwardFlight {
    /// The number of lag-state columns of the nodal matrix: two per aerodynamic point
    /// with `jones`, none with quasi-steady lift.
    pub fn lag_states(&self) -> usize {
        if self.unsteady {
            2 * self.aero_points
        } else {
            0
        }
    }

    /// The columns of the nodal matrix: the kept modes, then the lag states.
    pub fn width(&self) -> usize {
        self.modes_kept() + self.lag_states()
    }

    /// Multiplies the lag states' relaxation rates by `scale` (1 is Jones' model): a
    /// large scale takes the model to its quasi-steady limit, a check of it.
    pub fn set_lag_rate_scale(&mut self, scale: f64) {
        self.lag_scale = scale;
    }

    /// The lag states of every aerodynamic point at a time point, interpolated from the
    /// nodal values by the time shape functions; empty with quasi-steady lift.
    pub(super) fn lag_states_at<T: Real>(
        &self,
        nodal: &DMatrix<T>,
        shape: &TimeShape,
    ) -> Vec<LagState<T>> {
        if !self.unsteady {
            return Vec::new();
        }
        let m = self.modes_kept();
        (0..self.aero_points)
            .map(|s| {
                let mut state = LagState {
                    z: [T::zero(); 2],
                    rate: [T::zero(); 2],
                };
                for (k, &node) in shape.nodes.iter().enumerate() {
                    for i in 0..2 {
                        let v = nodal[(node, m + 2 * s + i)];
                        state.z[i] += v * shape.value[k];
                        state.rate[i] += v * shape.rate[k];
                    }
                }
                state
            })
            .collect()
    }

    /// The state equations' residuals E_i = ż_i − λ_i(A_i w_b − z_i) at an aerodynamic
    /// point, in any number type.
    pub(super) fn lag_residual<S: DualNum<Primitive = f64> + Copy>(
        &self,
        airfoil: &AeroSection,
        motion: &element::SectionMotion<S>,
        air: &Vec3<S>,
        lag: &LagState<S>,
    ) -> [S; 2] {
        let rates = self.lag_rates(airfoil, motion, air, lag.z);
        [lag.rate[0] - rates[0], lag.rate[1] - rates[1]]
    }

    /// The state equations' right-hand sides dz_i/dψ = λ_i(A_i w_b − z_i) at an
    /// aerodynamic point of section motion `motion` in air `air`, in any number type.
    fn lag_rates<S: DualNum<Primitive = f64> + Copy>(
        &self,
        airfoil: &AeroSection,
        motion: &element::SectionMotion<S>,
        air: &Vec3<S>,
        z: [S; 2],
    ) -> [S; 2] {
        let (w_b, speed) = lag_drive(airfoil, motion, air);
        unsteady::lag_rates(speed, 0.5 * airfoil.chord, w_b, z, self.lag_scale)
    }

    /// [`Self::lag_rates`] at modal state (p, ṗ) and trim, with the Peters–He coefficients
    /// `inflow` where given (`None`: the model's own): the stability linearisation's lag
    /// rows, which see the states' own rates through nothing else.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn lag_rates_at<T: Real>(
        &self,
        point: &SpatialPoint<T>,
        airfoil: &AeroSection,
        (p, pdot): (&DVector<T>, &DVector<T>),
        trim: &[T; TRIM_VARIABLES],
        psi: f64,
        z: [T; 2],
        inflow: Option<&[T]>,
    ) -> [T; 2] {
        let f = self.field_values(point, p, pdot);
        let locals = self.locals_with(trim, point.x, psi, inflow);
        let station = self.station(point, locals[0], locals[1]);
        let motion = element::section_motion(&f, &station);
        let air = [locals[2], locals[3], locals[4]];
        self.lag_rates(airfoil, &motion, &air, z)
    }

    /// The spanwise weight of each lag-state column's aerodynamic point, in the columns'
    /// order (both states of a point share it): what weighs the states' share of a
    /// stability eigenvector.
    pub(crate) fn lag_weights(&self) -> Vec<f64> {
        if !self.unsteady {
            return Vec::new();
        }
        self.points
            .iter()
            .filter(|p| matches!(p.body, Body::Section(_, Some(_))))
            .flat_map(|p| [p.weight, p.weight])
            .collect()
    }

    /// The radial position of each lag-state column's aerodynamic point, in the columns'
    /// order: where a test finds the states' closed-form relaxation rates.
    #[cfg(test)]
    pub(crate) fn lag_radii(&self) -> Vec<f64> {
        self.points
            .iter()
            .filter(|p| matches!(p.body, Body::Section(_, Some(_))))
            .flat_map(|p| [p.x, p.x])
            .take(self.lag_states())
            .collect()
    }

    /// A bound on the lag states' relaxation rates λ_i = b_i|w|/b over the revolution,
    /// with |w| ≤ 1 + μ + 0.1 (the tip's in-plane speed and a margin for the inflow and
    /// the blade's motion): the fastest real exponent the Floquet integration must
    /// resolve. 0 with quasi-steady lift.
    pub(crate) fn lag_rate_bound(&self) -> f64 {
        if !self.unsteady {
            return 0.0;
        }
        let speed = 1.1 + self.flight.advance_ratio;
        unsteady::POLES[1] * self.lag_scale * speed / (0.5 * self.problem.rotor.chord)
    }

    /// The lag states' Jacobian terms at an aerodynamic point of one time point
    /// ([`LagTerms`]), at fields `map.f` and locals `locals` (with their trim Jacobian).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn lag_terms(
        &self,
        point: &SpatialPoint<f64>,
        airfoil: &AeroSection,
        map: &FieldMap<f64>,
        locals: &[f64; LOCALS],
        locals_trim: &nalgebra::SMatrix<f64, LOCALS, TRIM_VARIABLES>,
        lag: &LagState<f64>,
    ) -> LagTerms {
        // The airloads' derivative in z₁ + z₂: one pass with it seeded.
        let f1: [Dual64; FIELDS] = map.f.map(Dual64::from);
        let l1: [Dual64; LOCALS] = locals.map(Dual64::from);
        let station = self.station(point, l1[0], l1[1]);
        let motion = element::section_motion(&f1, &station);
        let air = [l1[2], l1[3], l1[4]];
        let z = Dual64::new(lag.sum(), 1.0);
        let loads = aero::section_loads(airfoil, &motion, &air, self.precone, Some(z));
        let w = point.weight;
        let mut q_fields = [0.0; FIELDS];
        for (k, &slot) in super::section::AIRLOAD_SLOTS.iter().enumerate() {
            q_fields[slot] = loads.generalised[k].eps * w;
        }
        let dp = map.displacement_rows();
        let airloads = dp.tr_mul(&DVector::from_column_slice(
            &q_fields[DISPLACEMENT_ROWS.clone()],
        ));
        let out: [f64; 6] = std::array::from_fn(|i| {
            if i < 3 {
                loads.force[i].eps * w
            } else {
                loads.hub_moment[i - 3].eps * w
            }
        });
        // The state equations in the fields and locals.
        let v = seeded_vars(&map.f, locals);
        let fields: [DualSVec64<LOAD_VARS>; FIELDS] = std::array::from_fn(|i| v[i]);
        let loc: [DualSVec64<LOAD_VARS>; LOCALS] = std::array::from_fn(|i| v[FIELDS + i]);
        let station = self.station(point, loc[0], loc[1]);
        let motion = element::section_motion(&fields, &station);
        let air = [loc[2], loc[3], loc[4]];
        let lifted = LagState {
            z: lag.z.map(DualSVec64::from_re),
            rate: lag.rate.map(DualSVec64::from_re),
        };
        let e = self.lag_residual(airfoil, &motion, &air, &lifted);
        let (_, speed) = lag_drive(airfoil, &motion, &air);
        let relaxation: [f64; 2] = std::array::from_fn(|i| {
            speed.re * unsteady::POLES[i] * self.lag_scale / (0.5 * airfoil.chord)
        });
        let dv = map.rate_rows();
        let mut d_p = [DVector::zeros(0), DVector::zeros(0)];
        let mut d_pdot = [DVector::zeros(0), DVector::zeros(0)];
        let mut d_trim = [[0.0; TRIM_VARIABLES]; 2];
        let mut d_normal = [0.0; 2];
        for i in 0..2 {
            let g = derivatives(&e[i]);
            d_normal[i] = g[FIELDS + 4];
            let gp = DVector::from_column_slice(&g[DISPLACEMENT_ROWS.clone()]);
            let gr = DVector::from_column_slice(&g[RATE_ROWS.clone()]);
            d_p[i] = dp.tr_mul(&gp);
            d_pdot[i] = dv.tr_mul(&gr);
            for t in 0..TRIM_VARIABLES {
                d_trim[i][t] = (0..LOCALS)
                    .map(|l| g[FIELDS + l] * locals_trim[(l, t)])
                    .sum();
            }
        }
        LagTerms {
            residual: e.map(|x| x.re),
            relaxation,
            d_p,
            d_pdot,
            d_trim,
            d_normal,
            x: point.x,
            airloads,
            loads: out,
        }
    }
}

/// Each point of `points` with its lag state where it is aerodynamic and `lags` has them
/// (they are in the aerodynamic points' order), and the aerodynamic index.
pub(super) fn with_lags<'a, T: nalgebra::Scalar + Copy>(
    points: &'a [SpatialPoint<T>],
    lags: &'a [LagState<T>],
) -> impl Iterator<Item = (&'a SpatialPoint<T>, Option<(usize, LagState<T>)>)> + 'a {
    let mut next = 0;
    points.iter().map(move |point| {
        let lag = if let Body::Section(_, Some(_)) = &point.body {
            let s = next;
            next += 1;
            lags.get(s).map(|l| (s, *l))
        } else {
            None
        };
        (point, lag)
    })
}
