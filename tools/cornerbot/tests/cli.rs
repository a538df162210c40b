//! The command line as a user runs it: the binary, from the repository root.

mod common;

use std::path::{Path, PathBuf};

use common::{cornerbot, text};

fn tmp(name: &str) -> PathBuf {
    common::tmp_in("cli", name)
}

#[test]
fn sweep_prints_the_fig3_table_and_writes_files() {
    let json = tmp("sweep.json");
    let csv = tmp("sweep.csv");
    let o = cornerbot(&[
        "sweep",
        "w1",
        "w7-comb",
        "--sigma",
        "4,16",
        "--runs",
        "2",
        "-q",
        "--json",
        json.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("| σ% | w1-room | w7-comb |"), "{out}");
    assert!(out.contains("**overall**"), "{out}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["cells"].as_array().unwrap().len(), 4);
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 5);
}

#[test]
fn trace_writes_jsonl_and_svg() {
    let out_dir = tmp("trace");
    let o = cornerbot(&[
        "trace",
        "w2",
        "--sigma",
        "8",
        "--seed",
        "3",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("outcome:"), "{err}");
    let jsonl = std::fs::read_to_string(out_dir.join("trace.jsonl")).unwrap();
    assert!(jsonl.lines().count() > 3);
    assert!(std::fs::read_to_string(out_dir.join("belief.svg"))
        .unwrap()
        .starts_with("<svg"));
}

#[test]
fn bad_input_is_a_clear_error_not_a_panic() {
    let o = cornerbot(&["sweep", "no-such-world", "-q"]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(
        err.contains("no-such-world") && !err.contains("panicked"),
        "{err}"
    );

    let o = cornerbot(&["sweep", "w1", "--variant", "bogus", "-q"]);
    let (_, err) = text(&o);
    assert!(
        !o.status.success() && err.contains("unknown variant"),
        "{err}"
    );

    let bad_world = tmp("bad.ron");
    std::fs::write(
        &bad_world,
        "World(name: \"x\", description: \"\", boundary: [(0.0, 0.0), (1.0, 0.0)])\n",
    )
    .unwrap();
    let o = cornerbot(&["sweep", bad_world.to_str().unwrap(), "-q"]);
    let (_, err) = text(&o);
    assert!(!o.status.success() && err.contains("bad.ron"), "{err}");

    let garbage = tmp("garbage.mcap");
    std::fs::write(&garbage, b"not a log at all").unwrap();
    let o = cornerbot(&["inspect", garbage.to_str().unwrap()]);
    let (_, err) = text(&o);
    assert!(!o.status.success() && err.contains("byte 0"), "{err}");
}

#[test]
fn inspect_and_recover_a_truncated_log() {
    // A plain log of 10 s of frames, written through the library.
    use testbed::runlog::{Recorder, RecorderConfig};
    let log = tmp("run.mcap");
    let mut rec = Recorder::create(&log, RecorderConfig::default()).unwrap();
    for i in 0..500u32 {
        let frame = hal_frame(i);
        rec.record_frame(u64::from(i) * 20_000_000, &frame).unwrap();
    }
    rec.finish().unwrap();
    let o = cornerbot(&["inspect", log.to_str().unwrap(), "--json"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["complete"], true);

    let bytes = std::fs::read(&log).unwrap();
    let cut = tmp("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let o = cornerbot(&["inspect", cut.to_str().unwrap()]);
    let (out, err) = text(&o);
    assert!(!o.status.success() && err.contains("byte offset"), "{err}");
    assert!(
        out.contains("/cornerbot/frames"),
        "readable part shown first: {out}"
    );

    let fixed = tmp("fixed.mcap");
    let o = cornerbot(&[
        "recover",
        cut.to_str().unwrap(),
        "-o",
        fixed.to_str().unwrap(),
        "--json",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let report: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(report["messages_recovered"].as_u64().unwrap() > 0, "{out}");
    assert!(cornerbot(&["inspect", fixed.to_str().unwrap()])
        .status
        .success());
    assert!(Path::new(&fixed).exists());
}

fn hal_frame(i: u32) -> hal::SensorFrame {
    hal::SensorFrame {
        seq: i,
        board_time_us: u64::from(i) * 20_000,
        ranges: [300, 310, 320, 330, 340],
        encoders: [i as i32, i as i32],
    }
}

#[test]
fn flagship_run_closes_correctly_and_its_log_replays() {
    let out = tmp("run-w2");
    let o = cornerbot(&[
        "run",
        "scenarios/physics/corridor.ron",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("correct loop closing"), "{err}");
    for f in ["map.svg", "belief.svg", "result.json", "run.mcap"] {
        assert!(out.join(f).exists(), "{f} missing; {err}");
    }
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(result["outcome"], "correct");
    assert_eq!(result["detection"]["recall"], 1.0);

    let log = out.join("run.mcap");
    let o = cornerbot(&["replay", log.to_str().unwrap()]);
    let (stdout, err) = text(&o);
    assert!(o.status.success(), "{stdout}{err}");
    assert!(stdout.contains("identical"), "{stdout}");

    let o = cornerbot(&[
        "replay",
        log.to_str().unwrap(),
        "--mapper",
        "beta=0.999",
        "--json",
    ]);
    let (stdout, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!(v.is_object());

    let o = cornerbot(&["replay", log.to_str().unwrap(), "--mapper", "bogus=1"]);
    assert!(!o.status.success());
    assert!(text(&o).1.contains("bogus"));

    // Cut short: `--json` still prints what the readable part gave, and the exit is 1.
    let bytes = std::fs::read(&log).unwrap();
    let cut = out.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let o = cornerbot(&["replay", cut.to_str().unwrap(), "--json"]);
    let (stdout, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!(
        v["damage"]["offset"].as_u64().unwrap() <= bytes.len() as u64 / 2,
        "{v}"
    );
    assert!(
        v["partial"]["replay"]["frames_replayed"].as_u64().unwrap() > 0,
        "{v}"
    );
    assert!(err.contains("the readable part was used"), "{err}");
    std::fs::remove_file(&cut).unwrap();

    // Same scenario, same seed, same command line: a byte-identical log. (The command line is
    // part of the log's metadata, so the second run writes to the same folder.)
    let first = std::fs::read(&log).unwrap();
    let o = cornerbot(&[
        "run",
        "scenarios/physics/corridor.ron",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let second = std::fs::read(&log).unwrap();
    assert!(
        first == second,
        "logs of the same run differ ({} vs {} bytes)",
        first.len(),
        second.len()
    );
}

#[cfg(unix)]
#[test]
fn board_drives_a_virtual_board_and_closes_the_loop() {
    let (mut vb, port) = common::virtual_board();
    let out = tmp("board");
    let o = cornerbot(&[
        "board",
        "--port",
        &port,
        "--sigma",
        "8",
        "--max-time",
        "400",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (_, err) = text(&o);
    let _ = vb.kill();
    let _ = vb.wait();
    assert!(o.status.success(), "{err}");
    assert!(err.contains("loop closed: v6 = v0"), "{err}");
    assert!(err.contains("0 CRC-rejected, 0 missed"), "{err}");
    let o = cornerbot(&["replay", out.join("board.mcap").to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o).1);
}

#[test]
fn sweep_takes_mapper_settings_and_records_them() {
    let json = tmp("sweep-mapper.json");
    let o = cornerbot(&[
        "sweep",
        "w1",
        "--sigma",
        "12",
        "--runs",
        "20",
        "-q",
        "--mapper",
        "max_frame=4",
        "--json",
        json.to_str().unwrap(),
    ]);
    let (_, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["params"]["max_frame"], 4, "{}", v["params"]);
    // What a cell sets itself is refused, not silently overwritten.
    let o = cornerbot(&["sweep", "w1", "-q", "--mapper", "sigma_turn=0"]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(
        err.contains("sigma_turn is set by --sigma and --turn-scale"),
        "{err}"
    );
    let o = cornerbot(&["sweep", "w1", "-q", "--mapper", "no_such=1"]);
    let (_, err) = text(&o);
    assert!(
        !o.status.success() && err.contains("no mapper parameter `no_such`"),
        "{err}"
    );
}
