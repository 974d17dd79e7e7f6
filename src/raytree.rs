//! Ray trees (being written).
