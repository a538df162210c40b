//! Figures for the link under faults: frames sent / accepted / rejected / missed over a
//! pseudo-terminal with bit flips (1e-3 per bit), dropped bytes (1e-3), garbage bursts and one
//! unplug/replug, at the real board's 20 ms frame period.
//!
//! `cargo run -p cornerbot-firmware-bridge --example link_faults -- [seconds] [seed]`

#[path = "../tests/common/fault_link.rs"]
mod fault_link;

use std::time::Duration;

use cornerbot_firmware_bridge::faults::FaultConfig;
use cornerbot_firmware_bridge::BoardConfig;
use fault_link::{run, FaultRun};

fn main() {
    let mut args = std::env::args().skip(1);
    let secs: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(20);
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    let dir = std::env::temp_dir().join(format!("cornerbot-link-faults-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let report = run(
        FaultRun {
            faults: FaultConfig {
                bit_flip_rate: 1e-3,
                drop_rate: 1e-3,
                insert_rate: 0.0,
                burst_rate: 2e-4,
                burst_max: 40,
            },
            seed,
            duration: Duration::from_secs(secs),
            frame_period_ms: 20,
            unplug: Some((Duration::from_secs(secs / 2), Duration::from_millis(600))),
            host: BoardConfig {
                reconnect_timeout_ms: 200,
                ..BoardConfig::default()
            },
        },
        &dir,
    );
    let _ = std::fs::remove_dir_all(&dir);
    let h = &report.host;
    println!("link under faults, {secs} s, seed {seed}, 20 ms frames, one 600 ms unplug");
    println!(
        "  sensor frames sent by the board   {:>7}",
        report.frames_sent
    );
    println!(
        "    touched by the injector         {:>7}",
        report.frames_touched
    );
    println!(
        "    written while unplugged         {:>7}",
        report.frames_unplugged
    );
    println!(
        "  accepted by the host              {:>7}",
        report.frames_accepted
    );
    println!(
        "    of which differ from sent       {:>7}",
        report.false_accepts
    );
    println!("  rejected: CRC                     {:>7}", h.crc_rejected);
    println!("  rejected: malformed (COBS/length) {:>7}", h.malformed);
    println!(
        "  missed (sequence gaps)            {:>7} in {} gaps",
        h.frames_missed, h.seq_gaps
    );
    println!(
        "  accepted + missed = seq span      {:>7}",
        report.seq_accounting_closes
    );
    println!(
        "  link losses / reconnects          {:>3} / {}",
        h.link_losses, h.reconnects
    );
    println!(
        "  commands refused while down       {:>7}",
        report.commands_refused
    );
    println!(
        "  board motors 250 ms after unplug  {:?}",
        report.motors_250ms_after_unplug
    );
    println!(
        "  first host message after replug   {:?} (0x84 = Stop)",
        report.first_after_reconnect.map(|t| format!("0x{t:02x}"))
    );
    println!(
        "  board rejected host frames: CRC {}, malformed {}",
        report.board_crc_errors, report.board_malformed
    );
    println!("{}", serde_json::to_string_pretty(&report).expect("json"));
}
