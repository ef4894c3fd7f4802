//! Criterion benches: neighbour rebuild, force pass and a full step per preset, and the cost per
//! particle-step as N grows from 500 to 50,000 at the paper's volume fraction, with either
//! dipole far sum; the logger's chain tracking per frame; and a fork-join of the simulation's
//! workers.
//!
//! `cargo bench --bench engine` (all), `cargo bench --bench engine -- scaling` (one group).
//! Speed targets live here and in `coreshell-view bench work-precision`, never in timed tests.

use coreshell_view::forces::{FarFieldCache, ForceField};
use coreshell_view::model::{Parameters, Species};
use coreshell_view::neighbours::NeighbourList;
use coreshell_view::presets;
use coreshell_view::simulation::Simulation;
use coreshell_view::viewer::ChainTracker;
use coreshell_view::workers::Workers;
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec3;
use std::hint::black_box;
use std::time::Duration;

/// A simulation of a shipped preset, advanced a little so that contacts and chains exist where
/// the preset makes them.
fn warmed(preset: &str, sets: &[&str], warm_steps: usize) -> Simulation {
    let mut p = presets::load(preset).expect("shipped preset");
    for s in sets {
        presets::apply_set(&mut p, s).expect("valid assignment");
    }
    let mut sim = Simulation::new(p.params, p.initial_positions_dp.as_deref()).expect("placement");
    for _ in 0..warm_steps {
        sim.step().expect("stable");
    }
    sim
}

const PRESETS: [&str; 4] = ["06-C05", "chain-formation", "06-C05-sigma15", "40-C40"];

/// The faithful path (BAOAB), whatever the scene default picks.
const FAITHFUL: &str = "integrator=langevin";

fn neighbour_rebuild(c: &mut Criterion) {
    let mut g = c.benchmark_group("neighbour_rebuild");
    for name in PRESETS {
        let sim = warmed(name, &[FAITHFUL], 0);
        for threads in [1, 2] {
            let mut list =
                NeighbourList::new(sim.neighbours().cutoff_m(), sim.neighbours().skin_m())
                    .with_workers(Workers::new(threads));
            g.bench_function(format!("{name}/{threads}-threads"), |b| {
                b.iter(|| list.rebuild(black_box(&sim.state().position_m), sim.periodic_box()))
            });
        }
    }
    g.finish();
}

fn force_pass(c: &mut Criterion) {
    let mut g = c.benchmark_group("force_pass");
    for name in PRESETS {
        // The faithful force pass (the adaptive paths take contact and EDL out of it).
        let sim = warmed(name, &[FAITHFUL], 0);
        for (label, far_every) in [("direct", 1u32), ("far-every-100", 100)] {
            let params = Parameters {
                dipole_far_every_steps: far_every,
                ..sim.params().clone()
            };
            let field = ForceField::new(&params, &Species::from_parameters(&params));
            let mut list = NeighbourList::new(field.short_range_m(), sim.neighbours().skin_m());
            list.rebuild(&sim.state().position_m, sim.periodic_box());
            let mut far = FarFieldCache::default();
            let mut out = vec![DVec3::ZERO; sim.state().len()];
            g.bench_function(BenchmarkId::new(name, label), |b| {
                b.iter(|| {
                    field.compute(
                        black_box(&sim.state().position_m),
                        sim.periodic_box(),
                        &list,
                        &mut far,
                        &mut out,
                    )
                })
            });
        }
    }
    g.finish();
}

fn full_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("full_step_x100");
    g.sample_size(20);
    for name in PRESETS {
        // The scene default (`auto`: hard spheres for 06-C05 and chain-formation, the implicit
        // pair law for 06-C05-sigma15, BAOAB for the inertial 40-C40), the faithful path and
        // the reference.
        for (label, sets) in [
            ("default", &["integrator=auto"][..]),
            ("faithful", &[FAITHFUL, "dipole_far_every_steps=100"][..]),
            ("accurate", &[FAITHFUL, "dipole_far_every_steps=1"][..]),
        ] {
            let mut sim = warmed(name, sets, 1000);
            g.throughput(Throughput::Elements(100));
            g.bench_function(BenchmarkId::new(name, label), |b| {
                b.iter(|| {
                    for _ in 0..100 {
                        sim.step().expect("stable");
                    }
                })
            });
        }
    }
    g.finish();
}

fn scaling(c: &mut Criterion) {
    let mut g = c.benchmark_group("scaling_particle_steps");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(20));
    // The far sum of each N: the O(N^2) minimum image and the O(N log N) particle-mesh Ewald
    // (the default picks Ewald from 2000 particles on).
    for far_sum in ["minimum-image", "ewald"] {
        for n in [500usize, 5_000, 50_000] {
            let sets = [
                format!("n_particles={n}"),
                format!("dipole_far_sum={far_sum}"),
            ];
            // The faithful path's fixed step, so every N does the same work per step.
            let mut sim = warmed("06-C05", &[&sets[0], &sets[1], FAITHFUL], 0);
            // One iteration is one full multiple-time-stepping cycle (100 steps).
            g.throughput(Throughput::Elements(100 * n as u64));
            g.bench_function(BenchmarkId::new(far_sum, n), |b| {
                b.iter(|| {
                    for _ in 0..100 {
                        sim.step().expect("stable");
                    }
                })
            });
        }
    }
    g.finish();
}

/// The cluster labels of `n` particles in chains of 2 to 12 consecutive particles (every
/// seventh particle a singlet); `shift` moves the chain boundaries, so that consecutive frames
/// of different shifts split, merge, form and dissolve chains.
fn chain_labels(n: usize, shift: usize) -> Vec<Option<u32>> {
    let mut labels = vec![None; n];
    let (mut start, mut label) = (shift, 0u32);
    while start < n {
        let len = 2 + (label as usize * 5 + shift) % 11;
        for slot in labels.iter_mut().skip(start).take(len) {
            *slot = Some(label);
        }
        start += len + usize::from(label % 7 == 0);
        label += 1;
    }
    labels
}

/// What the logger thread spends per frame on chain identities (the stable colours and the
/// chain events), for 500 and 50,000 particles, alternating two frames that differ at every
/// chain boundary.
fn chain_tracking(c: &mut Criterion) {
    let mut g = c.benchmark_group("chain_tracking");
    for n in [500usize, 50_000] {
        let frames = [chain_labels(n, 0), chain_labels(n, 3)];
        let mut tracker = ChainTracker::new();
        g.throughput(Throughput::Elements(2 * n as u64));
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter(|| {
                for frame in &frames {
                    black_box(tracker.update(frame));
                }
            })
        });
    }
    g.finish();
}

/// A chain of `n` dependent multiply-adds (a few microseconds of work that cannot be split).
fn dependent_work(n: usize) -> f64 {
    let mut x = black_box(1.0f64);
    for _ in 0..n {
        x = x.mul_add(black_box(0.999_999), 1e-9);
    }
    x
}

/// What one fork-join of the simulation's workers costs: two empty halves, and two halves of a
/// few microseconds each on two threads against the same halves in turn on one (the join's
/// overhead is the two-thread time less half the serial one). A step of the fast path makes
/// two such joins (the force pass and the load solve).
fn fork_join(c: &mut Criterion) {
    let mut g = c.benchmark_group("fork_join");
    let pooled = Workers::new(2);
    let serial = Workers::serial();
    g.bench_function("empty/2-threads", |b| {
        b.iter(|| pooled.join(|| black_box(()), || black_box(())))
    });
    for (name, workers) in [("2-threads", &pooled), ("serial", &serial)] {
        g.bench_function(format!("halves-of-2000-madds/{name}"), |b| {
            b.iter(|| {
                workers.join(
                    || {
                        black_box(dependent_work(2000));
                    },
                    || {
                        black_box(dependent_work(2000));
                    },
                )
            })
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    neighbour_rebuild,
    force_pass,
    full_step,
    scaling,
    chain_tracking,
    fork_join
);
criterion_main!(benches);
