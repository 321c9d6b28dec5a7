use glam::Vec3;
use rustc_hash::FxHashMap;
use smallvec::SmallVec;

/// A cell's ids, stored inline up to four (most cells hold one or two drones): a grid of
/// 16,000 drones then clones without an allocation per cell, which the planner does for
/// every trial.
type Ids = SmallVec<[u32; 4]>;

/// A grid cell's integer coordinates.
pub type Cell = (i32, i32, i32);

/// A box of grid cells, both corners included.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct CellRange {
    /// The corner with the smallest coordinates.
    pub lo: Cell,
    /// The corner with the largest coordinates.
    pub hi: Cell,
}

impl CellRange {
    /// Whether `cell` lies in the box.
    pub fn contains(&self, cell: Cell) -> bool {
        (self.lo.0..=self.hi.0).contains(&cell.0)
            && (self.lo.1..=self.hi.1).contains(&cell.1)
            && (self.lo.2..=self.hi.2).contains(&cell.2)
    }
}

/// A uniform grid over 3D space mapping cells to small id lists: the broad phase for
/// neighbour queries. Insert and remove are O(1) on average; a query visits the cells overlapping
/// the query box, so with cells about the query radius in size it costs O(neighbours).
#[derive(Clone, Debug)]
pub struct SpatialHash {
    cell: f32,
    cells: FxHashMap<Cell, Ids>,
}

/// `x.floor() as i32` without `floor`: on the x86-64 baseline (no SSE4.1) `floor` is a
/// library call, and cell lookups were a tenth of the planner's time in it
/// (`run gun --drones 250 --buffer 20`).
pub(crate) fn floor_to_i32(x: f32) -> i32 {
    let truncated = x as i32;
    truncated - i32::from(x < truncated as f32)
}

impl SpatialHash {
    /// An empty grid with cubic cells of side `cell` metres.
    pub fn new(cell: f32) -> SpatialHash {
        SpatialHash {
            cell,
            cells: FxHashMap::default(),
        }
    }

    /// Cell side length.
    pub fn cell_size(&self) -> f32 {
        self.cell
    }

    /// The cell holding `p`.
    pub fn cell_of(&self, p: Vec3) -> Cell {
        let c = p / self.cell;
        (floor_to_i32(c.x), floor_to_i32(c.y), floor_to_i32(c.z))
    }

    /// The cells a query of the box `[lo - r, hi + r]` visits (see [`SpatialHash::for_each_in_box`]).
    pub fn cells_in_box(&self, lo: Vec3, hi: Vec3, r: f32) -> CellRange {
        CellRange {
            lo: self.cell_of(lo - Vec3::splat(r)),
            hi: self.cell_of(hi + Vec3::splat(r)),
        }
    }

    /// Adds `id` at `p`.
    pub fn insert(&mut self, p: Vec3, id: u32) {
        let key = self.cell_of(p);
        self.cells.entry(key).or_default().push(id);
    }

    /// Removes `id` that was inserted at `p`; returns whether it was found.
    pub fn remove(&mut self, p: Vec3, id: u32) -> bool {
        let key = self.cell_of(p);
        if let Some(ids) = self.cells.get_mut(&key)
            && let Some(i) = ids.iter().position(|&x| x == id)
        {
            ids.swap_remove(i);
            if ids.is_empty() {
                self.cells.remove(&key);
            }
            return true;
        }
        false
    }

    /// Moves `id` inserted at `from` to `to`: the same as [`SpatialHash::remove`] then
    /// [`SpatialHash::insert`], ids in a cell left in the same order, with one lookup where
    /// both places share a cell (a tracked sprite's drones mostly stay in theirs).
    pub fn relocate(&mut self, from: Vec3, to: Vec3, id: u32) {
        let key = self.cell_of(from);
        if key != self.cell_of(to) {
            self.remove(from, id);
            self.insert(to, id);
            return;
        }
        let ids = self.cells.entry(key).or_default();
        match ids.iter().position(|&x| x == id) {
            // Swap-removing it and pushing it again leaves the last id in its place.
            Some(i) => {
                let last = ids.len() - 1;
                ids.swap(i, last);
            }
            None => ids.push(id),
        }
    }

    /// Calls `f` for every id in a cell overlapping the box `[lo - r, hi + r]` (a superset of the
    /// ids within `r` of the box; callers check exact distances).
    pub fn for_each_in_box(&self, lo: Vec3, hi: Vec3, r: f32, mut f: impl FnMut(u32)) {
        self.any_in_box(lo, hi, r, |id| {
            f(id);
            false
        });
    }

    /// Whether `pred` holds for some id in a cell overlapping the box `[lo - r, hi + r]`,
    /// asking in the order [`SpatialHash::for_each_in_box`] visits them and stopping at the
    /// first that answers.
    fn any_in_box(&self, lo: Vec3, hi: Vec3, r: f32, mut pred: impl FnMut(u32) -> bool) -> bool {
        let CellRange {
            lo: (x0, y0, z0),
            hi: (x1, y1, z1),
        } = self.cells_in_box(lo, hi, r);
        for x in x0..=x1 {
            for y in y0..=y1 {
                for z in z0..=z1 {
                    if let Some(ids) = self.cells.get(&(x, y, z))
                        && ids.iter().any(|&id| pred(id))
                    {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// Whether `pred` holds for some id in a cell within `r` of `p`; stops at the first.
    pub fn any_near(&self, p: Vec3, r: f32, pred: impl FnMut(u32) -> bool) -> bool {
        self.any_in_box(p, p, r, pred)
    }

    /// Calls `f` for every id in a cell within `r` of `p` (a superset of the ids within `r`).
    pub fn for_each_near(&self, p: Vec3, r: f32, f: impl FnMut(u32)) {
        self.for_each_in_box(p, p, r, f);
    }

    /// The ids in `cell`, in the order queries visit them.
    pub fn ids_in(&self, cell: Cell) -> &[u32] {
        self.cells.get(&cell).map_or(&[], |ids| ids.as_slice())
    }

    /// Number of ids stored.
    pub fn len(&self) -> usize {
        self.cells.values().map(|ids| ids.len()).sum()
    }

    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_neighbours_across_cell_borders_and_forgets_removed() {
        let mut g = SpatialHash::new(1.0);
        g.insert(Vec3::new(0.99, 0.0, 0.0), 1);
        g.insert(Vec3::new(1.01, 0.0, 0.0), 2);
        g.insert(Vec3::new(5.0, 0.0, 0.0), 3);
        let mut found = Vec::new();
        g.for_each_near(Vec3::new(1.0, 0.0, 0.0), 0.5, |id| found.push(id));
        found.sort();
        assert_eq!(found, vec![1, 2]);
        assert!(g.remove(Vec3::new(1.01, 0.0, 0.0), 2));
        assert_eq!(g.len(), 2);
    }

    #[test]
    fn cells_are_floored_on_both_sides_of_zero() {
        for x in [-2.5f32, -1.0, -0.5, -1e-7, 0.0, 0.5, 1.0, 2.5, 1e9, -1e9] {
            assert_eq!(floor_to_i32(x), x.floor() as i32, "{x}");
        }
    }

    #[test]
    fn relocating_leaves_every_cell_as_removing_and_inserting_would() {
        let ids_near = |g: &SpatialHash, p: Vec3| {
            let mut found = Vec::new();
            g.for_each_near(p, 0.1, |id| found.push(id));
            found
        };
        let start = [0.1, 0.2, 0.3, 0.4, 0.5, 2.5].map(|x| Vec3::new(x, 0.0, 0.0));
        // Within one cell, from one cell to another, onto a place it was never inserted at.
        let moves = [
            (1, 0.2, 0.9),
            (0, 0.1, 0.15),
            (4, 0.5, 2.6),
            (5, 2.5, 0.7),
            (9, 3.0, 0.8),
        ];
        let (mut relocated, mut reinserted) = (SpatialHash::new(1.0), SpatialHash::new(1.0));
        for (id, &p) in start.iter().enumerate() {
            relocated.insert(p, id as u32);
            reinserted.insert(p, id as u32);
        }
        for (id, from, to) in moves {
            let (from, to) = (Vec3::new(from, 0.0, 0.0), Vec3::new(to, 0.0, 0.0));
            relocated.relocate(from, to, id);
            reinserted.remove(from, id);
            reinserted.insert(to, id);
        }
        for x in [0.5, 2.5] {
            let p = Vec3::new(x, 0.0, 0.0);
            assert_eq!(
                ids_near(&relocated, p),
                ids_near(&reinserted, p),
                "cell at x = {x}"
            );
        }
        assert_eq!(
            ids_near(&relocated, Vec3::new(0.5, 0.0, 0.0)),
            [1, 0, 2, 3, 5, 9]
        );
    }

    #[test]
    fn any_near_stops_at_the_first_id_that_answers() {
        let mut g = SpatialHash::new(1.0);
        for id in 0..5 {
            g.insert(Vec3::new(id as f32 * 0.1, 0.0, 0.0), id);
        }
        g.insert(Vec3::new(9.0, 0.0, 0.0), 9);
        let mut asked = 0;
        assert!(g.any_near(Vec3::ZERO, 0.5, |_| {
            asked += 1;
            true
        }));
        assert_eq!(asked, 1);
        assert!(
            !g.any_near(Vec3::ZERO, 0.5, |id| id == 9),
            "9 is out of reach"
        );
        assert!(g.any_near(Vec3::new(9.2, 0.0, 0.0), 0.5, |id| id == 9));
    }
}
