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

use crate::params::EtaWeighting;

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
pub fn compute_bpa(phi: &[f64], weighting: EtaWeighting) -> Vec<f64> {
    let n = phi.len();
    debug_assert!((1..=20).contains(&n), "frame size {n}");
    let full = 1usize << n;
    let mut m = vec![0.0; full];
    let mut phi: Vec<f64> = phi
        .iter()
        .map(|&p| if p.is_nan() { 0.0 } else { p.max(0.0) })
        .collect();

    // Subsets grouped by cardinality, each group in increasing order (deterministic).
    let mut levels: Vec<Vec<u32>> = (0..=n).map(|_| Vec::new()).collect();
    for a in 1..full as u32 {
        levels[a.count_ones() as usize].push(a);
    }

    let mut one_minus_eta: Vec<f64> = Vec::new();
    let mut bleed = vec![0.0; n];
    let mut members: Vec<f64> = Vec::with_capacity(n);
    // Algorithm 1: for j = |Θ| … 2
    for level in levels.iter().skip(2).rev() {
        one_minus_eta.clear();
        bleed.iter_mut().for_each(|b| *b = 0.0);
        // compute PIC
        for &a in level {
            members.clear();
            let mut bits = a;
            while bits != 0 {
                let i = bits.trailing_zeros() as usize;
                members.push(phi[i]);
                bits &= bits - 1;
            }
            let e = 1.0 - eta(&members, weighting);
            one_minus_eta.push(e);
            let mut bits = a;
            while bits != 0 {
                let i = bits.trailing_zeros() as usize;
                bleed[i] += e;
                bits &= bits - 1;
            }
        }
        // compute normalization constant t_i = max(1, Σ_{A∋i} (1 − η_A))
        let t: Vec<f64> = bleed.iter().map(|&s| s.max(1.0)).collect();
        // compute b.p.a.: m(A) = Σ_{i∈A} Φ_i (1 − η_A) / t_i
        for (&a, &e) in level.iter().zip(&one_minus_eta) {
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
        for i in 0..n {
            phi[i] *= (1.0 - bleed[i] / t[i]).max(0.0);
        }
    }
    // assign remaining mass to singletons
    for (i, &p) in phi.iter().enumerate() {
        m[1usize << i] = p;
    }
    m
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

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(192))]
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
