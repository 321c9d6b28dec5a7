//! The verifier's own geometry, in `f64`: piecewise-linear paths and a uniform-cell point index
//! (for the frames' pixels). Written apart from `crate::motion` on purpose, so that a bug there
//! cannot hide itself here; the distances between drones are parry's ([`super::approach`]).

use glam::DVec3;

/// A timed point of a piecewise-linear path: `(t, position)`.
pub(crate) type Point = (f64, DVec3);

/// Position at `t` on a path with strictly increasing times (held before the first point and
/// after the last). An empty path is at the origin.
pub(crate) fn position_at(path: &[Point], t: f64) -> DVec3 {
    let n = path.len();
    if n == 0 {
        return DVec3::ZERO;
    }
    if t <= path[0].0 {
        return path[0].1;
    }
    if t >= path[n - 1].0 {
        return path[n - 1].1;
    }
    let i = path.partition_point(|w| w.0 <= t).clamp(1, n - 1);
    between(path[i - 1], path[i], t)
}

/// Position at `t` given `i`, the index of the last point at or before `t` (0 when `t` comes
/// before the first point); agrees bit for bit with [`position_at`].
pub(crate) fn position_from(path: &[Point], i: usize, t: f64) -> DVec3 {
    match path.len() {
        0 => DVec3::ZERO,
        _ if t <= path[0].0 => path[0].1,
        n if i + 1 >= n => path[n - 1].1,
        _ => between(path[i], path[i + 1], t),
    }
}

/// One position per path, for evaluating many paths at increasing times: evaluating a drone's
/// path a little later than last time costs a step or two instead of a binary search (whose
/// cache misses dominate when thousands of paths are read at every tick).
#[derive(Clone, Debug)]
pub(crate) struct Cursors(Vec<usize>);

impl Cursors {
    /// Cursors for `n` paths, all at their start.
    pub(crate) fn new(n: usize) -> Cursors {
        Cursors(vec![0; n])
    }

    /// Index of the last point of `path` at or before `t` (0 when `t` is before the first),
    /// remembered for path `d`. Works for any `t`; fastest for slowly increasing ones.
    pub(crate) fn seek(&mut self, d: usize, path: &[Point], t: f64) -> usize {
        let mut i = self.0[d];
        if i >= path.len() || (i > 0 && path[i].0 > t) {
            i = path.partition_point(|p| p.0 <= t).saturating_sub(1);
        } else {
            let mut steps = 0;
            while i + 1 < path.len() && path[i + 1].0 <= t {
                i += 1;
                steps += 1;
                if steps == 8 {
                    i += path[i..].partition_point(|p| p.0 <= t).saturating_sub(1);
                    break;
                }
            }
        }
        self.0[d] = i;
        i
    }

    /// Position of path `d` at `t`.
    pub(crate) fn position(&mut self, d: usize, path: &[Point], t: f64) -> DVec3 {
        let i = self.seek(d, path, t);
        position_from(path, i, t)
    }
}

/// Linear interpolation between two timed points; exact (`a`) when both positions are equal.
pub(crate) fn between(a: Point, b: Point, t: f64) -> DVec3 {
    let span = b.0 - a.0;
    if span <= 0.0 {
        return b.1;
    }
    let s = ((t - a.0) / span).clamp(0.0, 1.0);
    a.1 + (b.1 - a.1) * s
}

/// Integer cell of a coordinate (saturating for huge values, 0 for NaN).
pub(crate) fn cell_of(p: DVec3, cell: f64) -> [i64; 3] {
    [
        (p.x / cell).floor() as i64,
        (p.y / cell).floor() as i64,
        (p.z / cell).floor() as i64,
    ]
}

/// Items in uniform integer cells, for "which items lie in cells `lo..=hi`". Dense (a counting
/// sort over the occupied box) when that box has not many more cells than items, which is the
/// usual case for a display; sorted cells with binary search otherwise. Buffers are reused
/// across rebuilds.
#[derive(Clone, Debug, Default)]
pub(crate) struct CellGrid {
    dense: bool,
    origin: [i64; 3],
    dims: [usize; 3],
    starts: Vec<u32>,
    ids: Vec<u32>,
    sorted: Vec<([i64; 3], u32)>,
}

impl CellGrid {
    /// Rebuilds the grid from `(cell, id)` items.
    pub(crate) fn rebuild(&mut self, items: &[([i64; 3], u32)]) {
        self.starts.clear();
        self.ids.clear();
        self.sorted.clear();
        let mut lo = [i64::MAX; 3];
        let mut hi = [i64::MIN; 3];
        for (key, _) in items {
            for a in 0..3 {
                lo[a] = lo[a].min(key[a]);
                hi[a] = hi[a].max(key[a]);
            }
        }
        let limit = 8 * items.len() as u128 + 4096;
        let mut cells: u128 = 1;
        let mut dims = [0usize; 3];
        for a in 0..3 {
            let d = (hi[a] as i128 - lo[a] as i128 + 1).max(1) as u128;
            dims[a] = d.min(limit) as usize;
            cells = cells.saturating_mul(d);
        }
        self.dense = !items.is_empty() && cells <= limit;
        if !self.dense {
            self.sorted.extend_from_slice(items);
            self.sorted.sort_unstable();
            return;
        }
        self.origin = lo;
        self.dims = dims;
        let n_cells = dims[0] * dims[1] * dims[2];
        self.starts.resize(n_cells + 1, 0);
        for (key, _) in items {
            let c = self.index(*key);
            self.starts[c + 1] += 1;
        }
        for c in 0..n_cells {
            self.starts[c + 1] += self.starts[c];
        }
        self.ids.resize(items.len(), 0);
        // Place each item at its cell's next free slot (`starts[c]` moves up while filling).
        for (key, id) in items {
            let c = self.index(*key);
            self.ids[self.starts[c] as usize] = *id;
            self.starts[c] += 1;
        }
        // Shift back so that `starts[c]..starts[c + 1]` is cell `c` again.
        for c in (1..=n_cells).rev() {
            self.starts[c] = self.starts[c - 1];
        }
        self.starts[0] = 0;
    }

    fn index(&self, key: [i64; 3]) -> usize {
        let x = (key[0] - self.origin[0]) as usize;
        let y = (key[1] - self.origin[1]) as usize;
        let z = (key[2] - self.origin[2]) as usize;
        (x * self.dims[1] + y) * self.dims[2] + z
    }

    /// Calls `f(id)` for every item in the cells `lo..=hi` (at most 3 cells per axis are
    /// visited, from `lo` on).
    pub(crate) fn for_each_in(&self, lo: [i64; 3], hi: [i64; 3], mut f: impl FnMut(u32)) {
        let hi: [i64; 3] = std::array::from_fn(|a| hi[a].max(lo[a]).min(lo[a].saturating_add(2)));
        if self.dense {
            let mut l = [0usize; 3];
            let mut h = [0usize; 3];
            for a in 0..3 {
                let end = self.origin[a] as i128 + self.dims[a] as i128 - 1;
                let (cl, ch) = (
                    (lo[a] as i128).max(self.origin[a] as i128),
                    (hi[a] as i128).min(end),
                );
                if cl > ch {
                    return;
                }
                l[a] = (cl - self.origin[a] as i128) as usize;
                h[a] = (ch - self.origin[a] as i128) as usize;
            }
            for x in l[0]..=h[0] {
                for y in l[1]..=h[1] {
                    let row = (x * self.dims[1] + y) * self.dims[2];
                    let (a, b) = (self.starts[row + l[2]], self.starts[row + h[2] + 1]);
                    for &id in &self.ids[a as usize..b as usize] {
                        f(id);
                    }
                }
            }
            return;
        }
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                let mut k = self.sorted.partition_point(|e| e.0 < [x, y, lo[2]]);
                while let Some(&(key, id)) = self.sorted.get(k) {
                    if key[0] != x || key[1] != y || key[2] > hi[2] {
                        break;
                    }
                    f(id);
                    k += 1;
                }
            }
        }
    }
}

/// A static set of points in uniform cells, for "which points lie within `r` of `q`" where `r`
/// is at most half the cell size.
#[derive(Clone, Debug, Default)]
pub(crate) struct PointIndex {
    cell: f64,
    grid: CellGrid,
    points: Vec<DVec3>,
}

impl PointIndex {
    /// Indexes `points` (non-finite ones are left out) with cells of `cell` metres.
    pub(crate) fn new(points: Vec<DVec3>, cell: f64) -> PointIndex {
        let cell = if cell.is_finite() && cell > 0.0 {
            cell
        } else {
            1.0
        };
        let items: Vec<([i64; 3], u32)> = points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.is_finite())
            .map(|(i, &p)| (cell_of(p, cell), i as u32))
            .collect();
        let mut grid = CellGrid::default();
        grid.rebuild(&items);
        PointIndex { cell, grid, points }
    }

    /// Calls `f(index, distance)` for every point within `r` of `q`.
    pub(crate) fn for_each_within(&self, q: DVec3, r: f64, mut f: impl FnMut(u32, f64)) {
        if !q.is_finite() {
            return;
        }
        let lo = cell_of(q - DVec3::splat(r), self.cell);
        let hi = cell_of(q + DVec3::splat(r), self.cell);
        self.grid.for_each_in(lo, hi, |i| {
            let d = self.points[i as usize].distance(q);
            if d <= r {
                f(i, d);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(t: f64, x: f64, y: f64, z: f64) -> Point {
        (t, DVec3::new(x, y, z))
    }

    #[test]
    fn position_is_held_outside_and_exact_when_still() {
        let a = [
            p(1.0, 0.3, 0.0, 0.0),
            p(2.0, 0.3, 0.0, 0.0),
            p(3.0, 1.3, 0.0, 0.0),
        ];
        assert_eq!(position_at(&a, 0.0).x, 0.3);
        assert_eq!(position_at(&a, 1.7).x, 0.3);
        assert_eq!(position_at(&a, 9.0).x, 1.3);
        assert!((position_at(&a, 2.5).x - 0.8).abs() < 1e-12);
        assert_eq!(position_at(&[], 1.0), DVec3::ZERO);
    }

    #[test]
    fn cursors_agree_with_binary_search_forwards_and_backwards() {
        let a: Vec<Point> = (0..50)
            .map(|k| p(k as f64 * 0.1, (k * k) as f64, 0.0, 0.0))
            .collect();
        let mut c = Cursors::new(1);
        for t in [-1.0, 0.0, 0.05, 0.1, 0.33, 2.0, 2.05, 4.9, 7.0, 0.2, 3.3] {
            assert_eq!(c.position(0, &a, t), position_at(&a, t), "{t}");
        }
        assert_eq!(c.position(0, &[], 1.0), DVec3::ZERO);
    }

    #[test]
    fn cell_grid_dense_and_sorted_agree() {
        let mut items = Vec::new();
        for i in 0..200u32 {
            let k = i as i64;
            items.push(([k % 7, (k / 7) % 3, k % 5], i));
        }
        let mut dense = CellGrid::default();
        dense.rebuild(&items);
        assert!(dense.dense);
        let mut far = items.clone();
        far.push(([1 << 40, 0, 0], 999));
        let mut sorted = CellGrid::default();
        sorted.rebuild(&far);
        assert!(!sorted.dense);
        for lo in [[0, 0, 0], [2, 1, 3], [-1, -1, -1], [6, 2, 4], [50, 0, 0]] {
            let hi = [lo[0] + 1, lo[1] + 1, lo[2] + 2];
            let (mut a, mut b) = (Vec::new(), Vec::new());
            dense.for_each_in(lo, hi, |i| a.push(i));
            sorted.for_each_in(lo, hi, |i| b.push(i));
            let mut want: Vec<u32> = items
                .iter()
                .filter(|(k, _)| (0..3).all(|x| k[x] >= lo[x] && k[x] <= hi[x]))
                .map(|&(_, i)| i)
                .collect();
            a.sort();
            b.sort();
            want.sort();
            assert_eq!(a, want);
            assert_eq!(b, want);
        }
        dense.rebuild(&[]);
        dense.for_each_in([0; 3], [1; 3], |_| panic!("empty"));
    }

    fn within(index: &PointIndex, q: DVec3) -> Option<u32> {
        let mut found = None;
        index.for_each_within(q, 1e-3, |i, _| found = Some(i));
        found
    }

    #[test]
    fn point_index_finds_points_across_cell_borders() {
        let pts = vec![
            DVec3::new(0.9995, 0.0, 0.0),
            DVec3::new(5.0, 5.0, 5.0),
            DVec3::new(f64::NAN, 0.0, 0.0),
        ];
        let index = PointIndex::new(pts, 1.0);
        assert_eq!(within(&index, DVec3::new(1.0004, 0.0, 0.0)), Some(0));
        assert!(within(&index, DVec3::new(1.01, 0.0, 0.0)).is_none());
        assert!(within(&index, DVec3::NAN).is_none());
    }
}
