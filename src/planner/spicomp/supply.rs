//! Supply: idle hidden drones flow to where the game will need fresh drones. A game with
//! one-way demand drains its parking — the jumper's platforms scroll in at the right edge and
//! free their drones at the left edge, a hundred metres away — and after a few hundred ticks
//! no free drone is within reach of the pixels coming in. The frame tree sees only a second
//! ahead, so the backward search cannot bring drones from that far; this conveyor does it
//! ahead of time, from the demand the engine rehearsed before the show, the pixels it failed
//! to serve lately, and what its forecast past the frame tree finds.
//!
//! The display is divided into square bins; each wants a share of the idle hidden drones in
//! proportion to its demand. A parked drone in a bin holding more than its share
//! steps back out of the parking plane into the lane behind it, crosses that lane at full
//! speed to the nearest bin short of its share, and steps forward into the parking plane
//! there. Every move is checked against the step's other motions; a drone that cannot move
//! safely waits. A bin keeps a floor of idle drones whatever its demand: three next to the
//! lit picture (where a sprite's next look or a shot needs them at once), one elsewhere.

use super::*;

/// Side of a demand bin, metres (about two canvas cells).
const BIN: f32 = 4.5;

/// Idle drones a bin next to the lit picture keeps whatever its demand: a sprite changing its
/// look, a score redrawn, a shot fired needs fresh drones where pixels are lit now, and the
/// rehearsal does not see every such place.
const KEEP_NEAR_LIT: f32 = 3.0;

/// Idle drones a bin away from the lit picture keeps: one, so a ball or a shot crossing the
/// empty sky still finds a drone near, and the rest free to move. Kept at three in every bin,
/// the floor held 95 % or more of the idle drones in place in every game and the conveyor
/// moved almost nothing; at none, the gun and breakout lost the drones their shots fly by
/// (docs/experiments.md §6).
const KEEP_AWAY_FROM_LIT: f32 = 1.0;

/// The stock a planning call moves idle drones by (see [`Spicomp::take_stock`]).
#[derive(Clone, Debug, Default)]
pub(super) struct Conveyor {
    /// Bins short of their share, in a fixed order.
    short: Vec<(i32, i32)>,
    /// Bins over their share and over their floor ([`KEEP_NEAR_LIT`], [`KEEP_AWAY_FROM_LIT`]),
    /// by how many drones.
    surplus: FxHashMap<(i32, i32), f32>,
    /// The short bins again, for lookups.
    short_set: FxHashSet<(i32, i32)>,
}

impl Conveyor {
    /// The short bin whose centre is nearest `(u, v)` (the first in the fixed order on a
    /// tie); `None` when no bin is short. Thousands of idle drones ask this in every frame,
    /// so it looks in rings of bins around the point's own out to where no bin can be
    /// nearer than the best found (a scan of every short bin for each drone was a fifth of
    /// all planning at 16,000 drones), and scans the list only where it is the shorter.
    fn nearest_short(&self, (u, v): (f32, f32)) -> Option<(i32, i32)> {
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
            if ((2 * r + 1) * (2 * r + 1)) as usize > self.short.len() {
                break;
            }
            for bin in ring(here, r).filter(|bin| self.short_set.contains(bin)) {
                best = Some(best.map_or(bin, |b| closer(b, bin)));
            }
        }
        let (&first, rest) = self.short.split_first()?;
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
    weights: FxHashMap<(i32, i32), f32>,
    total: f32,
    /// Demand the planner failed to serve (pixels left short) and demand the forecast past the
    /// frame tree found ([`Spicomp::note_forecast`]), fading with each call.
    unserved: FxHashMap<(i32, i32), f32>,
    unserved_total: f32,
}

/// Weight a pixel of the forecast past the frame tree adds to its bin (fading likewise; as a
/// pixel unserved: half of it was measured too, and did no better).
const FORECAST_WEIGHT: f32 = 4.0;

/// Weight a pixel the planner could not serve adds to its bin...
const UNSERVED_WEIGHT: f32 = 4.0;
/// ... fading by this factor each planning call (a half-life of about 14 s).
const UNSERVED_FADE: f32 = 0.995;

impl DemandMap {
    /// The map of `points` (one unit of demand each) in the lateral coordinates `lateral`.
    pub(super) fn new(points: &[Vec3], lateral: impl Fn(Vec3) -> (f32, f32)) -> DemandMap {
        let mut map = DemandMap {
            points: points.to_vec(),
            ..DemandMap::default()
        };
        for &p in points {
            *map.weights.entry(bin_of(lateral(p))).or_default() += 1.0;
            map.total += 1.0;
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

    /// The bins with any demand.
    fn bins(&self) -> impl Iterator<Item = (i32, i32)> + '_ {
        self.weights
            .keys()
            .chain(
                self.unserved
                    .keys()
                    .filter(|b| !self.weights.contains_key(b)),
            )
            .copied()
    }
}

/// The bins of `lit` and the eight around each.
fn lit_neighbourhood(lit: impl Iterator<Item = (i32, i32)>) -> FxHashSet<(i32, i32)> {
    // Each lit bin once: a sprite's drones share a few bins, so the neighbours are added per
    // bin, not nine times per lit drone.
    let lit: FxHashSet<(i32, i32)> = lit.collect();
    let mut near = FxHashSet::default();
    for &(x, y) in &lit {
        for dx in -1..=1 {
            for dy in -1..=1 {
                near.insert((x + dx, y + dy));
            }
        }
    }
    near
}

fn bin_of((u, v): (f32, f32)) -> (i32, i32) {
    ((u / BIN).floor() as i32, (v / BIN).floor() as i32)
}

fn bin_centre((a, b): (i32, i32)) -> (f32, f32) {
    ((a as f32 + 0.5) * BIN, (b as f32 + 0.5) * BIN)
}

impl Spicomp {
    /// Tells the planner where the game will need fresh drones (the rehearsed demand), so
    /// idle hidden drones flow there ahead of time.
    pub fn set_demand(&mut self, points: &[Vec3]) {
        let (a, b) = self.lateral_axes();
        self.demand = DemandMap::new(points, |p| (p.dot(a), p.dot(b)));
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
        let (a, b) = self.lateral_axes();
        for &p in pixels {
            *self
                .demand
                .unserved
                .entry(bin_of((p.dot(a), p.dot(b))))
                .or_default() += weight;
            self.demand.unserved_total += weight;
        }
    }

    /// Pixels needing fresh drones that the game will show past the frame tree (a forecast
    /// along its default options): supply flows there as to pixels unserved.
    pub fn note_forecast(&mut self, pixels: &[Vec3]) {
        self.add_fading_demand(pixels, FORECAST_WEIGHT);
    }

    /// The demand given to [`Spicomp::set_demand`].
    pub fn demand_points(&self) -> &[Vec3] {
        &self.demand.points
    }

    /// Two unit vectors spanning the display plane.
    fn lateral_axes(&self) -> (Vec3, Vec3) {
        let normal = self.display_normal();
        if normal == Vec3::ZERO {
            (Vec3::X, Vec3::Z)
        } else {
            normal.any_orthonormal_pair()
        }
    }

    /// Takes stock for this planning call, from the frame shown now: each bin's idle hidden
    /// drones against its share, the bins short of their share, and where the drones of each
    /// bin over its share go. Frames planned in the call move drones by it (the stock moves
    /// little within the 1.2 s a call plans ahead, and counting it per frame cost more than
    /// the rest of the planning).
    pub(super) fn take_stock(&mut self, root: FrameId) {
        self.conveyor = Conveyor::default();
        if self.params.transit.is_none() || self.demand.total() <= 0.0 {
            return;
        }
        let Some(plan) = self.plan.get(root) else {
            return;
        };
        let (a, b) = self.lateral_axes();
        let mut supply: FxHashMap<(i32, i32), f32> = FxHashMap::default();
        let mut hidden = 0usize;
        for (i, &p) in plan.positions.iter().enumerate() {
            if self.in_stock(plan, i) {
                *supply.entry(bin_of((p.dot(a), p.dot(b)))).or_default() += 1.0;
                hidden += 1;
            }
        }
        let share = hidden as f32 / self.demand.total();
        let wanted = |bin: (i32, i32)| self.demand.weight(bin) * share;
        let mut short: Vec<(i32, i32)> = self
            .demand
            .bins()
            .filter(|&bin| wanted(bin) - supply.get(&bin).copied().unwrap_or(0.0) >= 1.0)
            .collect();
        short.sort_unstable();
        let near_lit =
            lit_neighbourhood(plan.lit_positions().map(|p| bin_of((p.dot(a), p.dot(b)))));
        let keep = |bin: (i32, i32)| {
            if near_lit.contains(&bin) {
                KEEP_NEAR_LIT
            } else {
                KEEP_AWAY_FROM_LIT
            }
        };
        let surplus = supply
            .iter()
            .map(|(&bin, &n)| (bin, n - wanted(bin).max(keep(bin))))
            .filter(|&(_, extra)| extra >= 1.0)
            .collect();
        self.conveyor = Conveyor {
            short_set: short.iter().copied().collect(),
            short,
            surplus,
        };
    }

    /// Whether drone `i` counts in the stock at `plan`'s frame: working, dark, and at or
    /// behind the parking plane.
    fn in_stock(&self, plan: &FramePlan, i: usize) -> bool {
        let parking = self.params.transit.map_or(f32::INFINITY, |t| t.parking);
        !self.lost.get(i)
            && plan.pixel_of[i] == NO_PIXEL
            && plan.positions[i].dot(self.display_normal()) >= parking - 0.05
    }

    /// Moves idle hidden drones one step along the conveyor. Returns how many moved.
    pub(super) fn convey_idle(&self, parent: FrameId, draft: &mut Draft) -> usize {
        let Some(transit) = self.params.transit else {
            return 0;
        };
        if self.conveyor.short.is_empty() {
            return 0;
        }
        let parent_plan = self.plan.get(parent).expect("parent planned");
        let positions = &parent_plan.positions;
        let normal = self.display_normal();
        let (a, b) = self.lateral_axes();
        let lateral = |p: Vec3| (p.dot(a), p.dot(b));
        let parking = transit.parking;
        let lane = parking + transit.offset;
        // Drones leaving each bin over its share in this frame.
        let mut leaving: FxHashMap<(i32, i32), f32> = FxHashMap::default();
        let reach = self.limits.reach(self.step) * self.params.reach_margin;
        let clearance = self.clearance();
        let mut moved = 0;
        for i in 0..self.drones {
            if !self.in_stock(parent_plan, i) || !draft.is_free(i, positions) {
                continue;
            }
            let at = positions[i];
            let depth = at.dot(normal);
            let (u, v) = lateral(at);
            let here = bin_of((u, v));
            let parked = depth < parking + 0.05;
            if parked {
                let extra = self.conveyor.surplus.get(&here).copied().unwrap_or(0.0);
                let gone = leaving.get(&here).copied().unwrap_or(0.0);
                if extra - gone < 1.0 {
                    continue; // where it is wanted, or where it is no more than the share
                }
            }
            if draft.awaits_hop(at) {
                continue;
            }
            let Some(goal) = self.conveyor.nearest_short((u, v)) else {
                break;
            };
            let (gu, gv) = bin_centre(goal);
            let across = a * (gu - u) + b * (gv - v);
            let arrived = goal == here || across.length() < BIN / 2.0;
            let to = if parked {
                if arrived {
                    continue;
                }
                at + normal * (lane - depth).min(reach)
            } else if arrived {
                at - normal * (depth - parking).min(reach)
            } else if depth < lane - 0.05 {
                at + normal * (lane - depth).min(reach)
            } else {
                at + across.clamp_length_max(reach)
            };
            let mv = DelayedMove {
                from: at,
                to,
                delay: 0.0,
            };
            // Where the straight move is taken, a little to either side.
            let sidestep = 0.5 * reach;
            let chosen = [
                to,
                to + b * sidestep,
                to - b * sidestep,
                to + a * sidestep,
                to - a * sidestep,
            ]
            .into_iter()
            .filter(|&p| at.distance(p) <= reach + 1e-4 && p.z >= 1.0)
            .find(|&p| {
                let mv = DelayedMove { to: p, ..mv };
                !draft.blocks_open_pixel(p, clearance)
                    && self
                        .first_conflict(positions, &draft.plan, &draft.grid, i as u32, &mv)
                        .is_none()
            });
            if let Some(to) = chosen {
                draft.move_to(i, to, 0.0, positions);
                draft.own.set(i, true);
                draft.loose.set(i, true);
                moved += 1;
                if parked {
                    *leaving.entry(here).or_default() += 1.0;
                }
            }
        }
        moved
    }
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
            let conveyor = Conveyor {
                short_set: short.iter().copied().collect(),
                short: short.clone(),
                surplus: FxHashMap::default(),
            };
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
                assert_eq!(conveyor.nearest_short(at), scan, "case {case} at {at:?}");
            }
        }
        assert_eq!(Conveyor::default().nearest_short((0.0, 0.0)), None);
    }
}
