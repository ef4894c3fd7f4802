//! Cluster labels for the chain trackers' tests, written as compact strings.

/// Cluster labels from a compact string, one character a particle: `.` a singlet, a letter the
/// label of its cluster.
pub(super) fn labels(pattern: &str) -> Vec<Option<u32>> {
    pattern
        .chars()
        .map(|c| (c != '.').then_some(c as u32))
        .collect()
}
