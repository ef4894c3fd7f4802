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
//! `k(g) = -df/dg >= 0` and the energy `U(g) = int_g^g_cut f` (the EDL energy shifted to zero at
//! the cut-off, so `U` is continuous; the force pass cuts the EDL at the same distance).
//!
//! Beyond the overlap cap `delta_c = min(0.02 d, 20 / kappa)`, far deeper than any resolved step
//! reaches (the EDL force there is `e^20` times its contact value), the force continues linearly
//! with the stiffness at the cap, so that an implicit solver's trial overlaps stay finite. Units:
//! m, N, N/m, J.

use super::{contact, edl};
use crate::model::PairConstants;

/// The Hertz + EDL law of identical spheres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairLaw {
    /// Contact distance 2R, m.
    pub contact_distance_m: f64,
    /// Hertz prefactor `(4/3) E* sqrt(R*)`, N/m^(3/2) (0: no contact force).
    pub hertz_prefactor: f64,
    /// EDL prefactor (see [`edl`]), N m^2 (0: no double layer).
    pub edl_prefactor: f64,
    /// Inverse Debye length, 1/m.
    pub kappa_per_m: f64,
    /// Centre distance beyond which the EDL is cut, m.
    pub edl_cutoff_distance_m: f64,
}

/// The overlap cap in particle diameters, and in Debye lengths when the EDL is on.
const CAP_DIAMETERS: f64 = 0.02;
const CAP_DEBYE_LENGTHS: f64 = 20.0;

impl PairLaw {
    /// The law of the pair constants, with each part on or off.
    pub fn new(c: &PairConstants, contact_on: bool, edl_on: bool) -> Self {
        Self {
            contact_distance_m: c.contact_distance_m,
            hertz_prefactor: if contact_on { c.hertz_prefactor } else { 0.0 },
            edl_prefactor: if edl_on { c.edl_prefactor } else { 0.0 },
            kappa_per_m: c.kappa_per_m,
            edl_cutoff_distance_m: if edl_on {
                c.edl_cutoff_distance_m
            } else {
                c.contact_distance_m
            },
        }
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
        let mut cap = CAP_DIAMETERS * self.contact_distance_m;
        if self.has_edl() {
            cap = cap.min(CAP_DEBYE_LENGTHS / self.kappa_per_m);
        }
        -cap
    }

    /// The repulsive force `f(g)`, N.
    #[inline]
    pub fn force_n(&self, gap_m: f64) -> f64 {
        let cap = self.cap_gap_m();
        if gap_m < cap {
            return self.uncapped_force_n(cap) + self.uncapped_stiffness(cap) * (cap - gap_m);
        }
        self.uncapped_force_n(gap_m)
    }

    /// The stiffness `k(g) = -df/dg`, N/m.
    #[inline]
    pub fn stiffness_n_per_m(&self, gap_m: f64) -> f64 {
        self.uncapped_stiffness(gap_m.max(self.cap_gap_m()))
    }

    /// The force and the stiffness together (one exponential), (N, N/m).
    #[inline]
    pub fn force_and_stiffness(&self, gap_m: f64) -> (f64, f64) {
        let cap = self.cap_gap_m();
        let g = gap_m.max(cap);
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
        if gap_m < cap {
            f += k * (cap - gap_m);
        }
        (f, k)
    }

    /// The energy `U(g)`, J (zero beyond the range).
    pub fn energy_j(&self, gap_m: f64) -> f64 {
        let cap = self.cap_gap_m();
        if gap_m < cap {
            let depth = cap - gap_m;
            return self.uncapped_energy_j(cap)
                + depth
                    * (self.uncapped_force_n(cap) + 0.5 * self.uncapped_stiffness(cap) * depth);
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

    /// The gap at which the force equals `load_n > 0`, by Newton's method on `ln f` from `guess_m`
    /// (a few iterations from a nearby gap: `ln f` is nearly linear in the EDL well), falling
    /// back to [`Self::gap_for_load_m`] for loads outside the law's range. m.
    ///
    /// The Newton steps are safeguarded by the bracket of the root that the evaluations give (`f`
    /// decreases with `g`): a step that leaves it is replaced by bisection. Without the bracket,
    /// a load above the EDL force at contact (the root is then an overlap) can make Newton cycle
    /// between the two branches of `ln f`, the EDL's straight line and the Hertz logarithm, and
    /// stop at a gap whose force is far from the load (a regression test below).
    pub fn gap_for_load_near_m(&self, load_n: f64, guess_m: f64) -> f64 {
        let tolerance_m = 1e-8 * self.contact_distance_m.min(1e-6);
        // f(lo) > load >= f(hi), from the search range of `gap_for_load_m`.
        let (mut lo, mut hi) = (-0.1 * self.contact_distance_m, self.range_m());
        if self.force_n(lo) <= load_n || lo >= hi {
            return self.gap_for_load_m(load_n);
        }
        let mut g = guess_m.clamp(lo, hi);
        for _ in 0..100 {
            let (f, k) = self.force_and_stiffness(g);
            if f > load_n {
                lo = g;
            } else {
                hi = g;
            }
            if f <= 0.0 || k <= 0.0 {
                g = 0.5 * (lo + hi);
                continue;
            }
            let newton = g + (f / load_n).ln() * f / k;
            let next = if newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            let step = next - g;
            g = next;
            // Quadratic convergence: the step after one of 1e-8 m is below 1e-16 m.
            if step.abs() <= tolerance_m || hi - lo <= tolerance_m {
                let (f, k) = self.force_and_stiffness(g);
                if f > 0.0 && k > 0.0 {
                    let last = g + (f / load_n).ln() * f / k;
                    if last > lo && last < hi {
                        g = last;
                    }
                }
                break;
            }
        }
        g
    }

    /// The gap at which the force equals `load_n > 0` (bisection to round-off), m. Loads the law
    /// never reaches (a law without the EDL or contact) give the nearest end of the search.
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
        PairLaw {
            contact_distance_m: 6e-7,
            hertz_prefactor: 4.0 / 3.0 * 3.7e10 * (1.5e-7f64).sqrt(),
            edl_prefactor: 3.6e-22,
            kappa_per_m: 1.0 / 3e-9,
            edl_cutoff_distance_m: 6e-7 + 36e-9,
        }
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
        PairLaw {
            contact_distance_m: d,
            hertz_prefactor: 4.0 / 3.0 * 3.7e10 * (0.25 * d).sqrt(),
            edl_prefactor: 2.2e-8 * d * d / (1.0 + kappa * d),
            kappa_per_m: kappa,
            edl_cutoff_distance_m: d + 36e-9,
        }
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
