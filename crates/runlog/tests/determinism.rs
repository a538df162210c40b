//! The same inputs give a byte-identical file, in memory or on disk.

mod common;

use common::synthetic::{self, run_bytes};
use cornerbot_runlog::Recorder;

#[test]
fn same_inputs_give_identical_bytes() {
    let (a, _) = run_bytes(42, 400);
    let (b, _) = run_bytes(42, 400);
    assert_eq!(a.len(), b.len());
    assert!(a == b, "two recordings of the same run differ");

    let path = common::temp_path("determinism.mcap");
    let mut rec = Recorder::create(&path, synthetic::config(42)).unwrap();
    synthetic::record(&mut rec, 42, 400, |_| {}).unwrap();
    rec.finish().unwrap();
    let c = std::fs::read(&path).unwrap();
    assert!(a == c, "file recording differs from the in-memory one");
}

#[test]
fn different_inputs_give_different_bytes() {
    let (a, _) = run_bytes(1, 100);
    let (b, _) = run_bytes(2, 100);
    assert_ne!(a, b);
}
