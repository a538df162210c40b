//! Ground truth: what a back end that knows the world (a simulation, a motion-capture rig beside
//! the real board) can say about the robot beside its frames, for scoring and logging — and the
//! [`GroundTruth`] trait, in the style of [`Robot`](crate::Robot), for such back ends.
//!
//! Truth never goes through [`Robot`](crate::Robot): the behaviours and the mapper see only the
//! frames, as on the board. The testbed reads it from back ends that implement [`GroundTruth`]
//! (`cornerbot_testbed::scored_run::run_scored`) to score corner detections, odometry and the loop
//! closure against the world, and hands it to the run's observer (the recorder's ground-truth
//! channel).

use serde::{Deserialize, Serialize};

use crate::{Pose2, NUM_RANGERS};

/// Ground truth beside the frames, for scoring and logging (never through `hal::Robot`).
///
/// The fields after `path_length` describe what a physics simulation knows; a back end that
/// does not model a field leaves it at its zero value (`false`, `0`, `0.0`), which
/// [`Truth::at`] does. Scoring uses only `time_s`, `pose` and `path_length`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// Simulated time, seconds.
    ///
    /// A back end of its own gives the time of the frame just returned (the frame's
    /// `board_time_us` in seconds, or its own clock of that instant).
    pub time_s: f64,
    /// True pose of the axle midpoint; heading cumulative (not wrapped).
    pub pose: Pose2,
    /// Cumulative rotation of the left and right wheel, radians.
    pub wheel_rotation: [f64; 2],
    /// Current rim speeds (nominal radius), m/s.
    pub wheel_speed: [f64; 2],
    /// True path length of the axle midpoint, metres: its travel along the heading, a step
    /// backwards counted negative (as wheel encoders count it), so that a back end's step-to-step
    /// jitter does not add up to distance.
    pub path_length: f64,
    /// The chassis touches a wall now.
    ///
    /// `false` from a back end without collisions (as the next two are `0`).
    pub in_contact: bool,
    /// Number of times a contact began (transitions from free to touching).
    pub contact_count: u64,
    /// Total time spent touching a wall, seconds.
    pub contact_time_s: f64,
    /// Measurements taken by each ranger since power-up.
    ///
    /// `0` (and `0.0` below) from a back end that does not model the rangers' own timing.
    pub ranger_updates: [u64; NUM_RANGERS],
    /// Time of each ranger's last measurement, seconds.
    pub ranger_last_update_s: [f64; NUM_RANGERS],
    /// Physics steps resolved by the rapier solver (a wall within reach).
    ///
    /// Physics back end only: `0` (and `0` below) elsewhere.
    pub solver_steps: u64,
    /// Physics steps integrated in free flight (no wall within reach).
    pub free_flight_steps: u64,
}

impl Truth {
    /// The truth of a back end that knows only where the robot is: time (seconds), true pose and
    /// true path length of the axle midpoint (metres); every other field zero.
    #[must_use]
    pub fn at(time_s: f64, pose: Pose2, path_length: f64) -> Self {
        Self {
            time_s,
            pose,
            wheel_rotation: [0.0; 2],
            wheel_speed: [0.0; 2],
            path_length,
            in_contact: false,
            contact_count: 0,
            contact_time_s: 0.0,
            ranger_updates: [0; NUM_RANGERS],
            ranger_last_update_s: [0.0; NUM_RANGERS],
            solver_steps: 0,
            free_flight_steps: 0,
        }
    }
}

/// A back end that knows the ground truth of its robot.
///
/// # Contract
/// The run loop calls [`truth`](GroundTruth::truth) once per frame, right after
/// [`Robot::next_frame`](crate::Robot::next_frame) returned that frame and before
/// [`Robot::apply`](crate::Robot::apply): it must give the truth at that frame's time (the
/// state the frame was sampled from), and it is called once more after the run ended. It
/// must not change the back end's state (a run with and without scoring gives the same frames).
/// Poses are in the world frame of the circuit the run is scored against, with a cumulative
/// (unwrapped) heading; `path_length` grows with the axle midpoint's true travel from the start.
/// See [`Truth`] for what a back end that does not model a field puts there.
pub trait GroundTruth {
    /// The ground truth now (at the time of the last frame returned).
    fn truth(&self) -> Truth;
}

impl<G: GroundTruth + ?Sized> GroundTruth for &G {
    fn truth(&self) -> Truth {
        (**self).truth()
    }
}

impl<G: GroundTruth + ?Sized> GroundTruth for &mut G {
    fn truth(&self) -> Truth {
        (**self).truth()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_truth_from_a_pose_alone_leaves_the_rest_zero() {
        let t = Truth::at(1.5, Pose2::new(1.0, 2.0, 0.5), 3.0);
        assert_eq!(
            (t.time_s, t.pose, t.path_length),
            (1.5, Pose2::new(1.0, 2.0, 0.5), 3.0)
        );
        assert!(!t.in_contact);
        assert_eq!(t.contact_count + t.solver_steps + t.free_flight_steps, 0);
        assert_eq!(t.ranger_updates, [0; NUM_RANGERS]);
    }
}
