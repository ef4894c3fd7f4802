//! The inertial path in the aggregation transient: the ringing orbit a bond's state is drawn
//! from when its relative motion carries far more than `kT`
//! (`src/integrate/adaptive/ringing.rs`), against closed forms and the orbit's own time density,
//! and a moving pair's draw against a resting one's (`docs/model.md` §12,
//! `docs/speed-and-accuracy.md`, "The inertial path").

mod common;

use common::pair_40;

use coreshell_view::integrate::adaptive::RingingOrbit;
use coreshell_view::model::{IntegratorKind, PairConstants, Parameters, Species};
use coreshell_view::simulation::Simulation;
use glam::DVec3;
use rand::SeedableRng;

/// The orbit of a 40-C40 bond and the head-to-tail pull, N.
fn orbit_40() -> (RingingOrbit, f64) {
    let p = pair_40(IntegratorKind::InertialHardSphere, true);
    let s = Species::from_parameters(&p);
    let c = PairConstants::new(&p, &s);
    (
        RingingOrbit {
            hertz_prefactor: c.hertz_prefactor,
            reduced_mass_kg: 0.5 * s.mass_kg,
        },
        c.head_to_tail_contact_force_n(),
    )
}

/// Without a load the Hertz side of an orbit is the elastic collision at the speed `v` of its
/// energy: it lasts `2.943 delta_max / v` with `delta_max = (5 mu v^2 / (4 k))^(2/5)` (Hertz;
/// Johnson, Contact Mechanics, §11.4), and the flight of a loaded orbit lasts `2 mu v / F`.
#[test]
fn the_overlap_time_is_the_hertz_collision_time_and_the_flight_is_ballistic() {
    let (orbit, pull) = orbit_40();
    let mu = orbit.reduced_mass_kg;
    for v in [0.01, 0.3, 1.0] {
        let energy = 0.5 * mu * v * v;
        let delta_max = (5.0 * mu * v * v / (4.0 * orbit.hertz_prefactor)).powf(0.4);
        let hertz = 2.943_25 * delta_max / v;
        let t = orbit.overlap_time_s(1e-9 * pull, energy);
        assert!(
            (t / hertz - 1.0).abs() < 2e-3,
            "v {v}: {t:e} s against {hertz:e} s"
        );
        let flight = orbit.open_time_s(pull, energy);
        assert!((flight / (2.0 * mu * v / pull) - 1.0).abs() < 1e-12);
    }
}

/// Just above the bottom of the well the orbit is the harmonic oscillation of the bond's
/// stiffness there, `k_b = (3/2) k delta_F^(1/2)`, period `2 pi sqrt(mu / k_b)`, and never opens.
#[test]
fn a_bond_just_above_the_bottom_of_its_well_oscillates_harmonically_and_stays_closed() {
    let (orbit, pull) = orbit_40();
    let delta_f = orbit.balance_overlap_m(pull);
    let stiffness = 1.5 * orbit.hertz_prefactor * delta_f.sqrt();
    let period = 2.0 * std::f64::consts::PI * (orbit.reduced_mass_kg / stiffness).sqrt();
    let bottom = orbit.well_bottom_j(pull);
    let energy = bottom * (1.0 - 1e-6);
    let t = orbit.overlap_time_s(pull, energy);
    assert!(
        (t / period - 1.0).abs() < 1e-3,
        "{t:e} s against {period:e} s"
    );
    assert_eq!(orbit.open_fraction(pull, energy), 0.0);
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
    for _ in 0..1000 {
        let s = orbit.sample_separation_m(pull, energy, &mut rng).unwrap();
        assert!((-s / delta_f - 1.0).abs() < 3e-3, "{s:e} m");
    }
    assert!(
        orbit
            .sample_separation_m(pull, 1.001 * bottom, &mut rng)
            .is_none()
    );
}

/// Draws along an orbit that opens: open as often as its open fraction, the flight's gaps
/// averaging two thirds of its height `E / F`, the overlaps within the turning point and
/// averaging the time average of the Hertz side (by quadrature in time).
#[test]
fn draws_along_an_orbit_follow_its_time_density() {
    let (orbit, pull) = orbit_40();
    let mu = orbit.reduced_mass_kg;
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(7);
    for v in [0.005, 0.03] {
        let energy = 0.5 * mu * v * v;
        let fraction = orbit.open_fraction(pull, energy);
        assert!(fraction > 0.0 && fraction < 1.0, "v {v}: {fraction}");
        let n = 40_000;
        let draws: Vec<f64> = (0..n)
            .map(|_| orbit.sample_separation_m(pull, energy, &mut rng).unwrap())
            .collect();
        let open: Vec<f64> = draws.iter().copied().filter(|&s| s > 0.0).collect();
        let observed = open.len() as f64 / n as f64;
        let se = (fraction * (1.0 - fraction) / n as f64).sqrt();
        assert!(
            (observed - fraction).abs() < 4.0 * se,
            "v {v}: {observed} against {fraction}"
        );
        let height = energy / pull;
        let mean_gap = open.iter().sum::<f64>() / open.len() as f64;
        assert!(
            (mean_gap / (2.0 / 3.0 * height) - 1.0).abs() < 0.02,
            "v {v}"
        );
        // The time average of the overlap by integrating the orbit in time (RK4, 20,000 steps
        // of the way in and back out).
        let overlaps: Vec<f64> = draws.iter().filter(|&&s| s <= 0.0).map(|s| -s).collect();
        let accel = |d: f64| (pull - orbit.hertz_prefactor * d.powf(1.5)) / mu;
        let t_in = orbit.overlap_time_s(pull, energy);
        let h = t_in / 20_000.0;
        let (mut d, mut u, mut sum, mut top) = (0.0f64, v, 0.0, 0.0f64);
        for _ in 0..20_000 {
            let (k1d, k1u) = (u, accel(d));
            let (k2d, k2u) = (u + 0.5 * h * k1u, accel(d + 0.5 * h * k1d));
            let (k3d, k3u) = (u + 0.5 * h * k2u, accel(d + 0.5 * h * k2d));
            let (k4d, k4u) = (u + h * k3u, accel(d + h * k3d));
            d += h / 6.0 * (k1d + 2.0 * k2d + 2.0 * k3d + k4d);
            u += h / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
            sum += d.max(0.0) * h;
            top = top.max(d);
        }
        let mean_time = sum / t_in;
        let mean_drawn = overlaps.iter().sum::<f64>() / overlaps.len() as f64;
        assert!(overlaps.iter().all(|&o| o <= top * (1.0 + 1e-3)), "v {v}");
        assert!(
            (mean_drawn / mean_time - 1.0).abs() < 0.02,
            "v {v}: {mean_drawn:e} against {mean_time:e}"
        );
    }
}

/// A bond the inertial path holds at contact is a contact when its pair is at rest (the
/// Boltzmann weight of a 40-C40 bond is 1.000), and is drawn from its orbit when the pair
/// separates along its normal faster than the capture speed: at 0.3 m/s the orbit is open
/// 0.97 of its period.
#[test]
fn a_bond_whose_pair_separates_fast_is_drawn_open_and_one_at_rest_closed() {
    let (orbit, pull) = orbit_40();
    let speed = 0.3;
    let open = orbit.open_fraction(pull, 0.5 * orbit.reduced_mass_kg * speed * speed);
    assert!(open > 0.95, "{open}");
    let start = [DVec3::ZERO, DVec3::new(0.0, 0.0, 1.0)];
    let (mut open_at_rest, mut open_separating) = (0, 0);
    let runs = 20;
    for seed in 0..runs {
        let params = Parameters {
            seed,
            ..pair_40(IntegratorKind::InertialHardSphere, true)
        };
        let mut sim = Simulation::new(params, Some(&start)).unwrap();
        for _ in 0..5 {
            sim.step().unwrap();
        }
        for v in &mut sim.state_mut().velocity_m_per_s {
            *v = DVec3::ZERO;
        }
        open_at_rest += usize::from(sim.analyse().metrics.n_contacts == 0);
        let v = &mut sim.state_mut().velocity_m_per_s;
        v[0] = DVec3::new(0.0, 0.0, -0.5 * speed);
        v[1] = DVec3::new(0.0, 0.0, 0.5 * speed);
        open_separating += usize::from(sim.analyse().metrics.n_contacts == 0);
    }
    assert_eq!(open_at_rest, 0);
    assert!(
        open_separating >= runs as usize - 3,
        "{open_separating} of {runs}"
    );
}
