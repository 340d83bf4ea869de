//! What an occupancy-grid map holds, for a user choosing a start and a goal
//! on it (`flockform map`) and for drawing start/goal pairs in its free
//! space: the shares of free, occupied and unknown cells, the free regions
//! (4-connected free cells) and each free cell's clearance.
//!
//! Clearance here is a chamfer distance (steps of 1 and √2 cells between
//! cell centres, at most 8 % longer than the Euclidean one) from a free
//! cell's centre to the nearest cell that is not free — or to the map's
//! edge — less half a cell: the distance to that cell's side. Route
//! planning keeps its own exact distance transform
//! ([`ClearanceGrid`](crate::guidance::ClearanceGrid)); this one only
//! suggests and describes.

use super::map::{OccupancyMap, UnknownCells};
use crate::math::{Aabb, Real, Vec2};
use std::collections::VecDeque;

/// Label of a cell that belongs to no free region.
pub const NO_REGION: u32 = u32::MAX;

/// A map's cells counted and its free space described ([`OccupancyMap::census`]).
#[derive(Clone, Debug, PartialEq)]
pub struct MapCensus {
    /// Known free cells.
    pub free: usize,
    /// Known occupied cells.
    pub occupied: usize,
    /// Unknown cells (counted whatever `unknown` says; they join the free
    /// regions only with [`UnknownCells::Free`]).
    pub unknown: usize,
    /// The free regions, largest first (ties: the one whose first cell
    /// comes first, row by row from the bottom).
    pub regions: Vec<FreeRegion>,
    /// Per cell (the map's layout: `y * width + x`), the index in
    /// `regions` of its region, or [`NO_REGION`].
    pub labels: Vec<u32>,
    /// Per cell, its clearance (m; 0 for a cell that is not free).
    pub clearance: Vec<f32>,
}

/// One free region of a map: 4-connected cells that are free.
#[derive(Clone, Debug, PartialEq)]
pub struct FreeRegion {
    /// Its cells.
    pub cells: usize,
    /// Its area, m².
    pub area_m2: Real,
    /// The world-axis box around its cells, m.
    pub bounds: Aabb,
    /// The centre of its cell of largest clearance (the first such cell), m.
    pub deepest: Vec2,
    /// That cell's clearance, m.
    pub clearance_m: Real,
}

impl OccupancyMap {
    /// Counts the cells and finds the free regions and clearances, unknown
    /// cells free or not as `unknown` says.
    pub fn census(&self, unknown: UnknownCells) -> MapCensus {
        let (w, h) = (self.width, self.height);
        let free_at = |i: usize| !self.blocked(i % w, i / w, unknown);
        let mut counts = [0usize; 3];
        for c in &self.cells {
            counts[*c as usize] += 1;
        }
        let clearance = chamfer_clearance(w, h, self.meta.resolution, &free_at);
        let mut labels = vec![NO_REGION; w * h];
        let mut found: Vec<(usize, Vec<usize>)> = Vec::new();
        let mut queue = VecDeque::new();
        for seed in 0..w * h {
            if labels[seed] != NO_REGION || !free_at(seed) {
                continue;
            }
            let tag = found.len() as u32;
            let mut members = Vec::new();
            labels[seed] = tag;
            queue.push_back(seed);
            while let Some(i) = queue.pop_front() {
                members.push(i);
                for j in neighbours4(i, w, h).into_iter().flatten() {
                    if labels[j] == NO_REGION && free_at(j) {
                        labels[j] = tag;
                        queue.push_back(j);
                    }
                }
            }
            found.push((seed, members));
        }
        // Largest first; equal sizes in scan order (`sort_by_key` is stable).
        found.sort_by_key(|f| std::cmp::Reverse(f.1.len()));
        let mut regions = Vec::with_capacity(found.len());
        for (k, (_, members)) in found.iter().enumerate() {
            for &i in members {
                labels[i] = k as u32;
            }
            regions.push(self.region_of(members, &clearance));
        }
        MapCensus {
            free: counts[0],
            occupied: counts[1],
            unknown: counts[2],
            regions,
            labels,
            clearance,
        }
    }

    fn region_of(&self, members: &[usize], clearance: &[f32]) -> FreeRegion {
        let w = self.width;
        let r = self.meta.resolution;
        let mut bounds: Option<Aabb> = None;
        let mut best = members[0];
        for &i in members {
            let (x, y) = (i % w, i / w);
            let lo = self.to_world(crate::math::v2(x as Real, y as Real) * r);
            let hi = self.to_world(crate::math::v2(x as Real + 1.0, y as Real + 1.0) * r);
            let b = Aabb::from_corners(lo.min(hi), lo.max(hi));
            bounds = Some(match bounds {
                Some(a) => a.include(b.min).include(b.max),
                None => b,
            });
            if clearance[i] > clearance[best] {
                best = i;
            }
        }
        FreeRegion {
            cells: members.len(),
            area_m2: members.len() as Real * r * r,
            bounds: bounds.expect("a region has a cell"),
            deepest: self.cell_center(best % w, best / w),
            clearance_m: clearance[best] as Real,
        }
    }

    /// Two far-apart points of free region `region` for a formation: the
    /// walk keeps to its cells of clearance at least `path_need` (m),
    /// split into 4-connected parts, and both ends have at least
    /// `end_need` (room for the whole formation). In the part with the
    /// most such end cells, a double breadth-first search: the end cell
    /// farthest from the part's first end cell, then the end cell
    /// farthest from that one. Returns them as world points with the walk
    /// between them (4-connected steps times the resolution, m); `None`
    /// when no cell of the region has `end_need`.
    pub fn far_pair(
        &self,
        census: &MapCensus,
        region: usize,
        path_need: Real,
        end_need: Real,
    ) -> Option<FarPair> {
        let (w, h) = (self.width, self.height);
        let need = Need::new(census, region, path_need, end_need);
        let (ok, end) = (|i| need.ok(i), |i| need.end(i));
        let first = need.richest_part(w, h)?;
        let mut scratch = vec![false; w * h];
        let a = farthest(first, w, h, &ok, &end, &mut scratch).last;
        scratch.fill(false);
        let walk = farthest(a, w, h, &ok, &end, &mut scratch);
        let b = walk.last;
        Some(FarPair {
            a: self.cell_center(a % w, a / w),
            b: self.cell_center(b % w, b / w),
            walk_m: walk.steps as Real * self.meta.resolution,
        })
    }
}

/// Where start/goal pairs may be drawn on a map for a formation
/// ([`OccupancyMap::pair_cells`], [`PairCells::draw`]): the cells with room
/// for the formation's whole layout (`end_need`) in the one 4-connected
/// part, at the route's clearance (`path_need`), that holds the most of them.
#[derive(Clone, Debug, PartialEq)]
pub struct PairCells {
    /// The candidate cells' centres, m, in scan order.
    pub cells: Vec<Vec2>,
}

impl OccupancyMap {
    /// The cells start/goal pairs are drawn from in free region `region`
    /// (see [`PairCells`]); empty when no cell has `end_need`.
    pub fn pair_cells(
        &self,
        census: &MapCensus,
        region: usize,
        path_need: Real,
        end_need: Real,
    ) -> PairCells {
        let (w, h) = (self.width, self.height);
        let need = Need::new(census, region, path_need, end_need);
        let (ok, end) = (|i| need.ok(i), |i| need.end(i));
        let Some(first) = need.richest_part(w, h) else {
            return PairCells { cells: Vec::new() };
        };
        // The chosen part's end cells: those a walk from its first reaches.
        let mut part = vec![false; w * h];
        farthest(first, w, h, &ok, &end, &mut part);
        let cells = (0..w * h)
            .filter(|&i| part[i] && end(i))
            .map(|i| self.cell_center(i % w, i / w))
            .collect();
        PairCells { cells }
    }
}

impl PairCells {
    /// A start and a goal drawn from `seed`: two candidate cells chosen
    /// uniformly, redrawn (up to 10,000 times) until they are at least
    /// `min_distance` m apart. `None` when no two cells are that far apart
    /// (or none were found in the tries).
    pub fn draw(&self, seed: u64, min_distance: Real) -> Option<(Vec2, Vec2)> {
        let n = self.cells.len() as u64;
        if n < 2 {
            return None;
        }
        let mut rng = crate::rng::Rng::stream(seed, 0x5041_4952_5321);
        for _ in 0..10_000 {
            let a = self.cells[(rng.next_u64() % n) as usize];
            let b = self.cells[(rng.next_u64() % n) as usize];
            if (a - b).length() >= min_distance {
                return Some((a, b));
            }
        }
        None
    }
}

/// Two far-apart points of a free region ([`OccupancyMap::far_pair`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FarPair {
    /// One end, m.
    pub a: Vec2,
    /// The other end, m.
    pub b: Vec2,
    /// The 4-connected walk between them through the cells kept, m.
    pub walk_m: Real,
}

/// Which cells a formation may walk (`ok`: of the region, with the
/// route's clearance) and start or end on (`end`: also with room for its
/// layout).
struct Need<'a> {
    census: &'a MapCensus,
    region: u32,
    path: Real,
    end: Real,
}

impl<'a> Need<'a> {
    fn new(census: &'a MapCensus, region: usize, path: Real, end: Real) -> Self {
        Need {
            census,
            region: region as u32,
            path,
            end,
        }
    }
    fn ok(&self, i: usize) -> bool {
        self.census.labels[i] == self.region && self.census.clearance[i] as Real >= self.path
    }
    fn end(&self, i: usize) -> bool {
        self.ok(i) && self.census.clearance[i] as Real >= self.end
    }
    /// The first end cell (in scan order) of the part with the most end
    /// cells, every part walked once; `None` without end cells.
    fn richest_part(&self, w: usize, h: usize) -> Option<usize> {
        let (ok, end) = (|i| self.ok(i), |i| self.end(i));
        let mut seen = vec![false; w * h];
        let mut best: Option<(usize, usize)> = None; // (first end cell, end cells)
        for s in 0..w * h {
            if seen[s] || !end(s) {
                continue;
            }
            let walk = farthest(s, w, h, &ok, &end, &mut seen);
            if best.is_none_or(|(_, n)| walk.ends > n) {
                best = Some((s, walk.ends));
            }
        }
        best.map(|(s, _)| s)
    }
}

/// What a breadth-first walk found ([`farthest`]).
struct Walk {
    /// The farthest end cell reached (the first at that distance).
    last: usize,
    /// Its distance, steps.
    steps: usize,
    /// How many end cells were reached.
    ends: usize,
}

/// Breadth-first from `s` over the cells `ok` accepts, marking `seen`,
/// looking for the cells `end` accepts.
fn farthest(
    s: usize,
    w: usize,
    h: usize,
    ok: &impl Fn(usize) -> bool,
    end: &impl Fn(usize) -> bool,
    seen: &mut [bool],
) -> Walk {
    let mut queue = VecDeque::from([(s, 0usize)]);
    seen[s] = true;
    let mut walk = Walk {
        last: s,
        steps: 0,
        ends: 0,
    };
    while let Some((i, d)) = queue.pop_front() {
        if end(i) {
            walk.ends += 1;
            if d > walk.steps {
                (walk.last, walk.steps) = (i, d);
            }
        }
        for j in neighbours4(i, w, h).into_iter().flatten() {
            if !seen[j] && ok(j) {
                seen[j] = true;
                queue.push_back((j, d + 1));
            }
        }
    }
    walk
}

/// The 4 neighbours of cell `i` on a `w` × `h` grid (`None` off the grid).
fn neighbours4(i: usize, w: usize, h: usize) -> [Option<usize>; 4] {
    let (x, y) = (i % w, i / w);
    [
        (x > 0).then(|| i - 1),
        (x + 1 < w).then(|| i + 1),
        (y > 0).then(|| i - w),
        (y + 1 < h).then(|| i + w),
    ]
}

/// Clearance of every cell (m): two chamfer passes over the grid, the
/// cells outside the map counting as blocked.
fn chamfer_clearance(w: usize, h: usize, res: Real, free_at: &impl Fn(usize) -> bool) -> Vec<f32> {
    const D: f32 = std::f32::consts::SQRT_2;
    // Distance in cells from each cell's centre to the nearest blocked
    // cell's centre; a cell on the edge is one step from the outside.
    let mut d: Vec<f32> = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            match free_at(i) {
                false => 0.0,
                true if x == 0 || y == 0 || x + 1 == w || y + 1 == h => 1.0,
                true => f32::INFINITY,
            }
        })
        .collect();
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let mut v = d[i];
            if x > 0 {
                v = v.min(d[i - 1] + 1.0);
            }
            if y > 0 {
                v = v.min(d[i - w] + 1.0);
                if x > 0 {
                    v = v.min(d[i - w - 1] + D);
                }
                if x + 1 < w {
                    v = v.min(d[i - w + 1] + D);
                }
            }
            d[i] = v;
        }
    }
    for y in (0..h).rev() {
        for x in (0..w).rev() {
            let i = y * w + x;
            let mut v = d[i];
            if x + 1 < w {
                v = v.min(d[i + 1] + 1.0);
            }
            if y + 1 < h {
                v = v.min(d[i + w] + 1.0);
                if x + 1 < w {
                    v = v.min(d[i + w + 1] + D);
                }
                if x > 0 {
                    v = v.min(d[i + w - 1] + D);
                }
            }
            d[i] = v;
        }
    }
    let r = res as f32;
    d.into_iter()
        .map(|c| if c > 0.0 { (c - 0.5) * r } else { 0.0 })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::map::{MapMeta, MapMode, OccupancyMap};
    use std::path::PathBuf;

    /// A map from rows of text, top row first: `#` occupied, `.` free,
    /// `?` unknown; 0.1 m cells, origin (0, 0).
    fn map(rows: &[&str]) -> OccupancyMap {
        let h = rows.len();
        let w = rows[0].len();
        let grey: Vec<u32> = rows
            .iter()
            .flat_map(|r| {
                r.chars().map(|c| match c {
                    '#' => 0,
                    '.' => 255,
                    _ => 128,
                })
            })
            .collect();
        let img = super::super::map::Image {
            width: w,
            height: h,
            maxval: 255,
            grey,
            alpha: None,
        };
        let meta = MapMeta {
            image: PathBuf::from("t.pgm"),
            resolution: 0.1,
            origin: [0.0, 0.0, 0.0],
            negate: false,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            mode: MapMode::Trinary,
        };
        OccupancyMap::from_image(std::path::Path::new("t.yaml"), meta, &img).unwrap()
    }

    #[test]
    fn census_counts_cells_and_orders_regions_by_size() {
        let m = map(&[
            "##########",
            "#....#...#",
            "#....#...#",
            "#....#?..#",
            "#....#...#",
            "##########",
        ]);
        let c = m.census(UnknownCells::Occupied);
        assert_eq!((c.free, c.occupied, c.unknown), (27, 32, 1));
        assert_eq!(c.regions.len(), 2);
        // The left room (16 cells) before the right one (12 less the unknown cell).
        assert_eq!(c.regions[0].cells, 16);
        assert_eq!(c.regions[1].cells, 11);
        assert!((c.regions[0].area_m2 - 0.16).abs() < 1e-12);
        let b = c.regions[0].bounds;
        assert!((b.min.x - 0.1).abs() < 1e-9 && (b.max.x - 0.5).abs() < 1e-9);
        assert!((b.min.y - 0.1).abs() < 1e-9 && (b.max.y - 0.5).abs() < 1e-9);
        // With unknown cells free, the right room has 12 cells.
        let f = m.census(UnknownCells::Free);
        assert_eq!(f.regions[0].cells, 16);
        assert_eq!(f.regions[1].cells, 12);
    }

    #[test]
    fn clearance_is_the_distance_to_the_nearest_blocked_side() {
        let m = map(&[
            "#######", "#.....#", "#.....#", "#.....#", "#.....#", "#.....#", "#######",
        ]);
        let c = m.census(UnknownCells::Occupied);
        let at = |x: usize, y: usize| c.clearance[y * m.width + x];
        // Next to a wall: half a cell; the centre of a 5 × 5 room: 2.5 cells.
        assert!((at(1, 3) - 0.05).abs() < 1e-6);
        assert!((at(3, 3) - 0.25).abs() < 1e-6);
        assert_eq!(at(0, 0), 0.0);
        let r = &c.regions[0];
        assert!((r.clearance_m - 0.25).abs() < 1e-6);
        assert!((r.deepest - crate::math::v2(0.35, 0.35)).length() < 1e-9);
    }

    #[test]
    fn far_pair_spans_the_part_that_has_the_clearance() {
        // A long corridor 3 cells wide and a small side room through a 1-cell door.
        let m = map(&[
            "###############",
            "#.............#",
            "#.............#",
            "#.............#",
            "#######.#######",
            "######...######",
            "###############",
        ]);
        let c = m.census(UnknownCells::Occupied);
        let p = m
            .far_pair(&c, 0, 0.15, 0.15)
            .expect("the corridor's middle row");
        // Only the corridor's middle row keeps 1.5 cells: its two ends.
        let (lo, hi) = (p.a.x.min(p.b.x), p.a.x.max(p.b.x));
        assert!(
            (lo - 0.25).abs() < 1e-9 && (hi - 1.25).abs() < 1e-9,
            "{p:?}"
        );
        assert!((p.a.y - 0.45).abs() < 1e-9 && (p.b.y - 0.45).abs() < 1e-9);
        assert!((p.walk_m - 1.0).abs() < 1e-9);
        assert!(m.far_pair(&c, 0, 1.0, 1.0).is_none());
        // Ends that need more than the walk: only cells 2 from every side
        // (none in a corridor 3 wide), so none.
        assert!(m.far_pair(&c, 0, 0.05, 0.2).is_none());
        // A walk along the wall's side, ends in the corridor's middle row.
        let q = m.far_pair(&c, 0, 0.05, 0.15).unwrap();
        assert!((q.walk_m - 1.0).abs() < 1e-9, "{q:?}");
    }

    #[test]
    fn pairs_are_drawn_from_the_seed_in_the_part_with_room_and_far_enough_apart() {
        // Two rooms 6 × 6 cells joined by a corridor 2 cells wide, and a
        // third room of the same size cut off by a wall.
        let m = map(&[
            "##########################",
            "#......#########......#..#",
            "#......#########......#..#",
            "#.....................#..#",
            "#.....................#..#",
            "#......#########......#..#",
            "#......#########......#..#",
            "##########################",
        ]);
        let c = m.census(UnknownCells::Occupied);
        let cells = m.pair_cells(&c, 0, 0.05, 0.24);
        // Room centres only: 2 × 2 cells in each of the two joined rooms.
        assert_eq!(cells.cells.len(), 8, "{:?}", cells.cells);
        assert!(
            cells
                .cells
                .iter()
                .all(|p| p.x < 2.3 && p.y > 0.2 && p.y < 0.6)
        );
        let none = m.pair_cells(&c, 0, 0.05, 0.5);
        assert!(none.cells.is_empty() && none.draw(1, 0.0).is_none());
        let wide = m.pair_cells(&c, 0, 0.05, 0.15);
        let (a, b) = wide.draw(7, 1.2).expect("cells in both rooms");
        assert!((a - b).length() >= 1.2);
        assert_eq!(
            wide.draw(7, 1.2),
            Some((a, b)),
            "the same seed, the same pair"
        );
        assert!((1..20).any(|s| wide.draw(s, 1.2) != Some((a, b))));
        assert_eq!(wide.draw(3, 100.0), None);
    }
}
