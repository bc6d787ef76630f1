//! `rotoropt convergence`: the 4P hub loads against the time and modal discretisation.

use std::path::{Path, PathBuf};

use rotoropt::analysis::Analysis;
use rotoropt::limits;
use rotoropt::response::NewtonSettings;

use super::{CliError, emit, forward_flight_problem, within_limits};

/// The arguments of `rotoropt convergence`.
#[derive(clap::Args)]
pub struct Args {
    /// The problem file.
    file: PathBuf,
}

/// Runs `rotoropt convergence`.
pub fn run(args: Args) -> Result<(), CliError> {
    run_convergence(&args.file)
}

fn run_convergence(file: &Path) -> Result<(), CliError> {
    use rotoropt::problem::ModeCounts;
    let base = forward_flight_problem(file)?;
    let name = file.display().to_string();
    let d = &base.discretisation;
    let modes = |flap, lag, torsion, axial| ModeCounts {
        flap,
        lag,
        torsion,
        axial,
    };
    let mut cases: Vec<(String, usize, usize, ModeCounts)> = Vec::new();
    for elements in [3, 4, 6, 8, 12] {
        cases.push((
            "time elements".into(),
            elements,
            d.time_order,
            d.modes.clone(),
        ));
    }
    for order in [2, 3, 5, 6] {
        cases.push((
            "Lagrange order".into(),
            d.time_elements,
            order,
            d.modes.clone(),
        ));
    }
    for m in [
        modes(1, 1, 1, 0),
        modes(2, 2, 1, 0),
        modes(2, 2, 2, 0),
        modes(2, 2, 2, 1),
        modes(3, 3, 2, 2),
        modes(4, 4, 3, 2),
    ] {
        cases.push(("modes".into(), d.time_elements, d.time_order, m));
    }
    cases.push(("reference".into(), 12, 6, modes(4, 4, 3, 2)));
    let case_problem = |elements: usize, order: usize, m: &ModeCounts| {
        let mut p = base.clone();
        p.discretisation.time_elements = elements;
        p.discretisation.time_order = order;
        p.discretisation.modes = m.clone();
        p
    };
    let estimate = cases
        .iter()
        .map(|(_, elements, order, m)| limits::analysis(&case_problem(*elements, *order, m)))
        .fold(limits::analysis(&base), limits::Estimate::then);
    within_limits(&estimate, file, "the convergence study")?;
    let progress = indicatif::ProgressBar::new(cases.len() as u64 + 1);
    progress.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {msg}")
            .expect("the template is valid"),
    );
    let run =
        |elements: usize, order: usize, m: &ModeCounts| -> Result<Option<[f64; 6]>, CliError> {
            let p = case_problem(elements, order, m);
            p.validate(&name)?;
            // A discretisation too coarse to converge is a finding of the study, not an
            // error of the command.
            Ok(Analysis::run(&p, &NewtonSettings::default())
                .ok()
                .map(|a| a.report().hub_loads_4p.to_array()))
        };
    progress.set_message("baseline");
    let baseline =
        run(d.time_elements, d.time_order, &d.modes)?.ok_or_else(|| CliError::Response {
            file: name.clone(),
            source: rotoropt::response::ResponseError::NotConverged {
                history: Vec::new(),
            },
        })?;
    progress.inc(1);
    let mut rows = Vec::new();
    for (what, elements, order, m) in &cases {
        progress.set_message(format!("{what}: {elements} × {order}"));
        let started = std::time::Instant::now();
        let loads = run(*elements, *order, m)?;
        rows.push((
            what.clone(),
            *elements,
            *order,
            m.clone(),
            loads,
            started.elapsed(),
        ));
        progress.inc(1);
    }
    progress.finish_and_clear();
    let Some(reference) = rows.last().expect("the reference case is in the list").4 else {
        return Err(CliError::Response {
            file: name,
            source: rotoropt::response::ResponseError::NotConverged {
                history: Vec::new(),
            },
        });
    };
    let mut out = format!(
        "Convergence of the {}P hub loads (fixed frame, ×10⁴), {name}\n\n\
         | varied | time elements × order | modes (flap, lag, torsion, axial) | fx | fy | fz | mx | my | mz | largest change from reference | analysis time |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
        base.rotor.blades
    );
    let change = |v: &[f64; 6]| {
        (0..6)
            .map(|i| (v[i] / reference[i] - 1.0).abs())
            .fold(0.0, f64::max)
    };
    let row =
        |what: &str, e: usize, o: usize, m: &ModeCounts, v: Option<&[f64; 6]>, time: String| {
            let (loads, worst) = match v {
                Some(v) => (
                    v.iter()
                        .map(|x| format!("{:.4}", 1e4 * x))
                        .collect::<Vec<_>>()
                        .join(" | "),
                    format!("{:.2}%", 100.0 * change(v)),
                ),
                None => (["—"; 6].join(" | "), "did not converge".to_string()),
            };
            format!(
                "| {what} | {e} × {o} | {}, {}, {}, {} | {loads} | {worst} | {time} |\n",
                m.flap, m.lag, m.torsion, m.axial
            )
        };
    out += &row(
        "baseline (paper)",
        d.time_elements,
        d.time_order,
        &d.modes,
        Some(&baseline),
        String::new(),
    );
    for (what, e, o, m, v, t) in &rows {
        out += &row(
            what,
            *e,
            *o,
            m,
            v.as_ref(),
            format!("{:.2} s", t.as_secs_f64()),
        );
    }
    emit(&out);
    Ok(())
}
