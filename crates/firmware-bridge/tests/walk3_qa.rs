//! First-day mistakes on the board link (walk 3): a port where bytes arrive but no frame
//! decodes (a wrong baud rate, another device) is told apart from a silent one, and a port
//! another host holds says so.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use cornerbot_firmware_bridge::transport::{MemoryHub, MemoryTransport};
use cornerbot_firmware_bridge::{BoardConfig, BoardRobot, BridgeError, Transport};

/// The host's handshake error against `board`, which writes `noise` every few milliseconds
/// until the host gives up (and reads what the host sends, like a real device would).
fn handshake_error(noise: &'static [u8]) -> String {
    let hub = MemoryHub::new();
    let mut board: MemoryTransport = hub.plug();
    let done = Arc::new(AtomicBool::new(false));
    let stop = Arc::clone(&done);
    let device = std::thread::spawn(move || {
        let mut buf = [0u8; 256];
        while !stop.load(Ordering::Relaxed) {
            if board.read(&mut buf, Duration::from_millis(5)).is_err() {
                break;
            }
            if !noise.is_empty() && board.write_all(noise).is_err() {
                break;
            }
        }
    });
    let config = BoardConfig {
        handshake_timeout_ms: 300,
        ..BoardConfig::default()
    };
    let err = match BoardRobot::open(hub, config) {
        Ok(_) => panic!("no board answered, yet a session opened"),
        Err(e) => e,
    };
    done.store(true, Ordering::Relaxed);
    device.join().unwrap();
    assert!(matches!(err, BridgeError::Handshake { .. }), "{err}");
    err.to_string()
}

#[test]
fn garbage_on_the_line_is_not_reported_as_a_silent_board() {
    // What a UART at the wrong baud rate makes of the board's frames: bytes, delimiters
    // included, none of them a valid frame.
    const GARBAGE: &[u8] = &[
        0x5a, 0xf3, 0x00, 0x11, 0x93, 0xfe, 0x07, 0x00, 0xc4, 0x3b, 0x00,
    ];
    let e = handshake_error(GARBAGE);
    assert!(e.contains("bytes arrived but not one valid frame"), "{e}");
    assert!(e.contains("rejected"), "{e}");
    assert!(e.contains("baud rate"), "{e}");
    assert!(!e.contains("is the firmware running"), "{e}");
}

#[test]
fn garbage_without_a_delimiter_is_reported_as_garbage_too() {
    // No 0x00 at all: the receiver never gets to reject a frame, but bytes did arrive.
    const NO_DELIMITER: &[u8] = &[0xff, 0x7e, 0x81, 0x42, 0x13, 0xa5];
    let e = handshake_error(NO_DELIMITER);
    assert!(e.contains("bytes arrived but not one valid frame"), "{e}");
}

#[test]
fn a_silent_port_still_asks_whether_the_firmware_runs() {
    let e = handshake_error(&[]);
    assert!(e.contains("is the firmware running"), "{e}");
    assert!(!e.contains("bytes arrived"), "{e}");
}

#[cfg(unix)]
#[test]
fn a_port_another_host_holds_says_so() {
    use cornerbot_firmware_bridge::{Connector, PseudoTerminal, SerialConnector};
    let pty = PseudoTerminal::open().unwrap();
    let mut first = SerialConnector::new(pty.path(), 115_200);
    let _held = first.connect().unwrap();
    let e = match SerialConnector::new(pty.path(), 115_200).connect() {
        Ok(_) => panic!("a second host opened a port the first holds"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains(pty.path()), "{e}");
    assert!(e.contains("another program has the port open"), "{e}");
}
