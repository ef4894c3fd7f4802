//! Every force law against analytic values (the laws of `docs/model.md` §3-§7): the dipole pair
//! (A1), chain energies and tensions (A3), the double layer and its balance gaps (A4, A5), Hertz
//! contact (A6), drag (A7) and the overdamped two-body approach (A8).

use coreshell_view::forces::{contact, edl, magnetic};
use coreshell_view::model::parameters::{BOLTZMANN, MU0};
use coreshell_view::model::{IntegratorKind, PairConstants, Parameters, Species};
use coreshell_view::simulation::Simulation;
use glam::DVec3;
use std::f64::consts::PI;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// 05-C05 moment: M = 0.228 T / mu0 in a 0.5 um core.
const M_05: f64 = 1.1875e-14;

// ---------------------------------------------------------------- A1: a dipole pair

#[test]
fn a1_head_to_tail_pair_matches_reference_numbers() {
    let m = DVec3::new(0.0, 0.0, M_05);
    let r = DVec3::new(0.0, 0.0, 0.5e-6);
    let f = magnetic::dipole_force_on_j(m, m, r);
    assert!(rel(f.z, -1.3538e-9) < 1e-4, "F_ht = {}", f.z);
    assert!(f.x.abs() < 1e-25 && f.y.abs() < 1e-25);
    let u = magnetic::dipole_energy(m, m, r);
    assert!(rel(u, -2.2562e-16) < 1e-4, "U_ht = {u}");
    let kt = BOLTZMANN * 298.15;
    assert!(rel(u / kt, -5.481e4) < 1e-3, "U/kT = {}", u / kt);
    // At r = 1 um the force falls as r^-4.
    let f1 = magnetic::dipole_force_on_j(m, m, DVec3::new(0.0, 0.0, 1e-6));
    assert!(rel(f1.z, -8.4609e-11) < 1e-4);
}

#[test]
fn a1_side_by_side_pair_repels() {
    let m = DVec3::new(0.0, 0.0, M_05);
    let r = DVec3::new(0.5e-6, 0.0, 0.0);
    let f = magnetic::dipole_force_on_j(m, m, r);
    assert!(rel(f.x, 6.7688e-10) < 1e-4, "F_ss = {}", f.x);
    assert!(rel(magnetic::dipole_energy(m, m, r), 1.1281e-16) < 1e-4);
}

#[test]
fn a1_radial_force_vanishes_at_the_magic_angle() {
    let m = DVec3::new(0.0, 0.0, M_05);
    let theta = (1.0f64 / 3.0).sqrt().acos(); // 54.7356 deg
    assert!((theta.to_degrees() - 54.7356).abs() < 1e-4);
    let r = 0.5e-6 * DVec3::new(theta.sin(), 0.0, theta.cos());
    let f = magnetic::dipole_force_on_j(m, m, r);
    let f_ht = 1.3538e-9;
    assert!(
        (f.dot(r.normalize())).abs() < 1e-12 * f_ht,
        "radial {}",
        f.dot(r.normalize())
    );
}

#[test]
fn a1_force_is_minus_gradient_and_obeys_newton_three() {
    let mi = DVec3::new(0.2, -0.3, 1.0) * M_05;
    let mj = DVec3::new(-0.1, 0.4, 0.9) * M_05;
    let r = DVec3::new(0.31e-6, -0.22e-6, 0.47e-6);
    let f_j = magnetic::dipole_force_on_j(mi, mj, r);
    let f_i = magnetic::dipole_force_on_j(mj, mi, -r);
    assert!((f_i + f_j).length() < 1e-12 * f_j.length());
    let h = 1e-6 * r.length();
    for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
        let du = magnetic::dipole_energy(mi, mj, r + h * axis)
            - magnetic::dipole_energy(mi, mj, r - h * axis);
        let grad = du / (2.0 * h);
        assert!(
            (-grad - f_j.dot(axis)).abs() < 1e-6 * f_j.length(),
            "axis {axis}: {} vs {}",
            -grad,
            f_j.dot(axis)
        );
    }
}

#[test]
fn a1_parallel_kernel_equals_general_eq6() {
    let m = DVec3::new(0.0, 0.0, M_05);
    let p = MU0 * M_05 * M_05 / (4.0 * PI);
    for r in [
        DVec3::new(0.3e-6, 0.1e-6, -0.7e-6),
        DVec3::new(-2e-6, 1e-6, 0.2e-6),
        DVec3::new(0.0, 0.0, 0.5e-6),
    ] {
        let a = magnetic::parallel_dipole_force_on_j(p, r);
        let b = magnetic::dipole_force_on_j(m, m, r);
        assert!((a - b).length() < 1e-12 * b.length(), "{a} vs {b}");
        let ua = magnetic::parallel_dipole_energy(p, r);
        assert!(rel(ua, magnetic::dipole_energy(m, m, r)) < 1e-12);
    }
}

#[test]
fn a1_espresso_reference_pair() {
    // ESPResSo dipolar_direct_summation.py check_min_image_convention, prefactor mu0/4pi = 1:
    // m1 = (0,0,1) at x = 0.1, m2 = (0,0.5,0.5) at x = 0.3 -> E = 62.5, F = -/+ 937.5 x.
    let scale = 4.0 * PI / MU0;
    let m1 = DVec3::new(0.0, 0.0, 1.0) * scale.sqrt();
    let m2 = DVec3::new(0.0, 0.5, 0.5) * scale.sqrt();
    let r = DVec3::new(0.2, 0.0, 0.0);
    assert!(rel(magnetic::dipole_energy(m1, m2, r), 62.5) < 1e-10);
    let f2 = magnetic::dipole_force_on_j(m1, m2, r);
    assert!(rel(f2.x, 937.5) < 1e-10, "{f2}");
}

// ---------------------------------------------------------------- A3: chains of dipoles

fn chain_energy_per_particle_in_lambda_kt(n: usize) -> f64 {
    let d = 1.0;
    let p = 1.0; // prefactor mu0 m^2 / 4pi; lambda kT = p / d^3
    let mut u = 0.0;
    for i in 0..n {
        for j in (i + 1)..n {
            u += magnetic::parallel_dipole_energy(p, DVec3::new(0.0, 0.0, (j - i) as f64 * d));
        }
    }
    u / n as f64 / (p / d.powi(3))
}

#[test]
fn a3_finite_chain_energies() {
    for (n, expected) in [
        (2, -1.0),
        (3, -1.41667),
        (5, -1.78588),
        (10, -2.08511),
        (40, -2.32249),
    ] {
        let u = chain_energy_per_particle_in_lambda_kt(n);
        assert!((u - expected).abs() < 1e-5, "N = {n}: {u} vs {expected}");
    }
    // Closed form: -2 sum_{n<N} (N - n) / (N n^3), exact to round-off.
    for n in [2usize, 7, 40] {
        let exact: f64 = -2.0
            * (1..n)
                .map(|k| (n - k) as f64 / (n as f64 * (k as f64).powi(3)))
                .sum::<f64>();
        assert!(rel(chain_energy_per_particle_in_lambda_kt(n), exact) < 1e-10);
    }
}

#[test]
fn a3_middle_bond_tension_and_end_force() {
    let p = 1.0;
    let f_ht = 6.0 * p; // d = 1
    let n = 40;
    // Tension of the middle bond: the pull of the upper half on the lower half.
    let mut tension = 0.0;
    for i in 0..n / 2 {
        for j in n / 2..n {
            tension +=
                -magnetic::parallel_dipole_force_on_j(p, DVec3::new(0.0, 0.0, (j - i) as f64)).z;
        }
    }
    assert!(
        (tension / f_ht - 1.20133).abs() < 1e-5,
        "{}",
        tension / f_ht
    );
    // Force on a terminal particle tends to zeta(4) = 1.08232 F_ht.
    let end: f64 = (1..2000)
        .map(|k| -magnetic::parallel_dipole_force_on_j(p, DVec3::new(0.0, 0.0, k as f64)).z)
        .sum();
    assert!((end / f_ht - 1.082323).abs() < 1e-6, "{}", end / f_ht);
}

// ---------------------------------------------------------------- A4, A5: double layer

fn edl_06c05(sigma_mc: f64, eps_r: f64) -> (Parameters, Species, PairConstants) {
    let p = Parameters {
        surface_charge_c_per_m2: sigma_mc * 1e-3,
        relative_permittivity: eps_r,
        ..Parameters::default()
    };
    let s = Species::from_parameters(&p);
    let c = PairConstants::new(&p, &s);
    (p, s, c)
}

#[test]
fn a4_edl_force_of_06c05_at_10_mc() {
    let (p, s, c) = edl_06c05(10.0, 78.5);
    let d = c.contact_distance_m;
    let f = |h: f64| edl::edl_force_n(c.edl_prefactor, c.kappa_per_m, d, d + h);
    assert!(rel(f(0.0), 8.0154e-10) < 1e-4, "F(0) = {}", f(0.0));
    assert!(rel(f(3e-9), 2.9340e-10) < 1e-4, "F(3 nm) = {}", f(3e-9));
    assert!(rel(f(10e-9), 2.8123e-11) < 1e-4, "F(10 nm) = {}", f(10e-9));
    let derj = edl::derjaguin_force_n(
        s.radius_m,
        p.surface_charge_c_per_m2,
        78.5,
        c.kappa_per_m,
        0.0,
    );
    assert!(
        (f(0.0) / derj - 0.985).abs() < 0.002,
        "ratio {}",
        f(0.0) / derj
    );
    // Eq. 10: 42.73 mV at eps_r 78.5, 41.93 mV at 80.
    let psi = |eps| edl::surface_potential_v(10e-3, s.radius_m, eps, c.kappa_per_m);
    assert!((psi(78.5) * 1e3 - 42.73).abs() < 0.01);
    assert!((psi(80.0) * 1e3 - 41.93).abs() < 0.01);
}

#[test]
fn a4_edl_force_is_minus_gradient_of_its_energy() {
    let (_, _, c) = edl_06c05(10.0, 80.0);
    let d = c.contact_distance_m;
    for h in [0.0, 1e-9, 5e-9, 2e-8] {
        let r = d + h;
        let dr = 1e-13;
        let du = edl::edl_energy_j(c.edl_prefactor, c.kappa_per_m, d, r + dr)
            - edl::edl_energy_j(c.edl_prefactor, c.kappa_per_m, d, r - dr);
        let f = edl::edl_force_n(c.edl_prefactor, c.kappa_per_m, d, r);
        assert!(rel(-du / (2.0 * dr), f) < 1e-6, "h = {h}");
    }
}

/// Gap where the EDL repulsion balances the head-to-tail pair attraction (bisection).
fn balance_gap_m(c: &PairConstants) -> f64 {
    let d = c.contact_distance_m;
    let net = |h: f64| {
        edl::edl_force_n(c.edl_prefactor, c.kappa_per_m, d, d + h)
            - 6.0 * c.dipole_prefactor / (d + h).powi(4)
    };
    let (mut lo, mut hi) = (0.0, 200e-9);
    assert!(net(lo) > 0.0 && net(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if net(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

fn case_constants(dp_um: f64, dc_um: f64, sigma_mc: f64) -> PairConstants {
    let p = Parameters {
        particle_diameter_m: dp_um * 1e-6,
        core_diameter_m: dc_um * 1e-6,
        surface_charge_c_per_m2: sigma_mc * 1e-3,
        relative_permittivity: 78.5,
        ..Parameters::default()
    };
    PairConstants::new(&p, &Species::from_parameters(&p))
}

#[test]
fn a5_critical_charge_and_equilibrium_gaps() {
    // sigma_c: F_EDL(h = 0) = F_ht for a pair; F_EDL scales as sigma^2.
    let c = case_constants(0.6, 0.5, 10.0);
    let d = c.contact_distance_m;
    let f0 = edl::edl_force_n(c.edl_prefactor, c.kappa_per_m, d, d);
    let sigma_c = 10.0 * (c.head_to_tail_contact_force_n() / f0).sqrt();
    assert!(rel(sigma_c, 9.025) < 1e-3, "sigma_c = {sigma_c}");
    for (dp, dc, sigma, h_nm) in [
        (0.6, 0.5, 15.0, 3.09),
        (1.5, 0.5, 3.0, 7.21),
        (12.0, 4.0, 5.0, 4.01),
    ] {
        let h = balance_gap_m(&case_constants(dp, dc, sigma)) * 1e9;
        assert!(
            rel(h, h_nm) < 2e-3,
            "{dp}/{dc} at {sigma}: h* = {h} nm vs {h_nm}"
        );
    }
}

// ---------------------------------------------------------------- A6: Hertz

#[test]
fn a6_hertz_force_law_and_constants() {
    let p = Parameters::default();
    let s = Species::from_parameters(&p);
    let c = PairConstants::new(&p, &s);
    let e_star = 70e9 / (2.0 * (1.0 - 0.17f64 * 0.17));
    assert!(rel(c.reduced_modulus_pa, e_star) < 1e-14);
    assert!(rel(c.reduced_radius_m, 0.15e-6) < 1e-14);
    for delta in [1e-12, 1e-10, 3e-9] {
        let f = contact::hertz_force_n(c.hertz_prefactor, delta);
        let expected = 4.0 / 3.0 * e_star * (0.15e-6f64).sqrt() * delta.powf(1.5);
        assert!(rel(f, expected) < 1e-13);
        let h = delta * 1e-6;
        let du = contact::hertz_energy_j(c.hertz_prefactor, delta + h)
            - contact::hertz_energy_j(c.hertz_prefactor, delta - h);
        assert!(rel(du / (2.0 * h), f) < 1e-6);
        assert!(
            rel(
                contact::hertz_overlap_for_force_m(c.hertz_prefactor, f),
                delta
            ) < 1e-12
        );
    }
}

/// A head-on elastic collision of two particles: contact time, peak overlap, restitution.
fn hertz_collision(
    integrator: IntegratorKind,
    steps_per_contact: f64,
) -> (f64, f64, f64, f64, f64) {
    let params = Parameters {
        n_particles: 2,
        volume_fraction: 1e-4,
        magnetic_force: false,
        drag_force: false,
        brownian_force: false,
        integrator,
        ..Parameters::default()
    };
    let s = Species::from_parameters(&params);
    let c = PairConstants::new(&params, &s);
    let v = 0.05; // m/s each, relative 0.1 m/s
    let m_star = 0.5 * s.mass_kg;
    let v_rel: f64 = 2.0 * v;
    let t_c = 2.868
        * (m_star * m_star / (c.reduced_radius_m * c.reduced_modulus_pa.powi(2) * v_rel)).powf(0.2);
    let delta_max = (15.0 * m_star * v_rel * v_rel
        / (16.0 * c.reduced_modulus_pa * c.reduced_radius_m.sqrt()))
    .powf(0.4);
    let dt = t_c / steps_per_contact;
    let params = Parameters {
        time_step_s: dt,
        guard_max_overlap_fraction_of_radius: 0.5,
        ..params
    };
    // Start 1e-3 d_p apart.
    let start = [DVec3::new(5.0, 5.0, 5.0), DVec3::new(5.0, 5.0, 6.001)];
    let mut sim = Simulation::new(params, Some(&start)).unwrap();
    sim.state_mut().velocity_m_per_s[0] = DVec3::new(0.0, 0.0, v);
    sim.state_mut().velocity_m_per_s[1] = DVec3::new(0.0, 0.0, -v);
    sim.refresh();
    let d = c.contact_distance_m;
    let gap = |sim: &Simulation| {
        let bx = sim.periodic_box();
        bx.minimum_image(sim.state().position_m[1] - sim.state().position_m[0])
            .length()
            - d
    };
    let (mut t_in, mut t_out, mut peak) = (None, None, 0.0f64);
    let mut prev_gap = gap(&sim);
    let mut prev_t = 0.0;
    for _ in 0..200_000 {
        sim.step().unwrap();
        let g = gap(&sim);
        let t = sim.time_s();
        if prev_gap > 0.0 && g <= 0.0 {
            t_in = Some(prev_t + (t - prev_t) * prev_gap / (prev_gap - g));
        }
        if prev_gap <= 0.0 && g > 0.0 && t_in.is_some() {
            t_out = Some(prev_t + (t - prev_t) * prev_gap / (prev_gap - g));
            break;
        }
        peak = peak.max(-g);
        prev_gap = g;
        prev_t = t;
    }
    let v_after = (sim.state().velocity_m_per_s[1] - sim.state().velocity_m_per_s[0]).z;
    (
        t_out.unwrap() - t_in.unwrap(),
        t_c,
        peak,
        delta_max,
        v_after / v_rel,
    )
}

#[test]
fn a6_head_on_collision_matches_hertz_theory() {
    for kind in [IntegratorKind::Langevin, IntegratorKind::Euler] {
        let (duration, t_c, peak, delta_max, restitution) = hertz_collision(kind, 200.0);
        assert!(
            rel(duration, t_c) < 5e-3,
            "{kind:?}: contact time {duration} vs {t_c}"
        );
        assert!(
            rel(peak, delta_max) < 5e-3,
            "{kind:?}: peak overlap {peak} vs {delta_max}"
        );
        assert!(
            (restitution - 1.0).abs() < 1e-3,
            "{kind:?}: restitution {restitution}"
        );
    }
}

// ---------------------------------------------------------------- A7: drag

fn drag_decay(kind: IntegratorKind, dt_over_tau: f64, steps: usize) -> Result<(f64, f64), String> {
    let params = Parameters {
        n_particles: 1,
        magnetic_force: false,
        contact_force: false,
        brownian_force: false,
        integrator: kind,
        ..Parameters::default()
    };
    let tau = Species::from_parameters(&params).momentum_time_s();
    let params = Parameters {
        time_step_s: dt_over_tau * tau,
        ..params
    };
    let mut sim = Simulation::new(params, Some(&[DVec3::splat(1.0)])).unwrap();
    let v0 = 1e-4;
    sim.state_mut().velocity_m_per_s[0] = DVec3::new(v0, 0.0, 0.0);
    sim.refresh();
    for _ in 0..steps {
        sim.step().map_err(|e| e.to_string())?;
    }
    let exact = v0 * (-sim.time_s() / tau).exp();
    Ok((sim.state().velocity_m_per_s[0].x, exact))
}

#[test]
fn a7_exact_ou_step_reproduces_exponential_decay() {
    for dt in [0.01, 0.5, 3.0] {
        let (v, exact) = drag_decay(IntegratorKind::Langevin, dt, 5).unwrap();
        assert!(rel(v, exact) < 1e-12, "dt = {dt} tau: {v} vs {exact}");
    }
}

#[test]
fn a7_explicit_euler_drag_error_and_divergence() {
    // Explicit drag gives exactly v0 (1 - dt/tau)^n; at dt = 0.02 tau its error after one tau_p
    // is (t/tau)(dt/2 tau) = 1.0 %.
    let (v, exact) = drag_decay(IntegratorKind::Euler, 0.02, 50).unwrap();
    assert!(rel(v, 1e-4 * 0.98f64.powi(50)) < 1e-12, "{v}");
    assert!(rel(v, exact) < 0.0102, "{v} vs {exact}");
    let (v, exact) = drag_decay(IntegratorKind::Euler, 0.02, 10).unwrap();
    assert!(rel(v, exact) < 0.0021, "{v} vs {exact}");
    // dt > 2 tau: |1 - dt/tau| > 1, the velocity grows until the guard stops the run.
    let blown = drag_decay(IntegratorKind::Euler, 2.5, 100_000);
    assert!(
        blown.is_err(),
        "explicit Euler must diverge for dt > 2 tau_p: {blown:?}"
    );
    let msg = blown.unwrap_err();
    assert!(msg.contains("particle 0"), "{msg}");
}

// ---------------------------------------------------------------- A8: overdamped approach

fn approach_time(dp_um: f64, dc_um: f64, r0_dp: f64, dt_fraction: f64) -> (f64, f64) {
    let params = Parameters {
        particle_diameter_m: dp_um * 1e-6,
        core_diameter_m: dc_um * 1e-6,
        n_particles: 2,
        volume_fraction: 1e-6,
        contact_force: false,
        brownian_force: false,
        integrator: IntegratorKind::Overdamped,
        ..Parameters::default()
    };
    let s = Species::from_parameters(&params);
    let d = params.particle_diameter_m;
    let k = MU0 * s.moment_a_m2.powi(2) / (PI * PI * params.viscosity_pa_s * d);
    let r0 = r0_dp * d;
    let t_exact = (r0.powi(5) - d.powi(5)) / (5.0 * k);
    let params = Parameters {
        time_step_s: t_exact * dt_fraction,
        ..params
    };
    let start = [
        DVec3::new(10.0, 10.0, 10.0),
        DVec3::new(10.0, 10.0, 10.0 + r0_dp),
    ];
    let mut sim = Simulation::new(params, Some(&start)).unwrap();
    let sep = |sim: &Simulation| {
        sim.periodic_box()
            .minimum_image(sim.state().position_m[1] - sim.state().position_m[0])
            .length()
    };
    let (mut prev_r, mut prev_t) = (sep(&sim), 0.0);
    loop {
        sim.step().unwrap();
        let r = sep(&sim);
        if r <= d {
            let t = prev_t + (sim.time_s() - prev_t) * (prev_r - d) / (prev_r - r);
            return (t, t_exact);
        }
        prev_r = r;
        prev_t = sim.time_s();
    }
}

#[test]
fn a8_overdamped_two_body_approach_time() {
    // t_last = 31 gamma d_p^5 / (60 P) from r0 = 2 d_p (`docs/model.md` §11): 5.395 us for
    // both 05-C05 and 40-C40.
    for (dp, dc) in [(0.5, 0.5), (4.0, 4.0)] {
        let (t, exact) = approach_time(dp, dc, 2.0, 2e-5);
        assert!(rel(exact, 5.395e-6) < 1e-3, "analytic {exact}");
        assert!(rel(t, exact) < 1e-3, "{dp}: {t} vs {exact}");
    }
}
