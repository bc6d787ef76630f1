//! What drives each hub load: the N_b/rev hub loads of a trimmed analysis split two
//! ways (`rotoropt analyze --json`, `hub_load_breakdown`).
//!
//! By integral: the force summation F = ∫(f_aero − ṗ_am) dx + ∫(−k×P − Ṗ) dx is the sum
//! of an aerodynamic integral (the airloads, and the apparent mass of the air, whose
//! momentum p_am is carried with the airloads because it is the air's, not the blade's)
//! and an inertial one (the blade's own momentum). Each is summed apart over the same
//! time points, so the two add up to the total to round-off.
//!
//! By mode: the force summation linearised about the blade at rest at its mean
//! deflection (the static part of the trimmed state: every mode's mean coordinate, the
//! trim held), applied to one mode's coordinate history at a time (its oscillation about
//! the mean, its rate, and its acceleration from the equations of motion). That is the
//! mode's first-order part of the load. What no single mode carries is the remainder:
//! the loads of the blade held at its mean deflection (the airloads' azimuthal
//! variation in forward flight, with no vibration at all; `static_part`) plus the
//! products of two modes' motions and higher terms. The mean deflection, not the
//! undeformed blade, is the state linearised about because the blade vibrates about it:
//! a lag mode oscillating on the coned blade moves the vertical shear in proportion to
//! the coning, a product that about the undeformed blade no mode's first-order part
//! would hold. At the baseline the products of modes left over are, as shares of each
//! 4P load, 0.022 of F_z, 0.049 of M_x and M_y and 0.39 of M_z about the mean
//! deflection, against 0.025, 0.13 and 0.66 about the undeformed blade (F_x and F_y:
//! 0.23 and 0.17 against 0.20 and 0.18).

use std::path::Path;

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::plots::{self, Arrow, PhasorChart, PlotError};

use super::{Analysis, COMPONENTS};
use crate::response::LoadHarmonics;

/// One harmonic of one load as its cosine and sine parts, f = c cos nψ + s sin nψ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Phasor {
    /// Cosine part c.
    pub cos: f64,
    /// Sine part s.
    pub sin: f64,
}

impl Phasor {
    /// The zero phasor.
    pub const ZERO: Phasor = Phasor { cos: 0.0, sin: 0.0 };

    /// Amplitude √(c² + s²).
    pub fn amplitude(self) -> f64 {
        self.cos.hypot(self.sin)
    }

    /// Phase φ in degrees, f = A cos(nψ − φ).
    pub(crate) fn phase_deg(self) -> f64 {
        self.sin.atan2(self.cos).to_degrees()
    }

    /// The sum.
    pub fn plus(self, other: Phasor) -> Phasor {
        Phasor {
            cos: self.cos + other.cos,
            sin: self.sin + other.sin,
        }
    }

    /// The difference.
    pub fn minus(self, other: Phasor) -> Phasor {
        Phasor {
            cos: self.cos - other.cos,
            sin: self.sin - other.sin,
        }
    }

    /// The component of `self` along `direction`: how much `self` adds to the amplitude
    /// of a load whose phasor points along `direction` (to first order).
    pub fn along(self, direction: Phasor) -> f64 {
        let a = direction.amplitude();
        if a == 0.0 {
            return 0.0;
        }
        (self.cos * direction.cos + self.sin * direction.sin) / a
    }

    /// The angle between two phasors, degrees, 0 to 180: below 90 they add, above it
    /// they cancel.
    pub fn angle_deg_to(self, other: Phasor) -> f64 {
        let d = (self.phase_deg() - other.phase_deg()).rem_euclid(360.0);
        if d > 180.0 { 360.0 - d } else { d }
    }

    /// A load's (cos, sin) from component `k` of a harmonic's parts.
    fn of(parts: &([f64; 6], [f64; 6]), k: usize) -> Phasor {
        Phasor {
            cos: parts.0[k],
            sin: parts.1[k],
        }
    }
}

/// One mode's first-order part of a load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModalPart {
    /// The mode, named as `rotoropt modes` names it ("lag 2").
    pub mode: String,
    /// Its rotating natural frequency, /rev.
    pub frequency_per_rev: f64,
    /// Its part of the load.
    pub load: Phasor,
    /// Of which the aerodynamic integral's (with the apparent mass of the air).
    pub aerodynamic: Phasor,
    /// Of which the inertial integral's.
    pub inertial: Phasor,
}

/// One load's N_b/rev harmonic, split two ways.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoadBreakdown {
    /// The load, as the analysis reports it.
    pub total: Phasor,
    /// The aerodynamic integral: airloads and the apparent mass of the air.
    pub aerodynamic: Phasor,
    /// The inertial integral: the blade's own momentum.
    pub inertial: Phasor,
    /// Each kept mode's first-order part, in the order of the kept modes.
    pub modes: Vec<ModalPart>,
    /// The total less every mode's part: the static part and the products of modes.
    pub remainder: Phasor,
    /// The load of the blade held at its mean deflection (part of the remainder).
    pub static_part: Phasor,
}

impl LoadBreakdown {
    /// The modes by the size of their part, largest first.
    pub(crate) fn largest_modes(&self) -> Vec<&ModalPart> {
        let mut modes: Vec<&ModalPart> = self.modes.iter().collect();
        modes.sort_by(|a, b| b.load.amplitude().total_cmp(&a.load.amplitude()));
        modes
    }

    /// A mode's part by name.
    pub fn mode(&self, name: &str) -> Option<&ModalPart> {
        self.modes.iter().find(|m| m.mode == name)
    }
}

/// The N_b/rev hub loads in the fixed frame, each split by integral and by mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HubLoadBreakdown {
    /// The harmonic, /rev (N_b).
    pub harmonic: usize,
    /// Longitudinal force.
    pub fx: LoadBreakdown,
    /// Lateral force.
    pub fy: LoadBreakdown,
    /// Vertical force (the vertical shear).
    pub fz: LoadBreakdown,
    /// Rolling moment.
    pub mx: LoadBreakdown,
    /// Pitching moment.
    pub my: LoadBreakdown,
    /// Yawing moment.
    pub mz: LoadBreakdown,
}

impl HubLoadBreakdown {
    /// The six loads with their names, in component order.
    pub fn loads(&self) -> [(&'static str, &LoadBreakdown); 6] {
        let l = [&self.fx, &self.fy, &self.fz, &self.mx, &self.my, &self.mz];
        std::array::from_fn(|k| (COMPONENTS[k], l[k]))
    }

    /// The breakdown as a short table: per load, the total, the two integrals, the
    /// largest modal parts and the remainder, each as amplitude ∠ phase.
    pub fn table(&self) -> String {
        let p = |x: Phasor| format!("{:.3e} ∠{:>4.0}°", x.amplitude(), x.phase_deg());
        let mut out = format!(
            "what drives the {}P hub loads (amplitude ∠ phase, f = A cos({}ψ − φ); largest \
             modal parts, remainder = total − all modal parts):\n{:>4}  {:<17} {:<17} {:<17} \
             {:<17}\n",
            self.harmonic, self.harmonic, "", "total", "aerodynamic", "inertial", "remainder"
        );
        for (name, l) in self.loads() {
            let modes = l
                .largest_modes()
                .iter()
                .take(3)
                .map(|m| format!("{} {}", m.mode, p(m.load)))
                .collect::<Vec<_>>()
                .join(", ");
            out += &format!(
                "{name:>4}  {:<17} {:<17} {:<17} {:<17}  {modes}\n",
                p(l.total),
                p(l.aerodynamic),
                p(l.inertial),
                p(l.remainder),
            );
        }
        out
    }
}

/// Modes drawn one by one in a phasor diagram: the largest this many, and any other whose
/// part is at least [`DRAWN_SHARE`] of the total; the rest are drawn as one arrow.
const DRAWN_MODES: usize = 4;

/// See [`DRAWN_MODES`].
const DRAWN_SHARE: f64 = 0.1;

impl LoadBreakdown {
    /// The phasor diagram's arrows: the two integrals head to tail, and from the origin
    /// again the static part, the largest modes' parts and the rest head to tail; both
    /// chains end at the total, drawn from the origin.
    fn arrows(&self) -> Vec<Arrow> {
        let point = |p: Phasor| (p.cos, p.sin);
        let mut arrows = vec![Arrow {
            label: "total".to_string(),
            from: (0.0, 0.0),
            to: point(self.total),
            colour: None,
        }];
        let mut chain = |label: String, from: Phasor, part: Phasor, colour: usize| {
            arrows.push(Arrow {
                label,
                from: point(from),
                to: point(from.plus(part)),
                colour: Some(colour),
            });
            from.plus(part)
        };
        let tip = chain(
            "aerodynamic integral".to_string(),
            Phasor::ZERO,
            self.aerodynamic,
            0,
        );
        chain("inertial integral".to_string(), tip, self.inertial, 1);
        let mut tip = chain("static part".to_string(), Phasor::ZERO, self.static_part, 2);
        let mut others = Phasor::ZERO;
        let mut colour = 3;
        for (k, m) in self.largest_modes().into_iter().enumerate() {
            if k < DRAWN_MODES || m.load.amplitude() >= DRAWN_SHARE * self.total.amplitude() {
                tip = chain(m.mode.clone(), tip, m.load, colour);
                colour += 1;
            } else {
                others = others.plus(m.load);
            }
        }
        tip = chain("other modes".to_string(), tip, others, colour);
        chain(
            "products of modes (nonlinear)".to_string(),
            tip,
            self.remainder.minus(self.static_part),
            colour + 1,
        );
        arrows
    }
}

impl HubLoadBreakdown {
    /// Draws the phasor diagram of each load into `dir` (which must exist) as
    /// `hub_load_breakdown_<load>.svg`; returns the file names.
    pub fn draw(&self, dir: &Path) -> Result<Vec<String>, PlotError> {
        let mut files = Vec::new();
        for (name, l) in self.loads() {
            let file = format!("hub_load_breakdown_{name}.svg");
            let unit = if name.starts_with('f') {
                "m0Ω²R²"
            } else {
                "m0Ω²R³"
            };
            plots::phasor_chart(
                &dir.join(&file),
                &PhasorChart {
                    title: &format!(
                        "{name} {}P hub load: by integral and by mode",
                        self.harmonic
                    ),
                    unit,
                    arrows: l.arrows(),
                },
            )?;
            files.push(file);
        }
        Ok(files)
    }
}

/// The mean modal coordinates of a solution over the revolution (on the force-summation
/// rule, which integrates the time shapes exactly).
pub fn mean_state(analysis: &Analysis) -> DVector<f64> {
    let model = &analysis.model;
    let shapes = model.mesh.points_with(&model.loads_rule);
    let mut mean = DVector::zeros(model.modes_kept());
    let mut total = 0.0;
    for shape in &shapes {
        mean += model.state_at(&analysis.solution.nodal, shape.psi).0 * shape.weight;
        total += shape.weight;
    }
    mean / total
}

/// The N_b/rev hub loads of an analysis split by integral and by mode (the module's
/// doc comment says how). Costs a pass of the force summation per kept mode in dual
/// numbers, and two more: about 30 ms at the baseline, a tenth of its analysis.
pub fn hub_load_breakdown(analysis: &Analysis) -> HubLoadBreakdown {
    let model = &analysis.model;
    let (nodal, trim) = (&analysis.solution.nodal, &analysis.solution.trim);
    let nb = model.flight.blades;
    let fixed = |h: &LoadHarmonics<f64>| {
        let k = h
            .fixed_orders
            .iter()
            .position(|&n| n == nb)
            .expect("the N_b/rev harmonic is computed");
        h.fixed[k]
    };
    let total = analysis
        .hub_loads
        .fixed_at(nb)
        .expect("the N_b/rev harmonic is computed");
    let total = (total.cos, total.sin);
    let pddot: Vec<DVector<f64>> = analysis
        .accelerations
        .iter()
        .map(|a| a.pddot.clone())
        .collect();
    let [aerodynamic, inertial] = model.load_harmonic_parts(nodal, trim, &pddot);
    let (aerodynamic, inertial) = (fixed(&aerodynamic), fixed(&inertial));
    let reference = mean_state(analysis);
    let (static_part, modal) = model.modal_load_harmonic_parts(nodal, trim, &pddot, &reference);
    let static_part = static_part.map(|h| fixed(&h));
    let modal: Vec<[([f64; 6], [f64; 6]); 2]> = modal
        .iter()
        .map(|parts| parts.each_ref().map(fixed))
        .collect();
    let summary = model.modes.summary();
    let load = |k: usize| {
        let modes: Vec<ModalPart> = summary
            .iter()
            .zip(&modal)
            .map(|(s, [a, i])| {
                let (a, i) = (Phasor::of(a, k), Phasor::of(i, k));
                ModalPart {
                    mode: s.name(),
                    frequency_per_rev: s.frequency_per_rev,
                    load: a.plus(i),
                    aerodynamic: a,
                    inertial: i,
                }
            })
            .collect();
        let total = Phasor::of(&total, k);
        let carried = modes.iter().fold(Phasor::ZERO, |s, m| s.plus(m.load));
        LoadBreakdown {
            total,
            aerodynamic: Phasor::of(&aerodynamic, k),
            inertial: Phasor::of(&inertial, k),
            remainder: total.minus(carried),
            static_part: Phasor::of(&static_part[0], k).plus(Phasor::of(&static_part[1], k)),
            modes,
        }
    };
    HubLoadBreakdown {
        harmonic: nb,
        fx: load(0),
        fy: load(1),
        fz: load(2),
        mx: load(3),
        my: load(4),
        mz: load(5),
    }
}
