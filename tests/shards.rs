//! Studies cut into shards run as separate processes (as a job array's tasks would) and
//! merged: the merge writes what one process writes, byte for byte, and refuses shards
//! that do not make one whole study.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;

fn rotoropt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rotoropt"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn succeeded(out: &Output, what: &str) {
    assert!(
        out.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rotoropt-shards-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn same_files(one: &Path, merged: &Path, files: &[&str]) {
    for file in files {
        let a = std::fs::read(one.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        let b = std::fs::read(merged.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(a == b, "{file} differs between one process and the merge");
    }
}

/// The baseline cut down (one mode of each bending and torsion kind, four time
/// elements) so that a sweep case takes a fraction of a second.
fn small_baseline(dir: &Path) -> PathBuf {
    let mut p = common::baseline();
    p.schema = None;
    p.discretisation.modes.flap = 1;
    p.discretisation.modes.lag = 1;
    p.discretisation.modes.torsion = 1;
    p.discretisation.modes.axial = 0;
    p.discretisation.time_elements = 4;
    let file = dir.join("small.json");
    std::fs::write(&file, p.to_json()).unwrap();
    file
}

fn expect_refusal(out: &Output, words: &[&str]) {
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    for w in words {
        assert!(stderr.contains(w), "`{w}` not in: {stderr}");
    }
}

/// Five cases in three shards (sizes 1, 2, 2), each its own process, merged in a
/// shuffled order: sweep.json, sweep.csv and the plots are those of one process. Then
/// the merge's refusals, each exit 2 naming what is wrong: a missing slice, a slice
/// given twice, a shard of another sweep, and a directory that holds no shard.
#[test]
fn three_sweep_shards_merge_to_the_one_process_sweep() {
    let dir = scratch("sweep");
    let file = small_baseline(&dir);
    let sweep = |out: &Path, shard: Option<&str>, over: &str| {
        let mut args = vec![
            "sweep",
            path(&file),
            "--vary",
            "cg_offset",
            "--over",
            over,
            "--floquet-steps",
            "32",
            "--out",
            path(out),
        ];
        if let Some(s) = shard {
            args.extend(["--shard", s]);
        }
        rotoropt(&args)
    };
    let over = "-0.004:0.004:5";
    let one = dir.join("one");
    succeeded(&sweep(&one, None, over), "one process");
    let shards: Vec<PathBuf> = (1..=3).map(|k| dir.join(format!("shard-{k}"))).collect();
    for (k, shard) in shards.iter().enumerate() {
        let name = format!("{}/3", k + 1);
        succeeded(&sweep(shard, Some(&name), over), &name);
        assert!(shard.join("shard.json").is_file());
    }
    let merged = dir.join("merged");
    let out = rotoropt(&[
        "merge",
        path(&shards[2]),
        path(&shards[0]),
        path(&shards[1]),
        "--out",
        path(&merged),
    ]);
    succeeded(&out, "merge");
    same_files(
        &one,
        &merged,
        &["sweep.json", "sweep.csv", "fz_4p.svg", "root_my_3p.svg"],
    );

    let refused = dir.join("refused");
    let missing = rotoropt(&[
        "merge",
        path(&shards[0]),
        path(&shards[2]),
        "--out",
        path(&refused),
    ]);
    expect_refusal(&missing, &["shard 2/3", "missing"]);
    let twice = rotoropt(&[
        "merge",
        path(&shards[0]),
        path(&shards[1]),
        path(&shards[1]),
        path(&shards[2]),
        "--out",
        path(&refused),
    ]);
    expect_refusal(&twice, &["shard 2/3", "twice", path(&shards[1])]);
    let other = dir.join("other");
    succeeded(
        &sweep(&other, Some("2/3"), "-0.004:0.004:4"),
        "another sweep",
    );
    let different = rotoropt(&[
        "merge",
        path(&shards[0]),
        path(&other),
        path(&shards[2]),
        "--out",
        path(&refused),
    ]);
    expect_refusal(&different, &["different studies", path(&other)]);
    let none = rotoropt(&["merge", path(&one), "--out", path(&refused)]);
    expect_refusal(&none, &["shard.json", "--shard"]);
    // A shard's directory is its own: another study's shard there is not replaced.
    let clash = sweep(&shards[0], Some("1/3"), "-0.004:0.004:4");
    expect_refusal(&clash, &["another study", "its own --out"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Three starts of a small optimisation in three shards (one start each), each its own
/// process, merged: the comparison (JSON, CSV) and the starts' table are those of the
/// study run in one process, and each start's directory is there.
#[test]
fn three_start_shards_merge_to_the_one_process_comparison() {
    let dir = scratch("starts");
    let mut p = common::small_optimisation(3);
    p.schema = None;
    let file = dir.join("small.json");
    std::fs::write(&file, p.to_json()).unwrap();
    let starts = |out: &Path, shard: Option<&str>| {
        let mut args = vec!["optimize", path(&file), "--starts", "3", "--out", path(out)];
        if let Some(s) = shard {
            args.extend(["--shard", s]);
        }
        rotoropt(&args)
    };
    let one = dir.join("one");
    // Exit 1 only if no start converged; three iterations may converge none.
    let whole = starts(&one, None);
    assert!(
        whole.status.code() == Some(0) || whole.status.code() == Some(1),
        "{}",
        String::from_utf8_lossy(&whole.stderr)
    );
    let shards: Vec<PathBuf> = (1..=3).map(|k| dir.join(format!("shard-{k}"))).collect();
    for (k, shard) in shards.iter().enumerate() {
        let name = format!("{}/3", k + 1);
        succeeded(&starts(shard, Some(&name)), &name);
        assert!(
            shard
                .join(format!("start-{k}"))
                .join("summary.json")
                .is_file()
        );
    }
    let merged = dir.join("merged");
    let mut args = vec!["merge"];
    args.extend(shards.iter().rev().map(|s| path(s)));
    args.extend(["--out", path(&merged)]);
    let out = rotoropt(&args);
    assert_eq!(out.status.code(), whole.status.code(), "{out:?}");
    same_files(
        &one,
        &merged,
        &[
            "comparison.json",
            "comparison.csv",
            "comparison.md",
            "starts.json",
            "starts.csv",
        ],
    );
    for k in 0..3 {
        same_files(
            &one.join(format!("start-{k}")),
            &merged.join(format!("start-{k}")),
            &["optimum.json", "history.csv"],
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
