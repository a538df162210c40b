//! What `run` and `board` watch a run with: everything goes to the recorder (if any), the mapper's
//! events are kept for belief.svg, progress can be narrated on stderr, and Ctrl-C (or SIGTERM,
//! SIGHUP: a scheduler's cancel, a closed terminal) ends the run cleanly so the log is finished and
//! nothing recorded is lost.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{Context, Result};
use testbed::behaviors::Step;
use testbed::corner_truth::CornerTruth;
use testbed::hal::Truth;
use testbed::hal::{CornerEvent, Pose2, SensorFrame};
use testbed::mapper::{Mapper, MapperEvent};
use testbed::record::RunRecorder;
use testbed::robot_run::{MapperStart, ObserverError, RunObserver};
use testbed::MapperParams;

pub struct CliObserver {
    pub recorder: Option<RunRecorder>,
    /// Mapper events with the measurement (vertex) number they belong to.
    pub events: Vec<(u32, MapperEvent)>,
    /// The mapper's parameters, once it has started.
    pub mapper_params: Option<MapperParams>,
    /// Print corners and decisions on stderr as they happen (for the board).
    narrate: bool,
    corners: u32,
    stop: Arc<AtomicBool>,
}

impl CliObserver {
    /// An observer whose run Ctrl-C, SIGTERM or SIGHUP stops.
    pub fn new(recorder: Option<RunRecorder>, narrate: bool) -> Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let on_signal = Arc::clone(&stop);
        ctrlc::set_handler(move || on_signal.store(true, Ordering::SeqCst))
            .context("installing the handler for Ctrl-C, SIGTERM and SIGHUP")?;
        Ok(Self {
            recorder,
            events: Vec::new(),
            mapper_params: None,
            narrate,
            corners: 0,
            stop,
        })
    }

    /// Write the corner matching into the log, if one is being written.
    pub fn record_corner_truth(&mut self, truth: &CornerTruth) -> Result<()> {
        if let Some(rec) = self.recorder.as_mut() {
            rec.record_corner_truth(truth)
                .context("writing the corner matching to the log")?;
        }
        Ok(())
    }

    /// Finish the log, if one is being written.
    pub fn finish(&mut self) -> Result<()> {
        if let Some(rec) = self.recorder.take() {
            rec.finish().context("finishing the log")?;
        }
        Ok(())
    }
}

impl RunObserver for CliObserver {
    fn frame(
        &mut self,
        t_ns: u64,
        frame: &SensorFrame,
        step: &Step,
        odometry: &Pose2,
        truth: Option<&Truth>,
    ) -> Result<(), ObserverError> {
        match self.recorder.as_mut() {
            Some(r) => r.frame(t_ns, frame, step, odometry, truth),
            None => Ok(()),
        }
    }

    fn corner(&mut self, t_ns: u64, event: &CornerEvent) -> Result<(), ObserverError> {
        self.corners += 1;
        if self.narrate {
            eprintln!(
                "corner: {:?}, edge {:.3} m, turn {:.1}°",
                event.kind,
                event.path_length,
                event.heading_change.to_degrees()
            );
        }
        match self.recorder.as_mut() {
            Some(r) => r.corner(t_ns, event),
            None => Ok(()),
        }
    }

    fn mapper_started(&mut self, t_ns: u64, start: &MapperStart) -> Result<(), ObserverError> {
        self.mapper_params = Some(start.params.clone());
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
        // The measurement number is the index of the vertex just reached (v_0 is the first corner).
        let step = self.corners.saturating_sub(1);
        for e in events {
            if self.narrate {
                match e {
                    MapperEvent::HypothesisMade { vertex, .. } => {
                        eprintln!("hypothesis: v{} = v0", vertex.0);
                    }
                    MapperEvent::Accepted { vertex, belief, .. } => {
                        eprintln!("loop closed: v{} = v0 (Bel {belief:.4})", vertex.0);
                    }
                    _ => {}
                }
            }
            self.events.push((step, e.clone()));
        }
        match self.recorder.as_mut() {
            Some(r) => r.mapper(t_ns, mapper, events),
            None => Ok(()),
        }
    }

    fn should_stop(&mut self) -> bool {
        self.stop.load(Ordering::SeqCst) || self.recorder.as_mut().is_some_and(|r| r.should_stop())
    }
}

/// The command line, as a log records it (UTF-8 text). An argument that is not UTF-8 (a file
/// name from an old archive) is refused, naming it with its bytes escaped, rather than recorded
/// with U+FFFD in place of them, which would name another file.
pub fn command_line() -> Result<Vec<String>> {
    std::env::args_os()
        .map(|arg| {
            arg.into_string().map_err(|arg| {
                anyhow::anyhow!(
                    "the argument {arg:?} is not valid UTF-8, and the log records the command \
                     line as UTF-8 text; rename the file, or record no log (--no-log)"
                )
            })
        })
        .collect()
}
