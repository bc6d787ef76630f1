//! The 15-degree-of-freedom moderate-deflection beam element.
//!
//! Degrees of freedom, in element order:
//!
//! | index | dof | where |
//! |---|---|---|
//! | 0..=5 | u, v, v′, w, w′, φ | inboard node (ξ = 0) |
//! | 6, 7 | u | interior nodes ξ = 1/3, 2/3 |
//! | 8 | φ | interior node ξ = 1/2 |
//! | 9..=14 | u, v, v′, w, w′, φ | outboard node (ξ = 1) |
//!
//! u is cubic Lagrange on 4 nodes, v and w are Hermite cubics, φ is quadratic Lagrange
//! on 3 nodes. The element matrices are not hand-derived: the Lagrangian density of the
//! section (kinetic minus strain energy per unit length, [`kinetic_density`] − [`strain_density`]) is
//! written once, generic over the number type, and its exact gradient and Hessian with
//! respect to the sixteen section fields come from hyper-dual numbers. That keeps the
//! mass, gyroscopic and stiffness matrices, the nonlinear forces of the response and
//! every design derivative consistent with one energy expression.

use crate::lanes::Kinematic;
use nalgebra::{SMatrix, SVector};
use num_dual::{Dual2Vec, Dual64, DualNum, hessian};

/// Number of degrees of freedom of one beam element.
pub(crate) const ELEMENT_DOFS: usize = 15;

/// Number of section fields the Lagrangian density depends on.
pub(crate) const FIELDS: usize = 16;

/// Number of variables the density is differentiated in: the fields, then the pitch and
/// the pitch rate (through which the controls act on the structure).
pub(crate) const VARS: usize = 18;

/// Index of the pitch among the [`VARS`] variables.
pub(crate) const PITCH: usize = 16;

/// Index of the pitch rate among the [`VARS`] variables.
pub(crate) const PITCH_RATE: usize = 17;

/// Section displacement fields, in the order of the density's arguments.
pub(crate) mod field {
    /// Axial displacement u.
    pub(crate) const U: usize = 0;
    /// Axial strain u′.
    pub(crate) const U1: usize = 1;
    /// Lag displacement v (positive towards the leading edge).
    pub(crate) const V: usize = 2;
    /// Lag slope v′.
    pub(crate) const V1: usize = 3;
    /// Lag curvature v″.
    pub(crate) const V2: usize = 4;
    /// Flap displacement w (positive up).
    pub(crate) const W: usize = 5;
    /// Flap slope w′.
    pub(crate) const W1: usize = 6;
    /// Flap curvature w″.
    pub(crate) const W2: usize = 7;
    /// Elastic twist φ (positive nose up).
    pub(crate) const PHI: usize = 8;
    /// Twist rate φ′.
    pub(crate) const PHI1: usize = 9;
    /// First rate field: u̇, then v̇, v̇′, ẇ, ẇ′, φ̇.
    pub(crate) const RATE0: usize = 10;
    /// Displacement fields that have a rate field, in rate order.
    pub(crate) const WITH_RATE: [usize; 6] = [U, V, V1, W, W1, PHI];
}

pub(crate) use kinematics::*;
pub(crate) use quadratic::{QuadraticDensity, TURNING_AND_TRANSLATION, add_quadratic_hessian};
pub(crate) use section::Section;
pub(crate) use section::{MassMoments, Station, StiffnessMoments};

mod kinematics;
mod quadratic;
mod section;

/// Strain energy per unit length of a section (moderate deflection, Hodges–Dowell).
///
/// With ε₀ = u′ + (v′² + w′²)/2, κ_ζ = v″cos θ₁ + w″sin θ₁ (lag) and κ_η = −v″sin θ₁ +
/// w″cos θ₁ (flap), θ₁ = θ + φ:
/// U = ½[EA ε₀² − 2EA e_A ε₀ κ_ζ + EA k_A² ε₀ (2θ′φ′ + φ′²) + EI_z κ_ζ² + EI_y κ_η² + GJ φ′²].
/// The centrifugal tension enters through ε₀ at the stretched equilibrium: EA ε₀ is the
/// tension T, so T(v′² + w′²)/2 and the tension–torsion term T k_A² φ′²/2 come out of
/// the same expression, and the tension is what the blade's own mass produces.
pub(crate) fn strain_density<S: DualNum<Primitive = f64> + Copy>(
    f: &[S; FIELDS],
    stiffness: &StiffnessMoments<S>,
    station: &Station<S>,
) -> S {
    use field::*;
    let theta = station.pitch + f[PHI];
    let (s1, c1) = (theta.sin(), theta.cos());
    let eps = f[U1] + (f[V1] * f[V1] + f[W1] * f[W1]) * 0.5;
    let kappa_lag = f[V2] * c1 + f[W2] * s1;
    let kappa_flap = -f[V2] * s1 + f[W2] * c1;
    let k = stiffness;
    (k.axial * eps * eps - k.axial_offset * eps * kappa_lag * 2.0
        + k.axial_polar * eps * (station.twist_rate * f[PHI1] * 2.0 + f[PHI1] * f[PHI1])
        + k.lag * kappa_lag * kappa_lag
        + k.flap * kappa_flap * kappa_flap
        + k.torsion * f[PHI1] * f[PHI1])
        * 0.5
}

/// The strain energy's gradient in the fields, in closed form: through the axial strain
/// ε, the two curvatures and the twist rate, whose derivatives are short.
pub(crate) fn strain_gradient<S: DualNum<Primitive = f64> + Copy>(
    f: &[S; FIELDS],
    section: &Section<S>,
    station: &Station<S>,
) -> [S; FIELDS] {
    use field::*;
    let theta = station.pitch + f[PHI];
    let (s1, c1) = (theta.sin(), theta.cos());
    let eps = f[U1] + (f[V1] * f[V1] + f[W1] * f[W1]) * 0.5;
    let kappa_lag = f[V2] * c1 + f[W2] * s1;
    let kappa_flap = -f[V2] * s1 + f[W2] * c1;
    let ea = section.ea;
    let ka2 = ea * section.k_a * section.k_a;
    let twist = station.twist_rate * f[PHI1] * 2.0 + f[PHI1] * f[PHI1];
    // ∂U/∂ε, ∂U/∂κ_lag, ∂U/∂κ_flap, ∂U/∂φ′.
    let normal = ea * eps - ea * section.tension_offset * kappa_lag + ka2 * twist * 0.5;
    let lag = section.ei_lag * kappa_lag - ea * section.tension_offset * eps;
    let flap = section.ei_flap * kappa_flap;
    let mut g = [S::zero(); FIELDS];
    g[U1] = normal;
    g[V1] = normal * f[V1];
    g[W1] = normal * f[W1];
    g[V2] = lag * c1 - flap * s1;
    g[W2] = lag * s1 + flap * c1;
    // ∂κ_lag/∂θ = κ_flap, ∂κ_flap/∂θ = −κ_lag.
    g[PHI] = lag * kappa_flap - flap * kappa_lag;
    g[PHI1] = ka2 * eps * (station.twist_rate + f[PHI1]) + section.gj * f[PHI1];
    g
}

/// Gradient and Hessian of a density with respect to the [`VARS`] variables.
pub(crate) struct DensityDerivatives<T> {
    /// ∂L/∂(f, θ, θ̇).
    pub gradient: SVector<T, VARS>,
    /// ∂²L/∂(f, θ, θ̇)².
    pub hessian: SMatrix<T, VARS, VARS>,
}

/// The variables the kinetic energy (and the air's apparent mass) depends on: the
/// displacements, slopes and twist, their rates, the pitch and the pitch rate.
pub(crate) const KINETIC_VARIABLES: [usize; 14] = {
    use field::*;
    [
        U,
        V,
        W,
        V1,
        W1,
        PHI,
        RATE0,
        RATE0 + 1,
        RATE0 + 2,
        RATE0 + 3,
        RATE0 + 4,
        RATE0 + 5,
        PITCH,
        PITCH_RATE,
    ]
};

/// The variables the strain energy depends on.
pub(crate) const STRAIN_VARIABLES: [usize; 8] = {
    use field::*;
    [U1, V1, V2, W1, W2, PHI, PHI1, PITCH]
};

/// Hyper-dual numbers over N variables, with `T` inside.
pub(crate) type HyperN<T, const N: usize> = Dual2Vec<T, nalgebra::Const<N>>;

/// Dual numbers over N variables, with `T` inside.
pub(crate) type DualN<T, const N: usize> = num_dual::DualVec<T, nalgebra::Const<N>>;

/// A part of the Lagrangian density of a section, written once and evaluated in any
/// number type: plain values, dual numbers for gradients, hyper-dual numbers for
/// Hessians. `T` is the type of its properties (f64, or a dual number carrying a design
/// derivative); `lift` embeds them in the evaluation type.
///
/// Each part names the variables (indices among the [`VARS`]) it depends on, so that it
/// is differentiated only in those: the hyper-dual numbers' size grows as the square of
/// the variable count, and copying them is what dominates the cost.
pub(crate) trait Density<T, const N: usize> {
    /// The variables the part depends on.
    const SLOTS: [usize; N];
    /// The part's value per unit span (or of a point mass).
    fn eval<S: DualNum<Primitive = f64> + Copy>(
        &self,
        f: &[S; FIELDS],
        station: &Station<S>,
        lift: fn(T) -> S,
    ) -> S;
}

/// The blade's kinetic energy density.
pub(crate) struct Kinetic<T>(pub MassMoments<T>);

impl<T: DualNum<Primitive = f64> + Copy> Density<T, 14> for Kinetic<T> {
    const SLOTS: [usize; 14] = KINETIC_VARIABLES;
    fn eval<S: DualNum<Primitive = f64> + Copy>(
        &self,
        f: &[S; FIELDS],
        station: &Station<S>,
        lift: fn(T) -> S,
    ) -> S {
        kinetic_density(f, &self.0.map(lift), station)
    }
}

/// The blade's strain energy density.
pub(crate) struct Strain<T>(pub StiffnessMoments<T>);

impl<T: DualNum<Primitive = f64> + Copy> Density<T, 8> for Strain<T> {
    const SLOTS: [usize; 8] = STRAIN_VARIABLES;
    fn eval<S: DualNum<Primitive = f64> + Copy>(
        &self,
        f: &[S; FIELDS],
        station: &Station<S>,
        lift: fn(T) -> S,
    ) -> S {
        strain_density(f, &self.0.map(lift), station)
    }
}

impl<T: DualNum<Primitive = f64> + Copy> Strain<T> {
    /// Adds `scale` times the exact gradient and Hessian of the strain energy
    /// ([`strain_density`]) to `out`, in closed form: the energy is a low-order
    /// polynomial in four strain measures q = (ε, κ_lag, κ_flap, φ′), so its Hessian is
    /// Jᵀ(∂²U/∂q²)J + Σ (∂U/∂q)∇²q, with J the measures' short gradients and ∇²q their
    /// few second derivatives (ε's in v′ and w′, the curvatures' in the curvatures and
    /// θ₁ = θ + φ). The same numbers as [`add_hessian`] on the density (a unit test holds
    /// them to round-off) at a fraction of the cost: this runs at every point of every
    /// Newton Jacobian.
    pub(crate) fn add_hessian(
        &self,
        out: &mut DensityDerivatives<T>,
        f: &[T; FIELDS],
        station: &Station<T>,
        scale: f64,
    ) {
        use field::*;
        let k = &self.0;
        let theta = station.pitch + f[PHI];
        let (s1, c1) = (theta.sin(), theta.cos());
        let eps = f[U1] + (f[V1] * f[V1] + f[W1] * f[W1]) * 0.5;
        let kappa_lag = f[V2] * c1 + f[W2] * s1;
        let kappa_flap = -f[V2] * s1 + f[W2] * c1;
        let twist = station.twist_rate * f[PHI1] * 2.0 + f[PHI1] * f[PHI1];
        let twist_slope = (station.twist_rate + f[PHI1]) * 2.0;
        // ∂U/∂q.
        let u_eps = k.axial * eps - k.axial_offset * kappa_lag + k.axial_polar * twist * 0.5;
        let u_lag = k.lag * kappa_lag - k.axial_offset * eps;
        let u_flap = k.flap * kappa_flap;
        let u_phi1 = k.axial_polar * eps * twist_slope * 0.5 + k.torsion * f[PHI1];
        // ∂²U/∂q², symmetric: (ε, κ_lag, κ_flap, φ′).
        let zero = T::zero();
        let hq = [
            [
                k.axial,
                -k.axial_offset,
                zero,
                k.axial_polar * twist_slope * 0.5,
            ],
            [-k.axial_offset, k.lag, zero, zero],
            [zero, zero, k.flap, zero],
            [
                k.axial_polar * twist_slope * 0.5,
                zero,
                zero,
                k.axial_polar * eps + k.torsion,
            ],
        ];
        // The measures' gradients in the slots, [U1, V1, V2, W1, W2, PHI, PHI1, PITCH]
        // (θ₁ moves with φ and the pitch alike).
        let slots = STRAIN_VARIABLES;
        let one = T::one();
        let j: [[T; 8]; 4] = [
            [one, f[V1], zero, f[W1], zero, zero, zero, zero],
            [zero, zero, c1, zero, s1, kappa_flap, zero, kappa_flap],
            [zero, zero, -s1, zero, c1, -kappa_lag, zero, -kappa_lag],
            [zero, zero, zero, zero, zero, zero, one, zero],
        ];
        let uq = [u_eps, u_lag, u_flap, u_phi1];
        for a in 0..8 {
            let g = (0..4).fold(zero, |acc, q| acc + uq[q] * j[q][a]);
            out.gradient[slots[a]] += g * scale;
            let hj: [T; 4] =
                std::array::from_fn(|q| (0..4).fold(zero, |acc, r| acc + hq[q][r] * j[r][a]));
            for b in 0..8 {
                let h = (0..4).fold(zero, |acc, q| acc + j[q][b] * hj[q]);
                out.hessian[(slots[a], slots[b])] += h * scale;
            }
        }
        // Σ (∂U/∂q)∇²q: ε's in v′ and w′, the curvatures' in (v″, w″, θ₁).
        let mut add = |a: usize, b: usize, v: T| {
            out.hessian[(slots[a], slots[b])] += v * scale;
        };
        add(1, 1, u_eps);
        add(3, 3, u_eps);
        // ∂²κ_lag: (v″, θ₁) −s, (w″, θ₁) c, (θ₁, θ₁) −κ_lag; ∂²κ_flap: −c, −s, −κ_flap.
        let v2_theta = -u_lag * s1 - u_flap * c1;
        let w2_theta = u_lag * c1 - u_flap * s1;
        let theta_theta = -u_lag * kappa_lag - u_flap * kappa_flap;
        for t in [5, 7] {
            add(2, t, v2_theta);
            add(t, 2, v2_theta);
            add(4, t, w2_theta);
            add(t, 4, w2_theta);
            for t2 in [5, 7] {
                add(t, t2, theta_theta);
            }
        }
    }
}

/// The rotational springs of root hinges, ½(k_ζ v′² + k_β w′²) at the root node (taken
/// like a strain energy).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct HingeSpring {
    /// Lag spring k_ζ.
    pub lag: f64,
    /// Flap spring k_β.
    pub flap: f64,
}

impl<T: DualNum<Primitive = f64> + Copy> Density<T, 2> for HingeSpring {
    const SLOTS: [usize; 2] = [field::V1, field::W1];
    fn eval<S: DualNum<Primitive = f64> + Copy>(
        &self,
        f: &[S; FIELDS],
        _station: &Station<S>,
        _lift: fn(T) -> S,
    ) -> S {
        (f[field::V1] * f[field::V1] * self.lag + f[field::W1] * f[field::W1] * self.flap) * 0.5
    }
}

/// The value of one of the [`VARS`] variables: a field, the pitch or the pitch rate.
fn variable_value<T: Copy>(f: &[T; FIELDS], station: &Station<T>, slot: usize) -> T {
    match slot {
        PITCH => station.pitch,
        PITCH_RATE => station.pitch_rate,
        i => f[i],
    }
}

/// The variables of a density as evaluation-type numbers: the ones in `slots` from `seed`,
/// the rest constant.
fn density_inputs<T, S, const N: usize>(
    f: &[T; FIELDS],
    station: &Station<T>,
    slots: &[usize; N],
    seed: impl Fn(usize) -> S,
    lift: fn(T) -> S,
) -> ([S; FIELDS], Station<S>)
where
    T: DualNum<Primitive = f64> + Copy,
    S: DualNum<Primitive = f64> + Copy,
{
    let value_of = |slot: usize| variable_value(f, station, slot);
    let pick = |slot: usize| {
        slots
            .iter()
            .position(|&s| s == slot)
            .map_or_else(|| lift(value_of(slot)), &seed)
    };
    let fields: [S; FIELDS] = std::array::from_fn(pick);
    let st = Station {
        x: station.x,
        pitch: pick(PITCH),
        pitch_rate: pick(PITCH_RATE),
        twist_rate: lift(station.twist_rate),
        precone: station.precone,
        rotation: station.rotation,
    };
    (fields, st)
}

/// The fields and station in first-order dual numbers, one derivative direction along
/// each variable of `slots`, the rest constant.
fn dual_inputs<T, const N: usize>(
    f: &[T; FIELDS],
    station: &Station<T>,
    slots: &[usize; N],
) -> ([DualN<T, N>; FIELDS], Station<DualN<T, N>>)
where
    T: DualNum<Primitive = f64> + Copy,
{
    let seed = |k: usize| {
        let mut d = DualN::<T, N>::from_re(variable_value(f, station, slots[k]));
        d.eps = num_dual::Derivative::derivative_generic(nalgebra::Const::<N>, nalgebra::U1, k);
        d
    };
    density_inputs(f, station, slots, seed, DualN::from_re)
}

/// Adds `scale` times the exact gradient and Hessian of `density` to `out`.
pub(crate) fn add_hessian<T, D, const N: usize>(
    out: &mut DensityDerivatives<T>,
    f: &[T; FIELDS],
    station: &Station<T>,
    density: &D,
    scale: f64,
) where
    T: DualNum<Primitive = f64> + Copy,
    D: Density<T, N>,
{
    let slots = D::SLOTS;
    let value_of = |slot: usize| variable_value(f, station, slot);
    let x = SVector::<T, N>::from_fn(|k, _| value_of(slots[k]));
    let (_, gradient, hessian) = hessian(
        |v: SVector<HyperN<T, N>, N>| {
            let (fields, st) = density_inputs(f, station, &slots, |k| v[k], HyperN::from_re);
            density.eval(&fields, &st, HyperN::from_re)
        },
        &x,
    );
    for a in 0..N {
        out.gradient[slots[a]] += gradient[a] * scale;
        for b in 0..N {
            out.hessian[(slots[a], slots[b])] += hessian[(a, b)] * scale;
        }
    }
}

/// Adds `scale` times the exact gradient of `density` to `out` (first-order dual
/// numbers: far cheaper than the Hessian, for residuals alone).
pub(crate) fn add_gradient<T, D, const N: usize>(
    out: &mut SVector<T, VARS>,
    f: &[T; FIELDS],
    station: &Station<T>,
    density: &D,
    scale: f64,
) where
    T: DualNum<Primitive = f64> + Copy,
    D: Density<T, N>,
{
    let slots = D::SLOTS;
    let (fields, st) = dual_inputs(f, station, &slots);
    let value = density.eval(&fields, &st, DualN::from_re);
    if let Some(eps) = value.eps.0.as_ref() {
        for a in 0..N {
            out[slots[a]] += eps[a] * scale;
        }
    }
}

impl<T: DualNum<Primitive = f64> + Copy> DensityDerivatives<T> {
    /// All zero.
    pub(crate) fn zeros() -> Self {
        DensityDerivatives {
            gradient: SVector::from_element(T::zero()),
            hessian: SMatrix::from_element(T::zero()),
        }
    }
}

/// The kinetic energy of the section's rotation about its c.g. with the bending slopes
/// left out of its orientation (so turned by the pitch and the twist alone): the
/// torsional inertia and the propeller moment without the bending rotary inertia. Its
/// moments are the radii of gyration's parts alone (chordwise m k_m2², flapwise m k_m1²).
pub(crate) struct TorsionalKinetic<T>(pub MassMoments<T>);

impl<T: DualNum<Primitive = f64> + Copy> Density<T, 14> for TorsionalKinetic<T> {
    const SLOTS: [usize; 14] = KINETIC_VARIABLES;
    fn eval<S: DualNum<Primitive = f64> + Copy>(
        &self,
        f: &[S; FIELDS],
        station: &Station<S>,
        lift: fn(T) -> S,
    ) -> S {
        kinetic_density(&untilted(f), &self.0.map(lift), station)
    }
}

/// A part of a structural section's Lagrangian density, by what it is linear in.
#[derive(Debug, Clone, Copy)]
enum Part<T> {
    /// The kinetic energy (taken with +).
    Kinetic(MassMoments<T>),
    /// The kinetic energy without bending rotary inertia ([`TorsionalKinetic`], +).
    Torsional(MassMoments<T>),
    /// The strain energy (taken with −).
    Strain(StiffnessMoments<T>),
}

impl<T: DualNum<Primitive = f64> + Copy> Part<T> {
    /// Adds the part's gradient and Hessian to `out`.
    fn add_to(&self, out: &mut DensityDerivatives<T>, f: &[T; FIELDS], station: &Station<T>) {
        match self {
            Part::Kinetic(m) => add_hessian(out, f, station, &Kinetic(*m), 1.0),
            Part::Torsional(m) => add_hessian(out, f, station, &TorsionalKinetic(*m), 1.0),
            Part::Strain(k) => add_hessian(out, f, station, &Strain(*k), -1.0),
        }
    }

    /// Whether the part depends on the variable `slot`.
    fn depends_on(&self, slot: usize) -> bool {
        match self {
            Part::Kinetic(_) | Part::Torsional(_) => KINETIC_VARIABLES.contains(&slot),
            Part::Strain(_) => STRAIN_VARIABLES.contains(&slot),
        }
    }

    /// The part in another number type.
    fn map<S: Copy>(&self, f: impl Fn(T) -> S) -> Part<S> {
        match self {
            Part::Kinetic(m) => Part::Kinetic(m.map(f)),
            Part::Torsional(m) => Part::Torsional(m.map(f)),
            Part::Strain(k) => Part::Strain(k.map(f)),
        }
    }
}

/// What an element's Lagrangian is linear in: the mass and stiffness moments of its
/// section and the mass moments of its point mass. A part left out (`None`) contributes
/// nothing.
///
/// By the linearity, the derivative of the element matrices along a design change at a
/// fixed state is the element matrices with the moments' derivatives in place of the
/// moments ([`ElementMoments::derivative`], [`ElementModel::matrices_with`]): exact, and
/// in plain numbers.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ElementMoments<T> {
    /// Mass moments of the section.
    pub section: Option<MassMoments<T>>,
    /// Stiffness moments of the section.
    pub stiffness: Option<StiffnessMoments<T>>,
    /// Mass moments of the point mass.
    pub point: Option<MassMoments<T>>,
    /// Without bending rotary inertia: the section's radii of gyration's parts of its
    /// mass moments, taken in the [`TorsionalKinetic`] energy (and left out of `section`).
    pub torsional: Option<MassMoments<T>>,
}

impl ElementMoments<f64> {
    /// The same moments with each part that is all zero left out, so that it costs nothing.
    pub(crate) fn without_zeros(self) -> Self {
        ElementMoments {
            section: self.section.filter(|m| *m != m.map(|_| 0.0)),
            stiffness: self.stiffness.filter(|k| *k != k.map(|_| 0.0)),
            point: self.point.filter(|m| *m != m.map(|_| 0.0)),
            torsional: self.torsional.filter(|m| *m != m.map(|_| 0.0)),
        }
    }
}

impl ElementMoments<Dual64> {
    /// The moments' derivative parts (the parts that do not change left out).
    pub(crate) fn derivative(&self) -> ElementMoments<f64> {
        let eps = |x: Dual64| x.eps;
        ElementMoments {
            section: self.section.map(|m| m.map(eps)),
            stiffness: self.stiffness.map(|k| k.map(eps)),
            point: self.point.map(|m| m.map(eps)),
            torsional: self.torsional.map(|m| m.map(eps)),
        }
        .without_zeros()
    }
}

/// The fields the axial dofs enter: u and u′.
pub(crate) const AXIAL_FIELDS: [usize; 2] = [field::U, field::U1];

/// How an element's matrices about a state change with its axial dofs: at each
/// quadrature point, the derivatives of the density's gradient and Hessian with respect
/// to the fields the axial dofs enter ([`AXIAL_FIELDS`]). Computed once, they give the
/// change along any move of the axial dofs (what the stretched equilibrium does when a
/// design variable changes the centrifugal load) by products.
pub(crate) struct AxialTangent {
    /// Per point: shape matrix, weight, and the derivatives along each axial field.
    points: Vec<(
        SMatrix<f64, 10, ELEMENT_DOFS>,
        f64,
        [DensityDerivatives<f64>; AXIAL_FIELDS.len()],
    )>,
}

impl AxialTangent {
    /// The derivative of the element matrices along the change `dq` of the element's dofs,
    /// which must move its axial dofs alone.
    pub(crate) fn along(&self, dq: &[f64; ELEMENT_DOFS]) -> ElementMatrices<f64> {
        let mut out = ElementMatrices::zeros();
        for (b, weight, along) in &self.points {
            let df = fields_at(b, dq, &[0.0; ELEMENT_DOFS]);
            debug_assert!(
                (0..10).all(|r| AXIAL_FIELDS.contains(&r) || df[r] == 0.0),
                "a change of more than the axial dofs"
            );
            let mut d = DensityDerivatives::zeros();
            for (k, &slot) in AXIAL_FIELDS.iter().enumerate() {
                d.gradient += along[k].gradient * df[slot];
                d.hessian += along[k].hessian * df[slot];
            }
            accumulate(&mut out, b, &d, *weight);
        }
        out
    }
}

/// Shape-function matrix of the element at local coordinate ξ ∈ [0, 1]: rows are the
/// ten displacement fields (u, u′, v, v′, v″, w, w′, w″, φ, φ′), columns the fifteen
/// element dofs. Rates use the same rows for u, v, v′, w, w′, φ.
pub(crate) fn shape_matrix(xi: f64, length: f64) -> SMatrix<f64, 10, ELEMENT_DOFS> {
    use field::*;
    let l = length;
    let mut b = SMatrix::<f64, 10, ELEMENT_DOFS>::zeros();
    // Cubic Lagrange for u on ξ = 0, 1/3, 2/3, 1.
    let nodes = [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0];
    let u_cols = [0, 6, 7, 9];
    for (k, &col) in u_cols.iter().enumerate() {
        let (value, slope) = lagrange(&nodes, k, xi);
        b[(U, col)] = value;
        b[(U1, col)] = slope / l;
    }
    // Hermite cubics for v and w: (value, slope) at each end.
    let h = [
        1.0 - 3.0 * xi * xi + 2.0 * xi.powi(3),
        l * (xi - 2.0 * xi * xi + xi.powi(3)),
        3.0 * xi * xi - 2.0 * xi.powi(3),
        l * (-xi * xi + xi.powi(3)),
    ];
    let h1 = [
        (-6.0 * xi + 6.0 * xi * xi) / l,
        1.0 - 4.0 * xi + 3.0 * xi * xi,
        (6.0 * xi - 6.0 * xi * xi) / l,
        -2.0 * xi + 3.0 * xi * xi,
    ];
    let h2 = [
        (-6.0 + 12.0 * xi) / (l * l),
        (-4.0 + 6.0 * xi) / l,
        (6.0 - 12.0 * xi) / (l * l),
        (-2.0 + 6.0 * xi) / l,
    ];
    for (rows, cols) in [([V, V1, V2], [1, 2, 10, 11]), ([W, W1, W2], [3, 4, 12, 13])] {
        for k in 0..4 {
            b[(rows[0], cols[k])] = h[k];
            b[(rows[1], cols[k])] = h1[k];
            b[(rows[2], cols[k])] = h2[k];
        }
    }
    // Quadratic Lagrange for φ on ξ = 0, 1/2, 1.
    let phi_nodes = [0.0, 0.5, 1.0];
    for (k, &col) in [5, 8, 14].iter().enumerate() {
        let (value, slope) = lagrange(&phi_nodes, k, xi);
        b[(PHI, col)] = value;
        b[(PHI1, col)] = slope / l;
    }
    b
}

/// Value and derivative at ξ of the k-th Lagrange polynomial on `nodes`.
pub(crate) fn lagrange(nodes: &[f64], k: usize, xi: f64) -> (f64, f64) {
    let mut value = 1.0;
    let mut slope = 0.0;
    for (j, &xj) in nodes.iter().enumerate() {
        if j == k {
            continue;
        }
        let d = nodes[k] - xj;
        slope = slope * (xi - xj) / d + value / d;
        value *= (xi - xj) / d;
    }
    (value, slope)
}

/// Full field vector (displacements and rates) at ξ from element dofs and their rates.
pub(crate) fn fields_at<T: DualNum<Primitive = f64> + Copy>(
    b: &SMatrix<f64, 10, ELEMENT_DOFS>,
    q: &[T; ELEMENT_DOFS],
    qdot: &[T; ELEMENT_DOFS],
) -> [T; FIELDS] {
    let mut f = [T::zero(); FIELDS];
    for row in 0..10 {
        let mut sum = T::zero();
        for col in 0..ELEMENT_DOFS {
            let coefficient = b[(row, col)];
            if coefficient != 0.0 {
                sum += q[col] * coefficient;
            }
        }
        f[row] = sum;
    }
    for (k, &row) in field::WITH_RATE.iter().enumerate() {
        let mut sum = T::zero();
        for col in 0..ELEMENT_DOFS {
            let coefficient = b[(row, col)];
            if coefficient != 0.0 {
                sum += qdot[col] * coefficient;
            }
        }
        f[field::RATE0 + k] = sum;
    }
    f
}

/// The spatial quadrature of the element: four Gauss points integrate polynomials of
/// degree 7 exactly, which covers the degree-6 products of the element's shape functions
/// with each other and with the quadratic tension of a uniform element; only built-in
/// twist (through the sine and cosine of the pitch) is integrated approximately.
pub(crate) fn gauss_points() -> &'static [(f64, f64)] {
    static RULE: std::sync::OnceLock<Vec<(f64, f64)>> = std::sync::OnceLock::new();
    RULE.get_or_init(|| crate::quadrature::gauss_legendre(4))
}

/// The shape-matrix rows of the ten displacement fields.
pub(crate) const DISPLACEMENT_ROWS: [usize; 10] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9];

/// The nonzero entries of one column of a shape matrix among some of its rows, as
/// (position among those rows, entry), in ascending order.
#[derive(Clone, Copy)]
struct Entries {
    len: usize,
    at: [(usize, f64); 10],
}

impl Entries {
    fn of(b: &SMatrix<f64, 10, ELEMENT_DOFS>, col: usize, rows: &[usize]) -> Self {
        let mut out = Entries {
            len: 0,
            at: [(0, 0.0); 10],
        };
        for (k, &row) in rows.iter().enumerate() {
            if b[(row, col)] != 0.0 {
                out.at[out.len] = (k, b[(row, col)]);
                out.len += 1;
            }
        }
        out
    }

    fn get(&self) -> &[(usize, f64)] {
        &self.at[..self.len]
    }
}

/// Contributions of a density's derivatives at one point to the element matrices, with
/// weight `weight` (quadrature weight × length, or 1 for a point mass).
///
/// With L the Lagrangian, Lagrange's equations give M q̈ + (S − Sᵀ) q̇ + K q = ∂L/∂q
/// about the expansion state, where M = ∂²L/∂q̇², S = ∂²L/∂q̇∂q, K = −∂²L/∂q².
pub(crate) fn accumulate<T: DualNum<Primitive = f64> + Copy>(
    matrices: &mut ElementMatrices<T>,
    b: &SMatrix<f64, 10, ELEMENT_DOFS>,
    d: &DensityDerivatives<T>,
    weight: f64,
) {
    // Each column of B has two or three entries: the products run over those alone, in
    // ascending row order (the sums are the dense ones less their zero terms).
    let displacement: [Entries; ELEMENT_DOFS] =
        std::array::from_fn(|col| Entries::of(b, col, &DISPLACEMENT_ROWS));
    let rate: [Entries; ELEMENT_DOFS] =
        std::array::from_fn(|col| Entries::of(b, col, &field::WITH_RATE));
    // H B with the displacement rows of B, and with its rate rows (those needed below).
    let mut hb_disp = [[T::zero(); ELEMENT_DOFS]; FIELDS];
    for (i, row) in hb_disp.iter_mut().enumerate() {
        for (slot, entries) in row.iter_mut().zip(&displacement) {
            let mut sum = T::zero();
            for &(r, coefficient) in entries.get() {
                sum += d.hessian[(i, r)] * coefficient;
            }
            *slot = sum;
        }
    }
    let mut hb_rate = [[T::zero(); ELEMENT_DOFS]; 6];
    for (kk, row) in hb_rate.iter_mut().enumerate() {
        for (slot, entries) in row.iter_mut().zip(&rate) {
            let mut sum = T::zero();
            for &(k, coefficient) in entries.get() {
                sum += d.hessian[(field::RATE0 + kk, field::RATE0 + k)] * coefficient;
            }
            *slot = sum;
        }
    }
    for row in 0..ELEMENT_DOFS {
        for col in 0..ELEMENT_DOFS {
            let mut k = T::zero();
            let mut s = T::zero();
            let mut m = T::zero();
            for &(r, coefficient) in displacement[row].get() {
                k += hb_disp[r][col] * coefficient;
            }
            for &(kk, coefficient) in rate[row].get() {
                s += hb_disp[field::RATE0 + kk][col] * coefficient;
                m += hb_rate[kk][col] * coefficient;
            }
            matrices.stiffness[(row, col)] -= k * weight;
            matrices.coupling[(row, col)] += s * weight;
            matrices.mass[(row, col)] += m * weight;
        }
        let mut g = T::zero();
        for &(r, coefficient) in displacement[row].get() {
            g += d.gradient[r] * coefficient;
        }
        matrices.force[row] += g * weight;
    }
}

/// Element matrices about an expansion state.
#[derive(Debug, Clone)]
pub(crate) struct ElementMatrices<T> {
    /// Mass matrix ∂²L/∂q̇².
    pub mass: SMatrix<T, ELEMENT_DOFS, ELEMENT_DOFS>,
    /// Velocity–displacement coupling S = ∂²L/∂q̇∂q; the gyroscopic (Coriolis) matrix is
    /// S − Sᵀ.
    pub coupling: SMatrix<T, ELEMENT_DOFS, ELEMENT_DOFS>,
    /// Stiffness matrix −∂²L/∂q² (elastic plus centrifugal).
    pub stiffness: SMatrix<T, ELEMENT_DOFS, ELEMENT_DOFS>,
    /// Generalised force ∂L/∂q at the expansion state (the centrifugal load).
    pub force: SVector<T, ELEMENT_DOFS>,
}

impl<T: DualNum<Primitive = f64> + Copy> ElementMatrices<T> {
    /// All zero.
    pub(crate) fn zeros() -> Self {
        ElementMatrices {
            mass: SMatrix::from_element(T::zero()),
            coupling: SMatrix::from_element(T::zero()),
            stiffness: SMatrix::from_element(T::zero()),
            force: SVector::from_element(T::zero()),
        }
    }
}

/// A concentrated mass inside an element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PointMass<T> {
    /// Its mass.
    pub mass: T,
    /// Its chordwise offset from the elastic axis.
    pub offset: T,
    /// Its position along the element, ξ ∈ [0, 1].
    pub station: f64,
}

/// Geometry and loading of one element: where it is, how it is pitched, what it is made
/// of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ElementModel<T> {
    /// Spanwise position of its inboard end.
    pub x_start: f64,
    /// Its length.
    pub length: f64,
    /// Section properties (uniform along it).
    pub section: Section<T>,
    /// Pitch at the inboard end (collective plus built-in twist), radians.
    pub pitch_start: T,
    /// Built-in twist rate, radians per unit length.
    pub twist_rate: T,
    /// Non-structural mass (kept at zero mass too, so that its derivative exists).
    pub point_mass: PointMass<T>,
    /// Whether the section's rotary inertia turns with the bending slopes (the problem's
    /// `discretisation.rotary_inertia`; off, see [`TorsionalKinetic`]).
    pub bending_rotary_inertia: bool,
}

impl<T: DualNum<Primitive = f64> + Copy> ElementModel<T> {
    /// The station at ξ with the pitch changed by `pitch` from the built-in one (collective
    /// and twist) and turning at `pitch_rate`.
    pub(crate) fn station(
        &self,
        xi: f64,
        precone: f64,
        rotation: f64,
        pitch: T,
        pitch_rate: T,
    ) -> Station<T> {
        Station {
            x: self.x_start + xi * self.length,
            pitch: self.pitch_start + self.twist_rate * (xi * self.length) + pitch,
            pitch_rate,
            twist_rate: self.twist_rate,
            precone,
            rotation,
        }
    }

    /// What the element's Lagrangian is linear in, every part present.
    pub(crate) fn moments(&self) -> ElementMoments<T> {
        let pm = self.point_mass;
        let inertia = self.section.inertia(self.bending_rotary_inertia);
        ElementMoments {
            section: Some(inertia.whole),
            stiffness: Some(self.section.stiffness_moments()),
            point: Some(MassMoments::point(pm.mass, pm.offset)),
            torsional: inertia.torsional,
        }
    }

    /// The quadrature of the element with the parts of the density at each point, as
    /// (ξ, weight, parts): the Gauss points with the section, then the point mass.
    fn quadrature(&self, moments: &ElementMoments<T>) -> Vec<(f64, f64, Vec<Part<T>>)> {
        let section: Vec<Part<T>> = [
            moments.section.map(Part::Kinetic),
            moments.stiffness.map(Part::Strain),
            moments.torsional.map(Part::Torsional),
        ]
        .into_iter()
        .flatten()
        .collect();
        gauss_points()
            .iter()
            .map(|&(xi, w)| (xi, w * self.length, section.clone()))
            .chain(
                moments
                    .point
                    .map(|m| (self.point_mass.station, 1.0, vec![Part::Kinetic(m)])),
            )
            .collect()
    }

    /// Mass, coupling and stiffness matrices and the force vector of the element,
    /// expanded about element dofs `q` (at rest).
    pub(crate) fn matrices(
        &self,
        q: &[T; ELEMENT_DOFS],
        precone: f64,
        rotation: f64,
    ) -> ElementMatrices<T> {
        self.matrices_with(q, precone, rotation, &self.moments())
    }

    /// [`Self::matrices`] with the Lagrangian's moments `moments` in place of the
    /// element's own.
    pub(crate) fn matrices_with(
        &self,
        q: &[T; ELEMENT_DOFS],
        precone: f64,
        rotation: f64,
        moments: &ElementMoments<T>,
    ) -> ElementMatrices<T> {
        let zero = [T::zero(); ELEMENT_DOFS];
        let mut out = ElementMatrices::zeros();
        let still = T::zero();
        for (xi, weight, parts) in self.quadrature(moments) {
            let b = shape_matrix(xi, self.length);
            let f = fields_at(&b, q, &zero);
            let station = self.station(xi, precone, rotation, still, still);
            let mut d = DensityDerivatives::zeros();
            for part in &parts {
                part.add_to(&mut d, &f, &station);
            }
            accumulate(&mut out, &b, &d, weight);
        }
        out
    }
}

impl ElementModel<f64> {
    /// The [`AxialTangent`] of the element about element dofs `q` (at rest).
    pub(crate) fn axial_tangent(
        &self,
        q: &[f64; ELEMENT_DOFS],
        precone: f64,
        rotation: f64,
    ) -> AxialTangent {
        let lift = Dual64::from;
        let points = self
            .quadrature(&self.moments().without_zeros())
            .into_iter()
            .map(|(xi, weight, parts)| {
                let b = shape_matrix(xi, self.length);
                let f = fields_at(&b, q, &[0.0; ELEMENT_DOFS]).map(lift);
                let s = self.station(xi, precone, rotation, 0.0, 0.0);
                let station = Station {
                    x: s.x,
                    pitch: lift(s.pitch),
                    pitch_rate: lift(s.pitch_rate),
                    twist_rate: lift(s.twist_rate),
                    precone,
                    rotation,
                };
                let along = AXIAL_FIELDS.map(|slot| {
                    let mut seeded = f;
                    seeded[slot].eps = 1.0;
                    let mut d = DensityDerivatives::zeros();
                    // A part that does not depend on the field has no derivative along it.
                    for part in parts.iter().filter(|p| p.depends_on(slot)) {
                        part.map(lift).add_to(&mut d, &seeded, &station);
                    }
                    DensityDerivatives {
                        gradient: d.gradient.map(|x| x.eps),
                        hessian: d.hessian.map(|x| x.eps),
                    }
                });
                (b, weight, along)
            })
            .collect();
        AxialTangent { points }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-form strain Hessian against the hyper-dual one of the density itself,
    /// at a pitched, twisted, bent and stretched state where every term is alive (the
    /// tension offset and the tension–torsion moment among them): round-off apart, the
    /// same numbers. Each term dropped or mis-signed moves entries by O(1) of the
    /// stiffnesses, far above the 1e-12 of the largest entry allowed here.
    #[test]
    fn the_closed_form_strain_hessian_is_the_densitys() {
        let strain = Strain(StiffnessMoments {
            axial: 180.0,
            axial_offset: 0.9,
            axial_polar: 0.35,
            lag: 0.027,
            flap: 0.011,
            torsion: 0.006,
        });
        let mut f = [0.0; FIELDS];
        let values = [
            0.002, 0.0013, -0.004, 0.03, 0.21, 0.011, 0.02, -0.35, 0.013, -0.04,
        ];
        f[..10].copy_from_slice(&values);
        let station = Station {
            x: 0.6,
            pitch: 0.17,
            pitch_rate: 0.04,
            twist_rate: -0.12,
            precone: 0.02,
            rotation: 1.0,
        };
        for scale in [1.0, -1.0] {
            let mut closed = DensityDerivatives::zeros();
            strain.add_hessian(&mut closed, &f, &station, scale);
            let mut dual = DensityDerivatives::zeros();
            add_hessian(&mut dual, &f, &station, &strain, scale);
            let largest = dual.hessian.amax();
            assert!((closed.hessian - dual.hessian).amax() <= 1e-12 * largest);
            assert!((closed.gradient - dual.gradient).amax() <= 1e-12 * dual.gradient.amax());
        }
    }

    #[test]
    fn lagrange_basis_interpolates_and_differentiates() {
        let nodes = [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0];
        for k in 0..4 {
            for (j, &xj) in nodes.iter().enumerate() {
                let (v, _) = lagrange(&nodes, k, xj);
                assert!((v - if j == k { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
        // The basis reproduces x³ and its derivative exactly.
        let xi = 0.37;
        let (mut v, mut d) = (0.0, 0.0);
        for k in 0..4 {
            let (lk, dk) = lagrange(&nodes, k, xi);
            v += lk * nodes[k].powi(3);
            d += dk * nodes[k].powi(3);
        }
        assert!((v - xi.powi(3)).abs() < 1e-14);
        assert!((d - 3.0 * xi * xi).abs() < 1e-13);
    }

    #[test]
    fn hermite_rows_reproduce_a_cubic() {
        // v = x³ on an element from 0 to l: dofs (0, 0, l³, 3l²).
        let l = 0.4;
        let mut q = [0.0; ELEMENT_DOFS];
        q[10] = l.powi(3);
        q[11] = 3.0 * l * l;
        let xi = 0.61;
        let b = shape_matrix(xi, l);
        let f = fields_at(&b, &q, &[0.0; ELEMENT_DOFS]);
        let x = xi * l;
        assert!((f[field::V] - x.powi(3)).abs() < 1e-14);
        assert!((f[field::V1] - 3.0 * x * x).abs() < 1e-13);
        assert!((f[field::V2] - 6.0 * x).abs() < 1e-12);
    }

    /// A twisted, preconed section in a general state: every term of the closed forms
    /// is exercised.
    fn general_state() -> ([f64; FIELDS], Station<f64>, Section<f64>) {
        let f: [f64; FIELDS] =
            std::array::from_fn(|i| 0.03 * ((i as f64 + 1.0) * 1.7).sin() + 0.01 * i as f64);
        let station = Station {
            x: 0.63,
            pitch: 0.14,
            pitch_rate: -0.05,
            twist_rate: -0.12,
            precone: 0.035,
            rotation: 1.0,
        };
        let section = Section {
            mass: 1.1,
            ei_flap: 0.0108,
            ei_lag: 0.0268,
            gj: 0.00615,
            ea: 200.0,
            k_a: 0.029,
            k_m1: 0.0132,
            k_m2: 0.0247,
            cg_offset: 0.004,
            tension_offset: 0.002,
        };
        (f, station, section)
    }

    #[test]
    fn closed_form_gradients_equal_the_dual_ones() {
        let (f, station, section) = general_state();
        let mut dual = SVector::<f64, VARS>::zeros();
        add_gradient(
            &mut dual,
            &f,
            &station,
            &Strain(section.stiffness_moments()),
            1.0,
        );
        let closed = strain_gradient(&f, &section, &station);
        let scale = dual.amax();
        for i in 0..FIELDS {
            assert!((closed[i] - dual[i]).abs() <= 1e-14 * scale, "strain {i}");
        }
        let moments = section.mass_moments();
        let mut dual = SVector::<f64, VARS>::zeros();
        add_gradient(&mut dual, &f, &station, &Kinetic(moments), 1.0);
        let [a, b, c, d] = kinetic_basis_gradients(&f, &station);
        let summed =
            a * moments.mass + b * moments.first + c * moments.chordwise + d * moments.flapwise;
        assert!(
            (summed - dual).amax() <= 1e-14 * dual.amax(),
            "kinetic bases"
        );
        let motion = section_motion(&f, &station);
        let closed = kinetic_rate_gradient(&motion, &rate_directions(&f, &station), &moments);
        let scale = dual.amax();
        for (r, g) in closed.iter().enumerate() {
            let slot = field::RATE0 + r;
            assert!((g - dual[slot]).abs() <= 1e-14 * scale, "rate {r}");
        }
    }

    #[test]
    fn gauss_rule_integrates_degree_seven() {
        let integral: f64 = gauss_points().iter().map(|(x, w)| w * x.powi(7)).sum();
        assert!((integral - 1.0 / 8.0).abs() < 1e-15);
    }
}
