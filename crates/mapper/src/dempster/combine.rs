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
/// (2-core Xeon, `examples/ds_combine.rs` and `benches/dempster.rs`); only the ratios matter,
/// and a wrong guess costs at most a small factor near the crossovers.
fn costs(frame: usize, nnz1: usize, nnz2: usize) -> [(Path, f64); 3] {
    let n = frame as f64;
    let size = (1usize << frame) as f64;
    let products = (nnz1 as f64) * (nnz2 as f64);
    let log_p = products.max(2.0).log2();
    // Beyond 2^16 elements (512 KiB) the arrays leave L2 and every sweep is slower.
    let out_of_l2 = (n - 16.0).max(0.0);
    [
        // ~0.3·n ns per element for the three transforms, copies and finishing sweeps.
        (Path::Dense, 500.0 + size * (3.0 * n + 6.0 * out_of_l2)),
        // ~(2 + 1.1·log2 P) ns per product: push, sort, merge.
        (Path::PairwiseSorted, 200.0 + products * (20.0 + 11.0 * log_p)),
        // ~1.5 ns per product scattered (~2 ns out of L2), ~1.3 ns per element to clear, sum
        // and normalise.
        (
            Path::PairwiseScatter,
            300.0 + products * (15.0 + 5.0 * f64::from(frame > 16)) + size * (13.0 + 3.0 * out_of_l2),
        ),
    ]
}

/// The cheapest path for operands with `nnz1`, `nnz2` focal elements over a frame of `frame`.
pub(crate) fn choose_path(frame: usize, nnz1: usize, nnz2: usize) -> Path {
    let c = costs(frame, nnz1, nnz2);
    let mut best = c[0];
    for &x in &c[1..] {
        if x.1 < best.1 {
            best = x;
        }
    }
    best.0
}

/// The cheaper accumulator when the pairwise path is forced.
pub(crate) fn pairwise_accumulator(frame: usize, nnz1: usize, nnz2: usize) -> Accumulate {
    let c = costs(frame, nnz1, nnz2);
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
        let path = choose_path(self.frame, self.focal_count, other.focal_count);
        self.combine_via(other, path)
    }

    /// The path [`Mass::combine`] takes for these operands (for benches and reports).
    #[doc(hidden)]
    pub fn chosen_path(&self, other: &Mass) -> Path {
        choose_path(self.frame, self.focal_count, other.focal_count)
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
