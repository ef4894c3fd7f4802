//! Stable chain identities across frames, and the colour of each chain.
//!
//! The engine labels contact clusters afresh every frame ([`Frame::cluster_of`]); those labels
//! mean nothing from one frame to the next. [`ChainTracker`] matches each frame's clusters with
//! the previous frame's chains by the particles they share, so a chain keeps one [`ChainId`] (and
//! one colour) for its whole life:
//!
//! - **grow / shrink**: a chain keeps its id while it gains or loses particles;
//! - **merge**: the merged chain keeps the id of the predecessor that contributed most particles;
//! - **split**: the part holding most of the old chain's particles keeps the id, the others get
//!   new ids;
//! - **dissolve**: a chain whose particles are all singlets again retires its id.
//!
//! The matching is greedy on shared particle counts (largest first, ties to the older id, then to
//! the cluster holding the lowest particle index), so the result does not depend on how the
//! engine numbers its clusters. Ids are never reused. Only clusters of two or more particles are
//! chains; a cluster label held by a single particle counts as a singlet. No physics units here:
//! everything is counted in particles.
//!
//! Events can be limited to chains that matter ([`ChainTracker::with_min_event_size`]): a chain
//! is *announced* with [`ChainEvent::Formed`] the first frame it has that many particles, and
//! only announced chains are reported as merged, broken or dissolved. With the default of two,
//! every chain is announced when it appears. Brownian contacts make dimers flicker in and out,
//! so the recording uses a larger threshold ([`super::layout::MIN_REPORTED_CHAIN_SIZE`]).
//!
//! [`Frame::cluster_of`]: super::frame::Frame::cluster_of

use std::collections::HashSet;
use std::fmt;

/// Stable identity of one chain, unique over a run (never reused).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ChainId(pub u32);

impl fmt::Display for ChainId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{}", self.0)
    }
}

/// A change in the chain population between two frames.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ChainEvent {
    /// A chain is announced: it has reached the tracker's minimum size for the first time (with
    /// the default of two: it has just appeared). Parts of a reported split or merge are not
    /// announced again.
    Formed {
        /// The new chain.
        id: ChainId,
        /// Particles in it.
        size: usize,
    },
    /// Particles of two or more previous chains are now one chain.
    Merged {
        /// The merged chain (the largest contributor's id, unless that id went elsewhere).
        into: ChainId,
        /// The contributing previous chains, largest contribution first.
        from: Vec<ChainId>,
        /// Particles in the merged chain.
        size: usize,
    },
    /// The particles of one previous chain now lie in two or more chains.
    Broken {
        /// The previous chain.
        id: ChainId,
        /// The chains holding its particles and how many of them each holds, largest first.
        parts: Vec<(ChainId, usize)>,
        /// Its particles that became singlets.
        freed: usize,
    },
    /// Every particle of a previous chain is a singlet again.
    Dissolved {
        /// The retired chain.
        id: ChainId,
        /// Particles it had.
        size: usize,
    },
}

impl ChainEvent {
    /// The chain whose colour suits this event in the log.
    pub fn chain(&self) -> ChainId {
        match self {
            Self::Formed { id, .. } | Self::Broken { id, .. } | Self::Dissolved { id, .. } => *id,
            Self::Merged { into, .. } => *into,
        }
    }
}

impl fmt::Display for ChainEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Formed { id, size } => write!(f, "chain {id} formed ({size} particles)"),
            Self::Merged { into, from, size } => {
                let from = join(from.iter().map(ChainId::to_string));
                write!(f, "chains {from} merged into {into} ({size} particles)")
            }
            Self::Broken { id, parts, freed } => {
                let parts = join(parts.iter().map(|(part, n)| format!("{part} ({n})")));
                write!(f, "chain {id} broke into {parts}")?;
                if *freed > 0 {
                    write!(f, ", {freed} freed")?;
                }
                Ok(())
            }
            Self::Dissolved { id, size } => write!(f, "chain {id} dissolved ({size} particles)"),
        }
    }
}

fn join(items: impl Iterator<Item = String>) -> String {
    items.collect::<Vec<_>>().join(" + ")
}

/// Gives the clusters of each frame the ids of the chains they continue.
#[derive(Clone, Debug)]
pub struct ChainTracker {
    chain_of: Vec<Option<ChainId>>,
    next_id: u32,
    /// Particles a chain needs before it is announced.
    min_event_size: usize,
    /// Living chains that have been announced (or mentioned in a reported split or merge).
    announced: HashSet<ChainId>,
}

impl Default for ChainTracker {
    fn default() -> Self {
        Self::with_min_event_size(2)
    }
}

/// One chain of the current frame while it is being matched.
struct Cluster {
    members: Vec<usize>,
    /// (previous chain id, how many of `members` belonged to it), by id.
    overlap: Vec<(ChainId, usize)>,
    id: Option<ChainId>,
}

impl ChainTracker {
    /// A tracker that has seen no frame yet and reports every chain (two particles or more).
    pub fn new() -> Self {
        Self::default()
    }

    /// A tracker that only reports chains once they have `min_size` particles (at least 2).
    pub fn with_min_event_size(min_size: usize) -> Self {
        Self {
            chain_of: Vec::new(),
            next_id: 0,
            min_event_size: min_size.max(2),
            announced: HashSet::new(),
        }
    }

    /// The chain of each particle after the last [`Self::update`] (`None` for a singlet).
    pub fn chain_of(&self) -> &[Option<ChainId>] {
        &self.chain_of
    }

    /// Takes the next frame's cluster labels, assigns stable ids and returns what changed.
    ///
    /// If the number of particles differs from the previous frame, the history is dropped and
    /// every chain counts as newly formed (old ids are not reported as dissolved).
    pub fn update(&mut self, cluster_of: &[Option<u32>]) -> Vec<ChainEvent> {
        if cluster_of.len() != self.chain_of.len() {
            self.chain_of = vec![None; cluster_of.len()];
            self.announced.clear();
        }
        let mut clusters = group_clusters(cluster_of, &self.chain_of);
        self.inherit_ids(&mut clusters);

        let mut chain_of = vec![None; cluster_of.len()];
        for cluster in &clusters {
            for &i in &cluster.members {
                chain_of[i] = cluster.id;
            }
        }
        let mut changes = splits_and_dissolutions(&self.chain_of, &chain_of);
        changes.extend(merges(&clusters));
        self.chain_of = chain_of;
        self.report(changes, &clusters)
    }

    /// Keeps the changes about announced chains and announces the chains that reached
    /// `min_event_size` (silently when a reported split or merge already named them).
    fn report(&mut self, changes: Vec<ChainEvent>, clusters: &[Cluster]) -> Vec<ChainEvent> {
        let mut events = Vec::new();
        let mut named = HashSet::new();
        for change in changes {
            let keep = match &change {
                ChainEvent::Dissolved { id, .. } | ChainEvent::Broken { id, .. } => {
                    self.announced.contains(id)
                }
                ChainEvent::Merged { from, .. } => {
                    from.iter().filter(|id| self.announced.contains(id)).count() >= 2
                }
                ChainEvent::Formed { .. } => false,
            };
            if !keep {
                continue;
            }
            match &change {
                ChainEvent::Broken { parts, .. } => named.extend(parts.iter().map(|(id, _)| *id)),
                ChainEvent::Merged { into, .. } => {
                    named.insert(*into);
                }
                _ => {}
            }
            events.push(change);
        }

        let mut formed = Vec::new();
        for cluster in clusters {
            let id = cluster.id.expect("every cluster has an id after matching");
            let size = cluster.members.len();
            if size >= self.min_event_size && self.announced.insert(id) && !named.contains(&id) {
                formed.push(ChainEvent::Formed { id, size });
            }
        }
        formed.sort_by_key(ChainEvent::chain);
        events.extend(formed);

        let alive: HashSet<ChainId> = clusters.iter().filter_map(|c| c.id).collect();
        self.announced.retain(|id| alive.contains(id));
        events
    }

    /// Hands previous ids to the clusters that continue them and new ids to the rest.
    fn inherit_ids(&mut self, clusters: &mut [Cluster]) {
        let mut candidates: Vec<(usize, ChainId, usize)> = clusters
            .iter()
            .enumerate()
            .flat_map(|(c, cluster)| cluster.overlap.iter().map(move |&(id, n)| (n, id, c)))
            .collect();
        // Most shared particles first; ties to the older id, then to the lower cluster.
        candidates.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let mut taken = HashSet::new();
        for (_, id, c) in candidates {
            if clusters[c].id.is_none() && !taken.contains(&id) {
                clusters[c].id = Some(id);
                taken.insert(id);
            }
        }
        for cluster in clusters.iter_mut().filter(|c| c.id.is_none()) {
            self.next_id += 1;
            cluster.id = Some(ChainId(self.next_id));
        }
    }
}

/// The chains (clusters of two or more) of this frame, ordered by their lowest particle index,
/// each with its overlap with the previous chains.
///
/// Grouped by sorting (label, particle) rather than by hashing: the logger runs this on every
/// frame, and a tracker update with sorting took 11 % less time than with the hash maps it
/// replaced at 500 particles and 31 % less at 50,000 (`cargo bench --bench engine --
/// chain_tracking`).
fn group_clusters(cluster_of: &[Option<u32>], previous: &[Option<ChainId>]) -> Vec<Cluster> {
    let mut labelled: Vec<(u32, u32)> = cluster_of
        .iter()
        .enumerate()
        .filter_map(|(i, label)| label.map(|label| (label, i as u32)))
        .collect();
    labelled.sort_unstable();
    let mut ids = Vec::new();
    let mut clusters: Vec<Cluster> = labelled
        .chunk_by(|a, b| a.0 == b.0)
        .filter(|group| group.len() >= 2)
        .map(|group| {
            // Sorted by particle within a label, so members[0] is the lowest index.
            let members: Vec<usize> = group.iter().map(|&(_, i)| i as usize).collect();
            ids.clear();
            ids.extend(members.iter().filter_map(|&i| previous[i]));
            ids.sort_unstable();
            Cluster {
                overlap: ids
                    .chunk_by(|a, b| a == b)
                    .map(|run| (run[0], run.len()))
                    .collect(),
                members,
                id: None,
            }
        })
        .collect();
    clusters.sort_by_key(|c| c.members[0]);
    clusters
}

/// `Broken` and `Dissolved` events, by previous chain id.
fn splits_and_dissolutions(
    previous: &[Option<ChainId>],
    current: &[Option<ChainId>],
) -> Vec<ChainEvent> {
    // (previous chain, current chain) of every particle that was in a chain, sorted: each
    // previous chain's run holds its size, and its sub-runs where its particles went.
    let mut moves: Vec<(ChainId, Option<ChainId>)> = previous
        .iter()
        .zip(current)
        .filter_map(|(old, new)| old.map(|old| (old, *new)))
        .collect();
    moves.sort_unstable();
    moves
        .chunk_by(|a, b| a.0 == b.0)
        .filter_map(|run| {
            let (id, size) = (run[0].0, run.len());
            let mut parts: Vec<(ChainId, usize)> = run
                .chunk_by(|a, b| a.1 == b.1)
                .filter_map(|to| to[0].1.map(|new| (new, to.len())))
                .collect();
            match parts.len() {
                0 => Some(ChainEvent::Dissolved { id, size }),
                1 => None,
                _ => {
                    parts.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
                    let freed = size - parts.iter().map(|(_, n)| n).sum::<usize>();
                    Some(ChainEvent::Broken { id, parts, freed })
                }
            }
        })
        .collect()
}

/// `Merged` events (clusters holding particles of two or more previous chains), by chain id.
fn merges(clusters: &[Cluster]) -> Vec<ChainEvent> {
    let mut events: Vec<ChainEvent> = clusters
        .iter()
        .filter(|cluster| cluster.overlap.len() >= 2)
        .map(|cluster| {
            let mut from = cluster.overlap.clone();
            from.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
            ChainEvent::Merged {
                into: cluster.id.expect("every cluster has an id after matching"),
                from: from.into_iter().map(|(id, _)| id).collect(),
                size: cluster.members.len(),
            }
        })
        .collect();
    events.sort_by_key(ChainEvent::chain);
    events
}

/// Colour of particles that belong to no chain: a neutral mid grey (sRGB).
pub const SINGLET_COLOR: [u8; 3] = [150, 150, 150];

/// The colour of a chain (sRGB), or [`SINGLET_COLOR`] for `None`.
///
/// Hues walk the colour wheel by the golden ratio, so consecutive ids get well separated hues and
/// the same id always gets the same colour. Saturation and value are fixed and high enough that
/// no chain can be mistaken for the grey singlets.
pub fn chain_color(chain: Option<ChainId>) -> [u8; 3] {
    match chain {
        None => SINGLET_COLOR,
        Some(id) => hsv_to_rgb(chain_hue(id), 0.75, 0.95),
    }
}

/// The pale shade of a chain's colour (sRGB): the colour of an aligned chain whose bonds are
/// open (aligned within the gap threshold, not in contact).
///
/// Same hue as [`chain_color`], so a chain keeps its identity when the double layer opens its
/// contacts; saturation 0.35 at full value reads as a pastel, well apart from both the saturated
/// contact colours and the grey singlets.
pub fn open_chain_color(chain: ChainId) -> [u8; 3] {
    hsv_to_rgb(chain_hue(chain), 0.35, 1.0)
}

/// Hue of a chain's colour, in [0, 1).
fn chain_hue(ChainId(id): ChainId) -> f64 {
    const GOLDEN_RATIO_CONJUGATE: f64 = 0.618_033_988_749_895;
    // Offset so chain #1 is orange, away from the viewer's blue selection highlight.
    (0.46 + f64::from(id) * GOLDEN_RATIO_CONJUGATE).fract()
}

/// HSV (each in [0, 1]) to 8-bit sRGB.
fn hsv_to_rgb(hue: f64, saturation: f64, value: f64) -> [u8; 3] {
    let sector = hue * 6.0;
    let chroma = value * saturation;
    let x = chroma * (1.0 - (sector % 2.0 - 1.0).abs());
    let (r, g, b) = match sector as u32 {
        0 => (chroma, x, 0.0),
        1 => (x, chroma, 0.0),
        2 => (0.0, chroma, x),
        3 => (0.0, x, chroma),
        4 => (x, 0.0, chroma),
        _ => (chroma, 0.0, x),
    };
    let m = value - chroma;
    [r, g, b].map(|c| ((c + m) * 255.0).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::viewer::test_labels::labels;

    fn ids(tracker: &ChainTracker) -> Vec<Option<u32>> {
        tracker
            .chain_of()
            .iter()
            .map(|c| c.map(|id| id.0))
            .collect()
    }

    #[test]
    fn a_chain_forms_then_keeps_its_id_while_it_grows() {
        let mut t = ChainTracker::new();
        assert_eq!(t.update(&labels("......")), []);
        let events = t.update(&labels("aa...."));
        assert_eq!(
            events,
            [ChainEvent::Formed {
                id: ChainId(1),
                size: 2
            }]
        );
        // The engine relabels freely: same chain, different label, one more particle.
        assert_eq!(t.update(&labels("zzz...")), []);
        assert_eq!(t.update(&labels("qqqq.q")), []);
        assert_eq!(ids(&t), [Some(1), Some(1), Some(1), Some(1), None, Some(1)]);
    }

    #[test]
    fn a_merge_keeps_the_id_of_the_largest_contributor() {
        let mut t = ChainTracker::new();
        t.update(&labels("aa.bbb.."));
        assert_eq!(
            ids(&t)[..6],
            [Some(1), Some(1), None, Some(2), Some(2), Some(2)]
        );
        let events = t.update(&labels("xxxxxx.."));
        assert_eq!(
            events,
            [ChainEvent::Merged {
                into: ChainId(2),
                from: vec![ChainId(2), ChainId(1)],
                size: 6
            }]
        );
        assert!(ids(&t)[..6].iter().all(|&id| id == Some(2)));
        assert_eq!(
            events[0].to_string(),
            "chains #2 + #1 merged into #2 (6 particles)"
        );
    }

    #[test]
    fn a_split_keeps_the_id_on_the_largest_part_and_numbers_the_rest() {
        let mut t = ChainTracker::new();
        t.update(&labels("aaaaaaa"));
        let events = t.update(&labels("bb.cccc"));
        assert_eq!(
            events,
            [ChainEvent::Broken {
                id: ChainId(1),
                parts: vec![(ChainId(1), 4), (ChainId(2), 2)],
                freed: 1
            }]
        );
        assert_eq!(
            ids(&t),
            [Some(2), Some(2), None, Some(1), Some(1), Some(1), Some(1)]
        );
        assert_eq!(
            events[0].to_string(),
            "chain #1 broke into #1 (4) + #2 (2), 1 freed"
        );
    }

    #[test]
    fn a_chain_dissolves_into_singlets_and_its_id_is_never_reused() {
        let mut t = ChainTracker::new();
        t.update(&labels("aa.bb"));
        let events = t.update(&labels("...bb"));
        assert_eq!(
            events,
            [ChainEvent::Dissolved {
                id: ChainId(1),
                size: 2
            }]
        );
        let events = t.update(&labels("cc.bb"));
        assert_eq!(
            events,
            [ChainEvent::Formed {
                id: ChainId(3),
                size: 2
            }]
        );
    }

    #[test]
    fn shedding_a_particle_is_not_an_event_and_a_lone_label_is_a_singlet() {
        let mut t = ChainTracker::new();
        t.update(&labels("aaa."));
        assert_eq!(t.update(&labels("aab.")), []);
        assert_eq!(ids(&t), [Some(1), Some(1), None, None]);
    }

    #[test]
    fn ids_do_not_depend_on_the_engines_cluster_numbering() {
        let frames = ["aa.bb.cc", "aaabb.cc", "aaaaaccc"];
        let relabelled = ["yy.xx.zz", "zzzqq.pp", "ooooommm"];
        let (mut a, mut b) = (ChainTracker::new(), ChainTracker::new());
        for (f, g) in frames.iter().zip(relabelled) {
            assert_eq!(a.update(&labels(f)), b.update(&labels(g)));
            assert_eq!(ids(&a), ids(&b));
        }
    }

    #[test]
    fn a_fragment_whose_parent_id_went_elsewhere_gets_a_new_id_on_merging() {
        let mut t = ChainTracker::new();
        t.update(&labels("aaaaaa.bbb")); // #1 = 0..6, #2 = 7..10
        // #1 splits 4 + 2; the 2-piece takes particle 7 from #2; #2 keeps 8 and 9.
        let events = t.update(&labels("ccccdd.dee"));
        assert_eq!(
            ids(&t),
            [
                Some(1),
                Some(1),
                Some(1),
                Some(1),
                Some(3),
                Some(3),
                None,
                Some(3),
                Some(2),
                Some(2)
            ]
        );
        assert_eq!(
            events,
            [
                ChainEvent::Broken {
                    id: ChainId(1),
                    parts: vec![(ChainId(1), 4), (ChainId(3), 2)],
                    freed: 0
                },
                ChainEvent::Broken {
                    id: ChainId(2),
                    parts: vec![(ChainId(2), 2), (ChainId(3), 1)],
                    freed: 0
                },
                ChainEvent::Merged {
                    into: ChainId(3),
                    from: vec![ChainId(1), ChainId(2)],
                    size: 3
                },
            ]
        );
    }

    #[test]
    fn a_new_particle_count_restarts_the_history() {
        let mut t = ChainTracker::new();
        t.update(&labels("aa"));
        let events = t.update(&labels("aa."));
        assert_eq!(
            events,
            [ChainEvent::Formed {
                id: ChainId(2),
                size: 2
            }]
        );
    }

    #[test]
    fn with_a_size_threshold_flickering_dimers_are_not_reported() {
        let mut t = ChainTracker::with_min_event_size(3);
        // A dimer appears and dissolves: nothing to report.
        assert_eq!(t.update(&labels("aa....")), []);
        assert_eq!(t.update(&labels("......")), []);
        // Two dimers and a singlet merge into a chain of five: it is announced, not reported
        // as a merge.
        assert_eq!(t.update(&labels("aa.bb.")), []);
        let events = t.update(&labels("aaaaa."));
        assert_eq!(
            events,
            [ChainEvent::Formed {
                id: ChainId(2),
                size: 5
            }]
        );
        // Once announced, its split and its end are reported; the new dimer is not announced.
        let events = t.update(&labels("aa.bb."));
        assert_eq!(
            events,
            [ChainEvent::Broken {
                id: ChainId(2),
                parts: vec![(ChainId(2), 2), (ChainId(4), 2)],
                freed: 1
            }]
        );
        assert_eq!(
            t.update(&labels("...bb.")),
            [ChainEvent::Dissolved {
                id: ChainId(2),
                size: 2
            }]
        );
        assert_eq!(
            t.update(&labels("...bbb")),
            [ChainEvent::Formed {
                id: ChainId(4),
                size: 3
            }]
        );
    }

    #[test]
    fn colours_are_deterministic_distinct_and_never_grey() {
        assert_eq!(chain_color(None), SINGLET_COLOR);
        let colours: Vec<_> = (1..=12).map(|i| chain_color(Some(ChainId(i)))).collect();
        assert_eq!(
            colours,
            (1..=12)
                .map(|i| chain_color(Some(ChainId(i))))
                .collect::<Vec<_>>()
        );
        for (i, c) in colours.iter().enumerate() {
            let spread = c.iter().max().unwrap() - c.iter().min().unwrap();
            assert!(spread > 100, "chain {} colour {c:?} is too grey", i + 1);
            for d in &colours[i + 1..] {
                let dist: i32 = c
                    .iter()
                    .zip(d)
                    .map(|(&a, &b)| (i32::from(a) - i32::from(b)).abs())
                    .sum();
                assert!(dist > 30, "{c:?} and {d:?} are too close");
            }
        }
    }

    #[test]
    fn open_shades_keep_the_hue_and_read_apart_from_contacts_and_singlets() {
        let spread = |c: [u8; 3]| c.iter().max().unwrap() - c.iter().min().unwrap();
        for i in 1..=12 {
            let (full, pale) = (chain_color(Some(ChainId(i))), open_chain_color(ChainId(i)));
            let (hue_full, hue_pale) = (rgb_hue(full), rgb_hue(pale));
            let d = (hue_full - hue_pale).abs();
            assert!(d.min(1.0 - d) < 0.02, "chain {i}: {full:?} vs {pale:?}");
            assert!(spread(pale) > 60, "chain {i}: {pale:?} is too grey");
            assert!(
                spread(full) > spread(pale) + 60,
                "chain {i}: {full:?} vs {pale:?}"
            );
            let lightness = |c: [u8; 3]| c.iter().map(|&v| u32::from(v)).sum::<u32>();
            assert!(lightness(pale) > lightness(SINGLET_COLOR) + 100, "{pale:?}");
        }
    }

    /// Hue in [0, 1) of an sRGB colour.
    fn rgb_hue([r, g, b]: [u8; 3]) -> f64 {
        let [r, g, b] = [r, g, b].map(|c| f64::from(c) / 255.0);
        let (max, min) = (r.max(g).max(b), r.min(g).min(b));
        let delta = max - min;
        let sector = if max == r {
            ((g - b) / delta).rem_euclid(6.0)
        } else if max == g {
            (b - r) / delta + 2.0
        } else {
            (r - g) / delta + 4.0
        };
        sector / 6.0
    }

    #[test]
    fn hsv_primaries() {
        assert_eq!(hsv_to_rgb(0.0, 1.0, 1.0), [255, 0, 0]);
        assert_eq!(hsv_to_rgb(1.0 / 3.0, 1.0, 1.0), [0, 255, 0]);
        assert_eq!(hsv_to_rgb(2.0 / 3.0, 1.0, 1.0), [0, 0, 255]);
        assert_eq!(hsv_to_rgb(0.5, 0.0, 0.5), [128, 128, 128]);
    }
}
