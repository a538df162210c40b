//! Typed errors of the host bridge, mapped to `hal::ErrorKind`.

use hal::ErrorKind;

use crate::transport::TransportError;

/// Why a [`BoardRobot`](crate::BoardRobot) operation failed.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// No sensor frame within the frame timeout; the link may come back.
    #[error("{port}: no sensor frame within {waited_ms} ms")]
    Timeout {
        /// Port name.
        port: String,
        /// How long we waited.
        waited_ms: u64,
    },
    /// The board did not answer the handshake in time.
    #[error("{port}: no hello from the board within {waited_ms} ms ({hint})")]
    Handshake {
        /// Port name.
        port: String,
        /// How long we waited.
        waited_ms: u64,
        /// What the host heard meanwhile, as a hint at the cause.
        hint: String,
    },
    /// The link is down and could not be re-established within the reconnect timeout.
    #[error("{port}: link down, not re-established within {waited_ms} ms: {reason}")]
    Disconnected {
        /// Port name.
        port: String,
        /// How long we tried.
        waited_ms: u64,
        /// The last failure seen.
        reason: String,
    },
    /// The board speaks another protocol version: update the firmware or the host.
    #[error("{port}: board speaks protocol version {board}, this host speaks version {host}")]
    VersionMismatch {
        /// Port name.
        port: String,
        /// The board's version.
        board: u8,
        /// Ours.
        host: u8,
    },
    /// The board's capabilities cannot be served by this host (e.g. not five rangers).
    #[error("{port}: unsupported board: {reason}")]
    Incompatible {
        /// Port name.
        port: String,
        /// What is unsupported.
        reason: String,
    },
    /// The port failed (open or I/O).
    #[error(transparent)]
    Transport(#[from] TransportError),
}

impl hal::Error for BridgeError {
    fn kind(&self) -> ErrorKind {
        match self {
            BridgeError::Timeout { .. } | BridgeError::Handshake { .. } => ErrorKind::Timeout,
            BridgeError::Disconnected { .. } | BridgeError::Transport(_) => ErrorKind::Disconnected,
            BridgeError::VersionMismatch { .. } | BridgeError::Incompatible { .. } => {
                ErrorKind::Protocol
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hal::Error as _;

    #[test]
    fn kinds_map_as_documented() {
        let p = || "p".to_string();
        assert_eq!(
            BridgeError::Timeout {
                port: p(),
                waited_ms: 1
            }
            .kind(),
            ErrorKind::Timeout
        );
        assert_eq!(
            BridgeError::VersionMismatch {
                port: p(),
                board: 2,
                host: 1
            }
            .kind(),
            ErrorKind::Protocol
        );
        let e = BridgeError::Disconnected {
            port: p(),
            waited_ms: 1,
            reason: "x".into(),
        };
        assert_eq!(e.kind(), ErrorKind::Disconnected);
        assert!(e.to_string().contains("link down"));
    }
}
