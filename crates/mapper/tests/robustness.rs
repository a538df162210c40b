//! Random corner-event streams never make the mapper panic or produce NaN: after every event the
//! global b.p.a. is valid, Bel <= Pl, the frame respects its limit, and every number in the event
//! stream is finite.

use cornerbot_mapper as mapper;
use hal::{CornerEvent, CornerKind};
use mapper::{
    ChiSquareDof, EtaWeighting, Mapper, MapperEvent, MapperParams, OdometryModel, SetMass,
};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;

fn event_strategy() -> impl Strategy<Value = CornerEvent> {
    (
        any::<bool>(),
        prop_oneof![
            40 => 0.05f64..10.0,
            10 => 1e-6f64..0.05,
            10 => 10.0f64..1e3,
            1 => Just(f64::NAN),
            1 => Just(-1.0),
            1 => Just(0.0),
            1 => Just(1e300)
        ],
        prop_oneof![
            30 => -3.2f64..3.2,
            10 => Just(std::f64::consts::FRAC_PI_2),
            10 => Just(0.0),
            1 => Just(f64::INFINITY),
            1 => Just(1e9)
        ],
    )
        .prop_map(|(interior, path_length, heading_change)| CornerEvent {
            kind: if interior {
                CornerKind::Interior
            } else {
                CornerKind::Exterior
            },
            path_length,
            heading_change,
            time: 0.0,
        })
}

fn params_strategy() -> impl Strategy<Value = MapperParams> {
    (
        0.01f64..0.4,
        any::<bool>(),
        any::<bool>(),
        2usize..=8,
        prop_oneof![Just(0.99), 0.5f64..0.999_999],
        0.05f64..2.0,
    )
        .prop_map(
            |(sigma, renorm, nm1, max_frame, beta, r_star)| MapperParams {
                odometry: OdometryModel::paper(100.0 * sigma),
                eta: if renorm {
                    EtaWeighting::Renormalised
                } else {
                    EtaWeighting::Paper
                },
                dof: if nm1 {
                    ChiSquareDof::NMinusOne
                } else {
                    ChiSquareDof::N
                },
                max_frame,
                beta,
                r_star,
                ..MapperParams::default()
            },
        )
}

fn check_set_masses(list: &[SetMass]) -> Result<(), TestCaseError> {
    let mut sum = 0.0f64;
    for s in list {
        prop_assert!(s.mass.is_finite() && s.mass >= 0.0, "{:?}", s);
        prop_assert!(s.mask != 0);
        prop_assert_eq!(s.set.len(), s.mask.count_ones() as usize);
        sum += s.mass;
    }
    prop_assert!((sum - 1.0).abs() < 1e-9, "sum {}", sum);
    Ok(())
}

fn check_event(e: &MapperEvent) -> Result<(), TestCaseError> {
    match e {
        MapperEvent::Vertex {
            pose, covariance, ..
        } => {
            prop_assert!(pose.iter().all(|x| x.is_finite()));
            prop_assert!(covariance.iter().flatten().all(|x| x.is_finite()));
        }
        MapperEvent::HypothesisMade {
            mahalanobis2,
            initial_support,
            ..
        } => {
            prop_assert!(mahalanobis2.is_finite() && *mahalanobis2 >= 0.0);
            prop_assert!((0.0..=1.0).contains(initial_support));
        }
        MapperEvent::Evidence {
            phi_raw,
            phi0,
            bpa,
            tests,
            ..
        } => {
            prop_assert!(phi_raw.iter().all(|(_, p)| (0.0..=1.0).contains(p)));
            prop_assert!((0.0..=1.0).contains(phi0));
            prop_assert!(tests
                .iter()
                .all(|t| t.z2 >= 0.0 && t.mean.is_finite() && t.sigma.is_finite()));
            check_set_masses(bpa)?;
        }
        MapperEvent::Belief {
            global,
            conflict,
            hypotheses,
            bel_none,
            pl_none,
            frame,
            ..
        } => {
            check_set_masses(global)?;
            prop_assert!((0.0..=1.0 + 1e-12).contains(conflict), "K = {}", conflict);
            prop_assert_eq!(frame.len(), hypotheses.len() + 1);
            for h in hypotheses {
                prop_assert!(h.bel >= -1e-12 && h.bel <= h.pl + 1e-12 && h.pl <= 1.0 + 1e-12);
            }
            prop_assert!(*bel_none <= *pl_none + 1e-12);
        }
        MapperEvent::Dropped { pl, .. } => prop_assert!((0.0..=1.0 + 1e-12).contains(pl)),
        MapperEvent::Accepted { belief, .. } => prop_assert!(*belief > 0.5 && *belief <= 1.0),
        MapperEvent::Rejected { .. }
        | MapperEvent::Merged { .. }
        | MapperEvent::InputRejected { .. } => {}
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn random_streams_keep_every_mass_valid(
        params in params_strategy(),
        stream in proptest::collection::vec(event_strategy(), 1..48),
        start_interior in any::<bool>(),
    ) {
        let start = if start_interior { CornerKind::Interior } else { CornerKind::Exterior };
        let max_frame = params.max_frame;
        let beta = params.beta;
        let mut m = Mapper::with_start_kind(params.clone(), start).unwrap();
        let mut quiet = Mapper::with_start_kind(params, start).unwrap();
        for e in &stream {
            let mut ev = Vec::new();
            let before = m.map().vertices().len();
            m.observe(e, &mut ev);
            let q = quiet.observe_quiet(e);
            if matches!(ev.first(), Some(MapperEvent::InputRejected { .. })) {
                // Bad input: reported, ignored, and refused by the quiet path too.
                prop_assert_eq!(ev.len(), 1);
                prop_assert_eq!(m.map().vertices().len(), before);
                prop_assert!(q.is_err());
                continue;
            }
            prop_assert!(q.is_ok());
            prop_assert_eq!(m.map().vertices().len(), before + 1);
            for x in &ev {
                check_event(x)?;
            }
            let g = m.global();
            prop_assert!(g.frame_size() <= max_frame);
            prop_assert_eq!(g.frame_size(), m.hypotheses().len() + 1);
            let total: f64 = g.focal().iter().map(|&(_, x)| x).sum();
            prop_assert!((total - 1.0).abs() < 1e-9);
            for h in m.hypotheses() {
                prop_assert!(h.bel.is_finite() && h.pl.is_finite() && h.bel <= h.pl + 1e-12);
                if m.accepted().is_none() {
                    // Not accepted means nobody is above β.
                    prop_assert!(h.bel <= beta);
                }
            }
            prop_assert_eq!(m.accepted(), quiet.accepted());
        }
        prop_assert_eq!(m.made(), quiet.made());
        let s = m.self_similarity();
        prop_assert!(s.total_bits.is_finite() && s.total_bits >= 0.0);
    }
}

/// Seeded random streams in small, noisy worlds: every path of the state machine is taken (made,
/// rejected, merged, dropped, accepted) and every event passes the same checks.
#[test]
fn seeded_random_streams_exercise_every_path() {
    let mut rng = ChaCha8Rng::seed_from_u64(0xc0_47e7);
    let mut counts: BTreeMap<&'static str, usize> = BTreeMap::new();
    for _ in 0..300 {
        let sigma = rng.random_range(0.05..0.4);
        let params = MapperParams {
            odometry: OdometryModel::paper(100.0 * sigma),
            max_frame: rng.random_range(2..=6),
            beta: if rng.random_bool(0.5) { 0.99 } else { 0.9999 },
            ..MapperParams::default()
        };
        // A small room of n corners with random kinds, revisited exactly each lap, noise added.
        let n = rng.random_range(2..=6);
        let kinds: Vec<CornerKind> = (0..n)
            .map(|_| {
                if rng.random_bool(0.7) {
                    CornerKind::Interior
                } else {
                    CornerKind::Exterior
                }
            })
            .collect();
        let lengths: Vec<f64> = (0..n).map(|_| rng.random_range(0.5..5.0)).collect();
        let turn = std::f64::consts::TAU / n as f64;
        let mut m = Mapper::with_start_kind(params, kinds[n - 1]).unwrap();
        for i in 0..40 {
            let e = CornerEvent {
                // Occasionally report the wrong kind, to trigger structural mismatches.
                kind: if rng.random_bool(0.05) {
                    CornerKind::Exterior
                } else {
                    kinds[i % n]
                },
                path_length: lengths[i % n] * (1.0 + sigma * rng.random_range(-1.5..1.5)),
                heading_change: turn * (1.0 + sigma * rng.random_range(-1.5..1.5)),
                time: i as f64,
            };
            let mut ev = Vec::new();
            m.observe(&e, &mut ev);
            for x in &ev {
                check_event(x).unwrap_or_else(|err| panic!("{err}: {x:?}"));
                let name = match x {
                    MapperEvent::HypothesisMade { .. } => "made",
                    MapperEvent::Rejected { .. } => "rejected",
                    MapperEvent::Merged { .. } => "merged",
                    MapperEvent::Dropped { .. } => "dropped",
                    MapperEvent::Accepted { .. } => "accepted",
                    MapperEvent::Belief {
                        total_conflict: true,
                        ..
                    } => "total_conflict",
                    _ => continue,
                };
                *counts.entry(name).or_default() += 1;
            }
        }
    }
    eprintln!("{counts:?}");
    for path in ["made", "rejected", "merged", "dropped", "accepted"] {
        assert!(
            counts.get(path).copied().unwrap_or(0) > 0,
            "{path} never happened: {counts:?}"
        );
    }
}
