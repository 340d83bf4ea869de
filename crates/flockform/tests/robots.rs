//! Robots that move like robots: acceleration limits hold over whole runs,
//! and seeded noise is reproducible, follows the seed and does not depend
//! on the thread count.

use flockform::metrics::MetricsCollector;
use flockform::robot::{RobotPreset, WHEELED_A_MAX, WHEELED_ALPHA_MAX};
use flockform::scenario::{self, Overrides, Scenario};
use flockform::sim::Simulation;

fn scenario(name: &str, robot: RobotPreset, seed: u64) -> Scenario {
    let (sc, _) = scenario::load(name).expect("built-in loads");
    let sc = sc.with(&Overrides {
        robot: Some(robot),
        seed: Some(seed),
        ..Overrides::default()
    });
    assert!(scenario::validate(&sc).is_empty());
    sc
}

fn hash_after(sc: &Scenario, steps: usize, parallel_threshold: usize) -> u64 {
    let mut sim = sc.build().expect("valid");
    sim.set_parallel_threshold(parallel_threshold);
    for _ in 0..steps {
        sim.step();
    }
    sim.state_hash()
}

/// Every agent's executed speed and turn rate change by at most a_max·Δt
/// and α_max·Δt per step over a whole corridor run, and the run's measured
/// accelerations say the same; the ideal robot breaks both bounds.
#[test]
fn wheeled_robots_keep_their_acceleration_limits() {
    for (preset, limited) in [
        (RobotPreset::Wheeled, true),
        (RobotPreset::Noisy, true),
        (RobotPreset::Ideal, false),
    ] {
        let mut sim = scenario("corridor", preset, 1).build().expect("valid");
        let dt = sim.dt();
        let (mut dv, mut dw) = (0.0f64, 0.0f64);
        let mut prev: Option<(Vec<f64>, Vec<f64>)> = None;
        let mut collector = MetricsCollector::default();
        sim.run(|s: &Simulation| {
            collector.observe(s);
            if let Some((v, w)) = &prev {
                for i in 0..v.len() {
                    dv = dv.max((s.speeds()[i] - v[i]).abs() / dt);
                    dw = dw.max((s.turn_rates()[i] - w[i]).abs() / dt);
                }
            }
            prev = Some((s.speeds().to_vec(), s.turn_rates().to_vec()));
        });
        let m = collector.finish(&sim);
        let (a99, amax) = (m.accel_p99_mps2.unwrap(), m.accel_max_mps2.unwrap());
        let al99 = m.angular_accel_p99_radps2.unwrap();
        if limited {
            assert!(dv <= WHEELED_A_MAX * (1.0 + 1e-9), "{preset:?}: {dv}");
            assert!(dw <= WHEELED_ALPHA_MAX * (1.0 + 1e-9), "{preset:?}: {dw}");
            assert!(
                a99 <= amax && amax <= WHEELED_A_MAX * (1.0 + 1e-9),
                "{preset:?}"
            );
            assert!(
                al99 <= WHEELED_ALPHA_MAX * (1.0 + 1e-9),
                "{preset:?}: {al99}"
            );
        } else {
            // The paper's robot jumps to full speed in one step.
            assert!(dv > 2.0 * WHEELED_A_MAX, "{dv}");
            assert!(
                a99 > WHEELED_A_MAX && al99 > WHEELED_ALPHA_MAX,
                "{a99} {al99}"
            );
        }
        assert!(
            m.arrival_fraction > 0.8,
            "{preset:?}: {}",
            m.arrival_fraction
        );
    }
}

/// Noise is drawn from (seed, step, agent, ray): serial and parallel steps
/// give the same bits at every step.
#[test]
fn noise_is_the_same_at_any_thread_count() {
    let (sc, _) = scenario::load("open-field").expect("built-in loads");
    let sc = sc.with(&Overrides {
        robot: Some(RobotPreset::Noisy),
        agents: Some(120),
        ..Overrides::default()
    });
    assert!(scenario::validate(&sc).is_empty());
    let mut serial = sc.build().expect("valid");
    serial.set_parallel_threshold(usize::MAX);
    let mut parallel = sc.build().expect("valid");
    parallel.set_parallel_threshold(0);
    for step in 0..300 {
        serial.step();
        parallel.step();
        assert_eq!(serial.state_hash(), parallel.state_hash(), "step {step}");
    }
}

/// With the start jitter off, seeds change nothing on a noiseless robot;
/// with noise, the seed changes the run, the same seed repeats it bit for
/// bit, and range noise and actuation noise each change it on their own.
#[test]
fn noise_follows_the_seed() {
    let quiet = |robot: RobotPreset, seed: u64| {
        // The corridor: range noise matters only where rays hit something.
        let mut sc = scenario("corridor", robot, seed);
        sc.jitter.position = 0.0;
        sc.jitter.heading_deg = 0.0;
        sc
    };
    // Mid-run (30 s, just after the first wall contacts at about 18 s):
    // runs that differ on the way may still settle on the same goal poses.
    let steps = 600;
    let ideal1 = hash_after(&quiet(RobotPreset::Ideal, 1), steps, usize::MAX);
    let ideal2 = hash_after(&quiet(RobotPreset::Ideal, 2), steps, usize::MAX);
    assert_eq!(ideal1, ideal2, "no jitter, no noise: the seed is unused");
    let wheeled1 = hash_after(&quiet(RobotPreset::Wheeled, 1), steps, usize::MAX);
    let wheeled2 = hash_after(&quiet(RobotPreset::Wheeled, 2), steps, usize::MAX);
    assert_eq!(wheeled1, wheeled2, "limits alone draw nothing");
    assert_ne!(ideal1, wheeled1, "the limits change the motion");
    let noisy1 = hash_after(&quiet(RobotPreset::Noisy, 1), steps, usize::MAX);
    let noisy1b = hash_after(&quiet(RobotPreset::Noisy, 1), steps, usize::MAX);
    let noisy2 = hash_after(&quiet(RobotPreset::Noisy, 2), steps, usize::MAX);
    assert_eq!(noisy1, noisy1b);
    assert_ne!(noisy1, noisy2);
    assert_ne!(noisy1, wheeled1);
    for part in ["range", "actuation"] {
        let mut sc = quiet(RobotPreset::Wheeled, 1);
        if part == "range" {
            sc.robot.range_sigma = 0.005;
        } else {
            sc.robot.v_sigma_rel = 0.05;
        }
        assert!(scenario::validate(&sc).is_empty());
        assert_ne!(hash_after(&sc, steps, usize::MAX), wheeled1, "{part}");
    }
}

/// The ideal preset is the default robot: the same bits as no preset.
#[test]
fn the_ideal_preset_is_the_default_robot() {
    let (sc, _) = scenario::load("open-field").expect("built-in loads");
    let plain = hash_after(&sc, 300, usize::MAX);
    assert_eq!(
        hash_after(
            &scenario("open-field", RobotPreset::Ideal, 1),
            300,
            usize::MAX
        ),
        plain
    );
}
