//! Decisions on the global belief: acceptance (Sec. III-D) and nth-lap detection (Sec. V-B).
//!
//! # Acceptance
//! H_i is accepted when Bel({H_i}) > β. For β >= 0.5 at most one hypothesis can qualify; for a
//! smaller β the one with the largest belief wins (ties: the earliest).
//!
//! # nth lap (reading of Sec. V-B)
//! Two live hypotheses H_a, H_b are an nth-lap pair when their loop lengths satisfy b = m·a with
//! m >= 2 and the evidence "frequently" supports both without distinguishing them. The paper's
//! criterion is η_{H_a,H_b} close to zero. Inside Algorithm 1 the η of a pair is computed from Φ's
//! already bled off at the higher levels, and with the printed weighting it is >= 1 − p_A, so it can
//! only approach 0 when the pair holds almost all the mass; we therefore score each measurement with
//! the PIC of the pair's own supports, renormalised over the pair:
//!
//! ```text
//! η_{a,b} = 1 − H₂(Φ_a / (Φ_a + Φ_b))        (H₂: binary entropy in bits)
//! ```
//!
//! (η = 0 when Φ_a = Φ_b, 1 when one of them is 0). A measurement *does not distinguish* the pair
//! when η_{a,b} <= `eta_max` and both Φ >= `min_phi` (it supports both, it does not refute both).
//! When at least `min_count` of the last `window` measurements that gave evidence on both do not
//! distinguish them, H_b is merged into H_a ([`NthLapParams`]).

use std::collections::BTreeMap;

use crate::bpa::eta;
use crate::dempster::Mass;
use crate::hypothesis::HypothesisId;
use crate::params::{EtaWeighting, NthLapParams};

/// The frame bit (>= 1) and belief of the hypothesis to accept, if any has Bel({H}) > β
/// (Sec. III-D). Bit b holds the (b − 1)-th live hypothesis.
pub fn acceptable(global: &Mass, beta: f64) -> Option<(usize, f64)> {
    let mut best: Option<(usize, f64)> = None;
    for bit in 1..global.frame_size() {
        let bel = global.bel(1 << bit);
        if bel > beta && best.is_none_or(|(_, b)| bel > b) {
            best = Some((bit, bel));
        }
    }
    best
}

/// η of a pair of supports, renormalised over the pair (see the module header).
pub fn pair_eta(phi_a: f64, phi_b: f64) -> f64 {
    eta(&[phi_a, phi_b], EtaWeighting::Renormalised)
}

/// One live hypothesis as seen by the nth-lap detector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LapCandidate {
    /// Its id.
    pub hypothesis: HypothesisId,
    /// Its loop length in edges.
    pub loop_length: usize,
    /// Its raw Φ for the current measurement (eq. 8).
    pub phi: f64,
}

/// Remembers, for each nth-lap pair, whether recent measurements distinguished it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NthLapDetector {
    /// (earlier a, later b) → outcomes of the most recent joint measurements, oldest first
    /// (true = did not distinguish them).
    history: BTreeMap<(HypothesisId, HypothesisId), Vec<bool>>,
}

impl NthLapDetector {
    /// No history.
    pub fn new() -> Self {
        Self::default()
    }

    /// Scores one measurement's evidence on every nth-lap pair of `live` and returns the merges to
    /// make as (from = later H_b, into = earlier H_a), in increasing (a, b) order. Each hypothesis
    /// appears at most once as `from`, and never as `into` after being a `from`.
    pub fn record(
        &mut self,
        live: &[LapCandidate],
        params: &NthLapParams,
    ) -> Vec<(HypothesisId, HypothesisId)> {
        if !params.enabled {
            return Vec::new();
        }
        for a in live {
            for b in live {
                let is_lap = a.loop_length > 0
                    && b.loop_length > a.loop_length
                    && b.loop_length % a.loop_length == 0;
                if !is_lap {
                    continue;
                }
                let same =
                    a.phi.min(b.phi) >= params.min_phi && pair_eta(a.phi, b.phi) <= params.eta_max;
                let h = self
                    .history
                    .entry((a.hypothesis, b.hypothesis))
                    .or_default();
                h.push(same);
                if h.len() > params.window {
                    let excess = h.len() - params.window;
                    h.drain(..excess);
                }
            }
        }
        let mut merges: Vec<(HypothesisId, HypothesisId)> = Vec::new();
        for (&(a, b), h) in &self.history {
            let count = h.iter().filter(|&&s| s).count();
            if count < params.min_count {
                continue;
            }
            let gone = |x: HypothesisId| merges.iter().any(|&(from, _)| from == x);
            if gone(a) || gone(b) {
                continue;
            }
            merges.push((b, a));
        }
        merges
    }

    /// Forgets every pair involving `h` (it left the frame).
    pub fn forget(&mut self, h: HypothesisId) {
        self.history.retain(|&(a, b), _| a != h && b != h);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cand(id: u32, phi: f64) -> LapCandidate {
        LapCandidate {
            hypothesis: HypothesisId(id),
            loop_length: id as usize,
            phi,
        }
    }

    #[test]
    fn acceptance_threshold() {
        let m = Mass::from_focal(3, [(0b010, 0.995), (0b111, 0.005)]).unwrap();
        assert_eq!(acceptable(&m, 0.99).map(|x| x.0), Some(1));
        assert_eq!(acceptable(&m, 0.995), None);
        let v = Mass::vacuous(1).unwrap();
        assert_eq!(acceptable(&v, 0.5), None);
    }

    #[test]
    fn pair_eta_values() {
        assert!(pair_eta(0.4, 0.4).abs() < 1e-15);
        assert_eq!(pair_eta(0.4, 0.0), 1.0);
        assert_eq!(pair_eta(0.0, 0.0), 1.0);
        let e = pair_eta(0.3, 0.6);
        assert!(e > 0.0 && e < 0.1, "{e}");
    }

    #[test]
    fn merges_after_frequent_indistinguishable_evidence() {
        let p = NthLapParams::default();
        let mut d = NthLapDetector::new();
        // H4 and H8 (8 = 2·4) supported alike; H6 is not a multiple of 4.
        let step = |d: &mut NthLapDetector, x: f64| {
            d.record(&[cand(4, 0.6), cand(6, 0.6), cand(8, x)], &p)
        };
        assert!(step(&mut d, 0.5).is_empty());
        assert!(step(&mut d, 0.01).is_empty()); // refutes H8: distinguishes
        assert!(step(&mut d, 0.7).is_empty());
        let m = step(&mut d, 0.55);
        assert_eq!(m, vec![(HypothesisId(8), HypothesisId(4))]);
        d.forget(HypothesisId(8));
        assert!(d.history.is_empty());
    }

    #[test]
    fn chains_merge_into_the_first_lap() {
        let p = NthLapParams {
            window: 1,
            min_count: 1,
            ..NthLapParams::default()
        };
        let mut d = NthLapDetector::new();
        let m = d.record(&[cand(3, 0.5), cand(6, 0.5), cand(12, 0.5)], &p);
        assert_eq!(
            m,
            vec![
                (HypothesisId(6), HypothesisId(3)),
                (HypothesisId(12), HypothesisId(3))
            ]
        );
    }

    #[test]
    fn disabled_or_refuted_pairs_never_merge() {
        let mut d = NthLapDetector::new();
        let off = NthLapParams {
            enabled: false,
            ..NthLapParams::default()
        };
        for _ in 0..10 {
            assert!(d.record(&[cand(2, 0.5), cand(4, 0.5)], &off).is_empty());
        }
        let on = NthLapParams::default();
        for _ in 0..10 {
            // Both refuted: equal, but no support.
            assert!(d.record(&[cand(2, 0.01), cand(4, 0.01)], &on).is_empty());
        }
    }
}
