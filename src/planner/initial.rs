//! The initial formation `S_0`: drones in the first frame's pixels, the rest hidden at random
//! safe places.

use super::PlanError;
use crate::model::{Frame, FramePlan};
use crate::motion::{Limits, SpatialHash};
use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A box where hidden drones wait at the start.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ParkingVolume {
    /// Low corner.
    pub min: Vec3,
    /// High corner.
    pub max: Vec3,
    /// Hidden drones are placed within this distance (across the volume, ignoring its depth)
    /// of a random pixel of the first frame or of a place where pixels will need fresh drones,
    /// where there is room: sprites and the bullets they fire need drones near them, not spread
    /// over the whole sky. 0: uniform over the volume.
    pub cluster: f32,
}

/// Where a hidden drone of the opening formation is placed, near what.
#[derive(Copy, Clone)]
enum Near {
    /// Anywhere in the parking volume, so no corner of the sky is without hidden drones.
    Anywhere,
    /// Near a pixel of the opening frame (while there is room there): a sprite's next look.
    Opening,
    /// Near a point of the rehearsed demand (where pixels will appear that no drone carries
    /// in) where it is barest of hidden drones: of [`COVER_CANDIDATES`] points drawn, the one
    /// farthest from every hidden drone placed so far. Once every point drawn has one within
    /// [`COVER_RADIUS`], near a point drawn at random instead, so busier places get more.
    Cover,
}

/// The shares of the hidden drones, in turn. Thirds each until the twenty-seventh session,
/// chosen when the rehearsals lasted 6 s; they last 4 × 60 s now, and their demand points earn
/// two thirds. A third anywhere left the bullets of `experiment drones` at γ = 1.5 with no free
/// drone within 8 m: 169 of 209 frames planned short at 1,000 drones (seeds 0–9) were new
/// leaves whose pixel no drone could reach in time, the nearest 8–12 m away. With these shares
/// failed ticks went 11.8 % → 8.2 % (seeds 0–9) and 8.3 % → 3.5 % (seeds 100–109);
/// docs/experiments.md §6 has the games' sweep.
///
/// The demand's drones were drawn near demand points at random until the thirty-fifth
/// session: the shapes' bullets (a ring of spawn points around each shape's orbit) then had
/// gaps, and a bullet whose branch entered the tree a second ahead found its nearest hidden
/// drone 7–10 m away from the very first ticks (`experiment drones`, 2,000 drones, seed 401).
/// Covering the demand first took failed ticks from 5.0 / 13.7 / 14.1 % to 0.9 / 3.8 / 4.7 %
/// at 1,000 / 2,000 / 4,000 drones (seeds 400–407).
const HIDDEN_SHARES: [Near; 6] = [
    Near::Anywhere,
    Near::Opening,
    Near::Cover,
    Near::Cover,
    Near::Cover,
    Near::Cover,
];

/// Demand points a covering drone compares, drawn at random (best-candidate sampling): the
/// one farthest from every hidden drone placed wins.
const COVER_CANDIDATES: usize = 32;
/// Once every demand point drawn has a hidden drone within this many metres (lateral), the
/// demand is covered and its drones go near demand points at random, by how busy each place
/// is: covered to 6 m the shapes' bullets found no drone more often, and covered through
/// (no radius) an invaders game's waves had too few (seeds 200–379: 523 frames short against
/// 445 with no covering, 506 covered to 4 m; 380–559: 580 with none, 500 covered to 4 m).
const COVER_RADIUS: f32 = 4.0;
/// How far, metres, a covering drone's gap is measured: a point with no hidden drone that
/// near is as bare as any.
const COVER_REACH: f32 = 12.0;

/// Builds `S_0`: drone `i` shows pixel `i` of `root` for `i < m`; the other `n - m` drones are
/// placed at random in `parking`, at least `spacing` (itself at least the safe distance) from
/// every other drone: one in six anywhere, one in six near a pixel of the root, four in six
/// near a point of `demand` (the shares are `HIDDEN_SHARES`) — where pixels will appear that
/// no drone carries in (a game's bullets, sparks, new sprites), one point per appearance. The
/// demand's drones first cover it, each near the barest point, until every place has one
/// within [`COVER_RADIUS`]; the rest go near points drawn at random, so busier places get
/// more drones (see [`ParkingVolume::cluster`]; with no demand, near the root instead).
/// Errors if there are fewer drones than pixels or the volume is too full.
pub fn initial_formation(
    root: &Frame,
    demand: &[Vec3],
    drones: usize,
    limits: &Limits,
    parking: ParkingVolume,
    spacing: f32,
    seed: u64,
) -> Result<FramePlan, PlanError> {
    if drones < root.len() {
        return Err(PlanError::TooFewDrones {
            tick: 0,
            pixels: root.len(),
            drones,
        });
    }
    let clearance = spacing.max(limits.safe_distance);
    let mut grid = SpatialHash::new(clearance);
    let mut positions: Vec<Vec3> = Vec::with_capacity(drones);
    for p in root.pixels() {
        grid.insert(p.position, positions.len() as u32);
        positions.push(p.position);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_1a17);
    let wanted = drones - root.len();
    let root_pixels: Vec<Vec3> = root.pixels().iter().map(|p| p.position).collect();
    // With no demand rehearsed, the root's pixels stand in for it, by how many there are
    // where: there is no place of demand to cover.
    let rehearsed = !demand.is_empty();
    let demand = if rehearsed { demand } else { &root_pixels[..] };
    let attempts_per_drone = 200;
    let mut placed_hidden = PlacedDrones::new();
    while positions.len() < drones {
        let barest;
        let centres = match HIDDEN_SHARES[positions.len() % HIDDEN_SHARES.len()] {
            Near::Anywhere => &[][..],
            Near::Opening => &root_pixels[..],
            Near::Cover if !rehearsed => demand,
            Near::Cover => match placed_hidden.barest(demand, &mut rng) {
                Some(point) => {
                    barest = [point];
                    &barest[..]
                }
                None => demand,
            },
        };
        let mut placed = false;
        for attempt in 0..attempts_per_drone {
            let mut candidate = Vec3::new(
                rng.random_range(parking.min.x..=parking.max.x),
                rng.random_range(parking.min.y..=parking.max.y),
                rng.random_range(parking.min.z..=parking.max.z),
            );
            if parking.cluster > 0.0 && !centres.is_empty() && attempt < attempts_per_drone / 2 {
                let near = centres[rng.random_range(0..centres.len())];
                let (r, a) = (
                    parking.cluster * rng.random::<f32>().sqrt(),
                    rng.random::<f32>() * std::f32::consts::TAU,
                );
                candidate.x = (near.x + r * a.cos()).clamp(parking.min.x, parking.max.x);
                candidate.z = (near.z + r * a.sin()).clamp(parking.min.z, parking.max.z);
            }
            let mut free = true;
            grid.for_each_near(candidate, clearance, |j| {
                free &= positions[j as usize].distance(candidate) >= clearance;
            });
            if free {
                grid.insert(candidate, positions.len() as u32);
                placed_hidden.insert(candidate);
                positions.push(candidate);
                placed = true;
                break;
            }
        }
        if !placed {
            return Err(PlanError::NoRoomToPark {
                placed: positions.len() - root.len(),
                wanted,
                min: parking.min,
                max: parking.max,
            });
        }
    }
    let mut plan = FramePlan::holding(positions, root.len());
    for i in 0..root.len() {
        plan.assign(i, i);
    }
    Ok(plan)
}

/// The hidden drones placed so far, laterally (x, z), for how bare of them a place is: flat on
/// y = 0 in a grid of [`COVER_REACH`] cells, so a gap query visits the few cells around it.
struct PlacedDrones {
    grid: SpatialHash,
    lateral: Vec<(f32, f32)>,
}

impl PlacedDrones {
    fn new() -> PlacedDrones {
        PlacedDrones {
            grid: SpatialHash::new(COVER_REACH),
            lateral: Vec::new(),
        }
    }

    fn insert(&mut self, p: Vec3) {
        let id = self.lateral.len() as u32;
        self.grid.insert(Vec3::new(p.x, 0.0, p.z), id);
        self.lateral.push((p.x, p.z));
    }

    /// Lateral distance from `p` to the nearest drone placed, at most [`COVER_REACH`].
    fn gap(&self, p: Vec3) -> f32 {
        let mut nearest = COVER_REACH;
        self.grid
            .for_each_near(Vec3::new(p.x, 0.0, p.z), COVER_REACH, |i| {
                let (x, z) = self.lateral[i as usize];
                nearest = nearest.min((x - p.x).hypot(z - p.z));
            });
        nearest
    }

    /// Of [`COVER_CANDIDATES`] points of `demand` drawn at random, the one farthest from every
    /// drone placed (the first drawn on a tie); `None` once that one has a drone within
    /// [`COVER_RADIUS`] (the demand is covered). `demand` is not empty.
    fn barest(&self, demand: &[Vec3], rng: &mut ChaCha8Rng) -> Option<Vec3> {
        let mut barest = (f32::NEG_INFINITY, demand[0]);
        for _ in 0..COVER_CANDIDATES {
            let p = demand[rng.random_range(0..demand.len())];
            let gap = self.gap(p);
            if gap > barest.0 {
                barest = (gap, p);
            }
        }
        (barest.0 >= COVER_RADIUS).then_some(barest.1)
    }
}
