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
    /// Near a point of the rehearsed demand: where pixels will appear that no drone carries in.
    Demand,
}

/// The shares of the hidden drones, in turn. Thirds each until the twenty-seventh session,
/// chosen when the rehearsals lasted 6 s; they last 4 × 60 s now, and their demand points earn
/// two thirds. A third anywhere left the bullets of `experiment drones` at γ = 1.5 with no free
/// drone within 8 m: 169 of 209 frames planned short at 1,000 drones (seeds 0–9) were new
/// leaves whose pixel no drone could reach in time, the nearest 8–12 m away. With these shares
/// failed ticks went 11.8 % → 8.2 % (seeds 0–9) and 8.3 % → 3.5 % (seeds 100–109);
/// docs/experiments.md §6 has the games' sweep.
const HIDDEN_SHARES: [Near; 6] = [
    Near::Anywhere,
    Near::Opening,
    Near::Demand,
    Near::Demand,
    Near::Demand,
    Near::Demand,
];

/// Builds `S_0`: drone `i` shows pixel `i` of `root` for `i < m`; the other `n - m` drones are
/// placed at random in `parking`, at least `spacing` (itself at least the safe distance) from
/// every other drone: one in six anywhere, one in six near a pixel of the root, four in six
/// near a point of `demand` (the shares are `HIDDEN_SHARES`) — where pixels will appear that
/// no drone carries in (a game's bullets, sparks, new sprites), one point per appearance, so
/// busier places get more drones (see [`ParkingVolume::cluster`]; with no demand, near the
/// root instead). Errors if there are fewer drones than pixels or the volume is too full.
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
    let demand = if demand.is_empty() {
        &root_pixels[..]
    } else {
        demand
    };
    let attempts_per_drone = 200;
    while positions.len() < drones {
        let mut placed = false;
        for attempt in 0..attempts_per_drone {
            let mut candidate = Vec3::new(
                rng.random_range(parking.min.x..=parking.max.x),
                rng.random_range(parking.min.y..=parking.max.y),
                rng.random_range(parking.min.z..=parking.max.z),
            );
            let centres = match HIDDEN_SHARES[positions.len() % HIDDEN_SHARES.len()] {
                Near::Anywhere => &[][..],
                Near::Opening => &root_pixels[..],
                Near::Demand => demand,
            };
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
