//! Several formations in one scenario (`[[groups]]`): files written before
//! groups existed keep their meaning, groups inherit the top level field by
//! field, problems name the group, and the run reports per group.

use flockform::metrics::MetricsCollector;
use flockform::scenario::{self, FormationSpec, Scenario};

const FIELD: &str = r#"
name = "two"
time_limit = 60.0
agents = 6
[world]
min = [-10.0, -10.0]
max = [10.0, 10.0]
[robot]
omega_max = 1.5
"#;

fn parse(text: &str) -> Scenario {
    scenario::parse(text, "test.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// A single-group file and the same formation written as one `[[groups]]`
/// entry run bit for bit alike.
#[test]
fn one_group_entry_means_the_same_as_a_single_group_file() {
    let single = parse(&format!(
        "{FIELD}[start]\nposition = [-5.0, 0.0]\n[goal]\nposition = [5.0, 0.0]\n"
    ));
    let grouped = parse(&format!(
        "{FIELD}[[groups]]\nstart = {{ position = [-5.0, 0.0] }}\ngoal = {{ position = [5.0, 0.0] }}\n"
    ));
    assert_eq!(single.groups()[0].robot, grouped.groups()[0].robot);
    let (mut a, mut b) = (
        single.build().expect("valid"),
        grouped.build().expect("valid"),
    );
    for _ in 0..300 {
        a.step();
        b.step();
    }
    assert_eq!(a.state_hash(), b.state_hash());
    assert_eq!(a.poses().len(), 6);
}

/// Every built-in but the multi-group ones reads as one group with its own
/// start and goal.
#[test]
fn built_ins_are_single_group_scenarios() {
    for info in scenario::catalog() {
        let (sc, _) = scenario::load(info.name).unwrap();
        let groups = sc.groups();
        if !sc.groups.is_empty() {
            // The multi-group built-ins.
            assert!(
                ["swarm", "meet", "crossing"].contains(&info.name),
                "{}",
                info.name
            );
            assert_eq!(groups.len(), sc.groups.len());
            assert!(sc.start.is_none() && sc.goal.is_none());
            continue;
        }
        assert_eq!(groups.len(), 1, "{}", info.name);
        assert_eq!(groups[0].agents, sc.agents);
        assert_eq!(Some(&groups[0].start), sc.start.as_ref());
        assert!(scenario::validate(&sc).is_empty(), "{}", info.name);
    }
}

/// A group's table overrides only the fields it writes; the rest come from
/// the top level, then from the defaults.
#[test]
fn groups_inherit_the_top_level_field_by_field() {
    let sc = parse(&format!(
        r#"{FIELD}
[[groups]]
name = "a"
start = {{ position = [-5.0, 0.0] }}
goal = {{ position = [5.0, 0.0] }}
[[groups]]
name = "b"
agents = 4
start = {{ position = [0.0, -5.0], heading_deg = 90.0 }}
goal = {{ position = [0.0, 5.0], heading_deg = 90.0 }}
robot = {{ body_a = 0.03 }}
method = {{ name = "frf" }}
"#
    ));
    let g = sc.groups();
    assert_eq!((g[0].name.as_str(), g[1].name.as_str()), ("a", "b"));
    assert_eq!((g[0].agents, g[1].agents), (6, 4));
    assert_eq!(g[0].robot.omega_max, 1.5);
    assert_eq!(g[1].robot.omega_max, 1.5, "inherited from [robot]");
    assert_eq!(g[1].robot.body_a, 0.03, "the group's own value");
    assert_eq!(g[1].robot.rays, g[0].robot.rays, "the default");
    assert_eq!(
        (g[0].method.name.as_str(), g[1].method.name.as_str()),
        ("mdrrf-ls", "frf")
    );
    assert_eq!(sc.method_label(), "mdrrf-ls+frf");
    let sim = sc.build().expect("valid");
    assert_eq!(sim.poses().len(), 10);
    assert_eq!(sim.groups()[1].agents, 6..10);
    assert_eq!(sim.group_robot(1).body_a, 0.03);
    assert_eq!(sim.group_of()[7], 1);
}

/// Problems of a group carry its index and the place in the file; an
/// inherited value is found where the top level wrote it.
#[test]
fn problems_name_the_group_and_the_line() {
    let text = format!(
        r#"{FIELD}
[[groups]]
start = {{ position = [-5.0, 0.0] }}
goal = {{ position = [5.0, 0.0] }}
[[groups]]
start = {{ position = [0.0, -5.0] }}
goal = {{ position = [0.0, 50.0] }}
robot = {{ omega_max = -1.0 }}
"#
    );
    let err = scenario::parse(&text, "test.toml").unwrap_err().to_string();
    assert!(err.contains("groups[1].goal.position"), "{err}");
    assert!(err.contains("groups[1].robot.omega_max"), "{err}");
    assert!(!err.contains("groups[0]"), "{err}");
    let line = text
        .lines()
        .position(|l| l.contains("omega_max = -1.0"))
        .unwrap()
        + 1;
    assert!(err.contains(&format!("test.toml:{line}:")), "{err}");
}

#[test]
fn a_top_level_start_next_to_groups_and_overlapping_starts_are_refused() {
    let both = format!(
        "{FIELD}[start]\nposition = [0.0, 0.0]\n[goal]\nposition = [5.0, 0.0]\n[[groups]]\nstart = {{ position = [-5.0, 0.0] }}\ngoal = {{ position = [5.0, 0.0] }}\n"
    );
    let err = scenario::parse(&both, "t").unwrap_err().to_string();
    assert!(err.contains("next to [[groups]]"), "{err}");
    let overlap = format!(
        "{FIELD}[[groups]]\nstart = {{ position = [-5.0, 0.0] }}\ngoal = {{ position = [5.0, 0.0] }}\n[[groups]]\nstart = {{ position = [-5.3, 0.2] }}\ngoal = {{ position = [5.0, 4.0] }}\n"
    );
    let err = scenario::parse(&overlap, "t").unwrap_err().to_string();
    assert!(
        err.contains("groups 0 and 1 would start on each other"),
        "{err}"
    );
    let none = FIELD.to_string();
    let err = scenario::parse(&none, "t").unwrap_err().to_string();
    assert!(
        err.contains("has no start") && err.contains("has no goal"),
        "{err}"
    );
}

/// Two formations crossing head-on: a collision between groups counts in
/// both groups and once in the run; each group's order parameter is its own.
#[test]
fn metrics_are_reported_per_group() {
    let sc = parse(&format!(
        r#"{}
[[groups]]
start = {{ position = [-5.0, 0.0] }}
goal = {{ position = [5.0, 0.0] }}
method = {{ name = "frf" }}
[[groups]]
start = {{ position = [5.0, 0.0], heading_deg = 180.0 }}
goal = {{ position = [-5.0, 0.0], heading_deg = 180.0 }}
method = {{ name = "frf" }}
"#,
        FIELD.replace("time_limit = 60.0", "time_limit = 200.0")
    ));
    let mut sim = sc.build().expect("valid");
    let mut c = MetricsCollector::default();
    sim.run(|s| c.observe(s));
    let m = c.finish(&sim);
    assert_eq!(m.groups.len(), 2);
    let total: u64 = m.groups.iter().map(|g| g.agent_agent_collisions).sum();
    let cross: u64 = m
        .groups
        .iter()
        .map(|g| g.collisions_with_other_groups)
        .sum();
    // Inter-group onsets count twice in the sum over groups, once in the run.
    assert_eq!(total - cross / 2, m.agent_agent_collisions);
    for g in &m.groups {
        assert_eq!(g.agents, 6);
        assert_eq!(g.method, "frf");
        let arrived = sim.arrived()[g.group * 6..g.group * 6 + 6]
            .iter()
            .filter(|&&a| a)
            .count();
        assert_eq!(g.arrived_at_end, arrived);
        // Within one group the flow is one-directional: φ is high.
        assert!(g.order_mean.unwrap() > 0.5, "{g:?}");
    }
    // The run's φ is the travelling-weighted mean of the groups', so it
    // stays high although the two flows oppose each other.
    assert!(m.order_mean.unwrap() > 0.5, "{:?}", m.order_mean);
}

/// The nominal size follows the agent count (the paper's density), and an
/// explicit axis wins.
#[test]
fn formation_size_follows_the_agent_count() {
    let f = FormationSpec::default();
    assert_eq!(f.size(15), (1.10, 1.00));
    assert_eq!(f.size(5), (1.10, 1.00));
    let (a, b) = f.size(60);
    assert!((a - 2.2).abs() < 1e-12 && (b - 2.0).abs() < 1e-12);
    let g = FormationSpec {
        a_f: Some(3.0),
        b_f: None,
    };
    assert_eq!(g.size(60).0, 3.0);
    // The density rule keeps the reference points as far apart at 400
    // agents as at 15; the paper's fixed ellipse packs them 5× closer.
    let closest = |n: usize, (a, b): (f64, f64)| {
        let pts = flockform::methods::frf::nominal_layout(n, a, b);
        let mut best = f64::INFINITY;
        for (i, p) in pts.iter().enumerate() {
            for q in &pts[i + 1..] {
                best = best.min((*p - *q).length());
            }
        }
        best
    };
    let base = closest(15, f.size(15));
    let dense = closest(400, f.size(400));
    assert!(
        dense > 0.7 * base && dense < 1.4 * base,
        "{base} vs {dense}"
    );
    assert!(closest(400, (1.1, 1.0)) < 0.3 * base);
    // And a 400-agent scenario with the default size validates (the turn
    // limit scales with the size).
    let mut sc = parse(&format!(
        "{FIELD}[start]\nposition = [0.0, 0.0]\n[goal]\nposition = [2.0, 0.0]\n"
    ));
    sc.agents = 400;
    let problems = scenario::validate(&sc);
    assert!(problems.is_empty(), "{problems:?}");
    assert!(sc.groups()[0].drive().psi_rate_max < 0.05 * 0.25);
}

/// `compare` aggregates per group: one `group gK: …` row per group metric.
#[test]
fn compare_tables_have_rows_per_group() {
    use flockform::experiment;
    let text = format!(
        r#"{FIELD}
[[groups]]
start = {{ position = [-5.0, 0.0] }}
goal = {{ position = [-1.0, 0.0] }}
[[groups]]
start = {{ position = [5.0, 4.0], heading_deg = 180.0 }}
goal = {{ position = [1.0, 4.0], heading_deg = 180.0 }}
"#
    );
    let base = parse(&text);
    let methods = vec!["frf".to_string()];
    let runs = experiment::compare(
        &methods,
        &[1, 2],
        |m, s| {
            base.clone().with(&scenario::Overrides {
                method: Some(m.into()),
                seed: Some(s),
                ..Default::default()
            })
        },
        || {},
    )
    .expect("valid");
    assert!(runs.iter().all(|r| r.metrics.groups.len() == 2));
    assert!(runs.iter().all(|r| r.metrics.groups[1].method == "frf"));
    let table = experiment::aggregate(&methods, &runs);
    let row = |key: &str| table.rows.iter().find(|r| r.0 == key).map(|r| r.2[0].n);
    assert_eq!(row("g0.arrival_fraction"), Some(2));
    assert_eq!(row("g1.agent_agent_collisions"), Some(2));
    assert!(table.to_markdown().contains("group g1: arrival fraction"));
    let v = experiment::metric_value(&runs[0].metrics, "g1.arrival_fraction").unwrap();
    assert_eq!(v, runs[0].metrics.groups[1].arrival_fraction);
}

/// Formations that see formations (issue 30, ALGORITHM §10): in the `meet`
/// generator's head-on field both formations keep to their own right, so
/// they pass each other on opposite sides, without interpenetrating; in
/// the sensing-only mode (`[method.mdrrf.meet] see_formations = false`)
/// the layer is off and the run differs.
#[test]
fn head_on_formations_pass_each_other_on_their_right() {
    let sc = scenario::generate("meet", &[], 1).unwrap();
    let mut sim = sc.build().expect("valid");
    let mut passed = None;
    let mut collector = flockform::metrics::MetricsCollector::default();
    sim.run(|s| {
        collector.observe(s);
        let c: Vec<_> = s
            .groups()
            .iter()
            .map(|g| {
                let p = &s.poses()[g.agents.clone()];
                p.iter().map(|q| q.p).sum::<flockform::math::Vec2>() / p.len() as f64
            })
            .collect();
        if passed.is_none() && c[0].x >= c[1].x {
            passed = Some((c[0], c[1]));
        }
    });
    let m = collector.finish(&sim);
    let (west, east) = passed.expect("the formations pass each other");
    assert!(
        west.y < east.y - 1.0,
        "west {west} passes right of east {east}"
    );
    assert_eq!(m.arrived_at_end, m.agents);
    assert_eq!(m.agent_agent_collisions, 0);
    assert!(
        m.interpenetration_agent_s < 1.0,
        "{}",
        m.interpenetration_agent_s
    );

    let mut off = sc.clone();
    off.method.mdrrf.meet.see_formations = false;
    let mut a = sc.build().unwrap();
    let mut b = off.build().unwrap();
    for _ in 0..1500 {
        a.step();
        b.step();
    }
    assert_ne!(a.state_hash(), b.state_hash(), "the layer acts here");
}

/// Where no other formation comes within the layer's range, the layer
/// changes nothing: two formations in lanes 14 m apart give the same bits
/// with the layer on and off.
#[test]
fn formations_far_apart_are_bit_identical_with_and_without_the_layer() {
    let sc = parse(&format!(
        r#"{FIELD}
[[groups]]
name = "a"
start = {{ position = [-5.0, -7.0] }}
goal = {{ position = [5.0, -7.0] }}
[[groups]]
name = "b"
start = {{ position = [5.0, 7.0], heading_deg = 180.0 }}
goal = {{ position = [-5.0, 7.0], heading_deg = 180.0 }}
"#
    ));
    let mut off = sc.clone();
    off.method.mdrrf.meet.see_formations = false;
    let mut a = sc.build().unwrap();
    let mut b = off.build().unwrap();
    for _ in 0..600 {
        a.step();
        b.step();
    }
    assert_eq!(a.state_hash(), b.state_hash());
}
