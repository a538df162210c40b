//! Pairwise combination: Dempster's rule (eq. 3) evaluated literally over the focal elements,
//! all |F₁|·|F₂| intersections — the fast path when the operands have few focal elements.
//!
//! The products are accumulated either by sorting them (cost ~|F₁||F₂| log, independent of
//! |Θ|: best when the product count is far below 2^|Θ|) or by scattering them into a dense
//! array of 2^|Θ| (cost |F₁||F₂| + 2^|Θ|, no sort: best when one operand is tiny and the other
//! large, e.g. a simple support function (eq. 6) against a dense global b.p.a.).

use super::mass::{Combination, Mass, Repr};
use super::{DsError, Set, CONFLICT_TOL};

/// How pairwise products are accumulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Accumulate {
    /// Collect `(A, product)`, sort by A, merge duplicates.
    Sorted,
    /// Add each product into a dense array of 2^|Θ|.
    Scatter,
}

/// Pairwise Dempster combination of two focal lists over the same frame.
/// The operand with more focal elements should be `big` (outer loop, never materialised as a
/// focal list when dense).
pub(crate) fn combine_pairwise(
    big: &Mass,
    small: &Mass,
    how: Accumulate,
) -> Result<Combination, DsError> {
    debug_assert_eq!(big.frame, small.frame);
    let small_focal = small.focal_slice();
    match how {
        Accumulate::Sorted => pairwise_sorted(big.frame, &big.focal_slice(), &small_focal),
        Accumulate::Scatter => pairwise_scatter(big, &small_focal),
    }
}

fn pairwise_sorted(
    frame: usize,
    f1: &[(Set, f64)],
    f2: &[(Set, f64)],
) -> Result<Combination, DsError> {
    let cap = f1.len() * f2.len();
    // Sort keys `set << 32 | index of the product`: plain u64s sort several times faster
    // than (Set, f64) pairs, and the index makes the order (and so the sums) deterministic.
    let mut keys: Vec<u64> = Vec::with_capacity(cap);
    let mut products: Vec<f64> = Vec::with_capacity(cap);
    let mut conflict = 0.0;
    for &(b, x) in f1 {
        for &(c, y) in f2 {
            let a = b & c;
            let p = x * y;
            if a == 0 {
                conflict += p;
            } else {
                keys.push((u64::from(a) << 32) | products.len() as u64);
                products.push(p);
            }
        }
    }
    keys.sort_unstable();
    let mut out: Vec<(Set, f64)> = Vec::with_capacity(keys.len());
    for k in keys {
        let (a, p) = ((k >> 32) as Set, products[(k & 0xffff_ffff) as usize]);
        match out.last_mut() {
            Some(last) if last.0 == a => last.1 += p,
            _ => out.push((a, p)),
        }
    }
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

fn pairwise_scatter(big: &Mass, f2: &[(Set, f64)]) -> Result<Combination, DsError> {
    let frame = big.frame;
    let mut out = vec![0.0f64; 1usize << frame];
    big.for_each_focal(|b, x| {
        for &(c, y) in f2 {
            out[(b & c) as usize] += x * y;
        }
    });
    let conflict = std::mem::take(&mut out[0]);
    // Sums of non-negative products: no rounding noise to clamp.
    let mut norm = 0.0;
    let mut nnz = 0usize;
    for &x in &out {
        norm += x;
        nnz += usize::from(x > 0.0);
    }
    if norm <= CONFLICT_TOL || !norm.is_finite() {
        return Err(DsError::TotalConflict);
    }
    let inv = 1.0 / norm;
    for x in out.iter_mut() {
        *x *= inv;
    }
    Ok(Combination {
        mass: Mass::from_dense_counted(frame, out, nnz),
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

    /// Calls `f(A, m(A))` for every focal element, in increasing order of A.
    pub(crate) fn for_each_focal(&self, mut f: impl FnMut(Set, f64)) {
        match &self.repr {
            Repr::Sparse(fs) => fs.iter().for_each(|&(a, m)| f(a, m)),
            Repr::Dense(v) => {
                for (a, &m) in v.iter().enumerate() {
                    if m > 0.0 {
                        f(a as Set, m);
                    }
                }
            }
        }
    }

    /// Forces the pairwise path of Dempster's rule (with the cheaper accumulator). For tests
    /// and benches; use [`Mass::combine`].
    #[doc(hidden)]
    pub fn combine_sparse(&self, other: &Mass) -> Result<Combination, DsError> {
        self.check_same_frame(other)?;
        let how = super::combine::pairwise_accumulator(self, other);
        let path = match how {
            Accumulate::Sorted => super::Path::PairwiseSorted,
            Accumulate::Scatter => super::Path::PairwiseScatter,
        };
        self.combine_via(other, path)
    }
}
