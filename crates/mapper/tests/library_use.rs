//! The mapper as a library: corner events of one's own, read from a CSV file by
//! `examples/corners_from_csv.rs`, close the loop at the right vertex; bad rows are refused with
//! the file, the line and the reason.

#[path = "../examples/corners_from_csv.rs"]
#[allow(dead_code)] // the example's `main`
mod corners_from_csv;

use std::path::Path;

use cornerbot_mapper::{CornerKind, MapperEvent, VertexId};
use corners_from_csv::{close_loop, parse, CsvError};

fn data() -> (std::path::PathBuf, String) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/l_room.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    (path, text)
}

/// The bundled file: four laps of the L-shaped room (6 corners, one exterior) measured with 6 %
/// odometry error. The mapper, told that error model, accepts v_6 = v_0: one lap, the start
/// corner, not a look-alike.
#[test]
fn the_bundled_csv_closes_the_l_room_at_v6() {
    let (path, text) = data();
    let events = parse(&path, &text).unwrap();
    assert_eq!(events.len(), 24);
    assert_eq!(
        events[0].0, 2,
        "the first event is on the line after the header"
    );
    let lap: Vec<CornerKind> = events[..6].iter().map(|(_, e)| e.kind).collect();
    assert_eq!(
        lap.iter().filter(|k| **k == CornerKind::Exterior).count(),
        1,
        "{lap:?}"
    );
    assert_eq!(
        lap[5],
        CornerKind::Interior,
        "v_6 is the start corner's kind"
    );
    let (accepted, reported) = close_loop(&path, &events, CornerKind::Interior, 6.0).unwrap();
    let a = accepted.expect("the loop closes");
    assert_eq!(a.vertex, VertexId(6));
    assert_eq!(a.at_vertex, VertexId(15));
    assert!(a.belief > 0.99, "{a:?}");
    // The second-lap hypothesis v_12 = v_0 was merged into v_6 = v_0 (Sec. V-B).
    assert!(reported.iter().any(|e| matches!(
        e,
        MapperEvent::Merged { from, into, .. } if from.vertex() == VertexId(12) && into.vertex() == VertexId(6)
    )));
}

#[test]
fn bad_rows_name_the_file_the_line_and_the_reason() {
    let path = Path::new("mine.csv");
    let header = corners_from_csv::HEADER;
    let cases = [
        (
            "interior,1.0,90,1\ncorner,2.0,90,2",
            3,
            "`corner` is not a corner kind",
        ),
        ("interior,1.0,90", 2, "3 fields, expected 4"),
        ("interior,one,90,1", 2, "path_length_m `one`"),
    ];
    for (rows, line, reason) in cases {
        let text = format!("{header}\n{rows}\n");
        match parse(path, &text) {
            Err(e @ CsvError::Line { line: l, .. }) => {
                assert_eq!(l, line, "{e}");
                let shown = e.to_string();
                assert!(shown.starts_with(&format!("mine.csv:{line}: ")), "{shown}");
                assert!(shown.contains(reason), "{shown}");
            }
            other => panic!("{rows:?}: {other:?}"),
        }
    }
    assert!(parse(path, "interior,1.0,90,1\n").is_err(), "no header");
    // A row that parses but that the mapper cannot use: a typed error, with its line.
    let text = format!("{header}\n\ninterior,-1.0,90,1\n");
    let events = parse(path, &text).unwrap();
    let e = close_loop(path, &events, CornerKind::Interior, 6.0).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("mine.csv:3: corner event #1: path_length = -1"),
        "{e}"
    );
}

#[test]
fn corner_kinds_read_and_write_as_serde_spells_them() {
    for kind in [CornerKind::Interior, CornerKind::Exterior] {
        let json = serde_json::to_string(&kind).unwrap();
        assert_eq!(json, format!("\"{kind}\""));
        assert_eq!(kind.to_string().parse::<CornerKind>(), Ok(kind));
    }
    assert_eq!(" Exterior ".parse::<CornerKind>(), Ok(CornerKind::Exterior));
    let e = "convex".parse::<CornerKind>().unwrap_err();
    assert_eq!(e.given, "convex");
}
