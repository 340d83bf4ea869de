//! The boids and Olfati-Saber baselines (issue 4) run the built-in scenarios
//! through the same trait and step loop as FRF.

use flockform::scenario::{self, Overrides, Scenario};
use flockform::sim::StopReason;

fn scenario_with(name: &str, method: &str, seed: u64) -> Scenario {
    let (sc, _) = scenario::load(name).expect("built-in scenario");
    let sc = sc.with(&Overrides {
        method: Some(method.into()),
        seed: Some(seed),
        ..Overrides::default()
    });
    let problems = scenario::validate(&sc);
    assert!(problems.is_empty(), "{problems:?}");
    sc
}

/// Runs `method` on open-field and checks arrivals and obstacle contacts.
fn open_field(method: &str) {
    let sc = scenario_with("open-field", method, 1);
    let mut sim = sc.build().expect("valid");
    assert_eq!(sim.groups()[0].method.name(), method);
    let reason = sim.run(|_| {});
    let arrived = sim.arrived().iter().filter(|&&a| a).count();
    let c = sim.counters();
    eprintln!(
        "{method} open-field seed 1: {arrived}/15 arrived, {reason:?} at {:.1} s, \
         {} agent-agent / {} agent-obstacle collisions",
        sim.time(),
        c.agent_agent_collisions,
        c.agent_obstacle_collisions
    );
    assert!(
        arrived >= 13,
        "{method}: only {arrived} of 15 agents arrived"
    );
    assert_eq!(c.agent_obstacle_collisions, 0, "{method}");
    assert_eq!(c.agent_obstacle_overlap_steps, 0, "{method}");
    // Every agent on its goal circle and still: the run ends by itself.
    assert_eq!(reason, StopReason::Settled, "{method}");
    assert!(sim.groups()[0].method.settled());
    assert!(sim.speeds().iter().all(|&v| v == 0.0));
}

#[test]
fn boids_cross_the_open_field() {
    open_field("boids");
}

#[test]
fn olfati_saber_crosses_the_open_field() {
    open_field("olfati-saber");
}

#[test]
fn baselines_are_registered_with_default_speeds() {
    for m in ["boids", "olfati-saber"] {
        assert!(flockform::methods::method(m).is_some());
        let sc = scenario_with("open-field", m, 1);
        assert_eq!(scenario::speeds(&sc), (0.07, 0.075));
        assert_eq!(
            sc.build().expect("valid").groups()[0].method.agent_speed(),
            0.075
        );
    }
}

#[test]
fn parameter_sections_are_parsed_and_validated() {
    let base = scenario::builtin("open-field").unwrap().source;
    let ok = format!(
        "{base}\n[method.boids]\nradius = 0.6\n\n[method.olfati_saber]\nd = 0.3\nr = 0.36\n"
    );
    let sc = scenario::parse(&ok, "t").expect("valid sections");
    assert_eq!(sc.method.boids.radius, 0.6);
    assert_eq!(sc.method.olfati_saber.d, 0.3);
    assert_eq!(sc.method.olfati_saber.a, 5.0, "unset fields keep defaults");
    // Unknown field.
    let bad = format!("{base}\n[method.boids]\nradios = 0.6\n");
    let e = scenario::parse(&bad, "t").unwrap_err().to_string();
    assert!(e.contains("unknown field"), "{e}");
    // Out of range, and the cross-field rules r > d, r' > d', a <= b.
    let bad = format!(
        "{base}\n[method.boids]\nfov_deg = 400.0\n\n[method.olfati_saber]\nr = 0.2\nr_beta = 0.1\na = 6.0\nh_beta = 1.0\n"
    );
    let e = scenario::parse(&bad, "t").unwrap_err().to_string();
    for path in [
        "method.boids.fov_deg",
        "method.olfati_saber.r",
        "method.olfati_saber.r_beta",
        "method.olfati_saber.b",
        "method.olfati_saber.h_beta",
    ] {
        assert!(e.contains(&format!("`{path}`")), "missing {path} in:\n{e}");
    }
}
