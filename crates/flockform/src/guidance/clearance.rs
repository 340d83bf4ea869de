//! An occupancy raster of free space and its clearance (distance to the
//! nearest occupied cell), the one structure the route search runs on.
//!
//! Any world that can mark the cells its obstacles touch ([`FreeSpace`])
//! gets a route: the polygon [`World`], which a ROS occupancy-grid map
//! joins as merged cell rectangles ([`crate::world::map`]), so maps are
//! searched through the same raster (its cells need not align with the
//! map's; the clearances that decide a route are refined to the exact
//! distance). The clearance is an exact
//! Euclidean distance transform of the occupied cell centres (Felzenszwalb
//! and Huttenlocher, 2012), made conservative by half a cell diagonal, so
//! the true distance to an obstacle surface is never below the value here.

use crate::geometry::Segment;
use crate::math::{Aabb, Real, Vec2, v2};
use crate::world::World;

/// Something a route can be planned through: a bounded region whose
/// obstacles can be rasterised.
pub trait FreeSpace {
    /// The region's bounding box, m (everything outside is occupied).
    fn extent(&self) -> Aabb;
    /// Marks every cell of `raster` that an obstacle touches (occupied
    /// cells may be marked more than once; cells are never unmarked).
    fn rasterize(&self, raster: &mut Occupancy);
    /// The exact distance from `p` to the nearest obstacle, m, where the
    /// space knows it better than its raster (a vector world); `None`
    /// keeps the raster's value (a grid world, already exact to its cell).
    fn exact_distance(&self, _p: Vec2) -> Option<Real> {
        None
    }
}

/// A boolean raster over a box: `true` = occupied.
#[derive(Clone, Debug)]
pub struct Occupancy {
    /// Lower-left corner of cell (0, 0), m.
    pub origin: Vec2,
    /// Cell side, m.
    pub res: Real,
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Row-major cells (index `y * nx + x`).
    pub cells: Vec<bool>,
}

/// Largest raster the route layer builds; coarser cells beyond it.
pub const MAX_CELLS: usize = 4_000_000;

impl Occupancy {
    /// An empty raster covering `area` with cells of side `res` (coarsened
    /// by doubling until at most [`MAX_CELLS`] cells), plus one ring of
    /// occupied cells around it so the region is closed.
    pub fn new(area: Aabb, res: Real) -> Self {
        let size = area.max - area.min;
        let mut res = res;
        while ((size.x / res).ceil() + 2.0) * ((size.y / res).ceil() + 2.0) > MAX_CELLS as Real {
            res *= 2.0;
        }
        let nx = (size.x / res).ceil() as usize + 2;
        let ny = (size.y / res).ceil() as usize + 2;
        let mut o = Self {
            origin: area.min - Vec2::splat(res),
            res,
            nx,
            ny,
            cells: vec![false; nx * ny],
        };
        for x in 0..nx {
            o.cells[x] = true;
            o.cells[(ny - 1) * nx + x] = true;
        }
        for y in 0..ny {
            o.cells[y * nx] = true;
            o.cells[y * nx + nx - 1] = true;
        }
        o
    }
    /// Cell (x, y) holding point `p`, if inside the raster.
    pub fn cell_of(&self, p: Vec2) -> Option<(usize, usize)> {
        let q = (p - self.origin) / self.res;
        if !(q.x >= 0.0 && q.y >= 0.0) {
            return None;
        }
        let (x, y) = (q.x as usize, q.y as usize);
        (x < self.nx && y < self.ny).then_some((x, y))
    }
    /// Centre of cell (x, y), m.
    pub fn center(&self, x: usize, y: usize) -> Vec2 {
        self.origin + v2(x as Real + 0.5, y as Real + 0.5) * self.res
    }
    /// Marks the cell holding `p` (ignored outside the raster).
    pub fn mark(&mut self, p: Vec2) {
        if let Some((x, y)) = self.cell_of(p) {
            self.cells[y * self.nx + x] = true;
        }
    }
    /// Marks every cell the segment passes through (sampled at a quarter
    /// cell, so a segment never slips between marked cells).
    pub fn mark_segment(&mut self, s: &Segment) {
        let n = ((s.length() / (0.25 * self.res)).ceil() as usize).clamp(1, 1 << 24);
        for k in 0..=n {
            self.mark(s.a + (s.b - s.a) * (k as Real / n as Real));
        }
    }
    /// Marks every cell whose centre lies within `r` of `c`, and the cells
    /// its rim passes through.
    pub fn mark_disc(&mut self, c: Vec2, r: Real) {
        let b = Aabb::around(c, r);
        if let (Some((x0, y0)), Some((x1, y1))) = (
            self.cell_of(b.min.max(self.origin)),
            self.cell_of(
                b.max
                    .min(self.origin + v2(self.nx as Real, self.ny as Real) * self.res * 0.999_999),
            ),
        ) {
            for y in y0..=y1 {
                for x in x0..=x1 {
                    if (self.center(x, y) - c).length() <= r {
                        self.cells[y * self.nx + x] = true;
                    }
                }
            }
        }
        let n = ((crate::math::TAU * r / (0.25 * self.res)).ceil() as usize).clamp(8, 1 << 24);
        for k in 0..n {
            let a = crate::math::TAU * k as Real / n as Real;
            self.mark(c + crate::math::unit(a) * r);
        }
    }
}

impl FreeSpace for World {
    fn extent(&self) -> Aabb {
        self.bounds()
    }
    fn exact_distance(&self, p: Vec2) -> Option<Real> {
        Some(self.distance(p))
    }
    fn rasterize(&self, raster: &mut Occupancy) {
        for p in self.polygons() {
            for e in p.edges() {
                raster.mark_segment(&e);
            }
            // A polygon thinner than a cell has no interior cell centre; its
            // edges are marked above. Interiors need no fill: a region
            // closed by marked edges is unreachable from outside.
        }
        for c in self.circles() {
            raster.mark_disc(c.c, c.r);
        }
        let b = self.bounds();
        let c = [b.min, v2(b.max.x, b.min.y), b.max, v2(b.min.x, b.max.y)];
        for i in 0..4 {
            raster.mark_segment(&Segment::new(c[i], c[(i + 1) % 4]));
        }
    }
}

/// Clearance of every cell of an [`Occupancy`] raster, m.
#[derive(Clone, Debug)]
pub struct ClearanceGrid {
    /// The raster it was computed from.
    pub occ: Occupancy,
    /// Conservative distance from each cell centre to the nearest obstacle
    /// surface, m (0 on occupied cells).
    pub clear: Vec<Real>,
}

impl ClearanceGrid {
    /// Rasterises `space` at cell side `res` (m) and computes clearances.
    /// Free cells whose raster clearance is at most `refine_below` (m) take
    /// the space's exact distance instead (where it has one), so the
    /// clearances that decide whether a route exists are exact rather than
    /// conservative by up to a cell and a half.
    pub fn build(space: &dyn FreeSpace, res: Real, refine_below: Real) -> Self {
        let mut occ = Occupancy::new(space.extent(), res);
        space.rasterize(&mut occ);
        let mut g = Self::from_occupancy(occ);
        let band = refine_below + 2.0 * g.occ.res;
        for y in 0..g.occ.ny {
            for x in 0..g.occ.nx {
                let i = y * g.occ.nx + x;
                if g.occ.cells[i] || g.clear[i] > band {
                    continue;
                }
                if let Some(d) = space.exact_distance(g.occ.center(x, y)) {
                    g.clear[i] = d;
                }
            }
        }
        g
    }

    /// Clearances of an already rasterised region.
    pub fn from_occupancy(occ: Occupancy) -> Self {
        let (nx, ny) = (occ.nx, occ.ny);
        let inf = 1e30;
        let mut d2: Vec<Real> = occ
            .cells
            .iter()
            .map(|&o| if o { 0.0 } else { inf })
            .collect();
        // Columns, then rows (separable squared distance transform).
        let mut f = vec![0.0; nx.max(ny)];
        let mut out = vec![0.0; nx.max(ny)];
        let mut v = vec![0usize; nx.max(ny)];
        let mut z = vec![0.0; nx.max(ny) + 1];
        for x in 0..nx {
            for y in 0..ny {
                f[y] = d2[y * nx + x];
            }
            edt_1d(&f[..ny], &mut out[..ny], &mut v, &mut z);
            for y in 0..ny {
                d2[y * nx + x] = out[y];
            }
        }
        for y in 0..ny {
            f[..nx].copy_from_slice(&d2[y * nx..(y + 1) * nx]);
            edt_1d(&f[..nx], &mut out[..nx], &mut v, &mut z);
            d2[y * nx..(y + 1) * nx].copy_from_slice(&out[..nx]);
        }
        // A marked cell's obstacle may lie anywhere in it: subtract half a
        // diagonal so the clearance never overstates.
        let slack = occ.res * std::f64::consts::FRAC_1_SQRT_2;
        let clear = d2
            .iter()
            .map(|&q| (q.sqrt() * occ.res - slack).max(0.0))
            .collect();
        Self { occ, clear }
    }

    /// Clearance at point `p` (the value of the cell holding it; 0 outside), m.
    pub fn at(&self, p: Vec2) -> Real {
        self.occ
            .cell_of(p)
            .map_or(0.0, |(x, y)| self.clear[y * self.occ.nx + x])
    }

    /// Smallest clearance along the segment a → b, sampled every half cell, m.
    pub fn along(&self, a: Vec2, b: Vec2) -> Real {
        let n = (((b - a).length() / (0.5 * self.occ.res)).ceil() as usize).max(1);
        (0..=n)
            .map(|k| self.at(a + (b - a) * (k as Real / n as Real)))
            .fold(Real::INFINITY, Real::min)
    }
}

/// 1-D squared Euclidean distance transform (lower envelope of parabolas).
fn edt_1d(f: &[Real], out: &mut [Real], v: &mut [usize], z: &mut [Real]) {
    let n = f.len();
    if n == 0 {
        return;
    }
    let inf = Real::INFINITY;
    let mut k = 0usize;
    v[0] = 0;
    z[0] = -inf;
    z[1] = inf;
    for q in 1..n {
        loop {
            let p = v[k];
            let s = ((f[q] + (q * q) as Real) - (f[p] + (p * p) as Real)) / (2.0 * (q - p) as Real);
            if s <= z[k] && k > 0 {
                k -= 1;
                continue;
            }
            if s <= z[k] {
                // k == 0 and the new parabola dominates from −∞.
                v[0] = q;
                z[1] = inf;
                break;
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = inf;
            break;
        }
    }
    k = 0;
    for (q, o) in out.iter_mut().enumerate() {
        while z[k + 1] < q as Real {
            k += 1;
        }
        let p = v[k];
        let d = q as Real - p as Real;
        *o = d * d + f[p];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edt_matches_brute_force() {
        let f = [1e30, 0.0, 1e30, 1e30, 1e30, 0.0, 1e30, 1e30];
        let mut out = [0.0; 8];
        let (mut v, mut z) = ([0; 8], [0.0; 9]);
        edt_1d(&f, &mut out, &mut v, &mut z);
        for (q, &o) in out.iter().enumerate() {
            let want = [1usize, 5]
                .iter()
                .map(|&p| ((q as Real) - p as Real).powi(2))
                .fold(Real::INFINITY, Real::min);
            assert_eq!(o, want, "cell {q}");
        }
    }

    #[test]
    fn clearance_in_an_empty_box_is_the_distance_to_its_sides() {
        let w = World::new(Aabb::from_corners(v2(0.0, 0.0), v2(4.0, 2.0)), &[]);
        let g = ClearanceGrid::build(&w, 0.05, 0.0);
        let c = g.at(v2(2.0, 1.0));
        // True 1.0 (0.975 at the cell's centre); conservative by at most
        // two cells.
        assert!(c <= 1.0 && c > 1.0 - 0.1, "{c}");
        let c = g.at(v2(0.5, 1.0));
        assert!(c <= 0.5 && c > 0.5 - 0.1, "{c}");
        assert_eq!(g.at(v2(-1.0, 1.0)), 0.0);
    }

    #[test]
    fn a_thin_wall_is_never_missed() {
        // A wall 1 cm thick, thinner than a 5 cm cell.
        let wall = crate::world::Obstacle::Wall {
            points: vec![v2(2.0, 0.0), v2(2.0, 1.5)],
            thickness: 0.01,
        };
        let w = World::new(Aabb::from_corners(v2(0.0, 0.0), v2(4.0, 2.0)), &[wall]);
        let g = ClearanceGrid::build(&w, 0.05, 0.0);
        assert_eq!(g.along(v2(1.0, 0.5), v2(3.0, 0.5)), 0.0);
        assert!(g.along(v2(1.0, 1.8), v2(3.0, 1.8)) > 0.0);
    }
}
