//! Supply: idle hidden drones flow to where the game will need fresh drones. A game with
//! one-way demand drains its parking — the jumper's platforms scroll in at the right edge and
//! free their drones at the left edge, a hundred metres away — and after a few hundred ticks
//! no free drone is within reach of the pixels coming in. The frame tree sees only a second
//! ahead, so the backward search cannot bring drones from that far; this conveyor does it
//! ahead of time, from the demand the engine rehearsed before the show, the pixels it failed
//! to serve lately, and what its forecast past the frame tree finds.
//!
//! The display is divided into square bins; each wants a share of the idle hidden drones in
//! proportion to its demand, and one drone for each pixel the game anticipates (a wave about
//! to appear whole) and for each pixel the latest forecast finds (a bomb due in three seconds;
//! where no drone is near it, the nearest free to leave is bound for it first). Each call
//! binds drones to bins: a parked drone in a bin holding more than its share is bound for
//! the nearest bin still short once the drones already bound for it are counted; it steps
//! back out of the parking plane into the lane behind it, crosses that lane at full speed,
//! flies over a free place there and steps forward into the parking plane. Every move is
//! checked against the step's other motions; a drone that cannot move safely waits, and is
//! asked again once the others have moved.
//! A bin keeps a floor of idle drones whatever its demand: three next to the hops the frame
//! tree holds (where a sprite's next look or a shot's next spot needs them at once), one
//! elsewhere where demand is foreseen and one in every other bin where none is (while the
//! game anticipates pixels, one only in the bins next to demand).

use super::*;
use crate::motion::floor_to_i32;
use std::cell::RefCell;

/// Side of a demand bin, metres (about two canvas cells).
const BIN: f32 = 4.5;

/// Idle drones a bin next to a hop of the frame tree (within [`LOOKAHEAD_TICKS`] of the root)
/// keeps whatever its demand: a sprite changing its look or a ball on its way hops again near
/// where it hops now, past the tree's horizon, and the rehearsal does not see every such
/// place. Kept next to every lit pixel instead, the floor held the jumper's stock in place
/// beside platforms that only scroll (tracked, never hopping) while the bins at the right edge
/// where they come in wanted 80 drones and had one (docs/experiments.md §6).
const KEEP_NEAR_HOPS: f32 = 3.0;

/// Idle drones a bin away from the hops keeps where demand is foreseen (within
/// [`FORESEEN_WITHIN`] bins of any): one, so a ball or a shot crossing the sky still finds a
/// drone near, and the rest free to move. Kept at three in every bin, the floor held 95 % or
/// more of the idle drones in place in every game and the conveyor moved almost nothing; at
/// none, the gun and breakout lost the drones their shots fly by (docs/experiments.md §6).
/// Farther from any demand the floor keeps one drone in every other bin (a checkerboard):
/// there it serves only what nothing foresaw (a ball past the bricks), and a drone in every
/// bin held most of the jumper's stock across a sky its platforms only scroll through, while
/// the bins at the right edge where they come in stayed bare.
const KEEP_AWAY_FROM_HOPS: f32 = 1.0;

/// Bins around a bin with demand (rehearsed, unserved, forecast or anticipated) within which
/// that demand counts as foreseen for the floor (see [`KEEP_AWAY_FROM_HOPS`]): three, about
/// 13 m. At two, the breakout's ball met no drone in a top corner of the display three times
/// in the sweep's 20 games (docs/experiments.md §6).
const FORESEEN_WITHIN: i32 = 3;

/// ... and while the game anticipates pixels, the bins within which demand counts as
/// foreseen: the one ring around each bin with demand. At two rings the floor held back the
/// drones a wave wanted (invaders seeds 200–299: 437 frames and 1,106 pixel-frames short,
/// against 331 and 670 at one ring and 462 and 729 with no floor).
const NEXT_TO_DEMAND: i32 = 1;

/// The stock a planning call moves idle drones by (see [`Spicomp::take_stock`]): which bin
/// each moving drone is bound for.
#[derive(Clone, Debug, Default)]
pub(super) struct Conveyor {
    /// The bin each drone on the move is bound for, by drone. A drone in the lane without
    /// one steps back into the parking plane where it is.
    goals: FxHashMap<u32, (i32, i32)>,
    /// Each drone's last conveyor move, from where to where, in whichever frame made it.
    /// The frames of a tick differ in few drones, so the next frame's conveyor asks that
    /// move first (one query) before it looks for one: at 16,000 drones each frame moved
    /// about 510 drones at 2.4 queries each, the same moves frame after frame.
    last_moves: RefCell<FxHashMap<u32, (Vec3, Vec3)>>,
}

/// Bins short of their share, nearest first to whoever asks, and how many drones each still
/// wants; a bin leaves the set once drones enough are bound for it.
#[derive(Clone, Debug, Default)]
struct ShortBins {
    /// The short bins, in no particular order (ties are broken by the bins themselves).
    list: Vec<(i32, i32)>,
    /// The short bins again, for lookups, with the drones each still wants.
    wants: FxHashMap<(i32, i32), f32>,
}

impl ShortBins {
    fn new(mut wants: FxHashMap<(i32, i32), f32>) -> ShortBins {
        wants.retain(|_, w| *w >= 1.0);
        let mut list: Vec<(i32, i32)> = wants.keys().copied().collect();
        list.sort_unstable();
        ShortBins { list, wants }
    }

    /// Binds one drone for `bin`: the bin leaves the set once it wants less than a drone.
    fn bind(&mut self, bin: (i32, i32)) {
        let Some(wanted) = self.wants.get_mut(&bin) else {
            return;
        };
        *wanted -= 1.0;
        if *wanted < 1.0 {
            self.wants.remove(&bin);
            if let Some(k) = self.list.iter().position(|&b| b == bin) {
                self.list.swap_remove(k);
            }
        }
    }

    /// The short bin whose centre is nearest `(u, v)` (the least bin on a tie); `None` when
    /// no bin is short. Thousands of idle drones ask this in a call, so it looks in rings of
    /// bins around the point's own out to where no bin can be nearer than the best found (a
    /// scan of every short bin for each drone was a fifth of all planning at 16,000 drones),
    /// and scans the list only where it is the shorter.
    fn nearest(&self, (u, v): (f32, f32)) -> Option<(i32, i32)> {
        let distance = |bin: (i32, i32)| {
            let (x, y) = bin_centre(bin);
            (x - u).hypot(y - v)
        };
        let closer =
            |best: (i32, i32), bin: (i32, i32)| match distance(bin).total_cmp(&distance(best)) {
                std::cmp::Ordering::Less => bin,
                std::cmp::Ordering::Equal if bin < best => bin,
                _ => best,
            };
        let here = bin_of((u, v));
        let mut best: Option<(i32, i32)> = None;
        for r in 0i32.. {
            // Every centre in ring `r` is at least `r - 1/2` bins from a point in `here`.
            if let Some(b) = best
                && (r as f32 - 0.5) * BIN > distance(b) * 1.001 + 1e-3
            {
                return best;
            }
            if ((2 * r + 1) * (2 * r + 1)) as usize > self.list.len() {
                break;
            }
            for bin in ring(here, r).filter(|bin| self.wants.contains_key(bin)) {
                best = Some(best.map_or(bin, |b| closer(b, bin)));
            }
        }
        let (&first, rest) = self.list.split_first()?;
        Some(rest.iter().fold(first, |best, &bin| closer(best, bin)))
    }
}

/// The bins at Chebyshev distance `r` from `centre`.
fn ring(centre: (i32, i32), r: i32) -> impl Iterator<Item = (i32, i32)> {
    let (x, y) = centre;
    (-r..=r).flat_map(move |dx| {
        let edge = dx.abs() == r;
        (-r..=r)
            .filter(move |dy| edge || dy.abs() == r)
            .map(move |dy| (x + dx, y + dy))
    })
}

/// Where the game will need fresh drones, as weights per lateral bin.
#[derive(Clone, Debug, Default)]
pub(super) struct DemandMap {
    points: Vec<Vec3>,
    /// The demand each of `points` adds.
    point_weight: f32,
    weights: FxHashMap<(i32, i32), f32>,
    total: f32,
    /// Demand the planner failed to serve (pixels left short) and the weight of the pixels
    /// the forecasts found ([`FORECAST_WEIGHT`] each), fading with each call.
    unserved: FxHashMap<(i32, i32), f32>,
    unserved_total: f32,
    /// Pixels the last forecast past the frame tree found needing fresh drones
    /// ([`Spicomp::note_forecast`]) per bin: each wants a drone of its own, until the next
    /// forecast replaces them.
    forecast: FxHashMap<(i32, i32), f32>,
    forecast_total: f32,
    /// Pixels the game anticipates ([`Spicomp::anticipate`]) per bin: each wants a drone
    /// waiting of its own, until the game anticipates something else.
    anticipated: FxHashMap<(i32, i32), f32>,
    anticipated_total: f32,
}

/// Most of the idle hidden drones that pixels the game anticipates may claim: the rest stay
/// spread by the demand the frame tree's games have now (shots, bombs, sprites changing).
/// At a half, an invaders wave (150 pixels, 165 with its rows still above the display) could
/// claim 125 of 250 hidden drones and came in short of the rest (debug seeds 200–239: 591
/// frames short at a half, 464 at 0.7; on 200–219, 226 and 204 against 245 at 0.85).
const MAX_ANTICIPATED_SHARE: f32 = 0.7;

/// How far, metres, a drone is fetched for a pixel of the forecast before the shares are
/// served (see [`Spicomp::bind_forecast_first`]): about what it crosses in the two to three
/// seconds the forecast sees past the frame tree, stepping out and in.
const FORECAST_FETCH: f32 = 4.0 * BIN;

/// Weight a pixel of the forecast past the frame tree adds to its bin (fading likewise; as a
/// pixel unserved: half of it was measured too, and did no better).
const FORECAST_WEIGHT: f32 = 4.0;

/// Most of the idle hidden drones left after the anticipated pixels' claim that the pixels
/// of the forecast past the frame tree may claim, one each.
const MAX_FORECAST_SHARE: f32 = 0.5;

/// Weight a pixel the planner could not serve adds to its bin...
const UNSERVED_WEIGHT: f32 = 4.0;
/// ... fading by this factor each planning call (a half-life of about 14 s).
const UNSERVED_FADE: f32 = 0.995;

impl DemandMap {
    /// The map of `points` (`weight` units of demand each) in the lateral coordinates
    /// `lateral`.
    pub(super) fn new(
        points: &[Vec3],
        weight: f32,
        lateral: impl Fn(Vec3) -> (f32, f32),
    ) -> DemandMap {
        let mut map = DemandMap {
            points: points.to_vec(),
            point_weight: weight,
            ..DemandMap::default()
        };
        for &p in points {
            *map.weights.entry(bin_of(lateral(p))).or_default() += weight;
            map.total += weight;
        }
        map
    }
}

impl DemandMap {
    /// The weight of a bin: rehearsed, and unserved or forecast lately.
    fn weight(&self, bin: (i32, i32)) -> f32 {
        self.weights.get(&bin).copied().unwrap_or(0.0)
            + self.unserved.get(&bin).copied().unwrap_or(0.0)
    }

    fn total(&self) -> f32 {
        self.total + self.unserved_total
    }

    /// Lets the unserved and forecast demand fade (once per planning call).
    pub(super) fn decay(&mut self) {
        if self.unserved.is_empty() {
            return;
        }
        self.unserved.retain(|_, w| {
            *w *= UNSERVED_FADE;
            *w > 0.05
        });
        self.unserved_total = self.unserved.values().sum();
    }

    /// The bins with any demand, rehearsed, fading, forecast or anticipated, each once.
    fn bins(&self) -> impl Iterator<Item = (i32, i32)> + '_ {
        let fading = self
            .unserved
            .keys()
            .filter(|b| !self.weights.contains_key(b));
        let forecast = self
            .forecast
            .keys()
            .filter(|b| !self.weights.contains_key(b) && !self.unserved.contains_key(b));
        let anticipated = self.anticipated.keys().filter(|b| {
            !self.weights.contains_key(b)
                && !self.unserved.contains_key(b)
                && !self.forecast.contains_key(b)
        });
        self.weights
            .keys()
            .chain(fading)
            .chain(forecast)
            .chain(anticipated)
            .copied()
    }

    /// How many of `hidden` idle drones the anticipated pixels claim, and how many of them
    /// each anticipated pixel gets (one, or fewer where they would claim more than
    /// [`MAX_ANTICIPATED_SHARE`] of the drones).
    fn anticipated_claim(&self, hidden: f32) -> (f32, f32) {
        claim(self.anticipated_total, hidden * MAX_ANTICIPATED_SHARE)
    }

    /// How many of the `left` idle drones (those the anticipated pixels leave) the forecast's
    /// pixels claim, and how many each gets (one, or fewer where they would claim more than
    /// [`MAX_FORECAST_SHARE`] of them).
    fn forecast_claim(&self, left: f32) -> (f32, f32) {
        claim(self.forecast_total, left * MAX_FORECAST_SHARE)
    }
}

/// How many drones `pixels` wanting one each claim when at most `most` may go to them, and how
/// many each gets.
fn claim(pixels: f32, most: f32) -> (f32, f32) {
    if pixels <= 0.0 {
        return (0.0, 0.0);
    }
    let claimed = pixels.min(most);
    (claimed, claimed / pixels)
}

/// A set of bins: some bins and those within a radius of each (the eight around each at 1),
/// held densely over their bounding box. Built in every call from thousands of demand bins,
/// a hash set of every bin's 49 neighbours was a seventh of a frame transformation's time at
/// 16,000 drones (`cargo bench --bench planner`).
#[derive(Default)]
struct BinMask {
    /// The bin at the box's lowest corner.
    low: (i32, i32),
    width: usize,
    height: usize,
    /// Row by row from `low`.
    cells: Vec<bool>,
}

impl BinMask {
    /// The `bins` and those within `radius` bins of each.
    fn around(bins: impl Iterator<Item = (i32, i32)>, radius: i32) -> BinMask {
        let bins: Vec<(i32, i32)> = bins.collect();
        let (Some(x0), Some(x1), Some(y0), Some(y1)) = (
            bins.iter().map(|b| b.0).min(),
            bins.iter().map(|b| b.0).max(),
            bins.iter().map(|b| b.1).min(),
            bins.iter().map(|b| b.1).max(),
        ) else {
            return BinMask::default();
        };
        let low = (x0 - radius, y0 - radius);
        let width = (x1 - x0 + 2 * radius + 1) as usize;
        let height = (y1 - y0 + 2 * radius + 1) as usize;
        let mut cells = vec![false; width * height];
        for &(x, y) in &bins {
            cells[(y - low.1) as usize * width + (x - low.0) as usize] = true;
        }
        // The square around each bin, as a row's span and then a column's.
        let radius = radius as usize;
        for row in 0..height {
            spread_along(&mut cells, row * width, 1, width, radius);
        }
        for column in 0..width {
            spread_along(&mut cells, column, width, height, radius);
        }
        BinMask {
            low,
            width,
            height,
            cells,
        }
    }

    fn contains(&self, (x, y): (i32, i32)) -> bool {
        let (dx, dy) = (x - self.low.0, y - self.low.1);
        dx >= 0
            && dy >= 0
            && (dx as usize) < self.width
            && (dy as usize) < self.height
            && self.cells[dy as usize * self.width + dx as usize]
    }
}

/// Marks every cell of a line within `radius` of a marked one: the `len` cells of `cells`
/// from `start`, `stride` apart. The distance to the nearest marked cell on the left, then on
/// the right.
fn spread_along(cells: &mut [bool], start: usize, stride: usize, len: usize, radius: usize) {
    let at = |k: usize| start + k * stride;
    let mut near = vec![false; len];
    let mut since = usize::MAX;
    for (k, n) in near.iter_mut().enumerate() {
        since = if cells[at(k)] {
            0
        } else {
            since.saturating_add(1)
        };
        *n = since <= radius;
    }
    since = usize::MAX;
    for k in (0..len).rev() {
        since = if cells[at(k)] {
            0
        } else {
            since.saturating_add(1)
        };
        near[k] |= since <= radius;
    }
    for (k, n) in near.into_iter().enumerate() {
        cells[at(k)] = n;
    }
}

fn bin_of((u, v): (f32, f32)) -> (i32, i32) {
    (floor_to_i32(u / BIN), floor_to_i32(v / BIN))
}

/// Adds `weight` to the bin of each of `pixels` (lateral coordinates along `a` and `b`), and
/// to `total` as often.
fn add_per_bin(
    bins: &mut FxHashMap<(i32, i32), f32>,
    total: &mut f32,
    pixels: &[Vec3],
    (a, b): (Vec3, Vec3),
    weight: f32,
) {
    for &p in pixels {
        *bins.entry(bin_of((p.dot(a), p.dot(b)))).or_default() += weight;
        *total += weight;
    }
}

/// How many of `pixels` fall in each bin (lateral coordinates along `a` and `b`), and how many
/// in all.
fn count_per_bin(pixels: &[Vec3], axes: (Vec3, Vec3)) -> (FxHashMap<(i32, i32), f32>, f32) {
    let (mut bins, mut total) = (FxHashMap::default(), 0.0);
    add_per_bin(&mut bins, &mut total, pixels, axes, 1.0);
    (bins, total)
}

fn bin_centre((a, b): (i32, i32)) -> (f32, f32) {
    ((a as f32 + 0.5) * BIN, (b as f32 + 0.5) * BIN)
}

impl Spicomp {
    /// Tells the planner where the game will need fresh drones (the rehearsed demand), so
    /// idle hidden drones flow there ahead of time. Each point weighs `weight` against the
    /// pixels the planner fails to serve and those the forecast finds (4 each, fading; see
    /// [`Spicomp::note_forecast`]).
    pub fn set_demand(&mut self, points: &[Vec3], weight: f32) {
        let (a, b) = self.lateral_axes();
        self.demand = DemandMap::new(points, weight, |p| (p.dot(a), p.dot(b)));
    }

    /// Pixels the planner could not serve: supply flows there too.
    pub(super) fn note_unserved(&mut self, pixels: &[Vec3]) {
        self.add_fading_demand(pixels, UNSERVED_WEIGHT);
    }

    /// Adds `weight` for each of `pixels` to the fading part of the demand.
    fn add_fading_demand(&mut self, pixels: &[Vec3], weight: f32) {
        if pixels.is_empty() || self.demand.total <= 0.0 {
            return;
        }
        let axes = self.lateral_axes();
        let demand = &mut self.demand;
        add_per_bin(
            &mut demand.unserved,
            &mut demand.unserved_total,
            pixels,
            axes,
            weight,
        );
    }

    /// Pixels needing fresh drones that the game will show past the frame tree (a forecast
    /// along its default options): each wants an idle hidden drone in its bin, until the next
    /// forecast replaces them (an empty list ends the want), fetched first where none is
    /// near (see [`Spicomp::bind_forecast_first`]); each also weighs in its bin as a pixel
    /// unserved does, fading. That weight alone gave an invaders bomb due at the display's
    /// edge half a drone, and none was sent (debug seed 49, tick 296).
    pub fn note_forecast(&mut self, pixels: &[Vec3]) {
        self.add_fading_demand(pixels, FORECAST_WEIGHT);
        (self.demand.forecast, self.demand.forecast_total) =
            count_per_bin(pixels, self.lateral_axes());
    }

    /// Where the game anticipates pixels the frame tree cannot foresee yet (see
    /// [`crate::game::Game::anticipated`]): each keeps an idle hidden drone waiting in its
    /// bin, until the next call replaces them (an empty list ends the wait).
    pub fn anticipate(&mut self, pixels: &[Vec3]) {
        (self.demand.anticipated, self.demand.anticipated_total) =
            count_per_bin(pixels, self.lateral_axes());
    }

    /// The demand given to [`Spicomp::set_demand`], and the weight of each point.
    pub fn demand_points(&self) -> (&[Vec3], f32) {
        (&self.demand.points, self.demand.point_weight)
    }

    /// Two unit vectors spanning the display plane.
    pub(super) fn lateral_axes(&self) -> (Vec3, Vec3) {
        let normal = self.display_normal();
        if normal == Vec3::ZERO {
            (Vec3::X, Vec3::Z)
        } else {
            normal.any_orthonormal_pair()
        }
    }

    /// Takes stock for this planning call, from the frame shown now: each bin's idle hidden
    /// drones parked against its share, and which bin each drone on the move is bound for —
    /// the drones already in the lane first, then those of the bins over their share — each
    /// to the nearest bin still short once the drones bound for it before are counted.
    /// Frames planned in the call move drones by it (the stock moves little within the 1.2 s a
    /// call plans ahead, and counting it per frame cost more than the rest of the planning).
    ///
    /// Binding each drone replaced sending every drone to the nearest short bin: nothing
    /// counted the drones already on their way, so a flock went to the same few bins, filled
    /// them past their share and left again, and a third of the idle drones of an invaders
    /// game were in the lane at any time while the bins they were wanted in stayed bare.
    pub(super) fn take_stock(&mut self, tree: &FrameTree, root: FrameId) {
        let before = std::mem::take(&mut self.conveyor).goals;
        let no_demand = self.demand.total() <= 0.0
            && self.demand.anticipated_total <= 0.0
            && self.demand.forecast_total <= 0.0;
        if self.params.transit.is_none() || no_demand {
            return;
        }
        let Some(plan) = self.plan.get(root) else {
            return;
        };
        let (a, b) = self.lateral_axes();
        let bin_at = |p: Vec3| bin_of((p.dot(a), p.dot(b)));
        let mut parked: FxHashMap<(i32, i32), f32> = FxHashMap::default();
        // Parked drones with their bins, and drones in the lane, each in drone order.
        let mut parked_drones: Vec<(u32, (i32, i32))> = Vec::new();
        let mut in_lane: Vec<u32> = Vec::new();
        for (i, &p) in plan.positions.iter().enumerate() {
            if !self.in_stock(plan, i) {
                continue;
            }
            if self.is_parked(p) {
                let bin = bin_at(p);
                *parked.entry(bin).or_default() += 1.0;
                parked_drones.push((i as u32, bin));
            } else {
                in_lane.push(i as u32);
            }
        }
        let hidden = parked_drones.len() + in_lane.len();
        let (claimed, per_anticipated) = self.demand.anticipated_claim(hidden as f32);
        let (forecast_claimed, per_forecast) = self.demand.forecast_claim(hidden as f32 - claimed);
        let total = self.demand.total();
        let share = if total > 0.0 {
            (hidden as f32 - claimed - forecast_claimed) / total
        } else {
            0.0
        };
        let wanted = |bin: (i32, i32)| {
            self.demand.weight(bin) * share
                + self.demand.anticipated.get(&bin).copied().unwrap_or(0.0) * per_anticipated
                + self.demand.forecast.get(&bin).copied().unwrap_or(0.0) * per_forecast
        };
        let mut short = ShortBins::new(
            self.demand
                .bins()
                .map(|bin| (bin, wanted(bin) - parked.get(&bin).copied().unwrap_or(0.0)))
                .collect(),
        );
        let near_hops = BinMask::around(
            self.upcoming_hop_positions(tree, root)
                .into_iter()
                .map(bin_at),
            1,
        );
        // Pixels anticipated outrank the floor away from the hops: that floor holds
        // one drone in nearly every bin, and with it kept few drones were free to go (an
        // invaders wave's bins gained 8 drones in 5 s of the 135 wanted). The bins right next
        // to demand keep theirs even then: without them a wave drained the sky between the
        // enemies and the ship, and a bomb or an explosion there met no drone within reach
        // (invaders on 200 seeds, 40–79, 100–159 and 200–299: 1,026 frames short, 871 with
        // them; as many pixel-frames, 1,661 and 1,638).
        let (foreseen_within, elsewhere) = if claimed > 0.0 {
            (NEXT_TO_DEMAND, 0.0)
        } else {
            (FORESEEN_WITHIN, KEEP_AWAY_FROM_HOPS)
        };
        let foreseen = BinMask::around(self.demand.bins(), foreseen_within);
        let keep = |bin: (i32, i32)| {
            if near_hops.contains(bin) {
                KEEP_NEAR_HOPS
            } else if foreseen.contains(bin) {
                KEEP_AWAY_FROM_HOPS
            } else if (bin.0 + bin.1).rem_euclid(2) == 0 {
                elsewhere
            } else {
                0.0
            }
        };
        let mut surplus: FxHashMap<(i32, i32), f32> = parked
            .iter()
            .map(|(&bin, &n)| (bin, n - wanted(bin).max(keep(bin))))
            .filter(|&(_, extra)| extra >= 1.0)
            .collect();
        // The first drones (by index) of each bin over its share leave it.
        let leaving = parked_drones.iter().filter_map(|&(i, bin)| {
            let extra = surplus.get_mut(&bin).filter(|e| **e >= 1.0)?;
            *extra -= 1.0;
            Some(i)
        });
        let mut goals = FxHashMap::default();
        // A drone on its way keeps its bin while that bin still wants it (rebound each call
        // to the nearest instead, the jumper's frames short over the sweep were 1,504, not
        // 1,342).
        for &i in &in_lane {
            if let Some(&goal) = before.get(&i)
                && short.wants.contains_key(&goal)
            {
                short.bind(goal);
                goals.insert(i, goal);
            }
        }
        let mut unbound: Vec<u32> = in_lane
            .iter()
            .copied()
            .filter(|i| !goals.contains_key(i))
            .chain(leaving)
            .collect();
        self.bind_forecast_first(
            &mut short,
            &mut goals,
            &mut unbound,
            (&plan.positions, &parked),
            per_forecast,
        );
        for i in unbound {
            let p = plan.positions[i as usize];
            let Some(goal) = short.nearest((p.dot(a), p.dot(b))) else {
                break;
            };
            short.bind(goal);
            goals.insert(i, goal);
        }
        self.conveyor = Conveyor {
            goals,
            last_moves: RefCell::default(),
        };
    }

    /// Binds, for each pixel of the last forecast in a part of the sky bare of idle drones,
    /// the drone of `unbound` nearest its bin (`per_forecast` drones a pixel, as the bin is
    /// still short, counting those parked or bound in the bin and the eight around it): such
    /// a pixel is a drone wanted at a known place within seconds. Bound nearest-first from
    /// the drones' side only, the drones free to leave went to the short bins nearest them,
    /// and an invaders bomb dropped at the display's edge met no drone within 11 m (debug
    /// seed 51, tick 97). The pair after `unbound` is every drone's position and the drones
    /// parked per bin.
    fn bind_forecast_first(
        &self,
        short: &mut ShortBins,
        goals: &mut FxHashMap<u32, (i32, i32)>,
        unbound: &mut Vec<u32>,
        (positions, parked): (&[Vec3], &FxHashMap<(i32, i32), f32>),
        per_forecast: f32,
    ) {
        let (a, b) = self.lateral_axes();
        let mut bound: FxHashMap<(i32, i32), f32> = FxHashMap::default();
        for &goal in goals.values() {
            *bound.entry(goal).or_default() += 1.0;
        }
        let stocked = |bin: (i32, i32), bound: &FxHashMap<(i32, i32), f32>| -> f32 {
            (0..=1)
                .flat_map(|r| ring(bin, r))
                .map(|n| {
                    parked.get(&n).copied().unwrap_or(0.0) + bound.get(&n).copied().unwrap_or(0.0)
                })
                .sum()
        };
        let mut bins: Vec<((i32, i32), f32)> = self
            .demand
            .forecast
            .iter()
            .map(|(&bin, &pixels)| (bin, pixels * per_forecast))
            .collect();
        bins.sort_unstable_by_key(|&(bin, _)| bin);
        for (bin, pixels) in bins {
            let (u, v) = bin_centre(bin);
            let mut wanted = pixels - stocked(bin, &bound);
            while wanted >= 0.5 && short.wants.contains_key(&bin) {
                let lateral = |i: u32| {
                    let p = positions[i as usize];
                    (p.dot(a) - u).powi(2) + (p.dot(b) - v).powi(2)
                };
                let Some((_, k)) = unbound
                    .iter()
                    .enumerate()
                    .map(|(k, &i)| (lateral(i), k))
                    .filter(|&(d, _)| d <= FORECAST_FETCH * FORECAST_FETCH)
                    .min_by(|x, y| x.0.total_cmp(&y.0))
                else {
                    break;
                };
                let drone = unbound.remove(k);
                goals.insert(drone, bin);
                *bound.entry(bin).or_default() += 1.0;
                short.bind(bin);
                wanted -= 1.0;
            }
        }
    }

    /// Whether a hidden drone at `p` is in the parking plane (not in the lane behind it).
    fn is_parked(&self, p: Vec3) -> bool {
        let parking = self.params.transit.map_or(f32::INFINITY, |t| t.parking);
        p.dot(self.display_normal()) < parking + 0.05
    }

    /// Whether drone `i` counts in the stock at `plan`'s frame: working, dark, and at or
    /// behind the parking plane.
    fn in_stock(&self, plan: &FramePlan, i: usize) -> bool {
        let parking = self.params.transit.map_or(f32::INFINITY, |t| t.parking);
        !self.lost.get(i)
            && plan.pixel_of[i] == NO_PIXEL
            && plan.positions[i].dot(self.display_normal()) >= parking - 0.05
    }

    /// The free place in the parking plane nearest `(u, v)` (lateral) in or next to `bin` for
    /// drone `i` to step down into: on a lattice a clearance apart around the bin's centre,
    /// with no other drone of `draft` within a clearance of it. Stepping straight down
    /// wherever it arrived, a drone met the bin's parked drones, waited halfway between lane
    /// and parking and blocked the lane for those behind it (an invaders wave's bins held 35
    /// of the 115 drones wanted after ten seconds, 80 drones in the lane).
    fn landing_place(
        &self,
        geometry: &LaneGeometry,
        draft: &Draft,
        i: usize,
        (u, v): (f32, f32),
        bin: (i32, i32),
    ) -> Option<(f32, f32)> {
        // Three places either way: inside the bin alone (one either way), a crowded bin had no
        // room and the debug seeds' invaders went 725 frames short, not 635.
        const REACH_IN_PLACES: i32 = 3;
        let LaneGeometry {
            normal,
            a,
            b,
            parking,
            clearance,
            ..
        } = *geometry;
        let spacing = clearance * 1.05;
        let (cu, cv) = bin_centre(bin);
        let place = |x: i32, y: i32| (cu + x as f32 * spacing, cv + y as f32 * spacing);
        let free = |(x, y): (i32, i32)| {
            let (pu, pv) = place(x, y);
            let at = a * pu + b * pv + normal * parking;
            self.queries.set(self.queries.get() + 1);
            let taken = at.z < 1.0
                || draft.grid.any_near(at, clearance, |d| {
                    d as usize != i && draft.plan.positions[d as usize].distance(at) < clearance
                });
            (!taken).then_some((pu, pv))
        };
        // Mostly the place right below is free: found without ranking the others (the ranking
        // was a sixth of the conveyor's time at 16,000 drones). Only where two places tie for
        // nearest is the ranking's tie-break needed.
        let nearest_offset = |d: f32| {
            let k = d / spacing;
            let tie = (k - k.trunc()).abs() == 0.5;
            (
                (k.round() as i32).clamp(-REACH_IN_PLACES, REACH_IN_PLACES),
                tie,
            )
        };
        let ((x, tie_x), (y, tie_y)) = (nearest_offset(u - cu), nearest_offset(v - cv));
        let unique_nearest = !tie_x && !tie_y;
        if unique_nearest && let Some(place) = free((x, y)) {
            return Some(place);
        }
        // Ranked on the stack: this ranking was half of `landing_place`'s time at 16,000
        // drones, most of it allocating and merging. The keys are distinct (a place's offsets
        // break every tie), so the unstable sort ranks as a stable one would.
        const SIDE: usize = 2 * REACH_IN_PLACES as usize + 1;
        let mut places = [(0.0f32, 0i32, 0i32); SIDE * SIDE];
        for (k, slot) in places.iter_mut().enumerate() {
            let (x, y) = (
                (k / SIDE) as i32 - REACH_IN_PLACES,
                (k % SIDE) as i32 - REACH_IN_PLACES,
            );
            let (pu, pv) = place(x, y);
            *slot = ((pu - u).hypot(pv - v), x, y);
        }
        places.sort_unstable_by(|p, q| p.0.total_cmp(&q.0).then((p.1, p.2).cmp(&(q.1, q.2))));
        // The nearest, if asked above, is first in the ranking and taken.
        let asked = usize::from(unique_nearest);
        places
            .into_iter()
            .skip(asked)
            .find_map(|(_, x, y)| free((x, y)))
    }

    /// Moves idle hidden drones one step along the conveyor: out of the parking plane into
    /// the lane, across it towards the bin each is bound for, over a free place there and
    /// back into the parking plane (or where it is, bound nowhere). Returns how many moved.
    ///
    /// Drones are asked in passes: one whose move meets a drone that has not moved yet asks
    /// again once the others have. Asked once each in drone order, a drone behind another in
    /// the lane met it where it stood, before its own move was made: nine in ten of the
    /// blocked moves of an invaders wave's flow were such, and half the lane waited each step.
    pub(super) fn convey_idle(&self, parent: FrameId, draft: &mut Draft) -> usize {
        const PASSES: usize = 4;
        let Some(transit) = self.params.transit else {
            return 0;
        };
        if self.conveyor.goals.is_empty() {
            return 0;
        }
        let (a, b) = self.lateral_axes();
        let geometry = LaneGeometry {
            normal: self.display_normal(),
            a,
            b,
            parking: transit.parking,
            lane: transit.parking + transit.offset,
            reach: self.limits.reach(self.step) * self.params.reach_margin,
            clearance: self.clearance(),
        };
        let parent_plan = self.plan.get(parent).expect("parent planned");
        let positions = &parent_plan.positions;
        let mut waiting: Vec<usize> = (0..self.drones).collect();
        let mut moved = 0;
        for _ in 0..PASSES {
            let before = moved;
            waiting.retain(
                |&i| match self.conveyor_step(&geometry, parent_plan, draft, i) {
                    Some(ConveyorStep::Move(to)) => {
                        draft.move_to(i, to, 0.0, positions);
                        draft.own.set(i, true);
                        draft.loose.set(i, true);
                        draft.conveyed.set(i, true);
                        moved += 1;
                        false
                    }
                    Some(ConveyorStep::Blocked) => true,
                    None => false,
                },
            );
            if moved == before || waiting.is_empty() {
                break;
            }
        }
        moved
    }

    /// Drone `i`'s conveyor move this step from where `parent_plan` left it, if it has one to
    /// make: where to, or blocked.
    fn conveyor_step(
        &self,
        geometry: &LaneGeometry,
        parent_plan: &FramePlan,
        draft: &Draft,
        i: usize,
    ) -> Option<ConveyorStep> {
        let positions = &parent_plan.positions;
        if !self.in_stock(parent_plan, i) || !draft.is_free(i, positions) {
            return None;
        }
        let at = positions[i];
        let parked = self.is_parked(at);
        let goal = self.conveyor.goals.get(&(i as u32));
        if (parked && goal.is_none()) || draft.awaits_hop(at) {
            return None;
        }
        let LaneGeometry {
            normal,
            a,
            b,
            parking,
            lane,
            reach,
            clearance,
        } = *geometry;
        let last_move = self.conveyor.last_moves.borrow().get(&(i as u32)).copied();
        let made_again = last_move
            .filter(|&(from, _)| from == at)
            .and_then(|(_, to)| {
                self.first_clear_move(
                    positions,
                    &draft.plan,
                    &draft.grid,
                    (i as u32, at, 0.0),
                    reach + SPREAD_SLACK,
                    [to],
                    |p| !draft.blocks_open_pixel(p, clearance),
                )
            });
        if let Some(to) = made_again {
            return Some(ConveyorStep::Move(to));
        }
        let depth = at.dot(normal);
        let (u, v) = (at.dot(a), at.dot(b));
        let across = goal.map_or(Vec3::ZERO, |&goal| {
            let (gu, gv) = bin_centre(goal);
            a * (gu - u) + b * (gv - v)
        });
        let arrived =
            goal.is_none_or(|&goal| goal == bin_of((u, v))) || across.length() < BIN / 2.0;
        let in_lane = depth >= lane - 0.05;
        let (up, down) = (
            at + normal * (lane - depth).min(reach),
            at - normal * (depth - parking).min(reach),
        );
        let to = if parked {
            if arrived {
                return None;
            }
            up
        } else if arrived && in_lane {
            // In the lane over its bin: over a free place in the parking plane first, then
            // down, so it never waits halfway down in the way of the lane.
            let bin = goal.copied().unwrap_or_else(|| bin_of((u, v)));
            match self.landing_place(geometry, draft, i, (u, v), bin) {
                Some((lu, lv)) if (lu - u).hypot(lv - v) > 0.05 => {
                    at + (a * (lu - u) + b * (lv - v)).clamp_length_max(reach)
                }
                _ => down,
            }
        } else if arrived {
            down
        } else if !in_lane {
            up
        } else {
            at + across.clamp_length_max(reach)
        };
        // Where the straight move is taken, a little to either side; in the lane, then around
        // what stands in the way, and last straight down into the parking plane where it is.
        let sidestep = 0.5 * reach;
        let around = in_lane
            .then(|| detours(at, to, (a, b), reach))
            .flatten()
            .into_iter()
            .flatten()
            .chain((in_lane && to != down).then_some(down));
        let candidates = [
            to,
            to + b * sidestep,
            to - b * sidestep,
            to + a * sidestep,
            to - a * sidestep,
        ]
        .into_iter()
        .chain(around)
        .filter(|&p| at.distance(p) <= reach + 1e-4 && p.z >= 1.0);
        let free = self.first_clear_move(
            positions,
            &draft.plan,
            &draft.grid,
            (i as u32, at, 0.0),
            reach + SPREAD_SLACK,
            candidates,
            |p| !draft.blocks_open_pixel(p, clearance),
        );
        if let Some(to) = free {
            self.conveyor
                .last_moves
                .borrow_mut()
                .insert(i as u32, (at, to));
        }
        Some(free.map_or(ConveyorStep::Blocked, ConveyorStep::Move))
    }
}

/// Full-reach moves from `at` in the lane's plane (spanned by `axes`) turned 45° and 90° either
/// way from the move to `to`, the smaller turns first; `None` when that move has no sideways
/// part. A drone in the lane whose way is taken goes around what stands there: two drones
/// bound for one bin met head-on in the lane, each in the other's way and its small sidesteps
/// too, and waited there for good (at 16,000 drones about 190 a frame, asked again in every
/// pass of every trial).
fn detours(at: Vec3, to: Vec3, (a, b): (Vec3, Vec3), reach: f32) -> Option<[Vec3; 4]> {
    let way = to - at;
    let (u, v) = (way.dot(a), way.dot(b));
    let length = u.hypot(v);
    if length < 1e-4 {
        return None;
    }
    let (u, v) = (u / length, v / length);
    let turned = |angle: f32| {
        let (sin, cos) = angle.sin_cos();
        at + (a * (u * cos - v * sin) + b * (u * sin + v * cos)) * reach
    };
    let quarter = std::f32::consts::FRAC_PI_4;
    Some([
        turned(quarter),
        turned(-quarter),
        turned(2.0 * quarter),
        turned(-2.0 * quarter),
    ])
}

/// The conveyor's geometry, the same for every drone of a call: the display's normal and
/// lateral axes, the parking plane's and the lane's depths along the normal, a step's reach
/// and the clearance kept.
#[derive(Clone, Copy)]
struct LaneGeometry {
    normal: Vec3,
    a: Vec3,
    b: Vec3,
    parking: f32,
    lane: f32,
    reach: f32,
    clearance: f32,
}

/// What a drone on the conveyor does this step.
enum ConveyorStep {
    /// Moves there.
    Move(Vec3),
    /// Waits: every place it could move to meets another drone's motion or an open pixel.
    Blocked,
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The ring search gives what a scan of every short bin gives, ties included (bins on a
    /// lattice tie often), for points anywhere, near the short bins or far from them.
    #[test]
    fn nearest_short_bin_agrees_with_a_full_scan() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for case in 0..200 {
            let spread = if case % 2 == 0 { 6 } else { 40 };
            let mut short: Vec<(i32, i32)> = (0..rng.random_range(1..60))
                .map(|_| {
                    (
                        rng.random_range(-spread..spread),
                        rng.random_range(-spread..spread),
                    )
                })
                .collect();
            short.sort_unstable();
            short.dedup();
            let bins = ShortBins::new(short.iter().map(|&bin| (bin, 1.0)).collect());
            for _ in 0..20 {
                let at = (
                    rng.random_range(-60.0..60.0) * BIN / 2.0,
                    rng.random_range(-60.0..60.0) * BIN / 2.0,
                );
                let scan = short.iter().copied().min_by(|x, y| {
                    let (cx, cy) = (bin_centre(*x), bin_centre(*y));
                    let dx = (cx.0 - at.0).hypot(cx.1 - at.1);
                    let dy = (cy.0 - at.0).hypot(cy.1 - at.1);
                    dx.total_cmp(&dy)
                });
                assert_eq!(bins.nearest(at), scan, "case {case} at {at:?}");
            }
        }
        assert_eq!(ShortBins::default().nearest((0.0, 0.0)), None);
    }

    /// The mask holds exactly the bins within the radius (the square around each) of the
    /// bins given, for scattered and clustered bins and radii 0 to 3, and nothing when given
    /// none.
    #[test]
    fn a_bin_mask_holds_the_squares_around_its_bins() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for case in 0..100 {
            let spread = if case % 2 == 0 { 5 } else { 30 };
            let bins: Vec<(i32, i32)> = (0..rng.random_range(1..40))
                .map(|_| {
                    (
                        rng.random_range(-spread..spread),
                        rng.random_range(-spread..spread),
                    )
                })
                .collect();
            let radius = case % 4;
            let mask = BinMask::around(bins.iter().copied(), radius);
            for x in -spread - 5..spread + 5 {
                for y in -spread - 5..spread + 5 {
                    let near = bins
                        .iter()
                        .any(|b| (b.0 - x).abs() <= radius && (b.1 - y).abs() <= radius);
                    assert_eq!(mask.contains((x, y)), near, "case {case} at {x}, {y}");
                }
            }
        }
        assert!(!BinMask::around(std::iter::empty(), 2).contains((0, 0)));
    }

    /// A bin short of two drones takes two and then leaves the set, so the third drone asking
    /// is bound for the next nearest bin, and none once every bin has its drones.
    #[test]
    fn a_short_bin_takes_the_drones_it_wants_and_no_more() {
        let wants = [((0, 0), 2.4), ((3, 0), 1.0), ((9, 9), 0.5)];
        let mut bins = ShortBins::new(wants.into_iter().collect());
        let near_first = bin_centre((0, 0));
        assert_eq!(bins.nearest(near_first), Some((0, 0)));
        bins.bind((0, 0));
        assert_eq!(bins.nearest(near_first), Some((0, 0)));
        bins.bind((0, 0));
        assert_eq!(bins.nearest(near_first), Some((3, 0)), "(0, 0) has its two");
        bins.bind((3, 0));
        assert_eq!(
            bins.nearest(near_first),
            None,
            "(9, 9) never wanted a whole drone"
        );
    }

    /// The detours turn the way 45° and 90° to either side at full reach, in the lane's plane,
    /// and there are none for a move along the normal.
    #[test]
    fn detours_turn_the_way_aside_at_full_reach() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (a, b) = Vec3::Y.any_orthonormal_pair();
        for _ in 0..100 {
            let at = Vec3::new(
                rng.random_range(-50.0..50.0),
                4.65,
                rng.random_range(0.0..80.0),
            );
            let way = a * rng.random_range(-1.0..1.0) + b * rng.random_range(-1.0..1.0);
            let reach = rng.random_range(0.2..1.0);
            let turns = detours(at, at + way, (a, b), reach).expect("a sideways move");
            let angles: Vec<f32> = turns
                .iter()
                .map(|&p| {
                    assert!((p.distance(at) - reach).abs() < 1e-4);
                    assert!((p.y - at.y).abs() < 1e-5, "in the lane's plane");
                    let d = (p - at).normalize();
                    let w = way.normalize();
                    d.dot(w).clamp(-1.0, 1.0).acos().to_degrees() * w.cross(d).y.signum()
                })
                .collect();
            for (got, want) in angles.iter().zip([45.0, -45.0, 90.0, -90.0]) {
                assert!((got.abs() - f32::abs(want)).abs() < 0.05, "{angles:?}");
            }
            assert!(
                angles[0] * angles[1] < 0.0 && angles[2] * angles[3] < 0.0,
                "both ways"
            );
        }
        assert!(detours(Vec3::ZERO, Vec3::Y * 0.5, (a, b), 0.8).is_none());
    }

    /// A planner of `positions` (drone 0 on the tree's one pixel) with one lane 1.55 m behind
    /// the parking plane at `parking`.
    fn lane_planner(tree: &FrameTree, positions: Vec<Vec3>, parking: f32) -> Spicomp {
        let mut root = FramePlan::holding(positions, 1);
        root.assign(0, 0);
        let params = PlannerParams {
            transit: Some(crate::planner::TransitPlane {
                normal: Vec3::Y,
                offset: 1.55,
                lanes: 1,
                lane_spacing: 3.1,
                parking,
            }),
            ..PlannerParams::default()
        };
        Spicomp::new(tree, root, Limits::default(), params)
    }

    /// The parking plane of the stock-taking tests (see [`lane_planner`]).
    const STOCK_PARKING: f32 = 3.1;
    /// Their one pixel, drone 0's, far above the parked drones.
    const HIGH_PIXEL: Vec3 = Vec3::new(0.0, 0.0, 60.0);

    /// A tree of one frame, [`HIGH_PIXEL`] alone.
    fn one_pixel_tree() -> FrameTree {
        use crate::model::{Frame, Pixel, Rgb};
        let frame = Frame::new(vec![Pixel::new(HIGH_PIXEL, Rgb::WHITE)], 1.5);
        FrameTree::new(frame.expect("a valid frame"), 0, 0.1)
    }

    /// A place in the parking plane `along` metres from the centre of `bin` along the first
    /// lateral axis (the lane planner's: its display normal is Y).
    fn parked_in(bin: (i32, i32), along: f32) -> Vec3 {
        let (a, b) = Vec3::Y.any_orthonormal_pair();
        let (u, v) = bin_centre(bin);
        a * (u + along) + b * v + Vec3::Y * STOCK_PARKING
    }

    /// Two drones meeting head-on in the lane, each bound for a bin behind the other, pass
    /// each other: with only the small sidesteps each stood in the other's way for good.
    #[test]
    fn drones_meeting_head_on_in_the_lane_pass_each_other() {
        use crate::model::{Frame, Pixel, Rgb, TrackedPixel};
        let pixel = Pixel::new(Vec3::new(0.0, 0.0, 10.0), Rgb::new(255, 255, 255));
        let frame = Frame::new(vec![pixel], 1.5).unwrap();
        let mut tree = FrameTree::new(frame.clone(), 0, 0.1);
        let mut leaf = tree.root();
        for _ in 0..30 {
            let still = vec![TrackedPixel { start: 0, end: 0 }];
            leaf = tree.add_child(leaf, frame.clone(), still).unwrap();
        }
        let (parking, lane) = (3.1, 3.1 + 1.55);
        let (east, west) = (Vec3::new(40.0, 0.0, 30.0), Vec3::new(-40.0, 0.0, 30.0));
        let mut positions = vec![pixel.position];
        // Two in the lane 1.7 m apart, facing; two parked at each end.
        positions.push(Vec3::new(0.0, lane, 30.0));
        positions.push(Vec3::new(1.7, lane, 30.0));
        for end in [east, west] {
            for dx in [-0.8, 0.8] {
                positions.push(Vec3::new(end.x + dx, parking, end.z));
            }
        }
        let mut planner = lane_planner(&tree, positions, parking);
        let points: Vec<Vec3> = [east, west].iter().flat_map(|&p| [p; 5]).collect();
        planner.set_demand(&points, 1.0);
        let (a, b) = planner.lateral_axes();
        let bin_at = |p: Vec3| bin_of((p.dot(a), p.dot(b)));
        planner.conveyor.goals.insert(1, bin_at(east));
        planner.conveyor.goals.insert(2, bin_at(west));
        planner.plan(&tree).expect("planned");
        let mut frame = tree.root();
        while let Some(next) = tree.live_children(frame).next() {
            let at = &planner.frame_plan(next).unwrap().positions;
            assert!(at[1].distance(at[2]) >= 1.5, "{:?} and {:?}", at[1], at[2]);
            frame = next;
        }
        let at = &planner.frame_plan(frame).unwrap().positions;
        assert!(
            at[1].x > at[2].x + 1.5,
            "the eastbound drone at {:?}, the westbound at {:?}",
            at[1],
            at[2]
        );
    }

    /// While a wave is anticipated, a drone parked in a bin next to demand stays (a bomb or an
    /// explosion there needs it within reach), and one far from any demand goes.
    #[test]
    fn a_bin_next_to_demand_keeps_its_drone_while_a_wave_is_anticipated() {
        let tree = one_pixel_tree();
        let place = |bin: (i32, i32)| parked_in(bin, 0.0);
        let demand = (0, 0);
        let (next_to_demand, far, wave) = ((1, 0), (3, 0), (-6, 0));
        let positions = vec![HIGH_PIXEL, place(next_to_demand), place(far)];
        let mut planner = lane_planner(&tree, positions, STOCK_PARKING);
        assert_eq!(planner.lateral_axes(), Vec3::Y.any_orthonormal_pair());
        planner.set_demand(&[place(demand)], 1.0);
        planner.anticipate(&[place(wave)]);
        planner.take_stock(&tree, tree.root());
        let goals = &planner.conveyor.goals;
        assert!(
            !goals.contains_key(&1),
            "the drone next to demand left: {goals:?}"
        );
        assert!(goals.contains_key(&2), "the drone far from demand stayed");
    }

    /// A pixel the forecast finds 13.5 m from the drones free to leave gets the one nearest
    /// it, and a nearer bin short of its share the other. Bound nearest-first from the
    /// drones' side only, the drone nearest the forecast's pixel went to the nearer bin.
    #[test]
    fn a_pixel_of_the_forecast_gets_the_drone_nearest_it_first() {
        let tree = one_pixel_tree();
        let (stock, share, forecast) = ((0, 0), (1, 0), (-3, 0));
        // Drones 1 and 2 leave the stock's bin (it keeps one, drone 3); drone 1 is the
        // nearer the forecast's bin, and the share's bin is nearer both.
        let mut positions = vec![HIGH_PIXEL];
        positions.extend([-1.6, 0.0, 1.6].map(|along| parked_in(stock, along)));
        let mut planner = lane_planner(&tree, positions, STOCK_PARKING);
        planner.set_demand(&[parked_in(share, 0.0)], 10.0);
        planner.note_forecast(&[parked_in(forecast, 0.0)]);
        planner.take_stock(&tree, tree.root());
        let goals = &planner.conveyor.goals;
        assert_eq!(goals.get(&1), Some(&forecast), "{goals:?}");
        assert_eq!(goals.get(&2), Some(&share), "{goals:?}");
        assert!(!goals.contains_key(&3), "{goals:?}");
    }

    #[test]
    fn a_conveyor_move_made_in_one_frame_is_not_made_again_where_another_drone_now_stands() {
        use super::super::store::tests::draft_after;
        use crate::model::{Frame, Pixel, Rgb, TrackedPixel};
        let pixel = Pixel::new(Vec3::new(0.0, 0.0, 10.0), Rgb::new(255, 255, 255));
        let frame = Frame::new(vec![pixel], 1.5).unwrap();
        let mut tree = FrameTree::new(frame.clone(), 0, 0.1);
        let still = vec![TrackedPixel { start: 0, end: 0 }];
        tree.add_child(tree.root(), frame, still).unwrap();
        let (parking, lane) = (3.1, 3.1 + 1.55);
        let east = Vec3::new(40.0, 0.0, 30.0);
        // One drone in the lane bound east; one parked far off, to stand in its way.
        let positions = vec![
            pixel.position,
            Vec3::new(0.0, lane, 30.0),
            Vec3::new(-30.0, parking, 30.0),
        ];
        let mut planner = lane_planner(&tree, positions, parking);
        let (a, b) = planner.lateral_axes();
        planner
            .conveyor
            .goals
            .insert(1, bin_of((east.dot(a), east.dot(b))));
        let from = planner.frame_plan(tree.root()).unwrap().clone();
        let mut first = draft_after(&planner, tree.root());
        assert_eq!(planner.convey_idle(tree.root(), &mut first), 1);
        let made = first.plan.positions[1];
        assert!(made.x > 0.5, "it set off east: {made:?}");
        // The next frame: the other drone's move ends where the first frame's move did.
        let mut next = draft_after(&planner, tree.root());
        next.move_to(2, made, 0.0, &from.positions);
        planner.convey_idle(tree.root(), &mut next);
        let now = next.plan.positions[1];
        assert_ne!(now, made, "the move of the first frame was made again");
        let held = now == from.positions[1];
        assert!(
            held || now.distance(made) >= 1.5,
            "{now:?} next to {made:?}"
        );
    }
}
