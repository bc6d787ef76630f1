//! `rotoropt optimize --out DIR` as a user meets it when something is already there: a
//! checkpoint of another problem, a finished run, another run holding the directory, a
//! run killed mid-write, a directory that cannot be written. Each run is of a problem
//! cut down to take a second or two.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn rotoropt() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_rotoropt"));
    command.current_dir(env!("CARGO_MANIFEST_DIR"));
    command
}

fn optimize(problem: &Path, out: &Path, flags: &[&str]) -> Output {
    rotoropt()
        .arg("optimize")
        .arg(problem)
        .arg("--out")
        .arg(out)
        .args(flags)
        .output()
        .expect("the binary runs")
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// A scratch directory for one test, emptied first.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rotoropt-outdir-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The shipped optimisation problem cut down to two design variables at the 70% span
/// element, no damping constraint, fewer modes and time elements and
/// `max_iterations` iterations, written to `dir/name` (as JSON, compact).
fn small_problem(dir: &Path, name: &str, max_iterations: usize) -> PathBuf {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("problems/lim-chopra-optimization.json"),
    )
    .unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v.as_object_mut().unwrap().remove("$schema");
    v["blade"]["elements"][3]["nsm"] = 0.01.into();
    v["design_variables"] = serde_json::json!([
        {"kind": "nsm", "elements": [3], "lower": 0.0, "upper": 0.05},
        {"kind": "ei_lag", "elements": [3], "lower": 0.01876, "upper": 0.03484}
    ]);
    let optimization = v["optimization"].as_object_mut().unwrap();
    optimization.remove("damping");
    optimization.insert("max_iterations".into(), max_iterations.into());
    v["discretisation"]["modes"] =
        serde_json::json!({"flap": 2, "lag": 2, "torsion": 1, "axial": 0});
    v["discretisation"]["time_elements"] = 4.into();
    let file = dir.join(name);
    std::fs::write(&file, serde_json::to_string(&v).unwrap()).unwrap();
    file
}

/// The run went to its end: converged (0), or stopped at its iteration limit (1) with
/// every output written.
fn assert_ran_to_the_end(output: &Output, out: &Path) {
    let message = stderr(output);
    let stopped = output.status.code() == Some(1)
        && message.contains("stopped without meeting the KKT conditions");
    assert!(output.status.success() || stopped, "{message}");
    for file in ["checkpoint.json", "optimum.json", "summary.json"] {
        assert!(out.join(file).is_file(), "{file} missing: {message}");
    }
    assert!(!out.join(".lock").exists(), "the lock outlives the run");
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The files in `dir` that are `optimize`'s temporaries (`.NAME.tmp-PID`).
fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect()
}

/// A resume with another problem is refused naming the checkpoint and both digests; a
/// resume with the same problem written out differently goes on; a checkpoint without a
/// digest (an earlier rotoropt's) is refused, since it cannot be checked.
#[test]
fn resuming_with_another_problem_is_refused_naming_the_checkpoint() {
    let dir = scratch("digest");
    let out = dir.join("out");
    let problem = small_problem(&dir, "small.json", 1);
    let first = optimize(&problem, &out, &[]);
    assert_ran_to_the_end(&first, &out);
    let checkpoint = out.join("checkpoint.json");
    let digest = read_json(&checkpoint)["problem_digest"]
        .as_str()
        .expect("the checkpoint records the problem's digest")
        .to_string();
    assert_eq!(
        read_json(&out.join("summary.json"))["problem_digest"],
        digest
    );

    // Same size, another problem: a wider bound on the lag stiffness.
    let mut other = read_json(&problem);
    other["design_variables"][1]["upper"] = 0.035.into();
    let other_file = dir.join("other.json");
    std::fs::write(&other_file, serde_json::to_string(&other).unwrap()).unwrap();
    let before = std::fs::read(&checkpoint).unwrap();
    let refused = optimize(&other_file, &out, &["--resume"]);
    assert_eq!(refused.status.code(), Some(2), "{}", stderr(&refused));
    let message = stderr(&refused);
    assert!(
        message.contains(&format!(
            "{}: this checkpoint is of another problem",
            checkpoint.display()
        )),
        "{message}"
    );
    assert!(
        message.contains(&digest) && message.contains("--force"),
        "{message}"
    );
    assert!(
        !message.contains("other.json:"),
        "blames the problem file: {message}"
    );
    assert_eq!(std::fs::read(&checkpoint).unwrap(), before);
    assert!(!out.join(".lock").exists());

    // The same problem, pretty-printed and with a description: the same digest.
    let mut same = read_json(&problem);
    same["description"] = "the same problem, laid out otherwise".into();
    let same_file = dir.join("same.json");
    std::fs::write(&same_file, serde_json::to_string_pretty(&same).unwrap()).unwrap();
    let resumed = optimize(&same_file, &out, &["--resume"]);
    assert_ran_to_the_end(&resumed, &out);

    // A checkpoint written before digests were recorded.
    let mut old = read_json(&checkpoint);
    old.as_object_mut().unwrap().remove("problem_digest");
    std::fs::write(&checkpoint, serde_json::to_string(&old).unwrap()).unwrap();
    let refused = optimize(&problem, &out, &["--resume"]);
    assert_eq!(refused.status.code(), Some(2), "{}", stderr(&refused));
    let message = stderr(&refused);
    assert!(
        message.contains(&format!("{}: ", checkpoint.display()))
            && message.contains("records no problem digest"),
        "{message}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A second run into a finished run's directory is refused, and the finished run is
/// left as it was; with --force it starts afresh, removing the earlier run's files (a
/// plot of a design variable this run does not have included) and nothing else.
#[test]
fn a_finished_run_is_not_overwritten_without_force() {
    let dir = scratch("force");
    let out = dir.join("out");
    let problem = small_problem(&dir, "small.json", 1);
    assert_ran_to_the_end(&optimize(&problem, &out, &[]), &out);
    let optimum = std::fs::read(out.join("optimum.json")).unwrap();

    let again = optimize(&problem, &out, &[]);
    assert_eq!(again.status.code(), Some(2), "{}", stderr(&again));
    let message = stderr(&again);
    assert!(
        message.contains(&format!("{}: holds an earlier run", out.display()))
            && message.contains("use --resume to continue it or --force to start afresh"),
        "{message}"
    );
    assert_eq!(std::fs::read(out.join("optimum.json")).unwrap(), optimum);
    assert!(!out.join(".lock").exists());

    let both = optimize(&problem, &out, &["--resume", "--force"]);
    assert_eq!(both.status.code(), Some(2), "{}", stderr(&both));

    // An earlier run over the torsional stiffness, and a file of the user's.
    std::fs::write(out.join("design_gj.svg"), "<svg/>").unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let forced = optimize(&problem, &out, &["--force"]);
    assert_ran_to_the_end(&forced, &out);
    assert!(
        !out.join("design_gj.svg").exists(),
        "the earlier run's plot stays"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    assert!(out.join("design_ei_lag.svg").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Writes `out/.lock` as a run of process `pid` on this machine (its name as
/// `optimize` reads it) would have, and returns its text.
fn write_lock(out: &Path, pid: u32) -> String {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .unwrap_or_default();
    let text = serde_json::json!({"pid": pid, "host": host, "started": "2024-05-01T12:00:00Z"})
        .to_string();
    std::fs::create_dir_all(out).unwrap();
    std::fs::write(out.join(".lock"), &text).unwrap();
    text
}

/// A lock held by a live process refuses the run, names the process and is left alone;
/// so is a second run while a first runs.
#[test]
fn a_live_lock_refuses_a_second_run() {
    let dir = scratch("live-lock");
    let out = dir.join("out");
    let problem = small_problem(&dir, "small.json", 1);
    let lock = out.join(".lock");
    let held = write_lock(&out, std::process::id());
    let refused = optimize(&problem, &out, &[]);
    assert_eq!(refused.status.code(), Some(2), "{}", stderr(&refused));
    let message = stderr(&refused);
    assert!(
        message.contains(&format!(
            "another rotoropt optimize (pid {} on ",
            std::process::id()
        )) && message.contains("started at 2024-05-01T12:00:00Z")
            && message.contains(&format!("holds {}", lock.display())),
        "{message}"
    );
    assert_eq!(std::fs::read_to_string(&lock).unwrap(), held);
    assert!(!out.join("checkpoint.json").exists());
    std::fs::remove_file(&lock).unwrap();

    // Two runs at once: the second is refused while the first holds the directory.
    let long = small_problem(&dir, "long.json", 6);
    let mut first = rotoropt()
        .arg("optimize")
        .arg(&long)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let clock = Instant::now();
    while !lock.exists() {
        assert!(clock.elapsed() < Duration::from_secs(30), "no lock taken");
        std::thread::sleep(Duration::from_millis(5));
    }
    let second = optimize(&problem, &out, &["--force"]);
    let still_running = first.try_wait().unwrap().is_none();
    let finished = first.wait().unwrap();
    assert!(
        still_running,
        "the first run ended before the second started"
    );
    assert_eq!(second.status.code(), Some(2), "{}", stderr(&second));
    assert!(
        stderr(&second).contains(&format!(
            "another rotoropt optimize (pid {} on ",
            first.id()
        )),
        "{}",
        stderr(&second)
    );
    assert!(matches!(finished.code(), Some(0 | 1)));
    assert_eq!(
        read_json(&out.join("optimum.json"))["optimization"]["max_iterations"],
        6,
        "optimum.json is not of the run that held the directory"
    );
    assert!(!lock.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A lock whose process no longer runs (a pid above Linux's largest) is taken over with
/// a warning, and released at the end.
#[test]
fn a_stale_lock_is_taken_over() {
    let dir = scratch("stale-lock");
    let out = dir.join("out");
    let problem = small_problem(&dir, "small.json", 1);
    write_lock(&out, 999_999_999);
    let run = optimize(&problem, &out, &[]);
    assert_ran_to_the_end(&run, &out);
    let message = stderr(&run);
    assert!(
        message.contains("warning:")
            && message.contains("pid 999999999")
            && message.contains("no longer runs"),
        "{message}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Waits for `child`, reading `out/checkpoint.json` all the while: every read must be
/// whole JSON. Stops early (killing the child) once `enough` holds of a checkpoint.
/// Returns how many checkpoints were read.
fn watch(
    child: &mut std::process::Child,
    out: &Path,
    enough: &dyn Fn(&serde_json::Value) -> bool,
) -> usize {
    let mut reads = 0;
    let clock = Instant::now();
    loop {
        let exited = child.try_wait().unwrap().is_some();
        if let Ok(text) = std::fs::read_to_string(out.join("checkpoint.json")) {
            let checkpoint: serde_json::Value = serde_json::from_str(&text)
                .unwrap_or_else(|e| panic!("a checkpoint read mid-run is not whole: {e}"));
            reads += 1;
            if enough(&checkpoint) {
                child.kill().unwrap();
                child.wait().unwrap();
                return reads;
            }
        }
        if exited {
            return reads;
        }
        assert!(clock.elapsed() < Duration::from_secs(120), "the run hangs");
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// A run killed after its first checkpoint, with a half-written temporary of the
/// checkpoint beside it, resumes to the end: the temporary is removed, the killed run's
/// lock taken over, the checkpoint whole whenever it is read, and no temporary left.
#[test]
fn a_killed_run_resumes_and_its_checkpoint_is_always_whole() {
    let dir = scratch("killed");
    let out = dir.join("out");
    let problem = small_problem(&dir, "small.json", 5);
    let spawn = |flags: &[&str]| {
        rotoropt()
            .arg("optimize")
            .arg(&problem)
            .arg("--out")
            .arg(&out)
            .args(flags)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let mut killed = spawn(&[]);
    watch(&mut killed, &out, &|c| {
        !c["history"].as_array().unwrap().is_empty()
    });
    assert!(
        !out.join("optimum.json").exists(),
        "the run ended before it was killed"
    );
    let at_kill = read_json(&out.join("checkpoint.json"));
    assert!(out.join(".lock").exists(), "a killed run leaves its lock");
    let text = serde_json::to_string(&at_kill).unwrap();
    let truncated = out.join(".checkpoint.json.tmp-4000000");
    std::fs::write(&truncated, &text[..text.len() / 2]).unwrap();

    let mut resumed = spawn(&["--resume"]);
    let reads = watch(&mut resumed, &out, &|_| false);
    assert!(reads > 0);
    let output = resumed.wait_with_output().unwrap();
    assert_ran_to_the_end(&output, &out);
    assert!(
        stderr(&output).contains("no longer runs"),
        "{}",
        stderr(&output)
    );
    assert_eq!(temporaries(&out), Vec::<String>::new());
    let end = read_json(&out.join("checkpoint.json"));
    let history = end["history"].as_array().unwrap();
    assert!(history.len() > at_kill["history"].as_array().unwrap().len());
    // The resumed history continues the killed run's, not a fresh start.
    assert_eq!(history[0], at_kill["history"][0]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// An --out that cannot be a directory (its parent is a file), and one where a file
/// the run writes is a directory: exit 2 naming the path, before any iteration (no
/// checkpoint), even for root.
#[test]
fn an_out_that_cannot_be_written_fails_before_the_run() {
    let dir = scratch("unwritable");
    let problem = small_problem(&dir, "small.json", 1);
    let file = dir.join("a-file");
    std::fs::write(&file, "").unwrap();
    let out = file.join("out");
    let refused = optimize(&problem, &out, &[]);
    assert_eq!(refused.status.code(), Some(2), "{}", stderr(&refused));
    assert!(
        stderr(&refused).contains(&format!(
            "{}: cannot create the output directory",
            out.display()
        )),
        "{}",
        stderr(&refused)
    );
    assert!(refused.stdout.is_empty());

    let out = dir.join("out");
    std::fs::create_dir_all(out.join("optimum.json")).unwrap();
    let refused = optimize(&problem, &out, &[]);
    assert_eq!(refused.status.code(), Some(2), "{}", stderr(&refused));
    assert!(
        stderr(&refused).contains(&format!(
            "{}: is a directory",
            out.join("optimum.json").display()
        )),
        "{}",
        stderr(&refused)
    );
    assert!(refused.stdout.is_empty());
    assert!(!out.join("checkpoint.json").exists());
    assert!(!out.join(".lock").exists());
    assert_eq!(temporaries(&out), Vec::<String>::new());
    let _ = std::fs::remove_dir_all(&dir);
}
