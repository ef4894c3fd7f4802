//! The Boltzmann weight of a loaded Hertz bond (`docs/model.md` §14), integrated directly in SI
//! units: the independent oracle for `analysis::thermal_bond` and for the faithful dynamics.

/// Energy of a bond under pull `f` (N) at overlap `delta` (m): `-F delta + (2/5) k delta^(5/2)`.
fn overlap_energy(f: f64, hertz_prefactor: f64, delta: f64) -> f64 {
    -f * delta + 0.4 * hertz_prefactor * delta * delta * delta.sqrt()
}

/// The overlap grid: midpoints out to where the weight is negligible.
fn overlap_grid(f: f64, hertz_prefactor: f64, kt: f64) -> (f64, usize) {
    let delta_eq = (f / hertz_prefactor).powf(2.0 / 3.0);
    let upper = 20.0 * (delta_eq + kt / f);
    let n = 200_000;
    (upper / n as f64, n)
}

/// The lowest overlap energy on the grid, J (weights are scaled by it to stay finite).
fn lowest_energy(f: f64, hertz_prefactor: f64, h: f64, n: usize) -> f64 {
    (0..n)
        .map(|k| overlap_energy(f, hertz_prefactor, (k as f64 + 0.5) * h))
        .fold(0.0, f64::min)
}

/// Probability that a bond under pull `f` is overlapped.
pub fn overlap_probability(f: f64, hertz_prefactor: f64, kt: f64) -> f64 {
    let (h, n) = overlap_grid(f, hertz_prefactor, kt);
    let u_min = lowest_energy(f, hertz_prefactor, h, n);
    let overlap: f64 = (0..n)
        .map(|k| {
            (-(overlap_energy(f, hertz_prefactor, (k as f64 + 0.5) * h) - u_min) / kt).exp() * h
        })
        .sum();
    // The integral of exp(-F h / kT) over h > 0, on the same scale.
    let gap = kt / f * (u_min / kt).exp();
    overlap / (overlap + gap)
}

/// Mean overlap of an overlapped bond under pull `f`, m, and the overlap below which a fraction
/// `level` of overlapped bonds lie.
pub fn overlap_mean_and_quantile(f: f64, hertz_prefactor: f64, kt: f64, level: f64) -> (f64, f64) {
    let (h, n) = overlap_grid(f, hertz_prefactor, kt);
    let u_min = lowest_energy(f, hertz_prefactor, h, n);
    let w: Vec<f64> = (0..n)
        .map(|k| (-(overlap_energy(f, hertz_prefactor, (k as f64 + 0.5) * h) - u_min) / kt).exp())
        .collect();
    let total: f64 = w.iter().sum();
    let mean = w
        .iter()
        .enumerate()
        .map(|(k, w)| (k as f64 + 0.5) * h * w)
        .sum::<f64>()
        / total;
    let mut cumulative = 0.0;
    let mut quantile = f64::NAN;
    for (k, w) in w.iter().enumerate() {
        cumulative += w;
        if cumulative >= level * total {
            quantile = (k as f64 + 0.5) * h;
            break;
        }
    }
    (mean, quantile)
}
