//! What the step loop and the methods share about where the agents are and
//! how per-agent work is walked: the step's [`AgentIndex`], every agent's
//! body ([`Bodies`]), a group's neighbours in the index
//! ([`group_neighbours`]), the one chunked per-agent loop
//! ([`for_each_agent`]: fixed chunks with reused scratch, parallel or in
//! order with the same results) and [`Scratch`], the marker for buffers
//! inside state-holding types.

mod index;

pub use index::{AgentIndex, DENSE_CELLS_PER_AGENT, SMALL_INDEX};

use crate::geometry::Ellipse;
use crate::math::{Aabb, Pose, Real};
use crate::robot::RobotParams;
use rayon::iter::ParallelIterator;

/// Every agent's body, from its group's robot (groups may differ).
#[derive(Clone, Copy)]
pub struct Bodies<'a> {
    /// Robot parameters by group.
    pub robots: &'a [RobotParams],
    /// Group of each agent, by id.
    pub group_of: &'a [u32],
    /// Largest body reach of any robot, m.
    pub reach: Real,
}

impl Bodies<'_> {
    /// Body of agent `j` at `pose`.
    #[inline]
    pub fn body(&self, j: usize, pose: &Pose) -> Ellipse {
        self.robots[self.group_of[j] as usize].body(pose)
    }
}

/// Local indices (ascending) of the agents of a group of `len` agents whose
/// first global id is `first`, found by `index` in cells meeting `area`,
/// without `except` (a local index; `usize::MAX` for none), into `out`.
/// Ascending order makes sums over the neighbours independent of the
/// index's cell layout (and so of where other groups' agents are).
pub fn group_neighbours(
    index: &AgentIndex,
    area: Aabb,
    first: usize,
    len: usize,
    except: usize,
    out: &mut Vec<u32>,
) {
    index.near(area, out);
    out.retain_mut(|j| {
        let local = (*j as usize).wrapping_sub(first);
        *j = local as u32;
        local < len && local != except
    });
    out.sort_unstable();
}

/// Scratch buffers inside state-holding types (a method's neighbour
/// lists, ray-cast candidates): not state. A clone is empty, any two
/// compare equal, and `Debug` prints none of the contents, so a
/// [`SimState`](crate::sim::SimState) clones and compares only what the
/// run depends on.
#[derive(Default)]
pub struct Scratch<T>(pub T);

impl<T: Default> Clone for Scratch<T> {
    fn clone(&self) -> Self {
        Self(T::default())
    }
}
impl<T> PartialEq for Scratch<T> {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}
impl<T> std::fmt::Debug for Scratch<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Scratch")
    }
}
impl<T> std::ops::Deref for Scratch<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}
impl<T> std::ops::DerefMut for Scratch<T> {
    fn deref_mut(&mut self) -> &mut T {
        &mut self.0
    }
}

/// Agents per work unit of a chunked per-agent pass ([`for_each_agent`]).
pub const AGENT_CHUNK: usize = 64;

/// Per-agent slots walked together, agent by agent: one `&mut [T]`, or a
/// pair of `Lanes` (nest pairs for more: `((a, b), c)`), all of one length.
pub trait Lanes: Send + Sized {
    /// One agent's slots (`&mut T`, or a pair of the parts' items).
    type Item;
    /// The slots, agent by agent.
    type Iter: Iterator<Item = Self::Item>;
    /// Number of agents.
    fn agents(&self) -> usize;
    /// The first `mid` agents' slots and the rest.
    fn split_agents(self, mid: usize) -> (Self, Self);
    /// The slots, agent by agent.
    fn into_slots(self) -> Self::Iter;
}

impl<'a, T: Send> Lanes for &'a mut [T] {
    type Item = &'a mut T;
    type Iter = std::slice::IterMut<'a, T>;
    #[inline]
    fn agents(&self) -> usize {
        self.len()
    }
    #[inline]
    fn split_agents(self, mid: usize) -> (Self, Self) {
        self.split_at_mut(mid)
    }
    #[inline]
    fn into_slots(self) -> Self::Iter {
        self.iter_mut()
    }
}

impl<A: Lanes, B: Lanes> Lanes for (A, B) {
    type Item = (A::Item, B::Item);
    type Iter = std::iter::Zip<A::Iter, B::Iter>;
    #[inline]
    fn agents(&self) -> usize {
        debug_assert_eq!(self.0.agents(), self.1.agents());
        self.0.agents()
    }
    #[inline]
    fn split_agents(self, mid: usize) -> (Self, Self) {
        let (a0, a1) = self.0.split_agents(mid);
        let (b0, b1) = self.1.split_agents(mid);
        ((a0, b0), (a1, b1))
    }
    #[inline]
    fn into_slots(self) -> Self::Iter {
        self.0.into_slots().zip(self.1.into_slots())
    }
}

/// Calls `f(i, slots, scratch)` for every agent `i` of `lanes` (its slots
/// in each of them), in fixed chunks of [`AGENT_CHUNK`] agents, each chunk
/// with its own scratch from `scratch` (grown when needed, reused across
/// steps: no allocation once warm), in parallel (rayon) when `parallel`
/// and there is more than one chunk, otherwise in order with `scratch[0]`.
/// Returns how many scratch entries this call used (the first ones): the
/// chunks' own outputs left in their scratch are read from those, in
/// chunk order.
///
/// `f` must write only its own agent's slots (and its scratch) and must
/// not let scratch contents carry from one agent to the next into its
/// result; then the results do not depend on the thread count or on
/// `parallel`.
pub fn for_each_agent<L: Lanes, S: Send + Default>(
    lanes: L,
    scratch: &mut Vec<S>,
    parallel: bool,
    f: impl Fn(usize, L::Item, &mut S) + Sync,
) -> usize {
    let n = lanes.agents();
    if parallel && n > AGENT_CHUNK {
        let chunks = n.div_ceil(AGENT_CHUNK);
        if scratch.len() < chunks {
            scratch.resize_with(chunks, S::default);
        }
        // Halves at chunk boundaries, as rayon's adaptive splitting asks
        // for them; each piece then walks its chunks in order.
        rayon::iter::split((0, lanes, &mut scratch[..chunks]), |(first, lanes, s)| {
            if s.len() < 2 {
                return ((first, lanes, s), None);
            }
            let mid = s.len() / 2;
            let (la, lb) = lanes.split_agents(mid * AGENT_CHUNK);
            let (sa, sb) = s.split_at_mut(mid);
            ((first, la, sa), Some((first + mid * AGENT_CHUNK, lb, sb)))
        })
        .for_each(|(mut first, mut lanes, s)| {
            for s in s {
                let take = AGENT_CHUNK.min(lanes.agents());
                let (chunk, rest) = lanes.split_agents(take);
                run_chunk(first, chunk, s, &f);
                (first, lanes) = (first + take, rest);
            }
        });
        chunks
    } else {
        if scratch.is_empty() {
            scratch.push(S::default());
        }
        run_chunk(0, lanes, &mut scratch[0], &f);
        1
    }
}

/// `f` for each agent of `lanes`, whose first agent is `first`, in order.
#[inline]
fn run_chunk<L: Lanes, S>(first: usize, lanes: L, s: &mut S, f: &impl Fn(usize, L::Item, &mut S)) {
    for (k, x) in lanes.into_slots().enumerate() {
        f(first + k, x, s);
    }
}
