//! The computations of the study, in parallel where they are independent.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::time::Instant;

use indicatif::{MultiProgress, ProgressBar};
use rayon::prelude::*;
use serde::Serialize;

use super::{FLOQUET_STEPS, ReproduceError, bar};
use rotoropt::analysis::{Analysis, AnalysisReport};
use rotoropt::hub_load_breakdown::{HubLoadBreakdown, hub_load_breakdown};
use rotoropt::optimization::RotorProblem;
use rotoropt::output::{LoadComponent, Output};
use rotoropt::problem::{DesignVariable, InflowModel, Problem, Property};
use rotoropt::response::NewtonSettings;
use rotoropt::sensitivity::{self, GradientMethod, Sensitivities, output_values};
use rotoropt::sqp::{IterationRecord, KktResidual, Sqp, SqpStatus};
use rotoropt::stability::{self, Stability};
use rotoropt::structure::DofKind;
use rotoropt::sweep::{self, Case, CaseResult, Sweep, SweepSettings, Variation};

/// The paper's central differences: ±3% of each design variable.
pub const PAPER_STEP: f64 = 0.03;

/// The added non-structural mass of Figs. 5, 8 and 9: 5% of the blade mass.
pub const NSM_FRACTION: f64 = 0.05;

/// Chordwise positions of the added mass in Fig. 5 (fractions of chord from the leading
/// edge): the paper's forward (15%) and aft (35%) positions, and the elastic axis.
pub const NSM_CHORDS: [f64; 3] = [0.15, 0.25, 0.35];

/// Where the added mass of Figs. 8 and 9 sits (the paper does not say): the element at
/// 0.7R, where Fig. 5 finds it does most good (0-based, root first).
pub const FIG89_NSM_ELEMENT: usize = 3;

/// The c.g. positions of Fig. 6, "start:stop:count" in fractions of chord from the
/// leading edge: 5% to 40% every 2.5%, through the torsion instability near 35%.
pub const CG_CHORDS: &str = "0.05:0.40:15";

/// The stiffness factors of Fig. 7: 0.7 to 1.3 every 0.05.
pub const STIFFNESS_FACTORS: &str = "0.7:1.3:13";

/// Numbers of design variables timed for Fig. 4 (the paper's abscissa).
pub const TIMED_COUNTS: [usize; 5] = [1, 5, 10, 20, 30];

/// Natural frequencies of one design, /rev.
#[derive(Debug, Clone, Serialize)]
pub struct FrequencyRow {
    /// The design, e.g. `ei_flap × 1.2`.
    pub label: String,
    /// First flap.
    pub flap_1: f64,
    /// First lag.
    pub lag_1: f64,
    /// Second lag.
    pub lag_2: f64,
    /// First torsion.
    pub torsion_1: f64,
}

/// Figs. 2 and 3: derivatives with respect to the six variables of the midspan element,
/// analytic and by the paper's ±3% central differences.
#[derive(Debug, Clone, Serialize)]
pub struct Midspan {
    /// The element (0-based).
    pub element: usize,
    /// The variables' names.
    pub variables: Vec<String>,
    /// The central-difference step of each variable.
    pub steps: Vec<f64>,
    /// Output → analytic gradient.
    pub analytic: BTreeMap<Output, Vec<f64>>,
    /// Output → central-difference gradient.
    pub central: BTreeMap<Output, Vec<f64>>,
    /// Output → its value at the baseline.
    pub values: BTreeMap<Output, f64>,
}

/// Fig. 4: time for the derivatives against the number of design variables.
#[derive(Debug, Clone, Serialize)]
pub struct Timing {
    /// Numbers of design variables.
    pub counts: Vec<usize>,
    /// Central differences (2n + 1 trimmed analyses), one run, seconds.
    pub finite_difference_s: Vec<f64>,
    /// Direct analytic method (one analysis and n solves), median of three, seconds.
    pub analytic_s: Vec<f64>,
    /// One trimmed analysis, median of three, seconds.
    pub analysis_s: f64,
    /// Threads of the machine (the timings run on one).
    pub threads: usize,
    /// What was measured: "thread CPU time" or "wall time".
    pub clock: String,
}

/// How the uniform-stiffness trends at the baseline depend on modelling choices:
/// d ln(output) / d ln(factor) for a uniform factor on EI flap or EI lag.
#[derive(Debug, Clone, Serialize)]
pub struct Robustness {
    /// The model variant.
    pub label: String,
    /// Output → (d ln O/d ln EI_flap, d ln O/d ln EI_lag).
    pub slopes: BTreeMap<Output, (f64, f64)>,
}

/// The central differences of the trend breakdowns: uniform factors e^(±TREND_STEP) on a
/// stiffness, so that a part's change over 2 TREND_STEP is its slope in ln EI.
pub const TREND_STEP: f64 = 0.01;

/// A uniform factor on EI lag below the second-lag resonance (where lag 2 crosses
/// 4/rev, near 0.83), at which the breakdown is taken once more to see how lag 2's part
/// then lies to the rest.
pub const BELOW_RESONANCE: f64 = 0.75;

/// What drives the 4P hub loads of one design and how the parts move with a uniform
/// factor on the flap and on the lag bending stiffness ([`rotoropt::hub_load_breakdown`]).
#[derive(Debug, Clone, Serialize)]
pub struct TrendBreakdown {
    /// Which design ("baseline", "with the added mass").
    pub configuration: String,
    /// At the design.
    pub at: HubLoadBreakdown,
    /// At EI flap × e^(−TREND_STEP) and × e^(TREND_STEP).
    pub flap: [HubLoadBreakdown; 2],
    /// At EI lag × e^(−TREND_STEP) and × e^(TREND_STEP).
    pub lag: [HubLoadBreakdown; 2],
    /// At EI lag × [`BELOW_RESONANCE`].
    pub below_resonance: HubLoadBreakdown,
}

/// The optimisation.
#[derive(Debug, Clone, Serialize)]
pub struct Optimisation {
    /// How the SQP stopped.
    pub status: SqpStatus,
    /// Iterations.
    pub iterations: usize,
    /// Trimmed analyses (each iteration's gradients counted as one).
    pub analyses: usize,
    /// Objective at the optimum (1 at the start).
    pub objective: f64,
    /// KKT residual at the optimum.
    pub kkt: KktResidual,
    /// The 4P hub loads at the start, in component order.
    pub start: [f64; 6],
    /// The 4P hub loads at the optimum.
    pub end: [f64; 6],
    /// The optimum as a problem file.
    pub optimum: Problem,
    /// Floquet stability of the optimum.
    pub stability: Stability,
    /// Every iteration.
    pub history: Vec<IterationRecord>,
}

/// Everything the figures and the report are made from.
pub struct Results {
    /// The baseline problem.
    pub problem: Problem,
    /// Runge–Kutta steps a revolution of the Floquet analyses.
    pub floquet_steps: usize,
    /// The baseline analysis (Fig. 1).
    pub baseline: AnalysisReport,
    /// The baseline as a sweep case (with its stability).
    pub baseline_case: CaseResult,
    /// Frequency statements.
    pub frequencies: Vec<FrequencyRow>,
    /// Figs. 2 and 3.
    pub midspan: Midspan,
    /// Fig. 4 (run-dependent).
    pub timing: Timing,
    /// Fig. 5, one sweep per chordwise position (fraction of chord from the leading edge).
    pub nsm: Vec<(f64, Sweep)>,
    /// Fig. 6.
    pub cg: Sweep,
    /// Fig. 7, one sweep per stiffness.
    pub stiffness: Vec<(Property, Sweep)>,
    /// Figs. 8 and 9: all 30 variables at the baseline and with the added mass.
    pub derivatives: [Sensitivities; 2],
    /// Trends of Fig. 7 under modelling variants.
    pub robustness: Vec<Robustness>,
    /// The stiffness trends with the paper-like model: at the baseline, then with the
    /// added mass of Figs. 8 and 9.
    pub paper_like_trends: Vec<PaperLikeTrends>,
    /// What drives the 4P hub loads and their stiffness trends: at the baseline, then
    /// with the added mass of Figs. 8 and 9.
    pub trend_breakdowns: Vec<TrendBreakdown>,
    /// The optimisation.
    pub optimisation: Optimisation,
}

impl Results {
    /// The scales of the midspan element's design variables, in the problem's order (the
    /// derivatives of Figs. 2 and 3 are shown scaled by them).
    pub fn midspan_scales(&self) -> Vec<f64> {
        self.problem
            .design_variables()
            .into_iter()
            .filter(|v| v.element == self.midspan.element)
            .map(|v| v.scale)
            .collect()
    }
}

fn failed(what: &str, e: impl std::fmt::Display) -> ReproduceError {
    ReproduceError::Failed {
        what: what.to_string(),
        message: e.to_string(),
    }
}

/// The Newton settings of the study: as `rotoropt sensitivity`'s.
fn newton() -> NewtonSettings {
    NewtonSettings::for_derivatives()
}

/// `problem` with exactly `variables` as its design variables.
fn with_variables(problem: &Problem, variables: &[DesignVariable]) -> Problem {
    let mut p = problem.clone();
    p.optimization = None;
    p.design_variables = variables.iter().map(DesignVariable::spec).collect();
    p
}

/// The sweeps of Figs. 5–7 and the baseline, as one list of cases run together.
struct Plan {
    cases: Vec<Case>,
    /// (what, number of cases) in list order.
    parts: Vec<(Variation, usize)>,
}

impl Plan {
    fn new(problem: &Problem) -> Result<Plan, ReproduceError> {
        let file = "problems/lim-chopra-baseline.json";
        let chord = problem.rotor.chord;
        let axis = problem.blade.elastic_axis_chord;
        let offset = |at: f64| sweep::round_significant((axis - at) * chord);
        let mut parts = vec![(Variation::Scale(Property::EiFlap), vec![1.0])];
        let elements: Vec<f64> = (0..problem.blade.elements.len())
            .map(|e| e as f64)
            .collect();
        for at in NSM_CHORDS {
            let v = Variation::NsmElement {
                fraction: NSM_FRACTION,
                offset: offset(at),
            };
            parts.push((v, elements.clone()));
        }
        let cg: Vec<f64> = sweep::parse_values(CG_CHORDS)?
            .into_iter()
            .map(offset)
            .collect();
        parts.push((Variation::CgOffset, cg));
        let factors = sweep::parse_values(STIFFNESS_FACTORS)?;
        for kind in [Property::EiFlap, Property::EiLag, Property::Gj] {
            parts.push((Variation::Scale(kind), factors.clone()));
        }
        let mut cases = Vec::new();
        let mut counts = Vec::new();
        for (v, values) in parts {
            cases.extend(sweep::cases(problem, file, v, &values)?);
            counts.push((v, values.len()));
        }
        Ok(Plan {
            cases,
            parts: counts,
        })
    }

    /// Runs the cases, each distinct problem once (the sweeps pass through the baseline
    /// several times), in plan order.
    fn run(&self, settings: &SweepSettings, bar: &ProgressBar) -> Vec<CaseResult> {
        let mut unique: Vec<Case> = Vec::new();
        let mut index = Vec::with_capacity(self.cases.len());
        for c in &self.cases {
            match unique.iter().position(|u| u.problem == c.problem) {
                Some(k) => index.push(k),
                None => {
                    index.push(unique.len());
                    unique.push(c.clone());
                }
            }
        }
        bar.set_length(unique.len() as u64);
        let results = sweep::run(&unique, settings, &|c| {
            bar.inc(1);
            bar.set_message(c.label.clone());
        });
        self.cases
            .iter()
            .zip(index)
            .map(|(c, k)| CaseResult {
                label: c.label.clone(),
                value: c.value,
                abscissa: c.abscissa,
                ..results[k].clone()
            })
            .collect()
    }

    /// The results cut back into sweeps, in plan order.
    fn split(&self, results: Vec<CaseResult>, floquet_steps: usize) -> Vec<Sweep> {
        let mut rest = results.into_iter();
        self.parts
            .iter()
            .map(|&(variation, n)| Sweep {
                variation,
                axis_label: variation.axis_label(),
                floquet_steps,
                cases: rest.by_ref().take(n).collect(),
            })
            .collect()
    }
}

/// Runs the whole study.
pub fn run(
    problem: &Problem,
    optimization: &Problem,
    progress: &MultiProgress,
) -> Result<Results, ReproduceError> {
    let plan = Plan::new(problem)?;
    let settings = SweepSettings {
        newton: newton(),
        floquet_steps: FLOQUET_STEPS,
    };
    let iterations = optimization
        .optimization
        .as_ref()
        .map_or(1, |o| o.max_iterations);
    let optimisation_bar = bar(progress, iterations, "optimisation");
    let timing_bar = bar(progress, TIMED_COUNTS.len(), "Fig. 4 timing");
    let case_bar = bar(progress, plan.cases.len(), "sweeps");
    let derivative_bar = bar(progress, 4, "derivatives");
    // The optimisation is one long sequential chain: it gets a thread of its own while
    // the rest (the timing first, alone on the other, then everything else) shares the
    // pool.
    let (optimisation, rest) = rayon::join(
        || optimise(optimization, &optimisation_bar),
        || -> Result<_, ReproduceError> {
            let timing = time_derivatives(problem, &timing_bar)?;
            let (cases, derivatives) = rayon::join(
                || plan.run(&settings, &case_bar),
                || derivative_studies(problem, &derivative_bar),
            );
            case_bar.finish_with_message("done");
            Ok((timing, cases, derivatives?))
        },
    );
    let optimisation = optimisation?;
    let (
        timing,
        cases,
        (baseline, frequencies, midspan, derivatives, (robustness, paper_like_trends), breakdowns),
    ) = rest?;
    let mut sweeps = plan.split(cases, FLOQUET_STEPS).into_iter();
    let mut baseline_case = sweeps
        .next()
        .and_then(|s| s.cases.into_iter().next())
        .expect("the plan starts with the baseline");
    baseline_case.label = "baseline".to_string();
    let nsm: Vec<(f64, Sweep)> = NSM_CHORDS
        .iter()
        .map(|&at| (at, sweeps.next().expect("one sweep per chord position")))
        .collect();
    let cg = sweeps.next().expect("the c.g. sweep");
    let stiffness = [Property::EiFlap, Property::EiLag, Property::Gj]
        .into_iter()
        .map(|k| {
            let mut s = sweeps.next().expect("one sweep per stiffness");
            // Drawn together: one axis for the three.
            s.axis_label = "stiffness over its baseline value".to_string();
            (k, s)
        })
        .collect();
    Ok(Results {
        problem: problem.clone(),
        floquet_steps: FLOQUET_STEPS,
        baseline,
        baseline_case,
        frequencies,
        midspan,
        timing,
        nsm,
        cg,
        stiffness,
        derivatives,
        robustness,
        paper_like_trends,
        trend_breakdowns: breakdowns,
        optimisation,
    })
}

type Derivatives = (
    AnalysisReport,
    Vec<FrequencyRow>,
    Midspan,
    [Sensitivities; 2],
    (Vec<Robustness>, Vec<PaperLikeTrends>),
    Vec<TrendBreakdown>,
);

/// The baseline analysis, the frequencies, Figs. 2, 3, 8 and 9 and the robustness of the
/// stiffness trends, with the paper-like model's.
fn derivative_studies(problem: &Problem, bar: &ProgressBar) -> Result<Derivatives, ReproduceError> {
    // Each study ticks the bar as it finishes.
    fn tick<T>(bar: &ProgressBar, r: T) -> T {
        bar.inc(1);
        r
    }
    let ((baseline, frequencies, breakdowns), (midspan, (fig89, robustness))) = rayon::join(
        || {
            let a = Analysis::run(problem, &newton()).map_err(|e| failed("baseline", e));
            let (frequencies, breakdowns) =
                rayon::join(|| frequencies(problem), || trend_breakdowns(problem));
            tick(bar, (a.map(|a| a.report()), frequencies, breakdowns))
        },
        || {
            rayon::join(
                || tick(bar, midspan(problem)),
                || {
                    rayon::join(
                        || tick(bar, figs_8_9(problem)),
                        || {
                            let (variants, like) =
                                rayon::join(|| robustness(problem), || paper_like_trends(problem));
                            tick(bar, variants.and_then(|v| Ok((v, like?))))
                        },
                    )
                },
            )
        },
    );
    bar.finish_with_message("done");
    Ok((
        baseline?,
        frequencies?,
        midspan?,
        fig89?,
        robustness?,
        breakdowns?,
    ))
}

/// The trend breakdowns of the baseline and of the design with the added mass: six
/// trimmed analyses each (the design, EI flap and EI lag at e^(±TREND_STEP), EI lag below
/// the resonance), a few seconds in all.
fn trend_breakdowns(problem: &Problem) -> Result<Vec<TrendBreakdown>, ReproduceError> {
    let scaled = |p: &Problem, kind: Property, factor: f64| {
        let mut p = p.clone();
        for e in &mut p.blade.elements {
            *kind.value_mut(e) *= factor;
        }
        p
    };
    let designs = [
        ("baseline", problem.clone()),
        ("with the added mass", with_added_mass(problem)),
    ];
    designs
        .par_iter()
        .map(|(configuration, design)| {
            let (down, up) = ((-TREND_STEP).exp(), TREND_STEP.exp());
            let cases = [
                scaled(design, Property::EiFlap, 1.0),
                scaled(design, Property::EiFlap, down),
                scaled(design, Property::EiFlap, up),
                scaled(design, Property::EiLag, down),
                scaled(design, Property::EiLag, up),
                scaled(design, Property::EiLag, BELOW_RESONANCE),
            ];
            let b: Vec<HubLoadBreakdown> = cases
                .par_iter()
                .map(|p| {
                    Analysis::run(p, &newton())
                        .map(|a| hub_load_breakdown(&a))
                        .map_err(|e| failed(&format!("the trend breakdowns {configuration}"), e))
                })
                .collect::<Result<_, _>>()?;
            let [at, flap_down, flap_up, lag_down, lag_up, below] =
                <[HubLoadBreakdown; 6]>::try_from(b).expect("six cases");
            Ok(TrendBreakdown {
                configuration: configuration.to_string(),
                at,
                flap: [flap_down, flap_up],
                lag: [lag_down, lag_up],
                below_resonance: below,
            })
        })
        .collect()
}

/// The paper-like model of a design: the bending rotary inertia and the tension–torsion
/// stiffness left out ([`PAPER_LIKE`]).
pub fn paper_like(problem: &Problem) -> Problem {
    let mut p = problem.clone();
    p.discretisation.rotary_inertia = false;
    p.discretisation.tension_torsion = false;
    p
}

/// The uniform-stiffness factors at which the Fig. 7 rows read the 4P vertical shear: EI
/// lag × 0.95 (the slight reduction), EI flap × 0.9 and × 1.1.
pub const TREND_FACTORS: [(Property, f64); 3] = [
    (Property::EiLag, 0.95),
    (Property::EiFlap, 0.9),
    (Property::EiFlap, 1.1),
];

/// The stiffness trends of the 4P vertical shear with the paper-like model ([`paper_like`]),
/// for the rows of Fig. 7 and the conclusions that the full model marks FINDING.
#[derive(Debug, Clone, Serialize)]
pub struct PaperLikeTrends {
    /// Which design ("baseline", "with the added mass").
    pub configuration: String,
    /// Output → (d ln O/d ln EI_flap, d ln O/d ln EI_lag) for uniform factors, from the
    /// exact derivatives, as [`Robustness::slopes`].
    pub slopes: BTreeMap<Output, (f64, f64)>,
    /// F_z 4P at the design.
    pub fz_4p: f64,
    /// F_z 4P at each of [`TREND_FACTORS`] (the baseline only; empty otherwise).
    pub fz_4p_at: Vec<(Property, f64, f64)>,
}

/// The suffix of a [`FrequencyRow`]'s label computed with the paper-like model: the
/// bending rotary inertia and the tension–torsion stiffness left out
/// (`discretisation.rotary_inertia` and `tension_torsion` false), as BModes-style
/// rotating-beam codes and, by its numbers, the paper do.
pub const PAPER_LIKE: &str = ", paper-like model";

fn frequencies(problem: &Problem) -> Result<Vec<FrequencyRow>, ReproduceError> {
    let scaled = |kind: Property, factor: f64, paper_like: bool| {
        let mut p = problem.derived();
        for e in &mut p.blade.elements {
            *kind.value_mut(e) *= factor;
        }
        if paper_like { self::paper_like(&p) } else { p }
    };
    let mut designs = Vec::new();
    for paper_like in [false, true] {
        let suffix = if paper_like { PAPER_LIKE } else { "" };
        for (label, kind, factor) in [
            ("baseline", Property::EiFlap, 1.0),
            ("ei_flap × 1.2", Property::EiFlap, 1.2),
            ("ei_lag × 1.2", Property::EiLag, 1.2),
            ("gj × 1.2", Property::Gj, 1.2),
        ] {
            designs.push((format!("{label}{suffix}"), scaled(kind, factor, paper_like)));
        }
    }
    designs
        .into_iter()
        .map(|(label, p)| {
            let pitch = rotoropt::flight::reference_pitch(&p);
            let structure = rotoropt::structure::BladeStructure::from_problem(&p, pitch);
            let start = rotoropt::structure::BladeStructure::start_of(&p, pitch);
            let modes = rotoropt::modes::rotating_modes(
                &structure,
                start.as_ref(),
                1.0,
                &p.discretisation.modes,
            )
            .map_err(|e| failed(&format!("modes of {label}"), e))?;
            let summary = modes.summary();
            let f = |kind: DofKind, index: usize| {
                summary
                    .iter()
                    .find(|m| m.kind == kind && m.kind_index == index)
                    .map_or(f64::NAN, |m| m.frequency_per_rev)
            };
            Ok(FrequencyRow {
                label,
                flap_1: f(DofKind::Flap, 1),
                lag_1: f(DofKind::Lag, 1),
                lag_2: f(DofKind::Lag, 2),
                torsion_1: f(DofKind::Torsion, 1),
            })
        })
        .collect()
}

/// The outputs the paper's figures and statements read (its rotor has four blades, so
/// N_b/rev is 4P).
pub const FZ_4P: Output = Output::hub_load(LoadComponent::Fz, 4);
/// The 4P rolling hub moment.
pub const MX_4P: Output = Output::hub_load(LoadComponent::Mx, 4);
/// The 3P flap moment at the root, rotating frame.
pub const ROOT_MY_3P: Output = Output::root_load(LoadComponent::My, 3);
/// The second lag frequency.
pub const LAG_2_FREQUENCY: Output = Output::frequency(DofKind::Lag, 2);
/// The tip flap response at ψ = 0.
pub const TIP_FLAP_0DEG: Output = Output::Tip {
    kind: DofKind::Flap,
    azimuth_deg: 0.0,
};

/// The outputs of Figs. 2 and 3.
pub const MIDSPAN_OUTPUTS: [Output; 2] = [TIP_FLAP_0DEG, FZ_4P];

fn midspan(problem: &Problem) -> Result<Midspan, ReproduceError> {
    let element = problem.blade.elements.len() / 2;
    let variables: Vec<DesignVariable> = problem
        .design_variables()
        .into_iter()
        .filter(|v| v.element == element)
        .collect();
    let p = with_variables(problem, &variables);
    let analytic = sensitivity::analytic(&p, GradientMethod::Direct, &newton())
        .map_err(|e| failed("Figs. 2 and 3: analytic derivatives", e))?;
    // ±3% of the baseline value, as the paper; a variable that is zero at the baseline
    // (the non-structural mass and the offsets) moves by 3% of its design range instead.
    let steps: Vec<f64> = variables
        .iter()
        .map(|v| {
            let value = v.get(problem);
            PAPER_STEP * if value != 0.0 { value.abs() } else { v.scale }
        })
        .collect();
    let runs: Vec<(usize, f64)> = (0..variables.len())
        .flat_map(|j| [(j, steps[j]), (j, -steps[j])])
        .collect();
    let values: Vec<BTreeMap<Output, f64>> = runs
        .par_iter()
        .map(|&(j, h)| {
            let v = &variables[j];
            let mut q = problem.derived();
            // Through zero for the non-structural mass: the model is smooth there.
            let moved = v.get(&q) + h;
            v.set(&mut q, moved);
            Analysis::run(&q, &newton())
                .map(|a| output_values(&a))
                .map_err(|e| failed(&format!("Figs. 2 and 3: {} {h:+}", v.name()), e))
        })
        .collect::<Result<_, _>>()?;
    let mut out = Midspan {
        element,
        variables: variables.iter().map(|v| v.name()).collect(),
        steps: steps.clone(),
        analytic: BTreeMap::new(),
        central: BTreeMap::new(),
        values: BTreeMap::new(),
    };
    for name in MIDSPAN_OUTPUTS {
        let g = &analytic.outputs[&name];
        out.values.insert(name, g.value);
        out.analytic.insert(name, g.gradient.clone());
        out.central.insert(
            name,
            (0..variables.len())
                .map(|j| (values[2 * j][&name] - values[2 * j + 1][&name]) / (2.0 * steps[j]))
                .collect(),
        );
    }
    Ok(out)
}

/// The baseline with the added mass of Figs. 8 and 9.
pub fn with_added_mass(problem: &Problem) -> Problem {
    let mut p = problem.derived();
    p.blade.elements[FIG89_NSM_ELEMENT].nsm +=
        NSM_FRACTION * rotoropt::structure::blade_mass(problem);
    p
}

fn figs_8_9(problem: &Problem) -> Result<[Sensitivities; 2], ReproduceError> {
    let designs = [problem.clone(), with_added_mass(problem)];
    let mut s: Vec<Sensitivities> = designs
        .par_iter()
        .map(|p| {
            let mut p = p.clone();
            p.optimization = None;
            sensitivity::analytic(&p, GradientMethod::Direct, &newton())
                .map_err(|e| failed("Figs. 8 and 9: derivatives", e))
        })
        .collect::<Result<_, _>>()?;
    let with_mass = s.pop().expect("two designs");
    let baseline = s.pop().expect("two designs");
    Ok([baseline, with_mass])
}

/// The outputs whose stiffness trends are checked under modelling variants.
pub const ROBUSTNESS_OUTPUTS: [Output; 3] = [FZ_4P, MX_4P, ROOT_MY_3P];

fn robustness(problem: &Problem) -> Result<Vec<Robustness>, ReproduceError> {
    type Change = fn(&mut Problem);
    let variants: [(&str, Change); 6] = [
        (
            "the paper's discretisation (2 flap, 2 lag, 2 torsion, 2 axial modes; 6 quartic time elements)",
            |_| {},
        ),
        (
            "4 flap, 4 lag, 3 torsion, 2 axial modes; 12 time elements of order 6",
            |p| {
                let d = &mut p.discretisation;
                (d.modes.flap, d.modes.lag, d.modes.torsion) = (4, 4, 3);
                (d.time_elements, d.time_order) = (12, 6);
            },
        ),
        ("uniform inflow", |p| p.flight.inflow = InflowModel::Uniform),
        ("Pitt–Peters inflow", |p| {
            p.flight.inflow = InflowModel::PittPeters
        }),
        ("no tension–torsion term (k_A = 0)", |p| {
            p.blade.elements.iter_mut().for_each(|e| e.k_a = 0.0)
        }),
        ("EA × 10", |p| {
            p.blade.elements.iter_mut().for_each(|e| e.ea *= 10.0)
        }),
    ];
    variants
        .par_iter()
        .map(|(label, change)| {
            let mut p = problem.clone();
            change(&mut p);
            let (slopes, _) = stiffness_slopes(&p, &format!("stiffness trends with {label}"))?;
            Ok(Robustness {
                label: label.to_string(),
                slopes,
            })
        })
        .collect()
}

/// Output → (d ln O/d ln EI_flap, d ln O/d ln EI_lag), as [`Robustness::slopes`].
type Slopes = BTreeMap<Output, (f64, f64)>;

/// The uniform-stiffness trends d ln O/d ln EI_flap and d ln O/d ln EI_lag of the
/// [`ROBUSTNESS_OUTPUTS`] of a design, from the exact derivatives with respect to its EI
/// flap and EI lag variables, and the outputs' values.
fn stiffness_slopes(
    problem: &Problem,
    what: &str,
) -> Result<(Slopes, BTreeMap<Output, f64>), ReproduceError> {
    let variables: Vec<DesignVariable> = problem
        .design_variables()
        .into_iter()
        .filter(|v| matches!(v.kind, Property::EiFlap | Property::EiLag))
        .collect();
    let p = with_variables(problem, &variables);
    let s = sensitivity::analytic(&p, GradientMethod::Direct, &newton())
        .map_err(|e| failed(what, e))?;
    let slopes = ROBUSTNESS_OUTPUTS
        .iter()
        .map(|&name| {
            let g = &s.outputs[&name];
            let slope = |kind: Property| {
                variables
                    .iter()
                    .zip(&g.gradient)
                    .filter(|(v, _)| v.kind == kind)
                    .map(|(v, d)| d * v.get(&p))
                    .sum::<f64>()
                    / g.value
            };
            (name, (slope(Property::EiFlap), slope(Property::EiLag)))
        })
        .collect();
    let values = s.outputs.iter().map(|(&k, o)| (k, o.value)).collect();
    Ok((slopes, values))
}

/// [`PaperLikeTrends`] of the baseline and of the design with the added mass: two
/// sensitivity analyses (each one trimmed analysis and a solve per EI variable) and three
/// trimmed analyses at the [`TREND_FACTORS`].
fn paper_like_trends(problem: &Problem) -> Result<Vec<PaperLikeTrends>, ReproduceError> {
    let designs = [
        ("baseline", paper_like(problem)),
        ("with the added mass", paper_like(&with_added_mass(problem))),
    ];
    designs
        .par_iter()
        .map(|(configuration, p)| {
            let what = format!("the paper-like model's stiffness trends ({configuration})");
            let (slopes, at) = rayon::join(
                || stiffness_slopes(p, &what),
                || -> Result<Vec<(Property, f64, f64)>, ReproduceError> {
                    if *configuration != "baseline" {
                        return Ok(Vec::new());
                    }
                    TREND_FACTORS
                        .par_iter()
                        .map(|&(kind, factor)| {
                            let mut q = p.clone();
                            for e in &mut q.blade.elements {
                                *kind.value_mut(e) *= factor;
                            }
                            let a = Analysis::run(&q, &newton()).map_err(|e| failed(&what, e))?;
                            Ok((kind, factor, output_values(&a)[&FZ_4P]))
                        })
                        .collect()
                },
            );
            let (slopes, values) = slopes?;
            Ok(PaperLikeTrends {
                configuration: configuration.to_string(),
                fz_4p: values[&FZ_4P],
                slopes,
                fz_4p_at: at?,
            })
        })
        .collect()
}

/// The CPU time of the calling thread, seconds, where the system tells it (Linux:
/// /proc/thread-self/stat, in USER_HZ = 100 ticks a second); `None` elsewhere.
fn thread_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count from
    // after it. utime and stime are fields 14 and 15, the 12th and 13th after it.
    let rest: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks: f64 = rest.get(11)?.parse::<f64>().ok()? + rest.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Times `f`: the thread's CPU time where available, as the paper's CPU times (and
/// because the machine may be shared: wall time then counts the others' work), else
/// the wall time.
fn time(f: &mut dyn FnMut() -> Result<(), ReproduceError>) -> Result<f64, ReproduceError> {
    let (cpu, wall) = (thread_cpu_seconds(), Instant::now());
    f()?;
    Ok(match (cpu, thread_cpu_seconds()) {
        (Some(a), Some(b)) => b - a,
        _ => wall.elapsed().as_secs_f64(),
    })
}

/// The median of three timings of `f`.
fn median_time(mut f: impl FnMut() -> Result<(), ReproduceError>) -> Result<f64, ReproduceError> {
    let mut t = Vec::new();
    for _ in 0..3 {
        t.push(time(&mut f)?);
    }
    t.sort_by(f64::total_cmp);
    Ok(t[1])
}

fn time_derivatives(problem: &Problem, bar: &ProgressBar) -> Result<Timing, ReproduceError> {
    let all = problem.design_variables();
    let analysis_s = median_time(|| {
        Analysis::run(problem, &newton())
            .map(|_| ())
            .map_err(|e| failed("Fig. 4: analysis", e))
    })?;
    let mut timing = Timing {
        counts: Vec::new(),
        finite_difference_s: Vec::new(),
        analytic_s: Vec::new(),
        analysis_s,
        threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
        clock: if thread_cpu_seconds().is_some() {
            "thread CPU time"
        } else {
            "wall time"
        }
        .to_string(),
    };
    for n in TIMED_COUNTS.into_iter().filter(|&n| n <= all.len()) {
        bar.set_message(format!("{n} variables"));
        let p = with_variables(problem, &all[..n]);
        let analytic = median_time(|| {
            sensitivity::analytic(&p, GradientMethod::Direct, &newton())
                .map(|_| ())
                .map_err(|e| failed("Fig. 4: analytic derivatives", e))
        })?;
        let fd = time(&mut || {
            sensitivity::finite_difference(&p, PAPER_STEP, &newton(), &mut |_, _| {})
                .map(|_| ())
                .map_err(|e| failed("Fig. 4: central differences", e))
        })?;
        timing.counts.push(n);
        timing.analytic_s.push(analytic);
        timing.finite_difference_s.push(fd);
        bar.inc(1);
    }
    bar.finish_with_message("done");
    Ok(timing)
}

fn optimise(problem: &Problem, bar: &ProgressBar) -> Result<Optimisation, ReproduceError> {
    let what = "the optimisation (problems/lim-chopra-optimization.json)";
    let mut rotor = RotorProblem::new(problem).map_err(|e| failed(what, e))?;
    let sqp = Sqp::new(rotor.settings());
    let x0 = rotor.start_values();
    let mut state = sqp.start(&mut rotor, &x0).map_err(|e| failed(what, e))?;
    let mut history = Vec::new();
    let status = sqp
        .run(&mut rotor, &mut state, |_, record| {
            history.push(record.clone());
            bar.set_position(record.iteration as u64);
            bar.set_message(format!("objective {:.4}", record.objective));
            ControlFlow::Continue(())
        })
        .map_err(|e| failed(what, e))?;
    bar.finish_with_message("done");
    let optimum = rotor.problem_at(&state.x());
    let loads = |p: &Problem| -> Result<(Analysis, [f64; 6]), ReproduceError> {
        let a = Analysis::run(p, &newton()).map_err(|e| failed(what, e))?;
        let l = a.vibratory_hub_loads();
        Ok((a, l))
    };
    let (_, start) = loads(problem)?;
    let (end_analysis, end) = loads(&optimum)?;
    Ok(Optimisation {
        status,
        iterations: state.iteration(),
        analyses: rotor.analyses,
        objective: state.objective(),
        kkt: state.kkt(),
        start,
        end,
        stability: stability::stability(
            &end_analysis,
            FLOQUET_STEPS,
            stability::InHover::Eigenanalysis,
        ),
        optimum,
        history,
    })
}
