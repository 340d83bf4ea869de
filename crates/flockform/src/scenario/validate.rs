//! Semantic validation: every problem at once, each with its path and a
//! hint ([`validate`]).

use super::*;
use crate::geometry::polygon_area;
use crate::math::{Aabb, Pose, Real, Vec2};
use crate::methods::{frf::nominal_layout, method_names};
use crate::params::param;
use crate::world::World;
use crate::world::map::{Cell, OccupancyMap};

/// Most agents a scenario may hold, all groups together.
pub const MAX_AGENTS: usize = 100_000;

/// Most obstacles a scenario's world may hold.
pub const MAX_OBSTACLES: usize = 100_000;

/// Most points one polygon or wall may have.
pub const MAX_OBSTACLE_POINTS: usize = 20_000;

/// Most polygon and wall points in the whole world.
pub const MAX_WORLD_POINTS: usize = 1_000_000;

pub use crate::math::MAX_COORD;

/// Collects problems (without places; [`parse`] adds those). Paths get
/// `prefix` in front (a group's `groups[i].`).
struct Checker(Vec<Problem>, String);

impl Checker {
    fn new() -> Self {
        Self(Vec::new(), String::new())
    }
    fn push(
        &mut self,
        path: impl Into<String>,
        message: impl Into<String>,
        hint: impl Into<String>,
    ) {
        self.0.push(Problem {
            path: format!("{}{}", self.1, path.into()),
            line: None,
            message: message.into(),
            hint: hint.into(),
        });
    }
    /// Checks obstacle field `name` of the obstacle at `base` against its
    /// declared range ([`ObstacleFields`]).
    fn declared<T: crate::params::Numbers>(&mut self, base: &str, name: &str, v: &T) {
        if let Some(r) = &param(ObstacleFields::PARAMS, name).range {
            crate::params::check_field(&format!("{}{base}.", self.1), name, v, r, &mut self.0);
        }
    }
    /// Checks every declared range of `t` (paths `prefix` + field).
    fn params<T: Params>(&mut self, prefix: &str, t: &T) {
        t.check(&format!("{}{prefix}", self.1), &mut self.0);
    }
    /// Whether no problem has been found at `path` (under the group's prefix).
    fn ok(&self, path: &str) -> bool {
        let full = format!("{}{path}", self.1);
        !self.0.iter().any(|p| p.path == full)
    }
    fn point(&mut self, path: &str, p: [f64; 2]) -> bool {
        if !p.iter().all(|c| c.is_finite()) {
            self.push(
                path,
                format!("point [{}, {}] is not finite", p[0], p[1]),
                "write both coordinates as plain numbers",
            );
            false
        } else if p.iter().any(|c| c.abs() > MAX_COORD) {
            self.push(
                path,
                format!("point [{:e}, {:e}] is too far out", p[0], p[1]),
                format!("coordinates are metres and must lie within ±{MAX_COORD:e} m"),
            );
            false
        } else {
            true
        }
    }
}

/// Semantic validation: every problem at once. A scenario with `perturb`
/// is checked as written and, when that is sound, as perturbed
/// ([`Scenario::perturbed`]); problems of the perturbed scene say so.
pub fn validate(sc: &Scenario) -> Vec<Problem> {
    validate_built(sc).0
}

/// [`validate`], keeping the world it built for the scene that runs (the
/// perturbed one when `perturb` is set): `Some` whenever there is no
/// problem, so [`check_plan`] plans on it instead of building it again.
pub(super) fn validate_built(sc: &Scenario) -> (Vec<Problem>, Option<World>) {
    // An invalid perturbation is reported with the other top-level numbers.
    let perturb_ok = param(Scenario::PARAMS, "perturb")
        .range
        .is_some_and(|r| r.contains(sc.perturb));
    if !perturb_ok || sc.perturb == 0.0 {
        let (problems, world) = validate_geometry(sc);
        let world = world.or_else(|| problems.is_empty().then(|| build_world(sc)));
        return (problems, world);
    }
    let (base, _) = validate_geometry(&Scenario {
        perturb: 0.0,
        ..sc.clone()
    });
    if !base.is_empty() {
        return (base, None);
    }
    let perturbed = sc.perturbed();
    let (mut problems, world) = validate_geometry(&perturbed);
    let world = world.or_else(|| problems.is_empty().then(|| build_world(&perturbed)));
    for p in &mut problems {
        p.message = format!(
            "after perturbing the obstacles by up to {} m (seed {}): {}",
            sc.perturb, sc.seed, p.message
        );
        p.hint = format!("{}; or lower `perturb` or use another seed", p.hint);
    }
    (problems, world)
}

/// Every check of one (unperturbed) scene, in order: name, top-level
/// numbers, groups, step count, bounds, obstacles, then each group and
/// whether the groups start apart. Also returns the world built for the
/// group checks (`None` when an earlier check failed).
fn validate_geometry(sc: &Scenario) -> (Vec<Problem>, Option<World>) {
    let mut c = Checker::new();
    check_name(&mut c, sc);
    // The top-level numbers (dt, time_limit, stall_time, agents, perturb)
    // and each group's own `agents`, against their declared ranges.
    c.params("", sc);
    for (i, g) in sc.groups.iter().enumerate() {
        c.params(&format!("groups[{i}]."), g);
    }
    let groups = sc.groups();
    check_groups(&mut c, sc, &groups);
    if let Some(limit) = sc.time_limit
        && sc.dt.is_finite()
        && limit.is_finite()
        && sc.dt > 0.0
        && limit / sc.dt > 5.0e7
    {
        c.push(
            "time_limit",
            "more than 5·10⁷ steps",
            "raise dt or lower time_limit",
        );
    }
    let (world_ok, bounds) = check_bounds(&mut c, &sc.world);
    if !check_obstacles(&mut c, &sc.world) || c.0.len() > 50 {
        return (c.0, None);
    }
    // Each group, with its fields' paths under `groups[i].` when there are several.
    let world = (c.0.is_empty()).then(|| build_world(sc));
    for g in &groups {
        c.1 = g.path.clone();
        // On a map, a start or goal in a blocked cell is named by its cell
        // (and the layout checks that follow are skipped).
        if world_ok && let Some(Ok(map)) = scenario_map(&sc.world) {
            on_free_cells(&mut c, sc, g, &map);
        }
        validate_group(&mut c, sc, g, world_ok, bounds, world.as_ref());
        if c.0.len() > 50 {
            break;
        }
    }
    c.1.clear();
    if c.0.is_empty() && groups.len() > 1 {
        layouts_apart(&mut c, &groups, Ends::Start);
        layouts_apart(&mut c, &groups, Ends::Goal);
    }
    (c.0, world)
}

/// The name becomes part of the output folder (`out/NAME-METHOD-seedS`),
/// so it may not leave `out/` or hide in it.
fn check_name(c: &mut Checker, sc: &Scenario) {
    let name_ok = !sc.name.is_empty()
        && sc.name.len() <= 100
        && !sc.name.starts_with('.')
        && sc
            .name
            .chars()
            .all(|ch| ch.is_alphanumeric() || matches!(ch, '-' | '_' | '.' | ' '));
    if !name_ok {
        c.push(
            "name",
            format!("`{}` cannot name an output folder", sc.name.escape_debug()),
            "use 1–100 letters, digits, spaces, `-`, `_` or `.`, not starting with `.` (no `/`, `\\` or `..`)",
        );
    }
}

/// The start and goal of a single-group scenario, or the `[[groups]]`:
/// no top-level start or goal next to them, their number, their agents in
/// all and their names.
fn check_groups(c: &mut Checker, sc: &Scenario, groups: &[ResolvedGroup]) {
    if sc.groups.is_empty() {
        if sc.start.is_none() {
            c.push("start", "the scenario has no start", "add a [start] table with position = [x, y] (or [[groups]], each with its own start and goal)");
        }
        if sc.goal.is_none() {
            c.push("goal", "the scenario has no goal", "add a [goal] table with position = [x, y] (or [[groups]], each with its own start and goal)");
        }
        return;
    }
    if sc.start.is_some() || sc.goal.is_some() {
        let which = if sc.start.is_some() { "start" } else { "goal" };
        c.push(
            which,
            format!("a top-level `{which}` next to [[groups]]: each group has its own"),
            "move the start and goal into the [[groups]] entries, or remove [[groups]]",
        );
    }
    if sc.groups.len() > MAX_GROUPS {
        c.push(
            "groups",
            format!("{} groups is too many", sc.groups.len()),
            format!("use at most {MAX_GROUPS} groups"),
        );
    }
    let total: usize = groups.iter().map(|g| g.agents).sum();
    if total > MAX_AGENTS {
        c.push(
            "groups",
            format!("{total} agents in all groups together"),
            format!("use at most {MAX_AGENTS} agents in all"),
        );
    }
    for g in groups {
        let raw = &sc.groups[g.index].name;
        let ok = raw.is_empty()
            || (raw.len() <= 40
                && raw
                    .chars()
                    .all(|ch| ch.is_ascii_alphanumeric() || matches!(ch, '-' | '_')));
        if !ok {
            c.push(
                format!("groups[{}].name", g.index),
                format!("`{}` is not a usable group name", raw.escape_debug()),
                "use 1–40 ASCII letters, digits, `-` or `_`",
            );
        }
        if let Some(h) = groups[..g.index].iter().find(|h| h.name == g.name) {
            // Placed at a name that is written: a default name (`gK`, of a
            // group without `name`) has no place in the file.
            let written = |k: usize| !sc.groups[k].name.is_empty();
            let (at, other) = match (written(g.index), written(h.index)) {
                (false, true) => (h.index, g.index),
                _ => (g.index, h.index),
            };
            let why = if written(other) {
                String::new()
            } else {
                format!(" (the default name of groups[{other}], which has no `name`)")
            };
            c.push(
                format!("groups[{at}].name"),
                format!("two groups are called `{}`{why}", g.name),
                "give every group its own name",
            );
        }
    }
}

/// The world's boundary: a map's extent (no `min` or `max` next to it),
/// or `min` below and left of `max`. Returns whether the boundary is sound
/// and the boundary (a point at the origin when it is not).
fn check_bounds(c: &mut Checker, w: &WorldSpec) -> (bool, Aabb) {
    let mut world_ok = true;
    let mut bounds = Aabb::from_corners(Vec2::ZERO, Vec2::ZERO);
    match scenario_map(w) {
        Some(map) => {
            for (k, v) in [("world.min", w.min), ("world.max", w.max)] {
                if v.is_some() {
                    c.push(
                        k,
                        "a world with a `map` takes its extent from the map",
                        "remove `min` and `max` (the map's cells outside the region you want can be covered with obstacles)",
                    );
                }
            }
            match map {
                Ok(m) => bounds = m.extent(),
                Err(p) => {
                    world_ok = false;
                    c.0.push(p);
                }
            }
        }
        None => match (w.min, w.max) {
            (Some(min), Some(max)) => {
                world_ok = c.point("world.min", min) & c.point("world.max", max);
                if world_ok && (min[0] >= max[0] || min[1] >= max[1]) {
                    world_ok = false;
                    c.push(
                        "world.max",
                        "the world's max corner is not above and right of its min corner",
                        "make max[0] > min[0] and max[1] > min[1]",
                    );
                }
                bounds = Aabb::from_corners(vec(min), vec(max));
            }
            _ => {
                world_ok = false;
                let which = if w.min.is_none() { "min" } else { "max" };
                c.push(
                    "world",
                    format!("the world has no `{which}`"),
                    "give the boundary as min = [x, y] and max = [x, y], or a ROS map as map = \"MAP.yaml\"",
                );
            }
        },
    }
    (world_ok, bounds)
}

/// Number of polygon or wall points of an obstacle (0 for the others).
fn points_of(o: &ObstacleSpec) -> usize {
    match o {
        ObstacleSpec::Polygon { points } | ObstacleSpec::Wall { points, .. } => points.len(),
        _ => 0,
    }
}

/// Every obstacle's shape and numbers. `false` when the world holds too
/// many obstacles or points to check each (the one problem then says so).
fn check_obstacles(c: &mut Checker, w: &WorldSpec) -> bool {
    let world_points: usize = w.obstacles.iter().map(points_of).sum();
    if w.obstacles.len() > MAX_OBSTACLES || world_points > MAX_WORLD_POINTS {
        // Checking each of them would take long and say little more.
        c.push(
            "world.obstacles",
            format!(
                "{} obstacles with {world_points} polygon and wall points in all",
                w.obstacles.len()
            ),
            format!(
                "use at most {MAX_OBSTACLES} obstacles and {MAX_WORLD_POINTS} points \
                 (merge small obstacles, or simplify outlines)"
            ),
        );
        return false;
    }
    for (i, o) in w.obstacles.iter().enumerate() {
        let base = format!("world.obstacles[{i}]");
        if points_of(o) > MAX_OBSTACLE_POINTS {
            c.push(
                format!("{base}.points"),
                format!("{} points in one obstacle", points_of(o)),
                format!("use at most {MAX_OBSTACLE_POINTS} (simplify the outline, or split it)"),
            );
            continue;
        }
        match o {
            ObstacleSpec::Polygon { points } => check_outline(c, &base, points),
            ObstacleSpec::Wall { points, thickness } => {
                check_wall(c, &base, points);
                c.declared(&base, "thickness", thickness);
            }
            ObstacleSpec::Circle { center, radius } => {
                c.point(&format!("{base}.center"), *center);
                c.declared(&base, "radius", radius);
            }
            ObstacleSpec::Rectangle {
                center,
                size,
                angle_deg,
            } => {
                c.point(&format!("{base}.center"), *center);
                c.declared(&base, "size", size);
                c.declared(&base, "angle_deg", angle_deg);
            }
        }
    }
    true
}

/// A polygon's outline: at least 3 finite points, not crossing itself,
/// of non-zero area.
fn check_outline(c: &mut Checker, base: &str, points: &[[f64; 2]]) {
    if points.len() < 3 {
        c.push(
            format!("{base}.points"),
            format!("a polygon needs at least 3 points, got {}", points.len()),
            "add points or use kind = \"wall\"",
        );
    } else if points
        .iter()
        .enumerate()
        .all(|(k, p)| c.point(&format!("{base}.points[{k}]"), *p))
    {
        let pts: Vec<Vec2> = points.iter().map(|&p| vec(p)).collect();
        if let Some((a, b)) = self_crossing(&pts) {
            c.push(
                format!("{base}.points"),
                format!("the polygon crosses itself (edges {a} and {b})"),
                "list the points in order around the outline, without a figure-eight",
            );
        } else if polygon_area(&pts).abs() < 1e-9 {
            c.push(
                format!("{base}.points"),
                "the polygon has zero area",
                "its points must not all lie on one line",
            );
        }
    }
}

/// A wall's polyline: at least 2 points, not all the same, each finite.
fn check_wall(c: &mut Checker, base: &str, points: &[[f64; 2]]) {
    if points.len() < 2 {
        c.push(
            format!("{base}.points"),
            format!("a wall needs at least 2 points, got {}", points.len()),
            "give the wall's polyline as [[x0, y0], [x1, y1], …]",
        );
    } else if points.windows(2).all(|w| w[0] == w[1]) {
        c.push(
            format!("{base}.points"),
            "every point of the wall is the same: it has no length",
            "give at least two different points (for a post, use kind = \"circle\")",
        );
    }
    for (k, p) in points.iter().enumerate() {
        c.point(&format!("{base}.points[{k}]"), *p);
    }
}

/// Checks one group's fields, poses and starting room, in order: poses,
/// the tables' declared ranges, the rules between method fields,
/// waypoints, the turn limit, Olfati-Saber's ranges, then the room at the
/// start and goal.
fn validate_group(
    c: &mut Checker,
    sc: &Scenario,
    g: &ResolvedGroup,
    world_ok: bool,
    bounds: Aabb,
    world: Option<&World>,
) {
    check_poses(c, sc, g, world_ok, bounds);
    let (f_ok, body_ok) = check_tables(c, g);
    check_method_rules(c, sc, g);
    check_waypoints(c, g, world_ok, bounds, world);
    check_turn_rate(c, g);
    check_olfati_saber(c, g);
    // Impossible starts and goals: only when the geometry itself is sound.
    if c.0.is_empty()
        && f_ok
        && body_ok
        && let Some(world) = world
    {
        check_room(c, g, world);
    }
}

/// The start and goal poses: declared ranges, finite and inside the world.
fn check_poses(c: &mut Checker, sc: &Scenario, g: &ResolvedGroup, world_ok: bool, bounds: Aabb) {
    c.params("start.", &g.start);
    c.params("goal.", &g.goal);
    let start_ok = c.point("start.position", g.start.position) & c.ok("start.heading_deg");
    let goal_ok = c.point("goal.position", g.goal.position) & c.ok("goal.heading_deg");
    let inside = format!(
        "put it inside [{:.3}, {:.3}] – [{:.3}, {:.3}]",
        bounds.min.x, bounds.min.y, bounds.max.x, bounds.max.y
    );
    let what = if sc.world.map.is_some() {
        "map"
    } else {
        "world"
    };
    if world_ok && start_ok && !bounds.contains(vec(g.start.position)) {
        c.push(
            "start.position",
            format!("the start lies outside the {what}"),
            inside.clone(),
        );
    }
    if world_ok && goal_ok && !bounds.contains(vec(g.goal.position)) {
        c.push(
            "goal.position",
            format!("the goal lies outside the {what}"),
            inside,
        );
    }
}

/// Every declared range of the group's tables (crate::params), and the
/// sensing zone larger than the body. Returns whether the formation's
/// sizes (the density rule's too) and the body are sound.
fn check_tables(c: &mut Checker, g: &ResolvedGroup) -> (bool, bool) {
    let (a_f, b_f) = g.size();
    c.params("formation.", &g.formation);
    // The density rule's sizes (an axis not written) are checked too.
    let size_range = param(FormationSpec::PARAMS, "a_f").range;
    let f_ok = size_range.is_some_and(|r| r.contains(a_f) && r.contains(b_f))
        && c.ok("formation.a_f")
        && c.ok("formation.b_f");
    c.params("jitter.", &g.jitter);
    let r = &g.robot;
    c.params("robot.", r);
    let body_ok = c.ok("robot.body_a") & c.ok("robot.body_b");
    if r.sense_a <= r.body_a || r.sense_b <= r.body_b {
        c.push(
            "robot.sense_a",
            "the sensing zone must be larger than the body on both axes",
            "make sense_a > body_a and sense_b > body_b",
        );
    }
    c.params("planner.", &g.planner);
    // The method table and every method's own table under it.
    c.params("method.", &g.method);
    c.params("guidance.", &g.guidance);
    (f_ok, body_ok)
}

/// The method's name, its speeds (agent at least formation) and one step
/// within what the sensing zone sees beyond the body.
fn check_method_rules(c: &mut Checker, sc: &Scenario, g: &ResolvedGroup) {
    let m = &g.method;
    let r = &g.robot;
    if crate::methods::method(&m.name).is_none() {
        c.0.push(unknown_method(&c.1, &m.name));
    }
    let (vf, va) = g.speeds();
    let sp_ok = c.ok("method.formation_speed") & c.ok("method.agent_speed");
    if sp_ok && va < vf {
        c.push("method.agent_speed", format!("agent speed {va} is below the formation speed {vf}"), "agents must be a little faster than the formation to catch up (paper: 0.075 vs 0.07 m/s)");
    }
    // One step may not carry a robot past what its sensing zone sees
    // beyond its body (it would meet walls and robots unseen).
    let seen = r.sense_a.min(r.sense_b) - r.body_reach();
    if sp_ok && sc.dt.is_finite() && sc.dt > 0.0 && seen > 0.0 && va * sc.dt > seen {
        c.push(
            "dt",
            format!(
                "one step at the agent speed {va} m/s moves {:.4} m, farther than the sensing zone reaches beyond the body ({seen:.4} m): walls and robots would be met unseen",
                va * sc.dt
            ),
            format!(
                "lower dt to at most {:.3} s, or the agent speed (method.agent_speed), or enlarge robot.sense_a and robot.sense_b",
                seen / va
            ),
        );
    }
}

/// Not both waypoint keys, and every waypoint (of the key read) finite,
/// inside the world and outside the obstacles.
fn check_waypoints(
    c: &mut Checker,
    g: &ResolvedGroup,
    world_ok: bool,
    bounds: Aabb,
    world: Option<&World>,
) {
    if !g.guidance.waypoints.is_empty() && !g.method.mdrrf.waypoints.is_empty() {
        c.push(
            "method.mdrrf.waypoints",
            "both `guidance.waypoints` and the deprecated `method.mdrrf.waypoints` are set: only one list can guide the formation",
            "keep one list: write the waypoints as [guidance] waypoints and delete `waypoints` from [method.mdrrf]",
        );
    }
    let key = g.waypoints_key();
    for (k, w) in g.waypoints().iter().enumerate() {
        let path = format!("{key}[{k}]");
        if c.point(&path, *w) && world_ok && !bounds.contains(vec(*w)) {
            c.push(
                path,
                "the waypoint lies outside the world",
                "put every waypoint inside the world",
            );
        } else if world.is_some_and(|wd| wd.inside_obstacle(vec(*w))) {
            c.push(
                path,
                "the waypoint lies inside an obstacle: the formation would never reach it",
                "move the waypoint into free space",
            );
        }
    }
}

/// The formation's rim, turning at the turn limit, slower than the agents.
fn check_turn_rate(c: &mut Checker, g: &ResolvedGroup) {
    let (a_f, b_f) = g.size();
    let (_, va) = g.speeds();
    let psi_max = g.drive().psi_rate_max;
    let rho = a_f.max(b_f);
    if psi_max.is_finite() && va.is_finite() && psi_max * rho >= 0.95 * va {
        // Blame what the file set: the turn rate if it wrote one, else the
        // formation's size.
        let own_rate = psi_max != crate::methods::drive::DriveParams::default().psi_rate_max;
        c.push(
            if own_rate {
                "method.drive.psi_rate_max"
            } else {
                "formation.a_f"
            },
            format!(
                "a {a_f} × {b_f} m formation turning at ψ̇_max = {psi_max} rad/s moves its rim at ψ̇_max·ρ = {:.3} m/s, at least 0.95 × the agent speed {va} m/s: it would freeze whenever it turns",
                psi_max * rho
            ),
            "shrink the formation (formation.a_f, formation.b_f), lower method.drive.psi_rate_max (default 0.05 rad/s) or raise method.agent_speed",
        );
    }
}

/// A method name that is not registered, as a problem at `PREFIX` +
/// `method.name` (`prefix`: the group's, e.g. `groups[1].`).
pub(super) fn unknown_method(prefix: &str, name: &str) -> Problem {
    Problem {
        path: format!("{prefix}method.name"),
        line: None,
        message: format!("unknown method `{name}`"),
        hint: format!("use one of: {}", method_names().join(", ")),
    }
}

/// Olfati-Saber's ranges above their distances, and a <= b.
fn check_olfati_saber(c: &mut Checker, g: &ResolvedGroup) {
    let o = &g.method.olfati_saber;
    if c.ok("method.olfati_saber.r") && c.ok("method.olfati_saber.d") && o.r <= o.d {
        c.push(
            "method.olfati_saber.r",
            format!("interaction range r = {} is not above d = {}", o.r, o.d),
            "make r > d (the paper uses r = 1.2 d)",
        );
    }
    if c.ok("method.olfati_saber.r_beta")
        && c.ok("method.olfati_saber.d_beta")
        && o.r_beta <= o.d_beta
    {
        c.push(
            "method.olfati_saber.r_beta",
            format!(
                "obstacle range r' = {} is not above d' = {}",
                o.r_beta, o.d_beta
            ),
            "make r_beta > d_beta (the paper uses r' = 1.2 d')",
        );
    }
    if c.ok("method.olfati_saber.a") && c.ok("method.olfati_saber.b") && o.a > o.b {
        c.push(
            "method.olfati_saber.b",
            format!("b = {} is below a = {}", o.b, o.a),
            "the action function needs 0 < a <= b (the paper uses a = b = 5)",
        );
    }
}

/// Room for the agents: the nominal layout leaves room for the bodies,
/// every start body is in free space, every goal circle centre too.
fn check_room(c: &mut Checker, g: &ResolvedGroup, world: &World) {
    let (a_f, b_f) = g.size();
    let layout = nominal_layout(g.agents.min(MAX_AGENTS), a_f, b_f);
    let start = pose_of(&g.start.position, g.start.heading_deg);
    let goal = pose_of(&g.goal.position, g.goal.heading_deg);
    // The nominal layout must leave room for the bodies: N agents in an
    // a_f × b_f ellipse cannot start closer than two body lengths apart.
    let closest = closest_pair(&layout);
    let need = 2.0 * g.robot.body_reach() + 0.005;
    if closest < need {
        c.push(
            "agents",
            format!(
                "{} agents do not fit in the formation (semi-axes a_f × b_f = {} × {} m): reference points {:.3} m apart, bodies need {:.3} m",
                g.agents, a_f, b_f, closest, need
            ),
            "use fewer agents, or enlarge formation.a_f and formation.b_f (spacing grows with their square root)",
        );
        return;
    }
    let mut bad_start = Vec::new();
    let mut bad_goal = Vec::new();
    for (i, &q) in layout.iter().enumerate() {
        let s = Pose::new(start.to_world(q), start.theta);
        if world.ellipse_overlaps(&g.robot.body(&s)) {
            bad_start.push(i);
        }
        if world.inside_obstacle(goal.to_world(q)) {
            bad_goal.push(i);
        }
    }
    if !bad_start.is_empty() {
        let p = start.to_world(layout[bad_start[0]]);
        c.push("start.position", format!("{} of {} agents would start inside an obstacle or outside the world (agent {} at [{:.3}, {:.3}])", bad_start.len(), layout.len(), bad_start[0], p.x, p.y), "move the start into free space at least a_f × b_f large, or shrink the formation");
    }
    if !bad_goal.is_empty() {
        let p = goal.to_world(layout[bad_goal[0]]);
        c.push("goal.position", format!("{} goal circles lie inside an obstacle or outside the world (agent {} at [{:.3}, {:.3}])", bad_goal.len(), bad_goal[0], p.x, p.y), "move the goal into free space");
    }
}

/// On a map, the group's start and goal centres must lie on the map and
/// in free cells: one problem each, naming the cell, its image pixel and
/// its class.
fn on_free_cells(c: &mut Checker, sc: &Scenario, g: &ResolvedGroup, map: &OccupancyMap) {
    for (key, p) in [
        ("start.position", g.start.position),
        ("goal.position", g.goal.position),
    ] {
        let what = &key[..key.find('.').unwrap_or(0)];
        let Some((x, y)) = map.cell_of(vec(p)) else {
            if vec(p).is_finite() && map.extent().contains(vec(p)) {
                c.push(
                    key,
                    format!(
                        "the {what} [{}, {}] lies outside the (rotated) map",
                        p[0], p[1]
                    ),
                    "put it on the map's image",
                );
            }
            continue;
        };
        if map.blocked(x, y, sc.world.unknown) {
            let class = match map.cell(x, y) {
                Cell::Occupied => "an occupied",
                _ => "an unknown",
            };
            c.push(
                key,
                format!(
                    "the {what} [{}, {}] lies in {class} cell of the map (cell {x}, {y} from the lower left; image pixel column {x}, row {} from the top)",
                    p[0],
                    p[1],
                    map.height - 1 - y
                ),
                "move it to a free (white) cell; `[world] unknown = \"free\"` treats unknown cells as free",
            );
        }
    }
}

/// Which layout of every group [`layouts_apart`] checks.
#[derive(Clone, Copy, PartialEq)]
enum Ends {
    Start,
    Goal,
}

/// Groups whose nominal start (or goal) layouts overlap: one problem per
/// pair found (agents of different groups may not start on each other, and
/// goals on each other's could never all be reached).
fn layouts_apart(c: &mut Checker, groups: &[ResolvedGroup], ends: Ends) {
    let mut pts: Vec<(Vec2, usize, Real)> = Vec::new();
    for g in groups {
        let (a_f, b_f) = g.size();
        let (start, r) = match ends {
            Ends::Start => (
                pose_of(&g.start.position, g.start.heading_deg),
                g.robot.body_reach() + g.jitter.position,
            ),
            Ends::Goal => (
                pose_of(&g.goal.position, g.goal.heading_deg),
                g.robot.body_reach(),
            ),
        };
        pts.extend(
            nominal_layout(g.agents, a_f, b_f)
                .into_iter()
                .map(|q| (start.to_world(q), g.index, r)),
        );
    }
    // Points of earlier groups within r_a + r_b of each point, in order.
    let reach = pts.iter().map(|p| p.2).fold(0.0, Real::max) * 2.0;
    let mut bins: PointBins<(usize, Real)> = PointBins::new(reach);
    let mut clash: Vec<(usize, usize)> = Vec::new();
    for &(p, g, r) in &pts {
        bins.any_near(p, |q, &(h, rh)| {
            if h != g && (q - p).length() < r + rh {
                let pair = (h.min(g), h.max(g));
                if !clash.contains(&pair) && clash.len() < 10 {
                    clash.push(pair);
                }
            }
            false
        });
        bins.insert(p, (g, r));
    }
    for (a, b) in clash {
        match ends {
            Ends::Start => c.push(
                format!("groups[{b}].start.position"),
                format!("groups {a} and {b} would start on each other's agents"),
                "move the starts apart by at least the formations' sizes (a_f, b_f) plus the start jitter",
            ),
            Ends::Goal => c.push(
                format!("groups[{b}].goal.position"),
                format!(
                    "groups {a} and {b} have goals on each other's agents' goals: their agents could never all arrive"
                ),
                "move the goals apart by at least the formations' sizes (a_f, b_f)",
            ),
        }
    }
}

/// Smallest distance between two of `pts`, m (infinite for fewer than two).
fn closest_pair(pts: &[Vec2]) -> Real {
    let mut order: Vec<usize> = (0..pts.len()).collect();
    order.sort_by(|&i, &j| pts[i].x.total_cmp(&pts[j].x).then(i.cmp(&j)));
    let mut best = Real::INFINITY;
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if pts[j].x - pts[i].x >= best {
                break;
            }
            best = best.min((pts[j] - pts[i]).length());
        }
    }
    best
}

/// The first pair (lowest `a`, then `b`) of non-adjacent polygon edges
/// that cross, if any. Edges are binned into a uniform grid of about one
/// cell per edge and only edges sharing a cell are tested: near-linear for
/// outlines whose edges are of similar length (a 100,000-point circle takes
/// milliseconds), quadratic only when many long edges crowd one cell, which
/// [`MAX_OBSTACLE_POINTS`] bounds.
fn self_crossing(pts: &[Vec2]) -> Option<(usize, usize)> {
    let n = pts.len();
    let seg = |i: usize| (pts[i], pts[(i + 1) % n]);
    let orient = |a: Vec2, b: Vec2, c: Vec2| crate::math::cross(b - a, c - a);
    let crosses = |i: usize, j: usize| {
        let (i, j) = (i.min(j), i.max(j));
        if j < i + 2 || (i == 0 && j == n - 1) {
            return false; // the same edge, or neighbours
        }
        let ((a, b), (c, d)) = (seg(i), seg(j));
        let (d1, d2) = (orient(c, d, a), orient(c, d, b));
        let (d3, d4) = (orient(a, b, c), orient(a, b, d));
        d1 * d2 < 0.0 && d3 * d4 < 0.0
    };
    let mut area = Aabb::around(pts[0], 0.0);
    for &p in pts {
        area = area.union(Aabb::around(p, 0.0));
    }
    let size = area.max - area.min;
    let perimeter: Real = (0..n).map(|i| (seg(i).1 - seg(i).0).length()).sum();
    // About one cell per edge, and at most 4n cells over the box.
    let cell = (perimeter / n as Real)
        .max((size.x * size.y / (4.0 * n as Real)).sqrt())
        .max(1e-9);
    let grid = crate::world::Grid::new(area.inflate(cell), cell);
    let mut binned: Vec<(usize, u32)> = Vec::with_capacity(2 * n);
    for i in 0..n {
        let (a, b) = seg(i);
        grid.for_segment_cells(a, b, 1e-9 * cell, |c| binned.push((c, i as u32)));
    }
    binned.sort_unstable();
    binned.dedup();
    let mut best: Option<(usize, usize)> = None;
    for run in binned.chunk_by(|x, y| x.0 == y.0) {
        for (k, &(_, i)) in run.iter().enumerate() {
            for &(_, j) in &run[k + 1..] {
                let pair = (i.min(j) as usize, i.max(j) as usize);
                if best.is_none_or(|b| pair < b) && crosses(pair.0, pair.1) {
                    best = Some(pair);
                }
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::v2;
    use proptest::prelude::*;

    /// Every pair, the definition.
    fn brute_self_crossing(pts: &[Vec2]) -> Option<(usize, usize)> {
        let n = pts.len();
        let seg = |i: usize| (pts[i], pts[(i + 1) % n]);
        let orient = |a: Vec2, b: Vec2, c: Vec2| crate::math::cross(b - a, c - a);
        for i in 0..n {
            for j in i + 2..n {
                if i == 0 && j == n - 1 {
                    continue;
                }
                let ((a, b), (c, d)) = (seg(i), seg(j));
                if orient(c, d, a) * orient(c, d, b) < 0.0
                    && orient(a, b, c) * orient(a, b, d) < 0.0
                {
                    return Some((i, j));
                }
            }
        }
        None
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// The binned test finds the same first crossing as the pairwise
        /// definition, on random (mostly self-crossing) outlines.
        #[test]
        fn prop_binned_self_crossing_matches_every_pair(
            pts in proptest::collection::vec((-5.0..5.0f64, -5.0..5.0f64), 3..40),
        ) {
            let pts: Vec<Vec2> = pts.into_iter().map(|(x, y)| v2(x, y)).collect();
            prop_assert_eq!(self_crossing(&pts), brute_self_crossing(&pts));
        }
    }

    #[test]
    fn a_large_outline_is_checked_without_the_quadratic_search() {
        // 100,000 points on a circle: simple; then one point pulled across.
        let n = 100_000;
        let mut pts: Vec<Vec2> = (0..n)
            .map(|i| {
                let a = std::f64::consts::TAU * i as f64 / n as f64;
                v2(10.0 * a.cos(), 10.0 * a.sin())
            })
            .collect();
        assert_eq!(self_crossing(&pts), None);
        pts[50_000] = v2(20.0, 0.0); // across the circle: its edges cross many
        let got = self_crossing(&pts).expect("crossing");
        assert!(got.0 < 50_000 && got.1 >= 49_999, "{got:?}");
    }
}
