//! # emergent-twin (placeholder)
