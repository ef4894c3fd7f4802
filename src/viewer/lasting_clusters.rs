//! Clusters that last over frames: the event log's view of the chains, without the flicker of
//! sampled bonds.
//!
//! On the fast paths bond states are drawn afresh at every analysis, so a chain of thirty can be
//! two chains of fifteen in one frame and one chain again in the next. [`LastingClusters`] holds
//! the cluster labels of the last `window` frames and joins two particles when they were in one
//! cluster in at least `quorum` of them (the recording: three of the last five): a split or a
//! join that lasts fewer than `quorum` frames is not seen, one that lasts `quorum` frames is. Its clusters are the connected
//! components of that relation, found in `O(N)` per frame: two particles share a cluster in
//! frames `f1` and `f2` exactly when they share the pair of labels `(label_f1, label_f2)`, so
//! each choice of `quorum` frames partitions the particles by their tuple of labels, and the
//! union of those partitions (union-find) gives the components.
//!
//! Until `quorum` frames are held, the newest frame's clusters are returned as they are. Labels
//! are the smallest particle index of each cluster of two or more; singlets are `None`.

use std::collections::HashMap;
use std::collections::VecDeque;

/// Frames looked back over (the newest included). Over 0.1 s of 06-C05 (200 frames) the event
/// log had 61 lines with a window of five and a quorum of three, against 170 with two of three.
pub const WINDOW_FRAMES: usize = 5;
/// Frames of those in which two particles must share a cluster to be joined.
pub const QUORUM_FRAMES: usize = 3;

/// The lasting clusters of a stream of frames.
#[derive(Clone, Debug)]
pub struct LastingClusters {
    window: usize,
    quorum: usize,
    history: VecDeque<Vec<Option<u32>>>,
}

impl LastingClusters {
    /// Joins particles that shared a cluster in `quorum` of the last `window` frames
    /// (`1 <= quorum <= window`).
    pub fn new(window: usize, quorum: usize) -> Self {
        let window = window.max(1);
        Self {
            window,
            quorum: quorum.clamp(1, window),
            history: VecDeque::with_capacity(window),
        }
    }

    /// Takes a frame's cluster labels (one per particle, `None` for a singlet) and returns the
    /// lasting clusters as of this frame. A new particle count starts the history afresh.
    pub fn update(&mut self, cluster_of: &[Option<u32>]) -> Vec<Option<u32>> {
        if self
            .history
            .front()
            .is_some_and(|f| f.len() != cluster_of.len())
        {
            self.history.clear();
        }
        if self.history.len() == self.window {
            self.history.pop_front();
        }
        self.history.push_back(cluster_of.to_vec());
        let n = cluster_of.len();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        let frames: Vec<&Vec<Option<u32>>> = if self.history.len() < self.quorum {
            vec![self.history.back().expect("just pushed")]
        } else {
            self.history.iter().collect()
        };
        let quorum = self.quorum.min(frames.len());
        for chosen in subsets(frames.len(), quorum) {
            let mut first_with: HashMap<Vec<u32>, u32> = HashMap::new();
            for i in 0..n {
                let labels: Option<Vec<u32>> = chosen
                    .iter()
                    .map(|&f| frames[f].get(i).copied().flatten())
                    .collect();
                if let Some(labels) = labels {
                    let first = *first_with.entry(labels).or_insert(i as u32);
                    union(&mut parent, first, i as u32);
                }
            }
        }
        let roots: Vec<u32> = (0..n as u32).map(|i| find(&mut parent, i)).collect();
        let mut size: HashMap<u32, usize> = HashMap::new();
        for &r in &roots {
            *size.entry(r).or_default() += 1;
        }
        // The smallest index of a component is its root's label: union keeps the smaller root.
        roots
            .into_iter()
            .map(|r| (size[&r] >= 2).then_some(r))
            .collect()
    }
}

/// Every `k`-subset of `0..n`, in lexicographic order.
fn subsets(n: usize, k: usize) -> Vec<Vec<usize>> {
    if k == 0 {
        return vec![Vec::new()];
    }
    if n < k {
        return Vec::new();
    }
    let mut with_last = subsets(n - 1, k - 1);
    for s in &mut with_last {
        s.push(n - 1);
    }
    let mut all = subsets(n - 1, k);
    all.extend(with_last);
    all
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let up = parent[parent[i as usize] as usize];
        parent[i as usize] = up;
        i = up;
    }
    i
}

/// Joins the sets of `a` and `b` under the smaller root.
fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    let (low, high) = (ra.min(rb), ra.max(rb));
    parent[high as usize] = low;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::viewer::test_labels::labels;

    /// The lasting clusters as a string: each cluster lettered by its label's order.
    fn feed(frames: &[&str]) -> String {
        let mut lasting = LastingClusters::new(3, 2);
        let mut out = Vec::new();
        for f in frames {
            out = lasting.update(&labels(f));
        }
        out.iter()
            .map(|l| l.map_or('.', |r| (b'a' + r as u8) as char))
            .collect()
    }

    #[test]
    fn a_split_for_one_frame_is_not_seen_and_one_for_two_frames_is() {
        assert_eq!(feed(&["aaaaaa", "aaaaaa", "aaa.bb"]), "aaaaaa");
        assert_eq!(feed(&["aaaaaa", "aaa.bb", "aaa.bb"]), "aaa.ee");
        assert_eq!(feed(&["aaaaaa", "aaa.bb", "aaaaaa"]), "aaaaaa");
    }

    #[test]
    fn a_join_for_one_frame_is_not_seen_and_singlets_stay_singlets() {
        assert_eq!(feed(&["aa.bb.", "aa.bb.", "aaaaaa"]), "aa.dd.");
        assert_eq!(feed(&["aa.bb.", "aaaaa.", "aaaaa."]), "aaaaa.");
        assert_eq!(feed(&["......", "ab....", "......"]), "......");
    }

    #[test]
    fn the_first_frame_is_taken_as_it_is_and_a_new_count_starts_afresh() {
        let mut lasting = LastingClusters::new(3, 2);
        assert_eq!(
            lasting.update(&labels("aa.b.b")),
            [Some(0), Some(0), None, Some(3), None, Some(3)]
        );
        lasting.update(&labels("aa.b.b"));
        assert_eq!(lasting.update(&labels("a.a")), [Some(0), None, Some(0)]);
    }

    #[test]
    fn with_three_of_five_a_split_of_two_frames_is_not_seen_and_one_of_three_is() {
        let mut lasting = LastingClusters::new(WINDOW_FRAMES, QUORUM_FRAMES);
        for f in ["aaaa", "aaaa", "aaaa", "aabb", "aabb"] {
            assert_eq!(lasting.update(&labels(f)), [Some(0); 4], "after {f}");
        }
        let split = lasting.update(&labels("aabb"));
        assert_eq!(split, [Some(0), Some(0), Some(2), Some(2)]);
    }

    #[test]
    fn subsets_are_all_there_once() {
        assert_eq!(subsets(3, 2), [vec![0, 1], vec![0, 2], vec![1, 2]]);
        assert_eq!(subsets(3, 3), [vec![0, 1, 2]]);
        assert_eq!(subsets(2, 3), Vec::<Vec<usize>>::new());
    }
}
