//! Idealised traversal simulator (being written).
