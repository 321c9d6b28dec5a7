//! Executing a plan: turns the formation plans along a branch of the frame tree into what the
//! swarm flies — every drone's trajectory and light keys, the [`Show`]. The light rule lives
//! here (see `docs/show-format.md`): a drone showing a pixel of frame `f_k` is lit in its
//! colour at `t_k`; a tracked pixel's drone stays lit while it moves along the tracked line; a
//! hopping pixel stays lit for the hold time while its drone holds still, unless the same drone
//! shows a pixel at the same place in the next frame (then it stays lit).

use crate::model::{
    DroneTrack, Frame, FrameId, FramePlan, FrameTree, NO_PIXEL, Rgb, Show, ShownFrame, TrackedPixel,
};
use crate::motion::Limits;

/// Builds a [`Show`] step by step as frames are executed.
#[derive(Clone, Debug)]
pub struct FlightRecorder {
    show: Show,
    hold: f64,
    tracking: Vec<(usize, TrackedPixel)>,
    lost: Vec<bool>,
}

impl FlightRecorder {
    /// Starts a flight at the root frame `frame` shown by `plan` at tick `tick`. `hold` is how
    /// long a hopping pixel stays lit (seconds).
    pub fn new(
        frame: &Frame,
        plan: &FramePlan,
        tick: u64,
        step: f64,
        limits: Limits,
        hold: f64,
    ) -> Self {
        let t = tick as f64 * step;
        let drones = plan
            .positions
            .iter()
            .enumerate()
            .map(|(i, &p)| {
                let mut track = DroneTrack::default();
                track.path.push(t, p).expect("first waypoint");
                track.set_light(t, pixel_color(frame, plan, i));
                track
            })
            .collect();
        FlightRecorder {
            show: Show {
                step,
                limits,
                drones,
                frames: vec![ShownFrame {
                    tick,
                    t,
                    pixels: frame.pixels().to_vec(),
                }],
            },
            hold,
            tracking: Vec::new(),
            lost: vec![false; plan.drone_count()],
        }
    }

    /// Records that a drone was lost: the tracking specifications it can no longer honour are
    /// not asked of the flight from now on.
    pub fn mark_lost(&mut self, drone: u32) {
        if let Some(l) = self.lost.get_mut(drone as usize) {
            *l = true;
        }
    }

    /// The tracking specifications of the flown steps: `(index of the start frame in
    /// show.frames, ω)`, for the verifier.
    pub fn tracking(&self) -> &[(usize, TrackedPixel)] {
        &self.tracking
    }

    /// The same specifications in the verifier's terms.
    pub fn tracking_specs(&self) -> Vec<crate::verify::TrackingSpec> {
        self.tracking
            .iter()
            .map(|&(i, w)| crate::verify::TrackingSpec {
                from_tick_index: i,
                start_pixel: w.start,
                end_pixel: w.end,
            })
            .collect()
    }

    /// The show flown so far.
    pub fn show(&self) -> &Show {
        &self.show
    }

    /// Consumes the recorder, returning the show.
    pub fn into_show(self) -> Show {
        self.show
    }

    /// Time of the last recorded frame.
    pub fn last_time(&self) -> f64 {
        self.show.frames.last().map_or(0.0, |f| f.t)
    }

    /// Records one executed step from `parent` (its frame and plan) to `child`, whose
    /// tracking specification from the parent is `tracking`.
    pub fn record_step(
        &mut self,
        parent: (&Frame, &FramePlan),
        child: (&Frame, &FramePlan),
        child_tick: u64,
        tracking: &[TrackedPixel],
    ) {
        let (pframe, pplan) = parent;
        let (cframe, cplan) = child;
        let step = self.show.step;
        let t1 = child_tick as f64 * step;
        let t0 = t1 - step;
        let mut tracked_start = vec![false; pplan.drone_count()];
        for w in tracking {
            let d = cplan
                .drone_of
                .get(w.end as usize)
                .copied()
                .unwrap_or(u32::MAX);
            if d != u32::MAX && pplan.pixel_of[d as usize] == w.start {
                tracked_start[d as usize] = true;
            }
        }
        for (i, track) in self.show.drones.iter_mut().enumerate() {
            let (from, to) = (pplan.positions[i], cplan.positions[i]);
            let delay = cplan.depart[i] as f64;
            // A start delay in f32 can round to the whole step: keep the hold's end strictly
            // inside it.
            let depart = (t0 + delay).min(t1 - 1e-7);
            if from != to && delay > 0.0 && depart > t0 {
                let _ = track.path.push_compact(depart, from);
            }
            let _ = track.path.push_compact(t1, to);
            let lit_before = pplan.pixel_of[i] != NO_PIXEL;
            let stays = from == to && cplan.pixel_of[i] != NO_PIXEL;
            if lit_before && !tracked_start[i] && !stays {
                // A hopping pixel stays lit while its drone holds still, at most the hold time.
                let still = if from != to { delay } else { step };
                track.set_light(t0 + self.hold.min(still).min(step), Rgb::BLACK);
            }
            track.set_light(t1, pixel_color(cframe, cplan, i));
        }
        let _ = pframe;
        let from_index = self.show.frames.len() - 1;
        let lost = &self.lost;
        // A tracked pixel with no drone at either end (a lost drone's, or one planned short
        // after a loss) is not carried: it is checked as a missing pixel instead.
        self.tracking.extend(
            tracking
                .iter()
                .filter(|w| {
                    let d = pplan
                        .drone_of
                        .get(w.start as usize)
                        .copied()
                        .unwrap_or(u32::MAX);
                    let carried = cplan.drone_of.get(w.end as usize).copied();
                    d != u32::MAX && !lost[d as usize] && carried.is_some_and(|c| c != u32::MAX)
                })
                .map(|&w| (from_index, w)),
        );
        self.show.frames.push(ShownFrame {
            tick: child_tick,
            t: t1,
            pixels: cframe.pixels().to_vec(),
        });
    }

    /// Frames recorded since the start or the last [`FlightRecorder::take_settled`].
    pub fn frames(&self) -> usize {
        self.show.frames.len()
    }

    /// Hands over the flight recorded so far — a complete show from the first recorded frame
    /// to the last, with its tracking specifications — and starts afresh at the last frame
    /// with every drone where it is and as lit as it is, so a long flight can be verified in
    /// stretches and kept in flat memory. The last frame opens the next stretch.
    pub fn take_settled(&mut self) -> (Show, Vec<crate::verify::TrackingSpec>) {
        let last = self
            .show
            .frames
            .last()
            .cloned()
            .expect("a recorder has frames");
        let t = last.t;
        let drones = self
            .show
            .drones
            .iter()
            .map(|d| {
                let mut track = DroneTrack::default();
                track
                    .path
                    .push(t, d.path.position_at(t))
                    .expect("first waypoint");
                track.set_light(t, d.color_at(t));
                track
            })
            .collect();
        let fresh = Show {
            step: self.show.step,
            limits: self.show.limits,
            drones,
            frames: vec![last],
        };
        let tracking = self.tracking_specs();
        self.tracking.clear();
        (std::mem::replace(&mut self.show, fresh), tracking)
    }

    /// Ends the flight: lights out one step after the last frame (a hopping pixel's hold).
    pub fn finish(&mut self) {
        let t = self.last_time() + self.hold.min(self.show.step);
        for track in &mut self.show.drones {
            if !track.color_at(t).is_dark() {
                track.set_light(t, Rgb::BLACK);
            }
        }
    }
}

fn pixel_color(frame: &Frame, plan: &FramePlan, drone: usize) -> Rgb {
    match plan.pixel_of[drone] {
        NO_PIXEL => Rgb::BLACK,
        p => frame.pixels()[p as usize].color,
    }
}

/// The tracking specifications Ω of the steps along one branch, as the verifier takes them
/// (step `i` goes from the branch's frame `i` to frame `i + 1`).
pub fn branch_tracking(tree: &FrameTree, branch: &[FrameId]) -> Vec<crate::verify::TrackingSpec> {
    branch
        .windows(2)
        .enumerate()
        .flat_map(|(i, pair)| {
            tree.node(pair[1])
                .tracking
                .iter()
                .map(move |w| crate::verify::TrackingSpec {
                    from_tick_index: i,
                    start_pixel: w.start,
                    end_pixel: w.end,
                })
        })
        .collect()
}

/// The show flown along one branch (root to some frame) of a planned tree. Every frame on the
/// branch must be planned.
pub fn branch_show(
    tree: &FrameTree,
    plan: &crate::model::ContingencyPlan,
    branch: &[FrameId],
    limits: Limits,
    hold: f64,
) -> Option<Show> {
    let first = *branch.first()?;
    let node = tree.get(first).ok()?;
    let mut recorder = FlightRecorder::new(
        &node.frame,
        plan.get(first)?,
        node.tick,
        tree.step(),
        limits,
        hold,
    );
    for pair in branch.windows(2) {
        let (p, c) = (tree.get(pair[0]).ok()?, tree.get(pair[1]).ok()?);
        recorder.record_step(
            (&p.frame, plan.get(pair[0])?),
            (&c.frame, plan.get(pair[1])?),
            c.tick,
            &c.tracking,
        );
    }
    recorder.finish();
    Some(recorder.into_show())
}
