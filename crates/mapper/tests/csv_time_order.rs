//! `examples/corners_from_csv.rs` refuses corners listed out of the order they were reached
//! (a `time_s` before the previous row's), naming the line: the mapper takes them in file order,
//! so a shuffled file would silently give another map.

#[path = "../examples/corners_from_csv.rs"]
#[allow(dead_code)] // the example's `main`
mod corners_from_csv;

use std::path::Path;

use corners_from_csv::{parse, CsvError};

#[test]
fn a_time_before_the_previous_corners_is_refused_at_its_line() {
    let header = corners_from_csv::HEADER;
    let text = format!("{header}\ninterior,1.0,90,5\ninterior,2.0,90,7\ninterior,1.0,90,6\n");
    match parse(Path::new("mine.csv"), &text) {
        Err(CsvError::Line { line, reason, .. }) => {
            assert_eq!(line, 4);
            assert!(
                reason.contains("time_s 6 is before the previous corner's 7"),
                "{reason}"
            );
        }
        other => panic!("{other:?}"),
    }
    // Equal times (two corners on one frame's clock) are in order.
    let text = format!("{header}\ninterior,1.0,90,5\ninterior,2.0,90,5\n");
    assert_eq!(parse(Path::new("mine.csv"), &text).unwrap().len(), 2);
}
