//! `rotoropt analyze`: one trimmed analysis, its hub loads and what drives them, and
//! optionally its stability, as a summary or JSON, with plots.

use std::path::PathBuf;

use rotoropt::analysis::Analysis;
use rotoropt::limits;
use rotoropt::response::{NewtonSettings, format_history};

use super::{
    CliError, check_steps, create_dir, emit, forward_flight_loaded, report_error, warn,
    within_limits,
};

/// The arguments of `rotoropt analyze`. The report is non-dimensional; for an SI problem
/// file the N_b/rev hub loads are also given in N and N m (`hub_loads_4p_si` in --json).
#[derive(clap::Args)]
pub struct Args {
    /// The problem file.
    file: PathBuf,
    /// Print JSON on stdout instead of a summary.
    #[arg(long)]
    json: bool,
    /// Print the Newton residual history on stderr.
    #[arg(long)]
    verbose: bool,
    /// Write SVG plots (tip response against azimuth, root-load harmonics, the phasors
    /// of each N_b/rev hub load by integral and by mode) here.
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
    /// Most Newton iterations before the run counts as not converged.
    #[arg(long, default_value_t = NewtonSettings::default().max_iterations)]
    max_iterations: usize,
    /// Convergence tolerance on the largest response and trim residual.
    #[arg(long, default_value_t = NewtonSettings::default().tolerance, allow_negative_numbers = true)]
    tolerance: f64,
    /// Also the aeroelastic stability after the trim (Floquet or hover eigenanalysis;
    /// "stability" in --json). With 720 steps it costs about 20 trimmed analyses.
    #[arg(long)]
    stability: bool,
    /// Runge–Kutta steps a revolution for --stability.
    #[arg(long, default_value_t = rotoropt::stability::FLOQUET_STEPS)]
    steps: usize,
    /// Threads for this one analysis: above 1, its passes over the time points (the
    /// Jacobians, residuals, accelerations and force summations) run in parallel. The
    /// numbers are the same to the last bit as with one thread.
    #[arg(long, default_value_t = 1)]
    threads: usize,
}

/// Runs `rotoropt analyze`.
pub fn run(args: Args) -> Result<(), CliError> {
    let (file, json, verbose, plots) = (
        args.file.as_path(),
        args.json,
        args.verbose,
        args.plots.as_deref(),
    );
    let settings = &NewtonSettings {
        max_iterations: args.max_iterations,
        tolerance: args.tolerance,
        time_points_in_parallel: args.threads > 1,
        ..NewtonSettings::default()
    };
    let pool = super::thread_pool(args.threads)?;
    let stability_steps = args.stability.then_some(args.steps);
    let loaded = forward_flight_loaded(file)?;
    let problem = &loaded.problem;
    let name = file.display().to_string();
    rotoropt::reports::check_newton(settings).map_err(|e| CliError::Usage(e.to_string()))?;
    if let Some(steps) = stability_steps {
        check_steps(steps)?;
    }
    let estimate = match stability_steps {
        Some(steps) => limits::stability(problem, steps, "--steps", limits::is_hover(problem)),
        None => limits::analysis(problem),
    };
    within_limits(&estimate, file, "the analysis")?;
    let started = std::time::Instant::now();
    let (analysis, elapsed, report) = pool.install(|| {
        let analysis = Analysis::run(problem, settings).map_err(|source| CliError::Response {
            file: name.clone(),
            source,
        })?;
        let elapsed = started.elapsed();
        let report = rotoropt::reports::analysis_report(&analysis, &loaded, stability_steps)
            .map_err(|e| report_error(&name, stability_steps, e))?;
        Ok::<_, CliError>((analysis, elapsed, report))
    })?;
    warn(&name, &report.warnings);
    let breakdown = report
        .hub_load_breakdown
        .as_ref()
        .expect("analyze reports the breakdown");
    if verbose {
        eprintln!(
            "{}: converged in {} iterations ({:.0} ms){}",
            name,
            report.iterations,
            elapsed.as_secs_f64() * 1e3,
            format_history(&report.residual_history)
        );
    }
    if json {
        emit(&serde_json::to_string_pretty(&report).expect("reports serialise"));
    } else {
        let t = &report.trim;
        let si = report.hub_loads_4p_si.map(|l| l.to_array());
        let mut out = format!(
            "{name}: trimmed in {} Newton iterations ({:.0} ms)\n\
             trim: θ_0.75 {:.3}°, θ_1c {:.3}°, θ_1s {:.3}°, α_s {:.3}°, φ_s {:.3}°, λ₀ {:.5}\n\
             C_T/σ {:.5}\n\
             hub loads, fixed frame (forces /m0Ω²R², moments /m0Ω²R³{}):\n\
             {:>10} {:>12} {:>12}{}\n",
            report.iterations,
            elapsed.as_secs_f64() * 1e3,
            t.theta_75_deg,
            t.theta_1c_deg,
            t.theta_1s_deg,
            t.alpha_s_deg,
            t.phi_s_deg,
            t.inflow,
            report.thrust_coefficient_over_solidity,
            if si.is_some() {
                "; in SI, N and N m"
            } else {
                ""
            },
            "",
            "mean",
            format!("{}P", problem.rotor.blades),
            si.map_or(String::new(), |_| format!(
                " {:>14}",
                format!("{}P SI", problem.rotor.blades)
            ))
        );
        let mean = report.hub_loads_mean.to_array();
        let vib = report.hub_loads_4p.to_array();
        for (k, name) in rotoropt::analysis::COMPONENTS.iter().enumerate() {
            out += &format!("{:>10} {:>12.4e} {:>12.4e}", name, mean[k], vib[k]);
            if let Some(si) = si {
                out += &format!(" {:>14.4e}", si[k]);
            }
            out += "\n";
        }
        out += &breakdown.table();
        if let Some(stability) = &report.stability {
            out += &super::stability::table(&name, stability);
        }
        emit(&out);
    }
    if let Some(dir) = plots {
        create_dir(dir)?;
        rotoropt::figures::draw_analysis(dir, &analysis)?;
        breakdown.draw(dir)?;
        if !json {
            emit(&format!("plots written to {}", dir.display()));
        }
    }
    Ok(())
}
