//! The paper's claims (ALGORITHM §8), measured on the built-in scenarios
//! over several seeds. Each test asserts the direction the paper states;
//! where a claim does not hold here, the test asserts what does hold and
//! docs/RESULTS.md says why. They run the paper's configuration (no route
//! guidance, ALGORITHM §2's planner as written), not the project's defaults.

use flockform::experiment::{RunRecord, compare};
use flockform::scenario;

const SEEDS: &[u64] = &[1, 2, 3];

fn runs(name: &str, methods: &[&str]) -> Vec<RunRecord> {
    let methods: Vec<String> = methods.iter().map(|m| m.to_string()).collect();
    compare(
        &methods,
        SEEDS,
        |m, seed| {
            let (sc, _) = scenario::load_with(name, &[], Some(seed)).expect("built-in");
            let sc = sc.with(&scenario::Overrides {
                method: Some(m.into()),
                seed: Some(seed),
                guidance: Some(flockform::guidance::GuidanceMode::None),
                ..scenario::Overrides::default()
            });
            // The paper's configuration: no route, and the agent planner of
            // ALGORITHM §2 as written (front-sector stop, goal term kept
            // whole, no turn hysteresis). The project's defaults (route
            // guidance, swept safety, dropped opposing goal, turn
            // hysteresis) are measured in docs/RESULTS.md. T_h is §2's 3 s,
            // not the project's default 1 s: with 1 s and the sector rule an
            // agent touches a U-gap wall (HISTORY §17).
            let mut sc = sc;
            sc.planner.safety = flockform::planner::Safety::Sector;
            sc.planner.drop_opposing_goal = false;
            sc.planner.turn_hysteresis = false;
            sc.planner.t_h = 3.0;
            assert!(scenario::validate(&sc).is_empty());
            sc
        },
        || {},
    )
    .expect("valid")
}

fn total(runs: &[RunRecord], method: &str, f: impl Fn(&RunRecord) -> f64) -> f64 {
    runs.iter().filter(|r| r.method == method).map(f).sum()
}

fn arrived(r: &RunRecord) -> f64 {
    r.metrics.arrived_at_end as f64
}

/// Claims 2–4 on the tunnel: arrivals rank LS ≥ CC ≥ FRF (LS at the higher
/// speed, 0.11 m/s), FRF loses agents, and nobody touches a wall.
#[test]
fn tunnel_arrivals_rank_ls_cc_frf() {
    let r = runs("tunnel", &["frf", "mdrrf-cc", "mdrrf-ls"]);
    let (frf, cc, ls) = (
        total(&r, "frf", arrived),
        total(&r, "mdrrf-cc", arrived),
        total(&r, "mdrrf-ls", arrived),
    );
    assert!(
        ls >= cc && cc >= frf,
        "tunnel arrivals: ls {ls}, cc {cc}, frf {frf}"
    );
    assert!(
        frf < 15.0 * SEEDS.len() as f64,
        "FRF should lose agents in the tunnel"
    );
    assert!(
        r.iter().all(|x| x.metrics.agent_obstacle_collisions == 0),
        "wall contact"
    );
    // Claim 2: LS succeeds although it runs faster than CC.
    assert!(
        total(&r, "mdrrf-ls", |x| x
            .metrics
            .time_to_goal_s
            .unwrap_or(f64::INFINITY))
            < total(&r, "mdrrf-cc", |x| x
                .metrics
                .time_to_goal_s
                .unwrap_or(f64::INFINITY))
    );
}

/// Claims 3–4 on the U-gap: FRF leaves agents trapped in the cup; LS-fit
/// MDRRF gets most of the group past it (here ≥ 80 %; ALGORITHM §3 measured
/// 13.25 of 15). The paper's ranking LS ≥ CC does NOT hold here: CC, at its
/// slower 0.07 m/s, arrives at least as often as LS (0.11 m/s), whose lost
/// agents are front-row agents trapped in the cup after their reference
/// points moved past (docs/RESULTS.md). Both MDRRF variants beat FRF.
#[test]
fn u_gap_traps_frf_and_mdrrf_gets_past() {
    let r = runs("u-gap", &["frf", "mdrrf-cc", "mdrrf-ls"]);
    let trapped_frf = total(&r, "frf", |x| x.metrics.entrapped_at_end as f64);
    assert!(
        trapped_frf >= SEEDS.len() as f64,
        "FRF trapped: {trapped_frf}"
    );
    let (frf, cc, ls) = (
        total(&r, "frf", arrived),
        total(&r, "mdrrf-cc", arrived),
        total(&r, "mdrrf-ls", arrived),
    );
    assert!(ls >= 0.8 * 15.0 * SEEDS.len() as f64, "LS arrivals {ls}");
    assert!(
        ls > frf && cc > frf,
        "u-gap arrivals: ls {ls}, cc {cc}, frf {frf}"
    );
    assert!(
        cc >= ls,
        "what holds instead of LS >= CC: cc {cc} >= ls {ls}"
    );
    assert!(
        r.iter().all(|x| x.metrics.agent_obstacle_collisions == 0),
        "wall contact"
    );
}

/// Claim 1: LS fits bound the agents better than CC splines. Holds where
/// the formation squeezes through a passage narrower than itself (the
/// corridor: LS keeps every agent inside, CC loses one outside); in the
/// tunnel neither lets an agent out. In the U-gap it does not hold (the LS
/// agents trapped in the cup count as outside; see the test above).
#[test]
fn ls_boundary_keeps_agents_in_better_than_cc() {
    let r = runs("corridor", &["mdrrf-cc", "mdrrf-ls"]);
    let ls = total(&r, "mdrrf-ls", |x| {
        x.metrics.agent_steps_outside_boundary as f64
    });
    let cc = total(&r, "mdrrf-cc", |x| {
        x.metrics.agent_steps_outside_boundary as f64
    });
    assert!(ls < cc, "corridor outside agent-steps: ls {ls}, cc {cc}");
    let r = runs("tunnel", &["mdrrf-cc", "mdrrf-ls"]);
    let ls = total(&r, "mdrrf-ls", |x| {
        x.metrics.agent_steps_outside_boundary as f64
    });
    let cc = total(&r, "mdrrf-cc", |x| {
        x.metrics.agent_steps_outside_boundary as f64
    });
    assert!(ls <= cc, "tunnel outside agent-steps: ls {ls}, cc {cc}");
}

/// Claim 6: the quartics cross near the front and rear nodes while the
/// formation squeezes through the tunnel's side walls (within 2 cm), and
/// morphing keeps the mean area near nominal.
#[test]
fn ls_crossings_stay_near_the_end_nodes_in_the_tunnel() {
    let r = runs("tunnel", &["mdrrf-ls"]);
    for x in &r {
        let m = &x.metrics;
        assert!(m.crossing_front_max_m.unwrap() < 0.02, "{m:?}");
        assert!(m.crossing_rear_max_m.unwrap() < 0.02, "{m:?}");
        let a = m.area_ratio_mean.unwrap();
        assert!((0.8..=1.05).contains(&a), "area ratio {a}");
    }
}

// Claim 7 (real time) is a speed claim: it is measured by `flockform bench`
// and reported in docs/RESULTS.md, not asserted by a timed test.
