//! The Fig. 3 table as a picture (`--svg FILE` of `sweep`, `sweep --physics`, `compare` and
//! `merge`): one grid per table, rows σ% (or noise profiles), columns worlds (or scenarios). Each
//! cell is coloured by its share of correct closings, labelled with the paper's counts
//! (`correct/incorrect/not made[/undecided]`) and underlined by a bar of its four outcomes, so a
//! false alarm and an undecided run look different at a glance. Plain SVG text with fixed number
//! formatting, so the same result always gives the same file.

use std::fmt::Write as _;

use crate::compare::CompareResult;
use crate::outcome::OutcomeCounts;
use crate::physics_sweep::PhysicsSweepResult;
use crate::plot::escape;
use crate::sweep::SweepResult;

/// One table: `cells[row][column]`, `None` where a cell was not run.
#[derive(Clone, Debug, PartialEq)]
pub struct OutcomeGrid {
    /// Title above the grid.
    pub title: String,
    /// The settings the table was run with, in a smaller line under the title (the table's
    /// `Mapper settings: …` line, so that two pictures of a β study can be told apart); `None`
    /// at the defaults.
    pub settings: Option<String>,
    /// Heading of the row labels (`σ%`, `noise`).
    pub row_heading: String,
    /// Row labels, top to bottom.
    pub rows: Vec<String>,
    /// Column labels, left to right.
    pub columns: Vec<String>,
    /// The cells, row-major.
    pub cells: Vec<Vec<Option<OutcomeCounts>>>,
    /// Per-column totals, drawn as a last row `all`.
    pub column_totals: Vec<Option<OutcomeCounts>>,
    /// Totals over the whole table, given in the title line.
    pub overall: Option<OutcomeCounts>,
}

const LABEL_W: f64 = 84.0;
const CELL_W: f64 = 124.0;
const CELL_H: f64 = 46.0;
const HEAD_H: f64 = 30.0;
const TITLE_H: f64 = 30.0;
const SETTINGS_H: f64 = 16.0;
/// The narrowest picture (room for the legend).
const MIN_W: f64 = 560.0;
const GAP: f64 = 26.0;
const MARGIN: f64 = 16.0;
const LEGEND_H: f64 = 62.0;
/// Outcome colours: correct, incorrect accepted, correct never made, undecided.
const OUTCOME_COLOURS: [&str; 4] = ["#1a9850", "#d73027", "#555555", "#4575b4"];
const OUTCOME_NAMES: [&str; 4] = [
    "correct",
    "incorrect accepted (false alarm)",
    "correct never made",
    "undecided",
];

impl OutcomeGrid {
    /// Render this table alone as a standalone SVG document.
    #[must_use]
    pub fn to_svg(&self) -> String {
        grids_svg(std::slice::from_ref(self))
    }

    fn width(&self) -> f64 {
        LABEL_W + CELL_W * self.columns.len().max(1) as f64
    }

    fn height(&self) -> f64 {
        self.title_h() + HEAD_H + CELL_H * (self.rows.len() + 1) as f64
    }

    fn title_h(&self) -> f64 {
        TITLE_H + self.settings.as_ref().map_or(0.0, |_| SETTINGS_H)
    }

    /// Draw at vertical offset `y0`.
    fn draw(&self, s: &mut String, y0: f64) {
        let x0 = MARGIN;
        let title = match &self.overall {
            Some(c) if c.total() > 0 => format!(
                "{} — overall {} ({:.1} % correct)",
                self.title,
                c.cell(),
                100.0 * c.fraction_correct()
            ),
            _ => self.title.clone(),
        };
        let _ = writeln!(
            s,
            r#"<text x="{x0:.1}" y="{:.1}" font-size="15">{}</text>"#,
            y0 + 20.0,
            escape(&title)
        );
        if let Some(settings) = &self.settings {
            let _ = writeln!(
                s,
                r#"<text x="{x0:.1}" y="{:.1}" font-size="11"{}>{}</text>"#,
                y0 + 36.0,
                fit(settings, self.width().max(MIN_W), 6.0),
                escape(settings)
            );
        }
        let top = y0 + self.title_h();
        let _ = writeln!(
            s,
            r#"<text x="{:.1}" y="{:.1}" font-weight="bold" text-anchor="middle">{}</text>"#,
            x0 + LABEL_W / 2.0,
            top + 19.0,
            escape(&self.row_heading)
        );
        for (c, name) in self.columns.iter().enumerate() {
            let cx = x0 + LABEL_W + CELL_W * (c as f64 + 0.5);
            let _ = writeln!(
                s,
                r#"<text x="{cx:.1}" y="{:.1}" font-weight="bold" text-anchor="middle"{}>{}</text>"#,
                top + 19.0,
                fit(name, CELL_W - 8.0, 7.2),
                escape(name)
            );
        }
        let body = top + HEAD_H;
        let mut rows: Vec<(&str, &[Option<OutcomeCounts>], bool)> = self
            .rows
            .iter()
            .zip(&self.cells)
            .map(|(r, cells)| (r.as_str(), cells.as_slice(), false))
            .collect();
        rows.push(("all", self.column_totals.as_slice(), true));
        for (r, (label, cells, bold)) in rows.into_iter().enumerate() {
            let y = body + CELL_H * r as f64;
            let weight = if bold { r#" font-weight="bold""# } else { "" };
            let _ = writeln!(
                s,
                r#"<text x="{:.1}" y="{:.1}" text-anchor="middle"{weight}{}>{}</text>"#,
                x0 + LABEL_W / 2.0,
                y + CELL_H / 2.0 + 4.0,
                fit(label, LABEL_W - 8.0, 6.6),
                escape(label)
            );
            for c in 0..self.columns.len() {
                let x = x0 + LABEL_W + CELL_W * c as f64;
                cell(s, x, y, cells.get(c).copied().flatten(), bold);
            }
        }
        // Separate the totals row from the table.
        let ly = body + CELL_H * self.rows.len() as f64;
        let _ = writeln!(
            s,
            r##"<line x1="{x0:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="#222" stroke-width="1.5"/>"##,
            x0 + self.width()
        );
    }
}

/// One cell: background by % correct, counts, % correct, and the outcome bar.
fn cell(s: &mut String, x: f64, y: f64, counts: Option<OutcomeCounts>, bold: bool) {
    let (w, h) = (CELL_W - 2.0, CELL_H - 2.0);
    let (x, y) = (x + 1.0, y + 1.0);
    let Some(c) = counts.filter(|c| c.total() > 0) else {
        let _ = writeln!(
            s,
            r##"<rect x="{x:.1}" y="{y:.1}" width="{w:.1}" height="{h:.1}" fill="#eeeeee"/><text x="{:.1}" y="{:.1}" text-anchor="middle" fill="#777">–</text>"##,
            x + w / 2.0,
            y + h / 2.0 + 4.0
        );
        return;
    };
    let weight = if bold { r#" font-weight="bold""# } else { "" };
    let _ = writeln!(
        s,
        r##"<rect x="{x:.1}" y="{y:.1}" width="{w:.1}" height="{h:.1}" fill="{}"/><text x="{:.1}" y="{:.1}" text-anchor="middle"{weight}>{}</text><text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="10" fill="#333">{:.1} %</text>"##,
        tint(c.fraction_correct()),
        x + w / 2.0,
        y + 17.0,
        c.cell(),
        x + w / 2.0,
        y + 31.0,
        100.0 * c.fraction_correct()
    );
    // The outcome bar: segments in proportion to the four counts.
    let total = f64::from(c.total());
    let (bx, by, bw, bh) = (x + 4.0, y + h - 8.0, w - 8.0, 5.0);
    let mut at = bx;
    for (n, colour) in [c.correct, c.incorrect, c.not_made, c.undecided]
        .into_iter()
        .zip(OUTCOME_COLOURS)
    {
        if n == 0 {
            continue;
        }
        let seg = bw * f64::from(n) / total;
        let _ = writeln!(
            s,
            r#"<rect x="{at:.2}" y="{by:.1}" width="{seg:.2}" height="{bh:.1}" fill="{colour}"/>"#
        );
        at += seg;
    }
}

/// Several tables stacked top to bottom, with one legend below them.
#[must_use]
pub fn grids_svg(grids: &[OutcomeGrid]) -> String {
    let width = grids.iter().map(OutcomeGrid::width).fold(MIN_W, f64::max) + 2.0 * MARGIN;
    let height = grids.iter().map(|g| g.height() + GAP).sum::<f64>() + LEGEND_H + MARGIN;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(
        s,
        r#"<rect x="0" y="0" width="{width:.0}" height="{height:.0}" fill="white"/>"#
    );
    let mut y = MARGIN / 2.0;
    for g in grids {
        g.draw(&mut s, y);
        y += g.height() + GAP;
    }
    legend(&mut s, MARGIN, y);
    s.push_str("</svg>\n");
    s
}

fn legend(s: &mut String, x: f64, y: f64) {
    for (i, line) in [
        "Cells: correct / incorrect accepted / correct never made[ / undecided at the limit].",
        "Background: % correct (red 0 %, yellow 50 %, green 100 %). Bar: the four outcomes.",
    ]
    .into_iter()
    .enumerate()
    {
        let _ = writeln!(
            s,
            r#"<text x="{x:.1}" y="{:.1}" font-size="11">{}</text>"#,
            y + 4.0 + 14.0 * i as f64,
            escape(line)
        );
    }
    let mut at = x;
    for (name, colour) in OUTCOME_NAMES.into_iter().zip(OUTCOME_COLOURS) {
        let _ = writeln!(
            s,
            r#"<rect x="{at:.1}" y="{:.1}" width="14" height="8" fill="{colour}"/><text x="{:.1}" y="{:.1}" font-size="11">{name}</text>"#,
            y + 28.0,
            at + 18.0,
            y + 36.0
        );
        at += 28.0 + 6.0 * name.len() as f64;
    }
}

/// A light background for a share of correct runs: red → yellow → green, mixed with white so that
/// black text stays readable.
fn tint(fraction: f64) -> String {
    const RED: [f64; 3] = [215.0, 48.0, 39.0];
    const YELLOW: [f64; 3] = [254.0, 224.0, 139.0];
    const GREEN: [f64; 3] = [26.0, 152.0, 80.0];
    let f = fraction.clamp(0.0, 1.0);
    let (a, b, t) = if f < 0.5 {
        (RED, YELLOW, f / 0.5)
    } else {
        (YELLOW, GREEN, (f - 0.5) / 0.5)
    };
    let mix = |i: usize| {
        let v = a[i] + (b[i] - a[i]) * t;
        (0.55 * v + 0.45 * 255.0).round() as u8
    };
    format!("#{:02x}{:02x}{:02x}", mix(0), mix(1), mix(2))
}

/// Squeeze a label that would overflow `width` (at about `per_char` px a character).
fn fit(text: &str, width: f64, per_char: f64) -> String {
    if text.chars().count() as f64 * per_char > width {
        format!(r#" textLength="{width:.0}" lengthAdjust="spacingAndGlyphs""#)
    } else {
        String::new()
    }
}

fn sigma_label(s: f64) -> String {
    if s.fract() == 0.0 {
        format!("{s:.0}")
    } else {
        format!("{s}")
    }
}

/// The idealised sweep: one table per variant.
#[must_use]
pub fn sweep_grids(result: &SweepResult) -> Vec<OutcomeGrid> {
    result
        .variants
        .iter()
        .map(|&variant| {
            let find = |w: &str, sigma: f64| {
                result
                    .cells
                    .iter()
                    .find(|c| c.variant == variant && c.world == w && c.sigma_percent == sigma)
                    .map(|c| c.counts)
            };
            OutcomeGrid {
                title: format!(
                    "Fig. 3, variant {variant}: {} runs a cell, seed {}",
                    result.runs, result.seed
                ),
                settings: crate::report::settings_line(result),
                row_heading: "σ%".into(),
                rows: result.sigmas.iter().map(|&s| sigma_label(s)).collect(),
                columns: result.worlds.clone(),
                cells: result
                    .sigmas
                    .iter()
                    .map(|&s| result.worlds.iter().map(|w| find(w, s)).collect())
                    .collect(),
                column_totals: result
                    .worlds
                    .iter()
                    .map(|w| {
                        result
                            .world_totals
                            .iter()
                            .find(|t| t.variant == variant && t.world.as_deref() == Some(w))
                            .map(|t| t.counts)
                    })
                    .collect(),
                overall: result
                    .variant_totals
                    .iter()
                    .find(|t| t.variant == variant)
                    .map(|t| t.counts),
            }
        })
        .collect()
}

/// The physics sweep: rows noise profiles, columns scenarios (of the first variant, in a sweep
/// of variants: [`physics_grids`] draws each).
#[must_use]
pub fn physics_grid(result: &PhysicsSweepResult) -> OutcomeGrid {
    variant_grid(result, result.header.variants.first().copied())
}

/// The physics sweep's grids: one, or one per variant in a sweep of variants.
#[must_use]
pub fn physics_grids(result: &PhysicsSweepResult) -> Vec<OutcomeGrid> {
    result
        .tables()
        .into_iter()
        .map(|v| variant_grid(result, v))
        .collect()
}

/// The grid of `variant`'s cells (`None`: a sweep without variants).
fn variant_grid(result: &PhysicsSweepResult, variant: Option<crate::Variant>) -> OutcomeGrid {
    let h = &result.header;
    let scenarios: Vec<String> = h.scenarios.iter().map(|s| s.name.clone()).collect();
    OutcomeGrid {
        title: format!(
            "Physics sweep{}: {} runs a cell, seed {}",
            variant.map_or(String::new(), |v| format!(", variant {v}")),
            h.runs,
            h.seed
        ),
        settings: crate::physics_sweep::mapper_settings_line(h),
        row_heading: "noise".into(),
        rows: h.noises.clone(),
        columns: scenarios.clone(),
        cells: h
            .noises
            .iter()
            .map(|n| {
                scenarios
                    .iter()
                    .map(|s| result.variant_cell(variant, s, n).map(|c| c.stats.counts))
                    .collect()
            })
            .collect(),
        column_totals: scenarios
            .iter()
            .map(|s| {
                result
                    .scenario_totals
                    .iter()
                    .find(|t| t.variant == variant && &t.name == s)
                    .map(|t| t.stats.counts)
            })
            .collect(),
        overall: Some(result.overall_of(variant).counts),
    }
}

/// A comparison: one column (the scenario), a row per profile. With variants, one column per
/// variant instead, its totals in the row `all`: the variants side by side, profile by profile
/// (no overall in the title, as a total over variants is no one's result).
#[must_use]
pub fn compare_grid(result: &CompareResult) -> OutcomeGrid {
    let h = &result.header;
    if !h.variants.is_empty() {
        return OutcomeGrid {
            title: format!(
                "{}: {} runs a profile and variant, seed {}",
                result.scenario, h.runs, h.seed
            ),
            settings: crate::physics_sweep::mapper_settings_line(h),
            row_heading: "noise".into(),
            rows: h.noises.clone(),
            columns: h.variants.iter().map(|v| v.name().to_string()).collect(),
            cells: h
                .noises
                .iter()
                .map(|n| {
                    h.variants
                        .iter()
                        .map(|&v| {
                            result
                                .rows
                                .iter()
                                .find(|r| r.variant == Some(v) && &r.noise == n)
                                .map(|r| r.stats.counts)
                        })
                        .collect()
                })
                .collect(),
            column_totals: h
                .variants
                .iter()
                .map(|&v| {
                    result
                        .variant_totals
                        .iter()
                        .find(|t| t.variant == Some(v))
                        .map(|t| t.stats.counts)
                })
                .collect(),
            overall: None,
        };
    }
    let mut all = OutcomeCounts::default();
    for r in &result.rows {
        all.merge(&r.stats.counts);
    }
    OutcomeGrid {
        title: format!(
            "{}: {} runs a profile, seed {}",
            result.scenario, result.header.runs, result.header.seed
        ),
        settings: crate::physics_sweep::mapper_settings_line(&result.header),
        row_heading: "noise".into(),
        rows: result.rows.iter().map(|r| r.noise.clone()).collect(),
        columns: vec![result.scenario.clone()],
        cells: result
            .rows
            .iter()
            .map(|r| vec![Some(r.stats.counts)])
            .collect(),
        column_totals: vec![Some(all)],
        overall: Some(all),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn counts(correct: u32, incorrect: u32, not_made: u32, undecided: u32) -> OutcomeCounts {
        OutcomeCounts {
            correct,
            incorrect,
            not_made,
            undecided,
        }
    }

    fn grid() -> OutcomeGrid {
        OutcomeGrid {
            title: "t".into(),
            settings: None,
            row_heading: "σ%".into(),
            rows: vec!["4".into(), "8".into()],
            columns: vec!["w1 <room> & co".into(), "w7-comb".into()],
            cells: vec![
                vec![Some(counts(10, 0, 0, 0)), Some(counts(7, 3, 0, 0))],
                vec![Some(counts(4, 0, 0, 6)), None],
            ],
            column_totals: vec![Some(counts(14, 0, 0, 6)), Some(counts(7, 3, 0, 0))],
            overall: Some(counts(21, 3, 0, 6)),
        }
    }

    #[test]
    fn cells_show_the_papers_counts_and_the_share_correct() {
        let svg = grid().to_svg();
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        for text in [
            "10/0/0",
            "7/3/0",
            "4/0/0/6",
            "70.0 %",
            "40.0 %",
            "21/3/0/6 (70.0 % correct)",
        ] {
            assert!(svg.contains(text), "{text} missing");
        }
        // The cell that was not run is drawn empty, not as 0 %.
        assert_eq!(svg.matches(">–</text>").count(), 1);
        // The false alarms of the 7/3/0 cell get a red segment of 3/10 of the bar.
        assert!(
            svg.contains(r##"width="34.20" height="5.0" fill="#d73027""##),
            "{svg}"
        );
    }

    #[test]
    fn names_from_files_are_escaped() {
        let svg = grid().to_svg();
        assert!(svg.contains("w1 &lt;room&gt; &amp; co"));
        assert!(!svg.contains("<room>"));
    }

    #[test]
    fn the_same_table_gives_the_same_file() {
        assert_eq!(grid().to_svg(), grid().to_svg());
    }

    #[test]
    fn tint_runs_from_red_through_yellow_to_green() {
        assert_eq!(tint(0.0), "#e98d88");
        assert_eq!(tint(0.5), "#feeebf");
        assert_eq!(tint(1.0), "#81c69f");
        assert_eq!(tint(2.0), tint(1.0));
    }
}
