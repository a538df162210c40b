//! What the mapper reports: one [`MapperEvent`] per thing that happened, in order. Traces, logs and
//! plots are made from this stream; the algorithm itself never prints.
//!
//! Serialised (JSON) internally tagged: `{"event": "hypothesis_made", "hypothesis": 4, …}`. Sets of
//! the frame are given both as the engine's bitmask (`mask`, valid for the frame of that event) and
//! by name (`["N", "H4"]`, stable across frame changes).

use hal::CornerKind;
use serde::{Deserialize, Serialize};

use crate::dempster::{Mass, Set};
use crate::hypothesis::HypothesisId;
use crate::map::VertexId;

/// One focal element of a b.p.a.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SetMass {
    /// Members by name: "N" for "none of the current hypotheses", `"H<k>"` for H_k.
    pub set: Vec<String>,
    /// The same set as a bitmask of the event's frame (bit 0 = N).
    pub mask: u32,
    /// m(set).
    pub mass: f64,
}

/// Belief and plausibility of one live hypothesis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HypothesisBelief {
    /// The hypothesis.
    pub hypothesis: HypothesisId,
    /// Bel({H}) (eq. 1).
    pub bel: f64,
    /// Pl({H}) (eq. 2).
    pub pl: f64,
}

/// Goodness of fit of one hypothesis for one measurement (eqs. 7–8).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvidenceTest {
    /// The hypothesis H_i.
    pub hypothesis: HypothesisId,
    /// |L_i|.
    pub n: usize,
    /// ℓ̂, metres.
    pub mean: f64,
    /// σ̂, metres.
    pub sigma: f64,
    /// z² (eq. 7).
    pub z2: f64,
    /// Φ_i (eq. 8), before normalisation.
    pub phi: f64,
}

/// Why a hypothesis was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum RejectReason {
    /// Under the hypothesis the new vertex is the same place as `corresponds_to`, whose kind
    /// differs (Sec. I, III: "structural mismatch").
    StructuralMismatch {
        /// The earlier vertex it should be.
        corresponds_to: VertexId,
        /// That vertex's kind.
        expected: CornerKind,
        /// The new vertex's kind.
        found: CornerKind,
    },
}

/// What changed the global belief, for [`MapperEvent::Belief`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BeliefCause {
    /// Conditioning away a structurally rejected hypothesis.
    Rejection,
    /// Combination with the b.p.a. of a path-length measurement (Sec. III-C).
    Evidence,
    /// An nth-lap merge (Sec. V-B).
    Merge,
    /// Dropping the least plausible hypothesis at the frame limit.
    Drop,
    /// Frame expansion (eq. 5) and combination with the initial support (eq. 6).
    NewHypothesis,
}

/// Everything the mapper reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum MapperEvent {
    /// A corner event was recorded as vertex `vertex` at the end of edge e_vertex.
    Vertex {
        /// The new vertex v_j.
        vertex: VertexId,
        /// Its corner kind.
        kind: CornerKind,
        /// Measured length of the edge just travelled, metres.
        path_length: f64,
        /// Measured heading change at the vertex, radians.
        heading_change: f64,
        /// Pose relative to v_0 (x, y, θ).
        pose: [f64; 3],
        /// Covariance of the pose.
        covariance: [[f64; 3]; 3],
    },
    /// A new hypothesis H_k ≡ "v_k = v_0" (Sec. III-A).
    HypothesisMade {
        /// Its id.
        hypothesis: HypothesisId,
        /// v_k.
        vertex: VertexId,
        /// v_0.
        start: VertexId,
        /// d² of v_0 under U_{v_k,v_0}.
        mahalanobis2: f64,
        /// m({H_k}) of eq. 6.
        initial_support: f64,
    },
    /// The b.p.a. of the measurement of the edge ending at `vertex` (Sec. III-C, Algorithm 1).
    Evidence {
        /// The vertex the measured edge ends at.
        vertex: VertexId,
        /// Φ_i of every live hypothesis, before normalisation (eq. 8).
        phi_raw: Vec<(HypothesisId, f64)>,
        /// Φ_0 = 1 − max Φ_i, before normalisation.
        phi0: f64,
        /// The b.p.a. of Algorithm 1 (focal elements, sorted by mask).
        bpa: Vec<SetMass>,
        /// The fits behind `phi_raw`.
        tests: Vec<EvidenceTest>,
    },
    /// The global belief after an operation on it.
    Belief {
        /// The vertex being processed.
        vertex: VertexId,
        /// What changed it.
        cause: BeliefCause,
        /// Bit → hypothesis; bit 0 is `None` (N).
        frame: Vec<Option<HypothesisId>>,
        /// The global b.p.a. (focal elements, sorted by mask).
        global: Vec<SetMass>,
        /// Conflict K of the operation (eq. 3's normalised-away mass; 0 for a merge).
        conflict: f64,
        /// True if the operation was in total conflict and the documented fallback was used (see
        /// [`crate::Mapper`]); then `conflict` is 1.
        total_conflict: bool,
        /// Bel and Pl of every live hypothesis.
        hypotheses: Vec<HypothesisBelief>,
        /// Bel({N}).
        bel_none: f64,
        /// Pl({N}).
        pl_none: f64,
    },
    /// A hypothesis was rejected and conditioned away.
    Rejected {
        /// The rejected hypothesis.
        hypothesis: HypothesisId,
        /// The vertex that contradicted it.
        vertex: VertexId,
        /// Why.
        reason: RejectReason,
    },
    /// nth-lap merge (Sec. V-B): `from`'s belief went to `into`; `from` left the frame.
    Merged {
        /// The later, nth-lap hypothesis.
        from: HypothesisId,
        /// The earlier hypothesis it is a lap of.
        into: HypothesisId,
        /// The vertex being processed.
        vertex: VertexId,
    },
    /// Frame limit reached: the least plausible hypothesis was dropped (conditioned away).
    Dropped {
        /// The dropped hypothesis.
        hypothesis: HypothesisId,
        /// The vertex being processed.
        vertex: VertexId,
        /// Its plausibility when dropped.
        pl: f64,
    },
    /// A hypothesis was accepted (Sec. III-D): Bel({H}) > β. The loop is closed.
    Accepted {
        /// The accepted hypothesis.
        hypothesis: HypothesisId,
        /// v_k, now known to be v_0.
        vertex: VertexId,
        /// The vertex at which the decision was made.
        at_vertex: VertexId,
        /// Bel({H}) at acceptance.
        belief: f64,
    },
    /// A corner event with invalid values was ignored (the map is unchanged).
    InputRejected {
        /// 1-based index of the ignored event among all events given to `observe`.
        index: u64,
        /// What was wrong.
        reason: String,
    },
}

/// Names of the members of `set` for a frame whose bit b > 0 holds `frame[b − 1]`.
pub(crate) fn set_names(set: Set, frame: &[HypothesisId]) -> Vec<String> {
    let mut out = Vec::with_capacity(set.count_ones() as usize);
    let mut bits = set;
    while bits != 0 {
        let b = bits.trailing_zeros() as usize;
        if b == 0 {
            out.push("N".to_string());
        } else if let Some(h) = frame.get(b - 1) {
            out.push(h.to_string());
        } else {
            out.push(format!("?{b}"));
        }
        bits &= bits - 1;
    }
    out
}

/// The focal elements of `mass` as [`SetMass`]es.
pub(crate) fn set_masses(mass: &Mass, frame: &[HypothesisId]) -> Vec<SetMass> {
    mass.focal()
        .into_iter()
        .map(|(mask, m)| SetMass {
            set: set_names(mask, frame),
            mask,
            mass: m,
        })
        .collect()
}

/// The focal elements of a dense b.p.a. as [`SetMass`]es (zero entries skipped).
pub(crate) fn dense_set_masses(dense: &[f64], frame: &[HypothesisId]) -> Vec<SetMass> {
    dense
        .iter()
        .enumerate()
        .filter(|&(_, &m)| m > 0.0)
        .map(|(mask, &m)| SetMass {
            set: set_names(mask as Set, frame),
            mask: mask as u32,
            mass: m,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_json_shape() {
        let frame = [HypothesisId(4), HypothesisId(9)];
        assert_eq!(set_names(0b101, &frame), vec!["N", "H9"]);
        let e = MapperEvent::Merged {
            from: HypothesisId(8),
            into: HypothesisId(4),
            vertex: VertexId(10),
        };
        let j = serde_json::to_string(&e).unwrap();
        assert_eq!(j, r#"{"event":"merged","from":8,"into":4,"vertex":10}"#);
        let back: MapperEvent = serde_json::from_str(&j).unwrap();
        assert_eq!(back, e);
        let r = MapperEvent::Rejected {
            hypothesis: HypothesisId(3),
            vertex: VertexId(5),
            reason: RejectReason::StructuralMismatch {
                corresponds_to: VertexId(2),
                expected: CornerKind::Interior,
                found: CornerKind::Exterior,
            },
        };
        let j = serde_json::to_string(&r).unwrap();
        assert!(
            j.contains(r#""reason":{"reason":"structural_mismatch""#),
            "{j}"
        );
        assert_eq!(serde_json::from_str::<MapperEvent>(&j).unwrap(), r);
    }
}
