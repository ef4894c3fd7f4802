//! Files the run writes besides the recording: the metrics CSV, and the checks every output path
//! passes before anything is created.

pub mod metrics_csv;
pub mod preflight;
