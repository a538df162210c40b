//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod killed;
pub mod layout;
pub mod python;
pub mod read_back;
pub mod schema_check;
pub mod synthetic;

use std::path::PathBuf;

/// A fresh path for a test file under cargo's per-target temporary directory.
pub fn temp_path(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("runlog-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    p
}
