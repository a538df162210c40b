//! The loop-closing mapper: a state machine fed one corner event at a time, tying together the
//! map, odometry, hypotheses, evidence, Algorithm 1, the Dempster-Shafer engine and the decisions.
//!
//! Order of work for the corner event that reaches v_j (stated in full, with the total-conflict
//! policies, on [`Mapper`]):
//! 1. add vertex v_j and its pose (Sec. III-A); after an acceptance, nothing more;
//! 2. structural checks: reject every live H_i under which v_j's kind is wrong (conditioning);
//! 3. evidence from ℓ_j: L_i, z² (eq. 7), Φ (eq. 8), Φ_0, Algorithm 1, Dempster's rule (eq. 3);
//! 4. nth-lap merges on that evidence (Sec. V-B);
//! 5. decision: accept H_i if Bel({H_i}) > β (Sec. III-D);
//! 6. if none: new hypothesis at v_j? (kind, R^α; frame limit; eq. 5 expansion, eq. 6 support);
//! 7. decision again.

use hal::{CornerEvent, CornerKind};
use serde::{Deserialize, Serialize};

use crate::bpa::compute_bpa_as;
use crate::decision::{acceptable, LapCandidate, NthLapDetector};
use crate::dempster::{Combination, Mass, Set};
use crate::event::{
    dense_set_masses, set_masses, BeliefCause, EvidenceTest, HypothesisBelief, MapperEvent,
    RejectReason,
};
use crate::evidence::{corresponding_edges, goodness_of_fit, normalise};
use crate::hypothesis::{
    initial_support, start_in_region, Fate, HypothesisId, HypothesisRecord, HypothesisState,
};
use crate::map::{TopoMap, VertexId};
use crate::odometry::PoseEstimate;
use crate::params::{MapperParams, ParamError};
use crate::similarity::{self_similarity, SelfSimilarity};

/// The accepted loop closure (Sec. III-D).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Acceptance {
    /// The accepted hypothesis.
    pub hypothesis: HypothesisId,
    /// v_k, accepted as v_0.
    pub vertex: VertexId,
    /// Bel({H_k}) when accepted.
    pub belief: f64,
    /// The vertex the robot was at when the decision was made.
    pub at_vertex: VertexId,
}

/// Longest path length accepted from a corner event, metres: longer is garbage (and would let the
/// covariance overflow).
pub const MAX_PATH_LENGTH: f64 = 1e6;
/// Largest |heading change| accepted from a corner event, radians.
pub const MAX_HEADING_CHANGE: f64 = 1e3;

/// A corner event with values the mapper cannot use; the event is ignored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ObserveError {
    /// `path_length` is not a number in (0, 1e6] metres.
    #[error("corner event #{index}: path_length = {value} is not a length in (0, 1e6] metres")]
    PathLength {
        /// 1-based index of the event among all events given to the mapper.
        index: u64,
        /// The offending value.
        value: f64,
    },
    /// `heading_change` is not a number in [−1e3, 1e3] radians.
    #[error(
        "corner event #{index}: heading_change = {value} is not an angle in [-1e3, 1e3] radians"
    )]
    HeadingChange {
        /// 1-based index of the event among all events given to the mapper.
        index: u64,
        /// The offending value.
        value: f64,
    },
    /// `time` is not finite.
    #[error("corner event #{index}: time = {value} is not a finite time (seconds)")]
    Time {
        /// 1-based index of the event among all events given to the mapper.
        index: u64,
        /// The offending value.
        value: f64,
    },
}

/// A hypothesis in the frame: bit b of the global mass holds `live[b − 1]`.
#[derive(Clone, Copy, Debug)]
struct Live {
    id: HypothesisId,
    loop_length: usize,
    /// Index into `Mapper::made`.
    record: usize,
}

/// Where events go: nowhere on the quiet path.
struct Out<'a>(Option<&'a mut Vec<MapperEvent>>);

impl Out<'_> {
    fn on(&self) -> bool {
        self.0.is_some()
    }
    fn push(&mut self, f: impl FnOnce() -> MapperEvent) {
        if let Some(v) = self.0.as_mut() {
            v.push(f());
        }
    }
}

/// The evidential loop-closing mapper of Beevers & Huang (ICRA 2005).
///
/// # Order of work for the event that reaches v_j (edge e_j, measurement ℓ_j)
/// 1. Add e_j and v_j with its propagated pose (Sec. III-A) — event `Vertex`. If a hypothesis has
///    already been accepted, stop here: the loop is closed and later events only record vertices.
/// 2. Structural checks (Sec. I, III-A): under each live H_i, v_j is the place v_{j mod i}; if the
///    kinds differ H_i is rejected by Dempster conditioning on Θ \ {H_i} — `Rejected`, `Belief`.
/// 3. Evidence from ℓ_j for every live hypothesis (all were made at some v_i, i < j): L_i, z²,
///    Φ_i, Φ_0, normalisation (eqs. 7–8), Algorithm 1, combination with the global b.p.a. by
///    Dempster's rule (eq. 3) — `Evidence`, `Belief`.
/// 4. nth-lap detection on that evidence, merges (Sec. V-B) — `Merged`, `Belief`.
/// 5. Decision (Sec. III-D): accept H_i if Bel({H_i}) > β — `Accepted`.
/// 6. If nothing was accepted: does v_j start a hypothesis? Same kind as v_0 and v_0 ∈ R^α of v_j
///    (Sec. III-A). If the frame is at `max_frame`, first drop the least plausible live hypothesis
///    (`Dropped`, `Belief`); then expand the frame (eq. 5) and combine the initial support of eq. 6
///    — `HypothesisMade`, `Belief`.
/// 7. Decision again.
///
/// # Start vertex kind
/// Corner events report v_1, v_2, …; the kind of v_0 is not in the stream. [`Mapper::with_start_kind`]
/// gives it. With [`Mapper::new`] it is unknown: then "v_k structurally the same as v_0" cannot be
/// tested and hypotheses are made on the region test alone, and the structural check of a vertex
/// that corresponds to v_0 under H_i is made against v_i (the same place under H_i).
///
/// # Total conflict (documented policies; never NaN, never a panic)
/// - Evidence in total conflict with the global belief (Dempster's denominator 0): the global belief
///   is kept unchanged and the `Belief` event says `total_conflict: true`, `conflict: 1`.
/// - Initial support in total conflict: the expanded frame is kept without the support (flagged).
/// - Rejecting or dropping a hypothesis that held all the mass: the global belief becomes vacuous
///   over the remaining frame (nothing is known about the others), flagged.
///
/// # Fast path
/// [`Mapper::observe_quiet`] does the same work without building any event payload (no b.p.a.
/// lists, no names): for sweeps.
#[derive(Clone, Debug)]
pub struct Mapper {
    params: MapperParams,
    start_kind: Option<CornerKind>,
    map: TopoMap,
    /// Global b.p.a. over Θ = {N} ∪ live hypotheses.
    global: Mass,
    live: Vec<Live>,
    made: Vec<HypothesisRecord>,
    accepted: Option<Acceptance>,
    laps: NthLapDetector,
    /// Number of events given to the mapper, valid or not.
    seen: u64,
}

impl Mapper {
    /// A mapper at v_0 whose kind is unknown (see the module header); prefer
    /// [`Mapper::with_start_kind`] when the kind of the start corner is known.
    pub fn new(params: MapperParams) -> Result<Mapper, ParamError> {
        Self::build(params, None)
    }

    /// A mapper at a start vertex v_0 of kind `start`.
    pub fn with_start_kind(params: MapperParams, start: CornerKind) -> Result<Mapper, ParamError> {
        Self::build(params, Some(start))
    }

    fn build(params: MapperParams, start_kind: Option<CornerKind>) -> Result<Mapper, ParamError> {
        params.validate()?;
        // Frame {N}: nothing hypothesised yet. vacuous(1) cannot fail.
        let global = vacuous(1);
        Ok(Mapper {
            params,
            start_kind,
            map: TopoMap::new(start_kind),
            global,
            live: Vec::new(),
            made: Vec::new(),
            accepted: None,
            laps: NthLapDetector::new(),
            seen: 0,
        })
    }

    /// Feeds one corner event and pushes what happened into `events`, in order. An event with
    /// invalid values is ignored and reported as [`MapperEvent::InputRejected`].
    pub fn observe(&mut self, event: &CornerEvent, events: &mut Vec<MapperEvent>) {
        if let Err(e) = self.step(event, Out(Some(events))) {
            let index = self.seen;
            events.push(MapperEvent::InputRejected {
                index,
                reason: e.to_string(),
            });
        }
    }

    /// As [`Mapper::observe`], but an invalid event is returned as an error (and not reported in
    /// `events`).
    pub fn try_observe(
        &mut self,
        event: &CornerEvent,
        events: &mut Vec<MapperEvent>,
    ) -> Result<(), ObserveError> {
        self.step(event, Out(Some(events))).map(|_| ())
    }

    /// The fast path for sweeps: the same state changes as [`Mapper::observe`], no events built.
    /// Returns the acceptance if it happened at this event.
    pub fn observe_quiet(
        &mut self,
        event: &CornerEvent,
    ) -> Result<Option<Acceptance>, ObserveError> {
        self.step(event, Out(None))
    }

    /// The accepted loop closure, once there is one.
    pub fn accepted(&self) -> Option<&Acceptance> {
        self.accepted.as_ref()
    }

    /// The map: vertices, edges with their measurements, and the folded loop once accepted.
    pub fn map(&self) -> &TopoMap {
        &self.map
    }

    /// Live hypotheses in frame order (bit 1, 2, …) with Bel and Pl of their singletons.
    pub fn hypotheses(&self) -> Vec<HypothesisState> {
        self.live
            .iter()
            .enumerate()
            .map(|(i, h)| {
                let s: Set = 1 << (i + 1);
                HypothesisState {
                    hypothesis: h.id,
                    vertex: h.id.vertex(),
                    bel: self.global.bel(s),
                    pl: self.global.pl(s),
                    loop_length: h.loop_length,
                }
            })
            .collect()
    }

    /// Every hypothesis ever made, in the order made, with its fate.
    pub fn made(&self) -> &[HypothesisRecord] {
        &self.made
    }

    /// Sec. V-A entropy measures of what was seen so far (see [`crate::similarity`]).
    pub fn self_similarity(&self) -> SelfSimilarity {
        let kinds: Vec<CornerKind> = self.map.vertices()[1..]
            .iter()
            .filter_map(|v| v.kind)
            .collect();
        let lengths: Vec<f64> = self.map.edges().iter().map(|e| e.length).collect();
        self_similarity(&kinds, &lengths, &self.params.odometry)
    }

    /// The parameters.
    pub fn params(&self) -> &MapperParams {
        &self.params
    }

    /// The kind of v_0, if known.
    pub fn start_kind(&self) -> Option<CornerKind> {
        self.start_kind
    }

    /// The global b.p.a. over the current frame (bit b > 0 is `frame()[b − 1]`).
    pub fn global(&self) -> &Mass {
        &self.global
    }

    /// The live hypotheses in frame order: bit b > 0 holds `frame()[b − 1]`.
    pub fn frame(&self) -> Vec<HypothesisId> {
        self.live.iter().map(|h| h.id).collect()
    }

    /// Number of corner events given to the mapper so far, invalid ones included.
    pub fn events_seen(&self) -> u64 {
        self.seen
    }

    // ----------------------------------------------------------------------------------------

    fn validate(&self, ev: &CornerEvent) -> Result<(), ObserveError> {
        let index = self.seen;
        if !(ev.path_length > 0.0 && ev.path_length <= MAX_PATH_LENGTH) {
            return Err(ObserveError::PathLength {
                index,
                value: ev.path_length,
            });
        }
        if !(-MAX_HEADING_CHANGE..=MAX_HEADING_CHANGE).contains(&ev.heading_change) {
            return Err(ObserveError::HeadingChange {
                index,
                value: ev.heading_change,
            });
        }
        if !ev.time.is_finite() {
            return Err(ObserveError::Time {
                index,
                value: ev.time,
            });
        }
        Ok(())
    }

    fn step(
        &mut self,
        ev: &CornerEvent,
        mut out: Out<'_>,
    ) -> Result<Option<Acceptance>, ObserveError> {
        self.seen += 1;
        self.validate(ev)?;

        // 1. The new vertex and its pose (Sec. III-A: U_{v_j,v_0} by first-order propagation).
        let pose = self.map.last().pose.propagate_at(
            ev.path_length,
            ev.heading_change,
            ev.kind,
            &self.params.odometry,
        );
        let v = self
            .map
            .push(ev.kind, ev.path_length, ev.heading_change, ev.time, pose);
        out.push(|| MapperEvent::Vertex {
            vertex: v,
            kind: ev.kind,
            path_length: ev.path_length,
            heading_change: ev.heading_change,
            pose: pose.mean,
            covariance: pose.covariance,
        });
        if self.accepted.is_some() {
            // The loop is closed: no more decisions.
            return Ok(None);
        }

        // 2. Structural mismatches.
        self.structural_checks(v, ev.kind, &mut out);
        // 3.–4. Evidence from ℓ_j, then nth-lap merges.
        if !self.live.is_empty() {
            self.evidence(v, &mut out);
        }
        // 5. Decision.
        if let Some(a) = self.decide(v, &mut out) {
            return Ok(Some(a));
        }
        // 6. A new hypothesis at v_j?
        self.maybe_hypothesis(v, ev.kind, &pose, &mut out);
        // 7. Decision again.
        Ok(self.decide(v, &mut out))
    }

    /// Sec. I / III-A: under H_i, v_j is the place v_{j mod i}; a different kind rejects H_i.
    fn structural_checks(&mut self, v: VertexId, kind: CornerKind, out: &mut Out<'_>) {
        let j = v.index();
        loop {
            let mismatch = self.live.iter().enumerate().find_map(|(idx, h)| {
                let k = h.loop_length;
                let mut c = j % k;
                if c == 0 && self.start_kind.is_none() {
                    // v_0's kind is unknown; v_k is the same place under H_k (j > k here).
                    c = k;
                }
                let expected = self.map.vertex(VertexId(c as u32)).and_then(|x| x.kind)?;
                (expected != kind).then_some((idx, VertexId(c as u32), expected))
            });
            let Some((idx, corresponds_to, expected)) = mismatch else {
                break;
            };
            let h = self.live[idx];
            out.push(|| MapperEvent::Rejected {
                hypothesis: h.id,
                vertex: v,
                reason: RejectReason::StructuralMismatch {
                    corresponds_to,
                    expected,
                    found: kind,
                },
            });
            let (conflict, total) = self.remove_element(idx);
            self.made[h.record].fate = Fate::Rejected { at: v };
            if out.on() {
                let e = self.belief_event(v, BeliefCause::Rejection, conflict, total);
                out.push(|| e);
            }
        }
    }

    /// Removes the hypothesis at `live[idx]` (bit idx + 1) by Dempster conditioning; returns the
    /// conflict and whether it was total (then the belief becomes vacuous over the rest).
    fn remove_element(&mut self, idx: usize) -> (f64, bool) {
        let bit = idx + 1;
        let h = self.live.remove(idx);
        self.laps.forget(h.id);
        let frame = self.live.len() + 1;
        match self.global.condition_remove(bit) {
            Ok(Combination { mass, conflict }) => {
                self.global = mass;
                (conflict, false)
            }
            Err(_) => {
                // Total conflict: all mass was on the removed hypothesis alone.
                self.global = vacuous(frame);
                (1.0, true)
            }
        }
    }

    /// Sec. III-C: the b.p.a. of ℓ_j and its combination with the global belief; then Sec. V-B.
    fn evidence(&mut self, v: VertexId, out: &mut Out<'_>) {
        let j = v.index();
        let p = &self.params;
        let mut phi_raw = Vec::with_capacity(self.live.len());
        let mut tests = Vec::new();
        let mut lengths: Vec<f64> = Vec::new();
        for h in &self.live {
            lengths.clear();
            // L_i: every measurement of the physical edge e_j is under H_i.
            lengths
                .extend(corresponding_edges(j, h.loop_length).filter_map(|m| self.map.length(m)));
            let fit = goodness_of_fit(&lengths, &p.odometry, p.dof); // eqs. 7–8
            phi_raw.push(fit.phi);
            if out.on() {
                tests.push(EvidenceTest {
                    hypothesis: h.id,
                    n: fit.n,
                    mean: fit.mean,
                    sigma: fit.sigma,
                    z2: fit.z2,
                    phi: fit.phi,
                });
            }
        }
        let norm = normalise(&phi_raw); // Φ_0 and normalisation
        let frame = self.live.len() + 1;
        let dense = compute_bpa_as(&norm.phi, p.eta, p.bpa); // Algorithm 1
        if out.on() {
            let ids = self.frame();
            let bpa = dense_set_masses(&dense, &ids);
            let phi_pairs: Vec<(HypothesisId, f64)> =
                ids.iter().copied().zip(phi_raw.iter().copied()).collect();
            let phi0 = norm.phi0_raw;
            out.push(|| MapperEvent::Evidence {
                vertex: v,
                phi_raw: phi_pairs,
                phi0,
                bpa,
                tests,
            });
        }
        // Algorithm 1 always yields a valid b.p.a. (proptest in `bpa`); should the engine still
        // refuse it, the measurement is treated as no evidence (vacuous).
        let bpa = Mass::from_dense(frame, dense).unwrap_or_else(|_| vacuous(frame));
        let (conflict, total) = match self.global.combine(&bpa) {
            // eq. 3
            Ok(Combination { mass, conflict }) => {
                self.global = mass;
                (conflict, false)
            }
            Err(_) => (1.0, true), // policy: keep the previous global belief
        };
        if out.on() {
            let e = self.belief_event(v, BeliefCause::Evidence, conflict, total);
            out.push(|| e);
        }

        // Sec. V-B: nth-lap detection on this measurement's supports.
        let candidates: Vec<LapCandidate> = self
            .live
            .iter()
            .zip(&phi_raw)
            .map(|(h, &phi)| LapCandidate {
                hypothesis: h.id,
                loop_length: h.loop_length,
                phi,
            })
            .collect();
        let merges = self.laps.record(&candidates, &self.params.nth_lap);
        for (from, into) in merges {
            let (Some(fi), Some(ii)) = (self.position(from), self.position(into)) else {
                continue;
            };
            // Sec. V-B: the first hypothesis is assigned the belief in the second, which leaves
            // the frame.
            match self.global.merge(fi + 1, ii + 1) {
                Ok(m) => self.global = m,
                Err(_) => continue, // cannot happen for two distinct live bits
            }
            let h = self.live.remove(fi);
            self.laps.forget(h.id);
            self.made[h.record].fate = Fate::Merged { into, at: v };
            out.push(|| MapperEvent::Merged {
                from,
                into,
                vertex: v,
            });
            if out.on() {
                let e = self.belief_event(v, BeliefCause::Merge, 0.0, false);
                out.push(|| e);
            }
        }
    }

    fn position(&self, id: HypothesisId) -> Option<usize> {
        self.live.iter().position(|h| h.id == id)
    }

    /// Sec. III-D: accept H_i when Bel({H_i}) > β.
    fn decide(&mut self, v: VertexId, out: &mut Out<'_>) -> Option<Acceptance> {
        let (bit, belief) = acceptable(&self.global, self.params.beta)?;
        let h = self.live[bit - 1];
        let a = Acceptance {
            hypothesis: h.id,
            vertex: h.id.vertex(),
            belief,
            at_vertex: v,
        };
        self.made[h.record].fate = Fate::Accepted { at: v };
        self.accepted = Some(a);
        self.map.close(h.loop_length);
        out.push(|| MapperEvent::Accepted {
            hypothesis: a.hypothesis,
            vertex: a.vertex,
            at_vertex: v,
            belief,
        });
        Some(a)
    }

    /// Sec. III-A/B: make H_j if v_j is of v_0's kind and v_0 ∈ R^α of v_j; eq. 5 then eq. 6.
    fn maybe_hypothesis(
        &mut self,
        v: VertexId,
        kind: CornerKind,
        pose: &PoseEstimate,
        out: &mut Out<'_>,
    ) {
        if self.start_kind.is_some_and(|s| s != kind) {
            return;
        }
        let region = start_in_region(pose, self.params.alpha); // Sec. III-A
        if !region.inside {
            return;
        }
        // Frame limit: drop the least plausible live hypothesis first.
        if self.live.len() + 1 >= self.params.max_frame {
            let pls: Vec<f64> = (1..=self.live.len())
                .map(|b| self.global.pl(1 << b))
                .collect();
            // Least plausible; ties go to the earliest (lowest bit).
            let mut idx = 0;
            for (i, &pl) in pls.iter().enumerate() {
                if pl < pls[idx] {
                    idx = i;
                }
            }
            let pl = pls[idx];
            let h = self.live[idx];
            out.push(|| MapperEvent::Dropped {
                hypothesis: h.id,
                vertex: v,
                pl,
            });
            let (conflict, total) = self.remove_element(idx);
            self.made[h.record].fate = Fate::Dropped { at: v };
            if out.on() {
                let e = self.belief_event(v, BeliefCause::Drop, conflict, total);
                out.push(|| e);
            }
        }
        // eq. 5: every focal element containing N also gets H_j.
        let Ok(expanded) = self.global.expand() else {
            return; // FrameFull cannot happen: max_frame <= MAX_FRAME.
        };
        self.global = expanded;
        let id = HypothesisId(v.0);
        let record = self.made.len();
        self.live.push(Live {
            id,
            loop_length: v.index(),
            record,
        });
        let frame = self.live.len() + 1;
        let bit = frame - 1;
        // eq. 6: m({H_j}) = P(v_0 within r* of v_j); the rest on Θ; Dempster's rule.
        let support = initial_support(pose, self.params.r_star);
        let (conflict, total) = match Mass::simple_support(frame, 1 << bit, support)
            .and_then(|s| self.global.combine(&s))
        {
            Ok(Combination { mass, conflict }) => {
                self.global = mass;
                (conflict, false)
            }
            Err(_) => (1.0, true), // policy: keep the expanded belief without the support
        };
        self.made.push(HypothesisRecord {
            hypothesis: id,
            vertex: v,
            loop_length: v.index(),
            mahalanobis2: region.mahalanobis2,
            initial_support: support,
            fate: Fate::Live,
        });
        out.push(|| MapperEvent::HypothesisMade {
            hypothesis: id,
            vertex: v,
            start: VertexId::START,
            mahalanobis2: region.mahalanobis2,
            initial_support: support,
        });
        if out.on() {
            let e = self.belief_event(v, BeliefCause::NewHypothesis, conflict, total);
            out.push(|| e);
        }
    }

    fn belief_event(
        &self,
        v: VertexId,
        cause: BeliefCause,
        conflict: f64,
        total_conflict: bool,
    ) -> MapperEvent {
        let ids = self.frame();
        let mut frame = Vec::with_capacity(ids.len() + 1);
        frame.push(None);
        frame.extend(ids.iter().copied().map(Some));
        MapperEvent::Belief {
            vertex: v,
            cause,
            frame,
            global: set_masses(&self.global, &ids),
            conflict,
            total_conflict,
            hypotheses: self
                .hypotheses()
                .into_iter()
                .map(|h| HypothesisBelief {
                    hypothesis: h.hypothesis,
                    bel: h.bel,
                    pl: h.pl,
                })
                .collect(),
            bel_none: self.global.bel(1),
            pl_none: self.global.pl(1),
        }
    }
}

/// The vacuous b.p.a. over a frame of `frame` elements; 1 <= frame <= max_frame <= MAX_FRAME by
/// construction of the mapper, so this cannot fail.
fn vacuous(frame: usize) -> Mass {
    Mass::vacuous(frame).expect("1 <= frame <= MAX_FRAME by construction")
}
