//! End-to-end behaviour of the loop-closing mapper on synthetic corner-event streams: hypotheses
//! made where expected, structural rejection, acceptance at the right vertex (exact and noisy
//! traversals), nth-lap merging, the frame limit, quiet/verbose equivalence, bad input.

mod support;

use cornerbot_mapper as mapper;
use hal::{CornerEvent, CornerKind};
use mapper::{
    Fate, HypothesisId, Mapper, MapperEvent, MapperParams, OdometryModel, RejectReason, VertexId,
};
use support::{exact, l_room, noisy, rectangle};

fn run(m: &mut Mapper, stream: &[CornerEvent]) -> Vec<MapperEvent> {
    let mut events = Vec::new();
    for e in stream {
        m.observe(e, &mut events);
    }
    events
}

fn params(sigma_percent: f64) -> MapperParams {
    MapperParams {
        odometry: OdometryModel::paper(sigma_percent),
        ..MapperParams::default()
    }
}

#[test]
fn zero_noise_rectangle_closes_at_v4() {
    let room = rectangle();
    let mut m = Mapper::with_start_kind(params(10.0), room.start_kind()).unwrap();
    let events = run(&mut m, &exact(&room, 3));
    let a = *m.accepted().expect("loop closed");
    assert_eq!(a.hypothesis, HypothesisId(4));
    assert_eq!(a.vertex, VertexId(4));
    // The first measurement after v_4 (ℓ_5 vs ℓ_1, identical) gives Φ = 1: m({H_4}) = 1.
    assert_eq!(a.at_vertex, VertexId(5));
    assert!(a.belief > 0.99);
    // Exactly one hypothesis was made, at v_4, with v_0 exactly at its mean.
    let made = m.made();
    assert_eq!(made.len(), 1);
    assert!(made[0].mahalanobis2 < 1e-12);
    assert!(made[0].initial_support > 0.0 && made[0].initial_support < 1.0);
    assert_eq!(made[0].fate, Fate::Accepted { at: VertexId(5) });
    // After acceptance only vertices are recorded.
    let after: Vec<&MapperEvent> = events
        .iter()
        .skip_while(|e| !matches!(e, MapperEvent::Accepted { .. }))
        .skip(1)
        .collect();
    assert_eq!(after.len(), 12 - 5);
    assert!(after
        .iter()
        .all(|e| matches!(e, MapperEvent::Vertex { .. })));
    // The map folds onto the 4-edge loop; every physical edge has all its 3 measurements.
    let c = m.map().closure().unwrap();
    assert_eq!(c.loop_length, 4);
    for (i, e) in c.edges.iter().enumerate() {
        assert_eq!(e.traversals.len(), 3);
        assert_eq!(e.mean_length, room.lengths[i]);
    }
    assert_eq!(m.map().place_of(VertexId(9)), VertexId(1));
}

#[test]
fn zero_noise_rectangle_closes_without_knowing_the_start_kind() {
    let room = rectangle();
    let mut m = Mapper::new(params(10.0)).unwrap();
    run(&mut m, &exact(&room, 3));
    assert_eq!(m.accepted().map(|a| a.vertex), Some(VertexId(4)));
}

#[test]
fn hypotheses_are_made_exactly_where_the_region_contains_v0() {
    // Exact L-room, σ = 5 %: v_0 lies in R^α only at the end of each lap (v_6), not at the
    // other interior corners, which are metres away with decimetre uncertainty.
    let room = l_room();
    let mut p = params(5.0);
    p.beta = 0.999_999_999; // keep deciding, so every lap gets its chance
    let mut m = Mapper::with_start_kind(p, room.start_kind()).unwrap();
    let events = run(&mut m, &exact(&room, 1));
    let made: Vec<VertexId> = events
        .iter()
        .filter_map(|e| match e {
            MapperEvent::HypothesisMade { vertex, .. } => Some(*vertex),
            _ => None,
        })
        .collect();
    assert_eq!(made, vec![VertexId(6)]);

    // Same room with v_0 declared exterior: no hypothesis at the interior v_6.
    let mut m = Mapper::with_start_kind(params(5.0), CornerKind::Exterior).unwrap();
    run(&mut m, &exact(&room, 1));
    assert!(m.made().is_empty());

    // A straight corridor of corners never comes back: no hypothesis.
    let line: Vec<CornerEvent> = (1..=10)
        .map(|i| CornerEvent {
            kind: CornerKind::Interior,
            path_length: 2.0,
            heading_change: 0.0,
            time: f64::from(i),
        })
        .collect();
    let mut m = Mapper::with_start_kind(params(10.0), CornerKind::Interior).unwrap();
    run(&mut m, &line);
    assert!(m.made().is_empty());
}

#[test]
fn the_region_test_switches_at_the_chi2_quantile() {
    // One lap of a square with side 3 m whose last edge is short by `gap`: v_4 sits `gap` from v_0
    // along the final heading. The hypothesis is made iff d² <= χ²₂(0.99) = 9.21.
    let sq = |gap: f64| -> Vec<CornerEvent> {
        (0..4)
            .map(|i| CornerEvent {
                kind: CornerKind::Interior,
                path_length: if i == 3 { 3.0 - gap } else { 3.0 },
                heading_change: std::f64::consts::FRAC_PI_2,
                time: f64::from(i),
            })
            .collect()
    };
    let mut last = None;
    for gap in [0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.5, 2.0] {
        let mut m = Mapper::with_start_kind(params(5.0), CornerKind::Interior).unwrap();
        let mut ev = Vec::new();
        for e in sq(gap) {
            m.observe(&e, &mut ev);
        }
        let pose = m.map().last().pose;
        let d2 = mapper::hypothesis::start_in_region(&pose, 0.99).mahalanobis2;
        assert_eq!(
            !m.made().is_empty(),
            d2 <= 9.210_340_371_976_18,
            "gap {gap}"
        );
        if let Some(prev) = last {
            assert!(d2 > prev, "d² grows with the gap");
        }
        last = Some(d2);
        if let Some(r) = m.made().first() {
            assert_eq!(r.mahalanobis2, d2);
        }
    }
}

#[test]
fn structural_mismatch_rejects_the_hypothesis() {
    let room = rectangle();
    let mut stream = exact(&room, 1);
    // v_5 corresponds to v_1 (interior) under H_4; report it exterior.
    stream.push(CornerEvent {
        kind: CornerKind::Exterior,
        path_length: 4.0,
        heading_change: -std::f64::consts::FRAC_PI_2,
        time: 20.0,
    });
    let mut m = Mapper::with_start_kind(params(10.0), room.start_kind()).unwrap();
    let events = run(&mut m, &stream);
    let rejected: Vec<&MapperEvent> = events
        .iter()
        .filter(|e| matches!(e, MapperEvent::Rejected { .. }))
        .collect();
    assert_eq!(rejected.len(), 1);
    match rejected[0] {
        MapperEvent::Rejected {
            hypothesis,
            vertex,
            reason:
                RejectReason::StructuralMismatch {
                    corresponds_to,
                    expected,
                    found,
                },
        } => {
            assert_eq!(*hypothesis, HypothesisId(4));
            assert_eq!(*vertex, VertexId(5));
            assert_eq!(*corresponds_to, VertexId(1));
            assert_eq!(*expected, CornerKind::Interior);
            assert_eq!(*found, CornerKind::Exterior);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(m.made()[0].fate, Fate::Rejected { at: VertexId(5) });
    assert!(m.hypotheses().is_empty());
    assert_eq!(m.global().frame_size(), 1);
    assert!(m.accepted().is_none());
    // No evidence was computed for the rejected hypothesis.
    assert!(!events
        .iter()
        .any(|e| matches!(e, MapperEvent::Evidence { .. })));
}

#[test]
fn noisy_rectangle_closes_at_v4() {
    // σ = 3 % of every length and turn, known to the mapper; 12 laps at most. Measured with these
    // seeds: every acceptance is H_4 and 16 of 20 runs accept. In the other 4, H_4 still holds the
    // largest belief, but an early outlier in one edge's measurements keeps lowering its Φ on
    // every lap (the rectangle is also self-similar with period 2, Sec. V-A).
    let room = rectangle();
    let mut accepted = 0;
    for seed in 0..20 {
        let mut m = Mapper::with_start_kind(params(3.0), room.start_kind()).unwrap();
        for e in noisy(&room, 12, 0.03, seed) {
            m.observe_quiet(&e).unwrap();
        }
        if let Some(a) = m.accepted() {
            assert_eq!(a.vertex, VertexId(4), "seed {seed}: {a:?}");
            accepted += 1;
        } else {
            let hs = m.hypotheses();
            let best = hs
                .iter()
                .max_by(|a, b| a.bel.total_cmp(&b.bel))
                .expect("some hypothesis is live");
            assert_eq!(best.hypothesis, HypothesisId(4), "seed {seed}: {hs:?}");
        }
    }
    eprintln!("noisy rectangle: {accepted} of 20 closed");
    assert!(accepted >= 16, "{accepted} of 20 closed");
}

#[test]
fn noisy_l_room_closes_at_v6() {
    // σ = 5 %, 10 laps at most; measured: 18 of 20 accept, all H_6.
    let room = l_room();
    let mut accepted = 0;
    for seed in 100..120 {
        let mut m = Mapper::with_start_kind(params(5.0), room.start_kind()).unwrap();
        for e in noisy(&room, 10, 0.05, seed) {
            m.observe_quiet(&e).unwrap();
        }
        if let Some(a) = m.accepted() {
            assert_eq!(a.vertex, VertexId(6), "seed {seed}: {a:?}");
            accepted += 1;
        }
    }
    eprintln!("noisy L-room: {accepted} of 20 closed");
    assert!(accepted >= 18, "{accepted} of 20 closed");
}

#[test]
fn nth_lap_hypothesis_is_merged_into_the_first_lap() {
    // A β so high that H_4 cannot be accepted within a lap: H_8 is made on the second lap and the
    // evidence supports both alike (Sec. V-B). It must be merged into H_4, taking its belief along.
    let room = rectangle();
    let mut p = params(4.0);
    p.beta = 0.999_999;
    let mut m = Mapper::with_start_kind(p, room.start_kind()).unwrap();
    let mut merged = None;
    let mut before: Option<(f64, f64)> = None;
    for e in noisy(&room, 3, 0.04, 7) {
        let mut ev = Vec::new();
        m.observe(&e, &mut ev);
        for x in &ev {
            match x {
                MapperEvent::Belief {
                    hypotheses, cause, ..
                } if *cause == mapper::BeliefCause::Evidence => {
                    let bel = |id: u32| {
                        hypotheses
                            .iter()
                            .find(|h| h.hypothesis == HypothesisId(id))
                            .map(|h| h.bel)
                    };
                    if let (Some(b4), Some(b8)) = (bel(4), bel(8)) {
                        before = Some((b4, b8));
                    }
                }
                MapperEvent::Merged { from, into, vertex } => {
                    merged = Some((*from, *into, *vertex));
                }
                _ => {}
            }
        }
        if merged.is_some() {
            break;
        }
    }
    let (from, into, at) = merged.expect("nth-lap merge");
    assert_eq!((from, into), (HypothesisId(8), HypothesisId(4)));
    assert!(at.0 > 8 && at.0 <= 12, "merged at {at:?}");
    let rec = m.made().iter().find(|r| r.hypothesis == from).unwrap();
    assert_eq!(rec.fate, Fate::Merged { into, at });
    assert_eq!(m.frame(), vec![HypothesisId(4)]);
    // m({H_8}) went to {H_4}: Bel(H_4) grew by at least Bel(H_8).
    let (b4, b8) = before.unwrap();
    let now = m.hypotheses()[0].bel;
    assert!(now >= b4 + b8 - 1e-12, "{now} < {b4} + {b8}");
}

#[test]
fn nth_lap_merging_can_be_disabled() {
    let room = rectangle();
    let mut p = params(4.0);
    p.beta = 0.999_999;
    p.nth_lap.enabled = false;
    let mut m = Mapper::with_start_kind(p, room.start_kind()).unwrap();
    let events = run(&mut m, &noisy(&room, 3, 0.04, 7));
    assert!(!events
        .iter()
        .any(|e| matches!(e, MapperEvent::Merged { .. })));
    assert!(m.frame().contains(&HypothesisId(8)));
}

#[test]
fn frame_limit_drops_the_least_plausible() {
    // Large noise in a room of identical corners: a hypothesis at almost every vertex.
    let room = rectangle();
    let mut p = params(30.0);
    p.max_frame = 3;
    p.beta = 0.999_999_999;
    let mut m = Mapper::with_start_kind(p, room.start_kind()).unwrap();
    let mut dropped = 0;
    for e in noisy(&room, 8, 0.3, 3) {
        let mut ev = Vec::new();
        m.observe(&e, &mut ev);
        assert!(m.global().frame_size() <= 3);
        for x in &ev {
            if let MapperEvent::Dropped { hypothesis, pl, .. } = x {
                dropped += 1;
                assert!((0.0..=1.0).contains(pl));
                let rec = m
                    .made()
                    .iter()
                    .find(|r| r.hypothesis == *hypothesis)
                    .unwrap();
                assert!(matches!(rec.fate, Fate::Dropped { .. }));
            }
        }
    }
    assert!(dropped > 0, "the limit was never reached");
}

#[test]
fn quiet_path_makes_the_same_decisions() {
    for (room, sigma) in [(rectangle(), 0.08), (l_room(), 0.1)] {
        for seed in 0..6 {
            let stream = noisy(&room, 6, sigma, seed);
            let p = params(sigma * 100.0);
            let mut loud = Mapper::with_start_kind(p.clone(), room.start_kind()).unwrap();
            let mut quiet = Mapper::with_start_kind(p, room.start_kind()).unwrap();
            let mut ev = Vec::new();
            for e in &stream {
                loud.observe(e, &mut ev);
                let q = quiet.observe_quiet(e).unwrap();
                if let Some(a) = q {
                    assert_eq!(Some(&a), loud.accepted());
                }
                assert_eq!(loud.hypotheses(), quiet.hypotheses());
            }
            assert_eq!(loud.accepted(), quiet.accepted());
            assert_eq!(loud.made(), quiet.made());
        }
    }
}

#[test]
fn invalid_events_are_reported_and_ignored() {
    let mut m = Mapper::with_start_kind(params(10.0), CornerKind::Interior).unwrap();
    let mut ev = Vec::new();
    let bad = CornerEvent {
        kind: CornerKind::Interior,
        path_length: f64::NAN,
        heading_change: 0.0,
        time: 0.0,
    };
    m.observe(&bad, &mut ev);
    assert_eq!(m.map().vertices().len(), 1);
    match &ev[..] {
        [MapperEvent::InputRejected { index, reason }] => {
            assert_eq!(*index, 1);
            assert!(reason.contains("path_length"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    let neg = CornerEvent {
        path_length: -1.0,
        ..bad
    };
    assert!(matches!(
        m.try_observe(&neg, &mut ev),
        Err(mapper::ObserveError::PathLength { index: 2, .. })
    ));
    let inf_turn = CornerEvent {
        path_length: 1.0,
        heading_change: f64::INFINITY,
        ..bad
    };
    assert!(m.observe_quiet(&inf_turn).is_err());
    assert_eq!(m.map().vertices().len(), 1);
    assert_eq!(m.events_seen(), 3);
}

#[test]
fn params_serde_defaults_and_unknown_fields() {
    let p: MapperParams =
        serde_json::from_str(r#"{"alpha": 0.95, "eta": "renormalised"}"#).unwrap();
    assert_eq!(p.alpha, 0.95);
    assert_eq!(p.beta, 0.99);
    assert_eq!(p.eta, mapper::EtaWeighting::Renormalised);
    let p2: MapperParams = serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
    assert_eq!(p, p2);
    let p3: MapperParams =
        serde_json::from_str(r#"{"dof": "n-minus-one", "odometry": {"sigma_length": 0.05}}"#)
            .unwrap();
    assert_eq!(p3.dof, mapper::ChiSquareDof::NMinusOne);
    assert_eq!(p3.odometry.sigma_length, 0.05);
    assert_eq!(p3.odometry.sigma_turn, 0.10);
    assert!(serde_json::from_str::<MapperParams>(r#"{"alpah": 0.9}"#).is_err());
    let bad = MapperParams {
        alpha: 1.5,
        ..MapperParams::default()
    };
    assert!(Mapper::new(bad).is_err());
}

#[test]
fn event_stream_serialises_to_tagged_json() {
    let room = rectangle();
    let mut m = Mapper::with_start_kind(params(10.0), room.start_kind()).unwrap();
    let events = run(&mut m, &exact(&room, 2));
    let json = serde_json::to_string(&events).unwrap();
    let back: Vec<MapperEvent> = serde_json::from_str(&json).unwrap();
    // serde_json's default float parser may differ from the printed value in the last ulp, so
    // compare through the same parser rather than against the originals.
    let parsed: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(serde_json::to_value(&back).unwrap(), parsed);
    assert_eq!(back.len(), events.len());
    for (a, b) in back.iter().zip(&events) {
        assert_eq!(std::mem::discriminant(a), std::mem::discriminant(b));
    }
    assert!(json.contains(r#""event":"hypothesis_made""#));
    assert!(json.contains(r#""event":"accepted""#));
    assert!(json.contains(r#""set":["N","H4"]"#) || json.contains(r#""set":["H4"]"#));
}

#[test]
fn self_similarity_of_what_was_seen() {
    let mut m = Mapper::with_start_kind(params(10.0), CornerKind::Interior).unwrap();
    run(&mut m, &exact(&rectangle(), 1));
    let s = m.self_similarity();
    assert_eq!(s.vertices, 4);
    assert_eq!(s.structure_bits, 0.0);
    assert!((s.length_bits - 1.0).abs() < 1e-12);
    let mut m = Mapper::with_start_kind(params(10.0), CornerKind::Interior).unwrap();
    run(&mut m, &exact(&l_room(), 1));
    let s2 = m.self_similarity();
    assert!(s2.structure_bits > 0.0);
    assert!(s2.total_bits > s.total_bits);
}
