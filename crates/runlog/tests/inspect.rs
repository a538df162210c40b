//! `inspect`'s summary: duration, channels with counts and rates, metadata, damage; as JSON and
//! as text. And `recover` on files, including in place.

mod common;

use common::synthetic::{self, run_bytes, FRAMES_PER_S};
use cornerbot_runlog::{recover, summarize, topic, LogReader};

#[test]
fn summary_of_a_complete_log() {
    let path = common::temp_path("inspect.mcap");
    let (bytes, w) = run_bytes(31, 5 * FRAMES_PER_S);
    std::fs::write(&path, &bytes).unwrap();
    let s = summarize(&path).unwrap();
    assert!(s.complete && s.data_complete && s.damage.is_none());
    assert_eq!(s.file_bytes, bytes.len() as u64);
    assert_eq!(s.message_count, w.counts.values().sum::<u64>());
    assert!((s.duration_s - (5 * FRAMES_PER_S - 1) as f64 * 0.02).abs() < 1e-9);
    let frames = s
        .channels
        .iter()
        .find(|c| c.topic == topic::FRAMES)
        .unwrap();
    assert_eq!(frames.message_count, 5 * FRAMES_PER_S);
    assert!((frames.rate_hz.unwrap() - 50.0).abs() < 1e-9);
    assert_eq!(s.metadata[0].entries["seed"], "31");
    assert_eq!(s.attachments.len(), 2);

    let json = serde_json::to_value(&s).unwrap();
    assert_eq!(json["channels"][0]["topic"], topic::FRAMES);
    assert_eq!(json["metadata"][0]["name"], "cornerbot.run");
    let text = s.to_string();
    assert!(text.contains("status:    complete"), "{text}");
    assert!(text.contains("/cornerbot/frames"), "{text}");
    assert!(text.contains("50.00 Hz"), "{text}");
}

#[test]
fn summary_and_recovery_of_a_damaged_log() {
    let path = common::temp_path("inspect-cut.mcap");
    let (bytes, _) = run_bytes(32, 4 * FRAMES_PER_S);
    let cut = bytes.len() * 2 / 3;
    std::fs::write(&path, &bytes[..cut]).unwrap();
    let s = summarize(&path).unwrap();
    assert!(!s.complete && !s.data_complete);
    let d = s.damage.clone().unwrap();
    assert!(d.offset <= cut as u64);
    assert!(s.to_string().contains("DAMAGED at byte"), "{s}");
    assert!(s.message_count > 0);

    // In place: the input is read whole before the output replaces it.
    let report = recover(&path, &path).unwrap();
    assert_eq!(report.messages_recovered, s.message_count);
    assert_eq!(report.input_bytes, cut as u64);
    let fixed = LogReader::open(&path).unwrap();
    assert_eq!(fixed.message_count(), s.message_count);
    assert_eq!(
        fixed.run_metadata().unwrap(),
        synthetic::config(32).metadata
    );
    let again = summarize(&path).unwrap();
    assert!(again.complete);
}
