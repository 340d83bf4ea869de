//! Searches on a [`ClearanceGrid`]: a clearance-weighted A* for the route,
//! line-of-sight smoothing that never lowers the clearance the grid path
//! had, and a widest-path search that names the narrowest gap when no route
//! exists.
//!
//! Every search is deterministic: the open list orders by (cost bits, cell
//! index), so equal costs break by cell index, never by insertion order.

use super::clearance::ClearanceGrid;
use crate::math::{Real, Vec2};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// What the search may use and what it prefers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchSpec {
    /// Least clearance a route cell needs, m (the formation's smallest
    /// admissible half-width plus the margin).
    pub need: Real,
    /// Clearance at which a cell costs no extra, m (the nominal half-width).
    pub prefer: Real,
    /// Extra cost per metre at zero clearance relative to `prefer`.
    pub weight: Real,
    /// Around the start and the goal, within this radius (m), cells with
    /// clearance above `near_need` are usable too (a start or goal in a
    /// tight spot must still be left or reached).
    pub relax_radius: Real,
    /// Least clearance inside the relaxed discs, m.
    pub near_need: Real,
    /// How much more clearance than its centre's a cell may offer, m (half
    /// a cell: the route may pass anywhere in the cell, so a gap exactly
    /// `2·need` wide is not refused because no cell centre sits on its
    /// middle line).
    pub slack: Real,
}

/// Cells to avoid on a re-plan: each disc (centre, radius m) multiplies the
/// cost of the cells inside it by `factor`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Penalties {
    /// Discs where progress stalled.
    pub discs: Vec<(Vec2, Real)>,
    /// Cost factor inside a disc.
    pub factor: Real,
}

const NEIGHBOURS: [(i64, i64, Real); 8] = [
    (1, 0, 1.0),
    (-1, 0, 1.0),
    (0, 1, 1.0),
    (0, -1, 1.0),
    (1, 1, std::f64::consts::SQRT_2),
    (1, -1, std::f64::consts::SQRT_2),
    (-1, 1, std::f64::consts::SQRT_2),
    (-1, -1, std::f64::consts::SQRT_2),
];

/// Clearance-weighted 8-connected A* from `a` to `b`: the cell path
/// (centres, m, `a` and `b` themselves at the ends), or `None` when the
/// cells with enough clearance do not connect them.
pub fn astar(
    g: &ClearanceGrid,
    a: Vec2,
    b: Vec2,
    spec: &SearchSpec,
    pen: &Penalties,
) -> Option<Vec<Vec2>> {
    let o = &g.occ;
    let (sa, sb) = (o.cell_of(a)?, o.cell_of(b)?);
    let nx = o.nx as i64;
    let idx = |x: usize, y: usize| y * o.nx + x;
    let usable = |x: usize, y: usize| {
        let c = g.clear[idx(x, y)] + spec.slack;
        if c >= spec.need {
            return true;
        }
        let p = o.center(x, y);
        c > spec.near_need
            && ((p - a).length() <= spec.relax_radius || (p - b).length() <= spec.relax_radius)
    };
    let (start, goal) = (idx(sa.0, sa.1), idx(sb.0, sb.1));
    let n = o.cells.len();
    let mut cost = vec![Real::INFINITY; n];
    let mut from = vec![u32::MAX; n];
    let mut closed = vec![false; n];
    let mut open = BinaryHeap::new();
    let h = |i: usize| (o.center(i % o.nx, i / o.nx) - b).length();
    cost[start] = 0.0;
    open.push(Reverse((h(start).to_bits(), start)));
    while let Some(Reverse((_, i))) = open.pop() {
        if closed[i] {
            continue;
        }
        closed[i] = true;
        if i == goal {
            let mut path = vec![b];
            let mut k = from[goal];
            while k != u32::MAX && k as usize != start {
                path.push(o.center(k as usize % o.nx, k as usize / o.nx));
                k = from[k as usize];
            }
            path.push(a);
            path.reverse();
            return Some(path);
        }
        let (x, y) = ((i % o.nx) as i64, (i / o.nx) as i64);
        for &(dx, dy, len) in &NEIGHBOURS {
            let (qx, qy) = (x + dx, y + dy);
            if qx < 0 || qy < 0 || qx >= nx || qy >= o.ny as i64 {
                continue;
            }
            let (qx, qy) = (qx as usize, qy as usize);
            let j = idx(qx, qy);
            if !usable(qx, qy) && j != goal {
                continue;
            }
            // Diagonal moves between usable cells are allowed even past an
            // unusable corner: both centres keep the clearance, and so does
            // the short diagonal between them up to a fraction of a cell
            // (the widest-path search moves the same way, so "no route"
            // and "the narrowest gap" always agree).
            let c = g.clear[j];
            let mut step = len * o.res * (1.0 + spec.weight * (1.0 - c / spec.prefer).max(0.0));
            if !pen.discs.is_empty() {
                let p = o.center(qx, qy);
                if pen.discs.iter().any(|&(q, r)| (p - q).length() <= r) {
                    step *= pen.factor;
                }
            }
            let nc = cost[i] + step;
            if nc < cost[j] {
                cost[j] = nc;
                from[j] = i as u32;
                open.push(Reverse(((nc + h(j)).to_bits(), j)));
            }
        }
    }
    None
}

/// Shortens a cell path by line of sight: from each kept vertex, jump to the
/// farthest later vertex whose straight segment keeps at least the smaller
/// of `prefer` and the least clearance of the path it replaces (so
/// smoothing never brings the route closer to a wall than the grid path
/// was, beyond the preferred clearance).
pub fn smooth(g: &ClearanceGrid, path: &[Vec2], prefer: Real) -> Vec<Vec2> {
    if path.len() <= 2 {
        return path.to_vec();
    }
    let clear: Vec<Real> = path.iter().map(|&p| g.at(p)).collect();
    let mut out = vec![path[0]];
    let mut i = 0;
    while i + 1 < path.len() {
        let mut best = i + 1;
        let mut least = clear[i].min(clear[i + 1]);
        for j in i + 2..path.len() {
            least = least.min(clear[j]);
            let want = least.min(prefer);
            if g.along(path[i], path[j]) + 1e-9 >= want {
                best = j;
            } else if j > best + 8 {
                // Visibility seldom returns after a long gap.
                break;
            }
        }
        out.push(path[best]);
        i = best;
    }
    out
}

/// Where the way is narrowest on the widest path from `a` to `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bottleneck {
    /// The narrowest point, m.
    pub at: Vec2,
    /// Free width there (twice the clearance), m.
    pub width: Real,
}

/// Label of cells no path may use in [`components`].
pub const NO_COMPONENT: u32 = u32::MAX;

/// Connected components of the cells a path may use at a width above zero
/// (free, with clearance > 0), 8-connected as [`widest`] moves: one label
/// per cell, [`NO_COMPONENT`] for the others. `a` and `b` lie in one
/// component exactly when [`widest`] finds a bottleneck width above zero
/// between them; one pass over the raster answers that for every pair.
pub fn components(g: &ClearanceGrid) -> Vec<u32> {
    let o = &g.occ;
    let n = o.cells.len();
    let open = |j: usize| !o.cells[j] && g.clear[j] > 0.0;
    let mut label = vec![NO_COMPONENT; n];
    let mut stack = Vec::new();
    let mut next = 0u32;
    for s in 0..n {
        if label[s] != NO_COMPONENT || !open(s) {
            continue;
        }
        label[s] = next;
        stack.push(s);
        while let Some(i) = stack.pop() {
            let (x, y) = ((i % o.nx) as i64, (i / o.nx) as i64);
            for &(dx, dy, _) in &NEIGHBOURS {
                let (qx, qy) = (x + dx, y + dy);
                if qx < 0 || qy < 0 || qx >= o.nx as i64 || qy >= o.ny as i64 {
                    continue;
                }
                let j = qy as usize * o.nx + qx as usize;
                if label[j] == NO_COMPONENT && open(j) {
                    label[j] = next;
                    stack.push(j);
                }
            }
        }
        next += 1;
    }
    label
}

/// Whether `a` and `b` lie in one component of `labels` (from
/// [`components`] on `g`).
pub fn same_component(g: &ClearanceGrid, labels: &[u32], a: Vec2, b: Vec2) -> bool {
    let o = &g.occ;
    match (o.cell_of(a), o.cell_of(b)) {
        (Some(sa), Some(sb)) => {
            let (la, lb) = (labels[sa.1 * o.nx + sa.0], labels[sb.1 * o.nx + sb.0]);
            la != NO_COMPONENT && la == lb
        }
        _ => false,
    }
}

/// The narrowest point of the best way from `a` to `b`: the widest path's
/// least clearance w* (the largest clearance any path can keep), then the
/// clearance-weighted route that keeps w*, and on it the first cell with
/// the least clearance. `None` when no free path connects them at all (a
/// start or goal walled in).
pub fn widest(g: &ClearanceGrid, a: Vec2, b: Vec2, spec: &SearchSpec) -> Option<Bottleneck> {
    let o = &g.occ;
    let (sa, sb) = (o.cell_of(a)?, o.cell_of(b)?);
    let idx = |x: usize, y: usize| y * o.nx + x;
    let (start, goal) = (idx(sa.0, sa.1), idx(sb.0, sb.1));
    let n = o.cells.len();
    let mut best = vec![-1.0 as Real; n];
    let mut open = BinaryHeap::new();
    best[start] = g.clear[start];
    open.push((g.clear[start].to_bits(), Reverse(start)));
    while let Some((bits, Reverse(i))) = open.pop() {
        let w = Real::from_bits(bits);
        if w < best[i] {
            continue;
        }
        if i == goal {
            break;
        }
        let (x, y) = ((i % o.nx) as i64, (i / o.nx) as i64);
        for &(dx, dy, _) in &NEIGHBOURS {
            let (qx, qy) = (x + dx, y + dy);
            if qx < 0 || qy < 0 || qx >= o.nx as i64 || qy >= o.ny as i64 {
                continue;
            }
            let j = idx(qx as usize, qy as usize);
            if o.cells[j] {
                continue;
            }
            let nw = w.min(g.clear[j]);
            if nw > best[j] {
                best[j] = nw;
                open.push((nw.to_bits(), Reverse(j)));
            }
        }
    }
    let w_star = best[goal];
    if w_star <= 0.0 {
        return None;
    }
    let keep = SearchSpec {
        need: w_star,
        relax_radius: 0.0,
        slack: 0.0,
        ..*spec
    };
    let path = astar(g, a, b, &keep, &Penalties::default())?;
    // The ends may sit in tight spots the route is allowed to leave.
    let inner = &path[1..path.len() - 1];
    let (mut least, mut at) = (Real::INFINITY, b);
    for &p in inner {
        let c = g.at(p);
        if c < least {
            least = c;
            at = p;
        }
    }
    Some(Bottleneck {
        at,
        width: 2.0 * (least + spec.slack),
    })
}

/// The centre of the free cell reachable from `a` (8-connected) that lies
/// nearest `b`: where the free space around `a` ends towards `b` when no
/// free way joins them. `None` when `a` is off the grid or in an occupied
/// cell.
pub fn reach_end(g: &ClearanceGrid, a: Vec2, b: Vec2) -> Option<Vec2> {
    let o = &g.occ;
    let (sx, sy) = o.cell_of(a)?;
    let start = sy * o.nx + sx;
    if o.cells[start] {
        return None;
    }
    let mut seen = vec![false; o.cells.len()];
    seen[start] = true;
    let mut queue = std::collections::VecDeque::from([start]);
    let (mut best, mut best_d) = (start, Real::INFINITY);
    while let Some(i) = queue.pop_front() {
        let (x, y) = (i % o.nx, i / o.nx);
        let d = (o.center(x, y) - b).length_squared();
        if d < best_d {
            (best, best_d) = (i, d);
        }
        for &(dx, dy, _) in &NEIGHBOURS {
            let (qx, qy) = (x as i64 + dx, y as i64 + dy);
            if qx < 0 || qy < 0 || qx >= o.nx as i64 || qy >= o.ny as i64 {
                continue;
            }
            let j = qy as usize * o.nx + qx as usize;
            if !o.cells[j] && !seen[j] {
                seen[j] = true;
                queue.push_back(j);
            }
        }
    }
    Some(o.center(best % o.nx, best / o.nx))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Aabb, v2};
    use crate::world::{Obstacle, World};

    fn spec(need: Real) -> SearchSpec {
        SearchSpec {
            need,
            prefer: 1.0,
            weight: 2.0,
            relax_radius: 0.0,
            near_need: 0.0,
            slack: 0.0,
        }
    }

    /// A 10 × 6 m box with a wall across x = 5 from the bottom up to `top`.
    fn walled(top: Real) -> World {
        let wall = Obstacle::Wall {
            points: vec![v2(5.0, 0.0), v2(5.0, top)],
            thickness: 0.1,
        };
        World::new(Aabb::from_corners(v2(0.0, 0.0), v2(10.0, 6.0)), &[wall])
    }

    /// One labelling answers what `widest` answers pair by pair: start and
    /// goal connected at a width above zero. Random posts and walls, some
    /// closing the box off into pockets; random pairs, ends inside
    /// obstacles included.
    #[test]
    fn components_agree_with_widest_on_random_worlds() {
        let mut rng = crate::rng::Rng::new(11);
        let (mut same, mut apart) = (0, 0);
        for _ in 0..6 {
            let mut obs = Vec::new();
            for _ in 0..12 {
                obs.push(Obstacle::Circle {
                    center: v2(rng.range(0.0, 10.0), rng.range(0.0, 6.0)),
                    radius: rng.range(0.1, 0.6),
                });
            }
            for _ in 0..3 {
                let x = rng.range(1.0, 9.0);
                obs.push(Obstacle::Wall {
                    points: vec![v2(x, -1.0), v2(x + rng.range(-1.0, 1.0), 7.0)],
                    thickness: 0.1,
                });
            }
            let w = World::new(Aabb::from_corners(v2(0.0, 0.0), v2(10.0, 6.0)), &obs);
            let g = ClearanceGrid::build(&w, 0.1, 0.5);
            let labels = components(&g);
            for _ in 0..40 {
                let a = v2(rng.range(0.0, 10.0), rng.range(0.0, 6.0));
                let b = v2(rng.range(0.0, 10.0), rng.range(0.0, 6.0));
                let joined = same_component(&g, &labels, a, b);
                assert_eq!(joined, widest(&g, a, b, &spec(0.1)).is_some(), "{a} {b}");
                if joined {
                    same += 1;
                } else {
                    apart += 1;
                }
            }
        }
        assert!(same > 20 && apart > 20, "{same} joined, {apart} apart");
    }

    #[test]
    fn a_route_goes_around_a_wall_and_keeps_its_margin() {
        let w = walled(4.0);
        let g = ClearanceGrid::build(&w, 0.05, 1.0);
        let path = astar(
            &g,
            v2(1.0, 1.0),
            v2(9.0, 1.0),
            &spec(0.4),
            &Penalties::default(),
        )
        .expect("a route around the wall");
        let path = smooth(&g, &path, 1.0);
        // It passes above the wall's end …
        assert!(path.iter().any(|p| p.y > 4.3), "{path:?}");
        // … and never closer to anything than the margin.
        for s in path.windows(2) {
            assert!(g.along(s[0], s[1]) >= 0.4 - 1e-9, "{s:?}");
        }
    }

    #[test]
    fn no_route_through_a_gap_narrower_than_needed_and_the_gap_is_named() {
        // Gap between the wall's end (4.05 with its thickness) and the top (6): 1.95 m.
        let w = walled(5.3);
        let g = ClearanceGrid::build(&w, 0.05, 1.0);
        assert!(
            astar(
                &g,
                v2(1.0, 1.0),
                v2(9.0, 1.0),
                &spec(0.4),
                &Penalties::default()
            )
            .is_none()
        );
        let b = widest(&g, v2(1.0, 1.0), v2(9.0, 1.0), &spec(0.4)).expect("a free path exists");
        // The real gap is 6 − 5.35 = 0.65 m wide, at x = 5 above the wall.
        assert!((b.at.x - 5.0).abs() < 0.3 && b.at.y > 5.3, "{b:?}");
        assert!(b.width <= 0.65 + 1e-9 && b.width > 0.65 - 0.1, "{b:?}");
        // With a smaller need the route exists.
        assert!(
            astar(
                &g,
                v2(1.0, 1.0),
                v2(9.0, 1.0),
                &spec(0.25),
                &Penalties::default()
            )
            .is_some()
        );
    }

    #[test]
    fn a_walled_in_goal_has_no_path_at_all() {
        let ring = Obstacle::Wall {
            points: vec![
                v2(7.0, 2.0),
                v2(9.0, 2.0),
                v2(9.0, 4.0),
                v2(7.0, 4.0),
                v2(7.0, 2.0),
            ],
            thickness: 0.1,
        };
        let w = World::new(Aabb::from_corners(v2(0.0, 0.0), v2(10.0, 6.0)), &[ring]);
        let g = ClearanceGrid::build(&w, 0.05, 1.0);
        assert!(widest(&g, v2(1.0, 1.0), v2(8.0, 3.0), &spec(0.4)).is_none());
    }

    #[test]
    fn penalties_divert_the_route() {
        // Two ways around a central block; a penalty on the lower one
        // sends the route over the top.
        let block = Obstacle::Rectangle {
            center: v2(5.0, 3.0),
            size: v2(2.0, 2.0),
            angle: 0.0,
        };
        let w = World::new(Aabb::from_corners(v2(0.0, 0.0), v2(10.0, 6.0)), &[block]);
        let g = ClearanceGrid::build(&w, 0.05, 1.0);
        let (a, b) = (v2(1.0, 2.9), v2(9.0, 2.9));
        let free = astar(&g, a, b, &spec(0.4), &Penalties::default()).unwrap();
        let below = free.iter().any(|p| p.y < 2.0);
        let pen = Penalties {
            discs: vec![(v2(5.0, if below { 1.0 } else { 5.0 }), 1.0)],
            factor: 10.0,
        };
        let other = astar(&g, a, b, &spec(0.4), &pen).unwrap();
        assert_ne!(below, other.iter().any(|p| p.y < 2.0));
    }
}
