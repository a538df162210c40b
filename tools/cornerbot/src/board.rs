//! `cornerbot board --port PORT`: the robot's software on the real ATmega64 board (or a virtual
//! one) — behaviours, mapper and MCAP recording as in `run`, no ground truth. Ctrl-C ends the run,
//! finishes the log and sends the board a stop command before the port is closed.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use testbed::behaviors::{BehaviorParams, Side};
use testbed::firmware_bridge::{BoardConfig, BoardRobot};
use testbed::hal::RobotSpec;
use testbed::mapper::{Mapper, MapperEvent, OdometryModel};
use testbed::record::{RecordSetup, RunRecorder};
use testbed::robot_run::{run_robot, MapperStart, ObserverError, RobotRunParams, RunObserver};
use testbed::MapperParams;

use crate::cli::BoardArgs;

/// Forwards to the recorder (if any) and stops on Ctrl-C.
struct BoardObserver {
    recorder: Option<RunRecorder>,
    stop: Arc<AtomicBool>,
}

impl RunObserver for BoardObserver {
    fn frame(
        &mut self,
        t_ns: u64,
        frame: &testbed::hal::SensorFrame,
        step: &testbed::behaviors::Step,
        odometry: &testbed::hal::Pose2,
        truth: Option<&testbed::sim::physics::Truth>,
    ) -> Result<(), ObserverError> {
        match self.recorder.as_mut() {
            Some(r) => r.frame(t_ns, frame, step, odometry, truth),
            None => Ok(()),
        }
    }
    fn corner(
        &mut self,
        t_ns: u64,
        event: &testbed::hal::CornerEvent,
    ) -> Result<(), ObserverError> {
        eprintln!(
            "corner: {:?}, edge {:.3} m, turn {:.1}°",
            event.kind,
            event.path_length,
            event.heading_change.to_degrees()
        );
        match self.recorder.as_mut() {
            Some(r) => r.corner(t_ns, event),
            None => Ok(()),
        }
    }
    fn mapper_started(&mut self, t_ns: u64, start: &MapperStart) -> Result<(), ObserverError> {
        match self.recorder.as_mut() {
            Some(r) => r.mapper_started(t_ns, start),
            None => Ok(()),
        }
    }
    fn mapper(
        &mut self,
        t_ns: u64,
        mapper: &Mapper,
        events: &[MapperEvent],
    ) -> Result<(), ObserverError> {
        for e in events {
            match e {
                MapperEvent::HypothesisMade { vertex, .. } => {
                    eprintln!("hypothesis: v{} = v0", vertex.0)
                }
                MapperEvent::Accepted { vertex, belief, .. } => {
                    eprintln!("loop closed: v{} = v0 (Bel {belief:.4})", vertex.0);
                }
                _ => {}
            }
        }
        match self.recorder.as_mut() {
            Some(r) => r.mapper(t_ns, mapper, events),
            None => Ok(()),
        }
    }
    fn should_stop(&mut self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }
}

pub fn run(args: BoardArgs) -> Result<()> {
    let spec = RobotSpec::load(&args.robot)
        .with_context(|| format!("loading {}", args.robot.display()))?;
    let side = match args.side.as_str() {
        "left" => Side::Left,
        "right" => Side::Right,
        other => bail!("--side: expected left or right, got {other:?}"),
    };
    let behavior = BehaviorParams {
        side,
        ..BehaviorParams::default()
    };
    let params = RobotRunParams {
        behavior,
        mapper: MapperParams {
            odometry: OdometryModel::paper(args.sigma),
            ..MapperParams::default()
        },
        max_time_s: args.max_time,
        ..RobotRunParams::default()
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/board"));
    let log = (!args.no_log).then(|| args.log.clone().unwrap_or_else(|| out.join("board.mcap")));
    let recorder = match &log {
        Some(path) => {
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            let setup = RecordSetup::for_robot(
                "board",
                &args.robot,
                &spec,
                &params.behavior,
                std::env::args().collect(),
            )?;
            Some(
                RunRecorder::create(path, setup)
                    .with_context(|| format!("creating {}", path.display()))?,
            )
        }
        None => None,
    };
    let stop = Arc::new(AtomicBool::new(false));
    let on_signal = Arc::clone(&stop);
    ctrlc::set_handler(move || on_signal.store(true, Ordering::SeqCst))
        .context("installing the Ctrl-C handler")?;

    let mut robot = BoardRobot::open_serial(&args.port, args.baud, BoardConfig::default())
        .with_context(|| format!("opening the board on {}", args.port))?;
    eprintln!(
        "connected to the board on {} ({} baud)",
        args.port, args.baud
    );
    let mut observer = BoardObserver { recorder, stop };
    let result = run_robot(&mut robot, &spec, &params, &mut observer);
    // Whatever happened: motors off, then the log finished, so nothing recorded is lost.
    let stopped = robot.stop();
    if let Some(rec) = observer.recorder.take() {
        rec.finish().context("finishing the log")?;
    }
    let result = result.map_err(|e| anyhow::anyhow!("{e}"))?;
    stopped.context("sending the stop command")?;
    let stats = robot.stats();
    eprintln!(
        "run ended ({:?}) after {} frames, {:.1} s; link: {} frames accepted, {} CRC-rejected, {} missed",
        result.end, result.frames, result.time_s, stats.frames_accepted, stats.crc_rejected, stats.frames_missed
    );
    if let Some(path) = &log {
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
