//! Route guidance (beyond the paper; ALGORITHM §7b): a route for each
//! group's centre through free space inflated by the formation's smallest
//! admissible half-width plus a margin, and a moving look-ahead point on it.
//!
//! The layer sits apart from the group methods, as RVO2 keeps its roadmap
//! apart from local avoidance: a method is only told where to head (the
//! look-ahead point replaces the goal in its goal direction ĝ_f), so MDRRF
//! still senses, morphs, contracts and steers exactly as the paper says.
//!
//! - [`clearance`] — any [`FreeSpace`] (the polygon world, ROS maps
//!   included as their cells' rectangles) rasterised, and its clearance by a distance
//!   transform.
//! - [`search`] — clearance-weighted A* on that grid, line-of-sight
//!   smoothing, and the widest path that names the narrowest gap when there
//!   is no route.
//! - [`Route`] and [`RouteGuide`] — the route polyline, the group's
//!   progress along it, the look-ahead point, and re-planning when progress
//!   stalls or the group leaves the route's corridor.

pub mod clearance;
pub mod search;

pub use clearance::{ClearanceGrid, FreeSpace, Occupancy};
pub use search::{Bottleneck, Penalties, SearchSpec};

use crate::math::{Real, Vec2};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Whether groups follow a route (`[guidance] mode`).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema, Default,
)]
#[serde(rename_all = "kebab-case")]
pub enum GuidanceMode {
    /// Plan a route and follow its look-ahead point (default).
    #[default]
    Route,
    /// The paper's pure reactive mode: head for the goal's bearing.
    None,
}

crate::declare_params! {
    /// Route-guidance parameters (`[guidance]` in scenario files).
    #[serde(deny_unknown_fields, default)]
    pub struct GuidanceParams {
        /// `"route"` (default) or `"none"` (the paper's goal-bearing mode).
        mode: GuidanceMode = GuidanceMode::Route;
        /// Cell side of the planning raster (coarsened automatically above
        /// 4·10⁶ cells).
        resolution: Real = 0.05, unit "m", ge 0.01, le 1;
        /// Clearance kept beyond the formation's smallest admissible
        /// half-width (measured: 15 agents lose agents in passages narrower
        /// than about 1.0–1.1 m over several metres, so the default route
        /// needs 2·(0.3 + 0.2) = 1.0 m).
        margin: Real = 0.2, unit "m", ge 0, le 5;
        /// Look-ahead distance along the route; 0 means the formation's
        /// semi-axis a_f.
        lookahead: Real = 0.0, unit "m", ge 0, le 100;
        /// Extra cost per metre of route at zero clearance, relative to the
        /// nominal half-width b_f (keeps routes centred in corridors).
        clearance_weight: Real = 2.0, unit "1", ge 0, le 100;
        /// Re-plan when progress along the route stays below `stall_progress`
        /// for this long.
        stall_time: Real = 10.0, unit "s", gt 0, le 1e4;
        /// Least progress along the route over `stall_time`.
        stall_progress: Real = 0.05, unit "m", ge 0, le 100;
        /// Re-plan when the group's centre strays farther than this from the
        /// route; 0 means max(a_f, b_f).
        corridor: Real = 0.0, unit "m", ge 0, le 100;
        /// Most re-plans per group in a run.
        max_replans: u32 = 20, unit "count", ge 0, le 1000;
        /// Route width: the formation's smallest admissible half-width, so
        /// that every method's route search needs clearance this + `margin`
        /// (twice that: the narrowest passage a route takes). Unset, it is
        /// derived from `[method.mdrrf.morph]` as `floor_frac`·min(a_f, b_f)
        /// + `m_c` (the fully contracted MDRRF formation's half-width; 0.3 m
        /// for the paper's formation), whatever the method.
        [serde(skip_serializing_if = "Option::is_none")]
        route_half_width: Option<Real> = None
            => "floor_frac·min(a_f, b_f) + m_c of [method.mdrrf.morph]",
            unit "m", gt 0, le 50;
        /// Optional guide path: waypoints [x, y] (m) the route passes through
        /// in order before the goal (without a route, `mdrrf-ls` and
        /// `mdrrf-cc` head for them in turn). Default none. Replaces the
        /// deprecated `method.mdrrf.waypoints`, which is still read (with a
        /// warning) when this is not set; setting both is an error.
        [serde(skip_serializing_if = "Vec::is_empty")]
        waypoints: Vec<[Real; 2]> = Vec::new();
    }
}

/// A route polyline with its arc lengths.
#[derive(Clone, Debug, PartialEq)]
pub struct Route {
    pts: Vec<Vec2>,
    cum: Vec<Real>,
}

impl Route {
    /// A route through `pts` (≥ 1 point), m.
    pub fn new(pts: Vec<Vec2>) -> Self {
        let mut cum = Vec::with_capacity(pts.len());
        let mut s = 0.0;
        for (i, p) in pts.iter().enumerate() {
            if i > 0 {
                s += (*p - pts[i - 1]).length();
            }
            cum.push(s);
        }
        Self { pts, cum }
    }
    /// The vertices, m.
    pub fn points(&self) -> &[Vec2] {
        &self.pts
    }
    /// Total length, m.
    pub fn length(&self) -> Real {
        self.cum.last().copied().unwrap_or(0.0)
    }
    /// The point at arc length `s` (clamped to the route), m.
    pub fn point_at(&self, s: Real) -> Vec2 {
        if self.pts.len() < 2 {
            return self.pts[0];
        }
        let s = s.clamp(0.0, self.length());
        let k = self
            .cum
            .partition_point(|&c| c <= s)
            .clamp(1, self.pts.len() - 1);
        let (a, b) = (self.pts[k - 1], self.pts[k]);
        let l = self.cum[k] - self.cum[k - 1];
        if l <= 0.0 {
            b
        } else {
            a + (b - a) * ((s - self.cum[k - 1]) / l)
        }
    }
    /// The arc length of the point of the route nearest `p` among arc
    /// lengths in [lo, hi], and the distance to it (m). Ties go to the
    /// earlier segment.
    pub fn project(&self, p: Vec2, lo: Real, hi: Real) -> (Real, Real) {
        let (mut best_s, mut best_d) = (lo.clamp(0.0, self.length()), Real::INFINITY);
        if self.pts.len() < 2 {
            return (0.0, (p - self.pts[0]).length());
        }
        for k in 1..self.pts.len() {
            let (s0, s1) = (self.cum[k - 1], self.cum[k]);
            if s1 < lo || s0 > hi {
                continue;
            }
            let (a, b) = (self.pts[k - 1], self.pts[k]);
            let l = s1 - s0;
            let t = if l > 0.0 {
                ((p - a).dot(b - a) / (l * l)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let s = (s0 + t * l).clamp(lo.max(s0), hi.min(s1));
            let d = (p - self.point_at(s)).length();
            if d < best_d {
                best_d = d;
                best_s = s;
            }
        }
        (best_s, best_d)
    }
}

/// Why no route exists.
#[derive(Clone, Debug, PartialEq)]
pub struct NoRoute {
    /// Where the leg that failed starts and ends, m.
    pub from: Vec2,
    /// End of the failed leg, m.
    pub to: Vec2,
    /// Clearance a route needs, m.
    pub need: Real,
    /// The narrowest point of the widest way, or `None` when no free way
    /// connects the two at all.
    pub bottleneck: Option<Bottleneck>,
    /// When no free way connects them: the point of the start's free
    /// region nearest the goal, where that region is closed off, m
    /// ([`search::reach_end`]).
    pub closed_at: Option<Vec2>,
}

impl std::fmt::Display for NoRoute {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.bottleneck {
            Some(b) => write!(
                f,
                "no route for the formation from [{:.2}, {:.2}] to [{:.2}, {:.2}]: the way is blocked near [{:.2}, {:.2}], where the widest gap is about {:.2} m and the formation needs {:.2} m (its smallest admissible width plus the margin)",
                self.from.x,
                self.from.y,
                self.to.x,
                self.to.y,
                b.at.x,
                b.at.y,
                b.width,
                2.0 * self.need
            ),
            None => {
                write!(
                    f,
                    "no route for the formation from [{:.2}, {:.2}] to [{:.2}, {:.2}]: no free way connects them at all",
                    self.from.x, self.from.y, self.to.x, self.to.y
                )?;
                match self.closed_at {
                    Some(p) => write!(
                        f,
                        "; the way is blocked near [{:.2}, {:.2}], where the free space around the start ends closest to the goal",
                        p.x, p.y
                    ),
                    None => write!(f, " (one of them is walled in)"),
                }
            }
        }
    }
}

/// Plans a route from `from` through `via` (in order) to `to` on `grid`.
pub fn plan(
    grid: &ClearanceGrid,
    from: Vec2,
    via: &[Vec2],
    to: Vec2,
    spec: &SearchSpec,
    pen: &Penalties,
) -> Result<Route, NoRoute> {
    let mut pts = vec![from];
    let stops: Vec<Vec2> = via.iter().copied().chain(std::iter::once(to)).collect();
    let mut a = from;
    for &b in &stops {
        let Some(cells) = search::astar(grid, a, b, spec, pen) else {
            return Err(NoRoute {
                from: a,
                to: b,
                need: spec.need,
                bottleneck: search::widest(grid, a, b, spec),
                closed_at: search::reach_end(grid, a, b),
            });
        };
        let leg = search::smooth(grid, &cells, spec.prefer);
        pts.extend_from_slice(&leg[1..]);
        a = b;
    }
    Ok(Route::new(pts))
}

/// A route as planned at time `t` (s), for recording and pictures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RouteSample {
    /// Time the route was planned, s.
    pub t: Real,
    /// Group index.
    pub group: usize,
    /// Vertices, m.
    pub points: Vec<Vec2>,
}

/// What a group's guidance did over a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RouteStats {
    /// Length of the first route, m.
    pub route_length: Real,
    /// Re-plans because progress stalled.
    pub replans_stalled: u32,
    /// Re-plans because the group left the route's corridor.
    pub replans_strayed: u32,
}

/// One group's route and its progress along it.
#[derive(Clone, Debug)]
pub struct RouteGuide {
    grid: Arc<ClearanceGrid>,
    spec: SearchSpec,
    p: GuidanceParams,
    lookahead: Real,
    corridor: Real,
    via: Vec<Vec2>,
    goal: Vec2,
    route: Route,
    s: Real,
    checkpoint: (Real, Real),
    last_replan: Real,
    pen: Penalties,
    stats: RouteStats,
    log: Vec<(Real, Vec<Vec2>)>,
}

impl RouteGuide {
    /// Whether two guides are in the same state: same parameters, route,
    /// progress, penalties, statistics and log (the clearance grid is
    /// fixed setup, built from the world: not compared).
    pub fn same_state(&self, o: &RouteGuide) -> bool {
        self.spec == o.spec
            && self.p == o.p
            && self.lookahead.to_bits() == o.lookahead.to_bits()
            && self.corridor.to_bits() == o.corridor.to_bits()
            && self.via == o.via
            && self.goal == o.goal
            && self.route == o.route
            && self.s.to_bits() == o.s.to_bits()
            && self.checkpoint == o.checkpoint
            && self.last_replan.to_bits() == o.last_replan.to_bits()
            && self.pen == o.pen
            && self.stats == o.stats
            && self.log == o.log
    }
    /// Plans the first route from `start` through `via` to `goal`.
    /// `lookahead` and `corridor` (m) are the values in force (the
    /// parameters' zeros already replaced by the formation's size).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        grid: Arc<ClearanceGrid>,
        spec: SearchSpec,
        p: GuidanceParams,
        lookahead: Real,
        corridor: Real,
        start: Vec2,
        via: Vec<Vec2>,
        goal: Vec2,
    ) -> Result<Self, NoRoute> {
        let route = plan(&grid, start, &via, goal, &spec, &Penalties::default())?;
        let stats = RouteStats {
            route_length: route.length(),
            ..RouteStats::default()
        };
        Ok(Self {
            grid,
            spec,
            lookahead,
            corridor,
            via,
            goal,
            log: vec![(0.0, route.points().to_vec())],
            route,
            s: 0.0,
            checkpoint: (0.0, 0.0),
            last_replan: 0.0,
            pen: Penalties {
                discs: Vec::new(),
                factor: 8.0,
            },
            stats,
            p,
        })
    }

    /// The current route.
    pub fn route(&self) -> &Route {
        &self.route
    }
    /// Progress along the current route, m.
    pub fn progress(&self) -> Real {
        self.s
    }
    /// What the guidance did so far.
    pub fn stats(&self) -> RouteStats {
        self.stats
    }
    /// Every route planned so far, with the time it was planned (s).
    pub fn log(&self) -> &[(Real, Vec<Vec2>)] {
        &self.log
    }

    /// Advances the group's progress to its centre `center` at time `t` (s),
    /// re-planning when needed, and returns the look-ahead point (the goal
    /// itself once the route's end is within the look-ahead), m.
    pub fn update(&mut self, center: Vec2, t: Real) -> Vec2 {
        let (s, d) = self.route.project(center, self.s - 1.0, self.s + 3.0);
        self.s = self.s.max(s);
        let remaining = self.route.length() - self.s;
        let replans = self.stats.replans_stalled + self.stats.replans_strayed;
        if remaining > self.lookahead && replans < self.p.max_replans {
            if d > self.corridor && t - self.last_replan >= 2.0 {
                self.stats.replans_strayed += 1;
                self.replan(center, t);
            } else if t - self.checkpoint.0 >= self.p.stall_time {
                if self.s - self.checkpoint.1 < self.p.stall_progress {
                    self.stats.replans_stalled += 1;
                    // The stall spot costs more within the corridor's radius.
                    self.pen.discs.push((center, self.corridor));
                    self.replan(center, t);
                }
                self.checkpoint = (t, self.s);
            }
        }
        self.aim_at(self.s)
    }

    fn replan(&mut self, from: Vec2, t: Real) {
        // Waypoints already passed stay passed.
        let via = self.via_left();
        if let Ok(r) = plan(&self.grid, from, &via, self.goal, &self.spec, &self.pen) {
            self.log.push((t, r.points().to_vec()));
            self.route = r;
            self.s = 0.0;
        }
        self.checkpoint = (t, self.s);
        self.last_replan = t;
    }

    /// The waypoints still ahead of the current progress.
    fn via_left(&self) -> Vec<Vec2> {
        self.via
            .iter()
            .copied()
            .filter(|w| {
                let (sw, _) = self.route.project(*w, 0.0, self.route.length());
                sw > self.s
            })
            .collect()
    }

    fn aim_at(&self, s: Real) -> Vec2 {
        if self.route.length() - s <= self.lookahead {
            self.goal
        } else {
            self.route.point_at(s + self.lookahead)
        }
    }

    /// The look-ahead point for one agent at `p` of this group (methods
    /// that steer each agent, boids and Olfati-Saber): its own projection
    /// onto the route near the group's progress, plus the look-ahead; its
    /// own goal `own_goal` once the route's end is within the look-ahead.
    pub fn aim_for(&self, p: Vec2, own_goal: Vec2) -> Vec2 {
        let (s, _) = self.route.project(p, self.s - 3.0, self.s + 3.0);
        if self.route.length() - s <= self.lookahead {
            own_goal
        } else {
            self.route.point_at(s + self.lookahead)
        }
    }

    /// [`aim_for`](Self::aim_for)'s look-ahead point for an agent at `p`
    /// and the distance still to go from it to the agent's goal, m: along
    /// the route to its end and on to `own_goal` (0 once the aim is the
    /// goal itself). `|p − aim| + remaining` is the agent's distance to go
    /// along the route (a learning environment's progress potential).
    pub fn aim_and_remaining(&self, p: Vec2, own_goal: Vec2) -> (Vec2, Real) {
        let (s, _) = self.route.project(p, self.s - 3.0, self.s + 3.0);
        let len = self.route.length();
        if len - s <= self.lookahead {
            (own_goal, 0.0)
        } else {
            let end = self.route.point_at(len);
            let rest = len - (s + self.lookahead) + (own_goal - end).length();
            (self.route.point_at(s + self.lookahead), rest)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::v2;

    #[test]
    fn route_arc_length_and_projection() {
        let r = Route::new(vec![v2(0.0, 0.0), v2(2.0, 0.0), v2(2.0, 3.0)]);
        assert_eq!(r.length(), 5.0);
        assert_eq!(r.point_at(1.0), v2(1.0, 0.0));
        assert_eq!(r.point_at(3.0), v2(2.0, 1.0));
        assert_eq!(r.point_at(9.0), v2(2.0, 3.0));
        let (s, d) = r.project(v2(2.5, 2.0), 0.0, 5.0);
        assert!((s - 4.0).abs() < 1e-12 && (d - 0.5).abs() < 1e-12);
        // A window keeps the projection local.
        let (s, _) = r.project(v2(2.5, 2.0), 0.0, 1.5);
        assert!(s <= 1.5);
    }
}
