//! Splitting sweeps and comparisons for a cluster's batch scheduler, and merging the pieces.
//!
//! A sweep is a list of runs in a fixed order (its *jobs*). Shard `K/N` (0 ≤ K < N) does the jobs
//! whose index `i` has `i mod N = K` — round robin, so each shard gets a share of every world and
//! every noise level, and long worlds spread over the shards. Run seeds depend only on a run's
//! identity ([`crate::seed`]), never on the shard, so a shard's runs are exactly the runs of the
//! unsharded sweep. A shard writes a [`Part`]: the sweep's description (its *header*) and one
//! summary per run done. [`merge`] checks that the parts belong to one sweep and cover every job
//! exactly once, puts the runs back in job order and computes the table as the unsharded sweep
//! does, so the merged result is equal to it, field for field.
//!
//! No scheduler of our own: a Slurm job array or a Kubernetes indexed job runs the shards
//! (`docs/sharding.md`).

use std::fmt;
use std::str::FromStr;

use crate::parallel::map_in_order;
use serde::{Deserialize, Serialize};

use crate::compare::CompareResult;
use crate::physics_sweep::{
    PhysicsRunSummary, PhysicsSweepConfig, PhysicsSweepError, PhysicsSweepHeader,
    PhysicsSweepResult,
};
use crate::sweep::{assemble, RunSummary, SweepConfig, SweepResult};
use crate::TestbedError;

/// Version of the part file format; [`merge`] refuses other versions.
pub const PART_FORMAT: u32 = 1;

/// At most this many missing shard indices are listed in [`MergeError::Missing`].
pub const MAX_LISTED_MISSING: usize = 20;

/// A share of a sweep's jobs: those whose index `i` has `i mod count = index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    /// K, 0-based (as `SLURM_ARRAY_TASK_ID` with `--array=0-(N-1)` and Kubernetes'
    /// `JOB_COMPLETION_INDEX`).
    pub index: u32,
    /// N, the number of shards (≥ 1).
    pub count: u32,
}

impl Shard {
    /// The whole sweep as a single shard, `0/1`.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Shard `index/count`; `None` unless `count ≥ 1` and `index < count`.
    #[must_use]
    pub fn new(index: u32, count: u32) -> Option<Shard> {
        (count >= 1 && index < count).then_some(Shard { index, count })
    }

    /// Whether job `job` belongs to this shard.
    #[must_use]
    pub fn contains(&self, job: u64) -> bool {
        job % u64::from(self.count) == u64::from(self.index)
    }

    /// The indices of this shard's jobs among `total`, in order.
    pub fn jobs(&self, total: u64) -> impl Iterator<Item = u64> + '_ {
        (u64::from(self.index)..total).step_by(self.count as usize)
    }

    /// How many of `total` jobs belong to this shard.
    #[must_use]
    pub fn len(&self, total: u64) -> u64 {
        let (k, n) = (u64::from(self.index), u64::from(self.count));
        if total > k {
            (total - k).div_ceil(n)
        } else {
            0
        }
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// A `--shard` value that is not `K/N` with 0 ≤ K < N.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("shard {given:?}: {reason} (expected K/N with 0 <= K < N, e.g. 0/4)")]
pub struct ShardParseError {
    /// What was given.
    pub given: String,
    /// What is wrong with it.
    pub reason: &'static str,
}

impl FromStr for Shard {
    type Err = ShardParseError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = |reason| ShardParseError {
            given: s.to_string(),
            reason,
        };
        let (k, n) = s.split_once('/').ok_or_else(|| err("no `/`"))?;
        let k: u32 = k
            .trim()
            .parse()
            .map_err(|_| err("K is not a whole number of 0 or more"))?;
        let n: u32 = n
            .trim()
            .parse()
            .map_err(|_| err("N is not a whole number from 1 to 4294967295"))?;
        if n == 0 {
            return Err(err("N must be at least 1"));
        }
        Shard::new(k, n).ok_or_else(|| err("K must be less than N"))
    }
}

/// One finished run of a shard: its job index and what the table needs of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardRun<R> {
    /// Index of the run in the sweep's job order.
    pub job: u64,
    /// The run's summary.
    pub summary: R,
}

/// What one shard produced: the sweep's header, the shard, and its runs in job order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardPart<H, R> {
    /// [`PART_FORMAT`] of the writer.
    pub format: u32,
    /// Which share of the jobs this is.
    pub shard: Shard,
    /// Number of jobs in the whole sweep.
    pub total_jobs: u64,
    /// The sweep's description; equal in every part of one sweep.
    pub header: H,
    /// The runs done, in job order.
    pub runs: Vec<ShardRun<R>>,
}

/// A part file: a shard of an idealised sweep, a physics sweep or a comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Part {
    /// A shard of `cornerbot sweep` (the idealised Fig. 3 sweep).
    Sweep(ShardPart<SweepResult, RunSummary>),
    /// A shard of `cornerbot sweep --physics`.
    PhysicsSweep(ShardPart<PhysicsSweepHeader, PhysicsRunSummary>),
    /// A shard of `cornerbot compare`.
    Compare(ShardPart<PhysicsSweepHeader, PhysicsRunSummary>),
}

/// The `kind` of a part file, read before the rest (see [`Part::from_json`]).
#[derive(Deserialize)]
#[serde(rename_all = "snake_case")]
enum PartKind {
    Sweep,
    PhysicsSweep,
    Compare,
}

/// Just the `kind` of a part file; every other key is skipped.
#[derive(Deserialize)]
struct KindOnly {
    kind: PartKind,
}

/// A part file of a known kind: [`ShardPart`] with the `kind` key that [`Part`]'s tag adds.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Tagged<H, R> {
    /// Already read by [`KindOnly`].
    #[serde(rename = "kind")]
    _kind: serde::de::IgnoredAny,
    format: u32,
    shard: Shard,
    total_jobs: u64,
    header: H,
    runs: Vec<ShardRun<R>>,
}

impl<H, R> From<Tagged<H, R>> for ShardPart<H, R> {
    fn from(t: Tagged<H, R>) -> Self {
        ShardPart {
            format: t.format,
            shard: t.shard,
            total_jobs: t.total_jobs,
            header: t.header,
            runs: t.runs,
        }
    }
}

impl Part {
    /// Read a part file's text: what `serde_json::from_str::<Part>` accepts, but an error inside
    /// the part says where it is (line and column). serde buffers an internally tagged enum
    /// before reading its content, and errors found in the buffer have no position; so the
    /// `kind` is read first and the part then straight from the text.
    pub fn from_json(text: &str) -> Result<Part, serde_json::Error> {
        Ok(match serde_json::from_str::<KindOnly>(text)?.kind {
            PartKind::Sweep => Part::Sweep(serde_json::from_str::<Tagged<_, _>>(text)?.into()),
            PartKind::PhysicsSweep => {
                Part::PhysicsSweep(serde_json::from_str::<Tagged<_, _>>(text)?.into())
            }
            PartKind::Compare => Part::Compare(serde_json::from_str::<Tagged<_, _>>(text)?.into()),
        })
    }

    /// `sweep`, `physics_sweep` or `compare`, as in the file.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Part::Sweep(_) => "sweep",
            Part::PhysicsSweep(_) => "physics_sweep",
            Part::Compare(_) => "compare",
        }
    }

    /// The shard the part holds.
    #[must_use]
    pub fn shard(&self) -> Shard {
        match self {
            Part::Sweep(p) => p.shard,
            Part::PhysicsSweep(p) | Part::Compare(p) => p.shard,
        }
    }

    /// Runs in the part.
    #[must_use]
    pub fn len(&self) -> usize {
        match self {
            Part::Sweep(p) => p.runs.len(),
            Part::PhysicsSweep(p) | Part::Compare(p) => p.runs.len(),
        }
    }

    /// Whether the part holds no run.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A merged table.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Merged {
    /// The idealised Fig. 3 sweep.
    Sweep(Box<SweepResult>),
    /// The physics sweep.
    PhysicsSweep(Box<PhysicsSweepResult>),
    /// A comparison of noise profiles.
    Compare(Box<CompareResult>),
}

impl Merged {
    /// `sweep`, `physics_sweep` or `compare`, as [`Part::kind`].
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Merged::Sweep(_) => "sweep",
            Merged::PhysicsSweep(_) => "physics_sweep",
            Merged::Compare(_) => "compare",
        }
    }
}

/// Why parts do not merge. `origin` names the part (its file).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MergeError {
    /// Nothing to merge.
    #[error("no parts to merge")]
    NoParts,
    /// A part written by another version of the format.
    #[error("{origin}: part format {found}, this program reads format {PART_FORMAT}")]
    Format {
        /// The part.
        origin: String,
        /// Its format.
        found: u32,
    },
    /// Parts of different kinds of work.
    #[error("{origin}: a `{found}` part, but {first} is a `{expected}` part")]
    Kind {
        /// The part.
        origin: String,
        /// Its kind.
        found: &'static str,
        /// The first part.
        first: String,
        /// The first part's kind.
        expected: &'static str,
    },
    /// Parts of different sweeps (seed, runs, worlds, σ%, variants, profiles or parameters
    /// differ).
    #[error("{origin}: not the same sweep as {first}: {differs}")]
    Header {
        /// The part.
        origin: String,
        /// The first part.
        first: String,
        /// The first setting that differs, with both values (`header.runs: 4 here, 3 in …`).
        differs: String,
    },
    /// Parts split the work differently.
    #[error("{origin}: shard {found} does not split the work as {first} (shard {expected}) does")]
    ShardCount {
        /// The part.
        origin: String,
        /// Its shard.
        found: Shard,
        /// The first part.
        first: String,
        /// The first part's shard.
        expected: Shard,
    },
    /// The same shard twice.
    #[error("{origin}: shard {shard} is also in {other}")]
    Duplicate {
        /// The part.
        origin: String,
        /// The shard.
        shard: Shard,
        /// The other part holding it.
        other: String,
    },
    /// Shards missing.
    #[error(
        "shards missing: {n_missing} of {count} (indices {missing:?}{})",
        if (*n_missing as usize) > missing.len() { " …" } else { "" }
    )]
    Missing {
        /// Number of shards.
        count: u32,
        /// How many are missing.
        n_missing: u32,
        /// The missing indices K, the first [`MAX_LISTED_MISSING`] of them.
        missing: Vec<u32>,
    },
    /// A part's runs are not exactly its shard's jobs.
    #[error("{origin}: {reason}")]
    Runs {
        /// The part.
        origin: String,
        /// What is wrong.
        reason: String,
    },
}

/// Merge parts (each with the name of its source, for errors) into the table of the whole.
pub fn merge(parts: Vec<(String, Part)>) -> Result<Merged, MergeError> {
    let Some((first_origin, first)) = parts.first() else {
        return Err(MergeError::NoParts);
    };
    let (first_origin, kind) = (first_origin.clone(), first.kind());
    macro_rules! collect {
        ($variant:path) => {
            parts
                .into_iter()
                .map(|(origin, part)| match part {
                    $variant(p) => Ok((origin, p)),
                    other => Err(MergeError::Kind {
                        origin,
                        found: other.kind(),
                        first: first_origin.clone(),
                        expected: kind,
                    }),
                })
                .collect::<Result<Vec<_>, _>>()?
        };
    }
    // The header fixes the number of jobs; a part claiming another total is not of this sweep.
    // `expected` is `None` when the header's product overflows (a hand-edited header), which no
    // part can hold either. A header of no jobs is no sweep: `sweep` refuses to run one.
    let sized = |n: usize, expected: Option<u64>| match expected {
        Some(0) => Err(MergeError::Runs {
            origin: first_origin.clone(),
            reason: "the sweep the parts describe has no runs (no worlds, σ%, variants, \
                     scenarios, noise profiles or runs per cell)"
                .into(),
        }),
        Some(expected) if n as u64 == expected => Ok(()),
        expected => Err(MergeError::Runs {
            origin: first_origin.clone(),
            reason: format!(
                "the parts hold {n} jobs, but the sweep they describe has {}",
                expected.map_or_else(|| "2^64 or more".to_string(), |e| e.to_string())
            ),
        }),
    };
    match first {
        Part::Sweep(_) => {
            let parts = collect!(Part::Sweep);
            let (header, runs) = merge_runs(parts)?;
            let jobs = [
                header.variants.len(),
                header.worlds.len(),
                header.sigmas.len(),
            ]
            .into_iter()
            .try_fold(u64::from(header.runs), |n, len| n.checked_mul(len as u64));
            sized(runs.len(), jobs)?;
            Ok(Merged::Sweep(Box::new(assemble(header, &runs))))
        }
        Part::PhysicsSweep(_) => {
            let parts = collect!(Part::PhysicsSweep);
            let (header, runs) = merge_runs(parts)?;
            sized(runs.len(), physics_jobs(&header))?;
            Ok(Merged::PhysicsSweep(Box::new(
                PhysicsSweepResult::assemble(header, &runs),
            )))
        }
        Part::Compare(_) => {
            let parts = collect!(Part::Compare);
            let (header, runs) = merge_runs(parts)?;
            sized(runs.len(), physics_jobs(&header))?;
            Ok(Merged::Compare(Box::new(CompareResult::from_sweep(
                PhysicsSweepResult::assemble(header, &runs),
            ))))
        }
    }
}

/// Jobs of a physics sweep's header; `None` if the count overflows (a hand-edited header).
fn physics_jobs(h: &PhysicsSweepHeader) -> Option<u64> {
    u64::from(h.runs)
        .checked_mul(h.scenarios.len() as u64)?
        .checked_mul(h.noises.len() as u64)?
        .checked_mul(h.variants.len().max(1) as u64)
}

/// Where two parts' headers differ, for the error: the first differing setting, in
/// the keys' alphabetical order, as `header.runs: 4 here, 3 in part-0.json`.
fn header_difference<H: Serialize>(here: &H, there: &H, first: &str) -> String {
    use serde_json::Value;
    fn short(v: &Value) -> String {
        let text = v.to_string();
        match text.char_indices().nth(60) {
            Some((cut, _)) => format!("{}…", &text[..cut]),
            None => text,
        }
    }
    fn walk(a: &Value, b: &Value, path: &mut String) -> Option<(String, String)> {
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                // A `name` first: parts of another scenario differ in its limits and world
                // too, which come first alphabetically but would hide what the user mixed up.
                // So too `variants`: another list of them changes the settings before it.
                const FIRST: [&str; 2] = ["name", "variants"];
                for key in FIRST {
                    if x.contains_key(key) != y.contains_key(key) {
                        let shown = |v: Option<&Value>| v.map_or("absent".into(), short);
                        path.push('.');
                        path.push_str(key);
                        return Some((shown(x.get(key)), shown(y.get(key))));
                    }
                }
                let first = FIRST.iter().filter_map(|&k| x.get_key_value(k));
                let rest = x.iter().filter(|(key, _)| !FIRST.contains(&key.as_str()));
                for (key, va) in first.chain(rest) {
                    let at = path.len();
                    path.push('.');
                    path.push_str(key);
                    let found = match y.get(key) {
                        Some(vb) => walk(va, vb, path),
                        None => Some((short(va), "absent".into())),
                    };
                    if found.is_some() {
                        return found;
                    }
                    path.truncate(at);
                }
                let extra = y.iter().find(|(key, _)| !x.contains_key(*key))?;
                path.push('.');
                path.push_str(extra.0);
                Some(("absent".into(), short(extra.1)))
            }
            (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
                x.iter().zip(y).enumerate().find_map(|(i, (va, vb))| {
                    let at = path.len();
                    path.push_str(&format!("[{i}]"));
                    let found = walk(va, vb, path);
                    if found.is_none() {
                        path.truncate(at);
                    }
                    found
                })
            }
            // Lists of different lengths (another set of worlds or profiles): say so first.
            (Value::Array(x), Value::Array(y)) => {
                let items = |n: usize| format!("{n} item{}", if n == 1 { "" } else { "s" });
                Some((
                    format!("{} {}", items(x.len()), short(a)),
                    format!("{} {}", items(y.len()), short(b)),
                ))
            }
            _ => (a != b).then(|| (short(a), short(b))),
        }
    }
    let (Ok(a), Ok(b)) = (serde_json::to_value(here), serde_json::to_value(there)) else {
        return "the headers differ".into();
    };
    let mut path = "header".to_string();
    match walk(&a, &b, &mut path) {
        Some((mine, theirs)) => format!("{path}: {mine} here, {theirs} in {first}"),
        None => "the headers differ".into(),
    }
}

/// Check that parts form one complete sweep; return its header and every run in job order.
pub fn merge_runs<H: PartialEq + Serialize, R>(
    parts: Vec<(String, ShardPart<H, R>)>,
) -> Result<(H, Vec<R>), MergeError> {
    let Some((first_origin, first)) = parts.first() else {
        return Err(MergeError::NoParts);
    };
    let first_origin = first_origin.clone();
    let (count, total) = (first.shard.count, first.total_jobs);
    let first_shard = first.shard;
    // Keyed by K, not sized by N: N comes from the file, and a hand-edited count of billions
    // must be refused as missing shards, not allocated.
    let mut by_index: std::collections::BTreeMap<u32, usize> = std::collections::BTreeMap::new();
    for (i, (origin, p)) in parts.iter().enumerate() {
        if p.format != PART_FORMAT {
            return Err(MergeError::Format {
                origin: origin.clone(),
                found: p.format,
            });
        }
        if i > 0 && p.header != first.header {
            return Err(MergeError::Header {
                origin: origin.clone(),
                differs: header_difference(&p.header, &first.header, &first_origin),
                first: first_origin,
            });
        }
        if p.shard.count != count || p.shard.index >= count || p.total_jobs != total {
            return Err(MergeError::ShardCount {
                origin: origin.clone(),
                found: p.shard,
                first: first_origin,
                expected: first_shard,
            });
        }
        if let Some(&other) = by_index.get(&p.shard.index) {
            return Err(MergeError::Duplicate {
                origin: origin.clone(),
                shard: p.shard,
                other: parts[other].0.clone(),
            });
        }
        by_index.insert(p.shard.index, i);
        let expected = p.shard.len(total);
        let in_order = p.runs.iter().map(|r| r.job).eq(p.shard.jobs(total));
        if !in_order {
            return Err(MergeError::Runs {
                origin: origin.clone(),
                reason: format!(
                    "holds {} runs, but shard {} of {total} jobs is the {expected} jobs i with \
                     i mod {count} = {}, in order",
                    p.runs.len(),
                    p.shard,
                    p.shard.index
                ),
            });
        }
    }
    let n_missing = count - by_index.len() as u32;
    if n_missing > 0 {
        let missing = (0..count)
            .filter(|k| !by_index.contains_key(k))
            .take(MAX_LISTED_MISSING)
            .collect();
        return Err(MergeError::Missing {
            count,
            n_missing,
            missing,
        });
    }

    // Interleave the shards back into job order: job i is run i / N of shard i mod N.
    let mut header = None;
    let mut runs_of: Vec<std::vec::IntoIter<ShardRun<R>>> = Vec::with_capacity(count as usize);
    let mut parts: Vec<Option<ShardPart<H, R>>> = parts.into_iter().map(|(_, p)| Some(p)).collect();
    for &slot in by_index.values() {
        let p = parts[slot].take().expect("each part used once");
        header.get_or_insert(p.header);
        runs_of.push(p.runs.into_iter());
    }
    let mut runs = Vec::with_capacity(total as usize);
    for job in 0..total {
        let r = runs_of[(job % u64::from(count)) as usize]
            .next()
            .expect("checked: each shard holds its jobs");
        runs.push(r.summary);
    }
    Ok((header.expect("at least one part"), runs))
}

/// Run one shard of an idealised sweep ([`crate::sweep::run_sweep`]'s jobs with index
/// `i mod N = K`). `progress` is called once per finished run, from worker threads.
pub fn run_sweep_shard(
    config: &SweepConfig,
    shard: Shard,
    progress: &(dyn Fn() + Sync),
) -> Result<ShardPart<SweepResult, RunSummary>, TestbedError> {
    config.validate()?;
    let jobs = config.jobs();
    let total = jobs.len() as u64;
    let mine: Vec<u64> = shard.jobs(total).collect();
    let runs = map_in_order(mine.len(), |i| {
        let job = mine[i];
        let r = config.run_job(&jobs[job as usize]);
        progress();
        r.map(|summary| ShardRun { job, summary })
    })?;
    Ok(ShardPart {
        format: PART_FORMAT,
        shard,
        total_jobs: total,
        header: config.header(),
        runs,
    })
}

/// Run one shard of a physics sweep (see [`crate::physics_sweep`]).
pub fn run_physics_sweep_shard(
    config: &PhysicsSweepConfig,
    shard: Shard,
    progress: &(dyn Fn() + Sync),
) -> Result<ShardPart<PhysicsSweepHeader, PhysicsRunSummary>, PhysicsSweepError> {
    config.validate()?;
    let total = config.total_runs();
    let mine: Vec<u64> = shard.jobs(total).collect();
    let runs = map_in_order(mine.len(), |i| {
        let job = mine[i];
        let r = config.run_job(job);
        progress();
        r.map(|summary| ShardRun { job, summary })
    })?;
    Ok(ShardPart {
        format: PART_FORMAT,
        shard,
        total_jobs: total,
        header: config.header(),
        runs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_partition_the_jobs() {
        assert_eq!("2/5".parse::<Shard>().unwrap(), Shard::new(2, 5).unwrap());
        for bad in ["", "3", "5/5", "1/0", "-1/3", "a/b", "1/2/3"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert_eq!(Shard::new(2, 5).unwrap().to_string(), "2/5");
        // Every job in exactly one shard, and `len` agrees with `jobs`.
        for total in [0u64, 1, 7, 30, 31] {
            for n in 1..=8u32 {
                let mut seen = vec![0u32; total as usize];
                for k in 0..n {
                    let s = Shard::new(k, n).unwrap();
                    let jobs: Vec<u64> = s.jobs(total).collect();
                    assert_eq!(jobs.len() as u64, s.len(total));
                    for j in jobs {
                        assert!(s.contains(j));
                        seen[j as usize] += 1;
                    }
                }
                assert!(seen.iter().all(|&c| c == 1), "total {total}, n {n}");
            }
        }
    }

    fn part(k: u32, n: u32, total: u64, header: u8) -> (String, ShardPart<u8, u64>) {
        let shard = Shard::new(k, n).unwrap();
        (
            format!("part-{k}"),
            ShardPart {
                format: PART_FORMAT,
                shard,
                total_jobs: total,
                header,
                runs: shard
                    .jobs(total)
                    .map(|job| ShardRun {
                        job,
                        summary: job * 10,
                    })
                    .collect(),
            },
        )
    }

    #[test]
    fn merge_interleaves_and_checks() {
        let parts = vec![part(2, 3, 10, 7), part(0, 3, 10, 7), part(1, 3, 10, 7)];
        let (h, runs) = merge_runs(parts).unwrap();
        assert_eq!(h, 7);
        assert_eq!(runs, (0..10).map(|j| j * 10).collect::<Vec<_>>());

        let err = merge_runs(vec![part(0, 3, 10, 7), part(2, 3, 10, 7)]).unwrap_err();
        assert!(matches!(err, MergeError::Missing { ref missing, .. } if missing == &[1]));
        let err = merge_runs(vec![part(0, 2, 10, 7), part(0, 2, 10, 7)]).unwrap_err();
        assert!(matches!(err, MergeError::Duplicate { .. }), "{err}");
        let err = merge_runs(vec![part(0, 2, 10, 7), part(1, 2, 10, 8)]).unwrap_err();
        assert!(matches!(err, MergeError::Header { .. }), "{err}");
        assert!(
            err.to_string().ends_with("header: 8 here, 7 in part-0"),
            "{err}"
        );
        let err = merge_runs(vec![part(0, 2, 10, 7), part(1, 3, 10, 7)]).unwrap_err();
        assert!(matches!(err, MergeError::ShardCount { .. }), "{err}");
        let mut short = part(1, 2, 10, 7);
        short.1.runs.pop();
        let err = merge_runs(vec![part(0, 2, 10, 7), short]).unwrap_err();
        assert!(matches!(err, MergeError::Runs { .. }), "{err}");
        assert!(err.to_string().starts_with("part-1: "), "{err}");
    }
}
