//! cornerbot-testbed (being written).
#![warn(missing_docs)]
