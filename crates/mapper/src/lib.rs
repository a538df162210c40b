//! cornerbot-mapper (being written).
#![warn(missing_docs)]
