//! The topological map (Sec. I): vertices are corners (their one feature is the corner kind),
//! edges are the wall-following paths between consecutive corners, each with its measured length.
//!
//! The robot circumnavigates, so before a loop is closed the map is the chain v_0, e_1, v_1, e_2, …
//! in the order of travel: corner event i creates edge e_i = (v_{i−1}, v_i) and vertex v_i. Each
//! vertex carries its first-order pose estimate relative to v_0 ([`PoseEstimate`]).
//!
//! Once a hypothesis H_k ("v_k = v_0") is accepted, the chain folds onto a loop of k places:
//! vertex v_j is place v_{j mod k} and edge e_j is physical edge ((j − 1) mod k) + 1, so each
//! physical edge lists *every* measurement taken of it ([`TopoMap::closure`]).

use hal::CornerKind;
use serde::{Deserialize, Serialize};

use crate::odometry::PoseEstimate;

/// Vertex index: v_0 = `VertexId(0)`; the i-th corner event creates `VertexId(i)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct VertexId(pub u32);

impl VertexId {
    /// The start vertex v_0.
    pub const START: VertexId = VertexId(0);

    /// The index as a `usize`.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A corner of the map.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Vertex {
    /// Its index.
    pub id: VertexId,
    /// Corner kind; `None` only for v_0 when the mapper was not told the start vertex's kind.
    pub kind: Option<CornerKind>,
    /// Pose relative to v_0 (the density U_{v_i,v_0} of Sec. III-A).
    pub pose: PoseEstimate,
    /// Time of validity of the corner event (back-end clock, seconds); 0 for v_0.
    pub time: f64,
}

/// A traversed edge e_j = (v_{j−1}, v_j) with its odometry measurements.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Edge {
    /// Edge index j >= 1 (e_j ends at vertex v_j).
    pub index: u32,
    /// Start vertex v_{j−1}.
    pub from: VertexId,
    /// End vertex v_j.
    pub to: VertexId,
    /// Measured path length ℓ_j, metres.
    pub length: f64,
    /// Measured heading change at v_j, radians.
    pub heading_change: f64,
}

/// The map folded onto the accepted loop: k places and k physical edges.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LoopClosure {
    /// Number of edges in the loop (the accepted hypothesis H_k has k = `loop_length`).
    pub loop_length: usize,
    /// The physical edges, in travel order from v_0.
    pub edges: Vec<LoopEdge>,
}

/// One physical edge of the closed loop, with every measurement taken of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LoopEdge {
    /// Place at the start (a vertex of the first lap, v_0 … v_{k−1}).
    pub from: VertexId,
    /// Place at the end (v_1 … v_{k−1}, then v_0).
    pub to: VertexId,
    /// Indices j of the traversals e_j of this edge.
    pub traversals: Vec<u32>,
    /// The measured lengths of those traversals, metres.
    pub lengths: Vec<f64>,
    /// Mean of `lengths` (the estimate ℓ̂ of eq. 7), metres.
    pub mean_length: f64,
}

/// Vertices and edges in travel order, plus the loop once one is accepted.
///
/// Invariants (checked when deserialising): v_0 is present, vertex i has id i, edge e_j joins
/// v_{j−1} to v_j for every vertex j >= 1, and an accepted loop length is in 1 ..= number of edges.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawTopoMap")]
pub struct TopoMap {
    vertices: Vec<Vertex>,
    edges: Vec<Edge>,
    loop_length: Option<usize>,
}

/// The serialised form of a [`TopoMap`], validated into one.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTopoMap {
    vertices: Vec<Vertex>,
    edges: Vec<Edge>,
    loop_length: Option<usize>,
}

/// A serialised map that breaks an invariant of [`TopoMap`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid topological map: {0}")]
pub struct MapError(String);

impl TryFrom<RawTopoMap> for TopoMap {
    type Error = MapError;

    fn try_from(raw: RawTopoMap) -> Result<Self, MapError> {
        if raw.vertices.is_empty() {
            return Err(MapError("no start vertex v_0".into()));
        }
        if raw.edges.len() + 1 != raw.vertices.len() {
            return Err(MapError(format!(
                "{} vertices need {} edges, found {}",
                raw.vertices.len(),
                raw.vertices.len() - 1,
                raw.edges.len()
            )));
        }
        for (i, v) in raw.vertices.iter().enumerate() {
            if v.id.index() != i {
                return Err(MapError(format!("vertex {i} has id {}", v.id.0)));
            }
        }
        for (i, e) in raw.edges.iter().enumerate() {
            let j = i as u32 + 1;
            if e.index != j || e.from != VertexId(j - 1) || e.to != VertexId(j) {
                return Err(MapError(format!(
                    "edge {j} must join v_{} to v_{j}, found index {} from v_{} to v_{}",
                    j - 1,
                    e.index,
                    e.from.0,
                    e.to.0
                )));
            }
        }
        if let Some(k) = raw.loop_length {
            if k == 0 || k > raw.edges.len() {
                return Err(MapError(format!(
                    "loop length {k} is not in 1 ..= {} (the number of edges)",
                    raw.edges.len()
                )));
            }
        }
        Ok(TopoMap {
            vertices: raw.vertices,
            edges: raw.edges,
            loop_length: raw.loop_length,
        })
    }
}

impl TopoMap {
    /// A map holding only v_0 (at the origin, kind `start_kind`).
    pub fn new(start_kind: Option<CornerKind>) -> Self {
        Self {
            vertices: vec![Vertex {
                id: VertexId::START,
                kind: start_kind,
                pose: PoseEstimate::origin(),
                time: 0.0,
            }],
            edges: Vec::new(),
            loop_length: None,
        }
    }

    /// All vertices v_0 … v_n.
    pub fn vertices(&self) -> &[Vertex] {
        &self.vertices
    }

    /// All traversed edges e_1 … e_n (`edges()[j − 1]` is e_j).
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// The vertex with this id, if it exists.
    pub fn vertex(&self, id: VertexId) -> Option<&Vertex> {
        self.vertices.get(id.index())
    }

    /// The newest vertex v_n (v_0 before the first event).
    pub fn last(&self) -> &Vertex {
        // Invariant: v_0 is always present (constructor and deserialisation guarantee it).
        &self.vertices[self.vertices.len() - 1]
    }

    /// Measured length ℓ_j of edge e_j (j >= 1), if it was traversed.
    pub fn length(&self, j: usize) -> Option<f64> {
        j.checked_sub(1)
            .and_then(|i| self.edges.get(i))
            .map(|e| e.length)
    }

    /// Number of edges n (= index of the newest vertex).
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// Appends edge e_{n+1} and vertex v_{n+1}; returns the new vertex's id.
    pub(crate) fn push(
        &mut self,
        kind: CornerKind,
        length: f64,
        heading_change: f64,
        time: f64,
        pose: PoseEstimate,
    ) -> VertexId {
        let from = self.last().id;
        let id = VertexId(self.vertices.len() as u32);
        self.edges.push(Edge {
            index: id.0,
            from,
            to: id,
            length,
            heading_change,
        });
        self.vertices.push(Vertex {
            id,
            kind: Some(kind),
            pose,
            time,
        });
        id
    }

    /// Records the accepted loop length (Sec. III-D).
    pub(crate) fn close(&mut self, loop_length: usize) {
        self.loop_length = Some(loop_length);
    }

    /// The place (first-lap vertex) that `v` is once the loop is closed; `v` itself before.
    pub fn place_of(&self, v: VertexId) -> VertexId {
        match self.loop_length {
            Some(k) if k > 0 => VertexId((v.index() % k) as u32),
            _ => v,
        }
    }

    /// The map folded onto the accepted loop, or `None` before a loop is accepted.
    pub fn closure(&self) -> Option<LoopClosure> {
        let k = self.loop_length?;
        let mut edges: Vec<LoopEdge> = (0..k)
            .map(|p| LoopEdge {
                from: VertexId(p as u32),
                to: VertexId(((p + 1) % k) as u32),
                traversals: Vec::new(),
                lengths: Vec::new(),
                mean_length: 0.0,
            })
            .collect();
        for e in &self.edges {
            // e_j is physical edge ((j − 1) mod k) + 1, stored at index (j − 1) mod k.
            let slot = &mut edges[(e.index as usize - 1) % k];
            slot.traversals.push(e.index);
            slot.lengths.push(e.length);
        }
        for e in &mut edges {
            if !e.lengths.is_empty() {
                e.mean_length = e.lengths.iter().sum::<f64>() / e.lengths.len() as f64;
            }
        }
        Some(LoopClosure {
            loop_length: k,
            edges,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_and_fold() {
        let mut m = TopoMap::new(Some(CornerKind::Interior));
        for j in 1..=6u32 {
            m.push(
                CornerKind::Interior,
                f64::from(j),
                0.0,
                f64::from(j),
                PoseEstimate::origin(),
            );
        }
        assert_eq!(m.edge_count(), 6);
        assert_eq!(m.length(1), Some(1.0));
        assert_eq!(m.length(0), None);
        assert_eq!(m.length(7), None);
        assert!(m.closure().is_none());
        m.close(4);
        assert_eq!(m.place_of(VertexId(5)), VertexId(1));
        let c = m.closure().unwrap();
        assert_eq!(c.edges.len(), 4);
        assert_eq!(c.edges[0].traversals, vec![1, 5]);
        assert_eq!(c.edges[0].mean_length, 3.0);
        assert_eq!(c.edges[3].to, VertexId(0));
        assert_eq!(c.edges[3].traversals, vec![4]);

        // Serialisation round trip, and invalid maps are refused.
        let json = serde_json::to_string(&m).unwrap();
        let back: TopoMap = serde_json::from_str(&json).unwrap();
        assert_eq!(back.closure(), m.closure());
        let empty = r#"{"vertices":[],"edges":[],"loop_length":null}"#;
        assert!(serde_json::from_str::<TopoMap>(empty).is_err());
        let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
        v["loop_length"] = serde_json::json!(0);
        let err = serde_json::from_value::<TopoMap>(v)
            .unwrap_err()
            .to_string();
        assert!(err.contains("loop length 0"), "{err}");
    }
}
