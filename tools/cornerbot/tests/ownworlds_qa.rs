//! A researcher's own worlds through `run` and `sweep --physics`: corners the behaviours will not
//! detect, and a time limit shorter than one lap, are warned of before the runs, naming the
//! vertices; a right-angled world is not warned of.

mod common;

use std::path::Path;

use common::{cornerbot_in, paper_robot, text, Scratch};

fn scratch(name: &str) -> Scratch {
    Scratch::outside("cornerbot-ownworlds", name)
}

/// The world `world` in `dir/worlds/` and the scenario `dir/file` of it (`sweep --physics DIR`
/// reads every file in DIR as a scenario, so the worlds are kept apart).
fn write_scenario(dir: &Path, file: &str, world: &str, boundary: &str, max_time_s: f64) {
    std::fs::create_dir_all(dir.join("worlds")).unwrap();
    std::fs::write(
        dir.join(format!("worlds/{world}.ron")),
        format!("World(name: \"{world}\", boundary: {boundary})\n"),
    )
    .unwrap();
    std::fs::write(
        dir.join(file),
        format!(
            "Scenario(world: File(\"worlds/{world}.ron\"), robot: \"{}\", noise: Ideal, \
             limits: (max_time_s: {max_time_s}, max_laps: 1))\n",
            paper_robot()
        ),
    )
    .unwrap();
}

const HEXAGON: &str =
    "[(4.5, 2.5), (3.5, 4.232), (1.5, 4.232), (0.5, 2.5), (1.5, 0.768), (3.5, 0.768)]";
const ROOM: &str = "[(0, 0), (4, 0), (4, 3), (0, 3)]";

#[test]
fn a_hexagon_is_warned_of_before_the_run_naming_its_corners() {
    // Before: the run went its whole time limit and only then said that no corner was
    // detected, "such as 135° vertices", without naming the world's.
    let dir = scratch("hexagon");
    write_scenario(&dir, "s.ron", "hexagon", HEXAGON, 80.0);
    let o = cornerbot_in(&dir, &["run", "s.ron", "--no-log", "--out", "out"]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let warning = "warning: s.ron: world `hexagon`: 6 corners of the boundary lie outside the \
                   angles the robot's behaviours detect (interior 55–95°, exterior 240–330° \
                   between the walls on the robot's side): vertex 0 (120°), 1 (120°)";
    let at = err.find(warning).unwrap_or_else(|| panic!("{err}"));
    // Before the run's summary.
    assert!(at < err.find("scenario hexagon (seed ").unwrap(), "{err}");
    assert!(err.contains("0 detected"), "{err}");

    // `sweep --physics DIR` says it once, before its table.
    let o = cornerbot_in(
        &dir,
        &[
            "sweep",
            "--physics",
            ".",
            "--noise",
            "ideal",
            "--runs",
            "1",
            "-q",
        ],
    );
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert_eq!(
        err.matches("world `hexagon`: 6 corners").count(),
        1,
        "{err}"
    );
    assert!(out.contains("hexagon"), "{out}");
}

#[test]
fn a_time_limit_shorter_than_a_lap_is_warned_of_and_a_room_is_not() {
    let dir = scratch("lap");
    // 14 m around at 0.18 m/s: at least 78 s a lap.
    write_scenario(&dir, "short.ron", "room", ROOM, 60.0);
    let o = cornerbot_in(&dir, &["run", "short.ron", "--no-log", "--out", "out"]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains(
            "warning: short.ron: limits.max_time_s 60 s is shorter than one lap: the circuit \
             is 14.0 m around, at least 78 s at the behaviours' 0.18 m/s, so no run can close \
             its loop"
        ),
        "{err}"
    );
    assert!(!err.contains("outside the angles"), "{err}");
    // With time for the lap, a right-angled room is not warned of.
    write_scenario(&dir, "ok.ron", "room", ROOM, 200.0);
    let o = cornerbot_in(&dir, &["run", "ok.ron", "--no-log", "--out", "out2"]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("warning"), "{err}");
}
