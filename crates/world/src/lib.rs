//! cornerbot-world (being written).
#![warn(missing_docs)]
