//! Scenario files: schema, loading with full validation, built-in
//! scenarios, and building a [`Simulation`] from a scenario.
//!
//! Loading never panics: syntax and schema errors (unknown field, wrong
//! type) come from the TOML parser with their place; semantic checks
//! (ranges, NaN, geometry, impossible starts) run in one pass and report
//! every problem at once, each with line, column and a hint.
//!
//! The parts, in the order a scene goes through them: [`load`] (built-ins,
//! files, maps, group-table inheritance), [`Overrides`], `perturb`
//! ([`Scenario::perturbed`]), `validate` ([`validate`]), `plan`
//! ([`check_plan`], [`Plan`]) and `build` ([`build_world`],
//! [`Scenario::build_planned`]); `tables` documents every parameter.

mod build;
mod error;
mod fields;
pub mod generators;
mod load;
mod locate;
mod overrides;
mod perturb;
mod plan;
mod prepare;
mod schema;
mod tables;
mod validate;

pub use build::*;
pub use error::{Problem, ScenarioError, Warning};
pub use load::*;
pub use overrides::*;
pub use perturb::*;
pub use plan::*;
pub use prepare::{OVERRIDES_CONTEXT, Prepared, Source};
pub use schema::*;
pub use tables::*;
pub use validate::*;

use crate::math::{Pose, Real, Vec2, v2};

pub(crate) fn vec(p: [f64; 2]) -> Vec2 {
    v2(p[0], p[1])
}

/// The (formation, agent) speeds in force in the first group, m/s
/// (every group's: [`ResolvedGroup::speeds`]).
pub fn speeds(sc: &Scenario) -> (f64, f64) {
    sc.groups()[0].speeds()
}

pub(crate) fn pose_of(p: &[f64; 2], heading_deg: f64) -> Pose {
    Pose::new(vec(*p), heading_deg.to_radians())
}

impl Scenario {
    /// Every group with its defaults applied: the one group of a
    /// single-group scenario, or each `[[groups]]` entry in order.
    pub fn groups(&self) -> Vec<ResolvedGroup> {
        let nowhere = || PoseSpec {
            position: [0.0, 0.0],
            heading_deg: 0.0,
        };
        if self.groups.is_empty() {
            return vec![ResolvedGroup {
                name: "g0".into(),
                index: 0,
                agents: self.agents,
                start: self.start.clone().unwrap_or_else(nowhere),
                goal: self.goal.clone().unwrap_or(GoalSpec {
                    position: [0.0, 0.0],
                    heading_deg: 0.0,
                    radius: 0.05,
                }),
                formation: self.formation.clone(),
                jitter: self.jitter.clone(),
                robot: self.robot.clone(),
                planner: self.planner.clone(),
                method: self.method.clone(),
                guidance: self.guidance.clone(),
                path: String::new(),
            }];
        }
        self.groups
            .iter()
            .enumerate()
            .map(|(i, g)| ResolvedGroup {
                name: if g.name.is_empty() {
                    format!("g{i}")
                } else {
                    g.name.clone()
                },
                index: i,
                agents: g.agents.unwrap_or(self.agents),
                start: g.start.clone(),
                goal: g.goal.clone(),
                formation: g
                    .formation
                    .clone()
                    .unwrap_or_else(|| self.formation.clone()),
                jitter: g.jitter.clone().unwrap_or_else(|| self.jitter.clone()),
                robot: g.robot.clone().unwrap_or_else(|| self.robot.clone()),
                planner: g.planner.clone().unwrap_or_else(|| self.planner.clone()),
                method: g.method.clone().unwrap_or_else(|| self.method.clone()),
                guidance: g.guidance.clone().unwrap_or_else(|| self.guidance.clone()),
                path: format!("groups[{i}]."),
            })
            .collect()
    }

    /// The method's name, or the groups' distinct method names joined by
    /// `+` in group order (for folder names and titles).
    pub fn method_label(&self) -> String {
        let mut names: Vec<String> = Vec::new();
        for g in self.groups() {
            if !names.contains(&g.method.name) {
                names.push(g.method.name);
            }
        }
        names.join("+")
    }

    /// Total number of agents over all groups.
    pub fn total_agents(&self) -> usize {
        self.groups().iter().map(|g| g.agents).sum()
    }

    /// The scenario as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }
}

/// Points binned in square cells of `cell` m, for questions about what lies
/// within `cell` of a point (the 3 × 3 cells around it). Deterministic (a
/// `BTreeMap`); items come back in cell, then insertion, order.
pub(crate) struct PointBins<T> {
    cell: Real,
    bins: std::collections::BTreeMap<(i64, i64), Vec<(Vec2, T)>>,
}

impl<T> PointBins<T> {
    /// Empty bins of `cell` m (at least 1 mm).
    pub(crate) fn new(cell: Real) -> Self {
        Self {
            cell: cell.max(1e-3),
            bins: Default::default(),
        }
    }
    fn key(&self, p: Vec2) -> (i64, i64) {
        (
            (p.x / self.cell).floor() as i64,
            (p.y / self.cell).floor() as i64,
        )
    }
    /// Adds `item` at `p`.
    pub(crate) fn insert(&mut self, p: Vec2, item: T) {
        let k = self.key(p);
        self.bins.entry(k).or_default().push((p, item));
    }
    /// Whether `f` holds for some item in the cells around `p` (every item
    /// within `cell` of `p` is among them).
    pub(crate) fn any_near(&self, p: Vec2, mut f: impl FnMut(Vec2, &T) -> bool) -> bool {
        let (kx, ky) = self.key(p);
        (kx - 1..=kx + 1).any(|x| {
            (ky - 1..=ky + 1).any(|y| {
                self.bins
                    .get(&(x, y))
                    .is_some_and(|v| v.iter().any(|(q, t)| f(*q, t)))
            })
        })
    }
}
