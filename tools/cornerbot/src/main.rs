//! `cornerbot` — the command-line program: parse, run, map the error chain to an exit code.
//! All the work is in the `testbed` crate; this binary only presents it.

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
