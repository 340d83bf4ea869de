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

/// The route check's plan is what the build uses: the world is the
/// check's (built once, not twice), every group's route is the one the
/// check planned, point for point (the same as a build from scratch
/// plans), and the run is the same as one built from scratch, bit for bit:
/// one- and two-group scenes, perturbed and not. A plan made for another
/// scene is not used.
#[test]
fn the_routes_built_are_the_routes_checked() {
    for (name, perturb) in [
        ("tunnel", 0.0),
        ("u-gap", 0.1),
        ("hairpin", 0.0),
        ("crossing", 0.0),
        ("zigzag", 0.05),
    ] {
        let (mut sc, _) = scenario::load(name).expect("built-in loads");
        sc.perturb = perturb;
        let plan = scenario::check_plan(&sc).expect("valid");
        let ran = sc.perturbed();
        let mut fresh = ran.build().expect("valid");
        let mut planned = ran.build_planned(&plan).expect("valid");
        assert!(
            std::sync::Arc::ptr_eq(planned.world(), plan.world()),
            "{name}"
        );
        assert!(
            !std::sync::Arc::ptr_eq(fresh.world(), plan.world()),
            "{name}"
        );
        let mut routes = 0;
        for (i, (a, b)) in fresh.groups().iter().zip(planned.groups()).enumerate() {
            assert_eq!(
                a.guide.is_some(),
                plan.guide(i).is_some(),
                "{name} group {i}"
            );
            if let (Some(a), Some(b), Some(want)) = (&a.guide, &b.guide, plan.guide(i)) {
                assert_eq!(
                    b.route().points(),
                    want.route().points(),
                    "{name} group {i}"
                );
                assert_eq!(
                    a.route().points(),
                    want.route().points(),
                    "{name} group {i}"
                );
                routes += 1;
            }
        }
        assert_eq!(
            routes,
            fresh.groups().len(),
            "{name}: every group is route-guided"
        );
        for _ in 0..300 {
            fresh.step();
            planned.step();
        }
        assert_eq!(fresh.state_hash(), planned.state_hash(), "{name}");
    }
    let (tunnel, _) = scenario::load("tunnel").expect("built-in loads");
    let (zigzag, _) = scenario::load("zigzag").expect("built-in loads");
    let plan = scenario::check_plan(&tunnel).expect("valid");
    let sim = zigzag.build_planned(&plan).expect("valid");
    assert!(!std::sync::Arc::ptr_eq(sim.world(), plan.world()));
    assert_eq!(
        sim.state_hash(),
        zigzag.build().expect("valid").state_hash()
    );
}
