use super::sprite::SpritePixel;
use super::world::{Entity, Motion, World};
use crate::model::{Frame, FrameError, Pixel, TrackedPixel};
use crate::motion::{Limits, SpatialHash, closest_approach};
use glam::{Vec2, Vec3};
use rustc_hash::{FxHashMap, FxHashSet};

/// Where and how large the display in the sky is.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct CanvasConfig {
    /// Distance between neighbouring canvas cells, metres. The default, √2 × the safe
    /// distance, lets synchronised straight-line transitions between grid positions run
    /// without conflicts (CAPT).
    pub spacing: f32,
    /// Height of the bottom row above the ground, metres.
    pub bottom: f32,
    /// Distance from the audience to the display plane, metres (the audience stands at
    /// `y = -audience_distance`, looking along +y; the display is the plane y = 0).
    pub audience_distance: f32,
    /// Distance behind the display of the transit plane, where hidden drones travel sideways,
    /// metres. At least the safe distance, so nothing crossing there brushes the display.
    pub transit_gap: f32,
    /// Number of transit planes. The parking plane is two transit gaps behind the display;
    /// the first transit plane lies halfway, the second one gap behind the parking plane
    /// (so crossing traffic there meets no parked drones), further ones two gaps apart.
    pub transit_lanes: u32,
    /// Depth of the parking volume behind the transit plane where hidden drones start, metres
    /// (0: a single plane, which lets a drone leave it straight back without passing others).
    pub parking_depth: f32,
    /// Hidden drones start parked within this distance (sideways) of the first frame's pixels
    /// or of the places the game will need fresh drones, where there is room, metres (default:
    /// two cells, so a parked drone is a few steps from where it is wanted); 0 spreads them
    /// over the whole parking volume.
    pub parking_cluster: f32,
}

impl CanvasConfig {
    /// Defaults for the given limits.
    pub fn for_limits(limits: &Limits) -> CanvasConfig {
        CanvasConfig {
            spacing: limits.safe_distance * std::f32::consts::SQRT_2,
            bottom: 20.0,
            audience_distance: 120.0,
            transit_gap: 1.035 * limits.safe_distance,
            transit_lanes: 2,
            parking_depth: 0.0,
            parking_cluster: 2.0 * limits.safe_distance * std::f32::consts::SQRT_2,
        }
    }
}

/// Each of `e`'s sprite pixels with the canvas cell it is drawn at: hopping sprites snap to
/// whole cells.
fn drawn_cells(e: &Entity) -> impl Iterator<Item = (&SpritePixel, Vec2)> {
    let origin = match e.motion {
        Motion::Tracked => e.position,
        Motion::Hopping => e.position.round(),
    };
    e.sprite
        .pixels
        .iter()
        .map(move |p| (p, origin + Vec2::new(p.dx as f32, p.dy as f32)))
}

/// Pairs `(distance, parent pixel, child pixel)` into `tracked`, nearest first, each pixel
/// in one pair at most (ties by index, for determinism).
fn pair_nearest_first(mut pairs: Vec<(f32, u32, u32)>, tracked: &mut Vec<TrackedPixel>) {
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))));
    let (mut used_i, mut used_j) = (FxHashSet::default(), FxHashSet::default());
    for (_, i, j) in pairs {
        if !used_i.contains(&i) && !used_j.contains(&j) {
            used_i.insert(i);
            used_j.insert(j);
            tracked.push(TrackedPixel { start: i, end: j });
        }
    }
}

/// A pixel that goes out pairs with a new one of another sprite within `reach` of it, nearest
/// first: the drone flies on lit and changes colour. Left to a fresh drone, the new pixel
/// could never be shown: the old pixel's drone holds it lit for most of the step and then
/// gets only a third of a step's reach, so it stays within the safe distance of the new
/// pixel, which no other drone may then take (the jumper's character jumping onto a platform
/// cell it then hides: `run jumper --autoplay 206 --seed 206 -v`, frame 516 failed its replans
/// with the nearest dark drone 2.65 m away).
fn hand_over(
    (parent, parent_keys): (&Frame, &[PixelKey]),
    (child, child_keys): (&Frame, &[PixelKey]),
    reach: f32,
    tracked: &mut Vec<TrackedPixel>,
) {
    let Some((gone, new)) = untracked_ends(parent, child, tracked) else {
        return;
    };
    let mut grid = SpatialHash::new(reach.max(0.1));
    for (i, p) in parent.pixels().iter().enumerate() {
        if gone[i] {
            grid.insert(p.position, i as u32);
        }
    }
    let mut pairs = Vec::new();
    for (j, q) in child.pixels().iter().enumerate() {
        if !new[j] {
            continue;
        }
        grid.for_each_near(q.position, reach, |i| {
            let d = parent.pixels()[i as usize].position.distance(q.position);
            let other_sprite = parent_keys[i as usize].0 != child_keys[j].0;
            if d <= reach && other_sprite {
                pairs.push((d, i, j as u32));
            }
        });
    }
    pair_nearest_first(pairs, tracked);
}

/// Which pixels of `parent` go out (`tracked` carries them to no pixel of `child`) and which
/// of `child` are new (carried from none), or `None` where either kind is missing: most
/// frames of a scrolling or still picture track every pixel, and there is nothing to pair.
fn untracked_ends(
    parent: &Frame,
    child: &Frame,
    tracked: &[TrackedPixel],
) -> Option<(Vec<bool>, Vec<bool>)> {
    let mut gone = vec![true; parent.len()];
    let mut new = vec![true; child.len()];
    for w in tracked {
        gone[w.start as usize] = false;
        new[w.end as usize] = false;
    }
    (gone.contains(&true) && new.contains(&true)).then_some((gone, new))
}

/// The key of a frame pixel: which entity's which sprite pixel it is, and whether it tracks.
pub(crate) type PixelKey = (u32, u32, bool);

/// Maps world cells to positions in the sky and rasterises worlds into frames.
#[derive(Clone, Debug)]
pub struct SkyCanvas {
    config: CanvasConfig,
    columns: u32,
    rows: u32,
    safe_distance: f32,
}

impl SkyCanvas {
    /// A canvas of `columns × rows` cells. The spacing must be at least the safe distance.
    pub fn new(columns: u32, rows: u32, config: CanvasConfig, limits: &Limits) -> SkyCanvas {
        SkyCanvas {
            config,
            columns,
            rows,
            safe_distance: limits.safe_distance,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &CanvasConfig {
        &self.config
    }

    /// Size in cells.
    pub fn size(&self) -> (u32, u32) {
        (self.columns, self.rows)
    }

    /// The sky position of a canvas cell coordinate (x right, y up), centred on x = 0.
    pub fn to_sky(&self, cell: Vec2) -> Vec3 {
        let s = self.config.spacing;
        let x0 = -((self.columns as f32 - 1.0) / 2.0) * s;
        Vec3::new(x0 + cell.x * s, 0.0, self.config.bottom + cell.y * s)
    }

    /// Corners of the display rectangle in the sky.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let lo = self.to_sky(Vec2::ZERO);
        let hi = self.to_sky(Vec2::new(self.columns as f32 - 1.0, self.rows as f32 - 1.0));
        (lo, hi)
    }

    /// The parking volume, two transit gaps behind the display.
    pub fn parking(&self) -> (Vec3, Vec3) {
        let (lo, hi) = self.bounds();
        let near = 2.0 * self.config.transit_gap;
        // A margin around the display, so pixels at its edges have hidden drones on all sides.
        let margin = 3.0 * self.config.spacing;
        let floor = (lo.z - margin).max(self.safe_distance * 2.0);
        (
            Vec3::new(lo.x - margin, near, floor),
            Vec3::new(
                hi.x + margin,
                near + self.config.parking_depth,
                hi.z + margin,
            ),
        )
    }

    /// The transit plane's offset along +y.
    pub fn transit_offset(&self) -> f32 {
        self.config.transit_gap
    }

    /// Distance under which pixels hide each other: exactly at the safe distance two drones
    /// could show them, but not move around them with any margin.
    fn hide_within(&self) -> f32 {
        self.safe_distance * 1.03
    }

    /// Rasterises a world: every sprite pixel on the canvas becomes a frame pixel. Higher
    /// layers are drawn first; a pixel that would come closer than the safe distance to one
    /// already drawn is hidden behind it. Hopping sprites snap to whole cells.
    pub(crate) fn rasterize(&self, world: &World) -> Result<(Frame, Vec<PixelKey>), FrameError> {
        self.rasterize_hiding(world, &FxHashSet::default())
    }

    /// Rasterises a world as [`SkyCanvas::rasterize`] does, leaving out the sprite pixels
    /// `hidden` names (entity id, sprite pixel): those no drone can show (see
    /// [`SkyCanvas::unshowable`]). A pixel they would have hidden is drawn instead.
    pub(crate) fn rasterize_hiding(
        &self,
        world: &World,
        hidden: &FxHashSet<(u32, u32)>,
    ) -> Result<(Frame, Vec<PixelKey>), FrameError> {
        let mut order: Vec<usize> = (0..world.entities().len()).collect();
        order.sort_by_key(|&i| {
            let e = &world.entities()[i];
            (-e.layer, e.id)
        });
        let hide_within = self.hide_within();
        let mut drawn = DrawnCells::new(self.columns, self.rows, hide_within / self.config.spacing);
        let mut pixels: Vec<Pixel> = Vec::new();
        let mut keys = Vec::new();
        for i in order {
            let e = &world.entities()[i];
            for (k, (p, cell)) in drawn_cells(e).enumerate() {
                let left_out = hidden.contains(&(e.id.0, k as u32));
                if !self.on_canvas(cell) || p.color.is_dark() || left_out {
                    continue;
                }
                let at = self.to_sky(cell);
                let mut hidden = false;
                drawn.for_each_near(cell, |j| {
                    hidden |= pixels[j as usize].position.distance(at) < hide_within;
                });
                if hidden {
                    continue;
                }
                drawn.insert(cell, pixels.len() as u32);
                pixels.push(Pixel::new(at, p.color));
                keys.push((e.id.0, k as u32, e.motion == Motion::Tracked));
            }
        }
        // Every pixel kept is at least `hide_within`, more than the safe distance, from those
        // before it.
        Ok((Frame::from_separated(pixels)?, keys))
    }

    /// Where the lit sprite pixels of `world` that lie off the canvas will come into view if
    /// their sprites move onto it: each at the canvas cell nearest it, one position per pixel
    /// (several may share a cell). A wave drawn above the display flies in row by row, and
    /// every row needs its fresh drones at the top edge. (Waiting behind their own cells in the
    /// parking's margin instead, the invaders' waves went short more: debug seeds 200–239,
    /// 579 frames short against 464.)
    pub(crate) fn entry_positions(&self, world: &World) -> Vec<Vec3> {
        let last = Vec2::new(self.columns as f32 - 1.0, self.rows as f32 - 1.0);
        world
            .entities()
            .iter()
            .flat_map(drawn_cells)
            .filter(|&(p, cell)| !p.color.is_dark() && !self.on_canvas(cell))
            .map(|(_, cell)| self.to_sky(cell.clamp(Vec2::ZERO, last)))
            .collect()
    }

    /// Whether a sprite pixel drawn at `cell` shows on the canvas. Asked as "not off it", so a
    /// non-finite cell counts as on it and the frame it is drawn into says what is wrong.
    fn on_canvas(&self, cell: Vec2) -> bool {
        let (w, h) = (self.columns as f32, self.rows as f32);
        !(cell.x < -0.01 || cell.y < -0.01 || cell.x > w - 0.99 || cell.y > h - 0.99)
    }

    /// The tracking specification Ω between two rasterised frames: each tracked sprite pixel
    /// present in both, moving at most `reach` metres, keeps its drone. Then, within each
    /// sprite, pixels left over on both sides pair up, nearest first, where they are at most
    /// `regroup` metres apart: a sprite that changes its look (an invader turning into an
    /// explosion, a ship changing colour) keeps the drones of the pixels that stay close,
    /// instead of every changed pixel needing a fresh drone next to one still holding the old
    /// pixel lit. Last, across sprites, a pixel that goes out hands its drone to a new pixel
    /// of another sprite within `regroup` (see [`hand_over`]).
    pub(crate) fn tracking(
        parent: (&Frame, &[PixelKey]),
        child: (&Frame, &[PixelKey]),
        reach: f32,
        regroup: f32,
    ) -> Vec<TrackedPixel> {
        let index: FxHashMap<(u32, u32), u32> = parent
            .1
            .iter()
            .enumerate()
            .filter(|(_, k)| k.2)
            .map(|(i, k)| ((k.0, k.1), i as u32))
            .collect();
        let position = |frame: &Frame, i: usize| frame.pixels()[i].position;
        let mut tracked: Vec<TrackedPixel> = child
            .1
            .iter()
            .enumerate()
            .filter(|(_, k)| k.2)
            .filter_map(|(j, k)| {
                let &i = index.get(&(k.0, k.1))?;
                let d = position(parent.0, i as usize).distance(position(child.0, j));
                (d <= reach).then_some(TrackedPixel {
                    start: i,
                    end: j as u32,
                })
            })
            .collect();
        if regroup <= 0.0 {
            return tracked;
        }
        let started: FxHashSet<u32> = tracked.iter().map(|w| w.start).collect();
        let ended: FxHashSet<u32> = tracked.iter().map(|w| w.end).collect();
        let leftover = |keys: &[PixelKey], taken: &FxHashSet<u32>| -> FxHashMap<u32, Vec<u32>> {
            let mut by_sprite: FxHashMap<u32, Vec<u32>> = FxHashMap::default();
            for (i, k) in keys.iter().enumerate() {
                if k.2 && !taken.contains(&(i as u32)) {
                    by_sprite.entry(k.0).or_default().push(i as u32);
                }
            }
            by_sprite
        };
        let (parents, children) = (leftover(parent.1, &started), leftover(child.1, &ended));
        let mut sprites: Vec<&u32> = children.keys().collect();
        sprites.sort_unstable();
        for sprite in sprites {
            let Some(starts) = parents.get(sprite) else {
                continue;
            };
            let mut pairs: Vec<(f32, u32, u32)> = Vec::new();
            for &j in &children[sprite] {
                for &i in starts {
                    let d = position(parent.0, i as usize).distance(position(child.0, j as usize));
                    if d <= regroup {
                        pairs.push((d, i, j));
                    }
                }
            }
            pair_nearest_first(pairs, &mut tracked);
        }
        hand_over(parent, child, regroup, &mut tracked);
        tracked
    }

    /// The new pixels of `child` (tracked from no pixel of `parent`) that no drone can show
    /// right after `parent`: each lies farther than `hop` from a pixel of `parent` that goes
    /// out, yet nearer than `clearance - hop`. That pixel's drone holds it lit for most of the
    /// step and then reaches only `hop` metres, too short to serve the new pixel; and any other
    /// drone must keep the clearance from it until then, which leaves it more than `hop` from
    /// the new pixel, too far to arrive (the jumper's hero landing next to a platform cell
    /// that scrolled to 1.06 m of its foot: every replan of such a frame failed).
    pub(crate) fn unshowable(
        parent: &Frame,
        child: &Frame,
        tracked: &[TrackedPixel],
        hop: f32,
        clearance: f32,
    ) -> Vec<u32> {
        let within = clearance - hop;
        if within <= hop {
            return Vec::new();
        }
        let Some((gone, new)) = untracked_ends(parent, child, tracked) else {
            return Vec::new();
        };
        let mut grid = SpatialHash::new(2.0 * within);
        for (i, p) in parent.pixels().iter().enumerate() {
            if gone[i] {
                grid.insert(p.position, i as u32);
            }
        }
        (0..child.len() as u32)
            .filter(|&j| new[j as usize])
            .filter(|&j| {
                let q = child.pixels()[j as usize].position;
                grid.any_near(q, within, |i| {
                    let d = parent.pixels()[i as usize].position.distance(q);
                    d > hop && d < within
                })
            })
            .collect()
    }

    /// Drops the tracking of one pixel of each pair whose straight-line motions pass closer
    /// than the distance under which the rasteriser hides pixels (a little over the safe
    /// distance): two sprites moving past each other can come closer between frames than at
    /// either, and their drones could not both follow. The pixel of the lower layer (drawn
    /// later, the higher index) then needs a fresh drone instead, so the planner meets no pair
    /// of drones fixed on colliding lines (a 2,000-drone shapes soak held for good on one).
    pub(crate) fn separate_passes(
        &self,
        parent: &Frame,
        child: &Frame,
        tracked: &mut Vec<TrackedPixel>,
    ) {
        let gap = self.hide_within();
        let motion = |w: &TrackedPixel| {
            let from = parent.pixels()[w.start as usize].position;
            (from, child.pixels()[w.end as usize].position - from)
        };
        let longest = tracked
            .iter()
            .map(|w| motion(w).1.length())
            .fold(0.0f32, f32::max);
        // Cells twice the query radius: a query then looks in 8 cells instead of 27 (the
        // pixels lie in one plane, so most of those 27 were empty), and the result does not
        // depend on the order in which a query meets the pairs.
        let mut grid = SpatialHash::new(2.0 * (gap + 2.0 * longest));
        for (k, w) in tracked.iter().enumerate() {
            grid.insert(motion(w).0, k as u32);
        }
        let mut dropped: FxHashSet<usize> = FxHashSet::default();
        let mut order: Vec<usize> = (0..tracked.len()).collect();
        order.sort_by_key(|&k| tracked[k].end);
        for &k in &order {
            if dropped.contains(&k) {
                continue;
            }
            let (a0, va) = motion(&tracked[k]);
            grid.for_each_near(a0, gap + 2.0 * longest, |m| {
                let m = m as usize;
                if m == k || dropped.contains(&m) || tracked[m].end < tracked[k].end {
                    return;
                }
                let (b0, vb) = motion(&tracked[m]);
                if (va - vb).length_squared() < 1e-10 {
                    return; // moving rigidly together: the distance stays as in the frames
                }
                if closest_approach(a0, va, b0, vb, 1.0).1 < gap {
                    dropped.insert(m);
                }
            });
        }
        if !dropped.is_empty() {
            let mut k = 0;
            tracked.retain(|_| {
                k += 1;
                !dropped.contains(&(k - 1))
            });
        }
    }
}

/// The pixels drawn so far in a rasterisation, binned over the canvas (in cell units) for the
/// query whether a new one is hidden: bins twice the query radius wide, so a query visits at
/// most four, each a linked list through the pixels. A hash grid of the sky did the same at
/// a hash insert per pixel: with every pixel of every frame the rehearsals, the forecast and
/// the tree's growth draw, that was a sixth of `run shapes --drones 16000`'s time.
struct DrawnCells {
    /// Bin side, cells.
    bin: f32,
    /// The query radius, cells (a little over the hiding distance, so rounding cannot leave a
    /// pixel out; the exact test is the caller's).
    radius: f32,
    columns: usize,
    rows: usize,
    /// Per bin, the last pixel put in it (`NONE`: empty).
    head: Vec<u32>,
    /// Per pixel, the one put in its bin before it.
    next: Vec<u32>,
}

impl DrawnCells {
    const NONE: u32 = u32::MAX;

    fn new(columns: u32, rows: u32, radius: f32) -> DrawnCells {
        let radius = radius * 1.001 + 1e-4;
        let bin = 2.0 * radius;
        // One bin of margin each side: pixels lie from -0.01 to the last cell + 0.01.
        let columns = (columns as f32 / bin).ceil() as usize + 3;
        let rows = (rows as f32 / bin).ceil() as usize + 3;
        DrawnCells {
            bin,
            radius,
            columns,
            rows,
            head: vec![Self::NONE; columns * rows],
            next: Vec::new(),
        }
    }

    /// The bin coordinate of canvas coordinate `x` along an axis of `bins` bins, clamped.
    fn bin_of(&self, x: f32, bins: usize) -> usize {
        ((x / self.bin).floor() + 1.0).clamp(0.0, (bins - 1) as f32) as usize
    }

    /// Adds pixel `id`, drawn at `cell`. A cell that is not finite is not binned: no distance
    /// to it is below the hiding distance anyway.
    fn insert(&mut self, cell: Vec2, id: u32) {
        if self.next.len() <= id as usize {
            self.next.resize(id as usize + 1, Self::NONE);
        }
        if !cell.is_finite() {
            return;
        }
        let b = self.bin_of(cell.y, self.rows) * self.columns + self.bin_of(cell.x, self.columns);
        self.next[id as usize] = self.head[b];
        self.head[b] = id;
    }

    /// Calls `f` with every pixel drawn within the query radius of `cell` (and maybe a few
    /// farther).
    fn for_each_near(&self, cell: Vec2, mut f: impl FnMut(u32)) {
        if !cell.is_finite() {
            return;
        }
        let (x0, x1) = (
            self.bin_of(cell.x - self.radius, self.columns),
            self.bin_of(cell.x + self.radius, self.columns),
        );
        let (y0, y1) = (
            self.bin_of(cell.y - self.radius, self.rows),
            self.bin_of(cell.y + self.radius, self.rows),
        );
        for by in y0..=y1 {
            for bx in x0..=x1 {
                let mut id = self.head[by * self.columns + bx];
                while id != Self::NONE {
                    f(id);
                    id = self.next[id as usize];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::game::{Entity, Sprite, Tag};
    use crate::model::Rgb;
    use std::sync::Arc;

    /// The binned pixels answer a query with every pixel within its radius, at the canvas's
    /// edges and past them too, as a scan of all of them does.
    #[test]
    fn drawn_cells_find_every_pixel_within_the_radius() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let radius = 0.73;
        let mut drawn = DrawnCells::new(20, 12, radius);
        let mut cells = Vec::new();
        for id in 0..400 {
            let cell = Vec2::new(rng.random_range(-1.0..21.0), rng.random_range(-1.0..13.0));
            drawn.insert(cell, id);
            cells.push(cell);
        }
        for _ in 0..400 {
            let q = Vec2::new(rng.random_range(-1.0..21.0), rng.random_range(-1.0..13.0));
            let mut found = Vec::new();
            drawn.for_each_near(q, |id| found.push(id));
            for (id, cell) in cells.iter().enumerate() {
                if cell.distance(q) < radius {
                    assert!(found.contains(&(id as u32)), "{cell} near {q} not found");
                }
            }
        }
    }

    fn canvas() -> SkyCanvas {
        let limits = Limits::default();
        SkyCanvas::new(20, 20, CanvasConfig::for_limits(&limits), &limits)
    }

    /// The rasteriser builds its frames without the pairwise check of `Frame::new`, relying
    /// on hiding pixels that come too close: overlapping tracked sprites at random fractional
    /// places (and a NaN one) must still give frames that pass it.
    #[test]
    fn rasterised_frames_keep_the_safe_distance_without_the_frame_check() {
        use rand::{Rng, SeedableRng};
        let canvas = canvas();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let block = Arc::new(Sprite::from_rows(&["###", "#.#", "###"], |_| Rgb::WHITE));
        for _ in 0..50 {
            let mut world = World::new(20, 20, 1);
            for _ in 0..12 {
                let at = Vec2::new(rng.random_range(0.0..17.0), rng.random_range(0.0..17.0));
                world.spawn(Entity::new(Tag::Enemy, at, block.clone(), Motion::Tracked));
            }
            let (frame, _) = canvas.rasterize(&world).expect("finite");
            assert!(
                Frame::new(frame.pixels().to_vec(), canvas.safe_distance).is_ok(),
                "a rasterised frame breaks the safe distance"
            );
        }
        let mut world = World::new(20, 20, 1);
        world.spawn(Entity::new(
            Tag::Enemy,
            Vec2::new(f32::NAN, 3.0),
            block,
            Motion::Tracked,
        ));
        assert!(matches!(
            canvas.rasterize(&world),
            Err(FrameError::NotFinite { .. })
        ));
    }

    /// A sprite drawn partly off the canvas comes into view at the edge: its off-canvas pixels
    /// are where the edge cell nearest each is, one position per pixel, and its pixels on the
    /// canvas are not among them (the rasteriser draws those).
    #[test]
    fn off_canvas_pixels_enter_at_the_nearest_edge_cell() {
        let canvas = canvas();
        let mut world = World::new(20, 20, 1);
        let square = Arc::new(Sprite::from_rows(&["###", "###", "###"], |_| Rgb::WHITE));
        let bar = Arc::new(Sprite::from_rows(&["###"], |_| Rgb::WHITE));
        // Rows 18 to 20 of a 20-row canvas: its third row is above the top.
        world.spawn(Entity::new(
            Tag::Enemy,
            Vec2::new(5.0, 18.0),
            square,
            Motion::Tracked,
        ));
        // Columns -2 to 0: two of its cells are left of the canvas.
        world.spawn(Entity::new(
            Tag::Enemy,
            Vec2::new(-2.0, 5.0),
            bar,
            Motion::Hopping,
        ));
        let mut entering = canvas.entry_positions(&world);
        let key = |p: &Vec3| (p.x.to_bits(), p.z.to_bits());
        entering.sort_by_key(key);
        let mut expected = vec![
            canvas.to_sky(Vec2::new(5.0, 19.0)),
            canvas.to_sky(Vec2::new(6.0, 19.0)),
            canvas.to_sky(Vec2::new(7.0, 19.0)),
            canvas.to_sky(Vec2::new(0.0, 5.0)),
            canvas.to_sky(Vec2::new(0.0, 5.0)),
        ];
        expected.sort_by_key(key);
        assert_eq!(entering, expected);
        let (frame, _) = canvas.rasterize(&world).unwrap();
        assert_eq!(frame.len(), 6 + 1, "the rest is on the canvas");
        assert!(canvas.entry_positions(&World::new(20, 20, 1)).is_empty());
    }

    /// An invader turning into an explosion: a new sprite whose pixels lie near the old ones
    /// but under other indices.
    #[test]
    fn a_sprite_that_changes_its_look_keeps_the_drones_of_nearby_pixels() {
        let canvas = canvas();
        let reach = Limits::default().reach(0.1);
        let mut world = World::new(20, 20, 1);
        let before = Sprite::from_rows(&["#.#"], |_| Rgb::WHITE);
        // The same two pixels listed the other way round: the keys now point across the sprite.
        let mut after = before.clone();
        after.pixels.reverse();
        let (before, after) = (Arc::new(before), Arc::new(after));
        let id = world.spawn(Entity::new(
            Tag::Enemy,
            Vec2::new(5.0, 5.0),
            before,
            Motion::Tracked,
        ));
        let parent = canvas.rasterize(&world).unwrap();
        // The new look sits 0.3 cells (about 0.64 m, within one step's reach) from the old one.
        let e = world.get_mut(id).unwrap();
        e.sprite = after;
        e.position = Vec2::new(5.0, 5.3);
        let child = canvas.rasterize(&world).unwrap();
        let by_key = SkyCanvas::tracking((&parent.0, &parent.1), (&child.0, &child.1), reach, 0.0);
        let regrouped =
            SkyCanvas::tracking((&parent.0, &parent.1), (&child.0, &child.1), reach, reach);
        assert!(
            by_key.is_empty(),
            "the keys pair pixels two cells apart: {by_key:?}"
        );
        assert_eq!(regrouped.len(), 2, "{regrouped:?}");
        for w in &regrouped {
            let d = parent.0.pixels()[w.start as usize]
                .position
                .distance(child.0.pixels()[w.end as usize].position);
            assert!(
                d <= reach,
                "paired {d} m apart, more than the reach {reach}"
            );
        }
    }

    /// A dot that goes out and a dot of another sprite that comes in 0.2 cells (0.42 m) from
    /// it: the old drone flies on to the new pixel. One 0.5 cells (1.06 m) off is out of reach
    /// and needs a fresh drone; a hopping sprite's cell that stays where it was is its own
    /// drone's already (the forward search serves it where it stands) and is not tracked.
    #[test]
    fn a_pixel_that_goes_out_hands_its_drone_to_a_new_one_of_another_sprite_within_reach() {
        let canvas = canvas();
        let reach = Limits::default().reach(0.1);
        let dot = Arc::new(Sprite::dot(Rgb::WHITE));
        let track = |offset: f32| {
            let mut world = World::new(20, 20, 1);
            let a = world.spawn(Entity::new(
                Tag::Enemy,
                Vec2::new(5.0, 5.0),
                dot.clone(),
                Motion::Tracked,
            ));
            let parent = canvas.rasterize(&world).unwrap();
            world.despawn(a);
            world.spawn(Entity::new(
                Tag::Enemy,
                Vec2::new(5.0 + offset, 5.0),
                dot.clone(),
                Motion::Tracked,
            ));
            let child = canvas.rasterize(&world).unwrap();
            SkyCanvas::tracking((&parent.0, &parent.1), (&child.0, &child.1), reach, reach)
        };
        assert_eq!(track(0.2), vec![TrackedPixel { start: 0, end: 0 }]);
        assert!(track(0.5).is_empty(), "{:?}", track(0.5));

        let mut world = World::new(20, 20, 1);
        let bar = Arc::new(Sprite::from_rows(&["##"], |_| Rgb::WHITE));
        let id = world.spawn(Entity::new(
            Tag::Player,
            Vec2::new(5.0, 5.0),
            bar,
            Motion::Hopping,
        ));
        let parent = canvas.rasterize(&world).unwrap();
        world.get_mut(id).unwrap().position = Vec2::new(6.0, 5.0);
        let child = canvas.rasterize(&world).unwrap();
        let tracked =
            SkyCanvas::tracking((&parent.0, &parent.1), (&child.0, &child.1), reach, reach);
        assert!(tracked.is_empty(), "{tracked:?}");
    }

    #[test]
    fn pixels_passing_too_close_between_frames_are_not_both_tracked() {
        let canvas = canvas();
        let px = |x: f32, z: f32| Pixel::new(Vec3::new(x, 0.0, z), Rgb::WHITE);
        // Pixels 0 and 1 cross (2.24 m apart in both frames, 1 m halfway); pixels 2 and 3,
        // far off, move together.
        let parent = Frame::new(
            vec![px(0.0, 0.0), px(1.0, 2.0), px(20.0, 0.0), px(22.0, 0.0)],
            1.5,
        )
        .unwrap();
        let child = Frame::new(
            vec![px(0.0, 2.0), px(1.0, 0.0), px(20.0, 0.5), px(22.0, 0.5)],
            1.5,
        )
        .unwrap();
        let mut tracked: Vec<TrackedPixel> =
            (0..4).map(|k| TrackedPixel { start: k, end: k }).collect();
        canvas.separate_passes(&parent, &child, &mut tracked);
        let ends: Vec<u32> = tracked.iter().map(|w| w.end).collect();
        assert_eq!(
            ends,
            vec![0, 2, 3],
            "the lower layer's crossing pixel hops instead"
        );
    }

    /// A new pixel next to a pixel going out is unshowable between the reach left after the
    /// hold and the clearance less that reach: nearer, the old pixel's drone hops to it;
    /// farther, another drone can wait clear and come in. A pixel going out that another
    /// carries on does not count.
    #[test]
    fn a_new_pixel_next_to_one_going_out_is_unshowable_only_in_between() {
        let px = |x: f32| Pixel::new(Vec3::new(x, 0.0, 0.0), Rgb::WHITE);
        let (hop, clearance) = (0.32, 1.51);
        let parent = Frame::new(vec![px(0.0), px(10.0)], 1.5).unwrap();
        let unshowable_at = |x: f32, tracked: &[TrackedPixel]| {
            let child = Frame::new(vec![px(x), px(10.5)], 1.5).unwrap();
            SkyCanvas::unshowable(&parent, &child, tracked, hop, clearance)
        };
        // Pixel 1 of the parent carries on to pixel 1 of the child (0.5 m on).
        let carried = [TrackedPixel { start: 1, end: 1 }];
        assert_eq!(
            unshowable_at(1.06, &carried),
            vec![0],
            "the jumper's landing"
        );
        assert!(
            unshowable_at(0.3, &carried).is_empty(),
            "its drone hops there"
        );
        assert!(
            unshowable_at(1.2, &carried).is_empty(),
            "another drone comes"
        );
        // The same pixel 1.06 m from the parent's pixel 1, which carries on instead.
        assert!(
            unshowable_at(10.0 - 1.06, &carried).is_empty(),
            "next to a pixel carried on"
        );
        let untracked = unshowable_at(10.0 - 1.06, &[]);
        assert_eq!(
            untracked,
            vec![0, 1],
            "both new, each next to one going out"
        );
    }

    /// A sprite pixel left out of a frame is not drawn, and a pixel of a lower layer that it
    /// hid is drawn in its place.
    #[test]
    fn a_pixel_left_out_lets_the_one_it_hid_be_drawn() {
        let canvas = canvas();
        let mut world = World::new(20, 20, 1);
        let dot = Arc::new(Sprite::from_rows(&["#"], |_| Rgb::WHITE));
        let high = world.spawn(
            Entity::new(
                Tag::Player,
                Vec2::new(5.0, 5.0),
                dot.clone(),
                Motion::Hopping,
            )
            .on_layer(2),
        );
        world.spawn(Entity::new(
            Tag::Enemy,
            Vec2::new(5.3, 5.0),
            dot,
            Motion::Tracked,
        ));
        let (frame, keys) = canvas.rasterize(&world).unwrap();
        assert_eq!(frame.len(), 1, "the lower pixel is hidden");
        assert_eq!(keys[0].0, high.0);
        let left_out: FxHashSet<(u32, u32)> = [(high.0, 0)].into_iter().collect();
        let (frame, keys) = canvas.rasterize_hiding(&world, &left_out).unwrap();
        assert_eq!(frame.len(), 1);
        assert_ne!(keys[0].0, high.0, "the lower pixel is drawn");
    }
}
