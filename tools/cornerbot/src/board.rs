//! `cornerbot board --port PORT`: the robot's software on the real ATmega64 board (or a virtual
//! one) — behaviours, mapper and MCAP recording as in `run`, no ground truth. Ctrl-C ends the run,
//! finishes the log and sends the board a stop command before the port is closed.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use testbed::behaviors::{BehaviorParams, Side};
use testbed::firmware_bridge::{BoardConfig, BoardRobot, BridgeError, LinkStats};
use testbed::hal::source::shown;
use testbed::hal::{ErrorType, MotorCommand, Robot, RobotSpec, SensorFrame};
use testbed::mapper::OdometryModel;
use testbed::record::{RecordSetup, RunRecorder};
use testbed::robot_run::{run_robot, RobotRunParams};
use testbed::MapperParams;

use crate::cli::BoardArgs;
use crate::observer::CliObserver;

/// How long a run waits through sensor-frame timeouts before it ends: long enough for a board that
/// reboots (brown-out, watchdog reset) and for the bridge to declare the link down and reconnect
/// (PROTOCOL.md §6.3: 500 ms, then 2000 ms), which ends the wait sooner with its own error.
const SILENCE_LIMIT: Duration = Duration::from_secs(3);

/// The board as the run sees it: a sensor-frame timeout is waited through (the bridge meanwhile
/// detects a dead link, reconnects, and keeps a restarted board's time continuous) until
/// [`SILENCE_LIMIT`] passes without a frame.
struct Patient {
    board: BoardRobot,
    silent_since: Option<Instant>,
}

impl ErrorType for Patient {
    type Error = BridgeError;
}

impl Robot for Patient {
    fn next_frame(&mut self) -> Result<SensorFrame, BridgeError> {
        loop {
            match self.board.next_frame() {
                Ok(frame) => {
                    self.silent_since = None;
                    return Ok(frame);
                }
                Err(BridgeError::Timeout { port, .. }) => {
                    let since = *self.silent_since.get_or_insert_with(Instant::now);
                    if since.elapsed() >= SILENCE_LIMIT {
                        return Err(BridgeError::Timeout {
                            port,
                            waited_ms: since.elapsed().as_millis() as u64,
                        });
                    }
                }
                Err(e) => return Err(e),
            }
        }
    }

    fn apply(&mut self, command: &MotorCommand) -> Result<(), BridgeError> {
        self.board.apply(command)
    }
}

/// The link counters a user needs to tell a silent board from one whose frames are all rejected.
fn link_summary(stats: &LinkStats) -> String {
    format!(
        "link: {} frames accepted, {} CRC-rejected, {} missed, {} malformed, {} reconnects, {} board resets",
        stats.frames_accepted,
        stats.crc_rejected,
        stats.frames_missed,
        stats.malformed,
        stats.reconnects,
        stats.board_resets
    )
}

/// The robot description `--robot` names, found as a scenario's `robot` is: here, or in a
/// folder above (so `board` works from anywhere inside a checkout). The default, not found that
/// way (a folder outside the checkout), is the checkout's own, as a bundled scenario name is
/// found from any folder; any other path found nowhere is an error that lists where it looked.
fn find_robot(given: &Path) -> Result<PathBuf> {
    let tried = match testbed::scenario::resolve(Path::new(""), given) {
        Ok(found) => return Ok(found),
        Err(tried) => tried,
    };
    if given.is_dir() {
        bail!(
            "--robot {}: a folder, not a robot description; give its file, e.g. --robot {}",
            shown(&given),
            testbed::scenario::DEFAULT_ROBOT
        );
    }
    let default = Path::new(testbed::scenario::DEFAULT_ROBOT);
    let bundled = default
        .parent()
        .and_then(|dir| dir.to_str())
        .zip(default.file_name())
        .map(|(dir, file)| testbed::world_files::bundled(dir).join(file));
    if given == default {
        if let Some(bundled) = bundled.as_ref().filter(|p| p.is_file()) {
            return Ok(bundled.clone());
        }
    }
    let shown_all = |p: Option<&PathBuf>| p.map(|p| shown(p).to_string()).unwrap_or_default();
    let example = bundled
        .filter(|p| p.is_file())
        .map(|p| format!(", e.g. --robot {}", shown(&p)))
        .unwrap_or_default();
    bail!(
        "--robot {}: no such file (looked in {} place(s), from {} up to {}); give the robot \
         description's path{example}",
        shown(&given),
        tried.len(),
        shown_all(tried.first()),
        shown_all(tried.last()),
    )
}

pub fn run(args: BoardArgs) -> Result<()> {
    if args.port.trim().is_empty() {
        bail!("--port: empty; give the board's serial port, e.g. /dev/ttyUSB0");
    }
    let robot_file = find_robot(&args.robot)?;
    let spec = load_robot(&robot_file)?;
    let side = match args.side.as_str() {
        "left" => Side::Left,
        "right" => Side::Right,
        other => bail!("--side: expected left or right, got {other:?}"),
    };
    let behavior = BehaviorParams {
        side,
        ..BehaviorParams::default()
    };
    behavior.check_for_robot(&spec).with_context(|| {
        format!(
            "--robot {}: the default behaviour settings do not suit this robot",
            shown(&robot_file)
        )
    })?;
    // Settings that load but run poorly on this robot, said before the board is connected.
    for w in behavior.robot_warnings(&spec) {
        eprintln!("warning: --robot {}: {w}", shown(&robot_file));
    }
    let mut mapper = MapperParams {
        odometry: OdometryModel::paper(args.sigma),
        ..MapperParams::default()
    };
    // Checked as `run_robot` would, but before the board is connected to and a log made (a run
    // refused then leaves an empty recording, and the next run's log at board-2.mcap); and
    // before --mapper, which would otherwise be named for a bad --sigma.
    mapper
        .validate()
        .map_err(|e| anyhow::anyhow!("--sigma {}: {e}", args.sigma))?;
    if !args.mapper.is_empty() {
        // Over the error model of --sigma (a board has no world to derive r* from either).
        mapper = testbed::replay::apply_overrides(&mapper, &args.mapper)?;
    }
    let params = RobotRunParams {
        behavior,
        mapper,
        max_time_s: args.max_time,
        ..RobotRunParams::default()
    };
    // As for --sigma above.
    if let Some(t) = args.max_time.filter(|t| !(t.is_finite() && *t > 0.0)) {
        bail!("--max-time {t}: must be a positive number of seconds");
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/board"));
    let log = match (&args.log, args.no_log) {
        (_, true) => None,
        (Some(path), false) => {
            // A board run cannot be repeated: an earlier recording is never replaced.
            if path.symlink_metadata().is_ok() {
                bail!(
                    "--log {}: the file exists; refusing to replace it (a board run cannot be \
                     recorded again): choose another --log",
                    shown(&path)
                );
            }
            Some(path.clone())
        }
        (None, false) => Some(fresh_log_path(&out)),
    };
    // Before the port is opened: a command line or a file name the log cannot record is
    // refused, not a panic after connecting.
    let setup = match &log {
        Some(_) => {
            let mut setup = RecordSetup::for_robot(
                "board",
                &robot_file,
                &spec,
                &params.behavior,
                crate::observer::command_line()?,
            )?;
            setup.compression = args.log_compression.into();
            // A board run cannot be repeated: each flush waits for the disk, so a power cut
            // (a laptop riding on the robot) loses about a second, not the page cache.
            setup.chunk_policy.sync = true;
            Some(setup)
        }
        None => None,
    };
    // The log's folders before the port is opened: one that cannot be made (a file in the way)
    // is not found out only after connecting to the board. Removed again if the board cannot be
    // reached; kept, once the log is there, by the log in them.
    let _folders = match (&log, &args.log) {
        (Some(path), Some(_)) => crate::files::MadeFolders::parents_of("--log", path)?,
        (Some(_), None) => crate::files::MadeFolders::create("--out", &out)?,
        (None, _) => crate::files::MadeFolders::none(),
    };
    // The port first: a board that cannot be reached leaves no empty log behind.
    let board = BoardRobot::open_serial(&args.port, args.baud, BoardConfig::default())
        .with_context(|| format!("opening the board on {}", shown(&args.port)))?;
    board
        .check_spec(&spec)
        .with_context(|| format!("robot description {}", shown(&robot_file)))?;
    let mut robot = Patient {
        board,
        silent_since: None,
    };
    let recorder = match (&log, setup) {
        (Some(path), Some(setup)) => Some(
            RunRecorder::create(path, setup)
                .with_context(|| format!("creating {}", shown(&path)))?,
        ),
        _ => None,
    };
    eprintln!(
        "connected to the board on {} ({} baud)",
        shown(&args.port),
        args.baud
    );
    let mut observer = CliObserver::new(recorder, true)?;
    let result = run_robot(&mut robot, &spec, &params, &mut observer);
    // Whatever happened: motors off, then the log finished, so nothing recorded is lost.
    let stopped = robot.board.stop();
    let finished = observer.finish();
    let stats = robot.board.stats();
    let result = match result {
        Ok(r) => r,
        Err(e) => {
            if let Err(f) = finished {
                bail!("{e} ({}); then {f:#}", link_summary(stats));
            }
            if let Some(path) = &log {
                eprintln!("wrote {} (everything up to the error)", shown(&path));
            }
            bail!("{e} ({})", link_summary(stats));
        }
    };
    finished?;
    stopped.context("sending the stop command")?;
    eprintln!(
        "run ended ({:?}) after {} frames, {:.1} s; {}",
        result.end,
        result.frames,
        result.time_s,
        link_summary(stats)
    );
    if let Some(path) = &log {
        eprintln!("wrote {}", shown(&path));
    }
    Ok(())
}

/// The robot description in `file`. A scenario or world file in its place (they look alike: RON
/// files under `scenarios/`) says so, instead of only the parser's "expected `RobotSpec`".
fn load_robot(file: &Path) -> Result<RobotSpec> {
    RobotSpec::load(file).map_err(|e| {
        let e = anyhow::Error::new(e).context(format!("loading {}", shown(&file)));
        // Only on the error path: parsing the file again costs nothing that matters.
        let what = if testbed::scenario::Scenario::load(file).is_ok() {
            "a scenario file, not a robot description (a scenario names its robot's file in \
             its `robot:` field)"
        } else if testbed::world::World::load(file).is_ok() {
            "a world file, not a robot description"
        } else {
            return e;
        };
        e.context(format!(
            "--robot {}: this is {what}; give the robot's file, e.g. --robot {}",
            shown(&file),
            testbed::scenario::DEFAULT_ROBOT
        ))
    })
}

/// OUT/board.mcap, or if that exists (an earlier run's recording, which cannot be made again)
/// the first free OUT/board-N.mcap, N = 2, 3, …; the choice is reported.
fn fresh_log_path(out: &Path) -> PathBuf {
    let first = out.join("board.mcap");
    if first.symlink_metadata().is_err() {
        return first;
    }
    let mut n = 2u64;
    let fresh = loop {
        let p = out.join(format!("board-{n}.mcap"));
        if p.symlink_metadata().is_err() {
            break p;
        }
        n += 1;
    };
    eprintln!(
        "{} exists (an earlier board run); recording to {} instead",
        shown(&first),
        shown(&fresh)
    );
    fresh
}
