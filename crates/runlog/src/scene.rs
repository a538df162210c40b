//! Scene entities that draw a run in Foxglove's 3D panel: the world's walls as lines, and the
//! topological map — corners as spheres, edges as lines, loop-closing hypotheses as lines whose
//! opacity is their belief, the accepted closure as a thick green line.
//!
//! The view types here are plain data filled in by the caller; the mapper's own types stay in
//! the mapper crate.

use hal::CornerKind;
use serde::{Deserialize, Serialize};

use crate::foxglove::{
    Color, KeyValuePair, LinePrimitive, LineType, Point3, Pose, SceneEntity, SceneUpdate,
    SpherePrimitive, TextPrimitive, Timestamp, Vector3,
};
use crate::geometry::{Point2, Segment};

/// Entity ids on [`crate::topic::SCENE_MAP`].
pub mod ids {
    /// Walls (on the walls topic).
    pub const WALLS: &str = "walls";
    /// Vertices of the map.
    pub const VERTICES: &str = "map/vertices";
    /// Edges of the map.
    pub const EDGES: &str = "map/edges";
    /// Live loop-closing hypotheses.
    pub const HYPOTHESES: &str = "map/hypotheses";
    /// The accepted closure.
    pub const CLOSURE: &str = "map/closure";
}

const WALL_COLOR: Color = Color::rgba(0.85, 0.85, 0.85, 1.0);
const INTERIOR_COLOR: Color = Color::rgba(0.20, 0.45, 0.95, 1.0);
const EXTERIOR_COLOR: Color = Color::rgba(0.95, 0.55, 0.10, 1.0);
const EDGE_COLOR: Color = Color::rgba(0.70, 0.70, 0.70, 1.0);
const HYPOTHESIS_COLOR: Color = Color::rgba(0.95, 0.20, 0.60, 1.0);
const CLOSURE_COLOR: Color = Color::rgba(0.10, 0.85, 0.30, 1.0);

/// A vertex of the topological map as drawn: its estimated position and corner type.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VertexView {
    /// Estimated position, metres, in the map's frame.
    pub position: Point2,
    /// Corner type of the vertex.
    pub kind: CornerKind,
}

/// A loop-closing hypothesis as drawn: vertex `vertex` is the place `same_as`, with belief.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HypothesisView {
    /// Index of the hypothesis (H_i), for the label.
    pub index: u32,
    /// The newer vertex.
    pub vertex: usize,
    /// The earlier vertex it is hypothesised to be.
    pub same_as: usize,
    /// Bel({H_i}) in `[0, 1]`.
    pub belief: f64,
}

/// The topological map at one moment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapView {
    /// Frame the vertex positions are in (usually `odom`).
    pub frame_id: String,
    /// Vertices, by index.
    pub vertices: Vec<VertexView>,
    /// Edges as vertex index pairs.
    pub edges: Vec<(usize, usize)>,
    /// Live hypotheses.
    pub hypotheses: Vec<HypothesisView>,
    /// The accepted closure, if any.
    pub accepted: Option<HypothesisView>,
}

fn point3(p: Point2) -> Point3 {
    Point3 {
        x: p.x,
        y: p.y,
        z: 0.0,
    }
}

fn lines(points: Vec<Point3>, thickness: f64, color: Color) -> LinePrimitive {
    LinePrimitive {
        line_type: LineType::LineList,
        pose: Pose::default(),
        thickness,
        scale_invariant: false,
        points,
        color,
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

/// The walls as one entity of `LINE_LIST` segments (2 cm thick) in `frame_id`.
pub fn walls_update(timestamp: Timestamp, frame_id: &str, walls: &[Segment]) -> SceneUpdate {
    let mut entity = SceneEntity::new(timestamp, frame_id, ids::WALLS);
    let points = walls
        .iter()
        .flat_map(|w| [point3(w.a), point3(w.b)])
        .collect();
    entity.lines.push(lines(points, 0.02, WALL_COLOR));
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![entity],
    }
}

/// The map as four entities (vertices, edges, hypotheses, closure), each replacing the last.
///
/// Edges, hypotheses or the closure that name a vertex index out of range are skipped.
pub fn map_update(timestamp: Timestamp, map: &MapView) -> SceneUpdate {
    let frame = map.frame_id.as_str();
    let at = |i: usize| map.vertices.get(i).map(|v| point3(v.position));

    let mut vertices = SceneEntity::new(timestamp, frame, ids::VERTICES);
    for (i, v) in map.vertices.iter().enumerate() {
        let color = match v.kind {
            CornerKind::Interior => INTERIOR_COLOR,
            CornerKind::Exterior => EXTERIOR_COLOR,
        };
        let position = Vector3 {
            x: v.position.x,
            y: v.position.y,
            z: 0.0,
        };
        vertices.spheres.push(SpherePrimitive {
            pose: Pose {
                position,
                ..Pose::default()
            },
            size: Vector3 {
                x: 0.06,
                y: 0.06,
                z: 0.06,
            },
            color,
        });
        vertices.texts.push(TextPrimitive {
            pose: Pose {
                position: Vector3 {
                    z: 0.08,
                    ..position
                },
                ..Pose::default()
            },
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color,
            text: format!("v{i}"),
        });
    }

    let mut edges = SceneEntity::new(timestamp, frame, ids::EDGES);
    let points = map
        .edges
        .iter()
        .filter_map(|&(a, b)| Some([at(a)?, at(b)?]))
        .flatten()
        .collect();
    edges.lines.push(lines(points, 0.01, EDGE_COLOR));

    let mut hypotheses = SceneEntity::new(timestamp, frame, ids::HYPOTHESES);
    for h in &map.hypotheses {
        let (Some(a), Some(b)) = (at(h.vertex), at(h.same_as)) else {
            continue;
        };
        let alpha = 0.15 + 0.85 * h.belief.clamp(0.0, 1.0);
        hypotheses.lines.push(lines(
            vec![a, b],
            0.015,
            Color {
                a: alpha,
                ..HYPOTHESIS_COLOR
            },
        ));
        hypotheses.metadata.push(KeyValuePair {
            key: format!("H{}", h.index),
            value: format!("v{} = v{}, Bel = {:.4}", h.vertex, h.same_as, h.belief),
        });
    }

    let mut closure = SceneEntity::new(timestamp, frame, ids::CLOSURE);
    if let Some(h) = &map.accepted {
        if let (Some(a), Some(b)) = (at(h.vertex), at(h.same_as)) {
            closure.lines.push(lines(vec![a, b], 0.04, CLOSURE_COLOR));
            closure.metadata.push(KeyValuePair {
                key: format!("H{}", h.index),
                value: format!(
                    "accepted: v{} = v{}, Bel = {:.4}",
                    h.vertex, h.same_as, h.belief
                ),
            });
        }
    }

    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![vertices, edges, hypotheses, closure],
    }
}
