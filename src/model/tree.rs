use super::frame::Frame;
use thiserror::Error;

/// A `Copy` handle to a frame in a [`FrameTree`]. Handles of removed frames never alias new
/// ones (each slot carries a generation).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FrameId {
    index: u32,
    generation: u32,
}

impl FrameId {
    /// The arena slot, for secondary maps keyed by frame (such as [`super::ContingencyPlan`]).
    pub fn slot(self) -> usize {
        self.index as usize
    }

    /// The slot's generation when this handle was made.
    pub fn generation(self) -> u32 {
        self.generation
    }
}

impl std::fmt::Display for FrameId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "frame#{}.{}", self.index, self.generation)
    }
}

/// One single pixel trajectory specification ω of Ω between a parent frame and its child: the
/// drone showing pixel `start` of the parent must show pixel `end` of the child, moving along the
/// straight line between them at constant velocity, lit all the way (pixel trajectory tracking).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub struct TrackedPixel {
    /// Index of `p_start[ω]` in the parent frame.
    pub start: u32,
    /// Index of `p_end[ω]` in the child frame.
    pub end: u32,
}

/// The decision variable `x` of a decision frame: the options a player may still choose, the
/// default one taken when the player chooses none (`nil`), and the choice once made.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DecisionVariable {
    /// Labels of the options `dom(x) \ {nil}`, in the order of the frame's children.
    pub options: Vec<String>,
    /// Index of the default option.
    pub default: usize,
    /// The player's choice, `None` while `x = nil`.
    pub chosen: Option<usize>,
}

impl DecisionVariable {
    /// A fresh (undecided) variable over `options` with the given default.
    pub fn new(options: Vec<String>, default: usize) -> DecisionVariable {
        DecisionVariable {
            options,
            default,
            chosen: None,
        }
    }

    /// The option that will be executed: the chosen one, else the default.
    pub fn effective(&self) -> usize {
        self.chosen.unwrap_or(self.default)
    }
}

/// Why a frame-tree edit was refused.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum TreeError {
    /// The handle names a frame that is no longer (or never was) in the tree.
    #[error("{0} is not in the frame tree")]
    UnknownFrame(FrameId),
    /// A non-decision frame can have only one child.
    #[error("{0} already has a child and is not a decision frame")]
    NotADecisionFrame(FrameId),
    /// A tracking specification names a pixel index outside its frame.
    #[error("tracked pixel {which} index {index} is outside a frame of {len} pixels")]
    TrackedPixelOutOfRange {
        /// `"start"` or `"end"`.
        which: &'static str,
        /// The offending index.
        index: u32,
        /// Number of pixels in that frame.
        len: usize,
    },
    /// Two specifications share a start or an end pixel.
    #[error("two tracking specifications share {which} pixel {index}")]
    TrackedPixelRepeated {
        /// `"start"` or `"end"`.
        which: &'static str,
        /// The repeated index.
        index: u32,
    },
    /// A decision variable must have one option per child and a default among them.
    #[error(
        "decision at {frame} has {options} options and default {default} for {children} children"
    )]
    BadDecision {
        /// The decision frame.
        frame: FrameId,
        /// Number of options.
        options: usize,
        /// Default option index.
        default: usize,
        /// Number of children.
        children: usize,
    },
    /// An option index past the decision's options.
    #[error("option {option} is not one of the {options} options at {frame}")]
    NoSuchOption {
        /// The decision frame.
        frame: FrameId,
        /// The requested option.
        option: usize,
        /// Number of options.
        options: usize,
    },
}

/// A node of the frame tree: the frame, its designated time, and its links.
#[derive(Clone, Debug)]
pub struct FrameNode {
    /// The pixels to render.
    pub frame: Frame,
    /// Tick index `k`; the frame is rendered at `t_k = k × step`.
    pub tick: u64,
    /// The pixel trajectory tracking specification Ω from the parent to this frame.
    pub tracking: Vec<TrackedPixel>,
    /// The decision variable if this is a decision frame.
    pub decision: Option<DecisionVariable>,
    parent: Option<FrameId>,
    children: Vec<FrameId>,
}

impl FrameNode {
    /// The parent frame, `None` at the root.
    pub fn parent(&self) -> Option<FrameId> {
        self.parent
    }

    /// The child frames; at a decision frame `children()[o] = next(f, o)`.
    pub fn children(&self) -> &[FrameId] {
        &self.children
    }

    /// Whether this frame has no children (a terminal frame).
    pub fn is_terminal(&self) -> bool {
        self.children.is_empty()
    }
}

#[derive(Clone, Debug)]
struct Slot {
    generation: u32,
    node: Option<FrameNode>,
}

/// The frame tree `T = (F, f_root, child, next)`, stored as an arena with `Copy` handles.
/// Frames are added below leaves as the game simulates ahead, and removed when the controller
/// advances the root or prunes the branches a decision ruled out.
#[derive(Clone, Debug)]
pub struct FrameTree {
    slots: Vec<Slot>,
    free: Vec<u32>,
    root: FrameId,
    step: f64,
    len: usize,
}

impl FrameTree {
    /// A tree holding only its root frame, shown at tick `tick`; `step` is `T_step` in seconds.
    pub fn new(root: Frame, tick: u64, step: f64) -> FrameTree {
        let mut tree = FrameTree {
            slots: Vec::new(),
            free: Vec::new(),
            root: FrameId {
                index: 0,
                generation: 0,
            },
            step,
            len: 0,
        };
        tree.root = tree.alloc(FrameNode {
            frame: root,
            tick,
            tracking: Vec::new(),
            decision: None,
            parent: None,
            children: Vec::new(),
        });
        tree
    }

    fn alloc(&mut self, node: FrameNode) -> FrameId {
        self.len += 1;
        if let Some(index) = self.free.pop() {
            let slot = &mut self.slots[index as usize];
            slot.node = Some(node);
            FrameId {
                index,
                generation: slot.generation,
            }
        } else {
            self.slots.push(Slot {
                generation: 0,
                node: Some(node),
            });
            FrameId {
                index: self.slots.len() as u32 - 1,
                generation: 0,
            }
        }
    }

    /// Seconds per tick, `T_step`.
    pub fn step(&self) -> f64 {
        self.step
    }

    /// The root frame `f_root`.
    pub fn root(&self) -> FrameId {
        self.root
    }

    /// Number of frames in the tree.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the tree is empty (never: it always has a root).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Whether `id` names a frame of this tree.
    pub fn contains(&self, id: FrameId) -> bool {
        self.slots
            .get(id.slot())
            .is_some_and(|s| s.generation == id.generation && s.node.is_some())
    }

    /// The node behind `id`.
    pub fn get(&self, id: FrameId) -> Result<&FrameNode, TreeError> {
        self.slots
            .get(id.slot())
            .filter(|s| s.generation == id.generation)
            .and_then(|s| s.node.as_ref())
            .ok_or(TreeError::UnknownFrame(id))
    }

    fn get_mut(&mut self, id: FrameId) -> Result<&mut FrameNode, TreeError> {
        self.slots
            .get_mut(id.slot())
            .filter(|s| s.generation == id.generation)
            .and_then(|s| s.node.as_mut())
            .ok_or(TreeError::UnknownFrame(id))
    }

    /// The node behind `id`; panics on a stale handle (use where the handle came from this tree
    /// a moment ago).
    pub fn node(&self, id: FrameId) -> &FrameNode {
        self.get(id).expect("frame handle from this tree")
    }

    /// Designated time `t` of a frame in seconds.
    pub fn time(&self, id: FrameId) -> f64 {
        self.node(id).tick as f64 * self.step
    }

    /// Adds `frame` as a new child of `parent`, one tick later, with the tracking specification Ω
    /// from `parent` to it. A parent may get several children only if it is (or will be made,
    /// by [`FrameTree::set_decision`]) a decision frame.
    pub fn add_child(
        &mut self,
        parent: FrameId,
        frame: Frame,
        tracking: Vec<TrackedPixel>,
    ) -> Result<FrameId, TreeError> {
        let parent_node = self.get(parent)?;
        validate_tracking(&tracking, parent_node.frame.len(), frame.len())?;
        let tick = parent_node.tick + 1;
        let id = self.alloc(FrameNode {
            frame,
            tick,
            tracking,
            decision: None,
            parent: Some(parent),
            children: Vec::new(),
        });
        self.get_mut(parent)?.children.push(id);
        Ok(id)
    }

    /// Makes `frame` a decision frame with `variable`; it must have one child per option.
    pub fn set_decision(
        &mut self,
        frame: FrameId,
        variable: DecisionVariable,
    ) -> Result<(), TreeError> {
        let node = self.get_mut(frame)?;
        if variable.options.len() != node.children.len() || variable.default >= node.children.len()
        {
            return Err(TreeError::BadDecision {
                frame,
                options: variable.options.len(),
                default: variable.default,
                children: node.children.len(),
            });
        }
        node.decision = Some(variable);
        Ok(())
    }

    /// `next(f, o)`: the child shown after `frame` if option `option` is taken. At a frame that
    /// is not a decision frame the single child is returned whatever the option.
    pub fn next(&self, frame: FrameId, option: usize) -> Option<FrameId> {
        let node = self.get(frame).ok()?;
        match &node.decision {
            Some(_) => node.children.get(option).copied(),
            None => node.children.first().copied(),
        }
    }

    /// The child the controller will execute next: the chosen option, else the default.
    pub fn next_effective(&self, frame: FrameId) -> Option<FrameId> {
        let node = self.get(frame).ok()?;
        let option = node.decision.as_ref().map_or(0, |d| d.effective());
        self.next(frame, option)
    }

    /// Records the player's choice at a decision frame and removes the subtrees inconsistent with
    /// it (Algorithm 1, lines 12–13). Returns the removed frames.
    pub fn decide(&mut self, frame: FrameId, option: usize) -> Result<Vec<FrameId>, TreeError> {
        let node = self.get_mut(frame)?;
        let options = node.children.len();
        let Some(decision) = node.decision.as_mut() else {
            return Err(TreeError::NoSuchOption {
                frame,
                option,
                options: 1,
            });
        };
        if option >= options {
            return Err(TreeError::NoSuchOption {
                frame,
                option,
                options,
            });
        }
        decision.chosen = Some(option);
        let losers: Vec<FrameId> = node
            .children
            .iter()
            .enumerate()
            .filter(|&(o, _)| o != option)
            .map(|(_, &c)| c)
            .collect();
        // The decision stays so `next(f, option)` keeps its meaning: losers become holes.
        let mut removed = Vec::new();
        for loser in losers {
            removed.extend(self.remove_subtree(loser));
        }
        Ok(removed)
    }

    /// Removes `id` and all its descendants, unlinking it from its parent. Returns the removed
    /// frames (descendants first). Removing the root is refused (returns nothing).
    pub fn remove_subtree(&mut self, id: FrameId) -> Vec<FrameId> {
        if !self.contains(id) || id == self.root {
            return Vec::new();
        }
        if let Some(parent) = self.node(id).parent {
            let p = self.get_mut(parent).expect("parent in tree");
            // Keep option indices stable at decision frames: drop the link only elsewhere.
            if p.decision.is_none() {
                p.children.retain(|&c| c != id);
            }
        }
        let mut removed = Vec::new();
        let mut stack = vec![id];
        while let Some(f) = stack.pop() {
            stack.extend(
                self.node(f)
                    .children
                    .iter()
                    .copied()
                    .filter(|&c| self.contains(c)),
            );
            removed.push(f);
        }
        for &f in &removed {
            let slot = &mut self.slots[f.slot()];
            slot.node = None;
            slot.generation = slot.generation.wrapping_add(1);
            self.free.push(f.index);
            self.len -= 1;
        }
        removed
    }

    /// Makes `child` (a child of the root) the new root, removing the old root and every other
    /// subtree (Algorithm 1, lines 10–11). Returns the removed frames.
    pub fn advance_root(&mut self, child: FrameId) -> Result<Vec<FrameId>, TreeError> {
        let old = self.root;
        if self.get(child)?.parent != Some(old) {
            return Err(TreeError::UnknownFrame(child));
        }
        let siblings: Vec<FrameId> = self
            .node(old)
            .children
            .iter()
            .copied()
            .filter(|&c| c != child && self.contains(c))
            .collect();
        let mut removed = Vec::new();
        for s in siblings {
            removed.extend(self.remove_subtree(s));
        }
        self.get_mut(child)?.parent = None;
        let slot = &mut self.slots[old.slot()];
        slot.node = None;
        slot.generation = slot.generation.wrapping_add(1);
        self.free.push(old.index);
        self.len -= 1;
        removed.push(old);
        self.root = child;
        Ok(removed)
    }

    /// Inserts `count` copies of `frame` right below it, each one tick later and keeping every
    /// pixel on its drone; `frame`'s children (and decision) move below the last copy and their
    /// subtrees are shown `count` ticks later. This is how the show pauses on a frame while the
    /// planner catches up. Returns the copies, first to last.
    pub fn insert_hold_chain(
        &mut self,
        frame: FrameId,
        count: u32,
    ) -> Result<Vec<FrameId>, TreeError> {
        let node = self.get_mut(frame)?;
        let children = std::mem::take(&mut node.children);
        let decision = node.decision.take();
        let copy = node.frame.clone();
        let tick = node.tick;
        let mut stack = children.clone();
        while let Some(f) = stack.pop() {
            if let Ok(n) = self.get_mut(f) {
                n.tick += count as u64;
                stack.extend(n.children.iter().copied());
            }
        }
        let identity: Vec<TrackedPixel> = (0..copy.len() as u32)
            .map(|i| TrackedPixel { start: i, end: i })
            .collect();
        let mut chain = Vec::with_capacity(count as usize);
        let mut parent = frame;
        for k in 0..count {
            let id = self.alloc(FrameNode {
                frame: copy.clone(),
                tick: tick + k as u64 + 1,
                tracking: identity.clone(),
                decision: None,
                parent: Some(parent),
                children: Vec::new(),
            });
            self.get_mut(parent)?.children.push(id);
            chain.push(id);
            parent = id;
        }
        for &c in &children {
            if let Ok(n) = self.get_mut(c) {
                n.parent = Some(parent);
            }
        }
        let last = self.get_mut(parent)?;
        last.children = children;
        last.decision = decision;
        Ok(chain)
    }

    /// Live children of `id` (at a decision frame after [`FrameTree::decide`], only the kept one).
    pub fn live_children(&self, id: FrameId) -> impl Iterator<Item = FrameId> + '_ {
        self.node(id)
            .children
            .iter()
            .copied()
            .filter(|&c| self.contains(c))
    }

    /// All frames in depth-first pre-order from the root (parents before children).
    pub fn depth_first(&self) -> Vec<FrameId> {
        let mut order = Vec::with_capacity(self.len);
        let mut stack = vec![self.root];
        while let Some(f) = stack.pop() {
            order.push(f);
            let children: Vec<FrameId> = self.live_children(f).collect();
            stack.extend(children.into_iter().rev());
        }
        order
    }

    /// The terminal frames (leaves), in depth-first order.
    pub fn leaves(&self) -> Vec<FrameId> {
        self.depth_first()
            .into_iter()
            .filter(|&f| self.live_children(f).next().is_none())
            .collect()
    }

    /// The frames from the root down to `id`, inclusive.
    pub fn path_from_root(&self, id: FrameId) -> Vec<FrameId> {
        let mut path = vec![id];
        let mut cur = id;
        while let Some(p) = self.node(cur).parent {
            path.push(p);
            cur = p;
        }
        path.reverse();
        path
    }

    /// Every root-to-leaf branch, as the frames along it.
    pub fn branches(&self) -> Vec<Vec<FrameId>> {
        self.leaves()
            .into_iter()
            .map(|l| self.path_from_root(l))
            .collect()
    }

    /// Depth of the deepest leaf below the root (0 for a lone root).
    pub fn depth(&self) -> u64 {
        let root_tick = self.node(self.root).tick;
        self.leaves()
            .iter()
            .map(|&l| self.node(l).tick - root_tick)
            .max()
            .unwrap_or(0)
    }

    /// The branch taken from the root if every decision takes the options in `choices` in turn
    /// (decision frames past the list take their chosen or default option).
    pub fn branch_with_choices(&self, choices: &[usize]) -> Vec<FrameId> {
        let mut path = vec![self.root];
        let mut cur = self.root;
        let mut taken = 0;
        loop {
            let node = self.node(cur);
            let option = match &node.decision {
                Some(d) => {
                    let o = d
                        .chosen
                        .or_else(|| choices.get(taken).copied())
                        .unwrap_or(d.default);
                    taken += 1;
                    o
                }
                None => 0,
            };
            match self.next(cur, option).filter(|&c| self.contains(c)) {
                Some(next) => {
                    path.push(next);
                    cur = next;
                }
                None => return path,
            }
        }
    }
}

fn validate_tracking(
    tracking: &[TrackedPixel],
    parent_len: usize,
    child_len: usize,
) -> Result<(), TreeError> {
    let mut starts = rustc_hash::FxHashSet::default();
    let mut ends = rustc_hash::FxHashSet::default();
    for w in tracking {
        if w.start as usize >= parent_len {
            return Err(TreeError::TrackedPixelOutOfRange {
                which: "start",
                index: w.start,
                len: parent_len,
            });
        }
        if w.end as usize >= child_len {
            return Err(TreeError::TrackedPixelOutOfRange {
                which: "end",
                index: w.end,
                len: child_len,
            });
        }
        if !starts.insert(w.start) {
            return Err(TreeError::TrackedPixelRepeated {
                which: "start",
                index: w.start,
            });
        }
        if !ends.insert(w.end) {
            return Err(TreeError::TrackedPixelRepeated {
                which: "end",
                index: w.end,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree_with_decision() -> (FrameTree, FrameId, FrameId, FrameId) {
        let mut t = FrameTree::new(Frame::empty(), 0, 0.1);
        let root = t.root();
        let a = t.add_child(root, Frame::empty(), vec![]).unwrap();
        let b = t.add_child(root, Frame::empty(), vec![]).unwrap();
        t.set_decision(
            root,
            DecisionVariable::new(vec!["wait".into(), "fire".into()], 0),
        )
        .unwrap();
        (t, root, a, b)
    }

    #[test]
    fn next_follows_options_and_default() {
        let (t, root, a, b) = tree_with_decision();
        assert_eq!(t.next(root, 0), Some(a));
        assert_eq!(t.next(root, 1), Some(b));
        assert_eq!(t.next_effective(root), Some(a));
        assert_eq!(t.node(a).tick, 1);
    }

    #[test]
    fn decide_prunes_the_other_subtrees_and_ids_do_not_alias() {
        let (mut t, root, a, b) = tree_with_decision();
        let c = t.add_child(a, Frame::empty(), vec![]).unwrap();
        let removed = t.decide(root, 1).unwrap();
        assert_eq!(removed, vec![a, c]);
        assert!(!t.contains(a) && !t.contains(c));
        assert_eq!(t.next_effective(root), Some(b));
        let fresh = t.add_child(b, Frame::empty(), vec![]).unwrap();
        assert_ne!(fresh, a);
        assert_eq!(t.len(), 3);
    }

    #[test]
    fn advance_root_drops_siblings() {
        let (mut t, _root, a, b) = tree_with_decision();
        t.add_child(b, Frame::empty(), vec![]).unwrap();
        t.advance_root(a).unwrap();
        assert_eq!(t.root(), a);
        assert_eq!(t.len(), 1);
    }

    #[test]
    fn hold_chain_delays_the_subtree() {
        let (mut t, root, a, b) = tree_with_decision();
        let c = t.add_child(a, Frame::empty(), vec![]).unwrap();
        let chain = t.insert_hold_chain(root, 3).unwrap();
        assert_eq!(chain.len(), 3);
        assert_eq!(t.node(root).children(), &[chain[0]]);
        assert_eq!(t.next(chain[2], 1), Some(b));
        assert_eq!(t.node(a).tick, 4);
        assert_eq!(t.node(c).tick, 5);
        assert_eq!(t.node(a).parent(), Some(chain[2]));
    }

    #[test]
    fn single_child_rule_and_tracking_are_checked() {
        let mut t = FrameTree::new(Frame::empty(), 0, 0.1);
        let root = t.root();
        let bad = t.add_child(
            root,
            Frame::empty(),
            vec![TrackedPixel { start: 0, end: 0 }],
        );
        assert!(matches!(bad, Err(TreeError::TrackedPixelOutOfRange { .. })));
    }
}
