//! Re-evaluating loop closing: [`reevaluate`] feeds the recorded corner events to a fresh mapper
//! with other parameters ([`apply_overrides`]), without re-running the behaviours, and reports
//! the new outcome ([`ClosingOutcome`], read from mapper events) beside the recorded one, both
//! scored against the true corners when the log holds them ([`crate::corner_truth`]).

use std::fmt;
use std::path::{Path, PathBuf};

use mapper::{Mapper, MapperEvent, MapperParams};
use runlog::LogReader;
use serde::{Deserialize, Serialize};

use super::{collect, setup_of, Partial, ReplayLogError};
use crate::corner_truth::CornerTruth;
use crate::mapper_overrides::apply_overrides;
use crate::outcome::Outcome;
use crate::record::MAPPER_START_TOPIC;
use crate::robot_run::StartVertex;
use crate::trace::BeliefCurves;

/// A hypothesis that was made, with its fate as far as the events tell.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MadeHypothesis {
    /// Its id (H_k: "v_k = v_0").
    pub hypothesis: u32,
    /// Squared Mahalanobis distance of v_0 at v_k.
    pub mahalanobis2: f64,
    /// m({H_k}) of eq. 6.
    pub initial_support: f64,
    /// Bel({H_k}) after the last corner (0 when no longer live).
    pub final_belief: f64,
}

/// A loop-closing outcome, read from a stream of mapper events.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ClosingOutcome {
    /// The accepted vertex v_k (v_k = v_0), if any.
    pub accepted_vertex: Option<u32>,
    /// Bel({H_k}) at acceptance.
    pub belief: Option<f64>,
    /// The vertex at which the decision was taken.
    pub at_vertex: Option<u32>,
    /// Log time of the decision, seconds.
    pub at_time_s: Option<f64>,
    /// Every hypothesis made, in order.
    pub hypotheses: Vec<MadeHypothesis>,
    /// Corner events the mapper observed (v_0's not included).
    pub corners_observed: usize,
}

impl ClosingOutcome {
    fn add(&mut self, t_ns: u64, e: &MapperEvent) {
        match e {
            MapperEvent::HypothesisMade {
                hypothesis,
                mahalanobis2,
                initial_support,
                ..
            } => self.hypotheses.push(MadeHypothesis {
                hypothesis: hypothesis.0,
                mahalanobis2: *mahalanobis2,
                initial_support: *initial_support,
                final_belief: 0.0,
            }),
            MapperEvent::Belief { hypotheses, .. } => {
                for h in &mut self.hypotheses {
                    h.final_belief = hypotheses
                        .iter()
                        .find(|b| b.hypothesis.0 == h.hypothesis)
                        .map_or(0.0, |b| b.bel);
                }
            }
            MapperEvent::Accepted {
                vertex,
                at_vertex,
                belief,
                ..
            } if self.accepted_vertex.is_none() => {
                self.accepted_vertex = Some(vertex.0);
                self.at_vertex = Some(at_vertex.0);
                self.belief = Some(*belief);
                self.at_time_s = Some(t_ns as f64 * 1e-9);
            }
            MapperEvent::Vertex { .. } => self.corners_observed += 1,
            _ => {}
        }
    }
}

impl fmt::Display for ClosingOutcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.accepted_vertex, self.at_vertex, self.belief) {
            (Some(v), Some(at), Some(b)) => write!(
                f,
                "accepted v{v} = v0 at v{at} (Bel {b:.4}, t = {:.1} s)",
                self.at_time_s.unwrap_or(0.0)
            )?,
            _ => write!(f, "not accepted")?,
        }
        write!(
            f,
            ", {} made over {} corners",
            match self.hypotheses.len() {
                1 => "1 hypothesis".to_owned(),
                n => format!("{n} hypotheses"),
            },
            self.corners_observed
        )
    }
}

/// The result of [`reevaluate`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReevaluationReport {
    /// The log file.
    pub log: PathBuf,
    /// The overrides applied.
    pub overrides: Vec<String>,
    /// Corner events in the log (v_0's included).
    pub corners: usize,
    /// The recorded mapper parameters.
    pub recorded_params: MapperParams,
    /// The parameters of the re-evaluation.
    pub params: MapperParams,
    /// The recorded outcome (from the recorded mapper events).
    pub recorded: ClosingOutcome,
    /// The outcome with `params`.
    pub reevaluated: ClosingOutcome,
    /// Set when the re-evaluation took no decision on a recording that accepted: how many
    /// corners the recording goes on after its own acceptance (a run stops a few corners after
    /// it closes its loop, `extra_corners`). "Not accepted" then means "not within this log": a
    /// later decision cannot be seen, and stricter settings (a higher β) are judged only on a
    /// recording that went on, e.g. one made with `--mapper beta=0.9999999`.
    pub recording_ends_after_acceptance: Option<usize>,
    /// Set when the re-evaluation took no decision on a recording of a run that was stopped
    /// (Ctrl-C, SIGTERM) before any of its limits, as its corner matching says
    /// ([`CornerTruth::stopped`]): "not accepted" then means "not before the run was stopped",
    /// not undecided at a limit.
    pub recording_stopped: bool,
    /// The recorded decision scored against the world's true corners (correct, false alarm,
    /// correct never made, undecided), as the run scored it; `None` when the log does not hold
    /// the run's corner matching (metadata record `cornerbot.corner_truth`, written at the end of
    /// a simulated `cornerbot run`; not on a board, nor in a log cut short or older than the
    /// record). See [`crate::corner_truth`].
    pub recorded_outcome: Option<Outcome>,
    /// The re-evaluation's decision scored the same way: whether the settings tried close the
    /// loop correctly or accept a false alarm.
    pub reevaluated_outcome: Option<Outcome>,
    /// Bel({H}) of each hypothesis of the re-evaluation against the measurement (vertex)
    /// number, for its belief chart (`cornerbot replay --svg`); not in the JSON report.
    #[serde(skip)]
    pub belief: BeliefCurves,
}

impl fmt::Display for ReevaluationReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} corner events; recorded: {}; with {}: {}",
            self.corners,
            self.recorded,
            if self.overrides.is_empty() {
                "the recorded parameters".to_owned()
            } else {
                self.overrides.join(" ")
            },
            self.reevaluated
        )?;
        if let (Some(recorded), Some(new)) = (self.recorded_outcome, self.reevaluated_outcome) {
            write!(
                f,
                "\nscored against the true corners: recorded {}, re-evaluated {}",
                recorded.words(),
                new.words()
            )?;
        } else {
            write!(
                f,
                "\nnot scored: the log holds no true corners (metadata record {}, written when a \
                 simulated run ends; a board run, a run killed outright and a log older than the \
                 record have none)",
                runlog::metadata::CORNER_TRUTH_RECORD
            )?;
        }
        if let Some(n) = self.recording_ends_after_acceptance {
            write!(
                f,
                "\nnote: the recording ends {n} corner{} after its own acceptance, so a decision \
                 later than that cannot be seen in this log; to judge stricter settings, \
                 re-evaluate a recording that went on (one made with `--mapper beta=0.9999999`, \
                 or `mapper: (beta: 0.9999999)` in its scenario)",
                if n == 1 { "" } else { "s" }
            )?;
        }
        if self.recording_stopped {
            write!(
                f,
                "\nnote: the run was stopped (Ctrl-C, SIGTERM) before any of its limits, so a \
                 decision later than its end cannot be seen in this log"
            )?;
        }
        Ok(())
    }
}

/// Feed the recorded corner events of the log at `path` to a fresh mapper with the recorded
/// parameters changed by `overrides` ([`apply_overrides`]) and report its outcome beside the
/// recorded one. The behaviours are not run again; v_0 is started as recorded.
pub fn reevaluate(path: &Path, overrides: &[String]) -> Result<ReevaluationReport, ReplayLogError> {
    // Only the chunks that hold corner or mapper messages: reading every project chunk held
    // the frames and commands of the whole run in memory (875 MB for a 1.9 GB log, against
    // 46 MB now). A damaged file is walked whole, as `open` walks it, keeping only these
    // channels' messages (728 MB → 2 MB for a 550 MB truncated log).
    let partial = LogReader::open_channels(path, |topic| {
        [
            runlog::topic::CORNERS,
            runlog::topic::MAPPER,
            MAPPER_START_TOPIC,
        ]
        .contains(&topic)
    })
    .map_err(ReplayLogError::Open)?;
    let (log, damage) = (partial.log, partial.error);
    let (setup, damage) = setup_of(&log, damage)?;
    let corners = collect(log.corners())?;
    // The recorded mapper events are read twice, each time one at a time (held decoded, a long
    // run's events took about 12 times their size in the log: 0.7 GB for 4 h of a room that
    // never closed); this first pass finds a message that is not JSON, as before.
    for m in log.mapper_events() {
        m.map_err(ReplayLogError::Open)?;
    }
    let Some(start) = setup.mapper else {
        // As in `setup_of`: of a damaged log, the mapper start may lie beyond the damage, and
        // "the run reached no corner" would mislead.
        if let Some(damage) = damage {
            return Err(ReplayLogError::Open(damage));
        }
        return Err(ReplayLogError::Setup {
            path: path.to_owned(),
            offset: None,
            reason: format!(
                "no mapper start on {MAPPER_START_TOPIC}: the run reached no corner ({} corner events)",
                corners.len()
            ),
        });
    };
    let params = apply_overrides(&start.value.params, overrides)?;
    let truth = corner_truth_of(path, &log)?;

    let mut recorded = ClosingOutcome::default();
    for m in log.mapper_events() {
        let m = m.map_err(ReplayLogError::Open)?;
        let e: MapperEvent =
            serde_json::from_value(m.value).map_err(|e| ReplayLogError::Setup {
                path: path.to_owned(),
                offset: Some(m.offset),
                reason: format!(
                    "{} message is not a mapper event: {e}",
                    runlog::topic::MAPPER
                ),
            })?;
        recorded.add(m.log_time_ns, &e);
    }

    let mut mapper =
        Mapper::with_start_kind(params.clone(), start.value.start_kind).map_err(|e| {
            ReplayLogError::Override {
                given: overrides.join(" "),
                reason: e.to_string(),
            }
        })?;
    // Under FirstCorner the first corner event is v_0 itself (robot_run module docs).
    let skip = usize::from(start.value.start == StartVertex::FirstCorner);
    let mut reevaluated = ClosingOutcome::default();
    let mut belief = BeliefCurves::default();
    let mut events = Vec::new();
    // The measurement number of corner k is k, v_0 being corner 0 (as `cornerbot run` numbers
    // its belief chart).
    for (k, c) in corners.iter().enumerate().skip(skip) {
        events.clear();
        mapper.observe(&c.value, &mut events);
        for e in &events {
            reevaluated.add(c.log_time_ns, e);
            belief.add(u32::try_from(k).unwrap_or(u32::MAX), e);
        }
    }
    let report = ReevaluationReport {
        log: path.to_owned(),
        overrides: overrides.to_vec(),
        corners: corners.len(),
        recorded_params: start.value.params,
        params,
        recording_ends_after_acceptance: match (recorded.at_vertex, reevaluated.accepted_vertex) {
            (Some(at), None) => Some(reevaluated.corners_observed.saturating_sub(at as usize)),
            _ => None,
        },
        recording_stopped: truth.as_ref().is_some_and(|t| t.stopped)
            && reevaluated.accepted_vertex.is_none(),
        recorded_outcome: truth.as_ref().map(|t| t.outcome_of(&recorded)),
        reevaluated_outcome: truth.as_ref().map(|t| t.outcome_of(&reevaluated)),
        recorded,
        reevaluated,
        belief,
    };
    match damage {
        None => Ok(report),
        Some(error) => Err(ReplayLogError::Damaged {
            error,
            partial: Partial::Reevaluation(Box::new(report)),
        }),
    }
}

/// The log's corner matching ([`crate::corner_truth`]), if it has one; a record that does not
/// read is an error at its offset.
fn corner_truth_of(path: &Path, log: &LogReader) -> Result<Option<CornerTruth>, ReplayLogError> {
    let Some(record) = log
        .metadata()
        .iter()
        .find(|r| r.name == runlog::metadata::CORNER_TRUTH_RECORD)
    else {
        return Ok(None);
    };
    CornerTruth::from_record(&record.entries)
        .map(Some)
        .map_err(|why| ReplayLogError::Setup {
            path: path.to_owned(),
            offset: Some(record.offset),
            reason: format!(
                "metadata record {}: {why}",
                runlog::metadata::CORNER_TRUTH_RECORD
            ),
        })
}

impl CornerTruth {
    /// The outcome of a decision read from mapper events.
    fn outcome_of(&self, closing: &ClosingOutcome) -> Outcome {
        self.outcome(
            closing.accepted_vertex,
            closing.hypotheses.iter().map(|h| h.hypothesis),
        )
    }
}
