//! The agent index: every agent by cell of a uniform grid, rebuilt once
//! per step and shared by sensing, the methods, the contact pass and
//! metrics.

use crate::math::{Aabb, Pose, Real};

/// The agent index: agents sorted by the cell of a uniform grid (cells the
/// size of the sensing reach plus a body), rebuilt once per step. Agents
/// packed closely (at most [`DENSE_CELLS_PER_AGENT`] cells per agent) get a
/// dense table of every cell's start; otherwise only the occupied cells are
/// stored (a hash table from cell to its agents), so memory and rebuild
/// time are O(agents) whatever the area the agents are spread over. Ids ascend within a cell and a query visits
/// cells row by row: the order is deterministic.
#[derive(Clone, Debug)]
pub struct AgentIndex {
    cell: Real,
    /// Cell side in use, m (`cell`, doubled while the spread is absurd).
    h: Real,
    ox: Real,
    oy: Real,
    nx: u64,
    ny: u64,
    /// Each agent's cell key and id packed as `key << id_bits | id`
    /// (scratch; sorted in place, so the order is (cell, id)).
    keys: Vec<u64>,
    /// Agent ids sorted by (cell, id).
    items: Vec<u32>,
    tmp: Vec<u64>,
    hist: Vec<u32>,
    /// Open-addressed table keyed by cell key hash: each slot holds the
    /// cell's key and its span in `items` (one cache line holds several
    /// slots, so a lookup costs one miss, not three).
    table: Vec<Slot>,
    /// Dense layout, used instead of `table` when the box holds at most
    /// [`DENSE_CELLS_PER_AGENT`] cells per agent: where each cell's agents
    /// start in `items`, for every cell row by row (`nx·ny + 1` entries;
    /// empty when the table is in use). A row's span of cells is then one
    /// contiguous run of `items`, found with two reads.
    dense: Vec<u32>,
    /// Cells per agent up to which the dense layout is used
    /// ([`DENSE_CELLS_PER_AGENT`]; tests set 0 to force the table).
    dense_limit: u64,
}

/// A hash-table slot of [`AgentIndex`]: an occupied cell's key and the
/// span of its agents in `items` (`key == EMPTY_KEY`: a free slot).
#[derive(Clone, Copy, Debug)]
struct Slot {
    key: u64,
    start: u32,
    end: u32,
}

const EMPTY_KEY: u64 = u64::MAX;
const FREE: Slot = Slot {
    key: EMPTY_KEY,
    start: 0,
    end: 0,
};
/// Agent count up to which [`AgentIndex::near`] returns every agent.
pub const SMALL_INDEX: usize = 32;
/// Cells per agent up to which [`AgentIndex`] stores every cell densely
/// (at most this many `u32`s per agent) instead of hashing occupied cells.
pub const DENSE_CELLS_PER_AGENT: u64 = 16;
/// Radix digit width of the rebuild's sort, bits.
const DIGIT: u32 = 11;

impl AgentIndex {
    /// An empty index with cells of `cell` m (the sensing reach).
    pub fn new(cell: Real) -> Self {
        let cell = cell.max(1e-3);
        Self {
            cell,
            h: cell,
            ox: 0.0,
            oy: 0.0,
            nx: 1,
            ny: 1,
            keys: Vec::new(),
            items: Vec::new(),
            tmp: Vec::new(),
            hist: Vec::new(),
            table: Vec::new(),
            dense: Vec::new(),
            dense_limit: DENSE_CELLS_PER_AGENT,
        }
    }
    /// Cell side in use, m.
    pub fn cell_size(&self) -> Real {
        self.h
    }
    fn ix(&self, x: Real) -> u64 {
        // Truncation is the floor for the non-negative values it sees.
        let i = (x - self.ox) / self.h;
        if i >= 0.0 {
            (i as u64).min(self.nx - 1)
        } else {
            0
        }
    }
    fn iy(&self, y: Real) -> u64 {
        // Truncation is the floor for the non-negative values it sees.
        let i = (y - self.oy) / self.h;
        if i >= 0.0 {
            (i as u64).min(self.ny - 1)
        } else {
            0
        }
    }
    fn slot(&self, key: u64) -> usize {
        // Fibonacci hashing: the top bits of the product.
        let bits = self.table.len().trailing_zeros();
        (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - bits)) as usize
    }
    /// Rebuilds the index over `poses` (no allocation once the buffers have
    /// grown to the agent count).
    pub fn rebuild(&mut self, poses: &[Pose]) {
        let n = poses.len();
        let area = poses.iter().fold(Aabb::EMPTY, |b, p| b.include(p.p));
        let area = if n == 0 || !area.min.is_finite() || !area.max.is_finite() {
            Aabb::around(Default::default(), 1.0)
        } else {
            area.inflate(self.cell)
        };
        let (w, hgt) = (
            (area.max.x - area.min.x).max(self.cell),
            (area.max.y - area.min.y).max(self.cell),
        );
        self.h = self.cell;
        // Key and id are packed into one u64: the keys must fit in the bits
        // the ids leave.
        let id_bits = (64 - (n.max(2) as u64 - 1).leading_zeros()).max(1);
        let key_limit = 2f64.powi((64 - id_bits).min(60) as i32);
        while (w / self.h).ceil() * (hgt / self.h).ceil() > key_limit {
            self.h *= 2.0;
        }
        self.ox = area.min.x;
        self.oy = area.min.y;
        self.nx = ((w / self.h).ceil() as u64).max(1);
        self.ny = ((hgt / self.h).ceil() as u64).max(1);
        self.keys.clear();
        for (id, p) in poses.iter().enumerate() {
            let k = self.iy(p.p.y) * self.nx + self.ix(p.p.x);
            self.keys.push((k << id_bits) | id as u64);
        }
        // Sorted by the packed value, i.e. by (key, id): ids ascend within a
        // cell. Few agents: a comparison sort; many: an LSD radix sort over
        // the key's bits (the packed values are unique, so any correct sort
        // gives this one order).
        let bits = 64 - (self.nx * self.ny - 1).leading_zeros();
        if n <= 512 {
            self.keys.sort_unstable();
        } else {
            self.tmp.resize(n, 0);
            let mut shift = 0;
            while shift < bits {
                self.hist.clear();
                self.hist.resize((1 << DIGIT) + 1, 0);
                let digit = |k: u64| ((k >> (id_bits + shift)) & ((1 << DIGIT) - 1)) as usize;
                for &k in &self.keys {
                    self.hist[digit(k) + 1] += 1;
                }
                for d in 1..self.hist.len() {
                    self.hist[d] += self.hist[d - 1];
                }
                for &k in &self.keys {
                    let d = digit(k);
                    self.tmp[self.hist[d] as usize] = k;
                    self.hist[d] += 1;
                }
                std::mem::swap(&mut self.keys, &mut self.tmp);
                shift += DIGIT;
            }
        }
        // Agents in order, and the number of occupied cells.
        let id_mask = (1u64 << id_bits) - 1;
        self.items.clear();
        let mut occupied = 0;
        let mut last = EMPTY_KEY;
        for &packed in &self.keys {
            self.items.push((packed & id_mask) as u32);
            let k = packed >> id_bits;
            occupied += usize::from(k != last);
            last = k;
        }
        self.table.clear();
        self.dense.clear();
        let cells = self.nx * self.ny;
        if cells <= self.dense_limit * (n as u64).max(64) {
            // Every cell: an agent count per cell, then a running sum.
            self.dense.resize(cells as usize + 1, 0);
            for &packed in &self.keys {
                self.dense[(packed >> id_bits) as usize + 1] += 1;
            }
            for c in 1..self.dense.len() {
                self.dense[c] += self.dense[c - 1];
            }
            return;
        }
        // One slot per occupied cell: each run of equal keys in `keys`.
        let cap = (2 * occupied).next_power_of_two().max(8);
        self.table.resize(cap, FREE);
        let mut start = 0;
        while start < n {
            let k = self.keys[start] >> id_bits;
            let mut end = start + 1;
            while end < n && self.keys[end] >> id_bits == k {
                end += 1;
            }
            let mut s = self.slot(k);
            while self.table[s].key != EMPTY_KEY {
                s = (s + 1) & (cap - 1);
            }
            self.table[s] = Slot {
                key: k,
                start: start as u32,
                end: end as u32,
            };
            start = end;
        }
    }
    /// Whether the last rebuild used the dense layout.
    pub fn is_dense(&self) -> bool {
        !self.dense.is_empty()
    }
    /// The agents of the cell with key `key` (empty if none).
    fn cell_items(&self, key: u64) -> &[u32] {
        if self.table.is_empty() {
            return &[];
        }
        let mut s = self.slot(key);
        loop {
            let slot = self.table[s];
            if slot.key == key {
                return &self.items[slot.start as usize..slot.end as usize];
            }
            if slot.key == EMPTY_KEY {
                return &[];
            }
            s = (s + 1) & (self.table.len() - 1);
        }
    }
    /// Ids of agents whose centres lie in cells meeting `area` (cells row
    /// by row, ids ascending within a cell), into `out` (cleared first).
    ///
    /// With at most [`SMALL_INDEX`] agents it returns every agent (a
    /// superset, as cells are: callers test distances exactly, and no
    /// result depends on the order), which is cheaper than hashing cells.
    pub fn near(&self, area: Aabb, out: &mut Vec<u32>) {
        out.clear();
        if self.items.len() <= SMALL_INDEX {
            out.extend_from_slice(&self.items);
            return;
        }
        let (x0, x1) = (self.ix(area.min.x), self.ix(area.max.x));
        let (y0, y1) = (self.iy(area.min.y), self.iy(area.max.y));
        if !self.dense.is_empty() {
            for y in y0..=y1 {
                let row = (y * self.nx) as usize;
                let (a, b) = (
                    self.dense[row + x0 as usize] as usize,
                    self.dense[row + x1 as usize + 1] as usize,
                );
                // Cells hold a few agents: a loop beats a memcpy call.
                for &id in &self.items[a..b] {
                    out.push(id);
                }
            }
            return;
        }
        for y in y0..=y1 {
            for x in x0..=x1 {
                // Cells hold a few agents: a loop beats a memcpy call.
                for &id in self.cell_items(y * self.nx + x) {
                    out.push(id);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::v2;
    use crate::rng::Rng;

    /// Checks `near` against brute force on `poses`, in both layouts, and
    /// that both layouts return the same ids in the same order.
    fn check_index(poses: &[Pose], want_dense: bool, rng: &mut Rng) {
        let mut index = AgentIndex::new(0.14);
        index.rebuild(poses);
        assert_eq!(index.is_dense(), want_dense);
        let mut hashed = AgentIndex::new(0.14);
        hashed.dense_limit = 0;
        hashed.rebuild(poses);
        assert!(!hashed.is_dense());
        let (mut out, mut other) = (Vec::new(), Vec::new());
        let n = poses.len() as u64;
        for _ in 0..300 {
            let c = poses[(rng.next_u64() % n) as usize].p + v2(rng.range(-1.0, 1.0), 0.3);
            let area = Aabb::around(c, rng.range(0.0, 0.6));
            index.near(area, &mut out);
            hashed.near(area, &mut other);
            assert_eq!(out, other, "both layouts: the same ids in the same order");
            let mut want: Vec<u32> = (0..poses.len() as u32)
                .filter(|&j| area.contains(poses[j as usize].p))
                .collect();
            let mut got = out.clone();
            got.sort_unstable();
            got.dedup();
            assert_eq!(got.len(), out.len(), "no duplicates");
            want.retain(|j| got.binary_search(j).is_ok());
            let inside = (0..poses.len() as u32)
                .filter(|&j| area.contains(poses[j as usize].p))
                .count();
            assert_eq!(want.len(), inside, "every agent in the area is found");
            for &j in &got {
                assert!(
                    area.inflate(index.cell_size())
                        .contains(poses[j as usize].p)
                );
            }
        }
    }

    #[test]
    fn agent_index_finds_every_agent_in_an_area_and_only_near_ones() {
        let mut rng = Rng::new(3);
        // Clustered agents far apart: a sparse spread over ~1 km (the
        // hashed layout).
        let poses: Vec<Pose> = (0..3000)
            .map(|k| {
                let c = [(0.0, 0.0), (900.0, -400.0), (-300.0, 700.0)][k % 3];
                Pose::new(
                    v2(c.0 + rng.range(-5.0, 5.0), c.1 + rng.range(-5.0, 5.0)),
                    0.0,
                )
            })
            .collect();
        check_index(&poses, false, &mut rng);
        // Agents filling a 9 m square (the dense layout).
        let packed: Vec<Pose> = (0..3000)
            .map(|_| Pose::new(v2(rng.range(-4.5, 4.5), rng.range(-4.5, 4.5)), 0.0))
            .collect();
        check_index(&packed, true, &mut rng);
        let mut out = Vec::new();
        let mut index = AgentIndex::new(0.14);
        index.rebuild(&poses);
        // Few agents: every agent, whatever the area (a superset).
        let few = &poses[..SMALL_INDEX];
        let mut small = AgentIndex::new(0.14);
        small.rebuild(few);
        small.near(Aabb::around(few[0].p, 0.1), &mut out);
        out.sort_unstable();
        assert_eq!(out, (0..SMALL_INDEX as u32).collect::<Vec<_>>());
        // A fresh index over the same poses gives the same order.
        let mut again = AgentIndex::new(0.14);
        again.rebuild(&poses);
        let area = Aabb::around(poses[7].p, 0.5);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        index.near(area, &mut a);
        again.near(area, &mut b);
        assert_eq!(a, b);
    }
}
