//! The statements on the bending stiffnesses' trends (Fig. 7): each trend's sign with
//! the full model and with the paper-like one, how robust it is to the modelling
//! variants, and what sets it, from the hub-load breakdown.

use super::*;

/// The spread (max − min) of an output over a sweep's stable cases, % of the baseline.
pub(super) fn spread(sweep: &Sweep, output: Output, base: f64) -> f64 {
    let (lo, hi) = sweep
        .cases
        .iter()
        .filter_map(|c| c.valid(&output))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
            (l.min(x), h.max(x))
        });
    100.0 * (hi - lo) / base
}

/// Whether every modelling variant's trend d ln O/d ln(EI) has the sign of ours.
pub(super) fn robust(r: &Results, output: Output, lag: bool) -> (bool, String) {
    let slopes: Vec<f64> = r
        .robustness
        .iter()
        .map(|v| {
            let (flap, l) = v.slopes[&output];
            if lag { l } else { flap }
        })
        .collect();
    let same = slopes
        .iter()
        .filter(|s| s.signum() == slopes[0].signum())
        .count();
    let (lo, hi) = slopes
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
            (l.min(*x), h.max(*x))
        });
    (
        same == slopes.len(),
        format!(
            "d ln F/d ln EI from {lo:+.2} to {hi:+.2} over the {} model variants of \
             stiffness_trends.csv (modes and time elements, inflow models, tension–torsion, EA)",
            slopes.len()
        ),
    )
}

/// What sets the sign of a uniform-stiffness trend of the 4P vertical shear, in words
/// with numbers, from the breakdowns at EI × e^(±TREND_STEP): each part's change taken
/// along the total's phasor, per unit of ln EI and of the total, so that the parts'
/// shares add up to the slope d ln F_z/d ln EI (to O(TREND_STEP²)), by mode and by
/// integral. A part sets the sign when the slope without its share would have the other
/// sign. Then the part of the mode that sets it (else of the largest share) is set against
/// the rest of the load, and for EI lag the part of the mode nearest N_b/rev, at the design
/// and below the second-lag resonance: within 90° two phasors add, beyond it they cancel.
pub(super) fn what_sets_the_trend(t: &TrendBreakdown, lag: bool) -> String {
    let (stiffness, [down, up]) = if lag {
        ("EI_z", &t.lag)
    } else {
        ("EI_y", &t.flap)
    };
    let (at, d, u) = (&t.at.fz, &down.fz, &up.fz);
    let scale = 2.0 * TREND_STEP * at.total.amplitude();
    let share = |a: Phasor, b: Phasor| b.minus(a).along(at.total) / scale;
    let slope = share(d.total, u.total);
    let mode_of = |l: &'_ LoadBreakdown, name: &str| l.mode(name).cloned();
    // (name, share, aerodynamic share, inertial share) by mode, largest first.
    let mut modes: Vec<(String, f64, f64, f64)> = at
        .modes
        .iter()
        .filter_map(|m| {
            let (a, b) = (mode_of(d, &m.mode)?, mode_of(u, &m.mode)?);
            Some((
                m.mode.clone(),
                share(a.load, b.load),
                share(a.aerodynamic, b.aerodynamic),
                share(a.inertial, b.inertial),
            ))
        })
        .collect();
    modes.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
    let Some(largest) = modes.first().map(|m| m.0.clone()) else {
        return String::new();
    };
    let sets = |x: f64| x.signum() == slope.signum() && (slope - x).signum() != slope.signum();
    let listed = modes
        .iter()
        .filter(|m| m.1.abs() >= 0.05 * slope.abs())
        .map(|(name, x, a, i)| {
            let by = if i.abs() >= a.abs() {
                "inertial"
            } else {
                "aerodynamic"
            };
            format!("{name} {x:+.2} (mostly {by})")
        })
        .collect::<Vec<_>>()
        .join(", ");
    let remainder = share(d.remainder, u.remainder);
    let setter = modes.iter().find(|m| sets(m.1)).map(|m| (m.0.clone(), m.1));
    let by_mode = match &setter {
        Some((name, x)) => format!(
            "{name} sets the sign (without its share the slope would be {:+.2})",
            slope - x
        ),
        None => {
            "no single mode sets the sign (without any one share it keeps its sign)".to_string()
        }
    };
    let (aero, inertial) = (
        share(d.aerodynamic, u.aerodynamic),
        share(d.inertial, u.inertial),
    );
    let by_integral = match (sets(aero), sets(inertial)) {
        (true, _) => "the aerodynamic integral sets it".to_string(),
        (_, true) => "the inertial integral sets it".to_string(),
        _ => "both integrals carry it".to_string(),
    };
    let relation = |l: &LoadBreakdown, name: &str| {
        let p = l.mode(name).map_or(Phasor::ZERO, |m| m.load);
        let angle = p.angle_deg_to(l.total.minus(p));
        format!(
            "{name}'s part of F_z 4P is {:.2e} ({:.0}% of the total) at {angle:.0}° from the \
             rest (they {})",
            p.amplitude(),
            100.0 * p.amplitude() / l.total.amplitude(),
            if angle < 90.0 { "add" } else { "cancel" }
        )
    };
    let mut text = format!(
        "What drives the trend (hub_load_breakdown, {}, at {stiffness} × e^(±{TREND_STEP}); \
         trend_breakdowns.json): d ln F_z/d ln {stiffness} = {slope:+.2}, of which by mode \
         {listed}, remainder {remainder:+.2}: {by_mode}. By integral aerodynamic \
         {aero:+.2}, inertial {inertial:+.2}: {by_integral}",
        t.configuration,
    );
    if !lag {
        let name = setter.map_or(largest, |s| s.0);
        text += &format!(". At the design {}", relation(at, &name));
    } else {
        let nb = t.at.harmonic as f64;
        let nearest = |l: &LoadBreakdown| {
            l.modes
                .iter()
                .min_by(|a, b| {
                    (a.frequency_per_rev - nb)
                        .abs()
                        .total_cmp(&(b.frequency_per_rev - nb).abs())
                })
                .map(|m| (m.mode.clone(), m.frequency_per_rev))
        };
        if let Some((name, frequency)) = nearest(at) {
            let below = &t.below_resonance.fz;
            let below_frequency = below.mode(&name).map_or(f64::NAN, |m| m.frequency_per_rev);
            text += &format!(
                ". At the design the mode nearest {nb}/rev is {name} ({frequency:.3}/rev): {}; \
                 at {stiffness} × {BELOW_RESONANCE} ({name} {below_frequency:.3}/rev, below \
                 the resonance) {}",
                relation(at, &name),
                relation(below, &name)
            );
        }
    }
    text + "."
}

/// The trend breakdown of a configuration ("baseline", "with the added mass").
pub(super) fn trend_breakdown<'a>(
    r: &'a Results,
    configuration: &str,
) -> Option<&'a TrendBreakdown> {
    r.trend_breakdowns
        .iter()
        .find(|t| t.configuration == configuration)
}

/// [`what_sets_the_trend`] for a configuration, after a space; empty without it.
pub(super) fn explained(r: &Results, configuration: &str, lag: bool) -> String {
    trend_breakdown(r, configuration).map_or(String::new(), |t| {
        format!(" {}", what_sets_the_trend(t, lag))
    })
}

/// The paper-like model's stiffness trends of a configuration.
pub(super) fn paper_like<'a>(r: &'a Results, configuration: &str) -> Option<&'a PaperLikeTrends> {
    r.paper_like_trends
        .iter()
        .find(|t| t.configuration == configuration)
}

/// The paper-like model's F_z 4P at a uniform factor on a stiffness, % from its design's.
pub(super) fn paper_like_change(t: &PaperLikeTrends, kind: Property, factor: f64) -> f64 {
    t.fz_4p_at
        .iter()
        .find(|(k, f, _)| *k == kind && *f == factor)
        .map_or(f64::NAN, |(_, _, fz)| change(t.fz_4p, *fz))
}

/// What the `why` of a paper-like row starts with: which model, and whether it changes
/// the full model's verdict (`full`) to its own (`like`).
pub(super) fn paper_like_why(full: Verdict, like: Verdict) -> String {
    format!(
        "the paper-like model (discretisation.rotary_inertia and tension_torsion false: no \
         bending rotary inertia, no tension–torsion stiffness), by the rule of the full \
         model's row above; {}",
        if full == like {
            format!("it keeps that row's verdict ({})", full.text())
        } else {
            format!(
                "it changes that row's verdict, {} → {}",
                full.text(),
                like.text()
            )
        }
    )
}

pub(super) fn fig7(r: &Results, out: &mut Vec<Statement>) {
    let section = "Fig. 7";
    let base = &r.baseline_case.outputs;
    let sweep = |k: Property| {
        &r.stiffness
            .iter()
            .find(|(kind, _)| *kind == k)
            .expect("the three stiffness sweeps")
            .1
    };
    let (flap, lag, gj) = (
        sweep(Property::EiFlap),
        sweep(Property::EiLag),
        sweep(Property::Gj),
    );
    let value = |s: &Sweep, f: f64, o: Output| {
        case_at(s, f).map_or(f64::NAN, |c| c.outputs.get(&o).copied().unwrap_or(f64::NAN))
    };
    // Where the second lag frequency crosses 4/rev, by linear interpolation.
    let mut lag_cases: Vec<&CaseResult> = lag.cases.iter().collect();
    lag_cases.sort_by(|a, b| a.value.total_cmp(&b.value));
    let crossing = lag_cases.windows(2).find_map(|w| {
        let (a, b) = (
            w[0].outputs[&LAG_2_FREQUENCY],
            w[1].outputs[&LAG_2_FREQUENCY],
        );
        ((a - 4.0) * (b - 4.0) <= 0.0 && a != b)
            .then(|| w[0].value + (4.0 - a) / (b - a) * (w[1].value - w[0].value))
    });
    let lowest = lag_cases.first().expect("cases exist");
    push(
        out,
        section,
        "With reduced lag bending stiffness the second lag frequency comes closer to 4/rev and \
         a resonance condition is possible",
        "4.3 /rev at the baseline",
        format!(
            "{:.3} /rev at the baseline, {:.3} at EI_z × {}; {}",
            base[&LAG_2_FREQUENCY],
            lowest.outputs[&LAG_2_FREQUENCY],
            lowest.value,
            crossing.map_or("does not reach 4/rev".to_string(), |f| format!(
                "4/rev at EI_z × {f:.3}"
            ))
        ),
        if crossing.is_some() {
            Verdict::Agrees
        } else {
            Verdict::Disagrees
        },
        "agrees if it crosses 4/rev within the sweep".to_string(),
    );
    let f0 = base[&FZ_4P];
    let spreads: Vec<(&str, f64)> = [("EI flap", flap), ("EI lag", lag), ("GJ", gj)]
        .into_iter()
        .map(|(n, s)| (n, spread(s, FZ_4P, f0)))
        .collect();
    let text = |s: &[(&str, f64)]| {
        s.iter()
            .map(|(n, v)| format!("{n} {v:.0}%"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let largest = spreads
        .iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .expect("three sweeps");
    let factors = format!(
        "{}–{}",
        lag_cases.first().map_or(f64::NAN, |c| c.value),
        lag_cases.last().map_or(f64::NAN, |c| c.value)
    );
    push(
        out,
        section,
        "For the 4/rev vertical hub shear, the largest influence is due to the lag bending \
         stiffness",
        "",
        format!("span of F_z 4P over factors {factors}: {}", text(&spreads)),
        if largest.0 == "EI lag" {
            Verdict::Agrees
        } else {
            Verdict::Disagrees
        },
        "spans over the stable cases, % of the baseline".to_string(),
    );
    let (robust_lag, lag_range) = robust(r, FZ_4P, true);
    let slope_lag = r.robustness[0].slopes[&FZ_4P].1;
    let slight = change(f0, value(lag, 0.95, FZ_4P));
    let slight_text = "A slight reduction of the lag bending stiffness from the baseline value \
                       reduces the vertical hub shear";
    let lag_verdict = trend_verdict(slight < 0.0, robust_lag);
    push(
        out,
        section,
        slight_text,
        "reduces",
        format!(
            "full model: EI_z × 0.95: F_z 4P {slight:+.1}%; exact d ln F_z/d ln EI_z = \
             {slope_lag:+.2} (so softening {} it)",
            if slope_lag < 0.0 { "raises" } else { "lowers" }
        ),
        lag_verdict,
        (if slight < 0.0 {
            format!("as the paper; {lag_range}")
        } else if robust_lag {
            format!(
                "the opposite sign to the paper's, in the sweep and in the exact derivative, \
                 and in every variant: {lag_range}. Our shear rises steadily towards the \
                 second-lag resonance and its minimum lies below the resonance (next row), \
                 where the paper's lies above it. Not explained by the modelling choices we \
                 could vary; to chase (the paper's unstated root, EA and aerodynamic terms, or \
                 the lag–flap coupling that lets a lag mode drive a vertical shear)."
            )
        } else {
            format!("the sign depends on the model: {lag_range}.")
        }) + &explained(r, "baseline", true),
    );
    if let Some(t) = paper_like(r, "baseline") {
        let like_slight = paper_like_change(t, Property::EiLag, 0.95);
        let like_slope = t.slopes[&FZ_4P].1;
        let like = trend_verdict(
            like_slight < 0.0,
            robust_lag && like_slope.signum() == slope_lag.signum(),
        );
        push(
            out,
            section,
            slight_text,
            "reduces",
            format!(
                "paper-like model: EI_z × 0.95: F_z 4P {like_slight:+.1}%; exact d ln F_z/d ln \
                 EI_z = {like_slope:+.2} (full model {slope_lag:+.2})"
            ),
            like,
            paper_like_why(lag_verdict, like) + ".",
        );
    }
    let peak = lag
        .cases
        .iter()
        .filter(|c| c.status == CaseStatus::Ok)
        .max_by(|a, b| a.outputs[&FZ_4P].total_cmp(&b.outputs[&FZ_4P]))
        .expect("stable cases exist");
    let trough = lag
        .cases
        .iter()
        .filter(|c| c.status == CaseStatus::Ok)
        .min_by(|a, b| a.outputs[&FZ_4P].total_cmp(&b.outputs[&FZ_4P]))
        .expect("stable cases exist");
    let below_90 = change(f0, value(lag, 0.85, FZ_4P));
    push(
        out,
        section,
        "A further reduction (less than 90% of the baseline value) aggravates the vertical \
         hub shear, due to the resonance of the second lag mode",
        "worse below 0.9",
        format!(
            "EI_z × 0.85: {below_90:+.0}%; peak at × {} ({}, second lag {:.3} /rev); lowest at \
             × {} ({})",
            peak.value,
            pct(f0, peak.outputs[&FZ_4P]),
            peak.outputs[&LAG_2_FREQUENCY],
            trough.value,
            pct(f0, trough.outputs[&FZ_4P])
        ),
        if below_90 > 0.0 && peak.value < 0.9 {
            Verdict::Agrees
        } else {
            Verdict::Disagrees
        },
        "agrees if 0.85 is worse than the baseline and the peak lies below 0.9; the \
         resonance is where the second lag crosses 4/rev"
            .to_string(),
    );
    let (robust_flap, flap_range) = robust(r, FZ_4P, false);
    let (soft, stiff) = (
        change(f0, value(flap, 0.9, FZ_4P)),
        change(f0, value(flap, 1.1, FZ_4P)),
    );
    let flap_text = "The softening of the flap bending stiffness somewhat reduces the vertical \
                     hub shear, whereas the stiffening increases it";
    let flap_verdict = |soft: f64, stiff: f64, robust: bool| {
        if (soft < 0.0) != (stiff > 0.0) {
            Verdict::Partly
        } else {
            trend_verdict(soft < 0.0 && stiff > 0.0, robust)
        }
    };
    let agrees = soft < 0.0 && stiff > 0.0;
    let partly = (soft < 0.0) != (stiff > 0.0);
    let full_flap = flap_verdict(soft, stiff, robust_flap);
    let slope_flap = r.robustness[0].slopes[&FZ_4P].0;
    push(
        out,
        section,
        flap_text,
        "softer: lower",
        format!(
            "full model: EI_y × 0.9: {soft:+.1}%, × 1.1: {stiff:+.1}%; exact d ln F_z/d ln \
             EI_y = {slope_flap:+.2}"
        ),
        full_flap,
        (if agrees || partly {
            format!("{flap_range}.")
        } else if robust_flap {
            format!(
                "opposite in our model: stiffening lowers the 4P vertical shear, in every \
                 variant: {flap_range}. To chase together with the lag-stiffness trend: both \
                 are trends of the same 4P vertical shear."
            )
        } else {
            format!("the sign depends on the model: {flap_range}.")
        }) + &explained(r, "baseline", false),
    );
    if let Some(t) = paper_like(r, "baseline") {
        let (like_soft, like_stiff) = (
            paper_like_change(t, Property::EiFlap, 0.9),
            paper_like_change(t, Property::EiFlap, 1.1),
        );
        let like_slope = t.slopes[&FZ_4P].0;
        let robust = robust_flap && like_slope.signum() == slope_flap.signum();
        let like = flap_verdict(like_soft, like_stiff, robust);
        push(
            out,
            section,
            flap_text,
            "softer: lower",
            format!(
                "paper-like model: EI_y × 0.9: {like_soft:+.1}%, × 1.1: {like_stiff:+.1}%; \
                 exact d ln F_z/d ln EI_y = {like_slope:+.2} (full model {slope_flap:+.2})"
            ),
            like,
            paper_like_why(full_flap, like) + ".",
        );
    }
    let gj_spread = spreads[2].1;
    push(
        out,
        section,
        "The influence of the torsional stiffness on the vertical hub shear is quite small",
        "",
        format!("span of F_z 4P: {}", text(&spreads)),
        if spreads.iter().all(|s| s.1 >= gj_spread) {
            Verdict::Agrees
        } else {
            Verdict::Disagrees
        },
        "agrees if GJ's span is the smallest".to_string(),
    );
    let m0 = base[&ROOT_MY_3P];
    let m_spreads: Vec<(&str, f64)> = [("EI flap", flap), ("EI lag", lag), ("GJ", gj)]
        .into_iter()
        .map(|(n, s)| (n, spread(s, ROOT_MY_3P, m0)))
        .collect();
    let m_largest = m_spreads
        .iter()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .expect("three sweeps");
    push(
        out,
        section,
        "For the 3/rev hub moment, the largest influence is due to the flap bending stiffness",
        "",
        format!("span of M_yR 3P: {}", text(&m_spreads)),
        if m_largest.0 == "EI flap" {
            Verdict::Agrees
        } else {
            Verdict::Disagrees
        },
        "spans over the stable cases, % of the baseline".to_string(),
    );
    let (soft, stiff) = (
        change(m0, value(flap, 0.9, ROOT_MY_3P)),
        change(m0, value(flap, 1.1, ROOT_MY_3P)),
    );
    push(
        out,
        section,
        "The softening of the flap bending stiffness increases the hub moment, and the \
         stiffening reduces the moment",
        "softer: higher",
        format!("EI_y × 0.9: {soft:+.1}%, × 1.1: {stiff:+.1}%"),
        match (soft > 0.0, stiff < 0.0) {
            (true, true) => Verdict::Agrees,
            (false, false) => Verdict::Disagrees,
            _ => Verdict::Partly,
        },
        "the paper's own surprise (a stiffer blade passes less 3P moment) is reproduced"
            .to_string(),
    );
    let small = m_spreads[1].1 <= 0.5 * m_spreads[0].1 && m_spreads[2].1 <= 0.5 * m_spreads[0].1;
    push(
        out,
        section,
        "The variation of the lag bending stiffness has a small effect on the hub moment; the \
         torsional stiffness a negligible one",
        "",
        format!("span of M_yR 3P: {}", text(&m_spreads)),
        if small {
            Verdict::Agrees
        } else {
            Verdict::Disagrees
        },
        "agrees if both spans are at most half the flap stiffness's".to_string(),
    );
    let m_peak = change(m0, peak.outputs[&ROOT_MY_3P]);
    let f_peak = change(f0, peak.outputs[&FZ_4P]);
    push(
        out,
        section,
        "The hub moment does not show any influence due to the resonance at 4/rev, because it \
         originates from 3/rev and 5/rev blade root loads",
        "",
        format!(
            "at the shear's peak (EI_z × {}): M_yR 3P {m_peak:+.1}% while F_z 4P {f_peak:+.0}%",
            peak.value
        ),
        if m_peak.abs() < 0.05 * f_peak.abs() {
            Verdict::Agrees
        } else {
            Verdict::Disagrees
        },
        "agrees if the moment moves by less than a twentieth of the shear".to_string(),
    );
}
