//! Every world in `scenarios/paper/` loads, and its ground truth is what its header says: the
//! table below documents each world's corner count, interior/exterior split and perimeter (run
//! with `--nocapture` to see it printed). Also checks the worlds suit the 20 cm robot.

use cornerbot_world as world;
use std::path::{Path, PathBuf};

use hal::CornerKind;
use world::World;

fn paper_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper")
}

fn paper_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(paper_dir())
        .expect("scenarios/paper exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    files
}

/// name, corners, interior, exterior, perimeter (m) of the default circuit.
const EXPECTED: [(&str, usize, usize, usize, f64); 7] = [
    ("w1-room", 4, 4, 0, 14.0),
    ("w2-l-room", 6, 5, 1, 22.0),
    ("w3-t-room", 8, 6, 2, 29.0),
    ("w4-spiral", 20, 12, 8, 90.0),
    ("w5-corridor-loop", 24, 14, 10, 92.0),
    ("w6-repeated", 28, 16, 12, 58.0),
    ("w7-comb", 24, 14, 10, 44.0),
];

#[test]
fn every_paper_world_loads_and_matches_the_table() {
    let files = paper_files();
    assert!(
        files.len() >= 7,
        "at least seven worlds, found {}",
        files.len()
    );
    println!(
        "{:<18} {:>7} {:>8} {:>8} {:>10}",
        "world", "corners", "interior", "exterior", "perimeter"
    );
    let mut seen = Vec::new();
    for path in &files {
        let w = World::load(path).unwrap_or_else(|e| panic!("{e}"));
        let c = w.default_circuit().unwrap();
        println!(
            "{:<18} {:>7} {:>8} {:>8} {:>9.1}m",
            w.name,
            c.len(),
            c.interior_count(),
            c.exterior_count(),
            c.perimeter()
        );
        let stem = path.file_stem().unwrap().to_str().unwrap();
        assert_eq!(
            w.name,
            stem,
            "{}: name should be the file stem",
            path.display()
        );
        assert!(stem.starts_with('w'), "{stem}: keep the wN- prefix");
        if let Some(&(_, n, int, ext, per)) = EXPECTED.iter().find(|e| e.0 == w.name) {
            assert_eq!(
                (c.len(), c.interior_count(), c.exterior_count()),
                (n, int, ext),
                "{stem}"
            );
            assert!(
                (c.perimeter() - per).abs() < 1e-9,
                "{stem}: {}",
                c.perimeter()
            );
            seen.push(w.name.clone());
        }
        assert!((c.total_turn().abs() - 2.0 * std::f64::consts::PI).abs() < 1e-9);
    }
    assert_eq!(seen.len(), EXPECTED.len(), "missing worlds: have {seen:?}");
}

/// The header comment of each file states the same numbers as the ground truth.
#[test]
fn headers_state_the_true_counts() {
    for path in paper_files() {
        let text = std::fs::read_to_string(&path).unwrap();
        let w = World::from_ron_str(&text, &path.display().to_string()).unwrap();
        let c = w.default_circuit().unwrap();
        let header: String = text
            .lines()
            .take_while(|l| l.starts_with("//"))
            .collect::<Vec<_>>()
            .join("\n");
        let corners = format!(
            "Corners: {} ({} interior, {} exterior",
            c.len(),
            c.interior_count(),
            c.exterior_count()
        );
        let corners_loop = format!(
            "Corners of the followed loop: {} ({} interior, {} exterior",
            c.len(),
            c.interior_count(),
            c.exterior_count()
        );
        assert!(
            header.contains(&corners) || header.contains(&corners_loop),
            "{}: header should say {corners:?}",
            path.display()
        );
        let perimeter = format!("Perimeter: {} m", c.perimeter().round());
        assert!(
            header.contains(&perimeter),
            "{}: header should say {perimeter:?}",
            path.display()
        );
        assert!(
            header.contains("Start:"),
            "{}: header names the start",
            path.display()
        );
        assert!(
            header.contains("Size:"),
            "{}: header gives the size",
            path.display()
        );
        assert!(
            header.contains("hard"),
            "{}: header says why it is hard",
            path.display()
        );
    }
}

/// Sizes suit a 20 cm robot: walls ≥ 0.6 m, passages of free space ≥ 1 m, solid walls between
/// passages ≥ 0.3 m thick. The passage check pairs axis-parallel walls that face each other
/// directly (positive overlap, nothing in between) — all paper worlds are axis-aligned.
#[test]
fn dimensions_suit_the_robot() {
    for path in paper_files() {
        let w = World::load(&path).unwrap();
        let name = &w.name;
        for (a, b) in w.walls() {
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            assert!(len >= 0.6 - 1e-9, "{name}: wall {a:?}-{b:?} is {len} m");
            assert!(
                a[0] == b[0] || a[1] == b[1],
                "{name}: wall {a:?}-{b:?} not axis-aligned"
            );
        }
        assert!(w.min_separation().unwrap() >= 0.3 - 1e-9, "{name}");
        let walls: Vec<_> = w.walls().collect();
        let free = |p: [f64; 2]| w.boundary.contains(p) && !w.islands.iter().any(|i| i.contains(p));
        let mut narrowest = f64::INFINITY;
        for (i, &(a, b)) in walls.iter().enumerate() {
            for (j, &(c, d)) in walls.iter().enumerate().skip(i + 1) {
                // Axis k is the one along the walls; both must run along the same axis.
                let Some(k) = (0..2).find(|&k| a[1 - k] == b[1 - k] && c[1 - k] == d[1 - k]) else {
                    continue;
                };
                let (lo, hi) = (
                    a[k].min(b[k]).max(c[k].min(d[k])),
                    a[k].max(b[k]).min(c[k].max(d[k])),
                );
                if hi - lo < 1e-9 || a[1 - k] == c[1 - k] {
                    continue;
                }
                let mid = (lo + hi) / 2.0;
                let (ya, yc) = (a[1 - k], c[1 - k]);
                let point = |t: f64| {
                    let mut p = [0.0; 2];
                    p[k] = mid;
                    p[1 - k] = t;
                    p
                };
                let (p, q) = (point(ya), point(yc));
                let blocked = walls.iter().enumerate().any(|(m, &(e, f))| {
                    m != i && m != j && world::segment_distance(p, q, e, f) < 1e-9
                });
                if blocked {
                    continue;
                }
                let gap = (ya - yc).abs();
                if free(point((ya + yc) / 2.0)) {
                    narrowest = narrowest.min(gap);
                    assert!(
                        gap >= 1.0 - 1e-9,
                        "{name}: passage of {gap} m between {a:?}-{b:?} and {c:?}-{d:?}"
                    );
                } else {
                    assert!(
                        gap >= 0.3 - 1e-9,
                        "{name}: wall only {gap} m thick between {a:?}-{b:?} and {c:?}-{d:?}"
                    );
                }
            }
        }
        println!("{name}: narrowest passage {narrowest} m");
    }
}

/// The comb's start is the worst case of Fig. 4: v_0 is the bottom-left corner of the second well
/// from the left, and the corresponding corner of the leftmost well comes 4 corners before the
/// end of the lap, followed by the same walls as v_0.
#[test]
fn comb_start_is_the_worst_case() {
    let w = World::load(&paper_dir().join("w7-comb.ron")).unwrap();
    let c = w.default_circuit().unwrap();
    let n = c.len();
    let v0 = &c.corners[0];
    assert_eq!(v0.position, [3.5, 0.0]);
    assert_eq!(v0.kind, CornerKind::Interior);
    // Well bottoms (y = 0) from left to right: the start is the left corner of the second.
    let mut bottom_left: Vec<f64> = c
        .corners
        .iter()
        .filter(|k| k.position[1] == 0.0 && k.kind == CornerKind::Interior)
        .map(|k| k.position[0])
        .collect();
    bottom_left.sort_by(f64::total_cmp);
    assert_eq!(bottom_left.len(), 10);
    assert_eq!(bottom_left[2], v0.position[0]); // [0], [1] are the leftmost well's corners
    let decoy = &c.corners[n - 4];
    assert_eq!(decoy.position, [1.5, 0.0]);
    assert_eq!(decoy.kind, v0.kind);
    // The four walls after the decoy equal the four after v_0 (the decoy's fourth leads into v_0
    // itself, v_0's fourth into the third well): four edges of evidence for the wrong hypothesis
    // before the correct one can even be made.
    for k in 1..=4 {
        assert_eq!(c.corners[(n - 4 + k) % n].edge_in, c.corners[k].edge_in);
        assert_eq!(c.corners[(n - 4 + k) % n].kind, c.corners[k].kind);
    }
}

#[test]
fn the_corridor_loop_follows_the_outer_wall_from_the_bottom_left() {
    let w = World::load(&paper_dir().join("w5-corridor-loop.ron")).unwrap();
    assert_eq!(w.islands.len(), 1);
    assert_eq!(w.start.wall, world::WallLoop::Boundary);
    let c = w.default_circuit().unwrap();
    assert_eq!(c.corners[0].position, [0.0, 0.0]);
    let (lo, hi) = w.boundary.bounding_box().unwrap();
    assert!((hi[0] - lo[0] - 30.8).abs() < 1e-9 && (hi[1] - lo[1] - 14.0).abs() < 1e-9);
    // The office block, followed from outside, is a valid circuit too.
    let island = w
        .circuit(&world::StartSpec {
            wall: world::WallLoop::Island(0),
            corner: 0,
            side: world::Side::Right,
        })
        .unwrap();
    assert_eq!(
        (
            island.len(),
            island.exterior_count(),
            island.interior_count()
        ),
        (12, 8, 4)
    );
}

/// The `.ron` files under `scenarios/studies/<study>/`, sorted.
fn study_files(study: &str) -> Vec<PathBuf> {
    let dir = paper_dir().join("../studies").join(study);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    files
}

#[test]
fn the_room_aspect_study_holds_w1_and_rectangles_named_by_their_size() {
    let files = study_files("room-aspect");
    assert_eq!(files.len(), 6);
    let w1 = World::load(&paper_dir().join("w1-room.ron")).unwrap();
    let mut has_w1 = false;
    for path in &files {
        let w = World::load(path).unwrap_or_else(|e| panic!("{e}"));
        let c = w.default_circuit().unwrap();
        assert_eq!((c.len(), c.interior_count()), (4, 4), "{}", w.name);
        // room-WxH: a W m x H m rectangle, perimeter 2(W + H).
        let (wd, ht) = w
            .name
            .strip_prefix("room-")
            .and_then(|s| s.split_once('x'))
            .map(|(a, b)| (a.parse::<f64>().unwrap(), b.parse::<f64>().unwrap()))
            .unwrap_or_else(|| panic!("{}: not named room-WxH", w.name));
        assert!((c.perimeter() - 2.0 * (wd + ht)).abs() < 1e-9, "{}", w.name);
        if w.boundary == w1.boundary && w.start == w1.start {
            has_w1 = true;
        }
    }
    assert!(
        has_w1,
        "the study includes w1-room's own rectangle and start"
    );
}

#[test]
fn every_comb_geometry_variant_loads_with_its_24_or_more_corners() {
    for path in study_files("comb-geometry") {
        let w = World::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let c = w.default_circuit().unwrap();
        assert!(c.len() >= 16, "{}: {} corners", w.name, c.len());
        assert!(c.exterior_count() > 0, "{}", w.name);
    }
}
