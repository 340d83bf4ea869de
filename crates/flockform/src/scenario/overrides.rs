//! Command-line style overrides of a scenario.

use super::*;
use crate::guidance::GuidanceMode;

/// Command-line style overrides of a scenario.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    /// Method name.
    pub method: Option<String>,
    /// Seed.
    pub seed: Option<u64>,
    /// Number of agents.
    pub agents: Option<usize>,
    /// Route guidance mode.
    pub guidance: Option<GuidanceMode>,
    /// Formation and agent speeds (v_f, v_a), m/s, replacing the method's
    /// (e.g. `compare --speeds matched`). Applied after `method`.
    pub speeds: Option<(f64, f64)>,
    /// The formation's start: position [x, y] (m) and heading (degrees;
    /// `None`: the bearing from the start to the goal). Single-group
    /// scenarios only ([`Overrides::check`]).
    pub start: Option<([f64; 2], Option<f64>)>,
    /// The formation's goal: position (m) and heading (degrees; `None`:
    /// the bearing from the start to the goal). Single-group scenarios only.
    pub goal: Option<([f64; 2], Option<f64>)>,
    /// Robot acceleration limits and noise for every group
    /// ([`RobotPreset::apply`](crate::robot::RobotPreset::apply)).
    pub robot: Option<crate::robot::RobotPreset>,
}

impl Overrides {
    /// Whether these overrides can apply to `sc`: a start or goal only to
    /// a scenario without `[[groups]]` (each group has its own).
    pub fn check(&self, sc: &Scenario) -> Result<(), String> {
        if (self.start.is_some() || self.goal.is_some()) && !sc.groups.is_empty() {
            return Err(format!(
                "--start and --goal set the one formation's start and goal, but this scenario has {} [[groups]], each with its own\n  hint: edit the groups' start and goal in the file, or use a scenario without [[groups]]",
                sc.groups.len()
            ));
        }
        Ok(())
    }
}

/// The heading from `a` to `b`, degrees (0 when they coincide).
pub(super) fn bearing_deg(a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = vec(b) - vec(a);
    if d.length() > 0.0 {
        d.y.atan2(d.x).to_degrees()
    } else {
        0.0
    }
}

impl Scenario {
    /// Applies overrides; the result must be validated again ([`validate`]).
    /// Overrides of the method, agents, guidance and speeds apply to every
    /// group.
    pub fn with(mut self, o: &Overrides) -> Self {
        let method = |m: &mut MethodSpec| {
            if let Some(name) = &o.method {
                if *name != m.name {
                    // Speeds written for one method are not meant for another.
                    m.formation_speed = None;
                    m.agent_speed = None;
                }
                m.name = name.clone();
            }
            if let Some((vf, va)) = o.speeds {
                m.formation_speed = Some(vf);
                m.agent_speed = Some(va);
            }
        };
        method(&mut self.method);
        if self.groups.is_empty() && (o.start.is_some() || o.goal.is_some()) {
            let start = self.start.clone().unwrap_or(PoseSpec {
                position: [0.0, 0.0],
                heading_deg: 0.0,
            });
            let mut goal = self.goal.clone().unwrap_or(GoalSpec {
                position: [0.0, 0.0],
                heading_deg: 0.0,
                radius: 0.05,
            });
            let from = o.start.map_or(start.position, |s| s.0);
            let to = o.goal.map_or(goal.position, |g| g.0);
            let bearing = bearing_deg(from, to);
            let start_heading = match o.start {
                Some((_, h)) => h.unwrap_or(bearing),
                None => start.heading_deg,
            };
            if let Some((p, h)) = o.goal {
                goal.position = p;
                goal.heading_deg = h.unwrap_or(bearing);
            }
            self.start = Some(PoseSpec {
                position: from,
                heading_deg: start_heading,
            });
            self.goal = Some(goal);
        }
        if let Some(s) = o.seed {
            self.seed = s;
        }
        if let Some(n) = o.agents {
            self.agents = n;
        }
        if let Some(g) = o.guidance {
            self.guidance.mode = g;
        }
        if let Some(r) = o.robot {
            self.robot = r.apply(&self.robot);
        }
        for g in &mut self.groups {
            if let (Some(r), Some(gr)) = (o.robot, &mut g.robot) {
                *gr = r.apply(gr);
            }
            if let Some(m) = &mut g.method {
                method(m);
            }
            if o.agents.is_some() {
                g.agents = o.agents;
            }
            if let (Some(mode), Some(gp)) = (o.guidance, &mut g.guidance) {
                gp.mode = mode;
            }
        }
        self
    }
}
