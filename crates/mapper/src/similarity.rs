//! Self-similarity of what the robot has seen so far (Sec. V-A): the lower the entropy of the
//! structure and path lengths, the more self-similar the environment, and the higher β should be.
//! The paper leaves the measure open; this module defines it precisely.
//!
//! # What is computed
//! Over the corner events seen so far (vertices v_1 … v_n, edges e_1 … e_n; v_0 is excluded because
//! its kind may be unknown), with H(X) = −Σ p log₂ p the Shannon entropy in bits of the empirical
//! distribution of X:
//! - `structure_bits`: H of the corner kinds of v_1 … v_n (0 … 1 bit).
//! - `structure_bigram_bits`, `structure_trigram_bits`: H of the overlapping kind n-grams
//!   (v_i, v_{i+1}) and (v_i, v_{i+1}, v_{i+2}) of the sequence (not wrapped around); 0 when the
//!   sequence is shorter than n.
//! - `length_bits`: H of the path lengths binned on a logarithmic scale, bin index
//!   ⌊ln(ℓ / 1 m) / w⌋ with width w = `length_bin_width` = 2·sigma_length: with σ proportional to
//!   the length, two measurements of the same wall fall within ±σ, so bins 2σ wide (relative) merge
//!   lengths the error model cannot tell apart and separate the ones it can.
//! - `total_bits` = `structure_bits` + `length_bits`.
//!
//! All are 0 before the first event. Deterministic (counts kept in ordered maps).

use std::collections::BTreeMap;

use hal::CornerKind;
use serde::{Deserialize, Serialize};

use crate::odometry::OdometryModel;

/// Entropy measures of the structure and path lengths seen so far (see the module header).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SelfSimilarity {
    /// Number of corner events (vertices v_1 … v_n) the measures are computed over.
    pub vertices: usize,
    /// Entropy of the corner kinds, bits.
    pub structure_bits: f64,
    /// Entropy of consecutive kind pairs, bits.
    pub structure_bigram_bits: f64,
    /// Entropy of consecutive kind triples, bits.
    pub structure_trigram_bits: f64,
    /// Entropy of the log-binned path lengths, bits.
    pub length_bits: f64,
    /// Width of the length bins in natural-log units (2·sigma_length).
    pub length_bin_width: f64,
    /// `structure_bits + length_bits`.
    pub total_bits: f64,
}

/// Shannon entropy (bits) of a histogram.
fn entropy_bits<'a>(counts: impl IntoIterator<Item = &'a usize>) -> f64 {
    let counts: Vec<usize> = counts.into_iter().copied().filter(|&c| c > 0).collect();
    let total: usize = counts.iter().sum();
    if total == 0 {
        return 0.0;
    }
    let t = total as f64;
    let h: f64 = counts
        .iter()
        .map(|&c| {
            let p = c as f64 / t;
            -p * p.log2()
        })
        .sum();
    h.max(0.0)
}

fn ngram_bits(kinds: &[CornerKind], n: usize) -> f64 {
    if kinds.len() < n {
        return 0.0;
    }
    let mut counts: BTreeMap<&[CornerKind], usize> = BTreeMap::new();
    for w in kinds.windows(n) {
        *counts.entry(w).or_default() += 1;
    }
    entropy_bits(counts.values())
}

/// The measures of the module header for corner kinds `kinds` (of v_1 … v_n) and path lengths
/// `lengths` (ℓ_1 … ℓ_n), bins from `model`.
///
/// Invariant: every entropy is in [0, log₂ min(outcomes, samples)] (1, 2, 3 bits for kinds,
/// pairs, triples); `total_bits = structure_bits + length_bits`.
pub fn self_similarity(
    kinds: &[CornerKind],
    lengths: &[f64],
    model: &OdometryModel,
) -> SelfSimilarity {
    let structure = ngram_bits(kinds, 1);
    let width = 2.0 * model.sigma_length;
    let mut bins: BTreeMap<i64, usize> = BTreeMap::new();
    if width > 0.0 {
        for &l in lengths.iter().filter(|l| l.is_finite() && **l > 0.0) {
            let b = (l.ln() / width).floor();
            // Clamp keeps absurd inputs from saturating into one bin silently; real lengths are
            // far inside this range.
            *bins.entry(b.clamp(-1e15, 1e15) as i64).or_default() += 1;
        }
    }
    let length = entropy_bits(bins.values());
    SelfSimilarity {
        vertices: kinds.len(),
        structure_bits: structure,
        structure_bigram_bits: ngram_bits(kinds, 2),
        structure_trigram_bits: ngram_bits(kinds, 3),
        length_bits: length,
        length_bin_width: width,
        total_bits: structure + length,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use CornerKind::{Exterior as E, Interior as I};

    #[test]
    fn empty_and_uniform() {
        let m = OdometryModel::paper(10.0);
        let s = self_similarity(&[], &[], &m);
        assert_eq!(s.total_bits, 0.0);
        // A square room: one kind, one length — zero entropy.
        let s = self_similarity(&[I; 8], &[4.0; 8], &m);
        assert_eq!(s.structure_bits, 0.0);
        assert_eq!(s.length_bits, 0.0);
        assert_eq!(s.structure_trigram_bits, 0.0);
    }

    #[test]
    fn known_values() {
        let m = OdometryModel::paper(10.0);
        // Alternating kinds: 1 bit; bigrams IE, EI, IE: H(2/3, 1/3).
        let s = self_similarity(&[I, E, I, E], &[4.0, 3.0, 4.0, 3.0], &m);
        assert!((s.structure_bits - 1.0).abs() < 1e-15);
        let h = -(2.0f64 / 3.0) * (2.0f64 / 3.0).log2() - (1.0f64 / 3.0) * (1.0f64 / 3.0).log2();
        assert!((s.structure_bigram_bits - h).abs() < 1e-15);
        // 4 m and 3 m are in different 20 % bins; 1 bit.
        assert!((s.length_bits - 1.0).abs() < 1e-15);
        assert!((s.total_bits - 2.0).abs() < 1e-15);
        // 4.00 and 4.05 cannot be told apart at σ = 10 %.
        let s = self_similarity(&[I, I], &[4.0, 4.05], &m);
        assert_eq!(s.length_bits, 0.0);
    }
}
