//! The world's walls as geometry: rapier colliders for the solver and the rangers, and the checks
//! and default placement of the robot's start pose.

use hal::spec::Chassis;
use hal::Pose2;
use rapier2d::prelude::{ColliderBuilder, PhysicsWorld, RigidBodyBuilder, Vector};
use world::{segment_distance, Side, StartSpec, World, WorldError};

/// Friction coefficient between chassis and wall (painted wall vs. plastic bumper; a guess).
pub(crate) const WALL_FRICTION: f32 = 0.3;

/// Closest the chassis may start to a wall, metres.
pub const START_CLEARANCE: f64 = 0.005;

/// Insert every wall of `world` as a segment collider on one fixed body. Insertion order is the
/// world's wall order (boundary, then islands), which keeps runs bit-identical.
pub(crate) fn insert_walls(physics: &mut PhysicsWorld, world: &World) {
    let ground = physics.insert_body(RigidBodyBuilder::fixed());
    for (a, b) in world.walls() {
        let collider = ColliderBuilder::segment(
            Vector::new(a[0] as f32, a[1] as f32),
            Vector::new(b[0] as f32, b[1] as f32),
        )
        .friction(WALL_FRICTION)
        .restitution(0.0);
        physics.insert_collider(collider, Some(ground));
    }
}

/// The chassis footprint's corners at `pose`, counter-clockwise from front-left.
pub(crate) fn footprint(chassis: &Chassis, pose: Pose2) -> [[f64; 2]; 4] {
    let (hl, hw) = (0.5 * chassis.length, 0.5 * chassis.width);
    [[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]].map(|p| pose.transform_point(p))
}

/// Why the robot cannot start at a pose: `None` if it can. The chassis must lie in free space —
/// inside the boundary, outside every island — at least [`START_CLEARANCE`] from every wall.
pub fn start_blocked(world: &World, chassis: &Chassis, pose: Pose2) -> Option<String> {
    if ![pose.x, pose.y, pose.theta].iter().all(|v| v.is_finite()) {
        return Some("start pose is not finite".into());
    }
    let corners = footprint(chassis, pose);
    let centre = [pose.x, pose.y];
    if !world.boundary.contains(centre) {
        return Some(format!(
            "robot at ({:.3}, {:.3}) starts outside the boundary",
            pose.x, pose.y
        ));
    }
    for (i, island) in world.islands.iter().enumerate() {
        if island.contains(centre) {
            return Some(format!(
                "robot at ({:.3}, {:.3}) starts inside island {i}",
                pose.x, pose.y
            ));
        }
    }
    let polygons = std::iter::once((None, &world.boundary))
        .chain(world.islands.iter().enumerate().map(|(i, p)| (Some(i), p)));
    for (island, polygon) in polygons {
        let n = polygon.len();
        for (j, (a, b)) in polygon.walls().enumerate() {
            let near = (0..4).any(|k| {
                segment_distance(corners[k], corners[(k + 1) % 4], a, b) < START_CLEARANCE
            }) || inside(&corners, a);
            if near {
                let what = match island {
                    None => "boundary".to_string(),
                    Some(i) => format!("island {i}"),
                };
                return Some(format!(
                    "robot at ({:.3}, {:.3}) overlaps the {what} wall from vertex {j} to vertex {}",
                    pose.x,
                    pose.y,
                    (j + 1) % n
                ));
            }
        }
    }
    None
}

/// Point inside a convex quadrilateral given counter-clockwise.
fn inside(quad: &[[f64; 2]; 4], p: [f64; 2]) -> bool {
    (0..4).all(|k| {
        let (a, b) = (quad[k], quad[(k + 1) % 4]);
        (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0.0
    })
}

/// The default start pose of a circumnavigation: on the wall leaving the start vertex `v_0`,
/// `setback` metres past `v_0` along it, `follow_distance` metres from it on the free side
/// (measured from the axle midpoint), heading along the wall.
pub fn default_start_pose(
    world: &World,
    start: &StartSpec,
    follow_distance: f64,
    setback: f64,
) -> Result<Pose2, WorldError> {
    let circuit = world.circuit(start)?;
    let v0 = circuit.corners.first().map_or([0.0, 0.0], |c| c.position);
    let heading = circuit.heading_out(0).unwrap_or(0.0);
    let (s, c) = heading.sin_cos();
    // Wall on the right: free space on the left of the heading, and vice versa.
    let normal = match start.side {
        Side::Right => [-s, c],
        Side::Left => [s, -c],
    };
    Ok(Pose2::new(
        v0[0] + setback * c + follow_distance * normal[0],
        v0[1] + setback * s + follow_distance * normal[1],
        heading,
    ))
}
