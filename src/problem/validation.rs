//! The problem file's validation: every value checked against what the physics allows,
//! each refusal naming the file, the JSON path, the value and what is allowed. Kept
//! apart from the types it checks so that each file stays one idea.

use std::fmt;

use super::*;

/// What values a section property may take.
enum Bounds {
    /// Those of its range.
    Range(&'static PropertyRange),
    /// Those within the chord (an offset from the elastic axis).
    WithinChord,
}

/// The values `property` may take, as [`validate_blade`] checks them in each element.
fn bounds(property: Property) -> Bounds {
    match property {
        Property::Mass => Bounds::Range(&ranges::MASS),
        Property::EiFlap | Property::EiLag | Property::Gj => Bounds::Range(&ranges::BENDING),
        Property::Ea => Bounds::Range(&ranges::AXIAL),
        Property::KA | Property::KM1 | Property::KM2 => Bounds::Range(&ranges::GYRATION),
        Property::Nsm => Bounds::Range(&ranges::NSM),
        Property::CgOffset | Property::TensionOffset | Property::NsmOffset => Bounds::WithinChord,
    }
}

impl Problem {
    /// Checks every value against what the physics allows.
    pub fn validate(&self, file: &str) -> Result<(), ProblemError> {
        let check = Checker { file };
        let rotor = &self.rotor;
        let (fewest, most) = ranges::BLADES;
        check.at_least_usize("rotor.blades", rotor.blades, fewest)?;
        if rotor.blades > most {
            return Err(check.invalid(
                "rotor.blades",
                rotor.blades,
                format!("must be from {fewest} to {most}"),
            ));
        }
        check.range("rotor.lock_number", rotor.lock_number, &ranges::LOCK_NUMBER)?;
        check.within("rotor.solidity", rotor.solidity, 0.0, 1.0, false)?;
        check.positive("rotor.chord", rotor.chord)?;
        check.within("rotor.precone_deg", rotor.precone_deg, -15.0, 15.0, true)?;
        check.within("rotor.root_cutout", rotor.root_cutout, 0.0, 0.9, true)?;
        match (rotor.hub, &rotor.hinge) {
            (HubType::Hingeless, Some(_)) => {
                return Err(check.invalid(
                    "rotor.hinge",
                    "{…}",
                    "a hingeless hub has no hinges: remove rotor.hinge or set \
                     \"hub\": \"articulated\""
                        .to_string(),
                ));
            }
            (HubType::Articulated, None) => {
                return Err(check.invalid(
                    "rotor.hinge",
                    "absent",
                    "an articulated hub needs rotor.hinge with flap_spring and/or lag_spring"
                        .to_string(),
                ));
            }
            (HubType::Articulated, Some(h)) => {
                if h.flap_spring.is_none() && h.lag_spring.is_none() {
                    return Err(check.invalid(
                        "rotor.hinge",
                        "{}",
                        "name at least one hinge: flap_spring and/or lag_spring (0 for a \
                         free hinge)"
                            .to_string(),
                    ));
                }
                if let Some(k) = h.flap_spring {
                    check.range("rotor.hinge.flap_spring", k, &ranges::HINGE_SPRING)?;
                }
                if let Some(k) = h.lag_spring {
                    check.range("rotor.hinge.lag_spring", k, &ranges::HINGE_SPRING)?;
                }
            }
            (HubType::Hingeless, None) => {}
        }
        let implied = rotor.blades as f64 * rotor.chord / std::f64::consts::PI;
        if (implied - rotor.solidity).abs() > 0.01 * rotor.solidity {
            return Err(check.invalid(
                "rotor.solidity",
                Short(rotor.solidity),
                format!(
                    "must agree with N_b c/(πR) = {} × {} / π = {implied:.5} to 1% \
                     (is rotor.chord right?)",
                    rotor.blades, rotor.chord
                ),
            ));
        }
        // After the solidity, whose message points at the likelier slip (the paper's
        // c/R = 0.55 for 0.055).
        check.range("rotor.chord", rotor.chord, &ranges::CHORD)?;

        let blade = &self.blade;
        validate_blade(&check, "blade", blade, rotor.chord)?;
        let (trailing, leading) = blade.chord_extent(rotor.chord);
        if let Some(start) = &self.start_design {
            validate_blade(&check, "mode_names_from", start, rotor.chord)?;
            let lengths = |b: &Blade| b.elements.iter().map(|e| e.length).collect::<Vec<_>>();
            if lengths(start) != lengths(&self.blade) {
                return Err(check.invalid(
                    "mode_names_from.elements[*].length",
                    format!("{:?}", lengths(start)),
                    format!(
                        "must be the blade's own element lengths, {:?}: the modes are named \
                         after this design's on the same mesh",
                        lengths(&self.blade)
                    ),
                ));
            }
        }

        let airfoil = &self.airfoil;
        check.range(
            "airfoil.lift_slope",
            airfoil.lift_slope,
            &ranges::LIFT_SLOPE,
        )?;
        check.non_negative("airfoil.drag", airfoil.drag)?;
        check.within("airfoil.drag", airfoil.drag, 0.0, 0.5, true)?;
        check.within("airfoil.moment", airfoil.moment, -0.5, 0.5, true)?;
        if let Some(m) = rotor.tip_mach {
            check.within("rotor.tip_mach", m, 0.0, 1.0, false)?;
        }
        if let Some(table) = &airfoil.table {
            super::airfoil::validate_table(&check, table, rotor.tip_mach)?;
        }

        let flight = &self.flight;
        check.flight_point(
            "flight",
            flight.advance_ratio,
            flight.weight_coefficient_over_solidity,
        )?;
        check.non_negative("flight.flat_plate_area", flight.flat_plate_area)?;
        check.within(
            "flight.flat_plate_area",
            flight.flat_plate_area,
            0.0,
            0.1,
            true,
        )?;
        check.within(
            "flight.fuselage_cg.below_hub",
            flight.fuselage_cg.below_hub,
            -1.0,
            2.0,
            true,
        )?;
        check.within(
            "flight.fuselage_cg.x",
            flight.fuselage_cg.x,
            -1.0,
            1.0,
            true,
        )?;
        check.within(
            "flight.fuselage_cg.y",
            flight.fuselage_cg.y,
            -1.0,
            1.0,
            true,
        )?;

        self.validate_peters_he(&check)?;

        let d = &self.discretisation;
        // Each element adds three axial (two interior, one at its outboard node), two
        // lag, two flap and two torsion (one interior, one at the node) degrees of
        // freedom: that bounds how many modes of each kind exist. Checked before the
        // total so that absurd counts cannot overflow the sum.
        let n = blade.elements.len();
        for (kind, count, available) in [
            ("flap", d.modes.flap, 2 * n),
            ("lag", d.modes.lag, 2 * n),
            ("torsion", d.modes.torsion, 2 * n),
            ("axial", d.modes.axial, 3 * n),
        ] {
            if count > available {
                return Err(check.invalid(
                    &format!("discretisation.modes.{kind}"),
                    count,
                    format!(
                        "must be from 0 to {available}: at most {available} {kind} modes \
                         exist with {n} beam elements"
                    ),
                ));
            }
        }
        if d.modes.total() == 0 {
            return Err(check.invalid(
                "discretisation.modes",
                "flap 0, lag 0, torsion 0, axial 0",
                "keep at least one mode: flap + lag + torsion + axial must be at least 1"
                    .to_string(),
            ));
        }
        if let Some(pitch) = d.reference_pitch_deg {
            check.within(
                "discretisation.reference_pitch_deg",
                pitch,
                -30.0,
                30.0,
                true,
            )?;
        }
        check.at_least_usize("discretisation.time_elements", d.time_elements, 1)?;
        check.at_least_usize("discretisation.time_order", d.time_order, 1)?;
        if d.time_order > 8 {
            return Err(check.invalid(
                "discretisation.time_order",
                d.time_order,
                "must be from 1 to 8 (higher Lagrange orders are ill-conditioned; add time \
                 elements instead)"
                    .to_string(),
            ));
        }
        // The N_b/rev hub loads come from the rotating harmonics N_b − 1, N_b and N_b + 1,
        // and a periodic response held at T distinct time nodes a revolution resolves
        // harmonics up to (T − 1)/2 only: coarser, the weak form's quadrature and the
        // force summation's disagree, and the trim balances loads the summation does not
        // see.
        let nodes = d.time_elements.saturating_mul(d.time_order);
        let needed = 2 * (rotor.blades + 1) + 1;
        if nodes < needed {
            return Err(check.invalid(
                "discretisation.time_elements",
                d.time_elements,
                format!(
                    "with time_order {} that makes {nodes} time nodes a revolution; the {}/rev \
                     hub loads need the rotating {}/rev harmonic, so at least {needed} nodes \
                     (time_elements × time_order ≥ 2(N_b + 1) + 1; e.g. {} elements of order \
                     {})",
                    d.time_order,
                    rotor.blades,
                    rotor.blades + 1,
                    needed.div_ceil(d.time_order),
                    d.time_order
                ),
            ));
        }
        self.validate_design_variables(&check, leading, trailing)?;
        self.validate_optimization(&check)
    }

    /// The Peters–He settings: only with that model, within the ranges the shapes and
    /// the time mesh support.
    fn validate_peters_he(&self, check: &Checker) -> Result<(), ProblemError> {
        let flight = &self.flight;
        let Some(settings) = flight.peters_he_settings() else {
            if flight.peters_he.is_some() {
                return Err(check.invalid(
                    "flight.peters_he",
                    "{…}",
                    format!(
                        "settings of the Peters–He inflow, but flight.inflow = \"{}\": set \
                         \"inflow\": \"peters_he\" or remove flight.peters_he",
                        serde_json::to_value(flight.inflow)
                            .ok()
                            .and_then(|v| v.as_str().map(str::to_string))
                            .unwrap_or_default()
                    ),
                ));
            }
            return Ok(());
        };
        let m = settings.azimuthal_harmonics;
        let p = settings.radial_power;
        let k = settings.fixed_frame_harmonics;
        if m > 8 {
            return Err(check.invalid(
                "flight.peters_he.azimuthal_harmonics",
                m,
                "must be from 0 to 8 (3 carries the 3/rev inflow of four blades' 4/rev)"
                    .to_string(),
            ));
        }
        if p < m || p > 20 {
            return Err(check.invalid(
                "flight.peters_he.radial_power",
                p,
                format!(
                    "must be from azimuthal_harmonics = {m} (each harmonic r needs a shape \
                     of power r) to 20 (the shapes' alternating sums lose about 10⁻⁷ of \
                     their digits there)"
                ),
            ));
        }
        if k > 4 {
            return Err(check.invalid(
                "flight.peters_he.fixed_frame_harmonics",
                k,
                "must be from 0 to 4 (2 keeps the N_b and 2N_b/rev the hub loads are \
                 reported at)"
                    .to_string(),
            ));
        }
        // The states' fixed-frame harmonics k N_b ± M are seen by a blade; the time mesh
        // must resolve them, as it must the N_b + 1 of the hub loads.
        let d = &self.discretisation;
        let nodes = d.time_elements.saturating_mul(d.time_order);
        let highest = k * self.rotor.blades + m;
        if nodes < 2 * highest + 1 {
            return Err(check.invalid(
                "flight.peters_he.fixed_frame_harmonics",
                k,
                format!(
                    "with azimuthal_harmonics {m} and {} blades a blade sees the inflow at \
                     up to {highest}/rev, which {nodes} time nodes a revolution do not \
                     resolve (at least {}: add time elements or keep fewer harmonics)",
                    self.rotor.blades,
                    2 * highest + 1
                ),
            ));
        }
        Ok(())
    }

    fn validate_optimization(&self, check: &Checker) -> Result<(), ProblemError> {
        let Some(o) = &self.optimization else {
            return Ok(());
        };
        if self.flight.inflow == InflowModel::PetersHe {
            return Err(check.invalid(
                "flight.inflow",
                "\"peters_he\"",
                "an optimisation's damping constraints need damping derivatives, and those do \
                 not yet carry the Peters–He inflow states (the stability analysis does, with \
                 every blade; not its derivative along the design), nor is an optimisation \
                 with them tested yet: use \"uniform\", \"drees\" or \"pitt_peters\" to \
                 optimise"
                    .to_string(),
            ));
        }
        if self.design_variables.is_empty() {
            return Err(check.invalid(
                "optimization",
                "present",
                "an optimisation needs a design_variables section".to_string(),
            ));
        }
        let weights = o.objective.to_array();
        for (name, w) in ["fx", "fy", "fz", "mx", "my", "mz"].iter().zip(weights) {
            check.range(
                &format!("optimization.objective.{name}"),
                w,
                &ranges::WEIGHT,
            )?;
        }
        if weights.iter().all(|&w| w == 0.0) {
            return Err(check.invalid(
                "optimization.objective",
                "all zero",
                "give at least one hub-load component a positive weight".to_string(),
            ));
        }
        let counts = &self.discretisation.modes;
        let kept_mode = |path: &str, mode: ModeKind, index: usize| {
            let kept = match mode {
                ModeKind::Flap => counts.flap,
                ModeKind::Lag => counts.lag,
                ModeKind::Torsion => counts.torsion,
                ModeKind::Axial => counts.axial,
            };
            if index == 0 || index > kept {
                return Err(check.invalid(
                    path,
                    index,
                    format!("the problem keeps {kept} modes of this kind (indices 1 to {kept})"),
                ));
            }
            Ok(())
        };
        for (i, band) in o.frequency_bands.iter().enumerate() {
            let p = |name: &str| format!("optimization.frequency_bands[{i}].{name}");
            kept_mode(&p("index"), band.mode, band.index)?;
            if band.min.is_none() && band.max.is_none() {
                return Err(check.invalid(
                    &p("min"),
                    "absent",
                    "a band needs a min, a max or both".to_string(),
                ));
            }
            if let (Some(low), Some(high)) = (band.min, band.max)
                && low >= high
            {
                return Err(check.invalid(
                    &p("min"),
                    Short(low),
                    format!("must be below max = {}", Short(high)),
                ));
            }
        }
        for (i, d) in o.damping.iter().enumerate() {
            let p = |name: &str| format!("optimization.damping[{i}].{name}");
            kept_mode(&p("index"), d.mode, d.index)?;
            check.within(
                &p("min_damping_ratio"),
                d.min_damping_ratio,
                -1.0,
                1.0,
                false,
            )?;
            check.at_least_usize(&p("floquet_steps"), d.floquet_steps, 8)?;
            if let Some(listed) = &d.conditions {
                check_condition_indices(check, &p("conditions"), listed, o)?;
            }
        }
        for (i, c) in o.flight_conditions.iter().enumerate() {
            let p = format!("optimization.flight_conditions[{i}]");
            check.flight_point(&p, c.advance_ratio, c.weight_coefficient_over_solidity)?;
            check.range(&format!("{p}.weight"), c.weight, &ranges::WEIGHT)?;
        }
        if !o.flight_conditions.is_empty() && o.flight_conditions.iter().all(|c| c.weight == 0.0) {
            return Err(check.invalid(
                "optimization.flight_conditions",
                "all weights zero",
                "give at least one flight condition a positive weight".to_string(),
            ));
        }
        if let Some(r) = o.max_mass_ratio {
            check.range("optimization.max_mass_ratio", r, &ranges::RATIO)?;
        }
        if let Some(r) = o.min_inertia_ratio {
            check.range("optimization.min_inertia_ratio", r, &ranges::RATIO)?;
        }
        check.at_least_usize("optimization.max_iterations", o.max_iterations, 1)?;
        check.range(
            "optimization.tolerance",
            o.tolerance,
            &ranges::KKT_TOLERANCE,
        )?;
        check.within("optimization.move_limit", o.move_limit, 0.0, 1.0, false)?;
        Ok(())
    }

    fn validate_design_variables(
        &self,
        check: &Checker,
        leading: f64,
        trailing: f64,
    ) -> Result<(), ProblemError> {
        let n = self.blade.elements.len();
        // Counted before they are expanded: an entry without `elements` stands for every
        // element, so a few thousand entries on a long blade would be millions.
        let count: usize = self
            .design_variables
            .iter()
            .map(|spec| spec.elements.as_ref().map_or(n, Vec::len))
            .fold(0, usize::saturating_add);
        if count > MAX_DESIGN_VARIABLES {
            return Err(check.invalid(
                "design_variables",
                format!("{count} variables"),
                format!(
                    "at most {MAX_DESIGN_VARIABLES} design variables (each property of each \
                     element once)"
                ),
            ));
        }
        let mut seen = std::collections::HashSet::new();
        for (i, spec) in self.design_variables.iter().enumerate() {
            let p = |name: &str| format!("design_variables[{i}].{name}");
            if let Some(elements) = &spec.elements {
                if elements.is_empty() {
                    return Err(check.invalid(
                        &p("elements"),
                        "[]",
                        "name at least one element, or leave the field out for all".to_string(),
                    ));
                }
                for (k, &e) in elements.iter().enumerate() {
                    if e >= n {
                        return Err(check.invalid(
                            &format!("design_variables[{i}].elements[{k}]"),
                            e,
                            format!("the blade has elements 0 to {}", n - 1),
                        ));
                    }
                }
            }
            if !(spec.lower.is_finite() && spec.upper.is_finite() && spec.lower < spec.upper) {
                return Err(check.invalid(
                    &p("lower"),
                    Short(spec.lower),
                    format!("must be below upper = {}", Short(spec.upper)),
                ));
            }
            // The bounds are values the property takes, so they obey its range.
            match bounds(spec.kind) {
                Bounds::Range(range) => {
                    check.range(&p("lower"), spec.lower, range)?;
                    check.range(&p("upper"), spec.upper, range)?;
                }
                Bounds::WithinChord => {
                    for (name, value) in [("lower", spec.lower), ("upper", spec.upper)] {
                        if !(trailing..=leading).contains(&value) {
                            return Err(check.invalid(
                                &p(name),
                                Short(value),
                                format!(
                                    "an offset bound must lie within the chord, from {trailing} \
                                     to {leading}"
                                ),
                            ));
                        }
                    }
                }
            }
            if let Some(scale) = spec.scale {
                // The optimiser works in x/scale: a scale far from the bounds' span makes
                // its unit step meaningless (and 1e-320 overflows it).
                let span = spec.upper - spec.lower;
                check.positive(&p("scale"), scale)?;
                if !(1e-6 * span..=1e6 * span).contains(&scale) {
                    return Err(check.invalid(
                        &p("scale"),
                        Short(scale),
                        format!(
                            "must lie within a factor of 10⁶ of the bounds' span upper − lower \
                             = {}",
                            Short(span)
                        ),
                    ));
                }
            }
        }
        for v in self.design_variables() {
            if !seen.insert((v.kind, v.element)) {
                return Err(check.invalid(
                    "design_variables",
                    v.name(),
                    "each property of each element may be named once".to_string(),
                ));
            }
            let value = v.get(self);
            if !(v.lower..=v.upper).contains(&value) {
                return Err(check.invalid(
                    &format!("blade.elements[{}].{}", v.element, v.kind.name()),
                    Short(value),
                    format!(
                        "lies outside its design-variable bounds [{}, {}]",
                        Short(v.lower),
                        Short(v.upper)
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// A damping constraint's `conditions`: at least one, each an index into the flight
/// conditions (0 alone where none are listed), none twice.
fn check_condition_indices(
    check: &Checker,
    path: &str,
    listed: &[usize],
    o: &Optimization,
) -> Result<(), ProblemError> {
    if listed.is_empty() {
        return Err(check.invalid(
            path,
            "[]",
            "list at least one flight condition, or leave the field out for the default"
                .to_string(),
        ));
    }
    let count = o.flight_conditions.len().max(1);
    let allowed = if o.flight_conditions.is_empty() {
        "the problem lists no optimization.flight_conditions, so its own flight is the one \
         condition: 0 is the only index"
            .to_string()
    } else {
        format!(
            "an index into optimization.flight_conditions, which lists {count} (0 to {})",
            count - 1
        )
    };
    for (j, &c) in listed.iter().enumerate() {
        let at = format!("{path}[{j}]");
        if c >= count {
            return Err(check.invalid(&at, c, allowed));
        }
        if listed[..j].contains(&c) {
            return Err(check.invalid(&at, c, "each condition once".to_string()));
        }
    }
    Ok(())
}

/// Checks a blade's sections at JSON path `prefix` (`blade`, or `mode_names_from`) for
/// a rotor of chord `chord`.
fn validate_blade(
    check: &Checker,
    prefix: &str,
    blade: &Blade,
    chord: f64,
) -> Result<(), ProblemError> {
    check.within(
        &format!("{prefix}.elastic_axis_chord"),
        blade.elastic_axis_chord,
        0.0,
        1.0,
        true,
    )?;
    if blade.elements.is_empty() {
        return Err(check.invalid(
            &format!("{prefix}.elements"),
            "[]",
            "the blade needs at least one beam element".to_string(),
        ));
    }
    let (trailing, leading) = blade.chord_extent(chord);
    for (i, e) in blade.elements.iter().enumerate() {
        let p = |name: &str| format!("{prefix}.elements[{i}].{name}");
        check.range(&p("length"), e.length, &ranges::LENGTH)?;
        check.range(&p("mass"), e.mass, &ranges::MASS)?;
        check.range(&p("ei_flap"), e.ei_flap, &ranges::BENDING)?;
        check.range(&p("ei_lag"), e.ei_lag, &ranges::BENDING)?;
        check.range(&p("gj"), e.gj, &ranges::BENDING)?;
        check.range(&p("ea"), e.ea, &ranges::AXIAL)?;
        check.range(&p("k_a"), e.k_a, &ranges::GYRATION)?;
        check.range(&p("k_m1"), e.k_m1, &ranges::GYRATION)?;
        check.range(&p("k_m2"), e.k_m2, &ranges::GYRATION)?;
        if e.k_m1 * e.k_m1 + e.k_m2 * e.k_m2 <= 0.0 {
            return Err(check.invalid(
                &p("k_m2"),
                Short(e.k_m2),
                "k_m1 and k_m2 cannot both be zero: the section would have no \
                 torsional inertia"
                    .to_string(),
            ));
        }
        for (name, value) in [
            ("cg_offset", e.cg_offset),
            ("ac_offset", e.ac_offset),
            ("tension_offset", e.tension_offset),
            ("nsm_offset", e.nsm_offset),
        ] {
            if !(trailing..=leading).contains(&value) {
                return Err(check.invalid(
                    &p(name),
                    Short(value),
                    format!(
                        "must lie within the chord: from {trailing} (trailing edge) to \
                         {leading} (leading edge), for c/R = {} with the elastic axis at \
                         {}% chord",
                        chord,
                        100.0 * blade.elastic_axis_chord
                    ),
                ));
            }
        }
        check.within(&p("pretwist_deg"), e.pretwist_deg, -45.0, 45.0, true)?;
        check.range(&p("nsm"), e.nsm, &ranges::NSM)?;
        check.within(&p("nsm_station"), e.nsm_station, 0.0, 1.0, true)?;
    }
    let total: f64 = blade.elements.iter().map(|e| e.length).sum();
    if (total - 1.0).abs() > LENGTH_TOLERANCE {
        return Err(check.invalid(
            &format!("{prefix}.elements[*].length"),
            Short(total),
            format!(
                "the element lengths must add up to the blade length 1 (R), within {LENGTH_TOLERANCE}"
            ),
        ));
    }

    Ok(())
}

/// Checks of values at JSON paths, each refusal an error naming the file, the path, the
/// value and what is allowed (the SI file's own checks use it too).
pub(super) struct Checker<'a> {
    pub(super) file: &'a str,
}

impl Checker<'_> {
    pub(super) fn invalid(
        &self,
        path: &str,
        value: impl fmt::Display,
        allowed: String,
    ) -> ProblemError {
        ProblemError::Invalid {
            file: self.file.to_string(),
            path: path.to_string(),
            value: value.to_string(),
            allowed,
        }
    }

    pub(super) fn positive(&self, path: &str, value: f64) -> Result<(), ProblemError> {
        if value > 0.0 && value.is_finite() {
            Ok(())
        } else {
            Err(self.invalid(path, Short(value), "must be positive".to_string()))
        }
    }

    fn non_negative(&self, path: &str, value: f64) -> Result<(), ProblemError> {
        if value >= 0.0 && value.is_finite() {
            Ok(())
        } else {
            Err(self.invalid(path, Short(value), "must be zero or positive".to_string()))
        }
    }

    /// A physical property: its sign first (the plainer message), then its range.
    pub(super) fn range(
        &self,
        path: &str,
        value: f64,
        range: &PropertyRange,
    ) -> Result<(), ProblemError> {
        if range.low > 0.0 {
            self.positive(path, value)?;
        } else {
            self.non_negative(path, value)?;
        }
        if (range.low..=range.high).contains(&value) {
            Ok(())
        } else {
            Err(self.invalid(
                path,
                Short(value),
                format!(
                    "must lie in [{}, {}]: {}",
                    Short(range.low),
                    Short(range.high),
                    range.why
                ),
            ))
        }
    }

    fn within(
        &self,
        path: &str,
        value: f64,
        low: f64,
        high: f64,
        closed: bool,
    ) -> Result<(), ProblemError> {
        let inside = if closed {
            (low..=high).contains(&value)
        } else {
            value > low && value < high
        };
        if inside {
            Ok(())
        } else {
            let (open, shut) = if closed { ("[", "]") } else { ("(", ")") };
            Err(self.invalid(
                path,
                Short(value),
                format!("must lie in {open}{}, {}{shut}", Short(low), Short(high)),
            ))
        }
    }

    /// The advance ratio and weight coefficient of a flight (`{prefix}.advance_ratio`,
    /// `{prefix}.weight_coefficient_over_solidity`), the same limits wherever given.
    fn flight_point(&self, prefix: &str, mu: f64, cw: f64) -> Result<(), ProblemError> {
        self.within(&format!("{prefix}.advance_ratio"), mu, 0.0, 0.6, true)?;
        self.range(
            &format!("{prefix}.weight_coefficient_over_solidity"),
            cw,
            &ranges::WEIGHT_COEFFICIENT,
        )
    }

    fn at_least_usize(&self, path: &str, value: usize, low: usize) -> Result<(), ProblemError> {
        if value >= low {
            Ok(())
        } else {
            Err(self.invalid(path, value, format!("must be at least {low}")))
        }
    }
}
