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
        let plan = plan_on(&sc, Arc::new(world)).map_err(invalid)?;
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
            let (scenario, label, world) = load_named(arg, params, seed, *perturb)?;
            Ok(Loaded {
                scenario,
                label,
                world,
                warnings: Vec::new(),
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
                scenario,
                label: label.clone(),
                world: Some(world),
                warnings: Vec::new(),
            })
        }
        Source::Scenario { scenario, label } => Ok(Loaded {
            scenario: (**scenario).clone(),
            label: label.clone(),
            world: None,
            warnings: Vec::new(),
        }),
    }
}

/// [`load_with`] keeping the world its check built: a file or built-in
/// file as written (its seed not yet overridden), or a generator's scene
/// drawn from `seed` (default 1) and, when `perturb` is not 0, perturbed.
pub(super) fn load_named(
    arg: &str,
    params: &[(String, String)],
    seed: Option<u64>,
    perturb: Option<f64>,
) -> Result<(Scenario, String, Option<World>), ScenarioError> {
    let s = perturb.unwrap_or(0.0);
    if perturbs_generator(arg, perturb)
        && let Some(g) = generators::generator(arg)
    {
        let (sc, world) = g.generate_built(params, seed.unwrap_or(1), s)?;
        return Ok((sc, format!("builtin:{arg}"), Some(world)));
    }
    let path = Path::new(arg);
    if let Some(read) = super::load::file_text(path, params) {
        let (text, label) = read?;
        let (sc, world) = parse_built(&text, &label, path.parent())?;
        return Ok((sc, label, Some(world)));
    }
    if let Some(g) = generators::generator(arg) {
        let (sc, world) = g.generate_built(params, seed.unwrap_or(1), 0.0)?;
        return Ok((sc, format!("builtin:{arg}"), Some(world)));
    }
    if let Some(b) = builtin(arg) {
        if let Some((k, _)) = params.first() {
            return Err(no_params(arg, k));
        }
        let (sc, world) = parse_built(b.source, &format!("builtin:{}", b.name), None)?;
        return Ok((sc, format!("builtin:{arg}"), Some(world)));
    }
    if arg.ends_with(".toml") || arg.contains('/') {
        Err(ScenarioError::Io {
            path: path.into(),
            source: std::io::Error::from(std::io::ErrorKind::NotFound),
        })
    } else {
        Err(ScenarioError::UnknownBuiltin {
            name: arg.into(),
            available: builtin_names(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
