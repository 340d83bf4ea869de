//! `run::Stepper`, the step-by-step run the Python binding drives: stepped
//! in any chunks it gives the `Runner`'s summary bit for bit, stops at the
//! scenario's stop rule, restores checkpoints, and reads range readings
//! without changing the run.

use flockform::run::{RunOptions, Runner, Stepper};
use flockform::scenario::{Overrides, Scenario, Source};

fn prepared(name: &str, seed: u64) -> flockform::scenario::Prepared {
    let source = Source::Named {
        arg: name.into(),
        params: vec![],
        perturb: None,
    };
    Scenario::prepare(
        &source,
        &Overrides {
            seed: Some(seed),
            ..Default::default()
        },
    )
    .expect("a built-in scene prepares")
}

#[test]
fn stepping_in_chunks_gives_the_runners_summary() {
    for (name, seed, chunk) in [("u-gap", 3, 1), ("crossing", 2, 97), ("tunnel", 5, 1000)] {
        let p = prepared(name, seed);
        let whole = Runner::new(&p.scenario)
            .plan(&p.plan)
            .run(&mut [])
            .expect("runs")
            .summary;
        let mut st = Stepper::new(&p.scenario, Some(&p.plan)).expect("builds");
        let mut taken = 0;
        while !st.done() {
            taken += st.step(chunk);
        }
        assert_eq!(taken, whole.steps, "{name}");
        assert_eq!(st.step(10), 0, "{name}: no step after the end");
        let s = st.summary().expect("measured");
        assert_eq!(s.reproducible(), whole.reproducible(), "{name} seed {seed}");
    }
}

#[test]
fn a_step_budget_summary_matches_the_runners() {
    let p = prepared("u-gap", 1);
    let budget = Runner::new(&p.scenario)
        .plan(&p.plan)
        .options(RunOptions {
            max_steps: Some(321),
            ..Default::default()
        })
        .run(&mut [])
        .expect("runs")
        .summary;
    let mut st = Stepper::new(&p.scenario, Some(&p.plan)).expect("builds");
    st.step(300);
    st.step(21);
    assert_eq!(
        st.summary().expect("measured").reproducible(),
        budget.reproducible()
    );
}

#[test]
fn a_restored_checkpoint_continues_bit_for_bit() {
    let p = prepared("crossing", 4);
    let mut st = Stepper::new(&p.scenario, Some(&p.plan)).expect("builds");
    st.step(200);
    let cp = st.checkpoint();
    st.step(400);
    let (hash, summary) = (st.sim().state_hash(), st.summary().expect("measured"));
    let mut other = Stepper::new(&p.scenario, Some(&p.plan)).expect("builds");
    other.step(7);
    other.restore(&cp).expect("same scene");
    other.step(400);
    assert_eq!(other.sim().state_hash(), hash);
    assert_eq!(
        other.summary().expect("measured").reproducible(),
        summary.reproducible()
    );
}

#[test]
fn unmeasured_steps_are_the_same_steps() {
    let p = prepared("u-gap", 2);
    let mut a = Stepper::new(&p.scenario, Some(&p.plan)).expect("builds");
    let mut b = Stepper::new(&p.scenario, Some(&p.plan))
        .expect("builds")
        .unmeasured();
    a.step(500);
    b.step(500);
    assert_eq!(a.sim().state_hash(), b.sim().state_hash());
    assert!(b.summary().is_none() && a.summary().is_some());
}

#[test]
fn range_readings_are_the_rays_and_change_nothing() {
    let p = prepared("u-gap", 1);
    let mut st = Stepper::new(&p.scenario, Some(&p.plan)).expect("builds");
    st.step(1500);
    let sim = st.sim();
    let mut r = Vec::new();
    sim.range_readings(&mut r);
    let width = sim.max_rays();
    assert_eq!(r.len(), sim.poses().len() * width);
    assert!(r.iter().all(|d| d.is_finite() && *d >= 0.0));
    // Each ray reads at most its reach (about 0.11 m); at 75 s the
    // formation is squeezing past the cup, so some rays are cut short.
    let reach: Vec<f64> = (0..width)
        .map(|k| sim.robot().sense_radius(sim.robot().ray_angle(k)))
        .collect();
    let mut short = 0;
    for (i, d) in r.iter().enumerate() {
        assert!(
            *d <= reach[i % width] + 1e-12,
            "ray {i}: {d} past its reach"
        );
        short += usize::from(*d < reach[i % width] - 1e-9);
    }
    assert!(short > 0, "no ray of {} is cut short", r.len());
    let h = sim.state_hash();
    let mut again = Vec::new();
    sim.range_readings(&mut again);
    assert_eq!(r, again);
    st.step(1);
    let mut st2 = Stepper::new(&p.scenario, Some(&p.plan)).expect("builds");
    st2.step(1501);
    assert_eq!(st.sim().state_hash(), st2.sim().state_hash());
    assert_ne!(h, st.sim().state_hash());
}
