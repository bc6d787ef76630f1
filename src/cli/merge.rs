//! `rotoropt merge`: the shards of one study (`sweep --shard K/N`, `optimize --starts M
//! --shard K/N`) joined into what one process writes.

use std::path::PathBuf;

use rotoropt::shard::{self, StudyKind};
use rotoropt::sweep::{CaseResult, SweepStudy};

use super::{CliError, sweep::write_sweep};

/// The arguments of `rotoropt merge`.
#[derive(clap::Args)]
pub struct Args {
    /// The shards' --out directories, every slice of one study once, in any order.
    #[arg(required = true, value_name = "DIR")]
    dirs: Vec<PathBuf>,
    /// Write the merged results here (as the study run in one process writes them).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Print the merged results as JSON on stdout (as the study's --json does).
    #[arg(long)]
    json: bool,
    /// For the starts: replace an earlier study's files in --out.
    #[arg(long)]
    force: bool,
}

/// The arguments a sweep's shards record.
#[derive(serde::Deserialize)]
struct SweepArguments {
    file: String,
    sweep: SweepStudy,
}

/// Runs `rotoropt merge`.
pub fn run(args: Args) -> Result<(), CliError> {
    let shards = shard::read_shards::<serde_json::Value>(&args.dirs)?;
    let (first_dir, first) = &shards[0];
    let bad_record = |dir: &std::path::Path, e: serde_json::Error| {
        CliError::Merge(shard::MergeError::Read {
            path: dir.join(shard::SHARD_FILE).display().to_string(),
            message: format!("not a shard's record: {e}"),
        })
    };
    match first.study {
        StudyKind::Sweep => {
            let arguments: SweepArguments = serde_json::from_value(first.arguments.clone())
                .map_err(|e| bad_record(first_dir, e))?;
            let mut cases = Vec::with_capacity(first.total);
            for (dir, s) in &shards {
                for result in &s.results {
                    let case: CaseResult =
                        serde_json::from_value(result.clone()).map_err(|e| bad_record(dir, e))?;
                    cases.push(case);
                }
            }
            let sweep = arguments.sweep.sweep(cases);
            write_sweep(
                &arguments.file,
                &sweep,
                &arguments.sweep.plot,
                Some(&args.out),
                args.json,
            )
        }
        StudyKind::Starts => {
            super::optimize::merge_starts(&shards, &args.out, args.force, args.json)
        }
    }
}
