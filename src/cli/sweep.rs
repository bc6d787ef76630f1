//! `rotoropt sweep`: one design property varied over a list of values, each case trimmed
//! with its loads, frequencies and stability, as a table or JSON, with plots.

use std::path::{Path, PathBuf};
use std::sync::LazyLock;

use rotoropt::limits;
use rotoropt::problem::Property;
use rotoropt::response::NewtonSettings;
use rotoropt::shard::{SHARD_FILE, Shard, ShardFile, StudyKind};
use rotoropt::sweep::{Sweep, SweepSettings, SweepStudy, Variation};

use super::{
    CliError, check_floquet_steps, create_dir, emit, forward_flight_problem, warn, within_limits,
    write_file,
};

/// What `rotoropt sweep` varies: the scaled stiffnesses are those of
/// [`Variation::SCALED`], so the list of `--vary` follows the library's.
#[derive(Clone, Copy, PartialEq, Eq)]
enum VaryArg {
    /// Non-structural mass added at each element in turn.
    NsmElement,
    /// Uniform c.g. offset.
    CgOffset,
    /// Uniform scaling of a stiffness.
    Scale(Property),
    /// The weight coefficient over solidity.
    WeightCoefficient,
    /// The advance ratio.
    AdvanceRatio,
}

/// Every value of `--vary`, in the order its help lists them.
static VARY_VALUES: LazyLock<Vec<VaryArg>> = LazyLock::new(|| {
    let scaled = Variation::SCALED.iter().map(|&(p, _)| VaryArg::Scale(p));
    [VaryArg::NsmElement, VaryArg::CgOffset]
        .into_iter()
        .chain(scaled)
        .chain([VaryArg::WeightCoefficient, VaryArg::AdvanceRatio])
        .collect()
});

impl clap::ValueEnum for VaryArg {
    fn value_variants<'a>() -> &'a [Self] {
        &VARY_VALUES
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        use clap::builder::PossibleValue;
        Some(match *self {
            VaryArg::NsmElement => PossibleValue::new("nsm_element").help(
                "Non-structural mass added at each element in turn (values: element numbers, \
                 0 = root)",
            ),
            VaryArg::CgOffset => PossibleValue::new("cg_offset").help(
                "Uniform c.g. offset e_g/R, positive forward of the elastic axis (values: offsets)",
            ),
            VaryArg::Scale(property) => {
                let symbol = Variation::SCALED
                    .iter()
                    .find(|s| s.0 == property)
                    .map_or(property.name(), |s| s.1);
                PossibleValue::new(property.name()).help(format!(
                    "Uniform scaling of {symbol} (values: factors on the baseline)"
                ))
            }
            VaryArg::WeightCoefficient => PossibleValue::new("weight_coefficient").help(
                "The weight coefficient over solidity C_W/σ (values: C_W/σ), and with it the \
                 trimmed collective",
            ),
            VaryArg::AdvanceRatio => PossibleValue::new("advance_ratio")
                .help("The advance ratio μ (values: μ), the vehicle retrimmed at each"),
        })
    }
}

/// The arguments of `rotoropt sweep`.
#[derive(clap::Args)]
pub struct Args {
    /// The problem file.
    file: PathBuf,
    /// What to vary.
    #[arg(long, value_enum)]
    vary: VaryArg,
    /// The values: start:stop:count (evenly spaced, ends included) or a comma list.
    /// Element numbers (0 = root) for nsm_element, e_g/R for cg_offset, factors on
    /// the baseline for ei_flap, ei_lag and gj, C_W/σ for weight_coefficient, μ for
    /// advance_ratio.
    #[arg(long, value_name = "SPEC", allow_hyphen_values = true)]
    over: String,
    /// nsm_element: the added mass as a fraction of the blade mass [default: 0.05].
    #[arg(long, value_name = "FRACTION", allow_negative_numbers = true)]
    nsm_fraction: Option<f64>,
    /// nsm_element: its chordwise offset y_ns/R from the elastic axis, positive
    /// forward (0.0055 is 15% chord for c/R = 0.055 with the axis at 25%)
    /// [default: 0].
    #[arg(long, value_name = "OFFSET", allow_hyphen_values = true)]
    nsm_offset: Option<f64>,
    /// Outputs to plot and tabulate, as `rotoropt sensitivity` names them.
    #[arg(long, value_delimiter = ',', default_value = "fz_4p,root_my_3p")]
    plot: Vec<String>,
    /// Write sweep.json, sweep.csv and one SVG per plotted output here.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Print the results as JSON on stdout instead of a table.
    #[arg(long)]
    json: bool,
    /// Runge–Kutta steps a revolution for the Floquet transition matrix.
    #[arg(long, default_value_t = rotoropt::stability::FLOQUET_STEPS)]
    floquet_steps: usize,
    /// Most Newton iterations before a case counts as not trimmed.
    #[arg(long, default_value_t = NewtonSettings::default().max_iterations)]
    max_iterations: usize,
    /// Run only the K-th of N contiguous slices of the cases (1 <= K <= N: a job array's
    /// task), into --out as shard.json; `rotoropt merge` joins the N shards' directories
    /// into what one process writes.
    #[arg(long, value_name = "K/N", requires = "out")]
    shard: Option<Shard>,
}

/// Runs `rotoropt sweep`.
pub fn run(args: Args) -> Result<(), CliError> {
    let (file, vary, over, plot, out, json) = (
        args.file.as_path(),
        args.vary,
        args.over.as_str(),
        args.plot.as_slice(),
        args.out.as_deref(),
        args.json,
    );
    let (nsm_fraction, nsm_offset) = (args.nsm_fraction, args.nsm_offset);
    let settings = SweepSettings {
        newton: NewtonSettings {
            max_iterations: args.max_iterations,
            ..NewtonSettings::default()
        },
        floquet_steps: args.floquet_steps,
    };
    use rotoropt::sweep;
    let problem = forward_flight_problem(file)?;
    let name = file.display().to_string();
    let variation = match vary {
        VaryArg::NsmElement => Variation::NsmElement {
            fraction: nsm_fraction.unwrap_or(0.05),
            offset: nsm_offset.unwrap_or(0.0),
        },
        _ if nsm_fraction.is_some() || nsm_offset.is_some() => {
            return Err(CliError::Usage(
                "--nsm-fraction and --nsm-offset go with --vary nsm_element only".to_string(),
            ));
        }
        VaryArg::CgOffset => Variation::CgOffset,
        VaryArg::Scale(property) => Variation::Scale(property),
        VaryArg::WeightCoefficient => Variation::Weight,
        VaryArg::AdvanceRatio => Variation::AdvanceRatio,
    };
    if settings.floquet_steps < 16 {
        return Err(CliError::Usage(format!(
            "--floquet-steps {}: use at least 16 steps a revolution",
            settings.floquet_steps
        )));
    }
    if settings.newton.max_iterations == 0 {
        return Err(CliError::Usage(
            "--max-iterations 0: Newton needs at least one iteration".to_string(),
        ));
    }
    let values = sweep::parse_values(over)?;
    let case = limits::stability(&problem, settings.floquet_steps, "--floquet-steps", false);
    let count = values.len() as f64;
    within_limits(
        &case.repeated(count, limits::Driver::new("--over", over, count / 15.0)),
        file,
        "the sweep",
    )?;
    check_floquet_steps(&problem, &name, "--floquet-steps", settings.floquet_steps)?;
    let cases = sweep::cases(&problem, &name, variation, &values)?;
    let study = SweepStudy {
        variation,
        values,
        floquet_steps: settings.floquet_steps,
        max_iterations: settings.newton.max_iterations,
        plot: plot.to_vec(),
    };
    let range = args.shard.map_or(0..cases.len(), |s| s.cases(cases.len()));
    let bar = indicatif::ProgressBar::new(range.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("sweep {bar:30} {pos}/{len} cases {elapsed}")
            .expect("the template is valid"),
    );
    let results = sweep::run(&cases[range.clone()], &settings, &|_| bar.inc(1));
    bar.finish_and_clear();
    for case in &results {
        warn(&format!("{name} ({})", case.label), &case.warnings);
    }
    if let (Some(shard), Some(dir)) = (args.shard, out) {
        let record = ShardFile::new(
            StudyKind::Sweep,
            study.digest(&problem),
            shard,
            cases.len(),
            serde_json::json!({ "file": name, "sweep": study }),
            results,
        );
        write_shard(dir, &record)?;
        let text = serde_json::to_string_pretty(&record).expect("shards serialise");
        if json {
            emit(&text);
        } else {
            emit(&format!(
                "{name}: sweep of {}, shard {shard}: {} of the {} cases (numbers {} to {}) written to {}; join every shard with rotoropt merge",
                variation.name(),
                range.len(),
                cases.len(),
                range.start,
                range.end.saturating_sub(1),
                dir.join(SHARD_FILE).display()
            ));
        }
        return Ok(());
    }
    write_sweep(&name, &study.sweep(results), &study.plot, out, json)
}

/// Writes a shard's record into `dir`, refusing to replace another study's or another
/// slice's record there (a rerun of the same shard replaces its own).
pub(super) fn write_shard<T: serde::Serialize>(
    dir: &Path,
    record: &ShardFile<T>,
) -> Result<(), CliError> {
    create_dir(dir)?;
    let path = dir.join(SHARD_FILE);
    if path.is_file() {
        let earlier: Option<ShardFile<serde_json::Value>> = std::fs::read_to_string(&path)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok());
        let same = earlier
            .as_ref()
            .is_some_and(|e| e.digest == record.digest && e.shard == record.shard);
        if !same {
            return Err(CliError::Usage(format!(
                "{}: holds {}; give each shard its own --out directory",
                path.display(),
                earlier.map_or("another file".to_string(), |e| format!(
                    "shard {} of another study ({})",
                    e.shard, e.digest
                ))
            )));
        }
    }
    write_file(
        &path,
        &serde_json::to_string_pretty(record).expect("shards serialise"),
    )
}

/// Writes a sweep's results as one process does: sweep.json, sweep.csv and one SVG per
/// plotted output into `out` if given, and the table (or the JSON) on stdout.
pub(super) fn write_sweep(
    name: &str,
    result: &Sweep,
    plot: &[String],
    out: Option<&Path>,
    json: bool,
) -> Result<(), CliError> {
    use rotoropt::sweep;
    let variation = result.variation;
    let series = [(variation.name(), result)];
    if let Some(dir) = out {
        create_dir(dir)?;
        write_file(
            &dir.join("sweep.json"),
            &serde_json::to_string_pretty(result).expect("sweeps serialise"),
        )?;
        write_file(&dir.join("sweep.csv"), &sweep::to_csv(&series))?;
    }
    // The output names are known once a case has run; the data is written by then.
    let plot = plot
        .iter()
        .map(|output| {
            sweep::check_output(&series, output)
                .map_err(|m| CliError::Usage(format!("--plot: {m}")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    if json {
        emit(&serde_json::to_string_pretty(result).expect("sweeps serialise"));
    } else {
        emit(&format!(
            "{name}: sweep of {}\n{}",
            variation.name(),
            sweep::table(result, &plot)
        ));
    }
    if let Some(dir) = out {
        for output in &plot {
            sweep::plot(
                &dir.join(format!("{output}.svg")),
                &format!("{output} against {}", variation.name()),
                &output.name(),
                output,
                &series,
                None,
            )?;
        }
        if !json {
            emit(&format!("written to {}", dir.display()));
        }
    }
    Ok(())
}
