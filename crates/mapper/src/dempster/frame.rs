//! Operations that change the frame of discernment: expansion by a new hypothesis (eq. 5),
//! conditioning that rejects a hypothesis (Sec. III, structural mismatch) and the nth-lap merge
//! (Sec. V-B).

use super::mass::{check_frame, sort_and_merge, Combination, Mass, Repr};
use super::{DsError, Set, CONFLICT_TOL, MAX_FRAME};

/// Removes bit `e` from `a` and shifts the higher bits down by one.
#[inline]
pub(crate) fn remove_bit(a: Set, e: usize) -> Set {
    let low = a & ((1 << e) - 1);
    let high = (a >> (e + 1)) << e;
    low | high
}

impl Mass {
    /// Moves every focal element A to `f(A)` in a frame of size `new_frame`, summing collisions.
    /// Mass that lands on ∅ is returned as the conflict and normalised away.
    fn remap(&self, new_frame: usize, f: impl Fn(Set) -> Set) -> Result<Combination, DsError> {
        match &self.repr {
            Repr::Dense(v) => {
                let mut out = vec![0.0; 1usize << new_frame];
                for (a, &m) in v.iter().enumerate() {
                    if m > 0.0 {
                        out[f(a as Set) as usize] += m;
                    }
                }
                let conflict = std::mem::take(&mut out[0]);
                // Mass is only renormalised when some of it was lost to ∅: expansion and merge
                // move masses exactly.
                if conflict > 0.0 {
                    let norm = super::mass::sum_f64(&out);
                    if norm <= CONFLICT_TOL {
                        return Err(DsError::TotalConflict);
                    }
                    let inv = 1.0 / norm;
                    for x in out.iter_mut() {
                        *x *= inv;
                    }
                }
                Ok(Combination {
                    mass: Mass::from_dense_trusted(new_frame, out),
                    conflict,
                })
            }
            Repr::Sparse(fs) => {
                let mut conflict = 0.0;
                let mut out = Vec::with_capacity(fs.len());
                for &(a, m) in fs {
                    let b = f(a);
                    if b == 0 {
                        conflict += m;
                    } else {
                        out.push((b, m));
                    }
                }
                sort_and_merge(&mut out);
                let mass = if conflict > 0.0 {
                    Mass::from_sparse_unnormalised(new_frame, out)?
                } else {
                    Mass::from_sparse_trusted(new_frame, out)
                };
                Ok(Combination { mass, conflict })
            }
        }
    }

    /// Frame expansion (eq. 5): adds a hypothesis with bit index `frame_size()`; every focal
    /// element A with N ∈ A moves to A ∪ {new}, the others keep their mass. Preserves Pl of every
    /// old element and gives Pl(new) = Pl(N). `FrameFull` when |Θ| is already [`MAX_FRAME`].
    pub fn expand(&self) -> Result<Mass, DsError> {
        let n = self.frame;
        if n + 1 > MAX_FRAME {
            return Err(DsError::FrameFull { limit: MAX_FRAME });
        }
        let new_bit: Set = 1 << n;
        // eq. 5: m^k(A ∪ {H_k}) = m^{k-1}(A) for N ∈ A.
        Ok(self
            .remap(n + 1, |a| if a & 1 != 0 { a | new_bit } else { a })?
            .mass)
    }

    /// Rejects hypothesis `element` (>= 1): Dempster conditioning on Θ \ {element}. Every focal
    /// element loses `element`; what lands on ∅ is the conflict (returned) and is normalised
    /// away (`TotalConflict` if that is all of the mass); then bit `element` is removed and the
    /// higher bits shift down by one, so the frame shrinks by 1.
    ///
    /// Errors: `ElementOutsideFrame` if `element >= frame_size()`, `NoneElement` for element 0
    /// (N cannot be rejected).
    pub fn condition_remove(&self, element: usize) -> Result<Combination, DsError> {
        self.check_removable(element)?;
        self.remap(self.frame - 1, |a| remove_bit(a, element))
    }

    /// nth-lap merge (Sec. V-B): every focal element A containing `from` maps to
    /// (A \ {from}) ∪ {into}; then bit `from` is removed and the higher bits shift down, so the
    /// frame shrinks by 1 (`into` is renumbered too if `into > from`).
    ///
    /// Errors: `ElementOutsideFrame` for an index outside the frame, `NoneElement` for
    /// `from == 0`, `SameElement` for `from == into`.
    pub fn merge(&self, from: usize, into: usize) -> Result<Mass, DsError> {
        self.check_removable(from)?;
        if into >= self.frame {
            return Err(DsError::ElementOutsideFrame {
                element: into,
                frame: self.frame,
            });
        }
        if from == into {
            return Err(DsError::SameElement { element: from });
        }
        let (fb, ib): (Set, Set) = (1 << from, 1 << into);
        Ok(self
            .remap(self.frame - 1, |a| {
                let a = if a & fb != 0 { (a & !fb) | ib } else { a };
                remove_bit(a, from)
            })?
            .mass)
    }

    fn check_removable(&self, element: usize) -> Result<(), DsError> {
        if element >= self.frame {
            return Err(DsError::ElementOutsideFrame {
                element,
                frame: self.frame,
            });
        }
        if element == 0 {
            return Err(DsError::NoneElement);
        }
        // element >= 1 implies frame >= 2, so the result has frame >= 1.
        check_frame(self.frame - 1)
    }
}
