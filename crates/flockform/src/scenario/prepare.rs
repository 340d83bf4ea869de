//! One path from a source to a scene ready to run: load → override →
//! perturb → check → plan ([`Scenario::prepare`]).

use super::*;
use crate::sim::Simulation;
use crate::world::World;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Where a scene comes from.
#[derive(Clone, Debug)]
pub enum Source {
    /// A scenario file path, or — when no such file exists — a built-in
    /// scenario or generator by name ([`load_with`]). `params` are a
    /// generator's (NAME, VALUE) parameters (files and built-in files take
    /// none). `perturb` (m, in [0, 0.5]; `None`: the file's own `perturb`)
    /// overrides a file's `perturb`; a generator also moves its widths
    /// ([`generators::Generator::generate_perturbed`]). A generator draws
    /// its random content from the overrides' seed (default 1). Labelled
    /// by the path, or `builtin:NAME`.
    Named {
        /// File path or built-in name.
        arg: String,
        /// Generator parameters (NAME, VALUE).
        params: Vec<(String, String)>,
        /// Scene perturbation, m (`None`: the file's own).
        perturb: Option<f64>,
    },
    /// A ROS map run ([`Scenario::on_map`]): the `map_server` YAML path
    /// (read relative to the working folder), the start and the goal
    /// ([x, y] m; heading in degrees, `None`: the bearing from the start to
    /// the goal). Labelled `--map MAP`.
    Map {
        /// The map's YAML path.
        map: String,
        /// Start position and heading.
        start: ([f64; 2], Option<f64>),
        /// Goal position and heading.
        goal: ([f64; 2], Option<f64>),
    },
    /// Scenario TOML text labelled `label` in messages; a relative
    /// `[world] map` is read relative to `base` (`None`: the working
    /// folder).
    Text {
        /// The TOML text.
        text: String,
        /// Name in messages (e.g. a file path).
        label: String,
        /// Folder a relative map path is read from.
        base: Option<PathBuf>,
    },
    /// A scenario in memory, labelled `label`; checked only after the
    /// overrides (like a ROS map run).
    Scenario {
        /// The scenario as made.
        scenario: Box<Scenario>,
        /// Name in messages.
        label: String,
    },
}

/// A scene that passed every check, ready to run.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// The scene that runs: overrides and perturbation applied (`perturb`
    /// 0, the description saying so), as a run writes it to scenario.toml.
    pub scenario: Scenario,
    /// What the check built for it (world and routes), which
    /// [`Scenario::build_planned`] reuses.
    pub plan: Plan,
    /// The source's name in messages (the file path, `builtin:NAME`,
    /// `--map MAP`, or the label given).
    pub label: String,
    /// Warnings about the source (deprecated keys), in file order.
    pub warnings: Vec<Warning>,
}

impl Prepared {
    /// The ready-to-run simulation of the scene: [`Scenario::build_planned`]
    /// with the plan, the world and routes not built again.
    pub fn build(&self) -> Result<Simulation, ScenarioError> {
        self.scenario.build_planned(&self.plan)
    }
}

/// What the scene is called in messages about it after the overrides in
/// [`Scenario::prepare`]: `LABEL (with command-line overrides)`.
pub const OVERRIDES_CONTEXT: &str = "with command-line overrides";

/// A loaded scene before the overrides: the scene, its label, the world
/// built when it was checked as loaded (`None`: not checked) and warnings.
struct Loaded {
    scenario: Scenario,
    label: String,
    world: Option<World>,
    warnings: Vec<Warning>,
}

impl Scenario {
    /// Loads `source`, applies `overrides` (and the source's
    /// perturbation), checks the result ([`validate`] and the route
    /// check) and plans its routes, each once: the world built by the
    /// check is the one the routes are planned on and the run uses.
    /// Problems of the scene as loaded are named by the label (with lines
    /// for file text); problems that appear after the overrides by
    /// `LABEL (with command-line overrides)`; overrides that cannot apply
    /// ([`Overrides::check`]) are [`ScenarioError::Overrides`].
    pub fn prepare(source: &Source, overrides: &Overrides) -> Result<Prepared, ScenarioError> {
        Self::prepare_as(source, overrides, Some(OVERRIDES_CONTEXT))
    }

    /// [`Scenario::prepare`], then dotted `fields` set on the result
    /// ([`Scenario::set_fields`], a relative `[world] map` read from
    /// `base`) and the result prepared again; the source's warnings are
    /// kept. No fields: [`Scenario::prepare`].
    pub fn prepare_with_fields(
        source: &Source,
        overrides: &Overrides,
        fields: &[(String, toml::Value)],
        base: Option<&Path>,
    ) -> Result<Prepared, ScenarioError> {
        let mut p = Self::prepare(source, overrides)?;
        if fields.is_empty() {
            return Ok(p);
        }
        let sc = p.scenario.set_fields(fields, &p.label, base)?;
        let source = Source::Scenario {
            scenario: Box::new(sc),
            label: p.label.clone(),
        };
        let warnings = std::mem::take(&mut p.warnings);
        let mut p = Self::prepare(&source, &Overrides::default())?;
        p.warnings = warnings;
        Ok(p)
    }

    /// [`Scenario::prepare`], naming the scene checked after the overrides
    /// `LABEL (CONTEXT)` (e.g. `compare`'s `method M, seed S`), or just
    /// `LABEL` when `context` is `None` (`validate`).
    ///
    /// `compare` prepares each seed's scene per method with
    /// `Source::Named { arg, params: drawn, perturb }` and
    /// `Overrides { method, seed: Some(seed), guidance, robot, speeds, .. }`,
    /// context `method M, seed S`.
    pub fn prepare_as(
        source: &Source,
        overrides: &Overrides,
        context: Option<&str>,
    ) -> Result<Prepared, ScenarioError> {
        Self::prepare_observed(source, overrides, context, &|_, _| {})
    }

    /// [`Scenario::prepare_as`], reporting the route searches' progress to
    /// `on_routes` ([`OnRoutes`]: searches done and in all, from any
    /// thread), for a front end to show while thousands of routes are
    /// planned. The result is the same whatever `on_routes` does.
    pub fn prepare_observed(
        source: &Source,
        overrides: &Overrides,
        context: Option<&str>,
        on_routes: &OnRoutes<'_>,
    ) -> Result<Prepared, ScenarioError> {
        let loaded = load_source(source, overrides.seed)?;
        let label = loaded.label;
        overrides
            .check(&loaded.scenario)
            .map_err(|message| ScenarioError::Overrides {
                label: label.clone(),
                message,
            })?;
        let perturb = match source {
            Source::Named { perturb, arg, .. } if !perturbs_generator(arg, *perturb) => *perturb,
            _ => None,
        };
        let mut sc = loaded.scenario.clone();
        if let Some(s) = perturb {
            sc.perturb = s;
        }
        let mut sc = sc.with(overrides);
        if let Err(p) = attach_map(&mut sc, None) {
            return Err(ScenarioError::Invalid {
                file: label,
                problems: vec![p],
            });
        }
        let file = match context {
            Some(c) => format!("{label} ({c})"),
            None => label.clone(),
        };
        let invalid = |problems| ScenarioError::Invalid {
            file: file.clone(),
            problems,
        };
        // Checked as loaded and unchanged by the overrides: not again.
        let world = match loaded.world {
            Some(w) if sc == loaded.scenario => w,
            _ => {
                let (problems, world) = validate_built(&sc);
                match world {
                    Some(w) if problems.is_empty() => w,
                    _ => return Err(invalid(problems)),
                }
            }
        };
        let mut plan = plan_on(&sc, Arc::new(world), on_routes).map_err(invalid)?;
        if plan.scenario.time_limit.is_none() {
            let routes: Vec<Option<f64>> = (0..plan.guides.len())
                .map(|g| plan.guide(g).map(|r| r.route().length()))
                .collect();
            plan.scenario.time_limit = Some(plan.scenario.derived_time_limit(&routes));
        }
        Ok(Prepared {
            scenario: plan.scenario.clone(),
            plan,
            label,
            warnings: loaded.warnings,
        })
    }
}

/// Whether `arg` names a generator (and no file) that makes the scene
/// already perturbed by `perturb`.
fn perturbs_generator(arg: &str, perturb: Option<f64>) -> bool {
    !Path::new(arg).exists()
        && perturb.unwrap_or(0.0) != 0.0
        && generators::generator(arg).is_some()
}

/// The scene of `source`, checked as loaded when it is file text or a
/// generator's.
fn load_source(source: &Source, seed: Option<u64>) -> Result<Loaded, ScenarioError> {
    match source {
        Source::Named {
            arg,
            params,
            perturb,
        } => {
            let (scenario, label, world, warnings) = load_named(arg, params, seed, *perturb)?;
            Ok(Loaded {
                scenario,
                label,
                world,
                warnings,
            })
        }
        Source::Map { map, start, goal } => Ok(Loaded {
            scenario: Scenario::on_map(map, *start, *goal),
            label: format!("--map {map}"),
            world: None,
            warnings: Vec::new(),
        }),
        Source::Text { text, label, base } => {
            let (scenario, world) = parse_built(text, label, base.as_deref())?;
            Ok(Loaded {
                warnings: deprecations(&scenario, Some(text), label),
                scenario,
                label: label.clone(),
                world: Some(world),
            })
        }
        Source::Scenario { scenario, label } => Ok(Loaded {
            warnings: deprecations(scenario, None, label),
            scenario: (**scenario).clone(),
            label: label.clone(),
            world: None,
        }),
    }
}

/// The deprecated keys `sc` uses, as warnings in file order: each
/// non-empty `method.mdrrf.waypoints` (the top level's, then each group's own),
/// at its line and column when `text` (the scenario's source, labelled
/// `label`) is given.
pub(super) fn deprecations(sc: &Scenario, text: Option<&str>, label: &str) -> Vec<Warning> {
    const OLD: &str = "method.mdrrf.waypoints";
    let warning = |path: String, line, message: String| Warning {
        file: label.into(),
        path,
        line,
        message,
    };
    let top = format!(
        "`{OLD}` is deprecated: write the waypoints as `[guidance] waypoints` (the old key is still read)"
    );
    let group = |i: usize| {
        format!(
            "`groups[{i}].{OLD}` is deprecated: write the waypoints as `waypoints` in the group's `[groups.guidance]` table (the old key is still read)"
        )
    };
    let mut out = Vec::new();
    match text {
        Some(text) => {
            let at = |path: &str| locate::locate(text, path).map(|o| locate::line_col(text, o));
            // An empty list (`waypoints = []`, as every scenario.toml
            // written before it was left out) guides nothing: no warning.
            if !sc.method.mdrrf.waypoints.is_empty()
                && let Some(l) = at(OLD)
            {
                out.push(warning(OLD.into(), Some(l), top));
            }
            for (i, g) in sc.groups.iter().enumerate() {
                let path = format!("groups[{i}].{OLD}");
                let used = g
                    .method
                    .as_ref()
                    .is_some_and(|m| !m.mdrrf.waypoints.is_empty());
                if used && let Some(l) = at(&path) {
                    out.push(warning(path, Some(l), group(i)));
                }
            }
        }
        None => {
            let old = &sc.method.mdrrf.waypoints;
            if !old.is_empty() {
                out.push(warning(OLD.into(), None, top));
            }
            for (i, g) in sc.groups.iter().enumerate() {
                if let Some(m) = &g.method
                    && !m.mdrrf.waypoints.is_empty()
                    && m.mdrrf.waypoints != *old
                {
                    out.push(warning(format!("groups[{i}].{OLD}"), None, group(i)));
                }
            }
        }
    }
    out.sort_by_key(|w| w.line);
    out
}

/// [`load_with`] keeping the world its check built: a file or built-in
/// file as written (its seed not yet overridden), or a generator's scene
/// drawn from `seed` (default 1) and, when `perturb` is not 0, perturbed;
/// with the warnings about its deprecated keys ([`deprecations`]).
pub(super) fn load_named(
    arg: &str,
    params: &[(String, String)],
    seed: Option<u64>,
    perturb: Option<f64>,
) -> Result<(Scenario, String, Option<World>, Vec<Warning>), ScenarioError> {
    let s = perturb.unwrap_or(0.0);
    let label = format!("builtin:{arg}");
    if perturbs_generator(arg, perturb)
        && let Some(g) = generators::generator(arg)
    {
        let (sc, world) = g.generate_built(params, seed.unwrap_or(1), s)?;
        let warnings = deprecations(&sc, None, &label);
        return Ok((sc, label, Some(world), warnings));
    }
    let path = Path::new(arg);
    if let Some(read) = super::load::file_text(path, params) {
        let (text, label) = read?;
        let (sc, world) = parse_built(&text, &label, path.parent())?;
        let warnings = deprecations(&sc, Some(&text), &label);
        return Ok((sc, label, Some(world), warnings));
    }
    if let Some(g) = generators::generator(arg) {
        let (sc, world) = g.generate_built(params, seed.unwrap_or(1), 0.0)?;
        let warnings = deprecations(&sc, None, &label);
        return Ok((sc, label, Some(world), warnings));
    }
    if let Some(b) = builtin(arg) {
        if let Some((k, _)) = params.first() {
            return Err(no_params(arg, k));
        }
        let (sc, world) = parse_built(b.source, &format!("builtin:{}", b.name), None)?;
        let warnings = deprecations(&sc, Some(b.source), &label);
        return Ok((sc, label, Some(world), warnings));
    }
    Err(super::load::not_found(arg))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guidance::GuidanceMode;

    fn named(arg: &str) -> Source {
        Source::Named {
            arg: arg.into(),
            params: Vec::new(),
            perturb: None,
        }
    }

    /// The scene, plan and simulation are those of the steps done by hand
    /// (load, overrides, check_plan, the perturbed scene).
    #[test]
    fn prepare_is_load_override_check_plan() {
        let o = Overrides {
            seed: Some(3),
            agents: Some(6),
            ..Overrides::default()
        };
        let p = Scenario::prepare(&named("corridor"), &o).expect("valid");
        let (sc, label) = load("corridor").expect("built-in");
        let sc = sc.with(&o);
        let plan = check_plan(&sc).expect("valid");
        assert_eq!(p.label, label);
        assert_eq!(p.scenario, sc.perturbed());
        assert!(p.warnings.is_empty());
        let a = p.build().expect("builds");
        let b = sc.perturbed().build_planned(&plan).expect("builds");
        assert_eq!(a.state_hash(), b.state_hash());
        assert_eq!(a.poses(), b.poses());
    }

    /// open-field (4 agents) with `extra` appended, as file text.
    fn open_field_with(extra: &str) -> Source {
        let text = builtin("open-field").expect("built-in").source;
        Source::Text {
            text: format!("{}{extra}", text.replace("agents = 15\n", "agents = 4\n")),
            label: "w.toml".into(),
            base: None,
        }
    }

    /// `method.mdrrf.waypoints` is read as the guidance waypoints, with a
    /// warning at its place naming the new key: the same route and run as
    /// `[guidance] waypoints`, with and without route guidance.
    #[test]
    fn old_waypoints_key_warns_and_runs_as_the_new_one() {
        let old = "\n[method.mdrrf]\nwaypoints = [[4.5, 1.5]]\n";
        let new = "\n[guidance]\nwaypoints = [[4.5, 1.5]]\n";
        for mode in [GuidanceMode::Route, GuidanceMode::None] {
            let o = Overrides {
                guidance: Some(mode),
                ..Overrides::default()
            };
            let a = Scenario::prepare(&open_field_with(old), &o).expect("valid");
            let b = Scenario::prepare(&open_field_with(new), &o).expect("valid");
            let Source::Text { text, .. } = open_field_with(old) else {
                unreachable!()
            };
            let line = text
                .lines()
                .position(|l| l.starts_with("waypoints"))
                .expect("written")
                + 1;
            assert_eq!(a.warnings.len(), 1, "{:?}", a.warnings);
            let w = &a.warnings[0];
            assert_eq!(
                (w.file.as_str(), w.path.as_str(), w.line),
                ("w.toml", "method.mdrrf.waypoints", Some((line, 1)))
            );
            assert!(w.message.contains("`[guidance] waypoints`"), "{w}");
            assert!(
                w.to_string()
                    .starts_with(&format!("w.toml:{line}:1: warning: ")),
                "{w}"
            );
            assert!(b.warnings.is_empty());
            let ga = &a.scenario.groups()[0];
            assert_eq!(ga.waypoints(), &[[4.5, 1.5]]);
            assert_eq!(ga.waypoints(), b.scenario.groups()[0].waypoints());
            if mode == GuidanceMode::Route {
                let (ra, rb) = (
                    a.plan.guide(0).expect("route"),
                    b.plan.guide(0).expect("route"),
                );
                assert_eq!(ra.route(), rb.route());
                // The route passes through the waypoint.
                assert!(ra.route().points().contains(&crate::math::v2(4.5, 1.5)));
            }
            let (mut sa, mut sb) = (a.build().expect("builds"), b.build().expect("builds"));
            for _ in 0..300 {
                sa.step();
                sb.step();
            }
            assert_eq!(sa.state_hash(), sb.state_hash(), "{mode:?}");
        }
    }

    /// Both waypoint keys at once are a problem at the old key naming both.
    #[test]
    fn both_waypoint_keys_are_an_error() {
        let both =
            "\n[method.mdrrf]\nwaypoints = [[4.5, 1.5]]\n\n[guidance]\nwaypoints = [[4.5, 1.5]]\n";
        let e = Scenario::prepare(&open_field_with(both), &Overrides::default())
            .expect_err("both keys");
        let m = e.to_string();
        assert!(m.starts_with("w.toml:"), "{m}");
        assert!(m.contains("`method.mdrrf.waypoints`: both `guidance.waypoints` and the deprecated `method.mdrrf.waypoints` are set"), "{m}");
        assert!(m.contains("hint: keep one list"), "{m}");
    }

    /// A group's own `method.mdrrf.waypoints` warns at its place, once.
    #[test]
    fn a_groups_old_waypoints_key_warns_with_its_path() {
        let text = builtin("crossing").expect("built-in").source;
        let (sc, _) = parse_built(text, "crossing", None).expect("valid");
        assert!(deprecations(&sc, Some(text), "crossing").is_empty());
        let g = &sc.groups()[0];
        let w = [
            0.5 * (g.start.position[0] + g.goal.position[0]),
            0.5 * (g.start.position[1] + g.goal.position[1]),
        ];
        let mut own = sc.clone();
        let mut m = g.method.clone();
        m.mdrrf.waypoints = vec![w];
        own.groups[0].method = Some(m);
        let ws = deprecations(&own, None, "x");
        assert_eq!(ws.len(), 1, "{ws:?}");
        assert_eq!(ws[0].path, "groups[0].method.mdrrf.waypoints");
        assert_eq!(ws[0].line, None);
    }

    /// Overrides that cannot apply, and problems that appear only after
    /// the overrides, keep the CLI's messages.
    #[test]
    fn prepare_names_what_the_overrides_broke() {
        let src = Source::Text {
            text: builtin("crossing").expect("built-in").source.into(),
            label: "x.toml".into(),
            base: None,
        };
        let o = Overrides {
            start: Some(([0.0, 0.0], None)),
            ..Overrides::default()
        };
        let e = Scenario::prepare(&src, &o).expect_err("groups have their own start");
        assert!(matches!(e, ScenarioError::Overrides { .. }));
        assert!(
            e.to_string().starts_with("x.toml: --start and --goal"),
            "{e}"
        );
        let o = Overrides {
            agents: Some(0),
            ..Overrides::default()
        };
        let e = Scenario::prepare(&named("corridor"), &o).expect_err("0 agents");
        let m = e.to_string();
        assert!(
            m.starts_with("builtin:corridor (with command-line overrides): "),
            "{m}"
        );
        let e = Scenario::prepare_as(&named("corridor"), &o, Some("method frf, seed 2"))
            .expect_err("0 agents");
        assert!(
            e.to_string()
                .starts_with("builtin:corridor (method frf, seed 2): ")
        );
    }
}
