//! Dempster-Shafer engine: basic probability assignments over the loop-closing frame
//! Θ = {N, H_1, …, H_k} and the operations the mapper needs (Sec. II–III, V-B of Beevers &
//! Huang, ICRA 2005).
//!
//! # Representation
//! A subset of Θ is a [`Set`], a `u32` bitmask: bit 0 is N ("none of the current hypotheses"),
//! bit i >= 1 the i-th live hypothesis, so 2^Θ is `0 .. 2^|Θ|` and ∩, ∪, complement are `&`,
//! `|`, `!` (masked by [`Mass::theta`]). A [`Mass`] (b.p.a.) is stored either
//! - **dense**: a `Vec<f64>` of all 2^|Θ| masses, index = set (8 MiB at |Θ| = 20), or
//! - **sparse**: the focal elements `(A, m(A))`, strictly increasing in A, every m(A) > 0.
//!
//! The engine chooses: a mass is kept sparse when at most 1 in 8 subsets is focal (so it
//! needs at most a quarter of the dense memory), dense otherwise. The choice is invisible to
//! callers except through [`Mass::is_dense`] and speed.
//!
//! # Invariants (checked by constructors, preserved by every operation, property-tested)
//! m(∅) = 0; every m(A) >= 0; Σ m(A) = 1 within 1e-9; every focal set ⊆ Θ;
//! 1 <= |Θ| <= [`MAX_FRAME`]. Consequently 0 <= Bel(A) <= Pl(A) <= 1.
//!
//! # Algorithms and complexity (n = |Θ|, F = set of focal elements)
//! - Bel(A) = Σ_{B ⊆ A} m(B) (eq. 1): dense O(2^|A|) by enumerating the subsets of A,
//!   sparse O(|F|). Pl(A) = 1 − Bel(Θ \ A) (eq. 2): dense O(2^(n−|A|)), sparse O(|F|).
//! - Dempster's rule (eq. 3), [`Mass::combine`], two paths:
//!   - *sparse pairwise*: all |F₁|·|F₂| intersections, products on ∅ are the conflict K, the rest
//!     sorted and merged, divided by 1 − K. O(|F₁||F₂| log(|F₁||F₂|)).
//!   - *dense, through the commonality function* (Kennes & Smets, 1990): q(A) = Σ_{B ⊇ A} m(B)
//!     by an in-place superset zeta (fast Möbius) transform, n butterfly passes, O(n·2^n);
//!     the unnormalised conjunctive combination has commonality q₁₂ = q₁·q₂; the inverse
//!     (Möbius) transform gives m₁₂, whose m₁₂(∅) is K; the non-empty part is divided by 1 − K.
//!     Total O(n·2^n) time and 2·2^n f64s of scratch, against O(4^n) for the literal rule.
//!
//!   The path is chosen per call from the cached focal counts: pairwise when
//!   16·|F₁|·|F₂| <= n·2^n, dense otherwise (the factor is the measured cost of one pairwise
//!   product relative to one butterfly step; see `benches/dempster.rs`).
//! - Frame expansion (eq. 5), [`Mass::expand`]: every focal A with N ∈ A moves to A ∪ {H_new};
//!   O(|F|) sparse, O(2^n) dense. Preserves Pl of every old element; Pl(H_new) = Pl(N).
//! - Rejecting a hypothesis, [`Mass::condition_remove`]: Dempster conditioning on Θ \ {H_i}
//!   (A ↦ A \ {H_i}, mass on ∅ is conflict, normalised away), then bit i is removed and the
//!   higher bits shift down.
//! - nth-lap merge (Sec. V-B), [`Mass::merge`]: A ∋ H_from ↦ (A \ {H_from}) ∪ {H_into}, then bit
//!   `from` is removed.
//!
//! # Numerical care
//! - Total conflict (1 − K <= 1e-12, including exactly 0) is [`DsError::TotalConflict`], never
//!   NaN. 1 − K is computed as the sum of the non-conflicting part, not as 1 − K, to avoid
//!   cancellation when K is close to 1.
//! - The inverse transform computes each m₁₂(A) as an alternating sum of commonalities in
//!   [0, 1]; a subset whose exact mass is 0 comes out as ± a few ulps (<= ~1e-14 at n = 20).
//!   Results with |x| < 1e-12 are set to 0 (so masses stay >= 0 and exact zeros stay zero,
//!   which keeps sparse results sparse), and the result is renormalised by the sum of what is
//!   left. A genuine unnormalised mass below 1e-12 is below the resolution of the transform and
//!   is dropped with it. Because the error is absolute, the dense path's relative accuracy is
//!   about 1e-14 / (1 − K): it degrades under near-total conflict; the pairwise path has no
//!   cancellation.
//! - Input masses in [−1e-12, 0) are rounding noise and are clamped to 0; input totals within
//!   1e-9 of 1 are renormalised to 1.
//!
//! # Limit on |Θ|
//! [`MAX_FRAME`] = 20 is a hard limit: a dense mass is 2^20 f64s = 8 MiB and a dense
//! combination needs two such buffers, so memory stays bounded. [`Mass::expand`] returns
//! [`DsError::FrameFull`] at the limit; the mapper decides what to do then.
//!
//! Reference: R. Kennes and P. Smets, "Computational aspects of the Möbius transformation",
//! UAI 1990; the equation numbers are those of `loop-closing-in-topological-maps.md`.

mod combine;
mod dense;
mod error;
mod frame;
mod mass;
mod sparse;

#[doc(hidden)]
pub use dense::{mobius_superset, zeta_superset};
#[doc(hidden)]
pub use combine::Path;
pub use error::DsError;
pub use mass::{Combination, Mass};

/// A subset of the frame Θ as a bitmask: bit 0 = N ("none of the current hypotheses"),
/// bit i (i >= 1) = the i-th live hypothesis. |Θ| = frame size = 1 + number of hypotheses.
pub type Set = u32;

/// Hard limit on |Θ| (dense masses are 2^|Θ| f64s: 8 MiB at 20).
pub const MAX_FRAME: usize = 20;

/// Allowed deviation of an input total from 1 (renormalised away).
const SUM_TOL: f64 = 1e-9;
/// Input masses in [−NEG_TOL, 0) are rounding noise and become 0.
const NEG_TOL: f64 = 1e-12;
/// Transform results below this (absolute, before normalisation) are rounding noise and become 0.
const ZERO_TOL: f64 = 1e-12;
/// 1 − K at or below this is total conflict.
const CONFLICT_TOL: f64 = 1e-12;

/// Θ for a frame of size `frame` (<= 32).
#[inline]
pub(crate) fn theta_of(frame: usize) -> Set {
    if frame >= 32 {
        Set::MAX
    } else {
        (1 << frame) - 1
    }
}

#[cfg(test)]
mod tests;
