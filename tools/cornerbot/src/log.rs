//! `cornerbot inspect` and `cornerbot recover`: looking at and repairing run logs.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use testbed::hal::source::shown;
use testbed::runlog;

use crate::cli::{InspectArgs, RecoverArgs};

/// Refuse a folder given as LOG, naming the logs in it (`inspect out/board` for
/// `out/board/board.mcap` is the likely mistake), rather than the OS's "Is a directory".
pub fn not_a_folder(log: &Path) -> Result<()> {
    if !log.is_dir() {
        return Ok(());
    }
    // Sorted, so the message is the same whatever order the folder lists its entries in.
    let mut logs: Vec<PathBuf> = std::fs::read_dir(log)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file() && p.extension().is_some_and(|e| e == "mcap"))
                .collect()
        })
        .unwrap_or_default();
    logs.sort();
    const SHOWN: usize = 5;
    let mut names: Vec<String> = logs
        .iter()
        .take(SHOWN)
        .map(|p| shown(p).to_string())
        .collect();
    if logs.len() > SHOWN {
        names.push(format!("… ({} in all)", logs.len()));
    }
    if names.is_empty() {
        bail!(
            "{}: a folder, not a log file (it holds no .mcap file)",
            shown(&log)
        );
    }
    bail!(
        "{}: a folder, not a log file; give one of its logs: {}",
        shown(&log),
        names.join(", ")
    )
}

pub fn inspect(args: InspectArgs) -> Result<()> {
    not_a_folder(&args.log)?;
    if args.json {
        crate::output::json_names(&args.log)?;
    }
    let summary =
        runlog::summarize(&args.log).with_context(|| format!("reading {}", shown(&args.log)))?;
    let outcome = LogOutcome::of(&args.log);
    // Of a damaged log, what `recover` would keep, by its own walk: the advice must match what
    // it then does (a log cut inside its first chunk keeps nothing, and `recover` writes nothing).
    // Not to be had (the file gone meanwhile), the readable part is still shown.
    let recoverable = summary
        .damage
        .as_ref()
        .and_then(|_| runlog::recoverable(&args.log).ok());
    if args.json {
        let mut v = serde_json::to_value(&summary)?;
        v["outcome"] = outcome.json();
        v["recoverable"] = serde_json::to_value(recoverable)?;
        crate::output::print(&(serde_json::to_string_pretty(&v)? + "\n"))?;
    } else {
        let recover = recoverable.map_or(String::new(), |r| {
            format!("recover:   {}\n", would_keep(&r))
        });
        crate::output::print(&(summary.to_string() + &outcome.text() + &recover))?;
    }
    // What was readable has been shown; a damaged file is still an error.
    if let Some(d) = &summary.damage {
        // A chunk no cornerbot reader reads is no case for `recover` (it reads what this
        // reads): the error does not send one there; the `recover:` line says what it would do.
        let unreadable = matches!(d.problem, runlog::Problem::Unsupported(_));
        let what = if unreadable {
            "unreadable from"
        } else {
            "damaged at"
        };
        let advice = match recoverable {
            Some(r) if !unreadable => format!(" (`cornerbot recover` {})", would_keep(&r)),
            _ => String::new(),
        };
        bail!(
            "{}: {what} byte offset {}: {}{advice}",
            shown(&args.log),
            d.offset,
            d.problem
        );
    }
    Ok(())
}

/// What `cornerbot recover` would do with a log, in words (after "`cornerbot recover` …").
fn would_keep(r: &runlog::Recoverable) -> String {
    match (r.messages, r.chunks) {
        (0, 0) => "would keep nothing: no complete chunk is readable".to_owned(),
        (0, _) => "would keep nothing: no message is readable".to_owned(),
        // Only the summary is damaged: `recover` rebuilds it.
        (m, c) if r.bytes_lost == 0 => {
            format!(
                "would keep all {} in {}",
                plural(m, "message"),
                plural(c.into(), "chunk")
            )
        }
        (m, c) => format!(
            "would keep {} in {}, losing {}",
            plural(m, "message"),
            plural(c.into(), "complete chunk"),
            plural(r.bytes_lost, "byte")
        ),
    }
}

/// `n thing`, or `n things`.
fn plural(n: u64, thing: &str) -> String {
    format!("{n} {thing}{}", if n == 1 { "" } else { "s" })
}

/// What a log says of its loop closing, for `inspect`: the recorded decision (read from the
/// mapper events), the mapper settings it was made with, and, when the log holds the run's
/// corner matching, the decision scored against the true corners. Of a damaged log, its
/// readable part; `None` fields, with `why`, when the log has no mapper (no corner reached).
struct LogOutcome {
    /// The recorded decision: accepted vertex, belief, hypotheses made.
    decision: Option<testbed::replay::ClosingOutcome>,
    /// It scored against the true corners, when the log holds them.
    scored: Option<testbed::Outcome>,
    /// The mapper settings of the run.
    params: Option<testbed::MapperParams>,
    /// Set when part of the log could not be read: the outcome is that of the readable part.
    partial: bool,
    /// Why there is no decision, when there is none.
    why: Option<String>,
}

impl LogOutcome {
    /// Read from the log's corner and mapper events, as `replay --mapper` reads them (a re-
    /// evaluation with nothing changed reports the recorded decision and its score).
    fn of(log: &Path) -> Self {
        use testbed::replay::{reevaluate, Partial, ReplayLogError};
        let (report, partial) = match reevaluate(log, &[]) {
            Ok(r) => (r, false),
            Err(ReplayLogError::Damaged {
                partial: Partial::Reevaluation(r),
                ..
            }) => (*r, true),
            Err(e) => {
                return Self {
                    decision: None,
                    scored: None,
                    params: None,
                    partial: false,
                    why: Some(e.to_string()),
                }
            }
        };
        Self {
            decision: Some(report.recorded),
            scored: report.recorded_outcome,
            params: Some(report.recorded_params),
            partial,
            why: None,
        }
    }

    /// As `inspect --json` gives it (docs/json-outputs.md).
    fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "decision": self.decision,
            "scored": self.scored,
            "params": self.params,
            "partial": self.partial,
            "why": self.why,
        })
    }

    /// The lines `inspect` prints.
    fn text(&self) -> String {
        let (Some(decision), Some(params)) = (&self.decision, &self.params) else {
            return format!(
                "outcome:   none ({})\n",
                self.why.as_deref().unwrap_or("no mapper")
            );
        };
        let scored = match self.scored {
            Some(o) => format!("; scored against the true corners: {}", o.words()),
            None => "; not scored (the log holds no true corners)".to_owned(),
        };
        let part = if self.partial {
            " (of the readable part)"
        } else {
            ""
        };
        let settings = testbed::mapper_overrides::settings(params, |_| true);
        format!(
            "outcome:   {decision}{scored}{part}\nmapper:    {}\n",
            settings.join(", ")
        )
    }
}

pub fn recover(args: RecoverArgs) -> Result<()> {
    not_a_folder(&args.log)?;
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| recovered_name(&args.log));
    if crate::files::same_file(&output, &args.log) {
        bail!(
            "-o {}: that is the damaged input {}; refusing to overwrite it",
            shown(&output),
            shown(&args.log)
        );
    }
    crate::files::check_log_target(&output, "-o", &[])?;
    let options = runlog::RecoverOptions {
        compression: args.compression.map(Into::into),
    };
    // A recovery that keeps nothing writes nothing, and leaves no folder made for it.
    let mut folders = crate::files::MadeFolders::parents_of("-o", &output)?;
    let report = runlog::recover_with(&args.log, &output, &options)?;
    folders.keep();
    if args.json {
        crate::output::print(&(serde_json::to_string_pretty(&report)? + "\n"))?;
    } else {
        let mut text = format!(
            "recovered {} messages in {} chunks into {} ({} bytes)\n",
            report.messages_recovered,
            report.chunks_recovered,
            shown(&output),
            report.output_bytes
        );
        match report.last_log_time {
            Some(t) => text += &format!("last message kept at log time {:.3} s\n", t as f64 * 1e-9),
            None => text += "no message could be kept\n",
        }
        if report.damage.is_none() && report.bytes_lost == 0 {
            // Said plainly: "lost: 0 bytes (damaged, …)" reads as if something were wrong.
            text += &format!(
                "the input was complete: no damage, none of its {} bytes lost (nothing needed \
                 recovering)\n",
                report.input_bytes
            );
        } else {
            text += &format!(
                "lost: {} bytes of the input's {} (damaged, or after the last readable record)\n",
                report.bytes_lost, report.input_bytes
            );
        }
        if let Some(d) = &report.damage {
            text += &format!("input damaged at byte offset {}: {}\n", d.offset, d.problem);
        }
        if report.definitions_from_summary > 0 {
            text += &format!(
                "{} taken from the input's summary (the chunk that defined them was damaged)\n",
                plural(
                    u64::from(report.definitions_from_summary),
                    "channel definition"
                )
            );
        }
        let input: Vec<&str> = report
            .input_compressions
            .keys()
            .map(String::as_str)
            .collect();
        let asked = if args.compression.is_some() {
            "as asked"
        } else if input.len() == 1 {
            "as the input's"
        } else {
            "the input's chunks mix compressions"
        };
        text += &format!(
            "chunk compression: input {}, output {} ({asked})\n",
            if input.is_empty() {
                "-".to_owned()
            } else {
                input.join(", ")
            },
            report.output_compression
        );
        crate::output::print(&text)?;
    }
    Ok(())
}

/// The default output of `recover LOG`: `.recovered.mcap` in place of LOG's `.mcap`, or after
/// its name if it has none. Only `.mcap` is replaced: `run.1.mcap` and `run.2.mcap` must not
/// both become `run.recovered.mcap`, each replacing the other's recovery.
fn recovered_name(log: &Path) -> PathBuf {
    let base = if log
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
    {
        log.with_extension("")
    } else {
        log.to_path_buf()
    };
    let mut name = base.into_os_string();
    name.push(".recovered.mcap");
    PathBuf::from(name)
}
