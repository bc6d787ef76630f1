//! Fuzz test of the problem-file reader and of the commands behind it (issue 13).
//!
//! A seeded generator mutates the shipped problem files (every `problems/*.json` but the
//! schemas, the SI twin of the baseline included) and runs the built binary on each case as a child process, so that an abort or
//! a stack overflow cannot take the test harness down. Mutations are made on the parsed
//! JSON (a value replaced by an extreme or scaled, a key deleted, an unknown key added,
//! two values swapped, an array made huge or empty, a number made a huge integer, the
//! issue's named extremes) and on the text (truncated, a UTF-8 BOM, garbage bytes, invalid UTF-8, empty,
//! only whitespace), sometimes several in one case.
//!
//! Each case must pass every check below; all failures are collected, a table of counts
//! is printed, and the failing cases' files are kept (in the directory the failure message
//! names) so that each can be rerun by hand:
//!
//! - the child was not killed by a signal (an abort, SIGSEGV, a stack overflow);
//! - it exited 0, 1 or 2 (101 is a Rust panic) and "panicked" is not in its stderr;
//! - it finished within the per-case bound (it is killed at the bound; the test never
//!   hangs);
//! - exit 0 printed no `NaN` or `inf` on stdout (a success with a non-number in it is the
//!   worst failure there is);
//! - exit 1 and exit 2: the first line of stderr starts with `error: ` and contains the
//!   path of the case file as it was given on the command line;
//! - exit 2 also names where in the file the fault is, right after the file path, in one
//!   of two forms:
//!   - `FILE:LINE:COLUMN: ` (a JSON syntax or type error), with LINE within the file;
//!   - `FILE: PATH` followed by ` = ` or `: `, where PATH is a JSON path of the problem
//!     (`discretisation.time_elements`, `blade.elements[3].mass`, `blade.elements[*].length`)
//!     whose first segment is a top-level section of the problem file, and which, when the
//!     case file is valid JSON, exists in it — unless the message says the field is
//!     `absent` or the path has a `[*]` wildcard.
//!
//!   So an unreadable file (invalid UTF-8) must still give a position, and a refusal for
//!   too much work must name the field that makes the work (a JSON path), not just the
//!   file.
//!
//! Replay: the seed is printed; `ROTOROPT_FUZZ_SEED` sets it, `ROTOROPT_FUZZ_CASES` the
//! number of cases, `ROTOROPT_FUZZ_ONLY` runs just one case number of that seed, and
//! `ROTOROPT_FUZZ_CASE_SECONDS` the per-case bound; `ROTOROPT_FUZZ_VERBOSE` prints a line
//! a case. Every case's file name holds its number.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use serde_json::Value;

/// Global work limits given to every run, so that valid-but-expensive cases are refused
/// (exit 2 naming the field) instead of running into the per-case bound: 3 s of estimated
/// work, well inside the per-case bound, and 1 GB, well inside `ADDRESS_SPACE_KB`.
const WORK_LIMITS: &[&str] = &["--max-minutes", "0.05", "--max-memory-gb", "1"];

/// The seed when `ROTOROPT_FUZZ_SEED` is not set.
const DEFAULT_SEED: u64 = 0x0013_F022_5EED;

/// Cases when `ROTOROPT_FUZZ_CASES` is not set: about two minutes on two cores in release
/// (measured; see results/VALIDATION.md, "What is refused").
const DEFAULT_CASES: usize = 2400;

/// Wall time a case may take before it is killed and counts as a failure, when
/// `ROTOROPT_FUZZ_CASE_SECONDS` is not set: at least this, and at least
/// [`CALIBRATION_MULTIPLE`] times the calibration run. A full analysis takes 0.3 to 1 s on
/// an idle machine; the rest is room for a loaded one.
const DEFAULT_CASE_SECONDS: f64 = 10.0;

/// The bound as a multiple of the calibration run (`stability` of the baseline at 180
/// Floquet steps, the most expensive kind of case the work limits let through, timed
/// just before the cases on the same machine). A fixed bound failed cases that were only
/// slow: with other builds sharing the two cores, a `stability` case took 10 s where it
/// takes 1 s idle. Measured against the same machine's speed at that moment, the bound
/// still catches a hang (which never ends) without mistaking load for one.
const CALIBRATION_MULTIPLE: f64 = 10.0;

/// Past this much wall time no new case is started (the rest are reported as not run): a
/// safety net for a machine far slower than the one the case count was chosen on.
const TOTAL_CAP: Duration = Duration::from_secs(360);

/// Cases run at once (the machine has two cores).
const WORKERS: usize = 2;

/// The address space a child may take, in KiB (`ulimit -v`): a case that wants more
/// memory aborts instead of driving a shared machine into swap. Four GiB is far above
/// what any shipped problem needs (60 MB).
const ADDRESS_SPACE_KB: u64 = 4 * 1024 * 1024;

/// Top-level sections of a problem file: the first segment of every field path an error
/// may name.
const SECTIONS: &[&str] = &[
    "$schema",
    "units",
    "description",
    "rotor",
    "blade",
    "airfoil",
    "flight",
    "discretisation",
    "design_variables",
    "optimization",
];

/// The values a field may be replaced with, as JSON text (some are not JSON at all, which
/// is the point): the extremes of issue 13, NaN-like text, signed zeros, huge integers,
/// strings where numbers go, null and nested garbage.
const EXTREMES: &[&str] = &[
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e-320",
    "5e-324",
    "0",
    "-0",
    "0.0",
    "-0.0",
    "-1",
    "-1e-9",
    "1e20",
    "18446744073709551615",
    "100000",
    "1000",
    "2000",
    "1000000000",
    "0.5",
    "4.3",
    "NaN",
    "-NaN",
    "Infinity",
    "-Infinity",
    "inf",
    "nan",
    "1e999",
    "-1e999",
    "01",
    ".5",
    "5.",
    "+1",
    "0x10",
    "1_000",
    "\"NaN\"",
    "\"1.0\"",
    "\"\"",
    "\"hingeless\"",
    "\"lag\"",
    "null",
    "true",
    "false",
    "{}",
    "[]",
    "[[[[{}]]]]",
    "{\"a\":{\"b\":[null,{\"c\":[]}]}}",
    "[1,2,3]",
];

/// Huge integers (and numbers that overflow f64) for the huge-integer mutation.
const HUGE_INTEGERS: &[&str] = &[
    "18446744073709551615",
    "18446744073709551616",
    "100000000000000000000",
    "-9223372036854775808",
    "9223372036854775807",
    "9007199254740993",
    "4294967296",
    "1e20",
    "1e400",
];

/// Positive numbers the reader sees as zero-ish: `airfoil.lift_slope` in issue 13.
const SUBNORMALS: [&str; 2] = ["1e-320", "5e-324"];

/// Byte sequences that are not UTF-8: a byte never used, a lead byte without its
/// continuation, a lone continuation, an encoded surrogate, an over-long sequence.
const INVALID_UTF8: [&[u8]; 5] = [
    &[0xFF],
    &[0xC3],
    &[0x80],
    &[0xED, 0xA0, 0x80],
    &[0xF8, 0x88, 0x80, 0x80, 0x80],
];

/// Names for the unknown-key mutation: a made-up key, typos and case slips of real ones,
/// the empty key, a real key at the wrong level.
const UNKNOWN_KEYS: &[&str] = &[
    "fuzz_unknown_field",
    "lenght",
    "Mass",
    "mass ",
    "",
    "elements",
    "time_elements",
    "rotor",
];

/// A splitmix64 generator: small, fast, and the same sequence everywhere for a seed.
struct Random(u64);

impl Random {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in 0..n (n > 0).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    fn chance(&mut self, probability: f64) -> bool {
        ((self.next() >> 11) as f64) / ((1u64 << 53) as f64) < probability
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }

    /// An index drawn with the given weights.
    fn weighted(&mut self, weights: &[u32]) -> usize {
        let total: u32 = weights.iter().sum();
        let mut draw = self.below(total as usize) as u32;
        for (i, &w) in weights.iter().enumerate() {
            if draw < w {
                return i;
            }
            draw -= w;
        }
        weights.len() - 1
    }
}

/// The generator of one case: each case has its own stream, so that one case can be
/// replayed without the others.
fn case_random(seed: u64, case: usize) -> Random {
    let mut random = Random(seed ^ (case as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
    random.next();
    random
}

/// The kinds of mutation, each a row of the table of counts.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug)]
enum Kind {
    Extreme,
    Perturb,
    Targeted,
    DeleteKey,
    UnknownKey,
    Swap,
    HugeArray,
    EmptyArray,
    HugeInteger,
    Truncate,
    Bom,
    Garbage,
    InvalidUtf8,
    Empty,
    Whitespace,
}

impl Kind {
    const ALL: [Kind; 15] = [
        Kind::Extreme,
        Kind::Perturb,
        Kind::Targeted,
        Kind::DeleteKey,
        Kind::UnknownKey,
        Kind::Swap,
        Kind::HugeArray,
        Kind::EmptyArray,
        Kind::HugeInteger,
        Kind::Truncate,
        Kind::Bom,
        Kind::Garbage,
        Kind::InvalidUtf8,
        Kind::Empty,
        Kind::Whitespace,
    ];

    /// How often each kind is drawn, in the order of `ALL`.
    const WEIGHTS: [u32; 15] = [22, 12, 14, 10, 8, 8, 6, 6, 8, 6, 3, 6, 4, 1, 1];

    fn name(self) -> &'static str {
        match self {
            Kind::Extreme => "extreme value",
            Kind::Perturb => "scaled number",
            Kind::Targeted => "issue-13 extreme",
            Kind::DeleteKey => "deleted key",
            Kind::UnknownKey => "unknown key",
            Kind::Swap => "swapped values",
            Kind::HugeArray => "huge array",
            Kind::EmptyArray => "empty array",
            Kind::HugeInteger => "huge integer",
            Kind::Truncate => "truncated",
            Kind::Bom => "UTF-8 BOM",
            Kind::Garbage => "garbage bytes",
            Kind::InvalidUtf8 => "invalid UTF-8",
            Kind::Empty => "empty file",
            Kind::Whitespace => "only whitespace",
        }
    }

    fn on_text(self) -> bool {
        matches!(
            self,
            Kind::Truncate
                | Kind::Bom
                | Kind::Garbage
                | Kind::InvalidUtf8
                | Kind::Empty
                | Kind::Whitespace
        )
    }
}

/// One step of a path into a JSON document.
#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

fn path_text(path: &[Step]) -> String {
    let mut text = String::new();
    for step in path {
        match step {
            Step::Key(key) => {
                if !text.is_empty() {
                    text.push('.');
                }
                text.push_str(key);
            }
            Step::Index(i) => write!(text, "[{i}]").unwrap(),
        }
    }
    if text.is_empty() {
        text.push('.');
    }
    text
}

fn node_mut<'a>(value: &'a mut Value, path: &[Step]) -> Option<&'a mut Value> {
    path.iter().try_fold(value, |node, step| match step {
        Step::Key(key) => node.get_mut(key.as_str()),
        Step::Index(i) => node.get_mut(*i),
    })
}

/// A random path from the root: at each object or array a random child, stopping early
/// at a container now and then, so that every section is reached about as often however
/// many elements it has.
fn random_path(random: &mut Random, root: &Value) -> Vec<Step> {
    let mut path = Vec::new();
    let mut node = root;
    loop {
        let (step, child) = match node {
            Value::Object(map) if !map.is_empty() => {
                let (key, child) = map.iter().nth(random.below(map.len())).unwrap();
                (Step::Key(key.clone()), child)
            }
            Value::Array(items) if !items.is_empty() => {
                let i = random.below(items.len());
                (Step::Index(i), &items[i])
            }
            _ => return path,
        };
        if !path.is_empty() && random.chance(0.12) {
            return path;
        }
        path.push(step);
        node = child;
    }
}

/// Every path in the document whose node passes `wanted`.
fn paths_where(root: &Value, wanted: &dyn Fn(&Value) -> bool) -> Vec<Vec<Step>> {
    fn walk(
        node: &Value,
        path: &mut Vec<Step>,
        wanted: &dyn Fn(&Value) -> bool,
        found: &mut Vec<Vec<Step>>,
    ) {
        if wanted(node) {
            found.push(path.clone());
        }
        match node {
            Value::Object(map) => {
                for (key, child) in map {
                    path.push(Step::Key(key.clone()));
                    walk(child, path, wanted, found);
                    path.pop();
                }
            }
            Value::Array(items) => {
                for (i, child) in items.iter().enumerate() {
                    path.push(Step::Index(i));
                    walk(child, path, wanted, found);
                    path.pop();
                }
            }
            _ => {}
        }
    }
    let mut found = Vec::new();
    walk(root, &mut Vec::new(), wanted, &mut found);
    found
}

/// The command a case runs.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug)]
enum Run {
    Analyze,
    Modes,
    Stability,
    Sensitivity,
    Optimize,
}

impl Run {
    fn args(self, file: &Path, out: &Path) -> Vec<String> {
        let file = file.display().to_string();
        let words: Vec<String> = match self {
            Run::Analyze => vec!["analyze".into(), file],
            Run::Modes => vec!["modes".into(), file],
            Run::Stability => vec!["stability".into(), file, "--steps".into(), "180".into()],
            Run::Sensitivity => vec!["sensitivity".into(), file],
            Run::Optimize => vec![
                "optimize".into(),
                file,
                "--out".into(),
                out.display().to_string(),
            ],
        };
        WORK_LIMITS
            .iter()
            .map(|s| s.to_string())
            .chain(words)
            .collect()
    }
}

/// A generated case: the bytes of its file, what was done to make them, and what runs.
struct Case {
    source: String,
    text: Vec<u8>,
    kinds: Vec<Kind>,
    description: Vec<String>,
    run: Run,
}

/// Builds a document's JSON text in which some values are raw text (not JSON values):
/// each is held as a placeholder string until the document is printed.
struct Raw(Vec<String>);

impl Raw {
    fn value(&mut self, text: &str) -> Value {
        self.0.push(text.to_string());
        Value::String(format!("@@raw{}@@", self.0.len() - 1))
    }

    fn print(&self, document: &Value) -> String {
        let mut text = serde_json::to_string_pretty(document).unwrap();
        for (i, raw) in self.0.iter().enumerate().rev() {
            text = text.replace(&format!("\"@@raw{i}@@\""), raw);
        }
        text
    }
}

/// The issue's own extremes, each on the field it names; returns whether the case must
/// run `optimize` to reach it.
fn targeted(
    random: &mut Random,
    document: &mut Value,
    raw: &mut Raw,
    description: &mut Vec<String>,
) -> bool {
    let elements = document["blade"]["elements"]
        .as_array()
        .map_or(0, |e| e.len());
    let mut set = |document: &mut Value, path: Vec<Step>, text: &str, raw: &mut Raw| {
        if let Some(node) = node_mut(document, &path) {
            *node = raw.value(text);
            description.push(format!("{} = {text}", path_text(&path)));
        }
    };
    let key = |k: &str| Step::Key(k.to_string());
    match random.below(8) {
        0 => {
            let text = *random.pick(&["100000", "1000"]);
            set(
                document,
                vec![key("discretisation"), key("time_elements")],
                text,
                raw,
            );
        }
        1 => {
            set(
                document,
                vec![key("discretisation"), key("time_elements")],
                "1000",
                raw,
            );
            set(
                document,
                vec![key("discretisation"), key("time_order")],
                "8",
                raw,
            );
        }
        2 | 3 => {
            let field = *random.pick(&["mass", "ea", "k_a", "k_m1", "k_m2", "lock_number"]);
            let text = *random.pick(&["1e308", "1.7976931348623157e308"]);
            if field == "lock_number" {
                set(document, vec![key("rotor"), key(field)], text, raw);
            } else if random.chance(0.5) {
                for i in 0..elements {
                    set(
                        document,
                        vec![key("blade"), key("elements"), Step::Index(i), key(field)],
                        text,
                        raw,
                    );
                }
            } else if elements > 0 {
                let i = random.below(elements);
                set(
                    document,
                    vec![key("blade"), key("elements"), Step::Index(i), key(field)],
                    text,
                    raw,
                );
            }
        }
        4 => set(
            document,
            vec![key("airfoil"), key("lift_slope")],
            random.pick::<&str>(&SUBNORMALS),
            raw,
        ),
        5 => {
            let kind = *random.pick(&["flap", "lag", "torsion", "axial"]);
            let text = *random.pick(&["2000", "18446744073709551615", "1e20"]);
            set(
                document,
                vec![key("discretisation"), key("modes"), key(kind)],
                text,
                raw,
            );
        }
        6 => {
            let text = *random.pick(&["0", "1000000", "18446744073709551615"]);
            set(document, vec![key("rotor"), key("blades")], text, raw);
        }
        _ => {
            // A damping constraint reaches the Floquet analysis only through `optimize`, and
            // only in forward flight (hover is an eigenproblem and ignores the steps).
            if let Some(optimization) = document
                .get_mut("optimization")
                .and_then(Value::as_object_mut)
            {
                let constraint = serde_json::json!({
                    "mode": "lag", "index": 1, "min_damping_ratio": 0.01, "flight": "forward_flight",
                });
                let mut constraint = constraint;
                constraint["floquet_steps"] = raw.value("1000000000");
                optimization.insert("damping".to_string(), Value::Array(vec![constraint]));
                description.push(
                    "optimization.damping = [{forward_flight, floquet_steps: 1e9}]".to_string(),
                );
                return true;
            }
            set(
                document,
                vec![key("discretisation"), key("time_elements")],
                "100000",
                raw,
            );
        }
    }
    false
}

/// Makes an array huge: the blade 400 times as finely divided (lengths rescaled, so the
/// case is valid but huge), the design variables 1000 times over, or any array repeated.
fn huge_array(random: &mut Random, document: &mut Value, description: &mut Vec<String>) {
    let choice = random.below(5);
    if choice < 2
        && let Some(elements) = document["blade"]["elements"].as_array_mut()
    {
        let copies = 400;
        let mut finer = Vec::with_capacity(elements.len() * copies);
        for element in elements.iter() {
            let mut piece = element.clone();
            if let Some(length) = piece["length"].as_f64() {
                piece["length"] = Value::from(length / copies as f64);
            }
            finer.extend(std::iter::repeat_n(piece, copies));
        }
        description.push(format!(
            "blade.elements ×{copies} ({} elements, lengths rescaled)",
            finer.len()
        ));
        *elements = finer;
        return;
    }
    if choice == 2
        && let Some(variables) = document
            .get_mut("design_variables")
            .and_then(Value::as_array_mut)
    {
        let copies = 1000;
        *variables = std::iter::repeat_n(variables.clone(), copies)
            .flatten()
            .collect();
        description.push(format!("design_variables ×{copies}"));
        return;
    }
    let arrays = paths_where(document, &|v| v.as_array().is_some_and(|a| !a.is_empty()));
    if arrays.is_empty() {
        return;
    }
    let path = random.pick(&arrays).clone();
    let copies = *random.pick(&[10, 100, 1000]);
    if let Some(Value::Array(items)) = node_mut(document, &path) {
        *items = std::iter::repeat_n(items.clone(), copies)
            .flatten()
            .collect();
        description.push(format!("{} ×{copies}", path_text(&path)));
    }
}

/// One mutation of the parsed document; returns whether the case must run `optimize`.
fn mutate_document(
    kind: Kind,
    random: &mut Random,
    document: &mut Value,
    raw: &mut Raw,
    description: &mut Vec<String>,
) -> bool {
    match kind {
        Kind::Extreme => {
            let path = random_path(random, document);
            let text = if random.chance(0.04) {
                // Deeper than any parser should recurse.
                "[".repeat(100_000) + &"]".repeat(100_000)
            } else if random.chance(0.03) {
                format!("\"{}\"", "x".repeat(1 << 20))
            } else {
                random.pick(EXTREMES).to_string()
            };
            let shown = if text.len() > 40 {
                format!("{}… ({} bytes)", &text[..20], text.len())
            } else {
                text.clone()
            };
            description.push(format!("{} = {shown}", path_text(&path)));
            let value = raw.value(&text);
            if let Some(node) = node_mut(document, &path) {
                *node = value;
            }
        }
        Kind::Perturb => {
            // Often still valid: reaches the analysis with odd but allowed values.
            let numbers = paths_where(document, &Value::is_number);
            let path = random.pick(&numbers).clone();
            let factor = *random.pick(&[0.0, -1.0, 0.1, 0.5, 0.9, 1.1, 2.0, 10.0, 1e3]);
            let node = node_mut(document, &path).unwrap();
            let scaled = node.as_f64().unwrap() * factor;
            *node = if node.is_u64() && scaled >= 0.0 {
                Value::from(scaled.round() as u64)
            } else {
                Value::from(scaled)
            };
            description.push(format!("{} ×{factor} = {node}", path_text(&path)));
        }
        Kind::Targeted => return targeted(random, document, raw, description),
        Kind::DeleteKey => {
            let mut path = random_path(random, document);
            while !matches!(path.last(), Some(Step::Key(_)) | None) {
                path.pop();
            }
            if let Some(Step::Key(key)) = path.pop()
                && let Some(Value::Object(map)) = node_mut(document, &path)
            {
                map.remove(&key);
                path.push(Step::Key(key));
                description.push(format!("delete {}", path_text(&path)));
            }
        }
        Kind::UnknownKey => {
            let objects = paths_where(document, &Value::is_object);
            let path = random.pick(&objects).clone();
            let key = random.pick(UNKNOWN_KEYS).to_string();
            let text = *random.pick(EXTREMES);
            let value = raw.value(text);
            if let Some(Value::Object(map)) = node_mut(document, &path) {
                description.push(format!("add {}.\"{key}\" = {text}", path_text(&path)));
                map.insert(key, value);
            }
        }
        Kind::Swap => {
            let leaves = paths_where(document, &|v| !v.is_object() && !v.is_array());
            let first = random.pick(&leaves).clone();
            let second = random.pick(&leaves).clone();
            let a = node_mut(document, &first).map(Value::take);
            let b = node_mut(document, &second).map(Value::take);
            if let (Some(a), Some(b)) = (a, b) {
                *node_mut(document, &first).unwrap() = b;
                *node_mut(document, &second).unwrap() = a;
                description.push(format!(
                    "swap {} and {}",
                    path_text(&first),
                    path_text(&second)
                ));
            }
        }
        Kind::HugeArray => huge_array(random, document, description),
        Kind::EmptyArray => {
            let arrays = paths_where(document, &Value::is_array);
            if !arrays.is_empty() {
                let path = random.pick(&arrays).clone();
                *node_mut(document, &path).unwrap() = Value::Array(Vec::new());
                description.push(format!("{} = []", path_text(&path)));
            }
        }
        Kind::HugeInteger => {
            let numbers = paths_where(document, &Value::is_number);
            if !numbers.is_empty() {
                let path = random.pick(&numbers).clone();
                let text = *random.pick(HUGE_INTEGERS);
                *node_mut(document, &path).unwrap() = raw.value(text);
                description.push(format!("{} = {text}", path_text(&path)));
            }
        }
        _ => unreachable!("text mutations are not made on the document"),
    }
    false
}

/// One mutation of the file's bytes.
fn mutate_text(kind: Kind, random: &mut Random, text: &mut Vec<u8>, description: &mut Vec<String>) {
    match kind {
        Kind::Truncate => {
            let at = random.below(text.len().max(1));
            text.truncate(at);
            description.push(format!("truncate at byte {at}"));
        }
        Kind::Bom => {
            text.splice(0..0, [0xEF, 0xBB, 0xBF]);
            description.push("UTF-8 BOM at the start".to_string());
        }
        Kind::Garbage => {
            let at = random.below(text.len() + 1);
            let count = 1 + random.below(16);
            let bytes: Vec<u8> = (0..count)
                .map(|_| {
                    if random.chance(0.5) {
                        *random.pick(b"{}[],:\"\\0-e.")
                    } else {
                        random.below(128) as u8
                    }
                })
                .collect();
            description.push(format!("insert bytes {bytes:?} at byte {at}"));
            text.splice(at..at, bytes);
        }
        Kind::InvalidUtf8 => {
            let at = random.below(text.len() + 1);
            let bytes = *random.pick(&INVALID_UTF8);
            description.push(format!("insert invalid UTF-8 {bytes:02X?} at byte {at}"));
            text.splice(at..at, bytes.iter().copied());
        }
        Kind::Empty => {
            text.clear();
            description.push("empty file".to_string());
        }
        Kind::Whitespace => {
            *text = b" \n\t\r\n   \n".repeat(1 + random.below(100));
            description.push(format!("only whitespace ({} bytes)", text.len()));
        }
        _ => unreachable!("document mutations are not made on the text"),
    }
}

/// Makes case `number`: a source file, one to four mutations, a command.
fn generate(seed: u64, number: usize, sources: &[(String, String)]) -> Case {
    let mut random = case_random(seed, number);
    let (source, original) = random.pick(sources);
    let mut document: Value = serde_json::from_str(original).unwrap();
    let has_optimization = document.get("optimization").is_some();
    let mut run = match random.weighted(&[72, 10, 8, 8, 2]) {
        0 => Run::Analyze,
        1 => Run::Modes,
        2 => Run::Stability,
        3 => Run::Sensitivity,
        _ if has_optimization => Run::Optimize,
        _ => Run::Analyze,
    };
    let count = 1 + random.weighted(&[65, 20, 10, 5]);
    let mut kinds: Vec<Kind> = (0..count)
        .map(|_| Kind::ALL[random.weighted(&Kind::WEIGHTS)])
        .collect();
    // Document mutations first, then the text ones on its printed form.
    kinds.sort_by_key(|k| k.on_text());
    let mut raw = Raw(Vec::new());
    let mut description = Vec::new();
    let mut wants_optimize = false;
    if has_optimization {
        // Keep `optimize` cheap: one SQP iteration, no Floquet constraints (a mutation
        // may still put either back).
        document["optimization"]["max_iterations"] = Value::from(1);
        if let Some(o) = document["optimization"].as_object_mut() {
            o.remove("damping");
        }
    }
    for &kind in kinds.iter().filter(|k| !k.on_text()) {
        wants_optimize |=
            mutate_document(kind, &mut random, &mut document, &mut raw, &mut description);
    }
    if wants_optimize {
        run = Run::Optimize;
    }
    let mut text = if kinds.iter().all(|k| k.on_text()) && run != Run::Optimize {
        original.clone().into_bytes()
    } else {
        raw.print(&document).into_bytes()
    };
    for &kind in kinds.iter().filter(|k| k.on_text()) {
        mutate_text(kind, &mut random, &mut text, &mut description);
    }
    kinds.sort();
    kinds.dedup();
    Case {
        source: source.clone(),
        text,
        kinds,
        description,
        run,
    }
}

/// How a case's run ended.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug)]
enum Outcome {
    Exit(i32),
    Signal(i32),
    TimedOut,
}

impl Outcome {
    fn column(self) -> &'static str {
        match self {
            Outcome::Exit(0) => "exit 0",
            Outcome::Exit(1) => "exit 1",
            Outcome::Exit(2) => "exit 2",
            Outcome::Exit(101) => "panic",
            Outcome::Exit(_) => "other exit",
            Outcome::Signal(_) => "signal",
            Outcome::TimedOut => "timeout",
        }
    }
}

/// The columns of the table of counts: how the runs ended, then how many failed a check.
const COLUMNS: [&str; 8] = [
    "exit 0",
    "exit 1",
    "exit 2",
    "timeout",
    "panic",
    "signal",
    "other exit",
    "FAILED",
];

fn signal_of(status: ExitStatus) -> i32 {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        status.signal().unwrap_or(-1)
    }
    #[cfg(not(unix))]
    {
        let _ = status;
        -1
    }
}

/// The command line of a case: the binary under `ulimit -v` where there is a POSIX shell.
fn command_for(args: &[String]) -> Command {
    let binary = env!("CARGO_BIN_EXE_rotoropt");
    if cfg!(unix) {
        let mut command = Command::new("/bin/sh");
        command
            .arg("-c")
            .arg(format!(
                "ulimit -v {ADDRESS_SPACE_KB} && exec \"$0\" \"$@\""
            ))
            .arg(binary)
            .args(args);
        command
    } else {
        let mut command = Command::new(binary);
        command.args(args);
        command
    }
}

/// What a case's run left: its end, its time, its output.
struct Ran {
    outcome: Outcome,
    seconds: f64,
    stdout: String,
    stderr: String,
}

/// Runs a case to its end or to the bound (then kills it); output goes to files, so a
/// chatty child cannot block on a full pipe.
fn run_case(args: &[String], stem: &Path, work: &Path, bound: Duration) -> Ran {
    let stdout_path = stem.with_extension("stdout");
    let stderr_path = stem.with_extension("stderr");
    let mut child = command_for(args)
        .current_dir(work)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&stdout_path).unwrap())
        .stderr(std::fs::File::create(&stderr_path).unwrap())
        .spawn()
        .expect("the binary starts");
    let start = Instant::now();
    let outcome = loop {
        if let Some(status) = child.try_wait().expect("the child can be waited for") {
            break match status.code() {
                Some(code) => Outcome::Exit(code),
                None => Outcome::Signal(signal_of(status)),
            };
        }
        if start.elapsed() > bound {
            // Already gone is fine: the kill only has to make sure it is.
            let _ = child.kill();
            let _ = child.wait();
            break Outcome::TimedOut;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let seconds = start.elapsed().as_secs_f64();
    let read = |path: &Path| {
        String::from_utf8_lossy(&std::fs::read(path).unwrap_or_default()).into_owned()
    };
    let ran = Ran {
        outcome,
        seconds,
        stdout: read(&stdout_path),
        stderr: read(&stderr_path),
    };
    let _ = std::fs::remove_file(stdout_path);
    let _ = std::fs::remove_file(stderr_path);
    ran
}

/// The per-case bound on this machine now: [`CALIBRATION_MULTIPLE`] times the wall time of
/// the calibration run, and never below [`DEFAULT_CASE_SECONDS`].
fn calibrated_bound(work: &Path) -> Duration {
    let baseline = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/lim-chopra-baseline.json"
    );
    let args: Vec<String> = ["stability", baseline, "--steps", "180"]
        .iter()
        .map(|a| a.to_string())
        .collect();
    let ran = run_case(
        &args,
        &work.join("calibration"),
        work,
        Duration::from_secs(600),
    );
    assert!(
        matches!(ran.outcome, Outcome::Exit(0)),
        "the calibration run (rotoropt {}) ended {:?}: {}",
        args.join(" "),
        ran.outcome,
        ran.stderr
    );
    let seconds = DEFAULT_CASE_SECONDS.max(CALIBRATION_MULTIPLE * ran.seconds);
    println!(
        "fuzz: calibration run {:.2} s, so {seconds:.1} s a case",
        ran.seconds
    );
    Duration::from_secs_f64(seconds)
}

/// Whether `text` has `word` as a whole word (not inside `inflow`, say).
fn has_word(text: &str, word: &str) -> bool {
    text.match_indices(word).any(|(i, _)| {
        let before = text[..i].chars().next_back();
        let after = text[i + word.len()..].chars().next();
        !before.is_some_and(|c| c.is_alphanumeric() || c == '_')
            && !after.is_some_and(|c| c.is_alphanumeric() || c == '_')
    })
}

/// Splits a JSON path as the errors write it (`blade.elements[3].mass`) into steps, or
/// None if it is not one.
fn parse_path(text: &str) -> Option<Vec<Option<Step>>> {
    let mut steps = Vec::new();
    for part in text.split('.') {
        let (name, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        let mut chars = name.chars();
        let first = chars.next()?;
        if !(first.is_ascii_lowercase() || first == '_' || first == '$')
            || !chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        {
            return None;
        }
        steps.push(Some(Step::Key(name.to_string())));
        while !rest.is_empty() {
            let close = rest.find(']')?;
            let index = rest.strip_prefix('[')?.get(..close - 1)?;
            steps.push(if index == "*" {
                None
            } else {
                Some(Step::Index(index.parse().ok()?))
            });
            rest = &rest[close + 1..];
        }
    }
    Some(steps)
}

/// The check of an exit-2 message's location (see the module documentation); None if it
/// passes, else why not.
fn location_fault(after_file: &str, text: &[u8]) -> Option<String> {
    // FILE:LINE:COLUMN: …
    if let Some(rest) = after_file.strip_prefix(':') {
        let mut parts = rest.splitn(3, ':');
        let line = parts.next().and_then(|s| s.parse::<usize>().ok());
        let column = parts.next().and_then(|s| s.parse::<usize>().ok());
        if let (Some(line), Some(_), Some(tail)) = (line, column, parts.next()) {
            let lines = text.iter().filter(|&&b| b == b'\n').count() + 1;
            if line == 0 || line > lines {
                return Some(format!("line {line} is outside the file ({lines} lines)"));
            }
            if !tail.starts_with(' ') {
                return Some("no message after the position".to_string());
            }
            return None;
        }
    }
    // FILE: the file is N MB: … (the file as a whole is what is wrong)
    if after_file.starts_with(": the file is ") {
        return None;
    }
    // FILE: PATH = … or FILE: PATH: …
    let Some(rest) = after_file.strip_prefix(": ") else {
        return Some("neither `FILE:LINE:COLUMN: ` nor `FILE: FIELD` after the file".to_string());
    };
    let end = rest.find([' ', ':']).unwrap_or(rest.len());
    let (path, tail) = rest.split_at(end);
    if !(tail.starts_with(" = ") || tail.starts_with(": ")) {
        return Some(format!("`{path}` is not followed by ` = ` or `: `"));
    }
    let Some(steps) = parse_path(path) else {
        return Some(format!("`{path}` is not a field path"));
    };
    let Some(Some(Step::Key(section))) = steps.first() else {
        return Some(format!("`{path}` is not a field path"));
    };
    if !SECTIONS.contains(&section.as_str()) {
        return Some(format!("`{path}` is not in a section of the problem file"));
    }
    let absent = tail.starts_with(" = absent");
    if absent || steps.iter().any(Option::is_none) {
        return None;
    }
    let Ok(document) = serde_json::from_slice::<Value>(text) else {
        return None;
    };
    let mut node = &document;
    for step in steps.iter().flatten() {
        let child = match step {
            Step::Key(key) => node.get(key.as_str()),
            Step::Index(i) => node.get(*i),
        };
        match child {
            Some(child) => node = child,
            None => return Some(format!("`{path}` is not in the file")),
        }
    }
    None
}

/// Every fault of a case's run (empty: it passed).
fn faults(ran: &Ran, file: &str, text: &[u8], bound: Duration) -> Vec<String> {
    let mut faults = Vec::new();
    match ran.outcome {
        Outcome::Signal(signal) => faults.push(format!("killed by signal {signal}")),
        Outcome::TimedOut => faults.push(format!(
            "over its time bound of {} s (killed)",
            bound.as_secs_f64()
        )),
        Outcome::Exit(101) => faults.push("exit 101 (a panic)".to_string()),
        Outcome::Exit(code) if !(0..=2).contains(&code) => {
            faults.push(format!("exit {code}: not 0, 1 or 2"));
        }
        Outcome::Exit(_) => {}
    }
    if ran.stderr.contains("panicked") {
        faults.push("\"panicked\" in stderr".to_string());
    }
    if ran.outcome == Outcome::Exit(0)
        && let Some(word) = ["NaN", "inf"].iter().find(|w| has_word(&ran.stdout, w))
    {
        faults.push(format!("exit 0 with `{word}` on stdout"));
    }
    if let Outcome::Exit(code @ (1 | 2)) = ran.outcome {
        let first = ran.stderr.lines().next().unwrap_or("");
        match first.strip_prefix("error: ") {
            None => faults.push(format!("exit {code}: stderr does not start with `error: `")),
            Some(message) => match message.find(file) {
                None => faults.push(format!("exit {code}: the message does not name the file")),
                Some(at) if code == 2 => {
                    if let Some(fault) = location_fault(&message[at + file.len()..], text) {
                        faults.push(format!("exit 2 names no field: {fault}"));
                    }
                }
                Some(_) => {}
            },
        }
    }
    faults
}

fn env_number<T: std::str::FromStr>(name: &str) -> Option<T> {
    let text = std::env::var(name).ok()?;
    let text = text.trim();
    let parsed = match text.strip_prefix("0x") {
        Some(hex) => u64::from_str_radix(hex, 16)
            .ok()
            .and_then(|v| v.to_string().parse().ok()),
        None => text.parse().ok(),
    };
    Some(parsed.unwrap_or_else(|| panic!("{name}={text} is not a number")))
}

/// The shipped problem files, by name, with their text.
fn sources() -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("problems");
    let mut sources: Vec<(String, String)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| {
            path.extension().is_some_and(|e| e == "json")
                && path
                    .file_name()
                    .is_some_and(|n| !n.to_string_lossy().ends_with(".schema.json"))
        })
        .map(|path| {
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&path).unwrap())
        })
        .collect();
    sources.sort();
    sources
}

/// A case that failed, as the report lists it.
struct Failure {
    number: usize,
    description: String,
    command: String,
    outcome: Outcome,
    seconds: f64,
    faults: Vec<String>,
    stderr: String,
}

impl Failure {
    fn describe(&self, seed: u64) -> String {
        format!(
            "case {} (ROTOROPT_FUZZ_SEED={seed:#x} ROTOROPT_FUZZ_ONLY={}): {}\n    {}\n    \
             {:?} after {:.2} s: {}\n      {}\n",
            self.number,
            self.number,
            self.description,
            self.command,
            self.outcome,
            self.seconds,
            self.faults.join("; "),
            self.stderr
        )
    }
}

/// Counts of cases by row (mutation kind, command, all) and column (how the run ended,
/// and whether it failed a check).
#[derive(Default)]
struct Tally {
    counts: BTreeMap<(String, &'static str), usize>,
    slowest: (f64, usize),
}

impl Tally {
    fn add(&mut self, case: &Case, number: usize, ran: &Ran, failed: bool) {
        // Rows sort by their leading digit: kinds, then commands, then the total.
        let rows = case
            .kinds
            .iter()
            .map(|kind| format!("1 {}", kind.name()))
            .chain([format!("2 {:?}", case.run), "3 all cases".to_string()]);
        for row in rows {
            if failed {
                *self.counts.entry((row.clone(), "FAILED")).or_default() += 1;
            }
            *self.counts.entry((row, ran.outcome.column())).or_default() += 1;
        }
        if ran.outcome != Outcome::TimedOut && ran.seconds > self.slowest.0 {
            self.slowest = (ran.seconds, number);
        }
    }

    fn count(&self, row: &str, column: &str) -> usize {
        self.counts
            .get(&(row.to_string(), column))
            .copied()
            .unwrap_or(0)
    }

    fn table(&self) -> String {
        let mut text = format!("{:<22}", "");
        for column in COLUMNS {
            write!(text, "{column:>11}").unwrap();
        }
        text.push('\n');
        let rows: std::collections::BTreeSet<&String> =
            self.counts.keys().map(|(row, _)| row).collect();
        for row in rows {
            write!(text, "{:<22}", &row[2..]).unwrap();
            for column in COLUMNS {
                write!(text, "{:>11}", self.count(row, column)).unwrap();
            }
            text.push('\n');
        }
        text
    }
}

/// Generates case `number`, runs it, and checks what it did.
fn run_and_check(
    seed: u64,
    number: usize,
    sources: &[(String, String)],
    work: &Path,
    bound: Duration,
) -> (Case, Ran, Option<Failure>) {
    let case = generate(seed, number, sources);
    let stem = work.join(format!("case-{number:04}"));
    let file = stem.with_extension("json");
    std::fs::write(&file, &case.text).unwrap();
    let out = work.join(format!("case-{number:04}-out"));
    let args = case.run.args(&file, &out);
    let ran = run_case(&args, &stem, work, bound);
    let _ = std::fs::remove_dir_all(&out);
    let faults = faults(&ran, &file.display().to_string(), &case.text, bound);
    if faults.is_empty() {
        let _ = std::fs::remove_file(&file);
        return (case, ran, None);
    }
    let failure = Failure {
        number,
        description: format!("{}: {}", case.source, case.description.join("; ")),
        command: format!("rotoropt {}", args.join(" ")),
        outcome: ran.outcome,
        seconds: ran.seconds,
        faults,
        stderr: ran
            .stderr
            .lines()
            .take(4)
            .collect::<Vec<_>>()
            .join("\n      "),
    };
    (case, ran, Some(failure))
}

#[test]
fn mutated_problem_files_never_crash_and_every_refusal_names_the_field() {
    let seed: u64 = env_number("ROTOROPT_FUZZ_SEED").unwrap_or(DEFAULT_SEED);
    let cases: usize = env_number("ROTOROPT_FUZZ_CASES").unwrap_or(DEFAULT_CASES);
    let only: Option<usize> = env_number("ROTOROPT_FUZZ_ONLY");
    let verbose = std::env::var_os("ROTOROPT_FUZZ_VERBOSE").is_some();
    let work =
        PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("fuzz-problem-files-{seed:x}"));
    let _ = std::fs::remove_dir_all(&work);
    std::fs::create_dir_all(&work).unwrap();
    let bound = match env_number::<f64>("ROTOROPT_FUZZ_CASE_SECONDS") {
        Some(seconds) => Duration::from_secs_f64(seconds),
        None => calibrated_bound(&work),
    };
    let numbers: Vec<usize> = match only {
        Some(n) => vec![n],
        None => (0..cases).collect(),
    };
    println!(
        "fuzz: seed {seed:#x} (ROTOROPT_FUZZ_SEED), {} cases (ROTOROPT_FUZZ_CASES), \
         {} s a case, work limits {WORK_LIMITS:?}",
        numbers.len(),
        bound.as_secs_f64()
    );
    let sources = sources();
    assert!(!sources.is_empty(), "no problem files in problems/");

    let next = AtomicUsize::new(0);
    let not_run = AtomicUsize::new(0);
    let tally = Mutex::new(Tally::default());
    let failures = Mutex::new(Vec::new());
    let start = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..WORKERS {
            scope.spawn(|| {
                while let Some(&number) = numbers.get(next.fetch_add(1, Ordering::Relaxed)) {
                    if start.elapsed() > TOTAL_CAP {
                        not_run.fetch_add(1, Ordering::Relaxed);
                        continue;
                    }
                    let (case, ran, failure) = run_and_check(seed, number, &sources, &work, bound);
                    if verbose {
                        println!(
                            "case {number:4} {:?} {:?} {:.2} s [{}] {}",
                            case.run,
                            ran.outcome,
                            ran.seconds,
                            case.description.join("; "),
                            ran.stderr.lines().next().unwrap_or("")
                        );
                    }
                    tally
                        .lock()
                        .unwrap()
                        .add(&case, number, &ran, failure.is_some());
                    failures.lock().unwrap().extend(failure);
                }
            });
        }
    });
    let elapsed = start.elapsed().as_secs_f64();
    let tally = tally.into_inner().unwrap();
    let mut failures = failures.into_inner().unwrap();
    failures.sort_by_key(|f| f.number);

    let (slow, slow_case) = tally.slowest;
    println!(
        "{}{} cases in {elapsed:.1} s on {WORKERS} workers ({} not run: over {} s), {} failed; \
         slowest finished case {slow_case} ({slow:.2} s); a case counts once in each \
         mutation-kind row it has",
        tally.table(),
        numbers.len(),
        not_run.load(Ordering::Relaxed),
        TOTAL_CAP.as_secs(),
        failures.len()
    );

    if !failures.is_empty() {
        let mut message = format!(
            "{} of {} cases failed (seed {seed:#x}); their files are kept in {}\n",
            failures.len(),
            numbers.len(),
            work.display()
        );
        for failure in &failures {
            message += &failure.describe(seed);
        }
        panic!("{message}");
    }
    let _ = std::fs::remove_dir_all(&work);
    // A generator that only ever broke the files (or never did) would test little.
    if numbers.len() >= 100 {
        for column in ["exit 0", "exit 2"] {
            assert!(
                tally.count("3 all cases", column) > 0,
                "no case ended with {column}: the mutations are too one-sided"
            );
        }
    }
}
