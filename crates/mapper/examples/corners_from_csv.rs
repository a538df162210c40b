//! Corner events of one's own — a robot's, a dataset's — fed to the mapper from a CSV file.
//!
//! `cargo run -p cornerbot-mapper --example corners_from_csv [-- FILE.csv [START [SIGMA%]]]`
//! reads FILE (default `examples/data/l_room.csv`: laps of the bundled L-shaped room,
//! `scenarios/paper/w2-l-room.ron`, measured with 6 % odometry error by the idealised simulator),
//! prints every hypothesis, rejection, merge and acceptance the mapper reports and the loop it
//! closes, and exits 1 with `FILE:LINE: reason` on a line it cannot use.
//!
//! The CSV has a header and one corner a row, in the order reached. v_0, the start corner, has
//! no row: the robot starts there and knows its kind, START (`interior`, the default, or
//! `exterior`).
//!
//! ```text
//! kind,path_length_m,heading_change_deg,time_s
//! interior,4.913,90.7,4.891
//! exterior,1.472,-88.1,6.361
//! ```
//!
//! `kind` is `interior` or `exterior` (a concave or convex corner), `path_length_m` the measured
//! length of the edge just travelled, `heading_change_deg` the measured turn at the corner
//! (counter-clockwise positive), `time_s` when the corner was reached. The mapper must know the
//! error model of the measurements: here `OdometryModel::paper(SIGMA%)`, σ = SIGMA % of each
//! length and turn (default 6).

use std::path::{Path, PathBuf};

// Outside this workspace the crate is `cornerbot_mapper`, and the only dependency needed.
use cornerbot_mapper::{
    Acceptance, CornerEvent, CornerKind, Mapper, MapperEvent, MapperParams, OdometryModel,
};

/// A line of the file that is not a corner event.
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    /// The file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A line is malformed (1-based line number).
    #[error("{}:{line}: {reason}", path.display())]
    Line {
        /// The file.
        path: PathBuf,
        /// Its line number, from 1.
        line: usize,
        /// What is wrong.
        reason: String,
    },
}

/// The header the file must start with.
pub const HEADER: &str = "kind,path_length_m,heading_change_deg,time_s";

/// Parse the CSV text of `path` into corner events (angles in radians), each with its line
/// number (from 1, the header's).
pub fn parse(path: &Path, text: &str) -> Result<Vec<(usize, CornerEvent)>, CsvError> {
    let error = |line: usize, reason: String| CsvError::Line {
        path: path.to_owned(),
        line,
        reason,
    };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim()));
    match lines.next() {
        Some((_, h)) if h.trim_start_matches('\u{feff}') == HEADER => {}
        _ => {
            return Err(error(
                1,
                format!("the first line must be the header `{HEADER}`"),
            ))
        }
    }
    let mut events = Vec::new();
    for (line, row) in lines.filter(|(_, l)| !l.is_empty()) {
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        let [kind, length, turn, time] = fields[..] else {
            return Err(error(line, format!("{} fields, expected 4", fields.len())));
        };
        let number = |name: &str, text: &str| {
            text.parse::<f64>()
                .map_err(|e| error(line, format!("{name} `{text}`: {e}")))
        };
        let event = CornerEvent {
            kind: kind
                .parse::<CornerKind>()
                .map_err(|e| error(line, e.to_string()))?,
            path_length: number("path_length_m", length)?,
            heading_change: number("heading_change_deg", turn)?.to_radians(),
            time: number("time_s", time)?,
        };
        // The corners come in the order they were reached.
        if let Some((_, last)) = events.last() {
            let last: &CornerEvent = last;
            if event.time < last.time {
                return Err(error(
                    line,
                    format!(
                        "time_s {} is before the previous corner's {}: corners are listed in \
                         the order they were reached",
                        event.time, last.time
                    ),
                ));
            }
        }
        events.push((line, event));
    }
    Ok(events)
}

/// Feed `events` to a mapper whose v_0 is of kind `start` and whose error model is σ% =
/// `sigma_percent`, until it accepts a closure. Returns the acceptance, if any, and every event
/// the mapper reported; an event the mapper refuses (a length ≤ 0, a non-finite value) is an
/// error naming its line.
pub fn close_loop(
    path: &Path,
    events: &[(usize, CornerEvent)],
    start: CornerKind,
    sigma_percent: f64,
) -> Result<(Option<Acceptance>, Vec<MapperEvent>), Box<dyn std::error::Error>> {
    let params = MapperParams {
        odometry: OdometryModel::paper(sigma_percent),
        ..MapperParams::default()
    };
    let mut mapper = Mapper::with_start_kind(params, start)?;
    let mut reported = Vec::new();
    for (line, event) in events {
        mapper
            .try_observe(event, &mut reported)
            .map_err(|e| format!("{}:{line}: {e}", path.display()))?;
        if mapper.accepted().is_some() {
            break;
        }
    }
    Ok((mapper.accepted().copied(), reported))
}

fn main() {
    let mut args = std::env::args_os().skip(1);
    let path = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/data/l_room.csv"));
    let start = match args
        .next()
        .map(|s| s.to_string_lossy().parse::<CornerKind>())
    {
        None => CornerKind::Interior,
        Some(Ok(k)) => k,
        Some(Err(e)) => {
            eprintln!("corners_from_csv: START: {e}");
            std::process::exit(2);
        }
    };
    let sigma = match args.next().map(|s| s.to_string_lossy().into_owned()) {
        None => 6.0,
        Some(text) => match text.parse::<f64>() {
            Ok(s) if s.is_finite() && s > 0.0 => s,
            Ok(_) => {
                eprintln!("corners_from_csv: SIGMA% `{text}`: must be a percentage above 0");
                std::process::exit(2);
            }
            Err(e) => {
                eprintln!("corners_from_csv: SIGMA% `{text}`: {e}");
                std::process::exit(2);
            }
        },
    };
    let run = || -> Result<(), Box<dyn std::error::Error>> {
        let text = std::fs::read_to_string(&path).map_err(|source| CsvError::Io {
            path: path.clone(),
            source,
        })?;
        let events = parse(&path, &text)?;
        let (accepted, reported) = close_loop(&path, &events, start, sigma)?;
        for e in &reported {
            match e {
                MapperEvent::HypothesisMade { .. }
                | MapperEvent::Rejected { .. }
                | MapperEvent::Merged { .. }
                | MapperEvent::Accepted { .. } => println!("{}", serde_json::to_string(e)?),
                _ => {}
            }
        }
        match accepted {
            Some(a) => println!(
                "loop closed: v{} = v0 (belief {:.4}), decided at v{} of {} corners",
                a.vertex.0,
                a.belief,
                a.at_vertex.0,
                events.len()
            ),
            None => println!(
                "no loop closed in {} corner{}",
                events.len(),
                if events.len() == 1 { "" } else { "s" }
            ),
        }
        Ok(())
    };
    if let Err(e) = run() {
        eprintln!("corners_from_csv: {e}");
        std::process::exit(1);
    }
}
