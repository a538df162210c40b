//! Sparse pairwise combination: Dempster's rule (eq. 3) evaluated literally over the focal
//! elements, O(|F₁|·|F₂|·log) — the fast path when both operands have few focal elements.

use super::mass::{sort_and_merge, Combination, Mass, Repr};
use super::{DsError, Set, CONFLICT_TOL};

/// Pairwise Dempster combination of two focal lists over the same frame.
pub(crate) fn combine_pairwise(
    frame: usize,
    f1: &[(Set, f64)],
    f2: &[(Set, f64)],
) -> Result<Combination, DsError> {
    let mut out = Vec::with_capacity(f1.len() * f2.len());
    let mut conflict = 0.0;
    for &(b, x) in f1 {
        for &(c, y) in f2 {
            let a = b & c;
            if a == 0 {
                conflict += x * y;
            } else {
                out.push((a, x * y));
            }
        }
    }
    sort_and_merge(&mut out);
    // 1 − K as the sum of the non-conflicting products: exact terms, no cancellation.
    let norm: f64 = out.iter().map(|&(_, m)| m).sum();
    if norm <= CONFLICT_TOL || !norm.is_finite() {
        return Err(DsError::TotalConflict);
    }
    let mass = Mass::from_sparse_unnormalised(frame, out)?;
    Ok(Combination {
        mass,
        conflict: conflict.clamp(0.0, 1.0),
    })
}

impl Mass {
    /// The focal elements, borrowed when sparse.
    pub(crate) fn focal_slice(&self) -> std::borrow::Cow<'_, [(Set, f64)]> {
        match &self.repr {
            Repr::Sparse(f) => std::borrow::Cow::Borrowed(f),
            Repr::Dense(_) => std::borrow::Cow::Owned(self.focal()),
        }
    }

    /// Forces the sparse (pairwise) path of Dempster's rule. For tests and benches; use
    /// [`Mass::combine`].
    #[doc(hidden)]
    pub fn combine_sparse(&self, other: &Mass) -> Result<Combination, DsError> {
        self.check_same_frame(other)?;
        combine_pairwise(self.frame, &self.focal_slice(), &other.focal_slice())
    }
}
