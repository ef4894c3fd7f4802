//! The inertial fast path (`inertial-hard-sphere`, `inertial-implicit`): the two-body approach
//! of a 40-C40 pair against an accurate solution of the same inertial equation, the collision
//! against the faithful path, the thermal statistics of a bonded pair against the Boltzmann
//! weight, and the paper's contact metrics on a small scene against the faithful and the
//! overdamped paths (`docs/model.md` §12, `docs/speed-and-accuracy.md`, "The inertial path").

mod common;

use common::boltzmann::overlap_probability;
use common::checkpoints::{metrics_at, on_threads};
use common::pair_40;
use coreshell_view::analysis::Metrics;
use coreshell_view::model::{IntegratorKind, PairConstants, Parameters, Species};
use coreshell_view::simulation::Simulation;
use glam::DVec3;

/// The relative coordinate of a head-to-tail pair released at rest at `r0` (m):
/// `r'' = -r'/tau - 2 F_ht (d/r)^4 / m`, by RK4 at a step of `tau / 20000` until `r = d`;
/// returns the time of contact and the approach speed there.
fn rk4_contact(r0: f64, d: f64, tau: f64, f_ht: f64, mass: f64) -> (f64, f64) {
    let accel = |r: f64, v: f64| -v / tau - 2.0 * f_ht * (d / r).powi(4) / mass;
    let h = tau / 20000.0;
    let (mut t, mut r, mut v) = (0.0, r0, 0.0f64);
    loop {
        let (k1r, k1v) = (v, accel(r, v));
        let (k2r, k2v) = (
            v + 0.5 * h * k1v,
            accel(r + 0.5 * h * k1r, v + 0.5 * h * k1v),
        );
        let (k3r, k3v) = (
            v + 0.5 * h * k2v,
            accel(r + 0.5 * h * k2r, v + 0.5 * h * k2v),
        );
        let (k4r, k4v) = (v + h * k3v, accel(r + h * k3r, v + h * k3v));
        let r1 = r + h / 6.0 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r);
        let v1 = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if r1 <= d {
            // Linear interpolation within the last step.
            let s = (r - d) / (r - r1);
            return (t + s * h, v + s * (v1 - v));
        }
        (t, r, v) = (t + h, r1, v1);
    }
}

/// Steps `sim` until its pair first touches (centre distance at most `d (1 + 1e-9)`); returns the
/// time and the relative normal speed at the start of that step (the approach speed).
fn first_contact(sim: &mut Simulation) -> (f64, f64) {
    let d = sim.params().particle_diameter_m;
    for _ in 0..10_000_000 {
        let before = sim.time_s();
        let gap_before = common::pair_gap_m(sim);
        let u_before = (sim.state().velocity_m_per_s[1] - sim.state().velocity_m_per_s[0]).z;
        sim.step().expect("stable");
        let gap = common::pair_gap_m(sim);
        if gap < 1e-9 * d {
            let dt = sim.time_s() - before;
            // Where the step crossed contact (the fast path lands on it exactly).
            let s = if gap_before > gap {
                gap_before / (gap_before - gap)
            } else {
                1.0
            };
            return (before + s.min(1.0) * dt, u_before);
        }
    }
    panic!("no contact");
}

#[test]
fn two_body_approach_with_inertia_matches_the_inertial_ode() {
    let params = pair_40(IntegratorKind::InertialHardSphere, false);
    let s = Species::from_parameters(&params);
    let c = PairConstants::new(&params, &s);
    let d = c.contact_distance_m;
    let (exact, speed) = rk4_contact(
        2.0 * d,
        d,
        s.momentum_time_s(),
        c.head_to_tail_contact_force_n(),
        s.mass_kg,
    );
    let start = [DVec3::ZERO, DVec3::new(0.0, 0.0, 2.0)];
    let time_with = |p: Parameters| first_contact(&mut Simulation::new(p, Some(&start)).unwrap()).0;
    let error = |p: Parameters| time_with(p) / exact - 1.0;
    let fast = error(params.clone());
    let half_drift = error(Parameters {
        hard_sphere_max_drift_dp: 0.005,
        ..params.clone()
    });
    let faithful = error(pair_40(IntegratorKind::Langevin, false));
    let overdamped = error(pair_40(IntegratorKind::HardSphere, false));
    eprintln!(
        "contact after {exact:.4e} s at {speed:.3} m/s (RK4); inertial fast path {fast:+.4} \
         (half the drift limit {half_drift:+.4}), faithful {faithful:+.4}, overdamped {overdamped:+.4}"
    );
    // The held force of a step makes the fast path first order in the drift limit: 1.4 % late
    // at the default 0.01 d_p. The overdamped law, which this case's inertia leaves, is far
    // off (the test can tell inertia from none).
    assert!(fast.abs() < 0.02, "inertial fast path {fast}");
    let ratio = fast / half_drift;
    assert!(
        (1.6..2.6).contains(&ratio),
        "first order: error ratio {ratio}"
    );
    assert!(faithful.abs() < 0.005, "faithful {faithful}");
    assert!(overdamped.abs() > 0.1, "overdamped {overdamped}");
}

/// A straight head-to-tail chain of four 40-C40 particles at contact, Brownian off: the pull
/// presses every particle into its contacts and the loads balance it, so the chain stays at
/// rest and the step grows. (With the loads taken as impulses at the start of a step, each
/// pressed particle kept a speed of about `(h / 2) F / gamma` into its contact, which set the
/// step through the drift limit: bundled chains of 40-C40 held the step near 4.5e-7 s.)
#[test]
fn a_chain_pressed_together_stays_at_rest_and_its_step_grows() {
    let params = Parameters {
        n_particles: 4,
        ..pair_40(IntegratorKind::InertialHardSphere, false)
    };
    let start: Vec<DVec3> = (0..4).map(|k| DVec3::new(0.0, 0.0, k as f64)).collect();
    let mut sim = Simulation::new(params, Some(&start)).unwrap();
    let s = Species::from_parameters(sim.params());
    let c = PairConstants::new(sim.params(), &s);
    let pull_speed = c.head_to_tail_contact_force_n() / s.friction_kg_per_s;
    let mut fastest = 0.0f64;
    let mut last_dt = 0.0;
    for k in 0..300 {
        let before = sim.time_s();
        sim.step().expect("stable");
        last_dt = sim.time_s() - before;
        if k >= 20 {
            let v = sim
                .state()
                .velocity_m_per_s
                .iter()
                .map(|v| v.length())
                .fold(0.0, f64::max);
            fastest = fastest.max(v);
        }
    }
    eprintln!(
        "chain of 4: fastest speed after 20 steps {fastest:.3e} m/s (F_ht / gamma {pull_speed:.3} \
         m/s), last step {last_dt:.3e} s (momentum time {:.3e} s)",
        s.momentum_time_s()
    );
    assert!(fastest < 1e-4 * pull_speed, "fastest {fastest} m/s");
    assert!(
        last_dt > 10.0 * s.momentum_time_s(),
        "last step {last_dt} s"
    );
}

/// The head-on collision of a 40-C40 pair released at `r0_dp` (Brownian off) on `integrator`:
/// the approach speed at first contact, the restitution of the first bounce (separation speed
/// over approach speed), how far the pair separates after it (m) and the time from which it
/// stays at contact (within `1e-3 d` for 10 tau), s.
fn bounce(integrator: IntegratorKind, r0_dp: f64) -> (f64, f64, f64, f64) {
    let params = pair_40(integrator, false);
    let s = Species::from_parameters(&params);
    let start = [DVec3::ZERO, DVec3::new(0.0, 0.0, r0_dp)];
    let mut sim = Simulation::new(params, Some(&start)).unwrap();
    let d = sim.params().particle_diameter_m;
    let relative = |sim: &Simulation| {
        let v = sim.state().velocity_m_per_s[1] - sim.state().velocity_m_per_s[0];
        v.z
    };
    let (_, approach) = first_contact(&mut sim);
    let touching = 1e-9 * d;
    let mut inside = true;
    let mut separation = None;
    let mut max_gap: f64 = 0.0;
    let mut settled_since = None;
    let tau = s.momentum_time_s();
    while sim.time_s() < 200.0 * tau {
        sim.step().unwrap();
        let gap = common::pair_gap_m(&sim);
        if inside && gap > touching {
            inside = false;
            separation.get_or_insert(relative(&sim));
        }
        if gap < touching {
            inside = true;
        }
        if separation.is_some() && settled_since.is_none() {
            max_gap = max_gap.max(gap);
        }
        if gap.abs() < 1e-3 * d {
            let since = *settled_since.get_or_insert(sim.time_s());
            if sim.time_s() - since > 10.0 * tau {
                break;
            }
        } else {
            settled_since = None;
        }
    }
    let e = separation.map_or(0.0, |u| -u / approach);
    (approach, e, max_gap, settled_since.unwrap_or(f64::NAN))
}

#[test]
fn a_collision_bounces_as_on_the_faithful_path() {
    // The faithful path: the undamped Hertz collision (7e-8 s) is far shorter than tau (7e-6 s),
    // so the first bounce is elastic; the dipoles pull the pair back within a quarter of a
    // diameter and it comes to rest at contact within about 20 tau. The fast path's Newton law
    // (restitution 1 above the capture speed) repeats the first bounce; its bounce train is
    // shorter (each flight is resolved by a few drift-limited steps with the force held, which
    // loses energy, and slower landings are captured): measured, not hidden.
    let tau = Species::from_parameters(&pair_40(IntegratorKind::Langevin, false)).momentum_time_s();
    for r0 in [1.2, 2.0] {
        let faithful = bounce(IntegratorKind::Langevin, r0);
        let fast = bounce(IntegratorKind::InertialHardSphere, r0);
        for (name, (u, e, rebound, settled)) in [("faithful", faithful), ("fast", fast)] {
            eprintln!(
                "{name}, from {r0} d_p: approach {u:.4} m/s, restitution {e:.4}, rebound {:.4} d_p, \
                 at rest at contact after {:.1} tau",
                rebound / 4e-6,
                settled / tau
            );
        }
        let (_, e, rebound, settled) = faithful;
        assert!((0.9..1.15).contains(&e), "faithful restitution {e}");
        assert!(rebound < 0.3 * 4e-6, "faithful rebound {rebound:e} m");
        assert!(
            settled < 25.0 * tau,
            "faithful settled after {} tau",
            settled / tau
        );
        let (_, e_fast, rebound_fast, settled_fast) = fast;
        // The first separation speed is read at the end of the step that leaves contact, after
        // the pull and the drag have acted over it.
        assert!((0.8..1.1).contains(&e_fast), "fast restitution {e_fast}");
        assert!(
            (rebound_fast / rebound - 1.0).abs() < 0.25,
            "rebound {rebound_fast:e} m against the faithful {rebound:e} m"
        );
        assert!(
            settled_fast < settled,
            "at rest after {} tau against the faithful {} tau",
            settled_fast / tau,
            settled / tau
        );
    }
}

/// The overlapped fraction of a bonded head-to-tail pair of `dp_um`/`dc_um` on the inertial fast
/// path, over analyses at `samples` steps, with its standard error and the Boltzmann weight.
fn fast_overlap_fraction(dp_um: f64, dc_um: f64, samples: usize) -> (f64, f64, f64) {
    let params = Parameters {
        particle_diameter_m: dp_um * 1e-6,
        core_diameter_m: dc_um * 1e-6,
        seed: 3,
        ..pair_40(IntegratorKind::InertialHardSphere, true)
    };
    let s = Species::from_parameters(&params);
    let c = PairConstants::new(&params, &s);
    let expected = overlap_probability(
        c.head_to_tail_contact_force_n(),
        c.hertz_prefactor,
        params.thermal_energy_j(),
    );
    let start = [DVec3::ZERO, DVec3::new(0.0, 0.0, 1.0)];
    let mut sim = Simulation::new(params, Some(&start)).unwrap();
    let mut overlapped = 0;
    for _ in 0..samples {
        for _ in 0..3 {
            sim.step().unwrap();
        }
        let m = sim.analyse().metrics;
        assert!(m.aligned_n_chains == 1, "the bond stays closed");
        overlapped += m.n_contacts;
    }
    let p = overlapped as f64 / samples as f64;
    (
        p,
        (expected * (1.0 - expected) / samples as f64).sqrt(),
        expected,
    )
}

#[test]
fn bonded_pairs_follow_the_boltzmann_weight_on_the_fast_path() {
    // 06-C05 and 10-C05 (the faithful path's test, `tests/contact_statistics.rs`), and 40-C40,
    // where the bond is a contact nearly all the time.
    for (dp, dc) in [(0.6, 0.5), (1.0, 0.5), (4.0, 4.0)] {
        let (p, se, expected) = fast_overlap_fraction(dp, dc, 3000);
        eprintln!("{dp}/{dc}: overlapped {p:.4} +- {se:.4}, Boltzmann {expected:.4}");
        assert!(
            (p - expected).abs() < 4.0 * se + 1e-3,
            "{dp}/{dc}: {p} +- {se} vs {expected}"
        );
    }
}

/// 40-C40 at N = 250 (the preset's volume fraction), one seed.
fn scene(seed: u64, integrator: IntegratorKind) -> Parameters {
    Parameters {
        particle_diameter_m: 4e-6,
        core_diameter_m: 4e-6,
        n_particles: 250,
        seed,
        integrator,
        threads: 1,
        duration_s: 4e-4,
        sample_interval_s: 1e-4,
        ..Parameters::default()
    }
}

/// The mean over seeds of `metric` at checkpoint `c`.
fn mean_at(runs: &[Vec<Metrics>], c: usize, metric: fn(&Metrics) -> f64) -> f64 {
    runs.iter().map(|m| metric(&m[c])).sum::<f64>() / runs.len() as f64
}

#[test]
fn inertial_fast_path_aggregates_closer_to_the_faithful_path_than_overdamped() {
    // Paired by seed (same start), on the two cores; the window is the aggregation of singlets
    // into chains, where the collisions happen. The inertial fast path does not yet meet the
    // accuracy bar here (the faithful path's bounce trains keep more particles out of contact
    // early on, and its minimum gap is set by the peak overlaps of collisions, which a hard
    // contact leaves out: `docs/speed-and-accuracy.md`, "The inertial path"), so `auto` does not
    // pick it; what it must do is move the contact metrics from the overdamped path's towards
    // the faithful path's at every checkpoint.
    let checkpoints = [1e-4, 2e-4, 4e-4];
    let seeds: Vec<u64> = (1..=6).collect();
    let run = |kind: IntegratorKind| -> Vec<Vec<Metrics>> {
        on_threads(&seeds, |seed| metrics_at(scene(seed, kind), &checkpoints))
    };
    let faithful = run(IntegratorKind::Langevin);
    let inertial = run(IntegratorKind::InertialHardSphere);
    let overdamped = run(IntegratorKind::HardSphere);
    type Read = fn(&Metrics) -> f64;
    let metrics: [(&str, Read); 2] = [
        ("singlet ratio", |m| m.singlet_ratio),
        ("coordination number", |m| m.coordination_number),
    ];
    for (c, t) in checkpoints.iter().enumerate() {
        for (name, metric) in metrics {
            let reference = mean_at(&faithful, c, metric);
            let fast = mean_at(&inertial, c, metric);
            let without = mean_at(&overdamped, c, metric);
            eprintln!(
                "t {t:.1e} {name}: faithful {reference:.3}, inertial {fast:.3}, overdamped {without:.3}"
            );
            assert!(
                (fast - reference).abs() < (without - reference).abs(),
                "t {t:e} {name}: inertial {fast} no closer to the faithful {reference} than \
                 overdamped {without}"
            );
        }
    }
}

/// The time at which a 41-C40 pair at 20 mC/m^2 (double layer on, Debye length 3 nm), released at
/// rest at 2 d_p with Brownian off, first comes within 10 nm of contact (three Debye lengths) on `integrator`, and its
/// gap 40 tau later, m.
fn edl_arrival(integrator: IntegratorKind) -> (f64, f64) {
    let params = Parameters {
        particle_diameter_m: 4.1e-6,
        surface_charge_c_per_m2: 20e-3,
        debye_length_m: 3e-9,
        ..pair_40(integrator, false)
    };
    let tau = Species::from_parameters(&params).momentum_time_s();
    let start = [DVec3::ZERO, DVec3::new(0.0, 0.0, 2.0)];
    let mut sim = Simulation::new(params, Some(&start)).unwrap();
    let mut arrived = None;
    while arrived.is_none_or(|t| sim.time_s() < t + 40.0 * tau) {
        sim.step().expect("stable");
        if arrived.is_none() && common::pair_gap_m(&sim) < 1e-8 {
            arrived = Some(sim.time_s());
        }
        assert!(
            arrived.is_some() || sim.time_s() < 1e-3,
            "{}: no arrival, gap {:e} m",
            integrator.name(),
            common::pair_gap_m(&sim)
        );
    }
    (arrived.unwrap(), common::pair_gap_m(&sim))
}

#[test]
fn with_the_double_layer_the_inertial_implicit_path_arrives_with_the_faithful_path() {
    let (t_faithful, gap_faithful) = edl_arrival(IntegratorKind::Langevin);
    let (t_fast, gap_fast) = edl_arrival(IntegratorKind::InertialImplicit);
    let (t_overdamped, gap_overdamped) = edl_arrival(IntegratorKind::OverdampedImplicit);
    eprintln!(
        "within 10 nm after: faithful {t_faithful:.4e} s, inertial-implicit {t_fast:.4e} s, \
         overdamped-implicit {t_overdamped:.4e} s; gap 40 tau later {gap_faithful:.3e}, \
         {gap_fast:.3e}, {gap_overdamped:.3e} m"
    );
    assert!(
        (t_fast / t_faithful - 1.0).abs() < 0.03,
        "arrival {t_fast} vs {t_faithful}"
    );
    assert!(
        (t_overdamped / t_faithful - 1.0).abs() > 0.2,
        "overdamped {t_overdamped}"
    );
    // At rest both implicit paths sit at the same force balance; the faithful pair still rings
    // in its undamped well about it.
    assert!(
        (gap_fast - gap_overdamped).abs() < 1e-11,
        "{gap_fast:e} vs {gap_overdamped:e}"
    );
    assert!(
        (gap_fast - gap_faithful).abs() < 5e-10,
        "{gap_fast:e} vs {gap_faithful:e}"
    );
}
