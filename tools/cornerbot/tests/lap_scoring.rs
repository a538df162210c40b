//! A room whose only detectable corner is met once a lap, through `cornerbot run` and the
//! independent score check (`tools/score-check/check.py`, which reads the log with the Python
//! `mcap` package): each lap's detection is a correct one, the corners followed round are
//! missed, and both agree. Where `python3` with `mcap` is missing the check part says so and
//! is skipped — except under CI (`CI` set), where it fails.

mod common;
#[path = "../../../crates/runlog/tests/common/python.rs"]
mod python;

use std::process::Command;

use common::{cornerbot_in, paper_robot, root, s, text, Scratch};
use python::require_python;

#[test]
fn a_detection_a_lap_is_scored_correct_and_the_check_agrees() {
    let dir = Scratch::outside("cornerbot-lap-scoring", "chamfered");
    std::fs::create_dir_all(dir.join("worlds")).unwrap();
    // One square corner (vertex 0); the other three chamfered into two 135° bends each.
    std::fs::write(
        dir.join("worlds/chamfered.ron"),
        "World(name: \"chamfered\", boundary: \
         [(0, 0), (4, 0), (5, 1), (5, 3), (4, 4), (1, 4), (0, 3)])\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("s.ron"),
        format!(
            "Scenario(world: File(\"worlds/chamfered.ron\"), robot: \"{}\", noise: Ideal, \
             seed: 1, limits: (max_time_s: 400.0, max_laps: 3))\n",
            paper_robot()
        ),
    )
    .unwrap();
    let o = cornerbot_in(&dir, &["run", "s.ron", "--out", "out"]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    // Before: "3 detected, precision 0.000, recall 0.000 (18 missed, 3 spurious)", "0.0 laps",
    // and a warning that no corner of the world was detected.
    assert!(
        err.contains("3 detected, precision 1.000, recall 0.143 (18 missed, 0 spurious)"),
        "{err}"
    );
    assert!(err.contains("(3.0 laps, "), "{err}");
    assert!(
        !err.contains("no corner of the world was detected"),
        "{err}"
    );
    // No two consecutive corners were both detected, so no turn was scored: said, not "0.0°".
    assert!(
        err.contains("no turn between consecutive detected corners to score"),
        "{err}"
    );

    if !require_python(&["mcap"]) {
        return;
    }
    let check = root().join("tools/score-check/check.py");
    let o = Command::new("python3")
        .args([s(&check), s(&dir.join("out"))])
        .output()
        .expect("python3 runs");
    let (out, err) = text(&o);
    assert!(o.status.success(), "check.py failed:\n{out}{err}");
    assert!(
        format!("{out}{err}").contains("3 corners (3 correct, 0 spurious, 18 missed)"),
        "{out}{err}"
    );
}
