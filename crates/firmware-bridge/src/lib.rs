//! `firmware-bridge` — the link between the host and the ATmega64 board.
//!
//! - [`message`] and [`codec`]: the serial protocol of PROTOCOL.md (COBS frames with a CRC-32,
//!   fixed little-endian layouts, a version in the handshake).
//! - [`BoardRobot`]: `hal::Robot` over a serial port (or any [`Transport`]), with handshake,
//!   timeouts, sequence-gap detection, [`LinkStats`] and reconnection.
//! - [`board`]: the board side as a pure state machine — the specification the C firmware in
//!   `firmware/` follows, and what a virtual board drives.
//! - [`faults`]: seeded byte-stream fault injection for link tests.
//!
//! Swapping the simulator for the real robot is one flag: both are `hal::Robot`s.
#![warn(missing_docs)]

pub mod board;
pub mod codec;
mod error;
pub mod faults;
pub mod message;
mod robot;
mod stats;
pub mod transport;

pub use error::BridgeError;
pub use robot::{BoardConfig, BoardRobot, DEFAULT_BAUD};
pub use stats::LinkStats;
#[cfg(unix)]
pub use transport::PseudoTerminal;
pub use transport::{Connector, SerialConnector, Transport, TransportError};
