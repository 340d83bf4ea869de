//! Measures on hand-made configurations with known answers.

use super::*;
use crate::math::{PI, v2};
use crate::world::Obstacle;

fn pose(x: Real, y: Real, theta: Real) -> Pose {
    Pose::new(v2(x, y), theta)
}

#[track_caller]
fn close(got: Real, want: Real) {
    assert!((got - want).abs() < 1e-12, "got {got}, want {want}");
}

#[test]
fn aligned_headings_give_order_one() {
    let poses: Vec<Pose> = (0..10).map(|i| pose(i as Real, 0.3, 0.7)).collect();
    close(order_parameter(&poses, &[0.1; 10], 1e-3).unwrap(), 1.0);
    // One moving agent is aligned with itself.
    close(order_parameter(&poses[..1], &[0.1], 1e-3).unwrap(), 1.0);
}

#[test]
fn opposite_headings_give_order_zero() {
    let poses = [
        pose(0.0, 0.0, 0.0),
        pose(1.0, 0.0, PI),
        pose(0.0, 1.0, 0.5 * PI),
        pose(1.0, 1.0, -0.5 * PI),
    ];
    assert!(order_parameter(&poses, &[0.1; 4], 1e-3).unwrap() < 1e-12);
    // Two perpendicular: ‖(1, 1)/2‖ = 1/√2.
    let perp = [pose(0.0, 0.0, 0.0), pose(0.0, 0.0, 0.5 * PI)];
    close(
        order_parameter(&perp, &[0.1, 0.1], 1e-3).unwrap(),
        0.5_f64.sqrt(),
    );
}

#[test]
fn stopped_agents_do_not_count_in_order() {
    let poses = [pose(0.0, 0.0, 0.0), pose(1.0, 0.0, PI), pose(2.0, 0.0, 0.0)];
    // The agent facing the other way is stopped: the movers are aligned.
    close(
        order_parameter(&poses, &[0.1, 0.0, 0.1], 1e-3).unwrap(),
        1.0,
    );
    assert_eq!(order_parameter(&poses, &[0.0; 3], 1e-3), None);
    assert_eq!(order_parameter(&[], &[], 1e-3), None);
}

#[test]
fn arrived_agents_do_not_count_in_travel_order() {
    // Three travellers heading east; two arrived agents still creeping (v
    // above the moving threshold) while they turn to park, facing west.
    let poses = [
        pose(0.0, 0.0, 0.0),
        pose(1.0, 0.0, 0.0),
        pose(2.0, 0.0, 0.0),
        pose(9.0, 0.0, PI),
        pose(9.5, 0.0, PI),
    ];
    let speeds = [0.1, 0.1, 0.1, 0.01, 0.01];
    let on_goal = [false, false, false, true, true];
    // Counting the parked pair: ‖(3 − 2, 0)/5‖ = 0.2.
    close(order_parameter(&poses, &speeds, 1e-3).unwrap(), 0.2);
    // Travel phase: only the three travellers, all aligned.
    close(
        travel_order_parameter(&poses, &speeds, &on_goal, 1e-3).unwrap(),
        1.0,
    );
    // Nobody travelling: undefined, even though agents move.
    assert_eq!(
        travel_order_parameter(&poses, &speeds, &[true; 5], 1e-3),
        None
    );
    // A stopped traveller does not count either.
    let mut slow = speeds;
    slow[1] = 0.0;
    close(
        travel_order_parameter(&poses, &slow, &on_goal, 1e-3).unwrap(),
        1.0,
    );
}

fn lattice(k: usize, spacing: Real) -> Vec<Pose> {
    (0..k * k)
        .map(|i| pose((i % k) as Real * spacing, (i / k) as Real * spacing, 0.0))
        .collect()
}

#[test]
fn square_lattice_has_zero_spacing_cv() {
    let mut nn = Vec::new();
    nearest_neighbour_distances(&lattice(4, 0.4), &mut nn);
    assert_eq!(nn.len(), 16);
    for d in &nn {
        close(*d, 0.4);
    }
    assert!(coefficient_of_variation(&nn).unwrap() < 1e-12);
}

#[test]
fn grid_neighbours_match_brute_force() {
    // 144 agents (grid path), jittered deterministically, one far outlier.
    let mut poses = lattice(12, 0.3);
    for (i, p) in poses.iter_mut().enumerate() {
        let j = (i as Real * 0.618_033_988_7).fract() - 0.5;
        p.p += v2(0.1 * j, -0.07 * j);
    }
    poses.push(pose(40.0, -3.0, 0.0));
    let mut brute = Vec::new();
    nearest_neighbour_distances(&poses, &mut brute);
    let mut grid = Vec::new();
    Neighbours::new(0.1375).distances(&poses, &mut grid);
    assert_eq!(brute, grid);
}

/// The collector's path: a shared index built elsewhere (cells unlike the
/// search's own), a subset of picked agents whose neighbours are only
/// other picked agents, against brute force over the subset.
#[test]
fn shared_index_neighbours_of_a_subset_match_brute_force() {
    let mut poses = lattice(14, 0.25);
    for (i, p) in poses.iter_mut().enumerate() {
        let j = (i as Real * 0.618_033_988_7).fract() - 0.5;
        p.p += v2(0.08 * j, 0.05 * j);
    }
    poses.push(pose(-30.0, 12.0, 0.0));
    let pick: Vec<bool> = (0..poses.len()).map(|i| i % 3 != 1).collect();
    for cell in [0.05, 0.37, 2.0] {
        let mut index = crate::spatial::AgentIndex::new(cell);
        index.rebuild(&poses);
        let subset: Vec<Pose> = (0..poses.len())
            .filter(|&i| pick[i])
            .map(|i| poses[i])
            .collect();
        let mut brute = Vec::new();
        nearest_neighbour_distances(&subset, &mut brute);
        let mut got = Vec::new();
        let mut nb = Neighbours::new(1.0);
        nb.distances_in(&index, &poses, Some(&pick), &mut got);
        assert_eq!(brute, got, "cell {cell}");
        let mut all = Vec::new();
        nearest_neighbour_distances(&poses, &mut all);
        nb.distances_in(&index, &poses, None, &mut got);
        assert_eq!(all, got, "cell {cell}, all agents");
    }
}

#[test]
fn two_distance_configuration_has_known_cv() {
    // Points at x = 0, 1, 3: nearest-neighbour distances 1, 1, 2;
    // μ = 4/3, σ = √(2/9), CV = 1/(2√2).
    let poses = [
        pose(0.0, 0.0, 0.0),
        pose(1.0, 0.0, 0.0),
        pose(3.0, 0.0, 0.0),
    ];
    let mut nn = Vec::new();
    nearest_neighbour_distances(&poses, &mut nn);
    assert_eq!(nn, vec![1.0, 1.0, 2.0]);
    close(
        coefficient_of_variation(&nn).unwrap(),
        1.0 / (2.0 * 2.0_f64.sqrt()),
    );
}

#[test]
fn spacing_edge_cases() {
    let mut nn = vec![7.0];
    nearest_neighbour_distances(&[pose(0.0, 0.0, 0.0)], &mut nn);
    assert!(nn.is_empty(), "one agent has no neighbour");
    assert_eq!(coefficient_of_variation(&nn), None);
    assert_eq!(coefficient_of_variation(&[0.0, 0.0]), None);
}

/// A synthetic run: 0.05 s steps for 60 s, distance-to-goal tracks by agent.
fn run_tracker(tracks: &[&dyn Fn(Real) -> (Real, bool)]) -> (EntrapmentTracker, Vec<Real>) {
    let mut tr = EntrapmentTracker::new(30.0, 0.05, 0.5);
    let mut first_trapped = vec![Real::NAN; tracks.len()];
    for k in 0..=1200 {
        let t = k as Real * 0.05;
        let (d, on): (Vec<Real>, Vec<bool>) = tracks.iter().map(|f| f(t)).unzip();
        tr.observe(t, &d, &on);
        for (i, &e) in tr.entrapped().iter().enumerate() {
            if e && first_trapped[i].is_nan() {
                first_trapped[i] = t;
            }
        }
    }
    (tr, first_trapped)
}

#[test]
fn entrapment_flags_stuck_not_moving_agents() {
    let moving = |t: Real| (10.0 - 0.01 * t, false); // 0.30 m per window
    let stuck = |_t: Real| (5.0, false);
    let creeping = |t: Real| (5.0 - 0.001 * t, false); // 0.03 m per window
    let parked = |_t: Real| (0.01, true); // still, but on its goal circle
    let freed = |t: Real| {
        (
            if t < 40.0 {
                5.0
            } else {
                5.0 - 0.1 * (t - 40.0)
            },
            false,
        )
    };
    let (tr, first) = run_tracker(&[&moving, &stuck, &creeping, &parked, &freed]);
    assert!(first[0].is_nan() && first[3].is_nan());
    // The window first fills at t = 30 s (snapshot at t = 0).
    close(first[1], 30.0);
    close(first[2], 30.0);
    close(first[4], 30.0);
    assert_eq!(tr.entrapped(), &[false, true, true, false, false]);
    assert_eq!((tr.count_now(), tr.count_ever(), tr.onsets()), (2, 3, 3));
    close(tr.first().unwrap(), 30.0);
}

#[test]
fn no_entrapment_before_the_window_fills() {
    let mut tr = EntrapmentTracker::new(30.0, 0.05, 0.5);
    for k in 0..599 {
        tr.observe(k as Real * 0.05, &[5.0], &[false]);
        assert_eq!(tr.count_now(), 0);
    }
}

#[test]
fn time_to_goal_is_the_last_entry_of_the_last_agent() {
    let mut a = ArrivalTracker::default();
    assert_eq!(a.time_to_goal(), None);
    let seq: [(Real, [bool; 2]); 6] = [
        (0.0, [false, false]),
        (1.0, [true, false]),
        (2.0, [false, true]), // agent 0 leaves again
        (3.0, [true, true]),  // all on goal: entered at 3 (agent 0), 2 (agent 1)
        (4.0, [true, true]),
        (5.0, [true, true]),
    ];
    for (k, (t, on)) in seq.iter().enumerate() {
        a.observe(*t, on);
        let want = if k >= 3 { Some(3.0) } else { None };
        assert_eq!(a.time_to_goal(), want, "t = {t}");
    }
    assert_eq!(a.first_arrival(), Some(1.0));
    assert_eq!((a.on_goal(), a.ever()), (2, 2));
    a.observe(6.0, &[true, false]);
    assert_eq!(a.time_to_goal(), None, "one agent left: not arrived");
    assert_eq!(a.on_goal(), 1);
}

#[test]
fn per_agent_arrival_times_and_their_median_and_p90() {
    // Four agents; agent 2 never arrives, agent 1 visits at t = 1 and leaves,
    // then enters again at t = 4 and stays: its arrival time is 4.
    let mut a = ArrivalTracker::default();
    let seq: [(Real, [bool; 4]); 6] = [
        (0.0, [false, false, false, false]),
        (1.0, [true, true, false, false]),
        (2.0, [true, false, false, false]),
        (3.0, [true, false, false, true]),
        (4.0, [true, true, false, true]),
        (5.0, [true, true, false, true]),
    ];
    for (t, on) in &seq {
        a.observe(*t, on);
    }
    assert_eq!(a.arrival_times(), &[Some(1.0), Some(4.0), None, Some(3.0)]);
    assert_eq!(a.time_to_goal(), None, "agent 2 is lost");
    let (median, p90) = arrival_time_stats(a.arrival_times());
    // Arrived: {1, 3, 4}: median 3; p90 = ⌈2.7⌉ = 3rd smallest = 4.
    assert_eq!((median, p90), (Some(3.0), Some(4.0)));
}

#[test]
fn median_and_nearest_rank_percentiles_on_known_values() {
    let ten: Vec<Real> = (1..=10).map(Real::from).collect();
    assert_eq!(median_sorted(&ten), Some(5.5));
    assert_eq!(percentile_sorted(&ten, 0.9), Some(9.0)); // ⌈9⌉ exactly, not 10
    assert_eq!(percentile_sorted(&ten, 0.95), Some(10.0));
    assert_eq!(percentile_sorted(&ten, 0.0), Some(1.0));
    assert_eq!(median_sorted(&[2.0, 7.0, 9.0]), Some(7.0));
    assert_eq!(percentile_sorted(&[2.0], 0.9), Some(2.0));
    assert_eq!(median_sorted(&[]), None);
    assert_eq!(percentile_sorted(&[], 0.5), None);
    assert_eq!(arrival_time_stats(&[None, None]), (None, None));
}

#[test]
fn separation_and_clearance_next_to_a_wall() {
    // A wall x ∈ [1, 2] across the whole 10 m × 10 m world.
    let world = World::new(
        Aabb {
            min: v2(-5.0, -5.0),
            max: v2(5.0, 5.0),
        },
        &[Obstacle::Rectangle {
            center: v2(1.5, 0.0),
            size: v2(1.0, 10.0),
            angle: 0.0,
        }],
    );
    let poses = [
        pose(0.5, 0.0, 0.3),
        pose(0.2, 0.3, 1.0),
        pose(-1.0, 0.0, 0.0),
    ];
    let (c, who) = min_clearance(&world, &poses, 0.0275).unwrap();
    close(c, 0.5 - 0.0275);
    assert_eq!(who, 0);
    let mut nn = Vec::new();
    nearest_neighbour_distances(&poses, &mut nn);
    let sep = nn.iter().copied().fold(Real::INFINITY, Real::min);
    close(sep, 0.18_f64.sqrt());
    assert_eq!(min_clearance(&world, &[], 0.0275), None);
    // Inside the wall the distance is 0, so the clearance is −body_reach.
    close(
        min_clearance(&world, &[pose(1.5, 0.0, 0.0)], 0.0275)
            .unwrap()
            .0,
        -0.0275,
    );
}

#[test]
fn world_distance_to_walls_discs_and_sides() {
    let world = World::new(
        Aabb {
            min: v2(-50.0, -50.0),
            max: v2(50.0, 50.0),
        },
        &[Obstacle::Circle {
            center: v2(10.0, 0.0),
            radius: 1.0,
        }],
    );
    close(world.distance(v2(8.0, 0.0)), 1.0);
    close(world.distance(v2(49.5, 30.0)), 0.5);
    // Far from everything: found by growing the search square.
    close(world.distance(v2(-20.0, 0.0)), 29.0);
    close(world.distance(v2(-20.0, 20.0)), 30.0);
    assert_eq!(world.distance(v2(10.2, 0.1)), 0.0);
    assert_eq!(world.distance(v2(60.0, 0.0)), 0.0);
}

#[test]
fn step_time_statistics() {
    let s: Vec<f64> = (1..=20).rev().map(|k| k as f64 * 1e-3).collect();
    let (mean, p95, max) = step_times_ms(&s);
    close(mean.unwrap(), 10.5);
    close(p95.unwrap(), 19.0);
    close(max.unwrap(), 20.0);
    assert_eq!(step_times_ms(&[]), (None, None, None));
}

/// The simulation's running step-time aggregates against the exact
/// statistics of the same times: mean and max equal, p95 within 0.5 %
/// above.
#[test]
fn running_step_times_match_exact_statistics() {
    let mut rng = crate::rng::Rng::new(5);
    let secs: Vec<f64> = (0..5000)
        .map(|_| 2e-5 * (1.0 + 40.0 * rng.range(0.0, 1.0).powi(6)))
        .collect();
    let mut st = crate::sim::StepTimes::default();
    assert_eq!((st.mean_ms(), st.p95_ms(), st.max_ms()), (None, None, None));
    for &s in &secs {
        st.add(s);
    }
    let (mean, p95, max) = step_times_ms(&secs);
    assert_eq!(st.count(), 5000);
    assert!((st.mean_ms().unwrap() - mean.unwrap()).abs() < 1e-9 * mean.unwrap());
    assert_eq!(st.max_ms(), max);
    let (got, want) = (st.p95_ms().unwrap(), p95.unwrap());
    assert!(got >= want && got < want * 1.005, "p95 {got} vs {want}");
}

#[test]
fn csv_leaves_undefined_cells_empty() {
    let ts = TimeSeries {
        rows: vec![SeriesRow {
            t_s: 0.5,
            arrived: 1,
            inside_boundary: 3,
            order: None,
            spacing_cv: Some(0.25),
            mean_speed_mps: 0.0,
            min_separation_m: Some(0.4),
            min_clearance_m: None,
            travelling: 2,
            order_all: Some(0.5),
            spacing_cv_all: None,
            area_ratio: vec![1.0, 0.75],
        }],
    };
    assert_eq!(
        ts.to_csv(),
        "t_s,arrived,inside_boundary,order,spacing_cv,mean_speed_mps,min_separation_m,\
         min_clearance_m,travelling,order_all,spacing_cv_all,area_ratio_g0,area_ratio_g1\n\
         0.5,1,3,,0.25,0,0.4,,2,0.5,,1,0.75\n"
    );
}

/// A 20 m × 20 m world with a cup open toward −x (inner 0.7 × 0.7 m, its
/// back wall at x = 5) and a straight wall x ∈ [4.95, 5.05] at y ∈ [4, 8].
fn loss_world() -> World {
    World::new(
        Aabb {
            min: v2(-10.0, -10.0),
            max: v2(10.0, 10.0),
        },
        &[
            Obstacle::Wall {
                points: vec![v2(4.3, 0.4), v2(5.0, 0.4), v2(5.0, -0.4), v2(4.3, -0.4)],
                thickness: 0.05,
            },
            Obstacle::Rectangle {
                center: v2(5.0, 6.0),
                size: v2(0.1, 4.0),
                angle: 0.0,
            },
        ],
    )
}

#[test]
fn lost_agents_get_their_cause() {
    let w = loss_world();
    let p = MetricsParams::default();
    let goal = v2(8.0, 0.0);
    // In the cup, facing its back: pocket (the fan's rays all hit the cup).
    let (c, s) = loss_cause(&w, v2(4.8, 0.0), goal, Some(true), 0.0, &p);
    assert_eq!(c, LossCause::ConcavePocket);
    close(s.unwrap(), 0.2 - 0.025);
    // Before a straight wall: behind a wall but not a pocket, whatever else.
    let (c, s) = loss_cause(&w, v2(4.7, 6.0), v2(8.0, 6.0), Some(true), 99.0, &p);
    assert_eq!(c, LossCause::BehindWall);
    close(s.unwrap(), 0.25);
    // The wall is beyond the block range: not blocked.
    let far = loss_cause(&w, v2(3.0, 6.0), v2(8.0, 6.0), None, 0.0, &p);
    assert_eq!(far, (LossCause::Moving, None));
    // The goal is nearer than the wall: not blocked.
    let (c, _) = loss_cause(&w, v2(4.7, 6.0), v2(4.85, 6.0), None, 0.0, &p);
    assert_eq!(c, LossCause::Moving);
    // Free line: outside the boundary, else stalled, else moving.
    let open = v2(0.0, -5.0);
    let og = v2(8.0, -5.0);
    assert_eq!(
        loss_cause(&w, open, og, Some(true), 99.0, &p).0,
        LossCause::OutsideBoundary
    );
    assert_eq!(
        loss_cause(&w, open, og, Some(false), 10.0, &p).0,
        LossCause::Stalled
    );
    assert_eq!(loss_cause(&w, open, og, None, 9.9, &p).0, LossCause::Moving);
    // Inside an obstacle: blocked at 0.
    let (c, s) = loss_cause(&w, v2(5.0, 6.0), v2(8.0, 6.0), None, 0.0, &p);
    assert_eq!((c, s), (LossCause::BehindWall, Some(0.0)));
}

/// A one-agent MDRRF group with its frame at `(x, 0)`, heading +x, nominal
/// nodes (semi-axes 1.1 × 1.0 m).
fn mdrrf_group(mode: crate::methods::BoundaryMode, x: Real) -> Group {
    use crate::methods::{Mdrrf, MdrrfParams, drive::DriveParams};
    let m = Mdrrf::new(
        mode,
        1,
        1.10,
        1.00,
        pose(x, 0.0, 0.0),
        pose(20.0, 0.0, 0.0),
        0.07,
        0.075,
        DriveParams::default(),
        MdrrfParams::default(),
    );
    Group {
        name: String::new(),
        method: Box::new(m),
        agents: 0..1,
        guide: None,
        robot: Default::default(),
        planner: Default::default(),
        goal_radius: 0.05,
    }
}

/// A point in the lens between the default CC border's third chord and the
/// spline, for a frame at the origin heading +x.
fn lens_point() -> Vec2 {
    use crate::formation::{SplineParams, cardinal_point, nominal_nodes, spline_points};
    let n = nominal_nodes(1.10, 1.00);
    let p = SplineParams::default();
    let mut border = Vec::new();
    spline_points(&n, &p, &mut border);
    let mid = 0.5 * (border[2] + border[3]);
    let curve = cardinal_point(n[7], n[0], n[1], n[2], p.tension, 2.5 / 6.0);
    mid + 0.5 * (curve - mid)
}

#[test]
fn exits_count_onsets_while_travelling_and_classify_them() {
    use crate::methods::BoundaryMode;
    let g = [mdrrf_group(BoundaryMode::Spline, 0.0)];
    let lens = lens_point();
    assert_eq!(g[0].method.outside(lens), Some(true));
    let far = lens * 1.2;
    let mut ex = ExitTracker::new(10);
    let obs = |ex: &mut ExitTracker, t: Real, p: Vec2, on_goal: bool| {
        ex.observe(t, &g, &[pose(p.x, p.y, 0.0)], &[on_goal])
    };
    // Inside, twice: nothing.
    assert_eq!(obs(&mut ex, 0.0, v2(0.2, 0.1), false), 1);
    assert_eq!(obs(&mut ex, 0.05, lens * 0.99, false), 1);
    assert_eq!(ex.counts(), ExitCounts::default());
    // Into the lens: one exit, walked out (the boundary did not move),
    // between samples, with a border point within δL.
    assert_eq!(obs(&mut ex, 0.1, lens, false), 0);
    // Staying outside is no new exit, but adds time outside.
    obs(&mut ex, 0.15, lens, false);
    let c = ex.counts();
    assert_eq!((c.exits, c.walked_out, c.boundary_moved), (1, 1, 0));
    assert_eq!((c.between_samples, c.force_gap), (1, 0));
    close(c.outside_agent_s, 0.1);
    // Back in, 10 cm from the border, then out beyond the curve: an exit,
    // not between samples, from where no border point was within δL.
    obs(&mut ex, 0.2, lens * 0.9, false);
    obs(&mut ex, 0.25, far, false);
    let c = ex.counts();
    assert_eq!((c.exits, c.walked_out, c.between_samples), (2, 2, 1));
    assert_eq!(c.force_gap, 1);
    // On its goal circle the agent is not travelling: no exit, no time.
    obs(&mut ex, 0.3, lens * 0.9, false);
    obs(&mut ex, 0.35, far, true);
    assert_eq!(ex.counts().exits, 2);
    close(ex.counts().outside_agent_s, 0.15);
}

#[test]
fn exits_tell_a_moving_boundary_from_an_agent_walking_out() {
    use crate::methods::BoundaryMode;
    for mode in [BoundaryMode::Spline, BoundaryMode::LsFit] {
        let here = [mdrrf_group(mode, 0.0)];
        // The frame jumps 0.5 m ahead: the rear of the old boundary is outside.
        let ahead = [mdrrf_group(mode, 0.5)];
        let rear = v2(-0.9, 0.0);
        assert_eq!(here[0].method.outside(rear), Some(false));
        assert_eq!(ahead[0].method.outside(rear), Some(true));
        let agent = |p: Vec2| [pose(p.x, p.y, 0.0)];
        let mut ex = ExitTracker::new(10);
        ex.observe(0.0, &here, &agent(rear), &[false]);
        // The agent even steps forward, inside the old boundary.
        ex.observe(0.05, &ahead, &agent(rear + v2(0.004, 0.0)), &[false]);
        let c = ex.counts();
        assert_eq!(
            (c.exits, c.boundary_moved, c.walked_out),
            (1, 1, 0),
            "{mode:?}"
        );
        // LS has no spline: never between samples.
        if mode == BoundaryMode::LsFit {
            assert_eq!((c.between_samples, c.force_gap), (0, 0));
        }
        // An agent that never leaves the boundary never exits.
        let mut ex = ExitTracker::new(10);
        for k in 0..50 {
            let p = v2(-0.5 + 0.02 * k as Real, 0.3);
            assert_eq!(ex.observe(0.05 * k as Real, &here, &agent(p), &[false]), 1);
        }
        assert_eq!(ex.counts(), ExitCounts::default(), "{mode:?}");
    }
}
