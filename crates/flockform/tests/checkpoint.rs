//! Simulation state apart from scratch: a checkpoint restored into a fresh
//! simulation of the same scenario continues bit for bit.

use flockform::methods::METHODS;
use flockform::robot::RobotPreset;
use flockform::scenario::{self, Overrides};
use flockform::sim::Simulation;

fn build(scene: &str, method: &str, robot: RobotPreset) -> Simulation {
    let (sc, _) = scenario::load(scene).expect("built-in loads");
    let sc = sc.with(&Overrides {
        method: Some(method.to_string()),
        robot: Some(robot),
        seed: Some(3),
        ..Overrides::default()
    });
    assert!(scenario::validate(&sc).is_empty());
    sc.build().expect("valid")
}

/// N steps, checkpoint, M more: the hash, the whole state, the events and
/// counters; then the checkpoint into a fresh simulation of the same
/// scenario and M steps: the same, bit for bit. Every method, the ideal and
/// the noisy robot (range and actuation noise keyed by the step count),
/// the tunnel with route guidance (the guide's progress is state).
#[test]
fn a_restored_checkpoint_continues_bit_for_bit() {
    let (n, m) = (300, 300);
    // Every method of the registry, so a new one is covered too.
    for method in METHODS.iter().map(|m| m.name) {
        for robot in [RobotPreset::Ideal, RobotPreset::Noisy] {
            let what = format!("{method}, {robot:?}");
            let mut a = build("tunnel", method, robot);
            for _ in 0..n {
                a.step();
            }
            let cp = a.checkpoint();
            assert_eq!(&cp, a.state(), "{what}: a checkpoint equals its state");
            for _ in 0..m {
                a.step();
            }
            assert_ne!(&cp, a.state(), "{what}: the run moved on");
            let mut b = build("tunnel", method, robot);
            assert_ne!(&cp, b.state(), "{what}");
            b.restore(cp.clone()).expect("same scenario");
            assert_eq!(b.steps(), n as u64);
            for _ in 0..m {
                b.step();
            }
            assert_eq!(a.state_hash(), b.state_hash(), "{what}");
            assert_eq!(a.state(), b.state(), "{what}");
            assert_eq!(a.events(), b.events(), "{what}");
            assert_eq!(a.counters(), b.counters(), "{what}");
            // Back into the original: it replays its own last M steps.
            let end = a.state_hash();
            a.restore(cp).expect("own checkpoint");
            for _ in 0..m {
                a.step();
            }
            assert_eq!(a.state_hash(), end, "{what}: replayed");
        }
    }
}

#[test]
fn a_state_of_another_scenario_is_refused() {
    let (sc, _) = scenario::load("open-field").expect("built-in loads");
    let other = sc
        .clone()
        .with(&Overrides {
            agents: Some(7),
            ..Overrides::default()
        })
        .build()
        .expect("valid");
    let mut sim = sc.build().expect("valid");
    let err = sim.restore(other.checkpoint()).unwrap_err();
    assert!(err.to_string().contains("15 agents"), "{err}");
    assert_eq!(sim.steps(), 0, "nothing restored");
}
