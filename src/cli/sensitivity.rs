//! `rotoropt sensitivity`: exact design derivatives of every output, as a table or JSON,
//! checked against central differences with `--check`, drawn as the paper's bar charts
//! with `--plots`.

use std::path::PathBuf;

use rotoropt::analysis::Analysis;
use rotoropt::limits;
use rotoropt::problem::Problem;
use rotoropt::response::NewtonSettings;
use rotoropt::sensitivity::{GradientCheck, GradientMethod, Verdict};
use rotoropt::stability::InHover;

use super::{
    CliError, check_floquet_steps, check_steps, create_dir, emit, forward_flight_problem,
    report_error, warn, within_limits,
};

/// How `rotoropt sensitivity` computes derivatives.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum MethodArg {
    /// Direct or adjoint, whichever needs fewer solves.
    Auto,
    /// One solve per design variable.
    Direct,
    /// One transposed solve per output.
    Adjoint,
    /// Central finite differences (the check and the timing baseline).
    Fd,
}

impl MethodArg {
    /// The method asked for, for `variables` design variables, central differences
    /// with relative step `step`.
    fn method(self, variables: usize, step: f64) -> GradientMethod {
        match self {
            MethodArg::Direct => GradientMethod::Direct,
            MethodArg::Adjoint => GradientMethod::Adjoint,
            MethodArg::Auto => rotoropt::reports::auto_method(variables),
            MethodArg::Fd => GradientMethod::FiniteDifference {
                relative_step: step,
            },
        }
    }
}

/// The arguments of `rotoropt sensitivity`.
#[derive(clap::Args)]
pub struct Args {
    /// The problem file (with a design_variables section).
    file: PathBuf,
    /// auto picks direct or adjoint by the counts; fd is central differences.
    #[arg(long, value_enum, default_value_t = MethodArg::Auto)]
    method: MethodArg,
    /// Relative step of the finite differences (times each variable's scale).
    #[arg(long, default_value_t = 1e-4, allow_negative_numbers = true)]
    step: f64,
    /// Print JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Run the analytic method and central differences side by side, print the worst
    /// disagreement per output, exit 1 if any exceeds --check-tolerance.
    #[arg(long)]
    check: bool,
    /// Tolerance of --check, relative to each output's largest scaled gradient
    /// component.
    #[arg(long, default_value_t = 1e-5, allow_negative_numbers = true)]
    check_tolerance: f64,
    /// Draw the paper's Figs. 2, 3, 8 and 9 as SVG bar charts here (derivatives by
    /// design variable and element, analytic beside central differences).
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
    /// Also the damping of every mode (outputs real_part_lag_1, damping_ratio_lag_1,
    /// …; Floquet or hover eigenanalysis, exact derivatives through the transition
    /// matrix). Costs about 2.5 stability analyses per design variable.
    #[arg(long)]
    stability: bool,
    /// Runge–Kutta steps a revolution for --stability.
    #[arg(long, default_value_t = rotoropt::stability::FLOQUET_STEPS)]
    steps: usize,
    /// Azimuth of the tip-response outputs, degrees (repeat for several; outputs
    /// tip_flap_<DEG>deg, ...).
    #[arg(
        long = "azimuth",
        value_name = "DEG",
        default_values_t = [0.0],
        allow_negative_numbers = true
    )]
    azimuths: Vec<f64>,
    /// Threads for the exact derivatives: above 1, the analysis's and the derivatives'
    /// passes over the time points run in parallel, the numbers the same to the last bit.
    #[arg(long, default_value_t = 1)]
    threads: usize,
}

/// Runs `rotoropt sensitivity`.
pub fn run(args: Args) -> Result<(), CliError> {
    let (file, method, step, azimuths, json) = (
        args.file.as_path(),
        args.method,
        args.step,
        args.azimuths.as_slice(),
        args.json,
    );
    let (check, check_tolerance, plots) = (args.check, args.check_tolerance, args.plots.as_deref());
    let stability_steps = args.stability.then_some(args.steps);
    use rotoropt::sensitivity;
    use rotoropt::stability::sensitivity as damping;
    let problem = forward_flight_problem(file)?;
    let name = file.display().to_string();
    if !(step > 0.0 && step < 0.5) {
        return Err(CliError::Usage(format!(
            "--step {step}: the relative step must lie in (0, 0.5)"
        )));
    }
    if let Some(bad) = azimuths.iter().find(|a| !a.is_finite()) {
        return Err(CliError::Usage(format!(
            "--azimuth {bad}: the azimuth must be a finite number of degrees"
        )));
    }
    rotoropt::reports::require_design_variables(&problem, &name)?;
    let pool = super::thread_pool(args.threads)?;
    if let Some(steps) = stability_steps {
        check_steps(steps)?;
    }
    let finite_differences = method == MethodArg::Fd || check || plots.is_some();
    within_limits(
        &limits::sensitivity(&problem, finite_differences, stability_steps),
        file,
        "the sensitivities",
    )?;
    if let Some(steps) = stability_steps {
        check_floquet_steps(&problem, &name, "--steps", steps)?;
    }
    let outputs = |analysis: &Analysis| {
        let mut values = sensitivity::output_values_at(analysis, azimuths);
        if let Some(steps) = stability_steps {
            values.extend(damping::output_values(&rotoropt::stability::stability(
                analysis,
                steps,
                InHover::Eigenanalysis,
            )));
        }
        values
    };
    let wrap = |source| CliError::Sensitivity {
        file: name.clone(),
        source,
    };
    let settings = NewtonSettings::for_derivatives();
    let variables = problem.design_variables();
    let fd = |problem: &Problem, step: f64| {
        let bar = indicatif::ProgressBar::new(variables.len() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "central differences {bar:30} {pos}/{len} variables {elapsed}",
            )
            .expect("the template is valid"),
        );
        let result = sensitivity::finite_difference_of(
            problem,
            step,
            &settings,
            &outputs,
            &mut |done, _| bar.set_position(done as u64),
        );
        bar.finish_and_clear();
        result
    };
    let started = std::time::Instant::now();
    let report = match method.method(variables.len(), step) {
        GradientMethod::FiniteDifference { relative_step } => {
            fd(&problem, relative_step).map_err(wrap)?
        }
        exact => {
            let options = rotoropt::reports::SensitivityOptions {
                method: exact,
                stability_steps,
                azimuths_deg: azimuths.to_vec(),
                time_points_in_parallel: args.threads > 1,
            };
            pool.install(|| rotoropt::reports::sensitivities(&problem, &options))
                .map_err(|e| report_error(&name, stability_steps, e))?
        }
    };
    let elapsed = started.elapsed();
    warn(&name, &report.warnings);
    if json && !check {
        emit(&serde_json::to_string_pretty(&report).expect("reports serialise"));
    } else if !check {
        let mut out = format!(
            "{name}: derivatives of {} outputs with respect to {} design variables ({:.2} s)\n",
            report.outputs.len(),
            report.design_variables.len(),
            elapsed.as_secs_f64()
        );
        for (output, g) in &report.outputs {
            out += &format!("\n{output} = {:.6e}\n", g.value);
            for (v, d) in report.design_variables.iter().zip(&g.gradient) {
                out += &format!("  d/d{v:<16} {d:>14.6e}\n");
            }
        }
        emit(&out);
    }
    let reference = if check || plots.is_some() {
        Some(fd(&problem, step).map_err(wrap)?)
    } else {
        None
    };
    if let (Some(dir), Some(reference)) = (plots, &reference) {
        create_dir(dir)?;
        rotoropt::figures::draw_sensitivities(dir, &problem, &report, reference)?;
        if !json {
            emit(&format!("plots written to {}", dir.display()));
        }
    }
    if let (true, Some(reference)) = (check, &reference) {
        let scales: Vec<f64> = variables.iter().map(|v| v.scale).collect();
        let checked = sensitivity::check(&report, reference, &scales, step, check_tolerance);
        emit(&check_table(&checked));
        let failed: Vec<String> = checked
            .with(Verdict::Fails)
            .map(|o| o.output.to_string())
            .collect();
        if !failed.is_empty() {
            return Err(CliError::CheckFailed(format!(
                "{name}: {} outputs disagree with central differences by more than {check_tolerance}: {}",
                failed.len(),
                failed.join(", ")
            )));
        }
    }
    Ok(())
}

/// The check of `--check`, an output a line, and which outputs only bounded.
fn check_table(checked: &GradientCheck) -> String {
    let mut out = format!(
        "worst disagreement with central differences (step {}), relative to each \
         output's largest scaled gradient component:\n",
        checked.step
    );
    for o in &checked.outputs {
        let verdict = match o.verdict {
            Verdict::Agrees => "ok",
            Verdict::WithinRoundOff => "ok, within the differences' round-off",
            Verdict::Fails => "FAILS",
        };
        out += &format!("  {:<24} {:>10.2e}  {verdict}\n", o.output, o.relative);
    }
    let unresolved: Vec<String> = checked
        .with(Verdict::WithinRoundOff)
        .map(|o| format!("{} ({:.1e} against {:.1e})", o.output, o.worst, o.noise))
        .collect();
    if !unresolved.is_empty() {
        out += &format!(
            "within round-off: the largest difference of a scaled component is within \
             the tolerance plus what central differences can resolve, |value| × {:e} / \
             (2 × step) (a gradient that small, such as an axial frequency's against a \
             stiffness, exactly zero, is only bounded by differences): {}\n",
            rotoropt::sensitivity::OUTPUT_ROUND_OFF,
            unresolved.join(", ")
        );
    }
    out
}
