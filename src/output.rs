//! The outputs of an analysis by type: the trim, the tip response, the kept modes'
//! frequencies, the hub loads (mean, and the amplitude and cosine and sine parts of a
//! harmonic), one blade's root-load harmonics, and the damping of each mode.
//!
//! Each output's name (its [`Display`](fmt::Display) and [`FromStr`]) is the one the
//! problem files, checkpoints, JSON reports and committed results use (`fz_4p`,
//! `fz_4p_cos`, `frequency_lag_2`, `damping_ratio_torsion_1`, …), and an output orders
//! as its name does, so that a map keyed by outputs serialises exactly as the map keyed
//! by names it replaces. Where values and derivatives come from is
//! [`crate::sensitivity`]; this module only names.

use std::cmp::Ordering;
use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::analysis::COMPONENTS;
use crate::flight::TRIM_NAMES;
use crate::problem::ModeKind;
use crate::structure::DofKind;

/// One of the six load components, in the order of [`COMPONENTS`] (forces then
/// moments along x, y, z).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum LoadComponent {
    /// Force along x.
    Fx,
    /// Force along y.
    Fy,
    /// Force along z.
    Fz,
    /// Moment about x.
    Mx,
    /// Moment about y.
    My,
    /// Moment about z.
    Mz,
}

impl LoadComponent {
    /// Every component, in array order.
    pub const ALL: [LoadComponent; 6] = [
        LoadComponent::Fx,
        LoadComponent::Fy,
        LoadComponent::Fz,
        LoadComponent::Mx,
        LoadComponent::My,
        LoadComponent::Mz,
    ];

    /// The position in a six-component array ([`crate::analysis::Loads::to_array`]).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// `fx`, `fy`, …
    pub fn name(self) -> &'static str {
        COMPONENTS[self.index()]
    }
}

/// One of the six trim variables, in the order of [`crate::flight::Trim::to_array`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum TrimOutput {
    /// Collective at 0.75R.
    Theta75,
    /// Lateral cyclic.
    Theta1c,
    /// Longitudinal cyclic.
    Theta1s,
    /// Forward shaft tilt.
    AlphaS,
    /// Lateral shaft tilt.
    PhiS,
    /// Mean induced inflow ratio.
    Inflow,
}

impl TrimOutput {
    /// Every trim variable, in array order.
    pub const ALL: [TrimOutput; 6] = [
        TrimOutput::Theta75,
        TrimOutput::Theta1c,
        TrimOutput::Theta1s,
        TrimOutput::AlphaS,
        TrimOutput::PhiS,
        TrimOutput::Inflow,
    ];

    /// The position in the trim array.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Whether the output is an angle, reported in degrees (all but the inflow ratio).
    pub const fn in_degrees(self) -> bool {
        !matches!(self, TrimOutput::Inflow)
    }
}

/// Which part of a harmonic a hub-load output is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum HarmonicPart {
    /// √(c² + s²) (Eq. 31).
    Amplitude,
    /// The cosine part c.
    Cos,
    /// The sine part s.
    Sin,
}

/// One output of an analysis, named as reports name it.
///
/// Equality and order are those of the names: a map of outputs lists them as the map
/// of names every committed file holds (`frequency_lag_10` before `frequency_lag_2`).
#[derive(Debug, Clone, Copy)]
pub enum Output {
    /// A trim variable: `theta_75_deg`, …, `phi_s_deg` in degrees, `inflow`.
    Trim(TrimOutput),
    /// The tip flap w, lag v or torsion φ at an azimuth: `tip_flap_90deg`.
    Tip {
        /// [`DofKind::Flap`], [`DofKind::Lag`] or [`DofKind::Torsion`].
        kind: DofKind,
        /// The azimuth, degrees.
        azimuth_deg: f64,
    },
    /// A kept mode's rotating frequency, /rev: `frequency_lag_2`.
    Frequency {
        /// The kind of mode.
        kind: DofKind,
        /// 1 for the lowest of its kind.
        index: usize,
    },
    /// A fixed-frame mean hub load: `fz_mean`.
    MeanHubLoad(LoadComponent),
    /// A part of a fixed-frame hub-load harmonic: `fz_4p` (amplitude), `fz_4p_cos`,
    /// `fz_4p_sin`.
    HubLoad {
        /// The component.
        component: LoadComponent,
        /// The harmonic, /rev (N_b for the vibratory loads).
        harmonic: usize,
        /// Amplitude, cosine or sine part.
        part: HarmonicPart,
    },
    /// One blade's root load in the rotating frame at a harmonic, the signed mean at
    /// 0/rev and the amplitude above: `root_my_3p`.
    RootLoad {
        /// The component.
        component: LoadComponent,
        /// The harmonic, /rev.
        harmonic: usize,
    },
    /// The real part of a mode's characteristic exponent, /rev: `real_part_lag_1`.
    RealPart {
        /// The kind of mode.
        kind: DofKind,
        /// 1 for the lowest of its kind.
        index: usize,
    },
    /// A mode's damping ratio: `damping_ratio_torsion_1`.
    DampingRatio {
        /// The kind of mode.
        kind: DofKind,
        /// 1 for the lowest of its kind.
        index: usize,
    },
}

/// The tip-response components, in the order of
/// [`crate::response::ForwardFlight::tip_response`].
pub(crate) const TIP_KINDS: [DofKind; 3] = [DofKind::Flap, DofKind::Lag, DofKind::Torsion];

/// The kind of mode a constraint names is the dof kind that labels the modes.
impl From<ModeKind> for DofKind {
    fn from(kind: ModeKind) -> Self {
        match kind {
            ModeKind::Flap => DofKind::Flap,
            ModeKind::Lag => DofKind::Lag,
            ModeKind::Torsion => DofKind::Torsion,
            ModeKind::Axial => DofKind::Axial,
        }
    }
}

impl Output {
    /// The amplitude of a fixed-frame hub-load harmonic: `fz_4p` for harmonic 4.
    pub const fn hub_load(component: LoadComponent, harmonic: usize) -> Self {
        Output::HubLoad {
            component,
            harmonic,
            part: HarmonicPart::Amplitude,
        }
    }

    /// A kept mode's frequency: `frequency_lag_2`.
    pub const fn frequency(kind: DofKind, index: usize) -> Self {
        Output::Frequency { kind, index }
    }

    /// A root-load harmonic: `root_my_3p`.
    pub const fn root_load(component: LoadComponent, harmonic: usize) -> Self {
        Output::RootLoad {
            component,
            harmonic,
        }
    }

    /// The name, as [`Display`](fmt::Display) prints it.
    pub fn name(&self) -> String {
        let mode = |quantity: &str, kind: DofKind, index: usize| {
            format!("{quantity}_{}_{index}", kind.name())
        };
        match *self {
            Output::Trim(t) if t.in_degrees() => format!("{}_deg", TRIM_NAMES[t.index()]),
            Output::Trim(t) => TRIM_NAMES[t.index()].to_string(),
            Output::Tip { kind, azimuth_deg } => {
                format!("tip_{}_{azimuth_deg}deg", kind.name())
            }
            Output::Frequency { kind, index } => mode("frequency", kind, index),
            Output::MeanHubLoad(c) => format!("{}_mean", c.name()),
            Output::HubLoad {
                component,
                harmonic,
                part,
            } => {
                let part = match part {
                    HarmonicPart::Amplitude => "",
                    HarmonicPart::Cos => "_cos",
                    HarmonicPart::Sin => "_sin",
                };
                format!("{}_{harmonic}p{part}", component.name())
            }
            Output::RootLoad {
                component,
                harmonic,
            } => format!("root_{}_{harmonic}p", component.name()),
            Output::RealPart { kind, index } => mode("real_part", kind, index),
            Output::DampingRatio { kind, index } => mode("damping_ratio", kind, index),
        }
    }

    /// Reads a name, perhaps not in its canonical spelling (which [`FromStr`] insists
    /// on).
    fn read(s: &str) -> Option<Output> {
        let component = |c: &str| LoadComponent::ALL.into_iter().find(|k| k.name() == c);
        let harmonic = |n: &str| n.strip_suffix('p')?.parse::<usize>().ok();
        let mode = |rest: &str| {
            let (kind, index) = rest.rsplit_once('_')?;
            Some((DofKind::from_name(kind)?, index.parse::<usize>().ok()?))
        };
        if let Some(rest) = s.strip_prefix("tip_") {
            let (kind, azimuth) = rest.strip_suffix("deg")?.split_once('_')?;
            let kind = DofKind::from_name(kind).filter(|k| TIP_KINDS.contains(k))?;
            let azimuth_deg = azimuth.parse().ok()?;
            return Some(Output::Tip { kind, azimuth_deg });
        }
        if let Some(rest) = s.strip_prefix("frequency_") {
            let (kind, index) = mode(rest)?;
            return Some(Output::Frequency { kind, index });
        }
        if let Some(rest) = s.strip_prefix("real_part_") {
            let (kind, index) = mode(rest)?;
            return Some(Output::RealPart { kind, index });
        }
        if let Some(rest) = s.strip_prefix("damping_ratio_") {
            let (kind, index) = mode(rest)?;
            return Some(Output::DampingRatio { kind, index });
        }
        if let Some(rest) = s.strip_prefix("root_") {
            let (c, n) = rest.split_once('_')?;
            return Some(Output::root_load(component(c)?, harmonic(n)?));
        }
        if let Some(t) = TrimOutput::ALL
            .into_iter()
            .find(|t| Output::Trim(*t).name() == s)
        {
            return Some(Output::Trim(t));
        }
        let (c, rest) = s.split_once('_')?;
        let component = component(c)?;
        if rest == "mean" {
            return Some(Output::MeanHubLoad(component));
        }
        let (n, part) = match rest.split_once('_') {
            None => (rest, HarmonicPart::Amplitude),
            Some((n, "cos")) => (n, HarmonicPart::Cos),
            Some((n, "sin")) => (n, HarmonicPart::Sin),
            Some(_) => return None,
        };
        Some(Output::HubLoad {
            component,
            harmonic: harmonic(n)?,
            part,
        })
    }
}

impl fmt::Display for Output {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // pad, not write: tables align names with `{:<24}`.
        f.pad(&self.name())
    }
}

/// A name that is no output's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{0:?} is not an output: outputs are named as `rotoropt sensitivity` prints them, e.g. \
     fz_4p, fz_4p_cos, fz_4p_sin, fz_mean, root_my_3p, frequency_lag_2, real_part_lag_1, \
     damping_ratio_torsion_1, tip_flap_0deg, theta_75_deg, inflow"
)]
pub struct UnknownOutput(pub String);

impl FromStr for Output {
    type Err = UnknownOutput;

    /// Only the canonical spelling is an output's name (not `frequency_lag_02`,
    /// `tip_flap_90.0deg`), so that a name read is the name printed and two spellings
    /// never make two keys of one output.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Output::read(s)
            .filter(|o| o.name() == s)
            .ok_or_else(|| UnknownOutput(s.to_string()))
    }
}

impl PartialEq for Output {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Output {}

impl PartialOrd for Output {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Output {
    /// The names' order: files list outputs alphabetically by name, and a map keyed by
    /// outputs must list them as they do (no order of the fields does: `fz_4p` sorts
    /// between `frequency_torsion_1` and `fz_4p_cos`, `frequency_lag_10` before
    /// `frequency_lag_2`). Equal names are the same output, the tip azimuth included.
    fn cmp(&self, other: &Self) -> Ordering {
        self.name().cmp(&other.name())
    }
}

impl Serialize for Output {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Output {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let name = String::deserialize(deserializer)?;
        name.parse().map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_read_back_as_the_same_output() {
        let mut outputs: Vec<Output> = TrimOutput::ALL.into_iter().map(Output::Trim).collect();
        for kind in [
            DofKind::Axial,
            DofKind::Lag,
            DofKind::Flap,
            DofKind::Torsion,
        ] {
            for index in [1, 2, 10] {
                outputs.push(Output::frequency(kind, index));
                outputs.push(Output::RealPart { kind, index });
                outputs.push(Output::DampingRatio { kind, index });
            }
        }
        for kind in TIP_KINDS {
            for azimuth_deg in [0.0, 90.0, 22.5, -45.0, 1e-3] {
                outputs.push(Output::Tip { kind, azimuth_deg });
            }
        }
        for c in LoadComponent::ALL {
            outputs.push(Output::MeanHubLoad(c));
            for n in [0, 3, 4, 12] {
                outputs.push(Output::root_load(c, n));
                for part in [
                    HarmonicPart::Amplitude,
                    HarmonicPart::Cos,
                    HarmonicPart::Sin,
                ] {
                    outputs.push(Output::HubLoad {
                        component: c,
                        harmonic: n,
                        part,
                    });
                }
            }
        }
        for o in &outputs {
            let name = o.to_string();
            let read: Output = name.parse().unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(read.name(), name);
            // Structurally the same output, not merely one of the same name.
            assert_eq!(format!("{read:?}"), format!("{o:?}"));
        }
        let mut names: Vec<String> = outputs.iter().map(Output::name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), outputs.len(), "two outputs share a name");
    }

    #[test]
    fn todays_names_are_spelled_as_before() {
        let cases = [
            (Output::Trim(TrimOutput::Theta75), "theta_75_deg"),
            (Output::Trim(TrimOutput::PhiS), "phi_s_deg"),
            (Output::Trim(TrimOutput::Inflow), "inflow"),
            (
                Output::Tip {
                    kind: DofKind::Flap,
                    azimuth_deg: 0.0,
                },
                "tip_flap_0deg",
            ),
            (Output::frequency(DofKind::Lag, 2), "frequency_lag_2"),
            (Output::MeanHubLoad(LoadComponent::Fz), "fz_mean"),
            (Output::hub_load(LoadComponent::Fz, 4), "fz_4p"),
            (
                Output::HubLoad {
                    component: LoadComponent::Mx,
                    harmonic: 4,
                    part: HarmonicPart::Sin,
                },
                "mx_4p_sin",
            ),
            (Output::root_load(LoadComponent::My, 0), "root_my_0p"),
            (
                Output::DampingRatio {
                    kind: DofKind::Torsion,
                    index: 1,
                },
                "damping_ratio_torsion_1",
            ),
            (
                Output::RealPart {
                    kind: DofKind::Lag,
                    index: 1,
                },
                "real_part_lag_1",
            ),
        ];
        for (output, name) in cases {
            assert_eq!(output.to_string(), name);
        }
        assert_eq!(
            format!("{:<8}|", Output::hub_load(LoadComponent::Fz, 4)),
            "fz_4p   |"
        );
    }

    #[test]
    fn other_spellings_are_refused() {
        for name in [
            "",
            "fz",
            "fz_4",
            "fz_4p_tan",
            "fz_4p_cos_sin",
            "fw_4p",
            "fz_+4p",
            "fz_04p",
            "root_my",
            "root_my_3",
            "frequency_lag",
            "frequency_lag_02",
            "frequency_bending_1",
            "tip_axial_0deg",
            "tip_flap_90.0deg",
            "tip_flap_0",
            "theta_75",
            "inflow_deg",
            "damping_ratio_lag_x",
        ] {
            let e = name.parse::<Output>().expect_err(name);
            assert_eq!(e, UnknownOutput(name.to_string()));
            assert!(e.to_string().contains("frequency_lag_2"), "{e}");
        }
    }

    #[test]
    fn outputs_order_as_their_names() {
        let names = [
            "damping_ratio_lag_1",
            "frequency_lag_10",
            "frequency_lag_2",
            "fx_4p",
            "fx_4p_cos",
            "fx_4p_sin",
            "fx_mean",
            "fz_4p",
            "inflow",
            "root_fx_0p",
            "theta_1c_deg",
            "tip_flap_0deg",
            "tip_flap_90deg",
        ];
        let mut outputs: Vec<Output> = names.iter().rev().map(|n| n.parse().unwrap()).collect();
        outputs.sort();
        let sorted: Vec<String> = outputs.iter().map(Output::name).collect();
        assert_eq!(sorted, names);
    }
}
