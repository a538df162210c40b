//! Checks of a scenario's world against what the physics robot can do, made before its runs,
//! so that a world of one's own is told at once what a run would otherwise show only at its end
//! (a low recall, "no corner was detected", a run out of time before its first lap):
//! [`scenario_warnings`]. It also says when the behaviour settings will run poorly on the
//! scenario's robot ([`robot_warnings`]: a robot of another size or ranger layout than the
//! paper's).
//!
//! # Corner angles
//! The behaviours ([`behaviors::WallFollower`]) are tuned for the paper's right-angled worlds.
//! Measured with their defaults on the paper robot (hard floor, seeds 1–3, worlds with one
//! corner of each angle among right angles; the table is in `crates/world/FORMAT.md`, "Corner
//! angles the physics robot detects"):
//! - an **interior** corner is detected every time when it turns 85°–125° (a vertex angle of
//!   55°–95° on the robot's side), about half the time at 80°–83°, and never at 75° or less (a
//!   105° vertex or flatter: a hexagon's 120° corners, a 150°–175° bend): the robot follows it
//!   round as one wall. Sharper than 125° (a 50° vertex or less) the wall ahead is met at an angle
//!   the turn-in-place does not align to: detections there are missed or spurious, and at 30° the
//!   chassis touches the walls;
//! - an **exterior** corner is detected every time when it turns 60°–150° (a vertex angle of
//!   240°–330° on the robot's side), rarely at 45°.
//!
//! The ground truth still counts every vertex as a corner (`crates/world/FORMAT.md`): a corner
//! outside these ranges that the robot passes is scored as missed, which is what happened.

use hal::CornerKind;
use world::{Circuit, WallLoop};

use crate::scenario::Scenario;

/// Turns of interior corners detected every time, degrees (module docs).
pub const INTERIOR_TURN_DEG: (f64, f64) = (85.0, 125.0);

/// Turns of exterior corners detected every time, degrees (module docs).
pub const EXTERIOR_TURN_DEG: (f64, f64) = (60.0, 150.0);

/// A corner of a circuit outside the measured ranges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutOfRange {
    /// The vertex index, as written in the world file.
    pub vertex: usize,
    /// Interior or exterior, as the follower meets it.
    pub kind: CornerKind,
    /// The angle between the two walls on the robot's side, degrees (90 for a room's corner,
    /// 270 for the inside of an L).
    pub angle_deg: f64,
}

/// The corners of `circuit` whose turn lies outside [`INTERIOR_TURN_DEG`] or
/// [`EXTERIOR_TURN_DEG`], in circuit order.
#[must_use]
pub fn out_of_range(circuit: &Circuit) -> Vec<OutOfRange> {
    circuit
        .corners
        .iter()
        .filter_map(|c| {
            let turn = c.turn.abs().to_degrees();
            let ((lo, hi), angle_deg) = match c.kind {
                CornerKind::Interior => (INTERIOR_TURN_DEG, 180.0 - turn),
                CornerKind::Exterior => (EXTERIOR_TURN_DEG, 180.0 + turn),
            };
            // Rounded as the warning shows them, so that a 95.0° corner written as 94.99999°
            // is not called out of range.
            let t = (turn * 10.0).round() / 10.0;
            (t < lo || t > hi).then_some(OutOfRange {
                vertex: c.vertex,
                kind: c.kind,
                angle_deg,
            })
        })
        .collect()
}

/// The warning for a scenario whose circuit (`wall` of world `world_name`) has corners out of
/// range, `None` when it has none. One line, naming the vertices (the first eight) and their
/// angles, and where the measurements are.
#[must_use]
pub fn warning(world_name: &str, wall: WallLoop, corners: &[OutOfRange]) -> Option<String> {
    if corners.is_empty() {
        return None;
    }
    const SHOWN: usize = 8;
    let polygon = match wall {
        WallLoop::Boundary => "boundary".to_owned(),
        WallLoop::Island(i) => format!("island {i}"),
    };
    let mut list: Vec<String> = corners
        .iter()
        .take(SHOWN)
        .map(|c| format!("{} ({:.0}°)", c.vertex, c.angle_deg))
        .collect();
    if corners.len() > SHOWN {
        list.push(format!("and {} more", corners.len() - SHOWN));
    }
    let (ilo, ihi) = INTERIOR_TURN_DEG;
    let (elo, ehi) = EXTERIOR_TURN_DEG;
    Some(format!(
        "world `{world_name}`: {} of the {polygon} {} outside the angles the robot's \
         behaviours detect (interior {:.0}–{:.0}°, exterior {:.0}–{:.0}° between the \
         walls on the robot's side): vertex {}; such corners are often followed round as part \
         of one wall and scored as missed, or detected spuriously (crates/world/FORMAT.md, \"Corner \
         angles the physics robot detects\")",
        match corners.len() {
            1 => "1 corner".to_owned(),
            n => format!("{n} corners"),
        },
        if corners.len() == 1 { "lies" } else { "lie" },
        180.0 - ihi,
        180.0 - ilo,
        180.0 + elo,
        180.0 + ehi,
        list.join(", ")
    ))
}

/// The warning for a time limit too short for one lap of `circuit` at the behaviours' following
/// speed `speed` (m/s; the robot is slower round corners, so a lap takes longer still), `None`
/// otherwise. A loop is closed no sooner than on returning to the start corner, so such a run
/// cannot close it.
#[must_use]
pub fn time_limit_warning(circuit: &Circuit, speed: f64, max_time_s: f64) -> Option<String> {
    let lap = circuit.perimeter() / speed;
    (lap.is_finite() && max_time_s < lap).then(|| {
        format!(
            "limits.max_time_s {} s is shorter than one lap: the circuit is {:.1} m around, at \
             least {:.0} s at the behaviours' {} m/s, so no run can close its loop (give \
             `limits: (max_time_s: …)` several laps' time)",
            hal::source::num(max_time_s),
            circuit.perimeter(),
            lap.ceil(),
            hal::source::num(speed),
        )
    })
}

/// The warnings for the scenario's behaviour settings on its robot
/// ([`behaviors::BehaviorParams::robot_warnings`], the wall on the circuit's side), each
/// naming the robot file.
#[must_use]
pub fn robot_warnings(scenario: &Scenario) -> Vec<String> {
    let side = match scenario.circuit.side {
        world::Side::Left => behaviors::Side::Left,
        world::Side::Right => behaviors::Side::Right,
    };
    let behavior = behaviors::BehaviorParams {
        side,
        ..scenario.behavior.unwrap_or_default()
    };
    behavior
        .robot_warnings(&scenario.robot)
        .into_iter()
        .map(|w| {
            format!(
                "robot `{}` ({}): {w}",
                scenario.robot.name,
                hal::source::shown(&scenario.robot_path)
            )
        })
        .collect()
}

/// Every warning for the circuit a scenario follows: [`warning`], then [`time_limit_warning`],
/// then [`robot_warnings`].
#[must_use]
pub fn scenario_warnings(scenario: &Scenario) -> Vec<String> {
    let Ok(circuit) = scenario.world.circuit(&scenario.circuit) else {
        return robot_warnings(scenario);
    };
    let speed = scenario.behavior.unwrap_or_default().speed;
    warning(
        &scenario.world.name,
        scenario.circuit.wall,
        &out_of_range(&circuit),
    )
    .into_iter()
    .chain(time_limit_warning(
        &circuit,
        speed,
        scenario.limits.max_time_s,
    ))
    .chain(robot_warnings(scenario))
    .collect()
}
