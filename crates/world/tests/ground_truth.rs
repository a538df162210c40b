//! Ground truth of simple rooms: corner kinds, turn signs and sums, edge lengths, perimeter, for
//! both sides, both file orientations, boundaries and islands.

use cornerbot_world as world;
use std::f64::consts::{FRAC_PI_2, PI};

use hal::CornerKind::{Exterior, Interior};
use world::{Circuit, Side, StartSpec, WallLoop, World};

fn room(boundary: &str, islands: &str) -> World {
    World::from_ron_str(
        &format!("(name: \"t\", boundary: {boundary}, islands: {islands})"),
        "t.ron",
    )
    .unwrap()
}

fn spec(wall: WallLoop, corner: usize, side: Side) -> StartSpec {
    StartSpec { wall, corner, side }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

const SQUARE_CCW: &str = "[(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)]";
const SQUARE_CW: &str = "[(0.0, 0.0), (0.0, 4.0), (4.0, 4.0), (4.0, 0.0)]";
/// 6 x 5 L room, CCW; vertex 3 (2.5, 2.5) is the reflex vertex.
const L_ROOM: &str = "[(0.0, 0.0), (6.0, 0.0), (6.0, 2.5), (2.5, 2.5), (2.5, 5.0), (0.0, 5.0)]";

#[test]
fn square_wall_right_goes_ccw_with_four_left_turns() {
    for boundary in [SQUARE_CCW, SQUARE_CW] {
        let w = room(boundary, "[]");
        let c = w
            .circuit(&spec(WallLoop::Boundary, 0, Side::Right))
            .unwrap();
        assert_eq!(c.len(), 4);
        assert_eq!(c.interior_count(), 4);
        assert_eq!(c.exterior_count(), 0);
        for corner in &c.corners {
            assert!(close(corner.turn, FRAC_PI_2), "{corner:?}");
            assert!(close(corner.edge_in, 4.0));
        }
        assert!(close(c.total_turn(), 2.0 * PI));
        assert!(close(c.perimeter(), 16.0));
        // Counter-clockwise from (0, 0): east first, to (4, 0).
        assert_eq!(c.corners[0].position, [0.0, 0.0]);
        assert_eq!(c.corners[1].position, [4.0, 0.0]);
        assert!(close(c.heading_out(0).unwrap(), 0.0));
    }
}

#[test]
fn square_wall_left_goes_cw_with_four_right_turns() {
    for boundary in [SQUARE_CCW, SQUARE_CW] {
        let w = room(boundary, "[]");
        let c = w.circuit(&spec(WallLoop::Boundary, 0, Side::Left)).unwrap();
        assert_eq!(c.interior_count(), 4);
        assert!(c.corners.iter().all(|k| close(k.turn, -FRAC_PI_2)));
        assert!(close(c.total_turn(), -2.0 * PI));
        // Clockwise from (0, 0): north first, to (0, 4).
        assert_eq!(c.corners[1].position, [0.0, 4.0]);
        assert!(close(c.heading_out(0).unwrap(), FRAC_PI_2));
    }
}

#[test]
fn rectangle_edge_lengths_follow_the_direction() {
    let w = room("[(0.0, 0.0), (4.0, 0.0), (4.0, 3.0), (0.0, 3.0)]", "[]");
    let right = w
        .circuit(&spec(WallLoop::Boundary, 0, Side::Right))
        .unwrap();
    let lens: Vec<f64> = right.corners.iter().map(|c| c.edge_in).collect();
    // corners[0].edge_in is the closing wall (0,3) -> (0,0); then 4, 3, 4.
    assert_eq!(lens, vec![3.0, 4.0, 3.0, 4.0]);
    let vertices: Vec<usize> = right.corners.iter().map(|c| c.vertex).collect();
    assert_eq!(vertices, vec![0, 1, 2, 3]);
    let left = w.circuit(&spec(WallLoop::Boundary, 0, Side::Left)).unwrap();
    let lens: Vec<f64> = left.corners.iter().map(|c| c.edge_in).collect();
    assert_eq!(lens, vec![4.0, 3.0, 4.0, 3.0]);
    let vertices: Vec<usize> = left.corners.iter().map(|c| c.vertex).collect();
    assert_eq!(vertices, vec![0, 3, 2, 1]);
    assert!(close(left.perimeter(), 14.0));
}

#[test]
fn l_room_has_five_interior_and_one_exterior() {
    for side in [Side::Right, Side::Left] {
        let w = room(L_ROOM, "[]");
        let c = w.circuit(&spec(WallLoop::Boundary, 0, side)).unwrap();
        assert_eq!(c.len(), 6);
        assert_eq!(c.interior_count(), 5);
        assert_eq!(c.exterior_count(), 1);
        let ext = c.corners.iter().find(|k| k.kind == Exterior).unwrap();
        assert_eq!(ext.vertex, 3);
        assert_eq!(ext.position, [2.5, 2.5]);
        // The exterior corner turns towards the wall, the others away from it.
        let away = if side == Side::Right { 1.0 } else { -1.0 };
        for k in &c.corners {
            let expect = if k.kind == Interior { away } else { -away };
            assert!(close(k.turn, expect * FRAC_PI_2), "{side:?} {k:?}");
        }
        assert!(close(c.total_turn(), away * 2.0 * PI));
        assert!(close(c.perimeter(), 22.0));
    }
}

#[test]
fn start_corner_rotates_the_sequence() {
    let w = room(L_ROOM, "[]");
    let c0 = w
        .circuit(&spec(WallLoop::Boundary, 0, Side::Right))
        .unwrap();
    for start in 0..6 {
        let c = w
            .circuit(&spec(WallLoop::Boundary, start, Side::Right))
            .unwrap();
        assert_eq!(c.corners[0].vertex, start);
        for i in 0..6 {
            assert_eq!(c.corners[i], c0.corners[(start + i) % 6]);
        }
    }
}

#[test]
fn island_followed_from_outside_flips_kinds_and_direction() {
    let w = room(
        "[(0.0, 0.0), (20.0, 0.0), (20.0, 20.0), (0.0, 20.0)]",
        "[[(5.0, 5.0), (11.0, 5.0), (11.0, 7.5), (7.5, 7.5), (7.5, 10.0), (5.0, 10.0)]]",
    );
    // Wall on the right around an island: clockwise, convex island corners are exterior.
    let c = w
        .circuit(&spec(WallLoop::Island(0), 0, Side::Right))
        .unwrap();
    assert_eq!(c.len(), 6);
    assert_eq!(c.exterior_count(), 5);
    assert_eq!(c.interior_count(), 1);
    let int = c.corners.iter().find(|k| k.kind == Interior).unwrap();
    assert_eq!(int.vertex, 3);
    assert!(close(int.turn, FRAC_PI_2)); // turns away from the wall on its right
    assert!(close(c.total_turn(), -2.0 * PI));
    assert_eq!(c.corners[1].vertex, 5); // clockwise from vertex 0: up the left side
                                        // Wall on the left: counter-clockwise.
    let c = w
        .circuit(&spec(WallLoop::Island(0), 0, Side::Left))
        .unwrap();
    assert_eq!(c.exterior_count(), 5);
    assert!(close(c.total_turn(), 2.0 * PI));
    assert_eq!(c.corners[1].vertex, 1);
    assert!(close(c.perimeter(), 22.0));
}

#[test]
fn non_rectangular_turns() {
    // A right triangle 3-4-5, followed with the wall on the right (CCW).
    let w = room("[(0.0, 0.0), (4.0, 0.0), (0.0, 3.0)]", "[]");
    let c: Circuit = w.default_circuit().unwrap();
    assert!(close(c.perimeter(), 12.0));
    assert!(close(c.corners[0].turn, FRAC_PI_2)); // from going south to going east
    assert!(close(c.corners[1].turn, PI - (3.0f64).atan2(4.0)));
    assert!(close(c.corners[2].turn, PI - (4.0f64).atan2(3.0)));
    assert!(close(c.total_turn(), 2.0 * PI));
    assert_eq!(c.interior_count(), 3);
}

#[test]
fn cyclic_access() {
    let w = room(SQUARE_CCW, "[]");
    let c = w.default_circuit().unwrap();
    assert_eq!(c.cyclic(5), Some(&c.corners[1]));
    assert_eq!(Circuit { corners: vec![] }.cyclic(0), None);
    assert_eq!(Circuit { corners: vec![] }.heading_out(0), None);
}

#[test]
fn world_round_trips_through_ron() {
    let w = room(L_ROOM, "[[(1.0, 1.0), (2.0, 1.0), (2.0, 2.0)]]");
    for text in [
        ron::to_string(&w).unwrap(),
        ron::ser::to_string_pretty(&w, ron::ser::PrettyConfig::default().struct_names(true))
            .unwrap(),
    ] {
        assert_eq!(
            World::from_ron_str(&text, "round-trip").unwrap(),
            w,
            "{text}"
        );
    }
}

#[test]
fn walls_and_separation() {
    let w = room(
        SQUARE_CCW,
        "[[(1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0)]]",
    );
    assert_eq!(w.walls().count(), 8);
    assert!(close(w.min_separation().unwrap(), 1.0));
    assert_eq!(room(SQUARE_CCW, "[]").min_separation(), Some(4.0));
    assert_eq!(
        room("[(0.0, 0.0), (4.0, 0.0), (0.0, 3.0)]", "[]").min_separation(),
        None
    );
}
