//! The paper's statements beside our numbers, each with a verdict and, where we differ,
//! the likely reason. Every number here except the paper's comes from the run; the
//! rules that turn numbers into verdicts are stated with each statement.

mod stiffness_trends;

use serde::Serialize;
use stiffness_trends::{explained, fig7, paper_like, paper_like_why, robust};

use super::compute::{
    BELOW_RESONANCE, FIG89_NSM_ELEMENT, FZ_4P, LAG_2_FREQUENCY, MX_4P, PAPER_LIKE, PaperLikeTrends,
    ROOT_MY_3P, Results, TIP_FLAP_0DEG, TREND_STEP, TrendBreakdown,
};
use rotoropt::hub_load_breakdown::{LoadBreakdown, Phasor};
use rotoropt::output::Output;
use rotoropt::problem::Property;
use rotoropt::sweep::{CaseResult, CaseStatus, Sweep};

/// How our number compares with the paper's statement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    /// Agrees (within the stated tolerance).
    Agrees,
    /// Agrees in direction or in part, not in size or in every part.
    Partly,
    /// Disagrees, by an amount the modelling differences can explain.
    Disagrees,
    /// Disagrees in sign or kind, and no modelling variant we tried changes that: a
    /// finding to chase.
    Finding,
    /// Measured anew by every run: compared in TIMING.md, not here.
    Timing,
}

impl Verdict {
    /// As the report writes it.
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Partly => "partly",
            Verdict::Disagrees => "disagrees",
            Verdict::Finding => "FINDING",
            Verdict::Timing => "see TIMING.md",
        }
    }
}

/// One statement of the paper and our number.
#[derive(Debug, Clone, Serialize)]
pub struct Statement {
    /// The figure or section of the paper.
    pub section: String,
    /// What the paper says (its words, shortened).
    pub paper: String,
    /// The paper's number, if it gives one.
    pub paper_value: String,
    /// Ours.
    pub ours: String,
    /// The verdict.
    pub verdict: Verdict,
    /// The rule applied, and where we differ, the likely reason.
    pub why: String,
}

/// Sections in report order.
pub const SECTIONS: [&str; 10] = [
    "Frequencies",
    "Fig. 1",
    "Figs. 2 and 3",
    "Fig. 5",
    "Fig. 6",
    "Fig. 7",
    "Figs. 8 and 9",
    "Conclusions",
    "Optimisation",
    "Fig. 4",
];

/// Every statement, in report order.
pub fn all(r: &Results) -> Vec<Statement> {
    let mut s = Vec::new();
    frequencies(r, &mut s);
    fig1(r, &mut s);
    figs_2_3(r, &mut s);
    fig5(r, &mut s);
    fig6(r, &mut s);
    fig7(r, &mut s);
    figs_8_9(r, &mut s);
    conclusions(r, &mut s);
    optimisation(r, &mut s);
    fig4(&mut s);
    s
}

fn push(
    out: &mut Vec<Statement>,
    section: &str,
    paper: &str,
    paper_value: &str,
    ours: String,
    verdict: Verdict,
    why: String,
) {
    out.push(Statement {
        section: section.to_string(),
        paper: paper.to_string(),
        paper_value: paper_value.to_string(),
        ours,
        verdict,
        why,
    });
}

/// A relative change as a signed percentage.
fn pct(from: f64, to: f64) -> String {
    format!("{:+.1}%", 100.0 * (to / from - 1.0))
}

fn change(from: f64, to: f64) -> f64 {
    100.0 * (to / from - 1.0)
}

/// A size against the paper's: agrees within half the paper's number, partly with the
/// same sign, disagrees with the opposite sign.
fn size_verdict(ours: f64, paper: f64) -> Verdict {
    if ours.signum() != paper.signum() {
        Verdict::Disagrees
    } else if (ours - paper).abs() <= 0.5 * paper.abs() {
        Verdict::Agrees
    } else {
        Verdict::Partly
    }
}

/// A sign trend that the modelling variants may or may not change: `agrees` if it
/// agrees, otherwise a finding when every variant's trend has our sign, else a
/// disagreement.
fn trend_verdict(agrees: bool, robust: bool) -> Verdict {
    match (agrees, robust) {
        (true, _) => Verdict::Agrees,
        (false, true) => Verdict::Finding,
        (false, false) => Verdict::Disagrees,
    }
}

fn frequency_row<'a>(r: &'a Results, label: &str) -> &'a super::compute::FrequencyRow {
    r.frequencies
        .iter()
        .find(|f| f.label == label)
        .expect("the frequency designs are fixed")
}

/// The frequency statements, each with the full model's numbers (the verdict's) and the
/// paper-like model's beside them ([`super::compute::PAPER_LIKE`]).
fn frequencies(r: &Results, out: &mut Vec<Statement>) {
    let section = "Frequencies";
    let base = frequency_row(r, "baseline");
    let paper_like = |label: &str| frequency_row(r, &format!("{label}{PAPER_LIKE}"));
    let base_like = paper_like("baseline");
    // The paper prints two decimals (±0.005); beyond that we allow 1% for the modelling.
    let close = |ours: f64, paper: f64| (ours - paper).abs() <= 0.005 + 0.01 * paper;
    let reason_root = "the paper leaves the root open; we clamp the beam at the hub centre \
                       (no hinge offset, no flexure), which a root offset would stiffen";
    let get = |f: &super::compute::FrequencyRow, name: &str| match name {
        "first flap" => f.flap_1,
        "first lag" => f.lag_1,
        _ => f.torsion_1,
    };
    for (name, paper, paper_text) in [
        ("first flap", 1.13, "1.13"),
        ("first lag", 0.70, "0.70"),
        ("first torsion", 4.47, "4.47"),
    ] {
        let (ours, like) = (get(base, name), get(base_like, name));
        let agrees = close(ours, paper);
        let why = if agrees {
            format!(
                "within the paper's rounding and 1% (the paper-like model: {})",
                pct(paper, like)
            )
        } else if name == "first torsion" {
            format!(
                "{:+.1}%; without the tension–torsion stiffness T k_A² φ′² and the bending \
                 rotary inertia (the paper-like model) ours is {like:.3} /rev ({}): the \
                 paper evidently carried less of that Hodges–Dowell term than we do",
                change(paper, ours),
                pct(paper, like)
            )
        } else {
            format!(
                "{:+.1}% ({} with the paper-like model); {reason_root}",
                change(paper, ours),
                pct(paper, like)
            )
        };
        push(
            out,
            section,
            &format!("The {name} frequency of the baseline blade"),
            &format!("{paper_text} /rev"),
            format!("{ours:.4} /rev (paper-like model {like:.4})"),
            if agrees {
                Verdict::Agrees
            } else {
                Verdict::Disagrees
            },
            why,
        );
    }
    let (lag2, lag2_like) = (base.lag_2, base_like.lag_2);
    // One decimal printed (±0.05) and 1%.
    let agrees = (lag2 - 4.3).abs() <= 0.05 + 0.01 * 4.3;
    push(
        out,
        section,
        "The second lag mode rotating frequency for the baseline value is 4.3/rev",
        "4.3 /rev",
        format!("{lag2:.4} /rev (paper-like model {lag2_like:.4})"),
        if agrees {
            Verdict::Agrees
        } else {
            Verdict::Disagrees
        },
        format!(
            "{} ({}; the paper-like model, without the bending rotary inertia, {})",
            if agrees {
                "within the paper's rounding (one decimal) and 1%"
            } else {
                "beyond the paper's rounding (one decimal) and 1%"
            },
            pct(4.3, lag2),
            pct(4.3, lag2_like)
        ),
    );
    let mut relative = Vec::new();
    for (what, label, get, paper_from, paper_to) in [
        (
            "a 20% uniform increase in flap bending stiffness (EI_y) would raise its flap \
             frequency from 1.13 to 1.14/rev",
            "ei_flap × 1.2",
            (|f: &super::compute::FrequencyRow| f.flap_1) as fn(&_) -> f64,
            1.13,
            1.14,
        ),
        (
            "a 20% increase in lag bending stiffness (EI_z) would raise its lag frequency \
             from 0.70 to 0.75/rev",
            "ei_lag × 1.2",
            |f| f.lag_1,
            0.70,
            0.75,
        ),
        (
            "a 20% increase in torsional stiffness (GJ) would change the torsional frequency \
             from 4.47 to 4.88/rev",
            "gj × 1.2",
            |f| f.torsion_1,
            4.47,
            4.88,
        ),
    ] {
        let (from, to) = (get(base), get(frequency_row(r, label)));
        let (from_like, to_like) = (get(base_like), get(paper_like(label)));
        relative.push((label, to / from - 1.0));
        let (ours_rise, paper_rise) = (to - from, paper_to - paper_from);
        // Each printed value carries ±0.005, so the rise ±0.01; and 10% of the rise.
        let agrees = (ours_rise - paper_rise).abs() <= 0.01 + 0.1 * paper_rise.abs();
        let mut why = format!(
            "the rise, {ours_rise:+.3} /rev against the paper's {paper_rise:+.2}, within the \
             rounding of two printed values (±0.01) and 10%"
        );
        if !agrees {
            why = format!(
                "the rise differs by more than the rounding: {ours_rise:+.3} against \
                 {paper_rise:+.2} /rev"
            );
        }
        if label == "gj × 1.2" {
            why += &format!(
                "; the level is {:.2} /rev above the paper's, as at the baseline, and the \
                 paper-like model's {:.2} /rev",
                to - paper_to,
                to_like - paper_to
            );
        }
        push(
            out,
            section,
            what,
            &format!("{paper_from:.2} → {paper_to:.2} /rev"),
            format!("{from:.4} → {to:.4} /rev (paper-like model {from_like:.4} → {to_like:.4})"),
            if agrees {
                Verdict::Agrees
            } else {
                Verdict::Disagrees
            },
            why,
        );
    }
    let smallest = relative
        .iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("three designs");
    push(
        out,
        section,
        "The smallest change in the rotating frequency due to the stiffness change occurs in \
         the flap mode",
        "",
        relative
            .iter()
            .map(|(l, c)| format!("{l}: {:+.1}%", 100.0 * c))
            .collect::<Vec<_>>()
            .join(", "),
        if smallest.0 == "ei_flap × 1.2" {
            Verdict::Agrees
        } else {
            Verdict::Disagrees
        },
        "the flap stiffness is mostly centrifugal".to_string(),
    );
}

fn fig1(r: &Results, out: &mut Vec<Statement>) {
    let section = "Fig. 1";
    let h = |n: usize| r.baseline.root_load_harmonics[&format!("{n}p")].to_array();
    let fz3 = h(3)[2];
    let (largest_n, largest) = (4..=6)
        .map(|n| (n, h(n)[2]))
        .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    let fz2 = h(2)[2];
    let agrees = fz3 > largest && fz3 >= 2.0 * h(4)[2];
    push(
        out,
        section,
        "The 3/rev vertical root shear, though a very dominating harmonic component in the \
         rotating frame, gets cancelled at the hub level",
        "",
        format!(
            "F_zR 3P = {fz3:.3e}, {:.1}× the 4P and {:.1}× the largest of 4P–6P ({largest_n}P); \
             the 2P is {:.1}× the 3P; the hub loads hold only multiples of 4/rev",
            fz3 / h(4)[2],
            fz3 / largest,
            fz2 / fz3
        ),
        if agrees {
            Verdict::Agrees
        } else {
            Verdict::Disagrees
        },
        "agrees if the 3P is the largest of 3P–6P and at least twice the 4P; the 2P, which \
         the paper's Fig. 1 of higher harmonics may not show, is larger still"
            .to_string(),
    );
    let ratios: Vec<(&str, f64)> = [("F_xR", 0), ("F_zR", 2), ("M_yR", 4)]
        .into_iter()
        .map(|(name, k)| (name, h(5)[k] / h(3)[k]))
        .collect();
    // "Quite negligible": we read it as below a fifth.
    let agrees = ratios.iter().all(|(_, q)| *q < 0.2);
    push(
        out,
        section,
        "The 5/rev harmonic of the blade root forces and moments is quite negligible as \
         compared with the 3/rev harmonic",
        "",
        ratios
            .iter()
            .map(|(n, q)| format!("{n} 5P/3P = {q:.3}"))
            .collect::<Vec<_>>()
            .join(", "),
        if agrees {
            Verdict::Agrees
        } else {
            Verdict::Disagrees
        },
        "agrees if every ratio is below 0.2".to_string(),
    );
    let nb = r.problem.rotor.blades as f64;
    let ratio = r.baseline.hub_loads_4p.fz / (nb * h(4)[2]);
    push(
        out,
        section,
        "The 4/rev vertical shear force originates from the 4/rev vertical root shear over \
         all blades",
        "",
        format!(
            "F_z 4P (hub) / ({nb} × F_zR 4P) = {:.1e} away from 1",
            (ratio - 1.0).abs()
        ),
        if (ratio - 1.0).abs() < 1e-9 {
            Verdict::Agrees
        } else {
            Verdict::Disagrees
        },
        "exact for identical blades without precone: the check is of the force summation"
            .to_string(),
    );
}

fn figs_2_3(r: &Results, out: &mut Vec<Statement>) {
    let m = &r.midspan;
    let scales = r.midspan_scales();
    for (output, what) in [
        (
            TIP_FLAP_0DEG,
            "Fig. 2: derivatives of the steady flap tip response at ψ = 0",
        ),
        (FZ_4P, "Fig. 3: derivatives of the 4/rev vertical hub shear"),
    ] {
        let a: Vec<f64> = m.analytic[&output]
            .iter()
            .zip(&scales)
            .map(|(g, s)| g * s)
            .collect();
        let c: Vec<f64> = m.central[&output]
            .iter()
            .zip(&scales)
            .map(|(g, s)| g * s)
            .collect();
        let largest = a.iter().fold(0.0_f64, |x, g| x.max(g.abs()));
        // Signs are compared where the derivative is more than 1% of the largest.
        let counted: Vec<usize> = (0..a.len())
            .filter(|&j| a[j].abs() > 0.01 * largest)
            .collect();
        let same = counted
            .iter()
            .filter(|&&j| a[j].signum() == c[j].signum())
            .count();
        let worst = (0..a.len())
            .map(|j| (a[j] - c[j]).abs() / largest)
            .fold(0.0, f64::max);
        let agrees = same == counted.len() && worst <= 0.05;
        push(
            out,
            "Figs. 2 and 3",
            &format!(
                "{what} with respect to the design variables at midspan: the finite-difference \
                 and direct analytical approaches show identical trends"
            ),
            "",
            format!(
                "same sign for {same} of {} non-negligible derivatives; largest difference \
                 {:.2}% of the largest (derivatives × design range, element {})",
                counted.len(),
                100.0 * worst,
                m.element
            ),
            if agrees {
                Verdict::Agrees
            } else {
                Verdict::Disagrees
            },
            "agrees if every sign matches and the difference is below 5% of the largest; \
             the ±3% steps see the curvature (tests/sensitivity.rs meets 1e-6 with small steps)"
                .to_string(),
        );
    }
}

fn case_at(sweep: &Sweep, value: f64) -> Option<&CaseResult> {
    sweep
        .cases
        .iter()
        .find(|c| (c.value - value).abs() <= 1e-9 * value.abs().max(1.0))
}

fn fig5(r: &Results, out: &mut Vec<Statement>) {
    let section = "Fig. 5";
    let base = &r.baseline_case.outputs;
    let n = r.problem.blade.elements.len();
    let label = |at: f64| format!("{:.0}% chord", 100.0 * at);
    let at_element = |sweep: &Sweep, e: usize, o: Output| -> f64 {
        case_at(sweep, e as f64)
            .map_or(f64::NAN, |c| c.outputs.get(&o).copied().unwrap_or(f64::NAN))
    };
    let unstable: usize = r
        .nsm
        .iter()
        .flat_map(|(_, s)| &s.cases)
        .filter(|c| c.status != CaseStatus::Ok)
        .count();
    // The best spanwise station for each output, over every chordwise position.
    let mut best_stations = Vec::new();
    let mut texts = Vec::new();
    for (o, what) in [(FZ_4P, "F_z 4P"), (ROOT_MY_3P, "M_yR 3P")] {
        let best = r
            .nsm
            .iter()
            .flat_map(|(at, s)| s.cases.iter().map(move |c| (*at, c)))
            .filter(|(_, c)| c.status == CaseStatus::Ok)
            .min_by(|a, b| a.1.outputs[&o].total_cmp(&b.1.outputs[&o]));
        if let Some((at, c)) = best {
            best_stations.push(c.abscissa);
            texts.push(format!(
                "{what} lowest with the mass at x = {:.1}R, {} ({})",
                c.abscissa,
                label(at),
                pct(base[&o], c.outputs[&o])
            ));
        }
    }
    let near = |x: f64, y: f64| (x - y).abs() < 0.05;
    push(
        out,
        section,
        "The best location to add nonstructural mass for vibration reductions is at the \
         outboard station, around the 70% spanwise location (second element) for the \
         vertical shear and flapwise hub moment",
        "0.7R for both",
        texts.join("; "),
        if best_stations.iter().all(|&x| near(x, 0.7)) {
            Verdict::Agrees
        } else if best_stations.iter().all(|&x| x >= 0.7 - 0.05) {
            Verdict::Partly
        } else {
            Verdict::Disagrees
        },
        format!(
            "masses at the element midpoints (0.1R … 0.9R); agrees if both are lowest at 0.7R, \
             partly if outboard of it; the paper counts elements from the tip. {unstable} of \
             the {} cases are unstable",
            r.nsm.iter().map(|(_, s)| s.cases.len()).sum::<usize>()
        ),
    );
    let element_07 = (0..n).find(|&e| {
        r.nsm[0]
            .1
            .cases
            .get(e)
            .is_some_and(|c| near(c.abscissa, 0.7))
    });
    if let Some(e) = element_07 {
        for (o, what, paper) in [
            (FZ_4P, "vertical hub shear", -15.0),
            (ROOT_MY_3P, "hub moment", -17.0),
        ] {
            let changes: Vec<(f64, f64)> = r
                .nsm
                .iter()
                .map(|(at, s)| (*at, change(base[&o], at_element(s, e, o))))
                .collect();
            let closest = changes
                .iter()
                .min_by(|a, b| (a.1 - paper).abs().total_cmp(&(b.1 - paper).abs()))
                .expect("three chord positions");
            push(
                out,
                section,
                &format!(
                    "With a 5% extra weight at this spanwise location (0.7R), a reduction of \
                     {:.0}% for the {what}",
                    -paper
                ),
                &format!("{paper:+.0}%"),
                changes
                    .iter()
                    .map(|(at, c)| format!("{c:+.1}% ({})", label(*at)))
                    .collect::<Vec<_>>()
                    .join(", "),
                size_verdict(closest.1, paper),
                format!(
                    "the paper does not say at which chordwise position, so the verdict takes \
                     the closest ({}); agrees if within half the paper's number{}",
                    label(closest.0),
                    if size_verdict(closest.1, paper) == Verdict::Agrees {
                        ""
                    } else {
                        ". Our load responds less to the mass here; the paper's unstated EA \
                         and root, and the 2-flap-mode truncation (which puts our 4P shear 12% \
                         low, results/VALIDATION.md), all move it"
                    }
                ),
            );
        }
        let fwd = r.nsm.iter().find(|(at, _)| *at < 0.25).map(|(_, s)| s);
        let aft = r.nsm.iter().find(|(at, _)| *at > 0.25).map(|(_, s)| s);
        if let (Some(fwd), Some(aft)) = (fwd, aft) {
            let c = change(at_element(fwd, e, FZ_4P), at_element(aft, e, FZ_4P));
            push(
                out,
                section,
                "Around the 70% spanwise location, the mass at the 35% chord position (aft) \
                 reduces the 4/rev vertical shear by 6% from the value with the mass at 15% \
                 chord (forward)",
                "−6%",
                format!("{c:+.2}%"),
                size_verdict(c, -6.0),
                format!(
                    "agrees if within half the paper's number{}",
                    if c.abs() < 1.0 {
                        ". In our model the chordwise position of this mass hardly matters at \
                         0.7R: 5% of the blade mass a tenth of the chord off the axis adds \
                         little flap–torsion coupling beside the blade's own section inertia"
                    } else {
                        ""
                    }
                ),
            );
            let better: Vec<(f64, bool, f64)> = (0..n)
                .map(|e| {
                    let (f, a) = (at_element(fwd, e, FZ_4P), at_element(aft, e, FZ_4P));
                    (
                        case_at(fwd, e as f64).map_or(f64::NAN, |c| c.abscissa),
                        f < a,
                        change(a, f),
                    )
                })
                .collect();
            let inboard_forward = better[..n - 1].iter().filter(|b| b.1).count();
            let tip_aft = !better[n - 1].1;
            push(
                out,
                section,
                "The forward location of nonstructural mass is generally favorable for \
                 vibration reduction, except near the blade tip where the aft location is more \
                 favorable",
                "",
                better
                    .iter()
                    .map(|(x, f, c)| {
                        format!(
                            "{x:.1}R: {} ({c:+.1}% forward against aft)",
                            if *f { "forward" } else { "aft" }
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("; "),
                if tip_aft && 2 * inboard_forward > n - 1 {
                    Verdict::Agrees
                } else if tip_aft || 2 * inboard_forward > n - 1 {
                    Verdict::Partly
                } else {
                    Verdict::Disagrees
                },
                "by the 4P vertical shear; agrees if aft is better at the tip element and \
                 forward at most of the others"
                    .to_string(),
            );
        }
    }
    let axis = r
        .nsm
        .iter()
        .find(|(at, _)| *at == r.problem.blade.elastic_axis_chord)
        .map(|(_, s)| s);
    if let Some(s) = axis {
        for (e, paper, higher) in [
            (
                0,
                "When a concentrated mass is near the blade root, the oscillatory hub loads are \
                 generally higher",
                true,
            ),
            (
                n - 1,
                "With a concentrated mass near the blade tip the oscillatory hub loads are lower \
                 than the baseline values",
                false,
            ),
        ] {
            let c: Vec<f64> = [FZ_4P, ROOT_MY_3P]
                .iter()
                .map(|&o| change(base[&o], at_element(s, e, o)))
                .collect();
            let matches = c.iter().filter(|&&x| (x > 0.0) == higher).count();
            push(
                out,
                section,
                paper,
                "",
                format!(
                    "mass at {:.1}R on the elastic axis: F_z 4P {:+.1}%, M_yR 3P {:+.1}%",
                    case_at(s, e as f64).map_or(f64::NAN, |c| c.abscissa),
                    c[0],
                    c[1]
                ),
                match matches {
                    2 => Verdict::Agrees,
                    1 => Verdict::Partly,
                    _ => Verdict::Disagrees,
                },
                "agrees if both loads move that way".to_string(),
            );
        }
    }
}

fn fig6(r: &Results, out: &mut Vec<Statement>) {
    let section = "Fig. 6";
    let cases = &r.cg.cases;
    let base = &r.baseline_case.outputs;
    // Cases in order of the c.g. position, forward (small % chord) first.
    let mut by_position: Vec<&CaseResult> = cases.iter().collect();
    by_position.sort_by(|a, b| a.abscissa.total_cmp(&b.abscissa));
    let onset = by_position.iter().position(|c| c.status != CaseStatus::Ok);
    let last_stable = match onset {
        Some(0) | None => None,
        Some(k) => Some(by_position[k - 1]),
    };
    if let Some(k) = onset {
        let first = by_position[k];
        let modes: Vec<String> = by_position[k..]
            .iter()
            .filter_map(|c| c.least_stable_mode.clone())
            .collect();
        let torsion = modes.iter().any(|m| m.starts_with("torsion"));
        let in_range = first.abscissa > 30.0 && first.abscissa <= 37.5;
        push(
            out,
            section,
            "An aft position (say, 35% chord) of the blade c.g. may result in the torsion mode \
             instability; more than 30% chord results in the instability of the torsion mode",
            "unstable beyond 30%, at ~35% chord",
            format!(
                "stable to {}, unstable from {:.1}% chord (Floquet σ = {:+.4} /rev); the \
                 growing mode, by strain energy: {}",
                last_stable.map_or("—".to_string(), |c| format!("{:.1}%", c.abscissa)),
                first.abscissa,
                first.max_real_part.unwrap_or(f64::NAN),
                modes.join(", ")
            ),
            if in_range && torsion {
                Verdict::Agrees
            } else if torsion {
                Verdict::Partly
            } else {
                Verdict::Disagrees
            },
            format!(
                "agrees if the onset lies in (30, 37.5]% chord and the torsion mode grows \
                 (sweep step 2.5% chord, Floquet with {} steps a revolution). At the onset \
                 the first torsion mode (4.6 /rev) coalesces with the second lag (4.26 /rev), \
                 so the growing mode shares both",
                r.floquet_steps
            ),
        );
        let aftmost = by_position.last().expect("cases exist");
        if let Some(ls) = last_stable {
            let min = by_position
                .iter()
                .min_by(|a, b| a.outputs[&FZ_4P].total_cmp(&b.outputs[&FZ_4P]))
                .expect("cases exist");
            let fz_jump = aftmost.outputs[&FZ_4P] / ls.outputs[&FZ_4P];
            let m_jump = aftmost.outputs[&ROOT_MY_3P] / ls.outputs[&ROOT_MY_3P];
            push(
                out,
                section,
                "Beyond 30% chord, the hub force and moment sharply increase, due to the \
                 instability of the torsion mode",
                "",
                format!(
                    "F_z 4P falls to its lowest at {:.1}% chord ({}), then at {:.1}% chord is \
                     {fz_jump:.1}× its value at {:.1}%; M_yR 3P is {m_jump:.1}× there",
                    min.abscissa,
                    pct(base[&FZ_4P], min.outputs[&FZ_4P]),
                    aftmost.abscissa,
                    ls.abscissa
                ),
                if fz_jump > 1.5 && m_jump > 1.5 && min.abscissa <= 32.5 {
                    Verdict::Agrees
                } else if fz_jump > 1.5 && m_jump > 1.5 {
                    Verdict::Partly
                } else {
                    Verdict::Disagrees
                },
                "agrees if both rise 1.5-fold past the last stable case and the shear's minimum \
                 is at or before 32.5% chord; the loads of unstable cases are those of a \
                 periodic solution the blade does not stay on, which the paper also plots"
                    .to_string(),
            );
        }
    } else {
        push(
            out,
            section,
            "An aft position (say, 35% chord) of the blade c.g. may result in the torsion mode \
             instability",
            "unstable at ~35% chord",
            "every case is stable".to_string(),
            Verdict::Disagrees,
            "no instability within the sweep".to_string(),
        );
    }
    let at = |percent: f64| {
        by_position
            .iter()
            .find(|c| (c.abscissa - percent).abs() < 1e-6)
            .copied()
    };
    let stable: Vec<&&CaseResult> = by_position
        .iter()
        .filter(|c| c.status == CaseStatus::Ok)
        .collect();
    if let (Some(front), Some(aft)) = (stable.first(), at(30.0)) {
        let f0 = base[&FZ_4P];
        let near_fwd = at(20.0);
        let (df, da) = (
            change(f0, front.outputs[&FZ_4P]),
            change(f0, aft.outputs[&FZ_4P]),
        );
        push(
            out,
            section,
            "The 4/rev vertical hub shear increases by a forward shift, and decreases by an \
             aft shift of the blade c.g. from the elastic axis",
            "",
            format!(
                "{df:+.1}% at {:.0}% chord{}, {da:+.1}% at 30% chord",
                front.abscissa,
                near_fwd.map_or(String::new(), |c| format!(
                    " ({:+.1}% at 20%)",
                    change(f0, c.outputs[&FZ_4P])
                ))
            ),
            match (df > 0.0, da < 0.0) {
                (true, true) => Verdict::Agrees,
                (false, false) => Verdict::Disagrees,
                _ => Verdict::Partly,
            },
            "agrees if the most forward stable c.g. raises it and 30% chord lowers it; near the \
             axis our shear is flat to a fraction of a percent forward"
                .to_string(),
        );
        let spread = |o: Output| {
            let v: Vec<f64> = stable.iter().map(|c| c.outputs[&o]).collect();
            let (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                    (l.min(*x), h.max(*x))
                });
            100.0 * (hi - lo) / base[&o]
        };
        let (sf, sm) = (spread(FZ_4P), spread(ROOT_MY_3P));
        push(
            out,
            section,
            "The 3/rev hub moment in the rotating frame is comparatively less sensitive to blade \
             c.g. offset, except for the sharp increase near 35% chord",
            "",
            format!(
                "over the stable cases M_yR 3P spans {sm:.0}% of its baseline, F_z 4P {sf:.0}%"
            ),
            if sm < sf {
                Verdict::Agrees
            } else {
                Verdict::Disagrees
            },
            if sm < sf {
                "agrees if the moment's span is the smaller".to_string()
            } else {
                let ahead = stable.iter().filter(|c| c.abscissa <= 25.0);
                let forward = ahead.clone().map(|c| c.outputs[&ROOT_MY_3P]);
                let (lo, hi) = forward.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                    (l.min(x), h.max(x))
                });
                let last = stable.last().expect("stable cases exist");
                format!(
                    "agrees if the moment's span is the smaller. Ahead of the elastic axis our \
                     moment spans only {:.0}%, but it climbs {} from the axis to {:.1}% chord, \
                     on the approach to the instability: the rise the paper sees near 35% \
                     begins earlier in ours",
                    100.0 * (hi - lo) / base[&ROOT_MY_3P],
                    pct(base[&ROOT_MY_3P], last.outputs[&ROOT_MY_3P]),
                    last.abscissa
                )
            },
        );
    }
}

/// The design-variable kinds ranked by their largest |derivative × design range| over
/// the elements.
fn ranking(r: &Results, which: usize, output: Output) -> Vec<(Property, f64)> {
    let variables = r.problem.design_variables();
    let g = &r.derivatives[which].outputs[&output].gradient;
    let mut kinds: Vec<(Property, f64)> = Vec::new();
    for (v, d) in variables.iter().zip(g) {
        let size = (d * v.scale).abs();
        match kinds.iter_mut().find(|(k, _)| *k == v.kind) {
            Some(entry) => entry.1 = entry.1.max(size),
            None => kinds.push((v.kind, size)),
        }
    }
    kinds.sort_by(|a, b| b.1.total_cmp(&a.1));
    kinds
}

fn figs_8_9(r: &Results, out: &mut Vec<Statement>) {
    let configurations = [
        "baseline".to_string(),
        format!("with 5% blade mass at element {FIG89_NSM_ELEMENT}"),
    ];
    for (output, paper, wanted) in [
        (
            FZ_4P,
            "The 4/rev vertical hub shear is quite sensitive to nonstructural mass, blade c.g. \
             offset, and lag bending stiffness",
            vec![Property::Nsm, Property::CgOffset, Property::EiLag],
        ),
        (
            MX_4P,
            "For the 4/rev inplane hub moment (rolling), the largest influence is due to the \
             nonstructural mass and blade c.g. offset",
            vec![Property::Nsm, Property::CgOffset],
        ),
    ] {
        for (which, configuration) in configurations.iter().enumerate() {
            let ranked = ranking(r, which, output);
            let top: Vec<Property> = ranked.iter().take(wanted.len()).map(|k| k.0).collect();
            let hits = wanted.iter().filter(|k| top.contains(k)).count();
            push(
                out,
                "Figs. 8 and 9",
                &format!("{paper} ({configuration})"),
                &wanted
                    .iter()
                    .map(|k| k.name())
                    .collect::<Vec<_>>()
                    .join(", "),
                ranked
                    .iter()
                    .map(|(k, v)| format!("{} {v:.2e}", k.name()))
                    .collect::<Vec<_>>()
                    .join(" > "),
                if hits == wanted.len() {
                    Verdict::Agrees
                } else if hits > 0 {
                    Verdict::Partly
                } else {
                    Verdict::Disagrees
                },
                format!(
                    "kinds ranked by their largest absolute derivative × design range over the \
                     elements (ranges from the problem file: NSM 0–5% of the blade mass per \
                     element, offsets ±20% chord, stiffnesses ±30%); agrees if the paper's \
                     {} are our top {}. The ranking depends on that scaling, which the paper \
                     does not give",
                    wanted.len(),
                    wanted.len()
                ),
            );
        }
    }
}

fn conclusions(r: &Results, out: &mut Vec<Statement>) {
    let section = "Conclusions";
    let variables = r.problem.design_variables();
    let n = r.problem.blade.elements.len();
    let outboard = [n - 2, n - 1];
    let derivative = |which: usize, output: Output, kind: Property, element: usize| {
        variables
            .iter()
            .position(|v| v.kind == kind && v.element == element)
            .map_or(f64::NAN, |j| {
                r.derivatives[which].outputs[&output].gradient[j]
            })
    };
    let (robust_lag, lag_range) = robust(r, FZ_4P, true);
    for (which, configuration) in ["baseline", "with the added mass"].iter().enumerate() {
        for (output, load, kind, wanted_sign, paper, kind_text) in [
            (
                FZ_4P,
                "vertical shear",
                Property::Nsm,
                -1.0,
                "Adding nonstructural mass (outboard) reduces the 4/rev vertical shear",
                "d F_z/d m_ns",
            ),
            (
                FZ_4P,
                "vertical shear",
                Property::CgOffset,
                1.0,
                "An aft shift of blade c.g. for outboard elements reduces the 4/rev vertical \
                 shear",
                "d F_z/d e_g (e_g positive forward)",
            ),
            (
                MX_4P,
                "rolling moment",
                Property::Nsm,
                -1.0,
                "Adding nonstructural mass at outboard elements reduces the 4/rev hub moment",
                "d M_x/d m_ns",
            ),
            (
                MX_4P,
                "rolling moment",
                Property::CgOffset,
                -1.0,
                "A forward shift of blade c.g. for outboard elements reduces the 4/rev hub \
                 moment",
                "d M_x/d e_g",
            ),
        ] {
            let d: Vec<f64> = outboard
                .iter()
                .map(|&e| derivative(which, output, kind, e))
                .collect();
            let hits = d.iter().filter(|x| x.signum() == wanted_sign).count();
            push(
                out,
                section,
                &format!("{paper} ({configuration})"),
                "",
                format!(
                    "{kind_text} at elements {} and {}: {:.2e}, {:.2e}",
                    outboard[0], outboard[1], d[0], d[1]
                ),
                match hits {
                    2 => Verdict::Agrees,
                    1 => Verdict::Partly,
                    _ => Verdict::Disagrees,
                },
                format!(
                    "exact derivatives of the {load} (Figs. 8, 9); agrees if both outboard \
                     elements have the sign the statement implies"
                ),
            );
        }
        let lag: f64 = (0..n)
            .map(|e| {
                derivative(which, FZ_4P, Property::EiLag, e) * r.problem.blade.elements[e].ei_lag
            })
            .sum::<f64>()
            / r.derivatives[which].outputs[&FZ_4P].value;
        let statement = format!(
            "Softening of lag bending stiffness reduces the 4/rev vertical shear considerably \
             ({configuration})"
        );
        let full = trend_verdict(lag > 0.0, robust_lag);
        push(
            out,
            section,
            &statement,
            "d F_z/d EI_z > 0",
            format!("full model: d ln F_z/d ln EI_z (uniform) = {lag:+.2}"),
            full,
            format!(
                "{} Fig. 7: {lag_range}.{}",
                if lag > 0.0 {
                    "as"
                } else {
                    "opposite to the paper, as in"
                },
                explained(r, configuration, true)
            ),
        );
        if let Some(t) = paper_like(r, configuration) {
            let like_lag = t.slopes[&FZ_4P].1;
            let like = trend_verdict(
                like_lag > 0.0,
                robust_lag && like_lag.signum() == lag.signum(),
            );
            push(
                out,
                section,
                &statement,
                "d F_z/d EI_z > 0",
                format!(
                    "paper-like model: d ln F_z/d ln EI_z (uniform) = {like_lag:+.2} (full \
                     model {lag:+.2})"
                ),
                like,
                paper_like_why(full, like) + ".",
            );
        }
    }
}

fn optimisation(r: &Results, out: &mut Vec<Statement>) {
    let section = "Optimisation";
    let o = &r.optimisation;
    let problem = rotoropt::problem::Problem::from_json(
        super::OPTIMIZATION,
        "problems/lim-chopra-optimization.json",
    )
    .expect("the shipped optimisation problem is valid");
    let constraints = rotoropt::optimization::constraint_names(&problem).join(", ");
    for (k, c) in rotoropt::analysis::COMPONENTS.iter().enumerate() {
        let reduction = -change(o.start[k], o.end[k]);
        push(
            out,
            section,
            &format!(
                "Lim & Chopra (JAHS 1989, Ref. 19): the six 4P hub loads reduced by 25–77% — \
                 {c} 4P"
            ),
            "25–77%",
            format!("{:.1}% ({:.3e} → {:.3e})", reduction, o.start[k], o.end[k]),
            if (25.0..=77.0).contains(&reduction) {
                Verdict::Agrees
            } else if reduction > 0.0 {
                Verdict::Partly
            } else {
                Verdict::Disagrees
            },
            format!(
                "agrees inside the published range, partly if reduced outside it; our problem \
                 is not theirs: equal weights on the six normalised loads, and our constraints \
                 ({constraints})"
            ),
        );
    }
    let converged = o.status.is_converged();
    push(
        out,
        section,
        "The optimization process was quite robust",
        "",
        format!(
            "SQP {:?} after {} iterations and {} trimmed analyses (KKT stationarity {:.1e}), \
             objective {:.4} of the start",
            o.status, o.iterations, o.analyses, o.kkt.stationarity, o.objective
        ),
        if converged {
            Verdict::Agrees
        } else {
            Verdict::Disagrees
        },
        "agrees if the SQP meets its KKT tolerances".to_string(),
    );
    let least = o
        .stability
        .modes
        .iter()
        .max_by(|a, b| a.real_part.total_cmp(&b.real_part));
    push(
        out,
        section,
        "The optimum satisfies the aeroelastic stability constraints (JAHS 1989)",
        "stable",
        match least {
            Some(m) => format!(
                "{} (least damped: {} {}, damping ratio {:.2}%)",
                if o.stability.stable {
                    "stable"
                } else {
                    "UNSTABLE"
                },
                m.kind,
                m.index,
                100.0 * m.damping_ratio
            ),
            None => "no modes".to_string(),
        },
        if o.stability.stable {
            Verdict::Agrees
        } else {
            Verdict::Disagrees
        },
        format!(
            "Floquet with {} steps a revolution in forward flight, checked after the run (the \
             optimiser's damping constraints are in hover)",
            r.floquet_steps
        ),
    );
}

fn fig4(out: &mut Vec<Statement>) {
    push(
        out,
        "Fig. 4",
        "For 30 design variables, the CPU time with the finite-difference approach is 530 min, \
         whereas it is 22 min with the analytical approach (96% CPU time reduction)",
        "96%",
        "measured on this machine by each run: see TIMING.md".to_string(),
        Verdict::Timing,
        "timings vary from run to run, so they are kept out of this report (TIMING.md, \
         fig4_timing.json, fig4_timing.svg) to keep it identical between runs; not counted \
         in the summary"
            .to_string(),
    );
}
