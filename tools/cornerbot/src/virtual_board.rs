//! `cornerbot virtual-board SCENARIO`: the physics simulation behind the board protocol on a
//! pseudo-terminal. Prints the device path, serves until the host is gone, a time limit, or Ctrl-C (or SIGTERM, SIGHUP).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use testbed::hal::source::shown;
use testbed::virtual_board::{run_virtual_board, Pacing, VirtualBoardOptions};

use crate::cli::VirtualBoardArgs;

pub fn run(args: VirtualBoardArgs) -> Result<()> {
    // A file or a bundled scenario's name, as for `run`.
    let scenario_file = crate::physics_sweep::one_scenario(&args.scenario, "virtual-board")?;
    let mut scenario = crate::physics_sweep::load_scenario(&scenario_file, "loading")?;
    if let Some(seed) = args.seed {
        scenario = scenario.with_seed(seed);
    }
    // Named by their flags; a negative or NaN --host-gone would otherwise mean "never".
    if let Some(t) = args.time_limit.filter(|t| !(t.is_finite() && *t > 0.0)) {
        bail!("--time-limit {t}: must be a positive number of seconds");
    }
    if !(args.host_gone.is_finite() && args.host_gone >= 0.0) {
        bail!(
            "--host-gone {}: must be a number of seconds, at least 0 (0: serve until Ctrl-C)",
            args.host_gone
        );
    }
    if let Some(link) = &args.link {
        // The link is re-pointed by replacing it: only an earlier link may be replaced.
        if link
            .symlink_metadata()
            .is_ok_and(|m| !m.file_type().is_symlink())
        {
            bail!(
                "--link {}: the file exists and is not a symlink; refusing to replace it",
                shown(&link)
            );
        }
        // Named here with the flag: the pseudo-terminal's own error would only say "cannot open".
        if let Some(dir) = link
            .parent()
            .filter(|d| !d.as_os_str().is_empty() && !d.is_dir())
        {
            if dir.exists() {
                bail!("--link {}: {} is not a folder", shown(&link), shown(&dir));
            }
            bail!(
                "--link {}: the folder {} does not exist (create it first: mkdir -p {})",
                shown(&link),
                shown(&dir),
                shown(&dir)
            );
        }
    }
    let options = VirtualBoardOptions {
        pacing: if args.lock_step {
            Pacing::LockStep {
                reply_timeout_ms: 200,
            }
        } else {
            Pacing::RealTime
        },
        time_limit_s: args.time_limit,
        host_gone_s: (args.host_gone > 0.0).then_some(args.host_gone),
        link: args.link.clone(),
        ..VirtualBoardOptions::default()
    };
    let stop = Arc::new(AtomicBool::new(false));
    let on_signal = Arc::clone(&stop);
    ctrlc::set_handler(move || on_signal.store(true, Ordering::SeqCst))
        .context("installing the handler for Ctrl-C, SIGTERM and SIGHUP")?;
    let report = run_virtual_board(&scenario, &options, &stop, |path| {
        // The one line a host needs; flushed at once so scripts can read it.
        let _ = crate::output::print(&format!("{path}\n"));
        eprintln!(
            "virtual board for scenario {} on {path} (Ctrl-C to stop); drive it with: cornerbot board --port {path}",
            scenario.name
        );
    })?;
    if args.json {
        crate::output::print(&(serde_json::to_string_pretty(&report)? + "\n"))?;
    } else {
        eprintln!(
            "virtual board ended ({:?}): {} frames, {} sessions, {} commands, {} watchdog stops, {} CRC errors, {:.1} s simulated",
            report.end,
            report.frames,
            report.sessions,
            report.commands_received,
            report.watchdog_stops,
            report.crc_errors,
            report.sim_time_s
        );
    }
    Ok(())
}
