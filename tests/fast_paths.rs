//! Fast paths against the reference path on small scenes: a change that breaks their accuracy
//! fails here.

mod common;

use common::relative_rms_error;
use coreshell_view::forces::{FarFieldCache, ForceField, PARALLEL_PAIRS};
use coreshell_view::model::{IntegratorKind, Parameters, Species};
use coreshell_view::neighbours::NeighbourList;
use coreshell_view::simulation::Simulation;
use coreshell_view::workers::Workers;
use glam::DVec3;

/// Forces of `params` at the positions of `sim`, recomputed from scratch.
fn fresh_forces(params: &Parameters, sim: &Simulation) -> Vec<DVec3> {
    let s = Species::from_parameters(params);
    let field = ForceField::new(params, &s);
    let mut nlist = NeighbourList::new(field.short_range_m(), 0.1 * params.particle_diameter_m);
    nlist.rebuild(&sim.state().position_m, sim.periodic_box());
    let mut out = vec![DVec3::ZERO; sim.state().len()];
    field.compute(
        &sim.state().position_m,
        sim.periodic_box(),
        &nlist,
        &mut FarFieldCache::default(),
        &mut out,
    );
    out
}

/// A 06-C05 state with some chains: every fourth particle stacked on its predecessor.
fn chained_sim(params: Parameters) -> Simulation {
    let mut sim = Simulation::new(params, None).unwrap();
    let d = sim.params().particle_diameter_m;
    let bx = *sim.periodic_box();
    let n = sim.state().len();
    for i in 0..n {
        if i % 4 != 0 {
            let p = sim.state().position_m[i - 1];
            sim.state_mut().position_m[i] = bx.wrap(p + DVec3::new(0.0, 0.0, 1.0001 * d)).0;
        }
    }
    sim.refresh();
    sim
}

#[test]
fn the_near_pair_pass_split_between_threads_gives_the_serial_forces() {
    // Contact, EDL and near dipoles over a list long enough to be split.
    let params = Parameters {
        n_particles: 800,
        dipole_far_every_steps: 25,
        surface_charge_c_per_m2: 15e-3,
        integrator: IntegratorKind::Langevin,
        ..Parameters::default()
    };
    let sim = chained_sim(params.clone());
    let s = Species::from_parameters(&params);
    let field = ForceField::new(&params, &s);
    let mut nlist = NeighbourList::new(field.short_range_m(), 0.1 * params.particle_diameter_m);
    nlist.rebuild(&sim.state().position_m, sim.periodic_box());
    assert!(
        nlist.pairs().len() >= PARALLEL_PAIRS,
        "{} listed pairs: too few to split",
        nlist.pairs().len()
    );
    let on = |workers: &Workers| {
        let mut out = vec![DVec3::ZERO; sim.state().len()];
        let report = field.compute_on(
            &sim.state().position_m,
            sim.periodic_box(),
            &nlist,
            &mut FarFieldCache::default(),
            &mut out,
            workers,
        );
        (out, report.max_overlap_m)
    };
    let (serial, serial_overlap) = on(&Workers::serial());
    let (pooled, pooled_overlap) = on(&Workers::new(2));
    assert_eq!(
        (pooled.clone(), pooled_overlap),
        on(&Workers::sequential(2)),
        "the threads changed the result of the same split"
    );
    assert_eq!(pooled_overlap, serial_overlap);
    let err = relative_rms_error(&pooled, &serial);
    assert!(err > 0.0 && err < 1e-14, "{err:e}");
}

#[test]
fn the_dipole_sums_four_pairs_at_a_time_give_the_scalar_forces_to_the_bit() {
    // The hard-sphere path's passes: near dipoles alone over the Verlet list (its contacts are
    // in the load solve) and the minimum-image far field (a fresh cache computes it), on
    // chains (pairs within the inner radius), random particles (across the switching shell and
    // beyond it) and a pair exactly on each radius, through the periodic boundary. (A machine
    // without AVX2 runs the scalar pass both times.)
    let params = Parameters {
        n_particles: 700,
        integrator: IntegratorKind::HardSphere,
        ..Parameters::default()
    };
    let mut sim = chained_sim(params.clone());
    let d = params.particle_diameter_m;
    let bx = *sim.periodic_box();
    let origin = sim.state().position_m[0];
    for (k, offset) in [
        DVec3::new(params.dipole_near_inner_dp * d, 0.0, 0.0),
        DVec3::new(0.0, 0.0, params.dipole_near_outer_dp * d),
    ]
    .into_iter()
    .enumerate()
    {
        sim.state_mut().position_m[601 + k] = bx.wrap(origin + offset).0;
    }
    sim.refresh();
    let s = Species::from_parameters(&params);
    let vector = ForceField::new(&params, &s);
    assert!(vector.vector_pairs && !vector.contact && !vector.edl && vector.magnetic);
    let scalar = ForceField {
        vector_pairs: false,
        ..vector.clone()
    };
    let mut nlist = NeighbourList::new(vector.short_range_m(), 0.1 * d);
    nlist.rebuild(&sim.state().position_m, &bx);
    let forces = |field: &ForceField, workers: &Workers| {
        let mut out = vec![DVec3::ZERO; sim.state().len()];
        field.compute_on(
            &sim.state().position_m,
            &bx,
            &nlist,
            &mut FarFieldCache::default(),
            &mut out,
            workers,
        );
        out
    };
    for workers in [Workers::serial(), Workers::new(2)] {
        let (a, b) = (forces(&scalar, &workers), forces(&vector, &workers));
        assert!(common::rms(&a) > 0.0);
        for (p, (a, b)) in a.iter().zip(&b).enumerate() {
            for k in 0..3 {
                assert_eq!(
                    a[k].to_bits(),
                    b[k].to_bits(),
                    "particle {p}, component {k}: {:e} against {:e}",
                    a[k],
                    b[k]
                );
            }
        }
    }
}

#[test]
fn split_dipole_sum_equals_the_direct_sum_when_fresh() {
    let direct = Parameters {
        n_particles: 400,
        contact_force: false,
        dipole_far_every_steps: 1,
        ..Parameters::default()
    };
    let split = Parameters {
        dipole_far_every_steps: 25,
        ..direct.clone()
    };
    let sim = chained_sim(direct.clone());
    let err = relative_rms_error(&fresh_forces(&split, &sim), &fresh_forces(&direct, &sim));
    assert!(err < 1e-12, "{err:e}");
}

/// The largest relative rms difference between the forces of a run of `params` and the full
/// dipole sum at the same positions (`dipole_far_every_steps` = 1, recomputed from scratch), over
/// the steps 1..=`steps` that `sampled` picks.
fn worst_held_far_field_error(
    params: Parameters,
    steps: usize,
    sampled: impl Fn(usize) -> bool,
) -> f64 {
    let direct = Parameters {
        dipole_far_every_steps: 1,
        ..params.clone()
    };
    let mut sim = Simulation::new(params, None).unwrap();
    let mut worst: f64 = 0.0;
    for step in 1..=steps {
        sim.step().unwrap();
        if sampled(step) {
            worst = worst.max(relative_rms_error(
                sim.forces_n(),
                &fresh_forces(&direct, &sim),
            ));
        }
    }
    worst
}

#[test]
fn held_far_field_stays_within_1e_3_of_the_full_sum() {
    // Faithful 06-C05 dynamics with the far field recomputed every n steps (the default 100, and
    // 200): just before an update (n - 1 steps stale) the force error must stay below 1e-3 of the
    // rms force (the faithful path's accuracy target, `docs/speed-and-accuracy.md` "Targets"),
    // and holding longer must not be better.
    let mut worst_by_n = Vec::new();
    for every in [100u32, 200] {
        let params = Parameters {
            n_particles: 500,
            dipole_far_every_steps: every,
            integrator: IntegratorKind::Langevin,
            ..Parameters::default()
        };
        // Just before an update: n - 1 steps stale.
        let before_update = |step: usize| step % every as usize == every as usize - 1;
        let worst = worst_held_far_field_error(params, 1200, before_update);
        eprintln!("far field held {every} steps: stale error {worst:e} of the rms force");
        assert!(
            worst < 1e-3,
            "held {every} steps: stale far-field error {worst:e}"
        );
        assert!(worst > 0.0, "the comparison must see a stale far field");
        worst_by_n.push(worst);
    }
    assert!(worst_by_n[0] < worst_by_n[1], "{worst_by_n:?}");
}

#[test]
fn split_and_direct_trajectories_agree_without_noise() {
    let base = Parameters {
        n_particles: 200,
        brownian_force: false,
        volume_fraction: 0.02,
        dipole_far_every_steps: 1,
        integrator: IntegratorKind::Langevin,
        ..Parameters::default()
    };
    let mut a = Simulation::new(base.clone(), None).unwrap();
    let start = a.state().position_m.clone();
    let mut b = Simulation::new(
        Parameters {
            dipole_far_every_steps: 50,
            ..base
        },
        None,
    )
    .unwrap();
    for _ in 0..3000 {
        a.step().unwrap();
        b.step().unwrap();
    }
    let d = a.params().particle_diameter_m;
    let bx = *a.periodic_box();
    let worst = a
        .state()
        .position_m
        .iter()
        .zip(&b.state().position_m)
        .map(|(x, y)| bx.minimum_image(*x - *y).length())
        .fold(0.0, f64::max);
    let moved = a
        .state()
        .position_m
        .iter()
        .zip(&start)
        .map(|(x, y)| bx.minimum_image(*x - *y).length())
        .fold(0.0, f64::max);
    eprintln!(
        "largest displacement {:e} d_p, largest difference {:e} d_p",
        moved / d,
        worst / d
    );
    assert!(moved > 1e-3 * d, "the scene must move: {:e} d_p", moved / d);
    assert!(
        worst < 1e-3 * moved,
        "largest position difference {:e} d_p against a displacement of {:e} d_p",
        worst / d,
        moved / d
    );
}

#[test]
fn every_force_pass_obeys_newton_three() {
    // The pair forces are accumulated with Newton's third law in every path (direct and split
    // dipole sums, threaded parts, contact and EDL): the total force on the system is zero to
    // round-off, on a state with contacts and double-layer neighbours.
    for (far_every, threads, sigma) in [
        (1u32, 1usize, 0.0),
        (1, 2, 15e-3),
        (100, 1, 15e-3),
        (100, 3, 0.0),
    ] {
        let params = Parameters {
            n_particles: 300,
            dipole_far_every_steps: far_every,
            threads,
            surface_charge_c_per_m2: sigma,
            // The faithful force pass, which carries the contact and double-layer forces.
            integrator: IntegratorKind::Langevin,
            ..Parameters::default()
        };
        let sim = chained_sim(params.clone());
        let forces = fresh_forces(&params, &sim);
        let total: DVec3 = forces.iter().copied().sum();
        let scale: f64 = forces.iter().map(|f| f.length()).sum();
        assert!(scale > 0.0);
        assert!(
            total.length() < 1e-12 * scale,
            "far every {far_every}, {threads} threads, sigma {sigma}: {total}"
        );
    }
}

#[test]
fn held_far_field_of_the_hard_sphere_path_stays_within_1e_3_of_the_full_sum() {
    // The adaptive hard-sphere path holds the far field until a particle has moved
    // `dipole_far_max_drift_dp` (or 100 steps): from a random start, where singlets diffuse and
    // the drift check decides, the held far field must stay within 1e-3 of the rms force of the
    // full sum at every step, and a longer drift must be worse.
    let mut worst_by_drift = Vec::new();
    for drift_dp in [0.05, 0.1] {
        let params = Parameters {
            n_particles: 500,
            dipole_far_max_drift_dp: drift_dp,
            integrator: IntegratorKind::HardSphere,
            threads: 1,
            ..Parameters::default()
        };
        let worst = worst_held_far_field_error(params, 3000, |_| true);
        eprintln!(
            "hard-sphere far field held to {drift_dp} d_p of drift: error {worst:e} of the rms force"
        );
        worst_by_drift.push(worst);
    }
    assert!(worst_by_drift[1] < 1e-3, "{worst_by_drift:?}");
    assert!(worst_by_drift[0] < worst_by_drift[1], "{worst_by_drift:?}");
}
