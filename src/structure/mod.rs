//! The structural model of the blade: beam elements from the problem file, assembled
//! into global mass, gyroscopic and stiffness matrices of the rotating cantilever,
//! linearised about the blade's centrifugally stretched equilibrium.
//!
//! Global degrees of freedom, element by element from the root: the element's interior
//! dofs (u at ξ = 1/3 and 2/3, φ at ξ = 1/2), then its outboard node (u, v, v′, w, w′,
//! φ). The root node is clamped (hingeless hub), so a blade of N elements has 9N dofs;
//! an articulated hub's hinges free the root's lag slope v′ and/or flap slope w′, which
//! follow as the last dofs (lag first), each with its rotational spring.

pub(crate) mod element;

use nalgebra::{DMatrix, DVector};
use num_dual::{Dual64, DualNum};
use serde::{Deserialize, Serialize};

pub(crate) use crate::linalg::solve_dense;
pub use crate::problem::Property;
use crate::problem::{Hinge, Problem};
use element::{ELEMENT_DOFS, ElementMatrices, ElementModel, PointMass, Section};

/// Degrees of freedom per element in the global numbering (interior plus outboard node).
pub(crate) const DOFS_PER_ELEMENT: usize = 9;

/// Kinds of degree of freedom, used to label modes by where their energy is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DofKind {
    /// u.
    Axial,
    /// v, v′.
    Lag,
    /// w, w′.
    Flap,
    /// φ.
    Torsion,
}

impl DofKind {
    /// Every kind, in dof order.
    pub const ALL: [DofKind; 4] = [
        DofKind::Axial,
        DofKind::Lag,
        DofKind::Flap,
        DofKind::Torsion,
    ];

    /// The kind as names spell it (in outputs, modes and problem files): `axial`, `lag`,
    /// `flap`, `torsion`.
    pub fn name(self) -> &'static str {
        match self {
            DofKind::Axial => "axial",
            DofKind::Lag => "lag",
            DofKind::Flap => "flap",
            DofKind::Torsion => "torsion",
        }
    }

    /// The kind a name spells ([`Self::name`]), if any.
    pub fn from_name(name: &str) -> Option<DofKind> {
        DofKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

impl std::fmt::Display for DofKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Kind of each element dof in element order.
pub(crate) const ELEMENT_DOF_KINDS: [DofKind; ELEMENT_DOFS] = {
    use DofKind::*;
    [
        Axial, Lag, Lag, Flap, Flap, Torsion, Axial, Axial, Torsion, Axial, Lag, Lag, Flap, Flap,
        Torsion,
    ]
};

/// The blade as beam elements, ready to assemble.
#[derive(Debug, Clone)]
pub struct BladeStructure<T> {
    /// The elements, root first.
    pub(crate) elements: Vec<ElementModel<T>>,
    /// Precone, radians.
    pub precone: f64,
    /// The root hinges (none: a cantilever).
    pub hinge: Hinge,
    /// Whether the tension is that of the stretched equilibrium (the problem's
    /// `discretisation.stretched_tension`; see `Self::rotating_matrices_with`).
    pub stretched_tension: bool,
}

/// Global matrices of the rotating blade, linearised about its stretched equilibrium.
#[derive(Debug, Clone)]
pub struct GlobalMatrices<T: nalgebra::Scalar> {
    /// Mass matrix M (symmetric positive definite).
    pub mass: DMatrix<T>,
    /// Gyroscopic (Coriolis) matrix G = S − Sᵀ (skew-symmetric).
    pub gyroscopic: DMatrix<T>,
    /// Stiffness matrix K, elastic plus centrifugal (symmetric).
    pub stiffness: DMatrix<T>,
    /// The stretched equilibrium about which they are taken (axial dofs only).
    pub equilibrium: DVector<T>,
}

impl BladeStructure<f64> {
    /// The structure of the problem's start design ([`Problem::start_design`]) at the
    /// same pitch, where the problem remembers one: what its modes are named after.
    pub fn start_of(problem: &Problem, collective: f64) -> Option<Self> {
        problem.start_design.as_ref().map(|blade| {
            let mut start = problem.clone();
            start.blade = (**blade).clone();
            start.start_design = None;
            Self::from_problem(&start, collective)
        })
    }

    /// The structure of the problem's blade at the collective pitch `collective`
    /// (radians, at 0.75R).
    pub fn from_problem(problem: &Problem, collective: f64) -> Self {
        let elements = &problem.blade.elements;
        // Built-in twist: zero at the root, continuous, linear within each element;
        // the collective is measured at 0.75R.
        let mut twist_at = Vec::with_capacity(elements.len() + 1);
        let mut twist = 0.0;
        twist_at.push(0.0);
        for e in elements {
            twist += e.pretwist_deg.to_radians();
            twist_at.push(twist);
        }
        let mut x = 0.0;
        let mut x_at = vec![0.0];
        for e in elements {
            x += e.length;
            x_at.push(x);
        }
        let twist_75 = interpolate(&x_at, &twist_at, 0.75);
        let options = &problem.discretisation;
        let models = elements
            .iter()
            .enumerate()
            .map(|(i, e)| ElementModel {
                x_start: x_at[i],
                length: e.length,
                section: Section {
                    mass: e.mass,
                    ei_flap: e.ei_flap,
                    ei_lag: e.ei_lag,
                    gj: e.gj,
                    ea: e.ea,
                    // Without the radius k_A, the strain energy has no tension–torsion
                    // term, and k_A enters nowhere else.
                    k_a: if options.tension_torsion { e.k_a } else { 0.0 },
                    k_m1: e.k_m1,
                    k_m2: e.k_m2,
                    cg_offset: e.cg_offset,
                    tension_offset: e.tension_offset,
                },
                pitch_start: collective + twist_at[i] - twist_75,
                twist_rate: e.pretwist_deg.to_radians() / e.length,
                point_mass: PointMass {
                    mass: e.nsm,
                    offset: e.nsm_offset,
                    station: e.nsm_station,
                },
                bending_rotary_inertia: options.rotary_inertia,
            })
            .collect();
        BladeStructure {
            elements: models,
            precone: problem.rotor.precone_deg.to_radians(),
            hinge: problem.rotor.hinge.unwrap_or_default(),
            stretched_tension: options.stretched_tension,
        }
    }

    /// The same structure with `property` of element `element` carrying a unit dual
    /// part, so that everything computed from it carries its exact derivative.
    pub fn seeded(&self, element: usize, property: Property) -> BladeStructure<Dual64> {
        self.seeded_with(|i, p, value| {
            if i == element && p == property {
                Dual64::new(value, 1.0)
            } else {
                Dual64::from(value)
            }
        })
    }

    /// The same structure in another number type, each design property of each element
    /// as `seed(element, property, value)`, the geometry as plain values.
    pub(crate) fn seeded_with<T: DualNum<Primitive = f64> + Copy>(
        &self,
        seed: impl Fn(usize, Property, f64) -> T,
    ) -> BladeStructure<T> {
        let elements = self
            .elements
            .iter()
            .enumerate()
            .map(|(i, e)| {
                let seed = |p: Property, value: f64| seed(i, p, value);
                let s = &e.section;
                let point_mass = PointMass {
                    mass: seed(Property::Nsm, e.point_mass.mass),
                    offset: seed(Property::NsmOffset, e.point_mass.offset),
                    station: e.point_mass.station,
                };
                ElementModel {
                    x_start: e.x_start,
                    length: e.length,
                    section: Section {
                        mass: seed(Property::Mass, s.mass),
                        ei_flap: seed(Property::EiFlap, s.ei_flap),
                        ei_lag: seed(Property::EiLag, s.ei_lag),
                        gj: seed(Property::Gj, s.gj),
                        ea: seed(Property::Ea, s.ea),
                        k_a: seed(Property::KA, s.k_a),
                        k_m1: seed(Property::KM1, s.k_m1),
                        k_m2: seed(Property::KM2, s.k_m2),
                        cg_offset: seed(Property::CgOffset, s.cg_offset),
                        tension_offset: seed(Property::TensionOffset, s.tension_offset),
                    },
                    pitch_start: T::from(e.pitch_start),
                    twist_rate: T::from(e.twist_rate),
                    point_mass,
                    bending_rotary_inertia: e.bending_rotary_inertia,
                }
            })
            .collect();
        BladeStructure {
            elements,
            precone: self.precone,
            hinge: self.hinge,
            stretched_tension: self.stretched_tension,
        }
    }
}

/// Linear interpolation in a table with increasing abscissae.
fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    for k in 1..xs.len() {
        if x <= xs[k] || k == xs.len() - 1 {
            let t = (x - xs[k - 1]) / (xs[k] - xs[k - 1]);
            return ys[k - 1] + t * (ys[k] - ys[k - 1]);
        }
    }
    ys[0]
}

impl<T: DualNum<Primitive = f64> + Copy> BladeStructure<T> {
    /// Number of global degrees of freedom (9 per element, and one per root hinge).
    pub(crate) fn dofs(&self) -> usize {
        DOFS_PER_ELEMENT * self.elements.len() + self.hinge_dofs().len()
    }

    /// The root hinges' global dofs with their local index at the root node and their
    /// spring: the lag slope v′ (local 2), then the flap slope w′ (local 4).
    fn hinge_dofs(&self) -> Vec<(usize, usize, f64)> {
        let first = DOFS_PER_ELEMENT * self.elements.len();
        [(2, self.hinge.lag_spring), (4, self.hinge.flap_spring)]
            .into_iter()
            .filter_map(|(local, spring)| spring.map(|k| (local, k)))
            .enumerate()
            .map(|(i, (local, k))| (first + i, local, k))
            .collect()
    }

    /// Global index of each element dof; `None` where the root is held.
    pub(crate) fn dof_map(&self, element: usize) -> [Option<usize>; ELEMENT_DOFS] {
        let base = DOFS_PER_ELEMENT * element;
        let hinges = self.hinge_dofs();
        let inboard = |k: usize| {
            if element > 0 {
                Some(base - 6 + k)
            } else {
                hinges.iter().find(|h| h.1 == k).map(|h| h.0)
            }
        };
        let outboard = |k: usize| Some(base + 3 + k);
        [
            inboard(0),
            inboard(1),
            inboard(2),
            inboard(3),
            inboard(4),
            inboard(5),
            Some(base),
            Some(base + 1),
            Some(base + 2),
            outboard(0),
            outboard(1),
            outboard(2),
            outboard(3),
            outboard(4),
            outboard(5),
        ]
    }

    /// Kind of each global dof.
    pub(crate) fn dof_kinds(&self) -> Vec<DofKind> {
        let mut kinds = vec![DofKind::Axial; self.dofs()];
        for e in 0..self.elements.len() {
            for (local, global) in self.dof_map(e).iter().enumerate() {
                if let Some(g) = global {
                    kinds[*g] = ELEMENT_DOF_KINDS[local];
                }
            }
        }
        kinds
    }

    /// Global index of the tip dof of each kind: u, v, w, φ at the last node.
    pub fn tip_dof(&self, kind: DofKind) -> usize {
        let base = DOFS_PER_ELEMENT * (self.elements.len() - 1) + 3;
        base + match kind {
            DofKind::Axial => 0,
            DofKind::Lag => 1,
            DofKind::Flap => 3,
            DofKind::Torsion => 5,
        }
    }

    /// Element dofs gathered from a global vector (zero at the clamped root).
    pub(crate) fn gather(&self, element: usize, global: &DVector<T>) -> [T; ELEMENT_DOFS] {
        let map = self.dof_map(element);
        std::array::from_fn(|k| map[k].map_or(T::zero(), |g| global[g]))
    }

    /// Assembles M, S − Sᵀ, K and the force ∂L/∂q about the global state `q` (at rest),
    /// each element's matrices from `element_matrices(element, its dofs of q)`.
    pub(crate) fn assemble(
        &self,
        q: &DVector<T>,
        element_matrices: &dyn Fn(usize, &[T; ELEMENT_DOFS]) -> ElementMatrices<T>,
    ) -> (GlobalMatrices<T>, DVector<T>) {
        let mut sum = Assembly::zeros(self.dofs());
        for e in 0..self.elements.len() {
            let local = self.gather(e, q);
            sum.add(&self.dof_map(e), &element_matrices(e, &local));
        }
        for (g, _, spring) in self.hinge_dofs() {
            sum.stiffness[(g, g)] += T::from(spring);
        }
        let force = sum.force.clone();
        (sum.into_matrices(q.clone()), force)
    }

    /// The axial dofs (u), in global order.
    pub(crate) fn axial_dofs(&self) -> Vec<usize> {
        self.dof_kinds()
            .iter()
            .enumerate()
            .filter(|(_, k)| **k == DofKind::Axial)
            .map(|(i, _)| i)
            .collect()
    }

    /// The global matrices about the centrifugally stretched equilibrium at rotor speed
    /// `rotation` (1 is the design speed).
    ///
    /// The stretch solves the axial equations K_uu u₀ = f_u (the energy is quadratic in
    /// u, so one linear solve is exact); the other dofs stay at zero, so the modes are
    /// those of the straight blade under its own centrifugal tension.
    pub fn rotating_matrices(&self, rotation: f64) -> GlobalMatrices<T> {
        self.rotating_matrices_with(&|e, local| {
            self.elements[e].matrices(local, self.precone, rotation)
        })
    }

    /// [`Self::rotating_matrices`] with each element's matrices from
    /// `element_matrices(element, its dofs of the state)`: first at rest, then about the
    /// stretched equilibrium.
    ///
    /// Without the stretched tension (`stretched_tension` false), the axial displacement
    /// solves K_uu u₀ = f_u with the elastic K_uu of the blade at rest (not turning), which
    /// leaves out the centrifugal softening −mΩ² of the axial stiffness: f_u is the
    /// centrifugal load of the unstretched blade, so EA u₀′ is its rigid-blade tension
    /// ∫ m Ω² x dx (to the axial shape functions' accuracy), as BModes-style codes take
    /// it. The matrices are then taken about that u₀.
    pub(crate) fn rotating_matrices_with(
        &self,
        element_matrices: &dyn Fn(usize, &[T; ELEMENT_DOFS]) -> ElementMatrices<T>,
    ) -> GlobalMatrices<T> {
        let n = self.dofs();
        let zero = DVector::from_element(n, T::zero());
        let (at_rest, force) = self.assemble(&zero, element_matrices);
        let axial_stiffness = if self.stretched_tension {
            at_rest.stiffness
        } else {
            self.assemble(&zero, &|e, local| {
                self.elements[e].matrices(local, self.precone, 0.0)
            })
            .0
            .stiffness
        };
        let axial = self.axial_dofs();
        let k_uu = DMatrix::from_fn(axial.len(), axial.len(), |i, j| {
            axial_stiffness[(axial[i], axial[j])]
        });
        let f_u = DVector::from_fn(axial.len(), |i, _| force[axial[i]]);
        let u0 = solve_dense(k_uu, f_u);
        let mut q0 = zero;
        for (k, &i) in axial.iter().enumerate() {
            q0[i] = u0[k];
        }
        self.assemble(&q0, element_matrices).0
    }
}

/// Element matrices summed into global ones: M, S, K and the force.
pub(crate) struct Assembly<T: nalgebra::Scalar> {
    /// M.
    pub mass: DMatrix<T>,
    /// S (the gyroscopic matrix is S − Sᵀ).
    pub coupling: DMatrix<T>,
    /// K.
    pub stiffness: DMatrix<T>,
    /// ∂L/∂q.
    pub force: DVector<T>,
}

impl<T: DualNum<Primitive = f64> + Copy> Assembly<T> {
    /// All zero, over `n` dofs.
    pub(crate) fn zeros(n: usize) -> Self {
        Assembly {
            mass: DMatrix::from_element(n, n, T::zero()),
            coupling: DMatrix::from_element(n, n, T::zero()),
            stiffness: DMatrix::from_element(n, n, T::zero()),
            force: DVector::from_element(n, T::zero()),
        }
    }

    /// Adds one element's matrices, its dofs at `map` (a held dof dropped).
    pub(crate) fn add(&mut self, map: &[Option<usize>; ELEMENT_DOFS], m: &ElementMatrices<T>) {
        for (i, gi) in map.iter().enumerate() {
            let Some(gi) = *gi else { continue };
            self.force[gi] += m.force[i];
            for (j, gj) in map.iter().enumerate() {
                let Some(gj) = *gj else { continue };
                self.mass[(gi, gj)] += m.mass[(i, j)];
                self.coupling[(gi, gj)] += m.coupling[(i, j)];
                self.stiffness[(gi, gj)] += m.stiffness[(i, j)];
            }
        }
    }

    /// The global matrices, taken about `equilibrium`.
    pub(crate) fn into_matrices(self, equilibrium: DVector<T>) -> GlobalMatrices<T> {
        GlobalMatrices {
            gyroscopic: &self.coupling - self.coupling.transpose(),
            mass: self.mass,
            stiffness: self.stiffness,
            equilibrium,
        }
    }
}

/// Total blade mass (structural plus non-structural), in units of m0·R.
pub fn blade_mass(problem: &Problem) -> f64 {
    problem
        .blade
        .elements
        .iter()
        .map(|e| e.mass * e.length + e.nsm)
        .sum()
}

/// The same problem with each beam element split into `factor` equal elements of the
/// same section (the non-structural mass goes to the sub-element that contains it), for
/// convergence studies with the mesh.
pub fn refine(problem: &Problem, factor: usize) -> Problem {
    let mut refined = problem.clone();
    refined.blade = refine_blade(&problem.blade, factor);
    // The start design is refined alike, so that its modes stay comparable.
    refined.start_design = problem
        .start_design
        .as_ref()
        .map(|b| std::sync::Arc::new(refine_blade(b, factor)));
    refined
}

fn refine_blade(blade: &crate::problem::Blade, factor: usize) -> crate::problem::Blade {
    let factor = factor.max(1);
    let mut refined = blade.clone();
    refined.elements = blade
        .elements
        .iter()
        .flat_map(|e| {
            let host = ((e.nsm_station * factor as f64).floor() as usize).min(factor - 1);
            (0..factor).map(move |k| {
                let mut sub = e.clone();
                sub.length = e.length / factor as f64;
                sub.pretwist_deg = e.pretwist_deg / factor as f64;
                if k == host {
                    sub.nsm_station = e.nsm_station * factor as f64 - host as f64;
                } else {
                    sub.nsm = 0.0;
                    sub.nsm_station = 0.5;
                }
                sub
            })
        })
        .collect();
    refined
}
