//! The periodic blade response in forward flight by finite elements in time, solved
//! together with the vehicle's propulsive trim by Newton's method on the exact Jacobian.
//!
//! Unknowns: the modal coordinates p at every time node (q = q₀ + Φp, with q₀ the
//! centrifugally stretched equilibrium and Φ the coupled rotating modes at the reference
//! pitch), with unsteady lift the two lag states of every aerodynamic point at every time
//! node (`unsteady.rs`), the six trim variables ([`Trim`](crate::flight::Trim)) and, with
//! Peters–He inflow, the inflow states' harmonic coefficients after them (`inflow.rs`;
//! their rows are the states' harmonic balance, forced by the blades' normal airloads).
//!
//! Response equations: Hamilton's principle in weak form over one revolution,
//! ∫ [δqᵀ(∂L/∂q + Q) + δq̇ᵀ ∂L/∂q̇] dψ = 0 (Eq. 3 with Q of Eq. 2 in its nonlinear form),
//! with L the blade's Lagrangian density (structure plus the apparent mass of the air,
//! every nonlinear structural and inertial term of the section kinematics kept) and Q the
//! quasi-steady airloads. The tangent (Eq. 5) is exact: the Hessian of L and the
//! Jacobian of Q come from dual numbers, so Newton converges quadratically and the
//! converged Jacobian is the one the sensitivities need.
//!
//! Trim equations: the vehicle's force balance (three forces) and roll and pitch moment
//! about its c.g., with the mean hub loads, weight and fuselage drag, and the momentum
//! equation for the mean inflow. The mean hub loads need no accelerations: over a
//! periodic revolution the blade's momentum returns to itself, so the mean of its rate
//! is zero and the mean hub loads are the mean airloads (see [`hub_loads`]).
//!
//! # Layers
//!
//! Each file is one idea and builds only on the ones above it in this list; each holds
//! its values beside their derivatives (the dual-number passes along a design variable
//! sit with the value they differentiate).
//!
//! - `dual.rs`: the number types the model is evaluated in and the seeding of vector dual
//!   numbers for Jacobians;
//! - this root: the model data ([`ForwardFlight`], and [`DesignTangent`], the same data
//!   differentiated along a design variable) and the spatial point set the span
//!   integrals run over, with the modal state at a time point;
//! - `inflow.rs`: the Peters–He inflow states as unknowns: the wind through the disk, the
//!   induced inflow the states give at a point (which `section.rs`'s locals take), the
//!   forcing from one time point's span sums of the normal airloads, the harmonic-balance
//!   rows;
//! - `section.rs`: what is at one spatial point: the section kinematics (field map,
//!   locals, station), the energies, the airloads and the force-summation quantities;
//! - `motion.rs`: the blade's equations of motion at one time point, solved for the modal
//!   accelerations (the paper's Eq. 34) that the force summation needs;
//! - `loads.rs`: force summation, one blade's root loads and their harmonics, and
//!   [`hub_loads`]: the rotor's hub loads in the fixed frame and their harmonic parts;
//! - `trim.rs`: the vehicle's trim equations at the mean hub loads;
//! - `unsteady.rs`: the unsteady-lift states at the time points and their equations'
//!   weak-form terms at one point;
//! - `weak_form.rs`: the weak form in time: the coupled residual and its exact Jacobian;
//! - `newton.rs`: the Newton solve of the coupled trim and response, its settings and
//!   errors (its linear algebra, `Factorised`, is `crate::linalg`);
//! - on top: `linearised.rs`, the equations of motion linearised about the periodic
//!   solution (for stability) and its design derivative; `tangent.rs`, the design
//!   tangents of the model data; and `derivative/`, the design derivatives of the
//!   residual and of the loads from the linearisations the analysis keeps.

use nalgebra::{DMatrix, DVector, SMatrix};
use num_dual::Dual64;

use crate::aero::AeroSection;
use crate::flight::{self, FlightCondition, TRIM_VARIABLES};
use crate::modes::{self, ModeSet};
use crate::problem::{InflowModel, Problem, UnsteadyLift};
use crate::quadrature::gauss_legendre;
use crate::structure::BladeStructure;
use crate::structure::element::{self, DISPLACEMENT_ROWS, ElementModel, MassMoments, field};
use crate::time_element::{TimeMesh, TimeShape};

mod derivative;
mod dual;
pub mod hub_loads;
mod inflow;
mod linearised;
mod loads;
mod motion;
mod newton;
mod section;
mod tangent;
mod trim;
mod unsteady;
mod weak_form;

pub(crate) use crate::linalg::Factorised;
pub use dual::Real;
pub(crate) use linearised::{InflowCoupling, Linearisation};
pub(crate) use loads::BladeLoadsAt;
pub use loads::LoadHarmonics;
pub(crate) use motion::AccelerationAt;
pub use newton::{
    ConvergedSystem, MeshResonance, NewtonSettings, NewtonStep, ResponseError, Solution, WarmStart,
    format_history,
};
pub(crate) use trim::trim_equations_of;

/// What is at a spatial integration point.
#[derive(Debug, Clone)]
enum Body<T> {
    /// A structural section, with its airfoil where it is outboard of the cut-out.
    Section(element::Section<T>, Option<AeroSection>),
    /// The non-structural mass of an element.
    Point(MassMoments<T>),
    /// The springs of the root hinges (at the root node, massless).
    Hinge(element::HingeSpring),
}

/// A spatial integration point with its modal shape functions, in the number type `T`
/// (plain values, or dual numbers carrying a design derivative).
#[derive(Debug, Clone)]
struct SpatialPoint<T: nalgebra::Scalar> {
    /// Quadrature weight times element length (1 for a point mass).
    weight: f64,
    /// Element and local coordinate.
    element: usize,
    xi: f64,
    /// Radial position.
    x: f64,
    /// Displacement fields per unit modal coordinate, 10 × m.
    displacement: DMatrix<T>,
    /// Rate fields per unit modal velocity, 6 × m.
    rate: DMatrix<T>,
    /// Displacement fields of the stretched equilibrium.
    base: [T; 10],
    /// Foreshortening matrix S(x), m × m: s = ½pᵀSp.
    foreshortening: DMatrix<T>,
    body: Body<T>,
}

/// A point in another number type (`f` maps every entry: e.g. plain values into dual
/// numbers with zero derivative parts).
fn map_point<T: Real, S: nalgebra::Scalar>(
    p: &SpatialPoint<T>,
    f: impl Fn(T) -> S + Copy,
) -> SpatialPoint<S> {
    SpatialPoint {
        weight: p.weight,
        element: p.element,
        xi: p.xi,
        x: p.x,
        displacement: p.displacement.map(f),
        rate: p.rate.map(f),
        base: p.base.map(f),
        foreshortening: p.foreshortening.map(f),
        body: match &p.body {
            Body::Section(s, a) => Body::Section(s.map(f), a.clone()),
            Body::Point(m) => Body::Point(m.map(f)),
            Body::Hinge(h) => Body::Hinge(*h),
        },
    }
}

/// The shape-matrix rows of the slopes v′ and w′, which the foreshortening integrates.
const SLOPE_ROWS: [usize; 2] = [field::V1, field::W1];

/// The rows of a global matrix at an element's dofs (zero where the root is held).
fn element_rows<T: Real>(
    map: &[Option<usize>; element::ELEMENT_DOFS],
    global: &DMatrix<T>,
) -> DMatrix<T> {
    DMatrix::from_fn(element::ELEMENT_DOFS, global.ncols(), |i, j| {
        map[i].map_or(T::zero(), |g| global[(g, j)])
    })
}

/// Rows `rows` of a shape matrix times `local` (element dofs × k), skipping the shape
/// matrix's zeros: each row has at most four entries.
fn shape_times(
    b: &SMatrix<f64, 10, { element::ELEMENT_DOFS }>,
    rows: &[usize],
    local: &DMatrix<f64>,
) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(rows.len(), local.ncols());
    for (r, &row) in rows.iter().enumerate() {
        for c in 0..element::ELEMENT_DOFS {
            let coefficient = b[(row, c)];
            if coefficient != 0.0 {
                for j in 0..local.ncols() {
                    out[(r, j)] += coefficient * local[(c, j)];
                }
            }
        }
    }
    out
}

/// The spatial points of a blade: every Gauss point of every element, and each
/// non-structural mass that `with_point_mass` keeps, with their modal shape functions and
/// the foreshortening matrix from the root.
fn build_points<T: Real>(
    problem: &Problem,
    elements: &[ElementModel<T>],
    structure: &BladeStructure<f64>,
    basis: &DMatrix<T>,
    equilibrium: &DVector<T>,
    with_point_mass: impl Fn(&element::PointMass<T>) -> bool,
) -> Vec<SpatialPoint<T>> {
    let m = basis.ncols();
    let cutout = problem.rotor.root_cutout;
    let lift = |b: &SMatrix<f64, 10, { element::ELEMENT_DOFS }>, rows: &[usize]| {
        DMatrix::from_fn(rows.len(), element::ELEMENT_DOFS, |r, c| {
            T::from(b[(rows[r], c)])
        })
    };
    // ∫(Φ_v′ᵀΦ_v′ + Φ_w′ᵀΦ_w′)dx over one element from its start to ξ = upto. The slopes
    // are quadratic in ξ, their products quartic: three Gauss points are exact.
    let slope_gram = |length: f64, local_basis: &DMatrix<T>, upto: f64| {
        let mut total = DMatrix::zeros(m, m);
        for (xi, w) in gauss_legendre(3) {
            let b = element::shape_matrix(xi * upto, length);
            let slopes = lift(&b, &SLOPE_ROWS) * local_basis;
            total += slopes.transpose() * slopes * T::from(w * upto * length);
        }
        total
    };
    let table = AeroSection::table_of(problem);
    let mut points = Vec::new();
    let mut inboard = DMatrix::zeros(m, m);
    for (e, model) in elements.iter().enumerate() {
        let length = model.length;
        let map = structure.dof_map(e);
        let local_basis = element_rows(&map, basis);
        let local_q0 = DVector::from_fn(element::ELEMENT_DOFS, |i, _| {
            map[i].map_or(T::zero(), |g| equilibrium[g])
        });
        let mut project = |xi: f64, weight: f64, body: Body<T>| {
            let b = element::shape_matrix(xi, length);
            let bd = lift(&b, &DISPLACEMENT_ROWS);
            let base_fields = &bd * &local_q0;
            points.push(SpatialPoint {
                foreshortening: &inboard + slope_gram(length, &local_basis, xi),
                weight,
                element: e,
                xi,
                x: model.x_start + xi * length,
                displacement: &bd * &local_basis,
                rate: lift(&b, &field::WITH_RATE) * &local_basis,
                base: std::array::from_fn(|r| base_fields[r]),
                body,
            });
        };
        for &(xi, w) in element::gauss_points() {
            let x = model.x_start + xi * length;
            let airfoil =
                (x >= cutout).then(|| AeroSection::from_problem(problem, e, table.as_ref()));
            project(xi, w * length, Body::Section(model.section, airfoil));
        }
        let pm = model.point_mass;
        if with_point_mass(&pm) {
            project(
                pm.station,
                1.0,
                Body::Point(MassMoments::point(pm.mass, pm.offset)),
            );
        }
        inboard += slope_gram(length, &local_basis, 1.0);
    }
    let h = structure.hinge;
    if h.flap_spring.is_some() || h.lag_spring.is_some() {
        let spring = element::HingeSpring {
            lag: h.lag_spring.unwrap_or(0.0),
            flap: h.flap_spring.unwrap_or(0.0),
        };
        let local_basis = element_rows(&structure.dof_map(0), basis);
        let b = element::shape_matrix(0.0, elements[0].length);
        points.push(SpatialPoint {
            foreshortening: DMatrix::zeros(m, m),
            weight: 1.0,
            element: 0,
            xi: 0.0,
            x: 0.0,
            displacement: lift(&b, &DISPLACEMENT_ROWS) * &local_basis,
            rate: lift(&b, &field::WITH_RATE) * &local_basis,
            base: [T::zero(); 10],
            body: Body::Hinge(spring),
        });
    }
    points
}

/// Which point a spatial point is: element, local coordinate, and section, point mass
/// or hinge.
fn point_key<T: nalgebra::Scalar>(point: &SpatialPoint<T>) -> (usize, u64, u8) {
    let body = match point.body {
        Body::Section(..) => 0,
        Body::Point(_) => 1,
        Body::Hinge(_) => 2,
    };
    (point.element, point.xi.to_bits(), body)
}

/// The blade in forward flight: everything that does not change during the Newton
/// iteration.
#[derive(Debug, Clone)]
pub struct ForwardFlight {
    /// The problem.
    pub problem: Problem,
    /// The coupled rotating modes (at the reference pitch).
    pub modes: ModeSet,
    /// Modal matrix Φ of the kept modes, dofs × m.
    pub basis: DMatrix<f64>,
    /// The structure the modes are computed from (at the reference pitch).
    pub modal_structure: BladeStructure<f64>,
    /// The time mesh.
    pub mesh: TimeMesh,
    /// Flight condition.
    pub flight: FlightCondition,
    /// Geometry of the elements with zero collective (pitch changes are added).
    elements: Vec<ElementModel<f64>>,
    points: Vec<SpatialPoint<f64>>,
    /// Quadrature for force summation in each time element: 2k + 4 Gauss points, which
    /// resolve the 4P in-plane hub loads to 0.03% (eight points left 0.2%).
    pub loads_rule: Vec<(f64, f64)>,
    precone: f64,
    inflow: InflowModel,
    /// The Peters–He states' model and the coefficients the locals are evaluated at
    /// (`None` with the other inflow models).
    pub(crate) dynamic_inflow: Option<inflow::DynamicInflow>,
    /// Whether the passes over the time points (the Jacobian's, the residual's, the
    /// accelerations', the force summation's) run in parallel ([`Self::over_time_points`]).
    time_points_in_parallel: bool,
    /// Whether the circulatory lift lags by Jones' states ([`unsteady`]).
    unsteady: bool,
    /// The spatial points with an airfoil.
    aero_points: usize,
    /// The lag states' relaxation rates' multiplier ([`Self::set_lag_rate_scale`]).
    lag_scale: f64,
}

/// The forward-flight model's data differentiated with respect to one design variable.
pub struct DesignTangent {
    points: Vec<SpatialPoint<Dual64>>,
    /// Φ and dΦ.
    pub basis: DMatrix<Dual64>,
    /// q₀ and dq₀.
    pub equilibrium: DVector<Dual64>,
    /// dω of each kept mode.
    pub frequencies: Vec<f64>,
}

impl ForwardFlight {
    /// Runs the passes over the time points of each Jacobian, residual, acceleration and
    /// force summation in parallel on the current rayon pool (`on`), or one after another
    /// (the default: where analyses run side by side, as in sweeps and several starts,
    /// one thread each is the better use of the cores). Either gives the same numbers to
    /// the last bit: each time point's terms are computed alone, and they are summed in
    /// the same order.
    pub fn set_time_points_in_parallel(&mut self, on: bool) {
        self.time_points_in_parallel = on;
    }

    /// `f` at each of `items` (time points, or what is computed per time point), in
    /// order; in parallel where [`Self::set_time_points_in_parallel`] asks.
    pub(crate) fn over_time_points<S: Sync, R: Send>(
        &self,
        items: &[S],
        f: impl Fn(&S) -> R + Sync + Send,
    ) -> Vec<R> {
        use rayon::prelude::*;
        if self.time_points_in_parallel {
            items.par_iter().map(f).collect()
        } else {
            items.iter().map(f).collect()
        }
    }
}

impl ForwardFlight {
    /// Sets up the forward-flight model of a problem: modes at the reference pitch,
    /// spatial points, time mesh.
    pub fn new(problem: &Problem) -> Result<Self, ResponseError> {
        // The stretched equilibrium is what the modal coordinates are measured from and
        // what the foreshortening is taken about: the response has no other.
        if !problem.discretisation.stretched_tension {
            return Err(ResponseError::ModelOption {
                option: "stretched_tension",
            });
        }
        let reference = flight::reference_pitch(problem);
        let modal_structure = BladeStructure::from_problem(problem, reference);
        let start = BladeStructure::start_of(problem, reference);
        let modes = modes::rotating_modes(
            &modal_structure,
            start.as_ref(),
            1.0,
            &problem.discretisation.modes,
        )?;
        let n = modal_structure.dofs();
        let m = modes.kept.len();
        let basis = DMatrix::from_fn(n, m, |i, j| modes.all[modes.kept[j]].shape[i]);
        let geometry = BladeStructure::from_problem(problem, 0.0);
        let points = build_points(
            problem,
            &geometry.elements,
            &geometry,
            &basis,
            &modes.matrices.equilibrium,
            // Negative only under a finite-difference step, but kept so that the model is
            // smooth through zero non-structural mass.
            |pm| pm.mass != 0.0,
        );
        let aero_points = points
            .iter()
            .filter(|p| matches!(p.body, Body::Section(_, Some(_))))
            .count();
        let d = &problem.discretisation;
        Ok(ForwardFlight {
            problem: problem.clone(),
            modes,
            basis,
            modal_structure,
            mesh: TimeMesh::new(d.time_elements, d.time_order, d.time_order + 2),
            flight: FlightCondition::from_problem(problem),
            elements: geometry.elements,
            points,
            loads_rule: gauss_legendre(2 * d.time_order + 4),
            precone: problem.rotor.precone_deg.to_radians(),
            inflow: problem.flight.inflow,
            dynamic_inflow: problem.flight.peters_he_settings().map(|settings| {
                let flight = FlightCondition::from_problem(problem);
                inflow::DynamicInflow::new(&settings, flight.blades, flight.force_unit)
            }),
            time_points_in_parallel: false,
            unsteady: problem.airfoil.unsteady_lift == UnsteadyLift::Jones,
            aero_points,
            lag_scale: 1.0,
        })
    }

    /// Number of kept modes m.
    pub fn modes_kept(&self) -> usize {
        self.basis.ncols()
    }

    /// Number of unknowns of the coupled system: at each time node the modal coordinates
    /// and the lag states ([`Self::width`]), then the trim.
    pub fn unknowns(&self) -> usize {
        self.mesh.nodes() * self.width() + TRIM_VARIABLES + self.inflow_unknowns()
    }

    /// The number of Peters–He inflow unknowns (the states' harmonic coefficients, after
    /// the trim in the coupled unknowns; none with the other inflow models).
    pub fn inflow_unknowns(&self) -> usize {
        self.dynamic_inflow.as_ref().map_or(0, |d| d.unknowns())
    }

    /// Whether the inflow is Peters & He's finite-state model, whose states are unknowns
    /// of the coupled system.
    pub fn has_inflow_states(&self) -> bool {
        self.dynamic_inflow.is_some()
    }

    /// Whether the design derivatives can come from the kept linearisations
    /// (`response::derivative`), which carry neither the unsteady-lift states nor the
    /// Peters–He coefficients; where not, from one dual-number pass through the whole
    /// model per variable, exact all the same.
    pub(crate) fn kept_linearisations_apply(&self) -> bool {
        self.lag_states() == 0 && !self.has_inflow_states()
    }

    /// The model evaluated at the Peters–He states' coefficients `states` (the inflow
    /// unknowns of a [`Solution`]): every load, acceleration and linearisation of it then
    /// sees their inflow. Without inflow states, the model itself (`states` empty). A
    /// new model's states are NaN until set here ([`crate::analysis::Analysis`] sets the
    /// solved ones), so that a load evaluated without them is NaN, never wrong quietly.
    pub fn with_inflow_states(mut self, states: &[f64]) -> Self {
        self.set_inflow_states(states);
        self
    }

    /// [`Self::with_inflow_states`] in place.
    pub(crate) fn set_inflow_states(&mut self, states: &[f64]) {
        match &mut self.dynamic_inflow {
            Some(d) => {
                assert_eq!(states.len(), d.unknowns(), "one coefficient an unknown");
                d.coefficients.copy_from_slice(states);
            }
            None => assert!(states.is_empty(), "no inflow states in this model"),
        }
    }

    /// The model at inflow states `states`: itself when they are its own (or it has
    /// none), else a copy with them.
    fn at_inflow_states(&self, states: &[f64]) -> std::borrow::Cow<'_, ForwardFlight> {
        match &self.dynamic_inflow {
            Some(d) if d.coefficients.as_slice() != states => {
                std::borrow::Cow::Owned(self.clone().with_inflow_states(states))
            }
            _ => std::borrow::Cow::Borrowed(self),
        }
    }

    /// The structure of the elements with zero collective, as the spatial points are
    /// built from.
    fn geometry(&self) -> BladeStructure<f64> {
        BladeStructure {
            elements: self.elements.clone(),
            precone: self.precone,
            hinge: self.modal_structure.hinge,
            stretched_tension: self.modal_structure.stretched_tension,
        }
    }

    /// Modal coordinates and velocities at a time point (the nodal matrix's first m
    /// columns; the lag states are the rest).
    fn modal_state<T: Real>(
        &self,
        nodal: &DMatrix<T>,
        shape: &TimeShape,
    ) -> (DVector<T>, DVector<T>) {
        let m = self.modes_kept();
        let mut p = DVector::zeros(m);
        let mut pdot = DVector::zeros(m);
        for (k, &node) in shape.nodes.iter().enumerate() {
            for j in 0..m {
                p[j] += nodal[(node, j)] * shape.value[k];
                pdot[j] += nodal[(node, j)] * shape.rate[k];
            }
        }
        (p, pdot)
    }

    /// Modal coordinates and velocities of a solution at azimuth ψ.
    pub fn state_at(&self, nodal: &DMatrix<f64>, psi: f64) -> (DVector<f64>, DVector<f64>) {
        let (e, xi) = self.mesh.locate(psi);
        self.modal_state(nodal, &self.mesh.shape(e, xi, 0.0))
    }

    /// Tip displacements (flap w, lag v, torsion φ) at azimuth ψ.
    pub fn tip_response(&self, nodal: &DMatrix<f64>, psi: f64) -> [f64; 3] {
        self.tip_displacements(&self.state_at(nodal, psi).0)
    }

    /// Tip displacements (flap w, lag v, torsion φ) for modal coordinates p.
    pub fn tip_displacements(&self, p: &DVector<f64>) -> [f64; 3] {
        use crate::structure::DofKind;
        let geometry = self.geometry();
        let q = &self.basis * p + &self.modes.matrices.equilibrium;
        [
            q[geometry.tip_dof(DofKind::Flap)],
            q[geometry.tip_dof(DofKind::Lag)],
            q[geometry.tip_dof(DofKind::Torsion)],
        ]
    }
}
