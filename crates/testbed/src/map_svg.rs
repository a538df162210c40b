//! The map of a run as SVG (`map.svg`): the true walls, the true and the odometry trajectories, the
//! topological map (its vertices — filled circles interior, open squares exterior, numbered —
//! joined in order by its edges), every loop-closing hypothesis made (dashed, v_k to v_0) and the
//! accepted closure (bold), with a legend and a scale bar. World
//! coordinates in metres, y up; deterministic text output.
//!
//! A polyline is simplified in picture coordinates before it is drawn ([`simplify`]): points
//! within a quarter pixel of the line through their neighbours are left out, and a longer line
//! (a run of hours) is simplified more coarsely until it has at most [`MAX_LINE_POINTS`], so the
//! picture of a 10-hour run stays a few hundred kilobytes. The data drawn is not changed:
//! `result.json` and the log keep every sample. Likewise, a map of more than
//! [`LABEL_ALL_LIMIT`] vertices (a long run's hundreds of laps) numbers only the vertices that
//! matter — v_0, those of the hypotheses and of the accepted closure, and the last — so the labels
//! do not cover the map; every vertex is still drawn.

use std::fmt::Write as _;

use hal::CornerKind;
use world::World;

use crate::plot::escape;

/// A vertex of the topological map, placed in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapVertex {
    /// Vertex index (v_0 = 0).
    pub index: u32,
    /// Corner type.
    pub kind: CornerKind,
    /// Position in world coordinates, metres.
    pub position: [f64; 2],
}

/// Everything drawn.
#[derive(Clone, Debug, Default)]
pub struct MapPicture<'a> {
    /// Title.
    pub title: String,
    /// The world (true walls); `None` draws no walls.
    pub world: Option<&'a World>,
    /// True trajectory, world coordinates.
    pub truth: Vec<[f64; 2]>,
    /// Odometry trajectory, world coordinates.
    pub odometry: Vec<[f64; 2]>,
    /// Topological map vertices in the order they were made (joined by the map's edges).
    pub vertices: Vec<MapVertex>,
    /// Hypotheses made: (v_k, v_0) vertex indices.
    pub hypotheses: Vec<(u32, u32)>,
    /// The accepted closure, (v_k, v_0), and whether it is correct.
    pub accepted: Option<((u32, u32), bool)>,
}

const SIZE: f64 = 800.0;
const MARGIN: f64 = 40.0;
const LEGEND: f64 = 118.0;
/// Narrowest picture: room for the legend's longest line and the title.
const MIN_WIDTH: f64 = 480.0;
/// The true trajectory's colour: not the accepted closure's green, which it would be taken for.
const TRUTH: &str = "#9467bd";
/// Most vertices a map numbers every one of (see the module docs).
pub const LABEL_ALL_LIMIT: usize = 100;
/// Most points one polyline of the picture is drawn with (see the module docs).
pub const MAX_LINE_POINTS: usize = 5000;
/// Largest distance, picture pixels, of a left-out point from the simplified line when the line
/// fits [`MAX_LINE_POINTS`] at that: invisible.
const SIMPLIFY_PX: f64 = 0.25;

impl MapPicture<'_> {
    /// Render as a standalone SVG document.
    #[must_use]
    pub fn to_svg(&self) -> String {
        let mut pts: Vec<[f64; 2]> = Vec::new();
        if let Some(w) = self.world {
            pts.extend(w.boundary.vertices.iter().copied());
            for i in &w.islands {
                pts.extend(i.vertices.iter().copied());
            }
        }
        pts.extend(self.truth.iter().copied());
        pts.extend(self.odometry.iter().copied());
        pts.extend(self.vertices.iter().map(|v| v.position));
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in pts.iter().filter(|p| p[0].is_finite() && p[1].is_finite()) {
            x0 = x0.min(p[0]);
            y0 = y0.min(p[1]);
            x1 = x1.max(p[0]);
            y1 = y1.max(p[1]);
        }
        if x0 > x1 {
            (x0, y0, x1, y1) = (0.0, 0.0, 1.0, 1.0);
        }
        let span = (x1 - x0).max(y1 - y0).max(1e-6);
        let scale = (SIZE - 2.0 * MARGIN) / span;
        let width = ((x1 - x0) * scale + 2.0 * MARGIN).max(MIN_WIDTH);
        let height = (y1 - y0) * scale + 2.0 * MARGIN + LEGEND;
        let sx = |x: f64| MARGIN + (x - x0) * scale;
        let sy = |y: f64| MARGIN + (y1 - y) * scale;
        let pos = |i: u32| {
            self.vertices
                .iter()
                .find(|v| v.index == i)
                .map(|v| v.position)
        };

        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.1} {height:.1}" font-family="sans-serif" font-size="11">"#
        );
        let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{MARGIN}" y="22" font-size="14">{}</text>"#,
            escape(&self.title)
        );
        if let Some(w) = self.world {
            for poly in std::iter::once(&w.boundary).chain(&w.islands) {
                let p: Vec<String> = poly
                    .vertices
                    .iter()
                    .map(|v| format!("{:.1},{:.1}", sx(v[0]), sy(v[1])))
                    .collect();
                let _ = writeln!(
                    s,
                    r##"<polygon points="{}" fill="#f4f4f4" stroke="black" stroke-width="3"/>"##,
                    p.join(" ")
                );
            }
        }
        let line = |s: &mut String, pts: &[[f64; 2]], colour: &str, width: f64| {
            if pts.len() < 2 {
                return;
            }
            let screen: Vec<[f64; 2]> = pts.iter().map(|v| [sx(v[0]), sy(v[1])]).collect();
            let p: Vec<String> = simplify(&screen, SIMPLIFY_PX, MAX_LINE_POINTS)
                .iter()
                .map(|v| format!("{:.1},{:.1}", v[0], v[1]))
                .collect();
            let _ = writeln!(
                s,
                r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="{width}"/>"#,
                p.join(" ")
            );
        };
        line(&mut s, &self.truth, TRUTH, 1.5);
        line(&mut s, &self.odometry, "#9ecae1", 1.0);
        let chain: Vec<[f64; 2]> = self.vertices.iter().map(|v| v.position).collect();
        line(&mut s, &chain, "#1f77b4", 1.5);
        for &(k, v0) in &self.hypotheses {
            if let (Some(a), Some(b)) = (pos(k), pos(v0)) {
                let _ = writeln!(
                    s,
                    r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#ff7f0e" stroke-width="1.5" stroke-dasharray="6,4"/>"##,
                    sx(a[0]),
                    sy(a[1]),
                    sx(b[0]),
                    sy(b[1])
                );
            }
        }
        if let Some(((k, v0), correct)) = self.accepted {
            if let (Some(a), Some(b)) = (pos(k), pos(v0)) {
                let colour = if correct { "#2ca02c" } else { "#d62728" };
                let _ = writeln!(
                    s,
                    r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{colour}" stroke-width="4"/>"#,
                    sx(a[0]),
                    sy(a[1]),
                    sx(b[0]),
                    sy(b[1])
                );
            }
        }
        let labelled = |i: u32| {
            self.vertices.len() <= LABEL_ALL_LIMIT
                || i == 0
                || self.vertices.last().is_some_and(|v| v.index == i)
                || self.hypotheses.iter().any(|&(k, v0)| k == i || v0 == i)
                || self.accepted.is_some_and(|((k, v0), _)| k == i || v0 == i)
        };
        for v in &self.vertices {
            let (x, y) = (sx(v.position[0]), sy(v.position[1]));
            match v.kind {
                CornerKind::Interior => {
                    let _ = writeln!(
                        s,
                        r##"<circle cx="{x:.1}" cy="{y:.1}" r="4" fill="#1f77b4"/>"##
                    );
                }
                CornerKind::Exterior => {
                    let _ = writeln!(
                        s,
                        r##"<rect x="{:.1}" y="{:.1}" width="8" height="8" fill="white" stroke="#1f77b4" stroke-width="2"/>"##,
                        x - 4.0,
                        y - 4.0
                    );
                }
            }
            if labelled(v.index) {
                let _ = writeln!(
                    s,
                    r##"<text x="{:.1}" y="{:.1}" fill="#333">v{}</text>"##,
                    x + 5.0,
                    y - 5.0,
                    v.index
                );
            }
        }
        // Legend.
        let ly = height - LEGEND + 20.0;
        // (colour, width, dash pattern, label), drawn as the picture draws them.
        let items: [(&str, f64, &str, &str); 6] = [
            (TRUTH, 1.5, "", "true trajectory"),
            ("#9ecae1", 1.5, "", "odometry trajectory (dead reckoning)"),
            (
                "#1f77b4",
                1.5,
                "",
                "topological map: vertices (● interior, □ exterior) and edges",
            ),
            ("#ff7f0e", 1.5, "6,4", "hypothesis made (v_k = v_0)"),
            (
                "#2ca02c",
                4.0,
                "",
                "accepted closure (green: correct, red: false alarm)",
            ),
            ("black", 3.0, "", "true walls"),
        ];
        for (i, (colour, w, dash, label)) in items.iter().enumerate() {
            let y = ly + 14.0 * i as f64;
            let dash = if dash.is_empty() {
                String::new()
            } else {
                format!(r#" stroke-dasharray="{dash}""#)
            };
            let _ = writeln!(
                s,
                r#"<line x1="{MARGIN}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="{colour}" stroke-width="{w}"{dash}/><text x="{:.1}" y="{:.1}">{}</text>"#,
                MARGIN + 20.0,
                MARGIN + 26.0,
                y + 4.0,
                escape(label)
            );
        }
        // Scale bar: a round length near a fifth of the map's span, in metres.
        let bar = nice_length(span / 5.0);
        let y = ly + 14.0 * items.len() as f64;
        let _ = writeln!(
            s,
            r#"<path d="M{MARGIN},{:.1} v4 h{:.1} v-4" fill="none" stroke="black" stroke-width="1.5"/><text x="{:.1}" y="{:.1}">{} m (world coordinates in metres, y up)</text>"#,
            y - 2.0,
            bar * scale,
            MARGIN + bar * scale + 6.0,
            y + 4.0,
            fmt_length(bar)
        );
        s.push_str("</svg>\n");
        s
    }
}

/// `pts` without the points that lie within `tolerance` of the line through the points kept
/// around them (Douglas–Peucker), the tolerance doubled until at most `max_points` are left
/// (`max_points` ≥ 2). The first and last points are always kept; non-finite points are left out.
#[must_use]
pub fn simplify(pts: &[[f64; 2]], tolerance: f64, max_points: usize) -> Vec<[f64; 2]> {
    let pts: Vec<[f64; 2]> = pts
        .iter()
        .copied()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .collect();
    let max_points = max_points.max(2);
    if pts.len() <= 2 {
        return pts;
    }
    let mut tolerance = if tolerance > 0.0 { tolerance } else { 1e-9 };
    loop {
        let keep = douglas_peucker(&pts, tolerance);
        if keep.iter().filter(|k| **k).count() <= max_points {
            return pts
                .iter()
                .zip(&keep)
                .filter_map(|(p, k)| k.then_some(*p))
                .collect();
        }
        tolerance *= 2.0;
    }
}

/// Which points Douglas–Peucker keeps at `tolerance` (iterative: a long line needs no deep stack).
fn douglas_peucker(pts: &[[f64; 2]], tolerance: f64) -> Vec<bool> {
    let mut keep = vec![false; pts.len()];
    keep[0] = true;
    keep[pts.len() - 1] = true;
    let mut stack = vec![(0, pts.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        if b <= a + 1 {
            continue;
        }
        let (p, q) = (pts[a], pts[b]);
        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
        let len = dx.hypot(dy);
        let dist = |r: [f64; 2]| {
            if len > 0.0 {
                ((r[0] - p[0]) * dy - (r[1] - p[1]) * dx).abs() / len
            } else {
                (r[0] - p[0]).hypot(r[1] - p[1])
            }
        };
        let (i, d) = (a + 1..b)
            .map(|i| (i, dist(pts[i])))
            .fold((a + 1, -1.0), |best, x| if x.1 > best.1 { x } else { best });
        if d > tolerance {
            keep[i] = true;
            stack.push((a, i));
            stack.push((i, b));
        }
    }
    keep
}

/// The largest 1, 2 or 5 × 10^k not above `x` (x > 0).
fn nice_length(x: f64) -> f64 {
    let mag = 10f64.powf(x.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|l| *l <= x)
        .unwrap_or(mag)
}

fn fmt_length(l: f64) -> String {
    if l.fract() == 0.0 {
        format!("{l:.0}")
    } else {
        format!("{}", (l * 1e6).round() / 1e6)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_map_numbers_only_the_vertices_that_matter() {
        let vertices = |n: u32| -> Vec<MapVertex> {
            (0..n)
                .map(|i| MapVertex {
                    index: i,
                    kind: CornerKind::Interior,
                    position: [f64::from(i % 4), f64::from(i / 4)],
                })
                .collect()
        };
        let labels = |svg: &str| -> Vec<String> {
            svg.lines()
                .filter(|l| l.contains("fill=\"#333\">v"))
                .map(|l| {
                    l.rsplit('>')
                        .nth(1)
                        .unwrap()
                        .trim_end_matches("</text")
                        .to_owned()
                })
                .collect()
        };
        let short = MapPicture {
            vertices: vertices(LABEL_ALL_LIMIT as u32),
            ..MapPicture::default()
        };
        assert_eq!(labels(&short.to_svg()).len(), LABEL_ALL_LIMIT);
        let long = MapPicture {
            vertices: vertices(1000),
            hypotheses: vec![(4, 0), (8, 0)],
            accepted: Some(((12, 0), true)),
            ..MapPicture::default()
        };
        let svg = long.to_svg();
        assert_eq!(labels(&svg), ["v0", "v4", "v8", "v12", "v999"]);
        // Every vertex is still drawn.
        assert_eq!(svg.matches("<circle").count(), 1000);
    }

    #[test]
    fn draws_every_element() {
        let world = World::from_ron_str(
            "World(name: \"t\", description: \"\", boundary: [(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0)])",
            "t.ron",
        )
        .unwrap();
        let pic = MapPicture {
            title: "a <run>".into(),
            world: Some(&world),
            truth: vec![[0.2, 0.2], [3.8, 0.2]],
            odometry: vec![[0.2, 0.2], [3.7, 0.3]],
            vertices: vec![
                MapVertex {
                    index: 0,
                    kind: CornerKind::Interior,
                    position: [0.2, 0.2],
                },
                MapVertex {
                    index: 1,
                    kind: CornerKind::Exterior,
                    position: [3.7, 0.3],
                },
            ],
            hypotheses: vec![(1, 0)],
            accepted: Some(((1, 0), false)),
        };
        let svg = pic.to_svg();
        assert!(svg.contains("a &lt;run&gt;"));
        assert_eq!(svg.matches("<polygon").count(), 1);
        // True and odometry trajectories, and the map's chain of edges.
        assert_eq!(svg.matches("<polyline").count(), 3);
        assert!(svg.contains("stroke-dasharray=\"6,4\""));
        assert!(svg.contains("#d62728"), "a false alarm is drawn red");
        assert!(svg.contains(">v1<"));
        assert_eq!(svg, pic.to_svg());
    }
}
