//! Logs larger than memory (issue 5): `summarize` and `recover` map the file and count or
//! stream its messages instead of holding them. What they give must be exactly what the
//! in-memory paths give — `LogReader::from_bytes_partial(..).summary()` and `recover_bytes` —
//! on good, truncated, bit-flipped and compressed logs, and on a log a recorder is writing.

mod common;
#[path = "common/compress.rs"]
mod compress;

use common::{synthetic, temp_path};
use compress::compressed_copy;
use cornerbot_runlog::recover::recover_bytes;
use cornerbot_runlog::{recover, summarize, LogReader, RecoverError};

/// A 6 s synthetic recorder log, many chunks.
fn original() -> Vec<u8> {
    synthetic::run_bytes(5, 6 * synthetic::FRAMES_PER_S).0
}

/// Good, truncated, bit-flipped and compressed variants of `original()`, by name.
fn variants() -> Vec<(String, Vec<u8>)> {
    let good = original();
    let mut out = vec![("good".to_owned(), good.clone())];
    for pct in [3, 35, 60, 99] {
        out.push((format!("cut{pct}"), good[..good.len() * pct / 100].to_vec()));
    }
    for pct in [10, 40, 70, 98] {
        let mut bad = good.clone();
        let at = good.len() * pct / 100;
        bad[at] ^= 0x10;
        out.push((format!("flip{pct}"), bad));
    }
    for c in ["zstd", "lz4"] {
        let z = compressed_copy(&good, c);
        out.push((format!("{c}-cut50"), z[..z.len() / 2].to_vec()));
        let mut bad = z.clone();
        let at = z.len() / 3;
        bad[at] ^= 0x04;
        out.push((format!("{c}-flip33"), bad));
        out.push((c.to_owned(), z));
    }
    out
}

/// `summarize` of the file, as JSON, or the error's text.
fn mapped_summary(path: &std::path::Path) -> Result<serde_json::Value, String> {
    summarize(path)
        .map(|s| serde_json::to_value(s).unwrap())
        .map_err(|e| e.to_string())
}

/// The same bytes read into memory and walked keeping every message, summarised.
fn in_memory_summary(path: &std::path::Path, bytes: Vec<u8>) -> Result<serde_json::Value, String> {
    LogReader::from_bytes_partial(path, bytes)
        .map(|p| serde_json::to_value(p.log.summary()).unwrap())
        .map_err(|e| e.to_string())
}

#[test]
fn inspect_of_a_mapped_file_equals_inspect_of_its_bytes_in_memory() {
    for (name, bytes) in variants() {
        let path = temp_path(&format!("big-inspect-{name}.mcap"));
        std::fs::write(&path, &bytes).unwrap();
        let mapped = mapped_summary(&path);
        assert_eq!(mapped, in_memory_summary(&path, bytes), "{name}");
        // `open_partial` reads the file and keeps the messages: the same summary again.
        let opened = LogReader::open_partial(&path)
            .map(|p| serde_json::to_value(p.log.summary()).unwrap())
            .map_err(|e| e.to_string());
        assert_eq!(opened, mapped, "{name}");
        // `cut3` ends inside the first chunk: no message read.
        let s = mapped.unwrap();
        assert_eq!(
            s["message_count"].as_u64().unwrap() > 0,
            name != "cut3",
            "{name}"
        );
        std::fs::remove_file(&path).unwrap();
    }
}

#[test]
fn recover_to_a_file_is_byte_identical_to_recover_in_memory() {
    for (name, bytes) in variants() {
        let input = temp_path(&format!("big-recover-{name}.mcap"));
        let output = temp_path(&format!("big-recover-{name}.out.mcap"));
        std::fs::write(&input, &bytes).unwrap();
        let (want, want_report) = recover_bytes(&bytes).unwrap();
        if want_report.messages_recovered == 0 {
            // Nothing to keep (`cut3` ends inside the first chunk): refused, nothing written.
            let err = recover(&input, &output).unwrap_err();
            assert!(
                matches!(err, RecoverError::NothingKept { .. }),
                "{name}: {err}"
            );
            assert!(!output.exists(), "{name}");
            std::fs::remove_file(&input).unwrap();
            continue;
        }
        let report = recover(&input, &output).unwrap();
        assert_eq!(report, want_report, "{name}");
        assert_eq!(std::fs::read(&output).unwrap(), want, "{name}");
        assert_eq!(report.output_bytes, want.len() as u64, "{name}");
        // The recovered file is whole, and holds every message kept.
        let back = LogReader::open(&output).unwrap();
        assert_eq!(back.message_count(), report.messages_recovered, "{name}");
        std::fs::remove_file(&input).unwrap();
        std::fs::remove_file(&output).unwrap();
    }
}

#[test]
fn refusals_are_unchanged_and_write_nothing() {
    let dir = temp_path("big-refusals");
    std::fs::create_dir_all(&dir).unwrap();
    let output = dir.join("out.mcap");
    // Empty, not MCAP, only the magic: `inspect` errs as the in-memory read does.
    let magic = b"\x89MCAP0\r\n".to_vec();
    for (name, bytes) in [
        ("empty", Vec::new()),
        ("text", b"not a log at all".to_vec()),
        ("magic", magic),
    ] {
        let path = dir.join(format!("{name}.mcap"));
        std::fs::write(&path, &bytes).unwrap();
        assert_eq!(
            mapped_summary(&path).err(),
            in_memory_summary(&path, bytes.clone()).err(),
            "{name}"
        );
        let err = recover(&path, &output).unwrap_err();
        match name {
            "magic" => assert!(matches!(err, RecoverError::NothingKept { .. }), "{err}"),
            _ => assert!(matches!(err, RecoverError::NotMcap { .. }), "{err}"),
        }
        assert!(
            err.to_string().contains(&path.display().to_string()),
            "{err}"
        );
        assert!(!output.exists(), "{name}");
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".recovering-"))
            .collect();
        assert!(leftovers.is_empty(), "{name}: {leftovers:?}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_log_a_recorder_is_writing_is_read_as_it_is_now() {
    // This process stands for the recorder: it holds the exclusive lock `Recorder::create`
    // takes. The reader cannot take its shared lock, so it reads what is there (no map).
    let bytes = original();
    let cut = bytes[..bytes.len() / 2].to_vec();
    let path = temp_path("big-locked.mcap");
    std::fs::write(&path, &cut).unwrap();
    let writer = std::fs::OpenOptions::new().write(true).open(&path).unwrap();
    writer.try_lock().expect("the test takes the log's lock");
    assert_eq!(mapped_summary(&path), in_memory_summary(&path, cut.clone()));
    let output = temp_path("big-locked.out.mcap");
    let report = recover(&path, &output).unwrap();
    assert_eq!(
        std::fs::read(&output).unwrap(),
        recover_bytes(&cut).unwrap().0
    );
    assert!(report.messages_recovered > 0);
    drop(writer);
    std::fs::remove_file(&path).unwrap();
    std::fs::remove_file(&output).unwrap();
}

#[test]
fn recover_may_write_over_its_mapped_input() {
    // The output is a new file renamed into place: the map of the input stays valid.
    let bytes = original();
    let cut = bytes[..bytes.len() * 2 / 3].to_vec();
    let path = temp_path("big-in-place.mcap");
    std::fs::write(&path, &cut).unwrap();
    let (want, _) = recover_bytes(&cut).unwrap();
    recover(&path, &path).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), want);
    std::fs::remove_file(&path).unwrap();
}
