//! The static world: obstacles inside a rectangular boundary, and a uniform
//! grid over them so a ray cast only tests obstacles near the ray.
//!
//! Scenario obstacles (polygons, thick walls, circles, rectangles) are all
//! lowered to two primitives at build time: solid polygons and solid discs.
//! A thick wall becomes one rectangle per segment plus a disc at each joint
//! (round joins, so bends leave no notch). The world knows nothing about the
//! formations that move through it; several groups can share one world.

pub mod census;
mod grid;
pub mod map;
#[cfg(test)]
mod tests;

pub use grid::Grid;

use crate::geometry::{
    Circle, EPS, Ellipse, Polygon, Segment, distance_circle, distance_segment,
    ellipse_overlaps_circle, ellipse_overlaps_segment, point_in_polygon, ray_circle, ray_segment,
};
use crate::math::{Aabb, Real, Vec2, normalize_or, perp, v2};

/// An obstacle as a scenario describes it (m, rad).
#[derive(Clone, Debug, PartialEq)]
pub enum Obstacle {
    /// A solid polygon (vertices in order, ≥ 3).
    Polygon(Vec<Vec2>),
    /// A wall: a polyline (≥ 2 points) with a thickness (> 0), centred on the line.
    Wall { points: Vec<Vec2>, thickness: Real },
    /// A solid disc.
    Circle { center: Vec2, radius: Real },
    /// A solid rectangle: centre, full size and rotation of its x side.
    Rectangle {
        center: Vec2,
        size: Vec2,
        angle: Real,
    },
}

/// Index of a primitive in the world: an edge, a disc, or a polygon's
/// interior (binned over its bounding box, for containment tests far from
/// its edges).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Prim {
    Edge(u32),
    Disc(u32),
    Poly(u32),
}

/// The static world (immutable once built; share it by reference between
/// groups and threads).
#[derive(Clone, Debug)]
pub struct World {
    bounds: Aabb,
    polygons: Vec<Polygon>,
    /// Bounding box of each polygon.
    poly_boxes: Vec<Aabb>,
    circles: Vec<Circle>,
    /// Every polygon edge and the boundary's four sides, flat.
    edges: Vec<Segment>,
    grid: Grid,
    /// Grid cell → primitives, as a CSR list.
    cell_start: Vec<u32>,
    cell_items: Vec<Prim>,
    /// One bit per cell: the cell is wholly inside a polygon (none of that
    /// polygon's edges passes through it).
    solid: Vec<u64>,
    /// Per cell, the Chebyshev distance in cells to the nearest cell that
    /// holds an edge or a disc (the boundary's sides are binned, so there
    /// is always one): the distance search starts at that ring.
    empty_rings: Vec<u32>,
    /// Coarser bins of the same edges and discs (level l + 1 has cells of
    /// 2^(l+1) × 2^(l+1) base cells), for distance searches far from
    /// everything: a search starts on the level where its first non-empty
    /// ring is about two to four cells out, so it visits a bounded number of
    /// cells whatever the distance.
    levels: Vec<Level>,
    /// How many of the first polygons are an occupancy grid's merged cells
    /// (drawn without outlines, so a map looks like its grid).
    grid_polygons: usize,
    /// The map file the world was built from (drawing checks it is unchanged).
    map: Option<map::MapStamp>,
}

/// One coarse level of the grid's edge and disc bins (no `Poly` entries:
/// the distance search does not need them).
#[derive(Clone, Debug)]
struct Level {
    nx: usize,
    ny: usize,
    /// Cell → primitives (each once per cell), as a CSR list.
    start: Vec<u32>,
    items: Vec<Prim>,
    /// Per cell, the Chebyshev distance in cells to the nearest cell that
    /// holds a primitive.
    rings: Vec<u32>,
}

impl Level {
    /// The level above a grid of `nx` × `ny` cells binned as `start` /
    /// `items`: cells of 2 × 2 of its cells holding the union of their
    /// edges and discs.
    fn above(nx: usize, ny: usize, start: &[u32], items: &[Prim]) -> Self {
        let (cnx, cny) = (nx.div_ceil(2), ny.div_ceil(2));
        let key = |p: Prim| match p {
            Prim::Edge(i) => (0u8, i),
            Prim::Disc(i) => (1, i),
            Prim::Poly(i) => (2, i),
        };
        let mut pairs: Vec<(u32, (u8, u32))> = Vec::new();
        for y in 0..ny {
            for x in 0..nx {
                let c = y * nx + x;
                let up = ((y / 2) * cnx + x / 2) as u32;
                pairs.extend(
                    items[start[c] as usize..start[c + 1] as usize]
                        .iter()
                        .filter(|p| !matches!(p, Prim::Poly(_)))
                        .map(|&p| (up, key(p))),
                );
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let mut cstart = vec![0u32; cnx * cny + 1];
        for &(c, _) in &pairs {
            cstart[c as usize + 1] += 1;
        }
        for i in 1..cstart.len() {
            cstart[i] += cstart[i - 1];
        }
        let citems: Vec<Prim> = pairs
            .iter()
            .map(|&(_, (kind, i))| {
                if kind == 0 {
                    Prim::Edge(i)
                } else {
                    Prim::Disc(i)
                }
            })
            .collect();
        let rings = chebyshev_rings(cnx, cny, |c| cstart[c] < cstart[c + 1]);
        Self {
            nx: cnx,
            ny: cny,
            start: cstart,
            items: citems,
            rings,
        }
    }
}

/// The coarse levels over a base grid of `nx` × `ny` cells, up to the first
/// with at most 4 cells a side.
fn coarse_levels(nx: usize, ny: usize, start: &[u32], items: &[Prim]) -> Vec<Level> {
    let mut levels: Vec<Level> = Vec::new();
    let (mut w, mut h) = (nx, ny);
    while w.max(h) > 4 {
        let next = match levels.last() {
            None => Level::above(w, h, start, items),
            Some(l) => Level::above(l.nx, l.ny, &l.start, &l.items),
        };
        (w, h) = (next.nx, next.ny);
        levels.push(next);
    }
    levels
}

/// A coarse cell holding at most this many primitives compares them all
/// in a distance search; a fuller one is searched through its children.
const DIRECT: usize = 8;

/// Grid cell size, m: a little above the agents' sensing reach so a ray
/// query touches few cells.
const CELL: Real = 0.25;

/// Primitives are binned into every cell they pass within this distance
/// of (m): far above rounding, so a query never misses a primitive that
/// could answer it.
const BIN_MARGIN: Real = 1e-6;

impl World {
    /// Builds a world from its boundary and obstacles. Invalid obstacles are
    /// the scenario validator's business; here they are lowered as given.
    pub fn new(bounds: Aabb, obstacles: &[Obstacle]) -> Self {
        let mut polygons = Vec::new();
        let mut circles = Vec::new();
        for o in obstacles {
            lower(o, &mut polygons, &mut circles);
        }
        let mut edges = Vec::new();
        for p in &polygons {
            edges.extend(p.edges());
        }
        let c = [
            bounds.min,
            v2(bounds.max.x, bounds.min.y),
            bounds.max,
            v2(bounds.min.x, bounds.max.y),
        ];
        for i in 0..4 {
            edges.push(Segment::new(c[i], c[(i + 1) % 4]));
        }
        let grid = Grid::new(bounds.inflate(CELL), CELL);
        // Bin primitives into cells (two passes: count, then fill) so the
        // layout is deterministic and flat. An edge goes only to the cells
        // it passes through (a bounded number per obstacle, whatever its
        // bounding box); a polygon's interior is a bit per cell (`solid`)
        // where none of its edges passes, and a `Poly` entry (for an exact
        // containment test) where one does.
        let mut cell_prims: Vec<(usize, Prim)> = Vec::new();
        for (i, s) in edges.iter().enumerate() {
            grid.for_segment_cells(s.a, s.b, BIN_MARGIN, |c| {
                cell_prims.push((c, Prim::Edge(i as u32)))
            });
        }
        for (i, c) in circles.iter().enumerate() {
            grid.for_cells(&Aabb::around(c.c, c.r).inflate(BIN_MARGIN), |cell| {
                cell_prims.push((cell, Prim::Disc(i as u32)))
            });
        }
        // Inflated by the on-boundary tolerance of `point_in_polygon`.
        let poly_boxes: Vec<Aabb> = polygons.iter().map(|p| p.aabb().inflate(EPS)).collect();
        let mut solid = vec![0u64; grid.len().div_ceil(64)];
        let mut mark = vec![u32::MAX; grid.len()];
        for (i, poly) in polygons.iter().enumerate() {
            for e in poly.edges() {
                grid.for_segment_cells(e.a, e.b, BIN_MARGIN, |c| {
                    if mark[c] != i as u32 {
                        mark[c] = i as u32;
                        cell_prims.push((c, Prim::Poly(i as u32)));
                    }
                });
            }
            // Cells the polygon's edges miss are wholly inside or outside.
            grid.for_cells(&poly_boxes[i], |c| {
                if mark[c] != i as u32 {
                    let (x, y) = grid.center(c);
                    if point_in_polygon(v2(x, y), poly) {
                        solid[c / 64] |= 1 << (c % 64);
                    }
                }
            });
        }
        let mut counts = vec![0u32; grid.len() + 1];
        for &(c, _) in &cell_prims {
            counts[c + 1] += 1;
        }
        for i in 1..counts.len() {
            counts[i] += counts[i - 1];
        }
        let mut fill = counts.clone();
        let mut cell_items = vec![Prim::Edge(0); cell_prims.len()];
        for &(c, prim) in &cell_prims {
            cell_items[fill[c] as usize] = prim;
            fill[c] += 1;
        }
        let (nx, ny) = grid.dims();
        let empty_rings = chebyshev_rings(nx, ny, |c| {
            cell_items[counts[c] as usize..counts[c + 1] as usize]
                .iter()
                .any(|p| !matches!(p, Prim::Poly(_)))
        });
        let levels = coarse_levels(nx, ny, &counts, &cell_items);
        Self {
            bounds,
            polygons,
            poly_boxes,
            circles,
            edges,
            grid,
            cell_start: counts,
            cell_items,
            solid,
            empty_rings,
            levels,
            grid_polygons: 0,
            map: None,
        }
    }

    /// Says that the first `n` polygons are an occupancy grid's cells (for
    /// drawing only: they sense and collide like any polygon).
    pub fn with_grid_polygons(mut self, n: usize) -> Self {
        self.grid_polygons = n.min(self.polygons.len());
        self
    }

    /// How many of the first polygons are an occupancy grid's cells.
    pub fn grid_polygons(&self) -> usize {
        self.grid_polygons
    }

    /// Says which map file the world was built from (its YAML file and
    /// the hash of its bytes), for a recording's header.
    pub fn with_map(mut self, stamp: map::MapStamp) -> Self {
        self.map = Some(stamp);
        self
    }

    /// The map file the world was built from, if any.
    pub fn map_stamp(&self) -> Option<&map::MapStamp> {
        self.map.as_ref()
    }

    /// The rectangular boundary, m.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }
    /// Solid polygons (walls and rectangles included), for drawing.
    pub fn polygons(&self) -> &[Polygon] {
        &self.polygons
    }
    /// Solid discs (wall joints included), for drawing.
    pub fn circles(&self) -> &[Circle] {
        &self.circles
    }

    /// Collects the primitives whose cells meet `area` into `out` (cleared
    /// first, deduplicated, sorted: deterministic). Call once per agent and
    /// cast all its rays against the result with [`World::ray_cast_in`].
    pub fn query(&self, area: &Aabb, out: &mut Candidates) {
        out.edges.clear();
        out.discs.clear();
        self.grid.for_cells(area, |cell| {
            for p in
                &self.cell_items[self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize]
            {
                match *p {
                    Prim::Edge(i) => out.edges.push(i),
                    Prim::Disc(i) => out.discs.push(i),
                    Prim::Poly(_) => {}
                }
            }
        });
        // Lists of one cell are already sorted and distinct.
        if out.edges.len() > 1 {
            out.edges.sort_unstable();
            out.edges.dedup();
        }
        if out.discs.len() > 1 {
            out.discs.sort_unstable();
            out.discs.dedup();
        }
    }

    /// Nearest hit of the ray `o + t·d` (d unit) within `max` m against the
    /// candidate primitives; `None` when nothing is hit within `max`.
    /// A ray starting inside (or on) an obstacle or outside the boundary
    /// reports 0; the candidates must cover `o` for that (as any query of an
    /// area holding the ray does).
    pub fn ray_cast_in(&self, c: &Candidates, o: Vec2, d: Vec2, max: Real) -> Option<Real> {
        if self.origin_blocked(c, o) {
            return Some(0.0);
        }
        self.ray_cast_free(c, o, d, max)
    }

    /// Whether a ray from `o` is blocked at once: `o` outside the boundary or
    /// inside a candidate polygon. Test it once per origin and cast many rays
    /// with [`World::ray_cast_free`] (what agent sensing does).
    pub fn origin_blocked(&self, c: &Candidates, o: Vec2) -> bool {
        let _ = c;
        !self.bounds.contains(o) || self.inside_polygon(o)
    }

    /// [`World::ray_cast_in`] for an origin already known to be free
    /// ([`World::origin_blocked`] false): edges and discs only.
    pub fn ray_cast_free(&self, c: &Candidates, o: Vec2, d: Vec2, max: Real) -> Option<Real> {
        let mut best = max;
        let mut hit = false;
        for &i in &c.edges {
            if let Some(t) = ray_segment(o, d, &self.edges[i as usize])
                && t <= best
            {
                best = t;
                hit = true;
            }
        }
        for &i in &c.discs {
            if let Some(t) = ray_circle(o, d, &self.circles[i as usize])
                && t <= best
            {
                best = t;
                hit = true;
            }
        }
        hit.then_some(best)
    }

    /// One-off ray cast (queries the grid itself). Prefer [`World::query`] +
    /// [`World::ray_cast_in`] in loops, or [`World::ray_cast_with`].
    pub fn ray_cast(&self, o: Vec2, d: Vec2, max: Real) -> Option<Real> {
        self.ray_cast_with(&mut Candidates::default(), o, d, max)
    }

    /// [`World::ray_cast`] with reused scratch `c`: the candidates are the
    /// primitives of the cells the ray passes through (not of its bounding
    /// box; the same answer, as a primitive the ray hits is binned in a cell
    /// the ray passes through).
    pub fn ray_cast_with(&self, c: &mut Candidates, o: Vec2, d: Vec2, max: Real) -> Option<Real> {
        c.edges.clear();
        c.discs.clear();
        self.grid
            .for_segment_cells(o, o + d * max, BIN_MARGIN, |cell| {
                for p in &self.cell_items
                    [self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize]
                {
                    match *p {
                        Prim::Edge(i) => c.edges.push(i),
                        Prim::Disc(i) => c.discs.push(i),
                        Prim::Poly(_) => {}
                    }
                }
            });
        c.edges.sort_unstable();
        c.edges.dedup();
        c.discs.sort_unstable();
        c.discs.dedup();
        self.ray_cast_in(c, o, d, max)
    }

    /// Whether `p` is inside (or on) a polygon: the bit of its cell, or an
    /// exact test of the polygons whose edges pass through its cell (the
    /// same answer as testing every polygon: elsewhere in the cell a
    /// polygon's containment cannot change).
    fn inside_polygon(&self, p: Vec2) -> bool {
        let cell = self.grid.cell_of(p.x, p.y);
        if self.solid[cell / 64] >> (cell % 64) & 1 == 1 {
            return true;
        }
        self.cell_items[self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize]
            .iter()
            .any(|prim| match *prim {
                Prim::Poly(i) => {
                    self.poly_boxes[i as usize].contains(p)
                        && point_in_polygon(p, &self.polygons[i as usize])
                }
                _ => false,
            })
    }

    /// Whether `p` lies inside (or on) an obstacle or outside the boundary.
    pub fn inside_obstacle(&self, p: Vec2) -> bool {
        if !self.bounds.contains(p) {
            return true;
        }
        if self.inside_polygon(p) {
            return true;
        }
        // The discs binned into p's own cell (no allocation: this runs per
        // agent per observation in the metrics).
        let cell = self.grid.cell_of(p.x, p.y);
        self.cell_items[self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize]
            .iter()
            .any(|prim| match *prim {
                Prim::Disc(i) => {
                    (p - self.circles[i as usize].c).length() <= self.circles[i as usize].r
                }
                _ => false,
            })
    }

    /// Distance from `p` to the nearest obstacle surface or boundary side,
    /// m; 0 when `p` is inside (or on) an obstacle or outside the boundary.
    /// Searches the grid ring by ring around `p`'s cell, starting at the
    /// first ring that holds a primitive and stopping once no farther ring
    /// can hold a nearer one (exact). Far from everything it searches a
    /// coarser copy of the grid, so the cells it visits are bounded
    /// whatever the distance to the nearest primitive and the world's size.
    pub fn distance(&self, p: Vec2) -> Real {
        self.distance_capped(p, Real::INFINITY)
    }

    /// A lower bound on [`World::distance`] from the grid alone (no
    /// primitive tested), m: the cells between `p`'s cell and the nearest
    /// cell holding an edge or a disc (0 inside an obstacle or outside the
    /// boundary). O(1) plus the containment test.
    pub fn distance_lower_bound(&self, p: Vec2) -> Real {
        if self.inside_obstacle(p) {
            return 0.0;
        }
        let (nx, _) = self.grid.dims();
        let (cx, cy) = (self.grid.ix(p.x), self.grid.iy(p.y));
        let k0 = self.empty_rings[cy * nx + cx];
        if k0 == u32::MAX {
            return Real::INFINITY;
        }
        k0.saturating_sub(1) as Real * self.grid.cell()
    }

    /// [`World::distance`], but the search stops once it is sure the
    /// distance is at least `cap` (m), and then returns `cap`: the exact
    /// distance when it is below `cap`, `cap` otherwise.
    pub fn distance_capped(&self, p: Vec2, cap: Real) -> Real {
        self.distance_search(p, cap).0
    }

    /// [`World::distance_capped`] and the number of grid cells the search
    /// visited (for tests: bounded whatever the distance and the world's
    /// size). The search runs on the base grid when the first ring holding
    /// a primitive is within 3 cells, otherwise on the coarse level where
    /// it is about two to four cells out, entering coarse cells only where
    /// they can hold something nearer than the best so far (and a crowded
    /// one through its children, down to the base cells): the nearest
    /// primitive is always compared, so the result is the same to the bit.
    pub fn distance_search(&self, p: Vec2, cap: Real) -> (Real, usize) {
        if self.inside_obstacle(p) {
            return (0.0, 0);
        }
        let (nx, _) = self.grid.dims();
        let (cx, cy) = (self.grid.ix(p.x), self.grid.iy(p.y));
        let k0 = self.empty_rings[cy * nx + cx];
        // k0 in [2^(l+1), 2^(l+2)) searches level l ≥ 1: its cells are 2^l
        // base cells, so its first ring is about k0 / 2^l ∈ [2, 4) out.
        let level = if k0 < 4 {
            0
        } else {
            ((u32::BITS - 1 - k0.leading_zeros()) as usize - 1).min(self.levels.len())
        };
        self.ring_search(p, cap, (cx >> level, cy >> level), level)
    }

    /// The ring search of [`World::distance_search`] around cell
    /// `(cx, cy)` of the base grid (`level` 0) or of a coarse level. On a
    /// coarse level a cell is entered only when its box is nearer than the
    /// best so far; then its primitives are compared when they are few
    /// ([`DIRECT`]), or it is searched depth first through its children
    /// (nearest first, down to the base cells): a coarse cell crowded with
    /// far walls costs a few cells per level, not all its primitives.
    fn ring_search(
        &self,
        p: Vec2,
        cap: Real,
        (cx, cy): (usize, usize),
        level: usize,
    ) -> (Real, usize) {
        let mut best = Real::INFINITY;
        let mut visited = 0;
        if level == 0 {
            let (nx, ny) = self.grid.dims();
            let k0 = self.empty_rings[cy * nx + cx] as usize;
            ring_loop(
                (cx, cy),
                k0,
                (nx, ny),
                self.grid.cell(),
                cap,
                &mut best,
                |c, best| {
                    visited += 1;
                    *best = best.min(self.nearest_in_cell(p, c));
                },
            );
            return (best.min(cap), visited);
        }
        let lv = &self.levels[level - 1];
        let (nx, ny) = (lv.nx, lv.ny);
        // A power of two times the cell: exact.
        let cell = self.grid.cell() * (1u64 << level) as Real;
        let k0 = lv.rings[cy * nx + cx] as usize;
        ring_loop((cx, cy), k0, (nx, ny), cell, cap, &mut best, |c, best| {
            visited += 1;
            if lv.start[c] < lv.start[c + 1]
                && self.box_lower_bound(p, level, c % nx, c / nx) < best.min(cap)
            {
                self.search_cell(p, cap, level, c, best, &mut visited);
            }
        });
        (best.min(cap), visited)
    }

    /// The nearest edge or disc of base cell `c` to `p`, m (∞ for none).
    #[inline]
    fn nearest_in_cell(&self, p: Vec2, c: usize) -> Real {
        self.nearest_of(
            p,
            &self.cell_items[self.cell_start[c] as usize..self.cell_start[c + 1] as usize],
        )
    }

    /// The nearest of `items` to `p`, m (∞ for none; polygons' interiors
    /// are not surfaces).
    #[inline]
    fn nearest_of(&self, p: Vec2, items: &[Prim]) -> Real {
        items
            .iter()
            .map(|prim| match *prim {
                Prim::Edge(i) => distance_segment(p, &self.edges[i as usize]),
                Prim::Disc(i) => distance_circle(p, &self.circles[i as usize]),
                Prim::Poly(_) => Real::INFINITY,
            })
            .fold(Real::INFINITY, Real::min)
    }

    /// Whether cell `c` of `level` (0: the base grid) holds nothing.
    fn cell_empty(&self, level: usize, c: usize) -> bool {
        let start = match level {
            0 => &self.cell_start[..],
            l => &self.levels[l - 1].start[..],
        };
        start[c] == start[c + 1]
    }

    /// A lower bound on the distance from `p` to anything binned into cell
    /// `(x, y)` of `level`, m: the distance to the cell's box, less the
    /// binning margin (primitives are binned into cells they pass within
    /// it of) and a rounding allowance.
    fn box_lower_bound(&self, p: Vec2, level: usize, x: usize, y: usize) -> Real {
        let s = self.grid.cell() * (1u64 << level) as Real;
        let (ox, oy) = self.grid.origin();
        let (x0, y0) = (ox + x as Real * s, oy + y as Real * s);
        let dx = (x0 - p.x).max(p.x - (x0 + s)).max(0.0);
        let dy = (y0 - p.y).max(p.y - (y0 + s)).max(0.0);
        (dx * dx + dy * dy).sqrt() - 2.0 * BIN_MARGIN
    }

    /// Searches cell `c` of coarse `level` (≥ 1): a cell holding at most
    /// [`DIRECT`] primitives compares them; a fuller one is searched
    /// through its children ([`World::descend`]).
    fn search_cell(
        &self,
        p: Vec2,
        cap: Real,
        level: usize,
        c: usize,
        best: &mut Real,
        visited: &mut usize,
    ) {
        let lv = &self.levels[level - 1];
        let items = &lv.items[lv.start[c] as usize..lv.start[c + 1] as usize];
        if items.len() <= DIRECT {
            *best = best.min(self.nearest_of(p, items));
        } else {
            self.descend(p, cap, level, c, best, visited);
        }
    }

    /// Searches cell `c` of coarse `level` (≥ 1) through its non-empty
    /// children nearer than the best so far, nearest first, down to the
    /// base cells (depth at most the number of levels).
    fn descend(
        &self,
        p: Vec2,
        cap: Real,
        level: usize,
        c: usize,
        best: &mut Real,
        visited: &mut usize,
    ) {
        let lv = &self.levels[level - 1];
        let (x, y) = (c % lv.nx, c / lv.nx);
        let below = level - 1;
        let (bnx, bny) = match below {
            0 => self.grid.dims(),
            l => (self.levels[l - 1].nx, self.levels[l - 1].ny),
        };
        let mut kids = [(Real::INFINITY, 0usize); 4];
        let mut n = 0;
        for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let (kx, ky) = (2 * x + dx, 2 * y + dy);
            if kx >= bnx || ky >= bny {
                continue;
            }
            let kc = ky * bnx + kx;
            if self.cell_empty(below, kc) {
                continue;
            }
            kids[n] = (self.box_lower_bound(p, below, kx, ky), kc);
            n += 1;
        }
        let kids = &mut kids[..n];
        kids.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(lb, kc) in kids.iter() {
            if lb >= best.min(cap) {
                break;
            }
            *visited += 1;
            if below == 0 {
                *best = best.min(self.nearest_in_cell(p, kc));
            } else {
                self.search_cell(p, cap, below, kc, best, visited);
            }
        }
    }

    /// Whether a solid ellipse (a robot body) overlaps any obstacle or leaves
    /// the boundary. Uses the candidates already gathered for the body's area.
    pub fn ellipse_overlaps_in(&self, c: &Candidates, e: &Ellipse) -> bool {
        if c.edges
            .iter()
            .any(|&i| ellipse_overlaps_segment(e, &self.edges[i as usize]))
        {
            return true;
        }
        if c.discs
            .iter()
            .any(|&i| ellipse_overlaps_circle(e, &self.circles[i as usize]))
        {
            return true;
        }
        // A body wholly inside a polygon touches no edge: test its centre.
        self.inside_polygon(e.c) || !self.bounds.contains(e.c)
    }

    /// Whether a solid ellipse overlaps any obstacle (queries the grid itself).
    pub fn ellipse_overlaps(&self, e: &Ellipse) -> bool {
        let mut c = Candidates::default();
        self.query(&e.aabb(), &mut c);
        self.ellipse_overlaps_in(&c, e)
    }

    /// Number of (cell, primitive) entries in the grid (for tests: bounded
    /// per obstacle by its perimeter, not its bounding box).
    pub fn binned_entries(&self) -> usize {
        self.cell_items.len()
    }

    /// Number of primitive edges and discs (for tests and benches).
    pub fn primitive_counts(&self) -> (usize, usize) {
        (self.edges.len(), self.circles.len())
    }
}

/// Scratch list of primitives near a query area, reused across calls.
#[derive(Clone, Debug, Default)]
pub struct Candidates {
    edges: Vec<u32>,
    discs: Vec<u32>,
}

impl Candidates {
    /// Number of candidate primitives (edges and discs; polygons listed for
    /// containment tests are not counted).
    pub fn len(&self) -> usize {
        self.edges.len() + self.discs.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

fn lower(o: &Obstacle, polygons: &mut Vec<Polygon>, circles: &mut Vec<Circle>) {
    match o {
        Obstacle::Polygon(pts) => polygons.push(Polygon { pts: pts.clone() }),
        Obstacle::Circle { center, radius } => circles.push(Circle {
            c: *center,
            r: *radius,
        }),
        Obstacle::Rectangle {
            center,
            size,
            angle,
        } => {
            let h = *size * 0.5;
            let pts = [v2(-h.x, -h.y), v2(h.x, -h.y), v2(h.x, h.y), v2(-h.x, h.y)]
                .iter()
                .map(|&q| *center + crate::math::rotate(q, *angle))
                .collect();
            polygons.push(Polygon { pts });
        }
        Obstacle::Wall { points, thickness } => {
            let h = 0.5 * thickness;
            for w in points.windows(2) {
                let (a, b) = (w[0], w[1]);
                let n = perp(normalize_or(b - a, Vec2::X)) * h;
                if (b - a).length() > 0.0 {
                    polygons.push(Polygon {
                        pts: vec![a + n, b + n, b - n, a - n],
                    });
                }
            }
            if points.len() > 2 {
                for &p in &points[1..points.len() - 1] {
                    circles.push(Circle { c: p, r: h });
                }
            }
            if !points.is_empty() && points.windows(2).all(|w| w[0] == w[1]) {
                circles.push(Circle { c: points[0], r: h });
            }
        }
    }
}

/// Visits the cells of rings k0, k0 + 1, … around `(cx, cy)` of an
/// `nx × ny` grid of `cell` m squares, ring by ring, until a ring can hold
/// nothing nearer than `best.min(cap)` (every point of a cell on ring
/// k ≥ 1 is at least k − 1 whole cells from the centre cell's points along
/// x or y). `visit(c, best)` may lower `best`.
#[inline]
fn ring_loop(
    (cx, cy): (usize, usize),
    k0: usize,
    (nx, ny): (usize, usize),
    cell: Real,
    cap: Real,
    best: &mut Real,
    mut visit: impl FnMut(usize, &mut Real),
) {
    for k in k0..=nx.max(ny) {
        let near = k.saturating_sub(1) as Real * cell;
        if near >= best.min(cap) {
            break;
        }
        ring_cells(cx, cy, k, nx, ny, |c| visit(c, best));
    }
}

/// Calls `f` for the cells of the grid (`nx` × `ny`) at Chebyshev distance
/// exactly `k` from cell (`cx`, `cy`).
fn ring_cells(cx: usize, cy: usize, k: usize, nx: usize, ny: usize, mut f: impl FnMut(usize)) {
    let (cx, cy, k, nx, ny) = (cx as i64, cy as i64, k as i64, nx as i64, ny as i64);
    let (x0, x1) = ((cx - k).max(0), (cx + k).min(nx - 1));
    for y in [cy - k, cy + k] {
        if (0..ny).contains(&y) {
            for x in x0..=x1 {
                f((y * nx + x) as usize);
            }
        }
        if k == 0 {
            return;
        }
    }
    let (y0, y1) = ((cy - k + 1).max(0), (cy + k - 1).min(ny - 1));
    for x in [cx - k, cx + k] {
        if (0..nx).contains(&x) {
            for y in y0..=y1 {
                f((y * nx + x) as usize);
            }
        }
    }
}

/// Per cell of an `nx` × `ny` grid, the Chebyshev distance in cells to the
/// nearest cell that `held` says holds an edge or a disc (two chamfer passes with unit weights, exact for the
/// Chebyshev metric); `u32::MAX` where no cell holds one.
fn chebyshev_rings(nx: usize, ny: usize, held: impl Fn(usize) -> bool) -> Vec<u32> {
    let mut d: Vec<u32> = (0..nx * ny)
        .map(|c| if held(c) { 0 } else { u32::MAX })
        .collect();
    let relax = |d: &mut Vec<u32>, c: usize, n: usize| {
        let v = d[n].saturating_add(1);
        if v < d[c] {
            d[c] = v;
        }
    };
    for y in 0..ny {
        for x in 0..nx {
            let c = y * nx + x;
            if x > 0 {
                relax(&mut d, c, c - 1);
            }
            if y > 0 {
                relax(&mut d, c, c - nx);
                if x > 0 {
                    relax(&mut d, c, c - nx - 1);
                }
                if x + 1 < nx {
                    relax(&mut d, c, c - nx + 1);
                }
            }
        }
    }
    for y in (0..ny).rev() {
        for x in (0..nx).rev() {
            let c = y * nx + x;
            if x + 1 < nx {
                relax(&mut d, c, c + 1);
            }
            if y + 1 < ny {
                relax(&mut d, c, c + nx);
                if x + 1 < nx {
                    relax(&mut d, c, c + nx + 1);
                }
                if x > 0 {
                    relax(&mut d, c, c + nx - 1);
                }
            }
        }
    }
    d
}
