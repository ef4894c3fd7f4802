//! Benchmarks a user runs from the command line: `coreshell-view bench work-precision`,
//! `bench save-cost` and the robustness rows of `bench stress`.
//!
//! Speed is never reported without its error: every configuration is run on the same seeds as
//! a reference configuration and its metric trajectories are compared with the reference
//! ensemble ([`comparison`]). Results go to a table and CSV ([`report_table`]) and a figure
//! ([`figure`]), which can be redrawn from the CSV alone.

pub mod comparison;
pub mod configs;
pub mod cpu_clock;
pub mod ensemble;
pub mod figure;
pub mod report_table;
pub mod run_store;
pub mod run_store_args;
pub mod save_cost;
pub mod stress;
mod stress_rows;
mod stress_stop;
pub mod work_precision;

/// `bench` subcommands.
#[derive(clap::Subcommand, Debug, Clone)]
pub enum BenchCommand {
    /// Run time against error for configurations of one preset, on several seeds.
    WorkPrecision(Box<work_precision::WorkPrecisionArgs>),
    /// Wall time of a run with --save against the same run headless.
    SaveCost(save_cost::SaveCostArgs),
    /// The robustness rows (oversized steps, strong double layers, dense and large systems,
    /// particles on the boundary, every integrator on every preset), written to
    /// docs/robustness.md.
    Stress(stress::StressArgs),
}
