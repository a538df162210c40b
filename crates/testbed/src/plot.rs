//! A small SVG line-chart writer, enough for belief curves (Fig. 5's inset): named series of
//! (x, y) points, fixed axes, ticks, a legend and dashed reference lines. Plain text, no
//! dependencies, deterministic output (fixed number formatting).

use std::fmt::Write as _;

/// One named curve.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Points in data coordinates, in drawing order.
    pub points: Vec<(f64, f64)>,
}

/// A line chart.
#[derive(Clone, Debug)]
pub struct LineChart {
    /// Title above the plot.
    pub title: String,
    /// X-axis label.
    pub x_label: String,
    /// Y-axis label.
    pub y_label: String,
    /// X range (min, max).
    pub x_range: (f64, f64),
    /// Y range (min, max).
    pub y_range: (f64, f64),
    /// The curves.
    pub series: Vec<Series>,
    /// Horizontal reference lines (y, label), drawn dashed.
    pub reference_lines: Vec<(f64, String)>,
}

const W: f64 = 720.0;
/// Height of the chart; it grows when the legend needs more room (one row per series).
const H: f64 = 420.0;
/// Height of one legend row.
const LEGEND_ROW: f64 = 18.0;
const LEFT: f64 = 64.0;
const RIGHT: f64 = 170.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 52.0;
const COLOURS: [&str; 10] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];
/// Dash patterns for each round of the colours, so the first 40 curves all look different.
const DASHES: [&str; 4] = ["", "8,4", "2,3", "8,3,2,3"];

/// The stroke of series `i`: its colour and, from the eleventh series on, a dash pattern.
fn style(i: usize) -> (&'static str, String) {
    let colour = COLOURS[i % COLOURS.len()];
    let dash = DASHES[(i / COLOURS.len()) % DASHES.len()];
    if dash.is_empty() {
        (colour, String::new())
    } else {
        (colour, format!(r#" stroke-dasharray="{dash}""#))
    }
}

impl LineChart {
    /// Render as a standalone SVG document.
    #[must_use]
    pub fn to_svg(&self) -> String {
        let (x0, x1) = widen(self.x_range);
        let (y0, y1) = widen(self.y_range);
        let pw = W - LEFT - RIGHT;
        let ph = H - TOP - BOTTOM;
        // Every legend row stays on the canvas: a long legend makes the chart taller.
        let h = H.max(TOP + LEGEND_ROW * self.series.len() as f64 + 8.0);
        let sx = |x: f64| LEFT + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| TOP + (1.0 - (y - y0) / (y1 - y0)) * ph;

        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{h}" viewBox="0 0 {W} {h}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(s, r#"<rect width="{W}" height="{h}" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="22" font-size="15" text-anchor="middle">{}</text>"#,
            LEFT + pw / 2.0,
            escape(&self.title)
        );
        // Axes and ticks.
        let _ = writeln!(
            s,
            r#"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
        );
        for t in ticks(x0, x1) {
            let x = sx(t);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
                TOP,
                TOP + ph,
                TOP + ph + 16.0,
                fmt_tick(t)
            );
        }
        for t in ticks(y0, y1) {
            let y = sy(t);
            let _ = writeln!(
                s,
                r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
                LEFT + pw,
                LEFT - 6.0,
                y + 4.0,
                fmt_tick(t)
            );
        }
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            LEFT + pw / 2.0,
            H - 14.0,
            escape(&self.x_label)
        );
        let _ = writeln!(
            s,
            r#"<text x="16" y="{:.1}" text-anchor="middle" transform="rotate(-90 16 {:.1})">{}</text>"#,
            TOP + ph / 2.0,
            TOP + ph / 2.0,
            escape(&self.y_label)
        );
        for (y, label) in &self.reference_lines {
            let yy = sy(*y);
            // The label goes inside the plot, at its left end (the legend holds the right
            // margin), below the line unless that would leave the plot.
            let ty = if yy + 14.0 <= TOP + ph {
                yy + 14.0
            } else {
                yy - 4.0
            };
            let _ = writeln!(
                s,
                r##"<line x1="{LEFT}" y1="{yy:.1}" x2="{:.1}" y2="{yy:.1}" stroke="#555" stroke-dasharray="5,4"/><text x="{:.1}" y="{ty:.1}" fill="#555">{}</text>"##,
                LEFT + pw,
                LEFT + 6.0,
                escape(label)
            );
        }
        // Curves and legend.
        for (i, series) in self.series.iter().enumerate() {
            let (colour, dash) = style(i);
            let pts: Vec<String> = series
                .points
                .iter()
                .map(|&(x, y)| format!("{:.1},{:.1}", sx(x), sy(y)))
                .collect();
            if pts.len() == 1 {
                // A lone point of a dashed series is an open dashed ring, so it is not taken
                // for the filled dot of the series with the same colour.
                let marker = if dash.is_empty() {
                    format!(r#"r="3" fill="{colour}""#)
                } else {
                    format!(r#"r="4" fill="white" stroke="{colour}" stroke-width="1.5"{dash}"#)
                };
                let _ = writeln!(
                    s,
                    r#"<circle cx="{}" {marker}/>"#,
                    pts[0].replace(',', "\" cy=\"")
                );
            } else if !pts.is_empty() {
                let _ = writeln!(
                    s,
                    r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="2"{dash}/>"#,
                    pts.join(" ")
                );
            }
            let ly = TOP + 14.0 + LEGEND_ROW * i as f64;
            let lx = LEFT + pw + 12.0;
            let _ = writeln!(
                s,
                r#"<line x1="{lx:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="{colour}" stroke-width="3"{dash}/><text x="{:.1}" y="{:.1}">{}</text>"#,
                lx + 18.0,
                lx + 24.0,
                ly + 4.0,
                escape(&series.name)
            );
        }
        s.push_str("</svg>\n");
        s
    }
}

fn widen((a, b): (f64, f64)) -> (f64, f64) {
    if b > a {
        (a, b)
    } else {
        (a - 0.5, a + 0.5)
    }
}

/// About six "nice" ticks (steps of 1, 2 or 5 × 10^k) covering [a, b].
fn ticks(a: f64, b: f64) -> Vec<f64> {
    let raw = (b - a) / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (a / step).ceil() * step;
    let mut out = Vec::new();
    while t <= b + step * 1e-9 {
        out.push(t);
        t += step;
    }
    out
}

fn fmt_tick(t: f64) -> String {
    let r = (t * 1000.0).round() / 1000.0;
    if r.fract() == 0.0 {
        format!("{r:.0}")
    } else {
        format!("{r}")
    }
}

/// Escape text for SVG/XML content.
pub(crate) fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice() {
        assert_eq!(
            ticks(0.0, 1.0),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        assert_eq!(ticks(0.0, 12.0), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0]);
    }

    #[test]
    fn svg_contains_every_series_and_is_deterministic() {
        let chart = LineChart {
            title: "Belief <test>".into(),
            x_label: "measurement".into(),
            y_label: "Bel".into(),
            x_range: (0.0, 10.0),
            y_range: (0.0, 1.0),
            series: vec![
                Series {
                    name: "H4".into(),
                    points: vec![(4.0, 0.1), (5.0, 0.6), (6.0, 0.995)],
                },
                Series {
                    name: "H9".into(),
                    points: vec![(9.0, 0.2)],
                },
            ],
            reference_lines: vec![(0.99, "β".into())],
        };
        let svg = chart.to_svg();
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("Belief &lt;test&gt;"));
        assert_eq!(svg.matches("<polyline").count(), 1);
        assert_eq!(svg.matches("<circle").count(), 1);
        assert!(svg.contains(">H9<"));
        assert_eq!(svg, chart.to_svg());
    }
}
