//! The particle-mesh Ewald far field (`forces::ewald`) against a plain Ewald sum and the replica
//! sum: the real-space kernel against finite differences, near + far forces on random and chained
//! states, momentum, and the threads contract.

mod common;

use common::{relative_rms_error, rms};
use coreshell_view::forces::dipole_switch::Switch;
use coreshell_view::forces::ewald::far_pair_kernel::FarPairKernel;
use coreshell_view::forces::ewald::pair_list::PairForce;
use coreshell_view::forces::ewald::real_space::{
    screened_parallel_dipole_energy, screened_parallel_dipole_force_on_j,
};
use coreshell_view::forces::{FarFieldCache, ForceField, magnetic};
use coreshell_view::initial::random_positions_dp;
use coreshell_view::model::{DipoleFarSum, Parameters, PeriodicBox, Species};
use coreshell_view::neighbours::NeighbourList;
use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use std::f64::consts::PI;

/// Box edge of `n` particles at the paper's volume fraction, d_p.
fn box_dp(n: usize) -> f64 {
    (PI * n as f64 / (6.0 * 0.0039)).cbrt()
}

/// Plain Ewald reciprocal forces for unit prefactor,
/// `(4 pi / V) sum_{k != 0} G(k) k Im(exp(i k.r_j) S*(k))`, `G = (k_z^2/k^2) exp(-k^2/4a^2)`,
/// over `|m_i| <= m_max` (k = 2 pi m / L).
fn plain_reciprocal_forces(pos: &[DVec3], l: f64, alpha: f64, m_max: i32) -> Vec<DVec3> {
    let n = pos.len();
    let w = 2.0 * PI / l;
    // exp(i w m x) for m = -m_max..=m_max, per particle and axis.
    let table = |axis: usize| -> Vec<Vec<(f64, f64)>> {
        pos.iter()
            .map(|p| {
                (-m_max..=m_max)
                    .map(|m| (w * m as f64 * p[axis]).sin_cos())
                    .map(|(s, c)| (c, s))
                    .collect()
            })
            .collect()
    };
    let (tx, ty, tz) = (table(0), table(1), table(2));
    let index = |m: i32| (m + m_max) as usize;
    let mut force = vec![DVec3::ZERO; n];
    let mut phase = vec![(0.0, 0.0); n];
    for mx in -m_max..=m_max {
        for my in -m_max..=m_max {
            for mz in 0..=m_max {
                // Half of k-space; -k contributes the same.
                if mz == 0 && (my < 0 || (my == 0 && mx <= 0)) {
                    continue;
                }
                let k = DVec3::new(mx as f64, my as f64, mz as f64) * w;
                let k2 = k.length_squared();
                let g = k.z * k.z / k2 * (-k2 / (4.0 * alpha * alpha)).exp();
                let (mut sr, mut si) = (0.0, 0.0);
                for j in 0..n {
                    let (a, b) = tx[j][index(mx)];
                    let (c, d) = ty[j][index(my)];
                    let (e, f) = tz[j][index(mz)];
                    let (re, im) = (a * c - b * d, a * d + b * c);
                    phase[j] = (re * e - im * f, re * f + im * e);
                    sr += phase[j].0;
                    si += phase[j].1;
                }
                let pre = 2.0 * 4.0 * PI / l.powi(3) * g;
                for j in 0..n {
                    let (re, im) = phase[j];
                    force[j] += k * (pre * (im * sr - re * si));
                }
            }
        }
    }
    force
}

/// Plain Ewald forces for unit prefactor (any length unit): real space over all minimum-image
/// pairs plus the reciprocal sum, with `a L = 11` (erfc(5.5) = 7e-15 at half the box) and
/// `|k| <= 2 pi m_max / L` with `k_max^2 / 4a^2 > 32`: converged to about 1e-10.
fn plain_ewald_forces(pos: &[DVec3], l: f64) -> Vec<DVec3> {
    let alpha = 11.0 / l;
    let m_max = (11.0 * alpha * l / (2.0 * PI)).ceil() as i32;
    let bx = PeriodicBox { length_m: l };
    let mut f = plain_reciprocal_forces(pos, l, alpha, m_max);
    for i in 0..pos.len() {
        for j in (i + 1)..pos.len() {
            let r = bx.minimum_image(pos[j] - pos[i]);
            let g = screened_parallel_dipole_force_on_j(1.0, alpha, r);
            f[j] += g;
            f[i] -= g;
        }
    }
    f
}

/// Parameters of a dipole-only force pass over `n` particles with the given far sum.
fn dipole_only(n: usize, far_sum: DipoleFarSum, threads: usize) -> Parameters {
    Parameters {
        n_particles: n,
        contact_force: false,
        dipole_far_sum: far_sum,
        threads,
        ..Parameters::default()
    }
}

/// The near + far dipole forces of `params` at positions given in d_p, in units of P / d_p^4.
fn force_pass_dp(params: &Parameters, pos_dp: &[DVec3]) -> Vec<DVec3> {
    let d = params.particle_diameter_m;
    let bx = PeriodicBox::for_volume_fraction(pos_dp.len(), d, params.volume_fraction);
    let field = ForceField::new(params, &Species::from_parameters(params));
    let pos: Vec<DVec3> = pos_dp.iter().map(|p| *p * d).collect();
    let mut nlist = NeighbourList::new(field.short_range_m(), 0.1 * d);
    nlist.rebuild(&pos, &bx);
    let mut out = vec![DVec3::ZERO; pos.len()];
    field.compute(&pos, &bx, &nlist, &mut FarFieldCache::default(), &mut out);
    let unit = field.pair.dipole_prefactor / d.powi(4);
    out.iter().map(|f| *f / unit).collect()
}

/// Straight head-to-tail chains along z (1.001 d_p apart) of lengths 2 to 12, then singlets, to
/// `n` particles, no two particles of different chains closer than 1.05 d_p.
fn chained_state(n: usize, l: f64, seed: u64) -> (Vec<DVec3>, Vec<usize>) {
    let bx = PeriodicBox { length_m: l };
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut pos: Vec<DVec3> = Vec::new();
    let mut singlets = Vec::new();
    let mut length = 12;
    while pos.len() < n {
        let len = length.min(n - pos.len());
        let head = DVec3::new(rng.random(), rng.random(), rng.random()) * l;
        let chain: Vec<DVec3> = (0..len)
            .map(|k| bx.wrap(head + DVec3::Z * 1.001 * k as f64).0)
            .collect();
        let clear = chain.iter().all(|c| {
            pos.iter()
                .all(|p| bx.minimum_image(*c - *p).length() > 1.05)
        });
        if clear {
            if len == 1 {
                singlets.push(pos.len());
            }
            pos.extend(chain);
            if pos.len() > n / 2 {
                length = 1;
            } else if length > 2 {
                length -= 1;
            } else {
                length = 12;
            }
        }
    }
    (pos, singlets)
}

#[test]
fn real_space_kernel_is_minus_the_gradient_of_its_energy() {
    let alpha = 0.24;
    let h = 1e-6;
    for r in [
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(0.7, -0.2, 0.8),
        DVec3::new(3.0, 1.0, -2.5),
        DVec3::new(-6.0, 4.0, 7.0),
        DVec3::new(1.0, 9.0, 0.5),
    ] {
        let u = |x: DVec3| screened_parallel_dipole_energy(1.0, alpha, x);
        let step = h * r.length();
        let fd = -DVec3::new(
            (u(r + DVec3::X * step) - u(r - DVec3::X * step)) / (2.0 * step),
            (u(r + DVec3::Y * step) - u(r - DVec3::Y * step)) / (2.0 * step),
            (u(r + DVec3::Z * step) - u(r - DVec3::Z * step)) / (2.0 * step),
        );
        let f = screened_parallel_dipole_force_on_j(1.0, alpha, r);
        let bare = magnetic::parallel_dipole_force_on_j(1.0, r).length();
        assert!((f - fd).length() < 1e-7 * bare, "r {r}: {f} vs {fd}");
    }
}

#[test]
fn far_pair_kernel_is_the_screened_pair_minus_the_switched_near_pair() {
    let (alpha, cutoff) = (0.24, 11.5);
    let switch = Switch {
        inner_m: 3.0,
        outer_m: 4.0,
    };
    let kernel = FarPairKernel::new(1.0, alpha, cutoff, switch);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
    let mut worst: f64 = 0.0;
    for _ in 0..20000 {
        let dir = DVec3::new(rng.random(), rng.random(), rng.random()) - 0.5;
        let r = dir.normalize() * rng.random_range(0.9..cutoff);
        let near = switch.near_weight(r.length()) * magnetic::parallel_dipole_force_on_j(1.0, r);
        let expected = screened_parallel_dipole_force_on_j(1.0, alpha, r) - near;
        let scale = magnetic::parallel_dipole_force_on_j(1.0, r).length();
        worst = worst.max((kernel.force_on_j(r) - expected).length() / scale);
    }
    println!("far pair kernel: largest error {worst:.1e} of the bare pair force");
    assert!(worst < 5e-8, "{worst:e}");
}

#[test]
fn near_plus_spme_far_matches_plain_ewald_on_a_random_state() {
    let n = 500;
    let l = box_dp(n);
    let pos = random_positions_dp(n, l, 5).unwrap();
    let reference = plain_ewald_forces(&pos, l);
    // The reference is the limit of the image sums: their error falls as the cube grows.
    let bx = PeriodicBox { length_m: l };
    let replica: Vec<f64> = [1, 3]
        .map(|shells| {
            relative_rms_error(
                &magnetic::replica_sum_forces(1.0, &pos, &bx, shells),
                &reference,
            )
        })
        .to_vec();
    assert!(
        replica[1] < 5e-6 && replica[1] < 0.3 * replica[0],
        "{replica:?}"
    );

    let ewald = force_pass_dp(&dipole_only(n, DipoleFarSum::Ewald, 1), &pos);
    let minimum_image = force_pass_dp(&dipole_only(n, DipoleFarSum::MinimumImage, 1), &pos);
    let err = relative_rms_error(&ewald, &reference);
    let err_mi = relative_rms_error(&minimum_image, &reference);
    println!(
        "random: SPME {err:.2e}, minimum image {err_mi:.2e}, replica n=1 {:.2e}, n=3 {:.2e}",
        replica[0], replica[1]
    );
    assert!(err <= 1e-4, "SPME vs plain Ewald: {err:e}");
    assert!(err < 0.5 * err_mi);

    // Momentum: the mesh interpolation breaks Newton's third law slightly.
    let net = ewald.iter().sum::<DVec3>().length() / (n as f64 * rms(&ewald));
    println!("random: |sum F| / (N F_rms) = {net:.2e}");
    assert!(net < 1e-5, "{net:e}");
}

#[test]
fn near_plus_spme_far_matches_plain_ewald_on_chains_and_singlets() {
    let n = 500;
    let l = box_dp(n);
    let (pos, singlets) = chained_state(n, l, 11);
    let reference = plain_ewald_forces(&pos, l);
    let ewald = force_pass_dp(&dipole_only(n, DipoleFarSum::Ewald, 1), &pos);
    let err = relative_rms_error(&ewald, &reference);
    let pick = |f: &[DVec3]| singlets.iter().map(|&i| f[i]).collect::<Vec<_>>();
    let err_singlets = relative_rms_error(&pick(&ewald), &pick(&reference));
    let net = ewald.iter().sum::<DVec3>().length() / (n as f64 * rms(&ewald));
    println!(
        "chains: SPME {err:.2e} ({} singlets: {err_singlets:.2e} of their rms force), |sum F| / (N F_rms) = {net:.2e}",
        singlets.len()
    );
    assert!(err <= 1e-4, "{err:e}");
    assert!(err_singlets <= 1e-3, "{err_singlets:e}");
    assert!(net < 1e-5, "{net:e}");
}

/// The size `auto` hands to the Ewald sum (from 2,000 particles): its mesh and splitting are chosen
/// for the box of each N, so the accuracy at 500 particles says nothing about them. A random state
/// and chains with singlets (where the minimum image misses the chains' periodic images).
#[test]
fn auto_at_4000_particles_is_the_ewald_sum_and_matches_plain_ewald() {
    let n = 4000;
    assert!(DipoleFarSum::Auto.uses_ewald(n));
    let l = box_dp(n);
    let random = random_positions_dp(n, l, 13).unwrap();
    let (chains, singlets) = chained_state(n, l, 17);
    for (name, pos) in [("random", &random), ("chains", &chains)] {
        let reference = plain_ewald_forces(pos, l);
        let auto = force_pass_dp(&dipole_only(n, DipoleFarSum::Auto, 2), pos);
        let minimum_image = force_pass_dp(&dipole_only(n, DipoleFarSum::MinimumImage, 2), pos);
        let err = relative_rms_error(&auto, &reference);
        let err_mi = relative_rms_error(&minimum_image, &reference);
        let net = auto.iter().sum::<DVec3>().length() / (n as f64 * rms(&auto));
        println!(
            "{n} particles, {name}: auto (SPME) {err:.2e}, minimum image {err_mi:.2e}, |sum F| / (N F_rms) = {net:.2e}"
        );
        assert!(err <= 1e-4, "{name}: auto vs plain Ewald: {err:e}");
        assert!(net < 1e-5, "{name}: {net:e}");
        if name == "chains" {
            let pick = |f: &[DVec3]| singlets.iter().map(|&i| f[i]).collect::<Vec<_>>();
            let err_singlets = relative_rms_error(&pick(&auto), &pick(&reference));
            let mi_singlets = relative_rms_error(&pick(&minimum_image), &pick(&reference));
            println!(
                "  {} singlets: auto {err_singlets:.2e}, minimum image {mi_singlets:.2e} of their rms force",
                singlets.len()
            );
            assert!(err_singlets <= 1e-3, "{err_singlets:e}");
            assert!(
                err < err_mi,
                "{err:e} against the minimum image's {err_mi:e}"
            );
        }
    }
}

#[test]
fn ewald_ignores_the_thread_count_and_auto_keeps_small_runs_on_the_minimum_image() {
    let n = 600;
    let pos = random_positions_dp(n, box_dp(n), 8).unwrap();
    let one = force_pass_dp(&dipole_only(n, DipoleFarSum::Ewald, 1), &pos);
    let two = force_pass_dp(&dipole_only(n, DipoleFarSum::Ewald, 2), &pos);
    assert_eq!(one, two);
    for threads in [1, 2] {
        let auto = force_pass_dp(&dipole_only(n, DipoleFarSum::Auto, threads), &pos);
        let mi = force_pass_dp(&dipole_only(n, DipoleFarSum::MinimumImage, threads), &pos);
        assert_eq!(auto, mi);
    }
    assert!(DipoleFarSum::Auto.uses_ewald(DipoleFarSum::AUTO_EWALD_FROM_N));
    assert!(!DipoleFarSum::Auto.uses_ewald(DipoleFarSum::AUTO_EWALD_FROM_N - 1));
}
