//! Loop-closing hypotheses (Sec. III-A): when to make H_k ≡ "v_k = v_0" (same corner kind and v_0
//! inside the α-confidence region R^α_{v_k,v_0}), and the initial support of eq. 6.
//!
//! # The region test
//! R^α is the α-confidence ellipse of the Gaussian U_{v_k,v_0} = N(p_k, Σ_xy). v_0 lies inside it
//! iff d² = Δᵀ Σ_xy⁻¹ Δ <= χ²₂(α) with Δ = p_0 − p_k; for 2 degrees of freedom the quantile is
//! exactly −2 ln(1 − α) (9.2103 at α = 0.99). A singular Σ_xy (e.g. after the first, straight edge,
//! which has no lateral uncertainty) is regularised by adding δ·I with δ = 1e-12·tr Σ_xy + 1e-18 m²:
//! far below any physical variance, it keeps d² finite and leaves an offset along a zero-variance
//! direction (correctly) far outside the region.
//!
//! # Identity of a hypothesis
//! At most one hypothesis is made per vertex, so [`HypothesisId`]`(k)` *is* H_k of the paper: the
//! hypothesis made at v_k. Ids are therefore never reused within a run.

use serde::{Deserialize, Serialize};

use crate::disc::disc_probability;
use crate::map::VertexId;
use crate::odometry::PoseEstimate;

/// Stable hypothesis id (never reused within a run). H_k ≡ "v_k = v_0"; the id is k, the index of
/// the vertex where the hypothesis was made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct HypothesisId(pub u32);

impl HypothesisId {
    /// The vertex v_k this hypothesis claims to be v_0.
    pub fn vertex(self) -> VertexId {
        VertexId(self.0)
    }
}

impl std::fmt::Display for HypothesisId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "H{}", self.0)
    }
}

/// χ² quantile with 2 degrees of freedom at level `alpha`: −2 ln(1 − α) (Sec. III-A, R^α).
///
/// Invariant: P(χ²₂ > χ²₂(α)) = 1 − α, increasing in α.
pub fn chi2_2dof_quantile(alpha: f64) -> f64 {
    -2.0 * (-alpha).ln_1p()
}

/// Squared Mahalanobis distance Δᵀ Σ⁻¹ Δ of an offset `delta` under the 2×2 covariance `cov`,
/// with the regulariser of the module header (finite for any finite PSD `cov`).
///
/// Invariant: >= 0 and never NaN, 0 at Δ = 0, quadratic in Δ, ∝ 1/scale of Σ, rotation invariant.
pub fn mahalanobis2(delta: [f64; 2], cov: [[f64; 2]; 2]) -> f64 {
    let tr = cov[0][0] + cov[1][1];
    let reg = 1e-12 * tr.max(0.0) + 1e-18;
    let a = cov[0][0] + reg;
    let b = 0.5 * (cov[0][1] + cov[1][0]);
    let c = cov[1][1] + reg;
    let det = a * c - b * b;
    let d2 = if det > 0.0 {
        (c * delta[0] * delta[0] - 2.0 * b * delta[0] * delta[1] + a * delta[1] * delta[1]) / det
    } else {
        f64::INFINITY
    };
    if d2.is_nan() {
        f64::INFINITY
    } else {
        d2.max(0.0)
    }
}

/// Outcome of the region test of Sec. III-A for one vertex.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegionTest {
    /// d² of v_0 under U_{v_k,v_0}.
    pub mahalanobis2: f64,
    /// χ²₂(α).
    pub threshold: f64,
    /// d² <= threshold: v_0 ∈ R^α_{v_k,v_0}.
    pub inside: bool,
}

/// Is v_0 (the origin) inside the α-confidence region of the vertex with pose `pose`? (Sec. III-A)
pub fn start_in_region(pose: &PoseEstimate, alpha: f64) -> RegionTest {
    let p = pose.position();
    let d2 = mahalanobis2([-p[0], -p[1]], pose.position_covariance());
    let threshold = chi2_2dof_quantile(alpha);
    RegionTest {
        mahalanobis2: d2,
        threshold,
        inside: d2 <= threshold,
    }
}

/// Initial support of a new hypothesis made at a vertex with pose `pose` (eq. 6): the probability
/// that v_0 lies within `r_star` of the vertex, i.e. P(|X| <= r*) for X ~ N(p_k − p_0, Σ_xy).
pub fn initial_support(pose: &PoseEstimate, r_star: f64) -> f64 {
    disc_probability(pose.position(), pose.position_covariance(), r_star)
}

/// What eventually happened to a hypothesis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "fate", rename_all = "snake_case")]
pub enum Fate {
    /// Still in the frame of discernment (also: still there when another one was accepted).
    Live,
    /// Accepted as the loop closure (Sec. III-D) when the robot was at `at`.
    Accepted {
        /// Vertex at which the decision was made.
        at: VertexId,
    },
    /// Rejected by a structural mismatch at `at`.
    Rejected {
        /// Vertex whose kind contradicted the hypothesis.
        at: VertexId,
    },
    /// Merged into `into` as an nth-lap hypothesis (Sec. V-B) at `at`.
    Merged {
        /// The earlier hypothesis that received this one's belief.
        into: HypothesisId,
        /// Vertex at which the merge happened.
        at: VertexId,
    },
    /// Dropped as the least plausible hypothesis when the frame was full, at `at`.
    Dropped {
        /// Vertex at which it was dropped.
        at: VertexId,
    },
}

/// Every hypothesis ever made, with how it was made and what became of it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HypothesisRecord {
    /// Its id (H_k).
    pub hypothesis: HypothesisId,
    /// The vertex v_k hypothesised to be v_0.
    pub vertex: VertexId,
    /// Loop length in edges (k).
    pub loop_length: usize,
    /// d² of v_0 under U_{v_k,v_0} when it was made.
    pub mahalanobis2: f64,
    /// m({H_k}) of eq. 6.
    pub initial_support: f64,
    /// What became of it.
    pub fate: Fate,
}

/// A live hypothesis and the current global belief in it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HypothesisState {
    /// Its id (H_k).
    pub hypothesis: HypothesisId,
    /// The vertex v_k hypothesised to be v_0.
    pub vertex: VertexId,
    /// Bel({H_k}) (eq. 1).
    pub bel: f64,
    /// Pl({H_k}) (eq. 2).
    pub pl: f64,
    /// Loop length in edges (k; after an nth-lap merge, the surviving, shorter loop's).
    pub loop_length: usize,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::odometry::OdometryModel;
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn quantile_matches_statrs() {
        let chi = ChiSquared::new(2.0).unwrap();
        for a in [0.5, 0.9, 0.95, 0.99, 0.999] {
            let q = chi2_2dof_quantile(a);
            assert!((q - chi.inverse_cdf(a)).abs() < 1e-8 * q, "{a}");
        }
        assert!((chi2_2dof_quantile(0.99) - 9.210_340_371_976_18).abs() < 1e-12);
    }

    #[test]
    fn mahalanobis_basic_and_singular() {
        assert!((mahalanobis2([2.0, 0.0], [[4.0, 0.0], [0.0, 1.0]]) - 1.0).abs() < 1e-9);
        assert!((mahalanobis2([0.0, 2.0], [[4.0, 0.0], [0.0, 1.0]]) - 4.0).abs() < 1e-9);
        // Singular: offset along the variance direction is finite, across it is huge but finite.
        let along = mahalanobis2([0.3, 0.0], [[0.09, 0.0], [0.0, 0.0]]);
        assert!((along - 1.0).abs() < 1e-9, "{along}");
        let across = mahalanobis2([0.0, 0.3], [[0.09, 0.0], [0.0, 0.0]]);
        assert!(across.is_finite() && across > 1e9);
        assert!(mahalanobis2([0.0, 0.0], [[0.0; 2]; 2]) == 0.0);
        assert!(!mahalanobis2([1.0, 0.0], [[f64::NAN, 0.0], [0.0, 1.0]]).is_nan());
    }

    #[test]
    fn region_contains_start_exactly_after_a_closed_square() {
        let m = OdometryModel::paper(5.0);
        let mut p = PoseEstimate::origin();
        for k in 1..=4 {
            p = p.propagate(3.0, FRAC_PI_2, &m);
            let t = start_in_region(&p, 0.99);
            assert_eq!(t.inside, k == 4, "k={k} d2={}", t.mahalanobis2);
        }
        let s = initial_support(&p, 0.5);
        assert!(s > 0.0 && s < 1.0, "{s}");
    }
}
