//! Command-line flags, mirrored one to one in structs (the first of ripgrep's two phases; each
//! command then validates them into the testbed's working objects).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// cornerbot: a testbed for sensing-limited mobile robots — wall following, corner maps and
/// evidential (Dempster-Shafer) loop closing after Beevers & Huang, ICRA 2005.
#[derive(Debug, Parser)]
#[command(name = "cornerbot", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Regenerate the paper's Fig. 3: worlds × σ% × runs of the idealised traversal simulator.
    Sweep(SweepArgs),
    /// One idealised run with every mapper event, as JSON lines, and its belief chart (SVG).
    Trace(TraceArgs),
    /// Summarise a run log (MCAP): duration, channels with message counts and rates, metadata.
    Inspect(InspectArgs),
    /// Write a valid, indexed MCAP from the complete chunks of a truncated or damaged log.
    Recover(RecoverArgs),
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
    /// Where to write the recovered log. Default: LOG with `.recovered.mcap` in place of `.mcap`.
    #[arg(long, short)]
    pub output: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// World files, folders of them, or bundled world names (w1, w7-comb, …).
    #[arg(default_value = testbed::world_files::PAPER_WORLDS)]
    pub worlds: Vec<PathBuf>,
    /// Odometry error levels σ% (percent of each measured length), comma separated.
    #[arg(long, value_delimiter = ',', default_value = "4,6,8,10,12,14,16")]
    pub sigma: Vec<f64>,
    /// Runs per cell (world × σ%).
    #[arg(long, default_value_t = 10)]
    pub runs: u32,
    /// Sweep seed: every run's seed is derived from it, the world name, σ% and the run number.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Mapper variants to run side by side: paper, renormalised, n-minus-1,
    /// renormalised-n-minus-1 (comma separated).
    #[arg(long, value_delimiter = ',', default_value = "paper")]
    pub variant: Vec<String>,
    /// Laps after which a run with nothing accepted ends (undecided or correct never made).
    #[arg(long, default_value_t = 10)]
    pub max_laps: u32,
    /// Acceptance threshold β on Bel({H}).
    #[arg(long)]
    pub beta: Option<f64>,
    /// Confidence level α of the hypothesis regions.
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Radius r* of eq. 6 in metres, or "auto": half the distance from the start corner to the
    /// nearest other corner of its kind ("auto:F" for the fraction F of that distance).
    #[arg(long, default_value = "auto")]
    pub r_star: String,
    /// Turn error as a multiple of σ%: σ_θ = SCALE · σ% · |turn| (simulator and mapper alike).
    /// 0 models length errors only, as in the caption of Fig. 3.
    #[arg(long, default_value_t = 1.0)]
    pub turn_scale: f64,
    /// Write the full result as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write one CSV row per cell to this file.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct TraceArgs {
    /// A world file or a bundled world name (w1, w7-comb, …).
    pub world: PathBuf,
    /// Odometry error σ% of the run.
    #[arg(long, default_value_t = 8.0)]
    pub sigma: f64,
    /// Run seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Mapper variant.
    #[arg(long, default_value = "paper")]
    pub variant: String,
    /// Laps after which the run ends if nothing is accepted.
    #[arg(long, default_value_t = 10)]
    pub max_laps: u32,
    /// Acceptance threshold β.
    #[arg(long)]
    pub beta: Option<f64>,
    /// Radius r* of eq. 6 in metres, or "auto" (see `sweep --help`).
    #[arg(long, default_value = "auto")]
    pub r_star: String,
    /// Turn error as a multiple of σ%: σ_θ = SCALE · σ% · |turn| (simulator and mapper alike).
    /// 0 models length errors only, as in the caption of Fig. 3.
    #[arg(long, default_value_t = 1.0)]
    pub turn_scale: f64,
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
