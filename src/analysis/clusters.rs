//! Connected components of a bond graph (union-find), with bond counts and cluster sizes.

use petgraph::unionfind::UnionFind;

/// Bonds between particles and the clusters they make.
#[derive(Clone, Debug)]
pub struct Clusters {
    sets: UnionFind<usize>,
    degree: Vec<u32>,
    bonds: usize,
}

/// Counts of a bond graph.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ClusterSummary {
    /// Number of bonds.
    pub bonds: usize,
    /// Particles without a bond.
    pub singlets: usize,
    /// Clusters of two or more particles.
    pub clusters: usize,
    /// Size of the largest cluster (1 when every particle is a singlet, 0 for no particles).
    pub largest: usize,
}

impl Clusters {
    /// `n` particles, no bonds.
    pub fn new(n: usize) -> Self {
        Self {
            sets: UnionFind::new(n),
            degree: vec![0; n],
            bonds: 0,
        }
    }

    /// Adds the bond i-j.
    pub fn bond(&mut self, i: usize, j: usize) {
        self.sets.union(i, j);
        self.degree[i] += 1;
        self.degree[j] += 1;
        self.bonds += 1;
    }

    /// Size of the cluster of each particle, indexed by particle.
    fn sizes(&self) -> (Vec<usize>, Vec<usize>) {
        let roots = self.sets.clone().into_labeling();
        let mut size = vec![0usize; roots.len()];
        for &r in &roots {
            size[r] += 1;
        }
        (roots, size)
    }

    /// Bond, singlet, cluster and largest-cluster counts.
    pub fn summary(&self) -> ClusterSummary {
        let (_, size) = self.sizes();
        let n = self.degree.len();
        ClusterSummary {
            bonds: self.bonds,
            singlets: self.degree.iter().filter(|&&d| d == 0).count(),
            clusters: size.iter().filter(|&&s| s >= 2).count(),
            largest: size.iter().copied().max().unwrap_or(0).min(n),
        }
    }

    /// Per particle: None for a singlet, else the smallest particle index of its cluster.
    pub fn labels(&self) -> Vec<Option<u32>> {
        let (roots, size) = self.sizes();
        let mut smallest = vec![u32::MAX; roots.len()];
        for (i, &r) in roots.iter().enumerate() {
            smallest[r] = smallest[r].min(i as u32);
        }
        roots
            .iter()
            .map(|&r| (size[r] >= 2).then_some(smallest[r]))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chain_and_a_pair() {
        let mut c = Clusters::new(7);
        c.bond(0, 1);
        c.bond(1, 2);
        c.bond(4, 5);
        let s = c.summary();
        assert_eq!(
            s,
            ClusterSummary {
                bonds: 3,
                singlets: 2,
                clusters: 2,
                largest: 3
            }
        );
        assert_eq!(
            c.labels(),
            vec![Some(0), Some(0), Some(0), None, Some(4), Some(4), None]
        );
    }
}
