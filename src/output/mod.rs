//! Files the run writes besides the recording: the metrics CSV, the checks every output path
//! passes before anything is created, and the rule that an existing file is replaced only with
//! `--force` and only once the run ends whole ([`replace`]).

pub mod metrics_csv;
pub mod preflight;
pub mod replace;
