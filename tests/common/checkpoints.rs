//! Runs of the library to checkpoint times, and an ensemble of seeds run on threads: the shape
//! of the paired comparisons of a fast path against the faithful one (`tests/hard_sphere.rs`,
//! `tests/implicit_pairs.rs`, `tests/inertial.rs`).

use coreshell_view::analysis::Metrics;
use coreshell_view::model::Parameters;
use coreshell_view::simulation::Simulation;

/// Steps `sim` to each checkpoint time in turn (the adaptive paths' steps end at it), calls `at`
/// there and returns the metrics at every checkpoint.
pub fn metrics_at_checkpoints(
    sim: &mut Simulation,
    checkpoints: &[f64],
    mut at: impl FnMut(&Simulation),
) -> Vec<Metrics> {
    let mut out = Vec::new();
    for &t in checkpoints {
        sim.set_horizon_s(t);
        while sim.time_s() + 0.5 * sim.dt_s() < t && sim.time_s() < t {
            sim.step().expect("stable");
        }
        at(sim);
        out.push(sim.analyse().metrics);
    }
    out
}

/// The metrics at each checkpoint of a run of `params` from its random start.
pub fn metrics_at(params: Parameters, checkpoints: &[f64]) -> Vec<Metrics> {
    let mut sim = Simulation::new(params, None).expect("set up");
    metrics_at_checkpoints(&mut sim, checkpoints, |_| {})
}

/// `run(seed)` for every seed, each on its own thread, in the order of `seeds`.
pub fn on_threads<T: Send>(seeds: &[u64], run: impl Fn(u64) -> T + Sync) -> Vec<T> {
    std::thread::scope(|s| {
        let handles: Vec<_> = seeds
            .iter()
            .map(|&seed| {
                let run = &run;
                s.spawn(move || run(seed))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}
