//! Route guidance (ALGORITHM §7b) in whole runs: every method follows the
//! route where the goal's bearing points into a wall, the paper's reactive
//! mode does not get there, and a scene without a route is refused before
//! any step, naming where the way is blocked.

use flockform::guidance::GuidanceMode;
use flockform::scenario::{self, Overrides};
use flockform::sim::Simulation;

fn run(name: &str, method: &str, guidance: GuidanceMode, seed: u64) -> Simulation {
    let (sc, _) = scenario::load(name).expect("built-in loads");
    let sc = sc.with(&Overrides {
        method: Some(method.into()),
        seed: Some(seed),
        guidance: Some(guidance),
        ..Overrides::default()
    });
    assert!(scenario::check(&sc).is_empty(), "{name} {method}");
    let mut sim = sc.build().expect("valid");
    sim.run(|_| {});
    sim
}

fn arrived(s: &Simulation) -> usize {
    s.arrived().iter().filter(|&&a| a).count()
}

/// The hairpin's goal lies straight behind a wall: with a route every
/// method brings all 15 agents home without a collision; without one none
/// does (the paper's mode heads into the wall).
#[test]
fn every_method_follows_the_route_around_the_hairpin() {
    for m in ["mdrrf-ls", "mdrrf-cc", "frf", "boids", "olfati-saber"] {
        let s = run("hairpin", m, GuidanceMode::Route, 1);
        assert_eq!(arrived(&s), 15, "{m} with a route");
        assert_eq!(s.counters().agent_agent_collisions, 0, "{m}");
        assert_eq!(s.counters().agent_obstacle_collisions, 0, "{m}");
        let stats = s.route_stats()[0].expect("the group has a route");
        // Around the wall's end: much longer than the 5 m straight line.
        assert!(stats.route_length > 15.0, "{m}: {stats:?}");
    }
    // The paper's formation heads into the wall and stays there. (FRF's
    // agents, free of any boundary, wall-follow around on their own.)
    for m in ["mdrrf-ls", "mdrrf-cc"] {
        let s = run("hairpin", m, GuidanceMode::None, 1);
        assert!(arrived(&s) < 14, "{m} without a route: {}", arrived(&s));
        assert!(s.route_stats()[0].is_none());
    }
}

/// A gap narrower than the formation's smallest admissible width plus the
/// margin: no route, and the problem says where and how wide; `none` runs
/// it anyway.
#[test]
fn a_gap_too_narrow_for_the_formation_is_refused_with_its_place_and_width() {
    let p = |k: &str, v: &str| (k.to_string(), v.to_string());
    let mut sc = scenario::generate("bottleneck", &[p("gap_width", "1.1")], 1).unwrap();
    assert!(
        scenario::check(&sc).is_empty(),
        "1.1 m passes at the default margin"
    );
    // A 0.35 m margin: the formation needs 2 · (0.3 + 0.35) = 1.3 m.
    sc.guidance.margin = 0.35;
    let problems = scenario::check(&sc);
    assert_eq!(problems.len(), 1, "{problems:?}");
    let msg = &problems[0].message;
    assert!(
        msg.contains("no route") && msg.contains("needs 1.30 m"),
        "{msg}"
    );
    // The wall is at x = 5 (wall_distance), the gap centred on y = 0.
    let at = msg
        .split("blocked near [")
        .nth(1)
        .and_then(|r| r.split(']').next())
        .expect("a place");
    let xy: Vec<f64> = at.split(", ").map(|v| v.parse().unwrap()).collect();
    assert!((xy[0] - 5.0).abs() < 0.3 && xy[1].abs() < 0.3, "{msg}");
    let width: f64 = msg
        .split("widest gap is about ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .unwrap()
        .parse()
        .unwrap();
    assert!(width <= 1.1 + 1e-9 && width > 0.95, "{msg}");
    let off = sc.with(&Overrides {
        guidance: Some(GuidanceMode::None),
        ..Overrides::default()
    });
    assert!(scenario::check(&off).is_empty());
}
