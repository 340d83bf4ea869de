use crate::math::{Aabb, Real};

/// A uniform grid over a box: maps areas to cell indices (row-major).
/// Used for the static obstacle index and, rebuilt each step, for agents.
#[derive(Clone, Debug)]
pub struct Grid {
    origin_x: Real,
    origin_y: Real,
    cell: Real,
    nx: usize,
    ny: usize,
}

impl Grid {
    /// A grid of square cells of side `cell` (m, > 0) covering `area`.
    pub fn new(area: Aabb, cell: Real) -> Self {
        let w = (area.max.x - area.min.x).max(cell);
        let h = (area.max.y - area.min.y).max(cell);
        // Cap the cell count so a huge world cannot exhaust memory.
        let mut cell = cell;
        while (w / cell).ceil() * (h / cell).ceil() > 4.0e6 {
            cell *= 2.0;
        }
        Self {
            origin_x: area.min.x,
            origin_y: area.min.y,
            cell,
            nx: ((w / cell).ceil() as usize).max(1),
            ny: ((h / cell).ceil() as usize).max(1),
        }
    }
    /// Number of cells.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }
    /// Whether the grid has no cells (never: at least one).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Columns and rows.
    pub(crate) fn origin(&self) -> (Real, Real) {
        (self.origin_x, self.origin_y)
    }
    /// Columns and rows.
    pub(crate) fn dims(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }
    /// Cell side, m.
    pub fn cell(&self) -> Real {
        self.cell
    }
    /// Centre of cell `c`, m.
    pub(crate) fn center(&self, c: usize) -> (Real, Real) {
        let (x, y) = (c % self.nx, c / self.nx);
        (
            self.origin_x + (x as Real + 0.5) * self.cell,
            self.origin_y + (y as Real + 0.5) * self.cell,
        )
    }
    /// Calls `f` for every cell the segment `a`–`b` passes within about
    /// `m` m of (a superset: each row's span of the segment, widened by
    /// `m`), row by row. A segment meets O(length / cell) cells, not every
    /// cell of its bounding box.
    pub(crate) fn for_segment_cells(
        &self,
        a: crate::math::Vec2,
        b: crate::math::Vec2,
        m: Real,
        mut f: impl FnMut(usize),
    ) {
        let (lo, hi) = (a.min(b), a.max(b));
        let (y0, y1) = (self.iy(lo.y - m), self.iy(hi.y + m));
        let dy = b.y - a.y;
        for y in y0..=y1 {
            let band_lo = self.origin_y + y as Real * self.cell;
            let (ya, yb) = (
                (band_lo - m).max(lo.y - m),
                (band_lo + self.cell + m).min(hi.y + m),
            );
            let (xa, xb) = if dy.abs() <= 1e-9 * (hi - lo).length().max(1e-300)
                || y == 0
                || y + 1 == self.ny
            {
                (lo.x, hi.x)
            } else {
                let x_at = |yy: Real| {
                    let t = ((yy - a.y) / dy).clamp(0.0, 1.0);
                    a.x + (b.x - a.x) * t
                };
                let (p, q) = (x_at(ya), x_at(yb));
                (p.min(q), p.max(q))
            };
            for x in self.ix(xa - m)..=self.ix(xb + m) {
                f(y * self.nx + x);
            }
        }
    }
    pub(crate) fn ix(&self, x: Real) -> usize {
        // Truncation is the floor for the non-negative values it sees
        // (and NaN, like negatives, goes to cell 0).
        let i = (x - self.origin_x) / self.cell;
        if i >= 0.0 {
            (i as usize).min(self.nx - 1)
        } else {
            0
        }
    }
    pub(crate) fn iy(&self, y: Real) -> usize {
        // Truncation is the floor for the non-negative values it sees
        // (and NaN, like negatives, goes to cell 0).
        let i = (y - self.origin_y) / self.cell;
        if i >= 0.0 {
            (i as usize).min(self.ny - 1)
        } else {
            0
        }
    }
    /// Index of the cell holding a point (clamped to the grid).
    pub fn cell_of(&self, x: Real, y: Real) -> usize {
        self.iy(y) * self.nx + self.ix(x)
    }
    /// Calls `f` for every cell meeting `area` (clamped to the grid), in
    /// increasing index order.
    pub fn for_cells(&self, area: &Aabb, mut f: impl FnMut(usize)) {
        let (x0, x1) = (self.ix(area.min.x), self.ix(area.max.x));
        let (y0, y1) = (self.iy(area.min.y), self.iy(area.max.y));
        for y in y0..=y1 {
            for x in x0..=x1 {
                f(y * self.nx + x);
            }
        }
    }
}
