//! Property tests of the ground truth and of the loader.
//!
//! Invariants: for any valid world and circumnavigation,
//! - the turns sum to `+2π` (boundary with the wall right, island with the wall left) or `−2π`;
//! - interior corners turn away from the wall, exterior towards it;
//! - the odometry chain of `hal::CornerEvent` (`p_i = p_{i-1} + ℓ_i (cos θ, sin θ)`,
//!   `θ += turn_i`) rebuilt from `edge_in` and `turn` visits every corner's position and closes;
//! - the ground truth does not depend on the orientation the file lists the vertices in, nor on
//!   a rigid motion of the world;
//! - and loading arbitrary (corrupted) text never panics.

use cornerbot_world as world;
use std::f64::consts::{PI, TAU};

use hal::CornerKind;
use proptest::prelude::*;
use world::{Circuit, Polygon, Side, StartSpec, WallLoop, World};

fn make_world(boundary: Vec<[f64; 2]>, islands: Vec<Vec<[f64; 2]>>) -> World {
    World {
        name: "p".into(),
        description: String::new(),
        boundary: Polygon { vertices: boundary },
        islands: islands
            .into_iter()
            .map(|v| Polygon { vertices: v })
            .collect(),
        start: StartSpec::default(),
    }
}

/// An orthogonal comb: a `w` x `h` room with wells `(x, width, depth)` in its bottom wall,
/// listed counter-clockwise.
fn comb(w: f64, h: f64, wells: &[(f64, f64, f64)]) -> Vec<[f64; 2]> {
    let mut v = vec![[0.0, 0.0]];
    for &(x, width, depth) in wells {
        v.extend([[x, 0.0], [x, -depth], [x + width, -depth], [x + width, 0.0]]);
    }
    v.extend([[w, 0.0], [w, h], [0.0, h]]);
    v
}

/// Wells that fit in a room of width `w`: start positions sorted and at least 0.5 m apart.
fn wells() -> impl Strategy<Value = (f64, Vec<(f64, f64, f64)>)> {
    prop::collection::vec((0.5..3.0f64, 0.5..3.0f64, 0.5..3.0f64), 0..6).prop_map(|raw| {
        let mut x = 0.0;
        let mut out = Vec::new();
        for (gap, width, depth) in raw {
            x += gap;
            out.push((x, width, depth));
            x += width;
        }
        (x + 1.0, out)
    })
}

fn transform(v: &[[f64; 2]], angle: f64, shift: [f64; 2], reverse: bool) -> Vec<[f64; 2]> {
    let (s, c) = angle.sin_cos();
    let mut out: Vec<[f64; 2]> = v
        .iter()
        .map(|p| {
            [
                c * p[0] - s * p[1] + shift[0],
                s * p[0] + c * p[1] + shift[1],
            ]
        })
        .collect();
    if reverse {
        out.reverse();
    }
    out
}

fn wrap(a: f64) -> f64 {
    let r = a.rem_euclid(TAU);
    if r > PI {
        r - TAU
    } else {
        r
    }
}

/// Check the invariants of one circuit.
fn check_circuit(c: &Circuit, wall: WallLoop, side: Side) -> Result<(), TestCaseError> {
    let n = c.len();
    let sign = match (wall, side) {
        (WallLoop::Boundary, Side::Right) | (WallLoop::Island(_), Side::Left) => 1.0,
        _ => -1.0,
    };
    prop_assert!(
        (c.total_turn() - sign * TAU).abs() < 1e-9,
        "total turn {}",
        c.total_turn()
    );
    let away = if side == Side::Right { 1.0 } else { -1.0 };
    for k in &c.corners {
        prop_assert!(k.turn.abs() > 0.0 && k.turn.abs() < PI);
        prop_assert!(k.edge_in > 0.0);
        let expect = if k.turn * away > 0.0 {
            CornerKind::Interior
        } else {
            CornerKind::Exterior
        };
        prop_assert_eq!(k.kind, expect);
    }
    // Odometry chain from v_0 with the heading of the first edge.
    let mut p = c.corners[0].position;
    let mut heading = c.heading_out(0).unwrap();
    let start_heading = heading;
    for i in 1..=n {
        let k = &c.corners[i % n];
        p = [
            p[0] + k.edge_in * heading.cos(),
            p[1] + k.edge_in * heading.sin(),
        ];
        prop_assert!((p[0] - k.position[0]).abs() < 1e-6 && (p[1] - k.position[1]).abs() < 1e-6);
        heading += k.turn;
        if i < n {
            prop_assert!(wrap(heading - c.heading_out(i).unwrap()).abs() < 1e-9);
        }
    }
    prop_assert!((heading - start_heading - sign * TAU).abs() < 1e-9);
    Ok(())
}

/// Fixed seed (the project's determinism rule) and no regression files written into the tree.
fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 300,
        rng_seed: proptest::test_runner::RngSeed::Fixed(2005),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn rectangles_have_four_interior_corners(
        w in 0.6..50.0f64, h in 0.6..50.0f64,
        angle in -PI..PI, dx in -100.0..100.0f64, dy in -100.0..100.0f64,
        reverse: bool, corner in 0usize..4, right: bool,
    ) {
        let v = transform(&[[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]], angle, [dx, dy], reverse);
        let world = make_world(v, vec![]);
        prop_assert!(world.validate().is_ok());
        let side = if right { Side::Right } else { Side::Left };
        let c = world.circuit(&StartSpec { wall: WallLoop::Boundary, corner, side }).unwrap();
        prop_assert_eq!(c.interior_count(), 4);
        prop_assert!((c.perimeter() - 2.0 * (w + h)).abs() < 1e-9);
        prop_assert_eq!(c.corners[0].vertex, corner);
        check_circuit(&c, WallLoop::Boundary, side)?;
    }

    #[test]
    fn combs_as_boundary_and_as_island(
        (w, wells) in wells(), h in 1.0..10.0f64,
        angle in -PI..PI, reverse: bool, corner_seed in 0usize..1000, right: bool,
    ) {
        let shape = comb(w, h, &wells);
        let n = shape.len();
        let k = wells.len();
        let corner = corner_seed % n;
        let side = if right { Side::Right } else { Side::Left };
        // As the room itself.
        let room = make_world(transform(&shape, angle, [0.0, 0.0], reverse), vec![]);
        prop_assert!(room.validate().is_ok(), "{:?}", room.validate());
        let c = room.circuit(&StartSpec { wall: WallLoop::Boundary, corner, side }).unwrap();
        prop_assert_eq!((c.interior_count(), c.exterior_count()), (4 + 2 * k, 2 * k));
        check_circuit(&c, WallLoop::Boundary, side)?;
        // The same shape as an island in a large room: kinds swap.
        let big = 1000.0;
        let outer = vec![[-big, -big], [big, -big], [big, big], [-big, big]];
        let world = make_world(outer, vec![transform(&shape, angle, [0.0, 0.0], reverse)]);
        prop_assert!(world.validate().is_ok(), "{:?}", world.validate());
        let wall = WallLoop::Island(0);
        let c = world.circuit(&StartSpec { wall, corner, side }).unwrap();
        prop_assert_eq!((c.exterior_count(), c.interior_count()), (4 + 2 * k, 2 * k));
        check_circuit(&c, wall, side)?;
    }

    #[test]
    fn convex_polygons(
        mut angles in prop::collection::vec(0.0..TAU, 3..12),
        rx in 1.0..20.0f64, ry in 1.0..20.0f64, right: bool,
    ) {
        angles.sort_by(f64::total_cmp);
        angles.dedup_by(|a, b| (*a - *b).abs() < 0.05);
        prop_assume!(angles.len() >= 3 && angles[0] + TAU - angles[angles.len() - 1] > 0.05);
        let v: Vec<[f64; 2]> = angles.iter().map(|a| [rx * a.cos(), ry * a.sin()]).collect();
        let side = if right { Side::Right } else { Side::Left };
        let room = make_world(v.clone(), vec![]);
        prop_assert!(room.validate().is_ok(), "{:?}", room.validate());
        let c = room.circuit(&StartSpec { wall: WallLoop::Boundary, corner: 0, side }).unwrap();
        prop_assert_eq!(c.interior_count(), v.len());
        check_circuit(&c, WallLoop::Boundary, side)?;
        let outer = vec![[-50.0, -50.0], [50.0, -50.0], [50.0, 50.0], [-50.0, 50.0]];
        let world = make_world(outer, vec![v.clone()]);
        let c = world.circuit(&StartSpec { wall: WallLoop::Island(0), corner: 0, side }).unwrap();
        prop_assert_eq!(c.exterior_count(), v.len());
        check_circuit(&c, WallLoop::Island(0), side)?;
    }

    #[test]
    fn orientation_of_the_listing_does_not_matter(
        (w, wells) in wells(), h in 1.0..10.0f64, right: bool,
    ) {
        let shape = comb(w, h, &wells);
        let n = shape.len();
        let side = if right { Side::Right } else { Side::Left };
        let a = make_world(shape.clone(), vec![]);
        let mut reversed = shape.clone();
        reversed.reverse();
        let b = make_world(reversed, vec![]);
        // Vertex i of `a` is vertex n-1-i of `b`.
        let ca = a.circuit(&StartSpec { wall: WallLoop::Boundary, corner: 0, side }).unwrap();
        let cb = b.circuit(&StartSpec { wall: WallLoop::Boundary, corner: n - 1, side }).unwrap();
        for (x, y) in ca.corners.iter().zip(&cb.corners) {
            prop_assert_eq!(x.vertex, n - 1 - y.vertex);
            prop_assert_eq!(x.position, y.position);
            prop_assert_eq!(x.kind, y.kind);
            prop_assert!((x.edge_in - y.edge_in).abs() < 1e-12 && (x.turn - y.turn).abs() < 1e-12);
        }
    }

    #[test]
    fn loading_corrupted_text_never_panics(
        cut in 0usize..400, len in 0usize..40, insert in "[\\[\\](),:/*\"a-z0-9. \n-]{0,8}",
    ) {
        let text = std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper/w5-corridor-loop.ron"),
        ).unwrap();
        let chars: Vec<char> = text.chars().collect();
        let cut = cut.min(chars.len());
        let end = (cut + len).min(chars.len());
        let corrupted: String = chars[..cut].iter().chain(insert.chars().collect::<Vec<_>>().iter()).chain(chars[end..].iter()).collect();
        if let Err(e) = World::from_ron_str(&corrupted, "c.ron") {
            let s = e.to_string();
            prop_assert!(s.starts_with("c.ron"), "{}", s);
            if let Some(pos) = e.pos() {
                prop_assert!(pos.line >= 1 && pos.line <= corrupted.lines().count() + 1);
            }
        }
    }
}
