//! The idealised traversal simulator of the paper's experiments (Sec. IV, Fig. 3): the robot
//! detects every corner perfectly and only its odometry is noisy.
//!
//! It walks the ground-truth [`world::Circuit`] lap after lap and emits one [`hal::CornerEvent`]
//! per corner reached, with the paper's error model (Fig. 3 caption: standard deviation
//! proportional to the measurement):
//!
//! - measured length `ℓ̃ = ℓ + N(0, (σ_ℓ · ℓ)²)`,
//! - measured turn `θ̃ = θ + N(0, (σ_θ · |θ|)²)` — the same proportionality applied to turns, as
//!   `algorithm-notes.md` reads it.
//!
//! Every draw is independent. Measured lengths must be positive (`hal::CornerEvent`): a draw
//! `ℓ̃ ≤ 0` is rejected and redrawn, i.e. lengths follow the normal law truncated at zero. For the
//! paper's σ ≤ 16 % a rejection has probability below 10⁻¹⁰; if [`MAX_REDRAWS`] redraws in a row
//! fail (only possible for absurd noise or a non-positive true length), the length is set to
//! [`MIN_LENGTH`].
//!
//! Randomness comes only from a `ChaCha8Rng` seeded with the caller's seed, so a run is a pure
//! function of `(circuit, noise, seed)`. Stepping allocates nothing.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// Redraws of a non-positive length before falling back to [`MIN_LENGTH`].
pub const MAX_REDRAWS: usize = 64;

/// The length reported when no positive draw was found, metres.
pub const MIN_LENGTH: f64 = 1e-6;

/// The error model of the idealised simulator: standard deviations proportional to the true
/// measurement.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdealNoise {
    /// Standard deviation of a measured wall length as a fraction of the true length (0.08 for
    /// the paper's σ% = 8). Must be finite and ≥ 0.
    pub sigma_length: f64,
    /// Standard deviation of a measured turn as a fraction of the true |turn|. Must be finite
    /// and ≥ 0.
    pub sigma_turn: f64,
}

impl IdealNoise {
    /// The paper's model at `sigma_percent` (Fig. 3's σ%): both fractions = σ% / 100.
    pub fn paper(sigma_percent: f64) -> Self {
        let s = sigma_percent / 100.0;
        Self {
            sigma_length: s,
            sigma_turn: s,
        }
    }

    /// No noise at all: the ground truth.
    pub const NONE: IdealNoise = IdealNoise {
        sigma_length: 0.0,
        sigma_turn: 0.0,
    };

    /// Check both fractions are finite and ≥ 0 (the simulator does not check).
    pub fn validate(&self) -> Result<(), IdealError> {
        for (name, value) in [
            ("sigma_length", self.sigma_length),
            ("sigma_turn", self.sigma_turn),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(IdealError::BadNoise { name, value });
            }
        }
        Ok(())
    }
}

/// Bad parameters of the idealised simulator.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IdealError {
    /// A noise fraction is negative or not finite.
    #[error("ideal noise: {name} = {value} must be a finite number >= 0")]
    BadNoise {
        /// Field name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
}

/// One corner reached.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct IdealStep {
    /// What the mapper sees.
    pub event: hal::CornerEvent,
    /// Index into `circuit.corners` of the corner reached (ground truth).
    pub corner: usize,
    /// Number of laps completed before the edge just travelled began: 0 for the first `n` steps
    /// (the `n`-th of which arrives back at `corners[0]`), 1 for the next `n`, …
    pub lap: usize,
}

/// True data of one corner, copied from the circuit so stepping touches nothing else.
#[derive(Clone, Copy, Debug)]
struct Leg {
    kind: hal::CornerKind,
    length: f64,
    turn: f64,
}

/// An endless traversal of a circuit: an iterator of [`IdealStep`]s.
///
/// The robot starts at `corners[0]` (`v_0`); step 1 arrives at `corners[1]` via its edge, …,
/// step `n` arrives back at `corners[0]`, and so on. `event.time` is the cumulative true path
/// length (unit speed). An empty circuit yields nothing.
#[derive(Clone, Debug)]
pub struct IdealTraversal {
    legs: Vec<Leg>,
    noise: IdealNoise,
    rng: ChaCha8Rng,
    /// Steps taken so far.
    steps: usize,
    /// True path length travelled so far, m.
    travelled: f64,
}

impl IdealTraversal {
    /// Start at `circuit.corners[0]`, drawing noise from `ChaCha8Rng::seed_from_u64(seed)`.
    pub fn new(circuit: &world::Circuit, noise: IdealNoise, seed: u64) -> Self {
        Self {
            legs: circuit
                .corners
                .iter()
                .map(|c| Leg {
                    kind: c.kind,
                    length: c.edge_in,
                    turn: c.turn,
                })
                .collect(),
            noise,
            rng: ChaCha8Rng::seed_from_u64(seed),
            steps: 0,
            travelled: 0.0,
        }
    }

    /// Number of corners per lap.
    pub fn lap_len(&self) -> usize {
        self.legs.len()
    }

    /// Steps taken so far.
    pub fn steps(&self) -> usize {
        self.steps
    }

    fn measure_length(&mut self, length: f64) -> f64 {
        let sd = self.noise.sigma_length * length;
        for _ in 0..MAX_REDRAWS {
            let z: f64 = self.rng.sample(StandardNormal);
            let measured = length + sd * z;
            if measured > 0.0 {
                return measured;
            }
        }
        MIN_LENGTH
    }

    fn measure_turn(&mut self, turn: f64) -> f64 {
        let z: f64 = self.rng.sample(StandardNormal);
        turn + self.noise.sigma_turn * turn.abs() * z
    }
}

impl Iterator for IdealTraversal {
    type Item = IdealStep;

    fn next(&mut self) -> Option<IdealStep> {
        let n = self.legs.len();
        if n == 0 {
            return None;
        }
        let lap = self.steps / n;
        let corner = (self.steps + 1) % n;
        let leg = self.legs[corner];
        // Draw order is fixed (length, then turn) so a seed always gives the same run.
        let path_length = self.measure_length(leg.length);
        let heading_change = self.measure_turn(leg.turn);
        self.steps += 1;
        self.travelled += leg.length;
        Some(IdealStep {
            event: hal::CornerEvent {
                kind: leg.kind,
                path_length,
                heading_change,
                time: self.travelled,
            },
            corner,
            lap,
        })
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        if self.legs.is_empty() {
            (0, Some(0))
        } else {
            (usize::MAX, None)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hal::CornerKind;
    use std::f64::consts::{FRAC_PI_2, PI};
    use world::{Circuit, TrueCorner};

    /// A circuit from (length, turn) pairs, positions made up (the simulator ignores them).
    fn circuit(legs: &[(f64, f64)]) -> Circuit {
        Circuit {
            corners: legs
                .iter()
                .enumerate()
                .map(|(i, &(edge_in, turn))| TrueCorner {
                    kind: if turn > 0.0 {
                        CornerKind::Interior
                    } else {
                        CornerKind::Exterior
                    },
                    position: [i as f64, 0.0],
                    vertex: i,
                    edge_in,
                    turn,
                })
                .collect(),
        }
    }

    fn l_room() -> Circuit {
        // 6 x 5 L room, wall on the right (CCW): corners[i].edge_in is the wall into corner i.
        circuit(&[
            (5.0, FRAC_PI_2),
            (6.0, FRAC_PI_2),
            (2.5, FRAC_PI_2),
            (3.5, FRAC_PI_2),
            (2.5, -FRAC_PI_2),
            (2.5, FRAC_PI_2),
        ])
    }

    #[test]
    fn paper_noise_is_sigma_percent() {
        let n = IdealNoise::paper(8.0);
        assert_eq!(n.sigma_length, 0.08);
        assert_eq!(n.sigma_turn, 0.08);
        assert!(n.validate().is_ok());
        assert!(IdealNoise {
            sigma_length: -0.1,
            sigma_turn: 0.0
        }
        .validate()
        .is_err());
        assert!(IdealNoise {
            sigma_length: 0.1,
            sigma_turn: f64::NAN
        }
        .validate()
        .is_err());
    }

    #[test]
    fn zero_noise_reproduces_ground_truth() {
        let c = l_room();
        let n = c.len();
        let steps: Vec<IdealStep> = IdealTraversal::new(&c, IdealNoise::NONE, 7)
            .take(3 * n + 2)
            .collect();
        let mut time = 0.0;
        for (k, step) in steps.iter().enumerate() {
            let k = k + 1; // step number
            let truth = &c.corners[k % n];
            time += truth.edge_in;
            assert_eq!(step.corner, k % n);
            assert_eq!(step.lap, (k - 1) / n);
            assert_eq!(step.event.kind, truth.kind);
            assert_eq!(step.event.path_length, truth.edge_in);
            assert_eq!(step.event.heading_change, truth.turn);
            assert!((step.event.time - time).abs() < 1e-12);
        }
        // The n-th step arrives back at v_0 and still belongs to lap 0.
        assert_eq!(steps[n - 1].corner, 0);
        assert_eq!(steps[n - 1].lap, 0);
        assert_eq!(steps[n].lap, 1);
        assert!((steps[n - 1].event.time - c.perimeter()).abs() < 1e-12);
    }

    #[test]
    fn seeded_runs_are_deterministic_and_seeds_differ() {
        let c = l_room();
        let noise = IdealNoise::paper(10.0);
        let a: Vec<_> = IdealTraversal::new(&c, noise, 42).take(50).collect();
        let b: Vec<_> = IdealTraversal::new(&c, noise, 42).take(50).collect();
        let other: Vec<_> = IdealTraversal::new(&c, noise, 43).take(50).collect();
        assert_eq!(a, b);
        assert_ne!(a, other);
        // A clone continues identically.
        let mut t = IdealTraversal::new(&c, noise, 9);
        t.nth(10);
        let mut u = t.clone();
        assert_eq!(t.next(), u.next());
    }

    #[test]
    fn empty_circuit_yields_nothing() {
        let mut t = IdealTraversal::new(&Circuit { corners: vec![] }, IdealNoise::paper(8.0), 1);
        assert_eq!(t.next(), None);
        assert_eq!(t.size_hint(), (0, Some(0)));
    }

    /// Sample mean and standard deviation.
    fn mean_sd(xs: &[f64]) -> (f64, f64) {
        let n = xs.len() as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, var.sqrt())
    }

    #[test]
    fn measured_spread_matches_the_error_model() {
        // Two walls of very different length and two turn sizes. With N = 40_000 draws per
        // corner the relative standard error of a sample s.d. is 1/sqrt(2N) ≈ 0.35 %, of a mean
        // σ/sqrt(N) ≈ 0.5 % of σ; the bounds below are about 6 of those.
        let c = circuit(&[(10.0, FRAC_PI_2), (1.0, -PI / 4.0)]);
        let noise = IdealNoise {
            sigma_length: 0.08,
            sigma_turn: 0.12,
        };
        let per_corner = 40_000;
        let mut lengths = [Vec::new(), Vec::new()];
        let mut turns = [Vec::new(), Vec::new()];
        for step in IdealTraversal::new(&c, noise, 2005).take(2 * per_corner) {
            lengths[step.corner].push(step.event.path_length);
            turns[step.corner].push(step.event.heading_change);
        }
        for (i, corner) in c.corners.iter().enumerate() {
            let (m, sd) = mean_sd(&lengths[i]);
            let want = noise.sigma_length * corner.edge_in;
            assert!(
                (sd / want - 1.0).abs() < 0.02,
                "corner {i}: length sd {sd} vs {want}"
            );
            assert!(
                (m - corner.edge_in).abs() < 0.03 * want,
                "corner {i}: length mean {m}"
            );
            let (m, sd) = mean_sd(&turns[i]);
            let want = noise.sigma_turn * corner.turn.abs();
            assert!(
                (sd / want - 1.0).abs() < 0.02,
                "corner {i}: turn sd {sd} vs {want}"
            );
            assert!(
                (m - corner.turn).abs() < 0.03 * want,
                "corner {i}: turn mean {m}"
            );
        }
    }

    #[test]
    fn lengths_stay_positive_under_huge_noise() {
        let c = circuit(&[(1.0, FRAC_PI_2), (2.0, FRAC_PI_2), (0.0, FRAC_PI_2)]);
        let noise = IdealNoise {
            sigma_length: 3.0,
            sigma_turn: 0.1,
        };
        let mut fallbacks = 0;
        for step in IdealTraversal::new(&c, noise, 5).take(30_000) {
            assert!(step.event.path_length > 0.0);
            assert!(step.event.path_length.is_finite());
            if step.corner == 2 {
                // A zero true length can never be drawn positive: the documented fallback.
                assert_eq!(step.event.path_length, MIN_LENGTH);
                fallbacks += 1;
            }
        }
        assert_eq!(fallbacks, 10_000);
    }

    /// A small generator of random circuits for the property checks below (the sim crate has no
    /// proptest dev-dependency); fixed seeds keep them reproducible.
    fn random_circuit(rng: &mut ChaCha8Rng) -> Circuit {
        let n = rng.random_range(3..40);
        let legs: Vec<(f64, f64)> = (0..n)
            .map(|_| (rng.random_range(0.6..20.0), rng.random_range(-3.0..3.0_f64)))
            .collect();
        circuit(&legs)
    }

    #[test]
    fn property_structure_and_time_follow_the_circuit() {
        // Invariants for any circuit, noise and seed: the corner sequence is the circuit's
        // cyclically, kinds are the truth, lengths positive, time is the true path length.
        let mut gen = ChaCha8Rng::seed_from_u64(1);
        for case in 0..200 {
            let c = random_circuit(&mut gen);
            let n = c.len();
            let noise = IdealNoise::paper(gen.random_range(0.0..20.0));
            let seed: u64 = gen.random();
            let mut time = 0.0;
            for (k, step) in IdealTraversal::new(&c, noise, seed).take(3 * n).enumerate() {
                let truth = &c.corners[(k + 1) % n];
                time += truth.edge_in;
                assert_eq!(step.corner, (k + 1) % n, "case {case}");
                assert_eq!(step.lap, k / n, "case {case}");
                assert_eq!(step.event.kind, truth.kind, "case {case}");
                assert!(step.event.path_length > 0.0, "case {case}");
                assert!((step.event.time - time).abs() < 1e-9 * time.max(1.0));
                // Turns keep zero noise when the true turn is zero, and otherwise stay within
                // 10 σ (a 10σ draw has probability ~1e-23).
                let err = (step.event.heading_change - truth.turn).abs();
                assert!(err <= 10.0 * noise.sigma_turn * truth.turn.abs() + 1e-15);
            }
        }
    }

    #[test]
    fn property_zero_noise_is_exact_for_any_seed() {
        let mut gen = ChaCha8Rng::seed_from_u64(2);
        for _ in 0..100 {
            let c = random_circuit(&mut gen);
            let seed: u64 = gen.random();
            for step in IdealTraversal::new(&c, IdealNoise::NONE, seed).take(2 * c.len()) {
                let truth = &c.corners[step.corner];
                assert_eq!(step.event.path_length, truth.edge_in);
                assert_eq!(step.event.heading_change, truth.turn);
            }
        }
    }
}
