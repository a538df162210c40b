//! The pictures checked against the data they draw: belief curves end at the recorded Bel, every
//! series has a distinct legend entry, nothing is drawn off the canvas, grid cells say what the
//! table says.

mod common;

use std::collections::{BTreeMap, HashSet};
use std::path::PathBuf;

use common::{cornerbot, text};

fn tmp(name: &str) -> PathBuf {
    common::tmp_in("pictures_qa", name)
}

fn read(p: &std::path::Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Every start tag (`<name …>`) in the document, with its text content when it is a `<text>`.
fn tags(svg: &str) -> Vec<(String, Option<String>)> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find('<') {
        rest = &rest[i..];
        let end = rest.find('>').expect("tag ends");
        let tag = rest[..=end].to_string();
        rest = &rest[end + 1..];
        if tag.starts_with("</") {
            continue;
        }
        let content = tag
            .starts_with("<text")
            .then(|| rest[..rest.find('<').unwrap_or(rest.len())].to_string());
        out.push((tag, content));
    }
    out
}

fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    Some(&tag[i..i + tag[i..].find('"')?])
}

fn num(tag: &str, name: &str) -> Option<f64> {
    // `100%` and the like are no coordinates.
    attr(tag, name).and_then(|v| v.parse().ok())
}

fn points(tag: &str) -> Vec<(f64, f64)> {
    attr(tag, "points")
        .unwrap_or("")
        .split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

/// XML text back to plain text.
fn plain(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
}

/// Every shape and every text (its extent estimated from its length) lies inside the viewBox.
fn assert_within_view_box(svg: &str, what: &str) {
    let all = tags(svg);
    let root = &all[0].0;
    let vb: Vec<f64> = attr(root, "viewBox")
        .unwrap()
        .split(' ')
        .map(|v| v.parse().unwrap())
        .collect();
    let (w, h) = (vb[2], vb[3]);
    let default_font = num(root, "font-size").unwrap_or(12.0);
    let inside = |x: f64, y: f64, tag: &str| {
        assert!(
            (-0.5..=w + 0.5).contains(&x) && (-0.5..=h + 0.5).contains(&y),
            "{what}: ({x}, {y}) outside 0 0 {w} {h}: {tag}"
        );
    };
    for (tag, content) in &all[1..] {
        for (a, b) in [("x", "y"), ("x1", "y1"), ("x2", "y2"), ("cx", "cy")] {
            if let (Some(x), Some(y)) = (num(tag, a), num(tag, b)) {
                inside(x, y, tag);
            }
        }
        for (x, y) in points(tag) {
            inside(x, y, tag);
        }
        if tag.starts_with("<rect") {
            if let (Some(x), Some(y), Some(rw), Some(rh)) = (
                num(tag, "x"),
                num(tag, "y"),
                num(tag, "width"),
                num(tag, "height"),
            ) {
                inside(x + rw, y + rh, tag);
            }
        }
        if let Some(content) = content {
            if tag.contains("transform=") {
                continue; // the rotated axis label
            }
            let font = num(tag, "font-size").unwrap_or(default_font);
            let len = num(tag, "textLength")
                .unwrap_or(plain(content).chars().count() as f64 * 0.55 * font);
            let (x, y) = (num(tag, "x").unwrap(), num(tag, "y").unwrap());
            let (left, right) = match attr(tag, "text-anchor") {
                Some("middle") => (x - len / 2.0, x + len / 2.0),
                Some("end") => (x - len, x),
                _ => (x, x + len),
            };
            assert!(
                left >= -0.5 && right <= w + 0.5 && y - font >= -0.5 && y <= h + 0.5,
                "{what}: text {content:?} ({left:.0}..{right:.0}, y {y}) cut off by 0 0 {w} {h}"
            );
        }
    }
}

/// A belief chart's curves by legend name: (style, last point as Bel). The chart draws each
/// curve, then its legend entry.
fn curves(svg: &str) -> BTreeMap<String, ((String, String), f64)> {
    let all = tags(svg);
    let frame = all
        .iter()
        .find(|(t, _)| t.starts_with("<rect") && t.contains("fill=\"none\""))
        .map(|(t, _)| t.clone())
        .expect("plot frame");
    let (top, ph) = (num(&frame, "y").unwrap(), num(&frame, "height").unwrap());
    let mut out = BTreeMap::new();
    let mut last: Option<(String, String, f64)> = None;
    for (i, (tag, _)) in all.iter().enumerate() {
        let style = |t: &str| {
            (
                attr(t, "stroke").or(attr(t, "fill")).unwrap().to_string(),
                attr(t, "stroke-dasharray").unwrap_or("").to_string(),
            )
        };
        if tag.starts_with("<polyline") {
            let (s, d) = style(tag);
            last = Some((s, d, points(tag).last().unwrap().1));
        } else if tag.starts_with("<circle") {
            let (s, d) = style(tag);
            last = Some((s, d, num(tag, "cy").unwrap()));
        } else if tag.starts_with("<line") && attr(tag, "stroke-width") == Some("3") {
            let (colour, dash, y) = last.take().expect("a legend entry follows its curve");
            let name = all[i + 1].1.clone().expect("legend text");
            let key_style = style(tag);
            assert_eq!(
                key_style,
                (colour, dash),
                "legend entry {name} is drawn like its curve"
            );
            out.insert(plain(&name), (key_style, 1.0 - (y - top) / ph));
        }
    }
    out
}

/// Each hypothesis made → its last Bel, from a trace's JSON lines.
fn traced_bel(jsonl: &str) -> BTreeMap<String, f64> {
    let mut vertex_of = BTreeMap::new();
    let mut bel = BTreeMap::new();
    for line in jsonl.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        let e = &v["event"];
        match e["event"].as_str() {
            Some("hypothesis_made") => {
                vertex_of.insert(
                    e["hypothesis"].as_u64().unwrap(),
                    e["vertex"].as_u64().unwrap(),
                );
            }
            Some("belief") => {
                for h in e["hypotheses"].as_array().unwrap() {
                    bel.insert(
                        h["hypothesis"].as_u64().unwrap(),
                        h["bel"].as_f64().unwrap(),
                    );
                }
            }
            _ => {}
        }
    }
    vertex_of
        .iter()
        .map(|(h, v)| (format!("H{v} (v{v} = v0)"), bel[h]))
        .collect()
}

fn assert_styles_distinct(curves: &BTreeMap<String, ((String, String), f64)>) {
    let styles: HashSet<_> = curves.values().map(|(s, _)| s.clone()).collect();
    assert_eq!(
        styles.len(),
        curves.len(),
        "two curves look alike: {curves:?}"
    );
}

/// The β label lies inside the plot, clear of the legend to its right.
fn assert_beta_label_in_plot(svg: &str) {
    let all = tags(svg);
    let frame = &all
        .iter()
        .find(|(t, _)| t.starts_with("<rect") && t.contains("fill=\"none\""))
        .unwrap()
        .0;
    let right = num(frame, "x").unwrap() + num(frame, "width").unwrap();
    let (label, _) = all
        .iter()
        .find(|(_, c)| c.as_deref().is_some_and(|c| c.starts_with("β = ")))
        .expect("the β line is labelled");
    let x = num(label, "x").unwrap();
    assert!(
        x + 60.0 < right,
        "β label at x {x}, in the legend (plot ends at {right})"
    );
}

#[test]
fn trace_chart_has_a_curve_per_hypothesis_ending_at_its_bel() {
    // w7 makes more hypotheses than there are colours; w1 more than the default height holds
    // legend rows.
    for (world, seed, at_least) in [("w7", "3", 11), ("w1", "1", 30)] {
        let dir = tmp(&format!("trace-{world}"));
        let o = cornerbot(&[
            "trace",
            world,
            "--sigma",
            "16",
            "--seed",
            seed,
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o).1);
        let svg = read(&dir.join("belief.svg"));
        let jsonl = read(&dir.join("trace.jsonl"));
        let drawn = curves(&svg);
        let expected = traced_bel(&jsonl);
        assert!(
            expected.len() >= at_least,
            "{world}: {} hypotheses",
            expected.len()
        );
        assert_eq!(
            drawn.keys().collect::<Vec<_>>(),
            expected.keys().collect::<Vec<_>>(),
            "{world}: one curve and legend entry per hypothesis"
        );
        for (name, bel) in &expected {
            let end = drawn[name].1;
            assert!(
                (end - bel).abs() < 1e-3,
                "{world} {name}: curve ends at {end}, Bel {bel}"
            );
        }
        assert_styles_distinct(&drawn);
        // The β line and its label, and the axes' labels.
        assert!(svg.contains(">β = 0.99<") && svg.contains("stroke-dasharray=\"5,4\""));
        assert!(svg.contains(">measurement (vertex) number<") && svg.contains(">belief Bel({H})<"));
        assert_beta_label_in_plot(&svg);
        assert_within_view_box(&svg, &format!("trace {world} belief.svg"));
    }
}

#[test]
fn run_pictures_show_every_element_on_the_canvas() {
    let dir = tmp("run-w2");
    let o = cornerbot(&[
        "run",
        "w2-l-room",
        "--no-log",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    let result: serde_json::Value = serde_json::from_str(&read(&dir.join("result.json"))).unwrap();
    let map = read(&dir.join("map.svg"));
    let belief = read(&dir.join("belief.svg"));
    assert_within_view_box(&map, "map.svg");
    assert_within_view_box(&belief, "run belief.svg");

    // The accepted closure's curve ends at the Bel it was accepted with.
    let a = &result["accepted"];
    let v = a["vertex"].as_u64().expect("w2 closes");
    let drawn = curves(&belief);
    let end = drawn[&format!("H{v} (v{v} = v0)")].1;
    let bel = a["belief"].as_f64().unwrap();
    assert!((end - bel).abs() < 1e-3, "curve ends at {end}, Bel {bel}");
    assert_eq!(
        drawn.len() as u64,
        result["hypotheses_made"].as_u64().unwrap()
    );
    assert_styles_distinct(&drawn);
    assert_beta_label_in_plot(&belief);

    // The true trajectory and the accepted closure are told apart, and the legend draws each
    // series as the map does (the hypotheses dashed).
    let all = tags(&map);
    let truth = all
        .iter()
        .find(|(t, _)| t.starts_with("<polyline"))
        .map(|(t, _)| attr(t, "stroke").unwrap().to_string())
        .unwrap();
    let closure = all
        .iter()
        .find(|(t, _)| t.starts_with("<line") && attr(t, "stroke-width") == Some("4"))
        .map(|(t, _)| attr(t, "stroke").unwrap().to_string())
        .expect("the accepted closure is drawn");
    assert_ne!(
        truth, closure,
        "true trajectory drawn in the closure's colour"
    );
    for (label, dashed) in [
        ("true trajectory", false),
        ("hypothesis made (v_k = v_0)", true),
    ] {
        let i = all
            .iter()
            .position(|(_, c)| c.as_deref() == Some(label))
            .unwrap_or_else(|| panic!("legend names {label}"));
        assert_eq!(all[i - 1].0.contains("stroke-dasharray"), dashed, "{label}");
    }
    // A scale: metres.
    assert!(
        map.contains(" m (world coordinates in metres, y up)<"),
        "{map}"
    );
}

/// Every cell of a markdown table (not its first column), top to bottom, left to right, with the
/// bold and the "(x %)" of the totals taken off.
fn table_cells(md: &str) -> Vec<String> {
    md.lines()
        .filter(|l| l.starts_with('|') && !l.starts_with("|-") && !l.starts_with("|--"))
        .skip(1)
        .filter(|l| !l.contains("---"))
        .flat_map(|l| {
            l.trim_matches('|')
                .split('|')
                .skip(1)
                .map(|c| {
                    let c = c.trim().trim_matches('*');
                    c.split(" (").next().unwrap().to_string()
                })
                .collect::<Vec<_>>()
        })
        .collect()
}

#[test]
fn grid_pictures_say_what_the_tables_say_and_fit() {
    let svg_path = tmp("sweep.svg");
    let o = cornerbot(&[
        "sweep",
        "--sigma",
        "4,16",
        "--runs",
        "2",
        "-q",
        "--svg",
        svg_path.to_str().unwrap(),
    ]);
    let (md, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let svg = read(&svg_path);
    assert_within_view_box(&svg, "sweep grid");
    // The cells' counts, in the table's order (the per-row totals column is not in the grid).
    let texts: Vec<String> = tags(&svg)
        .into_iter()
        .filter_map(|(_, c)| c)
        .filter(|c| c.contains('/') && !c.contains(' '))
        .collect();
    let md_table = md.split("\n\n").nth(1).unwrap();
    assert!(md_table.contains("| w7-comb |"), "{md}");
    assert_eq!(texts, table_cells(md_table), "grid cells = table cells");

    let cmp = tmp("compare.svg");
    let o = cornerbot(&[
        "compare",
        "w2-l-room",
        "--noise",
        "ideal",
        "--runs",
        "1",
        "-q",
        "--svg",
        cmp.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    assert_within_view_box(&read(&cmp), "one-row compare grid");
}
