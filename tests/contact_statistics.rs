//! The faithful path gets the paper's contact statistics right (`docs/model.md` §14): with the
//! real 70 GPa modulus a magnetically bonded pair spends part of its time with a small positive
//! gap. The fraction of time it is overlapped (a contact by the paper's definition) must match the
//! Boltzmann weight of U(delta) = -F delta + (8/15) E* sqrt(R*) delta^(5/2) for an overlap
//! delta > 0 and U(h) = F h for a gap h > 0, with F the head-to-tail pull at contact.

mod common;

use common::boltzmann::overlap_probability;
use coreshell_view::model::{IntegratorKind, PairConstants, Parameters, Species};
use coreshell_view::simulation::Simulation;
use glam::DVec3;

fn sampled_overlap_fraction(dp_um: f64, dc_um: f64) -> (f64, f64, f64) {
    let params = Parameters {
        particle_diameter_m: dp_um * 1e-6,
        core_diameter_m: dc_um * 1e-6,
        n_particles: 2,
        volume_fraction: 1e-5,
        dipole_far_every_steps: 1,
        integrator: IntegratorKind::Langevin,
        seed: 11,
        ..Parameters::default()
    };
    let s = Species::from_parameters(&params);
    let c = PairConstants::new(&params, &s);
    let f = c.head_to_tail_contact_force_n();
    let expected = overlap_probability(f, c.hertz_prefactor, params.thermal_energy_j());
    let start = [DVec3::new(20.0, 20.0, 20.0), DVec3::new(20.0, 20.0, 21.0)];
    let mut sim = Simulation::new(params, Some(&start)).unwrap();
    let d = c.contact_distance_m;
    // Decorrelation: the bond relaxes on tau_p (weak drag), about 230 steps here.
    let tau_steps = (s.momentum_time_s() / sim.dt_s()).ceil() as usize;
    for _ in 0..20 * tau_steps {
        sim.step().unwrap();
    }
    let batches = 40;
    let per_batch = 100 * tau_steps;
    let mut fractions = Vec::with_capacity(batches);
    for _ in 0..batches {
        let mut inside = 0usize;
        let mut samples = 0usize;
        for k in 0..per_batch {
            sim.step().unwrap();
            if k % 5 == 0 {
                let r = sim
                    .periodic_box()
                    .minimum_image(sim.state().position_m[1] - sim.state().position_m[0])
                    .length();
                inside += usize::from(r < d);
                samples += 1;
            }
        }
        fractions.push(inside as f64 / samples as f64);
    }
    let mean = fractions.iter().sum::<f64>() / batches as f64;
    let var = fractions.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (batches as f64 - 1.0);
    (mean, (var / batches as f64).sqrt(), expected)
}

#[test]
fn thermally_open_bonds_follow_the_boltzmann_weight() {
    // 06-C05 (thin shell): the bond is mostly closed; 10-C05 (RST 0.5): open a good part of the time.
    for (dp, dc) in [(0.6, 0.5), (1.0, 0.5)] {
        let (p, se, expected) = sampled_overlap_fraction(dp, dc);
        eprintln!("{dp}/{dc}: overlapped {p:.4} +- {se:.4}, Boltzmann {expected:.4}");
        assert!(
            expected > 0.05 && expected < 0.99,
            "a regime where the bond really opens: {expected}"
        );
        assert!(
            (p - expected).abs() < 4.0 * se + 0.005,
            "{dp}/{dc}: {p} +- {se} vs {expected}"
        );
    }
}
