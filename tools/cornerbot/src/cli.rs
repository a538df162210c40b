//! Command-line flags, mirrored one to one in structs (the first of ripgrep's two phases; each
//! command then validates them into the testbed's working objects).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

/// cornerbot: a testbed for sensing-limited mobile robots — wall following, corner maps and
/// evidential (Dempster-Shafer) loop closing after Beevers & Huang, ICRA 2005.
#[derive(Debug, Parser)]
// No bare `about`: it would print the package description ("a thin layer over the testbed
// crate") instead of this doc comment, which says what the program is for.
#[command(name = "cornerbot", version, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Regenerate the paper's Fig. 3: worlds × σ% × runs of the idealised traversal simulator
    /// (or, with --physics, scenarios × noise profiles × runs of the physics pipeline).
    Sweep(SweepArgs),
    /// One physics scenario under several noise profiles (and mapper variants, with
    /// --variant A,B), side by side.
    Compare(CompareArgs),
    /// Combine the part files of a sharded sweep or comparison (--shard K/N) into one table.
    Merge(MergeArgs),
    /// One idealised run with every mapper event, as JSON lines, and its belief chart (SVG).
    Trace(TraceArgs),
    /// Summarise a run log (MCAP): duration, channels with message counts and rates, metadata.
    Inspect(InspectArgs),
    /// Write a valid, indexed MCAP from the complete chunks of a truncated or damaged log.
    Recover(RecoverArgs),
    /// Run a scenario headless in physics: behaviours, mapper, scoring; writes map.svg,
    /// belief.svg, result.json and an MCAP log into an output folder.
    Run(RunArgs),
    /// Run behaviours and mapper again on a log's recorded frames and check they reproduce it; or,
    /// with --mapper, re-evaluate loop closing on the recorded corner events with other parameters.
    Replay(ReplayArgs),
    /// Drive the real board (or a virtual one) over a serial port: the same behaviours, mapper
    /// and MCAP recording as `run`. Ctrl-C (or SIGTERM, SIGHUP) stops the motors before closing.
    Board(BoardArgs),
    /// Serve a scenario's physics simulation behind the board's serial protocol on a
    /// pseudo-terminal; `cornerbot board --port PATH` (or any host) can drive it.
    VirtualBoard(VirtualBoardArgs),
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario file (e.g. scenarios/physics/corridor.ron), or a bundled scenario's name
    /// (corridor, w1-room, …).
    pub scenario: PathBuf,
    /// Override the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override the scenario's noise profile: ideal, paper[:SIGMA%], hard-floor, carpet.
    #[arg(long)]
    pub noise: Option<String>,
    /// Change mapper settings over the scenario's `mapper: (…)` section, KEY=VALUE
    /// (repeatable), as for `replay --mapper`: beta=0.999, alpha, r_star (fixes r*), variant=NAME,
    /// max_frame, nth_lap.window, … The error model (odometry.*) stays derived from the noise
    /// unless the scenario file gives `odometry`.
    #[arg(long = "mapper", value_name = "KEY=VALUE")]
    pub mapper: Vec<String>,
    /// Output folder. Default: out/run-SCENARIO-seedN (with -NOISE after it with --noise, and
    /// -KEY=VALUE for each --mapper, sorted by key, each value as the run holds it: equal
    /// settings name one folder, `beta=0.9990` and `beta=0.999` both `-beta=0.999`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the MCAP log here instead of OUT/run.mcap. It may replace an earlier MCAP log, never
    /// another file nor the run's own inputs or outputs.
    #[arg(long, conflicts_with = "no_log")]
    pub log: Option<PathBuf>,
    /// Do not record an MCAP log.
    #[arg(long)]
    pub no_log: bool,
    /// Compress the log's chunks: none, lz4 (~3.5× smaller, a little more work for the writer
    /// thread) or zstd (about as small, but its encoder is slow: a simulated run waits for it,
    /// several times longer; the board's real time keeps up). Foxglove and the `mcap` tools
    /// read all three.
    #[arg(long, value_enum, default_value_t = LogCompression::None, conflicts_with = "no_log")]
    pub log_compression: LogCompression,
    /// Print the full result as JSON on standard output.
    #[arg(long)]
    pub json: bool,
    /// Accepted as by the table commands, so a script can pass `-q` to every command (a
    /// single run shows no progress bar).
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The log file (MCAP) of a run.
    pub log: PathBuf,
    /// Re-evaluate loop closing with mapper parameters changed, KEY=VALUE (repeatable):
    /// alpha, beta, r_star, eta=paper|renormalised, dof=n|n-minus-1, bpa=mass-conserving|printed, variant=NAME (paper, renormalised, n-minus-1, renormalised-n-minus-1, printed-bpa, printed-bpa-n-minus-1), max_frame, …
    #[arg(long = "mapper", value_name = "KEY=VALUE")]
    pub mapper: Vec<String>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Also draw the belief in each hypothesis against the measurement number (as `run`'s
    /// belief.svg) into this SVG file: of the re-evaluation with --mapper, else of the
    /// recorded corner events with the recorded parameters.
    #[arg(long, value_name = "SVG")]
    pub svg: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct BoardArgs {
    /// Serial port of the board (e.g. /dev/ttyUSB0, or the path `cornerbot virtual-board` prints).
    #[arg(long)]
    pub port: String,
    /// Robot description; a relative path is looked for here and in the folders above, as a
    /// scenario's `robot` is.
    #[arg(long, default_value = "assets/robots/paper.ron")]
    pub robot: PathBuf,
    /// Baud rate.
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// Which side the followed wall is on: left or right.
    #[arg(long, default_value = "right")]
    pub side: String,
    /// The mapper's odometry error model, σ% of each length and turn.
    #[arg(long, default_value_t = 10.0)]
    pub sigma: f64,
    /// Change mapper settings, KEY=VALUE (repeatable), as for `replay --mapper`: beta=0.999,
    /// r_star, variant=NAME, odometry.sigma_turn (over the model of --sigma), …
    #[arg(long = "mapper", value_name = "KEY=VALUE")]
    pub mapper: Vec<String>,
    /// Stop after this many seconds of board time.
    #[arg(long)]
    pub max_time: Option<f64>,
    /// Output folder. Default: out/board.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the MCAP log here instead of OUT/board.mcap (if that exists, the first free
    /// OUT/board-N.mcap). An existing file is never replaced.
    #[arg(long, conflicts_with = "no_log")]
    pub log: Option<PathBuf>,
    /// Do not record an MCAP log.
    #[arg(long)]
    pub no_log: bool,
    /// Compress the log's chunks: none, lz4 (~3.5× smaller, a little more work for the writer
    /// thread) or zstd (about as small, but its encoder is slow: a simulated run waits for it,
    /// several times longer; the board's real time keeps up). Foxglove and the `mcap` tools
    /// read all three.
    #[arg(long, value_enum, default_value_t = LogCompression::None, conflicts_with = "no_log")]
    pub log_compression: LogCompression,
}

/// A log's chunk compression, as the command line names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LogCompression {
    /// Uncompressed chunks.
    None,
    /// LZ4 frames.
    Lz4,
    /// Zstandard frames.
    Zstd,
}

impl From<LogCompression> for testbed::runlog::Compression {
    fn from(c: LogCompression) -> Self {
        match c {
            LogCompression::None => Self::None,
            LogCompression::Lz4 => Self::Lz4,
            LogCompression::Zstd => Self::Zstd,
        }
    }
}

#[derive(Debug, Args)]
pub struct VirtualBoardArgs {
    /// The scenario file (scenarios/physics/…), or a bundled scenario's name (corridor,
    /// w2-l-room, …).
    pub scenario: PathBuf,
    /// Run the board's clock on simulated time, as fast as the host answers each frame, instead
    /// of a real 50 Hz board.
    #[arg(long)]
    pub lock_step: bool,
    /// Stop after this many wall-clock seconds.
    #[arg(long)]
    pub time_limit: Option<f64>,
    /// Stop when the host has been gone this many seconds (0: serve until Ctrl-C).
    #[arg(long, default_value_t = 5.0)]
    pub host_gone: f64,
    /// Also make this symlink point at the pseudo-terminal (a stable device name). An existing
    /// symlink is replaced unless its pseudo-terminal is still open (another virtual board's);
    /// any other existing file is refused.
    #[arg(long)]
    pub link: Option<PathBuf>,
    /// Override the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Print the final report as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct InspectArgs {
    /// The log file.
    pub log: PathBuf,
    /// Print the summary as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct RecoverArgs {
    /// The damaged log.
    pub log: PathBuf,
    /// Where to write the recovered log. Default: LOG with `.recovered.mcap` in place of `.mcap`
    /// (`run.1.mcap` → `run.1.recovered.mcap`), or after its name if it does not end in `.mcap`.
    /// It may replace an MCAP file other than LOG, never another file.
    #[arg(long, short)]
    pub output: Option<PathBuf>,
    /// The recovered log's chunk compression [default: the input's, when all its complete
    /// chunks use one; else none].
    #[arg(long, value_enum)]
    pub compression: Option<LogCompression>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// World files, folders of them, or bundled world names (w1, w7-comb, …) [default:
    /// scenarios/paper]. With --physics: scenario files, folders, or bundled scenario names
    /// [default: scenarios/physics/w*.ron].
    pub worlds: Vec<PathBuf>,
    /// Odometry error levels σ% (percent of each measured length, each in (0, 1000]), comma
    /// separated. With --physics, 0 too: no odometry noise (as paper:0, the ideal profile's
    /// physics and error model).
    /// With --physics and --noise, give σ% in the profile names (paper:<σ%>) instead.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "4,6,8,10,12,14,16",
        conflicts_with = "noise"
    )]
    pub sigma: Vec<f64>,
    /// Runs per cell (world × σ%), at least 1; at most 10,000,000 runs in all.
    #[arg(long, default_value_t = 10)]
    pub runs: u32,
    /// Sweep seed: every run's seed is derived from it, the world name, σ% and the run number.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Mapper variants to run side by side: paper, renormalised, n-minus-1,
    /// renormalised-n-minus-1, printed-bpa, printed-bpa-n-minus-1 (comma separated) [default:
    /// paper]. With --physics, over each scenario's `mapper` section: two or more run the
    /// whole table once each, with the same seeds.
    #[arg(long, value_delimiter = ',')]
    pub variant: Vec<String>,
    /// Laps after which a run with nothing accepted ends (undecided or correct never made), 1 to
    /// 1000 [default: 10; with --physics: each scenario's own limit].
    #[arg(long)]
    pub max_laps: Option<u32>,
    /// The mapper and error-model settings of idealised runs.
    #[command(flatten)]
    pub model: IdealModelArgs,
    /// Confidence level α of the hypothesis regions [default: 0.99; with --physics: each
    /// scenario's].
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Run the table through the physics pipeline (rapier2d robot → behaviours → mapper): rows
    /// are noise profiles, columns physics scenarios.
    #[arg(long)]
    pub physics: bool,
    /// With --physics: the noise profiles (rows), comma separated: ideal, paper, paper:<σ%>
    /// (σ% from 0, no odometry noise, to 1000), hard-floor, carpet, or own (each scenario file's
    /// own noise, e.g. a Custom one) [default: paper:σ for each --sigma].
    #[arg(long, value_delimiter = ',', requires = "physics")]
    pub noise: Option<Vec<String>>,
    /// Write one CSV row per cell to this file (with --physics: every statistic of the cell;
    /// columns in the README's "File formats"). Not with --shard.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Output, sharding, threads and progress.
    #[command(flatten)]
    pub batch: BatchArgs,
    /// With --physics: a log of every run.
    #[command(flatten)]
    pub logs: LogDirArgs,
}

/// Recording every run of a physics sweep or comparison.
#[derive(Debug, Args)]
pub struct LogDirArgs {
    /// Record every run to its own MCAP log in this folder (made if missing), as `run` records
    /// one: DIR/SCENARIO_NOISE_runNN.mcap (`:` and other characters a file name should not hold
    /// become `-`). Each replays, and `replay LOG --mapper …` scores its re-evaluation, so a β
    /// study can use every run of the sweep. About 40 kB per simulated second each (a quarter
    /// with --log-compression lz4). With --shard, the shard's runs
    #[arg(long, value_name = "DIR")]
    pub log_dir: Option<PathBuf>,
    /// Compress those logs' chunks: none, lz4 or zstd (as for `run`)
    #[arg(long, value_enum, default_value_t = LogCompression::None, requires = "log_dir")]
    pub log_compression: LogCompression,
}

/// Flags every batch command (sweeps, comparisons) shares.
#[derive(Debug, Args)]
pub struct BatchArgs {
    /// Run only shard K of N (0 <= K < N): the jobs whose index i has i mod N = K. Writes a part
    /// file (--json) for `cornerbot merge`.
    // A value starting with `-` is still the value: `-1/4` is refused as a shard, not taken for
    // an unknown flag with a tip (`-- -1`) that would make it a world name.
    #[arg(long, value_name = "K/N", allow_hyphen_values = true)]
    pub shard: Option<testbed::shard::Shard>,
    /// Write the full result as JSON to this file ("-": standard output, instead of the table).
    /// With --shard: the part file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Also draw the table as a picture in this SVG file: each cell coloured by its share of
    /// correct closings, with its counts and a bar of its four outcomes. Not with --shard
    /// (`cornerbot merge --svg` draws the merged table).
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// A physics scenario file or a bundled scenario name (w1, w5-corridor-loop, corridor, …).
    pub scenario: PathBuf,
    /// Noise profiles, comma separated: ideal, paper, paper:<σ%>, hard-floor, carpet, or own
    /// (the scenario file's own noise).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "ideal,paper,hard-floor,carpet"
    )]
    pub noise: Vec<String>,
    /// Runs per profile, at least 1; at most 10,000,000 runs in all.
    #[arg(long, default_value_t = 10)]
    pub runs: u32,
    /// Seed: every run's seed is derived from it, the scenario name, the profile and the run.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Laps after which a run with nothing accepted ends, 1 to 1000 [default: the scenario's].
    #[arg(long)]
    pub max_laps: Option<u32>,
    /// Change mapper settings over the scenario's `mapper: (…)` section, KEY=VALUE
    /// (repeatable), as for `run --mapper`.
    #[arg(long = "mapper", value_name = "KEY=VALUE")]
    pub mapper: Vec<String>,
    /// Mapper variants to run side by side (comma separated or repeated): paper, renormalised,
    /// n-minus-1, renormalised-n-minus-1, printed-bpa, printed-bpa-n-minus-1, over the
    /// scenario's `mapper` section. Two or more run every profile once each, on the same seeds
    /// (--mapper may then not set eta, dof or bpa); one is --mapper variant=NAME.
    #[arg(long, value_delimiter = ',')]
    pub variant: Vec<String>,
    /// Write one CSV row per profile (per variant and profile with several --variant) to this
    /// file: every statistic of its runs (columns in the README's "File formats"). Not with
    /// --shard.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Output, sharding, threads and progress.
    #[command(flatten)]
    pub batch: BatchArgs,
    /// A log of every run.
    #[command(flatten)]
    pub logs: LogDirArgs,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The part files written by `--shard K/N --json FILE`, one per shard, in any order.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// Write the merged result as JSON to this file ("-": standard output, instead of the
    /// table). It equals the JSON of the unsharded run.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write one CSV row per cell (for a comparison: per profile) to this file, as the unsharded command does.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Also draw the merged table as a picture in this SVG file (as `sweep --svg`).
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Accepted as by the other table commands (merging shows no progress bar), so a script
    /// can pass `-q` to every command.
    #[arg(long, short)]
    pub quiet: bool,
}

/// `trace --mapper`'s help: the flag is shared with `sweep` (whose help speaks of `--alpha` and
/// `--physics`, which `trace` has not).
const TRACE_MAPPER_HELP: &str = "Other mapper settings, KEY=VALUE (repeatable), as for \
    `replay --mapper`: e.g. max_frame=4, nth_lap.window=2 with nth_lap.min_count=2, alpha=0.95; \
    applied together. The error model, r* and the variant's η, dof and b.p.a. reading come from \
    --sigma, --turn-scale, --r-star and --variant, so those keys are refused, as is beta when \
    --beta is given too";

/// Settings shared by the idealised `sweep` and `trace` (`trace` words the help of --beta and
/// --mapper for itself: see [`TraceArgs`]).
#[derive(Debug, Args)]
pub struct IdealModelArgs {
    /// Acceptance threshold β on Bel({H}) [default: 0.99; with `sweep --physics`: each
    /// scenario's].
    #[arg(long)]
    pub beta: Option<f64>,
    /// Radius r* of eq. 6 in metres, or "auto": half the distance from the start corner to the
    /// nearest other corner of its kind ("auto:F" for the fraction F of that distance).
    #[arg(long, default_value = "auto")]
    pub r_star: String,
    /// Turn error as a multiple of σ%: σ_θ = SCALE · σ% · |turn| (simulator and mapper alike).
    /// 0 models length errors only, as in the caption of Fig. 3.
    #[arg(long, default_value_t = 1.0)]
    pub turn_scale: f64,
    /// Other mapper settings, KEY=VALUE (repeatable), as for `replay --mapper`: e.g.
    /// max_frame=4, nth_lap.window=2 with nth_lap.min_count=2, alpha=0.95; applied together. The
    /// error model, r* and the variant's η, dof and b.p.a. reading come from --sigma,
    /// --turn-scale, --r-star and --variant, so those keys are refused, as is a key also given by
    /// its own flag (--beta; on `sweep` also --alpha). With `sweep --physics` they apply over each
    /// scenario's `mapper` section as for `run --mapper` (r_star fixes r*; odometry.* only where
    /// the file gives `odometry`).
    #[arg(long = "mapper", value_name = "KEY=VALUE")]
    pub mapper: Vec<String>,
}

// The shared --beta and --mapper help speaks of `sweep` (`--physics`, `--alpha`): `trace` says
// what holds for it instead, and `sweep --help` stays as it was.
#[derive(Debug, Args)]
#[command(
    mut_arg("beta", |a| a.help("Acceptance threshold β on Bel({H}) [default: 0.99]")),
    mut_arg("mapper", |a| a.help(TRACE_MAPPER_HELP)),
)]
pub struct TraceArgs {
    /// A world file or a bundled world name (w1, w7-comb, …).
    pub world: PathBuf,
    /// Odometry error σ% of the run, in (0, 1000].
    #[arg(long, default_value_t = 8.0)]
    pub sigma: f64,
    /// Run seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Mapper variant: paper, renormalised, n-minus-1, renormalised-n-minus-1, printed-bpa, printed-bpa-n-minus-1.
    #[arg(long, default_value = "paper")]
    pub variant: String,
    /// Laps after which the run ends if nothing is accepted (1 to 1000).
    #[arg(long, default_value_t = 10)]
    pub max_laps: u32,
    /// The mapper and error-model settings.
    #[command(flatten)]
    pub model: IdealModelArgs,
    /// Write the JSON-lines trace to this file ("-" for standard output).
    /// Default: OUT/trace.jsonl.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the belief chart to this file. Default: OUT/belief.svg.
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Output folder. Default: out/trace-WORLD-sigmaS-seedN.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Parse an `--r-star` value.
pub fn parse_r_star(s: &str) -> Result<testbed::sweep::RStar, String> {
    if s == "auto" {
        return Ok(testbed::sweep::RStar::default());
    }
    if let Some(f) = s.strip_prefix("auto:") {
        return match f.parse::<f64>() {
            Ok(fraction) if fraction > 0.0 && fraction <= 1.0 => {
                Ok(testbed::sweep::RStar::FromWorld { fraction })
            }
            _ => Err(format!("--r-star auto:F: F must be in (0, 1], got {f:?}")),
        };
    }
    match s.parse::<f64>() {
        Ok(r) if r > 0.0 && r.is_finite() => Ok(testbed::sweep::RStar::Fixed(r)),
        _ => Err(format!(
            "--r-star: expected a positive number of metres or \"auto\", got {s:?}"
        )),
    }
}
