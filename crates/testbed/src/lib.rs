//! `testbed` — the glue of cornerbot: scenario files and runs, scoring against ground truth,
//! sweeps and comparisons. The command-line program is a thin layer over this crate; everything it
//! prints is a typed, serialisable value produced here.
//!
//! - [`ideal_run`]: one run of the paper's simulated experiment (idealised traversal → mapper).
//! - [`sweep`]: the Fig. 3 experiment — worlds × σ% × runs × variants, in parallel, deterministic.
//! - [`physics_sweep`]: the Fig. 3 table through the physics pipeline (noise profiles × scenarios).
//! - [`compare`]: one scenario under several noise profiles, side by side.
//! - [`sweep_log`]: every run of a physics sweep or comparison recorded to its own log.
//! - [`shard`]: sweeps split for a batch scheduler (`--shard K/N`) and merged back.
//! - [`parallel`]: the parallel map they run on, its results and its first error in job order.
//! - [`report`]: the Fig. 3 table (markdown) and CSV; [`grid_svg`]: the same table as a picture.
//! - [`trace`]: one run with every mapper event (JSON lines) and its belief chart.
//! - [`scenario`]: scenario files (RON), validated into a [`scenario::Scenario`].
//! - [`robot_run`]: the run loop over any `hal::Robot` (frames → behaviours → mapper), with an
//!   observer hook; [`scored_run`] adds ground-truth scoring for any back end that knows its
//!   truth (`hal::GroundTruth`); [`physics_run`] is that with the rapier2d back end;
//!   [`world_check`]: what a scenario's world asks of the physics robot that it cannot do
//!   (corners outside the angles its behaviours detect, a lap longer than the time limit).
//! - [`record`] / [`replay`]: runs recorded to MCAP, replayed and re-evaluated;
//!   [`corner_truth`]: the matching of a simulated run's corners to true corners that its log
//!   keeps, so that a re-evaluation scores its own decision.
//! - [`virtual_board`]: the physics simulation behind the board protocol on a pseudo-terminal.
//! - [`map_svg`] / [`plot`]: pictures of runs (map.svg, belief.svg).
//!
//! Outside this workspace the crate is `cornerbot_testbed` (its dependencies are re-exported:
//! `cornerbot_testbed::hal`, `…::behaviors`, `…::mapper`, `…::world`). To drive the behaviours
//! and the mapper from a robot of one's own, implement `hal::Robot` and call
//! [`robot_run::run_robot`] (its module docs); if it knows where it truly is, implement
//! `hal::GroundTruth` too and call [`scored_run::run_scored`] to have the run scored against its
//! world (example: `cargo run --release -p cornerbot-testbed --example scripted_robot`); to record
//! it, pass a [`record::RunRecorder`] made with [`record::RecordSetup::for_robot_spec`] as the
//! observer, and [`replay::replay_log`] replays the log.
//!
//! Every entry point returns a typed result (`Serialize`; all but the replay reports also
//! `Deserialize`) and a typed error. One physics run of a scenario given in code (a file holds the same RON; the default
//! robot, `assets/robots/paper.ron`, is looked for from `base_dir` up, so name the file with
//! `robot: "…"` outside the checkout):
//!
//! ```
//! use cornerbot_testbed::physics_run::{run_physics, PhysicsRunParams};
//! use cornerbot_testbed::scenario::Scenario;
//! use cornerbot_testbed::Outcome;
//!
//! let text = r#"Scenario(
//!     world: Inline(World(
//!         name: "room",
//!         boundary: [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0)],
//!     )),
//!     noise: HardFloor,
//!     seed: 1,
//!     limits: (max_time_s: 400.0, max_laps: 4),
//! )"#;
//! let scenario = Scenario::from_ron_str(text, "room.ron", std::path::Path::new(".")).unwrap();
//! let run = run_physics(&scenario, &PhysicsRunParams::default()).unwrap();
//! assert_eq!(run.outcome, Outcome::Correct); // the accepted vertex is v_0's corner
//! assert_eq!(run.accepted.map(|a| a.vertex), Some(4)); // v_4 = v_0: one lap of four corners
//! assert_eq!(run.detection.missed, 0);
//! ```
//!
//! A Fig. 3 sweep from code: [`sweep::SweepConfig::fig3`].
#![warn(missing_docs)]

pub mod compare;
pub mod corner_truth;
pub mod grid_svg;
pub mod ideal_run;
pub mod map_svg;
pub mod mapper_overrides;
pub mod outcome;
pub mod parallel;
pub mod physics_run;
pub mod physics_sweep;
pub mod plot;
pub mod record;
pub mod replay;
pub mod report;
pub mod robot_run;
pub mod scenario;
pub mod scored_run;
pub mod seed;
pub mod shard;
pub mod sweep;
pub mod sweep_log;
pub mod trace;
pub mod variant;
pub mod virtual_board;
pub mod world_check;
pub mod world_files;

use std::path::PathBuf;

pub use mapper::MapperParams;
pub use outcome::{Outcome, OutcomeCounts};
/// Run logs (MCAP), re-exported for the command line.
pub use runlog;
pub use variant::Variant;
/// The crates a run is built from, re-exported so the command line needs only this one.
pub use {behaviors, firmware_bridge, hal, mapper, sim, world};

/// Errors of the testbed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TestbedError {
    /// A world file is malformed or invalid.
    #[error(transparent)]
    World(#[from] world::WorldError),
    /// Mapper parameters are invalid.
    #[error("mapper parameters: {0}")]
    Params(mapper::ParamError),
    /// The mapper refused an input event (an internal error: simulators emit valid events).
    #[error("mapper refused an event: {0}")]
    Observe(mapper::ObserveError),
    /// A sweep was asked to do nothing.
    #[error("nothing to sweep: {0}")]
    EmptySweep(&'static str),
    /// A run given a lap limit of 0 laps, which would end before its first corner (and score
    /// "correct never made" for it).
    #[error("a lap limit of 0 laps: the run would end before its first corner")]
    NoLaps,
    /// More runs in all than [`sweep::MAX_TOTAL_RUNS`].
    #[error("{0} runs in all, more than the limit of {limit} runs a sweep", limit = sweep::MAX_TOTAL_RUNS)]
    TooManyRuns(u64),
    /// Two worlds of a sweep share a name (names are part of every run seed and label the
    /// columns, so the two would be indistinguishable).
    #[error("two worlds are named `{0}`; world names must differ")]
    DuplicateWorld(String),
    /// A variant given twice (`n-minus-1,n-minus-one` spell one): its table and totals would
    /// be counted as the other's, each total over both.
    #[error("the variant `{0}` is given twice")]
    DuplicateVariant(Variant),
    /// A σ% given twice (its row would repeat the other's runs, counted twice in the totals).
    #[error("σ% {0} is given twice")]
    DuplicateSigma(f64),
    /// A σ% that is not a finite number > 0.
    #[error("σ% must be a finite number > 0, got {0}")]
    BadSigma(f64),
    /// A world or scenario path that exists but is neither a file nor a folder (a pipe, a
    /// device, a socket).
    #[error("{}: {kind}, not a regular file: give a world or scenario file, a folder of them or a bundled name", hal::source::shown(.path))]
    NotAFile {
        /// The path given.
        path: PathBuf,
        /// What it is instead.
        kind: &'static str,
    },
    /// A folder given as worlds holds no `.ron` file.
    #[error("{}: no .ron world files in this folder", hal::source::shown(.0))]
    NoWorlds(PathBuf),
    /// A folder given holds only files of kinds the command does not take.
    #[error("{}: {}", hal::source::shown(.dir), if *.skipped == 1 {
        format!("the one .ron file in this folder is {kinds}, not {want}")
    } else {
        format!("none of the {skipped} .ron files in this folder is {want} (they are {kinds})")
    })]
    OnlyOtherKinds {
        /// The folder.
        dir: PathBuf,
        /// The kind wanted, in words (`a scenario file`).
        want: &'static str,
        /// How many files it holds, all of other kinds.
        skipped: usize,
        /// Their kinds, in words (`world files and robot descriptions`; for one file
        /// `a world file`).
        kinds: String,
    },
    /// Neither a file nor a bundled world (or scenario) name.
    #[error("{}: no such file, and nothing of that name bundled in {}{hint}", hal::source::shown(.name), hal::source::shown(.bundled))]
    WorldNotFound {
        /// What was asked for.
        name: PathBuf,
        /// Where bundled worlds were looked for.
        bundled: PathBuf,
        /// The way out, starting with its separator, or empty: the file the name probably
        /// meant, and the bundled names there are.
        hint: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", hal::source::shown(.path))]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}
