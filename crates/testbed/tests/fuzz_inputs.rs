//! Fuzzing of the files users write by hand: scenario files, world files, robot descriptions
//! (with their calibration tables), the mapper and behaviour sections of scenarios, shard part
//! files, and the strings the command line parses (`--mapper KEY=VALUE`, `--noise`, `--shard`).
//!
//! Every case starts from a bundled file and mutates it (byte flips, deleted and duplicated
//! spans, truncation, swapped tokens, numbers replaced by extreme ones, deep nesting, very long
//! strings, unknown and duplicated fields, wrong enum variants), then loads the mutant through
//! the public loader. The project's rule is checked: no panic, and an error names the file and a
//! line and column that exist in the text. The seed is fixed (`.cargo/config.toml`), so every
//! run tries the same cases.
//!
//! The second half checks values that parse but are absurd: they must be refused by validation,
//! with the field's place, before any heavy work.

use std::path::{Path, PathBuf};

use cornerbot_testbed as testbed;
use hal::RobotSpec;
use proptest::prelude::*;
use testbed::scenario::Scenario;
use testbed::shard::{merge, Part};
use world::World;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn ron_files(dir: &str) -> Vec<(String, String)> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let rel = format!("{dir}/{}", p.file_name().unwrap().to_string_lossy());
            (rel.clone(), read(&rel))
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Mutations.

/// Numbers that stress parsers and validation.
const NUMBERS: &[&str] = &[
    "1e308",
    "-1e308",
    "1e309",
    "-1e309",
    "1e300",
    "1e-320",
    "NaN",
    "inf",
    "-inf",
    "-0",
    "-0.0",
    "0",
    "0.0",
    "-1",
    "-1e-9",
    "1e9",
    "1e6",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "18446744073709551616",
    "-9223372036854775809",
    "0x7f",
    "1_000",
    "+5",
    ".5",
    "5.",
    "1e999999999",
    "2e",
];

/// Identifiers: enum variants of the formats, and some that are none.
const IDENTS: &[&str] = &[
    "Ideal",
    "HardFloor",
    "Carpet",
    "Paper",
    "Custom",
    "File",
    "Inline",
    "Boundary",
    "Island",
    "Left",
    "Right",
    "Auto",
    "Pose",
    "Datasheet",
    "Table",
    "Fit",
    "Nearest",
    "Mean",
    "Some",
    "None",
    "true",
    "false",
    "World",
    "Scenario",
    "Bogus",
    "r#name",
    "paper",
    "printed",
    "n_minus_one",
    "mass_conserving",
];

#[derive(Clone, Debug)]
enum Mutation {
    /// Replace the character at a place by another.
    Flip { at: f64, to: char },
    /// Delete a span.
    Delete { at: f64, len: usize },
    /// Copy a span to another place.
    Duplicate { at: f64, len: usize, to: f64 },
    /// Cut the text.
    Truncate { at: f64 },
    /// Swap two tokens.
    Swap { a: f64, b: f64 },
    /// Replace a number by one of [`NUMBERS`], or by a very long digit string.
    Number { which: f64, by: usize },
    /// Replace an identifier by one of [`IDENTS`].
    Ident { which: f64, by: usize },
    /// Replace a number by a value nested `depth` deep in `(` or `[`.
    Nest {
        which: f64,
        depth: usize,
        square: bool,
    },
    /// Replace a string by a very long one.
    LongString { which: f64, len: usize },
    /// Add an unknown field after an opening parenthesis.
    UnknownField { which: f64 },
    /// Write a `name: value` field twice.
    DuplicateField { which: f64 },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let frac = || 0.0..1.0f64;
    prop_oneof![
        (frac(), any::<char>()).prop_map(|(at, to)| Mutation::Flip { at, to }),
        (
            frac(),
            prop::sample::select(vec!['(', ')', '[', ']', ',', ':', '"', '/', '-', '9'])
        )
            .prop_map(|(at, to)| Mutation::Flip { at, to }),
        (frac(), 1..40usize).prop_map(|(at, len)| Mutation::Delete { at, len }),
        (frac(), 1..200usize, frac()).prop_map(|(at, len, to)| Mutation::Duplicate { at, len, to }),
        frac().prop_map(|at| Mutation::Truncate { at }),
        (frac(), frac()).prop_map(|(a, b)| Mutation::Swap { a, b }),
        (frac(), 0..NUMBERS.len() + 2).prop_map(|(which, by)| Mutation::Number { which, by }),
        (frac(), 0..NUMBERS.len() + 2).prop_map(|(which, by)| Mutation::Number { which, by }),
        (frac(), 0..IDENTS.len()).prop_map(|(which, by)| Mutation::Ident { which, by }),
        (
            frac(),
            prop::sample::select(vec![2usize, 100, 200, 5000]),
            any::<bool>()
        )
            .prop_map(|(which, depth, square)| Mutation::Nest {
                which,
                depth,
                square
            }),
        (frac(), prop::sample::select(vec![0usize, 1, 300, 200_000]))
            .prop_map(|(which, len)| Mutation::LongString { which, len }),
        frac().prop_map(|which| Mutation::UnknownField { which }),
        frac().prop_map(|which| Mutation::DuplicateField { which }),
    ]
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Ident,
    Number,
    Str,
    Punct,
    Blank,
}

/// A rough lexer, good enough to find tokens to mutate in RON and JSON.
fn lex(text: &str) -> Vec<(usize, usize, Kind)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let start = i;
        let kind = match b[i] {
            b' ' | b'\t' | b'\r' | b'\n' => {
                while i < b.len() && b[i].is_ascii_whitespace() {
                    i += 1;
                }
                Kind::Blank
            }
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                Kind::Blank
            }
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                i = (i + 1).min(b.len());
                Kind::Str
            }
            c if c.is_ascii_alphabetic() || c == b'_' => {
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
                Kind::Ident
            }
            c if c.is_ascii_digit() || c == b'-' || c == b'+' || c == b'.' => {
                i += 1;
                while i < b.len()
                    && (b[i].is_ascii_alphanumeric()
                        || b[i] == b'.'
                        || ((b[i] == b'-' || b[i] == b'+') && matches!(b[i - 1], b'e' | b'E')))
                {
                    i += 1;
                }
                Kind::Number
            }
            _ => {
                i += 1;
                while i < b.len() && !text.is_char_boundary(i) {
                    i += 1;
                }
                Kind::Punct
            }
        };
        out.push((start, i, kind));
    }
    out
}

fn char_floor(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn at(text: &str, f: f64) -> usize {
    char_floor(text, (f * text.len() as f64) as usize)
}

fn pick(tokens: &[(usize, usize, Kind)], want: Kind, f: f64) -> Option<(usize, usize)> {
    let of: Vec<_> = tokens.iter().filter(|t| t.2 == want).collect();
    if of.is_empty() {
        return None;
    }
    let t = of[((f * of.len() as f64) as usize).min(of.len() - 1)];
    Some((t.0, t.1))
}

fn splice(text: &str, (a, b): (usize, usize), by: &str) -> String {
    format!("{}{by}{}", &text[..a], &text[b..])
}

fn apply(text: &str, m: &Mutation) -> String {
    let tokens = lex(text);
    match *m {
        Mutation::Flip { at: f, to } => {
            let i = at(text, f);
            let end = text[i..].chars().next().map_or(i, |c| i + c.len_utf8());
            splice(text, (i, end), &to.to_string())
        }
        Mutation::Delete { at: f, len } => {
            let i = at(text, f);
            splice(text, (i, char_floor(text, i + len)), "")
        }
        Mutation::Duplicate { at: f, len, to } => {
            let i = at(text, f);
            let span = &text[i..char_floor(text, i + len)];
            let j = at(text, to);
            splice(text, (j, j), span)
        }
        Mutation::Truncate { at: f } => text[..at(text, f)].to_string(),
        Mutation::Swap { a, b } => {
            let solid: Vec<_> = tokens.iter().filter(|t| t.2 != Kind::Blank).collect();
            if solid.len() < 2 {
                return text.to_string();
            }
            let n = solid.len();
            let (mut x, mut y) = (
                solid[((a * n as f64) as usize).min(n - 1)],
                solid[((b * n as f64) as usize).min(n - 1)],
            );
            if x.0 > y.0 {
                std::mem::swap(&mut x, &mut y);
            }
            if x.0 == y.0 {
                return text.to_string();
            }
            format!(
                "{}{}{}{}{}",
                &text[..x.0],
                &text[y.0..y.1],
                &text[x.1..y.0],
                &text[x.0..x.1],
                &text[y.1..]
            )
        }
        Mutation::Number { which, by } => {
            let Some(span) = pick(&tokens, Kind::Number, which) else {
                return text.to_string();
            };
            let long_int = "9".repeat(400);
            let long_frac = format!("0.{}1", "0".repeat(400));
            let by = match by {
                b if b < NUMBERS.len() => NUMBERS[b],
                b if b == NUMBERS.len() => &long_int,
                _ => &long_frac,
            };
            splice(text, span, by)
        }
        Mutation::Ident { which, by } => match pick(&tokens, Kind::Ident, which) {
            Some(span) => splice(text, span, IDENTS[by]),
            None => text.to_string(),
        },
        Mutation::Nest {
            which,
            depth,
            square,
        } => {
            let Some(span) = pick(&tokens, Kind::Number, which) else {
                return text.to_string();
            };
            let (open, close) = if square { ("[", "]") } else { ("(", ")") };
            let nested = format!(
                "{}{}{}",
                open.repeat(depth),
                &text[span.0..span.1],
                close.repeat(depth)
            );
            splice(text, span, &nested)
        }
        Mutation::LongString { which, len } => match pick(&tokens, Kind::Str, which) {
            Some(span) => splice(text, span, &format!("\"{}\"", "é".repeat(len))),
            None => text.to_string(),
        },
        Mutation::UnknownField { which } => {
            let opens: Vec<usize> = tokens
                .iter()
                .filter(|t| t.2 == Kind::Punct && &text[t.0..t.1] == "(")
                .map(|t| t.1)
                .collect();
            if opens.is_empty() {
                return text.to_string();
            }
            let i = opens[((which * opens.len() as f64) as usize).min(opens.len() - 1)];
            splice(text, (i, i), "bogus_field: 1, ")
        }
        Mutation::DuplicateField { which } => {
            // `name:` followed by its value up to the comma at the same depth.
            let solid: Vec<_> = tokens.iter().filter(|t| t.2 != Kind::Blank).collect();
            let fields: Vec<usize> = (0..solid.len().saturating_sub(1))
                .filter(|&k| {
                    solid[k].2 == Kind::Ident && &text[solid[k + 1].0..solid[k + 1].1] == ":"
                })
                .collect();
            if fields.is_empty() {
                return text.to_string();
            }
            let k = fields[((which * fields.len() as f64) as usize).min(fields.len() - 1)];
            let mut depth = 0i32;
            let mut end = text.len();
            for t in &solid[k + 2..] {
                match &text[t.0..t.1] {
                    "(" | "[" | "{" => depth += 1,
                    ")" | "]" | "}" if depth == 0 => {
                        end = t.0;
                        break;
                    }
                    ")" | "]" | "}" => depth -= 1,
                    "," if depth == 0 => {
                        end = t.1;
                        break;
                    }
                    _ => {}
                }
            }
            let field = &text[solid[k].0..end];
            let sep = if field.trim_end().ends_with(',') {
                ""
            } else {
                ", "
            };
            splice(text, (solid[k].0, solid[k].0), &format!("{field}{sep}"))
        }
    }
}

fn mutate(text: &str, ms: &[Mutation]) -> String {
    ms.iter().fold(text.to_string(), |t, m| apply(&t, m))
}

// ---------------------------------------------------------------------------------------------
// What an error must say.

/// The error starts with `origin:LINE:COL: ` and that place exists in `text` (a line of the
/// text, a column at most one past its end). Returns the place.
fn check_place(msg: &str, origin: &str, text: &str) -> Result<(usize, usize), String> {
    let rest = msg
        .strip_prefix(origin)
        .and_then(|r| r.strip_prefix(':'))
        .ok_or_else(|| format!("does not start with `{origin}:`: {msg}"))?;
    let mut parts = rest.splitn(3, ':');
    let line: usize = parts
        .next()
        .and_then(|l| l.parse().ok())
        .ok_or_else(|| format!("no line after the file name: {msg}"))?;
    let col: usize = parts
        .next()
        .and_then(|c| c.parse().ok())
        .ok_or_else(|| format!("no column after the line: {msg}"))?;
    let text = hal::source::strip_bom(text);
    let lines: Vec<&str> = text.split('\n').collect();
    if line == 0 || line > lines.len() {
        return Err(format!(
            "line {line} is not in the text ({} lines): {msg}",
            lines.len()
        ));
    }
    let width = lines[line - 1].trim_end_matches('\r').chars().count();
    if col == 0 || col > width + 2 {
        return Err(format!(
            "column {col} is not on line {line} ({width} characters): {msg}"
        ));
    }
    Ok((line, col))
}

fn short(text: &str) -> String {
    if text.len() > 600 {
        format!("{}… ({} bytes)", &text[..char_floor(text, 600)], text.len())
    } else {
        text.to_string()
    }
}

// ---------------------------------------------------------------------------------------------
// The loaders under test.

fn scenarios() -> Vec<(String, String)> {
    let mut s = ron_files("scenarios/physics");
    // A scenario with everything in it: an inline world, the mapper and behaviour sections,
    // custom noise and an explicit pose, so that mutations reach those parsers too.
    let world = read("scenarios/paper/w2-l-room.ron");
    let world = world
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n");
    s.push((
        "scenarios/physics/all-sections.ron".into(),
        format!(
            "Scenario(\n    name: \"all\",\n    world: Inline({world}),\n    \
             noise: Custom((slip_sigma: 0.01, wheel_scale_sigma: 0.002, scale_resample_distance: 2.0)),\n    \
             seed: 7,\n    limits: (max_time_s: 60.0, max_laps: 2),\n    \
             physics: (physics_hz: 200, frame_period_us: 20000),\n    \
             circuit: (wall: Boundary, corner: 0, side: Right),\n    \
             start: Pose(x: 0.45, y: 0.2, heading_deg: 0.0),\n    \
             mapper: (alpha: 0.99, beta: 0.99, r_star: 0.5, max_frame: 10, eta: renormalised, dof: n_minus_one, bpa: printed, \
             odometry: (sigma_length: 0.05, sigma_turn: 0.05), nth_lap: (enabled: true, window: 4, min_count: 3)),\n    \
             behavior: (follow_distance: 0.2, speed: 0.18, interior_frames: 3, drift_correction: false, arc_split: true),\n)\n"
        ),
    ));
    s
}

/// Load a scenario text as if it were the file `origin` (referenced files are found from its
/// directory); `Ok(())` if it loads or fails as the rule says.
fn load_scenario(origin: &str, text: &str) -> Result<(), String> {
    let dir = root().join(origin);
    let dir = dir.parent().unwrap();
    match Scenario::from_ron_str(text, origin, dir) {
        Ok(_) => Ok(()),
        Err(e) => check_place(&e.to_string(), origin, text).map(|_| ()),
    }
}

fn load_world(origin: &str, text: &str) -> Result<(), String> {
    match World::from_ron_str(text, origin) {
        Ok(w) => {
            // A world that loads has its default circuit.
            w.default_circuit().map(|_| ()).map_err(|e| e.to_string())
        }
        Err(e) => check_place(&e.to_string(), origin, text).map(|_| ()),
    }
}

fn load_robot(origin: &str, text: &str) -> Result<(), String> {
    match RobotSpec::from_ron_str(text, origin) {
        Ok(_) => Ok(()),
        Err(e) => check_place(&e.to_string(), origin, text).map(|_| ()),
    }
}

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        // Shrinking a failure is worth a little time, not minutes.
        max_shrink_iters: 200,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config(2500))]

    #[test]
    fn mutated_scenarios_load_or_say_where(
        file in any::<prop::sample::Index>(),
        ms in prop::collection::vec(mutation(), 1..4),
    ) {
        let all = scenarios();
        let (origin, text) = &all[file.index(all.len())];
        let mutant = mutate(text, &ms);
        if let Err(why) = load_scenario(origin, &mutant) {
            panic!("{why}\n--- mutant:\n{}", short(&mutant));
        }
    }

    #[test]
    fn mutated_worlds_load_or_say_where(
        file in any::<prop::sample::Index>(),
        ms in prop::collection::vec(mutation(), 1..4),
    ) {
        let all = ron_files("scenarios/paper");
        let (origin, text) = &all[file.index(all.len())];
        let mutant = mutate(text, &ms);
        if let Err(why) = load_world(origin, &mutant) {
            panic!("{why}\n--- mutant:\n{}", short(&mutant));
        }
    }

    #[test]
    fn mutated_robots_load_or_say_where(
        table in any::<bool>(),
        ms in prop::collection::vec(mutation(), 1..4),
    ) {
        let mut text = read("assets/robots/paper.ron");
        if table {
            // One ranger with a measured table, one with a fit, so their numbers get mutated.
            text = text.replacen(
                "heading_deg:  90.0, calibration: Datasheet",
                "heading_deg:  90.0, calibration: Table([(0.08, 2.2), (0.10, 2.45), (0.20, 1.3), \
                 (0.40, 0.7), (0.80, 0.4), (1.0, 0.35)])",
                1,
            ).replacen(
                "heading_deg:   0.0, calibration: Datasheet",
                "heading_deg:   0.0, calibration: Fit(k: 0.332, d0: 0.04, v0: 0.015)",
                1,
            );
        }
        let mutant = mutate(&text, &ms);
        if let Err(why) = load_robot("assets/robots/paper.ron", &mutant) {
            panic!("{why}\n--- mutant:\n{}", short(&mutant));
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Bytes that are not UTF-8, read from files.

proptest! {
    #![proptest_config(config(500))]

    #[test]
    fn files_with_any_bytes_load_or_say_where(
        kind in 0..3usize,
        file in any::<prop::sample::Index>(),
        flips in prop::collection::vec((0.0..1.0f64, any::<u8>()), 1..4),
    ) {
        let (origin, text) = match kind {
            0 => {
                let all = ron_files("scenarios/paper");
                all[file.index(all.len())].clone()
            }
            1 => ("assets/robots/paper.ron".to_string(), read("assets/robots/paper.ron")),
            _ => {
                // Absolute references, so that the copy in a temporary folder finds its files.
                let text = read("scenarios/physics/w2-l-room.ron").replacen(
                    "../paper/w2-l-room.ron",
                    &root().join("scenarios/paper/w2-l-room.ron").display().to_string(),
                    1,
                ).replacen(
                    "noise:",
                    &format!("robot: {:?},\n    noise:", root().join("assets/robots/paper.ron")),
                    1,
                );
                ("w2-l-room.ron".to_string(), text)
            }
        };
        let mut bytes = text.into_bytes();
        for (at, b) in flips {
            let i = ((at * bytes.len() as f64) as usize).min(bytes.len() - 1);
            bytes[i] = b;
        }
        let dir = std::env::temp_dir().join(format!("cornerbot-fuzz-inputs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(Path::new(&origin).file_name().unwrap());
        std::fs::write(&path, &bytes).unwrap();
        let shown = path.display().to_string();
        let result = match kind {
            0 => World::load(&path).map(|_| ()).map_err(|e| e.to_string()),
            1 => RobotSpec::load(&path).map(|_| ()).map_err(|e| e.to_string()),
            _ => Scenario::load(&path).map(|_| ()).map_err(|e| e.to_string()),
        };
        std::fs::remove_file(&path).unwrap();
        std::fs::remove_dir(&dir).unwrap();
        if let Err(msg) = result {
            match String::from_utf8(bytes) {
                Ok(text) => {
                    if let Err(why) = check_place(&msg, &shown, &text) {
                        panic!("{why}");
                    }
                }
                // Not UTF-8: the file, and where its first bad byte is.
                Err(_) => prop_assert!(
                    msg.starts_with(&format!("{shown}: ")) && msg.contains("not UTF-8 text: byte "),
                    "{msg}"
                ),
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Shard part files (JSON) and their merge.

/// Two parts of a small idealised sweep and two of a short physics sweep, as JSON.
fn part_files() -> &'static [(String, String, String)] {
    use std::sync::OnceLock;
    use testbed::ideal_run::RunLimits;
    use testbed::physics_run::PhysicsRunParams;
    use testbed::physics_sweep::PhysicsSweepConfig;
    use testbed::shard::{run_physics_sweep_shard, run_sweep_shard, Shard};
    use testbed::sweep::{RStar, SweepConfig};
    use testbed::{world_files, MapperParams, Variant};
    static PARTS: OnceLock<Vec<(String, String, String)>> = OnceLock::new();
    PARTS.get_or_init(|| {
        let files = world_files::expand(
            &[PathBuf::from("w1"), PathBuf::from("w2")],
            &root().join("scenarios/paper"),
        )
        .unwrap();
        let ideal = SweepConfig {
            worlds: world_files::load(&files).unwrap(),
            sigmas: vec![4.0, 8.0],
            runs: 2,
            seed: 1,
            variants: vec![Variant::Paper],
            base_params: MapperParams::default(),
            r_star: RStar::default(),
            turn_scale: 1.0,
            limits: RunLimits::default(),
        };
        let mut scenario = Scenario::load(root().join("scenarios/physics/w1-room.ron")).unwrap();
        scenario.limits.max_time_s = 20.0;
        let physics = PhysicsSweepConfig {
            scenarios: vec![scenario],
            noises: vec![sim::physics::NoiseProfile::Ideal.into()],
            runs: 2,
            seed: 1,
            params: PhysicsRunParams {
                trajectory_hz: 0.0,
                ..PhysicsRunParams::default()
            },
            logs: None,
            variants: Vec::new(),
        };
        let json = |p: &Part| serde_json::to_string_pretty(p).unwrap();
        let mut out = Vec::new();
        let sweep: Vec<String> = (0..2)
            .map(|k| {
                json(&Part::Sweep(
                    run_sweep_shard(&ideal, Shard::new(k, 2).unwrap(), &|| {}).unwrap(),
                ))
            })
            .collect();
        let phys: Vec<String> = (0..2)
            .map(|k| {
                json(&Part::PhysicsSweep(
                    run_physics_sweep_shard(&physics, Shard::new(k, 2).unwrap(), &|| {}).unwrap(),
                ))
            })
            .collect();
        out.push(("sweep-0.json".into(), sweep[0].clone(), sweep[1].clone()));
        out.push(("sweep-1.json".into(), sweep[1].clone(), sweep[0].clone()));
        out.push(("physics-0.json".into(), phys[0].clone(), phys[1].clone()));
        out
    })
}

proptest! {
    #![proptest_config(config(1500))]

    #[test]
    fn mutated_part_files_read_and_merge_or_say_why(
        file in any::<prop::sample::Index>(),
        ms in prop::collection::vec(mutation(), 1..4),
    ) {
        let all = part_files();
        let (origin, text, other) = &all[file.index(all.len())];
        let mutant = mutate(text, &ms);
        match Part::from_json(&mutant) {
            Err(e) => {
                // serde_json's place: a line of the text (column 0 only at its very start).
                let lines = mutant.split('\n').count();
                prop_assert!(e.line() >= 1 && e.line() <= lines, "{e} ({lines} lines)");
            }
            Ok(part) => {
                // The merge of a hand-edited part with its genuine sibling ends, either way,
                // without a panic; a refusal names a part file.
                let sibling = Part::from_json(other).unwrap();
                let got = merge(vec![(origin.clone(), part), ("sibling.json".into(), sibling)]);
                if let Err(e) = got {
                    let msg = e.to_string();
                    prop_assert!(!msg.is_empty());
                }
            }
        }
    }
}

/// A genuine part with its header and runs edited as JSON.
fn edited_part(edit: impl FnOnce(&mut serde_json::Value)) -> Part {
    let mut v: serde_json::Value = serde_json::from_str(&part_files()[0].1).unwrap();
    edit(&mut v);
    Part::from_json(&v.to_string()).unwrap()
}

#[test]
fn a_part_whose_header_overflows_the_job_count_is_refused() {
    // 4294967295 runs a cell × 2000³ cells: the job count overflowed u64 (a panic in the
    // debug build, a wrong count in the release build).
    let part = edited_part(|v| {
        let h = &mut v["header"];
        h["runs"] = serde_json::json!(u32::MAX);
        for key in ["sigmas", "worlds", "variants"] {
            let first = h[key][0].clone();
            h[key] = serde_json::Value::Array(vec![first; 2000]);
        }
        v["shard"] = serde_json::json!({"index": 0, "count": 1});
        v["total_jobs"] = serde_json::json!(0);
        v["runs"] = serde_json::json!([]);
    });
    let e = merge(vec![("p.json".into(), part)])
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "p.json: the parts hold 0 jobs, but the sweep they describe has 2^64 or more"
    );
}

#[test]
fn a_part_of_a_sweep_of_no_runs_is_refused() {
    // `sweep` refuses to run an empty sweep; a hand-edited part of one merged into a table of
    // zero runs ("0.00 % correct (0.00–100.00)").
    for key in ["runs", "sigmas"] {
        let part = edited_part(|v| {
            v["header"][key] = if key == "runs" {
                serde_json::json!(0)
            } else {
                serde_json::json!([])
            };
            v["shard"] = serde_json::json!({"index": 0, "count": 1});
            v["total_jobs"] = serde_json::json!(0);
            v["runs"] = serde_json::json!([]);
        });
        let e = merge(vec![("p.json".into(), part)])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("p.json: the sweep the parts describe has no runs"),
            "{key}: {e}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Command-line strings: `--mapper KEY=VALUE`, `--noise NAME`, `--shard K/N`, `variant=NAME`.

const CLI_SEEDS: &[&str] = &[
    "beta=0.999",
    "alpha=0.95",
    "r*=1.5",
    "r_star=2.0",
    "max_frame=4",
    "odometry.sigma_length=0.1",
    "sigma_turn_floor=0.02",
    "nth_lap.window=2",
    "nth_lap.enabled=false",
    "eta=renormalised",
    "dof=n-minus-1",
    "bpa=printed",
    "variant=printed-bpa-n-minus-1",
    "paper:8",
    "hard-floor",
    "carpet",
    "ideal",
    "3/8",
    "0/1",
];

proptest! {
    #![proptest_config(config(3000))]

    #[test]
    fn mutated_command_line_values_parse_or_say_why(
        seed in prop::sample::select(CLI_SEEDS),
        ms in prop::collection::vec(mutation(), 1..3),
    ) {
        let given = mutate(seed, &ms);
        // --mapper: a result is valid; a refusal quotes what was given.
        let base = testbed::MapperParams::default();
        match testbed::replay::apply_overrides(&base, std::slice::from_ref(&given)) {
            Ok(p) => prop_assert!(p.validate().is_ok()),
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(msg.contains(given.trim()) || given.trim().is_empty(), "{msg}");
            }
        }
        // --noise: a profile that parses is usable.
        if let Some(p) = sim::physics::NoiseProfile::from_name(&given) {
            prop_assert!(p.params().validate().is_ok(), "{given}: {p:?}");
        }
        // --shard: K < N.
        match given.parse::<testbed::shard::Shard>() {
            Ok(s) => prop_assert!(s.index < s.count),
            Err(e) => prop_assert!(e.to_string().contains("expected K/N")),
        }
        let _ = testbed::Variant::parse(&given);
    }
}

// ---------------------------------------------------------------------------------------------
// Values that parse but are absurd.

/// The bundled w1-room scenario with `from` replaced by `to`, loaded from its own folder.
fn w1_with(from: &str, to: &str) -> Result<Scenario, String> {
    let text = read("scenarios/physics/w1-room.ron");
    assert!(text.contains(from), "{from}");
    let text = text.replacen(from, to, 1);
    let origin = "scenarios/physics/w1-room.ron";
    Scenario::from_ron_str(&text, origin, &root().join("scenarios/physics")).map_err(|e| {
        let msg = e.to_string();
        if let Err(why) = check_place(&msg, origin, &text) {
            panic!("{why}");
        }
        msg
    })
}

/// The line of the bundled w1-room scenario that holds `needle`.
fn w1_line(needle: &str) -> usize {
    1 + read("scenarios/physics/w1-room.ron")
        .lines()
        .position(|l| l.contains(needle))
        .unwrap()
}

#[test]
fn absurd_scenario_values_are_refused_at_their_place() {
    let physics = w1_line("physics:");
    let limits = w1_line("limits:");
    let start = w1_line("start:");
    let cases = [
        (
            "physics_hz: 100",
            "physics_hz: 1000000000",
            physics,
            "physics.physics_hz: physics_hz must be ≥ 100 and divide 1000000 µs evenly",
        ),
        (
            "physics_hz: 100",
            "physics_hz: 1e9",
            physics,
            "Invalid digit 'e' for base 10 integers",
        ),
        (
            "frame_period_us: 20000",
            "frame_period_us: 0",
            physics,
            "physics.frame_period_us: frame_period_us must be a positive multiple",
        ),
        (
            "max_time_s: 1000.0",
            "max_time_s: -0",
            limits,
            "limits.max_time_s: max_time_s must be a positive number of seconds, got -0",
        ),
        (
            "max_time_s: 1000.0",
            "max_time_s: NaN",
            limits,
            "limits.max_time_s: max_time_s must be a positive number of seconds, got NaN",
        ),
        (
            "max_laps: 10",
            "max_laps: 0",
            limits,
            "limits.max_laps: max_laps must be at least 1",
        ),
        (
            "max_laps: 10",
            "max_laps: 1e9",
            limits,
            "Invalid digit 'e' for base 10 integers",
        ),
        (
            "sigma_percent: 8.0",
            "sigma_percent: 1e308",
            w1_line("noise:"),
            "noise.sigma_percent: must be at most 1000",
        ),
        (
            "Auto(follow_distance: 0.20, setback: 0.25)",
            "Pose(x: 0.5, y: 0.5, heading_deg: 1e300)",
            start,
            "start.heading_deg: heading_deg must be within ±360 degrees, got 1e300",
        ),
        (
            "Auto(follow_distance: 0.20, setback: 0.25)",
            "Pose(x: 0.5, y: 0.5, heading_deg: inf)",
            start,
            "start.heading_deg: heading_deg must be within ±360 degrees, got inf",
        ),
        (
            "Auto(follow_distance: 0.20, setback: 0.25)",
            "Auto(follow_distance: 1e300, setback: 0.25)",
            start,
            "start: robot at",
        ),
        (
            "start:",
            "mapper: (beta: 1.0), start:",
            start,
            "mapper: mapper parameter `beta` = 1 is invalid",
        ),
        (
            "start:",
            "behavior: (speed: -1e-9), start:",
            start,
            "behavior: behaviour parameter `speed` = -0.000000001 is invalid",
        ),
    ];
    for (from, to, line, want) in cases {
        let e = w1_with(from, to)
            .err()
            .unwrap_or_else(|| panic!("{to} was accepted"));
        assert!(e.contains(want), "{to}: {e}\n  expected: {want}");
        let at = format!("scenarios/physics/w1-room.ron:{line}:");
        assert!(e.starts_with(&at), "{to}: {e}\n  expected the place {at}");
    }
    // A heading of a turn or less is fine.
    let s = w1_with(
        "Auto(follow_distance: 0.20, setback: 0.25)",
        "Pose(x: 0.5, y: 0.5, heading_deg: -360)",
    )
    .unwrap();
    assert!(s.start.theta.is_finite());
}

#[test]
fn absurd_world_and_robot_files_are_refused_through_the_scenario() {
    // An inline world with a wall of 1e300 m.
    let e = w1_with(
        "File(\"../paper/w1-room.ron\")",
        "Inline(World(name: \"far\", boundary: [(0, 0), (1e300, 0), (1e300, 3), (0, 3)]))",
    )
    .unwrap_err();
    assert!(
        e.contains("world: scenarios/physics/w1-room.ron:")
            && e.contains("boundary vertex 1: coordinate 1e300 is out of range"),
        "{e}"
    );

    // Robot files: zero wheel base, negative ranger range, an ADC that reads no distance.
    let dir = std::env::temp_dir().join(format!("cornerbot-fuzz-robots-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let robot = read("assets/robots/paper.ron");
    for (from, to, want) in [
        (
            "base: 0.15",
            "base: 0",
            "wheels.base: wheel base must be a positive number, got 0",
        ),
        (
            "max_range: 1.5",
            "max_range: -1.5",
            "beam.max_range: beam max_range must be ≥ 0.8 m",
        ),
        (
            "reference_voltage: 5.0",
            "reference_voltage: 1e300",
            "sensors[0].calibration: sensor `left`: 0 of the ADC's 1024 counts read as a distance",
        ),
    ] {
        let path = dir.join("robot.ron");
        let text = robot.replacen(from, to, 1);
        std::fs::write(&path, &text).unwrap();
        let e = w1_with(
            "noise:",
            &format!("robot: {:?},\n    noise:", path.display().to_string()),
        )
        .unwrap_err();
        let robot_line = w1_line("noise:");
        assert!(
            e.starts_with(&format!(
                "scenarios/physics/w1-room.ron:{robot_line}:5: robot: {}:",
                path.display()
            )),
            "{e}"
        );
        assert!(e.contains(want), "{to}: {e}");
        // The robot's own place: the line with the value.
        let inner = e.split(&format!("{}:", path.display())).nth(1).unwrap();
        let line: usize = inner.split(':').next().unwrap().parse().unwrap();
        assert!(
            text.lines()
                .nth(line - 1)
                .unwrap()
                .contains(to.split(':').next().unwrap())
                || to.starts_with("reference_voltage"),
            "{e}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_calibration_table_of_a_million_points_loads_and_reads() {
    // Not refused: a table this long is slow to read (tens of MB) but every lookup is a binary
    // search, and the rangers read through a table of 1024 counts made once.
    let n = 1_000_000;
    let points: Vec<String> = (0..n)
        .map(|i| {
            let d = 0.05 + i as f64 / n as f64;
            format!("({d}, {})", 0.332 / (d + 0.04) + 0.015)
        })
        .collect();
    let text = read("assets/robots/paper.ron").replacen(
        "heading_deg:  90.0, calibration: Datasheet",
        &format!(
            "heading_deg:  90.0, calibration: Table([{}])",
            points.join(",")
        ),
        1,
    );
    let spec = RobotSpec::from_ron_str(&text, "long.ron").unwrap();
    let hal::gp2d12::Calibration::Table(t) = &spec.sensors[0].calibration else {
        panic!("a table");
    };
    assert_eq!(t.len(), n);
    let d = spec.sensors[0]
        .calibration
        .distance(0.332 / (0.30 + 0.04) + 0.015)
        .unwrap();
    assert!((d - 0.30).abs() < 1e-6, "{d}");
}

#[test]
fn absurd_but_harmless_limits_end_a_short_run_promptly() {
    use testbed::physics_run::{run_physics, EndReason, PhysicsRunParams};
    // A lap limit of a billion laps: the time limit still ends the run.
    let s = w1_with(
        "max_time_s: 1000.0, max_laps: 10",
        "max_time_s: 5.0, max_laps: 1000000000",
    )
    .unwrap();
    let r = run_physics(&s, &PhysicsRunParams::default()).unwrap();
    assert_eq!(r.end, EndReason::TimeLimit);
    assert!(r.time_s <= 5.0 + 1e-9, "{}", r.time_s);
    // A frame period of an hour gave one frame, then the time limit, and said nothing else; it
    // is refused now, at its place, as the board's protocol cannot carry it (scale QA).
    let e = w1_with("frame_period_us: 20000", "frame_period_us: 3600000000").unwrap_err();
    assert!(
        e.contains("physics.frame_period_us: frame_period_us must be within 1000…255000 µs"),
        "{e}"
    );
}
