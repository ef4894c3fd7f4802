//! Files the run writes besides the recording: the metrics CSV.

pub mod metrics_csv;
