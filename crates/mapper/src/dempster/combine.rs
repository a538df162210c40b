//! Dempster's rule (eq. 3): frame check and the choice between the sparse pairwise path and the
//! dense commonality path.

use super::mass::{Combination, Mass};
use super::{dense, sparse, DsError};

/// Pairwise cost per product (push, sort, merge) in units of one dense butterfly step; measured
/// with the `dempster` bench (see the module docs).
const PAIRWISE_COST: usize = 16;

/// Whether Dempster's rule on operands with `nnz1`, `nnz2` focal elements over a frame of size
/// `frame` is cheaper pairwise (|F₁|·|F₂| products) than through the transforms (~n·2^n).
pub(crate) fn prefer_pairwise(frame: usize, nnz1: usize, nnz2: usize) -> bool {
    let dense_cost = frame.max(1) << frame;
    nnz1.saturating_mul(nnz2).saturating_mul(PAIRWISE_COST) <= dense_cost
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

    /// Dempster's rule of combination (eq. 3): m₁ ⊕ m₂ and the conflict K. Picks the sparse
    /// pairwise path when |F₁|·|F₂| is well below n·2^n, the dense commonality path otherwise.
    /// `FrameMismatch` for different frames, `TotalConflict` when 1 − K <= 1e-12.
    pub fn combine(&self, other: &Mass) -> Result<Combination, DsError> {
        self.check_same_frame(other)?;
        if prefer_pairwise(self.frame, self.focal_count, other.focal_count) {
            sparse::combine_pairwise(self.frame, &self.focal_slice(), &other.focal_slice())
        } else {
            dense::combine_dense(self, other)
        }
    }
}
