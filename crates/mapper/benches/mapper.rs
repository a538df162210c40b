//! Criterion benches of the loop-closing mapper per run, as the testbed's sweeps use it
//! (`observe_quiet`), and of the verbose path (`observe`, every event payload built): seeded noisy
//! laps of a 4 m × 3 m rectangle (self-similar, frames grow) and of an L-shaped room; plus
//! Algorithm 1 alone at |Θ| = 4, 8, 12.
//!
//! `cargo bench -p cornerbot-mapper --bench mapper -- --warm-up-time 1 --measurement-time 3`

use std::f64::consts::FRAC_PI_2;
use std::hint::black_box;

use cornerbot_mapper::bpa::compute_bpa;
use cornerbot_mapper::{EtaWeighting, Mapper, MapperParams, OdometryModel};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use hal::{CornerEvent, CornerKind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

fn stream(
    lengths: &[f64],
    kinds: &[CornerKind],
    turns: &[f64],
    laps: usize,
    sigma: f64,
    seed: u64,
) -> Vec<CornerEvent> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = lengths.len();
    (0..laps * n)
        .map(|i| {
            let e1: f64 = rng.sample(StandardNormal);
            let e2: f64 = rng.sample(StandardNormal);
            CornerEvent {
                kind: kinds[i % n],
                path_length: (lengths[i % n] * (1.0 + sigma * e1)).max(1e-3),
                heading_change: turns[i % n] * (1.0 + sigma * e2),
                time: i as f64,
            }
        })
        .collect()
}

fn worlds() -> Vec<(&'static str, Vec<CornerEvent>, CornerKind, f64)> {
    use CornerKind::{Exterior as E, Interior as I};
    let mut out = Vec::new();
    for sigma in [0.04, 0.12] {
        out.push((
            if sigma < 0.1 { "rect-4%" } else { "rect-12%" },
            stream(
                &[4.0, 3.0, 4.0, 3.0],
                &[I; 4],
                &[FRAC_PI_2; 4],
                10,
                sigma,
                1,
            ),
            I,
            sigma,
        ));
        out.push((
            if sigma < 0.1 {
                "l-room-4%"
            } else {
                "l-room-12%"
            },
            stream(
                &[4.0, 2.0, 2.0, 1.5, 2.0, 3.5],
                &[I, I, E, I, I, I],
                &[
                    FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, FRAC_PI_2,
                ],
                10,
                sigma,
                2,
            ),
            I,
            sigma,
        ));
    }
    out
}

fn bench_runs(c: &mut Criterion) {
    let mut g = c.benchmark_group("mapper_run");
    for (name, events, start, sigma) in worlds() {
        let params = MapperParams {
            odometry: OdometryModel::paper(100.0 * sigma),
            // Never accept, so every event of the run does the full work.
            beta: 0.999_999_999,
            ..MapperParams::default()
        };
        g.bench_with_input(BenchmarkId::new("quiet", name), &events, |b, evs| {
            b.iter(|| {
                let mut m = Mapper::with_start_kind(params.clone(), start).unwrap();
                for e in evs {
                    black_box(m.observe_quiet(e).unwrap());
                }
                black_box(m.made().len())
            })
        });
        g.bench_with_input(BenchmarkId::new("verbose", name), &events, |b, evs| {
            b.iter(|| {
                let mut m = Mapper::with_start_kind(params.clone(), start).unwrap();
                let mut out = Vec::new();
                for e in evs {
                    m.observe(e, &mut out);
                }
                black_box(out.len())
            })
        });
    }
    g.finish();
}

fn bench_bpa(c: &mut Criterion) {
    let mut g = c.benchmark_group("algorithm1");
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for n in [4usize, 8, 12] {
        let raw: Vec<f64> = (0..n).map(|_| rng.random::<f64>()).collect();
        let s: f64 = raw.iter().sum();
        let phi: Vec<f64> = raw.iter().map(|x| x / s).collect();
        g.bench_with_input(BenchmarkId::from_parameter(n), &phi, |b, phi| {
            b.iter(|| black_box(compute_bpa(black_box(phi), EtaWeighting::Paper)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench_runs, bench_bpa);
criterion_main!(benches);
