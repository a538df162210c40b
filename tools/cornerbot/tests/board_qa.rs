//! QA of `cornerbot board` and `virtual-board` as a user with hardware meets them: a board that
//! reboots mid-run, a board whose frames all fail their CRC, ports that are not serial ports, and a
//! second virtual board on a live board's `--link`, a robot description that does not describe
//! the board. The boards here are the board state machine on a pseudo-terminal, in a thread of
//! the test.

#![cfg(unix)]

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use common::{cornerbot, text, tmp_in};
use testbed::firmware_bridge::board::{Board, BoardIdentity, BoardSample};
use testbed::firmware_bridge::message::Capabilities;
use testbed::firmware_bridge::{PseudoTerminal, Transport};

/// What the test board does to the host.
#[derive(Clone, Copy)]
enum Fault {
    /// After this long in its first session the board reboots: 300 ms of silence, then a new
    /// boot count, its clock and encoders from zero.
    RebootAfter(Duration),
    /// After this long in its first session every byte it sends is corrupted (CRC failures).
    CorruptAfter(Duration),
}

fn identity(boot_count: u16) -> BoardIdentity {
    BoardIdentity {
        caps: Capabilities::REFERENCE,
        boot_count,
        reset_cause: 1,
    }
}

/// A real-time board with `fault` on a new pty, serving until `stop`; returns the pty's path.
fn spawn_board(fault: Fault, stop: Arc<AtomicBool>) -> (String, JoinHandle<()>) {
    let mut pty = PseudoTerminal::open().unwrap();
    let path = pty.path().to_string();
    let handle = std::thread::spawn(move || {
        let mut board = Board::new(identity(1));
        let mut boot = Instant::now();
        let mut session_at: Option<Instant> = None;
        let mut rebooted = false;
        let mut frames = 0i32;
        let mut buf = [0u8; 256];
        while !stop.load(Ordering::SeqCst) {
            let Ok(n) = pty.read(&mut buf, Duration::from_millis(1)) else {
                return;
            };
            let now_us = boot.elapsed().as_micros() as u64;
            board.receive(now_us, &buf[..n]);
            board.step(now_us, || {
                frames += 1;
                BoardSample {
                    ranges: [300; 5],
                    encoders: [frames * 4, frames * 4],
                }
            });
            if board.in_session() && session_at.is_none() {
                session_at = Some(Instant::now());
            }
            let in_session_for = session_at.map_or(Duration::ZERO, |t| t.elapsed());
            let mut out = board.take_output();
            match fault {
                Fault::RebootAfter(after) if !rebooted && in_session_for >= after => {
                    rebooted = true;
                    std::thread::sleep(Duration::from_millis(300));
                    board = Board::new(identity(2));
                    boot = Instant::now();
                    frames = 0;
                    continue;
                }
                Fault::CorruptAfter(after) if in_session_for >= after => {
                    for b in out.iter_mut().filter(|b| **b != 0) {
                        *b = if *b == 1 { 2 } else { *b ^ 1 };
                    }
                }
                _ => {}
            }
            if !out.is_empty() && pty.write_all(&out).is_err() {
                return;
            }
        }
    });
    (path, handle)
}

#[test]
fn a_board_that_reboots_mid_run_does_not_end_the_run() {
    let stop = Arc::new(AtomicBool::new(false));
    let (port, board) = spawn_board(
        Fault::RebootAfter(Duration::from_millis(500)),
        Arc::clone(&stop),
    );
    let log = tmp_in("board_qa", "reboot.mcap");
    let _ = std::fs::remove_file(&log);
    let o = cornerbot(&[
        "board",
        "--port",
        &port,
        "--max-time",
        "1.5",
        "--log",
        log.to_str().unwrap(),
    ]);
    stop.store(true, Ordering::SeqCst);
    board.join().unwrap();
    let (_, err) = text(&o);
    // The 300 ms reboot used to end the run with "no sensor frame within 100 ms".
    assert!(o.status.success(), "{err}");
    assert!(err.contains("run ended (TimeLimit)"), "{err}");
    assert!(err.contains("1 board resets"), "{err}");
    let o = cornerbot(&["inspect", log.to_str().unwrap()]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert!(out.contains("status:    complete"), "{out}");
    // Board time is kept continuous across the reboot, so the log replays.
    let o = cornerbot(&["replay", log.to_str().unwrap()]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert!(
        out.contains("identical") || err.contains("identical"),
        "{out}{err}"
    );
}

#[test]
fn a_board_whose_frames_fail_their_crc_ends_with_the_link_counts_and_a_finished_log() {
    let stop = Arc::new(AtomicBool::new(false));
    let (port, board) = spawn_board(
        Fault::CorruptAfter(Duration::from_millis(300)),
        Arc::clone(&stop),
    );
    let log = tmp_in("board_qa", "corrupt.mcap");
    let _ = std::fs::remove_file(&log);
    let start = Instant::now();
    let o = cornerbot(&["board", "--port", &port, "--log", log.to_str().unwrap()]);
    let took = start.elapsed();
    stop.store(true, Ordering::SeqCst);
    board.join().unwrap();
    let (_, err) = text(&o);
    assert!(!o.status.success(), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(took < Duration::from_secs(10), "took {took:?}: {err}");
    assert!(err.contains(&port), "{err}");
    // The reason a user can act on: frames arrive but fail their CRC (not a silent board).
    let crc = err
        .split(" CRC-rejected")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|n| n.parse::<u64>().ok());
    assert!(crc.is_some_and(|n| n > 0), "{err}");
    assert!(err.contains("wrote"), "{err}");
    let o = cornerbot(&["inspect", log.to_str().unwrap()]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert!(out.contains("status:    complete"), "{out}");
}

#[test]
fn ports_that_are_not_serial_ports_are_named_with_the_reason() {
    let dir = tmp_in("board_qa", "a-directory");
    std::fs::create_dir_all(&dir).unwrap();
    let file = tmp_in("board_qa", "a-file");
    std::fs::write(&file, b"x").unwrap();
    for (port, what) in [
        (dir.to_str().unwrap(), "a directory"),
        (file.to_str().unwrap(), "a regular file"),
        ("/dev/null", "not a terminal"),
        ("", "--port: empty"),
    ] {
        let o = cornerbot(&["board", "--port", port, "--no-log"]);
        let (_, err) = text(&o);
        assert!(!o.status.success(), "{port}: {err}");
        assert!(err.contains(port), "{err}");
        assert!(err.contains(what), "{port}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn a_second_virtual_board_on_the_same_link_is_refused() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    let link = tmp_in("board_qa", "vb.link");
    let _ = std::fs::remove_file(&link);
    let mut first = Command::new(env!("CARGO_BIN_EXE_cornerbot"))
        .args(["virtual-board", "scenarios/physics/w2-l-room.ron"])
        .args(["--time-limit", "20", "--link"])
        .arg(&link)
        .current_dir(common::root())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut pty = String::new();
    BufReader::new(first.stdout.take().unwrap())
        .read_line(&mut pty)
        .unwrap();
    let pty = pty.trim().to_string();
    let o = cornerbot(&[
        "virtual-board",
        "scenarios/physics/w2-l-room.ron",
        "--time-limit",
        "1",
        "--link",
        link.to_str().unwrap(),
    ]);
    let _ = first.kill();
    let _ = first.wait();
    let (_, err) = text(&o);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains(link.to_str().unwrap()), "{err}");
    assert!(err.contains(&pty) && err.contains("still open"), "{err}");
}

#[test]
fn a_robot_description_that_does_not_describe_the_board_is_refused_before_recording() {
    let stop = Arc::new(AtomicBool::new(false));
    // A board that never fails (the fault comes far too late to matter).
    let (port, board) = spawn_board(
        Fault::CorruptAfter(Duration::from_secs(3600)),
        Arc::clone(&stop),
    );
    let paper = std::fs::read_to_string(common::root().join("assets/robots/paper.ron")).unwrap();
    assert!(paper.contains("counts_per_rev: 256"));
    let robot = tmp_in("board_qa", "cpr512.ron");
    std::fs::write(
        &robot,
        paper.replace("counts_per_rev: 256", "counts_per_rev: 512"),
    )
    .unwrap();
    let log = tmp_in("board_qa", "cpr512.mcap");
    let _ = std::fs::remove_file(&log);
    let o = cornerbot(&[
        "board",
        "--port",
        &port,
        "--robot",
        robot.to_str().unwrap(),
        "--max-time",
        "1",
        "--log",
        log.to_str().unwrap(),
    ]);
    stop.store(true, Ordering::SeqCst);
    board.join().unwrap();
    let (_, err) = text(&o);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains("cpr512.ron"), "{err}");
    assert!(
        err.contains("256 encoder counts per wheel revolution") && err.contains("says 512"),
        "{err}"
    );
    assert!(!log.exists(), "nothing is recorded for a refused run");
}
