//! A trace of one idealised run: every input event with its ground truth and every mapper event, as
//! JSON lines (format in `docs/trace-format.md`), and the belief in each hypothesis against the
//! measurement number as an SVG chart like the inset of Fig. 5.

use std::collections::BTreeMap;
use std::io::Write;

use mapper::{HypothesisId, MapperEvent, MapperParams};
use serde::Serialize;
use world::Circuit;

use crate::ideal_run::{run_ideal, IdealRun, RunLimits};
use crate::plot::{LineChart, Series};
use crate::sweep::{cell_params, error_model, RStar};
use crate::{TestbedError, Variant};

/// One line of a trace file.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum TraceLine {
    /// First line: what was run.
    Header {
        /// Trace format version.
        format: u32,
        /// World name.
        world: String,
        /// σ% of the simulated odometry error.
        sigma_percent: f64,
        /// Run seed.
        seed: u64,
        /// Mapper variant.
        variant: Variant,
        /// Corners in one lap of the world.
        corners_per_lap: usize,
        /// Mapper parameters.
        params: MapperParams,
    },
    /// A corner event fed to the mapper, with its ground truth.
    Step {
        /// Measurement number = index of the vertex created.
        step: u32,
        /// The event as measured.
        input: hal::CornerEvent,
        /// The true corner reached (index into the world's circuit; 0 is the start).
        true_corner: usize,
        /// Lap of the world, from 0.
        lap: usize,
    },
    /// Something the mapper did at that step.
    Mapper {
        /// Measurement number.
        step: u32,
        /// The mapper event.
        event: MapperEvent,
    },
    /// Last line: the scored result.
    Result {
        /// The run's result.
        result: IdealRun,
    },
}

/// A recorded run.
#[derive(Clone, Debug)]
pub struct Trace {
    /// Every line, in order.
    pub lines: Vec<TraceLine>,
    /// The result (also the last line).
    pub result: IdealRun,
}

/// Trace format version written in the header.
pub const TRACE_FORMAT: u32 = 1;

/// What one traced run is: a world, the simulated error, the mapper and the seed.
#[derive(Clone, Debug)]
pub struct TraceSpec<'a> {
    /// World name (for the header).
    pub world: &'a str,
    /// Its ground-truth circumnavigation.
    pub circuit: &'a Circuit,
    /// σ% of the simulated odometry error.
    pub sigma_percent: f64,
    /// Turn error as a multiple of σ% (see [`crate::sweep::SweepConfig::turn_scale`]).
    pub turn_scale: f64,
    /// Mapper variant.
    pub variant: Variant,
    /// Mapper parameters other than the variant, r* and the error model.
    pub base_params: MapperParams,
    /// How r* is chosen.
    pub r_star: RStar,
    /// Run seed.
    pub seed: u64,
    /// When the run gives up.
    pub limits: RunLimits,
}

/// Run one idealised run and keep everything (in memory: for a long run, [`trace_ideal_to`]
/// writes the lines as they come instead).
pub fn trace_ideal(spec: &TraceSpec<'_>) -> Result<Trace, TestbedError> {
    let mut lines = Vec::new();
    let result = run_traced(spec, &mut |line| lines.push(line))?;
    Ok(Trace { lines, result })
}

/// Run one idealised run, writing each line as JSON to `out` as it is produced, and keep only
/// the result and the belief curves (so memory does not grow with the trace). After a write
/// error the run goes on unwritten and [`TraceError::Write`] is returned at its end; a run that
/// cannot start is [`TraceError::Run`].
pub fn trace_ideal_to(
    spec: &TraceSpec<'_>,
    mut out: impl Write,
) -> Result<(IdealRun, BeliefCurves), TraceError> {
    let mut curves = BeliefCurves::default();
    let mut failed = None;
    let result = run_traced(spec, &mut |line| {
        if let TraceLine::Mapper { step, event } = &line {
            curves.add(*step, event);
        }
        if failed.is_none() {
            let written = serde_json::to_writer(&mut out, &line)
                .map_err(std::io::Error::from)
                .and_then(|()| out.write_all(b"\n"));
            failed = written.err();
        }
    })
    .map_err(TraceError::Run)?;
    match failed {
        None => out.flush().map_err(TraceError::Write)?,
        Some(e) => return Err(TraceError::Write(e)),
    }
    Ok((result, curves))
}

/// Why [`trace_ideal_to`] failed.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    /// The run could not start (bad parameters).
    #[error(transparent)]
    Run(TestbedError),
    /// Writing a line failed (the run went on to its end, unwritten).
    #[error("writing the trace: {0}")]
    Write(std::io::Error),
}

/// The run of [`trace_ideal`] and [`trace_ideal_to`], each line handed to `line` in order.
fn run_traced(
    spec: &TraceSpec<'_>,
    line: &mut dyn FnMut(TraceLine),
) -> Result<IdealRun, TestbedError> {
    let TraceSpec {
        world,
        circuit,
        sigma_percent,
        turn_scale,
        variant,
        ref base_params,
        r_star,
        seed,
        limits,
    } = *spec;
    let noise = error_model(sigma_percent, turn_scale);
    let params = cell_params(base_params, r_star, circuit, variant, noise);
    params.validate().map_err(TestbedError::Params)?;
    line(TraceLine::Header {
        format: TRACE_FORMAT,
        world: world.to_string(),
        sigma_percent,
        seed,
        variant,
        corners_per_lap: circuit.corners.len(),
        params: params.clone(),
    });
    let result = run_ideal(
        circuit,
        noise,
        &params,
        seed,
        limits,
        Some(&mut |view| {
            line(TraceLine::Step {
                step: view.step,
                input: view.input.event,
                true_corner: view.input.corner,
                lap: view.input.lap,
            });
            for e in view.events {
                line(TraceLine::Mapper {
                    step: view.step,
                    event: e.clone(),
                });
            }
        }),
    )?;
    line(TraceLine::Result {
        result: result.clone(),
    });
    Ok(result)
}

impl Trace {
    /// Write as JSON lines.
    pub fn write_jsonl(&self, mut out: impl Write) -> std::io::Result<()> {
        for line in &self.lines {
            serde_json::to_writer(&mut out, line)?;
            out.write_all(b"\n")?;
        }
        out.flush()
    }

    /// Bel({H}) of every hypothesis against the measurement number, with β as a reference line.
    #[must_use]
    pub fn belief_chart(&self, title: &str, beta: f64) -> LineChart {
        belief_chart(
            self.lines.iter().filter_map(|line| match line {
                TraceLine::Mapper { step, event } => Some((*step, event)),
                _ => None,
            }),
            title,
            beta,
        )
    }
}

/// Bel({H}) of every hypothesis against the measurement number (the step at which each mapper
/// event was emitted), with β as a dashed reference line — the inset of Fig. 5.
#[must_use]
pub fn belief_chart<'a>(
    events: impl IntoIterator<Item = (u32, &'a MapperEvent)>,
    title: &str,
    beta: f64,
) -> LineChart {
    let mut curves = BeliefCurves::default();
    for (step, event) in events {
        curves.add(step, event);
    }
    curves.chart(title, beta)
}

/// The curves of [`belief_chart`], built one mapper event at a time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BeliefCurves {
    /// Hypothesis id -> its curve; BTreeMap keeps the legend order deterministic.
    series: BTreeMap<HypothesisId, Series>,
    last_step: u32,
}

impl BeliefCurves {
    /// Take in the mapper event emitted at measurement `step`.
    pub fn add(&mut self, step: u32, event: &MapperEvent) {
        self.last_step = self.last_step.max(step);
        match event {
            MapperEvent::HypothesisMade {
                hypothesis, vertex, ..
            } => {
                self.series.insert(
                    *hypothesis,
                    Series {
                        name: format!("H{} (v{} = v0)", vertex.0, vertex.0),
                        points: Vec::new(),
                    },
                );
            }
            MapperEvent::Belief { hypotheses, .. } => {
                for h in hypotheses {
                    if let Some(s) = self.series.get_mut(&h.hypothesis) {
                        // Several Belief events can share a step (evidence, then a new
                        // hypothesis): keep the latest value for that step.
                        let x = f64::from(step);
                        if s.points.last().is_some_and(|p| p.0 == x) {
                            s.points.pop();
                        }
                        s.points.push((x, h.bel));
                    }
                }
            }
            _ => {}
        }
    }

    /// The chart, with β as a dashed reference line.
    #[must_use]
    pub fn chart(self, title: &str, beta: f64) -> LineChart {
        LineChart {
            title: title.to_string(),
            x_label: "measurement (vertex) number".into(),
            y_label: "belief Bel({H})".into(),
            x_range: (0.0, f64::from(self.last_step.max(1))),
            y_range: (0.0, 1.0),
            series: self.series.into_values().collect(),
            reference_lines: vec![(beta, format!("β = {beta}"))],
        }
    }
}
