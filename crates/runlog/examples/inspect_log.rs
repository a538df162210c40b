//! Prints the summary of a run log (what `cornerbot inspect` will show), or recovers one.
//!
//! ```text
//! cargo run -p cornerbot-runlog --example inspect_log -- FILE.mcap [--json]
//! cargo run -p cornerbot-runlog --example inspect_log -- --recover IN.mcap OUT.mcap
//! ```

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.iter().map(String::as_str).collect::<Vec<_>>()[..] {
        ["--recover", input, output] => match cornerbot_runlog::recover(input, output) {
            Ok(r) => {
                println!("{}", serde_json::to_string_pretty(&r).expect("plain data"));
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("inspect_log: {e}");
                ExitCode::FAILURE
            }
        },
        [path] | [path, "--json"] => match cornerbot_runlog::summarize(path) {
            Ok(s) if args.len() == 2 => {
                println!("{}", serde_json::to_string_pretty(&s).expect("plain data"));
                ExitCode::SUCCESS
            }
            Ok(s) => {
                print!("{s}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("inspect_log: {e}");
                ExitCode::FAILURE
            }
        },
        _ => {
            eprintln!("usage: inspect_log FILE.mcap [--json] | inspect_log --recover IN OUT");
            ExitCode::from(2)
        }
    }
}
