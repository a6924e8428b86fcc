//! Shared fixtures for the invariant suites in `tests/`.
