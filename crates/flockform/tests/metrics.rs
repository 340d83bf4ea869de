//! Metrics of whole runs agree with the simulation's own bookkeeping.

use flockform::math::{Pose, Real, v2};
use flockform::metrics::{
    MetricsCollector, MetricsParams, RunMetrics, TimeSeries, min_clearance, min_clearance_with,
};
use flockform::rng::Rng;
use flockform::scenario::{self, Overrides};
use flockform::sim::{Event, Simulation};

fn run(name: &str, method: &str, params: MetricsParams) -> (Simulation, RunMetrics, TimeSeries) {
    let (sim, m, ts, _) = run_full(name, method, params);
    (sim, m, ts)
}

/// [`run`], also returning the collector (lost agents, arrival times).
fn run_full(
    name: &str,
    method: &str,
    params: MetricsParams,
) -> (Simulation, RunMetrics, TimeSeries, MetricsCollector) {
    run_full_with(name, method, params, |_| {})
}

/// [`run_full`] with the scenario edited before it is built.
fn run_full_with(
    name: &str,
    method: &str,
    params: MetricsParams,
    edit: impl FnOnce(&mut scenario::Scenario),
) -> (Simulation, RunMetrics, TimeSeries, MetricsCollector) {
    let (sc, _) = scenario::load(name).expect("built-in loads");
    let mut sc = sc.with(&Overrides {
        method: Some(method.into()),
        ..Overrides::default()
    });
    edit(&mut sc);
    assert!(scenario::validate(&sc).is_empty());
    let mut sim = sc.build().expect("valid");
    let mut collector = MetricsCollector::new(params);
    sim.run(|s| collector.observe(s));
    let m = collector.finish(&sim);
    let ts = collector.series().clone();
    (sim, m, ts, collector)
}

fn finite(x: Option<f64>) -> bool {
    x.is_some_and(f64::is_finite)
}

/// Checks that hold for any run observed after every step.
fn check_consistent(sim: &Simulation, m: &RunMetrics, ts: &TimeSeries) {
    let n = sim.poses().len();
    let c = sim.counters();
    assert_eq!(m.agents, n);
    assert_eq!(m.steps, sim.steps());
    assert_eq!(m.observations, sim.steps() + 1);
    assert_eq!(ts.rows.len() as u64, m.observations);
    // Arrival.
    let arrived = sim.arrived().iter().filter(|&&a| a).count();
    assert_eq!(m.arrived_at_end, arrived);
    assert_eq!(m.arrival_fraction, arrived as f64 / n as f64);
    assert_eq!(m.time_to_goal_s, sim.all_arrived_at());
    let ever = sim
        .events()
        .iter()
        .filter(|e| matches!(e, Event::Arrived { .. }))
        .count();
    assert_eq!(m.ever_arrived_fraction, ever as f64 / n as f64);
    // Collisions: the counters, and one event per onset.
    assert_eq!(m.agent_agent_collisions, c.agent_agent_collisions);
    assert_eq!(m.agent_obstacle_collisions, c.agent_obstacle_collisions);
    assert_eq!(m.agent_agent_overlap_steps, c.agent_agent_overlap_steps);
    assert_eq!(
        m.agent_obstacle_overlap_steps,
        c.agent_obstacle_overlap_steps
    );
    let aa = sim
        .events()
        .iter()
        .filter(|e| matches!(e, Event::AgentAgentOverlap { .. }))
        .count() as u64;
    assert_eq!(aa, m.agent_agent_collisions);
    // Separation and clearance: finite, and consistent with overlap counts
    // (bodies with semi-axes a ≥ b cannot overlap beyond 2a, always do below 2b).
    let r = sim.robot();
    let sep = m.min_separation_m.unwrap();
    assert!(sep.is_finite() && sep > 0.0);
    if m.agent_agent_overlap_steps == 0 {
        assert!(sep >= 2.0 * r.body_b, "min separation {sep}");
    }
    if sep > 2.0 * r.body_a {
        assert_eq!(m.agent_agent_overlap_steps, 0);
    }
    let clear = m.min_clearance_m.unwrap();
    assert!(clear.is_finite());
    if m.agent_obstacle_overlap_steps == 0 {
        assert!(
            clear >= r.body_b - r.body_a - 1e-12,
            "min clearance {clear}"
        );
    }
    if clear > 0.0 {
        assert_eq!(m.agent_obstacle_overlap_steps, 0);
    }
    // Boundary: the series' outside counts add up to the counters (the
    // counters skip the initial state).
    assert_eq!(
        m.agent_steps_outside_boundary,
        c.agent_steps_outside_boundary
    );
    assert_eq!(m.max_outside_at_once, c.max_outside_at_once);
    let outside: Vec<u64> = ts.rows[1..]
        .iter()
        .map(|r| (n - r.inside_boundary) as u64)
        .collect();
    assert_eq!(outside.iter().sum::<u64>(), c.agent_steps_outside_boundary);
    assert_eq!(
        outside.iter().copied().max().unwrap_or(0),
        c.max_outside_at_once
    );
    // Boundary exits: split into two causes, the spline classes a subset;
    // each exit is followed by at least one step outside, all within the
    // counters' time outside.
    assert_eq!(
        m.boundary_exits,
        m.exits_boundary_moved + m.exits_walked_out
    );
    assert!(
        m.exits_between_samples
            .is_none_or(|e| e <= m.boundary_exits)
    );
    assert!(m.exits_force_gap.is_none_or(|e| e <= m.boundary_exits));
    let dt = sim.time() / sim.steps() as f64;
    let outside_s = c.agent_steps_outside_boundary as f64 * dt;
    assert!(m.outside_travelling_agent_s <= outside_s + 1e-9);
    assert!(m.boundary_exits as f64 * dt <= m.outside_travelling_agent_s + 1e-9);
    // Alignment, spacing, area, timing.
    for r in &ts.rows {
        assert!(r.order.is_none_or(|o| (0.0..=1.0).contains(&o)));
        assert!(r.spacing_cv.is_none_or(|c| c.is_finite() && c >= 0.0));
        assert!(r.mean_speed_mps.is_finite() && r.mean_speed_mps >= 0.0);
        assert!(r.min_separation_m.unwrap() >= sep);
    }
    assert!(ts.rows[0].order.is_none(), "everyone starts at rest");
    assert!(finite(m.order_mean) && finite(m.spacing_cv_mean));
    assert!(finite(m.area_ratio_min) && finite(m.area_ratio_max));
    assert!(m.area_ratio_min <= m.area_ratio_mean && m.area_ratio_mean <= m.area_ratio_max);
    assert!(finite(m.step_mean_ms) && finite(m.step_p95_ms) && finite(m.step_max_ms));
    assert!(m.step_p95_ms <= m.step_max_ms);
    assert!(m.entrapped_at_end <= m.entrapped_ever && m.entrapped_ever <= n);
    // Travel phase: only moving agents off their goal circle; the whole-run
    // figures are kept alongside.
    for r in &ts.rows {
        assert!(r.travelling <= n - r.arrived);
        assert_eq!(r.order.is_some(), r.travelling > 0);
        assert!(r.order_all.is_none_or(|o| (0.0..=1.0).contains(&o)));
    }
    assert!(finite(m.order_all_mean) && finite(m.spacing_cv_all_mean));
    // Lost agents: every agent that did not arrive, each with one cause;
    // entrapment (no progress) never exceeds it.
    assert_eq!(m.lost, n - m.arrived_at_end);
    let causes = m.lost_concave_pocket
        + m.lost_behind_wall
        + m.lost_outside_boundary
        + m.lost_stalled
        + m.lost_moving;
    assert_eq!(causes, m.lost);
    assert!(m.entrapped_at_end <= m.lost);
    // Arrival times: the agents that arrived, median ≤ p90 ≤ time to goal.
    if m.arrived_at_end > 0 {
        assert!(m.arrival_time_median_s <= m.arrival_time_p90_s);
        if let Some(t) = m.time_to_goal_s {
            assert!(m.arrival_time_p90_s.unwrap() <= t);
        }
    } else {
        assert_eq!(m.arrival_time_median_s, None);
    }
    // Serialises to JSON (no non-finite numbers) and the series to CSV.
    let json = serde_json::to_string(m).unwrap();
    assert!(json.contains("\"min_separation_m\":"));
    let csv = ts.to_csv();
    assert_eq!(csv.lines().count(), ts.rows.len() + 1);
}

#[test]
fn corridor_mdrrf_ls_metrics_match_the_simulation() {
    let (sim, m, ts) = run("corridor", "mdrrf-ls", MetricsParams::default());
    check_consistent(&sim, &m, &ts);
    assert!(m.has_boundary);
    assert!(finite(m.crossing_front_max_m) && finite(m.crossing_rear_max_m));
    assert!(m.crossing_front_mean_m <= m.crossing_front_max_m);
    // The tunnel squeezes the formation.
    assert!(m.area_ratio_min.unwrap() < 0.95, "{:?}", m.area_ratio_min);
    eprintln!("{}", serde_json::to_string_pretty(&m).unwrap());
}

/// The tunnel with its narrow leg and constriction at the 1.0 m minimum
/// and a 1.0 m notch squeezes the formation until agents leave it.
#[test]
fn squeezed_tunnel_boundary_exits_are_counted_and_classified() {
    let params: Vec<(String, String)> = [
        ("constriction_width", "1.0"),
        ("narrow_width", "1.0"),
        ("notch", "1.0"),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    for method in ["mdrrf-cc", "mdrrf-ls"] {
        let sc = scenario::generate("tunnel", &params, 1)
            .unwrap()
            .with(&Overrides {
                method: Some(method.into()),
                ..Overrides::default()
            });
        let mut sim = sc.build().expect("valid");
        let mut collector = MetricsCollector::default();
        sim.run(|s| collector.observe(s));
        let m = collector.finish(&sim);
        let ts = collector.series().clone();
        check_consistent(&sim, &m, &ts);
        assert!(m.boundary_exits > 0, "{method}");
        assert!(m.outside_travelling_agent_s > 0.0, "{method}");
        // Only the spline has samples to slip between.
        assert_eq!(m.exits_between_samples.is_some(), method == "mdrrf-cc");
        assert_eq!(m.exits_force_gap.is_some(), method == "mdrrf-cc");
        eprintln!(
            "{method}: exits {} (moved {}, walked {}), between samples {:?}, force gap {:?}, {:.1} agent-s outside",
            m.boundary_exits,
            m.exits_boundary_moved,
            m.exits_walked_out,
            m.exits_between_samples,
            m.exits_force_gap,
            m.outside_travelling_agent_s
        );
    }
}

#[test]
fn frf_has_no_crossings_and_a_sparse_series_keeps_the_last_row() {
    let params = MetricsParams {
        series_every: 7,
        ..MetricsParams::default()
    };
    let (sim, m, ts) = run("open-field", "frf", params);
    assert_eq!(m.crossing_front_max_m, None);
    assert_eq!((m.boundary_exits, m.exits_between_samples), (0, None));
    assert_eq!(m.crossing_missing, 0);
    assert_eq!(m.time_to_goal_s, sim.all_arrived_at());
    let obs = m.observations;
    assert_eq!(
        ts.rows.len() as u64,
        obs.div_ceil(7) + u64::from((obs - 1) % 7 != 0)
    );
    assert_eq!(ts.rows.last().unwrap().t_s, sim.time());
}

#[test]
fn corridor_frf_metrics_match_the_simulation() {
    // A run that loses agents: FRF with ALGORITHM §2's side-commitment
    // time T_h = 3 s leaves agents at the corridor's mouth (with the
    // default 1 s it brings all 15, docs/HISTORY.md §17).
    let (sim, m, ts, collector) =
        run_full_with("corridor", "frf", MetricsParams::default(), |sc| {
            sc.planner.t_h = 3.0
        });
    check_consistent(&sim, &m, &ts);
    // Every agent that did not arrive is listed, by id, with its cause.
    let lost = collector.lost_agents();
    assert_eq!(lost.len(), m.lost);
    assert!(m.lost >= 1);
    let (goals, r_goal) = sim.goals();
    for l in lost {
        assert!(!sim.arrived()[l.agent]);
        assert!(l.distance_to_goal_m > r_goal[l.agent]);
        let p = sim.poses()[l.agent].p;
        assert_eq!((l.x, l.y), (p.x, p.y));
        assert_eq!(l.distance_to_goal_m, (p - goals[l.agent]).length());
        eprintln!("lost: {}", serde_json::to_string(l).unwrap());
    }
    let times = collector.arrival_times();
    assert_eq!(
        times.iter().filter(|t| t.is_some()).count(),
        m.arrived_at_end
    );
    // ALGORITHM §8 claim 4: FRF leaves an agent behind in the tunnel, and
    // the entrapment measure finds it (an entrapped agent is never on goal).
    assert!(m.time_to_goal_s.is_none());
    assert!(m.entrapped_at_end >= 1);
    assert!(m.entrapped_at_end <= m.agents - m.arrived_at_end);
    eprintln!("{}", serde_json::to_string_pretty(&m).unwrap());
}

/// Formation and motion measures come from poses and the nominal pattern
/// only: defined for a method with a boundary and one without, the run's
/// figures are the one group's, and only the boundary method has time
/// outside a boundary.
#[test]
fn formation_metrics_are_defined_for_any_method_and_match_the_group() {
    for method in ["mdrrf-ls", "frf"] {
        let (sim, m, _) = run("corridor", method, MetricsParams::default());
        let g = &m.groups[0];
        assert_eq!(m.groups.len(), 1);
        // Agent-weighted means over one group: the group's, to rounding.
        let close = |a: Option<f64>, b: Option<f64>| {
            let (a, b) = (a.unwrap(), b.unwrap());
            assert!((a - b).abs() <= 1e-12 * b.abs(), "{method}: {a} vs {b}");
        };
        close(m.shape_error_mean_m, g.shape_error_mean_m);
        assert_eq!(m.shape_error_max_m, g.shape_error_max_m, "{method}");
        close(m.gyration_mean_m, g.gyration_mean_m);
        close(m.components_mean, g.components_mean);
        assert_eq!(m.stopped_fraction, g.stopped_fraction, "{method}");
        assert_eq!(m.accel_p99_mps2, g.accel_p99_mps2, "{method}");
        assert_eq!(m.path_ratio_mean, g.path_ratio_mean, "{method}");
        let (mean, max) = (m.shape_error_mean_m.unwrap(), m.shape_error_max_m.unwrap());
        assert!(0.0 < mean && mean <= max, "{method}: {mean} {max}");
        let rg = g.gyration_mean_m.unwrap();
        assert!(rg > 0.0 && g.gyration_nominal_m > 0.0);
        assert!(
            (m.gyration_ratio_mean.unwrap() - rg / g.gyration_nominal_m).abs() < 1e-9,
            "{method}"
        );
        let comps = g.components_mean.unwrap();
        assert!((1.0..=15.0).contains(&comps), "{method}: {comps}");
        assert!(g.comm_radius_m > 0.0);
        let split = g.split_fraction.unwrap();
        assert!((0.0..=1.0).contains(&split));
        assert!((g.split_time_s - split * g.travel_window_s).abs() < 1e-9);
        assert!(g.travel_window_s > 0.0 && g.travel_window_s <= sim.time() + 1e-9);
        assert!(m.path_ratio_mean.unwrap() > 0.5, "{method}");
        let stopped = m.stopped_fraction.unwrap();
        assert!((0.0..1.0).contains(&stopped), "{method}: {stopped}");
        match method {
            "frf" => assert_eq!(g.outside_travelling_agent_s, None),
            _ => assert_eq!(
                g.outside_travelling_agent_s,
                Some(m.outside_travelling_agent_s)
            ),
        }
    }
}

/// The ordered, capped search against the plain definition: every
/// agent's exact distance, the smallest (lowest id on ties), in the
/// tunnel and in a wide generated tunnel, agents anywhere (inside
/// obstacles and on exact ties too).
#[test]
fn min_clearance_matches_the_definition() {
    let mut rng = Rng::new(11);
    let wide = [("clearance".to_string(), "19.4".to_string())];
    let worlds = [
        scenario::load("tunnel").unwrap().0.build().unwrap(),
        scenario::generate("tunnel", &wide, 1)
            .unwrap()
            .build()
            .unwrap(),
    ];
    let mut order = Vec::new();
    for sim in &worlds {
        let world = sim.world();
        let b = world.bounds();
        for trial in 0..300 {
            let n = 1 + (rng.next_u64() % 40) as usize;
            let mut poses: Vec<Pose> = (0..n)
                .map(|_| {
                    Pose::new(
                        v2(
                            rng.range(b.min.x - 0.5, b.max.x + 0.5),
                            rng.range(b.min.y - 0.5, b.max.y + 0.5),
                        ),
                        0.0,
                    )
                })
                .collect();
            if trial % 5 == 0 && n > 2 {
                poses[n - 1] = poses[1]; // an exact tie
            }
            let want = poses
                .iter()
                .enumerate()
                .map(|(i, p)| (world.distance(p.p) - 0.0275, i))
                .fold(None, |best: Option<(Real, usize)>, (d, i)| {
                    if best.is_none_or(|b| d < b.0) {
                        Some((d, i))
                    } else {
                        best
                    }
                });
            let got = min_clearance_with(world, &poses, 0.0275, &mut order);
            assert_eq!(got, want, "trial {trial}");
            assert_eq!(min_clearance(world, &poses, 0.0275), want);
        }
    }
}

/// Brute-force recount of the meeting measures (docs/METRICS.md
/// "Meetings") at one observation: all pairs for nearness, and a hull
/// found as the pairs of agents with every other agent on their left.
#[derive(Default)]
struct MeetingRecount {
    waiting_agent_s: Vec<Real>,
    intruder_agent_s: Vec<Real>,
    t_prev: Option<Real>,
}

impl MeetingRecount {
    fn observe(&mut self, sim: &Simulation, d: Real, moving: Real) {
        let groups = sim.groups();
        let dt = self.t_prev.map_or(0.0, |t0| sim.time() - t0);
        self.t_prev = Some(sim.time());
        self.waiting_agent_s.resize(groups.len(), 0.0);
        self.intruder_agent_s.resize(groups.len(), 0.0);
        let p: Vec<_> = sim.poses().iter().map(|q| q.p).collect();
        for (gi, g) in groups.iter().enumerate() {
            let own = g.agents.clone();
            let others = (0..p.len()).filter(|j| !own.contains(j));
            let near = others
                .clone()
                .any(|j| own.clone().any(|i| (p[i] - p[j]).length() <= d));
            if near {
                let stopped = own
                    .clone()
                    .filter(|&i| !sim.arrived()[i] && sim.speeds()[i] <= moving)
                    .count();
                self.waiting_agent_s[gi] += stopped as Real * dt;
            }
            let mut edges = Vec::new();
            for a in own.clone() {
                for b in own.clone() {
                    let (pa, pb) = (p[a], p[b]);
                    if pa != pb
                        && own.clone().all(|c| {
                            let x = (pb - pa).perp_dot(p[c] - pa);
                            x > 0.0 || (x == 0.0 && (p[c] - pa).dot(p[c] - pb) <= 0.0)
                        })
                    {
                        edges.push((pa, pb));
                    }
                }
            }
            if edges.len() >= 3 {
                let inside = others
                    .filter(|&j| edges.iter().all(|&(a, b)| (b - a).perp_dot(p[j] - a) > 0.0))
                    .count();
                self.intruder_agent_s[gi] += inside as Real * dt;
            }
        }
    }
}

/// The meeting measures — time lost waiting while another group is near,
/// and agents inside another group's hull — equal a brute-force recount on
/// a head-on meeting in the sensing-only mode, where both happen; a single
/// group measures neither.
#[test]
fn meeting_measures_match_a_brute_force_recount() {
    let mut sc = scenario::generate(
        "meet",
        &[
            ("per_formation".into(), "6".into()),
            ("width".into(), "3".into()),
            ("travel".into(), "5".into()),
        ],
        1,
    )
    .unwrap();
    sc.time_limit = Some(200.0);
    // Sensing-only (no group-level layer): with the layer the head-on pair
    // keeps right and never enters the other's hull, so the scene would
    // not exercise the interpenetration count.
    sc.method.mdrrf.meet.see_formations = false;
    let mut sim = sc.build().expect("valid");
    let params = MetricsParams::default();
    let (d, moving) = (params.meeting_distance_m, params.moving_speed_mps);
    let mut collector = MetricsCollector::new(params);
    let mut recount = MeetingRecount::default();
    sim.run(|s| {
        collector.observe(s);
        recount.observe(s, d, moving);
    });
    let m = collector.finish(&sim);
    let mut intruders = 0.0;
    for (g, gm) in m.groups.iter().enumerate() {
        let n = gm.agents as Real;
        assert!(
            (gm.waiting_s - recount.waiting_agent_s[g] / n).abs() < 1e-9,
            "group {g}: {} vs {}",
            gm.waiting_s,
            recount.waiting_agent_s[g] / n
        );
        assert!((gm.intruders_agent_s - recount.intruder_agent_s[g]).abs() < 1e-9);
        assert!(gm.waiting_fraction.is_some());
        assert!(gm.interpenetrated_s <= gm.near_other_group_s + 1e-9);
        intruders += gm.intruders_agent_s;
    }
    assert!((m.interpenetration_agent_s - intruders).abs() < 1e-9);
    // The scene exercises both measures.
    assert!(
        recount.waiting_agent_s.iter().sum::<Real>() > 0.0,
        "someone waited"
    );
    assert!(intruders > 0.0, "someone went through the other's hull");
    assert!(m.waiting_fraction.unwrap() > 0.0);

    let (_, single, _) = run("corridor", "mdrrf-ls", MetricsParams::default());
    assert_eq!(single.waiting_fraction, None);
    assert_eq!(single.interpenetration_agent_s, 0.0);
    assert_eq!(single.groups[0].waiting_fraction, None);
}
