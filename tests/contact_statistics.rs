//! The faithful path gets the paper's contact statistics right (`docs/model.md` §14): with the
//! real 70 GPa modulus a magnetically bonded pair spends part of its time with a small positive
//! gap. The fraction of time it is overlapped (a contact by the paper's definition) must match the
//! Boltzmann weight of U(delta) = -F delta + (8/15) E* sqrt(R*) delta^(5/2) for an overlap
//! delta > 0 and U(h) = F h for a gap h > 0, with F the head-to-tail pull at contact.

mod common;

use common::boltzmann::overlap_probability;
use coreshell_view::model::{PairConstants, Parameters, Species};
use coreshell_view::sweep::thermal::measure_pair;

/// The sampled overlapped fraction of a bonded pair (the reproduction report's own sampler: the
/// faithful path, seed 11, 40 batches of 100 momentum times), its standard error, and the
/// Boltzmann weight computed here, independently of the library's `ThermalBond`.
fn sampled_overlap_fraction(dp_um: f64, dc_um: f64) -> (f64, f64, f64) {
    let params = Parameters {
        particle_diameter_m: dp_um * 1e-6,
        core_diameter_m: dc_um * 1e-6,
        ..Parameters::default()
    };
    let s = Species::from_parameters(&params);
    let c = PairConstants::new(&params, &s);
    let f = c.head_to_tail_contact_force_n();
    let expected = overlap_probability(f, c.hertz_prefactor, params.thermal_energy_j());
    let m = measure_pair(dp_um, dc_um, 11).unwrap();
    // Two quadratures of one integral: they agree to about 1e-5.
    assert!(
        (m.load.p_contact - expected).abs() < 1e-4,
        "the library's Boltzmann weight {} against this test's {expected}",
        m.load.p_contact
    );
    (m.fraction, m.se, expected)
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
