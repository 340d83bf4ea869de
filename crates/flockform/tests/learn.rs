//! The learning environments' engine (`flockform::learn`) and the hooks it
//! stands on: deciding early or through `step_with` gives the plain run's
//! bits, the expert's commands replayed give the run's state hash, other
//! methods run as shadows on the same states, copies step alike at any
//! thread count, and a formation pilot flies the frame.

use flockform::learn::{AgentEnv, EnvOptions, FormationEnv, SceneMaker, VecEnv};
use flockform::run::{RunOptions, Runner};
use flockform::scenario::{Overrides, Source};

fn maker(name: &str) -> SceneMaker {
    SceneMaker {
        source: Source::Named {
            arg: name.into(),
            params: vec![],
            perturb: None,
        },
        overrides: Overrides::default(),
        fields: vec![],
        base: None,
        randomize: false,
    }
}

fn run_hash(name: &str, seed: u64) -> (u64, u64) {
    let p = maker(name).make(seed).expect("prepares");
    let out = Runner::new(&p.scenario)
        .plan(&p.plan)
        .options(RunOptions::default())
        .run(&mut [])
        .expect("runs");
    (
        u64::from_str_radix(&out.summary.state_hash, 16).expect("hex"),
        out.summary.steps,
    )
}

#[test]
fn deciding_early_and_stepping_with_unchanged_commands_give_the_runs_bits() {
    let p = maker("u-gap").make(2).expect("prepares");
    let mut a = p.build().expect("builds");
    let mut b = p.build().expect("builds");
    for k in 0..600 {
        a.step();
        if k % 3 == 0 {
            // Deciding twice before the step changes nothing.
            let first: Vec<_> = b.decide_now().iter().map(|c| (c.v, c.omega)).collect();
            let again: Vec<_> = b.decide_now().iter().map(|c| (c.v, c.omega)).collect();
            assert_eq!(first, again);
        }
        b.step_with(|_| ());
    }
    assert_eq!(a.state_hash(), b.state_hash());
    assert_eq!(a.state(), b.state());
}

#[test]
fn the_experts_commands_replayed_give_the_runs_state_hash() {
    for (name, seed) in [("tunnel", 2), ("crossing", 1)] {
        let (want, steps) = run_hash(name, seed);
        let opts = EnvOptions {
            experts: vec!["orca".into(), "frf".into()],
            // Arrived robots parked by the method, as in its own runs.
            park_with_method: true,
            ..EnvOptions::default()
        };
        let mut env = AgentEnv::new(maker(name), opts, seed).expect("env");
        let n = env.agents();
        let mut obs = vec![0f32; n * env.layout().dim()];
        while env.stepper().stop_reason().is_none() {
            let own = env.stepper().scenario().method.name.clone();
            let acts: Vec<[f64; 2]> = env
                .expert(&own)
                .expect("own expert")
                .iter()
                .map(|c| [c.v, c.omega])
                .collect();
            // The shadows answer too, one command per agent.
            assert_eq!(env.expert("orca").expect("orca shadow").len(), n);
            assert!(env.expert("boids").is_none());
            env.step(Some(&acts));
            env.observe(&mut obs);
            assert!(obs.iter().all(|x| x.is_finite()));
        }
        assert_eq!(env.stepper().sim().state_hash(), want, "{name}");
        assert_eq!(env.stepper().sim().steps(), steps, "{name}");
        assert!(env.done().iter().all(|&d| d), "{name}: every agent home");
    }
}

#[test]
fn a_shadow_expert_sees_the_states_the_applied_commands_make() {
    // ORCA's own run and an MDRRF scene driven by its ORCA shadow's
    // commands decide alike and end in the same poses.
    let mut orca_maker = maker("u-gap");
    orca_maker.overrides.method = Some("orca".into());
    let opts = EnvOptions {
        experts: vec!["orca".into()],
        ..EnvOptions::default()
    };
    let mut env = AgentEnv::new(maker("u-gap"), opts, 4).expect("env");
    let mut orca_env = AgentEnv::new(orca_maker, EnvOptions::default(), 4).expect("env");
    for _ in 0..400 {
        let acts: Vec<[f64; 2]> = env
            .expert("orca")
            .expect("shadow")
            .iter()
            .map(|c| [c.v, c.omega])
            .collect();
        let own: Vec<[f64; 2]> = orca_env
            .expert("orca")
            .expect("own")
            .iter()
            .map(|c| [c.v, c.omega])
            .collect();
        assert_eq!(acts, own, "the shadow decides as ORCA's own run");
        env.step(Some(&acts));
        orca_env.step(None);
    }
    assert_eq!(
        env.stepper().sim().state_hash(),
        orca_env.stepper().sim().state_hash()
    );
}

#[test]
fn vector_copies_step_alike_at_any_thread_count() {
    let hashes = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| {
            let mut v = VecEnv::new(maker("tunnel"), EnvOptions::default(), 3, 7).expect("venv");
            let (b, n) = (3, v.envs()[0].agents());
            let d = v.envs()[0].layout().dim();
            let (mut o, mut r, mut te, mut tr) = (
                vec![0f32; b * n * d],
                vec![0.0; b * n],
                vec![false; b * n],
                vec![false; b],
            );
            let acts = vec![[0.05, 0.1]; b * n];
            for _ in 0..50 {
                v.step(&acts, &mut o, &mut r, &mut te, &mut tr)
                    .expect("steps");
            }
            let h: Vec<u64> = v
                .envs()
                .iter()
                .map(|e| e.stepper().sim().state_hash())
                .collect();
            (h, o)
        })
    };
    let (h1, o1) = hashes(1);
    let (h2, o2) = hashes(2);
    assert_eq!(h1, h2);
    assert_eq!(o1, o2);
    // Copy b runs seed 7 + b.
    let v = VecEnv::new(maker("tunnel"), EnvOptions::default(), 3, 7).expect("venv");
    let seeds: Vec<u64> = v.envs().iter().map(AgentEnv::seed).collect();
    assert_eq!(seeds, vec![7, 8, 9]);
}

#[test]
fn a_pilot_holds_or_flies_the_formation_frame() {
    let mut f = FormationEnv::new(maker("tunnel"), EnvOptions::default(), 0, 1).expect("env");
    let start = f.observe();
    for _ in 0..200 {
        f.step(0.0, 0.0, 1.0);
    }
    let held = f.observe();
    assert_eq!(start[..4], held[..4], "a frame at v = 0, ω = 0 stays put");
    let (v_f, psi) = f.limits();
    let mut reward = 0.0;
    for _ in 0..400 {
        let o = f.observe();
        let bearing = (o[1] as f64).atan2(o[0] as f64).clamp(-psi, psi);
        reward += f.step(v_f, bearing, 1.0).0;
    }
    assert!(
        reward > 1.0,
        "flying toward the look-ahead point progresses: {reward}"
    );
    // Not MDRRF: refused.
    let mut m = maker("tunnel");
    m.overrides.method = Some("orca".into());
    let err = FormationEnv::new(m, EnvOptions::default(), 0, 1)
        .err()
        .expect("refused");
    assert!(err.to_string().contains("no frame to fly"), "{err}");
}

#[test]
fn randomised_draws_the_checks_refuse_are_redrawn_the_same_way_every_time() {
    let mut m = maker("tunnel");
    m.randomize = true;
    let g = flockform::scenario::generators::generator("tunnel").expect("a generator");
    let mut redrawn = 0;
    for seed in 0..120 {
        let raw = Source::Named {
            arg: "tunnel".into(),
            params: g.random_params_fixing(seed, &[]),
            perturb: None,
        };
        let first_ok = flockform::scenario::Scenario::prepare(
            &raw,
            &Overrides {
                seed: Some(seed),
                ..Overrides::default()
            },
        )
        .is_ok();
        let a = m.make(seed).expect("some draw of every seed prepares");
        let b = m.make(seed).expect("again");
        assert_eq!(a.scenario.to_toml(), b.scenario.to_toml(), "seed {seed}");
        assert_eq!(a.scenario.seed, seed);
        if !first_ok {
            redrawn += 1;
        }
    }
    assert!(
        redrawn > 0,
        "some first draws are refused (the redraw is exercised)"
    );
}
