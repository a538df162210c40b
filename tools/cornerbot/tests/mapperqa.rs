//! Mapper settings of physics runs, as a β / variant study uses them: a table's `Mapper
//! settings` line names every field of an `odometry` section the file gives (a field at the
//! library's default was left out, so a fixed σ% 10 model read as derived).

mod common;

use std::path::{Path, PathBuf};

use common::{cornerbot_in, root, text, tmp_in};

/// A scratch folder, removed when the test ends (also when it fails).
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let dir = tmp_in("mapperqa", name);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `cornerbot ARGS` in `dir`: its exit code, standard output and standard error.
fn cornerbot(dir: &Path, args: &[&str]) -> (Option<i32>, String, String) {
    let o = cornerbot_in(dir, args);
    let (out, err) = text(&o);
    assert!(!err.contains("panicked"), "cornerbot {args:?}: {err}");
    (o.status.code(), out, err)
}

/// The folders in `dir/out`, sorted.
#[allow(dead_code)] // used by the folder tests
fn out_folders(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir.join("out"))
        .map(|d| {
            d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// A copy of the bundled `w1-room` physics scenario (same name and seeds) in `dir` with the
/// mapper section `mapper`, its world and robot named by absolute path.
fn w1_copy(dir: &Path, mapper: &str) -> PathBuf {
    let world = root().join("scenarios/paper/w1-room.ron").canonicalize();
    let robot = root().join("assets/robots/paper.ron").canonicalize();
    let path = dir.join("w1-room.ron");
    std::fs::write(
        &path,
        format!(
            "Scenario(\n    world: File(\"{}\"),\n    robot: \"{}\",\n    \
             noise: Paper(sigma_percent: 8.0),\n    seed: 1,\n    \
             limits: (max_time_s: 1000.0, max_laps: 10),\n    \
             physics: (physics_hz: 100, frame_period_us: 20000),\n    \
             start: Auto(follow_distance: 0.20, setback: 0.25),\n    mapper: {mapper},\n)\n",
            world.unwrap().display(),
            robot.unwrap().display()
        ),
    )
    .unwrap();
    path
}

#[test]
fn settings_line_names_the_whole_error_model_a_file_gives() {
    let dir = Scratch::new("odometry");
    // σ% 10 for lengths and turns: the library's default model, fixed in place of the paper:8
    // model the run would derive.
    let copy = w1_copy(
        &dir.0,
        "(beta: 0.99, odometry: (sigma_length: 0.1, sigma_turn: 0.1), \
         nth_lap: (window: 2, min_count: 2))",
    );
    let sweep = |extra: &[&str]| {
        let mut args = vec![
            "sweep",
            "--physics",
            s(&copy),
            "--noise",
            "paper:8",
            "--runs",
            "1",
            "-q",
        ];
        args.extend(extra);
        let (code, out, err) = cornerbot(&dir.0, &args);
        assert_eq!(code, Some(0), "{err}");
        out
    };
    let odometry = "odometry.sigma_length = 0.1, odometry.sigma_length_floor = 0.0, \
                    odometry.sigma_turn = 0.1, odometry.sigma_turn_floor = 0.0";
    // Before: `odometry` left out entirely (each field is at its default), so the table read as
    // one whose error model follows the noise.
    let plain = sweep(&[]);
    assert!(
        plain.contains(&format!(
            "Mapper settings: beta = 0.99, nth_lap.min_count = 2, nth_lap.window = 2, \
             {odometry}.\n"
        )),
        "{plain}"
    );
    // The command line wins over the file, and the line shows its values.
    let over = sweep(&[
        "--beta",
        "0.999",
        "--variant",
        "printed-bpa",
        "--mapper",
        "sigma_turn=0.2",
        "--mapper",
        "nth_lap.window=3",
    ]);
    assert!(
        over.contains(
            "Mapper settings: beta = 0.999, bpa = printed, dof = n, eta = paper, \
             nth_lap.min_count = 2, nth_lap.window = 3, odometry.sigma_length = 0.1, \
             odometry.sigma_length_floor = 0.0, odometry.sigma_turn = 0.2, \
             odometry.sigma_turn_floor = 0.0.\n"
        ),
        "{over}"
    );
}
