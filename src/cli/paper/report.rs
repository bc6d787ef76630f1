//! REPORT.md (identical from run to run) and TIMING.md (the measured times).

use std::path::Path;

use super::compute::{ROBUSTNESS_OUTPUTS, Results};
use super::figures::Writer;
use super::statements::{SECTIONS, Statement, Verdict};
use super::{FLOQUET_STEPS, RUN_DEPENDENT, ReproduceError};

/// What each section of the report shows, and its figures and data files.
fn section_header(
    section: &str,
) -> (
    &'static str,
    &'static [&'static str],
    &'static [&'static str],
) {
    match section {
        "Frequencies" => (
            "Rotating natural frequencies (Results and Discussion)",
            &[],
            &["frequencies.csv"],
        ),
        "Fig. 1" => (
            "Fig. 1: harmonics of the blade root loads in the rotating frame",
            &["fig1_root_load_harmonics.svg"],
            &["fig1_root_load_harmonics.csv", "baseline.json"],
        ),
        "Figs. 2 and 3" => (
            "Figs. 2 and 3: derivatives at midspan, analytic against ±3% central differences",
            &[
                "fig2_tip_flap_derivatives.svg",
                "fig3_vertical_shear_derivatives.svg",
            ],
            &[
                "fig2_tip_flap_derivatives.csv",
                "fig3_vertical_shear_derivatives.csv",
            ],
        ),
        "Fig. 5" => (
            "Fig. 5: 5% of the blade mass added at each element, forward, on and aft of the \
             elastic axis",
            &["fig5a_vertical_shear.svg", "fig5b_hub_moment.svg"],
            &["fig5_nsm.csv", "fig5_nsm.json"],
        ),
        "Fig. 6" => (
            "Fig. 6: uniform c.g. offset, through the torsion instability",
            &["fig6a_vertical_shear.svg", "fig6b_hub_moment.svg"],
            &["fig6_cg_offset.csv", "fig6_cg_offset.json"],
        ),
        "Fig. 7" => (
            "Fig. 7: uniform changes of EI flap, EI lag and GJ",
            &[
                "fig7a_second_lag.svg",
                "fig7b_vertical_shear.svg",
                "fig7c_hub_moment.svg",
            ],
            &[
                "fig7_stiffness.csv",
                "fig7_stiffness.json",
                "stiffness_trends.csv",
                "trend_breakdowns.json",
            ],
        ),
        "Figs. 8 and 9" => (
            "Figs. 8 and 9: derivatives of the 4P vertical shear and rolling moment, every \
             design variable",
            &["fig8_vertical_shear.svg", "fig9_rolling_moment.svg"],
            &["fig8_9_derivatives.csv"],
        ),
        "Conclusions" => (
            "Conclusions 2 and 3 of the paper, from the derivatives of Figs. 8 and 9",
            &[],
            &["fig8_9_derivatives.csv"],
        ),
        "Optimisation" => (
            "The optimisation (Lim & Chopra, JAHS 1989, Ref. 19 of the paper)",
            &["optimisation_loads.svg"],
            &[
                "optimisation_loads.csv",
                "optimisation_history.csv",
                "optimum.json",
                "optimum_stability.json",
            ],
        ),
        _ => (
            "Fig. 4: time for the derivatives",
            &["fig4_timing.svg"],
            &["TIMING.md", "fig4_timing.json"],
        ),
    }
}

/// A table cell: no line breaks or bars.
fn cell(text: &str) -> String {
    text.replace('|', "/").replace('\n', " ")
}

fn statements_table(statements: &[&Statement]) -> String {
    let mut t = String::from(
        "| the paper says | paper | rotoropt | verdict | rule, and the likely reason for a \
         difference |\n|---|---|---|---|---|\n",
    );
    for s in statements {
        let verdict = match s.verdict {
            Verdict::Finding => "**FINDING**".to_string(),
            v => v.text().to_string(),
        };
        t += &format!(
            "| {} | {} | {} | {verdict} | {} |\n",
            cell(&s.paper),
            cell(&s.paper_value),
            cell(&s.ours),
            cell(&s.why)
        );
    }
    t
}

fn robustness_table(r: &Results) -> String {
    let mut t = String::from("| model variant |");
    for o in ROBUSTNESS_OUTPUTS {
        t += &format!(" {o}: EI flap | {o}: EI lag |");
    }
    t += "\n|---|";
    for _ in ROBUSTNESS_OUTPUTS {
        t += "---|---|";
    }
    t += "\n";
    let like = r
        .paper_like_trends
        .iter()
        .find(|t| t.configuration == "baseline")
        .map(|t| {
            (
                "the paper-like model (no bending rotary inertia, no tension–torsion stiffness; \
                 its own rows above, paper_like_trends.json)",
                &t.slopes,
            )
        });
    let rows = r
        .robustness
        .iter()
        .map(|v| (v.label.as_str(), &v.slopes))
        .chain(like);
    for (label, slopes) in rows {
        t += &format!("| {} |", cell(label));
        for o in ROBUSTNESS_OUTPUTS {
            let (flap, lag) = slopes[&o];
            t += &format!(" {flap:+.3} | {lag:+.3} |");
        }
        t += "\n";
    }
    t
}

fn report(r: &Results, statements: &[Statement], files: &[String]) -> String {
    let counted: Vec<&Statement> = statements
        .iter()
        .filter(|s| s.verdict != Verdict::Timing)
        .collect();
    let count = |v: Verdict| counted.iter().filter(|s| s.verdict == v).count();
    let mut md = format!(
        "# Lim & Chopra (1990) reproduced by rotoropt\n\n\
         Generated by `rotoropt reproduce` (rotoropt {}): do not edit, rerun. The paper's \
         numbers and words are quoted (shortened) from J. W. Lim and I. Chopra, \"Response and \
         Hub Loads Sensitivity Analysis of a Helicopter Rotor\", AIAA Journal, 1990; every \
         other number comes from this run, and the files beside this one hold all of them.\n\n\
         The rotor is `problems/lim-chopra-baseline.json` (built into the program): the \
         paper's four-bladed soft-inplane hingeless rotor at μ = 0.3 with its discretisation \
         (5 beam elements, 2 flap, 2 lag, 2 torsion and 2 axial modes, 6 quartic time \
         elements); the choices the paper leaves open (root, EA, chord, reference pitch) are \
         in its description and in results/VALIDATION.md. Trim and response converge to 1e-12; stability \
         by Floquet theory with {FLOQUET_STEPS} Runge–Kutta steps a revolution. Loads are \
         non-dimensional: forces in m0Ω²R², moments in m0Ω²R³. \"Hub moment in the rotating \
         frame\" is one blade's 3P flap moment at the root, M_yR 3P (`root_my_3p`). Elements \
         are numbered from 0 at the root (the paper counts from the tip: its \"second \
         element\" at 70% span is our element 3; the midspan element is 2 in both). A case \
         that is unstable is never drawn as a valid result: its loads are open rings off \
         the curves.\n\n\
         Files that change from run to run: {} (measured times). Every other file, this \
         one included, is identical between runs of the same code.\n\n\
         ## Summary\n\n\
         | verdict | statements |\n|---|---|\n\
         | agrees (within the tolerance stated in its row) | {} |\n\
         | partly (in direction or in part) | {} |\n\
         | disagrees (by what modelling differences can explain) | {} |\n\
         | **FINDING** (a difference in sign or kind that every modelling variant we tried \
         keeps: to chase) | {} |\n\n",
        env!("CARGO_PKG_VERSION"),
        RUN_DEPENDENT.join(", "),
        count(Verdict::Agrees),
        count(Verdict::Partly),
        count(Verdict::Disagrees),
        count(Verdict::Finding),
    );
    let findings: Vec<&&Statement> = counted
        .iter()
        .filter(|s| s.verdict == Verdict::Finding)
        .collect();
    if !findings.is_empty() {
        md += "Findings:\n\n";
        for s in findings {
            md += &format!(
                "- {}: the paper says \"{}\"; ours: {}.\n",
                s.section,
                cell(&s.paper),
                cell(&s.ours)
            );
        }
        md += "\n";
    }
    let disagreements: Vec<&&Statement> = counted
        .iter()
        .filter(|s| s.verdict == Verdict::Disagrees)
        .collect();
    if !disagreements.is_empty() {
        md += "Disagreements:\n\n";
        for s in disagreements {
            md += &format!(
                "- {}: \"{}\"; ours: {}.\n",
                s.section,
                cell(&s.paper),
                cell(&s.ours)
            );
        }
        md += "\n";
    }
    for section in SECTIONS {
        let rows: Vec<&Statement> = statements.iter().filter(|s| s.section == section).collect();
        if rows.is_empty() {
            continue;
        }
        let (title, figures, data) = section_header(section);
        md += &format!("## {title}\n\n");
        for f in figures {
            md += &format!("![{f}]({f})\n\n");
        }
        md += &format!(
            "Data: {}.\n\n",
            data.iter()
                .map(|d| format!("[{d}]({d})"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        md += &statements_table(&rows);
        md += "\n";
        if section == "Fig. 7" {
            md += "How the trends at the baseline depend on the model: d ln(output)/d ln(factor) \
                   for a uniform factor on EI flap or EI lag, exact derivatives, under each \
                   variant (`stiffness_trends.csv`; the paper's statements need F_z 4P to rise \
                   with both, M_yR 3P to fall with EI flap).\n\n";
            md += &robustness_table(r);
            md += "\n";
        }
    }
    md += "## Files\n\n";
    for f in files {
        md += &format!("- [{f}]({f})\n");
    }
    md
}

fn timing(r: &Results) -> String {
    let t = &r.timing;
    let mut md = format!(
        "# Fig. 4 on this machine\n\n\
         Measured by `rotoropt reproduce`; **this file, fig4_timing.json and fig4_timing.svg \
         change from run to run** (REPORT.md does not). {}, on one thread of {} on this \
         machine while the optimisation ran on another; derivatives of every output; the \
         analytic times are medians of three, central differences one run of 2n + 1 trimmed \
         analyses. One trimmed analysis: {:.3} s.\n\n\
         | design variables | central differences | direct analytic | ratio | reduction |\n\
         |---|---|---|---|---|\n",
        t.clock, t.threads, t.analysis_s
    );
    for (k, n) in t.counts.iter().enumerate() {
        let (fd, a) = (t.finite_difference_s[k], t.analytic_s[k]);
        md += &format!(
            "| {n} | {fd:.2} s | {a:.2} s | {:.1} | {:.0}% |\n",
            fd / a,
            100.0 * (1.0 - a / fd)
        );
    }
    md += "\n| the paper says | paper | rotoropt | verdict |\n|---|---|---|---|\n";
    if let (Some(fd), Some(a)) = (t.finite_difference_s.last(), t.analytic_s.last()) {
        let reduction = 100.0 * (1.0 - a / fd);
        md += &format!(
            "| For 30 design variables, finite differences 530 min, analytic 22 min: a 96% \
             CPU time reduction | 96% (ratio 24) | {reduction:.0}% (ratio {:.1}) | {} |\n",
            fd / a,
            if (reduction - 96.0).abs() <= 5.0 {
                "agrees (within 5 points)"
            } else {
                "disagrees (by more than 5 points)"
            }
        );
        let (fd1, a1) = (t.finite_difference_s[0], t.analytic_s[0]);
        md += &format!(
            "| The time increases linearly with the number of design variables with finite \
             differences, only slightly with the direct analytical approach | | from {} to {} \
             variables: central differences ×{:.1}, analytic ×{:.1} | {} |\n",
            t.counts[0],
            t.counts.last().expect("counts"),
            fd / fd1,
            a / a1,
            if fd / fd1 >= 10.0 && a / a1 <= 5.0 {
                "agrees (central differences at least ×10, analytic at most ×5)"
            } else {
                "disagrees"
            }
        );
    }
    md += "\nThe paper estimated its finite-difference times from the number of function \
           evaluations on a UNISYS 1100/90; ours are measured.\n";
    md
}

/// Writes REPORT.md and TIMING.md; returns their names.
pub fn write(
    dir: &Path,
    r: &Results,
    statements: &[Statement],
    mut files: Vec<String>,
) -> Result<Vec<String>, ReproduceError> {
    let mut w = Writer::new(dir);
    w.text("TIMING.md", &timing(r))?;
    files.push("TIMING.md".to_string());
    files.push("REPORT.md".to_string());
    files.push("statements.json".to_string());
    w.json("statements.json", &statements)?;
    w.text("REPORT.md", &report(r, statements, &files))?;
    Ok(w.files)
}
