//! The inertial fast path (`inertial-hard-sphere`, `inertial-implicit`): the two-body approach
//! of a 40-C40 pair against an accurate solution of the same inertial equation, the collision
//! against the faithful path, the thermal statistics of a bonded pair against the Boltzmann
//! weight, and the paper's metrics against the faithful path on a small scene
//! (`docs/model.md` §12, `docs/speed-and-accuracy.md`, "The inertial path").

mod common;

use common::boltzmann::overlap_probability;
use common::paired::{Bar, assert_paired, paper_metrics};
use coreshell_view::analysis::Metrics;
use coreshell_view::model::{IntegratorKind, PairConstants, Parameters, Species};
use coreshell_view::simulation::Simulation;
use glam::DVec3;

/// A 40-C40 pair (d_p = d_c = 4 um, last-approach Stokes number 1.3), alone in a large box.
fn pair_40(integrator: IntegratorKind, brownian: bool) -> Parameters {
    Parameters {
        particle_diameter_m: 4e-6,
        core_diameter_m: 4e-6,
        n_particles: 2,
        volume_fraction: 1e-6,
        integrator,
        brownian_force: brownian,
        dipole_far_every_steps: 1,
        sample_interval_s: 1e-3,
        duration_s: 1e-3,
        threads: 1,
        ..Parameters::default()
    }
}

/// The relative coordinate of a head-to-tail pair released at rest at `r0` (m):
/// `r'' = -r'/tau - 2 F_ht (d/r)^4 / m`, by RK4 at a step of `tau / 20000` until `r = d`;
/// returns the time of contact and the approach speed there.
fn rk4_contact(r0: f64, d: f64, tau: f64, f_ht: f64, mass: f64) -> (f64, f64) {
    let accel = |r: f64, v: f64| -v / tau - 2.0 * f_ht * (d / r).powi(4) / mass;
    let h = tau / 20000.0;
    let (mut t, mut r, mut v) = (0.0, r0, 0.0f64);
    loop {
        let (k1r, k1v) = (v, accel(r, v));
        let (k2r, k2v) = (v + 0.5 * h * k1v, accel(r + 0.5 * h * k1r, v + 0.5 * h * k1v));
        let (k3r, k3v) = (v + 0.5 * h * k2v, accel(r + 0.5 * h * k2r, v + 0.5 * h * k2v));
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
/// time and the relative normal speed then.
fn first_contact(sim: &mut Simulation) -> (f64, f64) {
    let d = sim.params().particle_diameter_m;
    for _ in 0..10_000_000 {
        let before = sim.time_s();
        let gap_before = common::pair_gap_m(sim);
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
            let v = sim.state().velocity_m_per_s[1] - sim.state().velocity_m_per_s[0];
            return (before + s.min(1.0) * dt, v.z);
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
    let fast = time_with(params.clone());
    let faithful = time_with(pair_40(IntegratorKind::Langevin, false));
    let overdamped = time_with(pair_40(IntegratorKind::HardSphere, false));
    let error = |t: f64| t / exact - 1.0;
    eprintln!(
        "contact after {exact:.4e} s at {speed:.3} m/s (RK4); inertial fast path {:+.4}, \
         faithful {:+.4}, overdamped {:+.4}",
        error(fast),
        error(faithful),
        error(overdamped)
    );
    // The drift limit of 0.01 d_p resolves the approach to a few parts in a thousand; the
    // overdamped law, which this case's inertia leaves, is far off (the test can fail).
    assert!(error(fast).abs() < 0.01, "inertial fast path {}", error(fast));
    assert!(error(faithful).abs() < 0.005, "faithful {}", error(faithful));
    assert!(error(overdamped).abs() > 0.1, "overdamped {}", error(overdamped));
}

/// The faithful path's head-on collision of a 40-C40 pair released at `r0_dp` (Brownian off): the
/// approach speed at first contact, the restitution of the first bounce (separation speed over
/// approach speed), how far the pair separates after it (m) and the time it is back at contact
/// to stay (within `1e-3 d` for 10 tau), s.
fn faithful_bounce(r0_dp: f64) -> (f64, f64, f64, f64) {
    let params = pair_40(IntegratorKind::Langevin, false);
    let s = Species::from_parameters(&params);
    let start = [DVec3::ZERO, DVec3::new(0.0, 0.0, r0_dp)];
    let mut sim = Simulation::new(params, Some(&start)).unwrap();
    let d = sim.params().particle_diameter_m;
    let relative = |sim: &Simulation| {
        let v = sim.state().velocity_m_per_s[1] - sim.state().velocity_m_per_s[0];
        v.z
    };
    let (_, approach) = first_contact(&mut sim);
    let mut inside = true;
    let mut separation = None;
    let mut max_gap: f64 = 0.0;
    let mut settled_since = None;
    let tau = s.momentum_time_s();
    while sim.time_s() < 200.0 * tau {
        sim.step().unwrap();
        let gap = common::pair_gap_m(&sim);
        if inside && gap > 0.0 {
            inside = false;
            separation.get_or_insert(relative(&sim));
        }
        if gap < 0.0 {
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
#[ignore = "measurement: cargo test --release --test inertial -- --ignored --nocapture"]
fn faithful_collisions_measured() {
    for r0 in [1.2, 2.0, 3.0] {
        let (u, e, gap, settled) = faithful_bounce(r0);
        eprintln!(
            "from {r0} d_p: approach {u:.4} m/s, restitution {e:.4}, rebound gap {:.4} d_p, \
             settled at {settled:.3e} s",
            gap / 4e-6
        );
    }
}
