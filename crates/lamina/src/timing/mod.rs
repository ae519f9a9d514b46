//! Time on a rig with three clocks: the scanner's (µs since power-up, a wrapping u32),
//! the arm controller's (seconds since its start) and the host's (receive times).
//!
//! - [`Unwrap32`], [`Counter16`]: wrap-around of device clocks and telegram counters,
//!   with lost, repeated and reordered telegrams told apart;
//! - [`fit_clock`]: host time as an affine function of a device clock, fitted to the
//!   *lower envelope* of receive − device times (transport only ever delays, so the
//!   fastest telegrams bound the true offset; SICK's driver does the same with its
//!   "software PLL"), with residuals and an uncertainty;
//! - [`PoseTrack`]: arm samples on the host clock, interpolated per ray (lerp + slerp
//!   between the two neighbouring samples, never beyond one sample period);
//! - [`OnlineSync`]: both fits on a sliding window and scans released with their
//!   first- and last-ray poses as the arm's samples cover them (live use, bounded).
//!
//! Must not: read clocks or sockets (the caller passes every time stamp), or move
//! points (per-ray projection is `scan::transform_rays`).

mod clock;
mod online;
mod track;

pub use clock::{fit_clock, ClockFit, Counter16, CounterStep, Unwrap32};
pub use online::{OnlineConfig, OnlineSync, ReadyScan};
pub use track::PoseTrack;
