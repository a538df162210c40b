//! Dempster's rule (eq. 3): frame check and the choice between the pairwise paths and the
//! dense commonality path.

use super::mass::{Combination, Mass};
use super::sparse::{combine_pairwise, Accumulate};
use super::{dense, DsError};

/// The ways [`Mass::combine`] can evaluate Dempster's rule; all give the same result up to
/// rounding. Exposed so tests and benches can force each one.
#[doc(hidden)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Path {
    /// Commonality transforms, O(n·2^n).
    Dense,
    /// Pairwise products, accumulated by sorting: O(|F₁||F₂| log).
    PairwiseSorted,
    /// Pairwise products, accumulated in a dense array: O(|F₁||F₂| + 2^n).
    PairwiseScatter,
}

/// Estimated cost of each path in units of 0.1 ns, fitted to timings on the development machine
/// (2-core Xeon, L2 2 MiB; see the module docs for the numbers). Only the ratios matter, and a
/// wrong guess costs at most a small factor near a crossover. `big_is_dense`: the operand with
/// more focal elements is stored dense (the scatter path then sweeps it in order).
fn costs(frame: usize, nnz1: usize, nnz2: usize, big_is_dense: bool) -> [(Path, f64); 3] {
    let n = frame as f64;
    let size = (1usize << frame) as f64;
    let products = (nnz1 as f64) * (nnz2 as f64);
    let log_p = products.max(2.0).log2();
    // Beyond 2^16 elements (512 KiB) the arrays leave L2 and every sweep is slower.
    let out_of_l2 = (n - 16.0).max(0.0);
    // Scattered products hit an array that fits L1 (n <= 13), or sweep it in order when the
    // big operand is dense; otherwise they are cache misses.
    let scatter_product = if frame <= 13 || big_is_dense {
        12.0
    } else {
        50.0 + 60.0 * out_of_l2
    };
    [
        // ~(2 + 0.17·n) ns per element: three transforms, copies and finishing sweeps.
        (
            Path::Dense,
            300.0 + size * (20.0 + 1.7 * n + 8.0 * out_of_l2),
        ),
        // ~(5 + 0.5·log2 P) ns per product: push, sort, merge.
        (
            Path::PairwiseSorted,
            500.0 + products * (50.0 + 5.0 * log_p),
        ),
        // ~1.4 ns per element to clear, sum and normalise, plus the products.
        (
            Path::PairwiseScatter,
            300.0 + size * (14.0 + out_of_l2) + products * scatter_product,
        ),
    ]
}

/// The cheapest path for these operands.
pub(crate) fn choose_path(a: &Mass, b: &Mass) -> Path {
    let big_is_dense = if a.focal_count >= b.focal_count {
        a.is_dense()
    } else {
        b.is_dense()
    };
    let c = costs(a.frame, a.focal_count, b.focal_count, big_is_dense);
    let mut best = c[0];
    for &x in &c[1..] {
        if x.1 < best.1 {
            best = x;
        }
    }
    best.0
}

/// The cheaper accumulator when the pairwise path is forced.
pub(crate) fn pairwise_accumulator(a: &Mass, b: &Mass) -> Accumulate {
    let big_is_dense = a.is_dense() || b.is_dense();
    let c = costs(a.frame, a.focal_count, b.focal_count, big_is_dense);
    if c[1].1 <= c[2].1 {
        Accumulate::Sorted
    } else {
        Accumulate::Scatter
    }
}

impl Mass {
    pub(crate) fn check_same_frame(&self, other: &Mass) -> Result<(), DsError> {
        if self.frame != other.frame {
            return Err(DsError::FrameMismatch {
                left: self.frame,
                right: other.frame,
            });
        }
        Ok(())
    }

    /// Dempster's rule of combination (eq. 3): m₁ ⊕ m₂ and the conflict K. Evaluated pairwise
    /// when |F₁|·|F₂| is well below n·2^n, through the commonality transforms otherwise.
    /// `FrameMismatch` for different frames, `TotalConflict` when 1 − K <= 1e-12.
    pub fn combine(&self, other: &Mass) -> Result<Combination, DsError> {
        self.check_same_frame(other)?;
        let path = choose_path(self, other);
        self.combine_via(other, path)
    }

    /// The path [`Mass::combine`] takes for these operands (for benches and reports).
    #[doc(hidden)]
    pub fn chosen_path(&self, other: &Mass) -> Path {
        choose_path(self, other)
    }

    /// Dempster's rule by a given [`Path`]. For tests and benches; use [`Mass::combine`].
    #[doc(hidden)]
    pub fn combine_via(&self, other: &Mass, path: Path) -> Result<Combination, DsError> {
        self.check_same_frame(other)?;
        match path {
            Path::Dense => dense::combine_dense(self, other),
            Path::PairwiseSorted | Path::PairwiseScatter => {
                let how = if path == Path::PairwiseSorted {
                    Accumulate::Sorted
                } else {
                    Accumulate::Scatter
                };
                // The longer list in the outer loop: fewer, longer inner loops.
                let (a, b) = if self.focal_count >= other.focal_count {
                    (self, other)
                } else {
                    (other, self)
                };
                combine_pairwise(a, b, how)
            }
        }
    }
}
