//! Logs under faults, from the command line: a run killed mid-write, recovered and replayed; a
//! cut log's damage not hidden behind "no mapper start"; `--mapper` keys given twice; compressed
//! chunks (which `recover` cannot help with); and `recover` never writing over its input.

mod common;

use std::path::{Path, PathBuf};

use common::{cornerbot, text};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A fresh, empty folder for one test.
fn fresh_dir(name: &str) -> PathBuf {
    common::fresh_dir("log_qa", name)
}

/// The corridor run's log, made once for all tests.
fn corridor_log() -> &'static Path {
    common::corridor_log("log_qa")
}

/// `log` cut to `fraction` of its bytes, at `path`.
fn cut(log: &Path, fraction: f64, path: &Path) {
    let bytes = std::fs::read(log).unwrap();
    let n = (bytes.len() as f64 * fraction) as usize;
    std::fs::write(path, &bytes[..n]).unwrap();
}

/// Messages `inspect --json` reads in `log`.
fn inspected_messages(log: &Path) -> u64 {
    let o = cornerbot(&["inspect", s(log), "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    json["message_count"].as_u64().unwrap()
}

#[test]
fn a_recovered_log_replays_and_says_where_the_original_was_cut() {
    let dir = fresh_dir("recovered");
    let input = dir.join("cut.mcap");
    cut(corridor_log(), 0.4, &input);
    let readable = inspected_messages(&input);
    let o = cornerbot(&["recover", s(&input), "--json"]);
    assert!(o.status.success(), "{}", text(&o).1);
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["messages_recovered"].as_u64(), Some(readable));
    let recovered = dir.join("cut.recovered.mcap");

    let o = cornerbot(&["replay", s(&recovered)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("identical"), "{out}");
    assert!(
        out.contains("rebuilt by `cornerbot recover`")
            && out.contains("with the last readable chunk of the original"),
        "{out}"
    );
    let o = cornerbot(&["replay", s(&recovered), "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        json["recovered"]["bytes_lost"], report["bytes_lost"],
        "{json}"
    );
    assert!(json["recovered"]["damage"]
        .as_str()
        .unwrap()
        .contains("byte"));

    // An original log says nothing of the kind.
    let o = cornerbot(&["replay", s(corridor_log()), "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(json["recovered"].is_null(), "{json}");
}

#[cfg(unix)]
#[test]
fn a_run_killed_mid_write_is_recovered_whole_chunk_by_chunk() {
    use std::process::{Command, Stdio};
    use std::time::Duration;
    let dir = fresh_dir("killed");
    for (i, delay_ms) in [10u64, 30].into_iter().enumerate() {
        let out = dir.join(format!("run-{i}"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_cornerbot"))
            .args(["run", "corridor", "--out", s(&out)])
            .current_dir(common::root())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay_ms));
        let _ = child.kill(); // SIGKILL
        let _ = child.wait();
        let log = out.join("run.mcap");
        // Killed before the log was opened, or after the run: nothing to recover here.
        if !log.exists() {
            continue;
        }
        let before = std::fs::read(&log).unwrap();
        let o = cornerbot(&["inspect", s(&log)]);
        let (_, err) = text(&o);
        assert!(!err.contains("panicked"), "{err}");
        let o = cornerbot(&["recover", s(&log), "--json"]);
        let (out_text, err) = text(&o);
        assert!(!err.contains("panicked"), "{err}");
        assert_eq!(
            std::fs::read(&log).unwrap(),
            before,
            "recover changed its input"
        );
        if !o.status.success() {
            // Killed between creating the log and its first write, the file is empty.
            let why = if before.is_empty() {
                "the file is empty"
            } else {
                "no message could be kept"
            };
            assert!(err.contains(why), "{err}");
            continue;
        }
        let report: serde_json::Value = serde_json::from_slice(out_text.as_bytes()).unwrap();
        // A kill can tear the chunk being written (the OS gets the file in buffer-sized
        // writes): only that torn tail, after the last whole record, may be lost.
        let lost = report["bytes_lost"].as_u64().unwrap();
        match report["damage"]["offset"].as_u64() {
            Some(at) => assert_eq!(
                at + lost,
                report["input_bytes"].as_u64().unwrap(),
                "{report}"
            ),
            None => assert_eq!(lost, 0, "{report}"),
        }
        assert_eq!(
            report["messages_recovered"].as_u64(),
            Some(inspected_messages(&log))
        );
        let o = cornerbot(&["replay", s(&out.join("run.recovered.mcap"))]);
        let (replayed, err) = text(&o);
        assert!(o.status.success(), "{err}");
        assert!(replayed.contains("`cornerbot recover`"), "{replayed}");
    }
}

#[test]
fn a_damaged_log_without_its_mapper_start_reports_the_damage() {
    let dir = fresh_dir("no-start");
    let input = dir.join("early.mcap");
    // The corridor's first corner comes after some 20 s of 666: 1 % of the file is before it.
    cut(corridor_log(), 0.01, &input);
    let o = cornerbot(&["replay", s(&input), "--mapper", "beta=0.999"]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(!err.contains("reached no corner"), "{err}");
    assert!(
        err.contains("early.mcap: byte ") && err.contains("file ends"),
        "{err}"
    );
}

#[test]
fn a_mapper_key_given_twice_is_refused() {
    let log = corridor_log();
    for (first, second, key) in [
        ("beta=0.999", "beta=0.5", "beta"),
        ("r*=0.5", "r_star=0.7", "r_star"),
        ("variant=paper", "variant=printed-bpa", "variant"),
    ] {
        let o = cornerbot(&[
            "replay",
            s(log),
            "--mapper",
            first,
            "--mapper",
            second,
            "--json",
        ]);
        let (out, err) = text(&o);
        assert!(!o.status.success(), "{first} {second}: {out}");
        assert!(out.is_empty(), "{out}");
        assert!(
            err.contains(&format!(
                "--mapper {second}: `{key}` is already given (`{first}`)"
            )),
            "{err}"
        );
    }
    // A variant, then one of the settings it makes, is one change after another.
    let o = cornerbot(&[
        "replay",
        s(log),
        "--mapper",
        "variant=renormalised",
        "--mapper",
        "eta=paper",
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
}

/// A log whose one chunk is compressed with `bz2`, which no cornerbot reader reads (`zstd` and
/// `lz4` are: tests/compressed_logs.rs).
fn zstd_log(path: &Path) -> u64 {
    fn record(out: &mut Vec<u8>, opcode: u8, body: &[u8]) {
        out.push(opcode);
        out.extend_from_slice(&(body.len() as u64).to_le_bytes());
        out.extend_from_slice(body);
    }
    fn string(out: &mut Vec<u8>, s: &str) {
        out.extend_from_slice(&(s.len() as u32).to_le_bytes());
        out.extend_from_slice(s.as_bytes());
    }
    let mut f = b"\x89MCAP0\r\n".to_vec();
    let mut header = Vec::new();
    string(&mut header, "");
    string(&mut header, "elsewhere");
    record(&mut f, 0x01, &header);
    let at = f.len() as u64;
    let mut chunk = [0u64, 0, 100].map(u64::to_le_bytes).concat();
    chunk.extend_from_slice(&0u32.to_le_bytes());
    string(&mut chunk, "bz2");
    chunk.extend_from_slice(&4u64.to_le_bytes());
    chunk.extend_from_slice(b"BZh9");
    record(&mut f, 0x06, &chunk);
    std::fs::write(path, f).unwrap();
    at
}

#[test]
fn inspect_of_a_compressed_chunk_does_not_send_you_to_recover() {
    let dir = fresh_dir("zstd");
    let log = dir.join("zstd.mcap");
    let at = zstd_log(&log);
    let o = cornerbot(&["inspect", s(&log)]);
    let (out, err) = text(&o);
    assert!(!o.status.success());
    assert!(out.contains("UNREADABLE"), "{out}");
    assert!(
        err.contains(&format!("zstd.mcap: unreadable from byte offset {at}"))
            && err.contains("compressed with `bz2`"),
        "{err}"
    );
    assert!(!format!("{out}{err}").contains("cornerbot recover"));
}

#[test]
fn recover_of_a_temporary_name_keeps_its_input() {
    let dir = fresh_dir("tmp-name");
    let input = dir.join("cut.mcap.recovering");
    cut(corridor_log(), 0.05, &input);
    let before = std::fs::read(&input).unwrap();
    let output = dir.join("cut.mcap");
    let o = cornerbot(&["recover", s(&input), "-o", s(&output)]);
    assert!(o.status.success(), "{}", text(&o).1);
    assert_eq!(std::fs::read(&input).unwrap(), before);
    let o = cornerbot(&["inspect", s(&output)]);
    assert!(o.status.success(), "{}", text(&o).1);
}

#[test]
fn a_flipped_bit_in_the_first_chunk_loses_only_that_chunk() {
    // The recorder's first chunk holds the channel definitions and no message: before, `recover`
    // kept nothing of such a log, and `inspect` said so. Now every message is kept.
    let dir = fresh_dir("first-chunk");
    let input = dir.join("flipped.mcap");
    let mut bytes = std::fs::read(corridor_log()).unwrap();
    // Magic (8), header record (9 + its length), then the first chunk record.
    let header_len = u64::from_le_bytes(bytes[9..17].try_into().unwrap()) as usize;
    let chunk_at = 8 + 9 + header_len;
    assert_eq!(bytes[chunk_at], 0x06, "a chunk follows the header");
    let chunk_len = u64::from_le_bytes(bytes[chunk_at + 1..chunk_at + 9].try_into().unwrap());
    bytes[chunk_at + 9 + chunk_len as usize / 2] ^= 0x10;
    std::fs::write(&input, &bytes).unwrap();
    let whole = inspected_messages(corridor_log());

    let o = cornerbot(&["inspect", s(&input)]);
    let (out, _) = text(&o);
    assert!(
        out.contains(&format!("would keep {whole} messages")),
        "{out}"
    );
    let o = cornerbot(&["recover", s(&input)]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains(&format!("recovered {whole} messages"))
            && out.contains("channel definitions taken from the input's summary"),
        "{out}"
    );
    let o = cornerbot(&["replay", s(&dir.join("flipped.recovered.mcap"))]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("identical"), "{out}");
}
