//! Output piped into a reader that stops early (`cornerbot … | head`): the command runs to its
//! end and exits 0, writing its files, instead of failing on the closed pipe.

mod common;

use std::io::Read;
use std::process::{Command, Stdio};

use common::{root, tmp_in};

/// Run `cornerbot ARGS`, read `keep` bytes of its standard output, close the pipe, and wait.
fn cut_short(args: &[&str], keep: usize) -> (std::process::ExitStatus, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_cornerbot"))
        .args(args)
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut head = vec![0u8; keep];
    child.stdout.take().unwrap().read_exact(&mut head).unwrap();
    // The read end is dropped here: later writes meet a closed pipe.
    let out = child.wait_with_output().unwrap();
    (
        out.status,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_trace_to_a_closed_pipe_still_ends_well_and_draws_its_chart() {
    let out = tmp_in("pipes", "trace");
    let _ = std::fs::remove_dir_all(&out);
    // σ% 16 leaves w1 undecided for ten laps: far more JSON than a pipe buffer holds.
    let (status, err) = cut_short(
        &[
            "trace",
            "w1",
            "--sigma",
            "16",
            "--seed",
            "1",
            "--json",
            "-",
            "--out",
            out.to_str().unwrap(),
        ],
        100,
    );
    assert!(status.success(), "{status}: {err}");
    assert!(out.join("belief.svg").exists(), "{err}");
    assert!(err.contains("outcome:"), "{err}");
}
