//! What the event log says about chains: the changes a presenter wants, one line each, the
//! rest summarised.
//!
//! On the fast paths bond states are drawn afresh at every analysis, so chains split and rejoin
//! from one frame to the next; reporting every change of [`ChainTracker`] fills the log with
//! `chain #1263 broke into #1263 (3) + #1801 (2)` lines that mean nothing. The log reads the
//! chains through two filters:
//!
//! 1. **Hysteresis over samples**: the chains are those of
//!    [`LastingClusters`](super::lasting_clusters), which join two particles only when they
//!    shared a contact cluster in three of the last five frames, so a split or join of one or
//!    two frames is never seen; and every change below must hold for `persistence` frames
//!    ([`PERSISTENCE_FRAMES`]) before it is written.
//! 2. **Minimum size with hysteresis**: only chains of `min_size` particles or more are
//!    reported (the recording uses [`MIN_REPORTED_CHAIN_SIZE`], a quarter of the 06-C05 box
//!    length in particles), and once reported a chain lasts while it keeps half of that.
//!
//! The lines:
//!
//! - a chain is **established** once it has had at least `min_size` particles for
//!   `persistence` frames in a row: "chain #7 formed (12 particles)", or "chain #9 split off #7
//!   (11 particles)" when most of its particles were last in the established chain #7 (a big
//!   chain broke in two);
//! - an established chain **ends** when its id retires (its particles all went to other chains
//!   or became singlets) or it stays below `keep_size = ceil(min_size / 2)` for `persistence`
//!   frames. Its end is judged `persistence` frames later from where its last particles are
//!   then: most of them in another established chain: "chain #4 merged into #7 (32 particles)"
//!   (two big chains merged); most of them in one chain that is not established: the same chain
//!   under a new id (the tracker gave it one after a brief split or dissolution), which silently
//!   takes over the established status; otherwise "chain #4 broke up (16 particles; largest part
//!   4)" or "chain #4 dissolved (16 particles)";
//! - everything the tracker saw (every chain of two or more, announced or not) is counted and
//!   summarised every `summary_every` frames ([`SUMMARY_EVERY_FRAMES`]) and at the end: "t =
//!   1.0e-4 .. 2.0e-4 s: 120 chains formed, 97 broke, 88 merged, 31 dissolved (most for less
//!   than 3 frames); 4 lasting changes listed".
//!
//! The double layer's opening of the contacts is an engine event, logged beside these.
//!
//! A line is written in the frame a change is confirmed and names the time it began; so a
//! lasting change appears `persistence - 1` frames after it happened (and a frame more for the
//! lasting clusters). No physics units: sizes are particle counts, times seconds.
//!
//! [`MIN_REPORTED_CHAIN_SIZE`]: super::layout::MIN_REPORTED_CHAIN_SIZE

use std::collections::HashMap;

use super::chain_identity::{ChainEvent, ChainId};

/// Frames a change must last before it is reported: 25 ms of the main command's 1 s. Over
/// 0.1 s of 06-C05 (200 frames) the event log had 46 lines with five, 61 with three.
pub const PERSISTENCE_FRAMES: u32 = 5;
/// Frames between two summaries of the transient changes (about 5 per run at the default
/// cadence of 200 frames).
pub const SUMMARY_EVERY_FRAMES: u32 = 40;

/// One line for the event log.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainLine {
    /// The chain whose colour suits the line (`None`: a summary).
    pub chain: Option<ChainId>,
    /// The text.
    pub text: String,
}

/// A chain seen with `min_size` particles or more, not yet established.
#[derive(Clone, Debug)]
struct Candidate {
    frames: u32,
    since_s: f64,
    origin: Option<ChainId>,
}

/// An established chain.
#[derive(Clone, Debug)]
struct Established {
    /// Its particles the last frame it had `keep_size` or more.
    members: Vec<u32>,
    /// Frames in a row it has had fewer than `keep_size` particles.
    below: u32,
    /// When it first fell below (or 0).
    below_since_s: f64,
}

/// An established chain that has ended, waiting to be judged.
#[derive(Clone, Debug)]
struct Ending {
    id: ChainId,
    members: Vec<u32>,
    since_s: f64,
    waited: u32,
}

/// Counts of the tracker's changes since the last summary.
#[derive(Clone, Copy, Debug, Default)]
struct Counts {
    formed: usize,
    broke: usize,
    merged: usize,
    dissolved: usize,
    lasting: usize,
}

impl Counts {
    fn is_empty(&self) -> bool {
        self.formed + self.broke + self.merged + self.dissolved + self.lasting == 0
    }
}

/// The chain part of the event log; fed every frame after [`ChainTracker::update`].
///
/// [`ChainTracker::update`]: super::chain_identity::ChainTracker::update
#[derive(Clone, Debug)]
pub struct ChainLog {
    min_size: usize,
    /// Particles an established chain keeps while it lasts: half of `min_size`, rounded up.
    keep_size: usize,
    persistence: u32,
    summary_every: u32,
    candidates: HashMap<ChainId, Candidate>,
    established: HashMap<ChainId, Established>,
    endings: Vec<Ending>,
    /// The established chain each particle was last in.
    last_established: Vec<Option<ChainId>>,
    counts: Counts,
    frames_since_summary: u32,
    summary_since_s: Option<f64>,
    last_time_s: f64,
}

impl ChainLog {
    /// Reports chains of `min_size` particles or more (at least 2) whose changes last
    /// `persistence` frames (at least 1), and summarises the rest every `summary_every` frames.
    pub fn new(min_size: usize, persistence: u32, summary_every: u32) -> Self {
        Self {
            min_size: min_size.max(2),
            keep_size: min_size.max(2).div_ceil(2).max(2),
            persistence: persistence.max(1),
            summary_every: summary_every.max(1),
            candidates: HashMap::new(),
            established: HashMap::new(),
            endings: Vec::new(),
            last_established: Vec::new(),
            counts: Counts::default(),
            frames_since_summary: 0,
            summary_since_s: None,
            last_time_s: 0.0,
        }
    }

    /// Takes one frame: the chain of every particle (the tracker's [`chain_of`]), the tracker's
    /// events of this frame, and the frame's time, s. Returns the lines to log now.
    ///
    /// [`chain_of`]: super::chain_identity::ChainTracker::chain_of
    pub fn update(
        &mut self,
        chain_of: &[Option<ChainId>],
        events: &[ChainEvent],
        time_s: f64,
    ) -> Vec<ChainLine> {
        if chain_of.len() != self.last_established.len() {
            // A new particle count: the tracker restarted its history, and so does the log.
            self.candidates.clear();
            self.established.clear();
            self.endings.clear();
            self.last_established = vec![None; chain_of.len()];
        }
        self.summary_since_s.get_or_insert(time_s);
        self.last_time_s = time_s;
        self.count(events);
        let members = members_by_chain(chain_of);
        let mut lines = Vec::new();

        self.follow_established(&members, time_s);
        self.judge_endings(chain_of, &members, &mut lines);
        self.establish(&members, time_s, &mut lines);

        self.counts.lasting += lines.len();
        for (last, id) in self.last_established.iter_mut().zip(chain_of) {
            if let Some(id) = id
                && self.established.contains_key(id)
            {
                *last = Some(*id);
            }
        }
        self.frames_since_summary += 1;
        if self.frames_since_summary >= self.summary_every {
            lines.extend(self.summary(time_s));
        }
        lines
    }

    /// The summary of what is counted since the last one (none when nothing happened); call at
    /// the end of the run.
    pub fn finish(&mut self) -> Option<ChainLine> {
        self.summary(self.last_time_s)
    }

    fn count(&mut self, events: &[ChainEvent]) {
        for event in events {
            match event {
                ChainEvent::Formed { .. } => self.counts.formed += 1,
                ChainEvent::Broken { .. } => self.counts.broke += 1,
                ChainEvent::Merged { .. } => self.counts.merged += 1,
                ChainEvent::Dissolved { .. } => self.counts.dissolved += 1,
            }
        }
    }

    /// Updates the established chains; those that retired or stayed small too long start
    /// ending.
    fn follow_established(&mut self, members: &HashMap<ChainId, Vec<u32>>, time_s: f64) {
        let (keep_size, persistence) = (self.keep_size, self.persistence);
        let mut ended = Vec::new();
        for (&id, chain) in &mut self.established {
            match members.get(&id) {
                Some(now) if now.len() >= keep_size => {
                    chain.members.clone_from(now);
                    chain.below = 0;
                }
                Some(_) => {
                    if chain.below == 0 {
                        chain.below_since_s = time_s;
                    }
                    chain.below += 1;
                    if chain.below >= persistence {
                        // Small for long enough: judged at once from where its particles are.
                        ended.push((id, chain.below_since_s, persistence));
                    }
                }
                None => ended.push((id, time_s, 0)),
            }
        }
        for (id, since_s, waited) in ended {
            let chain = self.established.remove(&id).expect("listed above");
            self.endings.push(Ending {
                id,
                members: chain.members,
                since_s,
                waited,
            });
        }
        self.endings.sort_by_key(|e| e.id);
    }

    /// Judges the endings that have waited long enough.
    fn judge_endings(
        &mut self,
        chain_of: &[Option<ChainId>],
        members: &HashMap<ChainId, Vec<u32>>,
        lines: &mut Vec<ChainLine>,
    ) {
        let persistence = self.persistence;
        let mut waiting = Vec::new();
        for mut ending in std::mem::take(&mut self.endings) {
            if ending.waited < persistence {
                ending.waited += 1;
            }
            if ending.waited < persistence {
                waiting.push(ending);
                continue;
            }
            let mut parts: HashMap<ChainId, usize> = HashMap::new();
            for &i in &ending.members {
                if let Some(Some(id)) = chain_of.get(i as usize) {
                    *parts.entry(*id).or_default() += 1;
                }
            }
            let size = ending.members.len();
            let largest = parts
                .iter()
                .map(|(&id, &n)| (n, std::cmp::Reverse(id)))
                .max()
                .map(|(n, std::cmp::Reverse(id))| (id, n));
            let at = format!("t = {:.4e} s", ending.since_s);
            match largest {
                Some((into, n)) if 2 * n >= size && into != ending.id => {
                    if self.established.contains_key(&into) {
                        let now = members.get(&into).map_or(0, Vec::len);
                        lines.push(ChainLine {
                            chain: Some(into),
                            text: format!(
                                "{at}: chain {} merged into {into} ({now} particles)",
                                ending.id
                            ),
                        });
                    } else {
                        // The same particles under a new id: it carries on, unannounced.
                        self.candidates.remove(&into);
                        self.established.insert(
                            into,
                            Established {
                                members: members.get(&into).cloned().unwrap_or_default(),
                                below: 0,
                                below_since_s: 0.0,
                            },
                        );
                    }
                }
                // Spread over small chains, or still most of itself but too small for long.
                Some((_, n)) => lines.push(ChainLine {
                    chain: Some(ending.id),
                    text: format!(
                        "{at}: chain {} broke up ({size} particles; largest part {n})",
                        ending.id
                    ),
                }),
                None => lines.push(ChainLine {
                    chain: Some(ending.id),
                    text: format!("{at}: chain {} dissolved ({size} particles)", ending.id),
                }),
            }
        }
        self.endings = waiting;
    }

    /// Counts the frames of the chains large enough and announces those that lasted.
    fn establish(
        &mut self,
        members: &HashMap<ChainId, Vec<u32>>,
        time_s: f64,
        lines: &mut Vec<ChainLine>,
    ) {
        let mut large: Vec<(ChainId, &Vec<u32>)> = members
            .iter()
            .filter(|(id, m)| m.len() >= self.min_size && !self.established.contains_key(id))
            .map(|(&id, m)| (id, m))
            .collect();
        large.sort_by_key(|(id, _)| *id);
        self.candidates
            .retain(|id, _| large.iter().any(|(l, _)| l == id));
        for (id, now) in large {
            let origin = self.origin(now);
            let candidate = self.candidates.entry(id).or_insert(Candidate {
                frames: 0,
                since_s: time_s,
                origin,
            });
            candidate.frames += 1;
            if candidate.frames < self.persistence {
                continue;
            }
            let candidate = self.candidates.remove(&id).expect("present");
            let at = format!("t = {:.4e} s", candidate.since_s);
            let size = now.len();
            let text = match candidate
                .origin
                .filter(|o| self.established.contains_key(o))
            {
                Some(parent) => {
                    format!("{at}: chain {id} split off {parent} ({size} particles)")
                }
                None => format!("{at}: chain {id} formed ({size} particles)"),
            };
            lines.push(ChainLine {
                chain: Some(id),
                text,
            });
            self.established.insert(
                id,
                Established {
                    members: now.clone(),
                    below: 0,
                    below_since_s: 0.0,
                },
            );
        }
    }

    /// The established chain that at least half of `members` were last in, if any.
    fn origin(&self, members: &[u32]) -> Option<ChainId> {
        let mut held: HashMap<ChainId, usize> = HashMap::new();
        for &i in members {
            if let Some(Some(id)) = self.last_established.get(i as usize) {
                *held.entry(*id).or_default() += 1;
            }
        }
        held.into_iter()
            .filter(|&(_, n)| 2 * n >= members.len())
            .max_by_key(|&(id, n)| (n, std::cmp::Reverse(id)))
            .map(|(id, _)| id)
    }

    fn summary(&mut self, time_s: f64) -> Option<ChainLine> {
        let counts = std::mem::take(&mut self.counts);
        let since = self.summary_since_s.replace(time_s);
        self.frames_since_summary = 0;
        if counts.is_empty() {
            return None;
        }
        let since = since.unwrap_or(time_s);
        let lasting = match counts.lasting {
            1 => "1 lasting change listed".to_owned(),
            n => format!("{n} lasting changes listed"),
        };
        Some(ChainLine {
            chain: None,
            text: format!(
                "t = {since:.4e} .. {time_s:.4e} s: {} chains formed, {} broke, {} merged, {} \
                 dissolved (most for less than {} frames); {lasting}",
                counts.formed, counts.broke, counts.merged, counts.dissolved, self.persistence
            ),
        })
    }
}

/// The particles of every chain, in particle order.
fn members_by_chain(chain_of: &[Option<ChainId>]) -> HashMap<ChainId, Vec<u32>> {
    let mut members: HashMap<ChainId, Vec<u32>> = HashMap::new();
    for (i, id) in chain_of.iter().enumerate() {
        if let Some(id) = id {
            members.entry(*id).or_default().push(i as u32);
        }
    }
    members
}

#[cfg(test)]
mod tests {
    use super::super::chain_identity::ChainTracker;
    use super::*;
    use crate::viewer::test_labels::labels;

    /// Feeds the frames (one pattern each, 1 ms apart) and returns the texts of every line.
    fn run(frames: &[&str]) -> Vec<String> {
        run_from(3, frames)
    }

    /// [`run`] reporting chains from `min_size` particles on.
    fn run_from(min_size: usize, frames: &[&str]) -> Vec<String> {
        let mut tracker = ChainTracker::new();
        let mut log = ChainLog::new(min_size, 3, 1000);
        let mut out = Vec::new();
        for (k, f) in frames.iter().enumerate() {
            let events = tracker.update(&labels(f));
            out.extend(
                log.update(tracker.chain_of(), &events, k as f64 * 1e-3)
                    .into_iter()
                    .map(|l| l.text),
            );
        }
        out
    }

    #[test]
    fn a_chain_is_announced_once_it_lasted_and_flicker_is_silent() {
        let lines = run(&[
            "aaa.....", // #1 seen
            "aa......", // too small
            "aaa.....", // seen again: the count starts over
            "aaa.bb..", "aaaa.bb.", // third frame in a row
            "aa.a....", // small for one frame: nothing
            "aaaa....",
        ]);
        assert_eq!(lines, ["t = 2.0000e-3 s: chain #1 formed (4 particles)"]);
    }

    #[test]
    fn a_split_that_rejoins_at_once_is_not_reported_and_a_lasting_one_is() {
        let flicker = run(&[
            "aaaaaaa", "aaaaaaa", "aaaaaaa", "aaa.bbb", "aaaaaaa", "aaaaaaa", "aaaaaaa",
        ]);
        assert_eq!(flicker, ["t = 0.0000e0 s: chain #1 formed (7 particles)"]);
        let lasting = run(&[
            "aaaaaaa", "aaaaaaa", "aaaaaaa", "aaaa.bb", "aaa.bbb", "aaa.bbb", "aaa.bbb",
        ]);
        assert_eq!(
            lasting,
            [
                "t = 0.0000e0 s: chain #1 formed (7 particles)",
                "t = 4.0000e-3 s: chain #2 split off #1 (3 particles)"
            ]
        );
    }

    #[test]
    fn a_lasting_merge_and_a_dissolution_are_reported_once() {
        let lines = run(&[
            "aaa.bbb", "aaa.bbb", "aaa.bbb", "aaaaaaa", "aaaaaaa", "aaaaaaa", "aaaaaaa", ".......",
            ".......", ".......", ".......",
        ]);
        assert_eq!(
            lines,
            [
                "t = 0.0000e0 s: chain #1 formed (3 particles)",
                "t = 0.0000e0 s: chain #2 formed (3 particles)",
                "t = 3.0000e-3 s: chain #2 merged into #1 (7 particles)",
                "t = 7.0000e-3 s: chain #1 dissolved (7 particles)"
            ]
        );
    }

    #[test]
    fn a_chain_that_dissolves_for_one_frame_carries_on_under_its_new_id() {
        let lines = run(&[
            "aaaa..", "aaaa..", "aaaa..", "......", "bbbb..", "bbbb..", "bbbb..", "bbbb..",
        ]);
        // #1 retires, #2 holds the same particles: no end and no new chain reported.
        assert_eq!(lines, ["t = 0.0000e0 s: chain #1 formed (4 particles)"]);
    }

    #[test]
    fn a_chain_small_for_long_enough_breaks_up() {
        let frames = ["aaaaaa", "aaaaaa", "aaaaaa", "aa.bb.", "aa.bb.", "aa.bb."];
        assert_eq!(
            run_from(6, &frames),
            [
                "t = 0.0000e0 s: chain #1 formed (6 particles)",
                "t = 3.0000e-3 s: chain #1 broke up (6 particles; largest part 2)"
            ]
        );
    }

    #[test]
    fn an_established_chain_lasts_while_it_keeps_half_its_reporting_size() {
        // Reported from 6 particles on, kept down to 3: losing three for long is no event.
        let frames = [
            "aaaaaa", "aaaaaa", "aaaaaa", "aaa...", "aaa...", "aaa...", "aaa...", "aaaaaa",
        ];
        assert_eq!(
            run_from(6, &frames),
            ["t = 0.0000e0 s: chain #1 formed (6 particles)"]
        );
    }

    #[test]
    fn the_summary_counts_every_change_the_tracker_saw() {
        let mut tracker = ChainTracker::new();
        let mut log = ChainLog::new(3, 3, 4);
        let frames = ["aa....", "......", "aa.bb.", "aaaaa."];
        let mut lines = Vec::new();
        for (k, f) in frames.iter().enumerate() {
            let events = tracker.update(&labels(f));
            lines.extend(log.update(tracker.chain_of(), &events, k as f64));
        }
        assert_eq!(lines.len(), 1, "{lines:?}");
        assert_eq!(lines[0].chain, None);
        assert_eq!(
            lines[0].text,
            "t = 0.0000e0 .. 3.0000e0 s: 3 chains formed, 0 broke, 1 merged, 1 dissolved \
             (most for less than 3 frames); 0 lasting changes listed"
        );
        assert_eq!(log.finish(), None, "nothing new since the summary");
    }
}
