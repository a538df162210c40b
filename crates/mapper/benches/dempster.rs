//! Criterion benches of Dempster's rule: the dense commonality path on random dense masses,
//! the pairwise path on random masses with 8–32 focal elements (and the dense path and the
//! engine's choice on the same operands), for |Θ| = 4 … 20; and a dense global mass combined
//! with a simple support function (eq. 6).
//!
//! `cargo bench -p cornerbot-mapper --bench dempster -- --warm-up-time 1 --measurement-time 3`
//!
//! The ids are `combine_dense/N`, `combine_sparse/{pairwise,dense_path,auto}/nN/kK` and
//! `combine_simple_support/auto/N`. A filter before the options is a regular expression over them,
//! so `-- 'combine_dense/(4|12|20)$' --warm-up-time 1 --measurement-time 3` runs three sizes only
//! (`combine_dense/1` would also match 12 … 18).

use std::hint::black_box;

use cornerbot_mapper::dempster::{Mass, Set};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random dense mass: every non-empty subset gets a uniform random weight, normalised.
fn random_dense(rng: &mut ChaCha8Rng, n: usize) -> Mass {
    let mut v: Vec<f64> = (0..1usize << n).map(|_| rng.random::<f64>()).collect();
    v[0] = 0.0;
    let s: f64 = v.iter().sum();
    v.iter_mut().for_each(|x| *x /= s);
    Mass::from_dense(n, v).expect("valid dense mass")
}

/// A random sparse mass with `k` focal elements (Θ among them, so combinations never totally
/// conflict), random sets and weights.
fn random_sparse(rng: &mut ChaCha8Rng, n: usize, k: usize) -> Mass {
    let theta: Set = (1 << n) - 1;
    let k = k.min((1 << n) - 1);
    let mut sets = vec![theta];
    while sets.len() < k {
        let a = rng.random::<u32>() & theta;
        if a != 0 && !sets.contains(&a) {
            sets.push(a);
        }
    }
    let w: Vec<f64> = sets.iter().map(|_| rng.random::<f64>() + 0.01).collect();
    let s: f64 = w.iter().sum();
    Mass::from_focal(n, sets.into_iter().zip(w.into_iter().map(|x| x / s))).expect("valid mass")
}

fn bench_dense(c: &mut Criterion) {
    let mut g = c.benchmark_group("combine_dense");
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for n in (4..=20).step_by(2) {
        let (a, b) = (random_dense(&mut rng, n), random_dense(&mut rng, n));
        g.throughput(Throughput::Elements(1 << n));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |bch, _| {
            bch.iter(|| {
                black_box(&a)
                    .combine_dense(black_box(&b))
                    .expect("combines")
            })
        });
    }
    g.finish();
}

fn bench_sparse(c: &mut Criterion) {
    let mut g = c.benchmark_group("combine_sparse");
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for n in (4..=20).step_by(4) {
        for k in [8usize, 16, 32] {
            let (a, b) = (random_sparse(&mut rng, n, k), random_sparse(&mut rng, n, k));
            let id = format!("n{n}/k{k}");
            // The pairwise path forced (with its cheaper accumulator) ...
            g.bench_function(BenchmarkId::new("pairwise", &id), |bch| {
                bch.iter(|| {
                    black_box(&a)
                        .combine_sparse(black_box(&b))
                        .expect("combines")
                })
            });
            // ... the dense path forced on the same operands, where it is affordable ...
            if n <= 12 {
                g.bench_function(BenchmarkId::new("dense_path", &id), |bch| {
                    bch.iter(|| {
                        black_box(&a)
                            .combine_dense(black_box(&b))
                            .expect("combines")
                    })
                });
            }
            // ... and the engine's own choice.
            g.bench_function(BenchmarkId::new("auto", &id), |bch| {
                bch.iter(|| black_box(&a).combine(black_box(&b)).expect("combines"))
            });
        }
    }
    g.finish();
}

/// The eq. 6 case: a dense global b.p.a. combined with a simple support function.
fn bench_support(c: &mut Criterion) {
    let mut g = c.benchmark_group("combine_simple_support");
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for n in (8..=20).step_by(4) {
        let global = random_dense(&mut rng, n);
        let support = Mass::simple_support(n, 1 << (n - 1), 0.3).expect("valid");
        g.bench_with_input(BenchmarkId::new("auto", n), &n, |bch, _| {
            bch.iter(|| {
                black_box(&global)
                    .combine(black_box(&support))
                    .expect("combines")
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_dense, bench_sparse, bench_support);
criterion_main!(benches);
