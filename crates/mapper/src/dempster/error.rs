//! Errors of the Dempster-Shafer engine.

use super::Set;

/// Everything that can go wrong when building or operating on a [`super::Mass`].
///
/// Every variant names the offending value so that a caller can report *where* the bad input
/// came from; no operation of the engine panics on bad input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DsError {
    /// Dempster's denominator `1 − K` of eq. 3 is 0 (or numerically ≤ 1e-12): the two bodies of
    /// evidence are in total conflict and their combination is undefined.
    #[error("total conflict: Dempster's rule (eq. 3) has a zero denominator (1 - K <= 1e-12)")]
    TotalConflict,
    /// The frame would exceed the hard limit [`super::MAX_FRAME`] (dense masses are 2^|Θ| f64s).
    #[error("frame of discernment is full: |Θ| may not exceed {limit}")]
    FrameFull {
        /// The limit that was hit ([`super::MAX_FRAME`]).
        limit: usize,
    },
    /// Frame size 0, or an operation that would remove the last element of the frame.
    #[error("frame of discernment too small: |Θ| must be at least 1")]
    FrameTooSmall,
    /// A set has bits at or above the frame size.
    #[error("set {set:#b} is not a subset of a frame of size {frame}")]
    SetOutsideFrame {
        /// The offending set (bitmask).
        set: Set,
        /// The frame size |Θ|.
        frame: usize,
    },
    /// An element index is not in the frame (or is not allowed for the operation).
    #[error("element {element} is not in a frame of size {frame}")]
    ElementOutsideFrame {
        /// The offending element index (bit number).
        element: usize,
        /// The frame size |Θ|.
        frame: usize,
    },
    /// Positive mass on the empty set was given as input (a b.p.a. has m(∅) = 0).
    #[error("mass on the empty set: a basic probability assignment has m(∅) = 0")]
    EmptySet,
    /// A mass is negative, NaN or infinite, or the masses do not sum to 1 within 1e-9.
    #[error("invalid mass: {reason}")]
    InvalidMass {
        /// What exactly is wrong (index / set and value).
        reason: String,
    },
    /// Two masses over frames of different sizes were combined.
    #[error("frame mismatch: left operand has |Θ| = {left}, right operand has |Θ| = {right}")]
    FrameMismatch {
        /// Frame size of the left operand.
        left: usize,
        /// Frame size of the right operand.
        right: usize,
    },
    /// Element 0 is N ("none of the current hypotheses"); it can be neither removed by
    /// conditioning nor merged away, because the encoding requires bit 0 = N.
    #[error(
        "element 0 is N (none of the current hypotheses) and cannot be removed or merged away"
    )]
    NoneElement,
    /// `merge(from, into)` with `from == into`.
    #[error("cannot merge element {element} into itself")]
    SameElement {
        /// The element given as both `from` and `into`.
        element: usize,
    },
}
