//! The file-format documents against real files: every field a file has is documented, and every
//! documented field exists (`docs/json-outputs.md`, `crates/runlog/FORMAT.md`,
//! `docs/trace-format.md`, `docs/sharding.md`, README's CSV header, the scenario header's example).

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use common::{cornerbot, root, text};
use serde_json::Value;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A fresh, empty folder for one test.
fn fresh_dir(name: &str) -> PathBuf {
    common::fresh_dir("docs_qa", name)
}

fn doc(path: &str) -> String {
    std::fs::read_to_string(root().join(path)).unwrap()
}

/// Standard output of a command that must succeed, as JSON.
fn json_of(args: &[&str]) -> Value {
    let o = cornerbot(args);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{args:?}: {err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{args:?}: {e}: {out}"))
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The bundled corridor, run once with its log (about 0.1 s of work; it closes its loop, so
/// `accepted` is filled in).
fn corridor_run() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = fresh_dir("corridor-run");
        let o = cornerbot(&["run", "corridor", "--out", s(&dir)]);
        assert!(o.status.success(), "{}", text(&o).1);
        dir
    })
}

/// The section of a markdown document under the heading that starts with `heading`, up to the
/// next heading of any level.
fn section<'a>(text: &'a str, heading: &str) -> &'a str {
    let start = text
        .find(&format!("\n{heading}"))
        .unwrap_or_else(|| panic!("no heading {heading:?}"));
    let body = &text[start + 1..];
    let body = &body[body.find('\n').unwrap() + 1..];
    body.find("\n#").map_or(body, |end| &body[..end])
}

/// The table rows of a section, as cells.
fn rows(section: &str) -> Vec<Vec<String>> {
    section
        .lines()
        .filter(|l| l.starts_with('|') && !l.starts_with("|---") && !l.starts_with("| ---"))
        .skip(1) // the heading row
        .map(|l| {
            l.trim_matches('|')
                .split(" | ")
                .map(|c| c.trim().to_owned())
                .collect()
        })
        .collect()
}

/// The first `code` span of a cell.
fn code(cell: &str) -> Option<&str> {
    let a = cell.find('`')?;
    let b = cell[a + 1..].find('`')?;
    Some(&cell[a + 1..a + 1 + b])
}

/// The field paths a section's table documents (`a`, `a.b`, `a[].b`).
fn documented(section: &str) -> BTreeSet<String> {
    rows(section)
        .iter()
        .filter_map(|r| code(&r[0]).map(str::to_owned))
        .collect()
}

/// Every path in `v` (`a`, `a.b`, `a[].b`, over all array elements), and those whose value is
/// null.
fn paths(v: &Value, prefix: &str, all: &mut BTreeSet<String>, nulls: &mut BTreeSet<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                all.insert(p.clone());
                if x.is_null() {
                    nulls.insert(p.clone());
                }
                paths(x, &p, all, nulls);
            }
        }
        Value::Array(a) => {
            for x in a {
                paths(x, &format!("{prefix}[]"), all, nulls);
            }
        }
        _ => {}
    }
}

/// `value`'s fields are exactly those of `docs`: every path it has is documented (or lies inside
/// a documented object whose fields the table does not list), and every documented path is there
/// unless a parent of it is null.
fn check_fields(what: &str, value: &Value, docs: &BTreeSet<String>) {
    let (mut all, mut nulls) = (BTreeSet::new(), BTreeSet::new());
    paths(value, "", &mut all, &mut nulls);
    let parent = |p: &str| p.rfind(['.', '[']).map(|i| p[..i].to_owned());
    let opaque =
        |p: &str| docs.contains(p) && !docs.iter().any(|d| d.starts_with(&format!("{p}.")));
    for p in &all {
        let mut up = Some(p.clone());
        let mut ok = false;
        while let Some(q) = up {
            if q == *p && docs.contains(&q) || q != *p && opaque(q.trim_end_matches("[]")) {
                ok = true;
                break;
            }
            up = parent(&q);
        }
        assert!(ok, "{what}: field `{p}` is not documented");
    }
    for d in docs {
        let mut up = parent(d).map(|q| q.trim_end_matches("[]").to_owned());
        let mut null_parent = false;
        while let Some(q) = up {
            null_parent |= nulls.contains(&q);
            up = parent(&q).map(|q| q.trim_end_matches("[]").to_owned());
        }
        assert!(
            all.contains(d) || null_parent,
            "{what}: documented field `{d}` is not in the file"
        );
    }
}

#[test]
fn result_json_fields_are_those_documented() {
    let result = read_json(&corridor_run().join("result.json"));
    assert!(
        !result["accepted"].is_null(),
        "the corridor should close its loop"
    );
    let docs = documented(section(&doc("docs/json-outputs.md"), "## `result.json`"));
    check_fields("result.json", &result, &docs);
    // Enumerations are spelt as documented.
    let text = doc("docs/json-outputs.md");
    for (field, value) in [("outcome", &result["outcome"]), ("end", &result["end"])] {
        let v = value.as_str().unwrap();
        assert!(
            text.contains(&format!("`{v}`")),
            "{field} value {v} not documented"
        );
    }
}

#[test]
fn replay_inspect_and_recover_json_fields_are_those_documented() {
    let text = doc("docs/json-outputs.md");
    let log = corridor_run().join("run.mcap");
    let replay = json_of(&["replay", s(&log), "--json"]);
    check_fields(
        "replay --json",
        &replay,
        &documented(section(&text, "## `replay LOG --json`")),
    );

    // `reevaluated` has the fields of `recorded`, listed once.
    let mut reeval = json_of(&["replay", s(&log), "--mapper", "beta=0.999", "--json"]);
    let re = reeval["reevaluated"].take();
    let docs = documented(section(&text, "## `replay LOG --mapper"));
    check_fields("replay --mapper --json", &reeval, &docs);
    check_fields(
        "replay --mapper --json (reevaluated)",
        &serde_json::json!({ "recorded": re }),
        &docs
            .iter()
            .filter(|d| *d == "recorded" || d.starts_with("recorded."))
            .cloned()
            .collect(),
    );

    let inspect = json_of(&["inspect", s(&log), "--json"]);
    check_fields(
        "inspect --json",
        &inspect,
        &documented(section(&text, "## `inspect LOG --json`")),
    );

    // A cut log: `recover` reports damage, the recovered log replays with `recovered` set.
    let dir = fresh_dir("cut");
    let bytes = std::fs::read(&log).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let out = dir.join("recovered.mcap");
    let recover = json_of(&["recover", s(&cut), "-o", s(&out), "--json"]);
    check_fields(
        "recover --json",
        &recover,
        &documented(section(&text, "## `recover LOG --json`")),
    );
    let problem = &recover["damage"]["problem"];
    let variant = match problem {
        Value::String(v) => v.clone(),
        Value::Object(m) if m.len() == 1 => m.keys().next().unwrap().clone(),
        other => panic!("damage.problem is {other}"),
    };
    let damage_doc = section(&text, "## *damage*");
    assert!(
        damage_doc.contains(&format!("\"{variant}\"")),
        "problem {variant} not documented"
    );
    let replayed = json_of(&["replay", s(&out), "--json"]);
    assert!(!replayed["recovered"].is_null());
    check_fields(
        "replay --json of a recovered log",
        &replayed,
        &documented(section(&text, "## `replay LOG --json`")),
    );
}

#[test]
fn log_channels_metadata_and_schemas_are_those_of_format_md() {
    let format = doc("crates/runlog/FORMAT.md");
    // The two channel tables, in order: ids follow it, scans collapsed, `record_json` ones last.
    let mut topics: Vec<(String, String)> = Vec::new();
    for heading in ["### Project channels", "### Foxglove views"] {
        for r in rows(section(&format, heading)) {
            topics.push((
                code(&r[0]).unwrap().to_owned(),
                code(&r[1]).unwrap().to_owned(),
            ));
        }
    }
    let (late, mut expected): (Vec<_>, Vec<_>) = topics
        .into_iter()
        .partition(|(t, _)| t == "/cornerbot/mapper_start");
    expected.extend(late);

    let inspect = json_of(&["inspect", s(&corridor_run().join("run.mcap")), "--json"]);
    let mut actual: Vec<(String, String)> = Vec::new();
    for c in inspect["channels"].as_array().unwrap() {
        let topic = c["topic"].as_str().unwrap();
        let topic = if topic.starts_with("/scan/") {
            "/scan/<sensor>"
        } else {
            topic
        };
        let entry = (
            topic.to_owned(),
            c["schema_name"].as_str().unwrap().to_owned(),
        );
        if actual.last() != Some(&entry) {
            actual.push(entry);
        }
        assert_eq!(c["schema_encoding"], "jsonschema");
        assert_eq!(c["message_encoding"], "json");
    }
    assert_eq!(actual, expected, "channel order and schemas");

    // Metadata: `cornerbot.run` has exactly the documented keys; every `cornerbot.extra` key a
    // run writes is named in that row.
    let meta = section(&format, "## Metadata records");
    let mut run_keys = BTreeSet::new();
    let mut extra_row = String::new();
    let mut truth_row = String::new();
    let mut record = String::new();
    for r in rows(meta) {
        if let Some(name) = code(&r[0]) {
            record = name.to_owned();
        }
        match record.as_str() {
            "cornerbot.run" => {
                run_keys.insert(code(&r[1]).unwrap().to_owned());
            }
            "cornerbot.extra" => extra_row = r.join(" | "),
            "cornerbot.corner_truth" => truth_row = r.join(" | "),
            _ => {}
        }
    }
    for m in inspect["metadata"].as_array().unwrap() {
        let keys: BTreeSet<String> = m["entries"].as_object().unwrap().keys().cloned().collect();
        match m["name"].as_str().unwrap() {
            "cornerbot.run" => assert_eq!(keys, run_keys, "cornerbot.run keys"),
            "cornerbot.extra" => {
                for k in keys {
                    assert!(
                        extra_row.contains(&format!("`{k}`")),
                        "cornerbot.extra key {k} not documented"
                    );
                }
            }
            "cornerbot.corner_truth" => {
                for k in keys {
                    assert!(
                        truth_row.contains(&format!("`{k}`")),
                        "cornerbot.corner_truth key {k} not documented"
                    );
                }
            }
            other => panic!("undocumented metadata record {other}"),
        }
    }
}

/// Every key of `v`, at any depth (array elements included).
fn all_keys(v: &Value, out: &mut BTreeSet<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                out.insert(k.clone());
                all_keys(x, out);
            }
        }
        Value::Array(a) => a.iter().for_each(|x| all_keys(x, out)),
        _ => {}
    }
}

#[test]
fn trace_lines_name_only_documented_fields() {
    let dir = fresh_dir("trace");
    let file = dir.join("trace.jsonl");
    let o = cornerbot(&[
        "trace",
        "w2",
        "--sigma",
        "8",
        "--seed",
        "3",
        "--json",
        s(&file),
        "--svg",
        s(&dir.join("b.svg")),
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    let format = doc("docs/trace-format.md");
    let row_of = |table: &str, name: &str| -> String {
        rows(section(&format, table))
            .into_iter()
            .find(|r| code(&r[0]) == Some(name))
            .unwrap_or_else(|| panic!("{name} not in {table}"))
            .join(" | ")
    };
    for line in std::fs::read_to_string(&file).unwrap().lines() {
        let v: Value = serde_json::from_str(line).unwrap();
        let kind = v["type"].as_str().unwrap();
        let (row, fields) = if kind == "mapper" {
            let e = &v["event"];
            (row_of("## Mapper events", e["event"].as_str().unwrap()), e)
        } else {
            (row_of("## Lines", kind), &v)
        };
        let mut keys = BTreeSet::new();
        all_keys(fields, &mut keys);
        for k in keys {
            // The tags, and the set/mass objects, documented once above the table.
            let elsewhere = ["type", "event", "set", "mask", "mass"];
            assert!(
                elsewhere.contains(&k.as_str())
                    || row.contains(&format!("`{k}`"))
                    || row.contains(&format!("\"{k}\"")),
                "trace {kind} line: field `{k}` is not in its row: {row}"
            );
        }
    }
}

#[test]
fn sweep_csv_header_is_the_readmes() {
    let dir = fresh_dir("csv");
    let csv = dir.join("s.csv");
    let o = cornerbot(&[
        "sweep",
        "w1",
        "--sigma",
        "4",
        "--runs",
        "1",
        "--csv",
        s(&csv),
        "-q",
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    let header = std::fs::read_to_string(&csv).unwrap();
    let header = header.lines().next().unwrap();
    let readme = doc("README.md");
    let formats = section(&readme, "## File formats");
    assert!(
        formats.contains(&format!("`{header}`")),
        "README's CSV header is not {header}"
    );
}

#[test]
fn part_files_and_merged_results_name_only_documented_fields() {
    let sharding = doc("docs/sharding.md");
    let formats = section(&sharding, "## File formats");
    let dir = fresh_dir("shards");
    let cases: [(&str, Vec<&str>); 3] = [
        ("sweep", vec!["sweep", "w1", "--sigma", "4", "--runs", "1"]),
        (
            "physics",
            vec![
                "sweep",
                "--physics",
                "w1-room",
                "--noise",
                "ideal",
                "--runs",
                "1",
            ],
        ),
        (
            "compare",
            vec!["compare", "w1-room", "--noise", "ideal", "--runs", "1"],
        ),
    ];
    for (name, args) in cases {
        let part = dir.join(format!("{name}-part.json"));
        let merged = dir.join(format!("{name}-merged.json"));
        let mut a = args.clone();
        a.extend(["--shard", "0/1", "--json", s(&part), "-q"]);
        let o = cornerbot(&a);
        assert!(o.status.success(), "{a:?}: {}", text(&o).1);
        let o = cornerbot(&["merge", s(&part), "--json", s(&merged), "-q"]);
        assert!(o.status.success(), "merge {name}: {}", text(&o).1);
        for file in [&part, &merged] {
            let mut v = read_json(file);
            // The mapper's and the behaviours' parameters are their own types, documented with
            // them (crates/mapper/src/params.rs, crates/behaviors/src/params.rs).
            let header = if v.get("params").is_some() {
                &mut v
            } else {
                &mut v["header"]
            };
            if header["params"].get("behavior").is_some() {
                header["params"]["behavior"] = serde_json::json!({});
            } else {
                header["params"] = serde_json::json!({});
            }
            let mut keys = BTreeSet::new();
            all_keys(&v, &mut keys);
            for k in keys {
                assert!(
                    has_word(formats, &k),
                    "{}: field `{k}` is not in docs/sharding.md",
                    file.display()
                );
            }
        }
    }
}

/// Whether `text` has `word` as a whole word (letters, digits and `_` on neither side).
fn has_word(text: &str, word: &str) -> bool {
    let is_word = |c: char| c.is_alphanumeric() || c == '_';
    text.match_indices(word).any(|(i, _)| {
        !text[..i].chars().next_back().is_some_and(is_word)
            && !text[i + word.len()..].chars().next().is_some_and(is_word)
    })
}

/// The scenario header's example, as a file beside a copy of its world.
fn header_example(dir: &Path) -> String {
    let header = doc("crates/testbed/src/scenario.rs");
    let start = header.find("//! ```ron\n").unwrap() + "//! ```ron\n".len();
    let end = start + header[start..].find("//! ```").unwrap();
    let example: String = header[start..end]
        .lines()
        .map(|l| {
            l.strip_prefix("//! ")
                .unwrap_or(l.trim_start_matches("//!"))
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::create_dir_all(dir.join("physics")).unwrap();
    std::fs::create_dir_all(dir.join("paper")).unwrap();
    std::fs::copy(
        root().join("scenarios/paper/w5-corridor-loop.ron"),
        dir.join("paper/w5-corridor-loop.ron"),
    )
    .unwrap();
    let robot = root().join("assets/robots/paper.ron");
    let example = example
        .replace("\"assets/robots/paper.ron\"", &format!("{:?}", s(&robot)))
        .replace("\"…\"", "\"the header's example\"");
    // Seconds, not half an hour: the example has to parse and start, not finish.
    let short = example.replace("max_time_s: 1800.0", "max_time_s: 5.0");
    assert_ne!(short, example, "the example's time limit moved");
    short
}

#[test]
fn the_scenario_headers_example_runs_and_a_misspelt_start_field_is_refused() {
    let dir = fresh_dir("scenario");
    let example = header_example(&dir);
    let file = dir.join("physics/example.ron");
    std::fs::write(&file, &example).unwrap();
    let result = json_of(&[
        "run",
        s(&file),
        "--no-log",
        "--json",
        "--out",
        s(&dir.join("o")),
    ]);
    assert_eq!(result["scenario"], "corridor");
    assert_eq!(result["seed"], 1);
    assert_eq!(result["noise"], "hard-floor");

    // `start: Auto(…)` and `Pose(…)` reject unknown fields like every other section.
    let bad = example.replace("setback: 0.25", "setbak: 0.25");
    assert_ne!(bad, example);
    std::fs::write(&file, &bad).unwrap();
    let o = cornerbot(&["run", s(&file), "--no-log", "--out", s(&dir.join("o"))]);
    let err = text(&o).1;
    assert!(!o.status.success());
    assert!(err.contains("setbak"), "{err}");
    assert!(err.contains("example.ron:"), "{err}");
}
