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

use std::sync::OnceLock;

use faer::{Mat, Side};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::problem::ModeCounts;
use crate::structure::element::{AxialTangent, ElementMatrices};
use crate::structure::{Assembly, BladeStructure, DofKind, GlobalMatrices, Property, solve_dense};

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
    /// Where the energy fractions did not settle the kind: the start design's mode this
    /// one was matched to ([`label_against`]); `None` where they did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub matched: Option<StartMatch>,
    /// Mass-normalised shape over the global dofs.
    #[serde(skip)]
    pub shape: DVector<f64>,
}

impl Mode {
    /// A sentence when this mode's name is a guess: neither its energy nor its shape's
    /// resemblance to the start design's modes has a two-to-one majority.
    pub fn identity_warning(&self) -> Option<String> {
        let matched = self.matched.filter(|s| s.ambiguous)?;
        let [axial, lag, flap, torsion] = self.energy_fractions;
        Some(format!(
            "mode identity ambiguous: the mode at {:.4}/rev (kinetic energy axial {axial:.2}, \
             lag {lag:.2}, flap {flap:.2}, torsion {torsion:.2}) is named {} after the start \
             design's {}, which it resembles by a modal assurance criterion of {:.2} against \
             {:.2} for its {}: the design has moved far from the file's, and a constraint \
             on this mode may follow another",
            self.frequency_per_rev,
            mode_name(self.kind, self.kind_index),
            mode_name(matched.kind, matched.kind_index),
            matched.mac,
            matched.runner_up_mac,
            mode_name(matched.runner_up.0, matched.runner_up.1),
        ))
    }
}

/// How a mode whose kinetic energy has no clear majority was named after the problem's
/// start design.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StartMatch {
    /// The kind of the start design's mode it was matched to.
    pub kind: DofKind,
    /// That mode's index among modes of its kind at the start design.
    pub kind_index: usize,
    /// Their modal assurance criterion, in this design's mass metric.
    pub mac: f64,
    /// The start design's mode it resembles most after that one (its kind and index).
    pub runner_up: (DofKind, usize),
    /// Its modal assurance criterion with that mode.
    pub runner_up_mac: f64,
    /// True when `mac` is less than [`MATCH_MAJORITY`] times `runner_up_mac`: neither
    /// energy nor shape names the mode clearly, and the label is a guess.
    pub ambiguous: bool,
    /// The other member of the mixture: this design's mode (its position among all the
    /// modes, ascending) that now carries the runner-up's name. A kept ambiguous mode
    /// keeps it in the basis too (`select`).
    #[serde(skip)]
    pub partner: Option<usize>,
}

/// A mode is named by its kinetic energy alone where its largest fraction is at least
/// this multiple of the next: a two-to-one majority. Below it (modes veering, or a
/// three-way mixture at an offset c.g.) the name comes from the start design's shapes.
pub const ENERGY_MAJORITY: f64 = 2.0;

/// A start-design match is reported as ambiguous where its modal assurance criterion is
/// less than this multiple of the next-best match's: the same two-to-one majority asked
/// of the energy. (A floor on the criterion alone would not do: two modes mixing only
/// with each other resemble their two namesakes by criteria summing to about 1, so the
/// better one is never much below one half.)
pub const MATCH_MAJORITY: f64 = 2.0;

/// All modes of the discrete blade and the ones the problem keeps.
#[derive(Debug, Clone)]
pub struct ModeSet {
    /// Every mode, in ascending frequency.
    pub all: Vec<Mode>,
    /// Indices into `all` of the kept modes, in ascending frequency.
    pub kept: Vec<usize>,
    /// Those of `kept` beyond the problem's counts: each the other member of a kept
    /// mode's mixture, kept with it (`select`). Empty where every name is clear.
    pub partners: Vec<usize>,
    /// The matrices the modes were computed from.
    pub(crate) matrices: GlobalMatrices<f64>,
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
    #[error("the blade is statically unstable: mode {index} ({kind}) has ω² = {eigenvalue:.6} < 0")]
    Unstable {
        /// Position in ascending order.
        index: usize,
        /// Its label.
        kind: DofKind,
        /// Its eigenvalue.
        eigenvalue: f64,
    },
    /// Fewer modes of a kind exist than the problem asks for.
    #[error("the problem asks for {wanted} {kind} modes but the model has only {found}")]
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
pub(crate) const KINDS: [DofKind; 4] = [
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
/// modes of each kind. `start` is the problem's start design at the same pitch (see
/// [`crate::problem::Problem::start_design`]): where a mode's energy is ambiguous it is
/// named after the start design's mode it resembles ([`label_against`]).
pub fn rotating_modes(
    structure: &BladeStructure<f64>,
    start: Option<&BladeStructure<f64>>,
    rotation: f64,
    counts: &ModeCounts,
) -> Result<ModeSet, ModesError> {
    let matrices = structure.rotating_matrices(rotation);
    let mut all = free_vibration(structure, &matrices)?;
    let window = label_window(counts).min(all.len());
    // The start design's modes are solved for only where some mode needs them: most
    // designs are named by energy alone, and this runs in every analysis.
    let ambiguous = all[..window]
        .iter()
        .any(|m| energy_ambiguous(&m.energy_fractions));
    if let Some(start) = start.filter(|s| ambiguous && s.dofs() == structure.dofs()) {
        let start_matrices = start.rotating_matrices(rotation);
        let reference = free_vibration(start, &start_matrices)?;
        label_against(&mut all, window, &reference, &matrices.mass);
        for m in all.iter_mut().filter(|m| m.matched.is_some()) {
            sign_by_tip(structure, m);
        }
    }
    let kept = select(&all, counts)?;
    let partners = kept
        .iter()
        .copied()
        .filter(|&i| !within_counts(&all[i], counts))
        .collect();
    Ok(ModeSet {
        all,
        kept,
        partners,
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
    for j in 0..n {
        let shape = DVector::from_fn(n, |i, _| shapes[(i, j)]);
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
        // The Rayleigh quotient of the computed shape rather than the solver's
        // eigenvalue: the solver's is accurate to round-off of the largest eigenvalue
        // (the axial modes', thousands of times the lowest), which left the low
        // frequencies scattered by 5e-13 from design to nearby design, too much for
        // central differences of them at steps of 1e-4; the quotient's error is the
        // square of the shape's.
        let eigenvalue = rayleigh_quotient(matrices, &shape).unwrap_or(eigenvalues[j]);
        if eigenvalue <= 0.0 {
            return Err(ModesError::Unstable {
                index: j + 1,
                kind,
                eigenvalue,
            });
        }
        let mut mode = Mode {
            kind,
            kind_index: 0,
            eigenvalue,
            frequency_per_rev: eigenvalue.sqrt(),
            energy_fractions: fractions,
            matched: None,
            shape,
        };
        sign_by_tip(structure, &mut mode);
        modes.push(mode);
    }
    number_within_kinds(&mut modes);
    Ok(modes)
}

/// φᵀKφ / φᵀMφ, none if φᵀMφ is not positive.
fn rayleigh_quotient(matrices: &GlobalMatrices<f64>, shape: &DVector<f64>) -> Option<f64> {
    let mass = shape.dot(&(&matrices.mass * shape));
    (mass > 0.0).then(|| shape.dot(&(&matrices.stiffness * shape)) / mass)
}

/// Signs a mode's shape so that its kind's tip displacement is positive.
fn sign_by_tip(structure: &BladeStructure<f64>, mode: &mut Mode) {
    if mode.shape[structure.tip_dof(mode.kind)] < 0.0 {
        mode.shape = -&mode.shape;
    }
}

/// Each mode's index among the modes of its kind, counted in the order given
/// (ascending frequency).
fn number_within_kinds(modes: &mut [Mode]) {
    let mut counters = [0usize; 4];
    for m in modes.iter_mut() {
        let slot = KINDS.iter().position(|k| *k == m.kind).unwrap();
        counters[slot] += 1;
        m.kind_index = counters[slot];
    }
}

/// Whether a mode's energy fractions leave its kind in doubt ([`ENERGY_MAJORITY`]).
pub(crate) fn energy_ambiguous(fractions: &[f64; 4]) -> bool {
    let mut sorted = *fractions;
    sorted.sort_by(|a, b| b.total_cmp(a));
    sorted[0] < ENERGY_MAJORITY * sorted[1]
}

/// How many of the lowest modes can decide which are kept: every mode up to twice the
/// count of the kept ones, and at least eight more. Labels above it name nothing a
/// problem uses, and matching only these keeps a refined mesh's thousands of modes out
/// of the assignment.
fn label_window(counts: &ModeCounts) -> usize {
    2 * (counts.axial + counts.lag + counts.flap + counts.torsion) + 8
}

/// Names the modes whose energy is ambiguous (`energy_ambiguous`), among the lowest
/// `window` of `modes` (all of this design's, ascending), after the modes of the start
/// design `reference` (all of them, ascending, on the same dofs): those modes are
/// assigned together to reference modes maximising the total modal assurance
/// criterion in `mass` (this design's), each takes the kind of its match, and every
/// mode's index within its kind is counted again in ascending frequency.
///
/// The assignment is joint (`crate::assignment`) because two modes that share a
/// veering each hold part of both namesakes: named one by one, both could take the
/// larger part's kind and a label would go missing. Matching against the file's own
/// design, never against the design evaluated before, keeps labels a function of the
/// design: the same in a sweep run in parallel, a resumed optimisation or a finite
/// difference.
pub fn label_against(modes: &mut [Mode], window: usize, reference: &[Mode], mass: &DMatrix<f64>) {
    let window = window.min(modes.len());
    let ambiguous: Vec<usize> = (0..window)
        .filter(|&i| energy_ambiguous(&modes[i].energy_fractions))
        .collect();
    if ambiguous.is_empty() {
        return;
    }
    let columns = &reference[..(2 * window).min(reference.len())];
    let mac: Vec<Vec<f64>> = ambiguous
        .iter()
        .map(|&i| {
            columns
                .iter()
                .map(|r| modal_assurance(&modes[i].shape, &r.shape, mass))
                .collect()
        })
        .collect();
    let assigned = crate::assignment::maximise(&mac);
    let mut runner_ups = Vec::with_capacity(assigned.len());
    for (row, &column) in assigned.iter().enumerate() {
        let Some(j) = column else {
            runner_ups.push(None);
            continue;
        };
        let namesake = &columns[j];
        let runner_up = (0..columns.len())
            .filter(|&c| c != j)
            .max_by(|&a, &b| mac[row][a].total_cmp(&mac[row][b]));
        runner_ups.push(runner_up);
        let (runner_up_mode, runner_up_mac) =
            runner_up.map_or((namesake, 0.0), |c| (&columns[c], mac[row][c]));
        let m = &mut modes[ambiguous[row]];
        m.kind = namesake.kind;
        m.matched = Some(StartMatch {
            kind: namesake.kind,
            kind_index: namesake.kind_index,
            mac: mac[row][j],
            runner_up: (runner_up_mode.kind, runner_up_mode.kind_index),
            runner_up_mac,
            ambiguous: mac[row][j] < MATCH_MAJORITY * runner_up_mac,
            partner: None,
        });
    }
    number_within_kinds(modes);
    // The partner is the mode matched to the runner-up where one was; else the mode
    // that now carries the runner-up's name, which energy alone named.
    for (row, runner_up) in runner_ups.into_iter().enumerate() {
        let Some(c) = runner_up else { continue };
        let partner = assigned
            .iter()
            .position(|&a| a == Some(c))
            .map(|r| ambiguous[r])
            .or_else(|| {
                let (kind, index) = (columns[c].kind, columns[c].kind_index);
                (0..window).find(|&i| modes[i].kind == kind && modes[i].kind_index == index)
            });
        if let Some(matched) = modes[ambiguous[row]].matched.as_mut() {
            matched.partner = partner;
        }
    }
}

/// The lowest `counts` modes of each kind, as indices in ascending frequency, and with
/// each kept mode whose name is a guess ([`StartMatch::ambiguous`]) the other member of
/// its mixture ([`StartMatch::partner`]).
///
/// Why the partner: where two modes veer, each is half of both namesakes and the name
/// passes from one to the other as the design moves through the veering. Keeping only
/// the named one would swap a mode of the basis for another there, and the response,
/// the hub loads and the objective would jump (4.8e-3 of the optimisation's objective,
/// where the axial 1 and lag 4 modes veer near 20.4/rev). With both kept the basis spans
/// the pair's plane on both sides, which moves continuously with the design.
pub(crate) fn select(all: &[Mode], counts: &ModeCounts) -> Result<Vec<usize>, ModesError> {
    let wanted = |kind: DofKind| wanted(counts, kind);
    let named = |m: &Mode| within_counts(m, counts);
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
    let partners: Vec<usize> = all
        .iter()
        .filter(|m| named(m))
        .filter_map(|m| m.matched.filter(|s| s.ambiguous)?.partner)
        .collect();
    Ok(all
        .iter()
        .enumerate()
        .filter(|(i, m)| named(m) || partners.contains(i))
        .map(|(i, _)| i)
        .collect())
}

/// Whether `m` is among the lowest `counts` modes of its kind.
fn within_counts(m: &Mode, counts: &ModeCounts) -> bool {
    m.kind_index <= wanted(counts, m.kind)
}

/// How many modes of `kind` the problem keeps.
fn wanted(counts: &ModeCounts, kind: DofKind) -> usize {
    match kind {
        DofKind::Axial => counts.axial,
        DofKind::Lag => counts.lag,
        DofKind::Flap => counts.flap,
        DofKind::Torsion => counts.torsion,
    }
}

/// Exact partial derivatives of the global matrices with respect to one property of one
/// element, through the stretched equilibrium (the tension moves with the mass).
pub fn matrix_derivatives(
    structure: &BladeStructure<f64>,
    element: usize,
    property: Property,
    rotation: f64,
) -> MatrixDerivatives {
    let matrices = structure.rotating_matrices(rotation);
    PlainElements::new(structure, rotation, &matrices).derivatives(element, property)
}

/// What the derivatives of the global matrices along every design variable share: the
/// structure, its stretched equilibrium and axial stiffness, and, once a variable moves
/// the equilibrium, each element's [`AxialTangent`] about it.
///
/// A design variable changes the matrices of its own element at a fixed state: by the
/// linearity of the Lagrangian in the element's moments, these are the element matrices
/// of the moments' derivatives, in plain numbers. It also moves the equilibrium. The
/// energy is quadratic in u (which is what lets the stretch be one linear solve), so the
/// axial force about q₀ is F_u = f_u − K_uu u₀ with K_uu independent of u, and
/// differentiating F_u(q₀) = 0 gives K_uu du₀ = ∂F_u/∂D at q₀: the force of the same
/// element derivative. Every element's matrices then change by its axial tangent times
/// du₀.
pub(crate) struct PlainElements<'a> {
    structure: &'a BladeStructure<f64>,
    rotation: f64,
    /// The stretched equilibrium q₀.
    equilibrium: DVector<f64>,
    /// The global axial dofs.
    axial: Vec<usize>,
    /// K_uu.
    axial_stiffness: DMatrix<f64>,
    /// Each element's axial tangent about q₀.
    axial_tangents: OnceLock<Vec<AxialTangent>>,
}

impl<'a> PlainElements<'a> {
    /// The shared data of `structure` at rotor speed `rotation`, whose matrices about its
    /// stretched equilibrium are `matrices`.
    pub(crate) fn new(
        structure: &'a BladeStructure<f64>,
        rotation: f64,
        matrices: &GlobalMatrices<f64>,
    ) -> Self {
        let axial = structure.axial_dofs();
        PlainElements {
            structure,
            rotation,
            equilibrium: matrices.equilibrium.clone(),
            axial_stiffness: matrices
                .stiffness
                .select_rows(&axial)
                .select_columns(&axial),
            axial,
            axial_tangents: OnceLock::new(),
        }
    }

    /// Derivative of the stretched equilibrium given the derivative of the seeded
    /// element's matrices about it: none when that leaves the axial force alone.
    fn equilibrium_derivative(
        &self,
        element: usize,
        stretched: &ElementMatrices<f64>,
    ) -> Option<DVector<f64>> {
        let mut rhs = DVector::zeros(self.axial.len());
        for (i, gi) in self.structure.dof_map(element).iter().enumerate() {
            if let Some(k) = gi.and_then(|g| self.axial.iter().position(|&a| a == g)) {
                rhs[k] += stretched.force[i];
            }
        }
        if rhs.iter().all(|x| *x == 0.0) {
            return None;
        }
        // The same solver as the stretch itself.
        let du0 = solve_dense(self.axial_stiffness.clone(), rhs);
        let mut dq0 = DVector::zeros(self.equilibrium.len());
        for (k, &i) in self.axial.iter().enumerate() {
            dq0[i] = du0[k];
        }
        Some(dq0)
    }

    /// [`matrix_derivatives`] with the shared data reused.
    pub(crate) fn derivatives(&self, element: usize, property: Property) -> MatrixDerivatives {
        let s = self.structure;
        let moments = s.seeded(element, property).elements[element]
            .moments()
            .derivative();
        let n = s.dofs();
        let mut sum = Assembly::zeros(n);
        let stretched = s.elements[element].matrices_with(
            &s.gather(element, &self.equilibrium),
            s.precone,
            self.rotation,
            &moments,
        );
        sum.add(&s.dof_map(element), &stretched);
        let equilibrium = self.equilibrium_derivative(element, &stretched);
        if let Some(dq0) = &equilibrium {
            let tangents = self.axial_tangents.get_or_init(|| {
                (0..s.elements.len())
                    .map(|e| {
                        s.elements[e].axial_tangent(
                            &s.gather(e, &self.equilibrium),
                            s.precone,
                            self.rotation,
                        )
                    })
                    .collect()
            });
            for (e, tangent) in tangents.iter().enumerate() {
                let dq = s.gather(e, dq0);
                if dq.iter().any(|x| *x != 0.0) {
                    sum.add(&s.dof_map(e), &tangent.along(&dq));
                }
            }
        }
        let d = sum.into_matrices(equilibrium.unwrap_or_else(|| DVector::zeros(n)));
        MatrixDerivatives {
            mass: d.mass,
            gyroscopic: d.gyroscopic,
            stiffness: d.stiffness,
            equilibrium: d.equilibrium,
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
///
/// The projections φⱼᵀ(dK − λᵢdM)φᵢ of every mode on every kept one, and the expansion
/// of the shape derivatives over all modes, are matrix products.
pub fn mode_derivatives(
    modes: &ModeSet,
    d: &MatrixDerivatives,
) -> Result<Vec<ModeDerivative>, ModesError> {
    let scale = modes.all.last().map_or(1.0, |m| m.eigenvalue.abs());
    let n = modes.matrices.mass.nrows();
    let all = DMatrix::from_fn(n, modes.all.len(), |i, j| modes.all[j].shape[i]);
    let kept = all.select_columns(&modes.kept);
    let mass_kept = &d.mass * &kept;
    let mut rhs = &d.stiffness * &kept;
    for (k, &i) in modes.kept.iter().enumerate() {
        rhs.column_mut(k)
            .axpy(-modes.all[i].eigenvalue, &mass_kept.column(k), 1.0);
    }
    let projections = all.transpose() * &rhs;
    let mut coefficients = DMatrix::zeros(modes.all.len(), modes.kept.len());
    for (k, &i) in modes.kept.iter().enumerate() {
        let mi = &modes.all[i];
        for (j, mj) in modes.all.iter().enumerate() {
            coefficients[(j, k)] = if j == i {
                -0.5 * kept.column(k).dot(&mass_kept.column(k))
            } else {
                let gap = mi.eigenvalue - mj.eigenvalue;
                if gap.abs() <= 1e-12 * scale {
                    return Err(ModesError::Repeated(i + 1, j + 1));
                }
                projections[(j, k)] / gap
            };
        }
    }
    let shapes = &all * coefficients;
    Ok(modes
        .kept
        .iter()
        .enumerate()
        .map(|(k, &i)| {
            let d_eigenvalue = projections[(i, k)];
            ModeDerivative {
                eigenvalue: d_eigenvalue,
                frequency: d_eigenvalue / (2.0 * modes.all[i].frequency_per_rev),
                shape: shapes.column(k).into_owned(),
            }
        })
        .collect())
}

/// One row of the modes table, as `rotoropt modes --json` prints it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ModeSummary {
    /// Position among the kept modes, 1-based, in ascending frequency.
    pub index: usize,
    /// Its kind: where its kinetic energy mostly is, or, without a clear majority, its
    /// start-design namesake's (`matched`).
    pub kind: DofKind,
    /// 1 for the lowest mode of its kind, …
    pub kind_index: usize,
    /// Natural frequency, /rev.
    pub frequency_per_rev: f64,
    /// Kinetic-energy fractions.
    pub energy: EnergyFractions,
    /// The start design's mode it is named after, where the energy did not decide.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub matched: Option<StartMatch>,
    /// Where the mode is kept beyond the problem's counts ([`ModeSet::partners`]): the
    /// name of the kept mode whose mixture it is the other member of.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kept_with: Option<String>,
}

impl ModeSummary {
    /// The mode's name as the modes table prints it: its kind and its place among the
    /// modes of that kind ("lag 2").
    pub fn name(&self) -> String {
        mode_name(self.kind, self.kind_index)
    }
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
    /// [`Mode::identity_warning`] for each kept mode that has one.
    pub fn identity_warnings(&self) -> Vec<String> {
        self.kept
            .iter()
            .filter_map(|&i| self.all[i].identity_warning())
            .collect()
    }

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
                    matched: m.matched,
                    kept_with: self.partners.contains(&i).then(|| {
                        self.kept
                            .iter()
                            .map(|&j| &self.all[j])
                            .find(|o| o.matched.and_then(|s| s.partner) == Some(i))
                            .map_or_else(String::new, |o| mode_name(o.kind, o.kind_index))
                    }),
                }
            })
            .collect()
    }
}

/// One curve of the fan diagram: a kept mode, labelled as at the design speed, followed
/// by its shape to every other speed.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FanCurve {
    /// The mode's kind at the design speed.
    pub kind: DofKind,
    /// Its index among modes of that kind at the design speed.
    pub kind_index: usize,
    /// Its frequency at each of [`FanDiagram::speeds`], in /rev of the design speed.
    pub frequencies: Vec<f64>,
}

/// Frequencies of the kept modes against rotor speed (the fan or Campbell diagram).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FanDiagram {
    /// Rotor speeds, fractions of the design speed, ascending; the design speed 1 among
    /// them.
    pub speeds: Vec<f64>,
    /// One curve per kept mode, in the order of the kept modes at the design speed.
    pub curves: Vec<FanCurve>,
}

/// The fan diagram's speed step, a fraction of the design speed.
pub(crate) const FAN_STEP: f64 = 0.02;

/// A step is halved, down to [`FAN_STEP`]/64, while some curve's shape at its end
/// resembles the one at its start by less than this modal assurance criterion: where
/// modes veer, the shapes change fast and a long step could take one mode for another.
pub(crate) const FAN_MAC: f64 = 0.9;

/// The modal assurance criterion of two shapes in the metric of `mass`:
/// (aᵀMb)²/((aᵀMa)(bᵀMb)), 1 for the same shape and 0 for M-orthogonal ones.
pub(crate) fn modal_assurance(a: &DVector<f64>, b: &DVector<f64>, mass: &DMatrix<f64>) -> f64 {
    let mb = mass * b;
    let ab = a.dot(&mb);
    ab * ab / (a.dot(&(mass * a)) * b.dot(&mb))
}

/// The fan diagram from rest to `top_speed` (a fraction of the design speed).
///
/// At rotor speed s the blade's stiffness is the same but its centrifugal and gyroscopic
/// terms scale with s² and s; frequencies come out in units of the design speed Ω, so
/// the n/rev lines are ω = n s. Each curve starts from a kept mode at the design speed,
/// labelled as [`rotating_modes`] labels it there, and is followed down to rest and up to
/// `top_speed` by shape: at each step the curves are assigned together to the modes at
/// the new speed, maximising the total modal assurance with their shapes at the last one
/// (`crate::assignment`), so a mode keeps its curve where frequencies cross or veer.
pub fn fan_diagram(
    structure: &BladeStructure<f64>,
    start: Option<&BladeStructure<f64>>,
    counts: &ModeCounts,
    top_speed: f64,
) -> Result<FanDiagram, ModesError> {
    let nominal = rotating_modes(structure, start, 1.0, counts)?;
    let kept: Vec<&Mode> = nominal.kept.iter().map(|&i| &nominal.all[i]).collect();
    let down = follow(structure, &kept, 0.0)?;
    let up = follow(structure, &kept, top_speed)?;
    let here = (1.0, kept.iter().map(|m| m.frequency_per_rev).collect());
    let points: Vec<(f64, Vec<f64>)> = down.into_iter().rev().chain([here]).chain(up).collect();
    Ok(FanDiagram {
        speeds: points.iter().map(|p| p.0).collect(),
        curves: kept
            .iter()
            .enumerate()
            .map(|(k, m)| FanCurve {
                kind: m.kind,
                kind_index: m.kind_index,
                frequencies: points.iter().map(|p| p.1[k]).collect(),
            })
            .collect(),
    })
}

/// The modes `start` (at the design speed) followed by shape to the speed `to`, in steps
/// of about [`FAN_STEP`]: each step's speed and the modes' frequencies there.
fn follow(
    structure: &BladeStructure<f64>,
    start: &[&Mode],
    to: f64,
) -> Result<Vec<(f64, Vec<f64>)>, ModesError> {
    let steps = ((to - 1.0).abs() / FAN_STEP).round().max(1.0) as usize;
    let mut shapes: Vec<DVector<f64>> = start.iter().map(|m| m.shape.clone()).collect();
    let mut speed = 1.0;
    let mut out = Vec::new();
    for k in 1..=steps {
        let next = 1.0 + (to - 1.0) * k as f64 / steps as f64;
        step(structure, &mut speed, &mut shapes, next, &mut out)?;
    }
    Ok(out)
}

/// One step of [`follow`] from `speed` to `next`, halved where the shapes change too
/// fast to be told apart ([`FAN_MAC`]).
fn step(
    structure: &BladeStructure<f64>,
    speed: &mut f64,
    shapes: &mut Vec<DVector<f64>>,
    next: f64,
    out: &mut Vec<(f64, Vec<f64>)>,
) -> Result<(), ModesError> {
    let matrices = structure.rotating_matrices(next);
    let all = free_vibration(structure, &matrices)?;
    let mac: Vec<Vec<f64>> = shapes
        .iter()
        .map(|s| {
            all.iter()
                .map(|m| modal_assurance(s, &m.shape, &matrices.mass))
                .collect()
        })
        .collect();
    let chosen: Vec<usize> = crate::assignment::maximise(&mac)
        .into_iter()
        .map(|c| c.expect("there are more modes than kept ones"))
        .collect();
    let worst = chosen
        .iter()
        .enumerate()
        .map(|(i, &j)| mac[i][j])
        .fold(1.0, f64::min);
    if worst < FAN_MAC && (next - *speed).abs() > FAN_STEP / 64.0 {
        let middle = 0.5 * (*speed + next);
        step(structure, speed, shapes, middle, out)?;
        return step(structure, speed, shapes, next, out);
    }
    *shapes = chosen.iter().map(|&j| all[j].shape.clone()).collect();
    *speed = next;
    out.push((
        next,
        chosen.iter().map(|&j| all[j].frequency_per_rev).collect(),
    ));
    Ok(())
}

/// `"torsion 1"`, as modes are named in reports and messages.
pub fn mode_name(kind: DofKind, index: usize) -> String {
    format!("{kind} {index}")
}
