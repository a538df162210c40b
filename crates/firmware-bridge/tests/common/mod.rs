//! Helpers shared by integration tests and examples.
pub mod fault_link;
