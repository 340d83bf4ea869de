//! Parameters declared once (issue 11, point 1): the declarations give the
//! checks, `flockform params`, docs/PARAMETERS.md and the JSON Schema's
//! ranges; building a simulation validates.

use flockform::formation::{BoundParams, MorphParams, SplineParams};
use flockform::guidance::GuidanceParams;
use flockform::methods::MdrrfParams;
use flockform::methods::boids::BoidsParams;
use flockform::methods::drive::DriveParams;
use flockform::methods::olfati_saber::OlfatiSaberParams;
use flockform::methods::orca::OrcaParams;
use flockform::metrics::MetricsParams;
use flockform::params::{ParamInfo, Params};
use flockform::planner::PlannerParams;
use flockform::robot::RobotParams;
use flockform::scenario::{
    self, FormationSpec, GoalSpec, GroupSpec, JitterSpec, MethodSpec, ObstacleFields, ObstacleSpec,
    PoseSpec, Scenario, ScenarioError, WorldFields, WorldSpec,
};
use std::collections::BTreeSet;
use std::path::Path;

#[test]
fn checked_in_parameters_md_is_the_generated_one() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/PARAMETERS.md");
    let text = std::fs::read_to_string(p).expect("docs/PARAMETERS.md exists");
    assert!(
        text == scenario::parameters_markdown(),
        "docs/PARAMETERS.md is out of date: run `cargo run --release -- params --markdown > docs/PARAMETERS.md`"
    );
}

/// The field names of `T` as its JSON Schema lists them (every field, also
/// those serde skips when writing).
fn schema_fields<T: schemars::JsonSchema>() -> BTreeSet<String> {
    let s = serde_json::to_value(schemars::schema_for!(T)).unwrap();
    s["properties"]
        .as_object()
        .expect("a struct")
        .keys()
        .cloned()
        .collect()
}

/// The keys `T::default()` writes.
fn written_keys<T: serde::Serialize>(v: &T) -> BTreeSet<String> {
    match serde_json::to_value(v).unwrap() {
        serde_json::Value::Object(m) => m.keys().cloned().collect(),
        _ => panic!("a struct"),
    }
}

fn names(t: &[ParamInfo]) -> BTreeSet<String> {
    t.iter().map(|p| p.name.to_string()).collect()
}

fn covered<T: Params + schemars::JsonSchema + serde::Serialize + Default>() {
    let table = names(T::PARAMS);
    assert_eq!(table.len(), T::PARAMS.len(), "a field declared twice");
    assert_eq!(
        schema_fields::<T>(),
        table,
        "{}: fields and declarations differ",
        std::any::type_name::<T>()
    );
    let written = written_keys(&T::default());
    assert!(written.is_subset(&table), "{written:?} ⊄ {table:?}");
}

#[test]
fn every_field_of_every_parameter_struct_is_declared() {
    covered::<Scenario>();
    covered::<GroupSpec>();
    covered::<PoseSpec>();
    covered::<GoalSpec>();
    covered::<FormationSpec>();
    covered::<JitterSpec>();
    covered::<MethodSpec>();
    covered::<RobotParams>();
    covered::<PlannerParams>();
    covered::<DriveParams>();
    covered::<MdrrfParams>();
    covered::<MorphParams>();
    covered::<SplineParams>();
    covered::<BoundParams>();
    covered::<BoidsParams>();
    covered::<OlfatiSaberParams>();
    covered::<OrcaParams>();
    covered::<GuidanceParams>();
    covered::<ObstacleFields>();
    covered::<WorldFields>();
    covered::<MetricsParams>();
    // Every numeric field has a range, every range a unit.
    for (prefix, table) in scenario::param_tables() {
        for p in table {
            let numeric = matches!(p.kind(), "number" | "whole number" | "array of numbers");
            let seed = prefix.is_empty() && p.name == "seed";
            assert!(
                p.range.is_some() || !numeric || seed,
                "{prefix}{}: a number without a range",
                p.name
            );
            assert_eq!(p.range.is_some(), !p.unit.is_empty(), "{prefix}{}", p.name);
        }
    }
}

#[test]
fn the_limits_used_elsewhere_are_the_declared_ones() {
    let hi = |name: &str| {
        flockform::params::param(Scenario::PARAMS, name)
            .range
            .unwrap()
            .hi
    };
    // Generators check --perturb against MAX_PERTURB; groups together
    // against MAX_AGENTS.
    assert_eq!(hi("perturb"), scenario::MAX_PERTURB);
    assert_eq!(hi("agents"), scenario::MAX_AGENTS as f64);
    assert_eq!(
        flockform::params::param(GroupSpec::PARAMS, "agents").range,
        flockform::params::param(Scenario::PARAMS, "agents").range
    );
}

/// `flockform params` lists every key a scenario file's `[world]` and its
/// obstacles can hold: `WorldFields` has exactly `WorldSpec`'s fields, and
/// `ObstacleFields` the fields of every obstacle kind, `kind` included;
/// their coordinates' range is the validator's `MAX_COORD`.
#[test]
fn params_lists_every_world_and_obstacle_field() {
    assert_eq!(schema_fields::<WorldSpec>(), names(WorldFields::PARAMS));
    let s = serde_json::to_value(schemars::schema_for!(ObstacleSpec)).unwrap();
    let mut kinds = BTreeSet::new();
    for v in s["oneOf"].as_array().expect("one schema per kind") {
        kinds.extend(v["properties"].as_object().unwrap().keys().cloned());
    }
    assert_eq!(kinds, names(ObstacleFields::PARAMS));
    let text = scenario::parameters_text();
    for key in [
        "[world]",
        "  min ",
        "  max ",
        "  map ",
        "  unknown ",
        "  center ",
        "  points ",
    ] {
        assert!(text.contains(key), "`flockform params` lacks {key:?}");
    }
    for (table, field) in [
        (WorldFields::PARAMS, "min"),
        (WorldFields::PARAMS, "max"),
        (ObstacleFields::PARAMS, "center"),
    ] {
        let r = flockform::params::param(table, field).range.unwrap();
        assert_eq!((r.lo, r.hi), (-scenario::MAX_COORD, scenario::MAX_COORD));
    }
}

fn problems<T: Params>(v: &T) -> Vec<String> {
    let mut out = Vec::new();
    v.check("", &mut out);
    out.iter()
        .map(|p| format!("{}: {}", p.path, p.message))
        .collect()
}

#[test]
fn every_default_lies_in_its_declared_range() {
    assert_eq!(problems(&Scenario::default()), Vec::<String>::new());
    assert!(problems(&GroupSpec::default()).is_empty());
    assert!(problems(&GoalSpec::default()).is_empty());
    assert!(problems(&PoseSpec::default()).is_empty());
    assert!(problems(&FormationSpec::default()).is_empty());
    assert!(problems(&JitterSpec::default()).is_empty());
    assert!(problems(&MethodSpec::default()).is_empty());
    assert!(problems(&RobotParams::default()).is_empty());
    assert!(problems(&PlannerParams::default()).is_empty());
    assert!(problems(&DriveParams::default()).is_empty());
    assert!(problems(&MdrrfParams::default()).is_empty());
    assert!(problems(&MorphParams::default()).is_empty());
    assert!(problems(&SplineParams::default()).is_empty());
    assert!(problems(&BoundParams::default()).is_empty());
    assert!(problems(&BoidsParams::default()).is_empty());
    assert!(problems(&OlfatiSaberParams::default()).is_empty());
    assert!(problems(&OrcaParams::default()).is_empty());
    assert!(problems(&GuidanceParams::default()).is_empty());
    assert!(problems(&MetricsParams::default()).is_empty());
    // The serde defaults of fields with their own default function are
    // the declared ones.
    let sc: Scenario = toml::from_str("[world]\n").unwrap();
    assert_eq!(sc, Scenario::default());
    let g: GoalSpec = toml::from_str("position = [0.0, 0.0]\n").unwrap();
    assert_eq!(g, GoalSpec::default());
}

#[test]
fn each_end_of_a_range_is_open_or_closed_as_declared() {
    // (field, value, accepted): the ends where doc and check used to
    // disagree, and their neighbours.
    let cases: &[(&str, f64, bool)] = &[
        ("planner.c_i", 0.0, true),
        ("planner.c_i", 0.999, true),
        ("planner.c_i", 1.0, false),
        ("method.mdrrf.morph.k_c", 0.99999, true),
        ("method.mdrrf.morph.k_c", 1.0, false),
        ("method.mdrrf.morph.k_c", 0.0, false),
        ("method.mdrrf.morph.m_c", 0.0, true),
        ("method.mdrrf.morph.m_c", 10.0, true),
        ("method.mdrrf.morph.m_c", 10.5, false),
        ("method.mdrrf.morph.reach_frac", 1.0, false),
        ("method.mdrrf.morph.reach_frac", 1.01, true),
        ("method.olfati_saber.h_alpha", 0.9995, true),
        ("method.olfati_saber.h_alpha", 1.0, false),
        ("robot.range_dropout", 0.99, true),
        ("robot.range_dropout", 1.0, false),
        ("dt", 0.5, true),
        ("dt", 0.0, false),
        ("dt", 1.0001, false),
    ];
    for &(path, x, ok) in cases {
        let mut sc = scenario::load("open-field").unwrap().0;
        let v = toml::Value::try_from(&sc).unwrap();
        let mut v = v;
        let mut t = &mut v;
        let parts: Vec<&str> = path.split('.').collect();
        for k in &parts[..parts.len() - 1] {
            let tab = t.as_table_mut().unwrap();
            t = tab
                .entry(k.to_string())
                .or_insert_with(|| toml::Value::Table(Default::default()));
        }
        t.as_table_mut()
            .unwrap()
            .insert(parts[parts.len() - 1].into(), toml::Value::Float(x));
        sc = v.try_into().unwrap();
        let problems = scenario::validate(&sc);
        let here: Vec<_> = problems.iter().filter(|p| p.path == path).collect();
        assert_eq!(here.is_empty(), ok, "{path} = {x}: {problems:?}");
        if !ok {
            assert!(here[0].hint.contains("valid range is"), "{:?}", here[0]);
        }
    }
}

#[test]
fn an_out_of_range_value_does_not_build() {
    let (mut sc, _) = scenario::load("open-field").unwrap();
    assert!(sc.build().is_ok());
    sc.planner.c_i = 1.0;
    let Err(ScenarioError::Invalid { problems, .. }) = sc.build() else {
        panic!("c_i = 1 built");
    };
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(problems[0].path, "planner.c_i");
    assert_eq!(problems[0].hint, "valid range is [0, 1)");
    // Read from text, the problem has its line.
    let text = scenario::builtin("open-field").unwrap().source;
    assert!(!text.contains("[planner]"));
    let text = format!("{text}\n[planner]\nc_i = 1.0\n");
    let err = scenario::parse(&text, "t.toml").unwrap_err().to_string();
    assert!(err.contains("planner.c_i"), "{err}");
    assert!(err.contains("[0, 1)"), "{err}");
    let line = text.lines().position(|l| l == "c_i = 1.0").unwrap() + 1;
    assert!(err.contains(&format!("t.toml:{line}:")), "{err}");
    // A group's out-of-range value is named under the group.
    let mut sc = scenario::load("crossing").unwrap().0;
    assert!(!sc.groups.is_empty());
    sc.groups[1].agents = Some(0);
    let Err(ScenarioError::Invalid { problems, .. }) = sc.build() else {
        panic!("a group of 0 agents built");
    };
    assert!(
        problems.iter().any(|p| p.path == "groups[1].agents"),
        "{problems:?}"
    );
}

#[test]
fn points_and_sizes_have_exactly_two_numbers() {
    // (text replaced in a minimal file, path named)
    let base = "[world]\nmin = [-3.0, -4.0]\nmax = [5.0, 5.0]\n\
                [start]\nposition = [0.0, 0.0]\n[goal]\nposition = [3.0, 0.0]\n";
    let cases: &[(&str, &str, &str)] = &[
        ("min = [-3.0, -4.0]", "min = [-3.0, -4.0, 0.0]", "world.min"),
        ("max = [5.0, 5.0]", "max = [5.0]", "world.max"),
        (
            "position = [0.0, 0.0]",
            "position = [9.0, 0.0, 1.0, 2.0]",
            "start.position",
        ),
        (
            "max = [5.0, 5.0]\n",
            "max = [5.0, 5.0]\n[[world.obstacles]]\nkind = \"rectangle\"\ncenter = [1.0, 1.0]\nsize = [1.0, 1.0, 1.0]\n",
            "world.obstacles[0].size",
        ),
        (
            "max = [5.0, 5.0]\n",
            "max = [5.0, 5.0]\n[[world.obstacles]]\nkind = \"polygon\"\npoints = [[1.0, 1.0], [2.0, 1.0, 0.0], [2.0, 2.0]]\n",
            "world.obstacles[0].points[1]",
        ),
    ];
    assert!(scenario::parse(base, "t").is_ok());
    for (from, to, path) in cases {
        let text = base.replacen(from, to, 1);
        let err = scenario::parse(&text, "t").unwrap_err().to_string();
        assert!(
            err.contains(path) || err.contains("invalid length"),
            "{to}: {err}"
        );
        assert!(err.contains("hint:"), "{err}");
    }
}
