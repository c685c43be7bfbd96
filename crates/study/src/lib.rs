//! The work-precision study of rodflow (`rodflow-study accuracy SCENARIO`):
//! what accuracy costs in time, for the steady solver and the transient
//! driver, with the grid and time-stepping errors separated, and a side-by-side
//! run of the scipy peer. See `docs/accuracy.md`.

pub mod peer;
pub mod quantities;
pub mod report;
pub mod scaling;
pub mod study;
pub mod svg;
