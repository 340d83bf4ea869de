//! What the step loop and the methods share about where the agents are and
//! how per-agent work is walked: the step's [`AgentIndex`], every agent's
//! body ([`Bodies`]), a group's neighbours in the index
//! ([`group_neighbours`]), the methods' chunked per-agent loop
//! ([`for_each_agent`]: fixed chunks with reused scratch, parallel or in
//! order with the same results) and [`Scratch`], the marker for buffers
//! inside state-holding types.

mod index;

pub use index::{AgentIndex, DENSE_CELLS_PER_AGENT, SMALL_INDEX};

use crate::geometry::Ellipse;
use crate::math::{Aabb, Pose, Real};
use crate::robot::RobotParams;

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

/// Calls `f(i, &mut out[i], scratch)` for every agent `i` of `out`, in
/// fixed chunks of [`AGENT_CHUNK`] agents, each chunk with its own scratch
/// from `scratch` (grown when needed, reused across steps: no allocation
/// once warm), in parallel (rayon) when `parallel`. `f` must write only
/// its own slot and must not let scratch contents carry from one agent to
/// the next into its result; then the results do not depend on the thread
/// count or on `parallel`.
pub fn for_each_agent<T: Send, S: Send + Default>(
    out: &mut [T],
    scratch: &mut Vec<S>,
    parallel: bool,
    f: impl Fn(usize, &mut T, &mut S) + Sync,
) {
    use rayon::prelude::*;
    if parallel && out.len() > AGENT_CHUNK {
        let chunks = out.len().div_ceil(AGENT_CHUNK);
        if scratch.len() < chunks {
            scratch.resize_with(chunks, S::default);
        }
        out.par_chunks_mut(AGENT_CHUNK)
            .zip(scratch[..chunks].par_iter_mut())
            .enumerate()
            .for_each(|(c, (o, s))| {
                for (k, x) in o.iter_mut().enumerate() {
                    f(c * AGENT_CHUNK + k, x, s);
                }
            });
    } else {
        if scratch.is_empty() {
            scratch.push(S::default());
        }
        let s = &mut scratch[0];
        for (i, x) in out.iter_mut().enumerate() {
            f(i, x, s);
        }
    }
}
