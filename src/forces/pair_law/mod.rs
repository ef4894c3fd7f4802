//! The stiff normal force of one pair as a function of its surface gap: Hertz contact (eq. 2)
//! plus the double layer (eq. 5), for the integrator that treats them implicitly and for the
//! Boltzmann statistics of a loaded pair.
//!
//! With the surface gap `g = r - 2R` (negative: an overlap `delta = -g`):
//!
//! * `f(g) = F_EDL(2R + g)` for `0 <= g < g_cut`, `0` beyond the EDL cut-off `g_cut`,
//! * `f(g) = F_EDL(2R + g) + k_H delta^(3/2)` for an overlap,
//!
//! positive = repulsive. `f` never increases with `g`; with the double layer on it strictly
//! decreases up to the cut-off, so a load `0 < L < f(0)` has one gap `f^-1(L)`. The stiffness is
//! `k(g) = -df/dg >= 0`, and it never increases with `g` either (`f` is convex: the double
//! layer's `exp(-kappa g) (1 + kappa r) / r^2` and Hertz's `delta^(3/2)` are, the continuation
//! beyond the cap is linear, and the force is zero beyond the cut-off), so a pair is at most as
//! stiff over a stretch of gaps as at its nearest end and the energy `U(g) = int_g^g_cut f` (the EDL energy shifted to zero at
//! the cut-off, so `U` is continuous; the force pass cuts the EDL at the same distance).
//!
//! Beyond the overlap cap `delta_c = min(0.02 d, 20 / kappa)`, far deeper than any resolved step
//! reaches (the EDL force there is `e^20` times its contact value), the force continues linearly
//! with the stiffness at the cap, so that an implicit solver's trial overlaps stay finite. Units:
//! m, N, N/m, J.

mod inverse;

pub use inverse::{InverseTolerance, LoadPoint};

use super::{contact, edl};
use crate::model::PairConstants;

/// The Hertz + EDL law of identical spheres, with the constants of its inversion
/// ([`Self::load_point_near`]) computed once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairLaw {
    /// Contact distance 2R, m.
    contact_distance_m: f64,
    /// Hertz prefactor `(4/3) E* sqrt(R*)`, N/m^(3/2) (0: no contact force).
    hertz_prefactor: f64,
    /// EDL prefactor (see [`edl`]), N m^2 (0: no double layer).
    edl_prefactor: f64,
    /// Inverse Debye length, 1/m.
    kappa_per_m: f64,
    /// Centre distance beyond which the EDL is cut, m.
    edl_cutoff_distance_m: f64,
    /// The gap at the overlap cap (negative), m.
    cap_gap_m: f64,
    /// The force and the stiffness at the cap, N and N/m.
    force_at_cap_n: f64,
    stiffness_at_cap: f64,
    /// The force at contact (the EDL's; 0 without it), N.
    force_at_contact_n: f64,
    /// `ln` of the EDL prefactor and of the EDL force just inside the cut-off (both -inf
    /// without the double layer).
    ln_edl_prefactor: f64,
    ln_force_at_range_end: f64,
}

/// The overlap cap in particle diameters, and in Debye lengths when the EDL is on.
const CAP_DIAMETERS: f64 = 0.02;
const CAP_DEBYE_LENGTHS: f64 = 20.0;

impl PairLaw {
    /// The law of the pair constants, with each part on or off.
    pub fn new(c: &PairConstants, contact_on: bool, edl_on: bool) -> Self {
        Self::from_parts(
            c.contact_distance_m,
            if contact_on { c.hertz_prefactor } else { 0.0 },
            if edl_on { c.edl_prefactor } else { 0.0 },
            c.kappa_per_m,
            if edl_on {
                c.edl_cutoff_distance_m
            } else {
                c.contact_distance_m
            },
        )
    }

    /// The law of contact distance `2R` (m), Hertz prefactor (N/m^(3/2); 0: no contact force),
    /// EDL prefactor (N m^2; 0: no double layer), inverse Debye length (1/m) and EDL cut-off
    /// centre distance (m).
    pub fn from_parts(
        contact_distance_m: f64,
        hertz_prefactor: f64,
        edl_prefactor: f64,
        kappa_per_m: f64,
        edl_cutoff_distance_m: f64,
    ) -> Self {
        let mut law = Self {
            contact_distance_m,
            hertz_prefactor,
            edl_prefactor,
            kappa_per_m,
            edl_cutoff_distance_m,
            cap_gap_m: 0.0,
            force_at_cap_n: 0.0,
            stiffness_at_cap: 0.0,
            force_at_contact_n: 0.0,
            ln_edl_prefactor: f64::NEG_INFINITY,
            ln_force_at_range_end: f64::NEG_INFINITY,
        };
        let mut cap = CAP_DIAMETERS * contact_distance_m;
        if law.has_edl() {
            cap = cap.min(CAP_DEBYE_LENGTHS / kappa_per_m);
        }
        law.cap_gap_m = -cap;
        law.force_at_cap_n = law.uncapped_force_n(-cap);
        law.stiffness_at_cap = law.uncapped_stiffness(-cap);
        law.force_at_contact_n = law.uncapped_force_n(0.0);
        if law.has_edl() {
            law.ln_edl_prefactor = edl_prefactor.ln();
            let range = law.range_m();
            if range > 0.0 {
                let r = contact_distance_m + range;
                law.ln_force_at_range_end =
                    edl::edl_force_n(edl_prefactor, kappa_per_m, contact_distance_m, r).ln();
            }
        }
        law
    }

    /// Contact distance 2R, m.
    pub fn contact_distance_m(&self) -> f64 {
        self.contact_distance_m
    }

    /// True when the double layer acts.
    pub fn has_edl(&self) -> bool {
        self.edl_prefactor > 0.0
    }

    /// The gap beyond which the force is zero, m.
    pub fn range_m(&self) -> f64 {
        (self.edl_cutoff_distance_m - self.contact_distance_m).max(0.0)
    }

    /// The gap at the overlap cap (negative), m.
    pub fn cap_gap_m(&self) -> f64 {
        self.cap_gap_m
    }

    /// The repulsive force `f(g)`, N.
    #[inline]
    pub fn force_n(&self, gap_m: f64) -> f64 {
        let cap = self.cap_gap_m;
        if gap_m < cap {
            return self.force_at_cap_n + self.stiffness_at_cap * (cap - gap_m);
        }
        self.uncapped_force_n(gap_m)
    }

    /// The stiffness `k(g) = -df/dg`, N/m.
    #[inline]
    pub fn stiffness_n_per_m(&self, gap_m: f64) -> f64 {
        if gap_m < self.cap_gap_m {
            return self.stiffness_at_cap;
        }
        self.uncapped_stiffness(gap_m)
    }

    /// The force and the stiffness together (one exponential), (N, N/m).
    #[inline]
    pub fn force_and_stiffness(&self, gap_m: f64) -> (f64, f64) {
        let cap = self.cap_gap_m;
        if gap_m < cap {
            let k = self.stiffness_at_cap;
            return (self.force_at_cap_n + k * (cap - gap_m), k);
        }
        let g = gap_m;
        let r = self.contact_distance_m + g;
        let (mut f, mut k) = (0.0, 0.0);
        if self.edl_prefactor > 0.0 && r < self.edl_cutoff_distance_m {
            let kappa = self.kappa_per_m;
            let edl = edl::edl_force_n(self.edl_prefactor, kappa, self.contact_distance_m, r);
            f += edl;
            k += edl * (kappa - kappa / (1.0 + kappa * r) + 2.0 / r);
        }
        if g < 0.0 {
            let root = (-g).sqrt();
            f += self.hertz_prefactor * (-g) * root;
            k += 1.5 * self.hertz_prefactor * root;
        }
        (f, k)
    }

    /// The energy `U(g)`, J (zero beyond the range).
    pub fn energy_j(&self, gap_m: f64) -> f64 {
        let cap = self.cap_gap_m;
        if gap_m < cap {
            let depth = cap - gap_m;
            return self.uncapped_energy_j(cap)
                + depth * (self.force_at_cap_n + 0.5 * self.stiffness_at_cap * depth);
        }
        self.uncapped_energy_j(gap_m)
    }

    #[inline]
    fn uncapped_force_n(&self, gap_m: f64) -> f64 {
        let r = self.contact_distance_m + gap_m;
        let mut f = 0.0;
        if self.edl_prefactor > 0.0 && r < self.edl_cutoff_distance_m {
            f += edl::edl_force_n(
                self.edl_prefactor,
                self.kappa_per_m,
                self.contact_distance_m,
                r,
            );
        }
        if gap_m < 0.0 {
            f += contact::hertz_force_n(self.hertz_prefactor, -gap_m);
        }
        f
    }

    #[inline]
    fn uncapped_stiffness(&self, gap_m: f64) -> f64 {
        let r = self.contact_distance_m + gap_m;
        let mut k = 0.0;
        if self.edl_prefactor > 0.0 && r < self.edl_cutoff_distance_m {
            let kappa = self.kappa_per_m;
            let f = edl::edl_force_n(self.edl_prefactor, kappa, self.contact_distance_m, r);
            // f = P exp(-kappa (r - 2R)) (1 + kappa r) / r^2.
            k += f * (kappa - kappa / (1.0 + kappa * r) + 2.0 / r);
        }
        if gap_m < 0.0 {
            k += 1.5 * self.hertz_prefactor * (-gap_m).sqrt();
        }
        k
    }

    fn uncapped_energy_j(&self, gap_m: f64) -> f64 {
        let r = self.contact_distance_m + gap_m;
        let mut u = 0.0;
        if self.edl_prefactor > 0.0 && r < self.edl_cutoff_distance_m {
            let at = |r| {
                edl::edl_energy_j(
                    self.edl_prefactor,
                    self.kappa_per_m,
                    self.contact_distance_m,
                    r,
                )
            };
            u += at(r) - at(self.edl_cutoff_distance_m);
        }
        if gap_m < 0.0 {
            u += contact::hertz_energy_j(self.hertz_prefactor, -gap_m);
        }
        u
    }

    /// The gap at which the force equals `load_n > 0`, to round-off (within
    /// [`Self::round_off_gap_m`]), from a nearby gap `guess_m` ([`Self::load_point_near`]), m.
    pub fn gap_for_load_near_m(&self, load_n: f64, guess_m: f64) -> f64 {
        let tolerance = InverseTolerance {
            gap_m: self.round_off_gap_m(),
            relative_force: 0.0,
        };
        self.invert(load_n, guess_m, tolerance).1
    }

    /// The gap tolerance of [`Self::gap_for_load_near_m`]: `1e-8` of the contact distance or of
    /// a micrometre, whichever is less, m.
    pub fn round_off_gap_m(&self) -> f64 {
        1e-8 * self.contact_distance_m.min(1e-6)
    }

    /// The gap at which the force equals `load_n > 0` (bisection to round-off), m: the
    /// reference the Newton inversion is tested against. Loads the law never reaches (a law
    /// without the EDL or contact) give the nearest end of the search.
    pub fn gap_for_load_m(&self, load_n: f64) -> f64 {
        let mut hi = self.range_m();
        let mut lo = -0.1 * self.contact_distance_m;
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if self.force_n(mid) > load_n {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> PairLaw {
        PairLaw::from_parts(
            6e-7,
            4.0 / 3.0 * 3.7e10 * (1.5e-7f64).sqrt(),
            3.6e-22,
            1.0 / 3e-9,
            6e-7 + 36e-9,
        )
    }

    #[test]
    fn stiffness_is_minus_the_derivative_of_the_force_and_force_minus_that_of_the_energy() {
        let l = law();
        for g in [-1e-7f64, -2e-10, -1e-11, 1e-10, 1e-9, 3e-9, 2e-8] {
            // Not below 1e-15 m: the gap passes through r = 2R + g (round-off 1e-22 m).
            let h = (1e-6 * g.abs()).max(1e-15);
            let k_fd = -(l.force_n(g + h) - l.force_n(g - h)) / (2.0 * h);
            let f_fd = -(l.energy_j(g + h) - l.energy_j(g - h)) / (2.0 * h);
            let k = l.stiffness_n_per_m(g);
            assert!((k_fd - k).abs() <= 1e-6 * k_fd.abs(), "{g}: {k_fd} {k}");
            assert_eq!(l.force_and_stiffness(g), (l.force_n(g), k), "{g}");
            assert!(
                (f_fd - l.force_n(g)).abs() <= 1e-6 * f_fd.abs(),
                "{g}: {f_fd} {}",
                l.force_n(g)
            );
        }
    }

    /// The implicit step tells a weak pair from its stiffness at the nearer end of its step
    /// alone (`crate::integrate::stiff_pairs`), which needs `k` non-increasing in the gap.
    #[test]
    fn the_stiffness_never_increases_with_the_gap() {
        for l in [
            law(),
            large_particle_law(),
            PairLaw::from_parts(6e-7, 0.0, 3.6e-22, 1.0 / 3e-9, 6e-7 + 36e-9),
            PairLaw::from_parts(
                6e-7,
                4.0 / 3.0 * 3.7e10 * (1.5e-7f64).sqrt(),
                0.0,
                1.0,
                6e-7,
            ),
        ] {
            let (lo, hi) = (1.5 * l.cap_gap_m(), 1.2 * l.range_m().max(1e-9));
            let n = 200_000;
            let mut last = f64::INFINITY;
            for k in 0..=n {
                let g = lo + (hi - lo) * k as f64 / n as f64;
                let stiffness = l.stiffness_n_per_m(g);
                assert!(
                    stiffness >= 0.0 && stiffness <= last,
                    "{l:?} at {g:e}: {stiffness:e} after {last:e}"
                );
                last = stiffness;
            }
        }
    }

    #[test]
    fn the_energy_vanishes_at_the_cut_off_and_the_gap_inverts_the_force() {
        let l = law();
        assert!(l.energy_j(l.range_m() * (1.0 - 1e-12)).abs() < 1e-12 * l.energy_j(0.0));
        assert_eq!(l.force_n(l.range_m() * 1.01), 0.0);
        for g in [-1e-10, 0.5e-9, 2.5e-9, 1e-8] {
            let back = l.gap_for_load_m(l.force_n(g));
            assert!((back - g).abs() < 1e-15, "{g} {back}");
            let near = l.gap_for_load_near_m(l.force_n(g), g + 0.3e-9);
            assert!((near - g).abs() < 1e-15, "{g} {near}");
        }
    }

    /// 41-C40 at 20 mC/m^2: d = 4.1 um, kappa^-1 = 3 nm, the EDL force at contact 2.2e-8 N, far
    /// below the magnetic loads of its chains.
    fn large_particle_law() -> PairLaw {
        let d = 4.1e-6;
        let kappa = 1.0 / 3e-9;
        PairLaw::from_parts(
            d,
            4.0 / 3.0 * 3.7e10 * (0.25 * d).sqrt(),
            2.2e-8 * d * d / (1.0 + kappa * d),
            kappa,
            d + 36e-9,
        )
    }

    #[test]
    fn a_load_above_the_contact_edl_force_inverts_to_its_overlap_from_any_guess() {
        // Regression: unguarded Newton on ln f cycled between the EDL and Hertz branches for
        // these loads and returned a gap whose force was an eighth of the load.
        let l = large_particle_law();
        let at_contact = l.force_n(0.0);
        assert!((at_contact / 2.2e-8 - 1.0).abs() < 1e-9);
        for load in [
            1.5 * at_contact,
            2.0 * at_contact,
            1e2 * at_contact,
            1e4 * at_contact,
        ] {
            let reference = l.gap_for_load_m(load);
            assert!(reference < 0.0, "{load}: {reference}");
            for guess in [4.18e-9, 1e-9, 0.0, -2e-9, -3e-8, 2e-8] {
                let g = l.gap_for_load_near_m(load, guess);
                assert!(
                    (l.force_n(g) / load - 1.0).abs() < 1e-9,
                    "load {load:e} from {guess:e}: gap {g:e}, force {:e}",
                    l.force_n(g)
                );
                assert!((g - reference).abs() < 1e-14, "{g} {reference}");
            }
        }
        // Below the contact force the root is in the well, reached from an overlap too.
        let load = 0.3 * at_contact;
        let g = l.gap_for_load_near_m(load, -2e-9);
        assert!(g > 0.0 && (l.force_n(g) / load - 1.0).abs() < 1e-9, "{g}");
    }
}
