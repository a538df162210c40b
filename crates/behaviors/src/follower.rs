//! [`WallFollower`]: wall following, corner detection, the corner manoeuvres and the corner
//! events, as one deterministic state machine over sensor frames.
//!
//! # Phases
//! ```text
//!            ┌──────────── interior confirmed ─────────────┐
//!            │                                             ▼
//! Settle ─(settle_distance)→ Follow ──interior confirmed──→ Turn ──aligned──→ Settle(Interior)
//!  ▲ (start: Settle with no event)    └─exterior confirmed─→ Arc ──aligned──→ Settle(Exterior)
//! ```
//! - **Follow**: the control law of the `wall_follow` module on the side + diagonal
//!   estimate; slower when the front ranger sees a wall within `slow_reading`. When the diagonal
//!   has lost the wall but the side ranger still sees it, the wall ends just ahead: the heading is
//!   held until the side ranger loses it too (or the diagonal finds it again).
//! - **Interior corner** (wall ahead): the front ranger reads "too close" or a distance that puts
//!   the wall within `interior_distance` of the axle, for `interior_frames` consecutive frames.
//!   Manoeuvre: turn in place away from the wall.
//! - **Exterior corner** (followed wall lost): side *and* diagonal out of range (or farther than
//!   `lost_reading`) for `exterior_frames` consecutive frames, and only once the wall has been
//!   seen since the last manoeuvre (so a robot that starts away from a wall does not "find" a
//!   corner). Manoeuvre: an arc of radius `follow_distance` towards the wall, centred near the
//!   corner.
//! - Both manoeuvres end when they have turned at least `min_turn_deg` and the side + diagonal
//!   rangers see a wall within `align_tolerance_deg` of parallel (and, for the turn, nothing
//!   ahead), or after `max_turn_deg` whatever the rangers say.
//! - **Settle**: after a manoeuvre the robot follows the new wall for `settle_distance`; the
//!   corner event fires at the end of it.
//!
//! # The corner event (exact definition)
//! The event of corner `v_i` fires on the frame at which the settle phase after the manoeuvre at
//! `v_i` ends ("the end of the manoeuvre"); `time` is that frame's board time.
//! - `path_length`: the signed forward travel of the axle midpoint by encoder odometry
//!   (`hal::odometry`, `(left + right) / 2` summed over frames) from the end of the previous
//!   corner's manoeuvre (for the first corner: from the first frame) to the end of this one. An
//!   in-place turn adds about nothing. An exterior corner's arc counts with its length; with
//!   `arc_split` (off by default) it counts instead as `follow_distance` in this edge and
//!   `follow_distance` in the next, its two tangents to the corner of the walls' offset lines,
//!   so that the mapper's chain of straight edges meets the corners it turns at. Lap after lap
//!   the same edge is measured between the same two behavioural events, which is what the mapper
//!   compares. (`WallFollower::last_edge_travel` is the plain travel, for scoring odometry.)
//! - `heading_change`: the change of the *wall heading* between the two ends, where the wall
//!   heading at a manoeuvre end is the odometry heading plus the wall's angle in the robot frame
//!   seen by the side + diagonal rangers, averaged over the settle phase (odometry heading alone if
//!   the rangers gave no angle). So the mapper's chain `p_i = p_{i-1} + ℓ (cos θ_{i-1}, sin θ_{i-1})`
//!   lays each edge along the wall actually followed, not along the robot's momentary heading
//!   (which wobbles by a few degrees as the controller settles). With `drift_correction` (the
//!   default) the heading drift the odometry showed while steadily following the edge's wall
//!   (module `drift`: wall heading at the end of steady following minus its mean over the first
//!   `drift_window` metres) is subtracted: the wall is straight, so that change is odometry
//!   error, and what remains of the drift comes from about half a metre of travel round the
//!   corner instead of the whole edge
//!   ([`BehaviorParams::uncorrected_drift_distance`](crate::BehaviorParams::uncorrected_drift_distance)).
//!   With `drift_extrapolation` (the default) the wall is sampled up to where the wall ahead
//!   nears the diagonal's beam (not only until the robot slows for it), and the rest is
//!   corrected too: the edge's forward travel outside the wall measurement times the run's
//!   drift rate per metre, pooled over every wall measured so far (`drift::DriftRate`; a
//!   wheel-radius mismatch drifts the heading in proportion to the distance driven, and is the
//!   same all run). With `drift_from_settle` (the default) a wall reached by an interior turn
//!   has its drift measured from the settle phase's wall heading, the one the previous event
//!   ended on, so nothing of the wall's start goes unmeasured; a wall reached by an exterior arc
//!   keeps the window, because the settle estimate after an arc is slightly off.
//!
//! Pure: the state machine sees only the frames it is given and its own state — no clock, no
//! I/O — so the same frames always give the same commands and events (replay depends on it).

use hal::gp2d12::ReadingTable;
use hal::{CornerEvent, CornerKind, MotorCommand, Odometry, Reading, RobotSpec, SensorFrame};
use serde::{Deserialize, Serialize};

use crate::drift::{DriftRate, DriftTracker, Measured};
use crate::hysteresis::Confirm;
use crate::params::{BehaviorParams, ParamError};
use crate::wall::{self, Geometry, WallEstimate, FRONT};
use crate::wall_follow::{self, Twist};

/// Margin between the wall ahead and the diagonal's hit on the followed wall for a steady
/// drift sample, metres (the beam is a few degrees wide).
const DIAGONAL_CLEARANCE: f64 = 0.05;

/// Shortest path length an event reports, metres: the mapper needs a positive length, and two
/// corners reported with no travel between them can only be a detection error.
pub const MIN_PATH_LENGTH: f64 = 1e-3;

/// Fraction of the turn rate used once a manoeuvre has turned `min_turn_deg` (the rangers update
/// only every ~38 ms, so a slower end overshoots less).
const FINISH_RATE: f64 = 0.6;

/// What the behaviour is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Following the wall.
    Follow,
    /// Turning in place at an interior corner.
    Turn,
    /// Arcing round an exterior corner.
    Arc,
    /// Following the new wall right after a manoeuvre (or at the start); the corner event fires
    /// when it ends.
    Settle,
}

/// The output of one control step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Step {
    /// The motor set-points to apply now.
    pub command: MotorCommand,
    /// The corner event, on the frame the manoeuvre of a corner ends.
    pub corner: Option<CornerEvent>,
    /// A corner of this kind was confirmed on this frame (its manoeuvre starts now; its event
    /// follows when the manoeuvre ends).
    pub detected: Option<CornerKind>,
    /// The phase after this step.
    pub phase: Phase,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum State {
    Follow,
    Turn {
        start_theta: f64,
    },
    Arc {
        start_theta: f64,
    },
    Settle {
        pending: Option<CornerKind>,
        travelled: f64,
        heading_sum: f64,
        samples: u32,
    },
}

impl State {
    fn phase(&self) -> Phase {
        match self {
            State::Follow => Phase::Follow,
            State::Turn { .. } => Phase::Turn,
            State::Arc { .. } => Phase::Arc,
            State::Settle { .. } => Phase::Settle,
        }
    }

    fn settle(pending: Option<CornerKind>) -> Self {
        State::Settle {
            pending,
            travelled: 0.0,
            heading_sum: 0.0,
            samples: 0,
        }
    }
}

/// Wall following with corner detection and corner events; see the [module docs](self).
#[derive(Clone, Debug)]
pub struct WallFollower {
    params: BehaviorParams,
    spec: RobotSpec,
    geometry: Geometry,
    /// `spec.reading` of the side, diagonal and front rangers, tabulated per ADC count.
    tables: [ReadingTable; 3],
    odometry: Odometry,
    state: State,
    interior: Confirm,
    exterior: Confirm,
    /// The wall has been seen since the last manoeuvre (arms exterior detection).
    armed: bool,
    /// Forward travel since the end of the last manoeuvre, metres.
    edge_distance: f64,
    /// Wall heading (odometry frame) at the end of the last manoeuvre; `None` before the first.
    wall_heading: Option<f64>,
    /// Wall-heading samples along the wall being followed.
    drift: DriftTracker,
    /// Heading drift along the edge of the manoeuvre under way (subtracted at its event).
    edge_drift: Measured,
    /// The run's drift rate, from every wall so far.
    drift_rate: DriftRate,
    /// Forward travel over the exterior arc under way or just done, metres (`arc_split`).
    arc_travel: Option<f64>,
    /// Displacement along the new wall of the last exterior arc, metres: it belongs to the next
    /// edge's path length (`arc_split`).
    carried: f64,
    /// Forward travel over the edge of the last event, metres.
    last_travel: f64,
    seq: u32,
    corners: u32,
    /// The wall estimate of the last frame and the side and diagonal ADC counts it came from:
    /// the rangers update about every 38 ms, so at 50 Hz most frames repeat the last counts,
    /// and the estimate (a pure function of them) need not be worked out again.
    last_estimate: Option<([u16; 2], Option<WallEstimate>)>,
}

impl WallFollower {
    /// A follower for the robot `spec` with `params`. The first frame it is given is the start
    /// of the first edge.
    pub fn new(spec: &RobotSpec, params: BehaviorParams) -> Result<Self, ParamError> {
        params.validate()?;
        let geometry = Geometry::new(spec, params.side);
        let table = |i: usize| match spec.sensors.get(i) {
            Some(s) => ReadingTable::new(&s.calibration, &spec.adc),
            // What `RobotSpec::reading` says of a sensor past the list.
            None => ReadingTable::constant(Reading::OutOfRange),
        };
        Ok(Self {
            params,
            spec: spec.clone(),
            geometry,
            tables: [
                table(geometry.side_index),
                table(geometry.diag_index),
                table(FRONT),
            ],
            odometry: Odometry::new(spec.wheels),
            state: State::settle(None),
            interior: Confirm::default(),
            exterior: Confirm::default(),
            armed: false,
            edge_distance: 0.0,
            wall_heading: None,
            drift: DriftTracker::default(),
            edge_drift: Measured::default(),
            drift_rate: DriftRate::default(),
            arc_travel: None,
            carried: 0.0,
            last_travel: 0.0,
            seq: 0,
            corners: 0,
            last_estimate: None,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &BehaviorParams {
        &self.params
    }

    /// Skip the dead reckoning of the position, which the behaviours do not use (they use the
    /// heading): every command and event stays the same, bit for bit, and a step takes about a
    /// third less time; [`odometry`](Self::odometry) then reads x and y NaN
    /// ([`Odometry::heading_only`]). For a caller that needs the commands only (a replay).
    #[must_use]
    pub fn without_position(mut self) -> Self {
        self.odometry = self.odometry.heading_only();
        self
    }

    /// The encoder dead reckoning (pose relative to the first frame).
    pub fn odometry(&self) -> &Odometry {
        &self.odometry
    }

    /// The current phase.
    pub fn phase(&self) -> Phase {
        self.state.phase()
    }

    /// Corner events emitted so far.
    pub fn corners(&self) -> u32 {
        self.corners
    }

    /// The encoders' forward travel over the edge of the last corner event, metres: its path
    /// length, unless `arc_split` moved part of an exterior arc between edges.
    pub fn last_edge_travel(&self) -> f64 {
        self.last_travel
    }

    /// One control step: the frame in, the command (and maybe a corner event) out.
    pub fn step(&mut self, frame: &SensorFrame) -> Step {
        let motion = self.odometry.update(frame.encoders);
        self.edge_distance += motion.distance;
        let theta = self.odometry.pose().theta;
        let p = self.params;
        let g = self.geometry;
        let [side_table, diag_table, front_table] = &self.tables;
        let counts = [frame.ranges[g.side_index], frame.ranges[g.diag_index]];
        let side = side_table.get(counts[0]);
        let diag = diag_table.get(counts[1]);
        let front = front_table.get(frame.ranges[FRONT]);
        let estimate = match self.last_estimate {
            Some((c, e)) if c == counts => e,
            _ => {
                let e = wall::estimate(&g, side, diag, p.lost_reading);
                self.last_estimate = Some((counts, e));
                e
            }
        };
        let blocked = match front {
            Reading::TooCloseOrAmbiguous => true,
            Reading::Valid(r) => g.front.x + r <= p.interior_distance,
            Reading::OutOfRange => false,
        };
        let slow = match front {
            Reading::TooCloseOrAmbiguous => true,
            Reading::Valid(r) => r <= p.slow_reading,
            Reading::OutOfRange => false,
        };
        let wall_lost = wall::lost(side, p.lost_reading) && wall::lost(diag, p.lost_reading);
        let interior = self.interior.update(blocked, p.interior_frames);
        let exterior = self.exterior.update(wall_lost, p.exterior_frames);
        if wall::near(side, p.lost_reading).is_some() {
            self.armed = true;
        }
        let time = frame.board_time_us as f64 * 1e-6;
        let cruise = if slow { p.approach_speed } else { p.speed };
        let mirror = g.mirror;
        let (min_turn, max_turn) = (p.min_turn_deg.to_radians(), p.max_turn_deg.to_radians());
        let tol = p.align_tolerance_deg.to_radians();

        let mut corner = None;
        let mut detected = None;
        let twist = match self.state {
            State::Follow => {
                self.drift.advance(motion.distance);
                // A steady sample: an angle from both rangers, no wall close ahead (whose wall
                // the diagonal might see) and the diagonal still on the wall.
                if let Some(phi) = estimate.and_then(|e| e.angle) {
                    let clear = if p.drift_extrapolation {
                        // The wall ahead is clear of the diagonal's beam while it lies beyond
                        // the point where that beam meets the followed wall: sampling goes on
                        // through the slow approach, so less of the edge goes unmeasured.
                        match (front, diag) {
                            (Reading::OutOfRange, _) => true,
                            (Reading::Valid(r), Reading::Valid(d)) => {
                                g.front.x + r > g.diag.point(d)[0] + DIAGONAL_CLEARANCE
                            }
                            _ => false,
                        }
                    } else {
                        !slow
                    };
                    if clear && !wall::lost(diag, p.lost_reading) {
                        self.drift.sample(theta + mirror * phi, p.drift_window);
                    }
                }
                if interior {
                    detected = Some(CornerKind::Interior);
                    self.start_turn(theta)
                } else if exterior && self.armed {
                    detected = Some(CornerKind::Exterior);
                    self.start_arc(theta)
                } else if wall::lost(diag, p.lost_reading) && !wall::lost(side, p.lost_reading) {
                    // The diagonal has lost the wall, the side ranger not yet: the wall ends just
                    // ahead. Hold the heading, so that the side ranger's beam does not get
                    // dragged round onto the wall beyond the corner (which would make the
                    // follower creep round the corner without ever losing the wall).
                    Twist {
                        v: cruise,
                        omega: 0.0,
                    }
                } else {
                    self.follow(estimate.as_ref(), cruise)
                }
            }
            State::Turn { start_theta } => {
                let turned = mirror * (theta - start_theta);
                let aligned = turned >= min_turn
                    && !blocked
                    && estimate.and_then(|e| e.angle).is_some_and(|phi| phi <= tol);
                if aligned || turned >= max_turn {
                    self.end_manoeuvre(CornerKind::Interior);
                    self.follow(estimate.as_ref(), cruise)
                } else {
                    let rate = if turned >= min_turn {
                        FINISH_RATE * p.turn_rate
                    } else {
                        p.turn_rate
                    };
                    Twist {
                        v: 0.0,
                        omega: rate,
                    }
                }
            }
            State::Arc { start_theta } => {
                if let Some(travel) = &mut self.arc_travel {
                    *travel += motion.distance;
                }
                let turned = -mirror * (theta - start_theta);
                let aligned = turned >= min_turn
                    && estimate
                        .and_then(|e| e.angle)
                        .is_some_and(|phi| phi >= -tol);
                if interior {
                    // A wall ahead during the arc: the exterior corner is done, an interior
                    // one begins at once.
                    corner = Some(self.emit(CornerKind::Exterior, theta, time));
                    detected = Some(CornerKind::Interior);
                    self.start_turn(theta)
                } else if aligned || turned >= max_turn {
                    self.end_manoeuvre(CornerKind::Exterior);
                    self.follow(estimate.as_ref(), cruise)
                } else {
                    let v = if turned >= min_turn {
                        FINISH_RATE * p.arc_speed
                    } else {
                        p.arc_speed
                    };
                    Twist {
                        v,
                        omega: -v / p.follow_distance,
                    }
                }
            }
            State::Settle {
                pending,
                travelled,
                heading_sum,
                samples,
            } => {
                let travelled = travelled + motion.distance.abs();
                let (heading_sum, samples) = match estimate.and_then(|e| e.angle) {
                    Some(phi) => (heading_sum + theta + mirror * phi, samples + 1),
                    None => (heading_sum, samples),
                };
                let heading = if samples > 0 {
                    heading_sum / f64::from(samples)
                } else {
                    theta
                };
                if interior {
                    corner = self.finish_settle(pending, heading, time);
                    detected = Some(CornerKind::Interior);
                    self.start_turn(theta)
                } else if travelled >= p.settle_distance {
                    corner = self.finish_settle(pending, heading, time);
                    self.state = State::Follow;
                    self.follow(estimate.as_ref(), cruise)
                } else {
                    self.state = State::Settle {
                        pending,
                        travelled,
                        heading_sum,
                        samples,
                    };
                    self.follow(estimate.as_ref(), cruise)
                }
            }
        };

        let twist = Twist {
            v: twist.v,
            omega: mirror * twist.omega,
        };
        let w = wall_follow::wheels(
            twist,
            self.spec.wheels.base,
            self.spec.motors.max_wheel_speed,
        );
        let command = MotorCommand {
            seq: self.seq,
            wheels: [w[0] as f32, w[1] as f32],
        };
        self.seq = self.seq.wrapping_add(1);
        Step {
            command,
            corner,
            detected,
            phase: self.state.phase(),
        }
    }

    fn follow(&self, estimate: Option<&WallEstimate>, v: f64) -> Twist {
        match estimate {
            Some(e) => wall_follow::follow(&self.params, e, v),
            // Nothing seen: straight on (an exterior corner is confirmed, or the wall reappears).
            None => Twist { v, omega: 0.0 },
        }
    }

    fn start_turn(&mut self, theta: f64) -> Twist {
        self.begin_manoeuvre();
        self.state = State::Turn { start_theta: theta };
        Twist {
            v: 0.0,
            omega: self.params.turn_rate,
        }
    }

    fn start_arc(&mut self, theta: f64) -> Twist {
        self.begin_manoeuvre();
        self.arc_travel = Some(0.0);
        self.state = State::Arc { start_theta: theta };
        let v = self.params.arc_speed;
        Twist {
            v,
            omega: -v / self.params.follow_distance,
        }
    }

    fn begin_manoeuvre(&mut self) {
        // The wall just followed ends here: its drift belongs to this corner's event.
        self.edge_drift = self.drift.take_measured(self.params.drift_window);
        self.drift_rate.add(self.edge_drift);
        self.interior.reset();
        self.exterior.reset();
        self.armed = false;
    }

    fn end_manoeuvre(&mut self, kind: CornerKind) {
        // Stale readings from the manoeuvre must not confirm a new corner at once.
        self.interior.reset();
        self.exterior.reset();
        self.state = State::settle(Some(kind));
    }

    /// End the settle phase: set the wall heading, and emit the pending corner's event.
    fn finish_settle(
        &mut self,
        pending: Option<CornerKind>,
        heading: f64,
        time: f64,
    ) -> Option<CornerEvent> {
        if self.params.drift_from_settle && pending == Some(CornerKind::Interior) {
            // After an in-place turn the robot sits parallel at the follow distance, so the
            // settle phase's wall heading is as good a start as the window's, and nearer the
            // corner.
            self.drift
                .start_from(heading, 0.5 * self.params.settle_distance);
        }
        match pending {
            Some(kind) => Some(self.emit(kind, heading, time)),
            None => {
                self.wall_heading = Some(heading);
                None
            }
        }
    }

    fn emit(&mut self, kind: CornerKind, heading: f64, time: f64) -> CornerEvent {
        let previous = self.wall_heading.unwrap_or(0.0);
        let drift = match (
            self.params.drift_correction,
            self.params.drift_extrapolation,
        ) {
            (false, _) => 0.0,
            (true, false) => self.edge_drift.drift,
            // The rest of the edge's forward travel drifted at the run's rate too.
            (true, true) => {
                let unmeasured = (self.edge_distance - self.edge_drift.span).max(0.0);
                self.edge_drift.drift + self.drift_rate.rate() * unmeasured
            }
        };
        self.edge_drift = Measured::default();
        self.last_travel = self.edge_distance;
        let mut path_length = self.edge_distance + self.carried;
        self.carried = 0.0;
        if let Some(arc) = self.arc_travel.take() {
            let r = self.params.follow_distance;
            // A corner turn, not a stub (20°–150° at the commanded radius).
            let turned = (20f64.to_radians()..=150f64.to_radians()).contains(&(arc / r));
            if self.params.arc_split && kind == CornerKind::Exterior && turned {
                // A right-angle arc of radius r meets the two walls' offset lines r before and
                // r after their corner: up to the corner in this edge, on from it in the next.
                // (The arc's own length varies with slip from lap to lap; the corner does not.)
                path_length += r - arc;
                self.carried = r;
            }
        }
        let event = CornerEvent {
            kind,
            path_length: path_length.max(MIN_PATH_LENGTH),
            heading_change: heading - previous - drift,
            time,
        };
        self.wall_heading = Some(heading);
        self.edge_distance = 0.0;
        self.corners += 1;
        event
    }
}
