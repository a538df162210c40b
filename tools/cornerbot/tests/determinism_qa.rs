//! Determinism as a colleague reproducing a result would try it: every output file and the
//! printed table byte for byte the same whatever the thread count of a physics sweep, a
//! comparison or a shard of one, and whatever the environment (time zone, locale, `HOME`,
//! `COLUMNS`) and the working directory the command runs in. (The idealised sweep's thread count,
//! shard + merge and a repeated `run`'s log are tested elsewhere: `crates/testbed/tests/sweep.rs`,
//! `shard_cli.rs`, `cli.rs`.)

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{fresh_dir, root, text};

/// Changes to the environment: a variable set, or removed (`None`).
type Env<'a> = &'a [(&'a str, Option<&'a str>)];

/// Bytes of the output files, then standard output and the second command's standard output.
type Outputs = (Vec<Vec<u8>>, Vec<u8>, Vec<u8>);

/// A changed environment: another time zone and locale, no `HOME`, a narrow terminal.
const ODD_ENV: Env = &[
    ("TZ", Some("Pacific/Chatham")),
    ("LANG", Some("de_DE.UTF-8")),
    ("LC_ALL", Some("de_DE.UTF-8")),
    ("COLUMNS", Some("20")),
    ("HOME", None),
];

/// `cornerbot ARGS` in `dir` with `env` set (`None`: removed); it must succeed.
fn cornerbot_env(dir: &Path, args: &[&str], env: Env) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_cornerbot"));
    c.args(args).current_dir(dir);
    for (k, v) in env {
        match v {
            Some(v) => c.env(k, v),
            None => c.env_remove(k),
        };
    }
    let o = c.output().expect("cornerbot runs");
    assert!(o.status.success(), "cornerbot {args:?}: {}", text(&o).1);
    o
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// `a` and `b` hold the same bytes; `what` says which output and condition.
fn same(a: &[u8], b: &[u8], what: &str) {
    assert!(
        a == b,
        "{what} differs ({} vs {} bytes)\n--- first ---\n{}\n--- then ---\n{}",
        a.len(),
        b.len(),
        String::from_utf8_lossy(&a[..a.len().min(2000)]),
        String::from_utf8_lossy(&b[..b.len().min(2000)])
    );
}

/// The absolute path of a file of the checkout.
fn in_checkout(relative: &str) -> String {
    root()
        .join(relative)
        .canonicalize()
        .unwrap()
        .to_str()
        .unwrap()
        .to_owned()
}

/// `command` run once per thread setting, with `--json`, `--svg` (unless `svg` is false) and
/// `-q`: the JSON, the SVG and standard output of every setting are those of the first. Returns
/// the JSON.
fn same_for_every_thread_count(command: &[&str], name: &str, svg: bool) -> serde_json::Value {
    let dir = fresh_dir("determinism_qa", name);
    let settings: [(&str, &[&str], Env); 3] = [
        (
            "RAYON_NUM_THREADS=1",
            &[],
            &[("RAYON_NUM_THREADS", Some("1"))],
        ),
        ("--threads 3", &["--threads", "3"], &[]),
        (
            "RAYON_NUM_THREADS=5",
            &[],
            &[("RAYON_NUM_THREADS", Some("5"))],
        ),
    ];
    let mut first: Option<(Vec<u8>, Vec<u8>, Vec<u8>)> = None;
    for (i, (label, flags, env)) in settings.iter().enumerate() {
        let json = dir.join(format!("{i}.json"));
        let pic = dir.join(format!("{i}.svg"));
        let mut args: Vec<&str> = command.to_vec();
        args.extend_from_slice(flags);
        args.extend(["-q", "--json", json.to_str().unwrap()]);
        if svg {
            args.extend(["--svg", pic.to_str().unwrap()]);
        }
        let o = cornerbot_env(&root(), &args, env);
        let got = (
            read(&json),
            if svg { read(&pic) } else { Vec::new() },
            o.stdout,
        );
        match &first {
            None => first = Some(got),
            Some(f) => {
                let of = |what: &str| format!("{name}: {what} with {label}");
                same(&f.0, &got.0, &of("--json"));
                same(&f.1, &got.1, &of("--svg"));
                same(&f.2, &got.2, &of("standard output"));
            }
        }
    }
    serde_json::from_slice(&first.unwrap().0).unwrap()
}

#[test]
fn physics_sweeps_comparisons_and_their_shards_do_not_depend_on_the_thread_count() {
    let v = same_for_every_thread_count(
        &[
            "sweep",
            "--physics",
            "w1",
            "w2",
            "--noise",
            "ideal,carpet,own",
            "--runs",
            "2",
            "--max-laps",
            "1",
        ],
        "physics-sweep",
        true,
    );
    assert_eq!(v["overall"]["runs"], 12, "{}", v["overall"]);

    let v = same_for_every_thread_count(
        &[
            "compare",
            "w2",
            "--noise",
            "paper:8,own",
            "--runs",
            "3",
            "--max-laps",
            "1",
        ],
        "compare",
        true,
    );
    assert_eq!(v["rows"][1]["stats"]["runs"], 3, "{}", v["rows"]);

    // A shard's part file: what a cluster node with another core count writes.
    let v = same_for_every_thread_count(
        &[
            "sweep",
            "--physics",
            "w1",
            "w2",
            "--noise",
            "ideal,carpet",
            "--runs",
            "2",
            "--max-laps",
            "1",
            "--shard",
            "1/3",
        ],
        "physics-shard",
        false,
    );
    assert_eq!(v["runs"].as_array().unwrap().len(), 3, "{}", v["runs"]);
}

#[test]
fn sweep_and_trace_do_not_depend_on_the_environment_or_the_working_directory() {
    let dir = fresh_dir("determinism_qa", "sweep-env");
    let elsewhere = fresh_dir("determinism_qa", "sweep-env-cwd");
    let outputs = |tag: &str| -> [PathBuf; 5] {
        ["json", "csv", "svg", "jsonl", "trace.svg"].map(|e| dir.join(format!("{tag}.{e}")))
    };
    // (tag, working directory, world paths, environment)
    let w1 = in_checkout("scenarios/paper/w1-room.ron");
    let w7 = in_checkout("scenarios/paper/w7-comb.ron");
    let w6 = in_checkout("scenarios/paper/w6-repeated.ron");
    let cases: [(&str, PathBuf, [&str; 3], Env); 3] = [
        (
            "root",
            root(),
            [
                "scenarios/paper/w1-room.ron",
                "scenarios/paper/w7-comb.ron",
                "scenarios/paper/w6-repeated.ron",
            ],
            &[],
        ),
        ("absolute", elsewhere.clone(), [&w1, &w7, &w6], ODD_ENV),
        ("bundled", elsewhere.clone(), ["w1", "w7", "w6"], ODD_ENV),
    ];
    let mut first: Option<Outputs> = None;
    for (tag, cwd, worlds, env) in &cases {
        let [json, csv, svg, jsonl, trace_svg] = outputs(tag);
        let table = cornerbot_env(
            cwd,
            &[
                "sweep",
                worlds[0],
                worlds[1],
                "--sigma",
                "4,12",
                "--runs",
                "4",
                "--variant",
                "paper,printed-bpa",
                "-q",
                "--json",
                json.to_str().unwrap(),
                "--csv",
                csv.to_str().unwrap(),
                "--svg",
                svg.to_str().unwrap(),
            ],
            env,
        )
        .stdout;
        let summary = cornerbot_env(
            cwd,
            &[
                "trace",
                worlds[2],
                "--sigma",
                "8",
                "--seed",
                "3",
                "--json",
                jsonl.to_str().unwrap(),
                "--svg",
                trace_svg.to_str().unwrap(),
            ],
            env,
        )
        .stdout;
        let files: Vec<Vec<u8>> = outputs(tag).iter().map(|p| read(p)).collect();
        match &first {
            None => first = Some((files, table, summary)),
            Some((f, t, s)) => {
                for (i, name) in ["--json", "--csv", "--svg", "trace --json", "trace --svg"]
                    .iter()
                    .enumerate()
                {
                    same(&f[i], &files[i], &format!("{name} ({tag})"));
                }
                same(t, &table, &format!("the sweep's table ({tag})"));
                same(s, &summary, &format!("the trace's summary ({tag})"));
            }
        }
    }
    let (files, table, _) = first.unwrap();
    assert!(String::from_utf8_lossy(&table).contains("w7-comb"));
    assert!(String::from_utf8_lossy(&files[3]).lines().count() > 10);
}

#[test]
fn a_run_does_not_depend_on_the_environment_nor_its_results_on_the_working_directory() {
    let dir = fresh_dir("determinism_qa", "run-env");
    let out = dir.join("out");
    let out_arg = out.to_str().unwrap().to_owned();
    let names = ["result.json", "map.svg", "belief.svg", "run.mcap"];
    let run = |cwd: &Path, scenario: &str, env: Env| -> Vec<Vec<u8>> {
        cornerbot_env(cwd, &["run", scenario, "--out", &out_arg], env);
        names.iter().map(|n| read(&out.join(n))).collect()
    };
    let first = run(&root(), "w2-l-room", &[]);
    // The same command line in another environment: every file, the log included.
    let odd = run(&root(), "w2-l-room", ODD_ENV);
    for (i, n) in names.iter().enumerate() {
        same(&first[i], &odd[i], &format!("{n} in another environment"));
    }
    // From elsewhere, by absolute path: the log names the files as given and records the
    // command line, so only the results must be the same.
    let elsewhere = fresh_dir("determinism_qa", "run-env-cwd");
    let scenario = in_checkout("scenarios/physics/w2-l-room.ron");
    let o = cornerbot_env(
        &elsewhere,
        &["run", &scenario, "--out", &out_arg, "--json", "--no-log"],
        ODD_ENV,
    );
    for (i, n) in names[..3].iter().enumerate() {
        same(
            &first[i],
            &read(&out.join(n)),
            &format!("{n} from elsewhere"),
        );
    }
    same(&first[0], &o.stdout, "run --json against result.json");
    let v: serde_json::Value = serde_json::from_slice(&first[0]).unwrap();
    assert_eq!(v["scenario"], "w2-l-room");
}
