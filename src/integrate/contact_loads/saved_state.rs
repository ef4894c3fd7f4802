//! The contact-load solver's kept state in a checkpoint ([`crate::checkpoint`]), so that a run
//! resumed while it holds kept factorisations takes the steps the uninterrupted run takes, bit
//! for bit.
//!
//! What the next solve's bits depend on, and is saved:
//! * the structure of the last linear solve ([`super::state::SolveStructure`]): kept while the
//!   pairs stay the same, it may have absorbed flips inside bundles, so it can differ from the
//!   structure a fresh build would give; saved whole;
//! * the call and epoch counters (the ages that retire kept factorisations);
//! * the kept Schur complement factorisations of the components with few loops: a kept factor is
//!   refined against the exact residual, so its values steer the loads; saved as the raw bits of
//!   the factor's storage (strict upper triangle included, as nalgebra keeps it), with their keys,
//!   uses and last call;
//! * the kept sets of the sparse solve ([`super::loop_component`]): which set serves a call
//!   (an exact match, a superset, a set widened by a neighbour's pairs) fixes the ordering and
//!   so the rounding; saved as each set's pairs and last epoch, in the cache's order, and rebuilt
//!   on load by the same deterministic construction (ordering, symbolic factorisation). Their
//!   numeric factors and epoch bases are not saved: each new epoch (every solve after a
//!   checkpoint, which is taken between two steps) factorises again before it reads them;
//! * whether the last solve converged, with its constrained velocities.
//!
//! The round in progress and the scratch are reset by every solve and not saved.

use super::loop_component::ends;
use super::state::{LoadSolverState, SchurEntry, SolveStructure};
use crate::checkpoint::{SavedState, StateError, StateReader, StateWriter};
use nalgebra::{Cholesky, DMatrix};

fn bools(w: &mut StateWriter, v: &[bool]) {
    w.bytes(&v.iter().map(|&b| u8::from(b)).collect::<Vec<u8>>());
}

fn read_bools(r: &mut StateReader<'_>) -> Result<Vec<bool>, StateError> {
    Ok(r.bytes()?.iter().map(|&b| b != 0).collect())
}

fn save_structure(w: &mut StateWriter, s: &SolveStructure) {
    for v in [
        &s.offsets,
        &s.entries,
        &s.parent_pair,
        &s.sparse_offsets,
        &s.sparse_members,
        &s.many_loops,
        &s.sparse_slot_of_pair,
        &s.sparse_particles,
        &s.component_order,
        &s.component_of,
        &s.loop_offsets,
        &s.loop_pairs,
    ] {
        w.u32s(v);
    }
    let components: Vec<[u32; 3]> = s.components.iter().map(|&(a, b, c)| [a, b, c]).collect();
    w.u32s(components.as_flattened());
    bools(w, &s.is_loop);
    w.u64s(&s.keys);
    bools(w, &s.active);
    w.bool(s.built_for.is_some());
    let (n, threshold) = s.built_for.unwrap_or((0, 0));
    w.usize(n);
    w.usize(threshold);
    w.u64(s.builds);
}

fn load_structure(r: &mut StateReader<'_>) -> Result<SolveStructure, StateError> {
    let mut s = SolveStructure::default();
    for v in [
        &mut s.offsets,
        &mut s.entries,
        &mut s.parent_pair,
        &mut s.sparse_offsets,
        &mut s.sparse_members,
        &mut s.many_loops,
        &mut s.sparse_slot_of_pair,
        &mut s.sparse_particles,
        &mut s.component_order,
        &mut s.component_of,
        &mut s.loop_offsets,
        &mut s.loop_pairs,
    ] {
        *v = r.u32s()?;
    }
    let flat = r.u32s()?;
    if flat.len() % 3 != 0 {
        return Err(StateError::Corrupt("the load solve's components".into()));
    }
    s.components = flat.chunks_exact(3).map(|c| (c[0], c[1], c[2])).collect();
    s.is_loop = read_bools(r)?;
    s.keys = r.u64s()?;
    s.active = read_bools(r)?;
    let built = r.bool()?;
    let (n, threshold) = (r.usize()?, r.usize()?);
    s.built_for = built.then_some((n, threshold));
    s.builds = r.u64()?;
    Ok(s)
}

fn save_schur(w: &mut StateWriter, e: &SchurEntry) {
    w.u64s(&e.keys);
    let factor = e.cholesky.l_dirty();
    w.usize(factor.nrows());
    w.f64s(factor.as_slice());
    w.u32(e.uses);
    w.u64(e.last_call);
}

fn load_schur(r: &mut StateReader<'_>) -> Result<SchurEntry, StateError> {
    let keys = r.u64s()?;
    let k = r.usize()?;
    let values = r.f64s()?;
    if k.checked_mul(k) != Some(values.len()) {
        return Err(StateError::Corrupt("a kept Schur factorisation".into()));
    }
    Ok(SchurEntry {
        keys,
        cholesky: Cholesky::pack_dirty(DMatrix::from_vec(k, k, values)),
        uses: r.u32()?,
        last_call: r.u64()?,
    })
}

impl SavedState for LoadSolverState {
    fn save_state(&self, w: &mut StateWriter) -> Result<(), StateError> {
        w.section("contact loads");
        save_structure(w, &self.structure);
        w.u64(self.calls);
        w.u64(self.epoch);
        w.usize(self.schur_cache.len());
        for e in &self.schur_cache {
            save_schur(w, e);
        }
        w.usize(self.loop_solver.cache.len());
        for e in &self.loop_solver.cache {
            w.u64s(&e.keys);
            w.u64(e.last_epoch);
        }
        w.bool(self.converged);
        w.vec3s(&self.velocity);
        Ok(())
    }

    fn load_state(&mut self, r: &mut StateReader<'_>) -> Result<(), StateError> {
        r.section("contact loads")?;
        self.structure = load_structure(r)?;
        self.calls = r.u64()?;
        self.epoch = r.u64()?;
        let n = r.usize()?;
        if n > r.remaining() {
            return Err(StateError::Truncated(format!("{n} Schur factorisations")));
        }
        self.schur_cache = (0..n).map(|_| load_schur(r)).collect::<Result<_, _>>()?;
        let n = r.usize()?;
        if n > r.remaining() {
            return Err(StateError::Truncated(format!("{n} sparse solve sets")));
        }
        self.loop_solver.cache.clear();
        for _ in 0..n {
            let keys = r.u64s()?;
            let last_epoch = r.u64()?;
            // The particle count only sizes the construction's scratch.
            let particles = keys
                .iter()
                .flat_map(|&k| ends(k))
                .max()
                .map_or(0, |p| p as usize + 1);
            let mut entry = self.loop_solver.new_entry(keys, particles);
            entry.last_epoch = last_epoch;
            self.loop_solver.cache.push(entry);
        }
        self.converged = r.bool()?;
        self.velocity = r.vec3s()?;
        Ok(())
    }
}
