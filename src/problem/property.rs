//! The section properties of an element: one type for what the problem file, the
//! structure's derivatives, the design variables and the sweeps name, with which of them
//! can be a design variable.

use std::borrow::Cow;

use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};
use serde::{Deserialize, Deserializer, Serialize};

use super::ElementProperties;

/// A section property of one element, by its problem-file name (`ei_lag`, `k_m1`, …).
/// Derivatives can be taken with respect to every one of them; those in
/// [`Property::DESIGN_VARIABLES`] can also be design variables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Property {
    /// Structural mass per length.
    Mass,
    /// Flap bending stiffness.
    EiFlap,
    /// Lag bending stiffness.
    EiLag,
    /// Torsional stiffness.
    Gj,
    /// Axial stiffness.
    Ea,
    /// Tension-torsion radius k_A.
    KA,
    /// Flapwise mass radius k_m1.
    KM1,
    /// Chordwise mass radius k_m2.
    KM2,
    /// Centre of gravity offset.
    CgOffset,
    /// Tension axis offset.
    TensionOffset,
    /// Non-structural mass.
    Nsm,
    /// Chordwise offset of the non-structural mass.
    NsmOffset,
}

impl Property {
    /// Every property, in a fixed order.
    pub const ALL: [Property; 12] = [
        Property::Mass,
        Property::EiFlap,
        Property::EiLag,
        Property::Gj,
        Property::Ea,
        Property::KA,
        Property::KM1,
        Property::KM2,
        Property::CgOffset,
        Property::TensionOffset,
        Property::Nsm,
        Property::NsmOffset,
    ];

    /// The properties that can be design variables (Lim & Chopra's generic-beam
    /// variables, and the chordwise mass radius of gyration k_m2, which moves the
    /// torsional inertia without moving the c.g.), in the order the schema lists them. The one list: the problem file's
    /// `design_variables[].kind`, its schema, the optimiser's per-property plots and
    /// `compare`'s charts all follow it, and every computation that takes a design
    /// variable handles every [`Property`], so adding one here is all the code needs.
    pub const DESIGN_VARIABLES: [Property; 7] = [
        Property::Nsm,
        Property::NsmOffset,
        Property::CgOffset,
        Property::EiFlap,
        Property::EiLag,
        Property::Gj,
        Property::KM2,
    ];

    /// Whether the property can be a design variable ([`Property::DESIGN_VARIABLES`]).
    pub fn is_design_variable(self) -> bool {
        Property::DESIGN_VARIABLES.contains(&self)
    }

    /// The problem-file name of the property.
    pub fn name(self) -> &'static str {
        match self {
            Property::Mass => "mass",
            Property::EiFlap => "ei_flap",
            Property::EiLag => "ei_lag",
            Property::Gj => "gj",
            Property::Ea => "ea",
            Property::KA => "k_a",
            Property::KM1 => "k_m1",
            Property::KM2 => "k_m2",
            Property::CgOffset => "cg_offset",
            Property::TensionOffset => "tension_offset",
            Property::Nsm => "nsm",
            Property::NsmOffset => "nsm_offset",
        }
    }

    /// What the property is, as the schema describes a design variable of it.
    pub fn description(self) -> &'static str {
        match self {
            Property::Mass => "Structural mass per length of the element (`mass`).",
            Property::EiFlap => "Flap bending stiffness (`ei_flap`).",
            Property::EiLag => "Lag bending stiffness (`ei_lag`).",
            Property::Gj => "Torsional stiffness (`gj`).",
            Property::Ea => "Axial stiffness (`ea`).",
            Property::KA => "Tension-torsion radius (`k_a`).",
            Property::KM1 => "Flapwise mass radius of gyration (`k_m1`).",
            Property::KM2 => "Chordwise mass radius of gyration (`k_m2`).",
            Property::CgOffset => "The section c.g. offset (`cg_offset`).",
            Property::TensionOffset => "The tension axis offset (`tension_offset`).",
            Property::Nsm => "Non-structural mass of the element (`nsm`).",
            Property::NsmOffset => "Its chordwise offset (`nsm_offset`).",
        }
    }

    /// The property with this problem-file name.
    pub fn from_name(name: &str) -> Option<Property> {
        Property::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The property's value in an element of the problem file.
    pub fn value(self, e: &ElementProperties) -> f64 {
        match self {
            Property::Mass => e.mass,
            Property::EiFlap => e.ei_flap,
            Property::EiLag => e.ei_lag,
            Property::Gj => e.gj,
            Property::Ea => e.ea,
            Property::KA => e.k_a,
            Property::KM1 => e.k_m1,
            Property::KM2 => e.k_m2,
            Property::CgOffset => e.cg_offset,
            Property::TensionOffset => e.tension_offset,
            Property::Nsm => e.nsm,
            Property::NsmOffset => e.nsm_offset,
        }
    }

    /// A mutable reference to the property in an element of the problem file.
    pub fn value_mut(self, e: &mut ElementProperties) -> &mut f64 {
        match self {
            Property::Mass => &mut e.mass,
            Property::EiFlap => &mut e.ei_flap,
            Property::EiLag => &mut e.ei_lag,
            Property::Gj => &mut e.gj,
            Property::Ea => &mut e.ea,
            Property::KA => &mut e.k_a,
            Property::KM1 => &mut e.k_m1,
            Property::KM2 => &mut e.k_m2,
            Property::CgOffset => &mut e.cg_offset,
            Property::TensionOffset => &mut e.tension_offset,
            Property::Nsm => &mut e.nsm,
            Property::NsmOffset => &mut e.nsm_offset,
        }
    }
}

/// Reads a design variable's `kind`: a [`Property`] that can be a design variable,
/// refused otherwise with serde's own wording, so the message lists what is allowed.
pub(super) fn design_variable_kind<'de, D: Deserializer<'de>>(
    deserializer: D,
) -> Result<Property, D::Error> {
    let name = String::deserialize(deserializer)?;
    Property::DESIGN_VARIABLES
        .into_iter()
        .find(|p| p.name() == name)
        .ok_or_else(|| {
            let allowed: Vec<String> = Property::DESIGN_VARIABLES
                .iter()
                .map(|p| format!("`{}`", p.name()))
                .collect();
            serde::de::Error::custom(format!(
                "unknown variant `{name}`, expected one of {}",
                allowed.join(", ")
            ))
        })
}

/// The schema of a design variable's `kind` (the definition `DesignKind`): one string
/// constant per [`Property::DESIGN_VARIABLES`].
pub(super) struct DesignKind;

impl JsonSchema for DesignKind {
    fn schema_name() -> Cow<'static, str> {
        "DesignKind".into()
    }

    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        let one_of: Vec<Schema> = Property::DESIGN_VARIABLES
            .iter()
            .map(|p| {
                json_schema!({
                    "description": p.description(),
                    "type": "string",
                    "const": p.name(),
                })
            })
            .collect();
        json_schema!({
            "description": "The kinds of design variable (Lim & Chopra's generic-beam variables).",
            "oneOf": one_of,
        })
    }
}
