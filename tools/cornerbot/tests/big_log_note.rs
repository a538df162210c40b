//! `cornerbot run` says before it starts when its time limit allows a log of more than a
//! gigabyte, and is silent for the bundled scenarios.

mod common;

use common::{cornerbot, fresh_dir, root, text};

#[test]
fn a_time_limit_that_allows_a_gigabyte_log_is_announced() {
    let dir = fresh_dir("big-log-note", "long");
    let text_of = std::fs::read_to_string(root().join("scenarios/physics/w1-room.ron")).unwrap();
    let line = "limits: (max_time_s: 1000.0, max_laps: 10),";
    assert!(text_of.contains(line));
    // 40 000 s at 50 Hz: 2·10^6 frames, ~1.6 GB of log; one lap ends it in seconds.
    let scenario = dir.join("w1-room-long-limit.ron");
    std::fs::write(
        &scenario,
        text_of
            .replacen(line, "limits: (max_time_s: 40000.0, max_laps: 1),", 1)
            .replace(
                "File(\"../paper/",
                &format!("File(\"{}/scenarios/paper/", root().display()),
            )
            // The robot by its path: the scratch folder may lie outside the checkout (a
            // CARGO_TARGET_DIR elsewhere), where the default robot file is not found.
            .replacen(
                "Scenario(",
                &format!(
                    "Scenario(\n    robot: {:?},",
                    root().join("assets/robots/paper.ron").to_str().unwrap()
                ),
                1,
            ),
    )
    .unwrap();
    let out = dir.join("out");
    let o = cornerbot(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = text(&o).1;
    assert!(o.status.success(), "{err}");
    assert!(
        err.starts_with("note: max_time_s 40000 s allows a log of up to about 1.6 GB"),
        "{err}"
    );
    // Without a log there is nothing to announce.
    let o = cornerbot(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-log",
    ]);
    assert!(
        o.status.success() && !text(&o).1.contains("note:"),
        "{}",
        text(&o).1
    );
}

#[test]
fn the_bundled_flagship_is_not_announced() {
    let dir = fresh_dir("big-log-note", "corridor");
    let o = cornerbot(&["run", "corridor", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(!text(&o).1.contains("note:"), "{}", text(&o).1);
}
