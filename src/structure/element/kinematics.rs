//! The section's motion in the hub frame: its position and velocity from the fields
//! ([`section_motion`]), the kinetic energy, the momenta and their rate directions, whole
//! and split in the two parts of [`KineticParts`].

use super::*;

/// A 3-vector.
pub(crate) type Vec3<S> = [S; 3];

/// The 3-vector of components `f(0)`, `f(1)`, `f(2)`. Written out, where
/// `std::array::from_fn` moves each component through memory: the kinematics run in
/// number types of hundreds of bytes ([`crate::lanes`]).
#[inline(always)]
pub(crate) fn vector<S>(f: impl Fn(usize) -> S) -> Vec3<S> {
    [f(0), f(1), f(2)]
}

/// The six rates' entries `f(0)`, …, `f(5)`, written out as [`vector`].
#[inline(always)]
pub(crate) fn per_rate<S>(f: impl Fn(usize) -> S) -> [S; 6] {
    [f(0), f(1), f(2), f(3), f(4), f(5)]
}

/// Dot product.
pub(crate) fn dot<S: Kinematic>(a: &Vec3<S>, b: &Vec3<S>) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Velocity in the rotating hub frame of a vector field X given in the preconed blade
/// frame: P Ẋ + Ω k × (P X).
fn hub_velocity<S: Kinematic>(x: &Vec3<S>, xdot: &Vec3<S>, station: &Station<S>) -> Vec3<S> {
    let px = precone(x, station);
    let pxd = precone(xdot, station);
    let om = station.rotation;
    [pxd[0] - px[1] * om, pxd[1] + px[0] * om, pxd[2]]
}

/// Position, orientation and velocity of a section in the rotating hub frame.
///
/// A section point at chordwise η (towards the leading edge) and flapwise ζ is at
/// r₀ + η a + ζ b, with r₀ = (x + u, v, w) the elastic axis and a, b the deformed
/// section's chordwise and flapwise unit vectors, rotated by the bending slopes (to
/// first order, the Hodges–Dowell ordering) and by the total pitch θ + φ (exactly), then
/// tilted by the precone. Velocities are inertial (they include Ω × r), in rotating axes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SectionMotion<S> {
    /// Elastic-axis position.
    pub r0: Vec3<S>,
    /// Chordwise unit vector (towards the leading edge).
    pub a: Vec3<S>,
    /// Flapwise unit vector (normal to the chord, up).
    pub b: Vec3<S>,
    /// Spanwise unit vector along the deformed elastic axis.
    pub e1: Vec3<S>,
    /// Velocity of the elastic axis relative to the rotating frame.
    pub r0_rate: Vec3<S>,
    /// Rate of a relative to the rotating frame.
    pub a_rate: Vec3<S>,
    /// Rate of b relative to the rotating frame.
    pub b_rate: Vec3<S>,
    /// Inertial velocity of the elastic axis.
    pub v0: Vec3<S>,
    /// Inertial rate of a: the velocity of a chordwise point is v0 + η va.
    pub va: Vec3<S>,
    /// Inertial rate of b.
    pub vb: Vec3<S>,
    /// Rotor speed Ω of the rotating frame about the hub's z axis ([`Station::rotation`]):
    /// the airloads need the frame's own rotation apart from the section's.
    pub rotation: f64,
}

/// The elastic axis and the section's unit vectors with their rates relative to the
/// rotating frame, in the blade frame (before the precone): what the section's motion
/// is built from.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SectionAxes<S> {
    /// Elastic-axis position r₀ and its rate.
    pub r0: Vec3<S>,
    /// Rate of r₀.
    pub r0_rate: Vec3<S>,
    /// Chordwise unit vector a.
    pub a: Vec3<S>,
    /// Rate of a.
    pub a_rate: Vec3<S>,
    /// Flapwise unit vector b.
    pub b: Vec3<S>,
    /// Rate of b.
    pub b_rate: Vec3<S>,
}

/// The section's axes from the fields and the station ([`SectionMotion`] says how).
pub(crate) fn section_axes<S: Kinematic>(f: &[S; FIELDS], station: &Station<S>) -> SectionAxes<S> {
    use field::*;
    let theta = station.pitch + f[PHI];
    let (s1, c1) = (theta.sin(), theta.cos());
    let (vd, vd1, wd, wd1) = (f[RATE0 + 1], f[RATE0 + 2], f[RATE0 + 3], f[RATE0 + 4]);
    // The section turns with the elastic twist and with the prescribed pitch.
    let twist_rate = f[RATE0 + 5] + station.pitch_rate;
    SectionAxes {
        r0: [f[U] + station.x, f[V], f[W]],
        r0_rate: [f[RATE0], vd, wd],
        a: [-f[V1] * c1 - f[W1] * s1, c1, s1],
        a_rate: [
            -vd1 * c1 - wd1 * s1 + (f[V1] * s1 - f[W1] * c1) * twist_rate,
            -s1 * twist_rate,
            c1 * twist_rate,
        ],
        b: [f[V1] * s1 - f[W1] * c1, -s1, c1],
        b_rate: [
            vd1 * s1 - wd1 * c1 + (f[V1] * c1 + f[W1] * s1) * twist_rate,
            -c1 * twist_rate,
            -s1 * twist_rate,
        ],
    }
}

impl<S: Kinematic> SectionAxes<S> {
    /// The inertial velocities of the elastic axis and of the two unit vectors (v₀, vₐ,
    /// v_b) in the rotating hub frame: all the kinetic energy needs.
    pub(crate) fn inertial_velocities(&self, station: &Station<S>) -> [Vec3<S>; 3] {
        [
            hub_velocity(&self.r0, &self.r0_rate, station),
            hub_velocity(&self.a, &self.a_rate, station),
            hub_velocity(&self.b, &self.b_rate, station),
        ]
    }
}

/// The section's motion from the fields and the station.
pub(crate) fn section_motion<S: Kinematic>(
    f: &[S; FIELDS],
    station: &Station<S>,
) -> SectionMotion<S> {
    use field::*;
    let axes = section_axes(f, station);
    let [v0, va, vb] = axes.inertial_velocities(station);
    let norm = (S::one() + f[V1] * f[V1] + f[W1] * f[W1]).sqrt();
    let e1 = [norm.recip(), f[V1] / norm, f[W1] / norm];
    SectionMotion {
        r0: precone(&axes.r0, station),
        a: precone(&axes.a, station),
        b: precone(&axes.b, station),
        e1: precone(&e1, station),
        r0_rate: precone(&axes.r0_rate, station),
        a_rate: precone(&axes.a_rate, station),
        b_rate: precone(&axes.b_rate, station),
        v0,
        va,
        vb,
        rotation: station.rotation,
    }
}

/// A blade-frame vector in the rotating hub frame: tilted up by the precone. (Inlined:
/// at zero precone the copy it returns then costs nothing.)
#[inline(always)]
fn precone<S: Kinematic>(x: &Vec3<S>, station: &Station<S>) -> Vec3<S> {
    if station.precone == 0.0 {
        return *x;
    }
    let (sb, cb) = station.precone.sin_cos();
    [x[0] * cb - x[2] * sb, x[1], x[0] * sb + x[2] * cb]
}

/// Kinetic energy per unit length (or of a point mass) of a section with the given mass
/// moments: ½∫ρ|V|² over the section needs only the four mass moments.
pub(crate) fn kinetic_density<S: DualNum<Primitive = f64> + Copy>(
    f: &[S; FIELDS],
    moments: &MassMoments<S>,
    station: &Station<S>,
) -> S {
    kinetic_energy(&section_motion(f, station), moments)
}

/// Kinetic energy per unit length of a section in a known motion.
pub(crate) fn kinetic_energy<S: DualNum<Primitive = f64> + Copy>(
    m: &SectionMotion<S>,
    moments: &MassMoments<S>,
) -> S {
    let [mass, first, chordwise, flapwise] = kinetic_bases(m);
    moments.mass * mass
        + moments.first * first
        + moments.chordwise * chordwise
        + moments.flapwise * flapwise
}

/// The kinetic energy per unit of each mass moment (mass, first, chordwise and flapwise
/// second moment): the energy is linear in the moments, T = Σ moment × basis.
pub(crate) fn kinetic_bases<S: Kinematic>(m: &SectionMotion<S>) -> [S; 4] {
    [
        dot(&m.v0, &m.v0) * 0.5,
        dot(&m.v0, &m.va),
        dot(&m.va, &m.va) * 0.5,
        dot(&m.vb, &m.vb) * 0.5,
    ]
}

/// The gradients of the four [`kinetic_bases`] in the [`VARS`] variables at a state, by
/// one evaluation in first-order dual numbers: with them, the kinetic energy's gradient
/// at any mass moments is a sum of four vectors.
pub(crate) fn kinetic_basis_gradients(
    f: &[f64; FIELDS],
    station: &Station<f64>,
) -> [SVector<f64, VARS>; 4] {
    // One directional derivative per variable: plain dual numbers are cheap to copy,
    // where a vector of fourteen derivatives is not.
    let mut out = [SVector::<f64, VARS>::zeros(); 4];
    for slot in KINETIC_VARIABLES {
        let seed = |k: usize| {
            let value = variable_value(f, station, KINETIC_VARIABLES[k]);
            Dual64::new(
                value,
                if KINETIC_VARIABLES[k] == slot {
                    1.0
                } else {
                    0.0
                },
            )
        };
        let (fields, st) = density_inputs(f, station, &KINETIC_VARIABLES, seed, Dual64::from_re);
        for (g, b) in out
            .iter_mut()
            .zip(kinetic_bases(&section_motion(&fields, &st)))
        {
            g[slot] = b.eps;
        }
    }
    out
}

/// The fields that tilt the section with the bending: the slopes v′, w′ and their rates.
pub(crate) const TILT_FIELDS: [usize; 4] =
    [field::V1, field::W1, field::RATE0 + 2, field::RATE0 + 4];

/// The fields with the bending slopes and their rates ([`TILT_FIELDS`]) at zero: the
/// section turned by the pitch and the elastic twist alone, as the kinetic energy without
/// the bending rotary inertia sees it ([`TorsionalKinetic`]). Set to constants, so that
/// in dual numbers their derivatives vanish as well: that energy does not depend on them.
pub(crate) fn untilted<S: Kinematic>(f: &[S; FIELDS]) -> [S; FIELDS] {
    let mut out = *f;
    for slope in TILT_FIELDS {
        out[slope] = S::zero();
    }
    out
}

/// A section's kinetic energy in its parts, each linear in mass moments of its own: the
/// part that follows the section's whole motion, and without the bending rotary inertia
/// (`discretisation.rotary_inertia` false, [`Section::inertia`]) the radii of gyration's
/// part, which follows the section turned by the pitch and twist alone
/// ([`TorsionalKinetic`]). `X` is what each part has: its mass moments, the motion it
/// follows, or its energy's bases or momenta per unit moment. The structure's modes
/// ([`ElementModel::moments`]) and the forward-flight response take the same parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct KineticParts<X> {
    /// The part that follows the whole section motion.
    pub whole: X,
    /// The part that follows the untilted section ([`untilted`]), if any.
    pub torsional: Option<X>,
}

impl<X> KineticParts<X> {
    /// One part alone, following the whole motion (a point mass, or a section with its
    /// bending rotary inertia).
    pub(crate) fn whole(whole: X) -> Self {
        KineticParts {
            whole,
            torsional: None,
        }
    }

    /// Each part through `f`.
    pub(crate) fn map<Y>(&self, f: impl Fn(&X) -> Y) -> KineticParts<Y> {
        KineticParts {
            whole: f(&self.whole),
            torsional: self.torsional.as_ref().map(f),
        }
    }

    /// The same parts with `whole`, and `torsional()` where this has that part.
    pub(crate) fn like<Y>(&self, whole: Y, torsional: impl FnOnce() -> Y) -> KineticParts<Y> {
        KineticParts {
            whole,
            torsional: self.torsional.as_ref().map(|_| torsional()),
        }
    }

    /// The parts, the whole first.
    pub(crate) fn iter(&self) -> impl Iterator<Item = &X> {
        std::iter::once(&self.whole).chain(&self.torsional)
    }

    /// The parts side by side with another's of the same kind, the whole first.
    pub(crate) fn zip<'a, Y>(
        &'a self,
        other: &'a KineticParts<Y>,
    ) -> impl Iterator<Item = (&'a X, &'a Y)> {
        self.iter().zip(other.iter())
    }
}

impl<T: DualNum<Primitive = f64> + Copy> KineticParts<MassMoments<T>> {
    /// The moments in another number type.
    pub(crate) fn moments_map<S>(&self, f: impl Fn(T) -> S + Copy) -> KineticParts<MassMoments<S>> {
        self.map(|m| m.map(f))
    }
}

impl KineticParts<MassMoments<f64>> {
    /// Whether every moment is zero.
    pub(crate) fn is_zero(&self) -> bool {
        self.iter().all(|m| *m == m.map(|_| 0.0))
    }
}

impl<S: Kinematic> KineticParts<SectionMotion<S>> {
    /// The motions the parts of `inertia` follow, for the fields `f` at `station`, the
    /// section's whole motion being `whole`.
    pub(crate) fn of<X>(
        inertia: &KineticParts<X>,
        f: &[S; FIELDS],
        station: &Station<S>,
        whole: SectionMotion<S>,
    ) -> Self {
        inertia.like(whole, || section_motion(&untilted(f), station))
    }
}

/// The kinetic energy per unit length of a section with its inertia in parts, the parts
/// following `motions` ([`KineticParts::of`]).
pub(crate) fn kinetic_energy_of_parts<S: DualNum<Primitive = f64> + Copy>(
    motions: &KineticParts<SectionMotion<S>>,
    inertia: &KineticParts<MassMoments<S>>,
) -> S {
    motions
        .zip(inertia)
        .map(|(m, k)| kinetic_energy(m, k))
        .reduce(|a, b| a + b)
        .expect("the whole part is always there")
}

/// The section momenta ([`momentum`]) of a section with its inertia in parts: each part's
/// mass carries its own momentum, in the motion it follows. Without the bending rotary
/// inertia the radii of gyration's part, whose axes the model holds to the undeformed
/// blade axis, carries its angular momentum in that motion: the force summation then
/// balances the momentum of the same bodies whose kinetic energy the response has.
pub(crate) fn momentum_of_parts<S: Kinematic>(
    motions: &KineticParts<SectionMotion<S>>,
    inertia: &KineticParts<MassMoments<S>>,
) -> (Vec3<S>, Vec3<S>) {
    motions
        .zip(inertia)
        .map(|(m, k)| momentum(m, k))
        .reduce(|(l, a), (dl, da)| (vector(|i| l[i] + dl[i]), vector(|i| a[i] + da[i])))
        .expect("the whole part is always there")
}

/// The rates' directions ([`rate_directions`]) each part of `inertia` sees: the untilted
/// section's, with none along the slopes' rates, which it does not depend on.
pub(crate) fn rate_directions_of_parts<S: Kinematic, X>(
    inertia: &KineticParts<X>,
    f: &[S; FIELDS],
    station: &Station<S>,
    whole: [[Vec3<S>; 3]; 6],
) -> KineticParts<[[Vec3<S>; 3]; 6]> {
    inertia.like(whole, || {
        let mut directions = rate_directions(&untilted(f), station);
        let zero = [S::zero(); 3];
        for slope_rate in [2, 4] {
            directions[slope_rate] = [zero; 3];
        }
        directions
    })
}

/// The kinetic energy's gradient in the six rates ([`kinetic_rate_gradient`]) of a section
/// with its inertia in parts.
pub(crate) fn kinetic_rate_gradient_of_parts<S: Kinematic>(
    motions: &KineticParts<SectionMotion<S>>,
    directions: &KineticParts<[[Vec3<S>; 3]; 6]>,
    inertia: &KineticParts<MassMoments<S>>,
) -> [S; 6] {
    motions
        .zip(directions)
        .zip(inertia.iter())
        .map(|((m, d), k)| kinetic_rate_gradient(m, d, k))
        .reduce(|a, b| per_rate(|r| a[r] + b[r]))
        .expect("the whole part is always there")
}

/// The gradients of the [`kinetic_bases`] of each part of `inertia` in the [`VARS`]
/// variables ([`kinetic_basis_gradients`]); the torsional part's are zero along the
/// slopes it does not see.
pub(crate) fn kinetic_basis_gradients_of_parts<X>(
    inertia: &KineticParts<X>,
    f: &[f64; FIELDS],
    station: &Station<f64>,
) -> KineticParts<[SVector<f64, VARS>; 4]> {
    inertia.like(kinetic_basis_gradients(f, station), || {
        let mut bases = kinetic_basis_gradients(&untilted(f), station);
        for basis in &mut bases {
            for slope in TILT_FIELDS {
                basis[slope] = 0.0;
            }
        }
        bases
    })
}

/// The section's rates' directions: for each rate variable ḟ_r (u̇, v̇, v̇′, ẇ, ẇ′, φ̇, in
/// the order of the rate fields), ∂/∂ḟ_r of the elastic axis's velocity and of the rates
/// of a and b, in hub axes. The velocities are linear in the rates, so these depend on the
/// displacements only; they are what turns the kinetic energy's quadratic form into its
/// gradient in the rates in closed form.
pub(crate) fn rate_directions<S: Kinematic>(
    f: &[S; FIELDS],
    station: &Station<S>,
) -> [[Vec3<S>; 3]; 6] {
    use field::*;
    let theta = station.pitch + f[PHI];
    let (s1, c1) = (theta.sin(), theta.cos());
    let (o, l) = (S::zero(), S::one());
    let a = [-f[V1] * c1 - f[W1] * s1, c1, s1];
    let b = [f[V1] * s1 - f[W1] * c1, -s1, c1];
    let minus_a = a.map(|x| -x);
    let zero = [o; 3];
    let blade: [[Vec3<S>; 3]; 6] = [
        [[l, o, o], zero, zero],
        [[o, l, o], zero, zero],
        [zero, [-c1, o, o], [s1, o, o]],
        [[o, o, l], zero, zero],
        [zero, [-s1, o, o], [-c1, o, o]],
        // A twist rate turns a towards b and b towards −a.
        [zero, b, minus_a],
    ];
    if station.precone == 0.0 {
        return blade;
    }
    blade.map(|r| r.map(|x| precone(&x, station)))
}

/// The kinetic energy's gradient in the six rates (u̇, v̇, v̇′, ẇ, ẇ′, φ̇), in closed form
/// from the section motion: ∂T/∂ḟ_r = Σ (∂V/∂ḟ_r)·(∂T/∂V) over the velocities v₀, v_a, v_b
/// of [`kinetic_energy`]. Linear in the mass moments, like the energy.
pub(crate) fn kinetic_rate_gradient<S: Kinematic>(
    m: &SectionMotion<S>,
    directions: &[[Vec3<S>; 3]; 6],
    moments: &MassMoments<S>,
) -> [S; 6] {
    // ∂T/∂v₀, ∂T/∂v_a, ∂T/∂v_b.
    let p0: Vec3<S> = vector(|i| moments.mass * m.v0[i] + moments.first * m.va[i]);
    let pa: Vec3<S> = vector(|i| moments.first * m.v0[i] + moments.chordwise * m.va[i]);
    let pb: Vec3<S> = m.vb.map(|x| x * moments.flapwise);
    // By reference: mapping the array by value would copy all of it first.
    per_rate(|r| {
        let [d0, da, db] = &directions[r];
        dot(d0, &p0) + dot(da, &pa) + dot(db, &pb)
    })
}

/// Linear momentum ∫ρV dA and angular momentum about the hub centre ∫ρ r × V dA per unit
/// length (or of a point mass), inertial, in rotating axes: what force summation needs.
pub(crate) fn momentum<S: Kinematic>(
    m: &SectionMotion<S>,
    moments: &MassMoments<S>,
) -> (Vec3<S>, Vec3<S>) {
    let linear: Vec3<S> = vector(|i| moments.mass * m.v0[i] + moments.first * m.va[i]);
    let (r0_v0, r0_va) = (cross(&m.r0, &m.v0), cross(&m.r0, &m.va));
    let (a_v0, a_va, b_vb) = (cross(&m.a, &m.v0), cross(&m.a, &m.va), cross(&m.b, &m.vb));
    let angular: Vec3<S> = vector(|i| {
        moments.mass * r0_v0[i]
            + moments.first * (r0_va[i] + a_v0[i])
            + moments.chordwise * a_va[i]
            + moments.flapwise * b_vb[i]
    });
    (linear, angular)
}

/// Cross product.
pub(crate) fn cross<S: Kinematic>(a: &Vec3<S>, b: &Vec3<S>) -> Vec3<S> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
