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
//! The engine chooses, after every operation: a mass is kept sparse when at most 1 in 8
//! subsets is focal (so it needs at most a quarter of the dense memory, and Bel / Pl / mass
//! queries are O(|F|) or O(log |F|)), dense otherwise. The choice is invisible to callers
//! except through [`Mass::is_dense`] and speed.
//!
//! # Invariants (checked by constructors, preserved by every operation, property-tested)
//! m(∅) = 0; every m(A) >= 0; Σ m(A) = 1 within 1e-9; every focal set ⊆ Θ;
//! 1 <= |Θ| <= [`MAX_FRAME`]. Consequently 0 <= Bel(A) <= Pl(A) <= 1.
//!
//! # Algorithms and complexity (n = |Θ|, F = set of focal elements)
//! - Bel(A) = Σ_{B ⊆ A} m(B) (eq. 1): dense O(2^|A|) by enumerating the subsets of A,
//!   sparse O(|F|). Pl(A) = 1 − Bel(Θ \ A) (eq. 2): dense O(2^(n−|A|)), sparse O(|F|).
//! - Dempster's rule (eq. 3), [`Mass::combine`], three paths with identical results (up to
//!   rounding, property-tested to 1e-9):
//!   - *pairwise, sorted*: all |F₁|·|F₂| intersections B ∩ C; products landing on ∅ add up to
//!     the conflict K, the rest are sorted by set and merged, then divided by 1 − K.
//!     O(|F₁||F₂| log(|F₁||F₂|)), independent of 2^n: the path for few focal elements.
//!   - *pairwise, scattered*: the same products added into a dense array of 2^n.
//!     O(|F₁||F₂| + 2^n): the path for a tiny operand against a large one, e.g. a simple
//!     support function (eq. 6) against a dense global b.p.a.
//!   - *dense, through the commonality function* (Kennes & Smets, 1990): q(A) = Σ_{B ⊇ A} m(B)
//!     by an in-place superset zeta (fast Möbius) transform, n butterfly passes, O(n·2^n);
//!     the unnormalised conjunctive combination has commonality q₁₂ = q₁·q₂; the inverse
//!     (Möbius) transform gives m₁₂, whose m₁₂(∅) is K; the non-empty part is divided by 1 − K.
//!     O(n·2^n) time against O(4^n) for the literal rule, and two arrays of 2^n f64s (one is a
//!     per-thread scratch buffer, reused). The butterflies are blocked for the caches: the low
//!     12 bits on 32 KiB blocks, the next 3 on 256 KiB blocks where the product and the low
//!     inverse bits are done too, the high bits in radix-8 sweeps, so an n = 20 transform
//!     sweeps main memory 3 times instead of 20.
//!
//!   The path is chosen per call from the cached focal counts with a cost model fitted to
//!   timings on the development machine (per product: ~5–11 ns sorted, ~1–5 ns scattered; per
//!   subset: ~1.4 ns to scatter-accumulate, ~(2 + 0.17·n) ns for the dense path).
//!
//!   Measured with `benches/dempster.rs` (2-core Xeon, shared with parallel builds, so these
//!   are upper bounds): two dense masses combined in 3.6 µs at n = 10, 0.36 ms at n = 16,
//!   8.8 ms at n = 20; pairwise 0.3–0.9 µs for 8 × 8 focal elements, 9–17 µs for 32 × 32; a
//!   dense global mass ⊕ a simple support function 4.1 ms at n = 20 (scatter path).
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
//!   NaN. 1 − K is computed as the sum of the non-conflicting part, not as 1 minus the computed
//!   K, to avoid cancellation when K is close to 1.
//! - The inverse transform computes each m₁₂(A) as an alternating sum of commonalities in
//!   [0, 1]; a subset whose exact mass is 0 comes out as ± a few ulps (<= ~1e-14 at n = 20).
//!   Results below 1e-12 are set to 0 (so masses stay >= 0 and exact zeros stay zero, which
//!   keeps sparse results sparse), and the result is renormalised by the sum of what is left.
//!   A genuine unnormalised mass below 1e-12 is below the resolution of the transform and is
//!   dropped with it; so, on the dense path, a hypothesis whose every focal superset has fallen
//!   below 1e-12 is ruled out for good (no later evidence can bring mass back to it). Because
//!   the error is absolute, the dense path's relative accuracy is about 1e-14 / (1 − K): it
//!   degrades under near-total conflict; the pairwise paths have no cancellation and drop
//!   nothing but exact zeros.
//! - Input masses in [−1e-12, 0) are rounding noise and are clamped to 0; input totals within
//!   1e-9 of 1 are renormalised to 1.
//!
//! # Limit on |Θ|
//! [`MAX_FRAME`] = 20 is a hard limit: a dense mass is 2^20 f64s = 8 MiB and a dense
//! combination needs two such buffers (the result and an 8 MiB per-thread scratch), so memory
//! stays bounded; constructors reject larger frames with [`DsError::FrameFull`], and
//! [`Mass::expand`] returns it at the limit; the mapper decides what to do then.
//!
//! # Example
//! ```
//! use cornerbot_mapper::dempster::{Mass, Set};
//! const N: Set = 0b01;
//! const H1: Set = 0b10;
//! // Before any hypothesis Θ = {N}; the first hypothesis expands it (eq. 5) ...
//! let global = Mass::vacuous(1)?.expand()?;
//! assert_eq!(global.theta(), N | H1);
//! // ... and eq. 6's initial support for H1 is combined in by Dempster's rule (eq. 3).
//! let support = Mass::simple_support(2, H1, 0.4)?;
//! let evidence = Mass::from_focal(2, [(H1, 0.5), (N, 0.2), (N | H1, 0.3)])?;
//! let c = global.combine(&support)?.mass.combine(&evidence)?;
//! assert!((c.conflict - 0.2 * 0.4).abs() < 1e-12);
//! assert!(c.mass.bel(H1) <= c.mass.pl(H1));
//! # Ok::<(), cornerbot_mapper::dempster::DsError>(())
//! ```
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
pub use combine::Path;
#[doc(hidden)]
pub use dense::{mobius_superset, zeta_superset};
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
