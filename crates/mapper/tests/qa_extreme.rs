//! QA under hostile and extreme inputs: streams and parameters the mapper was not tuned for.
//! Every emitted event passes an invariant checker; long streams finish quickly with bounded
//! live hypotheses.

use std::time::Instant;

use cornerbot_mapper as mapper;
use hal::{CornerEvent, CornerKind};
use mapper::{
    BpaReading, ChiSquareDof, EtaWeighting, Mapper, MapperEvent, MapperParams, OdometryModel,
    SetMass,
};
use std::f64::consts::FRAC_PI_2;

use CornerKind::{Exterior as E, Interior as I};

fn ev(kind: CornerKind, path_length: f64, heading_change: f64) -> CornerEvent {
    CornerEvent {
        kind,
        path_length,
        heading_change,
        time: 0.0,
    }
}

fn check_masses(what: &str, list: &[SetMass]) {
    let mut sum = 0.0;
    for s in list {
        assert!(s.mass.is_finite() && s.mass >= 0.0, "{what}: {s:?}");
        assert_eq!(s.set.len(), s.mask.count_ones() as usize, "{what}: {s:?}");
        sum += s.mass;
    }
    assert!((sum - 1.0).abs() <= 1e-9, "{what}: masses sum to {sum}");
}

/// The invariants of docs/trace-format.md on one mapper event.
fn check(e: &MapperEvent) {
    let fin = |x: f64| x.is_finite();
    match e {
        MapperEvent::Vertex {
            path_length,
            heading_change,
            pose,
            covariance,
            ..
        } => {
            assert!(fin(*path_length) && fin(*heading_change), "{e:?}");
            assert!(pose.iter().copied().all(fin), "{e:?}");
            assert!(covariance.iter().flatten().copied().all(fin), "{e:?}");
        }
        MapperEvent::HypothesisMade {
            mahalanobis2,
            initial_support,
            ..
        } => {
            assert!(fin(*mahalanobis2) && *mahalanobis2 >= 0.0, "{e:?}");
            assert!((0.0..=1.0).contains(initial_support), "{e:?}");
        }
        MapperEvent::Evidence {
            phi_raw,
            phi0,
            bpa,
            tests,
            ..
        } => {
            assert!(
                phi_raw.iter().all(|(_, p)| (0.0..=1.0).contains(p)),
                "{e:?}"
            );
            assert!((0.0..=1.0).contains(phi0), "{e:?}");
            for t in tests {
                assert!(
                    fin(t.mean) && fin(t.sigma) && fin(t.z2) && t.z2 >= 0.0,
                    "{t:?}"
                );
                assert!((0.0..=1.0).contains(&t.phi), "{t:?}");
            }
            check_masses("evidence bpa", bpa);
        }
        MapperEvent::Belief {
            global,
            conflict,
            total_conflict,
            hypotheses,
            bel_none,
            pl_none,
            frame,
            ..
        } => {
            check_masses("global", global);
            if *total_conflict {
                assert_eq!(*conflict, 1.0, "{e:?}");
            } else {
                assert!((0.0..1.0).contains(conflict), "K = {conflict}");
            }
            assert_eq!(frame.len(), hypotheses.len() + 1);
            for h in hypotheses {
                assert!(fin(h.bel) && fin(h.pl), "{h:?}");
                assert!(
                    h.bel >= 0.0 && h.bel <= h.pl + 1e-12 && h.pl <= 1.0 + 1e-12,
                    "{h:?}"
                );
            }
            assert!(fin(*bel_none) && fin(*pl_none) && *bel_none <= *pl_none + 1e-12);
        }
        MapperEvent::Dropped { pl, .. } => assert!((0.0..=1.0 + 1e-12).contains(pl), "{e:?}"),
        MapperEvent::Accepted { belief, .. } => {
            assert!(*belief > 0.0 && *belief <= 1.0 + 1e-12, "{e:?}")
        }
        MapperEvent::Rejected { .. } | MapperEvent::Merged { .. } => {}
        MapperEvent::InputRejected { reason, .. } => assert!(!reason.is_empty()),
    }
    // Serialised, no number becomes null.
    let json = serde_json::to_string(e).unwrap();
    assert!(
        !json.contains("null") || matches!(e, MapperEvent::Belief { .. }),
        "{json}"
    );
}

/// Runs `stream` through a mapper (observe, checked) and the quiet path; returns the mapper,
/// the largest number of live hypotheses seen and the elapsed seconds.
fn run(
    params: &MapperParams,
    start: Option<CornerKind>,
    stream: impl Iterator<Item = CornerEvent>,
) -> (Mapper, usize, f64) {
    let t0 = Instant::now();
    let mk = || match start {
        Some(k) => Mapper::with_start_kind(params.clone(), k).unwrap(),
        None => Mapper::new(params.clone()).unwrap(),
    };
    let mut m = mk();
    let mut q = mk();
    let mut most = 0;
    let mut events = Vec::new();
    for e in stream {
        events.clear();
        m.observe(&e, &mut events);
        let quiet = q.observe_quiet(&e);
        assert_eq!(
            quiet.is_err(),
            matches!(events.first(), Some(MapperEvent::InputRejected { .. }))
        );
        for x in &events {
            check(x);
        }
        most = most.max(m.hypotheses().len());
        assert!(m.global().frame_size() <= params.max_frame);
    }
    assert_eq!(m.made(), q.made());
    (m, most, t0.elapsed().as_secs_f64())
}

/// A noisy 4 m × 3 m room (deterministic noise, about σ% = 16): w1's undecided case, many
/// hypotheses, none accepted for hundreds of corners at the default β.
fn noisy_room(n: usize) -> Vec<CornerEvent> {
    let mut s: u64 = 999;
    let mut gauss = move || {
        // Irwin–Hall: 12 uniforms minus 6, close enough to N(0, 1) here.
        let mut a = 0.0;
        for _ in 0..12 {
            s = s
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            a += (s >> 11) as f64 / (1u64 << 53) as f64;
        }
        a - 6.0
    };
    (0..n)
        .map(|i| {
            ev(
                I,
                [4.0, 3.0][i % 2] * (1.0 + 0.16 * gauss()),
                FRAC_PI_2 * (1.0 + 0.16 * gauss()),
            )
        })
        .collect()
}

#[test]
fn a_hundred_thousand_identical_corners_finish_in_seconds_with_a_bounded_frame() {
    let params = MapperParams::default();
    // An exact rectangle: H4 is accepted early, the rest only add vertices.
    let rect = (0..100_000).map(|i| ev(I, [4.0, 3.0][i % 2], FRAC_PI_2));
    let (m, most, t) = run(&params, Some(I), rect);
    eprintln!("100,000 rectangle corners: {t:.2} s, at most {most} live hypotheses");
    assert_eq!(m.accepted().map(|a| a.vertex.0), Some(4));
    assert_eq!(m.map().vertices().len(), 100_001);
    assert!(t < 30.0, "{t} s");
    // Identical corners of alternating kinds under a huge error model: a hypothesis at every
    // other vertex, each rejected on structure at the next, never accepted.
    let wide = MapperParams {
        odometry: OdometryModel::paper(1000.0),
        ..MapperParams::default()
    };
    let alt = (0..100_000).map(|i| ev([I, E][i % 2], 1.0, 0.3));
    let (m, most, t) = run(&wide, None, alt);
    eprintln!("100,000 alternating corners: {t:.2} s, at most {most} live hypotheses");
    assert!(most < wide.max_frame);
    assert!(t < 30.0, "{t} s");
    assert_eq!(m.events_seen(), 100_000);
    // The noisy room keeps the frame full (|Θ| = max_frame hit again and again).
    let (m, most, t) = run(&params, Some(I), noisy_room(2_000).into_iter());
    eprintln!("2,000 noisy room corners: {t:.2} s, at most {most} live hypotheses");
    assert_eq!(most, params.max_frame - 1);
    assert!(m.made().len() > 100);
    assert!(t < 30.0, "{t} s");
}

#[test]
fn non_finite_and_out_of_range_inputs_are_rejected_by_name() {
    let cases = [
        (ev(I, f64::NAN, 1.0), "path_length"),
        (ev(I, f64::INFINITY, 1.0), "path_length"),
        (ev(I, 0.0, 1.0), "path_length"),
        (ev(I, -1.0, 1.0), "path_length"),
        (ev(I, 1e9, 1.0), "path_length"),
        (ev(I, 1.0, f64::NAN), "heading_change"),
        (ev(I, 1.0, f64::NEG_INFINITY), "heading_change"),
        (ev(I, 1.0, 1e6), "heading_change"),
        (ev(I, 1.0, -1e6), "heading_change"),
        (
            CornerEvent {
                time: f64::NAN,
                ..ev(I, 1.0, 1.0)
            },
            "time",
        ),
    ];
    let mut m = Mapper::with_start_kind(MapperParams::default(), I).unwrap();
    for (e, field) in &cases {
        let mut events = Vec::new();
        m.observe(e, &mut events);
        match events.as_slice() {
            [MapperEvent::InputRejected { index, reason }] => {
                // 1-based, among every event given (the rejected ones too).
                assert_eq!(*index, m.events_seen());
                assert!(reason.contains(field), "{reason}");
            }
            other => panic!("{e:?}: {other:?}"),
        }
        let err = m.try_observe(e, &mut events).unwrap_err();
        assert!(err.to_string().contains(field), "{err}");
        assert!(m.observe_quiet(e).is_err());
    }
    assert_eq!(m.map().vertices().len(), 1, "the map is unchanged");
    // Edge values that are valid: subnormal and the largest length, zero and ±1e3 rad turns.
    let (m, _, _) = run(
        &MapperParams::default(),
        Some(I),
        [
            ev(I, 5e-324, 0.0),
            ev(E, 1e6, 1e3),
            ev(I, 1e-9, -1e3),
            ev(I, 1.0, 5e-324),
            ev(E, 1e-300, -0.0),
        ]
        .into_iter(),
    );
    assert_eq!(m.map().vertices().len(), 6);
}

#[test]
fn no_corners_and_a_first_corner_only() {
    let m = Mapper::with_start_kind(MapperParams::default(), I).unwrap();
    assert!(m.accepted().is_none() && m.hypotheses().is_empty());
    assert_eq!(m.self_similarity().vertices, 0);
    assert!(m.self_similarity().total_bits.is_finite());
    for start in [Some(I), None] {
        for kind in [I, E] {
            let (m, _, _) = run(
                &MapperParams::default(),
                start,
                [ev(kind, 2.0, FRAC_PI_2)].into_iter(),
            );
            assert_eq!(m.map().vertices().len(), 2);
            assert!(m.self_similarity().total_bits.is_finite());
        }
    }
}

#[test]
fn parameters_at_their_edges_validate_and_run_and_just_past_them_are_refused() {
    let d = MapperParams::default();
    let with = |f: &dyn Fn(&mut MapperParams)| {
        let mut p = d.clone();
        f(&mut p);
        p
    };
    let bad = [
        ("alpha", with(&|p| p.alpha = 0.0)),
        ("alpha", with(&|p| p.alpha = 1.0)),
        ("beta", with(&|p| p.beta = 0.0)),
        ("beta", with(&|p| p.beta = 1.0)),
        ("beta", with(&|p| p.beta = f64::NAN)),
        ("max_frame", with(&|p| p.max_frame = 1)),
        ("max_frame", with(&|p| p.max_frame = 21)),
        ("nth_lap.window", with(&|p| p.nth_lap.window = 0)),
        ("nth_lap.window", with(&|p| p.nth_lap.window = 65)),
        ("nth_lap.min_count", with(&|p| p.nth_lap.min_count = 0)),
        ("nth_lap.min_count", with(&|p| p.nth_lap.min_count = 5)),
        ("nth_lap.eta_max", with(&|p| p.nth_lap.eta_max = -1e-300)),
        (
            "nth_lap.eta_max",
            with(&|p| p.nth_lap.eta_max = 1.0 + 1e-15),
        ),
        (
            "nth_lap.min_phi",
            with(&|p| p.nth_lap.min_phi = f64::INFINITY),
        ),
    ];
    for (field, p) in &bad {
        let err = Mapper::new(p.clone()).unwrap_err();
        assert!(err.to_string().contains(field), "{field}: {err}");
    }
    let mut good: Vec<(String, MapperParams)> = Vec::new();
    for x in [1e-300, 1e-15, 1.0 - 1e-15, 1.0 - 1e-16] {
        good.push((format!("alpha {x:e}"), with(&|p| p.alpha = x)));
        good.push((format!("beta {x:e}"), with(&|p| p.beta = x)));
    }
    good.push(("max_frame 2".into(), with(&|p| p.max_frame = 2)));
    for (w, c, e, phi) in [(1, 1, 0.0, 0.0), (64, 64, 1.0, 1.0), (64, 1, 1.0, 0.0)] {
        good.push((
            format!("nth_lap {w}/{c}/{e}/{phi}"),
            with(&|p| {
                p.nth_lap = mapper::NthLapParams {
                    enabled: true,
                    eta_max: e,
                    min_phi: phi,
                    window: w,
                    min_count: c,
                }
            }),
        ));
    }
    good.push(("nth_lap off".into(), with(&|p| p.nth_lap.enabled = false)));
    for bpa in [BpaReading::MassConserving, BpaReading::Printed] {
        for eta in [EtaWeighting::Paper, EtaWeighting::Renormalised] {
            for dof in [ChiSquareDof::N, ChiSquareDof::NMinusOne] {
                good.push((
                    format!("{bpa:?} {eta:?} {dof:?}"),
                    with(&|p| {
                        p.bpa = bpa;
                        p.eta = eta;
                        p.dof = dof;
                    }),
                ));
            }
        }
    }
    good.push((
        "largest error model".into(),
        with(&|p| {
            p.odometry = OdometryModel {
                sigma_length: 10.0,
                sigma_turn: 10.0,
                sigma_length_floor: 1e3,
                sigma_turn_floor: 10.0,
                sigma_turn_floor_exterior: Some(10.0),
            };
            p.r_star = 1e6;
        }),
    ));
    good.push((
        "smallest error model".into(),
        with(&|p| {
            p.odometry = OdometryModel {
                sigma_length: 1e-300,
                sigma_turn: 0.0,
                ..OdometryModel::paper(10.0)
            };
            p.r_star = 1e-300;
        }),
    ));
    let room = noisy_room(300);
    for (name, p) in &good {
        p.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        for start in [Some(I), None] {
            let (_, most, t) = run(p, start, room.iter().copied());
            assert!(most < p.max_frame, "{name}");
            assert!(t < 20.0, "{name}: {t} s");
        }
    }
    // max_frame = 20 is valid; its dense b.p.a.s (2^20 masses) make each step slow, so only a
    // few corners here.
    let p = with(&|p| p.max_frame = 20);
    let (_, _, t) = run(&p, Some(I), room[..8].iter().copied());
    eprintln!("max_frame 20, 8 corners: {t:.2} s");
}

/// Lengths so small that σ̂² underflows gave z² = 0/0 = NaN (and Φ = 0 for a fair match).
#[test]
fn tiny_lengths_give_a_finite_fit() {
    use mapper::evidence::goodness_of_fit;
    let model = OdometryModel::paper(10.0);
    for scale in [1.0, 1e-160, 1e-170, 1e-300] {
        let f = goodness_of_fit(&[scale, 1.5 * scale], &model, ChiSquareDof::N);
        // Deviations ±0.25·s, σ̂ = 0.125·s: z² = 8 whatever s, Φ = P(χ²₂ > 8) = e^{−4}.
        assert!((f.z2 - 8.0).abs() < 1e-9, "{scale:e}: {f:?}");
        assert!((f.phi - (-4.0f64).exp()).abs() < 1e-9, "{scale:e}: {f:?}");
    }
    // Subnormal: σ̂ itself underflows to 0 (and the deviations with it): no NaN either.
    let f = goodness_of_fit(&[5e-324, 1e-323], &model, ChiSquareDof::N);
    assert!(f.z2.is_finite() && (0.0..=1.0).contains(&f.phi), "{f:?}");
    // And through the mapper: every event of a stream of tiny corners passes the checker.
    let p = MapperParams {
        r_star: 1e-300,
        ..MapperParams::default()
    };
    for len in [1e-170, 1e-300, 5e-324] {
        let stream = (0..60).map(|i| ev([E, I, I][i % 3], len * [1.0, 1.5, 1.2][i % 3], 2.1));
        run(&p, Some(I), stream);
    }
}
