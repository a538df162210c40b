//! Presenting a sweep: the Fig. 3 table as markdown (rows σ%, columns worlds, cells
//! `correct/incorrect/not made[/undecided]`), per-world and overall totals, and a CSV with one row
//! per cell. JSON is the serde form of [`SweepResult`].

use std::fmt::Write as _;

use crate::sweep::{SweepResult, Total};
use crate::Variant;

/// The `Settings: …` line under each table of an idealised sweep, `None` at the defaults: the
/// settings other than the defaults (the variant's readings are in the title; the error model
/// and r* are set per cell), so two tables of a study can be told apart.
#[must_use]
pub fn settings_line(result: &SweepResult) -> Option<String> {
    let given = settings(result);
    (!given.is_empty()).then(|| format!("Settings: {}.", given.join(", ")))
}

/// The settings of [`settings_line`], one item each (`beta = 0.999`, `r* = 0.3 m`), empty at
/// the defaults: also the `mapper_settings` column of [`csv`].
#[must_use]
pub fn settings(result: &SweepResult) -> Vec<String> {
    let mut given = crate::mapper_overrides::non_default_settings(
        &result.params,
        &["odometry", "r_star", "eta", "dof", "bpa"],
    );
    if result.r_star != crate::sweep::RStar::default() {
        given.push(match result.r_star {
            crate::sweep::RStar::FromWorld { fraction } => format!("r* = auto:{fraction}"),
            crate::sweep::RStar::Fixed(r) => format!("r* = {r} m"),
        });
    }
    if result.turn_scale != 1.0 {
        given.push(format!("turn scale = {}", result.turn_scale));
    }
    given
}

/// The markdown report of a sweep: one Fig. 3 table per variant, then totals.
#[must_use]
pub fn markdown(result: &SweepResult) -> String {
    let mut out = String::new();
    for &variant in &result.variants {
        let _ = writeln!(
            out,
            "### Variant `{variant}` — {} runs a cell, seed {}\n",
            result.runs, result.seed
        );
        if let Some(line) = settings_line(result) {
            let _ = writeln!(out, "{line}\n");
        }
        out.push_str("| σ% |");
        for w in &result.worlds {
            let _ = write!(out, " {w} |");
        }
        out.push_str("\n|---:|");
        for _ in &result.worlds {
            out.push_str(":---:|");
        }
        out.push('\n');
        for &sigma in &result.sigmas {
            let _ = write!(out, "| {} |", fmt_sigma(sigma));
            for w in &result.worlds {
                let cell = result
                    .cells
                    .iter()
                    .find(|c| c.variant == variant && &c.world == w && c.sigma_percent == sigma);
                let _ = write!(out, " {} |", cell.map_or("–".into(), |c| c.counts.cell()));
            }
            out.push('\n');
        }
        out.push_str("| **all** |");
        for w in &result.worlds {
            let t = world_total(result, variant, w);
            let _ = write!(
                out,
                " {} ({:.1} %) |",
                t.map_or("–".into(), |t| t.counts.cell()),
                t.map_or(0.0, |t| t.percent_correct)
            );
        }
        out.push_str("\n\n");
        out.push_str(
            "Cells: correct / incorrect accepted / correct never made[ / undecided at the lap limit].\n\n",
        );

        out.push_str("| world | runs | % correct (95 % CI) | % false alarm (95 % CI) | not made | undecided | mean entropy (bits) |\n");
        out.push_str("|---|---:|---:|---:|---:|---:|---:|\n");
        for t in result
            .world_totals
            .iter()
            .filter(|t| t.variant == variant)
            .chain(
                result
                    .variant_totals
                    .iter()
                    .filter(|t| t.variant == variant),
            )
        {
            let _ = writeln!(
                out,
                "| {} | {} | {:.2} ({:.2}–{:.2}) | {:.2} ({:.2}–{:.2}) | {} | {} | {:.2} |",
                t.world.as_deref().unwrap_or("**overall**"),
                t.counts.total(),
                t.percent_correct,
                t.percent_correct_ci95.0,
                t.percent_correct_ci95.1,
                t.percent_false_alarm,
                t.percent_false_alarm_ci95.0,
                t.percent_false_alarm_ci95.1,
                t.counts.not_made,
                t.counts.undecided,
                t.mean_entropy_bits,
            );
        }
        let undecided: u32 = result
            .variant_totals
            .iter()
            .filter(|t| t.variant == variant)
            .map(|t| t.counts.undecided)
            .sum();
        if undecided > 0 {
            let _ = writeln!(
                out,
                "\n{undecided} run(s) ended undecided: nothing accepted within the lap limit of {} laps.",
                result.max_laps
            );
        }
        out.push('\n');
    }
    out
}

/// One CSV row per cell. When the sweep was given settings other than the defaults
/// ([`settings`]), a last column `mapper_settings` names them on every row (joined with `; `, as
/// the physics CSV's column), so that the files of a study tell themselves apart; at the defaults
/// there is no such column and the CSV is as it was before the column existed.
#[must_use]
pub fn csv(result: &SweepResult) -> String {
    let given = settings(result);
    let mut out = String::from(
        "variant,world,sigma_percent,runs,correct,incorrect,not_made,undecided,percent_correct,mean_steps,mean_steps_to_accept,mean_hypotheses,mean_entropy_bits",
    );
    // Every cell shares the sweep's settings: one field, written on each row.
    let settings_field = (!given.is_empty()).then(|| csv_field(&given.join("; ")));
    if settings_field.is_some() {
        out.push_str(",mapper_settings");
    }
    out.push('\n');
    for c in &result.cells {
        let _ = write!(
            out,
            "{},{},{},{},{},{},{},{},{:.4},{:.4},{},{:.4},{:.4}",
            c.variant,
            csv_field(&c.world),
            c.sigma_percent,
            c.counts.total(),
            c.counts.correct,
            c.counts.incorrect,
            c.counts.not_made,
            c.counts.undecided,
            100.0 * c.counts.fraction_correct(),
            c.mean_steps,
            c.mean_steps_to_accept
                .map_or(String::new(), |s| format!("{s:.4}")),
            c.mean_hypotheses,
            c.mean_entropy_bits,
        );
        if let Some(field) = &settings_field {
            out.push(',');
            out.push_str(field);
        }
        out.push('\n');
    }
    out
}

fn world_total<'a>(result: &'a SweepResult, variant: Variant, world: &str) -> Option<&'a Total> {
    result
        .world_totals
        .iter()
        .find(|t| t.variant == variant && t.world.as_deref() == Some(world))
}

fn fmt_sigma(s: f64) -> String {
    if s.fract() == 0.0 {
        format!("{s:.0}")
    } else {
        format!("{s}")
    }
}

/// `s` as one CSV field: quoted when it holds a comma, a quote or a line break.
pub(crate) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
