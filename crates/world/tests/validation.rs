//! Every validation rule, each triggered by a small malformed world text; the full message is
//! checked so that file, line, column and item stay right.

use cornerbot_world as world;
use world::{Item, Problem, World, WorldError};

/// A world text with `boundary`, `islands` and `start` spliced in, one field per line:
/// line 1 `World(`, line 2 name, line 3 boundary, line 4 islands, line 5 start.
fn text(boundary: &str, islands: &str, start: &str) -> String {
    format!(
        "World(\n    name: \"t\",\n    boundary: {boundary},\n    islands: {islands},\n    start: {start},\n)\n"
    )
}

const SQUARE: &str = "[(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]";
const START: &str = "(wall: Boundary, corner: 0, side: Right)";

fn err(text: &str) -> WorldError {
    match World::from_ron_str(text, "t.ron") {
        Ok(w) => panic!("accepted invalid world: {w:?}"),
        Err(e) => e,
    }
}

fn msg(text: &str) -> String {
    err(text).to_string()
}

#[test]
fn valid_text_loads() {
    let w = World::from_ron_str(&text(SQUARE, "[]", START), "t.ron").unwrap();
    assert_eq!(w.name, "t");
    assert_eq!(w.boundary.len(), 4);
    assert_eq!(w.description, "");
}

#[test]
fn defaults_for_description_islands_start() {
    let w = World::from_ron_str(&format!("(name: \"x\", boundary: {SQUARE})"), "t.ron").unwrap();
    assert!(w.islands.is_empty());
    assert_eq!(w.start, world::StartSpec::default());
    assert_eq!(w.start.wall, world::WallLoop::Boundary);
    assert_eq!(w.start.side, world::Side::Right);
    // Partial start spec: the other fields default.
    let w = World::from_ron_str(
        &format!("(name: \"x\", boundary: {SQUARE}, start: (corner: 2))"),
        "t.ron",
    )
    .unwrap();
    assert_eq!(w.start.corner, 2);
    assert_eq!(w.start.side, world::Side::Right);
}

#[test]
fn integers_are_accepted_as_coordinates() {
    let w = World::from_ron_str("(name: \"x\", boundary: [(0, 0), (3, 0), (0, 4)])", "t.ron");
    assert_eq!(w.unwrap().boundary.vertices[2], [0.0, 4.0]);
}

#[test]
fn syntax_error_has_line_and_column() {
    // Missing comma between two vertices on line 3.
    let t = text("[(0.0, 0.0) (10.0, 0.0), (10.0, 10.0)]", "[]", START);
    let e = err(&t);
    assert!(matches!(e, WorldError::Syntax { .. }), "{e}");
    let pos = e.pos().unwrap();
    assert_eq!(pos.line, 3);
    assert!(e.to_string().starts_with("t.ron:3:"), "{e}");
}

#[test]
fn unknown_field_is_an_error_with_position() {
    let t = "World(\n    name: \"t\",\n    bondary: [],\n)\n";
    let e = err(t);
    assert!(matches!(e, WorldError::Syntax { .. }));
    let s = e.to_string();
    assert!(s.starts_with("t.ron:3:"), "{s}");
    assert!(s.contains("bondary"), "{s}");
    // Also inside the start spec.
    let e = err(&text(SQUARE, "[]", "(wall: Boundary, cornr: 0)"));
    assert!(e.to_string().starts_with("t.ron:5:"), "{e}");
    assert!(e.to_string().contains("cornr"), "{e}");
}

#[test]
fn missing_boundary_and_wrong_struct_name() {
    let e = err("World(name: \"t\")");
    assert!(e.to_string().contains("boundary"), "{e}");
    let e = err(&format!("Wrld(name: \"t\", boundary: {SQUARE})"));
    assert!(matches!(e, WorldError::Syntax { .. }), "{e}");
}

#[test]
fn too_few_vertices() {
    assert_eq!(
        msg(&text("[(0.0, 0.0), (1.0, 0.0)]", "[]", START)),
        "t.ron:3:15: boundary: a polygon needs at least 3 distinct vertices, this one has 2"
    );
    // A closing repeat does not count as a vertex.
    assert_eq!(
        msg(&text("[(0.0, 0.0), (1.0, 0.0), (0.0, 0.0)]", "[]", START)),
        "t.ron:3:15: boundary: a polygon needs at least 3 distinct vertices, this one has 2"
    );
}

#[test]
fn closing_repeat_of_first_vertex_is_dropped() {
    let t = text(
        "[(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0), (0.0, 0.0)]",
        "[]",
        START,
    );
    let w = World::from_ron_str(&t, "t.ron").unwrap();
    assert_eq!(w.boundary.len(), 4);
    assert_eq!(w.default_circuit().unwrap().len(), 4);
}

#[test]
fn zero_length_wall() {
    let t = text(
        "[(0.0, 0.0), (4.0, 0.0), (4.0, 0.0), (4.0, 3.0)]",
        "[]",
        START,
    );
    assert_eq!(
        msg(&t),
        "t.ron:3:28: boundary vertex 1: wall from vertex 1 to vertex 2 has zero length"
    );
}

#[test]
fn collinear_vertex() {
    let t = text(
        "[(0.0, 0.0), (2.0, 0.0), (4.0, 0.0), (4.0, 3.0)]",
        "[]",
        START,
    );
    assert_eq!(
        msg(&t),
        "t.ron:3:28: boundary vertex 1: vertex lies on the straight line from vertex 0 to vertex 2, so it is not a corner (remove it)"
    );
}

#[test]
fn folding_back() {
    let t = text(
        "[(0.0, 0.0), (4.0, 0.0), (2.0, 0.0), (2.0, 3.0)]",
        "[]",
        START,
    );
    assert_eq!(
        msg(&t),
        "t.ron:3:28: boundary vertex 1: the walls meeting at this vertex fold back onto each other"
    );
}

#[test]
fn self_intersecting() {
    // A bow tie: wall 1 -> 2 crosses wall 3 -> 0.
    let t = text(
        "[(0.0, 0.0), (4.0, 0.0), (0.0, 3.0), (4.0, 3.0)]",
        "[]",
        START,
    );
    assert_eq!(
        msg(&t),
        "t.ron:3:28: boundary vertex 1: polygon intersects itself: boundary wall from vertex 1 to vertex 2 crosses or touches boundary wall from vertex 3 to vertex 0"
    );
    // A vertex touching a non-adjacent wall also counts.
    let t = text(
        "[(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (2.0, 0.0), (0.0, 3.0)]",
        "[]",
        START,
    );
    let e = err(&t);
    assert!(
        matches!(e.problem(), Some(Problem::SelfIntersecting { .. })),
        "{e}"
    );
}

#[test]
fn vertex_on_a_later_line_is_located() {
    let t = "World(\n  name: \"t\",\n  boundary: [\n    (0.0, 0.0),\n    (4.0, 0.0),\n      (4.0, 0.0),\n    (4.0, 3.0),\n  ],\n)";
    assert_eq!(
        msg(t),
        "t.ron:5:5: boundary vertex 1: wall from vertex 1 to vertex 2 has zero length"
    );
}

#[test]
fn non_finite_coordinate() {
    let t = text("[(0.0, 0.0), (4.0, NaN), (4.0, 3.0)]", "[]", START);
    assert_eq!(
        msg(&t),
        "t.ron:3:28: boundary vertex 1: coordinate is not a finite number"
    );
    let t = text("[(0.0, 0.0), (4.0, 1.0), (inf, 3.0)]", "[]", START);
    assert!(matches!(err(&t).problem(), Some(Problem::NonFinite)));
}

#[test]
fn island_rules_apply_to_islands_too() {
    let t = text(
        SQUARE,
        "[[(1.0, 1.0), (2.0, 1.0), (2.0, 1.0), (1.0, 2.0)]]",
        START,
    );
    assert_eq!(
        msg(&t),
        "t.ron:4:28: island 0 vertex 1: wall from vertex 1 to vertex 2 has zero length"
    );
    let t = text(SQUARE, "[[(1.0, 1.0), (2.0, 1.0)]]", START);
    assert_eq!(
        msg(&t),
        "t.ron:4:15: island 0: a polygon needs at least 3 distinct vertices, this one has 2"
    );
}

#[test]
fn island_outside_boundary() {
    let t = text(
        SQUARE,
        "[[(1.0, 1.0), (2.0, 1.0), (2.0, 2.0)], [(11.0, 1.0), (12.0, 1.0), (12.0, 2.0)]]",
        START,
    );
    assert_eq!(
        msg(&t),
        "t.ron:4:53: island 1: island lies outside the boundary"
    );
}

#[test]
fn island_crossing_or_touching_boundary() {
    let t = text(
        SQUARE,
        "[[(9.0, 1.0), (11.0, 1.0), (11.0, 2.0), (9.0, 2.0)]]",
        START,
    );
    assert_eq!(
        msg(&t),
        "t.ron:4:16: island 0 vertex 0: island 0 wall from vertex 0 to vertex 1 crosses or touches boundary wall from vertex 1 to vertex 2"
    );
    // Touching the boundary with a vertex.
    let t = text(SQUARE, "[[(10.0, 5.0), (8.0, 4.0), (8.0, 6.0)]]", START);
    assert!(matches!(err(&t).problem(), Some(Problem::WallsMeet { .. })));
}

#[test]
fn islands_overlapping() {
    let t = text(
        SQUARE,
        "[[(1.0, 1.0), (4.0, 1.0), (4.0, 4.0), (1.0, 4.0)], [(3.0, 3.0), (6.0, 3.0), (6.0, 6.0), (3.0, 6.0)]]",
        START,
    );
    assert_eq!(
        msg(&t),
        "t.ron:4:66: island 1 vertex 0: island 1 wall from vertex 0 to vertex 1 crosses or touches island 0 wall from vertex 1 to vertex 2"
    );
    // One island wholly inside another.
    let t = text(
        SQUARE,
        "[[(1.0, 1.0), (8.0, 1.0), (8.0, 8.0), (1.0, 8.0)], [(3.0, 3.0), (4.0, 3.0), (4.0, 4.0)]]",
        START,
    );
    assert_eq!(msg(&t), "t.ron:4:65: island 1: island lies inside island 0");
    // And the other way round.
    let t = text(
        SQUARE,
        "[[(3.0, 3.0), (4.0, 3.0), (4.0, 4.0)], [(1.0, 1.0), (8.0, 1.0), (8.0, 8.0), (1.0, 8.0)]]",
        START,
    );
    assert_eq!(msg(&t), "t.ron:4:15: island 0: island lies inside island 1");
}

#[test]
fn start_out_of_range() {
    let t = text(SQUARE, "[]", "(wall: Boundary, corner: 4, side: Right)");
    assert_eq!(
        msg(&t),
        "t.ron:5:37: start: corner 4 is out of range (the wall loop has 4 vertices, 0..=3)"
    );
    let t = text(SQUARE, "[]", "(wall: Island(0), corner: 0, side: Left)");
    assert_eq!(
        msg(&t),
        "t.ron:5:19: start: wall Island(0) does not exist (the world has 0 islands)"
    );
    // The corner is checked against the island's own vertex count.
    let t = text(
        SQUARE,
        "[[(1.0, 1.0), (2.0, 1.0), (2.0, 2.0)]]",
        "(wall: Island(0), corner: 3)",
    );
    let e = err(&t);
    assert!(
        matches!(
            e.problem(),
            Some(Problem::CornerOutOfRange {
                corner: 3,
                count: 3
            })
        ),
        "{e}"
    );
}

#[test]
fn empty_name() {
    let e = err(&format!(
        "World(\n  name: \"  \",\n  boundary: {SQUARE},\n)"
    ));
    assert_eq!(e.to_string(), "t.ron:2:9: name: the world's name is empty");
    assert!(matches!(
        e,
        WorldError::Invalid {
            item: Item::Name,
            ..
        }
    ));
}

#[test]
fn missing_file_names_the_path() {
    let e = World::load(std::path::Path::new("no/such/world.ron")).unwrap_err();
    assert!(matches!(e, WorldError::Io { .. }));
    assert!(
        e.to_string()
            .starts_with("no/such/world.ron: cannot read world file"),
        "{e}"
    );
}

#[test]
fn circuit_with_bad_spec_is_an_error_naming_the_world() {
    let w = World::from_ron_str(&text(SQUARE, "[]", START), "t.ron").unwrap();
    let spec = world::StartSpec {
        wall: world::WallLoop::Island(2),
        corner: 0,
        side: world::Side::Left,
    };
    assert_eq!(
        w.circuit(&spec).unwrap_err().to_string(),
        "t: start: wall Island(2) does not exist (the world has 0 islands)"
    );
}

#[test]
fn world_built_in_code_is_validated() {
    let mut w = World::from_ron_str(&text(SQUARE, "[]", START), "t.ron").unwrap();
    assert!(w.validate().is_ok());
    w.boundary.vertices.truncate(2);
    assert!(w.validate().is_err());
    // A hand-made broken world gives an error, not a panic, from circuit().
    assert!(w.default_circuit().is_err());
    w.boundary.vertices.clear();
    assert!(w.default_circuit().is_err());
}
