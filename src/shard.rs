//! A study cut into shards for a batch scheduler's job array: the K-th of N shards runs a
//! deterministic, contiguous slice of the study's cases into its own directory, with a
//! `shard.json` that says which study it belongs to (a digest of the problem and the
//! study's arguments), which slice it ran and what each of its cases gave. Merging the
//! shards of one study (every slice exactly once) gives the results one process writes.
//!
//! The cases are independent (each a trimmed analysis, or an optimisation from its own
//! start), so the slices can run anywhere in any order; the digest refuses to join the
//! shards of two different studies (another problem, other values, other options).

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::problem::Problem;

/// The file each shard's directory holds.
pub const SHARD_FILE: &str = "shard.json";

/// What `format` says in a [`SHARD_FILE`], so that another JSON file is not taken for one.
const FORMAT: &str = "rotoropt shard";

/// The K-th (from 1) of N shards.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// K, 1 to `count`.
    pub index: usize,
    /// N, at least 1.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// `K/N` with 1 ≤ K ≤ N (a job array's task ids 1 to N).
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let bad = || {
            format!(
                "`{text}`: give the shard as K/N, the K-th of N shards with 1 <= K <= N (e.g. 2/3)"
            )
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// The cases of this shard among `total`: the K-th of N contiguous slices whose sizes
    /// differ by at most one (empty where there are more shards than cases).
    pub fn cases(&self, total: usize) -> std::ops::Range<usize> {
        let edge = |k: usize| k * total / self.count;
        edge(self.index - 1)..edge(self.index)
    }
}

/// Which kind of study a shard is of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StudyKind {
    /// `rotoropt sweep`.
    Sweep,
    /// `rotoropt optimize --starts`.
    Starts,
}

/// A shard's record of itself and its results ([`SHARD_FILE`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ShardFile<T> {
    /// "rotoropt shard".
    pub format: String,
    /// The kind of study.
    pub study: StudyKind,
    /// The study's digest ([`study_digest`]): equal for every shard of one study.
    pub digest: String,
    /// Which shard this is.
    pub shard: Shard,
    /// The study's cases in all.
    pub total: usize,
    /// The cases this shard ran: [`Shard::cases`] of the total.
    pub first: usize,
    /// One past its last case.
    pub end: usize,
    /// What the merged results need besides the cases' (the study's arguments).
    pub arguments: serde_json::Value,
    /// The results of the cases `first..end`, in order.
    pub results: Vec<T>,
}

impl<T> ShardFile<T> {
    /// The record of `shard` of a study of `total` cases with the given results.
    pub fn new(
        study: StudyKind,
        digest: String,
        shard: Shard,
        total: usize,
        arguments: serde_json::Value,
        results: Vec<T>,
    ) -> Self {
        let range = shard.cases(total);
        ShardFile {
            format: FORMAT.to_string(),
            study,
            digest,
            shard,
            total,
            first: range.start,
            end: range.end,
            arguments,
            results,
        }
    }
}

/// The digest of a study: the problem as parsed (as a run's checkpoint digests it:
/// canonical JSON without `$schema` and `description`) and the study's arguments (as
/// JSON), by 64-bit FNV-1a.
pub fn study_digest(problem: &Problem, study: StudyKind, arguments: &impl Serialize) -> String {
    let text = format!(
        "{}\n{}\n{}",
        canonical_json(problem),
        serde_json::to_string(&study).expect("study kinds serialise"),
        serde_json::to_string(arguments).expect("study arguments serialise")
    );
    format!("fnv1a64:{:016x}", fnv1a_64(text.as_bytes()))
}

/// The problem as a digest sees it: its canonical JSON without `$schema` and
/// `description`, which change no number (so the file's layout does not matter either).
pub(crate) fn canonical_json(problem: &Problem) -> String {
    let mut p = problem.clone();
    p.schema = None;
    p.description.clear();
    p.to_json()
}

/// The 64-bit FNV-1a hash (Fowler, Noll and Vo's offset basis and prime): a guard against
/// joining the wrong shards, not against forgery.
pub(crate) fn fnv1a_64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |hash, &b| {
        (hash ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Why shards cannot be merged; each names the directories concerned.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// No directory was given.
    #[error("no shard directories given: name the --out directory of every shard")]
    Nothing,
    /// A shard file could not be read or is not one.
    #[error("{path}: {message}")]
    Read {
        /// The file.
        path: String,
        /// What is wrong with it.
        message: String,
    },
    /// Two shards belong to different studies.
    #[error(
        "{first} and {other} are shards of different studies ({first_what}, {other_what}): merge only the shards of one study"
    )]
    Different {
        /// The first shard's directory.
        first: String,
        /// How it describes its study.
        first_what: String,
        /// The other shard's directory.
        other: String,
        /// How that one describes its study.
        other_what: String,
    },
    /// A slice was given twice.
    #[error("shard {shard} is given twice: {dirs}")]
    Duplicated {
        /// The shard.
        shard: Shard,
        /// The directories holding it.
        dirs: String,
    },
    /// Slices are missing.
    #[error("{missing} of {count} missing (cases {cases}): run them and merge every shard")]
    Missing {
        /// The missing shards, e.g. "shards 2/3 and 3/3".
        missing: String,
        /// N.
        count: usize,
        /// Their cases.
        cases: String,
    },
}

/// The shards in `dirs`, checked to be every slice of one study exactly once, in the
/// order of their slices, with their directories.
pub fn read_shards<T: DeserializeOwned>(
    dirs: &[PathBuf],
) -> Result<Vec<(PathBuf, ShardFile<T>)>, MergeError> {
    if dirs.is_empty() {
        return Err(MergeError::Nothing);
    }
    let mut shards = Vec::with_capacity(dirs.len());
    for dir in dirs {
        shards.push((dir.clone(), read_shard(dir)?));
    }
    let describe = |s: &ShardFile<T>| {
        format!(
            "{} {}, {} cases in {} shards",
            match s.study {
                StudyKind::Sweep => "sweep",
                StudyKind::Starts => "starts",
            },
            s.digest,
            s.total,
            s.shard.count
        )
    };
    let (first_dir, first) = &shards[0];
    for (dir, other) in &shards[1..] {
        if other.study != first.study
            || other.digest != first.digest
            || other.total != first.total
            || other.shard.count != first.shard.count
        {
            return Err(MergeError::Different {
                first: first_dir.display().to_string(),
                first_what: describe(first),
                other: dir.display().to_string(),
                other_what: describe(other),
            });
        }
    }
    let count = first.shard.count;
    for k in 1..=count {
        let holding: Vec<String> = shards
            .iter()
            .filter(|(_, s)| s.shard.index == k)
            .map(|(d, _)| d.display().to_string())
            .collect();
        if holding.len() > 1 {
            return Err(MergeError::Duplicated {
                shard: Shard { index: k, count },
                dirs: holding.join(", "),
            });
        }
    }
    let total = first.total;
    let missing: Vec<Shard> = (1..=count)
        .map(|index| Shard { index, count })
        .filter(|s| !shards.iter().any(|(_, f)| f.shard == *s))
        .collect();
    if !missing.is_empty() {
        let names: Vec<String> = missing.iter().map(Shard::to_string).collect();
        let cases: Vec<String> = missing
            .iter()
            .map(|s| {
                let r = s.cases(total);
                format!("{}..{}", r.start, r.end)
            })
            .collect();
        return Err(MergeError::Missing {
            missing: format!(
                "shard{} {}",
                if names.len() > 1 { "s" } else { "" },
                names.join(", ")
            ),
            count,
            cases: cases.join(", "),
        });
    }
    shards.sort_by_key(|(_, s)| s.shard.index);
    Ok(shards)
}

/// One shard's file, checked to be a shard's record whose slice and results agree.
fn read_shard<T: DeserializeOwned>(dir: &Path) -> Result<ShardFile<T>, MergeError> {
    let path = dir.join(SHARD_FILE);
    let fail = |message: String| MergeError::Read {
        path: path.display().to_string(),
        message,
    };
    let text = std::fs::read_to_string(&path).map_err(|e| {
        fail(format!(
            "cannot read it ({e}): is {} the --out directory of a shard (run with --shard K/N)?",
            dir.display()
        ))
    })?;
    let file: ShardFile<T> =
        serde_json::from_str(&text).map_err(|e| fail(format!("not a shard's record: {e}")))?;
    if file.format != FORMAT {
        return Err(fail(format!(
            "format is \"{}\", not \"{FORMAT}\": not a shard's record",
            file.format
        )));
    }
    let range = file.shard.cases(file.total);
    if file.shard.index == 0
        || file.shard.index > file.shard.count
        || (file.first, file.end) != (range.start, range.end)
        || file.results.len() != range.len()
    {
        return Err(fail(format!(
            "shard {} of {} cases should hold cases {}..{}, but records {}..{} with {} results: the file was edited or cut short",
            file.shard,
            file.total,
            range.start,
            range.end,
            file.first,
            file.end,
            file.results.len()
        )));
    }
    Ok(file)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The slices of any number of shards cover every case once, in order, with sizes
    /// that differ by at most one.
    #[test]
    fn the_slices_cover_every_case_once() {
        for total in 0..12 {
            for count in 1..6 {
                let slices: Vec<_> = (1..=count)
                    .map(|index| Shard { index, count }.cases(total))
                    .collect();
                let all: Vec<usize> = slices.iter().cloned().flatten().collect();
                assert_eq!(all, (0..total).collect::<Vec<_>>());
                let sizes: Vec<usize> = slices.iter().map(|r| r.len()).collect();
                let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
                assert!(hi - lo <= 1, "{total} cases in {count}: {sizes:?}");
            }
        }
    }

    /// The published FNV-1a 64 test vectors (Fowler, Noll and Vo).
    #[test]
    fn fnv1a_64_matches_the_published_vectors() {
        assert_eq!(fnv1a_64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a_64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a_64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn shards_parse_as_k_of_n() {
        assert_eq!("2/3".parse::<Shard>(), Ok(Shard { index: 2, count: 3 }));
        for bad in ["0/3", "4/3", "1/0", "3", "a/b", "1/2/3", ""] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(e.contains("K/N"), "{bad}: {e}");
        }
    }
}
