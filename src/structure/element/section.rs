//! The section's properties ([`Section`]) and the moments of its mass and stiffness
//! that the energies are written in, and where along the blade it is ([`Station`]).

use num_dual::DualNum;

use super::KineticParts;

/// Properties of a beam section, generic over the number type so that design
/// derivatives come from dual numbers.
///
/// Chordwise offsets are from the elastic axis, positive towards the leading edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Section<T> {
    /// Mass per length m.
    pub mass: T,
    /// Flap bending stiffness EI_y.
    pub ei_flap: T,
    /// Lag bending stiffness EI_z.
    pub ei_lag: T,
    /// Torsional stiffness GJ.
    pub gj: T,
    /// Axial stiffness EA.
    pub ea: T,
    /// Modulus-weighted polar radius of gyration k_A.
    pub k_a: T,
    /// Flapwise mass radius of gyration k_m1, about the section c.g.
    pub k_m1: T,
    /// Chordwise mass radius of gyration k_m2, about the section c.g.
    pub k_m2: T,
    /// Centre of gravity offset e_g.
    pub cg_offset: T,
    /// Tension-axis offset e_A.
    pub tension_offset: T,
}

/// Mass moments of a section (or a point mass) about the elastic axis: what the kinetic
/// energy needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MassMoments<T> {
    /// ∫ρ dA (a point mass: its mass).
    pub mass: T,
    /// ∫ρη dA: the chordwise first moment m·e_g.
    pub first: T,
    /// ∫ρη² dA: chordwise second moment about the elastic axis.
    pub chordwise: T,
    /// ∫ρζ² dA: flapwise second moment.
    pub flapwise: T,
}

impl<T: Copy> Section<T> {
    /// The section in another number type.
    pub(crate) fn map<S>(&self, f: impl Fn(T) -> S) -> Section<S> {
        Section {
            mass: f(self.mass),
            ei_flap: f(self.ei_flap),
            ei_lag: f(self.ei_lag),
            gj: f(self.gj),
            ea: f(self.ea),
            k_a: f(self.k_a),
            k_m1: f(self.k_m1),
            k_m2: f(self.k_m2),
            cg_offset: f(self.cg_offset),
            tension_offset: f(self.tension_offset),
        }
    }
}

impl<T: DualNum<Primitive = f64> + Copy> Section<T> {
    /// The section's mass moments about the elastic axis. The radii of gyration are taken
    /// about the c.g., so moving the c.g. moves the inertia about the elastic axis too
    /// (parallel axes).
    pub(crate) fn mass_moments(&self) -> MassMoments<T> {
        let m = self.mass;
        MassMoments {
            mass: m,
            first: m * self.cg_offset,
            chordwise: m * (self.k_m2 * self.k_m2 + self.cg_offset * self.cg_offset),
            flapwise: m * self.k_m1 * self.k_m1,
        }
    }

    /// The section's mass moments split between the parts of its kinetic energy
    /// ([`KineticParts`]): all in the part that follows the whole section motion with the
    /// bending rotary inertia, or without it the radii of gyration's parts (m k_m2²
    /// chordwise, m k_m1² flapwise) in the [`TorsionalKinetic`](super::TorsionalKinetic) part. The c.g. offset's
    /// part m e_g² of the chordwise moment is the c.g.'s own motion, not a rotary inertia,
    /// and keeps the whole motion either way.
    pub(crate) fn inertia(&self, bending_rotary_inertia: bool) -> KineticParts<MassMoments<T>> {
        let full = self.mass_moments();
        if bending_rotary_inertia {
            return KineticParts::whole(full);
        }
        let rotary = MassMoments {
            mass: T::zero(),
            first: T::zero(),
            chordwise: self.mass * self.k_m2 * self.k_m2,
            flapwise: self.mass * self.k_m1 * self.k_m1,
        };
        let translation = MassMoments {
            chordwise: full.chordwise - rotary.chordwise,
            flapwise: T::zero(),
            ..full
        };
        KineticParts {
            whole: translation,
            torsional: Some(rotary),
        }
    }

    /// The section's stiffness moments.
    pub(crate) fn stiffness_moments(&self) -> StiffnessMoments<T> {
        StiffnessMoments {
            axial: self.ea,
            axial_offset: self.ea * self.tension_offset,
            axial_polar: self.ea * self.k_a * self.k_a,
            lag: self.ei_lag,
            flap: self.ei_flap,
            torsion: self.gj,
        }
    }
}

impl<T: DualNum<Primitive = f64> + Copy> MassMoments<T> {
    /// A point mass at chordwise offset `offset` from the elastic axis.
    pub(crate) fn point(mass: T, offset: T) -> Self {
        MassMoments {
            mass,
            first: mass * offset,
            chordwise: mass * offset * offset,
            flapwise: T::zero(),
        }
    }

    /// The moments in another number type.
    pub(crate) fn map<S>(&self, f: impl Fn(T) -> S) -> MassMoments<S> {
        MassMoments {
            mass: f(self.mass),
            first: f(self.first),
            chordwise: f(self.chordwise),
            flapwise: f(self.flapwise),
        }
    }

    /// Mass, first, chordwise and flapwise moment, in the order of [`kinetic_bases`](super::kinetic_bases).
    pub(crate) fn to_array(self) -> [T; 4] {
        [self.mass, self.first, self.chordwise, self.flapwise]
    }

    /// The moments from [`Self::to_array`]'s order.
    pub(crate) fn from_array([mass, first, chordwise, flapwise]: [T; 4]) -> Self {
        MassMoments {
            mass,
            first,
            chordwise,
            flapwise,
        }
    }
}

/// Modulus-weighted moments of a section: what the strain energy needs. The strain
/// energy is linear in them, as the kinetic energy is in the [`MassMoments`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StiffnessMoments<T> {
    /// EA.
    pub axial: T,
    /// EA e_A: the tension axis's chordwise moment.
    pub axial_offset: T,
    /// EA k_A²: the tension–torsion moment.
    pub axial_polar: T,
    /// EI_z (lag).
    pub lag: T,
    /// EI_y (flap).
    pub flap: T,
    /// GJ.
    pub torsion: T,
}

impl<T: Copy> StiffnessMoments<T> {
    /// The moments in another number type.
    pub(crate) fn map<S>(&self, f: impl Fn(T) -> S) -> StiffnessMoments<S> {
        StiffnessMoments {
            axial: f(self.axial),
            axial_offset: f(self.axial_offset),
            axial_polar: f(self.axial_polar),
            lag: f(self.lag),
            flap: f(self.flap),
            torsion: f(self.torsion),
        }
    }
}

/// Where a section is and how it is pitched: what the density needs besides the fields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Station<T> {
    /// Spanwise position x of the elastic axis, undeformed.
    pub x: f64,
    /// Geometric pitch θ = collective + cyclic + built-in twist, radians.
    pub pitch: T,
    /// Rate of the geometric pitch dθ/dψ (the cyclic pitch turns the section).
    pub pitch_rate: T,
    /// Built-in twist rate θ′.
    pub twist_rate: T,
    /// Precone β_p, radians.
    pub precone: f64,
    /// Rotor speed as a fraction of the reference speed Ω (1 in the design condition; the
    /// fan diagram varies it).
    pub rotation: f64,
}
