//! Found walking the idealised side as a researcher: a sweep's and a trace's JSON spell the n − 1
//! variants as the command line, the CSV and docs/trace-format.md do (`n-minus-1`, it was
//! `n-minus-one`), and a world path that exists but is no file (a device, a socket) is refused by
//! what it is, not as "no such file".

use cornerbot_testbed as testbed;
use std::path::{Path, PathBuf};

use testbed::ideal_run::RunLimits;
use testbed::sweep::{run_sweep, RStar, SweepConfig};
use testbed::trace::{trace_ideal, TraceSpec};
use testbed::{world_files, MapperParams, Variant};

fn paper_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper")
}

fn room() -> testbed::sweep::SweepWorld {
    let files = world_files::expand(&[PathBuf::from("w1")], &paper_dir()).unwrap();
    world_files::load(&files).unwrap().pop().unwrap()
}

#[test]
fn sweep_json_spells_variants_as_the_csv_and_the_command_line() {
    let variants = vec![
        Variant::NMinusOne,
        Variant::RenormalisedNMinusOne,
        Variant::PrintedBpaNMinusOne,
    ];
    let config = SweepConfig {
        sigmas: vec![8.0],
        runs: 1,
        variants: variants.clone(),
        ..SweepConfig::fig3(vec![room()])
    };
    let result = run_sweep(&config, &|| {}).unwrap();
    let json: serde_json::Value = serde_json::to_value(&result).unwrap();
    let names: Vec<&str> = variants.iter().map(|v| v.name()).collect();
    assert_eq!(
        names,
        [
            "n-minus-1",
            "renormalised-n-minus-1",
            "printed-bpa-n-minus-1"
        ]
    );
    assert_eq!(json["variants"], serde_json::json!(names));
    for (i, name) in names.iter().enumerate() {
        assert_eq!(json["cells"][i]["variant"], *name);
        assert_eq!(json["variant_totals"][i]["variant"], *name);
    }
    // Files written before the change (`…-n-minus-one`) still read, as the same result.
    let old = serde_json::to_string(&result)
        .unwrap()
        .replace("n-minus-1", "n-minus-one");
    let back: testbed::sweep::SweepResult = serde_json::from_str(&old).unwrap();
    assert_eq!(back, result);
}

#[test]
fn trace_header_spells_the_variant_as_documented() {
    let w = room();
    let trace = trace_ideal(&TraceSpec {
        world: &w.name,
        circuit: &w.circuit,
        sigma_percent: 8.0,
        turn_scale: 1.0,
        variant: Variant::PrintedBpaNMinusOne,
        base_params: MapperParams::default(),
        r_star: RStar::default(),
        seed: 3,
        limits: RunLimits { max_laps: 1 },
    })
    .unwrap();
    let mut buf = Vec::new();
    trace.write_jsonl(&mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    let header: serde_json::Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    assert_eq!(header["type"], "header");
    assert_eq!(header["variant"], "printed-bpa-n-minus-1");
}

fn expand_err(path: &Path) -> String {
    world_files::expand(&[path.to_path_buf()], &paper_dir())
        .unwrap_err()
        .to_string()
}

#[cfg(unix)]
#[test]
fn a_device_or_socket_is_refused_as_what_it_is() {
    // /dev/null exists: it was "no such file, and nothing of that name bundled".
    let e = expand_err(Path::new("/dev/null"));
    assert!(
        e.starts_with("/dev/null: a character device, not a regular file"),
        "{e}"
    );
    assert!(!e.contains("no such file"), "{e}");

    let dir = std::env::temp_dir().join(format!("idealwalk-qa-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    struct Gone(PathBuf);
    impl Drop for Gone {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
    let _gone = Gone(dir.clone());
    let socket = dir.join("w.ron");
    let _listener = std::os::unix::net::UnixListener::bind(&socket).unwrap();
    let e = expand_err(&socket);
    assert!(e.contains("w.ron: a socket, not a regular file"), "{e}");
    // A missing file is still looked up as a bundled name.
    let e = expand_err(&dir.join("missing.ron"));
    assert!(e.contains("no such file"), "{e}");
}
