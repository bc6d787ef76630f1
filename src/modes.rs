//! Coupled rotating natural modes of the blade and their exact design derivatives.
//!
//! The free-vibration problem K φ = ω² M φ of the rotating blade (gyroscopic coupling
//! left out, as is usual for the modes that serve as the response basis) is solved
//! densely with faer: M = LLᵀ, then the symmetric eigenproblem of L⁻¹KL⁻ᵀ. Every mode is
//! kept, mass-normalised (φᵀMφ = 1), signed so that its dominant tip displacement is
//! positive and labelled by where its kinetic energy is.
//!
//! Derivatives: dλᵢ = φᵢᵀ(dK − λᵢdM)φᵢ, and the mode-shape derivative by the expansion
//! over the complete set of modes, dφᵢ = Σ_{j≠i} φⱼ φⱼᵀ(dK − λᵢdM)φᵢ/(λᵢ − λⱼ) −
//! ½(φᵢᵀdMφᵢ)φᵢ. With all 9N modes of the discrete system this is exact, not a
//! truncation (it is Nelson's result written in the full modal basis).

use faer::{Mat, Side};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::problem::ModeCounts;
use crate::structure::element::{ELEMENT_DOFS, ElementMatrices};
use crate::structure::{BladeStructure, DofKind, GlobalMatrices, Property};
use num_dual::Dual64;

/// One natural mode of the rotating blade.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Mode {
    /// Which kind of motion dominates its kinetic energy.
    pub kind: DofKind,
    /// 1 for the lowest mode of its kind, 2 for the next, …
    pub kind_index: usize,
    /// Eigenvalue ω² in (/rev)².
    pub eigenvalue: f64,
    /// Natural frequency ω in /rev.
    pub frequency_per_rev: f64,
    /// Kinetic-energy fractions (axial, lag, flap, torsion).
    pub energy_fractions: [f64; 4],
    /// Mass-normalised shape over the global dofs.
    #[serde(skip)]
    pub shape: DVector<f64>,
}

/// All modes of the discrete blade and the ones the problem keeps.
#[derive(Debug, Clone)]
pub struct ModeSet {
    /// Every mode, in ascending frequency.
    pub all: Vec<Mode>,
    /// Indices into `all` of the kept modes, in ascending frequency.
    pub kept: Vec<usize>,
    /// The matrices the modes were computed from.
    pub matrices: GlobalMatrices<f64>,
}

/// Why the modes could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum ModesError {
    /// The mass matrix is not positive definite.
    #[error("the blade mass matrix is not positive definite (check masses and radii of gyration)")]
    MassNotDefinite,
    /// The eigensolver failed.
    #[error("the eigensolver did not converge")]
    Eigen,
    /// A negative eigenvalue: the blade is statically unstable.
    #[error(
        "the blade is statically unstable: mode {index} ({kind:?}) has ω² = {eigenvalue:.6} < 0"
    )]
    Unstable {
        /// Position in ascending order.
        index: usize,
        /// Its label.
        kind: DofKind,
        /// Its eigenvalue.
        eigenvalue: f64,
    },
    /// Fewer modes of a kind exist than the problem asks for.
    #[error("the problem asks for {wanted} {kind:?} modes but the model has only {found}")]
    NotEnough {
        /// The kind.
        kind: DofKind,
        /// How many were asked for.
        wanted: usize,
        /// How many exist.
        found: usize,
    },
    /// Two eigenvalues coincide, so the mode-shape derivative is not defined.
    #[error("modes {0} and {1} have the same frequency: their shape derivatives are not unique")]
    Repeated(usize, usize),
}

/// The kinds in the order of [`Mode::energy_fractions`].
pub const KINDS: [DofKind; 4] = [
    DofKind::Axial,
    DofKind::Lag,
    DofKind::Flap,
    DofKind::Torsion,
];

fn to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Solves the free-vibration problem of the blade at rotor speed `rotation` (1 is the
/// design speed; frequencies are then in /rev of the design speed) and keeps `counts`
/// modes of each kind.
pub fn rotating_modes(
    structure: &BladeStructure<f64>,
    rotation: f64,
    counts: &ModeCounts,
) -> Result<ModeSet, ModesError> {
    let matrices = structure.rotating_matrices(rotation);
    let all = free_vibration(structure, &matrices)?;
    let kept = select(&all, counts)?;
    Ok(ModeSet {
        all,
        kept,
        matrices,
    })
}

/// Every mode of the generalised eigenproblem K φ = λ M φ, labelled.
pub fn free_vibration(
    structure: &BladeStructure<f64>,
    matrices: &GlobalMatrices<f64>,
) -> Result<Vec<Mode>, ModesError> {
    let n = matrices.mass.nrows();
    let m = to_faer(&matrices.mass);
    let k = to_faer(&matrices.stiffness);
    let llt = m
        .llt(Side::Lower)
        .map_err(|_| ModesError::MassNotDefinite)?;
    let l = llt.L().to_owned();
    // A = L⁻¹ K L⁻ᵀ = L⁻¹ (L⁻¹ K)ᵀ, since K is symmetric.
    let mut x = k.clone();
    l.solve_lower_triangular_in_place(x.as_mut());
    let mut a = x.transpose().to_owned();
    l.solve_lower_triangular_in_place(a.as_mut());
    // Symmetrise against round-off before the symmetric solver.
    let a = Mat::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let eig = a
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| ModesError::Eigen)?;
    let mut shapes = eig.U().to_owned();
    l.transpose()
        .solve_upper_triangular_in_place(shapes.as_mut());
    let eigenvalues = eig.S().column_vector().to_owned();

    let kinds = structure.dof_kinds();
    let mut modes = Vec::with_capacity(n);
    let mut counters = [0usize; 4];
    for j in 0..n {
        let mut shape = DVector::from_fn(n, |i, _| shapes[(i, j)]);
        let mut energy = [0.0; 4];
        for (r, kr) in kinds.iter().enumerate() {
            for (c, kc) in kinds.iter().enumerate() {
                if kr == kc {
                    let slot = KINDS.iter().position(|k| k == kr).unwrap();
                    energy[slot] += shape[r] * matrices.mass[(r, c)] * shape[c];
                }
            }
        }
        let total: f64 = energy.iter().sum();
        let fractions = energy.map(|e| e / total);
        let slot = (0..4)
            .max_by(|&a, &b| fractions[a].total_cmp(&fractions[b]))
            .unwrap();
        let kind = KINDS[slot];
        if shape[structure.tip_dof(kind)] < 0.0 {
            shape = -shape;
        }
        let eigenvalue = eigenvalues[j];
        if eigenvalue <= 0.0 {
            return Err(ModesError::Unstable {
                index: j + 1,
                kind,
                eigenvalue,
            });
        }
        counters[slot] += 1;
        modes.push(Mode {
            kind,
            kind_index: counters[slot],
            eigenvalue,
            frequency_per_rev: eigenvalue.sqrt(),
            energy_fractions: fractions,
            shape,
        });
    }
    Ok(modes)
}

/// The lowest `counts` modes of each kind, as indices in ascending frequency.
pub fn select(all: &[Mode], counts: &ModeCounts) -> Result<Vec<usize>, ModesError> {
    let wanted = |kind: DofKind| match kind {
        DofKind::Axial => counts.axial,
        DofKind::Lag => counts.lag,
        DofKind::Flap => counts.flap,
        DofKind::Torsion => counts.torsion,
    };
    for kind in KINDS {
        let found = all.iter().filter(|m| m.kind == kind).count();
        if found < wanted(kind) {
            return Err(ModesError::NotEnough {
                kind,
                wanted: wanted(kind),
                found,
            });
        }
    }
    Ok(all
        .iter()
        .enumerate()
        .filter(|(_, m)| m.kind_index <= wanted(m.kind))
        .map(|(i, _)| i)
        .collect())
}

/// Exact partial derivatives of the global matrices with respect to one property of one
/// element, through the stretched equilibrium (the tension moves with the mass).
pub fn matrix_derivatives(
    structure: &BladeStructure<f64>,
    element: usize,
    property: Property,
    rotation: f64,
) -> MatrixDerivatives {
    PlainElements::new(structure, rotation).derivatives(element, property)
}

/// The element matrices of a structure in plain numbers at rest and about its stretched
/// equilibrium, computed once and shared by the derivatives along every design variable:
/// only the seeded element and the elements whose share of the equilibrium moves have
/// derivatives (the equilibrium moves only with the centrifugal load, so a stiffness
/// variable touches its own element alone), and the others are taken from here.
pub struct PlainElements<'a> {
    structure: &'a BladeStructure<f64>,
    rotation: f64,
    /// Per element: (its dofs of the state, its matrices there), at rest and stretched.
    states: Vec<Vec<([f64; ELEMENT_DOFS], ElementMatrices<f64>)>>,
}

impl<'a> PlainElements<'a> {
    /// The plain element matrices of `structure` at rotor speed `rotation`.
    pub fn new(structure: &'a BladeStructure<f64>, rotation: f64) -> Self {
        let equilibrium = structure.rotating_matrices(rotation).equilibrium;
        let zero = DVector::zeros(equilibrium.len());
        let states = (0..structure.elements.len())
            .map(|e| {
                [&zero, &equilibrium]
                    .map(|q| {
                        let local = structure.gather(e, q);
                        let m = structure.elements[e].matrices(&local, structure.precone, rotation);
                        (local, m)
                    })
                    .into()
            })
            .collect();
        PlainElements {
            structure,
            rotation,
            states,
        }
    }

    /// [`matrix_derivatives`] with the plain elements reused.
    pub fn derivatives(&self, element: usize, property: Property) -> MatrixDerivatives {
        let seeded = self.structure.seeded(element, property);
        let dual = seeded.rotating_matrices_with(&|e, local| {
            let re = local.map(|x| x.re);
            let plain = (e != element && local.iter().all(|x| x.eps == 0.0))
                .then(|| self.states[e].iter().find(|(q, _)| *q == re))
                .flatten();
            match plain {
                Some((_, m)) => ElementMatrices {
                    mass: m.mass.map(Dual64::from),
                    coupling: m.coupling.map(Dual64::from),
                    stiffness: m.stiffness.map(Dual64::from),
                    force: m.force.map(Dual64::from),
                },
                None => seeded.elements[e].matrices(local, seeded.precone, self.rotation),
            }
        });
        let eps = |m: &DMatrix<num_dual::Dual64>| m.map(|x| x.eps);
        MatrixDerivatives {
            mass: eps(&dual.mass),
            gyroscopic: eps(&dual.gyroscopic),
            stiffness: eps(&dual.stiffness),
            equilibrium: dual.equilibrium.map(|x| x.eps),
        }
    }
}

/// Derivatives of M, G and K with respect to one design property.
#[derive(Debug, Clone)]
pub struct MatrixDerivatives {
    /// dM.
    pub mass: DMatrix<f64>,
    /// dG.
    pub gyroscopic: DMatrix<f64>,
    /// dK.
    pub stiffness: DMatrix<f64>,
    /// Derivative of the stretched equilibrium the matrices are taken about.
    pub equilibrium: DVector<f64>,
}

/// Derivative of one mode.
#[derive(Debug, Clone)]
pub struct ModeDerivative {
    /// dλ.
    pub eigenvalue: f64,
    /// dω = dλ/(2ω).
    pub frequency: f64,
    /// dφ (mass-normalised shape).
    pub shape: DVector<f64>,
}

/// Exact derivatives of the kept modes given the matrix derivatives.
pub fn mode_derivatives(
    modes: &ModeSet,
    d: &MatrixDerivatives,
) -> Result<Vec<ModeDerivative>, ModesError> {
    let scale = modes.all.last().map_or(1.0, |m| m.eigenvalue.abs());
    modes
        .kept
        .iter()
        .map(|&i| {
            let mi = &modes.all[i];
            let rhs = &d.stiffness * &mi.shape - (&d.mass * &mi.shape) * mi.eigenvalue;
            let d_eigenvalue = mi.shape.dot(&rhs);
            let mut shape = &mi.shape * (-0.5 * mi.shape.dot(&(&d.mass * &mi.shape)));
            for (j, mj) in modes.all.iter().enumerate() {
                if j == i {
                    continue;
                }
                let gap = mi.eigenvalue - mj.eigenvalue;
                if gap.abs() <= 1e-12 * scale {
                    return Err(ModesError::Repeated(i + 1, j + 1));
                }
                shape += &mj.shape * (mj.shape.dot(&rhs) / gap);
            }
            Ok(ModeDerivative {
                eigenvalue: d_eigenvalue,
                frequency: d_eigenvalue / (2.0 * mi.frequency_per_rev),
                shape,
            })
        })
        .collect()
}

/// One row of the modes table, as `rotoropt modes --json` prints it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ModeSummary {
    /// Position among the kept modes, 1-based, in ascending frequency.
    pub index: usize,
    /// Dominant kind.
    pub kind: DofKind,
    /// 1 for the lowest mode of its kind, …
    pub kind_index: usize,
    /// Natural frequency, /rev.
    pub frequency_per_rev: f64,
    /// Kinetic-energy fractions.
    pub energy: EnergyFractions,
}

/// Where a mode's kinetic energy is.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EnergyFractions {
    /// In u.
    pub axial: f64,
    /// In v, v′.
    pub lag: f64,
    /// In w, w′.
    pub flap: f64,
    /// In φ.
    pub torsion: f64,
}

impl ModeSet {
    /// The kept modes as table rows.
    pub fn summary(&self) -> Vec<ModeSummary> {
        self.kept
            .iter()
            .enumerate()
            .map(|(k, &i)| {
                let m = &self.all[i];
                let [axial, lag, flap, torsion] = m.energy_fractions;
                ModeSummary {
                    index: k + 1,
                    kind: m.kind,
                    kind_index: m.kind_index,
                    frequency_per_rev: m.frequency_per_rev,
                    energy: EnergyFractions {
                        axial,
                        lag,
                        flap,
                        torsion,
                    },
                }
            })
            .collect()
    }
}

/// Frequencies of the kept modes against rotor speed (the fan or Campbell diagram).
///
/// At rotor speed s (a fraction of the design speed Ω) the blade's stiffness is the
/// same but its centrifugal and gyroscopic terms scale with s² and s; frequencies come
/// out in units of the design speed Ω, so the n/rev lines are ω = n s.
pub fn fan_diagram(
    structure: &BladeStructure<f64>,
    counts: &ModeCounts,
    speeds: &[f64],
) -> Result<Vec<Vec<ModeSummary>>, ModesError> {
    speeds
        .iter()
        .map(|&s| Ok(rotating_modes(structure, s, counts)?.summary()))
        .collect()
}
