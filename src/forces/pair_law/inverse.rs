//! The gap at which the pair law's force equals a load, `f(g) = L > 0`: the point the implicit
//! step linearises each pair about (Newton on the loads, [`crate::integrate::stiff_pairs`]) and
//! the balance gap the well statistics draw about.
//!
//! Constants of the law computed once ([`PairLaw::from_parts`]) tell the branch of the root from
//! the load alone, `f` decreasing with `g`:
//!
//! * `L >= f(cap)`: the linear continuation beyond the overlap cap, inverted exactly;
//! * `L <= f(0)` (or any load below `f(cap)` without a contact force): the double layer alone,
//!   `ln f(g) = ln P - kappa g + ln((1 + kappa r) / r^2)` with `r = 2R + g`. It is a straight line
//!   up to a term that changes by `g / r` (a few per cent over the whole range) and it is convex
//!   (`d^2 ln f / dg^2 = 2/r^2 - kappa^2/(1 + kappa r)^2 > 1/r^2`), so Newton's method on
//!   `ln f - ln L` needs no bracket: from the right it overshoots once, to the left of the root,
//!   and from the left it climbs to the root monotonically, with the error squared times about
//!   `1/(kappa r^2)` per step (8.4e3 /m for 06-C05: from 2 nm off, 3e-14 m after one step). The
//!   first evaluation costs one logarithm, the later ones none (the step's change of
//!   `ln((1 + kappa r) / r^2)` by its series in `step / r`, a few 1e-3), and the force at the
//!   returned gap is `L exp(ln f - ln L)`, whose exponent is then tiny. Loads below the force at the cut-off, which the law never meets
//!   inside its range, give the end of the range;
//! * `f(0) < L < f(cap)` with a contact force: the overlap, Hertz and double layer together.
//!   The root lies between the Hertz-only overlap of `L` (where the total force exceeds `L` by
//!   the EDL part) and contact. Newton's method on `ln f` steps inside that bracket, bisecting
//!   when a step would leave it (unguarded, Newton from the double layer's side can cycle between
//!   the EDL's straight line and the Hertz logarithm, a regression test in the parent module).
//!   Without the double layer the Hertz overlap is the root.
//!
//! Every answer is an evaluated [`LoadPoint`] of the law, so a caller that linearises about it
//! needs no further evaluation. How close it must be is the caller's: the implicit step
//! linearises about it, and the tangent at a gap whose force is `L (1 + e)` leaves a mismatch
//! of only about `e^2 L / 2` at the root, so there a relative force tolerance of 1e-3 is ample;
//! the balance gap of the statistics asks for round-off. Units: m, N, N/m.

use super::PairLaw;

/// A point of the law: a gap with its force and stiffness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadPoint {
    /// The gap, m.
    pub gap_m: f64,
    /// The force `f(gap)`, N.
    pub force_n: f64,
    /// The stiffness `k(gap) = -df/dg`, N/m.
    pub stiffness_n_per_m: f64,
}

/// When an inversion may stop: once the next Newton step is at most `gap_m` long, or once the
/// force at the current gap is within the fraction `relative_force` of the load (either).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InverseTolerance {
    /// Gap tolerance, m.
    pub gap_m: f64,
    /// Relative force tolerance.
    pub relative_force: f64,
}

/// Most evaluations of one inversion (the branches take two to four).
const MAX_EVALUATIONS: u32 = 100;

/// `exp(x)`: by its Taylor series to round-off for `|x| < 1e-3` (the error, `x^5 / 120`, is below
/// 1e-17), else by the library.
#[inline]
fn exp_near_zero(x: f64) -> f64 {
    if x.abs() < 1e-3 {
        1.0 + x * (1.0 + 0.5 * x * (1.0 + x / 3.0 * (1.0 + 0.25 * x)))
    } else {
        x.exp()
    }
}

/// Steps (over the centre distance) below which the double layer's branch updates
/// `ln((1 + kappa r) / r^2)` by series instead of a logarithm (the series' error, `x^6 / 6`, is
/// below 1e-15 there).
const SERIES_STEP_OVER_R: f64 = 4e-3;

/// `ln(1 + x)` for `|x| <= 4e-3`, by its series to `x^5`.
#[inline]
fn ln_1p_small(x: f64) -> f64 {
    x * (1.0 - x * (0.5 - x * (1.0 / 3.0 - x * (0.25 - 0.2 * x))))
}

impl PairLaw {
    /// The law's point whose force is `load_n > 0`, from a nearby gap `guess_m` (the warm start:
    /// a pair's last linearisation gap), within `tolerance` ([`InverseTolerance`]).
    pub fn load_point_near(
        &self,
        load_n: f64,
        guess_m: f64,
        tolerance: InverseTolerance,
    ) -> LoadPoint {
        self.invert(load_n, guess_m, tolerance).0
    }

    /// [`Self::load_point_near`], with the gap one more Newton step would give (the root to
    /// round-off once the step is short).
    pub(super) fn invert(
        &self,
        load_n: f64,
        guess_m: f64,
        tolerance: InverseTolerance,
    ) -> (LoadPoint, f64) {
        if load_n >= self.force_at_cap_n {
            if self.stiffness_at_cap > 0.0 {
                let gap = self.cap_gap_m - (load_n - self.force_at_cap_n) / self.stiffness_at_cap;
                let point = self.point(gap);
                return (point, gap);
            }
            // No force anywhere: the nearest end of the search, as the bisection gives.
            let point = self.point(self.gap_for_load_m(load_n));
            return (point, point.gap_m);
        }
        if self.hertz_prefactor > 0.0 && load_n > self.force_at_contact_n {
            return self.invert_overlap(load_n, guess_m, tolerance);
        }
        self.invert_double_layer(load_n, guess_m, tolerance)
    }

    /// The law evaluated at `gap_m`.
    fn point(&self, gap_m: f64) -> LoadPoint {
        let (force_n, stiffness_n_per_m) = self.force_and_stiffness(gap_m);
        LoadPoint {
            gap_m,
            force_n,
            stiffness_n_per_m,
        }
    }

    /// The root on the double layer's branch (`f(cap) > L`, and `L <= f(0)` when there is a
    /// contact force): Newton on `ln f - ln L`, no bracket needed (module docs).
    fn invert_double_layer(
        &self,
        load_n: f64,
        guess_m: f64,
        tolerance: InverseTolerance,
    ) -> (LoadPoint, f64) {
        // Where the EDL formula is the law: above contact with a contact force, above the cap
        // without; below the cut-off.
        let lower = if self.hertz_prefactor > 0.0 {
            0.0
        } else {
            self.cap_gap_m
        };
        let range = self.range_m();
        // Just inside the cut-off (where the force is still the EDL's).
        let upper = (range * (1.0 - 1e-9)).max(lower);
        let ln_load = load_n.ln();
        if ln_load <= self.ln_force_at_range_end {
            let point = self.point(upper);
            return (point, upper);
        }
        let (d, kappa) = (self.contact_distance_m, self.kappa_per_m);
        let mut g = guess_m.clamp(lower, upper);
        // ln((1 + kappa r) / r^2) at the last evaluation, with 1/r and 1/(1 + kappa r) there.
        let mut last: Option<(f64, f64, f64)> = None;
        let mut step = 0.0;
        for evaluation in 1..=MAX_EVALUATIONS {
            let r = d + g;
            let q = 1.0 + kappa * r;
            let w = 1.0 / (r * q);
            let (inv_r, inv_q) = (q * w, r * w);
            let shape = match last {
                // The step's change of ln(1 + kappa r) - 2 ln r, by series in the step over r.
                Some((shape, inv_r0, inv_q0)) if (step * inv_r0).abs() < SERIES_STEP_OVER_R => {
                    shape + ln_1p_small(kappa * step * inv_q0) - 2.0 * ln_1p_small(step * inv_r0)
                }
                _ => (q * inv_r * inv_r).ln(),
            };
            last = Some((shape, inv_r, inv_q));
            let excess = self.ln_edl_prefactor - kappa * g + shape - ln_load;
            // d ln f / dg < 0.
            let slope = kappa * inv_q - kappa - 2.0 * inv_r;
            step = -excess / slope;
            let done = step.abs() <= tolerance.gap_m
                || excess.abs() <= tolerance.relative_force
                || evaluation == MAX_EVALUATIONS;
            if done {
                if g < lower || g > upper {
                    // Within the tolerance of a root at the branch's end: evaluate the law there.
                    let point = self.point(g.clamp(lower, upper));
                    return (point, (g + step).clamp(lower, upper));
                }
                let force_n = load_n * exp_near_zero(excess);
                let point = LoadPoint {
                    gap_m: g,
                    force_n,
                    stiffness_n_per_m: -force_n * slope,
                };
                return (point, (g + step).clamp(lower, upper));
            }
            g += step;
        }
        unreachable!("the last evaluation returns")
    }

    /// The root in an overlap (`f(0) < L < f(cap)`, a contact force): Newton on `ln f` inside
    /// the bracket from the Hertz-only overlap of `L` to contact, bisecting when a step leaves it.
    fn invert_overlap(
        &self,
        load_n: f64,
        guess_m: f64,
        tolerance: InverseTolerance,
    ) -> (LoadPoint, f64) {
        // Hertz alone carries L at this overlap; the EDL adds to it, so f(-hertz_only) > L.
        let ratio = load_n / self.hertz_prefactor;
        let hertz_only = (ratio * ratio).cbrt();
        if !self.has_edl() {
            let point = self.point(-hertz_only);
            return (point, -hertz_only);
        }
        // f(lo) > L >= f(hi).
        let (mut lo, mut hi) = ((-hertz_only).max(self.cap_gap_m), 0.0f64);
        let mut g = if guess_m > lo && guess_m < hi {
            guess_m
        } else {
            lo
        };
        let mut point = self.point(g);
        for evaluation in 1..=MAX_EVALUATIONS {
            let (f, k) = (point.force_n, point.stiffness_n_per_m);
            if f > load_n {
                lo = g;
            } else {
                hi = g;
            }
            let excess = (f / load_n).ln();
            let newton = g + excess * f / k;
            if (newton - g).abs() <= tolerance.gap_m
                || excess.abs() <= tolerance.relative_force
                || hi - lo <= tolerance.gap_m
                || evaluation == MAX_EVALUATIONS
            {
                let refined = if newton > lo && newton < hi {
                    newton
                } else {
                    g
                };
                return (point, refined);
            }
            g = if newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            point = self.point(g);
        }
        unreachable!("the last evaluation returns")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 06-C05 at 15 mC/m^2: d = 0.6 um, kappa^-1 = 3 nm, cut at 12 Debye lengths.
    fn small(contact_on: bool, edl_on: bool) -> PairLaw {
        let d = 6e-7;
        PairLaw::from_parts(
            d,
            if contact_on {
                4.0 / 3.0 * 3.7e10 * (0.25 * d).sqrt()
            } else {
                0.0
            },
            if edl_on { 3.6e-22 } else { 0.0 },
            1.0 / 3e-9,
            if edl_on { d + 36e-9 } else { d },
        )
    }

    /// 41-C40 at 20 mC/m^2: d = 4.1 um, the EDL force at contact 2.2e-8 N.
    fn large() -> PairLaw {
        let (d, kappa) = (4.1e-6, 1.0 / 3e-9);
        PairLaw::from_parts(
            d,
            4.0 / 3.0 * 3.7e10 * (0.25 * d).sqrt(),
            2.2e-8 * d * d / (1.0 + kappa * d),
            kappa,
            d + 36e-9,
        )
    }

    const LOOSE: InverseTolerance = InverseTolerance {
        gap_m: 0.0,
        relative_force: 1e-3,
    };

    /// The point is the law's at its gap, and its force within `within` of the load.
    fn assert_on_the_law(law: &PairLaw, load: f64, p: LoadPoint, within: f64, what: &str) {
        let (f, k) = law.force_and_stiffness(p.gap_m);
        assert!(
            (p.force_n / f - 1.0).abs() < 1e-12,
            "{what}: {p:?} vs f {f:e}"
        );
        assert!(
            (p.stiffness_n_per_m / k - 1.0).abs() < 1e-12,
            "{what}: {p:?} vs k {k:e}"
        );
        assert!(
            (f / load - 1.0).abs() <= within,
            "{what}: {p:?} for {load:e}"
        );
    }

    /// Loads of the law at these gaps, inverted from guesses across the law's range: the
    /// precise inverse against the bisection, the solver's point on the law within 1e-3.
    fn check_branch(law: &PairLaw, gaps: &[f64], what: &str) {
        let guesses = [
            law.cap_gap_m(),
            -1e-9,
            -1e-11,
            0.0,
            1e-10,
            2e-9,
            1e-8,
            3e-8,
            law.range_m(),
        ];
        for &g in gaps {
            let load = law.force_n(g);
            let reference = law.gap_for_load_m(load);
            assert!((reference - g).abs() < 1e-14, "{what}: {g:e} {reference:e}");
            for guess in guesses {
                let precise = law.gap_for_load_near_m(load, guess);
                assert!(
                    (precise - reference).abs() < 1e-14,
                    "{what}: load at {g:e} from {guess:e}: {precise:e} vs {reference:e}"
                );
                let p = law.load_point_near(load, guess, LOOSE);
                assert_on_the_law(law, load, p, 1e-3, what);
            }
        }
    }

    #[test]
    fn the_double_layer_branch_inverts_from_any_guess() {
        let gaps = [1e-12, 1e-10, 1e-9, 3.1e-9, 1e-8, 2.5e-8, 3.5e-8];
        check_branch(&small(true, true), &gaps, "small");
        check_branch(&large(), &gaps, "large");
        // Without a contact force the double layer's formula holds down to the cap.
        check_branch(
            &small(false, true),
            &[-5e-8, -1e-9, 0.0, 2e-9, 3e-8],
            "no contact",
        );
    }

    #[test]
    fn the_overlap_branch_inverts_from_any_guess() {
        let gaps = [-1e-13, -1e-11, -2e-10, -1e-9, -1e-8];
        check_branch(&small(true, true), &gaps, "small");
        check_branch(&large(), &gaps, "large");
        // Hertz alone: the overlap of the load, exactly.
        let hertz = small(true, false);
        check_branch(&hertz, &gaps, "Hertz only");
        let load = hertz.force_n(-2e-10);
        assert_eq!(
            hertz.load_point_near(load, 5e-9, LOOSE),
            hertz.point(-2e-10)
        );
    }

    #[test]
    fn loads_at_contact_and_beyond_the_ends_of_the_range() {
        for law in [small(true, true), large()] {
            // Just either side of the contact force: the root is within round-off of contact.
            let at_contact = law.force_n(0.0);
            for load in [
                at_contact * (1.0 - 1e-12),
                at_contact,
                at_contact * (1.0 + 1e-12),
            ] {
                for guess in [-1e-9, 0.0, 1e-9] {
                    let g = law.gap_for_load_near_m(load, guess);
                    assert!(g.abs() < 1e-14, "{load:e} from {guess:e}: {g:e}");
                    let p = law.load_point_near(load, guess, LOOSE);
                    assert_on_the_law(&law, load, p, 1e-3, "contact");
                }
            }
            // Beyond the cap the linear continuation, exactly.
            let deep = law.cap_gap_m() - 1e-9;
            let load = law.force_n(deep);
            let p = law.load_point_near(load, 0.0, LOOSE);
            assert!((p.gap_m - deep).abs() < 1e-20, "{p:?}");
            assert_on_the_law(&law, load, p, 1e-12, "beyond the cap");
            // Below the force at the cut-off: the end of the range, on the law.
            let end = law.range_m();
            let faint = 0.5 * law.force_n(end * (1.0 - 1e-9));
            let p = law.load_point_near(faint, 1e-9, LOOSE);
            assert!(p.gap_m < end && p.gap_m > end - 1e-12, "{p:?}");
            assert!(p.force_n > 0.0 && p.stiffness_n_per_m > 0.0, "{p:?}");
            assert!((law.gap_for_load_near_m(faint, 1e-9) - end).abs() < 1e-12);
        }
    }

    #[test]
    fn the_series_steps_match_the_logarithm() {
        for k in -100..=100 {
            let x = SERIES_STEP_OVER_R * f64::from(k) / 100.0;
            assert!((ln_1p_small(x) - x.ln_1p()).abs() < 1e-15, "{x}");
            // Two units in the last place of 1.
            assert!(
                (exp_near_zero(x / 4.0) - (x / 4.0).exp()).abs() < 5e-16,
                "{x}"
            );
        }
    }

    #[test]
    fn a_warm_start_takes_one_newton_step_to_the_solvers_tolerance() {
        // From 2 nm off (a Brownian step of 06-C05) the first step lands within 3e-14 m, a
        // relative force error of 1e-5: the second evaluation is the answer. A gap tolerance
        // of 0.1 nm stops there too (the step from the second evaluation is shorter).
        let law = small(true, true);
        let load = law.force_n(3.1e-9);
        for tolerance in [
            LOOSE,
            InverseTolerance {
                gap_m: 1e-10,
                relative_force: 0.0,
            },
        ] {
            let p = law.load_point_near(load, 5.1e-9, tolerance);
            assert!((p.gap_m - 3.1e-9).abs() < 1e-13, "{p:?}");
            assert!((p.force_n / load - 1.0).abs() < 1e-4, "{p:?}");
            assert_on_the_law(&law, load, p, 1e-4, "warm");
        }
    }
}
