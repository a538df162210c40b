//! Dense combination through the commonality function (Kennes & Smets, 1990).
//!
//! q(A) = Σ_{B ⊇ A} m(B) is the superset zeta transform of m; the conjunctive combination of two
//! b.p.a.s multiplies commonalities pointwise, so Dempster's rule (eq. 3) is
//! zeta, zeta, pointwise product, Möbius (inverse zeta), normalise — O(n·2^n) instead of O(4^n).

use super::mass::{Combination, Mass, Repr};
use super::{DsError, CONFLICT_TOL, ZERO_TOL};

/// log2 of the sub-block the lowest bits are done on while it sits in L1 (2^12 f64s = 32 KiB).
const L1_BITS: u32 = 12;
/// log2 of the block the remaining low bits, the product and the low inverse bits are done on
/// while it sits in L2 (2^15 f64s = 256 KiB; two operands = 512 KiB). Bits above it are done in
/// radix-8 passes over the whole array, so a transform at n = 20 sweeps the array 3 times
/// instead of 20.
const L2_BITS: u32 = 15;

/// The 8-point superset zeta (or, with `SUB`, Möbius) transform over the three index bits of
/// `x` (12 additions).
#[inline(always)]
fn bfly8<const SUB: bool>(x: &mut [f64; 8]) {
    for h in [1usize, 2, 4] {
        for a in 0..8 {
            if a & h == 0 {
                if SUB {
                    x[a] -= x[a | h];
                } else {
                    x[a] += x[a | h];
                }
            }
        }
    }
}

/// One butterfly pass along the bit with half-size `h` (`h = 1 << bit`):
/// zeta `lo += hi`, Möbius (`SUB`) `lo -= hi`, for every index without that bit.
#[inline(always)]
fn pass2<const SUB: bool>(q: &mut [f64], h: usize) {
    for chunk in q.chunks_exact_mut(2 * h) {
        let (lo, hi) = chunk.split_at_mut(h);
        for (l, u) in lo.iter_mut().zip(hi.iter()) {
            if SUB {
                *l -= *u;
            } else {
                *l += *u;
            }
        }
    }
}

/// Two butterfly passes at once, along the bits with half-sizes `h` and `2h`: the quarters
/// a0 = A, a1 = A|h, a2 = A|2h, a3 = A|3h of each chunk are updated in one sweep.
#[inline(always)]
fn pass4<const SUB: bool>(q: &mut [f64], h: usize) {
    for chunk in q.chunks_exact_mut(4 * h) {
        let (a01, a23) = chunk.split_at_mut(2 * h);
        let (a0, a1) = a01.split_at_mut(h);
        let (a2, a3) = a23.split_at_mut(h);
        for (((x0, x1), x2), x3) in a0
            .iter_mut()
            .zip(a1.iter_mut())
            .zip(a2.iter_mut())
            .zip(a3.iter())
        {
            if SUB {
                // Inverse: a0 − a1 − a2 + a3, a1 − a3, a2 − a3.
                *x0 = (*x0 - *x1) - (*x2 - *x3);
                *x1 -= *x3;
                *x2 -= *x3;
            } else {
                *x0 = (*x0 + *x1) + (*x2 + *x3);
                *x1 += *x3;
                *x2 += *x3;
            }
        }
    }
}

/// Three butterfly passes at once, along the bits with half-sizes `h`, `2h`, `4h`: the eighths
/// of each chunk are updated in one sweep.
#[inline(always)]
fn pass8<const SUB: bool>(q: &mut [f64], h: usize) {
    for chunk in q.chunks_exact_mut(8 * h) {
        let (a0, rest) = chunk.split_at_mut(h);
        let (a1, rest) = rest.split_at_mut(h);
        let (a2, rest) = rest.split_at_mut(h);
        let (a3, rest) = rest.split_at_mut(h);
        let (a4, rest) = rest.split_at_mut(h);
        let (a5, rest) = rest.split_at_mut(h);
        let (a6, a7) = rest.split_at_mut(h);
        for j in 0..h {
            let mut x = [a0[j], a1[j], a2[j], a3[j], a4[j], a5[j], a6[j], a7[j]];
            bfly8::<SUB>(&mut x);
            // a7 is unchanged by a superset transform.
            a0[j] = x[0];
            a1[j] = x[1];
            a2[j] = x[2];
            a3[j] = x[3];
            a4[j] = x[4];
            a5[j] = x[5];
            a6[j] = x[6];
        }
    }
}

/// Bits 0, 1, 2 on every aligned group of 8 (too short for the sliced passes).
#[inline(always)]
fn low8<const SUB: bool>(q: &mut [f64]) {
    for c in q.chunks_exact_mut(8) {
        let mut x = [c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]];
        bfly8::<SUB>(&mut x);
        c.copy_from_slice(&x);
    }
}

/// Butterflies along bits `from .. to` of `q`, three or two bits a sweep where possible.
#[inline(always)]
fn passes<const SUB: bool>(q: &mut [f64], from: u32, to: u32) {
    let mut i = from;
    while i < to {
        match to - i {
            1 => {
                pass2::<SUB>(q, 1 << i);
                i += 1;
            }
            2 | 4 => {
                pass4::<SUB>(q, 1 << i);
                i += 2;
            }
            _ => {
                pass8::<SUB>(q, 1 << i);
                i += 3;
            }
        }
    }
}

/// Butterflies along all bits of a block of length `2^bits`: the lowest `L1_BITS` on
/// L1-sized sub-blocks, the rest on the whole block.
#[inline(always)]
fn low_bits<const SUB: bool>(block: &mut [f64], bits: u32) {
    let b1 = bits.min(L1_BITS);
    for sub in block.chunks_exact_mut(1 << b1) {
        if b1 >= 3 {
            low8::<SUB>(sub);
            passes::<SUB>(sub, 3, b1);
        } else {
            passes::<SUB>(sub, 0, b1);
        }
    }
    passes::<SUB>(block, b1, bits);
}

/// Full transform (all bits), blocked for the cache.
#[inline(always)]
fn transform<const SUB: bool>(q: &mut [f64]) {
    debug_assert!(q.len().is_power_of_two());
    let n = q.len().trailing_zeros();
    let b = n.min(L2_BITS);
    for block in q.chunks_exact_mut(1 << b) {
        low_bits::<SUB>(block, b);
    }
    passes::<SUB>(q, b, n);
}

/// In-place superset zeta transform: `q[A] ← Σ_{B ⊇ A} q[B]` (m ↦ commonality).
/// `q.len()` must be a power of two.
#[doc(hidden)]
pub fn zeta_superset(q: &mut [f64]) {
    transform::<false>(q);
}

/// In-place superset Möbius transform, the inverse of [`zeta_superset`]:
/// `m[A] ← Σ_{B ⊇ A} (−1)^{|B \ A|} q[B]`.
#[doc(hidden)]
pub fn mobius_superset(q: &mut [f64]) {
    transform::<true>(q);
}

/// The unnormalised conjunctive combination of two dense masses, in place in `q1`
/// (`q1[0]` ends as the conflict K). The butterfly passes of a transform commute, so the
/// high-bit passes of both forward transforms run first over the whole arrays; then, block by
/// block while it is in cache, the low-bit forward passes, the product q1·q2 and the low-bit
/// inverse passes; last the high-bit inverse passes.
#[inline(always)]
fn conjunctive_in_place(q1: &mut [f64], q2: &mut [f64]) {
    debug_assert_eq!(q1.len(), q2.len());
    let n = q1.len().trailing_zeros();
    let b = n.min(L2_BITS);
    passes::<false>(q1, b, n);
    passes::<false>(q2, b, n);
    for (c1, c2) in q1.chunks_exact_mut(1 << b).zip(q2.chunks_exact_mut(1 << b)) {
        low_bits::<false>(c1, b);
        low_bits::<false>(c2, b);
        for (x, y) in c1.iter_mut().zip(c2.iter()) {
            *x *= *y;
        }
        low_bits::<true>(c1, b);
    }
    passes::<true>(q1, b, n);
}

thread_local! {
    /// Per-thread scratch for the second commonality array. A fresh 8 MiB allocation per call
    /// costs ~2 ms in page faults at |Θ| = 20 (measured), more than a transform; the buffer is
    /// at most 2^MAX_FRAME f64s = 8 MiB per thread and only ever as large as the largest frame
    /// combined on that thread.
    static SCRATCH: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Dense Dempster combination (eq. 3) through commonalities; frames must match (checked by the
/// caller).
pub(crate) fn combine_dense(a: &Mass, b: &Mass) -> Result<Combination, DsError> {
    debug_assert_eq!(a.frame, b.frame);
    let frame = a.frame;
    // q1 becomes the result, so it is a fresh buffer; q2 is scratch.
    let mut q1 = a.to_dense();
    SCRATCH.with(|cell| {
        let mut q2 = cell.borrow_mut();
        q2.clear();
        q2.resize(1usize << frame, 0.0);
        b.write_dense(&mut q2);
        conjunctive_in_place(&mut q1, &mut q2);
    });
    finish_dense(frame, q1)
}

/// Turns the unnormalised conjunctive combination `m` (m[0] = K) into a [`Combination`].
///
/// The inverse transform computes each m(A) as an alternating sum of commonalities in [0, 1], so
/// entries whose exact value is 0 come out as ±(a few ulps) — at most ~n·2·ε ≈ 1e-14 for
/// n = 20. Values with |x| < [`ZERO_TOL`] are therefore indistinguishable from 0 and are set to
/// 0: this keeps every mass >= 0 (a b.p.a. invariant), keeps exact zeros exact (so sparse results
/// stay sparse), and the renormalisation below (by the sum of what is left) absorbs the clamped
/// noise, so the result sums to 1.
pub(crate) fn finish_dense(frame: usize, mut m: Vec<f64>) -> Result<Combination, DsError> {
    // K = m12(∅) straight from the transform (clamped like every other entry), so that a
    // conflict-free combination reports exactly 0.
    let k = std::mem::take(&mut m[0]);
    let conflict = if k < ZERO_TOL { 0.0 } else { k.min(1.0) };
    // One sweep: clamp, sum (eight accumulators), count the focal elements.
    let mut acc = [0.0f64; 8];
    let mut nnz = [0usize; 8];
    for c in m.chunks_exact_mut(8) {
        for ((x, a), k) in c.iter_mut().zip(acc.iter_mut()).zip(nnz.iter_mut()) {
            // Negative values can only be rounding noise (the exact values are >= 0).
            let v = if *x < ZERO_TOL { 0.0 } else { *x };
            *x = v;
            *a += v;
            *k += usize::from(v > 0.0);
        }
    }
    let rem = m.len() - m.len() % 8;
    let mut tail = 0.0;
    let mut tail_nnz = 0;
    for x in &mut m[rem..] {
        if *x < ZERO_TOL {
            *x = 0.0;
        }
        tail += *x;
        tail_nnz += usize::from(*x > 0.0);
    }
    // 1 − K computed as the sum of the non-empty masses (not as 1 − m[0]): more accurate when
    // K is close to 1.
    let norm =
        ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7])) + tail;
    let nnz = nnz.iter().sum::<usize>() + tail_nnz;
    if norm <= CONFLICT_TOL || !norm.is_finite() {
        return Err(DsError::TotalConflict);
    }
    let inv = 1.0 / norm;
    for x in m.iter_mut() {
        *x *= inv;
    }
    Ok(Combination {
        mass: Mass::from_dense_counted(frame, m, nnz),
        conflict,
    })
}

impl Mass {
    /// Forces the dense (commonality-transform) path of Dempster's rule. For tests and benches;
    /// use [`Mass::combine`].
    #[doc(hidden)]
    pub fn combine_dense(&self, other: &Mass) -> Result<Combination, DsError> {
        self.check_same_frame(other)?;
        combine_dense(self, other)
    }

    /// Writes the masses into `out` (length 2^frame, all zeros if the mass is sparse).
    pub(crate) fn write_dense(&self, out: &mut [f64]) {
        match &self.repr {
            Repr::Dense(v) => out.copy_from_slice(v),
            Repr::Sparse(f) => {
                for &(a, m) in f {
                    out[a as usize] = m;
                }
            }
        }
    }
}
