//! The exact gradient and Hessian of the kinetic-type densities from their structure,
//! instead of one hyper-dual pass in all fourteen kinetic variables.
//!
//! The blade's kinetic energy and the air's apparent mass are each half a quadratic
//! form with constant coefficients in a few section quantities q(x): the inertial
//! velocities of the elastic axis and of the section's two unit vectors
//! (T = ½ m v₀·v₀ + m e v₀·vₐ + ½ m k_m2² vₐ·vₐ + ½ m k_m1² v_b·v_b), or the normal
//! velocity of the mid-chord and the chord's turning rate. For L = ½ qᵀ C q,
//!
//!   ∇L = Jᵀ C q,   ∇²L = Jᵀ C J + Σᵢ (C q)ᵢ ∇²qᵢ,   J = ∂q/∂x,
//!
//! exactly. The ∇²qᵢ and J's columns in the variables the quantities are nonlinear in
//! ([`INNER_SLOTS`]: the total pitch θ + φ, the bending slopes and their rates, the total
//! pitch rate and, for the apparent mass, the elastic-axis velocities) come from one
//! hyper-dual pass in those alone; J's columns in the variables q is affine in (the
//! elastic axis's position and velocity, in v₀) from a pass in first-order dual numbers
//! over those. The hyper-dual numbers' size grows as the square of the
//! variable count, so the pass costs a fraction of the fourteen-variable one, which
//! [`super::add_hessian`] keeps as the reference (a test holds the two together).

use super::*;

/// The variables the kinetic-type quantities can be nonlinear in, by the [`VARS`] slots
/// each moves: the pitch and the elastic twist enter only as the total pitch θ_p + φ and
/// their rates only as θ̇_p + φ̇, so each of those pairs is one inner variable.
pub(crate) const INNER_SLOTS: [&[usize]; 9] = {
    use field::*;
    [
        &[PHI, PITCH],
        &[V1],
        &[W1],
        &[RATE0 + 2],
        &[RATE0 + 4],
        &[RATE0 + 5, PITCH_RATE],
        &[RATE0],
        &[RATE0 + 1],
        &[RATE0 + 3],
    ]
};

/// The inner variables of the bending and torsion of the section: θ, v′, w′, v̇′, ẇ′,
/// θ̇ (indices into [`INNER_SLOTS`]).
pub(crate) const TURNING: [usize; 6] = [0, 1, 2, 3, 4, 5];

/// [`TURNING`] and the elastic-axis velocities u̇, v̇, ẇ.
pub(crate) const TURNING_AND_TRANSLATION: [usize; 9] = [0, 1, 2, 3, 4, 5, 6, 7, 8];

/// A density that is half a quadratic form, L = ½ qᵀ C q, in K section quantities q with
/// a constant symmetric C.
///
/// What the exact Hessian assumes of q, and the tests against the hyper-dual reference
/// check: q depends on the pitch and the twist only through their sum, and on their
/// rates only through theirs; its second derivatives vanish outside the inner variables
/// `INNER` (indices into [`INNER_SLOTS`]); and of the other kinetic variables it depends
/// on `AFFINE` alone, and on those affinely, with no products between them and the
/// inner ones.
pub(crate) trait QuadraticDensity<T, const K: usize, const M: usize, const A: usize> {
    /// The inner variables q is nonlinear in.
    const INNER: [usize; M];
    /// The [`VARS`] slots q is affine in.
    const AFFINE: [usize; A];
    /// The quantities q at the fields and station, in any number type.
    fn quantities<S: DualNum<Primitive = f64> + Copy>(
        &self,
        f: &[S; FIELDS],
        station: &Station<S>,
    ) -> [S; K];
    /// C q, for a vector q of the quantities' size.
    fn apply_form(&self, q: &[T; K]) -> [T; K];
    /// How many of the quantities, from the first, are there: the rest are zero and C is
    /// zero on them (a part of the density this section does not have).
    fn present(&self) -> usize {
        K
    }
}

/// The value of inner variable `k` (the sums for the merged pairs).
fn inner_value<T: DualNum<Primitive = f64> + Copy>(
    f: &[T; FIELDS],
    station: &Station<T>,
    k: usize,
) -> T {
    INNER_SLOTS[k]
        .iter()
        .map(|&slot| variable_value(f, station, slot))
        .fold(T::zero(), |a, b| a + b)
}

/// How many of a density's inner variables, from the first, its quantities may be
/// nonlinear in: the orientation (θ, v′, w′, which every [`QuadraticDensity::INNER`]
/// begins with). In the rest, the rates, the inertial velocities and the air's normal
/// velocity and turning rate are affine (the rates multiply coefficients of the
/// orientation alone), so ∇²q vanishes among them and only its rows in the orientation
/// are computed: hyper-dual numbers with ε₁ in three variables and ε₂ in all, a fraction
/// of the size of full second-order ones in all.
const CURVED: usize = 3;

/// Hyper-dual numbers for the inner pass: ε₁ in the [`CURVED`] variables, ε₂ in all `M`.
type Curved<T, const M: usize> =
    num_dual::HyperDualVec<T, nalgebra::Const<CURVED>, nalgebra::Const<M>>;

/// The most columns J can have: every kinetic variable.
const COLUMNS: usize = KINETIC_VARIABLES.len();

/// Adds `scale` times the exact gradient and Hessian of the quadratic density `density`
/// to `out` (see the module's documentation).
pub(crate) fn add_quadratic_hessian<T, D, const K: usize, const M: usize, const A: usize>(
    out: &mut DensityDerivatives<T>,
    f: &[T; FIELDS],
    station: &Station<T>,
    density: &D,
    scale: f64,
) where
    T: DualNum<Primitive = f64> + Copy,
    D: QuadraticDensity<T, K, M, A>,
{
    let inner = D::INNER;
    // The hyper-dual pass in the inner variables: q, its gradient there (J's inner
    // columns, the ε₂ parts) and its Hessian's rows in the first CURVED of them (the ε₁ε₂
    // parts; q is affine in the rest, so the rows in those vanish there).
    let seeded = |k: usize| -> Option<Curved<T, M>> {
        inner.iter().position(|&i| i == k).map(|position| {
            let mut d = Curved::<T, M>::from_re(inner_value(f, station, k));
            d.eps2 = num_dual::Derivative::derivative_generic(
                nalgebra::U1,
                nalgebra::Const::<M>,
                position,
            );
            if position < CURVED {
                d.eps1 = num_dual::Derivative::derivative_generic(
                    nalgebra::Const::<CURVED>,
                    nalgebra::U1,
                    position,
                );
            }
            d
        })
    };
    let lift = Curved::<T, M>::from_re;
    let mut fields: [Curved<T, M>; FIELDS] = std::array::from_fn(|i| lift(f[i]));
    // The merged pairs ride on the station's pitch and pitch rate, the twist and its
    // rate left at zero.
    fields[field::PHI] = lift(T::zero());
    fields[field::RATE0 + 5] = lift(T::zero());
    let pitch = seeded(0).unwrap_or_else(|| lift(inner_value(f, station, 0)));
    let pitch_rate = seeded(5).unwrap_or_else(|| lift(inner_value(f, station, 5)));
    for (k, slots) in INNER_SLOTS.iter().enumerate() {
        if let (Some(d), [slot]) = (seeded(k), slots) {
            fields[*slot] = d;
        }
    }
    let st = Station {
        x: station.x,
        pitch,
        pitch_rate,
        twist_rate: lift(station.twist_rate),
        precone: station.precone,
        rotation: station.rotation,
    };
    let q = density.quantities(&fields, &st);
    let value: [T; K] = std::array::from_fn(|i| q[i].re);
    let cq = density.apply_form(&value);

    // J's columns: each inner variable's slots, then the affine slots.
    let mut slots = [0; COLUMNS];
    let mut jacobian = [[T::zero(); COLUMNS]; K];
    let mut columns = 0;
    for (position, &k) in inner.iter().enumerate() {
        for &slot in INNER_SLOTS[k] {
            slots[columns] = slot;
            for (row, qi) in jacobian.iter_mut().zip(&q) {
                if let Some(g) = qi.eps2.0.as_ref() {
                    row[columns] = g[position];
                }
            }
            columns += 1;
        }
    }
    if A > 0 {
        let affine = D::AFFINE;
        let (fields, st) = dual_inputs(f, station, &affine);
        let q = density.quantities(&fields, &st);
        for (a, &slot) in affine.iter().enumerate() {
            slots[columns + a] = slot;
            for (row, qi) in jacobian.iter_mut().zip(&q) {
                if let Some(eps) = qi.eps.0.as_ref() {
                    row[columns + a] = eps[a];
                }
            }
        }
        columns += A;
    }

    // ∇L = Jᵀ C q and the Gauss–Newton part Jᵀ C J (C J a column at a time).
    let present = density.present();
    let mut cj = [[T::zero(); COLUMNS]; K];
    for a in 0..columns {
        let column = density.apply_form(&std::array::from_fn(|i| jacobian[i][a]));
        for (row, c) in cj.iter_mut().zip(column) {
            row[a] = c;
        }
    }
    for a in 0..columns {
        let sa = slots[a];
        let mut g = T::zero();
        for i in 0..present {
            g += jacobian[i][a] * cq[i];
        }
        out.gradient[sa] += g * scale;
        for b in a..columns {
            let mut h = T::zero();
            for i in 0..present {
                h += jacobian[i][a] * cj[i][b];
            }
            let sb = slots[b];
            out.hessian[(sa, sb)] += h * scale;
            if b != a {
                out.hessian[(sb, sa)] += h * scale;
            }
        }
    }

    // Σ (C q)ᵢ ∇²qᵢ, in the inner variables alone: its rows in the curved ones, and by
    // symmetry their columns; zero among the others.
    let mut curvature = [[T::zero(); M]; CURVED];
    for (qi, &weight) in q.iter().zip(&cq).take(present) {
        if let Some(h) = qi.eps1eps2.0.as_ref() {
            for (a, row) in curvature.iter_mut().enumerate() {
                for (b, c) in row.iter_mut().enumerate() {
                    *c += h[(a, b)] * weight;
                }
            }
        }
    }
    for (a, row) in curvature.iter().enumerate() {
        for (b, &c) in row.iter().enumerate() {
            let h = c * scale;
            for &sa in INNER_SLOTS[inner[a]] {
                for &sb in INNER_SLOTS[inner[b]] {
                    out.hessian[(sa, sb)] += h;
                    if b >= CURVED {
                        out.hessian[(sb, sa)] += h;
                    }
                }
            }
        }
    }
}

/// The kinetic energy's quantities (v₀, vₐ, v_b) for mass moments `m`, and C q for them.
fn kinetic_form<T: DualNum<Primitive = f64> + Copy>(m: &MassMoments<T>, q: &[T]) -> [T; 9] {
    std::array::from_fn(|i| match i / 3 {
        0 => q[i] * m.mass + q[i + 3] * m.first,
        1 => q[i - 3] * m.first + q[i] * m.chordwise,
        _ => q[i] * m.flapwise,
    })
}

/// The inertial velocities (v₀, vₐ, v_b), one after the other.
fn velocities<S: Copy>([v0, va, vb]: [Vec3<S>; 3]) -> [S; 9] {
    std::array::from_fn(|i| match i / 3 {
        0 => v0[i],
        1 => va[i - 3],
        _ => vb[i - 6],
    })
}

/// The section's kinetic energy in its parts (the whole motion, and the untilted
/// torsional part where the bending rotary inertia is left out): 18 quantities, the
/// torsional part's zero where there is none.
impl<T: DualNum<Primitive = f64> + Copy> QuadraticDensity<T, 18, 6, 6>
    for KineticParts<MassMoments<T>>
{
    const INNER: [usize; 6] = TURNING;
    /// The elastic axis's position and velocity, in v₀ alone.
    const AFFINE: [usize; 6] = {
        use field::*;
        [U, V, W, RATE0, RATE0 + 1, RATE0 + 3]
    };
    fn quantities<S: DualNum<Primitive = f64> + Copy>(
        &self,
        f: &[S; FIELDS],
        station: &Station<S>,
    ) -> [S; 18] {
        let whole = velocities(section_axes(f, station).inertial_velocities(station));
        let torsional = match self.torsional {
            Some(_) => velocities(section_axes(&untilted(f), station).inertial_velocities(station)),
            None => [S::zero(); 9],
        };
        std::array::from_fn(|i| if i < 9 { whole[i] } else { torsional[i - 9] })
    }
    fn present(&self) -> usize {
        if self.torsional.is_some() { 18 } else { 9 }
    }
    fn apply_form(&self, q: &[T; 18]) -> [T; 18] {
        let whole = kinetic_form(&self.whole, &q[..9]);
        let torsional = match &self.torsional {
            Some(m) => kinetic_form(m, &q[9..]),
            None => [T::zero(); 9],
        };
        std::array::from_fn(|i| if i < 9 { whole[i] } else { torsional[i - 9] })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A state with every kinetic variable away from zero, and a preconed station.
    fn state() -> ([f64; FIELDS], Station<f64>) {
        let f: [f64; FIELDS] =
            std::array::from_fn(|i| 0.01 * (1.0 + i as f64).sin() + 0.003 * i as f64);
        let station = Station {
            x: 0.63,
            pitch: 0.21,
            pitch_rate: -0.04,
            twist_rate: 0.1,
            precone: 0.03,
            rotation: 1.0,
        };
        (f, station)
    }

    fn moments(scale: f64) -> MassMoments<f64> {
        MassMoments::from_array([1.1 * scale, 0.02 * scale, 9e-4 * scale, 4e-5 * scale])
    }

    /// The largest difference over the largest entry, gradient and Hessian.
    fn worst(a: &DensityDerivatives<f64>, b: &DensityDerivatives<f64>) -> f64 {
        let scale = b.hessian.amax().max(b.gradient.amax());
        (a.hessian - b.hessian)
            .amax()
            .max((a.gradient - b.gradient).amax())
            / scale
    }

    /// The exact Hessian takes the quantities' second derivatives in the orientation
    /// (θ, v′, w′) alone: every density's inner variables begin with it.
    #[test]
    fn every_density_is_curved_in_the_orientation_alone() {
        let orientation = [0, 1, 2];
        type Parts = KineticParts<MassMoments<f64>>;
        assert_eq!(
            <Parts as QuadraticDensity<f64, 18, 6, 6>>::INNER[..CURVED],
            orientation
        );
        assert_eq!(
            <crate::aero::AeroSection as QuadraticDensity<f64, 2, 9, 0>>::INNER[..CURVED],
            orientation
        );
        for k in orientation {
            assert!(matches!(
                INNER_SLOTS[k],
                [field::PHI, PITCH] | [field::V1] | [field::W1]
            ));
        }
    }

    /// Both are exact, so they agree to round-off; 1e-12 of the largest entry leaves
    /// room for the different order of the sums.
    #[test]
    fn the_kinetic_energy_in_parts_equals_the_hyper_dual_reference() {
        let (f, station) = state();
        for torsional in [None, Some(moments(0.3))] {
            let parts = KineticParts {
                whole: moments(1.0),
                torsional,
            };
            let mut fast = DensityDerivatives::zeros();
            add_quadratic_hessian(&mut fast, &f, &station, &parts, 1.0);
            let mut reference = DensityDerivatives::zeros();
            add_hessian(&mut reference, &f, &station, &Kinetic(parts.whole), 1.0);
            if let Some(m) = parts.torsional {
                add_hessian(&mut reference, &f, &station, &TorsionalKinetic(m), 1.0);
            }
            let w = worst(&fast, &reference);
            assert!(w < 1e-12, "{w:e} with torsional part {torsional:?}");
        }
    }
}
