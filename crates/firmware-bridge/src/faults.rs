//! Seeded fault injection on a byte stream: bit flips, dropped and inserted bytes, garbage bursts.
//! Used by the link tests and the `link_faults` example; a virtual board can put one between its
//! state machine and its pseudo-terminal.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Fault rates. All rates are probabilities per bit or per byte of the clean stream.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FaultConfig {
    /// Probability that a bit is inverted.
    pub bit_flip_rate: f64,
    /// Probability that a byte is lost.
    pub drop_rate: f64,
    /// Probability that a random byte is inserted before a byte.
    pub insert_rate: f64,
    /// Probability that a burst of random bytes is inserted before a byte.
    pub burst_rate: f64,
    /// Longest burst, bytes (bursts are 1..=this long, uniformly).
    pub burst_max: usize,
}

impl Default for FaultConfig {
    fn default() -> Self {
        FaultConfig {
            bit_flip_rate: 0.0,
            drop_rate: 0.0,
            insert_rate: 0.0,
            burst_rate: 0.0,
            burst_max: 32,
        }
    }
}

/// What an injector did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FaultCounts {
    /// Clean bytes seen.
    pub bytes_in: u64,
    /// Bits inverted.
    pub bits_flipped: u64,
    /// Bytes dropped.
    pub bytes_dropped: u64,
    /// Single bytes inserted.
    pub bytes_inserted: u64,
    /// Garbage bursts inserted.
    pub bursts: u64,
}

/// A seeded injector; the same seed and input give the same output.
#[derive(Clone, Debug)]
pub struct FaultInjector {
    config: FaultConfig,
    rng: ChaCha8Rng,
    counts: FaultCounts,
}

impl FaultInjector {
    /// An injector with its own generator seeded by `seed`.
    pub fn new(config: FaultConfig, seed: u64) -> Self {
        FaultInjector {
            config,
            rng: ChaCha8Rng::seed_from_u64(seed),
            counts: FaultCounts::default(),
        }
    }

    /// What was done so far.
    pub fn counts(&self) -> &FaultCounts {
        &self.counts
    }

    /// Append the faulty version of `clean` to `out`. Returns true if anything was changed.
    pub fn apply(&mut self, clean: &[u8], out: &mut Vec<u8>) -> bool {
        let c = self.config;
        let mut changed = false;
        for &byte in clean {
            self.counts.bytes_in += 1;
            if c.burst_rate > 0.0 && self.rng.random_bool(c.burst_rate.min(1.0)) {
                let n = self.rng.random_range(1..=c.burst_max.max(1));
                for _ in 0..n {
                    out.push(self.rng.random());
                }
                self.counts.bursts += 1;
                changed = true;
            }
            if c.insert_rate > 0.0 && self.rng.random_bool(c.insert_rate.min(1.0)) {
                out.push(self.rng.random());
                self.counts.bytes_inserted += 1;
                changed = true;
            }
            if c.drop_rate > 0.0 && self.rng.random_bool(c.drop_rate.min(1.0)) {
                self.counts.bytes_dropped += 1;
                changed = true;
                continue;
            }
            let mut b = byte;
            if c.bit_flip_rate > 0.0 {
                for bit in 0..8 {
                    if self.rng.random_bool(c.bit_flip_rate.min(1.0)) {
                        b ^= 1 << bit;
                        self.counts.bits_flipped += 1;
                        changed = true;
                    }
                }
            }
            out.push(b);
        }
        changed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_faults_is_identity_and_rates_are_roughly_honoured() {
        let clean: Vec<u8> = (0..=255).cycle().take(100_000).collect();
        let mut id = FaultInjector::new(FaultConfig::default(), 1);
        let mut out = Vec::new();
        assert!(!id.apply(&clean, &mut out));
        assert_eq!(out, clean);

        let cfg = FaultConfig {
            bit_flip_rate: 1e-3,
            ..FaultConfig::default()
        };
        let mut f = FaultInjector::new(cfg, 2);
        out.clear();
        f.apply(&clean, &mut out);
        let flips = f.counts().bits_flipped as f64;
        // 800_000 bits at 1e-3: mean 800, sd ~28.
        assert!((650.0..950.0).contains(&flips), "{flips}");
    }
}
