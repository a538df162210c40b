//! Wall following, corner detection and corner events on synthetic frame sequences: frames are
//! made from true distances with hal's GP2D12 model and ADC (see `support`), so the follower
//! sees exactly what it would read from the board.

mod support;

use std::f64::consts::FRAC_PI_2;

use behaviors::{BehaviorParams, Phase, Side, Step, WallFollower};
use cornerbot_behaviors as behaviors;
use hal::{CornerKind, Pose2, SensorFrame};
use support::{polygon, Bench};

struct Record {
    steps: Vec<Step>,
    poses: Vec<Pose2>,
    /// True path length at each step.
    paths: Vec<f64>,
    min_clearance: f64,
}

fn run(
    bench: &mut Bench,
    params: BehaviorParams,
    frames: u32,
    mut tamper: impl FnMut(u32, &mut SensorFrame),
) -> Record {
    let mut f = WallFollower::new(&bench.spec, params).unwrap();
    let mut rec = Record {
        steps: Vec::new(),
        poses: Vec::new(),
        paths: Vec::new(),
        min_clearance: f64::INFINITY,
    };
    for i in 0..frames {
        let mut frame = bench.frame();
        tamper(i, &mut frame);
        let step = f.step(&frame);
        bench.apply(&step.command);
        rec.steps.push(step);
        rec.poses.push(bench.pose);
        rec.paths.push(bench.path);
        rec.min_clearance = rec.min_clearance.min(bench.clearance());
        bench.advance();
    }
    rec
}

fn corners(rec: &Record) -> Vec<(usize, hal::CornerEvent)> {
    rec.steps
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.corner.map(|c| (i, c)))
        .collect()
}

fn detections(rec: &Record) -> usize {
    rec.steps.iter().filter(|s| s.detected.is_some()).count()
}

/// A wall along y = 0 from x = −1 to x = 30, robot 0.25 m above it heading east (wall right).
fn long_wall() -> Bench {
    Bench::new(vec![([30.0, 0.0], [-1.0, 0.0])], Pose2::new(0.0, 0.25, 0.0))
}

#[test]
fn straight_wall_steady_command_no_corner() {
    let mut bench = long_wall();
    let rec = run(&mut bench, BehaviorParams::default(), 1000, |_, _| {}); // 20 s
    assert_eq!(detections(&rec), 0);
    assert!(corners(&rec).is_empty());
    // Converged to the target distance and a steady, straight command.
    let tail = &rec.steps[500..];
    for (s, p) in tail.iter().zip(&rec.poses[500..]) {
        assert_eq!(s.phase, Phase::Follow);
        assert!((p.y - 0.20).abs() < 0.01, "distance {}", p.y);
        let [l, r] = s.command.wheels;
        assert!((l - r).abs() < 0.05, "{l} {r}");
        assert!((0.5 * (l + r) - 0.6f32).abs() < 0.01, "{l} {r}");
    }
    assert!(bench.pose.theta.abs() < 0.03);
}

#[test]
fn interior_corner_turns_left_and_reports_it() {
    // Wall y = 0 eastwards to x = 3, then x = 3 northwards: an interior corner at (3, 0).
    let walls = vec![([-1.0, 0.0], [3.0, 0.0]), ([3.0, 0.0], [3.0, 6.0])];
    let mut bench = Bench::new(walls, Pose2::new(0.0, 0.20, 0.0));
    let rec = run(&mut bench, BehaviorParams::default(), 1500, |_, _| {});
    let c = corners(&rec);
    assert_eq!(c.len(), 1, "{c:?}");
    let (at, e) = c[0];
    assert_eq!(e.kind, CornerKind::Interior);
    assert!(
        (e.heading_change - FRAC_PI_2).abs() < 3f64.to_radians(),
        "{e:?}"
    );
    // path_length is the encoder travel since the first frame: no slip here, so it is the true
    // travel up to quantisation.
    assert!(
        (e.path_length - rec.paths[at]).abs() < 0.01,
        "{e:?} vs {}",
        rec.paths[at]
    );
    // Now following the x = 3 wall northwards at the target distance.
    let end = *rec.poses.last().unwrap();
    assert!((end.x - 2.80).abs() < 0.02 && end.y > 2.0, "{end:?}");
    assert!(rec.min_clearance > 0.14, "{}", rec.min_clearance);
}

#[test]
fn heading_drift_along_the_wall_is_taken_out_of_the_turn() {
    // A 1 % right-wheel encoder scale error turns the odometry heading by about 3.8° per metre;
    // the corner at the end of a 6 m wall is then off by over 20° unless the drift measured
    // along the (straight) wall is subtracted.
    let walls = vec![([-1.0, 0.0], [6.0, 0.0]), ([6.0, 0.0], [6.0, 6.0])];
    let error = |drift_correction: bool, drift_extrapolation: bool| {
        let mut bench = Bench::new(walls.clone(), Pose2::new(0.0, 0.20, 0.0));
        let params = BehaviorParams {
            drift_correction,
            drift_extrapolation,
            ..BehaviorParams::default()
        };
        let rec = run(&mut bench, params, 2500, |_, f| {
            f.encoders[1] = (f64::from(f.encoders[1]) * 1.01).floor() as i32;
        });
        let c = corners(&rec);
        assert_eq!(c.len(), 1, "{c:?}");
        assert_eq!(c[0].1.kind, CornerKind::Interior);
        (c[0].1.heading_change - FRAC_PI_2).to_degrees()
    };
    let (extrapolated, corrected, plain) =
        (error(true, true), error(true, false), error(false, false));
    eprintln!("turn error: {extrapolated}° extrapolated, {corrected}° corrected, {plain}° plain");
    assert!(plain.abs() > 15.0, "uncorrected {plain}°");
    assert!(corrected.abs() < 3.0, "corrected {corrected}°");
    // The drift over the travel the wall measurement misses goes too, at the measured rate.
    assert!(
        extrapolated.abs() < 0.5 * corrected.abs(),
        "extrapolated {extrapolated}° vs corrected {corrected}°"
    );
}

#[test]
fn exterior_corner_arcs_round_and_reports_it() {
    // Wall y = 0 eastwards to x = 2, then down x = 2 (solid to the south-west): exterior corner.
    let walls = vec![([-1.0, 0.0], [2.0, 0.0]), ([2.0, 0.0], [2.0, -6.0])];
    let mut bench = Bench::new(walls, Pose2::new(0.0, 0.20, 0.0));
    let rec = run(&mut bench, BehaviorParams::default(), 1500, |_, _| {});
    let c = corners(&rec);
    assert_eq!(c.len(), 1, "{c:?}");
    let e = c[0].1;
    assert_eq!(e.kind, CornerKind::Exterior);
    assert!(
        (e.heading_change + FRAC_PI_2).abs() < 3f64.to_radians(),
        "{e:?}"
    );
    let end = *rec.poses.last().unwrap();
    assert!((end.x - 2.20).abs() < 0.02 && end.y < -2.0, "{end:?}");
    assert!(rec.min_clearance > 0.14);
}

#[test]
fn left_side_mirrors_right() {
    // The interior corner of the test above, mirrored: wall y = 0 on the robot's left.
    let walls = vec![([-1.0, 0.0], [3.0, 0.0]), ([3.0, 0.0], [3.0, -6.0])];
    let mut bench = Bench::new(walls, Pose2::new(0.0, -0.20, 0.0));
    let params = BehaviorParams {
        side: Side::Left,
        ..BehaviorParams::default()
    };
    let rec = run(&mut bench, params, 1500, |_, _| {});
    let c = corners(&rec);
    assert_eq!(c.len(), 1, "{c:?}");
    assert_eq!(c[0].1.kind, CornerKind::Interior);
    assert!((c[0].1.heading_change + FRAC_PI_2).abs() < 3f64.to_radians());
    let end = *rec.poses.last().unwrap();
    assert!((end.x - 2.80).abs() < 0.02 && end.y < -2.0, "{end:?}");
}

#[test]
fn noise_bursts_make_no_spurious_corner() {
    let mut bench = long_wall();
    let params = BehaviorParams::default();
    // Every second: a burst shorter than the hysteresis — side and diagonal read nothing
    // (count 0 = out of range) for exterior_frames − 1 frames, then the front reads fold-back
    // (count 1023) for interior_frames − 1 frames; plus ±3 counts of jitter on every frame.
    let ext = params.exterior_frames - 1;
    let int = params.interior_frames - 1;
    let mut lcg = 12345u32;
    let rec = run(&mut bench, params, 1500, |i, f| {
        let k = i % 50;
        if (10..10 + ext).contains(&k) {
            f.ranges[3] = 0;
            f.ranges[4] = 0;
        }
        if (30..30 + int).contains(&k) {
            f.ranges[2] = 1023;
        }
        for r in &mut f.ranges {
            lcg = lcg.wrapping_mul(1_103_515_245).wrapping_add(12345);
            let jitter = (lcg >> 16) % 7;
            *r = (*r + jitter as u16).saturating_sub(3);
        }
    });
    assert_eq!(detections(&rec), 0);
    assert!(corners(&rec).is_empty());
    let end = *rec.poses.last().unwrap();
    assert!((end.y - 0.20).abs() < 0.03, "{end:?}");
    // The same burst held for the full hysteresis does make a corner: the test is not vacuous.
    let mut bench = long_wall();
    let rec = run(&mut bench, params, 200, |i, f| {
        if (150..150 + params.exterior_frames).contains(&i) {
            f.ranges[3] = 0;
            f.ranges[4] = 0;
        }
    });
    assert_eq!(
        rec.steps
            .iter()
            .filter_map(|s| s.detected)
            .collect::<Vec<_>>(),
        [CornerKind::Exterior]
    );
}

#[test]
fn a_room_lap_after_lap_gives_consistent_edges() {
    // 4 m × 3 m room, counter-clockwise with the wall on the right: four interior corners a lap.
    let room = polygon(&[[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]]);
    let mut bench = Bench::new(room, Pose2::new(0.5, 0.20, 0.0));
    let rec = run(&mut bench, BehaviorParams::default(), 15_000, |_, _| {}); // 300 s
    let c = corners(&rec);
    assert!(c.len() >= 12, "{} corners", c.len());
    assert!(c.iter().all(|(_, e)| e.kind == CornerKind::Interior));
    assert_eq!(
        detections(&rec),
        c.len() + usize::from(rec.steps.last().unwrap().phase != Phase::Follow)
    );
    // Each turn is +90° and the same edge measures the same on every lap (the first edge starts
    // at the start pose, so compare from the second corner on).
    for (_, e) in &c {
        assert!(
            (e.heading_change - FRAC_PI_2).abs() < 2f64.to_radians(),
            "{e:?}"
        );
    }
    for i in 1..c.len() - 4 {
        let (a, b) = (c[i].1.path_length, c[i + 4].1.path_length);
        assert!((a - b).abs() < 0.02, "edge {i}: {a} vs {b}");
    }
    // The inset path: walls minus about two follow distances.
    let lengths: Vec<f64> = c[1..5].iter().map(|(_, e)| e.path_length).collect();
    for (got, wall) in lengths.iter().zip([3.0, 4.0, 3.0, 4.0]) {
        assert!((got - (wall - 0.42)).abs() < 0.06, "{lengths:?}");
    }
    assert!(rec.min_clearance > 0.13, "{}", rec.min_clearance);
}

/// The mapper's dead-reckoned chain over corner events `from..to`: each edge laid straight along
/// the heading, then the turn (the mapper's propagation, `mapper::odometry`).
fn chain_gap(events: &[(usize, hal::CornerEvent)]) -> f64 {
    let (mut x, mut y, mut th) = (0.0f64, 0.0f64, 0.0f64);
    for (_, e) in events {
        x += e.path_length * th.cos();
        y += e.path_length * th.sin();
        th += e.heading_change;
    }
    x.hypot(y)
}

#[test]
fn an_exterior_arc_is_split_at_the_corner_so_the_lap_closes() {
    // An L-shaped room, counter-clockwise with the wall on the right: five interior corners and
    // one exterior one a lap.
    let room = polygon(&[
        [0.0, 0.0],
        [4.0, 0.0],
        [4.0, 2.0],
        [2.0, 2.0],
        [2.0, 4.0],
        [0.0, 4.0],
    ]);
    let lap = |params: BehaviorParams| {
        let mut bench = Bench::new(room.clone(), Pose2::new(0.5, 0.20, 0.0));
        let mut f = WallFollower::new(&bench.spec, params).unwrap();
        let (mut events, mut travels) = (Vec::new(), Vec::new());
        for _ in 0..12_000 {
            let step = f.step(&bench.frame());
            bench.apply(&step.command);
            bench.advance();
            if let Some(e) = step.corner {
                events.push((0, e));
                travels.push(f.last_edge_travel());
            }
        }
        (events, travels)
    };
    let (split, travels) = lap(BehaviorParams {
        arc_split: true,
        ..BehaviorParams::default()
    });
    let (plain, _) = lap(BehaviorParams::default());
    assert!(split.len() >= 13 && plain.len() >= 13);
    let exterior = |c: &[(usize, hal::CornerEvent)]| {
        c.iter()
            .filter(|(_, e)| e.kind == CornerKind::Exterior)
            .count()
    };
    assert_eq!(exterior(&split[1..7]), 1);
    // One lap, corner 1 to corner 7: the split chain meets its start; the arc's length laid
    // along the old wall leaves it ~0.2 m off.
    let (g_split, g_plain) = (chain_gap(&split[1..7]), chain_gap(&plain[1..7]));
    assert!(g_split < 0.05, "split {g_split} m");
    assert!(g_plain > 0.15, "plain {g_plain} m");
    // The split moves follow_distance − the arc's length into the arc's edge and
    // follow_distance into the next; the plain travel is still there for scoring.
    for (i, (_, e)) in split.iter().enumerate().skip(1) {
        let moved = e.path_length - travels[i];
        let r = BehaviorParams::default().follow_distance;
        match (split[i - 1].1.kind, e.kind) {
            (_, CornerKind::Exterior) => assert!(moved < r - 0.2, "{i}: {moved}"),
            (CornerKind::Exterior, _) => assert!((moved - r).abs() < 1e-9, "{i}: {moved}"),
            _ => assert_eq!(moved, 0.0, "{i}"),
        }
    }
}

#[test]
fn same_frames_same_commands() {
    let room = polygon(&[
        [0.0, 0.0],
        [4.0, 0.0],
        [4.0, 2.5],
        [2.5, 2.5],
        [2.5, 5.0],
        [0.0, 5.0],
    ]);
    let mut bench = Bench::new(room, Pose2::new(0.5, 0.20, 0.0));
    let rec = run(&mut bench, BehaviorParams::default(), 3000, |_, _| {});
    // Replay the recorded frames into a fresh follower.
    let mut bench = Bench::new(
        polygon(&[
            [0.0, 0.0],
            [4.0, 0.0],
            [4.0, 2.5],
            [2.5, 2.5],
            [2.5, 5.0],
            [0.0, 5.0],
        ]),
        Pose2::new(0.5, 0.20, 0.0),
    );
    let mut frames = Vec::new();
    let mut f = WallFollower::new(&bench.spec, BehaviorParams::default()).unwrap();
    for _ in 0..3000 {
        let frame = bench.frame();
        frames.push(frame);
        let s = f.step(&frame);
        bench.apply(&s.command);
        bench.advance();
    }
    let mut replay = WallFollower::new(&bench.spec, BehaviorParams::default()).unwrap();
    let again: Vec<Step> = frames.iter().map(|fr| replay.step(fr)).collect();
    assert_eq!(again, rec.steps);
    assert!(corners(&rec)
        .iter()
        .any(|(_, e)| e.kind == CornerKind::Exterior));
}
