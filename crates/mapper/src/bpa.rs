//! The belief function of Sec. III-C: Algorithm 1 (COMPUTE-BPA) turns the normalised supports Φ
//! of one measurement into a b.p.a. over 2^Θ.
//!
//! # The reading implemented (binding, `algorithm-notes.md`)
//! The printed t_i = max(1, Σ η_A) with "Φ_i ← t_i Φ_i" does not conserve mass. The mass-conserving
//! reading that the comments describe ("normalization constant", "bleed off") is:
//!
//! ```text
//! for j = |Θ| down to 2:
//!     Λ = { A ⊆ Θ : |A| = j }
//!     for A in Λ:  p_A = Σ_{i∈A} Φ_i
//!                  η_A = 1 + (Σ_{i∈A} w_i · log(Φ_i / p_A)) / log|A|   (0·log 0 = 0; p_A = 0 ⇒ η_A = 1)
//!     for i in Θ:  t_i = max(1, Σ_{A∈Λ, i∈A} (1 − η_A))
//!     for A in Λ:  m(A) = Σ_{i∈A} Φ_i · (1 − η_A) / t_i
//!     for i in Θ:  Φ_i = Φ_i · (1 − Σ_{A∈Λ, i∈A} (1 − η_A) / t_i)
//! for i in Θ:  m({i}) = Φ_i
//! ```
//!
//! # The printed reading (a named variant, [`BpaReading::Printed`])
//! The algorithm exactly as printed: t_i = max(1, Σ_{A∈Λ, i∈A} η_A), m(A) = Σ_{i∈A} Φ_i (1 − η_A) / t_i,
//! and "bleed off" Φ_i ← t_i · Φ_i. The masses then sum to more than one; the result is divided by
//! its sum, which is what Dempster's rule (eq. 3) does to an unnormalised assignment anyway (its
//! denominator cancels any common factor). With one hypothesis this gives m(Θ) ∝ 1 − η_Θ,
//! m({H}) ∝ Φ_H, m({N}) ∝ Φ_0: a measurement commits Φ itself to the singletons, where the
//! mass-conserving reading commits only η_Θ·Φ. Kept to measure which reading the paper's results
//! need, not as the default.
//!
//! with w_i = Φ_i for the printed ("paper") weighting and w_i = Φ_i / p_A for Sudano's PIC of the
//! renormalised Φ's ([`EtaWeighting`]). Natural logarithms (the base cancels in the ratio).
//!
//! # Invariants (proptest below)
//! For Φ >= 0 summing to 1: η_A ∈ [0, 1] (paper: η_A >= 1 − p_A), every m(A) >= 0, m(∅) = 0 and
//! Σ m = Σ Φ = 1 — at each level Σ_A m(A) equals exactly the mass bled off the Φ's, and the bleed
//! factor Σ_{A∋i}(1 − η_A)/t_i <= 1 keeps every Φ_i >= 0.
//!
//! # Cost
//! O(|Θ| · 2^|Θ|) time, one dense vector of 2^|Θ| masses.

use crate::params::{BpaReading, EtaWeighting};

/// Probability information content η_A of the Φ's of the members of a set A (Algorithm 1, "compute
/// PIC"). `phi` holds Φ_i for i ∈ A; |A| >= 2.
pub fn eta(phi: &[f64], weighting: EtaWeighting) -> f64 {
    let p: f64 = phi.iter().sum();
    let size = phi.len();
    if size < 2 || p <= 0.0 {
        // p_A = 0 ⇒ η_A = 1 (the set carries no evidence to be ignorant about).
        return 1.0;
    }
    let mut s = 0.0;
    for &f in phi {
        if f > 0.0 {
            // 0·log 0 = 0: zero terms are skipped.
            let w = match weighting {
                EtaWeighting::Paper => f,
                EtaWeighting::Renormalised => f / p,
            };
            s += w * (f / p).ln();
        }
    }
    (1.0 + s / (size as f64).ln()).clamp(0.0, 1.0)
}

/// Algorithm 1 (COMPUTE-BPA), mass-conserving reading. `phi[i]` is the normalised Φ of frame element
/// i (bit i; bit 0 = N), all >= 0 and summing to 1; `phi.len()` = |Θ| in 1 ..= 20. Returns the dense
/// b.p.a.: entry A (a bitmask) is m(A), entry 0 is m(∅) = 0.
///
/// Same arithmetic as the literal loop of the module header (tested against it), organised for
/// speed: per level the terms Φ_i log Φ_i are computed once, so that for every set
/// Σ_{i∈A} Φ_i log(Φ_i/p_A) = Σ_{i∈A} Φ_i log Φ_i − p_A log p_A needs one logarithm; the sets of a
/// level are enumerated in increasing order by Gosper's hack, without a table.
///
/// # Panics
/// If `phi.len()` > 20 ([`MAX_FRAME`](crate::MAX_FRAME)): the dense result would have 2^|Θ|
/// entries (the mapper never asks for more than its `max_frame`).
pub fn compute_bpa(phi: &[f64], weighting: EtaWeighting) -> Vec<f64> {
    compute_bpa_as(phi, weighting, BpaReading::MassConserving)
}

/// Algorithm 1 in the given reading ([`BpaReading`]): [`compute_bpa`] for the mass-conserving one;
/// for the printed one the literal steps of the module header, divided by their sum. Same input
/// conditions and output as [`compute_bpa`]; every mass >= 0, summing to one.
///
/// # Panics
/// As [`compute_bpa`]: if `phi.len()` > 20.
pub fn compute_bpa_as(phi: &[f64], weighting: EtaWeighting, reading: BpaReading) -> Vec<f64> {
    let printed = reading == BpaReading::Printed;
    let n = phi.len();
    // An explicit panic, not a 2^n allocation that aborts the process (or a shift overflow).
    assert!(n <= crate::MAX_FRAME, "frame size {n} > MAX_FRAME");
    let full = 1usize << n;
    let mut m = vec![0.0; full];
    let mut phi: Vec<f64> = phi
        .iter()
        .map(|&p| if p.is_nan() { 0.0 } else { p.max(0.0) })
        .collect();
    let mut plogp = vec![0.0; n];
    let mut bleed = vec![0.0; n];
    let mut t = vec![0.0; n];
    let mut one_minus_eta: Vec<f64> = Vec::new();

    // Algorithm 1: for j = |Θ| … 2
    for j in (2..=n).rev() {
        let inv_log_j = 1.0 / (j as f64).ln();
        for (pl, &f) in plogp.iter_mut().zip(&phi) {
            // 0·log 0 = 0
            *pl = if f > 0.0 { f * f.ln() } else { 0.0 };
        }
        one_minus_eta.clear();
        bleed.iter_mut().for_each(|b| *b = 0.0);
        // compute PIC for every A with |A| = j
        for a in subsets_of_size(n, j) {
            let mut p = 0.0;
            let mut s = 0.0;
            let mut bits = a;
            while bits != 0 {
                let i = bits.trailing_zeros() as usize;
                p += phi[i];
                s += plogp[i];
                bits &= bits - 1;
            }
            let eta = if p <= 0.0 {
                1.0 // p_A = 0 ⇒ η_A = 1
            } else {
                // Σ Φ_i log(Φ_i / p_A) = Σ Φ_i log Φ_i − p_A log p_A
                let sum = match weighting {
                    EtaWeighting::Paper => s - p * p.ln(),
                    EtaWeighting::Renormalised => s / p - p.ln(),
                };
                (1.0 + sum * inv_log_j).clamp(0.0, 1.0)
            };
            let e = 1.0 - eta;
            one_minus_eta.push(e);
            if e > 0.0 {
                let mut bits = a;
                while bits != 0 {
                    let i = bits.trailing_zeros() as usize;
                    bleed[i] += e;
                    bits &= bits - 1;
                }
            }
        }
        // compute normalization constant t_i = max(1, Σ_{A∋i} (1 − η_A)); printed:
        // t_i = max(1, Σ_{A∋i} η_A) = max(1, C(n−1, j−1) − Σ_{A∋i} (1 − η_A)), since i is in
        // C(n−1, j−1) sets of size j.
        let sets_per_member = if printed { binomial(n - 1, j - 1) } else { 0.0 };
        for (ti, &b) in t.iter_mut().zip(&bleed) {
            *ti = if printed { sets_per_member - b } else { b }.max(1.0);
        }
        // compute b.p.a.: m(A) = Σ_{i∈A} Φ_i (1 − η_A) / t_i
        for (a, &e) in subsets_of_size(n, j).zip(&one_minus_eta) {
            if e <= 0.0 {
                continue;
            }
            let mut bits = a;
            let mut acc = 0.0;
            while bits != 0 {
                let i = bits.trailing_zeros() as usize;
                acc += phi[i] / t[i];
                bits &= bits - 1;
            }
            m[a as usize] = acc * e;
        }
        // "bleed off" probability mass: Φ_i ← Φ_i (1 − Σ_{A∋i} (1 − η_A) / t_i)
        // (printed: Φ_i ← t_i Φ_i)
        for i in 0..n {
            phi[i] *= if printed {
                t[i]
            } else {
                (1.0 - bleed[i] / t[i]).max(0.0)
            };
        }
    }
    // assign remaining mass to singletons
    for (i, &p) in phi.iter().enumerate() {
        m[1usize << i] = p;
    }
    if printed {
        // The printed steps do not conserve mass: divide by the total, as eq. 3 would.
        let total: f64 = m.iter().sum();
        if total > 0.0 && total.is_finite() {
            m.iter_mut().for_each(|x| *x /= total);
        }
    }
    m
}

/// C(n, k) as a float (exact for the frame sizes used, n <= 19).
fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |c, i| c * (n - i) as f64 / (i + 1) as f64)
}

/// The subsets of {0 … n−1} with exactly `k` (>= 1) members, as bitmasks in increasing order
/// (Gosper's hack).
fn subsets_of_size(n: usize, k: usize) -> impl Iterator<Item = u32> {
    let limit: u64 = 1 << n;
    let first: u64 = if k == 0 || k > n { limit } else { (1 << k) - 1 };
    std::iter::successors(Some(first), move |&x| {
        let c = x & x.wrapping_neg();
        let r = x + c;
        let next = (((r ^ x) >> 2) / c) | r;
        (next < limit).then_some(next)
    })
    .take_while(move |&x| x < limit)
    .map(|x| x as u32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dempster::Mass;
    use proptest::prelude::*;

    const N: usize = 1;
    const H1: usize = 2;
    const H2: usize = 4;

    fn close(a: f64, b: f64) -> bool {
        // The notes quote five significant figures.
        (a - b).abs() <= 5e-5 * b.abs().max(1e-3)
    }

    #[test]
    fn worked_example_paper_weighting() {
        let m = compute_bpa(&[0.1, 0.45, 0.45], EtaWeighting::Paper);
        assert!(close(m[N | H1 | H2], 0.86374), "{m:?}");
        assert!(close(m[H1 | H2], 0.015039), "{m:?}");
        assert!(close(m[N | H1], 0.0038419), "{m:?}");
        assert!(close(m[N | H2], 0.0038419), "{m:?}");
        assert!(close(m[N], 0.012229), "{m:?}");
        assert!(close(m[H1], 0.050654), "{m:?}");
        assert!(close(m[H2], 0.050654), "{m:?}");
        assert_eq!(m[0], 0.0);
        assert!((m.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn worked_example_renormalised_weighting() {
        let m = compute_bpa(&[0.1, 0.45, 0.45], EtaWeighting::Renormalised);
        assert!(close(m[N | H1 | H2], 0.86374), "{m:?}");
        assert!(close(m[H1 | H2], 0.072821), "{m:?}");
        assert!(close(m[N | H1], 0.031719), "{m:?}");
        assert!(close(m[N | H2], 0.031719), "{m:?}");
        assert!(m[N].abs() < 1e-12 && m[H1].abs() < 1e-12 && m[H2].abs() < 1e-12);
        assert!((m.iter().sum::<f64>() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn point_mass_goes_to_its_singleton() {
        let m = compute_bpa(&[0.0, 1.0, 0.0], EtaWeighting::Paper);
        assert_eq!(m[H1], 1.0);
        assert_eq!(m.iter().sum::<f64>(), 1.0);
        let m = compute_bpa(&[1.0], EtaWeighting::Paper);
        assert_eq!(m, vec![0.0, 1.0]);
    }

    #[test]
    fn uniform_phi_is_total_ignorance() {
        let m = compute_bpa(&[0.25; 4], EtaWeighting::Paper);
        assert!((m[15] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn eta_conventions() {
        assert_eq!(eta(&[0.0, 0.0], EtaWeighting::Paper), 1.0);
        assert_eq!(eta(&[0.3, 0.0], EtaWeighting::Renormalised), 1.0);
        assert!(eta(&[0.2, 0.2], EtaWeighting::Renormalised).abs() < 1e-15);
        // Paper weighting: η >= 1 − p_A.
        assert!((eta(&[0.2, 0.2], EtaWeighting::Paper) - 0.6).abs() < 1e-15);
    }

    fn normalised(raw: Vec<f64>) -> Vec<f64> {
        let s: f64 = raw.iter().sum();
        if s <= 0.0 {
            let mut v = vec![0.0; raw.len()];
            v[0] = 1.0;
            v
        } else {
            raw.into_iter().map(|x| x / s).collect()
        }
    }

    /// The literal loops of the module header, one set at a time: the mass-conserving reading,
    /// or the printed one divided by its total.
    fn reference(phi: &[f64], weighting: EtaWeighting, reading: BpaReading) -> Vec<f64> {
        let printed = reading == BpaReading::Printed;
        let n = phi.len();
        let mut phi = phi.to_vec();
        let mut m = vec![0.0; 1 << n];
        for j in (2..=n).rev() {
            let level: Vec<usize> = (1..1usize << n)
                .filter(|a| a.count_ones() as usize == j)
                .collect();
            let members = |a: usize| (0..n).filter(move |i| a >> i & 1 == 1);
            let etas: Vec<f64> = level
                .iter()
                .map(|&a| eta(&members(a).map(|i| phi[i]).collect::<Vec<_>>(), weighting))
                .collect();
            // Σ over the sets of this level that contain i.
            let sum_over = |i: usize, f: &dyn Fn(f64) -> f64| -> f64 {
                level
                    .iter()
                    .zip(&etas)
                    .filter(|(a, _)| *a >> i & 1 == 1)
                    .map(|(_, &e)| f(e))
                    .sum()
            };
            let t: Vec<f64> = (0..n)
                .map(|i| {
                    let w = if printed {
                        sum_over(i, &|e| e)
                    } else {
                        sum_over(i, &|e| 1.0 - e)
                    };
                    w.max(1.0)
                })
                .collect();
            for (&a, &e) in level.iter().zip(&etas) {
                m[a] = members(a).map(|i| phi[i] * (1.0 - e) / t[i]).sum();
            }
            for i in 0..n {
                phi[i] *= if printed {
                    t[i]
                } else {
                    1.0 - sum_over(i, &|e| (1.0 - e) / t[i])
                };
            }
        }
        for i in 0..n {
            m[1 << i] = phi[i];
        }
        if printed {
            let total: f64 = m.iter().sum();
            m.iter_mut().for_each(|x| *x /= total);
        }
        m
    }

    #[test]
    fn printed_reading_with_one_hypothesis() {
        // Θ = {N, H}, Φ = (0.2, 0.8): η_Θ = 1 − H₂(0.2) = 0.278072; as printed m(Θ) = 1 − η,
        // m({N}) = 0.2, m({H}) = 0.8, total 2 − η = 1.721928.
        let m = compute_bpa_as(&[0.2, 0.8], EtaWeighting::Paper, BpaReading::Printed);
        assert!(close(m[N | H1], 0.419256), "{m:?}");
        assert!(close(m[N], 0.116149), "{m:?}");
        assert!(close(m[H1], 0.464595), "{m:?}");
        assert!((m.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        // The mass-conserving reading commits only η·Φ to the singletons.
        let c = compute_bpa(&[0.2, 0.8], EtaWeighting::Paper);
        assert!(close(c[H1], 0.8 * 0.278072), "{c:?}");
    }

    #[test]
    fn gosper_enumerates_each_level_in_order() {
        for n in 1..=8 {
            for k in 1..=n {
                let got: Vec<u32> = subsets_of_size(n, k).collect();
                let want: Vec<u32> = (1..1u32 << n)
                    .filter(|a| a.count_ones() as usize == k)
                    .collect();
                assert_eq!(got, want, "n={n} k={k}");
            }
        }
        assert_eq!(
            subsets_of_size(20, 20).collect::<Vec<_>>(),
            vec![(1 << 20) - 1]
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(192))]
        #[test]
        fn fast_matches_the_literal_loop(raw in proptest::collection::vec(
                            prop_oneof![3 => 0.0f64..1.0, 1 => Just(0.0)], 1..=8),
                        renorm in any::<bool>()) {
            let phi = normalised(raw);
            let w = if renorm { EtaWeighting::Renormalised } else { EtaWeighting::Paper };
            let fast = compute_bpa(&phi, w);
            let slow = reference(&phi, w, BpaReading::MassConserving);
            for (a, (x, y)) in fast.iter().zip(&slow).enumerate() {
                prop_assert!((x - y).abs() < 1e-12, "set {}: {} vs {}", a, x, y);
            }
        }

        #[test]
        fn printed_matches_its_literal_loop_and_is_valid(raw in proptest::collection::vec(
                            prop_oneof![3 => 0.0f64..1.0, 1 => Just(0.0)], 1..=8),
                        renorm in any::<bool>()) {
            let phi = normalised(raw);
            let w = if renorm { EtaWeighting::Renormalised } else { EtaWeighting::Paper };
            let fast = compute_bpa_as(&phi, w, BpaReading::Printed);
            let slow = reference(&phi, w, BpaReading::Printed);
            for (a, (x, y)) in fast.iter().zip(&slow).enumerate() {
                prop_assert!((x - y).abs() < 1e-12, "set {}: {} vs {}", a, x, y);
            }
            prop_assert_eq!(fast[0], 0.0);
            prop_assert!(fast.iter().all(|&x| x.is_finite() && x >= 0.0), "{:?}", fast);
            prop_assert!((fast.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            prop_assert!(Mass::from_dense(phi.len(), fast).is_ok());
        }

        #[test]
        fn bpa_is_valid(raw in proptest::collection::vec(
                            prop_oneof![3 => 0.0f64..1.0, 1 => Just(0.0), 1 => 0.0f64..1e-9], 1..=10),
                        renorm in any::<bool>()) {
            let phi = normalised(raw);
            let w = if renorm { EtaWeighting::Renormalised } else { EtaWeighting::Paper };
            let m = compute_bpa(&phi, w);
            prop_assert_eq!(m.len(), 1usize << phi.len());
            prop_assert_eq!(m[0], 0.0);
            prop_assert!(m.iter().all(|&x| x.is_finite() && x >= 0.0), "{:?}", m);
            let s: f64 = m.iter().sum();
            prop_assert!((s - 1.0).abs() < 1e-12, "sum {}", s);
            // The engine accepts it.
            prop_assert!(Mass::from_dense(phi.len(), m).is_ok());
        }
    }
}
