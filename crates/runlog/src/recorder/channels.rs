//! The typed `record_*` methods of [`Recorder`], one (or a few) per channel: each checks its
//! input, copies it into a `Message` and queues it for the writer thread; `record_metadata`
//! queues a metadata record. In a child module of `recorder` so that they use its private state
//! without its being made more visible.

use std::collections::BTreeMap;
use std::io::Write;

use hal::gp2d12::Reading;
use hal::{CornerEvent, MotorCommand, Pose2, SensorFrame};
use serde::Serialize;

use super::{lane_of, RecordError, Recorder};
use crate::foxglove::{self, Log, LogLevel};
use crate::geometry::{self, Segment};
use crate::scene::{self, MapView};
use crate::topic::{self, frame};
use crate::worker::{self, Definition, Message, SCANS_PER_MESSAGE};

// Only the docs name it.
#[cfg(doc)]
use super::RecorderConfig;

impl<W: Write + Send + 'static> Recorder<W> {
    /// `value` as JSON text; it must be an object.
    fn json<T: Serialize + ?Sized>(&self, slot: usize, value: &T) -> Result<Vec<u8>, RecordError> {
        let topic = || self.slots[slot].topic.clone();
        let data = serde_json::to_vec(value).map_err(|source| RecordError::Serialize {
            topic: topic(),
            source,
        })?;
        if data.first() != Some(&b'{') {
            return Err(RecordError::BadValue {
                topic: topic(),
                reason: "message is not a JSON object".into(),
            });
        }
        Ok(data)
    }

    /// Poses JSON can carry exactly (no NaN or infinity), or `BadValue` on `/tf`.
    fn check_poses(&self, odom: &Pose2, ground_truth: Option<&Pose2>) -> Result<(), RecordError> {
        if geometry::is_finite(odom) && ground_truth.is_none_or(geometry::is_finite) {
            Ok(())
        } else {
            Err(self.non_finite(worker::TF, "a pose"))
        }
    }

    fn non_finite(&self, slot: u16, what: &str) -> RecordError {
        RecordError::BadValue {
            topic: self.slots[usize::from(slot)].topic.clone(),
            reason: format!("{what} is not finite; JSON cannot carry it"),
        }
    }

    /// Record a raw sensor frame on `/cornerbot/frames`.
    pub fn record_frame(
        &mut self,
        log_time_ns: u64,
        frame: &SensorFrame,
    ) -> Result<(), RecordError> {
        self.push(
            log_time_ns,
            Message::Frame {
                t: log_time_ns,
                frame: *frame,
            },
        )
    }

    /// Record a motor command on `/cornerbot/commands`. Wheel values must be finite.
    pub fn record_command(
        &mut self,
        log_time_ns: u64,
        command: &MotorCommand,
    ) -> Result<(), RecordError> {
        if !command.wheels.iter().all(|w| w.is_finite()) {
            return Err(self.non_finite(worker::COMMANDS, "a wheel set-point"));
        }
        self.push(
            log_time_ns,
            Message::Command {
                t: log_time_ns,
                command: *command,
            },
        )
    }

    /// Record a control step: the raw frame on `/cornerbot/frames` and the command sent for it
    /// on `/cornerbot/commands` — [`Self::record_frame`] then [`Self::record_command`], handed
    /// over as one message (half the recording thread's work).
    pub fn record_step(
        &mut self,
        log_time_ns: u64,
        frame: &SensorFrame,
        command: &MotorCommand,
    ) -> Result<(), RecordError> {
        if !command.wheels.iter().all(|w| w.is_finite()) {
            return Err(self.non_finite(worker::COMMANDS, "a wheel set-point"));
        }
        self.push(
            log_time_ns,
            Message::Step {
                t: log_time_ns,
                frame: *frame,
                command: *command,
            },
        )
    }

    /// Record where the robot is: [`Self::record_transforms`], [`Self::record_odometry`] and,
    /// when known, [`Self::record_ground_truth`], in that order, handed over as one message.
    pub fn record_poses(
        &mut self,
        log_time_ns: u64,
        odom: &Pose2,
        ground_truth: Option<&Pose2>,
    ) -> Result<(), RecordError> {
        self.check_poses(odom, ground_truth)?;
        self.push(
            log_time_ns,
            Message::Poses {
                t: log_time_ns,
                odom: *odom,
                truth: ground_truth.copied().unwrap_or_default(),
                has_truth: ground_truth.is_some(),
            },
        )
    }

    /// Record a corner event on `/cornerbot/corners`. Its numbers must be finite.
    pub fn record_corner(
        &mut self,
        log_time_ns: u64,
        event: &CornerEvent,
    ) -> Result<(), RecordError> {
        if ![event.path_length, event.heading_change, event.time]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(self.non_finite(worker::CORNERS, "a corner event field"));
        }
        self.push(
            log_time_ns,
            Message::Corner {
                t: log_time_ns,
                event: *event,
            },
        )
    }

    /// Record a mapper event on `/cornerbot/mapper`. It must serialise to a JSON object; note
    /// that serde_json writes non-finite floats as `null`.
    pub fn record_mapper<T: Serialize + ?Sized>(
        &mut self,
        log_time_ns: u64,
        event: &T,
    ) -> Result<(), RecordError> {
        let data = self.json(usize::from(worker::MAPPER), event)?;
        self.push(
            log_time_ns,
            Message::Json {
                slot: worker::MAPPER,
                t: log_time_ns,
                data,
            },
        )
    }

    /// Write a metadata record `name` after the messages recorded so far: for what is known only
    /// once the run is over (e.g. [`crate::metadata::CORNER_TRUTH_RECORD`]). The records given
    /// at creation ([`RecorderConfig::metadata`]) come before every message; readers take
    /// metadata records wherever they are. A name used twice gives two records.
    pub fn record_metadata(
        &mut self,
        name: &str,
        map: BTreeMap<String, String>,
    ) -> Result<(), RecordError> {
        if name.is_empty() {
            return Err(RecordError::Config("a metadata record needs a name".into()));
        }
        // Log time 0: a metadata record has no time, and must not schedule a flush.
        self.push(0, Message::Metadata(Box::new((name.to_owned(), map))))
    }

    /// Record `value` on the channel `channel_name`, registering it (with `schema_name` and the
    /// JSON Schema text `schema_json`) on first use. Calling again with the same topic and a
    /// different schema is an error. `value` must serialise to a JSON object. Topics under
    /// `/cornerbot/` go with the project channels (read by a replay), others with the views.
    pub fn record_json<T: Serialize + ?Sized>(
        &mut self,
        channel_name: &str,
        schema_name: &str,
        schema_json: &str,
        log_time_ns: u64,
        value: &T,
    ) -> Result<(), RecordError> {
        let slot = match self.by_topic.get(channel_name) {
            Some(&slot) => {
                let s = &self.slots[slot];
                if s.schema_name != schema_name || s.schema_json != schema_json {
                    return Err(RecordError::SchemaMismatch {
                        topic: channel_name.to_owned(),
                        registered: s.schema_name.clone(),
                        requested: schema_name.to_owned(),
                    });
                }
                slot
            }
            None => {
                if serde_json::from_str::<serde_json::Value>(schema_json).is_err() {
                    return Err(RecordError::Config(format!(
                        "{channel_name}: schema `{schema_name}` is not JSON"
                    )));
                }
                if self.slots.len() >= usize::from(u16::MAX) {
                    return Err(RecordError::Config(format!(
                        "{channel_name}: too many channels"
                    )));
                }
                self.push(
                    log_time_ns,
                    Message::Define(Box::new(Definition {
                        topic: channel_name.to_owned(),
                        schema_name: schema_name.to_owned(),
                        schema_json: schema_json.to_owned(),
                        lane: lane_of(channel_name),
                    })),
                )?;
                self.add_slot(channel_name, schema_name, schema_json)
            }
        };
        let data = self.json(slot, value)?;
        self.push(
            log_time_ns,
            Message::Json {
                // `slot < u16::MAX`, checked at registration.
                slot: slot as u16,
                t: log_time_ns,
                data,
            },
        )
    }

    /// Record the frame tree on `/tf`: `world → odom` (from `ground_truth` when known, else the
    /// identity) and `odom → base_link` (the odometry pose) every call, plus the fixed
    /// `base_link → sensor` mounts in the first call of each flush period — so every chunk
    /// carries the whole tree (Foxglove can start drawing anywhere) without repeating 5 static
    /// transforms 50 times a second.
    pub fn record_transforms(
        &mut self,
        log_time_ns: u64,
        odom: &Pose2,
        ground_truth: Option<&Pose2>,
    ) -> Result<(), RecordError> {
        self.check_poses(odom, ground_truth)?;
        self.push(
            log_time_ns,
            Message::Transforms {
                t: log_time_ns,
                odom: *odom,
                truth: ground_truth.copied().unwrap_or_default(),
                has_truth: ground_truth.is_some(),
            },
        )
    }

    fn record_pose(
        &mut self,
        slot: u16,
        log_time_ns: u64,
        pose: &Pose2,
    ) -> Result<(), RecordError> {
        if !geometry::is_finite(pose) {
            return Err(self.non_finite(slot, "the pose"));
        }
        self.push(
            log_time_ns,
            Message::Pose {
                slot,
                t: log_time_ns,
                pose: *pose,
            },
        )
    }

    /// Record the odometry estimate (pose of `base_link` in `odom`) on `/odom`.
    pub fn record_odometry(&mut self, log_time_ns: u64, pose: &Pose2) -> Result<(), RecordError> {
        self.record_pose(worker::ODOM, log_time_ns, pose)
    }

    /// Record the true pose (of `base_link` in `world`, simulation only) on `/ground_truth`.
    pub fn record_ground_truth(
        &mut self,
        log_time_ns: u64,
        pose: &Pose2,
    ) -> Result<(), RecordError> {
        self.record_pose(worker::GROUND_TRUTH, log_time_ns, pose)
    }

    /// Record one single-beam `foxglove.LaserScan` per ranger on `/scan/<name>`, in the
    /// sensor's frame (the range written twice, so that Foxglove draws it). `ranges_m[i]` is
    /// sensor `i`'s range in metres, `None` (or a non-finite value) for no valid reading;
    /// converting ADC counts is the caller's job. Extra entries are an error; missing ones are
    /// recorded as no reading.
    pub fn record_ranges(
        &mut self,
        log_time_ns: u64,
        ranges_m: &[Option<f64>],
    ) -> Result<(), RecordError> {
        self.scans(log_time_ns, ranges_m.len(), |i| {
            ranges_m.get(i).copied().flatten()
        })
    }

    /// [`Self::record_ranges`] from classified raw counts (`RobotSpec::readings(&frame)`):
    /// a valid reading is drawn at its distance, too close / out of range as no reading.
    pub fn record_readings(
        &mut self,
        log_time_ns: u64,
        readings: &[Reading],
    ) -> Result<(), RecordError> {
        self.scans(log_time_ns, readings.len(), |i| {
            readings.get(i).and_then(|r| r.distance())
        })
    }

    /// One scan per sensor, sensor `i`'s range `range(i)`, of `given` ranges.
    fn scans(
        &mut self,
        log_time_ns: u64,
        given: usize,
        range: impl Fn(usize) -> Option<f64>,
    ) -> Result<(), RecordError> {
        if given > self.sensors.len() {
            return Err(RecordError::BadValue {
                topic: topic::SCAN_PREFIX.to_owned(),
                reason: format!(
                    "{given} ranges given, the robot has {} sensors",
                    self.sensors.len()
                ),
            });
        }
        for first in (0..self.sensors.len()).step_by(SCANS_PER_MESSAGE) {
            let count = (self.sensors.len() - first).min(SCANS_PER_MESSAGE);
            let mut ranges = [f64::NAN; SCANS_PER_MESSAGE];
            for (i, r) in ranges.iter_mut().take(count).enumerate() {
                // No reading (or a non-finite one): NaN.
                *r = range(first + i)
                    .filter(|r| r.is_finite())
                    .unwrap_or(f64::NAN);
            }
            self.push(
                log_time_ns,
                Message::Scans {
                    t: log_time_ns,
                    // Fewer than u16::MAX − SCANS sensors (checked at creation).
                    first: first as u16,
                    count: count as u8,
                    ranges,
                },
            )?;
        }
        Ok(())
    }

    /// Record the world's walls (in `world`) on `/scene/walls`; typically once, at the start.
    pub fn record_walls(&mut self, log_time_ns: u64, walls: &[Segment]) -> Result<(), RecordError> {
        let update = scene::walls_update(
            foxglove::Timestamp::from_nanos(log_time_ns),
            frame::WORLD,
            walls,
        );
        self.push(
            log_time_ns,
            Message::Scene {
                slot: worker::SCENE_WALLS,
                t: log_time_ns,
                update: Box::new(update),
            },
        )
    }

    /// Record the topological map, its hypotheses and accepted closure on `/scene/map`: what
    /// changed since the last call ([`scene::MapScene`]).
    pub fn record_map(&mut self, log_time_ns: u64, map: &MapView) -> Result<(), RecordError> {
        let update = self
            .map_scene
            .update(foxglove::Timestamp::from_nanos(log_time_ns), map);
        self.push(
            log_time_ns,
            Message::Scene {
                slot: worker::SCENE_MAP,
                t: log_time_ns,
                update: Box::new(update),
            },
        )
    }

    /// Record any scene update on `/scene/map`.
    pub fn record_scene(
        &mut self,
        log_time_ns: u64,
        update: &foxglove::SceneUpdate,
    ) -> Result<(), RecordError> {
        self.push(
            log_time_ns,
            Message::Scene {
                slot: worker::SCENE_MAP,
                t: log_time_ns,
                update: Box::new(update.clone()),
            },
        )
    }

    /// Record a log line (a behaviour or mapper event) on `/log`.
    pub fn record_log(
        &mut self,
        log_time_ns: u64,
        level: LogLevel,
        name: &str,
        message: &str,
    ) -> Result<(), RecordError> {
        let msg = Log {
            timestamp: foxglove::Timestamp::from_nanos(log_time_ns),
            level,
            message: message.to_owned(),
            name: name.to_owned(),
            file: String::new(),
            line: 0,
        };
        let data = self.json(usize::from(worker::LOG), &msg)?;
        self.push(
            log_time_ns,
            Message::Json {
                slot: worker::LOG,
                t: log_time_ns,
                data,
            },
        )
    }
}
