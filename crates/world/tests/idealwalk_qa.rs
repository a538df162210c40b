//! A researcher's first-day mistakes in a world file of their own (found walking the idealised
//! side): a syntax or type error names the item it is in and what that item takes, not only
//! `ron`'s "Expected opening `[`" at a place; an empty file says it is empty.

use cornerbot_world::World;

const ROOM: &str = "World(
    name: \"mine\",
    boundary: [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0)],
    islands: [],
    start: (wall: Boundary, corner: 0, side: Right),
)";

fn err(text: &str) -> String {
    World::from_ron_str(text, "mine.ron")
        .unwrap_err()
        .to_string()
}

#[test]
fn the_room_itself_loads() {
    assert!(World::from_ron_str(ROOM, "mine.ron").is_ok());
}

#[test]
fn a_number_where_a_list_is_expected_names_the_field() {
    let e = err(&ROOM.replace("islands: []", "islands: 3"));
    assert_eq!(
        e,
        "mine.ron:4:13: islands: Expected opening `[` (a list of polygons, each a list of (x, y) vertices)"
    );
}

#[test]
fn a_bad_vertex_is_named_by_its_index() {
    let e = err(&ROOM.replace("(4.0, 3.0),", "4.0,"));
    assert!(
        e.starts_with("mine.ron:3:40: boundary vertex 2: Expected opening `(`"),
        "{e}"
    );
    assert!(e.contains("a vertex is (x, y), two numbers"), "{e}");
    let e = err(&ROOM.replace("(0.0, 0.0),", "(0.0, 0.0, 1.0),"));
    assert!(
        e.starts_with("mine.ron:3:27: boundary vertex 0: Expected closing `)`"),
        "{e}"
    );
    let e = err(&ROOM.replace("islands: []", "islands: [[(1, 1), (2, 1) (2, 2)]]"));
    assert!(
        e.starts_with("mine.ron:4:31: island 0 vertex 1: Expected comma"),
        "{e}"
    );
    assert!(!e.contains("two numbers"), "{e}");
}

#[test]
fn a_start_field_of_the_wrong_type_is_named() {
    let e = err(&ROOM.replace("corner: 0", "corner: \"0\""));
    assert!(
        e.starts_with("mine.ron:5:36: start.corner: Expected integer"),
        "{e}"
    );
    assert!(e.contains("a vertex index"), "{e}");
    let e = err(&ROOM.replace("side: Right", "side: right"));
    assert!(
        e.starts_with("mine.ron:5:46: start.side: Unexpected variant named `right`"),
        "{e}"
    );
    let e = err(&ROOM.replace("name: \"mine\"", "name: mine"));
    assert!(e.starts_with("mine.ron:2:10: name: Expected string"), "{e}");
}

#[test]
fn field_name_errors_are_as_before() {
    // ron's message names the field itself: nothing is added.
    let e = err(&ROOM.replace("boundary:", "bondary:"));
    assert!(
        e.starts_with("mine.ron:3:5: Unexpected field named `bondary` in `World`"),
        "{e}"
    );
    let e = err("World(name: \"x\")");
    assert_eq!(
        e,
        "mine.ron:1:16: Unexpected missing field named `boundary` in `World`"
    );
}

#[test]
fn an_empty_file_says_so() {
    for text in ["", "  \n", "// only a comment\n", "\u{feff}"] {
        let e = err(text);
        assert!(e.starts_with("mine.ron:1:"), "{text:?}: {e}");
        assert!(
            e.contains(": the file is empty (a world is `World("),
            "{text:?}: {e}"
        );
    }
}
