//! Output at the edge: the loop emits one record per control tick into a [`Sink`]; sinks stream
//! CSV and the summary's statistics, keep the run in memory, or discard it.
//!
//! Layer 9: owns the telemetry channels and columns, the sinks, the CSV writer, the run
//! statistics and `summary.json`; it may import the layers below it (error through scene) and
//! uses [`crate::control`] and [`crate::estimation`] for the channels' names and
//! [`crate::numerics`] for the statistics. It knows no simulation.

mod channel;
mod files;
mod sink;
pub mod stats;
mod summary;
mod writer;
pub mod xml;

pub use channel::{Channel, Columns, CylinderSignal, Quantity};
pub use files::{CsvSink, StatsSink};
pub use sink::{NullSink, Recording, Sink};
pub use stats::{e_c_of, RunStats, StatsPlan};
pub use summary::{
    ComplianceSummary, ControllerSummary, EstimateSummary, FaultSummary, JointSummary,
    SegmentSummary, Summary, MAX_ESTIMATE_LAG_S,
};
pub use writer::{CsvWriter, FLUSH_EVERY};
