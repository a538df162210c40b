//! rapier2d physics back end (being written).
