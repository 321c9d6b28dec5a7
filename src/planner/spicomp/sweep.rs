//! The conflict sweep of a drafted step: every pair closer than the clearance while at least
//! one of the two moves. A draft is swept again after each repair, and a repair moves a few
//! drones, so the sweep remembers what it saw ([`SweepMemo`]) and then checks again only the
//! movers whose neighbourhood changed, keeping the rest of its last answer. The frames of one
//! tick differ in few drones (a player's sprite), so a frame's opening starts from the last
//! opening's sweep ([`OpeningSweep`]), whichever frame it was. The answer is the one a full
//! sweep gives, pair for pair and in the same order (debug builds check this): each mover's
//! pairs in the order of the other drone, so it does not depend on how a broad phase's
//! cells came to be ordered.

use super::*;
use crate::motion::Cell;
use rayon::prelude::*;

/// Swarms from this size have a full sweep run on the thread pool; a smaller sweep takes
/// less time than handing it to the pool...
const PARALLEL_CONFLICTS_FROM: usize = 2048;
/// ... in chunks of this many drones.
const CONFLICT_CHUNK: usize = 512;
/// More changed places than this since the last sweep, and a full sweep is cheaper than
/// finding the movers near them.
const INCREMENTAL_CHANGES_MAX: usize = 1024;

/// A conflict: the drone whose check found it, the other drone, and how close they come.
pub(super) type Conflict = (u32, u32, f32);

/// What a draft's last conflict sweep saw and found.
#[derive(Clone, Default)]
pub(super) struct SweepMemo {
    last: Option<LastSweep>,
}

/// The last opening's sweep, which the next opening starts from: at 16,000 drones an opening
/// has about 5,300 movers, and the next frame of the same tick differs from it in 110–240
/// drones (`run shapes --drones 16000 --autoplay 7 --seed 7`).
#[derive(Clone, Default, Debug)]
pub(super) struct OpeningSweep(std::cell::RefCell<Option<LastSweep>>);

impl OpeningSweep {
    /// Starts `draft`'s sweeps from the last opening's.
    pub(super) fn seed(&self, draft: &mut Draft) {
        draft.sweep.last = self.0.borrow_mut().take();
    }

    /// Keeps `draft`'s opening sweep for the next opening.
    pub(super) fn keep(&self, draft: &Draft) {
        self.0.borrow_mut().clone_from(&draft.sweep.last);
    }
}

#[derive(Clone, Debug)]
struct LastSweep {
    from: Vec<Vec3>,
    to: Vec<Vec3>,
    depart: Vec<f32>,
    tracked: BitSet,
    conflicts: Vec<Conflict>,
}

impl Spicomp {
    /// All pairs (a, b, distance) closer than the clearance during the draft's step, where at
    /// least one of the two moves, in the order of the first drone. Large swarms are checked
    /// in chunks on every core (each mover's neighbourhood is read-only here), joined in order,
    /// so the result does not depend on the threads.
    pub(super) fn draft_conflicts(
        &self,
        parent_plan: &FramePlan,
        draft: &mut Draft,
    ) -> Vec<Conflict> {
        let sweep = ConflictSweep {
            step: self.step as f32,
            clearance: self.clearance(),
            radius: self.query_radius(),
            parent_positions: &parent_plan.positions,
            draft,
        };
        let found = match draft.sweep.last.as_ref() {
            Some(last) => sweep
                .movers_to_check_again(last)
                .map(|again| sweep.run_again(last, &again)),
            None => None,
        };
        let conflicts = found.unwrap_or_else(|| self.full_sweep(&sweep));
        debug_assert!(
            same_conflicts(&conflicts, &self.full_sweep(&sweep)),
            "the sweep after a repair differs from a full sweep"
        );
        draft
            .sweep
            .remember(parent_plan, &draft.plan, &draft.tracked, &conflicts);
        conflicts
    }

    fn full_sweep(&self, sweep: &ConflictSweep) -> Vec<Conflict> {
        let drones = self.drones;
        if drones < PARALLEL_CONFLICTS_FROM {
            let mut out = Vec::new();
            sweep.run(0..drones, &mut out);
            return out;
        }
        let chunks = drones.div_ceil(CONFLICT_CHUNK);
        let found: Vec<Vec<Conflict>> = (0..chunks)
            .into_par_iter()
            .map(|c| {
                let mut out = Vec::new();
                sweep.run(
                    c * CONFLICT_CHUNK..drones.min((c + 1) * CONFLICT_CHUNK),
                    &mut out,
                );
                out
            })
            .collect();
        found.concat()
    }
}

impl SweepMemo {
    fn remember(
        &mut self,
        parent_plan: &FramePlan,
        plan: &FramePlan,
        tracked: &BitSet,
        conflicts: &[Conflict],
    ) {
        let last = self.last.get_or_insert_with(|| LastSweep {
            from: Vec::new(),
            to: Vec::new(),
            depart: Vec::new(),
            tracked: tracked.clone(),
            conflicts: Vec::new(),
        });
        copy_into(&mut last.from, &parent_plan.positions);
        copy_into(&mut last.to, &plan.positions);
        copy_into(&mut last.depart, &plan.depart);
        last.tracked.clone_from(tracked);
        copy_into(&mut last.conflicts, conflicts);
    }
}

fn copy_into<T: Copy>(into: &mut Vec<T>, from: &[T]) {
    into.clear();
    into.extend_from_slice(from);
}

/// Whether two sweeps found the same pairs in the same order (distances compared exactly:
/// the same pair is measured by the same code).
fn same_conflicts(a: &[Conflict], b: &[Conflict]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.0 == y.0 && x.1 == y.1 && x.2.to_bits() == y.2.to_bits())
}

/// What a conflict sweep reads, shareable between threads.
struct ConflictSweep<'a> {
    step: f32,
    clearance: f32,
    radius: f32,
    parent_positions: &'a [Vec3],
    draft: &'a Draft,
}

impl ConflictSweep<'_> {
    fn moves(&self, i: usize) -> bool {
        self.parent_positions[i] != self.draft.plan.positions[i]
    }

    /// The conflicts of the movers among `drones`, appended to `out` in drone order.
    fn run(&self, drones: std::ops::Range<usize>, out: &mut Vec<Conflict>) {
        for i in drones {
            self.check(i, out);
        }
    }

    /// The conflicts drone `i` reports (if it moves), in the order of the other drone: with
    /// every neighbour that holds, and with every neighbour after it that moves too (the
    /// others report the pair themselves).
    fn check(&self, i: usize, out: &mut Vec<Conflict>) {
        let (draft, positions) = (self.draft, &self.draft.plan.positions);
        if !self.moves(i) {
            return;
        }
        let first = out.len();
        let mi = DelayedMove {
            from: self.parent_positions[i],
            to: positions[i],
            delay: draft.plan.depart[i],
        };
        draft.grid.for_each_near(mi.to, self.radius, |j| {
            let j = j as usize;
            if j == i {
                return;
            }
            let mj = DelayedMove {
                from: self.parent_positions[j],
                to: positions[j],
                delay: draft.plan.depart[j],
            };
            let j_moves = mj.from != mj.to;
            if j_moves && j < i {
                return; // the pair is seen from j's side
            }
            if draft.tracked.get(i) && draft.tracked.get(j) && same_motion(&mi, &mj) {
                return; // one sprite moving rigidly: distances stay as in the frame
            }
            if surely_clear(&mi, &mj, self.clearance) {
                return;
            }
            let d = min_distance_delayed(&mi, &mj, self.step);
            if d < self.clearance {
                out.push((i as u32, j as u32, d));
            }
        });
        out[first..].sort_unstable_by_key(|c| c.1);
    }

    /// The drones whose part of the answer may differ from the last sweep's: those whose own
    /// move, delay or tracking changed, and the movers whose query visits a cell where one of
    /// those stood or stands. `None` when so much changed that a full sweep is the cheaper
    /// way.
    fn movers_to_check_again(&self, last: &LastSweep) -> Option<BitSet> {
        let draft = self.draft;
        let drones = last.to.len();
        let mut again = BitSet::new(drones);
        let mut changed_cells: Vec<Cell> = Vec::new();
        for i in 0..drones {
            if self.parent_positions[i] != last.from[i]
                || draft.plan.positions[i] != last.to[i]
                || draft.plan.depart[i].to_bits() != last.depart[i].to_bits()
                || draft.tracked.get(i) != last.tracked.get(i)
            {
                again.set(i, true);
                changed_cells.push(draft.grid.cell_of(last.to[i]));
                changed_cells.push(draft.grid.cell_of(draft.plan.positions[i]));
            }
            if changed_cells.len() > INCREMENTAL_CHANGES_MAX {
                return None;
            }
        }
        changed_cells.sort_unstable();
        changed_cells.dedup();
        // A mover's query reaches less than a cell from its own (the cells are twice the
        // query radius), so the movers whose query visits a changed cell stand in it or in
        // one of the 26 around it.
        debug_assert!(draft.grid.cell_size() >= self.radius);
        for &(x, y, z) in &changed_cells {
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        for &i in draft.grid.ids_in((x + dx, y + dy, z + dz)) {
                            let i = i as usize;
                            if !again.get(i)
                                && self.moves(i)
                                && draft
                                    .grid
                                    .cells_in_box(
                                        draft.plan.positions[i],
                                        draft.plan.positions[i],
                                        self.radius,
                                    )
                                    .contains((x, y, z))
                            {
                                again.set(i, true);
                            }
                        }
                    }
                }
            }
        }
        Some(again)
    }

    /// The last answer with the parts of the drones in `again` checked anew, in drone order.
    fn run_again(&self, last: &LastSweep, again: &BitSet) -> Vec<Conflict> {
        let mut out = Vec::with_capacity(last.conflicts.len());
        let mut kept = last.conflicts.iter().peekable();
        for i in again.ones() {
            while let Some(&&c) = kept.peek()
                && c.0 as usize <= i
            {
                kept.next();
                if !again.get(c.0 as usize) {
                    out.push(c);
                }
            }
            self.check(i, &mut out);
        }
        out.extend(kept.filter(|c| !again.get(c.0 as usize)));
        out
    }
}
