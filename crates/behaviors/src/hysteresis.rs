//! Consecutive-frame confirmation: a condition counts only after it has held for N frames in a
//! row, so a burst of noisy readings shorter than N cannot create a corner.

/// Counts how many frames in a row a condition has held.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Confirm {
    run: u32,
}

impl Confirm {
    /// Feed this frame's condition; true once it has held for `needed` consecutive frames
    /// (and on every later frame while it keeps holding).
    pub fn update(&mut self, holds: bool, needed: u32) -> bool {
        self.run = if holds { self.run.saturating_add(1) } else { 0 };
        self.run >= needed
    }

    /// Forget the run (after a manoeuvre).
    pub fn reset(&mut self) {
        self.run = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn needs_consecutive_frames() {
        let mut c = Confirm::default();
        let seq = [true, true, false, true, true, true, true];
        let out: Vec<bool> = seq.iter().map(|&h| c.update(h, 3)).collect();
        assert_eq!(out, [false, false, false, false, false, true, true]);
        c.reset();
        assert!(!c.update(true, 2));
    }
}
