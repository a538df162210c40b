//! One run of the paper's simulated experiment (Sec. IV): the idealised traversal of a world's
//! ground truth, fed corner by corner to the mapper until a hypothesis is accepted or a lap limit
//! is reached, then scored against the truth.

use mapper::{Mapper, MapperEvent, MapperParams, SelfSimilarity};
use serde::{Deserialize, Serialize};
use sim::ideal::{IdealNoise, IdealStep, IdealTraversal};
use world::Circuit;

use crate::{Outcome, TestbedError};

/// When a run gives up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunLimits {
    /// Laps of the world after which a run with nothing accepted ends as undecided (or
    /// correct-never-made).
    pub max_laps: u32,
}

impl Default for RunLimits {
    fn default() -> Self {
        Self { max_laps: 10 }
    }
}

/// The closure a run accepted, with its ground truth.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AcceptedClosure {
    /// Index of the accepted vertex `v_k` (hypothesis `v_k = v_0`).
    pub vertex: u32,
    /// The true corner (index into the circuit) that `v_k` is; 0 is the start corner.
    pub true_corner: usize,
    /// Belief `Bel({H_k})` at acceptance.
    pub belief: f64,
    /// The vertex at which the decision was taken (the number of measurements so far).
    pub at_vertex: u32,
}

/// Result of one idealised run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IdealRun {
    /// How the run ended.
    pub outcome: Outcome,
    /// Corner events fed to the mapper.
    pub steps: u32,
    /// Corners in one lap of the world.
    pub corners_per_lap: u32,
    /// The accepted closure, if any.
    pub accepted: Option<AcceptedClosure>,
    /// Hypotheses made in the run.
    pub hypotheses_made: u32,
    /// Whether a hypothesis at the start corner was ever made.
    pub correct_made: bool,
    /// Vertex at which the first correct hypothesis was made.
    pub first_correct_made_at: Option<u32>,
    /// Self-similarity of what the robot had seen when the run ended (Sec. V-A).
    pub self_similarity: SelfSimilarity,
}

/// What a step observer is told: the input event, its ground truth, and the mapper's events.
pub struct StepView<'a> {
    /// Step number, 1-based: the vertex this event created.
    pub step: u32,
    /// The simulator's step (event with ground truth).
    pub input: &'a IdealStep,
    /// What the mapper did with it.
    pub events: &'a [MapperEvent],
}

/// Run one idealised traversal.
///
/// `observe`, if given, is called after every step with the mapper's full event stream; without it
/// the mapper runs its quiet fast path (the same decisions, no event payloads built).
pub fn run_ideal(
    circuit: &Circuit,
    noise: IdealNoise,
    params: &MapperParams,
    seed: u64,
    limits: RunLimits,
    mut observe: Option<&mut dyn FnMut(&StepView<'_>)>,
) -> Result<IdealRun, TestbedError> {
    if limits.max_laps == 0 {
        return Err(TestbedError::NoLaps);
    }
    let n = circuit.corners.len();
    // The robot starts at a corner and knows its kind (v_0 is never reported by an event).
    let start_kind = circuit
        .corners
        .first()
        .map(|c| c.kind)
        .ok_or(TestbedError::EmptySweep("a world without corners"))?;
    let mut mapper =
        Mapper::with_start_kind(params.clone(), start_kind).map_err(TestbedError::Params)?;
    // truth[i] = true corner of vertex v_i; v_0 is the start corner.
    let max_steps = n.saturating_mul(limits.max_laps as usize);
    // Most runs end long before the lap limit, which may be huge: reserve for a few laps only.
    let mut truth = Vec::with_capacity(max_steps.min(n.saturating_mul(16)) + 1);
    truth.push(0usize);
    let mut events = Vec::new();
    for step in IdealTraversal::new(circuit, noise, seed).take(max_steps) {
        truth.push(step.corner);
        if let Some(observe) = observe.as_mut() {
            events.clear();
            mapper
                .try_observe(&step.event, &mut events)
                .map_err(TestbedError::Observe)?;
            observe(&StepView {
                step: (truth.len() - 1) as u32,
                input: &step,
                events: &events,
            });
        } else {
            mapper
                .observe_quiet(&step.event)
                .map_err(TestbedError::Observe)?;
        }
        if mapper.accepted().is_some() {
            break;
        }
    }

    let steps = (truth.len() - 1) as u32;
    let accepted = mapper.accepted().map(|a| {
        let vertex = a.vertex.0;
        AcceptedClosure {
            vertex,
            true_corner: truth[vertex as usize],
            belief: a.belief,
            at_vertex: a.at_vertex.0,
        }
    });
    let made = mapper.made();
    let first_correct_made_at = made
        .iter()
        .find(|h| truth[h.vertex.0 as usize] == 0)
        .map(|h| h.vertex.0);
    let outcome = Outcome::score(
        accepted.map(|a| a.true_corner == 0),
        first_correct_made_at.is_some(),
    );
    Ok(IdealRun {
        outcome,
        steps,
        corners_per_lap: n as u32,
        accepted,
        hypotheses_made: made.len() as u32,
        correct_made: first_correct_made_at.is_some(),
        first_correct_made_at,
        self_similarity: mapper.self_similarity(),
    })
}
