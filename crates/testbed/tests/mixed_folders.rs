//! `world_files::expand_taking`: a folder's files of another kind than the one wanted are
//! skipped and listed with their kind; files named alone, and files that load as no kind, are
//! kept for the caller's loading to report; a folder with none of the kind is refused.

use std::path::{Path, PathBuf};

use cornerbot_testbed::world_files::{expand_taking, FileKind};
use cornerbot_testbed::TestbedError;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A folder removed when dropped.
struct Dir(PathBuf);

impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn mixed(name: &str) -> Dir {
    let dir = std::env::temp_dir().join(format!("cornerbot-mixed-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(
        root().join("scenarios/paper/w1-room.ron"),
        dir.join("b-room.ron"),
    )
    .unwrap();
    std::fs::copy(
        root().join("assets/robots/paper.ron"),
        dir.join("c-robot.ron"),
    )
    .unwrap();
    std::fs::write(
        dir.join("a-scenario.ron"),
        "Scenario(world: File(\"b-room.ron\"), robot: \"c-robot.ron\", noise: Ideal, seed: 1)\n",
    )
    .unwrap();
    Dir(dir)
}

fn bundled() -> PathBuf {
    root().join("scenarios/physics")
}

#[test]
fn each_kind_takes_its_files_and_lists_the_others() {
    let d = mixed("kinds");
    let dir = &d.0;
    let given = [dir.clone()];
    let scenarios = expand_taking(&given, &bundled(), FileKind::Scenario).unwrap();
    assert_eq!(scenarios.files, vec![dir.join("a-scenario.ron")]);
    assert_eq!(
        scenarios.skipped,
        vec![
            (dir.join("b-room.ron"), FileKind::World),
            (dir.join("c-robot.ron"), FileKind::Robot)
        ]
    );
    let worlds = expand_taking(&given, &bundled(), FileKind::World).unwrap();
    assert_eq!(worlds.files, vec![dir.join("b-room.ron")]);
    assert_eq!(
        worlds.skipped,
        vec![
            (dir.join("a-scenario.ron"), FileKind::Scenario),
            (dir.join("c-robot.ron"), FileKind::Robot)
        ]
    );
}

#[test]
fn named_files_and_broken_files_are_kept_for_their_own_errors() {
    let d = mixed("kept");
    let dir = &d.0;
    // Named alone: kept, whatever it is.
    let named = expand_taking(&[dir.join("b-room.ron")], &bundled(), FileKind::Scenario).unwrap();
    assert_eq!(named.files, vec![dir.join("b-room.ron")]);
    assert!(named.skipped.is_empty());
    // In the folder but of no kind: kept, so that loading it reports its error.
    std::fs::write(dir.join("d-typo.ron"), "Scenario(wrld: 1)\n").unwrap();
    let found = expand_taking(std::slice::from_ref(dir), &bundled(), FileKind::Scenario).unwrap();
    assert_eq!(
        found.files,
        vec![dir.join("a-scenario.ron"), dir.join("d-typo.ron")]
    );
}

#[test]
fn a_folder_without_the_kind_is_refused_naming_what_it_holds() {
    let d = mixed("none");
    let dir: &Path = &d.0;
    std::fs::remove_file(dir.join("a-scenario.ron")).unwrap();
    let err = expand_taking(&[dir.to_path_buf()], &bundled(), FileKind::Scenario).unwrap_err();
    assert!(
        matches!(&err, TestbedError::OnlyOtherKinds { skipped: 2, .. }),
        "{err:?}"
    );
    assert!(
        err.to_string().ends_with(
            "none of the 2 .ron files in this folder is a scenario file (they are world files \
             and robot descriptions)"
        ),
        "{err}"
    );
}
