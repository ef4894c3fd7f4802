//! coreshell-view: parse the command line, load the preset, start the simulation and logger
//! threads, join them, and map the outcome to an exit code:
//! 0 done, 2 bad input (nothing written), 3 numerical blow-up (rows so far kept),
//! 130 / 143 stopped by SIGINT / SIGTERM, or 130 by the live controls' quit key or Ctrl-C
//! (recording and CSV complete).
//!
//! The live controls are on when a presenter is at the terminal (standard input and standard
//! error are the terminal, not a background job) or with `--controls-from`; the session restores
//! the terminal before anything below prints.

use clap::Parser;
use coreshell_view::bench::work_precision::{self, WorkPrecisionError};
use coreshell_view::bench::{BenchCommand, save_cost, stress};
use coreshell_view::cli::{Cli, Command};
use coreshell_view::controls;
use coreshell_view::model::IntegratorKind;
use coreshell_view::presets::{self, InputError, Preset, keys};
use coreshell_view::run::RunEnd;
use coreshell_view::session::{SessionOptions, SessionOutcome, run_session_with_controls};
use coreshell_view::simulation::Simulation;
use coreshell_view::sweep::{self, SweepError};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;

/// Exit code for bad input.
const EXIT_INPUT: u8 = 2;
/// Exit code for a numerical blow-up.
const EXIT_BLOWUP: u8 = 3;
/// Exit code for the quit key: the same as for SIGINT.
const EXIT_QUIT: u8 = 130;

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(Command::Bench(BenchCommand::SaveCost(args))) = &cli.command {
        return match save_cost::run(args) {
            Ok(report) => {
                print!("{report}");
                ExitCode::SUCCESS
            }
            Err(e) => input_error(e),
        };
    }
    if let Some(Command::Bench(BenchCommand::Stress(args))) = &cli.command {
        return match stress::run(args) {
            Ok(outcome) if args.list => {
                print!("{}", outcome.summary);
                ExitCode::SUCCESS
            }
            Ok(outcome) => {
                eprint!("{}", outcome.summary);
                ExitCode::from(if outcome.clean { 0 } else { 1 })
            }
            Err(e) => input_error(e),
        };
    }
    if let Some(Command::Bench(BenchCommand::WorkPrecision(args))) = &cli.command {
        return match work_precision::run(args) {
            Ok(report) => {
                print!("{report}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(match e {
                    WorkPrecisionError::BlowUp(_) => EXIT_BLOWUP,
                    _ => EXIT_INPUT,
                })
            }
        };
    }
    if let Some(Command::Sweep(args)) = &cli.command {
        return sweep_exit(sweep::run(args));
    }
    if let Some(Command::Report(args)) = &cli.command {
        return sweep_exit(sweep::report::run(args));
    }
    if cli.list_presets {
        print!("{}", presets::listing::list_presets());
        return ExitCode::SUCCESS;
    }
    let preset = match load_preset(&cli) {
        Ok(p) => p,
        Err(e) => return input_error(e),
    };
    if cli.list_params {
        print!("{}", keys::describe(&preset.params));
        return ExitCode::SUCCESS;
    }
    if let Err(e) = coreshell_view::output::preflight::check_run(&cli) {
        return input_error(e);
    }
    if let Some(path) = cli
        .controls_from
        .as_deref()
        .filter(|p| p.as_os_str() != "-")
    {
        // Only checked here: a FIFO is opened by the input thread, which may wait for a writer.
        if !path.exists() {
            return input_error(InputError::new(
                path.display().to_string(),
                "--controls-from: no such file or FIFO",
            ));
        }
    }
    let plan = match cli.viewer.sink_plan() {
        Ok(plan) => plan,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_INPUT);
        }
    };
    if let Some(notice) = &plan.notice {
        eprintln!("{notice}");
    }
    let mut sim = match Simulation::new(
        preset.params.clone(),
        preset.initial_positions_dp.as_deref(),
    ) {
        Ok(sim) => sim,
        Err(e) => return input_error(InputError::new(&preset.source, e.to_string())),
    };

    if let Some(steps) = cli.steps {
        let duration_s = steps as f64 * sim.dt_s();
        sim.change_parameters(|p| {
            p.duration_s = duration_s;
            p.sample_interval_s = p.sample_interval_s.min(duration_s);
        });
    }

    let stop_signal = Arc::new(AtomicUsize::new(0));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // The handler only stores the signal number; the simulation thread reads it every step.
        if let Err(e) =
            signal_hook::flag::register_usize(sig, Arc::clone(&stop_signal), sig as usize)
        {
            eprintln!("warning: cannot install the handler for signal {sig}: {e}");
        }
    }

    if !cli.quiet {
        eprintln!(
            "{}: N = {}, box {:.4e} m, dt = {:.3e} s, {}; {}",
            preset.title(),
            sim.state().len(),
            sim.periodic_box().length_m,
            sim.dt_s(),
            sim.params().integrator_in_use().name(),
            plan.describe()
        );
    }
    let options = SessionOptions {
        metrics_path: cli.metrics.clone(),
        frame_every_s: cli.viewer.frame_every,
        progress: !cli.quiet,
        stop_signal: Arc::clone(&stop_signal),
    };
    let controls = controls::input::choose(cli.controls_from.as_deref(), cli.no_controls);
    let SessionOutcome {
        sim,
        summary,
        logger,
    } = match run_session_with_controls(&preset, sim, &plan, options, controls) {
        Ok(outcome) => outcome,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_INPUT);
        }
    };
    for e in logger.iter().flat_map(|r| &r.errors) {
        eprintln!("viewer: {e}");
    }
    let summary = match summary {
        Ok(s) => s,
        Err(e) => {
            eprintln!(
                "error: writing {}: {e}",
                cli.metrics
                    .as_ref()
                    .map_or("output".into(), |p| p.display().to_string())
            );
            return ExitCode::from(EXIT_INPUT);
        }
    };
    if !cli.quiet {
        eprintln!("{}", summary.report(&sim));
    }
    match &summary.end {
        RunEnd::Completed => ExitCode::SUCCESS,
        RunEnd::Signal(s) => ExitCode::from(128u8.saturating_add(*s as u8)),
        RunEnd::Quit => ExitCode::from(EXIT_QUIT),
        RunEnd::BlowUp(b) => {
            eprintln!("error: {b}");
            ExitCode::from(EXIT_BLOWUP)
        }
    }
}

fn sweep_exit(result: Result<String, SweepError>) -> ExitCode {
    match result {
        Ok(report) => {
            print!("{report}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(match e {
                SweepError::Input(_) => EXIT_INPUT,
                SweepError::BlowUp(_) => EXIT_BLOWUP,
                SweepError::Output(_) => EXIT_INPUT,
            })
        }
    }
}

fn load_preset(cli: &Cli) -> Result<Preset, InputError> {
    let mut preset = presets::load(&cli.preset)?;
    if let Some(d) = &cli.duration {
        presets::apply_duration(&mut preset, d, "--duration")?;
    }
    for (option, a) in cli.assignments() {
        presets::apply_assignment(&mut preset, &a, option)?;
    }
    if cli.fast {
        presets::apply_fast(&mut preset, "--fast")?;
    }
    if cli.steps.is_some() && preset.params.integrator == IntegratorKind::Auto {
        // A step count means the fixed step of the faithful path.
        presets::apply_assignment(&mut preset, "integrator=langevin", "--steps")?;
    }
    Ok(preset)
}

fn input_error(e: InputError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(EXIT_INPUT)
}
