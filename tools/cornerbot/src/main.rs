//! `cornerbot` — the command-line program: parse, run, map the error chain to an exit code.
//! All the work is in the `testbed` crate; this binary only presents it.

/// `eprintln!` and `eprint!` for the whole program (defined before the modules, so they shadow
/// the standard ones everywhere), which never panic: a full or closed standard error (a batch
/// job's log on a disk over quota, `2>&-`) must not end a command with a panic before it has
/// written its results. What cannot be said is lost; the exit code still says how it went.
macro_rules! eprintln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}
macro_rules! eprint {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stderr(), $($arg)*);
    }};
}

mod board;
mod cli;
mod compare;
mod files;
mod log;
mod merge;
mod observer;
mod output;
mod physics_sweep;
mod progress;
mod replay;
mod run;
mod sweep;
mod trace;
mod virtual_board;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = cli::Cli::parse();
    let result = match cli.command {
        cli::Command::Sweep(args) => sweep::run(args),
        cli::Command::Trace(args) => trace::run(args),
        cli::Command::Compare(args) => compare::run(args),
        cli::Command::Merge(args) => merge::run(args),
        cli::Command::Inspect(args) => log::inspect(args),
        cli::Command::Recover(args) => log::recover(args),
        cli::Command::VirtualBoard(args) => virtual_board::run(args),
        cli::Command::Run(args) => run::run(args),
        cli::Command::Board(args) => board::run(args),
        cli::Command::Replay(args) => replay::run(args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            let mut said = err.to_string();
            eprintln!("cornerbot: error: {said}");
            for cause in err.chain().skip(1) {
                // Many errors print their source in their own message: say it once.
                let cause = cause.to_string();
                if !said.contains(&cause) {
                    eprintln!("  caused by: {cause}");
                }
                said = cause;
            }
            std::process::ExitCode::FAILURE
        }
    }
}
