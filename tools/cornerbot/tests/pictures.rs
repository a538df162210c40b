//! `--svg FILE`: the tables of `sweep`, `sweep --physics`, `compare` and `merge` drawn as
//! pictures; the merged picture is the unsharded one, byte for byte.

mod common;

use common::{cornerbot, text, tmp_in};

fn ok(args: &[&str]) -> (String, String) {
    let o = cornerbot(args);
    let (out, err) = text(&o);
    assert!(o.status.success(), "cornerbot {args:?}: {err}");
    (out, err)
}

fn svg_of(path: &std::path::Path) -> String {
    let svg = std::fs::read_to_string(path).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.ends_with("</svg>\n"),
        "{svg}"
    );
    svg
}

#[test]
fn an_idealised_sweep_draws_one_grid_per_variant_and_merge_draws_the_same() {
    let whole = tmp_in("pictures", "whole.svg");
    let base = [
        "sweep",
        "w1",
        "w7-comb",
        "--sigma",
        "4,8",
        "--runs",
        "3",
        "--variant",
        "paper,printed-bpa",
        "-q",
    ];
    let (_, err) = ok(&[&base[..], &["--svg", whole.to_str().unwrap()]].concat());
    assert!(err.contains("wrote"), "{err}");
    let svg = svg_of(&whole);
    for text in [
        "variant paper",
        "variant printed-bpa",
        "w1-room",
        "w7-comb",
        "σ%",
    ] {
        assert!(svg.contains(text), "{text} missing");
    }

    let parts: Vec<String> = (0..2)
        .map(|k| {
            let part = tmp_in("pictures", &format!("part-{k}.json"));
            let part = part.to_str().unwrap().to_string();
            let shard = format!("{k}/2");
            ok(&[&base[..], &["--shard", &shard, "--json", &part]].concat());
            part
        })
        .collect();
    let merged = tmp_in("pictures", "merged.svg");
    ok(&[
        "merge",
        &parts[1],
        &parts[0],
        "--svg",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(
        svg_of(&merged),
        svg,
        "merged picture differs from the unsharded one"
    );
}

#[test]
fn physics_sweeps_and_comparisons_draw_their_tables() {
    let phys = tmp_in("pictures", "physics.svg");
    ok(&[
        "sweep",
        "--physics",
        "w1",
        "--noise",
        "ideal",
        "--runs",
        "1",
        "-q",
        "--svg",
        phys.to_str().unwrap(),
    ]);
    let svg = svg_of(&phys);
    assert!(svg.contains("w1-room") && svg.contains(">ideal<"), "{svg}");

    let cmp = tmp_in("pictures", "compare.svg");
    ok(&[
        "compare",
        "w1",
        "--noise",
        "ideal",
        "--runs",
        "1",
        "-q",
        "--svg",
        cmp.to_str().unwrap(),
    ]);
    assert!(svg_of(&cmp).contains("w1-room"));
}

#[test]
fn a_shard_or_standard_output_is_refused_before_any_work() {
    let svg = tmp_in("pictures", "shard.svg");
    let part = tmp_in("pictures", "refused-part.json");
    let o = cornerbot(&[
        "sweep",
        "--runs",
        "1",
        "--shard",
        "0/2",
        "--json",
        part.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(err.contains("merge --svg"), "{err}");
    assert!(!svg.exists() && !part.exists());

    let o = cornerbot(&["sweep", "--runs", "1", "--svg", "-"]);
    let (_, err) = text(&o);
    assert!(!o.status.success());
    assert!(err.contains("--svg: give a file name"), "{err}");
}
