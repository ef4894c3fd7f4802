//! The volume-fraction limit the presets state for a random start
//! ([`presets::MAX_RANDOM_VOLUME_FRACTION`]) is one the placement reaches: a preset at the limit
//! is accepted and placed for N = 200 and 3000 and several seeds, and one above it is refused
//! with the limit in the message (before, `volume_fraction = 0.5` was in the stated range and
//! failed only at placement, naming the preset instead of `--set`).

use coreshell_view::initial::random_positions_dp;
use coreshell_view::presets;

#[test]
fn the_stated_placement_limit_is_reached() {
    let phi = presets::MAX_RANDOM_VOLUME_FRACTION;
    for n in [200usize, 3000] {
        let box_dp = (std::f64::consts::PI * n as f64 / (6.0 * phi)).cbrt();
        for seed in 1..=4 {
            let placed = random_positions_dp(n, box_dp, seed);
            assert!(placed.is_ok(), "N = {n}, seed {seed}: {placed:?}");
        }
    }
    let mut preset = presets::load("06-C05").unwrap();
    presets::apply_set(&mut preset, &format!("volume_fraction={phi}")).unwrap();
    let e = presets::apply_set(&mut preset, "volume_fraction=0.36").unwrap_err();
    assert_eq!(e.source, "--set");
    assert!(e.message.contains(&format!("places at most {phi}")), "{e}");
}
