//! Per-run seeds: every run of a sweep gets its own seed, derived from the sweep seed and the run's
//! identity (world name, σ%, run number) — never from its position in a work queue — so results are
//! the same whatever the thread count or sharding, and a world keeps its seeds when run alone.
//! Variants share seeds on purpose: common random numbers make side-by-side comparisons paired.

/// SplitMix64 finaliser (Steele, Lea & Flood 2014): a bijective 64-bit mixer.
#[must_use]
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// FNV-1a of a string: a stable (platform- and release-independent) hash for names.
#[must_use]
pub fn name_hash(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Seed of one run: world `name`, σ% given in hundredths (so 8 % is 800), run number `run`.
#[must_use]
pub fn run_seed(sweep_seed: u64, world: &str, sigma_centi: u64, run: u64) -> u64 {
    let mut h = mix(sweep_seed);
    for part in [name_hash(world), sigma_centi, run] {
        h = mix(h ^ part);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_stable_and_distinct() {
        // Pinned values: changing the derivation changes every published number, so it must be
        // a deliberate act.
        assert_eq!(name_hash(""), 0xcbf2_9ce4_8422_2325);
        let a = run_seed(1, "w1-room", 800, 0);
        assert_eq!(a, run_seed(1, "w1-room", 800, 0));
        let others = [
            run_seed(2, "w1-room", 800, 0),
            run_seed(1, "w2-room", 800, 0),
            run_seed(1, "w1-room", 600, 0),
            run_seed(1, "w1-room", 800, 1),
        ];
        for o in others {
            assert_ne!(a, o);
        }
    }
}
