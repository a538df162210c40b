//! Evidence from one path-length measurement (Sec. III-C): the sets L_i, the goodness of fit z²
//! (eq. 7), the support Φ_i (eq. 8), Φ_0 for N and the normalisation that precedes Algorithm 1.
//!
//! # Which measurements are compared
//! The new measurement ℓ_j is of edge e_j (ending at v_j). Under H_i (a loop of i edges) edge e_j
//! is physical edge ((j − 1) mod i) + 1, so L_i = { ℓ_m : m <= j, (m − 1) ≡ (j − 1) (mod i) } =
//! { ℓ_j, ℓ_{j−i}, ℓ_{j−2i}, … }, the new one included. Evidence is only computed for hypotheses
//! made before v_j (i < j), so |L_i| >= 2.
//!
//! # Fit
//! ℓ̂ = mean of L_i; σ̂ = the error model at ℓ̂ (σ% · ℓ̂ in the paper, plus the optional floor);
//! z² = Σ (ℓ_m − ℓ̂)² / σ̂² (eq. 7); Φ_i = P(χ²_n > z²), n = |L_i| (eq. 8, as printed) or |L_i| − 1
//! ([`ChiSquareDof`]).
//!
//! # Normalisation
//! Φ_0 = 1 − max_{i>0} Φ_i, then every Φ (Φ_0 included) is divided by their sum. Since
//! Φ_0 + max Φ_i = 1 the sum is >= 1, so the normalisation is always defined; when every Φ_i is 0,
//! Φ_0 = 1 and the evidence says "none of the hypotheses".

use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF};

use crate::odometry::OdometryModel;
use crate::params::ChiSquareDof;

/// Goodness of fit of the measurements L_i of one hypothesis (eqs. 7–8).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fit {
    /// |L_i|.
    pub n: usize,
    /// ℓ̂, the mean of L_i, metres.
    pub mean: f64,
    /// σ̂, the error model at ℓ̂, metres.
    pub sigma: f64,
    /// z² of eq. 7, >= 0 (∞ for non-finite lengths).
    pub z2: f64,
    /// Φ_i of eq. 8, in [0, 1].
    pub phi: f64,
}

/// Indices m of L_i for the measurement of edge e_j under a loop of `loop_length` edges:
/// j, j − k, j − 2k, … >= 1 (newest first). Empty if j = 0 or `loop_length` = 0.
pub fn corresponding_edges(j: usize, loop_length: usize) -> impl Iterator<Item = usize> {
    let step = loop_length.max(1);
    let valid = j >= 1 && loop_length >= 1;
    (0..)
        .map(move |r| j.wrapping_sub(r * step))
        .take_while(move |&m| valid && m >= 1 && m <= j)
}

/// z² and Φ for a set of measurements of one physical edge (eqs. 7–8). Fewer than one measurement
/// gives Φ = 1 (no evidence against); non-finite arithmetic gives z² = ∞ and Φ = 0, never NaN.
///
/// Invariant: z² >= 0 (never NaN) and Φ ∈ [0, 1] for any lengths and any model.
pub fn goodness_of_fit(lengths: &[f64], model: &OdometryModel, dof: ChiSquareDof) -> Fit {
    let n = lengths.len();
    if n == 0 {
        return Fit {
            n,
            mean: 0.0,
            sigma: 0.0,
            z2: 0.0,
            phi: 1.0,
        };
    }
    let mean = lengths.iter().sum::<f64>() / n as f64;
    let sigma = model.length_sigma(mean);
    let ss: f64 = lengths.iter().map(|l| (l - mean) * (l - mean)).sum();
    // eq. 7
    let sigma2 = sigma * sigma;
    let z2 = if sigma2.is_normal() {
        ss / sigma2
    } else if sigma > 0.0 {
        // σ̂² underflows (lengths below ~1e-154 m): scale each deviation by σ̂ first, or z² would
        // be 0/0 = NaN. Normal input never takes this branch, so its results are unchanged.
        lengths.iter().map(|l| ((l - mean) / sigma).powi(2)).sum()
    } else if ss == 0.0 {
        0.0
    } else {
        f64::INFINITY
    };
    // Non-finite lengths (∞ − ∞, or NaN with a floor keeping σ̂ normal) make z² NaN: treat them as
    // the worst possible fit, so that z² >= 0 always holds. The mapper refuses such lengths before
    // they get here, so its results are unchanged.
    let z2 = if z2.is_nan() { f64::INFINITY } else { z2 };
    // eq. 8: upper tail of χ² with n (or n − 1) degrees of freedom.
    let phi = chi2_upper_tail(dof.degrees(n), z2);
    Fit {
        n,
        mean,
        sigma,
        z2,
        phi,
    }
}

/// P(χ²_k > x), clamped to [0, 1]; 0 for non-finite or NaN x (never NaN).
pub fn chi2_upper_tail(k: f64, x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return 0.0;
    }
    if x <= 0.0 {
        return 1.0;
    }
    match ChiSquared::new(k) {
        Ok(chi) => {
            let p = chi.sf(x);
            if p.is_nan() {
                0.0
            } else {
                p.clamp(0.0, 1.0)
            }
        }
        Err(_) => 0.0,
    }
}

/// Φ_0 and the normalised Φ's of one measurement, ready for Algorithm 1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NormalisedPhi {
    /// Φ_0 = 1 − max_{i>0} Φ_i, before normalisation.
    pub phi0_raw: f64,
    /// Normalised Φ indexed by frame bit: `phi[0]` is N's, `phi[b]` the hypothesis at bit b.
    /// Every entry is in [0, 1] and they sum to 1.
    pub phi: Vec<f64>,
}

/// Computes Φ_0 and normalises (Sec. III-C); `phi_raw[b − 1]` is Φ of the hypothesis at bit b.
///
/// Invariant: for any input (NaN, negative, > 1 entries included) the output is in [0, 1] and
/// sums to 1, a valid input for Algorithm 1.
pub fn normalise(phi_raw: &[f64]) -> NormalisedPhi {
    let clean = |p: f64| if p.is_nan() { 0.0 } else { p.clamp(0.0, 1.0) };
    let max = phi_raw.iter().copied().map(clean).fold(0.0, f64::max);
    let phi0_raw = 1.0 - max;
    let mut phi = Vec::with_capacity(phi_raw.len() + 1);
    phi.push(phi0_raw);
    phi.extend(phi_raw.iter().copied().map(clean));
    let sum: f64 = phi.iter().sum();
    // sum >= 1 by construction (Φ_0 + max Φ_i = 1).
    for p in &mut phi {
        *p /= sum;
    }
    NormalisedPhi { phi0_raw, phi }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn l_i_follows_the_loop() {
        // Loop of 4 edges, measurement of e_9: e_9, e_5, e_1.
        assert_eq!(corresponding_edges(9, 4).collect::<Vec<_>>(), vec![9, 5, 1]);
        assert_eq!(corresponding_edges(8, 4).collect::<Vec<_>>(), vec![8, 4]);
        assert_eq!(corresponding_edges(3, 4).collect::<Vec<_>>(), vec![3]);
        assert_eq!(corresponding_edges(0, 4).count(), 0);
        assert_eq!(corresponding_edges(5, 0).count(), 0);
        // (m − 1) mod i == (j − 1) mod i for every member.
        for j in 1..30 {
            for i in 1..10 {
                for m in corresponding_edges(j, i) {
                    assert_eq!((m - 1) % i, (j - 1) % i);
                }
                assert_eq!(corresponding_edges(j, i).count(), (j - 1) / i + 1);
            }
        }
    }

    #[test]
    fn fit_values() {
        let model = OdometryModel::paper(10.0);
        // Identical measurements: z² = 0, Φ = 1.
        let f = goodness_of_fit(&[2.0, 2.0], &model, ChiSquareDof::N);
        assert_eq!(f.z2, 0.0);
        assert_eq!(f.phi, 1.0);
        // ℓ = (1.9, 2.1): ℓ̂ = 2, σ̂ = 0.2, z² = 2·0.01/0.04 = 0.5; P(χ²₂ > 0.5) = e^{−0.25}.
        let f = goodness_of_fit(&[1.9, 2.1], &model, ChiSquareDof::N);
        assert!((f.z2 - 0.5).abs() < 1e-12);
        assert!((f.phi - (-0.25f64).exp()).abs() < 1e-12, "{}", f.phi);
        // n − 1 = 1 dof: P(χ²₁ > 0.5) = erfc(√0.25) = erfc(0.5).
        let f1 = goodness_of_fit(&[1.9, 2.1], &model, ChiSquareDof::NMinusOne);
        // erfc(0.5) = 0.479500122186953… (statrs' own erfc is only good to ~5e-11, so compare with
        // the true value).
        assert!(
            (f1.phi - 0.479_500_122_186_953_5).abs() < 1e-12,
            "{}",
            f1.phi
        );
        // Wildly different: Φ ≈ 0, not NaN.
        let f = goodness_of_fit(&[1.0, 100.0], &model, ChiSquareDof::N);
        assert!(f.phi >= 0.0 && f.phi < 1e-10);
    }

    #[test]
    fn normalisation() {
        let n = normalise(&[0.9, 0.9]);
        assert!((n.phi0_raw - 0.1).abs() < 1e-15);
        let s: f64 = n.phi.iter().sum();
        assert!((s - 1.0).abs() < 1e-15);
        assert!((n.phi[0] - 0.1 / 1.9).abs() < 1e-15);
        let z = normalise(&[0.0, 0.0, 0.0]);
        assert_eq!(z.phi, vec![1.0, 0.0, 0.0, 0.0]);
        let none = normalise(&[]);
        assert_eq!(none.phi, vec![1.0]);
    }

    proptest! {
        #[test]
        fn phi_is_a_probability(lengths in proptest::collection::vec(1e-6f64..1e3, 1..8),
                                s in 0.001f64..0.5) {
            let model = OdometryModel::paper(100.0 * s);
            for dof in [ChiSquareDof::N, ChiSquareDof::NMinusOne] {
                let f = goodness_of_fit(&lengths, &model, dof);
                prop_assert!((0.0..=1.0).contains(&f.phi));
                prop_assert!(f.z2 >= 0.0);
            }
        }

        #[test]
        fn normalised_phi_sums_to_one(raw in proptest::collection::vec(0.0f64..=1.0, 0..12)) {
            let n = normalise(&raw);
            let s: f64 = n.phi.iter().sum();
            prop_assert!((s - 1.0).abs() < 1e-12);
            prop_assert!(n.phi.iter().all(|p| (0.0..=1.0).contains(p)));
        }
    }
}
