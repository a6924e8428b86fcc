//! Board drivers and wiring (placeholder until the drivers land).
