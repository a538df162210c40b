//! Writes a sample run log from synthetic frames, for tools/mcap-check and for a look in
//! Foxglove, and prints what the log must contain as the JSON `check.py --expect` takes.
//!
//! ```text
//! cargo run -p cornerbot-runlog --example sample_log -- OUT.mcap [--seconds N] [--seed S] [--expect-out FILE]
//! ```

#[path = "../tests/common/synthetic.rs"]
mod synthetic;

use std::process::ExitCode;

use cornerbot_runlog::Recorder;

fn usage() -> ExitCode {
    eprintln!("usage: sample_log OUT.mcap [--seconds N] [--seed S] [--expect-out FILE]");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(out) = args.first().filter(|a| !a.starts_with("--")) else {
        return usage();
    };
    let (mut seconds, mut seed, mut expect_out) = (10.0f64, 1u64, None::<String>);
    let mut rest = args[1..].iter();
    while let Some(flag) = rest.next() {
        let Some(value) = rest.next() else {
            return usage();
        };
        match flag.as_str() {
            "--seconds" => match value.parse() {
                Ok(v) if v > 0.0 => seconds = v,
                _ => return usage(),
            },
            "--seed" => match value.parse() {
                Ok(v) => seed = v,
                Err(_) => return usage(),
            },
            "--expect-out" => expect_out = Some(value.clone()),
            _ => return usage(),
        }
    }
    let frames = (seconds * synthetic::FRAMES_PER_S as f64).round() as u64;
    let result = Recorder::create(out, synthetic::config(seed)).and_then(|mut rec| {
        let written = synthetic::record(&mut rec, seed, frames, |_| {})?;
        rec.finish()?;
        Ok(written)
    });
    let written = match result {
        Ok(w) => w,
        Err(e) => {
            eprintln!("sample_log: {e}");
            return ExitCode::FAILURE;
        }
    };
    let expect = synthetic::expectation(&written, seed);
    let text = serde_json::to_string_pretty(&expect).expect("JSON of plain values");
    match expect_out {
        Some(p) => {
            if let Err(e) = std::fs::write(&p, text + "\n") {
                eprintln!("sample_log: {p}: {e}");
                return ExitCode::FAILURE;
            }
        }
        None => println!("{text}"),
    }
    ExitCode::SUCCESS
}
