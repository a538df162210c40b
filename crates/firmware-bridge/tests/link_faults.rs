#![cfg(unix)]
//! Link faults over a pseudo-terminal: bit flips at 1e-3, dropped bytes, garbage bursts and an
//! unplug/replug, between the board state machine and `BoardRobot` (see `common/fault_link.rs`).

mod common;

use std::time::Duration;

use common::fault_link::{run, FaultRun};
use cornerbot_firmware_bridge::faults::FaultConfig;
use cornerbot_firmware_bridge::message::msg_type;
use cornerbot_firmware_bridge::BoardConfig;

#[test]
fn corrupted_frames_are_rejected_gaps_counted_and_motors_stop_while_unplugged() {
    let dir = std::env::temp_dir().join(format!("cornerbot-faults-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let report = run(
        FaultRun {
            faults: FaultConfig {
                bit_flip_rate: 1e-3,
                drop_rate: 1e-3,
                insert_rate: 0.0,
                burst_rate: 2e-4,
                burst_max: 40,
            },
            seed: 7,
            duration: Duration::from_secs(5),
            frame_period_ms: 5,
            unplug: Some((Duration::from_millis(2000), Duration::from_millis(600))),
            host: BoardConfig {
                reconnect_timeout_ms: 200,
                ..BoardConfig::default()
            },
        },
        &dir,
    );
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!("{}", serde_json::to_string_pretty(&report).unwrap());
    let h = &report.host;

    // Enough traffic to mean something, and real corruption in it.
    // (1000 frames at 5 ms if the board thread is never delayed; a loaded machine gives fewer.)
    assert!(report.frames_sent > 500, "{}", report.frames_sent);
    assert!(report.frames_touched > 80, "{}", report.frames_touched);
    // Every corrupted frame was rejected: nothing accepted differs from what was sent.
    assert_eq!(report.false_accepts, 0);
    assert!(h.crc_rejected > 30, "CRC rejections: {}", h.crc_rejected);
    // Resynchronisation: the host kept accepting frames after every corruption.
    assert!(report.frames_accepted as f64 > 0.5 * report.frames_sent as f64);
    // Gaps are counted, and the accounting closes exactly.
    assert!(h.seq_gaps > 0 && h.frames_missed >= report.frames_unplugged);
    assert!(
        report.seq_accounting_closes,
        "accepted + missed != seq span"
    );
    // The unplug: seen, reconnected, commands refused while down, never replayed.
    assert!(h.link_losses >= 1 && h.reconnects >= 1);
    assert!(report.disconnected_errors >= 1);
    assert_eq!(report.commands_refused, report.disconnected_errors);
    assert_eq!(
        report.motors_250ms_after_unplug,
        Some([0, 0]),
        "board watchdog"
    );
    assert_eq!(report.first_after_reconnect, Some(msg_type::STOP));
    assert_eq!(report.motors_at_reconnect, Some([0, 0]));
    // The board rejected corrupted host frames by CRC too.
    assert!(report.board_crc_errors > 0);
}
