//! A researcher's own robot description through the commands, as a new user writes one: a
//! description whose rangers are listed right to left is refused before any run, naming the
//! robot file, line and field; one the default behaviours do not suit (a 30 cm robot) is warned
//! about by `run` and `board` before they start, with the follow distance it needs.

mod common;
#[path = "../../../crates/testbed/tests/common/own_robots.rs"]
mod own_robots;

use common::{paper_robot, run_in, Scratch};

/// The paper robot with each `(from, to)` replaced, written to `dir/name`.
fn write_robot(dir: &Scratch, name: &str, pairs: &[(&str, &str)]) -> String {
    let text = own_robots::edited(&std::fs::read_to_string(paper_robot()).unwrap(), pairs);
    std::fs::write(dir.join(name), text).unwrap();
    dir.path(name)
}

/// A scenario of the bundled L-room with the robot file `robot`, written to `dir/name`.
fn write_scenario(dir: &Scratch, name: &str, robot: &str) -> String {
    let world = common::root()
        .join("scenarios/paper/w2-l-room.ron")
        .canonicalize()
        .unwrap();
    let text = format!(
        "Scenario(\n    world: File({:?}),\n    robot: {robot:?},\n    noise: HardFloor,\n    \
         seed: 1,\n    limits: (max_time_s: 300.0),\n)\n",
        world.to_str().unwrap()
    );
    std::fs::write(dir.join(name), text).unwrap();
    dir.path(name)
}

const LEFT: &str = "x: 0.02, y:  0.06, heading_deg:  90.0";
const RIGHT: &str = "x: 0.02, y: -0.06, heading_deg: -90.0";

#[test]
fn rangers_listed_right_to_left_are_refused_before_the_run() {
    // Before: the run went ahead (an L-room lap with 160 wall contacts).
    let dir = Scratch::new("ownrobot", "reversed");
    let robot = write_robot(
        &dir,
        "mirrored.ron",
        &[(LEFT, "SWAPPED"), (RIGHT, LEFT), ("SWAPPED", RIGHT)],
    );
    let scenario = write_scenario(&dir, "mine.ron", &robot);
    let (code, out, err) = run_in(&dir, &["run", &scenario, "--no-log"]);
    assert_eq!(code, Some(1), "{out}{err}");
    assert!(
        err.contains(&format!(
            "robot: {robot}:42:50: sensors[0].heading_deg: sensor `left` is sensor 0, the left side ranger"
        )),
        "{err}"
    );
    assert!(!dir.join("out").exists(), "a refused run leaves nothing");
}

#[test]
fn a_30_cm_robot_is_warned_about_by_run_and_board_before_they_start() {
    let dir = Scratch::new("ownrobot", "big30");
    let robot = write_robot(&dir, "big30.ron", own_robots::BIG30);
    let scenario = write_scenario(&dir, "mine.ron", &robot);
    let (code, out, err) = run_in(&dir, &["run", &scenario, "--no-log", "--out", "o"]);
    assert_eq!(code, Some(0), "{out}{err}");
    let first = err.lines().next().unwrap_or_default();
    assert!(
        first.starts_with(&format!("warning: {scenario}: robot `paper` ({robot}): follow_distance 0.2 m: the right side ranger reads the followed wall at 0.070 m")),
        "{err}"
    );
    assert!(
        err.contains("follow_distance: 0.23, interior_distance: 0.25"),
        "{err}"
    );

    // The board says it before it opens the port (here one that does not exist).
    let (code, _, err) = run_in(
        &dir,
        &[
            "board",
            "--port",
            "/nonexistent/tty",
            "--robot",
            &robot,
            "--side",
            "left",
            "--out",
            "b",
        ],
    );
    assert_ne!(code, Some(0));
    assert!(
        err.starts_with(&format!(
            "warning: --robot {robot}: follow_distance 0.2 m: the left side ranger reads"
        )),
        "{err}"
    );
}
