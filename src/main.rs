//! coreshell-view: parse the command line, load the preset, start the simulation and logger
//! threads, join them, and map the outcome to an exit code:
//! - 0: done;
//! - 2: bad input (nothing written), including a run that would take no step and a sample or
//!   frame interval finer than the time step;
//! - 3: numerical blow-up (rows so far kept);
//! - 4: an output could not be written (the message names the file and the error; every
//!   complete CSV row is kept, the summary still prints, and a recording cut short is never
//!   reported as complete); it wins over 0, 129, 130 and 143;
//! - 129 / 130 / 143: stopped by SIGHUP / SIGINT / SIGTERM, or 130 by the live controls' quit
//!   key or Ctrl-C (recording and CSV complete, summary printed).
//!
//! An existing `--save` or `--metrics` file is refused (2) without `--force`; with it, the new
//! file is written beside the old one and renamed over it only when the run ends with exit code
//! 0, 129, 130 or 143 ([`coreshell_view::output::replace`]).
//!
//! The live controls are on when a presenter is at the terminal (standard input and standard
//! error are the terminal, not a background job) or with `--controls-from`; the session restores
//! the terminal before anything below prints.

use clap::Parser;
use coreshell_view::bench::work_precision::{self, WorkPrecisionError};
use coreshell_view::bench::{BenchCommand, save_cost, stress};
use coreshell_view::checkpoint;
use coreshell_view::cli::{Cli, Command};
use coreshell_view::controls;
use coreshell_view::model::IntegratorKind;
use coreshell_view::output::replace::Replacement;
use coreshell_view::presets::{self, InputError, Preset, keys};
use coreshell_view::run::{RunEnd, RunError, WriteFailure};
use coreshell_view::session::{SessionOptions, SessionOutcome, run_session};
use coreshell_view::simulation::Simulation;
use coreshell_view::sweep::{self, SweepError};
use coreshell_view::viewer::SinkPlan;
use std::io::Write as _;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;

/// Exit code for bad input.
const EXIT_INPUT: u8 = 2;
/// Exit code for a numerical blow-up.
const EXIT_BLOWUP: u8 = 3;
/// Exit code for an output that could not be written.
const EXIT_WRITE: u8 = 4;
/// Exit code for the quit key: the same as for SIGINT.
const EXIT_QUIT: u8 = 130;
/// The signals that stop a run cleanly (summary, complete CSV, `.rrd` footer); the exit code is
/// 128 + the signal's number.
const STOP_SIGNALS: [i32; 3] = [
    signal_hook::consts::SIGHUP,
    signal_hook::consts::SIGINT,
    signal_hook::consts::SIGTERM,
];

fn main() -> ExitCode {
    let cli = Cli::parse();
    match &cli.command {
        Some(Command::Bench(BenchCommand::SaveCost(args))) => match save_cost::run(args) {
            Ok(report) => printed(&report),
            Err(e) => input_error(e),
        },
        Some(Command::Bench(BenchCommand::Stress(args))) => match stress::run(args) {
            Ok(outcome) if args.list => printed(&outcome.summary),
            Ok(outcome) => {
                say(&outcome.summary);
                ExitCode::from(outcome.exit_code())
            }
            Err(e) => input_error(e),
        },
        Some(Command::Bench(BenchCommand::WorkPrecision(args))) => {
            match work_precision::run(args) {
                Ok(report) => printed(&report),
                Err(e) => {
                    say(format!("error: {e}"));
                    ExitCode::from(match e {
                        WorkPrecisionError::BlowUp(_) => EXIT_BLOWUP,
                        _ => EXIT_INPUT,
                    })
                }
            }
        }
        Some(Command::Sweep(args)) => sweep_exit(sweep::run(args)),
        Some(Command::Report(args)) => sweep_exit(sweep::report::run(args)),
        None if cli.list_presets => printed(&presets::listing::list_presets()),
        None => simulate(&cli),
    }
}

/// The main command: one run of the preset, recorded as the viewer flags say.
fn simulate(cli: &Cli) -> ExitCode {
    let preset = match load_preset(cli) {
        Ok(p) => p,
        Err(e) => return input_error(e),
    };
    if cli.list_params {
        return printed(&keys::describe(&preset.params));
    }
    if let Err(e) = check_inputs(cli) {
        return input_error(e);
    }
    let plan = match cli.viewer.sink_plan() {
        Ok(plan) => plan,
        Err(e) => {
            say(format!("error: {e}"));
            return ExitCode::from(EXIT_INPUT);
        }
    };
    if let Some(notice) = &plan.notice {
        say(notice);
    }
    let mut sim = match set_up(cli, &preset) {
        Ok(sim) => sim,
        Err(e) => return input_error(e),
    };
    let checkpoints = match checkpoint::command::prepare(cli, &preset, &mut sim) {
        Ok(c) => c,
        Err(e) => return input_error(e),
    };
    let stop_signal = stop_on_signals();
    if !cli.quiet {
        say(banner(&preset, &sim, &plan));
        if let Some(notice) = &checkpoints.notice {
            say(notice);
        }
    }
    // With --force an existing file is written anew beside itself and replaced at the end.
    let replacements = Replacements {
        save: cli
            .viewer
            .save
            .as_deref()
            .filter(|_| cli.force)
            .and_then(Replacement::of),
        metrics: (cli.metrics.as_deref())
            .filter(|_| cli.force && cli.resume.is_none())
            .and_then(Replacement::of),
    };
    let options = SessionOptions {
        metrics_path: cli.metrics.clone(),
        frame_every_s: cli.viewer.frame_every,
        progress: !cli.quiet,
        stop_signal,
        controls: controls::input::choose(cli.controls_from.as_deref(), cli.no_controls),
        max_steps: cli.steps,
        checkpoints: checkpoints.plan,
        resume: checkpoints.resume,
        save_via: replacements.save.as_ref().map(|r| r.temp.clone()),
        metrics_via: replacements.metrics.as_ref().map(|r| r.temp.clone()),
    };
    let code = match run_session(&preset, sim, &plan, options) {
        Ok(outcome) => finish(cli, &plan, outcome),
        Err(e) => {
            say(format!("error: {e}"));
            EXIT_INPUT
        }
    };
    ExitCode::from(replacements.settle(code))
}

/// The existing files a `--force` run replaces ([`coreshell_view::output::replace`]).
struct Replacements {
    save: Option<Replacement>,
    metrics: Option<Replacement>,
}

impl Replacements {
    /// Puts the new outputs in place when the run ended with them whole (exit code 0 or a stop
    /// by a signal or the quit key), removes them when the run did not start (2), and otherwise
    /// keeps the old files and says where the new outputs are. Returns the exit code, which a
    /// failed rename makes [`EXIT_WRITE`].
    fn settle(&self, code: u8) -> u8 {
        let whole = code == 0 || code > 128;
        let mut code = code;
        for r in self.save.iter().chain(&self.metrics) {
            if code == EXIT_INPUT {
                r.discard();
            } else if whole {
                if let Err(e) = r.commit() {
                    say(format!(
                        "error: replacing {} with {}: {e}",
                        r.path.display(),
                        r.temp.display()
                    ));
                    code = EXIT_WRITE;
                }
            } else if let Some(new) = r.abandon() {
                say(format!(
                    "kept {} as it was (--force replaces it only when the run ends whole); this \
                     run's output is in {}",
                    r.path.display(),
                    new.display()
                ));
            }
        }
        code
    }
}

/// The simulation of the preset; with `--steps N` its duration is N of its steps.
fn set_up(cli: &Cli, preset: &Preset) -> Result<Simulation, InputError> {
    let mut sim = Simulation::new(
        preset.params.clone(),
        preset.initial_positions_dp.as_deref(),
    )
    .map_err(|e| InputError::new(&preset.source, e.to_string()))?;
    if let Some(steps) = cli.steps {
        let duration_s = steps as f64 * sim.dt_s();
        sim.change_parameters(|p| {
            p.duration_s = duration_s;
            p.sample_interval_s = p.sample_interval_s.min(duration_s);
        });
    }
    Ok(sim)
}

/// The stop flag, set to the signal's number by SIGHUP, SIGINT and SIGTERM; the simulation
/// thread reads it every step.
fn stop_on_signals() -> Arc<AtomicUsize> {
    let stop_signal = Arc::new(AtomicUsize::new(0));
    for sig in STOP_SIGNALS {
        if let Err(e) =
            signal_hook::flag::register_usize(sig, Arc::clone(&stop_signal), sig as usize)
        {
            say(format!(
                "warning: cannot install the handler for signal {sig}: {e}"
            ));
        }
    }
    stop_signal
}

/// The first line of a run: the preset, the scene, the step and where the recording goes. On
/// the adaptive paths the step is a cap: each step ends where the stepper's limits say.
fn banner(preset: &Preset, sim: &Simulation, plan: &SinkPlan) -> String {
    let integrator = sim.params().integrator_in_use();
    let step = if integrator.is_adaptive() {
        format!("adaptive dt <= {:.3e} s", sim.dt_s())
    } else {
        format!("dt = {:.3e} s", sim.dt_s())
    };
    format!(
        "{}: N = {}, box {:.4e} m, {step}, {}; {}",
        preset.title(),
        sim.state().len(),
        sim.periodic_box().length_m,
        integrator.name(),
        plan.describe()
    )
}

/// Reports the run (logger problems, the summary, the error that ended it) and maps how it
/// ended to the exit code.
fn finish(cli: &Cli, plan: &SinkPlan, outcome: SessionOutcome) -> u8 {
    let SessionOutcome {
        sim,
        summary,
        logger,
    } = outcome;
    for e in logger.iter().flat_map(|r| &r.errors) {
        say(format!("viewer: {e}"));
    }
    let incomplete = logger
        .and_then(|r| r.incomplete_recording)
        .map(|reason| WriteFailure {
            path: plan.save.clone().unwrap_or_default(),
            error: reason,
        });
    let mut summary = match summary {
        Ok(s) => s,
        Err(e) => {
            say(format!("error: {e}"));
            if let Some(failure) = &incomplete {
                say(format!("error: {failure}"));
            }
            return match e {
                RunError::CreateMetrics(_) => EXIT_WRITE,
                _ => EXIT_INPUT,
            };
        }
    };
    if let (Some(failure), RunEnd::Completed) = (&incomplete, &summary.end) {
        // The run simulated everything, but its recording is not whole: not "completed".
        summary.end = RunEnd::WriteFailed(failure.clone());
    }
    if !cli.quiet {
        say(summary.report(&sim));
    }
    if let Some(failure) = &incomplete {
        say(format!("error: {failure}"));
    }
    let code = match &summary.end {
        RunEnd::Completed => 0,
        RunEnd::Signal(s) => 128u8.saturating_add(*s as u8),
        RunEnd::Quit => EXIT_QUIT,
        RunEnd::BlowUp(b) => {
            say(format!("error: {b}"));
            return EXIT_BLOWUP;
        }
        RunEnd::WriteFailed(f) => {
            if incomplete.as_ref() != Some(f) {
                say(format!("error: {f}"));
            }
            return EXIT_WRITE;
        }
    };
    if incomplete.is_some() {
        EXIT_WRITE
    } else {
        code
    }
}

/// Prints a report to standard output.
fn printed(text: &str) -> ExitCode {
    print!("{text}");
    ExitCode::SUCCESS
}

/// A line on standard error; a terminal that is gone (SIGHUP) loses it rather than panicking.
fn say(text: impl std::fmt::Display) {
    let _ = writeln!(std::io::stderr(), "{text}");
}

/// The checks of the command line's files before anything is created.
fn check_inputs(cli: &Cli) -> Result<(), InputError> {
    coreshell_view::output::preflight::check_run(cli)?;
    if let Some(path) = cli
        .controls_from
        .as_deref()
        .filter(|p| p.as_os_str() != "-")
    {
        // Only checked here: a FIFO is opened by the input thread, which may wait for a writer.
        if !path.exists() {
            return Err(InputError::new(
                path.display().to_string(),
                "--controls-from: no such file or FIFO",
            ));
        }
    }
    Ok(())
}

/// Prints a sweep's or a report's outcome and maps its error to the exit code.
fn sweep_exit(result: Result<String, SweepError>) -> ExitCode {
    match result {
        Ok(report) => printed(&report),
        Err(e) => {
            say(format!("error: {e}"));
            ExitCode::from(match e {
                SweepError::Input(_) => EXIT_INPUT,
                SweepError::BlowUp(_) => EXIT_BLOWUP,
                SweepError::Output(_) => EXIT_WRITE,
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
    say(format!("error: {e}"));
    ExitCode::from(EXIT_INPUT)
}
