//! Loop-closing outcomes and their counts: the four categories of a Fig. 3 cell.
//!
//! The paper scores each run as "correct loop closing / incorrect hypothesis accepted / correct
//! hypothesis not made". Runs here end at a lap limit if nothing is accepted, so a fourth category,
//! *undecided*, holds runs in which the correct hypothesis was made but never reached β.

use serde::{Deserialize, Serialize};

/// How one run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// A hypothesis was accepted and its vertex is physically the start corner (any lap).
    Correct,
    /// A hypothesis was accepted whose vertex is not the start corner: a false alarm.
    IncorrectAccepted,
    /// Nothing was accepted by the lap limit and no hypothesis at the start corner was ever made
    /// (the start fell outside the α-confidence region every time it was passed).
    CorrectNeverMade,
    /// Nothing was accepted by the lap limit although the correct hypothesis was made.
    Undecided,
}

impl Outcome {
    /// Score a finished run.
    ///
    /// `accepted_is_start`: `Some(true)` if the accepted vertex is physically the start corner,
    /// `Some(false)` if another corner was accepted, `None` if nothing was accepted.
    /// `correct_made`: whether a hypothesis at the start corner was ever made.
    #[must_use]
    pub fn score(accepted_is_start: Option<bool>, correct_made: bool) -> Self {
        match (accepted_is_start, correct_made) {
            (Some(true), _) => Outcome::Correct,
            (Some(false), _) => Outcome::IncorrectAccepted,
            (None, true) => Outcome::Undecided,
            (None, false) => Outcome::CorrectNeverMade,
        }
    }

    /// The outcome in words, as the reports print it (a false alarm in capitals).
    #[must_use]
    pub fn words(self) -> &'static str {
        match self {
            Outcome::Correct => "correct",
            Outcome::IncorrectAccepted => "INCORRECT (false alarm)",
            Outcome::CorrectNeverMade => "correct hypothesis never made",
            Outcome::Undecided => "undecided",
        }
    }
}

/// Counts of outcomes over a set of runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct OutcomeCounts {
    /// Correct loop closings.
    pub correct: u32,
    /// Incorrect hypotheses accepted.
    pub incorrect: u32,
    /// Correct hypothesis never made.
    pub not_made: u32,
    /// Undecided at the lap limit.
    pub undecided: u32,
}

impl OutcomeCounts {
    /// Count one more run.
    pub fn add(&mut self, outcome: Outcome) {
        match outcome {
            Outcome::Correct => self.correct += 1,
            Outcome::IncorrectAccepted => self.incorrect += 1,
            Outcome::CorrectNeverMade => self.not_made += 1,
            Outcome::Undecided => self.undecided += 1,
        }
    }

    /// Add another set of counts.
    pub fn merge(&mut self, other: &OutcomeCounts) {
        self.correct += other.correct;
        self.incorrect += other.incorrect;
        self.not_made += other.not_made;
        self.undecided += other.undecided;
    }

    /// Number of runs counted.
    #[must_use]
    pub fn total(&self) -> u32 {
        self.correct + self.incorrect + self.not_made + self.undecided
    }

    /// Fraction of runs closed correctly (0 for no runs).
    #[must_use]
    pub fn fraction_correct(&self) -> f64 {
        fraction(self.correct, self.total())
    }

    /// Fraction of runs that accepted an incorrect hypothesis (the false-alarm rate).
    #[must_use]
    pub fn fraction_incorrect(&self) -> f64 {
        fraction(self.incorrect, self.total())
    }

    /// 95 % Wilson score interval of the fraction correct.
    #[must_use]
    pub fn wilson_correct(&self) -> (f64, f64) {
        wilson(self.correct, self.total(), 1.959_963_984_540_054)
    }

    /// 95 % Wilson score interval of the false-alarm rate.
    #[must_use]
    pub fn wilson_incorrect(&self) -> (f64, f64) {
        wilson(self.incorrect, self.total(), 1.959_963_984_540_054)
    }

    /// The paper's cell format, `correct/incorrect/not made`, followed by `/undecided` when any
    /// run was undecided.
    #[must_use]
    pub fn cell(&self) -> String {
        if self.undecided == 0 {
            format!("{}/{}/{}", self.correct, self.incorrect, self.not_made)
        } else {
            format!(
                "{}/{}/{}/{}",
                self.correct, self.incorrect, self.not_made, self.undecided
            )
        }
    }
}

fn fraction(k: u32, n: u32) -> f64 {
    if n == 0 {
        0.0
    } else {
        f64::from(k) / f64::from(n)
    }
}

/// Wilson score interval for a binomial proportion k/n at normal quantile z.
/// Chosen over the normal approximation because cells are often at or near 100 %.
fn wilson(k: u32, n: u32, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let n = f64::from(n);
    let p = f64::from(k) / n;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / (1.0 + z2 / n);
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scoring_covers_all_cases() {
        assert_eq!(Outcome::score(Some(true), false), Outcome::Correct);
        assert_eq!(
            Outcome::score(Some(false), true),
            Outcome::IncorrectAccepted
        );
        assert_eq!(Outcome::score(None, true), Outcome::Undecided);
        assert_eq!(Outcome::score(None, false), Outcome::CorrectNeverMade);
    }

    #[test]
    fn counts_and_cell_format() {
        let mut c = OutcomeCounts::default();
        for o in [Outcome::Correct; 9] {
            c.add(o);
        }
        c.add(Outcome::IncorrectAccepted);
        assert_eq!(c.cell(), "9/1/0");
        assert_eq!(c.total(), 10);
        assert!((c.fraction_correct() - 0.9).abs() < 1e-12);
        c.add(Outcome::Undecided);
        assert_eq!(c.cell(), "9/1/0/1");
    }

    #[test]
    fn wilson_interval_known_values() {
        // 98 of 100: Wilson 95 % interval is about [0.9300, 0.9945].
        let (lo, hi) = wilson(98, 100, 1.959_963_984_540_054);
        assert!((lo - 0.9300).abs() < 5e-4, "{lo}");
        assert!((hi - 0.9945).abs() < 5e-4, "{hi}");
        let (lo, hi) = wilson(10, 10, 1.96);
        assert!(hi == 1.0 && lo > 0.69 && lo < 0.73, "{lo} {hi}");
    }
}
