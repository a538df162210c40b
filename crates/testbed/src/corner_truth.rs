//! Which true corner each corner event of a simulated run is, as its log keeps it, and the loop
//! outcome of a decision scored with it.
//!
//! A scored run ([`crate::scored_run`]) matches every corner event to a true corner of the world.
//! Its log gets that matching as the metadata record
//! [`CORNER_TRUTH_RECORD`](runlog::metadata::CORNER_TRUTH_RECORD), written when the run ends
//! (after its messages), so that a re-evaluation of the log with other mapper settings
//! ([`crate::replay::reevaluate`]) can say whether *its* decision is a correct closing or a false
//! alarm, exactly as the run scored its own ([`Outcome::score`]): correct when the accepted
//! vertex is the start's true corner, on any lap. A log without the record (a board run, a run
//! killed before its end, a log older than the record) gives no such score.
//!
//! The record's entries (all text, as MCAP metadata is):
//! - `true_corners`: a JSON array with one entry per corner event in order, v_0's first (entry
//!   k is mapper vertex v_k): the index of the true corner in the run's circuit, or `null` for a
//!   spurious detection;
//! - `corners_per_lap`: the number of true corners of the circuit;
//! - `stopped`: `true` when the run was stopped (Ctrl-C, SIGTERM) before any of its limits, so
//!   that a decision it did not reach cannot be judged from its log; absent otherwise (and in
//!   logs older than the entry).

use std::collections::BTreeMap;

use crate::outcome::Outcome;
use crate::scored_run::DetectedCorner;

/// The matching of one run's corner events to its world's true corners.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CornerTruth {
    /// Per corner event, v_0's first: the matched true corner (index into the circuit).
    pub true_corners: Vec<Option<usize>>,
    /// True corners of the circuit.
    pub corners_per_lap: usize,
    /// The run was stopped before any of its limits (module docs).
    pub stopped: bool,
}

impl CornerTruth {
    /// The matching a scored run made (`ScoredRunResult::corners`, in event order).
    #[must_use]
    pub fn of(corners: &[DetectedCorner], corners_per_lap: usize) -> Self {
        Self {
            true_corners: corners.iter().map(|c| c.true_corner).collect(),
            corners_per_lap,
            stopped: false,
        }
    }

    /// The metadata record's entries (module docs).
    #[must_use]
    pub fn to_record(&self) -> BTreeMap<String, String> {
        let list = serde_json::to_string(&self.true_corners).unwrap_or_else(|_| "[]".into());
        let mut entries = BTreeMap::from([
            ("true_corners".to_owned(), list),
            (
                "corners_per_lap".to_owned(),
                self.corners_per_lap.to_string(),
            ),
        ]);
        // Only when stopped: the logs of runs that end by their rules stay as they were.
        if self.stopped {
            entries.insert("stopped".to_owned(), "true".to_owned());
        }
        entries
    }

    /// Read the record's entries back; the error says which entry is wrong and why.
    pub fn from_record(entries: &BTreeMap<String, String>) -> Result<Self, String> {
        let get = |key: &str| entries.get(key).ok_or_else(|| format!("no `{key}` entry"));
        let true_corners: Vec<Option<usize>> =
            serde_json::from_str(get("true_corners")?).map_err(|e| {
                format!("`true_corners`: not a JSON array of corner indices or nulls: {e}")
            })?;
        let corners_per_lap: usize = get("corners_per_lap")?
            .parse()
            .map_err(|e| format!("`corners_per_lap`: not a count: {e}"))?;
        if let Some(bad) = true_corners
            .iter()
            .flatten()
            .find(|&&c| c >= corners_per_lap)
        {
            return Err(format!(
                "`true_corners`: corner {bad} is not one of the circuit's {corners_per_lap}"
            ));
        }
        let stopped = match entries.get("stopped").map(String::as_str) {
            None | Some("false") => false,
            Some("true") => true,
            Some(other) => return Err(format!("`stopped`: `{other}` is not true or false")),
        };
        Ok(Self {
            true_corners,
            corners_per_lap,
            stopped,
        })
    }

    /// The true corner of mapper vertex `vertex`, if it matched one.
    #[must_use]
    pub fn of_vertex(&self, vertex: u32) -> Option<usize> {
        usize::try_from(vertex)
            .ok()
            .and_then(|v| self.true_corners.get(v).copied().flatten())
    }

    /// The outcome of a decision: `accepted`, the vertex v_k of the accepted "v_k = v_0" (none:
    /// nothing accepted), and `made`, the vertices of every hypothesis made. As the run scores
    /// itself: correct when the accepted vertex is v_0's true corner, undecided when nothing was
    /// accepted although a hypothesis at v_0's true corner was made.
    #[must_use]
    pub fn outcome(&self, accepted: Option<u32>, made: impl IntoIterator<Item = u32>) -> Outcome {
        let start = self.of_vertex(0);
        let correct_made = start.is_some() && made.into_iter().any(|v| self.of_vertex(v) == start);
        Outcome::score(
            accepted.map(|v| start.is_some() && self.of_vertex(v) == start),
            correct_made,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_record_round_trips_and_bad_entries_are_named() {
        let t = CornerTruth {
            true_corners: vec![Some(0), Some(1), None, Some(2), Some(0)],
            corners_per_lap: 3,
            stopped: false,
        };
        let r = t.to_record();
        assert_eq!(r["true_corners"], "[0,1,null,2,0]");
        assert_eq!(CornerTruth::from_record(&r).unwrap(), t);
        let mut bad = r.clone();
        bad.insert("true_corners".into(), "[0,7]".into());
        assert!(CornerTruth::from_record(&bad)
            .unwrap_err()
            .contains("corner 7 is not one of the circuit's 3"));
        bad.remove("corners_per_lap");
        assert!(CornerTruth::from_record(&bad)
            .unwrap_err()
            .contains("`corners_per_lap`"));
    }

    #[test]
    fn outcomes_as_the_run_scores_them() {
        let t = CornerTruth {
            true_corners: vec![Some(0), Some(1), None, Some(2), Some(0), Some(1)],
            corners_per_lap: 3,
            stopped: false,
        };
        assert_eq!(t.outcome(Some(4), [4]), Outcome::Correct);
        assert_eq!(t.outcome(Some(5), [4, 5]), Outcome::IncorrectAccepted);
        assert_eq!(t.outcome(Some(2), [2]), Outcome::IncorrectAccepted);
        assert_eq!(t.outcome(None, [5, 4]), Outcome::Undecided);
        assert_eq!(t.outcome(None, [5]), Outcome::CorrectNeverMade);
        // A vertex past the record (a longer re-evaluation cannot happen, but a damaged record
        // could be short) has no true corner.
        assert_eq!(t.outcome(Some(9), [9]), Outcome::IncorrectAccepted);
    }
}
