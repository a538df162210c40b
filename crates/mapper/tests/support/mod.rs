//! Synthetic corner-event streams for the mapper's integration tests: closed polygons traversed
//! for several laps, exactly or with seeded proportional noise.
#![allow(dead_code)]

use hal::{CornerEvent, CornerKind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use std::f64::consts::FRAC_PI_2;

/// A closed polygonal room as the robot sees it: edge e_i ends at corner i (1-based, cyclic).
pub struct Room {
    pub lengths: Vec<f64>,
    pub kinds: Vec<CornerKind>,
    pub turns: Vec<f64>,
}

impl Room {
    /// Kind of the start corner v_0 (= the last corner of a lap).
    pub fn start_kind(&self) -> CornerKind {
        self.kinds[self.kinds.len() - 1]
    }
    pub fn len(&self) -> usize {
        self.lengths.len()
    }
}

/// The 4 m × 3 m rectangle, counter-clockwise, all interior corners, +π/2 turns.
pub fn rectangle() -> Room {
    Room {
        lengths: vec![4.0, 3.0, 4.0, 3.0],
        kinds: vec![CornerKind::Interior; 4],
        turns: vec![FRAC_PI_2; 4],
    }
}

/// An L-shaped room with one exterior corner (v_3).
pub fn l_room() -> Room {
    use CornerKind::{Exterior as E, Interior as I};
    Room {
        lengths: vec![4.0, 2.0, 2.0, 1.5, 2.0, 3.5],
        kinds: vec![I, I, E, I, I, I],
        turns: vec![
            FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, FRAC_PI_2,
        ],
    }
}

/// `laps` laps of `room`, exact.
pub fn exact(room: &Room, laps: usize) -> Vec<CornerEvent> {
    noisy(room, laps, 0.0, 0)
}

/// `laps` laps of `room` with every length and turn multiplied by (1 + σ·ε), ε ~ N(0, 1) from a
/// ChaCha8 generator seeded with `seed`.
pub fn noisy(room: &Room, laps: usize, sigma: f64, seed: u64) -> Vec<CornerEvent> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = room.len();
    let mut t = 0.0;
    (0..laps * n)
        .map(|i| {
            let e1: f64 = rng.sample(StandardNormal);
            let e2: f64 = rng.sample(StandardNormal);
            t += room.lengths[i % n];
            CornerEvent {
                kind: room.kinds[i % n],
                path_length: (room.lengths[i % n] * (1.0 + sigma * e1)).max(1e-3),
                heading_change: room.turns[i % n] * (1.0 + sigma * e2),
                time: t,
            }
        })
        .collect()
}
