//! What the command-line tests share: the binary run from the repository root (or a folder),
//! its output as text, scratch files, and a virtual board to drive.
#![allow(dead_code)] // each test crate uses its own part of it

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};

/// The repository root, where a user runs the README's commands.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The bundled paper robot's description, by absolute path (for scenario files written
/// outside the repository).
pub fn paper_robot() -> String {
    root()
        .join("assets/robots/paper.ron")
        .canonicalize()
        .unwrap()
        .display()
        .to_string()
}

/// `cornerbot ARGS` in `dir`.
pub fn cornerbot_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cornerbot"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("cornerbot runs")
}

/// `cornerbot ARGS` in `dir`, the arguments as OS strings (they may not be UTF-8).
pub fn cornerbot_os(dir: &Path, args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cornerbot"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("cornerbot runs")
}

/// `cornerbot ARGS` in the repository root.
pub fn cornerbot(args: &[&str]) -> Output {
    cornerbot_in(&root(), args)
}

/// `cornerbot ARGS` in the repository root, which must fail (exit code 1, no panic): its
/// standard error.
pub fn fails(args: &[&str]) -> String {
    let o = cornerbot(args);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "cornerbot {args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

/// `cornerbot sweep --physics w1 --noise ideal --runs 1 EXTRA…`, which must fail: its standard
/// error.
pub fn physics_sweep_fails(extra: &[&str]) -> String {
    let mut args = vec![
        "sweep",
        "--physics",
        "w1",
        "--noise",
        "ideal",
        "--runs",
        "1",
    ];
    args.extend(extra);
    fails(&args)
}

/// Standard output and standard error as text.
pub fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// `name` in the scratch folder `group` (created) under Cargo's temporary directory.
pub fn tmp_in(group: &str, name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(group);
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// The fresh, empty folder `name` in the scratch folder `group` (anything left there from an
/// earlier run removed).
pub fn fresh_dir(group: &str, name: &str) -> PathBuf {
    let dir = tmp_in(group, name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A scratch folder for one test, fresh when made and removed when the test ends (also when it
/// fails).
pub struct Scratch(pub PathBuf);

impl Scratch {
    /// `NAME` in the scratch folder `group` under Cargo's temporary directory (the group
    /// folder goes too, once its last test's folder is gone).
    pub fn new(group: &str, name: &str) -> Self {
        Scratch(fresh_dir(group, name))
    }

    /// A folder in the system's temporary directory, outside the checkout (so that a search for
    /// referenced files up the parents does not reach the repository).
    pub fn outside(prefix: &str, name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("{prefix}-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }

    /// `rel` in the folder.
    pub fn join(&self, rel: &str) -> PathBuf {
        self.0.join(rel)
    }

    /// `rel` in the folder, as text (for an argument).
    pub fn path(&self, rel: &str) -> String {
        self.0.join(rel).to_str().unwrap().to_owned()
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
        // The group folder of `new`, once empty (fails while other tests' folders remain; the
        // system's temporary directory is never empty).
        if let Some(group) = self.0.parent() {
            if group.starts_with(env!("CARGO_TARGET_TMPDIR")) {
                let _ = std::fs::remove_dir(group);
            }
        }
    }
}

/// A path as a command-line argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `cornerbot ARGS` in `dir`: its exit code, standard output and standard error (a panic
/// fails the test).
pub fn run_in(dir: &Path, args: &[&str]) -> (Option<i32>, String, String) {
    let o = cornerbot_in(dir, args);
    let (out, err) = text(&o);
    assert!(!err.contains("panicked"), "cornerbot {args:?}: {err}");
    (o.status.code(), out, err)
}

/// The folders in `dir/out` (what `run` names by default), sorted.
pub fn out_folders(dir: &Path) -> Vec<String> {
    names_in(&dir.join("out"))
}

/// The names in the folder `dir`, sorted (none when it does not exist).
pub fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

/// The log of the flagship corridor run (about 0.1 s of work, 25 MB), made in `group` the first
/// time a test of this test crate asks for it.
pub fn corridor_log(group: &str) -> &'static Path {
    static LOG: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    LOG.get_or_init(|| {
        let dir = fresh_dir(group, "corridor");
        let o = cornerbot(&["run", "corridor", "--out", dir.to_str().unwrap()]);
        assert!(o.status.success(), "{}", text(&o).1);
        dir.join("run.mcap")
    })
}

/// `cornerbot virtual-board` serving the w2 L-room in lock step (it exits 2 s after its host
/// goes), and the pseudo-terminal it prints.
#[cfg(unix)]
pub fn virtual_board() -> (Child, String) {
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    let mut vb = Command::new(env!("CARGO_BIN_EXE_cornerbot"))
        .args([
            "virtual-board",
            "scenarios/physics/w2-l-room.ron",
            "--lock-step",
            "--host-gone",
            "2",
        ])
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut port = String::new();
    BufReader::new(vb.stdout.take().unwrap())
        .read_line(&mut port)
        .unwrap();
    let port = port.trim().to_string();
    assert!(port.starts_with("/dev/"), "{port:?}");
    (vb, port)
}
