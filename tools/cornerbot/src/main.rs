//! `cornerbot` — the command-line program: parse, run, map the error chain to an exit code.
//! All the work is in the `testbed` crate; this binary only presents it.

mod cli;
mod log;
mod output;
mod progress;
mod sweep;
mod trace;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = cli::Cli::parse();
    let result = match cli.command {
        cli::Command::Sweep(args) => sweep::run(args),
        cli::Command::Trace(args) => trace::run(args),
        cli::Command::Inspect(args) => log::inspect(args),
        cli::Command::Recover(args) => log::recover(args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("cornerbot: error: {err}");
            for cause in err.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            std::process::ExitCode::FAILURE
        }
    }
}
