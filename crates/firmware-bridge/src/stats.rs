//! Counters of the host side of the link, for health checks and fault-injection reports.

use serde::{Deserialize, Serialize};

/// What the host saw on the link since [`BoardRobot`](crate::BoardRobot) was opened.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkStats {
    /// Bytes read from the transport.
    pub bytes_received: u64,
    /// Frames that passed COBS, CRC and layout checks (any message type).
    pub frames_accepted: u64,
    /// Of those, sensor frames.
    pub sensor_frames: u64,
    /// Frames rejected by their CRC.
    pub crc_rejected: u64,
    /// Frames rejected otherwise: bad COBS, too short, oversize, bad length, unknown type.
    pub malformed: u64,
    /// Number of sequence gaps (a gap of any size counts once).
    pub seq_gaps: u64,
    /// Sensor frames the board sent that never arrived intact (sum of the gap sizes).
    pub frames_missed: u64,
    /// Sensor frames with a sequence number seen already (dropped).
    pub duplicates: u64,
    /// Sensor frames whose sequence number went backwards without a board restart (accepted,
    /// tracking restarted).
    pub seq_resets: u64,
    /// Sensor frames whose board time was not after the previous frame's within one session (a
    /// board clock that jumped back); the host's time was re-based to keep it increasing.
    #[serde(default)]
    pub time_regressions: u64,
    /// `next_frame` calls that returned a timeout.
    pub timeouts: u64,
    /// Times the link was declared down (port error, or silence longer than the link timeout).
    pub link_losses: u64,
    /// Successful handshakes after a link loss.
    pub reconnects: u64,
    /// Board restarts seen (boot counter changed between sessions).
    pub board_resets: u64,
    /// Times the board dropped our session (it beaconed while we were connected) and we re-opened it.
    pub session_restarts: u64,
    /// Motor commands written.
    pub commands_sent: u64,
    /// Motor commands refused because the link was down (never queued, never replayed).
    pub commands_dropped: u64,
    /// Stop messages written (one after every handshake).
    pub stops_sent: u64,
    /// Heartbeats written.
    pub heartbeats_sent: u64,
}
