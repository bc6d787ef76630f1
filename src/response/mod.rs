//! The periodic blade response in forward flight by finite elements in time, solved
//! together with the vehicle's propulsive trim by Newton's method on the exact Jacobian.
//!
//! Unknowns: the modal coordinates p at every time node (q = q₀ + Φp, with q₀ the
//! centrifugally stretched equilibrium and Φ the coupled rotating modes at the reference
//! pitch) and the six trim variables ([`Trim`]).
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
//! is zero and the mean hub loads are the mean airloads (see [`crate::hub_loads`]).

use nalgebra::{DMatrix, DVector, SMatrix};
use num_dual::{Dual64, DualNum, DualSVec64, DualVec, HyperDual64};
use serde::{Deserialize, Serialize};

use crate::aero::{self, AeroSection};
use crate::flight::{self, FlightCondition, TRIM_VARIABLES, Trim};
use crate::modes::{self, ModeSet, ModesError};
use crate::problem::{DesignVariable, InflowModel, Problem};
use crate::quadrature::gauss_legendre;
use crate::structure::element::{
    self, DISPLACEMENT_ROWS, ElementModel, FIELDS, KineticParts, MassMoments, PITCH, PITCH_RATE,
    Station, field,
};
use crate::structure::{BladeStructure, Property};
use crate::time_element::{TimeMesh, TimeShape};

mod derivative;
pub use derivative::{MeanLinearisation, MotionLinearisation, WeakFormLinearisation};

/// Local inputs of the airloads besides the fields: pitch change, pitch rate, and the
/// air velocity at the section in the rotating hub frame.
pub const LOCALS: usize = 5;

/// Variables the point loads are differentiated in: fields, then the locals.
const LOAD_VARS: usize = FIELDS + LOCALS;

/// Outputs of the point loads used by force summation: aerodynamic force and moment
/// about the hub, blade momentum and angular momentum, and the apparent mass's.
pub const LOAD_OUTPUTS: usize = 18;

/// The field slots the airloads' generalised forces act on: u, v, w, φ.
const AIRLOAD_SLOTS: [usize; 4] = [field::U, field::V, field::W, field::PHI];

/// The blade's kinetic energy and the air's apparent mass: they share the section
/// motion, so they are differentiated together.
#[derive(Debug, Clone, Copy)]
pub struct KineticWithAir<T> {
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

/// Settings of the Newton iteration.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct NewtonSettings {
    /// Most iterations before giving up.
    pub max_iterations: usize,
    /// Converged when the largest response and trim residuals are below this.
    pub tolerance: f64,
}

impl Default for NewtonSettings {
    fn default() -> Self {
        NewtonSettings {
            max_iterations: 40,
            tolerance: 1e-10,
        }
    }
}

/// One Newton iteration, for the residual history.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct NewtonStep {
    /// Iteration number (0 is the first guess).
    pub iteration: usize,
    /// Largest response residual (modal generalised force).
    pub response_residual: f64,
    /// Largest trim residual (forces and moments over the weight; inflow over C_W).
    pub trim_residual: f64,
    /// Largest change of any unknown in the step that followed (0 at the last).
    pub step: f64,
    /// Line-search factor of that step.
    pub step_length: f64,
}

/// Why the forward-flight solution failed.
#[derive(Debug, thiserror::Error)]
pub enum ResponseError {
    /// A model option is off that the forward-flight response does not offer.
    #[error(
        "discretisation.{option} = false: the forward-flight response keeps this term (only `modes` can leave it out)"
    )]
    ModelOption {
        /// The option's problem-file name.
        option: &'static str,
    },
    /// The modes could not be computed.
    #[error(transparent)]
    Modes(#[from] ModesError),
    /// Newton did not converge.
    #[error("the coupled trim and response did not converge in {} iterations: {}", .history.len().saturating_sub(1), format_history(.history))]
    NotConverged {
        /// The residual history.
        history: Vec<NewtonStep>,
    },
    /// Newton converged, but the force summation's mean hub loads do not balance the
    /// trim equations: the time mesh is too coarse for the loads, and the answer is not
    /// a trimmed rotor.
    #[error(
        "the solution converged but is not trimmed: the force summation's mean hub loads leave the {equation} equation unbalanced by {:.2}% of the weight (tolerance {:.2}%); the time discretisation is too coarse for the loads (add time elements)",
        100.0 * .imbalance.abs(),
        100.0 * .tolerance
    )]
    Unbalanced {
        /// The worst trim equation.
        equation: String,
        /// Its residual, over the weight (the thrust for the inflow equation).
        imbalance: f64,
        /// The tolerance it exceeds.
        tolerance: f64,
    },
    /// The Jacobian is singular.
    #[error("the coupled trim Jacobian is singular at iteration {iteration}: {}", format_history(.history))]
    Singular {
        /// The iteration.
        iteration: usize,
        /// The residual history.
        history: Vec<NewtonStep>,
    },
}

/// The residual history as a table.
pub fn format_history(history: &[NewtonStep]) -> String {
    let mut out = String::from("\n  iter  response residual  trim residual  step      length\n");
    for h in history {
        out += &format!(
            "  {:>4}  {:>17.3e}  {:>13.3e}  {:>8.2e}  {:>6.3}\n",
            h.iteration, h.response_residual, h.trim_residual, h.step, h.step_length
        );
    }
    out
}

/// The fields at a point and their Jacobians in p and ṗ (16 × m each).
struct FieldMap<T: nalgebra::Scalar> {
    f: [T; FIELDS],
    dp: DMatrix<T>,
    dv: DMatrix<T>,
}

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

/// The elastic energy at a point, taken with −: a beam section's strain energy or the
/// hinge springs'.
enum Elastic<T> {
    Beam(element::Strain<T>),
    Hinge(element::HingeSpring),
}

impl<T: DualNum<Primitive = f64> + Copy> Elastic<T> {
    /// Adds `scale` times its gradient to `out`.
    fn add_gradient(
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
    fn add_hessian(
        &self,
        out: &mut element::DensityDerivatives<T>,
        f: &[T; FIELDS],
        station: &Station<T>,
        scale: f64,
    ) {
        match self {
            Elastic::Beam(s) => element::add_hessian(out, f, station, s, scale),
            Elastic::Hinge(h) => element::add_hessian(out, f, station, h, scale),
        }
    }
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

/// Number types the model can be evaluated in.
pub trait Real: DualNum<Primitive = f64> + Copy + nalgebra::RealField {}
impl<T: DualNum<Primitive = f64> + Copy + nalgebra::RealField> Real for T {}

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
            Body::Section(s, a) => Body::Section(s.map(f), *a),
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
            let airfoil = (x >= cutout).then(|| AeroSection::from_problem(problem, e));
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
}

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

/// What the derivative parts of the design tangents' points need from the plain model,
/// computed once for all the design variables: per point, its shape matrix and its slope
/// moments QΦ (empty at the hinge, which nothing foreshortens), and each element's over
/// its whole length.
struct Projections {
    shapes: Vec<SMatrix<f64, 10, { element::ELEMENT_DOFS }>>,
    slope_moments: Vec<DMatrix<f64>>,
    element_slope_moments: Vec<DMatrix<f64>>,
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

/// The linearised equations of motion at one azimuth ([`ForwardFlight::linearisation`]).
pub struct Linearisation {
    /// Azimuth ψ.
    pub psi: f64,
    /// A(ψ), 2m × 2m, for the state (δp, δṗ).
    pub a: DMatrix<f64>,
    /// The solution's accelerations p̈ at ψ.
    pddot: DVector<f64>,
    /// The modal mass matrix ∂²L/∂ṗ² at ψ.
    mass: Factorised,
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

/// Modal terms of the weak form at one time point, summed over the span.
#[derive(Debug, Clone)]
struct TimePointTerms {
    r_d: DVector<f64>,
    r_r: DVector<f64>,
    j_dd: DMatrix<f64>,
    j_dr: DMatrix<f64>,
    j_rd: DMatrix<f64>,
    j_rr: DMatrix<f64>,
    j_dt: DMatrix<f64>,
    j_rt: DMatrix<f64>,
    /// At each spatial point, what the design derivatives need.
    points: Vec<WeakFormPoint>,
}

/// The weak form's field forces at one spatial point of one time point.
#[derive(Debug, Clone)]
struct WeakFormPoint {
    /// ∂L/∂f + Q.
    force: [f64; FIELDS],
    /// Their Jacobian in the fields.
    jacobian: SMatrix<f64, FIELDS, FIELDS>,
}

/// The weak form linearised at every spatial point of every time point, kept from the
/// last Newton Jacobian for the design derivatives at fixed state.
#[derive(Debug, Clone)]
pub struct WeakForm {
    /// By time point, then spatial point of the model.
    points: Vec<Vec<WeakFormPoint>>,
    /// The blade loads at the weak form's time points (the trim equations' mean).
    loads: Vec<BladeLoadsAt>,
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
    /// The time shape functions of the point.
    pub shape: TimeShape,
    /// At each spatial point of the model, the Jacobians in the fields and locals, kept
    /// for the design derivatives.
    points: Vec<PointLoads>,
}

/// The force-summation quantities of one spatial point differentiated in its fields and
/// locals (the [`LOAD_VARS`] variables).
#[derive(Debug, Clone)]
struct PointLoads {
    /// The [`LOAD_OUTPUTS`] quantities.
    jacobian: SMatrix<f64, LOAD_OUTPUTS, LOAD_VARS>,
    /// The airloads as generalised forces on u, v, w, φ.
    airloads: SMatrix<f64, 4, LOAD_VARS>,
}

/// The equations of motion at one force-summation point of a state.
pub struct AccelerationAt {
    /// The modal accelerations p̈.
    pub pddot: DVector<f64>,
    /// The modal mass matrix ∂²L/∂ṗ², factorised.
    pub mass: Factorised,
    /// At each spatial point of the model, what the design derivatives need.
    points: Vec<PointForces>,
}

/// The field forces at one spatial point of a force-summation point.
struct PointForces {
    /// ∂L/∂f + Q: the kinetic minus the elastic energy's gradient plus the airloads.
    force: [f64; FIELDS],
    /// The kinetic energy's (with the apparent mass) Hessian: rows the fields, columns
    /// the [`element::VARS`] variables.
    kinetic_hessian: SMatrix<f64, FIELDS, { element::VARS }>,
}

/// The flow at one aerodynamic section ([`ForwardFlight::section_flows`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionFlow {
    /// Radius x/R.
    pub x: f64,
    /// Spanwise quadrature weight (a length, in R).
    pub weight: f64,
    /// Angle of attack at the three-quarter chord, radians; `None` in reverse flow.
    pub angle_of_attack: Option<f64>,
}

/// Where Newton's method starts ([`ForwardFlight::solve_from`]): the trim and the nodal
/// modal coordinates of a converged solution.
#[derive(Debug, Clone, PartialEq)]
pub struct WarmStart {
    /// The trim.
    pub trim: Trim,
    /// Modal coordinates at each time node (nodes × m).
    pub nodal: DMatrix<f64>,
}

impl WarmStart {
    /// The start a converged solution gives.
    pub fn of(solution: &Solution) -> Self {
        WarmStart {
            trim: solution.trim,
            nodal: solution.nodal.clone(),
        }
    }
}

/// The converged periodic response and trim.
#[derive(Debug, Clone)]
pub struct Solution {
    /// Trim.
    pub trim: Trim,
    /// Modal coordinates at each time node (nodes × m).
    pub nodal: DMatrix<f64>,
    /// Residual history.
    pub history: Vec<NewtonStep>,
    /// The converged Jacobian of the coupled system (unknowns: nodal values node by
    /// node, then the trim).
    pub jacobian: DMatrix<f64>,
    /// The weak form linearised where the Jacobian was taken.
    pub weak_form: WeakForm,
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
        })
    }

    /// Number of kept modes m.
    pub fn modes_kept(&self) -> usize {
        self.basis.ncols()
    }

    /// Number of unknowns of the coupled system.
    pub fn unknowns(&self) -> usize {
        self.mesh.nodes() * self.modes_kept() + TRIM_VARIABLES
    }

    /// Modal coordinates and velocities at a time point.
    fn modal_state<T: Real>(
        &self,
        nodal: &DMatrix<T>,
        shape: &TimeShape,
    ) -> (DVector<T>, DVector<T>) {
        let m = nodal.ncols();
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

    /// The section fields at a spatial point and their derivatives in the modal
    /// coordinates and velocities.
    ///
    /// The axial modes carry the elastic stretch u_e; the axial displacement is
    /// u = u_e − s with the foreshortening s(x) = ½∫₀ˣ(v′² + w′²)dx = ½pᵀS(x)p, so the
    /// strain u′ + (v′² + w′²)/2 is the elastic u_e′ and bending does not have to stretch
    /// the stiff axial modes to shorten the blade (which would lock the flapping).
    fn field_map<T: Real>(
        &self,
        point: &SpatialPoint<T>,
        p: &DVector<T>,
        pdot: &DVector<T>,
    ) -> FieldMap<T> {
        let m = p.len();
        let d = &point.displacement * p;
        let r = &point.rate * pdot;
        let mut f: [T; FIELDS] = std::array::from_fn(|i| {
            if i < 10 {
                point.base[i] + d[i]
            } else {
                r[i - 10]
            }
        });
        let mut dp = DMatrix::zeros(FIELDS, m);
        let mut dv = DMatrix::zeros(FIELDS, m);
        dp.rows_mut(0, 10).copy_from(&point.displacement);
        dv.rows_mut(10, 6).copy_from(&point.rate);
        let sp = &point.foreshortening * p;
        let sv = &point.foreshortening * pdot;
        let (v1, w1) = (f[field::V1], f[field::W1]);
        f[field::U] -= p.dot(&sp) * 0.5;
        f[field::U1] -= (v1 * v1 + w1 * w1) * 0.5;
        f[field::RATE0] -= p.dot(&sv);
        for j in 0..m {
            dp[(field::U, j)] -= sp[j];
            dp[(field::U1, j)] -=
                v1 * point.displacement[(field::V1, j)] + w1 * point.displacement[(field::W1, j)];
            dp[(field::RATE0, j)] -= sv[j];
            dv[(field::RATE0, j)] -= sp[j];
        }
        FieldMap { f, dp, dv }
    }

    /// The second-derivative terms of the field map contracted with the field forces g:
    /// Σᵢ gᵢ ∂²fᵢ/∂p² and Σᵢ gᵢ ∂²fᵢ/∂p∂ṗ.
    fn field_curvature(
        &self,
        point: &SpatialPoint<f64>,
        g: &[f64; FIELDS],
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let v1 = point.displacement.row(field::V1);
        let w1 = point.displacement.row(field::W1);
        let pp = -(&point.foreshortening * g[field::U])
            - (v1.transpose() * v1 + w1.transpose() * w1) * g[field::U1];
        let pv = -(&point.foreshortening * g[field::RATE0]);
        (pp, pv)
    }

    /// Pitch change, pitch rate and air velocity at radius x and azimuth ψ, and their
    /// derivatives with respect to the trim.
    pub fn locals(
        &self,
        trim: &Trim,
        x: f64,
        psi: f64,
    ) -> ([f64; LOCALS], SMatrix<f64, LOCALS, TRIM_VARIABLES>) {
        let out = self.locals_at(&seeded(trim.to_array()), x, psi);
        (out.map(|v| v.re), jacobian(&out))
    }

    /// [`locals_of`] at radius x and azimuth ψ for this flight condition and inflow model.
    fn locals_at<S, P>(&self, trim: &[S; TRIM_VARIABLES], x: f64, psi: P) -> [S; LOCALS]
    where
        S: DualNum<Primitive = f64> + Copy,
        P: Into<S> + Copy + DualNum<Primitive = f64>,
    {
        locals_of(trim, x, psi, self.flight.advance_ratio, self.inflow)
    }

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
        self.acceleration_with(&self.points, p, pdot, &trim.to_array(), psi, &mut |_, _| {})
            .0
    }

    /// [`Self::acceleration`] for the points `points` in any number type. Only the kinetic
    /// energy depends on the rates, so only its Hessian is needed; the strain energy and
    /// the airloads enter through their values.
    fn acceleration_with<T: Real>(
        &self,
        points: &[SpatialPoint<T>],
        p: &DVector<T>,
        pdot: &DVector<T>,
        trim: &[T; TRIM_VARIABLES],
        psi: f64,
        keep: &mut dyn FnMut(&[T; FIELDS], &element::DensityDerivatives<T>),
    ) -> (DVector<T>, DMatrix<T>) {
        let m = p.len();
        let mut r_d = DVector::zeros(m);
        let mut j_rd = DMatrix::zeros(m, m);
        let mut j_rr = DMatrix::zeros(m, m);
        let mut j_rl = DMatrix::zeros(m, 2);
        for point in points {
            let map = self.field_map(point, p, pdot);
            let f = map.f;
            let locals = self.locals_at(trim, point.x, psi);
            let station = self.station(point, locals[0], locals[1]);
            let mut d = element::DensityDerivatives::zeros();
            let (kinetic, strain) = self.densities(point);
            element::add_hessian(&mut d, &f, &station, &kinetic, 1.0);
            let mut g: [T; FIELDS] = std::array::from_fn(|i| d.gradient[i]);
            if let Some(strain) = &strain {
                let mut gs = nalgebra::SVector::<T, { element::VARS }>::zeros();
                strain.add_gradient(&mut gs, &f, &station, -1.0);
                for (i, gi) in g.iter_mut().enumerate() {
                    *gi += gs[i];
                }
            }
            if let Body::Section(_, Some(airfoil)) = &point.body {
                let q = self.generalised_airloads(point, airfoil, &f, &locals);
                for (k, &slot) in AIRLOAD_SLOTS.iter().enumerate() {
                    g[slot] += q[k];
                }
            }
            keep(&g, &d);
            let w = T::from(point.weight);
            let gv = DVector::from_column_slice(&g);
            r_d += map.dp.transpose() * &gv * w;
            let h = DMatrix::from_fn(FIELDS, FIELDS, |i, j| d.hessian[(i, j)]);
            let h_dv = &h * &map.dv;
            // ∂²U̇/∂p∂ṗ = −S: the foreshortening's curvature of the field map.
            j_rd += (h_dv.transpose() * &map.dp - &point.foreshortening * g[field::RATE0]) * w;
            j_rr += map.dv.transpose() * &h_dv * w;
            let h_l = DMatrix::from_fn(FIELDS, 2, |i, j| d.hessian[(i, PITCH + j)]);
            j_rl += map.dv.transpose() * h_l * w;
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
    /// rates through the azimuth (`azimuth` carries a unit derivative part).
    #[allow(clippy::type_complexity)]
    fn along_motion<T: Real>(
        &self,
        point: &SpatialPoint<T>,
        p: &DVector<T>,
        pdot: &DVector<T>,
        pddot: &DVector<T>,
        trim: &[num_dual::Dual<T>; TRIM_VARIABLES],
        azimuth: num_dual::Dual<T>,
    ) -> (
        FieldMap<T>,
        [num_dual::Dual<T>; FIELDS],
        [num_dual::Dual<T>; LOCALS],
    ) {
        let map = self.field_map(point, p, pdot);
        let rates = &map.dp * pdot + &map.dv * pddot;
        let fields = std::array::from_fn(|i| num_dual::Dual::new(map.f[i], rates[i]));
        let locals = self.locals_at(trim, point.x, azimuth);
        (map, fields, locals)
    }

    /// The equations of motion's residual in modal form, E = d/dψ(∂L/∂ṗ) − ∂L/∂p − Q,
    /// at given accelerations p̈, without any Hessian: ∂L/∂ṗ by first-order dual numbers,
    /// its rate along the motion by a second dual number carrying ḟ and the pitch rate.
    /// Zero at the accelerations of [`Self::acceleration`]; in dual numbers along a
    /// design or state direction (p̈ held), its derivative part δE gives the
    /// accelerations' derivative δp̈ = −(∂²L/∂ṗ²)⁻¹δE.
    fn motion_equation_with<T: Real>(
        &self,
        points: &[SpatialPoint<T>],
        (p, pdot, pddot): (&DVector<T>, &DVector<T>, &DVector<T>),
        trim: &[T; TRIM_VARIABLES],
        psi: f64,
    ) -> DVector<T> {
        use num_dual::Dual;
        let m = p.len();
        let mut e = DVector::zeros(m);
        let trim_t: [Dual<T>; TRIM_VARIABLES] = trim.map(Dual::from_re);
        let azimuth = Dual::<T>::new(T::from(psi), T::one());
        for point in points {
            let (map, fields, locals) = self.along_motion(point, p, pdot, pddot, &trim_t, azimuth);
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
                let q = self.generalised_airloads(point, airfoil, &values, &local_values);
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

    /// The angle of attack of every aerodynamic section at azimuth ψ, with its radius and
    /// spanwise quadrature weight (`None` in reverse flow): what the model's validity is
    /// judged by.
    pub fn section_flows(&self, nodal: &DMatrix<f64>, trim: &Trim, psi: f64) -> Vec<SectionFlow> {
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
                let map = self.field_map(point, &p, &pdot);
                let locals: [f64; LOCALS] = self.locals_at(&controls, point.x, psi);
                let station = self.station(point, locals[0], locals[1]);
                let motion = element::section_motion(&map.f, &station);
                let air = [locals[2], locals[3], locals[4]];
                Some(SectionFlow {
                    x: point.x,
                    weight: point.weight,
                    angle_of_attack: aero::angle_of_attack(airfoil, &motion, &air),
                })
            })
            .collect()
    }

    /// One blade's root loads in the rotating frame at azimuth ψ (forces then moments),
    /// F = f_aero − k×P − Ṗ − ṗ_am with the momentum rates along the motion: the fields'
    /// rates ḟ = (∂f/∂p)ṗ + (∂f/∂ṗ)p̈ with p̈ from the equations of motion, and the
    /// rates of the pitch and of the air velocity, carried by one dual number; with its
    /// two integrals apart as well, the aerodynamic f_aero − ṗ_am (the air's apparent
    /// mass with the airload) and the inertial −k×P − Ṗ.
    fn root_load_parts_with<T: Real>(
        &self,
        points: &[SpatialPoint<T>],
        nodal: &DMatrix<T>,
        trim: &[T; TRIM_VARIABLES],
        psi: f64,
        pddot: Option<DVector<T>>,
    ) -> RootLoadParts<T> {
        let (e, xi) = self.mesh.locate(psi);
        let shape = self.mesh.shape(e, xi, 0.0);
        let (p, pdot) = self.modal_state(nodal, &shape);
        let pddot = pddot.unwrap_or_else(|| {
            self.acceleration_with(points, &p, &pdot, trim, psi, &mut |_, _| {})
                .0
        });
        let trim_t: [num_dual::Dual<T>; TRIM_VARIABLES] = trim.map(num_dual::Dual::from_re);
        let azimuth = num_dual::Dual::<T>::new(T::from(psi), T::one());
        let mut totals = [num_dual::Dual::<T>::from_re(T::zero()); LOAD_OUTPUTS];
        for point in points {
            let (map, fields, locals) =
                self.along_motion(point, &p, &pdot, &pddot, &trim_t, azimuth);
            // Only the momenta's rates are needed: the airloads are taken at their values.
            let out = self
                .point_outputs(point, &fields, &locals, num_dual::Dual::from_re, false)
                .0;
            for k in 0..LOAD_OUTPUTS {
                totals[k] += out[k] * point.weight;
            }
            if let Body::Section(_, Some(airfoil)) = &point.body {
                let local_values = locals.map(|l| l.re);
                let station = self.station(point, local_values[0], local_values[1]);
                let motion = element::section_motion(&map.f, &station);
                let air = [local_values[2], local_values[3], local_values[4]];
                let loads = aero::section_loads(airfoil, &motion, &air, self.precone);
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

    /// The harmonics of the root loads (rotating frame, 0 to 6/rev) and of the hub loads
    /// (fixed frame, N_b and 2N_b/rev), cosine and sine parts, from the root-load time
    /// history on the force-summation rule; for the points `points` in any number type.
    fn load_harmonics_with<T: Real>(
        &self,
        points: &[SpatialPoint<T>],
        nodal: &DMatrix<T>,
        trim: &[T; TRIM_VARIABLES],
        accelerations: Option<&[DVector<T>]>,
    ) -> LoadHarmonics<T> {
        let shapes = self.mesh.points_with(&self.loads_rule);
        let history: Vec<[T; 6]> = shapes
            .iter()
            .enumerate()
            .map(|(k, shape)| {
                let given = accelerations.map(|a| a[k].clone());
                self.root_load_parts_with(points, nodal, trim, shape.psi, given)
                    .total
            })
            .collect();
        self.harmonics_of(&shapes, &history)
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
        let parts: Vec<RootLoadParts<T>> = shapes
            .iter()
            .zip(accelerations)
            .map(|(shape, a)| {
                self.root_load_parts_with(points, nodal, trim, shape.psi, Some(a.clone()))
            })
            .collect();
        let aerodynamic: Vec<[T; 6]> = parts.iter().map(|p| p.aerodynamic).collect();
        let inertial: Vec<[T; 6]> = parts.iter().map(|p| p.inertial).collect();
        [
            self.harmonics_of(&shapes, &aerodynamic),
            self.harmonics_of(&shapes, &inertial),
        ]
    }

    /// The harmonics of a root-load time history on the force-summation points.
    fn harmonics_of<T: DualNum<Primitive = f64> + Copy>(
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

    /// The blade's equations of motion linearised about a periodic solution at azimuth ψ,
    /// controls and inflow held: ẏ = A(ψ) y for y = (δp, δṗ), with
    /// A = [[0, I], [−M⁻¹∂E/∂p, −M⁻¹∂E/∂ṗ]], M = ∂²L/∂ṗ² and E the equations of motion's
    /// residual at the solution's accelerations. The derivatives of E come from one dual
    /// evaluation per direction, without any Hessian of the Lagrangian.
    pub fn linearised(&self, nodal: &DMatrix<f64>, trim: &Trim, psi: f64) -> DMatrix<f64> {
        self.linearisation(nodal, trim, psi).a
    }

    /// [`Self::linearised`] with the accelerations and the factorised modal mass matrix
    /// that its design derivative needs.
    pub fn linearisation(&self, nodal: &DMatrix<f64>, trim: &Trim, psi: f64) -> Linearisation {
        let m = self.modes_kept();
        let (p, pdot) = self.state_at(nodal, psi);
        let t = trim.to_array();
        let (pddot, mass) =
            self.acceleration_with(&self.points, &p, &pdot, &t, psi, &mut |_, _| {});
        let mass = Factorised::new(&mass).expect("the modal mass matrix is finite");
        let lifted: Vec<SpatialPoint<Dual64>> = self
            .points
            .iter()
            .map(|q| map_point(q, Dual64::from))
            .collect();
        let trim_d = t.map(Dual64::from);
        let held = pddot.map(Dual64::from);
        let mut a = DMatrix::zeros(2 * m, 2 * m);
        for i in 0..m {
            a[(i, m + i)] = 1.0;
        }
        for k in 0..2 * m {
            let p_d = DVector::from_fn(m, |j, _| Dual64::new(p[j], if k == j { 1.0 } else { 0.0 }));
            let v_d = DVector::from_fn(m, |j, _| {
                Dual64::new(pdot[j], if k == m + j { 1.0 } else { 0.0 })
            });
            let e = self.motion_equation_with(&lifted, (&p_d, &v_d, &held), &trim_d, psi);
            let column = mass
                .solve(&e.map(|x| -x.eps))
                .expect("the modal mass matrix is positive definite");
            for i in 0..m {
                a[(m + i, k)] = column[i];
            }
        }
        Linearisation {
            psi,
            a,
            pddot,
            mass,
        }
    }

    /// The total derivative of A(ψ) along a design variable: through the model's data (the
    /// design tangent) and through the periodic solution and trim (`d_state`, nodal values
    /// node by node then the trim, as from the direct solve), exactly.
    ///
    /// A column k of A's lower block is a = −M⁻¹∂E/∂y_k. Since E is linear in p̈, the
    /// residual evaluated at y + ε₁e_k + ε₂δy and p̈ + ε₁a + ε₂δp̈ (hyper-dual numbers,
    /// ε₂ also carrying the design tangent) has a zero ε₁ part, and its ε₁ε₂ part is
    /// δ(∂E/∂y_k) + δM a, so δa = −M⁻¹ (ε₁ε₂ part): the change of M and of the
    /// accelerations (δp̈ = −M⁻¹δE, one dual evaluation) are in without any Hessian.
    pub fn linearised_derivative(
        &self,
        tangent: &DesignTangent,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        d_state: &DVector<f64>,
        at: &Linearisation,
    ) -> DMatrix<f64> {
        let m = self.modes_kept();
        let n_resp = self.mesh.nodes() * m;
        let psi = at.psi;
        let nodal = DMatrix::from_fn(nodal.nrows(), m, |i, j| {
            Dual64::new(nodal[(i, j)], d_state[i * m + j])
        });
        let (e, xi) = self.mesh.locate(psi);
        let (p, pdot) = self.modal_state(&nodal, &self.mesh.shape(e, xi, 0.0));
        let t = trim.to_array();
        let trim: [Dual64; TRIM_VARIABLES] =
            std::array::from_fn(|k| Dual64::new(t[k], d_state[n_resp + k]));
        let held = at.pddot.map(Dual64::from);
        let e = self.motion_equation_with(&tangent.points, (&p, &pdot, &held), &trim, psi);
        let d_pddot = at
            .mass
            .solve(&e.map(|x| -x.eps))
            .expect("the modal mass matrix is positive definite");
        // ε₁ along the state column, ε₂ along the design.
        let hyper = |d: Dual64, eps1: f64| HyperDual64::new(d.re, eps1, d.eps, 0.0);
        let points: Vec<SpatialPoint<HyperDual64>> = tangent
            .points
            .iter()
            .map(|q| map_point(q, |d| hyper(d, 0.0)))
            .collect();
        let trim = trim.map(|d| hyper(d, 0.0));
        let unit = |k: usize, j: usize| if k == j { 1.0 } else { 0.0 };
        let mut da = DMatrix::zeros(2 * m, 2 * m);
        for k in 0..2 * m {
            let p_h = DVector::from_fn(m, |j, _| hyper(p[j], unit(k, j)));
            let v_h = DVector::from_fn(m, |j, _| hyper(pdot[j], unit(k, m + j)));
            let a_h = DVector::from_fn(m, |j, _| {
                hyper(Dual64::new(at.pddot[j], d_pddot[j]), at.a[(m + j, k)])
            });
            let e = self.motion_equation_with(&points, (&p_h, &v_h, &a_h), &trim, psi);
            let column = at
                .mass
                .solve(&e.map(|x| -x.eps1eps2))
                .expect("the modal mass matrix is positive definite");
            for i in 0..m {
                da[(m + i, k)] = column[i];
            }
        }
        da
    }

    /// One blade's root loads in the rotating frame at azimuth ψ (forces then moments).
    pub fn root_loads(&self, nodal: &DMatrix<f64>, trim: &Trim, psi: f64) -> [f64; 6] {
        self.root_load_parts_with(&self.points, nodal, &trim.to_array(), psi, None)
            .total
    }

    /// The harmonics of the root and hub loads of a state.
    pub fn load_harmonics(&self, nodal: &DMatrix<f64>, trim: &Trim) -> LoadHarmonics<f64> {
        self.load_harmonics_with(&self.points, nodal, &trim.to_array(), None)
    }

    /// [`Self::load_harmonics`] with the accelerations of [`Self::accelerations`].
    pub fn load_harmonics_given(
        &self,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        accelerations: &[AccelerationAt],
    ) -> LoadHarmonics<f64> {
        let pddot: Vec<DVector<f64>> = accelerations.iter().map(|a| a.pddot.clone()).collect();
        self.load_harmonics_with(&self.points, nodal, &trim.to_array(), Some(&pddot))
    }

    /// The harmonics of the aerodynamic and the inertial parts of a state's root and hub
    /// loads, in that order, with the modal accelerations `pddot` at every force-summation
    /// point: with those of [`Self::accelerations`] they add up to
    /// [`Self::load_harmonics_given`] (to round-off: the same terms summed apart).
    pub fn load_harmonic_parts(
        &self,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        pddot: &[DVector<f64>],
    ) -> [LoadHarmonics<f64>; 2] {
        self.load_harmonic_parts_with(&self.points, nodal, &trim.to_array(), pddot)
    }

    /// The load harmonics (aerodynamic and inertial parts) of the blade held at rest at
    /// the modal coordinates `reference` over the whole revolution, at the trim `trim`.
    pub fn static_load_harmonic_parts(
        &self,
        trim: &Trim,
        reference: &DVector<f64>,
    ) -> [LoadHarmonics<f64>; 2] {
        let m = self.modes_kept();
        let nodal = DMatrix::from_fn(self.mesh.nodes(), m, |_, j| reference[j]);
        let at_rest = vec![DVector::zeros(m); self.mesh.points_with(&self.loads_rule).len()];
        self.load_harmonic_parts_with(&self.points, &nodal, &trim.to_array(), &at_rest)
    }

    /// Each kept mode's first-order part of a state's load harmonics (aerodynamic and
    /// inertial parts, in that order), about the blade at rest at the modal coordinates
    /// `reference` with the trim held: the force summation linearised there and applied
    /// to that mode's coordinate history alone (p_j − reference_j, ṗ_j, and p̈_j from
    /// `pddot`, the solution's modal accelerations at every force-summation point). The
    /// linearisation is the force summation itself
    /// evaluated in dual numbers, as [`Self::load_harmonics_derivative`] does along a
    /// design variable, so it holds every term the loads hold.
    pub fn modal_load_harmonic_parts(
        &self,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        pddot: &[DVector<f64>],
        reference: &DVector<f64>,
    ) -> Vec<[LoadHarmonics<f64>; 2]> {
        let m = self.modes_kept();
        let points: Vec<SpatialPoint<Dual64>> = self
            .points
            .iter()
            .map(|p| map_point(p, Dual64::from))
            .collect();
        let t = trim.to_array().map(Dual64::from);
        (0..m)
            .map(|mode| {
                let along = |k: usize, value: f64| if k == mode { value } else { 0.0 };
                let nodal = DMatrix::from_fn(nodal.nrows(), m, |i, k| {
                    Dual64::new(reference[k], along(k, nodal[(i, k)] - reference[k]))
                });
                let pddot: Vec<DVector<Dual64>> = pddot
                    .iter()
                    .map(|a| DVector::from_fn(m, |k, _| Dual64::new(0.0, along(k, a[k]))))
                    .collect();
                self.load_harmonic_parts_with(&points, &nodal, &t, &pddot)
                    .map(|h| h.map(|x| x.eps))
            })
            .collect()
    }

    /// The accelerations and modal mass matrices at every force-summation point of a
    /// state, computed once and shared by the derivatives along every design variable.
    pub fn accelerations(&self, nodal: &DMatrix<f64>, trim: &Trim) -> Vec<AccelerationAt> {
        let t = trim.to_array();
        self.mesh
            .points_with(&self.loads_rule)
            .iter()
            .map(|shape| {
                let (p, pdot) = self.modal_state(nodal, shape);
                let mut points = Vec::with_capacity(self.points.len());
                let mut keep = |g: &[f64; FIELDS], d: &element::DensityDerivatives<f64>| {
                    points.push(PointForces {
                        force: *g,
                        kinetic_hessian: d.hessian.fixed_rows::<FIELDS>(0).into_owned(),
                    })
                };
                let (pddot, mass) =
                    self.acceleration_with(&self.points, &p, &pdot, &t, shape.psi, &mut keep);
                AccelerationAt {
                    pddot,
                    mass: Factorised::new(&mass).expect("the modal mass matrix is finite"),
                    points,
                }
            })
            .collect()
    }

    /// The total derivative of the load harmonics along a design variable, given the
    /// derivative of the converged state (nodal values node by node, then the trim) and
    /// the state's accelerations: one evaluation in dual numbers that carries the design
    /// tangent and the state's derivative together, with the accelerations' derivative
    /// from the equations of motion δp̈ = −(∂²L/∂ṗ²)⁻¹δE (first derivatives only).
    ///
    /// A pass through the whole model for every variable: the reference that
    /// [`Self::load_harmonics_kept`], which the sensitivities use, is tested against.
    pub fn load_harmonics_derivative(
        &self,
        tangent: &DesignTangent,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        d_state: &DVector<f64>,
        accelerations: &[AccelerationAt],
    ) -> LoadHarmonics<f64> {
        let m = self.modes_kept();
        let n_resp = self.mesh.nodes() * m;
        let nodal = DMatrix::from_fn(nodal.nrows(), m, |i, j| {
            Dual64::new(nodal[(i, j)], d_state[i * m + j])
        });
        let t = trim.to_array();
        let trim: [Dual64; TRIM_VARIABLES] =
            std::array::from_fn(|k| Dual64::new(t[k], d_state[n_resp + k]));
        let shapes = self.mesh.points_with(&self.loads_rule);
        let pddot: Vec<DVector<Dual64>> = shapes
            .iter()
            .zip(accelerations)
            .map(|(shape, AccelerationAt { pddot, mass, .. })| {
                let (p, pdot) = self.modal_state(&nodal, shape);
                let held = pddot.map(Dual64::from);
                let e = self.motion_equation_with(
                    &tangent.points,
                    (&p, &pdot, &held),
                    &trim,
                    shape.psi,
                );
                let change = mass
                    .solve(&e.map(|x| -x.eps))
                    .expect("the modal mass matrix is positive definite");
                DVector::from_fn(m, |j, _| Dual64::new(pddot[j], change[j]))
            })
            .collect();
        self.load_harmonics_with(&tangent.points, &nodal, &trim, Some(&pddot))
            .map(|x| x.eps)
    }

    fn station<S: crate::lanes::Kinematic, T: Real>(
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
    fn densities<T: Real>(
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
                    airfoil: *airfoil,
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
    fn inertia<T: Real>(&self, point: &SpatialPoint<T>) -> Option<KineticParts<MassMoments<T>>> {
        match &point.body {
            Body::Section(section, _) => {
                let rotary = self.elements[point.element].bending_rotary_inertia;
                Some(section.inertia(rotary))
            }
            Body::Point(moments) => Some(KineticParts::whole(*moments)),
            Body::Hinge(_) => None,
        }
    }

    /// Airloads as generalised forces on (u, v, w, φ) at a point, in any number type.
    fn generalised_airloads<S: DualNum<Primitive = f64> + Copy, T: Real>(
        &self,
        point: &SpatialPoint<T>,
        airfoil: &AeroSection,
        fields: &[S; FIELDS],
        locals: &[S; LOCALS],
    ) -> [S; 4] {
        let station = self.station(point, locals[0], locals[1]);
        let motion = element::section_motion(fields, &station);
        let air = [locals[2], locals[3], locals[4]];
        aero::section_loads(airfoil, &motion, &air, self.precone).generalised
    }

    /// The weak-form terms at one time point: modal residual parts and their exact
    /// derivatives.
    fn time_point_terms(
        &self,
        shape: &TimeShape,
        p: &DVector<f64>,
        pdot: &DVector<f64>,
        trim: &Trim,
    ) -> TimePointTerms {
        let m = self.modes_kept();
        let mut t = TimePointTerms {
            r_d: DVector::zeros(m),
            r_r: DVector::zeros(m),
            j_dd: DMatrix::zeros(m, m),
            j_dr: DMatrix::zeros(m, m),
            j_rd: DMatrix::zeros(m, m),
            j_rr: DMatrix::zeros(m, m),
            j_dt: DMatrix::zeros(m, TRIM_VARIABLES),
            j_rt: DMatrix::zeros(m, TRIM_VARIABLES),
            points: Vec::with_capacity(self.points.len()),
        };
        for point in &self.points {
            let map = self.field_map(point, p, pdot);
            let f = map.f;
            let (locals, locals_trim) = self.locals(trim, point.x, shape.psi);
            let station = self.station(point, locals[0], locals[1]);
            let mut d = element::DensityDerivatives::zeros();
            let (kinetic, strain) = self.densities(point);
            element::add_hessian(&mut d, &f, &station, &kinetic, 1.0);
            if let Some(strain) = &strain {
                strain.add_hessian(&mut d, &f, &station, -1.0);
            }
            // Airloads on the fields u, v, w, φ, with their Jacobian in the fields and
            // the locals.
            let mut q_value = [0.0; FIELDS];
            let mut q_jac = SMatrix::<f64, FIELDS, LOAD_VARS>::zeros();
            if let Body::Section(_, Some(airfoil)) = &point.body {
                let v = seeded_vars(&f, &locals);
                let fields: [DualSVec64<LOAD_VARS>; FIELDS] = std::array::from_fn(|i| v[i]);
                let loc: [DualSVec64<LOAD_VARS>; LOCALS] = std::array::from_fn(|i| v[FIELDS + i]);
                let g = self.generalised_airloads(point, airfoil, &fields, &loc);
                for (k, &slot) in AIRLOAD_SLOTS.iter().enumerate() {
                    q_value[slot] = g[k].re;
                    for (j, d) in derivatives(&g[k]).into_iter().enumerate() {
                        q_jac[(slot, j)] = d;
                    }
                }
            }
            let w = point.weight;
            let g: [f64; FIELDS] = std::array::from_fn(|i| d.gradient[i] + q_value[i]);
            let gv = DVector::from_column_slice(&g);
            t.r_d += map.dp.transpose() * &gv * w;
            t.r_r += map.dv.transpose() * &gv * w;
            let a = DMatrix::from_fn(FIELDS, FIELDS, |i, j| d.hessian[(i, j)] + q_jac[(i, j)]);
            t.points.push(WeakFormPoint {
                force: g,
                jacobian: SMatrix::from_fn(|i, j| a[(i, j)]),
            });
            let (curve_pp, curve_pv) = self.field_curvature(point, &g);
            let a_dp = &a * &map.dp;
            let a_dv = &a * &map.dv;
            t.j_dd += (map.dp.transpose() * &a_dp + curve_pp) * w;
            t.j_dr += (map.dp.transpose() * &a_dv + &curve_pv) * w;
            t.j_rd += (map.dv.transpose() * &a_dp + curve_pv.transpose()) * w;
            t.j_rr += map.dv.transpose() * &a_dv * w;
            // Locals: the structure sees the pitch and pitch rate, the airloads all five.
            let a_l = DMatrix::from_fn(FIELDS, LOCALS, |i, j| {
                let structural = match j {
                    0 => d.hessian[(i, PITCH)],
                    1 => d.hessian[(i, PITCH_RATE)],
                    _ => 0.0,
                };
                structural + q_jac[(i, FIELDS + j)]
            });
            let lt = DMatrix::from_fn(LOCALS, TRIM_VARIABLES, |i, j| locals_trim[(i, j)]);
            t.j_dt += map.dp.transpose() * &a_l * &lt * w;
            t.j_rt += map.dv.transpose() * a_l * lt * w;
        }
        t
    }

    /// The weak-form residual parts alone at one time point (gradients by first-order
    /// dual numbers, airloads as plain values), for the points `points` in any number
    /// type.
    fn time_point_residual<T: Real>(
        &self,
        points: &[SpatialPoint<T>],
        shape: &TimeShape,
        p: &DVector<T>,
        pdot: &DVector<T>,
        trim: &[T; TRIM_VARIABLES],
    ) -> (DVector<T>, DVector<T>) {
        let m = p.len();
        let (mut r_d, mut r_r) = (DVector::zeros(m), DVector::zeros(m));
        for point in points {
            let map = self.field_map(point, p, pdot);
            let f = map.f;
            let locals = self.locals_at(trim, point.x, shape.psi);
            let station = self.station(point, locals[0], locals[1]);
            let mut g = nalgebra::SVector::<T, { element::VARS }>::zeros();
            let (kinetic, strain) = self.densities(point);
            element::add_gradient(&mut g, &f, &station, &kinetic, 1.0);
            if let Some(strain) = &strain {
                strain.add_gradient(&mut g, &f, &station, -1.0);
            }
            if let Body::Section(_, Some(airfoil)) = &point.body {
                let q = self.generalised_airloads(point, airfoil, &f, &locals);
                for (k, &slot) in AIRLOAD_SLOTS.iter().enumerate() {
                    g[slot] += q[k];
                }
            }
            let w = T::from(point.weight);
            let gv = DVector::from_fn(FIELDS, |i, _| g[i]);
            r_d += map.dp.transpose() * &gv * w;
            r_r += map.dv.transpose() * gv * w;
        }
        (r_d, r_r)
    }

    /// Force-summation quantities at a spatial point, in any number type: airload and
    /// its moment about the hub (left at zero without `airloads`), momentum and angular
    /// momentum of the blade and of the apparent mass.
    fn point_outputs<S: DualNum<Primitive = f64> + Copy, T: Real>(
        &self,
        point: &SpatialPoint<T>,
        fields: &[S; FIELDS],
        locals: &[S; LOCALS],
        lift: fn(T) -> S,
        airloads: bool,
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
                let loads = aero::section_loads(a, &motion, &air, self.precone);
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

    /// Force-summation quantities of the whole blade at a time point, with derivatives.
    pub fn blade_loads_at(
        &self,
        shape: &TimeShape,
        nodal: &DMatrix<f64>,
        trim: &Trim,
    ) -> BladeLoadsAt {
        let m = self.modes_kept();
        let (p, pdot) = self.modal_state(nodal, shape);
        let mut values = [0.0; LOAD_OUTPUTS];
        let mut d_p = DMatrix::zeros(LOAD_OUTPUTS, m);
        let mut d_pdot = DMatrix::zeros(LOAD_OUTPUTS, m);
        let mut d_trim = DMatrix::zeros(LOAD_OUTPUTS, TRIM_VARIABLES);
        let mut points = Vec::with_capacity(self.points.len());
        for point in &self.points {
            let map = self.field_map(point, &p, &pdot);
            let f = map.f;
            let (locals, locals_trim) = self.locals(trim, point.x, shape.psi);
            let v = seeded_vars(&f, &locals);
            let fields: [DualSVec64<LOAD_VARS>; FIELDS] = std::array::from_fn(|i| v[i]);
            let loc: [DualSVec64<LOAD_VARS>; LOCALS] = std::array::from_fn(|i| v[FIELDS + i]);
            let (out, generalised) =
                self.point_outputs(point, &fields, &loc, DualSVec64::from, true);
            let mut kept = PointLoads {
                jacobian: SMatrix::zeros(),
                airloads: SMatrix::zeros(),
            };
            let rows = out.iter().chain(&generalised).enumerate();
            for (k, o) in rows {
                for (j, d) in derivatives(o).into_iter().enumerate() {
                    if k < LOAD_OUTPUTS {
                        kept.jacobian[(k, j)] = d;
                    } else {
                        kept.airloads[(k - LOAD_OUTPUTS, j)] = d;
                    }
                }
            }
            points.push(kept);
            let w = point.weight;
            for (k, o) in out.iter().enumerate() {
                values[k] += w * o.re;
                let Some(eps) = o.eps.0.as_ref() else {
                    continue;
                };
                for j in 0..m {
                    let mut sd = 0.0;
                    let mut sr = 0.0;
                    for r in 0..FIELDS {
                        sd += eps[r] * map.dp[(r, j)];
                        sr += eps[r] * map.dv[(r, j)];
                    }
                    d_p[(k, j)] += w * sd;
                    d_pdot[(k, j)] += w * sr;
                }
                for j in 0..TRIM_VARIABLES {
                    let mut s = 0.0;
                    for l in 0..LOCALS {
                        s += eps[FIELDS + l] * locals_trim[(l, j)];
                    }
                    d_trim[(k, j)] += w * s;
                }
            }
        }
        BladeLoadsAt {
            psi: shape.psi,
            weight: shape.weight,
            values,
            d_p,
            d_pdot,
            d_trim,
            shape: shape.clone(),
            points,
        }
    }

    /// Force-summation quantities of the whole blade at a time point, values only, for
    /// the points `points` in any number type.
    fn blade_load_values<T: Real>(
        &self,
        points: &[SpatialPoint<T>],
        shape: &TimeShape,
        nodal: &DMatrix<T>,
        trim: &[T; TRIM_VARIABLES],
    ) -> [T; LOAD_OUTPUTS] {
        let (p, pdot) = self.modal_state(nodal, shape);
        let mut values = [T::zero(); LOAD_OUTPUTS];
        for point in points {
            let f = self.field_map(point, &p, &pdot).f;
            let locals = self.locals_at(trim, point.x, shape.psi);
            let out = self.point_outputs(point, &f, &locals, |x| x, true).0;
            for k in 0..LOAD_OUTPUTS {
                values[k] += out[k] * point.weight;
            }
        }
        values
    }

    /// Blade loads at every force-summation point of the revolution.
    pub fn blade_loads(&self, nodal: &DMatrix<f64>, trim: &Trim) -> Vec<BladeLoadsAt> {
        self.mesh
            .points_with(&self.loads_rule)
            .iter()
            .map(|shape| self.blade_loads_at(shape, nodal, trim))
            .collect()
    }

    /// The model's data with the exact derivative with respect to each design variable in
    /// dual parts: the modes (shapes by the full-basis expansion), the stretched
    /// equilibrium and the element's section.
    pub fn design_tangents(
        &self,
        variables: &[DesignVariable],
    ) -> Result<Vec<DesignTangent>, ModesError> {
        let plain = modes::PlainElements::new(&self.modal_structure, 1.0, &self.modes.matrices);
        // The plain model's points with every non-structural mass, zero or not, so that
        // a tangent that adds one finds its values here too.
        let points = build_points(
            &self.problem,
            &self.elements,
            &self.geometry(),
            &self.basis,
            &self.modes.matrices.equilibrium,
            |_| true,
        );
        let projections = self.projections(&points);
        variables
            .iter()
            .map(|v| self.design_tangent(&plain, &points, &projections, v))
            .collect()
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

    fn design_tangent(
        &self,
        plain: &modes::PlainElements,
        points: &[SpatialPoint<f64>],
        projections: &Projections,
        variable: &DesignVariable,
    ) -> Result<DesignTangent, ModesError> {
        let property = Property::from(variable.kind);
        let d = plain.derivatives(variable.element, property);
        let shapes = modes::mode_derivatives(&self.modes, &d)?;
        let d_basis = DMatrix::from_fn(self.basis.nrows(), self.basis.ncols(), |i, j| {
            shapes[j].shape[i]
        });
        let seeded = self.geometry().seeded(variable.element, property);
        Ok(DesignTangent {
            points: self.tangent_points(
                points,
                projections,
                &seeded.elements,
                &d_basis,
                &d.equilibrium,
            ),
            basis: self.basis.zip_map(&d_basis, Dual64::new),
            equilibrium: self
                .modes
                .matrices
                .equilibrium
                .zip_map(&d.equilibrium, Dual64::new),
            frequencies: shapes.iter().map(|s| s.frequency).collect(),
        })
    }

    /// The [`Projections`] of the plain points `plain`.
    fn projections(&self, plain: &[SpatialPoint<f64>]) -> Projections {
        let rule = gauss_legendre(3);
        let locals: Vec<_> = (0..self.elements.len())
            .map(|e| element_rows(&self.modal_structure.dof_map(e), &self.basis))
            .collect();
        // Q Φ with Q = Σ w SᵀS over element e up to ξ = upto, S the slope rows of the
        // shape matrix at the Gauss points of [`build_points`]' slope Gram matrix ΦᵀQΦ.
        let slope_moments = |e: usize, upto: f64| {
            let length = self.elements[e].length;
            let mut total = DMatrix::zeros(element::ELEMENT_DOFS, self.basis.ncols());
            for &(xi, w) in &rule {
                let b = element::shape_matrix(xi * upto, length);
                let slopes =
                    DMatrix::from_fn(2, element::ELEMENT_DOFS, |r, c| b[(SLOPE_ROWS[r], c)]);
                total += slopes.transpose() * (&slopes * &locals[e]) * (w * upto * length);
            }
            total
        };
        Projections {
            shapes: plain
                .iter()
                .map(|p| element::shape_matrix(p.xi, self.elements[p.element].length))
                .collect(),
            slope_moments: plain
                .iter()
                .map(|p| match p.body {
                    Body::Hinge(_) => DMatrix::zeros(0, 0),
                    _ => slope_moments(p.element, p.xi),
                })
                .collect(),
            element_slope_moments: (0..self.elements.len())
                .map(|e| slope_moments(e, 1.0))
                .collect(),
        }
    }

    /// The spatial points of a design tangent, what [`build_points`] gives in dual
    /// numbers for the `seeded` elements, basis Φ + ε dΦ and equilibrium q₀ + ε dq₀: the
    /// values from the plain model's points `plain` (each non-structural mass included),
    /// the derivative parts by the same projections of dΦ and dq₀ in plain numbers (the
    /// foreshortening's, d(ΦᵀQΦ) = (QΦ)ᵀdΦ + dΦᵀ(QΦ), from the slope moments QΦ of
    /// `projections`).
    fn tangent_points(
        &self,
        plain: &[SpatialPoint<f64>],
        projections: &Projections,
        seeded: &[ElementModel<Dual64>],
        d_basis: &DMatrix<f64>,
        d_equilibrium: &DVector<f64>,
    ) -> Vec<SpatialPoint<Dual64>> {
        let m = self.basis.ncols();
        let d_q0 = DMatrix::from_column_slice(d_equilibrium.len(), 1, d_equilibrium.as_slice());
        let locals: Vec<_> = (0..self.elements.len())
            .map(|e| {
                let map = self.modal_structure.dof_map(e);
                (element_rows(&map, d_basis), element_rows(&map, &d_q0))
            })
            .collect();
        let d_gram = |slope_moments: &DMatrix<f64>, e: usize| {
            let cross = slope_moments.tr_mul(&locals[e].0);
            &cross + cross.transpose()
        };
        let mut d_inboard = vec![DMatrix::zeros(m, m)];
        for (e, moments) in projections.element_slope_moments.iter().enumerate() {
            let next = &d_inboard[e] + d_gram(moments, e);
            d_inboard.push(next);
        }
        let dual = |value: &DMatrix<f64>, eps: &DMatrix<f64>| value.zip_map(eps, Dual64::new);
        plain
            .iter()
            .zip(projections.shapes.iter().zip(&projections.slope_moments))
            .filter_map(|(point, (b, slope_moments))| {
                let e = point.element;
                let (d_local, d_local_q0) = &locals[e];
                let pm = seeded[e].point_mass;
                let stretched = |body| {
                    (
                        body,
                        shape_times(b, &DISPLACEMENT_ROWS, d_local_q0),
                        &d_inboard[e] + d_gram(slope_moments, e),
                    )
                };
                let (body, d_base, d_foreshortening) = match point.body {
                    Body::Section(_, airfoil) => {
                        stretched(Body::Section(seeded[e].section, airfoil))
                    }
                    Body::Point(_) if pm.mass.re > 0.0 || pm.mass.eps != 0.0 => {
                        stretched(Body::Point(MassMoments::point(pm.mass, pm.offset)))
                    }
                    Body::Point(_) => return None,
                    // At the root, unstretched, and with nothing inboard to foreshorten.
                    Body::Hinge(spring) => (
                        Body::Hinge(spring),
                        DMatrix::zeros(10, 1),
                        DMatrix::zeros(m, m),
                    ),
                };
                Some(SpatialPoint {
                    weight: point.weight,
                    element: e,
                    xi: point.xi,
                    x: point.x,
                    displacement: dual(
                        &point.displacement,
                        &shape_times(b, &DISPLACEMENT_ROWS, d_local),
                    ),
                    rate: dual(&point.rate, &shape_times(b, &field::WITH_RATE, d_local)),
                    base: std::array::from_fn(|r| Dual64::new(point.base[r], d_base[r])),
                    foreshortening: dual(&point.foreshortening, &d_foreshortening),
                    body,
                })
            })
            .collect()
    }

    /// Partial derivative of the coupled residual with respect to a design variable at
    /// fixed state, from the model data's dual parts: the reference that
    /// [`Self::residual_partials_kept`], which the sensitivities use, is tested against.
    pub fn residual_partial(
        &self,
        tangent: &DesignTangent,
        nodal: &DMatrix<f64>,
        trim: &Trim,
    ) -> DVector<f64> {
        let nodal = nodal.map(Dual64::from);
        let t = trim.to_array().map(Dual64::from);
        self.residual_with(&tangent.points, &nodal, &t)
            .map(|x| x.eps)
    }

    /// Mean fixed-frame hub loads on the force-summation rule (the mean that
    /// [`crate::hub_loads::hub_loads`] reports) at fixed state; with a design tangent,
    /// their partial derivative with respect to that design variable instead.
    pub fn mean_hub_loads_with(
        &self,
        tangent: Option<&DesignTangent>,
        nodal: &DMatrix<f64>,
        trim: &Trim,
    ) -> [f64; 6] {
        let shapes = self.mesh.points_with(&self.loads_rule);
        let mean_of = |values: &dyn Fn(&TimeShape) -> [f64; LOAD_OUTPUTS]| {
            let mut mean = [0.0; 6];
            for shape in &shapes {
                let v = values(shape);
                let w =
                    crate::hub_loads::mean_weights(shape.psi, self.flight.blades) * shape.weight;
                for i in 0..6 {
                    for (k, x) in v.iter().enumerate() {
                        mean[i] += x * w[(i, k)];
                    }
                }
            }
            mean
        };
        match tangent {
            None => mean_of(&|shape| {
                self.blade_load_values(&self.points, shape, nodal, &trim.to_array())
            }),
            Some(tangent) => {
                let nodal = nodal.map(Dual64::from);
                let t = trim.to_array().map(Dual64::from);
                mean_of(&|shape| {
                    self.blade_load_values(&tangent.points, shape, &nodal, &t)
                        .map(|x| x.eps)
                })
            }
        }
    }

    /// Residual of the coupled system at (nodal, trim).
    pub fn residual(&self, nodal: &DMatrix<f64>, trim: &Trim) -> DVector<f64> {
        self.residual_with(&self.points, nodal, &trim.to_array())
    }

    /// Residual of the coupled system for the points `points` in any number type: with
    /// dual numbers whose derivative parts are a design derivative of the model, its
    /// derivative part is the residual's partial derivative at fixed state.
    fn residual_with<T: Real>(
        &self,
        points: &[SpatialPoint<T>],
        nodal: &DMatrix<T>,
        trim: &[T; TRIM_VARIABLES],
    ) -> DVector<T> {
        let m = nodal.ncols();
        let n_resp = self.mesh.nodes() * m;
        let mut r = DVector::zeros(n_resp + TRIM_VARIABLES);
        let shapes = self.mesh.quadrature_points();
        for shape in &shapes {
            let (p, pdot) = self.modal_state(nodal, shape);
            let (r_d, r_r) = self.time_point_residual(points, shape, &p, &pdot, trim);
            for (a, &node) in shape.nodes.iter().enumerate() {
                for i in 0..m {
                    r[node * m + i] +=
                        (r_d[i] * shape.value[a] + r_r[i] * shape.rate[a]) * shape.weight;
                }
            }
        }
        let mut mean = [T::zero(); 6];
        for shape in &shapes {
            let values = self.blade_load_values(points, shape, nodal, trim);
            let w = crate::hub_loads::mean_weights(shape.psi, self.flight.blades) * shape.weight;
            for i in 0..6 {
                for (k, v) in values.iter().enumerate() {
                    mean[i] += *v * w[(i, k)];
                }
            }
        }
        let x: [T; 12] = std::array::from_fn(|i| if i < 6 { mean[i] } else { trim[i - 6] });
        let trim_residual = trim_equations_of(&self.flight, &x);
        for i in 0..TRIM_VARIABLES {
            r[n_resp + i] = trim_residual[i];
        }
        r
    }

    /// Residual and Jacobian of the coupled system at (nodal, trim).
    pub fn residual_and_jacobian(
        &self,
        nodal: &DMatrix<f64>,
        trim: &Trim,
    ) -> (DVector<f64>, DMatrix<f64>) {
        let (r, jac, _) = self.linearised_system(nodal, trim);
        (r, jac)
    }

    /// [`Self::residual_and_jacobian`] with the weak form's linearisation at every point.
    fn linearised_system(
        &self,
        nodal: &DMatrix<f64>,
        trim: &Trim,
    ) -> (DVector<f64>, DMatrix<f64>, WeakForm) {
        let m = self.modes_kept();
        let n_resp = self.mesh.nodes() * m;
        let n = n_resp + TRIM_VARIABLES;
        let mut r = DVector::zeros(n);
        let mut jac = DMatrix::zeros(n, n);
        let mut weak_form = Vec::new();
        for shape in self.mesh.quadrature_points() {
            let (p, pdot) = self.modal_state(nodal, &shape);
            let mut t = self.time_point_terms(&shape, &p, &pdot, trim);
            weak_form.push(std::mem::take(&mut t.points));
            let w = shape.weight;
            for (a, &node_a) in shape.nodes.iter().enumerate() {
                let (na, ra) = (shape.value[a], shape.rate[a]);
                let row = node_a * m;
                for i in 0..m {
                    r[row + i] += w * (na * t.r_d[i] + ra * t.r_r[i]);
                    for j in 0..TRIM_VARIABLES {
                        jac[(row + i, n_resp + j)] +=
                            w * (na * t.j_dt[(i, j)] + ra * t.j_rt[(i, j)]);
                    }
                }
                for (b, &node_b) in shape.nodes.iter().enumerate() {
                    let (nb, rb) = (shape.value[b], shape.rate[b]);
                    let col = node_b * m;
                    for i in 0..m {
                        for j in 0..m {
                            jac[(row + i, col + j)] += w
                                * (na * nb * t.j_dd[(i, j)]
                                    + na * rb * t.j_dr[(i, j)]
                                    + ra * nb * t.j_rd[(i, j)]
                                    + ra * rb * t.j_rr[(i, j)]);
                        }
                    }
                }
            }
        }
        // Trim rows from the mean hub loads, on the weak form's time points: the mean
        // integrand is smooth and of low harmonic content.
        let loads: Vec<BladeLoadsAt> = self
            .mesh
            .quadrature_points()
            .iter()
            .map(|shape| self.blade_loads_at(shape, nodal, trim))
            .collect();
        let (mean, d_mean) = crate::hub_loads::mean_hub_loads(self, &loads);
        let (trim_residual, d_residual) = trim_equations(&self.flight, &mean, trim);
        for i in 0..TRIM_VARIABLES {
            r[n_resp + i] = trim_residual[i];
            for j in 0..n_resp {
                let mut s = 0.0;
                for k in 0..6 {
                    s += d_residual[(i, k)] * d_mean[(k, j)];
                }
                jac[(n_resp + i, j)] = s;
            }
            for j in 0..TRIM_VARIABLES {
                let mut s = d_residual[(i, 6 + j)];
                for k in 0..6 {
                    s += d_residual[(i, k)] * d_mean[(k, n_resp + j)];
                }
                jac[(n_resp + i, n_resp + j)] = s;
            }
        }
        let weak_form = WeakForm {
            points: weak_form,
            loads,
        };
        (r, jac, weak_form)
    }

    /// Adds a step (nodal values node by node, then the trim) to a state.
    fn stepped(
        &self,
        nodal: &DMatrix<f64>,
        trim: &Trim,
        step: &DVector<f64>,
        length: f64,
    ) -> (DMatrix<f64>, Trim) {
        let m = self.modes_kept();
        let n_resp = self.mesh.nodes() * m;
        let mut next = nodal.clone();
        for node in 0..self.mesh.nodes() {
            for j in 0..m {
                next[(node, j)] += length * step[node * m + j];
            }
        }
        let mut t = trim.to_array();
        for (j, tj) in t.iter_mut().enumerate() {
            *tj += length * step[n_resp + j];
        }
        (next, Trim::from_array(&t))
    }

    /// Solves the coupled trim and periodic response by Newton's method from the
    /// rigid-blade trim and zero elastic response, backtracking on the residual norm
    /// (residuals alone are cheap to evaluate).
    ///
    /// Two refinements were tried and measured over μ = 0…0.4 and C_W/σ = 0.05…0.10 and
    /// left out: a first phase with the controls held, and the natural monotonicity test
    /// of affine-invariant Newton methods (or a residual scaled by each mode's ω²). Both
    /// take fewer iterations at most points but fail to converge at some; the plain test
    /// converged everywhere on that grid.
    pub fn solve(&self, settings: &NewtonSettings) -> Result<Solution, ResponseError> {
        self.solve_from(settings, None)
    }

    /// [`Self::solve`] from `start`, a converged solution of a nearby design or flight
    /// (an optimiser's warm start), instead of the rigid-blade trim; from the rigid
    /// blade where `start` is `None` or does not fit this model (another number of
    /// time nodes or kept modes). The modal coordinates carry over as they are: a
    /// nearby design's modes are nearly the same shapes, and Newton corrects the rest.
    pub fn solve_from(
        &self,
        settings: &NewtonSettings,
        start: Option<&WarmStart>,
    ) -> Result<Solution, ResponseError> {
        let n_resp = self.mesh.nodes() * self.modes_kept();
        let fits = |w: &&WarmStart| {
            w.nodal.nrows() == self.mesh.nodes() && w.nodal.ncols() == self.modes_kept()
        };
        let (mut nodal, mut trim) = match start.filter(fits) {
            Some(w) => (w.nodal.clone(), w.trim),
            None => (
                DMatrix::zeros(self.mesh.nodes(), self.modes_kept()),
                flight::rigid_trim(&self.flight),
            ),
        };
        let mut history = Vec::new();
        let (mut r, mut jac, mut weak_form) = self.linearised_system(&nodal, &trim);
        for iteration in 0..=settings.max_iterations {
            let response = r.rows(0, n_resp).amax();
            let trim_residual = r.rows(n_resp, TRIM_VARIABLES).amax();
            history.push(NewtonStep {
                iteration,
                response_residual: response,
                trim_residual,
                step: 0.0,
                step_length: 0.0,
            });
            if !(response.is_finite() && trim_residual.is_finite()) {
                break;
            }
            if response < settings.tolerance && trim_residual < settings.tolerance {
                return Ok(Solution {
                    trim,
                    nodal,
                    history,
                    jacobian: jac,
                    weak_form,
                });
            }
            if iteration == settings.max_iterations {
                break;
            }
            let step = Factorised::new(&jac).and_then(|lu| lu.solve(&(-&r)));
            let Some(step) = step else {
                return Err(ResponseError::Singular { iteration, history });
            };
            let merit = r.norm();
            let mut length: f64 = 1.0;
            loop {
                let (trial_nodal, trial_trim) = self.stepped(&nodal, &trim, &step, length);
                let norm = self.residual(&trial_nodal, &trial_trim).norm();
                if norm <= (1.0 - 1e-4 * length) * merit || length < 1.0 / 64.0 {
                    break;
                }
                length *= 0.5;
            }
            let last = history.last_mut().expect("pushed above");
            last.step = length * step.amax();
            last.step_length = length;
            (nodal, trim) = self.stepped(&nodal, &trim, &step, length);
            (r, jac, weak_form) = self.linearised_system(&nodal, &trim);
        }
        Err(ResponseError::NotConverged { history })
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

/// Each value a vector dual number seeded in its own direction: a Jacobian in `N`
/// variables by one evaluation.
fn seeded<const N: usize>(values: [f64; N]) -> [DualSVec64<N>; N] {
    std::array::from_fn(|i| {
        DualVec::new(
            values[i],
            num_dual::Derivative::derivative_generic(nalgebra::Const::<N>, nalgebra::U1, i),
        )
    })
}

/// The derivative part of a vector dual number (zeros where it carries none).
fn derivatives<const N: usize>(x: &DualSVec64<N>) -> [f64; N] {
    x.eps
        .0
        .as_ref()
        .map_or([0.0; N], |e| std::array::from_fn(|j| e[j]))
}

/// The Jacobian of outputs evaluated on [`seeded`] variables: row i is output i's
/// [`derivatives`].
fn jacobian<const R: usize, const N: usize>(out: &[DualSVec64<N>; R]) -> SMatrix<f64, R, N> {
    let rows = out.each_ref().map(derivatives);
    SMatrix::from_fn(|i, j| rows[i][j])
}

/// Fields and locals as dual numbers, each seeded in its own direction.
fn seeded_vars(f: &[f64; FIELDS], locals: &[f64; LOCALS]) -> [DualSVec64<LOAD_VARS>; LOAD_VARS] {
    seeded(std::array::from_fn(|i| {
        if i < FIELDS { f[i] } else { locals[i - FIELDS] }
    }))
}

/// Pitch change, pitch rate and air velocity (rotating hub frame) at (x, ψ) from the trim.
pub fn locals_of<
    S: DualNum<Primitive = f64> + Copy,
    P: Into<S> + Copy + DualNum<Primitive = f64>,
>(
    trim: &[S; TRIM_VARIABLES],
    x: f64,
    psi: P,
    mu: f64,
    model: InflowModel,
) -> [S; LOCALS] {
    let (s, c): (S, S) = (psi.sin().into(), psi.cos().into());
    let pitch = trim[0] + trim[1] * c + trim[2] * s;
    let pitch_rate = -trim[1] * s + trim[2] * c;
    let air = flight::wind_to_shaft(trim[3], trim[4], [S::from(mu), S::zero(), S::zero()]);
    let lambda0 = trim[5];
    // In hover the in-plane speed is identically zero; its square root would have no
    // derivative there.
    let mu_in = if mu == 0.0 {
        S::zero()
    } else {
        (air[0] * air[0] + air[1] * air[1]).sqrt()
    };
    let lambda = lambda0 - air[2];
    let (kx, ky) = aero::inflow_gradients(model, mu_in, lambda);
    let induced = lambda0 * (S::one() + kx * (c * x) + ky * (s * x));
    [
        pitch,
        pitch_rate,
        air[0] * c + air[1] * s,
        -air[0] * s + air[1] * c,
        air[2] - induced,
    ]
}

/// The trim equations at the mean hub loads (force then moment, shaft axes) and their
/// derivatives with respect to (mean loads, trim): 6 × 12.
pub fn trim_equations(
    flight: &FlightCondition,
    mean: &[f64; 6],
    trim: &Trim,
) -> ([f64; TRIM_VARIABLES], SMatrix<f64, TRIM_VARIABLES, 12>) {
    let t = trim.to_array();
    let x = seeded(std::array::from_fn(
        |i| if i < 6 { mean[i] } else { t[i - 6] },
    ));
    let out = trim_equations_of(flight, &x);
    (out.map(|o| o.re), jacobian(&out))
}

/// The trim equations: vehicle force balance over the weight, roll and pitch moment
/// about the c.g. over the weight, and momentum inflow over C_W.
pub fn trim_equations_of<S: DualNum<Primitive = f64> + Copy>(
    flight: &FlightCondition,
    x: &[S; 12],
) -> [S; TRIM_VARIABLES] {
    let force = [x[0], x[1], x[2]];
    let moment = [x[3], x[4], x[5]];
    let (alpha, phi, lambda0) = (x[9], x[10], x[11]);
    let w = flight.weight;
    let gravity = flight::wind_to_shaft(alpha, phi, [S::zero(), S::zero(), S::from(-w)]);
    let drag = flight::wind_to_shaft(alpha, phi, [S::from(flight.drag), S::zero(), S::zero()]);
    let r = flight.hub_from_cg.map(S::from);
    let about_cg = element::cross(&r, &force);
    let air = flight::wind_to_shaft(
        alpha,
        phi,
        [S::from(flight.advance_ratio), S::zero(), S::zero()],
    );
    let lambda = lambda0 - air[2];
    let thrust_coefficient = force[2] / flight.force_unit;
    let momentum = (lambda0 * (air[0] * air[0] + air[1] * air[1] + lambda * lambda).sqrt() * 2.0
        - thrust_coefficient)
        / flight.weight_coefficient;
    [
        (force[0] + gravity[0] + drag[0]) / w,
        (force[1] + gravity[1] + drag[1]) / w,
        (force[2] + gravity[2] + drag[2]) / w,
        (moment[0] + about_cg[0]) / w,
        (moment[1] + about_cg[1]) / w,
        momentum,
    ]
}

/// An LU factorisation (partial pivoting) kept for several solves.
pub struct Factorised {
    lu: faer::linalg::solvers::PartialPivLu<f64>,
    n: usize,
}

impl Factorised {
    /// Factorises J; `None` if it has non-finite entries.
    pub fn new(jac: &DMatrix<f64>) -> Option<Self> {
        if !jac.iter().all(|v| v.is_finite()) {
            return None;
        }
        let n = jac.nrows();
        let a = faer::Mat::from_fn(n, n, |i, j| jac[(i, j)]);
        Some(Factorised {
            lu: a.partial_piv_lu(),
            n,
        })
    }

    /// Solves J x = b; `None` if the result is not finite (J singular).
    pub fn solve(&self, b: &DVector<f64>) -> Option<DVector<f64>> {
        use faer::linalg::solvers::Solve;
        let rhs = faer::Mat::from_fn(self.n, 1, |i, _| b[i]);
        let x = self.lu.solve(&rhs);
        let out = DVector::from_fn(self.n, |i, _| x[(i, 0)]);
        out.iter().all(|v| v.is_finite()).then_some(out)
    }

    /// Solves J x = b for each b at once (one pass over the factors for all of them);
    /// `None` if a result is not finite.
    pub fn solve_many(&self, bs: &[DVector<f64>]) -> Option<Vec<DVector<f64>>> {
        use faer::linalg::solvers::Solve;
        let rhs = faer::Mat::from_fn(self.n, bs.len(), |i, j| bs[j][i]);
        let x = self.lu.solve(&rhs);
        let out: Vec<_> = (0..bs.len())
            .map(|j| DVector::from_fn(self.n, |i, _| x[(i, j)]))
            .collect();
        out.iter()
            .all(|v| v.iter().all(|x| x.is_finite()))
            .then_some(out)
    }

    /// Solves Jᵀ x = b (the adjoint); `None` if the result is not finite.
    pub fn solve_transpose(&self, b: &DVector<f64>) -> Option<DVector<f64>> {
        use faer::linalg::solvers::SolveCore;
        let mut rhs = faer::Mat::from_fn(self.n, 1, |i, _| b[i]);
        self.lu
            .solve_transpose_in_place_with_conj(faer::Conj::No, rhs.as_mut());
        let out = DVector::from_fn(self.n, |i, _| rhs[(i, 0)]);
        out.iter().all(|v| v.is_finite()).then_some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The largest difference between two lists of dual numbers, in value and in
    /// derivative parts, each relative to the largest of its kind.
    fn relative_errors(a: &[Dual64], b: &[Dual64]) -> (f64, f64) {
        let worst = |part: fn(&Dual64) -> f64| {
            let scale = a.iter().chain(b).fold(0.0_f64, |m, x| m.max(part(x).abs()));
            let error = a
                .iter()
                .zip(b)
                .fold(0.0_f64, |m, (x, y)| m.max((part(x) - part(y)).abs()));
            if scale == 0.0 { 0.0 } else { error / scale }
        };
        (worst(|x| x.re), worst(|x| x.eps))
    }

    /// The forward-flight response's inertia is the structure's modes' with either
    /// setting of `discretisation.rotary_inertia`: with the air taken away, the equations
    /// of motion linearised at rest at the stretched equilibrium and the reference pitch
    /// (in hover, the cyclic at zero) have the kept modes' frequencies once their
    /// gyroscopic (velocity) block, which the modes' eigenproblem has no counterpart of, is
    /// set aside. The two share no code for this: the modes come from the element
    /// matrices' eigenproblem, the linearisation from dual-number passes through the
    /// response's densities in modal coordinates, with its own foreshortening kinematics.
    /// Without the bending rotary inertia they agree to 1e-8 (observed 3e-10: the modes'
    /// eigensolver and the dual passes' round-off), gyroscopic block or not (nothing
    /// couples at rest: the axial modes are left out here). Taking the bending rotary
    /// inertia out lowers lag 2 by 1.0% and lag 3 by 2.4% (tests/model_options.rs): a
    /// response that kept the full section inertia while the modes left it out would miss
    /// them by that much, a million times the tolerance.
    ///
    /// With the bending rotary inertia the first lag and flap modes differ by up to 2.5e-5
    /// (observed; the other modes by 1e-6 and less), a difference between the modes'
    /// eigenproblem and the response's linearisation in the slope terms of the rotary
    /// inertia that the default model has always had and that this test does not chase;
    /// held to 5e-5. Its gyroscopic block then moves the frequencies by up to 2.4e-4
    /// (torsion 1: the rotary inertia couples the bending slopes' rates with the twist
    /// rate), held to 3e-4.
    #[test]
    fn at_rest_in_vacuum_the_response_has_the_modes_frequencies() {
        let frequencies = |a: &DMatrix<f64>| {
            let mut out: Vec<f64> = a
                .complex_eigenvalues()
                .iter()
                .filter(|l| l.im > 0.0)
                .map(|l| l.im)
                .collect();
            out.sort_by(f64::total_cmp);
            out
        };
        for rotary_inertia in [true, false] {
            let mut problem = Problem::from_json(
                include_str!("../../problems/lim-chopra-baseline.json"),
                "problems/lim-chopra-baseline.json",
            )
            .unwrap();
            problem.flight.advance_ratio = 0.0;
            problem.discretisation.rotary_inertia = rotary_inertia;
            (
                problem.discretisation.modes.flap,
                problem.discretisation.modes.lag,
            ) = (3, 3);
            problem.discretisation.modes.axial = 0;
            let mut model = ForwardFlight::new(&problem).unwrap();
            for point in &mut model.points {
                if let Body::Section(_, airfoil) = &mut point.body {
                    *airfoil = None;
                }
            }
            let m = model.modes_kept();
            let mut trim = flight::rigid_trim(&model.flight);
            (trim.theta_75, trim.theta_1c, trim.theta_1s) =
                (flight::reference_pitch(&problem), 0.0, 0.0);
            let at_rest = DMatrix::zeros(model.mesh.nodes(), m);
            let a = model.linearised(&at_rest, &trim, 0.0);
            let mut undamped = a.clone();
            undamped.view_mut((m, m), (m, m)).fill(0.0);
            let mut modes: Vec<(f64, String)> = model
                .modes
                .kept
                .iter()
                .map(|&k| {
                    let mode = &model.modes.all[k];
                    let name = format!("{:?} {}", mode.kind, mode.kind_index);
                    (mode.frequency_per_rev, name)
                })
                .collect();
            modes.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (ours, gyroscopic) = (frequencies(&undamped), frequencies(&a));
            assert_eq!(ours.len(), modes.len(), "rotary inertia {rotary_inertia}");
            for ((got, with_gyroscopic), (expected, name)) in
                ours.iter().zip(&gyroscopic).zip(&modes)
            {
                let agree = if rotary_inertia { 5e-5 } else { 1e-8 };
                assert!(
                    (got / expected - 1.0).abs() <= agree,
                    "rotary inertia {rotary_inertia}, {name}: {got} /rev against the modes' \
                     {expected}"
                );
                let moved = (with_gyroscopic / got - 1.0).abs();
                let most = if rotary_inertia { 3e-4 } else { 1e-8 };
                assert!(
                    moved <= most,
                    "rotary inertia {rotary_inertia}, {name}: the gyroscopic block moves it by {moved:e}"
                );
            }
        }
    }

    /// The design tangents' points (the plain points' values, derivative parts projected
    /// in plain numbers) against the generic point builder run in dual numbers on the
    /// tangent's basis and equilibrium, the path they replace. A blade with precone
    /// (so that c.g. offsets move the stretch), offsets, and non-structural masses on
    /// some elements only (so that a zero one adds a point) exercises every case. The two
    /// sum the same terms in different orders: agreement to round-off (observed below 1e-14
    /// of the largest entry of each quantity; 1e-12 leaves a margin).
    #[test]
    fn tangent_points_equal_the_dual_build() {
        let mut problem = Problem::from_json(
            include_str!("../../problems/lim-chopra-baseline.json"),
            "problems/lim-chopra-baseline.json",
        )
        .unwrap();
        problem.rotor.precone_deg = 2.5;
        for (i, e) in problem.blade.elements.iter_mut().enumerate() {
            e.cg_offset = 0.002 - 0.0012 * i as f64;
            e.nsm = if i % 2 == 1 { 0.02 } else { 0.0 };
            e.nsm_offset = 0.003;
        }
        let model = ForwardFlight::new(&problem).unwrap();
        let variables = problem.design_variables();
        let tangents = model.design_tangents(&variables).unwrap();
        let geometry = model.geometry();
        for (v, tangent) in variables.iter().zip(&tangents) {
            let seeded = geometry.seeded(v.element, Property::from(v.kind));
            let reference = build_points(
                &problem,
                &seeded.elements,
                &geometry,
                &tangent.basis,
                &tangent.equilibrium,
                |pm| pm.mass.re > 0.0 || pm.mass.eps != 0.0,
            );
            assert_eq!(tangent.points.len(), reference.len(), "{v:?}");
            let gather = |points: &[SpatialPoint<Dual64>]| -> Vec<Vec<Dual64>> {
                let mut parts = vec![Vec::new(); 5];
                for p in points {
                    parts[0].extend(p.displacement.iter());
                    parts[1].extend(p.rate.iter());
                    parts[2].extend(p.base.iter());
                    parts[3].extend(p.foreshortening.iter());
                    let mass = |m: MassMoments<Dual64>| [m.mass, m.first, m.chordwise, m.flapwise];
                    match &p.body {
                        Body::Section(s, _) => {
                            let k = s.stiffness_moments();
                            parts[4].extend(mass(s.mass_moments()));
                            parts[4].extend([
                                k.axial,
                                k.axial_offset,
                                k.axial_polar,
                                k.lag,
                                k.flap,
                                k.torsion,
                            ]);
                        }
                        Body::Point(m) => parts[4].extend(mass(*m)),
                        Body::Hinge(_) => {}
                    }
                }
                parts
            };
            for (a, b) in tangent.points.iter().zip(&reference) {
                assert_eq!(point_key(a), point_key(b), "{v:?}");
            }
            let names = ["displacement", "rate", "base", "foreshortening", "body"];
            for ((name, a), b) in names
                .iter()
                .zip(gather(&tangent.points))
                .zip(gather(&reference))
            {
                let (value, derivative) = relative_errors(&a, &b);
                assert!(
                    value <= 1e-12 && derivative <= 1e-12,
                    "{v:?} {name}: value {value:e}, derivative {derivative:e}"
                );
            }
        }
    }
}
