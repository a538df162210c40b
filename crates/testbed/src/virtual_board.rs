//! The virtual board: the rapier2d physics back end behind the board protocol, served on a
//! pseudo-terminal, so the whole hardware path — frames, COBS/CRC encoding, the serial port,
//! decoding, the board's timers and watchdogs — runs without a board. A host opens the pty with
//! `BoardRobot::open_serial` exactly as it would `/dev/ttyUSB0`.
//!
//! # What runs
//! A [`VirtualBoard`] owns a [`PhysicsRobot`] and the board-side protocol state machine
//! ([`Board`], the executable specification of the firmware). Its loop: read the host's bytes →
//! [`Board::receive`]; [`Board::step`]; when the board's 20 ms sensor frame is due, the simulation
//! is driven with the board's motor set-points (permille → `MotorCommand::wheels`, as PROTOCOL.md
//! §4.5) and advanced by exactly one frame ([`PhysicsRobot::next_frame`]), whose ADC and encoder
//! counts become the board's sample; the board's output is written to the transport.
//!
//! # Time
//! The simulation runs in lock-step with the board's frame schedule: **one simulated frame per
//! sensor frame sent**, never otherwise. Simulated time stands still while no session is open.
//! Each simulated frame interval is driven with the set-points the board holds when the frame that
//! closes it is due (a zero-order hold at the frame rate: the simulation cannot advance by less
//! than a frame). So a host that answers every frame with its command before the next frame is
//! due sees exactly what [`PhysicsRobot`] gives directly for the same commands (quantised to
//! permille as the wire does). Sequence numbers match the simulation's; `board_time_us` is the
//! board's clock (time since boot), which leads the simulation's by the time before the session.
//!
//! The board's clock is chosen by [`Pacing`]:
//! - [`Pacing::RealTime`] (default): the wall clock. The host sees a real 50 Hz board, with the
//!   board's watchdogs in real time.
//! - [`Pacing::LockStep`]: simulated time, as fast as the host answers. After each sensor frame
//!   (and after the handshake's `Hello(accepted)`), the board's clock stands still until the host
//!   sends a Motor or Stop, then jumps to the next frame's due time. So the run is deterministic
//!   whatever the machine's speed, provided the host answers each frame within
//!   `reply_timeout_ms`. If it does not, the clock moves on by the wall time waited, in whole
//!   frame periods and at least to the next frame, and [`VirtualBoardReport::replies_missed`]
//!   counts it: a silent host thus sees the 200 ms command watchdog and the 1 s session timeout
//!   in about real time (with `reply_timeout_ms` ≥ the frame period). Outside a session the clock
//!   follows the wall clock (beacons every 500 ms).
//!
//! # Ending
//! [`VirtualBoard::serve`] returns when the stop flag is set, after the wall-clock time limit,
//! when the host has been gone for good (no session for `host_gone_s` after one was open), when
//! the simulation reaches the scenario's time limit (the frame that would exceed it is not sent;
//! dropping the pty then looks to the host like an unplugged board), or when reading the
//! transport fails. A write that fails (a host that does not read fills the pty's buffer) loses
//! those bytes, as the real board's full transmit queue does, and is counted.
//!
//! This module does I/O and reads the clock by nature; it prints nothing: the pty path is handed to
//! the caller's callback ([`run_virtual_board`]) and everything else is in the report.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use firmware_bridge::board::{Board, BoardIdentity, BoardSample};
use firmware_bridge::codec::Deframer;
use firmware_bridge::faults::{FaultConfig, FaultCounts, FaultInjector};
use firmware_bridge::message::{permille_to_wheel, reset_cause, Capabilities, Message};
use firmware_bridge::{Transport, TransportError};
use hal::{Error as _, ErrorKind, GroundTruth, MotorCommand, Robot, RobotSpec, Truth};
use serde::{Deserialize, Serialize};
use sim::physics::{BuildError, PhysicsError, PhysicsRobot};

use crate::scenario::Scenario;

/// Longest a single read waits, so the stop flag and the time limits are checked often.
const POLL: Duration = Duration::from_millis(5);

/// How the board's clock runs (see the [module docs](self#time)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Pacing {
    /// The wall clock: a real 50 Hz board.
    #[default]
    RealTime,
    /// Simulated time, as fast as the host answers each frame.
    LockStep {
        /// How long the board waits for the host's command after a frame, wall-clock ms (≥ 1).
        reply_timeout_ms: u64,
    },
}

/// Settings of a virtual board run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VirtualBoardOptions {
    /// How the board's clock runs.
    pub pacing: Pacing,
    /// End after this much wall-clock time, seconds; `None`: no limit.
    pub time_limit_s: Option<f64>,
    /// End when no session has been open for this long (wall clock, seconds) after one was;
    /// `None`: serve until stopped. Default 5 s.
    pub host_gone_s: Option<f64>,
    /// A stable name (symlink) pointed at the pty, like `/dev/serial/by-id/…`; `None`: none.
    pub link: Option<PathBuf>,
    /// Faults injected in both directions between the board and the pty (default: none).
    pub faults: FaultConfig,
    /// Seed of the fault injectors (board → host uses it, host → board uses it + 1).
    pub fault_seed: u64,
    /// Boot count announced in the hello.
    pub boot_count: u16,
}

impl Default for VirtualBoardOptions {
    fn default() -> Self {
        Self {
            pacing: Pacing::RealTime,
            time_limit_s: None,
            host_gone_s: Some(5.0),
            link: None,
            faults: FaultConfig::default(),
            fault_seed: 0,
            boot_count: 1,
        }
    }
}

impl VirtualBoardOptions {
    /// Check the settings; on failure the field and the reason.
    pub fn validate(&self) -> Result<(), VirtualBoardError> {
        let bad =
            |field: &'static str, reason: String| VirtualBoardError::Options { field, reason };
        for (field, v) in [
            ("time_limit_s", self.time_limit_s),
            ("host_gone_s", self.host_gone_s),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(bad(
                        field,
                        format!("must be a positive number of seconds, got {v}"),
                    ));
                }
            }
        }
        if let Pacing::LockStep {
            reply_timeout_ms: 0,
        } = self.pacing
        {
            return Err(bad("pacing", "reply_timeout_ms must be at least 1".into()));
        }
        let f = &self.faults;
        for (field, v) in [
            ("faults.bit_flip_rate", f.bit_flip_rate),
            ("faults.drop_rate", f.drop_rate),
            ("faults.insert_rate", f.insert_rate),
            ("faults.burst_rate", f.burst_rate),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(bad(
                    field,
                    format!("must be a probability in [0, 1], got {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// Why a virtual board run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VirtualEnd {
    /// The stop flag was set.
    Stopped,
    /// The wall-clock time limit passed.
    TimeLimit,
    /// No session for `host_gone_s` after one was open.
    HostGone,
    /// The simulation reached the scenario's time limit.
    SimulationEnded,
    /// Reading the transport failed (the other end closed it).
    LinkClosed,
}

/// What a virtual board run did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VirtualBoardReport {
    /// Why it ended.
    pub end: VirtualEnd,
    /// The pty served (`/dev/pts/N`), or the transport's description.
    pub port: String,
    /// Sensor frames sent (= simulated frames).
    pub frames: u64,
    /// Sessions opened.
    pub sessions: u32,
    /// Valid Motor commands received.
    pub commands_received: u32,
    /// Times the 200 ms command watchdog stopped the motors.
    pub watchdog_stops: u32,
    /// Host frames rejected by CRC.
    pub crc_errors: u32,
    /// Host frames rejected otherwise.
    pub malformed: u32,
    /// Lock-step only: frames after which the host's command did not come within the reply
    /// timeout (0 means the run was deterministic).
    pub replies_missed: u64,
    /// Real time only: the latest a frame was sampled after its due time, µs.
    pub max_frame_lateness_us: u64,
    /// Real time only: mean lateness of the frames, µs.
    pub mean_frame_lateness_us: f64,
    /// Writes to the transport that failed (those bytes are lost).
    pub write_failures: u64,
    /// Simulated time at the end, seconds.
    pub sim_time_s: f64,
    /// The board's clock at the end, seconds since boot.
    pub board_time_s: f64,
    /// Wall-clock duration of the run, seconds.
    pub wall_time_s: f64,
    /// Ground truth of the simulation at the end.
    pub truth: Truth,
    /// Faults injected board → host.
    pub faults_down: FaultCounts,
    /// Faults injected host → board.
    pub faults_up: FaultCounts,
}

/// Why a virtual board could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VirtualBoardError {
    /// The physics back end could not be built.
    #[error("physics: {0}")]
    Build(#[from] BuildError),
    /// The simulation failed during the run.
    #[error("physics: {0}")]
    Physics(PhysicsError),
    /// The pseudo-terminal (or its link) could not be opened.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The robot or timing cannot be announced by the board protocol.
    #[error("board capabilities: {0}")]
    Capabilities(String),
    /// A setting is out of range.
    #[error("virtual board option `{field}`: {reason}")]
    Options {
        /// The field.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
}

/// The board identity a virtual board announces for `spec` with frames every `frame_period_us`:
/// the reference firmware's capabilities with the robot's encoder resolution, ADC reference,
/// command watchdog and frame period (which the protocol carries in whole milliseconds, 1..=255).
pub fn identity_for(
    spec: &RobotSpec,
    frame_period_us: u32,
    boot_count: u16,
) -> Result<BoardIdentity, VirtualBoardError> {
    let bad = VirtualBoardError::Capabilities;
    if !frame_period_us.is_multiple_of(1000) || !(1..=255).contains(&(frame_period_us / 1000)) {
        return Err(bad(format!(
            "frame period {frame_period_us} µs is not a whole number of ms in 1..=255"
        )));
    }
    let counts_per_rev = u16::try_from(spec.wheels.counts_per_rev).map_err(|_| {
        bad(format!(
            "{} encoder counts per revolution do not fit the hello's u16",
            spec.wheels.counts_per_rev
        ))
    })?;
    let adc_ref_mv = (spec.adc.reference_voltage * 1000.0).round();
    if !(1.0..=f64::from(u16::MAX)).contains(&adc_ref_mv) {
        return Err(bad(format!(
            "ADC reference {} V is not in 0.001..=65.535 V",
            spec.adc.reference_voltage
        )));
    }
    let timeout_ms = (spec.motors.command_timeout * 1000.0).round();
    if !(1.0..=f64::from(u16::MAX)).contains(&timeout_ms) {
        return Err(bad(format!(
            "motor command timeout {} s is not in 1..=65535 ms",
            spec.motors.command_timeout
        )));
    }
    Ok(BoardIdentity {
        caps: Capabilities {
            counts_per_rev,
            adc_ref_mv: adc_ref_mv as u16,
            frame_period_ms: (frame_period_us / 1000) as u8,
            command_timeout_ms: timeout_ms as u16,
            ..Capabilities::REFERENCE
        },
        boot_count,
        reset_cause: reset_cause::POWER_ON,
    })
}

/// A physics simulation behind the board protocol. See the [module docs](self).
pub struct VirtualBoard {
    sim: PhysicsRobot,
    board: Board,
    /// The board's frame period, µs.
    frame_us: u64,
    cmd_seq: u32,
}

impl std::fmt::Debug for VirtualBoard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VirtualBoard")
            .field("sim", &self.sim)
            .field("in_session", &self.board.in_session())
            .finish_non_exhaustive()
    }
}

/// What one call of the sampling closure did.
enum Sampled {
    No,
    Frame,
    Failed(PhysicsError),
}

/// The simulation's truth at the last frame the board sent.
impl GroundTruth for VirtualBoard {
    fn truth(&self) -> Truth {
        self.sim.truth()
    }
}

impl VirtualBoard {
    /// A freshly booted board in front of `sim` (which should not have been advanced yet: its first
    /// frame becomes the board's first).
    pub fn new(sim: PhysicsRobot, identity: BoardIdentity) -> Self {
        Self {
            sim,
            board: Board::new(identity),
            frame_us: u64::from(identity.caps.frame_period_ms.max(1)) * 1000,
            cmd_seq: 0,
        }
    }

    /// The board for `scenario`: its physics robot at the start pose, announced with
    /// [`identity_for`].
    pub fn for_scenario(scenario: &Scenario, boot_count: u16) -> Result<Self, VirtualBoardError> {
        let id = identity_for(
            &scenario.robot,
            scenario.physics.frame_period_us,
            boot_count,
        )?;
        Ok(Self::new(scenario.physics_robot()?, id))
    }

    /// The simulation (ground truth via [`PhysicsRobot::truth`], or the board's
    /// [`GroundTruth`]).
    pub fn sim(&self) -> &PhysicsRobot {
        &self.sim
    }

    /// The board state machine.
    pub fn board(&self) -> &Board {
        &self.board
    }

    /// `Board::step` at `now_us`, sampling the simulation if a frame is due.
    fn step(&mut self, now_us: u64) -> Sampled {
        // The set-points held over the interval the frame closes (module docs, Time).
        let wheels = self.board.motors_permille().map(permille_to_wheel);
        let sim = &mut self.sim;
        let seq = &mut self.cmd_seq;
        let mut sampled = Sampled::No;
        self.board.step(now_us, || {
            *seq = seq.wrapping_add(1);
            let frame = sim
                .apply(&MotorCommand { seq: *seq, wheels })
                .and_then(|()| sim.next_frame());
            match frame {
                Ok(f) => {
                    sampled = Sampled::Frame;
                    BoardSample {
                        ranges: f.ranges,
                        encoders: f.encoders,
                    }
                }
                Err(e) => {
                    sampled = Sampled::Failed(e);
                    BoardSample::default()
                }
            }
        });
        sampled
    }

    /// Serve the host on `transport` until one of the ends of the [module docs](self#ending).
    /// `port` names the transport in the report.
    pub fn serve<T: Transport>(
        &mut self,
        transport: &mut T,
        port: &str,
        options: &VirtualBoardOptions,
        stop: &AtomicBool,
    ) -> Result<VirtualBoardReport, VirtualBoardError> {
        options.validate()?;
        let start = Instant::now();
        let secs = |s: f64| Duration::from_secs_f64(s);
        let time_limit = options.time_limit_s.map(secs);
        let host_gone = options.host_gone_s.map(secs);
        let mut down = FaultInjector::new(options.faults, options.fault_seed);
        let mut up = FaultInjector::new(options.faults, options.fault_seed.wrapping_add(1));
        let mut watch = Deframer::new();
        let mut buf = [0u8; 1024];
        let mut host_bytes = Vec::with_capacity(1024);
        let mut wire = Vec::with_capacity(1024);

        // The board's clock (µs since boot), and the wall instant it was last advanced from.
        let mut now_us = 0u64;
        let mut last_wall = start;
        // Lock-step: the wall instant since which the board waits for the host's command.
        let mut waiting_since: Option<Instant> = None;
        let mut was_session = false;
        let mut session_seen = false;
        let mut idle_since = start;
        let mut frames = 0u64;
        let mut replies_missed = 0u64;
        let mut lateness_max = 0u64;
        let mut lateness_sum = 0u64;
        let mut write_failures = 0u64;

        let end = loop {
            let wall = Instant::now();
            if stop.load(Ordering::Relaxed) {
                break VirtualEnd::Stopped;
            }
            if time_limit.is_some_and(|l| wall.duration_since(start) >= l) {
                break VirtualEnd::TimeLimit;
            }
            if session_seen
                && !self.board.in_session()
                && host_gone.is_some_and(|g| wall.duration_since(idle_since) >= g)
            {
                break VirtualEnd::HostGone;
            }

            // Host → board.
            let wait = match (options.pacing, waiting_since) {
                (Pacing::LockStep { reply_timeout_ms }, Some(since)) => (since
                    + Duration::from_millis(reply_timeout_ms))
                .saturating_duration_since(wall)
                .min(POLL),
                // A session in lock-step with no wait pending: a frame is due now.
                (Pacing::LockStep { .. }, None) if self.board.in_session() => Duration::ZERO,
                // Real time: the board's step must run at least once a millisecond, and on time.
                (Pacing::RealTime, _) => match self.board.next_frame_due_us() {
                    Some(due) => Duration::from_micros(
                        due.saturating_sub(wall.duration_since(start).as_micros() as u64),
                    )
                    .min(Duration::from_millis(1)),
                    None => Duration::from_millis(1),
                },
                (Pacing::LockStep { .. }, None) => Duration::from_millis(1),
            };
            let n = match transport.read(&mut buf, wait) {
                Ok(n) => n,
                Err(_) => break VirtualEnd::LinkClosed,
            };
            host_bytes.clear();
            up.apply(&buf[..n], &mut host_bytes);
            let mut command = false;
            watch.push_all(&host_bytes, |r| {
                if let Ok(Message::Motor(_) | Message::Stop { .. }) = r {
                    command = true;
                }
            });

            // The clock.
            let wall = Instant::now();
            match options.pacing {
                Pacing::RealTime => now_us = wall.duration_since(start).as_micros() as u64,
                Pacing::LockStep { .. } if !self.board.in_session() => {
                    now_us += wall.duration_since(last_wall).as_micros() as u64;
                }
                Pacing::LockStep { .. } => {}
            }
            last_wall = wall;
            self.board.receive(now_us, &host_bytes);

            let in_session = self.board.in_session();
            if in_session && !was_session {
                session_seen = true;
                if matches!(options.pacing, Pacing::LockStep { .. }) {
                    // Let the host finish its handshake (it answers the hello with Stop) before
                    // frame 0, which it would otherwise discard with the hello.
                    waiting_since = Some(wall);
                    command = false;
                }
            }
            if !in_session && was_session {
                idle_since = wall;
                waiting_since = None;
            }
            was_session = in_session;

            // Lock-step: wait for the command, or give up and let the wall time waited pass.
            let mut step = true;
            if let (Pacing::LockStep { reply_timeout_ms }, Some(since)) =
                (options.pacing, waiting_since)
            {
                let waited = wall.duration_since(since);
                if command {
                    waiting_since = None;
                    if let Some(due) = self.board.next_frame_due_us() {
                        now_us = now_us.max(due);
                    }
                } else if waited >= Duration::from_millis(reply_timeout_ms) {
                    waiting_since = None;
                    replies_missed += 1;
                    // Let the wall time waited pass, in whole frame periods (the schedule keeps
                    // its grid), at least up to the frame due.
                    let due = self.board.next_frame_due_us().unwrap_or(now_us);
                    let lag = (now_us + waited.as_micros() as u64).saturating_sub(due);
                    now_us = now_us.max(due + lag / self.frame_us * self.frame_us);
                } else {
                    step = false;
                }
            } else if matches!(options.pacing, Pacing::LockStep { .. }) && in_session {
                if let Some(due) = self.board.next_frame_due_us() {
                    now_us = now_us.max(due);
                }
            }

            // The board's step, sampling the simulation when a frame is due.
            if step {
                let due = self.board.next_frame_due_us();
                match self.step(now_us) {
                    Sampled::No => {}
                    Sampled::Frame => {
                        frames += 1;
                        if let (Pacing::RealTime, Some(due)) = (options.pacing, due) {
                            let late = now_us.saturating_sub(due);
                            lateness_max = lateness_max.max(late);
                            lateness_sum += late;
                        }
                        if matches!(options.pacing, Pacing::LockStep { .. }) {
                            waiting_since = Some(Instant::now());
                        }
                    }
                    Sampled::Failed(e) if e.kind() == ErrorKind::EndOfStream => {
                        // The frame that would pass the time limit is never sent.
                        break VirtualEnd::SimulationEnded;
                    }
                    Sampled::Failed(e) => return Err(VirtualBoardError::Physics(e)),
                }
                if !self.board.in_session() && was_session {
                    idle_since = Instant::now();
                    waiting_since = None;
                    was_session = false;
                }
            }

            // Board → host.
            let out = self.board.take_output();
            if !out.is_empty() {
                wire.clear();
                down.apply(&out, &mut wire);
                if transport.write_all(&wire).is_err() {
                    write_failures += 1;
                }
            }
        };

        let c = *self.board.counters();
        let realtime_frames = if options.pacing == Pacing::RealTime {
            frames
        } else {
            0
        };
        Ok(VirtualBoardReport {
            end,
            port: port.to_string(),
            frames,
            sessions: u32::from(c.sessions),
            commands_received: c.commands_received,
            watchdog_stops: u32::from(c.watchdog_stops),
            crc_errors: c.crc_errors,
            malformed: c.malformed,
            replies_missed,
            max_frame_lateness_us: lateness_max,
            mean_frame_lateness_us: if realtime_frames == 0 {
                0.0
            } else {
                lateness_sum as f64 / realtime_frames as f64
            },
            write_failures,
            sim_time_s: self.sim.time_s(),
            board_time_s: now_us as f64 * 1e-6,
            wall_time_s: start.elapsed().as_secs_f64(),
            truth: self.sim.truth(),
            faults_down: *down.counts(),
            faults_up: *up.counts(),
        })
    }
}

/// Run `scenario` as a virtual board on a new pseudo-terminal (and `options.link` pointed at it,
/// if set). `on_ready` gets the pty's path once the host may open it; the call returns when the
/// run ends (see the [module docs](self#ending)), closing the pty.
#[cfg(unix)]
pub fn run_virtual_board(
    scenario: &Scenario,
    options: &VirtualBoardOptions,
    stop: &AtomicBool,
    on_ready: impl FnOnce(&str),
) -> Result<VirtualBoardReport, VirtualBoardError> {
    use firmware_bridge::PseudoTerminal;

    options.validate()?;
    let mut board = VirtualBoard::for_scenario(scenario, options.boot_count)?;
    let mut pty = match &options.link {
        Some(link) => PseudoTerminal::open_with_link(link)?,
        None => PseudoTerminal::open()?,
    };
    let port = pty.path().to_string();
    on_ready(&port);
    board.serve(&mut pty, &port, options, stop)
}
