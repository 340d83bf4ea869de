//! The route check and the plan it keeps (world and routes) for the build.

use super::*;
use crate::guidance::{ClearanceGrid, GuidanceMode, NoRoute, RouteGuide, SearchSpec};
use crate::math::Vec2;
use crate::world::World;
use std::sync::Arc;

/// [`validate`], then — when that finds nothing and the scenario's
/// guidance plans routes — whether a route exists at the formation's
/// smallest admissible width ([`route_problems`]). What `run`, `validate`
/// and `compare` check after command-line overrides.
pub fn check(sc: &Scenario) -> Vec<Problem> {
    match check_plan(sc) {
        Ok(_) => Vec::new(),
        Err(problems) => problems,
    }
}

/// What [`check_plan`] built for a scenario that passed: its world and
/// every group's route (`None` without route guidance), which
/// [`Scenario::build_planned`] reuses instead of building the world and
/// planning the routes again.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The scene that runs ([`Scenario::perturbed`] of the one checked).
    pub(super) scenario: Scenario,
    pub(super) world: Arc<World>,
    pub(super) guides: Vec<Option<RouteGuide>>,
}

impl Plan {
    /// The world the check built.
    pub fn world(&self) -> &Arc<World> {
        &self.world
    }
    /// Group `g`'s route as planned by the check (`None` without route
    /// guidance).
    pub fn guide(&self, g: usize) -> Option<&RouteGuide> {
        self.guides.get(g).and_then(Option::as_ref)
    }
}

/// [`check`], keeping what it built: `Ok` with the world and the routes
/// when there is no problem, else every problem (the same verdicts and
/// messages as [`check`], which calls this).
pub fn check_plan(sc: &Scenario) -> Result<Plan, Vec<Problem>> {
    let (problems, world) = validate_built(sc);
    match world {
        Some(w) if problems.is_empty() => plan_on(sc, Arc::new(w), &|_, _| {}),
        _ => Err(problems),
    }
}

/// What route planning reports as it goes: `(searches done, searches in
/// all)`, once with 0 done when the searches start and then after each
/// one, from any thread (the counts only grow; the routes do not depend
/// on it). Thousands of groups on a large map take minutes; a front end
/// shows this as progress ([`Scenario::prepare_observed`]).
pub type OnRoutes<'a> = dyn Fn(usize, usize) + Sync + 'a;

/// The route check of a valid scenario on `world` (its world, as
/// [`validate`] built it): the plan, or the route problems.
pub(super) fn plan_on(
    sc: &Scenario,
    world: Arc<World>,
    on_routes: &OnRoutes<'_>,
) -> Result<Plan, Vec<Problem>> {
    let (guides, problems) = plan_routes(sc, &world, on_routes);
    if !problems.is_empty() {
        return Err(problems);
    }
    Ok(Plan {
        scenario: sc.perturbed(),
        world,
        guides,
    })
}

/// Whether a valid scenario's formation has a route from its start to its
/// goal (empty when it has, or when guidance is off): a problem naming
/// where the way is blocked and how wide the narrowest gap is.
pub fn route_problems(sc: &Scenario) -> Vec<Problem> {
    plan_routes(sc, &Arc::new(build_world(sc)), &|_, _| {}).1
}

/// Each group of a valid scenario's route on its `world` (`Some` for the
/// route-guided groups whose route was planned) and the problems of
/// [`route_problems`]; the searches' progress goes to `on_routes`.
fn plan_routes(
    sc: &Scenario,
    world: &World,
    on_routes: &OnRoutes<'_>,
) -> (Vec<Option<RouteGuide>>, Vec<Problem>) {
    let groups = sc.groups();
    let mut guides: Vec<Option<RouteGuide>> = Vec::with_capacity(groups.len());
    let mut grids: Vec<((u64, u64), Arc<ClearanceGrid>)> = Vec::new();
    // Components of each clearance raster, computed once it is needed.
    let mut labels: Vec<(Arc<ClearanceGrid>, Vec<u32>)> = Vec::new();
    let mut out = Vec::new();
    // First, serially: each group's raster (shared between groups of one
    // robot size) and whether it needs a route search at all.
    let mut searches: Vec<(usize, Arc<ClearanceGrid>)> = Vec::new();
    for (gi, g) in groups.iter().enumerate() {
        guides.push(None);
        let grid = g.clearance_grid(world, &mut grids);
        let start = vec(g.start.position);
        let goal = vec(g.goal.position);
        if g.guidance.mode != GuidanceMode::Route {
            // Every leg (start, waypoints, goal) connected at a width above
            // zero: widest() would find a bottleneck, so no problem, without
            // planning a route per group (a 100,000-agent swarm has 2,000).
            let k = match labels.iter().position(|(gr, _)| Arc::ptr_eq(gr, &grid)) {
                Some(k) => k,
                None => {
                    labels.push((grid.clone(), crate::guidance::search::components(&grid)));
                    labels.len() - 1
                }
            };
            let stops: Vec<Vec2> = std::iter::once(start)
                .chain(g.waypoints().iter().map(|&w| vec(w)))
                .chain(std::iter::once(goal))
                .collect();
            let lab = &labels[k].1;
            if stops
                .windows(2)
                .all(|w| crate::guidance::search::same_component(&grid, lab, w[0], w[1]))
            {
                continue;
            }
        }
        searches.push((gi, grid));
    }
    // Then the searches, in parallel (each reads only its raster; results
    // in group order whatever the thread count), and their outcomes in
    // group order.
    use rayon::prelude::*;
    let done = std::sync::atomic::AtomicUsize::new(0);
    on_routes(0, searches.len());
    let found: Vec<_> = searches
        .par_iter()
        .map(|(gi, grid)| {
            let g = &groups[*gi];
            let found = g.route_guide(grid.clone(), vec(g.start.position), vec(g.goal.position));
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            on_routes(k, searches.len());
            found
        })
        .collect();
    for ((gi, _), found) in searches.iter().zip(found) {
        let g = &groups[*gi];
        let (start, goal) = (vec(g.start.position), vec(g.goal.position));
        // Without route guidance a narrow way is the reactive method's to
        // find (or not), but a start or goal walled in is never reachable.
        if g.guidance.mode != GuidanceMode::Route {
            if let Err(e) = found
                && e.bottleneck.is_none()
            {
                out.push(Problem {
                    path: format!("{}goal.position", g.path),
                    line: None,
                    message: format!(
                        "the start [{:.2}, {:.2}] and the goal [{:.2}, {:.2}] are not connected at all: one of them is walled in",
                        start.x, start.y, goal.x, goal.y
                    ),
                    hint: "open a way between them, or move the start or the goal".into(),
                });
            }
            continue;
        }
        match found {
            Ok(guide) => guides[*gi] = Some(guide),
            Err(e) => out.push(route_problem(g, &e)),
        }
    }
    (guides, out)
}

/// A group's route that cannot be planned, as a problem at its goal.
pub(super) fn route_problem(g: &ResolvedGroup, e: &NoRoute) -> Problem {
    let shrink = if g.guidance.route_half_width.is_some() {
        "guidance.route_half_width, guidance.margin"
    } else {
        "formation.b_f, method.mdrrf.morph.floor_frac, guidance.margin"
    };
    Problem {
        path: format!("{}goal.position", g.path),
        line: None,
        message: e.to_string(),
        hint: format!(
            "widen the passage, move the start or goal, or shrink the formation ({shrink}); `--guidance none` (or [guidance] mode = \"none\") runs the paper's reactive mode without a route"
        ),
    }
}

impl ResolvedGroup {
    /// The clearance grid this group's route search needs, shared with
    /// groups that need the same one (`cache`).
    pub(super) fn clearance_grid(
        &self,
        world: &World,
        cache: &mut Vec<((u64, u64), Arc<ClearanceGrid>)>,
    ) -> Arc<ClearanceGrid> {
        let need = self.route_search().need;
        let key = (self.guidance.resolution.to_bits(), need.to_bits());
        if let Some((_, g)) = cache.iter().find(|(k, _)| *k == key) {
            return g.clone();
        }
        let g = Arc::new(ClearanceGrid::build(world, self.guidance.resolution, need));
        cache.push((key, g.clone()));
        g
    }

    /// The formation's smallest admissible half-width a route must leave
    /// room for, m: `guidance.route_half_width`, or — unset — the MDRRF
    /// side nodes' floor plus the morphing margin,
    /// `floor_frac`·min(a_f, b_f) + m_c of `method.mdrrf.morph`.
    pub fn route_half_width(&self) -> f64 {
        match self.guidance.route_half_width {
            Some(w) => w,
            None => {
                let (a_f, b_f) = self.size();
                let morph = &self.method.mdrrf.morph;
                morph.floor_frac * a_f.min(b_f) + morph.m_c
            }
        }
    }

    /// The route search this group's formation needs: clearance at least
    /// its smallest admissible half-width ([`ResolvedGroup::route_half_width`])
    /// plus `guidance.margin`, preferring the nominal half-width b_f. One
    /// rule for every method, so all follow the same route.
    pub fn route_search(&self) -> SearchSpec {
        let (a_f, b_f) = self.size();
        SearchSpec {
            need: self.route_half_width() + self.guidance.margin,
            prefer: b_f,
            weight: self.guidance.clearance_weight,
            relax_radius: a_f.max(b_f),
            near_need: self.robot.body_reach(),
            slack: 0.5 * self.guidance.resolution,
        }
    }

    /// Plans this group's route from `start` to `goal` (m) on `grid`,
    /// through the optional waypoints ([`ResolvedGroup::waypoints`]).
    pub fn route_guide(
        &self,
        grid: Arc<ClearanceGrid>,
        start: Vec2,
        goal: Vec2,
    ) -> Result<RouteGuide, NoRoute> {
        let (a_f, b_f) = self.size();
        let gp = &self.guidance;
        let lookahead = if gp.lookahead > 0.0 {
            gp.lookahead
        } else {
            a_f
        };
        let corridor = if gp.corridor > 0.0 {
            gp.corridor
        } else {
            a_f.max(b_f)
        };
        let via = self.waypoints().iter().map(|&w| vec(w)).collect();
        RouteGuide::new(
            grid,
            self.route_search(),
            gp.clone(),
            lookahead,
            corridor,
            start,
            via,
            goal,
        )
    }
}

/// The least time limit a scene's derived limit gives, s (the fixed limit
/// scenarios had before it was derived; short scenes keep it).
pub const TIME_LIMIT_FLOOR_S: f64 = 600.0;
/// Route lengths' worth of travel time a derived time limit allows.
pub const TIME_LIMIT_TRAVEL_FACTOR: f64 = 2.5;
/// Time a derived limit adds for the goal layout beyond 2·(a_f + b_f)/v_a, s.
pub const TIME_LIMIT_LAYOUT_S: f64 = 60.0;

impl Scenario {
    /// The time limit in force, s: `time_limit`, or — unset — the one
    /// [`Scenario::derived_time_limit`] gives for the straight ways (a
    /// prepared scene, [`Scenario::prepare`], has it set from its routes).
    pub fn time_limit_s(&self) -> f64 {
        self.time_limit
            .unwrap_or_else(|| self.derived_time_limit(&[]))
    }

    /// The time limit that follows the scene (ALGORITHM §7c), s: per group
    /// g, with L its route's length (`routes[g]`; `None` or missing: the
    /// straight way from the start through the waypoints to the goal),
    /// v_f and v_a its formation and agent speeds and (a_f, b_f) its
    /// formation's semi-axes, T_g = 2.5·L/v_f + 2·(a_f + b_f)/v_a + 60 s;
    /// the limit is the largest T_g, at least 600 s, rounded up to 10 s.
    pub fn derived_time_limit(&self, routes: &[Option<f64>]) -> f64 {
        let most = self
            .groups()
            .iter()
            .enumerate()
            .map(|(i, g)| {
                let length = routes.get(i).copied().flatten().unwrap_or_else(|| {
                    let stops: Vec<Vec2> = std::iter::once(vec(g.start.position))
                        .chain(g.waypoints().iter().map(|&w| vec(w)))
                        .chain(std::iter::once(vec(g.goal.position)))
                        .collect();
                    stops.windows(2).map(|w| (w[1] - w[0]).length()).sum()
                });
                let (v_f, v_a) = g.speeds();
                let (a_f, b_f) = g.size();
                TIME_LIMIT_TRAVEL_FACTOR * length / v_f.max(1e-6)
                    + 2.0 * (a_f + b_f) / v_a.max(1e-6)
                    + TIME_LIMIT_LAYOUT_S
            })
            .fold(TIME_LIMIT_FLOOR_S, f64::max);
        ((most / 10.0).ceil() * 10.0).min(1e6)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s_bend_map() -> String {
        format!(
            "{}/../../scenarios/maps/s-bend.yaml",
            env!("CARGO_MANIFEST_DIR")
        )
    }

    /// ALGORITHM §7c: a scene without `time_limit` gets one from its route
    /// (2.5·L/v_f + 2·(a_f + b_f)/v_a + 60 s, at least 600 s, up to 10 s),
    /// per method's speeds; an explicit one wins.
    #[test]
    fn time_limit_follows_the_route_unless_given() {
        let map = s_bend_map();
        let src = Source::Map {
            map: map.clone(),
            start: ([0.8, 1.05], None),
            goal: ([10.5, 7.85], None),
        };
        let mut limits = Vec::new();
        for method in ["mdrrf-ls", "mdrrf-cc"] {
            let o = Overrides {
                method: Some(method.into()),
                ..Overrides::default()
            };
            let p = Scenario::prepare(&src, &o).unwrap();
            let g = &p.scenario.groups()[0];
            let length = p.plan.guide(0).unwrap().route().length();
            assert!(length > 25.0, "the S-bend's route is long: {length}");
            let (v_f, v_a) = g.speeds();
            let (a_f, b_f) = g.size();
            let want = 2.5 * length / v_f + 2.0 * (a_f + b_f) / v_a + 60.0;
            let got = p.scenario.time_limit.expect("set by prepare");
            assert!(
                got >= want && got < want + 10.0,
                "{method}: {got} vs {want}"
            );
            assert_eq!(got % 10.0, 0.0);
            assert_eq!(p.scenario.time_limit_s(), got);
            limits.push(got);
        }
        // The slower method gets the longer limit; both above the old 600 s.
        assert!(limits[1] > limits[0] && limits[0] > 600.0, "{limits:?}");
        // A short way keeps the floor.
        let short = Source::Map {
            map: map.clone(),
            start: ([0.8, 1.05], None),
            goal: ([3.0, 1.05], None),
        };
        let p = Scenario::prepare(&short, &Overrides::default()).unwrap();
        assert_eq!(p.scenario.time_limit, Some(TIME_LIMIT_FLOOR_S));
        // An explicit limit wins, and so does the one a file writes.
        let text = format!(
            "time_limit = 123.0\n[world]\nmap = \"{map}\"\n[start]\nposition = [0.8, 1.05]\n[goal]\nposition = [10.5, 7.85]\n"
        );
        let src = Source::Text {
            text,
            label: "t.toml".into(),
            base: None,
        };
        let p = Scenario::prepare(&src, &Overrides::default()).unwrap();
        assert_eq!(p.scenario.time_limit, Some(123.0));
        assert!(p.scenario.to_toml().contains("time_limit = 123.0"));
    }

    fn corridor() -> Scenario {
        load("corridor").expect("built-in").0
    }

    /// Unset, `guidance.route_half_width` is the width derived from
    /// `method.mdrrf.morph` (bit for bit the search of before the key);
    /// written, it is every method's route width and morph no longer counts.
    #[test]
    fn route_half_width_sets_every_methods_route_search() {
        let sc = corridor();
        let g = &sc.groups()[0];
        assert_eq!(g.guidance.route_half_width, None);
        let (a_f, b_f) = g.size();
        let morph = &g.method.mdrrf.morph;
        let derived = morph.floor_frac * a_f.min(b_f) + morph.m_c + g.guidance.margin;
        let spec = g.route_search();
        assert_eq!(spec.need.to_bits(), derived.to_bits());
        assert_eq!(g.route_half_width() + g.guidance.margin, spec.need);

        // The derived value written out gives the same search and run.
        let mut same = sc.clone();
        same.guidance.route_half_width = Some(g.route_half_width());
        assert_eq!(same.groups()[0].route_search(), spec);
        let (a, b) = (sc.build().expect("builds"), same.build().expect("builds"));
        assert_eq!(a.state_hash(), b.state_hash());

        // Another value changes the need of every method, and only the need.
        let mut set = sc.clone();
        set.guidance.route_half_width = Some(0.25);
        set.method.mdrrf.morph.m_c = 0.3;
        for m in crate::methods::METHODS {
            set.method.name = m.name.into();
            let s = set.groups()[0].route_search();
            assert_eq!(s.need, 0.25 + set.guidance.margin, "{}", m.name);
            assert_eq!(
                SearchSpec {
                    need: spec.need,
                    ..s
                },
                spec,
                "{}",
                m.name
            );
        }

        // Wider than the 1.2 m tunnel allows: no route, and the hint names
        // the key that set the width.
        let mut wide = sc.clone();
        wide.guidance.route_half_width = Some(0.5);
        let problems = check(&wide);
        assert_eq!(problems.len(), 1, "{problems:?}");
        assert!(problems[0].message.contains("needs 1.40 m"), "{problems:?}");
        assert!(
            problems[0].hint.contains("guidance.route_half_width"),
            "{problems:?}"
        );
        assert!(check(&sc).is_empty());
    }
}
