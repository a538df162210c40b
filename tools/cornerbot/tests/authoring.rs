//! A researcher's own world, robot and scenario, written from the docs and kept outside the
//! checkout: what loads, and what each mistake says.

mod common;

use std::path::{Path, PathBuf};

use common::{cornerbot_in, paper_robot, text, Scratch};

/// A fresh scratch folder outside the checkout (the system's temporary directory), so that the
/// search for referenced files up the parents does not reach the repository. Removed when the
/// test ends, so the suite leaves nothing in the system's temporary directory.
fn scratch(name: &str) -> Scratch {
    Scratch::outside("cornerbot-authoring", name)
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const U_ROOM: &str = "// A U-shaped room with one island in its left arm.
World(
    name: \"u-room\",
    boundary: [(0, 0), (6, 0), (6, 5), (4, 5), (4, 2), (2, 2), (2, 5), (0, 5)],
    islands: [[(0.7, 3.0), (1.3, 3.0), (1.3, 3.6), (0.7, 3.6)]],
    start: (wall: Boundary, corner: 2, side: Left),
)
";

#[test]
fn an_own_world_scenario_and_robot_run_and_replay() {
    let dir = scratch("own");
    write(&dir, "u-room.ron", U_ROOM);
    let robot = std::fs::read_to_string(paper_robot()).unwrap().replace(
        "x: 0.02, y:  0.06, heading_deg:  90.0",
        "x: 0.04, y:  0.07, heading_deg:  80.0",
    );
    write(&dir, "mine.ron", &robot);
    write(
        &dir,
        "s.ron",
        "Scenario(
    name: \"mine\",
    world: File(\"u-room.ron\"),
    robot: \"mine.ron\",
    noise: Custom((slip_sigma: 0.01, wheel_scale_sigma: 0.002, sensor_voltage_sigma: 0.005)),
    seed: 7,
    limits: (max_time_s: 600.0, max_laps: 2),
    circuit: (wall: Boundary, corner: 5, side: Right),
    start: Auto(follow_distance: 0.22, setback: 0.3),
    mapper: (alpha: 0.95, beta: 0.98),
    behavior: (drift_correction: false),
)
",
    );
    let o = cornerbot_in(&dir, &["run", "s.ron", "--out", "out"]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("scenario mine (seed 7, noise custom)"),
        "{err}"
    );
    assert!(!err.contains("warning"), "{err}");
    let o = cornerbot_in(&dir, &["replay", "out/run.mcap"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert!(out.contains("identical"), "{out}");
}

#[test]
fn byte_order_marks_and_windows_line_endings_are_accepted() {
    let dir = scratch("bom");
    let bom = |t: &str| format!("\u{feff}{}", t.replace('\n', "\r\n"));
    write(&dir, "w.ron", &bom(U_ROOM));
    let robot = std::fs::read_to_string(paper_robot()).unwrap();
    write(&dir, "r.ron", &bom(&robot));
    write(
        &dir,
        "s.ron",
        &bom("Scenario(\n  world: File(\"w.ron\"),\n  robot: \"r.ron\",\n  noise: Ideal,\n  limits: (max_laps: 1),\n)\n"),
    );
    let o = cornerbot_in(&dir, &["trace", "w.ron", "--out", "trace"]);
    assert!(o.status.success(), "{}", text(&o).1);
    let o = cornerbot_in(&dir, &["run", "s.ron", "--out", "out"]);
    assert!(o.status.success(), "{}", text(&o).1);
    // The log keeps the files as written, BOM and all, and replay reads them back.
    let o = cornerbot_in(&dir, &["replay", "out/run.mcap"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");

    // Positions in errors count from after the mark, as an editor shows them.
    write(
        &dir,
        "bad.ron",
        "\u{feff}World(name: \"a\", bondary: [])\r\n",
    );
    let o = cornerbot_in(&dir, &["trace", "bad.ron"]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(
        err.contains("bad.ron:1:18: Unexpected field named `bondary`"),
        "{err}"
    );
}

#[test]
fn two_sensors_with_one_name_are_refused_at_load_with_the_line() {
    let dir = scratch("dupname");
    write(&dir, "w.ron", U_ROOM);
    let robot = std::fs::read_to_string(paper_robot())
        .unwrap()
        .replace("(name: \"front\",", "(name: \"left\",");
    write(&dir, "r.ron", &robot);
    write(
        &dir,
        "s.ron",
        "Scenario(world: File(\"w.ron\"), robot: \"r.ron\", noise: Ideal)",
    );
    let o = cornerbot_in(&dir, &["run", "s.ron", "--out", "out"]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    let line = robot
        .lines()
        .position(|l| l.contains("heading_deg:   0.0"))
        .unwrap()
        + 1;
    assert!(
        err.contains(&format!(
            "r.ron:{line}:10: sensors[2].name: sensor 2: name `left` is already used by sensor 0"
        )),
        "{err}"
    );
    // Refused before the run, so no empty log is left behind.
    assert!(!dir.join("out/run.mcap").exists());
}

#[test]
fn a_world_beyond_the_coordinate_range_is_refused_with_its_place() {
    let dir = scratch("huge");
    write(
        &dir,
        "huge.ron",
        "World(name: \"huge\", boundary: [(0, 0), (1e6, 0), (1e6, 1e6), (0, 1e6)])",
    );
    let o = cornerbot_in(&dir, &["trace", "huge.ron"]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(
        err.contains(
            "huge.ron:1:40: boundary vertex 1: coordinate 1000000 is out of range: worlds must lie within ±100000 m of the origin"
        ),
        "{err}"
    );
    // 100 km is still fine.
    write(
        &dir,
        "big.ron",
        "World(name: \"big\", boundary: [(0, 0), (1e5, 0), (1e5, 1e5), (0, 1e5)])",
    );
    let o = cornerbot_in(&dir, &["trace", "big.ron", "--sigma", "4"]);
    assert!(o.status.success(), "{}", text(&o).1);
}

#[test]
fn a_scenario_outside_the_checkout_is_told_how_to_name_its_robot() {
    let dir = scratch("norobot");
    write(&dir, "w.ron", U_ROOM);
    write(
        &dir,
        "s.ron",
        "Scenario(world: File(\"w.ron\"), noise: Ideal)",
    );
    let o = cornerbot_in(&dir, &["run", "s.ron", "--no-log"]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(
        err.contains("robot file `assets/robots/paper.ron` not found"),
        "{err}"
    );
    let hint = format!(
        "the file gives no `robot:`, so the default was looked for (name one, e.g. `robot: \"{}\"`)",
        paper_robot()
    );
    assert!(err.contains(&hint), "{err}");
}

#[test]
fn a_run_that_detects_no_corner_says_so() {
    let dir = scratch("octagon");
    write(
        &dir,
        "oct.ron",
        "World(name: \"octagon\", boundary: [(1, 0), (4, 0), (5, 1), (5, 4), (4, 5), (1, 5), (0, 4), (0, 1)])",
    );
    write(
        &dir,
        "s.ron",
        &format!(
            "Scenario(world: File(\"oct.ron\"), robot: \"{}\", noise: Ideal, limits: (max_time_s: 150, max_laps: 1))",
            paper_robot()
        ),
    );
    let o = cornerbot_in(&dir, &["run", "s.ron", "--no-log", "--out", "out"]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("0 detected"), "{err}");
    assert!(
        err.contains("warning: no corner of the world was detected in"),
        "{err}"
    );
}

#[test]
fn an_error_level_beyond_the_mappers_range_names_the_flag_or_the_file() {
    let dir = scratch("sigma");
    write(&dir, "w.ron", U_ROOM);
    for args in [
        &["trace", "w.ron", "--sigma", "5000"][..],
        &["sweep", "w.ron", "--sigma", "8,5000", "-q"][..],
    ] {
        let o = cornerbot_in(&dir, args);
        let (_, err) = text(&o);
        assert!(!o.status.success());
        assert!(
            err.contains("--sigma: σ% must be a finite number > 0 and at most 1000"),
            "{args:?}: {err}"
        );
    }
    write(
        &dir,
        "s.ron",
        &format!(
            "Scenario(world: File(\"w.ron\"), robot: \"{}\",\n  noise: Paper(sigma_percent: 5000))",
            paper_robot()
        ),
    );
    let o = cornerbot_in(&dir, &["run", "s.ron", "--no-log"]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(
        err.contains("s.ron:2:16: noise.sigma_percent: must be at most 1000"),
        "{err}"
    );
    // As a profile name of `sweep --physics`, before any run.
    write(
        &dir,
        "ok.ron",
        &format!(
            "Scenario(world: File(\"w.ron\"), robot: \"{}\", noise: Ideal)",
            paper_robot()
        ),
    );
    let o = cornerbot_in(
        &dir,
        &[
            "sweep",
            "--physics",
            "ok.ron",
            "--noise",
            "ideal,paper:5000",
            "-q",
        ],
    );
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(
        err.contains("--noise paper:5000: σ% must be at most 1000"),
        "{err}"
    );
}
