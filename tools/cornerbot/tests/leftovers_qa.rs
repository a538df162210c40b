//! Four small defects earlier sessions left: `inspect`'s advice on a damaged log matches what
//! `recover` then does; `run`'s default folder names one set of settings one way; the `--csv` of
//! `sweep --physics` and `compare` records the mapper settings; their JSON records a start off
//! the behaviour's follow distance.

mod common;

use std::path::{Path, PathBuf};

use common::{cornerbot_in, root, text, tmp_in};
use serde_json::Value;

/// A scratch folder, removed with everything in it when the test ends (passed or failed).
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let dir = tmp_in("leftovers_qa", name);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
        // The group folder too, once the last test's is gone (fails while others remain).
        if let Some(group) = self.0.parent() {
            let _ = std::fs::remove_dir(group);
        }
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

/// `cornerbot ARGS` in `dir`, which must succeed: its standard output.
fn ok(dir: &Path, args: &[&str]) -> String {
    let (code, out, err) = cornerbot(dir, args);
    assert_eq!(code, Some(0), "cornerbot {args:?}: {err}");
    out
}

/// The w1 room's log (a short run), in `dir`.
fn w1_log(dir: &Path) -> PathBuf {
    let out = dir.join("w1");
    ok(&root(), &["run", "w1-room", "--out", s(&out)]);
    out.join("run.mcap")
}

// --- 1. `inspect` of a damaged log says what `recover` would keep -------------------------

#[test]
fn inspect_of_a_log_cut_inside_its_first_chunk_says_recover_would_keep_nothing() {
    let dir = Scratch::new("cut-first-chunk");
    let bytes = std::fs::read(w1_log(&dir.0)).unwrap();
    let cut = dir.0.join("cut.mcap");
    std::fs::write(&cut, &bytes[..3000]).unwrap();

    let (code, out, err) = cornerbot(&dir.0, &["inspect", s(&cut), "--json"]);
    assert_eq!(code, Some(1), "a damaged log is an error: {err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    // The cut lies inside the first chunk: no chunk is whole.
    assert_eq!(v["chunk_count"], 0, "{out}");
    assert!(v["damage"]["offset"].as_u64().unwrap() < 3000, "{out}");
    assert_eq!(v["recoverable"]["messages"], 0, "{out}");
    assert_eq!(v["recoverable"]["chunks"], 0, "{out}");

    let (code, out, err) = cornerbot(&dir.0, &["inspect", s(&cut)]);
    assert_eq!(code, Some(1));
    assert!(
        out.contains("recover:   would keep nothing: no complete chunk is readable"),
        "{out}"
    );
    assert!(
        err.contains("(`cornerbot recover` would keep nothing: no complete chunk is readable)"),
        "{err}"
    );
    assert!(!err.contains("keeps the complete chunks"), "{err}");
    assert!(!out.contains("run `cornerbot recover`"), "{out}");

    // And so it is: recover keeps nothing and writes nothing.
    let (code, _, err) = cornerbot(&dir.0, &["recover", s(&cut)]);
    assert_eq!(code, Some(1));
    assert!(err.contains("no message could be kept"), "{err}");
    assert!(!dir.0.join("cut.recovered.mcap").exists());
}

#[test]
fn inspect_of_a_log_cut_later_says_what_recover_then_keeps() {
    let dir = Scratch::new("cut-later");
    let bytes = std::fs::read(w1_log(&dir.0)).unwrap();
    let cut = dir.0.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let (code, out, _) = cornerbot(&dir.0, &["inspect", s(&cut), "--json"]);
    assert_eq!(code, Some(1));
    let inspected: Value = serde_json::from_str(&out).unwrap();
    let (code, text_out, err) = cornerbot(&dir.0, &["inspect", s(&cut)]);
    assert_eq!(code, Some(1));

    let out = dir.0.join("kept.mcap");
    let report: Value =
        serde_json::from_str(&ok(&dir.0, &["recover", s(&cut), "-o", s(&out), "--json"])).unwrap();
    let r = &inspected["recoverable"];
    assert!(r["messages"].as_u64().unwrap() > 0, "{inspected}");
    assert_eq!(r["messages"], report["messages_recovered"]);
    assert_eq!(r["chunks"], report["chunks_recovered"]);
    assert_eq!(r["bytes_lost"], report["bytes_lost"]);
    let said = format!(
        "would keep {} messages in {} complete chunks, losing {} bytes",
        r["messages"], r["chunks"], r["bytes_lost"]
    );
    assert!(
        text_out.contains(&format!("recover:   {said}")),
        "{text_out}"
    );
    assert!(
        err.contains(&format!("(`cornerbot recover` {said})")),
        "{err}"
    );

    // A whole log has nothing to recover.
    let (code, out, _) = cornerbot(
        &dir.0,
        &["inspect", s(&dir.0.join("w1/run.mcap")), "--json"],
    );
    assert_eq!(code, Some(0));
    let v: Value = serde_json::from_str(&out).unwrap();
    assert!(v["recoverable"].is_null(), "{out}");
}
