//! coreshell-view: parse the command line, load the preset, start the simulation and logger
//! threads, join them, and map the outcome to an exit code:
//! 0 done, 2 bad input (nothing written), 3 numerical blow-up (rows so far kept),
//! 130 / 143 stopped by SIGINT / SIGTERM (recording and CSV complete).

use clap::Parser;
use coreshell_view::bench::BenchCommand;
use coreshell_view::bench::work_precision::{self, WorkPrecisionError};
use coreshell_view::cli::{Cli, Command};
use coreshell_view::presets::{self, InputError, Preset, keys};
use coreshell_view::run::{self, RunConfig, RunEnd};
use coreshell_view::simulation::Simulation;
use coreshell_view::viewer;
use coreshell_view::viewer::frame::RunInfo;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;

/// Exit code for bad input.
const EXIT_INPUT: u8 = 2;
/// Exit code for a numerical blow-up.
const EXIT_BLOWUP: u8 = 3;

fn main() -> ExitCode {
    let cli = Cli::parse();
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
    if cli.list_presets {
        print!("{}", list_presets());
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
    if let Some(path) = &cli.metrics {
        if let Err(e) = check_output_path(path) {
            return input_error(e);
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
    let mut sim = match Simulation::new(preset.params.clone(), preset.initial_positions_dp.as_deref()) {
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
        if let Err(e) = signal_hook::flag::register_usize(sig, Arc::clone(&stop_signal), sig as usize) {
            eprintln!("warning: cannot install the handler for signal {sig}: {e}");
        }
    }

    let frame_interval_s = cli
        .viewer
        .frame_every
        .or((preset.params.frame_interval_s > 0.0).then_some(preset.params.frame_interval_s))
        .unwrap_or_else(|| run::default_frame_interval_s(sim.params().duration_s));
    let info = run_info(&preset, &sim);
    let (frames, logger) = if plan.is_headless() {
        (None, None)
    } else {
        let (tx, rx) = viewer::channel::frame_channel(64);
        match viewer::logger::spawn_logger_with_drops(plan.clone(), info, rx, tx.dropped_counter()) {
            Ok(handle) => (Some(tx), Some(handle)),
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(EXIT_INPUT);
            }
        }
    };
    if !cli.quiet {
        eprintln!(
            "{} ({}): N = {}, box {:.4e} m, dt = {:.3e} s, {}; {}",
            preset.name,
            preset.description,
            sim.state().len(),
            sim.periodic_box().length_m,
            sim.dt_s(),
            sim.params().integrator.name(),
            plan.describe()
        );
    }
    let config = RunConfig {
        schedule: preset.schedule.clone(),
        metrics_path: cli.metrics.clone(),
        frames,
        frame_interval_s,
        progress: !cli.quiet,
        stop_signal: Arc::clone(&stop_signal),
    };
    let sim_thread = std::thread::Builder::new()
        .name("simulation".into())
        .spawn(move || {
            let summary = run::run(&mut sim, config);
            (sim, summary)
        })
        .expect("spawn the simulation thread");
    let (sim, summary) = sim_thread.join().expect("simulation thread panicked");
    // The sender was dropped with the config: the logger drains, flushes and finalises the file.
    if let Some(handle) = logger {
        match handle.join() {
            Ok(report) => {
                for e in &report.errors {
                    eprintln!("viewer: {e}");
                }
            }
            Err(_) => eprintln!("viewer: the logger thread panicked"),
        }
    }
    let summary = match summary {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: writing {}: {e}", cli.metrics.as_ref().map_or("output".into(), |p| p.display().to_string()));
            return ExitCode::from(EXIT_INPUT);
        }
    };
    if !cli.quiet {
        eprintln!("{}", summary.report(&sim));
    }
    match &summary.end {
        RunEnd::Completed => ExitCode::SUCCESS,
        RunEnd::Signal(s) => ExitCode::from(128u8.saturating_add(*s as u8)),
        RunEnd::BlowUp(b) => {
            eprintln!("error: {b}");
            ExitCode::from(EXIT_BLOWUP)
        }
    }
}

fn load_preset(cli: &Cli) -> Result<Preset, InputError> {
    let mut preset = presets::load(&cli.preset)?;
    for (option, a) in cli.assignments() {
        presets::apply_assignment(&mut preset, &a, option)?;
    }
    Ok(preset)
}

fn input_error(e: InputError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(EXIT_INPUT)
}

fn check_output_path(path: &std::path::Path) -> Result<(), InputError> {
    let shown = path.display().to_string();
    if path.is_dir() {
        return Err(InputError::new(shown, "is a directory; --metrics needs a file path"));
    }
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
    if !parent.is_dir() {
        return Err(InputError::new(shown, format!("the directory {} does not exist", parent.display())));
    }
    Ok(())
}

fn list_presets() -> String {
    let mut out = format!("{:<16} {:>8} {:>8} {:>6} {:>14}  {}\n", "name", "d_p_um", "d_c_um", "RST", "sigma_mC_m2", "description");
    let mut shipped = presets::shipped();
    // Paper cases by core, then particle diameter, then charge; demos last.
    shipped.sort_by(|a, b| {
        let key = |p: &Preset| (p.case.is_none(), p.params.core_diameter_m, p.params.particle_diameter_m, p.params.surface_charge_c_per_m2);
        key(a).partial_cmp(&key(b)).unwrap_or(std::cmp::Ordering::Equal).then_with(|| a.name.cmp(&b.name))
    });
    for p in shipped {
        let q = &p.params;
        out.push_str(&format!(
            "{:<16} {:>8.2} {:>8.2} {:>6.3} {:>14.2}  {}\n",
            p.name,
            q.particle_diameter_m * 1e6,
            q.core_diameter_m * 1e6,
            q.relative_shell_thickness(),
            q.surface_charge_c_per_m2 * 1e3,
            p.description
        ));
    }
    out
}

fn run_info(preset: &Preset, sim: &Simulation) -> RunInfo {
    RunInfo {
        label: preset.case.clone().unwrap_or_else(|| preset.name.clone()),
        n_particles: sim.state().len(),
        box_length_m: sim.periodic_box().length_m,
        particle_radius_m: sim.species().radius_m,
        core_radius_m: sim.species().core_radius_m,
        field_direction: [0.0, 0.0, 1.0],
        parameters_text: format!("# preset {} ({})\n{}", preset.name, preset.source, keys::describe(sim.params())),
        dt_s: sim.dt_s(),
    }
}

