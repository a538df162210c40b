//! The [`Mass`] type: a basic probability assignment in dense or sparse form, its constructors,
//! validation and the belief / plausibility queries (eqs. 1–2).

use super::{theta_of, DsError, Set, MAX_FRAME, NEG_TOL, SUM_TOL};

/// Dense form has `2^frame` entries; sparse form is preferred when at most one entry in
/// `SPARSE_RATIO` is non-zero (it then costs at most a quarter of the dense memory: 16 bytes a
/// focal element against 8 bytes a subset, and Bel / Pl / mass queries are cheaper too).
const SPARSE_RATIO: usize = 8;

/// The two internal representations of a b.p.a.
#[derive(Debug, Clone)]
pub(crate) enum Repr {
    /// `v[A]` = m(A) for every `A` in `0 .. 2^frame`; `v[0] = 0`.
    Dense(Vec<f64>),
    /// Focal elements `(A, m(A))`, strictly increasing in `A`, every `m(A) > 0`, no `A = ∅`.
    Sparse(Vec<(Set, f64)>),
}

/// A basic probability assignment over 2^Θ (Sec. II). Invariants: m(∅) = 0, every mass >= 0,
/// masses sum to 1 (±1e-9). Internally dense (`Vec<f64>` of 2^n) or sparse (sorted focal elements);
/// the engine picks the representation and the faster combination path.
///
/// Serialised (serde) as `{ frame, focal: [[set, mass], …] }`; deserialising validates like
/// [`Mass::from_focal`].
#[derive(Clone, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "MassData", into = "MassData")]
pub struct Mass {
    pub(crate) frame: usize,
    /// Number of focal elements (entries with m > 0), cached for the path choice.
    pub(crate) focal_count: usize,
    pub(crate) repr: Repr,
}

/// Shows the frame, the storage form and the focal elements (at most 64 of them: a dense mass
/// at |Θ| = 20 has a million).
impl std::fmt::Debug for Mass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        const SHOWN: usize = 64;
        let mut shown = Vec::with_capacity(self.focal_count.min(SHOWN));
        let mut rest = 0usize;
        self.for_each_focal(|a, m| {
            if shown.len() < SHOWN {
                shown.push((a, m));
            } else {
                rest += 1;
            }
        });
        let mut d = f.debug_struct("Mass");
        d.field("frame", &self.frame)
            .field("dense", &self.is_dense())
            .field("focal_count", &self.focal_count)
            .field("focal", &shown);
        if rest > 0 {
            d.field("focal_not_shown", &rest);
        }
        d.finish()
    }
}

/// The serialised form of a [`Mass`]: frame size and sorted focal elements.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct MassData {
    frame: usize,
    focal: Vec<(Set, f64)>,
}

impl From<Mass> for MassData {
    fn from(m: Mass) -> MassData {
        MassData {
            frame: m.frame,
            focal: m.focal(),
        }
    }
}

impl TryFrom<MassData> for Mass {
    type Error = DsError;
    fn try_from(d: MassData) -> Result<Mass, DsError> {
        Mass::from_focal(d.frame, d.focal)
    }
}

/// Result of Dempster's rule: the combined mass and the conflict K = Σ_{B∩C=∅} m1(B) m2(C).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Combination {
    /// The normalised combined b.p.a.
    pub mass: Mass,
    /// The conflict K (the mass the unnormalised conjunctive combination puts on ∅), in `[0, 1)`.
    pub conflict: f64,
}

/// Checks `1 <= frame <= MAX_FRAME`.
pub(crate) fn check_frame(frame: usize) -> Result<(), DsError> {
    if frame == 0 {
        Err(DsError::FrameTooSmall)
    } else if frame > MAX_FRAME {
        Err(DsError::FrameFull { limit: MAX_FRAME })
    } else {
        Ok(())
    }
}

/// Validates one input mass value; returns it with rounding noise in `[-NEG_TOL, 0)` clamped to 0.
fn check_value(m: f64, place: impl FnOnce() -> String) -> Result<f64, DsError> {
    if !m.is_finite() {
        return Err(DsError::InvalidMass {
            reason: format!("{} is {m} (not finite)", place()),
        });
    }
    if m < -NEG_TOL {
        return Err(DsError::InvalidMass {
            reason: format!("{} is negative ({m})", place()),
        });
    }
    Ok(m.max(0.0))
}

fn check_sum(sum: f64) -> Result<(), DsError> {
    if (sum - 1.0).abs() > SUM_TOL {
        return Err(DsError::InvalidMass {
            reason: format!("masses sum to {sum}, not 1 (tolerance {SUM_TOL:e})"),
        });
    }
    Ok(())
}

/// Sum with eight independent accumulators: vectorises and has a smaller error bound than a
/// single running sum (every accumulator sees 1/8 of the terms).
pub(crate) fn sum_f64(v: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let chunks = v.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for (a, x) in acc.iter_mut().zip(c) {
            *a += *x;
        }
    }
    let mut s = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
    for x in rest {
        s += *x;
    }
    s
}

/// Sorts `(set, mass)` pairs by set and sums duplicates in place.
pub(crate) fn sort_and_merge(items: &mut Vec<(Set, f64)>) {
    items.sort_unstable_by_key(|&(s, _)| s);
    let mut w = 0usize;
    for r in 0..items.len() {
        if w > 0 && items[w - 1].0 == items[r].0 {
            items[w - 1].1 += items[r].1;
        } else {
            items[w] = items[r];
            w += 1;
        }
    }
    items.truncate(w);
}

impl Mass {
    /// Whether a mass with `nnz` focal elements over a frame of size `frame` is stored sparse.
    pub(crate) fn prefer_sparse(frame: usize, nnz: usize) -> bool {
        nnz.saturating_mul(SPARSE_RATIO) <= 1usize << frame
    }

    /// Builds a mass from a dense vector that already satisfies the invariants (len 2^frame,
    /// entry 0 is 0, entries >= 0, normalised). Picks the representation.
    pub(crate) fn from_dense_trusted(frame: usize, v: Vec<f64>) -> Mass {
        let nnz = v.iter().filter(|&&x| x > 0.0).count();
        Self::from_dense_counted(frame, v, nnz)
    }

    /// As [`Mass::from_dense_trusted`], with the number of positive entries already known.
    pub(crate) fn from_dense_counted(frame: usize, v: Vec<f64>, nnz: usize) -> Mass {
        debug_assert_eq!(v.len(), 1usize << frame);
        debug_assert_eq!(nnz, v.iter().filter(|&&x| x > 0.0).count());
        if Self::prefer_sparse(frame, nnz) {
            let focal = v
                .iter()
                .enumerate()
                .filter(|(_, &x)| x > 0.0)
                .map(|(a, &x)| (a as Set, x))
                .collect();
            Mass {
                frame,
                focal_count: nnz,
                repr: Repr::Sparse(focal),
            }
        } else {
            Mass {
                frame,
                focal_count: nnz,
                repr: Repr::Dense(v),
            }
        }
    }

    /// Builds a mass from sorted, merged focal elements that already satisfy the invariants.
    /// Picks the representation.
    pub(crate) fn from_sparse_trusted(frame: usize, focal: Vec<(Set, f64)>) -> Mass {
        debug_assert!(focal.windows(2).all(|w| w[0].0 < w[1].0));
        debug_assert!(focal.iter().all(|&(a, m)| a != 0 && m > 0.0));
        let nnz = focal.len();
        if Self::prefer_sparse(frame, nnz) {
            Mass {
                frame,
                focal_count: nnz,
                repr: Repr::Sparse(focal),
            }
        } else {
            let mut v = vec![0.0; 1usize << frame];
            for (a, m) in focal {
                v[a as usize] = m;
            }
            Mass {
                frame,
                focal_count: nnz,
                repr: Repr::Dense(v),
            }
        }
    }

    /// Normalises unnormalised, non-negative focal elements (sorted, merged, no ∅) by their sum.
    pub(crate) fn from_sparse_unnormalised(
        frame: usize,
        mut focal: Vec<(Set, f64)>,
    ) -> Result<Mass, DsError> {
        focal.retain(|&(_, m)| m > 0.0);
        let total: f64 = focal.iter().map(|&(_, m)| m).sum();
        if total <= super::CONFLICT_TOL {
            return Err(DsError::TotalConflict);
        }
        let inv = 1.0 / total;
        for f in &mut focal {
            f.1 *= inv;
        }
        Ok(Self::from_sparse_trusted(frame, focal))
    }

    /// The vacuous b.p.a. (total ignorance): m(Θ) = 1. It is the identity of Dempster's rule.
    pub fn vacuous(frame: usize) -> Result<Mass, DsError> {
        check_frame(frame)?;
        Ok(Self::from_sparse_trusted(
            frame,
            vec![(theta_of(frame), 1.0)],
        ))
    }

    /// A b.p.a. from `(set, mass)` pairs. Duplicate sets are summed, exact zeros dropped; each
    /// mass must be finite and >= 0 (rounding noise down to −1e-12 is clamped to 0), no positive
    /// mass may sit on ∅, and the total must be 1 within 1e-9 (that drift is renormalised away).
    pub fn from_focal(
        frame: usize,
        focal: impl IntoIterator<Item = (Set, f64)>,
    ) -> Result<Mass, DsError> {
        check_frame(frame)?;
        let theta = theta_of(frame);
        let mut items = Vec::new();
        for (a, m) in focal {
            if a & !theta != 0 {
                return Err(DsError::SetOutsideFrame { set: a, frame });
            }
            let m = check_value(m, || format!("mass of set {a:#b}"))?;
            if m == 0.0 {
                continue;
            }
            if a == 0 {
                return Err(DsError::EmptySet);
            }
            items.push((a, m));
        }
        sort_and_merge(&mut items);
        let sum: f64 = items.iter().map(|&(_, m)| m).sum();
        check_sum(sum)?;
        let inv = 1.0 / sum;
        for it in &mut items {
            it.1 *= inv;
        }
        Ok(Self::from_sparse_trusted(frame, items))
    }

    /// A b.p.a. from a dense vector: `masses[A]` = m(A) for `A` in `0 .. 2^frame`
    /// (index = [`Set`]).
    /// Same validation as [`Mass::from_focal`]; `masses[0]` must be 0.
    pub fn from_dense(frame: usize, mut masses: Vec<f64>) -> Result<Mass, DsError> {
        check_frame(frame)?;
        let len = 1usize << frame;
        if masses.len() != len {
            return Err(DsError::InvalidMass {
                reason: format!(
                    "dense vector has {} entries, a frame of size {frame} needs 2^{frame} = {len}",
                    masses.len()
                ),
            });
        }
        // Validate: a fast scan, then the detailed check (clamping rounding noise, or an error
        // naming the index) only from the first suspicious entry on.
        if let Some(first) = masses.iter().position(|m| !(m.is_finite() && *m >= 0.0)) {
            for (a, m) in masses.iter_mut().enumerate().skip(first) {
                *m = check_value(*m, || format!("mass at index {a}"))?;
            }
        }
        if masses[0] > 0.0 {
            return Err(DsError::EmptySet);
        }
        let sum = sum_f64(&masses);
        check_sum(sum)?;
        // Normalise and count the focal elements in one sweep.
        let inv = 1.0 / sum;
        let mut nnz = 0usize;
        for m in &mut masses {
            *m *= inv;
            nnz += usize::from(*m > 0.0);
        }
        Ok(Self::from_dense_counted(frame, masses, nnz))
    }

    /// The simple support function {set: m, Θ: 1 − m} (eq. 6). `set` must be a non-empty subset
    /// of Θ and `m` in `[0, 1]` (values within 1e-12 below 0 or 1e-9 above 1 are clamped).
    pub fn simple_support(frame: usize, set: Set, m: f64) -> Result<Mass, DsError> {
        check_frame(frame)?;
        let theta = theta_of(frame);
        if set & !theta != 0 {
            return Err(DsError::SetOutsideFrame { set, frame });
        }
        if set == 0 {
            return Err(DsError::EmptySet);
        }
        // Rounding noise just outside [0, 1] (e.g. from a numerical integral) is clamped.
        if !(-NEG_TOL..=1.0 + SUM_TOL).contains(&m) {
            return Err(DsError::InvalidMass {
                reason: format!("simple support mass {m} is not in [0, 1]"),
            });
        }
        let m = m.clamp(0.0, 1.0);
        Self::from_focal(frame, [(set, m), (theta, 1.0 - m)])
    }

    /// |Θ| = 1 + number of live hypotheses.
    pub fn frame_size(&self) -> usize {
        self.frame
    }

    /// Θ as a set: `(1 << frame) - 1`.
    pub fn theta(&self) -> Set {
        theta_of(self.frame)
    }

    /// m(A). Sets with bits outside Θ are not subsets of Θ and have mass 0.
    pub fn mass(&self, a: Set) -> f64 {
        if a & !self.theta() != 0 {
            return 0.0;
        }
        match &self.repr {
            Repr::Dense(v) => v[a as usize],
            Repr::Sparse(f) => match f.binary_search_by_key(&a, |&(s, _)| s) {
                Ok(i) => f[i].1,
                Err(_) => 0.0,
            },
        }
    }

    /// Number of focal elements (sets with m > 0).
    pub fn focal_count(&self) -> usize {
        self.focal_count
    }

    /// The focal elements `(A, m(A))`, sorted by `A`, every mass > 0.
    pub fn focal(&self) -> Vec<(Set, f64)> {
        match &self.repr {
            Repr::Dense(v) => v
                .iter()
                .enumerate()
                .filter(|(_, &x)| x > 0.0)
                .map(|(a, &x)| (a as Set, x))
                .collect(),
            Repr::Sparse(f) => f.clone(),
        }
    }

    /// The masses as a dense vector of length 2^|Θ| (index = [`Set`]).
    pub fn to_dense(&self) -> Vec<f64> {
        match &self.repr {
            Repr::Dense(v) => v.clone(),
            Repr::Sparse(_) => {
                let mut v = vec![0.0; 1usize << self.frame];
                self.write_dense(&mut v);
                v
            }
        }
    }

    /// Bel(A) = Σ_{B ⊆ A} m(B) (eq. 1). Bits of `a` outside Θ are ignored (A ∩ Θ is used).
    pub fn bel(&self, a: Set) -> f64 {
        let a = a & self.theta();
        match &self.repr {
            Repr::Dense(v) => {
                // Enumerate the non-empty subsets of A: O(2^|A|).
                let mut s = 0.0;
                let mut b = a;
                while b != 0 {
                    s += v[b as usize];
                    b = (b - 1) & a;
                }
                s.min(1.0)
            }
            Repr::Sparse(f) => f
                .iter()
                .filter(|&&(b, _)| b & !a == 0)
                .map(|&(_, m)| m)
                .sum::<f64>()
                .min(1.0),
        }
    }

    /// Pl(A) = 1 − Bel(Θ \ A) = Σ_{B ∩ A ≠ ∅} m(B) (eq. 2). Bits of `a` outside Θ are ignored.
    pub fn pl(&self, a: Set) -> f64 {
        let a = a & self.theta();
        match &self.repr {
            Repr::Dense(_) if a == 0 => 0.0,
            // O(2^(|Θ| − |A|)); the subtraction loses at most ~1e-16 absolute.
            Repr::Dense(_) => (1.0 - self.bel(self.theta() & !a)).clamp(0.0, 1.0),
            Repr::Sparse(f) => f
                .iter()
                .filter(|&&(b, _)| b & a != 0)
                .map(|&(_, m)| m)
                .sum::<f64>()
                .min(1.0),
        }
    }

    /// Whether the mass is stored densely (2^|Θ| f64s) rather than as sorted focal elements.
    pub fn is_dense(&self) -> bool {
        matches!(self.repr, Repr::Dense(_))
    }

    /// Largest |m₁(A) − m₂(A)| over all A; `None` if the frames differ.
    pub fn max_abs_diff(&self, other: &Mass) -> Option<f64> {
        if self.frame != other.frame {
            return None;
        }
        let d = match (&self.repr, &other.repr) {
            (Repr::Sparse(f), Repr::Sparse(g)) => {
                // Merge the two sorted focal lists.
                let (mut i, mut j, mut d) = (0, 0, 0.0f64);
                loop {
                    let diff = match (f.get(i), g.get(j)) {
                        (None, None) => break,
                        (Some(&(a, x)), Some(&(b, y))) => match a.cmp(&b) {
                            std::cmp::Ordering::Equal => {
                                i += 1;
                                j += 1;
                                (x - y).abs()
                            }
                            std::cmp::Ordering::Less => {
                                i += 1;
                                x
                            }
                            std::cmp::Ordering::Greater => {
                                j += 1;
                                y
                            }
                        },
                        (Some(&(_, x)), None) => {
                            i += 1;
                            x
                        }
                        (None, Some(&(_, y))) => {
                            j += 1;
                            y
                        }
                    };
                    d = d.max(diff);
                }
                d
            }
            _ => {
                let (u, w) = (self.to_dense(), other.to_dense());
                u.iter()
                    .zip(&w)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max)
            }
        };
        Some(d)
    }

    /// Sum of all masses (1 within rounding; exposed for invariant checks).
    pub fn total(&self) -> f64 {
        match &self.repr {
            Repr::Dense(v) => sum_f64(v),
            Repr::Sparse(f) => f.iter().map(|&(_, m)| m).sum(),
        }
    }
}
