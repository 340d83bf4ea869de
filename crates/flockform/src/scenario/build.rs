//! Building a simulation from a (validated) scenario: the world, jittered
//! start poses, each group's method and route.

use super::*;
use crate::guidance::{ClearanceGrid, GuidanceMode};
use crate::math::{Aabb, Pose, Real, Vec2, rotate, v2};
use crate::methods::drive::DriveParams;
use crate::methods::{GroupMethod, MethodArgs, frf::nominal_layout};
use crate::rng::Rng;
use crate::sim::{Group, SimConfig, SimSetup, Simulation};
use crate::world::{Obstacle, World};
use std::sync::Arc;

/// Builds the static world of a (validated) scenario, perturbed when it
/// says so.
pub fn build_world(sc: &Scenario) -> World {
    if sc.perturb > 0.0 {
        return build_world(&sc.perturbed());
    }
    let obstacles: Vec<Obstacle> = sc
        .world
        .obstacles
        .iter()
        .map(|o| match o {
            ObstacleSpec::Polygon { points } => {
                Obstacle::Polygon(points.iter().map(|&p| vec(p)).collect())
            }
            ObstacleSpec::Wall { points, thickness } => Obstacle::Wall {
                points: points.iter().map(|&p| vec(p)).collect(),
                thickness: *thickness,
            },
            ObstacleSpec::Circle { center, radius } => Obstacle::Circle {
                center: vec(*center),
                radius: *radius,
            },
            ObstacleSpec::Rectangle {
                center,
                size,
                angle_deg,
            } => Obstacle::Rectangle {
                center: vec(*center),
                size: vec(*size),
                angle: angle_deg.to_radians(),
            },
        })
        .collect();
    match scenario_map(&sc.world) {
        Some(Ok(map)) => {
            let mut all = map.obstacles(sc.world.unknown);
            let n = all.len();
            all.extend(obstacles);
            World::new(map.extent(), &all)
                .with_grid_polygons(n)
                .with_map(crate::world::map::MapStamp::of(&map))
        }
        // Validation refuses a map that cannot be read; built anyway, the
        // world is the extra obstacles alone in an empty box.
        Some(Err(_)) => World::new(Aabb::from_corners(Vec2::ZERO, Vec2::ONE), &obstacles),
        None => World::new(
            Aabb::from_corners(
                vec(sc.world.min.unwrap_or_default()),
                vec(sc.world.max.unwrap_or([1.0, 1.0])),
            ),
            &obstacles,
        ),
    }
}

impl Scenario {
    /// Validates the scenario ([`validate`]) and builds a ready-to-run
    /// simulation: groups get consecutive agent ids in their order. An
    /// invalid scenario cannot run: its problems come back as
    /// [`ScenarioError::Invalid`] (labelled by the scenario's name, with
    /// paths but no lines; [`parse`] adds lines for file text), as does a
    /// route-guided group whose route cannot be planned.
    pub fn build(&self) -> Result<Simulation, ScenarioError> {
        let problems = validate(self);
        if !problems.is_empty() {
            return Err(ScenarioError::Invalid {
                file: self.name.clone(),
                problems,
            });
        }
        Ok(Simulation::new(self.setup()?))
    }

    /// [`Scenario::build`] reusing what [`check_plan`] built for this
    /// scenario (or the one it is [`Scenario::perturbed`] from): the world
    /// and the routes, not built or planned again, and no second
    /// validation (the check did it). The same simulation as
    /// [`Scenario::build`], bit for bit; a plan made for another scenario
    /// is ignored (then this is [`Scenario::build`]).
    pub fn build_planned(&self, plan: &Plan) -> Result<Simulation, ScenarioError> {
        let same = if self.perturb > 0.0 {
            self.perturbed() == plan.scenario
        } else {
            *self == plan.scenario
        };
        if !same {
            return self.build();
        }
        Ok(Simulation::new(self.setup_from(Some(plan))?))
    }

    /// The engine's input for this scenario: world, groups with their
    /// methods and routes, start poses and goal points. *Not validated*
    /// ([`Scenario::build`] validates first, then calls this): tests of the
    /// engine edit it (e.g. start poses no scenario file could give) before
    /// [`Simulation::new`]. Fails only when a route-guided group's route
    /// cannot be planned.
    pub fn setup(&self) -> Result<SimSetup, ScenarioError> {
        self.setup_from(None)
    }

    /// [`Scenario::setup`], with the world and routes taken from `plan`
    /// (made for this scenario) when there is one.
    fn setup_from(&self, plan: Option<&Plan>) -> Result<SimSetup, ScenarioError> {
        let world = match plan {
            Some(p) => p.world.clone(),
            None => Arc::new(build_world(self)),
        };
        let specs = self.groups();
        let mut poses: Vec<Pose> = Vec::new();
        let mut goals: Vec<Vec2> = Vec::new();
        let mut groups = Vec::with_capacity(specs.len());
        let mut placed = Placed::new(
            specs
                .iter()
                .map(|g| g.robot.body_reach())
                .fold(0.0, Real::max),
        );
        let mut grids: Vec<((u64, u64), Arc<ClearanceGrid>)> = Vec::new();
        for g in &specs {
            let n = g.agents;
            let (a_f, b_f) = g.size();
            let start = pose_of(&g.start.position, g.start.heading_deg);
            let goal = pose_of(&g.goal.position, g.goal.heading_deg);
            let layout = nominal_layout(n, a_f, b_f);
            let first = poses.len();
            // Each group draws its jitter from its own stream (group 0's is
            // the single-group scenario's), so adding a group leaves the
            // others' starts alone.
            let seed = if g.index == 0 {
                self.seed
            } else {
                self.seed ^ (g.index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            };
            jittered_starts(
                &world,
                &g.robot,
                &layout,
                start,
                &g.jitter,
                seed,
                &mut placed,
                &mut poses,
            );
            let group_goals: Vec<Vec2> = layout.iter().map(|&q| goal.to_world(q)).collect();
            let method =
                g.make_method(start, goal, &group_goals)
                    .map_err(|p| ScenarioError::Invalid {
                        file: self.name.clone(),
                        problems: vec![p],
                    })?;
            goals.extend_from_slice(&group_goals);
            let planned = plan.and_then(|p| p.guides.get(groups.len()).cloned().flatten());
            let guide = if let Some(r) = planned {
                Some(r)
            } else if g.guidance.mode == GuidanceMode::Route {
                let grid = g.clearance_grid(&world, &mut grids);
                match g.route_guide(grid, start.p, goal.p) {
                    Ok(r) => Some(r),
                    Err(e) => {
                        return Err(ScenarioError::Invalid {
                            file: self.name.clone(),
                            problems: vec![route_problem(g, &e)],
                        });
                    }
                }
            } else {
                None
            };
            groups.push(Group {
                name: g.name.clone(),
                method,
                agents: first..first + n,
                guide,
                robot: g.robot.clone(),
                planner: g.planner.clone(),
                goal_radius: g.goal.radius,
            });
        }
        let cfg = SimConfig {
            dt: self.dt,
            time_limit: self.time_limit_s(),
            stall_time: self.stall_time,
            noise_seed: self.seed,
            ..SimConfig::default()
        };
        Ok(SimSetup {
            world,
            cfg,
            groups,
            poses,
            goals,
        })
    }
}

impl ResolvedGroup {
    /// The (formation, agent) speeds in force, m/s.
    pub fn speeds(&self) -> (f64, f64) {
        let (vf, va) = default_speeds(&self.method.name);
        (
            self.method.formation_speed.unwrap_or(vf),
            self.method.agent_speed.unwrap_or(va),
        )
    }

    /// The formation's drive parameters in force: as written, except that
    /// a formation sized by the density rule (neither `a_f` nor `b_f`
    /// written) larger than the paper's turns at most
    /// `psi_rate_max · 1.10 / a_f`, so that its rim moves no faster
    /// than the paper's formation's rim (ALGORITHM §3's turning cap).
    pub fn drive(&self) -> DriveParams {
        let mut d = self.method.drive.clone();
        if self.formation.a_f.is_none() && self.formation.b_f.is_none() {
            let (a_f, _) = self.size();
            d.psi_rate_max *= (PAPER_FORMATION.1 / a_f).min(1.0);
        }
        d
    }
}

impl ResolvedGroup {
    /// The group method of a group; `goals` are the agents' goal points
    /// (boids and Olfati-Saber steer each agent to its own). A method name
    /// that is not registered is an error (the problem [`validate`]
    /// reports), never another method.
    fn make_method(
        &self,
        start: Pose,
        goal: Pose,
        goals: &[Vec2],
    ) -> Result<Box<dyn GroupMethod>, Problem> {
        let info = crate::methods::method(&self.method.name)
            .ok_or_else(|| unknown_method(&self.path, &self.method.name))?;
        let m = &self.method;
        let drive = self.drive();
        let args = MethodArgs {
            agents: self.agents,
            size: self.size(),
            start,
            goal,
            speeds: self.speeds(),
            drive: &drive,
            goals,
            goal_radius: self.goal.radius,
            waypoints: self.waypoints(),
            spec: m,
        };
        Ok((info.build)(&args))
    }
}

/// Agents placed so far (all groups), binned by position for the
/// start-clash test: (pose, index of its robot in `robots`).
struct Placed {
    bins: PointBins<(Pose, usize)>,
    reach: Real,
    robots: Vec<crate::robot::RobotParams>,
}

impl Placed {
    fn new(reach: Real) -> Self {
        let bins = PointBins::new(2.0 * reach);
        Self {
            reach: bins.cell,
            bins,
            robots: Vec::new(),
        }
    }
    fn clashes(&self, body: &crate::geometry::Ellipse, p: Vec2) -> bool {
        self.bins.any_near(p, |q, (o, r)| {
            (q - p).length() < self.reach
                && crate::geometry::ellipses_overlap(body, &self.robots[*r].body(o))
        })
    }
    fn add(&mut self, pose: Pose, robot: usize) {
        self.bins.insert(pose.p, (pose, robot));
    }
}

/// Start poses: each agent's reference point jittered uniformly in a disc,
/// heading ± the heading jitter, resampled (up to 50 times) when the body
/// would overlap an obstacle or an already placed agent.
#[allow(clippy::too_many_arguments)]
fn jittered_starts(
    world: &World,
    robot: &crate::robot::RobotParams,
    layout: &[Vec2],
    start: Pose,
    j: &JitterSpec,
    seed: u64,
    placed: &mut Placed,
    out: &mut Vec<Pose>,
) {
    let mut rng = Rng::stream(seed, 1);
    placed.robots.push(robot.clone());
    let r = placed.robots.len() - 1;
    for &q in layout {
        let base = start.to_world(q);
        let mut chosen = Pose::new(base, start.theta);
        for _ in 0..50 {
            let r = j.position * rng.unit().sqrt();
            let a = rng.range(0.0, crate::math::TAU);
            let h = rng.range(-1.0, 1.0) * j.heading_deg.to_radians();
            let cand = Pose::new(base + rotate(v2(r, 0.0), a), start.theta + h);
            let body = robot.body(&cand);
            let clash = world.ellipse_overlaps(&body) || placed.clashes(&body, cand.p);
            if !clash {
                chosen = cand;
                break;
            }
        }
        placed.add(chosen, r);
        out.push(chosen);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn open_field() -> Scenario {
        parse(
            builtin("open-field").expect("built-in").source,
            "open-field",
        )
        .expect("valid")
    }

    /// An unknown method name is an error on the build path too, never
    /// another method standing in (it once fell back to FRF).
    #[test]
    fn an_unknown_method_is_an_error_never_a_fallback() {
        let mut sc = open_field();
        sc.method.name = "no-such-method".into();
        let e = sc.setup().err().expect("an unknown method must not build");
        let m = e.to_string();
        assert!(
            m.contains("`method.name`: unknown method `no-such-method`"),
            "{m}"
        );
        assert!(m.contains("use one of: "), "{m}");
        assert!(sc.build().is_err());
    }

    /// Every registered method builds under its own name, and says it has
    /// a boundary exactly when it answers `outside`.
    #[test]
    fn every_method_builds_as_itself() {
        for info in crate::methods::METHODS {
            let mut sc = open_field();
            sc.method.name = info.name.into();
            let setup = sc.setup().expect("builds");
            let m = &setup.groups[0].method;
            assert_eq!(m.name(), info.name);
            assert_eq!(
                m.has_boundary(),
                m.outside(Vec2::ZERO).is_some(),
                "{}",
                info.name
            );
        }
    }
}
