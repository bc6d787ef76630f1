//! The units a problem file is written in, and the reference quantities that turn a
//! dimensional (SI) value into the non-dimensional one the analysis uses.
//!
//! A file is non-dimensional unless its top-level `"units"` says `"si"`. In SI every
//! reference follows from three: the radius R, the rotor speed Ω and the reference mass
//! per length m0 ([`Reference`]); each dimensional kind of field is one [`Quantity`],
//! divided by its unit in these to give the non-dimensional value (UMARC's and Lim &
//! Chopra's: lengths by R, mass per length by m0, EI and GJ by m0Ω²R⁴, forces and EA by
//! m0Ω²R², moments by m0Ω²R³, point masses by m0R).

use schemars::JsonSchema;
use serde::de::{DeserializeSeed, IgnoredAny, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};

/// The value of `"units"` in a non-dimensional file (the default when it is absent).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum NondimensionalUnits {
    /// Every quantity non-dimensional, as in UMARC (the default).
    Nondimensional,
}

/// The value of `"units"` in an SI file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SiUnits {
    /// The rotor, blade and flight sections dimensional, in SI units.
    Si,
}

/// What `"units"` a file declares, read before the file is parsed as either kind.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Declared {
    /// No `"units"` field, or the document could not be read as far as one.
    Absent,
    /// `"units"` with this value (checked by the caller).
    Value(serde_json::Value),
}

/// The top-level `"units"` of a JSON document, if it has one before any syntax error:
/// the value is kept as soon as it is read, so that an SI file broken further on is
/// still reported as an SI file, in its own field names.
pub(super) fn declared_units(text: &str) -> Declared {
    let mut found = None;
    let mut deserializer = serde_json::Deserializer::from_str(text);
    // Whatever error ends the scan is the parser's to report, in the path it takes.
    let _ = UnitsScan(&mut found).deserialize(&mut deserializer);
    found.map_or(Declared::Absent, Declared::Value)
}

/// Visits the top-level object, keeping the value of `"units"` and skipping the rest.
struct UnitsScan<'a>(&'a mut Option<serde_json::Value>);

impl<'de> DeserializeSeed<'de> for UnitsScan<'_> {
    type Value = ();

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        deserializer.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for UnitsScan<'_> {
    type Value = ();

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("a problem file's top-level object")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        while let Some(key) = map.next_key::<String>()? {
            if key == "units" && self.0.is_none() {
                *self.0 = Some(map.next_value()?);
            } else {
                map.next_value::<IgnoredAny>()?;
            }
        }
        Ok(())
    }
}

/// The three reference quantities of an SI file: every other unit follows from them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    /// Rotor radius R, m.
    pub radius_m: f64,
    /// Rotor speed Ω, rad/s.
    pub rotor_speed_rad_s: f64,
    /// Reference mass per length m0, kg/m.
    pub mass_per_length_kg_m: f64,
}

impl Reference {
    /// The unit of force, m0Ω²R², N (also that of the axial stiffness EA).
    pub fn force(&self) -> f64 {
        self.mass_per_length_kg_m * self.rotor_speed_rad_s.powi(2) * self.radius_m.powi(2)
    }

    /// The unit of moment, m0Ω²R³, N m.
    pub fn moment(&self) -> f64 {
        self.force() * self.radius_m
    }

    /// The value in SI of a non-dimensional `value` of `quantity`.
    pub fn to_si(&self, quantity: Quantity, value: f64) -> f64 {
        value * quantity.unit(self)
    }

    /// The non-dimensional value of an SI `value` of `quantity`.
    pub fn to_nondimensional(&self, quantity: Quantity, value: f64) -> f64 {
        value / quantity.unit(self)
    }
}

/// A dimensional kind of field in an SI file, by the reference it is divided by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// A length (element lengths, chord, offsets, radii of gyration, c.g. position), m,
    /// by R.
    Length,
    /// A mass per length, kg/m, by m0.
    MassPerLength,
    /// A bending or torsional stiffness EI, GJ, N m², by m0Ω²R⁴.
    BendingStiffness,
    /// A force (the gross weight) or the axial stiffness EA, N, by m0Ω²R².
    Force,
    /// A hinge spring, N m/rad, by m0Ω²R³ per radian.
    HingeSpring,
    /// A point mass, kg, by m0R.
    PointMass,
    /// The fuselage's flat-plate area f, m², by the disc area πR².
    DiscArea,
    /// The air density, kg/m³, by m0/R² (in which the code's ρ is γ/(3ac)).
    Density,
    /// The flight speed, m/s, by the tip speed ΩR.
    Speed,
}

impl Quantity {
    /// Its SI unit as messages write it.
    pub fn si_unit(self) -> &'static str {
        match self {
            Quantity::Length => "m",
            Quantity::MassPerLength => "kg/m",
            Quantity::BendingStiffness => "N m^2",
            Quantity::Force => "N",
            Quantity::HingeSpring => "N m/rad",
            Quantity::PointMass => "kg",
            Quantity::DiscArea => "m^2",
            Quantity::Density => "kg/m^3",
            Quantity::Speed => "m/s",
        }
    }

    /// The reference it is divided by, as messages write it.
    pub fn reference_name(self) -> &'static str {
        match self {
            Quantity::Length => "R",
            Quantity::MassPerLength => "m0",
            Quantity::BendingStiffness => "m0Ω²R⁴",
            Quantity::Force => "m0Ω²R²",
            Quantity::HingeSpring => "m0Ω²R³",
            Quantity::PointMass => "m0R",
            Quantity::DiscArea => "πR²",
            Quantity::Density => "m0/R²",
            Quantity::Speed => "ΩR",
        }
    }

    /// That reference's value in SI for `r`.
    fn unit(self, r: &Reference) -> f64 {
        let (m0, omega, radius) = (r.mass_per_length_kg_m, r.rotor_speed_rad_s, r.radius_m);
        match self {
            Quantity::Length => radius,
            Quantity::MassPerLength => m0,
            Quantity::BendingStiffness => r.force() * radius * radius,
            Quantity::Force => r.force(),
            Quantity::HingeSpring => r.moment(),
            Quantity::PointMass => m0 * radius,
            Quantity::DiscArea => std::f64::consts::PI * radius * radius,
            Quantity::Density => m0 / (radius * radius),
            Quantity::Speed => omega * radius,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_are_found_before_a_later_syntax_error_and_not_inside_sections() {
        let si = serde_json::json!("si");
        assert_eq!(
            declared_units(r#"{"units": "si", "rotor": {"#),
            Declared::Value(si.clone())
        );
        assert_eq!(
            declared_units(r#"{"rotor": {"units": "si"}, "units": "si"}"#),
            Declared::Value(si)
        );
        assert_eq!(
            declared_units(r#"{"rotor": {"units": "si"}}"#),
            Declared::Absent
        );
        assert_eq!(declared_units("[1, 2]"), Declared::Absent);
        assert_eq!(declared_units("{"), Declared::Absent);
    }

    #[test]
    fn units_are_the_papers() {
        let r = Reference {
            radius_m: 2.0,
            rotor_speed_rad_s: 3.0,
            mass_per_length_kg_m: 5.0,
        };
        let unit = |q| r.to_si(q, 1.0);
        assert_eq!(unit(Quantity::Length), 2.0);
        assert_eq!(unit(Quantity::MassPerLength), 5.0);
        assert_eq!(unit(Quantity::BendingStiffness), 5.0 * 9.0 * 16.0);
        assert_eq!(unit(Quantity::Force), 5.0 * 9.0 * 4.0);
        assert_eq!(unit(Quantity::HingeSpring), 5.0 * 9.0 * 8.0);
        assert_eq!(r.moment(), 5.0 * 9.0 * 8.0);
        assert_eq!(unit(Quantity::PointMass), 10.0);
        assert_eq!(unit(Quantity::DiscArea), std::f64::consts::PI * 4.0);
        assert_eq!(unit(Quantity::Density), 5.0 / 4.0);
        assert_eq!(unit(Quantity::Speed), 6.0);
        assert_eq!(r.to_nondimensional(Quantity::Force, 180.0), 1.0);
    }
}
