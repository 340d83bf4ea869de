//! The paper's method in whole runs: MDRRF-LS and MDRRF-CC against FRF, in
//! the paper's own reactive mode (no route guidance), as the paper ran them.

use flockform::scenario::{self, Overrides};
use flockform::sim::Simulation;

fn run(name: &str, method: &str, seed: u64) -> Simulation {
    let (sc, _) = scenario::load(name).expect("built-in loads");
    let sc = sc.with(&Overrides {
        method: Some(method.into()),
        seed: Some(seed),
        guidance: Some(flockform::guidance::GuidanceMode::None),
        ..Overrides::default()
    });
    assert!(scenario::validate(&sc).is_empty());
    let mut sim = sc.build().expect("valid");
    let mut refs_outside = 0usize;
    sim.run(|s| {
        // Reference points must lie inside the boundary they are spaced in.
        for g in s.groups() {
            let mut sample = Default::default();
            g.method.sample(&mut sample);
            let flockform::sim::record::GroupSample { refs, .. } = sample;
            refs_outside += refs
                .iter()
                .filter(|&&r| g.method.outside(r) == Some(true))
                .count();
        }
    });
    assert_eq!(
        refs_outside, 0,
        "{method} on {name}: reference points left the boundary"
    );
    sim
}

fn arrived(s: &Simulation) -> usize {
    s.arrived().iter().filter(|&&a| a).count()
}

/// Issue 3: in the 1.2 m corridor (narrower than the 2.0 m formation)
/// MDRRF-LS brings at least 14 of 15 agents home without touching a wall,
/// and FRF does no better on the same seed. (With T_h = 3 s FRF lost agents
/// at the corridor's mouth and LS did strictly better; with the default
/// T_h = 1 s FRF brings all 15 too, docs/HISTORY.md §17.)
#[test]
fn mdrrf_ls_passes_the_corridor_and_frf_does_no_better() {
    let (mut ls_total, mut frf_total) = (0, 0);
    for seed in 1..=3 {
        let ls = run("corridor", "mdrrf-ls", seed);
        let frf = run("corridor", "frf", seed);
        assert!(
            arrived(&ls) >= 14,
            "seed {seed}: mdrrf-ls {} of 15",
            arrived(&ls)
        );
        assert_eq!(ls.counters().agent_obstacle_collisions, 0, "seed {seed}");
        assert_eq!(ls.counters().agent_obstacle_overlap_steps, 0, "seed {seed}");
        assert!(
            arrived(&ls) >= arrived(&frf),
            "seed {seed}: ls {} < frf {}",
            arrived(&ls),
            arrived(&frf)
        );
        ls_total += arrived(&ls);
        frf_total += arrived(&frf);
    }
    assert!(
        ls_total >= frf_total && ls_total >= 14 * 3,
        "over seeds 1-3: ls {ls_total}, frf {frf_total}"
    );
}

/// The paper's claim 1: LS fits bound the agents better than CC splines.
#[test]
fn ls_keeps_agents_inside_better_than_cc() {
    let ls = run("corridor", "mdrrf-ls", 1);
    let cc = run("corridor", "mdrrf-cc", 1);
    assert!(
        ls.counters().agent_steps_outside_boundary < cc.counters().agent_steps_outside_boundary,
        "ls {:?} cc {:?}",
        ls.counters(),
        cc.counters()
    );
    assert_eq!(cc.counters().agent_obstacle_collisions, 0);
}

/// The paper's speeds are each method's defaults.
#[test]
fn paper_speeds_are_the_defaults() {
    let (sc, _) = scenario::load("corridor").unwrap();
    for (m, vf, va) in [("mdrrf-cc", 0.07, 0.075), ("mdrrf-ls", 0.11, 0.117)] {
        let sc = sc.clone().with(&Overrides {
            method: Some(m.into()),
            ..Overrides::default()
        });
        assert_eq!(scenario::speeds(&sc), (vf, va), "{m}");
        let sim = sc.build().expect("valid");
        assert_eq!(sim.groups()[0].method.agent_speed(), va);
        assert_eq!(sim.groups()[0].method.name(), m);
    }
    assert_eq!(scenario::MethodSpec::default().name, "mdrrf-ls");
}

/// Every reference point lies inside the boundary for N = 1…200 at the start.
#[test]
fn reference_points_start_inside_for_any_group_size() {
    for method in ["mdrrf-ls", "mdrrf-cc"] {
        for n in [1, 2, 3, 4, 5, 7, 15, 16, 40, 41, 100, 200] {
            let (sc, _) = scenario::load("open-field").unwrap();
            let sc = sc.with(&Overrides {
                method: Some(method.into()),
                agents: Some(n),
                ..Overrides::default()
            });
            let sim = sc.build().expect("valid");
            let g = &sim.groups()[0];
            let mut s = Default::default();
            g.method.sample(&mut s);
            let flockform::sim::record::GroupSample { refs, .. } = s;
            assert_eq!(refs.len(), n);
            assert!(
                refs.iter().all(|&r| g.method.outside(r) == Some(false)),
                "{method} N={n}"
            );
        }
    }
}

fn centers(sim: &mut Simulation, steps: usize) -> Vec<(flockform::math::Vec2, Vec<bool>)> {
    let mut out = Vec::new();
    for _ in 0..steps {
        sim.step();
        let mut s = flockform::sim::record::GroupSample::default();
        sim.groups()[0].method.sample(&mut s);
        out.push((s.center, s.sensor_blocked));
    }
    out
}

/// Optional waypoints (a guide path, `[guidance] waypoints`) pull the
/// formation through them in order.
#[test]
fn waypoints_guide_the_formation() {
    let text = scenario::builtin("open-field").unwrap().source.replace(
        "[method]\nname = \"mdrrf-ls\"",
        "[method]\nname = \"mdrrf-ls\"\n\n[guidance]\nwaypoints = [[4.5, 2.5]]",
    );
    assert!(text.contains("waypoints"));
    let sc = scenario::parse(&text, "waypoint").expect("valid");
    let mut sim = sc.build().expect("valid");
    let track = centers(&mut sim, 3000);
    let closest = track
        .iter()
        .map(|(c, _)| (*c - flockform::math::v2(4.5, 2.5)).length())
        .fold(f64::INFINITY, f64::min);
    assert!(
        closest <= 0.5 + 1e-9,
        "the frame passed {closest:.2} m from the waypoint"
    );
    // Without the waypoint the frame goes straight (y stays near 0).
    let (plain, _) = scenario::load("open-field").unwrap();
    let mut sim = plain.build().expect("valid");
    let track = centers(&mut sim, 3000);
    assert!(track.iter().all(|(c, _)| c.y.abs() < 0.05));
}

/// The formation slows when its front sensor is blocked (v_f·max(0.3, 1 − δ₁)).
#[test]
fn formation_slows_when_the_front_is_blocked() {
    let text = scenario::builtin("open-field").unwrap().source.replace(
        "[start]",
        "[[world.obstacles]]\nkind = \"wall\"\npoints = [[5.0, -10.0], [5.0, 10.0]]\nthickness = 0.05\n\n[start]",
    );
    let mut sc = scenario::parse(&text, "wall-ahead").expect("valid");
    // The wall closes the field: no route, so the paper's reactive mode
    // (what an unguided build used to fall back to).
    sc.guidance.mode = flockform::guidance::GuidanceMode::None;
    let dt = sc.dt;
    let mut sim = sc.build().expect("valid");
    let track = centers(&mut sim, 1500);
    let speed = |k: usize| (track[k].0 - track[k - 1].0).length() / dt;
    let free = (1..track.len())
        .find(|&k| !track[k].1[0])
        .map(speed)
        .unwrap();
    let blocked: Vec<usize> = (1..track.len()).filter(|&k| track[k].1[0]).collect();
    assert!(!blocked.is_empty(), "the front sensor never saw the wall");
    let slowest = blocked
        .iter()
        .map(|&k| speed(k))
        .fold(f64::INFINITY, f64::min);
    assert!((free - 0.11).abs() < 1e-9, "free speed {free}");
    assert!(
        slowest < 0.5 * free,
        "blocked speed {slowest} vs free {free}"
    );
    // The frame never crosses the wall.
    assert!(track.iter().all(|(c, _)| c.x < 5.0));
}

/// `ref_speed_cap` accepts 0 (limit off) and [0.5, 10]; anything else is a
/// problem naming the field and how to fix it.
#[test]
fn ref_speed_cap_is_validated() {
    let (sc, _) = scenario::load("u-gap").expect("built-in");
    for (cap, ok) in [
        (1.0, true),
        (0.0, true),
        (1.5, true),
        (0.2, false),
        (f64::NAN, false),
        (11.0, false),
    ] {
        let mut s = sc.clone();
        s.method.mdrrf.ref_speed_cap = cap;
        let problems = scenario::validate(&s);
        assert_eq!(problems.is_empty(), ok, "cap {cap}: {problems:?}");
        if !ok {
            assert!(
                problems
                    .iter()
                    .any(|p| p.path == "method.mdrrf.ref_speed_cap"
                        && p.hint.contains("0 or [0.5, 10]")),
                "cap {cap}: {problems:?}"
            );
        }
    }
}

/// The hand-over brings a 100-agent formation onto its goal layout: every
/// agent arrives, with zero collisions; without it (`handover_radius = 0`)
/// agents stay on the frame's points, off their goal circles (README,
/// Group size).
#[test]
fn hand_over_brings_a_large_formation_onto_its_goal_layout() {
    let (sc, _) = scenario::load("open-field").expect("built-in");
    let sc = sc.with(&Overrides {
        agents: Some(100),
        ..Overrides::default()
    });
    assert!(scenario::validate(&sc).is_empty());
    let mut on = sc.build().expect("valid");
    on.run(|_| {});
    assert_eq!(arrived(&on), 100);
    assert_eq!(on.counters().agent_agent_collisions, 0);
    assert_eq!(on.counters().agent_obstacle_collisions, 0);
    let mut off_sc = sc.clone();
    off_sc.method.mdrrf.handover_radius = 0.0;
    // As long again as the hand-over needed, plus 30 s.
    off_sc.time_limit = Some(on.time() + 30.0);
    let mut off = off_sc.build().expect("valid");
    off.run(|_| {});
    assert!(
        arrived(&off) < 100,
        "{} arrived without the hand-over",
        arrived(&off)
    );
}

/// `handover_radius` takes 0 (off) or [0.05, 10] m, `dropout_hold`
/// [0, 5] s; anything else is a problem naming the field.
#[test]
fn hand_over_and_dropout_hold_are_validated() {
    let (sc, _) = scenario::load("tunnel").expect("built-in");
    for (r, ok) in [
        (0.5, true),
        (0.0, true),
        (10.0, true),
        (0.01, false),
        (-1.0, false),
        (f64::INFINITY, false),
    ] {
        let mut s = sc.clone();
        s.method.mdrrf.handover_radius = r;
        let problems = scenario::validate(&s);
        assert_eq!(problems.is_empty(), ok, "radius {r}: {problems:?}");
        if !ok {
            assert!(
                problems
                    .iter()
                    .any(|p| p.path == "method.mdrrf.handover_radius"
                        && p.hint.contains("0 or [0.05, 10]")),
                "{problems:?}"
            );
        }
    }
    for (h, ok) in [
        (0.15, true),
        (0.0, true),
        (5.0, true),
        (-0.1, false),
        (6.0, false),
    ] {
        let mut s = sc.clone();
        s.method.mdrrf.dropout_hold = h;
        let problems = scenario::validate(&s);
        assert_eq!(problems.is_empty(), ok, "hold {h}: {problems:?}");
        if !ok {
            assert!(
                problems
                    .iter()
                    .any(|p| p.path == "method.mdrrf.dropout_hold"),
                "{problems:?}"
            );
        }
    }
}
