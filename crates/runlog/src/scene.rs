//! Scene entities that draw a run in Foxglove's 3D panel: the world's walls as lines, and the
//! topological map — corners as spheres, edges as lines, loop-closing hypotheses as lines whose
//! opacity is their belief, the accepted closure as a thick green line.
//!
//! The view types here are plain data filled in by the caller; the mapper's own types stay in
//! the mapper crate.

use hal::CornerKind;
use serde::{Deserialize, Serialize};

use crate::foxglove::{
    Color, KeyValuePair, LinePrimitive, LineType, Point3, Pose, SceneEntity, SceneEntityDeletion,
    SceneEntityDeletionType, SceneUpdate, SpherePrimitive, TextPrimitive, Timestamp, Vector3,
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
    push_vertices(&mut vertices, map.vertices.iter().enumerate());
    let mut edges = SceneEntity::new(timestamp, frame, ids::EDGES);
    let points = map
        .edges
        .iter()
        .filter_map(|&(a, b)| Some([at(a)?, at(b)?]))
        .flatten()
        .collect();
    edges.lines.push(lines(points, 0.01, EDGE_COLOR));
    let [hypotheses, closure] = hypotheses_and_closure(timestamp, map);
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![vertices, edges, hypotheses, closure],
    }
}

/// Vertices per block entity of [`MapScene`] (the edges leaving them go with them).
pub const MAP_BLOCK: usize = 16;

/// The map on `/scene/map` as updates that send only what changed, so that a long run's log
/// grows linearly with its corners (a full [`map_update`] at every corner grows quadratically:
/// 1,724 corners of a 10-hour run re-sent the whole map each time).
///
/// Vertices are grouped in blocks of [`MAP_BLOCK`]: entity `map/vertices/<b>` holds vertices
/// `b·MAP_BLOCK …` and `map/edges/<b>` the edges leaving them. An update carries the blocks that
/// differ from what was last sent (usually just the last one), the hypotheses and the closure
/// (`map/hypotheses`, `map/closure`, always, as they are small), and deletions of blocks the map
/// no longer has. Foxglove keeps an entity until it is replaced or deleted, so the picture is the
/// same as with full updates.
#[derive(Clone, Debug, Default)]
pub struct MapScene {
    /// Per block: its vertices and its edges' end points, as last sent.
    sent: Vec<(Vec<VertexView>, Vec<[Point2; 2]>)>,
}

impl MapScene {
    /// A scene that has sent nothing yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The update that brings what was sent to `map`.
    pub fn update(&mut self, timestamp: Timestamp, map: &MapView) -> SceneUpdate {
        let frame = map.frame_id.as_str();
        let blocks = map.vertices.len().div_ceil(MAP_BLOCK);
        let mut edges_of: Vec<Vec<[Point2; 2]>> = vec![Vec::new(); blocks];
        for &(a, b) in &map.edges {
            if let (Some(va), Some(vb)) = (map.vertices.get(a), map.vertices.get(b)) {
                edges_of[a / MAP_BLOCK].push([va.position, vb.position]);
            }
        }
        let mut update = SceneUpdate::default();
        for (b, edges) in edges_of.into_iter().enumerate() {
            let first = b * MAP_BLOCK;
            let vertices = &map.vertices[first..(first + MAP_BLOCK).min(map.vertices.len())];
            if self
                .sent
                .get(b)
                .is_some_and(|(v, e)| v.as_slice() == vertices && *e == edges)
            {
                continue;
            }
            let mut ve = SceneEntity::new(timestamp, frame, &format!("{}/{b}", ids::VERTICES));
            push_vertices(&mut ve, (first..).zip(vertices));
            let mut ee = SceneEntity::new(timestamp, frame, &format!("{}/{b}", ids::EDGES));
            let points = edges.iter().flat_map(|e| e.map(point3)).collect();
            ee.lines.push(lines(points, 0.01, EDGE_COLOR));
            update.entities.push(ve);
            update.entities.push(ee);
            let block = (vertices.to_vec(), edges);
            match self.sent.get_mut(b) {
                Some(s) => *s = block,
                None => self.sent.push(block),
            }
        }
        for b in blocks..self.sent.len() {
            for id in [ids::VERTICES, ids::EDGES] {
                update.deletions.push(SceneEntityDeletion {
                    timestamp,
                    deletion_type: SceneEntityDeletionType::MatchingId,
                    id: format!("{id}/{b}"),
                });
            }
        }
        self.sent.truncate(blocks);
        update
            .entities
            .extend(hypotheses_and_closure(timestamp, map));
        update
    }
}

/// Vertex spheres and their `v<i>` labels, `(index, vertex)`, into `entity`.
fn push_vertices<'a>(
    entity: &mut SceneEntity,
    vertices: impl IntoIterator<Item = (usize, &'a VertexView)>,
) {
    for (i, v) in vertices {
        let color = match v.kind {
            CornerKind::Interior => INTERIOR_COLOR,
            CornerKind::Exterior => EXTERIOR_COLOR,
        };
        let position = Vector3 {
            x: v.position.x,
            y: v.position.y,
            z: 0.0,
        };
        entity.spheres.push(SpherePrimitive {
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
        entity.texts.push(TextPrimitive {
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
}

/// The `map/hypotheses` and `map/closure` entities of `map`.
fn hypotheses_and_closure(timestamp: Timestamp, map: &MapView) -> [SceneEntity; 2] {
    let frame = map.frame_id.as_str();
    let at = |i: usize| map.vertices.get(i).map(|v| point3(v.position));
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

    [hypotheses, closure]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn chain(n: usize) -> MapView {
        MapView {
            frame_id: "odom".into(),
            vertices: (0..n)
                .map(|i| VertexView {
                    position: Point2 {
                        x: (i % 7) as f64,
                        y: (i / 7) as f64,
                    },
                    kind: if i % 3 == 0 {
                        CornerKind::Exterior
                    } else {
                        CornerKind::Interior
                    },
                })
                .collect(),
            edges: (1..n).map(|i| (i - 1, i)).collect(),
            hypotheses: vec![HypothesisView {
                index: 1,
                vertex: n - 1,
                same_as: 0,
                belief: 0.5,
            }],
            accepted: None,
        }
    }

    /// What a viewer shows after `update`: entities by id, deletions applied first.
    fn apply(shown: &mut BTreeMap<String, SceneEntity>, update: &SceneUpdate) {
        for d in &update.deletions {
            assert_eq!(d.deletion_type, SceneEntityDeletionType::MatchingId);
            shown.remove(&d.id);
        }
        for e in &update.entities {
            shown.insert(e.id.clone(), e.clone());
        }
    }

    /// The spheres, labels and edge points of the vertex and edge entities shown, in index
    /// order (blocks sorted by number).
    fn drawn(
        shown: &BTreeMap<String, SceneEntity>,
    ) -> (Vec<SpherePrimitive>, Vec<String>, Vec<Point3>) {
        let mut blocks: Vec<(&str, usize, &SceneEntity)> = shown
            .values()
            .filter_map(|e| {
                let (kind, b) = e.id.rsplit_once('/')?;
                Some((kind, b.parse().ok()?, e))
            })
            .collect();
        blocks.sort_by_key(|&(kind, b, _)| (b, kind));
        let (mut spheres, mut texts, mut points) = (Vec::new(), Vec::new(), Vec::new());
        for (kind, _, e) in blocks {
            if kind == ids::VERTICES {
                spheres.extend(e.spheres.iter().cloned());
                texts.extend(e.texts.iter().map(|t| t.text.clone()));
            } else {
                points.extend(e.lines.iter().flat_map(|l| l.points.iter().copied()));
            }
        }
        (spheres, texts, points)
    }

    #[test]
    fn incremental_updates_show_what_a_full_update_shows_and_grow_linearly() {
        let t = Timestamp::from_nanos(1);
        let mut scene = MapScene::new();
        let mut shown = BTreeMap::new();
        let mut bytes = 0;
        let n = 300;
        for k in 1..=n {
            let map = chain(k);
            let update = scene.update(t, &map);
            bytes += serde_json::to_vec(&update).unwrap().len();
            // At most the last block (and the one before it, at a block boundary), plus the
            // hypotheses and the closure.
            assert!(update.entities.len() <= 6, "{k}: {}", update.entities.len());
            apply(&mut shown, &update);
            let full = map_update(t, &map);
            let (spheres, texts, points) = drawn(&shown);
            assert_eq!(spheres, full.entities[0].spheres, "{k}");
            let full_texts: Vec<String> = full.entities[0]
                .texts
                .iter()
                .map(|t| t.text.clone())
                .collect();
            assert_eq!(texts, full_texts);
            assert_eq!(points, full.entities[1].lines[0].points);
            assert_eq!(shown[ids::HYPOTHESES], full.entities[2]);
            assert_eq!(shown[ids::CLOSURE], full.entities[3]);
        }
        // Linear: about one block re-sent per corner, against the whole map each time.
        let full_bytes: usize = (1..=n)
            .map(|k| serde_json::to_vec(&map_update(t, &chain(k))).unwrap().len())
            .sum();
        assert!(bytes * 3 < full_bytes, "{bytes} against {full_bytes}");
        // The same map again sends no block; a smaller one deletes the blocks it lost.
        let again = scene.update(t, &chain(n));
        assert_eq!(again.entities.len(), 2);
        let smaller = scene.update(t, &chain(MAP_BLOCK + 1));
        apply(&mut shown, &smaller);
        let blocks = n.div_ceil(MAP_BLOCK);
        assert_eq!(smaller.deletions.len(), 2 * (blocks - 2));
        let (spheres, _, _) = drawn(&shown);
        assert_eq!(spheres.len(), MAP_BLOCK + 1);
    }
}
